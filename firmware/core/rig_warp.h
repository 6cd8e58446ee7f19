/* rig_warp.h - the differential-displacement (warp) limit between coupled
 * axes (issue #18), integer only. The target applies it to each tick's drive
 * samples of all axes before they reach the loops; the host's
 * mimo.DriveLimits applies the same rule to a drive before it is sent.
 *
 * Warp W = sum_a w_a s_a over the axes' position references s_a: for a
 * four-poster with weights (1, -1, -1, 1) it is the twist of the platens'
 * plane (front-left + rear-right - front-right - rear-left).
 *
 * Q formats and bounds:
 *   w_q24   weight, Q8.24, |w| <= RIG_WARP_WEIGHT_MAX_Q24 (4.0 = 2^26)
 *   s_q16   position, mm Q16.16, |s| <= 2^25 (the hard half stroke, 500 mm)
 *   W       mm Q16.16 in int64: each product |w s| < 2^51, a sum of at most
 *           RIG_MAX_AXES = 4 products < 2^53, then >> 24 (rounded): |W| < 2^29
 *   lambda  the scale-back of a step, Q2.30 in [0, 2^30]
 */
#ifndef RIG_WARP_H
#define RIG_WARP_H

#include <stdint.h>

#include "rig_config.h"

#define RIG_WARP_WEIGHT_MAX_Q24 ((int32_t)1 << 26)

/* W = sum w_a s_a over n axes (1..RIG_MAX_AXES), mm Q16.16. */
int64_t rig_warp_q16(const int32_t w_q24[], const int32_t s_q16[], unsigned n);

/* The warp limit on one tick: when |W(s)| <= max_q16 (> 0) s is left as it
 * is and 0 is returned. Otherwise the tick's step from prev (the last
 * references, within the limit) is scaled back onto the bound, s_a = prev_a
 * + lambda (s_a - prev_a) with the largest lambda (rounded down) that keeps
 * W on the bound's side, each term rounded towards prev_a; 1 is returned.
 * Being a convex combination of prev and s, the result keeps every stroke
 * and velocity limit that both obey. It is within the bound up to the
 * rounding of the products, sum_a |w_a| / 2^24 + 1 LSB (at most 17 LSB =
 * 0.26 um for four weights of 4). When prev itself is beyond the bound (a
 * limit lowered under a held position), a tick that takes the warp back
 * towards the bound is left as it is, and any other is held at prev. */
int rig_warp_limit(const int32_t w_q24[], const int32_t prev_q16[], int32_t s_q16[], unsigned n,
                   int32_t max_q16);

#endif /* RIG_WARP_H */
