/* test_worker.c - worker/worker.c against a stand-in broker: a forked
 * child (no ZeroMQ context before the fork) announces itself with the row
 * generator, generates a job's rows from the spec sent with it and flies
 * them bit-identically to study_rows + model_run_batch in this process,
 * reports a row that fails check() as invalid_input and one with an
 * infinite output as invalid_output, flies a second job of
 * the kept spec, rejects jobs it cannot fly (an unknown digest, a spec
 * that does not parse, rows past the study) with the reason, reconnects
 * when the broker speaks protocol version 2, and stops cleanly on SIGTERM
 * with a disconnect. Also worker_conf parsing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "core/study.h"
#include "proto/proto.h"
#include "model/flight.h"
#include "worker/worker.h"
#include "worker/worker_conf.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <zmq.h>

/* Receive one message on the ROUTER (identity + body) within 5 s. */
static const proto_limits *s_lim; /* the stand-in broker's limits (NULL: defaults) */

static int s_recv(void *router, zmq_msg_t *id, proto_msg *m)
{
    zmq_pollitem_t it = { router, 0, ZMQ_POLLIN, 0 };
    if (zmq_poll(&it, 1, 5000) <= 0)
        return -1;
    zmq_msg_t body, data;
    zmq_msg_init(id);
    zmq_msg_init(&body);
    zmq_msg_init(&data);
    if (zmq_msg_recv(id, router, 0) < 0 || !zmq_msg_more(id) || zmq_msg_recv(&body, router, 0) < 0)
        return -1;
    int nd = 0;
    if (zmq_msg_more(&body)) {
        if (zmq_msg_recv(&data, router, 0) < 0 || zmq_msg_more(&data))
            return -1;
        nd = 1;
    }
    char err[TS_ERRLEN];
    int rc = proto_decode_msg(zmq_msg_data(&body), zmq_msg_size(&body), zmq_msg_data(&data),
                              zmq_msg_size(&data), nd, PROTO_FROM_WORKER, s_lim, m, err, sizeof err);
    if (rc != TS_OK)
        fprintf(stderr, "decode: %s\n", err);
    zmq_msg_close(&body);
    zmq_msg_close(&data);
    return rc;
}

static void s_send(void *router, zmq_msg_t *id, const proto_msg *m)
{
    char *buf;
    size_t len;
    char err[TS_ERRLEN];
    assert_int_equal(proto_encode(m, &buf, &len, err, sizeof err), TS_OK);
    zmq_msg_t idc;
    zmq_msg_init(&idc);
    zmq_msg_copy(&idc, id);
    assert_true(zmq_msg_send(&idc, router, ZMQ_SNDMORE) >= 0);
    assert_true(zmq_send(router, buf, len, 0) >= 0);
    free(buf);
}

/* Next message that is not a heartbeat. */
static int s_recv_skip_hb(void *router, zmq_msg_t *id, proto_msg *m)
{
    for (;;) {
        int rc = s_recv(router, id, m);
        if (rc != 0 || m->type != PROTO_HEARTBEAT)
            return rc;
        proto_msg_clear(m);
        zmq_msg_close(id);
    }
}

static void worker_should_fly_a_job_like_the_model_and_stop_on_sigterm(void **state)
{
    (void)state;
    char ep[128];
    snprintf(ep, sizeof ep, "ipc://%s/tsimoa-test-worker-%d", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp",
             (int)getpid());
    worker_conf c;
    worker_conf_defaults(&c);
    snprintf(c.broker, sizeof c.broker, "%s", ep);
    c.log_level = 1;
    c.capacity = 2;
    c.reconnect_min_ms = 50;

    pid_t pid = fork(); /* before any context, as the supervisor does */
    assert_true(pid >= 0);
    if (pid == 0)
        _exit(worker_child_run(&c, 0));

    void *ctx = zmq_ctx_new();
    void *router = zmq_socket(ctx, ZMQ_ROUTER);
    assert_int_equal(zmq_bind(router, ep), 0);

    zmq_msg_t id;
    proto_msg m;
    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_READY);
    assert_int_equal(m.capacity, 2);
    assert_string_equal(m.generator, study_generator());
    proto_msg_clear(&m);

    /* a 1000-row job of a LifeSat MC whose mass sigma makes some rows
     * negative: those fail check() */
    const char *spec = "{\"name\":\"w\",\"kind\":\"mc\",\"model\":\"lifesat\",\"factors\":["
                       "{\"name\":\"mass\",\"dist\":\"normal\",\"sigma\":1000},"
                       "{\"name\":\"flight_path\",\"dist\":\"normal\",\"sigma\":0.1}],"
                       "\"design\":{\"samples\":3000,\"seed\":7}}";
    const model_t *mod = &flight_model;
    enum { N = 1000 };
    study_t *st = NULL;
    assert_int_equal(study_parse(spec, strlen(spec), NULL, &st, NULL, 0), TS_OK);
    proto_msg job;
    proto_msg_init(&job, PROTO_JOB);
    job.study = 7;
    job.job = 42;
    job.spec_text = strdup(spec);
    proto_spec_digest(spec, strlen(spec), job.digest);
    assert_int_equal(proto_rows_alloc(&job.rows, N, 0, 0, 0), TS_OK);
    double *in = malloc(N * mod->nparams * sizeof *in);
    for (size_t i = 0; i < N; i++) {
        job.rows.row[i] = 100 + 2 * i;
        assert_int_equal(study_rows(st, job.rows.row[i], 1, in + i * mod->nparams, NULL, 0), 0);
    }
    double *expect = malloc(N * mod->noutputs * sizeof *expect);
    int *est = malloc(N * sizeof *est);
    model_run_batch(mod, N, in, expect, est);
    s_send(router, &id, &job);
    zmq_msg_close(&id);

    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_RESULT);
    assert_true(m.job == 42 && m.study == 7);
    assert_int_equal(m.rows.n, N);
    assert_int_equal(m.rows.nout, mod->noutputs);
    for (size_t j = 0; j < mod->noutputs; j++)
        assert_string_equal(m.rows.out_names[j], mod->outputs[j].name);
    int invalid = 0;
    for (size_t i = 0; i < N; i++) {
        assert_int_equal(m.rows.row[i], 100 + 2 * i);
        const char *rst = m.rows.status ? m.rows.status[i] : NULL;
        if (model_check(mod, in + i * mod->nparams, NULL, 0) != TS_OK) {
            assert_non_null(rst);
            assert_string_equal(rst, "invalid_input");
            assert_non_null(strstr(m.rows.reason[i], "mass"));
            invalid++;
            continue;
        }
        if (est[i] == 0)
            assert_null(rst);
        else
            assert_string_equal(rst, mod->statuses[est[i]]);
        /* bit-identical */
        assert_memory_equal(m.rows.out + i * mod->noutputs, expect + i * mod->noutputs,
                            mod->noutputs * sizeof(double));
    }
    assert_true(invalid > 10 && invalid < 200); /* P(mass < 0) = 6 % */
    proto_msg_clear(&m);

    /* the next job of that study comes without the spec: the kept one */
    free(job.spec_text);
    job.spec_text = NULL;
    job.job = 43;
    job.rows.n = 3;
    job.rows.row[0] = 0, job.rows.row[1] = 1, job.rows.row[2] = 2999;
    s_send(router, &id, &job);
    zmq_msg_close(&id);
    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_RESULT);
    assert_true(m.job == 43 && m.rows.n == 3 && m.rows.row[2] == 2999);
    proto_msg_clear(&m);

    /* an infinite output (sumsq6 at x1 = 1e200), which a result cannot
     * carry: the job is still answered, the row as invalid_output naming
     * the output, its value NaN */
    const char *big = "{\"name\":\"i\",\"kind\":\"single\",\"model\":\"sumsq6\","
                      "\"nominal\":{\"x1\":1e200}}";
    job.job = 44;
    job.spec_text = strdup(big);
    proto_spec_digest(big, strlen(big), job.digest);
    job.rows.n = 1;
    job.rows.row[0] = 0;
    s_send(router, &id, &job);
    zmq_msg_close(&id);
    free(job.spec_text);
    job.spec_text = NULL;
    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_RESULT);
    assert_true(m.job == 44 && m.rows.n == 1 && m.rows.status);
    assert_string_equal(m.rows.status[0], "invalid_output");
    assert_string_equal(m.rows.reason[0],
                        "output f is inf although the model reported a normal flight");
    assert_true(isnan(m.rows.out[0]));
    proto_msg_clear(&m);

    /* jobs it cannot fly are rejected with the reason */
    struct {
        const char *spec, *digest_of, *code, *why;
    } bad[] = {
        { NULL, "{\"another\":1}", "unknown_spec", "does not keep" },
        { "{\"name\":\"b\",\"kind\":\"mc\",\"model\":\"no_such_model\"}", NULL, "bad_spec",
          "no_such_model" },
        { "{\"name\":\"c\",\"kind\":\"mc\",\"model\":\"lifesat\",\"design\":{\"samples\":0}}",
          NULL, "bad_spec", "factors is missing" },
        { NULL, spec, "bad_rows", "past the study's 3000 rows" },
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        const char *txt = bad[k].spec ? bad[k].spec : bad[k].digest_of;
        job.job = 50 + k;
        job.spec_text = bad[k].spec ? strdup(bad[k].spec) : NULL;
        proto_spec_digest(txt, strlen(txt), job.digest);
        job.rows.n = 1;
        job.rows.row[0] = bad[k].spec ? 0 : 3000;
        s_send(router, &id, &job);
        zmq_msg_close(&id);
        free(job.spec_text);
        job.spec_text = NULL;
        assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
        if (m.type != PROTO_REJECT || strcmp(m.code, bad[k].code) || !strstr(m.message, bad[k].why))
            fprintf(stderr, "case %zu: %s %s: %s\n", k, proto_type_name(m.type), m.code,
                    m.message);
        assert_int_equal(m.type, PROTO_REJECT);
        assert_true(m.job == 50 + k && m.study == 7);
        assert_string_equal(m.code, bad[k].code);
        assert_non_null(strstr(m.message, bad[k].why));
        proto_msg_clear(&m);
    }
    /* a version-2 broker: the worker says why and connects again */
    const char *v2 = "{\"v\":2,\"type\":\"heartbeat\"}";
    assert_true(zmq_msg_send(&id, router, ZMQ_SNDMORE) >= 0);
    assert_true(zmq_send(router, v2, strlen(v2), 0) >= 0);
    zmq_msg_close(&id);
    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_READY);
    proto_msg_clear(&m);
    /* a job on the new connection (the kept spec serves it), so it was
     * heard there and says goodbye there */
    job.job = 60;
    job.rows.n = 1;
    job.rows.row[0] = 5;
    proto_spec_digest(spec, strlen(spec), job.digest);
    s_send(router, &id, &job);
    zmq_msg_close(&id);
    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_RESULT);
    proto_msg_clear(&m);
    zmq_msg_close(&id);
    free(in);
    study_destroy(&st);
    proto_msg_clear(&m);
    proto_msg_clear(&job);
    free(expect);
    free(est);

    /* SIGTERM: disconnect, exit 0 */
    kill(pid, SIGTERM);
    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_DISCONNECT);
    proto_msg_clear(&m);
    zmq_msg_close(&id);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    zmq_close(router);
    zmq_ctx_term(ctx);
}

static void worker_should_reconnect_with_a_new_ready_after_a_disconnect(void **state)
{
    (void)state;
    char ep[128];
    snprintf(ep, sizeof ep, "ipc://%s/tsimoa-test-worker2-%d", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp",
             (int)getpid());
    worker_conf c;
    worker_conf_defaults(&c);
    snprintf(c.broker, sizeof c.broker, "%s", ep);
    c.log_level = 0;
    c.reconnect_min_ms = 50;
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0)
        _exit(worker_child_run(&c, 0));
    void *ctx = zmq_ctx_new();
    void *router = zmq_socket(ctx, ZMQ_ROUTER);
    assert_int_equal(zmq_bind(router, ep), 0);
    zmq_msg_t id;
    proto_msg m;
    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_READY);
    /* max_rows 0 in the configuration: the ready still names the most rows
     * the worker takes (its decoder's default), so a broker whose
     * max_rows_per_job is larger never sends a job it would drop */
    assert_int_equal(m.max_rows, PROTO_DEF_ROWS_PER_MSG);
    proto_msg_clear(&m);
    proto_msg d;
    proto_msg_init(&d, PROTO_DISCONNECT);
    s_send(router, &id, &d);
    zmq_msg_close(&id);
    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_READY);
    proto_msg_clear(&m);
    zmq_msg_close(&id);
    kill(pid, SIGTERM);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    zmq_close(router);
    zmq_ctx_term(ctx);
}

/* A worker configured with max_rows above the protocol's default row limit
 * (100 000) announces it and flies a job that big: the broker may send up
 * to max_rows_per_job (at most 10^7) rows a job. */
static void worker_should_take_the_jobs_its_max_rows_announces(void **state)
{
    (void)state;
    enum { N = 150000 };
    for (size_t i = 0; i < model_count(); i++)
        assert_true((size_t)N * model_at(i)->noutputs <= PROTO_MAX_CELLS);
    char ep[128];
    snprintf(ep, sizeof ep, "ipc://%s/tsimoa-test-worker4-%d", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp",
             (int)getpid());
    worker_conf c;
    worker_conf_defaults(&c);
    snprintf(c.broker, sizeof c.broker, "%s", ep);
    c.log_level = 1;
    c.max_rows = N;
    c.reconnect_min_ms = 50;
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0)
        _exit(worker_child_run(&c, 0));
    void *ctx = zmq_ctx_new();
    void *router = zmq_socket(ctx, ZMQ_ROUTER);
    assert_int_equal(zmq_bind(router, ep), 0);
    proto_limits lim;
    proto_limits_default(&lim);
    lim.max_rows = N;
    s_lim = &lim;
    zmq_msg_t id;
    proto_msg m;
    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_READY);
    assert_int_equal(m.max_rows, N);
    proto_msg_clear(&m);

    const char *spec = "{\"name\":\"t\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":"
                       "[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1}],"
                       "\"design\":{\"samples\":150000,\"seed\":1}}";
    proto_msg job;
    proto_msg_init(&job, PROTO_JOB);
    job.study = 9;
    job.job = 90;
    job.spec_text = strdup(spec);
    proto_spec_digest(spec, strlen(spec), job.digest);
    assert_int_equal(proto_rows_alloc(&job.rows, N, 0, 0, 0), TS_OK);
    for (size_t i = 0; i < N; i++)
        job.rows.row[i] = i;
    s_send(router, &id, &job);
    zmq_msg_close(&id);
    proto_msg_clear(&job);
    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_RESULT);
    assert_true(m.job == 90 && m.study == 9);
    assert_int_equal(m.rows.n, N);
    assert_int_equal(m.rows.row[N - 1], N - 1);
    proto_msg_clear(&m);
    zmq_msg_close(&id);
    s_lim = NULL;
    kill(pid, SIGTERM);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    zmq_close(router);
    zmq_ctx_term(ctx);
}

/* The throttle (row_delay_us) makes a job last rows x delay at least, and
 * the child keeps heartbeating while it sleeps. A lower bound on time: it
 * holds however fast or loaded the machine is. */
static void worker_should_throttle_rows_and_heartbeat_meanwhile(void **state)
{
    (void)state;
    char ep[128];
    snprintf(ep, sizeof ep, "ipc://%s/tsimoa-test-worker3-%d", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp",
             (int)getpid());
    worker_conf c;
    worker_conf_defaults(&c);
    snprintf(c.broker, sizeof c.broker, "%s", ep);
    c.log_level = 1;
    c.heartbeat_ms = 200;
    c.liveness = 100; /* the stand-in sends no heartbeats */
    c.row_delay_us = 25000;
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0)
        _exit(worker_child_run(&c, 0));
    void *ctx = zmq_ctx_new();
    void *router = zmq_socket(ctx, ZMQ_ROUTER);
    assert_int_equal(zmq_bind(router, ep), 0);
    zmq_msg_t id;
    proto_msg m;
    assert_int_equal(s_recv_skip_hb(router, &id, &m), 0);
    assert_int_equal(m.type, PROTO_READY);
    proto_msg_clear(&m);

    enum { N = 40 }; /* 40 x 25 ms: at least 1 s */
    const char *spec = "{\"name\":\"t\",\"kind\":\"mc\",\"model\":\"lifesat\",\"design\":"
                       "{\"samples\":40,\"seed\":1},\"factors\":[{\"name\":\"mass\",\"dist\":"
                       "\"normal\",\"sigma\":1}]}";
    proto_msg job;
    proto_msg_init(&job, PROTO_JOB);
    job.study = 3;
    job.job = 9;
    job.spec_text = strdup(spec);
    proto_spec_digest(spec, strlen(spec), job.digest);
    assert_int_equal(proto_rows_alloc(&job.rows, N, 0, 0, 0), TS_OK);
    for (size_t i = 0; i < N; i++)
        job.rows.row[i] = i;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    s_send(router, &id, &job);
    zmq_msg_close(&id);
    proto_msg_clear(&job);
    int heartbeats = 0;
    for (;;) {
        assert_int_equal(s_recv(router, &id, &m), 0);
        if (m.type != PROTO_HEARTBEAT)
            break;
        heartbeats++;
        proto_msg_clear(&m);
        zmq_msg_close(&id);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double took = (double)(t1.tv_sec - t0.tv_sec) + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-9;
    assert_int_equal(m.type, PROTO_RESULT);
    assert_int_equal(m.rows.n, N);
    assert_true(took >= N * 0.025);
    assert_true(heartbeats >= 2); /* one due every 200 ms of the >= 1 s */
    proto_msg_clear(&m);
    kill(pid, SIGTERM);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    zmq_msg_close(&id);
    zmq_close(router);
    zmq_ctx_term(ctx);
}

static void conf_should_read_keys_and_name_bad_ones(void **state)
{
    (void)state;
    char path[256], err[TS_ERRLEN];
    worker_conf c;
    snprintf(path, sizeof path, "%s/tsimoa-test-wconf-%d", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp",
             (int)getpid());
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "# comment\n\nbroker = tcp://10.0.0.1:6000  # trailing\nchildren=3\nheartbeat_ms = 1000\n"
               "log_level = debug\n");
    fclose(f);
    worker_conf_defaults(&c);
    assert_int_equal(worker_conf_load(&c, path, err, sizeof err), TS_OK);
    assert_string_equal(c.broker, "tcp://10.0.0.1:6000");
    assert_int_equal(c.children, 3);
    assert_int_equal(c.heartbeat_ms, 1000);
    assert_int_equal(c.liveness, 3);
    assert_int_equal(c.log_level, 3);
    f = fopen(path, "w");
    fprintf(f, "children = 2\nliveness = zero\n");
    fclose(f);
    assert_int_equal(worker_conf_load(&c, path, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, ":2:"));
    assert_non_null(strstr(err, "liveness"));
    assert_int_equal(worker_conf_set(&c, "colour", "blue", err, sizeof err), TS_ENOTFOUND);
    assert_non_null(strstr(err, "heartbeat_ms"));
    assert_int_equal(worker_conf_set(&c, "broker", "localhost", err, sizeof err), TS_EINVAL);
    assert_int_equal(worker_conf_set(&c, "row_delay_us", "1500", err, sizeof err), TS_OK);
    assert_int_equal(c.row_delay_us, 1500);
    assert_int_equal(worker_conf_set(&c, "row_delay_us", "-1", err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "row_delay_us"));
    /* a blank on either side (-n " 5") is refused alike */
    assert_int_equal(worker_conf_set(&c, "children", " 5", err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "children takes a whole number"));
    assert_int_equal(worker_conf_set(&c, "children", "5 ", err, sizeof err), TS_EINVAL);
    /* past the protocol's 64 MiB: refused, not cut to it */
    assert_int_equal(worker_conf_set(&c, "max_msg_bytes", "67108864", err, sizeof err), TS_OK);
    assert_int_equal(worker_conf_set(&c, "max_msg_bytes", "67108865", err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "max_msg_bytes"));
    /* a port past 65535 would reach its low 16 bits */
    assert_int_equal(worker_conf_set(&c, "broker", "tcp://127.0.0.1:99999", err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "broker takes an endpoint whose port is a number from 1 to 65535 (got "
                                "'tcp://127.0.0.1:99999': port '99999' is not"));
    assert_int_equal(worker_conf_set(&c, "broker", "tcp://[::1]:5556", err, sizeof err), TS_OK);
    /* an IPv6 address without its ']': libzmq would take it and never
     * connect */
    assert_int_equal(worker_conf_set(&c, "broker", "tcp://[::1:5556", err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "broker takes an endpoint it can reach (got 'tcp://[::1:5556': the IPv6 "
                                "address has no "
                                "closing ']'"));
    assert_non_null(strstr(err, "tcp://[::1]:PORT"));
    assert_int_equal(worker_conf_set(&c, "broker", "tcp://[]:5556", err, sizeof err), TS_EINVAL);
    assert_int_equal(worker_conf_set(&c, "broker", "tcp://:5556", err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "no host"));
    assert_int_equal(worker_conf_set(&c, "broker", "tcp://host.example:5556", err, sizeof err),
                     TS_OK);
    assert_int_equal(worker_conf_set(&c, "broker", "ipc:///tmp/tsimoa-w", err, sizeof err), TS_OK);
    assert_int_equal(worker_conf_set(&c, "broker", "tcp://localhost:*", err, sizeof err), TS_OK);
    c.reconnect_min_ms = 5000;
    c.reconnect_max_ms = 1000;
    assert_int_equal(worker_conf_check(&c, err, sizeof err), TS_EINVAL);
    unlink(path);
    assert_int_equal(worker_conf_load(&c, path, err, sizeof err), TS_EIO);
}

/* The longest model_path (4095 bytes) can be given in the file (lines of
 * 1022 bytes were the most); a line past CONFFILE_LINE_MAX is refused
 * with its line, and a last line without a newline is read. */
static void conf_should_take_long_lines_and_refuse_longer(void **state)
{
    (void)state;
    static char text[20000];
    char path[256], err[TS_ERRLEN];
    worker_conf c;
    snprintf(path, sizeof path, "%s/tsimoa-test-wconf-long-%d",
             getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp", (int)getpid());
    int n = snprintf(text, sizeof text, "children = 2\nmodel_path = /%4094s", "");
    memset(text + 27, 'm', 4094);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    worker_conf_defaults(&c);
    assert_int_equal(worker_conf_load(&c, path, err, sizeof err), TS_OK);
    assert_int_equal(c.children, 2);
    assert_int_equal(strlen(c.model_path), 4095);
    assert_int_equal(c.model_path[4094], 'm');
    f = fopen(path, "w");
    fprintf(f, "children = 2\n# %9000s\n", "");
    fclose(f);
    assert_int_equal(worker_conf_load(&c, path, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, ":2: line longer than 8192 bytes"));
    /* a NUL byte ended the value there: 'children = 3<NUL>2' took 3 */
    f = fopen(path, "w");
    assert_int_equal(fwrite("children = 3\0002\n", 1, 15, f), 15);
    fclose(f);
    worker_conf_defaults(&c);
    assert_int_equal(worker_conf_load(&c, path, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, ":1: holds a NUL byte (at byte 13 of the line)"));
    assert_int_equal(c.children, 1);
    /* a '#' inside a value is kept, one after a blank starts a comment */
    f = fopen(path, "w");
    fprintf(f, "model_path = /opt/run#2/models # the models\n");
    fclose(f);
    assert_int_equal(worker_conf_load(&c, path, err, sizeof err), TS_OK);
    assert_string_equal(c.model_path, "/opt/run#2/models");
    /* no key before '=': said so, not "unknown key ''" */
    assert_int_equal(worker_conf_set(&c, "", "3", err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "no key before '=' (got '=3'; give KEY = VALUE"));
    unlink(path);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(conf_should_read_keys_and_name_bad_ones),
        cmocka_unit_test(conf_should_take_long_lines_and_refuse_longer),
        cmocka_unit_test(worker_should_fly_a_job_like_the_model_and_stop_on_sigterm),
        cmocka_unit_test(worker_should_reconnect_with_a_new_ready_after_a_disconnect),
        cmocka_unit_test(worker_should_throttle_rows_and_heartbeat_meanwhile),
        cmocka_unit_test(worker_should_take_the_jobs_its_max_rows_announces),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
