/* Target core with the fake port: state machine, flow control, every fault
 * path, every malformed-frame class, parameters, E2E counters. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "fake_port.h"
#include "rig_can.h"
#include "rig_crc8.h"
#include "rig_fixed.h"

#define MM(x) ((int32_t)((x)*65536))

typedef struct fx {
    rig_target_t t;
    fake_port_t port;
    rig_coeffs_t coeffs;
    uint8_t ctr[RIG_MSG_N_RX];
    uint32_t now;
    uint32_t seq;
} fx_t;

static fx_t g_fx;

static int setup(void **state)
{
    fx_t *f = &g_fx;
    rig_target_config_t cfg = { 1u, false };
    rig_port_t port;
    memset(f, 0, sizeof *f);
    f->port.set_rate_ok = 1;
    assert_int_equal(fake_default_coeffs(&f->coeffs), 0);
    port.vt = &fake_vtable;
    port.ctx = &f->port;
    f->now = 1000u;
    assert_int_equal(fake_init_one(&f->t, &cfg, &f->coeffs, &port, f->now), RIG_TARGET_OK);
    *state = f;
    return 0;
}

static rig_target_result_t feed(fx_t *f, rig_msg_t m, const uint8_t *buf, int len)
{
    assert_true(len > 0);
    return rig_target_on_frame(&f->t, rig_proto_id(m, 1u), buf, (uint8_t)len, f->now);
}

static rig_target_result_t cmd(fx_t *f, uint8_t code, uint32_t n)
{
    uint8_t buf[8];
    rig_proto_command_t c = { 0u, code, n };
    c.counter = f->ctr[RIG_MSG_COMMAND]++;
    return feed(f, RIG_MSG_COMMAND, buf,
                rig_proto_encode_command(rig_proto_id(RIG_MSG_COMMAND, 1u), &c, buf));
}

static rig_target_result_t hb(fx_t *f)
{
    uint8_t buf[8];
    uint8_t c = f->ctr[RIG_MSG_HEARTBEAT]++;
    return feed(f, RIG_MSG_HEARTBEAT, buf,
                rig_proto_encode_heartbeat(rig_proto_id(RIG_MSG_HEARTBEAT, 1u), c, buf));
}

static rig_target_result_t drive(fx_t *f, int32_t s0, int32_t s1)
{
    uint8_t buf[8];
    rig_proto_stream_t d;
    d.counter = f->ctr[RIG_MSG_DRIVE]++;
    d.seq = f->seq++;
    d.sample[0] = s0;
    d.sample[1] = s1;
    return feed(f, RIG_MSG_DRIVE, buf,
                rig_proto_encode_drive(rig_proto_id(RIG_MSG_DRIVE, 1u), &d, buf));
}

/* Sends a parameter request for 0-based axis `axis` and returns the ack
 * (RESULT and value), whose AXIS must echo it. */
static struct rig_can_rig_param_ack_t param_axis(fx_t *f, uint8_t op, uint8_t id, uint8_t axis,
                                                 int32_t v)
{
    uint8_t buf[8];
    rig_proto_param_t p = { 0u, op, id, axis, v, 0u };
    struct rig_can_rig_param_ack_t a;
    const fake_frame_t *fr;
    uint32_t before = f->port.n;
    p.counter = f->ctr[RIG_MSG_PARAM_REQUEST]++;
    assert_int_equal(
        feed(f, RIG_MSG_PARAM_REQUEST, buf,
             rig_proto_encode_param(rig_proto_id(RIG_MSG_PARAM_REQUEST, 1u), false, &p, buf)),
        RIG_TARGET_OK);
    assert_int_equal(f->port.n, before + 1u);
    fr = &f->port.frames[before % FAKE_MAX_FRAMES];
    assert_int_equal(fr->id, RIG_CAN_RIG_PARAM_ACK_FRAME_ID);
    assert_int_equal(rig_crc8_frame(fr->id, fr->data, fr->len), fr->data[0]);
    assert_int_equal(rig_can_rig_param_ack_unpack(&a, fr->data, fr->len), 0);
    assert_int_equal(a.op, op);
    assert_int_equal(a.param_id, id);
    assert_int_equal(a.axis, axis);
    return a;
}

/* Sends a parameter request (axis 1, AXIS 0) and returns the ack. */
static struct rig_can_rig_param_ack_t param(fx_t *f, uint8_t op, uint8_t id, int32_t v)
{
    return param_axis(f, op, id, 0u, v);
}

/* The ack's value signal, whichever PARAM_ID it carries. */
#define ACK_FIELD(NAME, field, id, access, scope, min, max) \
    case (id):                                              \
        return a.field;
static int32_t ack_value_of(struct rig_can_rig_param_ack_t a)
{
    switch (a.param_id) {
        RIG_PROTO_PARAM_LIST(ACK_FIELD)
    default:
        return 0;
    }
}
#undef ACK_FIELD

/* Sine drive sample k, amplitude a mm at 2 Hz and 1 kHz. */
static int32_t sine_q16(uint32_t k, int32_t a_mm)
{
    /* integer-only parabola approximation of a sine, period 500 samples */
    int64_t ph = (int64_t)(k % 500u);
    int64_t x = (ph < 250) ? ph : (500 - ph); /* 0..250 */
    int64_t y = (4 * x * (250 - x)) * 65536 / (250 * 250);
    return (int32_t)(((ph < 250) ? y : -y) * a_mm);
}

static uint32_t count_id(const fx_t *f, uint32_t id)
{
    uint32_t k, n = 0u, lim = f->port.n < FAKE_MAX_FRAMES ? f->port.n : FAKE_MAX_FRAMES;
    for (k = 0u; k < lim; ++k) {
        n += (f->port.frames[k].id == id) ? 1u : 0u;
    }
    return n;
}

static void run_ticks(fx_t *f, uint32_t n)
{
    uint32_t k;
    for (k = 0u; k < n && rig_target_tick_due(&f->t); ++k) {
        f->now += 1000u;
        rig_target_tick(&f->t, f->now, 0u);
    }
}

/* --------------------------------------------------------------- tests */
static void test_play_to_done_and_stop(void **state)
{
    fx_t *f = *state;
    uint32_t k, n = 101u; /* odd: the last frame's SAMPLE1 is padding */
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_IDLE);
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_ARMED);
    for (k = 0u; k < n; k += 2u) {
        assert_int_equal(drive(f, sine_q16(k, 1), sine_q16(k + 1u, 1)), RIG_TARGET_OK);
    }
    assert_int_equal(rig_target_free(&f->t), RIG_TARGET_BUFFER_SAMPLES - 102u);
    assert_int_equal(cmd(f, RIG_CMD_START, n), RIG_TARGET_OK);
    assert_int_equal(rig_target_free(&f->t), RIG_TARGET_BUFFER_SAMPLES - n);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_RUNNING);
    run_ticks(f, 1000u);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_DONE);
    assert_int_equal(f->t.tick, n);
    assert_int_equal(count_id(f, RIG_CAN_RIG_RESPONSE_FRAME_ID), (n + 1u) / 2u);
    assert_int_equal(f->t.faults, 0u);
    assert_false(rig_target_tick_due(&f->t));
    assert_int_equal(cmd(f, RIG_CMD_STOP, 0u), RIG_TARGET_OK);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_IDLE);
}

static void test_illegal_commands_ignored(void **state)
{
    fx_t *f = *state;
    assert_int_equal(cmd(f, RIG_CMD_START, 10u), RIG_TARGET_E_STATE); /* not armed */
    assert_int_equal(cmd(f, 9u, 0u), RIG_TARGET_E_STATE);             /* unknown code */
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    assert_int_equal(cmd(f, RIG_CMD_START, 0u), RIG_TARGET_E_STATE); /* zero length */
    assert_int_equal(f->t.cnt.ignored_frames, 3u);
    assert_int_equal(cmd(f, RIG_CMD_DISARM, 0u), RIG_TARGET_OK);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_IDLE);
}

static void test_drive_in_idle_ignored(void **state)
{
    fx_t *f = *state;
    assert_int_equal(drive(f, 0, 0), RIG_TARGET_E_STATE);
    assert_int_equal(rig_target_free(&f->t), RIG_TARGET_BUFFER_SAMPLES);
}

static void test_buffer_capacity_and_overflow(void **state)
{
    fx_t *f = *state;
    uint32_t k;
    assert_true(RIG_TARGET_BUFFER_SAMPLES >= 1024u);
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    for (k = 0u; k < RIG_TARGET_BUFFER_SAMPLES / 2u; ++k) {
        assert_int_equal(drive(f, 0, 0), RIG_TARGET_OK);
    }
    assert_int_equal(rig_target_free(&f->t), 0u);
    assert_int_equal(drive(f, 0, 0), RIG_TARGET_E_OVERFLOW);
    assert_int_equal(f->t.cnt.buffer_overflows, 1u);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(f->t.faults & RIG_FAULT_BUFFER_OVERFLOW);
    assert_false(f->t.ramping); /* nothing was moving */
    assert_int_equal(cmd(f, RIG_CMD_RESET, 0u), RIG_TARGET_OK);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_IDLE);
    assert_int_equal(f->t.faults, 0u);
}

static void test_flow_control_stream(void **state)
{
    /* host rule: sent - responded <= capacity, never an overflow */
    fx_t *f = *state;
    uint32_t n = 5000u, sent = 0u, k;
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    while (sent + 2u <= RIG_TARGET_BUFFER_SAMPLES) {
        assert_int_equal(drive(f, sine_q16(sent, 2), sine_q16(sent + 1u, 2)), RIG_TARGET_OK);
        sent += 2u;
    }
    assert_int_equal(cmd(f, RIG_CMD_START, n), RIG_TARGET_OK);
    for (k = 0u; k < 20000u && rig_target_state(&f->t) == RIG_STATE_RUNNING; ++k) {
        uint32_t responded = 2u * count_id(f, RIG_CAN_RIG_RESPONSE_FRAME_ID);
        while ((sent < n) && (sent + 2u - responded <= RIG_TARGET_BUFFER_SAMPLES)) {
            assert_int_equal(drive(f, sine_q16(sent, 2), sine_q16(sent + 1u, 2)), RIG_TARGET_OK);
            sent += 2u;
        }
        f->now += 1000u;
        assert_int_equal(hb(f), RIG_TARGET_OK);
        rig_target_poll(&f->t, f->now);
        rig_target_tick(&f->t, f->now, 0u);
    }
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_DONE);
    assert_int_equal(f->t.cnt.buffer_overflows, 0u);
    assert_int_equal(f->t.cnt.underruns, 0u);
    assert_int_equal(f->t.tick, n);
}

static void start_running(fx_t *f, uint32_t preload_frames, uint32_t n)
{
    uint32_t k;
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    for (k = 0u; k < preload_frames; ++k) {
        assert_int_equal(drive(f, sine_q16(2u * k, 5), sine_q16(2u * k + 1u, 5)), RIG_TARGET_OK);
    }
    assert_int_equal(cmd(f, RIG_CMD_START, n), RIG_TARGET_OK);
}

/* Runs the safe ramp to its end and checks it: the reference never jumps,
 * its velocity and acceleration stay within the software limits. */
static void check_ramp(fx_t *f)
{
    int64_t vmax = f->t.ac.axis[0].limits.step_max_mm_q16 + 1;
    int64_t amax = f->t.ac.axis[0].limits.dstep_max_mm_q16 + 2;
    int32_t prev = f->t.ax[0].ref_q16;
    int64_t prev_step = (int64_t)f->t.ax[0].ref_q16 - f->t.ax[0].prev_ref_q16;
    uint32_t k;
    assert_true(f->t.ramping);
    for (k = 0u; k < 100000u && f->t.ramping; ++k) {
        int64_t step;
        f->now += 1000u;
        rig_target_tick(&f->t, f->now, 0u);
        step = (int64_t)f->t.ax[0].ref_q16 - prev;
        assert_true(step <= vmax && step >= -vmax);
        assert_true(step - prev_step <= amax && step - prev_step >= -amax);
        assert_true(f->t.out.axis[0].valve_cmd_q30 <= RIG_HARD_VALVE_CMD_Q30);
        assert_true(f->t.out.axis[0].valve_cmd_q30 >= -RIG_HARD_VALVE_CMD_Q30);
        prev_step = step;
        prev = f->t.ax[0].ref_q16;
    }
    assert_false(f->t.ramping);
    assert_false(rig_target_tick_due(&f->t));
    assert_int_equal((int64_t)f->t.ax[0].ref_q16 - f->t.ax[0].prev_ref_q16, 0);
}

static void test_underrun_ramps_to_fault(void **state)
{
    fx_t *f = *state;
    start_running(f, 100u, 10000u);
    run_ticks(f, 200u);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_RUNNING);
    f->now += 1000u;
    rig_target_tick(&f->t, f->now, 0u); /* buffer empty */
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(f->t.faults & RIG_FAULT_UNDERRUN);
    assert_int_equal(f->t.cnt.underruns, 1u);
    check_ramp(f);
    assert_int_equal(cmd(f, RIG_CMD_RESET, 0u), RIG_TARGET_OK);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_IDLE);
}

static void test_heartbeat_loss_ramps_to_fault(void **state)
{
    fx_t *f = *state;
    uint32_t k;
    start_running(f, 1000u, 10000u);
    for (k = 0u; k < 50u; ++k) {
        f->now += 1000u;
        if (k % 10u == 0u) {
            assert_int_equal(hb(f), RIG_TARGET_OK);
        }
        rig_target_poll(&f->t, f->now);
        rig_target_tick(&f->t, f->now, 0u);
    }
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_RUNNING);
    for (k = 0u; k < 150u && rig_target_state(&f->t) == RIG_STATE_RUNNING; ++k) {
        f->now += 1000u;
        rig_target_poll(&f->t, f->now);
        rig_target_tick(&f->t, f->now, 0u);
    }
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(f->t.faults & RIG_FAULT_HEARTBEAT);
    assert_true(k >= 85u && k <= 105u); /* 100 ms default timeout after the last heartbeat */
    assert_int_equal(cmd(f, RIG_CMD_RESET, 0u), RIG_TARGET_E_STATE); /* refused while ramping */
    check_ramp(f);
}

static void test_free_run_underrun_only_after_timeout(void **state)
{
    /* free-run: a host that sends nothing for RIG_TARGET_FREE_RUN_STALL_MS (or the
     * heartbeat timeout, if longer) while the buffer is empty is hung; a slower
     * wait is the host's pace, not an underrun */
    fx_t *f = *state;
    uint32_t waited_ms = 0u;
    f->t.cfg.free_run = true;
    start_running(f, 10u, 1000u);
    while (rig_target_tick_ready(&f->t)) {
        rig_target_tick(&f->t, f->now, 0u);
    }
    while (rig_target_state(&f->t) == RIG_STATE_RUNNING && waited_ms < 5000u) {
        f->now += 50000u; /* 50 ms steps, the heartbeat always in time */
        waited_ms += 50u;
        assert_int_equal(hb(f), RIG_TARGET_OK);
        rig_target_poll(&f->t, f->now);
    }
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(f->t.faults & RIG_FAULT_UNDERRUN);
    assert_true(waited_ms > RIG_TARGET_FREE_RUN_STALL_MS);
    assert_true(waited_ms <= RIG_TARGET_FREE_RUN_STALL_MS + 50u);
    check_ramp(f);
}

static void test_end_of_drive_is_not_underrun_in_free_run(void **state)
{
    fx_t *f = *state;
    f->t.cfg.free_run = true;
    start_running(f, 10u, 20u);
    while (rig_target_tick_ready(&f->t)) {
        rig_target_tick(&f->t, f->now, 0u);
    }
    f->now += 1000000u;
    rig_target_poll(&f->t, f->now);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_DONE);
    assert_int_equal(f->t.cnt.underruns, 0u);
}

static void test_shutdown_ramps(void **state)
{
    fx_t *f = *state;
    start_running(f, 500u, 10000u);
    run_ticks(f, 130u); /* mid-stroke, moving */
    rig_target_shutdown(&f->t, f->now);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(f->t.faults & RIG_FAULT_SHUTDOWN);
    check_ramp(f);
}

static void test_stop_ramps_to_done(void **state)
{
    fx_t *f = *state;
    start_running(f, 500u, 10000u);
    run_ticks(f, 130u);
    assert_int_equal(cmd(f, RIG_CMD_STOP, 0u), RIG_TARGET_OK);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_DONE);
    assert_int_equal(f->t.faults, 0u);
    check_ramp(f);
}

static void test_abort(void **state)
{
    fx_t *f = *state;
    start_running(f, 500u, 10000u);
    run_ticks(f, 50u);
    assert_int_equal(cmd(f, RIG_CMD_ABORT, 0u), RIG_TARGET_OK);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(f->t.faults & RIG_FAULT_ABORT);
    check_ramp(f);
}

static void test_stroke_limit_clamped(void **state)
{
    fx_t *f = *state;
    int32_t half = f->t.ac.axis[0].limits.half_stroke_mm_q16;
    uint32_t k;
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    /* ramp slowly (0.05 mm/tick) toward the end of the stroke and beyond */
    for (k = 0u; k < 1024u; ++k) {
        assert_int_equal(drive(f, half - MM(20) + (int32_t)(2u * k) * (MM(1) / 20),
                               half - MM(20) + (int32_t)(2u * k + 1u) * (MM(1) / 20)),
                         RIG_TARGET_OK);
    }
    f->t.ax[0].ref_q16 = half - MM(20); /* as if the drive had got there */
    f->t.ax[0].prev_ref_q16 = f->t.ax[0].ref_q16;
    assert_int_equal(cmd(f, RIG_CMD_START, 2048u), RIG_TARGET_OK);
    for (k = 0u; k < 2048u && rig_target_state(&f->t) == RIG_STATE_RUNNING; ++k) {
        f->now += 1000u;
        rig_target_tick(&f->t, f->now, 0u);
    }
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(f->t.faults & RIG_FAULT_STROKE_LIMIT);
    assert_int_equal(f->t.cnt.clamps, 1u);
    assert_true(f->t.ax[0].ref_q16 <= half);
    check_ramp(f);
    assert_true(f->t.ax[0].ref_q16 <= half);
}

static void test_velocity_limit_clamped(void **state)
{
    fx_t *f = *state;
    int32_t step_max = f->t.ac.axis[0].limits.step_max_mm_q16;
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    assert_int_equal(drive(f, 0, MM(50)), RIG_TARGET_OK); /* a 50 mm jump */
    assert_int_equal(drive(f, MM(50), MM(50)), RIG_TARGET_OK);
    assert_int_equal(cmd(f, RIG_CMD_START, 4u), RIG_TARGET_OK);
    f->now += 1000u;
    rig_target_tick(&f->t, f->now, 0u);
    f->now += 1000u;
    rig_target_tick(&f->t, f->now, 0u);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(f->t.faults & RIG_FAULT_VELOCITY_LIMIT);
    assert_int_equal(f->t.cnt.clamps, 1u);
    assert_true(f->t.ax[0].ref_q16 <= step_max);
    check_ramp(f);
}

static void test_drive_sequence_errors(void **state)
{
    fx_t *f = *state;
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    assert_int_equal(drive(f, 0, 0), RIG_TARGET_OK);
    f->seq += 1u; /* skip a SEQ, counter stays in order */
    assert_int_equal(drive(f, 0, 0), RIG_TARGET_E_SEQUENCE);
    assert_int_equal(f->t.cnt.seq_errors, 1u);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(f->t.faults & RIG_FAULT_DRIVE_SEQUENCE);

    assert_int_equal(cmd(f, RIG_CMD_RESET, 0u), RIG_TARGET_OK);
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    f->seq = 0u;
    assert_int_equal(drive(f, 0, 0), RIG_TARGET_OK);
    f->ctr[RIG_MSG_DRIVE] += 2u; /* counter gap: two frames lost */
    f->seq += 2u;
    assert_int_equal(drive(f, 0, 0), RIG_TARGET_E_SEQUENCE);
    assert_int_equal(f->t.cnt.lost_frames, 2u);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
}

/* Every malformed-frame class: counted, dropped, nothing moves. */
static void test_malformed_frames(void **state)
{
    fx_t *f = *state;
    uint8_t buf[8];
    int len;
    rig_proto_stream_t d = { 0u, 0u, { MM(10), MM(10) } };
    int32_t ref;
    uint32_t free_before;
    start_running(f, 200u, 10000u);
    run_ticks(f, 10u);
    ref = f->t.ax[0].ref_q16;
    free_before = rig_target_free(&f->t);

    /* bad CRC */
    d.counter = f->ctr[RIG_MSG_DRIVE];
    d.seq = f->seq;
    len = rig_proto_encode_drive(rig_proto_id(RIG_MSG_DRIVE, 1u), &d, buf);
    buf[0] ^= 0x01u;
    assert_int_equal(feed(f, RIG_MSG_DRIVE, buf, len), RIG_TARGET_E_CRC);
    buf[0] ^= 0x01u;
    buf[5] ^= 0x40u; /* a flipped payload bit */
    assert_int_equal(feed(f, RIG_MSG_DRIVE, buf, len), RIG_TARGET_E_CRC);
    assert_int_equal(f->t.cnt.crc_errors, 2u);
    /* a frame of node 2 sent with node 1's id: CRC over another id */
    len = rig_proto_encode_drive(rig_proto_id(RIG_MSG_DRIVE, 2u), &d, buf);
    assert_int_equal(feed(f, RIG_MSG_DRIVE, buf, len), RIG_TARGET_E_CRC);
    assert_int_equal(f->t.cnt.crc_errors, 3u);

    /* bad counter: a repeat of the last heartbeat counter */
    assert_int_equal(hb(f), RIG_TARGET_OK);
    f->ctr[RIG_MSG_HEARTBEAT]--;
    assert_int_equal(hb(f), RIG_TARGET_E_COUNTER);
    assert_int_equal(f->t.cnt.counter_errors, 1u);
    /* a repeated drive frame (duplicate) */
    f->ctr[RIG_MSG_DRIVE]--;
    f->seq--;
    assert_int_equal(drive(f, MM(10), MM(10)), RIG_TARGET_E_COUNTER);
    assert_int_equal(f->t.cnt.counter_errors, 2u);

    /* wrong DLC: a 7-byte drive frame and a 8-byte heartbeat */
    d.counter = f->ctr[RIG_MSG_DRIVE];
    d.seq = f->seq;
    len = rig_proto_encode_drive(rig_proto_id(RIG_MSG_DRIVE, 1u), &d, buf);
    assert_int_equal(feed(f, RIG_MSG_DRIVE, buf, 7), RIG_TARGET_E_DLC);
    assert_int_equal(feed(f, RIG_MSG_HEARTBEAT, buf, 8), RIG_TARGET_E_DLC);
    assert_int_equal(rig_target_on_frame(&f->t, rig_proto_id(RIG_MSG_DRIVE, 1u), buf, 0u, f->now),
                     RIG_TARGET_E_DLC);
    assert_int_equal(f->t.cnt.dlc_errors, 3u);

    /* unknown ids: unused base in the slot, a target->host id, another node */
    assert_int_equal(rig_target_on_frame(&f->t, 0x1E1u, buf, 8u, f->now), RIG_TARGET_E_UNKNOWN_ID);
    assert_int_equal(rig_target_on_frame(&f->t, RIG_CAN_RIG_STATUS_FRAME_ID, buf, 8u, f->now),
                     RIG_TARGET_E_UNKNOWN_ID);
    assert_int_equal(rig_target_on_frame(&f->t, 0x102u, buf, 8u, f->now), RIG_TARGET_E_UNKNOWN_ID);
    assert_int_equal(rig_target_on_frame(&f->t, 0x900u, buf, 8u, f->now), RIG_TARGET_E_UNKNOWN_ID);
    rig_target_on_foreign_frame(&f->t);
    assert_int_equal(f->t.cnt.unknown_ids, 5u);

    /* nothing moved, nothing changed state */
    assert_int_equal(f->t.ax[0].ref_q16, ref);
    assert_int_equal(rig_target_free(&f->t), free_before);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_RUNNING);
    assert_int_equal(f->t.faults, 0u);
}

static void test_arm_resyncs_counters(void **state)
{
    fx_t *f = *state;
    assert_int_equal(hb(f), RIG_TARGET_OK);
    assert_int_equal(hb(f), RIG_TARGET_OK);
    /* a new host process: its counters start anywhere */
    f->ctr[RIG_MSG_COMMAND] = 9u;
    f->ctr[RIG_MSG_HEARTBEAT] = 3u;
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    assert_int_equal(hb(f), RIG_TARGET_OK);
    assert_int_equal(cmd(f, RIG_CMD_DISARM, 0u), RIG_TARGET_OK);
    assert_int_equal(f->t.cnt.counter_errors, 0u);
    assert_int_equal(f->t.cnt.lost_frames, 0u);
    /* without ARM/RESET a stale counter is refused */
    f->ctr[RIG_MSG_COMMAND] = 10u; /* a repeat of the DISARM's counter */
    assert_int_equal(cmd(f, RIG_CMD_DISARM, 0u), RIG_TARGET_E_COUNTER);
}

static void test_parameters(void **state)
{
    fx_t *f = *state;
    struct rig_can_rig_param_ack_t a;
    a = param(f, RIG_PARAM_OP_READ, RIG_PARAM_KP, 0);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(ack_value_of(a), 2800000); /* 0.0028 /mm in nano units */
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_KP, 3000000);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(ack_value_of(a), 3000000);
    assert_int_equal(f->t.ac.axis[0].gains.kp_n, 3000000);

    a = param(f, RIG_PARAM_OP_READ, RIG_PARAM_HARD_STROKE, 0);
    assert_int_equal(ack_value_of(a), RIG_HARD_STROKE_MM * 1000);
    a = param(f, RIG_PARAM_OP_READ, RIG_PARAM_BUFFER_CAPACITY, 0);
    assert_int_equal(ack_value_of(a), RIG_TARGET_BUFFER_SAMPLES);

    /* software limits: lower is fine, above plant/hard is refused unchanged */
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_STROKE, 200000);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(ack_value_of(a), 200000);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_STROKE, (RIG_HARD_STROKE_MM + 1) * 1000);
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    assert_int_equal(ack_value_of(a), 200000);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_VELOCITY, 2147483647);
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_VELOCITY, -5);
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_HARD_STROKE, 2000000);
    assert_int_equal(a.result, RIG_PARAM_READ_ONLY);
    a = param(f, RIG_PARAM_OP_WRITE, 99u, 1);
    assert_int_equal(a.result, RIG_PARAM_UNKNOWN);
    a = param(f, 7u, RIG_PARAM_KP, 1);
    assert_int_equal(a.result, RIG_PARAM_BAD_OP);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_HEARTBEAT_TIMEOUT, 2000);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(f->t.ac.axis[0].heartbeat_timeout_ms, 2000u);

    /* rate: IDLE only, through the port's conversion */
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, 2000);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(f->t.ac.axis[0].rate_hz, 2000u);
    assert_int_equal(f->t.ac.axis[0].gains.kp_n, 3000000); /* run-time gains kept */
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, 100);
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);

    /* while running: BUSY */
    start_running(f, 10u, 1000u);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_KP, 1000000);
    assert_int_equal(a.result, RIG_PARAM_BUSY);
    assert_int_equal(f->t.ac.axis[0].gains.kp_n, 3000000);
    assert_true(f->t.cnt.param_rejects >= 8u);
}

/* Parameter writes are taken in IDLE and ARMED only; RUNNING, the ramp, DONE
 * and FAULT answer BUSY and change nothing. Reads always work. */
static void test_parameter_writes_only_idle_or_armed(void **state)
{
    fx_t *f = *state;
    struct rig_can_rig_param_ack_t a;
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_KP, 3000000); /* IDLE */
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_KP, 3100000); /* ARMED */
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(cmd(f, RIG_CMD_DISARM, 0u), RIG_TARGET_OK);

    /* DONE */
    start_running(f, 10u, 20u);
    run_ticks(f, 100u);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_DONE);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_KP, 1000000);
    assert_int_equal(a.result, RIG_PARAM_BUSY);
    assert_int_equal(a.kp, 3100000);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_HEARTBEAT_TIMEOUT, 500);
    assert_int_equal(a.result, RIG_PARAM_BUSY);
    assert_int_equal(f->t.ac.axis[0].heartbeat_timeout_ms, 100u);
    a = param(f, RIG_PARAM_OP_READ, RIG_PARAM_KP, 0);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(a.kp, 3100000);
    assert_int_equal(cmd(f, RIG_CMD_STOP, 0u), RIG_TARGET_OK);

    /* FAULT while ramping, then FAULT at rest */
    f->seq = 0u; /* a new play starts at drive SEQ 0 */
    start_running(f, 500u, 10000u);
    run_ticks(f, 100u);
    assert_int_equal(cmd(f, RIG_CMD_ABORT, 0u), RIG_TARGET_OK);
    assert_true(f->t.ramping);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_VALVE, 1);
    assert_int_equal(a.result, RIG_PARAM_BUSY);
    run_ticks(f, 100000u);
    assert_false(f->t.ramping);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_STROKE, 100000);
    assert_int_equal(a.result, RIG_PARAM_BUSY);
    assert_int_equal(a.limit_stroke, 250000);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_VALVE, 1);
    assert_int_equal(a.result, RIG_PARAM_BUSY);
    assert_false(f->t.ax[0].stream_valve);
    a = param(f, RIG_PARAM_OP_READ, RIG_PARAM_LIMIT_STROKE, 0);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(a.limit_stroke, 250000);

    /* RESET to IDLE: writes are taken again */
    assert_int_equal(cmd(f, RIG_CMD_RESET, 0u), RIG_TARGET_OK);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_VALVE, 1);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_true(f->t.ax[0].stream_valve);
}

/* Re-initialises the fixture's target with the plant-file text `plant`. */
static void reinit_with_plant(fx_t *f, const char *plant)
{
    static rig_params_t q; /* the fake port converts it again at a new rate */
    char err[RIG_PARAMS_ERR_LEN];
    rig_target_config_t cfg = { 1u, false };
    rig_port_t port = { &fake_vtable, &f->port };
    rig_params_defaults(&q);
    q.source = "test.ini";
    assert_int_equal(rig_params_parse(&q, plant, err, sizeof err), 0);
    assert_int_equal(rig_params_to_coeffs(&q, &f->coeffs, err, sizeof err), 0);
    f->port.plant = &q;
    assert_int_equal(fake_init_one(&f->t, &cfg, &f->coeffs, &port, f->now), RIG_TARGET_OK);
}

/* A parameter write may set a software limit to any value up to the one the
 * plant file configured (limits.*), never above it, even where the actuator
 * and the hard limits would allow more. */
static void test_limit_writes_never_above_the_plant_file(void **state)
{
    fx_t *f = *state;
    struct rig_can_rig_param_ack_t a;
    reinit_with_plant(f, "limits.stroke_mm = 100\nlimits.velocity_mm_s = 1000\n"
                         "limits.acceleration_mm_s2 = 1000000\n");
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_STROKE, 150000); /* < actuator 250 mm */
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    assert_int_equal(a.limit_stroke, 100000);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_VELOCITY, 1500000); /* < hard 10000 mm/s */
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    assert_int_equal(a.limit_velocity, 1000000);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_ACCELERATION, 2000000); /* < hard 1e8 */
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    assert_int_equal(a.limit_acceleration, 1000000);
    assert_int_equal(f->t.ac.axis[0].limits.stroke_mm_q16, MM(100));
    assert_int_equal(f->t.ac.axis[0].limits.velocity_mm_s_q16, MM(1000));
    assert_int_equal(f->t.ac.axis[0].limits.accel_mm_s2, 1000000);

    /* lower, then back up to the plant file's value: fine; one um above: refused */
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_STROKE, 50000);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(f->t.ac.axis[0].limits.half_stroke_mm_q16, MM(25));
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_STROKE, 100000);
    assert_int_equal(a.result, RIG_PARAM_OK);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_STROKE, 100001);
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    assert_int_equal(a.limit_stroke, 100000);

    /* the default plant: velocity 2 x 4500 mm/s, acceleration 1e7 mm/s^2 */
    reinit_with_plant(f, "");
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_VELOCITY, 9000001);
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    assert_int_equal(a.limit_velocity, 9000000);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_ACCELERATION, 10000001);
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    assert_int_equal(a.limit_acceleration, 10000000);
}

/* Every writable parameter of rig_proto_params.h at the edges of its range:
 * min and max are taken, min - 1 and max + 1 answer OUT_OF_RANGE and change
 * nothing (on a plant whose software limits are the hard limits, so that the
 * table's maxima are also the plant file's). */
static void test_parameter_ranges_at_the_edges(void **state)
{
    fx_t *f = *state;
    static const struct {
        uint8_t id;
        rig_proto_param_access_t access;
        int64_t min, max;
    } rows[] = {
#define ROW(NAME, field, id, access, scope, min, max) \
    { (id), RIG_PARAM_ACCESS_##access, (min), (max) },
        RIG_PROTO_PARAM_LIST(ROW)
#undef ROW
    };
    size_t k;
    unsigned writable = 0u;
    for (k = 0u; k < sizeof rows / sizeof rows[0]; ++k) {
        struct rig_can_rig_param_ack_t a;
        int32_t before;
        if (rows[k].access == RIG_PARAM_ACCESS_RO) {
            a = param(f, RIG_PARAM_OP_WRITE, rows[k].id, (int32_t)rows[k].min);
            assert_int_equal(a.result, RIG_PARAM_READ_ONLY);
            continue;
        }
        if ((rows[k].id == RIG_PARAM_LIMIT_WARP) || (rows[k].id == RIG_PARAM_STREAM_ACCEL)) {
            continue; /* two axes or more (test_protocol_3_on_one_axis) */
        }
        ++writable;
        reinit_with_plant(f, "actuator.stroke_mm = 1000\nlimits.velocity_mm_s = 10000\n"
                             "limits.acceleration_mm_s2 = 100000000\nload_cell.capacity_kn = 25\n");
        before = ack_value_of(param(f, RIG_PARAM_OP_READ, rows[k].id, 0));
        a = param(f, RIG_PARAM_OP_WRITE, rows[k].id, (int32_t)(rows[k].min - 1));
        assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
        assert_int_equal(ack_value_of(a), before);
        a = param(f, RIG_PARAM_OP_WRITE, rows[k].id, (int32_t)(rows[k].max + 1));
        assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
        assert_int_equal(ack_value_of(a), before);
        a = param(f, RIG_PARAM_OP_WRITE, rows[k].id, (int32_t)rows[k].min);
        assert_int_equal(a.result, RIG_PARAM_OK);
        assert_int_equal(ack_value_of(a), rows[k].min);
        a = param(f, RIG_PARAM_OP_WRITE, rows[k].id, (int32_t)rows[k].max);
        assert_int_equal(a.result, RIG_PARAM_OK);
        assert_int_equal(ack_value_of(a), rows[k].max);
    }
    assert_int_equal(writable, 11u);
}

/* On a bus of known bit rate (target.bus_bitrate) a rate or stream whose
 * worst-case load is above 60 % of it is refused and changes nothing
 * (rig_busload.h): at 500 kbit/s, 1 axis carries 2074 Hz with no extra
 * stream (2000 Hz: 289,950 bit/s, 58.0 %; 2100 Hz: 60.7 %), and the valve
 * stream adds 67,500 bit/s at 1 kHz. */
static void test_rate_and_streams_within_the_bus(void **state)
{
    fx_t *f = *state;
    struct rig_can_rig_param_ack_t a;
    reinit_with_plant(f, "target.bus_bitrate = 500000\nvalve.rated_flow_l_min = 63\n"
                         "actuator.bore_mm = 40\nactuator.rod_mm = 32\n"
                         "load_cell.capacity_kn = 25\n");
    assert_int_equal(f->t.ac.axis[0].bus_bitrate, 500000u);
    const uint32_t rejects = f->t.cnt.param_rejects;
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, 2100);
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    assert_int_equal(f->t.ac.axis[0].rate_hz, 1000u);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, 2000);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(f->t.ac.axis[0].bus_bitrate, 500000u); /* the port's conversion keeps it */
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_VALVE, 1); /* 85.0 % */
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    assert_false(f->t.ax[0].stream_valve);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, 1000);
    assert_int_equal(a.result, RIG_PARAM_OK);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_VALVE, 1); /* 44.5 % */
    assert_int_equal(a.result, RIG_PARAM_OK);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_FORCE, 1); /* 58.0 % */
    assert_int_equal(a.result, RIG_PARAM_OK);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, 1100); /* with both: 63.4 % */
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    assert_int_equal(f->t.ac.axis[0].rate_hz, 1000u);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_VALVE, 0); /* off is always taken */
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(f->t.cnt.param_rejects, rejects + 3u);
    /* without a bit rate nothing is checked, as before */
    reinit_with_plant(f, "rate_hz = 5000\n");
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_VALVE, 1);
    assert_int_equal(a.result, RIG_PARAM_OK);
    /* and a target given coefficients the bus cannot carry does not start */
    rig_coeffs_t c = f->coeffs;
    c.bus_bitrate = 500000u;
    rig_target_config_t cfg = { 1u, false };
    rig_port_t port = { &fake_vtable, &f->port };
    assert_int_equal(fake_init_one(&f->t, &cfg, &c, &port, f->now), RIG_TARGET_E_ARG);
}

/* STREAM_FORCE: refused without a load cell; with one, every response frame
 * is followed by a RIG_FORCE frame of the same SEQ carrying the load cell's
 * reading of the same two ticks in the DBC's 4 N steps. */
static void test_force_stream(void **state)
{
    fx_t *f = *state;
    struct rig_can_rig_param_ack_t a;
    uint32_t k, n = 600u, frames = 0u, nonzero = 0u;
    int32_t force[2] = { 0, 0 };
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_FORCE, 1);
    assert_int_equal(a.result, RIG_PARAM_UNSUPPORTED);
    assert_int_equal(a.stream_force, 0);
    assert_false(f->t.stream_force);
    reinit_with_plant(f, "valve.rated_flow_l_min = 63\nactuator.bore_mm = 40\n"
                         "actuator.rod_mm = 32\nspecimen.spring_n_mm = 200\n"
                         "load_cell.capacity_kn = 25\nload_cell.resolution_n = 0\n");
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_FORCE, 1);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(a.stream_force, 1);
    f->seq = 0u;
    f->port.n = 0u;
    start_running(f, 300u, n);
    for (k = 0u; k < n && rig_target_tick_due(&f->t); ++k) {
        const fake_frame_t *fr;
        uint32_t before = f->port.n;
        f->now += 1000u;
        rig_target_tick(&f->t, f->now, false);
        force[k % 2u] = f->t.out.axis[0].force_n_q8;
        if (f->port.n == before) {
            continue;
        }
        /* a pair went out: RIG_RESPONSE, then RIG_FORCE of the same SEQ;
         * after the last, the RIG_STATUS of the change to DONE */
        if (f->t.state == RIG_STATE_DONE) {
            assert_int_equal(f->port.n, before + 3u);
            assert_int_equal(f->port.frames[(before + 2u) % FAKE_MAX_FRAMES].id,
                             RIG_CAN_RIG_STATUS_FRAME_ID);
        } else {
            assert_int_equal(f->port.n, before + 2u);
        }
        fr = &f->port.frames[(before + 1u) % FAKE_MAX_FRAMES];
        assert_int_equal(fr->id, RIG_CAN_RIG_FORCE_FRAME_ID);
        assert_int_equal(fr->len, RIG_CAN_RIG_FORCE_LENGTH);
        assert_int_equal(rig_crc8_frame(fr->id, fr->data, fr->len), fr->data[0]);
        {
            struct rig_can_rig_force_t m;
            struct rig_can_rig_response_t r;
            const fake_frame_t *fr0 = &f->port.frames[before % FAKE_MAX_FRAMES];
            assert_int_equal(rig_can_rig_force_unpack(&m, fr->data, fr->len), 0);
            assert_int_equal(rig_can_rig_response_unpack(&r, fr0->data, fr0->len), 0);
            assert_int_equal(m.seq, r.seq);
            assert_int_equal(m.seq, frames);
            assert_int_equal(m.force0, rig_rshift_round(force[0], 10u));
            assert_int_equal(m.force1, rig_rshift_round(force[1], 10u));
            nonzero += (m.force0 != 0) ? 1u : 0u;
        }
        ++frames;
        assert_int_equal(hb(f), RIG_TARGET_OK);
    }
    assert_true(frames >= 100u);
    assert_true(nonzero > frames / 2u); /* the spring force of a 5 mm sine */
}

static void test_status_period_and_content(void **state)
{
    fx_t *f = *state;
    uint32_t k;
    struct rig_can_rig_status_t st;
    const fake_frame_t *fr = NULL;
    for (k = 0u; k < 1000u; ++k) { /* one second of 1 ms polls */
        f->now += 1000u;
        rig_target_poll(&f->t, f->now);
    }
    assert_true(count_id(f, RIG_CAN_RIG_STATUS_FRAME_ID) >= 19u);
    assert_true(count_id(f, RIG_CAN_RIG_COUNTERS_FRAME_ID) >= RIG_PROTO_COUNTER_PAGES * 19u);
    for (k = 0u; k < f->port.n; ++k) {
        if (f->port.frames[k].id == RIG_CAN_RIG_STATUS_FRAME_ID) {
            fr = &f->port.frames[k];
        }
    }
    assert_non_null(fr);
    assert_int_equal(rig_crc8_frame(fr->id, fr->data, fr->len), fr->data[0]);
    assert_int_equal(rig_can_rig_status_unpack(&st, fr->data, fr->len), 0);
    assert_int_equal(st.state, RIG_STATE_IDLE);
    assert_int_equal(st.free_samples, RIG_TARGET_BUFFER_SAMPLES);
}

/* The last frame sent must be a RIG_STATUS (its CRC right) showing `state`
 * and `ramping`, and it must come without counter pages. */
static void assert_status_now(const fx_t *f, uint32_t before, uint8_t state, uint8_t ramping)
{
    const fake_frame_t *fr;
    struct rig_can_rig_status_t st;
    assert_true(f->port.n > before);
    fr = &f->port.frames[(f->port.n - 1u) % FAKE_MAX_FRAMES];
    assert_int_equal(fr->id, RIG_CAN_RIG_STATUS_FRAME_ID);
    assert_int_equal(rig_crc8_frame(fr->id, fr->data, fr->len), fr->data[0]);
    assert_int_equal(rig_can_rig_status_unpack(&st, fr->data, fr->len), 0);
    assert_int_equal(st.state, state);
    assert_int_equal(st.ramping, ramping);
}

/* A RIG_STATUS goes out at once on every change of STATE (ARM, START, the
 * drive's end, STOP; a fault) and at the end of the safe ramp, without waiting
 * for the 50 ms period and without its counter pages; a command that changes
 * nothing sends none, and the period goes on as before. */
static void test_status_at_once_on_each_change(void **state)
{
    fx_t *f = *state;
    uint32_t before, k, t0;
    f->now += 1000u;
    t0 = f->now;
    rig_target_poll(&f->t, f->now); /* the first periodic status and pages */
    f->now += 10000u;
    before = f->port.n;
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    assert_int_equal(f->port.n, before + 1u);
    assert_status_now(f, before, RIG_STATE_ARMED, 0u);
    /* the period is where it was: the next periodic status is due 50 ms
     * after the first, not after the ARMED one */
    f->now = t0 + RIG_TARGET_STATUS_PERIOD_US - 1u;
    rig_target_poll(&f->t, f->now);
    assert_int_equal(f->port.n, before + 1u);
    f->now += 1u;
    rig_target_poll(&f->t, f->now);
    assert_int_equal(f->port.n, before + 2u + RIG_PROTO_COUNTER_PAGES);
    before = f->port.n;
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK); /* ARMED again: no change */
    assert_int_equal(f->port.n, before);
    for (k = 0u; k < 10u; ++k) {
        assert_int_equal(drive(f, sine_q16(2u * k, 1), sine_q16(2u * k + 1u, 1)), RIG_TARGET_OK);
    }
    before = f->port.n;
    assert_int_equal(cmd(f, RIG_CMD_START, 20u), RIG_TARGET_OK);
    assert_int_equal(f->port.n, before + 1u);
    assert_status_now(f, before, RIG_STATE_RUNNING, 0u);
    for (k = 0u; k < 20u; ++k) {
        before = f->port.n;
        rig_target_tick(&f->t, f->now, 0u); /* no poll: no periodic status */
    }
    assert_status_now(f, before, RIG_STATE_DONE, 0u);
    assert_int_equal(f->port.frames[(f->port.n - 2u) % FAKE_MAX_FRAMES].id,
                     RIG_CAN_RIG_RESPONSE_FRAME_ID); /* after the last response */
    before = f->port.n;
    assert_int_equal(cmd(f, RIG_CMD_STOP, 0u), RIG_TARGET_OK);
    assert_status_now(f, before, RIG_STATE_IDLE, 0u);
    /* a fault, then the ramp's end */
    f->seq = 0u;
    start_running(f, 100u, 10000u);
    run_ticks(f, 150u);
    before = f->port.n;
    assert_int_equal(cmd(f, RIG_CMD_ABORT, 0u), RIG_TARGET_OK);
    assert_status_now(f, before, RIG_STATE_FAULT, 1u);
    for (k = 0u; k < 100000u && f->t.ramping; ++k) {
        before = f->port.n;
        rig_target_tick(&f->t, f->now, 0u);
    }
    assert_false(f->t.ramping);
    assert_status_now(f, before, RIG_STATE_FAULT, 0u);
}

/* The last RIG_COUNTERS frame of page `page` (NULL when none was sent). */
static const fake_frame_t *last_counters_page(const fx_t *f, uint8_t page)
{
    uint32_t k;
    const fake_frame_t *found = NULL;
    for (k = 0u; k < f->port.n && k < FAKE_MAX_FRAMES; ++k) {
        const fake_frame_t *fr = &f->port.frames[k];
        struct rig_can_rig_counters_t c;
        if ((fr->id == RIG_CAN_RIG_COUNTERS_FRAME_ID) &&
            (rig_can_rig_counters_unpack(&c, fr->data, fr->len) == 0) && (c.page == page)) {
            found = fr;
        }
    }
    return found;
}

static void test_lateness_worst_and_late_ticks(void **state)
{
    /* the port passes each tick's lateness: the worst is kept (a maximum, never
     * lowered), a tick more than one period (1000 us at 1 kHz) late is a late tick,
     * and page 4 of RIG_COUNTERS carries the worst */
    fx_t *f = *state;
    static const uint32_t late_us[] = { 0u, 120u, 999u, 1000u, 1001u, 40u, 70000u, 3u, 2500u };
    struct rig_can_rig_counters_t c;
    const fake_frame_t *fr;
    uint32_t k;
    start_running(f, 100u, 200u);
    for (k = 0u; k < sizeof late_us / sizeof late_us[0]; ++k) {
        f->now += 1000u;
        rig_target_tick(&f->t, f->now, late_us[k]);
    }
    assert_int_equal(f->t.cnt.worst_lateness_us, 70000u);
    assert_int_equal(f->t.cnt.late_ticks, 3u); /* 1001, 70000, 2500 */
    f->port.n = 0u;
    rig_target_status_now(&f->t, f->now);
    fr = last_counters_page(f, 4u);
    assert_non_null(fr);
    assert_int_equal(rig_crc8_frame(fr->id, fr->data, fr->len), fr->data[0]);
    assert_int_equal(rig_can_rig_counters_unpack(&c, fr->data, fr->len), 0);
    assert_int_equal(c.worst_lateness_us, 70000u); /* 32 bits: not mod 2^16 */
    fr = last_counters_page(f, 2u);
    assert_non_null(fr);
    assert_int_equal(rig_can_rig_counters_unpack(&c, fr->data, fr->len), 0);
    assert_int_equal(c.late_ticks, 3u);
    assert_int_equal(count_id(f, RIG_CAN_RIG_COUNTERS_FRAME_ID), RIG_PROTO_COUNTER_PAGES);
}

/* Protocol 3 on this single-axis target: AXES reads 1; a per-axis parameter
 * of an axis it does not have, and a shared one with AXIS != 0, answer
 * BAD_AXIS with the value 0 and change nothing; the warp limit and the
 * remote sensors need more axes (UNSUPPORTED, but STREAM_ACCEL = 0); the
 * status says no fault axis and the counters have no page 5. */
static void test_protocol_3_on_one_axis(void **state)
{
    fx_t *f = *state;
    struct rig_can_rig_param_ack_t a;
    struct rig_can_rig_status_t st;
    const int64_t kp = f->t.ac.axis[0].gains.kp_n;
    uint32_t k;
    a = param(f, RIG_PARAM_OP_READ, RIG_PARAM_AXES, 0);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(ack_value_of(a), 1);
    a = param(f, RIG_PARAM_OP_READ, RIG_PARAM_PROTOCOL_VERSION, 0);
    assert_int_equal(ack_value_of(a), 3);
    for (k = 1u; k < 16u; ++k) {
        const uint32_t rejects = f->t.cnt.param_rejects;
        a = param_axis(f, RIG_PARAM_OP_WRITE, RIG_PARAM_KP, (uint8_t)k, 1000000);
        assert_int_equal(a.result, RIG_PARAM_BAD_AXIS);
        assert_int_equal(ack_value_of(a), 0);
        a = param_axis(f, RIG_PARAM_OP_READ, RIG_PARAM_KP, (uint8_t)k, 0);
        assert_int_equal(a.result, RIG_PARAM_BAD_AXIS);
        a = param_axis(f, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, (uint8_t)k, 500);
        assert_int_equal(a.result, RIG_PARAM_BAD_AXIS);
        assert_int_equal(f->t.cnt.param_rejects, rejects + 3u);
    }
    assert_int_equal(f->t.ac.axis[0].gains.kp_n, kp);
    assert_int_equal(f->t.ac.axis[0].rate_hz, 1000u);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_KP, 1000000); /* axis 1 is AXIS 0 */
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(f->t.ac.axis[0].gains.kp_n, 1000000);
    for (k = 0u; k <= 1000000u; k += 250000u) {
        a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_WARP, (int32_t)k);
        assert_int_equal(a.result, RIG_PARAM_UNSUPPORTED);
        assert_int_equal(ack_value_of(a), 0);
    }
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_ACCEL, 1);
    assert_int_equal(a.result, RIG_PARAM_UNSUPPORTED);
    assert_int_equal(ack_value_of(a), 0);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_ACCEL, 0);
    assert_int_equal(a.result, RIG_PARAM_OK);
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_ACCEL, 2);
    assert_int_equal(a.result, RIG_PARAM_OUT_OF_RANGE);
    f->port.n = 0u;
    rig_target_status_now(&f->t, f->now);
    assert_int_equal(count_id(f, RIG_CAN_RIG_COUNTERS_FRAME_ID), RIG_PROTO_COUNTER_PAGES);
    assert_null(last_counters_page(f, RIG_PROTO_COUNTER_PAGE_EXT));
    assert_int_equal(f->port.frames[0].id, RIG_CAN_RIG_STATUS_FRAME_ID);
    assert_int_equal(rig_can_rig_status_unpack(&st, f->port.frames[0].data, f->port.frames[0].len),
                     0);
    assert_int_equal(st.fault_axis, 0u);
}

/* The per-axis ids (protocol 3): axis a's streams at axis 1's id + 0x100 (a - 1),
 * combined with the node as every id; a target of N axes takes the streams of
 * its N axes and nothing of the others; RIG_FORCE and the rest are axis 1's. */
static void test_axis_ids(void **state)
{
    uint8_t axis = 9u, a, n;
    (void)state;
    assert_int_equal(rig_proto_id_axis(RIG_MSG_DRIVE, 1u, 1u), RIG_CAN_RIG_DRIVE_2_FRAME_ID);
    assert_int_equal(rig_proto_id_axis(RIG_MSG_RESPONSE, 2u, 1u), RIG_CAN_RIG_RESPONSE_3_FRAME_ID);
    assert_int_equal(rig_proto_id_axis(RIG_MSG_VALVE, 3u, 1u), RIG_CAN_RIG_VALVE_4_FRAME_ID);
    assert_int_equal(rig_proto_id_axis(RIG_MSG_ACCEL, 0u, 1u), RIG_CAN_RIG_ACCEL_FRAME_ID);
    assert_int_equal(rig_proto_id_axis(RIG_MSG_ACCEL, 3u, 5u), RIG_CAN_RIG_ACCEL_4_FRAME_ID + 4u);
    assert_int_equal(rig_proto_id_axis(RIG_MSG_DRIVE, 4u, 1u), 0u);
    assert_int_equal(rig_proto_id_axis(RIG_MSG_FORCE, 1u, 1u), 0u);
    assert_int_equal(rig_proto_id_axis(RIG_MSG_COMMAND, 1u, 1u), 0u);
    assert_int_equal(rig_proto_id_axis(RIG_MSG_STATUS, 0u, 3u), RIG_CAN_RIG_STATUS_FRAME_ID + 2u);
    for (n = 1u; n <= RIG_PROTO_AXES_MAX; ++n) {
        for (a = 0u; a < RIG_PROTO_AXES_MAX; ++a) {
            const rig_msg_t want = (a < n) ? RIG_MSG_DRIVE : RIG_MSG_UNKNOWN;
            assert_int_equal(
                rig_proto_classify_axis(rig_proto_id_axis(RIG_MSG_DRIVE, a, 7u), 7u, n, &axis),
                want);
            assert_int_equal(axis, (a < n) ? a : 0u);
            assert_int_equal(
                rig_proto_classify_axis(rig_proto_id_axis(RIG_MSG_DRIVE, a, 7u), 8u, n, &axis),
                RIG_MSG_UNKNOWN);
        }
        /* axis 2's force slot and an axis-5 drive are no one's */
        assert_int_equal(rig_proto_classify_axis(RIG_CAN_RIG_FORCE_FRAME_ID + 0x100u, 1u, n, &axis),
                         RIG_MSG_UNKNOWN);
        assert_int_equal(rig_proto_classify_axis(RIG_CAN_RIG_DRIVE_FRAME_ID + 0x400u, 1u, n, &axis),
                         RIG_MSG_UNKNOWN);
        assert_int_equal(rig_proto_classify_axis(RIG_CAN_RIG_COMMAND_FRAME_ID, 1u, n, &axis),
                         RIG_MSG_COMMAND);
        assert_int_equal(axis, 0u);
    }
    /* every axis's stream frame: axis 1's packer with the axis's id in the CRC */
    {
        uint8_t buf[8];
        rig_proto_stream_t in = { 5u, 0xABCDEu, { MM(12), -MM(3) } }, out;
        const uint32_t id = rig_proto_id_axis(RIG_MSG_ACCEL, 2u, 1u);
        assert_int_equal(rig_proto_encode_accel(id, &in, buf), 8);
        assert_true(rig_proto_crc_ok(id, buf, 8u));
        assert_false(rig_proto_crc_ok(RIG_CAN_RIG_ACCEL_FRAME_ID, buf, 8u));
        assert_int_equal(rig_proto_decode_accel(buf, 8u, &out), 0);
        assert_int_equal(out.counter, 5u);
        assert_int_equal(out.seq, 0xABCDEu);
        assert_int_equal(out.sample[0], MM(12));
        assert_int_equal(out.sample[1], -MM(3));
        assert_int_equal(
            rig_proto_encode_response(rig_proto_id_axis(RIG_MSG_RESPONSE, 3u, 1u), &in, buf), 8);
        assert_int_equal(rig_proto_decode_response(buf, 8u, &out), 0);
        assert_int_equal(out.sample[1], -MM(3));
        assert_int_equal(rig_proto_decode_accel(buf, 7u, &out), -1);
    }
    /* one axis: axis 2's drive is an unknown id, as in protocol 2 */
    assert_int_equal(rig_proto_classify(RIG_CAN_RIG_DRIVE_2_FRAME_ID, 1u), RIG_MSG_UNKNOWN);
    assert_int_equal(rig_proto_classify(RIG_CAN_RIG_ACCEL_FRAME_ID, 1u), RIG_MSG_ACCEL);
}

static void test_proto_scaling_edges(void **state)
{
    (void)state;
    assert_int_equal(rig_proto_mm_to_wire(MM(1)), 100);
    assert_int_equal(rig_proto_mm_to_wire(-MM(1)), -100);
    assert_int_equal(rig_proto_mm_to_wire(INT32_MAX), INT16_MAX);
    assert_int_equal(rig_proto_mm_to_wire(INT32_MIN), INT16_MIN);
    assert_int_equal(rig_proto_mm_from_wire(100), MM(1));
    assert_int_equal(rig_proto_mm_from_wire(-32768), -21474836);
    assert_int_equal(rig_proto_valve_to_wire(RIG_Q30_ONE), INT16_MAX);
    assert_int_equal(rig_proto_valve_to_wire(-RIG_Q30_ONE), INT16_MIN);
    assert_int_equal(rig_proto_force_to_wire(4 * 256), 1); /* 4 N */
    assert_int_equal(rig_proto_force_to_wire(2 * 256), 1); /* 2 N: ties away from zero */
    assert_int_equal(rig_proto_force_to_wire(-2 * 256), -1);
    assert_int_equal(rig_proto_force_to_wire(INT32_MAX), INT16_MAX);
    assert_int_equal(rig_proto_force_to_wire(INT32_MIN), INT16_MIN);
    assert_int_equal(rig_proto_force_from_wire(-32768), -32768 * 1024);
    {
        int32_t r;
        for (r = -32768; r <= 32767; ++r) { /* wire -> Q16 -> wire is exact */
            assert_int_equal(rig_proto_mm_to_wire(rig_proto_mm_from_wire((int16_t)r)), r);
            assert_int_equal(rig_proto_accel_to_wire(rig_proto_accel_from_wire((int16_t)r)), r);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_play_to_done_and_stop, setup),
        cmocka_unit_test_setup(test_illegal_commands_ignored, setup),
        cmocka_unit_test_setup(test_drive_in_idle_ignored, setup),
        cmocka_unit_test_setup(test_buffer_capacity_and_overflow, setup),
        cmocka_unit_test_setup(test_flow_control_stream, setup),
        cmocka_unit_test_setup(test_underrun_ramps_to_fault, setup),
        cmocka_unit_test_setup(test_heartbeat_loss_ramps_to_fault, setup),
        cmocka_unit_test_setup(test_free_run_underrun_only_after_timeout, setup),
        cmocka_unit_test_setup(test_end_of_drive_is_not_underrun_in_free_run, setup),
        cmocka_unit_test_setup(test_shutdown_ramps, setup),
        cmocka_unit_test_setup(test_stop_ramps_to_done, setup),
        cmocka_unit_test_setup(test_abort, setup),
        cmocka_unit_test_setup(test_stroke_limit_clamped, setup),
        cmocka_unit_test_setup(test_velocity_limit_clamped, setup),
        cmocka_unit_test_setup(test_drive_sequence_errors, setup),
        cmocka_unit_test_setup(test_malformed_frames, setup),
        cmocka_unit_test_setup(test_arm_resyncs_counters, setup),
        cmocka_unit_test_setup(test_parameters, setup),
        cmocka_unit_test_setup(test_parameter_ranges_at_the_edges, setup),
        cmocka_unit_test_setup(test_rate_and_streams_within_the_bus, setup),
        cmocka_unit_test_setup(test_force_stream, setup),
        cmocka_unit_test_setup(test_parameter_writes_only_idle_or_armed, setup),
        cmocka_unit_test_setup(test_limit_writes_never_above_the_plant_file, setup),
        cmocka_unit_test_setup(test_status_period_and_content, setup),
        cmocka_unit_test_setup(test_status_at_once_on_each_change, setup),
        cmocka_unit_test_setup(test_lateness_worst_and_late_ticks, setup),
        cmocka_unit_test_setup(test_protocol_3_on_one_axis, setup),
        cmocka_unit_test_setup(test_axis_ids, setup),
        cmocka_unit_test_setup(test_proto_scaling_edges, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
