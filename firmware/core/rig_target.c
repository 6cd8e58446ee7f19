/* rig_target.c - the HIL target core: state machine, drive buffer, response
 * stream, status, E2E checks and timers. The safe ramp is in rig_ramp.c, the
 * parameter protocol in rig_target_param.c. See rig_target.h and
 * can_dbc/PROTOCOL.md. */
#include <stddef.h>

#include "rig_busload.h"
#include "rig_fixed.h"
#include "rig_target_internal.h"

#define RIG_TARGET_CAP_MASK (RIG_TARGET_BUFFER_SAMPLES - 1u)
#define RIG_SEQ_MASK        0xFFFFFu

#if (RIG_TARGET_BUFFER_SAMPLES < 1024u) || \
    ((RIG_TARGET_BUFFER_SAMPLES & (RIG_TARGET_BUFFER_SAMPLES - 1u)) != 0u)
#error "RIG_TARGET_BUFFER_SAMPLES must be a power of two >= 1024"
#endif

/* ---------------------------------------------------------------- tx side */
uint8_t rig_target_next_counter(rig_target_t *t, rig_msg_t msg)
{
    uint8_t c = t->tx_counter[msg];
    t->tx_counter[msg] = (uint8_t)((c + 1u) & 0x0Fu);
    return c;
}

void rig_target_tx(rig_target_t *t, rig_msg_t msg, const uint8_t *buf, int len)
{
    if (len > 0) {
        (void)t->port.vt->tx(t->port.ctx, rig_proto_id(msg, t->cfg.node), buf, (uint8_t)len);
    }
}

static void rig_target_set_state(rig_target_t *t, rig_state_t s)
{
    if (t->state != s) {
        t->state = s;
        if (t->port.vt->on_state != NULL) {
            t->port.vt->on_state(t->port.ctx, (unsigned)s, t->faults);
        }
    }
}

static void rig_target_send_status(rig_target_t *t)
{
    uint8_t buf[8];
    rig_proto_status_t st;
    rig_proto_counters_t c;
    const rig_target_counters_t *n = &t->cnt;
    const uint32_t pages[RIG_PROTO_COUNTER_PAGES][3] = {
        { n->crc_errors, n->counter_errors, n->lost_frames },
        { n->seq_errors, n->dlc_errors, n->unknown_ids },
        { n->underruns, n->buffer_overflows, n->late_ticks },
        { n->clamps, n->ignored_frames, n->param_rejects },
        { n->worst_lateness_us, 0u, 0u },
    };
    uint8_t p;
    st.counter = rig_target_next_counter(t, RIG_MSG_STATUS);
    st.state = (uint8_t)t->state;
    st.faults = t->faults;
    st.free_samples = (uint16_t)rig_target_free(t);
    st.ramping = (uint8_t)(t->ramping ? 1u : 0u);
    st.fault_axis = 0u; /* one axis: no fault is told apart by its axis */
    st.tick = t->tick;
    rig_target_tx(t, RIG_MSG_STATUS, buf,
                  rig_proto_encode_status(rig_proto_id(RIG_MSG_STATUS, t->cfg.node), &st, buf));
    for (p = 0u; p < RIG_PROTO_COUNTER_PAGES; ++p) {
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

/* One stream frame of kind `msg` with SEQ s->seq and samples v0, v1. */
static void rig_target_send_stream(rig_target_t *t, rig_msg_t msg, rig_stream_encoder_t encode,
                                   rig_proto_stream_t *s, int32_t v0, int32_t v1)
{
    uint8_t buf[8];
    s->counter = rig_target_next_counter(t, msg);
    s->sample[0] = v0;
    s->sample[1] = v1;
    rig_target_tx(t, msg, buf, encode(rig_proto_id(msg, t->cfg.node), s, buf));
}

/* One response frame (and the optional valve and force frames) of ticks a, b. */
static void rig_target_send_pair(rig_target_t *t, const rig_loop_out_t *a, const rig_loop_out_t *b)
{
    rig_proto_stream_t s;
    s.seq = t->resp_seq;
    rig_target_send_stream(t, RIG_MSG_RESPONSE, rig_proto_encode_response, &s, a->pos_mm_q16,
                           b->pos_mm_q16);
    if (t->stream_valve) {
        rig_target_send_stream(t, RIG_MSG_VALVE, rig_proto_encode_valve, &s, a->valve_cmd_q30,
                               b->valve_cmd_q30);
    }
    if (t->stream_force) {
        rig_target_send_stream(t, RIG_MSG_FORCE, rig_proto_encode_force, &s, a->force_n_q8,
                               b->force_n_q8);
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

/* Every stop path: latch the cause, start the ramp if the rig is moving. */
static void rig_target_safe_stop(rig_target_t *t, uint8_t fault_bits, bool to_done)
{
    bool moving = (t->state == RIG_STATE_RUNNING) || t->ramping;
    t->faults = (uint8_t)(t->faults | fault_bits);
    if (moving && !t->ramping) {
        rig_ramp_start(t);
    }
    if (fault_bits != 0u) {
        rig_target_set_state(t, RIG_STATE_FAULT);
    } else if (to_done && moving) {
        rig_target_set_state(t, RIG_STATE_DONE);
    }
}

void rig_target_step_loop(rig_target_t *t, int32_t ref_q16)
{
    t->prev_ref_q16 = t->ref_q16;
    t->ref_q16 = ref_q16;
    rig_loop_step(&t->loop, t->tick, ref_q16, &t->out);
    ++t->tick;
    rig_target_emit(t);
}

/* ---------------------------------------------------------------- buffer */
static void rig_target_clear_buffer(rig_target_t *t)
{
    t->head = 0u;
    t->count = 0u;
    t->expected_seq = 0u;
    t->received = 0u;
    t->drive_len = 0u;
}

static void rig_target_arm(rig_target_t *t)
{
    rig_target_clear_buffer(t);
    t->consumed = 0u;
    t->tick = 0u;
    t->resp_seq = 0u;
    t->pend = false;
    t->ref_q16 = 0;
    t->prev_ref_q16 = 0;
    rig_loop_init(&t->loop, &t->coeffs); /* the virtual rig starts homed, at rest */
    t->out.pos_mm_q16 = 0;
    t->out.true_pos_mm_q16 = 0;
    t->out.vel_mm_s_q16 = 0;
    t->out.valve_cmd_q30 = 0;
    t->out.force_n_q8 = 0;
    rig_target_set_state(t, RIG_STATE_ARMED);
}

/* ---------------------------------------------------------------- tick */
bool rig_target_tick_due(const rig_target_t *t)
{
    return t->ramping || (t->state == RIG_STATE_RUNNING);
}

bool rig_target_tick_ready(const rig_target_t *t)
{
    return t->ramping || ((t->state == RIG_STATE_RUNNING) && (t->count > 0u));
}

void rig_target_tick(rig_target_t *t, uint32_t now_us, uint32_t late_us)
{
    int32_t s;
    int32_t half;
    int32_t step_max;
    int64_t step;
    uint8_t bits = 0u;

    if (late_us > t->cnt.worst_lateness_us) {
        t->cnt.worst_lateness_us = late_us;
    }
    if (late_us > 1000000u / t->coeffs.rate_hz) {
        rig_count(&t->cnt.late_ticks);
    }
    if (t->ramping) {
        rig_ramp_tick(t);
        return;
    }
    if (t->state != RIG_STATE_RUNNING) {
        return;
    }
    if (t->count == 0u) {
        rig_count(&t->cnt.underruns);
        rig_target_safe_stop(t, RIG_FAULT_UNDERRUN, false);
        rig_ramp_tick(t);
        return;
    }
    s = t->buf[t->head];
    t->head = (t->head + 1u) & RIG_TARGET_CAP_MASK;
    --t->count;
    if (t->count == 0u) {
        t->empty_since_us = now_us;
    }

    /* software limits: clamp, count, and stop */
    half = t->coeffs.limits.half_stroke_mm_q16;
    if (s > half) {
        s = half;
        bits |= RIG_FAULT_STROKE_LIMIT;
    } else if (s < -half) {
        s = -half;
        bits |= RIG_FAULT_STROKE_LIMIT;
    }
    step_max = t->coeffs.limits.step_max_mm_q16;
    step = (int64_t)s - t->ref_q16;
    if (step > step_max) {
        s = rig_sat_s32((int64_t)t->ref_q16 + step_max);
        bits |= RIG_FAULT_VELOCITY_LIMIT;
    } else if (step < -(int64_t)step_max) {
        s = rig_sat_s32((int64_t)t->ref_q16 - step_max);
        bits |= RIG_FAULT_VELOCITY_LIMIT;
    }
    ++t->consumed;
    rig_target_step_loop(t, s);
    if (bits != 0u) {
        rig_count(&t->cnt.clamps);
        rig_target_safe_stop(t, bits, false);
    } else if (t->consumed >= t->drive_len) {
        rig_target_flush(t);
        rig_target_set_state(t, RIG_STATE_DONE);
    }
}

/* ---------------------------------------------------------------- rx side */
/* 0: in sequence; 1: accepted after a gap (lost frames counted); -1: repeat. */
static int rig_target_check_counter(rig_target_t *t, rig_msg_t msg, uint8_t counter)
{
    uint8_t d;
    if (!t->rx_synced[msg]) {
        t->rx_synced[msg] = true;
        t->rx_last[msg] = counter;
        return 0;
    }
    d = (uint8_t)((counter - t->rx_last[msg]) & 0x0Fu);
    if (d == 1u) {
        t->rx_last[msg] = counter;
        return 0;
    }
    if ((d >= 2u) && (d <= 7u)) {
        uint32_t k;
        for (k = 1u; k < d; ++k) {
            rig_count(&t->cnt.lost_frames);
        }
        t->rx_last[msg] = counter;
        return 1;
    }
    rig_count(&t->cnt.counter_errors);
    return -1;
}

static void rig_target_resync(rig_target_t *t)
{
    unsigned k;
    for (k = 0u; k < (unsigned)RIG_MSG_N_RX; ++k) {
        t->rx_synced[k] = false;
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
        if (t->received > t->drive_len) { /* padding sample of an odd drive */
            t->count -= t->received - t->drive_len;
            t->received = t->drive_len;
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
        rig_target_clear_buffer(t);
        rig_target_set_state(t, RIG_STATE_IDLE);
        return RIG_TARGET_OK;
    default:
        return rig_target_ignored(t);
    }
}

static rig_target_result_t rig_target_on_drive(rig_target_t *t, const rig_proto_stream_t *d,
                                               int gap)
{
    uint32_t n = 2u;
    uint32_t k;
    if (t->ramping || ((t->state != RIG_STATE_ARMED) && (t->state != RIG_STATE_RUNNING))) {
        return rig_target_ignored(t);
    }
    if ((t->state == RIG_STATE_RUNNING) && (t->received >= t->drive_len)) {
        return rig_target_ignored(t); /* beyond the announced drive length */
    }
    if (gap != 0) {
        rig_target_safe_stop(t, RIG_FAULT_DRIVE_SEQUENCE, false);
        return RIG_TARGET_E_SEQUENCE;
    }
    if (d->seq != t->expected_seq) {
        rig_count(&t->cnt.seq_errors);
        rig_target_safe_stop(t, RIG_FAULT_DRIVE_SEQUENCE, false);
        return RIG_TARGET_E_SEQUENCE;
    }
    if ((t->state == RIG_STATE_RUNNING) && (t->drive_len - t->received == 1u)) {
        n = 1u;
    }
    if (t->count + n > RIG_TARGET_BUFFER_SAMPLES) {
        rig_count(&t->cnt.buffer_overflows);
        rig_target_safe_stop(t, RIG_FAULT_BUFFER_OVERFLOW, false);
        return RIG_TARGET_E_OVERFLOW;
    }
    for (k = 0u; k < n; ++k) {
        t->buf[(t->head + t->count) & RIG_TARGET_CAP_MASK] = d->sample[k];
        ++t->count;
    }
    t->received += n;
    t->expected_seq = (t->expected_seq + 1u) & RIG_SEQ_MASK;
    return RIG_TARGET_OK;
}

rig_target_result_t rig_target_on_frame(rig_target_t *t, uint32_t id, const uint8_t *data,
                                        uint8_t len, uint32_t now_us)
{
    rig_msg_t msg = rig_proto_classify(id, t->cfg.node);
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
            (void)rig_target_check_counter(t, msg, c.counter);
        } else if (rig_target_check_counter(t, msg, c.counter) < 0) {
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
        if (rig_target_check_counter(t, msg, counter) < 0) {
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
        if (rig_target_check_counter(t, msg, p.counter) < 0) {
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
        gap = rig_target_check_counter(t, msg, d.counter);
        if (gap < 0) {
            return RIG_TARGET_E_COUNTER;
        }
        t->last_host_us = now_us;
        return rig_target_on_drive(t, &d, gap);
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
    uint32_t timeout_us = t->coeffs.heartbeat_timeout_ms * 1000u;
    if ((t->state == RIG_STATE_RUNNING) && !t->ramping) {
        if (rig_target_elapsed(now_us, t->last_host_us) > timeout_us) {
            rig_target_safe_stop(t, RIG_FAULT_HEARTBEAT, false);
        } else if (t->count > 0u) {
            t->empty_since_us = now_us;
        } else if (t->cfg.free_run && (rig_target_elapsed(now_us, t->empty_since_us) >
                                       rig_target_free_run_stall_us(timeout_us))) {
            rig_count(&t->cnt.underruns);
            rig_target_safe_stop(t, RIG_FAULT_UNDERRUN, false);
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

int rig_target_bus_fits(const rig_coeffs_t *c, uint32_t rate_hz, bool valve, bool force)
{
    const rig_busload_cfg_t bl = { rate_hz, 1u, (uint8_t)(valve ? 1u : 0u),
                                   (uint8_t)(force ? 1u : 0u), 0u };
    return rig_busload_fits(&bl, c->bus_bitrate);
}

rig_target_result_t rig_target_init(rig_target_t *t, const rig_target_config_t *cfg,
                                    const rig_coeffs_t *coeffs, const rig_port_t *port,
                                    uint32_t now_us)
{
    unsigned k;
    if ((t == NULL) || (cfg == NULL) || (coeffs == NULL) || (port == NULL) || (port->vt == NULL) ||
        (port->vt->tx == NULL) || (cfg->node < RIG_PROTO_NODE_MIN) ||
        (cfg->node > RIG_PROTO_NODE_MAX) || (coeffs->rate_hz == 0u)) {
        return RIG_TARGET_E_ARG;
    }
    /* a bus of known bit rate that cannot carry the play; the start-up
     * conversion refuses it first, with the plant file's line */
    if (!rig_target_bus_fits(coeffs, coeffs->rate_hz, false, false)) {
        return RIG_TARGET_E_ARG;
    }
    t->cfg = *cfg;
    t->port = *port;
    t->coeffs = *coeffs;
    t->state = RIG_STATE_IDLE;
    t->faults = 0u;
    t->ramping = false;
    t->stream_valve = false;
    t->stream_force = false;
    for (k = 0u; k < RIG_TARGET_BUFFER_SAMPLES; ++k) {
        t->buf[k] = 0;
    }
    rig_target_clear_buffer(t);
    t->consumed = 0u;
    t->tick = 0u;
    t->ref_q16 = 0;
    t->prev_ref_q16 = 0;
    {
        const int64_t zero = 0, one = 1;
        rig_ramps_start(&t->ramp, 1u, &zero, &zero, &one);
    }
    t->settle_ticks = 0u;
    t->pend = false;
    t->resp_seq = 0u;
    for (k = 0u; k < (unsigned)RIG_MSG_N_RX; ++k) {
        t->rx_last[k] = 0u;
        t->rx_synced[k] = false;
    }
    for (k = 0u; k < (unsigned)RIG_MSG_N; ++k) {
        t->tx_counter[k] = 0u;
    }
    t->last_host_us = now_us;
    t->empty_since_us = now_us;
    t->last_status_us = now_us;
    t->status_sent = false;
    {
        rig_target_counters_t zero = { 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u };
        t->cnt = zero;
    }
    rig_loop_init(&t->loop, &t->coeffs);
    t->out.pos_mm_q16 = 0;
    t->out.true_pos_mm_q16 = 0;
    t->out.vel_mm_s_q16 = 0;
    t->out.valve_cmd_q30 = 0;
    t->out.force_n_q8 = 0;
    t->pend_out = t->out;
    return RIG_TARGET_OK;
}
