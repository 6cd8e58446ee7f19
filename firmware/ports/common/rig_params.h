/* rig_params.h - the ONE parameter table of a plant file and its parser
 * (rig_params.c). The start-up conversion to the core's coefficients is
 * rig_coeffs.h; rigtarget, rigsim and the board build (through the header that
 * `rigsim --dump-coefficients` prints) all use both.
 *
 * Plant file: `key = value` lines; `#` starts a comment; blank lines are
 * ignored. A missing key takes its default. An unknown key, a repeated key, a
 * bad number or an out-of-range value is an error whose message names the
 * key and the line ("plant.ini:12: controller.kp: ..."); callers exit 2.
 *
 * Axes (issue 18): `axes` (1..RIG_MAX_AXES) is the number of coupled axes. A
 * key flagged RIG_PF_AXIS may also be given as `axisN.<key>` (N = 1..axes,
 * written without leading zeros): the value of axis N alone, over the shared
 * `<key>` (or its default) that every other axis keeps. It passes the same
 * checks as the shared key and its errors name the key as written
 * ("plant.ini:7: axis2.controller.kp: ..."); `axisN.` on a key without the
 * flag is "not a per-axis key", an N outside 1..axes is "the plant has 2
 * axes". `axes` may follow the axisN lines: the axis numbers are checked once
 * the whole text is parsed. rig_params_axis_view() gives one axis as a flat
 * rig_params_t, which the single-axis conversion (rig_params_to_coeffs) takes
 * unchanged; a "0 = the plant's own" key (limits.stroke_mm) then refers to
 * that axis's own value.
 */
#ifndef RIG_PARAMS_H
#define RIG_PARAMS_H

#include <stddef.h>
#include <stdio.h>

#include "rig_busload.h"  /* the bus-load rule of target.bus_bitrate */
#include "rig_ranges.h"   /* ranges shared with the parameter protocol */
#include "rig_specimen.h" /* RIG_SPECIMEN_DAMPER_MAX_N_S_M */
#include "rig_warp.h"     /* the warp weights' bound */

/* flags of a table entry */
#define RIG_PF_INT      1u /* value must be an integer */
#define RIG_PF_ZERO_OFF 2u /* 0 is accepted besides [min, max]: "off" / "same as the plant" */
#define RIG_PF_AXIS     4u /* may also be given as axisN.<key>: axis N's own value */

/* The hydraulic actuator's substep rule, h w_oil,max <= RIG_HYD_H_OMEGA
 * (rig_coeffs.c; why this value: docs/plant-physics.md), and its text for the
 * parameter table. */
#define RIG_HYD_H_OMEGA 0.15
#define RIG_PP_STR(x)   #x
#define RIG_PP_XSTR(x)  RIG_PP_STR(x)

/* Nano units of rig_ranges.h (the wire's gains) -> engineering units. */
#define RIG_PP_NANO(n) ((double)(n) / 1e9)

/* The warp weight's bound of rig_warp.h (Q8.24) as a number. */
#define RIG_PP_WARP_W_MAX ((double)RIG_WARP_WEIGHT_MAX_Q24 / 16777216.0)

/* X(id, key, unit, default, min, max, flags, help). A range shared with the
 * parameter protocol comes from rig_ranges.h / rig_config.h, never a literal. */
/* clang-format off */
#define RIG_PARAM_LIST(X) \
    X(RATE_HZ, "rate_hz", "Hz", 1000, RIG_RATE_HZ_MIN, RIG_RATE_HZ_MAX, RIG_PF_INT, "control and sample tick") \
    X(SUBSTEPS, "model_substeps", "-", 2, 1, 16, RIG_PF_INT, "plant integration steps per tick; the hydraulic actuator takes at least enough for h <= " RIG_PP_XSTR(RIG_HYD_H_OMEGA) " / w_oil,max") \
    X(AXES, "axes", "-", 1, 1, RIG_MAX_AXES, RIG_PF_INT, "coupled axes (actuators) of the plant; a key marked per axis may be given as axisN.<key> for axis N alone") \
    X(KP, "controller.kp", "1/mm", 0.0028, 0, RIG_PP_NANO(RIG_KP_N_MAX), RIG_PF_AXIS, "proportional gain, valve command per mm") \
    X(KI, "controller.ki", "1/(mm*s)", 0, 0, RIG_PP_NANO(RIG_KI_N_MAX), RIG_PF_AXIS, "integral gain, valve command per mm*s") \
    X(KD, "controller.kd", "1/(mm/s)", 0, 0, RIG_PP_NANO(RIG_KD_N_MAX), RIG_PF_AXIS, "derivative gain on the measurement, valve command per mm/s") \
    X(KFF, "controller.kff", "-", 0.57, 0, RIG_PP_NANO(RIG_KFF_N_MAX), RIG_PF_AXIS, "velocity feed-forward, fraction of the ideal 1/max_velocity") \
    X(DFILT_HZ, "controller.derivative_filter_hz", "Hz", 100, 1, 2000, RIG_PF_AXIS, "corner of the first-order filter of the derivative") \
    X(OUT_LIMIT, "controller.output_limit", "-", 1, 0.01, 1, RIG_PF_AXIS, "valve command clamp, fraction of full command") \
    X(VALVE_HZ, "valve.natural_frequency_hz", "Hz", 97, 10, 1000, RIG_PF_AXIS, "servo-valve natural frequency (eq. 2-3)") \
    X(VALVE_ZETA, "valve.damping", "-", 0.3, 0.05, 2, RIG_PF_AXIS, "servo-valve damping ratio") \
    X(SPOOL_LIMIT, "valve.spool_limit", "-", 1.2, 0.1, 1.5, RIG_PF_AXIS, "normalised spool travel at the stiffness jump (eq. 4)") \
    X(RATED_FLOW, "valve.rated_flow_l_min", "L/min", 0, 1, 1000, RIG_PF_ZERO_OFF | RIG_PF_AXIS, "hydraulic actuator: rated flow at full command and valve.rated_drop_bar (orifice law, chambers, friction); 0 = the paper's linear actuator") \
    X(RATED_DROP, "valve.rated_drop_bar", "bar", 70, 5, 350, RIG_PF_AXIS, "valve pressure drop (both lands) of the rated flow (Moog G761: 70)") \
    X(LAP, "valve.lap", "-", 0, -0.2, 0.2, RIG_PF_AXIS, "land overlap (> 0) or underlap (< 0), fraction of the spool travel at full command") \
    X(LAMINAR, "valve.laminar_bar", "bar", 1, 0.05, 20, RIG_PF_AXIS, "pressure drop per land below which the flow is laminar (regularises the square root)") \
    X(SUPPLY, "hydraulics.supply_bar", "bar", 207, 20, 400, RIG_PF_AXIS, "supply pressure") \
    X(RETURN, "hydraulics.return_bar", "bar", 0, 0, 50, RIG_PF_AXIS, "return pressure (below supply - 10 bar)") \
    X(BULK, "hydraulics.bulk_modulus_mpa", "MPa", 1400, 100, 2500, RIG_PF_AXIS, "effective bulk modulus of the oil (with entrained air and hose compliance)") \
    X(VMAX, "actuator.max_velocity_mm_s", "mm/s", 4500, 100, RIG_HARD_VELOCITY_MM_S, RIG_PF_ZERO_OFF | RIG_PF_AXIS, "steady velocity at full spool (MTS-850: 4500); hydraulic actuator: the no-load velocity controller.kff refers to, 0 = the orifice law's") \
    X(TAU_MS, "actuator.time_constant_ms", "ms", 0.3, 0.05, 100, RIG_PF_AXIS, "M/k_d of eq. 5 (linear actuator only)") \
    X(STROKE, "actuator.stroke_mm", "mm", 250, 1, RIG_HARD_STROKE_MM, RIG_PF_AXIS, "total stroke, end stops at +-stroke/2") \
    X(END_STOPS, "actuator.end_stops", "0/1", 1, 0, 1, RIG_PF_INT | RIG_PF_AXIS, "hard end stops on (1) or off (0)") \
    X(MASS_KG, "actuator.moving_mass_kg", "kg", 50, 1, 10000, RIG_PF_AXIS, "moving mass M (specimen force, oil column)") \
    X(BORE, "actuator.bore_mm", "mm", 40, 5, 500, RIG_PF_AXIS, "piston (bore) diameter") \
    X(ROD, "actuator.rod_mm", "mm", 32, 0, 490, RIG_PF_AXIS, "rod diameter on the chamber-2 side: A2 = pi/4 (bore^2 - rod^2)") \
    X(AREA_RATIO, "actuator.area_ratio", "-", 1, 0.1, 1, RIG_PF_AXIS, "A2/A1: 1 = double-rod; 1 - (rod/bore)^2 = single-rod (chamber 1 the full bore)") \
    X(HOSE_CM3, "actuator.hose_volume_cm3", "cm^3", 30, 1, 10000, RIG_PF_AXIS, "hose, manifold and dead volume of each chamber (its oil at the end of stroke)") \
    X(LEAKAGE, "actuator.leakage_l_min_bar", "L/(min*bar)", 0, 0, 1, RIG_PF_AXIS, "internal leakage across the piston per bar of chamber pressure difference") \
    X(FRIC_C, "friction.coulomb_n", "N", 0, 0, 20000, RIG_PF_AXIS, "Coulomb (sliding) seal friction; 0 with breakaway 0 = no friction") \
    X(FRIC_S, "friction.breakaway_n", "N", 0, 0, 20000, RIG_PF_AXIS, "break-away (static) friction, >= coulomb; 0 = coulomb (no Stribeck dip)") \
    X(FRIC_VS, "friction.stribeck_mm_s", "mm/s", 10, 0.1, 1000, RIG_PF_AXIS, "Stribeck velocity: break-away falls to Coulomb as 1/(1 + (v/v_s)^2)") \
    X(FRIC_VISC, "friction.viscous_n_s_m", "N*s/m", 0, 0, 100000, RIG_PF_AXIS, "viscous friction") \
    X(FRIC_BAND, "friction.smoothing_mm_s", "mm/s", 1, 0.01, 100, RIG_PF_AXIS, "friction ramps through zero over +-this velocity (smoothed Coulomb)") \
    X(OIL_HZ, "oil_column.frequency_hz", "Hz", 0, 20, 2000, RIG_PF_ZERO_OFF | RIG_PF_AXIS, "oil-column resonance; 0 = rigid (the paper's model); linear actuator only") \
    X(OIL_ZETA, "oil_column.damping", "-", 0.1, 0.01, 2, RIG_PF_AXIS, "oil-column damping ratio") \
    X(SPEC_COMP, "specimen.compression_n_s_m", "N*s/m", 0, 0, 100000, RIG_PF_AXIS, "specimen damping in compression (v > 0); 0 with rebound 0 = no specimen. With specimen.body_kg > 0: the corner's damper (suspension or beam end, platen or wheel towards the body = compression, at most " RIG_PP_XSTR(RIG_SPECIMEN_DAMPER_MAX_N_S_M) "), and the axis has no specimen of its own") \
    X(SPEC_REB, "specimen.rebound_n_s_m", "N*s/m", 0, 0, 100000, RIG_PF_AXIS, "specimen damping in rebound (v < 0); with specimen.body_kg > 0 the corner's") \
    X(SPEC_KNEE, "specimen.blowoff_mm_s", "mm/s", 0, 10, 10000, RIG_PF_ZERO_OFF | RIG_PF_AXIS, "blow-off knee velocity; 0 = no knee; with specimen.body_kg > 0 the corner damper's") \
    X(SPEC_RATIO, "specimen.blowoff_ratio", "-", 0.3, 0, 1, RIG_PF_AXIS, "damping slope above the knee / below it") \
    X(SPEC_SPRING, "specimen.spring_n_mm", "N/mm", 0, 0, 10000, RIG_PF_AXIS, "specimen spring rate, force -k x about mid-stroke (hydraulic actuator); with specimen.body_kg > 0 the corner's spring (suspension or beam end, > 0 on every axis), on any actuator") \
    X(BODY_KG, "specimen.body_kg", "kg", 0, 1, 10000, RIG_PF_ZERO_OFF, "coupled specimen: a rigid body on the axes (a beam on 2, a car on 4), its mass; 0 = none (each axis has its own specimen.* or none)") \
    X(PITCH_KGM2, "specimen.pitch_kgm2", "kg*m^2", 0, 1, 100000, RIG_PF_ZERO_OFF, "coupled specimen: pitch inertia about the centre of mass (needed, > 0, with specimen.body_kg)") \
    X(ROLL_KGM2, "specimen.roll_kgm2", "kg*m^2", 0, 1, 100000, RIG_PF_ZERO_OFF, "coupled specimen: roll inertia about the centre of mass; 0 = no roll (a beam: every specimen.y_m 0)") \
    X(SPEC_X, "specimen.x_m", "m", 0, -5, 5, RIG_PF_AXIS, "coupled specimen: the corner's lever arm forwards from the body's centre of mass; every axis gives its own axisN.specimen.x_m") \
    X(SPEC_Y, "specimen.y_m", "m", 0, -5, 5, RIG_PF_AXIS, "coupled specimen: the corner's lever arm to the left of the body's centre of mass (with roll only)") \
    X(UNSPRUNG_KG, "specimen.unsprung_kg", "kg", 0, 1, 1000, RIG_PF_ZERO_OFF | RIG_PF_AXIS, "coupled specimen: the wheel's (unsprung) mass of a car corner, on its tyre; 0 = beam corner (spring and damper straight onto the platen); all corners alike") \
    X(TYRE_N_MM, "specimen.tyre_n_mm", "N/mm", 0, 1, 10000, RIG_PF_ZERO_OFF | RIG_PF_AXIS, "coupled specimen: tyre stiffness of a car corner (it lifts off the platen); 0 = none (a beam corner)") \
    X(ACC_RES, "specimen.accel_resolution_m_s2", "m/s^2", 0.002, 0, 10, 0, "coupled specimen: quantisation step of each corner's remote accelerometer (spindle or beam end); 0 = none") \
    X(ACC_NOISE, "specimen.accel_noise_m_s2_rms", "m/s^2", 0.02, 0, 100, 0, "coupled specimen: white noise rms of each corner's accelerometer (the host's _fourposter.NOISE_M_S2); 0 = none") \
    X(ACC_SEED, "specimen.accel_seed", "-", 2, 0, 4294967295.0, RIG_PF_INT, "coupled specimen: noise seed of the accelerometers, axis N's is this + N - 1") \
    X(SENSOR_BITS, "sensor.bits", "-", 16, 8, 24, RIG_PF_INT | RIG_PF_ZERO_OFF | RIG_PF_AXIS, "LVDT quantisation over the full stroke; 0 = off") \
    X(SENSOR_NOISE, "sensor.noise_um_rms", "um", 1, 0, 1000, RIG_PF_AXIS, "LVDT white noise rms") \
    X(SENSOR_SEED, "sensor.seed", "-", 0, 0, 4294967295.0, RIG_PF_INT | RIG_PF_AXIS, "seed of the deterministic noise") \
    X(LC_CAP, "load_cell.capacity_kn", "kN", 0, 1, 100, RIG_PF_ZERO_OFF | RIG_PF_AXIS, "load cell in series with the specimen, its reading saturates at +-capacity; 0 = none") \
    X(LC_RES, "load_cell.resolution_n", "N", 5, 0, 1000, RIG_PF_AXIS, "load cell quantisation step; 0 = none (RIG_FORCE carries 4 N steps)") \
    X(LC_NOISE, "load_cell.noise_n_rms", "N", 0, 0, 1000, RIG_PF_AXIS, "load cell white noise rms") \
    X(LC_SEED, "load_cell.seed", "-", 1, 0, 4294967295.0, RIG_PF_INT | RIG_PF_AXIS, "seed of the load cell's deterministic noise") \
    X(LIM_STROKE, "limits.stroke_mm", "mm", 0, RIG_LIMIT_STROKE_MM_MIN, RIG_HARD_STROKE_MM, RIG_PF_ZERO_OFF | RIG_PF_AXIS, "software stroke limit (total); 0 = actuator.stroke_mm") \
    X(LIM_VEL, "limits.velocity_mm_s", "mm/s", 0, RIG_LIMIT_VELOCITY_MM_S_MIN, RIG_HARD_VELOCITY_MM_S, RIG_PF_ZERO_OFF | RIG_PF_AXIS, "software limit on drive steps; 0 = 2 x actuator.max_velocity_mm_s (within the hard limit)") \
    X(LIM_ACC, "limits.acceleration_mm_s2", "mm/s^2", 10000000, RIG_LIMIT_ACCEL_MM_S2_MIN, RIG_HARD_ACCEL_MM_S2, RIG_PF_AXIS, "software acceleration limit") \
    X(WARP_MM, "limits.warp_mm", "mm", 0, 0.001, RIG_HARD_STROKE_MM, RIG_PF_ZERO_OFF, "warp limit on the position references of 2 or more axes: the magnitude of their sum weighted by limits.warp_weight (rig_warp.h); 0 = off") \
    X(WARP_W, "limits.warp_weight", "-", 0, -RIG_PP_WARP_W_MAX, RIG_PP_WARP_W_MAX, RIG_PF_AXIS, "the axis's weight in the warp (four-poster twist: 1, -1, -1, 1); with limits.warp_mm only") \
    X(HEARTBEAT_MS, "target.heartbeat_timeout_ms", "ms", 100, RIG_HEARTBEAT_TIMEOUT_MS_MIN, RIG_HEARTBEAT_TIMEOUT_MS_MAX, RIG_PF_INT, "host silence that triggers the safe ramp") \
    X(BUS_BITRATE, "target.bus_bitrate", "bit/s", 0, RIG_BUSLOAD_BITRATE_MIN, RIG_BUSLOAD_BITRATE_MAX, RIG_PF_INT | RIG_PF_ZERO_OFF, "CAN bit rate of the target's bus: a rate or stream whose worst-case bus load is above " RIG_PP_XSTR(RIG_BUSLOAD_MAX_PERCENT) " % of it is refused; 0 = not checked")
/* clang-format on */

#define RIG_PARAM_ENUM(id, key, unit, def, min, max, flags, help) RIG_P_##id,
typedef enum rig_param_id { RIG_PARAM_LIST(RIG_PARAM_ENUM) RIG_P_COUNT } rig_param_id_t;
#undef RIG_PARAM_ENUM

typedef struct rig_param_def {
    const char *key;
    const char *unit;
    double def;
    double min;
    double max;
    unsigned flags;
    const char *help;
} rig_param_def_t;

extern const rig_param_def_t rig_param_table[RIG_P_COUNT];

/* Values of every key, and the line each came from (0: the default); and
 * the axisN.<key> overrides, axis N at index N - 1 (ax_set 0: none, the
 * shared value holds). */
typedef struct rig_params {
    double v[RIG_P_COUNT];
    unsigned line[RIG_P_COUNT];
    const char *source; /* file name used in messages */
    double ax[RIG_MAX_AXES][RIG_P_COUNT];
    unsigned ax_line[RIG_MAX_AXES][RIG_P_COUNT];
    unsigned char ax_set[RIG_MAX_AXES][RIG_P_COUNT];
    /* in a view (rig_params_axis_view): N when v[i] is axisN.<key>'s, else 0 */
    unsigned char from_axis[RIG_P_COUNT];
} rig_params_t;

/* Error text buffer size that always suffices. */
#define RIG_PARAMS_ERR_LEN 256u

void rig_params_defaults(rig_params_t *p);

/* The key of a value as the plant file wrote it, for messages: "axis2.valve.lap"
 * when the value is an axis's override (a view), else the shared key. */
const char *rig_params_key(const rig_params_t *p, rig_param_id_t id);

/* Index of a key, or -1. */
int rig_params_find(const char *key);

/* Checks a value against the table entry: 0 or -1 with a message naming the key. */
int rig_params_check(rig_param_id_t id, double value, char *err, size_t errlen);

/* Parses plant-file text (NUL-terminated) on top of the current values. 0 or
 * -1 with a message "<source>:<line>: <key>: <problem>". After the text, every
 * override's axis is checked against `axes`. */
int rig_params_parse(rig_params_t *p, const char *text, char *err, size_t errlen);

/* Axis `axis` (1..RIG_MAX_AXES) as flat parameters: p's shared values with
 * that axis's overrides in their place (line: the override's line), and no
 * overrides left. Without any override in p, *out is a copy of *p. out may
 * be p. */
void rig_params_axis_view(const rig_params_t *p, unsigned axis, rig_params_t *out);

/* Defaults, then the file at `path`. 0 or -1 with a message. */
int rig_params_load(rig_params_t *p, const char *path, char *err, size_t errlen);

/* The parameter table as Markdown table rows (README format). */
void rig_params_print_table(FILE *f);

/* Formats a message into err (errlen bytes, may be 0) and returns -1: the
 * error path of the parser and of the start-up conversion. */
int rig_params_fail(char *err, size_t errlen, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#endif /* RIG_PARAMS_H */
