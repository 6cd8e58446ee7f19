/* rig_rt.h - the real-time set-up of rigtarget's loop, the way Linux control
 * loops do it (cyclictest is the reference): SCHED_FIFO at a priority, all
 * memory locked (mlockall MCL_CURRENT|MCL_FUTURE), the stack prefaulted so the
 * loop never takes a page fault, the CPUs kept out of deep idle states when a
 * SCHED_FIFO priority is asked for (a 0 us request on /dev/cpu_dma_latency,
 * held while the process runs, as cyclictest does by default: waking from a
 * deep C-state costs up to hundreds of microseconds; it costs power), and
 * optionally the thread pinned to one CPU.
 *
 * Each step that is not permitted (no rtprio limit or CAP_SYS_NICE, a small
 * RLIMIT_MEMLOCK, no write access to /dev/cpu_dma_latency) gives one warning on stderr naming the step and how to
 * permit it, and the loop runs without it: never an error, never silent. */
#ifndef RIG_RT_H
#define RIG_RT_H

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

#endif /* RIG_RT_H */
