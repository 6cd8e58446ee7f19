/* rig_specimen.c - the coupled specimen, a rigid body on N corners (see
 * rig_specimen.h). */
#include "rig_specimen.h"

#include "rig_fixed.h"

#define FORCE_BOUND    ((int64_t)INT32_MAX)
#define DAMPER_V_BOUND ((int64_t)1 << 28)

void rig_specimen_init(rig_specimen_t *s, const rig_specimen_coeffs_t *c)
{
    RIG_ASSERT(s != 0 && c != 0 && c->n >= 1u && c->n <= RIG_SPECIMEN_CORNERS);
    (void)c;
    s->z_q16 = s->vz_q16 = s->dvz_q16 = 0;
    s->th_q16 = s->wth_q16 = s->dwth_q16 = 0;
    s->ph_q16 = s->wph_q16 = s->dwph_q16 = 0;
    s->rz = s->rth = s->rph = 0;
    for (unsigned i = 0; i < RIG_SPECIMEN_CORNERS; ++i) {
        s->u_q16[i] = s->vu_q16[i] = s->dvu_q16[i] = s->ru[i] = 0;
        s->accel_q16[i] = s->body_accel_q16[i] = 0;
        s->liftoff_substeps[i] = 0u;
    }
}

static int32_t clamp_state(int64_t x)
{
    return (int32_t)rig_clamp_s64(x, -(int64_t)RIG_STATE_BOUND, (int64_t)RIG_STATE_BOUND);
}

/* x + h v (drift), saturated to the state bound, with the rounding carried
 * over to the next drift in *r (1/65536 of the position's LSB, |r| <= 2^15),
 * so that the position is the exact sum of h v to 2^-32 mm: without it, the
 * rounding accumulates as noise in the stiff tyre (a 40 kg wheel on 200 N/mm:
 * 1e-4 m/s^2 rms), with it the 2e-5 of the position's own LSB remains.
 * h_shift >= 16 (h <= 2^14 s): v h_m < 2^60, r 2^(s-16) <= 2^61. */
static int32_t drift(int32_t x, int32_t v, int32_t *r, const rig_specimen_coeffs_t *c)
{
    const unsigned sh = c->h_shift;
    const int64_t acc = (int64_t)v * c->h_m + (int64_t)*r * ((int64_t)1 << (sh - 16u));
    const int64_t dx = rig_rshift_round(acc, sh);
    *r = (int32_t)rig_rshift_round(acc - dx * ((int64_t)1 << sh), sh - 16u);
    return clamp_state((int64_t)x + dx);
}

/* The velocity at the whole substep: v(n+1/2) + dv/2. */
static int32_t vel_now(int32_t v, int32_t dv)
{
    return rig_sat_s32((int64_t)v + rig_rshift_round(dv, 1));
}

/* A force (or torque) times a gain m >> shift, |F| <= 2^31, |m| <= 2^30. */
static int32_t gain(int64_t f, int32_t m, uint8_t shift)
{
    return rig_sat_s32(rig_rshift_round(f * m, shift));
}

/* Spring k (N/mm Q16.16) on deflection d (mm, int64 < 2^31 in magnitude)
 * plus the damper at closing speed v (mm/s), N Q20.12 clamped. */
static int64_t corner_force(const rig_specimen_coeffs_t *c, unsigned i, int64_t d, int64_t v)
{
    const int32_t vc = (int32_t)rig_clamp_s64(v, -DAMPER_V_BOUND, DAMPER_V_BOUND);
    const int64_t f = rig_rshift_round((int64_t)c->k_q16[i] * d, 20) +
                      rig_rshift_round(rig_damper_force_q16(&c->damper[i], vc), 4);
    return rig_clamp_s64(f, -FORCE_BOUND, FORCE_BOUND);
}

void rig_specimen_substep(rig_specimen_t *s, const rig_specimen_coeffs_t *c, const int32_t p_q16[],
                          const int32_t pdot_q16[], int32_t f_platen_q8[])
{
    const unsigned n = c->n;
    /* 1. drift */
    s->z_q16 = drift(s->z_q16, s->vz_q16, &s->rz, c);
    s->th_q16 = drift(s->th_q16, s->wth_q16, &s->rth, c);
    s->ph_q16 = drift(s->ph_q16, s->wph_q16, &s->rph, c);
    /* 2. velocities now, corner forces */
    const int32_t vz = vel_now(s->vz_q16, s->dvz_q16);
    const int32_t wth = vel_now(s->wth_q16, s->dwth_q16);
    const int32_t wph = vel_now(s->wph_q16, s->dwph_q16);
    int64_t fz = 0, tth = 0, tph = 0;
    int64_t fwheel[RIG_SPECIMEN_CORNERS];
    for (unsigned i = 0; i < n; ++i) {
        /* body corner: mm = mm + (m Q3.28 * mrad Q16.16) >> 28 */
        const int32_t zb =
            rig_sat_s32((int64_t)s->z_q16 + rig_rshift_round((int64_t)c->x_q28[i] * s->th_q16 +
                                                                 (int64_t)c->y_q28[i] * s->ph_q16,
                                                             28));
        const int32_t vb = rig_sat_s32(
            (int64_t)vz +
            rig_rshift_round((int64_t)c->x_q28[i] * wth + (int64_t)c->y_q28[i] * wph, 28));
        int64_t fb; /* the corner's force on the body, N Q20.12 */
        if (c->wheel_on) {
            s->u_q16[i] = drift(s->u_q16[i], s->vu_q16[i], &s->ru[i], c);
            const int32_t vu = vel_now(s->vu_q16[i], s->dvu_q16[i]);
            fb = corner_force(c, i, (int64_t)s->u_q16[i] - zb, (int64_t)vu - vb);
            int64_t ft =
                rig_rshift_round((int64_t)c->kt_q16[i] * ((int64_t)p_q16[i] - s->u_q16[i]), 20);
            if (ft <= -(int64_t)c->f0_q12[i]) {
                ft = -(int64_t)c->f0_q12[i];
                rig_count(&s->liftoff_substeps[i]);
            }
            ft = rig_clamp_s64(ft, -FORCE_BOUND, FORCE_BOUND);
            fwheel[i] = rig_clamp_s64(ft - fb, -FORCE_BOUND, FORCE_BOUND);
            f_platen_q8[i] = (int32_t)rig_rshift_round(-ft, 4);
        } else {
            fb = corner_force(c, i, (int64_t)p_q16[i] - zb, (int64_t)pdot_q16[i] - vb);
            fwheel[i] = 0;
            f_platen_q8[i] = (int32_t)rig_rshift_round(-fb, 4);
        }
        fz += fb;
        /* N m Q20.12: (m Q3.28 * N Q20.12) >> 28, each < 2^34 */
        tth += rig_rshift_round((int64_t)c->x_q28[i] * fb, 28);
        tph += rig_rshift_round((int64_t)c->y_q28[i] * fb, 28);
    }
    fz = rig_clamp_s64(fz, -FORCE_BOUND, FORCE_BOUND);
    tth = rig_clamp_s64(tth, -FORCE_BOUND, FORCE_BOUND);
    tph = c->roll_on ? rig_clamp_s64(tph, -FORCE_BOUND, FORCE_BOUND) : 0;
    /* 3. kick */
    s->dvz_q16 = gain(fz, c->gz_m, c->gz_shift);
    s->vz_q16 = clamp_state((int64_t)s->vz_q16 + s->dvz_q16);
    s->dwth_q16 = gain(tth, c->gth_m, c->gth_shift);
    s->wth_q16 = clamp_state((int64_t)s->wth_q16 + s->dwth_q16);
    if (c->roll_on) {
        s->dwph_q16 = gain(tph, c->gph_m, c->gph_shift);
        s->wph_q16 = clamp_state((int64_t)s->wph_q16 + s->dwph_q16);
    }
    /* 4. accelerations: m/s^2 (rad/s^2) Q16.16 */
    const int32_t az = gain(fz, c->az_m, c->az_shift);
    const int32_t ath = gain(tth, c->ath_m, c->ath_shift);
    const int32_t aph = c->roll_on ? gain(tph, c->aph_m, c->aph_shift) : 0;
    for (unsigned i = 0; i < n; ++i) {
        /* m/s^2 = m/s^2 + (m Q3.28 * rad/s^2 Q16.16) >> 28 */
        s->body_accel_q16[i] = rig_sat_s32(
            (int64_t)az +
            rig_rshift_round((int64_t)c->x_q28[i] * ath + (int64_t)c->y_q28[i] * aph, 28));
        if (c->wheel_on) {
            s->dvu_q16[i] = gain(fwheel[i], c->gu_m[i], c->gu_shift[i]);
            s->vu_q16[i] = clamp_state((int64_t)s->vu_q16[i] + s->dvu_q16[i]);
            s->accel_q16[i] = gain(fwheel[i], c->au_m[i], c->au_shift[i]);
        } else {
            s->accel_q16[i] = s->body_accel_q16[i];
        }
    }
}
