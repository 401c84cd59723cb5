/* corrsens.h - input-output sensitivity of a sampled study (mc, lhs, qmc),
 * the measures Dakota prints after a sampling study, for each factor
 * x_j against one response y over n rows:
 *   pearson       the simple correlation r(x_j, y) (gsl_stats_correlation)
 *   spearman      the rank correlation (gsl_stats_spearman; ties share
 *                 their mean rank)
 *   partial       the partial correlation of x_j and y with the other
 *                 factors held fixed: -P_jy / sqrt(P_jj P_yy), P the
 *                 inverse of the correlation matrix of (x_1..x_k, y)
 *   partial_rank  the same on the ranks (PRCC)
 *   src           the standardized regression coefficient: the least-
 *                 squares fit of y on all x, in units of the sds,
 *                 beta = Rxx^-1 rxy, with r2 = rxy' beta its R^2 (and
 *                 r2_rank the same fit on the ranks)
 * Pure: no I/O, no globals. */
#ifndef TS_CORRSENS_H
#define TS_CORRSENS_H

#include <stddef.h>
#include <cjson/cJSON.h>

typedef struct {
    size_t n, k;
    double *pearson, *spearman, *partial, *partial_rank, *src; /* k each */
    double r2, r2_rank;
    int have_partial;   /* 0 when the inputs are collinear or n <= k + 1:
                           partial, src, r2 are NaN (partial_rank and r2_rank
                           likewise when the ranks are). A y that is an exact
                           function of independent inputs has them: r2 1,
                           partials +-1 */
} corrsens;

/* x[n * k] (row-major: row i's factors), y[n]. TS_EINVAL if n < 3, k < 1,
 * a value is not finite, or y or a factor is constant. */
int corrsens_compute(const double *x, const double *y, size_t n, size_t k, corrsens **out,
                     char *err, size_t errlen);
/* Several responses against the same factors over the same n rows, from
 * columns (the fast path of a report: each factor ranked once, one
 * correlation matrix of values and one of ranks for all responses):
 * col[j], j < k, the factors, col[k + i], i < ny, the responses, n values
 * each. The columns are overwritten by their midranks. out[i] gets
 * response i's measures, or NULL when it has none (a value not finite,
 * constant over the rows): why[i * whylen] then says why (why may be
 * NULL). Returns TS_EINVAL (err) when no response can have any (n < 3 or
 * n >= 2^32, k < 1, a factor not finite or constant), TS_ENOMEM. Values
 * as corrsens_compute gives for each response alone, to rounding (the
 * same sums, in the same order). Scratch: 12 bytes a row (two blocks, in
 * huge pages from 1 MB: base/bigbuf.h; 8 bytes a row more for a column
 * with a run of over 4096 rows sharing the 32 bits sorted on, while that
 * run is sorted) and m^2 + 256 m doubles. */
int corrsens_compute_cols(double *const *col, size_t n, size_t k, size_t ny, corrsens **out,
                          char *why, size_t whylen, char *err, size_t errlen);
void corrsens_destroy(corrsens **c);
/* {"kind": "sensitivity", "response", "n", "r2", "r2_rank",
 *  "factors": [{name, pearson, spearman, partial, partial_rank, src}]} */
cJSON *corrsens_json(const corrsens *c, const char *const *names, const char *response);

/* Midranks (1-based, ties share their mean rank) of x[n] into r[n];
 * TS_ENOMEM on allocation failure. */
int corrsens_ranks(const double *x, size_t stride, size_t n, double *r);

#endif
