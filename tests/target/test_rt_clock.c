/* The real-time loop's timing (rig_rt_clock_*, firmware/ports/linux/rig_rt.h),
 * as rigtarget and bench_target_jitter run it: model time starts when ticks
 * become due, a late wake-up runs the missed ticks in bursts of at most
 * RIG_RT_MAX_BURST, a loop still behind sleeps RIG_RT_MIN_SLEEP_NS anyway, and
 * with nothing due the next tick time follows the clock. Pure functions of
 * the times given: no clock is read here. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "rig_rt.h"

#define MS 1000000u /* ns */

/* Ticks the loop runs in one burst at t, and their lateness. */
static unsigned burst(rig_rt_clock_t *c, uint64_t t, uint64_t late[RIG_RT_MAX_BURST + 1])
{
    unsigned n = 0u;
    uint64_t l = 0u;
    while (rig_rt_clock_take(c, t, n, MS, &l)) {
        late[n++] = l;
    }
    return n;
}

static void test_model_time_starts_when_ticks_become_due(void **state)
{
    rig_rt_clock_t c;
    uint64_t late[RIG_RT_MAX_BURST + 1];
    int behind = -1;
    (void)state;
    rig_rt_clock_init(&c, 5 * MS);
    rig_rt_clock_due(&c, 0, 5 * MS);
    /* nothing due: the next tick time moves past the clock, a period ahead */
    assert_int_equal(rig_rt_clock_wake(&c, 0, 7 * MS + 300u, MS, &behind), 8 * MS + 300u);
    assert_int_equal(behind, 0);
    /* the drive starts at 9.5 ms: its first tick at once, on time */
    rig_rt_clock_due(&c, 1, 9 * MS + MS / 2u);
    assert_int_equal(burst(&c, 9 * MS + MS / 2u, late), 1u);
    assert_int_equal(late[0], 0u);
    /* then one a period: the wake-up is for 10.5 ms, and a tick 40 us late */
    rig_rt_clock_due(&c, 1, 9 * MS + MS / 2u + 1000u);
    assert_int_equal(rig_rt_clock_wake(&c, 1, 9 * MS + MS / 2u + 1000u, MS, &behind),
                     10 * MS + MS / 2u);
    assert_int_equal(behind, 0);
    assert_int_equal(burst(&c, 10 * MS + MS / 2u + 40000u, late), 1u);
    assert_int_equal(late[0], 40000u);
    /* still due: no restart of the model time on the next call */
    rig_rt_clock_due(&c, 1, 10 * MS + MS / 2u + 50000u);
    assert_int_equal(burst(&c, 10 * MS + MS / 2u + 50000u, late), 0u);
}

static void test_a_late_wake_up_catches_up_in_bursts(void **state)
{
    rig_rt_clock_t c;
    uint64_t late[RIG_RT_MAX_BURST + 1];
    int behind = -1;
    unsigned k;
    (void)state;
    rig_rt_clock_init(&c, 0u);
    rig_rt_clock_due(&c, 1, 0u);
    assert_int_equal(burst(&c, 0u, late), 1u);
    /* a wake-up 11.2 ms late: ticks 1..8 in the first burst (model time nominal) */
    assert_int_equal(burst(&c, 12 * MS + 200000u, late), RIG_RT_MAX_BURST);
    for (k = 0u; k < RIG_RT_MAX_BURST; ++k) {
        assert_int_equal(late[k], (12u - (k + 1u)) * MS + 200000u);
    }
    /* still behind (ticks 9..12 are due): a short sleep anyway, not the next tick */
    assert_int_equal(rig_rt_clock_wake(&c, 1, 12 * MS + 300000u, MS, &behind),
                     12 * MS + 300000u + RIG_RT_MIN_SLEEP_NS);
    assert_int_equal(behind, 1);
    /* the next burst runs the rest, then the loop is on time again */
    assert_int_equal(burst(&c, 12 * MS + 400000u, late), 4u);
    assert_int_equal(late[3], 400000u);
    assert_int_equal(rig_rt_clock_wake(&c, 1, 12 * MS + 450000u, MS, &behind), 13 * MS);
    assert_int_equal(behind, 0);
    /* behind is optional */
    assert_int_equal(rig_rt_clock_wake(&c, 1, 12 * MS + 450000u, MS, NULL), 13 * MS);
}

static void test_nothing_due_after_a_drive_follows_the_clock(void **state)
{
    rig_rt_clock_t c;
    uint64_t late[RIG_RT_MAX_BURST + 1];
    int behind = -1;
    (void)state;
    rig_rt_clock_init(&c, 0u);
    rig_rt_clock_due(&c, 1, 0u);
    assert_int_equal(burst(&c, 0u, late), 1u);
    /* the drive ended; 3.7 ms later, with the next tick time 1 ms long past:
     * it moves to a period from now, not to the missed tick times */
    rig_rt_clock_due(&c, 0, 3 * MS + 700000u);
    assert_int_equal(rig_rt_clock_wake(&c, 0, 3 * MS + 700000u, MS, &behind), 4 * MS + 700000u);
    assert_int_equal(behind, 0);
    /* a new drive starts its own model time */
    rig_rt_clock_due(&c, 1, 4 * MS + 900000u);
    assert_int_equal(burst(&c, 4 * MS + 900000u, late), 1u);
    assert_int_equal(late[0], 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_model_time_starts_when_ticks_become_due),
        cmocka_unit_test(test_a_late_wake_up_catches_up_in_bursts),
        cmocka_unit_test(test_nothing_due_after_a_drive_follows_the_clock),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
