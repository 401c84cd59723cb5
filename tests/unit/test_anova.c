/* test_anova.c - ANOVA against Table 2.5/2.6, an independent long-double
 * computation on random data (with and without an offset of 1e6), NIST
 * StRD SmLs01-09 with their certified values, pooling, zero error dof, a
 * constant response (also one constant but for rounding, and an error
 * that is only rounding) and every refusal, sums that overflow among them. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sf_gamma.h>

#include "num/anova.h"
#include "base/err.h"
#include "core/tables.h"

#define CLOSE(a, b, tol) assert_true(fabs((a) - (b)) <= (tol))
#define REL(a, b, tol) assert_true(fabs((a) - (b)) <= (tol) * fabs(b) + 1e-300)

/* Table 2.5: L8 columns 1-3 (Table 2.4) and y. */
static const int T25_A[8] = { 1, 1, 1, 1, 2, 2, 2, 2 };
static const int T25_B[8] = { 1, 1, 2, 2, 1, 1, 2, 2 };
static const int T25_C[8] = { 1, 1, 2, 2, 2, 2, 1, 1 };
static const double T25_Y[8] = { 7, 4, 8, 10, 3, 5, 9, 5 };

static anova_result *s_t25(const anova_opts *o)
{
    anova_factor f[3] = { { "A", T25_A, NULL, 0 }, { "B", T25_B, NULL, 0 }, { "C", T25_C, NULL, 0 } };
    anova_result *r = NULL;
    char err[TS_ERRLEN];
    assert_int_equal(anova_compute(T25_Y, 8, f, 3, o, &r, err, sizeof err), TS_OK);
    return r;
}

static void table26_is_reproduced_to_every_printed_digit(void **state)
{
    anova_result *r = s_t25(NULL);
    char buf[32];
    (void)state;
    CLOSE(r->t_ss, 43.875, 1e-12);
    assert_int_equal(r->t_dof, 7);
    CLOSE(r->rows[0].ss, 6.125, 1e-12);
    CLOSE(r->rows[1].ss, 21.125, 1e-12);
    CLOSE(r->rows[2].ss, 0.125, 1e-12);
    CLOSE(r->e_ss, 16.5, 1e-12);
    assert_int_equal(r->e_dof, 4);
    CLOSE(r->e_v, 4.125, 1e-12);
    for (int a = 0; a < 3; a++)
        assert_int_equal(r->rows[a].dof, 1);
    snprintf(buf, sizeof buf, "%.3f", r->rows[0].f);
    assert_string_equal(buf, "1.485");
    snprintf(buf, sizeof buf, "%.3f", r->rows[1].f);
    assert_string_equal(buf, "5.121");
    snprintf(buf, sizeof buf, "%.3f", r->rows[2].f);
    assert_string_equal(buf, "0.030");
    CLOSE(r->rows[0].ss_pure, 2.0, 1e-12);
    CLOSE(r->rows[1].ss_pure, 17.0, 1e-12);
    snprintf(buf, sizeof buf, "%.2f", r->rows[0].pct);
    assert_string_equal(buf, "4.56");
    snprintf(buf, sizeof buf, "%.2f", r->rows[1].pct);
    assert_string_equal(buf, "38.75");
    /* C's SS' would be negative: shown as 0 %, not significant */
    assert_true(r->rows[2].ss_pure == 0 && r->rows[2].pct == 0 && !r->rows[2].significant);
    /* the confidence the report should have printed for B: 91.4 %, not >= 97.5 % */
    CLOSE(r->rows[1].conf, 0.9136, 5e-5);
    CLOSE(r->rows[1].p, 1 - r->rows[1].conf, 1e-15);
    assert_false(r->rows[1].significant);
    anova_destroy(&r);
    assert_null(r);
}

static void table26_text_table_prints_the_report_digits(void **state)
{
    anova_result *r = s_t25(NULL);
    cJSON *j = anova_json(r, "y");
    char *t = tables_render_string(j);
    (void)state;
    assert_non_null(t);
    assert_non_null(strstr(t, "6.125"));
    assert_non_null(strstr(t, "21.125"));
    assert_non_null(strstr(t, "16.5"));
    assert_non_null(strstr(t, "4.125"));
    assert_non_null(strstr(t, "5.121"));
    assert_non_null(strstr(t, "1.485"));
    assert_non_null(strstr(t, "4.56%"));
    assert_non_null(strstr(t, "38.75%"));
    assert_non_null(strstr(t, "43.875"));
    /* row by row: SS' at SS's precision (2.000, 17.000, not 2 and 17),
     * the error row without an F */
    {
        static const char *want[4][8] = {
            { "\nA:", "1", "6.125", "6.125", "1.485", "2.000", "4.56%", "71.00%" },
            { "\nB:", "1", "21.125", "21.125", "5.121", "17.000", "38.75%", "91.36%" },
            { "\nC:", "1", "0.125", "0.125", "0.0303", "0.000", "0.00%", "12.97%" },
            { "\nError:", "4", "16.5", "4.125", "24.875", "56.70%", NULL, NULL },
        };
        for (int k = 0; k < 4; k++) {
            const char *line = strstr(t, want[k][0]);
            char buf[256], *tok, *save = NULL;
            int n = 0;
            assert_non_null(line);
            line++;
            snprintf(buf, sizeof buf, "%.*s", (int)strcspn(line, "\n"), line);
            for (tok = strtok_r(buf, " ", &save); tok && n < 8; tok = strtok_r(NULL, " ", &save), n++) {
                assert_non_null(want[k][n]);
                assert_string_equal(tok, want[k][n] + (n == 0));
            }
            assert_true(n == 8 || want[k][n] == NULL);
        }
    }
    free(t);
    cJSON_Delete(j);
    anova_destroy(&r);
}

/* Independent reference: level sums and CF-free two-pass sums in long double. */
typedef struct {
    long double ss[4], sse, sst, f[4], p[4];
    int dof[4], edof;
} ref_t;

static void s_reference(const double *y, size_t n, const int *const *lv, const int *nl, int nf,
                        ref_t *out)
{
    long double mean = 0, sst = 0, sum_ss = 0;
    int dof = 0;
    memset(out, 0, sizeof *out);
    for (size_t i = 0; i < n; i++)
        mean += y[i];
    mean /= n;
    for (size_t i = 0; i < n; i++)
        sst += (y[i] - mean) * (y[i] - mean);
    for (int a = 0; a < nf; a++) {
        long double s[8] = { 0 };
        size_t c[8] = { 0 };
        for (size_t i = 0; i < n; i++) {
            s[lv[a][i] - 1] += y[i];
            c[lv[a][i] - 1]++;
        }
        for (int l = 0; l < nl[a]; l++) {
            long double m = s[l] / c[l] - mean;
            out->ss[a] += c[l] * m * m;
        }
        out->dof[a] = nl[a] - 1;
        dof += nl[a] - 1;
        sum_ss += out->ss[a];
    }
    out->sst = sst;
    out->sse = sst - sum_ss;
    out->edof = (int)n - 1 - dof;
    for (int a = 0; a < nf; a++) {
        long double F = (out->ss[a] / out->dof[a]) / (out->sse / out->edof);
        out->f[a] = F;
        /* Q_F(F; d1, d2) = I_{d2/(d2 + d1 F)}(d2/2, d1/2), a different GSL route */
        out->p[a] = gsl_sf_beta_inc(out->edof / 2.0, out->dof[a] / 2.0,
                                    (double)(out->edof / (out->edof + out->dof[a] * F)));
    }
}

static void s_random_case(double offset, unsigned long seed)
{
    /* full factorial 2 x 3 x 4, replicated twice: orthogonal, 48 runs */
    enum { N = 48 };
    static int A[N], B[N], C[N];
    double y[N];
    const int *lv[3] = { A, B, C };
    int nl[3] = { 2, 3, 4 };
    anova_factor f[3] = { { "A", A, NULL, 0 }, { "B", B, NULL, 0 }, { "C", C, NULL, 0 } };
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    anova_result *r = NULL;
    ref_t ref;
    char err[TS_ERRLEN];
    size_t i = 0;

    gsl_rng_set(g, seed);
    for (int rep = 0; rep < 2; rep++)
        for (int a = 1; a <= 2; a++)
            for (int b = 1; b <= 3; b++)
                for (int c = 1; c <= 4; c++, i++) {
                    A[i] = a;
                    B[i] = b;
                    C[i] = c;
                    y[i] = offset + 0.3 * a - 0.2 * b + 0.1 * c * c + gsl_rng_uniform(g);
                }
    gsl_rng_free(g);
    s_reference(y, N, lv, nl, 3, &ref);
    assert_int_equal(anova_compute(y, N, f, 3, NULL, &r, err, sizeof err), TS_OK);
    REL(r->t_ss, (double)ref.sst, 1e-9);
    REL(r->e_ss, (double)ref.sse, 1e-9);
    assert_int_equal(r->e_dof, ref.edof);
    for (int a = 0; a < 3; a++) {
        REL(r->rows[a].ss, (double)ref.ss[a], 1e-9);
        REL(r->rows[a].f, (double)ref.f[a], 1e-9);
        REL(r->rows[a].p, (double)ref.p[a], 1e-9);
        assert_int_equal(r->rows[a].dof, ref.dof[a]);
    }
    anova_destroy(&r);
}

static void random_data_agrees_with_long_double_reference(void **state)
{
    (void)state;
    for (unsigned long s = 1; s <= 5; s++)
        s_random_case(0.0, s);
}

static void random_data_with_offset_1e6_agrees_too(void **state)
{
    (void)state;
    for (unsigned long s = 1; s <= 5; s++)
        s_random_case(1e6, s);
}

static void zero_error_dof_gives_unavailable_not_inf(void **state)
{
    /* L4: three factors on its three columns leave no error dof */
    static const int a[4] = { 1, 1, 2, 2 }, b[4] = { 1, 2, 1, 2 }, c[4] = { 1, 2, 2, 1 };
    const double y[4] = { 1, 3, 4, 9 };
    anova_factor f[3] = { { "A", a, NULL, 0 }, { "B", b, NULL, 0 }, { "C", c, NULL, 0 } };
    anova_result *r = NULL;
    cJSON *j, *fa;
    char *t;
    (void)state;
    assert_int_equal(anova_compute(y, 4, f, 3, NULL, &r, NULL, 0), TS_OK);
    assert_int_equal(r->e_dof, 0);
    CLOSE(r->e_ss, 0, 1e-12);
    assert_true(isnan(r->e_v));
    for (int k = 0; k < 3; k++) {
        assert_false(r->rows[k].f_avail);
        assert_false(r->rows[k].significant);
        CLOSE(r->rows[k].ss_pure, r->rows[k].ss, 1e-12);
    }
    j = anova_json(r, "y");
    fa = cJSON_GetObjectItem(j, "factors");
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(cJSON_GetArrayItem(fa, 0), "f")));
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(cJSON_GetArrayItem(fa, 0), "confidence")));
    t = cJSON_PrintUnformatted(j);
    assert_null(strstr(t, "inf"));
    assert_null(strstr(t, "nan"));
    free(t);
    t = tables_render_string(j);
    assert_null(strstr(t, "inf"));
    assert_null(strstr(t, "nan"));
    assert_non_null(strstr(t, "no degrees of freedom"));
    free(t);
    cJSON_Delete(j);
    anova_destroy(&r);
}

static void a_constant_response_has_no_shares(void **state)
{
    /* every y the same: SS_T = 0, so P (a share of nothing) is "-", not
     * 0 % for every row beside a total of 100 % */
    const double y[8] = { 5, 5, 5, 5, 5, 5, 5, 5 };
    anova_factor f[3] = { { "A", T25_A, NULL, 0 }, { "B", T25_B, NULL, 0 }, { "C", T25_C, NULL, 0 } };
    anova_result *r = NULL;
    cJSON *j;
    char *t;
    (void)state;
    assert_int_equal(anova_compute(y, 8, f, 3, NULL, &r, NULL, 0), TS_OK);
    j = anova_json(r, "y");
    t = tables_render_string(j);
    assert_non_null(t);
    assert_null(strstr(t, "100.00%"));
    assert_null(strstr(t, "0.00%"));
    assert_null(strstr(t, "nan"));
    assert_non_null(strstr(t, "the response is constant (its total SS is 0)"));
    free(t);
    cJSON_Delete(j);
    anova_destroy(&r);
}

static void pooling_by_list_moves_ss_into_error(void **state)
{
    unsigned char pool[3] = { 0, 0, 1 };
    anova_opts o = { pool, 0, 0.05 };
    anova_result *r = s_t25(&o);
    (void)state;
    assert_int_equal(r->rows[2].pooled, 1);
    assert_int_equal(r->e_dof, 5);
    CLOSE(r->e_ss, 16.625, 1e-12);
    CLOSE(r->e_v, 3.325, 1e-12);
    CLOSE(r->rows[1].f, 21.125 / 3.325, 1e-12);
    assert_string_equal(r->rows[2].reason, "pooled as asked");
    anova_destroy(&r);
}

static void auto_pooling_pools_up_with_reasons(void **state)
{
    anova_opts o = { NULL, 1, 0.10 };
    anova_result *r = s_t25(&o);
    (void)state;
    /* C then A are pooled (not significant at 10 %), B (p = 0.056) stays */
    assert_int_equal(r->rows[2].pooled, 2);
    assert_int_equal(r->rows[0].pooled, 2);
    assert_int_equal(r->rows[1].pooled, 0);
    assert_non_null(strstr(r->rows[2].reason, "not significant"));
    assert_int_equal(r->e_dof, 6);
    CLOSE(r->e_ss, 22.75, 1e-12);
    assert_true(r->rows[1].significant);
    anova_destroy(&r);
}

static void auto_pooling_creates_an_error_when_there_is_none(void **state)
{
    static const int a[4] = { 1, 1, 2, 2 }, b[4] = { 1, 2, 1, 2 }, c[4] = { 1, 2, 2, 1 };
    const double y[4] = { 1, 3, 4, 9.5 };
    anova_factor f[3] = { { "A", a, NULL, 0 }, { "B", b, NULL, 0 }, { "C", c, NULL, 0 } };
    anova_opts o = { NULL, 1, 0.05 };
    anova_result *r = NULL;
    (void)state;
    assert_int_equal(anova_compute(y, 4, f, 3, &o, &r, NULL, 0), TS_OK);
    assert_int_equal(r->rows[2].pooled, 2);
    assert_non_null(strstr(r->rows[2].reason, "no degrees of freedom"));
    assert_true(r->e_dof >= 1);
    anova_destroy(&r);
}

static void s_refuse(const double *y, size_t n, const anova_factor *f, size_t nf, const char *msg)
{
    anova_result *r = NULL;
    char err[TS_ERRLEN] = "";
    assert_int_equal(anova_compute(y, n, f, nf, NULL, &r, err, sizeof err), TS_EINVAL);
    assert_null(r);
    if (!strstr(err, msg))
        fail_msg("expected '%s' in '%s'", msg, err);
}

static void refusals_name_the_problem(void **state)
{
    static const int unbal[8] = { 1, 1, 1, 2, 2, 2, 2, 2 };
    static const int gap[8] = { 1, 1, 1, 1, 3, 3, 3, 3 };
    static const int zero[8] = { 0, 1, 1, 1, 2, 2, 2, 2 };
    static const int one[8] = { 1, 1, 1, 1, 1, 1, 1, 1 };
    static const int nonorth[8] = { 1, 1, 1, 2, 1, 2, 2, 2 };
    const double bad[8] = { 7, 4, NAN, 10, 3, 5, 9, 5 };
    anova_factor f[2] = { { "A", T25_A, NULL, 0 }, { "X", unbal, NULL, 0 } };
    (void)state;
    s_refuse(T25_Y, 8, f, 2, "not balanced");
    f[1].level = gap;
    s_refuse(T25_Y, 8, f, 2, "level 2 never occurs");
    f[1].level = zero;
    s_refuse(T25_Y, 8, f, 2, "run 1: level 0");
    f[1].level = one;
    s_refuse(T25_Y, 8, f, 2, "only one level");
    f[1].level = nonorth;
    /* balanced (4 and 4) but not orthogonal to A */
    {
        static const int x2[8] = { 1, 1, 1, 2, 2, 2, 2, 1 };
        f[1].level = x2;
        s_refuse(T25_Y, 8, f, 2, "not orthogonal");
    }
    f[1].level = T25_A;
    f[1].name = "A";
    s_refuse(T25_Y, 8, f, 2, "given twice");
    f[1].name = "X";
    s_refuse(bad, 8, f, 1, "run 3");
    s_refuse(T25_Y, 1, f, 1, "at least 2 runs");
    {
        /* more dof than the runs give: 4 runs, one 4-level factor + a 2-level one */
        static const int four[4] = { 1, 2, 3, 4 }, two[4] = { 1, 2, 1, 2 };
        anova_factor g[2] = { { "P", four, NULL, 0 }, { "Q", two, NULL, 0 } };
        s_refuse(T25_Y, 4, g, 2, "degrees of freedom");
    }
}

static void table414_from_the_row_means_of_table412(void **state)
{
    /* L9 columns 1-3 as the report uses them (Sec. 4.4: velocity, column 2,
     * is on level 1 in experiments 1, 4 and 7) */
    static const int A[9] = { 1, 1, 1, 2, 2, 2, 3, 3, 3 };
    static const int B[9] = { 1, 2, 3, 1, 2, 3, 1, 2, 3 };
    static const int C[9] = { 1, 2, 3, 2, 3, 1, 3, 1, 2 };
    const double m[9] = { 33.572, 33.692, 33.817, 33.755, 33.870, 33.092, 33.933, 33.178, 33.311 };
    anova_factor f[3] = { { "mass", A, NULL, 0 }, { "velocity", B, NULL, 0 }, { "gamma", C, NULL, 0 } };
    anova_result *r = NULL;
    (void)state;
    assert_int_equal(anova_compute(m, 9, f, 3, NULL, &r, NULL, 0), TS_OK);
    /* Table 4.14 was computed in single precision as sum y^2 - CF (sum y^2 is
     * 10149, so float rounding is ~1e-3): its SS agree to 1e-3 and its
     * shares (9.14 22.90 67.46 %) to 0.2 points, and its error term 0.0010
     * is that rounding; in double the error is 0.000266, as the
     * independent long-double computation says. */
    {
        const int *lv[3] = { A, B, C };
        int nl[3] = { 3, 3, 3 };
        ref_t ref;
        s_reference(m, 9, lv, nl, 3, &ref);
        REL(r->e_ss, (double)ref.sse, 1e-9);
        CLOSE(r->e_ss, 0.000266, 1e-6);
    }
    CLOSE(r->t_ss, 0.7803, 1e-3);
    CLOSE(r->rows[0].ss, 0.0723, 1e-3);
    CLOSE(r->rows[1].ss, 0.1797, 1e-3);
    CLOSE(r->rows[2].ss, 0.5273, 1e-3);
    CLOSE(r->rows[0].pct, 9.14, 0.2);
    CLOSE(r->rows[1].pct, 22.90, 0.2);
    CLOSE(r->rows[2].pct, 67.46, 0.2);
    CLOSE(r->mean, 33.58, 5e-4);
    anova_destroy(&r);
}

static void confidence_is_the_f_probability_the_tables_print(void **state)
{
    (void)state;
    /* Table 4.9: F 6.6 on (2, 12) -> 98.83 %; Table 4.14: F 74 on (2, 2) -> 98.67 %;
     * Table 2.6: F 5.121 on (1, 4) -> 91.36 %, not the ">= 97.5 %" it claims */
    CLOSE(anova_confidence(6.6, 2, 12), 0.9883, 5e-5);
    CLOSE(anova_confidence(74, 2, 2), 0.9867, 5e-5);
    CLOSE(anova_confidence(5.121, 1, 4), 0.9136, 5e-5);
    assert_true(isnan(anova_confidence(5, 1, 0)));
    assert_true(isnan(anova_confidence(INFINITY, 1, 4)));
}

/* NIST StRD one-way ANOVA SmLs01-09, made by their documented rule: nine
 * treatments; treatment 1 has mean .4, the even ones .3, the others .5; each
 * starts at its mean, then REPS pairs mean - .1, mean + .1; every value
 * 1 + OFFSET + that, parsed from its decimal text. Certified (500-digit
 * arithmetic on the decimal data): between SS 1.68, 16.08, 160.08 (dof 8),
 * within SS 1.8, 18, 180 (dof 180, 1800, 18000), F 21, 201, 2001, R^2 SSB /
 * (SSB + SSW), residual sd 0.1. */
static double *s_smls(double offset, int reps, int *lev, size_t *n)
{
    static const int tenth[9] = { 4, 3, 5, 3, 5, 3, 5, 3, 5 };
    double *y = malloc(9 * (size_t)(2 * reps + 1) * sizeof *y);
    char buf[64];
    size_t k = 0;
    assert_non_null(y);
    for (int g = 0; g < 9; g++) {
        for (int j = 0; j < 2 * reps + 1; j++) {
            int t = tenth[g] + (j == 0 ? 0 : (j % 2 ? -1 : 1));
            snprintf(buf, sizeof buf, "%.0f.%d", offset + 1, t);
            y[k] = strtod(buf, NULL);
            lev[k++] = g + 1;
        }
    }
    *n = k;
    return y;
}

/* Correct digits against the certified values: SmLs01-03 at least 15
 * (the sums are compensated: a plain sum of SmLs03's 18 009 squares kept
 * 12.9 digits of the within SS), SmLs04-06 9.9 and SmLs07-09 3.9. The
 * last two are the data's limit, not the computation's: 1000000.4 and
 * 1000000000000.4 are not binary fractions, and the parsed values' own
 * exact ANOVA (rational arithmetic on the doubles, below) is just as far
 * from the certified one; tsimoa meets those exact values to 1e-15. */
static void nist_smls_certified_values(void **state)
{
    static const double offs[3] = { 0, 1e6, 1e12 }, tol[3] = { 1e-15, 2e-10, 2e-4 };
    static const int reps[3] = { 10, 100, 1000 };
    static const double ssb[3] = { 1.68, 16.08, 160.08 }, ssw[3] = { 1.8, 18, 180 },
                        fc[3] = { 21, 201, 2001 };
    static const double xb[2][3] = { { 1.6800000001490116, 16.080000001825393, 160.0800000185892 },
                                     { 1.6801562694014696, 16.081914284204238, 160.09949443572512 } };
    static const double xw[2][3] = { { 1.8000000000931322, 18.000000000931323, 180.00000000931323 },
                                     { 1.8000978373345875, 18.00097824625708, 180.00978232919425 } };
    (void)state;
    for (int o = 0; o < 3; o++) {
        for (int s = 0; s < 3; s++) {
            int *lev = malloc(9 * (size_t)(2 * reps[s] + 1) * sizeof *lev);
            size_t n;
            double *y;
            anova_result *r = NULL;
            char err[256];
            assert_non_null(lev);
            y = s_smls(offs[o], reps[s], lev, &n);
            anova_factor f = { .name = "g", .level = lev };
            assert_int_equal(anova_compute(y, n, &f, 1, NULL, &r, err, sizeof err), TS_OK);
            assert_int_equal(r->rows[0].dof, 8);
            assert_int_equal(r->e_dof, (int)n - 9);
            REL(r->rows[0].ss, ssb[s], tol[o]);
            REL(r->rows[0].v, ssb[s] / 8, tol[o]);
            REL(r->e_ss, ssw[s], tol[o]);
            REL(r->e_v, 0.01, tol[o]);
            REL(r->rows[0].f, fc[s], tol[o]);
            REL(r->rows[0].ss / r->t_ss, ssb[s] / (ssb[s] + ssw[s]), tol[o]);
            REL(sqrt(r->e_v), 0.1, tol[o]);
            if (o > 0) {
                REL(r->rows[0].ss, xb[o - 1][s], 1e-15);
                REL(r->e_ss, xw[o - 1][s], 1e-15);
            }
            anova_destroy(&r);
            free(y);
            free(lev);
        }
    }
}

/* NIST SmLs07's shape (one factor, nine levels, 21 runs each) on values a
 * double holds exactly: 2^40 + k/8. The grand
 * mean, 2^40 + 13/36, is not a double; rounded it is off by up to 1.2e-4,
 * and deviations taken from it carry that offset into every sum of
 * squares (n offset^2: 7 correct digits of the between SS). Exact:
 * SS_T 487/96, between 217/96, within 45/16, F 217/12. */
static void an_unrepresentable_mean_leaves_no_offset_in_the_sums(void **state)
{
    static const int eighth[9] = { 3, 2, 4, 2, 4, 2, 4, 2, 3 };
    double y[189];
    int lev[189];
    size_t k = 0;
    anova_factor f = { .name = "g", .level = lev };
    anova_result *r = NULL;
    char err[256];
    (void)state;
    for (int g = 0; g < 9; g++)
        for (int j = 0; j < 21; j++) {
            int t = eighth[g] + (j == 0 ? 0 : (j % 2 ? -1 : 1));
            y[k] = 1099511627776.0 + t / 8.0;
            lev[k++] = g + 1;
        }
    assert_int_equal(anova_compute(y, 189, &f, 1, NULL, &r, err, sizeof err), TS_OK);
    REL(r->t_ss, 487.0 / 96, 1e-14);
    REL(r->rows[0].ss, 217.0 / 96, 1e-14);
    REL(r->e_ss, 45.0 / 16, 1e-14);
    REL(r->rows[0].f, 217.0 / 12, 1e-14);
    REL(r->data.ss, 487.0 / 96, 1e-14);
    REL(r->rows[0].level_mean[1], 1099511627776.0 + 2.0 / 8, 1e-16);
    anova_destroy(&r);
}

static void a_response_constant_but_for_rounding_is_constant(void **state)
{
    /* the sigmas of four inner rows that see the same noise, each
     * rounded on its own: equal but for their last bits. Their SS of
     * 1e-32 is no variation: the table must say the response is
     * constant, not print F = 1 and confidence 50 % */
    static const int a[4] = { 1, 1, 2, 2 }, b[4] = { 1, 2, 1, 2 };
    const double s = 0.6708203932499369;
    const double y[4] = { s, nextafter(s, 1), nextafter(s, 0), s };
    anova_factor f[2] = { { "A", a, NULL, 0 }, { "B", b, NULL, 0 } };
    anova_result *r = NULL;
    cJSON *j;
    char *t;
    (void)state;
    assert_int_equal(anova_compute(y, 4, f, 2, NULL, &r, NULL, 0), TS_OK);
    assert_true(r->t_ss == 0);
    assert_true(r->e_ss == 0);
    assert_true(r->rows[0].ss == 0 && r->rows[1].ss == 0);
    assert_false(r->rows[0].f_avail);
    assert_false(r->rows[1].f_avail);
    j = anova_json(r, "sd");
    t = tables_render_string(j);
    assert_non_null(t);
    assert_null(strstr(t, "50.00%"));
    assert_null(strstr(t, "e-3"));
    assert_non_null(strstr(t, "the response is constant (its total SS is 0)"));
    free(t);
    cJSON_Delete(j);
    anova_destroy(&r);
}

static void an_error_that_is_rounding_is_zero(void **state)
{
    /* an exactly additive response, one value off by one ulp: SS_e of
     * 1e-32 would give F = 1e32 and confidence 100 %; it is 0, so F and
     * confidence are unavailable and the shares are those of the factors */
    static const int a[4] = { 1, 1, 2, 2 }, b[4] = { 1, 2, 1, 2 };
    const double y[4] = { 1, 3, 2, nextafter(4, 5) };
    anova_factor f[2] = { { "A", a, NULL, 0 }, { "B", b, NULL, 0 } };
    anova_result *r = NULL;
    (void)state;
    assert_int_equal(anova_compute(y, 4, f, 2, NULL, &r, NULL, 0), TS_OK);
    assert_true(r->e_ss == 0);
    assert_false(r->rows[0].f_avail);
    assert_false(r->rows[1].f_avail);
    REL(r->rows[0].ss, 1.0, 1e-14);
    REL(r->rows[1].ss, 4.0, 1e-14);
    REL(r->rows[1].pct, 80.0, 1e-12);
    anova_destroy(&r);
}

static void sums_of_squares_that_overflow_are_refused(void **state)
{
    /* values near the largest double: SS_T is inf; the table printed "-"
     * for every SS beside P 0.00 % and 100.00 % and "the error variance
     * is 0"; it is refused, naming the cause and the fix */
    static const int a[4] = { 1, 1, 2, 2 };
    const double y[4] = { 1e308, 1e308, -1e308, -1e308 };
    anova_factor f = { "A", a, NULL, 0 };
    anova_result *r = NULL;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(anova_compute(y, 4, &f, 1, NULL, &r, err, sizeof err), TS_EINVAL);
    assert_null(r);
    assert_non_null(strstr(err, "the sums of squares overflow a double (values up to 1e+308)"));
    assert_non_null(strstr(err, "other units"));
}

/* Table 2.5's y times 1e-200 and 1e-160: the squared deviations underflow
 * (to 0: "the response is constant"; to subnormals: F 5.451 for 5.452).
 * Refused with the reason and the fix; times 1e-140 the table is Table
 * 2.6's (F of B 5.4516...). */
static void an_underflowing_response_is_refused_with_the_fix(void **state)
{
    static const int a[8] = { 1, 1, 1, 1, 2, 2, 2, 2 }, b[8] = { 1, 1, 2, 2, 1, 1, 2, 2 },
                     c[8] = { 1, 2, 1, 2, 1, 2, 1, 2 };
    static const double y0[8] = { 7, 4, 8, 10, 3, 5, 9, 5 };
    const double scale[3] = { 1e-200, 1e-160, 1e-140 };
    anova_factor f[3] = { { "A", a, NULL, 0 }, { "B", b, NULL, 0 }, { "C", c, NULL, 0 } };
    char err[TS_ERRLEN];
    (void)state;
    for (int q = 0; q < 3; q++) {
        double y[8];
        anova_result *r = NULL;
        for (int i = 0; i < 8; i++)
            y[i] = y0[i] * scale[q];
        int rc = anova_compute(y, 8, f, 3, NULL, &r, err, sizeof err);
        if (q < 2) {
            assert_int_equal(rc, TS_EINVAL);
            assert_non_null(strstr(err, "underflow"));
            assert_non_null(strstr(err, "scaled up"));
            assert_null(r);
        } else {
            assert_int_equal(rc, TS_OK);
            /* SS_B = 21.125, V_e = 15.5 / 4 */
            assert_true(fabs(r->rows[1].f - 21.125 / (15.5 / 4)) <= 1e-12 * (21.125 / 3.875));
            anova_destroy(&r);
        }
    }
}

/* 1e15 + Table 2.5's y / 8 (exact doubles, 0.375 .. 1.25 above 1e15): its
 * SS of 0.69 is within the rounding floor of values of 1e15, so the table
 * has no F, but its data block shows sd 0.31: "the response is constant"
 * alone was a wrong reason. The note says the spread is within rounding
 * and how to see it. Likewise an error SS taken as 0. */
static void a_spread_within_rounding_says_so_and_the_fix(void **state)
{
    static const int a[8] = { 1, 1, 1, 1, 2, 2, 2, 2 }, b[8] = { 1, 1, 2, 2, 1, 1, 2, 2 },
                     c[8] = { 1, 2, 1, 2, 1, 2, 1, 2 };
    static const double y0[8] = { 7, 4, 8, 10, 3, 5, 9, 5 };
    anova_factor f[3] = { { "A", a, NULL, 0 }, { "B", b, NULL, 0 }, { "C", c, NULL, 0 } };
    anova_result *r = NULL;
    double y[8];
    char *t;
    cJSON *j;
    (void)state;
    for (int i = 0; i < 8; i++)
        y[i] = 1e15 + y0[i] / 8;
    assert_int_equal(anova_compute(y, 8, f, 3, NULL, &r, NULL, 0), TS_OK);
    assert_true(r->t_ss == 0);
    j = anova_json(r, "y");
    t = tables_render_string(j);
    assert_non_null(strstr(t, "the response is constant (its total SS is 0) to within rounding: its "
                              "values differ by at most 0.875"));
    assert_non_null(strstr(t, "subtract the offset (analyse y - 1e+15)"));
    free(t);
    cJSON_Delete(j);
    anova_destroy(&r);
    /* A moves y by 8, the residuals are +-0.125 (1 unit in the last place) */
    for (int i = 0; i < 8; i++)
        y[i] = 1e15 + 8 * a[i] + ((i * 3) % 4 < 2 ? 0.125 : -0.125);
    assert_int_equal(anova_compute(y, 8, f, 3, NULL, &r, NULL, 0), TS_OK);
    assert_true(r->t_ss > 0);
    assert_true(r->e_ss == 0);
    j = anova_json(r, "y");
    t = tables_render_string(j);
    assert_non_null(strstr(t, "the error variance is 0 to within rounding"));
    free(t);
    cJSON_Delete(j);
    anova_destroy(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(table26_is_reproduced_to_every_printed_digit),
        cmocka_unit_test(table26_text_table_prints_the_report_digits),
        cmocka_unit_test(random_data_agrees_with_long_double_reference),
        cmocka_unit_test(random_data_with_offset_1e6_agrees_too),
        cmocka_unit_test(zero_error_dof_gives_unavailable_not_inf),
        cmocka_unit_test(a_constant_response_has_no_shares),
        cmocka_unit_test(pooling_by_list_moves_ss_into_error),
        cmocka_unit_test(auto_pooling_pools_up_with_reasons),
        cmocka_unit_test(auto_pooling_creates_an_error_when_there_is_none),
        cmocka_unit_test(refusals_name_the_problem),
        cmocka_unit_test(table414_from_the_row_means_of_table412),
        cmocka_unit_test(confidence_is_the_f_probability_the_tables_print),
        cmocka_unit_test(nist_smls_certified_values),
        cmocka_unit_test(an_unrepresentable_mean_leaves_no_offset_in_the_sums),
        cmocka_unit_test(a_response_constant_but_for_rounding_is_constant),
        cmocka_unit_test(an_underflowing_response_is_refused_with_the_fix),
        cmocka_unit_test(a_spread_within_rounding_says_so_and_the_fix),
        cmocka_unit_test(an_error_that_is_rounding_is_zero),
        cmocka_unit_test(sums_of_squares_that_overflow_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
