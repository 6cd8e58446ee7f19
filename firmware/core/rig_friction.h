/* rig_friction.h - seal friction on the piston of the hydraulic actuator:
 * Coulomb + viscous + Stribeck, smoothed through zero velocity.
 *
 *   F(v) = -(F_c + (F_s - F_c) / (1 + (v / v_s)^2)) sat(v / v_e) - c_v v
 *
 * F_c the Coulomb (sliding) force, F_s >= F_c the break-away force at rest,
 * v_s the Stribeck velocity (the rational form 1/(1 + (v/v_s)^2) of the
 * decay from F_s to F_c: one division instead of an exponential series), c_v
 * the viscous coefficient, and sat(v / v_e) the linear ramp from -1 to +1 over
 * |v| < v_e (the smoothing band: the force goes through zero with a finite
 * slope, F_s / v_e, which the velocity step of rig_actuator.h takes
 * implicitly, so the integration stays stable however narrow the band).
 * The Stribeck term is dropped where |v| >= 256 v_s (it is below 1.6e-5 of
 * F_s - F_c there; RIG_FRICTION_R_MAX), which keeps r^2 within 64 bits.
 * Inside the band a force below F_s holds the piston to a creep |v| < v_e; a
 * force above it breaks it free.
 *
 * Q formats:
 *   v_q16           mm/s Q16.16
 *   fc_q8, dfs_q8   F_c and F_s - F_c, N Q24.8
 *   band_q16        v_e, mm/s Q16.16 (>= 0.01 mm/s)
 *   inv_band_q16    1 / v_e, per mm/s Q16.16 (<= 100)
 *   inv_vs_q16      1 / v_s, per mm/s Q16.16 (<= 10)
 *   cv_q16          c_v, N per mm/s Q16.16 (<= 100)
 *   result          N Q24.8 in int64 (|F| <= F_s + c_v 2^14 mm/s)
 */
#ifndef RIG_FRICTION_H
#define RIG_FRICTION_H

#include <stdint.h>

#include "rig_config.h"
#include "rig_fixed.h"

/* |v / v_s| from which the Stribeck term is dropped: 256 in Q16.16. */
#define RIG_FRICTION_R_MAX ((int64_t)1 << 24)

typedef struct rig_friction_coeffs {
    int32_t fc_q8;
    int32_t dfs_q8;
    int32_t band_q16;
    int32_t inv_band_q16;
    int32_t inv_vs_q16;
    int32_t cv_q16;
    uint8_t on;
} rig_friction_coeffs_t;

/* 1 when |v| is inside the smoothing band (where the force's slope is
 * F_s / v_e), else 0; 0 when off. (Inline, as the force: both are taken
 * every substep.) */
static inline unsigned rig_friction_in_band(const rig_friction_coeffs_t *c, int32_t v_q16)
{
    return (c->on && v_q16 < c->band_q16 && v_q16 > -c->band_q16) ? 1u : 0u;
}

/* The friction force at velocity v, N Q24.8; 0 when off. */
static inline int64_t rig_friction_force_q8(const rig_friction_coeffs_t *c, int32_t v_q16)
{
    if (!c->on) {
        return 0;
    }
    const int64_t one = (int64_t)1 << 30;
    /* sat(v / v_e), Q1.30: |v| <= 2^30 Q16, 1/v_e <= 100 -> product < 2^53 */
    const int64_t sat =
        rig_clamp_s64(rig_rshift_round((int64_t)v_q16 * c->inv_band_q16, 2), -one, one);
    int64_t mag = c->fc_q8;
    /* 1 / (1 + r^2), r = v / v_s, Q16.16; dropped for |r| >= 256 (< 1.6e-5) */
    const int64_t r = rig_rshift_round((int64_t)v_q16 * c->inv_vs_q16, 16);
    if (c->dfs_q8 != 0 && r < RIG_FRICTION_R_MAX && r > -RIG_FRICTION_R_MAX) {
        const int64_t r2 = rig_rshift_round(r * r, 16); /* < 2^32 */
        /* round(2^46 / (2^16 + r2)), both positive: the unsigned division inline */
        const uint64_t den = ((uint64_t)1 << 16) + (uint64_t)r2;
        const int64_t decay = (int64_t)((((uint64_t)1 << 46) + den / 2u) / den);
        mag += rig_rshift_round((int64_t)c->dfs_q8 * decay, 30);
    }
    const int64_t viscous = rig_rshift_round((int64_t)c->cv_q16 * v_q16, 24);
    return -rig_rshift_round(mag * sat, 30) - viscous;
}

#endif /* RIG_FRICTION_H */
