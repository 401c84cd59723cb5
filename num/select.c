/* select.c - exact percentiles by selection (select.h). */
#include "num/select.h"

#include "base/err.h"

#include <gsl/gsl_sort.h>
#include "num/stats.h"
#include <math.h>

#define SELECT_MAX_P 32 /* fractions handled by selection; more are sorted */

static void s_swap(double *a, double *b)
{
    double t = *a;
    *a = *b;
    *b = t;
}

/* Reorder x[lo..hi] (inclusive) so that x[k] holds the value of rank k
 * (0-based, over the whole array), everything left of it <= and
 * everything right of it >=. */
static void s_select(double *x, size_t lo, size_t hi, size_t k)
{
    int budget = 2 * 64; /* partitions before giving up on quickselect */
    while (hi > lo) {
        if (budget-- == 0 || hi - lo < 16) {
            gsl_sort(x + lo, 1, hi - lo + 1);
            return;
        }
        /* median of three as the pivot, left at x[lo] */
        size_t mid = lo + (hi - lo) / 2;
        if (x[mid] < x[lo])
            s_swap(&x[mid], &x[lo]);
        if (x[hi] < x[lo])
            s_swap(&x[hi], &x[lo]);
        if (x[hi] < x[mid])
            s_swap(&x[hi], &x[mid]);
        s_swap(&x[lo], &x[mid]);
        double piv = x[lo];
        /* Hoare partition of x[lo+1..hi] around piv */
        size_t i = lo, j = hi + 1;
        for (;;) {
            do
                i++;
            while (i <= hi && x[i] < piv);
            do
                j--;
            while (x[j] > piv);
            if (i >= j)
                break;
            s_swap(&x[i], &x[j]);
        }
        s_swap(&x[lo], &x[j]); /* the pivot at its rank j */
        if (k == j)
            return;
        if (k < j)
            hi = j - 1;
        else
            lo = j + 1;
    }
}

/* The rank stats_quantile7 reads first for fraction f over n values. */
static size_t s_lhs(double f, size_t n)
{
    double delta;
    return stats_rank7(f, n, &delta); /* as stats_quantile7 */
}

int select_percentiles(double *x, size_t n, const double *p, size_t np, double *out,
                       char *err, size_t errlen)
{
    size_t rank[2 * SELECT_MAX_P], nr = 0, lo = 0;
    if (n == 0)
        return ts_err(err, errlen, TS_EINVAL, "percentiles need at least one value");
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return ts_err(err, errlen, TS_EINVAL,
                          "percentiles need finite values (value %zu is %g)", i + 1, x[i]);
    for (size_t j = 0; j < np; j++)
        if (!(p[j] >= 0 && p[j] <= 1))
            return ts_err(err, errlen, TS_EINVAL,
                          "a percentile fraction must be in [0, 1] (got %g)", p[j]);
    if (np > SELECT_MAX_P) {
        gsl_sort(x, 1, n); /* many fractions: sorting is as good */
    } else {
        /* the ranks stats_quantile7 reads: lhs and lhs + 1 of each fraction */
        for (size_t j = 0; j < np; j++) {
            size_t l = s_lhs(p[j], n);
            rank[nr++] = l;
            if (l + 1 < n)
                rank[nr++] = l + 1;
        }
        for (size_t a = 1; a < nr; a++) /* insertion sort, nr <= 2 np */
            for (size_t b = a; b > 0 && rank[b - 1] > rank[b]; b--) {
                size_t t = rank[b];
                rank[b] = rank[b - 1];
                rank[b - 1] = t;
            }
        /* settle them in increasing order: once rank r is in place,
         * every higher rank lies in x[r + 1 ..] */
        for (size_t a = 0; a < nr; a++)
            if (rank[a] >= lo) {
                s_select(x, lo, n - 1, rank[a]);
                lo = rank[a] + 1;
            }
    }
    for (size_t j = 0; j < np; j++)
        out[j] = stats_quantile7(x, n, p[j]);
    return TS_OK;
}
