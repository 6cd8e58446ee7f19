/* rigtarget.c - the Linux HIL target: the portable core (rig_target) on
 * SocketCAN, with real-time (clock_nanosleep TIMER_ABSTIME on CLOCK_MONOTONIC)
 * or free-run timing. Control logic lives in firmware/core only. A plant file
 * of `axes` = N > 1 (the four- and two-poster) runs N coupled axes, each with
 * its own streams (can_dbc/PROTOCOL.md, "Node and axis ids").
 *
 *   rigtarget --channel CH [--node N] [--plant FILE] [--rate HZ]
 *             [--free-run | [--rt-priority N] [--cpu N]]
 *             [--inject drop:N|dup:N|swap:N|stall:N]...   (TEST ONLY, see can_dbc/PROTOCOL.md)
 *   rigtarget --help
 *
 * Real-time mode (the default) runs the loop SCHED_FIFO at --rt-priority
 * (default 80, 0 = normal scheduling) with all memory locked and the stack
 * prefaulted, pinned to --cpu N if given (rig_rt.h); the steps the user is
 * not permitted give one warning line and the loop runs without them. At exit it prints
 * the late ticks, the worst lateness and the frames the kernel would not send
 * or dropped at its full receive queue.
 *
 * Exit: 0 after SIGINT/SIGTERM (safe ramp done) and after --help; 2 on usage
 * or plant-file errors (one line naming the option or the file, line and
 * key); 1 when the CAN channel cannot be opened, or on a bus read error other
 * than EAGAIN/EINTR (the target first ramps to a hold, as on SIGTERM).
 */
#include <errno.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "rig_busload.h"
#include "rig_cli.h"
#include "rig_axes_coeffs.h"
#include "rig_coeffs.h"
#include "rig_rt.h"
#include "rig_socketcan.h"
#include "rig_target.h"

#define RIG_MAX_INJECT 8

typedef enum { INJ_DROP, INJ_DUP, INJ_SWAP, INJ_STALL } inj_kind_t;

typedef struct linux_port {
    rig_socketcan_t can;
    rig_params_t params; /* for RATE_HZ writes: the start-up conversion again */
    uint32_t resp_id;
    uint32_t resp_index; /* response frames since the last ARM */
    struct {
        inj_kind_t kind;
        uint32_t n;
    } inj[RIG_MAX_INJECT];
    int n_inj;
    int stalled;
    int swap_held;
    uint8_t swap_buf[8];
    uint8_t swap_len;
    const char *channel;
    int bus_errno; /* the first bus read error (then: ramp, exit 1) */
} linux_port_t;

static volatile sig_atomic_t g_stop;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

static uint64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static uint32_t now_us32(void)
{
    return (uint32_t)(now_ns() / 1000u);
}

static int port_tx(void *ctx, uint32_t id, const uint8_t *data, uint8_t len)
{
    linux_port_t *p = ctx;
    int k;
    if ((p->n_inj == 0) || (id != p->resp_id)) {
        return rig_socketcan_send(&p->can, id, data, len);
    }
    /* TEST-ONLY fault injection on the response stream */
    {
        uint32_t idx = p->resp_index++;
        if (p->stalled) {
            return 0;
        }
        for (k = 0; k < p->n_inj; ++k) {
            if (p->inj[k].n != idx) {
                continue;
            }
            switch (p->inj[k].kind) {
            case INJ_DROP:
                return 0;
            case INJ_DUP:
                (void)rig_socketcan_send(&p->can, id, data, len);
                return rig_socketcan_send(&p->can, id, data, len);
            case INJ_SWAP:
                memcpy(p->swap_buf, data, len);
                p->swap_len = len;
                p->swap_held = 1;
                return 0;
            case INJ_STALL:
                p->stalled = 1;
                return 0;
            }
        }
        (void)rig_socketcan_send(&p->can, id, data, len);
        if (p->swap_held) {
            p->swap_held = 0;
            (void)rig_socketcan_send(&p->can, id, p->swap_buf, p->swap_len);
        }
        return 0;
    }
}

static int port_set_rate(void *ctx, uint32_t rate_hz, rig_axes_coeffs_t *coeffs)
{
    linux_port_t *p = ctx;
    rig_params_t q = p->params;
    char err[RIG_PARAMS_ERR_LEN];
    q.v[RIG_P_RATE_HZ] = (double)rate_hz;
    if ((rig_params_check(RIG_P_RATE_HZ, q.v[RIG_P_RATE_HZ], err, sizeof err) != 0) ||
        (rig_params_to_target(&q, coeffs, err, sizeof err) != 0)) {
        fprintf(stderr, "rigtarget: RATE_HZ %lu refused: %s\n", (unsigned long)rate_hz, err);
        return -1;
    }
    p->params = q;
    return 0;
}

static void port_on_state(void *ctx, unsigned state, unsigned faults)
{
    static const char *const names[] = { "IDLE", "ARMED", "RUNNING", "DONE", "FAULT" };
    linux_port_t *p = ctx;
    if (state == RIG_STATE_ARMED) {
        p->resp_index = 0u;
        p->stalled = 0;
        p->swap_held = 0;
    }
    fprintf(stderr, "rigtarget: state %s faults 0x%02x\n", state < 5u ? names[state] : "?", faults);
}

static const rig_port_vtable_t linux_vtable = { port_tx, port_set_rate, port_on_state };

static void usage(void)
{
    printf("usage: rigtarget --channel CH [--node N] [--plant FILE] [--rate HZ]\n"
           "                 [--free-run | [--rt-priority N] [--cpu N]]\n"
           "                 [--inject drop:N|dup:N|swap:N|stall:N]...  (test only)\n"
           "       rigtarget --help\n");
}

static int parse_inject(linux_port_t *p, const char *arg)
{
    static const struct {
        const char *name;
        inj_kind_t kind;
    } kinds[] = {
        { "drop", INJ_DROP }, { "dup", INJ_DUP }, { "swap", INJ_SWAP }, { "stall", INJ_STALL }
    };
    const char *colon = strchr(arg, ':');
    char *end;
    unsigned long n;
    size_t k;
    if ((colon == NULL) || (p->n_inj >= RIG_MAX_INJECT)) {
        return -1;
    }
    n = strtoul(colon + 1, &end, 10);
    if ((*end != '\0') || (colon[1] == '\0')) {
        return -1;
    }
    for (k = 0; k < sizeof kinds / sizeof kinds[0]; ++k) {
        if ((strlen(kinds[k].name) == (size_t)(colon - arg)) &&
            (strncmp(arg, kinds[k].name, (size_t)(colon - arg)) == 0)) {
            p->inj[p->n_inj].kind = kinds[k].kind;
            p->inj[p->n_inj].n = (uint32_t)n;
            ++p->n_inj;
            return 0;
        }
    }
    return -1;
}

/* Feeds every received frame to the target. The first bus read error other
 * than EAGAIN/EINTR is reported once and kept in p->bus_errno; the main loop
 * then ramps to a hold and exits 1. */
static void drain(linux_port_t *p, rig_target_t *t)
{
    uint32_t id;
    uint8_t data[8];
    uint8_t len;
    int k;
    for (k = 0; k < 4096; ++k) {
        int r = rig_socketcan_recv(&p->can, &id, data, &len);
        if (r < 0) {
            if (p->bus_errno == 0) {
                p->bus_errno = (errno != 0) ? errno : EIO;
                fprintf(stderr, "rigtarget: CAN read error on %s: %s\n", p->channel,
                        strerror(p->bus_errno));
            }
            return;
        }
        if (r == 0) {
            return;
        }
        if (id == 0xFFFFFFFFu) {
            rig_target_on_foreign_frame(t);
        } else {
            (void)rig_target_on_frame(t, id, data, len, now_us32());
        }
    }
}

static rig_target_t g_target; /* 8 KiB of ring buffer: static, not on the stack */

int main(int argc, char **argv)
{
    static linux_port_t port;
    const char *channel = NULL;
    const char *plant = NULL;
    long node = 1;
    long rate = 0;
    int free_run = 0;
    long rt_priority = RIG_RT_DEFAULT_PRIORITY;
    long cpu = -1;
    int rt_given = 0;
    rig_rt_report_t rt = { 0, 0, -1, 0 };
    int opt;
    const char *arg;
    char err[RIG_PARAMS_ERR_LEN];
    static rig_axes_coeffs_t coeffs; /* static: four axes' coefficients */
    rig_target_config_t cfg;
    rig_port_t rport;
    struct sigaction sa;
    uint32_t busload; /* worst case, 0.1 % of target.bus_bitrate (or 1 Mbit/s) */
    enum {
        OPT_CHANNEL = RIG_CLI_LONG_ONLY,
        OPT_NODE,
        OPT_PLANT,
        OPT_RATE,
        OPT_FREE_RUN,
        OPT_INJECT,
        OPT_RT_PRIORITY,
        OPT_CPU
    };
    static const struct option longopts[] = { { "channel", required_argument, NULL, OPT_CHANNEL },
                                              { "node", required_argument, NULL, OPT_NODE },
                                              { "plant", required_argument, NULL, OPT_PLANT },
                                              { "rate", required_argument, NULL, OPT_RATE },
                                              { "free-run", no_argument, NULL, OPT_FREE_RUN },
                                              { "inject", required_argument, NULL, OPT_INJECT },
                                              { "rt-priority", required_argument, NULL,
                                                OPT_RT_PRIORITY },
                                              { "cpu", required_argument, NULL, OPT_CPU },
                                              { "help", no_argument, NULL, 'h' },
                                              { NULL, 0, NULL, 0 } };
    static const rig_cli_t cli = { "rigtarget", ":h", longopts };

    while ((opt = rig_cli_next(&cli, argc, argv, &arg)) != -1) {
        switch (opt) {
        case OPT_CHANNEL:
            channel = arg;
            break;
        case OPT_NODE:
            if (rig_cli_long(&cli, "--node", arg, RIG_PROTO_NODE_MIN, RIG_PROTO_NODE_MAX, &node) !=
                0) {
                return RIG_CLI_USAGE;
            }
            break;
        case OPT_PLANT:
            plant = arg;
            break;
        case OPT_RATE:
            if (rig_cli_rate_hz(&cli, arg, &rate) != 0) {
                return RIG_CLI_USAGE;
            }
            break;
        case OPT_FREE_RUN:
            free_run = 1;
            break;
        case OPT_INJECT:
            if (parse_inject(&port, arg) != 0) {
                return rig_cli_fail(&cli,
                                    "--inject takes drop:N, dup:N, swap:N or stall:N "
                                    "(at most %d), got '%s'",
                                    RIG_MAX_INJECT, arg);
            }
            break;
        case OPT_RT_PRIORITY:
            if (rig_cli_long(&cli, "--rt-priority", arg, 0, 99, &rt_priority) != 0) {
                return RIG_CLI_USAGE;
            }
            rt_given = 1;
            break;
        case OPT_CPU:
            if (rig_cli_long(&cli, "--cpu", arg, 0, sysconf(_SC_NPROCESSORS_CONF) - 1, &cpu) != 0) {
                return RIG_CLI_USAGE;
            }
            rt_given = 1;
            break;
        case 'h':
            usage();
            return 0;
        default:
            return RIG_CLI_USAGE;
        }
    }
    if (channel == NULL) {
        return rig_cli_fail(&cli, "--channel is required; rigtarget --help shows the usage");
    }
    if (free_run && rt_given) {
        return rig_cli_fail(&cli, "--rt-priority and --cpu are for real-time mode, not --free-run");
    }

    if (plant != NULL) {
        if (rig_params_load(&port.params, plant, err, sizeof err) != 0) {
            fprintf(stderr, "rigtarget: %s\n", err);
            return 2;
        }
    } else {
        rig_params_defaults(&port.params);
    }
    if (rate != 0) {
        port.params.v[RIG_P_RATE_HZ] = (double)rate;
    }
    if (rig_params_to_target(&port.params, &coeffs, err, sizeof err) != 0) {
        fprintf(stderr, "rigtarget: %s\n", err);
        return 2;
    }
    port.channel = channel;
    if (rig_socketcan_open(&port.can, channel, (uint8_t)node) != 0) {
        fprintf(stderr, "rigtarget: cannot open CAN channel %s: %s\n", channel, strerror(errno));
        return 1;
    }
    port.resp_id = rig_proto_id(RIG_MSG_RESPONSE, (uint8_t)node);
    if (port.n_inj > 0) {
        fprintf(stderr,
                "rigtarget: TEST-ONLY injection active: %d rule(s) on the response stream\n",
                port.n_inj);
    }

    cfg.node = (uint8_t)node;
    cfg.free_run = free_run != 0;
    rport.vt = &linux_vtable;
    rport.ctx = &port;
    if (rig_target_init(&g_target, &cfg, &coeffs, &rport, now_us32()) != RIG_TARGET_OK) {
        fprintf(stderr, "rigtarget: bad configuration\n");
        return 2;
    }

    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    if (!free_run) {
        rig_rt_setup("rigtarget", (int)rt_priority, (int)cpu, &rt);
    } else {
        (void)rig_rt_pin_here(); /* its frames in order through the kernel (rig_rt.h) */
    }
    {
        const rig_busload_cfg_t bl = { coeffs.axis[0].rate_hz, coeffs.n, 0u, 0u, 0u };
        busload = rig_busload_permille(rig_busload_bits_per_s(&bl),
                                       coeffs.axis[0].bus_bitrate ? coeffs.axis[0].bus_bitrate
                                                                  : RIG_BUSLOAD_NOMINAL_BITRATE);
    }
    {
        /* axes=N and axis N's last stream id with 2 axes or more; one axis: as protocol 2 */
        char axes[16] = "";
        const uint32_t last_id =
            (coeffs.n > 1u)
                ? rig_proto_id_axis(RIG_MSG_ACCEL, (uint8_t)(coeffs.n - 1u), (uint8_t)node)
                : rig_proto_id(RIG_MSG_FORCE, (uint8_t)node);
        if (coeffs.n > 1u) {
            (void)snprintf(axes, sizeof axes, "axes=%u ", (unsigned)coeffs.n);
        }
        printf("rigtarget: ready channel=%s node=%ld rate=%lu mode=%s sched=%s%d mem=%s idle=%s "
               "buffer=%u %sids=0x%03lx..0x%03lx busload=%lu.%lu%%\n",
               channel, node, (unsigned long)coeffs.axis[0].rate_hz,
               free_run ? "free-run" : "real-time",
               rt.priority > 0 ? "fifo:" : "normal:", rt.priority,
               rt.locked ? "locked" : "pageable", rt.awake ? "shallow" : "any",
               (unsigned)RIG_TARGET_BUFFER_SAMPLES, axes,
               (unsigned long)rig_proto_id(RIG_MSG_COMMAND, (uint8_t)node), (unsigned long)last_id,
               (unsigned long)(busload / 10u), (unsigned long)(busload % 10u));
    }
    fflush(stdout);

    {
        int stopping = 0;
        uint64_t period = 0;
        rig_rt_clock_t clk;
        rig_rt_clock_init(&clk, now_ns());
        for (;;) {
            if ((g_stop || (port.bus_errno != 0)) && !stopping) {
                stopping = 1;
                rig_target_shutdown(&g_target, now_us32());
            }
            if (stopping && !rig_target_tick_due(&g_target)) {
                break;
            }
            period = 1000000000u / rig_target_rate_hz(&g_target);
            drain(&port, &g_target);
            rig_target_poll(&g_target, now_us32());
            if (free_run) {
                int k = 0;
                while (!port.stalled && rig_target_tick_ready(&g_target) && (k < 64)) {
                    rig_target_tick(&g_target, now_us32(), 0u);
                    ++k;
                }
                (void)rig_socketcan_flush(&port.can); /* the burst's frames, one sendmmsg */
                if (k == 0) {
                    (void)rig_socketcan_wait(&port.can, 1);
                }
            } else {
                int due = rig_target_tick_due(&g_target) && !port.stalled;
                uint64_t t = now_ns(), late_ns = 0u;
                unsigned burst = 0u;
                rig_rt_clock_due(&clk, due, t);
                while (due && rig_rt_clock_take(&clk, t, burst, period, &late_ns)) {
                    const uint64_t late_us = late_ns / 1000u;
                    rig_target_tick(&g_target, now_us32(),
                                    (late_us > UINT32_MAX) ? UINT32_MAX : (uint32_t)late_us);
                    ++burst;
                    (void)rig_socketcan_flush(&port.can); /* this tick's frames now */
                    drain(&port, &g_target);
                    rig_target_poll(&g_target, now_us32()); /* status and timeouts go on */
                    due = rig_target_tick_due(&g_target) && !port.stalled;
                    t = now_ns();
                }
                (void)rig_socketcan_flush(&port.can);
                rig_rt_sleep_until(rig_rt_clock_wake(&clk, due, t, period, NULL), &g_stop);
            }
        }
    }
    rig_target_status_now(&g_target, now_us32()); /* a final status */
    fprintf(stderr,
            "rigtarget: stopped (faults 0x%02x, late ticks %lu, worst lateness %lu us, tx dropped "
            "%lu, rx dropped by the kernel %lu)\n",
            (unsigned)rig_target_faults(&g_target),
            (unsigned long)rig_target_counters(&g_target)->late_ticks,
            (unsigned long)rig_target_counters(&g_target)->worst_lateness_us,
            (unsigned long)port.can.tx_dropped, (unsigned long)rig_socketcan_rx_dropped(&port.can));
    rig_socketcan_close(&port.can);
    return (port.bus_errno != 0) ? 1 : 0;
}
