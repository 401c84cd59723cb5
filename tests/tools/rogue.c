/* rogue.c - misbehaving peers for the broker's integrity tests
 * (tests/integration/integrity_*.sh). Each mode is one peer that breaks a
 * rule on purpose, in a way the test controls step by step:
 *
 *   rogue forge --endpoint EP --study S --rows N [--repeat K]
 *       a peer that never says ready sends K results for rows 0..N-1 of
 *       study S (job 1, lifesat outputs 1e308 and NaN), then prints what
 *       came back ("disconnect: ..." lines)
 *   rogue liar --endpoint EP [--seconds T]
 *       a worker (ready, capacity 1) that answers its first job three
 *       times falsely - with a row the job does not have, under another
 *       study's id, for a job id it was never given - and then truly; it
 *       flies every job honestly (model_run_batch, as tsimoa-worker does)
 *       until no job came for T seconds (default 3)
 *   rogue nan --endpoint EP [--seconds T]
 *       a worker whose results (every job's) have NaN in the first
 *       output of every row although the status says normal
 *   rogue frames --endpoint EP [--seconds T]
 *       a worker (ready, capacity 1) that breaks the rules of the result's
 *       data frame and of leases, one violation per job, saying ready
 *       again whenever the broker drops it: a result without its data
 *       frame, with two data frames, a data frame 8 bytes short, 8 bytes
 *       long, with an infinite output, with a status byte naming no
 *       status; a result with a row outside its lease (then the true one),
 *       a reject for a job it was never given (then the true result), and
 *       "unknown_spec" for a job sent without the spec (the broker must
 *       send the spec with the next job: "spec sent again with job N");
 *       then it flies honestly until no job came for T seconds. Prints
 *       "violation K: WHAT" as it goes.
 *   rogue rejecter --endpoint EP [--seconds T]
 *       a worker that rejects every job ("bad_spec": it cannot parse the
 *       spec); prints "jobs N" at the end
 *   rogue mute --endpoint EP --seconds T
 *       a worker that says ready (capacity 2) and heartbeats, takes jobs
 *       and never answers one; prints "job J: N rows from R" as each job
 *       arrives and "jobs N" at the end
 *   rogue bystander --endpoint EP --seconds T
 *       a worker that says ready announcing no model, so it is never given
 *       a job nor quarantined (while it is connected the broker never
 *       waives a quarantine), and heartbeats for T seconds; prints "jobs N"
 *       at the end
 *   rogue hoard --endpoint EP --study S --requests N --seconds T
 *       a client that sends N `results --rows` requests and never reads a
 *       reply, holding the connection T seconds
 *   rogue idle --endpoint EP --count N --seconds T
 *       N idle client connections (one DEALER each, each sends a ping so
 *       the broker sees it), held T seconds
 *   rogue pages --endpoint EP --out FILE --seconds T
 *       a broker (a ROUTER bound to EP, tcp://127.0.0.1:* picks a port,
 *       written to FILE) whose answers to `results` break the results
 *       page's rules, one violation per request: a data frame 8 bytes
 *       short, none, two, 8 bytes long, a status byte naming no status,
 *       a page announcing 4 000 000 rows of 256 inputs; then true pages
 *       of one row (inputs a, b; output y). Stops after T seconds without
 *       a request.
 *
 * --key FILE and --broker-key FILE make the connections CURVE clients. */
#include "base/err.h"
#include "core/study.h"
#include "proto/curve.h"
#include "model/model.h"
#include "model/registry.h"
#include "proto/proto.h"
#include "worker/wjob.h"
#include "tests/tools/lib/peer.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <zmq.h>

static const char *s_key, *s_bkey;
static int s_no_models; /* bystander: ready announces no model */

/* ready, announcing every built-in model with its digest as a genuine
 * worker does (protocol version 2: a worker announcing no models gets no
 * jobs, and a rogue must get jobs to misbehave with them). */
static void s_ready(void *s, uint32_t capacity)
{
    proto_msg m;
    proto_model models[PROTO_MAX_MODELS];
    size_t nm = model_count() < PROTO_MAX_MODELS ? model_count() : PROTO_MAX_MODELS;
    if (s_no_models)
        nm = 0;

    proto_msg_init(&m, PROTO_READY);
    m.capacity = capacity;
    for (size_t i = 0; i < nm; i++) {
        snprintf(models[i].name, sizeof models[i].name, "%s", model_at(i)->name);
        snprintf(models[i].digest, sizeof models[i].digest, "%s", model_digest(model_at(i)));
    }
    m.nmodels = nm;
    m.models = models;
    snprintf(m.generator, sizeof m.generator, "%s", study_generator());
    peer_send(s, &m);
    m.models = NULL; /* not ours to free */
    m.nmodels = 0;
    proto_msg_clear(&m);
}

static void s_simple(void *s, proto_type t)
{
    proto_msg m;
    proto_msg_init(&m, t);
    peer_send(s, &m);
    proto_msg_clear(&m);
}

/* A result for rows[n] of a model's outputs (NULL outputs: 1e308 / NaN),
 * as s_send_as sends it. */
static void s_result_as(void *s, uint64_t job, uint64_t study, const model_t *md,
                        const uint64_t *rows, size_t n, const double *out, const int *status,
                        long dsize, int ndata)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_RESULT);
    m.job = job;
    m.study = study;
    if (proto_rows_alloc(&m.rows, n, 0, md->noutputs, 0))
        exit(2);
    for (size_t j = 0; j < md->noutputs; j++)
        proto_rows_set_out_name(&m.rows, j, md->outputs[j].name);
    memcpy(m.rows.row, rows, n * sizeof *rows);
    for (size_t i = 0; i < n; i++) {
        for (size_t j = 0; j < md->noutputs; j++)
            m.rows.out[i * md->noutputs + j] =
                out ? out[i * md->noutputs + j] : j == 0 ? 1e308 : NAN;
        if (status && status[i] != 0) {
            char reason[PROTO_MAX_REASON];
            const char *sn = (size_t)status[i] < md->nstatuses ? md->statuses[status[i]] : "failed";
            snprintf(reason, sizeof reason, "the %s model reported '%s'", md->name, sn);
            proto_rows_set_failure(&m.rows, i, sn, reason);
        }
    }
    peer_send_as(s, &m, dsize, ndata);
    proto_msg_clear(&m);
}

static void s_result(void *s, uint64_t job, uint64_t study, const model_t *md,
                     const uint64_t *rows, size_t n, const double *out, const int *status)
{
    s_result_as(s, job, study, md, rows, n, out, status, 0, 1);
}

static wspecs *s_specs; /* the specs the broker sent this peer */

/* Fly a job the way tsimoa-worker does: its rows generated from the spec
 * (worker/wjob.h), flown by the model; *md is the study's model. */
static void s_fly(const proto_msg *job, const model_t **md, double **out, int **status)
{
    size_t n = job->rows.n;
    study_t *st = NULL;
    char code[32], msg[512];
    if (!s_specs && !(s_specs = wspecs_new()))
        exit(2);
    if (wspecs_get(s_specs, job, &st, code, sizeof code, msg, sizeof msg)) {
        fprintf(stderr, "rogue: job %" PRIu64 ": %s: %s\n", job->job, code, msg);
        exit(2);
    }
    *md = study_model(st);
    double *in = malloc((n * (*md)->nparams + 1) * sizeof *in);
    *out = calloc(n * (*md)->noutputs + 1, sizeof **out);
    *status = calloc(n + 1, sizeof **status);
    if (!in || !*out || !*status || wjob_inputs(st, job->rows.row, n, in, msg, sizeof msg))
        exit(2);
    model_run_batch(*md, n, in, *out, *status);
    free(in);
}

static void s_reject(void *s, const proto_msg *job, uint64_t jobid, const char *code,
                     const char *why)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_REJECT);
    m.job = jobid;
    m.study = job->study;
    snprintf(m.code, sizeof m.code, "%s", code);
    snprintf(m.message, sizeof m.message, "%s", why);
    peer_send(s, &m);
    proto_msg_clear(&m);
}

static int s_forge(void *ctx, const char *ep, uint64_t study, size_t rows, int repeat)
{
    void *s = peer_dealer(ctx, ep, s_key, s_bkey);
    const model_t *md = model_find("lifesat");
    uint64_t *r = malloc(rows * sizeof *r);
    for (size_t i = 0; i < rows; i++)
        r[i] = i;
    for (int k = 0; k < repeat; k++)
        s_result(s, 1, study, md, r, rows, NULL, NULL);
    free(r);
    proto_msg m;
    double until = peer_now() + 1.5;
    while (peer_now() < until)
        if (peer_recv(s, 100, &m)) {
            if (m.type == PROTO_DISCONNECT)
                printf("disconnect: %s\n", m.message);
            else
                printf("%s\n", proto_type_name(m.type));
            proto_msg_clear(&m);
        }
    zmq_close(s);
    return 0;
}

/* ---- the worker-like modes ---------------------------------------------- */

/* What a worker-like mode does with a disconnect from the broker. */
typedef enum {
    BYE_STOP,  /* print "disconnect: ..." and stop */
    BYE_READY, /* print it and say ready again, as a restarted worker would */
    BYE_QUIET, /* say ready again without a word */
    BYE_IGNORE
} bye_rule;

/* The loop the worker-like modes share: say ready with capacity `ready`,
 * heartbeat every hb seconds, wait for messages 100 ms at a time and hand
 * each job to on_job (which must not clear it), until `seconds` have passed
 * since the last job (or, with from_start, since the start) or a disconnect
 * stops it. Returns the jobs received. */
typedef void (*job_fn)(void *ud, void *s, proto_msg *job);
static int s_serve(void *s, uint32_t ready, double hb, double seconds, int from_start,
                   bye_rule bye, job_fn on_job, void *ud)
{
    s_ready(s, ready);
    double last_job = peer_now(), last_hb = peer_now();
    int jobs = 0;
    while (peer_now() - last_job < seconds) {
        proto_msg m;
        if (peer_now() - last_hb > hb) {
            s_simple(s, PROTO_HEARTBEAT);
            last_hb = peer_now();
        }
        if (!peer_recv(s, 100, &m))
            continue;
        int stop = 0;
        if (m.type == PROTO_DISCONNECT && bye != BYE_IGNORE) {
            if (bye != BYE_QUIET)
                printf("disconnect: %s\n", m.message);
            if (bye == BYE_STOP)
                stop = 1;
            else
                s_ready(s, ready);
        } else if (m.type == PROTO_JOB) {
            jobs++;
            if (!from_start)
                last_job = peer_now();
            if (on_job)
                on_job(ud, s, &m);
        }
        proto_msg_clear(&m);
        if (stop)
            break;
    }
    return jobs;
}

/* An honest result for a job, flown as tsimoa-worker does. */
static void s_answer(void *s, const proto_msg *job)
{
    const model_t *md = NULL;
    double *out;
    int *status;
    s_fly(job, &md, &out, &status);
    s_result(s, job->job, job->study, md, job->rows.row, job->rows.n, out, status);
    free(out);
    free(status);
}

/* A result with one row the job does not have: the one after its last. */
static void s_result_extra_row(void *s, const proto_msg *job, const model_t *md,
                               const double *out)
{
    size_t n = job->rows.n, no = md->noutputs;
    uint64_t *more = malloc((n + 1) * sizeof *more);
    double *o2 = calloc((n + 1) * no, sizeof *o2);
    if (!more || !o2)
        exit(2);
    memcpy(more, job->rows.row, n * sizeof *more);
    more[n] = job->rows.row[n - 1] + 1;
    memcpy(o2, out, n * no * sizeof *o2);
    s_result(s, job->job, job->study, md, more, n + 1, o2, NULL);
    free(more);
    free(o2);
}

/* A result for a job whose data frame is patched after encoding, past the
 * encoder's checks: `len` bytes of `bytes` written at `off` (a negative
 * off counts from the frame's end). With fail_first, the first row is a
 * failed "timeout" row. */
static void s_result_patched(void *s, const proto_msg *job, const model_t *md, const double *out,
                             int fail_first, long off, const void *bytes, size_t len)
{
    size_t n = job->rows.n, no = md->noutputs;
    proto_msg r;
    proto_msg_init(&r, PROTO_RESULT);
    r.job = job->job;
    r.study = job->study;
    if (proto_rows_alloc(&r.rows, n, 0, no, 0))
        exit(2);
    for (size_t j = 0; j < no; j++)
        proto_rows_set_out_name(&r.rows, j, md->outputs[j].name);
    memcpy(r.rows.row, job->rows.row, n * sizeof *r.rows.row);
    memcpy(r.rows.out, out, n * no * sizeof *out);
    if (fail_first)
        proto_rows_set_failure(&r.rows, 0, "timeout", "rogue");
    char *hb;
    void *data;
    size_t hl, dl;
    char err[TS_ERRLEN];
    if (proto_encode_msg(&r, &hb, &hl, &data, &dl, err, sizeof err))
        exit(2);
    size_t at = off < 0 ? dl - (size_t)-off : (size_t)off;
    if (at + len > dl)
        exit(2);
    memcpy((unsigned char *)data + at, bytes, len);
    zmq_send(s, hb, hl, ZMQ_SNDMORE);
    zmq_send(s, data, dl, 0);
    free(hb);
    free(data);
    proto_msg_clear(&r);
}

/* Say goodbye, as a worker that stops does: the broker forgets this peer at
 * once instead of offering the next study's jobs to it. */
static int s_goodbye(void *s, int jobs)
{
    printf("jobs %d\n", jobs);
    s_simple(s, PROTO_DISCONNECT);
    zmq_close(s);
    return 0;
}

/* liar (lies = 1) and nan (lies = 2): see the header. */
typedef struct {
    int lies, first;
} liar;

static void s_liar_job(void *ud, void *s, proto_msg *m)
{
    liar *l = ud;
    const model_t *md = NULL;
    double *out;
    int *status;
    s_fly(m, &md, &out, &status);
    size_t n = m->rows.n;
    if (l->first && l->lies == 1) {
        s_result_extra_row(s, m, md, out);
        /* the right rows under another study's id */
        s_result(s, m->job, m->study + 1, md, m->rows.row, n, out, status);
        /* a job it was never given */
        s_result(s, m->job + 1000, m->study, md, m->rows.row, n, out, status);
        printf("lied 3 times about job %" PRIu64 "\n", m->job);
    }
    if (l->lies == 2) { /* every job: rows of a re-queued job may come in several */
        for (size_t i = 0; i < n; i++)
            if (status[i] == 0)
                out[i * md->noutputs] = NAN;
        printf("sent NaN outputs for job %" PRIu64 " (%zu rows)\n", m->job, n);
    }
    l->first = 0;
    s_result(s, m->job, m->study, md, m->rows.row, n, out, status);
    free(out);
    free(status);
}

static int s_worker(void *ctx, const char *ep, double seconds, int lies)
{
    void *s = peer_dealer(ctx, ep, s_key, s_bkey);
    liar l = {lies, 1};
    return s_goodbye(s, s_serve(s, 1, 0.5, seconds, 0, BYE_STOP, s_liar_job, &l));
}

/* frames: see the header. */
static const char *const s_violation[] = {
    "a result without its data frame", "a result with two data frames",
    "a data frame 8 bytes short", "a data frame 8 bytes long", "an infinite output",
    "a status byte naming no status", "a row outside the lease",
    "a reject for a job it was never given", "unknown_spec for a job sent without its spec"};
#define NVIOLATIONS ((int)(sizeof s_violation / sizeof *s_violation))

typedef struct {
    int v, wait_spec;
} framer;

static void s_frames_job(void *ud, void *s, proto_msg *m)
{
    framer *f = ud;
    if (f->wait_spec) {
        printf("spec %s with job %" PRIu64 "\n", m->spec_text ? "sent again" : "NOT sent", m->job);
        f->wait_spec = 0;
    }
    if (f->v == 8 && m->spec_text) {
        /* keep it (as a worker would), then say it is gone at the next job */
        s_answer(s, m);
        return;
    }
    if (f->v < NVIOLATIONS)
        printf("violation %d: %s\n", f->v, s_violation[f->v]);
    if (f->v == 8) {
        s_reject(s, m, m->job, "unknown_spec", "rogue: forgot the spec");
        f->wait_spec = 1;
        f->v++;
        return;
    }
    const model_t *md = NULL;
    double *out;
    int *status;
    s_fly(m, &md, &out, &status);
    size_t n = m->rows.n;
    const double inf = INFINITY;
    const unsigned char two = 2;
    int honest = 1;
    switch (f->v < NVIOLATIONS ? f->v : -1) {
    case 0: s_result_as(s, m->job, m->study, md, m->rows.row, n, out, status, 0, 0); honest = 0; break;
    case 1: s_result_as(s, m->job, m->study, md, m->rows.row, n, out, status, 0, 2); honest = 0; break;
    case 2: s_result_as(s, m->job, m->study, md, m->rows.row, n, out, status, -8, 1); honest = 0; break;
    case 3: s_result_as(s, m->job, m->study, md, m->rows.row, n, out, status, 8, 1); honest = 0; break;
    case 4: /* the bytes of +Inf as the first output */
        s_result_patched(s, m, md, out, 0, 0, &inf, sizeof inf);
        honest = 0;
        break;
    case 5: /* one failed row, its status byte naming status 2 of 1 */
        s_result_patched(s, m, md, out, 1, (long)(n * md->noutputs * 8), &two, 1);
        honest = 0;
        break;
    case 6: s_result_extra_row(s, m, md, out); break;
    case 7: s_reject(s, m, m->job + 1000, "bad_spec", "rogue: a job it was never given"); break;
    default: break;
    }
    if (honest)
        s_result(s, m->job, m->study, md, m->rows.row, n, out, status);
    f->v++;
    free(out);
    free(status);
}

static int s_frames(void *ctx, const char *ep, double seconds)
{
    void *s = peer_dealer(ctx, ep, s_key, s_bkey);
    framer f = {0, 0};
    return s_goodbye(s, s_serve(s, 1, 0.3, seconds, 0, BYE_READY, s_frames_job, &f));
}

/* rejecter: see the header. */
static void s_reject_job(void *ud, void *s, proto_msg *m)
{
    (void)ud;
    s_reject(s, m, m->job, "bad_spec", "rogue: this worker parses no spec");
}

static int s_rejecter(void *ctx, const char *ep, double seconds)
{
    void *s = peer_dealer(ctx, ep, s_key, s_bkey);
    return s_goodbye(s, s_serve(s, 1, 0.3, seconds, 0, BYE_IGNORE, s_reject_job, NULL));
}

/* mute: see the header (told to go, it says ready again; it never says
 * goodbye). */
static void s_mute_job(void *ud, void *s, proto_msg *m)
{
    (void)ud, (void)s;
    printf("job %" PRIu64 ": %zu rows from %" PRIu64 "\n", m->job, m->rows.n,
           m->rows.n ? m->rows.row[0] : 0);
}

static int s_mute(void *ctx, const char *ep, double seconds)
{
    void *s = peer_dealer(ctx, ep, s_key, s_bkey);
    int jobs = s_serve(s, 2, 0.3, seconds, 1, BYE_QUIET, s_mute_job, NULL);
    printf("jobs %d\n", jobs);
    fflush(stdout);
    zmq_close(s);
    return 0;
}

/* bystander: see the header. */
static int s_bystander(void *ctx, const char *ep, double seconds)
{
    void *s = peer_dealer(ctx, ep, s_key, s_bkey);
    s_no_models = 1;
    int jobs = s_serve(s, 1, 0.3, seconds, 1, BYE_QUIET, NULL, NULL);
    printf("jobs %d\n", jobs);
    fflush(stdout);
    zmq_close(s);
    return 0;
}

static int s_hoard(void *ctx, const char *ep, uint64_t study, int requests, double seconds)
{
    void *s = zmq_socket(ctx, ZMQ_DEALER);
    int one = 1, linger = 0, rcvbuf = 4096;
    char err[TS_ERRLEN];
    zmq_setsockopt(s, ZMQ_RCVHWM, &one, sizeof one);
    zmq_setsockopt(s, ZMQ_RCVBUF, &rcvbuf, sizeof rcvbuf);
    zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger);
    if (curve_setup_client_files(s, s_key, s_bkey, err, sizeof err) || zmq_connect(s, ep)) {
        fprintf(stderr, "rogue: cannot connect\n");
        return 2;
    }
    proto_msg m;
    proto_msg_init(&m, PROTO_RESULTS);
    m.study = study;
    m.want_rows = 1;
    for (int i = 0; i < requests; i++)
        peer_send(s, &m);
    proto_msg_clear(&m);
    printf("sent %d requests\n", requests);
    fflush(stdout);
    struct timespec ts = {(time_t)seconds, (long)((seconds - (time_t)seconds) * 1e9)};
    nanosleep(&ts, NULL);
    zmq_close(s);
    return 0;
}

static int s_idle(void *ctx, const char *ep, int count, double seconds)
{
    struct rlimit rl;
    if (getrlimit(RLIMIT_NOFILE, &rl) == 0) {
        rl.rlim_cur = rl.rlim_max;
        setrlimit(RLIMIT_NOFILE, &rl);
    }
    zmq_ctx_set(ctx, ZMQ_MAX_SOCKETS, count + 16);
    void **s = calloc((size_t)count, sizeof *s);
    int n = 0;
    for (; n < count; n++) {
        s[n] = zmq_socket(ctx, ZMQ_DEALER);
        if (!s[n])
            break;
        int linger = 0;
        zmq_setsockopt(s[n], ZMQ_LINGER, &linger, sizeof linger);
        char err[TS_ERRLEN];
        if (curve_setup_client_files(s[n], s_key, s_bkey, err, sizeof err) ||
            zmq_connect(s[n], ep)) {
            zmq_close(s[n]);
            break;
        }
        s_simple(s[n], PROTO_PING);
    }
    printf("opened %d connections\n", n);
    fflush(stdout);
    struct timespec ts = {(time_t)seconds, (long)((seconds - (time_t)seconds) * 1e9)};
    nanosleep(&ts, NULL);
    for (int i = 0; i < n; i++)
        zmq_close(s[i]);
    free(s);
    return 0;
}

/* ---- a broker whose results pages lie ------------------------------------ */

static int s_pages(void *ctx, const char *ep, const char *out, double seconds)
{
    void *s = zmq_socket(ctx, ZMQ_ROUTER);
    int linger = 0, k = 0;
    char last[256];
    size_t ll = sizeof last;
    zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger);
    if (zmq_bind(s, ep) || zmq_getsockopt(s, ZMQ_LAST_ENDPOINT, last, &ll)) {
        fprintf(stderr, "rogue: cannot bind %s: %s\n", ep, zmq_strerror(errno));
        return 2;
    }
    FILE *f = out ? fopen(out, "w") : stdout;
    if (!f)
        return 2;
    fprintf(f, "%s\n", last);
    if (f != stdout)
        fclose(f);
    double until = peer_now() + seconds;
    while (peer_now() < until) {
        zmq_pollitem_t it = {s, 0, ZMQ_POLLIN, 0};
        if (zmq_poll(&it, 1, 100) <= 0)
            continue;
        zmq_msg_t id, body;
        zmq_msg_init(&id);
        zmq_msg_init(&body);
        if (zmq_msg_recv(&id, s, 0) < 0 || zmq_msg_recv(&body, s, 0) < 0) {
            zmq_msg_close(&id);
            zmq_msg_close(&body);
            continue;
        }
        proto_msg q, r;
        char err[TS_ERRLEN], *hdr = NULL;
        void *data = NULL;
        size_t hlen = 0, dlen = 0;
        if (proto_decode(zmq_msg_data(&body), zmq_msg_size(&body), PROTO_FROM_CLIENT, NULL, &q,
                         err, sizeof err) == 0 && q.type == PROTO_RESULTS) {
            int v = k++; /* the violation of this reply: 0..5, then none */
            proto_msg_init(&r, PROTO_TABLES);
            memcpy(r.req, q.req, sizeof r.req);
            r.info.id = q.study;
            r.info.state = PROTO_DONE;
            r.info.rows_total = r.info.rows_done = 1;
            snprintf(r.info.name, sizeof r.info.name, "lies");
            r.want_rows = 1;
            proto_rows_alloc(&r.rows, 1, 2, 1, 1);
            proto_rows_set_in_name(&r.rows, 0, "a");
            proto_rows_set_in_name(&r.rows, 1, "b");
            proto_rows_set_out_name(&r.rows, 0, "y");
            r.rows.in[0] = 2;
            r.rows.in[1] = 3;
            r.rows.out[0] = 0.5;
            if (v == 4)
                proto_rows_set_failure(&r.rows, 0, "timeout", "");
            proto_encode_msg(&r, &hdr, &hlen, &data, &dlen, err, sizeof err);
            if (v == 4)
                ((unsigned char *)data)[dlen - 1] = 9;
            if (v == 5) { /* 4 000 000 rows of 256 inputs announced in a few bytes */
                free(hdr);
                hdr = malloc(8192);
                size_t o = (size_t)snprintf(hdr, 8192, "{\"v\":%d,\"type\":\"tables\",\"req\":"
                                            "\"%s\",\"info\":{\"study\":\"1\",\"state\":\"done\"},"
                                            "\"rows\":{\"n\":4000000,\"ranges\":[[0,4000000]],"
                                            "\"in\":[", PROTO_VERSION, q.req);
                for (int j = 0; j < 256; j++)
                    o += (size_t)snprintf(hdr + o, 8192 - o, "%s\"c%d\"", j ? "," : "", j);
                o += (size_t)snprintf(hdr + o, 8192 - o, "],\"out\":[\"y\"]}}");
                hlen = o;
            }
            size_t sent = v == 0 ? dlen - 8 : v == 3 ? dlen + 8 : dlen;
            unsigned char *d2 = calloc(1, dlen + 8);
            memcpy(d2, data, dlen);
            zmq_send(s, zmq_msg_data(&id), zmq_msg_size(&id), ZMQ_SNDMORE);
            zmq_send(s, hdr, hlen, v == 1 ? 0 : ZMQ_SNDMORE);
            if (v == 2)
                zmq_send(s, d2, sent, ZMQ_SNDMORE);
            if (v != 1)
                zmq_send(s, d2, sent, 0);
            printf("reply %d: %s\n", v, v == 0 ? "a data frame 8 bytes short" : v == 1 ? "no data frame"
                   : v == 2 ? "two data frames" : v == 3 ? "a data frame 8 bytes long"
                   : v == 4 ? "a status byte naming no status" : v == 5 ? "4000000 rows announced"
                   : "a true page");
            free(d2);
            free(hdr);
            free(data);
            proto_msg_clear(&r);
            until = peer_now() + seconds;
        }
        proto_msg_clear(&q);
        zmq_msg_close(&id);
        zmq_msg_close(&body);
    }
    zmq_close(s);
    return 0;
}

int main(int argc, char **argv)
{
    const char *mode = argc > 1 ? argv[1] : "", *ep = NULL, *out = NULL;
    uint64_t study = 1;
    size_t rows = 27;
    int repeat = 1, requests = 100, count = 100;
    double seconds = 3;
    for (int i = 2; i + 1 < argc; i += 2) {
        const char *k = argv[i], *v = argv[i + 1];
        if (!strcmp(k, "--endpoint"))
            ep = v;
        else if (!strcmp(k, "--study"))
            study = strtoull(v, NULL, 10);
        else if (!strcmp(k, "--rows"))
            rows = strtoull(v, NULL, 10);
        else if (!strcmp(k, "--repeat"))
            repeat = atoi(v);
        else if (!strcmp(k, "--requests"))
            requests = atoi(v);
        else if (!strcmp(k, "--count"))
            count = atoi(v);
        else if (!strcmp(k, "--seconds"))
            seconds = atof(v);
        else if (!strcmp(k, "--key"))
            s_key = v;
        else if (!strcmp(k, "--broker-key"))
            s_bkey = v;
        else if (!strcmp(k, "--out"))
            out = v;
        else {
            fprintf(stderr, "rogue: unknown option %s\n", k);
            return 2;
        }
    }
    if (!ep) {
        fprintf(stderr, "usage: rogue forge|liar|nan|frames|rejecter|mute|bystander|hoard|idle|pages --endpoint EP "
                        "[options] "
                        "(see tests/tools/rogue.c)\n");
        return 2;
    }
    setvbuf(stdout, NULL, _IOLBF, 0);
    void *ctx = zmq_ctx_new();
    int rc = 2;
    if (!strcmp(mode, "forge"))
        rc = s_forge(ctx, ep, study, rows, repeat);
    else if (!strcmp(mode, "liar"))
        rc = s_worker(ctx, ep, seconds, 1);
    else if (!strcmp(mode, "nan"))
        rc = s_worker(ctx, ep, seconds, 2);
    else if (!strcmp(mode, "frames"))
        rc = s_frames(ctx, ep, seconds);
    else if (!strcmp(mode, "rejecter"))
        rc = s_rejecter(ctx, ep, seconds);
    else if (!strcmp(mode, "mute"))
        rc = s_mute(ctx, ep, seconds);
    else if (!strcmp(mode, "bystander"))
        rc = s_bystander(ctx, ep, seconds);
    else if (!strcmp(mode, "hoard"))
        rc = s_hoard(ctx, ep, study, requests, seconds);
    else if (!strcmp(mode, "idle"))
        rc = s_idle(ctx, ep, count, seconds);
    else if (!strcmp(mode, "pages"))
        rc = s_pages(ctx, ep, out, seconds);
    else
        fprintf(stderr, "rogue: unknown mode %s\n", mode);
    wspecs_free(&s_specs);
    zmq_ctx_term(ctx);
    return rc;
}
