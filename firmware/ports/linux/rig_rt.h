/* rig_rt.h - the real-time set-up of rigtarget's loop, the way Linux control
 * loops do it (cyclictest is the reference): SCHED_FIFO at a priority, all
 * memory locked (mlockall MCL_CURRENT|MCL_FUTURE), the stack prefaulted so the
 * loop never takes a page fault, the CPUs kept out of deep idle states when a
 * SCHED_FIFO priority is asked for (a 0 us request on /dev/cpu_dma_latency,
 * held while the process runs, as cyclictest does by default: waking from a
 * deep C-state costs up to hundreds of microseconds; it costs power), and
 * optionally the thread pinned to one CPU.
 *
 * The steps that are not permitted (no rtprio limit or CAP_SYS_NICE, a small
 * RLIMIT_MEMLOCK, no write access to /dev/cpu_dma_latency, a CPU not allowed)
 * give one warning line on stderr, naming each step, why, and how to permit
 * it, and the loop runs without them: never an error, never silent.
 *
 * rig_rt_clock_* and rig_rt_sleep_until are the loop's timing, shared by
 * rigtarget's real-time mode and bench/target_jitter.c, so that the benchmark
 * measures the loop rigtarget runs. */
#ifndef RIG_RT_H
#define RIG_RT_H

#include <signal.h>
#include <stdint.h>

/* Default SCHED_FIFO priority of the real-time loop (as cyclictest -p80: above
 * the kernel's threaded IRQ handlers at 50, below the watchdogs at 99). */
#define RIG_RT_DEFAULT_PRIORITY 80
/* Ticks the real-time loop runs back to back when it is behind, before it
 * sleeps RIG_RT_MIN_SLEEP_NS anyway: a SCHED_FIFO loop that has fallen behind
 * (an overloaded or emulated machine) must not take the CPU from the host
 * process that feeds it. */
#define RIG_RT_MAX_BURST    8
#define RIG_RT_MIN_SLEEP_NS 100000u

/* Stack the loop may use, prefaulted after mlockall, bytes. */
#define RIG_RT_STACK_BYTES (256 * 1024)

typedef struct rig_rt_report {
    int priority; /* in effect: 0 = normal scheduling */
    int locked;   /* memory locked */
    int cpu;      /* pinned to this CPU, or -1 */
    int awake;    /* /dev/cpu_dma_latency held at 0 us */
} rig_rt_report_t;

/* Set up the calling thread: `priority` 0 = normal scheduling, 1..99 =
 * SCHED_FIFO; `cpu` -1 = any. `prog` names the program in warnings. Fills
 * *out with what is in effect. */
void rig_rt_setup(const char *prog, int priority, int cpu, rig_rt_report_t *out);

/* Pins the calling thread to the CPU it runs on: the CPU, or -1 when it
 * cannot. Free-run uses it so that every frame it sends takes the same
 * CPU's receive backlog in the kernel: on vcan a sender that moves between
 * CPUs can have its frames delivered out of order (seen: a response frame
 * 29 SEQs late, four axes in the test VM). */
int rig_rt_pin_here(void);

/* The real-time loop's clock (CLOCK_MONOTONIC, ns). Model time is nominal:
 * the ticks are due every period from the moment ticks became due (the
 * drive's start), a late wake-up runs the missed ticks as catch-up bursts of
 * at most RIG_RT_MAX_BURST, and while nothing is due the next tick time
 * follows the clock. */
typedef struct rig_rt_clock {
    uint64_t next_ns; /* the next tick's nominal time */
    int was_due;
} rig_rt_clock_t;

void rig_rt_clock_init(rig_rt_clock_t *c, uint64_t now_ns);

/* Before each burst: whether ticks are due now (the target has a drive and
 * room to send). On the change from not due to due the model time starts at
 * now_ns. */
void rig_rt_clock_due(rig_rt_clock_t *c, int due, uint64_t now_ns);

/* Within a burst (`burst` ticks run so far): 1 when the next tick is due at
 * t_ns, with its lateness in *late_ns, and the clock moves on a period; 0 when
 * it is not yet due or the burst is full. */
int rig_rt_clock_take(rig_rt_clock_t *c, uint64_t t_ns, unsigned burst, uint64_t period_ns,
                      uint64_t *late_ns);

/* After a burst, at t_ns: the time to sleep until, the next tick's time, or
 * RIG_RT_MIN_SLEEP_NS from now when the loop is behind (then *behind = 1, if
 * behind is not NULL: a catch-up sleep, not a tick's wake-up). With nothing
 * due (`due` 0) the next tick time is moved past t_ns first. */
uint64_t rig_rt_clock_wake(rig_rt_clock_t *c, int due, uint64_t t_ns, uint64_t period_ns,
                           int *behind);

/* clock_nanosleep(TIMER_ABSTIME) on CLOCK_MONOTONIC until wake_ns, again
 * after a signal unless *stop is set (stop may be NULL). */
void rig_rt_sleep_until(uint64_t wake_ns, const volatile sig_atomic_t *stop);

#endif /* RIG_RT_H */
