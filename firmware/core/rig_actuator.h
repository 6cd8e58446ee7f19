/* rig_actuator.h - the actuator: the paper's linear model (eq. 5, optional
 * oil column) or the hydraulic model (chambers of rig_hydraulic.h, seal
 * friction of rig_friction.h), with the specimen (damper, spring) and the end
 * stops; one model substep h = 1/(rate * substeps) per call.
 *
 * THE LINEAR ACTUATOR (hyd.on == 0; specimen spring and friction are not part
 * of it; unchanged from the paper's model, bit for bit)
 *
 * Linear part, exact ZOH over h (A, B from the matrix exponential of the
 * whole valve + actuator + oil-column system, computed at start-up):
 *   v' = (v_max * x_s - v) / tau          (eq. 5 with tau = M/k_d, so the
 *                                          steady velocity at full spool is v_max)
 *   x' = v
 *   oil column (optional, mass follows the piston through the oil spring):
 *   d' = wo * wd,  wd' = -wo*d - 2 zeta_o wo wd - v'/wo
 *        with d = x_mass - x (deflection, mm) and wd = (v_mass - v)/wo (mm).
 *   The rows use the valve states at the START of the substep, so the
 *   result is the exact discretisation of the coupled system.
 *
 * Specimen damper (optional), force on the moving mass opposing v:
 *   F = -c_i v - F0_i, piecewise linear: compression (v > 0) / rebound (v < 0),
 *   coefficient c below the blow-off knee, ratio*c above it.
 *   Applied after the linear substep as an input held over the substep (like
 *   u), taken implicitly at the substep's end velocity:
 *     v <- (v - dv_i) * g_i,  g_i = 1/(1 + (1 - e^(-h/tau)) c_i tau/M),
 *                             dv_i = (1 - e^(-h/tau)) tau F0_i / M,
 *   unconditionally stable for any c, M, tau and h (0 < g <= 1), and exact
 *   in steady state (v = v_max x_s / (1 + c tau/M) below the knee).
 *
 * End stops (optional): after every substep the piston and the mass stay
 * within +-stroke/2; the velocity pointing further out is zeroed there.
 *
 * EXTERNAL FORCE (f_ext, N Q24.8, positive in +x, held over the substep: the
 * coupled specimen's reaction on the platen, issue 18; 0 on a single axis)
 *
 * Linear actuator: with the force, eq. 5 reads
 *   v' = (v_max x_s - v) / tau + F / M,  x' = v      (tau = M/k_d)
 * and, the system being linear, a force F held over h adds to the ZOH rows'
 * result its own exact ZOH (s the time since the substep's start):
 *   dv = F/M integral_0^h e^(-(h-s)/tau) ds        = F tau (1 - e^(-h/tau)) / M
 *   dx = integral_0^h dv(s) ds = F tau (h - tau (1 - e^(-h/tau))) / M
 * in m/s and m, x1000 for mm: gx_v = tau (1 - e^(-h/tau)) 1000/M mm/s per N,
 * gx_x = tau (h - tau (1 - e^(-h/tau))) 1000/M mm per N, exact for any h
 * (h << tau: the impulse h/M and h^2/(2M); h >> tau: v = F tau/M = F/k_d,
 * the velocity the force holds against the valve's damping k_d). The x term
 * matters: without it x would take the force only through the next
 * substep's row, which lets v decay toward v_max x_s, and the position rate
 * would fall short of v by F tau/M (1 - tau (1 - e^(-h/tau))/h) for good
 * (51 % of the force's velocity at tau = 0.3 ms, h = 0.5 ms).
 * Applied after the ZOH rows and before the damper (which then takes it
 * implicitly like the rest of v) and the end stops, skipped when f_ext == 0,
 * so a substep without it is unchanged bit for bit:
 *   v <- clamp(v + rshift_round(f_ext * gx_m[V], gx_shift[V]), +-2^30)
 *   x <- clamp(x + rshift_round(f_ext * gx_m[X], gx_shift[X]), +-2^30)
 *   (gx in (mm/s Q16.16) resp. (mm Q16.16) per (N Q24.8): gx * 256.)
 * With the oil column on, the force is taken the same way, on the piston's
 * v and x (the oil-column shortcut, as for the damper): the d, wd rows are
 * driven by v' = (v_max x_s - v)/tau without F/M, so the mass follows the
 * piston through the oil spring as it does without the force. Physically
 * the force acts on the mass side of the oil spring; that needs a force
 * column of its own in the d and wd rows and is not modelled.
 * What is left out is the oil column's own compliance, a static deflection
 * F/(M wo^2) (17 um for 3 kN on 50 kg at 300 Hz), and the resonance near
 * wo; it is small while wo is far above the coupling's frequencies.
 *
 * Hydraulic actuator: f_ext is one more term of the force sum F below, added
 * before the +-2^31 clamp (adding 0 is exact), so it gets the same linearly
 * implicit gain g_r as the oil force; in steady state (v = 0, valve at null,
 * piston blocked) P1 A1 - P2 A2 = -f_ext - F_spec - F_fric.
 *
 * Bounds: |f_ext| <= 2^31 (8.4 MN, the int32 range), |gx_m| <= 2^30: each
 * product is < 2^61 (< 2^62 with the rounding); the hydraulic sum of at most
 * five terms of <= 2^33 each fits int64 with room to spare.
 *
 * THE HYDRAULIC ACTUATOR (hyd.on == 1, rig_actuator_hyd_step)
 *
 * Force balance on the moving mass M (piston, rod, fixture):
 *   M v' = F_oil(P1, P2) + F_spec(x, v) + F_fric(v),   x' = v
 *   F_oil   rig_hyd_force_q8 (chamber pressures times areas)
 *   F_spec  the damper below (force on the piston, -c_i v - F0_i) and the
 *           spring -k x (x about mid-stroke)
 *   F_fric  rig_friction.h
 * Integration, per substep, staggered (leapfrog) so the oil column's
 * pressure-velocity exchange is second order and keeps its energy:
 * the velocity lives at half substeps, position and pressures at whole ones.
 *   1. v(n+1/2) = v(n-1/2) + g_r F(x_n, P_n, v(n-1/2)),
 *      g_r = (h/M) phi(h D_r / M), phi of rig_hydraulic.h, D_r the slope of
 *      the velocity-dependent forces in the region r the velocity is in
 *      (damper region 0..3, times inside/outside the friction band: the
 *      damper's c_i, the viscous c_v, F_s/v_e inside the band): linearly
 *      implicit in them, so the stiff friction band and a hard damper stay
 *      stable at any substep, and exact in steady state.
 *   2. x(n+1) = x_n + h v(n+1/2), then the end stops (as the linear model's).
 *   3. pressures: rig_hyd_step with the spool and x halfway, v(n+1/2).
 * The valve is stepped first (exact ZOH, rig_valve.h): the spool halfway is
 * the mean of the substep's start and end.
 *
 * Q formats:
 *   v (mm/s), x (mm)                       Q16.16, |.| <= 2^30 (saturated)
 *   d (mm), wd (mm)                        Q10.22 (64x finer: the oil-column
 *                                          deflection is small, and its
 *                                          rounding limit cycle at the
 *                                          lightest damping stays sub-um)
 *   row coefficients: A_ij * 2^(q_i - q_j) for the state Q formats
 *     x_s, w_s Q2.29, v/x Q16.16, d/wd Q10.22, u Q1.30, with `shift` fraction bits
 *     per row (29..45, the largest keeping every |entry| <= 2^30; the
 *     conversion refuses a row that does not fit at 29), so with every |state| <= 2^30
 *     each product is < 2^60 and a row of up to 6 terms cannot overflow int64.
 *   spec_g_q30[4]   Q1.30 (0 < g <= 1), spec_dv_q16[4] Q16.16 mm/s
 *     index 0 compression below knee, 1 above, 2 rebound below, 3 above
 *   damper          the law (c per side, ratio, knee): rig_damper.h; the
 *                   force on the mass is -rig_damper_force_q16(&damper, v)
 *   oil_w_q16       oil-column angular frequency wo, rad/s Q16.16
 *   half_stroke_q16 mm Q16.16
 * Hydraulic actuator (besides hyd and fric, documented in their headers):
 *   x_q16 mm Q16.16, v_q16 mm/s Q16.16 (the half-substep velocity)
 *   forces          N Q24.8 in int64, the sum clamped to +-2^31 (8.4 MN)
 *   spring_q16      k, N per mm Q16.16 (<= 10^4 N/mm)
 *   gv_m[r], gv_shift[r]   g_r: dv (mm/s Q16.16) = F (N Q24.8) * gv_m >> gv_shift,
 *                   |gv_m| <= 2^30, so the product is < 2^61;
 *                   r = 2 * damper region + (inside the friction band)
 *   h_m, h_shift    h: dx (mm Q16.16) = v (mm/s Q16.16) * h_m >> h_shift
 * Linear actuator, external force:
 *   gx_m[2], gx_shift[2]  dv (mm/s Q16.16) = f_ext (N Q24.8) * gx_m[0] >> gx_shift[0],
 *                   dx (mm Q16.16) = f_ext * gx_m[1] >> gx_shift[1];
 *                   0 < gx_m <= 2^30 (0 with the hydraulic actuator, which
 *                   does not use them)
 */
#ifndef RIG_ACTUATOR_H
#define RIG_ACTUATOR_H

#include <stdint.h>

#include "rig_config.h"
#include "rig_damper.h"
#include "rig_friction.h"
#include "rig_hydraulic.h"
#include "rig_valve.h"

enum { RIG_ACT_V = 0, RIG_ACT_X = 1, RIG_ACT_D = 2, RIG_ACT_WD = 3 };

typedef struct rig_actuator_coeffs {
    int32_t v_row[4];  /* columns x_s, w_s, v, u */
    int32_t x_row[4];  /* columns x_s, w_s, v, u (plus x itself, exactly 1) */
    int32_t d_row[6];  /* columns x_s, w_s, v, d, wd, u */
    int32_t wd_row[6]; /* columns x_s, w_s, v, d, wd, u */
    uint8_t shift[4];  /* fraction bits of v_row, x_row, d_row, wd_row */
    int32_t oil_w_q16;
    int32_t half_stroke_q16;
    int32_t spec_g_q30[4];
    int32_t spec_dv_q16[4];
    rig_damper_coeffs_t damper; /* the specimen damper's law (rig_damper.h) */
    uint8_t oil_on;
    uint8_t end_stops_on;
    uint8_t specimen_on;
    /* hydraulic actuator */
    rig_hyd_coeffs_t hyd;
    rig_friction_coeffs_t fric;
    int32_t spring_q16;
    int32_t gv_m[8];
    uint8_t gv_shift[8];
    int32_t h_m;
    uint8_t h_shift;
    /* linear actuator: the held external force (rig_actuator_step_bu) */
    int32_t gx_m[2]; /* v, x (RIG_ACT_V, RIG_ACT_X) */
    uint8_t gx_shift[2];
} rig_actuator_coeffs_t;

/* State; end_stop_hits is a per-play counter (saturating) from
 * rig_actuator_init, which the loop calls at every ARM; not reported on the bus. */
typedef struct rig_actuator {
    int32_t v_q16;
    int32_t x_q16;
    int32_t d_q22;
    int32_t wd_q22;
    rig_hyd_t hyd;          /* chamber pressures (hydraulic actuator) */
    uint32_t end_stop_hits; /* per-play: substeps at an end stop */
} rig_actuator_t;

/* At rest at position 0; with the hydraulic actuator (c->hyd.on) the
 * chambers at their rest pressures. */
void rig_actuator_init(rig_actuator_t *a, const rig_actuator_coeffs_t *c);

/* One substep with u held; `valve` is the spool state at the start of it
 * (no external force). */
void rig_actuator_step(rig_actuator_t *a, const rig_actuator_coeffs_t *c, const rig_valve_t *valve,
                       int32_t u_q30);

/* Split for the loop (see rig_valve_input): the input products of the four
 * rows (v, x, d, wd) once per tick, then substeps with them. f_ext_q8 is the
 * external force on the piston held over the substep, N Q24.8, positive in
 * +x (0: none, the path of rig_actuator_step; see EXTERNAL FORCE above). */
void rig_actuator_input(const rig_actuator_coeffs_t *c, int32_t u_q30, int64_t bu[4]);
void rig_actuator_step_bu(rig_actuator_t *a, const rig_actuator_coeffs_t *c,
                          const rig_valve_t *valve, const int64_t bu[4], int32_t f_ext_q8);

/* Position and velocity of the moving mass (piston plus oil deflection). */
int32_t rig_actuator_pos_q16(const rig_actuator_t *a, const rig_actuator_coeffs_t *c);
int32_t rig_actuator_vel_q16(const rig_actuator_t *a, const rig_actuator_coeffs_t *c);

/* Specimen damper force on the mass at velocity v, N in Q16.16 (64-bit); 0 when off. */
int64_t rig_actuator_specimen_force_q16(const rig_actuator_coeffs_t *c, int32_t v_q16);

/* The whole specimen force now (damper at the actuator velocity, plus the
 * spring at the position), N Q24.8 saturated to int32: what a load cell in
 * series with the specimen reads. */
int32_t rig_actuator_specimen_now_q8(const rig_actuator_t *a, const rig_actuator_coeffs_t *c);

/* One substep of the hydraulic actuator (c->hyd.on): the spool at the start
 * and at the end of the substep (the valve is stepped first), Q2.29, and the
 * external force on the piston held over the substep, N Q24.8, positive in
 * +x (0: none; see EXTERNAL FORCE above). */
void rig_actuator_hyd_step(rig_actuator_t *a, const rig_actuator_coeffs_t *c, int32_t xs0_q29,
                           int32_t xs1_q29, int32_t f_ext_q8);

#endif /* RIG_ACTUATOR_H */
