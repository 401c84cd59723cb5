/* banalysis.c - the analysis of finished studies off the broker's loop
 * (broker_int.h): one thread with its own SQLite connection (WAL lets it
 * read while the loop writes) builds the tables (core/report.h) of a
 * study whose rows are all stored, or of an ended study a client asked to
 * analyse, and hands the tables back as JSON text; the loop polls the read
 * end of a pipe and stores them (banalysis_collect), so no analysis holds
 * the loop, whatever the study's size.
 *
 * Ownership. A job takes the study's parsed spec (s->plan) and its
 * streaming accumulators (s->racc) with it: the loop never touches them
 * while the thread works (a request that needs the spec meanwhile parses
 * it again), and gets the plan back with the result; the thread never
 * parses or frees a plan. The study stays running (status says
 * "analysing") until its tables are stored; cancelled or deleted
 * meanwhile, its tables are dropped. At a stop the job in hand stops at
 * its next read and is dropped: the study is resumed and analysed again at
 * the next start (its rows are all stored).
 *
 * The thread runs 10 nice steps below the loop: when both want a core,
 * the loop (clients, workers' heartbeats) goes first.
 *
 * analysis_hold (broker.conf, for tests) names a file: each job, its
 * tables built, waits until that file exists before it hands them back,
 * so a study stays "analysing" until the test creates the file, by
 * construction and however fast the analysis; a stop meanwhile drops the
 * job as it does at a read. */
#include "server/broker_int.h"

#include "base/err.h"
#include "base/jsonprint.h"
#include "core/report.h"
#include "server/bqueue.h"
#include "server/slog.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

enum { AJ_FINISH, AJ_ANALYZE };

typedef struct ajob {
    int kind;
    uint64_t study;
    uint64_t rows_done;
    plan_t *plan;             /* the study's, taken; given back */
    report_acc *acc;          /* taken; NULL: the rows are read back */
    const model_t *model;
    bclient client;           /* AJ_ANALYZE: who asked */
    char *tables;             /* result: JSON text */
    uint64_t rows_read;       /* rows the analysis read back from the store */
    int rc;
    char err[TS_ERRLEN];
    double t0, tb, t1;        /* monotonic s: handed over, tables built, done */
    int held;                 /* the job waited for analysis_hold's file */
    struct ajob *next;
} ajob;

struct banalysis {
    pthread_t th;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    ajob *todo, *done;        /* FIFO lists */
    int stop;                 /* under mu */
    int pipefd[2];
    char path[CONF_STR_MAX];
    char hold[CONF_STR_MAX];  /* analysis_hold: "" = none */
    store_t *reader;          /* the thread's connection */
};

/* ---- the thread ------------------------------------------------------- */

/* The row source (report_rows_fn) reads the store chunk by chunk
 * (store_scan_results) and keeps the chunk that runs past the rows asked
 * for: the report asks for consecutive ranges in passes over the study,
 * so each stored chunk is read once a pass, and a range scan starts where
 * the last one stopped. */
typedef struct {
    banalysis *a;
    ajob *j;
    size_t nout;
    double *out;              /* the call's: rows first .. first+n-1 */
    int *status;
    uint64_t first, n;
    uint64_t upto;            /* rows first .. upto-1 of the call are written */
    uint64_t cfirst, cn;      /* the kept chunk: rows cfirst .. cfirst+cn-1 */
    double *cout;             /* cn x nout */
    int *cstatus;             /* cn */
    size_t ccap;              /* rows cout and cstatus hold */
    uint64_t read;            /* rows asked for so far */
    int rc;
    char why[512];            /* the store's reason a read failed */
} s_rows_ctx;

static int s_stopping(banalysis *a)
{
    pthread_mutex_lock(&a->mu);
    int s = a->stop;
    pthread_mutex_unlock(&a->mu);
    return s;
}

static int s_status_index(const s_rows_ctx *c, const char *status)
{
    int k = model_status_index(c->j->model, status);
    return k > 0 ? k : (int)c->j->model->nstatuses;
}

/* Rows lo .. hi-1 of a chunk (outputs out[*][nout_in], row 0 = row0,
 * failures fails[nfails], ascending) into the call's buffers. */
/* Rows c->upto .. to-1 of the call have no stored result: NaN outputs,
 * status -1. */
static void s_gap(s_rows_ctx *c, uint64_t to)
{
    for (uint64_t r = c->upto; r < to; r++) {
        size_t i = (size_t)(r - c->first);
        c->status[i] = -1;
        for (size_t q = 0; q < c->nout; q++)
            c->out[i * c->nout + q] = NAN;
    }
    if (to > c->upto)
        c->upto = to;
}

static void s_take(s_rows_ctx *c, uint64_t row0, const double *out, size_t nout_in,
                   const store_fail *fails, size_t nfails, uint64_t lo, uint64_t hi)
{
    size_t m = nout_in < c->nout ? nout_in : c->nout, k = 0, i0 = (size_t)(lo - c->first);
    s_gap(c, lo);
    if (nout_in == c->nout) /* the same layout: one copy */
        memcpy(c->out + i0 * c->nout, out + (size_t)(lo - row0) * nout_in,
               (size_t)(hi - lo) * nout_in * sizeof *out);
    else
        for (uint64_t r = lo; r < hi; r++) {
            double *o = c->out + (size_t)(r - c->first) * c->nout;
            memcpy(o, out + (size_t)(r - row0) * nout_in, m * sizeof *out);
            for (size_t q = m; q < c->nout; q++)
                o[q] = NAN;
        }
    for (size_t i = i0; i < i0 + (size_t)(hi - lo); i++)
        c->status[i] = 0;
    for (; k < nfails; k++) /* ascending */
        if (fails[k].row >= lo && fails[k].row < hi)
            c->status[fails[k].row - c->first] = s_status_index(c, fails[k].status);
    if (hi > c->upto)
        c->upto = hi;
}

static int s_chunk(void *ud, uint64_t first, size_t n, const double *out, size_t nout,
                   const store_fail *fails, size_t nfails)
{
    s_rows_ctx *c = ud;
    uint64_t end = c->first + c->n, lo = first > c->first ? first : c->first;
    uint64_t hi = first + n < end ? first + n : end;
    if (first >= end)
        return 1;
    if (lo < hi)
        s_take(c, first, out, nout, fails, nfails, lo, hi);
    if (first + n < end)
        return 0;
    /* the chunk reaches the end of the range: keep it for the next call */
    if (first + n > end) {
        size_t m = nout < c->nout ? nout : c->nout, k = 0;
        if (n > c->ccap) {
            double *o = realloc(c->cout, n * (c->nout ? c->nout : 1) * sizeof *o);
            if (o)
                c->cout = o;
            int *st = o ? realloc(c->cstatus, n * sizeof *st) : NULL;
            if (st)
                c->cstatus = st;
            if (!o || !st) {
                c->rc = TS_ENOMEM;
                return 1;
            }
            c->ccap = n;
        }
        if (nout == c->nout)
            memcpy(c->cout, out, n * nout * sizeof *out);
        else
            for (size_t i = 0; i < n; i++)
                for (size_t q = 0; q < c->nout; q++)
                    c->cout[i * c->nout + q] = q < m ? out[i * nout + q] : NAN;
        for (size_t i = 0; i < n; i++)
            c->cstatus[i] = 0;
        for (; k < nfails; k++)
            if (fails[k].row >= first && fails[k].row < first + n)
                c->cstatus[fails[k].row - first] = s_status_index(c, fails[k].status);
        c->cfirst = first;
        c->cn = n;
    }
    return 1;
}

/* report_rows_fn over the thread's connection. */
static int s_rows(void *ctx, uint64_t first, size_t n, double *out, int *status)
{
    s_rows_ctx *c = ctx;
    if (s_stopping(c->a))
        return TS_EIO;
    /* every row is written once: from the kept chunk or the store, and
     * the rows without a stored result as a gap (s_gap) */
    c->out = out;
    c->status = status;
    c->first = first;
    c->n = n;
    c->upto = first;
    c->read += n;
    uint64_t from = first, end = first + n;
    if (c->cn && first >= c->cfirst && first < c->cfirst + c->cn) { /* the kept chunk first */
        uint64_t hi = c->cfirst + c->cn < end ? c->cfirst + c->cn : end;
        size_t k = (size_t)(first - c->cfirst);
        memcpy(out, c->cout + k * c->nout, (size_t)(hi - first) * c->nout * sizeof *out);
        memcpy(status, c->cstatus + k, (size_t)(hi - first) * sizeof *status);
        from = c->upto = hi;
    }
    if (from >= end)
        return 0;
    c->cn = 0;
    c->rc = 0;
    long long got = store_scan_results(c->a->reader, c->j->study, from, s_chunk, c, c->why,
                                       sizeof c->why);
    if (got < 0)
        return (int)got;
    s_gap(c, end);
    return c->rc;
}

/* analysis_hold: wait until the file exists (looked for every 10 ms);
 * TS_EIO when the broker stops meanwhile. */
static int s_hold(banalysis *a, ajob *j)
{
    const struct timespec ts = {0, 10 * 1000000L};
    j->held = 1;
    while (access(a->hold, F_OK) != 0) {
        if (s_stopping(a))
            return ts_err(j->err, sizeof j->err, TS_EIO,
                          "the broker stopped while the tables waited for %s (analysis_hold)",
                          a->hold);
        nanosleep(&ts, NULL);
    }
    return TS_OK;
}

static void s_run(banalysis *a, ajob *j)
{
    if (!a->reader && !(a->reader = store_open_reader(a->path, j->err, sizeof j->err))) {
        j->rc = TS_EIO;
        return;
    }
    s_rows_ctx c;
    memset(&c, 0, sizeof c);
    c.a = a;
    c.j = j;
    c.nout = j->model->noutputs;
    cJSON *t = NULL;
    j->rc = report_build(plan_study(j->plan), j->acc, s_rows, &c, &t, j->err, sizeof j->err);
    if (j->rc != TS_OK && c.why[0]) /* which rows, which file, why: not just "failed" */
        ts_err(j->err, sizeof j->err, j->rc, "%s", c.why);
    j->rows_read = c.read;
    free(c.cout);
    free(c.cstatus);
    report_acc_destroy(&j->acc);
    if (j->rc == TS_OK) {
        j->tables = json_print_exact(t);
        if (!j->tables)
            j->rc = ts_err(j->err, sizeof j->err, TS_ENOMEM, "out of memory");
    }
    cJSON_Delete(t);
    j->tb = broker_now();
    if (j->rc == TS_OK && a->hold[0])
        j->rc = s_hold(a, j);
}

static void s_push(ajob **list, ajob *j)
{
    j->next = NULL;
    while (*list)
        list = &(*list)->next;
    *list = j;
}

static void *s_main(void *arg)
{
    banalysis *a = arg;
    /* batch work: 10 steps nicer than the loop (Linux nice is per thread),
     * so the loop is scheduled first when both want a core */
    id_t tid = (id_t)syscall(SYS_gettid);
    errno = 0;
    int nice0 = getpriority(PRIO_PROCESS, tid);
    if (errno == 0)
        setpriority(PRIO_PROCESS, tid, nice0 + 10 > 19 ? 19 : nice0 + 10);
    pthread_mutex_lock(&a->mu);
    for (;;) {
        while (!a->todo && !a->stop)
            pthread_cond_wait(&a->cv, &a->mu);
        if (a->stop)
            break;
        ajob *j = a->todo;
        a->todo = j->next;
        pthread_mutex_unlock(&a->mu);
        s_run(a, j);
        j->t1 = broker_now();
        pthread_mutex_lock(&a->mu);
        s_push(&a->done, j);
        pthread_mutex_unlock(&a->mu);
        ssize_t w;
        do
            w = write(a->pipefd[1], "", 1);
        while (w < 0 && errno == EINTR); /* a full pipe already wakes the loop */
        pthread_mutex_lock(&a->mu);
    }
    pthread_mutex_unlock(&a->mu);
    store_close(&a->reader);
    return NULL;
}

/* ---- the loop's side -------------------------------------------------- */

int banalysis_start(broker_t *b, char *err, size_t errlen)
{
    banalysis *a = calloc(1, sizeof *a);
    if (!a)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    a->pipefd[0] = a->pipefd[1] = -1;
    if (b->conf.db[0])
        snprintf(a->path, sizeof a->path, "%s", b->conf.db);
    else if (broker_conf_default_db(a->path, sizeof a->path, err, errlen)) {
        free(a);
        return TS_EIO;
    }
    snprintf(a->hold, sizeof a->hold, "%s", b->conf.analysis_hold);
    if (a->hold[0])
        slog(SLOG_WARN, "analysis_hold is set (for tests): every analysis waits for the file "
             "%s before its tables are stored", a->hold);
    if (pipe2(a->pipefd, O_NONBLOCK | O_CLOEXEC) != 0) {
        free(a);
        return ts_err(err, errlen, TS_EIO, "cannot make the analysis pipe: %s", strerror(errno));
    }
    pthread_mutex_init(&a->mu, NULL);
    pthread_cond_init(&a->cv, NULL);
    int rc = pthread_create(&a->th, NULL, s_main, a);
    if (rc != 0) {
        close(a->pipefd[0]);
        close(a->pipefd[1]);
        pthread_mutex_destroy(&a->mu);
        pthread_cond_destroy(&a->cv);
        free(a);
        return ts_err(err, errlen, TS_EIO, "cannot start the analysis thread: %s", strerror(rc));
    }
    b->an = a;
    return TS_OK;
}

int banalysis_fd(const broker_t *b)
{
    return b->an ? b->an->pipefd[0] : -1;
}

static void s_job_free(ajob *j)
{
    plan_destroy(&j->plan);
    report_acc_destroy(&j->acc);
    free(j->tables);
    free(j);
}

void banalysis_stop(broker_t *b)
{
    banalysis *a = b->an;
    if (!a)
        return;
    pthread_mutex_lock(&a->mu);
    a->stop = 1;
    pthread_cond_signal(&a->cv);
    pthread_mutex_unlock(&a->mu);
    pthread_join(a->th, NULL);
    for (ajob *l = a->todo; l;) {
        ajob *n = l->next;
        s_job_free(l);
        l = n;
    }
    for (ajob *l = a->done; l;) {
        ajob *n = l->next;
        s_job_free(l);
        l = n;
    }
    close(a->pipefd[0]);
    close(a->pipefd[1]);
    pthread_mutex_destroy(&a->mu);
    pthread_cond_destroy(&a->cv);
    free(a);
    b->an = NULL;
}

/* Hand s to the thread: its plan and accumulators go with the job. */
static int s_submit(broker_t *b, bstudy *s, int kind, const bclient *client)
{
    double t0 = broker_now();
    /* started here when a study finishes before the loop runs (a resumed
     * study whose rows were all stored) */
    if (!b->an && banalysis_start(b, NULL, 0))
        return TS_EIO;
    banalysis *a = b->an;
    if (!s->plan || !s->model)
        return TS_EINVAL;
    ajob *j = calloc(1, sizeof *j);
    if (!j)
        return TS_ENOMEM;
    /* the thread reads what is committed */
    if (store_pending(b->store))
        bstudy_commit(b);
    j->kind = kind;
    j->study = s->rec.id;
    j->rows_done = s->rec.rows_done;
    j->plan = s->plan;
    j->model = s->model;
    j->acc = kind == AJ_FINISH ? s->racc : NULL;
    if (client)
        j->client = *client;
    j->t0 = t0;
    s->plan = NULL;
    if (kind == AJ_FINISH)
        s->racc = NULL;
    s->analysing = 1;
    pthread_mutex_lock(&a->mu);
    s_push(&a->todo, j);
    pthread_cond_signal(&a->cv);
    pthread_mutex_unlock(&a->mu);
    return TS_OK;
}

int banalysis_finish(broker_t *b, bstudy *s)
{
    return s_submit(b, s, AJ_FINISH, NULL);
}

int banalysis_analyze(broker_t *b, bstudy *s, const bclient *client)
{
    return s_submit(b, s, AJ_ANALYZE, client);
}

static void s_answer(broker_t *b, ajob *j, bstudy *s)
{
    if (j->rc || !s) {
        char msg[TS_ERRLEN + 64];
        if (!s)
            snprintf(msg, sizeof msg, "study %" PRIu64 " was deleted while it was analysed",
                     j->study);
        else
            snprintf(msg, sizeof msg, "%s", j->err);
        broker_reply_error(b, &j->client, j->rc == TS_EINVAL ? "invalid" : "io", msg);
        return;
    }
    proto_msg r;
    proto_msg_init(&r, PROTO_STATE);
    memcpy(r.req, j->client.req, sizeof r.req);
    bstudy_info(b, s, &r.info);
    broker_reply(b, &j->client, &r);
    proto_msg_clear(&r);
}

/* What the log adds for a job held by analysis_hold ("" for the rest). */
static void s_held_note(const ajob *j, char *buf, size_t len)
{
    buf[0] = '\0';
    if (j->held)
        snprintf(buf, len, "; built in %.3f s, then held %.3f s by analysis_hold", j->tb - j->t0,
                 j->t1 - j->tb);
}

static void s_collected(broker_t *b, ajob *j)
{
    bstudy *s = bstudy_find(b, j->study);
    char err[TS_ERRLEN];
    if (s) {
        s->analysing = 0;
        if (!s->plan) { /* the plan comes back */
            s->plan = j->plan;
            j->plan = NULL;
        }
    }
    double took = j->t1 - j->t0;
    char held[96];
    s_held_note(j, held, sizeof held);
    if (j->kind == AJ_ANALYZE) {
        if (s && j->rc == TS_OK) {
            j->rc = store_analysis_put(b->store, s->rec.id, j->tables, err, sizeof err);
            if (j->rc)
                snprintf(j->err, sizeof j->err, "%s", err);
            else {
                bstudy_commit(b);
                slog(SLOG_INFO, "study %" PRIu64 " \"%s\" (%s) analysed from its %" PRIu64
                     " stored rows in %.3f s%s", s->rec.id, s->rec.name,
                     proto_state_name(s->rec.state), j->rows_done, took, held);
            }
        }
        s_answer(b, j, s);
        return;
    }
    if (!s || !bstudy_active(s))
        return; /* cancelled or deleted meanwhile: its tables are not wanted */
    if (j->rc) {
        bstudy_fail(b, s, "the analysis failed: %s", j->err);
        return;
    }
    slog(SLOG_INFO, "study %" PRIu64 " \"%s\": tables ready %.3f s after its last row "
         "(%" PRIu64 " rows read back%s)", s->rec.id, s->rec.name, took, j->rows_read, held);
    bstudy_done(b, s, j->tables);
}

void banalysis_collect(broker_t *b)
{
    banalysis *a = b->an;
    if (!a)
        return;
    char buf[64];
    while (read(a->pipefd[0], buf, sizeof buf) > 0)
        ;
    pthread_mutex_lock(&a->mu);
    ajob *l = a->done;
    a->done = NULL;
    pthread_mutex_unlock(&a->mu);
    while (l) {
        ajob *n = l->next;
        s_collected(b, l);
        s_job_free(l);
        l = n;
    }
}
