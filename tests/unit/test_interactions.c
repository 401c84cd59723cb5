/* test_interactions.c - ANOVA with interactions: A, B and A x B on columns
 * 1, 2, 3 of an L8 against a table worked by hand, the L27's two
 * interaction columns (1 x 2 -> 3, 4), and confounded or impossible
 * requests refused.
 *
 * The hand table (y = 10 12 15 17 20 18 14 16; column sums A 54 | 68,
 * B 60 | 62, column 3 52 | 70; mean 15.25):
 *   SS_T = 73.5 (7 dof); SS_A = 14^2/8 = 24.5, SS_B = 2^2/8 = 0.5,
 *   SS_AxB = 18^2/8 = 40.5 (1 dof each); error = columns 4-7:
 *   73.5 - 65.5 = 8 on 4 dof, Ve = 2; F 12.25, 0.25, 20.25;
 *   SS' 22.5, 0 (B's 0.5 - 2 < 0), 38.5; P 30.612 %, 0 %, 52.381 %,
 *   error 12.5 = 17.007 %. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "num/anova.h"
#include "core/report.h"
#include "core/study.h"
#include "core/tables.h"
#include "tests/unit/near.h"

#include <gsl/gsl_cdf.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double s_y[8] = { 10, 12, 15, 17, 20, 18, 14, 16 };

static int s_fly(void *ctx, uint64_t first, size_t n, double *out, int *status)
{
    (void)ctx;
    for (size_t k = 0; k < n; k++) {
        out[k] = s_y[first + k];
        status[k] = 0;
    }
    return TS_OK;
}

#define L8AB "{\"name\":\"i\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":[" \
    "{\"name\":\"x1\",\"levels\":[0,1]},{\"name\":\"x2\",\"levels\":[0,1]}]," \
    "\"design\":{\"array\":\"L8\",\"columns\":[1,2]},\"analysis\":{\"interactions\":[[\"x1\",\"x2\"]]}}"

static const cJSON *s_row(const cJSON *an, const char *name)
{
    const cJSON *f;
    cJSON_ArrayForEach(f, cJSON_GetObjectItem(an, "factors"))
        if (strcmp(cJSON_GetObjectItem(f, "name")->valuestring, name) == 0)
            return f;
    fail_msg("no row %s", name);
    return NULL;
}

static double s_num(const cJSON *o, const char *k)
{
    const cJSON *v = cJSON_GetObjectItem(o, k);
    assert_non_null(v);
    return v->valuedouble;
}

/* The ANOVA object an of report rep is the hand table (see the top of
 * the file), and the text tables show the interaction. */
static void s_hand_table(const cJSON *an, const cJSON *rep)
{
    const cJSON *r, *x;
    char *txt = tables_render_string(rep);
    assert_non_null(txt);
    assert_non_null(strstr(txt, "x1 x x2"));
    free(txt);
    r = s_row(an, "x1");
    assert_near(s_num(r, "ss"), 24.5, 1e-12);
    assert_near(s_num(r, "f"), 12.25, 1e-12);
    assert_near(s_num(r, "ss_pure"), 22.5, 1e-12);
    assert_near(s_num(r, "pct"), 100 * 22.5 / 73.5, 1e-10);
    assert_near(s_num(r, "p"), gsl_cdf_fdist_Q(12.25, 1, 4), 1e-12);
    r = s_row(an, "x2");
    assert_near(s_num(r, "ss"), 0.5, 1e-12);
    assert_near(s_num(r, "f"), 0.25, 1e-12);
    assert_near(s_num(r, "pct"), 0, 0);
    r = s_row(an, "x1 x x2");
    assert_true(cJSON_IsTrue(cJSON_GetObjectItem(r, "interaction")));
    assert_near(s_num(r, "dof"), 1, 0);
    assert_near(s_num(r, "ss"), 40.5, 1e-12);
    assert_near(s_num(r, "f"), 20.25, 1e-12);
    assert_near(s_num(r, "ss_pure"), 38.5, 1e-12);
    assert_near(s_num(r, "pct"), 100 * 38.5 / 73.5, 1e-10);
    x = cJSON_GetObjectItem(an, "error");
    assert_near(s_num(x, "dof"), 4, 0);
    assert_near(s_num(x, "ss"), 8, 1e-12);
    assert_near(s_num(x, "v"), 2, 1e-12);
    assert_near(s_num(x, "pct"), 100 * 12.5 / 73.5, 1e-10);
    assert_near(s_num(cJSON_GetObjectItem(an, "total"), "ss"), 73.5, 1e-12);
}

static void l8_a_b_axb_is_the_hand_table(void **state)
{
    (void)state;
    study_t *s = NULL;
    char err[TS_ERRLEN];
    cJSON *rep = NULL;
    const cJSON *an = NULL, *x, *r;
    assert_int_equal(study_parse(L8AB, strlen(L8AB), NULL, &s, err, sizeof err), TS_OK);
    assert_int_equal(study_get_analysis(s)->ninter, 1);
    assert_int_equal(study_get_analysis(s)->inter_col[0][0], 2); /* column 3 */
    assert_int_equal(study_get_analysis(s)->inter_ncols[0], 1);
    assert_int_equal(report_build(s, NULL, s_fly, NULL, &rep, err, sizeof err), TS_OK);
    cJSON_ArrayForEach(x, cJSON_GetObjectItem(rep, "sections"))
        if (strcmp(cJSON_GetObjectItem(x, "kind")->valuestring, "anova") == 0)
            an = x;
    assert_non_null(an);
    s_hand_table(an, rep);
    /* each factor's level values by code, for plots; none for the interaction */
    r = s_row(an, "x1");
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(r, "level_values")), 2);
    assert_near(cJSON_GetArrayItem(cJSON_GetObjectItem(r, "level_values"), 1)->valuedouble, 1, 0);
    assert_null(cJSON_GetObjectItem(s_row(an, "x1 x x2"), "level_values"));
    cJSON_Delete(rep);
    study_destroy(&s);
}

/* A robust study: control factors x1, x2 on columns 1, 2 of the inner
 * L8, their interaction on column 3; each inner row flown over an outer
 * L4 (noise x3) as the hand table's y -+ 1, so the row means are the hand
 * table's y and the mean's ANOVA in the robust tables is the hand table. */
#define ROBUST_AB "{\"name\":\"r\",\"kind\":\"robust\",\"model\":\"sumsq6\"," \
    "\"inner\":{\"array\":\"L8\",\"columns\":[1,2],\"factors\":[" \
    "{\"name\":\"x1\",\"levels\":[0,1]},{\"name\":\"x2\",\"levels\":[0,1]}]}," \
    "\"factors\":[{\"name\":\"x3\",\"levels\":[-1,1]}],\"design\":{\"array\":\"L4\"}," \
    "\"analysis\":{\"interactions\":[[\"x1\",\"x2\"]]}}"

static int s_fly_robust(void *ctx, uint64_t first, size_t n, double *out, int *status)
{
    (void)ctx;
    for (size_t k = 0; k < n; k++) {
        uint64_t i = first + k;
        out[k] = s_y[i / 4] + ((i % 4) < 2 ? -1 : 1);
        status[k] = 0;
    }
    return TS_OK;
}

static void robust_inner_interaction_is_the_hand_table(void **state)
{
    (void)state;
    study_t *s = NULL;
    char err[TS_ERRLEN];
    cJSON *rep = NULL;
    const cJSON *x, *rb = NULL, *an;
    if (study_parse(ROBUST_AB, strlen(ROBUST_AB), NULL, &s, err, sizeof err))
        fail_msg("%s", err);
    assert_int_equal(study_get_analysis(s)->ninter, 1);
    assert_int_equal(study_get_analysis(s)->inter_col[0][0], 2);
    assert_int_equal(report_build(s, NULL, s_fly_robust, NULL, &rep, err, sizeof err), TS_OK);
    cJSON_ArrayForEach(x, cJSON_GetObjectItem(rep, "sections"))
        if (strcmp(cJSON_GetObjectItem(x, "kind")->valuestring, "robust") == 0)
            rb = x;
    assert_non_null(rb);
    x = cJSON_GetArrayItem(cJSON_GetObjectItem(rb, "tables"), 0);
    assert_string_equal(cJSON_GetObjectItem(x, "characteristic")->valuestring, "mean");
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(x, "factors")), 2);
    an = cJSON_GetObjectItem(x, "anova");
    s_hand_table(an, rep);
    cJSON_Delete(rep);
    study_destroy(&s);
}

static void l27_interaction_takes_columns_3_and_4(void **state)
{
    (void)state;
    const char *j = "{\"name\":\"i\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":["
                    "{\"name\":\"x1\",\"levels\":[0,1,2]},{\"name\":\"x2\",\"levels\":[0,1,2]},"
                    "{\"name\":\"x3\",\"levels\":[0,1,2]}],"
                    "\"design\":{\"array\":\"L27\",\"columns\":[1,2,5]},"
                    "\"analysis\":{\"interactions\":[[\"x1\",\"x2\"],[\"x1\",\"x3\"]]}}";
    study_t *s = NULL;
    char err[TS_ERRLEN];
    if (study_parse(j, strlen(j), NULL, &s, err, sizeof err))
        fail_msg("%s", err);
    assert_int_equal(study_get_analysis(s)->inter_ncols[0], 2);
    assert_int_equal(study_get_analysis(s)->inter_col[0][0], 2);
    assert_int_equal(study_get_analysis(s)->inter_col[0][1], 3);
    /* Taguchi's L27 table: 1 x 5 -> 6, 7 */
    assert_int_equal(study_get_analysis(s)->inter_col[1][0], 5);
    assert_int_equal(study_get_analysis(s)->inter_col[1][1], 6);
    study_destroy(&s);
}

static void confounded_requests_are_refused(void **state)
{
    (void)state;
    static const struct { const char *spec; const char *msg; } bad[] = {
        { "{\"name\":\"i\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"levels\":[0,1]},"
          "{\"name\":\"x2\",\"levels\":[0,1]},{\"name\":\"x3\",\"levels\":[0,1]}],"
          "\"design\":{\"array\":\"L8\",\"columns\":[1,2,3]},\"analysis\":{\"interactions\":[[\"x1\",\"x2\"]]}}",
          "analysis.interactions[0]: x1 x x2 falls on column 3 of L8 (columns 1 x 2 -> 3), which carries "
          "factor x3: the two would be confounded; move x3 to another column (design.columns) or drop the interaction" },
        { "{\"name\":\"i\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"levels\":[0,1,2]},"
          "{\"name\":\"x2\",\"levels\":[0,1,2]},{\"name\":\"x3\",\"levels\":[0,1,2]}],"
          "\"design\":{\"array\":\"L27\",\"columns\":[1,2,4]},\"analysis\":{\"interactions\":[[\"x1\",\"x2\"]]}}",
          "x1 x x2 falls on column 4 of L27 (columns 1 x 2 -> 3, 4), which carries factor x3" },
        { "{\"name\":\"i\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"levels\":[0,1]},"
          "{\"name\":\"x2\",\"levels\":[0,1]},{\"name\":\"x3\",\"levels\":[0,1]}],"
          "\"design\":{\"array\":\"L8\",\"columns\":[1,2,4]},\"analysis\":{\"interactions\":[[\"x1\",\"x2\"],[\"x3\",\"x5\"]]}}",
          "analysis.interactions[1][1] must name one of the study's factors" },
        { "{\"name\":\"i\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"levels\":[0,1]},"
          "{\"name\":\"x2\",\"levels\":[0,1]},{\"name\":\"x3\",\"levels\":[0,1]},{\"name\":\"x4\",\"levels\":[0,1]}],"
          "\"design\":{\"array\":\"L8\",\"columns\":[1,2,4,7]},\"analysis\":{\"interactions\":[[\"x1\",\"x2\"],[\"x4\",\"x3\"]]}}",
          "analysis.interactions[1]: x4 x x3 falls on column 3, which already carries analysis.interactions[0]" },
        { "{\"name\":\"i\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"levels\":[0,1]},"
          "{\"name\":\"x2\",\"levels\":[0,1]}],"
          "\"design\":{\"array\":\"L12\",\"columns\":[1,2]},\"analysis\":{\"interactions\":[[\"x1\",\"x2\"]]}}",
          "L12 has no interaction column for columns 1 and 2" },
        { "{\"name\":\"i\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1},"
          "{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":1}],"
          "\"design\":{\"samples\":10},\"analysis\":{\"interactions\":[[\"x1\",\"x2\"]]}}",
          "analysis.interactions: interactions belong to the array kinds oa and robust" },
        /* robust: the interaction column carries a control factor */
        { "{\"name\":\"r\",\"kind\":\"robust\",\"model\":\"sumsq6\","
          "\"inner\":{\"array\":\"L8\",\"columns\":[1,2,3],\"factors\":["
          "{\"name\":\"x1\",\"levels\":[0,1]},{\"name\":\"x2\",\"levels\":[0,1]},{\"name\":\"x4\",\"levels\":[0,1]}]},"
          "\"factors\":[{\"name\":\"x3\",\"levels\":[-1,1]}],\"design\":{\"array\":\"L4\"},"
          "\"analysis\":{\"interactions\":[[\"x1\",\"x2\"]]}}",
          "falls on column 3 of L8 (columns 1 x 2 -> 3), which carries factor x4: the two would be "
          "confounded; move x4 to another column (inner.columns)" },
        /* robust: the noise factors have no interaction columns of their own here */
        { "{\"name\":\"r\",\"kind\":\"robust\",\"model\":\"sumsq6\","
          "\"inner\":{\"array\":\"L8\",\"columns\":[1,2],\"factors\":["
          "{\"name\":\"x1\",\"levels\":[0,1]},{\"name\":\"x2\",\"levels\":[0,1]}]},"
          "\"factors\":[{\"name\":\"x3\",\"levels\":[-1,1]}],\"design\":{\"array\":\"L4\"},"
          "\"analysis\":{\"interactions\":[[\"x1\",\"x3\"]]}}",
          "analysis.interactions[0][1] must name one of the study's control (inner) factors" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        study_t *s = NULL;
        char err[TS_ERRLEN] = "";
        if (study_parse(bad[i].spec, strlen(bad[i].spec), NULL, &s, err, sizeof err) != TS_EINVAL ||
            !strstr(err, bad[i].msg))
            fail_msg("case %zu: got '%s', want '%s'", i, err, bad[i].msg);
    }
}

static void auto_pooling_defaults_to_the_analyze_alpha(void **state)
{
    (void)state;
    const char *j = "{\"name\":\"i\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":["
                    "{\"name\":\"x1\",\"levels\":[0,1]}],\"design\":{\"array\":\"L8\"},"
                    "\"analysis\":{\"anova\":{\"pool\":\"auto\"}}}";
    study_t *s = NULL;
    assert_int_equal(study_parse(j, strlen(j), NULL, &s, NULL, 0), TS_OK);
    assert_near(study_get_analysis(s)->pool_alpha, ANOVA_DEFAULT_ALPHA, 0);
    assert_near(ANOVA_DEFAULT_ALPHA, 0.05, 0);
    study_destroy(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(l8_a_b_axb_is_the_hand_table),
        cmocka_unit_test(robust_inner_interaction_is_the_hand_table),
        cmocka_unit_test(l27_interaction_takes_columns_3_and_4),
        cmocka_unit_test(confounded_requests_are_refused),
        cmocka_unit_test(auto_pooling_defaults_to_the_analyze_alpha),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
