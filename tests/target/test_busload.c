/* Worst-case bus load of the target's traffic (rig_busload.h): the frame
 * bits of Davis et al. (2007) and the figures can_dbc/PROTOCOL.md states,
 * as exact integers. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "rig_busload.h"
#include "rig_can.h"
#include "rig_target.h"

static uint64_t load_accel(uint32_t rate_hz, uint8_t axes, uint8_t valve, uint8_t force,
                           uint8_t accel)
{
    const rig_busload_cfg_t c = { rate_hz, axes, valve, force, accel };
    return rig_busload_bits_per_s(&c);
}

static uint64_t load(uint32_t rate_hz, uint8_t axes, uint8_t valve, uint8_t force)
{
    return load_accel(rate_hz, axes, valve, force, 0u);
}

static void test_frame_bits(void **state)
{
    (void)state;
    /* 47 fixed bits + 8 n data bits + floor((34 + 8 n - 1) / 4) stuff bits */
    assert_int_equal(rig_busload_frame_bits(0u), 55u);
    assert_int_equal(rig_busload_frame_bits(2u), 75u); /* the heartbeat */
    assert_int_equal(rig_busload_frame_bits(8u), 135u);
    for (uint32_t n = 1u; n <= 8u; ++n) { /* each byte adds 8 bits and 2 stuff bits */
        assert_int_equal(rig_busload_frame_bits(n) - rig_busload_frame_bits(n - 1u), 10u);
    }
}

static void test_single_axis(void **state)
{
    (void)state;
    /* drive + response at 500 frames/s each, status 20/s, 5 counter pages 100/s,
     * heartbeat 50/s (2 bytes) */
    assert_int_equal(load(1000u, 1u, 0u, 0u),
                     2u * 500u * 135u + 20u * 135u + 100u * 135u + 50u * 75u);
    assert_int_equal(load(1000u, 1u, 0u, 0u), 154950u);
    assert_int_equal(rig_busload_permille(154950u, RIG_BUSLOAD_NOMINAL_BITRATE), 155u);
    assert_int_equal(load(5000u, 1u, 0u, 0u), 694950u); /* 69.5 % */
    assert_int_equal(load(250u, 1u, 0u, 0u), 53700u);
    /* the valve and force streams, 67,500 bit/s each at 1 kHz */
    assert_int_equal(load(1000u, 1u, 1u, 1u) - load(1000u, 1u, 0u, 0u), 135000u);
    /* an odd rate: rate / 2 frames/s per stream, rounded up overall */
    assert_int_equal(load(1001u, 1u, 0u, 0u), 154950u + 135u);
    assert_int_equal(load(1001u, 1u, 1u, 0u), 154950u + 135u + 67568u);
}

static void test_four_axes(void **state)
{
    (void)state;
    /* the four-poster issue's figure: 4 axes at 1 kHz, two samples a frame, with
     * status: 8 streams at 500 frames/s, status 20/s, 6 counter pages (page 5,
     * FAULTS_EXT, with 2 axes or more) 120/s, heartbeat 50/s */
    assert_int_equal(load(1000u, 4u, 0u, 0u),
                     8u * 500u * 135u + 20u * 135u + 120u * 135u + 50u * 75u);
    assert_int_equal(load(1000u, 4u, 0u, 0u), 562650u);
    assert_int_equal(rig_busload_permille(load(1000u, 4u, 0u, 0u), 1000000u), 563u);
    assert_int_equal(load(2000u, 4u, 0u, 0u), 1102650u); /* 110 %: cannot run */
    assert_int_equal(rig_busload_permille(load(1000u, 4u, 0u, 0u), 500000u), 1125u);
    /* page 5 comes with the second axis */
    assert_int_equal(load(1000u, 2u, 0u, 0u) - load(1000u, 1u, 0u, 0u),
                     2u * 500u * 135u + 20u * 135u);
    /* the remote sensors: 4 more streams; 83 % at 1 kHz, 42.8 % at 500 Hz */
    assert_int_equal(load_accel(1000u, 4u, 0u, 0u, 4u), 832650u);
    assert_int_equal(load_accel(500u, 4u, 0u, 0u, 4u), 427650u);
    assert_int_equal(rig_busload_permille(427650u, 1000000u), 428u);
    assert_int_equal(
        rig_busload_fits(&(const rig_busload_cfg_t){ 1000u, 4u, 0u, 0u, 4u }, 1000000u), 0);
    assert_int_equal(rig_busload_fits(&(const rig_busload_cfg_t){ 500u, 4u, 0u, 0u, 4u }, 1000000u),
                     1);
}

static void test_cycles_are_the_dbc_s(void **state)
{
    (void)state;
    /* the figures above assume the target's status period is the DBC's */
    assert_int_equal(RIG_TARGET_STATUS_PERIOD_US, 1000u * RIG_CAN_RIG_STATUS_CYCLE_TIME_MS);
    assert_int_equal(RIG_CAN_RIG_STATUS_CYCLE_TIME_MS, 50u);
    assert_int_equal(RIG_CAN_RIG_COUNTERS_CYCLE_TIME_MS, 50u);
    assert_int_equal(RIG_CAN_RIG_HEARTBEAT_CYCLE_TIME_MS, 20u);
    /* frames per second are 1000 / cycle: whole only for cycles dividing 1000 */
    assert_int_equal(1000u % RIG_CAN_RIG_STATUS_CYCLE_TIME_MS, 0u);
    assert_int_equal(1000u % RIG_CAN_RIG_COUNTERS_CYCLE_TIME_MS, 0u);
    assert_int_equal(1000u % RIG_CAN_RIG_HEARTBEAT_CYCLE_TIME_MS, 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_bits),
        cmocka_unit_test(test_single_axis),
        cmocka_unit_test(test_four_axes),
        cmocka_unit_test(test_cycles_are_the_dbc_s),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
