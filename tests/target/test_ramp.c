/* The safe ramp of 1..N axes (rig_ramp.h): with one axis it is the
 * single-axis recurrence bit for bit; with several, every moving axis keeps
 * moving until the same tick and none moves after it, no axis decelerates by
 * more than its limit, and a stroke clamp on one axis stops all of them in
 * the same tick. Random cases from a fixed seed. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "test_rand.h"

#include "rig_ramp.h"

#define CASES 4000u
#define BIG   ((int64_t)1 << 60) /* a stroke no case reaches: 2^41 + 2^38 * 20000 < 2^60 */

/* steps up to 40 mm/tick, decelerations from 1 LSB to 0.1 mm/tick^2 */
static void random_axis(int64_t *s0, int64_t *amax)
{
    const int64_t mag = (int64_t)1 << uniform(0, 37);
    *s0 = uniform(-mag, mag);
    *amax = uniform(1, (int64_t)1 << uniform(0, 28));
    if ((next() & 7u) == 0u) {
        *s0 = 0; /* an axis at rest */
    }
}

/* The single-axis ramp as it was before rig_ramp.h (the oracle). */
static void oracle_tick(int64_t *pos, int64_t *s, int64_t a, int64_t half)
{
    *s = (*s > a) ? (*s - a) : ((*s < -a) ? (*s + a) : 0);
    *pos += *s;
    if ((*pos > half) || (*pos < -half)) {
        *pos = (*pos > half) ? half : -half;
        *s = 0;
    }
}

static void test_one_axis_is_the_single_axis_ramp(void **state)
{
    (void)state;
    for (unsigned c = 0u; c < CASES; ++c) {
        int64_t s0, a;
        random_axis(&s0, &a);
        const int64_t half = uniform(1, (int64_t)1 << 41);
        int64_t pos = uniform(-half, half), s = s0;
        rig_ramps_t r;
        rig_ramps_start(&r, 1u, &pos, &s0, &a);
        assert_int_equal(r.ticks, (abs64(s0) + a - 1) / a);
        for (int64_t k = 0; k <= r.ticks + 2 && k < 4000; ++k) {
            const bool still = rig_ramps_tick(&r, &half);
            oracle_tick(&pos, &s, a, half);
            assert_true(r.ax[0].pos_q32 == pos);
            assert_true(r.ax[0].step_q32 == s);
            assert_true(still == (s == 0));
        }
    }
}

static void test_axes_stop_in_the_same_tick(void **state)
{
    (void)state;
    const int64_t half[RIG_MAX_AXES] = { BIG, BIG, BIG, BIG };
    unsigned long uniform_axes = 0u;
    for (unsigned c = 0u; c < CASES; ++c) {
        const unsigned n = 2u + (unsigned)(next() % (RIG_MAX_AXES - 1u));
        int64_t pos[RIG_MAX_AXES], s0[RIG_MAX_AXES], a[RIG_MAX_AXES], prev[RIG_MAX_AXES];
        int64_t t_max = 0;
        for (unsigned i = 0u; i < n; ++i) {
            random_axis(&s0[i], &a[i]);
            pos[i] = uniform(-((int64_t)1 << 40), (int64_t)1 << 40);
            prev[i] = s0[i];
            const int64_t t_i = (abs64(s0[i]) + a[i] - 1) / a[i];
            t_max = (t_i > t_max) ? t_i : t_max;
        }
        if (t_max > 20000) {
            continue; /* a slow ramp: its property is the same, the run long */
        }
        rig_ramps_t r;
        rig_ramps_start(&r, n, pos, s0, a);
        assert_true(r.ticks == t_max);
        int64_t moved[RIG_MAX_AXES] = { 0 };
        for (int64_t k = 1; k <= t_max + 3; ++k) {
            const bool still = rig_ramps_tick(&r, half);
            for (unsigned i = 0u; i < n; ++i) {
                const int64_t s = r.ax[i].step_q32;
                moved[i] += s;
                /* moving until tick T exactly, still after it */
                if (s0[i] != 0 && k < t_max) {
                    assert_true(s != 0);
                } else if (k >= t_max) {
                    assert_true(s == 0);
                }
                /* never beyond the deceleration limit, never reversing */
                assert_true(abs64(s - prev[i]) <= a[i]);
                assert_true(abs64(s) <= abs64(prev[i]));
                assert_true((s == 0) || ((s > 0) == (s0[i] > 0)));
                /* the uniform axes within 1 LSB of s0 (T - k) / T */
                if (!r.ax[i].lead && k <= t_max) {
                    const int64_t ideal_num = abs64(s0[i]) * (t_max - k); /* < 2^53 */
                    const int64_t d = abs64(s) * t_max - ideal_num;
                    assert_true(d >= 0 && d < t_max);
                    ++uniform_axes;
                }
                prev[i] = s;
            }
            assert_true(still == (k >= t_max));
        }
        for (unsigned i = 0u; i < n; ++i) {
            assert_true(r.ax[i].pos_q32 == pos[i] + moved[i]);
        }
    }
    assert_true(uniform_axes > 100000u); /* the property was exercised */
}

static void test_stroke_clamp_stops_every_axis(void **state)
{
    (void)state;
    /* four axes at 20, -10, 5, 1 mm/tick (Q32.32), 0.01 mm/tick^2; axis 2
     * (index 1) is 30 mm from its stroke and reaches it first */
    const int64_t mm = (int64_t)1 << 32;
    const int64_t pos[RIG_MAX_AXES] = { 0, -70 * mm, 0, 0 };
    const int64_t s0[RIG_MAX_AXES] = { 20 * mm, -10 * mm, 5 * mm, 1 * mm };
    const int64_t a[RIG_MAX_AXES] = { mm / 100, mm / 100, mm / 100, mm / 100 };
    const int64_t half[RIG_MAX_AXES] = { 1000 * mm, 100 * mm, 1000 * mm, 1000 * mm };
    rig_ramps_t r;
    rig_ramps_start(&r, 4u, pos, s0, a);
    assert_true(r.ticks == (20 * mm + a[0] - 1) / a[0]); /* 2001: a rounds down */
    assert_true(r.ax[0].lead && !r.ax[1].lead);
    int64_t k = 0;
    bool still = false;
    while (!still && k < 100) {
        still = rig_ramps_tick(&r, half);
        ++k;
        if (!still) {
            for (unsigned i = 0u; i < 4u; ++i) {
                assert_true(r.ax[i].step_q32 != 0);
            }
        }
    }
    assert_true(still);
    assert_true(k == 4); /* -70 - 9.995 - 9.99 - 9.985 - 9.98 < -100 mm */
    assert_true(r.ax[1].pos_q32 == -100 * mm);
    for (unsigned i = 0u; i < 4u; ++i) {
        assert_true(r.ax[i].step_q32 == 0);
    }
    for (int j = 0; j < 10; ++j) { /* and still after it */
        assert_true(rig_ramps_tick(&r, half));
        assert_true(r.ax[1].pos_q32 == -100 * mm);
    }
}

static void test_at_rest(void **state)
{
    (void)state;
    const int64_t pos[2] = { 5, -7 }, s0[2] = { 0, 0 }, a[2] = { 3, 1 };
    const int64_t half[2] = { BIG, BIG };
    rig_ramps_t r;
    rig_ramps_start(&r, 2u, pos, s0, a);
    assert_true(r.ticks == 0);
    assert_true(rig_ramps_tick(&r, half));
    assert_true(r.ax[0].pos_q32 == 5 && r.ax[1].pos_q32 == -7);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_one_axis_is_the_single_axis_ramp),
        cmocka_unit_test(test_axes_stop_in_the_same_tick),
        cmocka_unit_test(test_stroke_clamp_stops_every_axis),
        cmocka_unit_test(test_at_rest),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
