/* test_welch.c - Welch's t-test against a textbook example, the report's
 * t = 2.61 on 9 dof, and Table 4.6's sigmas. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/err.h"
#include "core/tables.h"
#include "num/welch.h"

#define CLOSE(a, b, tol) assert_true(fabs((a) - (b)) <= (tol))

static void welch_textbook_example(void **state)
{
    /* Wikipedia "Welch's t-test", example 1: t = -2.46, dof = 25.0, p = 0.021 */
    const double a[15] = { 27.5, 21.0, 19.0, 23.6, 17.0, 17.9, 16.9, 20.1,
                           21.9, 22.6, 23.1, 19.6, 19.0, 21.7, 21.4 };
    const double b[15] = { 27.1, 22.0, 20.8, 23.4, 23.4, 23.5, 25.8, 22.0,
                           24.8, 20.2, 21.9, 22.1, 22.9, 20.5, 24.4 };
    welch_result r;
    (void)state;
    assert_int_equal(welch_test(a, 15, b, 15, &r, NULL, 0), TS_OK);
    CLOSE(r.t, -2.455356, 1e-5);
    CLOSE(r.dof, 24.98853, 1e-4);
    CLOSE(r.p, 0.021, 0.0006);
    assert_true(r.significant);
}

static void t_261_on_9_dof_is_significant(void **state)
{
    double p;
    (void)state;
    p = welch_p_two_sided(2.61, 9);
    CLOSE(p, 0.028, 0.0005);
    assert_true(p < 0.05);
    CLOSE(welch_p_two_sided(-2.61, 9), p, 1e-15);
}

static void table46_sigmas_differ_significantly(void **state)
{
    const double mc[10] = { 0.642, 0.678, 0.698, 0.654, 0.648, 0.663, 0.672, 0.657, 0.669, 0.660 };
    const double oa[10] = { 0.641, 0.633, 0.619, 0.671, 0.644, 0.642, 0.654, 0.661, 0.649, 0.637 };
    welch_result r;
    cJSON *j;
    char *t;
    (void)state;
    assert_int_equal(welch_test(mc, 10, oa, 10, &r, NULL, 0), TS_OK);
    CLOSE(r.mean_a, 0.6641, 1e-12);
    CLOSE(r.mean_b, 0.6451, 1e-12);
    CLOSE(r.sd_a, 0.0161, 1e-4);
    CLOSE(r.sd_b, 0.0147, 1e-4);
    assert_true(r.p < 0.05);
    assert_non_null(strstr(r.sentence, "differ significantly"));
    j = welch_json(&r, "MC", "OA", "sigma");
    t = tables_render_string(j);
    assert_non_null(strstr(t, "differ significantly at the 5 % level"));
    free(t);
    cJSON_Delete(j);
    /* the summary form gives the same */
    {
        welch_result s;
        assert_int_equal(welch_test_summary(r.mean_a, r.sd_a * r.sd_a, 10, r.mean_b,
                                            r.sd_b * r.sd_b, 10, &s, NULL, 0), TS_OK);
        CLOSE(s.t, r.t, 1e-12);
        CLOSE(s.p, r.p, 1e-12);
    }
}

static void not_significant_sentence(void **state)
{
    const double a[4] = { 1, 2, 3, 4 }, b[4] = { 1.5, 2.5, 3.5, 2 };
    welch_result r;
    (void)state;
    assert_int_equal(welch_test(a, 4, b, 4, &r, NULL, 0), TS_OK);
    assert_false(r.significant);
    assert_non_null(strstr(r.sentence, "not significant"));
}

static void a_tiny_p_is_not_printed_as_zero(void **state)
{
    const double a[10] = { 0.642, 0.678, 0.698, 0.654, 0.648, 0.663, 0.672, 0.657, 0.669, 0.660 };
    const double b[3] = { 0.5, 0.5, 0.51 };
    welch_result r;
    (void)state;
    assert_int_equal(welch_test(a, 10, b, 3, &r, NULL, 0), TS_OK);
    assert_true(r.p < 1e-4 && r.p > 0);
    assert_null(strstr(r.sentence, "p = 0.0000"));
    assert_non_null(strstr(r.sentence, "e-"));
}

static void welch_refusals(void **state)
{
    const double a[2] = { 1, 1 }, b[2] = { 2, 2 }, c[2] = { 1, INFINITY };
    welch_result r;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(welch_test(a, 2, b, 2, &r, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "zero variance"));
    assert_int_equal(welch_test(a, 1, b, 2, &r, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "at least 2"));
    assert_int_equal(welch_test(c, 2, b, 2, &r, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "not finite"));
}

/* Two samples a double holds exactly, 2^40 + 1/8, 2/8, 4/8 and 2^40 + 2/8,
 * 3/8, 6/8, whose means 2^40 + 7/24 and 2^40 + 11/24 it does not: the
 * difference of the rounded means (each off by up to 1.2e-4) made t
 * -0.89355 for the exact -1/6 / sqrt(20/576) = -2/sqrt(5) = -0.894427. */
static void an_offset_of_1e12_costs_no_digits_of_t(void **state)
{
    const double big = 1099511627776.0;
    const double a[3] = { big + 0.125, big + 0.25, big + 0.5 };
    const double b[3] = { big + 0.25, big + 0.375, big + 0.75 };
    welch_result r;
    (void)state;
    assert_int_equal(welch_test(a, 3, b, 3, &r, NULL, 0), TS_OK);
    assert_true(fabs(r.t + 2 / sqrt(5.0)) <= 1e-14);
    assert_true(fabs(r.sd_a - sqrt(7.0 / 192)) <= 1e-15);
    assert_true(fabs(r.sd_b - sqrt(13.0 / 192)) <= 1e-15);
    assert_true(fabs(r.se - sqrt(20.0 / 576)) <= 1e-15);
    assert_true(fabs(r.mean_a - (big + 7.0 / 24)) <= 1.2e-4);
    assert_true(fabs(r.mean_b - (big + 11.0 / 24)) <= 1.2e-4);
}

/* Samples whose deviations are too small to square: their variances were
 * 0, and "both samples have zero variance" the reason; it is the
 * underflow, with the fix. */
static void an_underflowing_sample_says_so(void **state)
{
    const double a[3] = { 1e-200, 2e-200, 3e-200 }, b[3] = { 1e-200, 3e-200, 5e-200 };
    welch_result r;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(welch_test(a, 3, b, 3, &r, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "sample A"));
    assert_non_null(strstr(err, "underflow"));
    assert_non_null(strstr(err, "scaled up"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(welch_textbook_example),
        cmocka_unit_test(an_offset_of_1e12_costs_no_digits_of_t),
        cmocka_unit_test(t_261_on_9_dof_is_significant),
        cmocka_unit_test(table46_sigmas_differ_significantly),
        cmocka_unit_test(not_significant_sentence),
        cmocka_unit_test(a_tiny_p_is_not_printed_as_zero),
        cmocka_unit_test(welch_refusals),
        cmocka_unit_test(an_underflowing_sample_says_so),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
