/* rig_warp.c - the warp limit between coupled axes (see rig_warp.h). */
#include "rig_warp.h"

#include "rig_fixed.h"

int64_t rig_warp_q16(const int32_t w_q24[], const int32_t s_q16[], unsigned n)
{
    int64_t sum = 0;
    unsigned a;
    RIG_ASSERT(n >= 1u && n <= (unsigned)RIG_MAX_AXES);
    for (a = 0u; a < n; ++a) {
        sum += (int64_t)w_q24[a] * s_q16[a]; /* < 2^51 each, 4 of them < 2^53 */
    }
    return rig_rshift_round(sum, 24);
}

int rig_warp_limit(const int32_t w_q24[], const int32_t prev_q16[], int32_t s_q16[], unsigned n,
                   int32_t max_q16)
{
    const int64_t w_new = rig_warp_q16(w_q24, s_q16, n);
    unsigned a;
    int64_t lambda = 0; /* Q2.30 */
    RIG_ASSERT(max_q16 > 0);
    if (w_new <= max_q16 && w_new >= -(int64_t)max_q16) {
        return 0;
    }
    {
        const int64_t w_old = rig_warp_q16(w_q24, prev_q16, n);
        const int64_t bound = (w_new > 0) ? (int64_t)max_q16 : -(int64_t)max_q16;
        /* the fraction of the step that reaches the bound: |num| <= 2^31 +
         * 2^29 < 2^32, so num 2^30 < 2^62; den has num's sign, |den| > |num| */
        const int64_t num = bound - w_old, den = w_new - w_old;
        if ((num > 0 && den > num) || (num < 0 && den < num)) {
            lambda = (num * ((int64_t)1 << 30)) / den; /* both signs equal: floor */
        } else if ((w_old > 0) == (w_new > 0) && (w_new > 0 ? w_new <= w_old : w_new >= w_old)) {
            return 1; /* beyond the bound already: a step back towards it is taken */
        }
    }
    for (a = 0u; a < n; ++a) {
        /* |step| <= 2^26, lambda <= 2^30: the product < 2^56; towards prev */
        const int64_t step = (int64_t)s_q16[a] - prev_q16[a];
        const int64_t part = ((step < 0 ? -step : step) * lambda) >> 30;
        s_q16[a] = (int32_t)((int64_t)prev_q16[a] + ((step < 0) ? -part : part));
    }
    return 1;
}
