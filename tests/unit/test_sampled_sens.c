/* test_sampled_sens.c - the sensitivity section of a sampled study's
 * report (core/report_sampled.c) against num/corrsens.h on the rows each
 * response has: responses with the same rows (each factor ranked once for
 * all), a response with rows of its own (a NaN here and there), failed
 * rows, ties, a constant response; the first-rows rule
 * (analysis.sensitivity_rows) and its refusals. Rows are made in-process:
 * the inputs from study_rows, the outputs a function of them. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/err.h"
#include "core/report.h"
#include "core/tables.h"
#include "num/corrsens.h"
#include "tests/unit/near.h"

#define K 4
#define NR 4

typedef struct {
    const study_t *s;
    int lon_holes;   /* longitude NaN on every 13th row */
} rows_ctx;

/* response i of row r (x its factors), NaN where it has none */
static double s_y(const rows_ctx *c, int i, uint64_t r, const double *x)
{
    double e = sin(0.7 * (double)r) * 0.1; /* a deterministic noise */
    switch (i) {
    case 0: return 2 * x[0] - x[1] / 100 + 0.5 * x[2] * x[2] + e;
    case 1: return c->lon_holes && r % 13 == 0 ? NAN : x[3] - 3 * x[0] + e;
    case 2: return round(4 * x[0]); /* ties */
    default: return 7.0;            /* constant */
    }
}

static int s_failed(uint64_t r) { return r % 97 == 5; }

/* the factors of rows first.. into x[n * K] */
static void s_factors(const study_t *s, uint64_t first, size_t n, double *x)
{
    const model_t *m = study_model(s);
    const study_design *d = study_get_design(s);
    double *in = malloc(n * m->nparams * sizeof *in);
    assert_non_null(in);
    assert_int_equal(study_rows(s, first, n, in, NULL, 0), TS_OK);
    for (size_t i = 0; i < n; i++)
        for (size_t f = 0; f < K; f++)
            x[i * K + f] = in[i * m->nparams + (size_t)d->factors[f].param];
    free(in);
}

static int s_rows(void *vc, uint64_t first, size_t n, double *out, int *status)
{
    rows_ctx *c = vc;
    const model_t *m = study_model(c->s);
    double *x = malloc(n * K * sizeof *x);
    if (!x)
        return TS_ENOMEM;
    s_factors(c->s, first, n, x);
    for (size_t i = 0; i < n; i++) {
        for (size_t j = 0; j < m->noutputs; j++)
            out[i * m->noutputs + j] = 1e300; /* not a response: never read */
        status[i] = s_failed(first + i) ? -1 : 0;
        for (int r = 0; r < NR; r++)
            out[i * m->noutputs + (size_t)study_response_index(c->s, (size_t)r)] =
                s_y(c, r, first + i, x + i * K);
    }
    free(x);
    return TS_OK;
}

static study_t *s_study(int samples, const char *analysis, char *err)
{
    char spec[2048];
    study_t *s = NULL;
    snprintf(spec, sizeof spec,
             "{\"name\":\"sens\",\"kind\":\"mc\",\"model\":\"lifesat\","
             "\"factors\":[{\"name\":\"density\",\"dist\":\"normal\",\"three_sigma_pct\":30},"
             "{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance_pct\":5},"
             "{\"name\":\"drag\",\"dist\":\"normal\",\"three_sigma_pct\":5},"
             "{\"name\":\"velocity\",\"dist\":\"normal\",\"three_sigma_pct\":2}],"
             "\"design\":{\"samples\":%d,\"seed\":3},"
             "\"responses\":[\"latitude\",\"longitude\",\"peak_accel\",\"peak_dynamic_pressure\"]%s%s}",
             samples, analysis ? ",\"analysis\":" : "", analysis ? analysis : "");
    if (study_parse(spec, strlen(spec), NULL, &s, err, TS_ERRLEN))
        return NULL;
    return s;
}

static const cJSON *s_sens(const cJSON *rep, const char *response)
{
    const cJSON *x;
    cJSON_ArrayForEach(x, cJSON_GetObjectItem(rep, "sections")) {
        const cJSON *k = cJSON_GetObjectItem(x, "kind"), *r = cJSON_GetObjectItem(x, "response");
        if (cJSON_IsString(k) && strcmp(k->valuestring, "sensitivity") == 0 && cJSON_IsString(r) &&
            strcmp(r->valuestring, response) == 0)
            return x;
    }
    return NULL;
}

static int s_has_note(const cJSON *rep, const char *part)
{
    const cJSON *n;
    cJSON_ArrayForEach(n, cJSON_GetObjectItem(rep, "notes"))
        if (cJSON_IsString(n) && strstr(n->valuestring, part))
            return 1;
    return 0;
}

static double s_num(const cJSON *o, const char *k)
{
    const cJSON *v = cJSON_GetObjectItem(o, k);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* the report's figures of response i = corrsens_compute on the rows among
 * the first `used` that have it */
static void s_check(const rows_ctx *c, const cJSON *rep, int i, size_t used)
{
    const char *name = study_response(c->s, (size_t)i);
    const cJSON *sec = s_sens(rep, name), *f;
    double *x = malloc(used * K * sizeof *x), *xs = malloc(used * K * sizeof *xs), *ys = malloc(used * sizeof *ys);
    size_t nn = 0, j = 0;
    corrsens *cs = NULL;
    char err[TS_ERRLEN];
    assert_true(x && xs && ys);
    assert_non_null(sec);
    s_factors(c->s, 0, used, x);
    for (size_t r = 0; r < used; r++) {
        double y = s_y(c, i, r, x + r * K);
        if (s_failed(r) || !isfinite(y))
            continue;
        memcpy(xs + nn * K, x + r * K, K * sizeof *xs);
        ys[nn++] = y;
    }
    assert_int_equal(corrsens_compute(xs, ys, nn, K, &cs, err, sizeof err), TS_OK);
    assert_near(s_num(sec, "n"), (double)nn, 0);
    assert_near(s_num(sec, "rows_read"), (double)used, 0);
    assert_near(s_num(sec, "rows_of"), (double)study_nrows(c->s), 0);
    assert_near(s_num(sec, "r2"), cs->r2, 1e-14);
    assert_near(s_num(sec, "r2_rank"), cs->r2_rank, 1e-14);
    cJSON_ArrayForEach(f, cJSON_GetObjectItem(sec, "factors")) {
        assert_near(s_num(f, "pearson"), cs->pearson[j], 1e-14);
        assert_near(s_num(f, "spearman"), cs->spearman[j], 1e-14);
        assert_near(s_num(f, "partial"), cs->partial[j], 1e-14);
        assert_near(s_num(f, "partial_rank"), cs->partial_rank[j], 1e-14);
        assert_near(s_num(f, "src"), cs->src[j], 1e-14);
        j++;
    }
    assert_int_equal(j, K);
    corrsens_destroy(&cs);
    free(x);
    free(xs);
    free(ys);
}

static cJSON *s_report(rows_ctx *c)
{
    cJSON *rep = NULL;
    char err[TS_ERRLEN];
    if (report_build(c->s, NULL, s_rows, c, &rep, err, sizeof err))
        fail_msg("report_build: %s", err);
    return rep;
}

static void responses_with_the_same_rows(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    study_t *s = s_study(3000, NULL, err);
    rows_ctx c = { s, 0 };
    assert_non_null(s);
    cJSON *rep = s_report(&c);
    for (int i = 0; i < 3; i++)
        s_check(&c, rep, i, 3000);
    assert_null(s_sens(rep, "peak_dynamic_pressure"));
    assert_true(s_has_note(rep, "sensitivity of peak_dynamic_pressure is unavailable: the response is constant"));
    assert_false(s_has_note(rep, "first"));
    cJSON_Delete(rep);
    study_destroy(&s);
}

static void a_response_with_rows_of_its_own(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    study_t *s = s_study(3000, NULL, err);
    rows_ctx c = { s, 1 };
    assert_non_null(s);
    cJSON *rep = s_report(&c);
    for (int i = 0; i < 3; i++)
        s_check(&c, rep, i, 3000);
    assert_true(s_sens(rep, "longitude") && s_num(s_sens(rep, "longitude"), "n") <
                                                s_num(s_sens(rep, "latitude"), "n"));
    cJSON_Delete(rep);
    study_destroy(&s);
}

static void the_first_rows_when_asked(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    study_t *s = s_study(3000, "{\"sensitivity_rows\": 1000}", err);
    rows_ctx c = { s, 1 };
    assert_non_null(s);
    assert_int_equal(study_sensitivity_rows(s), 1000);
    cJSON *rep = s_report(&c);
    for (int i = 0; i < 3; i++)
        s_check(&c, rep, i, 1000);
    assert_true(s_has_note(rep, "sensitivity over the first 1000 of 3000 rows"));
    {
        char *t = tables_render_string(s_sens(rep, "latitude"));
        assert_non_null(t);
        if (!strstr(t, "Sensitivity of latitude over 989 rows of the first 1000 of 3000 ("))
            fail_msg("%s", t);
        free(t);
    }
    cJSON_Delete(rep);
    study_destroy(&s);
    /* every row: 0 or "all"; the default takes 10^6 */
    assert_non_null(s = s_study(3000, "{\"sensitivity_rows\": 0}", err));
    assert_int_equal(study_sensitivity_rows(s), 3000);
    study_destroy(&s);
    assert_non_null(s = s_study(3000, "{\"sensitivity_rows\": \"all\"}", err));
    assert_int_equal(study_sensitivity_rows(s), 3000);
    study_destroy(&s);
    assert_non_null(s = s_study(2000000, NULL, err));
    assert_int_equal(study_sensitivity_rows(s), STUDY_SENS_ROWS_DEFAULT);
    study_destroy(&s);
    assert_non_null(s = s_study(2000000, "{\"sensitivity_rows\": \"all\"}", err));
    assert_int_equal(study_sensitivity_rows(s), 2000000);
    study_destroy(&s);
}

static void bad_sensitivity_rows_are_refused(void **state)
{
    (void)state;
    static const char *const bad[] = { "2", "-1", "1.5", "\"most\"", "true", "5e9" };
    char err[TS_ERRLEN];
    study_t *s = NULL;
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        char an[64];
        snprintf(an, sizeof an, "{\"sensitivity_rows\": %s}", bad[i]);
        assert_null(s_study(3000, an, err));
        if (!strstr(err, "analysis.sensitivity_rows must be a number of rows from 3 to") ||
            !strstr(err, "\"all\" for every row"))
            fail_msg("%s: %s", bad[i], err);
    }
    const char *oa = "{\"name\":\"o\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\","
                     "\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"array\":\"L4\"},"
                     "\"analysis\":{\"sensitivity_rows\":100}}";
    assert_int_not_equal(study_parse(oa, strlen(oa), NULL, &s, err, sizeof err), TS_OK);
    assert_non_null(strstr(err, "analysis.sensitivity_rows: the sensitivity section belongs to the sampled kinds"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(responses_with_the_same_rows),
        cmocka_unit_test(a_response_with_rows_of_its_own),
        cmocka_unit_test(the_first_rows_when_asked),
        cmocka_unit_test(bad_sensitivity_rows_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
