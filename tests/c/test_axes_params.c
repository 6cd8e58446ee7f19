/* CMocka tests of the N-axis start-up conversion (rig_axes_coeffs.h): the
 * shipped four-poster and two-poster plant files give the coefficients built
 * by hand from linear.ini and tests/c/specimens.h (car(), beam()), with the
 * host's static tyre loads; a plant file without a coupled specimen gives
 * each axis's single-axis coefficients; every error names its key and line. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "rig_axes_coeffs.h"
#include "rig_coeffs.h"
#include "rig_single_axis.h"
#include "specimens.h"

#define PLANTS ILCRIG_SOURCE_DIR "/hil/plants/"

static void load(const char *path, rig_params_t *p)
{
    char err[RIG_PARAMS_ERR_LEN];
    if (rig_params_load(p, path, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

static void to_axes(const rig_params_t *p, rig_axes_coeffs_t *c)
{
    char err[RIG_PARAMS_ERR_LEN] = "";
    memset(c, 0x5a, sizeof *c);
    if (rig_params_to_axes(p, c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

/* linear.ini's coefficients with the LVDT seed, the tick rate and the bus
 * bit rate of the shipped multi-axis plants */
static void linear_axis(unsigned seed, double rate_hz, double bitrate, rig_coeffs_t *c)
{
    rig_params_t p;
    char err[RIG_PARAMS_ERR_LEN];
    load(PLANTS "linear.ini", &p);
    p.v[RIG_P_SENSOR_SEED] = (double)seed;
    p.v[RIG_P_RATE_HZ] = rate_hz;
    p.v[RIG_P_BUS_BITRATE] = bitrate;
    memset(c, 0x5a, sizeof *c);
    if (rig_params_to_coeffs(&p, c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

/* the converted plant against the hand-built one: axes, specimen, sensors */
static void assert_hand_built(const rig_axes_coeffs_t *c, const rig_specimen_phys_t *spec,
                              double rate_hz, double bitrate)
{
    char err[256];
    unsigned substeps = 0u;
    assert_int_equal(c->n, spec->n);
    assert_int_equal(c->coupled, 1);
    for (unsigned a = 0u; a < spec->n; ++a) {
        static rig_coeffs_t want;
        linear_axis(a, rate_hz, bitrate, &want);
        assert_memory_equal(&c->axis[a], &want, sizeof want);
        assert_int_equal(c->accel[a].lsb, 131); /* 0.002 m/s^2 in Q16.16 */
        assert_int_equal(c->accel[a].origin, 0);
        assert_int_equal(c->accel[a].noise_coef_q24, rig_sensor_noise_coef(0.02, 16));
        assert_int_equal(c->accel[a].full_scale, 0);
        assert_int_equal(c->accel[a].seed, 2u + a);
    }
    rig_specimen_coeffs_t want;
    memset(&want, 0x5a, sizeof want);
    if (rig_specimen_to_coeffs(spec, rate_hz, 2u, &want, &substeps, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_int_equal(substeps, 2u);
    assert_int_equal(c->axis[0].substeps, 2u);
    assert_memory_equal(&c->spec, &want, sizeof want);
    assert_int_equal(rig_axes_check(c), RIG_OK);
}

static void test_four_poster_is_the_hand_built_car(void **state)
{
    (void)state;
    static rig_params_t p;
    static rig_axes_coeffs_t c;
    load(PLANTS "four-poster.ini", &p);
    to_axes(&p, &c);
    const rig_specimen_phys_t car4 = car();
    assert_hand_built(&c, &car4, 500.0, 1e6); /* four-poster.ini: 500 Hz */
    /* the host's Car.static_tyre_load_n(): 4.34 kN front, 3.76 kN rear */
    for (unsigned a = 0u; a < 4u; ++a) {
        const double f0 = c.spec.f0_q12[a] / 4096.0;
        printf("corner %u: static tyre load %.2f N\n", a + 1u, f0);
        assert_true(fabs(f0 - (a < 2u ? 4343.65 : 3759.41)) < 0.01);
    }
    /* the twist fl + rr - fr - rl within 20 mm */
    const int32_t w[4] = { 1 << 24, -(1 << 24), -(1 << 24), 1 << 24 };
    assert_memory_equal(c.warp_w_q24, w, sizeof w);
    assert_int_equal(c.warp_max_q16, 50 * 65536);
}

static void test_two_poster_is_the_hand_built_beam(void **state)
{
    (void)state;
    static rig_params_t p;
    static rig_axes_coeffs_t c;
    load(PLANTS "two-poster.ini", &p);
    to_axes(&p, &c);
    const rig_specimen_phys_t b = beam();
    assert_hand_built(&c, &b, 1000.0, 0.0);
    assert_int_equal(c.spec.wheel_on, 0);
    assert_int_equal(c.spec.roll_on, 0);
    assert_int_equal(c.warp_max_q16, 0);
    assert_int_equal(c.warp_w_q24[0], 0);
    assert_int_equal(c.warp_w_q24[1], 0);
}

/* text parsed as plant file "t.ini" */
static void parse(rig_params_t *p, const char *text)
{
    char err[RIG_PARAMS_ERR_LEN];
    rig_params_defaults(p);
    p->source = "t.ini";
    if (rig_params_parse(p, text, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

/* Uncoupled: each axis is its view through rig_params_to_coeffs, at its own
 * substeps (the hydraulic axis takes more), and no remote sensors. */
static void test_uncoupled_axes_are_their_views(void **state)
{
    (void)state;
    static rig_params_t p, view;
    static rig_axes_coeffs_t c;
    static rig_coeffs_t want;
    char err[RIG_PARAMS_ERR_LEN];
    parse(&p, "axes = 2\n"
              "axis2.valve.rated_flow_l_min = 63\n"
              "axis2.actuator.max_velocity_mm_s = 0\n"
              "specimen.compression_n_s_m = 800\n");
    to_axes(&p, &c);
    assert_int_equal(c.n, 2);
    assert_int_equal(c.coupled, 0);
    for (unsigned a = 0u; a < 2u; ++a) {
        rig_params_axis_view(&p, a + 1u, &view);
        memset(&want, 0x5a, sizeof want);
        assert_int_equal(rig_params_to_coeffs(&view, &want, err, sizeof err), 0);
        assert_memory_equal(&c.axis[a], &want, sizeof want);
        assert_int_equal(c.axis[a].act.specimen_on, 1); /* its own damper */
        assert_int_equal(c.accel[a].noise_coef_q24, 0);
        assert_int_equal(c.accel[a].lsb, 0);
    }
    assert_true(c.axis[1].substeps > c.axis[0].substeps);
    assert_int_equal(rig_axes_check(&c), RIG_OK);
}

/* Coupled: the corner keys leave the axis without a specimen of its own, and
 * the specimen's substep rule raises every axis to its count. */
static void test_coupled_axes_share_the_substeps(void **state)
{
    (void)state;
    static rig_params_t p;
    static rig_axes_coeffs_t c;
    /* a stiff beam on light platens: the rule needs more than 2 substeps */
    parse(&p, "axes = 2\n"
              "specimen.body_kg = 400\n"
              "specimen.pitch_kgm2 = 120\n"
              "axis1.specimen.x_m = -1\n"
              "axis2.specimen.x_m = 1\n"
              "specimen.spring_n_mm = 5000\n"
              "specimen.compression_n_s_m = 2000\n"
              "actuator.moving_mass_kg = 5\n");
    to_axes(&p, &c);
    printf("substeps of the stiff beam: %u\n", (unsigned)c.axis[0].substeps);
    assert_true(c.axis[0].substeps > 2u);
    assert_int_equal(c.axis[1].substeps, c.axis[0].substeps);
    for (unsigned a = 0u; a < 2u; ++a) {
        assert_int_equal(c.axis[a].act.specimen_on, 0);
        assert_int_equal(c.axis[a].act.spring_q16, 0);
    }
    assert_int_equal(c.spec.k_q16[0], 5000 * 65536);
    assert_int_equal(rig_axes_check(&c), RIG_OK);
}

static void expect_error(const char *text, const char *message)
{
    static rig_params_t p;
    static rig_axes_coeffs_t c;
    char err[RIG_PARAMS_ERR_LEN] = "";
    parse(&p, text);
    if (rig_params_to_axes(&p, &c, err, sizeof err) != -1) {
        fail_msg("accepted: %s", text);
    }
    assert_string_equal(err, message);
}

#define BEAM                                                        \
    "axes = 2\nspecimen.body_kg = 400\nspecimen.pitch_kgm2 = 120\n" \
    "axis1.specimen.x_m = -1\naxis2.specimen.x_m = 1\nspecimen.spring_n_mm = 100\n"

static void test_errors_name_key_and_line(void **state)
{
    (void)state;
    expect_error("specimen.body_kg = 400\n",
                 "t.ini:1: specimen.body_kg: a coupled specimen needs 2..4 axes (axes = 1)");
    expect_error("axes = 2\nspecimen.roll_kgm2 = 500\n",
                 "t.ini:2: specimen.roll_kgm2: there is no coupled specimen (set "
                 "specimen.body_kg)");
    expect_error("axes = 2\naxis2.specimen.x_m = 1\n",
                 "t.ini:2: axis2.specimen.x_m: there is no coupled specimen (set "
                 "specimen.body_kg)");
    expect_error("axes = 2\nspecimen.accel_seed = 5\n",
                 "t.ini:2: specimen.accel_seed: there is no coupled specimen (set "
                 "specimen.body_kg)");
    expect_error("axes = 2\naxis1.limits.warp_weight = 1\n",
                 "t.ini:2: axis1.limits.warp_weight: there is no warp limit (set "
                 "limits.warp_mm)");
    expect_error("limits.warp_mm = 20\n",
                 "t.ini:1: limits.warp_mm: a warp needs 2 or more axes (axes = 1)");
    expect_error("axes = 2\nlimits.warp_mm = 20\n",
                 "t.ini:2: limits.warp_mm: every axis's limits.warp_weight is 0");
    expect_error("axes = 2\nspecimen.body_kg = 400\n",
                 "t.ini:2: specimen.pitch_kgm2: 0, a coupled specimen needs its pitch inertia "
                 "(> 0)");
    expect_error("axes = 2\nspecimen.body_kg = 400\nspecimen.pitch_kgm2 = 120\n"
                 "axis1.specimen.x_m = -1\nspecimen.x_m = 1\nspecimen.spring_n_mm = 100\n",
                 "t.ini:2: axis2.specimen.x_m: missing (each corner of a coupled specimen gives "
                 "its own lever arm)");
    expect_error(BEAM "axis2.specimen.y_m = 0.5\n",
                 "t.ini:7: axis2.specimen.y_m: the body has no roll (specimen.roll_kgm2 = 0)");
    expect_error(BEAM "axis2.specimen.unsprung_kg = 40\n",
                 "t.ini:7: axis2.specimen.unsprung_kg: car and beam corners mixed (axis 1 is a "
                 "beam corner)");
    expect_error(BEAM "specimen.unsprung_kg = 40\n",
                 "t.ini:2: axis1.specimen.tyre_n_mm: a car corner (specimen.unsprung_kg > 0) "
                 "needs its tyre");
    expect_error(BEAM "specimen.unsprung_kg = 40\naxis1.specimen.tyre_n_mm = 200\n",
                 "t.ini:2: axis2.specimen.tyre_n_mm: a car corner (specimen.unsprung_kg > 0) "
                 "needs its tyre");
    expect_error(BEAM "axis2.specimen.tyre_n_mm = 200\n",
                 "t.ini:7: axis2.specimen.tyre_n_mm: a beam corner (specimen.unsprung_kg = 0) has "
                 "no tyre");
    expect_error(BEAM "axis2.specimen.spring_n_mm = 0\n",
                 "t.ini:7: axis2.specimen.spring_n_mm: a coupled corner needs its spring (> 0)");
    expect_error("axes = 2\nspecimen.body_kg = 400\nspecimen.pitch_kgm2 = 120\n"
                 "axis1.specimen.x_m = -1\naxis2.specimen.x_m = 1\n",
                 "t.ini:2: axis1.specimen.spring_n_mm: a coupled corner needs its spring (> 0)");
    expect_error(BEAM "specimen.rebound_n_s_m = 20000\n",
                 "t.ini:7: specimen.rebound_n_s_m: 20000 N*s/m, a coupled corner's is at most "
                 "16000");
    expect_error(BEAM "specimen.blowoff_mm_s = 50\nspecimen.blowoff_ratio = 0\n",
                 "t.ini:8: specimen.blowoff_ratio: 0, a coupled corner's knee needs a ratio in "
                 "(0, 1]");
    /* both ends at one x: no pitch stiffness */
    expect_error("axes = 2\nspecimen.body_kg = 400\nspecimen.pitch_kgm2 = 120\n"
                 "axis1.specimen.x_m = 1\naxis2.specimen.x_m = 1\nspecimen.spring_n_mm = 100\n",
                 "t.ini:2: specimen.body_kg: the corners' lever arms (specimen.x_m, specimen.y_m) "
                 "do not carry the body (singular statics)");
    /* a car whose left corners are all at one y: no roll stiffness */
    expect_error(BEAM "specimen.roll_kgm2 = 500\nspecimen.unsprung_kg = 40\n"
                      "specimen.tyre_n_mm = 200\nspecimen.y_m = 0.5\n",
                 "t.ini:2: specimen.body_kg: the corners' lever arms (specimen.x_m, specimen.y_m) "
                 "do not carry the body (singular statics)");
    /* the specimen's own substep rule beyond model_substeps' range */
    expect_error("axes = 2\nspecimen.body_kg = 1\nspecimen.pitch_kgm2 = 1\n"
                 "axis1.specimen.x_m = -1\naxis2.specimen.x_m = 1\nspecimen.spring_n_mm = 10000\n",
                 "t.ini:2: specimen.body_kg: the coupled specimen needs 32 substeps at 1000 Hz, "
                 "above model_substeps's 16");
    /* an axis's own keys: rig_params_to_coeffs's message */
    expect_error(BEAM "axis2.friction.coulomb_n = 10\n",
                 "t.ini:7: axis2.friction.coulomb_n: only the hydraulic actuator has it (set "
                 "valve.rated_flow_l_min)");
}

/* rigsim's and rigtarget's conversion refuses the coupled keys on one axis too */
static void test_single_axis_refuses_the_coupled_keys(void **state)
{
    (void)state;
    static rig_params_t p;
    static rig_coeffs_t c;
    char err[RIG_PARAMS_ERR_LEN] = "";
    parse(&p, "specimen.body_kg = 400\n");
    assert_int_equal(rig_single_axis_coeffs(&p, &c, err, sizeof err), -1);
    assert_string_equal(err,
                        "t.ini:1: specimen.body_kg: a coupled specimen needs 2..4 axes (axes = 1)");
    parse(&p, "specimen.tyre_n_mm = 200\n");
    assert_int_equal(rig_single_axis_coeffs(&p, &c, err, sizeof err), -1);
    assert_string_equal(err, "t.ini:1: specimen.tyre_n_mm: there is no coupled specimen (set "
                             "specimen.body_kg)");
    /* and the shipped multi-axis plants are still refused there */
    load(PLANTS "four-poster.ini", &p);
    assert_int_equal(rig_single_axis_coeffs(&p, &c, err, sizeof err), -1);
    char want[64];
    snprintf(want, sizeof want, "four-poster.ini:%u: axes: 4 axes are parsed", p.line[RIG_P_AXES]);
    assert_true(p.line[RIG_P_AXES] > 0u);
    assert_non_null(strstr(err, want));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_four_poster_is_the_hand_built_car),
        cmocka_unit_test(test_two_poster_is_the_hand_built_beam),
        cmocka_unit_test(test_uncoupled_axes_are_their_views),
        cmocka_unit_test(test_coupled_axes_share_the_substeps),
        cmocka_unit_test(test_errors_name_key_and_line),
        cmocka_unit_test(test_single_axis_refuses_the_coupled_keys),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
