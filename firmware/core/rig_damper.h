/* rig_damper.h - the piecewise-linear damper law shared by the single-axis
 * specimen damper (rig_actuator.h) and the corner dampers of the coupled
 * specimen (rig_specimen.h).
 *
 *   F(v) = c_i v                                 |v| <= knee
 *   F(v) = c_i knee_s + ratio c_i (v - knee_s)   |v| >  knee (knee_s = +-knee)
 *
 * i = compression (v >= 0) or rebound (v < 0); F has the sign of v: it is
 * the force the damper carries for a closing speed v (the reaction it puts on
 * whatever moves at v is -F). Regions 0 compression below the knee, 1 above,
 * 2 rebound below, 3 above: the users precompute implicit gains per region.
 * (Inline, as rig_friction.h: both are taken every substep.)
 *
 * Q formats:
 *   v_q16       mm/s Q16.16 (int32)
 *   c_q16[2]    N per (mm/s) Q16.16 (compression, rebound), >= 0
 *   ratio_q30   slope above the knee / below it, Q1.30 (0 < ratio <= 1.0)
 *   knee_q16    blow-off knee, mm/s Q16.16 (INT32_MAX: no knee)
 *   result      N Q16.16 in int64
 * Bounds (no overflow): c_q16 < 2^31 and |v_q16| < 2^31, so c v < 2^62; the
 * slope above the knee is applied by scale_q30 below, exact for any such
 * product (the plant file allows c up to 1e5 N s/m, c_q16 ~ 2^22.6, where a
 * plain (c (v - knee) >> 16) * ratio_q30 would overflow above ~1.3 m/s).
 */
#ifndef RIG_DAMPER_H
#define RIG_DAMPER_H

#include <stdint.h>

#include "rig_config.h"
#include "rig_fixed.h"

typedef struct rig_damper_coeffs {
    int32_t c_q16[2];
    int32_t ratio_q30;
    int32_t knee_q16;
} rig_damper_coeffs_t;

/* Region of v: 0 compression below the knee, 1 above, 2 rebound below, 3 above. */
static inline unsigned rig_damper_region(const rig_damper_coeffs_t *d, int32_t v_q16)
{
    unsigned i = (v_q16 >= 0) ? 0u : 2u;
    if (v_q16 > d->knee_q16 || v_q16 < -d->knee_q16) {
        ++i;
    }
    return i;
}

/* rig_rshift_round(x * r_q30, 30) for 0 <= r_q30 <= 2^30 and |x| < 2^62,
 * without forming the product: |x| = h 2^30 + l, so |x| r = h r 2^30 + l r
 * and the rounded quotient is h r + round(l r / 2^30), bit for bit (half
 * away from zero on the magnitude, as rig_rshift_round). */
static inline int64_t rig_damper_scale_q30(int64_t x, int32_t r_q30)
{
    const uint64_t m = (x < 0) ? (uint64_t)0 - (uint64_t)x : (uint64_t)x;
    const uint64_t r = (uint64_t)(uint32_t)r_q30;
    const uint64_t q =
        (m >> 30) * r + (((m & (((uint64_t)1 << 30) - 1u)) * r + ((uint64_t)1 << 29)) >> 30);
    return (x < 0) ? -(int64_t)q : (int64_t)q;
}

/* The damper force at closing speed v, N Q16.16 (64-bit), sign of v. */
static inline int64_t rig_damper_force_q16(const rig_damper_coeffs_t *d, int32_t v_q16)
{
    const unsigned i = rig_damper_region(d, v_q16);
    const int64_t cc = d->c_q16[i >> 1];
    const int64_t knee = (v_q16 >= 0) ? d->knee_q16 : -(int64_t)d->knee_q16;
    int64_t f; /* N Q16.16: (N/(mm/s) Q16.16) * (mm/s Q16.16) >> 16 */
    if ((i & 1u) == 0u) {
        f = rig_rshift_round(cc * v_q16, 16);
    } else {
        const int64_t f_knee = rig_rshift_round(cc * knee, 16);
        const int64_t above = rig_rshift_round(cc * ((int64_t)v_q16 - knee), 16);
        f = f_knee + rig_damper_scale_q30(above, d->ratio_q30);
    }
    return f;
}

#endif /* RIG_DAMPER_H */
