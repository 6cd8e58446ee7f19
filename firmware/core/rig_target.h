/* rig_target.h - the HIL target: state machine, drive ring buffer, response
 * stream, status and counters frames, E2E checks (rig_target.c), the safe
 * ramp (rig_ramp.c) and the parameter protocol (rig_target_param.c).
 *
 * Portable core: no I/O, no clock, no heap, no floats. The port feeds received
 * frames (rig_target_on_frame), calls rig_target_poll often and
 * rig_target_tick when a tick is due, passing the time in microseconds
 * (any monotonic origin; wraps mod 2^32). Frames go out through the port's
 * tx. Protocol: can_dbc/PROTOCOL.md. A port reads the target only through
 * the functions below and never writes its fields.
 *
 * Q formats: positions mm Q16.16, valve command Q1.30 (rig_loop.h); the ramp
 * keeps position and step in mm Q32.32 (int64) for sub-LSB acceleration.
 *
 * Axes (issue 18, protocol 3): the target runs the rig_axes_coeffs_t's n
 * axes (1 .. RIG_MAX_AXES) at one tick, each with its own drive stream, ring
 * buffer, references, software limits and response streams. A tick runs
 * when every axis has its sample; a limit on any axis, or the warp limit
 * between them, starts the safe ramp of every axis, and all reach their hold
 * in the same tick (rig_ramp.h). One axis is today's target, frame for frame.
 */
#ifndef RIG_TARGET_H
#define RIG_TARGET_H

#include <stdbool.h>
#include <stdint.h>

#include "rig_axes.h"
#include "rig_loop.h"
#include "rig_port.h"
#include "rig_proto.h"
#include "rig_ramp.h"

/* Drive ring buffer, samples (a power of two, >= 1024). */
#ifndef RIG_TARGET_BUFFER_SAMPLES
#define RIG_TARGET_BUFFER_SAMPLES 2048u
#endif
/* RIG_STATUS and the RIG_COUNTERS pages: the DBC's cycle time (50 ms). */
#define RIG_TARGET_STATUS_PERIOD_US (RIG_CAN_RIG_STATUS_CYCLE_TIME_MS * 1000u)
/* Free-run only: the buffer empty this long (or the heartbeat timeout, if that
 * is longer) means the host hung mid-play: UNDERRUN. A free-run target waits
 * for the host's next sample without stepping the rig, so a slow host is
 * harmless; only a hung one must end the play (ms). */
#define RIG_TARGET_FREE_RUN_STALL_MS 2000u
/* After the ramp's reference stops, the loop keeps running this long so the
 * actuator settles at the hold (ms). */
#define RIG_TARGET_SETTLE_MS 100u

/* RIG_STATUS.STATE (the DBC's value table). */
typedef enum rig_state {
    RIG_STATE_IDLE = RIG_CAN_RIG_STATUS_STATE_IDLE_CHOICE,
    RIG_STATE_ARMED = RIG_CAN_RIG_STATUS_STATE_ARMED_CHOICE,
    RIG_STATE_RUNNING = RIG_CAN_RIG_STATUS_STATE_RUNNING_CHOICE,
    RIG_STATE_DONE = RIG_CAN_RIG_STATUS_STATE_DONE_CHOICE,
    RIG_STATE_FAULT = RIG_CAN_RIG_STATUS_STATE_FAULT_CHOICE
} rig_state_t;

/* Fault cause bits (RIG_STATUS.FAULTS). */
#define RIG_FAULT_UNDERRUN        (1u << 0)
#define RIG_FAULT_HEARTBEAT       (1u << 1)
#define RIG_FAULT_SHUTDOWN        (1u << 2)
#define RIG_FAULT_STROKE_LIMIT    (1u << 3)
#define RIG_FAULT_VELOCITY_LIMIT  (1u << 4)
#define RIG_FAULT_DRIVE_SEQUENCE  (1u << 5)
#define RIG_FAULT_ABORT           (1u << 6)
#define RIG_FAULT_BUFFER_OVERFLOW (1u << 7)

/* Result of rig_target_on_frame: 0 accepted, negative = why it was dropped. */
typedef enum rig_target_result {
    RIG_TARGET_OK = 0,
    RIG_TARGET_E_UNKNOWN_ID = -1,
    RIG_TARGET_E_DLC = -2,
    RIG_TARGET_E_CRC = -3,
    RIG_TARGET_E_COUNTER = -4,
    RIG_TARGET_E_SEQUENCE = -5,
    RIG_TARGET_E_OVERFLOW = -6,
    RIG_TARGET_E_STATE = -7, /* valid frame, not acceptable in this state */
    RIG_TARGET_E_ARG = -8
} rig_target_result_t;

/* Monotonic fault counters since init (saturating, never reset: RESET and ARM
 * leave them); RIG_COUNTERS carries them mod 2^16. */
typedef struct rig_target_counters {
    uint32_t crc_errors;
    uint32_t counter_errors;
    uint32_t lost_frames;
    uint32_t seq_errors;
    uint32_t dlc_errors;
    uint32_t unknown_ids;
    uint32_t underruns;
    uint32_t buffer_overflows;
    uint32_t late_ticks;
    uint32_t clamps;
    uint32_t ignored_frames;
    uint32_t param_rejects;
    uint32_t worst_lateness_us; /* the largest late_us a tick was given (a maximum, not a count) */
} rig_target_counters_t;

typedef struct rig_target_config {
    uint8_t node;  /* 1..31 */
    bool free_run; /* underrun rule when ticks do not wait for the clock (PROTOCOL.md) */
} rig_target_config_t;

/* The axes a target of coefficients ac runs: a constant 1 on a one-axis
 * build (the board), so that its loops over the axes fold away. */
#define RIG_TARGET_N(t) ((RIG_MAX_AXES == 1) ? 1u : (unsigned)(t)->ac.n)

/* One axis's drive stream and references. */
typedef struct rig_target_axis {
    /* drive ring buffer, mm Q16.16 */
    int32_t buf[RIG_TARGET_BUFFER_SAMPLES];
    uint32_t head;         /* index of the oldest sample */
    uint32_t count;        /* samples buffered */
    uint32_t expected_seq; /* next drive frame SEQ */
    uint32_t received;     /* drive samples accepted since ARM */
    /* reference history, mm Q16.16 */
    int32_t ref_q16;
    int32_t prev_ref_q16;
    bool stream_valve; /* also the axis's RIG_VALVE */
} rig_target_axis_t;

typedef struct rig_target {
    rig_target_config_t cfg;
    rig_port_t port;
    rig_axes_coeffs_t ac;       /* own copy: parameter writes change it; ac.axis[0]'s rate_hz,
                             heartbeat_timeout_ms and bus_bitrate are the target's */
    rig_axes_t model;           /* the virtual rig: every axis, and the coupled specimen */
    rig_axes_out_t out;         /* last tick's outputs */
    int32_t plant_warp_max_q16; /* the plant file's warp limit: LIMIT_WARP's ceiling */

    rig_state_t state;
    uint8_t faults;      /* latched cause bits */
    uint16_t faults_ext; /* latched FAULTS_EXT bits (RIG_PROTO_FAULT_EXT_*) */
    uint8_t fault_axis;  /* 1..n: the axis whose fault started the ramp; 0: none of one axis */
    bool ramping;
    bool stream_force; /* also RIG_FORCE (axis 1's load cell) */
    bool stream_accel; /* also every axis's RIG_ACCEL (a coupled specimen) */

    rig_target_axis_t ax[RIG_MAX_AXES];
    uint32_t drive_len; /* samples of the drive (START), every axis */
    uint32_t consumed;  /* drive samples consumed since START, every axis */
    uint32_t tick;      /* ticks run since START (drive + ramp) */

    /* the ramp of every axis (rig_ramp.h) */
    rig_ramps_t ramp;
    uint32_t settle_ticks;

    /* response pairing */
    rig_axes_out_t pend_out; /* the first tick of a frame pair */
    bool pend;
    uint32_t resp_seq;

    /* E2E state: per received id, per sent id (the per-axis streams per axis) */
    uint8_t rx_last[RIG_MAX_AXES][RIG_MSG_N_RX];
    bool rx_synced[RIG_MAX_AXES][RIG_MSG_N_RX];
    uint8_t tx_counter[RIG_MAX_AXES][RIG_MSG_N];

    /* timers (us, wrap-safe differences) */
    uint32_t last_host_us;
    uint32_t empty_since_us;
    uint32_t last_status_us;
    bool status_sent;

    rig_target_counters_t cnt;
} rig_target_t;

/* Sets up the target in IDLE with a copy of the coefficients of its axes
 * (their limits/heartbeat_timeout_ms are the start values; a single-axis
 * program wraps its rig_coeffs_t with rig_axes_coeffs_single). */
rig_target_result_t rig_target_init(rig_target_t *t, const rig_target_config_t *cfg,
                                    const rig_axes_coeffs_t *ac, const rig_port_t *port,
                                    uint32_t now_us);

/* One received classic frame (11-bit id). Malformed frames are counted and
 * dropped; they never change the state or the actuator. */
rig_target_result_t rig_target_on_frame(rig_target_t *t, uint32_t id, const uint8_t *data,
                                        uint8_t len, uint32_t now_us);

/* A frame the port could not pass on (extended, RTR, FD): counted as unknown. */
void rig_target_on_foreign_frame(rig_target_t *t);

/* Timers: heartbeat loss, free-run underrun, status/counters every 50 ms. */
void rig_target_poll(rig_target_t *t, uint32_t now_us);

/* True when a tick has work: RUNNING or ramping. */
bool rig_target_tick_due(const rig_target_t *t);
/* True when a tick can run without waiting (free-run): ramping, or RUNNING
 * with a sample in the buffer. */
bool rig_target_tick_ready(const rig_target_t *t);

/* Runs one tick (consumes a sample, or underruns, or ramps). No-op when no
 * tick is due, except for the lateness. `late_us` is how long after its due
 * time the port started this tick, us, as the port measures it (0 in
 * free-run): the worst is kept (WORST_LATENESS_US), and a tick more than one
 * period late counts in LATE_TICKS. */
void rig_target_tick(rig_target_t *t, uint32_t now_us, uint32_t late_us);

/* Shutdown request (SIGINT/SIGTERM): safe ramp if moving, FAULT(SHUTDOWN).
 * The port keeps ticking until rig_target_tick_due() is false. */
void rig_target_shutdown(rig_target_t *t, uint32_t now_us);

/* Sends the status and counters frames now (e.g. a final status before the
 * port exits); the next periodic one follows 50 ms later. */
void rig_target_status_now(rig_target_t *t, uint32_t now_us);

/* Read-only views for the port. */
static inline rig_state_t rig_target_state(const rig_target_t *t)
{
    return t->state;
}
/* Latched fault cause bits (RIG_FAULT_*). */
static inline uint8_t rig_target_faults(const rig_target_t *t)
{
    return t->faults;
}
/* The tick rate in effect (a RATE_HZ write changes it in IDLE), Hz. */
static inline uint32_t rig_target_rate_hz(const rig_target_t *t)
{
    return t->ac.axis[0].rate_hz;
}
/* Samples buffered on the axis that has the fewest (a tick needs one on every axis). */
static inline uint32_t rig_target_buffered(const rig_target_t *t)
{
    uint32_t m = t->ax[0].count;
    unsigned a;
    for (a = 1u; a < RIG_TARGET_N(t); ++a) {
        m = (t->ax[a].count < m) ? t->ax[a].count : m;
    }
    return m;
}
/* Free drive-buffer space, samples: that of the fullest axis. */
static inline uint32_t rig_target_free(const rig_target_t *t)
{
    uint32_t m = t->ax[0].count;
    unsigned a;
    for (a = 1u; a < RIG_TARGET_N(t); ++a) {
        m = (t->ax[a].count > m) ? t->ax[a].count : m;
    }
    return RIG_TARGET_BUFFER_SAMPLES - m;
}
/* The target's axes. */
static inline unsigned rig_target_axes(const rig_target_t *t)
{
    return RIG_TARGET_N(t);
}
static inline const rig_target_counters_t *rig_target_counters(const rig_target_t *t)
{
    return &t->cnt;
}

#endif /* RIG_TARGET_H */
