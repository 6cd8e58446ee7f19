/* CMocka tests of N axes at one tick (rig_axes.h): without a coupled
 * specimen every axis is rig_loop_step bit for bit (one axis is today's rig);
 * with the host's car (MIDSIZE) on four linear.ini platens
 * (hil/plants/four-poster.ini, quiet sensors), the car rests at
 * its equilibrium untouched, a raised corner loads itself and its diagonal
 * and unloads the other two (the platen forces sum to 0 once it settles), and
 * driving one platen moves every other corner's remote sensor while those
 * platens hold their references. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>

#include <cmocka.h>

#include "rig_axes.h"
#include "rig_axes_coeffs.h"
#include "rig_coeffs.h"
#include "rig_params.h"

#define Q16 65536.0
#define PI  3.14159265358979323846

/* A plant file's coefficients; quiet: the LVDT's noise and quantisation off. */
static void load_as(const char *plant, int quiet, rig_coeffs_t *c)
{
    rig_params_t p;
    char err[RIG_PARAMS_ERR_LEN];
    if (rig_params_load(&p, plant, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    if (quiet) {
        p.v[RIG_P_SENSOR_BITS] = 0.0;
        p.v[RIG_P_SENSOR_NOISE] = 0.0;
    }
    if (rig_params_to_coeffs(&p, c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

static void load(const char *plant, rig_coeffs_t *c)
{
    load_as(plant, 0, c);
}

/* a 0.5-20 Hz sum of sines, mm Q16.16, different per axis */
static int32_t ref_at(unsigned axis, uint32_t k, double amp_mm)
{
    const double t = (double)k / 1000.0;
    double x = 0.0;
    for (unsigned j = 1u; j <= 5u; ++j) {
        x += sin(2.0 * PI * (0.5 + 4.0 * j) * t + (double)(axis + j));
    }
    return (int32_t)lround(amp_mm / 5.0 * x * Q16);
}

static void assert_same_out(const rig_loop_out_t *a, const rig_loop_out_t *b)
{
    assert_int_equal(a->pos_mm_q16, b->pos_mm_q16);
    assert_int_equal(a->true_pos_mm_q16, b->true_pos_mm_q16);
    assert_int_equal(a->vel_mm_s_q16, b->vel_mm_s_q16);
    assert_int_equal(a->valve_cmd_q30, b->valve_cmd_q30);
    assert_int_equal(a->force_n_q8, b->force_n_q8);
}

/* uncoupled: axis a of rig_axes_step is rig_loop_step on its own plant (the
 * uncoupled path is N calls of it: this pins the axis indexing, each axis
 * on its own coefficients and state) */
static void test_uncoupled_axes_are_the_loop(void **state)
{
    (void)state;
    static const char *const plants[4] = {
        ILCRIG_SOURCE_DIR "/hil/plants/linear.ini",
        ILCRIG_SOURCE_DIR "/hil/plants/linear-damper.ini",
        ILCRIG_SOURCE_DIR "/hil/plants/mts850.ini",
        ILCRIG_SOURCE_DIR "/bench/core/all-physics.ini",
    };
    for (unsigned n = 1u; n <= 4u; ++n) {
        static rig_axes_coeffs_t c;
        static rig_axes_t m;
        static rig_loop_t alone[4];
        c.n = (uint8_t)n;
        c.coupled = 0u;
        for (unsigned a = 0u; a < n; ++a) {
            load(plants[a], &c.axis[a]);
        }
        assert_int_equal(rig_axes_check(&c), RIG_OK);
        rig_axes_init(&m, &c);
        for (unsigned a = 0u; a < n; ++a) {
            rig_loop_init(&alone[a], &c.axis[a]);
        }
        for (uint32_t k = 0u; k < 3000u; ++k) {
            int32_t ref[4];
            rig_axes_out_t out;
            for (unsigned a = 0u; a < n; ++a) {
                ref[a] = ref_at(a, k, 1.0);
            }
            rig_axes_step(&m, k, ref, &out);
            for (unsigned a = 0u; a < n; ++a) {
                rig_loop_out_t o;
                rig_loop_step(&alone[a], k, ref[a], &o);
                assert_same_out(&out.axis[a], &o);
                assert_int_equal(out.accel_q16[a], 0);
            }
        }
    }
}

/* The coupled path (begin, substeps with the specimen between them, finish)
 * against rig_loop_step: with the specimen's springs, dampers and tyres at 0
 * its forces on the platens are 0, so each axis must be its own loop bit for
 * bit; that holds only if the coupled path runs the same parts in the same
 * order as the step. */
static void four_poster_as(rig_axes_coeffs_t *c, int accel_on);
static void test_coupled_path_is_the_loop_without_forces(void **state)
{
    (void)state;
    static rig_axes_coeffs_t c;
    static rig_axes_t m;
    static rig_loop_t alone[4];
    four_poster_as(&c, 0);
    for (unsigned a = 0u; a < 4u; ++a) {
        c.spec.k_q16[a] = 0;
        c.spec.kt_q16[a] = 0;
        c.spec.damper[a].c_q16[0] = c.spec.damper[a].c_q16[1] = 0;
        rig_loop_init(&alone[a], &c.axis[a]);
    }
    rig_axes_init(&m, &c);
    int64_t moved = 0;
    for (uint32_t k = 0u; k < 3000u; ++k) {
        int32_t ref[4];
        rig_axes_out_t out;
        for (unsigned a = 0u; a < 4u; ++a) {
            ref[a] = ref_at(a, k, 5.0);
        }
        rig_axes_step(&m, k, ref, &out);
        for (unsigned a = 0u; a < 4u; ++a) {
            rig_loop_out_t o;
            rig_loop_step(&alone[a], k, ref[a], &o);
            assert_same_out(&out.axis[a], &o);
            assert_int_equal(out.f_platen_q8[a], 0);
            moved += o.true_pos_mm_q16 != 0;
        }
    }
    assert_true(moved > 10000); /* the platens did move */
}

/* MIDSIZE on four linear.ini platens (2 substeps each, the specimen's too):
 * hil/plants/four-poster.ini through the N-axis conversion, quiet (the LVDTs'
 * and the accelerometers' noise and quantisation off) */
static void four_poster_as(rig_axes_coeffs_t *c, int accel_on)
{
    static rig_params_t p;
    char err[RIG_PARAMS_ERR_LEN];
    if (rig_params_load(&p, ILCRIG_SOURCE_DIR "/hil/plants/four-poster.ini", err, sizeof err) !=
        0) {
        fail_msg("%s", err);
    }
    p.v[RIG_P_SENSOR_BITS] = 0.0;
    p.v[RIG_P_SENSOR_NOISE] = 0.0;
    if (!accel_on) {
        p.v[RIG_P_ACC_RES] = 0.0;
        p.v[RIG_P_ACC_NOISE] = 0.0;
    }
    if (rig_params_to_axes(&p, c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_int_equal(c->n, 4u);
    assert_int_equal(c->coupled, 1u);
    assert_int_equal(c->axis[0].substeps, 2u);
    assert_int_equal(rig_axes_check(c), RIG_OK);
}

static void four_poster(rig_axes_coeffs_t *c)
{
    four_poster_as(c, 0);
}

/* the accelerometers as the plant file has them (0.02 m/s^2 rms, 2 mm/s^2
 * steps): at rest each reads its noise only, quantised, independent per
 * corner, and the noise does not reach the car or the platens */
static void test_accelerometers_read_noise_at_rest(void **state)
{
    (void)state;
    static rig_axes_coeffs_t c;
    static rig_axes_t m;
    four_poster_as(&c, 1);
    rig_axes_init(&m, &c);
    const int32_t zero[4] = { 0, 0, 0, 0 };
    const uint32_t ticks = 4000u;
    double acc2[4] = { 0 }, cross = 0.0;
    for (uint32_t k = 0u; k < ticks; ++k) {
        rig_axes_out_t out;
        rig_axes_step(&m, k, zero, &out);
        for (unsigned a = 0u; a < 4u; ++a) {
            assert_int_equal(out.accel_q16[a] % 131, 0); /* 0.002 m/s^2 = 131 LSB */
            assert_int_equal(out.f_platen_q8[a], 0);
            assert_int_equal(out.axis[a].true_pos_mm_q16, 0);
            const double g = out.accel_q16[a] / Q16;
            acc2[a] += g * g;
        }
        cross += (out.accel_q16[0] / Q16) * (out.accel_q16[1] / Q16);
    }
    for (unsigned a = 0u; a < 4u; ++a) {
        const double rms = sqrt(acc2[a] / ticks);
        printf("corner %u at rest: accelerometer rms %.4f m/s^2\n", a + 1u, rms);
        assert_true(fabs(rms - 0.02) < 0.002);
    }
    /* seeds per axis: corners 1 and 2 uncorrelated */
    assert_true(fabs(cross / sqrt(acc2[0] * acc2[1])) < 0.1);
}

static void test_check_refuses_a_mismatch(void **state)
{
    (void)state;
    static rig_axes_coeffs_t c;
    four_poster(&c);
    c.n = 3u; /* a 4-corner car on 3 axes */
    assert_int_equal(rig_axes_check(&c), RIG_ERR_ARG);
    four_poster(&c);
    c.axis[2].substeps = 3u;
    assert_int_equal(rig_axes_check(&c), RIG_ERR_ARG);
    four_poster(&c);
    c.spec.substeps = 3u; /* the body at another h than the platens */
    assert_int_equal(rig_axes_check(&c), RIG_ERR_ARG);
    c.n = 0u;
    assert_int_equal(rig_axes_check(&c), RIG_ERR_ARG);
}

static void test_car_at_rest_stays_at_rest(void **state)
{
    (void)state;
    static rig_axes_coeffs_t c;
    static rig_axes_t m;
    four_poster(&c);
    rig_axes_init(&m, &c);
    const int32_t zero[4] = { 0, 0, 0, 0 };
    for (uint32_t k = 0u; k < 2000u; ++k) {
        rig_axes_out_t out;
        rig_axes_step(&m, k, zero, &out);
        for (unsigned a = 0u; a < 4u; ++a) {
            assert_int_equal(out.accel_q16[a], 0);
            assert_int_equal(out.f_platen_q8[a], 0);
            assert_int_equal(out.axis[a].true_pos_mm_q16, 0);
        }
    }
}

/* platen 1 rises 10 mm (a raised cosine over 0.5 s) and holds */
static void test_raised_corner_loads_its_diagonal(void **state)
{
    (void)state;
    static rig_axes_coeffs_t c;
    static rig_axes_t m;
    rig_axes_out_t out;
    four_poster(&c);
    rig_axes_init(&m, &c);
    for (uint32_t k = 0u; k < 6000u; ++k) {
        const double t = (double)k / 1000.0;
        const double p1 = (t < 0.5) ? 5.0 * (1.0 - cos(PI * t / 0.5)) : 10.0;
        const int32_t ref[4] = { (int32_t)lround(p1 * Q16), 0, 0, 0 };
        rig_axes_step(&m, k, ref, &out);
    }
    const double f[4] = { out.f_platen_q8[0] / 256.0, out.f_platen_q8[1] / 256.0,
                          out.f_platen_q8[2] / 256.0, out.f_platen_q8[3] / 256.0 };
    printf("platen forces after a 10 mm rise of corner 1: %.1f %.1f %.1f %.1f N, sum %.3f N\n",
           f[0], f[1], f[2], f[3], f[0] + f[1] + f[2] + f[3]);
    /* the reaction of a more compressed tyre pushes its platen down */
    assert_true(f[0] < -50.0 && f[3] < -50.0);
    assert_true(f[1] > 50.0 && f[2] > 50.0);
    /* at rest the weight on the platens is the static one: no net change */
    assert_true(fabs(f[0] + f[1] + f[2] + f[3]) < 1.0);
    /* the platen got there, short by the P loop's load error: with v = vmax u
     * + 1000 tau F / M at rest, e = 1000 tau |F| / (M vmax kp) = 26 um for 55 N */
    static rig_params_t p;
    char err[RIG_PARAMS_ERR_LEN];
    assert_int_equal(
        rig_params_load(&p, ILCRIG_SOURCE_DIR "/hil/plants/four-poster.ini", err, sizeof err), 0);
    const double tau_s = p.v[RIG_P_TAU_MS] * 1e-3, mass_kg = p.v[RIG_P_MASS_KG];
    const double short_mm = 10.0 - out.axis[0].true_pos_mm_q16 / Q16;
    const double want_mm =
        1000.0 * tau_s * fabs(f[0]) / (mass_kg * p.v[RIG_P_VMAX] * p.v[RIG_P_KP]);
    printf("platen 1 short of 10 mm by %.5f mm (P loop under load: %.5f mm)\n", short_mm, want_mm);
    assert_true(fabs(short_mm - want_mm) < 0.01 * want_mm);
}

static void test_one_platen_moves_every_corner(void **state)
{
    (void)state;
    static rig_axes_coeffs_t c;
    static rig_axes_t m;
    four_poster(&c);
    rig_axes_init(&m, &c);
    double acc2[4] = { 0 }, dev_max[4] = { 0 };
    const uint32_t ticks = 8000u;
    for (uint32_t k = 0u; k < ticks; ++k) {
        const double t = (double)k / 1000.0;
        /* 10 mm at 1.5 Hz, raised from rest over its first second */
        const double env = (t < 1.0) ? 0.5 * (1.0 - cos(PI * t)) : 1.0;
        const int32_t ref[4] = { (int32_t)lround(10.0 * env * sin(2.0 * PI * 1.5 * t) * Q16), 0, 0,
                                 0 };
        rig_axes_out_t out;
        rig_axes_step(&m, k, ref, &out);
        for (unsigned a = 0u; a < 4u; ++a) {
            const double g = out.accel_q16[a] / Q16;
            acc2[a] += g * g;
            const double dev = fabs((double)(out.axis[a].true_pos_mm_q16 - ref[a])) / Q16;
            dev_max[a] = (dev > dev_max[a]) ? dev : dev_max[a];
        }
    }
    for (unsigned a = 0u; a < 4u; ++a) {
        printf("corner %u: spindle accel rms %.4f m/s^2, platen |x - ref| <= %.4f mm\n", a + 1u,
               sqrt(acc2[a] / ticks), dev_max[a]);
    }
    for (unsigned a = 1u; a < 4u; ++a) {
        assert_true(sqrt(acc2[a]) > 0.01 * sqrt(acc2[0])); /* coupled through the body */
        assert_true(dev_max[a] < 0.1); /* held platens: only the load error (26 um per 55 N) */
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_uncoupled_axes_are_the_loop),
        cmocka_unit_test(test_coupled_path_is_the_loop_without_forces),
        cmocka_unit_test(test_check_refuses_a_mismatch),
        cmocka_unit_test(test_car_at_rest_stays_at_rest),
        cmocka_unit_test(test_accelerometers_read_noise_at_rest),
        cmocka_unit_test(test_raised_corner_loads_its_diagonal),
        cmocka_unit_test(test_one_platen_moves_every_corner),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
