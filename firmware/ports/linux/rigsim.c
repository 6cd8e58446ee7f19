/* rigsim - the firmware core without a bus: an off-line simulator of the rig.
 *
 *   rigsim [--plant FILE] [--rate HZ] [--valve] [--force] < drive.csv > response.csv
 *   rigsim [--plant FILE] [--rate HZ] --capacity < drive.csv
 *   rigsim [--plant FILE] [--rate HZ] --dump-coefficients [--name NAME]
 *   rigsim --list-params
 *   rigsim --help
 *
 * --plant: the plant file (without it, every key takes its default; with one
 * axis, axis1.<key> applies, rig_single_axis.h);
 * --rate: overrides rate_hz. drive.csv: header `time_s,<name>_mm`, then one
 * row per tick at rate_hz (times on the grid t0 + i/rate; the full format is
 * in rig_drive_csv.h, the same as ilcrig's reader). response.csv:
 * `time_s,displacement_mm` (with --valve also `valve_cmd`, the valve command,
 * +-1 = full; with --force also `force_N`, the load cell's reading, which
 * needs load_cell.capacity_kn > 0), the LVDT reading of each tick, exactly the
 * Q16.16 samples of the core (printed with 8 decimals, which round-trip to the
 * same Q16.16 value; the force's Q24.8 likewise). Same core, same coefficient
 * conversion as rigtarget.
 * A plant with `axes` = N > 1 (rig_axes_coeffs.h) takes N drive columns, one
 * per axis in axis order (`time_s,<name>_<unit>,...`, each within its axis's
 * stroke and velocity limits and every row within limits.warp_mm), and writes
 * `time_s,axis1_mm,...,axisN_mm`, then with a coupled specimen the remote
 * accelerometers `accel1_m/s2,...,accelN_m/s2` (each corner's, m/s^2), then
 * with --valve `valve1_cmd,...`; --force, --capacity and --dump-coefficients
 * are single-axis (the board is single-axis).
 * --capacity plays the drive and prints the capacity check of the hydraulic
 * actuator instead (ports/common/rig_capacity.h): peak load pressure against
 * supply, peak spool against its limit, where they occur, and what the drive
 * asks of the rig as a motion.
 * --dump-coefficients prints the coefficients as the C header of the board
 * build (`static const rig_coeffs_t NAME`, default rig_coeffs);
 * --list-params prints the plant-parameter table (README format).
 *
 * Bad input (option, plant file or CSV) -> one line on stderr naming the
 * option, line or sample, exit 2, and nothing on stdout. --help: exit 0.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rig_axes_coeffs.h"
#include "rig_capacity.h"
#include "rig_cli.h"
#include "rig_coeffs.h"
#include "rig_drive_csv.h"
#include "rig_single_axis.h"

static void usage(void)
{
    printf("usage: rigsim [--plant FILE] [--rate HZ] [--valve] [--force] < drive.csv > "
           "response.csv\n"
           "       rigsim [--plant FILE] [--rate HZ] --capacity < drive.csv\n"
           "       rigsim [--plant FILE] [--rate HZ] --dump-coefficients [--name NAME]\n"
           "       rigsim --list-params\n"
           "       rigsim --help\n"
           "\n"
           "drive.csv: a header time_s,<name>_mm (or another length: cm, m, um, in,\n"
           "converted to mm), then one row time_s,value per tick at the plant's\n"
           "rate_hz (times t0 + i/rate_hz within 1/4 sample), at least two rows;\n"
           "decimal numbers, within the stroke and velocity limits.\n"
           "response.csv: time_s,displacement_mm (with --valve also valve_cmd).\n");
}

static int die(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "rigsim: ");
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return 2;
}

/* The play of an N-axis plant (axes > 1): read the whole drive, then one row
 * per tick of rig_axes_step. */
static int play_axes(const rig_params_t *params, int valve_col)
{
    static rig_axes_coeffs_t ac;
    static rig_axes_t m;
    char err[RIG_PARAMS_ERR_LEN];
    if (rig_params_to_axes(params, &ac, err, sizeof err) != 0) {
        return die("%s", err);
    }
    rig_drive_csv_limits_t lim;
    memset(&lim, 0, sizeof lim);
    lim.n = ac.n;
    for (unsigned a = 0u; a < ac.n; ++a) {
        lim.half_stroke_mm_q16[a] = ac.axis[a].limits.half_stroke_mm_q16;
        lim.step_max_mm_q16[a] = ac.axis[a].limits.step_max_mm_q16;
        lim.warp_w_q24[a] = ac.warp_w_q24[a];
    }
    lim.warp_max_mm_q16 = ac.warp_max_q16;
    const double r = (double)ac.axis[0].rate_hz;
    rig_drive_t d[RIG_DRIVE_CSV_COLUMNS_MAX];
    char note[RIG_DRIVE_CSV_MSG_LEN];
    char why[RIG_DRIVE_CSV_MSG_LEN];
    if (rig_drive_csv_read_n(stdin, "stdin", r, &lim, d, note, sizeof note, why, sizeof why) != 0) {
        return die("%s", why);
    }
    if (note[0] != '\0') {
        fprintf(stderr, "rigsim: %s\n", note);
    }
    rig_axes_init(&m, &ac);
    printf("time_s");
    for (unsigned a = 0u; a < ac.n; ++a) {
        printf(",axis%u_mm", a + 1u);
    }
    for (unsigned a = 0u; ac.coupled && a < ac.n; ++a) {
        printf(",accel%u_m/s2", a + 1u);
    }
    for (unsigned a = 0u; valve_col && a < ac.n; ++a) {
        printf(",valve%u_cmd", a + 1u);
    }
    putchar('\n');
    for (size_t i = 0; i < d[0].n; ++i) {
        int32_t ref[RIG_MAX_AXES];
        rig_axes_out_t out;
        for (unsigned a = 0u; a < ac.n; ++a) {
            ref[a] = d[a].x[i];
        }
        rig_axes_step(&m, (uint32_t)i, ref, &out);
        printf("%.9f", d[0].t0_s + (double)i / r);
        for (unsigned a = 0u; a < ac.n; ++a) {
            printf(",%.8f", (double)out.axis[a].pos_mm_q16 / 65536.0);
        }
        for (unsigned a = 0u; ac.coupled && a < ac.n; ++a) {
            printf(",%.8f", (double)out.accel_q16[a] / 65536.0);
        }
        for (unsigned a = 0u; valve_col && a < ac.n; ++a) {
            printf(",%.10f", (double)out.axis[a].valve_cmd_q30 / 1073741824.0);
        }
        putchar('\n');
    }
    for (unsigned a = 0u; a < ac.n; ++a) {
        free(d[a].x);
    }
    return fflush(stdout) == 0 ? 0 : 1;
}

int main(int argc, char **argv)
{
    const char *plant = NULL, *name = "rig_coeffs";
    long rate = 0;
    int dump = 0, list = 0, valve_col = 0, force_col = 0, capacity = 0, opt;
    const char *arg;
    enum {
        OPT_PLANT = RIG_CLI_LONG_ONLY,
        OPT_RATE,
        OPT_NAME,
        OPT_DUMP,
        OPT_LIST,
        OPT_VALVE,
        OPT_FORCE,
        OPT_CAPACITY
    };
    static const struct option longopts[] = { { "plant", required_argument, NULL, OPT_PLANT },
                                              { "rate", required_argument, NULL, OPT_RATE },
                                              { "name", required_argument, NULL, OPT_NAME },
                                              { "dump-coefficients", no_argument, NULL, OPT_DUMP },
                                              { "list-params", no_argument, NULL, OPT_LIST },
                                              { "valve", no_argument, NULL, OPT_VALVE },
                                              { "force", no_argument, NULL, OPT_FORCE },
                                              { "capacity", no_argument, NULL, OPT_CAPACITY },
                                              { "help", no_argument, NULL, 'h' },
                                              { NULL, 0, NULL, 0 } };
    static const rig_cli_t cli = { "rigsim", ":h", longopts };
    while ((opt = rig_cli_next(&cli, argc, argv, &arg)) != -1) {
        switch (opt) {
        case OPT_PLANT:
            plant = arg;
            break;
        case OPT_RATE:
            if (rig_cli_rate_hz(&cli, arg, &rate) != 0) {
                return RIG_CLI_USAGE;
            }
            break;
        case OPT_NAME:
            name = arg;
            break;
        case OPT_DUMP:
            dump = 1;
            break;
        case OPT_LIST:
            list = 1;
            break;
        case OPT_VALVE:
            valve_col = 1;
            break;
        case OPT_FORCE:
            force_col = 1;
            break;
        case OPT_CAPACITY:
            capacity = 1;
            break;
        case 'h':
            usage();
            return 0;
        default:
            return RIG_CLI_USAGE;
        }
    }
    if (list) {
        rig_params_print_table(stdout);
        return 0;
    }
    static rig_params_t params;
    static rig_coeffs_t coeffs;
    char err[RIG_PARAMS_ERR_LEN];
    if (plant != NULL) {
        if (rig_params_load(&params, plant, err, sizeof err) != 0) {
            return die("%s", err);
        }
    } else {
        rig_params_defaults(&params);
    }
    if (rate != 0) {
        params.v[RIG_P_RATE_HZ] = (double)rate;
    }
    if (params.v[RIG_P_AXES] > 1.0) {
        if (dump || capacity || force_col) {
            return die("%s: one axis only (the plant has %g axes; the board is single-axis)",
                       dump       ? "--dump-coefficients"
                       : capacity ? "--capacity"
                                  : "--force",
                       params.v[RIG_P_AXES]);
        }
        return play_axes(&params, valve_col);
    }
    if (rig_single_axis_coeffs(&params, &coeffs, err, sizeof err) != 0) {
        return die("%s", err);
    }
    if (dump) {
        rig_coeffs_print_header(stdout, &coeffs, name);
        return 0;
    }
    if (force_col && !coeffs.load_cell_on) {
        return die("--force: the plant has no load cell (load_cell.capacity_kn = 0)");
    }
    if (capacity && !coeffs.act.hyd.on) {
        return die("--capacity: the plant has no hydraulic actuator (valve.rated_flow_l_min = 0)");
    }

    /* read the whole drive first: no partial output on bad input */
    const double r = (double)coeffs.rate_hz;
    rig_drive_t s;
    char note[RIG_DRIVE_CSV_MSG_LEN];
    char why[RIG_DRIVE_CSV_MSG_LEN];
    if (rig_drive_csv_read(stdin, "stdin", r, coeffs.limits.half_stroke_mm_q16,
                           coeffs.limits.step_max_mm_q16, &s, note, sizeof note, why,
                           sizeof why) != 0) {
        return die("%s", why);
    }
    if (note[0] != '\0') {
        fprintf(stderr, "rigsim: %s\n", note);
    }
    const double t0 = s.t0_s;

    if (capacity) {
        rig_capacity_t cap;
        if (rig_capacity_check(&params, &coeffs, s.x, s.n, &cap, err, sizeof err) != 0) {
            free(s.x);
            return die("%s", err);
        }
        double ss = 0.0;
        for (size_t i = 0; i < s.n; ++i) {
            ss += ((double)s.x[i] / 65536.0) * ((double)s.x[i] / 65536.0);
        }
        rig_capacity_print(stdout, &cap, sqrt(ss / (double)s.n));
        free(s.x);
        return fflush(stdout) == 0 ? 0 : 1;
    }
    static rig_loop_t loop;
    rig_loop_init(&loop, &coeffs);
    printf("time_s,displacement_mm%s%s\n", valve_col ? ",valve_cmd" : "",
           force_col ? ",force_N" : "");
    for (size_t i = 0; i < s.n; ++i) {
        rig_loop_out_t out;
        rig_loop_step(&loop, (uint32_t)i, s.x[i], &out);
        printf("%.9f,%.8f", t0 + (double)i / r, (double)out.pos_mm_q16 / 65536.0);
        if (valve_col) {
            printf(",%.10f", (double)out.valve_cmd_q30 / 1073741824.0);
        }
        if (force_col) {
            printf(",%.8f", (double)out.force_n_q8 / 256.0);
        }
        putchar('\n');
    }
    free(s.x);
    return fflush(stdout) == 0 ? 0 : 1;
}
