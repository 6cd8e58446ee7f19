/* rig_target.c - the HIL target core: state machine, drive buffer, response
 * stream, status, E2E checks and timers. The safe ramp is in rig_ramp.c, the
 * parameter protocol in rig_target_param.c. See rig_target.h and
 * can_dbc/PROTOCOL.md. */
#include <stddef.h>

#include "rig_busload.h"
#include "rig_fixed.h"
#include "rig_target_internal.h"
#include "rig_warp.h"

#define RIG_TARGET_CAP_MASK (RIG_TARGET_BUFFER_SAMPLES - 1u)
#define RIG_SEQ_MASK        0xFFFFFu

#if (RIG_TARGET_BUFFER_SAMPLES < 1024u) || \
    ((RIG_TARGET_BUFFER_SAMPLES & (RIG_TARGET_BUFFER_SAMPLES - 1u)) != 0u)
#error "RIG_TARGET_BUFFER_SAMPLES must be a power of two >= 1024"
#endif

/* ---------------------------------------------------------------- tx side */
uint8_t rig_target_next_counter(rig_target_t *t, rig_msg_t msg)
{
    return rig_target_next_counter_axis(t, msg, 0u);
}

uint8_t rig_target_next_counter_axis(rig_target_t *t, rig_msg_t msg, unsigned axis)
{
    uint8_t c = t->tx_counter[axis][msg];
    t->tx_counter[axis][msg] = (uint8_t)((c + 1u) & 0x0Fu);
    return c;
}

static void rig_target_tx_id(rig_target_t *t, uint32_t id, const uint8_t *buf, int len)
{
    if (len > 0) {
        (void)t->port.vt->tx(t->port.ctx, id, buf, (uint8_t)len);
    }
}

void rig_target_tx(rig_target_t *t, rig_msg_t msg, const uint8_t *buf, int len)
{
    rig_target_tx_id(t, rig_proto_id(msg, t->cfg.node), buf, len);
}

void rig_target_send_status_frame(rig_target_t *t)
{
    uint8_t buf[8];
    rig_proto_status_t st;
    st.counter = rig_target_next_counter(t, RIG_MSG_STATUS);
    st.state = (uint8_t)t->state;
    st.faults = t->faults;
    st.free_samples = (uint16_t)rig_target_free(t);
    st.ramping = (uint8_t)(t->ramping ? 1u : 0u);
    st.fault_axis = t->fault_axis;
    st.tick = t->tick;
    rig_target_tx(t, RIG_MSG_STATUS, buf,
                  rig_proto_encode_status(rig_proto_id(RIG_MSG_STATUS, t->cfg.node), &st, buf));
}

/* A change of STATE: the port is told, and a RIG_STATUS goes out at once
 * (PROTOCOL.md "RIG_STATUS"), without its counter pages and outside the
 * 50 ms period, which goes on as it was. */
static void rig_target_set_state(rig_target_t *t, rig_state_t s)
{
    if (t->state != s) {
        t->state = s;
        if (t->port.vt->on_state != NULL) {
            t->port.vt->on_state(t->port.ctx, (unsigned)s, t->faults);
        }
        rig_target_send_status_frame(t);
    }
}

static void rig_target_send_status(rig_target_t *t)
{
    uint8_t buf[8];
    rig_proto_counters_t c;
    const rig_target_counters_t *n = &t->cnt;
    const uint32_t pages[RIG_PROTO_COUNTER_PAGES_AXES][3] = {
        { n->crc_errors, n->counter_errors, n->lost_frames },
        { n->seq_errors, n->dlc_errors, n->unknown_ids },
        { n->underruns, n->buffer_overflows, n->late_ticks },
        { n->clamps, n->ignored_frames, n->param_rejects },
        { n->worst_lateness_us, 0u, 0u },
        { t->faults_ext, 0u, 0u },
    };
    /* page 5 (FAULTS_EXT) on a target of 2 axes or more */
    const uint8_t n_pages =
        (RIG_TARGET_N(t) > 1u) ? RIG_PROTO_COUNTER_PAGES_AXES : RIG_PROTO_COUNTER_PAGES;
    uint8_t p;
    rig_target_send_status_frame(t);
    for (p = 0u; p < n_pages; ++p) {
        c.counter = rig_target_next_counter(t, RIG_MSG_COUNTERS);
        c.page = p;
        c.value[0] = pages[p][0];
        c.value[1] = pages[p][1];
        c.value[2] = pages[p][2];
        rig_target_tx(
            t, RIG_MSG_COUNTERS, buf,
            rig_proto_encode_counters(rig_proto_id(RIG_MSG_COUNTERS, t->cfg.node), &c, buf));
    }
}

typedef int (*rig_stream_encoder_t)(uint32_t id, const rig_proto_stream_t *in, uint8_t *buf);

/* One stream frame of kind `msg` of axis `axis` with SEQ s->seq and samples v0, v1. */
static void rig_target_send_stream(rig_target_t *t, rig_msg_t msg, unsigned axis,
                                   rig_stream_encoder_t encode, rig_proto_stream_t *s, int32_t v0,
                                   int32_t v1)
{
    uint8_t buf[8];
    const uint32_t id = rig_proto_id_axis(msg, (uint8_t)axis, t->cfg.node);
    s->counter = rig_target_next_counter_axis(t, msg, axis);
    s->sample[0] = v0;
    s->sample[1] = v1;
    rig_target_tx_id(t, id, buf, encode(id, s, buf));
}

/* Every axis's response frame (each followed by its optional valve, force and
 * remote-sensor frames) of ticks a, b. */
static void rig_target_send_pair(rig_target_t *t, const rig_axes_out_t *a, const rig_axes_out_t *b)
{
    rig_proto_stream_t s;
    unsigned x;
    s.seq = t->resp_seq;
    for (x = 0u; x < RIG_TARGET_N(t); ++x) {
        rig_target_send_stream(t, RIG_MSG_RESPONSE, x, rig_proto_encode_response, &s,
                               a->axis[x].pos_mm_q16, b->axis[x].pos_mm_q16);
        if (t->ax[x].stream_valve) {
            rig_target_send_stream(t, RIG_MSG_VALVE, x, rig_proto_encode_valve, &s,
                                   a->axis[x].valve_cmd_q30, b->axis[x].valve_cmd_q30);
        }
        if (t->stream_force && (x == 0u)) {
            rig_target_send_stream(t, RIG_MSG_FORCE, x, rig_proto_encode_force, &s,
                                   a->axis[x].force_n_q8, b->axis[x].force_n_q8);
        }
#if RIG_MAX_AXES > 1 /* remote sensors come with a coupled specimen: 2 axes or more */
        if (t->stream_accel) {
            rig_target_send_stream(t, RIG_MSG_ACCEL, x, rig_proto_encode_accel, &s, a->accel_q16[x],
                                   b->accel_q16[x]);
        }
#endif
    }
    t->resp_seq = (t->resp_seq + 1u) & RIG_SEQ_MASK;
}

static void rig_target_emit(rig_target_t *t)
{
    if (!t->pend) {
        t->pend_out = t->out;
        t->pend = true;
    } else {
        rig_target_send_pair(t, &t->pend_out, &t->out);
        t->pend = false;
    }
}

/* The last, half-filled response frame repeats its first sample. */
void rig_target_flush(rig_target_t *t)
{
    if (t->pend) {
        rig_target_send_pair(t, &t->pend_out, &t->pend_out);
        t->pend = false;
    }
}

/* Every stop path: latch the causes (and the axis of the first one that is
 * an axis's, 1..n; 0 for none), start the ramp of every axis if the rig is
 * moving. */
static void rig_target_safe_stop_axis(rig_target_t *t, uint8_t fault_bits, uint16_t ext_bits,
                                      uint8_t axis, bool to_done)
{
    bool moving = (t->state == RIG_STATE_RUNNING) || t->ramping;
    if ((t->faults == 0u) && (t->faults_ext == 0u) && ((fault_bits | ext_bits) != 0u)) {
        t->fault_axis = (RIG_TARGET_N(t) > 1u) ? axis : 0u; /* always 0 on one axis */
    }
    t->faults = (uint8_t)(t->faults | fault_bits);
    t->faults_ext = (uint16_t)(t->faults_ext | ext_bits);
    if (moving && !t->ramping) {
        rig_ramp_start(t);
    }
    if ((fault_bits | ext_bits) != 0u) {
        rig_target_set_state(t, RIG_STATE_FAULT);
    } else if (to_done && moving) {
        rig_target_set_state(t, RIG_STATE_DONE);
    }
}

static void rig_target_safe_stop(rig_target_t *t, uint8_t fault_bits, bool to_done)
{
    rig_target_safe_stop_axis(t, fault_bits, 0u, 0u, to_done);
}

void rig_target_step_loop(rig_target_t *t, const int32_t ref_q16[])
{
    unsigned a;
    for (a = 0u; a < RIG_TARGET_N(t); ++a) {
        t->ax[a].prev_ref_q16 = t->ax[a].ref_q16;
        t->ax[a].ref_q16 = ref_q16[a];
    }
    rig_axes_step(&t->model, t->tick, ref_q16, &t->out);
    ++t->tick;
    rig_target_emit(t);
}

/* ---------------------------------------------------------------- buffer */
static void rig_target_clear_buffer(rig_target_t *t)
{
    unsigned a;
    for (a = 0u; a < (unsigned)RIG_MAX_AXES; ++a) {
        t->ax[a].head = 0u;
        t->ax[a].count = 0u;
        t->ax[a].expected_seq = 0u;
        t->ax[a].received = 0u;
    }
    t->drive_len = 0u;
}

/* The virtual rig homed, at rest at 0 mm, and its outputs 0. */
static void rig_target_home(rig_target_t *t)
{
    unsigned a;
    rig_axes_init(&t->model, &t->ac);
    for (a = 0u; a < (unsigned)RIG_MAX_AXES; ++a) {
        rig_target_axis_t *x = &t->ax[a];
        rig_loop_out_t *o = &t->out.axis[a];
        x->ref_q16 = 0;
        x->prev_ref_q16 = 0;
        o->pos_mm_q16 = 0;
        o->true_pos_mm_q16 = 0;
        o->vel_mm_s_q16 = 0;
        o->valve_cmd_q30 = 0;
        o->force_n_q8 = 0;
        t->out.accel_q16[a] = 0;
        t->out.f_platen_q8[a] = 0;
    }
}

static void rig_target_arm(rig_target_t *t)
{
    rig_target_clear_buffer(t);
    t->consumed = 0u;
    t->tick = 0u;
    t->resp_seq = 0u;
    t->pend = false;
    rig_target_home(t); /* every play starts from the same state */
    rig_target_set_state(t, RIG_STATE_ARMED);
}

/* ---------------------------------------------------------------- tick */
bool rig_target_tick_due(const rig_target_t *t)
{
    return t->ramping || (t->state == RIG_STATE_RUNNING);
}

bool rig_target_tick_ready(const rig_target_t *t)
{
    return t->ramping || ((t->state == RIG_STATE_RUNNING) && (rig_target_buffered(t) > 0u));
}

/* Axis a's next drive sample within its software stroke and velocity
 * limits; the fault bits of the limits it hit. */
static uint8_t rig_target_take(rig_target_t *t, unsigned a, int32_t *out)
{
    rig_target_axis_t *x = &t->ax[a];
    const rig_limits_t *l = &t->ac.axis[a].limits;
    int32_t s = x->buf[x->head];
    const int32_t half = l->half_stroke_mm_q16;
    const int32_t step_max = l->step_max_mm_q16;
    int64_t step;
    uint8_t bits = 0u;
    x->head = (x->head + 1u) & RIG_TARGET_CAP_MASK;
    --x->count;
    if (s > half) {
        s = half;
        bits |= RIG_FAULT_STROKE_LIMIT;
    } else if (s < -half) {
        s = -half;
        bits |= RIG_FAULT_STROKE_LIMIT;
    }
    step = (int64_t)s - x->ref_q16;
    if (step > step_max) {
        s = rig_sat_s32((int64_t)x->ref_q16 + step_max);
        bits |= RIG_FAULT_VELOCITY_LIMIT;
    } else if (step < -(int64_t)step_max) {
        s = rig_sat_s32((int64_t)x->ref_q16 - step_max);
        bits |= RIG_FAULT_VELOCITY_LIMIT;
    }
    *out = s;
    return bits;
}

void rig_target_tick(rig_target_t *t, uint32_t now_us, uint32_t late_us)
{
    int32_t s[RIG_MAX_AXES];
    uint8_t bits = 0u;
    uint16_t ext = 0u;
    uint8_t axis = 0u;
    unsigned a;
    const unsigned n = RIG_TARGET_N(t);

    if (late_us > t->cnt.worst_lateness_us) {
        t->cnt.worst_lateness_us = late_us;
    }
    if (late_us > 1000000u / rig_target_rate_hz(t)) {
        rig_count(&t->cnt.late_ticks);
    }
    if (t->ramping) {
        rig_ramp_tick(t);
        return;
    }
    if (t->state != RIG_STATE_RUNNING) {
        return;
    }
    for (a = 0u; a < n; ++a) {
        if (t->ax[a].count == 0u) {
            rig_count(&t->cnt.underruns);
            rig_target_safe_stop_axis(t, RIG_FAULT_UNDERRUN, 0u, (uint8_t)(a + 1u), false);
            rig_ramp_tick(t);
            return;
        }
    }
    /* software limits of each axis: clamp, count, and stop every axis */
    for (a = 0u; a < n; ++a) {
        const uint8_t b = rig_target_take(t, a, &s[a]);
        if ((b != 0u) && (bits == 0u)) {
            axis = (uint8_t)(a + 1u);
        }
        bits = (uint8_t)(bits | b);
    }
    if (rig_target_buffered(t) == 0u) {
        t->empty_since_us = now_us;
    }
#if RIG_MAX_AXES > 1
    /* the warp limit between the axes, on the limited references */
    if ((n > 1u) && (t->ac.warp_max_q16 > 0)) {
        int32_t prev[RIG_MAX_AXES];
        for (a = 0u; a < n; ++a) {
            prev[a] = t->ax[a].ref_q16;
        }
        if (rig_warp_limit(t->ac.warp_w_q24, prev, s, n, t->ac.warp_max_q16) != 0) {
            ext = RIG_PROTO_FAULT_EXT_WARP;
        }
    }
#endif
    ++t->consumed;
    rig_target_step_loop(t, s);
    if ((bits & RIG_FAULT_STROKE_LIMIT) != 0u) {
        /* an axis held at its stroke: every axis holds in this tick, as
         * at a stroke in the ramp (rig_ramp.h), so none keeps moving (one
         * axis: the ramp would clamp its first step back onto the stroke) */
        for (a = 0u; a < n; ++a) {
            t->ax[a].prev_ref_q16 = t->ax[a].ref_q16;
        }
    }
    if ((bits != 0u) || (ext != 0u)) {
        rig_count(&t->cnt.clamps);
        rig_target_safe_stop_axis(t, bits, ext, axis, false);
    } else if (t->consumed >= t->drive_len) {
        rig_target_flush(t);
        rig_target_set_state(t, RIG_STATE_DONE);
    }
}

/* ---------------------------------------------------------------- rx side */
/* 0: in sequence; 1: accepted after a gap (lost frames counted); -1: repeat. */
static int rig_target_check_counter(rig_target_t *t, rig_msg_t msg, uint8_t axis, uint8_t counter)
{
    uint8_t d;
    if (!t->rx_synced[axis][msg]) {
        t->rx_synced[axis][msg] = true;
        t->rx_last[axis][msg] = counter;
        return 0;
    }
    d = (uint8_t)((counter - t->rx_last[axis][msg]) & 0x0Fu);
    if (d == 1u) {
        t->rx_last[axis][msg] = counter;
        return 0;
    }
    if ((d >= 2u) && (d <= 7u)) {
        uint32_t k;
        for (k = 1u; k < d; ++k) {
            rig_count(&t->cnt.lost_frames);
        }
        t->rx_last[axis][msg] = counter;
        return 1;
    }
    rig_count(&t->cnt.counter_errors);
    return -1;
}

static void rig_target_resync(rig_target_t *t)
{
    unsigned a, k;
    for (a = 0u; a < (unsigned)RIG_MAX_AXES; ++a) {
        for (k = 0u; k < (unsigned)RIG_MSG_N_RX; ++k) {
            t->rx_synced[a][k] = false;
        }
    }
}

static rig_target_result_t rig_target_ignored(rig_target_t *t)
{
    rig_count(&t->cnt.ignored_frames);
    return RIG_TARGET_E_STATE;
}

static rig_target_result_t rig_target_on_command(rig_target_t *t, const rig_proto_command_t *c,
                                                 uint32_t now_us)
{
    unsigned k;
    switch (c->code) {
    case RIG_CMD_ARM:
        if ((t->state != RIG_STATE_IDLE) && (t->state != RIG_STATE_ARMED)) {
            return rig_target_ignored(t);
        }
        rig_target_arm(t);
        return RIG_TARGET_OK;
    case RIG_CMD_DISARM:
        if (t->ramping || (t->state == RIG_STATE_RUNNING) || (t->state == RIG_STATE_FAULT)) {
            return rig_target_ignored(t);
        }
        rig_target_clear_buffer(t);
        rig_target_set_state(t, RIG_STATE_IDLE);
        return RIG_TARGET_OK;
    case RIG_CMD_START:
        if ((t->state != RIG_STATE_ARMED) || (c->drive_length == 0u)) {
            return rig_target_ignored(t);
        }
        t->drive_len = c->drive_length;
        for (k = 0u; k < RIG_TARGET_N(t); ++k) {
            rig_target_axis_t *x = &t->ax[k];
            if (x->received > t->drive_len) { /* padding sample of an odd drive */
                x->count -= x->received - t->drive_len;
                x->received = t->drive_len;
            }
        }
        t->consumed = 0u;
        t->tick = 0u;
        t->empty_since_us = now_us;
        rig_target_set_state(t, RIG_STATE_RUNNING);
        return RIG_TARGET_OK;
    case RIG_CMD_STOP:
        if (t->state == RIG_STATE_RUNNING) {
            rig_target_safe_stop(t, 0u, true);
            return RIG_TARGET_OK;
        }
        if (t->ramping || (t->state == RIG_STATE_FAULT)) {
            return rig_target_ignored(t);
        }
        rig_target_clear_buffer(t);
        rig_target_set_state(t, RIG_STATE_IDLE);
        return RIG_TARGET_OK;
    case RIG_CMD_ABORT:
        rig_target_safe_stop(t, RIG_FAULT_ABORT, false);
        return RIG_TARGET_OK;
    case RIG_CMD_RESET:
        if (t->ramping || (t->state == RIG_STATE_RUNNING)) {
            return rig_target_ignored(t);
        }
        t->faults = 0u;
        t->faults_ext = 0u;
        t->fault_axis = 0u;
        rig_target_clear_buffer(t);
        rig_target_set_state(t, RIG_STATE_IDLE);
        return RIG_TARGET_OK;
    default:
        return rig_target_ignored(t);
    }
}

/* A drive frame of 0-based axis `axis`. */
static rig_target_result_t rig_target_on_drive(rig_target_t *t, uint8_t axis,
                                               const rig_proto_stream_t *d, int gap)
{
    rig_target_axis_t *x = &t->ax[axis];
    const uint8_t fault_axis = (uint8_t)(axis + 1u);
    uint32_t n = 2u;
    uint32_t k;
    if (t->ramping || ((t->state != RIG_STATE_ARMED) && (t->state != RIG_STATE_RUNNING))) {
        return rig_target_ignored(t);
    }
    if ((t->state == RIG_STATE_RUNNING) && (x->received >= t->drive_len)) {
        return rig_target_ignored(t); /* beyond the announced drive length */
    }
    if (gap != 0) {
        rig_target_safe_stop_axis(t, RIG_FAULT_DRIVE_SEQUENCE, 0u, fault_axis, false);
        return RIG_TARGET_E_SEQUENCE;
    }
    if (d->seq != x->expected_seq) {
        rig_count(&t->cnt.seq_errors);
        rig_target_safe_stop_axis(t, RIG_FAULT_DRIVE_SEQUENCE, 0u, fault_axis, false);
        return RIG_TARGET_E_SEQUENCE;
    }
    if ((t->state == RIG_STATE_RUNNING) && (t->drive_len - x->received == 1u)) {
        n = 1u;
    }
    if (x->count + n > RIG_TARGET_BUFFER_SAMPLES) {
        rig_count(&t->cnt.buffer_overflows);
        rig_target_safe_stop_axis(t, RIG_FAULT_BUFFER_OVERFLOW, 0u, fault_axis, false);
        return RIG_TARGET_E_OVERFLOW;
    }
    for (k = 0u; k < n; ++k) {
        x->buf[(x->head + x->count) & RIG_TARGET_CAP_MASK] = d->sample[k];
        ++x->count;
    }
    x->received += n;
    x->expected_seq = (x->expected_seq + 1u) & RIG_SEQ_MASK;
    return RIG_TARGET_OK;
}

rig_target_result_t rig_target_on_frame(rig_target_t *t, uint32_t id, const uint8_t *data,
                                        uint8_t len, uint32_t now_us)
{
    uint8_t axis = 0u;
    rig_msg_t msg = rig_proto_classify_axis(id, t->cfg.node, (uint8_t)RIG_TARGET_N(t), &axis);
    int gap = 0;

    if ((msg == RIG_MSG_UNKNOWN) || ((unsigned)msg >= (unsigned)RIG_MSG_N_RX)) {
        rig_count(&t->cnt.unknown_ids);
        return RIG_TARGET_E_UNKNOWN_ID;
    }
    if ((data == NULL) || (len != rig_proto_dlc(msg))) {
        rig_count(&t->cnt.dlc_errors);
        return RIG_TARGET_E_DLC;
    }
    if (!rig_proto_crc_ok(id, data, len)) {
        rig_count(&t->cnt.crc_errors);
        return RIG_TARGET_E_CRC;
    }
    switch (msg) {
    case RIG_MSG_COMMAND: {
        rig_proto_command_t c;
        if (rig_proto_decode_command(data, len, &c) != 0) {
            break;
        }
        if ((c.code == RIG_CMD_ARM) || (c.code == RIG_CMD_RESET)) {
            rig_target_resync(t);
            (void)rig_target_check_counter(t, msg, 0u, c.counter);
        } else if (rig_target_check_counter(t, msg, 0u, c.counter) < 0) {
            return RIG_TARGET_E_COUNTER;
        }
        t->last_host_us = now_us;
        return rig_target_on_command(t, &c, now_us);
    }
    case RIG_MSG_HEARTBEAT: {
        uint8_t counter;
        if (rig_proto_decode_heartbeat(data, len, &counter) != 0) {
            break;
        }
        if (rig_target_check_counter(t, msg, 0u, counter) < 0) {
            return RIG_TARGET_E_COUNTER;
        }
        t->last_host_us = now_us;
        return RIG_TARGET_OK;
    }
    case RIG_MSG_PARAM_REQUEST: {
        rig_proto_param_t p;
        if (rig_proto_decode_param(data, len, &p) != 0) {
            break;
        }
        if (rig_target_check_counter(t, msg, 0u, p.counter) < 0) {
            return RIG_TARGET_E_COUNTER;
        }
        t->last_host_us = now_us;
        rig_target_on_param(t, &p);
        return RIG_TARGET_OK;
    }
    case RIG_MSG_DRIVE: {
        rig_proto_stream_t d;
        if (rig_proto_decode_drive(data, len, &d) != 0) {
            break;
        }
        gap = rig_target_check_counter(t, msg, axis, d.counter);
        if (gap < 0) {
            return RIG_TARGET_E_COUNTER;
        }
        t->last_host_us = now_us;
        return rig_target_on_drive(t, axis, &d, gap);
    }
    case RIG_MSG_PARAM_ACK: /* target -> host kinds: filtered out above */
    case RIG_MSG_STATUS:
    case RIG_MSG_COUNTERS:
    case RIG_MSG_RESPONSE:
    case RIG_MSG_VALVE:
    case RIG_MSG_FORCE:
    case RIG_MSG_ACCEL:
    case RIG_MSG_UNKNOWN:
        break;
    }
    rig_count(&t->cnt.dlc_errors);
    return RIG_TARGET_E_DLC;
}

void rig_target_on_foreign_frame(rig_target_t *t)
{
    rig_count(&t->cnt.unknown_ids);
}

/* ---------------------------------------------------------------- timers */
/* now - then in us, wrap-safe; a `then` slightly after `now` (times taken out
 * of order by the port) counts as 0, not as 2^32. */
static uint32_t rig_target_elapsed(uint32_t now_us, uint32_t then_us)
{
    uint32_t d = now_us - then_us;
    return (d > 0x80000000u) ? 0u : d;
}

static uint32_t rig_target_free_run_stall_us(uint32_t timeout_us)
{
    const uint32_t stall_us = RIG_TARGET_FREE_RUN_STALL_MS * 1000u;
    return (timeout_us > stall_us) ? timeout_us : stall_us;
}

void rig_target_poll(rig_target_t *t, uint32_t now_us)
{
    uint32_t timeout_us = t->ac.axis[0].heartbeat_timeout_ms * 1000u;
    if ((t->state == RIG_STATE_RUNNING) && !t->ramping) {
        if (rig_target_elapsed(now_us, t->last_host_us) > timeout_us) {
            rig_target_safe_stop(t, RIG_FAULT_HEARTBEAT, false);
        } else if (rig_target_buffered(t) > 0u) {
            t->empty_since_us = now_us;
        } else if (t->cfg.free_run && (rig_target_elapsed(now_us, t->empty_since_us) >
                                       rig_target_free_run_stall_us(timeout_us))) {
            unsigned a = 0u;
            while ((a + 1u < RIG_TARGET_N(t)) && (t->ax[a].count > 0u)) {
                ++a; /* the first axis whose buffer is empty */
            }
            rig_count(&t->cnt.underruns);
            rig_target_safe_stop_axis(t, RIG_FAULT_UNDERRUN, 0u, (uint8_t)(a + 1u), false);
        }
    }
    if (!t->status_sent ||
        (rig_target_elapsed(now_us, t->last_status_us) >= RIG_TARGET_STATUS_PERIOD_US)) {
        rig_target_status_now(t, now_us);
    }
}

void rig_target_status_now(rig_target_t *t, uint32_t now_us)
{
    t->status_sent = true;
    t->last_status_us = now_us;
    rig_target_send_status(t);
}

void rig_target_shutdown(rig_target_t *t, uint32_t now_us)
{
    (void)now_us;
    rig_target_safe_stop(t, RIG_FAULT_SHUTDOWN, false);
}

int rig_target_bus_fits(const rig_axes_coeffs_t *ac, uint32_t rate_hz, unsigned valve, bool force,
                        bool accel)
{
    const unsigned n = (RIG_MAX_AXES == 1) ? 1u : (unsigned)ac->n;
    const rig_busload_cfg_t bl = { rate_hz, (uint8_t)n, (uint8_t)valve, (uint8_t)(force ? 1u : 0u),
                                   (uint8_t)(accel ? n : 0u) };
    return rig_busload_fits(&bl, ac->axis[0].bus_bitrate);
}

unsigned rig_target_valve_streams(const rig_target_t *t)
{
    unsigned a, k = 0u;
    for (a = 0u; a < RIG_TARGET_N(t); ++a) {
        k += t->ax[a].stream_valve ? 1u : 0u;
    }
    return k;
}

rig_target_result_t rig_target_init(rig_target_t *t, const rig_target_config_t *cfg,
                                    const rig_axes_coeffs_t *ac, const rig_port_t *port,
                                    uint32_t now_us)
{
    unsigned a, k;
    if ((t == NULL) || (cfg == NULL) || (ac == NULL) || (port == NULL) || (port->vt == NULL) ||
        (port->vt->tx == NULL) || (cfg->node < RIG_PROTO_NODE_MIN) ||
        (cfg->node > RIG_PROTO_NODE_MAX) || (rig_axes_check(ac) != RIG_OK) ||
        (ac->axis[0].rate_hz == 0u)) {
        return RIG_TARGET_E_ARG;
    }
    for (a = 1u; a < ((RIG_MAX_AXES == 1) ? 1u : (unsigned)ac->n); ++a) { /* one tick rate */
        if (ac->axis[a].rate_hz != ac->axis[0].rate_hz) {
            return RIG_TARGET_E_ARG;
        }
    }
    /* a bus of known bit rate that cannot carry the play; the start-up
     * conversion refuses it first, with the plant file's line */
    if (!rig_target_bus_fits(ac, ac->axis[0].rate_hz, 0u, false, false)) {
        return RIG_TARGET_E_ARG;
    }
    t->cfg = *cfg;
    t->port = *port;
    t->ac = *ac;
    t->plant_warp_max_q16 = ac->warp_max_q16;
    t->state = RIG_STATE_IDLE;
    t->faults = 0u;
    t->faults_ext = 0u;
    t->fault_axis = 0u;
    t->ramping = false;
    t->stream_force = false;
    t->stream_accel = false;
    for (a = 0u; a < (unsigned)RIG_MAX_AXES; ++a) {
        for (k = 0u; k < RIG_TARGET_BUFFER_SAMPLES; ++k) {
            t->ax[a].buf[k] = 0;
        }
        t->ax[a].stream_valve = false;
        for (k = 0u; k < (unsigned)RIG_MSG_N_RX; ++k) {
            t->rx_last[a][k] = 0u;
            t->rx_synced[a][k] = false;
        }
        for (k = 0u; k < (unsigned)RIG_MSG_N; ++k) {
            t->tx_counter[a][k] = 0u;
        }
    }
    rig_target_clear_buffer(t);
    t->consumed = 0u;
    t->tick = 0u;
    {
        const int64_t zero = 0, one = 1;
        rig_ramps_start(&t->ramp, 1u, &zero, &zero, &one);
    }
    t->settle_ticks = 0u;
    t->pend = false;
    t->resp_seq = 0u;
    t->last_host_us = now_us;
    t->empty_since_us = now_us;
    t->last_status_us = now_us;
    t->status_sent = false;
    {
        rig_target_counters_t zero = { 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u };
        t->cnt = zero;
    }
    rig_target_home(t);
    t->pend_out = t->out;
    return RIG_TARGET_OK;
}
