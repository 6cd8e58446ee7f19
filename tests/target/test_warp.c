/* The warp limit between coupled axes (rig_warp.h): a tick within the
 * bound is untouched; one beyond it is scaled back onto the bound along its
 * step, every axis between its last and its new reference; a held position
 * beyond a lowered bound stays held. Random cases from a fixed seed. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "test_rand.h"

#include "rig_warp.h"

#define CASES 20000u
#define MM    65536

static void test_four_poster_example(void **state)
{
    (void)state;
    const int32_t one = 1 << 24;
    const int32_t w[4] = { one, -one, -one, one };
    const int32_t prev[4] = { 0, 0, 0, 0 };
    int32_t s[4] = { 10 * MM, 0, 0, 0 }; /* warp 10 mm */
    assert_int_equal(rig_warp_q16(w, s, 4u), 10 * MM);
    assert_int_equal(rig_warp_limit(w, prev, s, 4u, 20 * MM), 0); /* within 20 mm */
    assert_int_equal(s[0], 10 * MM);
    /* 40 mm on corner 1, 8 mm of heave on all: warp 40 mm against 20 -> half the step */
    int32_t t[4] = { 48 * MM, 8 * MM, 8 * MM, 8 * MM };
    assert_int_equal(rig_warp_limit(w, prev, t, 4u, 20 * MM), 1);
    assert_int_equal(t[0], 24 * MM);
    assert_int_equal(t[1], 4 * MM);
    assert_int_equal(t[2], 4 * MM);
    assert_int_equal(t[3], 4 * MM);
    assert_int_equal(rig_warp_q16(w, t, 4u), 20 * MM);
    /* negative side */
    int32_t u[4] = { 0, 30 * MM, 0, 0 };
    assert_int_equal(rig_warp_limit(w, prev, u, 4u, 20 * MM), 1);
    /* one LSB beyond is beyond; exactly on the bound is within */
    int32_t edge[4] = { 20 * MM + 1, 0, 0, 0 };
    assert_int_equal(rig_warp_limit(w, prev, edge, 4u, 20 * MM), 1);
    assert_true(edge[0] <= 20 * MM && edge[0] >= 20 * MM - 1);
    int32_t on[4] = { 20 * MM, 0, 0, 0 };
    assert_int_equal(rig_warp_limit(w, prev, on, 4u, 20 * MM), 0);
    /* lambda = 2/3 rounds down: 1 LSB inside the bound */
    assert_int_equal(rig_warp_q16(w, u, 4u), -20 * MM + 1);
}

static void test_random_ticks_land_on_the_bound(void **state)
{
    (void)state;
    unsigned limited = 0u;
    for (unsigned c = 0u; c < CASES; ++c) {
        const unsigned n = 2u + (unsigned)(next() % (RIG_MAX_AXES - 1u));
        int32_t w[RIG_MAX_AXES], prev[RIG_MAX_AXES], s[RIG_MAX_AXES], orig[RIG_MAX_AXES];
        int64_t wsum = 0;
        for (unsigned a = 0u; a < n; ++a) {
            w[a] = (int32_t)uniform(-RIG_WARP_WEIGHT_MAX_Q24, RIG_WARP_WEIGHT_MAX_Q24);
            wsum += abs64(w[a]);
            prev[a] = (int32_t)uniform(-500 * MM, 500 * MM);
            const int64_t step = uniform(-(1 << 26), 1 << 26) >> uniform(0, 20);
            int64_t x = prev[a] + step;
            x = (x > 500 * MM) ? 500 * MM : ((x < -500 * MM) ? -500 * MM : x);
            s[a] = orig[a] = (int32_t)x;
        }
        const int64_t w_prev = rig_warp_q16(w, prev, n);
        const int64_t max = abs64(w_prev) + uniform(1, 50 * MM);
        if (max > INT32_MAX) {
            continue;
        }
        const int r = rig_warp_limit(w, prev, s, n, (int32_t)max);
        const int64_t w_new = rig_warp_q16(w, s, n);
        const int64_t w_orig = rig_warp_q16(w, orig, n);
        const int64_t tol = wsum / (1 << 24) + 1;
        assert_int_equal(r, abs64(w_orig) > max);
        assert_true(abs64(w_new) <= max + tol);
        for (unsigned a = 0u; a < n; ++a) { /* between prev and the new sample */
            const int32_t lo = prev[a] < orig[a] ? prev[a] : orig[a];
            const int32_t hi = prev[a] < orig[a] ? orig[a] : prev[a];
            assert_true(s[a] >= lo && s[a] <= hi);
            if (r == 0) {
                assert_true(s[a] == orig[a]);
            }
        }
        if (r == 1) { /* on the bound, not short of it */
            const int64_t den = abs64(w_orig - w_prev);
            assert_true(abs64(w_new) >= max - tol - den / (1 << 30) - 1);
            ++limited;
        }
    }
    assert_true(limited > CASES / 10u);
}

static void test_held_position_beyond_a_lowered_bound(void **state)
{
    (void)state;
    const int32_t one = 1 << 24;
    const int32_t w[2] = { one, -one };
    const int32_t prev[2] = { 30 * MM, 0 }; /* warp 30 mm, the bound now 20 */
    int32_t s[2] = { 31 * MM, 0 };
    assert_int_equal(rig_warp_limit(w, prev, s, 2u, 20 * MM), 1);
    assert_int_equal(s[0], 30 * MM);
    assert_int_equal(s[1], 0);
    int32_t back[2] = { 25 * MM, 0 }; /* a step back towards the bound is taken */
    assert_int_equal(rig_warp_limit(w, prev, back, 2u, 20 * MM), 1);
    assert_int_equal(back[0], 25 * MM);
    /* across the band to beyond the other side: onto that side's bound */
    int32_t over[2] = { 0, 60 * MM };
    assert_int_equal(rig_warp_limit(w, prev, over, 2u, 20 * MM), 1);
    assert_true(rig_warp_q16(w, over, 2u) >= -20 * MM && rig_warp_q16(w, over, 2u) <= -20 * MM + 1);
    assert_true(over[0] > 0 && over[0] < 30 * MM && over[1] > 0 && over[1] < 60 * MM);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_four_poster_example),
        cmocka_unit_test(test_random_ticks_land_on_the_bound),
        cmocka_unit_test(test_held_position_beyond_a_lowered_bound),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
