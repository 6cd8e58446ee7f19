/* rig_axes_coeffs.h - a plant file of 1..RIG_MAX_AXES axes converted to the
 * N-axis loop's coefficients (rig_axes.h): start-up only, in double (ports).
 *
 * Per axis: its view of the parameters (rig_params_axis_view) through the one
 * single-axis conversion (rig_params_to_coeffs), unchanged. With a coupled
 * specimen (specimen.body_kg > 0) the axis's own specimen.spring_n_mm,
 * compression/rebound_n_s_m and blowoff_* are the corner's spring and damper
 * (rig_specimen_coeffs.h) and the axis itself has no specimen (they are reset
 * to their defaults in the view it is converted from); the platen mass of
 * the specimen's substep rule is the axis's actuator.moving_mass_kg; every
 * axis and the specimen run the largest substep count any of them needs
 * (the axes are converted again at it). Without a coupled specimen each axis
 * keeps its own substeps and one axis is the single-axis rig.
 *
 * Each corner gives its lever arm as axisN.specimen.x_m (a shared
 * specimen.x_m would put every corner at one x: no pitch stiffness); y_m,
 * unsprung_kg, tyre_n_mm and the corner spring/damper may be shared.
 * The remote accelerometers: specimen.accel_* on m/s^2 Q16.16, axis N's seed
 * specimen.accel_seed + N - 1. The warp limit: limits.warp_mm and each
 * axis's limits.warp_weight.
 *
 * The worst-case bus load of the N axes' drive and response streams is
 * checked against target.bus_bitrate (rig_busload.h), as rig_params_to_coeffs
 * checks one axis's.
 */
#ifndef RIG_AXES_COEFFS_H
#define RIG_AXES_COEFFS_H

#include <stddef.h>

#include "rig_axes.h"
#include "rig_params.h"

/* The keys of the coupled specimen and the warp limit against `axes` and
 * each other (no conversion): a key with no effect (a specimen key without
 * specimen.body_kg, a weight without limits.warp_mm), a coupled specimen or
 * a warp on one axis, and the corners' kinds and values. 0, or -1 with
 * "<file>:<line>: <key>: <problem>" (the key as it is to be written,
 * axisN.<key> for a corner's; the line of specimen.body_kg when the key is
 * not in the file). rig_single_axis_coeffs runs it too. */
int rig_params_check_coupled(const rig_params_t *p, char *err, size_t errlen);

/* The N-axis coefficients. 0, or -1 with a message as above (or as
 * rig_params_to_coeffs's for an axis's own keys). */
int rig_params_to_axes(const rig_params_t *p, rig_axes_coeffs_t *c, char *err, size_t errlen);

/* A target's coefficients from any plant file: one axis through
 * rig_single_axis_coeffs (its messages, bit for bit today's coefficients),
 * wrapped as one uncoupled axis (rig_axes_coeffs_single); `axes` > 1 through
 * rig_params_to_axes. 0, or -1 with the message. */
int rig_params_to_target(const rig_params_t *p, rig_axes_coeffs_t *c, char *err, size_t errlen);

#endif /* RIG_AXES_COEFFS_H */
