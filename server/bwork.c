/* bwork.c - the worker side of the broker, its peers: workers (ready,
 * heartbeats, loss, revoked keys) and strangers, in the spirit of the
 * ZeroMQ guide's Paranoid Pirate; every message from the worker socket
 * enters here. Their jobs (dispatch, leases, results, rejects, timeouts)
 * are bjob.c's. See broker.c for the states. */
#include "server/broker_int.h"
#include "server/bwork_int.h"

#include "base/err.h"
#include "core/study.h"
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
int bwork_send(void *sock, const unsigned char *id, size_t idlen, int empty, char *body,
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
    return bwork_send(sock, id, idlen, empty, (char *)body, len, 0);
}

void bwork_hex(const unsigned char *id, size_t idlen, char *buf, size_t len)
{
    size_t k = 0;
    for (size_t i = 0; i < idlen && k + 3 < len; i++)
        k += (size_t)snprintf(buf + k, len - k, "%02x", id[i]);
    buf[k] = '\0';
}

void bwork_idstr(const bworker *w, char *buf, size_t len)
{
    bwork_hex(w->id, w->idlen, buf, len);
}

void bwork_remember(uint64_t *ring, size_t *n, uint64_t job)
{
    ring[*n % BPEER_RECENT] = job;
    (*n)++;
}

int bwork_recalls(const uint64_t *ring, size_t n, uint64_t job)
{
    size_t k = n < BPEER_RECENT ? n : BPEER_RECENT;
    for (size_t i = 0; i < k; i++)
        if (ring[i] == job)
            return 1;
    return 0;
}

/* ---- strangers: peers that are not (or no longer) workers ----------- */

bpeer *bwork_stranger(broker_t *b, const unsigned char *id, size_t idlen, int create)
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
int bwork_send_msg(broker_t *b, const unsigned char *id, size_t idlen, proto_msg *m)
{
    char *buf;
    size_t len;
    char err[TS_ERRLEN];
    if (proto_encode(m, &buf, &len, err, sizeof err)) {
        slog(SLOG_ERROR, "encoding a %s: %s", proto_type_name(m->type), err);
        return -1;
    }
    return bwork_send(b->workers, id, idlen, 0, buf, len, 1);
}

void bwork_send_disconnect(broker_t *b, const unsigned char *id, size_t idlen,
                              const char *why)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_DISCONNECT);
    snprintf(m.message, sizeof m.message, "%s", why);
    bwork_send_msg(b, id, idlen, &m);
}

/* ---- workers -------------------------------------------------------- */

/* Remove a worker, its jobs re-queued; charge: a row it held alone is
 * charged an attempt (the worker died on it: the evidence may point at the
 * row), else not (the worker was dropped or revoked). Its identity is kept
 * as a stranger, so its late results are recognised and its refusals
 * still count. */
void bwork_remove_as(broker_t *b, bworker *w, int charge, int ban, const char *why)
{
    char ids[64];
    bwork_idstr(w, ids, sizeof ids);
    for (bjob *j = b->jobs, *n; j; j = n) {
        n = j->next;
        if (j->w == w)
            bjob_requeue(b, j, charge, why);
    }
    for (bworker **p = &b->workers_list; *p; p = &(*p)->next)
        if (*p == w) {
            *p = w->next;
            break;
        }
    b->nworkers--;
    bpeer *x = bwork_stranger(b, w->id, w->idlen, 1);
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

void bwork_remove(broker_t *b, bworker *w, const char *why)
{
    bwork_remove_as(b, w, 1, 0, why);
}

static void s_on_ready(broker_t *b, bworker *w, const unsigned char *id, size_t idlen,
                       const proto_msg *m)
{
    if (w)
        bwork_remove(b, w, "announced itself again (it restarted)");
    w = calloc(1, sizeof *w);
    if (!w)
        return;
    memcpy(w->id, id, idlen);
    w->idlen = idlen;
    w->capacity = m->capacity;
    w->max_rows = m->max_rows;
    bpeer *x = bwork_stranger(b, id, idlen, 0);
    if (x) {
        /* a peer that was a worker before: what it held against it stays */
        memcpy(w->recent, x->recent, sizeof w->recent);
        w->nrecent = x->nrecent;
        w->refused = x->refused;
        s_stranger_forget(b, id, idlen);
    }
    char ids[64], names[512] = "";
    bwork_idstr(w, ids, sizeof ids);
    /* the worker generates its jobs' rows: only with this broker's
     * generator are they the rows this broker would generate */
    int same_rows = strcmp(m->generator, study_generator()) == 0;
    if (!same_rows)
        slog(SLOG_WARN,
             "worker %s gets no jobs: it generates rows with \"%s\", this broker with \"%s\" "
             "(rows would not be bit-identical; run the same tsimoa build on both)",
             ids, m->generator, study_generator());
    /* a model counts only with the broker's own digest: two versions of a
     * model never fly rows of one study */
    for (size_t i = 0; same_rows && i < m->nmodels; i++) {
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
    if (bwork_send_msg(b, id, idlen, &hb) == 0)
        w->last_sent = broker_now();
}

void bwork_on_message(broker_t *b, const unsigned char *id, size_t idlen, const void *body,
                      size_t len, const void *data, size_t dlen, int ndata, const char *key,
                      const bauth_conn *conn)
{
    proto_msg m;
    char err[TS_ERRLEN];
    bworker *w = s_find(b, id, idlen);
    if (!w) {
        bpeer *x = bwork_stranger(b, id, idlen, 0);
        if (x) {
            x->last = broker_now();
            if (x->banned)
                return; /* dropped: not even decoded */
        }
    }
    /* a result's outputs are read in place from its data frame: the frame
     * outlives m (the caller closes it after this returns), and nothing
     * below keeps m.rows.out (the store and the accumulators copy) */
    proto_limits lim = b->lim;
    lim.borrow_data = 1;
    int rc = proto_decode_msg(body, len, data, dlen, ndata, PROTO_FROM_WORKER, &lim, &m, err,
                              sizeof err);
    if (rc) {
        char ids[64] = "?";
        if (w)
            bwork_idstr(w, ids, sizeof ids);
        slog(SLOG_WARN, "malformed message from worker %s (%zu bytes%s): %s", ids, len,
             ndata ? " and a data frame" : "", err);
        if (w)
            bwork_remove_as(b, w, 0, 0, "sent a malformed message");
        bwork_send_disconnect(b, id, idlen, err);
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
            bwork_send_disconnect(b, id, idlen, "unknown worker: send ready first");
        break;
    case PROTO_RESULT:
        if (bjob_on_result(b, w, id, idlen, &m, err, sizeof err)) {
            slog(SLOG_WARN, "bad result from a worker: %s", err);
            if (w)
                bwork_remove_as(b, w, 0, 0, "sent a bad result");
            bwork_send_disconnect(b, id, idlen, err);
        } else if (!w) {
            bpeer *x = bwork_stranger(b, id, idlen, 0);
            if (!x || !x->banned)
                bwork_send_disconnect(b, id, idlen, "unknown worker: send ready first");
        }
        break;
    case PROTO_REJECT:
        bjob_on_reject(b, w, id, idlen, &m);
        if (!w) {
            bpeer *x = bwork_stranger(b, id, idlen, 0);
            if (!x || !x->banned)
                bwork_send_disconnect(b, id, idlen, "unknown worker: send ready first");
        }
        break;
    case PROTO_DISCONNECT:
        if (w)
            bwork_remove(b, w, m.message[0] ? m.message : "it disconnected");
        break;
    default:
        break;
    }
    proto_msg_clear(&m);
}

/* ---- models ------------------------------------------------------- */

size_t bwork_serving(const broker_t *b, const model_t *m, size_t *other,
                     const char **other_digest)
{
    size_t n = 0, o = 0;
    if (other_digest)
        *other_digest = NULL;
    for (const bworker *w = b->workers_list; w; w = w->next) {
        n += bjob_flies(w, m);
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

/* ---- time ----------------------------------------------------------- */

void bwork_tick(broker_t *b)
{
    double now = broker_now();
    double hb = b->conf.heartbeat_ms / 1000.0;
    double dead = hb * b->conf.liveness;
    /* the loop turns at least every quarter heartbeat: a longer gap is
     * time the broker did not listen (the process or the machine stopped,
     * a step that held the loop), and a worker's silence then is no sign
     * of its death; that time is not counted against it */
    double gap = b->last_wtick > 0 ? now - b->last_wtick : 0, away = gap - hb / 4;
    b->last_wtick = now;
    if (gap > hb / 2) {
        if (gap > hb && gap >= 1)
            slog(SLOG_WARN, "the broker did not look at its workers for %.1f s (the process or "
                 "the machine was stopped or starved): their silence meanwhile is not held "
                 "against them", gap);
        for (bworker *w = b->workers_list; w; w = w->next)
            w->last_seen = w->last_seen + away < now ? w->last_seen + away : now;
    }
    for (bworker *w = b->workers_list, *n; w; w = n) {
        n = w->next;
        if (now - w->last_seen > dead) {
            char why[96];
            snprintf(why, sizeof why, "silent for %.1f s (heartbeat %d ms x liveness %d)",
                     now - w->last_seen, b->conf.heartbeat_ms, b->conf.liveness);
            bwork_send_disconnect(b, w->id, w->idlen, "lost: no heartbeat");
            bwork_remove(b, w, why);
            continue;
        }
        if (now - w->last_sent >= hb) {
            proto_msg m;
            proto_msg_init(&m, PROTO_HEARTBEAT);
            m.interval_ms = (uint32_t)b->conf.heartbeat_ms;
            m.liveness = (uint32_t)b->conf.liveness;
            if (bwork_send_msg(b, w->id, w->idlen, &m) < 0 && errno == EHOSTUNREACH) {
                bwork_remove(b, w, "gone (heartbeat could not be sent)");
                continue;
            }
            w->last_sent = now;
        }
    }
    bjob_tick(b, now);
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
        bwork_send_disconnect(b, id, idlen, "your key was removed from the allow-list");
        bwork_remove_as(b, w, 0, 1, "its key was removed from the allow-list");
        bauth_cut(&c);
    }
}

void bwork_refuse_key(broker_t *b, const unsigned char *id, size_t idlen, const bauth_conn *conn)
{
    bworker *w = s_find(b, id, idlen);
    if (w)
        bwork_remove_as(b, w, 0, 1, "its key is not on the allow-list");
    bauth_cut(conn);
}

void bwork_disconnect_all(broker_t *b, const char *why)
{
    for (bworker *w = b->workers_list; w; w = w->next)
        bwork_send_disconnect(b, w->id, w->idlen, why);
}

void bwork_free_all(broker_t *b)
{
    for (bjob *j = b->jobs, *n; j; j = n) {
        n = j->next;
        bjob_free(j);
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

