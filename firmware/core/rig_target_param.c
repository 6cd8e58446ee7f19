/* rig_target_param.c - the parameter protocol of the target: RIG_PARAM_REQUEST
 * in, one RIG_PARAM_ACK out (can_dbc/PROTOCOL.md). The table of
 * rig_proto_params.h gives every parameter's id, access and range; this file
 * adds how each is read and written. A write is never clamped: outside its
 * range, or refused by the core (a software limit above the plant file's, a
 * gain that does not fit its Q format at this rate, a rate or stream the bus
 * of a known target.bus_bitrate cannot carry, rig_busload.h), it answers
 * OUT_OF_RANGE and changes nothing.
 *
 * Wire units: gains nano units (1e-9), stroke, velocity and warp milli units
 * (um, um/s), acceleration mm/s^2, rate Hz, timeout ms.
 *
 * Axes (protocol 3): a per-axis parameter (scope AX) is the request's AXIS's;
 * an AXIS the target does not have, or a shared parameter's AXIS other than
 * 0, answers BAD_AXIS with the value 0 and changes nothing. LIMIT_WARP needs
 * 2 axes or more and a plant file with limits.warp_mm, STREAM_ACCEL = 1 a
 * coupled specimen's sensors (else UNSUPPORTED).
 */
#include <stddef.h>

#include "rig_fixed.h"
#include "rig_target_internal.h"

/* Getters and setters take the 0-based axis: the request's AXIS for a
 * per-axis parameter, 0 for a shared one. */
typedef int32_t (*rig_param_get_fn)(const rig_target_t *t, unsigned axis);
typedef uint8_t (*rig_param_set_fn)(rig_target_t *t, unsigned axis, int32_t v);

typedef struct rig_param_def {
    uint8_t id;
    rig_proto_param_access_t access;
    rig_proto_param_scope_t scope;
    int32_t min;
    int32_t max;
    rig_param_get_fn get;
    rig_param_set_fn set; /* NULL: read-only */
} rig_param_def_t;

/* ---------------------------------------------------------------- units */
/* um (milli-mm) -> mm Q16.16, rounded half away from zero */
static int32_t rig_param_um_to_q16(int32_t um)
{
    int64_t n = (int64_t)um * 65536;
    return rig_sat_s32((n >= 0) ? ((n + 500) / 1000) : -((-n + 500) / 1000));
}

static int32_t rig_param_q16_to_um(int32_t q16)
{
    return rig_sat_s32(rig_rshift_round((int64_t)q16 * 1000, 16u));
}

static uint8_t rig_param_result(rig_result_t r)
{
    return (r == RIG_OK) ? (uint8_t)RIG_PARAM_OK : (uint8_t)RIG_PARAM_OUT_OF_RANGE;
}

/* ---------------------------------------------------------------- rate */
static int32_t rig_param_get_rate_hz(const rig_target_t *t, unsigned axis)
{
    (void)axis;
    return (int32_t)rig_target_rate_hz(t);
}

/* The port rebuilds every axis's coefficients at the new rate (its start-up
 * conversion); the run-time gains, limits, warp limit and timeout are kept. */
static uint8_t rig_param_set_rate_hz(rig_target_t *t, unsigned axis, int32_t v)
{
    rig_axes_coeffs_t c;
    unsigned a;
    (void)axis;
    if (t->port.vt->set_rate == NULL) {
        return RIG_PARAM_UNSUPPORTED;
    }
    if (!rig_target_bus_fits(&t->ac, (uint32_t)v, rig_target_valve_streams(t), t->stream_force,
                             t->stream_accel)) {
        return RIG_PARAM_OUT_OF_RANGE;
    }
    c = t->ac;
    if ((t->port.vt->set_rate(t->port.ctx, (uint32_t)v, &c) != 0) || (c.n != t->ac.n) ||
        (rig_axes_check(&c) != RIG_OK)) {
        return RIG_PARAM_OUT_OF_RANGE;
    }
    for (a = 0u; a < RIG_TARGET_N(t); ++a) {
        const rig_limits_t l = t->ac.axis[a].limits;
        if ((rig_coeffs_set_gains(&c.axis[a], &t->ac.axis[a].gains) != RIG_OK) ||
            (rig_coeffs_set_limits(&c.axis[a], l.stroke_mm_q16, l.velocity_mm_s_q16,
                                   l.accel_mm_s2) != RIG_OK)) {
            return RIG_PARAM_OUT_OF_RANGE;
        }
        c.axis[a].heartbeat_timeout_ms = t->ac.axis[a].heartbeat_timeout_ms;
    }
    c.warp_max_q16 = t->ac.warp_max_q16;
    t->ac = c;
    return RIG_PARAM_OK;
}

/* ---------------------------------------------------------------- gains */
/* A gain that does not fit its Q format at the current rate is refused. */
#define RIG_PARAM_GAIN(field, member)                                               \
    static int32_t rig_param_get_##field(const rig_target_t *t, unsigned axis)      \
    {                                                                               \
        return rig_sat_s32(t->ac.axis[axis].gains.member);                          \
    }                                                                               \
    static uint8_t rig_param_set_##field(rig_target_t *t, unsigned axis, int32_t v) \
    {                                                                               \
        rig_pid_gains_t g = t->ac.axis[axis].gains;                                 \
        g.member = v;                                                               \
        return rig_param_result(rig_coeffs_set_gains(&t->ac.axis[axis], &g));       \
    }
RIG_PARAM_GAIN(kp, kp_n)
RIG_PARAM_GAIN(ki, ki_n)
RIG_PARAM_GAIN(kd, kd_n)
RIG_PARAM_GAIN(kff, kff_n)
#undef RIG_PARAM_GAIN

/* ---------------------------------------------------------------- limits */
/* Never above the plant file's value (coeffs.plant_limits) nor a hard limit. */
static uint8_t rig_param_set_limits(rig_target_t *t, unsigned axis, int32_t stroke_mm_q16,
                                    int32_t velocity_mm_s_q16, int32_t accel_mm_s2)
{
    return rig_param_result(
        rig_coeffs_set_limits(&t->ac.axis[axis], stroke_mm_q16, velocity_mm_s_q16, accel_mm_s2));
}

static int32_t rig_param_get_limit_stroke(const rig_target_t *t, unsigned axis)
{
    return rig_param_q16_to_um(t->ac.axis[axis].limits.stroke_mm_q16);
}

static uint8_t rig_param_set_limit_stroke(rig_target_t *t, unsigned axis, int32_t v)
{
    const rig_limits_t *l = &t->ac.axis[axis].limits;
    return rig_param_set_limits(t, axis, rig_param_um_to_q16(v), l->velocity_mm_s_q16,
                                l->accel_mm_s2);
}

static int32_t rig_param_get_limit_velocity(const rig_target_t *t, unsigned axis)
{
    return rig_param_q16_to_um(t->ac.axis[axis].limits.velocity_mm_s_q16);
}

static uint8_t rig_param_set_limit_velocity(rig_target_t *t, unsigned axis, int32_t v)
{
    const rig_limits_t *l = &t->ac.axis[axis].limits;
    return rig_param_set_limits(t, axis, l->stroke_mm_q16, rig_param_um_to_q16(v), l->accel_mm_s2);
}

static int32_t rig_param_get_limit_acceleration(const rig_target_t *t, unsigned axis)
{
    return t->ac.axis[axis].limits.accel_mm_s2;
}

static uint8_t rig_param_set_limit_acceleration(rig_target_t *t, unsigned axis, int32_t v)
{
    const rig_limits_t *l = &t->ac.axis[axis].limits;
    return rig_param_set_limits(t, axis, l->stroke_mm_q16, l->velocity_mm_s_q16, v);
}

/* The warp limit (2 axes or more, a plant file with limits.warp_mm): a
 * write may tighten it, never loosen it nor switch it off. */
static int32_t rig_param_get_limit_warp(const rig_target_t *t, unsigned axis)
{
    (void)axis;
    return rig_param_q16_to_um(t->ac.warp_max_q16);
}

static uint8_t rig_param_set_limit_warp(rig_target_t *t, unsigned axis, int32_t v)
{
    const int32_t q16 = rig_param_um_to_q16(v);
    (void)axis;
    if ((RIG_TARGET_N(t) < 2u) || (t->plant_warp_max_q16 <= 0)) {
        return RIG_PARAM_UNSUPPORTED;
    }
    if ((q16 <= 0) || (q16 > t->plant_warp_max_q16)) {
        return RIG_PARAM_OUT_OF_RANGE;
    }
    t->ac.warp_max_q16 = q16;
    return RIG_PARAM_OK;
}

/* ---------------------------------------------------------------- target */
static int32_t rig_param_get_heartbeat_timeout(const rig_target_t *t, unsigned axis)
{
    (void)axis;
    return (int32_t)t->ac.axis[0].heartbeat_timeout_ms;
}

static uint8_t rig_param_set_heartbeat_timeout(rig_target_t *t, unsigned axis, int32_t v)
{
    (void)axis;
    t->ac.axis[0].heartbeat_timeout_ms = (uint32_t)v;
    return RIG_PARAM_OK;
}

static int32_t rig_param_get_stream_valve(const rig_target_t *t, unsigned axis)
{
    return t->ax[axis].stream_valve ? 1 : 0;
}

/* A stream the bus cannot carry at this rate is refused (rig_busload.h). */
static uint8_t rig_param_set_stream_valve(rig_target_t *t, unsigned axis, int32_t v)
{
    const unsigned others = rig_target_valve_streams(t) - (t->ax[axis].stream_valve ? 1u : 0u);
    if (!rig_target_bus_fits(&t->ac, rig_target_rate_hz(t), others + ((v == 1) ? 1u : 0u),
                             t->stream_force, t->stream_accel)) {
        return RIG_PARAM_OUT_OF_RANGE;
    }
    t->ax[axis].stream_valve = (v == 1);
    return RIG_PARAM_OK;
}

static int32_t rig_param_get_stream_force(const rig_target_t *t, unsigned axis)
{
    (void)axis;
    return t->stream_force ? 1 : 0;
}

/* A plant without a load cell has no force to send. */
static uint8_t rig_param_set_stream_force(rig_target_t *t, unsigned axis, int32_t v)
{
    (void)axis;
    if ((v == 1) && !t->ac.axis[0].load_cell_on) {
        return RIG_PARAM_UNSUPPORTED;
    }
    if (!rig_target_bus_fits(&t->ac, rig_target_rate_hz(t), rig_target_valve_streams(t), v == 1,
                             t->stream_accel)) {
        return RIG_PARAM_OUT_OF_RANGE;
    }
    t->stream_force = (v == 1);
    return RIG_PARAM_OK;
}

static int32_t rig_param_get_stream_accel(const rig_target_t *t, unsigned axis)
{
    (void)axis;
    return t->stream_accel ? 1 : 0;
}

/* Remote sensors come with a coupled specimen (2 axes or more). */
static uint8_t rig_param_set_stream_accel(rig_target_t *t, unsigned axis, int32_t v)
{
    (void)axis;
    if ((v == 1) && !t->ac.coupled) {
        return RIG_PARAM_UNSUPPORTED;
    }
    if (!rig_target_bus_fits(&t->ac, rig_target_rate_hz(t), rig_target_valve_streams(t),
                             t->stream_force, v == 1)) {
        return RIG_PARAM_OUT_OF_RANGE;
    }
    t->stream_accel = (v == 1);
    return RIG_PARAM_OK;
}

/* ---------------------------------------------------------------- read-only */
static int32_t rig_param_get_hard_stroke(const rig_target_t *t, unsigned axis)
{
    (void)t;
    (void)axis;
    return (int32_t)RIG_HARD_STROKE_MM * 1000;
}

static int32_t rig_param_get_hard_velocity(const rig_target_t *t, unsigned axis)
{
    (void)t;
    (void)axis;
    return (int32_t)RIG_HARD_VELOCITY_MM_S * 1000;
}

static int32_t rig_param_get_hard_valve(const rig_target_t *t, unsigned axis)
{
    (void)t;
    (void)axis;
    return rig_sat_s32(((int64_t)RIG_HARD_VALVE_CMD_Q30 * 1000000000) >> 30);
}

static int32_t rig_param_get_buffer_capacity(const rig_target_t *t, unsigned axis)
{
    (void)t;
    (void)axis;
    return (int32_t)RIG_TARGET_BUFFER_SAMPLES;
}

static int32_t rig_param_get_protocol_version(const rig_target_t *t, unsigned axis)
{
    (void)t;
    (void)axis;
    return RIG_PROTO_VERSION;
}

static int32_t rig_param_get_axes(const rig_target_t *t, unsigned axis)
{
    (void)axis;
    return (int32_t)RIG_TARGET_N(t);
}

/* the axis's warp weight, Q8.24 -> 1e-6, rounded (|w| <= 4: fits) */
static int32_t rig_param_get_warp_weight(const rig_target_t *t, unsigned axis)
{
    return rig_sat_s32(rig_rshift_round((int64_t)t->ac.warp_w_q24[axis] * 1000000, 24u));
}

/* ---------------------------------------------------------------- table */
#define RIG_PARAM_SETTER_RW(field)   rig_param_set_##field
#define RIG_PARAM_SETTER_IDLE(field) rig_param_set_##field
#define RIG_PARAM_SETTER_RO(field)   NULL
#define RIG_PARAM_ROW(NAME, field, id, access, scope, min, max)                 \
    { (id),  RIG_PARAM_ACCESS_##access, RIG_PARAM_SCOPE_##scope,         (min), \
      (max), rig_param_get_##field,     RIG_PARAM_SETTER_##access(field) },
static const rig_param_def_t rig_param_defs[] = { RIG_PROTO_PARAM_LIST(RIG_PARAM_ROW) };
#undef RIG_PARAM_ROW

/* The table entry of a PARAM_ID, or NULL for an unknown id. */
static const rig_param_def_t *rig_param_find(uint8_t id)
{
    size_t k;
    for (k = 0u; k < sizeof rig_param_defs / sizeof rig_param_defs[0]; ++k) {
        if (rig_param_defs[k].id == id) {
            return &rig_param_defs[k];
        }
    }
    return NULL;
}

static uint8_t rig_param_write(rig_target_t *t, const rig_param_def_t *d, unsigned axis, int32_t v)
{
    if (d->set == NULL) {
        return RIG_PARAM_READ_ONLY;
    }
    /* writes only at rest and before a play: IDLE, ARMED (RATE_HZ: IDLE) */
    if (t->ramping || ((t->state != RIG_STATE_IDLE) && (t->state != RIG_STATE_ARMED)) ||
        ((d->access == RIG_PARAM_ACCESS_IDLE) && (t->state != RIG_STATE_IDLE))) {
        return RIG_PARAM_BUSY;
    }
    if ((v < d->min) || (v > d->max)) {
        return RIG_PARAM_OUT_OF_RANGE;
    }
    return d->set(t, axis, v);
}

void rig_target_on_param(rig_target_t *t, const rig_proto_param_t *p)
{
    uint8_t buf[8];
    rig_proto_param_t a;
    const rig_param_def_t *d = rig_param_find(p->param_id);
    a.op = p->op;
    a.param_id = p->param_id;
    a.axis = p->axis;
    if (d == NULL) {
        a.result = RIG_PARAM_UNKNOWN;
    } else if ((p->axis >= RIG_TARGET_N(t)) ||
               ((d->scope == RIG_PARAM_SCOPE_SH) && (p->axis != 0u))) {
        a.result = RIG_PARAM_BAD_AXIS;
        d = NULL; /* no value: the axis has none */
    } else if (p->op == RIG_PARAM_OP_READ) {
        a.result = RIG_PARAM_OK;
    } else if (p->op == RIG_PARAM_OP_WRITE) {
        a.result = rig_param_write(t, d, p->axis, p->value);
    } else {
        a.result = RIG_PARAM_BAD_OP;
    }
    a.value = (d != NULL) ? d->get(t, p->axis) : 0; /* the value in effect after the request */
    if (a.result != RIG_PARAM_OK) {
        rig_count(&t->cnt.param_rejects);
    }
    a.counter = rig_target_next_counter(t, RIG_MSG_PARAM_ACK);
    rig_target_tx(
        t, RIG_MSG_PARAM_ACK, buf,
        rig_proto_encode_param(rig_proto_id(RIG_MSG_PARAM_ACK, t->cfg.node), true, &a, buf));
}
