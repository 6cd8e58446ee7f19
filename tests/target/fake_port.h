/* fake_port.h - the blank port of the target tests (and the fuzz harness):
 * records every transmitted frame, no bus. */
#ifndef FAKE_PORT_H
#define FAKE_PORT_H

#include <stdint.h>
#include <string.h>

#include "rig_axes_coeffs.h"
#include "rig_coeffs.h"
#include "rig_target.h"

#define FAKE_MAX_FRAMES 8192u

typedef struct fake_frame {
    uint32_t id;
    uint8_t len;
    uint8_t data[8];
} fake_frame_t;

typedef struct fake_port {
    fake_frame_t frames[FAKE_MAX_FRAMES];
    uint32_t n;     /* frames sent since a test last set it to 0; frames[] keeps the last
                         FAKE_MAX_FRAMES of them (slot n % FAKE_MAX_FRAMES) */
    uint32_t total; /* ever sent */
    int set_rate_ok;
    const rig_params_t *plant; /* converted again at a new rate; NULL: the defaults */
} fake_port_t;

static int fake_tx(void *ctx, uint32_t id, const uint8_t *data, uint8_t len)
{
    fake_port_t *p = ctx;
    fake_frame_t *f = &p->frames[p->n % FAKE_MAX_FRAMES];
    f->id = id;
    f->len = len;
    memcpy(f->data, data, len);
    ++p->n;
    ++p->total;
    return 0;
}

static int fake_set_rate(void *ctx, uint32_t rate_hz, rig_axes_coeffs_t *coeffs)
{
    fake_port_t *p = ctx;
    rig_params_t q;
    char err[RIG_PARAMS_ERR_LEN];
    if (!p->set_rate_ok) {
        return -1;
    }
    if (p->plant != NULL) {
        q = *p->plant;
    } else {
        rig_params_defaults(&q);
    }
    q.v[RIG_P_RATE_HZ] = (double)rate_hz;
    return rig_params_to_target(&q, coeffs, err, sizeof err);
}

static const rig_port_vtable_t fake_vtable = { fake_tx, fake_set_rate, NULL };

/* Default plant coefficients through the one start-up conversion. */
static inline int fake_default_coeffs(rig_coeffs_t *c)
{
    rig_params_t q;
    char err[RIG_PARAMS_ERR_LEN];
    rig_params_defaults(&q);
    return rig_params_to_coeffs(&q, c, err, sizeof err);
}

/* rig_target_init of a single-axis rig (its coefficients as one axis). */
static inline rig_target_result_t fake_init_one(rig_target_t *t, const rig_target_config_t *cfg,
                                                const rig_coeffs_t *c, const rig_port_t *port,
                                                uint32_t now_us)
{
    static rig_axes_coeffs_t ac;
    rig_axes_coeffs_single(&ac, c);
    return rig_target_init(t, cfg, &ac, port, now_us);
}

#endif /* FAKE_PORT_H */
