/* rig_config.h - compile-time configuration of the firmware core.
 *
 * HARD limits: the largest stroke, velocity and valve command that any plant
 * file, coefficient set or run-time frame may ask for. They are constants of
 * the build; nothing at run time can raise them. A plant file must lie within
 * them, and the software limits (rig_limits.h) lie at or below the plant.
 *
 * Hook: define RIG_CONFIG_HEADER (e.g. -DRIG_CONFIG_HEADER='"board_cfg.h"')
 * to include a header of your own first; every macro below is only a default
 * (#ifndef), so that header may override any of them, RIG_ASSERT included.
 */
#ifndef RIG_CONFIG_H
#define RIG_CONFIG_H

#ifdef RIG_CONFIG_HEADER
#include RIG_CONFIG_HEADER
#endif

/* Total stroke the build allows, mm (the rig travels within +-stroke/2). */
#ifndef RIG_HARD_STROKE_MM
#define RIG_HARD_STROKE_MM 1000
#endif

/* Largest actuator velocity (full-spool velocity of a plant, software
 * velocity limit), mm/s. At most 10000: the plant's coefficient bounds
 * (rig_actuator.h) are proven for that. */
#ifndef RIG_HARD_VELOCITY_MM_S
#define RIG_HARD_VELOCITY_MM_S 10000
#endif

/* Largest software acceleration limit, mm/s^2. */
#ifndef RIG_HARD_ACCEL_MM_S2
#define RIG_HARD_ACCEL_MM_S2 100000000
#endif

/* Largest valve command magnitude, Q1.30 (1 << 30 = full valve command). */
#ifndef RIG_HARD_VALVE_CMD_Q30
#define RIG_HARD_VALVE_CMD_Q30 (1L << 30)
#endif

/* Most coupled axes (actuators) one target runs (plant file `axes`, issue
 * 18's four-poster). A board with room for one drive buffer sets it to 1. */
#ifndef RIG_MAX_AXES
#define RIG_MAX_AXES 4
#endif

/* Assertion on programming errors (never on data). Defaults to assert();
 * a board may map it to a breakpoint or to nothing. */
#ifndef RIG_ASSERT
#include <assert.h>
#define RIG_ASSERT(x) assert(x)
#endif

/* Result of a core call: 0 is OK, failures are negative. */
typedef enum rig_result {
    RIG_OK = 0,
    RIG_ERR_ARG = -1,        /* NULL pointer or nonsensical argument */
    RIG_ERR_RANGE = -2,      /* value outside its accepted range */
    RIG_ERR_ABOVE_HARD = -3, /* above a compile-time hard limit */
    RIG_ERR_ABOVE_PLANT = -4 /* above what the plant itself allows */
} rig_result_t;

#endif /* RIG_CONFIG_H */
