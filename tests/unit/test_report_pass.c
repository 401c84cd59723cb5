/* test_report_pass.c - a sampled study's report reads its rows once
 * (core/report.c, core/report_acc.c, core/report_sampled.c): with the
 * streaming accumulators given, report_build asks the row source for each
 * row once (the percentiles' pass), the sensitivity's leading rows being
 * kept from that pass, and its input correlations and sensitivity
 * sections are those report_int_sampled makes reading the rows itself:
 * with failed rows and a response with holes (NaN), and with the
 * sensitivity over fewer rows than the study has. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "base/err.h"
#include "core/report.h"
#include "core/report_int.h"

typedef struct {
    const study_t *s;
    uint64_t asked; /* rows asked for */
} rows_ctx;

/* outputs a function of the row number and its inputs; every 97th row
 * failed, longitude NaN on every 13th */
static int s_rows(void *vc, uint64_t first, size_t n, double *out, int *status)
{
    rows_ctx *c = vc;
    const model_t *m = study_model(c->s);
    double *in = malloc(n * m->nparams * sizeof *in);
    if (!in || study_rows(c->s, first, n, in, NULL, 0)) {
        free(in);
        return TS_EIO;
    }
    c->asked += n;
    for (size_t i = 0; i < n; i++) {
        uint64_t r = first + i;
        const double *x = in + i * m->nparams;
        for (size_t j = 0; j < m->noutputs; j++)
            out[i * m->noutputs + j] = x[j % m->nparams] * (double)(j + 1) + sin(0.3 * (double)r);
        out[i * m->noutputs + (size_t)model_output_index(m, "longitude")] =
            r % 13 == 0 ? NAN : x[0] - 0.01 * x[1] + 0.1 * sin(0.7 * (double)r);
        status[i] = r % 97 == 5 ? -1 : 0;
    }
    free(in);
    return TS_OK;
}

static study_t *s_study(int samples, const char *analysis)
{
    char spec[2048], err[TS_ERRLEN];
    study_t *s = NULL;
    snprintf(spec, sizeof spec,
             "{\"name\":\"pass\",\"kind\":\"mc\",\"model\":\"lifesat\","
             "\"factors\":[{\"name\":\"density\",\"dist\":\"normal\",\"three_sigma_pct\":30},"
             "{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance_pct\":5},"
             "{\"name\":\"drag\",\"dist\":\"normal\",\"three_sigma_pct\":5},"
             "{\"name\":\"velocity\",\"dist\":\"normal\",\"three_sigma_pct\":2}],"
             "\"correlations\":[{\"a\":\"density\",\"b\":\"drag\",\"r\":0.5}],"
             "\"design\":{\"samples\":%d,\"seed\":7},"
             "\"responses\":[\"latitude\",\"longitude\",\"peak_accel\"]%s%s}",
             samples, analysis ? ",\"analysis\":" : "", analysis ? analysis : "");
    if (study_parse(spec, strlen(spec), NULL, &s, err, sizeof err))
        fail_msg("study_parse: %s", err);
    return s;
}

static void s_check(int samples, const char *analysis, uint64_t sens_rows)
{
    study_t *s = s_study(samples, analysis);
    const model_t *m = study_model(s);
    char err[TS_ERRLEN];
    rows_ctx c = { s, 0 };
    report_acc *acc = report_acc_new(s, err, sizeof err);
    assert_non_null(acc);
    /* the accumulators fed as rows arrive (here: in order, 1000 at a time) */
    double *out = malloc(1000 * m->noutputs * sizeof *out);
    int *st = malloc(1000 * sizeof *st);
    assert_non_null(out);
    assert_non_null(st);
    for (uint64_t r = 0; r < (uint64_t)samples; r += 1000) {
        size_t n = samples - r < 1000 ? (size_t)(samples - r) : 1000;
        assert_int_equal(s_rows(&c, r, n, out, st), TS_OK);
        assert_int_equal(report_acc_add_rows(acc, r, n, out, m->noutputs, st), TS_OK);
    }
    free(out);
    free(st);
    c.asked = 0;
    cJSON *rep = NULL;
    if (report_build(s, acc, s_rows, &c, &rep, err, sizeof err))
        fail_msg("report_build: %s", err);
    report_acc_destroy(&acc);
    /* one pass: every row asked for once, the sensitivity's not again */
    assert_int_equal(c.asked, (uint64_t)samples);
    assert_int_equal(study_sensitivity_rows(s), sens_rows);

    /* the same sections, the rows read by report_int_sampled itself */
    cJSON *ref = report_int_new(s), *sec = cJSON_GetObjectItemCaseSensitive(ref, "sections");
    c.asked = 0;
    report_int_sampled(s, NULL, s_rows, &c, sec, ref);
    assert_true(c.asked >= sens_rows);
    int nref = cJSON_GetArraySize(sec);
    assert_true(nref >= 3); /* input correlations and two sensitivities at least */
    const cJSON *rsec = cJSON_GetObjectItemCaseSensitive(rep, "sections");
    int nsec = cJSON_GetArraySize(rsec);
    for (int i = 0; i < nref; i++) { /* the last nref sections of the report */
        char *x = cJSON_PrintUnformatted(cJSON_GetArrayItem(sec, i));
        char *y = cJSON_PrintUnformatted(cJSON_GetArrayItem(rsec, nsec - nref + i));
        assert_non_null(x);
        assert_non_null(y);
        assert_string_equal(x, y);
        free(x);
        free(y);
    }
    cJSON_Delete(ref);
    cJSON_Delete(rep);
    study_destroy(&s);
}

static void every_row_once(void **state)
{
    (void)state;
    s_check(12000, NULL, 12000);
}

static void the_first_rows_once(void **state)
{
    (void)state;
    s_check(12000, "{\"sensitivity_rows\": 5000}", 5000);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_row_once),
        cmocka_unit_test(the_first_rows_once),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
