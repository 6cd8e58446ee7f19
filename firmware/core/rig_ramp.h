/* rig_ramp.h - the safe ramp's deceleration of 1..N axes to a hold in the
 * same tick (can_dbc/PROTOCOL.md, "Safe ramp"). Pure: no target state, no I/O.
 *
 * Units and Q formats: positions mm Q32.32 (int64), steps (the reference's
 * change per tick) mm/tick Q32.32, decelerations mm/tick^2 Q32.32. Bounds:
 * |pos| <= the software half stroke <= 2^9 mm (2^41 in Q32.32), |step| <=
 * the velocity limit's step (<= 40 mm/tick, < 2^38), so every sum below fits
 * int64 with room. Tick counts are int64: T = ceil(|s0| / a) <= 2^38 (a step
 * of 2^38 at the smallest deceleration, 1 LSB/tick^2), and the Bresenham sums
 * stay below 2 T < 2^39.
 *
 * The rule. Axis a starts with step s0_a and may decelerate by at most a_a
 * per tick. Alone it would stop after T_a = ceil(|s0_a| / a_a) ticks. All
 * axes stop together at T = max T_a:
 *   - the lead axis (the first with T_a = T) runs the single-axis recurrence
 *     s -= a (the last decrement partial), which is today's ramp, unchanged;
 *   - every other axis decelerates uniformly over T ticks: s -= q_a each
 *     tick, q_a = floor(|s0_a| / T), plus one LSB on rem_a = |s0_a| - q_a T
 *     of the T ticks (Bresenham), so its step is exactly 0 at tick T and
 *     nonzero before. Its decrement is <= ceil(|s0_a| / T) <= a_a, so no axis
 *     exceeds its deceleration limit.
 * So with N = 1 the ramp is the single-axis ramp bit for bit, and with N > 1
 * every moving axis keeps moving until tick T and no axis moves after it.
 * The steps of all axes stay nearly proportional (s_a(k) ~ s0_a (1 - k/T)
 * for the uniform ones), so the platens continue along the direction of the
 * last motion while they stop: a differential displacement (warp) grows by
 * at most about sum |w_a s0_a| (T + 1) / 2 over the ramp.
 * An axis that would leave its software stroke is clamped to it, and then
 * every axis's step is set to 0 in that tick: they stop together (the
 * deceleration limit yields to the stroke, as in the single-axis ramp). */
#ifndef RIG_RAMP_H
#define RIG_RAMP_H

#include <stdbool.h>
#include <stdint.h>

#include "rig_config.h"

typedef struct rig_ramp_axis {
    int64_t pos_q32;  /* reference, mm Q32.32 */
    int64_t step_q32; /* the last tick's step, mm/tick Q32.32 */
    int64_t dec_q32;  /* lead: a_a; others: q_a (mm/tick^2 Q32.32, >= 0) */
    int64_t rem_q32;  /* others: rem_a, in [0, T) */
    int64_t err_q32;  /* others: the Bresenham accumulator, in [0, T) */
    bool lead;        /* runs the single-axis recurrence */
} rig_ramp_axis_t;

typedef struct rig_ramps {
    rig_ramp_axis_t ax[RIG_MAX_AXES];
    unsigned n;    /* axes, 1..RIG_MAX_AXES */
    int64_t ticks; /* T: ticks until every step is 0 (0: already still) */
    int64_t done;  /* ticks run since the start */
} rig_ramps_t;

/* Starts the ramp of n axes (1 <= n <= RIG_MAX_AXES) at positions pos_q32[a]
 * with steps s0_q32[a] and deceleration limits amax_q32[a] >= 1 (mm/tick^2
 * Q32.32). */
void rig_ramps_start(rig_ramps_t *r, unsigned n, const int64_t pos_q32[], const int64_t s0_q32[],
                     const int64_t amax_q32[]);

/* One tick: every axis's step decelerates as above and its position moves
 * by it; an axis beyond +-half_q32[a] (mm Q32.32, > 0) is clamped there and
 * every step is set to 0. Returns true when every step is 0 after it. */
bool rig_ramps_tick(rig_ramps_t *r, const int64_t half_q32[]);

#endif /* RIG_RAMP_H */
