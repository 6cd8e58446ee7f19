/* CMocka tests of the core's blocks: fixed-point helpers, PID-FF, servo-valve,
 * actuator (velocity limit, end stops, specimen), sensor. Coefficients come
 * from the one start-up conversion (rig_params) with keys overridden. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "rig_damper.h"
#include "rig_fixed.h"
#include "rig_loop.h"
#include "rig_coeffs.h"

static double mm(int32_t q16)
{
    return (double)q16 / 65536.0;
}
static double q30(int32_t v)
{
    return (double)v / 1073741824.0;
}
static double q29(int32_t v)
{
    return (double)v / 536870912.0;
}

/* defaults + overrides ("key", value, ..., NULL) -> coefficients */
static rig_coeffs_t coeffs_with(const char *key, ...)
{
    rig_params_t p;
    rig_coeffs_t c;
    char err[RIG_PARAMS_ERR_LEN];
    rig_params_defaults(&p);
    va_list ap;
    va_start(ap, key);
    for (const char *k = key; k != NULL; k = va_arg(ap, const char *)) {
        const int id = rig_params_find(k);
        assert_true(id >= 0);
        p.v[id] = va_arg(ap, double);
    }
    va_end(ap);
    if (rig_params_to_coeffs(&p, &c, err, sizeof err) != 0) {
        fail_msg("conversion failed: %s", err);
    }
    return c;
}

/* ------------------------------------------------------------ fixed --- */

static void test_sat_edges(void **state)
{
    (void)state;
    assert_int_equal(rig_sat_s32((int64_t)INT32_MAX + 1), INT32_MAX);
    assert_int_equal(rig_sat_s32(INT64_MAX), INT32_MAX);
    assert_int_equal(rig_sat_s32((int64_t)INT32_MIN - 1), INT32_MIN);
    assert_int_equal(rig_sat_s32(INT64_MIN), INT32_MIN);
    assert_int_equal(rig_sat_s32(-5), -5);
    assert_int_equal(rig_add_sat(INT32_MAX, 1), INT32_MAX);
    assert_int_equal(rig_add_sat(INT32_MIN, -1), INT32_MIN);
    assert_int_equal(rig_sub_sat(INT32_MIN, 1), INT32_MIN);
    assert_int_equal(rig_sub_sat(INT32_MAX, -1), INT32_MAX);
    assert_int_equal(rig_sub_sat(3, 5), -2);
}

static void test_rounding(void **state)
{
    (void)state;
    /* ties away from zero, symmetric */
    assert_int_equal(rig_rshift_round(3, 1), 2);   /* 1.5 -> 2 */
    assert_int_equal(rig_rshift_round(-3, 1), -2); /* -1.5 -> -2 */
    assert_int_equal(rig_rshift_round(5, 2), 1);   /* 1.25 -> 1 */
    assert_int_equal(rig_rshift_round(-5, 2), -1);
    assert_int_equal(rig_rshift_round(-7, 2), -2); /* -1.75 -> -2 */
    assert_int_equal(rig_rshift_round(-1, 1), -1); /* -0.5 -> -1 */
    assert_int_equal(rig_rshift_round(1, 1), 1);
    assert_int_equal(rig_rshift_round(-1, 2), 0); /* -0.25 -> 0 */
    /* the extremes: no overflow, exact */
    assert_true(rig_rshift_round(INT64_MIN, 62) == -2);
    assert_true(rig_rshift_round(INT64_MAX, 62) == 2);
    assert_true(rig_rshift_round(INT64_MIN, 1) == INT64_MIN / 2);
    /* products */
    assert_int_equal(rig_mul_q(RIG_Q30_ONE / 2, RIG_Q16_ONE * 3, 30), RIG_Q16_ONE * 3 / 2);
    assert_int_equal(rig_mul_q(-RIG_Q30_ONE / 2, RIG_Q16_ONE * 3, 30), -RIG_Q16_ONE * 3 / 2);
    assert_int_equal(rig_mul_q(INT32_MIN, INT32_MIN, 0), INT32_MAX); /* 2^62 saturates */
    assert_int_equal(rig_mul_q(INT32_MIN, INT32_MIN, 31), INT32_MAX);
    assert_int_equal(rig_mul_q(INT32_MIN, INT32_MAX, 31), INT32_MIN + 1);
}

static void test_floor_div_and_counter(void **state)
{
    (void)state;
    assert_true(rig_floor_div(7, 2) == 3);
    assert_true(rig_floor_div(-7, 2) == -4);
    assert_true(rig_floor_div(-8, 2) == -4);
    assert_true(rig_floor_div(0, 5) == 0);
    uint32_t n = UINT32_MAX - 1u;
    rig_count(&n);
    rig_count(&n);
    rig_count(&n);
    assert_true(n == UINT32_MAX); /* saturates, never wraps */
}

/* -------------------------------------------------------------- pid --- */

static void test_pid_p_and_ff_exact(void **state)
{
    (void)state;
    rig_coeffs_t c = coeffs_with("controller.kp", 0.01, "controller.kff", 0.0, NULL);
    rig_pid_t pid;
    rig_pid_init(&pid, 0, 0);
    /* 10 mm error -> 0.1 valve command */
    const int32_t u = rig_pid_step(&pid, &c.pid, 10 * RIG_Q16_ONE, 0);
    assert_true(fabs(q30(u) - 0.1) < 1e-6);
    /* feed-forward only: ideal kff, ramp of 450 mm/s -> 0.1 valve command */
    c = coeffs_with("controller.kp", 0.0, "controller.kff", 1.0, NULL);
    rig_pid_init(&pid, 0, 0);
    int32_t r = 0;
    int32_t uf = 0;
    for (int i = 0; i < 10; ++i) {
        r += (int32_t)lrint(0.45 * 65536.0); /* 0.45 mm per 1 ms tick */
        uf = rig_pid_step(&pid, &c.pid, r, r);
    }
    assert_true(fabs(q30(uf) - 0.1) < 1e-4);
}

static void test_pid_clamp(void **state)
{
    (void)state;
    rig_coeffs_t c = coeffs_with("controller.kp", 1.0, "controller.output_limit", 0.5, NULL);
    rig_pid_t pid;
    rig_pid_init(&pid, 0, 0);
    int32_t u = rig_pid_step(&pid, &c.pid, 100 * RIG_Q16_ONE, 0);
    assert_int_equal(u, RIG_Q30_ONE / 2);
    u = rig_pid_step(&pid, &c.pid, -100 * RIG_Q16_ONE, 0);
    assert_int_equal(u, -RIG_Q30_ONE / 2);
    assert_int_equal(pid.clamp_hits, 2);
    /* extreme inputs: still within the limit, no overflow */
    u = rig_pid_step(&pid, &c.pid, INT32_MAX, INT32_MIN);
    assert_int_equal(u, RIG_Q30_ONE / 2);
    assert_int_equal(pid.clamp_hits, 3);
}

static void test_pid_anti_windup(void **state)
{
    (void)state;
    rig_coeffs_t c =
        coeffs_with("controller.kp", 0.01, "controller.ki", 0.4, "controller.kff", 0.0, NULL);
    rig_pid_t pid;
    rig_pid_init(&pid, 0, 0);
    /* 500 mm error for 2 s: the output is clamped nearly the whole time */
    for (int i = 0; i < 2000; ++i) {
        (void)rig_pid_step(&pid, &c.pid, 500 * RIG_Q16_ONE, 0);
    }
    assert_true(pid.windup_holds > 1900u);
    /* integrator bounded by the output limit */
    assert_true(pid.i_q46 <= ((int64_t)RIG_Q30_ONE << 16));
    /* error reverses: with windup the output would stay +1 for a long time;
     * with anti-windup it leaves the clamp within a few ticks */
    int ticks = 0;
    int32_t u = RIG_Q30_ONE;
    while (u > 0 && ticks < 10000) {
        u = rig_pid_step(&pid, &c.pid, -50 * RIG_Q16_ONE, 0);
        ++ticks;
    }
    assert_true(ticks < 200);
}

static void test_pid_integrator_removes_offset(void **state)
{
    (void)state;
    rig_coeffs_t c =
        coeffs_with("controller.kp", 0.0, "controller.ki", 0.1, "controller.kff", 0.0, NULL);
    rig_pid_t pid;
    rig_pid_init(&pid, 0, 0);
    int32_t u = 0;
    for (int i = 0; i < 1000; ++i) { /* 1 s of 1 mm error: I = ki*e*t = 0.1 */
        u = rig_pid_step(&pid, &c.pid, RIG_Q16_ONE, 0);
    }
    assert_true(fabs(q30(u) - 0.1) < 1e-4);
}

static void test_pid_derivative_on_measurement(void **state)
{
    (void)state;
    rig_coeffs_t c =
        coeffs_with("controller.kp", 0.0, "controller.kd", 0.001, "controller.kff", 0.0, NULL);
    rig_pid_t pid;
    rig_pid_init(&pid, 0, 0);
    /* measurement rising at 100 mm/s, reference constant: u -> -kd*100 = -0.1 */
    int32_t u = 0;
    for (int i = 1; i <= 200; ++i) {
        u = rig_pid_step(&pid, &c.pid, 0, (int32_t)lrint(0.1 * 65536.0 * i));
    }
    assert_true(fabs(q30(u) + 0.1) < 1e-3);
    /* a reference step alone gives no derivative kick */
    rig_pid_init(&pid, 0, 0);
    u = rig_pid_step(&pid, &c.pid, 50 * RIG_Q16_ONE, 0);
    assert_int_equal(u, 0);
}

static void test_pid_gains_integer_helper(void **state)
{
    (void)state;
    rig_coeffs_t c = coeffs_with(NULL);
    rig_pid_gains_t g = c.gains;
    rig_pid_coeffs_t pc;
    assert_int_equal(rig_pid_gains_to_coeffs(&g, c.rate_hz, c.v_max_um_s, &pc), RIG_OK);
    assert_memory_equal(&pc, &c.pid, sizeof pc);
    /* run-time change through the loop helper, integer only */
    g.kp_n = 5600000; /* 0.0056 per mm */
    assert_int_equal(rig_coeffs_set_gains(&c, &g), RIG_OK);
    assert_int_equal(c.pid.kp_q24, (int32_t)lrint(0.0056 * 16777216.0));
    /* out of range: refused, coefficients unchanged */
    rig_pid_gains_t bad = g;
    bad.kp_n = 200LL * 1000000000LL; /* 200 per mm does not fit Q8.24 */
    assert_int_equal(rig_coeffs_set_gains(&c, &bad), RIG_ERR_RANGE);
    assert_int_equal(c.pid.kp_q24, (int32_t)lrint(0.0056 * 16777216.0));
    bad = g;
    bad.out_limit_n = 2000000000LL; /* 2x full command: above the hard limit */
    assert_int_equal(rig_coeffs_set_gains(&c, &bad), RIG_ERR_RANGE);
    bad = g;
    bad.kff_n = -1;
    assert_int_equal(rig_coeffs_set_gains(&c, &bad), RIG_ERR_RANGE);
}

/* ------------------------------------------------------------ valve --- */

static void valve_run(const rig_coeffs_t *c, int32_t u, int n, double *peak, int *peak_at,
                      double *last)
{
    rig_valve_t v;
    rig_valve_init(&v);
    *peak = 0.0;
    *peak_at = 0;
    for (int i = 0; i < n; ++i) {
        rig_valve_step(&v, &c->valve, u);
        if (q29(v.x_q29) > *peak) {
            *peak = q29(v.x_q29);
            *peak_at = i + 1;
        }
    }
    *last = q29(v.x_q29);
}

static void test_valve_dc_gain(void **state)
{
    (void)state;
    rig_coeffs_t c = coeffs_with(NULL);
    double peak, last;
    int at;
    valve_run(&c, RIG_Q30_ONE / 2, 4000, &peak, &at, &last);
    assert_true(fabs(last - 0.5) < 1e-6);
    valve_run(&c, -RIG_Q30_ONE / 4, 4000, &peak, &at, &last);
    assert_true(fabs(last + 0.25) < 1e-6);
}

static void test_valve_frequency_and_damping(void **state)
{
    (void)state;
    const double fn = 97.0, zeta = 0.3;
    rig_coeffs_t c = coeffs_with("valve.natural_frequency_hz", fn, "valve.damping", zeta,
                                 "valve.spool_limit", 1.5, NULL);
    double peak, last;
    int at;
    valve_run(&c, RIG_Q30_ONE / 2, 400, &peak, &at, &last);
    const double wd = 2.0 * M_PI * fn * sqrt(1.0 - zeta * zeta);
    const double os = exp(-M_PI * zeta / sqrt(1.0 - zeta * zeta)); /* 0.372 */
    const double tp = M_PI / wd;                                   /* 5.44 ms */
    assert_true(fabs(peak / 0.5 - 1.0 - os) < 0.003);
    const double h = 1.0 / ((double)c.rate_hz * (double)c.substeps); /* substep, s */
    assert_true(fabs((double)at * h - tp) <= h);
}

static void test_valve_spool_limit(void **state)
{
    (void)state;
    rig_coeffs_t c = coeffs_with("valve.spool_limit", 0.8, NULL);
    rig_valve_t v;
    rig_valve_init(&v);
    for (int i = 0; i < 400; ++i) {
        rig_valve_step(&v, &c.valve, RIG_Q30_ONE);
        assert_true(v.x_q29 <= c.valve.spool_limit_q29);
    }
    assert_int_equal(v.x_q29, c.valve.spool_limit_q29);
    assert_true(v.limit_hits > 300u);
    for (int i = 0; i < 400; ++i) {
        rig_valve_step(&v, &c.valve, -RIG_Q30_ONE);
        assert_true(v.x_q29 >= -c.valve.spool_limit_q29);
    }
    assert_int_equal(v.x_q29, -c.valve.spool_limit_q29);
}

/* --------------------------------------------------------- actuator --- */

static void plant_run(const rig_coeffs_t *c, rig_valve_t *v, rig_actuator_t *a, int32_t u, int n)
{
    for (int i = 0; i < n; ++i) {
        rig_actuator_step(a, &c->act, v, u);
        rig_valve_step(v, &c->valve, u);
    }
}

static void test_actuator_velocity_limit(void **state)
{
    (void)state;
    rig_coeffs_t c = coeffs_with("actuator.end_stops", 0.0, "actuator.stroke_mm", 1000.0, NULL);
    rig_valve_t v;
    rig_actuator_t a;
    rig_valve_init(&v);
    rig_actuator_init(&a, &c.act);
    plant_run(&c, &v, &a, RIG_Q30_ONE, 200); /* 50 ms at full command */
    assert_true(fabs(mm(a.v_q16) - 4500.0) < 0.5);
    plant_run(&c, &v, &a, -RIG_Q30_ONE / 2, 400);
    assert_true(fabs(mm(a.v_q16) + 2250.0) < 0.5);
}

static void test_actuator_end_stops(void **state)
{
    (void)state;
    rig_coeffs_t c = coeffs_with(NULL);
    rig_valve_t v;
    rig_actuator_t a;
    rig_valve_init(&v);
    rig_actuator_init(&a, &c.act);
    for (int i = 0; i < 4000; ++i) { /* 1 s at full command: 4.5 m of travel asked */
        plant_run(&c, &v, &a, RIG_Q30_ONE, 1);
        assert_true(a.x_q16 <= c.act.half_stroke_q16);
    }
    assert_int_equal(a.x_q16, c.act.half_stroke_q16);
    assert_int_equal(a.v_q16, 0);
    assert_true(a.end_stop_hits > 3000u);
    for (int i = 0; i < 4000; ++i) {
        plant_run(&c, &v, &a, -RIG_Q30_ONE, 1);
        assert_true(a.x_q16 >= -c.act.half_stroke_q16);
    }
    assert_int_equal(a.x_q16, -c.act.half_stroke_q16);
    /* with the oil column the mass stays within the stops too */
    c = coeffs_with("oil_column.frequency_hz", 50.0, "oil_column.damping", 0.05, NULL);
    rig_valve_init(&v);
    rig_actuator_init(&a, &c.act);
    for (int i = 0; i < 4000; ++i) {
        plant_run(&c, &v, &a, RIG_Q30_ONE, 1);
        assert_true(rig_actuator_pos_q16(&a, &c.act) <= c.act.half_stroke_q16);
    }
    /* end stops off: it travels past */
    c = coeffs_with("actuator.end_stops", 0.0, NULL);
    rig_valve_init(&v);
    rig_actuator_init(&a, &c.act);
    plant_run(&c, &v, &a, RIG_Q30_ONE, 200);
    assert_true(a.x_q16 > c.act.half_stroke_q16);
}

static void test_specimen_force_sign(void **state)
{
    (void)state;
    rig_coeffs_t c =
        coeffs_with("specimen.compression_n_s_m", 1500.0, "specimen.rebound_n_s_m", 4000.0,
                    "specimen.blowoff_mm_s", 300.0, "specimen.blowoff_ratio", 0.3, NULL);
    const double f_c = (double)rig_actuator_specimen_force_q16(&c.act, 100 * RIG_Q16_ONE) / 65536.0;
    const double f_r =
        (double)rig_actuator_specimen_force_q16(&c.act, -100 * RIG_Q16_ONE) / 65536.0;
    assert_true(fabs(f_c + 150.0) < 0.01); /* 1500 N s/m * 0.1 m/s, opposing */
    assert_true(fabs(f_r - 400.0) < 0.01);
    /* above the knee the slope is 30 % */
    const double f_500 =
        (double)rig_actuator_specimen_force_q16(&c.act, 500 * RIG_Q16_ONE) / 65536.0;
    assert_true(fabs(f_500 + (450.0 + 0.3 * 1500.0 * 0.2)) < 0.01);
    assert_true(rig_actuator_specimen_force_q16(&c.act, 0) == 0);
    /* effect on the motion: the damper slows the actuator, more in rebound */
    rig_coeffs_t c0 = coeffs_with("actuator.end_stops", 0.0, NULL);
    c.act.end_stops_on = 0u;
    double vel[2][2];
    for (int k = 0; k < 2; ++k) {
        const rig_coeffs_t *cc = k ? &c : &c0;
        for (int s = 0; s < 2; ++s) {
            rig_valve_t v;
            rig_actuator_t a;
            rig_valve_init(&v);
            rig_actuator_init(&a, &c.act);
            plant_run(cc, &v, &a, s ? -RIG_Q30_ONE / 20 : RIG_Q30_ONE / 20, 400);
            vel[k][s] = fabs(mm(a.v_q16));
        }
    }
    assert_true(fabs(vel[0][0] - 225.0) < 0.1);
    /* steady v = v0 / (1 + c tau / M): 1500*0.3e-3/50 = 0.9 %, 4000: 2.4 % */
    assert_true(fabs(vel[1][0] - 225.0 / (1.0 + 1500.0 * 0.3e-3 / 50.0)) < 0.3);
    assert_true(fabs(vel[1][1] - 225.0 / (1.0 + 4000.0 * 0.3e-3 / 50.0)) < 0.3);
}

/* A held external force on the linear actuator (rig_actuator.h, EXTERNAL
 * FORCE), the valve held at a fixed spool x_s (at rest: w_s = 0, u = x_s).
 * Eq. 5 with the force, v' = (v_max x_s - v)/tau + F/M, from rest:
 *   v(t) = v_inf (1 - e^(-t/tau)),  x(t) = v_inf (t - tau (1 - e^(-t/tau))),
 *   v_inf = v_max x_s + 1000 F tau / M  (mm/s; F in N, M in kg, tau in s).
 * Bounds, in LSB of Q16.16: each substep rounds v twice (its row, the force
 * term; 1 LSB) and the error so far decays by e^(-h/tau), so |e_v| <= (1 +
 * 0.1) / (1 - e^(-h/tau)) (0.1 for the coefficients' own rounding, < 2^-29
 * of each term); x adds its two roundings and a share of e_v of tau (1 -
 * e^(-h/tau)) < 0.01 per substep: |e_x| <= 1.1 n after n substeps. */
static void force_vs_eq5(double tau_ms, double f_n, double oil_hz)
{
    const rig_coeffs_t c =
        coeffs_with("actuator.time_constant_ms", tau_ms, "actuator.end_stops", 0.0,
                    "specimen.compression_n_s_m", 0.0, "oil_column.frequency_hz", oil_hz, NULL);
    const int32_t u = RIG_Q30_ONE / 8;
    const double xs = 0.125, tau = tau_ms * 1e-3, mass = 50.0, vmax = 4500.0;
    const double h = 1.0 / (c.rate_hz * (double)c.substeps);
    const double v_inf = vmax * xs + 1000.0 * f_n * tau / mass;
    const double bound_v = 1.1 / -expm1(-h / tau);
    rig_valve_t valve;
    rig_valve_init(&valve);
    valve.x_q29 = RIG_Q29_ONE / 8; /* at rest at u */
    rig_actuator_t a;
    rig_actuator_init(&a, &c.act);
    int64_t bu[4];
    rig_actuator_input(&c.act, u, bu);
    const int32_t f_q8 = (int32_t)lrint(f_n * 256.0);
    double worst_v = 0.0, worst_x = 0.0;
    const unsigned n = 400u; /* 0.2 s: 40 (5 ms) and 667 (0.3 ms) time constants */
    for (unsigned k = 1; k <= n; ++k) {
        rig_actuator_step_bu(&a, &c.act, &valve, bu, f_q8);
        const double t = k * h, e = -expm1(-t / tau);
        const double ev = fabs(a.v_q16 - v_inf * e * 65536.0);
        const double ex = fabs(a.x_q16 - v_inf * (t - tau * e) * 65536.0);
        worst_v = fmax(worst_v, ev);
        worst_x = fmax(worst_x, ex / (1.1 * k));
        if (ev > bound_v || ex > 1.1 * k) {
            fail_msg("tau %g ms, F %g N, substep %u: v %.6f mm/s (eq. 5 %.6f), x %.6f mm "
                     "(eq. 5 %.6f)",
                     tau_ms, f_n, k, mm(a.v_q16), v_inf * e, mm(a.x_q16), v_inf * (t - tau * e));
        }
    }
    print_message(
        "external force %+g N, tau %g ms, oil %g Hz: v_inf %.3f mm/s, max |e_v| %.2f LSB (bound "
        "%.1f), max |e_x| %.3f of its bound\n",
        f_n, tau_ms, oil_hz, v_inf, worst_v, bound_v, worst_x);
    /* the force's share of v is far above the bound: a force lost or of the
     * wrong sign fails above */
    assert_true(fabs(1000.0 * f_n * tau / mass) * -expm1(-(double)n * h / tau) * 65536.0 >
                100.0 * bound_v);
}

static void test_actuator_external_force(void **state)
{
    (void)state;
    force_vs_eq5(0.3, 2000.0, 0.0);  /* the default plant: 12 mm/s from 2 kN */
    force_vs_eq5(5.0, 2000.0, 0.0);  /* 200 mm/s, over several substeps */
    force_vs_eq5(5.0, -3000.0, 0.0); /* against the motion: 562.5 - 300 mm/s */
    force_vs_eq5(20.0, 500.0, 0.0);  /* tau > h by 40 */
    /* with the oil column the piston's v and x take the force the same way
     * (the oil-column shortcut, rig_actuator.h) */
    force_vs_eq5(5.0, 2000.0, 300.0);
}

/* ----------------------------------------------------------- sensor --- */

static void test_sensor_quantisation_and_noise(void **state)
{
    (void)state;
    rig_coeffs_t c = coeffs_with("sensor.bits", 12.0, "sensor.noise_um_rms", 0.0, NULL);
    const int32_t lsb = c.sensor.lsb; /* 250/4096 mm */
    assert_true(abs(lsb - (int32_t)lrint(250.0 / 4096.0 * 65536.0)) <= 1);
    for (int32_t x = -5 * RIG_Q16_ONE; x < 5 * RIG_Q16_ONE; x += 997) {
        const int32_t m = rig_sensor_read(&c.sensor, 0u, x);
        assert_true(abs(m - x) <= lsb / 2 + 1);
        assert_true((m + c.sensor.origin) % lsb == 0);
    }
    /* noise: rms as configured, zero mean, deterministic in (seed, tick) */
    c = coeffs_with("sensor.bits", 0.0, "sensor.noise_um_rms", 20.0, "sensor.seed", 7.0, NULL);
    double s1 = 0.0, s2 = 0.0;
    const int n = 100000;
    for (int i = 0; i < n; ++i) {
        const double e = mm(rig_sensor_noise(&c.sensor, (uint32_t)i));
        s1 += e;
        s2 += e * e;
    }
    assert_true(fabs(sqrt(s2 / n) - 0.020) < 0.0004);
    assert_true(fabs(s1 / n) < 0.0004);
    assert_int_equal(rig_sensor_noise(&c.sensor, 1234u), rig_sensor_noise(&c.sensor, 1234u));
    rig_coeffs_t c2 = c;
    c2.sensor.seed = 8u;
    int same = 0;
    for (uint32_t i = 0; i < 100u; ++i) {
        same += rig_sensor_noise(&c.sensor, i) == rig_sensor_noise(&c2.sensor, i);
    }
    assert_true(same < 10);
}

/* The damper's slope above the knee: rig_damper_scale_q30 is
 * rig_rshift_round(x r, 30) wherever that product fits, and exact (against
 * double, exact below 2^53) where it would not: the plant file's largest damper,
 * 1e5 N s/m (100 N/(mm/s)), at 2^30 mm/s Q16.16 (16 m/s) above a 10 mm/s knee
 * overflowed int64 before (UBSan). */
static void test_damper_slope_without_overflow(void **state)
{
    (void)state;
    uint64_t z = 88172645463325252ULL;
    for (int k = 0; k < 200000; ++k) {
        z ^= z << 13;
        z ^= z >> 7;
        z ^= z << 17;
        const int64_t x = (int64_t)(z >> 31) - ((int64_t)1 << 32); /* |x| < 2^33: x r < 2^63 */
        const int32_t r = (int32_t)((z & 0x7FFFFFFFu) % ((1u << 30) + 1u));
        assert_true(rig_damper_scale_q30(x, r) == rig_rshift_round(x * r, 30));
    }
    const rig_damper_coeffs_t d = { { 100 << 16, 100 << 16 }, 1 << 30, 10 << 16 };
    for (int32_t v = (int32_t)1 << 20; v > 0 && v < INT32_MAX / 2; v *= 2) {
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            const int32_t vs = sgn * (v + 12345);
            /* ratio 1: the law is c v throughout; c v < 2^53 is exact in double */
            const double want = round((double)d.c_q16[0] * (double)vs / 65536.0);
            const int64_t got = rig_damper_force_q16(&d, vs);
            assert_true(fabs((double)got - want) <= 1.0);
        }
    }
    const int64_t big = (int64_t)1 << 50; /* beyond the plain product's range */
    assert_true(rig_damper_scale_q30(big, 1 << 29) == big / 2);
    assert_true(rig_damper_scale_q30(-big - 1, 3 << 28) == -(((big + 1) * 3 + 2) / 4));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sat_edges),
        cmocka_unit_test(test_damper_slope_without_overflow),
        cmocka_unit_test(test_rounding),
        cmocka_unit_test(test_floor_div_and_counter),
        cmocka_unit_test(test_pid_p_and_ff_exact),
        cmocka_unit_test(test_pid_clamp),
        cmocka_unit_test(test_pid_anti_windup),
        cmocka_unit_test(test_pid_integrator_removes_offset),
        cmocka_unit_test(test_pid_derivative_on_measurement),
        cmocka_unit_test(test_pid_gains_integer_helper),
        cmocka_unit_test(test_valve_dc_gain),
        cmocka_unit_test(test_valve_frequency_and_damping),
        cmocka_unit_test(test_valve_spool_limit),
        cmocka_unit_test(test_actuator_velocity_limit),
        cmocka_unit_test(test_actuator_end_stops),
        cmocka_unit_test(test_specimen_force_sign),
        cmocka_unit_test(test_actuator_external_force),
        cmocka_unit_test(test_sensor_quantisation_and_noise),
    };
    return cmocka_run_group_tests_name("core blocks", tests, NULL, NULL);
}
