/* rig_coeffs.c - the one start-up conversion: plant-file values in
 * engineering units -> the core's fixed-point rig_coeffs_t (see rig_coeffs.h).
 * Floating point lives in ports/common only; the core receives integers. */
#include "rig_coeffs.h"

#include <math.h>
#include <string.h>

#include "rig_fixed.h"
#include "rig_hyd_phys.h"
#include "rig_zoh.h"

#define RIG_PI 3.14159265358979323846

/* state order of the plant and the Q (fraction bits) of each, u last */
enum { S_XS, S_WS, S_V, S_X, S_D, S_WD, S_N };
static const unsigned state_q[S_N + 1] = { 29, 29, 16, 16, 22, 22, 30 };

static int to_fixed(double real, double scale, int32_t *out)
{
    const double v = nearbyint(real * scale);
    if (!(fabs(v) <= (double)RIG_STATE_BOUND)) {
        return -1;
    }
    *out = (int32_t)v;
    return 0;
}

/* Row i of the substep matrix over the columns cols[0..n-1] (S_N = input):
 * entries A_ij * 2^(q_i - q_j) with the largest shift in 29..45 that keeps
 * every |entry| <= 2^30. -1 if even shift 29 does not fit. */
static int row(const double *ad, const double *bd, unsigned i, const unsigned *cols, unsigned n,
               int32_t *out, uint8_t *shift)
{
    for (int s = 45; s >= 29; --s) {
        int bad = 0;
        for (unsigned k = 0; k < n; ++k) {
            const unsigned j = cols[k];
            const double real = (j == S_N) ? bd[i] : ad[i * S_N + j];
            bad |= to_fixed(real, ldexp(1.0, s + (int)state_q[i] - (int)state_q[j]), &out[k]);
        }
        if (!bad) {
            *shift = (uint8_t)s;
            return 0;
        }
    }
    return -1;
}

static int32_t q16(double v)
{
    return (int32_t)nearbyint(v * 65536.0);
}

static int32_t qn(double v, int frac)
{
    return (int32_t)nearbyint(ldexp(v, frac));
}

/* A positive gain as mantissa and shift: x * m >> shift = x * value, with the
 * largest shift <= 62 that keeps m <= 2^30. -1 if value is not positive or
 * even shift 0 does not fit. */
static int scaled(double value, int32_t *m, uint8_t *shift)
{
    if (!(value > 0.0)) {
        return -1;
    }
    for (int s = 62; s >= 0; --s) {
        const double x = nearbyint(ldexp(value, s));
        if (x <= (double)RIG_STATE_BOUND && x >= 1.0) {
            *m = (int32_t)x;
            *shift = (uint8_t)s;
            return 0;
        }
    }
    return -1;
}

int32_t rig_sensor_noise_coef(double rms, int frac)
{
    return (int32_t)nearbyint(ldexp(rms, frac) / ((double)RIG_SENSOR_SUM_SD_MILLI / 1000.0) *
                              16777216.0);
}

void rig_sensor_from_units(rig_sensor_coeffs_t *s, double resolution, double noise_rms, int frac,
                           uint32_t seed)
{
    const double lsb = nearbyint(ldexp(resolution, frac));
    s->lsb = (resolution > 0.0 && lsb < 1.0) ? 1 : (int32_t)lsb;
    s->noise_coef_q24 = rig_sensor_noise_coef(noise_rms, frac);
    s->seed = seed;
}

/* Keys that have no effect with this actuator or without a load cell: set
 * in the file, they are an error (a plant file never says what it does not do). */
static int no_effect(const rig_params_t *p, int hyd, char *err, size_t errlen)
{
    static const rig_param_id_t hyd_only[] = { RIG_P_RATED_DROP, RIG_P_LAP,        RIG_P_LAMINAR,
                                               RIG_P_SUPPLY,     RIG_P_RETURN,     RIG_P_BULK,
                                               RIG_P_BORE,       RIG_P_ROD,        RIG_P_AREA_RATIO,
                                               RIG_P_HOSE_CM3,   RIG_P_LEAKAGE,    RIG_P_FRIC_C,
                                               RIG_P_FRIC_S,     RIG_P_FRIC_VS,    RIG_P_FRIC_VISC,
                                               RIG_P_FRIC_BAND,  RIG_P_SPEC_SPRING };
    static const rig_param_id_t linear_only[] = { RIG_P_TAU_MS, RIG_P_OIL_HZ, RIG_P_OIL_ZETA };
    static const rig_param_id_t load_cell_only[] = { RIG_P_LC_RES, RIG_P_LC_NOISE, RIG_P_LC_SEED };
    const char *src = p->source ? p->source : "plant";
    const char *rated = rig_params_key(p, RIG_P_RATED_FLOW);
    for (size_t i = 0; !hyd && i < sizeof hyd_only / sizeof hyd_only[0]; ++i) {
        if (p->line[hyd_only[i]] != 0u) {
            return rig_params_fail(err, errlen,
                                   "%s:%u: %s: only the hydraulic actuator has it (set %s)", src,
                                   p->line[hyd_only[i]], rig_params_key(p, hyd_only[i]), rated);
        }
    }
    if (!hyd && p->v[RIG_P_VMAX] == 0.0) {
        return rig_params_fail(err, errlen,
                               "%s:%u: %s: 0 (the orifice law's) needs the hydraulic actuator "
                               "(set %s)",
                               src, p->line[RIG_P_VMAX], rig_params_key(p, RIG_P_VMAX), rated);
    }
    for (size_t i = 0; hyd && i < sizeof linear_only / sizeof linear_only[0]; ++i) {
        if (p->line[linear_only[i]] != 0u) {
            return rig_params_fail(err, errlen,
                                   "%s:%u: %s: the hydraulic actuator (%s > 0) has no use for it "
                                   "(its oil column follows from the chambers)",
                                   src, p->line[linear_only[i]], rig_params_key(p, linear_only[i]),
                                   rated);
        }
    }
    for (size_t i = 0;
         p->v[RIG_P_LC_CAP] == 0.0 && i < sizeof load_cell_only / sizeof load_cell_only[0]; ++i) {
        if (p->line[load_cell_only[i]] != 0u) {
            return rig_params_fail(err, errlen, "%s:%u: %s: there is no load cell (set %s)", src,
                                   p->line[load_cell_only[i]], rig_params_key(p, load_cell_only[i]),
                                   rig_params_key(p, RIG_P_LC_CAP));
        }
    }
    return 0;
}

/* phi(z) = (6 + z) / (6 + 4z + z^2) of rig_hydraulic.h. */
static double phi(double z)
{
    return (6.0 + z) / (6.0 + 4.0 * z + z * z);
}

/* Substeps of the hydraulic actuator at `rate`: at least the plant file's,
 * h w_oil,max <= RIG_HYD_H_OMEGA (accuracy of the oil column, see
 * docs/plant-physics.md) and h B < 1 (rig_hydraulic.h). 0 if more than
 * RIG_MAX_SUBSTEPS are needed. */
static unsigned hyd_substeps(const rig_hyd_phys_t *ph, double rate, unsigned min_n)
{
    const double n_w = ceil(rig_hyd_phys_omega_max(ph) / (rate * RIG_HYD_H_OMEGA) - 1e-9);
    const double n_b = floor(ph->b / rate) + 1.0;
    const double n = fmax((double)min_n, fmax(n_w, n_b));
    return n <= (double)RIG_MAX_SUBSTEPS ? (unsigned)n : 0u;
}

/* The hydraulic actuator's coefficients (rig_hydraulic.h, rig_friction.h,
 * rig_actuator.h) at substep h. */
static int hyd_coeffs(const rig_params_t *p, const rig_hyd_phys_t *ph, double h,
                      rig_actuator_coeffs_t *a, char *err, size_t errlen)
{
    const double *v = p->v;
    const char *src = p->source ? p->source : "plant";
    rig_hyd_coeffs_t *y = &a->hyd;
    const double qmax = fmax(ph->vq1, ph->vq2) * (ph->spool_limit + fabs(ph->lap));
    if (qmax > 16384.0) {
        return rig_params_fail(
            err, errlen,
            "%s:%u: %s: the valve is too large for the piston: a fully open land moves it at "
            "%.0f mm/s, above the 16384 mm/s of the fixed-point model",
            src, p->line[RIG_P_RATED_FLOW], rig_params_key(p, RIG_P_RATED_FLOW), qmax);
    }
    if (ph->delta < ldexp(1.0, -13)) {
        return rig_params_fail(err, errlen,
                               "%s:%u: %s: below 1/8192 of supply - return (the fixed-point "
                               "model's smallest laminar region)",
                               src, p->line[RIG_P_LAMINAR], rig_params_key(p, RIG_P_LAMINAR));
    }
    if (fmax(ph->gl1, ph->gl2) > 16384.0) {
        return rig_params_fail(err, errlen, "%s:%u: %s: leakage too large for the piston area", src,
                               p->line[RIG_P_LEAKAGE], rig_params_key(p, RIG_P_LEAKAGE));
    }
    if (fmin(ph->lmin1, ph->lmin2) < 1.0 || fmax(ph->l1, ph->l2) + ph->half > 16384.0) {
        return rig_params_fail(err, errlen,
                               "%s:%u: %s: the chambers' length (volume / area) must stay "
                               "within 1 mm .. 16 m: %.3g .. %.3g mm",
                               src, p->line[RIG_P_HOSE_CM3], rig_params_key(p, RIG_P_HOSE_CM3),
                               fmin(ph->lmin1, ph->lmin2), fmax(ph->l1, ph->l2) + ph->half);
    }
    y->on = 1u;
    y->lap_q29 = qn(ph->lap, 29);
    y->vq_q16[0] = q16(ph->vq1);
    y->vq_q16[1] = q16(ph->vq2);
    y->delta_q30 = qn(ph->delta, 30);
    y->sqrt_delta_q30 = qn(sqrt(ph->delta), 30);
    y->inv_delta_q16 = q16(1.0 / ph->delta);
    y->lam_c_q16 = q16(1.0 / (4.0 * sqrt(ph->delta)));
    y->gl_q16[0] = q16(ph->gl1);
    y->gl_q16[1] = q16(ph->gl2);
    y->hb_q30 = qn(h * ph->b, 30);
    y->len0_q16[0] = q16(ph->l1);
    y->len0_q16[1] = q16(ph->l2);
    y->len_min_q16[0] = q16(ph->lmin1);
    y->len_min_q16[1] = q16(ph->lmin2);
    y->f_q8[0] = qn(ph->f1, 8);
    y->f_q8[1] = qn(ph->f2, 8);
    y->f0_q8 = qn(ph->f0, 8);
    y->p_init_q30[0] = qn(ph->p_init1, 30);
    y->p_init_q30[1] = RIG_Q30_ONE - y->p_init_q30[0];

    /* friction */
    const double fc = v[RIG_P_FRIC_C];
    const double fs = v[RIG_P_FRIC_S] > 0.0 ? v[RIG_P_FRIC_S] : fc;
    const double cv = v[RIG_P_FRIC_VISC] / 1000.0; /* N per mm/s */
    if (fs < fc) {
        return rig_params_fail(err, errlen, "%s:%u: %s: %g N is below %s (%g N)", src,
                               p->line[RIG_P_FRIC_S], rig_params_key(p, RIG_P_FRIC_S), fs,
                               rig_params_key(p, RIG_P_FRIC_C), fc);
    }
    rig_friction_coeffs_t *fr = &a->fric;
    const double band = v[RIG_P_FRIC_BAND];
    fr->on = (fs > 0.0 || cv > 0.0) ? 1u : 0u;
    fr->fc_q8 = qn(fc, 8);
    fr->dfs_q8 = qn(fs - fc, 8);
    fr->band_q16 = q16(band);
    fr->inv_band_q16 = q16(1.0 / band);
    fr->inv_vs_q16 = q16(1.0 / v[RIG_P_FRIC_VS]);
    fr->cv_q16 = q16(cv);
    a->spring_q16 = q16(v[RIG_P_SPEC_SPRING]);

    /* velocity step gains g_r = (h/M) phi(h D_r / M) per region (rig_actuator.h) */
    const double hm = 1000.0 * h / ph->mass; /* mm/s per N over h */
    for (unsigned r = 0; r < 8u; ++r) {
        const unsigned dr = r / 2u;
        double d = cv + ((r & 1u) && fr->on ? fs / band : 0.0);
        if (a->specimen_on) {
            const double c = (dr < 2u ? v[RIG_P_SPEC_COMP] : v[RIG_P_SPEC_REB]) / 1000.0;
            const double ratio = v[RIG_P_SPEC_KNEE] > 0.0 ? v[RIG_P_SPEC_RATIO] : 1.0;
            d += (dr & 1u) ? ratio * c : c;
        }
        if (scaled(hm * phi(hm * d) * 256.0, &a->gv_m[r], &a->gv_shift[r]) != 0) {
            return rig_params_fail(err, errlen, "%s: velocity step out of its fixed-point range",
                                   rig_params_key(p, RIG_P_MASS_KG));
        }
    }
    if (scaled(h, &a->h_m, &a->h_shift) != 0) {
        return rig_params_fail(err, errlen, "substep out of its fixed-point range");
    }
    return 0;
}

int rig_params_to_coeffs(const rig_params_t *p, rig_coeffs_t *c, char *err, size_t errlen)
{
    char why[RIG_PARAMS_ERR_LEN];
    for (unsigned i = 0; i < (unsigned)RIG_P_COUNT; ++i) {
        if (rig_params_check((rig_param_id_t)i, p->v[i], why, sizeof why) != 0) {
            return rig_params_fail(err, errlen, "%s:%u: %s", p->source ? p->source : "plant",
                                   p->line[i], why);
        }
    }
    const double *v = p->v;
    memset(c, 0, sizeof *c);
    rig_hyd_phys_t ph;
    if (rig_hyd_phys(p, &ph, err, errlen) != 0 || no_effect(p, ph.on, err, errlen) != 0) {
        return -1;
    }
    const double rate = v[RIG_P_RATE_HZ];
    unsigned substeps = (unsigned)v[RIG_P_SUBSTEPS];
    if (ph.on) {
        const unsigned n = hyd_substeps(&ph, rate, substeps);
        if (n == 0u) {
            return rig_params_fail(
                err, errlen,
                "%s: the hydraulic actuator needs more than %u substeps at %g Hz (oil column "
                "%.0f Hz at the stroke end, B = %.3g)",
                rig_params_key(p, RIG_P_SUBSTEPS), RIG_MAX_SUBSTEPS, rate,
                rig_hyd_phys_omega_max(&ph) / (2.0 * RIG_PI), ph.b);
        }
        substeps = n;
    }
    const double h = 1.0 / (rate * (double)substeps);
    const double vmax = v[RIG_P_VMAX] > 0.0 ? v[RIG_P_VMAX] : rig_hyd_phys_no_load_velocity(&ph);
    const double stroke = v[RIG_P_STROKE];
    if (v[RIG_P_VMAX] == 0.0 && vmax > (double)RIG_HARD_VELOCITY_MM_S) {
        return rig_params_fail(err, errlen,
                               "%s:%u: %s: the no-load velocity it gives the piston, %.0f mm/s, "
                               "is above the hard limit of this build",
                               p->source ? p->source : "plant", p->line[RIG_P_RATED_FLOW],
                               rig_params_key(p, RIG_P_RATED_FLOW), vmax);
    }
    if (vmax > (double)RIG_HARD_VELOCITY_MM_S || stroke > (double)RIG_HARD_STROKE_MM) {
        return rig_params_fail(
            err, errlen, "%s:%u: %s above the hard limit of this build",
            p->source ? p->source : "plant",
            vmax > (double)RIG_HARD_VELOCITY_MM_S ? p->line[RIG_P_VMAX] : p->line[RIG_P_STROKE],
            vmax > (double)RIG_HARD_VELOCITY_MM_S ? rig_params_key(p, RIG_P_VMAX)
                                                  : rig_params_key(p, RIG_P_STROKE));
    }
    c->rate_hz = (uint32_t)rate;
    c->substeps = substeps;
    c->heartbeat_timeout_ms = (uint32_t)v[RIG_P_HEARTBEAT_MS];
    c->bus_bitrate = (uint32_t)v[RIG_P_BUS_BITRATE];
    {
        const rig_busload_cfg_t bl = { c->rate_hz, 1u, 0u, 0u, 0u };
        if (!rig_busload_fits(&bl, c->bus_bitrate)) {
            const uint64_t bits = rig_busload_bits_per_s(&bl);
            return rig_params_fail(err, errlen,
                                   "%s:%u: %s: the worst-case bus load at %lu Hz, %llu bit/s, is "
                                   "above %d %% of %lu bit/s (can_dbc/PROTOCOL.md, Bus load)",
                                   p->source ? p->source : "plant", p->line[RIG_P_BUS_BITRATE],
                                   rig_params_key(p, RIG_P_BUS_BITRATE), (unsigned long)c->rate_hz,
                                   (unsigned long long)bits, RIG_BUSLOAD_MAX_PERCENT,
                                   (unsigned long)c->bus_bitrate);
        }
    }
    c->v_max_um_s = (int64_t)llround(vmax * 1000.0);

    /* controller: through the integer helper, the same one used at run time */
    c->gains.kp_n = llround(v[RIG_P_KP] * 1e9);
    c->gains.ki_n = llround(v[RIG_P_KI] * 1e9);
    c->gains.kd_n = llround(v[RIG_P_KD] * 1e9);
    c->gains.kff_n = llround(v[RIG_P_KFF] * 1e9);
    c->gains.dfilt_mhz = llround(v[RIG_P_DFILT_HZ] * 1e3);
    c->gains.out_limit_n = llround(v[RIG_P_OUT_LIMIT] * 1e9);
    if (rig_pid_gains_to_coeffs(&c->gains, c->rate_hz, c->v_max_um_s, &c->pid) != RIG_OK) {
        return rig_params_fail(
            err, errlen, "controller gains do not fit their fixed-point formats at %g Hz", rate);
    }

    /* continuous plant (see rig_valve.h, rig_actuator.h), states S_* */
    const double wv = 2.0 * RIG_PI * v[RIG_P_VALVE_HZ];
    const double zv = v[RIG_P_VALVE_ZETA];
    const double tau = v[RIG_P_TAU_MS] * 1e-3;
    const int oil = v[RIG_P_OIL_HZ] > 0.0;
    const double wo = 2.0 * RIG_PI * v[RIG_P_OIL_HZ];
    const double zo = v[RIG_P_OIL_ZETA];
    double a[S_N * S_N], b[S_N], ad[S_N * S_N], bd[S_N];
    memset(a, 0, sizeof a);
    memset(b, 0, sizeof b);
    a[S_XS * S_N + S_WS] = wv;
    a[S_WS * S_N + S_XS] = -wv;
    a[S_WS * S_N + S_WS] = -2.0 * zv * wv;
    b[S_WS] = wv;
    a[S_V * S_N + S_XS] = vmax / tau;
    a[S_V * S_N + S_V] = -1.0 / tau;
    a[S_X * S_N + S_V] = 1.0;
    if (oil) {
        a[S_D * S_N + S_WD] = wo;
        a[S_WD * S_N + S_D] = -wo;
        a[S_WD * S_N + S_WD] = -2.0 * zo * wo;
        a[S_WD * S_N + S_XS] = -vmax / (tau * wo);
        a[S_WD * S_N + S_V] = 1.0 / (tau * wo);
    }
    rig_zoh(a, b, S_N, h, ad, bd);
    static const unsigned vcols[4] = { S_XS, S_WS, S_V, S_N };
    static const unsigned ocols[6] = { S_XS, S_WS, S_V, S_D, S_WD, S_N };
    static const unsigned valve_cols[3] = { S_XS, S_WS, S_N };
    int bad = 0;
    bad |= row(ad, bd, S_XS, valve_cols, 3u, c->valve.a[0], &c->valve.shift[0]);
    bad |= row(ad, bd, S_WS, valve_cols, 3u, c->valve.a[1], &c->valve.shift[1]);
    c->act.shift[RIG_ACT_V] = 29u;
    c->act.shift[RIG_ACT_X] = 29u;
    if (!ph.on) { /* the hydraulic actuator has no linear rows */
        bad |= row(ad, bd, S_V, vcols, 4u, c->act.v_row, &c->act.shift[RIG_ACT_V]);
        bad |= row(ad, bd, S_X, vcols, 4u, c->act.x_row, &c->act.shift[RIG_ACT_X]);
    }
    c->act.shift[RIG_ACT_D] = 29u;
    c->act.shift[RIG_ACT_WD] = 29u;
    if (oil) {
        bad |= row(ad, bd, S_D, ocols, 6u, c->act.d_row, &c->act.shift[RIG_ACT_D]);
        bad |= row(ad, bd, S_WD, ocols, 6u, c->act.wd_row, &c->act.shift[RIG_ACT_WD]);
        c->act.oil_on = 1u;
        c->act.oil_w_q16 = q16(wo);
    }
    if (bad) {
        return rig_params_fail(
            err, errlen,
            "plant coefficients out of their fixed-point range at %g Hz x %u substeps "
            "(check valve.*, actuator.*, oil_column.*)",
            rate, substeps);
    }
    c->valve.spool_limit_q29 = (int32_t)nearbyint(v[RIG_P_SPOOL_LIMIT] * (double)RIG_Q29_ONE);
    if (!ph.on) {
        /* the linear actuator's ZOH of a held external force (rig_actuator.h):
         * tau (1 - e^(-r)) 1000/M mm/s and tau^2 (r - (1 - e^(-r))) 1000/M mm
         * per N, r = h/tau (the series below 1e-3: no cancellation), in Q16.16
         * per N Q24.8 (x 256) */
        const double r = h / tau, g = 1000.0 / v[RIG_P_MASS_KG] * 256.0;
        const double rx = r < 1e-3 ? r * r * (0.5 - r * (1.0 / 6.0 - r / 24.0)) : r + expm1(-r);
        if (scaled(-expm1(-r) * tau * g, &c->act.gx_m[RIG_ACT_V], &c->act.gx_shift[RIG_ACT_V]) !=
                0 ||
            scaled(rx * tau * tau * g, &c->act.gx_m[RIG_ACT_X], &c->act.gx_shift[RIG_ACT_X]) != 0) {
            return rig_params_fail(err, errlen,
                                   "%s: external-force gain out of its fixed-point range",
                                   rig_params_key(p, RIG_P_MASS_KG));
        }
    }

    c->act.half_stroke_q16 = q16(stroke / 2.0);
    c->act.end_stops_on = v[RIG_P_END_STOPS] != 0.0 ? 1u : 0u;
    const double mass = v[RIG_P_MASS_KG];
    const double cs[2] = { v[RIG_P_SPEC_COMP], v[RIG_P_SPEC_REB] };
    const double knee = v[RIG_P_SPEC_KNEE];
    const double ratio = knee > 0.0 ? v[RIG_P_SPEC_RATIO] : 1.0;
    c->act.specimen_on = (cs[0] > 0.0 || cs[1] > 0.0) ? 1u : 0u;
    c->act.damper.knee_q16 = knee > 0.0 ? q16(knee) : INT32_MAX;
    c->act.damper.ratio_q30 = (int32_t)nearbyint(ratio * (double)RIG_Q30_ONE);
    const double one_e = (1.0 - exp(-h / tau)) * tau; /* (1 - e^(-h/tau)) tau, s */
    for (unsigned s = 0; s < 2u; ++s) {
        const double sign = (s == 0u) ? 1.0 : -1.0;
        c->act.damper.c_q16[s] = q16(cs[s] / 1000.0);
        /* below the knee: c; above: ratio*c with offset (1-ratio)*c*knee (N) */
        c->act.spec_g_q30[2u * s] =
            (int32_t)nearbyint((double)RIG_Q30_ONE / (1.0 + one_e * cs[s] / mass));
        c->act.spec_dv_q16[2u * s] = 0;
        c->act.spec_g_q30[2u * s + 1u] =
            (int32_t)nearbyint((double)RIG_Q30_ONE / (1.0 + one_e * ratio * cs[s] / mass));
        c->act.spec_dv_q16[2u * s + 1u] = q16(sign * one_e * (1.0 - ratio) * cs[s] * knee / mass);
    }

    if (ph.on && hyd_coeffs(p, &ph, h, &c->act, err, errlen) != 0) {
        return -1;
    }

    /* sensors: the LVDT (mm Q16.16) and the load cell (N Q24.8) */
    const double bits = v[RIG_P_SENSOR_BITS];
    if (bits > 0.0) {
        const double lsb = nearbyint(stroke * 65536.0 / ldexp(1.0, (int)bits));
        c->sensor.lsb = lsb < 1.0 ? 1 : (int32_t)lsb;
    }
    c->sensor.origin = q16(stroke / 2.0);
    c->sensor.noise_coef_q24 = rig_sensor_noise_coef(v[RIG_P_SENSOR_NOISE] * 1e-3, 16);
    c->sensor.seed = (uint32_t)v[RIG_P_SENSOR_SEED];
    if (v[RIG_P_LC_CAP] > 0.0) {
        c->load_cell_on = 1u;
        rig_sensor_from_units(&c->load_cell, v[RIG_P_LC_RES], v[RIG_P_LC_NOISE], 8,
                              (uint32_t)v[RIG_P_LC_SEED]);
        c->load_cell.full_scale = qn(v[RIG_P_LC_CAP] * 1000.0, 8);
    }

    /* limits: the plant file's software limits (limits.* or their defaults),
     * within the actuator's stroke and the hard limits; they are what the
     * target enforces at start-up and the ceiling of every run-time write
     * (coeffs.plant_limits). */
    /* The drive-velocity bound is the hard limit, not the actuator's speed: a
     * corrected drive is a command to the PID-FF loop and legitimately moves
     * faster than the actuator ever will (it pre-compensates the valve's
     * roll-off). The default software limit is twice the full-spool velocity. */
    rig_limits_t physical;
    if (rig_limits_set(&physical, q16(stroke), q16((double)RIG_HARD_VELOCITY_MM_S),
                       RIG_HARD_ACCEL_MM_S2, c->rate_hz, NULL) != RIG_OK) {
        return rig_params_fail(err, errlen, "%s: plant limits above the hard limits",
                               rig_params_key(p, RIG_P_STROKE));
    }
    const double ls = v[RIG_P_LIM_STROKE] > 0.0 ? v[RIG_P_LIM_STROKE] : stroke;
    const double lv = v[RIG_P_LIM_VEL] > 0.0 ? v[RIG_P_LIM_VEL]
                                             : fmin(2.0 * vmax, (double)RIG_HARD_VELOCITY_MM_S);
    const rig_result_t r = rig_limits_set(&c->limits, q16(ls), q16(lv), (int32_t)v[RIG_P_LIM_ACC],
                                          c->rate_hz, &physical);
    if (r != RIG_OK) {
        const rig_param_id_t id =
            (ls > stroke || q16(ls) > physical.stroke_mm_q16)
                ? RIG_P_LIM_STROKE
                : (lv > (double)RIG_HARD_VELOCITY_MM_S ? RIG_P_LIM_VEL : RIG_P_LIM_ACC);
        return rig_params_fail(
            err, errlen, "%s:%u: %s: above the plant's %s", p->source ? p->source : "plant",
            p->line[id], rig_params_key(p, id),
            id == RIG_P_LIM_STROKE
                ? "actuator.stroke_mm"
                : (id == RIG_P_LIM_VEL ? "hard velocity limit" : "hard acceleration limit"));
    }
    c->plant_limits = c->limits;
    return 0;
}
