/* rig_axes_coeffs.c - the N-axis start-up conversion (rig_axes_coeffs.h). */
#include "rig_axes_coeffs.h"

#include <math.h>
#include <string.h>

#include "rig_busload.h"
#include "rig_coeffs.h"
#include "rig_single_axis.h"
#include "rig_specimen_coeffs.h"

/* A corner's key as it is to be written and its line: axisN.<key> where the
 * axis overrides it or the key is not in the file (then at body_kg's line),
 * else the shared <key> at its line. */
typedef struct corner_key {
    char name[96];
    unsigned line;
} corner_key_t;

static corner_key_t corner_key(const rig_params_t *p, unsigned a, rig_param_id_t id)
{
    corner_key_t k;
    const char *key = rig_param_table[id].key;
    if (p->ax_set[a][id]) {
        snprintf(k.name, sizeof k.name, "axis%u.%s", a + 1u, key);
        k.line = p->ax_line[a][id];
    } else if (p->line[id] != 0u) {
        snprintf(k.name, sizeof k.name, "%s", key);
        k.line = p->line[id];
    } else {
        snprintf(k.name, sizeof k.name, "axis%u.%s", a + 1u, key);
        k.line = p->line[RIG_P_BODY_KG];
    }
    return k;
}

static const char *src_of(const rig_params_t *p)
{
    return p->source != NULL ? p->source : "plant";
}

/* A per-axis value: axis a's override or the shared value. */
static double axv(const rig_params_t *p, unsigned a, rig_param_id_t id)
{
    return p->ax_set[a][id] ? p->ax[a][id] : p->v[id];
}

/* The first line a key is set on (shared or any axis), 0: nowhere; its name. */
static unsigned set_at(const rig_params_t *p, rig_param_id_t id, char *name, size_t n)
{
    unsigned line = p->line[id];
    snprintf(name, n, "%s", rig_param_table[id].key);
    for (unsigned a = 0u; a < (unsigned)RIG_MAX_AXES; ++a) {
        if (p->ax_set[a][id] && (line == 0u || p->ax_line[a][id] < line)) {
            line = p->ax_line[a][id];
            snprintf(name, n, "axis%u.%s", a + 1u, rig_param_table[id].key);
        }
    }
    return line;
}

/* Keys that do nothing without what they name: an error when set. */
static int unused(const rig_params_t *p, char *err, size_t errlen)
{
    static const rig_param_id_t body_only[] = {
        RIG_P_PITCH_KGM2, RIG_P_ROLL_KGM2, RIG_P_SPEC_X,    RIG_P_SPEC_Y,   RIG_P_UNSPRUNG_KG,
        RIG_P_TYRE_N_MM,  RIG_P_ACC_RES,   RIG_P_ACC_NOISE, RIG_P_ACC_SEED,
    };
    char name[96];
    for (size_t i = 0; p->v[RIG_P_BODY_KG] == 0.0 && i < sizeof body_only / sizeof body_only[0];
         ++i) {
        const unsigned line = set_at(p, body_only[i], name, sizeof name);
        if (line != 0u) {
            return rig_params_fail(err, errlen, "%s:%u: %s: there is no coupled specimen (set %s)",
                                   src_of(p), line, name, rig_param_table[RIG_P_BODY_KG].key);
        }
    }
    const unsigned wline = set_at(p, RIG_P_WARP_W, name, sizeof name);
    if (p->v[RIG_P_WARP_MM] == 0.0 && wline != 0u) {
        return rig_params_fail(err, errlen, "%s:%u: %s: there is no warp limit (set %s)", src_of(p),
                               wline, name, rig_param_table[RIG_P_WARP_MM].key);
    }
    return 0;
}

static int check_corner(const rig_params_t *p, unsigned a, int car, char *err, size_t errlen)
{
    const char *src = src_of(p);
    corner_key_t k;
    if (!p->ax_set[a][RIG_P_SPEC_X]) {
        return rig_params_fail(err, errlen,
                               "%s:%u: axis%u.%s: missing (each corner of a coupled specimen "
                               "gives its own lever arm)",
                               src, p->line[RIG_P_BODY_KG], a + 1u,
                               rig_param_table[RIG_P_SPEC_X].key);
    }
    if (p->v[RIG_P_ROLL_KGM2] == 0.0 && axv(p, a, RIG_P_SPEC_Y) != 0.0) {
        k = corner_key(p, a, RIG_P_SPEC_Y);
        return rig_params_fail(err, errlen, "%s:%u: %s: the body has no roll (%s = 0)", src, k.line,
                               k.name, rig_param_table[RIG_P_ROLL_KGM2].key);
    }
    if ((axv(p, a, RIG_P_UNSPRUNG_KG) > 0.0) != car) {
        k = corner_key(p, a, RIG_P_UNSPRUNG_KG);
        return rig_params_fail(err, errlen,
                               "%s:%u: %s: car and beam corners mixed (axis 1 is a %s corner)", src,
                               k.line, k.name, car ? "car" : "beam");
    }
    if ((axv(p, a, RIG_P_TYRE_N_MM) > 0.0) != car) {
        k = corner_key(p, a, RIG_P_TYRE_N_MM);
        return rig_params_fail(err, errlen,
                               car ? "%s:%u: %s: a car corner (%s > 0) needs its tyre"
                                   : "%s:%u: %s: a beam corner (%s = 0) has no tyre",
                               src, k.line, k.name, rig_param_table[RIG_P_UNSPRUNG_KG].key);
    }
    if (axv(p, a, RIG_P_SPEC_SPRING) == 0.0) {
        k = corner_key(p, a, RIG_P_SPEC_SPRING);
        return rig_params_fail(err, errlen, "%s:%u: %s: a coupled corner needs its spring (> 0)",
                               src, k.line, k.name);
    }
    static const rig_param_id_t dampers[] = { RIG_P_SPEC_COMP, RIG_P_SPEC_REB };
    for (size_t i = 0; i < 2u; ++i) {
        if (axv(p, a, dampers[i]) > (double)RIG_SPECIMEN_DAMPER_MAX_N_S_M) {
            k = corner_key(p, a, dampers[i]);
            return rig_params_fail(err, errlen,
                                   "%s:%u: %s: %g N*s/m, a coupled corner's is at "
                                   "most %d",
                                   src, k.line, k.name, axv(p, a, dampers[i]),
                                   RIG_SPECIMEN_DAMPER_MAX_N_S_M);
        }
    }
    if (axv(p, a, RIG_P_SPEC_KNEE) > 0.0 && axv(p, a, RIG_P_SPEC_RATIO) == 0.0) {
        k = corner_key(p, a, RIG_P_SPEC_RATIO);
        return rig_params_fail(err, errlen,
                               "%s:%u: %s: 0, a coupled corner's knee needs a ratio in (0, 1]", src,
                               k.line, k.name);
    }
    return 0;
}

int rig_params_check_coupled(const rig_params_t *p, char *err, size_t errlen)
{
    const char *src = src_of(p);
    const unsigned n = (unsigned)p->v[RIG_P_AXES];
    if (unused(p, err, errlen) != 0) {
        return -1;
    }
    if (p->v[RIG_P_WARP_MM] > 0.0 && n < 2u) {
        return rig_params_fail(err, errlen, "%s:%u: %s: a warp needs 2 or more axes (%s = %u)", src,
                               p->line[RIG_P_WARP_MM], rig_param_table[RIG_P_WARP_MM].key,
                               rig_param_table[RIG_P_AXES].key, n);
    }
    if (p->v[RIG_P_BODY_KG] == 0.0) {
        return 0;
    }
    const unsigned bline = p->line[RIG_P_BODY_KG];
    const char *body = rig_param_table[RIG_P_BODY_KG].key;
    if (n < 2u || n > (unsigned)RIG_SPECIMEN_CORNERS) {
        return rig_params_fail(
            err, errlen, "%s:%u: %s: a coupled specimen needs 2..%u axes (%s = %u)", src, bline,
            body, (unsigned)RIG_SPECIMEN_CORNERS, rig_param_table[RIG_P_AXES].key, n);
    }
    if (p->v[RIG_P_PITCH_KGM2] == 0.0) {
        return rig_params_fail(
            err, errlen, "%s:%u: %s: 0, a coupled specimen needs its pitch inertia (> 0)", src,
            p->line[RIG_P_PITCH_KGM2] != 0u ? p->line[RIG_P_PITCH_KGM2] : bline,
            rig_param_table[RIG_P_PITCH_KGM2].key);
    }
    const int car = axv(p, 0u, RIG_P_UNSPRUNG_KG) > 0.0;
    for (unsigned a = 0u; a < n; ++a) {
        if (check_corner(p, a, car, err, errlen) != 0) {
            return -1;
        }
    }
    return 0;
}

/* Axis a's coefficients at `substeps` (0: its own rule); coupled: its
 * built-in specimen off (the corner keys are the coupled specimen's). */
static int axis_coeffs(const rig_params_t *p, unsigned a, int coupled, unsigned substeps,
                       rig_coeffs_t *c, char *err, size_t errlen)
{
    static const rig_param_id_t corner[] = { RIG_P_SPEC_COMP, RIG_P_SPEC_REB, RIG_P_SPEC_KNEE,
                                             RIG_P_SPEC_RATIO, RIG_P_SPEC_SPRING };
    rig_params_t view;
    rig_params_axis_view(p, a + 1u, &view);
    for (size_t i = 0; coupled && i < sizeof corner / sizeof corner[0]; ++i) {
        view.v[corner[i]] = rig_param_table[corner[i]].def;
        view.line[corner[i]] = 0u;
    }
    if (substeps > 0u) {
        view.v[RIG_P_SUBSTEPS] = (double)substeps;
    }
    return rig_params_to_coeffs(&view, c, err, errlen);
}

static void specimen_phys(const rig_params_t *p, unsigned n, rig_specimen_phys_t *s)
{
    memset(s, 0, sizeof *s);
    s->n = n;
    s->body_kg = p->v[RIG_P_BODY_KG];
    s->pitch_kgm2 = p->v[RIG_P_PITCH_KGM2];
    s->roll_kgm2 = p->v[RIG_P_ROLL_KGM2];
    for (unsigned a = 0u; a < n; ++a) {
        s->x_m[a] = axv(p, a, RIG_P_SPEC_X);
        s->y_m[a] = axv(p, a, RIG_P_SPEC_Y);
        s->unsprung_kg[a] = axv(p, a, RIG_P_UNSPRUNG_KG);
        s->spring_n_mm[a] = axv(p, a, RIG_P_SPEC_SPRING);
        s->compression_n_s_m[a] = axv(p, a, RIG_P_SPEC_COMP);
        s->rebound_n_s_m[a] = axv(p, a, RIG_P_SPEC_REB);
        s->knee_mm_s[a] = axv(p, a, RIG_P_SPEC_KNEE);
        s->ratio[a] = axv(p, a, RIG_P_SPEC_RATIO);
        s->tyre_n_mm[a] = axv(p, a, RIG_P_TYRE_N_MM);
        s->platen_kg[a] = axv(p, a, RIG_P_MASS_KG);
    }
}

/* The coupled specimen at the axes' largest substep count (raised when the
 * specimen needs more), then the axes again at the common count. */
static int couple(const rig_params_t *p, rig_axes_coeffs_t *c, char *err, size_t errlen)
{
    const char *src = src_of(p);
    const unsigned bline = p->line[RIG_P_BODY_KG];
    const char *body = rig_param_table[RIG_P_BODY_KG].key;
    rig_specimen_phys_t s;
    specimen_phys(p, c->n, &s);
    double f0[RIG_SPECIMEN_CORNERS];
    char why[RIG_PARAMS_ERR_LEN];
    if (rig_specimen_static_loads(&s, f0, why, sizeof why) != 0) {
        return rig_params_fail(err, errlen,
                               "%s:%u: %s: the corners' lever arms (%s, %s) do not carry the body "
                               "(singular statics)",
                               src, bline, body, rig_param_table[RIG_P_SPEC_X].key,
                               rig_param_table[RIG_P_SPEC_Y].key);
    }
    unsigned own = 1u, substeps = 0u;
    for (unsigned a = 0u; a < c->n; ++a) {
        own = c->axis[a].substeps > own ? c->axis[a].substeps : own;
    }
    if (rig_specimen_to_coeffs(&s, p->v[RIG_P_RATE_HZ], own, &c->spec, &substeps, why,
                               sizeof why) != 0) {
        return rig_params_fail(err, errlen, "%s:%u: %s: %s", src, bline, body, why);
    }
    const double smax = rig_param_table[RIG_P_SUBSTEPS].max;
    if ((double)substeps > smax) {
        return rig_params_fail(err, errlen,
                               "%s:%u: %s: the coupled specimen needs %u substeps at %g Hz, "
                               "above %s's %g",
                               src, bline, body, substeps, p->v[RIG_P_RATE_HZ],
                               rig_param_table[RIG_P_SUBSTEPS].key, smax);
    }
    for (unsigned a = 0u; a < c->n; ++a) {
        if (c->axis[a].substeps != substeps &&
            axis_coeffs(p, a, 1, substeps, &c->axis[a], err, errlen) != 0) {
            return -1;
        }
    }
    return 0;
}

int rig_params_to_axes(const rig_params_t *p, rig_axes_coeffs_t *c, char *err, size_t errlen)
{
    memset(c, 0, sizeof *c);
    if (rig_params_check_coupled(p, err, errlen) != 0) {
        return -1;
    }
    const unsigned n = (unsigned)p->v[RIG_P_AXES];
    const int coupled = p->v[RIG_P_BODY_KG] > 0.0;
    c->n = (uint8_t)n;
    c->coupled = coupled ? 1u : 0u;
    for (unsigned a = 0u; a < n; ++a) {
        if (axis_coeffs(p, a, coupled, 0u, &c->axis[a], err, errlen) != 0) {
            return -1;
        }
    }
    if (coupled && couple(p, c, err, errlen) != 0) {
        return -1;
    }
    for (unsigned a = 0u; coupled && a < n; ++a) {
        rig_sensor_from_units(&c->accel[a], p->v[RIG_P_ACC_RES], p->v[RIG_P_ACC_NOISE], 16,
                              (uint32_t)p->v[RIG_P_ACC_SEED] + a);
    }
    if (p->v[RIG_P_WARP_MM] > 0.0) {
        c->warp_max_q16 = (int32_t)nearbyint(p->v[RIG_P_WARP_MM] * 65536.0);
        int any = 0;
        for (unsigned a = 0u; a < n; ++a) {
            const double w = axv(p, a, RIG_P_WARP_W);
            c->warp_w_q24[a] = (int32_t)nearbyint(w * 16777216.0);
            any |= c->warp_w_q24[a] != 0;
        }
        if (!any) {
            return rig_params_fail(err, errlen, "%s:%u: %s: every axis's %s is 0", src_of(p),
                                   p->line[RIG_P_WARP_MM], rig_param_table[RIG_P_WARP_MM].key,
                                   rig_param_table[RIG_P_WARP_W].key);
        }
    }
    if (rig_axes_check(c) != RIG_OK) {
        return rig_params_fail(err, errlen, "%s: the axes' coefficients do not fit together",
                               src_of(p));
    }
    {
        /* every axis's drive and response stream (rig_params_to_coeffs checks one's) */
        const rig_busload_cfg_t bl = { c->axis[0].rate_hz, (uint8_t)n, 0u, 0u, 0u };
        if (!rig_busload_fits(&bl, c->axis[0].bus_bitrate)) {
            return rig_params_fail(
                err, errlen,
                "%s:%u: %s: the worst-case bus load of %u axes at %lu Hz, %llu bit/s, is above "
                "%d %% of %lu bit/s (can_dbc/PROTOCOL.md, Bus load)",
                src_of(p), p->line[RIG_P_BUS_BITRATE], rig_param_table[RIG_P_BUS_BITRATE].key, n,
                (unsigned long)c->axis[0].rate_hz, (unsigned long long)rig_busload_bits_per_s(&bl),
                RIG_BUSLOAD_MAX_PERCENT, (unsigned long)c->axis[0].bus_bitrate);
        }
    }
    return 0;
}

int rig_params_to_target(const rig_params_t *p, rig_axes_coeffs_t *c, char *err, size_t errlen)
{
    rig_coeffs_t one;
    if (p->v[RIG_P_AXES] > 1.0) {
        return rig_params_to_axes(p, c, err, errlen);
    }
    if (rig_single_axis_coeffs(p, &one, err, errlen) != 0) {
        return -1;
    }
    rig_axes_coeffs_single(c, &one);
    return 0;
}
