/* rig_proto.h - the wire <-> Q-format layer of the ilcrig CAN protocol.
 *
 * The one place where DBC scaling meets the core's Q formats, written once;
 * every byte goes through the generated pack/unpack code (firmware/generated,
 * from can_dbc/rig.dbc) and the CRC-8 of rig_crc8. The frame handlers in
 * rig_target.c and rig_target_param.c use only this module. can_dbc/PROTOCOL.md
 * documents the frames.
 *
 * Wire scaling (DBC) -> core Q format:
 *   drive / response position: s16, 0.01 mm   <-> mm Q16.16
 *   valve command:             s16, 2^-15      <-> Q1.30
 *   load cell force:           s16, 4 N        <-> N Q24.8
 *   remote acceleration:       s16, 0.01 m/s^2 <-> m/s^2 Q16.16
 *   gains: s32 nano units (1e-9); stroke, velocity: s32 milli units (um, um/s); acceleration: s32 mm/s^2
 */
#ifndef RIG_PROTO_H
#define RIG_PROTO_H

#include <stdbool.h>
#include <stdint.h>

#include "rig_can.h" /* generated from can_dbc/rig.dbc: ids, lengths, value tables */
#include "rig_proto_params.h"

/* The protocol version: the N of can_dbc/rig.dbc's VERSION "ilcrig-rig-N",
 * answered to a PROTOCOL_VERSION read (the ctest target_dbc_matches_tables
 * checks that the two agree). */
#define RIG_PROTO_VERSION   3
#define RIG_PROTO_NODE_MIN  1u
#define RIG_PROTO_NODE_MAX  31u
#define RIG_PROTO_NODE_MASK 0x01Fu /* node id sits in the low 5 bits */

/* Axes (protocol 3): axis a = 1..RIG_PROTO_AXES_MAX has its own drive,
 * response, valve and remote-sensor (RIG_ACCEL) streams at axis 1's id plus
 * RIG_PROTO_AXIS_ID_STRIDE * (a - 1), each with its own counter and SEQ; the
 * other messages (and RIG_FORCE) are axis 1's only. Axis indices below are
 * 0-based (the wire's AXIS field). */
#define RIG_PROTO_AXES_MAX       4u
#define RIG_PROTO_AXIS_ID_STRIDE 0x100u

/* Message kinds (index into per-message tables). */
typedef enum rig_msg {
    RIG_MSG_COMMAND = 0, /* host -> target: the first RIG_MSG_N_RX kinds */
    RIG_MSG_HEARTBEAT,
    RIG_MSG_PARAM_REQUEST,
    RIG_MSG_DRIVE,
    RIG_MSG_PARAM_ACK, /* target -> host */
    RIG_MSG_STATUS,
    RIG_MSG_COUNTERS,
    RIG_MSG_RESPONSE,
    RIG_MSG_VALVE,
    RIG_MSG_FORCE,
    RIG_MSG_ACCEL,  /* remote sensor of a coupled specimen (protocol 3) */
    RIG_MSG_UNKNOWN /* not one of the node's ids; = RIG_MSG_N */
} rig_msg_t;
#define RIG_MSG_N_RX 4u  /* host -> target kinds */
#define RIG_MSG_N    11u /* every kind, RIG_MSG_UNKNOWN not counted */

/* Value tables of the DBC (cantools' *_CHOICE macros). */
enum rig_proto_cmd {
    RIG_CMD_ARM = RIG_CAN_RIG_COMMAND_CODE_ARM_CHOICE,
    RIG_CMD_DISARM = RIG_CAN_RIG_COMMAND_CODE_DISARM_CHOICE,
    RIG_CMD_START = RIG_CAN_RIG_COMMAND_CODE_START_CHOICE,
    RIG_CMD_STOP = RIG_CAN_RIG_COMMAND_CODE_STOP_CHOICE,
    RIG_CMD_ABORT = RIG_CAN_RIG_COMMAND_CODE_ABORT_CHOICE,
    RIG_CMD_RESET = RIG_CAN_RIG_COMMAND_CODE_RESET_CHOICE
};
enum rig_proto_op {
    RIG_PARAM_OP_WRITE = RIG_CAN_RIG_PARAM_REQUEST_OP_WRITE_CHOICE,
    RIG_PARAM_OP_READ = RIG_CAN_RIG_PARAM_REQUEST_OP_READ_CHOICE
};
enum rig_proto_result {
    RIG_PARAM_OK = RIG_CAN_RIG_PARAM_ACK_RESULT_OK_CHOICE,
    RIG_PARAM_UNKNOWN = RIG_CAN_RIG_PARAM_ACK_RESULT_UNKNOWN_PARAM_CHOICE,
    RIG_PARAM_OUT_OF_RANGE = RIG_CAN_RIG_PARAM_ACK_RESULT_OUT_OF_RANGE_CHOICE,
    RIG_PARAM_READ_ONLY = RIG_CAN_RIG_PARAM_ACK_RESULT_READ_ONLY_CHOICE,
    RIG_PARAM_BUSY = RIG_CAN_RIG_PARAM_ACK_RESULT_BUSY_CHOICE,
    RIG_PARAM_UNSUPPORTED = RIG_CAN_RIG_PARAM_ACK_RESULT_UNSUPPORTED_CHOICE,
    RIG_PARAM_BAD_OP = RIG_CAN_RIG_PARAM_ACK_RESULT_BAD_OP_CHOICE,
    RIG_PARAM_BAD_AXIS = RIG_CAN_RIG_PARAM_ACK_RESULT_BAD_AXIS_CHOICE
};
/* PARAM_ID values: rig_proto_params.h. */

typedef struct rig_proto_command {
    uint8_t counter;
    uint8_t code;
    uint32_t drive_length; /* samples */
} rig_proto_command_t;

/* Drive, response, valve, force and accel frames: frame SEQ carries samples 2*SEQ, 2*SEQ+1. */
typedef struct rig_proto_stream {
    uint8_t counter;
    uint32_t seq;      /* 20 bits on the wire */
    int32_t sample[2]; /* mm Q16.16 (drive, response), Q1.30 (valve), N Q24.8 (force)
                          or m/s^2 Q16.16 (accel) */
} rig_proto_stream_t;

typedef struct rig_proto_param {
    uint8_t counter;
    uint8_t op;
    uint8_t param_id;
    uint8_t axis;   /* 0-based axis of a per-axis parameter, 0 for a shared one; 4 bits */
    int32_t value;  /* raw wire value; scaling per PARAM_ID (PROTOCOL.md) */
    uint8_t result; /* ack only */
} rig_proto_param_t;

typedef struct rig_proto_status {
    uint8_t counter;
    uint8_t state;
    uint8_t faults;
    uint16_t free_samples; /* saturated to 4095 */
    uint8_t ramping;
    uint8_t fault_axis; /* 1..4: the axis whose fault started the ramp; 0: none, or no axis's */
    uint32_t tick;      /* mod 2^24 on the wire */
} rig_proto_status_t;

/* RIG_COUNTERS pages: 0..3 the fault counters, 4 the worst lateness, 5 (a
 * target of 2 axes or more only) FAULTS_EXT. */
#define RIG_PROTO_COUNTER_PAGES      5u /* the pages of a single-axis target */
#define RIG_PROTO_COUNTER_PAGES_AXES 6u /* with 2 axes or more */
#define RIG_PROTO_COUNTER_PAGE_EXT   5u

/* FAULTS_EXT bits (RIG_COUNTERS page 5). */
#define RIG_PROTO_FAULT_EXT_WARP 0x0001u /* the axes' weighted sum beyond LIMIT_WARP */

typedef struct rig_proto_counters {
    uint8_t counter;
    uint8_t page;      /* 0..5 (RIG_PROTO_COUNTER_PAGES_AXES) */
    uint32_t value[3]; /* pages 0..3: mod 2^16 on the wire; page 4: value[0], 32 bits;
                          page 5: value[0], the FAULTS_EXT bits */
} rig_proto_counters_t;

/* ---- ids */
/* Frame id of a message kind for a node (node 1..31), axis 1's. */
uint32_t rig_proto_id(rig_msg_t msg, uint8_t node);
/* Frame id of a message kind of 0-based axis `axis` for a node; 0 when the
 * kind has no such axis (only the streams but RIG_FORCE are per axis). */
uint32_t rig_proto_id_axis(rig_msg_t msg, uint8_t axis, uint8_t node);
/* Message kind of a received 11-bit id for this node; RIG_MSG_UNKNOWN when the
 * id is not one of the node's ids. Axis 1's ids only. */
rig_msg_t rig_proto_classify(uint32_t id, uint8_t node);
/* As rig_proto_classify, for a target of `axes` axes (1..RIG_PROTO_AXES_MAX):
 * the streams of axes 1..axes are the node's ids, *axis the 0-based axis
 * (0 for a kind that is not per axis). */
rig_msg_t rig_proto_classify_axis(uint32_t id, uint8_t node, uint8_t axes, uint8_t *axis);
/* DBC length of a message kind. */
uint8_t rig_proto_dlc(rig_msg_t msg);

/* ---- E2E */
/* True when byte 0 holds the CRC-8 of (id, data[1..len-1]). */
bool rig_proto_crc_ok(uint32_t id, const uint8_t *data, uint8_t len);

/* ---- scaling, written once */
int16_t rig_proto_mm_to_wire(int32_t mm_q16);        /* round(q16*100/65536), saturated */
int32_t rig_proto_mm_from_wire(int16_t raw);         /* round(raw*65536/100) */
int16_t rig_proto_valve_to_wire(int32_t valve_q30);  /* round(q30/2^15), saturated */
int32_t rig_proto_valve_from_wire(int16_t raw);      /* raw * 2^15 */
int16_t rig_proto_force_to_wire(int32_t force_n_q8); /* round(q8/(4*256)), saturated */
int32_t rig_proto_force_from_wire(int16_t raw);      /* raw * 4 * 256 */
int16_t rig_proto_accel_to_wire(int32_t accel_q16);  /* m/s^2: round(q16*100/65536), saturated */
int32_t rig_proto_accel_from_wire(int16_t raw);      /* round(raw*65536/100) */

/* ---- decode (host -> target). Each returns 0, or -1 when len is not the DBC
 * length or unpacking fails. CRC and counter are checked by the caller. */
int rig_proto_decode_command(const uint8_t *data, uint8_t len, rig_proto_command_t *out);
int rig_proto_decode_heartbeat(const uint8_t *data, uint8_t len, uint8_t *counter);
int rig_proto_decode_param(const uint8_t *data, uint8_t len, rig_proto_param_t *out);
int rig_proto_decode_drive(const uint8_t *data, uint8_t len, rig_proto_stream_t *out);
/* Target -> host streams, for tests and the host-side tools. */
int rig_proto_decode_response(const uint8_t *data, uint8_t len, rig_proto_stream_t *out);
int rig_proto_decode_accel(const uint8_t *data, uint8_t len, rig_proto_stream_t *out);

/* ---- encode (target -> host, and host -> target for tests). Each packs into
 * buf[8] with the CRC for `id` and returns the length, or -1. */
int rig_proto_encode_command(uint32_t id, const rig_proto_command_t *in, uint8_t *buf);
int rig_proto_encode_heartbeat(uint32_t id, uint8_t counter, uint8_t *buf);
int rig_proto_encode_param(uint32_t id, bool ack, const rig_proto_param_t *in, uint8_t *buf);
int rig_proto_encode_drive(uint32_t id, const rig_proto_stream_t *in, uint8_t *buf);
int rig_proto_encode_response(uint32_t id, const rig_proto_stream_t *in, uint8_t *buf);
int rig_proto_encode_valve(uint32_t id, const rig_proto_stream_t *in, uint8_t *buf);
int rig_proto_encode_force(uint32_t id, const rig_proto_stream_t *in, uint8_t *buf);
int rig_proto_encode_accel(uint32_t id, const rig_proto_stream_t *in, uint8_t *buf);
int rig_proto_encode_status(uint32_t id, const rig_proto_status_t *in, uint8_t *buf);
int rig_proto_encode_counters(uint32_t id, const rig_proto_counters_t *in, uint8_t *buf);

#endif /* RIG_PROTO_H */
