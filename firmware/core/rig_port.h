/* rig_port.h - what the target core needs from its port: a const vtable plus a
 * context pointer (the libcanard pattern). The core never calls the OS; time
 * comes in as an argument of every rig_target_* call.
 *
 * Required: tx. Optional entries may be NULL.
 */
#ifndef RIG_PORT_H
#define RIG_PORT_H

#include <stdint.h>

#include "rig_axes.h" /* rig_axes_coeffs_t */

typedef struct rig_port_vtable {
    /* Queue one classic CAN frame (11-bit id, len <= 8). Returns 0 when queued,
     * negative when the frame was dropped (the core counts nothing: the port
     * knows its own bus errors). Required. */
    int (*tx)(void *ctx, uint32_t id, const uint8_t *data, uint8_t len);

    /* Rebuild the plant coefficients of every axis for a new tick rate (a
     * RATE_HZ parameter write). The port owns the start-up conversion (floats
     * allowed there) and writes *ac (the same axes); returns 0 on success,
     * negative to refuse. Optional: when NULL, RATE_HZ is read-only
     * (UNSUPPORTED). */
    int (*set_rate)(void *ctx, uint32_t rate_hz, rig_axes_coeffs_t *ac);

    /* A state change happened (for logs). Optional. */
    void (*on_state)(void *ctx, unsigned state, unsigned faults);
} rig_port_vtable_t;

typedef struct rig_port {
    const rig_port_vtable_t *vt;
    void *ctx;
} rig_port_t;

#endif /* RIG_PORT_H */
