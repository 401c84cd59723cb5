/* select.h - exact percentiles by selection instead of a full sort.
 *
 * A finished Monte Carlo study's report needs five percentiles of each
 * response over every row (core/report.c). Sorting 10^6 values per
 * response was a third of the broker's CPU for a 10^6-row study, all of
 * it after the last flight (BENCHMARKS.md). Only the two order statistics
 * around each percentile are needed: select_percentiles() moves them into
 * place with quickselect (median-of-three pivots, falling back to a full
 * sort of the remaining range if partitioning degenerates) and then calls
 * stats_quantile7 (num/stats.h) on the partially ordered array,
 * which reads only those two positions. The result is therefore exactly
 * what gsl_sort + stats_percentiles_sorted (num/stats.h) give, bit for
 * bit, for any finite data; the one freedom either method has is which of
 * -0.0 and +0.0 lands at a position when both are present (they compare
 * equal). Pure, no allocation. */
#ifndef TS_SELECT_H
#define TS_SELECT_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* The order-preserving key of a double: unsigned keys compare as the
 * values do (the sign bit flipped for positives, every bit for negatives;
 * -0 sorts just below +0), for radix sorts and key histograms. */
static inline uint64_t select_key(double x)
{
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return (u >> 63) ? ~u : u | (1ULL << 63);
}

/* The double whose key select_key() gave. */
static inline double select_unkey(uint64_t k)
{
    uint64_t u = (k >> 63) ? k & ~(1ULL << 63) : ~k;
    double x;
    memcpy(&x, &u, sizeof x);
    return x;
}

/* Percentiles of x[0..n) (finite values; x is reordered, not sorted) at
 * the fractions p[0..np) in [0, 1] (any order) into out[np]. TS_EINVAL if
 * n == 0, a value is not finite, or a fraction is outside [0, 1]. */
int select_percentiles(double *x, size_t n, const double *p, size_t np, double *out,
                       char *err, size_t errlen);

#endif
