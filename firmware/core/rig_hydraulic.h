/* rig_hydraulic.h - the hydraulic actuator's valve flow and chamber pressures:
 * orifice-law flow through the four metering lands of a servo-valve into two
 * compressible chambers, one model substep per call. The piston's motion
 * (force balance, friction, specimen, end stops) is rig_actuator.h.
 *
 * Normalised variables (the start-up conversion, ports/common/rig_coeffs.c,
 * works every coefficient out of the plant file):
 *   P_i = (p_i - p_r) / (p_s - p_r) in [0, 1]   chamber pressure, i = 1, 2
 *   a+ = max(0, x_s - lap), a- = max(0, -x_s - lap)
 *        land openings: x_s the normalised spool, lap > 0 overlap, < 0 underlap
 *        (a+ opens supply -> chamber 1 and chamber 2 -> return, a- the others)
 *   y    a land's pressure drop over p_s - p_r: 1 - P_i (supply land) or
 *        P_i (return land); within [0, 1] because the pressures are.
 * Orifice law per land, Q = K a sqrt(dp), K = Q_rated / sqrt(dp_rated / 2)
 * (the rated flow at full command with the rated drop over both lands),
 * written as a velocity of piston area A_i:
 *   q = Vq_i a S(y),   Vq_i = K sqrt(p_s - p_r) / A_i
 * S is the square root regularised in the laminar region y < delta
 * (delta = dp_laminar / (p_s - p_r)): S(y) = sqrt(y) for y >= delta, and the
 * odd cubic S(y) = sqrt(delta) t (5 - t^2) / 4, t = y / delta, below it: the
 * same value and slope as sqrt at delta, the finite slope 5 / (4 sqrt(delta))
 * at 0 (sqrt's is infinite).
 *   chamber 1 (it grows with x):  q1 = Vq1 (a+ S(1 - P1) - a- S(P1))
 *   chamber 2:                    q2 = Vq2 (a- S(1 - P2) - a+ S(P2))
 *   leakage across the piston:    l_i = G_i (P1 - P2), G_i = C_L (p_s - p_r) / A_i
 *   chamber lengths (volume/area): L1 = l1 + x, L2 = l2 - x,
 *                                  l_i = V0_i / A_i + stroke / 2 (V0 hose + dead volume)
 *   dP1/dt = B (q1 - v - l1) / L1,  dP2/dt = B (q2 + v + l2) / L2,  B = beta / (p_s - p_r)
 *   force of the oil on the piston:  F = F1 P1 - F2 P2 + F0,
 *                                    F_i = A_i (p_s - p_r), F0 = (A1 - A2) p_r
 *
 * The substep (rig_hyd_step), each chamber on its own:
 *   P_i <- clamp(P_i + h f_i phi(z_i), 0, 1)
 * f_i the pressure rate above at the substep's midpoint (spool and piston
 * position halfway, the piston velocity of the half substep: rig_actuator.h
 * staggers velocity and position), z_i = h B K_i / L_i the stiffness of the
 * chamber's own pressure, K_i = -d(q_i - l_i)/dP_i >= 0 (the open lands'
 * slopes plus the leakage), and
 *   phi(z) = (6 + z) / (6 + 4 z + z^2),
 * the (2,2) rational approximant of (1 - e^-z) / z, the exact factor of a
 * linear decay: the step is second order for small z (phi = 1 - z/2 + z^2/6 +
 * O(z^3)) and for large z it moves P to its quasi-static value without
 * overshoot however stiff the chamber is (the laminar region, a nearly shut
 * land: z >> 1); the decay factor 1 - z phi(z) = (6 + 3z) / (6 + 4z + z^2) is
 * in (0, 1] for every z >= 0. The clamp is the pressure limit (no cavitation
 * below return, nothing above supply); every clamping substep is counted.
 * For z > 1 the same step is computed as u psi(t), u = (net flow) / K,
 * t = 1/z, psi(t) = (1 + 6t) / (1 + 4t + 6t^2) = z phi(z), so that nothing
 * overflows however large z is.
 *
 * Q formats (bounds the start-up conversion guarantees, else it refuses the
 * plant or raises the substep count):
 *   P_i, y, S, sqrt_delta_q30, delta_q30   Q1.30 (P_i in [0, 2^30])
 *   spool, a+, a-, lap_q29                 Q2.29
 *   vq_q16[i]    Vq_i, mm/s Q16.16; Vq_i (spool_limit + |lap|) <= 2^14 mm/s,
 *                so a land's full-drop flow qf = Vq a <= 2^14 mm/s
 *   gl_q16[i]    G_i, mm/s Q16.16, <= 2^14 mm/s
 *   q, net       mm/s Q16.16 in int64, |net| <= 2^16 mm/s
 *   K            mm/s per unit P, Q24.8 in int64, <= 2^22 (delta >= 2^-13)
 *   inv_delta_q16  1/delta Q16.16 (<= 2^13);  lam_c_q16  1/(4 sqrt(delta)) Q16.16
 *   hb_q30       h B, Q1.30, < 1
 *   len0_q16[i], len_min_q16[i]   mm Q16.16, in [1 mm, 2^14 mm]; a chamber's
 *                length L in [1 mm, 2^15 mm] (|x| <= 2^14 mm)
 *   w = h B K    mm Q16.16 in int64 (<= 2^38)
 *   f, u         Q1.30 in int64, clamped to +-4 (|h f phi| or |u psi| >= 2.5
 *                there, so the pressure clamp gives the same result)
 *   phi, psi     Q1.30 in (0, 1]; t Q8.24 in psi
 *   f_q8[i], f0_q8   F_i, F0: N Q24.8
 *   p_init_q30[i]    the pressures at rest (force balance, P1 + P2 = 1)
 * Every product below is < 2^63 with these bounds.
 */
#ifndef RIG_HYDRAULIC_H
#define RIG_HYDRAULIC_H

#include <stdint.h>

#include "rig_config.h"
#include "rig_fixed.h"

typedef struct rig_hyd_coeffs {
    int32_t lap_q29;
    int32_t vq_q16[2];
    int32_t delta_q30;
    int32_t sqrt_delta_q30;
    int32_t inv_delta_q16;
    int32_t lam_c_q16;
    int32_t gl_q16[2];
    int32_t hb_q30;
    int32_t len0_q16[2];
    int32_t len_min_q16[2];
    int32_t f_q8[2];
    int32_t f0_q8;
    int32_t p_init_q30[2];
    uint8_t on; /* 0: the linear actuator of rig_actuator.h, no chambers */
} rig_hyd_coeffs_t;

/* State; clamp_hits is a per-play counter (saturating) from rig_hyd_init. */
typedef struct rig_hyd {
    int32_t p_q30[2];
    uint32_t clamp_hits; /* per-play: substeps that clamped a pressure */
} rig_hyd_t;

/* The pressures at rest (p_init_q30), counter zero. */
void rig_hyd_init(rig_hyd_t *s, const rig_hyd_coeffs_t *c);

/* One land: qf_q16 = Vq_i a (mm/s Q16.16, 0 <= qf <= 2^14 mm/s), y_q30 its
 * normalised pressure drop in [0, 2^30]. Adds its flow Vq a S(y) to *q_q16
 * and its slope Vq a S'(y) to *k_q8 (mm/s per unit y, Q24.8). */
void rig_hyd_land(const rig_hyd_coeffs_t *c, int64_t qf_q16, int32_t y_q30, int64_t *q_q16,
                  int64_t *k_q8);

/* The oil's force on the piston, N Q24.8 (inline: taken every substep). */
static inline int64_t rig_hyd_force_q8(const rig_hyd_t *s, const rig_hyd_coeffs_t *c)
{
    return rig_rshift_round((int64_t)c->f_q8[0] * s->p_q30[0], 30) -
           rig_rshift_round((int64_t)c->f_q8[1] * s->p_q30[1], 30) + c->f0_q8;
}

/* One substep of both pressures: spool at the substep's midpoint (Q2.29),
 * piston velocity of the half substep (mm/s Q16.16), piston position at the
 * midpoint (mm Q16.16). */
void rig_hyd_step(rig_hyd_t *s, const rig_hyd_coeffs_t *c, int32_t xs_mid_q29, int32_t v_q16,
                  int32_t x_mid_q16);

#endif /* RIG_HYDRAULIC_H */
