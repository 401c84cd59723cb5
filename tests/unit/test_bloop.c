/* test_bloop.c - the broker loop's step timer (server/bloop.h): a step
 * longer than the bound is counted under its kind (what and detail) with
 * the longest kept, a shorter one is not; kinds are told apart by text,
 * not by pointer. The steps are made long by construction (a start time
 * in the past), never by sleeping against the clock. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <string.h>

#include "server/bloop.h"
#include "server/broker_int.h"

static void counts_slow_steps_by_kind(void **state)
{
    (void)state;
    bloop_t *l = bloop_new(60.0); /* a bound no pause of this process reaches */
    assert_non_null(l);
    double longest = -1;
    double now = broker_now();
    bloop_end(l, "commit", NULL, now); /* quick: not counted */
    assert_int_equal(bloop_slow(l, NULL, NULL, &longest), 0);
    assert_true(longest == 0);
    bloop_end(l, "commit", NULL, now - 61);
    bloop_end(l, "commit", NULL, now - 90);
    char req[16];
    snprintf(req, sizeof req, "%s", "status"); /* same text, another pointer */
    bloop_end(l, "client request", "status", now - 70);
    bloop_end(l, "client request", req, now - 65);
    bloop_end(l, "client request", "results", now - 62);
    assert_int_equal(bloop_slow(l, "commit", NULL, &longest), 2);
    assert_true(longest >= 90 && longest < 120);
    assert_int_equal(bloop_slow(l, "client request", "status", &longest), 2);
    assert_true(longest >= 70 && longest < 100);
    assert_int_equal(bloop_slow(l, "client request", "results", NULL), 1);
    assert_int_equal(bloop_slow(l, "client request", NULL, NULL), 0);
    assert_int_equal(bloop_slow(l, NULL, NULL, &longest), 5);
    assert_true(longest >= 90);
    /* a whole turn is counted apart: not among the steps */
    bloop_end(l, BLOOP_TURN, NULL, now - 200);
    assert_int_equal(bloop_slow(l, NULL, NULL, &longest), 5);
    assert_true(longest < 120);
    assert_int_equal(bloop_slow(l, BLOOP_TURN, NULL, &longest), 1);
    assert_true(longest >= 200);
    bloop_tick(l, broker_now() + 2 * BLOOP_LOG_EVERY); /* the pending counts logged */
    bloop_summary(l);
    bloop_destroy(&l);
    assert_null(l);
    bloop_end(NULL, "commit", NULL, now - 100); /* no timer: nothing happens */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(counts_slow_steps_by_kind),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
