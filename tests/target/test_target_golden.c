/* Golden hashes of everything the single-axis target sends: scripted sessions
 * (a play to DONE and STOP, a stroke fault and its ramp, a velocity fault, an
 * underrun, a heartbeat loss, a STOP mid-drive, the valve stream, every
 * parameter read but PROTOCOL_VERSION) on the linear rig, the default
 * (hydraulic) rig and the hydraulic damper rig with a load cell (there also
 * the force stream),
 * each frame's id, length and bytes folded into one FNV-1a 64 hash per
 * session. It pins the target's single-axis behaviour frame for frame, so a
 * change meant to leave it alone (issue 18's N axes, with N = 1) must leave
 * these hashes as they are. A deliberate change re-records them:
 * `test_target_golden --print` prints the table of golden_target.inc. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "rig_axes_coeffs.h"
#include "rig_coeffs.h"
#include "rig_params.h"
#include "rig_proto.h"
#include "rig_target.h"

#define MM(x) ((int32_t)((x)*65536))

typedef struct golden_case {
    const char *plant;   /* plant file, relative to the source tree */
    const char *session; /* script name (see run_session) */
    uint64_t hash;       /* FNV-1a 64 of every frame sent */
    uint32_t frames;     /* frames sent */
} golden_case_t;

static const golden_case_t golden[] = {
#include "golden_target.inc"
};

typedef struct sess {
    rig_target_t t;
    rig_axes_coeffs_t coeffs;
    rig_params_t params;
    uint64_t hash;
    uint32_t frames;
    uint8_t ctr[RIG_MSG_N_RX];
    uint32_t now;
    uint32_t seq;
} sess_t;

static sess_t g_s;

static void fold(uint64_t *h, uint8_t b)
{
    *h ^= b;
    *h *= 0x100000001b3ull;
}

static int hash_tx(void *ctx, uint32_t id, const uint8_t *data, uint8_t len)
{
    sess_t *s = ctx;
    uint8_t k;
    for (k = 0u; k < 4u; ++k) {
        fold(&s->hash, (uint8_t)(id >> (8u * k)));
    }
    fold(&s->hash, len);
    for (k = 0u; k < len; ++k) {
        fold(&s->hash, data[k]);
    }
    ++s->frames;
    return 0;
}

static int hash_set_rate(void *ctx, uint32_t rate_hz, rig_axes_coeffs_t *coeffs)
{
    sess_t *s = ctx;
    rig_params_t q = s->params;
    char err[RIG_PARAMS_ERR_LEN];
    q.v[RIG_P_RATE_HZ] = (double)rate_hz;
    return rig_params_to_target(&q, coeffs, err, sizeof err);
}

static const rig_port_vtable_t hash_vtable = { hash_tx, hash_set_rate, NULL };

static void open_session(sess_t *s, const char *plant, bool free_run)
{
    char path[512], err[RIG_PARAMS_ERR_LEN];
    rig_target_config_t cfg = { 1u, free_run };
    rig_port_t port = { &hash_vtable, s };
    memset(s, 0, sizeof *s);
    s->hash = 0xcbf29ce484222325ull;
    (void)snprintf(path, sizeof path, "%s/%s", ILCRIG_SOURCE_DIR, plant);
    assert_int_equal(rig_params_load(&s->params, path, err, sizeof err), 0);
    assert_int_equal(rig_params_to_target(&s->params, &s->coeffs, err, sizeof err), 0);
    s->now = 1000u;
    assert_int_equal(rig_target_init(&s->t, &cfg, &s->coeffs, &port, s->now), RIG_TARGET_OK);
}

static void feed(sess_t *s, rig_msg_t m, const uint8_t *buf, int len)
{
    assert_true(len > 0);
    (void)rig_target_on_frame(&s->t, rig_proto_id(m, 1u), buf, (uint8_t)len, s->now);
}

static void cmd(sess_t *s, uint8_t code, uint32_t n)
{
    uint8_t buf[8];
    rig_proto_command_t c = { 0u, code, n };
    c.counter = s->ctr[RIG_MSG_COMMAND]++;
    feed(s, RIG_MSG_COMMAND, buf,
         rig_proto_encode_command(rig_proto_id(RIG_MSG_COMMAND, 1u), &c, buf));
}

static void hb(sess_t *s)
{
    uint8_t buf[8];
    uint8_t c = s->ctr[RIG_MSG_HEARTBEAT]++;
    feed(s, RIG_MSG_HEARTBEAT, buf,
         rig_proto_encode_heartbeat(rig_proto_id(RIG_MSG_HEARTBEAT, 1u), c, buf));
}

static void drive(sess_t *s, int32_t s0, int32_t s1)
{
    uint8_t buf[8];
    rig_proto_stream_t d;
    d.counter = s->ctr[RIG_MSG_DRIVE]++;
    d.seq = s->seq++;
    d.sample[0] = s0;
    d.sample[1] = s1;
    feed(s, RIG_MSG_DRIVE, buf, rig_proto_encode_drive(rig_proto_id(RIG_MSG_DRIVE, 1u), &d, buf));
}

static void param(sess_t *s, uint8_t op, uint8_t id, int32_t v)
{
    uint8_t buf[8];
    rig_proto_param_t p = { 0u, op, id, 0u, v, 0u };
    p.counter = s->ctr[RIG_MSG_PARAM_REQUEST]++;
    feed(s, RIG_MSG_PARAM_REQUEST, buf,
         rig_proto_encode_param(rig_proto_id(RIG_MSG_PARAM_REQUEST, 1u), false, &p, buf));
}

/* Sine drive sample k, amplitude a_mm, period 500 samples (integer parabola). */
static int32_t sine_q16(uint32_t k, int32_t a_mm)
{
    int64_t ph = (int64_t)(k % 500u);
    int64_t x = (ph < 250) ? ph : (500 - ph);
    int64_t y = (4 * x * (250 - x)) * 65536 / (250 * 250);
    return (int32_t)(((ph < 250) ? y : -y) * a_mm);
}

/* One tick a millisecond (the scripts run the target at 1 kHz), a heartbeat
 * every 10 ms when `beat`, up to n ticks while a tick is due. */
static void ticks(sess_t *s, uint32_t n, bool beat)
{
    uint32_t k;
    for (k = 0u; k < n; ++k) {
        s->now += 1000u;
        if (beat && (k % 10u) == 0u) {
            hb(s);
        }
        rig_target_poll(&s->t, s->now);
        if (rig_target_tick_due(&s->t)) {
            rig_target_tick(&s->t, s->now, 0u);
        }
    }
}

static void preload(sess_t *s, uint32_t frames, int32_t a_mm)
{
    uint32_t k;
    for (k = 0u; k < frames; ++k) {
        drive(s, sine_q16(2u * k, a_mm), sine_q16(2u * k + 1u, a_mm));
    }
}

/* The scripts. Each ends with the target at rest (DONE, FAULT or IDLE after
 * its ramp) and a final status. */
static void run_session(sess_t *s, const char *name)
{
    if (strcmp(name, "play") == 0) { /* a 2 mm sine to DONE, then STOP */
        cmd(s, RIG_CMD_ARM, 0u);
        preload(s, 1000u, 2);
        cmd(s, RIG_CMD_START, 2000u);
        ticks(s, 2300u, true);
        assert_int_equal(rig_target_state(&s->t), RIG_STATE_DONE);
        cmd(s, RIG_CMD_STOP, 0u);
        ticks(s, 300u, true);
        assert_int_equal(rig_target_state(&s->t), RIG_STATE_IDLE);
    } else if (strcmp(name, "stroke") == 0) { /* a drive past the stroke limit */
        uint32_t k;
        cmd(s, RIG_CMD_ARM, 0u);
        for (k = 0u; k < 1000u; ++k) { /* 0.1 mm a sample from 0 to 200 mm */
            drive(s, (int32_t)(2u * k) * (MM(1) / 10), (int32_t)(2u * k + 1u) * (MM(1) / 10));
        }
        cmd(s, RIG_CMD_START, 2000u);
        ticks(s, 6000u, true);
        assert_int_equal(rig_target_state(&s->t), RIG_STATE_FAULT);
        assert_true((rig_target_faults(&s->t) & RIG_FAULT_STROKE_LIMIT) != 0u);
    } else if (strcmp(name, "velocity") == 0) { /* a 50 mm jump in one sample */
        cmd(s, RIG_CMD_ARM, 0u);
        drive(s, 0, MM(50));
        drive(s, MM(50), MM(50));
        cmd(s, RIG_CMD_START, 4u);
        ticks(s, 3000u, true);
        assert_int_equal(rig_target_state(&s->t), RIG_STATE_FAULT);
        assert_true((rig_target_faults(&s->t) & RIG_FAULT_VELOCITY_LIMIT) != 0u);
    } else if (strcmp(name, "underrun") == 0) { /* 100 frames for a 10,000-sample drive */
        cmd(s, RIG_CMD_ARM, 0u);
        preload(s, 100u, 5);
        cmd(s, RIG_CMD_START, 10000u);
        ticks(s, 3000u, true);
        assert_int_equal(rig_target_state(&s->t), RIG_STATE_FAULT);
        assert_true((rig_target_faults(&s->t) & RIG_FAULT_UNDERRUN) != 0u);
    } else if (strcmp(name, "heartbeat") == 0) { /* the host falls silent mid-drive */
        cmd(s, RIG_CMD_ARM, 0u);
        preload(s, 1000u, 5);
        cmd(s, RIG_CMD_START, 2000u);
        ticks(s, 300u, true);
        ticks(s, 3000u, false);
        assert_int_equal(rig_target_state(&s->t), RIG_STATE_FAULT);
        assert_true((rig_target_faults(&s->t) & RIG_FAULT_HEARTBEAT) != 0u);
    } else if (strcmp(name, "stop") == 0) { /* STOP mid-drive ramps to DONE */
        cmd(s, RIG_CMD_ARM, 0u);
        preload(s, 1000u, 10);
        cmd(s, RIG_CMD_START, 2000u);
        ticks(s, 640u, true);
        cmd(s, RIG_CMD_STOP, 0u);
        ticks(s, 3000u, true);
        assert_int_equal(rig_target_state(&s->t), RIG_STATE_DONE);
    } else if (strcmp(name, "valve") == 0 || strcmp(name, "force") == 0) {
        /* the valve's or the load cell's stream beside the response */
        const bool force = name[0] == 'f';
        param(s, RIG_PARAM_OP_WRITE, force ? RIG_PARAM_STREAM_FORCE : RIG_PARAM_STREAM_VALVE, 1);
        assert_true(force ? s->t.stream_force : s->t.ax[0].stream_valve);
        cmd(s, RIG_CMD_ARM, 0u);
        preload(s, 500u, 3);
        cmd(s, RIG_CMD_START, 1000u);
        ticks(s, 1200u, true);
        assert_int_equal(rig_target_state(&s->t), RIG_STATE_DONE);
    } else if (strcmp(name, "params") == 0) { /* every parameter read, a write or two */
#define READ_PARAM(NAME, field, id, access, scope, min, max) \
    if ((id) != RIG_PARAM_PROTOCOL_VERSION) {                \
        param(s, RIG_PARAM_OP_READ, (uint8_t)(id), 0);       \
    }
        RIG_PROTO_PARAM_LIST(READ_PARAM)
#undef READ_PARAM
        param(s, RIG_PARAM_OP_WRITE, RIG_PARAM_LIMIT_STROKE, 100000);
        param(s, RIG_PARAM_OP_WRITE, RIG_PARAM_RATE_HZ, 2000);
        param(s, RIG_PARAM_OP_READ, RIG_PARAM_RATE_HZ, 0);
        ticks(s, 200u, true);
    } else {
        fail_msg("unknown session %s", name);
    }
    rig_target_status_now(&s->t, s->now);
}

static void test_golden_sessions(void **state)
{
    size_t i;
    (void)state;
    for (i = 0; i < sizeof golden / sizeof golden[0]; ++i) {
        sess_t *s = &g_s;
        open_session(s, golden[i].plant, true);
        run_session(s, golden[i].session);
        if (s->hash != golden[i].hash || s->frames != golden[i].frames) {
            fail_msg("%s %s: %u frames, hash 0x%016llx; golden %u frames, 0x%016llx",
                     golden[i].plant, golden[i].session, (unsigned)s->frames,
                     (unsigned long long)s->hash, (unsigned)golden[i].frames,
                     (unsigned long long)golden[i].hash);
        }
    }
}

/* The sessions each plant runs; the force stream only where there is a load cell. */
static const char *const sessions[] = { "play",      "stroke", "velocity", "underrun",
                                        "heartbeat", "stop",   "valve",    "params" };
static const char *const plants[] = { "hil/plants/linear.ini", "hil/plants/default.ini",
                                      "hil/plants/mts850-damper.ini" };

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = { cmocka_unit_test(test_golden_sessions) };
    if (argc > 1 && strcmp(argv[1], "--print") == 0) {
        size_t p, k;
        for (p = 0; p < sizeof plants / sizeof plants[0]; ++p) {
            const size_t nk = sizeof sessions / sizeof sessions[0] + (p == 2u ? 1u : 0u);
            for (k = 0; k < nk; ++k) {
                const char *name = (k < nk - (p == 2u ? 1u : 0u)) ? sessions[k] : "force";
                sess_t *s = &g_s;
                open_session(s, plants[p], true);
                run_session(s, name);
                printf("    { \"%s\", \"%s\", 0x%016llxull, %uu },\n", plants[p], name,
                       (unsigned long long)s->hash, (unsigned)s->frames);
            }
        }
        return 0;
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}
