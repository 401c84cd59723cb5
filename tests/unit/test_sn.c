/* test_sn.c - SN ratios against hand-computed values, and refusals. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "base/err.h"
#include "num/sn.h"

#define CLOSE(a, b, tol) assert_true(fabs((a) - (b)) <= (tol))

static double s_sn(const char *spec, const double *y, size_t n)
{
    sn_spec s;
    double v;
    char err[TS_ERRLEN];
    assert_int_equal(sn_parse(spec, &s, err, sizeof err), TS_OK);
    assert_int_equal(sn_compute(&s, y, n, &v, err, sizeof err), TS_OK);
    return v;
}

static void sn_formulas_match_hand_values(void **state)
{
    const double y[3] = { 1, 2, 3 };
    (void)state;
    /* ntb, target 2: MSD = (1 + 0 + 1)/3, -10 log10(2/3) = 1.760913 */
    CLOSE(s_sn("ntb:2", y, 3), 1.7609126, 1e-6);
    CLOSE(s_sn("target:2", y, 3), 1.7609126, 1e-6);
    /* ntb1: s^2 = 1 -> 0 dB */
    CLOSE(s_sn("ntb1", y, 3), 0.0, 1e-12);
    /* ntb2: 10 log10(4/1) = 6.020600 */
    CLOSE(s_sn("ntb2", y, 3), 6.0205999, 1e-6);
    /* stb: mean y^2 = 14/3 -> -6.690068 */
    CLOSE(s_sn("stb", y, 3), -6.6900678, 1e-6);
    /* ltb: mean 1/y^2 = (1 + 1/4 + 1/9)/3 = 49/108 -> 3.432277 */
    CLOSE(s_sn("ltb", y, 3), 3.4322768, 1e-6);
    CLOSE(s_sn("larger", y, 3), 3.4322768, 1e-6);
    CLOSE(s_sn("smaller", y, 3), -6.6900678, 1e-6);
}

static void ntb_of_table412_row1_from_mean_and_sigma(void **state)
{
    /* Eq. 2.4 from three values with mean 33.572 and sample sigma 0.219:
     * MSD = (2/3) 0.219^2 + (33.572 - 33.7)^2 */
    const double y[3] = { 33.572 - 0.219, 33.572, 33.572 + 0.219 };
    double msd = 2.0 / 3.0 * 0.219 * 0.219 + 0.128 * 0.128;
    (void)state;
    CLOSE(s_sn("ntb:33.7", y, 3), -10 * log10(msd), 1e-9);
}

static void sn_of_unit_msd_is_plus_zero(void **state)
{
    const double ones[3] = { 1, 1, 1 }, signs[2] = { -1, 1 };
    (void)state;
    /* The mean of 1/y^2 (ltb) and of y^2 (stb) is exactly 1: 0 dB with a plus sign,
     * which printf's %.4f writes as 0.0000 and not -0.0000. */
    assert_true(s_sn("ltb", ones, 3) == 0.0 && !signbit(s_sn("ltb", ones, 3)));
    assert_true(s_sn("stb", ones, 3) == 0.0 && !signbit(s_sn("stb", ones, 3)));
    assert_true(s_sn("stb", signs, 2) == 0.0 && !signbit(s_sn("stb", signs, 2)));
    assert_true(s_sn("ntb:2", ones, 3) == 0.0 && !signbit(s_sn("ntb:2", ones, 3)));
}

static void sn_refusals(void **state)
{
    sn_spec s;
    double v;
    const double same[2] = { 5, 5 }, zero[2] = { 0, 1 }, bad[2] = { 1, NAN };
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(sn_parse("ntb", &s, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "needs a target"));
    assert_int_equal(sn_parse("ntb:abc", &s, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "not a finite number"));
    /* the target is the number alone, as every numeric option's value */
    assert_int_equal(sn_parse("ntb: 33.7", &s, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "SN target ' 33.7' is not a finite number"));
    assert_int_equal(sn_parse("ntb:33.7 ", &s, err, sizeof err), TS_EINVAL);
    assert_int_equal(sn_parse("ntb:33.7", &s, err, sizeof err), TS_OK);
    assert_true(s.type == SN_NTB && s.target == 33.7);
    assert_int_equal(sn_parse("stb:3", &s, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "only the ntb"));
    assert_int_equal(sn_parse("best", &s, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "ntb:TARGET, ntb1, ntb2, stb or ltb"));
    sn_parse("ntb1", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, same, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "unbounded"));
    assert_int_equal(sn_compute(&s, same, 1, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "at least 2"));
    sn_parse("ntb:5", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, same, 2, &v, err, sizeof err), TS_EINVAL);
    sn_parse("ltb", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, zero, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "value 1 is 0"));
    assert_int_equal(sn_compute(&s, bad, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "not finite"));
}

/* Values a double holds exactly, 2^40 + 1/8, 2/8, 4/8, whose mean 2^40 +
 * 7/24 it does not: deviations from the rounded mean carried its offset,
 * 1e-4, into s^2 (NTB I 14.3820307 dB for 14.3820319). Exact: s^2 = 7/192. */
static void ntb_variance_ignores_an_offset_of_1e12(void **state)
{
    const double big = 1099511627776.0, y[3] = { big + 0.125, big + 0.25, big + 0.5 };
    sn_spec s1 = { .type = SN_NTB1 }, s2 = { .type = SN_NTB2 };
    double v;
    (void)state;
    assert_int_equal(sn_compute(&s1, y, 3, &v, NULL, 0), TS_OK);
    CLOSE(v, -10 * log10(7.0 / 192), 1e-13);
    assert_int_equal(sn_compute(&s2, y, 3, &v, NULL, 0), TS_OK);
    CLOSE(v, 10 * log10((big + 7.0 / 24) * (big + 7.0 / 24) / (7.0 / 192)), 1e-13);
}

/* values too large (or a ratio too large) for a double: the SN ratio
 * overflows, which is not "unbounded: the variance is inf"; ntb2 of
 * 1e200 +- 1e-100 returned +inf as a value */
static void sn_that_overflows_says_so(void **state)
{
    sn_spec s;
    double v = 0;
    const double big[3] = { 1e308, -1e308, 1e308 }, sharp[2] = { 1e200, nextafter(1e200, 2e200) };
    char err[TS_ERRLEN];
    (void)state;
    sn_parse("ntb1", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, big, 3, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the SN ratio overflows: the variance exceeds the largest double"));
    assert_null(strstr(err, "inf"));
    sn_parse("stb", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, big, 3, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "overflows: the mean square exceeds"));
    sn_parse("ntb2", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, sharp, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the SN ratio overflows: the variance exceeds"));
    /* a sum past a double is an overflow too, not an underflow */
    const double huge[2] = { 1e308, 1.5e308 };
    sn_parse("ntb1", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, huge, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "overflows"));
    assert_null(strstr(err, "underflow"));
    sn_parse("ntb2", &s, err, sizeof err);
    /* mean^2 past a double, the ratio not: 2^520 +- 2^500 (exact), mean
     * 2^520, variance 2 (2^500)^2 = 2^1001: 10 log10(2^1040 / 2^1001) */
    const double wide[2] = { ldexp(1, 520) - ldexp(1, 500), ldexp(1, 520) + ldexp(1, 500) };
    assert_int_equal(sn_compute(&s, wide, 2, &v, err, sizeof err), TS_OK);
    CLOSE(v, 390 * log10(2.0), 1e-12);
}

/* ltb of values so large that every 1/y^2 rounds to 0: the mean of
 * 1/y^2 is not 0, it underflows (it was called "unbounded", the word for
 * a value of 0); stb and ntb1 of values whose squares round to 0 alike.
 * Values that are all 0 (stb) or all equal (ntb1) stay unbounded. */
static void sn_that_underflows_says_so(void **state)
{
    sn_spec s;
    double v = 0;
    const double huge[2] = { 1e200, -1e300 }, tiny[2] = { 1e-170, 2e-170 }, zero[2] = { 0, 0 };
    const double same[2] = { 1e-170, 1e-170 };
    char err[TS_ERRLEN];
    (void)state;
    sn_parse("ltb", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, huge, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the SN ratio underflows: the mean of 1/y^2 is below the smallest "
                                "double"));
    assert_non_null(strstr(err, "(scaled down)"));
    assert_null(strstr(err, "unbounded"));
    sn_parse("stb", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, tiny, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the SN ratio underflows: the mean square is below"));
    assert_non_null(strstr(err, "(scaled up)"));
    assert_int_equal(sn_compute(&s, zero, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the SN ratio is unbounded: the mean square is 0"));
    sn_parse("ntb1", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, tiny, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the SN ratio underflows: the variance is below"));
    assert_int_equal(sn_compute(&s, same, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the SN ratio is unbounded: the variance is 0"));
    sn_parse("ntb2", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, tiny, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the SN ratio underflows: the variance is below"));
    assert_int_equal(sn_compute(&s, same, 2, &v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the SN ratio is unbounded: the variance is 0"));
}

/* Mean squares that do not round to 0 but fall below the smallest normal
 * double keep only a few digits: ntb:0 and stb of 1e-160, 2e-160 (msd
 * 2.5e-320) gave 3196.02064826276 (exact 3196.0205999132796). They keep
 * their digits now; ltb of values near 1.3e154 (1/y^2 just below DBL_MIN)
 * too. References: python3 fractions and 30-digit decimals on these
 * doubles. */
static void subnormal_squares_keep_their_digits(void **state)
{
    sn_spec s;
    double v = 0;
    const double a[2] = { 1e-160, 2e-160 }, c[2] = { 1.3e154, 1.2e154 };
    char err[TS_ERRLEN];
    (void)state;
    sn_parse("ntb:0", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, a, 2, &v, err, sizeof err), TS_OK);
    CLOSE(v, 3196.0205999132796, 1e-11);
    sn_parse("stb", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, a, 2, &v, err, sizeof err), TS_OK);
    CLOSE(v, 3196.0205999132796, 1e-11);
    sn_parse("ntb:1e-160", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, a, 2, &v, err, sizeof err), TS_OK);
    CLOSE(v, 3203.0102999566398, 1e-11);
    sn_parse("ltb", &s, err, sizeof err);
    assert_int_equal(sn_compute(&s, c, 2, &v, err, sizeof err), TS_OK);
    CLOSE(v, 3081.9173485482646, 1e-11);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sn_formulas_match_hand_values),
        cmocka_unit_test(ntb_of_table412_row1_from_mean_and_sigma),
        cmocka_unit_test(sn_of_unit_msd_is_plus_zero),
        cmocka_unit_test(sn_refusals),
        cmocka_unit_test(ntb_variance_ignores_an_offset_of_1e12),
        cmocka_unit_test(sn_that_overflows_says_so),
        cmocka_unit_test(sn_that_underflows_says_so),
        cmocka_unit_test(subnormal_squares_keep_their_digits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
