/* target_jitter.c - real-time mode of the target over a null port, natively:
 * rigtarget's real-time loop (its timing is rigtarget's own, rig_rt_clock_* of
 * rig_rt.h, as firmware/ports/linux/rigtarget.c runs it: sleep with
 * clock_nanosleep(TIMER_ABSTIME) on CLOCK_MONOTONIC to the next tick, run the
 * ticks that are due in bursts of at most RIG_RT_MAX_BURST, sleep at least
 * RIG_RT_MIN_SLEEP_NS when still behind; model time stays nominal) at RATE Hz
 * for SECONDS, the core RUNNING on a self-fed drive, with rigtarget's own
 * real-time set-up (rig_rt.h: SCHED_FIFO at PRIORITY, memory locked, stack
 * prefaulted). Prints two figures:
 *   (above THRESHOLD: at THRESHOLD or later, as the histogram's
 *   "us >= THRESHOLD" rows that bench/rt-compare counts)
 *   wake-ups: the lateness of each return from clock_nanosleep against the
 *     tick it slept for, p50/p99/max and the count above THRESHOLD us: what
 *     cyclictest measures (one sample per sleep; cyclictest, too, skips the
 *     periods a late wake-up has missed instead of counting each). The short
 *     sleeps the loop takes while it is still behind after a burst are not
 *     samples (cyclictest has none; their lateness is in the ticks' figure);
 *   ticks: the lateness of every tick against its nominal time (what
 *     RIG_COUNTERS reports), which also counts the catch-up ticks after one
 *     late wake-up: a 5 ms stall makes 5 late ticks but one late wake-up.
 * With HIST_FILE, also writes the wake-up latencies as cyclictest's --histogram
 * does (one "us count" line per microsecond up to 10 ms, then its "# Max
 * Latencies" and "# Histogram Overflows" lines), so bench/rt-compare reads
 * both the same way.
 * usage: target_jitter [SECONDS=30] [RATE=1000] [PRIORITY=80] [THRESHOLD_US=200] [HIST_FILE] */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "rig_coeffs.h"
#include "rig_rt.h"
#include "rig_target.h"

static int null_tx(void *ctx, uint32_t id, const uint8_t *d, uint8_t len)
{
    (void)ctx; (void)id; (void)d; (void)len;
    return 0;
}
static rig_target_t g_t;
static void on_state(void *ctx, unsigned s, unsigned f)
{
    (void)ctx;
    if (getenv("JITTER_DEBUG")) fprintf(stderr, "state %u faults %u\n", s, f);
}
static const rig_port_vtable_t null_vt = {null_tx, NULL, on_state};

static uint64_t ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

static void feed(uint32_t id, uint8_t *buf, int len)
{
    (void)rig_target_on_frame(&g_t, id, buf, (uint8_t)len, (uint32_t)(ns() / 1000u));
}

int main(int argc, char **argv)
{
    long secs = argc > 1 ? atol(argv[1]) : 30;
    long rate = argc > 2 ? atol(argv[2]) : 1000;
    int prio = argc > 3 ? atoi(argv[3]) : RIG_RT_DEFAULT_PRIORITY;
    uint64_t threshold_ns = (uint64_t)(argc > 4 ? atol(argv[4]) : 200) * 1000u, above = 0;
    rig_rt_report_t rt;
    uint64_t n = (secs > 0 && rate > 0) ? (uint64_t)(secs * rate) : 0u, k,
             period = 1000000000u / (uint64_t)(rate > 0 ? rate : 1), over = 0;
    uint64_t *wake = malloc(n * sizeof *wake);
    uint64_t nw = 0, wake_above = 0;
    rig_params_t p;
    rig_coeffs_t c;
    rig_axes_coeffs_t ac;
    rig_rt_clock_t clk;
    char err[256];
    rig_target_config_t cfg = {1u, false};
    rig_port_t port = {&null_vt, NULL};
    uint8_t buf[8];
    uint32_t seq = 0u;
    uint8_t dctr = 0u;
    rig_params_defaults(&p);
    p.v[RIG_P_RATE_HZ] = (double)rate;
    p.v[RIG_P_HEARTBEAT_MS] = 60000.0;
    if (n == 0) {
        fprintf(stderr, "target_jitter: SECONDS and RATE must give at least one tick\n");
        return 2;
    }
    if (!wake || rig_params_to_coeffs(&p, &c, err, sizeof err) != 0) return 1;
    rig_axes_coeffs_single(&ac, &c);
    if (rig_target_init(&g_t, &cfg, &ac, &port, 0u) != RIG_TARGET_OK) {
        fprintf(stderr, "target_jitter: rig_target_init refused the default plant\n");
        return 1;
    }
    rig_rt_setup("target_jitter", prio, -1, &rt);
    {
        rig_proto_command_t cmd = {0u, RIG_CMD_ARM, 0u};
        feed(rig_proto_id(RIG_MSG_COMMAND, 1u), buf, rig_proto_encode_command(rig_proto_id(RIG_MSG_COMMAND, 1u), &cmd, buf));
        cmd.counter = 1u; cmd.code = RIG_CMD_START; cmd.drive_length = (uint32_t)n + 4u;
        for (k = 0; k < 512; ++k) {
            rig_proto_stream_t d = {dctr++, seq++, {0, 0}};
            feed(rig_proto_id(RIG_MSG_DRIVE, 1u), buf, rig_proto_encode_drive(rig_proto_id(RIG_MSG_DRIVE, 1u), &d, buf));
        }
        feed(rig_proto_id(RIG_MSG_COMMAND, 1u), buf, rig_proto_encode_command(rig_proto_id(RIG_MSG_COMMAND, 1u), &cmd, buf));
    }
    rig_rt_clock_init(&clk, ns());
    rig_rt_clock_due(&clk, 1, ns() + period); /* the first tick a period from now */
    k = 0;
    while (k < n) {
        uint64_t t = ns(), late = 0u, asked;
        unsigned burst = 0u;
        int behind = 0; /* a catch-up sleep, not a tick's wake-up */
        /* rigtarget's real-time loop (rigtarget.c): the ticks due, then sleep */
        while (k < n && rig_rt_clock_take(&clk, t, burst, period, &late)) {
            if (late > period) ++over;
            if (late >= threshold_ns) ++above;
            if ((k & 1u) == 0u) { /* the drive stream: one frame every second tick */
                rig_proto_stream_t d = {dctr++, seq++, {0, 0}};
                dctr &= 15u;
                feed(rig_proto_id(RIG_MSG_DRIVE, 1u), buf,
                     rig_proto_encode_drive(rig_proto_id(RIG_MSG_DRIVE, 1u), &d, buf));
            }
            rig_target_poll(&g_t, (uint32_t)(t / 1000u));
            rig_target_tick(&g_t, (uint32_t)(t / 1000u), (uint32_t)(late / 1000u));
            ++k;
            ++burst;
            t = ns();
        }
        if (k >= n) break;
        asked = rig_rt_clock_wake(&clk, 1, t, period, &behind);
        rig_rt_sleep_until(asked, NULL);
        t = ns();
        if (!behind && nw < n) {
            wake[nw] = t > asked ? t - asked : 0;
            if (wake[nw] >= threshold_ns) ++wake_above;
            ++nw;
        }
    }
    qsort(wake, nw, sizeof *wake, cmp);
    if (nw == 0) {
        fprintf(stderr, "target_jitter: no wake-up on time to measure\n");
        return 1;
    }
    if (argc > 5) {
        FILE *hf = fopen(argv[5], "w");
        uint64_t i = 0, over_hist = 0;
        if (!hf) return 1;
        for (unsigned us = 0; us < 10000u; ++us) {
            uint64_t cnt = 0;
            while (i < nw && wake[i] / 1000u == us) { ++cnt; ++i; }
            fprintf(hf, "%06u %06llu\n", us, (unsigned long long)cnt);
        }
        over_hist = nw - i;
        fprintf(hf, "# Max Latencies: %05llu\n# Histogram Overflows: %05llu\n",
                (unsigned long long)(wake[nw - 1] / 1000u), (unsigned long long)over_hist);
        fclose(hf);
    }
    {
        const rig_target_counters_t *cnt = rig_target_counters(&g_t);
        fprintf(stderr, "counters: underruns %u seq %u counter %u lost %u overflow %u\n",
                (unsigned)cnt->underruns, (unsigned)cnt->seq_errors, (unsigned)cnt->counter_errors,
                (unsigned)cnt->lost_frames, (unsigned)cnt->buffer_overflows);
    }
    printf("real-time %ld s at %ld Hz (null port, native, sched %s %d, memory %s, idle %s): wake-ups %llu, "
           "lateness p50 %.1f us, p99 %.1f us, max %.1f us; %llu wake-ups above %llu us; "
           "ticks %llu: %llu later than %llu us, %llu more than a period late (caught up); "
           "state %u faults 0x%02x\n",
           secs, rate, rt.priority > 0 ? "fifo" : "normal", rt.priority,
           rt.locked ? "locked" : "pageable", rt.awake ? "shallow" : "any", (unsigned long long)nw, (double)wake[nw / 2] / 1e3,
           (double)wake[(nw * 99) / 100] / 1e3, (double)wake[nw - 1] / 1e3, (unsigned long long)wake_above,
           (unsigned long long)(threshold_ns / 1000u), (unsigned long long)n,
           (unsigned long long)above, (unsigned long long)(threshold_ns / 1000u),
           (unsigned long long)over, (unsigned)rig_target_state(&g_t),
           (unsigned)rig_target_faults(&g_t));
    free(wake);
    return 0;
}
