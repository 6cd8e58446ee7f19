/* rig_single_axis.c - see rig_single_axis.h. */
#include "rig_single_axis.h"

#include "rig_axes_coeffs.h"

int rig_single_axis_coeffs(const rig_params_t *p, rig_coeffs_t *c, char *err, size_t errlen)
{
    const double axes = p->v[RIG_P_AXES];
    if (axes > 1.0) {
        return rig_params_fail(err, errlen,
                               "%s:%u: %s: %g axes are parsed, but a single-axis conversion "
                               "takes one (rig_params_to_target takes N)",
                               p->source != NULL ? p->source : "plant", p->line[RIG_P_AXES],
                               rig_param_table[RIG_P_AXES].key, axes);
    }
    if (rig_params_check_coupled(p, err, errlen) != 0) {
        return -1; /* a coupled specimen or a warp on one axis */
    }
    rig_params_t view;
    rig_params_axis_view(p, 1u, &view);
    return rig_params_to_coeffs(&view, c, err, errlen);
}
