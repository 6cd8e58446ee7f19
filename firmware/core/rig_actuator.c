/* rig_actuator.c - actuator (linear or hydraulic), oil column, specimen, end
 * stops (see rig_actuator.h). */
#include "rig_actuator.h"

#include "rig_fixed.h"

void rig_actuator_init(rig_actuator_t *a, const rig_actuator_coeffs_t *c)
{
    RIG_ASSERT(a != 0 && c != 0);
    a->v_q16 = 0;
    a->x_q16 = 0;
    a->d_q22 = 0;
    a->wd_q22 = 0;
    rig_hyd_init(&a->hyd, &c->hyd);
    a->end_stop_hits = 0u;
}

int64_t rig_actuator_specimen_force_q16(const rig_actuator_coeffs_t *c, int32_t v_q16)
{
    return c->specimen_on ? -rig_damper_force_q16(&c->damper, v_q16) : 0;
}

void rig_actuator_input(const rig_actuator_coeffs_t *c, int32_t u_q30, int64_t bu[4])
{
    bu[RIG_ACT_V] = (int64_t)c->v_row[3] * u_q30;
    bu[RIG_ACT_X] = (int64_t)c->x_row[3] * u_q30;
    bu[RIG_ACT_D] = (int64_t)c->d_row[5] * u_q30;
    bu[RIG_ACT_WD] = (int64_t)c->wd_row[5] * u_q30;
}

void rig_actuator_step(rig_actuator_t *a, const rig_actuator_coeffs_t *c, const rig_valve_t *valve,
                       int32_t u_q30)
{
    int64_t bu[4];
    rig_actuator_input(c, u_q30, bu);
    rig_actuator_step_bu(a, c, valve, bu, 0);
}

/* state + f * m >> shift, saturated to +-RIG_STATE_BOUND: |f| <= 2^31 N Q24.8
 * and |m| <= 2^30, so the product is < 2^61. */
static int32_t add_force(int32_t state, int32_t f_q8, int32_t m, uint8_t shift)
{
    return (int32_t)rig_clamp_s64((int64_t)state + rig_rshift_round((int64_t)f_q8 * m, shift),
                                  -(int64_t)RIG_STATE_BOUND, (int64_t)RIG_STATE_BOUND);
}

void rig_actuator_step_bu(rig_actuator_t *a, const rig_actuator_coeffs_t *c,
                          const rig_valve_t *valve, const int64_t bu[4], int32_t f_ext_q8)
{
    /* rows of the exact ZOH; every |product| < 2^60 and <= 6 terms per row */
    const int64_t xs = valve->x_q29, ws = valve->w_q29, v0 = a->v_q16;
    int32_t v =
        rig_acc_to_state(c->v_row[0] * xs + c->v_row[1] * ws + c->v_row[2] * v0 + bu[RIG_ACT_V],
                         c->shift[RIG_ACT_V]);
    int32_t x = (int32_t)rig_clamp_s64(
        (int64_t)a->x_q16 +
            rig_acc_to_state(c->x_row[0] * xs + c->x_row[1] * ws + c->x_row[2] * v0 + bu[RIG_ACT_X],
                             c->shift[RIG_ACT_X]),
        -(int64_t)RIG_STATE_BOUND, (int64_t)RIG_STATE_BOUND);
    if (c->oil_on) {
        const int64_t d0 = a->d_q22, wd0 = a->wd_q22;
        a->d_q22 = rig_acc_to_state(c->d_row[0] * xs + c->d_row[1] * ws + c->d_row[2] * v0 +
                                        c->d_row[3] * d0 + c->d_row[4] * wd0 + bu[RIG_ACT_D],
                                    c->shift[RIG_ACT_D]);
        a->wd_q22 = rig_acc_to_state(c->wd_row[0] * xs + c->wd_row[1] * ws + c->wd_row[2] * v0 +
                                         c->wd_row[3] * d0 + c->wd_row[4] * wd0 + bu[RIG_ACT_WD],
                                     c->shift[RIG_ACT_WD]);
    }
    if (f_ext_q8 != 0) { /* the held external force's ZOH (rig_actuator.h) */
        v = add_force(v, f_ext_q8, c->gx_m[RIG_ACT_V], c->gx_shift[RIG_ACT_V]);
        x = add_force(x, f_ext_q8, c->gx_m[RIG_ACT_X], c->gx_shift[RIG_ACT_X]);
    }
    if (c->specimen_on) {
        const unsigned i = rig_damper_region(&c->damper, v);
        v = rig_sat_s32(rig_rshift_round(((int64_t)v - c->spec_dv_q16[i]) * c->spec_g_q30[i], 30));
    }
    if (c->end_stops_on) {
        const int32_t h = c->half_stroke_q16;
        int hit = 0;
        if (x >= h) {
            x = h;
            v = (v > 0) ? 0 : v;
            hit = 1;
        } else if (x <= -h) {
            x = -h;
            v = (v < 0) ? 0 : v;
            hit = 1;
        }
        if (c->oil_on) {
            const int64_t xm = (int64_t)x + rig_rshift_round(a->d_q22, 6);
            if (xm > h || xm < -h) {
                /* |h - x| <= 2^23 here (|x| <= h <= 2^25), so x64 fits Q10.22 */
                a->d_q22 = (int32_t)((((xm > h) ? (int64_t)h : -(int64_t)h) - x) * 64);
                a->wd_q22 = 0;
                hit = 1;
            }
        }
        if (hit) {
            rig_count(&a->end_stop_hits);
        }
    }
    a->v_q16 = v;
    a->x_q16 = x;
}

int32_t rig_actuator_pos_q16(const rig_actuator_t *a, const rig_actuator_coeffs_t *c)
{
    return c->oil_on ? rig_sat_s32((int64_t)a->x_q16 + rig_rshift_round(a->d_q22, 6)) : a->x_q16;
}

int32_t rig_actuator_vel_q16(const rig_actuator_t *a, const rig_actuator_coeffs_t *c)
{
    if (!c->oil_on) {
        return a->v_q16;
    }
    /* v_mass = v + wo * wd: (rad/s Q16.16) * (mm Q10.22) >> 22 */
    return rig_sat_s32((int64_t)a->v_q16 + rig_rshift_round((int64_t)c->oil_w_q16 * a->wd_q22, 22));
}

int32_t rig_actuator_specimen_now_q8(const rig_actuator_t *a, const rig_actuator_coeffs_t *c)
{
    const int64_t damper = rig_rshift_round(rig_actuator_specimen_force_q16(c, a->v_q16), 8);
    const int64_t spring = rig_rshift_round((int64_t)c->spring_q16 * a->x_q16, 24);
    return rig_sat_s32(damper - spring);
}

#define FORCE_BOUND ((int64_t)INT32_MAX)

void rig_actuator_hyd_step(rig_actuator_t *a, const rig_actuator_coeffs_t *c, int32_t xs0_q29,
                           int32_t xs1_q29, int32_t f_ext_q8)
{
    /* 1. velocity of the next half substep from the forces now (the
     * external force held over the substep among them) */
    const int32_t v0 = a->v_q16, x0 = a->x_q16;
    int64_t f = rig_hyd_force_q8(&a->hyd, &c->hyd) + rig_friction_force_q8(&c->fric, v0) -
                rig_rshift_round((int64_t)c->spring_q16 * x0, 24);
    f += f_ext_q8;
    unsigned r = rig_friction_in_band(&c->fric, v0);
    if (c->specimen_on) {
        f += rig_rshift_round(rig_actuator_specimen_force_q16(c, v0), 8);
        r += 2u * rig_damper_region(&c->damper, v0);
    }
    f = rig_clamp_s64(f, -FORCE_BOUND, FORCE_BOUND);
    int32_t v =
        (int32_t)rig_clamp_s64((int64_t)v0 + rig_rshift_round(f * c->gv_m[r], c->gv_shift[r]),
                               -(int64_t)RIG_STATE_BOUND, (int64_t)RIG_STATE_BOUND);
    /* 2. position, end stops */
    int32_t x =
        (int32_t)rig_clamp_s64((int64_t)x0 + rig_rshift_round((int64_t)v * c->h_m, c->h_shift),
                               -(int64_t)RIG_STATE_BOUND, (int64_t)RIG_STATE_BOUND);
    if (c->end_stops_on) {
        const int32_t h = c->half_stroke_q16;
        if (x >= h || x <= -h) {
            x = (x >= h) ? h : -h;
            v = ((x > 0 && v > 0) || (x < 0 && v < 0)) ? 0 : v;
            rig_count(&a->end_stop_hits);
        }
    }
    a->v_q16 = v;
    a->x_q16 = x;
    /* 3. pressures with the spool and the piston halfway */
    const int32_t xs_mid = (int32_t)rig_rshift_round((int64_t)xs0_q29 + xs1_q29, 1);
    const int32_t x_mid = (int32_t)rig_rshift_round((int64_t)x0 + x, 1);
    rig_hyd_step(&a->hyd, &c->hyd, xs_mid, v, x_mid);
}
