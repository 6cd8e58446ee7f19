/* dump_tables.c - prints the C side of every protocol constant that
 * can_dbc/rig.dbc also holds, for check_dbc.py (the ctest
 * target_dbc_matches_tables):
 *   version N                              RIG_PROTO_VERSION
 *   param NAME ID ACCESS MIN MAX           rig_proto_params.h, raw wire units
 *   plant KEY MIN MAX                      the plant table (rig_params.h)
 *   frame NAME ID LENGTH                   the message kinds of rig_proto.h
 *   choice SIGNAL NAME VALUE               the value tables the C enums use
 *   busload RATE AXES VALVE FORCE ACCEL BITS  rig_busload_bits_per_s, worst case
 * A frame line is printed for every axis a kind has (rig_proto_id_axis),
 * named as the DBC names it: RIG_DRIVE for axis 1, RIG_DRIVE_2 ... */
#include <stdio.h>

#include "rig_busload.h"
#include "rig_params.h"
#include "rig_target.h"

#define DUMP_PARAM(NAME, field, id, access, scope, min, max) \
    printf("param %s %d %s %s %ld %ld\n", #NAME, (id), #access, #scope, (long)(min), (long)(max));

int main(void)
{
    static const struct {
        const char *name;
        rig_msg_t msg;
    } frames[] = {
        { "RIG_COMMAND", RIG_MSG_COMMAND },
        { "RIG_HEARTBEAT", RIG_MSG_HEARTBEAT },
        { "RIG_PARAM_REQUEST", RIG_MSG_PARAM_REQUEST },
        { "RIG_DRIVE", RIG_MSG_DRIVE },
        { "RIG_PARAM_ACK", RIG_MSG_PARAM_ACK },
        { "RIG_STATUS", RIG_MSG_STATUS },
        { "RIG_COUNTERS", RIG_MSG_COUNTERS },
        { "RIG_RESPONSE", RIG_MSG_RESPONSE },
        { "RIG_VALVE", RIG_MSG_VALVE },
        { "RIG_FORCE", RIG_MSG_FORCE },
        { "RIG_ACCEL", RIG_MSG_ACCEL },
    };
    static const struct {
        const char *signal;
        const char *name;
        int value;
    } choices[] = {
        { "CODE", "ARM", RIG_CMD_ARM },
        { "CODE", "DISARM", RIG_CMD_DISARM },
        { "CODE", "START", RIG_CMD_START },
        { "CODE", "STOP", RIG_CMD_STOP },
        { "CODE", "ABORT", RIG_CMD_ABORT },
        { "CODE", "RESET", RIG_CMD_RESET },
        { "OP", "WRITE", RIG_PARAM_OP_WRITE },
        { "OP", "READ", RIG_PARAM_OP_READ },
        { "RESULT", "OK", RIG_PARAM_OK },
        { "RESULT", "UNKNOWN_PARAM", RIG_PARAM_UNKNOWN },
        { "RESULT", "OUT_OF_RANGE", RIG_PARAM_OUT_OF_RANGE },
        { "RESULT", "READ_ONLY", RIG_PARAM_READ_ONLY },
        { "RESULT", "BUSY", RIG_PARAM_BUSY },
        { "RESULT", "UNSUPPORTED", RIG_PARAM_UNSUPPORTED },
        { "RESULT", "BAD_OP", RIG_PARAM_BAD_OP },
        { "RESULT", "BAD_AXIS", RIG_PARAM_BAD_AXIS },
        { "STATE", "IDLE", RIG_STATE_IDLE },
        { "STATE", "ARMED", RIG_STATE_ARMED },
        { "STATE", "RUNNING", RIG_STATE_RUNNING },
        { "STATE", "DONE", RIG_STATE_DONE },
        { "STATE", "FAULT", RIG_STATE_FAULT },
    };
    static const rig_busload_cfg_t loads[] = {
        { 1000u, 1u, 0u, 0u, 0u }, { 5000u, 1u, 1u, 1u, 0u }, { 1001u, 1u, 1u, 0u, 0u },
        { 250u, 1u, 0u, 1u, 0u },  { 1000u, 4u, 0u, 0u, 0u }, { 500u, 4u, 2u, 0u, 4u },
        { 1000u, 2u, 0u, 0u, 1u },
    };
    unsigned k;
    uint8_t a;
    printf("version %d\n", RIG_PROTO_VERSION);
    RIG_PROTO_PARAM_LIST(DUMP_PARAM)
    for (k = 0u; k < (unsigned)RIG_P_COUNT; ++k) {
        printf("plant %s %.17g %.17g\n", rig_param_table[k].key, rig_param_table[k].min,
               rig_param_table[k].max);
    }
    for (k = 0u; k < sizeof frames / sizeof frames[0]; ++k) {
        for (a = 0u; a < RIG_PROTO_AXES_MAX; ++a) {
            const uint32_t id = rig_proto_id_axis(frames[k].msg, a, 1u);
            if (id == 0u) {
                continue;
            }
            if (a == 0u) {
                printf("frame %s %lu %u\n", frames[k].name, (unsigned long)id,
                       (unsigned)rig_proto_dlc(frames[k].msg));
            } else {
                printf("frame %s_%u %lu %u\n", frames[k].name, (unsigned)a + 1u, (unsigned long)id,
                       (unsigned)rig_proto_dlc(frames[k].msg));
            }
        }
    }
    for (k = 0u; k < sizeof choices / sizeof choices[0]; ++k) {
        printf("choice %s %s %d\n", choices[k].signal, choices[k].name, choices[k].value);
    }
    for (k = 0u; k < sizeof loads / sizeof loads[0]; ++k) {
        printf("busload %lu %u %u %u %u %llu\n", (unsigned long)loads[k].rate_hz,
               (unsigned)loads[k].axes, (unsigned)loads[k].valve, (unsigned)loads[k].force,
               (unsigned)loads[k].accel, (unsigned long long)rig_busload_bits_per_s(&loads[k]));
    }
    return 0;
}
