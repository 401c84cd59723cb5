/* bjob.c - the jobs of the worker side of the broker (bwork.c has the
 * peers): dispatch in adaptive batches as row ranges with the study's
 * spec digest (the spec itself once per worker, bwork_int.h), leases,
 * results accepted only from the lease holder for exactly the leased
 * rows, rejects, timeouts and re-queueing. */
#include "server/broker_int.h"
#include "server/bwork_int.h"

#include "base/err.h"
#include "model/registry.h"
#include "server/slog.h"

#include <errno.h>
#include <float.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zmq.h>

/* ---- jobs ----------------------------------------------------------- */

void bjob_unlink(broker_t *b, bjob *j)
{
    for (bjob **p = &b->jobs; *p; p = &(*p)->next)
        if (*p == j) {
            *p = j->next;
            break;
        }
    if (j->w && j->w->njobs)
        j->w->njobs--;
    if (j->w && j->alone)
        j->w->alone = 0;
    if (j->study->inflight >= j->n)
        j->study->inflight -= j->n;
    else
        j->study->inflight = 0;
}

void bjob_free(bjob *j)
{
    free(j->rows);
    free(j->attempts);
    free(j);
}

/* A job whose lease ended (worker lost, timeout): its rows that have no
 * outcome go back to the queue. Transition dispatched -> re-queued.
 * Isolation: a worker killed from outside loses whole jobs, so losing a
 * job of many rows says nothing about any one row. Such rows come back one
 * isolation level up and fly in smaller jobs (64, 16, 4, then 1 row:
 * broker_int.h ATTEMPT_*; a row of a lost one-row job goes to the last
 * level at once). Only a row lost while flying alone (bjob.alone: the
 * worker held no other job) is charged: a worker holds more than one job
 * at a time and flies them in turn, so when it dies holding two, either
 * could have been flying - or neither, as the result of the first may
 * have died with it, unsent - and the row waiting behind a crash says
 * nothing. Only a row lost alone max_attempts times is recorded as failed
 * ("lost"): a row that kills its worker every time is found in a few
 * rounds, a worker killed from outside costs no row its result. */
void bjob_requeue(broker_t *b, bjob *j, int charge, const char *why)
{
    bjob_unlink(b, j);
    if (j->w)
        bwork_remember(j->w->recent, &j->w->nrecent, j->id);
    int charged = j->n == 1 && j->alone && charge;
    size_t back = 0;
    for (size_t i = 0; i < j->n; i++) {
        uint32_t lv = ATTEMPT_LEVEL(j->attempts[i]), ch = ATTEMPT_CHARGED(j->attempts[i]);
        uint32_t a = ATTEMPT_MAKE(lv < 4 && j->n > 1 ? lv + 1 : 4, charged ? ch + 1 : ch);
        bstudy_requeue(b, j->study, j->rows[i], a);
        back++;
    }
    slog(SLOG_WARN, "job %" PRIu64 " (study %" PRIu64 ", %zu rows) re-queued%s: %s", j->id,
         j->study->rec.id, back,
         j->n > 1 || charged ? ""
         : charge ? " uncharged (not flown alone: it flies again as its worker's only job)"
                  : " uncharged", why);
    bstudy_check_done(b, j->study);
    bjob_free(j);
}

static int s_outputs_match(const bstudy *s, const proto_rows *r, char *err, size_t errlen)
{
    const model_t *md = s->model;
    if (!md || r->nout != md->noutputs)
        return ts_err(err, errlen, TS_EINVAL, "result has %zu outputs, model %s has %zu",
                      r->nout, md ? md->name : "?", md ? md->noutputs : 0);
    for (size_t j = 0; j < r->nout; j++)
        if (strcmp(r->out_names[j], md->outputs[j].name) != 0)
            return ts_err(err, errlen, TS_EINVAL,
                          "result output %zu is \"%s\", model %s's is \"%s\"", j,
                          r->out_names[j], md->name, md->outputs[j].name);
    for (size_t i = 0; i < r->n; i++)
        if (r->row[i] >= s->rec.rows_total)
            return ts_err(err, errlen, TS_EINVAL,
                          "result row %" PRIu64 " is beyond the study's %" PRIu64 " rows",
                          r->row[i], s->rec.rows_total);
    return TS_OK;
}

/* Refuse a result: the first refusal from a peer is logged with its
 * reason, later ones only counted; after max_refused_results the peer is
 * dropped (a worker removed, its jobs re-queued uncharged; a stranger
 * banned: its messages are ignored from then on). */
static void s_refuse(broker_t *b, bworker *w, const unsigned char *id, size_t idlen,
                     const char *why)
{
    bpeer *x = w ? NULL : bwork_stranger(b, id, idlen, 1);
    uint32_t *count = w ? &w->refused : x ? &x->refused : NULL;
    char ids[64];
    bwork_hex(id, idlen, ids, sizeof ids);
    uint32_t n = count ? ++*count : 1;
    if (n == 1)
        slog(SLOG_WARN, "refused a result from %s %s: %s (further refusals from this peer are "
             "counted; it is dropped after %d)", w ? "worker" : "peer", ids, why,
             b->conf.max_refused_results);
    if (n < (uint32_t)b->conf.max_refused_results)
        return;
    char msg[PROTO_MAX_REASON];
    snprintf(msg, sizeof msg, "dropped after %u refused results (last: %s)", n, why);
    slog(SLOG_WARN, "%s %s %s", w ? "worker" : "peer", ids, msg);
    if (w)
        bwork_remove_as(b, w, 0, 1, msg);
    else if (x)
        x->banned = 1;
    bwork_send_disconnect(b, id, idlen, msg);
}

/* Is every row of the result one of the job's? Both are increasing. */
static int s_rows_of_job(const bjob *j, const proto_rows *r, uint64_t *bad)
{
    size_t k = 0;
    for (size_t i = 0; i < r->n; i++) {
        while (k < j->n && j->rows[k] < r->row[i])
            k++;
        if (k >= j->n || j->rows[k] != r->row[i]) {
            *bad = r->row[i];
            return 0;
        }
    }
    return 1;
}

/* Record a leased result. A row the model says flew normally must have
 * outputs the model can produce (finite, within each output's declared
 * range: model_output_invalid): one without is recorded as failed
 * ("invalid_output", with the output, the value and the range), not as ok.
 * The outputs are in the model's order (s_outputs_match). */
static void s_record_checked(broker_t *b, bstudy *s, const proto_rows *r)
{
    /* the bounds each output's value must lie within, once per result:
     * -DBL_MAX..DBL_MAX (finite) or the declared range (model_output_invalid
     * says why for the rows that fail; s_outputs_match checked nout) */
    double lo[PROTO_MAX_COLS], hi[PROTO_MAX_COLS];
    const double *rg = s->model->out_range;
    for (size_t j = 0; j < r->nout; j++) {
        lo[j] = -DBL_MAX;
        hi[j] = DBL_MAX;
        if (rg && rg[2 * j] < rg[2 * j + 1]) {
            lo[j] = fmax(rg[2 * j], -DBL_MAX);
            hi[j] = fmin(rg[2 * j + 1], DBL_MAX);
        }
    }
    size_t nbad = 0;
    for (size_t i = 0; i < r->n; i++) {
        if (r->status && r->status[i])
            continue;
        const double *o = r->out + i * r->nout;
        int ok = 1;
        for (size_t j = 0; j < r->nout; j++)
            ok &= o[j] >= lo[j] && o[j] <= hi[j]; /* false for NaN */
        nbad += !ok;
    }
    if (nbad == 0) {
        bstudy_record_block(b, s, r->row, r->n, r->status, r->reason, r->out, r->nout);
        return;
    }
    char **st = calloc(r->n, sizeof *st), **why = calloc(r->n, sizeof *why);
    char (*txt)[224] = calloc(nbad, sizeof *txt);
    if (!st || !why || !txt) {
        free(st), free(why), free(txt);
        bstudy_fail(b, s, "out of memory recording a result");
        return;
    }
    static char invalid[] = MODEL_INVALID_OUTPUT;
    size_t t = 0;
    for (size_t i = 0; i < r->n; i++) {
        st[i] = r->status ? r->status[i] : NULL;
        why[i] = r->reason ? r->reason[i] : NULL;
        if (st[i])
            continue;
        for (size_t j = 0; j < r->nout; j++)
            if (model_output_invalid(s->model, j, r->out[i * r->nout + j], txt[t],
                                     sizeof txt[t])) {
                st[i] = invalid;
                why[i] = txt[t++];
                break;
            }
    }
    slog(SLOG_WARN, "study %" PRIu64 ": %zu rows of a result had outputs the model cannot "
         "produce; recorded as failed (invalid_output)", s->rec.id, nbad);
    bstudy_record_block(b, s, r->row, r->n, st, why, r->out, r->nout);
    free(st), free(why), free(txt);
}

/* The job a result or reject names, if it is leased to this very worker
 * under that study; otherwise NULL, and the message is refused (s_refuse)
 * or, for a job whose lease ended, ignored. what: "result" or "reject". */
static bjob *s_leased(broker_t *b, bworker *w, const unsigned char *id, size_t idlen,
                      const proto_msg *m, const char *what)
{
    char why[256];
    if (!w) {
        bpeer *x = bwork_stranger(b, id, idlen, 0);
        if (x && bwork_recalls(x->recent, x->nrecent, m->job)) {
            slog(SLOG_DEBUG, "late %s for job %" PRIu64 " from a removed worker ignored", what,
                 m->job);
            return NULL;
        }
        snprintf(why, sizeof why, "%s for job %" PRIu64 " (study %" PRIu64 "): the peer never "
                 "said ready, no job is leased to it", what, m->job, m->study);
        s_refuse(b, w, id, idlen, why);
        return NULL;
    }
    bjob *j = NULL;
    for (bjob *x = b->jobs; x; x = x->next)
        if (x->id == m->job) {
            j = x;
            break;
        }
    if (!j || j->w != w) {
        if (!j && bwork_recalls(w->recent, w->nrecent, m->job)) {
            slog(SLOG_DEBUG, "late or repeated %s for job %" PRIu64 " (its lease ended) "
                 "ignored", what, m->job);
            return NULL;
        }
        snprintf(why, sizeof why, "%s: job %" PRIu64 " is %s", what, m->job,
                 j ? "leased to another worker" : "not leased to it");
        s_refuse(b, w, id, idlen, why);
        return NULL;
    }
    if (m->study != j->study->rec.id) {
        snprintf(why, sizeof why, "%s names study %" PRIu64 " but job %" PRIu64
                 " is study %" PRIu64 "'s", what, m->study, m->job, j->study->rec.id);
        s_refuse(b, w, id, idlen, why);
        return NULL;
    }
    return j;
}

/* Results arrive: transition dispatched -> done (or, for rows the result
 * left out, -> re-queued). A result counts only if it names a job leased
 * to this very worker, with that job's study and only that job's rows;
 * anything else is refused (s_refuse); a late result for a job whose lease
 * ended is ignored. Returns -1 if the result does not fit its study's
 * model (the caller drops the worker). */
int bjob_on_result(broker_t *b, bworker *w, const unsigned char *id, size_t idlen,
                   const proto_msg *m, char *err, size_t errlen)
{
    char why[256];
    bjob *j = s_leased(b, w, id, idlen, m, "result");
    if (!j)
        return 0;
    bstudy *s = j->study;
    uint64_t bad = 0;
    if (!s_rows_of_job(j, &m->rows, &bad)) {
        snprintf(why, sizeof why, "result for job %" PRIu64 " has row %" PRIu64
                 ", which is not one of that job's", m->job, bad);
        s_refuse(b, w, id, idlen, why);
        return 0;
    }
    if (bstudy_active(s) && s->bits) {
        if (s_outputs_match(s, &m->rows, err, errlen))
            return -1;
        s_record_checked(b, s, &m->rows);
    }
    double now = broker_now();
    double since = j->sent > w->busy_until ? j->sent : w->busy_until;
    if (now > since && m->rows.n > 0) {
        double rate = (double)m->rows.n / (now - since);
        w->rate = w->rate > 0 ? 0.5 * w->rate + 0.5 * rate : rate;
    }
    w->busy_until = now;
    w->answered++;
    w->timeouts = 0;
    if (w->quarantine_until > 0) {
        char ids[64];
        bwork_idstr(w, ids, sizeof ids);
        slog(SLOG_INFO, "worker %s answers again: quarantine lifted", ids);
        w->quarantine_until = 0;
    }
    bwork_remember(w->recent, &w->nrecent, j->id); /* a repeat of this result is no offence */
    bjob_unlink(b, j);
    /* rows the worker did not return go back */
    size_t k = 0;
    for (size_t i = 0; i < j->n; i++) {
        while (k < m->rows.n && m->rows.row[k] < j->rows[i])
            k++;
        if (k >= m->rows.n || m->rows.row[k] != j->rows[i])
            bstudy_requeue(b, s, j->rows[i], j->attempts[i]);
    }
    bjob_free(j);
    bstudy_check_done(b, s);
    return 0;
}

/* Forget that w keeps spec digest d (it said it does not). */
static void s_spec_forget(bworker *w, const char *d)
{
    for (size_t i = 0; i < PROTO_SPEC_CACHE; i++)
        if (strcmp(w->spec[i], d) == 0)
            w->spec[i][0] = '\0';
}

static int s_excludes(const bworker *w, uint64_t study)
{
    for (size_t i = 0; i < w->nexcluded && i < BWORKER_EXCLUDED; i++)
        if (w->excluded[i] == study)
            return 1;
    return 0;
}

/* A worker cannot fly a job it holds: its rows go back to the queue with
 * their attempts as they were (the rows are not to blame). A worker that
 * no longer keeps the spec ("unknown_spec" for a job sent without it) gets
 * it again with its next job of that study; any other reason (a spec it
 * cannot parse, rows it cannot generate) excludes it from the study, which
 * other workers fly. */
void bjob_on_reject(broker_t *b, bworker *w, const unsigned char *id, size_t idlen,
                    const proto_msg *m)
{
    bjob *j = s_leased(b, w, id, idlen, m, "reject");
    if (!j)
        return;
    bstudy *s = j->study;
    char ids[64];
    bwork_idstr(w, ids, sizeof ids);
    int resend = strcmp(m->code, "unknown_spec") == 0 && !j->with_spec;
    if (resend) {
        s_spec_forget(w, s->spec_digest);
        slog(SLOG_INFO, "worker %s no longer keeps the spec of study %" PRIu64
             "; it comes with the next job", ids, s->rec.id);
    } else {
        if (!s_excludes(w, s->rec.id))
            w->excluded[w->nexcluded++ % BWORKER_EXCLUDED] = s->rec.id;
        slog(SLOG_WARN, "worker %s cannot fly study %" PRIu64 " (%s: %s); its jobs go to "
             "other workers", ids, s->rec.id, m->code, m->message[0] ? m->message : "no reason given");
    }
    bwork_remember(w->recent, &w->nrecent, j->id);
    bjob_unlink(b, j);
    for (size_t i = 0; i < j->n; i++)
        bstudy_requeue(b, s, j->rows[i], j->attempts[i]);
    bjob_free(j);
    bstudy_check_done(b, s);
}

/* ---- dispatch ------------------------------------------------------- */

int bjob_flies(const bworker *w, const model_t *m)
{
    for (size_t i = 0; i < w->nmodels; i++)
        if (w->models[i] == m)
            return 1;
    return 0;
}

/* A worker gets the jobs of a study only if it announced the study's model
 * with the broker's digest (and the broker's row generator), and has not
 * rejected the study. */
static int s_serves(const bworker *w, const bstudy *s)
{
    return bjob_flies(w, s->model) && !s_excludes(w, s->rec.id);
}

static size_t s_batch(broker_t *b, const bworker *w)
{
    size_t n = b->conf.first_rows_per_job;
    if (w->rate > 0) {
        double x = w->rate * b->conf.job_ms / 1000.0;
        n = x < 1 ? 1 : x > 1e9 ? (size_t)1e9 : (size_t)x;
    }
    if (n < b->conf.min_rows_per_job)
        n = b->conf.min_rows_per_job;
    if (n > b->conf.max_rows_per_job)
        n = b->conf.max_rows_per_job;
    if (w->max_rows && n > w->max_rows)
        n = w->max_rows;
    return n;
}

/* Next study with work for w, round robin (studies served fairly). */
static bstudy *s_pick(broker_t *b, const bworker *w)
{
    bstudy *start = b->rr && b->rr->next ? b->rr->next : b->studies;
    bstudy *s = start;
    if (!s)
        return NULL;
    do {
        if (bstudy_has_work(s) && s->plan && s->model && s_serves(w, s)) {
            /* a row that flies alone goes only to a worker with no job:
             * a busy one gets nothing, so it drains and takes it at its
             * turn (skipping to other studies could starve it) */
            if (w->njobs > 0 && bstudy_next_alone(s))
                return NULL;
            b->rr = s;
            return s;
        }
        s = s->next ? s->next : b->studies;
    } while (s != start);
    return NULL;
}

/* Does w keep spec d? Counts as a use (as the worker's cache does). */
static int s_spec_kept(bworker *w, const char *d)
{
    size_t lru = 0;
    for (size_t i = 0; i < PROTO_SPEC_CACHE; i++) {
        if (w->spec[i][0] && strcmp(w->spec[i], d) == 0) {
            w->spec_used[i] = ++w->spec_clock;
            return 1;
        }
        if (w->spec_used[i] < w->spec_used[lru])
            lru = i;
    }
    /* it will keep it from this job on, in the slot it drops (the least
     * recently used, or an empty one) */
    for (size_t i = 0; i < PROTO_SPEC_CACHE; i++)
        if (!w->spec[i][0]) {
            lru = i;
            break;
        }
    snprintf(w->spec[lru], sizeof w->spec[lru], "%s", d);
    w->spec_used[lru] = ++w->spec_clock;
    return 0;
}

/* Hand one job to w; transition pending -> dispatched. 1 sent, 0 nothing
 * to send, -1 the worker is gone. */
static int s_dispatch_one(broker_t *b, bworker *w)
{
    bstudy *s = s_pick(b, w);
    if (!s)
        return 0;
    size_t max = s_batch(b, w);
    uint64_t rem = s->rec.rows_total - s->rec.rows_done;
    if (rem > 0 && rem < max)
        max = (size_t)rem;
    bjob *j = calloc(1, sizeof *j);
    if (!j)
        return 0;
    j->rows = malloc(max * sizeof *j->rows);
    j->attempts = malloc(max * sizeof *j->attempts);
    if (!j->rows || !j->attempts) {
        bjob_free(j);
        return 0;
    }
    j->n = bstudy_take(s, max, j->rows, j->attempts);
    j->study = s;
    if (j->n == 0) {
        bjob_free(j);
        return 0;
    }
    j->alone = j->n == 1 && w->njobs == 0 && ATTEMPT_LEVEL(j->attempts[0]) >= 4;
    proto_msg m;
    proto_msg_init(&m, PROTO_JOB);
    char err[TS_ERRLEN];
    int rc = 0;
    m.rows.n = j->n;
    m.rows.row = j->rows; /* borrowed: taken back before proto_msg_clear */
    j->id = ++b->next_job;
    m.job = j->id;
    m.study = s->rec.id;
    if (!s->spec_digest[0])
        proto_spec_digest(s->rec.spec, strlen(s->rec.spec), s->spec_digest);
    snprintf(m.digest, sizeof m.digest, "%s", s->spec_digest);
    j->with_spec = !s_spec_kept(w, s->spec_digest);
    if (j->with_spec)
        m.spec_text = s->rec.spec; /* borrowed too */
    char *buf = NULL;
    size_t len = 0;
    if ((rc = proto_encode(&m, &buf, &len, err, sizeof err)))
        bstudy_fail(b, s, "encoding a job failed: %s", err);
    m.rows.row = NULL;
    m.rows.n = 0;
    m.spec_text = NULL;
    proto_msg_clear(&m);
    if (rc) {
        s->inflight = s->inflight >= j->n ? s->inflight - j->n : 0;
        bjob_free(j);
        return 0;
    }
    j->w = w;
    j->sent = broker_now();
    j->deadline = j->sent + b->conf.job_timeout_ms / 1000.0;
    j->next = b->jobs;
    b->jobs = j;
    w->njobs++;
    w->alone = j->alone;
    if (s->rec.state == PROTO_QUEUED) {
        /* transition queued -> running */
        s->rec.state = PROTO_RUNNING;
        if (s->rec.started <= 0)
            s->rec.started = broker_wall();
        s->run_t0 = broker_now();
        s->run_done0 = s->rec.rows_done;
        s->dirty = 1;
        slog(SLOG_INFO, "study %" PRIu64 " \"%s\" running", s->rec.id, s->rec.name);
    }
    if (bwork_send(b->workers, w->id, w->idlen, 0, buf, len, 1) < 0) {
        int e = errno;
        /* it never left: no evidence against its row */
        j->alone = w->alone = 0;
        bwork_remove(b, w, e == EHOSTUNREACH ? "gone (job could not be sent)"
                                                : "not accepting jobs (send failed)");
        return -1;
    }
    w->last_sent = j->sent;
    slog(SLOG_DEBUG, "job %" PRIu64 ": study %" PRIu64 ", %zu rows from %" PRIu64 " (%zu bytes)",
         j->id, s->rec.id, j->n, j->rows[0], len);
    return 1;
}

void bwork_dispatch(broker_t *b)
{
    int progress = 1;
    double now = broker_now();
    /* while every worker is quarantined, the quarantine is waived: work
     * must not stop, and what they lose is not charged to the rows */
    int waive = b->workers_list != NULL;
    for (bworker *w = b->workers_list; w && waive; w = w->next)
        waive = w->quarantine_until > now;
    while (progress) {
        progress = 0;
        for (bworker *w = b->workers_list, *n; w; w = n) {
            n = w->next;
            /* a worker whose last job timed out with no result accepted
             * since gets nothing more while it still holds a job: that
             * job's answer (or its timeout, then the quarantine) decides */
            if (w->njobs >= w->capacity || w->alone || (!waive && w->quarantine_until > now) ||
                (!waive && w->timeouts > 0 && w->njobs > 0))
                continue;
            int r = s_dispatch_one(b, w);
            if (r > 0)
                progress = 1;
        }
    }
}

/* ---- time ----------------------------------------------------------- */

/* A job ran out of time. Whose fault? A worker that has never had a
 * result accepted, or whose previous job timed out too, is the suspect:
 * its rows go back uncharged, and after quarantine_after timeouts in a row
 * it gets no jobs for quarantine_ms. Only a row that times out alone on a
 * worker that otherwise answers is charged an attempt. */
static void s_job_timeout(broker_t *b, bjob *j, double now)
{
    bworker *w = j->w;
    char why[160];
    int charge = 1;
    if (w) {
        w->timeouts++;
        charge = w->answered > 0 && w->timeouts == 1;
    }
    snprintf(why, sizeof why, "no result within job_timeout_ms = %d%s",
             b->conf.job_timeout_ms,
             charge ? "" : " (the worker is suspect: it answers no jobs)");
    bjob_requeue(b, j, charge, why);
    if (w && w->timeouts >= (uint32_t)b->conf.quarantine_after &&
        w->quarantine_until <= now) {
        char ids[64];
        bwork_idstr(w, ids, sizeof ids);
        w->quarantine_until = now + b->conf.quarantine_ms / 1000.0;
        slog(SLOG_WARN, "worker %s quarantined for %.1f s: %u jobs in a row timed out "
             "(job_timeout_ms = %d) with no result accepted since%s", ids,
             b->conf.quarantine_ms / 1000.0, w->timeouts, b->conf.job_timeout_ms,
             w->answered ? "" : " (it has never answered)");
    }
}

void bjob_tick(broker_t *b, double now)
{
    for (bjob *j = b->jobs, *n; j; j = n) {
        n = j->next;
        if (now > j->deadline)
            s_job_timeout(b, j, now);
    }
    /* jobs of studies no longer active (cancelled, failed) are forgotten;
     * their leases ended, so the results still on their way are late, not
     * refused (an honest worker would be dropped for them) */
    for (bjob *j = b->jobs, *n; j; j = n) {
        n = j->next;
        if (!bstudy_active(j->study)) {
            if (j->w)
                bwork_remember(j->w->recent, &j->w->nrecent, j->id);
            bjob_unlink(b, j);
            bjob_free(j);
        }
    }
}

