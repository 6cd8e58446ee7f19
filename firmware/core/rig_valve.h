/* rig_valve.h - servo-valve spool dynamics (eq. 2-4 of the paper):
 *
 *   x_s/u = K / (1 + (2 zeta/wn) s + (s/wn)^2),   K = 1 (normalised spool)
 *
 * in the normalised state-space form  x' = wn*w,  w' = wn*(K*u - x - 2 zeta w)
 * (w = spool velocity / wn, so both states are O(1)), discretised EXACTLY
 * (zero-order hold on u, matrix exponential computed at start-up by the
 * port's conversion) over one model substep h = 1/(rate * substeps):
 *
 *   [x; w](k+1) = A [x; w](k) + B u(k)   -> row i: a[i] = {A_i0, A_i1, B_i}
 *
 * Spool travel limit (eq. 4, the stiffness jump taken as infinitely stiff):
 * after every substep |x| <= spool_limit, and the spool velocity pointing
 * further out is zeroed. Each substep that touches the limit is counted.
 *
 * Q formats:
 *   u                      Q1.30
 *   x, w                   Q2.29 (|x|,|w| <= 2, saturated there)
 *   a[i][j]                A_ij * 2^(q_i - q_j) with shift[i] fraction bits
 *                          (29 <= shift <= 45, the largest that keeps every
 *                          |entry| of the row <= 2^30: best precision).
 *   spool_limit_q29        Q2.29, 0 < limit <= 1.5
 * Sum of 3 products each < 2^60 in int64: no overflow.
 */
#ifndef RIG_VALVE_H
#define RIG_VALVE_H

#include <stdint.h>

#include "rig_config.h"

#include "rig_fixed.h" /* RIG_STATE_BOUND: |state|, |coefficient| <= 2^30 */

typedef struct rig_valve_coeffs {
    int32_t a[2][3];  /* rows x, w; columns x, w, u */
    uint8_t shift[2]; /* fraction bits of each row's entries */
    int32_t spool_limit_q29;
} rig_valve_coeffs_t;

/* State; limit_hits is a per-play counter (saturating) from rig_valve_init,
 * which the loop calls at every ARM; not reported on the bus. */
typedef struct rig_valve {
    int32_t x_q29;
    int32_t w_q29;
    uint32_t limit_hits; /* per-play: substeps at the spool travel limit */
} rig_valve_t;

void rig_valve_init(rig_valve_t *v);

/* One substep with the valve command u held. */
void rig_valve_step(rig_valve_t *v, const rig_valve_coeffs_t *c, int32_t u_q30);

/* The same split for the loop, which holds u over all substeps of a tick:
 * rig_valve_input() forms the input products B_i * u once per tick (int64,
 * row fraction bits), rig_valve_step_bu() does a substep with them. */
void rig_valve_input(const rig_valve_coeffs_t *c, int32_t u_q30, int64_t bu[2]);
/* (inline: the loop takes it every substep) */
static inline void rig_valve_step_bu(rig_valve_t *v, const rig_valve_coeffs_t *c,
                                     const int64_t bu[2])
{
    const int64_t x0 = v->x_q29, w0 = v->w_q29;
    /* each |product| < 2^60, three terms: no overflow */
    int32_t x = rig_acc_to_state(c->a[0][0] * x0 + c->a[0][1] * w0 + bu[0], c->shift[0]);
    int32_t w = rig_acc_to_state(c->a[1][0] * x0 + c->a[1][1] * w0 + bu[1], c->shift[1]);
    const int32_t lim = c->spool_limit_q29;
    if (x >= lim) {
        x = lim;
        w = (w > 0) ? 0 : w;
        rig_count(&v->limit_hits);
    } else if (x <= -lim) {
        x = -lim;
        w = (w < 0) ? 0 : w;
        rig_count(&v->limit_hits);
    }
    v->x_q29 = x;
    v->w_q29 = w;
}

#endif /* RIG_VALVE_H */
