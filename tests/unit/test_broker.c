/* test_broker.c - the broker as a black box on real sockets: it runs in a
 * forked child on loopback ports it picks itself (endpoints file); this
 * process plays clients and hand-driven workers. Pins down: unknown ids
 * answer "unknown"; malformed, oversized and mis-framed client messages get
 * an error saying what was wrong while a study keeps running; results are
 * recorded once (duplicates and late results ignored); a malformed or
 * silent worker loses its jobs to another, and so does one that rejects
 * a job; a spec goes with a worker's first job of it (and again when the
 * worker says it lost it); cancel; limits.
 *
 * The harness is tests/unit/broker_harness.h. Nothing here races the
 * machine: the hand-driven workers are dropped only
 * after 5 s of silence (heartbeat 100 ms x liveness 50), far beyond any
 * pause of a loaded test process, and the one test that wants a silent
 * worker waits for the broker to act. A wait that never ends fails the
 * test (s_worker_recv gives up after 60 s) instead of hanging it, and
 * teardown closes the sockets a failed test left open, so zmq_ctx_term
 * cannot block. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>

#include "tests/unit/broker_harness.h"

static const char *s_spec50 =
    "{\"name\":\"t50\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"design\":{\"samples\":50,\"seed\":5},"
    "\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"mean\":1,\"sigma\":1},{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":2}]}";

static void ping_and_unknown_ids_should_be_answered(void **state)
{
    (void)state;
    void *c = s_dealer(s_cep);
    proto_msg r;
    s_text(c, "{\"v\":4,\"type\":\"ping\",\"req\":\"p1\"}", &r);
    assert_int_equal(r.type, PROTO_PONG);
    assert_string_equal(r.req, "p1");
    proto_msg_clear(&r);
    const char *reqs[] = {"status", "results", "cancel"};
    for (int i = 0; i < 3; i++) {
        char buf[128];
        snprintf(buf, sizeof buf, "{\"v\":4,\"type\":\"%s\",\"study\":\"987654321\"}", reqs[i]);
        s_text(c, buf, &r);
        assert_int_equal(r.type, PROTO_UNKNOWN);
        assert_true(r.study == 987654321);
        proto_msg_clear(&r);
    }
    s_close(c);
}

static void bad_client_messages_should_get_errors_while_a_study_runs(void **state)
{
    (void)state;
    void *c = s_dealer(s_cep);
    uint64_t id = s_submit(c, s_spec50);
    void *w = s_worker(1);
    proto_msg job;
    assert_int_equal(s_worker_recv(w, &job, 1), 0);
    assert_int_equal(job.type, PROTO_JOB);
    /* the study is running with a job out; now the garbage */
    s_expect_error(c, "{\"v\":4,\"type\":\"status\",\"study\":\"1\"", "not valid JSON");
    s_expect_error(c, "{\"v\":4,\"type\":\"status\",\"study\":1}", "decimal id in a string");
    s_expect_error(c, "{\"v\":4,\"type\":\"launch\"}", "unknown message type");
    s_expect_error(c, "{\"v\":7,\"type\":\"ping\"}", "version");
    s_expect_error(c, "{\"v\":4,\"type\":\"ping\",\"x\":1e999}", "non-finite");
    s_expect_error(c, "{\"v\":4,\"type\":\"ping\"} trailing", "trailing bytes");
    s_expect_error(c, "{\"v\":4,\"type\":\"ready\",\"capacity\":1}", "not accepted");
    s_expect_error(c, "{\"v\":4,\"type\":\"submit\",\"spec\":{\"name\":\"big\",\"kind\":\"mc\","
                      "\"model\":\"sumsq6\",\"design\":{\"samples\":1000000},\"factors\":[{\"name\":"
                      "\"x1\",\"dist\":\"normal\",\"sigma\":1}]}}", "100000");
    s_expect_error(c, "{\"v\":4,\"type\":\"submit\",\"spec\":{\"name\":\"n\",\"kind\":\"nope\"}}", "kind");
    /* oversized: over max_msg_bytes (64 KiB) but under the 128 KiB socket cap */
    size_t big = 100000;
    char *b = malloc(big);
    memset(b, ' ', big);
    memcpy(b, "{\"v\":4,\"type\":\"ping\"}", 21);
    proto_msg r;
    s_raw(c, b, big, &r);
    assert_int_equal(r.type, PROTO_ERROR);
    assert_string_equal(r.code, "limit");
    assert_non_null(strstr(r.message, "exceeds the limit"));
    proto_msg_clear(&r);
    free(b);
    /* two frames from a DEALER: [x][body] looks like a non-empty delimiter */
    zmq_send(c, "x", 1, ZMQ_SNDMORE);
    s_text(c, "{\"v\":4,\"type\":\"ping\"}", &r);
    assert_int_equal(r.type, PROTO_ERROR);
    assert_non_null(strstr(r.message, "frame"));
    proto_msg_clear(&r);
    /* the study is unaffected: finish it */
    s_answer(w, &job, 0);
    proto_msg_clear(&job);
    s_fly_until_done(c, id, w, 1); /* every result twice: duplicates are ignored */
    proto_study st = s_status(c, id);
    assert_int_equal(st.rows_done, 50);
    assert_int_equal(st.rows_total, 50);
    assert_int_equal(st.rows_failed, 0);
    s_close(w);
    s_close(c);
}

static void results_should_hold_each_row_once_with_its_inputs(void **state)
{
    (void)state;
    void *c = s_dealer(s_cep);
    uint64_t id = s_submit(c, s_spec50);
    void *w = s_worker(2);
    s_fly_until_done(c, id, w, 0);
    /* pages of 20 rows via offset/next */
    uint64_t offset = 0, seen = 0;
    const model_t *md = model_find("sumsq6");
    for (;;) {
        char buf[160];
        snprintf(buf, sizeof buf,
                 "{\"v\":4,\"type\":\"results\",\"study\":\"%llu\",\"rows\":true,\"offset\":%llu,"
                 "\"limit\":20}", (unsigned long long)id, (unsigned long long)offset);
        proto_msg r;
        s_text(c, buf, &r);
        assert_int_equal(r.type, PROTO_TABLES);
        if (offset == 0) /* the tables ride on the first page only */
            assert_non_null(r.tables);
        else
            assert_null(r.tables);
        assert_int_equal(r.rows.nin, md->nparams);
        for (size_t i = 0; i < r.rows.n; i++) {
            assert_int_equal(r.rows.row[i], seen);
            double out;
            int stt = md->run(r.rows.in + i * md->nparams, &out);
            assert_int_equal(stt, 0);
            assert_memory_equal(&out, &r.rows.out[i], sizeof out); /* bit for bit */
            seen++;
        }
        offset = r.next;
        proto_msg_clear(&r);
        if (!offset)
            break;
    }
    assert_int_equal(seen, 50);
    s_close(w);
    s_close(c);
}

/* The levels of a submitted spec are flown and stored bit for bit,
 * numbers that cJSON's printer would round (0.30000000000000004 to 0.3,
 * 1.0000000000000002 to 1, -0 to 0) too: the broker keeps the spec's text
 * as it reprints it. */
static void a_submitted_spec_should_keep_every_number_exactly(void **state)
{
    (void)state;
    static const double lv[3] = { 0.30000000000000004, 1.0000000000000002, -0.0 };
    void *c = s_dealer(s_cep);
    uint64_t id = s_submit(c, "{\"name\":\"exact\",\"kind\":\"oa\",\"model\":\"sumsq6\","
                              "\"design\":{\"array\":\"L9\"},\"factors\":[{\"name\":\"x1\","
                              "\"levels\":[0.30000000000000004,1.0000000000000002,-0.0]}]}");
    void *w = s_worker(2);
    s_fly_until_done(c, id, w, 0);
    char buf[160];
    snprintf(buf, sizeof buf,
             "{\"v\":4,\"type\":\"results\",\"study\":\"%llu\",\"rows\":true,\"limit\":20}",
             (unsigned long long)id);
    proto_msg r;
    s_text(c, buf, &r);
    assert_int_equal(r.type, PROTO_TABLES);
    assert_int_equal(r.rows.n, 9);
    int seen[3] = { 0, 0, 0 };
    for (size_t i = 0; i < r.rows.n; i++) {
        double x = r.rows.in[i * r.rows.nin]; /* x1 */
        int k = 0;
        while (k < 3 && memcmp(&x, &lv[k], sizeof x) != 0)
            k++;
        if (k == 3)
            fail_msg("row %zu: x1 is %.17g, not one of the spec's levels", i, x);
        seen[k]++;
    }
    assert_true(seen[0] == 3 && seen[1] == 3 && seen[2] == 3);
    proto_msg_clear(&r);
    s_close(w);
    s_close(c);
}

static void a_malformed_worker_should_lose_its_job_to_another(void **state)
{
    (void)state;
    void *c = s_dealer(s_cep);
    uint64_t id = s_submit(c, s_spec50);
    void *w1 = s_worker(1);
    proto_msg j1, m;
    assert_int_equal(s_worker_recv(w1, &j1, 1), 0);
    const char *junk = "{\"v\":4,\"type\":\"result\",\"job\":\"1\"";
    zmq_send(w1, junk, strlen(junk), 0);
    assert_int_equal(s_worker_recv(w1, &m, 1), 0);
    assert_int_equal(m.type, PROTO_DISCONNECT);
    proto_msg_clear(&m);
    void *w2 = s_worker(1);
    proto_msg j2;
    assert_int_equal(s_worker_recv(w2, &j2, 1), 0);
    /* the same rows, re-queued */
    assert_int_equal(j2.rows.n, j1.rows.n);
    assert_memory_equal(j2.rows.row, j1.rows.row, j1.rows.n * sizeof(uint64_t));
    assert_string_equal(j2.digest, j1.digest);
    assert_non_null(j2.spec_text); /* a new worker is sent the spec */
    s_answer(w2, &j2, 0);
    proto_msg_clear(&j2);
    s_fly_until_done(c, id, w2, 0);
    proto_msg_clear(&j1);
    s_close(w1);
    s_close(w2);
    s_close(c);
}

static void a_silent_worker_should_lose_its_lease_and_late_results_be_ignored(void **state)
{
    (void)state;
    void *c = s_dealer(s_cep);
    uint64_t id = s_submit(c, s_spec50);
    void *w1 = s_worker(1);
    proto_msg j1;
    assert_int_equal(s_worker_recv(w1, &j1, 1), 0);
    /* w1 says nothing for > 50 x 100 ms; w2 gets the same rows */
    void *w2 = s_worker(1);
    proto_msg j2;
    int got = 0;
    for (int k = 0; k < 50 && !got; k++) {
        assert_int_equal(s_worker_recv(w2, &j2, 1), 0);
        assert_int_equal(j2.type, PROTO_JOB);
        if (j2.rows.row[0] == j1.rows.row[0])
            got = 1;
        else {
            s_answer(w2, &j2, 0);
            proto_msg_clear(&j2);
        }
    }
    assert_true(got);
    s_answer(w2, &j2, 0);
    proto_msg_clear(&j2);
    /* the late result from w1: ignored as a duplicate; w1 told to re-announce */
    s_answer(w1, &j1, 0);
    proto_msg m;
    assert_int_equal(s_worker_recv(w1, &m, 1), 0);
    assert_int_equal(m.type, PROTO_DISCONNECT);
    proto_msg_clear(&m);
    s_fly_until_done(c, id, w2, 0);
    assert_int_equal(s_status(c, id).rows_done, 50);
    proto_msg_clear(&j1);
    s_close(w1);
    s_close(w2);
    s_close(c);
}

static void s_send_reject(void *w, const proto_msg *job, const char *code)
{
    proto_msg r;
    proto_msg_init(&r, PROTO_REJECT);
    r.job = job->job;
    r.study = job->study;
    snprintf(r.code, sizeof r.code, "%s", code);
    snprintf(r.message, sizeof r.message, "test: %s", code);
    s_send_msg(w, &r);
    proto_msg_clear(&r);
}

/* A worker that cannot fly a study (it rejects its job) gets no more of
 * its jobs; the rows go to another worker unharmed. A worker that says it
 * no longer keeps a spec gets it again with the next job. */
static void a_rejected_job_should_go_to_another_worker_unharmed(void **state)
{
    (void)state;
    void *c = s_dealer(s_cep);
    uint64_t id = s_submit(c, s_spec50);
    void *w1 = s_worker(1);
    proto_msg j1, m;
    assert_int_equal(s_worker_recv(w1, &j1, 1), 0);
    assert_int_equal(j1.type, PROTO_JOB);
    assert_non_null(j1.spec_text); /* the first job of a spec to a worker carries it */
    s_send_reject(w1, &j1, "bad_spec");
    /* no more jobs of that study for w1: the next messages are heartbeats */
    for (int k = 0; k < 3; k++)
        assert_int_equal(s_worker_recv(w1, &m, 2), -1);
    assert_int_equal(s_status(c, id).rows_done, 0);
    s_close(w1);
    void *w2 = s_worker(1);
    s_fly_until_done(c, id, w2, 0);
    proto_study st = s_status(c, id);
    assert_int_equal(st.rows_done, 50);
    assert_int_equal(st.rows_failed, 0);
    proto_msg_clear(&j1);

    /* another study: "unknown_spec" for a job sent without the spec
     * brings the spec with the next job */
    s_close(w2);
    w1 = s_worker(1);
    uint64_t id2 = s_submit(c, "{\"name\":\"t20\",\"kind\":\"mc\",\"model\":\"sumsq6\","
                                "\"design\":{\"samples\":40,\"seed\":6},\"factors\":[{\"name\":"
                                "\"x1\",\"dist\":\"normal\",\"sigma\":1}]}");
    assert_int_equal(s_worker_recv(w1, &j1, 1), 0);
    assert_int_equal(j1.type, PROTO_JOB);
    assert_true(j1.study == id2 && j1.spec_text);
    s_answer(w1, &j1, 0);
    proto_msg_clear(&j1);
    assert_int_equal(s_worker_recv(w1, &j1, 1), 0);
    assert_true(j1.study == id2 && !j1.spec_text);
    s_send_reject(w1, &j1, "unknown_spec");
    proto_msg_clear(&j1);
    assert_int_equal(s_worker_recv(w1, &j1, 1), 0);
    assert_int_equal(j1.type, PROTO_JOB);
    assert_true(j1.study == id2 && j1.spec_text);
    s_answer(w1, &j1, 0);
    proto_msg_clear(&j1);
    s_fly_until_done(c, id2, w1, 0);
    st = s_status(c, id2);
    assert_int_equal(st.rows_done, 40);
    assert_int_equal(st.rows_failed, 0);
    s_close(w1);
    s_close(c);
}

static void cancel_should_stop_a_study(void **state)
{
    (void)state;
    void *c = s_dealer(s_cep);
    uint64_t id = s_submit(c, s_spec50);
    char buf[128];
    snprintf(buf, sizeof buf, "{\"v\":4,\"type\":\"cancel\",\"study\":\"%llu\"}",
             (unsigned long long)id);
    proto_msg r;
    s_text(c, buf, &r);
    assert_int_equal(r.type, PROTO_CANCELLED);
    assert_int_equal(r.info.state, PROTO_CANCELLED_STATE);
    proto_msg_clear(&r);
    assert_int_equal(s_status(c, id).state, PROTO_CANCELLED_STATE);
    s_text(c, "{\"v\":4,\"type\":\"list\"}", &r);
    assert_int_equal(r.type, PROTO_STUDIES);
    assert_true(r.nstudies >= 1);
    proto_msg_clear(&r);
    s_close(c);
}

/* Serve jobs with a worker until study id is no longer queued/running. */
static proto_study s_serve_until_done(void *c, void *w, uint64_t id)
{
    proto_study st = s_status(c, id);
    for (int k = 0; k < 2000 && (st.state == PROTO_QUEUED || st.state == PROTO_RUNNING); k++) {
        proto_msg job;
        if (s_worker_recv(w, &job, 2) == 0) {
            if (job.type == PROTO_JOB)
                s_answer(w, &job, 0);
            else if (job.type == PROTO_DISCONNECT) {
                /* dropped (a slow machine missed a heartbeat): announce again */
                s_ready(w, 2);
            }
            proto_msg_clear(&job);
        }
        st = s_status(c, id);
    }
    return st;
}

static char *s_slurp(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return NULL;
    char *buf = malloc(1 << 16);
    size_t n = fread(buf, 1, (1 << 16) - 1, f);
    buf[n] = '\0';
    fclose(f);
    return buf;
}

static void a_campaign_should_run_its_children_and_compare_them(void **state)
{
    (void)state;
    void *c = s_dealer(s_cep);
    const char *spec =
        "{\"name\":\"camp\",\"kind\":\"campaign\",\"groups\":["
        "{\"name\":\"a\",\"base\":{\"name\":\"a\",\"kind\":\"mc\",\"model\":\"sumsq6\","
        "\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"samples\":30}},"
        "\"repeat\":{\"seeds\":[1,2,3]}},"
        "{\"name\":\"b\",\"base\":{\"name\":\"b\",\"kind\":\"mc\",\"model\":\"sumsq6\","
        "\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":2}],\"design\":{\"samples\":30}},"
        "\"repeat\":{\"seeds\":[4,5,6]}}],"
        "\"compare\":{\"test\":\"welch\",\"statistic\":\"sigma\",\"response\":\"f\","
        "\"groups\":[\"a\",\"b\"]}}";
    uint64_t id = s_submit(c, spec);
    void *w = s_worker(2);
    proto_study st = s_serve_until_done(c, w, id);
    if (st.state != PROTO_DONE)
        fprintf(stderr, "campaign ended %s: %s\n", proto_state_name(st.state), st.message);
    assert_int_equal(st.state, PROTO_DONE);
    assert_int_equal(st.children, 6);
    char buf[128];
    snprintf(buf, sizeof buf, "{\"v\":4,\"type\":\"results\",\"study\":\"%llu\"}",
             (unsigned long long)id);
    proto_msg r;
    s_text(c, buf, &r);
    assert_int_equal(r.type, PROTO_TABLES);
    assert_non_null(r.tables);
    char *txt = cJSON_PrintUnformatted(r.tables);
    assert_non_null(strstr(txt, "\"welch\""));
    free(txt);
    proto_msg_clear(&r);
    s_close(w);
    s_close(c);
}

static void a_robust_study_should_verify_and_adjust(void **state)
{
    (void)state;
    char *spec = s_slurp("conf/studies/sec44_robust.json");
    if (!spec)
        skip();
    void *c = s_dealer(s_cep);
    uint64_t id = s_submit(c, spec);
    free(spec);
    void *w = s_worker(2);
    proto_study st = s_serve_until_done(c, w, id);
    if (st.state != PROTO_DONE)
        fprintf(stderr, "robust ended %s: %s\n", proto_state_name(st.state), st.message);
    assert_int_equal(st.state, PROTO_DONE);
    assert_int_equal(st.rows_done, 243);
    assert_int_equal(st.children, 4); /* three verification runs and the adjusted run */
    char buf[128];
    snprintf(buf, sizeof buf, "{\"v\":4,\"type\":\"results\",\"study\":\"%llu\"}",
             (unsigned long long)id);
    proto_msg r;
    s_text(c, buf, &r);
    assert_int_equal(r.type, PROTO_TABLES);
    char *txt = cJSON_PrintUnformatted(r.tables);
    assert_non_null(strstr(txt, "\"robust\""));
    assert_non_null(strstr(txt, "adjusted run"));
    free(txt);
    proto_msg_clear(&r);
    s_close(w);
    s_close(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ping_and_unknown_ids_should_be_answered),
        cmocka_unit_test(bad_client_messages_should_get_errors_while_a_study_runs),
        cmocka_unit_test(results_should_hold_each_row_once_with_its_inputs),
        cmocka_unit_test(a_submitted_spec_should_keep_every_number_exactly),
        cmocka_unit_test(a_malformed_worker_should_lose_its_job_to_another),
        cmocka_unit_test(a_silent_worker_should_lose_its_lease_and_late_results_be_ignored),
        cmocka_unit_test(a_rejected_job_should_go_to_another_worker_unharmed),
        cmocka_unit_test(cancel_should_stop_a_study),
        cmocka_unit_test(a_campaign_should_run_its_children_and_compare_them),
        cmocka_unit_test(a_robust_study_should_verify_and_adjust),
    };
    return cmocka_run_group_tests(tests, s_setup, s_teardown);
}
