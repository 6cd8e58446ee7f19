/* rig_ramp.c - the safe ramp: the deceleration of 1..N axes to a hold in the
 * same tick (rig_ramp.h), and the target's ramp built on it (see
 * rig_target_internal.h and can_dbc/PROTOCOL.md): from the last reference and
 * velocity, decelerate at LIMIT_ACCELERATION to a hold inside the software
 * stroke. Position and step are mm Q32.32 (int64), so that an acceleration
 * below one Q16.16 LSB per tick^2 still decelerates. */
#include "rig_ramp.h"

#include "rig_fixed.h"
#include "rig_target_internal.h"

static int64_t abs64(int64_t v)
{
    return (v < 0) ? -v : v;
}

void rig_ramps_start(rig_ramps_t *r, unsigned n, const int64_t pos_q32[], const int64_t s0_q32[],
                     const int64_t amax_q32[])
{
    unsigned a;
    unsigned lead = 0u;
    int64_t t_max = 0;
    RIG_ASSERT(r != 0 && n >= 1u && n <= (unsigned)RIG_MAX_AXES);
    r->n = n;
    r->done = 0;
    for (a = 0u; a < n; ++a) {
        RIG_ASSERT(amax_q32[a] >= 1);
        /* T_a = ceil(|s0| / a): |s0| < 2^38, so the sum cannot overflow */
        const int64_t t_a = (abs64(s0_q32[a]) + amax_q32[a] - 1) / amax_q32[a];
        if (t_a > t_max) {
            t_max = t_a;
            lead = a;
        }
    }
    r->ticks = t_max;
    for (a = 0u; a < n; ++a) {
        rig_ramp_axis_t *x = &r->ax[a];
        x->pos_q32 = pos_q32[a];
        x->step_q32 = s0_q32[a];
        x->err_q32 = 0;
        x->lead = (a == lead);
        if (x->lead || t_max == 0) {
            x->dec_q32 = amax_q32[a];
            x->rem_q32 = 0;
        } else {
            x->dec_q32 = abs64(s0_q32[a]) / t_max;
            x->rem_q32 = abs64(s0_q32[a]) - x->dec_q32 * t_max;
        }
    }
}

/* The lead axis: the single-axis recurrence, s -= a towards 0 (partial last). */
static int64_t lead_step(const rig_ramp_axis_t *x)
{
    const int64_t s = x->step_q32, d = x->dec_q32;
    return (s > d) ? (s - d) : ((s < -d) ? (s + d) : 0);
}

/* Another axis: |s| -= q, plus one LSB on rem of the T ticks. */
static int64_t uniform_step(rig_ramp_axis_t *x, int64_t ticks)
{
    int64_t d = x->dec_q32;
    int64_t m = abs64(x->step_q32);
    x->err_q32 += x->rem_q32;
    if (x->err_q32 >= ticks) {
        x->err_q32 -= ticks;
        ++d;
    }
    m = (m > d) ? (m - d) : 0;
    return (x->step_q32 < 0) ? -m : m;
}

bool rig_ramps_tick(rig_ramps_t *r, const int64_t half_q32[])
{
    unsigned a;
    bool clamped = false;
    bool still = true;
    for (a = 0u; a < r->n; ++a) {
        rig_ramp_axis_t *x = &r->ax[a];
        /* one axis (the board): always the lead, the uniform path folds away */
        const int64_t s =
            ((RIG_MAX_AXES == 1) || x->lead) ? lead_step(x) : uniform_step(x, r->ticks);
        x->pos_q32 += s;
        x->step_q32 = s;
        if ((x->pos_q32 > half_q32[a]) || (x->pos_q32 < -half_q32[a])) {
            x->pos_q32 = rig_clamp_s64(x->pos_q32, -half_q32[a], half_q32[a]);
            clamped = true;
        }
    }
    if (r->done < r->ticks) {
        ++r->done;
    }
    for (a = 0u; a < r->n; ++a) {
        if (clamped) {
            r->ax[a].step_q32 = 0; /* a stop together at the stroke */
        }
        still = still && (r->ax[a].step_q32 == 0);
    }
    if (clamped) {
        r->ticks = r->done;
    }
    return still;
}

/* axis a's velocity limit (mm/s Q16) / rate -> mm per tick Q32, rounded down, >= 1 LSB */
static int64_t rig_ramp_vmax_step_q32(const rig_coeffs_t *c)
{
    int64_t v = ((int64_t)c->limits.velocity_mm_s_q16 * 65536) / (int64_t)c->rate_hz;
    return (v < 1) ? 1 : v;
}

/* axis a's acceleration limit (mm/s^2) / rate^2 -> mm per tick^2 Q32, rounded down, >= 1 LSB */
static int64_t rig_ramp_amax_dstep_q32(const rig_coeffs_t *c)
{
    int64_t r = (int64_t)c->rate_hz;
    int64_t a = ((int64_t)c->limits.accel_mm_s2 * ((int64_t)1 << 32)) / (r * r);
    return (a < 1) ? 1 : a;
}

void rig_ramp_start(rig_target_t *t)
{
    int64_t pos[RIG_MAX_AXES], s0[RIG_MAX_AXES], amax[RIG_MAX_AXES];
    unsigned a;
    for (a = 0u; a < RIG_TARGET_N(t); ++a) {
        const rig_coeffs_t *c = &t->ac.axis[a];
        const rig_target_axis_t *x = &t->ax[a];
        const int64_t vmax = rig_ramp_vmax_step_q32(c);
        pos[a] = (int64_t)x->ref_q16 * 65536;
        s0[a] = rig_clamp_s64(((int64_t)x->ref_q16 - x->prev_ref_q16) * 65536, -vmax, vmax);
        amax[a] = rig_ramp_amax_dstep_q32(c);
    }
    t->ramping = true;
    t->settle_ticks = 0u;
    /* LIMIT_ACCELERATION cannot change while ramping (parameter writes are
     * BUSY then), so the decelerations taken here hold for the whole ramp */
    rig_ramps_start(&t->ramp, RIG_TARGET_N(t), pos, s0, amax);
}

void rig_ramp_tick(rig_target_t *t)
{
    int64_t half[RIG_MAX_AXES];
    int32_t ref[RIG_MAX_AXES];
    const uint32_t settle = (rig_target_rate_hz(t) * RIG_TARGET_SETTLE_MS) / 1000u;
    unsigned a;
    bool still;
    for (a = 0u; a < RIG_TARGET_N(t); ++a) {
        half[a] = (int64_t)t->ac.axis[a].limits.half_stroke_mm_q16 * 65536;
    }
    still = rig_ramps_tick(&t->ramp, half);
    for (a = 0u; a < RIG_TARGET_N(t); ++a) {
        ref[a] = rig_sat_s32(rig_rshift_round(t->ramp.ax[a].pos_q32, 16u));
    }
    rig_target_step_loop(t, ref);
    if (still) {
        ++t->settle_ticks;
        if (t->settle_ticks >= settle) {
            t->ramping = false;
            rig_target_flush(t);
            rig_target_send_status_frame(t); /* RAMPING 0: the rig is at rest */
        }
    }
}
