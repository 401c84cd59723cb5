/* test_sample.c - row streams, draws, Latin hypercube permutations and the
 * sample-size rule. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "num/sample.h"
#include "tests/unit/near.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void sample_size_gives_the_reports_1109(void **state)
{
    (void)state;
    uint64_t n = 0;
    double c, r;
    assert_int_equal(sample_size(0.95, 0.9973, &n, NULL, 0), TS_OK);
    assert_int_equal(n, 1109);
    /* the smallest n: 1109 reaches the confidence, 1108 does not */
    assert_int_equal(sample_confidence(1109, 0.9973, &c, NULL, 0), TS_OK);
    assert_true(c >= 0.95);
    assert_int_equal(sample_confidence(1108, 0.9973, &c, NULL, 0), TS_OK);
    assert_true(c < 0.95);
    assert_int_equal(sample_reliability(1109, 0.95, &r, NULL, 0), TS_OK);
    assert_true(r >= 0.9973 && r < 0.99731);
}

static void sample_size_is_exact_on_whole_numbers(void **state)
{
    (void)state;
    uint64_t n = 0;
    /* 1 - 0.5^2 = 0.75 exactly: n = 2, not 3 */
    assert_int_equal(sample_size(0.75, 0.5, &n, NULL, 0), TS_OK);
    assert_int_equal(n, 2);
    assert_int_equal(sample_size(0.5, 0.5, &n, NULL, 0), TS_OK);
    assert_int_equal(n, 1);
    assert_int_equal(sample_size(0.99, 0.9, &n, NULL, 0), TS_OK);
    assert_int_equal(n, 44); /* ln 0.01 / ln 0.9 = 43.7 */
}

static void sample_size_refuses_bad_probabilities(void **state)
{
    (void)state;
    uint64_t n;
    double c;
    char err[TS_ERRLEN];
    assert_int_equal(sample_size(1.0, 0.9, &n, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "--confidence must be a probability strictly between 0 and 1"));
    assert_int_equal(sample_size(0.9, 0.0, &n, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "--reliability"));
    assert_int_equal(sample_size(NAN, 0.9, &n, err, sizeof err), TS_EINVAL);
    assert_int_equal(sample_confidence(0, 0.9, &c, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "--samples must be >= 1"));
}

/* 10^6 rows, one draw each from its own stream: mean and variance within
 * 4 standard errors of the truth. */
static void draws_have_the_right_mean_and_variance(void **state)
{
    (void)state;
    const uint64_t N = 1000000;
    gsl_rng *r = sample_rng_new();
    assert_non_null(r);
    for (int dist = SAMPLE_NORMAL; dist <= SAMPLE_UNIFORM; dist++) {
        double mu = 3.0, sp = 2.0, s1 = 0, s2 = 0, var, m, v, se_m, se_v, mu4;
        for (uint64_t i = 0; i < N; i++) {
            double x;
            sample_rng_seed_row(r, 12345, i);
            x = sample_draw(r, dist, mu, sp) - mu;
            s1 += x;
            s2 += x * x;
        }
        m = s1 / N;
        v = (s2 - N * m * m) / (N - 1);
        var = dist == SAMPLE_NORMAL ? sp * sp : sp * sp / 3.0;
        mu4 = dist == SAMPLE_NORMAL ? 3.0 * var * var : sp * sp * sp * sp / 5.0;
        se_m = sqrt(var / N);
        se_v = sqrt((mu4 - var * var) / N);
        assert_near(m, 0.0, 4 * se_m);
        assert_near(v, var, 4 * se_v);
    }
    gsl_rng_free(r);
}

static void row_streams_depend_on_seed_and_row_only(void **state)
{
    (void)state;
    gsl_rng *r = sample_rng_new(), *q = sample_rng_new();
    unsigned long a[5], b[5];
    sample_rng_seed_row(r, 7, 42);
    for (int i = 0; i < 5; i++)
        a[i] = gsl_rng_get(r);
    sample_rng_seed_row(q, 7, 41);
    (void)gsl_rng_get(q);
    sample_rng_seed_row(q, 7, 42);
    for (int i = 0; i < 5; i++)
        b[i] = gsl_rng_get(q);
    assert_memory_equal(a, b, sizeof a);
    sample_rng_seed_row(q, 8, 42);
    assert_true(gsl_rng_get(q) != a[0]);
    sample_rng_seed_row(q, 7, 43);
    assert_true(gsl_rng_get(q) != a[0]);
    gsl_rng_free(r);
    gsl_rng_free(q);
}

static int s_cmp(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* No two of 10^5 rows start their streams with the same 64 bits. */
static void row_streams_do_not_collide(void **state)
{
    (void)state;
    const size_t N = 100000;
    uint64_t *v = malloc(N * sizeof *v);
    gsl_rng *r = sample_rng_new();
    for (size_t i = 0; i < N; i++) {
        sample_rng_seed_row(r, 1, i);
        v[i] = ((uint64_t)gsl_rng_get(r) << 32) | gsl_rng_get(r);
    }
    qsort(v, N, sizeof *v, s_cmp);
    for (size_t i = 1; i < N; i++)
        assert_true(v[i] != v[i - 1]);
    free(v);
    gsl_rng_free(r);
}

static void perm_is_a_bijection(void **state)
{
    (void)state;
    static const uint64_t ns[] = { 1, 2, 3, 7, 1000, 4097 };
    for (size_t k = 0; k < sizeof ns / sizeof ns[0]; k++) {
        uint64_t n = ns[k];
        unsigned char *seen = calloc(n, 1);
        int moved = 0;
        for (uint64_t i = 0; i < n; i++) {
            uint64_t p = sample_perm(i, n, 99);
            assert_true(p < n);
            assert_int_equal(seen[p], 0);
            seen[p] = 1;
            moved += p != i;
        }
        if (n >= 1000)
            assert_true(moved > (int)(n / 2));
        free(seen);
    }
}

static void quantiles_invert_the_cdf(void **state)
{
    (void)state;
    assert_near(sample_quantile(SAMPLE_NORMAL, 1.0, 2.0, 0.5), 1.0, 1e-12);
    assert_near(sample_quantile(SAMPLE_NORMAL, 0.0, 1.0, 0.975), 1.959963984540054, 1e-9);
    assert_near(sample_quantile(SAMPLE_UNIFORM, 10.0, 1.0, 0.25), 9.5, 1e-12);
    assert_true(isfinite(sample_quantile(SAMPLE_NORMAL, 0.0, 1.0, 0.0)));
    assert_true(isfinite(sample_quantile(SAMPLE_NORMAL, 0.0, 1.0, 1.0)));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sample_size_gives_the_reports_1109),
        cmocka_unit_test(sample_size_is_exact_on_whole_numbers),
        cmocka_unit_test(sample_size_refuses_bad_probabilities),
        cmocka_unit_test(draws_have_the_right_mean_and_variance),
        cmocka_unit_test(row_streams_depend_on_seed_and_row_only),
        cmocka_unit_test(row_streams_do_not_collide),
        cmocka_unit_test(perm_is_a_bijection),
        cmocka_unit_test(quantiles_invert_the_cdf),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
