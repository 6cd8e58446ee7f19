/* rig_valve.c - servo-valve spool model (see rig_valve.h). */
#include "rig_valve.h"

#include "rig_fixed.h"

void rig_valve_init(rig_valve_t *v)
{
    RIG_ASSERT(v != 0);
    v->x_q29 = 0;
    v->w_q29 = 0;
    v->limit_hits = 0u;
}

void rig_valve_input(const rig_valve_coeffs_t *c, int32_t u_q30, int64_t bu[2])
{
    bu[0] = (int64_t)c->a[0][2] * u_q30;
    bu[1] = (int64_t)c->a[1][2] * u_q30;
}

void rig_valve_step(rig_valve_t *v, const rig_valve_coeffs_t *c, int32_t u_q30)
{
    int64_t bu[2];
    rig_valve_input(c, u_q30, bu);
    rig_valve_step_bu(v, c, bu);
}
