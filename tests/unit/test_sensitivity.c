/* test_sensitivity.c - Sobol indices of the Ishigami function against
 * their analytic values (also with 1000 added), bootstrap intervals, the Taylor variance (and its
 * failure at a minimum, Sec. 2.2.3) and Table 4.8's one-at-a-time shares. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_rng.h>

#include "base/err.h"
#include "num/sensitivity.h"
#include "core/tables.h"

#define CLOSE(a, b, tol) assert_true(fabs((a) - (b)) <= (tol))

static double s_ishigami(const double *x)
{
    return sin(x[0]) + 7.0 * sin(x[1]) * sin(x[1]) + 0.1 * pow(x[2], 4) * sin(x[0]);
}

static void sobol_indices_of_ishigami(void **state)
{
    enum { N = 20000, K = 3 };
    double *a = malloc(N * K * sizeof *a), *b = malloc(N * K * sizeof *b);
    double *yA = malloc(N * sizeof *yA), *yB = malloc(N * sizeof *yB), *yAB = malloc(N * K * sizeof *yAB);
    const double s1[K] = { 0.3139, 0.4424, 0.0 }, st[K] = { 0.5576, 0.4424, 0.2437 };
    const char *names[K] = { "x1", "x2", "x3" };
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    sens_sobol *s = NULL;
    char err[TS_ERRLEN];
    cJSON *j;
    char *t;
    (void)state;
    gsl_rng_set(g, 11);
    for (int i = 0; i < N * K; i++) {
        a[i] = -M_PI + 2 * M_PI * gsl_rng_uniform(g);
        b[i] = -M_PI + 2 * M_PI * gsl_rng_uniform(g);
    }
    for (int r = 0; r < N; r++) {
        yA[r] = s_ishigami(a + r * K);
        yB[r] = s_ishigami(b + r * K);
        for (int i = 0; i < K; i++) {
            double x[K];
            memcpy(x, a + r * K, sizeof x);
            x[i] = b[r * K + i];
            yAB[i * N + r] = s_ishigami(x);
        }
    }
    assert_int_equal(sens_sobol_compute(yA, yB, yAB, N, K, 200, 5, 0.95, &s, err, sizeof err), TS_OK);
    for (int i = 0; i < K; i++) {
        CLOSE(s->s1[i], s1[i], 0.03);
        CLOSE(s->st[i], st[i], 0.03);
        assert_true(s->s1_lo[i] <= s->s1[i] && s->s1[i] <= s->s1_hi[i]);
        assert_true(s->st_lo[i] <= s->st[i] && s->st[i] <= s->st_hi[i]);
        assert_true(s->st_hi[i] - s->st_lo[i] < 0.1);
    }
    j = sens_sobol_json(s, names, "y");
    t = tables_render_string(j);
    assert_non_null(strstr(t, "Sobol indices of y"));
    free(t);
    cJSON_Delete(j);
    sens_sobol_destroy(&s);
    assert_null(s);
    /* refusals */
    for (int r = 0; r < N; r++)
        yA[r] = yB[r] = yAB[r] = yAB[N + r] = yAB[2 * N + r] = 1.0;
    assert_int_equal(sens_sobol_compute(yA, yB, yAB, N, K, 0, 5, 0.95, &s, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "V = 0"));
    yAB[N + 7] = NAN;
    assert_int_equal(sens_sobol_compute(yA, yB, yAB, N, K, 0, 5, 0.95, &s, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "mixed row 8 of factor 2"));
    assert_int_equal(sens_sobol_compute(yA, yB, yAB, 1, K, 0, 5, 0.95, &s, err, sizeof err), TS_EINVAL);
    gsl_rng_free(g);
    free(a);
    free(b);
    free(yA);
    free(yB);
    free(yAB);
}

/* Sobol indices are properties of the variance: a constant added to the
 * response (the landing latitude sits at ~33.6 deg, its sigma at 0.2)
 * must not move them. Ishigami + 1000 at N = 2000: the uncentred
 * first-order estimator gave errors of order 1000 sqrt(2 V ST / N) / V ~ 6. */
static void sobol_indices_do_not_depend_on_an_offset(void **state)
{
    enum { N = 2000, K = 3 };
    double *a = malloc(N * K * sizeof *a), *b = malloc(N * K * sizeof *b);
    double *y[2][3];
    const double s1[K] = { 0.3139, 0.4424, 0.0 }, st[K] = { 0.5576, 0.4424, 0.2437 };
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    sens_sobol *s[2] = { NULL, NULL };
    char err[TS_ERRLEN];
    (void)state;
    gsl_rng_set(g, 29);
    for (int i = 0; i < N * K; i++) {
        a[i] = -M_PI + 2 * M_PI * gsl_rng_uniform(g);
        b[i] = -M_PI + 2 * M_PI * gsl_rng_uniform(g);
    }
    for (int v = 0; v < 2; v++) {
        double c = v ? 1000.0 : 0.0;
        y[v][0] = malloc(N * sizeof(double));
        y[v][1] = malloc(N * sizeof(double));
        y[v][2] = malloc(N * K * sizeof(double));
        for (int r = 0; r < N; r++) {
            y[v][0][r] = c + s_ishigami(a + r * K);
            y[v][1][r] = c + s_ishigami(b + r * K);
            for (int i = 0; i < K; i++) {
                double x[K];
                memcpy(x, a + r * K, sizeof x);
                x[i] = b[r * K + i];
                y[v][2][i * N + r] = c + s_ishigami(x);
            }
        }
        assert_int_equal(sens_sobol_compute(y[v][0], y[v][1], y[v][2], N, K, 200, 5, 0.95, &s[v],
                                            err, sizeof err),
                         TS_OK);
    }
    for (int i = 0; i < K; i++) {
        /* the same indices and intervals, to rounding */
        CLOSE(s[1]->s1[i], s[0]->s1[i], 1e-9);
        CLOSE(s[1]->st[i], s[0]->st[i], 1e-9);
        CLOSE(s[1]->s1_lo[i], s[0]->s1_lo[i], 1e-9);
        CLOSE(s[1]->s1_hi[i], s[0]->s1_hi[i], 1e-9);
        /* and the analytic values within the sampling error: inside the
         * bootstrap interval widened by half its width, intervals narrow */
        for (int v = 0; v < 2; v++) {
            double w1 = s[v]->s1_hi[i] - s[v]->s1_lo[i], wt = s[v]->st_hi[i] - s[v]->st_lo[i];
            assert_true(w1 < 0.2 && wt < 0.2);
            assert_true(s1[i] >= s[v]->s1_lo[i] - w1 / 2 && s1[i] <= s[v]->s1_hi[i] + w1 / 2);
            assert_true(st[i] >= s[v]->st_lo[i] - wt / 2 && st[i] <= s[v]->st_hi[i] + wt / 2);
        }
    }
    for (int v = 0; v < 2; v++) {
        double sum = 0;
        for (int i = 0; i < K; i++)
            sum += s[v]->s1[i];
        CLOSE(sum, s1[0] + s1[1] + s1[2], 0.1);
        sens_sobol_destroy(&s[v]);
        for (int k = 0; k < 3; k++)
            free(y[v][k]);
    }
    gsl_rng_free(g);
    free(a);
    free(b);
}

static void taylor_variance_linear_and_at_a_minimum(void **state)
{
    /* F = 3 x1 - 2 x2, sigmas 1 and 2: var = 9 + 16 = 25 */
    const double yp[2] = { 3 * 0.1, -2 * 0.1 }, ym[2] = { -3 * 0.1, 2 * 0.1 };
    const double h[2] = { 0.1, 0.1 }, sg[2] = { 1, 2 };
    const char *names[2] = { "x1", "x2" };
    sens_taylor *t = NULL;
    cJSON *j;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(sens_taylor_compute(0, yp, ym, h, sg, 2, &t, err, sizeof err), TS_OK);
    CLOSE(t->var, 25, 1e-12);
    CLOSE(t->pct[0], 36, 1e-9);
    sens_taylor_destroy(&t);
    /* F = x1^2 + x2^2 at 0 (Sec. 2.2.3): every derivative is 0, so is the variance */
    {
        const double q[2] = { 0.01, 0.01 };
        assert_int_equal(sens_taylor_compute(0, q, q, h, sg, 2, &t, err, sizeof err), TS_OK);
        CLOSE(t->var, 0, 0);
        j = sens_taylor_json(t, names, "F");
        assert_non_null(cJSON_GetObjectItem(j, "note"));
        cJSON_Delete(j);
        sens_taylor_destroy(&t);
    }
    {
        const double hz[2] = { 0, 0.1 };
        assert_int_equal(sens_taylor_compute(0, yp, ym, hz, sg, 2, &t, err, sizeof err), TS_EINVAL);
        assert_non_null(strstr(err, "step must be > 0"));
    }
}

static void table48_one_at_a_time_shares(void **state)
{
    /* Table 4.8's SS_T (1000 flights each) and the all-at-once 48.66. The
     * report divides by 61.825, which its listed rows do not add up to
     * (they give 55.309); shares here are of the listed sum. */
    const char *names[8] = { "velocity", "latitude", "mass", "drag", "density", "altitude", "gamma", "other" };
    const double ss[8] = { 13.975, 3.366, 2.773, 0.814, 27.901, 2.902, 2.765, 0.813 };
    stats_acc acc[8], all;
    cJSON *j, *f;
    char *t, err[TS_ERRLEN];
    double sum = 0;
    (void)state;
    for (int i = 0; i < 8; i++) {
        stats_acc_init(&acc[i]);
        acc[i].n = 1000;
        acc[i].m2 = ss[i];
        sum += ss[i];
    }
    stats_acc_init(&all);
    all.n = 1000;
    all.m2 = 48.66;
    j = sens_oat_json(names, acc, 8, &all, "latitude", err, sizeof err);
    assert_non_null(j);
    CLOSE(cJSON_GetObjectItem(j, "sum_ss_t")->valuedouble, 55.309, 1e-9);
    f = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "factors"), 4);
    CLOSE(cJSON_GetObjectItem(f, "pct")->valuedouble, 100 * 27.901 / sum, 1e-9);
    assert_non_null(strstr(cJSON_GetObjectItem(j, "remark")->valuestring, "more than"));
    t = tables_render_string(j);
    assert_non_null(strstr(t, "density"));
    free(t);
    cJSON_Delete(j);
    acc[3].n = 1;
    assert_null(sens_oat_json(names, acc, 8, &all, "latitude", err, sizeof err));
    assert_non_null(strstr(err, "'drag'"));
    /* responses of 1e-200 .. 3e-200 per run, whose squared deviations
     * underflow, were refused as "every run has SS_T = 0"; of 1e200 ..
     * 3e200, whose SS_T overflow, printed shares of nan % */
    for (int v = 0; v < 2; v++) {
        for (int i = 0; i < 8; i++) {
            stats_acc_init(&acc[i]);
            for (int r = 0; r < 1000; r++)
                stats_acc_add(&acc[i], (v ? 1e200 : 1e-200) * (1 + (r + i) % 3));
        }
        assert_null(sens_oat_json(names, acc, 8, &all, "latitude", err, sizeof err));
        assert_string_equal(err, v ? "the one-at-a-time SS_T of factor 'velocity' overflows a double "
                                     "(values up to 3e+200): no shares; give the response in other "
                                     "units (scaled down)"
                                   : "the one-at-a-time SS_T underflow a double (factor 'velocity' has "
                                     "values up to 3e-200 that differ, but their squared deviations "
                                     "sum to 0): no shares; give the response in other units "
                                     "(scaled up)");
    }
}

/* Resamples of seed's generator drawn as sens_sobol_compute draws them
 * (n = 2 rows each): how many of nboot pick row 0 twice. */
static size_t s_both_row0(unsigned long seed, size_t nboot)
{
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    size_t zero = 0;
    gsl_rng_set(g, seed);
    for (size_t b = 0; b < nboot; b++) {
        unsigned long i = gsl_rng_uniform_int(g, 2), j = gsl_rng_uniform_int(g, 2);
        zero += i == 0 && j == 0;
    }
    gsl_rng_free(g);
    return zero;
}

/* Two base rows, yA = (0, 0), yB = (0, 1): a resample that draws row 0
 * twice has no variance, and its indices are left out of the intervals.
 * The table and the JSON count them (they were dropped unsaid), and when
 * fewer than 2 resamples are left, say the intervals cannot be estimated. */
static void sobol_resamples_without_variance_are_counted(void **state)
{
    const double yA[2] = { 0, 0 }, yB[2] = { 0, 1 }, yAB[2] = { 0, 1 };
    const char *names[1] = { "x" };
    sens_sobol *s = NULL;
    char err[TS_ERRLEN], want[160];
    (void)state;
    size_t zero = s_both_row0(5, 200);
    assert_true(zero > 0 && zero < 199);
    assert_int_equal(sens_sobol_compute(yA, yB, yAB, 2, 1, 200, 5, 0.95, &s, err, sizeof err), TS_OK);
    assert_int_equal(s->nboot_zero, zero);
    assert_true(isfinite(s->s1_lo[0]) && isfinite(s->st_hi[0]));
    cJSON *j = sens_sobol_json(s, names, "y");
    assert_int_equal((size_t)cJSON_GetObjectItem(j, "nboot_zero")->valuedouble, zero);
    assert_null(cJSON_GetObjectItem(j, "boot_why"));
    char *t = tables_render_string(j);
    snprintf(want, sizeof want, "\n  %zu of 200 resamples had zero variance and were left out of "
             "the intervals\n", zero);
    assert_non_null(strstr(t, want));
    free(t);
    cJSON_Delete(j);
    sens_sobol_destroy(&s);

    /* a seed whose 3 resamples all draw row 0 twice */
    unsigned long seed = 1;
    while (s_both_row0(seed, 3) != 3)
        seed++;
    assert_int_equal(sens_sobol_compute(yA, yB, yAB, 2, 1, 3, seed, 0.95, &s, err, sizeof err), TS_OK);
    assert_int_equal(s->nboot_zero, 3);
    assert_true(isnan(s->s1_lo[0]) && isnan(s->st_hi[0]));
    j = sens_sobol_json(s, names, "y");
    t = tables_render_string(j);
    assert_non_null(strstr(t, "  3 of 3 resamples had zero variance and were left out"));
    assert_non_null(strstr(t, "  the intervals cannot be estimated: all of the 3 resamples had "
                              "zero variance"));
    assert_non_null(strstr(cJSON_GetObjectItem(j, "boot_why")->valuestring, "cannot be estimated"));
    free(t);
    cJSON_Delete(j);
    sens_sobol_destroy(&s);
}

/* Taylor terms (dF/dx s)^2 past a double's range: derivatives of 1e200
 * printed "variance nan, sigma nan" and a term "nan"; derivatives of
 * 1e-200 (whose squares are 0) gave variance 0 and "every first
 * derivative is 0" beside derivatives of 1e-200. Both say which, and
 * the fix; nothing prints nan. */
static void taylor_terms_past_a_double_say_so(void **state)
{
    const double h[2] = { 0.01, 0.01 }, sigma[2] = { 0.3, 0.5 };
    const double scale[2] = { 1e200, 1e-200 };
    (void)state;
    for (int q = 0; q < 2; q++) {
        double yp[2] = { 1.01 * scale[q], 2.02 * scale[q] }, ym[2] = { 0.99 * scale[q], 1.98 * scale[q] };
        sens_taylor *t = NULL;
        const char *names[2] = { "x1", "x2" };
        assert_int_equal(sens_taylor_compute(1.5 * scale[q], yp, ym, h, sigma, 2, &t, NULL, 0), TS_OK);
        cJSON *j = sens_taylor_json(t, names, "y");
        char *txt = tables_render_string(j);
        assert_non_null(txt);
        assert_null(strstr(txt, "nan"));
        assert_null(strstr(txt, "every first derivative is 0"));
        assert_non_null(strstr(txt, q ? "underflow a double" : "overflow a double"));
        assert_non_null(strstr(txt, q ? "(scaled up)" : "(scaled down)"));
        assert_true(cJSON_IsNull(cJSON_GetObjectItem(j, "var")));
        free(txt);
        cJSON_Delete(j);
        sens_taylor_destroy(&t);
    }
}

/* Sobol indices are ratios of sums of squares, so a response in other
 * units has the same indices: Ishigami times 2^-700 (values to 3.6e-210,
 * squares that underflow) was refused with "the response does not vary
 * (V = 0)", times 2^700 (squares that overflow) gave V = inf and every
 * index 0. Scaled by a power of 2 (exact), both give the unscaled
 * indices and intervals bit for bit; V, past a double, is null and says
 * why. */
static void sobol_indices_at_any_magnitude(void **state)
{
    enum { N = 500, K = 3 };
    double *a = malloc(N * K * sizeof *a), *b = malloc(N * K * sizeof *b);
    double *y[3][3];
    const char *names[K] = { "x1", "x2", "x3" };
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    sens_sobol *s[3] = { NULL, NULL, NULL };
    char err[TS_ERRLEN];
    (void)state;
    gsl_rng_set(g, 31);
    for (int i = 0; i < N * K; i++) {
        a[i] = -M_PI + 2 * M_PI * gsl_rng_uniform(g);
        b[i] = -M_PI + 2 * M_PI * gsl_rng_uniform(g);
    }
    for (int v = 0; v < 3; v++) {
        int e = v == 0 ? 0 : v == 1 ? -700 : 700;
        y[v][0] = malloc(N * sizeof(double));
        y[v][1] = malloc(N * sizeof(double));
        y[v][2] = malloc(N * K * sizeof(double));
        for (int r = 0; r < N; r++) {
            y[v][0][r] = ldexp(s_ishigami(a + r * K), e);
            y[v][1][r] = ldexp(s_ishigami(b + r * K), e);
            for (int i = 0; i < K; i++) {
                double x[K];
                memcpy(x, a + r * K, sizeof x);
                x[i] = b[r * K + i];
                y[v][2][i * N + r] = ldexp(s_ishigami(x), e);
            }
        }
        int rc = sens_sobol_compute(y[v][0], y[v][1], y[v][2], N, K, 100, 5, 0.95, &s[v], err,
                                    sizeof err);
        if (rc)
            fail_msg("scale 2^%d: %s", e, err);
    }
    for (int v = 1; v < 3; v++) {
        for (int i = 0; i < K; i++) {
            assert_true(s[v]->s1[i] == s[0]->s1[i] && s[v]->st[i] == s[0]->st[i]);
            assert_true(s[v]->s1_lo[i] == s[0]->s1_lo[i] && s[v]->s1_hi[i] == s[0]->s1_hi[i]);
            assert_true(s[v]->st_lo[i] == s[0]->st_lo[i] && s[v]->st_hi[i] == s[0]->st_hi[i]);
        }
        assert_true(isnan(s[v]->var));
        cJSON *j = sens_sobol_json(s[v], names, "y");
        const cJSON *why = cJSON_GetObjectItem(j, "var_why");
        assert_true(cJSON_IsString(why));
        assert_non_null(strstr(why->valuestring, v == 1 ? "their squares underflow" : "their squares overflow"));
        assert_non_null(strstr(why->valuestring, v == 1 ? "(scaled up)" : "(scaled down)"));
        assert_true(cJSON_IsNull(cJSON_GetObjectItem(j, "var")));
        char *t = tables_render_string(j);
        assert_non_null(strstr(t, "V = -;"));
        assert_non_null(strstr(t, why->valuestring));
        free(t);
        cJSON_Delete(j);
    }
    assert_true(s[0]->var > 0 && isfinite(s[0]->var));
    for (int v = 0; v < 3; v++) {
        sens_sobol_destroy(&s[v]);
        for (int k = 0; k < 3; k++)
            free(y[v][k]);
    }
    gsl_rng_free(g);
    free(a);
    free(b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sobol_indices_of_ishigami),
        cmocka_unit_test(sobol_indices_do_not_depend_on_an_offset),
        cmocka_unit_test(sobol_resamples_without_variance_are_counted),
        cmocka_unit_test(taylor_variance_linear_and_at_a_minimum),
        cmocka_unit_test(taylor_terms_past_a_double_say_so),
        cmocka_unit_test(sobol_indices_at_any_magnitude),
        cmocka_unit_test(table48_one_at_a_time_shares),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
