/* rig_specimen_coeffs.h - the coupled specimen (rig_specimen.h) from
 * engineering units: start-up only, in double (ports). */
#ifndef RIG_SPECIMEN_COEFFS_H
#define RIG_SPECIMEN_COEFFS_H

#include <stddef.h>

#include "rig_specimen.h"

/* Standard gravity of the statics, m/s^2 (the host's _fourposter.GRAVITY_M_S2). */
#define RIG_SPECIMEN_G 9.81

/* h c/m bound per DOF of the substep rule (h omega_max <= RIG_HYD_H_OMEGA is
 * the other). */
#define RIG_SPECIMEN_H_DAMP 0.5

/* The specimen in engineering units. Corners 0..n-1; the body's CG is the
 * origin of x_m (forwards) and y_m (left). A corner with unsprung_kg > 0 is a
 * car corner (every corner must then be one, with tyre_n_mm > 0); else a beam
 * end (spring and damper straight onto the platen). roll_kgm2 = 0: no roll. */
typedef struct rig_specimen_phys {
    unsigned n;
    double body_kg, pitch_kgm2, roll_kgm2;
    double x_m[RIG_SPECIMEN_CORNERS], y_m[RIG_SPECIMEN_CORNERS];
    double unsprung_kg[RIG_SPECIMEN_CORNERS];
    double spring_n_mm[RIG_SPECIMEN_CORNERS];
    double compression_n_s_m[RIG_SPECIMEN_CORNERS], rebound_n_s_m[RIG_SPECIMEN_CORNERS];
    double knee_mm_s[RIG_SPECIMEN_CORNERS]; /* 0: no knee */
    double ratio[RIG_SPECIMEN_CORNERS];     /* slope above the knee / below (0 < r <= 1) */
    double tyre_n_mm[RIG_SPECIMEN_CORNERS];
    /* the platen's moving mass (kg) for the substep rule; 0: not counted */
    double platen_kg[RIG_SPECIMEN_CORNERS];
} rig_specimen_phys_t;

/* Static tyre loads of a car specimen, N (0 for beam ends): the body's
 * weight on the corners by the 3x3 (2x2 without roll) body statics with the
 * suspension and tyre in series at each corner, plus the unsprung weight.
 * 0, or -1 with a message (a singular body system). */
int rig_specimen_static_loads(const rig_specimen_phys_t *p, double f0_n[], char *err,
                              size_t errlen);

/* An upper bound of the undamped coupled system's highest angular frequency,
 * rad/s (Gershgorin on M^-1/2 K M^-1/2, platens with platen_kg > 0 as DOFs,
 * else held); the largest h c/m of a DOF per second (c/m, 1/s). */
double rig_specimen_omega_max(const rig_specimen_phys_t *p);
double rig_specimen_damp_max(const rig_specimen_phys_t *p);

/* The smallest substep count >= min_substeps at rate_hz with h omega_max <=
 * RIG_HYD_H_OMEGA and h c/m <= RIG_SPECIMEN_H_DAMP, and the coefficients at
 * it. 0, or -1 with a message. */
int rig_specimen_to_coeffs(const rig_specimen_phys_t *p, double rate_hz, unsigned min_substeps,
                           rig_specimen_coeffs_t *c, unsigned *substeps, char *err, size_t errlen);

#endif /* RIG_SPECIMEN_COEFFS_H */
