/* rig_rt.c - real-time set-up of the Linux port (see rig_rt.h). */
#define _GNU_SOURCE /* sched_setaffinity, CPU_SET */
#include "rig_rt.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

static void prefault_stack(void)
{
    volatile unsigned char stack[RIG_RT_STACK_BYTES];
    size_t i;
    for (i = 0; i < sizeof stack; i += 4096u) {
        stack[i] = 0u;
    }
}

/* The PM QoS request of /dev/cpu_dma_latency holds while its file stays open:
 * this descriptor is kept for the life of the process (closed at exit). */
static int g_latency_fd = -1;

/* The steps that were not permitted, for the one warning line: what failed
 * (with why) and how to permit it. */
typedef struct rt_missing {
    char what[512];
    char fix[512];
} rt_missing_t;

static void append(char *buf, size_t size, const char *text)
{
    const size_t used = strlen(buf);
    if (used + 1u < size) {
        (void)snprintf(buf + used, size - used, "%s%s", used > 0u ? "; " : "", text);
    }
}

static void missing(rt_missing_t *m, const char *what, const char *fix)
{
    append(m->what, sizeof m->what, what);
    append(m->fix, sizeof m->fix, fix);
}

/* 1 when the 0 us request holds; else 0, errno saying why. */
static int hold_cpu_awake(void)
{
    const int32_t zero_us = 0;
    if (g_latency_fd >= 0) {
        return 1;
    }
    g_latency_fd = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
    if (g_latency_fd >= 0) {
        const ssize_t w = write(g_latency_fd, &zero_us, sizeof zero_us);
        if (w == (ssize_t)sizeof zero_us) {
            return 1;
        }
        {
            const int why = (w >= 0) ? EIO : errno; /* EIO: a short write */
            (void)close(g_latency_fd);
            g_latency_fd = -1;
            errno = why;
        }
    }
    return 0;
}

int rig_rt_pin_here(void)
{
    const int cpu = sched_getcpu();
    cpu_set_t set;
    if (cpu < 0) {
        return -1;
    }
    CPU_ZERO(&set);
    CPU_SET((size_t)cpu, &set);
    return (sched_setaffinity(0, sizeof set, &set) == 0) ? cpu : -1;
}

void rig_rt_setup(const char *prog, int priority, int cpu, rig_rt_report_t *out)
{
    rt_missing_t m;
    char what[160];
    m.what[0] = '\0';
    m.fix[0] = '\0';
    out->priority = 0;
    out->locked = 0;
    out->cpu = -1;
    out->awake = 0;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
        out->locked = 1;
        prefault_stack();
    } else {
        (void)snprintf(what, sizeof what,
                       "cannot lock memory (mlockall: %s), page faults may delay ticks",
                       strerror(errno));
        missing(&m, what, "raise `memlock` in /etc/security/limits.conf, or CAP_IPC_LOCK");
    }
    if (cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET((size_t)cpu, &set);
        if (sched_setaffinity(0, sizeof set, &set) == 0) {
            out->cpu = cpu;
        } else {
            (void)snprintf(what, sizeof what, "cannot pin to CPU %d (sched_setaffinity: %s)", cpu,
                           strerror(errno));
            missing(&m, what, "a CPU this process may run on (taskset -p, cpusets)");
        }
    }
    if (priority > 0) {
        /* with real-time scheduling asked for only: the hold keeps every CPU
         * out of deep idle states (more power) for as long as the loop runs */
        out->awake = hold_cpu_awake();
        if (!out->awake) {
            if (errno == ENOENT) {
                missing(&m,
                        "/dev/cpu_dma_latency is missing (a kernel without PM QoS, or a "
                        "container without the device), a wake-up from a deep idle state may "
                        "be late",
                        "the device in the container");
            } else {
                (void)snprintf(what, sizeof what,
                               "cannot keep the CPUs out of deep idle states "
                               "(/dev/cpu_dma_latency: %s), a wake-up from idle may be late",
                               strerror(errno));
                missing(&m, what,
                        "run as root, or give the user write access to /dev/cpu_dma_latency "
                        "with a udev rule (capabilities do not grant it)");
            }
        }
        {
            struct sched_param sp;
            memset(&sp, 0, sizeof sp);
            sp.sched_priority = priority;
            if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
                out->priority = priority;
            } else {
                (void)snprintf(what, sizeof what,
                               "SCHED_FIFO priority %d not permitted (%s), running with normal "
                               "scheduling",
                               priority, strerror(errno));
                missing(&m, what,
                        "give the user an rtprio limit in /etc/security/limits.conf, or "
                        "CAP_SYS_NICE");
            }
        }
    }
    if (m.what[0] != '\0') {
        fprintf(stderr, "%s: warning: %s (to permit: %s; README, Real-time rights)\n", prog, m.what,
                m.fix);
    }
}

void rig_rt_clock_init(rig_rt_clock_t *c, uint64_t now_ns)
{
    c->next_ns = now_ns;
    c->was_due = 0;
}

void rig_rt_clock_due(rig_rt_clock_t *c, int due, uint64_t now_ns)
{
    if (due && !c->was_due) {
        c->next_ns = now_ns; /* the drive's model time starts now */
    }
    c->was_due = due;
}

int rig_rt_clock_take(rig_rt_clock_t *c, uint64_t t_ns, unsigned burst, uint64_t period_ns,
                      uint64_t *late_ns)
{
    if (t_ns < c->next_ns || burst >= RIG_RT_MAX_BURST) {
        return 0;
    }
    *late_ns = t_ns - c->next_ns;
    c->next_ns += period_ns;
    return 1;
}

uint64_t rig_rt_clock_wake(rig_rt_clock_t *c, int due, uint64_t t_ns, uint64_t period_ns,
                           int *behind)
{
    if (!due) {
        c->next_ns = (t_ns > c->next_ns) ? t_ns + period_ns : c->next_ns;
        while (c->next_ns <= t_ns) {
            c->next_ns += period_ns;
        }
    }
    /* Behind after a burst (an overloaded machine): sleep a little anyway, so
     * that a SCHED_FIFO loop never takes the CPU from everything else; the
     * late ticks catch up in the next bursts (model time is nominal). */
    if (behind != NULL) {
        *behind = c->next_ns <= t_ns;
    }
    return (c->next_ns > t_ns) ? c->next_ns : t_ns + RIG_RT_MIN_SLEEP_NS;
}

void rig_rt_sleep_until(uint64_t wake_ns, const volatile sig_atomic_t *stop)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(wake_ns / 1000000000u);
    ts.tv_nsec = (long)(wake_ns % 1000000000u);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
        if (stop != NULL && *stop) {
            break;
        }
    }
}
