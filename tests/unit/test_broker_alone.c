/* test_broker_alone.c - which lost rows the broker charges, on real
 * sockets with hand-driven workers (tests/unit/broker_harness.h), with
 * max_attempts 1 so that one charge records a row as lost. A worker holds
 * more than one job at a time and flies them in turn: when it dies holding
 * two, either may have been flying, or neither (the first's result may
 * have died unsent with it), so neither row is charged. A row comes back
 * from such a loss at the last isolation level and flies as its worker's
 * only job: it goes only to a worker that holds no job, which gets nothing
 * more until it answers - a busy worker drains for it rather than taking
 * other studies' jobs past it. Only a loss then is charged.
 *
 * A worker "dies" by sending disconnect, and knows the broker has acted on
 * it when a heartbeat it sends after it is answered as a stranger's; no
 * step waits on time. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "tests/unit/broker_harness.h"

static const char *s_one =
    "{\"name\":\"one\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"design\":{\"samples\":1,\"seed\":3},"
    "\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"mean\":1,\"sigma\":1}]}";
static const char *s_many =
    "{\"name\":\"many\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"design\":{\"samples\":100,\"seed\":4},"
    "\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"mean\":1,\"sigma\":1}]}";

/* The worker leaves (disconnect) and waits until the broker has removed
 * it: its next heartbeat is answered "unknown worker". */
static void s_leave(void *w)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_DISCONNECT);
    snprintf(m.message, sizeof m.message, "test: gone");
    s_send_msg(w, &m);
    proto_msg_init(&m, PROTO_HEARTBEAT);
    s_send_msg(w, &m);
    for (;;) {
        assert_int_equal(s_worker_recv(w, &m, 1), 0);
        int gone = m.type == PROTO_DISCONNECT;
        proto_msg_clear(&m);
        if (gone)
            break;
    }
    s_close(w);
}

/* The next message w gets is a heartbeat, not a job (the broker sends
 * every job it will in the turn it sends the first). */
static void s_nothing_more(void *w, const char *why)
{
    proto_msg m;
    int rc = s_worker_recv(w, &m, 2);
    if (rc == 0) {
        fprintf(stderr, "%s, but the worker got a %s (job %llu of study %llu)\n", why,
                proto_type_name(m.type), (unsigned long long)m.job,
                (unsigned long long)m.study);
        proto_msg_clear(&m);
    }
    assert_int_equal(rc, -1);
}

static uint64_t s_wait_rows(void *c, uint64_t id, uint64_t rows)
{
    for (int i = 0; i < 12000; i++) { /* 2 minutes */
        proto_study st = s_status(c, id);
        if (st.rows_done >= rows && st.state != PROTO_QUEUED && st.state != PROTO_RUNNING)
            return st.rows_failed;
        usleep(10000);
    }
    fail_msg("study %llu did not end", (unsigned long long)id);
    return 0;
}

static void a_row_lost_beside_another_job_should_fly_again_alone_uncharged(void **state)
{
    (void)state;
    void *c = s_dealer(s_cep);
    uint64_t one = s_submit(c, s_one);
    /* w1 takes the one row (its only job, but a fresh row: not alone) */
    void *w1 = s_worker(1);
    proto_msg job;
    assert_int_equal(s_worker_recv(w1, &job, 1), 0);
    assert_int_equal(job.type, PROTO_JOB);
    assert_true(job.study == one);
    proto_msg_clear(&job);
    uint64_t many = s_submit(c, s_many);
    s_leave(w1); /* the row goes back uncharged, to fly alone */
    void *w2 = s_worker(2);
    /* the round robin gives study many its turn first (study one had the
     * last); the one row waits for w2 to drain: nothing more while w2
     * holds this job, though it has a free slot and study many has rows */
    assert_int_equal(s_worker_recv(w2, &job, 1), 0);
    assert_int_equal(job.type, PROTO_JOB);
    assert_true(job.study == many);
    s_nothing_more(w2, "a busy worker must drain for a row that flies alone");
    s_answer(w2, &job, 0);
    proto_msg_clear(&job);
    assert_int_equal(s_worker_recv(w2, &job, 1), 0);
    assert_int_equal(job.type, PROTO_JOB);
    assert_true(job.study == one);
    assert_int_equal(job.rows.n, 1);
    s_nothing_more(w2, "a worker flying a row alone gets nothing else");
    s_answer(w2, &job, 0);
    proto_msg_clear(&job);
    s_fly_until_done(c, many, w2, 0);
    assert_int_equal(s_wait_rows(c, one, 1), 0);   /* flown, not charged */
    assert_int_equal(s_wait_rows(c, many, 100), 0);
    s_leave(w2);
    s_close(c);
}

static void a_row_lost_as_its_workers_only_job_should_be_charged(void **state)
{
    (void)state;
    void *c = s_dealer(s_cep);
    uint64_t one = s_submit(c, s_one);
    proto_msg job;
    void *w1 = s_worker(1);
    assert_int_equal(s_worker_recv(w1, &job, 1), 0);
    assert_true(job.type == PROTO_JOB && job.study == one);
    proto_msg_clear(&job);
    s_leave(w1); /* a fresh row: uncharged */
    void *w2 = s_worker(2);
    assert_int_equal(s_worker_recv(w2, &job, 1), 0);
    assert_true(job.type == PROTO_JOB && job.study == one);
    proto_msg_clear(&job);
    s_leave(w2); /* alone: charged, and max_attempts is 1 */
    assert_int_equal(s_wait_rows(c, one, 1), 1);
    s_close(c);
}

int main(void)
{
    s_extra_conf[0] = "max_attempts";
    s_extra_conf[1] = "1";
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_row_lost_beside_another_job_should_fly_again_alone_uncharged),
        cmocka_unit_test(a_row_lost_as_its_workers_only_job_should_be_charged),
    };
    return cmocka_run_group_tests(tests, s_setup, s_teardown);
}
