/* rig_specimen.h - the coupled specimen of issue 18: a rigid body on N
 * corners (N = 2 two-poster beam, N = 4 four-poster car; one model), driven
 * through its corners by the platens, one model substep per call.
 *
 * Coordinates (dynamic parts about the static equilibrium; gravity only in
 * the tyre lift-off threshold F0_i): body heave z (up), pitch theta, roll phi
 * about the CG; corner i at lever arms x_i, y_i (m), body corner
 *   z_b,i = z + x_i theta + y_i phi   (theta, phi in mrad, x_i in m: mm).
 * A corner is one of two kinds, for every corner of the specimen alike:
 * - beam end (c->wheel_on == 0): spring k_i and damper D_i between the platen
 *   and the body corner:
 *     F_i = k_i (p_i - z_b,i) + D_i(pdot_i - zdot_b,i),  reaction on platen -F_i;
 * - car corner (c->wheel_on == 1): an unsprung wheel u_i (mass m_u,i) on a
 *   tyre k_t,i that lifts off the platen, the suspension k_i, D_i above it:
 *     F_s,i = k_i (u_i - z_b,i) + D_i(udot_i - zdot_b,i),
 *     F_t,i = max(-F0_i, k_t,i (p_i - u_i)),  reaction on platen -F_t,i,
 *     m_u,i u'' = F_t,i - F_s,i.
 *   D_i is rig_damper.h's law, compression (v > 0) = wheel (platen) towards
 *   the body, as the actuator's damper. F0_i is the static tyre load: the
 *   tyre carries F0_i + k_t (p - u) >= 0, and a corner whose tyre force is at
 *   -F0_i is lifted off (counted per substep in liftoff_substeps[i]).
 * Body: m z'' = sum F_i,  I_y theta'' = sum x_i F_i,  I_x phi'' = sum y_i F_i
 * (F_i the corner force on the body: F_s,i for the car).
 *
 * Integration per substep h (leapfrog, as the hydraulic actuator's: positions
 * at whole substeps, velocities at half substeps; second order):
 *   1. drift: x(n+1) = x(n) + h v(n+1/2) for every position (z, theta, phi, u_i);
 *   2. forces at t(n+1) from the positions, the platens' p(n+1), pdot(n+1)
 *      (the actuators have just stepped) and the velocities extrapolated to
 *      t(n+1): v(n+1/2) + dv/2 with dv the last kick (v(n+1/2) - v(n-1/2));
 *   3. kick: dv = F g, v(n+3/2) = v(n+1/2) + dv, g = h/mass per DOF;
 *   4. outputs at t(n+1): the accelerations F/mass, the platen reactions.
 * The start-up conversion (ports/common/rig_specimen_coeffs.c) picks the
 * substep so that h omega_max <= 0.15 and h c/m <= 0.5 for every DOF.
 *
 * Q formats (bounds the conversion guarantees, else it refuses):
 *   z, u_i, p_i          mm Q16.16, |.| <= 2^30 (saturated)
 *   theta, phi           mrad Q16.16, |.| <= 2^30
 *   vz, vu_i, pdot_i     mm/s Q16.16, |.| <= 2^30
 *   wth, wph             mrad/s Q16.16, |.| <= 2^30
 *   dv_*                 the last kick, same Q as its velocity
 *   r*                   the drift's rounding carried over, 1/65536 of the
 *                        position's LSB (|r| <= 2^15; rig_specimen.c drift())
 *   x_q28, y_q28         lever arms, m Q3.28, |.| < 8 m (conversion: <= 5 m);
 *                        x theta: Q3.28 * Q16.16 < 2^61, >> 28 -> mm Q16.16;
 *                        z_b,i and zdot_b,i saturated to int32
 *   k_q16, kt_q16        corner spring, tyre: N/mm Q16.16, <= 10^4 N/mm (< 2^30);
 *                        k * (difference of two int32 < 2^32) < 2^62, >> 20
 *                        -> N Q20.12
 *   damper[i]            rig_damper.h, c <= 16 N/(mm/s) (c_q16 <= 2^20); the
 *                        relative velocity saturated to +-2^28 (4.1 m/s), so
 *                        c v < 2^32 N Q16.16 and (c v) ratio < 2^62
 *   f0_q12               static tyre load, N Q20.12 (0..2^31: <= 524 kN)
 *   forces               N Q20.12 in int64 (1/4096 N: a 40 kg wheel's
 *                        acceleration in 6 um/s^2 steps; Q24.8 would be 98);
 *                        each corner's force, each sum, each torque clamped
 *                        to +-2^31 (524 kN, 524 kN m)
 *   torque               N m Q20.12: sum of (x_q28 * F_q12) >> 28, each product
 *                        < 2^62, each term < 2^34
 *   g*_m, g*_shift       velocity step per N (or N m) over h:
 *                        dv (Q16.16) = F (Q20.12) * g_m >> g_shift, 0 < g_m <= 2^30,
 *                        so the product is < 2^61 (g = 16 h 1000/mass)
 *   a*_m, a*_shift       acceleration per N (or N m):
 *                        a (m/s^2 or rad/s^2 Q16.16) = F (Q20.12) * a_m >> a_shift,
 *                        0 < a_m <= 2^30 (a = 16/mass)
 *   h_m, h_shift         h: dx (Q16.16) = v (Q16.16) * h_m >> h_shift, h_m <= 2^30,
 *                        16 <= h_shift <= 62
 *   accel_q16[i]         remote sensor i, m/s^2 Q16.16 (saturated): the
 *                        spindle u''_i (car) or the beam end z'' + x_i theta''
 *                        (+ y_i phi''); body_accel_q16[i] the body corner's
 *   f_platen_q8[i]       reaction on platen i, N Q24.8 (the actuator's force
 *                        format: the Q20.12 force rounded, |.| <= 2^27)
 */
#ifndef RIG_SPECIMEN_H
#define RIG_SPECIMEN_H

#include <stdint.h>

#include "rig_config.h"
#include "rig_damper.h"

/* Corners the model holds (N <= 4). */
#define RIG_SPECIMEN_CORNERS 4

/* The corner damper's largest coefficient, N s/m (c_q16 <= 2^20 above). */
#define RIG_SPECIMEN_DAMPER_MAX_N_S_M 16000

typedef struct rig_specimen_coeffs {
    uint8_t n;        /* corners, 1..RIG_SPECIMEN_CORNERS */
    uint8_t roll_on;  /* 1: the roll DOF (I_x > 0) */
    uint8_t wheel_on; /* 1: car corners (unsprung wheel on a tyre) */
    int32_t x_q28[RIG_SPECIMEN_CORNERS];
    int32_t y_q28[RIG_SPECIMEN_CORNERS];
    int32_t k_q16[RIG_SPECIMEN_CORNERS];
    rig_damper_coeffs_t damper[RIG_SPECIMEN_CORNERS];
    int32_t kt_q16[RIG_SPECIMEN_CORNERS];
    int32_t f0_q12[RIG_SPECIMEN_CORNERS];
    /* velocity steps: heave, pitch, roll, wheels */
    int32_t gz_m, gth_m, gph_m, gu_m[RIG_SPECIMEN_CORNERS];
    uint8_t gz_shift, gth_shift, gph_shift, gu_shift[RIG_SPECIMEN_CORNERS];
    /* accelerations: heave, pitch, roll, wheels */
    int32_t az_m, ath_m, aph_m, au_m[RIG_SPECIMEN_CORNERS];
    uint8_t az_shift, ath_shift, aph_shift, au_shift[RIG_SPECIMEN_CORNERS];
    int32_t h_m;
    uint8_t h_shift;
    uint8_t substeps; /* per tick: h = 1/(rate substeps), the axes' own count */
} rig_specimen_coeffs_t;

typedef struct rig_specimen {
    int32_t z_q16, vz_q16, dvz_q16;
    int32_t th_q16, wth_q16, dwth_q16;
    int32_t ph_q16, wph_q16, dwph_q16;
    int32_t u_q16[RIG_SPECIMEN_CORNERS], vu_q16[RIG_SPECIMEN_CORNERS],
        dvu_q16[RIG_SPECIMEN_CORNERS];
    int32_t rz, rth, rph, ru[RIG_SPECIMEN_CORNERS]; /* drift remainders */
    int32_t accel_q16[RIG_SPECIMEN_CORNERS];
    int32_t body_accel_q16[RIG_SPECIMEN_CORNERS];
    uint32_t liftoff_substeps[RIG_SPECIMEN_CORNERS]; /* per play, saturating */
} rig_specimen_t;

/* At rest in the static equilibrium (every state 0), counters 0. */
void rig_specimen_init(rig_specimen_t *s, const rig_specimen_coeffs_t *c);

/* One substep from the platen positions p (mm Q16.16) and velocities pdot
 * (mm/s Q16.16) at the substep's end (c->n of each); writes the reaction on
 * each platen, N Q24.8, for the actuators' next substep. */
void rig_specimen_substep(rig_specimen_t *s, const rig_specimen_coeffs_t *c, const int32_t p_q16[],
                          const int32_t pdot_q16[], int32_t f_platen_q8[]);

/* Remote sensor at corner i (m/s^2 Q16.16) from the last substep. */
static inline int32_t rig_specimen_accel_q16(const rig_specimen_t *s, unsigned i)
{
    return s->accel_q16[i];
}

#endif /* RIG_SPECIMEN_H */
