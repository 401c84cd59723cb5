/* test_rpc_watch.c - the one-line study state (client/rpc_watch.h) that
 * `status`, `results` and `submit --wait` print: an ordinary study's line
 * with rows, rate and ETA, and a parent study's, which has no rows of its
 * own and so shows none; and the progress bar a terminal shows, alike. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include "client/rpc_watch.h"

#include <stdio.h>
#include <string.h>

static proto_study s_study(uint64_t id, const char *name, proto_state st)
{
    proto_study s;
    memset(&s, 0, sizeof s);
    s.id = id;
    snprintf(s.name, sizeof s.name, "%s", name);
    s.state = st;
    s.eta = -1;
    return s;
}

static void ordinary_study_should_show_rows_rate_and_eta(void **state)
{
    (void)state;
    char buf[512];
    proto_study s = s_study(3, "sec41-mc", PROTO_RUNNING);
    s.rows_total = 1000;
    s.rows_done = 512;
    s.rate = 41234;
    s.elapsed = 0.01;
    s.eta = 0.01;
    rpc_format_state(&s, buf, sizeof buf);
    assert_string_equal(buf, "study 3 sec41-mc: running 512/1000 rows (0 failed), 41234 rows/s, "
                             "0.0 s elapsed, ETA 0.0 s");
    s = s_study(4, "oa", PROTO_DONE);
    s.rows_total = s.rows_done = 27;
    s.rows_failed = 1;
    s.rate = 900;
    s.elapsed = 0.03;
    rpc_format_state(&s, buf, sizeof buf);
    assert_string_equal(buf, "study 4 oa: done 27/27 rows (1 failed), 900 rows/s, 0.0 s elapsed");
}

static void parent_study_should_show_its_children_not_zero_rows(void **state)
{
    (void)state;
    char buf[512];
    proto_study s = s_study(1, "cdsp-scenario1-start1", PROTO_DONE);
    s.elapsed = 0.3;
    s.children = 16;
    rpc_format_state(&s, buf, sizeof buf);
    assert_string_equal(buf, "study 1 cdsp-scenario1-start1: done, 0.3 s elapsed, 16 child studies");
    /* running: no ETA of its own either (its children's rows are the work) */
    s.state = PROTO_RUNNING;
    s.eta = 5;
    s.children = 1;
    rpc_format_state(&s, buf, sizeof buf);
    assert_string_equal(buf, "study 1 cdsp-scenario1-start1: running, 0.3 s elapsed, 1 child study");
    /* a failed parent still says why */
    s.state = PROTO_FAILED;
    snprintf(s.message, sizeof s.message, "child study 5 failed");
    rpc_format_state(&s, buf, sizeof buf);
    assert_string_equal(buf, "study 1 cdsp-scenario1-start1: failed, 0.3 s elapsed, 1 child study "
                             "(child study 5 failed)");
}

static void bar_should_show_rows_for_a_study_and_children_for_a_parent(void **state)
{
    (void)state;
    char buf[512];
    proto_study s = s_study(3, "sec41-mc", PROTO_RUNNING);
    s.rows_total = 1000;
    s.rows_done = 512;
    s.rate = 41234;
    s.elapsed = 0.01;
    s.eta = 0.01;
    rpc_format_bar(&s, buf, sizeof buf);
    assert_string_equal(buf, "3    sec41-mc                [############------------] 512/1000  51%"
                             "    41234 rows/s  ETA 0.0 s");
    /* a parent: no 0/0 rows, 0 rows/s */
    s = s_study(1, "cdsp-scenario1-start1", PROTO_RUNNING);
    s.elapsed = 0.3;
    s.children = 16;
    rpc_format_bar(&s, buf, sizeof buf);
    assert_string_equal(buf, "1    cdsp-scenario1-start1   [------------------------] 16 child studies"
                             "  running, 0.3 s elapsed");
    s.state = PROTO_DONE;
    rpc_format_bar(&s, buf, sizeof buf);
    assert_string_equal(buf, "1    cdsp-scenario1-start1   [########################] 16 child studies"
                             "  done, 0.3 s elapsed");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ordinary_study_should_show_rows_rate_and_eta),
        cmocka_unit_test(parent_study_should_show_its_children_not_zero_rows),
        cmocka_unit_test(bar_should_show_rows_for_a_study_and_children_for_a_parent),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
