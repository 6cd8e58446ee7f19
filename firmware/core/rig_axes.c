/* rig_axes.c - N axes coupled through a specimen at one tick (rig_axes.h). */
#include "rig_axes.h"

#include <stddef.h>

#include "rig_actuator.h"

/* rig_axes_step indexes the specimen's corners by axis */
typedef char rig_axes_fit_the_corners[(RIG_MAX_AXES <= RIG_SPECIMEN_CORNERS) ? 1 : -1];

void rig_axes_coeffs_single(rig_axes_coeffs_t *ac, const rig_coeffs_t *c)
{
    unsigned char *b = (unsigned char *)ac;
    size_t k;
    RIG_ASSERT(ac != 0 && c != 0);
    for (k = 0u; k < sizeof *ac; ++k) { /* every other field 0: no specimen, no warp */
        b[k] = 0u;
    }
    ac->n = 1u;
    ac->axis[0] = *c;
}

rig_result_t rig_axes_check(const rig_axes_coeffs_t *c)
{
    unsigned a;
    if (c == 0 || c->n < 1u || c->n > (unsigned)RIG_MAX_AXES) {
        return RIG_ERR_ARG;
    }
    if (c->coupled && (RIG_MAX_AXES == 1)) {
        return RIG_ERR_ARG; /* a coupled specimen needs two axes or more */
    }
    if (c->coupled) {
        /* one corner per axis, and the specimen steps with the axes' h */
        if (c->spec.n != c->n || c->spec.substeps != c->axis[0].substeps) {
            return RIG_ERR_ARG;
        }
        for (a = 1u; a < c->n; ++a) {
            if (c->axis[a].substeps != c->axis[0].substeps) {
                return RIG_ERR_ARG;
            }
        }
    }
    return RIG_OK;
}

void rig_axes_init(rig_axes_t *m, const rig_axes_coeffs_t *c)
{
    unsigned a;
    RIG_ASSERT(m != 0 && rig_axes_check(c) == RIG_OK);
    m->c = c;
    for (a = 0u; a < (unsigned)RIG_MAX_AXES; ++a) {
        if (a < c->n) {
            rig_loop_init(&m->loop[a], &c->axis[a]);
        }
        m->f_platen_q8[a] = 0;
    }
#if RIG_MAX_AXES > 1
    if (c->coupled) {
        rig_specimen_init(&m->spec, &c->spec);
    }
#endif
}

void rig_axes_step(rig_axes_t *m, uint32_t tick, const int32_t ref_mm_q16[], rig_axes_out_t *out)
{
    const rig_axes_coeffs_t *c = m->c;
    const unsigned n = (RIG_MAX_AXES == 1) ? 1u : (unsigned)c->n; /* the board folds the loops */
    unsigned a;
    if (!c->coupled) {
        for (a = 0u; a < n; ++a) {
            rig_loop_step(&m->loop[a], tick, ref_mm_q16[a], &out->axis[a]);
            out->accel_q16[a] = 0;
            out->f_platen_q8[a] = 0;
        }
        return;
    }
#if RIG_MAX_AXES > 1 /* a coupled specimen needs two axes (rig_axes_check) */
    unsigned k;
    rig_loop_tick_t st[RIG_MAX_AXES];
    int32_t p[RIG_SPECIMEN_CORNERS], pdot[RIG_SPECIMEN_CORNERS];
    const uint32_t substeps = rig_loop_substeps(&m->loop[0]);
    for (a = 0u; a < n; ++a) {
        rig_loop_begin(&m->loop[a], ref_mm_q16[a], &st[a]);
    }
    for (k = 0u; k < substeps; ++k) {
        for (a = 0u; a < n; ++a) {
            rig_loop_substep(&m->loop[a], &st[a], m->f_platen_q8[a]);
            p[a] = rig_actuator_pos_q16(&m->loop[a].act, &c->axis[a].act);
            pdot[a] = rig_actuator_vel_q16(&m->loop[a].act, &c->axis[a].act);
        }
        rig_specimen_substep(&m->spec, &c->spec, p, pdot, m->f_platen_q8);
    }
    for (a = 0u; a < n; ++a) {
        rig_loop_finish(&m->loop[a], tick, &st[a], &out->axis[a]);
        out->accel_q16[a] =
            rig_sensor_read(&c->accel[a], tick, rig_specimen_accel_q16(&m->spec, a));
        out->f_platen_q8[a] = m->f_platen_q8[a];
    }
#endif
}
