/* rig_fixed.h - fixed-point helpers of the firmware core.
 *
 * Notation: Qm.n is a two's-complement int32_t (or int64_t where said) with n
 * fractional bits; a real value v is stored as round(v * 2^n).
 *
 * Rules kept by every block:
 *  - products are formed in 64 bits ((int64_t)a * b never overflows for int32);
 *  - narrowing goes through rig_sat_s32(), which uses range checks, never a
 *    cast of an out-of-range value;
 *  - scaling down goes through rig_rshift_round(), which works on the
 *    magnitude in unsigned arithmetic: no shift of a negative value, no
 *    signed-overflow undefined behaviour, and rounding half away from zero
 *    (symmetric, so no drift in either direction).
 */
#ifndef RIG_FIXED_H
#define RIG_FIXED_H

#include <stdint.h>

#include "rig_config.h"

#define RIG_Q16_ONE ((int32_t)1 << 16)
#define RIG_Q29_ONE ((int32_t)1 << 29)
#define RIG_Q30_ONE ((int32_t)1 << 30)

/* A static helper of a hot path that the compiler must inline (a substep
 * calls it twice, which GCC otherwise keeps out of line); plain inline on
 * other compilers and when optimising for size (-Os). */
#if defined(__GNUC__) && !defined(__OPTIMIZE_SIZE__)
#define RIG_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define RIG_ALWAYS_INLINE inline
#endif

/* Clamps a 64-bit value to [lo, hi] (lo <= hi). */
static inline int64_t rig_clamp_s64(int64_t x, int64_t lo, int64_t hi)
{
    return (x < lo) ? lo : ((x > hi) ? hi : x);
}

/* The one saturate helper: 64-bit -> int32 by range check. */
static inline int32_t rig_sat_s32(int64_t x)
{
    if (x > (int64_t)INT32_MAX) {
        return INT32_MAX;
    }
    if (x < (int64_t)INT32_MIN) {
        return INT32_MIN;
    }
    return (int32_t)x;
}

/* x / 2^s rounded to nearest, ties away from zero; s < 63 (s = 0: x).
 * Exact for every int64_t x, INT64_MIN included. */
static inline int64_t rig_rshift_round(int64_t x, unsigned s)
{
    if (s == 0u) {
        return x;
    }
    uint64_t half = (uint64_t)1 << (s - 1u);
    if (x >= 0) {
        return (int64_t)(((uint64_t)x + half) >> s);
    }
    /* magnitude of a negative value in unsigned arithmetic (no -INT64_MIN) */
    uint64_t mag = (uint64_t)0 - (uint64_t)x;
    return -(int64_t)((mag + half) >> s);
}

/* round(a * b / 2^s) saturated to int32: a Qa times b Qb gives Q(a+b-s). */
static inline int32_t rig_mul_q(int32_t a, int32_t b, unsigned s)
{
    return rig_sat_s32(rig_rshift_round((int64_t)a * b, s));
}

/* a + b and a - b saturated to int32. */
static inline int32_t rig_add_sat(int32_t a, int32_t b)
{
    return rig_sat_s32((int64_t)a + b);
}
static inline int32_t rig_sub_sat(int32_t a, int32_t b)
{
    return rig_sat_s32((int64_t)a - b);
}

/* Plant states and row coefficients are bounded by this (2^30 raw). */
#define RIG_STATE_BOUND ((int32_t)1 << 30)

/* A row accumulator (sum of coefficient * state products, `shift` fraction
 * bits above the state's Q) back to the state, saturated to +-RIG_STATE_BOUND. */
static inline int32_t rig_acc_to_state(int64_t acc, unsigned shift)
{
    return (int32_t)rig_clamp_s64(rig_rshift_round(acc, shift), -(int64_t)RIG_STATE_BOUND,
                                  (int64_t)RIG_STATE_BOUND);
}

/* Saturating increment of a counter: it stops at UINT32_MAX, never wraps. */
static inline void rig_count(uint32_t *counter)
{
    if (*counter != UINT32_MAX) {
        ++*counter;
    }
}

/* floor(a / b) for b > 0 (C division truncates toward zero). */
int64_t rig_floor_div(int64_t a, int64_t b);

/* a / b rounded to nearest, ties away from zero, for b > 0 and |a| < 2^62
 * (so |a| + b/2 cannot overflow when b < 2^62). */
int64_t rig_div_round(int64_t a, int64_t b);

/* sqrt(y) and 1/sqrt(y) of y in [2^-13, 1] (Q1.30, y_q30 in [2^17, 2^30]),
 * with no division: y = m 4^-e, m in [1/4, 1), a 96-entry table seeds
 * 1/sqrt(m) within 0.8 % and two Newton steps r <- r (3 - m r^2) / 2 refine
 * it (1.3e-8). *s_q30 = sqrt(y), Q1.30; *r_q24 = 1/sqrt(y), Q8.24 (<= 90.6).
 * Error: at most 8 LSB of Q1.30 in sqrt(y) and 1e-7 relative in 1/sqrt(y)
 * (tests/c/test_core_blocks.c sweeps the whole range). */
void rig_sqrt_q30(int32_t y_q30, int32_t *s_q30, int32_t *r_q24);

/* 32-bit hash of (seed, index): splitmix-style finaliser. Deterministic on
 * every platform (unsigned arithmetic only). */
uint32_t rig_hash32(uint32_t seed, uint32_t index);

#endif /* RIG_FIXED_H */
