/* main.c - the HIL target on the STM32F407 board: the portable core
 * (rig_target) behind the same port vtable the Linux port fills in, on bxCAN.
 *
 *   TIM5 interrupt, rate_hz:  rig_target_tick() (one drive sample in, one
 *                             response sample out), the only tick source;
 *   CAN1 RX0 / TX interrupts: frames into / out of the driver's rings;
 *   main loop:                woken by any interrupt (WFI), it feeds received
 *                             frames to rig_target_on_frame(), runs
 *                             rig_target_poll() (host heartbeat timeout, the
 *                             20 Hz status and counters frames), kicks the
 *                             watchdog, blinks the LEDs. Its calls into the
 *                             target mask the tick interrupt, so the target is
 *                             never entered twice.
 *
 * Coefficients: rig_board_coeffs.h / rig_board_rates.h, generated at build
 * time by `rigsim --dump-coefficients` from the plant file (the one start-up
 * conversion); the board has no float code. A RATE_HZ write picks one of the
 * precomputed rates (others answer OUT_OF_RANGE); the tick timer follows the
 * coefficients' rate_hz. The user button requests the safe ramp (the
 * SIGINT/SIGTERM of the Linux target).
 */
#include <stddef.h>
#include <string.h>

#include "board.h"
#include "board_time.h"
#include "bxcan.h"
#include "rig_board_coeffs.h"
#include "rig_board_rates.h"
#include "rig_target.h"

#ifndef BOARD_NODE
#define BOARD_NODE 1u
#endif
#ifndef BOARD_CAN_BITRATE
#define BOARD_CAN_BITRATE 1000000
#endif
#if BOARD_CAN_BITRATE == 1000000
#define BOARD_CAN_BTR BXCAN_BTR_1M_APB1_42MHZ
#elif BOARD_CAN_BITRATE == 500000
#define BOARD_CAN_BTR BXCAN_BTR_500K_APB1_42MHZ
#else
#error "BOARD_CAN_BITRATE: 500000 or 1000000 (bxcan.h has the BTR values)"
#endif
#define BOARD_CAN_IRQ_PRIO 2u

typedef struct board_port {
    bxcan_t can;
} board_port_t;

static board_port_t g_port;
static rig_target_t g_target;      /* the drive ring buffer is inside: static, not on the stack */
static rig_axes_coeffs_t g_coeffs; /* rig_board_coeffs_default as one axis */

static int port_tx(void *ctx, uint32_t id, const uint8_t *data, uint8_t len)
{
    board_port_t *p = ctx;
    return bxcan_send(&p->can, id, data, len);
}

static int port_set_rate(void *ctx, uint32_t rate_hz, rig_axes_coeffs_t *ac)
{
    size_t k;
    (void)ctx;
    for (k = 0u; k < sizeof rig_board_rates / sizeof rig_board_rates[0]; ++k) {
        if (rig_board_rates[k]->rate_hz == rate_hz) {
            ac->axis[0] = *rig_board_rates[k]; /* one axis (board_cfg.h) */
            return 0;
        }
    }
    return -1;
}

static void port_on_state(void *ctx, unsigned state, unsigned faults)
{
    (void)ctx;
    board_led(BOARD_LED_RED, (state == RIG_STATE_FAULT) || (faults != 0u));
}

static const rig_port_vtable_t board_vtable = { port_tx, port_set_rate, port_on_state };

void board_on_tick(uint32_t now_us, uint32_t late_us)
{
    if (rig_target_tick_due(&g_target)) {
        rig_target_tick(&g_target, now_us, late_us);
    }
}

void CAN1_RX0_IRQHandler(void);
void CAN1_RX0_IRQHandler(void)
{
    bxcan_irq_rx0(&g_port.can);
}

void CAN1_TX_IRQHandler(void);
void CAN1_TX_IRQHandler(void)
{
    bxcan_irq_tx(&g_port.can);
}

static void leds(uint32_t now_us)
{
    /* green: 1 Hz blink idle, 5 Hz while a drive runs or the ramp moves */
    uint32_t half = rig_target_tick_due(&g_target) ? 100000u : 500000u;
    board_led(BOARD_LED_GREEN, ((now_us / half) & 1u) != 0u);
}

int main(void)
{
    static const rig_target_config_t cfg = { BOARD_NODE, false };
    uint32_t ids[RIG_MSG_N_RX];
    bxcan_config_t can_cfg;
    rig_port_t rport;
    unsigned k;
    bool can_ok, button_was = false;

    board_pins_init();
    if (board_clock_init() != 0) {
        board_panic();
    }
    board_time_init();

    for (k = 0u; k < (unsigned)RIG_MSG_N_RX; ++k) {
        ids[k] = rig_proto_id((rig_msg_t)k, (uint8_t)BOARD_NODE);
    }
    can_cfg.btr = BOARD_CAN_BTR;
    can_cfg.ids = ids;
    can_cfg.n_ids = (unsigned)RIG_MSG_N_RX;
    can_cfg.irq_prio = BOARD_CAN_IRQ_PRIO;
    can_ok = bxcan_init(&g_port.can, CAN1, &can_cfg) == 0; /* waits <= ~40 ms */
    board_watchdog_init();

    rport.vt = &board_vtable;
    rport.ctx = &g_port;
    rig_axes_coeffs_single(&g_coeffs, &rig_board_coeffs_default);
    if (rig_target_init(&g_target, &cfg, &g_coeffs, &rport, board_now_us()) != RIG_TARGET_OK) {
        board_panic();
    }
    board_tick_start(rig_target_rate_hz(&g_target));

    for (;;) {
        bxcan_frame_t f;
        uint32_t now;
        bool button, can_up;
        board_watchdog_kick();
        can_up = can_ok && bxcan_running(&g_port.can) && !bxcan_bus_off(&g_port.can);
        while (bxcan_recv(&g_port.can, &f)) {
            board_tick_mask(true);
            if (f.foreign != 0u) {
                rig_target_on_foreign_frame(&g_target);
            } else {
                (void)rig_target_on_frame(&g_target, f.id, f.data, f.len, board_now_us());
            }
            board_tick_mask(false);
        }
        button = board_button();
        now = board_now_us();
        board_tick_mask(true);
        if (button && !button_was) {
            rig_target_shutdown(&g_target, now);
        }
        rig_target_poll(&g_target, now);
        if (rig_target_rate_hz(&g_target) != board_tick_rate()) {
            board_tick_start(rig_target_rate_hz(&g_target)); /* a RATE_HZ write (IDLE only) */
        }
        board_tick_mask(false);
        button_was = button;
        leds(now);
        board_led(BOARD_LED_ORANGE, !can_up); /* not on the bus yet, or bus-off */
        wfi();
    }
}
