/* test_select.c - select_percentiles gives bit for bit what sorting and
 * stats_percentiles give: random data of many sizes, with ties, runs,
 * sorted and reversed inputs, fractions 0 and 1 and the report's five;
 * refusals. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_rng.h>

#include "base/err.h"
#include "num/select.h"
#include "num/stats.h"

enum { KIND_UNIFORM, KIND_TIES, KIND_SORTED, KIND_REVERSED, KIND_CONST, KIND_ORGAN, NKIND };

static void s_fill(double *x, size_t n, int kind, gsl_rng *g)
{
    for (size_t i = 0; i < n; i++) {
        switch (kind) {
        case KIND_UNIFORM: x[i] = 33.6 + gsl_rng_uniform(g) - 0.5; break;
        case KIND_TIES: x[i] = (double)gsl_rng_uniform_int(g, 7) * 0.25 - 1; break;
        case KIND_SORTED: x[i] = (double)i * 0.5; break;
        case KIND_REVERSED: x[i] = (double)(n - i); break;
        case KIND_CONST: x[i] = 2.5; break;
        default: x[i] = (double)(i < n / 2 ? i : n - i); break; /* organ pipe */
        }
    }
}

static void matches_sorting_bit_for_bit(void **state)
{
    static const size_t sizes[] = {1, 2, 3, 4, 5, 15, 16, 17, 31, 100, 1000, 4097, 100003};
    double p[STATS_NPCT + 4];
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    char err[TS_ERRLEN];
    (void)state;
    gsl_rng_set(g, 11);
    for (int k = 0; k < STATS_NPCT; k++)
        p[k] = stats_pct_levels[k] / 100.0;
    p[STATS_NPCT] = 0;
    p[STATS_NPCT + 1] = 1;
    p[STATS_NPCT + 2] = 0.5; /* again, out of order */
    p[STATS_NPCT + 3] = 0.999999;
    for (size_t si = 0; si < sizeof sizes / sizeof *sizes; si++)
        for (int kind = 0; kind < NKIND; kind++) {
            size_t n = sizes[si];
            double *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
            double oa[STATS_NPCT + 4], ob[STATS_NPCT + 4];
            assert_non_null(a);
            assert_non_null(b);
            s_fill(a, n, kind, g);
            memcpy(b, a, n * sizeof *a);
            assert_int_equal(stats_percentiles(a, n, p, STATS_NPCT + 4, oa, err, sizeof err),
                             TS_OK);
            assert_int_equal(select_percentiles(b, n, p, STATS_NPCT + 4, ob, err, sizeof err),
                             TS_OK);
            assert_memory_equal(oa, ob, sizeof oa);
            free(a);
            free(b);
        }
    gsl_rng_free(g);
}

static void many_fractions_fall_back_to_sorting(void **state)
{
    enum { N = 5000, NP = 40 };
    double a[N], b[N], p[NP], oa[NP], ob[NP];
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    (void)state;
    gsl_rng_set(g, 3);
    s_fill(a, N, KIND_UNIFORM, g);
    memcpy(b, a, sizeof a);
    for (int j = 0; j < NP; j++)
        p[j] = (double)j / (NP - 1);
    assert_int_equal(stats_percentiles(a, N, p, NP, oa, NULL, 0), TS_OK);
    assert_int_equal(select_percentiles(b, N, p, NP, ob, NULL, 0), TS_OK);
    assert_memory_equal(oa, ob, sizeof oa);
    gsl_rng_free(g);
}

static void refuses_empty_nonfinite_and_bad_fractions(void **state)
{
    double x[3] = {1, NAN, 2}, y[2] = {1, 2}, p = 0.5, bad = 1.5, out;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(select_percentiles(y, 0, &p, 1, &out, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "at least one value"));
    assert_int_equal(select_percentiles(x, 3, &p, 1, &out, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "value 2"));
    assert_int_equal(select_percentiles(y, 2, &bad, 1, &out, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "[0, 1]"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(matches_sorting_bit_for_bit),
        cmocka_unit_test(many_fractions_fall_back_to_sorting),
        cmocka_unit_test(refuses_empty_nonfinite_and_bad_fractions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
