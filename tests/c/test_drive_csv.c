/* CMocka tests of rigsim's drive reader with several drive columns
 * (rig_drive_csv_read_n, one per axis of a multi-axis plant): the columns
 * and their units, and each refusal naming the line, sample and column, with
 * nothing left behind. One column is rig_drive_csv_read, which the shared
 * corpus tests/data/inputs holds to the host's reader (test_input_corpus.py). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "rig_drive_csv.h"

#define MM (1 << 16)

/* 4 axes: stroke +-100 mm, 2 mm per tick, warp weights (1, -1, -1, 1) within 20 mm */
static rig_drive_csv_limits_t four(void)
{
    rig_drive_csv_limits_t l = { 4u, { 0 }, { 0 }, { 0 }, 20 * MM };
    const int32_t w[4] = { 1 << 24, -(1 << 24), -(1 << 24), 1 << 24 };
    for (unsigned a = 0u; a < 4u; ++a) {
        l.half_stroke_mm_q16[a] = 100 * MM;
        l.step_max_mm_q16[a] = 2 * MM;
        l.warp_w_q24[a] = w[a];
    }
    return l;
}

/* Reads `text`: the return code, the message in err. */
static int read_text(const char *text, const rig_drive_csv_limits_t *l, rig_drive_t d[], char *err)
{
    char note[RIG_DRIVE_CSV_MSG_LEN];
    FILE *f = fmemopen((void *)(uintptr_t)text, strlen(text), "r");
    assert_non_null(f);
    const int rc = rig_drive_csv_read_n(f, "drive.csv", 1000.0, l, d, note, sizeof note, err,
                                        RIG_DRIVE_CSV_MSG_LEN);
    fclose(f);
    return rc;
}

static void free_all(rig_drive_t d[])
{
    for (unsigned a = 0u; a < 4u; ++a) {
        free(d[a].x);
    }
}

static void test_four_columns(void **state)
{
    (void)state;
    rig_drive_t d[RIG_DRIVE_CSV_COLUMNS_MAX];
    char err[RIG_DRIVE_CSV_MSG_LEN];
    const rig_drive_csv_limits_t l = four();
    const char *text = "time_s,fl_mm,fr_mm,rl_cm,rr_mm\n"
                       "0.000,0,0,0,0\n"
                       "0.001,1.5,-0.5,0.1,0.25\n"
                       "0.002,3,-1,0.2,0.5\n";
    assert_int_equal(read_text(text, &l, d, err), 0);
    for (unsigned a = 0u; a < 4u; ++a) {
        assert_int_equal(d[a].n, 3u);
    }
    assert_int_equal(d[0].x[2], 3 * MM);
    assert_int_equal(d[1].x[1], -MM / 2);
    assert_int_equal(d[2].x[2], 2 * MM); /* 0.2 cm */
    assert_int_equal(d[3].x[1], MM / 4);
    free_all(d);
}

static void expect_error(const char *text, const char *want)
{
    rig_drive_t d[RIG_DRIVE_CSV_COLUMNS_MAX];
    char err[RIG_DRIVE_CSV_MSG_LEN];
    const rig_drive_csv_limits_t l = four();
    assert_int_equal(read_text(text, &l, d, err), -1);
    assert_string_equal(err, want);
    for (unsigned a = 0u; a < 4u; ++a) {
        assert_null(d[a].x); /* nothing left behind */
    }
}

static void test_refusals_name_the_column(void **state)
{
    (void)state;
    expect_error("time_s,a_mm,b_mm\n0,0,0\n0.001,0,0\n",
                 "drive.csv: line 1: header must be `time_s,<name>_<unit>,...` with 4 drive "
                 "columns (one per axis), got 2");
    expect_error("time_s,a_mm,b_mm,c_kg,d_mm\n",
                 "drive.csv: line 1: column `c_kg`: `kg` is not a length unit (mm, cm, m, um, in)");
    expect_error("time_s,a_mm,b_mm,c_mm,d_mm\n0,0,0,0,0\n0.001,0,0,0\n",
                 "drive.csv: line 3: 4 fields, expected 5 (time_s and 4 drives)");
    expect_error("time_s,a_mm,b_mm,c_mm,d_mm\n0,0,0,0,0\n0.001,0,0,x,0\n",
                 "drive.csv: line 3: sample 1: c_mm `x` is not a decimal number");
    expect_error("time_s,a_mm,b_mm,c_mm,d_mm\n0,0,0,0,0\n0.001,0,0,0,0\n0.002,0,0,0,101\n",
                 "drive.csv: line 4: sample 2: d_mm: 101 mm beyond the stroke limit +-100 mm");
    expect_error("time_s,a_mm,b_mm,c_mm,d_mm\n0,0,0,0,0\n0.001,0,2.5,0,0\n",
                 "drive.csv: line 3: sample 1: b_mm: a step of 2.5 mm in one tick (2500 mm/s) is "
                 "over the velocity limit 2000 mm/s");
    /* warp: 1.5 + 1.5 + 1.5 + 1.5 mm per tick up to 21 mm on (1, -1, -1, 1) */
    char text[4096] = "time_s,a_mm,b_mm,c_mm,d_mm\n";
    for (int k = 0; k <= 7; ++k) {
        char row[96];
        snprintf(row, sizeof row, "%.3f,%g,%g,%g,%g\n", k / 1000.0, 1.5 * k, -1.5 * k, -1.5 * k,
                 1.5 * k * 0.5);
        strcat(text, row);
    }
    /* warp at k: 1.5k + 1.5k + 1.5k + 0.75k = 5.25k: 21 mm at k = 4 */
    expect_error(text, "drive.csv: line 6: sample 4: a warp of 21 mm between the axes is beyond "
                       "the limit +-20 mm (limits.warp_mm)");
}

/* One column into one rig_drive_t (rigsim's call): nothing beyond it is
 * written, on success or on error (the ASan build of this test checks). */
static void test_one_column_touches_one_entry(void **state)
{
    (void)state;
    const rig_drive_csv_limits_t l = { 1u, { 100 * MM }, { 2 * MM }, { 0 }, 0 };
    static const char *const texts[] = { "time_s,x_mm\n0,0\n0.001,1\n",
                                         "time_s,x_mm\n0,0\n0.001,500\n" };
    for (unsigned i = 0u; i < 2u; ++i) {
        rig_drive_t *one = malloc(sizeof *one); /* a heap block of one: ASan sees any overrun */
        char note[RIG_DRIVE_CSV_MSG_LEN], err[RIG_DRIVE_CSV_MSG_LEN];
        assert_non_null(one);
        FILE *f = fmemopen((void *)(uintptr_t)texts[i], strlen(texts[i]), "r");
        const int rc = rig_drive_csv_read_n(f, "drive.csv", 1000.0, &l, one, note, sizeof note, err,
                                            sizeof err);
        fclose(f);
        assert_int_equal(rc, i == 0u ? 0 : -1);
        assert_int_equal(one->n, i == 0u ? 2u : 0u);
        free(one->x);
        free(one);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_four_columns),
        cmocka_unit_test(test_refusals_name_the_column),
        cmocka_unit_test(test_one_column_touches_one_entry),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
