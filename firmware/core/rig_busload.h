/* rig_busload.h - the worst-case CAN bus load of a target's traffic, from the
 * frame lengths and cycle times the DBC gives (firmware/generated/rig_can.h),
 * integer only.
 *
 * A classic CAN data frame with an 11-bit id and n data bytes takes at most
 *   47 + 8 n + floor((34 + 8 n - 1) / 4) bits
 * on the bus: 47 fixed bits (SOF, id, RTR, IDE, r0, DLC, CRC and its
 * delimiter, ACK, EOF, and the 3-bit interframe space) and the stuff bits at
 * their worst, one per 4 bits of the 34 + 8 n stuffed ones (Davis, Burns,
 * Bril and Lukkien, "Controller Area Network (CAN) schedulability analysis",
 * Real-Time Systems 35, 2007). That is 135 bits for 8 bytes, 75 for the
 * 2-byte heartbeat.
 *
 * The traffic of one target (can_dbc/PROTOCOL.md, "Bus load"):
 *   per axis, two samples a frame: RIG_DRIVE and RIG_RESPONSE, and RIG_VALVE
 *   RIG_FORCE and RIG_ACCEL when streamed, rate_hz / 2 frames/s each;
 *   RIG_STATUS and the RIG_COUNTERS pages every status cycle (five pages,
 *   six with 2 axes or more);
 *   the host's RIG_HEARTBEAT every heartbeat cycle.
 * Commands and parameter requests and answers come one at a time and are not
 * counted. 1 axis at 1 kHz is 154,950 bit/s (15.5 % of 1 Mbit/s), at 5 kHz
 * 694,950 (69.5 %); 4 axes at 1 kHz 562,650 (56.3 %), 832,650 (83.3 %)
 * with their four remote sensors (500 Hz: 427,650, 42.8 %).
 */
#ifndef RIG_BUSLOAD_H
#define RIG_BUSLOAD_H

#include <stdint.h>

/* The bit rate the figures are given against when the bus's own is not
 * known (vcan has none), bit/s. */
#define RIG_BUSLOAD_NOMINAL_BITRATE 1000000u

/* The bit rates a plant file's target.bus_bitrate may give, bit/s (classic
 * CAN from 125 kbit/s, where one axis carries 250 Hz, to 1 Mbit/s), and the largest worst-case load a target
 * accepts on a bus of known bit rate, percent. */
#define RIG_BUSLOAD_BITRATE_MIN 125000u
#define RIG_BUSLOAD_BITRATE_MAX 1000000u
#define RIG_BUSLOAD_MAX_PERCENT 60

/* What a target sends and receives, per tick and per cycle. */
typedef struct rig_busload_cfg {
    uint32_t rate_hz; /* control tick, Hz (two samples a stream frame) */
    uint8_t axes;     /* axes, each with a drive and a response stream */
    uint8_t valve;    /* axes that also stream RIG_VALVE */
    uint8_t force;    /* axes that also stream RIG_FORCE */
    uint8_t accel;    /* axes that also stream RIG_ACCEL (a coupled specimen's sensors) */
} rig_busload_cfg_t;

/* Worst-case bits of a classic CAN data frame, 11-bit id, `dlc` <= 8 bytes. */
uint32_t rig_busload_frame_bits(uint32_t dlc);

/* Worst-case bits per second of the traffic `cfg` describes (rounded up). */
uint64_t rig_busload_bits_per_s(const rig_busload_cfg_t *cfg);

/* 1 when `cfg`'s worst-case load is at most RIG_BUSLOAD_MAX_PERCENT of
 * `bitrate`, or `bitrate` is 0 (not known: not checked); else 0. */
int rig_busload_fits(const rig_busload_cfg_t *cfg, uint32_t bitrate);

/* `bits_per_s` in tenths of a percent of `bitrate` (> 0), rounded to nearest. */
uint32_t rig_busload_permille(uint64_t bits_per_s, uint32_t bitrate);

#endif /* RIG_BUSLOAD_H */
