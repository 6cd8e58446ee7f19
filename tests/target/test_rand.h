/* test_rand.h - a seeded xorshift64 for the random cases of the target's
 * CMocka tests (one generator per test file, reproducible runs). */
#ifndef TEST_RAND_H
#define TEST_RAND_H

#include <stdint.h>

static uint64_t test_rng = 0x2545F4914F6CDD1DULL;

static inline uint64_t next(void)
{
    test_rng ^= test_rng << 13;
    test_rng ^= test_rng >> 7;
    test_rng ^= test_rng << 17;
    return test_rng;
}

/* uniform in [lo, hi] (hi - lo < 2^63) */
static inline int64_t uniform(int64_t lo, int64_t hi)
{
    return lo + (int64_t)(next() % (uint64_t)(hi - lo + 1));
}

static inline int64_t abs64(int64_t v)
{
    return (v < 0) ? -v : v;
}

#endif /* TEST_RAND_H */
