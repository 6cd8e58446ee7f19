/* rig_target_internal.h - what the units of the target core share among
 * themselves (rig_target.c, rig_ramp.c, rig_target_param.c). Not for ports:
 * a port uses rig_target.h only.
 */
#ifndef RIG_TARGET_INTERNAL_H
#define RIG_TARGET_INTERNAL_H

#include <stdint.h>

#include "rig_target.h"

/* ---- rig_target.c */
/* The next alive counter of a transmitted message kind (mod 16): axis 1's,
 * or the 0-based axis's of a per-axis stream. */
uint8_t rig_target_next_counter(rig_target_t *t, rig_msg_t msg);
uint8_t rig_target_next_counter_axis(rig_target_t *t, rig_msg_t msg, unsigned axis);
/* Queues an encoded frame of `len` bytes (nothing when len <= 0). */
void rig_target_tx(rig_target_t *t, rig_msg_t msg, const uint8_t *buf, int len);
/* Runs one tick of every axis at references ref_q16[axis] and pairs its
 * response samples. */
void rig_target_step_loop(rig_target_t *t, const int32_t ref_q16[]);
/* Sends one RIG_STATUS frame now (no counter pages): on a change of STATE
 * or the end of the safe ramp. */
void rig_target_send_status_frame(rig_target_t *t);
/* Sends the last, half-filled response frame, if any. */
void rig_target_flush(rig_target_t *t);
/* 1 when ac's axes at `rate_hz` with these streams (`valve` axes streaming
 * RIG_VALVE, axis 1's force, every axis's remote sensor) fit the bus of
 * ac->axis[0].bus_bitrate (rig_busload.h; 0, not known: always). */
int rig_target_bus_fits(const rig_axes_coeffs_t *ac, uint32_t rate_hz, unsigned valve, bool force,
                        bool accel);
/* The axes that stream RIG_VALVE now. */
unsigned rig_target_valve_streams(const rig_target_t *t);

/* ---- rig_ramp.c: the safe ramp (PROTOCOL.md) */
/* Starts the ramp from the last reference with its last velocity, clamped to
 * the velocity limit. */
void rig_ramp_start(rig_target_t *t);
/* One ramp tick: decelerate at the acceleration limit to a standstill inside
 * the software stroke, hold there for RIG_TARGET_SETTLE_MS, then end the ramp
 * (t->ramping false, the last response frame flushed). */
void rig_ramp_tick(rig_target_t *t);

/* ---- rig_target_param.c: the parameter protocol */
/* Answers one CRC- and counter-valid RIG_PARAM_REQUEST with its RIG_PARAM_ACK. */
void rig_target_on_param(rig_target_t *t, const rig_proto_param_t *p);

#endif /* RIG_TARGET_INTERNAL_H */
