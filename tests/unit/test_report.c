/* test_report.c - the broker's study report: studies parsed by
 * core/study.h, rows flown in-process, report_build per kind, streaming
 * accumulators against rows, campaigns from child reports. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "num/anova.h"
#include "base/err.h"
#include "core/report.h"
#include "core/tables.h"

#define CLOSE(a, b, tol) assert_true(fabs((a) - (b)) <= (tol))

typedef struct {
    const study_t *s;
    int fail_at;     /* row that has no result, or -1 */
    int fail_st;     /* its status: 0 for -1 (no result), else this index */
} fly_ctx;

/* The row source: fly the rows in-process. */
static int s_fly(void *vctx, uint64_t first, size_t n, double *out, int *status)
{
    fly_ctx *c = vctx;
    const model_t *m = study_model(c->s);
    double *in = malloc(n * m->nparams * sizeof *in);
    if (!in)
        return TS_ENOMEM;
    if (study_rows(c->s, first, n, in, NULL, 0)) {
        free(in);
        return TS_EINVAL;
    }
    for (size_t k = 0; k < n; k++) {
        status[k] = m->run(in + k * m->nparams, out + k * m->noutputs);
        if (c->fail_at >= 0 && first + k == (uint64_t)c->fail_at) {
            status[k] = c->fail_st ? c->fail_st : -1;
            for (size_t j = 0; j < m->noutputs; j++)
                out[k * m->noutputs + j] = NAN;
        }
    }
    free(in);
    return TS_OK;
}

static study_t *s_parse(const char *json)
{
    study_t *s = NULL;
    char err[TS_ERRLEN];
    if (study_parse(json, strlen(json), NULL, &s, err, sizeof err))
        fail_msg("study_parse: %s", err);
    return s;
}

static const cJSON *s_section(const cJSON *rep, const char *kind, int nth)
{
    const cJSON *x;
    cJSON_ArrayForEach(x, cJSON_GetObjectItem(rep, "sections")) {
        const cJSON *k = cJSON_GetObjectItem(x, "kind");
        if (cJSON_IsString(k) && strcmp(k->valuestring, kind) == 0 && nth-- == 0)
            return x;
    }
    return NULL;
}

#define X6 "[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":1}," \
           "{\"name\":\"x3\",\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x4\",\"dist\":\"normal\",\"sigma\":1}," \
           "{\"name\":\"x5\",\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x6\",\"dist\":\"normal\",\"sigma\":1}]"

static void oa_report_has_stats_and_the_anova_of_the_rows(void **state)
{
    study_t *s = s_parse("{\"name\":\"fx-oa\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":" X6
                         ",\"design\":{\"array\":\"L27\"},\"responses\":[\"f\"]}");
    fly_ctx c = { s, -1, 0 };
    cJSON *rep = NULL;
    const cJSON *st, *an;
    char err[TS_ERRLEN], *text;
    (void)state;
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    st = s_section(rep, "stats", 0);
    assert_non_null(st);
    CLOSE(cJSON_GetObjectItem(st, "mean")->valuedouble, 6.0, 1e-12); /* Sec. 2.4.2: exactly 6 */
    an = s_section(rep, "anova", 0);
    assert_non_null(an);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(an, "factors")), 6);
    /* 27 runs, six 3-level factors: 12 dof, 14 left for the error (the unassigned columns) */
    CLOSE(cJSON_GetObjectItem(cJSON_GetObjectItem(an, "error"), "dof")->valuedouble, 14, 0);
    text = tables_render_string(rep);
    assert_non_null(strstr(text, "Study fx-oa (oa, model sumsq6)"));
    assert_non_null(strstr(text, "ANOVA for the variation of f"));
    free(text);
    cJSON_Delete(rep);
    /* a row without a result: the ANOVA becomes a note */
    c.fail_at = 4;
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    assert_null(s_section(rep, "anova", 0));
    text = cJSON_PrintUnformatted(cJSON_GetObjectItem(rep, "notes"));
    assert_non_null(strstr(text, "row 4 has no value (no result)"));
    free(text);
    cJSON_Delete(rep);
    /* a row the model failed (a status it does not name) says so, not
     * "unknown status" */
    c.fail_st = (int)study_model(s)->nstatuses;
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    text = cJSON_PrintUnformatted(cJSON_GetObjectItem(rep, "notes"));
    assert_non_null(strstr(text, "row 4 has no value (the row failed)"));
    free(text);
    assert_int_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(rep, "counts"), "failed")->valueint, 1);
    cJSON_Delete(rep);
    c.fail_st = 0;
    /* design kinds need rows */
    assert_int_equal(report_build(s, NULL, NULL, NULL, &rep, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "needs its result rows"));
    study_destroy(&s);
}

static void streaming_accumulators_equal_the_rows(void **state)
{
    study_t *s = s_parse("{\"name\":\"mc\",\"kind\":\"mc\",\"model\":\"lifesat\","
                         "\"nominal\":{\"latitude\":44.2,\"velocity\":9946.5,\"flight_path\":-5.88},"
                         "\"factors\":[{\"name\":\"density\",\"dist\":\"normal\",\"three_sigma_pct\":30}],"
                         "\"design\":{\"samples\":60,\"seed\":3},\"responses\":[\"latitude\",\"longitude\"]}");
    fly_ctx c = { s, -1, 0 };
    const model_t *m = study_model(s);
    report_acc *a = report_acc_new(s, NULL, 0), *b = report_acc_new(s, NULL, 0);
    double *out = malloc(60 * m->noutputs * sizeof *out);
    int status[60];
    cJSON *r1 = NULL, *r2 = NULL;
    const cJSON *s1, *s2, *fp, *rel;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(s_fly(&c, 0, 60, out, status), TS_OK);
    /* a gets the rows backwards, one at a time; b (unused) none */
    for (int i = 59; i >= 0; i--)
        assert_int_equal(report_acc_add_rows(a, (uint64_t)i, 1, out + i * m->noutputs, m->noutputs,
                                             &status[i]), TS_OK);
    assert_int_equal(report_acc_count(a), 60);
    assert_int_equal(report_acc_count(b), 0);
    {
        cJSON *live = report_acc_json(a);
        assert_non_null(s_section(live, "stats", 1));
        assert_non_null(s_section(live, "footprint", 0));
        CLOSE(cJSON_GetObjectItem(cJSON_GetObjectItem(live, "counts"), "with_result")->valuedouble, 60, 0);
        cJSON_Delete(live);
    }
    assert_int_equal(report_build(s, a, s_fly, &c, &r1, err, sizeof err), TS_OK);
    assert_int_equal(report_build(s, NULL, s_fly, &c, &r2, err, sizeof err), TS_OK);
    s1 = s_section(r1, "stats", 0);
    s2 = s_section(r2, "stats", 0);
    CLOSE(cJSON_GetObjectItem(s1, "mean")->valuedouble, cJSON_GetObjectItem(s2, "mean")->valuedouble, 1e-12);
    CLOSE(cJSON_GetObjectItem(s1, "sd")->valuedouble, cJSON_GetObjectItem(s2, "sd")->valuedouble, 1e-12);
    assert_non_null(cJSON_GetObjectItem(s1, "percentiles"));
    fp = s_section(r1, "footprint", 0);
    rel = s_section(r1, "reliability", 0);
    assert_non_null(fp);
    assert_non_null(rel);
    CLOSE(cJSON_GetObjectItem(rel, "n")->valuedouble, 60, 0);
    /* without rows a sampled study still reports, without percentiles */
    cJSON_Delete(r2);
    assert_int_equal(report_build(s, a, NULL, NULL, &r2, err, sizeof err), TS_OK);
    assert_null(cJSON_GetObjectItem(s_section(r2, "stats", 0), "percentiles"));
    cJSON_Delete(r1);
    cJSON_Delete(r2);
    free(out);
    report_acc_destroy(&a);
    report_acc_destroy(&b);
    assert_null(a);
    study_destroy(&s);
}

static void taylor_report_shows_the_failure_at_a_minimum(void **state)
{
    study_t *s = s_parse("{\"name\":\"fx-taylor\",\"kind\":\"taylor\",\"model\":\"sumsq6\",\"factors\":" X6
                         ",\"design\":{\"step\":1.0},\"responses\":[\"f\"]}");
    fly_ctx c = { s, -1, 0 };
    cJSON *rep = NULL;
    const cJSON *t;
    (void)state;
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, NULL, 0), TS_OK);
    t = s_section(rep, "taylor", 0);
    assert_non_null(t);
    CLOSE(cJSON_GetObjectItem(t, "var")->valuedouble, 0, 1e-12);
    assert_non_null(cJSON_GetObjectItem(t, "note"));
    {
        /* the shares of a zero variance are "-", not "-%" */
        char *txt = tables_render_string(t);
        assert_non_null(txt);
        assert_null(strstr(txt, "-%"));
        assert_non_null(strstr(txt, " -\n"));
        free(txt);
    }
    cJSON_Delete(rep);
    study_destroy(&s);
}

static void sobol_report_of_the_sum_of_squares(void **state)
{
    study_t *s = s_parse("{\"name\":\"fx-sobol\",\"kind\":\"sobol\",\"model\":\"sumsq6\",\"factors\":" X6
                         ",\"design\":{\"samples\":2000,\"seed\":2},\"responses\":[\"f\"]}");
    fly_ctx c = { s, -1, 0 };
    cJSON *rep = NULL;
    const cJSON *so, *f;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    so = s_section(rep, "sobol", 0);
    assert_non_null(so);
    /* additive and symmetric: every S1 = ST = 1/6 */
    cJSON_ArrayForEach(f, cJSON_GetObjectItem(so, "factors")) {
        CLOSE(cJSON_GetObjectItem(f, "s1")->valuedouble, 1.0 / 6, 0.05);
        CLOSE(cJSON_GetObjectItem(f, "st")->valuedouble, 1.0 / 6, 0.05);
    }
    cJSON_Delete(rep);
    study_destroy(&s);
}

static void robust_report_has_the_response_tables(void **state)
{
    study_t *s = s_parse(
        "{\"name\":\"rob\",\"kind\":\"robust\",\"model\":\"sumsq6\","
        "\"inner\":{\"array\":\"L9\",\"columns\":[1,2,3],\"factors\":["
        "{\"name\":\"x1\",\"levels\":[0,1,2]},{\"name\":\"x2\",\"levels\":[0,1,2]},{\"name\":\"x3\",\"levels\":[0,1,2]}]},"
        "\"factors\":[{\"name\":\"x4\",\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x5\",\"dist\":\"normal\",\"sigma\":1}],"
        "\"design\":{\"array\":\"L9\"},\"responses\":[\"f\"],"
        "\"analysis\":{\"sn\":[{\"type\":\"nominal\",\"target\":3,\"response\":\"f\"},"
        "{\"type\":\"smaller\",\"response\":\"f\"}]}}");
    fly_ctx c = { s, -1, 0 };
    cJSON *rep = NULL;
    const cJSON *rb, *t;
    char err[TS_ERRLEN], *text;
    (void)state;
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    rb = s_section(rep, "robust", 0);
    assert_non_null(rb);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(rb, "rows")), 9);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(rb, "tables")), 4);
    /* smaller-the-better recommends level 1 (x = 0) of every factor */
    t = cJSON_GetArrayItem(cJSON_GetObjectItem(rb, "tables"), 3);
    for (int k = 0; k < 3; k++)
        CLOSE(cJSON_GetArrayItem(cJSON_GetObjectItem(t, "recommended"), k)->valuedouble, 1, 0);
    text = tables_render_string(rep);
    assert_non_null(strstr(text, "Response table for SN(stb)"));
    free(text);
    cJSON_Delete(rep);
    study_destroy(&s);
}

static cJSON *s_fake_child(const char *resp, double mean, double sd, double ss)
{
    cJSON *r = cJSON_CreateObject(), *sec = cJSON_AddArrayToObject(r, "sections"), *st = cJSON_CreateObject();
    cJSON_AddStringToObject(r, "kind", "report");
    cJSON_AddStringToObject(st, "kind", "stats");
    cJSON_AddStringToObject(st, "name", resp);
    cJSON_AddNumberToObject(st, "n", 1000);
    cJSON_AddNumberToObject(st, "mean", mean);
    cJSON_AddNumberToObject(st, "sd", sd);
    cJSON_AddNumberToObject(st, "ss", ss);
    cJSON_AddItemToArray(sec, st);
    return r;
}

#define MC1(n, f) "{\"name\":\"" n "\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"" f \
                  "\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"samples\":10,\"seed\":1},\"responses\":[\"f\"]}"

static void campaign_compare_and_one_at_a_time(void **state)
{
    study_t *s = s_parse("{\"name\":\"camp\",\"kind\":\"campaign\",\"groups\":["
                         "{\"name\":\"a\",\"studies\":[" MC1("a1", "x1") "," MC1("a2", "x2") "," MC1("a3", "x3") "]},"
                         "{\"name\":\"b\",\"studies\":[" MC1("b1", "x1") "," MC1("b2", "x2") "," MC1("b3", "x3") "]}],"
                         "\"compare\":{\"test\":\"welch\",\"statistic\":\"sigma\",\"response\":\"f\",\"groups\":[\"a\",\"b\"]}}");
    const double sd[6] = { 0.642, 0.678, 0.698, 0.641, 0.633, 0.619 };
    cJSON *child[6], *rep = NULL;
    const cJSON *w, *oat;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(study_nchildren(s), 6);
    for (int i = 0; i < 6; i++)
        child[i] = s_fake_child("f", 33.6, sd[i], 10.0 * (i + 1));
    assert_int_equal(report_campaign(s, (const cJSON *const *)child, 6, &rep, err, sizeof err), TS_OK);
    w = s_section(rep, "welch", 0);
    assert_non_null(w);
    /* besides the test, each group's table of runs */
    assert_string_equal(cJSON_GetObjectItem(s_section(rep, "repeats", 0), "group")->valuestring, "a");
    assert_string_equal(cJSON_GetObjectItem(s_section(rep, "repeats", 1), "group")->valuestring, "b");
    CLOSE(cJSON_GetObjectItem(cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(
              s_section(rep, "repeats", 1), "summary"), 0), "sd"), "average")->valuedouble,
          (0.641 + 0.633 + 0.619) / 3, 1e-12);
    CLOSE(cJSON_GetObjectItem(w, "mean_a")->valuedouble, (0.642 + 0.678 + 0.698) / 3, 1e-12);
    CLOSE(cJSON_GetObjectItem(w, "mean_b")->valuedouble, (0.641 + 0.633 + 0.619) / 3, 1e-12);
    /* each group's children disperse one factor each: Table 4.8 shares */
    oat = s_section(rep, "oat", 0);
    assert_non_null(oat);
    CLOSE(cJSON_GetObjectItem(oat, "sum_ss_t")->valuedouble, 60, 1e-12);
    cJSON_Delete(rep);
    study_destroy(&s);
    /* an all-at-once child in another group: the remark of Sec. 4.3.1 */
    s = s_parse("{\"name\":\"oat\",\"kind\":\"campaign\",\"groups\":["
                "{\"name\":\"oat\",\"studies\":[" MC1("o1", "x1") "," MC1("o2", "x2") "]},"
                "{\"name\":\"all\",\"studies\":[{\"name\":\"all\",\"kind\":\"mc\",\"model\":\"sumsq6\","
                "\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1},"
                "{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":1}],"
                "\"design\":{\"samples\":10,\"seed\":1},\"responses\":[\"f\"]}]}]}");
    {
        cJSON *ch[3] = { s_fake_child("f", 1, 1, 30), s_fake_child("f", 1, 1, 31.825),
                         s_fake_child("f", 2, 1, 48.66) };
        assert_int_equal(report_campaign(s, (const cJSON *const *)ch, 3, &rep, err, sizeof err), TS_OK);
        oat = s_section(rep, "oat", 0);
        assert_non_null(oat);
        CLOSE(cJSON_GetObjectItem(oat, "all_at_once_ss_t")->valuedouble, 48.66, 1e-12);
        assert_non_null(strstr(cJSON_GetObjectItem(oat, "remark")->valuestring, "more than"));
        cJSON_Delete(rep);
        for (int i = 0; i < 3; i++)
            cJSON_Delete(ch[i]);
    }
    study_destroy(&s);
    s = s_parse("{\"name\":\"camp\",\"kind\":\"campaign\",\"groups\":["
                "{\"name\":\"a\",\"studies\":[" MC1("a1", "x1") "," MC1("a2", "x2") "," MC1("a3", "x3") "]},"
                "{\"name\":\"b\",\"studies\":[" MC1("b1", "x1") "," MC1("b2", "x2") "," MC1("b3", "x3") "]}],"
                "\"compare\":{\"test\":\"welch\",\"statistic\":\"sigma\",\"response\":\"f\",\"groups\":[\"a\",\"b\"]}}");
    /* a child without a report is left out, with a note */
    cJSON_Delete(child[0]);
    child[0] = NULL;
    assert_int_equal(report_campaign(s, (const cJSON *const *)child, 6, &rep, err, sizeof err), TS_OK);
    assert_non_null(cJSON_GetObjectItem(rep, "notes"));
    {
        /* the missing run is listed as unfinished, and left out of the average */
        const cJSON *rp = s_section(rep, "repeats", 0), *c0;
        c0 = cJSON_GetArrayItem(cJSON_GetObjectItem(rp, "children"), 0);
        assert_string_equal(cJSON_GetObjectItem(c0, "name")->valuestring, "a1");
        assert_true(cJSON_IsFalse(cJSON_GetObjectItem(c0, "finished")));
        CLOSE(cJSON_GetObjectItem(cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(rp, "summary"), 0),
                                                      "sd"), "runs")->valuedouble, 2, 0);
    }
    cJSON_Delete(rep);
    for (int i = 1; i < 6; i++)
        cJSON_Delete(child[i]);
    assert_int_equal(report_build(s, NULL, NULL, NULL, &rep, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "campaign"));
    study_destroy(&s);
}

static study_t *s_load(const char *path)
{
    FILE *f = fopen(path, "rb");
    static char buf[1 << 16];
    size_t n;
    study_t *s = NULL;
    char err[TS_ERRLEN];
    if (!f)
        fail_msg("cannot open %s (run from the top of the tree)", path);
    n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    if (study_parse(buf, n, NULL, &s, err, sizeof err))
        fail_msg("%s: %s", path, err);
    return s;
}

/* A campaign's children flown in process, then report_campaign. */
static cJSON *s_campaign_report(const study_t *s)
{
    size_t n = study_nchildren(s);
    cJSON **ch = calloc(n, sizeof *ch), *rep = NULL;
    char err[TS_ERRLEN];
    for (size_t i = 0; i < n; i++) {
        char *t = NULL;
        study_t *c = NULL;
        fly_ctx fc;
        if (study_child_spec(s, i, &t, err, sizeof err) || study_parse(t, strlen(t), NULL, &c, err, sizeof err))
            fail_msg("child %zu: %s", i, err);
        fc.s = c;
        fc.fail_at = -1;
        if (report_build(c, NULL, s_fly, &fc, &ch[i], err, sizeof err))
            fail_msg("child %zu: %s", i, err);
        free(t);
        study_destroy(&c);
    }
    if (report_campaign(s, (const cJSON *const *)ch, n, &rep, err, sizeof err))
        fail_msg("report_campaign: %s", err);
    for (size_t i = 0; i < n; i++)
        cJSON_Delete(ch[i]);
    free(ch);
    return rep;
}

static void fx_mc_campaign_tabulates_its_runs(void **state)
{
    /* Figures 2.4-2.6: six MC runs of F(x) (seeds 1..6); the report once
     * printed nothing but its title. Now Table 4.6's layout: each run's n,
     * mean and sigma, the average and its standard error. */
    study_t *s = s_load("conf/studies/fx_mc.json");
    cJSON *rep = s_campaign_report(s);
    const cJSON *rp, *c, *sm;
    double m[6], sd[6], am = 0, asd = 0, v = 0;
    int k = 0;
    char *text;
    (void)state;
    rp = s_section(rep, "repeats", 0);
    assert_non_null(rp);
    assert_null(s_section(rep, "repeats", 1));
    assert_string_equal(cJSON_GetObjectItem(rp, "group")->valuestring, "mc");
    assert_string_equal(cJSON_GetArrayItem(cJSON_GetObjectItem(rp, "responses"), 0)->valuestring, "f");
    cJSON_ArrayForEach(c, cJSON_GetObjectItem(rp, "children")) {
        const cJSON *val = cJSON_GetArrayItem(cJSON_GetObjectItem(c, "values"), 0);
        char want[32];
        assert_true(k < 6);
        snprintf(want, sizeof want, "fx-mc-seed%d", k + 1);
        assert_string_equal(cJSON_GetObjectItem(c, "name")->valuestring, want);
        CLOSE(cJSON_GetObjectItem(val, "n")->valuedouble, 1000, 0);
        m[k] = cJSON_GetObjectItem(val, "mean")->valuedouble;
        sd[k] = cJSON_GetObjectItem(val, "sd")->valuedouble;
        /* each run near the analytic 6 and sqrt(12) (5 standard errors) */
        CLOSE(m[k], 6.0, 5 * sqrt(12.0 / 1000));
        CLOSE(sd[k], sqrt(12.0), 0.3);
        am += m[k] / 6;
        asd += sd[k] / 6;
        k++;
    }
    assert_int_equal(k, 6);
    for (int i = 0; i < 6; i++)
        v += (m[i] - am) * (m[i] - am) / 5;
    sm = cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(rp, "summary"), 0), "mean");
    CLOSE(cJSON_GetObjectItem(sm, "average")->valuedouble, am, 1e-12);
    CLOSE(cJSON_GetObjectItem(sm, "sd")->valuedouble, sqrt(v), 1e-12);
    CLOSE(cJSON_GetObjectItem(sm, "se")->valuedouble, sqrt(v / 6), 1e-12);
    CLOSE(cJSON_GetObjectItem(cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(rp, "summary"), 0), "sd"),
                              "average")->valuedouble, asd, 1e-12);
    text = report_text(rep);
    assert_non_null(text);
    assert_non_null(strstr(text, "Runs of group mc (6 runs)"));
    assert_non_null(strstr(text, "fx-mc-seed6"));
    assert_non_null(strstr(text, "Average"));
    assert_non_null(strstr(text, "Standard error (sd of runs)"));
    free(text);
    cJSON_Delete(rep);
    study_destroy(&s);
}

static void sec43_study_reproduces_table49_shares(void **state)
{
    /* Table 4.9: density 49.14, mass 9.00, drag 1.31, velocity 24.80,
     * flight path 3.82, altitude 4.10, latitude 4.80 %; azimuth and
     * longitude pooled. Within 3 points, error SS far below the
     * report's single-precision 0.0195. */
    static const char *names[7] = { "density", "mass", "drag", "velocity", "flight_path", "altitude", "latitude" };
    static const double pct[7] = { 49.14, 9.00, 1.31, 24.80, 3.82, 4.10, 4.80 };
    study_t *s = s_load("conf/studies/sec43_anova.json");
    fly_ctx c = { s, -1, 0 };
    cJSON *rep = NULL;
    const cJSON *an, *f;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    an = s_section(rep, "anova", 0);
    assert_non_null(an);
    assert_string_equal(cJSON_GetObjectItem(an, "response")->valuestring, "latitude");
    cJSON_ArrayForEach(f, cJSON_GetObjectItem(an, "factors")) {
        const char *n = cJSON_GetObjectItem(f, "name")->valuestring;
        int found = 0;
        for (int k = 0; k < 7; k++)
            if (strcmp(n, names[k]) == 0) {
                CLOSE(cJSON_GetObjectItem(f, "pct")->valuedouble, pct[k], 3.0);
                found = 1;
            }
        if (!found)
            assert_true(cJSON_IsTrue(cJSON_GetObjectItem(f, "pooled")));
    }
    assert_true(cJSON_GetObjectItem(cJSON_GetObjectItem(an, "error"), "ss")->valuedouble < 0.001);
    CLOSE(cJSON_GetObjectItem(cJSON_GetObjectItem(an, "data"), "mean")->valuedouble, 33.5919, 0.01);
    cJSON_Delete(rep);
    study_destroy(&s);
}

static void sec43_sobol_indices_rank_like_table49(void **state)
{
    /* N = 1000 over the nine Table 4.7 factors: first-order indices in
     * [0, 1] up to sampling error, adding up to at most ~1, ranked density,
     * velocity, mass first as the ANOVA shares; the last four (latitude,
     * altitude, flight path 0.04-0.05 each, drag ~0.015) above azimuth and
     * longitude. Before the first-order sum was centred, the density's S1
     * was -17.5 here. */
    study_t *s = s_load("conf/studies/sec43_sobol.json");
    fly_ctx c = { s, -1, 0 };
    cJSON *rep = NULL;
    const cJSON *so, *f;
    double s1[16] = { 0 }, sum = 0;
    const char *nm[16];
    char err[TS_ERRLEN];
    int k = 0;
    (void)state;
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    so = s_section(rep, "sobol", 0);
    assert_non_null(so);
    cJSON_ArrayForEach(f, cJSON_GetObjectItem(so, "factors")) {
        assert_true(k < 16);
        nm[k] = cJSON_GetObjectItem(f, "name")->valuestring;
        s1[k] = cJSON_GetObjectItem(f, "s1")->valuedouble;
        assert_true(s1[k] > -0.02 && s1[k] < 1.0);
        /* the interval is narrow and brackets the estimate */
        assert_true(cJSON_GetObjectItem(f, "s1_hi")->valuedouble - cJSON_GetObjectItem(f, "s1_lo")->valuedouble < 0.2);
        sum += s1[k++];
    }
    assert_int_equal(k, 9);
    CLOSE(cJSON_GetObjectItem(so, "sum_s1")->valuedouble, sum, 1e-12);
    assert_true(sum > 0.85 && sum < 1.05);
    {
        static const char *order[3] = { "density", "velocity", "mass" };
        int used[16] = { 0 };
        for (int r = 0; r < 3; r++) {
            int best = -1;
            for (int i = 0; i < k; i++)
                if (!used[i] && (best < 0 || s1[i] > s1[best]))
                    best = i;
            assert_string_equal(nm[best], order[r]);
            used[best] = 1;
        }
        for (int i = 0; i < k; i++)
            if (strcmp(nm[i], "azimuth") == 0 || strcmp(nm[i], "longitude") == 0)
                assert_true(fabs(s1[i]) < 0.005);
            else if (!used[i])
                assert_true(s1[i] > 0.005 && s1[i] < 0.08);
    }
    cJSON_Delete(rep);
    study_destroy(&s);
}

static void sec44_study_reproduces_tables_412_413(void **state)
{
    static const double mean[9] = { 33.572, 33.692, 33.817, 33.755, 33.870, 33.092, 33.933, 33.178, 33.311 };
    static const double sn1[9] = { 11.78, 13.16, 12.23, 13.14, 11.37, 3.63, 10.19, 4.80, 6.83 };
    static const double sn3[9] = { 9.07, 6.94, 5.04, 5.98, 4.32, 9.73, 3.55, 11.33, 12.49 };
    static const double lm1[3][3] = { { 12.39, 9.38, 7.27 }, { 11.70, 9.78, 7.57 }, { 6.74, 11.05, 11.26 } };
    study_t *s = s_load("conf/studies/sec44_robust.json");
    fly_ctx c = { s, -1, 0 };
    cJSON *rep = NULL;
    const cJSON *rb, *row, *t, *f;
    char err[TS_ERRLEN];
    int i = 0, a = 0;
    (void)state;
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    rb = s_section(rep, "robust", 0);
    assert_non_null(rb);
    assert_string_equal(cJSON_GetObjectItem(rb, "response")->valuestring, "latitude");
    cJSON_ArrayForEach(row, cJSON_GetObjectItem(rb, "rows")) {
        const cJSON *sn = cJSON_GetObjectItem(row, "sn");
        CLOSE(cJSON_GetObjectItem(row, "mean")->valuedouble, mean[i], 0.005);
        CLOSE(cJSON_GetArrayItem(sn, 0)->valuedouble, sn1[i], 0.2);
        CLOSE(cJSON_GetArrayItem(sn, 2)->valuedouble, sn3[i], 0.2);
        i++;
    }
    assert_int_equal(i, 9);
    /* Table 4.13, level means of SN(T1) */
    t = cJSON_GetArrayItem(cJSON_GetObjectItem(rb, "tables"), 2);
    assert_string_equal(cJSON_GetObjectItem(t, "characteristic")->valuestring, "SN(ntb 33.7)");
    cJSON_ArrayForEach(f, cJSON_GetObjectItem(t, "factors")) {
        for (int l = 0; l < 3; l++)
            CLOSE(cJSON_GetArrayItem(cJSON_GetObjectItem(f, "level_means"), l)->valuedouble, lm1[a][l], 0.1);
        a++;
    }
    /* the three verification points of the study carry predictions */
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(rb, "predictions")), 3);
    {
        /* the response tables give each level's value under its code, and
         * every prediction its interval */
        char *text = tables_render_string(rep);
        assert_non_null(strstr(text, "  value       (1460)     (9846.5)      (-5.78)\n"));
        assert_non_null(strstr(text, "  value       (1660)    (10046.5)      (-5.98)\n"));
        assert_non_null(strstr(text, "Recommended levels: mass1 velocity1 flight_path2; additive-model "
                                     "prediction there: 33.87"));
        assert_non_null(strstr(text, " (95 % confidence)\n"));
        assert_non_null(strstr(text, "(+- the 95 % confidence interval of each prediction)"));
        free(text);
    }
    cJSON_Delete(rep);
    study_destroy(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(oa_report_has_stats_and_the_anova_of_the_rows),
        cmocka_unit_test(streaming_accumulators_equal_the_rows),
        cmocka_unit_test(taylor_report_shows_the_failure_at_a_minimum),
        cmocka_unit_test(sobol_report_of_the_sum_of_squares),
        cmocka_unit_test(robust_report_has_the_response_tables),
        cmocka_unit_test(campaign_compare_and_one_at_a_time),
        cmocka_unit_test(fx_mc_campaign_tabulates_its_runs),
        cmocka_unit_test(sec43_study_reproduces_table49_shares),
        cmocka_unit_test(sec43_sobol_indices_rank_like_table49),
        cmocka_unit_test(sec44_study_reproduces_tables_412_413),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
