/* test_study_corr.c - correlated inputs: the Gaussian copula of mc (Pearson
 * r within 3 standard errors), Iman-Conover for lhs (rank correlations
 * within 0.02 at N = 1000, strata kept), the matrix form, and refusals (a
 * matrix that is not positive definite, wrong kinds, bad pairs). */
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

#include <gsl/gsl_sort.h>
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

static double *s_col(const study_t *s, int f)
{
    size_t np = study_model(s)->nparams, n = (size_t)study_nrows(s);
    double *in = malloc(sizeof(double) * np * n), *c = malloc(sizeof(double) * n);
    int p = study_get_design(s)->factors[f].param;
    assert_non_null(in);
    assert_non_null(c);
    assert_int_equal(study_rows(s, 0, n, in, NULL, 0), TS_OK);
    for (size_t i = 0; i < n; i++)
        c[i] = in[i * np + (size_t)p];
    free(in);
    return c;
}

static double s_pearson(const double *x, const double *y, size_t n)
{
    double mx = 0, my = 0, sxy = 0, sxx = 0, syy = 0;
    for (size_t i = 0; i < n; i++) {
        mx += x[i] / (double)n;
        my += y[i] / (double)n;
    }
    for (size_t i = 0; i < n; i++) {
        sxy += (x[i] - mx) * (y[i] - my);
        sxx += (x[i] - mx) * (x[i] - mx);
        syy += (y[i] - my) * (y[i] - my);
    }
    return sxy / sqrt(sxx * syy);
}

static double *s_ranks(const double *x, size_t n)
{
    size_t *p = malloc(n * sizeof *p);
    double *r = malloc(n * sizeof *r);
    gsl_sort_index(p, x, 1, n);
    for (size_t i = 0; i < n; i++)
        r[p[i]] = (double)i;
    free(p);
    return r;
}

static double s_spearman(const double *x, const double *y, size_t n)
{
    double *rx = s_ranks(x, n), *ry = s_ranks(y, n), r = s_pearson(rx, ry, n);
    free(rx);
    free(ry);
    return r;
}

#define N3 "[{\"name\":\"x1\",\"dist\":\"normal\",\"mean\":1,\"sigma\":2},{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":1}," \
           "{\"name\":\"x3\",\"dist\":\"normal\",\"mean\":5,\"sigma\":0.5}]"

static void mc_copula_gives_pearson_r_within_3_se(void **state)
{
    (void)state;
    study_t *s = s_parse("{\"name\":\"c\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":" N3
                         ",\"correlations\":[{\"a\":\"x1\",\"b\":\"x2\",\"r\":0.6},{\"a\":\"x3\",\"b\":\"x1\",\"r\":-0.3}],"
                         "\"design\":{\"samples\":20000,\"seed\":4}}");
    double *a = s_col(s, 0), *b = s_col(s, 1), *c = s_col(s, 2), n = 20000;
    double r12 = s_pearson(a, b, 20000), r13 = s_pearson(a, c, 20000), r23 = s_pearson(b, c, 20000);
    if (fabs(r12 - 0.6) > 3 * (1 - 0.36) / sqrt(n))
        fail_msg("r(x1, x2) = %g, asked 0.6", r12);
    if (fabs(r13 + 0.3) > 3 * (1 - 0.09) / sqrt(n))
        fail_msg("r(x1, x3) = %g, asked -0.3", r13);
    if (fabs(r23) > 3 / sqrt(n))
        fail_msg("r(x2, x3) = %g, asked 0", r23);
    assert_int_equal(study_ncorrelations(s), 2);
    free(a);
    free(b);
    free(c);
    study_destroy(&s);
}

static void an_identity_matrix_gives_the_uncorrelated_rows(void **state)
{
    (void)state;
    study_t *u = s_parse("{\"name\":\"c\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":" N3
                         ",\"design\":{\"samples\":500,\"seed\":9}}");
    study_t *c = s_parse("{\"name\":\"c\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":" N3
                         ",\"correlations\":{\"factors\":[\"x1\",\"x3\"],\"matrix\":[[1,0],[0,1]]},"
                         "\"design\":{\"samples\":500,\"seed\":9}}");
    for (int f = 0; f < 3; f++) {
        double *a = s_col(u, f), *b = s_col(c, f);
        for (int i = 0; i < 500; i++)
            assert_near(a[i], b[i], 1e-12 * (1 + fabs(a[i])));
        free(a);
        free(b);
    }
    study_destroy(&u);
    study_destroy(&c);
}

static void lhs_iman_conover_ranks_within_002(void **state)
{
    (void)state;
    study_t *s = s_parse(
        "{\"name\":\"c\",\"kind\":\"lhs\",\"model\":\"sumsq6\",\"factors\":["
        "{\"name\":\"x1\",\"dist\":\"gamma\",\"shape\":2,\"scale\":1},"
        "{\"name\":\"x2\",\"dist\":\"lognormal\",\"mean\":3,\"sd\":1},"
        "{\"name\":\"x3\",\"dist\":\"uniform\",\"lo\":0,\"hi\":1},"
        "{\"name\":\"x4\",\"dist\":\"triangular\",\"lo\":0,\"mode\":1,\"hi\":3}],"
        "\"correlations\":{\"factors\":[\"x1\",\"x2\",\"x3\"],\"matrix\":[[1,0.6,-0.4],[0.6,1,0.2],[-0.4,0.2,1]]},"
        "\"design\":{\"samples\":1000,\"seed\":2}}");
    const study_design *d = study_get_design(s);
    double *x[4], want[4][4] = { { 1, 0.6, -0.4, 0 }, { 0.6, 1, 0.2, 0 }, { -0.4, 0.2, 1, 0 }, { 0, 0, 0, 1 } };
    for (int f = 0; f < 4; f++)
        x[f] = s_col(s, f);
    for (int a = 0; a < 4; a++)
        for (int b = a + 1; b < 4; b++) {
            double rs = s_spearman(x[a], x[b], 1000);
            if (fabs(rs - want[a][b]) > 0.02)
                fail_msg("rank r(x%d, x%d) = %g, asked %g", a + 1, b + 1, rs, want[a][b]);
        }
    /* the strata still hold one sample each */
    for (int f = 0; f < 4; f++) {
        unsigned char seen[1000] = { 0 };
        for (int i = 0; i < 1000; i++) {
            int st = (int)floor(dist_cdf(&d->factors[f].law, x[f][i]) * 1000);
            assert_true(st >= 0 && st < 1000 && !seen[st]);
            seen[st] = 1;
        }
        free(x[f]);
    }
    study_destroy(&s);
}

static void bad_correlations_are_refused(void **state)
{
    (void)state;
    static const struct { const char *corr; const char *kind; const char *msg; } bad[] = {
        { "[{\"a\":\"x1\",\"b\":\"x2\",\"r\":0.9},{\"a\":\"x1\",\"b\":\"x3\",\"r\":0.9},{\"a\":\"x2\",\"b\":\"x3\",\"r\":-0.9}]",
          "mc", "correlations: the matrix is not positive definite (smallest eigenvalue -0.8): the correlations among x1, x2, x3 contradict each other" },
        { "{\"factors\":[\"x1\",\"x2\",\"x3\"],\"matrix\":[[1,0.9,0.9],[0.9,1,-0.9],[0.9,-0.9,1]]}",
          "lhs", "not positive definite" },
        { "[{\"a\":\"x1\",\"b\":\"x2\",\"r\":0.5}]", "oa", "correlations: correlated inputs need kind mc, lhs or qmc, not oa" },
        { "[{\"a\":\"x1\",\"b\":\"x2\",\"r\":0.5}]", "sobol", "(Sobol indices assume independent inputs)" },
        { "[{\"a\":\"x1\",\"b\":\"x9\",\"r\":0.5}]", "mc", "correlations[0].b: 'x9' is not one of the study's factors" },
        { "[{\"a\":\"x1\",\"b\":\"x2\",\"r\":1}]", "mc", "correlations[0].r must be a correlation strictly between -1 and 1 (got 1)" },
        { "[{\"a\":\"x1\",\"b\":\"x1\",\"r\":0.2}]", "mc", "correlations[0]: a factor's correlation with itself is 1" },
        { "[{\"a\":\"x1\",\"b\":\"x2\",\"r\":0.2},{\"a\":\"x2\",\"b\":\"x1\",\"r\":0.3}]", "mc",
          "correlations[1]: x2 and x1 are correlated twice" },
        { "[{\"a\":\"x1\",\"b\":\"x2\",\"rho\":0.2}]", "mc", "correlations[0].rho: unknown field" },
        { "{\"factors\":[\"x1\",\"x2\"],\"matrix\":[[1,0.5],[0.4,1]]}", "mc",
          "correlations.matrix[1][0]: the matrix must be symmetric (0.4 here, 0.5 at [0][1])" },
        { "{\"factors\":[\"x1\",\"x2\"],\"matrix\":[[2,0.5],[0.5,1]]}", "mc",
          "correlations.matrix[0][0]: the diagonal of a correlation matrix is 1 (got 2)" },
        { "{\"factors\":[\"x1\",\"x2\"],\"matrix\":[[1,1],[1,1]]}", "mc",
          "correlations.matrix[1][0] must be a correlation strictly between -1 and 1 (got 1)" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char spec[2048], err[TS_ERRLEN] = "";
        study_t *s = NULL;
        int oa = strcmp(bad[i].kind, "oa") == 0;
        snprintf(spec, sizeof spec, "{\"name\":\"c\",\"kind\":\"%s\",\"model\":\"sumsq6\",\"factors\":" N3
                 ",\"correlations\":%s,\"design\":%s}", bad[i].kind, bad[i].corr,
                 oa ? "{\"array\":\"L9\"}" : "{\"samples\":100}");
        if (study_parse(spec, strlen(spec), NULL, &s, err, sizeof err) != TS_EINVAL || !strstr(err, bad[i].msg))
            fail_msg("case %zu: got '%s', want '%s'", i, err, bad[i].msg);
        assert_null(s);
    }
}

static int s_fly(void *ctx, uint64_t first, size_t n, double *out, int *status)
{
    const study_t *s = ctx;
    const model_t *m = study_model(s);
    double *in = malloc(n * m->nparams * sizeof *in);
    if (!in || study_rows(s, first, n, in, NULL, 0)) {
        free(in);
        return TS_EINVAL;
    }
    for (size_t k = 0; k < n; k++)
        status[k] = m->run(in + k * m->nparams, out + k * m->noutputs);
    free(in);
    return TS_OK;
}

static void the_report_shows_sample_correlations_and_sensitivity(void **state)
{
    (void)state;
    study_t *s = s_parse("{\"name\":\"c\",\"kind\":\"lhs\",\"model\":\"sumsq6\",\"factors\":" N3
                         ",\"correlations\":[{\"a\":\"x1\",\"b\":\"x2\",\"r\":0.6}],"
                         "\"design\":{\"samples\":2000,\"seed\":4}}");
    cJSON *rep = NULL;
    const cJSON *x, *ic = NULL, *se = NULL;
    char err[TS_ERRLEN], *txt;
    assert_int_equal(report_build(s, NULL, s_fly, s, &rep, err, sizeof err), TS_OK);
    cJSON_ArrayForEach(x, cJSON_GetObjectItem(rep, "sections")) {
        const char *k = cJSON_GetObjectItem(x, "kind")->valuestring;
        if (strcmp(k, "input_correlations") == 0)
            ic = x;
        if (strcmp(k, "sensitivity") == 0)
            se = x;
    }
    assert_non_null(ic);
    assert_non_null(se);
    x = cJSON_GetArrayItem(cJSON_GetObjectItem(ic, "pairs"), 0);
    assert_string_equal(cJSON_GetObjectItem(x, "a")->valuestring, "x1");
    assert_true(fabs(cJSON_GetObjectItem(x, "spearman")->valuedouble - 0.6) < 0.02);
    assert_string_equal(cJSON_GetObjectItem(ic, "method")->valuestring, "iman-conover");
    /* f = x1^2 + x2^2 + x3^2 + ...: x3 (mean 5, sd 0.5) drives it most linearly,
     * x1 (mean 1, sd 2) next */
    x = cJSON_GetObjectItem(se, "factors");
    assert_int_equal(cJSON_GetArraySize(x), 3);
    assert_true(cJSON_GetObjectItem(se, "r2")->valuedouble > 0 && cJSON_GetObjectItem(se, "r2")->valuedouble < 1);
    txt = tables_render_string(rep);
    assert_non_null(txt);
    assert_non_null(strstr(txt, "Input correlations over 2000 rows (iman-conover)"));
    assert_non_null(strstr(txt, "Sensitivity of f over 2000 rows (R^2 of the linear fit "));
    assert_non_null(strstr(txt, "Factor                     Pearson  Spearman   Partial      PRCC       SRC"));
    free(txt);
    cJSON_Delete(rep);
    study_destroy(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(mc_copula_gives_pearson_r_within_3_se),
        cmocka_unit_test(an_identity_matrix_gives_the_uncorrelated_rows),
        cmocka_unit_test(lhs_iman_conover_ranks_within_002),
        cmocka_unit_test(bad_correlations_are_refused),
        cmocka_unit_test(the_report_shows_sample_correlations_and_sensitivity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
