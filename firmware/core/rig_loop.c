/* rig_loop.c - one control tick of the virtual rig (see rig_loop.h).
 *
 * Order within a tick n:
 *   1. the controller uses the LVDT reading taken at the end of tick n-1
 *      (a real controller samples, then computes) and the reference r[n];
 *   2. the valve command u[n] is held over `substeps` plant substeps (exact
 *      ZOH of the linear part; spool limit, specimen and end stops applied
 *      after each substep; with the hydraulic actuator the valve's substep
 *      comes first and the chambers and the piston follow, rig_actuator.h);
 *   3. the LVDT reads the new position with the noise of tick n; that
 *      reading is the response sample of tick n and the next tick's input;
 *      the load cell (if any) reads the specimen force of the same instant.
 */
#include "rig_loop.h"

#include "rig_fixed.h"

void rig_loop_init(rig_loop_t *loop, const rig_coeffs_t *coeffs)
{
    RIG_ASSERT(loop != 0 && coeffs != 0);
    loop->c = coeffs;
    rig_pid_init(&loop->pid, 0, 0);
    rig_valve_init(&loop->valve);
    rig_actuator_init(&loop->act, &coeffs->act);
    loop->meas_mm_q16 = 0;
    loop->ticks = 0u;
}

/* The parts, inline in rig_loop_step (its cost per tick stays as it was) and
 * behind the exported calls. */
static RIG_ALWAYS_INLINE void begin(rig_loop_t *loop, int32_t ref_mm_q16, rig_loop_tick_t *st)
{
    const rig_coeffs_t *c = loop->c;
    st->u_q30 = rig_pid_step(&loop->pid, &c->pid, ref_mm_q16, loop->meas_mm_q16);
    rig_valve_input(&c->valve, st->u_q30, st->bu_valve);
    if (!c->act.hyd.on) {
        rig_actuator_input(&c->act, st->u_q30, st->bu_act);
    }
}

/* One substep of the hydraulic actuator: valve first, so that the flows take
 * the spool halfway through the substep. */
static RIG_ALWAYS_INLINE void substep_hyd(rig_loop_t *loop, const rig_loop_tick_t *st,
                                          int32_t f_ext_q8)
{
    const int32_t xs0 = loop->valve.x_q29;
    rig_valve_step_bu(&loop->valve, &loop->c->valve, st->bu_valve);
    rig_actuator_hyd_step(&loop->act, &loop->c->act, xs0, loop->valve.x_q29, f_ext_q8);
}

/* One substep of the linear actuator: actuator first, so that its rows take
 * the valve state at the substep's start. */
static RIG_ALWAYS_INLINE void substep_linear(rig_loop_t *loop, const rig_loop_tick_t *st,
                                             int32_t f_ext_q8)
{
    rig_actuator_step_bu(&loop->act, &loop->c->act, &loop->valve, st->bu_act, f_ext_q8);
    rig_valve_step_bu(&loop->valve, &loop->c->valve, st->bu_valve);
}

void rig_loop_substep(rig_loop_t *loop, const rig_loop_tick_t *st, int32_t f_ext_q8)
{
    RIG_ASSERT(loop != 0 && st != 0 && loop->c != 0);
    if (loop->c->act.hyd.on) {
        substep_hyd(loop, st, f_ext_q8);
    } else {
        substep_linear(loop, st, f_ext_q8);
    }
}

static RIG_ALWAYS_INLINE void finish(rig_loop_t *loop, uint32_t tick, const rig_loop_tick_t *st,
                                     rig_loop_out_t *out)
{
    const rig_coeffs_t *c = loop->c;
    const int32_t u = st->u_q30;
    const int32_t x = rig_actuator_pos_q16(&loop->act, &c->act);
    loop->meas_mm_q16 = rig_sensor_read(&c->sensor, tick, x);
    out->force_n_q8 = c->load_cell_on
                          ? rig_sensor_read(&c->load_cell, tick,
                                            rig_actuator_specimen_now_q8(&loop->act, &c->act))
                          : 0;
    rig_count(&loop->ticks);
    out->pos_mm_q16 = loop->meas_mm_q16;
    out->true_pos_mm_q16 = x;
    out->vel_mm_s_q16 = rig_actuator_vel_q16(&loop->act, &c->act);
    out->valve_cmd_q30 = u;
}

void rig_loop_begin(rig_loop_t *loop, int32_t ref_mm_q16, rig_loop_tick_t *st)
{
    RIG_ASSERT(loop != 0 && st != 0 && loop->c != 0);
    begin(loop, ref_mm_q16, st);
}

void rig_loop_finish(rig_loop_t *loop, uint32_t tick, const rig_loop_tick_t *st,
                     rig_loop_out_t *out)
{
    RIG_ASSERT(loop != 0 && st != 0 && out != 0 && loop->c != 0);
    finish(loop, tick, st, out);
}

void rig_loop_step(rig_loop_t *loop, uint32_t tick, int32_t ref_mm_q16, rig_loop_out_t *out)
{
    RIG_ASSERT(loop != 0 && out != 0 && loop->c != 0);
    rig_loop_tick_t st; /* the input products, once per tick (u is held) */
    const uint32_t n = rig_loop_substeps(loop);
    begin(loop, ref_mm_q16, &st);
    if (loop->c->act.hyd.on) { /* the actuator's kind chosen once per tick */
        for (uint32_t k = 0; k < n; ++k) {
            substep_hyd(loop, &st, 0);
        }
    } else {
        for (uint32_t k = 0; k < n; ++k) {
            substep_linear(loop, &st, 0);
        }
    }
    finish(loop, tick, &st, out);
}

rig_result_t rig_coeffs_set_gains(rig_coeffs_t *coeffs, const rig_pid_gains_t *gains)
{
    if (coeffs == 0 || gains == 0) {
        return RIG_ERR_ARG;
    }
    rig_pid_coeffs_t pid;
    const rig_result_t r =
        rig_pid_gains_to_coeffs(gains, coeffs->rate_hz, coeffs->v_max_um_s, &pid);
    if (r == RIG_OK) {
        coeffs->pid = pid;
        coeffs->gains = *gains;
    }
    return r;
}

rig_result_t rig_coeffs_set_limits(rig_coeffs_t *coeffs, int32_t stroke_mm_q16,
                                   int32_t velocity_mm_s_q16, int32_t accel_mm_s2)
{
    if (coeffs == 0) {
        return RIG_ERR_ARG;
    }
    return rig_limits_set(&coeffs->limits, stroke_mm_q16, velocity_mm_s_q16, accel_mm_s2,
                          coeffs->rate_hz, &coeffs->plant_limits);
}
