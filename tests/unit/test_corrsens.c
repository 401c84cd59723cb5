/* test_corrsens.c - sampled sensitivity against a regression worked by hand
 * on five rows (x1 = 1..5, x2 = 2 1 4 3 6, y = 4 3 8 9 12):
 *   S11 = 10, S22 = 74/5, S12 = 10, S1y = 22, S2y = 134/5, Syy = 274/5;
 *   least squares y = b0 + 6/5 x1 + x2, R^2 = 133/137;
 *   SRC_j = b_j sqrt(Sjj / Syy); partial r_1y.2 = sqrt(108/145), r_2y.1 = sqrt(3)/2;
 *   ranks x1 1 2 3 4 5, x2 2 1 4 3 5, y 2 1 3 4 5: Spearman 9/10 both,
 *   PRCC 3/sqrt(19) both, rank R^2 9/10. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "num/corrsens.h"
#include "tests/unit/near.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const double X[10] = { 1, 2, 2, 1, 3, 4, 4, 3, 5, 6 };
static const double Y[5] = { 4, 3, 8, 9, 12 };

static void the_hand_regression(void **state)
{
    (void)state;
    corrsens *c = NULL;
    assert_int_equal(corrsens_compute(X, Y, 5, 2, &c, NULL, 0), TS_OK);
    assert_true(c->have_partial);
    assert_near(c->pearson[0], 22 / sqrt(548.0), 1e-14);
    assert_near(c->pearson[1], 134 / sqrt(20276.0), 1e-14);
    assert_near(c->spearman[0], 0.9, 1e-14);
    assert_near(c->spearman[1], 0.9, 1e-14);
    assert_near(c->src[0], 1.2 * sqrt(10 / (274 / 5.0)), 1e-13);
    assert_near(c->src[1], 1.0 * sqrt((74 / 5.0) / (274 / 5.0)), 1e-13);
    assert_near(c->r2, 133.0 / 137.0, 1e-13);
    assert_near(c->partial[0], sqrt(108.0 / 145.0), 1e-13);
    assert_near(c->partial[1], sqrt(3.0) / 2, 1e-13);
    assert_near(c->partial_rank[0], 3 / sqrt(19.0), 1e-13);
    assert_near(c->partial_rank[1], 3 / sqrt(19.0), 1e-13);
    assert_near(c->r2_rank, 0.9, 1e-13);
    {
        const char *names[2] = { "x1", "x2" };
        cJSON *j = corrsens_json(c, names, "y");
        const cJSON *f = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "factors"), 1);
        assert_string_equal(cJSON_GetObjectItem(j, "kind")->valuestring, "sensitivity");
        assert_near(cJSON_GetObjectItem(f, "partial")->valuedouble, sqrt(3.0) / 2, 1e-13);
        cJSON_Delete(j);
    }
    corrsens_destroy(&c);
    assert_null(c);
}

static void ties_share_their_mean_rank(void **state)
{
    (void)state;
    double x[6] = { 3, 1, 3, 2, 3, 0 }, r[6];
    assert_int_equal(corrsens_ranks(x, 1, 6, r), TS_OK);
    assert_near(r[0], 5, 0);
    assert_near(r[2], 5, 0);
    assert_near(r[4], 5, 0);
    assert_near(r[1], 2, 0);
    assert_near(r[3], 3, 0);
    assert_near(r[5], 1, 0);
    /* -0 and +0 are one value (a tie), negatives below them, a strided column */
    double y[12] = { 0.0, 9, -0.0, 9, 1, 9, 1, 9, -2, 9, -1e-300, 9 }, q[6];
    assert_int_equal(corrsens_ranks(y, 2, 6, q), TS_OK);
    assert_near(q[0], 3.5, 0);
    assert_near(q[1], 3.5, 0);
    assert_near(q[2], 5.5, 0);
    assert_near(q[3], 5.5, 0);
    assert_near(q[4], 1, 0);
    assert_near(q[5], 2, 0);
}

static void collinear_inputs_give_no_partials(void **state)
{
    (void)state;
    double x[10] = { 1, 2, 2, 4, 3, 6, 4, 8, 5, 10 }; /* x2 = 2 x1 */
    corrsens *c = NULL;
    char err[TS_ERRLEN];
    assert_int_equal(corrsens_compute(x, Y, 5, 2, &c, err, sizeof err), TS_OK);
    assert_false(c->have_partial);
    assert_true(isnan(c->src[0]) && isnan(c->r2) && isnan(c->partial_rank[1]));
    assert_near(c->pearson[0], c->pearson[1], 1e-14);
    corrsens_destroy(&c);
    double yc[5] = { 1, 1, 1, 1, 1 };
    assert_int_equal(corrsens_compute(X, yc, 5, 2, &c, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the response is constant"));
    assert_int_equal(corrsens_compute(X, Y, 2, 2, &c, err, sizeof err), TS_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_hand_regression),
        cmocka_unit_test(ties_share_their_mean_rank),
        cmocka_unit_test(collinear_inputs_give_no_partials),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
