/* test_dist.c - every input distribution: GSL variates and inverse CDFs
 * against the CDF (mean, variance and quantiles within 4 standard errors),
 * the lognormal given by its mean and sd, parameter checks, and the Gauss
 * levels against the textbook rules. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "num/dist.h"
#include "num/sample.h"
#include "tests/unit/near.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N 200000

static dist_t s_law(int i)
{
    dist_t d;
    memset(&d, 0, sizeof d);
    switch (i) {
    case 0: d.type = DIST_NORMAL; d.p[0] = 10; d.p[1] = 2; break;
    case 1: d.type = DIST_UNIFORM; d.p[0] = -3; d.p[1] = 0.5; break;
    case 2: d.type = DIST_TRUNCNORMAL; d.p[0] = 0; d.p[1] = 1; d.p[2] = -0.5; d.p[3] = 2; break;
    case 3: d.type = DIST_TRUNCNORMAL; d.p[0] = 0; d.p[1] = 1; d.p[2] = 3; d.p[3] = 8; break;
    case 4: d.type = DIST_LOGNORMAL; d.p[0] = 0.5; d.p[1] = 0.4; break;
    case 5: d.type = DIST_TRIANGULAR; d.p[0] = 1; d.p[1] = 2; d.p[2] = 5; break;
    case 6: d.type = DIST_BETA; d.p[0] = 2; d.p[1] = 5; d.p[2] = 10; d.p[3] = 20; break;
    case 7: d.type = DIST_GAMMA; d.p[0] = 2.5; d.p[1] = 3; d.p[2] = 1; break;
    case 8: d.type = DIST_WEIBULL; d.p[0] = 1.7; d.p[1] = 4; d.p[2] = 0; break;
    case 9: d.type = DIST_EXPONENTIAL; d.p[0] = 2; d.p[2] = -1; break;
    case 10: d.type = DIST_GUMBEL; d.p[0] = 1000; d.p[1] = 3; break;
    case 11:
        d.type = DIST_DISCRETE; d.n = 4;
        d.x[0] = 1; d.x[1] = 2; d.x[2] = 4; d.x[3] = 8;
        d.w[0] = 1; d.w[1] = 2; d.w[2] = 3; d.w[3] = 4;
        break;
    default:
        d.type = DIST_HISTOGRAM; d.n = 3;
        d.x[0] = 0; d.x[1] = 1; d.x[2] = 3; d.x[3] = 4;
        d.w[0] = 5; d.w[1] = 10; d.w[2] = 1;
        break;
    }
    assert_int_equal(dist_check(&d, NULL, 0), TS_OK);
    return d;
}
#define NLAWS 13

/* mean and variance of x[N] within 4 standard errors of the law's, and
 * the fraction below a few quantiles within 4 binomial standard errors */
static void s_check_sample(const dist_t *d, const double *x)
{
    double m = 0, m2 = 0, m4 = 0, mu = dist_mean(d), sd = dist_sd(d);
    static const double ps[] = { 0.05, 0.25, 0.5, 0.75, 0.95 };
    for (int i = 0; i < N; i++)
        m += x[i];
    m /= N;
    for (int i = 0; i < N; i++) {
        double e = x[i] - m;
        m2 += e * e;
        m4 += e * e * e * e;
    }
    m2 /= (N - 1);
    m4 /= N;
    if (fabs(m - mu) > 4 * sd / sqrt(N))
        fail_msg("%s: sample mean %.10g, law %.10g (se %g)", dist_name(d->type), m, mu, sd / sqrt(N));
    if (fabs(m2 - sd * sd) > 4 * sqrt((m4 - m2 * m2) / N))
        fail_msg("%s: sample variance %.10g, law %.10g", dist_name(d->type), m2, sd * sd);
    for (size_t k = 0; k < sizeof ps / sizeof ps[0]; k++) {
        double q = dist_quantile(d, ps[k]), f = dist_cdf(d, q), below = 0;
        for (int i = 0; i < N; i++)
            below += x[i] <= q;
        below /= N;
        if (d->type != DIST_DISCRETE)
            assert_near(f, ps[k], 1e-8); /* the inverse inverts the CDF */
        else
            assert_true(f >= ps[k] && dist_cdf(d, q - 1e-9) < ps[k]);
        if (fabs(below - f) > 4 * sqrt(f * (1 - f) / N) + 1e-12)
            fail_msg("%s: %.5f of the sample below q(%.2f) = %g, CDF %.5f", dist_name(d->type),
                     below, ps[k], q, f);
    }
}

static void variates_match_the_cdf(void **state)
{
    (void)state;
    double *x = malloc(sizeof(double) * N);
    gsl_rng *r = sample_rng_new();
    assert_non_null(x);
    assert_non_null(r);
    for (int l = 0; l < NLAWS; l++) {
        dist_t d = s_law(l);
        for (int i = 0; i < N; i++) {
            sample_rng_seed_row(r, 7 + (uint64_t)l, (uint64_t)i);
            x[i] = dist_draw(&d, r);
        }
        s_check_sample(&d, x);
    }
    gsl_rng_free(r);
    free(x);
}

static void inverse_cdf_samples_match_the_cdf(void **state)
{
    (void)state;
    double *x = malloc(sizeof(double) * N);
    assert_non_null(x);
    for (int l = 0; l < NLAWS; l++) {
        dist_t d = s_law(l);
        /* a stratified uniform sample (the LHS path): (i + 1/2) / N, shuffled order does not matter */
        for (int i = 0; i < N; i++)
            x[i] = dist_quantile(&d, (i + 0.5) / N);
        s_check_sample(&d, x);
    }
    free(x);
}

static void lognormal_by_mean_and_sd(void **state)
{
    (void)state;
    dist_t d;
    double *x = malloc(sizeof(double) * N), m = 0, v = 0;
    gsl_rng *r = sample_rng_new();
    memset(&d, 0, sizeof d);
    d.type = DIST_LOGNORMAL;
    dist_lognormal_from_mean_sd(1560.0, 78.0, &d.p[0], &d.p[1]);
    assert_int_equal(dist_check(&d, NULL, 0), TS_OK);
    assert_near(dist_mean(&d), 1560.0, 1e-9);
    assert_near(dist_sd(&d), 78.0, 1e-9);
    for (int i = 0; i < N; i++) {
        sample_rng_seed_row(r, 3, (uint64_t)i);
        x[i] = dist_draw(&d, r);
        m += x[i];
    }
    m /= N;
    for (int i = 0; i < N; i++)
        v += (x[i] - m) * (x[i] - m);
    v /= N - 1;
    assert_true(fabs(m - 1560.0) < 4 * 78.0 / sqrt(N));
    assert_true(fabs(sqrt(v) - 78.0) < 4 * 78.0 / sqrt(2.0 * N) * 1.2);
    gsl_rng_free(r);
    free(x);
}

static void bad_parameters_are_named(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    dist_t d;
    memset(&d, 0, sizeof d);
    d.type = DIST_TRIANGULAR; d.p[0] = 1; d.p[1] = 7; d.p[2] = 5;
    assert_int_equal(dist_check(&d, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "mode"));
    d.type = DIST_GAMMA; d.p[0] = -1; d.p[1] = 1; d.p[2] = 0;
    assert_int_equal(dist_check(&d, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "shape"));
    d.type = DIST_BETA; d.p[0] = 1; d.p[1] = 1; d.p[2] = 3; d.p[3] = 3;
    assert_int_equal(dist_check(&d, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "lo must be below hi"));
    d.type = DIST_DISCRETE; d.n = 2; d.x[0] = 1; d.x[1] = 2; d.w[0] = 0; d.w[1] = 0;
    assert_int_equal(dist_check(&d, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "weights"));
    d.w[1] = -1;
    assert_int_equal(dist_check(&d, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "weights[1]"));
    d.type = DIST_HISTOGRAM; d.n = 2; d.x[0] = 0; d.x[1] = 2; d.x[2] = 1; d.w[0] = 1; d.w[1] = 1;
    assert_int_equal(dist_check(&d, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "edges must increase"));
    d.type = DIST_TRUNCNORMAL; d.p[0] = 0; d.p[1] = 1; d.p[2] = 40; d.p[3] = 50;
    assert_int_equal(dist_check(&d, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "tail"));
    assert_int_equal(dist_find("lognormal"), DIST_LOGNORMAL);
    assert_int_equal(dist_find("log-normal"), -1);
}

static void gauss_levels_follow_the_textbook(void **state)
{
    (void)state;
    double x[5], w[5];
    dist_t d = s_law(0); /* normal(10, 2): Gauss-Hermite, nodes 0, -+sqrt(3) sigma, weights 2/3, 1/6 */
    assert_int_equal(dist_gauss(&d, 3, x, w, NULL, 0), TS_OK);
    assert_near(x[0], 10 - 2 * sqrt(3.0), 1e-7);
    assert_near(x[1], 10, 1e-7);
    assert_near(x[2], 10 + 2 * sqrt(3.0), 1e-7);
    assert_near(w[0], 1.0 / 6, 1e-8);
    assert_near(w[1], 2.0 / 3, 1e-8);
    /* exponential(scale 1): 2-point Gauss-Laguerre, nodes 2 -+ sqrt 2, weights (2 +- sqrt 2)/4 */
    memset(&d, 0, sizeof d);
    d.type = DIST_EXPONENTIAL; d.p[0] = 1;
    assert_int_equal(dist_check(&d, NULL, 0), TS_OK);
    assert_int_equal(dist_gauss(&d, 2, x, w, NULL, 0), TS_OK);
    assert_near(x[0], 2 - sqrt(2.0), 1e-7);
    assert_near(x[1], 2 + sqrt(2.0), 1e-7);
    assert_near(w[0], (2 + sqrt(2.0)) / 4, 1e-7);
    /* uniform on [-1, 1]: Gauss-Legendre 3, nodes -+sqrt(3/5), weights 5/18, 8/18 */
    memset(&d, 0, sizeof d);
    d.type = DIST_UNIFORM; d.p[0] = 0; d.p[1] = 1;
    assert_int_equal(dist_gauss(&d, 3, x, w, NULL, 0), TS_OK);
    assert_near(x[2], sqrt(0.6), 1e-7);
    assert_near(w[0], 5.0 / 18, 1e-8);
    /* every law, 2..5 points: the rule integrates moments up to 2n - 1 */
    for (int l = 0; l < NLAWS; l++) {
        d = s_law(l);
        for (int n = 2; n <= 5; n++) {
            double mu = dist_mean(&d), sd = dist_sd(&d), s1 = 0, s2 = 0, sw = 0;
            char err[TS_ERRLEN];
            int rc = dist_gauss(&d, n, x, w, err, sizeof err);
            if (d.type == DIST_DISCRETE && n > d.n) {
                assert_int_equal(rc, TS_EINVAL);
                continue;
            }
            if (rc)
                fail_msg("%s, %d points: %s", dist_name(d.type), n, err);
            for (int i = 0; i < n; i++) {
                sw += w[i];
                s1 += w[i] * x[i];
                s2 += w[i] * (x[i] - mu) * (x[i] - mu);
                if (i)
                    assert_true(x[i] > x[i - 1]);
            }
            assert_near(sw, 1.0, 1e-9);
            assert_near(s1, mu, 1e-7 * sd);
            assert_near(s2, sd * sd, 1e-6 * sd * sd);
        }
    }
    d = s_law(11); /* 4 values, 4 levels: the values themselves */
    assert_int_equal(dist_gauss(&d, 4, x, w, NULL, 0), TS_OK);
    assert_near(x[2], 4, 0);
    assert_near(w[3], 0.4, 1e-15);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(variates_match_the_cdf),
        cmocka_unit_test(inverse_cdf_samples_match_the_cdf),
        cmocka_unit_test(lognormal_by_mean_and_sd),
        cmocka_unit_test(bad_parameters_are_named),
        cmocka_unit_test(gauss_levels_follow_the_textbook),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
