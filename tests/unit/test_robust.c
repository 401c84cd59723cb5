/* test_robust.c - inner x outer analysis against Tables 4.12-4.13 (rows
 * built to have Table 4.12's mean and sigma), Delta and Rank, recommended
 * levels, the additive prediction and refusals. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <gsl/gsl_cdf.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/err.h"
#include "num/robust.h"
#include "core/tables.h"

#define CLOSE(a, b, tol) assert_true(fabs((a) - (b)) <= (tol))

/* L9 columns 1-3 as Sec. 4.4 uses them (velocity on level 1 in rows 1, 4, 7) */
static const int A[9] = { 1, 1, 1, 2, 2, 2, 3, 3, 3 };
static const int B[9] = { 1, 2, 3, 1, 2, 3, 1, 2, 3 };
static const int C[9] = { 1, 2, 3, 2, 3, 1, 3, 1, 2 };
static const double MEAN[9] = { 33.572, 33.692, 33.817, 33.755, 33.870, 33.092, 33.933, 33.178, 33.311 };
static const double SD[9] = { 0.219, 0.215, 0.211, 0.209, 0.205, 0.246, 0.200, 0.237, 0.232 };

static robust_result *s_table412(int nsn, sn_spec *sn)
{
    static double y[9][3];
    static const double *rows[9];
    static size_t ny[9];
    anova_factor f[3] = { { "mass", A, NULL, 0 }, { "velocity", B, NULL, 0 }, { "gamma", C, NULL, 0 } };
    robust_input in;
    robust_result *r = NULL;
    char err[TS_ERRLEN];

    for (int i = 0; i < 9; i++) {
        y[i][0] = MEAN[i] - SD[i];
        y[i][1] = MEAN[i];
        y[i][2] = MEAN[i] + SD[i];
        rows[i] = y[i];
        ny[i] = 3;
    }
    memset(&in, 0, sizeof in);
    in.nrows = 9;
    in.nfactors = 3;
    in.factors = f;
    in.y = rows;
    in.ny = ny;
    in.nsn = (size_t)nsn;
    in.sn = sn;
    in.target = 33.7;
    assert_int_equal(robust_compute(&in, &r, err, sizeof err), TS_OK);
    return r;
}

static void table413_level_means_delta_rank(void **state)
{
    sn_spec sn[2] = { { SN_NTB, 33.7 }, { SN_NTB, 33.3 } };
    robust_result *r = s_table412(2, sn);
    const robust_table *m = &r->tables[0], *s = &r->tables[1];
    static const double lm[3][3] = { { 33.694, 33.572, 33.474 },
                                     { 33.753, 33.58, 33.407 },
                                     { 33.281, 33.586, 33.873 } };
    static const double ls[3][3] = { { 0.215, 0.220, 0.223 },
                                     { 0.209, 0.219, 0.230 },
                                     { 0.234, 0.219, 0.205 } };
    (void)state;
    for (int i = 0; i < 9; i++) {
        CLOSE(r->mean[i], MEAN[i], 1e-12);
        CLOSE(r->sd[i], SD[i], 1e-12);
    }
    assert_true(m->available && s->available);
    for (int a = 0; a < 3; a++)
        for (int l = 0; l < 3; l++) {
            CLOSE(m->level_mean[a * ANOVA_MAXLEVELS + l], lm[a][l], 6e-4);
            CLOSE(s->level_mean[a * ANOVA_MAXLEVELS + l], ls[a][l], 6e-4);
        }
    /* Delta of the mean: 0.2197, 0.3467, 0.5927 -> ranks 3, 2, 1 */
    CLOSE(m->delta[0], (33.572 + 33.692 + 33.817 - 33.933 - 33.178 - 33.311) / 3, 1e-9);
    assert_int_equal(m->rank[0], 3);
    assert_int_equal(m->rank[1], 2);
    assert_int_equal(m->rank[2], 1);
    /* sigma: C largest (0.0287), then B (0.0203), then A (0.008) */
    assert_int_equal(s->rank[2], 1);
    assert_int_equal(s->rank[1], 2);
    assert_int_equal(s->rank[0], 3);
    /* recommended: mean closest to 33.7 at A1 B1 C2, smallest sigma at A1 B1 C3
     * (Sec. 4.4), largest SN(33.7) at A1 B1 and SN(33.3) at A3 B3 C1 (Sec. 4.4) */
    assert_int_equal(m->best[0], 1);
    assert_int_equal(m->best[1], 1);
    assert_int_equal(m->best[2], 2);
    assert_int_equal(s->best[0], 1);
    assert_int_equal(s->best[1], 1);
    assert_int_equal(s->best[2], 3);
    assert_int_equal(r->tables[2].best[0], 1);
    assert_int_equal(r->tables[2].best[1], 1);
    /* (C2 and C3 are 0.2 dB apart in Table 4.13; with three-point rows C2 wins) */
    assert_int_equal(r->tables[3].best[0], 3);
    assert_int_equal(r->tables[3].best[1], 3);
    assert_int_equal(r->tables[3].best[2], 1);
    /* every characteristic has its ANOVA (Table 4.14 for the mean) */
    assert_non_null(m->anova);
    CLOSE(m->anova->rows[2].pct, 67.46, 0.2);
    robust_destroy(&r);
    assert_null(r);
}

static void sn_column_is_sn_of_each_row(void **state)
{
    sn_spec sn[1] = { { SN_NTB, 33.7 } };
    robust_result *r = s_table412(1, sn);
    (void)state;
    for (int i = 0; i < 9; i++) {
        double y[3] = { MEAN[i] - SD[i], MEAN[i], MEAN[i] + SD[i] }, v;
        assert_int_equal(sn_compute(&sn[0], y, 3, &v, NULL, 0), TS_OK);
        CLOSE(r->sn[i], v, 1e-12);
    }
    robust_destroy(&r);
}

static void additive_prediction_at_a3_b1_c3(void **state)
{
    robust_result *r = s_table412(0, NULL);
    int lv[3] = { 3, 1, 3 }, bad[3] = { 4, 1, 1 };
    double p, p0, g = 0;
    char err[TS_ERRLEN];
    (void)state;
    for (int i = 0; i < 9; i++)
        g += MEAN[i] / 9;
    assert_int_equal(robust_predict(r, 0, lv, &p, err, sizeof err), TS_OK);
    p0 = p;
    CLOSE(p, g + ((33.933 + 33.178 + 33.311) / 3 - g) + ((33.572 + 33.755 + 33.933) / 3 - g) +
                 ((33.817 + 33.870 + 33.933) / 3 - g), 1e-9);
    assert_int_equal(robust_predict(r, 0, bad, &p, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "levels 1..3"));
    assert_int_equal(robust_predict(r, 9, lv, &p, err, sizeof err), TS_EINVAL);
    {
        cJSON *j = robust_json(r, "latitude"), *pj = robust_prediction_json(r, lv, err, sizeof err);
        char *t;
        assert_non_null(pj);
        CLOSE(cJSON_GetObjectItem(cJSON_GetObjectItem(pj, "values"), "mean")->valuedouble, p0, 1e-12);
        robust_json_add_prediction(j, pj);
        t = tables_render_string(j);
        assert_non_null(strstr(t, "Additive-model prediction at mass3 velocity1 gamma3: mean"));
        free(t);
        cJSON_Delete(j);
        assert_null(robust_prediction_json(r, bad, err, sizeof err));
        assert_non_null(strstr(err, "levels 1..3 (got 4)"));
    }
    robust_destroy(&r);
}

static void json_and_text_tables(void **state)
{
    sn_spec sn[1] = { { SN_NTB, 33.7 } };
    robust_result *r = s_table412(1, sn);
    cJSON *j = robust_json(r, "latitude");
    char *t = tables_render_string(j);
    (void)state;
    assert_non_null(t);
    assert_non_null(strstr(t, "Delta"));
    assert_non_null(strstr(t, "Rank"));
    assert_non_null(strstr(t, "33.6937"));
    assert_non_null(strstr(t, "SN(ntb 33.7)"));
    free(t);
    cJSON_Delete(j);
    robust_destroy(&r);
}

static void ties_in_delta_rank_in_factor_order(void **state)
{
    static const int a[4] = { 1, 1, 2, 2 }, b[4] = { 1, 2, 1, 2 };
    static const double y0[2] = { 0, 2 }, y1[2] = { 1, 3 }, y2[2] = { 1, 3 }, y3[2] = { 2, 4 };
    const double *rows[4] = { y0, y1, y2, y3 };
    size_t ny[4] = { 2, 2, 2, 2 };
    anova_factor f[2] = { { "P", a, NULL, 0 }, { "Q", b, NULL, 0 } };
    robust_input in = { 4, 2, f, rows, ny, 0, NULL, NAN, { NULL, 0, 0 }, 0, NULL, NULL, NULL, NULL, NULL };
    robust_result *r = NULL;
    (void)state;
    assert_int_equal(robust_compute(&in, &r, NULL, 0), TS_OK);
    CLOSE(r->tables[0].delta[0], 1, 1e-12);
    CLOSE(r->tables[0].delta[1], 1, 1e-12);
    assert_int_equal(r->tables[0].rank[0], 1);
    assert_int_equal(r->tables[0].rank[1], 2);
    /* no target: the mean has no recommendation */
    assert_int_equal(r->tables[0].best[0], 0);
    /* sigma is equal in every row: its ANOVA has SS 0 but the table exists */
    assert_true(r->tables[1].available);
    robust_destroy(&r);
}

/* sigma per row 0.05, 1, 1, 3 on an L4's first two columns: the additive
 * model predicts 1.2625 + 2 (0.525 - 1.2625) = -0.2125 at (1, 1); the
 * residuals are +-0.2625, so Ve = 4 * 0.2625^2 / 1 = 0.275625 on 1 dof and
 * the interval is sqrt(F(0.95; 1, 1) Ve / n_eff), n_eff = 4 / (1 + 2). */
static void prediction_interval_and_negative_sigma(void **state)
{
    static const int a[4] = { 1, 1, 2, 2 }, b[4] = { 1, 2, 1, 2 };
    double y0[2] = { 10, 10 + 0.05 * M_SQRT2 }, y1[2] = { 10, 10 + M_SQRT2 }, y2[2] = { 10, 10 + M_SQRT2 },
           y3[2] = { 10, 10 + 3 * M_SQRT2 };
    const double *rows[4] = { y0, y1, y2, y3 };
    size_t ny[4] = { 2, 2, 2, 2 };
    anova_factor f[2] = { { "P", a, NULL, 0 }, { "Q", b, NULL, 0 } };
    robust_input in = { 4, 2, f, rows, ny, 0, NULL, NAN, { NULL, 0, 0 }, 0, NULL, NULL, NULL, NULL, NULL };
    robust_result *r = NULL;
    int lv[2] = { 1, 1 };
    double p, h, cf;
    cJSON *j;
    (void)state;
    assert_int_equal(robust_compute(&in, &r, NULL, 0), TS_OK);
    assert_int_equal(robust_predict_ci(r, 1, lv, &p, &h, &cf, NULL, 0), TS_OK);
    CLOSE(p, -0.2125, 1e-12);
    CLOSE(r->tables[1].anova->e_v, 0.275625, 1e-12);
    assert_int_equal(r->tables[1].anova->e_dof, 1);
    CLOSE(gsl_cdf_fdist_Pinv(0.95, 1, 1), 161.4476, 1e-4);
    CLOSE(h, sqrt(gsl_cdf_fdist_Pinv(0.95, 1, 1) * 0.275625 / (4.0 / 3.0)), 1e-12);
    CLOSE(cf, 0.95, 1e-15);
    j = robust_prediction_json(r, lv, NULL, 0);
    assert_non_null(j);
    assert_non_null(strstr(cJSON_GetArrayItem(cJSON_GetObjectItem(j, "warnings"), 0)->valuestring,
                           "the additive model predicts a negative sigma (-0.2125)"));
    CLOSE(cJSON_GetObjectItem(cJSON_GetObjectItem(cJSON_GetObjectItem(j, "ci"), "sd"), "half_width")->valuedouble, h, 1e-12);
    cJSON_Delete(j);
    /* the text tables say it: sigma's recommended levels are (1, 1) */
    {
        cJSON *rj = robust_json(r, "y");
        char *t, want[128];
        robust_json_add_prediction(rj, robust_prediction_json(r, lv, NULL, 0));
        t = tables_render_string(rj);
        assert_non_null(t);
        snprintf(want, sizeof want, "additive-model prediction there: -0.2125 +- %.4f (95 %% confidence)", h);
        assert_non_null(strstr(t, want));
        assert_non_null(strstr(t, "\nWarning: the additive model predicts a negative sigma (-0.2125)"));
        assert_non_null(strstr(t, "  Warning: the additive model predicts a negative sigma (-0.2125)"));
        free(t);
        cJSON_Delete(rj);
    }
    robust_destroy(&r);
}

/* Control factors P, Q on columns 1, 2 of an L8 and their interaction on
 * column 3, each inner row flown twice (mean +- 1, so sigma is sqrt 2 in
 * every row) with row means 10 12 15 17 20 18 14 16: the mean's ANOVA is
 * the hand table (column sums P 54 | 68, Q 60 | 62, column 3 52 | 70):
 * SS_P = 24.5, SS_Q = 0.5, SS_PxQ = 40.5 on 1 dof each, error 8 on 4 dof
 * (Ve = 2). The response tables and the prediction stay main effects. */
static void inner_interaction_is_a_row_of_each_anova(void **state)
{
    static const int p[8] = { 1, 1, 1, 1, 2, 2, 2, 2 }, q[8] = { 1, 1, 2, 2, 1, 1, 2, 2 },
                     c3[8] = { 1, 1, 2, 2, 2, 2, 1, 1 };
    static const double m[8] = { 10, 12, 15, 17, 20, 18, 14, 16 };
    double y[8][2];
    const double *rows[8];
    size_t ny[8];
    anova_factor f[2] = { { "P", p, NULL, 0 }, { "Q", q, NULL, 0 } };
    anova_factor x[1] = { { "P x Q", c3, NULL, 1 } };
    robust_input in = { 8, 2, f, rows, ny, 0, NULL, NAN, { NULL, 0, 0 }, 1, x, NULL, NULL, NULL, NULL };
    robust_result *r = NULL;
    const anova_result *a;
    int lv[2] = { 2, 1 };
    double pr;
    (void)state;
    for (int i = 0; i < 8; i++) {
        y[i][0] = m[i] - 1;
        y[i][1] = m[i] + 1;
        rows[i] = y[i];
        ny[i] = 2;
    }
    assert_int_equal(robust_compute(&in, &r, NULL, 0), TS_OK);
    a = r->tables[0].anova;
    assert_int_equal((int)a->nfactors, 3);
    assert_string_equal(a->rows[2].name, "P x Q");
    assert_true(a->rows[2].interaction);
    CLOSE(a->rows[0].ss, 24.5, 1e-12);
    CLOSE(a->rows[1].ss, 0.5, 1e-12);
    CLOSE(a->rows[2].ss, 40.5, 1e-12);
    assert_int_equal(a->rows[2].dof, 1);
    CLOSE(a->rows[2].f, 20.25, 1e-12);
    assert_int_equal(a->e_dof, 4);
    CLOSE(a->e_ss, 8, 1e-12);
    CLOSE(a->e_v, 2, 1e-12);
    /* the response table has the two factors only; the prediction is additive */
    CLOSE(r->tables[0].delta[0], 68.0 / 4 - 54.0 / 4, 1e-12);
    assert_int_equal(r->tables[0].rank[0], 1);
    assert_int_equal(robust_predict(r, 0, lv, &pr, NULL, 0), TS_OK);
    CLOSE(pr, 15.25 + (17 - 15.25) + (15 - 15.25), 1e-12);
    robust_destroy(&r);
    /* an interaction column that is not orthogonal to the factors is refused */
    {
        static const int bad[8] = { 1, 1, 1, 1, 2, 2, 2, 2 };
        anova_factor xb[1] = { { "P x Q", bad, NULL, 1 } };
        char err[TS_ERRLEN];
        in.inter = xb;
        assert_int_equal(robust_compute(&in, &r, err, sizeof err), TS_EINVAL);
        assert_null(r);
    }
}

static void robust_refusals(void **state)
{
    static const int a[4] = { 1, 1, 2, 2 }, unb[4] = { 1, 1, 1, 2 };
    static const double y0[2] = { 0, 2 }, y1[1] = { 1 }, y2[2] = { 1, NAN };
    const double *rows[4] = { y0, y0, y0, y0 };
    size_t ny[4] = { 2, 2, 2, 2 };
    anova_factor f[1] = { { "P", unb, NULL, 0 } };
    robust_input in = { 4, 1, f, rows, ny, 0, NULL, NAN, { NULL, 0, 0 }, 0, NULL, NULL, NULL, NULL, NULL };
    robust_result *r = NULL;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(robust_compute(&in, &r, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "not balanced"));
    f[0].level = a;
    rows[1] = y1;
    ny[1] = 1;
    assert_int_equal(robust_compute(&in, &r, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "inner row 2 has 1 value"));
    rows[1] = y2;
    ny[1] = 2;
    assert_int_equal(robust_compute(&in, &r, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "not finite"));
    assert_null(r);
}

/* A row of values a double holds exactly, 2^40 + 1/8, 2/8, 4/8, whose mean
 * 2^40 + 7/24 it does not: its sigma was 0.19094068 for the exact
 * sqrt(7/192) = 0.19094065 (the rounded mean's offset in every deviation). */
static void row_sigma_ignores_an_offset_of_1e12(void **state)
{
    const double big = 1099511627776.0, y[3] = { big + 0.125, big + 0.25, big + 0.5 };
    sn_spec s1 = { .type = SN_NTB1 };
    double m, sd, sn;
    (void)state;
    robust_row(y, 3, &s1, 1, &m, &sd, &sn);
    CLOSE(m, big + 7.0 / 24, 1.2e-4);
    CLOSE(sd, sqrt(7.0 / 192), 1e-15);
    CLOSE(sn, -10 * log10(7.0 / 192), 1e-13);
}

/* values too large for a double: row 2's sigma (1e200 apart) and the
 * means' sums of squares overflow. The analysis stands (it was refused
 * whole once the means' ANOVA refused an overflow), and each table says
 * which overflow, not "sd is unbounded in some inner row". */
static void overflowing_rows_say_so_in_their_tables(void **state)
{
    static const int a[4] = { 1, 1, 2, 2 };
    static const double y0[2] = { 1e200, 1e200 }, y1[2] = { 1e200, 2e200 }, y2[2] = { 1, 2 },
                        y3[2] = { 1, 3 };
    const double *rows[4] = { y0, y1, y2, y3 };
    size_t ny[4] = { 2, 2, 2, 2 };
    anova_factor f[1] = { { "P", a, NULL, 0 } };
    robust_input in = { 4, 1, f, rows, ny, 0, NULL, NAN, { NULL, 0, 0 }, 0, NULL, NULL, NULL, NULL, NULL };
    robust_result *r = NULL;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(robust_compute(&in, &r, err, sizeof err), TS_OK);
    assert_false(r->tables[0].available);
    assert_non_null(strstr(r->tables[0].why, "overflow a double"));
    assert_false(r->tables[1].available);
    assert_non_null(strstr(r->tables[1].why, "sd of inner row 2 overflows a double"));
    robust_destroy(&r);
    /* larger-the-better of row 1's 1e200: every 1/y^2 rounds to 0, an
     * underflow, which the table names beside the unbounded cases */
    sn_spec ltb = { SN_LTB, NAN };
    in.nsn = 1;
    in.sn = &ltb;
    assert_int_equal(robust_compute(&in, &r, err, sizeof err), TS_OK);
    assert_false(r->tables[2].available);
    assert_non_null(strstr(r->tables[2].why, "SN(ltb) is unbounded in inner row 1"));
    assert_non_null(strstr(r->tables[2].why, "or its values overflow or underflow a double there"));
    robust_destroy(&r);
}

/* Rows whose mean is 10 A + B exactly (integers) and whose three values
 * are mean - 1, mean, mean + 1: in the L9, C's three levels each hold
 * every level of A and of B once, so C's level means are all 22; sigma is
 * 1 in every row, so no factor moves it; the mean is additive, so its
 * ANOVA's error is 0. */
static robust_result *s_additive_named(const char *a, const char *b, const char *c)
{
    static double y[9][3];
    static const double *rows[9];
    static size_t ny[9];
    static anova_factor f[3] = { { "A", A, NULL, 0 }, { "B", B, NULL, 0 }, { "C", C, NULL, 0 } };
    robust_input in;
    robust_result *r = NULL;
    char err[TS_ERRLEN];

    f[0].name = a;
    f[1].name = b;
    f[2].name = c;
    for (int i = 0; i < 9; i++) {
        double m = 10.0 * A[i] + B[i];
        y[i][0] = m - 1;
        y[i][1] = m;
        y[i][2] = m + 1;
        rows[i] = y[i];
        ny[i] = 3;
    }
    memset(&in, 0, sizeof in);
    in.nrows = 9;
    in.nfactors = 3;
    in.factors = f;
    in.y = rows;
    in.ny = ny;
    in.target = 25;
    assert_int_equal(robust_compute(&in, &r, err, sizeof err), TS_OK);
    return r;
}

static robust_result *s_additive(void)
{
    return s_additive_named("A", "B", "C");
}

/* Taguchi's "A2 B3" names level 2 of A; of factors named x1 and x2 it
 * would read "x12 x23", factors x12 and x23: a name that ends in a digit
 * takes an "=" before its level. */
static void levels_of_a_name_ending_in_a_digit_are_set_apart(void **state)
{
    robust_result *r = s_additive_named("x1", "x2", "x3");
    int lv[3] = { 2, 3, 1 };
    (void)state;
    cJSON *j = robust_json(r, "y");
    robust_json_add_prediction(j, robust_prediction_json(r, lv, NULL, 0));
    char *text = tables_render_string(j);
    assert_non_null(text);
    assert_non_null(strstr(text, "Recommended levels: x1=2 x2=3 x3(any: the levels tie);"));
    assert_non_null(strstr(text, "Additive-model prediction at x1=2 x2=3 x3=1: mean 23.0000"));
    free(text);
    cJSON_Delete(j);
    robust_destroy(&r);
}

/* A factor whose levels all have the same mean has no best level: the
 * table says the levels tie (it named level 1 "Best"). */
static void tied_levels_have_no_best_level(void **state)
{
    robust_result *r = s_additive();
    const robust_table *m = &r->tables[0];
    (void)state;
    assert_true(m->available);
    for (int l = 0; l < 3; l++)
        assert_true(m->level_mean[2 * ANOVA_MAXLEVELS + l] == 22.0);
    assert_int_equal(m->best[0], 2); /* level means closest to 25: A2 (22), B3 (23) */
    assert_int_equal(m->best[1], 3);
    assert_int_equal(m->best[2], ROBUST_TIE);
    /* sigma is 1 in every row: every factor ties */
    assert_true(r->tables[1].best[0] == ROBUST_TIE && r->tables[1].best[1] == ROBUST_TIE);
    cJSON *j = robust_json(r, "y");
    const cJSON *t0 = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "tables"), 0);
    const cJSON *fc = cJSON_GetArrayItem(cJSON_GetObjectItem(t0, "factors"), 2);
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(fc, "best")));
    assert_true(cJSON_IsTrue(cJSON_GetObjectItem(fc, "tie")));
    assert_true(cJSON_IsNull(cJSON_GetArrayItem(cJSON_GetObjectItem(t0, "recommended"), 2)));
    char *text = tables_render_string(j);
    assert_non_null(text);
    assert_non_null(strstr(text, "Best               2            3          tie\n"));
    assert_non_null(strstr(text, "Best             tie          tie          tie\n"));
    assert_non_null(strstr(text, "Recommended levels: A2 B3 C(any: the levels tie);"));
    free(text);
    cJSON_Delete(j);
    robust_destroy(&r);
}

/* The mean of s_additive's rows is additive, so its ANOVA's error
 * variance is 0 (on 2 degrees of freedom): the prediction's interval
 * cannot be estimated and the tables say why (they printed "+- 0.0000");
 * an L4 saturated by its factors has no error degrees of freedom, said as
 * such. */
static void interval_of_a_zero_error_variance_cannot_be_estimated(void **state)
{
    robust_result *r = s_additive();
    int lv[3] = { 2, 3, 1 };
    double p, h, cf;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(r->tables[0].anova->e_dof, 2);
    assert_true(r->tables[0].anova->e_v == 0);
    assert_int_equal(robust_predict_ci(r, 0, lv, &p, &h, &cf, err, sizeof err), TS_EINVAL);
    assert_true(p == 23 && isnan(h));
    assert_non_null(strstr(err, "the interval cannot be estimated: the error variance of the "
                                "ANOVA of mean is 0"));
    cJSON *j = robust_json(r, "y");
    robust_json_add_prediction(j, robust_prediction_json(r, lv, NULL, 0));
    const cJSON *t0 = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "tables"), 0);
    assert_null(cJSON_GetObjectItem(t0, "ci"));
    assert_non_null(strstr(cJSON_GetObjectItem(t0, "ci_why")->valuestring, "error variance"));
    char *text = tables_render_string(j);
    assert_non_null(text);
    assert_null(strstr(text, "+- 0.0000"));
    assert_non_null(strstr(text, "additive-model prediction there: 23.0000; the interval cannot be "
                                 "estimated: the error variance of the ANOVA of mean is 0"));
    assert_non_null(strstr(text, "Additive-model prediction at A2 B3 C1: mean 23.0000 (no interval);"));
    {
        /* "; " between the characteristics, none after the last */
        const char *pl = strstr(text, "Additive-model prediction at A2 B3 C1:");
        const char *nl = strchr(pl, '\n');
        assert_non_null(nl);
        assert_true(nl[-1] != ';' && nl[-1] != ' ');
    }
    assert_non_null(strstr(text, "  (mean: the interval cannot be estimated: the error variance"));
    free(text);
    cJSON_Delete(j);
    robust_destroy(&r);

    /* three two-level factors on an L4: no error degrees of freedom */
    static const int a[4] = { 1, 1, 2, 2 }, b[4] = { 1, 2, 1, 2 }, c[4] = { 1, 2, 2, 1 };
    double y0[2] = { 1, 2 }, y1[2] = { 3, 5 }, y2[2] = { 4, 7 }, y3[2] = { 9, 13 };
    const double *rows[4] = { y0, y1, y2, y3 };
    size_t ny[4] = { 2, 2, 2, 2 };
    anova_factor f[3] = { { "P", a, NULL, 0 }, { "Q", b, NULL, 0 }, { "R", c, NULL, 0 } };
    robust_input in = { 4, 3, f, rows, ny, 0, NULL, NAN, { NULL, 0, 0 }, 0, NULL, NULL, NULL, NULL, NULL };
    int ones[3] = { 1, 1, 1 };
    assert_int_equal(robust_compute(&in, &r, NULL, 0), TS_OK);
    assert_int_equal(robust_predict_ci(r, 1, ones, &p, &h, &cf, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the interval cannot be estimated: the ANOVA of sd has no error "
                                "degrees of freedom (pool factors)"));
    j = robust_json(r, "y");
    text = tables_render_string(j);
    assert_non_null(strstr(text, "; the interval cannot be estimated: the ANOVA of sd has no error "
                                 "degrees of freedom"));
    free(text);
    cJSON_Delete(j);
    robust_destroy(&r);
}

/* Rows whose deviations are too small to square: the sigma of 1e-200,
 * 2e-200, 3e-200 was 0 (the sd table then said all levels tie at 0) and
 * that of 1e-160 .. 3e-160 9.99994e-161. It has none, and the sd table
 * says it underflows and to scale the response up. */
static void underflowing_rows_say_so_in_their_tables(void **state)
{
    static const int a[4] = { 1, 1, 2, 2 };
    static const double t0[3] = { 1e-200, 2e-200, 3e-200 }, t1[3] = { 1e-160, 2e-160, 3e-160 },
                        y2[3] = { 1, 2, 3 }, y3[3] = { 1, 3, 5 };
    const double *rows[4] = { t0, t1, y2, y3 };
    size_t ny[4] = { 3, 3, 3, 3 };
    anova_factor f[1] = { { "P", a, NULL, 0 } };
    robust_input in = { 4, 1, f, rows, ny, 0, NULL, NAN, { NULL, 0, 0 }, 0, NULL, NULL, NULL, NULL, NULL };
    robust_result *r = NULL;
    double m, sd, sn;
    sn_spec s1 = { .type = SN_NTB1 };
    char err[TS_ERRLEN];
    (void)state;
    robust_row(t0, 3, &s1, 1, &m, &sd, &sn);
    assert_false(sd >= 0);
    assert_false(isfinite(sn));
    robust_row(t1, 3, &s1, 1, &m, &sd, &sn);
    assert_false(sd >= 0);
    robust_row(y2, 3, &s1, 1, &m, &sd, &sn);
    CLOSE(sd, 1, 1e-15);
    assert_int_equal(robust_compute(&in, &r, err, sizeof err), TS_OK);
    assert_false(r->tables[1].available);
    assert_non_null(strstr(r->tables[1].why, "sd of inner row 1 underflows a double"));
    assert_non_null(strstr(r->tables[1].why, "scaled up"));
    robust_destroy(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(table413_level_means_delta_rank),
        cmocka_unit_test(inner_interaction_is_a_row_of_each_anova),
        cmocka_unit_test(sn_column_is_sn_of_each_row),
        cmocka_unit_test(row_sigma_ignores_an_offset_of_1e12),
        cmocka_unit_test(additive_prediction_at_a3_b1_c3),
        cmocka_unit_test(json_and_text_tables),
        cmocka_unit_test(ties_in_delta_rank_in_factor_order),
        cmocka_unit_test(robust_refusals),
        cmocka_unit_test(overflowing_rows_say_so_in_their_tables),
        cmocka_unit_test(prediction_interval_and_negative_sigma),
        cmocka_unit_test(tied_levels_have_no_best_level),
        cmocka_unit_test(levels_of_a_name_ending_in_a_digit_are_set_apart),
        cmocka_unit_test(interval_of_a_zero_error_variance_cannot_be_estimated),
        cmocka_unit_test(underflowing_rows_say_so_in_their_tables),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
