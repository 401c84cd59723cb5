/* worker.c - one worker child; see worker.h.
 *
 * The life of a child (Paranoid Pirate, ZeroMQ guide ch. 4):
 *
 *   connect --ready--> serving --(no message for interval x liveness)-->
 *   lost: close the socket, sleep back-off (reconnect_min doubling to
 *   reconnect_max), connect again with a new socket and a new ready.
 *   Any message from the broker resets the back-off. A disconnect from the
 *   broker is handled like a lost broker (reconnect), since a broker that
 *   stops cleanly will usually come back.
 *   SIGTERM / SIGINT: stop taking jobs; a job in hand is finished and its
 *   result sent (but one still stepping a quasi-random sequence to far
 *   rows is given up: the steps left may be years); then disconnect and
 *   exit 0.
 *
 * A job names its study's spec by digest and its rows by number (protocol
 * version 3): the spec comes with the first job of that digest and is kept
 * parsed (worker/wjob.h); the inputs are generated here with the broker's
 * code, then flown. A job that cannot be flown at all (a spec that does
 * not parse, an unknown digest, rows past the study) is answered with a
 * reject naming why; the broker gives its rows to another worker.
 *
 * A job is flown in chunks through model_run_batch so that a long job still
 * sends heartbeats on time: the chunk is sized by time, not rows (about an
 * eighth of the heartbeat interval of work, from the last chunk's speed,
 * between CHUNK_MIN and CHUNK_MAX rows), so a slow model or a loaded
 * machine does not starve the heartbeats. */
#include "worker/worker.h"
#include "proto/curve.h"
#include "worker/supervisor.h"

#include "base/err.h"
#include "proto/proto.h"
#include "model/model.h"
#include "model/registry.h"
#include "model/runner.h"
#include "worker/wjob.h"
#include "worker/wlisten.h"
#include "worker/wsend.h"
#include "worker/wpeer.h"
#include "worker/worker_log.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <zmq.h>

#define CHUNK_MIN 16
#define CHUNK_MAX 4096
#define STOP_LINGER_MS 2000
#define WORKER_MAX_MODELS 64

static volatile sig_atomic_t s_stop;

static void s_on_signal(int sig)
{
    (void)sig;
    s_stop = 1;
}

typedef struct {
    const worker_conf *c;
    int slot;
    void *ctx;
    void *sock;
    wpeer peer;            /* sock's connection and handshake events */
    proto_limits limits;
    int interval_ms;
    int liveness;
    wlisten listen;        /* the broker's silence, counted while listening */
    int64_t last_send;     /* ms: last message to the broker */
    int heard;             /* a message came on this connection */
    unsigned long long dropped; /* messages dropped on it (worker_log_drop) */
    /* one chunk's buffers (CHUNK_MAX rows), kept between jobs */
    size_t cap_rows, cap_in, cap_out, cap_gen;
    double *gen;           /* c x nparams: the chunk's rows as generated */
    double *in;            /* c x nparams, valid rows compacted */
    double *out;           /* c x noutputs */
    int *status;           /* c */
    unsigned char *bad;    /* c: row failed check() */
    wspecs *specs;         /* the specs the broker sent, parsed */
    uint64_t jobs, rows;
    size_t chunk;          /* rows per model_run_batch call, adapted by time */
    char *reason;          /* CHUNK_MAX x MODEL_REASON_MAX: failed rows' reasons */
    const model_t *rmodel[WORKER_MAX_MODELS]; /* models flown so far ... */
    model_runner *runner[WORKER_MAX_MODELS];  /* ... and their runners */
    size_t nrunners;
} s_worker;

#define LOG(w, level, ...) worker_log((w)->c->log_level, (level), __VA_ARGS__)
#define DROPPED(w, ...) worker_log_drop((w)->c->log_level, &(w)->dropped, __VA_ARGS__)

static int64_t s_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static double s_sec(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void s_heartbeat_if_due(s_worker *w);

/* The throttle (row_delay_us): rows x row_delay_us of sleep after a chunk,
 * in slices of at most a quarter heartbeat interval with a heartbeat
 * between them, resumed after a signal (the throttle holds: a study
 * throttled so that it lasts N seconds lasts them however fast the machine). */
static void s_throttle(s_worker *w, size_t rows)
{
    int64_t left_us = (int64_t)rows * w->c->row_delay_us;
    int64_t slice_us = (int64_t)w->interval_ms * 250;
    while (left_us > 0) {
        int64_t us = left_us < slice_us ? left_us : slice_us;
        struct timespec ts = { (time_t)(us / 1000000), (long)(us % 1000000) * 1000L };
        while (nanosleep(&ts, &ts) != 0 && errno == EINTR)
            ;
        left_us -= us;
        s_heartbeat_if_due(w);
    }
}

static void s_tick(void *arg) { s_heartbeat_if_due(arg); }

/* Between steps of a quasi-random sequence to a job's far rows
 * (wjob_inputs_ticked): a heartbeat when due; give the job up on a stop
 * signal, since the steps left may be years of work. */
static int s_advance_tick(void *arg)
{
    s_heartbeat_if_due(arg);
    return s_stop != 0;
}

static model_runner *s_runner(s_worker *w, const model_t *m)
{
    for (size_t i = 0; i < w->nrunners; i++)
        if (w->rmodel[i] == m)
            return w->runner[i];
    if (w->nrunners == WORKER_MAX_MODELS)
        return NULL;
    model_runner *r = model_runner_new(m);
    if (r) {
        w->rmodel[w->nrunners] = m;
        w->runner[w->nrunners++] = r;
    }
    return r;
}

/* The sending (worker/wsend.h), with the time of the last message sent
 * kept for the heartbeats. A send that failed waited for the broker (its
 * send timeout) and is held against it (worker/wlisten.h). */
static int s_sent(s_worker *w, int rc)
{
    if (rc == 0)
        w->last_send = s_ms();
    else
        wlisten_send_failed(&w->listen, s_ms());
    return rc;
}

static int s_send(s_worker *w, const proto_msg *m)
{
    return s_sent(w, wsend_msg(w->sock, w->c->log_level, m));
}

static int s_send_result(s_worker *w, proto_msg *res)
{
    return s_sent(w, wsend_result(w->sock, w->c->log_level, res));
}

static int s_send_simple(s_worker *w, proto_type t, const char *message)
{
    return s_sent(w, wsend_simple(w->sock, w->c->log_level, t, message));
}

static void s_close(s_worker *w, int linger_ms)
{
    if (!w->sock)
        return;
    wpeer_stop(&w->peer, w->sock);
    zmq_setsockopt(w->sock, ZMQ_LINGER, &linger_ms, sizeof linger_ms);
    zmq_close(w->sock);
    w->sock = NULL;
}

/* The most messages a child's socket takes in before it leaves the rest
 * to the kernel's socket buffers and the broker's queue (ZMQ_RCVHWM): the
 * jobs it holds (capacity; a job sent after a lease ran out may come
 * while the old one flies), and this many more for heartbeats and a
 * disconnect (the child reads its socket between jobs, so a long job's
 * heartbeats wait there; small, they fill the broker's queue, hwm, only
 * after thousands of intervals in one job). Each message may be
 * max_msg_bytes long, so this bounds what a broker, broken or hostile, can
 * make the child hold (RELIABILITY.md); libzmq has no bound in bytes. */
#define RCVHWM_SLACK 8

static int s_open(s_worker *w)
{
    int hwm = 1000, rcvhwm = w->c->capacity + RCVHWM_SLACK;
    int64_t maxmsg = (int64_t)w->limits.max_msg;
    int64_t lost_ms = (int64_t)w->interval_ms * w->liveness;
    int sndtimeo = lost_ms > INT_MAX ? INT_MAX : (int)lost_ms;
    int linger = 0;

    w->sock = zmq_socket(w->ctx, ZMQ_DEALER);
    if (!w->sock) {
        LOG(w, WLOG_ERROR, "cannot make a DEALER socket: %s", zmq_strerror(errno));
        return -1;
    }
    zmq_setsockopt(w->sock, ZMQ_MAXMSGSIZE, &maxmsg, sizeof maxmsg);
    zmq_setsockopt(w->sock, ZMQ_SNDHWM, &hwm, sizeof hwm);
    zmq_setsockopt(w->sock, ZMQ_RCVHWM, &rcvhwm, sizeof rcvhwm);
    zmq_setsockopt(w->sock, ZMQ_SNDTIMEO, &sndtimeo, sizeof sndtimeo);
    zmq_setsockopt(w->sock, ZMQ_LINGER, &linger, sizeof linger);
    if (strstr(w->c->broker, "://[")) { /* an IPv6 address: tcp://[::1]:5556 */
        int one = 1;
        zmq_setsockopt(w->sock, ZMQ_IPV6, &one, sizeof one);
    }
    {
        char cerr[TS_ERRLEN];
        if (curve_setup_client_files(w->sock, w->c->curve_secret_key, w->c->curve_broker_key,
                                     cerr, sizeof cerr) != 0) {
            LOG(w, WLOG_ERROR, "CURVE: %s", cerr);
            s_close(w, 0);
            return SUPERVISOR_EXIT_CONFIG;
        }
    }
    /* to say, when the broker stays silent, whether anything listens there */
    wpeer_start(&w->peer, w->ctx, w->sock, w->slot);
    if (zmq_connect(w->sock, w->c->broker) != 0) {
        int e = errno;
        LOG(w, WLOG_ERROR, "cannot connect to %s: %s (check --broker)", w->c->broker,
            zmq_strerror(e));
        s_close(w, 0);
        /* a malformed endpoint or an unknown transport fails every time */
        return (e == EINVAL || e == EPROTONOSUPPORT || e == ENOCOMPATPROTO) ? SUPERVISOR_EXIT_CONFIG
                                                                             : -1;
    }
    w->last_send = s_ms();
    wlisten_reset(&w->listen, w->last_send);
    w->heard = 0;
    w->dropped = 0;
    return 0;
}

/* Make the buffers hold n rows of nin inputs and nout outputs. */
static int s_reserve(s_worker *w, size_t n, size_t nin, size_t nout)
{
    if (n > w->cap_rows) {
        int *st = realloc(w->status, n * sizeof *st);
        if (st)
            w->status = st;
        unsigned char *b = realloc(w->bad, n);
        if (b)
            w->bad = b;
        if (!st || !b)
            return TS_ENOMEM;
        w->cap_rows = n;
    }
    if (n * nin > w->cap_gen) {
        double *p = realloc(w->gen, n * nin * sizeof *p);
        if (!p)
            return TS_ENOMEM;
        w->gen = p;
        w->cap_gen = n * nin;
    }
    if (n * nin > w->cap_in) {
        double *p = realloc(w->in, n * nin * sizeof *p);
        if (!p)
            return TS_ENOMEM;
        w->in = p;
        w->cap_in = n * nin;
    }
    if (n * nout > w->cap_out) {
        double *p = realloc(w->out, n * nout * sizeof *p);
        if (!p)
            return TS_ENOMEM;
        w->out = p;
        w->cap_out = n * nout;
    }
    return TS_OK;
}

/* A look at the socket (worker/wlisten.h): a gap since the last one is
 * time this child did not listen, not held against the broker. */
static void s_look(s_worker *w)
{
    int64_t gap = wlisten_look(&w->listen, s_ms(), w->interval_ms);
    if (wlisten_gap_worth_logging(gap, w->interval_ms))
        LOG(w, WLOG_WARN, "did not look at the broker for %.1f s (the process or the machine "
            "was stopped or starved): its silence meanwhile is not held against it", gap / 1e3);
}

/* While a job is being flown (called between chunks, throttle slices and
 * from an external model's tick): a heartbeat once half an interval has
 * passed since the last message, so that even with the tick's own period
 * of a quarter interval the broker hears from us within 0.75 interval -
 * also before the broker's first heartbeat has told us its interval, when
 * ours (worker.conf, 2500 ms) may be longer than the broker's. */
static void s_heartbeat_if_due(s_worker *w)
{
    s_look(w);
    if (s_ms() - w->last_send >= w->interval_ms / 2)
        s_send_simple(w, PROTO_HEARTBEAT, NULL);
}

/* Row i's failure from its status index st (check() failures are handled
 * by the caller). */
static int s_set_status(proto_rows *r, size_t i, const model_t *m, int st)
{
    char reason[PROTO_MAX_REASON];
    const char *sname = (st > 0 && (size_t)st < m->nstatuses) ? m->statuses[st] : "failed";
    snprintf(reason, sizeof reason, "the %s model reported '%s'", m->name, sname);
    return proto_rows_set_failure(r, i, sname, reason);
}

/* Row i of res takes the model's verdict on flown row v (w->status[v],
 * w->reason): failed with its reason, or a status the model names. A
 * result cannot carry an infinity (PROTOCOL.md): an infinite output
 * becomes NaN, and a row flown normally with one is failed as
 * invalid_output naming the output (as the broker records a NaN one). */
static int s_row_status(const s_worker *w, proto_rows *res, size_t i, const model_t *m, size_t v)
{
    int s = w->status[v], inf = 0;
    double *o = res->out + i * m->noutputs;
    /* one pass over the outputs in the usual case (all finite or NaN); a
     * row with an infinity is explained (model_outputs_invalid) before
     * its infinities are blanked */
    for (size_t j = 0; j < m->noutputs; j++)
        inf |= isinf(o[j]);
    if (inf) {
        char why[PROTO_MAX_REASON] = "";
        int invalid = s == 0 && model_outputs_invalid(m, o, 1, why, sizeof why);
        for (size_t j = 0; j < m->noutputs; j++)
            if (isinf(o[j]))
                o[j] = NAN;
        if (invalid)
            return proto_rows_set_failure(res, i, MODEL_INVALID_OUTPUT, why);
    }
    if (s == MODEL_FAILED)
        return proto_rows_set_failure(res, i, "failed", w->reason + v * MODEL_REASON_MAX);
    return s > 0 ? s_set_status(res, i, m, s) : TS_OK;
}

/* Fly chunk rows [k, k + c) of a job into res: inputs generated into
 * w->gen (wjob_inputs), each row checked (model_check: a row the design
 * made invalid is recorded as invalid_input with NaN outputs), flown with
 * the runner. Fast path (the usual case): every row of the chunk passes
 * check() and the generated block is flown as it is, straight into the
 * result's output block; otherwise the valid rows are compacted into the
 * worker's buffers and scattered back. Returns TS_OK, TS_EINVAL (the rows
 * cannot be generated: err says why), TS_ELIMIT (a stop signal came while
 * a quasi-random sequence was stepped to far rows, with heartbeats between
 * the steps) or TS_ENOMEM. */
static int s_fly_chunk(s_worker *w, const study_t *st, model_runner *r, const proto_msg *job,
                       size_t k, size_t c, const model_tick *tick, proto_rows *res, char *err,
                       size_t errlen)
{
    const model_t *m = study_model(st);
    size_t np = m->nparams, no = m->noutputs, nvalid = 0;
    double *out = res->out + k * no;
    int rc = wjob_inputs_ticked(st, job->rows.row + k, c, w->gen, s_advance_tick, w, err, errlen);
    if (rc != TS_OK)
        return rc == TS_ELIMIT ? TS_ELIMIT : TS_EINVAL;
    nvalid = model_check_rows(m, c, w->gen, w->bad);
    if (nvalid == c) {
        model_runner_fly(r, c, w->gen, out, w->status, w->reason, tick);
        if (w->c->row_delay_us > 0)
            s_throttle(w, c);
        for (size_t i = 0; i < c; i++)
            if (s_row_status(w, res, k + i, m, i) != TS_OK)
                return TS_ENOMEM;
        return TS_OK;
    }
    nvalid = 0;
    for (size_t i = 0; i < c; i++)
        if (!w->bad[i])
            memcpy(w->in + nvalid++ * np, w->gen + i * np, np * sizeof *w->in);
    if (nvalid > 0)
        model_runner_fly(r, nvalid, w->in, w->out, w->status, w->reason, tick);
    if (w->c->row_delay_us > 0)
        s_throttle(w, nvalid);
    /* scatter back in job order; rows that failed check() get NaN outputs */
    for (size_t i = 0, v = 0; i < c; i++) {
        double *dst = out + i * no;
        if (w->bad[i]) {
            char msg[TS_ERRLEN];
            model_check(m, w->gen + i * np, msg, sizeof msg);
            for (size_t j = 0; j < no; j++)
                dst[j] = NAN;
            if (proto_rows_set_failure(res, k + i, "invalid_input", msg) != TS_OK)
                return TS_ENOMEM;
            continue;
        }
        memcpy(dst, w->out + v * no, no * sizeof *dst);
        if (s_row_status(w, res, k + i, m, v) != TS_OK)
            return TS_ENOMEM;
        v++;
    }
    return TS_OK;
}

/* Fly a job into res (a PROTO_RESULT already initialised), chunk by
 * chunk (s_fly_chunk: generate, check, fly; the chunk's rows stay in the
 * cache from their generation to their flight). The chunk is sized by
 * time, not rows (about an eighth of the heartbeat interval of work, from
 * the last chunk's speed, between CHUNK_MIN and CHUNK_MAX rows), with a
 * heartbeat between chunks and the runner's tick while an external model
 * works, so that a slow model or a loaded machine does not starve the
 * heartbeats. Returns TS_OK, TS_EINVAL (the job cannot be flown here:
 * res->code and res->message say why, for a reject), TS_ELIMIT (given up
 * on a stop signal: res->message says where) or TS_ENOMEM. */
static int s_fly(s_worker *w, const proto_msg *job, proto_msg *res)
{
    const proto_rows *jr = &job->rows;
    study_t *st = NULL;
    char err[TS_ERRLEN];
    size_t n = jr->n, no;

    res->study = job->study;
    res->job = job->job;
    if (!w->specs && !(w->specs = wspecs_new()))
        return TS_ENOMEM;
    if (wspecs_get_ticked(w->specs, job, s_advance_tick, w, &st, res->code, sizeof res->code,
                          res->message, sizeof res->message) != TS_OK)
        return TS_EINVAL;
    const model_t *m = study_model(st);
    no = m->noutputs;
    if (wjob_rows_ok(st, jr->row, n, err, sizeof err) != TS_OK)
        goto bad_rows;
    model_runner *r = s_runner(w, m);
    if (!r || s_reserve(w, CHUNK_MAX, m->nparams, no) != TS_OK ||
        (!w->reason && !(w->reason = malloc((size_t)CHUNK_MAX * MODEL_REASON_MAX))))
        return TS_ENOMEM; /* no result: the lease runs out and the rows are re-queued */
    /* the outputs block is the result's data frame (s_send_result) */
    if (proto_rows_alloc(&res->rows, n, 0, 0, 0) != TS_OK)
        return TS_ENOMEM;
    res->rows.nout = no;
    res->rows.out_names = calloc(no, sizeof *res->rows.out_names);
    res->rows.out = proto_result_out_alloc(n, no);
    if (!res->rows.out_names || !res->rows.out)
        return TS_ENOMEM;
    for (size_t j = 0; j < no; j++)
        if (proto_rows_set_out_name(&res->rows, j, m->outputs[j].name) != TS_OK)
            return TS_ENOMEM;
    memcpy(res->rows.row, jr->row, n * sizeof *jr->row);

    double target = w->interval_ms / 8000.0; /* s of work per chunk */
    model_tick tick = { s_tick, w, w->interval_ms / 4 };
    if (w->chunk < CHUNK_MIN || w->chunk > CHUNK_MAX)
        w->chunk = 256;
    for (size_t k = 0; k < n;) {
        size_t c = n - k < w->chunk ? n - k : w->chunk;
        double t0 = s_sec();
        int rc = s_fly_chunk(w, st, r, job, k, c, &tick, &res->rows, err, sizeof err);
        if (rc == TS_EINVAL)
            goto bad_rows;
        if (rc == TS_ELIMIT)
            snprintf(res->message, sizeof res->message, "%s", err);
        if (rc != TS_OK)
            return rc;
        double dt = s_sec() - t0;
        k += c;
        s_heartbeat_if_due(w);
        if (c == w->chunk) {
            double want = dt > 0 ? (double)c * target / dt : (double)CHUNK_MAX;
            w->chunk = want < CHUNK_MIN ? CHUNK_MIN : want > CHUNK_MAX ? CHUNK_MAX : (size_t)want;
        }
    }
    w->jobs++;
    w->rows += n;
    return TS_OK;

bad_rows:
    snprintf(res->code, sizeof res->code, "bad_rows");
    snprintf(res->message, sizeof res->message, "job %llu of study %llu: %.400s",
             (unsigned long long)job->job, (unsigned long long)job->study, err);
    return TS_EINVAL;
}

static void s_handle_job(s_worker *w, const proto_msg *job)
{
    proto_msg res;
    int64_t t0 = s_ms(), t1;

    proto_msg_init(&res, PROTO_RESULT);
    int rc = s_fly(w, job, &res);
    if (rc == TS_EINVAL || rc == TS_ELIMIT) {
        /* this job cannot be flown here, or no longer (a stop signal while
         * its rows were still far): say so; the broker re-queues it, its
         * rows not blamed */
        proto_msg rej;
        proto_msg_init(&rej, PROTO_REJECT);
        rej.job = job->job;
        rej.study = job->study;
        snprintf(rej.code, sizeof rej.code, "%s", rc == TS_ELIMIT ? "stopping" : res.code);
        snprintf(rej.message, sizeof rej.message, "%s", res.message);
        LOG(w, WLOG_WARN, rc == TS_ELIMIT ? "job %llu given up on the stop signal (%s): %s"
                                          : "job %llu rejected (%s): %s",
            (unsigned long long)job->job, rej.code, rej.message);
        s_send(w, &rej);
        proto_msg_clear(&rej);
    } else if (rc != TS_OK) {
        /* could not even build the result: send nothing; the lease runs
         * out and the broker re-queues the rows */
        LOG(w, WLOG_ERROR, "job %llu: out of memory building the result",
            (unsigned long long)job->job);
    } else {
        t1 = s_ms();
        s_send_result(w, &res);
        LOG(w, WLOG_DEBUG, "job %llu study %llu: %zu rows flown in %lld ms, sent in %lld ms",
            (unsigned long long)job->job, (unsigned long long)job->study, job->rows.n,
            (long long)(t1 - t0), (long long)(s_ms() - t1));
    }
    proto_msg_clear(&res);
}

/* Receive every waiting message. Returns 1 if the broker said disconnect. */
static int s_drain(s_worker *w)
{
    while (!s_stop) { /* after a stop signal, queued jobs are left to the broker */
        zmq_msg_t frame;
        zmq_msg_init(&frame);
        int rc = zmq_msg_recv(&frame, w->sock, ZMQ_DONTWAIT);
        if (rc < 0) {
            zmq_msg_close(&frame);
            return 0; /* EAGAIN, EINTR: nothing more now */
        }
        int more = zmq_msg_more(&frame);
        if (more) {
            /* a body is one frame: drop this message whole */
            while (more) {
                zmq_msg_close(&frame);
                zmq_msg_init(&frame);
                if (zmq_msg_recv(&frame, w->sock, 0) < 0)
                    break;
                more = zmq_msg_more(&frame);
            }
            zmq_msg_close(&frame);
            DROPPED(w, "dropped a message of more than one frame from the broker");
            continue;
        }
        wlisten_heard(&w->listen, s_ms());
        w->heard = 1;
        proto_msg m;
        char err[TS_ERRLEN];
        int64_t td = s_ms();
        rc = proto_decode(zmq_msg_data(&frame), zmq_msg_size(&frame), PROTO_FROM_BROKER,
                          &w->limits, &m, err, sizeof err);
        zmq_msg_close(&frame);
        if (rc != TS_OK) {
            proto_msg_clear(&m);
            if (strncmp(err, "protocol version mismatch", 25) == 0) {
                /* another tsimoa version: nothing it sends can be used */
                LOG(w, WLOG_ERROR, "the broker at %s speaks another protocol: %s", w->c->broker,
                    err);
                return 1;
            }
            DROPPED(w, "dropped a malformed message from the broker: %s", err);
            continue;
        }
        int quit = 0;
        switch (m.type) {
        case PROTO_JOB:
            LOG(w, WLOG_DEBUG, "job %llu: %zu rows decoded in %lld ms", (unsigned long long)m.job,
                m.rows.n, (long long)(s_ms() - td));
            s_handle_job(w, &m);
            break;
        case PROTO_HEARTBEAT:
            /* the broker judges this worker by its own interval and
             * liveness: adopt any it may be configured with (heartbeat_ms
             * 10..3600000, liveness 1..1000; the decoder bounds both), or
             * a broker set outside the worker's own ranges drops it */
            if (m.interval_ms >= 1)
                w->interval_ms = (int)m.interval_ms;
            if (m.liveness >= 1)
                w->liveness = (int)m.liveness;
            break;
        case PROTO_DISCONNECT:
            LOG(w, WLOG_INFO, "broker said disconnect%s%s", m.message[0] ? ": " : "", m.message);
            quit = 1;
            break;
        default:
            DROPPED(w, "ignored a '%s' message from the broker", proto_type_name(m.type));
            break;
        }
        proto_msg_clear(&m);
        if (quit)
            return 1;
    }
    return 0;
}

/* Sleep ms, waking early on a stop signal. */
static void s_nap(int ms)
{
    int64_t until = s_ms() + ms;
    while (!s_stop) {
        int64_t left = until - s_ms();
        if (left <= 0)
            break;
        struct timespec ts = { (time_t)(left / 1000), (long)(left % 1000) * 1000000L };
        nanosleep(&ts, NULL);
    }
}

int worker_child_run(const worker_conf *c, int slot)
{
    s_worker w;
    struct sigaction sa;
    int backoff = c->reconnect_min_ms;

    memset(&w, 0, sizeof w);
    w.c = c;
    w.slot = slot;
    w.interval_ms = c->heartbeat_ms;
    w.liveness = c->liveness;
    proto_limits_default(&w.limits);
    w.limits.max_rows = wsend_job_rows(c);
    w.limits.max_msg = (size_t)c->max_msg_bytes < PROTO_MAX_MSG_BYTES ? (size_t)c->max_msg_bytes
                                                                       : PROTO_MAX_MSG_BYTES;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = s_on_signal; /* no SA_RESTART: zmq_poll returns EINTR */
    sigemptyset(&sa.sa_mask);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    sa.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &sa, NULL);

    w.ctx = zmq_ctx_new();
    if (!w.ctx) {
        LOG(&w, WLOG_ERROR, "cannot make a ZeroMQ context: %s", zmq_strerror(errno));
        return 1;
    }
    LOG(&w, WLOG_INFO, "worker %d connecting to %s", slot, c->broker);
    while (!s_stop) {
        int orc = s_open(&w);
        if (orc != 0) {
            zmq_ctx_term(w.ctx);
            return orc == SUPERVISOR_EXIT_CONFIG ? SUPERVISOR_EXIT_CONFIG : 1;
        }
        s_sent(&w, wsend_ready(w.sock, c->log_level, c->capacity, w.limits.max_rows));
        int lost = 0;
        while (!s_stop) {
            int64_t now = s_ms();
            int64_t next_hb = w.last_send + w.interval_ms;
            long timeout = (long)(next_hb - now), quarter = w.interval_ms / 4;
            if (timeout > quarter) /* look at least every quarter interval (wlisten.h) */
                timeout = quarter;
            if (timeout < 0)
                timeout = 0;
            zmq_pollitem_t item = { w.sock, 0, ZMQ_POLLIN, 0 };
            int rc = zmq_poll(&item, 1, timeout);
            if (rc < 0 && errno != EINTR) {
                LOG(&w, WLOG_ERROR, "zmq_poll: %s", zmq_strerror(errno));
                lost = 1;
                break;
            }
            if (rc > 0 && (item.revents & ZMQ_POLLIN)) {
                if (s_drain(&w)) {
                    lost = 1;
                    break;
                }
                backoff = c->reconnect_min_ms;
            }
            wpeer_drain(&w.peer);
            s_look(&w);
            now = s_ms();
            if (wlisten_silence(&w.listen, now) > (int64_t)w.interval_ms * w.liveness) {
                char why[768];
                wpeer_explain(&w.peer, c->broker, c->curve_secret_key[0] != '\0', why, sizeof why);
                LOG(&w, WLOG_WARN, "no word from the broker at %s for %lld ms: %s%sreconnecting in %d ms",
                    c->broker, (long long)wlisten_silence(&w.listen, now), why, why[0] ? "; " : "", backoff);
                lost = 1;
                break;
            }
            if (now - w.last_send >= w.interval_ms)
                s_send_simple(&w, PROTO_HEARTBEAT, NULL);
        }
        if (!lost)
            break;
        s_close(&w, 0);
        s_nap(backoff);
        backoff = backoff * 2 > c->reconnect_max_ms ? c->reconnect_max_ms : backoff * 2;
    }
    if (w.sock) {
        /* a broker that never answered gets no farewell to wait for */
        if (w.heard)
            s_send_simple(&w, PROTO_DISCONNECT, "worker stopping");
        s_close(&w, w.heard ? STOP_LINGER_MS : 0);
    }
    zmq_ctx_term(w.ctx);
    LOG(&w, WLOG_INFO, "worker %d stopped after %llu jobs, %llu rows", slot,
        (unsigned long long)w.jobs, (unsigned long long)w.rows);
    for (size_t i = 0; i < w.nrunners; i++)
        model_runner_free(w.runner[i]);
    free(w.reason);
    wspecs_free(&w.specs);
    free(w.gen);
    free(w.in);
    free(w.out);
    free(w.status);
    free(w.bad);
    return 0;
}

int worker_child_main(int slot, void *arg)
{
    const worker_conf *c = arg;
    /* a lower priority for the flying, not for the supervisor: a broker or
     * clients on the same host answer promptly however busy the children */
    errno = 0;
    if (c->nice > 0 && nice(c->nice) == -1 && errno != 0)
        worker_log(c->log_level, WLOG_WARN, "child %d: nice(%d) failed: %s", slot, c->nice,
                   strerror(errno));
    return worker_child_run(c, slot);
}
