/* CMocka tests of the plant file's per-axis keys (rig_params.h): `axes`,
 * `axisN.<key>` overrides, their errors (exact text, file and line), the
 * axis view that the single-axis conversion takes unchanged, and the
 * single-axis programs' helper (rig_single_axis.h). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "rig_coeffs.h"
#include "rig_single_axis.h"

static const char *const k_plants[] = { ILCRIG_SOURCE_DIR "/hil/plants/linear.ini",
                                        ILCRIG_SOURCE_DIR "/hil/plants/linear-damper.ini",
                                        ILCRIG_SOURCE_DIR "/hil/plants/default.ini",
                                        ILCRIG_SOURCE_DIR "/hil/plants/damper.ini",
                                        ILCRIG_SOURCE_DIR "/hil/plants/mts850.ini" };

static int parse(rig_params_t *p, const char *text, char *err)
{
    rig_params_defaults(p);
    p->source = "plant.ini";
    return rig_params_parse(p, text, err, RIG_PARAMS_ERR_LEN);
}

static void parse_ok(rig_params_t *p, const char *text)
{
    char err[RIG_PARAMS_ERR_LEN] = "";
    if (parse(p, text, err) != 0) {
        fail_msg("`%s`: %s", text, err);
    }
}

static void expect_error(const char *text, const char *message)
{
    static rig_params_t p;
    char err[RIG_PARAMS_ERR_LEN] = "";
    assert_int_equal(parse(&p, text, err), -1);
    assert_string_equal(err, message);
}

static void assert_flat(const rig_params_t *v)
{
    for (unsigned a = 0; a < (unsigned)RIG_MAX_AXES; ++a) {
        for (unsigned i = 0; i < (unsigned)RIG_P_COUNT; ++i) {
            assert_int_equal(v->ax_set[a][i], 0);
            assert_int_equal(v->ax_line[a][i], 0);
        }
    }
}

static void assert_same_params(const rig_params_t *a, const rig_params_t *b)
{
    assert_memory_equal(a->v, b->v, sizeof a->v);
    assert_memory_equal(a->line, b->line, sizeof a->line);
    assert_ptr_equal(a->source, b->source);
    assert_memory_equal(a->ax, b->ax, sizeof a->ax);
    assert_memory_equal(a->ax_line, b->ax_line, sizeof a->ax_line);
    assert_memory_equal(a->ax_set, b->ax_set, sizeof a->ax_set);
}

static void coeffs_of(const rig_params_t *p, rig_coeffs_t *c)
{
    char err[RIG_PARAMS_ERR_LEN] = "";
    memset(c, 0x5a, sizeof *c);
    if (rig_params_to_coeffs(p, c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

static void test_table_flags(void **state)
{
    (void)state;
    /* the shared-only keys, and a sample of the per-axis ones */
    static const char *const shared[] = { "rate_hz",
                                          "model_substeps",
                                          "axes",
                                          "target.heartbeat_timeout_ms",
                                          "target.bus_bitrate",
                                          "specimen.body_kg",
                                          "specimen.pitch_kgm2",
                                          "specimen.roll_kgm2",
                                          "specimen.accel_resolution_m_s2",
                                          "specimen.accel_noise_m_s2_rms",
                                          "specimen.accel_seed",
                                          "limits.warp_mm" };
    static const char *const per_axis[] = {
        "controller.kp",         "valve.rated_flow_l_min",
        "hydraulics.supply_bar", "actuator.stroke_mm",
        "friction.coulomb_n",    "oil_column.frequency_hz",
        "specimen.spring_n_mm",  "sensor.seed",
        "load_cell.capacity_kn", "limits.velocity_mm_s",
        "specimen.x_m",          "specimen.y_m",
        "specimen.unsprung_kg",  "specimen.tyre_n_mm",
        "limits.warp_weight",
    };
    for (size_t i = 0; i < sizeof shared / sizeof shared[0]; ++i) {
        const int id = rig_params_find(shared[i]);
        assert_true(id >= 0);
        assert_int_equal(rig_param_table[id].flags & RIG_PF_AXIS, 0u);
    }
    for (size_t i = 0; i < sizeof per_axis / sizeof per_axis[0]; ++i) {
        const int id = rig_params_find(per_axis[i]);
        assert_true(id >= 0);
        assert_int_equal(rig_param_table[id].flags & RIG_PF_AXIS, RIG_PF_AXIS);
    }
    /* every key of a per-axis group has the flag, no other has it (but the
     * coupled specimen's body and sensors and the warp bound, shared) */
    static const char *const groups[] = { "controller.", "valve.",      "hydraulics.", "actuator.",
                                          "friction.",   "oil_column.", "specimen.",   "sensor.",
                                          "load_cell.",  "limits." };
    for (unsigned i = 0; i < (unsigned)RIG_P_COUNT; ++i) {
        int in_group = 0;
        for (size_t g = 0; g < sizeof groups / sizeof groups[0]; ++g) {
            in_group |= strncmp(rig_param_table[i].key, groups[g], strlen(groups[g])) == 0;
        }
        for (size_t k = 5; k < sizeof shared / sizeof shared[0]; ++k) {
            in_group &= strcmp(rig_param_table[i].key, shared[k]) != 0;
        }
        assert_int_equal((rig_param_table[i].flags & RIG_PF_AXIS) != 0u, in_group);
    }
    const rig_param_def_t *axes = &rig_param_table[RIG_P_AXES];
    assert_string_equal(axes->key, "axes");
    assert_true(axes->def == 1.0 && axes->min == 1.0 && axes->max == (double)RIG_MAX_AXES);
    assert_int_equal(axes->flags, RIG_PF_INT);
}

static void test_overrides_per_axis(void **state)
{
    (void)state;
    static rig_params_t p, v;
    parse_ok(&p, "axes = 3\n"
                 "controller.kp = 0.004\n"
                 "axis2.controller.kp = 0.003\n"
                 "# axis 3: its own stroke; limits.stroke_mm = 0 is then axis 3's\n"
                 "axis3.actuator.stroke_mm = 100\n"
                 "  axis3.sensor.seed = 7  # tail\n");
    /* the shared values are untouched */
    assert_true(p.v[RIG_P_KP] == 0.004);
    assert_int_equal(p.line[RIG_P_KP], 2);
    assert_true(p.v[RIG_P_STROKE] == 250.0);
    assert_int_equal(p.line[RIG_P_STROKE], 0);
    assert_true(p.ax_set[1][RIG_P_KP] && p.ax[1][RIG_P_KP] == 0.003 && p.ax_line[1][RIG_P_KP] == 3);

    rig_params_axis_view(&p, 1u, &v);
    assert_flat(&v);
    assert_true(v.v[RIG_P_KP] == 0.004);
    assert_int_equal(v.line[RIG_P_KP], 2);
    assert_true(v.v[RIG_P_STROKE] == 250.0);
    assert_true(v.v[RIG_P_AXES] == 3.0);
    assert_ptr_equal(v.source, p.source);

    rig_params_axis_view(&p, 2u, &v);
    assert_flat(&v);
    assert_true(v.v[RIG_P_KP] == 0.003);
    assert_int_equal(v.line[RIG_P_KP], 3);
    assert_true(v.v[RIG_P_STROKE] == 250.0);
    assert_int_equal(v.line[RIG_P_STROKE], 0);

    rig_params_axis_view(&p, 3u, &v);
    assert_true(v.v[RIG_P_KP] == 0.004);
    assert_true(v.v[RIG_P_STROKE] == 100.0);
    assert_int_equal(v.line[RIG_P_STROKE], 5);
    assert_true(v.v[RIG_P_SENSOR_SEED] == 7.0);
    assert_int_equal(v.line[RIG_P_SENSOR_SEED], 6);

    /* the conversion of each view: limits.stroke_mm = 0 is that axis's stroke */
    rig_coeffs_t c1, c2, c3;
    rig_params_axis_view(&p, 1u, &v);
    coeffs_of(&v, &c1);
    rig_params_axis_view(&p, 2u, &v);
    coeffs_of(&v, &c2);
    rig_params_axis_view(&p, 3u, &v);
    coeffs_of(&v, &c3);
    assert_int_equal(c1.limits.half_stroke_mm_q16, 125 << 16);
    assert_int_equal(c2.limits.half_stroke_mm_q16, 125 << 16);
    assert_int_equal(c3.limits.half_stroke_mm_q16, 50 << 16);
    assert_true(c1.gains.kp_n == 4000000 && c2.gains.kp_n == 3000000 && c3.gains.kp_n == 4000000);

    /* in place */
    rig_params_axis_view(&p, 2u, &p);
    assert_flat(&p);
    assert_true(p.v[RIG_P_KP] == 0.003);
    assert_int_equal(p.line[RIG_P_KP], 3);
}

static void test_axes_may_follow_the_axis_lines(void **state)
{
    (void)state;
    static rig_params_t p, v;
    parse_ok(&p, "axis2.controller.kp = 0.003\naxis4.limits.stroke_mm = 20\naxes = 4\n");
    assert_true(p.v[RIG_P_AXES] == 4.0);
    assert_int_equal(p.line[RIG_P_AXES], 3);
    rig_params_axis_view(&p, 4u, &v);
    assert_true(v.v[RIG_P_LIM_STROKE] == 20.0);
    assert_int_equal(v.line[RIG_P_LIM_STROKE], 2);
    /* above the file's `axes`, wherever `axes` is: the first such line */
    expect_error("axis3.controller.kp = 0.003\naxes = 2\n",
                 "plant.ini:1: axis3.controller.kp: the plant has 2 axes");
    expect_error("axes = 2\naxis2.valve.damping = 0.5\naxis4.valve.damping = 0.5\n"
                 "axis3.controller.kp = 0.003\n",
                 "plant.ini:3: axis4.valve.damping: the plant has 2 axes");
    expect_error("axes = 2\naxis3.valve.damping = 0.5\naxis4.valve.damping = 0.5\n",
                 "plant.ini:2: axis3.valve.damping: the plant has 2 axes");
    expect_error("axes = 2\naxis4.valve.damping = 0.5\naxis0.valve.damping = 0.5\n",
                 "plant.ini:2: axis4.valve.damping: the plant has 2 axes");
    expect_error("axis2.controller.kp = 0.003\n",
                 "plant.ini:1: axis2.controller.kp: the plant has 1 axis");
    /* outside 1..RIG_MAX_AXES, or with a leading zero: no such axis */
    expect_error("axes = 4\naxis0.controller.kp = 0.003\n",
                 "plant.ini:2: axis0.controller.kp: the plant has 4 axes");
    expect_error("axes = 4\naxis5.controller.kp = 0.003\n",
                 "plant.ini:2: axis5.controller.kp: the plant has 4 axes");
    expect_error("axes = 4\naxis02.controller.kp = 0.003\n",
                 "plant.ini:2: axis02.controller.kp: the plant has 4 axes");
    expect_error("axes = 4\naxis4.controller.kp = 0.1\naxis99999999999.controller.kp = 0.003\n",
                 "plant.ini:3: axis99999999999.controller.kp: the plant has 4 axes");
    /* the axis numbers are checked after the text: a later line's own error comes first */
    expect_error("axis3.controller.kp = 0.003\nvalve.damping = x\n",
                 "plant.ini:2: valve.damping: bad number `x`");
}

static void test_axis_key_errors(void **state)
{
    (void)state;
    expect_error("axes = 2\naxis2.rate_hz = 500\n",
                 "plant.ini:2: axis2.rate_hz: not a per-axis key");
    expect_error("axis1.axes = 1\n", "plant.ini:1: axis1.axes: not a per-axis key");
    expect_error("axis1.target.bus_bitrate = 0\n",
                 "plant.ini:1: axis1.target.bus_bitrate: not a per-axis key");
    expect_error("axes = 2\n\naxis2.controller.kq = 1\n",
                 "plant.ini:3: axis2.controller.kq: unknown key");
    expect_error("axis1.axis1.controller.kp = 1\n",
                 "plant.ini:1: axis1.axis1.controller.kp: unknown key");
    expect_error("axis.controller.kp = 1\n", "plant.ini:1: axis.controller.kp: unknown key");
    expect_error("axis1controller.kp = 1\n", "plant.ini:1: axis1controller.kp: unknown key");
    expect_error("axis1.controller.kp = 0.1x\n",
                 "plant.ini:1: axis1.controller.kp: bad number `0.1x`");
    expect_error("axis1.controller.kp =\n", "plant.ini:1: axis1.controller.kp: bad number ``");
    expect_error("axis1.controller.kp = 3\n",
                 "plant.ini:1: axis1.controller.kp: 3 out of range [0, 2]");
    expect_error("axis1.sensor.bits = 4\n",
                 "plant.ini:1: axis1.sensor.bits: 4 out of range [8, 24] (or 0)");
    expect_error("axis1.sensor.bits = 12.5\n",
                 "plant.ini:1: axis1.sensor.bits: 12.5 is not an integer");
    expect_error("axis1.controller.kp = inf\n",
                 "plant.ini:1: axis1.controller.kp: not a finite number");
    expect_error("axes = 2\naxis2.controller.kp = 0.1\ncontroller.kp = 0.2\n"
                 "axis2.controller.kp = 0.2\n",
                 "plant.ini:4: axis2.controller.kp: repeated (first set on line 2)");
    /* the same key on two axes, and shared beside per-axis, are not repeats */
    static rig_params_t p;
    parse_ok(&p, "axes = 2\naxis1.controller.kp = 0.1\naxis2.controller.kp = 0.2\n"
                 "controller.kp = 0.3\n");
    /* the shared key's own errors are unchanged */
    expect_error("axes = 5\n", "plant.ini:1: axes: 5 out of range [1, 4]");
    expect_error("axes = 0\n", "plant.ini:1: axes: 0 out of range [1, 4]");
    expect_error("axes = 1.5\n", "plant.ini:1: axes: 1.5 is not an integer");
    expect_error("controller.kp = 3\n", "plant.ini:1: controller.kp: 3 out of range [0, 2]");
}

static void test_view_without_overrides_is_the_params(void **state)
{
    (void)state;
    static rig_params_t p, v;
    char err[RIG_PARAMS_ERR_LEN] = "";
    rig_params_defaults(&p);
    for (unsigned a = 1; a <= (unsigned)RIG_MAX_AXES; ++a) {
        rig_params_axis_view(&p, a, &v);
        assert_same_params(&p, &v);
    }
    for (size_t k = 0; k < sizeof k_plants / sizeof k_plants[0]; ++k) {
        if (rig_params_load(&p, k_plants[k], err, sizeof err) != 0) {
            fail_msg("%s", err);
        }
        assert_true(p.v[RIG_P_AXES] == 1.0);
        rig_params_axis_view(&p, 1u, &v);
        assert_same_params(&p, &v);
        rig_coeffs_t a, b;
        coeffs_of(&p, &a);
        coeffs_of(&v, &b);
        assert_memory_equal(&a, &b, sizeof a);
        /* the single-axis programs' conversion is the same */
        memset(&b, 0x5a, sizeof b);
        assert_int_equal(rig_single_axis_coeffs(&p, &b, err, sizeof err), 0);
        assert_memory_equal(&a, &b, sizeof a);
    }
}

static void test_single_axis_programs(void **state)
{
    (void)state;
    static rig_params_t p, q;
    rig_coeffs_t a, b;
    char err[RIG_PARAMS_ERR_LEN] = "";
    /* axis1.<key> is the shared key for the one axis, bit for bit */
    parse_ok(&p, "rate_hz = 2000\naxis1.controller.kp = 0.004\naxis1.limits.stroke_mm = 90\n");
    parse_ok(&q, "rate_hz = 2000\ncontroller.kp = 0.004\nlimits.stroke_mm = 90\n");
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    assert_int_equal(rig_single_axis_coeffs(&p, &a, err, sizeof err), 0);
    assert_int_equal(rig_single_axis_coeffs(&q, &b, err, sizeof err), 0);
    assert_memory_equal(&a, &b, sizeof a);
    assert_true(a.gains.kp_n == 4000000);
    /* and differs from the default */
    parse_ok(&q, "rate_hz = 2000\n");
    assert_int_equal(rig_single_axis_coeffs(&q, &b, err, sizeof err), 0);
    assert_true(b.gains.kp_n != a.gains.kp_n);
    /* a conversion error names the override's line and key as written */
    parse_ok(&p, "axis1.friction.coulomb_n = 10\n");
    assert_int_equal(rig_single_axis_coeffs(&p, &a, err, sizeof err), -1);
    assert_non_null(
        strstr(err, "plant.ini:1: axis1.friction.coulomb_n: only the hydraulic actuator"));
    parse_ok(&p, "friction.coulomb_n = 10\n");
    assert_int_equal(rig_single_axis_coeffs(&p, &a, err, sizeof err), -1);
    assert_non_null(strstr(err, "plant.ini:1: friction.coulomb_n: only the hydraulic actuator"));
    parse_ok(&p, "\naxis1.limits.stroke_mm = 300\n");
    assert_int_equal(rig_single_axis_coeffs(&p, &a, err, sizeof err), -1);
    assert_string_equal(
        err, "plant.ini:2: axis1.limits.stroke_mm: above the plant's actuator.stroke_mm");
    /* more than one axis: refused, naming the line of `axes` */
    parse_ok(&p, "rate_hz = 1000\n\naxes = 4\naxis4.controller.kp = 0.001\n");
    assert_int_equal(rig_single_axis_coeffs(&p, &a, err, sizeof err), -1);
    assert_string_equal(err, "plant.ini:3: axes: 4 axes are parsed, but a single-axis conversion "
                             "takes one (rig_params_to_target takes N)");
    parse_ok(&p, "axes = 2\n");
    assert_int_equal(rig_single_axis_coeffs(&p, &a, err, sizeof err), -1);
    assert_string_equal(err, "plant.ini:1: axes: 2 axes are parsed, but a single-axis conversion "
                             "takes one (rig_params_to_target takes N)");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table_flags),
        cmocka_unit_test(test_overrides_per_axis),
        cmocka_unit_test(test_axes_may_follow_the_axis_lines),
        cmocka_unit_test(test_axis_key_errors),
        cmocka_unit_test(test_view_without_overrides_is_the_params),
        cmocka_unit_test(test_single_axis_programs),
    };
    return cmocka_run_group_tests_name("plant parameters per axis", tests, NULL, NULL);
}
