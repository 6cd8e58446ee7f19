/* bench_core: N ticks of the core on a multisine-like reference with the
 * plant file given, for callgrind (bench/core.sh counts Ir inside
 * rig_loop_step, or rig_axes_step for a plant with axes > 1: every axis and
 * the coupled specimen; bench/core/all-features.ini: every feature of the
 * linear rig on). Prints a checksum so the work cannot be optimised away. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "rig_axes.h"
#include "rig_axes_coeffs.h"
#include "rig_coeffs.h"

/* the reference of tick i at rate r, axis a (axis 1 as it always was) */
static int32_t ref_at(long i, double r, unsigned a)
{
    const double t = (double)i / r;
    return (int32_t)lrint(65536.0 * (3.0 * sin(2.0 * 3.14159265 * 1.3 * t + 0.7 * a) +
                                     1.0 * sin(2.0 * 3.14159265 * 37.0 * t + 1.1 * a)));
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: bench_core PLANT.ini TICKS\n");
        return 2;
    }
    static rig_params_t p;
    static rig_coeffs_t c;
    static rig_axes_coeffs_t ac;
    char err[RIG_PARAMS_ERR_LEN];
    if (rig_params_load(&p, argv[1], err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    const long n = atol(argv[2]);
    uint32_t sum = 0;
    if (p.v[RIG_P_AXES] > 1.0) {
        if (rig_params_to_axes(&p, &ac, err, sizeof err) != 0) {
            fprintf(stderr, "%s\n", err);
            return 2;
        }
        static rig_axes_t m;
        rig_axes_init(&m, &ac);
        for (long i = 0; i < n; ++i) {
            int32_t ref[RIG_MAX_AXES];
            rig_axes_out_t out;
            for (unsigned a = 0u; a < ac.n; ++a) {
                ref[a] = ref_at(i, (double)ac.axis[0].rate_hz, a) / 3; /* 1 mm + 0.33 mm */
            }
            rig_axes_step(&m, (uint32_t)i, ref, &out);
            for (unsigned a = 0u; a < ac.n; ++a) {
                sum = sum * 31u + (uint32_t)out.axis[a].pos_mm_q16 + (uint32_t)out.accel_q16[a];
            }
        }
        printf("axes %u, coupled %u, substeps %u, checksum %08x\n", (unsigned)ac.n,
               (unsigned)ac.coupled, (unsigned)ac.axis[0].substeps, (unsigned)sum);
        return 0;
    }
    if (rig_params_to_coeffs(&p, &c, err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    int32_t *ref = malloc((size_t)n * sizeof *ref);
    if (ref == NULL) {
        return 1;
    }
    for (long i = 0; i < n; ++i) {
        ref[i] = ref_at(i, (double)c.rate_hz, 0u);
    }
    static rig_loop_t loop;
    rig_loop_init(&loop, &c);
    for (long i = 0; i < n; ++i) {
        rig_loop_out_t out;
        rig_loop_step(&loop, (uint32_t)i, ref[i], &out);
        sum = sum * 31u + (uint32_t)out.pos_mm_q16;
    }
    printf("substeps %u, oil %u, specimen %u, end stops %u, checksum %08x\n", (unsigned)c.substeps,
           (unsigned)c.act.oil_on, (unsigned)c.act.specimen_on, (unsigned)c.act.end_stops_on,
           (unsigned)sum);
    free(ref);
    return 0;
}
