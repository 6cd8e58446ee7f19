/* rig_axes.h - 1..RIG_MAX_AXES axes at one tick, coupled through a specimen
 * (issue #18): each axis is today's loop (rig_loop.h: PID-FF, valve,
 * actuator, LVDT), and a coupled specimen (rig_specimen.h: a beam or a car
 * on the platens) pushes back on every platen.
 *
 * Order within a tick (every axis takes the same substeps, h = 1/(rate S)):
 *   1. rig_loop_begin on every axis (the controller, the held valve command);
 *   2. S times: every axis substeps with its platen force held from the
 *      specimen's last substep (rig_loop_substep's f_ext), then the specimen
 *      substeps from the platens' new positions and velocities and writes the
 *      forces for the next one (the actuators' and the specimen's steps are
 *      staggered, as the hydraulic actuator's piston and chambers are);
 *   3. rig_loop_finish on every axis (the LVDT, the outputs), and the remote
 *      sensors: the specimen's corner accelerations of the last substep
 *      through rig_sensor_read (c->accel[a]: noise, quantisation), as the
 *      LVDT reads the position.
 * Without a coupled specimen (c->coupled == 0) each axis runs rig_loop_step
 * unchanged, so one axis is today's rig bit for bit.
 *
 * Q formats: as rig_loop.h (positions mm Q16.16, valve Q1.30, forces N Q24.8)
 * and rig_specimen.h (accelerations m/s^2 Q16.16).
 */
#ifndef RIG_AXES_H
#define RIG_AXES_H

#include <stdint.h>

#include "rig_config.h"
#include "rig_loop.h"
#include "rig_sensor.h"
#include "rig_specimen.h"

typedef struct rig_axes_coeffs {
    uint8_t n;       /* axes, 1..RIG_MAX_AXES */
    uint8_t coupled; /* 1: spec couples the axes (spec.n == n, one corner each) */
    rig_coeffs_t axis[RIG_MAX_AXES];
    rig_specimen_coeffs_t spec;
    /* the warp limit (rig_warp.h): weights Q8.24, bound mm Q16.16 (0: off);
     * applied to the references by the target, not by rig_axes_step */
    int32_t warp_w_q24[RIG_MAX_AXES];
    int32_t warp_max_q16;
    /* each corner's remote sensor (coupled only), on m/s^2 Q16.16 */
    rig_sensor_coeffs_t accel[RIG_MAX_AXES];
} rig_axes_coeffs_t;

typedef struct rig_axes {
    const rig_axes_coeffs_t *c;
    rig_loop_t loop[RIG_MAX_AXES];
    rig_specimen_t spec;
    int32_t f_platen_q8[RIG_MAX_AXES]; /* the specimen's reaction, held over a substep */
} rig_axes_t;

typedef struct rig_axes_out {
    rig_loop_out_t axis[RIG_MAX_AXES];
    int32_t accel_q16[RIG_MAX_AXES];   /* remote sensor reading of each corner, m/s^2 Q16.16
                                        (0 uncoupled) */
    int32_t f_platen_q8[RIG_MAX_AXES]; /* the specimen's force on each platen, N Q24.8 */
} rig_axes_out_t;

/* One uncoupled axis of coefficients c, the rest zero (a single-axis program
 * and the board, RIG_MAX_AXES 1). */
void rig_axes_coeffs_single(rig_axes_coeffs_t *ac, const rig_coeffs_t *c);

/* Checks the coefficients (n in range; coupled: spec.n == n and every axis
 * with the same substeps, and RIG_MAX_AXES > 1: a build of one axis has no
 * coupled specimen): RIG_OK or RIG_ERR_ARG. */
rig_result_t rig_axes_check(const rig_axes_coeffs_t *c);

/* Every axis and the specimen at rest (coefficients kept by pointer; they
 * must pass rig_axes_check). */
void rig_axes_init(rig_axes_t *m, const rig_axes_coeffs_t *c);

/* One tick: ref_mm_q16[a] is axis a's position reference, tick the sample
 * index (it seeds each axis's sensor noise, as rig_loop_step). */
void rig_axes_step(rig_axes_t *m, uint32_t tick, const int32_t ref_mm_q16[], rig_axes_out_t *out);

#endif /* RIG_AXES_H */
