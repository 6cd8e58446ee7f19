/* rig_specimen_coeffs.c - the coupled specimen's start-up conversion (see
 * rig_specimen_coeffs.h and the Q formats of rig_specimen.h). */
#include "rig_specimen_coeffs.h"

#include <math.h>

#include "rig_fixed.h"
#include "rig_params.h"

#define MAX_DOF      (3 + 2 * RIG_SPECIMEN_CORNERS)
#define MAX_SUBSTEPS 64u

/* value = m 2^-shift with 2^29 <= m <= 2^30 (or the largest shift <= 62). */
static int mantissa(double value, int32_t *m, uint8_t *shift)
{
    int e;
    if (!(value > 0.0) || !isfinite(value)) {
        return -1;
    }
    (void)frexp(value, &e); /* value = f 2^e, 0.5 <= f < 1 */
    int s = 30 - e;
    s = s > 62 ? 62 : s;
    const double x = nearbyint(ldexp(value, s));
    if (s < 0 || x < 1.0 || x > (double)RIG_STATE_BOUND) {
        return -1;
    }
    *m = (int32_t)x;
    *shift = (uint8_t)s;
    return 0;
}

static int32_t qn(double x, int frac)
{
    return (int32_t)nearbyint(ldexp(x, frac));
}

static int is_car(const rig_specimen_phys_t *p)
{
    return p->unsprung_kg[0] > 0.0;
}

/* The DOFs: 0 z, 1 theta, [2 phi], wheels, platens with a mass. */
typedef struct dofs {
    unsigned n, th, ph, u[RIG_SPECIMEN_CORNERS], pl[RIG_SPECIMEN_CORNERS];
    double m[MAX_DOF];
} dofs_t;

#define NONE 255u

static void dof_list(const rig_specimen_phys_t *p, dofs_t *d)
{
    d->n = 0u;
    d->m[d->n++] = p->body_kg;
    d->th = d->n;
    d->m[d->n++] = p->pitch_kgm2;
    d->ph = NONE;
    if (p->roll_kgm2 > 0.0) {
        d->ph = d->n;
        d->m[d->n++] = p->roll_kgm2;
    }
    for (unsigned i = 0; i < p->n; ++i) {
        d->u[i] = NONE;
        if (is_car(p)) {
            d->u[i] = d->n;
            d->m[d->n++] = p->unsprung_kg[i];
        }
    }
    for (unsigned i = 0; i < p->n; ++i) {
        d->pl[i] = NONE;
        if (p->platen_kg[i] > 0.0) {
            d->pl[i] = d->n;
            d->m[d->n++] = p->platen_kg[i];
        }
    }
}

/* k w w^T into the matrix a (MAX_DOF square), w over the DOFs. */
static void add_link(double a[MAX_DOF][MAX_DOF], const double w[MAX_DOF], double k, unsigned n)
{
    for (unsigned r = 0; r < n; ++r) {
        for (unsigned s = 0; s < n; ++s) {
            a[r][s] += k * w[r] * w[s];
        }
    }
}

/* The stiffness (which = 0, N/m) or damping (which = 1, the steepest slope of
 * the damper law, N s/m) matrix over the DOFs. */
static void matrix(const rig_specimen_phys_t *p, const dofs_t *d, int which,
                   double a[MAX_DOF][MAX_DOF])
{
    for (unsigned r = 0; r < MAX_DOF; ++r) {
        for (unsigned s = 0; s < MAX_DOF; ++s) {
            a[r][s] = 0.0;
        }
    }
    for (unsigned i = 0; i < p->n; ++i) {
        double w[MAX_DOF] = { 0 };
        w[0] = -1.0;
        w[d->th] = -p->x_m[i];
        if (d->ph != NONE) {
            w[d->ph] = -p->y_m[i];
        }
        if (d->u[i] != NONE) {
            w[d->u[i]] = 1.0;
        } else if (d->pl[i] != NONE) {
            w[d->pl[i]] = 1.0;
        }
        const double cmax = fmax(p->compression_n_s_m[i], p->rebound_n_s_m[i]) *
                            (p->knee_mm_s[i] > 0.0 ? fmax(1.0, p->ratio[i]) : 1.0);
        add_link(a, w, which ? cmax : p->spring_n_mm[i] * 1000.0, d->n);
        if (d->u[i] != NONE && which == 0) {
            double wt[MAX_DOF] = { 0 };
            wt[d->u[i]] = -1.0;
            if (d->pl[i] != NONE) {
                wt[d->pl[i]] = 1.0;
            }
            add_link(a, wt, p->tyre_n_mm[i] * 1000.0, d->n);
        }
    }
}

/* Gershgorin bound of the largest eigenvalue of M^-1/2 A M^-1/2. */
static double gershgorin(const rig_specimen_phys_t *p, int which)
{
    dofs_t d;
    double a[MAX_DOF][MAX_DOF];
    dof_list(p, &d);
    matrix(p, &d, which, a);
    double lmax = 0.0;
    for (unsigned r = 0; r < d.n; ++r) {
        double sum = 0.0;
        for (unsigned s = 0; s < d.n; ++s) {
            sum += fabs(a[r][s]) / sqrt(d.m[r] * d.m[s]);
        }
        lmax = fmax(lmax, sum);
    }
    return lmax;
}

double rig_specimen_omega_max(const rig_specimen_phys_t *p)
{
    return sqrt(gershgorin(p, 0));
}

double rig_specimen_damp_max(const rig_specimen_phys_t *p)
{
    return gershgorin(p, 1);
}

int rig_specimen_static_loads(const rig_specimen_phys_t *p, double f0_n[], char *err, size_t errlen)
{
    const unsigned nb = p->roll_kgm2 > 0.0 ? 3u : 2u;
    double a[3][4] = { { 0 } };
    a[0][3] = p->body_kg * RIG_SPECIMEN_G; /* the weight at the CG: no moment */
    double ks[RIG_SPECIMEN_CORNERS];
    for (unsigned i = 0; i < p->n; ++i) {
        const double k = p->spring_n_mm[i] * 1000.0, kt = p->tyre_n_mm[i] * 1000.0;
        ks[i] = is_car(p) ? k * kt / (k + kt) : k;
        const double t[3] = { 1.0, p->x_m[i], p->y_m[i] };
        for (unsigned r = 0; r < nb; ++r) {
            for (unsigned s = 0; s < nb; ++s) {
                a[r][s] += ks[i] * t[r] * t[s];
            }
        }
    }
    /* Gauss-Jordan with partial pivoting on [K_b | W] */
    for (unsigned col = 0; col < nb; ++col) {
        unsigned piv = col;
        for (unsigned r = col + 1u; r < nb; ++r) {
            piv = fabs(a[r][col]) > fabs(a[piv][col]) ? r : piv;
        }
        if (!(fabs(a[piv][col]) > 1e-9 * fabs(a[0][0]))) {
            return rig_params_fail(
                err, errlen, "specimen: the corners do not carry the body (singular statics)");
        }
        for (unsigned s = 0; s < 4u; ++s) {
            const double tmp = a[col][s];
            a[col][s] = a[piv][s];
            a[piv][s] = tmp;
        }
        for (unsigned r = 0; r < nb; ++r) {
            if (r != col) {
                const double f = a[r][col] / a[col][col];
                for (unsigned s = col; s < 4u; ++s) {
                    a[r][s] -= f * a[col][s];
                }
            }
        }
    }
    double q[3] = { 0.0, 0.0, 0.0 };
    for (unsigned r = 0; r < nb; ++r) {
        q[r] = a[r][3] / a[r][r];
    }
    for (unsigned i = 0; i < p->n; ++i) {
        f0_n[i] = 0.0;
        if (is_car(p)) {
            f0_n[i] = ks[i] * (q[0] + p->x_m[i] * q[1] + p->y_m[i] * q[2]) +
                      p->unsprung_kg[i] * RIG_SPECIMEN_G;
        }
    }
    return 0;
}

static int check(const rig_specimen_phys_t *p, char *err, size_t errlen)
{
    if (p->n < 2u || p->n > RIG_SPECIMEN_CORNERS) {
        return rig_params_fail(err, errlen, "specimen: %u corners (2..%u)", p->n,
                               (unsigned)RIG_SPECIMEN_CORNERS);
    }
    if (!(p->body_kg >= 1.0 && p->body_kg <= 1e4) ||
        !(p->pitch_kgm2 > 0.0 && p->pitch_kgm2 <= 1e5) ||
        !(p->roll_kgm2 >= 0.0 && p->roll_kgm2 <= 1e5)) {
        return rig_params_fail(
            err, errlen,
            "specimen: body mass 1..10000 kg, pitch inertia 0..1e5 kg m^2 (> 0), "
            "roll inertia 0..1e5 kg m^2");
    }
    const int car = is_car(p);
    for (unsigned i = 0; i < p->n; ++i) {
        const double c = fmax(p->compression_n_s_m[i], p->rebound_n_s_m[i]);
        if (!(fabs(p->x_m[i]) <= 5.0) || !(fabs(p->y_m[i]) <= 5.0) ||
            (p->roll_kgm2 == 0.0 && p->y_m[i] != 0.0)) {
            return rig_params_fail(err, errlen,
                                   "specimen corner %u: lever arms within +-5 m (y only with roll)",
                                   i + 1u);
        }
        if (!(p->spring_n_mm[i] > 0.0 && p->spring_n_mm[i] <= 1e4) ||
            (car && !(p->tyre_n_mm[i] > 0.0 && p->tyre_n_mm[i] <= 1e4))) {
            return rig_params_fail(err, errlen,
                                   "specimen corner %u: spring (and tyre) 0..10000 N/mm", i + 1u);
        }
        if ((p->unsprung_kg[i] > 0.0) != car || (car && p->unsprung_kg[i] > 1e3)) {
            return rig_params_fail(err, errlen,
                                   "specimen corner %u: unsprung mass on every corner or on none "
                                   "(<= 1000 kg)",
                                   i + 1u);
        }
        if (!(p->compression_n_s_m[i] >= 0.0) || !(p->rebound_n_s_m[i] >= 0.0) ||
            !(c <= (double)RIG_SPECIMEN_DAMPER_MAX_N_S_M)) {
            return rig_params_fail(err, errlen, "specimen corner %u: damper 0..%d N s/m", i + 1u,
                                   RIG_SPECIMEN_DAMPER_MAX_N_S_M);
        }
        if (!(p->knee_mm_s[i] >= 0.0 && p->knee_mm_s[i] < 32768.0) ||
            (p->knee_mm_s[i] > 0.0 && !(p->ratio[i] > 0.0 && p->ratio[i] <= 1.0))) {
            return rig_params_fail(
                err, errlen, "specimen corner %u: knee 0..32767 mm/s, ratio in (0, 1]", i + 1u);
        }
    }
    return 0;
}

int rig_specimen_to_coeffs(const rig_specimen_phys_t *p, double rate_hz, unsigned min_substeps,
                           rig_specimen_coeffs_t *c, unsigned *substeps, char *err, size_t errlen)
{
    if (check(p, err, errlen) != 0) {
        return -1;
    }
    const double wmax = rig_specimen_omega_max(p), dmax = rig_specimen_damp_max(p);
    unsigned s = min_substeps < 1u ? 1u : min_substeps;
    while (s <= MAX_SUBSTEPS &&
           (wmax / (rate_hz * s) > RIG_HYD_H_OMEGA || dmax / (rate_hz * s) > RIG_SPECIMEN_H_DAMP)) {
        ++s;
    }
    if (s > MAX_SUBSTEPS) {
        return rig_params_fail(err, errlen,
                               "specimen: omega_max %.0f rad/s, c/m %.0f 1/s need more than %u "
                               "substeps at %g Hz",
                               wmax, dmax, MAX_SUBSTEPS, rate_hz);
    }
    const double h = 1.0 / (rate_hz * s);
    double f0[RIG_SPECIMEN_CORNERS];
    if (rig_specimen_static_loads(p, f0, err, errlen) != 0) {
        return -1;
    }
    for (unsigned i = 0; i < p->n; ++i) {
        if (!(f0[i] >= 0.0 && f0[i] < 524000.0)) {
            return rig_params_fail(err, errlen,
                                   "specimen corner %u: static tyre load %.0f N outside 0..524 kN",
                                   i + 1u, f0[i]);
        }
    }
    *c = (rig_specimen_coeffs_t){ 0 };
    c->n = (uint8_t)p->n;
    c->roll_on = p->roll_kgm2 > 0.0 ? 1u : 0u;
    c->wheel_on = is_car(p) ? 1u : 0u;
    int bad = 0;
    bad |= mantissa(16.0 * h * 1000.0 / p->body_kg, &c->gz_m, &c->gz_shift);
    bad |= mantissa(16.0 * h * 1000.0 / p->pitch_kgm2, &c->gth_m, &c->gth_shift);
    bad |= mantissa(16.0 / p->body_kg, &c->az_m, &c->az_shift);
    bad |= mantissa(16.0 / p->pitch_kgm2, &c->ath_m, &c->ath_shift);
    if (c->roll_on) {
        bad |= mantissa(16.0 * h * 1000.0 / p->roll_kgm2, &c->gph_m, &c->gph_shift);
        bad |= mantissa(16.0 / p->roll_kgm2, &c->aph_m, &c->aph_shift);
    }
    bad |= mantissa(h, &c->h_m, &c->h_shift);
    bad |= c->h_shift < 16u;
    for (unsigned i = 0; i < p->n; ++i) {
        c->x_q28[i] = qn(p->x_m[i], 28);
        c->y_q28[i] = qn(p->y_m[i], 28);
        c->k_q16[i] = qn(p->spring_n_mm[i], 16);
        rig_damper_coeffs_t *d = &c->damper[i];
        d->c_q16[0] = qn(p->compression_n_s_m[i] / 1000.0, 16);
        d->c_q16[1] = qn(p->rebound_n_s_m[i] / 1000.0, 16);
        d->knee_q16 = p->knee_mm_s[i] > 0.0 ? qn(p->knee_mm_s[i], 16) : INT32_MAX;
        d->ratio_q30 = qn(p->knee_mm_s[i] > 0.0 ? p->ratio[i] : 1.0, 30);
        if (c->wheel_on) {
            c->kt_q16[i] = qn(p->tyre_n_mm[i], 16);
            c->f0_q12[i] = qn(f0[i], 12);
            bad |= mantissa(16.0 * h * 1000.0 / p->unsprung_kg[i], &c->gu_m[i], &c->gu_shift[i]);
            bad |= mantissa(16.0 / p->unsprung_kg[i], &c->au_m[i], &c->au_shift[i]);
        }
    }
    if (bad) {
        return rig_params_fail(err, errlen, "specimen: a gain out of its fixed-point range");
    }
    c->substeps = (uint8_t)s;
    *substeps = s;
    return 0;
}
