/* test_outer.c - the outer-array evaluator: the L27, the statistics, and
 * the report's numbers at known points (Tables 4.9, 4.12, 5.3). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "core/outer.h"
#include "model/flight.h"

#include <math.h>
#include <string.h>

static void l27_should_be_strength_two_and_extend_the_l9(void **state)
{
    (void)state;
    int a[27][13];
    outer_l27(a);
    /* Table 2.3 L9 is the first four columns' pattern in rows 1, 4, 7, ...
     * of block structure: column 1 is 1 1 1 ... 2 2 2 ... 3 3 3. */
    for (int r = 0; r < 27; r++) assert_int_equal(a[r][0], r / 9 + 1);
    for (int c1 = 0; c1 < 13; c1++)
        for (int c2 = c1 + 1; c2 < 13; c2++) {
            int cnt[3][3] = { { 0 } };
            for (int r = 0; r < 27; r++) cnt[a[r][c1] - 1][a[r][c2] - 1]++;
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) assert_int_equal(cnt[i][j], 3);
        }
    /* Figure 2.10 row 2: 1 1 1 1 2 2 2 2 2 2 2 2 2; row 27: 3 3 2 1 3 2 1 2 1 3 1 3 2. */
    static const int r2[13] = { 1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 2, 2, 2 };
    static const int r27[13] = { 3, 3, 2, 1, 3, 2, 1, 2, 1, 3, 1, 3, 2 };
    assert_memory_equal(a[1], r2, sizeof r2);
    assert_memory_equal(a[26], r27, sizeof r27);
}

static void statistics_should_match_hand_values(void **state)
{
    (void)state;
    double y[3] = { 1, 2, 3 };
    assert_true(fabs(outer_stat_of(OUTER_MEAN, y, 3, 0) - 2) < 1e-15);
    assert_true(fabs(outer_stat_of(OUTER_SIGMA, y, 3, 0) - 1) < 1e-15);
    /* Appendix A: var2 = (2 - 1.5)^2 = 0.25; var3 = (0.25 + (3 - 2)^2) / 2. */
    assert_true(fabs(outer_stat_of(OUTER_SIGMA_PAPER, y, 3, 0) - sqrt(0.625)) < 1e-15);
    double z[2] = { 33.5, 33.7 };
    assert_true(fabs(outer_stat_of(OUTER_SN, z, 2, 33.6) - 20.0) < 1e-9);
    assert_true(outer_stat_of(OUTER_MIN, y, 3, 0) == 1 && outer_stat_of(OUTER_MAX, y, 3, 0) == 3);
    y[1] = NAN;
    assert_true(isnan(outer_stat_of(OUTER_MEAN, y, 3, 0)));
    assert_int_equal(outer_stat_parse("sigma_paper"), OUTER_SIGMA_PAPER);
    assert_int_equal(outer_stat_parse("median"), -1);
    assert_string_equal(outer_stat_name(OUTER_SN), "sn");
    /* exact binary values whose mean 2^40 + 7/24 a double cannot hold: the
     * sigma is sqrt(7/192) to the last digits (it was 0.19094068) */
    double big = 1099511627776.0, w[3] = { big + 0.125, big + 0.25, big + 0.5 };
    assert_true(fabs(outer_stat_of(OUTER_SIGMA, w, 3, 0) - sqrt(7.0 / 192)) < 1e-15);
}

static const char *s_vars[3] = { "velocity", "mass", "flight_path" };
static const char *s_base[1] = { "latitude" };
static const double s_base_v[1] = { 44.2 };
static const outer_response s_resp[5] = {
    { "latitude", OUTER_MEAN, 0 }, { "latitude", OUTER_SIGMA, 0 },
    { "latitude", OUTER_SN, 33.6 }, { "peak_accel", OUTER_MEAN, 0 }, { "latitude", OUTER_SN, 33.7 },
};

static void s_eval(double v, double m, double g, double *r)
{
    outer_spec s = { &flight_model, 1, s_base, s_base_v, 9, outer_table47, 3, s_vars, 5, s_resp };
    double x[3] = { v, m, g };
    char err[TS_ERRLEN];
    assert_int_equal(outer_eval(&s, x, r, err, sizeof err), 0);
}

/* Table 4.9: L27 at the nominal design, mean 33.5919, std 0.2269. */
static void nominal_l27_should_match_table_4_9(void **state)
{
    (void)state;
    double r[5];
    s_eval(9946.5, 1560, -5.88, r);
    assert_true(fabs(r[0] - 33.5919) < 0.01);
    assert_true(fabs(r[1] / 0.2269 - 1) < 0.02);
}

/* Table 4.12 row 2 (1460 kg, 9946.5 m/s, -5.88): 33.692, SN(33.7) 13.16;
 * Table 5.3 scenario 1 and 4 designs: SN 13.18 / J1 132.43 and mean
 * 31.209 / SN -7.684 / J1 94.81. */
static void known_designs_should_match_the_report(void **state)
{
    (void)state;
    double r[5];
    s_eval(9946.5, 1460, -5.88, r);
    assert_true(fabs(r[0] - 33.692) < 0.005);
    assert_true(fabs(r[4] - 13.16) < 0.1);
    s_eval(9939.0, 1758.4, -5.944, r);
    assert_true(fabs(r[0] - 33.600) < 0.005);
    assert_true(fabs(r[2] - 13.18) < 0.1);
    assert_true(fabs(r[3] / 132.43 - 1) < 0.002);
    s_eval(10200, 1800, -5.5, r);
    assert_true(fabs(r[0] - 31.209) < 0.005);
    assert_true(fabs(r[2] - (-7.684)) < 0.05);
    assert_true(fabs(r[3] / 94.81 - 1) < 0.002);
}

/* Control factors keep their % dispersion: the velocity levels of the
 * outer array scale with the point's velocity. */
static void control_factors_should_keep_their_percent_dispersion(void **state)
{
    (void)state;
    outer_spec s = { &flight_model, 1, s_base, s_base_v, 9, outer_table47, 3, s_vars, 5, s_resp };
    double rows[27 * FL_NPARAMS];
    double x[3] = { 10000, 1500, -6.0 };
    assert_int_equal(outer_rows(&s, x, rows, NULL, 0), 0);
    double lo = INFINITY, hi = -INFINITY, mlo = INFINITY, mhi = -INFINITY;
    for (int r = 0; r < 27; r++) {
        lo = fmin(lo, rows[r * FL_NPARAMS + FL_VELOCITY]);
        hi = fmax(hi, rows[r * FL_NPARAMS + FL_VELOCITY]);
        mlo = fmin(mlo, rows[r * FL_NPARAMS + FL_MASS]);
        mhi = fmax(mhi, rows[r * FL_NPARAMS + FL_MASS]);
        assert_true(rows[r * FL_NPARAMS + FL_LATITUDE] > 44.1 && rows[r * FL_NPARAMS + FL_LATITUDE] < 44.3);
    }
    assert_true(fabs(hi - 10000 * (1 + sqrt(1.5) * 0.02 / 3)) < 1e-6);
    assert_true(fabs(lo - 10000 * (1 - sqrt(1.5) * 0.02 / 3)) < 1e-6);
    assert_true(fabs(mhi - 1575) < 1e-9 && fabs(mlo - 1425) < 1e-9);
}

static void bad_specs_should_name_the_problem(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    const char *bad[1] = { "speed" };
    outer_spec s = { &flight_model, 1, s_base, s_base_v, 9, outer_table47, 1, bad, 5, s_resp };
    assert_int_equal(outer_check(&s, err, sizeof err), TS_ENOTFOUND);
    assert_non_null(strstr(err, "speed"));
    outer_noise twice[2] = { { "mass", OUTER_UNIFORM, 0.05, 1, 1 }, { "drag", OUTER_NORMAL, 0.01, 1, 1 } };
    outer_spec t = { &flight_model, 0, NULL, NULL, 2, twice, 0, NULL, 0, NULL };
    assert_int_equal(outer_check(&t, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "column"));
    outer_spec u = { NULL, 0, NULL, NULL, 0, NULL, 0, NULL, 0, NULL };
    assert_int_equal(outer_check(&u, err, sizeof err), TS_EINVAL);
}

/* a plug-in's check that refuses a row without a word and with its own
 * return value */
static int s_silent_check(const double *in, char *err, size_t errlen)
{
    (void)in;
    (void)err;
    (void)errlen;
    return 7;
}

static void a_silent_check_should_be_named(void **state)
{
    (void)state;
    model_t m = flight_model;
    m.check = s_silent_check;
    outer_spec s = { &m, 1, s_base, s_base_v, 9, outer_table47, 3, s_vars, 5, s_resp };
    double rows[27 * FL_NPARAMS];
    double x[3] = { 10000, 1500, -6.0 };
    char err[TS_ERRLEN];
    memset(err, 'x', sizeof err - 1);
    err[sizeof err - 1] = '\0';
    assert_int_equal(outer_rows(&s, x, rows, err, sizeof err), TS_EINVAL);
    assert_string_equal(err, "model lifesat's check refused outer row 1 (it gave no message)");
}

/* Values whose squares underflow (1e-200 .. 2.7e-199) or whose sums and
 * squared deviations overflow (near 1e308, 1e300 off the target): sigma
 * was NaN (the point's table then blamed failed child rows, none failed),
 * the mean of 27 values of 1e308 was inf and the SN ratios were printed as
 * "unbounded: every value is on the target". The references are exact
 * (python3 fractions and 50-digit decimals on these doubles). */
static void s_rel(double got, double want, double tol)
{
    if (!(fabs(got - want) <= tol * fabs(want)))
        fail_msg("got %.17g, want %.17g", got, want);
}

static void extreme_values_keep_their_statistics(void **state)
{
    (void)state;
    double tiny[27], big[27], b3[27];
    for (int i = 0; i < 27; i++) {
        tiny[i] = 1e-200 * (i + 1);
        big[i] = 1e308 - i * 1e306;
        b3[i] = -1e300 * (i % 3);
    }
    s_rel(outer_stat_of(OUTER_SIGMA, tiny, 27, 0), 7.937253933193772e-200, 1e-14);
    s_rel(outer_stat_of(OUTER_SIGMA, big, 27, 0), 7.937253933193772e+306, 1e-14);
    s_rel(outer_stat_of(OUTER_SIGMA_PAPER, tiny, 27, 0), 7.72172260574025e-200, 1e-13);
    s_rel(outer_stat_of(OUTER_SIGMA_PAPER, big, 27, 0), 7.72172260574025e+306, 1e-13);
    s_rel(outer_stat_of(OUTER_MEAN, big, 27, 0), 8.7e+307, 1e-15);
    s_rel(outer_stat_of(OUTER_SN, tiny, 27, 0), 3975.9063052954716, 1e-14);
    s_rel(outer_stat_of(OUTER_SN, b3, 27, 1e300), -6006.690067809585, 1e-14);
    /* the minimum and maximum are the values themselves, scaled or not */
    double mix[2] = { 1e308, 1e-310 };
    assert_true(outer_stat_of(OUTER_MIN, mix, 2, 0) == 1e-310);
    assert_true(outer_stat_of(OUTER_MAX, mix, 2, 0) == 1e308);
    /* every value on the target is still unbounded, at any magnitude */
    double on[3] = { 1e-300, 1e-300, 1e-300 };
    assert_true(isinf(outer_stat_of(OUTER_SN, on, 3, 1e-300)));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(l27_should_be_strength_two_and_extend_the_l9),
        cmocka_unit_test(statistics_should_match_hand_values),
        cmocka_unit_test(nominal_l27_should_match_table_4_9),
        cmocka_unit_test(known_designs_should_match_the_report),
        cmocka_unit_test(control_factors_should_keep_their_percent_dispersion),
        cmocka_unit_test(bad_specs_should_name_the_problem),
        cmocka_unit_test(a_silent_check_should_be_named),
        cmocka_unit_test(extreme_values_keep_their_statistics),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
