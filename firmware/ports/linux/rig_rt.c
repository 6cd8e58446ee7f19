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

static int hold_cpu_awake(const char *prog)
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
        if (w >= 0) {
            errno = EIO; /* a short write */
        }
    }
    if (errno == ENOENT) {
        fprintf(stderr,
                "%s: warning: /dev/cpu_dma_latency is missing (a kernel without PM QoS, or a "
                "container without the device); a wake-up from a deep idle state may be late\n",
                prog);
    } else {
        fprintf(stderr,
                "%s: warning: cannot keep the CPUs out of deep idle states "
                "(/dev/cpu_dma_latency: %s); a wake-up from idle may be late (run as root, or "
                "give the user write access to /dev/cpu_dma_latency with a udev rule: "
                "capabilities do not grant it)\n",
                prog, strerror(errno));
    }
    if (g_latency_fd >= 0) {
        (void)close(g_latency_fd);
        g_latency_fd = -1;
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
    out->priority = 0;
    out->locked = 0;
    out->cpu = -1;
    out->awake = 0;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
        out->locked = 1;
        prefault_stack();
    } else {
        fprintf(stderr,
                "%s: warning: cannot lock memory (mlockall: %s); page faults may delay ticks "
                "(raise `memlock` in /etc/security/limits.conf, or run with CAP_IPC_LOCK)\n",
                prog, strerror(errno));
    }
    if (cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET((size_t)cpu, &set);
        if (sched_setaffinity(0, sizeof set, &set) == 0) {
            out->cpu = cpu;
        } else {
            fprintf(stderr, "%s: warning: cannot pin to CPU %d (sched_setaffinity: %s)\n", prog,
                    cpu, strerror(errno));
        }
    }
    if (priority > 0) {
        /* with real-time scheduling asked for only: the hold keeps every CPU
         * out of deep idle states (more power) for as long as the loop runs */
        out->awake = hold_cpu_awake(prog);
    }
    if (priority > 0) {
        struct sched_param sp;
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = priority;
        if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
            out->priority = priority;
        } else {
            fprintf(stderr,
                    "%s: warning: SCHED_FIFO priority %d not permitted (%s); running with normal "
                    "scheduling (give the user an rtprio limit in /etc/security/limits.conf, or "
                    "CAP_SYS_NICE)\n",
                    prog, priority, strerror(errno));
        }
    }
}
