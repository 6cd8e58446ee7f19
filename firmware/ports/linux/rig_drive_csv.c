/* rig_drive_csv.c - rigsim's reader of a drive file; the format is in the header. */
#include "rig_drive_csv.h"

#include "rig_warp.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

#define FIELDS_MAX (RIG_DRIVE_CSV_COLUMNS_MAX + 2u) /* time, the columns, one extra is reported */

typedef struct {
    const char *s[FIELDS_MAX];
    size_t n;
} fields_t;

static void msg(char *buf, size_t len, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    (void)vsnprintf(buf, len, fmt, ap);
    va_end(ap);
}

static int push(rig_drive_t *d, int32_t v)
{
    if (d->n == d->cap) {
        size_t cap = d->cap != 0u ? 2u * d->cap : 4096u;
        int32_t *x = realloc(d->x, cap * sizeof *x);
        if (x == NULL) {
            return -1;
        }
        d->x = x;
        d->cap = cap;
    }
    d->x[d->n++] = v;
    return 0;
}

static int is_space(char c)
{
    return c == ' ' || c == '\t';
}

static int lower(int c)
{
    return (c >= 'A' && c <= 'Z') ? c - 'A' + 'a' : c;
}

/* ASCII case-insensitive equality (bytes >= 0x80 compared as they are). */
static int same_unit(const char *a, const char *b)
{
    while (*a != '\0' && *b != '\0' && lower((unsigned char)*a) == lower((unsigned char)*b)) {
        ++a;
        ++b;
    }
    return *a == '\0' && *b == '\0';
}

/* Splits `line` (no line end) into fields in place: commas outside double
 * quotes separate, spaces around a field and its quotes are dropped, "" in a
 * quoted field is one quote. Returns 0, or -1 on an unclosed quote or text
 * after a closing quote. */
static int split(char *line, fields_t *f)
{
    char *r = line;
    f->n = 0u;
    for (;;) {
        char *w;
        char *start;
        while (is_space(*r)) {
            ++r;
        }
        start = w = r;
        if (*r == '"') {
            ++r;
            for (;;) {
                if (*r == '\0') {
                    return -1;
                }
                if (*r == '"') {
                    if (r[1] != '"') {
                        break;
                    }
                    ++r;
                }
                *w++ = *r++;
            }
            ++r; /* the closing quote */
            while (is_space(*r)) {
                ++r;
            }
            if (*r != ',' && *r != '\0') {
                return -1;
            }
        } else {
            while (*r != ',' && *r != '\0') {
                *w++ = *r++;
            }
            while (w > start && is_space(w[-1])) {
                --w;
            }
        }
        {
            const char sep = *r;
            *w = '\0';
            if (f->n < FIELDS_MAX) {
                f->s[f->n] = start;
            }
            ++f->n;
            if (sep == '\0') {
                return 0;
            }
            ++r;
        }
    }
}

/* A decimal number: [+-] digits [. digits] [(e|E) [+-] digits], with at least
 * one digit before or after the point. strtod alone would also take hex,
 * inf and nan. */
static int is_decimal(const char *s)
{
    size_t digits = 0u;
    if (*s == '+' || *s == '-') {
        ++s;
    }
    while (*s >= '0' && *s <= '9') {
        ++s;
        ++digits;
    }
    if (*s == '.') {
        ++s;
        while (*s >= '0' && *s <= '9') {
            ++s;
            ++digits;
        }
    }
    if (digits == 0u) {
        return 0;
    }
    if (*s == 'e' || *s == 'E') {
        ++s;
        if (*s == '+' || *s == '-') {
            ++s;
        }
        if (!(*s >= '0' && *s <= '9')) {
            return 0;
        }
        while (*s >= '0' && *s <= '9') {
            ++s;
        }
    }
    return *s == '\0';
}

static int utf8_valid(const unsigned char *s, size_t n)
{
    size_t i = 0u;
    while (i < n) {
        size_t k;
        size_t more;
        if (s[i] < 0x80u) {
            ++i;
            continue;
        }
        if (s[i] >= 0xC2u && s[i] <= 0xDFu) {
            more = 1u;
        } else if (s[i] >= 0xE0u && s[i] <= 0xEFu) {
            more = 2u;
        } else if (s[i] >= 0xF0u && s[i] <= 0xF4u) {
            more = 3u;
        } else {
            return 0;
        }
        if (i + more >= n) {
            return 0;
        }
        for (k = 1u; k <= more; ++k) {
            if ((s[i + k] & 0xC0u) != 0x80u) {
                return 0;
            }
        }
        i += more + 1u;
    }
    return 1;
}

/* The mm per unit of a length unit, or 0 if `unit` is none. */
static double mm_per(const char *unit)
{
    static const struct {
        const char *name;
        double mm;
    } units[] = { { "mm", 1.0 },  { "cm", 10.0 },        { "m", 1000.0 },
                  { "um", 1e-3 }, { "\xc2\xb5m", 1e-3 }, { "in", 25.4 } };
    size_t i;
    for (i = 0u; i < sizeof units / sizeof units[0]; ++i) {
        if (same_unit(unit, units[i].name)) {
            return units[i].mm;
        }
    }
    return 0.0;
}

/* Reads one line with getline; strips LF and CR. Returns its length, or -1
 * at the end. *nul is set when the line holds a NUL byte. */
static ssize_t read_line(FILE *in, char **buf, size_t *cap, int *nul)
{
    ssize_t n = getline(buf, cap, in);
    if (n < 0) {
        return -1;
    }
    *nul = strlen(*buf) != (size_t)n;
    while (n > 0 && ((*buf)[n - 1] == '\n' || (*buf)[n - 1] == '\r')) {
        (*buf)[--n] = '\0';
    }
    return n;
}

static int blank(const char *s)
{
    while (is_space(*s)) {
        ++s;
    }
    return *s == '\0';
}

/* The mm per unit of the header's column `name` (`<name>_<unit>`), or 0 with
 * the message in err. */
static double column_scale(const char *src, const char *name, char *err, size_t err_len)
{
    const char *us = strrchr(name, '_');
    double scale;
    if (us == NULL || us == name || us[1] == '\0') {
        msg(err, err_len, "%s: line 1: column `%.40s` has no unit: expected `<name>_mm`", src,
            name);
        return 0.0;
    }
    scale = mm_per(us + 1);
    if (scale == 0.0) {
        msg(err, err_len,
            "%s: line 1: column `%.40s`: `%.16s` is not a length unit (mm, cm, m, um, in)", src,
            name, us + 1);
    }
    return scale;
}

int rig_drive_csv_read(FILE *in, const char *src, double rate_hz, int32_t half_stroke_mm_q16,
                       int32_t step_max_mm_q16, rig_drive_t *d, char *note, size_t note_len,
                       char *err, size_t err_len)
{
    const rig_drive_csv_limits_t lim = {
        1u, { half_stroke_mm_q16 }, { step_max_mm_q16 }, { 0 }, 0
    };
    return rig_drive_csv_read_n(in, src, rate_hz, &lim, d, note, note_len, err, err_len);
}

int rig_drive_csv_read_n(FILE *in, const char *src, double rate_hz,
                         const rig_drive_csv_limits_t *lim, rig_drive_t d[], char *note,
                         size_t note_len, char *err, size_t err_len)
{
    char *line = NULL;
    size_t cap = 0u;
    unsigned long lineno = 1u;
    unsigned long blank_at = 0u;
    int nul = 0;
    ssize_t n;
    fields_t f;
    double scale[RIG_DRIVE_CSV_COLUMNS_MAX];
    char names[RIG_DRIVE_CSV_COLUMNS_MAX][48];
    char *h;
    const unsigned cols = lim->n;
    size_t samples = 0u;
    unsigned a;
    int rc = -1;

    note[0] = '\0';
    if (cols < 1u || cols > RIG_DRIVE_CSV_COLUMNS_MAX) {
        msg(err, err_len, "%s: %u drive columns asked for, 1..%u supported", src, cols,
            RIG_DRIVE_CSV_COLUMNS_MAX);
        return -1; /* d is not touched: it may have fewer entries */
    }
    for (a = 0u; a < cols; ++a) {
        d[a].x = NULL;
        d[a].n = d[a].cap = 0u;
        d[a].t0_s = 0.0;
    }
    n = read_line(in, &line, &cap, &nul);
    if (n < 0) {
        msg(err, err_len, "%s: empty drive, expected a header `time_s,<name>_mm`", src);
        goto out;
    }
    h = line;
    if ((unsigned char)h[0] == 0xEFu && (unsigned char)h[1] == 0xBBu &&
        (unsigned char)h[2] == 0xBFu) {
        h += 3; /* a UTF-8 byte-order mark */
    }
    if (nul) {
        msg(err, err_len, "%s: line 1: a NUL byte in the header", src);
        goto out;
    }
    if (!utf8_valid((const unsigned char *)h, strlen(h))) {
        msg(err, err_len, "%s: line 1: the header is not UTF-8 text", src);
        goto out;
    }
    if (split(h, &f) != 0 || f.n != cols + 1u || strcmp(f.s[0], "time_s") != 0) {
        if (cols == 1u) {
            msg(err, err_len,
                "%s: line 1: header must be `time_s,<name>_<unit>` (one drive column)", src);
        } else {
            msg(err, err_len,
                "%s: line 1: header must be `time_s,<name>_<unit>,...` with %u drive columns "
                "(one per axis), got %lu",
                src, cols, (unsigned long)(f.n > 0u ? f.n - 1u : 0u));
        }
        goto out;
    }
    for (a = 0u; a < cols; ++a) {
        const char *name = f.s[a + 1u];
        if (name[0] == '\0') {
            msg(err, err_len, "%s: line 1: header must be `time_s,<name>_<unit>`%s", src,
                cols == 1u ? " (one drive column)" : ": an empty column name");
            goto out;
        }
        scale[a] = column_scale(src, name, err, err_len);
        if (scale[a] == 0.0) {
            goto out;
        }
        msg(names[a], sizeof names[a], "%.40s", name);
        if (scale[a] != 1.0 && note[0] == '\0') {
            msg(note, note_len, "converted %.40s to mm (x %g)", name, scale[a]);
        }
    }

    while ((n = read_line(in, &line, &cap, &nul)) >= 0) {
        double t;
        double x[RIG_DRIVE_CSV_COLUMNS_MAX];
        int32_t q[RIG_DRIVE_CSV_COLUMNS_MAX];
        char *end;
        ++lineno;
        if (nul) {
            msg(err, err_len, "%s: line %lu: a NUL byte", src, lineno);
            goto out;
        }
        if (blank(line)) {
            if (blank_at == 0u) {
                blank_at = lineno;
            }
            continue;
        }
        if (blank_at != 0u) {
            msg(err, err_len, "%s: line %lu: a blank line between samples", src, blank_at);
            goto out;
        }
        if (split(line, &f) != 0) {
            msg(err, err_len, "%s: line %lu: unbalanced quotes", src, lineno);
            goto out;
        }
        if (f.n != cols + 1u) {
            if (cols == 1u) {
                msg(err, err_len, "%s: line %lu: %lu fields, expected 2 (time_s,value)", src,
                    lineno, (unsigned long)f.n);
            } else {
                msg(err, err_len, "%s: line %lu: %lu fields, expected %u (time_s and %u drives)",
                    src, lineno, (unsigned long)f.n, cols + 1u, cols);
            }
            goto out;
        }
        for (a = 0u; a <= cols; ++a) {
            if (!is_decimal(f.s[a])) {
                if (cols == 1u) {
                    msg(err, err_len,
                        "%s: line %lu: sample %lu: `%.24s,%.24s` is not two decimal numbers", src,
                        lineno, (unsigned long)samples, f.s[0], f.s[1]);
                } else {
                    msg(err, err_len,
                        "%s: line %lu: sample %lu: %s `%.24s` is not a decimal number", src, lineno,
                        (unsigned long)samples, a == 0u ? "time_s" : names[a - 1u], f.s[a]);
                }
                goto out;
            }
        }
        errno = 0;
        t = strtod(f.s[0], &end);
        for (a = 0u; a < cols; ++a) {
            x[a] = strtod(f.s[a + 1u], &end) * scale[a];
        }
        for (a = 0u; a < cols; ++a) {
            if (errno == ERANGE || !isfinite(t) || !isfinite(x[a])) {
                msg(err, err_len, "%s: line %lu: sample %lu: number out of range", src, lineno,
                    (unsigned long)samples);
                goto out;
            }
        }
        if (samples == 0u) {
            for (a = 0u; a < cols; ++a) {
                d[a].t0_s = t;
            }
        }
        if (fabs(t - d[0].t0_s - (double)samples / rate_hz) > 0.25 / rate_hz) {
            msg(err, err_len, "%s: line %lu: sample %lu: time_s %.9g is not on the %g Hz grid", src,
                lineno, (unsigned long)samples, t, rate_hz);
            goto out;
        }
        for (a = 0u; a < cols; ++a) {
            const double half_mm = (double)lim->half_stroke_mm_q16[a] / 65536.0;
            if (fabs(x[a]) > half_mm) {
                if (cols == 1u) {
                    msg(err, err_len,
                        "%s: line %lu: sample %lu: %.6g mm beyond the stroke limit +-%g mm", src,
                        lineno, (unsigned long)samples, x[a], half_mm);
                } else {
                    msg(err, err_len,
                        "%s: line %lu: sample %lu: %s: %.6g mm beyond the stroke limit +-%g mm",
                        src, lineno, (unsigned long)samples, names[a], x[a], half_mm);
                }
                goto out;
            }
            q[a] = (int32_t)lrint(x[a] * 65536.0);
            if (push(&d[a], q[a]) != 0) {
                msg(err, err_len, "%s: out of memory at sample %lu", src, (unsigned long)samples);
                goto out;
            }
        }
        ++samples;
        for (a = 0u; a < cols && samples >= 2u; ++a) {
            const int64_t step = (int64_t)d[a].x[samples - 1u] - d[a].x[samples - 2u];
            const int32_t step_max = lim->step_max_mm_q16[a];
            if (step > step_max || step < -(int64_t)step_max) {
                msg(err, err_len,
                    "%s: line %lu: sample %lu: %s%sa step of %.6g mm in one tick (%.6g mm/s) is "
                    "over the velocity limit %g mm/s",
                    src, lineno, (unsigned long)(samples - 1u), cols == 1u ? "" : names[a],
                    cols == 1u ? "" : ": ", (double)step / 65536.0,
                    (double)step / 65536.0 * rate_hz, (double)step_max / 65536.0 * rate_hz);
                goto out;
            }
        }
        if (cols > 1u && lim->warp_max_mm_q16 > 0) {
            const int64_t w = rig_warp_q16(lim->warp_w_q24, q, cols);
            if (w > lim->warp_max_mm_q16 || w < -(int64_t)lim->warp_max_mm_q16) {
                msg(err, err_len,
                    "%s: line %lu: sample %lu: a warp of %.6g mm between the axes is beyond the "
                    "limit +-%g mm (limits.warp_mm)",
                    src, lineno, (unsigned long)(samples - 1u), (double)w / 65536.0,
                    (double)lim->warp_max_mm_q16 / 65536.0);
                goto out;
            }
        }
    }
    if (ferror(in)) {
        msg(err, err_len, "%s: read error", src);
        goto out;
    }
    if (samples < 2u) {
        msg(err, err_len, "%s: %lu sample%s: a drive needs at least two (they give its rate)", src,
            (unsigned long)samples, samples == 1u ? "" : "s");
        goto out;
    }
    rc = 0;
out:
    free(line);
    if (rc != 0) {
        for (a = 0u; a < cols; ++a) {
            free(d[a].x);
            d[a].x = NULL;
            d[a].n = d[a].cap = 0u;
        }
    }
    return rc;
}
