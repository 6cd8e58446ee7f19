/* CMocka tests of the hydraulic actuator, one effect at a time, against
 * closed forms worked out here from the plant values (not from the
 * conversion): the fixed-point square root, steady velocities by the orifice
 * law, the oil-column frequency over the stroke, friction break-away, energy
 * with the valve shut, the pressure limits, the load cell, the substep rule
 * and the conversion's refusals. Also a seeded sweep of random plants
 * through an aggressive drive (no overflow, no UB under the sanitizer build,
 * states bounded). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "rig_coeffs.h"
#include "rig_fixed.h"
#include "rig_hyd_phys.h"
#include "rig_loop.h"

#define PI     3.14159265358979323846
#define Q30    1073741824.0
#define Q29    536870912.0
#define Q16    65536.0
#define MTS850 ILCRIG_SOURCE_DIR "/hil/plants/mts850.ini"

static rig_params_t g_p; /* the plant of the last coeffs_from() */

/* A plant file plus extra lines -> coefficients (fails the test on error). */
static rig_coeffs_t coeffs_from(const char *path, const char *extra)
{
    static rig_coeffs_t c;
    char err[RIG_PARAMS_ERR_LEN];
    if (rig_params_load(&g_p, path, err, sizeof err) != 0 ||
        rig_params_parse(&g_p, extra, err, sizeof err) != 0 ||
        rig_params_to_coeffs(&g_p, &c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    return c;
}

static double key(const char *k)
{
    return g_p.v[rig_params_find(k)];
}

/* Areas (m^2), per-land velocity Vq1 (mm/s), B, forces, of g_p, by hand. */
typedef struct {
    double a1, a2, dps, vq1, vq2, b, f1, f2, l1, l2, mass, beta, v0, half;
} hand_t;

static hand_t hand(void)
{
    hand_t h;
    const double bore = key("actuator.bore_mm") / 1000.0, rod = key("actuator.rod_mm") / 1000.0;
    h.a2 = PI / 4.0 * (bore * bore - rod * rod);
    h.a1 = h.a2 / key("actuator.area_ratio");
    h.dps = (key("hydraulics.supply_bar") - key("hydraulics.return_bar")) * 1e5;
    const double k =
        key("valve.rated_flow_l_min") / 60000.0 / sqrt(key("valve.rated_drop_bar") * 1e5 / 2.0);
    h.vq1 = 1000.0 * k * sqrt(h.dps) / h.a1;
    h.vq2 = 1000.0 * k * sqrt(h.dps) / h.a2;
    h.beta = key("hydraulics.bulk_modulus_mpa") * 1e6;
    h.b = h.beta / h.dps;
    h.f1 = h.a1 * h.dps;
    h.f2 = h.a2 * h.dps;
    h.v0 = key("actuator.hose_volume_cm3") * 1e-6;
    h.half = key("actuator.stroke_mm") / 2.0;
    h.l1 = 1000.0 * h.v0 / h.a1 + h.half;
    h.l2 = 1000.0 * h.v0 / h.a2 + h.half;
    h.mass = key("actuator.moving_mass_kg");
    return h;
}

/* n substeps of the actuator with the spool held at xs. */
static void hold(rig_actuator_t *a, const rig_coeffs_t *c, double xs, unsigned n)
{
    const int32_t s = (int32_t)lrint(xs * Q29);
    for (unsigned i = 0; i < n; ++i) {
        rig_actuator_hyd_step(a, &c->act, s, s, 0);
    }
}

/* ---------------------------------------------------------- square root --- */

static void test_sqrt_q30(void **state)
{
    (void)state;
    double worst = 0.0, worst_r = 0.0;
    for (int64_t y = (int64_t)1 << 17; y <= ((int64_t)1 << 30); y += 997) {
        int32_t s, r;
        rig_sqrt_q30((int32_t)y, &s, &r);
        const double e = sqrt((double)y / Q30);
        worst = fmax(worst, fabs((double)s - e * Q30));
        worst_r = fmax(worst_r, fabs((double)r / 16777216.0 * e - 1.0));
    }
    int32_t s, r;
    rig_sqrt_q30(RIG_Q30_ONE, &s, &r);
    assert_int_equal(s, RIG_Q30_ONE);
    assert_int_equal(r, 1 << 24);
    print_message("sqrt_q30 over [2^-13, 1]: max error %.2f LSB of Q1.30, 1/sqrt %.2g relative\n",
                  worst, worst_r);
    assert_true(worst <= 8.0);
    assert_true(worst_r <= 1e-7);
}

/* ------------------------------------------------------ steady velocity --- */

/* Double-rod actuator, friction and leakage off, spool held: the steady
 * velocity against a viscous load c (N per mm/s) is v = Vq a s with
 * 2 F1 s^2 + c Vq a s - F1 = 0 (both lands see the same drop). */
static void test_steady_velocity_orifice_law(void **state)
{
    (void)state;
    static const double openings[] = { 0.1, 0.5, 1.0 };
    static const double loads[] = { 0.0, 1.5, 4.0 }; /* N per mm/s */
    for (size_t i = 0; i < 3u; ++i) {
        for (size_t j = 0; j < 3u; ++j) {
            char extra[256];
            snprintf(
                extra, sizeof extra,
                "friction.coulomb_n = 0\nfriction.breakaway_n = 0\nfriction.viscous_n_s_m = 0\n"
                "actuator.leakage_l_min_bar = 0\nhydraulics.return_bar = 0\n"
                "actuator.end_stops = 0\nspecimen.compression_n_s_m = %g\n"
                "specimen.rebound_n_s_m = %g\n",
                loads[j] * 1000.0, loads[j] * 1000.0);
            const rig_coeffs_t c = coeffs_from(MTS850, extra);
            const hand_t h = hand();
            for (int sign = -1; sign <= 1; sign += 2) {
                rig_actuator_t a;
                rig_actuator_init(&a, &c.act);
                hold(&a, &c, sign * openings[i], 20000u); /* 2.5 s */
                const double qa = h.vq1 * openings[i], cl = loads[j];
                const double s =
                    (-cl * qa + sqrt(cl * cl * qa * qa + 8.0 * h.f1 * h.f1)) / (4.0 * h.f1);
                const double want = sign * qa * s;
                const double got = a.v_q16 / Q16;
                if (fabs(got - want) > 1e-4 * fabs(want) + 0.01) {
                    fail_msg("opening %g load %g: v %.4f mm/s, orifice law %.4f",
                             sign * openings[i], cl, got, want);
                }
            }
        }
    }
}

/* Single-rod actuator, no load, p_r = 0: extending v = Vq1 a / sqrt(1 + alpha^3),
 * retracting v = Vq1 a sqrt(alpha / (1 + alpha^3)) (rig_capacity.h). */
static void test_steady_velocity_single_rod(void **state)
{
    (void)state;
    const rig_coeffs_t c = coeffs_from(
        ILCRIG_SOURCE_DIR "/tests/c/plants/single-rod.ini",
        "friction.coulomb_n = 0\nfriction.breakaway_n = 0\nfriction.smoothing_mm_s = 1\n"
        "actuator.leakage_l_min_bar = 0\nhydraulics.return_bar = 0\n"
        "actuator.end_stops = 0\n");
    const hand_t h = hand();
    const double alpha = h.a2 / h.a1, k = 1.0 + alpha * alpha * alpha;
    const double want[2] = { h.vq1 * 0.5 / sqrt(k), -h.vq1 * 0.5 * sqrt(alpha / k) };
    for (int d = 0; d < 2; ++d) {
        rig_actuator_t a;
        rig_actuator_init(&a, &c.act);
        hold(&a, &c, d == 0 ? 0.5 : -0.5, 40000u);
        const double got = a.v_q16 / Q16;
        print_message("single rod, spool %+.1f: %.2f mm/s (orifice law %.2f)\n", d ? -0.5 : 0.5,
                      got, want[d]);
        assert_true(fabs(got - want[d]) <= 1e-4 * fabs(want[d]) + 0.01);
    }
    /* the float model of the ports says the same */
    rig_hyd_phys_t ph;
    char err[RIG_PARAMS_ERR_LEN];
    assert_int_equal(rig_hyd_phys(&g_p, &ph, err, sizeof err), 0);
    assert_true(fabs(rig_hyd_phys_steady_velocity(&ph, 0.5, 0.0, NULL, NULL) - want[0]) <
                1e-6 * want[0]);
}

/* ------------------------------------------------------------ oil column --- */

/* Piston held at x0 by a shut valve (zero lap), no friction, no leakage: a
 * small velocity kick rings at w^2 = beta (A1^2/V1 + A2^2/V2) / M with the
 * chamber volumes at x0 (the leapfrog's own frequency error is (w h)^2/24 <
 * 0.1 % at w h <= RIG_HYD_H_OMEGA, 0.15). */
static void oil_column_at(const char *plant, double x0)
{
    char extra[256];
    snprintf(extra, sizeof extra,
             "friction.coulomb_n = 0\nfriction.breakaway_n = 0\nfriction.viscous_n_s_m = 0\n"
             "actuator.leakage_l_min_bar = 0\nvalve.lap = 0\nactuator.end_stops = 0\n");
    const rig_coeffs_t c = coeffs_from(plant, extra);
    const hand_t h = hand();
    const double v1 = h.v0 + h.a1 * (h.half + x0) / 1000.0;
    const double v2 = h.v0 + h.a2 * (h.half - x0) / 1000.0;
    const double w = sqrt(h.beta * (h.a1 * h.a1 / v1 + h.a2 * h.a2 / v2) / h.mass);
    rig_actuator_t a;
    rig_actuator_init(&a, &c.act);
    a.x_q16 = (int32_t)lrint(x0 * Q16);
    a.v_q16 = (int32_t)lrint(2.0 * Q16); /* 2 mm/s: x moves by micrometres */
    const double hstep = 1.0 / (c.rate_hz * (double)c.substeps);
    /* upward zero crossings of v, interpolated */
    double first = -1.0, last = -1.0;
    int crossings = 0;
    int32_t prev = a.v_q16;
    for (unsigned n = 1; n < 40000u; ++n) {
        rig_actuator_hyd_step(&a, &c.act, 0, 0, 0);
        if (prev < 0 && a.v_q16 >= 0) {
            const double t = (n - 1 + (double)-prev / (double)(a.v_q16 - prev)) * hstep;
            if (first < 0.0) {
                first = t;
            } else {
                ++crossings;
            }
            last = t;
        }
        prev = a.v_q16;
    }
    assert_true(crossings >= 20);
    const double w_meas = 2.0 * PI * crossings / (last - first);
    print_message("%s x0 = %+6.1f mm: oil column %.2f Hz, analytic %.2f Hz (w h = %.3f)\n",
                  strrchr(plant, '/') + 1, x0, w_meas / (2.0 * PI), w / (2.0 * PI), w * hstep);
    assert_true(fabs(w_meas / w - 1.0) < 0.002);
}

static void test_oil_column_frequency(void **state)
{
    (void)state;
    for (double x0 = -100.0; x0 <= 100.0; x0 += 50.0) {
        oil_column_at(MTS850, x0);
        oil_column_at(ILCRIG_SOURCE_DIR "/tests/c/plants/single-rod.ini", x0);
    }
}

/* -------------------------------------------------------------- friction --- */

/* Valve slightly open into chamber 1 against a piston at rest: the pressure
 * builds; the piston creeps inside the smoothing band until the oil force
 * reaches the break-away force, then breaks free. */
static void test_friction_breakaway(void **state)
{
    (void)state;
    const rig_coeffs_t c = coeffs_from(MTS850, "actuator.leakage_l_min_bar = 0\n"
                                               "friction.breakaway_n = 300\n");
    const double fs = 300.0, band = key("friction.smoothing_mm_s");
    rig_actuator_t a;
    rig_actuator_init(&a, &c.act);
    const int32_t xs = (int32_t)lrint(0.0015 * Q29); /* ~6 mm/s of flow */
    double f_at_break = -1.0, v_stuck = 0.0;
    for (unsigned n = 0; n < 20000u && f_at_break < 0.0; ++n) {
        const double f = (double)rig_hyd_force_q8(&a.hyd, &c.act.hyd) / 256.0;
        rig_actuator_hyd_step(&a, &c.act, xs, xs, 0);
        const double v = a.v_q16 / Q16;
        if (v > band) {
            f_at_break = f;
        } else if (f < 0.95 * fs) {
            v_stuck = fmax(v_stuck, fabs(v));
        }
    }
    print_message("break-away at %.1f N (breakaway_n %.0f), creep below it %.3f mm/s (band %.1f)\n",
                  f_at_break, fs, v_stuck, band);
    assert_true(f_at_break > 0.97 * fs && f_at_break < 1.03 * fs);
    assert_true(v_stuck < band);
    /* the force law itself: break-away at rest, Coulomb + viscous far above v_s */
    const int32_t far = (int32_t)lrint(500.0 * Q16);
    const double fc = key("friction.coulomb_n"), cv = key("friction.viscous_n_s_m") / 1000.0;
    const double f_far = (double)rig_friction_force_q8(&c.act.fric, far) / 256.0;
    const double vs = key("friction.stribeck_mm_s");
    const double want = -(fc + (fs - fc) / (1.0 + (500.0 / vs) * (500.0 / vs))) - cv * 500.0;
    assert_true(fabs(f_far - want) < 0.01);
    const int32_t edge = (int32_t)lrint(band * Q16);
    const double f_edge = (double)rig_friction_force_q8(&c.act.fric, -edge) / 256.0;
    const double want_edge = fc + (fs - fc) / (1.0 + (band / vs) * (band / vs)) + cv * band;
    assert_true(fabs(f_edge - want_edge) < 0.01);
    assert_int_equal(rig_friction_force_q8(&c.act.fric, 0), 0);
}

/* ---------------------------------------------------------------- energy --- */

/* Stored energy of a chamber of the linear-beta model, J:
 * F L B (e^(P/B) - 1 - P/B) (F = A dps, L mm), whose rate is -F P v. */
static double chamber_energy(double f, double len, double b, double p)
{
    const double r = p / b;
    return f * len * b * (expm1(r) - r) * 1e-3;
}

/* Valve at null (zero lap: no supply flow), friction and leakage on, the
 * chambers charged unequally: kinetic (leapfrog form M v(n-1/2) v(n+1/2) / 2)
 * plus hydraulic energy never increases from one substep to the next. */
static void test_energy_never_increases(void **state)
{
    (void)state;
    const rig_coeffs_t c = coeffs_from(MTS850, "valve.lap = 0\nactuator.end_stops = 0\n");
    const hand_t h = hand();
    rig_actuator_t a;
    rig_actuator_init(&a, &c.act);
    a.hyd.p_q30[0] = (int32_t)lrint(0.8 * Q30);
    a.hyd.p_q30[1] = (int32_t)lrint(0.2 * Q30);
    double e_prev = HUGE_VAL, e0 = 0.0, worst = 0.0;
    unsigned rises = 0;
    for (unsigned n = 0; n < 40000u; ++n) {
        /* E_n = M v(n-1/2) v(n+1/2) / 2 + E_h(P_n, x_n): the state before the step */
        const double v0 = a.v_q16 / Q16, x = a.x_q16 / Q16;
        const double eh = chamber_energy(h.f1, h.l1 + x, h.b, a.hyd.p_q30[0] / Q30) +
                          chamber_energy(h.f2, h.l2 - x, h.b, a.hyd.p_q30[1] / Q30);
        rig_actuator_hyd_step(&a, &c.act, 0, 0, 0);
        const double e = 0.5 * h.mass * v0 * (a.v_q16 / Q16) * 1e-6 + eh;
        if (n == 0u) {
            e0 = e;
        } else if (e > e_prev) {
            worst = fmax(worst, (e - e_prev) / e0);
            ++rises;
        }
        e_prev = e;
    }
    print_message("energy %.4g J -> %.4g J over 5 s; %u rises, largest %.2g of the start "
                  "(fixed-point rounding)\n",
                  e0, e_prev, rises, worst);
    assert_true(e_prev < 0.9 * e0); /* friction and leakage take it */
    assert_true(worst < 1e-9);      /* rounding only: one LSB of a state is ~1e-9 of e0 */
}

/* ------------------------------------------------------ pressure limits --- */

static void test_pressures_within_return_and_supply(void **state)
{
    (void)state;
    const rig_coeffs_t c = coeffs_from(MTS850, "sensor.noise_um_rms = 0\n");
    static rig_loop_t loop;
    rig_loop_init(&loop, &c);
    /* a 30 mm, 40 Hz square-ish drive: far beyond the rig, pressures hit both limits */
    for (uint32_t i = 0; i < 4000u; ++i) {
        rig_loop_out_t out;
        const int32_t r = ((i / 12u) & 1u) ? 30 * RIG_Q16_ONE : -30 * RIG_Q16_ONE;
        rig_loop_step(&loop, i, r, &out);
        for (int k = 0; k < 2; ++k) {
            assert_true(loop.act.hyd.p_q30[k] >= 0 && loop.act.hyd.p_q30[k] <= RIG_Q30_ONE);
        }
    }
    print_message("%u substeps clamped a pressure\n", (unsigned)loop.act.hyd.clamp_hits);
    assert_true(loop.act.hyd.clamp_hits > 0u);
}

/* ------------------------------------------------------------ load cell --- */

static void test_load_cell(void **state)
{
    (void)state;
    const rig_coeffs_t c = coeffs_from(ILCRIG_SOURCE_DIR "/hil/plants/mts850-damper.ini",
                                       "load_cell.noise_n_rms = 0\nload_cell.capacity_kn = 1\n");
    static rig_loop_t loop;
    rig_loop_init(&loop, &c);
    double peak = 0.0;
    for (uint32_t i = 0; i < 3000u; ++i) {
        rig_loop_out_t out;
        const double r = 20.0 * sin(2.0 * PI * 5.0 * i / (double)c.rate_hz);
        rig_loop_step(&loop, i, (int32_t)lrint(r * Q16), &out);
        /* the specimen's force on the piston, quantised to 5 N, saturated at 1 kN */
        const double v = loop.act.v_q16 / Q16;
        const double cd = v >= 0 ? 1.5 : 4.0; /* N per mm/s below the knee */
        const double av = fabs(v), knee = 300.0;
        const double mag = av <= knee ? cd * av : cd * knee + 0.3 * cd * (av - knee);
        const double want =
            fmax(-1000.0, fmin(1000.0, 5.0 * nearbyint((v >= 0 ? -mag : mag) / 5.0)));
        const double got = out.force_n_q8 / 256.0;
        assert_true(fabs(got - want) <= 5.0 + 1e-9); /* within one step of the quantiser */
        assert_true(fmod(fabs(got), 5.0) < 1e-9 || fabs(got) == 1000.0);
        peak = fmax(peak, fabs(got));
    }
    assert_true(peak == 1000.0); /* the 1 kN capacity saturates it */
    /* noise: rms as configured, and a function of seed and tick only */
    const rig_coeffs_t n =
        coeffs_from(MTS850, "load_cell.noise_n_rms = 50\nload_cell.resolution_n = 0\n");
    double s2 = 0.0;
    for (uint32_t i = 0; i < 20000u; ++i) {
        const double e = rig_sensor_read(&n.load_cell, i, 0) / 256.0;
        s2 += e * e;
    }
    assert_true(fabs(sqrt(s2 / 20000.0) - 50.0) < 1.5);
}

/* -------------------------------------------------------- external force --- */

/* Valve at null (zero lap, no leakage: the chambers are shut), piston free
 * (no end stops, no Coulomb friction; viscous friction damps the oil
 * column's ringing): a constant external force F (rig_actuator.h, EXTERNAL
 * FORCE) pushes the piston until the oil force balances it, P1 A1 - P2 A2 =
 * -F, over the oil-column stiffness k = beta (A1^2/V1 + A2^2/V2): x = F/k to
 * first order (1 % for the linear-beta chambers' curvature and V1, V2 at x).
 * The discrete rest: x and the pressures stop; v may keep a few LSB too small
 * to move x by half an LSB in a substep (31 LSB, 0.5 um/s, at 5 kN), so the
 * balance is F_oil + F + F_fric(v) = 0 within the force that moves v by half
 * an LSB, 0.5 / (65536 g_r) N (0.002 N here; bound 0.01 N), and F_oil + F = 0
 * within 0.05 N (that and the viscous force of the rest velocity). */
static void test_external_force_balance(void **state)
{
    (void)state;
    const rig_coeffs_t c = coeffs_from(
        MTS850, "valve.lap = 0\nactuator.leakage_l_min_bar = 0\nactuator.end_stops = 0\n"
                "friction.coulomb_n = 0\nfriction.breakaway_n = 0\n"
                "friction.viscous_n_s_m = 20000\n");
    const hand_t h = hand();
    const double v1 = h.v0 + h.a1 * h.half / 1000.0, v2 = h.v0 + h.a2 * h.half / 1000.0;
    const double k = h.beta * (h.a1 * h.a1 / v1 + h.a2 * h.a2 / v2) / 1000.0; /* N/mm */
    static const double forces[] = { 0.0, 5000.0, -6000.0 }; /* the shut chambers hold 9.2 kN */
    for (size_t i = 0; i < 3u; ++i) {
        const double f = forces[i];
        rig_actuator_t a;
        rig_actuator_init(&a, &c.act);
        const unsigned n = 4u * c.rate_hz * c.substeps; /* 4 s: the slow mode k/c is 350/s */
        int32_t x_end = 0, p1_end = 0;
        for (unsigned j = 0; j < n; ++j) {
            rig_actuator_hyd_step(&a, &c.act, 0, 0, (int32_t)lrint(f * 256.0));
            if (j == n - 1000u) {
                x_end = a.x_q16;
                p1_end = a.hyd.p_q30[0];
            }
        }
        const double f_oil = (double)rig_hyd_force_q8(&a.hyd, &c.act.hyd) / 256.0;
        const double f_fric = (double)rig_friction_force_q8(&c.act.fric, a.v_q16) / 256.0;
        const unsigned r = rig_friction_in_band(&c.act.fric, a.v_q16);
        const double half_lsb = 0.5 / (256.0 * ldexp(c.act.gv_m[r], -c.act.gv_shift[r]));
        const double x = a.x_q16 / Q16;
        print_message("external force %+7.0f N: oil force %+10.4f N, friction %+.4f N (half an "
                      "LSB of v: %.4f N), x %+.5f mm (F/k %+.5f, k %.0f N/mm), v %d LSB\n",
                      f, f_oil, f_fric, half_lsb, x, f / k, k, (int)a.v_q16);
        assert_int_equal(a.x_q16, x_end); /* at rest */
        assert_int_equal(a.hyd.p_q30[0], p1_end);
        assert_true(half_lsb < 0.01);
        assert_true(fabs(f_oil + f + f_fric) <= 0.01);
        assert_true(fabs(f_oil + f) <= 0.05);
        assert_true(fabs(x - f / k) <= 0.01 * fabs(f / k) + 1.0 / Q16);
    }
}

/* The specimen spring as an external force: f_ext = -k x computed outside,
 * between substeps, from the piston position at the substep's start, on a
 * rig without the built-in spring, runs the same as the built-in
 * specimen.spring_n_mm (same coefficients otherwise, the closed loop with
 * friction, damper and noise, a drive through +-20 mm): the force enters the
 * same int64 sum with the same rounding (rig_rshift_round is symmetric), so
 * the bound is 0 LSB on every state of every tick. */
static void test_external_force_is_the_spring(void **state)
{
    (void)state;
    const rig_coeffs_t with =
        coeffs_from(MTS850, "specimen.spring_n_mm = 40\nspecimen.compression_n_s_m = 1500\n"
                            "specimen.rebound_n_s_m = 4000\nfriction.breakaway_n = 300\n"
                            "sensor.noise_um_rms = 5\n");
    rig_coeffs_t without = with;
    without.act.spring_q16 = 0;
    assert_true(with.act.spring_q16 == 40 * 65536);
    static rig_loop_t a, b;
    rig_loop_init(&a, &with);
    rig_loop_init(&b, &without);
    int64_t f_peak = 0;
    for (uint32_t i = 0; i < 3000u; ++i) {
        const double r = 20.0 * sin(2.0 * PI * 2.0 * i / (double)with.rate_hz) +
                         2.0 * sin(2.0 * PI * 37.0 * i / (double)with.rate_hz);
        const int32_t ref = (int32_t)lrint(r * Q16);
        rig_loop_out_t oa, ob;
        rig_loop_step(&a, i, ref, &oa);
        rig_loop_tick_t st;
        rig_loop_begin(&b, ref, &st);
        for (uint32_t k = 0; k < rig_loop_substeps(&b); ++k) {
            const int64_t f = -rig_rshift_round((int64_t)with.act.spring_q16 * b.act.x_q16, 24);
            f_peak = f > f_peak ? f : (-f > f_peak ? -f : f_peak);
            rig_loop_substep(&b, &st, (int32_t)f);
        }
        rig_loop_finish(&b, i, &st, &ob);
        if (a.act.x_q16 != b.act.x_q16 || a.act.v_q16 != b.act.v_q16 ||
            a.act.hyd.p_q30[0] != b.act.hyd.p_q30[0] || a.act.hyd.p_q30[1] != b.act.hyd.p_q30[1] ||
            oa.pos_mm_q16 != ob.pos_mm_q16 || oa.valve_cmd_q30 != ob.valve_cmd_q30) {
            fail_msg("tick %u: x %d / %d, v %d / %d, p1 %d / %d", (unsigned)i, (int)a.act.x_q16,
                     (int)b.act.x_q16, (int)a.act.v_q16, (int)b.act.v_q16, (int)a.act.hyd.p_q30[0],
                     (int)b.act.hyd.p_q30[0]);
        }
    }
    print_message("spring as an external force: peak %.0f N, 3000 ticks bit for bit\n",
                  (double)f_peak / 256.0);
    assert_true(f_peak > 256 * 500); /* the spring did work: > 500 N */
}

/* ------------------------------------------------------ substeps, refusals --- */

static void test_substep_rule(void **state)
{
    (void)state;
    static const uint32_t rates[] = { 250u, 1000u, 5000u };
    for (size_t i = 0; i < 3u; ++i) {
        char extra[64];
        snprintf(extra, sizeof extra, "rate_hz = %u\n", (unsigned)rates[i]);
        const rig_coeffs_t c = coeffs_from(MTS850, extra);
        rig_hyd_phys_t ph;
        char err[RIG_PARAMS_ERR_LEN];
        assert_int_equal(rig_hyd_phys(&g_p, &ph, err, sizeof err), 0);
        const double wh = rig_hyd_phys_omega_max(&ph) / (rates[i] * (double)c.substeps);
        const double wh_less = rig_hyd_phys_omega_max(&ph) / (rates[i] * (c.substeps - 1.0));
        print_message("mts850.ini at %4u Hz: %2u substeps, w_oil,max h = %.3f\n",
                      (unsigned)rates[i], (unsigned)c.substeps, wh);
        assert_true(wh <= RIG_HYD_H_OMEGA && (c.substeps == 1u || wh_less > RIG_HYD_H_OMEGA));
    }
}

static void refused(const char *extra, const char *what)
{
    rig_params_t p;
    static rig_coeffs_t c;
    char err[RIG_PARAMS_ERR_LEN] = "";
    if (rig_params_load(&p, MTS850, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    p.source = "t.ini";
    if (rig_params_parse(&p, extra, err, sizeof err) == 0 &&
        rig_params_to_coeffs(&p, &c, err, sizeof err) == 0) {
        fail_msg("accepted: %s", extra);
    }
    if (strstr(err, what) == NULL) {
        fail_msg("`%s`: error `%s` does not name `%s`", extra, err, what);
    }
}

static void test_conversion_refusals(void **state)
{
    (void)state;
    refused("actuator.rod_mm = 40\n", "actuator.rod_mm");
    refused("actuator.area_ratio = 0.2\n", "actuator.area_ratio");
    refused("hydraulics.return_bar = 50\nhydraulics.supply_bar = 55\n", "hydraulics.return_bar");
    refused("friction.breakaway_n = 10\n", "friction.breakaway_n");
    refused("actuator.time_constant_ms = 0.3\n", "actuator.time_constant_ms");
    refused("oil_column.frequency_hz = 100\n", "oil_column.frequency_hz");
    refused("valve.rated_flow_l_min = 140\nvalve.spool_limit = 1.5\n", "valve.rated_flow_l_min");
    refused("valve.rated_flow_l_min = 300\n", "valve.rated_flow_l_min");
    /* a key of the hydraulic actuator on the linear one, a load-cell key without one */
    rig_params_t p;
    static rig_coeffs_t c;
    char err[RIG_PARAMS_ERR_LEN];
    rig_params_defaults(&p);
    assert_int_equal(rig_params_parse(&p, "friction.coulomb_n = 10\n", err, sizeof err), 0);
    assert_int_equal(rig_params_to_coeffs(&p, &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "friction.coulomb_n"));
    rig_params_defaults(&p);
    assert_int_equal(rig_params_parse(&p, "load_cell.noise_n_rms = 1\n", err, sizeof err), 0);
    assert_int_equal(rig_params_to_coeffs(&p, &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "load_cell.capacity_kn"));
    rig_params_defaults(&p);
    assert_int_equal(rig_params_parse(&p, "actuator.max_velocity_mm_s = 0\n", err, sizeof err), 0);
    assert_int_equal(rig_params_to_coeffs(&p, &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "actuator.max_velocity_mm_s"));
    /* the linear rig with a load cell is fine: it reads the damper */
    rig_params_defaults(&p);
    assert_int_equal(rig_params_parse(&p,
                                      "load_cell.capacity_kn = 10\nspecimen.rebound_n_s_m = 10\n",
                                      err, sizeof err),
                     0);
    assert_int_equal(rig_params_to_coeffs(&p, &c, err, sizeof err), 0);
    assert_int_equal(c.load_cell_on, 1);
}

/* ------------------------------------------------------- random plants --- */

static double uniform(uint32_t *s, double lo, double hi)
{
    *s = *s * 1664525u + 1013904223u;
    return lo + (hi - lo) * (double)(*s >> 8) / 16777216.0;
}

/* Random hydraulic plants within the keys' ranges (a seeded sweep) through a
 * drive far beyond them: the conversion accepts or refuses with a message;
 * an accepted plant keeps its pressures in [0, 1], its states bounded, and
 * (in the sanitizer build) never overflows. */
static void test_random_plants(void **state)
{
    (void)state;
    uint32_t seed = 12345u;
    unsigned accepted = 0u, refused_n = 0u;
    for (unsigned k = 0; k < 60u; ++k) {
        char text[1024];
        const double bore = uniform(&seed, 25, 80), rod = uniform(&seed, 0.2, 0.6) * bore;
        const double single = 1.0 - (rod / bore) * (rod / bore); /* the smallest ratio */
        snprintf(text, sizeof text,
                 "rate_hz = %d\nvalve.rated_flow_l_min = %.3f\nvalve.lap = %.3f\n"
                 "valve.laminar_bar = %.3f\nhydraulics.supply_bar = %.1f\n"
                 "hydraulics.bulk_modulus_mpa = %.0f\nactuator.bore_mm = %.3f\n"
                 "actuator.rod_mm = %.3f\nactuator.area_ratio = %.4f\n"
                 "actuator.hose_volume_cm3 = %.1f\nactuator.moving_mass_kg = %.1f\n"
                 "actuator.leakage_l_min_bar = %.4f\nfriction.coulomb_n = %.0f\n"
                 "friction.breakaway_n = %.0f\nfriction.smoothing_mm_s = %.3f\n"
                 "specimen.rebound_n_s_m = %.0f\nspecimen.spring_n_mm = %.1f\n"
                 "actuator.max_velocity_mm_s = 0\nactuator.end_stops = %d\n",
                 (int)(250 * (1 + (int)uniform(&seed, 0, 4))), uniform(&seed, 5, 100),
                 uniform(&seed, -0.05, 0.05), uniform(&seed, 0.1, 5), uniform(&seed, 50, 350),
                 uniform(&seed, 300, 2000), bore, rod,
                 single + 0.0001 + uniform(&seed, 0, 1) * (1.0 - single - 0.0001),
                 uniform(&seed, 10, 500), uniform(&seed, 5, 100), uniform(&seed, 0, 0.01),
                 uniform(&seed, 0, 200), uniform(&seed, 200, 400), uniform(&seed, 0.1, 10),
                 uniform(&seed, 0, 20000), uniform(&seed, 0, 200), (int)uniform(&seed, 0, 2));
        rig_params_t p;
        static rig_coeffs_t c;
        char err[RIG_PARAMS_ERR_LEN] = "";
        rig_params_defaults(&p);
        if (rig_params_parse(&p, text, err, sizeof err) != 0) {
            fail_msg("%s\n%s", err, text);
        }
        if (rig_params_to_coeffs(&p, &c, err, sizeof err) != 0) {
            assert_true(strlen(err) > 0u);
            if (getenv("SHOW_REFUSED") != NULL) {
                print_message("refused: %s\n", err);
            }
            ++refused_n;
            continue;
        }
        ++accepted;
        static rig_loop_t loop;
        rig_loop_init(&loop, &c);
        for (uint32_t i = 0; i < 2000u; ++i) {
            rig_loop_out_t out;
            const int32_t r = (int32_t)lrint(Q16 * (40.0 * sin(2.0 * PI * 3.0 * i / c.rate_hz) +
                                                    ((i / 50u) & 1u ? 15.0 : -15.0)));
            rig_loop_step(&loop, i, r, &out);
            for (int j = 0; j < 2; ++j) {
                assert_true(loop.act.hyd.p_q30[j] >= 0 && loop.act.hyd.p_q30[j] <= RIG_Q30_ONE);
            }
            assert_true(abs(loop.act.v_q16) <= RIG_STATE_BOUND);
        }
    }
    print_message("random plants: %u accepted, %u refused with a message\n", accepted, refused_n);
    assert_true(accepted >= 30u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sqrt_q30),
        cmocka_unit_test(test_steady_velocity_orifice_law),
        cmocka_unit_test(test_steady_velocity_single_rod),
        cmocka_unit_test(test_oil_column_frequency),
        cmocka_unit_test(test_friction_breakaway),
        cmocka_unit_test(test_energy_never_increases),
        cmocka_unit_test(test_pressures_within_return_and_supply),
        cmocka_unit_test(test_load_cell),
        cmocka_unit_test(test_external_force_balance),
        cmocka_unit_test(test_external_force_is_the_spring),
        cmocka_unit_test(test_substep_rule),
        cmocka_unit_test(test_conversion_refusals),
        cmocka_unit_test(test_random_plants),
    };
    return cmocka_run_group_tests_name("hydraulic actuator", tests, NULL, NULL);
}
