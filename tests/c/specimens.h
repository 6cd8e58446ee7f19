/* specimens.h - the coupled specimens of the C tests (rig_specimen.h):
 * the two-poster beam of plan18 and the host's four-poster car
 * (host/src/ilcrig/_fourposter.py, MIDSIZE), in engineering units. */
#ifndef TEST_SPECIMENS_H
#define TEST_SPECIMENS_H

#include "rig_specimen_coeffs.h"

/* The two-poster beam of plan18 (two-poster.ini): 400 kg, 120 kg m^2,
 * ends at -+1 m, 100 N/mm, 2 N/(mm/s) (rebound 3, knee 50 mm/s, ratio 0.5). */
static inline rig_specimen_phys_t beam(void)
{
    rig_specimen_phys_t p = { 0 };
    p.n = 2u;
    p.body_kg = 400.0;
    p.pitch_kgm2 = 120.0;
    for (unsigned i = 0; i < 2u; ++i) {
        p.x_m[i] = i == 0u ? -1.0 : 1.0;
        p.spring_n_mm[i] = 100.0;
        p.compression_n_s_m[i] = 2000.0;
        p.rebound_n_s_m[i] = 3000.0;
        p.knee_mm_s[i] = 50.0;
        p.ratio[i] = 0.5;
        p.platen_kg[i] = 50.0;
    }
    return p;
}

/* _fourposter.MIDSIZE, corners fl fr rl rr. */
static inline rig_specimen_phys_t car(void)
{
    rig_specimen_phys_t p = { 0 };
    const double a = 1.25, b = 1.45, t = 1.55;
    p.n = 4u;
    p.body_kg = 1500.0;
    p.pitch_kgm2 = 1500.0 * a * b;
    p.roll_kgm2 = 1500.0 * 0.6 * 0.6;
    for (unsigned i = 0; i < 4u; ++i) {
        const int front = i < 2u;
        p.x_m[i] = front ? a : -b;
        p.y_m[i] = (i % 2u == 0u) ? t / 2.0 : -t / 2.0;
        p.unsprung_kg[i] = front ? 40.0 : 36.0;
        p.tyre_n_mm[i] = 200.0;
        p.spring_n_mm[i] = 25.0;
        p.compression_n_s_m[i] = front ? 1200.0 : 1000.0;
        p.rebound_n_s_m[i] = front ? 3200.0 : 3000.0;
        p.platen_kg[i] = 50.0;
    }
    return p;
}

#endif /* TEST_SPECIMENS_H */
