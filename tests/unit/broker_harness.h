/* broker_harness.h - the broker tests' harness: a broker in a forked
 * child on loopback ports it picks itself (endpoints file), and this
 * process as its clients and hand-driven workers (s_dealer, s_submit,
 * s_status, s_worker, s_worker_recv, s_answer, s_fly_until_done). A test
 * file sets s_extra_conf (key, value, ..., NULL) before cmocka runs its
 * tests to give the broker more settings. Include after cmocka.h.
 *
 * Nothing here races the machine: the hand-driven workers are dropped only
 * after 5 s of silence (heartbeat 100 ms x liveness 50), far beyond any
 * pause of a loaded test process. A wait that never ends fails the test
 * (s_worker_recv gives up after 60 s) instead of hanging it, and teardown
 * closes the sockets a failed test left open, so zmq_ctx_term cannot
 * block. */
#ifndef TS_TEST_BROKER_HARNESS_H
#define TS_TEST_BROKER_HARNESS_H

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <zmq.h>

#include "base/err.h"
#include "proto/proto.h"
#include "server/broker.h"
#include "server/conf.h"
#include "model/model.h"
#include "model/registry.h"
#include "core/study.h"
#include "worker/wjob.h"

/* a file uses some of these helpers, not all */
#define S_HELPER static __attribute__((unused))

/* more broker settings: key, value, ..., NULL (set before the tests run) */
static const char *s_extra_conf[16];

static pid_t s_pid;
static void *s_ctx;
static char s_cep[256], s_wep[256], s_dir[128];

/* Every socket a test opens, so teardown can close what a failed test
 * (cmocka leaves a test at its first failed assertion) left open. */
#define S_MAX_SOCKS 64
static void *s_socks[S_MAX_SOCKS];

S_HELPER void s_close(void *s)
{
    for (int i = 0; i < S_MAX_SOCKS; i++)
        if (s_socks[i] == s)
            s_socks[i] = NULL;
    zmq_close(s);
}

S_HELPER void s_broker_child(void)
{
    broker_conf c;
    broker_conf_defaults(&c);
    broker_conf_set(&c, "clients", "tcp://127.0.0.1:*", NULL, 0);
    broker_conf_set(&c, "workers", "tcp://127.0.0.1:*", NULL, 0);
    char p[256];
    snprintf(p, sizeof p, "%s/t.db", s_dir);
    broker_conf_set(&c, "db", p, NULL, 0);
    snprintf(p, sizeof p, "%s/ep", s_dir);
    broker_conf_set(&c, "endpoints_file", p, NULL, 0);
    broker_conf_set(&c, "heartbeat_ms", "100", NULL, 0);
    broker_conf_set(&c, "liveness", "50", NULL, 0);
    broker_conf_set(&c, "first_rows_per_job", "10", NULL, 0);
    broker_conf_set(&c, "max_rows_per_job", "10", NULL, 0);
    broker_conf_set(&c, "max_msg_bytes", "65536", NULL, 0);
    broker_conf_set(&c, "max_rows_per_study", "100000", NULL, 0);
    broker_conf_set(&c, "log_level", "error", NULL, 0);
    for (int i = 0; s_extra_conf[i] && s_extra_conf[i + 1]; i += 2)
        if (broker_conf_set(&c, s_extra_conf[i], s_extra_conf[i + 1], NULL, 0) != 0)
            _exit(1);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = (void (*)(int))broker_request_stop;
    sigaction(SIGTERM, &sa, NULL);
    char err[TS_ERRLEN];
    broker_t *b = broker_new(&c, err, sizeof err);
    if (!b) {
        fprintf(stderr, "broker_new: %s\n", err);
        _exit(1);
    }
    int rc = broker_run(b);
    broker_destroy(&b);
    _exit(rc == 0 ? 0 : 1);
}

S_HELPER int s_setup(void **state)
{
    (void)state;
    snprintf(s_dir, sizeof s_dir, "/tmp/tsimoa-test-broker-%d", (int)getpid());
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf %s && mkdir -p %s", s_dir, s_dir);
    if (system(cmd) != 0)
        return -1;
    s_pid = fork();
    if (s_pid < 0)
        return -1;
    if (s_pid == 0)
        s_broker_child();
    char ep[256];
    snprintf(ep, sizeof ep, "%s/ep", s_dir);
    for (int i = 0; i < 500; i++) {
        FILE *f = fopen(ep, "r");
        if (f) {
            int ok = fscanf(f, "clients=%255s\nworkers=%255s", s_cep, s_wep) == 2;
            fclose(f);
            if (ok)
                break;
        }
        usleep(10000);
    }
    if (!s_cep[0])
        return -1;
    s_ctx = zmq_ctx_new();
    return 0;
}

S_HELPER int s_teardown(void **state)
{
    (void)state;
    for (int i = 0; i < S_MAX_SOCKS; i++)
        if (s_socks[i])
            s_close(s_socks[i]);
    zmq_ctx_term(s_ctx);
    kill(s_pid, SIGTERM);
    int st = 0;
    waitpid(s_pid, &st, 0);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf %s", s_dir);
    if (system(cmd) != 0)
        return -1;
    return WIFEXITED(st) && WEXITSTATUS(st) == 0 ? 0 : -1;
}

S_HELPER void *s_dealer(const char *ep)
{
    void *s = zmq_socket(s_ctx, ZMQ_DEALER);
    for (int i = 0; i < S_MAX_SOCKS; i++)
        if (!s_socks[i]) {
            s_socks[i] = s;
            break;
        }
    int linger = 0, tmo = 3000;
    zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(s, ZMQ_RCVTIMEO, &tmo, sizeof tmo);
    assert_int_equal(zmq_connect(s, ep), 0);
    return s;
}

/* Send raw bytes, receive and decode one reply (from the broker): its
 * header and, for a results page, its data frame. */
S_HELPER void s_raw(void *s, const void *buf, size_t len, proto_msg *r)
{
    assert_true(zmq_send(s, buf, len, 0) >= 0);
    zmq_msg_t m, d;
    zmq_msg_init(&m);
    zmq_msg_init(&d);
    assert_true(zmq_msg_recv(&m, s, 0) >= 0);
    int nd = zmq_msg_more(&m);
    if (nd) {
        assert_true(zmq_msg_recv(&d, s, 0) >= 0);
        assert_false(zmq_msg_more(&d));
    }
    char err[TS_ERRLEN];
    int rc = proto_decode_msg(zmq_msg_data(&m), zmq_msg_size(&m), nd ? zmq_msg_data(&d) : NULL,
                              zmq_msg_size(&d), nd, PROTO_FROM_BROKER, NULL, r, err, sizeof err);
    if (rc)
        fprintf(stderr, "reply did not decode: %s\n", err);
    assert_int_equal(rc, 0);
    zmq_msg_close(&m);
    zmq_msg_close(&d);
}

S_HELPER void s_text(void *s, const char *t, proto_msg *r)
{
    s_raw(s, t, strlen(t), r);
}

S_HELPER void s_expect_error(void *s, const char *t, const char *want)
{
    proto_msg r;
    s_text(s, t, &r);
    if (r.type != PROTO_ERROR || !strstr(r.message, want))
        fprintf(stderr, "sent %s\ngot %s \"%s\", wanted error with \"%s\"\n", t,
                proto_type_name(r.type), r.message, want);
    assert_int_equal(r.type, PROTO_ERROR);
    assert_non_null(strstr(r.message, want));
    proto_msg_clear(&r);
}

S_HELPER void s_send_msg(void *s, proto_msg *m)
{
    char *buf, err[TS_ERRLEN];
    void *data;
    size_t len, dlen;
    assert_int_equal(proto_encode_msg(m, &buf, &len, &data, &dlen, err, sizeof err), 0);
    assert_true(zmq_send(s, buf, len, data ? ZMQ_SNDMORE : 0) >= 0);
    if (data)
        assert_true(zmq_send(s, data, dlen, 0) >= 0);
    free(buf);
    free(data);
}

/* Receive from the broker on a worker socket, answering heartbeats: with
 * skip_hb 1 until a message that is not a heartbeat arrives, with skip_hb 2
 * returning -1 after one heartbeat (the broker heartbeats an idle worker
 * forever, so a loop that waits for a study to end must not wait for a
 * job). Returns 0 and the message, or -1 on timeout. */
S_HELPER int s_worker_recv(void *s, proto_msg *m, int skip_hb)
{
    /* at most 600 heartbeats (a minute at 100 ms) before the message that
     * is not one: a job that never comes fails the test, never hangs it */
    for (int beats = 0; beats < 600; beats++) {
        zmq_msg_t z;
        zmq_msg_init(&z);
        if (zmq_msg_recv(&z, s, 0) < 0) {
            zmq_msg_close(&z);
            return -1;
        }
        char err[TS_ERRLEN];
        int rc = proto_decode(zmq_msg_data(&z), zmq_msg_size(&z), PROTO_FROM_BROKER, NULL, m,
                              err, sizeof err);
        zmq_msg_close(&z);
        assert_int_equal(rc, 0);
        if (skip_hb && m->type == PROTO_HEARTBEAT) {
            /* a live worker answers heartbeats */
            proto_msg_clear(m);
            proto_msg hb;
            proto_msg_init(&hb, PROTO_HEARTBEAT);
            s_send_msg(s, &hb);
            if (skip_hb == 2)
                return -1; /* let the caller look at the study between heartbeats */
            continue;
        }
        return 0;
    }
    fprintf(stderr, "s_worker_recv: only heartbeats for a minute\n");
    return -1;
}

S_HELPER uint64_t s_submit(void *c, const char *spec)
{
    size_t cap = strlen(spec) + 64;
    char *buf = malloc(cap);
    snprintf(buf, cap, "{\"v\":4,\"type\":\"submit\",\"req\":\"s\",\"spec\":%s}", spec);
    proto_msg r;
    s_text(c, buf, &r);
    free(buf);
    if (r.type != PROTO_SUBMITTED)
        fprintf(stderr, "submit: %s %s\n", proto_type_name(r.type), r.message);
    assert_int_equal(r.type, PROTO_SUBMITTED);
    assert_string_equal(r.req, "s");
    uint64_t id = r.study;
    proto_msg_clear(&r);
    return id;
}

S_HELPER proto_study s_status(void *c, uint64_t id)
{
    char buf[128];
    snprintf(buf, sizeof buf, "{\"v\":4,\"type\":\"status\",\"study\":\"%llu\"}",
             (unsigned long long)id);
    proto_msg r;
    s_text(c, buf, &r);
    assert_int_equal(r.type, PROTO_STATE);
    proto_study st = r.info;
    proto_msg_clear(&r);
    return st;
}

/* ready with every model of the registry and its digest, as a worker. */
S_HELPER void s_ready(void *w, uint32_t capacity)
{
    proto_model models[PROTO_MAX_MODELS];
    proto_msg m;
    proto_msg_init(&m, PROTO_READY);
    m.capacity = capacity;
    for (size_t i = 0; i < model_count() && i < PROTO_MAX_MODELS; i++) {
        snprintf(models[i].name, sizeof models[i].name, "%s", model_at(i)->name);
        snprintf(models[i].digest, sizeof models[i].digest, "%s", model_digest(model_at(i)));
        m.nmodels = i + 1;
    }
    m.models = models;
    snprintf(m.generator, sizeof m.generator, "%s", study_generator());
    s_send_msg(w, &m);
}

S_HELPER void *s_worker(uint32_t capacity)
{
    void *w = s_dealer(s_wep);
    s_ready(w, capacity);
    return w;
}

/* The specs the hand-driven workers were sent (shared: a digest names one
 * spec whoever got it). */
static wspecs *s_specs;

/* A job's inputs (malloc'd, n x nparams) as a worker generates them. */
S_HELPER double *s_job_inputs(const proto_msg *job, const model_t **md)
{
    study_t *st = NULL;
    char code[32], msg[512];
    if (!s_specs)
        s_specs = wspecs_new();
    int rc = wspecs_get(s_specs, job, &st, code, sizeof code, msg, sizeof msg);
    if (rc)
        fprintf(stderr, "job %llu: %s: %s\n", (unsigned long long)job->job, code, msg);
    assert_int_equal(rc, 0);
    *md = study_model(st);
    double *in = malloc(job->rows.n * (*md)->nparams * sizeof *in);
    assert_non_null(in);
    assert_int_equal(wjob_inputs(st, job->rows.row, job->rows.n, in, msg, sizeof msg), 0);
    return in;
}

/* Fly a job with the real model and answer it (optionally twice). */
S_HELPER void s_answer(void *w, const proto_msg *job, int twice)
{
    const model_t *md = NULL;
    double *in = s_job_inputs(job, &md);
    proto_msg r;
    proto_msg_init(&r, PROTO_RESULT);
    r.job = job->job;
    r.study = job->study;
    size_t n = job->rows.n;
    assert_int_equal(proto_rows_alloc(&r.rows, n, 0, md->noutputs, 0), 0);
    memcpy(r.rows.row, job->rows.row, n * sizeof(uint64_t));
    for (size_t j = 0; j < md->noutputs; j++)
        proto_rows_set_out_name(&r.rows, j, md->outputs[j].name);
    int *st = calloc(n, sizeof *st);
    model_run_batch(md, n, in, r.rows.out, st);
    free(st);
    free(in);
    s_send_msg(w, &r);
    if (twice)
        s_send_msg(w, &r);
    proto_msg_clear(&r);
}

/* Answer w's jobs until the broker says study id is done (each result
 * sent twice when twice is set). After the last row the study stays
 * running while its tables are made (on the analysis thread): a heartbeat
 * sends the loop back to look at the study again. */
S_HELPER void s_fly_until_done(void *c, uint64_t id, void *w, int twice)
{
    proto_msg job;
    struct timespec t0, t;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    while (s_status(c, id).state != PROTO_DONE) {
        clock_gettime(CLOCK_MONOTONIC, &t);
        if (t.tv_sec - t0.tv_sec > 120)
            fail_msg("study %llu not done after two minutes", (unsigned long long)id);
        if (s_worker_recv(w, &job, 2) != 0)
            continue;
        if (job.type == PROTO_JOB)
            s_answer(w, &job, twice);
        else if (job.type == PROTO_DISCONNECT)
            s_ready(w, 1); /* dropped (a machine paused past liveness): announce again */
        proto_msg_clear(&job);
    }
}


#endif
