/* bwork.c - the worker side of the broker: workers (ready, heartbeats,
 * loss), jobs (dispatch in adaptive batches, leases, results) in the
 * spirit of the ZeroMQ guide's Paranoid Pirate. See broker.c for the
 * states. */
#include "server/broker_int.h"

#include "base/err.h"
#include "model/registry.h"
#include "server/slog.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zmq.h>

static void s_free_buf(void *data, void *hint)
{
    (void)hint;
    free(data);
}

/* Send [id][(empty)][body]; the body buffer is handed to ZeroMQ (no copy)
 * when own is set, else copied. */
static int s_send(void *sock, const unsigned char *id, size_t idlen, int empty, char *body,
                  size_t len, int own)
{
    if (zmq_send(sock, id, idlen, ZMQ_SNDMORE | ZMQ_DONTWAIT) < 0) {
        if (own)
            free(body);
        return -1;
    }
    if (empty && zmq_send(sock, "", 0, ZMQ_SNDMORE | ZMQ_DONTWAIT) < 0) {
        if (own)
            free(body);
        return -1;
    }
    int rc;
    if (own) {
        zmq_msg_t m;
        if (zmq_msg_init_data(&m, body, len, s_free_buf, NULL) != 0) {
            free(body);
            return -1;
        }
        rc = zmq_msg_send(&m, sock, ZMQ_DONTWAIT);
        if (rc < 0)
            zmq_msg_close(&m);
    } else
        rc = zmq_send(sock, body, len, ZMQ_DONTWAIT);
    return rc < 0 ? -1 : 0;
}

int broker_send(void *sock, const unsigned char *id, size_t idlen, int empty,
                const char *body, size_t len)
{
    return s_send(sock, id, idlen, empty, (char *)body, len, 0);
}

static void s_hex(const unsigned char *id, size_t idlen, char *buf, size_t len)
{
    size_t k = 0;
    for (size_t i = 0; i < idlen && k + 3 < len; i++)
        k += (size_t)snprintf(buf + k, len - k, "%02x", id[i]);
    buf[k] = '\0';
}

static void s_idstr(const bworker *w, char *buf, size_t len)
{
    s_hex(w->id, w->idlen, buf, len);
}

static void s_remember(uint64_t *ring, size_t *n, uint64_t job)
{
    ring[*n % BPEER_RECENT] = job;
    (*n)++;
}

static int s_recalls(const uint64_t *ring, size_t n, uint64_t job)
{
    size_t k = n < BPEER_RECENT ? n : BPEER_RECENT;
    for (size_t i = 0; i < k; i++)
        if (ring[i] == job)
            return 1;
    return 0;
}

/* ---- strangers: peers that are not (or no longer) workers ----------- */

static bpeer *s_stranger(broker_t *b, const unsigned char *id, size_t idlen, int create)
{
    bpeer **oldest = NULL;
    for (bpeer **p = &b->strangers; *p; p = &(*p)->next) {
        if ((*p)->idlen == idlen && memcmp((*p)->id, id, idlen) == 0)
            return *p;
        if (!oldest || (*p)->last < (*oldest)->last)
            oldest = p;
    }
    if (!create)
        return NULL;
    bpeer *x;
    if (b->nstrangers >= BPEER_MAX && oldest) {
        x = *oldest; /* forget the one heard from longest ago */
        *oldest = x->next;
        b->nstrangers--;
        memset(x, 0, sizeof *x);
    } else if (!(x = calloc(1, sizeof *x)))
        return NULL;
    memcpy(x->id, id, idlen);
    x->idlen = idlen;
    x->last = broker_now();
    x->next = b->strangers;
    b->strangers = x;
    b->nstrangers++;
    return x;
}

static void s_stranger_forget(broker_t *b, const unsigned char *id, size_t idlen)
{
    for (bpeer **p = &b->strangers; *p; p = &(*p)->next)
        if ((*p)->idlen == idlen && memcmp((*p)->id, id, idlen) == 0) {
            bpeer *x = *p;
            *p = x->next;
            b->nstrangers--;
            free(x);
            return;
        }
}

static bworker *s_find(broker_t *b, const unsigned char *id, size_t idlen)
{
    for (bworker *w = b->workers_list; w; w = w->next)
        if (w->idlen == idlen && memcmp(w->id, id, idlen) == 0)
            return w;
    return NULL;
}

/* Encode and send a control message to one worker. */
static int s_send_msg(broker_t *b, const unsigned char *id, size_t idlen, proto_msg *m)
{
    char *buf;
    size_t len;
    char err[TS_ERRLEN];
    if (proto_encode(m, &buf, &len, err, sizeof err)) {
        slog(SLOG_ERROR, "encoding a %s: %s", proto_type_name(m->type), err);
        return -1;
    }
    return s_send(b->workers, id, idlen, 0, buf, len, 1);
}

static void s_send_disconnect(broker_t *b, const unsigned char *id, size_t idlen,
                              const char *why)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_DISCONNECT);
    snprintf(m.message, sizeof m.message, "%s", why);
    s_send_msg(b, id, idlen, &m);
}

/* ---- jobs ----------------------------------------------------------- */

static void s_job_unlink(broker_t *b, bjob *j)
{
    for (bjob **p = &b->jobs; *p; p = &(*p)->next)
        if (*p == j) {
            *p = j->next;
            break;
        }
    if (j->w && j->w->njobs)
        j->w->njobs--;
    if (j->study->inflight >= j->n)
        j->study->inflight -= j->n;
    else
        j->study->inflight = 0;
}

static void s_job_free(bjob *j)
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
 * broker_int.h ATTEMPT_*); only a row lost while flying alone is charged,
 * and only a row lost alone max_attempts times is recorded as failed
 * ("lost"): a row that kills its worker every time is found in a few
 * rounds, a worker killed from outside costs no row its result. */
static void s_job_requeue(broker_t *b, bjob *j, int charge, const char *why)
{
    s_job_unlink(b, j);
    if (j->w)
        s_remember(j->w->recent, &j->w->nrecent, j->id);
    size_t back = 0;
    for (size_t i = 0; i < j->n; i++) {
        uint32_t lv = ATTEMPT_LEVEL(j->attempts[i]), ch = ATTEMPT_CHARGED(j->attempts[i]);
        uint32_t a = ATTEMPT_MAKE(lv < 4 ? lv + 1 : 4, j->n == 1 && charge ? ch + 1 : ch);
        bstudy_requeue(b, j->study, j->rows[i], a);
        back++;
    }
    slog(SLOG_WARN, "job %" PRIu64 " (study %" PRIu64 ", %zu rows) re-queued%s: %s", j->id,
         j->study->rec.id, back, j->n == 1 && !charge ? " uncharged" : "", why);
    bstudy_check_done(b, j->study);
    s_job_free(j);
}

/* ---- workers -------------------------------------------------------- */

/* Remove a worker, its jobs re-queued; charge: a row it held alone is
 * charged an attempt (the worker died on it: the evidence may point at the
 * row), else not (the worker was dropped or revoked). Its identity is kept
 * as a stranger, so its late results are recognised and its refusals
 * still count. */
static void s_worker_remove_as(broker_t *b, bworker *w, int charge, int ban, const char *why)
{
    char ids[64];
    s_idstr(w, ids, sizeof ids);
    for (bjob *j = b->jobs, *n; j; j = n) {
        n = j->next;
        if (j->w == w)
            s_job_requeue(b, j, charge, why);
    }
    for (bworker **p = &b->workers_list; *p; p = &(*p)->next)
        if (*p == w) {
            *p = w->next;
            break;
        }
    b->nworkers--;
    bpeer *x = s_stranger(b, w->id, w->idlen, 1);
    if (x) {
        memcpy(x->recent, w->recent, sizeof x->recent);
        x->nrecent = w->nrecent;
        x->refused = w->refused;
        x->banned = ban;
        x->last = broker_now();
    }
    slog(SLOG_INFO, "worker %s removed: %s (%zu workers left)", ids, why, b->nworkers);
    free(w);
}

static void s_worker_remove(broker_t *b, bworker *w, const char *why)
{
    s_worker_remove_as(b, w, 1, 0, why);
}

static void s_on_ready(broker_t *b, bworker *w, const unsigned char *id, size_t idlen,
                       const proto_msg *m)
{
    if (w)
        s_worker_remove(b, w, "announced itself again (it restarted)");
    w = calloc(1, sizeof *w);
    if (!w)
        return;
    memcpy(w->id, id, idlen);
    w->idlen = idlen;
    w->capacity = m->capacity;
    w->max_rows = m->max_rows;
    bpeer *x = s_stranger(b, id, idlen, 0);
    if (x) {
        /* a peer that was a worker before: what it held against it stays */
        memcpy(w->recent, x->recent, sizeof w->recent);
        w->nrecent = x->nrecent;
        w->refused = x->refused;
        s_stranger_forget(b, id, idlen);
    }
    char ids[64], names[512] = "";
    s_idstr(w, ids, sizeof ids);
    /* a model counts only with the broker's own digest: two versions of a
     * model never fly rows of one study */
    for (size_t i = 0; i < m->nmodels; i++) {
        const proto_model *pm = &m->models[i];
        const model_t *md = model_find(pm->name);
        if (!md) {
            slog(SLOG_DEBUG, "worker %s offers model '%s', which this broker does not have", ids,
                 pm->name);
            continue;
        }
        if (strcmp(model_digest(md), pm->digest) != 0) {
            slog(SLOG_WARN,
                 "worker %s refused for model '%s': its digest %.12s... differs from this "
                 "broker's %.12s... (another version of the model; give both the same "
                 "manifest and files)",
                 ids, pm->name, pm->digest, model_digest(md));
            if (w->nother < PROTO_MAX_MODELS) {
                snprintf(w->other[w->nother], sizeof w->other[0], "%s", pm->name);
                snprintf(w->other_digest[w->nother++], sizeof w->other_digest[0], "%s",
                         pm->digest);
            }
            continue;
        }
        if (w->nmodels < PROTO_MAX_MODELS) {
            size_t l = strlen(names);
            snprintf(names + l, sizeof names - l, "%s%s", w->nmodels ? ", " : "", md->name);
            w->models[w->nmodels++] = md;
        }
    }
    w->last_seen = broker_now();
    w->next = b->workers_list;
    b->workers_list = w;
    b->nworkers++;
    slog(SLOG_INFO, "worker %s ready: capacity %u, %s%s (%zu workers)", ids, w->capacity,
         w->nmodels ? "models " : "no model this broker has", names, b->nworkers);
    proto_msg hb;
    proto_msg_init(&hb, PROTO_HEARTBEAT);
    hb.interval_ms = (uint32_t)b->conf.heartbeat_ms;
    hb.liveness = (uint32_t)b->conf.liveness;
    if (s_send_msg(b, id, idlen, &hb) == 0)
        w->last_sent = broker_now();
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
    bpeer *x = w ? NULL : s_stranger(b, id, idlen, 1);
    uint32_t *count = w ? &w->refused : x ? &x->refused : NULL;
    char ids[64];
    s_hex(id, idlen, ids, sizeof ids);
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
        s_worker_remove_as(b, w, 0, 1, msg);
    else if (x)
        x->banned = 1;
    s_send_disconnect(b, id, idlen, msg);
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
    size_t nbad = 0;
    for (size_t i = 0; i < r->n; i++) {
        if (r->status && r->status[i])
            continue;
        for (size_t j = 0; j < r->nout; j++)
            if (model_output_invalid(s->model, j, r->out[i * r->nout + j], NULL, 0)) {
                nbad++;
                break;
            }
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
    static char invalid[] = "invalid_output";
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

/* Results arrive: transition dispatched -> done (or, for rows the result
 * left out, -> re-queued). A result counts only if it names a job leased
 * to this very worker, with that job's study and only that job's rows;
 * anything else is refused (s_refuse); a late result for a job whose lease
 * ended is ignored. Returns -1 if the result does not fit its study's
 * model (the caller drops the worker). */
static int s_on_result(broker_t *b, bworker *w, const unsigned char *id, size_t idlen,
                       const proto_msg *m, char *err, size_t errlen)
{
    char why[256];
    if (!w) {
        bpeer *x = s_stranger(b, id, idlen, 0);
        if (x && s_recalls(x->recent, x->nrecent, m->job)) {
            slog(SLOG_DEBUG, "late result for job %" PRIu64 " from a removed worker ignored",
                 m->job);
            return 0;
        }
        snprintf(why, sizeof why, "job %" PRIu64 " (study %" PRIu64 "): the peer never said "
                 "ready, no job is leased to it", m->job, m->study);
        s_refuse(b, w, id, idlen, why);
        return 0;
    }
    bjob *j = NULL;
    for (bjob *x = b->jobs; x; x = x->next)
        if (x->id == m->job) {
            j = x;
            break;
        }
    if (!j || j->w != w) {
        if (!j && s_recalls(w->recent, w->nrecent, m->job)) {
            slog(SLOG_DEBUG, "late or repeated result for job %" PRIu64 " (its lease ended) "
                 "ignored", m->job);
            return 0;
        }
        snprintf(why, sizeof why, "job %" PRIu64 " is %s", m->job,
                 j ? "leased to another worker" : "not leased to it");
        s_refuse(b, w, id, idlen, why);
        return 0;
    }
    bstudy *s = j->study;
    uint64_t bad = 0;
    if (m->study != s->rec.id) {
        snprintf(why, sizeof why, "result names study %" PRIu64 " but job %" PRIu64
                 " is study %" PRIu64 "'s", m->study, m->job, s->rec.id);
        s_refuse(b, w, id, idlen, why);
        return 0;
    }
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
        s_idstr(w, ids, sizeof ids);
        slog(SLOG_INFO, "worker %s answers again: quarantine lifted", ids);
        w->quarantine_until = 0;
    }
    s_remember(w->recent, &w->nrecent, j->id); /* a repeat of this result is no offence */
    s_job_unlink(b, j);
    /* rows the worker did not return go back */
    size_t k = 0;
    for (size_t i = 0; i < j->n; i++) {
        while (k < m->rows.n && m->rows.row[k] < j->rows[i])
            k++;
        if (k >= m->rows.n || m->rows.row[k] != j->rows[i])
            bstudy_requeue(b, s, j->rows[i], j->attempts[i]);
    }
    s_job_free(j);
    bstudy_check_done(b, s);
    return 0;
}

void bwork_on_message(broker_t *b, const unsigned char *id, size_t idlen, const void *body,
                      size_t len, const char *key, const bauth_conn *conn)
{
    proto_msg m;
    char err[TS_ERRLEN];
    bworker *w = s_find(b, id, idlen);
    if (!w) {
        bpeer *x = s_stranger(b, id, idlen, 0);
        if (x) {
            x->last = broker_now();
            if (x->banned)
                return; /* dropped: not even decoded */
        }
    }
    int rc = proto_decode(body, len, PROTO_FROM_WORKER, &b->lim, &m, err, sizeof err);
    if (rc) {
        char ids[64] = "?";
        if (w)
            s_idstr(w, ids, sizeof ids);
        slog(SLOG_WARN, "malformed message from worker %s (%zu bytes): %s", ids, len, err);
        if (w)
            s_worker_remove_as(b, w, 0, 0, "sent a malformed message");
        s_send_disconnect(b, id, idlen, err);
        proto_msg_clear(&m);
        return;
    }
    if (w)
        w->last_seen = broker_now();
    switch (m.type) {
    case PROTO_READY:
        s_on_ready(b, w, id, idlen, &m);
        if ((w = s_find(b, id, idlen))) {
            snprintf(w->key, sizeof w->key, "%s", key ? key : "");
            w->conn = *conn;
        }
        break;
    case PROTO_HEARTBEAT:
        if (!w)
            s_send_disconnect(b, id, idlen, "unknown worker: send ready first");
        break;
    case PROTO_RESULT:
        if (s_on_result(b, w, id, idlen, &m, err, sizeof err)) {
            slog(SLOG_WARN, "bad result from a worker: %s", err);
            if (w)
                s_worker_remove_as(b, w, 0, 0, "sent a bad result");
            s_send_disconnect(b, id, idlen, err);
        } else if (!w) {
            bpeer *x = s_stranger(b, id, idlen, 0);
            if (!x || !x->banned)
                s_send_disconnect(b, id, idlen, "unknown worker: send ready first");
        }
        break;
    case PROTO_DISCONNECT:
        if (w)
            s_worker_remove(b, w, m.message[0] ? m.message : "it disconnected");
        break;
    default:
        break;
    }
    proto_msg_clear(&m);
}

/* ---- dispatch ------------------------------------------------------- */

static int s_flies(const bworker *w, const model_t *m)
{
    for (size_t i = 0; i < w->nmodels; i++)
        if (w->models[i] == m)
            return 1;
    return 0;
}

/* A worker gets the jobs of a study only if it announced the study's model
 * with the broker's digest. */
static int s_serves(const bworker *w, const bstudy *s)
{
    return s_flies(w, s->model);
}

size_t bwork_serving(const broker_t *b, const model_t *m, size_t *other,
                     const char **other_digest)
{
    size_t n = 0, o = 0;
    if (other_digest)
        *other_digest = NULL;
    for (const bworker *w = b->workers_list; w; w = w->next) {
        n += s_flies(w, m);
        for (size_t i = 0; i < w->nother; i++)
            if (strcmp(w->other[i], m->name) == 0) {
                o++;
                if (other_digest)
                    *other_digest = w->other_digest[i];
                break;
            }
    }
    if (other)
        *other = o;
    return n;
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
            b->rr = s;
            return s;
        }
        s = s->next ? s->next : b->studies;
    } while (s != start);
    return NULL;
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
        s_job_free(j);
        return 0;
    }
    j->n = bstudy_take(s, max, j->rows, j->attempts);
    j->study = s;
    if (j->n == 0) {
        s_job_free(j);
        return 0;
    }
    const model_t *md = s->model;
    size_t np = md->nparams;
    proto_msg m;
    proto_msg_init(&m, PROTO_JOB);
    char err[TS_ERRLEN];
    int rc = proto_rows_alloc(&m.rows, j->n, np, 0, 0);
    for (size_t k = 0; rc == 0 && k < np; k++)
        rc = proto_rows_set_in_name(&m.rows, k, md->params[k].name);
    if (rc == 0) {
        memcpy(m.rows.row, j->rows, j->n * sizeof *j->rows);
        /* generate inputs run by run of consecutive rows */
        for (size_t i = 0; i < j->n && rc == 0;) {
            size_t k = i + 1;
            while (k < j->n && j->rows[k] == j->rows[k - 1] + 1)
                k++;
            rc = plan_rows(s->plan, j->rows[i], k - i, m.rows.in + i * np, err, sizeof err);
            i = k;
        }
        if (rc)
            bstudy_fail(b, s, "generating rows failed: %s", err);
    }
    j->id = ++b->next_job;
    m.job = j->id;
    m.study = s->rec.id;
    snprintf(m.model, sizeof m.model, "%s", md->name);
    char *buf = NULL;
    size_t len = 0;
    if (rc == 0 && (rc = proto_encode(&m, &buf, &len, err, sizeof err)))
        bstudy_fail(b, s, "encoding a job failed: %s", err);
    proto_msg_clear(&m);
    if (rc) {
        s->inflight = s->inflight >= j->n ? s->inflight - j->n : 0;
        s_job_free(j);
        return 0;
    }
    j->w = w;
    j->sent = broker_now();
    j->deadline = j->sent + b->conf.job_timeout_ms / 1000.0;
    j->next = b->jobs;
    b->jobs = j;
    w->njobs++;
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
    if (s_send(b->workers, w->id, w->idlen, 0, buf, len, 1) < 0) {
        int e = errno;
        s_worker_remove(b, w, e == EHOSTUNREACH ? "gone (job could not be sent)"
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
            if (w->njobs >= w->capacity || (!waive && w->quarantine_until > now))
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
    s_job_requeue(b, j, charge, why);
    if (w && w->timeouts >= (uint32_t)b->conf.quarantine_after &&
        w->quarantine_until <= now) {
        char ids[64];
        s_idstr(w, ids, sizeof ids);
        w->quarantine_until = now + b->conf.quarantine_ms / 1000.0;
        slog(SLOG_WARN, "worker %s quarantined for %.1f s: %u jobs in a row timed out "
             "(job_timeout_ms = %d) with no result accepted since%s", ids,
             b->conf.quarantine_ms / 1000.0, w->timeouts, b->conf.job_timeout_ms,
             w->answered ? "" : " (it has never answered)");
    }
}

void bwork_tick(broker_t *b)
{
    double now = broker_now();
    double hb = b->conf.heartbeat_ms / 1000.0;
    double dead = hb * b->conf.liveness;
    for (bworker *w = b->workers_list, *n; w; w = n) {
        n = w->next;
        if (now - w->last_seen > dead) {
            char why[96];
            snprintf(why, sizeof why, "silent for %.1f s (heartbeat %d ms x liveness %d)",
                     now - w->last_seen, b->conf.heartbeat_ms, b->conf.liveness);
            s_send_disconnect(b, w->id, w->idlen, "lost: no heartbeat");
            s_worker_remove(b, w, why);
            continue;
        }
        if (now - w->last_sent >= hb) {
            proto_msg m;
            proto_msg_init(&m, PROTO_HEARTBEAT);
            m.interval_ms = (uint32_t)b->conf.heartbeat_ms;
            m.liveness = (uint32_t)b->conf.liveness;
            if (s_send_msg(b, w->id, w->idlen, &m) < 0 && errno == EHOSTUNREACH) {
                s_worker_remove(b, w, "gone (heartbeat could not be sent)");
                continue;
            }
            w->last_sent = now;
        }
    }
    for (bjob *j = b->jobs, *n; j; j = n) {
        n = j->next;
        if (now > j->deadline)
            s_job_timeout(b, j, now);
    }
    /* jobs of studies no longer active (cancelled, failed) are forgotten */
    for (bjob *j = b->jobs, *n; j; j = n) {
        n = j->next;
        if (!bstudy_active(j->study)) {
            s_job_unlink(b, j);
            s_job_free(j);
        }
    }
}

void bwork_revoke(broker_t *b)
{
    for (bworker *w = b->workers_list, *n; w; w = n) {
        n = w->next;
        if (bauth_allowed(b, 1, w->key))
            continue;
        bauth_conn c = w->conn;
        unsigned char id[256];
        size_t idlen = w->idlen;
        memcpy(id, w->id, idlen);
        s_send_disconnect(b, id, idlen, "your key was removed from the allow-list");
        s_worker_remove_as(b, w, 0, 1, "its key was removed from the allow-list");
        bauth_cut(&c);
    }
}

void bwork_refuse_key(broker_t *b, const unsigned char *id, size_t idlen, const bauth_conn *conn)
{
    bworker *w = s_find(b, id, idlen);
    if (w)
        s_worker_remove_as(b, w, 0, 1, "its key is not on the allow-list");
    bauth_cut(conn);
}

void bwork_disconnect_all(broker_t *b, const char *why)
{
    for (bworker *w = b->workers_list; w; w = w->next)
        s_send_disconnect(b, w->id, w->idlen, why);
}

void bwork_free_all(broker_t *b)
{
    for (bjob *j = b->jobs, *n; j; j = n) {
        n = j->next;
        s_job_free(j);
    }
    b->jobs = NULL;
    for (bworker *w = b->workers_list, *n; w; w = n) {
        n = w->next;
        free(w);
    }
    b->workers_list = NULL;
    b->nworkers = 0;
    for (bpeer *x = b->strangers, *n; x; x = n) {
        n = x->next;
        free(x);
    }
    b->strangers = NULL;
    b->nstrangers = 0;
}
