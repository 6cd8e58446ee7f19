/* The target of N coupled axes (issue 18, protocol 3) with the fake port, on
 * the shipped plants hil/plants/four-poster.ini and two-poster.ini: every
 * axis's streams and parameters, the samples against the N-axis model run
 * directly, a fault on one axis ramping every axis to a hold in the same
 * tick, the warp limit, an axis that lags, other axes' ids, the bus load. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <cmocka.h>

#include "fake_port.h"
#include "rig_can.h"
#include "rig_crc8.h"
#include "rig_fixed.h"
#include "rig_warp.h"

#define MM(x) ((int32_t)((x)*65536))
#define N_MAX RIG_MAX_AXES

typedef struct fx {
    rig_target_t t;
    fake_port_t port;
    rig_params_t params;
    rig_axes_coeffs_t ac;
    uint8_t ctr[RIG_MSG_N_RX];
    uint8_t drive_ctr[N_MAX];
    uint32_t seq[N_MAX];
    uint32_t now;
} fx_t;

static fx_t g_fx;

static void open_plant(fx_t *f, const char *plant, const char *extra)
{
    char path[512], err[RIG_PARAMS_ERR_LEN];
    rig_target_config_t cfg = { 1u, false };
    rig_port_t port = { &fake_vtable, &f->port };
    memset(f, 0, sizeof *f);
    (void)snprintf(path, sizeof path, "%s/%s", ILCRIG_SOURCE_DIR, plant);
    assert_int_equal(rig_params_load(&f->params, path, err, sizeof err), 0);
    if (extra != NULL) {
        assert_int_equal(rig_params_parse(&f->params, extra, err, sizeof err), 0);
    }
    assert_int_equal(rig_params_to_target(&f->params, &f->ac, err, sizeof err), 0);
    f->port.set_rate_ok = 1;
    f->port.plant = &f->params;
    f->now = 1000u;
    assert_int_equal(rig_target_init(&f->t, &cfg, &f->ac, &port, f->now), RIG_TARGET_OK);
}

static int setup4(void **state)
{
    open_plant(&g_fx, "hil/plants/four-poster.ini", NULL);
    *state = &g_fx;
    return 0;
}

static rig_target_result_t feed_id(fx_t *f, uint32_t id, const uint8_t *buf, int len)
{
    assert_true(len > 0);
    return rig_target_on_frame(&f->t, id, buf, (uint8_t)len, f->now);
}

static rig_target_result_t cmd(fx_t *f, uint8_t code, uint32_t n)
{
    uint8_t buf[8];
    rig_proto_command_t c = { 0u, code, n };
    const uint32_t id = rig_proto_id(RIG_MSG_COMMAND, 1u);
    c.counter = f->ctr[RIG_MSG_COMMAND]++;
    return feed_id(f, id, buf, rig_proto_encode_command(id, &c, buf));
}

static rig_target_result_t hb(fx_t *f)
{
    uint8_t buf[8];
    const uint32_t id = rig_proto_id(RIG_MSG_HEARTBEAT, 1u);
    return feed_id(f, id, buf, rig_proto_encode_heartbeat(id, f->ctr[RIG_MSG_HEARTBEAT]++, buf));
}

/* One drive frame of 0-based axis a (its own counter and SEQ). */
static rig_target_result_t drive(fx_t *f, unsigned a, int32_t s0, int32_t s1)
{
    uint8_t buf[8];
    rig_proto_stream_t d;
    const uint32_t id = rig_proto_id_axis(RIG_MSG_DRIVE, (uint8_t)a, 1u);
    d.counter = f->drive_ctr[a]++;
    d.seq = f->seq[a]++;
    d.sample[0] = s0;
    d.sample[1] = s1;
    return feed_id(f, id, buf, rig_proto_encode_drive(id, &d, buf));
}

static struct rig_can_rig_param_ack_t param(fx_t *f, uint8_t op, uint8_t pid, uint8_t axis,
                                            int32_t v)
{
    uint8_t buf[8];
    rig_proto_param_t p = { 0u, op, pid, axis, v, 0u };
    struct rig_can_rig_param_ack_t a;
    const uint32_t id = rig_proto_id(RIG_MSG_PARAM_REQUEST, 1u);
    const uint32_t before = f->port.n;
    const fake_frame_t *fr;
    p.counter = f->ctr[RIG_MSG_PARAM_REQUEST]++;
    assert_int_equal(feed_id(f, id, buf, rig_proto_encode_param(id, false, &p, buf)),
                     RIG_TARGET_OK);
    assert_int_equal(f->port.n, before + 1u);
    fr = &f->port.frames[before % FAKE_MAX_FRAMES];
    assert_int_equal(fr->id, RIG_CAN_RIG_PARAM_ACK_FRAME_ID);
    assert_int_equal(rig_can_rig_param_ack_unpack(&a, fr->data, fr->len), 0);
    assert_int_equal(a.axis, axis);
    return a;
}

/* Drive sample k of axis a, mm Q16.16: a slow sine of a few mm, a phase per
 * axis, within every limit and the warp. */
static int32_t sample_q16(unsigned a, uint32_t k)
{
    /* integer parabola approximation of a sine, period 400 samples, 3 mm */
    const int64_t ph = (int64_t)((k + 37u * a) % 400u);
    const int64_t x = (ph < 200) ? ph : (400 - ph);
    const int64_t y = (4 * x * (200 - x)) * 65536 / (200 * 200);
    return (int32_t)(((ph < 200) ? y : -y) * 3);
}

/* ARM, preload `pre` samples on every axis (sample(a, k)), START a drive of n. */
static void start_play_of(fx_t *f, uint32_t pre, uint32_t n, int32_t (*sample)(unsigned, uint32_t))
{
    uint32_t k;
    unsigned a;
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    for (a = 0u; a < N_MAX; ++a) {
        f->seq[a] = 0u;
    }
    for (k = 0u; k < pre; k += 2u) {
        for (a = 0u; a < rig_target_axes(&f->t); ++a) {
            assert_int_equal(drive(f, a, sample(a, k), sample(a, k + 1u)), RIG_TARGET_OK);
        }
    }
    assert_int_equal(cmd(f, RIG_CMD_START, n), RIG_TARGET_OK);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_RUNNING);
}

/* ARM, preload the whole drive of n samples, START. */
static void start_play(fx_t *f, uint32_t n, int32_t (*sample)(unsigned, uint32_t))
{
    start_play_of(f, n, n, sample);
}

static void tick(fx_t *f)
{
    f->now += 1000u;
    (void)hb(f);
    rig_target_tick(&f->t, f->now, 0u);
}

/* The k-th frame (0-based) of id among those sent, or NULL. */
static const fake_frame_t *nth_frame(const fx_t *f, uint32_t id, uint32_t k)
{
    uint32_t i, seen = 0u;
    for (i = 0u; i < f->port.n && i < FAKE_MAX_FRAMES; ++i) {
        if (f->port.frames[i].id == id) {
            if (seen == k) {
                return &f->port.frames[i];
            }
            ++seen;
        }
    }
    return NULL;
}

/* A status cycle now: its sixth RIG_COUNTERS frame is page 5, the last, and
 * its FAULTS_EXT is returned. */
static uint32_t faults_ext_sent(fx_t *f)
{
    struct rig_can_rig_counters_t c;
    const fake_frame_t *fr;
    f->port.n = 0u;
    rig_target_status_now(&f->t, f->now);
    fr = nth_frame(f, RIG_CAN_RIG_COUNTERS_FRAME_ID, 5u);
    assert_non_null(fr);
    assert_null(nth_frame(f, RIG_CAN_RIG_COUNTERS_FRAME_ID, 6u));
    assert_int_equal(rig_crc8_frame(fr->id, fr->data, fr->len), fr->data[0]);
    assert_int_equal(rig_can_rig_counters_unpack(&c, fr->data, fr->len), 0);
    assert_int_equal(c.page, RIG_PROTO_COUNTER_PAGE_EXT);
    return c.faults_ext;
}

static void test_axes_and_their_parameters(void **state)
{
    fx_t *f = *state;
    struct rig_can_rig_param_ack_t a;
    const int64_t kp1 = f->t.ac.axis[0].gains.kp_n;
    assert_int_equal(rig_target_axes(&f->t), 4u);
    a = param(f, RIG_PARAM_OP_READ, RIG_PARAM_AXES, 0u, 0);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(a.axes, 4);
    /* a per-axis gain: axis 3's alone */
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_KP, 2u, 4000000);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(a.kp, 4000000);
    assert_int_equal(f->t.ac.axis[2].gains.kp_n, 4000000);
    assert_int_equal(f->t.ac.axis[0].gains.kp_n, kp1);
    assert_int_equal(f->t.ac.axis[3].gains.kp_n, kp1);
    assert_int_equal(param(f, RIG_PARAM_OP_READ, RIG_PARAM_KP, 3u, 0).kp, kp1);
    /* axis 5 is none of them; a shared parameter takes AXIS 0 */
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_KP, 4u, 4000000);
    assert_int_equal(a.result, RIG_PARAM_BAD_AXIS);
    a = param(f, RIG_PARAM_OP_READ, RIG_PARAM_HEARTBEAT_TIMEOUT, 1u, 0);
    assert_int_equal(a.result, RIG_PARAM_BAD_AXIS);
    /* per-axis limits */
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_STROKE, 1u, 100000);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(f->t.ac.axis[1].limits.stroke_mm_q16, MM(100));
    assert_int_equal(f->t.ac.axis[0].limits.stroke_mm_q16, MM(250));
    /* the warp limit: the plant file's 50 mm, tightened, never loosened nor off */
    a = param(f, RIG_PARAM_OP_READ, RIG_PARAM_LIMIT_WARP, 0u, 0);
    assert_int_equal(a.limit_warp, 50000);
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_WARP, 0u, 50001).result,
                     RIG_PARAM_OUT_OF_RANGE);
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_WARP, 0u, 0).result,
                     RIG_PARAM_OUT_OF_RANGE);
    /* its weights, per axis, for a host's check of a drive (1e-6) */
    {
        static const int32_t w[4] = { 1000000, -1000000, -1000000, 1000000 };
        unsigned x;
        for (x = 0u; x < 4u; ++x) {
            a = param(f, RIG_PARAM_OP_READ, RIG_PARAM_WARP_WEIGHT, (uint8_t)x, 0);
            assert_int_equal(a.result, RIG_PARAM_OK);
            assert_int_equal(a.warp_weight, w[x]);
        }
        assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_WARP_WEIGHT, 0u, 0).result,
                         RIG_PARAM_READ_ONLY);
    }
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_WARP, 0u, 12500);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(a.limit_warp, 12500);
    assert_int_equal(f->t.ac.warp_max_q16, MM(12.5));
    /* the remote sensors of the coupled car */
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_ACCEL, 0u, 1).result,
                     RIG_PARAM_OK);
    assert_true(f->t.stream_accel);
    /* the force stream is axis 1's load cell: this plant has none */
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_FORCE, 0u, 1).result,
                     RIG_PARAM_UNSUPPORTED);
    /* a rate write rebuilds every axis (the car's substeps too), keeping the gains */
    a = param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, 0u, 500);
    assert_int_equal(a.result, RIG_PARAM_OK);
    assert_int_equal(f->t.ac.axis[3].rate_hz, 500u);
    assert_int_equal(f->t.ac.axis[2].gains.kp_n, 4000000);
    assert_int_equal(f->t.ac.warp_max_q16, MM(12.5));
    assert_int_equal(rig_axes_check(&f->t.ac), RIG_OK);
}

/* Every axis's response and remote sensor, frame for frame, against the
 * N-axis model (rig_axes_step) run on the same coefficients; each axis's
 * frames carry that axis's samples, its own counter and the common SEQ. */
static void test_play_matches_the_model(void **state)
{
    fx_t *f = *state;
    static rig_axes_t m;
    const uint32_t n = 300u;
    uint32_t k;
    unsigned a;
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_ACCEL, 0u, 1).result,
                     RIG_PARAM_OK);
    f->port.n = 0u;
    start_play(f, n, sample_q16);
    for (k = 0u; k < n; ++k) {
        tick(f);
    }
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_DONE);
    rig_axes_init(&m, &f->ac);
    for (k = 0u; k < n; ++k) {
        int32_t ref[N_MAX];
        rig_axes_out_t out;
        for (a = 0u; a < 4u; ++a) { /* the drive as the wire carries it, 0.01 mm */
            ref[a] = rig_proto_mm_from_wire(rig_proto_mm_to_wire(sample_q16(a, k)));
        }
        rig_axes_step(&m, k, ref, &out);
        for (a = 0u; a < 4u; ++a) {
            struct rig_can_rig_response_t r;
            struct rig_can_rig_accel_t acc;
            const fake_frame_t *fr =
                nth_frame(f, rig_proto_id_axis(RIG_MSG_RESPONSE, (uint8_t)a, 1u), k / 2u);
            const fake_frame_t *fa =
                nth_frame(f, rig_proto_id_axis(RIG_MSG_ACCEL, (uint8_t)a, 1u), k / 2u);
            assert_non_null(fr);
            assert_non_null(fa);
            assert_int_equal(rig_crc8_frame(fr->id, fr->data, fr->len), fr->data[0]);
            assert_int_equal(rig_crc8_frame(fa->id, fa->data, fa->len), fa->data[0]);
            assert_int_equal(rig_can_rig_response_unpack(&r, fr->data, fr->len), 0);
            assert_int_equal(rig_can_rig_accel_unpack(&acc, fa->data, fa->len), 0);
            assert_int_equal(r.seq, k / 2u);
            assert_int_equal(acc.seq, k / 2u);
            assert_int_equal(r.counter, (k / 2u) % 16u);
            assert_int_equal((k % 2u) ? r.position1 : r.position0,
                             rig_proto_mm_to_wire(out.axis[a].pos_mm_q16));
            assert_int_equal((k % 2u) ? acc.accel1 : acc.accel0,
                             rig_proto_accel_to_wire(out.accel_q16[a]));
        }
    }
    /* the coupling shows: the car moves every spindle */
    for (a = 0u; a < 4u; ++a) {
        assert_true(f->t.out.accel_q16[a] != 0);
    }
    /* the counters' page 5 (FAULTS_EXT) comes with the axes, and is 0 */
    assert_int_equal(faults_ext_sent(f), 0u);
}

/* Every axis moving at its own velocity: a ramp of 0.02 / 0.01 / -0.01 /
 * 0.01 mm a sample (10 / 5 / -5 / 5 mm/s at 500 Hz; whole wire LSBs, so
 * that every axis's last step is its own), warp (1,-1,-1,1) 0.03 mm a sample
 * from 0: within 20 mm for 600 samples. */
static int32_t moving_q16(unsigned a, uint32_t k)
{
    static const int32_t per_ms_um[4] = { 20, 10, -10, 10 };
    return (int32_t)(((int64_t)per_ms_um[a] * (int64_t)k * 65536) / 1000);
}

/* The references of each axis through a ramp; every axis must stop (its step
 * become and stay 0) in the same tick, after at least min_ticks, and keep
 * moving until then. */
static void ramp_stops_together(fx_t *f, unsigned faulted_axis, uint8_t fault_bit,
                                uint32_t min_ticks)
{
    int32_t prev[N_MAX];
    uint32_t last_move[N_MAX] = { 0u, 0u, 0u, 0u };
    uint32_t k = 0u;
    unsigned a;
    struct rig_can_rig_status_t st;
    const fake_frame_t *fr;
    assert_true(f->t.ramping);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(f->t.faults & fault_bit);
    assert_int_equal(f->t.fault_axis, faulted_axis);
    for (a = 0u; a < 4u; ++a) {
        prev[a] = f->t.ax[a].ref_q16;
    }
    while (f->t.ramping && k < 20000u) {
        tick(f);
        ++k;
        for (a = 0u; a < 4u; ++a) {
            if (f->t.ax[a].ref_q16 != prev[a]) {
                assert_int_equal(last_move[a], k - 1u); /* no pause, then moving again */
                last_move[a] = k;
            }
            prev[a] = f->t.ax[a].ref_q16;
        }
    }
    assert_false(f->t.ramping);
    assert_true(last_move[0] >= min_ticks);
    print_message("ramp: every axis reached its hold at ramp tick %u\n", (unsigned)last_move[0]);
    for (a = 1u; a < 4u; ++a) {
        assert_int_equal(last_move[a], last_move[0]);
    }
    /* the status names the axis */
    f->port.n = 0u;
    rig_target_status_now(&f->t, f->now);
    fr = nth_frame(f, RIG_CAN_RIG_STATUS_FRAME_ID, 0u);
    assert_non_null(fr);
    assert_int_equal(rig_can_rig_status_unpack(&st, fr->data, fr->len), 0);
    assert_int_equal(st.fault_axis, faulted_axis);
    assert_int_equal(st.state, RIG_STATE_FAULT);
}

/* Per-axis deceleration limits of 100 / 400 / 250 / 1000 mm/s^2: axis 1
 * leads its ramp, 10 mm/s in 0.1 s = 50 ticks at 500 Hz. */
static void slow_ramps(fx_t *f)
{
    static const int32_t accel[4] = { 100, 400, 250, 1000 };
    unsigned a;
    for (a = 0u; a < 4u; ++a) {
        assert_int_equal(
            param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_ACCELERATION, (uint8_t)a, accel[a]).result,
            RIG_PARAM_OK);
    }
}

/* A drive-sequence fault on axis 2 mid-play: every axis ramps to its hold in
 * the same tick, each within its own deceleration limit (slow_ramps). */
static void test_a_fault_on_one_axis_stops_every_axis_together(void **state)
{
    fx_t *f = *state;
    uint32_t k;
    slow_ramps(f);
    start_play_of(f, 400u, 1000u, moving_q16);
    for (k = 0u; k < 200u; ++k) {
        tick(f);
    }
    f->seq[1] += 1u; /* axis 2 skips a frame */
    assert_int_equal(drive(f, 1u, 0, 0), RIG_TARGET_E_SEQUENCE);
    ramp_stops_together(f, 2u, RIG_FAULT_DRIVE_SEQUENCE, 49u); /* T = 50: the last step at 49 */
    assert_int_equal(f->t.cnt.seq_errors, 1u);
}

/* A stroke limit on axis 4 (lowered to +-0.5 mm): its sample is clamped, and
 * every axis stops together. */
static void test_a_limit_on_one_axis_stops_every_axis_together(void **state)
{
    fx_t *f = *state;
    uint32_t k;
    slow_ramps(f);
    /* +-7 mm on axis 4: its 0.01 mm a sample stays inside over the 600 samples */
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_STROKE, 3u, 14000).result,
                     RIG_PARAM_OK);
    start_play(f, 600u, moving_q16);
    for (k = 0u; k < 600u && rig_target_state(&f->t) == RIG_STATE_RUNNING; ++k) {
        tick(f);
    }

    assert_int_equal(rig_target_state(&f->t), RIG_STATE_DONE);
    assert_int_equal(cmd(f, RIG_CMD_STOP, 0u), RIG_TARGET_OK);
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_STROKE, 3u, 1000).result,
                     RIG_PARAM_OK);
    start_play(f, 600u, moving_q16);
    for (k = 0u; k < 600u && rig_target_state(&f->t) == RIG_STATE_RUNNING; ++k) {
        tick(f);
    }
    assert_true(k > 40u && k < 60u); /* 0.5 mm at 10 um a sample: the 50th sample */
    assert_int_equal(f->t.ax[3].ref_q16, MM(0.5));
    assert_int_equal(f->t.cnt.clamps, 1u);
    /* at its stroke axis 4 holds, and so does every axis, in the same tick
     * (rig_ramp.h: the deceleration limit yields to the stroke) */
    ramp_stops_together(f, 4u, RIG_FAULT_STROKE_LIMIT, 0u);
    for (unsigned a = 0u; a < 4u; ++a) {
        assert_true(f->t.ax[a].ref_q16 <= f->t.ac.axis[a].limits.half_stroke_mm_q16);
        assert_true(f->t.ax[a].ref_q16 >= -f->t.ac.axis[a].limits.half_stroke_mm_q16);
    }
}

/* Axis 1 alone climbs at 50 mm/s: the warp (1,-1,-1,1) reaches 20 mm at 0.4 s.
 * The tick beyond is scaled back onto the bound, FAULTS_EXT says WARP_LIMIT,
 * and the ramp stops the axes (FAULT_AXIS 0: the warp is no one axis's). */
static int32_t twist_q16(unsigned a, uint32_t k)
{
    return (a == 0u) ? (int32_t)(((int64_t)50 * k * 65536) / 1000) : 0;
}

static void test_the_warp_limit(void **state)
{
    fx_t *f = *state;
    uint32_t k;
    int32_t s[N_MAX];
    unsigned a;
    /* tightened from the plant file's 50 mm */
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_WARP, 0u, 20000).result,
                     RIG_PARAM_OK);
    start_play(f, 1000u, twist_q16);
    for (k = 0u; k < 1000u && rig_target_state(&f->t) == RIG_STATE_RUNNING; ++k) {
        tick(f);
        for (a = 0u; a < 4u; ++a) {
            s[a] = f->t.ax[a].ref_q16;
        }
        /* within the bound to the rounding rig_warp.h states (4 weights of 1: 5 LSB) */
        const int64_t w = rig_warp_q16(f->t.ac.warp_w_q24, s, 4u);
        assert_true(w <= (int64_t)MM(20) + 5 && w >= -(int64_t)MM(20) - 5);
    }
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(k > 395u && k < 405u);
    assert_int_equal(f->t.faults, 0u);
    assert_int_equal(f->t.faults_ext, RIG_PROTO_FAULT_EXT_WARP);
    assert_int_equal(f->t.fault_axis, 0u);
    assert_int_equal(f->t.cnt.clamps, 1u);
    assert_int_equal(faults_ext_sent(f), RIG_PROTO_FAULT_EXT_WARP);
    while (f->t.ramping) {
        tick(f);
    }
    /* RESET clears it */
    assert_int_equal(cmd(f, RIG_CMD_RESET, 0u), RIG_TARGET_OK);
    assert_int_equal(f->t.faults_ext, 0u);
    assert_int_equal(f->t.fault_axis, 0u);
}

/* An axis whose stream lags: the tick that finds its buffer empty underruns
 * (real time), naming the axis. */
static void test_an_axis_that_lags_underruns(void **state)
{
    fx_t *f = *state;
    uint32_t k;
    unsigned a;
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    for (k = 0u; k < 20u; k += 2u) {
        for (a = 0u; a < 4u; ++a) {
            if ((a != 2u) || (k < 6u)) {
                assert_int_equal(drive(f, a, moving_q16(a, k), moving_q16(a, k + 1u)),
                                 RIG_TARGET_OK);
            }
        }
    }
    assert_int_equal(rig_target_free(&f->t), RIG_TARGET_BUFFER_SAMPLES - 20u);
    assert_int_equal(cmd(f, RIG_CMD_START, 20u), RIG_TARGET_OK);
    for (k = 0u; k < 6u; ++k) {
        tick(f);
    }
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_RUNNING);
    tick(f);
    assert_int_equal(rig_target_state(&f->t), RIG_STATE_FAULT);
    assert_true(f->t.faults & RIG_FAULT_UNDERRUN);
    assert_int_equal(f->t.fault_axis, 3u);
}

/* A two-axis target takes axes 1 and 2's streams; axis 3's drive is an
 * unknown id of its slot and moves nothing. */
static void test_another_axis_s_ids_are_unknown(void **state)
{
    fx_t *f = *state;
    uint8_t buf[8];
    rig_proto_stream_t d = { 0u, 0u, { MM(5), MM(5) } };
    const uint32_t id3 = rig_proto_id_axis(RIG_MSG_DRIVE, 2u, 1u);
    (void)state;
    open_plant(f, "hil/plants/two-poster.ini", NULL);
    assert_int_equal(rig_target_axes(&f->t), 2u);
    assert_int_equal(cmd(f, RIG_CMD_ARM, 0u), RIG_TARGET_OK);
    assert_int_equal(feed_id(f, id3, buf, rig_proto_encode_drive(id3, &d, buf)),
                     RIG_TARGET_E_UNKNOWN_ID);
    assert_int_equal(f->t.cnt.unknown_ids, 1u);
    assert_int_equal(f->t.ax[0].count + f->t.ax[1].count, 0u);
    assert_int_equal(drive(f, 1u, MM(1), MM(1)), RIG_TARGET_OK);
    assert_int_equal(f->t.ax[1].count, 2u);
    assert_int_equal(f->t.ax[0].count, 0u);
    assert_int_equal(param(f, RIG_PARAM_OP_READ, RIG_PARAM_KP, 2u, 0).result, RIG_PARAM_BAD_AXIS);
}

/* The bus load of N axes (rig_busload.h), on four-poster.ini's 1 Mbit/s bus:
 * at its 500 Hz the four axes with their remote sensors fit (42.8 %); at
 * 1 kHz the axes alone do (56.3 %), with the sensors they would not (83.3 %),
 * which the target refuses (OUT_OF_RANGE, nothing changes). On a 500 kbit/s
 * bus four axes at 1 kHz do not fit at all: the conversion says so, naming
 * the key. */
static void test_the_bus_load_of_the_axes(void **state)
{
    fx_t *f = *state;
    char err[RIG_PARAMS_ERR_LEN];
    rig_params_t q;
    rig_axes_coeffs_t ac;
    assert_int_equal(f->t.ac.axis[0].bus_bitrate, 1000000u);
    assert_int_equal(rig_target_rate_hz(&f->t), 500u);
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_ACCEL, 0u, 1).result,
                     RIG_PARAM_OK);
    /* 1 kHz with the sensors on: refused, nothing changes */
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, 0u, 1000).result,
                     RIG_PARAM_OUT_OF_RANGE);
    assert_int_equal(rig_target_rate_hz(&f->t), 500u);
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_ACCEL, 0u, 0).result,
                     RIG_PARAM_OK);
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, 0u, 1000).result,
                     RIG_PARAM_OK);
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_ACCEL, 0u, 1).result,
                     RIG_PARAM_OUT_OF_RANGE);
    assert_false(f->t.stream_accel);
    /* a valve stream counts too: one more at 1 kHz is 63.0 % */
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_VALVE, 1u, 1).result,
                     RIG_PARAM_OUT_OF_RANGE);
    assert_false(f->t.ax[1].stream_valve);
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, 0u, 500).result, RIG_PARAM_OK);
    assert_int_equal(param(f, RIG_PARAM_OP_WRITE, RIG_PARAM_STREAM_VALVE, 1u, 1).result,
                     RIG_PARAM_OK);
    assert_true(f->t.ax[1].stream_valve);
    assert_false(f->t.ax[0].stream_valve);
    q = f->params;
    q.source = "bus.ini";
    assert_int_equal(
        rig_params_parse(&q, "rate_hz = 1000\ntarget.bus_bitrate = 500000\n", err, sizeof err), 0);
    assert_int_equal(rig_params_to_target(&q, &ac, err, sizeof err), -1);
    assert_string_equal(err, "bus.ini:2: target.bus_bitrate: the worst-case bus load of 4 axes "
                             "at 1000 Hz, 562650 bit/s, is above 60 % of 500000 bit/s "
                             "(can_dbc/PROTOCOL.md, Bus load)");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_axes_and_their_parameters, setup4),
        cmocka_unit_test_setup(test_play_matches_the_model, setup4),
        cmocka_unit_test_setup(test_a_fault_on_one_axis_stops_every_axis_together, setup4),
        cmocka_unit_test_setup(test_a_limit_on_one_axis_stops_every_axis_together, setup4),
        cmocka_unit_test_setup(test_the_warp_limit, setup4),
        cmocka_unit_test_setup(test_an_axis_that_lags_underruns, setup4),
        cmocka_unit_test_setup(test_another_axis_s_ids_are_unknown, setup4),
        cmocka_unit_test_setup(test_the_bus_load_of_the_axes, setup4),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
