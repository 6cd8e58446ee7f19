/* rig_single_axis.h - the plant file of one axis (rigsim's single-axis paths,
 * rigtarget through rig_params_to_target, and the board through rigsim
 * --dump-coefficients) converted to its coefficients: axis 1's view of the
 * parameters (rig_params_axis_view, so axis1.<key> overrides apply) through
 * the one start-up conversion (rig_params_to_coeffs). A plant file with
 * `axes` > 1 is refused here: rig_params_to_target (rig_axes_coeffs.h) takes
 * it to rig_params_to_axes.
 */
#ifndef RIG_SINGLE_AXIS_H
#define RIG_SINGLE_AXIS_H

#include <stddef.h>

#include "rig_coeffs.h"

/* 0, or -1 with a message naming the file and line (of `axes` when it is
 * above 1, else of the key rig_params_to_coeffs names); callers exit 2. */
int rig_single_axis_coeffs(const rig_params_t *p, rig_coeffs_t *c, char *err, size_t errlen);

#endif /* RIG_SINGLE_AXIS_H */
