/* rig_drive_csv.h - rigsim's reader of a drive file (host side, floats allowed).
 *
 * The format, the same that ilcrig's reader takes (host/src/ilcrig/io.py;
 * tests/data/inputs is the shared corpus both are held to):
 *   - a header `time_s,<name>_<unit>`, the unit a length: mm, cm, m, um, µm or
 *     in, matched without regard to ASCII case; samples in another length
 *     unit are converted to mm (and the conversion is reported in `note`);
 *   - then one row `time_s,value` per tick at the plant's rate: times on the
 *     grid t0 + i/rate within 1/4 sample, at least two samples;
 *   - decimal numbers only (sign, digits, point, exponent: no hex, inf, nan);
 *   - fields may carry spaces around them and standard CSV double quotes;
 *     CRLF line ends, a UTF-8 byte-order mark, a last line without a line end
 *     and blank lines after the last sample are accepted; a blank line
 *     between samples, a NUL byte, a header that is not UTF-8, an empty or
 *     extra field are refused;
 *   - every sample within the stroke limit, and every step between two
 *     samples within the velocity limit (the rule rigtarget applies).
 */
#ifndef RIG_DRIVE_CSV_H
#define RIG_DRIVE_CSV_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "rig_config.h" /* RIG_MAX_AXES */

#define RIG_DRIVE_CSV_MSG_LEN 256u

/* A drive read into memory: n samples, Q16.16 mm, starting at t0_s. */
typedef struct {
    int32_t *x;
    size_t n;
    size_t cap;
    double t0_s;
} rig_drive_t;

/* Most drive columns of a file: one per axis. */
#define RIG_DRIVE_CSV_COLUMNS_MAX RIG_MAX_AXES

/* The limits a multi-column drive is held to (the target's rules): per
 * column the software half stroke and largest step (rig_limits_t), and the
 * warp limit between the axes (rig_warp.h: weights Q8.24, max mm Q16.16, 0 =
 * off; only for n > 1). */
typedef struct {
    unsigned n; /* drive columns, 1..RIG_DRIVE_CSV_COLUMNS_MAX */
    int32_t half_stroke_mm_q16[RIG_DRIVE_CSV_COLUMNS_MAX];
    int32_t step_max_mm_q16[RIG_DRIVE_CSV_COLUMNS_MAX];
    int32_t warp_w_q24[RIG_DRIVE_CSV_COLUMNS_MAX];
    int32_t warp_max_mm_q16;
} rig_drive_csv_limits_t;

/* Reads the whole drive from `in` (named `src` in messages). rate_hz: the
 * plant's rate; half_stroke_mm_q16 and step_max_mm_q16: the software limits
 * (rig_limits_t). Returns 0 with `d` filled (free d->x) and `note` set to a
 * one-line remark ("" when none), or -1 with a one-line message in `err`
 * naming the line and sample, and `d` freed. */
int rig_drive_csv_read(FILE *in, const char *src, double rate_hz, int32_t half_stroke_mm_q16,
                       int32_t step_max_mm_q16, rig_drive_t *d, char *note, size_t note_len,
                       char *err, size_t err_len);

/* The same for a drive of lim->n columns, `time_s,<name>_<unit>,...`, one
 * per axis in axis order, each with its own length unit; column a goes to
 * d[a] (d has lim->n entries, no more are touched; on error all are
 * freed).
 * Every sample within its axis's stroke, every step within its velocity
 * limit, and every row within the warp limit. With n = 1 it is
 * rig_drive_csv_read, messages included. */
int rig_drive_csv_read_n(FILE *in, const char *src, double rate_hz,
                         const rig_drive_csv_limits_t *lim, rig_drive_t d[], char *note,
                         size_t note_len, char *err, size_t err_len);

#endif /* RIG_DRIVE_CSV_H */
