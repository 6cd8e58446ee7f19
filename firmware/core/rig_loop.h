/* rig_loop.h - the closed position loop of the virtual rig, one tick at a time:
 * PID-FF controller -> servo-valve -> actuator (-> specimen, oil column) -> LVDT.
 *
 * Public Q formats (all int32_t, two's complement):
 *   position, reference    mm    Q16.16  (1 LSB = 1/65536 mm, range +-32768 mm)
 *   velocity               mm/s  Q16.16
 *   valve command          -     Q1.30   (+-1.0 = +-2^30 = full valve command)
 *   force (load cell)      N     Q24.8   (1 LSB = 1/256 N, range +-8.4 MN; the
 *                                         specimen's force on the piston, so
 *                                         a specimen compressed by +x reads < 0)
 * Every other state, coefficient and intermediate is documented where it is
 * declared (rig_plant.h, rig_pid.h, ...).
 */
#ifndef RIG_LOOP_H
#define RIG_LOOP_H

#include <stdint.h>

#include "rig_plant.h" /* rig_coeffs_t, rig_loop_t */

/* One tick's outputs. */
typedef struct rig_loop_out {
    int32_t pos_mm_q16;      /* measured position (LVDT: quantised + noise) */
    int32_t true_pos_mm_q16; /* actuator position before the sensor */
    int32_t vel_mm_s_q16;    /* actuator velocity */
    int32_t valve_cmd_q30;   /* controller output after the +-1 clamp */
    int32_t force_n_q8;      /* load cell reading, N Q24.8 (0 without a load cell) */
} rig_loop_out_t;

/* Resets every state to rest at position 0 with the given coefficients
 * (kept by pointer: they must outlive the loop). */
void rig_loop_init(rig_loop_t *loop, const rig_coeffs_t *coeffs);

/* Advances one control tick. `tick` is the sample index since start (it seeds
 * the sensor noise, so the same tick and inputs give the same outputs bit for
 * bit); `ref_mm_q16` is the position reference for this tick. */
void rig_loop_step(rig_loop_t *loop, uint32_t tick, int32_t ref_mm_q16, rig_loop_out_t *out);

/* The same tick in three parts, for a loop that steps several axes side by
 * side and couples them between substeps: rig_loop_begin (the controller and
 * the input products of the held valve command), rig_loop_substeps(loop)
 * times rig_loop_substep, then rig_loop_finish (the LVDT, the load cell and
 * the outputs). rig_loop_step is exactly that, bit for bit. */
typedef struct rig_loop_tick {
    int32_t u_q30;       /* the tick's valve command, Q1.30 (held over the substeps) */
    int64_t bu_valve[2]; /* input products of the valve's rows (rig_valve_input) */
    int64_t bu_act[4];   /* of the linear actuator's rows (rig_actuator_input; unused
                            with the hydraulic actuator) */
} rig_loop_tick_t;

/* Substeps per tick (coeffs->substeps, 1 if out of 1..RIG_MAX_SUBSTEPS;
 * inline: rig_loop_step takes it every tick). */
static inline uint32_t rig_loop_substeps(const rig_loop_t *loop)
{
    const uint32_t n = loop->c->substeps;
    return (n == 0u || n > RIG_MAX_SUBSTEPS) ? 1u : n;
}
void rig_loop_begin(rig_loop_t *loop, int32_t ref_mm_q16, rig_loop_tick_t *st);
/* One substep with an external force on the piston (the platen), f_ext_q8,
 * N Q24.8, positive in +x, held over the substep: the coupled specimen's
 * reaction (issue 18), computed by the caller between substeps from
 * rig_actuator_pos_q16 / rig_actuator_vel_q16. Any int32 value (|f_ext| <=
 * 2^31, 8.4 MN); rig_loop_step passes 0, which is exact (the hydraulic
 * actuator adds it to its int64 force sum, the linear one skips it). How it
 * enters each actuator: rig_actuator.h, EXTERNAL FORCE. */
void rig_loop_substep(rig_loop_t *loop, const rig_loop_tick_t *st, int32_t f_ext_q8);
void rig_loop_finish(rig_loop_t *loop, uint32_t tick, const rig_loop_tick_t *st,
                     rig_loop_out_t *out);

/* ---- run-time changes of the coefficients (integer only) ---- */

/* Changes the PID-FF gains at run time, integer only (engineering values in
 * nano units, see rig_pid_gains_t). RIG_ERR_RANGE leaves `coeffs` unchanged. */
rig_result_t rig_coeffs_set_gains(rig_coeffs_t *coeffs, const rig_pid_gains_t *gains);

/* Changes the software limits at run time (Q formats of rig_limits.h): never
 * above coeffs->plant_limits, the plant file's limits.* (RIG_ERR_ABOVE_PLANT), nor the hard limits
 * (RIG_ERR_ABOVE_HARD); on error `coeffs` is unchanged. */
rig_result_t rig_coeffs_set_limits(rig_coeffs_t *coeffs, int32_t stroke_mm_q16,
                                   int32_t velocity_mm_s_q16, int32_t accel_mm_s2);

#endif /* RIG_LOOP_H */
