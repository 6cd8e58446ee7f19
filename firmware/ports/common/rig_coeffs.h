/* rig_coeffs.h - the ONE start-up conversion, plant-file values in
 * engineering units -> the core's rig_coeffs_t (rig_coeffs.c, floating point,
 * ports only), and the board-header emitter (rig_coeffs_print.c) that carries
 * its result into the float-free board build.
 */
#ifndef RIG_COEFFS_H
#define RIG_COEFFS_H

#include <stddef.h>
#include <stdio.h>

#include "rig_loop.h"
#include "rig_params.h"

/* The start-up conversion of checked plant values. The software limits and
 * their ceiling (coeffs.plant_limits) are the plant file's limits.*. 0, or -1
 * with a message naming the key (and its line). */
int rig_params_to_coeffs(const rig_params_t *p, rig_coeffs_t *c, char *err, size_t errlen);

/* The sensor noise coefficient (rig_sensor.h noise_coef_q24) of an rms in
 * the value's unit, for a value with `frac` fraction bits. */
int32_t rig_sensor_noise_coef(double rms, int frac);

/* A sensor's quantisation, noise and seed (rig_sensor.h) from its resolution
 * and noise rms in the value's unit (0: none), for a value with `frac`
 * fraction bits; a resolution finer than one LSB is one LSB. The load cell
 * and the remote accelerometers take it; other fields are left as they are. */
void rig_sensor_from_units(rig_sensor_coeffs_t *s, double resolution, double noise_rms, int frac,
                           uint32_t seed);

/* The coefficients as a C header defining `static const rig_coeffs_t <name>`. */
void rig_coeffs_print_header(FILE *f, const rig_coeffs_t *c, const char *name);

#endif /* RIG_COEFFS_H */
