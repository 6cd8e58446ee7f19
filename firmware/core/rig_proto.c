/* rig_proto.c - wire <-> Q conversion and frame (de)coding through the
 * generated rig_can_* functions. See rig_proto.h. */
#include "rig_proto.h"

#include <stddef.h>

#include "rig_crc8.h"
#include "rig_fixed.h"

static const uint32_t rig_proto_base[RIG_MSG_N] = {
    RIG_CAN_RIG_COMMAND_FRAME_ID - 1u,       RIG_CAN_RIG_HEARTBEAT_FRAME_ID - 1u,
    RIG_CAN_RIG_PARAM_REQUEST_FRAME_ID - 1u, RIG_CAN_RIG_DRIVE_FRAME_ID - 1u,
    RIG_CAN_RIG_PARAM_ACK_FRAME_ID - 1u,     RIG_CAN_RIG_STATUS_FRAME_ID - 1u,
    RIG_CAN_RIG_COUNTERS_FRAME_ID - 1u,      RIG_CAN_RIG_RESPONSE_FRAME_ID - 1u,
    RIG_CAN_RIG_VALVE_FRAME_ID - 1u,         RIG_CAN_RIG_FORCE_FRAME_ID - 1u,
    RIG_CAN_RIG_ACCEL_FRAME_ID - 1u,
};

static const uint8_t rig_proto_len[RIG_MSG_N] = {
    RIG_CAN_RIG_COMMAND_LENGTH,  RIG_CAN_RIG_HEARTBEAT_LENGTH, RIG_CAN_RIG_PARAM_REQUEST_LENGTH,
    RIG_CAN_RIG_DRIVE_LENGTH,    RIG_CAN_RIG_PARAM_ACK_LENGTH, RIG_CAN_RIG_STATUS_LENGTH,
    RIG_CAN_RIG_COUNTERS_LENGTH, RIG_CAN_RIG_RESPONSE_LENGTH,  RIG_CAN_RIG_VALVE_LENGTH,
    RIG_CAN_RIG_FORCE_LENGTH,    RIG_CAN_RIG_ACCEL_LENGTH,
};

/* The kinds with one stream per axis (the DBC's RIG_<KIND>_<a>). */
static bool rig_proto_per_axis(rig_msg_t msg)
{
    return (msg == RIG_MSG_DRIVE) || (msg == RIG_MSG_RESPONSE) || (msg == RIG_MSG_VALVE) ||
           (msg == RIG_MSG_ACCEL);
}

uint32_t rig_proto_id(rig_msg_t msg, uint8_t node)
{
    if ((unsigned)msg >= (unsigned)RIG_MSG_N) {
        return 0u;
    }
    return rig_proto_base[msg] + ((uint32_t)node & RIG_PROTO_NODE_MASK);
}

uint32_t rig_proto_id_axis(rig_msg_t msg, uint8_t axis, uint8_t node)
{
    if ((unsigned)msg >= (unsigned)RIG_MSG_N) {
        return 0u;
    }
    if (axis == 0u) {
        return rig_proto_id(msg, node);
    }
    if (!rig_proto_per_axis(msg) || (axis >= RIG_PROTO_AXES_MAX)) {
        return 0u;
    }
    return rig_proto_id(msg, node) + RIG_PROTO_AXIS_ID_STRIDE * (uint32_t)axis;
}

rig_msg_t rig_proto_classify_axis(uint32_t id, uint8_t node, uint8_t axes, uint8_t *axis)
{
    unsigned k;
    uint32_t base;
    uint32_t a;
    *axis = 0u;
    if ((id > 0x7FFu) || ((id & RIG_PROTO_NODE_MASK) != ((uint32_t)node & RIG_PROTO_NODE_MASK))) {
        return RIG_MSG_UNKNOWN;
    }
    base = id & ~(uint32_t)RIG_PROTO_NODE_MASK;
    for (k = 0u; k < (unsigned)RIG_MSG_N; ++k) {
        if (base == rig_proto_base[k]) {
            return (rig_msg_t)k;
        }
        /* axis a's stream: axis 1's base + a * stride, within the target's axes */
        if (rig_proto_per_axis((rig_msg_t)k) && (base > rig_proto_base[k]) &&
            (((base - rig_proto_base[k]) % RIG_PROTO_AXIS_ID_STRIDE) == 0u)) {
            a = (base - rig_proto_base[k]) / RIG_PROTO_AXIS_ID_STRIDE;
            if (a < (uint32_t)axes) {
                *axis = (uint8_t)a;
                return (rig_msg_t)k;
            }
        }
    }
    return RIG_MSG_UNKNOWN;
}

rig_msg_t rig_proto_classify(uint32_t id, uint8_t node)
{
    uint8_t axis;
    return rig_proto_classify_axis(id, node, 1u, &axis);
}

uint8_t rig_proto_dlc(rig_msg_t msg)
{
    return ((unsigned)msg < (unsigned)RIG_MSG_N) ? rig_proto_len[msg] : 0u;
}

bool rig_proto_crc_ok(uint32_t id, const uint8_t *data, uint8_t len)
{
    return (len >= 1u) && (rig_crc8_frame(id, data, len) == data[0]);
}

/* ---------------------------------------------------------------- scaling */
int16_t rig_proto_mm_to_wire(int32_t mm_q16)
{
    /* raw = q16 * 100 / 65536 = q16 * 25 / 16384, rounded ties away from zero */
    int64_t raw = rig_rshift_round((int64_t)mm_q16 * 25, 14u);
    return (int16_t)rig_clamp_s64(raw, INT16_MIN, INT16_MAX);
}

int32_t rig_proto_mm_from_wire(int16_t raw)
{
    /* q16 = raw * 65536 / 100 = raw * 16384 / 25, rounded ties away from zero */
    int64_t n = (int64_t)raw * 16384;
    int64_t q = (n >= 0) ? ((n + 12) / 25) : -((-n + 12) / 25);
    return (int32_t)q;
}

int16_t rig_proto_valve_to_wire(int32_t valve_q30)
{
    int64_t raw = rig_rshift_round((int64_t)valve_q30, 15u);
    return (int16_t)rig_clamp_s64(raw, INT16_MIN, INT16_MAX);
}

int32_t rig_proto_valve_from_wire(int16_t raw)
{
    return (int32_t)raw * 32768;
}

/* The DBC's FORCE0/1 scale is 4 N: raw = q8 / 2^10. */
int16_t rig_proto_force_to_wire(int32_t force_n_q8)
{
    int64_t raw = rig_rshift_round((int64_t)force_n_q8, 10u);
    return (int16_t)rig_clamp_s64(raw, INT16_MIN, INT16_MAX);
}

int32_t rig_proto_force_from_wire(int16_t raw)
{
    return (int32_t)raw * 1024;
}

/* The DBC's ACCEL0/1 scale is 0.01 m/s^2, the position's 0.01 mm: the same
 * arithmetic on m/s^2 Q16.16. */
int16_t rig_proto_accel_to_wire(int32_t accel_q16)
{
    return rig_proto_mm_to_wire(accel_q16);
}

int32_t rig_proto_accel_from_wire(int16_t raw)
{
    return rig_proto_mm_from_wire(raw);
}

/* ---------------------------------------------------------------- helpers */
/* Packs twice: once to get the bytes the CRC covers, once with the CRC set. */
#define RIG_PROTO_PACK(fn, id, msgp, buf, len)            \
    do {                                                  \
        (msgp)->crc = 0u;                                 \
        if (fn((buf), (msgp), 8u) != (int)(len)) {        \
            return -1;                                    \
        }                                                 \
        (msgp)->crc = rig_crc8_frame((id), (buf), (len)); \
        if (fn((buf), (msgp), 8u) != (int)(len)) {        \
            return -1;                                    \
        }                                                 \
        return (int)(len);                                \
    } while (0)

/* The multiplexed parameter value lives in one field per PARAM_ID
 * (rig_proto_params.h); the request and the ack have the same fields. NULL
 * for an unknown id. */
#define RIG_PROTO_PARAM_CASE(NAME, field, id, access, scope, min, max) \
    case RIG_PARAM_##NAME:                                             \
        return &m->field;
#define RIG_PROTO_PARAM_FIELD_FN(fn, type)             \
    static int32_t *fn(type *m, uint8_t id)            \
    {                                                  \
        switch (id) {                                  \
            RIG_PROTO_PARAM_LIST(RIG_PROTO_PARAM_CASE) \
        default:                                       \
            return NULL;                               \
        }                                              \
    }
RIG_PROTO_PARAM_FIELD_FN(rig_proto_request_field, struct rig_can_rig_param_request_t)
RIG_PROTO_PARAM_FIELD_FN(rig_proto_ack_field, struct rig_can_rig_param_ack_t)
#undef RIG_PROTO_PARAM_FIELD_FN
#undef RIG_PROTO_PARAM_CASE

/* ---------------------------------------------------------------- decode */
int rig_proto_decode_command(const uint8_t *data, uint8_t len, rig_proto_command_t *out)
{
    struct rig_can_rig_command_t m;
    if ((len != RIG_CAN_RIG_COMMAND_LENGTH) || (rig_can_rig_command_unpack(&m, data, len) != 0)) {
        return -1;
    }
    out->counter = m.counter;
    out->code = m.code;
    out->drive_length = m.drive_length;
    return 0;
}

int rig_proto_decode_heartbeat(const uint8_t *data, uint8_t len, uint8_t *counter)
{
    struct rig_can_rig_heartbeat_t m;
    if ((len != RIG_CAN_RIG_HEARTBEAT_LENGTH) ||
        (rig_can_rig_heartbeat_unpack(&m, data, len) != 0)) {
        return -1;
    }
    *counter = m.counter;
    return 0;
}

int rig_proto_decode_param(const uint8_t *data, uint8_t len, rig_proto_param_t *out)
{
    struct rig_can_rig_param_request_t m;
    const int32_t *v;
    if ((len != RIG_CAN_RIG_PARAM_REQUEST_LENGTH) ||
        (rig_can_rig_param_request_unpack(&m, data, len) != 0)) {
        return -1;
    }
    out->counter = m.counter;
    out->op = m.op;
    out->param_id = m.param_id;
    out->axis = m.axis;
    v = rig_proto_request_field(&m, m.param_id);
    out->value = (v != NULL) ? *v : 0;
    out->result = 0u;
    return 0;
}

int rig_proto_decode_drive(const uint8_t *data, uint8_t len, rig_proto_stream_t *out)
{
    struct rig_can_rig_drive_t m;
    if ((len != RIG_CAN_RIG_DRIVE_LENGTH) || (rig_can_rig_drive_unpack(&m, data, len) != 0)) {
        return -1;
    }
    out->counter = m.counter;
    out->seq = m.seq;
    out->sample[0] = rig_proto_mm_from_wire(m.sample0);
    out->sample[1] = rig_proto_mm_from_wire(m.sample1);
    return 0;
}

int rig_proto_decode_response(const uint8_t *data, uint8_t len, rig_proto_stream_t *out)
{
    struct rig_can_rig_response_t m;
    if ((len != RIG_CAN_RIG_RESPONSE_LENGTH) || (rig_can_rig_response_unpack(&m, data, len) != 0)) {
        return -1;
    }
    out->counter = m.counter;
    out->seq = m.seq;
    out->sample[0] = rig_proto_mm_from_wire(m.position0);
    out->sample[1] = rig_proto_mm_from_wire(m.position1);
    return 0;
}

int rig_proto_decode_accel(const uint8_t *data, uint8_t len, rig_proto_stream_t *out)
{
    struct rig_can_rig_accel_t m;
    if ((len != RIG_CAN_RIG_ACCEL_LENGTH) || (rig_can_rig_accel_unpack(&m, data, len) != 0)) {
        return -1;
    }
    out->counter = m.counter;
    out->seq = m.seq;
    out->sample[0] = rig_proto_accel_from_wire(m.accel0);
    out->sample[1] = rig_proto_accel_from_wire(m.accel1);
    return 0;
}

/* ---------------------------------------------------------------- encode */
int rig_proto_encode_command(uint32_t id, const rig_proto_command_t *in, uint8_t *buf)
{
    struct rig_can_rig_command_t m;
    (void)rig_can_rig_command_init(&m);
    m.counter = (uint8_t)(in->counter & 0x0Fu);
    m.code = (uint8_t)(in->code & 0x0Fu);
    m.drive_length = in->drive_length;
    RIG_PROTO_PACK(rig_can_rig_command_pack, id, &m, buf, RIG_CAN_RIG_COMMAND_LENGTH);
}

int rig_proto_encode_heartbeat(uint32_t id, uint8_t counter, uint8_t *buf)
{
    struct rig_can_rig_heartbeat_t m;
    (void)rig_can_rig_heartbeat_init(&m);
    m.counter = (uint8_t)(counter & 0x0Fu);
    RIG_PROTO_PACK(rig_can_rig_heartbeat_pack, id, &m, buf, RIG_CAN_RIG_HEARTBEAT_LENGTH);
}

static int rig_proto_encode_param_request(uint32_t id, const rig_proto_param_t *in, uint8_t *buf)
{
    struct rig_can_rig_param_request_t m;
    int32_t *v;
    (void)rig_can_rig_param_request_init(&m);
    m.counter = (uint8_t)(in->counter & 0x0Fu);
    m.op = (uint8_t)(in->op & 0x0Fu);
    m.param_id = in->param_id;
    m.axis = (uint8_t)(in->axis & 0x0Fu);
    v = rig_proto_request_field(&m, in->param_id);
    if (v != NULL) {
        *v = in->value;
    }
    RIG_PROTO_PACK(rig_can_rig_param_request_pack, id, &m, buf, RIG_CAN_RIG_PARAM_REQUEST_LENGTH);
}

int rig_proto_encode_param(uint32_t id, bool ack, const rig_proto_param_t *in, uint8_t *buf)
{
    struct rig_can_rig_param_ack_t m;
    int32_t *v;
    if (!ack) {
        return rig_proto_encode_param_request(id, in, buf);
    }
    (void)rig_can_rig_param_ack_init(&m);
    m.counter = (uint8_t)(in->counter & 0x0Fu);
    m.op = (uint8_t)(in->op & 0x0Fu);
    m.param_id = in->param_id;
    m.result = (uint8_t)(in->result & 0x0Fu);
    m.axis = (uint8_t)(in->axis & 0x0Fu);
    v = rig_proto_ack_field(&m, in->param_id);
    if (v != NULL) {
        *v = in->value;
    }
    RIG_PROTO_PACK(rig_can_rig_param_ack_pack, id, &m, buf, RIG_CAN_RIG_PARAM_ACK_LENGTH);
}

int rig_proto_encode_drive(uint32_t id, const rig_proto_stream_t *in, uint8_t *buf)
{
    struct rig_can_rig_drive_t m;
    (void)rig_can_rig_drive_init(&m);
    m.counter = (uint8_t)(in->counter & 0x0Fu);
    m.seq = in->seq & 0xFFFFFu;
    m.sample0 = rig_proto_mm_to_wire(in->sample[0]);
    m.sample1 = rig_proto_mm_to_wire(in->sample[1]);
    RIG_PROTO_PACK(rig_can_rig_drive_pack, id, &m, buf, RIG_CAN_RIG_DRIVE_LENGTH);
}

int rig_proto_encode_response(uint32_t id, const rig_proto_stream_t *in, uint8_t *buf)
{
    struct rig_can_rig_response_t m;
    (void)rig_can_rig_response_init(&m);
    m.counter = (uint8_t)(in->counter & 0x0Fu);
    m.seq = in->seq & 0xFFFFFu;
    m.position0 = rig_proto_mm_to_wire(in->sample[0]);
    m.position1 = rig_proto_mm_to_wire(in->sample[1]);
    RIG_PROTO_PACK(rig_can_rig_response_pack, id, &m, buf, RIG_CAN_RIG_RESPONSE_LENGTH);
}

int rig_proto_encode_valve(uint32_t id, const rig_proto_stream_t *in, uint8_t *buf)
{
    struct rig_can_rig_valve_t m;
    (void)rig_can_rig_valve_init(&m);
    m.counter = (uint8_t)(in->counter & 0x0Fu);
    m.seq = in->seq & 0xFFFFFu;
    m.valve0 = rig_proto_valve_to_wire(in->sample[0]);
    m.valve1 = rig_proto_valve_to_wire(in->sample[1]);
    RIG_PROTO_PACK(rig_can_rig_valve_pack, id, &m, buf, RIG_CAN_RIG_VALVE_LENGTH);
}

int rig_proto_encode_force(uint32_t id, const rig_proto_stream_t *in, uint8_t *buf)
{
    struct rig_can_rig_force_t m;
    (void)rig_can_rig_force_init(&m);
    m.counter = (uint8_t)(in->counter & 0x0Fu);
    m.seq = in->seq & 0xFFFFFu;
    m.force0 = rig_proto_force_to_wire(in->sample[0]);
    m.force1 = rig_proto_force_to_wire(in->sample[1]);
    RIG_PROTO_PACK(rig_can_rig_force_pack, id, &m, buf, RIG_CAN_RIG_FORCE_LENGTH);
}

/* Every axis's RIG_ACCEL_<a> has axis 1's layout (check_dbc.py), so one
 * packer serves them all; the CRC covers the axis's own id. The same holds
 * for the drive, response and valve packers above. */
int rig_proto_encode_accel(uint32_t id, const rig_proto_stream_t *in, uint8_t *buf)
{
    struct rig_can_rig_accel_t m;
    (void)rig_can_rig_accel_init(&m);
    m.counter = (uint8_t)(in->counter & 0x0Fu);
    m.seq = in->seq & 0xFFFFFu;
    m.accel0 = rig_proto_accel_to_wire(in->sample[0]);
    m.accel1 = rig_proto_accel_to_wire(in->sample[1]);
    RIG_PROTO_PACK(rig_can_rig_accel_pack, id, &m, buf, RIG_CAN_RIG_ACCEL_LENGTH);
}

int rig_proto_encode_status(uint32_t id, const rig_proto_status_t *in, uint8_t *buf)
{
    struct rig_can_rig_status_t m;
    (void)rig_can_rig_status_init(&m);
    m.counter = (uint8_t)(in->counter & 0x0Fu);
    m.state = (uint8_t)(in->state & 0x0Fu);
    m.faults = in->faults;
    m.free_samples = (in->free_samples > 4095u) ? 4095u : in->free_samples;
    m.ramping = (uint8_t)(in->ramping != 0u);
    m.fault_axis = (uint8_t)((in->fault_axis > RIG_PROTO_AXES_MAX) ? 0u : in->fault_axis);
    m.tick = in->tick & 0xFFFFFFu;
    RIG_PROTO_PACK(rig_can_rig_status_pack, id, &m, buf, RIG_CAN_RIG_STATUS_LENGTH);
}

int rig_proto_encode_counters(uint32_t id, const rig_proto_counters_t *in, uint8_t *buf)
{
    struct rig_can_rig_counters_t m;
    uint16_t v0 = (uint16_t)(in->value[0] & 0xFFFFu);
    uint16_t v1 = (uint16_t)(in->value[1] & 0xFFFFu);
    uint16_t v2 = (uint16_t)(in->value[2] & 0xFFFFu);
    (void)rig_can_rig_counters_init(&m);
    m.counter = (uint8_t)(in->counter & 0x0Fu);
    m.page = in->page;
    switch (in->page) {
    case 0u:
        m.crc_errors = v0;
        m.counter_errors = v1;
        m.lost_frames = v2;
        break;
    case 1u:
        m.seq_errors = v0;
        m.dlc_errors = v1;
        m.unknown_ids = v2;
        break;
    case 2u:
        m.underruns = v0;
        m.buffer_overflows = v1;
        m.late_ticks = v2;
        break;
    case 3u:
        m.clamps = v0;
        m.ignored_frames = v1;
        m.param_rejects = v2;
        break;
    case 4u:
        m.worst_lateness_us = in->value[0];
        break;
    case RIG_PROTO_COUNTER_PAGE_EXT:
        m.faults_ext = v0;
        break;
    default:
        return -1;
    }
    RIG_PROTO_PACK(rig_can_rig_counters_pack, id, &m, buf, RIG_CAN_RIG_COUNTERS_LENGTH);
}
