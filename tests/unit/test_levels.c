/* test_levels.c - OA level values: the report's rules for two and three
 * levels, the moment-matching rule for other counts, refusals. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "num/levels.h"
#include "tests/unit/near.h"

#include <math.h>
#include <string.h>

static void three_level_normal_is_mean_and_sqrt_three_halves_sigma(void **state)
{
    (void)state;
    double v[3];
    assert_int_equal(levels_normal(1.2, 0.12, 3, v, NULL, 0), TS_OK);
    assert_near(v[0], 1.2 - sqrt(1.5) * 0.12, 1e-15);
    assert_near(v[1], 1.2, 0);
    assert_near(v[2], 1.2 + sqrt(1.5) * 0.12, 1e-15);
}

static void two_level_normal_is_mean_minus_plus_sigma(void **state)
{
    (void)state;
    double v[2];
    assert_int_equal(levels_normal(10.0, 2.0, 2, v, NULL, 0), TS_OK);
    assert_near(v[0], 8.0, 1e-15);
    assert_near(v[1], 12.0, 1e-15);
}

static void uniform_levels_span_the_tolerance(void **state)
{
    (void)state;
    double v[4];
    assert_int_equal(levels_uniform(1560.0, 78.0, 3, v, NULL, 0), TS_OK);
    assert_near(v[0], 1482.0, 1e-12);
    assert_near(v[1], 1560.0, 0);
    assert_near(v[2], 1638.0, 1e-12);
    assert_int_equal(levels_uniform(0.0, 3.0, 4, v, NULL, 0), TS_OK);
    assert_near(v[0], -3.0, 1e-15);
    assert_near(v[1], -1.0, 1e-15);
    assert_near(v[2], 1.0, 1e-15);
    assert_near(v[3], 3.0, 1e-15);
}

/* For every n the equally weighted normal levels have the distribution's
 * mean and variance. */
static void normal_levels_match_mean_and_variance(void **state)
{
    (void)state;
    double v[LEVELS_MAX];
    for (int n = 2; n <= LEVELS_MAX; n++) {
        double m = 0, q = 0;
        assert_int_equal(levels_normal(5.0, 0.5, n, v, NULL, 0), TS_OK);
        for (int j = 0; j < n; j++)
            m += v[j] / n;
        for (int j = 0; j < n; j++)
            q += (v[j] - m) * (v[j] - m) / n;
        assert_near(m, 5.0, 1e-12);
        assert_near(q, 0.25, 1e-12);
        for (int j = 1; j < n; j++)
            assert_true(v[j] > v[j - 1]);
    }
}

static void bad_spreads_and_counts_are_refused(void **state)
{
    (void)state;
    double v[LEVELS_MAX + 1];
    char err[TS_ERRLEN];
    assert_int_equal(levels_normal(1.0, 0.0, 3, v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "sigma must be a finite number > 0 (got 0)"));
    assert_int_equal(levels_normal(1.0, -1.0, 3, v, err, sizeof err), TS_EINVAL);
    assert_int_equal(levels_normal(1.0, NAN, 3, v, err, sizeof err), TS_EINVAL);
    assert_int_equal(levels_uniform(1.0, INFINITY, 3, v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "tolerance must be"));
    assert_int_equal(levels_uniform(1.0, 1.0, 1, v, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "level count must be 2..16 (got 1)"));
    assert_int_equal(levels_normal(1.0, 1.0, LEVELS_MAX + 1, v, err, sizeof err), TS_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(three_level_normal_is_mean_and_sqrt_three_halves_sigma),
        cmocka_unit_test(two_level_normal_is_mean_minus_plus_sigma),
        cmocka_unit_test(uniform_levels_span_the_tolerance),
        cmocka_unit_test(normal_levels_match_mean_and_variance),
        cmocka_unit_test(bad_spreads_and_counts_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
