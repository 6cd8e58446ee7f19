/* rig_plant.h - the coefficient set and the state of the virtual rig's loop.
 *
 * rig_coeffs_t is produced ONCE at start-up by the port's conversion
 * (firmware/ports/common/rig_coeffs.c: engineering units -> fixed point; on
 * a board it comes from the header `rigsim --dump-coefficients` prints).
 * Run-time changes go through integer-only helpers of the core (rig_loop.h):
 *   gains:  rig_coeffs_set_gains()  (rig_pid_gains_to_coeffs into coeffs.pid)
 *   limits: rig_coeffs_set_limits() (rig_limits_set into coeffs.limits, with
 *           coeffs.plant_limits, the plant file's limits.*, as the ceiling;
 *           hard limits always apply)
 * A new rate_hz or new plant values need the start-up conversion again.
 * The loop keeps a pointer to the coefficients, so the owner may change them
 * between two rig_loop_step() calls.
 *
 * Q formats of every member are documented in the block headers below.
 */
#ifndef RIG_PLANT_H
#define RIG_PLANT_H

#include <stdint.h>

#include "rig_actuator.h"
#include "rig_config.h"
#include "rig_limits.h"
#include "rig_pid.h"
#include "rig_sensor.h"
#include "rig_valve.h"

/* Largest number of model substeps per control tick: the hydraulic actuator
 * takes h <= RIG_HYD_H_OMEGA / w_oil,max (0.15, rig_params.h): 29 substeps at 250 Hz for
 * mts850.ini, 74 for a single-rod actuator whose cap end holds 25 cm^3 of oil
 * at the stroke end (an oil column of 440 Hz there). */
#define RIG_MAX_SUBSTEPS 128u

typedef struct rig_coeffs {
    uint32_t rate_hz;      /* control and sample tick, Hz */
    uint32_t substeps;     /* plant substeps per tick, 1..RIG_MAX_SUBSTEPS */
    int64_t v_max_um_s;    /* full-spool velocity, um/s (for the gains) */
    rig_pid_gains_t gains; /* the engineering gains coeffs.pid came from */
    rig_pid_coeffs_t pid;
    rig_valve_coeffs_t valve;
    rig_actuator_coeffs_t act;
    rig_sensor_coeffs_t sensor;    /* LVDT, mm Q16.16 */
    rig_sensor_coeffs_t load_cell; /* load cell, N Q24.8 */
    uint8_t load_cell_on;
    rig_limits_t plant_limits; /* the plant file's software limits (limits.* or their
                                   defaults): the ceiling of run-time writes */
    rig_limits_t limits;       /* software limits the target enforces */
    uint32_t heartbeat_timeout_ms;
    uint32_t bus_bitrate; /* bit/s of the target's CAN bus; 0: not known (rig_busload.h) */
} rig_coeffs_t;

typedef struct rig_loop {
    const rig_coeffs_t *c;
    rig_pid_t pid;
    rig_valve_t valve;
    rig_actuator_t act;
    int32_t meas_mm_q16; /* the last LVDT reading (input of the next tick) */
    uint32_t ticks;      /* ticks stepped since init */
} rig_loop_t;

#endif /* RIG_PLANT_H */
