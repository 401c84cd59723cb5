/* test_cdsp.c - the compromise DSP solver on analytic functions: optimum,
 * lexicographic priorities, a goal too small to resolve flagged, enforced and monitored constraints, and the
 * resumable step function (same history, same step; restart mid-way). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include "core/cdsp.h"
#include "base/err.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Responses of (x, y): r0 = (x-1)^2 + (y-2)^2, r1 = x + y, r2 = x^2 + y^2,
 * r3 = x y. */
static int s_eval(void *ctx, const double *x, double *r, char *err, size_t errlen)
{
    (void)err; (void)errlen;
    if (ctx) (*(int *)ctx)++;
    r[0] = (x[0] - 1) * (x[0] - 1) + (x[1] - 2) * (x[1] - 2);
    r[1] = x[0] + x[1];
    r[2] = x[0] * x[0] + x[1] * x[1];
    r[3] = x[0] * x[1];
    return 0;
}

static const cdsp_var s_vars[2] = { { "x", -3, 3, -2.5, 0 }, { "y", -3, 3, 2.7, 0 } };
static const cdsp_goal s_goals[3] = { { "bowl", 0, 0, 0 }, { "line", 1, 3, 0 }, { "radius", 2, 0, 0 } };

static void quadratic_bowl_should_reach_its_minimum(void **state)
{
    (void)state;
    cdsp_term t = { 0, CDSP_DPLUS, 1 };
    cdsp_level L = { 1, &t };
    cdsp_problem p = { 2, s_vars, 4, 3, s_goals, 0, NULL, 1, &L, { 0, 0, 0, 0, 0, 1, 0 } };
    cdsp_result *r;
    int n = 0;
    assert_int_equal(cdsp_solve(&p, s_eval, &n, &r, NULL, 0), 0);
    assert_true(r->reason == CDSP_DONE_STEP || r->reason == CDSP_DONE_DELTA);
    assert_true(fabs(r->x[0] - 1) < 2e-3 && fabs(r->x[1] - 2) < 2e-3);
    assert_true(r->z[0] < 1e-5);
    assert_int_equal((int)r->evaluations, n);
    assert_true(r->ntrials >= 2 && r->trials[0].accepted);
    cdsp_result_destroy(&r);
    assert_null(r);
}

/* The bowl times 1e-300 (target 0, so the default scale 1): its
 * deviations are far below ftol, so nothing can be seen to improve and the
 * run ends at the start. The result must flag the goal (the fix: a scale
 * of about the response's size); with that scale it reaches the minimum
 * and flags nothing. */
static int s_eval_tiny(void *ctx, const double *x, double *r, char *err, size_t errlen)
{
    int rc = s_eval(ctx, x, r, err, errlen);
    r[0] *= 1e-300;
    return rc;
}

static void tiny_goal_should_be_flagged_unresolved(void **state)
{
    (void)state;
    cdsp_goal g[1] = { { "tiny", 0, 0, 0 } };
    cdsp_term t = { 0, CDSP_DPLUS, 1 };
    cdsp_level L = { 1, &t };
    cdsp_problem p = { 2, s_vars, 4, 1, g, 0, NULL, 1, &L, { 0, 0, 0, 0, 0, 1, 0 } };
    cdsp_result *r;
    assert_int_equal(cdsp_solve(&p, s_eval_tiny, NULL, &r, NULL, 0), 0);
    assert_int_equal(r->iterations, 0);
    assert_true(r->x[0] == -2.5 && r->x[1] == 2.7);
    assert_int_equal(r->unresolved[0], 1);
    cdsp_result_destroy(&r);

    g[0].scale = 1e-300;
    assert_int_equal(cdsp_solve(&p, s_eval_tiny, NULL, &r, NULL, 0), 0);
    assert_true(fabs(r->x[0] - 1) < 2e-3 && fabs(r->x[1] - 2) < 2e-3);
    assert_int_equal(r->unresolved[0], 0);
    cdsp_result_destroy(&r);

    /* a goal at its optimum at the start (bowl 9e-14 there) varies
     * visibly around it: not flagged */
    const cdsp_var at_min[2] = { { "x", -3, 3, 1, 0 }, { "y", -3, 3, 2.0000003, 0 } };
    p.vars = at_min;
    p.goals = s_goals;
    p.ngoals = 3;
    assert_int_equal(cdsp_solve(&p, s_eval, NULL, &r, NULL, 0), 0);
    assert_int_equal(r->unresolved[0], 0);
    cdsp_result_destroy(&r);

    /* a goal met at the start on the side its level counts (x + y just
     * below 3, only d+ counted): not flagged */
    const cdsp_var below[2] = { { "x", -3, 3, 1, 0 }, { "y", -3, 3, 1.9999999, 0 } };
    cdsp_term tl = { 1, CDSP_DPLUS, 1 };
    cdsp_level Ll = { 1, &tl };
    p.vars = below;
    p.levels = &Ll;
    assert_int_equal(cdsp_solve(&p, s_eval, NULL, &r, NULL, 0), 0);
    assert_int_equal(r->unresolved[1], 0);
    cdsp_result_destroy(&r);
    p.vars = s_vars;
    p.levels = &L;

    /* an ordinary run flags nothing */
    p.goals = s_goals;
    p.ngoals = 3;
    assert_int_equal(cdsp_solve(&p, s_eval, NULL, &r, NULL, 0), 0);
    assert_true(r->iterations > 0);
    for (size_t k = 0; k < 3; k++) assert_int_equal(r->unresolved[k], 0);
    cdsp_result_destroy(&r);
}

/* x + y = 3 first, then x^2 + y^2 -> 0: (1.5, 1.5), z = (0, 4.5).
 * Reversed: (0, 0) and the line misses by 3 (normalised: 1). */
static void priorities_should_be_lexicographic(void **state)
{
    (void)state;
    cdsp_term t1 = { 1, CDSP_DBOTH, 1 }, t2 = { 2, CDSP_DPLUS, 1 };
    cdsp_level L[2] = { { 1, &t1 }, { 1, &t2 } };
    cdsp_problem p = { 2, s_vars, 4, 3, s_goals, 0, NULL, 2, L, { 0, 0, 0, 0, 0, 1, 0 } };
    cdsp_result *r;
    assert_int_equal(cdsp_solve(&p, s_eval, NULL, &r, NULL, 0), 0);
    assert_true(fabs(r->x[0] - 1.5) < 2e-3 && fabs(r->x[1] - 1.5) < 2e-3);
    assert_true(r->z[0] < 1e-5 && fabs(r->z[1] - 4.5) < 1e-2);
    cdsp_result_destroy(&r);

    cdsp_level R[2] = { { 1, &t2 }, { 1, &t1 } };
    p.levels = R;
    assert_int_equal(cdsp_solve(&p, s_eval, NULL, &r, NULL, 0), 0);
    assert_true(fabs(r->x[0]) < 2e-3 && fabs(r->x[1]) < 2e-3);
    assert_true(fabs(r->z[1] - 1.0) < 2e-3);         /* |x + y - 3| / 3 */
    assert_true(fabs(r->dm[1] - 1.0) < 2e-3 && r->dp[1] == 0);
    cdsp_result_destroy(&r);
}

/* Minimise x^2 + y^2 subject to x y >= 1 on [0.2, 3]^2: (1, 1), r2 = 2.
 * Monitored instead of enforced: the minimum (0.2, 0.2), flagged. */
static void enforced_constraint_should_hold_and_monitored_be_flagged(void **state)
{
    (void)state;
    static const cdsp_var v[2] = { { "x", 0.2, 3, 2.5, 0 }, { "y", 0.2, 3, 0.6, 0 } };
    cdsp_term t = { 2, CDSP_DPLUS, 1 };
    cdsp_level L = { 1, &t };
    cdsp_con c = { "xy", 3, 1, 1, INFINITY, 1 };
    cdsp_problem p = { 2, v, 4, 3, s_goals, 1, &c, 1, &L, { 0, 0, 0, 0, 0, 1, 0 } };
    cdsp_result *r;
    assert_int_equal(cdsp_solve(&p, s_eval, NULL, &r, NULL, 0), 0);
    assert_true(fabs(r->x[0] - 1) < 5e-3 && fabs(r->x[1] - 1) < 5e-3);
    assert_true(r->r[3] > 1 - 1e-4);
    assert_true(fabs(r->r[2] - 2) < 1e-2);
    assert_int_equal(r->violated[0], 0);
    cdsp_result_destroy(&r);

    c.enforce = 0;
    assert_int_equal(cdsp_solve(&p, s_eval, NULL, &r, NULL, 0), 0);
    assert_true(fabs(r->x[0] - 0.2) < 1e-6 && fabs(r->x[1] - 0.2) < 1e-6);
    assert_int_equal(r->violated[0], 1);
    assert_true(fabs(r->con[0] - 0.04) < 1e-9);
    assert_true(r->violation == 0);  /* monitored: not in the merit */
    cdsp_result_destroy(&r);
}

/* The first step asks for the start and one difference point per
 * variable; the same history gives the same step. */
static void first_step_should_ask_for_base_and_difference_points(void **state)
{
    (void)state;
    cdsp_term t = { 0, CDSP_DPLUS, 1 };
    cdsp_level L = { 1, &t };
    cdsp_problem p = { 2, s_vars, 4, 3, s_goals, 0, NULL, 1, &L, { 0, 0, 0, 0, 0, 0, 0 } };
    cdsp_result *a, *b;
    assert_int_equal(cdsp_step(&p, NULL, &a, NULL, 0), 0);
    assert_int_equal(a->reason, CDSP_RUNNING);
    assert_int_equal((int)a->nneed, 3);
    assert_true(a->need[0] == -2.5 && a->need[1] == 2.7);
    assert_true(fabs(a->need[2] - (-2.5 + 0.06)) < 1e-12 && a->need[3] == 2.7);
    assert_true(a->need[4] == -2.5 && fabs(a->need[5] - (2.7 + 0.06)) < 1e-12);
    assert_int_equal(cdsp_step(&p, NULL, &b, NULL, 0), 0);
    assert_memory_equal(a->need, b->need, 6 * sizeof(double));
    cdsp_result_destroy(&a);
    cdsp_result_destroy(&b);
}

/* Drive the steps by hand, keeping the history; then "restart" from each
 * prefix of that history (a broker that stored only part of it) and check
 * that the resumed solve reaches bit-identical answers. */
static void restart_from_any_prefix_should_resume_to_the_same_answer(void **state)
{
    (void)state;
    cdsp_term t1 = { 1, CDSP_DBOTH, 1 }, t2 = { 2, CDSP_DPLUS, 1 };
    cdsp_level L[2] = { { 1, &t1 }, { 1, &t2 } };
    cdsp_problem p = { 2, s_vars, 4, 3, s_goals, 0, NULL, 2, L, { 0, 0, 0, 0, 0, 1, 0 } };
    cdsp_result *ref;
    assert_int_equal(cdsp_solve(&p, s_eval, NULL, &ref, NULL, 0), 0);

    size_t cap = 4096, n = 0;
    double *X = malloc(cap * 2 * sizeof *X), *R = malloc(cap * 4 * sizeof *R);
    for (;;) {
        cdsp_history h = { n, X, R };
        cdsp_result *s;
        assert_int_equal(cdsp_step(&p, &h, &s, NULL, 0), 0);
        if (s->reason != CDSP_RUNNING) {
            assert_memory_equal(s->x, ref->x, 2 * sizeof(double));
            cdsp_result_destroy(&s);
            break;
        }
        for (size_t i = 0; i < s->nneed; i++, n++) {
            assert_true(n < cap);
            memcpy(X + 2 * n, s->need + 2 * i, 2 * sizeof *X);
            s_eval(NULL, X + 2 * n, R + 4 * n, NULL, 0);
        }
        cdsp_result_destroy(&s);
    }
    for (size_t cut = 0; cut <= n; cut += 3) {
        size_t m = cut;
        double *X2 = malloc(cap * 2 * sizeof *X2), *R2 = malloc(cap * 4 * sizeof *R2);
        memcpy(X2, X, cut * 2 * sizeof *X2);
        memcpy(R2, R, cut * 4 * sizeof *R2);
        cdsp_result *s;
        for (;;) {
            cdsp_history h = { m, X2, R2 };
            assert_int_equal(cdsp_step(&p, &h, &s, NULL, 0), 0);
            if (s->reason != CDSP_RUNNING) break;
            for (size_t i = 0; i < s->nneed; i++, m++) {
                memcpy(X2 + 2 * m, s->need + 2 * i, 2 * sizeof *X2);
                s_eval(NULL, X2 + 2 * m, R2 + 4 * m, NULL, 0);
            }
            cdsp_result_destroy(&s);
        }
        assert_memory_equal(s->x, ref->x, 2 * sizeof(double));
        assert_memory_equal(s->z, ref->z, 2 * sizeof(double));
        assert_int_equal(s->iterations, ref->iterations);
        assert_int_equal((int)m, (int)n);
        cdsp_result_destroy(&s);
        free(X2);
        free(R2);
    }
    free(X);
    free(R);
    cdsp_result_destroy(&ref);
}

static void bad_problems_should_be_rejected(void **state)
{
    (void)state;
    cdsp_var v[1] = { { "x", 1, 0, 0.5, 0 } };
    cdsp_goal g[1] = { { "g", 0, 1, 0 } };
    cdsp_term t = { 0, CDSP_DBOTH, 1 };
    cdsp_level L = { 1, &t };
    cdsp_problem p = { 1, v, 1, 1, g, 0, NULL, 1, &L, { 0, 0, 0, 0, 0, 1, 0 } };
    cdsp_result *r = (cdsp_result *)1;
    char err[TS_ERRLEN] = "";
    assert_int_equal(cdsp_step(&p, NULL, &r, err, sizeof err), TS_EINVAL);
    assert_null(r);
    assert_non_null(strstr(err, "bounds"));
    v[0].lo = -1;
    v[0].hi = 1;
    g[0].resp = 3;
    assert_int_equal(cdsp_step(&p, NULL, &r, err, sizeof err), TS_EINVAL);
    g[0].resp = 0;
    t.weight = 0;
    assert_int_equal(cdsp_step(&p, NULL, &r, err, sizeof err), TS_EINVAL);
    t.weight = 1;
    p.nlevels = 0;
    assert_int_equal(cdsp_step(&p, NULL, &r, err, sizeof err), TS_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(quadratic_bowl_should_reach_its_minimum),
        cmocka_unit_test(tiny_goal_should_be_flagged_unresolved),
        cmocka_unit_test(priorities_should_be_lexicographic),
        cmocka_unit_test(enforced_constraint_should_hold_and_monitored_be_flagged),
        cmocka_unit_test(first_step_should_ask_for_base_and_difference_points),
        cmocka_unit_test(restart_from_any_prefix_should_resume_to_the_same_answer),
        cmocka_unit_test(bad_problems_should_be_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
