/* libFuzzer harness of the target's frame handler (clang -fsanitize=fuzzer,
 * address,undefined). The input is a script of operations on one target:
 *   op byte b: b % 4 == 0,1: a frame: id selector, DLC, 8 data bytes; bit 7 of
 *              b fixes the CRC so that deeper paths are reached, bit 6 forces a
 *              host->target id of node 1;
 *              2: a tick; 3: a poll after (next byte * 997) us.
 * After every operation the invariants must hold: a legal state, the valve
 * command within the hard limit, the actuator within the plant stroke, the
 * reference within the software stroke, the buffer count within capacity. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fake_port.h"
#include "rig_crc8.h"

static rig_target_t g_t;
static fake_port_t g_port;
static rig_coeffs_t g_coeffs;
static int g_ready;

static void check(const rig_target_t *t)
{
    int32_t half_plant = t->ac.axis[0].act.half_stroke_q16; /* the end stops */
    int32_t half_soft = t->ac.axis[0].limits.half_stroke_mm_q16;
    if ((unsigned)t->state > (unsigned)RIG_STATE_FAULT)
        abort();
    const rig_loop_out_t *o = &t->out.axis[0];
    if (o->valve_cmd_q30 > RIG_HARD_VALVE_CMD_Q30 || o->valve_cmd_q30 < -RIG_HARD_VALVE_CMD_Q30)
        abort();
    if (o->true_pos_mm_q16 > half_plant + 65536 || o->true_pos_mm_q16 < -half_plant - 65536)
        abort();
    if (t->ax[0].ref_q16 > half_soft || t->ax[0].ref_q16 < -half_soft)
        abort();
    if (t->ax[0].count > RIG_TARGET_BUFFER_SAMPLES)
        abort();
    if (t->ramping && !(t->state == RIG_STATE_FAULT || t->state == RIG_STATE_DONE))
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const rig_msg_t rx[4] = { RIG_MSG_COMMAND, RIG_MSG_HEARTBEAT, RIG_MSG_PARAM_REQUEST,
                                     RIG_MSG_DRIVE };
    rig_target_config_t cfg = { 1u, false };
    rig_port_t port = { &fake_vtable, &g_port };
    uint32_t now = 0u;
    size_t i = 0u;
    if (!g_ready) {
        if (fake_default_coeffs(&g_coeffs) != 0)
            abort();
        g_ready = 1;
    }
    g_port.n = 0u;
    g_port.set_rate_ok = 1;
    cfg.free_run = (size > 0u) && (data[0] & 1u);
    if (fake_init_one(&g_t, &cfg, &g_coeffs, &port, now) != RIG_TARGET_OK)
        abort();
    while (i < size) {
        uint8_t b = data[i++];
        switch (b % 4u) {
        case 0u:
        case 1u: {
            uint8_t buf[8] = { 0 };
            uint32_t id;
            uint8_t len;
            size_t k;
            if (i + 2u > size)
                return 0;
            if (b & 0x40u) {
                id = rig_proto_id(rx[data[i] % 4u], 1u);
                len = rig_proto_dlc(rx[data[i] % 4u]);
            } else {
                id = ((uint32_t)data[i] << 3) & 0x7FFu;
                id |= data[i + 1u] & 7u;
                len = (uint8_t)(data[i + 1u] % 9u);
            }
            i += 2u;
            for (k = 0u; k < 8u && i < size; ++k)
                buf[k] = data[i++];
            if (b & 0x80u)
                buf[0] = rig_crc8_frame(id, buf, len);
            (void)rig_target_on_frame(&g_t, id, buf, len, now);
            break;
        }
        case 2u:
            now += 1000u;
            rig_target_tick(&g_t, now, ((b & 0x10u) != 0u) ? (uint32_t)(b >> 5) * 400u : 0u);
            break;
        default:
            now += (i < size) ? (uint32_t)data[i++] * 997u : 1u;
            rig_target_poll(&g_t, now);
            break;
        }
        check(&g_t);
    }
    /* a shutdown always ends in a bounded ramp */
    rig_target_shutdown(&g_t, now);
    {
        uint32_t k;
        for (k = 0u; k < 200000u && rig_target_tick_due(&g_t); ++k) {
            now += 1000u;
            rig_target_tick(&g_t, now, 0u);
            check(&g_t);
        }
        if (rig_target_tick_due(&g_t))
            abort();
    }
    return 0;
}
