/* rig_params.c - the plant-file parameter table, its parser and the table
 * printer (see rig_params.h). */
#include "rig_params.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#define RIG_PARAM_ROW(id, key, unit, def, min, max, flags, help) \
    { key, unit, (double)(def), (double)(min), (double)(max), flags, help },
const rig_param_def_t rig_param_table[RIG_P_COUNT] = { RIG_PARAM_LIST(RIG_PARAM_ROW) };
#undef RIG_PARAM_ROW

int rig_params_fail(char *err, size_t n, const char *fmt, ...)
{
    if (err != NULL && n > 0u) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, n, fmt, ap);
        va_end(ap);
    }
    return -1;
}

void rig_params_defaults(rig_params_t *p)
{
    for (unsigned i = 0; i < (unsigned)RIG_P_COUNT; ++i) {
        p->v[i] = rig_param_table[i].def;
        p->line[i] = 0u;
    }
    p->source = "defaults";
    memset(p->ax, 0, sizeof p->ax);
    memset(p->ax_line, 0, sizeof p->ax_line);
    memset(p->ax_set, 0, sizeof p->ax_set);
    memset(p->from_axis, 0, sizeof p->from_axis);
}

const char *rig_params_key(const rig_params_t *p, rig_param_id_t id)
{
    static char names[RIG_MAX_AXES][RIG_P_COUNT][64]; /* filled on first use */
    const unsigned a = p->from_axis[id];
    if (a == 0u || a > (unsigned)RIG_MAX_AXES) {
        return rig_param_table[id].key;
    }
    char *s = names[a - 1u][id];
    if (s[0] == '\0') {
        (void)snprintf(s, sizeof names[0][0], "axis%u.%s", a, rig_param_table[id].key);
    }
    return s;
}

int rig_params_find(const char *key)
{
    for (int i = 0; i < (int)RIG_P_COUNT; ++i) {
        if (strcmp(rig_param_table[i].key, key) == 0) {
            return i;
        }
    }
    return -1;
}

/* rig_params_check with the key named as written (`axis2.controller.kp`). */
static int check_as(rig_param_id_t id, const char *key, double value, char *err, size_t errlen)
{
    const rig_param_def_t *d = &rig_param_table[id];
    if (!isfinite(value)) {
        return rig_params_fail(err, errlen, "%s: not a finite number", key);
    }
    if ((d->flags & RIG_PF_INT) != 0u && value != floor(value)) {
        return rig_params_fail(err, errlen, "%s: %g is not an integer", key, value);
    }
    if ((d->flags & RIG_PF_ZERO_OFF) != 0u && value == 0.0) {
        return 0;
    }
    if (value < d->min || value > d->max) {
        return rig_params_fail(err, errlen, "%s: %g out of range [%g, %g]%s", key, value, d->min,
                               d->max, (d->flags & RIG_PF_ZERO_OFF) != 0u ? " (or 0)" : "");
    }
    return 0;
}

int rig_params_check(rig_param_id_t id, double value, char *err, size_t errlen)
{
    return check_as(id, rig_param_table[id].key, value, err, errlen);
}

static char *trim(char *s)
{
    while (isspace((unsigned char)*s)) {
        ++s;
    }
    char *e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1])) {
        *--e = '\0';
    }
    return s;
}

/* The axis number of an `axisN.<key>` key and the <key> after it, or NULL
 * when `key` has no such prefix. A number with a leading zero or above
 * RIG_MAX_AXES gives 0 (no such axis). */
static const char *axis_prefix(const char *key, unsigned *axis)
{
    if (strncmp(key, "axis", 4u) != 0 || !isdigit((unsigned char)key[4])) {
        return NULL;
    }
    const char *s = key + 4;
    unsigned n = 0u;
    for (; isdigit((unsigned char)*s); ++s) {
        if (n <= (unsigned)RIG_MAX_AXES) {
            n = 10u * n + (unsigned)(*s - '0');
        }
    }
    if (*s != '.') {
        return NULL;
    }
    *axis = (key[4] == '0' || n > (unsigned)RIG_MAX_AXES) ? 0u : n;
    return s + 1;
}

/* The number of `key` (named as written) at `lineno`, checked as the table
 * says: 0, or -1 with the message. */
static int parse_value(const char *src, unsigned lineno, rig_param_id_t id, const char *key,
                       const char *val, double *out, char *err, size_t errlen)
{
    char *end = NULL;
    errno = 0;
    double v = strtod(val, &end);
    if (*val == '\0' || end == val || *trim(end) != '\0' || errno == ERANGE) {
        return rig_params_fail(err, errlen, "%s:%u: %s: bad number `%s`", src, lineno, key, val);
    }
    char why[RIG_PARAMS_ERR_LEN];
    if (check_as(id, key, v, why, sizeof why) != 0) {
        return rig_params_fail(err, errlen, "%s:%u: %s", src, lineno, why);
    }
    *out = v;
    return 0;
}

/* The first line (in the file) of an axisN key of no such axis: N = 0, a
 * leading zero, or N above `axes` (RIG_MAX_AXES included). */
typedef struct bad_axis {
    unsigned line; /* 0: none */
    char key[512];
} bad_axis_t;

static void note_bad_axis(bad_axis_t *b, unsigned line, const char *key)
{
    if (b->line == 0u || line < b->line) {
        b->line = line;
        snprintf(b->key, sizeof b->key, "%s", key);
    }
}

/* After the whole text: every override's axis against `axes`. */
static int check_axes(const rig_params_t *p, const char *src, bad_axis_t *bad, char *err,
                      size_t errlen)
{
    const unsigned axes = (unsigned)p->v[RIG_P_AXES];
    for (unsigned a = axes; a < (unsigned)RIG_MAX_AXES; ++a) {
        for (unsigned i = 0; i < (unsigned)RIG_P_COUNT; ++i) {
            if (p->ax_set[a][i]) {
                char key[sizeof bad->key];
                snprintf(key, sizeof key, "axis%u.%s", a + 1u, rig_param_table[i].key);
                note_bad_axis(bad, p->ax_line[a][i], key);
            }
        }
    }
    if (bad->line != 0u) {
        return rig_params_fail(err, errlen, "%s:%u: %s: the plant has %u %s", src, bad->line,
                               bad->key, axes, axes == 1u ? "axis" : "axes");
    }
    return 0;
}

int rig_params_parse(rig_params_t *p, const char *text, char *err, size_t errlen)
{
    unsigned lineno = 0;
    const char *src = (p->source != NULL) ? p->source : "plant";
    char seen[RIG_P_COUNT];
    char seen_ax[RIG_MAX_AXES][RIG_P_COUNT];
    bad_axis_t bad = { 0u, "" };
    memset(seen, 0, sizeof seen);
    memset(seen_ax, 0, sizeof seen_ax);
    while (*text != '\0') {
        char buf[512];
        const char *nl = strchr(text, '\n');
        size_t len = (nl != NULL) ? (size_t)(nl - text) : strlen(text);
        ++lineno;
        if (len >= sizeof buf) {
            return rig_params_fail(err, errlen, "%s:%u: line too long", src, lineno);
        }
        memcpy(buf, text, len);
        buf[len] = '\0';
        text += len + ((nl != NULL) ? 1u : 0u);
        char *hash = strchr(buf, '#');
        if (hash != NULL) {
            *hash = '\0';
        }
        char *line = trim(buf);
        if (*line == '\0') {
            continue;
        }
        char *eq = strchr(line, '=');
        if (eq == NULL) {
            return rig_params_fail(err, errlen, "%s:%u: expected `key = value`, got `%s`", src,
                                   lineno, line);
        }
        *eq = '\0';
        char *key = trim(line);
        char *val = trim(eq + 1);
        unsigned axis = 0u;
        const char *base = axis_prefix(key, &axis);
        int id = rig_params_find(base != NULL ? base : key);
        if (id < 0) {
            return rig_params_fail(err, errlen, "%s:%u: %s: unknown key", src, lineno, key);
        }
        if (base != NULL && (rig_param_table[id].flags & RIG_PF_AXIS) == 0u) {
            return rig_params_fail(err, errlen, "%s:%u: %s: not a per-axis key", src, lineno, key);
        }
        char *first = (base == NULL) ? &seen[id] : (axis > 0u) ? &seen_ax[axis - 1u][id] : NULL;
        if (first != NULL && *first) {
            return rig_params_fail(err, errlen, "%s:%u: %s: repeated (first set on line %u)", src,
                                   lineno, key,
                                   base == NULL ? p->line[id] : p->ax_line[axis - 1u][id]);
        }
        double v = 0.0;
        if (parse_value(src, lineno, (rig_param_id_t)id, key, val, &v, err, errlen) != 0) {
            return -1;
        }
        if (base == NULL) {
            p->v[id] = v;
            p->line[id] = lineno;
        } else if (axis == 0u) {
            note_bad_axis(&bad, lineno, key);
            continue;
        } else {
            p->ax[axis - 1u][id] = v;
            p->ax_line[axis - 1u][id] = lineno;
            p->ax_set[axis - 1u][id] = 1u;
        }
        *first = 1;
    }
    return check_axes(p, src, &bad, err, errlen);
}

void rig_params_axis_view(const rig_params_t *p, unsigned axis, rig_params_t *out)
{
    RIG_ASSERT(axis >= 1u && axis <= (unsigned)RIG_MAX_AXES);
    if (out != p) {
        memcpy(out, p, sizeof *out);
    }
    for (unsigned i = 0; i < (unsigned)RIG_P_COUNT; ++i) {
        out->from_axis[i] = 0u;
        if (out->ax_set[axis - 1u][i]) {
            out->v[i] = out->ax[axis - 1u][i];
            out->line[i] = out->ax_line[axis - 1u][i];
            out->from_axis[i] = (unsigned char)axis;
        }
    }
    memset(out->ax, 0, sizeof out->ax);
    memset(out->ax_line, 0, sizeof out->ax_line);
    memset(out->ax_set, 0, sizeof out->ax_set);
}

int rig_params_load(rig_params_t *p, const char *path, char *err, size_t errlen)
{
    rig_params_defaults(p);
    p->source = path;
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        return rig_params_fail(err, errlen, "%s: cannot open: %s", path, strerror(errno));
    }
    static char text[1 << 16];
    size_t n = fread(text, 1, sizeof text - 1u, f);
    int too_big = !feof(f);
    fclose(f);
    if (too_big) {
        return rig_params_fail(err, errlen, "%s: larger than %u bytes", path,
                               (unsigned)(sizeof text - 1u));
    }
    text[n] = '\0';
    if (memchr(text, '\0', n) != NULL) {
        return rig_params_fail(err, errlen, "%s: contains a NUL byte", path);
    }
    return rig_params_parse(p, text, err, errlen);
}

/* ------------------------------------------------------------ printing --- */

static void print_num(FILE *f, double x)
{
    fprintf(f, "%.10g", x);
}

void rig_params_print_table(FILE *f)
{
    fprintf(f, "| key | unit | default | min | max | per axis | meaning |\n"
               "|---|---|---|---|---|---|---|\n");
    for (unsigned i = 0; i < (unsigned)RIG_P_COUNT; ++i) {
        const rig_param_def_t *d = &rig_param_table[i];
        fprintf(f, "| `%s` | %s | ", d->key, d->unit);
        print_num(f, d->def);
        fprintf(f, " | ");
        if ((d->flags & RIG_PF_ZERO_OFF) != 0u) {
            fprintf(f, "0 or ");
        }
        print_num(f, d->min);
        fprintf(f, " | ");
        print_num(f, d->max);
        fprintf(f, " | %s | %s |\n", (d->flags & RIG_PF_AXIS) != 0u ? "yes" : "", d->help);
    }
}
