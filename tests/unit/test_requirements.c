/* test_requirements.c - a study's own requirements, reliability and
 * targets (docs/STUDY.md "Requirements"): parsed and refused with their
 * field, and reported for any model - the share of rows meeting every
 * bound, recomputed here row by row, its Clopper-Pearson interval, the
 * verdict, the miss from the targets - with lifesat's defaults unchanged
 * and a lifesat study with a moved box and target. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>
#include "tests/unit/near.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/err.h"
#include "core/report.h"
#include "num/stats.h"
#include "core/tables.h"

typedef struct {
    const study_t *s;
} fly_ctx;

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
    for (size_t k = 0; k < n; k++)
        status[k] = m->run(in + k * m->nparams, out + k * m->noutputs);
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

static void s_refused(const char *json, const char *needle)
{
    study_t *s = NULL;
    char err[TS_ERRLEN] = "";
    int rc = study_parse(json, strlen(json), NULL, &s, err, sizeof err);
    if (rc != TS_EINVAL || !strstr(err, needle))
        fail_msg("expected a refusal naming '%s', got rc %d: %s", needle, rc, err);
    assert_null(s);
}

static const cJSON *s_section(const cJSON *rep, const char *kind)
{
    const cJSON *x;
    cJSON_ArrayForEach(x, cJSON_GetObjectItem(rep, "sections")) {
        const cJSON *k = cJSON_GetObjectItem(x, "kind");
        if (cJSON_IsString(k) && strcmp(k->valuestring, kind) == 0)
            return x;
    }
    return NULL;
}

static double s_num(const cJSON *o, const char *k)
{
    const cJSON *v = cJSON_GetObjectItem(o, k);
    if (!cJSON_IsNumber(v))
        fail_msg("field %s is not a number", k);
    return v->valuedouble;
}

/* Every row of s flown here: outputs and statuses (the caller frees). */
static double *s_all(const study_t *s, int **status)
{
    fly_ctx c = { s };
    uint64_t n = study_nrows(s);
    double *out = malloc(n * study_model(s)->noutputs * sizeof *out);
    *status = malloc(n * sizeof **status);
    assert_non_null(out);
    assert_non_null(*status);
    assert_int_equal(s_fly(&c, 0, n, out, *status), TS_OK);
    return out;
}

#define SUMSQ_MC(extra)                                                                        \
    "{\"name\":\"fx-req\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":["                \
    "{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":1}," \
    "{\"name\":\"x3\",\"dist\":\"uniform\",\"tolerance\":2}],"                               \
    "\"design\":{\"samples\":2000,\"seed\":7}" extra "}"

static void a_sumsq6_study_reports_its_requirements_and_targets(void **state)
{
    (void)state;
    study_t *s = s_parse(SUMSQ_MC(",\"requirements\":[{\"output\":\"f\",\"min\":0.25,\"max\":4}],"
                                  "\"reliability\":0.6,\"confidence\":0.9,\"target\":{\"f\":1.5}"));
    const study_requirements *r = study_get_requirements(s);
    assert_int_equal(r->nbounds, 1);
    assert_true(r->bounds_given);
    assert_near(r->reliability, 0.6, 0);
    assert_near(r->confidence, 0.9, 0);
    assert_int_equal(r->ntargets, 1);

    /* the share and the miss recomputed from the rows */
    int *st;
    double *out = s_all(s, &st);
    size_t n = (size_t)study_nrows(s), k = 0;
    double bias = 0, sq = 0, maxabs = 0;
    for (size_t i = 0; i < n; i++) {
        double f = out[i];
        k += st[i] == 0 && f >= 0.25 && f <= 4;
        bias += f - 1.5;
        sq += (f - 1.5) * (f - 1.5);
        maxabs = fmax(maxabs, fabs(f - 1.5));
    }
    bias /= (double)n;

    fly_ctx c = { s };
    cJSON *rep = NULL;
    char err[TS_ERRLEN];
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    const cJSON *rel = s_section(rep, "reliability"), *miss = s_section(rep, "miss");
    assert_non_null(rel);
    assert_non_null(miss);
    assert_null(s_section(rep, "footprint"));
    assert_near(s_num(rel, "n"), (double)n, 0);
    assert_near(s_num(rel, "inside"), (double)k, 0);
    assert_true(k > n / 2 && k < n); /* the bound bites: neither every row nor none */
    double lo, hi;
    assert_int_equal(stats_clopper_pearson(k, n, 0.9, &lo, &hi, NULL, 0), TS_OK);
    assert_near(s_num(rel, "lo"), lo, 0);
    assert_near(s_num(rel, "hi"), hi, 0);
    assert_near(s_num(rel, "conf"), 0.9, 0);
    assert_near(s_num(rel, "required"), 0.6, 0);
    assert_int_equal(cJSON_IsTrue(cJSON_GetObjectItem(rel, "point_meets")), (double)k / n >= 0.6);
    assert_int_equal(cJSON_IsTrue(cJSON_GetObjectItem(rel, "demonstrated")), lo >= 0.6);
    assert_null(cJSON_GetObjectItem(rel, "area"));
    const cJSON *b0 = cJSON_GetArrayItem(cJSON_GetObjectItem(rel, "requirements"), 0);
    assert_string_equal(cJSON_GetObjectItem(b0, "output")->valuestring, "f");
    assert_near(s_num(b0, "meeting"), (double)k, 0);
    const cJSON *t0 = cJSON_GetArrayItem(cJSON_GetObjectItem(miss, "targets"), 0);
    assert_string_equal(cJSON_GetObjectItem(t0, "output")->valuestring, "f");
    assert_near(s_num(t0, "bias"), bias, 1e-12);
    assert_near(s_num(t0, "rms"), sqrt(sq / (double)n), 1e-12);
    assert_near(s_num(t0, "max_abs"), maxabs, 0);
    char *text = tables_render_string(rep);
    assert_non_null(strstr(text, "Reliability: rows meeting every requirement"));
    assert_non_null(strstr(text, "0.25 <= f <= 4"));
    assert_non_null(strstr(text, "requirement 60.00 %"));
    assert_non_null(strstr(text, "Miss from the targets"));
    free(text);
    cJSON_Delete(rep);
    free(out);
    free(st);
    study_destroy(&s);

    /* a one-sided bound without a stated reliability: share, interval, no verdict */
    s = s_parse(SUMSQ_MC(",\"requirements\":[{\"output\":\"f\",\"max\":3}]"));
    c.s = s;
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    rel = s_section(rep, "reliability");
    assert_non_null(rel);
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(rel, "required")));
    assert_null(cJSON_GetObjectItem(rel, "demonstrated"));
    assert_null(s_section(rep, "miss"));
    text = tables_render_string(rep);
    assert_non_null(strstr(text, "f <= 3"));
    assert_non_null(strstr(text, "no required reliability stated"));
    free(text);
    cJSON_Delete(rep);
    study_destroy(&s);

    /* without requirements a sumsq6 study has neither section, as before */
    s = s_parse(SUMSQ_MC(""));
    c.s = s;
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    assert_null(s_section(rep, "reliability"));
    assert_null(s_section(rep, "miss"));
    cJSON_Delete(rep);
    study_destroy(&s);
}

#define LIFESAT_MC(extra)                                                                      \
    "{\"name\":\"ls-req\",\"kind\":\"mc\",\"model\":\"lifesat\","                            \
    "\"factors\":[{\"name\":\"density\",\"dist\":\"normal\",\"three_sigma_pct\":30},"       \
    "{\"name\":\"velocity\",\"dist\":\"normal\",\"sigma\":15}],"                            \
    "\"design\":{\"samples\":300,\"seed\":5},\"responses\":[\"latitude\",\"longitude\"]" extra "}"

static void lifesat_defaults_and_a_moved_box(void **state)
{
    (void)state;
    study_t *s = s_parse(LIFESAT_MC(""));
    const study_requirements *r = study_get_requirements(s);
    assert_int_equal(r->nbounds, 2);
    assert_false(r->bounds_given);
    assert_near(r->reliability, 0.9973, 0);
    fly_ctx c = { s };
    cJSON *rep = NULL;
    char err[TS_ERRLEN];
    int *st;
    double *out = s_all(s, &st);
    const model_t *m = study_model(s);
    int jl = model_output_index(m, "latitude"), jo = model_output_index(m, "longitude");
    size_t n = (size_t)study_nrows(s), k = 0;
    for (size_t i = 0; i < n; i++)
        k += st[i] == 0 && stats_area_contains(&stats_lifesat_area, out[i * m->noutputs + jl],
                                               out[i * m->noutputs + jo]);
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    const cJSON *rel = s_section(rep, "reliability"), *fp = s_section(rep, "footprint");
    assert_non_null(rel);
    assert_non_null(fp);
    /* the report's box, 99.73 %, 95 % and target: the layout of before */
    assert_near(s_num(rel, "inside"), (double)k, 0);
    assert_near(s_num(rel, "required"), 0.9973, 0);
    assert_near(s_num(rel, "conf"), 0.95, 0);
    assert_near(s_num(cJSON_GetObjectItem(rel, "area"), "lat_min"), 33.4, 0);
    assert_null(cJSON_GetObjectItem(rel, "requirements"));
    assert_near(s_num(fp, "target_lat"), 33.6, 0);
    assert_near(s_num(fp, "target_lon"), -106.65, 0);
    assert_null(s_section(rep, "miss"));
    char *text = tables_render_string(rep);
    assert_non_null(strstr(text, "Landing-area reliability (latitude 33.4 .. 33.8 deg, longitude "
                              "-106.7 .. -106.55 deg)"));
    free(text);
    cJSON_Delete(rep);
    study_destroy(&s);

    /* the same rows aimed at another site: a box round the mean landing point */
    double mlat = 0, mlon = 0;
    for (size_t i = 0; i < n; i++) {
        mlat += out[i * m->noutputs + jl] / (double)n;
        mlon += out[i * m->noutputs + jo] / (double)n;
    }
    char spec[2048], extra[512];
    double la0 = mlat - 0.05, la1 = mlat + 0.02, lo0 = mlon - 0.03, lo1 = mlon + 0.04;
    snprintf(extra, sizeof extra,
             ",\"requirements\":[{\"output\":\"latitude\",\"min\":%.17g,\"max\":%.17g},"
             "{\"output\":\"longitude\",\"min\":%.17g,\"max\":%.17g}],\"reliability\":0.5,"
             "\"target\":{\"latitude\":%.17g,\"longitude\":%.17g}",
             la0, la1, lo0, lo1, mlat, mlon);
    snprintf(spec, sizeof spec, LIFESAT_MC("%s"), extra);
    s = s_parse(spec);
    c.s = s;
    stats_area moved = { la0, la1, lo0, lo1 };
    k = 0;
    for (size_t i = 0; i < n; i++)
        k += st[i] == 0 && stats_area_contains(&moved, out[i * m->noutputs + jl],
                                               out[i * m->noutputs + jo]);
    assert_true(k > 0 && k < n);
    assert_int_equal(report_build(s, NULL, s_fly, &c, &rep, err, sizeof err), TS_OK);
    rel = s_section(rep, "reliability");
    fp = s_section(rep, "footprint");
    assert_near(s_num(rel, "inside"), (double)k, 0);
    assert_near(s_num(rel, "required"), 0.5, 0);
    assert_near(s_num(cJSON_GetObjectItem(rel, "area"), "lat_min"), la0, 0);
    assert_near(s_num(cJSON_GetObjectItem(rel, "area"), "lon_max"), lo1, 0);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(rel, "requirements")), 2);
    assert_near(s_num(fp, "target_lat"), mlat, 0);
    assert_near(s_num(fp, "target_lon"), mlon, 0);
    /* aimed at the mean: the mean offset is ~0 km */
    assert_near(s_num(fp, "mean_north_km"), 0, 1e-6);
    const cJSON *miss = s_section(rep, "miss");
    assert_non_null(miss);
    assert_near(s_num(cJSON_GetArrayItem(cJSON_GetObjectItem(miss, "targets"), 0), "bias"), 0,
                1e-9);
    text = tables_render_string(rep);
    char want[128];
    snprintf(want, sizeof want, "Landing-area reliability (latitude %g .. %g deg", la0, la1);
    assert_non_null(strstr(text, want));
    assert_non_null(strstr(text, "requirement 50.00 %"));
    free(text);
    cJSON_Delete(rep);
    study_destroy(&s);

    /* the streaming accumulator agrees with the rows */
    s = s_parse(spec);
    report_acc *a = report_acc_new(s, NULL, 0), *b = NULL;
    for (size_t i = 0; i < n; i += 3) /* rows 0, 3, 6, ... first, then the others */
        assert_int_equal(report_acc_add_rows(a, i, 1, out + i * m->noutputs, m->noutputs, &st[i]), TS_OK);
    for (size_t i = 0; i < n; i++)
        assert_int_equal(report_acc_add_rows(a, i, 1, out + i * m->noutputs, m->noutputs, &st[i]), TS_OK);
    assert_int_equal(report_build(s, a, NULL, NULL, &rep, err, sizeof err), TS_OK);
    assert_near(s_num(s_section(rep, "reliability"), "inside"), (double)k, 0);
    cJSON_Delete(rep);
    report_acc_destroy(&a);
    report_acc_destroy(&b);
    study_destroy(&s);
    free(out);
    free(st);
}

static void bad_requirements_are_refused_with_their_field(void **state)
{
    (void)state;
    s_refused(SUMSQ_MC(",\"requirements\":[{\"output\":\"g\",\"max\":1}]"),
              "requirements[0]: 'g' is not an output of model sumsq6");
    s_refused(SUMSQ_MC(",\"requirements\":[{\"output\":\"f\",\"min\":2,\"max\":1}]"),
              "requirements[0]: min (2) is above max (1)");
    s_refused(SUMSQ_MC(",\"requirements\":[{\"output\":\"f\"}]"), "give min, max or both");
    s_refused(SUMSQ_MC(",\"requirements\":[{\"output\":\"f\",\"max\":1},{\"output\":\"f\",\"min\":0}]"),
              "bounded twice");
    s_refused(SUMSQ_MC(",\"requirements\":[{\"output\":\"f\",\"max\":1,\"mx\":2}]"),
              "requirements[0].mx: unknown field");
    s_refused(SUMSQ_MC(",\"requirements\":[]"), "requirements must be an array of 1 to");
    s_refused(SUMSQ_MC(",\"requirements\":[{\"output\":\"f\",\"max\":1}],\"reliability\":1.5"),
              "reliability must be the required share");
    s_refused(SUMSQ_MC(",\"reliability\":0.9"), "reliability: give requirements");
    s_refused(SUMSQ_MC(",\"requirements\":[{\"output\":\"f\",\"max\":1}],\"confidence\":1"),
              "confidence must be a number in (0, 1)");
    s_refused(SUMSQ_MC(",\"target\":{\"h\":1}"), "target.h: 'h' is not an output");
    s_refused(SUMSQ_MC(",\"target\":{\"f\":\"one\"}"), "target.f must be a finite number");
    s_refused(LIFESAT_MC(",\"target\":{\"latitude\":33.7}"),
              "target: give both latitude and longitude");
    s_refused("{\"name\":\"o\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":["
              "{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"array\":\"L9\"},"
              "\"requirements\":[{\"output\":\"f\",\"max\":1}]}",
              "requirements: only sampled kinds (mc, lhs, qmc)");
    /* lifesat's default requirement applies to a box of one's own */
    study_t *s = s_parse(LIFESAT_MC(",\"requirements\":[{\"output\":\"peak_accel\",\"max\":200}]"));
    assert_near(study_get_requirements(s)->reliability, 0.9973, 0);
    assert_int_equal(study_get_requirements(s)->nbounds, 1);
    study_destroy(&s);
}

/* The sumsq6 study's f replaced by chosen extremes: f = 1e308 in every
 * third row against a target of -1e308 makes those rows' miss overflow
 * (they were left out of the bias and n without a word), and f of 1e-200
 * .. 3e-200 against 0 has misses whose squares underflow (sd and RMS
 * were a bare "-"). Each now says why and the fix, in the JSON and the
 * table. */
static int s_extreme;

static int s_fly_ext(void *vctx, uint64_t first, size_t n, double *out, int *status)
{
    fly_ctx *c = vctx;
    int rc = s_fly(vctx, first, n, out, status);
    size_t no = study_model(c->s)->noutputs;
    for (size_t k = 0; rc == 0 && k < n; k++)
        out[k * no] = s_extreme ? ((first + k) % 3 == 0 ? 1e308 : 0.5)
                                : 1e-200 * (double)((first + k) % 3 + 1);
    return rc;
}

static void misses_past_a_double_say_why(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    for (s_extreme = 1; s_extreme >= 0; s_extreme--) {
        study_t *s = s_extreme ? s_parse(SUMSQ_MC(",\"target\":{\"f\":-1e308}"))
                               : s_parse(SUMSQ_MC(",\"target\":{\"f\":0}"));
        fly_ctx c = { s };
        cJSON *rep = NULL;
        assert_int_equal(report_build(s, NULL, s_fly_ext, &c, &rep, err, sizeof err), TS_OK);
        const cJSON *t0 = cJSON_GetArrayItem(cJSON_GetObjectItem(s_section(rep, "miss"), "targets"), 0);
        const cJSON *why = cJSON_GetObjectItem(t0, "why");
        assert_true(cJSON_IsString(why));
        char *text = tables_render_string(rep);
        if (s_extreme) {
            assert_near(s_num(t0, "n"), 1333, 0);
            assert_string_equal(why->valuestring,
                                "the miss (f - target) of 667 of 2000 rows overflows a double, so "
                                "they are left out of every figure here; give the output and its "
                                "target in other units (scaled down)");
        } else {
            assert_true(cJSON_IsNull(cJSON_GetObjectItem(t0, "rms")));
            assert_near(s_num(t0, "bias"), 1.9995e-200, 1e-214); /* 3999e-200 / 2000 */
            assert_string_equal(why->valuestring,
                                "misses up to 3e-200 are too small for a double in the sums of "
                                "squares: their squares underflow, so the sd and the RMS are "
                                "unavailable; give the output and its target in other units "
                                "(scaled up)");
        }
        assert_non_null(strstr(text, why->valuestring));
        free(text);
        cJSON_Delete(rep);
        study_destroy(&s);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_sumsq6_study_reports_its_requirements_and_targets),
        cmocka_unit_test(lifesat_defaults_and_a_moved_box),
        cmocka_unit_test(bad_requirements_are_refused_with_their_field),
        cmocka_unit_test(misses_past_a_double_say_why),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
