/* rig_hydraulic.c - orifice-law valve flow and chamber pressures (see
 * rig_hydraulic.h for the equations, the step and every Q format). */
#include "rig_hydraulic.h"

#include "rig_fixed.h"

#define Q30_ONE   ((int64_t)1 << 30)
#define NET_BOUND ((int64_t)1 << 32) /* 2^16 mm/s in Q16.16 */
#define F_BOUND   ((int64_t)1 << 32) /* 4 in Q1.30 */

void rig_hyd_init(rig_hyd_t *s, const rig_hyd_coeffs_t *c)
{
    RIG_ASSERT(s != 0 && c != 0);
    s->p_q30[0] = c->p_init_q30[0];
    s->p_q30[1] = c->p_init_q30[1];
    s->clamp_hits = 0u;
}

/* Non-negative helpers: round(x / 2^s) (s >= 1) and round(a / b) (b > 0). */
static inline uint64_t ushr(uint64_t x, unsigned s)
{
    return (x + ((uint64_t)1 << (s - 1u))) >> s;
}
static inline uint64_t udiv(uint64_t a, uint64_t b)
{
    return (a + b / 2u) / b;
}

/* An open land (0 < qf <= 2^30): its flow Vq a S(y) into *q (mm/s Q16.16)
 * and its slope Vq a S'(y) into *k (Q24.8). */
static inline void land(const rig_hyd_coeffs_t *c, uint64_t qf, int32_t y, uint64_t *q, uint64_t *k)
{
    if (y >= c->delta_q30) {
        /* turbulent: S = sqrt(y), S' = 1 / (2 sqrt(y)); y >= delta >= 2^-13 */
        int32_t s, r;
        rig_sqrt_q30(y, &s, &r);
        *q += ushr(qf * (uint32_t)s, 30);
        *k += ushr(qf * (uint32_t)r, 33); /* Q16.16 * Q8.24 / 2 -> Q24.8 */
        return;
    }
    /* laminar: t = y / delta in [0, 1), S = sqrt(delta) t (5 - t^2) / 4,
     * S' = (5 - 3 t^2) / (4 sqrt(delta)) */
    const uint64_t t = ushr((uint64_t)(uint32_t)y * (uint32_t)c->inv_delta_q16, 16);
    const uint64_t t2 = ushr(t * t, 30);
    const uint64_t poly = ushr(t * (5u * (uint64_t)Q30_ONE - t2), 30); /* t (5 - t^2) <= 4 */
    const uint64_t sl = ushr(poly * (uint32_t)c->sqrt_delta_q30, 32);  /* / 4, Q1.30 */
    *q += ushr(qf * sl, 30);
    const uint64_t ds = ushr((5u * (uint64_t)Q30_ONE - 3u * t2) * (uint32_t)c->lam_c_q16, 30);
    *k += ushr(qf * ds, 24);
}

void rig_hyd_land(const rig_hyd_coeffs_t *c, int64_t qf_q16, int32_t y_q30, int64_t *q_q16,
                  int64_t *k_q8)
{
    if (qf_q16 > 0) {
        uint64_t q = 0u, k = 0u;
        land(c, (uint64_t)qf_q16, y_q30, &q, &k);
        *q_q16 += (int64_t)q;
        *k_q8 += (int64_t)k;
    }
}

/* The pressure change of one chamber over the substep, Q1.30:
 * h f phi(z) with h f = h B net / L and z = w / L, w = h B K (all mm). */
static RIG_ALWAYS_INLINE int64_t chamber_step(const rig_hyd_coeffs_t *c, int64_t net_q16,
                                              uint64_t k_q8, uint64_t len)
{
    net_q16 = rig_clamp_s64(net_q16, -NET_BOUND, NET_BOUND);
    const int64_t hbnet_q16 = rig_rshift_round(net_q16 * c->hb_q30, 30); /* h B net, mm */
    const uint64_t w_q16 = ushr(k_q8 * (uint32_t)c->hb_q30, 22);         /* h B K, mm */
    if (w_q16 <= len) {
        /* z <= 1: 1/L once, then z and h f by products */
        const uint64_t r_q30 = udiv((uint64_t)1 << 46, len);
        const uint64_t z = ushr(w_q16 * r_q30, 30); /* Q16.16, <= 1 */
        const int64_t f =
            rig_clamp_s64(rig_rshift_round(hbnet_q16 * (int64_t)r_q30, 16), -F_BOUND, F_BOUND);
        if (z == 0u) {
            return f; /* phi(0) = 1: a shut chamber without leakage */
        }
        const uint64_t six = 6u << 16;
        const uint64_t phi = udiv((six + z) << 30, six + 4u * z + ushr(z * z, 16));
        return rig_rshift_round(f * (int64_t)phi, 30);
    }
    /* z > 1 (so K > 0): u = net / K, t = 1/z = L / w, psi(t) = z phi(z) */
    const int64_t u = rig_clamp_s64(rig_div_round(net_q16 * ((int64_t)1 << 22), (int64_t)k_q8),
                                    -F_BOUND, F_BOUND);
    const uint64_t t = udiv(len << 24, w_q16); /* Q8.24, < 1 */
    const uint64_t one = (uint64_t)1 << 24;
    const uint64_t psi = udiv((one + 6u * t) << 30, one + 4u * t + 6u * ushr(t * t, 24));
    return rig_rshift_round(u * (int64_t)psi, 30);
}

static int32_t clamp_pressure(rig_hyd_t *s, int64_t p)
{
    if (p < 0 || p > Q30_ONE) {
        rig_count(&s->clamp_hits);
        return (int32_t)rig_clamp_s64(p, 0, Q30_ONE);
    }
    return (int32_t)p;
}

void rig_hyd_step(rig_hyd_t *s, const rig_hyd_coeffs_t *c, int32_t xs_mid_q29, int32_t v_q16,
                  int32_t x_mid_q16)
{
    const int64_t p1 = s->p_q30[0], p2 = s->p_q30[1];
    /* land openings a+ (supply -> 1, 2 -> return) and a- (supply -> 2, 1 -> return) */
    const int64_t ap = (int64_t)xs_mid_q29 - c->lap_q29;
    const int64_t am = -(int64_t)xs_mid_q29 - c->lap_q29;
    uint64_t in1 = 0u, out1 = 0u, in2 = 0u, out2 = 0u, k1 = 0u, k2 = 0u;
    if (ap > 0) {
        land(c, ushr((uint64_t)(uint32_t)c->vq_q16[0] * (uint64_t)ap, 29), (int32_t)(Q30_ONE - p1),
             &in1, &k1);
        land(c, ushr((uint64_t)(uint32_t)c->vq_q16[1] * (uint64_t)ap, 29), (int32_t)p2, &out2, &k2);
    }
    if (am > 0) {
        land(c, ushr((uint64_t)(uint32_t)c->vq_q16[0] * (uint64_t)am, 29), (int32_t)p1, &out1, &k1);
        land(c, ushr((uint64_t)(uint32_t)c->vq_q16[1] * (uint64_t)am, 29), (int32_t)(Q30_ONE - p2),
             &in2, &k2);
    }
    /* leakage across the piston, 1 -> 2 */
    const int64_t dp = p1 - p2;
    const int64_t leak1 = rig_rshift_round(dp * c->gl_q16[0], 30);
    const int64_t leak2 = rig_rshift_round(dp * c->gl_q16[1], 30);
    k1 += (uint32_t)c->gl_q16[0] >> 8;
    k2 += (uint32_t)c->gl_q16[1] >> 8;
    /* chamber lengths at the midpoint, never below the dead volume's */
    const int64_t l1 = (int64_t)c->len0_q16[0] + x_mid_q16;
    const int64_t l2 = (int64_t)c->len0_q16[1] - x_mid_q16;
    const uint64_t len1 = (uint64_t)(l1 > c->len_min_q16[0] ? l1 : c->len_min_q16[0]);
    const uint64_t len2 = (uint64_t)(l2 > c->len_min_q16[1] ? l2 : c->len_min_q16[1]);
    const int64_t d1 = chamber_step(c, (int64_t)in1 - (int64_t)out1 - v_q16 - leak1, k1, len1);
    const int64_t d2 = chamber_step(c, (int64_t)in2 - (int64_t)out2 + v_q16 + leak2, k2, len2);
    s->p_q30[0] = clamp_pressure(s, p1 + d1);
    s->p_q30[1] = clamp_pressure(s, p2 + d2);
}
