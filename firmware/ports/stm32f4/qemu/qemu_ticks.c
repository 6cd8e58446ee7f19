/* qemu_ticks.c - the board's whole tick handler under QEMU (netduinoplus2:
 * STM32F405, Cortex-M4), for counting its instructions (bench/board-ticks.py).
 *
 * The board image's target (rig_target: state machine, drive buffer, limits,
 * loop, response frames) behind the board's TIM5 interrupt (board_time.c),
 * as in main.c, at the coefficients' rate_hz. bxCAN is not emulated, so the
 * host's frames are made here and handed to rig_target_on_frame() from the
 * main loop, and the port's transmit discards the target's frames (they are
 * counted). The main loop plays the host: ARM, a preloaded buffer, START,
 * then drive frames as the buffer frees, and a heartbeat. The first half of
 * the fixed drive (rig_board_drive.h: its 10 mm step at half time trips the
 * velocity limit) plays to DONE; QEMU then exits 0 after
 * `END <ticks> <frames sent> <state> <faults>` on semihosting.
 *
 * The tick handler is board_on_tick() below, the same body as main.c's.
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "board_time.h"
#include "rig_board_coeffs.h"
#include "rig_board_drive.h"
#include "rig_proto.h"
#include "rig_target.h"
#include "semihost.h"
#include "stm32f4_regs.h"

#define HARNESS_NODE 1u
#define HARNESS_N    (RIG_BOARD_DRIVE_N / 2u - 2u) /* samples played: before the step */

static rig_target_t g_target;
static rig_axes_coeffs_t g_coeffs;
static uint32_t g_frames_sent;
static volatile uint32_t g_ticks;

void board_panic(void)
{
    semihost_write0("PANIC\n");
    semihost_exit(0); /* failure */
}

static int port_tx(void *ctx, uint32_t id, const uint8_t *data, uint8_t len)
{
    (void)ctx;
    (void)id;
    (void)data;
    (void)len;
    ++g_frames_sent;
    return 0;
}

static int port_set_rate(void *ctx, uint32_t rate_hz, rig_axes_coeffs_t *ac)
{
    (void)ctx;
    (void)rate_hz;
    (void)ac;
    return -1;
}

static const rig_port_vtable_t harness_vtable = { port_tx, port_set_rate, NULL };

/* main.c's tick handler */
void board_on_tick(uint32_t now_us, uint32_t late_us)
{
    ++g_ticks;
    if (rig_target_tick_due(&g_target)) {
        rig_target_tick(&g_target, now_us, late_us);
    }
}

static void host_command(uint8_t *counter, uint8_t code, uint32_t drive_length)
{
    uint8_t buf[8];
    rig_proto_command_t c;
    uint32_t id = rig_proto_id(RIG_MSG_COMMAND, HARNESS_NODE);
    int n;
    c.counter = *counter;
    c.code = code;
    c.drive_length = drive_length;
    *counter = (uint8_t)((*counter + 1u) & 0x0Fu);
    n = rig_proto_encode_command(id, &c, buf);
    if ((n <= 0) ||
        (rig_target_on_frame(&g_target, id, buf, (uint8_t)n, board_now_us()) != RIG_TARGET_OK)) {
        board_panic();
    }
}

/* Drive frames while the buffer has room; returns the next sample to send. */
static uint32_t host_feed(uint8_t *counter, uint32_t sent)
{
    uint8_t buf[8];
    rig_proto_stream_t s;
    uint32_t id = rig_proto_id(RIG_MSG_DRIVE, HARNESS_NODE);
    while ((sent < HARNESS_N) && (rig_target_free(&g_target) >= 2u)) {
        int n;
        s.counter = *counter;
        s.seq = sent / 2u;
        s.sample[0] = rig_board_drive[sent];
        s.sample[1] = (sent + 1u < HARNESS_N) ? rig_board_drive[sent + 1u] : 0;
        *counter = (uint8_t)((*counter + 1u) & 0x0Fu);
        n = rig_proto_encode_drive(id, &s, buf);
        if ((n <= 0) || (rig_target_on_frame(&g_target, id, buf, (uint8_t)n, board_now_us()) !=
                         RIG_TARGET_OK)) {
            board_panic();
        }
        sent += 2u;
    }
    return sent;
}

static void host_heartbeat(uint8_t *counter)
{
    uint8_t buf[8];
    uint32_t id = rig_proto_id(RIG_MSG_HEARTBEAT, HARNESS_NODE);
    int n = rig_proto_encode_heartbeat(id, *counter, buf);
    *counter = (uint8_t)((*counter + 1u) & 0x0Fu);
    if (n > 0) {
        (void)rig_target_on_frame(&g_target, id, buf, (uint8_t)n, board_now_us());
    }
}

int main(void)
{
    static const rig_target_config_t cfg = { HARNESS_NODE, false };
    static char line[64];
    char *p = line;
    rig_port_t rport;
    uint8_t cmd_ctr = 0u, drive_ctr = 0u, hb_ctr = 0u;
    uint32_t sent = 0u, last_hb_us;
    const char *end = "END ";

    board_time_init();
    rport.vt = &harness_vtable;
    rport.ctx = NULL;
    rig_axes_coeffs_single(&g_coeffs, &rig_board_coeffs_default);
    if (rig_target_init(&g_target, &cfg, &g_coeffs, &rport, board_now_us()) != RIG_TARGET_OK) {
        board_panic();
    }
    host_heartbeat(&hb_ctr);
    last_hb_us = board_now_us();
    host_command(&cmd_ctr, RIG_CMD_ARM, 0u);
    sent = host_feed(&drive_ctr, sent);
    host_command(&cmd_ctr, RIG_CMD_START, HARNESS_N);
    board_tick_start(rig_target_rate_hz(&g_target));

    while (rig_target_tick_due(&g_target)) {
        uint32_t now = board_now_us();
        board_tick_mask(true);
        sent = host_feed(&drive_ctr, sent);
        if (now - last_hb_us >= 20000u) { /* 50 Hz, as the host's kernel sends it */
            host_heartbeat(&hb_ctr);
            last_hb_us = now;
        }
        rig_target_poll(&g_target, now);
        board_tick_mask(false);
        wfi();
    }
    nvic_disable(IRQ_TIM5);
    while (*end != '\0') {
        *p++ = *end++;
    }
    p = semihost_put_u32(p, g_ticks);
    *p++ = ' ';
    p = semihost_put_u32(p, g_frames_sent);
    *p++ = ' ';
    p = semihost_put_u32(p, (uint32_t)rig_target_state(&g_target));
    *p++ = ' ';
    p = semihost_put_u32(p, (uint32_t)rig_target_faults(&g_target));
    *p++ = '\n';
    *p = '\0';
    semihost_write0(line);
    semihost_exit(rig_target_state(&g_target) == RIG_STATE_DONE);
}
