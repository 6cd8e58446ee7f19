/* libFuzzer harness of the target's frame handler (clang -fsanitize=fuzzer,
 * address,undefined). The input is a script of operations on one target:
 *   op byte b: b % 4 == 0,1: a frame: id selector, DLC, 8 data bytes; bit 7 of
 *              b fixes the CRC so that deeper paths are reached, bit 6 forces a
 *              host->target id of node 1;
 *              2: a tick; 3: a poll after (next byte * 997) us.
 * Bit 1 of the first byte picks the four-poster (hil/plants/four-poster.ini:
 * four axes, the coupled car, the warp limit; bit 6 then also picks the axis
 * of a drive frame) instead of the default single-axis rig.
 * After every operation the invariants must hold, on every axis: a legal
 * state, the valve command within the hard limit, the actuator within the
 * plant stroke, the reference within the software stroke, the buffer count
 * within capacity, the software limits within the plant file's; and while
 * running (not ramping), the references' warp within its limit (rig_warp.h's
 * rounding, 17 LSB at most). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fake_port.h"
#include "rig_crc8.h"
#include "rig_warp.h"

static rig_target_t g_t;
static fake_port_t g_port;
static rig_coeffs_t g_coeffs;
static rig_params_t g_four_params;
static rig_axes_coeffs_t g_four;
static int g_ready;

/* An invariant failed (what = "invariant"), or the harness could not set up
 * its plants or its target (what = "set-up"): one line naming its source
 * line, for bench/target-bench to count and show, then the crash libFuzzer
 * reports. */
static void fail(const char *what, int line)
{
    fprintf(stderr, "fuzz_frames: %s failed at tests/target/fuzz_frames.c:%d\n", what, line);
    abort();
}
#define broken()       fail("invariant", __LINE__)
#define setup_failed() fail("set-up", __LINE__)

static void check(const rig_target_t *t)
{
    unsigned a;
    int32_t ref[RIG_MAX_AXES];
    if ((unsigned)t->state > (unsigned)RIG_STATE_FAULT)
        broken();
    for (a = 0u; a < rig_target_axes(t); ++a) {
        const rig_coeffs_t *c = &t->ac.axis[a];
        const int32_t half_plant = c->act.half_stroke_q16; /* the end stops */
        const int32_t half_soft = c->limits.half_stroke_mm_q16;
        const rig_loop_out_t *o = &t->out.axis[a];
        if (o->valve_cmd_q30 > RIG_HARD_VALVE_CMD_Q30 || o->valve_cmd_q30 < -RIG_HARD_VALVE_CMD_Q30)
            broken();
        if (o->true_pos_mm_q16 > half_plant + 65536 || o->true_pos_mm_q16 < -half_plant - 65536)
            broken();
        if (t->ax[a].ref_q16 > half_soft || t->ax[a].ref_q16 < -half_soft)
            broken();
        if (t->ax[a].count > RIG_TARGET_BUFFER_SAMPLES)
            broken();
        if (c->limits.stroke_mm_q16 > c->plant_limits.stroke_mm_q16 ||
            c->limits.velocity_mm_s_q16 > c->plant_limits.velocity_mm_s_q16 ||
            c->limits.accel_mm_s2 > c->plant_limits.accel_mm_s2)
            broken();
        ref[a] = t->ax[a].ref_q16;
    }
    if (t->ac.warp_max_q16 > t->plant_warp_max_q16)
        broken();
    if ((rig_target_axes(t) > 1u) && (t->ac.warp_max_q16 > 0) && !t->ramping &&
        (t->state == RIG_STATE_RUNNING)) {
        const int64_t w = rig_warp_q16(t->ac.warp_w_q24, ref, rig_target_axes(t));
        if (w > (int64_t)t->ac.warp_max_q16 + 17 || w < -(int64_t)t->ac.warp_max_q16 - 17)
            broken();
    }
    if (t->ramping && !(t->state == RIG_STATE_FAULT || t->state == RIG_STATE_DONE))
        broken();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const rig_msg_t rx[4] = { RIG_MSG_COMMAND, RIG_MSG_HEARTBEAT, RIG_MSG_PARAM_REQUEST,
                                     RIG_MSG_DRIVE };
    rig_target_config_t cfg = { 1u, false };
    rig_port_t port = { &fake_vtable, &g_port };
    uint32_t now = 0u;
    size_t i = 0u;
    int four;
    if (!g_ready) {
        char err[RIG_PARAMS_ERR_LEN];
        if (fake_default_coeffs(&g_coeffs) != 0)
            setup_failed();
        if ((rig_params_load(&g_four_params, ILCRIG_SOURCE_DIR "/hil/plants/four-poster.ini", err,
                             sizeof err) != 0) ||
            (rig_params_to_target(&g_four_params, &g_four, err, sizeof err) != 0))
            setup_failed();
        g_ready = 1;
    }
    g_port.n = 0u;
    g_port.set_rate_ok = 1;
    cfg.free_run = (size > 0u) && (data[0] & 1u);
    four = (size > 0u) && (data[0] & 2u);
    g_port.plant = four ? &g_four_params : NULL;
    if ((four ? rig_target_init(&g_t, &cfg, &g_four, &port, now)
              : fake_init_one(&g_t, &cfg, &g_coeffs, &port, now)) != RIG_TARGET_OK)
        setup_failed();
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
                const rig_msg_t m = rx[data[i] % 4u];
                const uint8_t axis = (m == RIG_MSG_DRIVE) ? (uint8_t)((data[i] >> 2) % 4u) : 0u;
                id = rig_proto_id_axis(m, four ? axis : 0u, 1u);
                len = rig_proto_dlc(m);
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
            broken();
    }
    return 0;
}
