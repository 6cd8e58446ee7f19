/* CMocka tests of the closed loop, determinism, stability of the exact ZOH
 * over every accepted parameter range, the limits and the plant-file parser. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "rig_fixed.h"
#include "rig_loop.h"
#include "rig_coeffs.h"

static double mm(int32_t q16)
{
    return (double)q16 / 65536.0;
}

static int convert(const char *text, rig_coeffs_t *c, char *err)
{
    rig_params_t p;
    rig_params_defaults(&p);
    p.source = "test.ini";
    if (rig_params_parse(&p, text, err, RIG_PARAMS_ERR_LEN) != 0) {
        return -1;
    }
    return rig_params_to_coeffs(&p, c, err, RIG_PARAMS_ERR_LEN);
}

static rig_coeffs_t coeffs(const char *text)
{
    rig_coeffs_t c;
    char err[RIG_PARAMS_ERR_LEN];
    if (convert(text, &c, err) != 0) {
        fail_msg("%s", err);
    }
    return c;
}

/* ------------------------------------------------------- closed loop --- */

static void test_loop_step_response(void **state)
{
    (void)state;
    rig_coeffs_t c = coeffs("sensor.noise_um_rms = 0\n");
    rig_loop_t loop;
    rig_loop_init(&loop, &c);
    rig_loop_out_t out;
    const int32_t ref = 2 * RIG_Q16_ONE;
    double x63 = 0.0;
    for (uint32_t n = 0; n < 3000u; ++n) {
        rig_loop_step(&loop, n, ref, &out);
        if (n == 80u) { /* ~ one time constant of a 2 Hz loop (1/(kp*vmax) = 79 ms) */
            x63 = mm(out.true_pos_mm_q16);
        }
        assert_true(out.valve_cmd_q30 <= RIG_Q30_ONE && out.valve_cmd_q30 >= -RIG_Q30_ONE);
    }
    /* type-1 loop: no steady error (within an LVDT LSB) */
    assert_true(fabs(mm(out.pos_mm_q16) - 2.0) <= 250.0 / 65536.0);
    assert_true(fabs(mm(out.true_pos_mm_q16) - 2.0) < 0.005);
    /* first-order-like rise: 63 % near 1/(kp vmax) (the feed-forward kick speeds it) */
    assert_true(x63 > 0.55 * 2.0 && x63 < 0.90 * 2.0);
}

static void test_loop_tracks_slow_sine(void **state)
{
    (void)state;
    rig_coeffs_t c = coeffs("");
    rig_loop_t loop;
    rig_loop_init(&loop, &c);
    double e2 = 0.0, r2 = 0.0;
    for (uint32_t n = 0; n < 4000u; ++n) {
        const double r = 10.0 * sin(2.0 * M_PI * 0.2 * n / 1000.0);
        rig_loop_out_t out;
        rig_loop_step(&loop, n, (int32_t)lrint(r * 65536.0), &out);
        e2 += (mm(out.pos_mm_q16) - r) * (mm(out.pos_mm_q16) - r);
        r2 += r * r;
    }
    assert_true(1.0 - e2 / r2 > 0.99); /* 0.2 Hz is well inside the loop bandwidth */
}

static void run(const rig_coeffs_t *c, int32_t *pos, uint32_t n)
{
    rig_loop_t loop;
    rig_loop_init(&loop, c);
    for (uint32_t i = 0; i < n; ++i) {
        rig_loop_out_t out;
        const double r =
            5.0 * sin(2.0 * M_PI * 3.0 * i / 1000.0) + 2.0 * sin(2.0 * M_PI * 41.0 * i / 1000.0);
        rig_loop_step(&loop, i, (int32_t)lrint(r * 65536.0), &out);
        pos[i] = out.pos_mm_q16;
    }
}

static void test_loop_deterministic(void **state)
{
    (void)state;
    static int32_t a[3000], b[3000];
    rig_coeffs_t c = coeffs("sensor.noise_um_rms = 50\nspecimen.compression_n_s_m = 1500\n"
                            "specimen.rebound_n_s_m = 4000\nspecimen.blowoff_mm_s = 300\n"
                            "oil_column.frequency_hz = 300\n");
    run(&c, a, 3000u);
    run(&c, b, 3000u);
    assert_memory_equal(a, b, sizeof a);
    c.sensor.seed = 99u;
    run(&c, b, 3000u);
    assert_true(memcmp(a, b, sizeof a) != 0);
}

/* The tick in three parts (rig_loop_begin, rig_loop_substep per substep,
 * rig_loop_finish) is rig_loop_step bit for bit, on the linear rig with its
 * oil column, damper and noise and on a hydraulic rig with every feature; a
 * substep too few or too many, or the kinds swapped, shows in the states. */
static void split_equals_step(const rig_coeffs_t *c, uint32_t ticks)
{
    rig_loop_t a, b;
    rig_loop_init(&a, c);
    rig_loop_init(&b, c);
    for (uint32_t i = 0; i < ticks; ++i) {
        const int32_t ref = (int32_t)lrint(65536.0 * (2.0 * sin(0.011 * i) + 0.5 * sin(0.23 * i)));
        rig_loop_out_t oa, ob;
        rig_loop_step(&a, i, ref, &oa);
        rig_loop_tick_t st;
        rig_loop_begin(&b, ref, &st);
        for (uint32_t k = 0; k < rig_loop_substeps(&b); ++k) {
            rig_loop_substep(&b, &st, 0);
        }
        rig_loop_finish(&b, i, &st, &ob);
        assert_memory_equal(&oa, &ob, sizeof oa);
        assert_int_equal(a.act.x_q16, b.act.x_q16);
        assert_int_equal(a.act.v_q16, b.act.v_q16);
        assert_int_equal(a.valve.x_q29, b.valve.x_q29);
        assert_int_equal(a.act.hyd.p_q30[0], b.act.hyd.p_q30[0]);
    }
}

static void test_loop_split_is_the_step(void **state)
{
    (void)state;
    const rig_coeffs_t lin =
        coeffs("sensor.noise_um_rms = 50\nspecimen.compression_n_s_m = 1500\n"
               "specimen.rebound_n_s_m = 4000\noil_column.frequency_hz = 300\n");
    assert_true(lin.substeps > 1u && !lin.act.hyd.on);
    split_equals_step(&lin, 3000u);
    const rig_coeffs_t hyd = coeffs("valve.rated_flow_l_min = 63\nactuator.bore_mm = 40\n"
                                    "actuator.rod_mm = 32\nfriction.coulomb_n = 50\n"
                                    "specimen.spring_n_mm = 20\nload_cell.capacity_kn = 25\n"
                                    "load_cell.noise_n_rms = 2\n");
    assert_true(hyd.substeps > 1u && hyd.act.hyd.on);
    split_equals_step(&hyd, 3000u);
}

/* The external force through the loop's substep on the linear rig: the
 * P + feed-forward loop (linear.ini's gains, kp 0.0028 per mm, no integrator)
 * comes to rest against a constant force F. At rest eq. 5 with the force,
 * v_max x_s + 1000 F tau / M = 0, fixes the spool and so the valve command,
 * u = -1000 F tau / (M v_max), and the position holds at r - u / kp. The
 * discrete rest leaves v below what moves x by half an LSB in a substep,
 * 0.5 / (65536 h) mm/s (0.015 mm/s), so u is within that over v_max (plus
 * 1e-6) and x within 0.01 mm. A force lost on the way leaves u at 0. */
static void test_loop_holds_against_external_force(void **state)
{
    (void)state;
    const rig_coeffs_t c = coeffs("actuator.time_constant_ms = 5\nsensor.noise_um_rms = 0\n"
                                  "sensor.bits = 0\n");
    const double h = 1.0 / (c.rate_hz * (double)c.substeps);
    static const double forces[] = { 2000.0, -3000.0 };
    for (size_t j = 0; j < 2u; ++j) {
        rig_loop_t loop;
        rig_loop_init(&loop, &c);
        rig_loop_out_t out;
        for (uint32_t i = 0; i < 5000u; ++i) {
            rig_loop_tick_t st;
            rig_loop_begin(&loop, RIG_Q16_ONE, &st);
            for (uint32_t k = 0; k < rig_loop_substeps(&loop); ++k) {
                rig_loop_substep(&loop, &st, (int32_t)lrint(forces[j] * 256.0));
            }
            rig_loop_finish(&loop, i, &st, &out);
        }
        const double want = -1000.0 * forces[j] * 5e-3 / (50.0 * 4500.0);
        const double u = (double)out.valve_cmd_q30 / (double)RIG_Q30_ONE;
        print_message("external force %+.0f N on the linear rig: valve command %.6f (eq. 5: "
                      "%.6f), position %.5f mm, velocity %.5f mm/s\n",
                      forces[j], u, want, mm(out.true_pos_mm_q16), mm(out.vel_mm_s_q16));
        const double v_rest = 0.5 / (65536.0 * h);
        assert_true(fabs(mm(out.vel_mm_s_q16)) <= v_rest);
        assert_true(fabs(u - want) <= v_rest / 4500.0 + 1e-6);
        assert_true(fabs(mm(out.true_pos_mm_q16) - (1.0 - want / 0.0028)) < 0.01);
    }
}

/* --------------------------------------- stability over the ranges --- */

/* Every corner of the accepted ranges of the keys that shape the linear
 * plant: the conversion must accept it, and the free response of the
 * discretised plant (valve, actuator velocity, oil column) must decay. */
static void test_zoh_stable_over_ranges(void **state)
{
    (void)state;
    static const char *keys[] = { "rate_hz",
                                  "model_substeps",
                                  "valve.natural_frequency_hz",
                                  "valve.damping",
                                  "actuator.time_constant_ms",
                                  "actuator.max_velocity_mm_s",
                                  "oil_column.frequency_hz",
                                  "oil_column.damping" };
    enum { K = sizeof keys / sizeof keys[0] };
    unsigned checked = 0;
    for (unsigned mask = 0; mask < (1u << K); ++mask) {
        char text[1024] = "actuator.end_stops = 0\nsensor.bits = 0\nsensor.noise_um_rms = 0\n";
        for (unsigned k = 0; k < K; ++k) {
            const rig_param_def_t *d = &rig_param_table[rig_params_find(keys[k])];
            char line[96];
            snprintf(line, sizeof line, "%s = %.10g\n", d->key, (mask >> k) & 1u ? d->max : d->min);
            strcat(text, line);
        }
        rig_coeffs_t c;
        char err[RIG_PARAMS_ERR_LEN];
        if (convert(text, &c, err) != 0) {
            fail_msg("accepted corner refused: %s\n%s", err, text);
        }
        /* free response from a displaced spool and a moving, deflected mass:
         * it must decay (down to a rounding limit cycle far below 1e-3) */
        rig_valve_t v;
        rig_actuator_t a;
        rig_valve_init(&v);
        rig_actuator_init(&a, &c.act);
        v.x_q29 = RIG_Q29_ONE / 2;
        v.w_q29 = RIG_Q29_ONE / 4;
        a.v_q16 = 100 * RIG_Q16_ONE;
        a.d_q22 = c.act.oil_on ? (1 << 22) : 0;
        const uint32_t steps = 10u * c.rate_hz * c.substeps; /* 10 s: > 12 slowest decay times */
        int32_t peak_v = 0;
        for (uint32_t i = 0; i < steps; ++i) {
            rig_actuator_step(&a, &c.act, &v, 0);
            rig_valve_step(&v, &c.valve, 0);
            peak_v = abs(a.v_q16) > peak_v ? abs(a.v_q16) : peak_v;
        }
        /* each state below 1e-3 of its initial scale (0.5 spool, 100 mm/s, 1 mm) */
        if (!(abs(v.x_q29) <= 268435 && abs(v.w_q29) <= 268435 && abs(a.v_q16) <= 6554 &&
              abs(a.d_q22) <= 4194 && abs(a.wd_q22) <= 4194 && peak_v < RIG_STATE_BOUND)) {
            fail_msg("no decay at corner %u: xs %d ws %d v %d d %d wd %d\n%s", mask, v.x_q29,
                     v.w_q29, a.v_q16, a.d_q22, a.wd_q22, text);
        }
        ++checked;
    }
    assert_int_equal(checked, 1u << K);
}

/* ------------------------------------------------------------ limits --- */

static void test_limits_layers(void **state)
{
    (void)state;
    rig_coeffs_t c = coeffs("actuator.stroke_mm = 200\nlimits.stroke_mm = 150\n");
    assert_int_equal(c.limits.stroke_mm_q16, 150 * RIG_Q16_ONE);
    assert_int_equal(c.limits.half_stroke_mm_q16, 75 * RIG_Q16_ONE);
    /* default drive-velocity limit: twice the 4500 mm/s full-spool velocity */
    assert_int_equal(c.limits.velocity_mm_s_q16, 9000 * RIG_Q16_ONE);
    assert_int_equal(c.limits.step_max_mm_q16, (int32_t)lrint(9.0 * 65536.0));
    /* the ceiling of run-time writes is the plant file's limits, not the actuator's */
    assert_int_equal(c.plant_limits.stroke_mm_q16, 150 * RIG_Q16_ONE);
    /* lower: fine; above the plant file's limit: refused and unchanged */
    assert_int_equal(rig_coeffs_set_limits(&c, 100 * RIG_Q16_ONE, 1000 * RIG_Q16_ONE, 100000),
                     RIG_OK);
    assert_int_equal(c.limits.half_stroke_mm_q16, 50 * RIG_Q16_ONE);
    assert_int_equal(rig_coeffs_set_limits(&c, 151 * RIG_Q16_ONE, 1000 * RIG_Q16_ONE, 100000),
                     RIG_ERR_ABOVE_PLANT); /* within the actuator's 200 mm */
    assert_int_equal(c.limits.half_stroke_mm_q16, 50 * RIG_Q16_ONE);
    /* back up to the plant file's values (velocity: the 9000 mm/s default) */
    assert_int_equal(rig_coeffs_set_limits(&c, 150 * RIG_Q16_ONE, 9000 * RIG_Q16_ONE, 10000000),
                     RIG_OK);
    assert_int_equal(rig_coeffs_set_limits(&c, 150 * RIG_Q16_ONE, 9001 * RIG_Q16_ONE, 10000000),
                     RIG_ERR_ABOVE_PLANT);
    assert_int_equal(rig_coeffs_set_limits(&c, 150 * RIG_Q16_ONE, 9000 * RIG_Q16_ONE, 10000001),
                     RIG_ERR_ABOVE_PLANT);
    assert_int_equal(rig_coeffs_set_limits(&c, 100 * RIG_Q16_ONE, 5000 * RIG_Q16_ONE, 100000),
                     RIG_OK);
    assert_int_equal(rig_coeffs_set_limits(&c, 100 * RIG_Q16_ONE,
                                           (RIG_HARD_VELOCITY_MM_S + 1) * RIG_Q16_ONE, 100000),
                     RIG_ERR_ABOVE_HARD);
    assert_int_equal(c.limits.stroke_mm_q16, 100 * RIG_Q16_ONE);
    assert_int_equal(rig_coeffs_set_limits(&c, 0, 1000 * RIG_Q16_ONE, 100000), RIG_ERR_RANGE);
    /* the hard limits hold even against a ceiling that is too generous */
    rig_limits_t huge;
    rig_limits_hard(&huge, 1000u);
    huge.stroke_mm_q16 = INT32_MAX;
    rig_limits_t l;
    assert_int_equal(
        rig_limits_set(&l, (RIG_HARD_STROKE_MM + 1) * RIG_Q16_ONE, RIG_Q16_ONE, 1, 1000u, &huge),
        RIG_ERR_ABOVE_HARD);
    assert_int_equal(
        rig_limits_set(&l, RIG_Q16_ONE, RIG_Q16_ONE, RIG_HARD_ACCEL_MM_S2 + 1, 1000u, NULL),
        RIG_ERR_ABOVE_HARD);
    /* plant file: software limit above the plant names the key and line */
    char err[RIG_PARAMS_ERR_LEN];
    rig_coeffs_t c2;
    assert_int_equal(convert("actuator.stroke_mm = 100\n\nlimits.stroke_mm = 120\n", &c2, err), -1);
    assert_non_null(strstr(err, "limits.stroke_mm"));
    assert_non_null(strstr(err, "test.ini:3"));
    /* a software velocity limit above the plant's speed is fine, up to the hard limit */
    rig_coeffs_t c3 = coeffs("limits.velocity_mm_s = 6000\n");
    assert_int_equal(c3.limits.velocity_mm_s_q16, 6000 * RIG_Q16_ONE);
}

/* ------------------------------------------------------------ parser --- */

static void expect_error(const char *text, const char *key, const char *where)
{
    rig_coeffs_t c;
    char err[RIG_PARAMS_ERR_LEN] = "";
    assert_int_equal(convert(text, &c, err), -1);
    if (strstr(err, key) == NULL || strstr(err, where) == NULL) {
        fail_msg("error `%s` does not name `%s` and `%s`", err, key, where);
    }
}

static void test_parser(void **state)
{
    (void)state;
    /* missing keys take defaults; comments and blank lines ignored */
    rig_params_t p;
    char err[RIG_PARAMS_ERR_LEN];
    rig_params_defaults(&p);
    assert_int_equal(
        rig_params_parse(&p, "# a comment\n\n  controller.kp = 0.01  # tail\r\n", err, sizeof err),
        0);
    assert_true(p.v[RIG_P_KP] == 0.01);
    assert_int_equal(p.line[RIG_P_KP], 3);
    assert_true(p.v[RIG_P_RATE_HZ] == 1000.0);
    assert_int_equal(p.line[RIG_P_RATE_HZ], 0);
    expect_error("rate_hz = 1000\ncontroller.kq = 1\n", "controller.kq", "test.ini:2");
    expect_error("\n\nvalve.damping = 0.3x\n", "valve.damping", "test.ini:3");
    expect_error("valve.damping =\n", "valve.damping", "test.ini:1");
    expect_error("rate_hz = 100\n", "rate_hz", "test.ini:1");
    expect_error("rate_hz = 6000\n", "rate_hz", "test.ini:1");
    expect_error("rate_hz = 1000.5\n", "rate_hz", "test.ini:1");
    expect_error("sensor.bits = 4\n", "sensor.bits", "test.ini:1");
    expect_error("oil_column.frequency_hz = 5\n", "oil_column.frequency_hz", "test.ini:1");
    expect_error("x\n", "key = value", "test.ini:1");
    expect_error("controller.kp = 0.1\ncontroller.kp = 0.2\n", "controller.kp", "test.ini:2");
    expect_error("controller.kp = nan\n", "controller.kp", "test.ini:1");
    /* 0 = off where the table says so */
    rig_coeffs_t c = coeffs("oil_column.frequency_hz = 0\nsensor.bits = 0\n");
    assert_int_equal(c.act.oil_on, 0);
    assert_int_equal(c.sensor.lsb, 0);
    /* the shipped plants parse */
    assert_int_equal(
        rig_params_load(&p, ILCRIG_SOURCE_DIR "/hil/plants/linear.ini", err, sizeof err), 0);
    assert_int_equal(
        rig_params_load(&p, ILCRIG_SOURCE_DIR "/hil/plants/linear-damper.ini", err, sizeof err), 0);
    assert_true(p.v[RIG_P_SPEC_REB] > 0.0);
    assert_int_equal(
        rig_params_load(&p, ILCRIG_SOURCE_DIR "/hil/plants/default.ini", err, sizeof err), 0);
    assert_int_equal(
        rig_params_load(&p, ILCRIG_SOURCE_DIR "/hil/plants/damper.ini", err, sizeof err), 0);
    assert_true(p.v[RIG_P_SPEC_REB] > 0.0);
    assert_int_equal(rig_params_load(&p, "/nonexistent/plant.ini", err, sizeof err), -1);
}

static void test_table_defaults_in_range(void **state)
{
    (void)state;
    char err[RIG_PARAMS_ERR_LEN];
    for (unsigned i = 0; i < (unsigned)RIG_P_COUNT; ++i) {
        const rig_param_def_t *d = &rig_param_table[i];
        assert_true(d->min <= d->max);
        if (rig_params_check((rig_param_id_t)i, d->def, err, sizeof err) != 0) {
            fail_msg("default out of range: %s", err);
        }
        for (unsigned j = 0; j < i; ++j) {
            assert_true(strcmp(d->key, rig_param_table[j].key) != 0);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_loop_step_response),
        cmocka_unit_test(test_loop_tracks_slow_sine),
        cmocka_unit_test(test_loop_deterministic),
        cmocka_unit_test(test_loop_split_is_the_step),
        cmocka_unit_test(test_loop_holds_against_external_force),
        cmocka_unit_test(test_zoh_stable_over_ranges),
        cmocka_unit_test(test_limits_layers),
        cmocka_unit_test(test_parser),
        cmocka_unit_test(test_table_defaults_in_range),
    };
    return cmocka_run_group_tests_name("core loop", tests, NULL, NULL);
}
