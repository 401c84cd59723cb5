/* test_study_laws.c - the input laws inside studies: LHS strata hold for
 * non-uniform inputs, a lognormal given by mean and sd reproduces them in
 * an MC study, QMC through the inverse CDF, OA levels by Gauss quadrature
 * with their weights, and the weighted mean of an L27 against a large
 * Monte Carlo run (and in the report). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "num/dist.h"
#include "core/report.h"
#include "core/study.h"
#include "core/tables.h"
#include "tests/unit/near.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static study_t *s_parse(const char *json)
{
    study_t *s = NULL;
    char err[TS_ERRLEN];
    if (study_parse(json, strlen(json), NULL, &s, err, sizeof err))
        fail_msg("study_parse: %s", err);
    return s;
}

static double *s_rows(const study_t *s)
{
    size_t np = study_model(s)->nparams;
    uint64_t n = study_nrows(s);
    double *in = malloc(sizeof(double) * np * n);
    char err[TS_ERRLEN];
    assert_non_null(in);
    if (study_rows(s, 0, n, in, err, sizeof err))
        fail_msg("study_rows: %s", err);
    return in;
}

/* six laws on sumsq6's x1..x6 */
#define LAWS6 "[{\"name\":\"x1\",\"dist\":\"lognormal\",\"mean\":2,\"sd\":0.5}," \
    "{\"name\":\"x2\",\"dist\":\"gamma\",\"shape\":3,\"scale\":0.5}," \
    "{\"name\":\"x3\",\"dist\":\"weibull\",\"shape\":1.5,\"scale\":2}," \
    "{\"name\":\"x4\",\"dist\":\"beta\",\"alpha\":2,\"beta\":5,\"lo\":-1,\"hi\":3}," \
    "{\"name\":\"x5\",\"dist\":\"triangular\",\"lo\":0,\"mode\":1,\"hi\":4}," \
    "{\"name\":\"x6\",\"dist\":\"histogram\",\"edges\":[0,1,2,5],\"counts\":[2,5,1]}]"

static void lhs_strata_hold_for_non_uniform_inputs(void **state)
{
    (void)state;
    study_t *s = s_parse("{\"name\":\"l\",\"kind\":\"lhs\",\"model\":\"sumsq6\",\"factors\":" LAWS6
                         ",\"design\":{\"samples\":1000,\"seed\":5}}");
    const study_design *d = study_get_design(s);
    double *in = s_rows(s);
    size_t np = study_model(s)->nparams;
    for (size_t f = 0; f < d->nfactors; f++) {
        unsigned char seen[1000] = { 0 };
        for (int i = 0; i < 1000; i++) {
            double u = dist_cdf(&d->factors[f].law, in[(size_t)i * np + (size_t)d->factors[f].param]);
            int st = (int)floor(u * 1000.0);
            assert_true(st >= 0 && st < 1000);
            if (seen[st])
                fail_msg("%s: stratum %d holds two samples", d->factors[f].name, st);
            seen[st] = 1;
        }
    }
    free(in);
    study_destroy(&s);
}

static void mc_lognormal_by_mean_and_sd_reproduces_them(void **state)
{
    (void)state;
    const char *specs[2] = {
        "{\"name\":\"m\",\"kind\":\"mc\",\"factors\":[{\"name\":\"mass\",\"dist\":\"lognormal\",\"sd\":78}],"
        "\"design\":{\"samples\":40000,\"seed\":2}}",
        "{\"name\":\"m\",\"kind\":\"mc\",\"factors\":[{\"name\":\"mass\",\"dist\":\"lognormal\",\"mean\":1560,"
        "\"sd_pct\":5}],\"design\":{\"samples\":40000,\"seed\":3}}",
    };
    for (int k = 0; k < 2; k++) {
        study_t *s = s_parse(specs[k]);
        const study_factor *x = &study_get_design(s)->factors[0];
        double *in = s_rows(s), m = 0, v = 0, m4 = 0;
        size_t np = study_model(s)->nparams;
        int n = 40000;
        assert_near(x->mean, 1560.0, 1e-9);
        assert_near(x->spread, 78.0, 1e-9);
        for (int i = 0; i < n; i++)
            m += in[(size_t)i * np + (size_t)x->param] / n;
        for (int i = 0; i < n; i++) {
            double e = in[(size_t)i * np + (size_t)x->param] - m;
            v += e * e / (n - 1);
            m4 += e * e * e * e / n;
        }
        assert_true(fabs(m - 1560.0) < 4 * 78.0 / sqrt(n));
        assert_true(fabs(v - 78.0 * 78.0) < 4 * sqrt((m4 - v * v) / n));
        free(in);
        study_destroy(&s);
    }
}

static void qmc_follows_the_inverse_cdf(void **state)
{
    (void)state;
    study_t *s = s_parse("{\"name\":\"q\",\"kind\":\"qmc\",\"model\":\"sumsq6\",\"factors\":" LAWS6
                         ",\"design\":{\"samples\":4096}}");
    const study_design *d = study_get_design(s);
    double *in = s_rows(s);
    size_t np = study_model(s)->nparams;
    for (size_t f = 0; f < d->nfactors; f++) {
        const study_factor *x = &d->factors[f];
        double m = 0;
        for (int i = 0; i < 4096; i++)
            m += in[(size_t)i * np + (size_t)x->param] / 4096.0;
        /* quasi-random points: far inside the Monte Carlo error */
        if (fabs(m - x->mean) > 0.5 * x->spread / sqrt(4096.0))
            fail_msg("%s: qmc mean %g, law %g", x->name, m, x->mean);
    }
    free(in);
    study_destroy(&s);
}

static void oa_levels_are_gauss_points_with_weights(void **state)
{
    (void)state;
    study_t *s = s_parse("{\"name\":\"o\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":" LAWS6
                         ",\"design\":{\"array\":\"L27\"}}");
    const study_design *d = study_get_design(s);
    double x[3], w[3];
    for (size_t f = 0; f < d->nfactors; f++) {
        const study_factor *fa = &d->factors[f];
        assert_int_equal(fa->nlevels, 3);
        assert_int_equal(dist_gauss(&fa->law, 3, x, w, NULL, 0), TS_OK);
        for (int l = 0; l < 3; l++) {
            assert_near(fa->levels[l], x[l], 0);
            assert_near(fa->weights[l], w[l], 0);
        }
    }
    study_destroy(&s);
    /* a 2-level array: 2-point rules */
    s = s_parse("{\"name\":\"o\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":" LAWS6
                ",\"design\":{\"array\":\"L8\"}}");
    assert_int_equal(study_get_design(s)->factors[0].nlevels, 2);
    assert_true(study_get_design(s)->factors[1].weights[0] > 0.5); /* gamma: the heavier lower point */
    study_destroy(&s);
}

static double s_f(const double *row) /* sumsq6 */
{
    double f = 0;
    for (int i = 0; i < 6; i++)
        f += row[i] * row[i];
    return f;
}

static void weighted_mean_matches_a_large_monte_carlo_run(void **state)
{
    (void)state;
    study_t *oa = s_parse("{\"name\":\"o\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":" LAWS6
                          ",\"design\":{\"array\":\"L27\"}}");
    study_t *mc = s_parse("{\"name\":\"m\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":" LAWS6
                          ",\"design\":{\"samples\":200000,\"seed\":11}}");
    const study_design *d = study_get_design(oa);
    double *in = s_rows(oa), y[27], wm, plain = 0, exact = 0, m = 0, v = 0, se;
    double *min = s_rows(mc);
    int n = 200000;
    for (int r = 0; r < 27; r++) {
        y[r] = s_f(in + (size_t)r * 6);
        plain += y[r] / 27;
    }
    assert_int_equal(study_weighted_mean(oa, y, &wm, NULL, 0), TS_OK);
    for (size_t f = 0; f < 6; f++)
        exact += d->factors[f].spread * d->factors[f].spread + d->factors[f].mean * d->factors[f].mean;
    for (int i = 0; i < n; i++)
        m += s_f(min + (size_t)i * 6) / n;
    for (int i = 0; i < n; i++) {
        double e = s_f(min + (size_t)i * 6) - m;
        v += e * e / (n - 1);
    }
    se = sqrt(v / n);
    /* the 3-point rule integrates x^2 exactly, and f is additive */
    assert_near(wm, exact, 1e-6 * exact);
    if (fabs(wm - m) > 4 * se)
        fail_msg("weighted mean %.8g, Monte Carlo %.8g (se %.3g)", wm, m, se);
    /* the unweighted mean of the same rows is far off */
    assert_true(fabs(plain - m) > 20 * se);
    free(in);
    free(min);
    study_destroy(&oa);
    study_destroy(&mc);
}

static int s_fly(void *ctx, uint64_t first, size_t n, double *out, int *status)
{
    const study_t *s = ctx;
    double in[6 * 27];
    if (n > 27 || study_rows(s, first, n, in, NULL, 0))
        return TS_EINVAL;
    for (size_t k = 0; k < n; k++) {
        out[k] = s_f(in + k * 6);
        status[k] = 0;
    }
    return TS_OK;
}

static void the_report_shows_the_weighted_mean(void **state)
{
    (void)state;
    study_t *s = s_parse("{\"name\":\"o\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":" LAWS6
                         ",\"design\":{\"array\":\"L27\"},\"analysis\":{\"weighted_mean\":true}}");
    cJSON *rep = NULL;
    const cJSON *x;
    char err[TS_ERRLEN], *txt;
    int found = 0;
    assert_int_equal(report_build(s, NULL, s_fly, s, &rep, err, sizeof err), TS_OK);
    cJSON_ArrayForEach(x, cJSON_GetObjectItem(rep, "sections"))
        if (strcmp(cJSON_GetObjectItem(x, "kind")->valuestring, "weighted_mean") == 0) {
            found = 1;
            assert_true(cJSON_GetObjectItem(x, "mean")->valuedouble <
                        cJSON_GetObjectItem(x, "unweighted_mean")->valuedouble);
        }
    assert_true(found);
    txt = tables_render_string(rep);
    assert_non_null(txt);
    assert_non_null(strstr(txt, "Probability-weighted mean of f over 27 runs: "));
    free(txt);
    cJSON_Delete(rep);
    study_destroy(&s);
    /* refused where there are no level weights */
    const char *bad = "{\"name\":\"m\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":" LAWS6
                      ",\"design\":{\"samples\":10},\"analysis\":{\"weighted_mean\":true}}";
    assert_int_equal(study_parse(bad, strlen(bad), NULL, &s, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "analysis.weighted_mean: the probability-weighted mean needs an array "
                                "kind, oa or robust"));
}

/* x2..x6 of LAWS6 as the noise of a robust study */
#define NOISE5 "[{\"name\":\"x2\",\"dist\":\"gamma\",\"shape\":3,\"scale\":0.5}," \
    "{\"name\":\"x3\",\"dist\":\"weibull\",\"shape\":1.5,\"scale\":2}," \
    "{\"name\":\"x4\",\"dist\":\"beta\",\"alpha\":2,\"beta\":5,\"lo\":-1,\"hi\":3}," \
    "{\"name\":\"x5\",\"dist\":\"triangular\",\"lo\":0,\"mode\":1,\"hi\":4}," \
    "{\"name\":\"x6\",\"dist\":\"histogram\",\"edges\":[0,1,2,5],\"counts\":[2,5,1]}]"

static int s_fly_many(void *ctx, uint64_t first, size_t n, double *out, int *status)
{
    const study_t *s = ctx;
    double in[6];
    for (size_t k = 0; k < n; k++) {
        if (study_rows(s, first + k, 1, in, NULL, 0))
            return TS_EINVAL;
        out[k] = s_f(in);
        status[k] = 0;
    }
    return TS_OK;
}

/* A robust study (control x1 on an L9, skewed noise x2..x6 on an L27):
 * at each inner row the weighted mean over the outer array is exactly
 * x1^2 + sum E[x_f^2] (the 3-point rule integrates x^2 and f is additive),
 * the plain mean of the 27 outer rows is not. */
static void robust_weighted_mean_is_exact_at_each_inner_row(void **state)
{
    (void)state;
    study_t *s = s_parse("{\"name\":\"r\",\"kind\":\"robust\",\"model\":\"sumsq6\","
                         "\"inner\":{\"array\":\"L9\",\"columns\":[1],\"factors\":["
                         "{\"name\":\"x1\",\"levels\":[0,1,2]}]},\"factors\":" NOISE5 ","
                         "\"design\":{\"array\":\"L27\"},\"analysis\":{\"weighted_mean\":true}}");
    const study_design *o = study_get_design(s), *in = study_get_inner(s);
    cJSON *rep = NULL;
    const cJSON *x, *wm = NULL, *r;
    char err[TS_ERRLEN], *txt;
    double e2 = 0;
    int i = 0;
    for (size_t f = 0; f < o->nfactors; f++)
        e2 += o->factors[f].spread * o->factors[f].spread + o->factors[f].mean * o->factors[f].mean;
    assert_int_equal(report_build(s, NULL, s_fly_many, s, &rep, err, sizeof err), TS_OK);
    cJSON_ArrayForEach(x, cJSON_GetObjectItem(rep, "sections"))
        if (strcmp(cJSON_GetObjectItem(x, "kind")->valuestring, "weighted_mean") == 0)
            wm = x;
    assert_non_null(wm);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(wm, "rows")), 9);
    cJSON_ArrayForEach(r, cJSON_GetObjectItem(wm, "rows")) {
        int lv;
        double x1, exact, got = cJSON_GetObjectItem(r, "mean")->valuedouble;
        study_row_inner_levels(s, (uint64_t)i, &lv, NULL, 0);
        x1 = in->factors[0].levels[lv];
        exact = x1 * x1 + e2;
        assert_near(got, exact, 1e-6 * exact);
        assert_true(fabs(cJSON_GetObjectItem(r, "unweighted_mean")->valuedouble - exact) > 0.1 * exact);
        i++;
    }
    txt = tables_render_string(rep);
    assert_non_null(txt);
    assert_non_null(strstr(txt, "Probability-weighted mean of f at each inner row"));
    free(txt);
    cJSON_Delete(rep);
    /* a verification point's run (an oa study of the outer array) keeps it */
    {
        int lv[1] = { 2 };
        study_t *v = NULL;
        txt = NULL;
        assert_int_equal(study_robust_point_spec(s, lv, 0, NULL, NULL, &txt, NULL, 0), TS_OK);
        assert_int_equal(study_parse(txt, strlen(txt), NULL, &v, NULL, 0), TS_OK);
        assert_true(study_get_analysis(v)->weighted_mean);
        study_destroy(&v);
        free(txt);
    }
    study_destroy(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lhs_strata_hold_for_non_uniform_inputs),
        cmocka_unit_test(mc_lognormal_by_mean_and_sd_reproduces_them),
        cmocka_unit_test(qmc_follows_the_inverse_cdf),
        cmocka_unit_test(oa_levels_are_gauss_points_with_weights),
        cmocka_unit_test(weighted_mean_matches_a_large_monte_carlo_run),
        cmocka_unit_test(the_report_shows_the_weighted_mean),
        cmocka_unit_test(robust_weighted_mean_is_exact_at_each_inner_row),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
