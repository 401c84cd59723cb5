/* test_goalprog.c - lexicographic linear goal programmes with known answers. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "num/goalprog.h"

#include <math.h>
#include <string.h>

#define TOL 1e-7

/* Taha, Operations Research, Sec. 8.2 (TopAd, preemptive): x1 radio and x2
 * TV minutes; exposure 4x1 + 8x2 >= 45 (P1: d1-), budget 8x1 + 24x2 <= 100
 * (P2: d2+); hard x1 + 2x2 <= 10, x1 <= 6. Exposure is at most 40, so
 * z1 = 5 on the line x1 + 2x2 = 10, where the budget 120 - 4x1 <= 100 holds
 * for x1 >= 5: z2 = 0. */
static void taha_topad_should_give_z_5_then_0(void **state)
{
    (void)state;
    double lo[] = { 0, 0 }, hi[] = { 6, INFINITY };
    double ga[] = { 4, 8, 8, 24 }, gb[] = { 45, 100 };
    double ca[] = { 1, 2 }, clo[] = { -INFINITY }, chi[] = { 10 };
    double wm[] = { 1, 0, 0, 0 }, wp[] = { 0, 0, 0, 1 };
    gp_problem p = { 2, lo, hi, 2, ga, gb, 1, ca, clo, chi, 2, wm, wp };
    double x[2], dm[2], dp[2], z[2];
    gp_solution s = { x, dm, dp, z };
    char err[TS_ERRLEN];
    assert_int_equal(gp_solve(&p, &s, err, sizeof err), 0);
    assert_true(fabs(z[0] - 5) < TOL);
    assert_true(fabs(z[1]) < TOL);
    assert_true(fabs(x[0] + 2 * x[1] - 10) < TOL);
    assert_true(x[0] >= 5 - TOL && x[0] <= 6 + TOL);
    assert_true(fabs(dm[0] - 5) < TOL && fabs(dp[0]) < TOL);
}

/* Two goals that cannot both hold: the order of the levels decides. */
static void priority_order_should_decide_between_conflicting_goals(void **state)
{
    (void)state;
    double lo[] = { 0 }, hi[] = { 10 };
    double ga[] = { 1, 1 }, gb[] = { 3, 7 };
    double wm1[] = { 1, 0, 0, 1 }, wp1[] = { 1, 0, 0, 1 };
    gp_problem p = { 1, lo, hi, 2, ga, gb, 0, NULL, NULL, NULL, 2, wm1, wp1 };
    double x[1], dm[2], dp[2], z[2];
    gp_solution s = { x, dm, dp, z };
    assert_int_equal(gp_solve(&p, &s, NULL, 0), 0);
    assert_true(fabs(x[0] - 3) < TOL);
    assert_true(fabs(z[0]) < TOL && fabs(z[1] - 4) < TOL);
    assert_true(fabs(dm[1] - 4) < TOL && fabs(dp[1]) < TOL);

    double wm2[] = { 0, 1, 1, 0 }, wp2[] = { 0, 1, 1, 0 };
    p.wm = wm2;
    p.wp = wp2;
    assert_int_equal(gp_solve(&p, &s, NULL, 0), 0);
    assert_true(fabs(x[0] - 7) < TOL);
    assert_true(fabs(dp[0] - 4) < TOL && fabs(dm[0]) < TOL);
}

/* A hard constraint x1 + x2 <= 10 against the goal x1 + x2 = 12 (P1: d1-),
 * then weighted goals 2|x1 - 8| + |x2 - 6| (P2): x = (8, 2), z = (2, 4). */
static void weighted_level_under_hard_constraint_should_give_8_2(void **state)
{
    (void)state;
    double lo[] = { 0, 0 }, hi[] = { INFINITY, INFINITY };
    double ga[] = { 1, 1, 1, 0, 0, 1 }, gb[] = { 12, 8, 6 };
    double ca[] = { 1, 1 }, clo[] = { -INFINITY }, chi[] = { 10 };
    double wm[] = { 1, 0, 0, 0, 2, 1 }, wp[] = { 0, 0, 0, 0, 2, 1 };
    gp_problem p = { 2, lo, hi, 3, ga, gb, 1, ca, clo, chi, 2, wm, wp };
    double x[2], dm[3], dp[3], z[2];
    gp_solution s = { x, dm, dp, z };
    assert_int_equal(gp_solve(&p, &s, NULL, 0), 0);
    assert_true(fabs(x[0] - 8) < TOL && fabs(x[1] - 2) < TOL);
    assert_true(fabs(z[0] - 2) < TOL && fabs(z[1] - 4) < TOL);
    for (int i = 0; i < 3; i++) assert_true(dm[i] * dp[i] == 0.0);
}

/* A goal no level weighs still has d- * d+ = 0 and its equation holds. */
static void unweighted_goal_should_have_one_deviation_zero(void **state)
{
    (void)state;
    double lo[] = { 0 }, hi[] = { 1 };
    double ga[] = { 1, 1 }, gb[] = { 0.25, 5 };
    double wm[] = { 1, 0 }, wp[] = { 1, 0 };
    gp_problem p = { 1, lo, hi, 2, ga, gb, 0, NULL, NULL, NULL, 1, wm, wp };
    double x[1], dm[2], dp[2], z[1];
    gp_solution s = { x, dm, dp, z };
    assert_int_equal(gp_solve(&p, &s, NULL, 0), 0);
    assert_true(fabs(x[0] - 0.25) < TOL);
    assert_true(dm[1] * dp[1] == 0.0);
    assert_true(fabs(x[0] + dm[1] - dp[1] - 5) < TOL);
}

static void infeasible_constraints_should_say_so(void **state)
{
    (void)state;
    double lo[] = { 0 }, hi[] = { 1 };
    double ga[] = { 1 }, gb[] = { 0 };
    double ca[] = { 1 }, clo[] = { 2 }, chi[] = { INFINITY };
    double wm[] = { 1 }, wp[] = { 1 };
    gp_problem p = { 1, lo, hi, 1, ga, gb, 1, ca, clo, chi, 1, wm, wp };
    double x[1] = { -7 }, dm[1], dp[1], z[1];
    gp_solution s = { x, dm, dp, z };
    assert_int_equal(gp_solve(&p, &s, NULL, 0), GP_INFEASIBLE);
    assert_true(x[0] == -7);
}

static void bad_input_should_be_rejected_with_a_message(void **state)
{
    (void)state;
    double lo[] = { 2 }, hi[] = { 1 };
    double ga[] = { 1 }, gb[] = { 0 };
    double wm[] = { 1 }, wp[] = { -1 };
    gp_problem p = { 1, lo, hi, 1, ga, gb, 0, NULL, NULL, NULL, 1, wm, wp };
    double x[1], dm[1], dp[1], z[1];
    gp_solution s = { x, dm, dp, z };
    char err[TS_ERRLEN] = "";
    assert_int_equal(gp_solve(&p, &s, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "bounds"));
    hi[0] = 3;
    assert_int_equal(gp_solve(&p, &s, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "weight"));
    wp[0] = 1;
    gb[0] = NAN;
    assert_int_equal(gp_solve(&p, &s, err, sizeof err), TS_EINVAL);
    p.nvars = 0;
    assert_int_equal(gp_solve(&p, &s, err, sizeof err), TS_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(taha_topad_should_give_z_5_then_0),
        cmocka_unit_test(priority_order_should_decide_between_conflicting_goals),
        cmocka_unit_test(weighted_level_under_hard_constraint_should_give_8_2),
        cmocka_unit_test(unweighted_goal_should_have_one_deviation_zero),
        cmocka_unit_test(infeasible_constraints_should_say_so),
        cmocka_unit_test(bad_input_should_be_rejected_with_a_message),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
