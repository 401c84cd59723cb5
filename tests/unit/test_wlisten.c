/* test_wlisten.c - a worker child's count of its broker's silence
 * (worker/wlisten.h) holds only the time it listened: looks a quarter
 * interval apart count every millisecond; a gap longer than half an
 * interval (a pause of the process or the machine) is credited but for a
 * quarter interval, is returned, and is worth a warning only past an
 * interval and a second; a message heard resets the count; the credit
 * never moves the count past now. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "worker/wlisten.h"

static void t_looks_count(void **state)
{
    (void)state;
    wlisten l;
    wlisten_reset(&l, 1000);
    for (int64_t t = 1250; t <= 6000; t += 250) /* interval 1000: a look each quarter */
        assert_int_equal(wlisten_look(&l, t, 1000), 0);
    assert_int_equal(wlisten_silence(&l, 6000), 5000);
    /* exactly half an interval is still a look's normal gap */
    assert_int_equal(wlisten_look(&l, 6500, 1000), 0);
    assert_int_equal(wlisten_silence(&l, 6500), 5500);
}

static void t_gap_credited(void **state)
{
    (void)state;
    wlisten l;
    wlisten_reset(&l, 0);
    assert_int_equal(wlisten_look(&l, 250, 1000), 0);
    /* stopped 8 s: all of it but a quarter interval is not held against the broker */
    assert_int_equal(wlisten_look(&l, 8250, 1000), 8000);
    assert_int_equal(wlisten_silence(&l, 8250), 250 + 250);
    assert_true(wlisten_gap_worth_logging(8000, 1000));
    /* and the count goes on from there */
    assert_int_equal(wlisten_look(&l, 8500, 1000), 0);
    assert_int_equal(wlisten_silence(&l, 8500), 750);
    wlisten_heard(&l, 8600);
    assert_int_equal(wlisten_silence(&l, 8600), 0);
    assert_int_equal(wlisten_look(&l, 8850, 1000), 0);
    assert_int_equal(wlisten_silence(&l, 8850), 250);
}

static void t_credit_capped_at_now(void **state)
{
    (void)state;
    wlisten l;
    wlisten_reset(&l, 0);
    wlisten_heard(&l, 100); /* heard, then a gap from the look at 100 */
    assert_int_equal(wlisten_look(&l, 700, 1000), 600);
    assert_int_equal(wlisten_silence(&l, 700), 250);
    /* a message heard just before a look: a credit cannot push it past now */
    wlisten_heard(&l, 5000);
    l.last_look = 0; /* as if the look before it was long ago */
    assert_int_equal(wlisten_look(&l, 5010, 1000), 5010);
    assert_int_equal(wlisten_silence(&l, 5010), 0);
}

static void t_worth_logging(void **state)
{
    (void)state;
    assert_false(wlisten_gap_worth_logging(0, 1000));
    assert_false(wlisten_gap_worth_logging(1000, 1000));  /* not past an interval */
    assert_true(wlisten_gap_worth_logging(1001, 1000));
    assert_false(wlisten_gap_worth_logging(900, 200));    /* past an interval, under 1 s */
    assert_true(wlisten_gap_worth_logging(1000, 200));
    assert_false(wlisten_gap_worth_logging(4000, 5000));  /* credited, not logged */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_looks_count),
        cmocka_unit_test(t_gap_credited),
        cmocka_unit_test(t_credit_capped_at_now),
        cmocka_unit_test(t_worth_logging),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
