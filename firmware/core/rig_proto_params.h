/* rig_proto_params.h - the one table of the parameter protocol
 * (RIG_PARAM_REQUEST / RIG_PARAM_ACK, can_dbc/PROTOCOL.md). It generates the
 * PARAM_ID enum here, the field selectors of rig_proto.c and the get, write
 * and known-id checks of rig_target_param.c.
 *
 * X(NAME, field, id, access, scope, min, max)
 *   NAME    the multiplexed value signal in can_dbc/rig.dbc
 *   field   its member in the generated struct rig_can_rig_param_*_t
 *   id      PARAM_ID: the signal's multiplexer id in the DBC
 *   access  RW   written in IDLE and ARMED;
 *           IDLE written in IDLE only;
 *           RO   read-only (a write answers READ_ONLY)
 *   scope   AX   one value per axis: the request's AXIS (0-based) picks it;
 *           SH   shared by every axis: AXIS must be 0 (else BAD_AXIS)
 *   min, max  the signal's range in raw wire units (the DBC's [min|max]
 *           divided by the signal's scale); a write outside it answers
 *           OUT_OF_RANGE and changes nothing
 * Shared ranges come from rig_ranges.h and rig_config.h. The ctest
 * target_dbc_matches_tables (tests/target/check_dbc.py) checks every id, name,
 * min and max against the DBC, and the shared ranges against the plant table.
 */
#ifndef RIG_PROTO_PARAMS_H
#define RIG_PROTO_PARAMS_H

#include <stdint.h>

#include "rig_config.h"
#include "rig_ranges.h"

/* clang-format off */
#define RIG_PROTO_PARAM_LIST(X)                                                                  \
    X(RATE_HZ,            rate_hz,            1,  IDLE, SH, RIG_RATE_HZ_MIN, RIG_RATE_HZ_MAX)    \
    X(KP,                 kp,                 2,  RW,   AX, 0, RIG_KP_N_MAX)                     \
    X(KI,                 ki,                 3,  RW,   AX, 0, RIG_KI_N_MAX)                     \
    X(KD,                 kd,                 4,  RW,   AX, 0, RIG_KD_N_MAX)                     \
    X(KFF,                kff,                5,  RW,   AX, 0, RIG_KFF_N_MAX)                    \
    X(LIMIT_STROKE,       limit_stroke,       6,  RW,   AX, RIG_LIMIT_STROKE_MM_MIN * 1000,      \
                                                            RIG_HARD_STROKE_MM * 1000)           \
    X(LIMIT_VELOCITY,     limit_velocity,     7,  RW,   AX, RIG_LIMIT_VELOCITY_MM_S_MIN * 1000,  \
                                                            RIG_HARD_VELOCITY_MM_S * 1000)       \
    X(LIMIT_ACCELERATION, limit_acceleration, 8,  RW,   AX, RIG_LIMIT_ACCEL_MM_S2_MIN,           \
                                                            RIG_HARD_ACCEL_MM_S2)                \
    X(HEARTBEAT_TIMEOUT,  heartbeat_timeout,  9,  RW,   SH, RIG_HEARTBEAT_TIMEOUT_MS_MIN,        \
                                                            RIG_HEARTBEAT_TIMEOUT_MS_MAX)        \
    X(STREAM_VALVE,       stream_valve,       10, RW,   AX, 0, 1)                                \
    X(STREAM_FORCE,       stream_force,       11, RW,   SH, 0, 1)                                \
    X(LIMIT_WARP,         limit_warp,         12, RW,   SH, 0, RIG_HARD_STROKE_MM * 1000)        \
    X(STREAM_ACCEL,       stream_accel,       13, RW,   SH, 0, 1)                                \
    X(HARD_STROKE,        hard_stroke,        16, RO,   SH, 0, INT32_MAX)                        \
    X(HARD_VELOCITY,      hard_velocity,      17, RO,   SH, 0, INT32_MAX)                        \
    X(HARD_VALVE,         hard_valve,         18, RO,   SH, 0, INT32_MAX)                        \
    X(BUFFER_CAPACITY,    buffer_capacity,    19, RO,   SH, 0, 65535)                            \
    X(PROTOCOL_VERSION,   protocol_version,   20, RO,   SH, 0, 65535)                            \
    X(AXES,               axes,               21, RO,   SH, 0, 65535)                            \
    X(WARP_WEIGHT,        warp_weight,        22, RO,   AX, -4000000, 4000000)
/* clang-format on */

#define RIG_PROTO_PARAM_ENUM(NAME, field, id, access, scope, min, max) RIG_PARAM_##NAME = (id),
typedef enum rig_proto_param_id { RIG_PROTO_PARAM_LIST(RIG_PROTO_PARAM_ENUM) } rig_proto_param_id_t;
#undef RIG_PROTO_PARAM_ENUM

typedef enum rig_proto_param_access {
    RIG_PARAM_ACCESS_RW = 0,   /* written in IDLE and ARMED */
    RIG_PARAM_ACCESS_IDLE = 1, /* written in IDLE only */
    RIG_PARAM_ACCESS_RO = 2    /* read-only */
} rig_proto_param_access_t;

typedef enum rig_proto_param_scope {
    RIG_PARAM_SCOPE_SH = 0, /* shared by every axis */
    RIG_PARAM_SCOPE_AX = 1  /* one value per axis */
} rig_proto_param_scope_t;

#endif /* RIG_PROTO_PARAMS_H */
