/* CMocka tests of the coupled specimen (rig_specimen.h) and its start-up
 * conversion (rig_specimen_coeffs.h) against a double-precision model of the
 * same equations written here: RK4 at 1/64 ms steps, the damper's piecewise
 * law and the tyre's max() taken pointwise, the platen motion as a function
 * of time (independent of the core's leapfrog substeps). Beam: free modes
 * against the closed forms, a sine on one platen; car (the host's
 * _fourposter.MIDSIZE): static tyre loads, cross-coupling of one driven
 * corner, tyre lift-off on a drop; a sweep at the documented bounds (no
 * overflow: the sanitizer build fails on any UB). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "rig_fixed.h"
#include "rig_specimen.h"
#include "rig_specimen_coeffs.h"
#include "specimens.h"

#define PI      3.14159265358979323846
#define Q16     65536.0
#define RATE_HZ 1000.0
#define REF_DT  (1.0 / 64000.0) /* the reference's RK4 step, s */
#define MAX_T   4096            /* ticks of a record */

/* The loop's substeps are the conversion's minimum (model_substeps, default
 * 2, rig_params.h); the specimen's rule may raise them. MIDSIZE and the beam
 * take the 2 (h omega_max = 0.053 for the car); at 1 the car's non-driven
 * spindles fit 99.84 %, the beam ends 99.93 %. */
static const unsigned g_min_substeps = 2u;
static rig_specimen_coeffs_t coeffs(const rig_specimen_phys_t *p, unsigned *substeps)
{
    rig_specimen_coeffs_t c;
    char err[256];
    if (rig_specimen_to_coeffs(p, RATE_HZ, g_min_substeps, &c, substeps, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    return c;
}

/* ---- the double model (SI: m, rad, N) ---- */

typedef struct {
    double q[7], v[7]; /* z, theta, phi, u_1..u_4 */
} ref_t;

/* Platen motion: position (m) and velocity (m/s) of corner i at t. */
typedef void (*drive_fn)(unsigned i, double t, double *p, double *pd);

static double damper(const rig_specimen_phys_t *p, unsigned i, double v)
{
    const double c = v >= 0.0 ? p->compression_n_s_m[i] : p->rebound_n_s_m[i];
    const double knee = p->knee_mm_s[i] / 1000.0;
    if (knee > 0.0 && fabs(v) > knee) {
        const double ks = v >= 0.0 ? knee : -knee;
        return c * ks + p->ratio[i] * c * (v - ks);
    }
    return c * v;
}

/* Accelerations of every DOF, the corner sensors (m/s^2), tyre lifted flags,
 * the reactions on the platens (N). */
static void ref_accel(const rig_specimen_phys_t *p, const double f0[], drive_fn drive, double t,
                      const ref_t *s, double acc[7], double sensor[4], int lifted[4],
                      double reaction[4])
{
    const int car_on = p->unsprung_kg[0] > 0.0;
    double fz = 0.0, tth = 0.0, tph = 0.0;
    for (unsigned i = 0; i < p->n; ++i) {
        double pp, pd;
        drive(i, t, &pp, &pd);
        const double zb = s->q[0] + p->x_m[i] * s->q[1] + p->y_m[i] * s->q[2];
        const double vb = s->v[0] + p->x_m[i] * s->v[1] + p->y_m[i] * s->v[2];
        const double k = p->spring_n_mm[i] * 1000.0;
        double fb;
        if (car_on) {
            const double u = s->q[3 + i], vu = s->v[3 + i];
            fb = k * (u - zb) + damper(p, i, vu - vb);
            double ft = p->tyre_n_mm[i] * 1000.0 * (pp - u);
            lifted[i] = ft <= -f0[i];
            ft = fmax(ft, -f0[i]);
            acc[3 + i] = (ft - fb) / p->unsprung_kg[i];
            reaction[i] = -ft;
        } else {
            fb = k * (pp - zb) + damper(p, i, pd - vb);
            lifted[i] = 0;
            reaction[i] = -fb;
        }
        fz += fb;
        tth += p->x_m[i] * fb;
        tph += p->y_m[i] * fb;
    }
    acc[0] = fz / p->body_kg;
    acc[1] = tth / p->pitch_kgm2;
    acc[2] = p->roll_kgm2 > 0.0 ? tph / p->roll_kgm2 : 0.0;
    for (unsigned i = 0; i < p->n; ++i) {
        sensor[i] = car_on ? acc[3 + i] : acc[0] + p->x_m[i] * acc[1] + p->y_m[i] * acc[2];
    }
}

static void ref_rk4(const rig_specimen_phys_t *p, const double f0[], drive_fn drive, double t,
                    double dt, ref_t *s)
{
    ref_t k[4], y;
    double sensor[4], reaction[4];
    int lifted[4];
    const double w[4] = { 0.0, 0.5, 0.5, 1.0 };
    for (unsigned j = 0; j < 4u; ++j) {
        y = *s;
        if (j > 0u) {
            for (unsigned d = 0; d < 7u; ++d) {
                y.q[d] += w[j] * dt * k[j - 1u].q[d];
                y.v[d] += w[j] * dt * k[j - 1u].v[d];
            }
        }
        for (unsigned d = 0; d < 7u; ++d) {
            k[j].q[d] = y.v[d];
        }
        ref_accel(p, f0, drive, t + w[j] * dt, &y, k[j].v, sensor, lifted, reaction);
    }
    for (unsigned d = 0; d < 7u; ++d) {
        s->q[d] += dt / 6.0 * (k[0].q[d] + 2.0 * k[1].q[d] + 2.0 * k[2].q[d] + k[3].q[d]);
        s->v[d] += dt / 6.0 * (k[0].v[d] + 2.0 * k[1].v[d] + 2.0 * k[2].v[d] + k[3].v[d]);
    }
}

/* A record: sensors of core and reference at each tick, tyre lifted at ticks. */
typedef struct {
    double core[MAX_T][4], ref[MAX_T][4];
    double core_f[MAX_T][4], ref_f[MAX_T][4]; /* platen reactions, N */
    int core_lift[MAX_T][4], ref_lift[MAX_T][4];
} record_t;

static record_t g_rec;

static void run(const rig_specimen_phys_t *p, drive_fn drive, unsigned ticks, record_t *r)
{
    unsigned ns;
    const rig_specimen_coeffs_t c = coeffs(p, &ns);
    double f0[4];
    assert_int_equal(rig_specimen_static_loads(p, f0, 0, 0u), 0);
    rig_specimen_t s;
    rig_specimen_init(&s, &c);
    ref_t ref;
    memset(&ref, 0, sizeof ref);
    const double h = 1.0 / (RATE_HZ * ns);
    const unsigned fine = (unsigned)lround(1.0 / (RATE_HZ * REF_DT));
    for (unsigned k = 0; k < ticks; ++k) {
        uint32_t lift0[4];
        int32_t f[4];
        for (unsigned j = 0; j < ns; ++j) {
            const double t = ((double)k * ns + j + 1.0) * h;
            int32_t pq[4], pdq[4];
            for (unsigned i = 0; i < p->n; ++i) {
                double pp, pd;
                drive(i, t, &pp, &pd);
                pq[i] = (int32_t)lround(pp * 1000.0 * Q16);
                pdq[i] = (int32_t)lround(pd * 1000.0 * Q16);
                lift0[i] = s.liftoff_substeps[i];
            }
            rig_specimen_substep(&s, &c, pq, pdq, f);
        }
        for (unsigned m = 0; m < fine; ++m) {
            ref_rk4(p, f0, drive, ((double)k * fine + m) * REF_DT, REF_DT, &ref);
        }
        double acc[7];
        ref_accel(p, f0, drive, (k + 1.0) / RATE_HZ, &ref, acc, r->ref[k], r->ref_lift[k],
                  r->ref_f[k]);
        for (unsigned i = 0; i < p->n; ++i) {
            r->core[k][i] = (double)rig_specimen_accel_q16(&s, i) / Q16;
            r->core_lift[k][i] = s.liftoff_substeps[i] != lift0[i];
            r->core_f[k][i] = (double)f[i] / 256.0;
        }
    }
}

/* Fit %, 100 (1 - |y - yhat| / |y - mean y|), of column i. */
static double fit_of(const double (*core)[4], const double (*ref)[4], unsigned i, unsigned ticks)
{
    double mean = 0.0, e = 0.0, d = 0.0;
    for (unsigned k = 0; k < ticks; ++k) {
        mean += ref[k][i] / ticks;
    }
    for (unsigned k = 0; k < ticks; ++k) {
        e += (core[k][i] - ref[k][i]) * (core[k][i] - ref[k][i]);
        d += (ref[k][i] - mean) * (ref[k][i] - mean);
    }
    return 100.0 * (1.0 - sqrt(e / d));
}

/* Of corner i's remote sensor. */
static double fit(const record_t *r, unsigned i, unsigned ticks)
{
    return fit_of((const double(*)[4])r->core, (const double(*)[4])r->ref, i, ticks);
}

/* Of the reaction on platen i. */
static double fit_force(const record_t *r, unsigned i, unsigned ticks)
{
    return fit_of((const double(*)[4])r->core_f, (const double(*)[4])r->ref_f, i, ticks);
}

static double rms(const record_t *r, unsigned i, unsigned ticks)
{
    double s = 0.0;
    for (unsigned k = 0; k < ticks; ++k) {
        s += r->ref[k][i] * r->ref[k][i];
    }
    return sqrt(s / ticks);
}

/* ---- beam ---- */

/* Mean period (s) of the upward zero crossings of x over the substeps. */
static double period(const double *x, unsigned n, double h)
{
    double first = -1.0, last = -1.0;
    unsigned count = 0u;
    for (unsigned k = 1; k < n; ++k) {
        if (x[k - 1u] < 0.0 && x[k] >= 0.0) {
            const double t = (k - 1u + x[k - 1u] / (x[k - 1u] - x[k])) * h;
            if (first < 0.0) {
                first = t;
            } else {
                ++count;
            }
            last = t;
        }
    }
    assert_true(count >= 3u);
    return (last - first) / count;
}

static void beam_free_modes(void **state)
{
    (void)state;
    rig_specimen_phys_t p = beam();
    for (unsigned i = 0; i < 2u; ++i) {
        p.compression_n_s_m[i] = p.rebound_n_s_m[i] = 0.0; /* undamped */
    }
    unsigned ns;
    const rig_specimen_coeffs_t c = coeffs(&p, &ns);
    const double h = 1.0 / (RATE_HZ * ns), k = p.spring_n_mm[0] * 1000.0;
    /* heave: m z'' = -2 k z; pitch: I theta'' = -k (x1^2 + x2^2) theta */
    const double w_heave = sqrt(2.0 * k / p.body_kg);
    const double w_pitch = sqrt(k * (p.x_m[0] * p.x_m[0] + p.x_m[1] * p.x_m[1]) / p.pitch_kgm2);
    static double z[8000], th[8000];
    for (unsigned mode = 0; mode < 2u; ++mode) {
        rig_specimen_t s;
        rig_specimen_init(&s, &c);
        if (mode == 0u) {
            s.z_q16 = 5 * 65536; /* 5 mm */
        } else {
            s.th_q16 = 5 * 65536; /* 5 mrad */
        }
        const int32_t zero[2] = { 0, 0 };
        int32_t f[2];
        for (unsigned j = 0; j < 8000u; ++j) {
            rig_specimen_substep(&s, &c, zero, zero, f);
            z[j] = (double)s.z_q16;
            th[j] = (double)s.th_q16;
        }
        const double w = 2.0 * PI / period(mode == 0u ? z : th, 8000u, h);
        const double want = mode == 0u ? w_heave : w_pitch;
        printf("beam %s: %.4f rad/s, closed form %.4f (%+.4f %%), %u substeps\n",
               mode == 0u ? "heave" : "pitch", w, want, 100.0 * (w / want - 1.0), ns);
        assert_true(fabs(w / want - 1.0) < 0.005);
        /* the other mode is not excited (symmetric beam) */
        for (unsigned j = 0; j < 8000u; ++j) {
            assert_true(fabs(mode == 0u ? th[j] : z[j]) < 65536.0 * 1e-3);
        }
    }
}

static void drive_beam_sine(unsigned i, double t, double *p, double *pd)
{
    const double a = 0.005, w = 2.0 * PI * 6.0;
    *p = i == 0u ? a * (1.0 - cos(w * t)) : 0.0;
    *pd = i == 0u ? a * w * sin(w * t) : 0.0;
}

static void beam_sine_matches_double_model(void **state)
{
    (void)state;
    const rig_specimen_phys_t p = beam();
    run(&p, drive_beam_sine, 2000u, &g_rec);
    for (unsigned i = 0; i < 2u; ++i) {
        const double f = fit(&g_rec, i, 2000u);
        const double ff = fit_force(&g_rec, i, 2000u);
        printf("beam end %u: fit %.4f %%, rms %.3f m/s^2; platen reaction fit %.4f %%\n", i + 1u, f,
               rms(&g_rec, i, 2000u), ff);
        assert_true(f >= 99.9);
        assert_true(ff >= 99.9);
    }
}

/* ---- car ---- */

static void car_static_tyre_loads_are_the_hosts(void **state)
{
    (void)state;
    const rig_specimen_phys_t p = car();
    double f0[4];
    assert_int_equal(rig_specimen_static_loads(&p, f0, 0, 0u), 0);
    /* Car.static_tyre_load_n() of host/src/ilcrig/_fourposter.py for MIDSIZE:
     * (body b/(2(a+b)) + unsprung) g, front; a/(2(a+b)) rear; g = 9.81 */
    const double front = (1500.0 * 1.45 / 5.4 + 40.0) * 9.81,
                 rear = (1500.0 * 1.25 / 5.4 + 36.0) * 9.81;
    printf("static tyre loads %.2f %.2f %.2f %.2f N (host %.2f, %.2f)\n", f0[0], f0[1], f0[2],
           f0[3], front, rear);
    assert_true(fabs(front - 4343.65) < 0.01 && fabs(rear - 3759.41) < 0.01);
    for (unsigned i = 0; i < 4u; ++i) {
        assert_true(fabs(f0[i] - (i < 2u ? front : rear)) < 1e-6 * front);
    }
    unsigned ns;
    const rig_specimen_coeffs_t c = coeffs(&p, &ns);
    assert_int_equal(c.f0_q12[0], (int32_t)lround(front * 4096.0));
    assert_int_equal(c.f0_q12[3], (int32_t)lround(rear * 4096.0));
    printf("car: omega_max <= %.1f rad/s, c/m <= %.1f 1/s: %u substeps at 1 kHz\n",
           rig_specimen_omega_max(&p), rig_specimen_damp_max(&p), ns);
}

static void drive_car_corner1(unsigned i, double t, double *p, double *pd)
{
    const double a = 0.010, w = 2.0 * PI * 1.5; /* the body modes: heave 1.21, pitch 1.30 Hz */
    *p = i == 0u ? a * (1.0 - cos(w * t)) : 0.0;
    *pd = i == 0u ? a * w * sin(w * t) : 0.0;
}

static void car_one_corner_moves_all_and_matches(void **state)
{
    (void)state;
    const rig_specimen_phys_t p = car();
    run(&p, drive_car_corner1, 2000u, &g_rec);
    const double driven = rms(&g_rec, 0u, 2000u);
    for (unsigned i = 0; i < 4u; ++i) {
        const double f = fit(&g_rec, i, 2000u), r = rms(&g_rec, i, 2000u);
        printf("car corner %u: fit %.4f %%, rms %.4f m/s^2 (%.2f %% of corner 1)\n", i + 1u, f, r,
               100.0 * r / driven);
        assert_true(f >= 99.9);
        assert_true(r >= 0.01 * driven);
        if (i == 0u) { /* the tyre on the driven platen */
            printf("  platen 1 reaction fit %.4f %%\n", fit_force(&g_rec, 0u, 2000u));
            assert_true(fit_force(&g_rec, 0u, 2000u) >= 99.9);
        }
        for (unsigned k = 0; k < 2000u; ++k) {
            assert_false(g_rec.core_lift[k][i]);
        }
    }
}

/* Corner 1 drops 40 mm in 20 ms (a cosine ramp) from 0.1 s. */
static void drive_car_drop(unsigned i, double t, double *p, double *pd)
{
    const double t0 = 0.1, dur = 0.02, depth = 0.04;
    *p = *pd = 0.0;
    if (i != 0u || t < t0) {
        return;
    }
    if (t >= t0 + dur) {
        *p = -depth;
        return;
    }
    *p = -depth * 0.5 * (1.0 - cos(PI * (t - t0) / dur));
    *pd = -depth * 0.5 * PI / dur * sin(PI * (t - t0) / dur);
}

static void car_drop_lifts_off_as_the_double_model(void **state)
{
    (void)state;
    const rig_specimen_phys_t p = car();
    run(&p, drive_car_drop, 600u, &g_rec);
    unsigned core = 0u, ref = 0u, core_first = 0u, ref_first = 0u;
    for (unsigned k = 0; k < 600u; ++k) {
        core_first = (core == 0u && g_rec.core_lift[k][0]) ? k : core_first;
        ref_first = (ref == 0u && g_rec.ref_lift[k][0]) ? k : ref_first;
        core += g_rec.core_lift[k][0] ? 1u : 0u;
        ref += g_rec.ref_lift[k][0] ? 1u : 0u;
        for (unsigned i = 1; i < 4u; ++i) {
            assert_false(g_rec.core_lift[k][i] || g_rec.ref_lift[k][i]);
        }
    }
    printf("drop: lift-off ticks core %u (from %u), double model %u (from %u); fit %.3f %%\n", core,
           core_first, ref, ref_first, fit(&g_rec, 0u, 600u));
    assert_true(ref >= 5u);
    assert_true(abs((int)core - (int)ref) <= 1);
    assert_true(abs((int)core_first - (int)ref_first) <= 1);
}

/* ---- bounds ---- */

static uint32_t g_rng = 12345u;
static uint32_t rnd(void)
{
    g_rng = g_rng * 1664525u + 1013904223u;
    return g_rng;
}
static int32_t rnd_range(int32_t lo, int32_t hi)
{
    return (int32_t)(lo + (int64_t)((uint64_t)rnd() % (uint64_t)((int64_t)hi - lo + 1)));
}
static int32_t rnd_state(void)
{
    switch (rnd() % 4u) {
    case 0:
        return RIG_STATE_BOUND;
    case 1:
        return -RIG_STATE_BOUND;
    default:
        return rnd_range(-RIG_STATE_BOUND, RIG_STATE_BOUND);
    }
}

static void bounds_sweep_has_no_overflow(void **state)
{
    (void)state;
    for (unsigned trial = 0; trial < 400u; ++trial) {
        rig_specimen_coeffs_t c = { 0 };
        c.n = (uint8_t)(2u + trial % 3u);
        c.roll_on = (uint8_t)(trial % 2u);
        c.wheel_on = (uint8_t)((trial / 2u) % 2u);
        for (unsigned i = 0; i < c.n; ++i) {
            const int32_t arm = 5 * (1 << 28); /* 5 m */
            c.x_q28[i] = (rnd() % 2u) ? arm : -arm;
            c.y_q28[i] = c.roll_on ? ((rnd() % 2u) ? arm : -arm) : 0;
            c.k_q16[i] = 10000 * 65536;
            c.kt_q16[i] = 10000 * 65536;
            c.damper[i].c_q16[0] = c.damper[i].c_q16[1] = 1 << 20;
            c.damper[i].knee_q16 = (rnd() % 2u) ? INT32_MAX : rnd_range(0, 1 << 24);
            c.damper[i].ratio_q30 = rnd_range(1, 1 << 30);
            c.f0_q12[i] = rnd_range(0, INT32_MAX);
            c.gu_m[i] = c.au_m[i] = 1 << 30;
            c.gu_shift[i] = (uint8_t)(rnd() % 40u);
            c.au_shift[i] = (uint8_t)(rnd() % 40u);
        }
        c.gz_m = c.gth_m = c.gph_m = c.az_m = c.ath_m = c.aph_m = c.h_m = 1 << 30;
        c.gz_shift = (uint8_t)(rnd() % 40u);
        c.gth_shift = (uint8_t)(rnd() % 40u);
        c.gph_shift = (uint8_t)(rnd() % 40u);
        c.az_shift = (uint8_t)(rnd() % 40u);
        c.ath_shift = (uint8_t)(rnd() % 40u);
        c.aph_shift = (uint8_t)(rnd() % 40u);
        c.h_shift = (uint8_t)(16u + rnd() % 47u);
        rig_specimen_t s;
        rig_specimen_init(&s, &c);
        s.z_q16 = rnd_state();
        s.th_q16 = rnd_state();
        s.ph_q16 = rnd_state();
        s.vz_q16 = rnd_state();
        s.wth_q16 = rnd_state();
        s.wph_q16 = rnd_state();
        for (unsigned i = 0; i < c.n; ++i) {
            s.u_q16[i] = rnd_state();
            s.vu_q16[i] = rnd_state();
        }
        for (unsigned j = 0; j < 50u; ++j) {
            int32_t pq[4], pdq[4], f[4];
            for (unsigned i = 0; i < c.n; ++i) {
                pq[i] = rnd_state();
                pdq[i] = rnd_state();
            }
            rig_specimen_substep(&s, &c, pq, pdq, f);
            const int32_t b = RIG_STATE_BOUND;
            assert_true(s.z_q16 >= -b && s.z_q16 <= b && s.vz_q16 >= -b && s.vz_q16 <= b);
            assert_true(s.th_q16 >= -b && s.th_q16 <= b && s.wph_q16 >= -b && s.wph_q16 <= b);
            for (unsigned i = 0; i < c.n; ++i) {
                assert_true(s.u_q16[i] >= -b && s.u_q16[i] <= b);
                assert_true(f[i] >= -INT32_MAX);
            }
        }
    }
}

static void conversion_refuses_and_picks_substeps(void **state)
{
    (void)state;
    rig_specimen_coeffs_t c;
    unsigned ns;
    char err[256];
    rig_specimen_phys_t p = car();
    /* the rule: h omega_max <= 0.15 and h c/m <= 0.5 */
    assert_int_equal(rig_specimen_to_coeffs(&p, RATE_HZ, 1u, &c, &ns, err, sizeof err), 0);
    const double w = rig_specimen_omega_max(&p), d = rig_specimen_damp_max(&p);
    assert_true(w / (RATE_HZ * ns) <= 0.15 && d / (RATE_HZ * ns) <= 0.5);
    assert_true(ns == 1u || w / (RATE_HZ * (ns - 1u)) > 0.15 || d / (RATE_HZ * (ns - 1u)) > 0.5);
    /* wheel hop on a 40 kg wheel: omega >= sqrt((k_s + k_t) / m_u) */
    assert_true(w >= sqrt(225e3 / 40.0));
    p.tyre_n_mm[0] = 1e4; /* 1e7 N/m on 40 kg: 500 rad/s and more */
    assert_int_equal(rig_specimen_to_coeffs(&p, RATE_HZ, 1u, &c, &ns, err, sizeof err), 0);
    assert_true(ns >= 4u);
    p = car();
    p.unsprung_kg[2] = 0.0;
    assert_int_equal(rig_specimen_to_coeffs(&p, RATE_HZ, 1u, &c, &ns, err, sizeof err), -1);
    assert_non_null(strstr(err, "corner 3"));
    p = car();
    p.rebound_n_s_m[1] = 20000.0;
    assert_int_equal(rig_specimen_to_coeffs(&p, RATE_HZ, 1u, &c, &ns, err, sizeof err), -1);
    assert_non_null(strstr(err, "damper"));
    rig_specimen_phys_t b = beam();
    b.y_m[0] = 0.5; /* no roll */
    assert_int_equal(rig_specimen_to_coeffs(&b, RATE_HZ, 1u, &c, &ns, err, sizeof err), -1);
    b = beam();
    b.n = 1u;
    assert_int_equal(rig_specimen_to_coeffs(&b, RATE_HZ, 1u, &c, &ns, err, sizeof err), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(beam_free_modes),
        cmocka_unit_test(beam_sine_matches_double_model),
        cmocka_unit_test(car_static_tyre_loads_are_the_hosts),
        cmocka_unit_test(car_one_corner_moves_all_and_matches),
        cmocka_unit_test(car_drop_lifts_off_as_the_double_model),
        cmocka_unit_test(bounds_sweep_has_no_overflow),
        cmocka_unit_test(conversion_refuses_and_picks_substeps),
    };
    return cmocka_run_group_tests(tests, 0, 0);
}
