/* rig_busload.c - worst-case CAN bus load (see rig_busload.h). */
#include "rig_busload.h"

#include "rig_can.h"
#include "rig_config.h"
#include "rig_proto.h"

uint32_t rig_busload_frame_bits(uint32_t dlc)
{
    RIG_ASSERT(dlc <= 8u);
    return 47u + 8u * dlc + (34u + 8u * dlc - 1u) / 4u;
}

uint64_t rig_busload_bits_per_s(const rig_busload_cfg_t *cfg)
{
    RIG_ASSERT(cfg != 0);
    /* bits in two seconds, so the streams' rate_hz / 2 frames/s stay whole */
    const uint64_t streams = 2u * (uint64_t)cfg->axes + cfg->valve + cfg->force + cfg->accel;
    const uint64_t pages =
        (cfg->axes > 1u) ? RIG_PROTO_COUNTER_PAGES_AXES : RIG_PROTO_COUNTER_PAGES;
    const uint64_t stream_bits = rig_busload_frame_bits(RIG_CAN_RIG_DRIVE_LENGTH);
    uint64_t two_s = streams * stream_bits * cfg->rate_hz;
    two_s += 2u * (1000u / RIG_CAN_RIG_STATUS_CYCLE_TIME_MS) *
             rig_busload_frame_bits(RIG_CAN_RIG_STATUS_LENGTH);
    two_s += 2u * (1000u / RIG_CAN_RIG_COUNTERS_CYCLE_TIME_MS) * pages *
             rig_busload_frame_bits(RIG_CAN_RIG_COUNTERS_LENGTH);
    two_s += 2u * (1000u / RIG_CAN_RIG_HEARTBEAT_CYCLE_TIME_MS) *
             rig_busload_frame_bits(RIG_CAN_RIG_HEARTBEAT_LENGTH);
    return (two_s + 1u) / 2u;
}

int rig_busload_fits(const rig_busload_cfg_t *cfg, uint32_t bitrate)
{
    return (bitrate == 0u) ||
           (rig_busload_bits_per_s(cfg) * 100u <= (uint64_t)bitrate * RIG_BUSLOAD_MAX_PERCENT);
}

uint32_t rig_busload_permille(uint64_t bits_per_s, uint32_t bitrate)
{
    RIG_ASSERT(bitrate > 0u);
    return (uint32_t)((bits_per_s * 1000u + bitrate / 2u) / bitrate);
}
