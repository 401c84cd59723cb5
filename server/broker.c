/* broker.c - tsimoa's experiment server: one thread, one zmq_poll loop,
 * ROUTER sockets for clients and workers, the SQLite store.
 *
 * Life of a study (rec.state; stored at every commit):
 *
 *     submit --> QUEUED --first job sent--> RUNNING --all rows have an
 *                  |                           |       outcome--> DONE
 *                  |                           |--store/spec error--> FAILED
 *                  +------- cancel ------------+--> CANCELLED
 *
 *   (none)    -> queued     bstudy_submit      stored and committed before
 *                                              the client gets its id
 *   queued    -> running    s_dispatch_one     (bwork.c) first job sent
 *   running   -> done       bstudy_check_done -> bstudy_finish: tables
 *                           stored; a composite parent instead asks its
 *                           driver (driver.h), which spawns children and
 *                           finishes it later through bstudy_finish
 *   any active -> failed    bstudy_fail (store error, unparsable spec on
 *                           resume, driver error)
 *   any active -> cancelled bstudy_cancel (client `cancel`, parent ended)
 *   restart: queued/running studies are resumed by bstudy_load_all from
 *   the rows already stored; nothing stored is flown again.
 *
 * Life of a job (a batch of rows of one study, bwork.c):
 *
 *     PENDING --dispatch--> DISPATCHED --result--> DONE (rows recorded)
 *     (rows in the study's   (lease: the worker's   |
 *      cursor or re-queue)    heartbeat x liveness,  +--worker lost, job
 *        ^                    and job_timeout_ms)    |  timeout, rows left
 *        +-------------------- RE-QUEUED <-----------+  out of a result
 *
 *   pending    -> dispatched  s_dispatch_one (bstudy_take picks re-queued
 *                             rows first, then fresh ones, in adaptive
 *                             batches of ~job_ms of the worker's work)
 *   dispatched -> done        s_on_result -> bstudy_record for each row:
 *                             stored once per (study, row); duplicates and
 *                             late results after a re-queue are ignored
 *   dispatched -> re-queued   s_job_requeue (from s_worker_remove or
 *                             bwork_tick); a row lost max_attempts times
 *                             is recorded as failed ("lost")
 *
 * Invariants: (1) a row has at most one stored outcome; (2) the done bitmap
 * of an active study equals the rows stored for it plus those recorded in
 * the open batch; (3) a client is answered `submitted` only after the
 * study is committed; (4) nothing read from a socket is trusted before
 * proto_decode has validated it. */
#include "server/broker_int.h"

#include "base/err.h"
#include "server/bqueue.h"
#include "server/endpoint.h"
#include "server/slog.h"
#include "proto/curve.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <zmq.h>

static volatile sig_atomic_t s_stop, s_reload;

void broker_request_stop(void)
{
    s_stop = 1;
}

void broker_request_reload(void)
{
    s_reload = 1;
}

double broker_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

double broker_wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

const char *broker_clients_endpoint(const broker_t *b)
{
    return b->clients_ep;
}

const char *broker_workers_endpoint(const broker_t *b)
{
    return b->workers_ep;
}

/* ---- sockets -------------------------------------------------------- */

static int s_loopback(const char *ep)
{
    if (strncmp(ep, "ipc://", 6) == 0 || strncmp(ep, "inproc://", 9) == 0)
        return 1;
    const char *h = strstr(ep, "://");
    h = h ? h + 3 : ep;
    return strncmp(h, "127.", 4) == 0 || strncmp(h, "localhost:", 10) == 0 ||
           strncmp(h, "[::1]:", 6) == 0 || strncmp(h, "lo:", 3) == 0;
}

static void s_zap_log(void *arg, int accepted, const char *msg)
{
    (void)arg;
    slog(accepted ? SLOG_DEBUG : SLOG_WARN, "%s", msg);
}

static void *s_router(broker_t *b, const char *ep, char *bound, size_t blen, const char *what,
                      char *err, size_t errlen)
{
    void *s = zmq_socket(b->ctx, ZMQ_ROUTER);
    if (!s) {
        ts_err(err, errlen, TS_EIO, "cannot create the %s socket: %s", what,
               zmq_strerror(errno));
        return NULL;
    }
    int one = 1, hwm = b->conf.hwm, linger = b->conf.linger_ms;
    /* frames between max_msg and twice that get an error reply; larger
     * ones make ZeroMQ drop the connection before reading them */
    int64_t maxmsg = (int64_t)b->conf.max_msg_bytes * 2;
    if (maxmsg > (int64_t)PROTO_MAX_MSG_BYTES)
        maxmsg = PROTO_MAX_MSG_BYTES;
    zmq_setsockopt(s, ZMQ_ROUTER_MANDATORY, &one, sizeof one);
    zmq_setsockopt(s, ZMQ_SNDHWM, &hwm, sizeof hwm);
    zmq_setsockopt(s, ZMQ_RCVHWM, &hwm, sizeof hwm);
    zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(s, ZMQ_MAXMSGSIZE, &maxmsg, sizeof maxmsg);
    if (b->zap && curve_setup_server(s, &b->curve_keys,
                                     strcmp(what, "workers") == 0 ? CURVE_DOMAIN_WORKERS
                                                                  : CURVE_DOMAIN_CLIENTS,
                                     err, errlen)) {
        zmq_close(s);
        return NULL;
    }
    if (endpoint_bind(s, ep, what, bound, blen, err, errlen) != TS_OK) {
        zmq_close(s);
        return NULL;
    }
    if (!s_loopback(bound))
        slog(SLOG_WARN, "%s endpoint %s is reachable from other hosts (configured so); %s", what,
             bound,
             b->zap ? "CURVE is on: only keys on its allow-list get in"
                    : "CURVE is off: any peer that reaches it is served (set curve_secret_key "
                      "and the allow-lists to let in only known keys)");
    slog(SLOG_INFO, "%s endpoint %s", what, bound);
    return s;
}

static int s_write_endpoints(broker_t *b, char *err, size_t errlen)
{
    const char *path = b->conf.endpoints_file;
    if (!path[0])
        return TS_OK;
    char tmp[CONF_STR_MAX + 16];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    /* the store's care: 0600, 0640 with store_group */
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!f) {
        if (fd >= 0)
            close(fd);
        return ts_err(err, errlen, TS_EIO, "cannot write %s: %s", tmp, strerror(errno));
    }
    fprintf(f, "clients=%s\nworkers=%s\n", b->clients_ep, b->workers_ep);
    if (fclose(f) != 0)
        return ts_err(err, errlen, TS_EIO, "cannot write %s: %s", tmp, strerror(errno));
    if (store_set_mode(tmp, b->conf.store_group, err, errlen))
        return TS_EIO;
    if (rename(tmp, path) != 0)
        return ts_err(err, errlen, TS_EIO, "cannot write %s: %s", path, strerror(errno));
    return TS_OK;
}

broker_t *broker_new(const broker_conf *conf, char *err, size_t errlen)
{
    broker_t *b = calloc(1, sizeof *b);
    if (!b) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        return NULL;
    }
    b->lock_fd = -1;
    b->conf = *conf;
    slog_set_level(conf->log_level);
    b->lim.max_msg = conf->max_msg_bytes;
    b->lim.max_rows = conf->max_rows_per_job;
    char db[CONF_STR_MAX];
    if (conf->db[0])
        snprintf(db, sizeof db, "%s", conf->db);
    else if (broker_conf_default_db(db, sizeof db, err, errlen))
        goto fail;
    /* a writable directory, the files' modes (0600, 0640 with store_group) */
    if (store_prepare(db, conf->store_group, err, errlen))
        goto fail;
    /* one broker per store, for this process's lifetime */
    b->lock_fd = store_lock(db, err, errlen);
    if (b->lock_fd < 0)
        goto fail;
    b->store = store_open(db, err, errlen);
    if (!b->store)
        goto fail;
    slog(SLOG_INFO, "store %s (locked: %s.lock)", db, db);
    uint64_t dropped = 0;
    if (store_repair_overlaps(b->store, &dropped, err, errlen))
        goto fail;
    if (dropped)
        slog(SLOG_WARN, "store %s held overlapping result chunks (two brokers ran on it): "
             "%" PRIu64 " duplicate rows dropped, the first outcome of each row kept; "
             "finished studies among them are analysed again", db, dropped);
    if (bstudy_load_all(b, err, errlen) == TS_OK)
        bmaint_resume(b);
    else
        goto fail;
    b->bq = bqueue_new(conf->max_queued_bytes_per_client, conf->max_queued_bytes);
    if (!b->bq) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto fail;
    }
    b->ctx = zmq_ctx_new();
    if (!b->ctx) {
        ts_err(err, errlen, TS_EIO, "cannot create a ZeroMQ context");
        goto fail;
    }
    if (conf->curve_secret_key[0]) {
        /* the ZAP handler first: libzmq lets every key in while none is bound */
        if (keys_load_secret(conf->curve_secret_key, &b->curve_keys, err, errlen))
            goto fail;
        b->zap = zap_new_files(b->ctx, conf->curve_allow_workers, conf->curve_allow_clients,
                               err, errlen);
        if (!b->zap)
            goto fail;
        zap_set_log(b->zap, s_zap_log, NULL);
        slog(SLOG_INFO, "CURVE on: public key %s; allow-lists: workers %s, clients %s",
             b->curve_keys.public_key,
             conf->curve_allow_workers[0] ? conf->curve_allow_workers : "(none)",
             conf->curve_allow_clients[0] ? conf->curve_allow_clients : "(none)");
    } else if (conf->curve_allow_workers[0] || conf->curve_allow_clients[0]) {
        ts_err(err, errlen, TS_EINVAL,
               "allow-lists need the broker's own key: set curve_secret_key (tsimoa keygen broker)");
        goto fail;
    }
    b->clients = s_router(b, conf->clients, b->clients_ep, sizeof b->clients_ep, "clients",
                          err, errlen);
    if (!b->clients)
        goto fail;
    b->workers = s_router(b, conf->workers, b->workers_ep, sizeof b->workers_ep, "workers",
                          err, errlen);
    if (!b->workers)
        goto fail;
    if (s_write_endpoints(b, err, errlen))
        goto fail;
    b->last_commit = b->last_hb = broker_now();
    return b;
fail:
    broker_destroy(&b);
    return NULL;
}

void broker_destroy(broker_t **bp)
{
    if (!bp || !*bp)
        return;
    broker_t *b = *bp;
    if (b->store)
        bstudy_commit(b);
    if (b->clients)
        zmq_close(b->clients);
    if (b->workers)
        zmq_close(b->workers);
    zap_destroy(&b->zap);
    memset(&b->curve_keys, 0, sizeof b->curve_keys);
    if (b->ctx)
        zmq_ctx_term(b->ctx);
    bqueue_destroy(&b->bq); /* after the context: no reply is left to call back */
    bwork_free_all(b);
    bstudy_free_all(b);
    store_close(&b->store);
    store_unlock(b->lock_fd);
    free(b->inbuf);
    free(b->reclaim);
    free(b);
    *bp = NULL;
}

/* ---- client requests ------------------------------------------------ */

static const char *s_code(int rc)
{
    switch (rc) {
    case TS_EINVAL: return "invalid";
    case TS_ELIMIT: return "limit";
    case TS_EIO: return "io";
    case TS_ENOTFOUND: return "unknown";
    default: return "internal";
    }
}

static void s_reply(broker_t *b, const unsigned char *id, size_t idlen, int empty, proto_msg *m)
{
    char *buf;
    size_t len;
    char err[TS_ERRLEN];
    int rc = proto_encode(m, &buf, &len, err, sizeof err);
    if (rc) {
        slog(SLOG_ERROR, "encoding a %s reply: %s", proto_type_name(m->type), err);
        if (proto_encode_error(m->req, "internal", err, &buf, &len))
            return;
    }
    if (bqueue_send(b->bq, b->clients, id, idlen, empty, buf, len) < 0)
        slog(SLOG_DEBUG, "reply to a client dropped: %s", zmq_strerror(errno));
}

static void s_reply_error(broker_t *b, const unsigned char *id, size_t idlen, int empty,
                          const char *req, const char *code, const char *msg)
{
    char *buf;
    size_t len;
    if (proto_encode_error(req, code, msg, &buf, &len) == 0)
        bqueue_send(b->bq, b->clients, id, idlen, empty, buf, len);
}

typedef struct {
    proto_rows *r;
    size_t k;
    uint64_t last;
    size_t cap;
} s_page_ctx;

static int s_page_row(void *ud, uint64_t row, const char *status, const char *reason,
                      const double *out, size_t nout)
{
    s_page_ctx *c = ud;
    if (c->k >= c->cap)
        return 1;
    proto_rows *r = c->r;
    size_t i = c->k++;
    r->row[i] = row;
    for (size_t j = 0; j < r->nout; j++)
        r->out[i * r->nout + j] = j < nout ? out[j] : 0;
    if (status)
        proto_rows_set_failure(r, i, status, reason);
    c->last = row;
    return 0;
}

/* Rows per `results` page at most: reading, regenerating the inputs and
 * encoding a page is one step of the loop, kept to a few milliseconds so
 * that workers and other clients are answered between pages. */
#define BROKER_PAGE_ROWS 4096

/* A page of stored rows with their regenerated inputs. */
static int s_rows_page(broker_t *b, bstudy *s, uint64_t offset, uint64_t limit, proto_msg *m,
                       char *err, size_t errlen)
{
    if (!s->plan) {
        plan_limits pl = {b->conf.max_rows_per_study, b->conf.max_msg_bytes};
        int rc = plan_parse(s->rec.spec, strlen(s->rec.spec), &pl, &s->plan, err, errlen);
        if (rc)
            return rc;
        s->model = plan_model(s->plan);
    }
    const model_t *md = s->model;
    size_t per_row = md->nparams + md->noutputs;
    uint64_t cap = PROTO_MAX_CELLS / (per_row ? per_row : 1);
    uint64_t bytes_cap = b->conf.max_msg_bytes / (per_row * 8 * 4 / 3 + 64);
    if (cap > bytes_cap)
        cap = bytes_cap;
    if (cap > b->conf.max_rows_per_job)
        cap = b->conf.max_rows_per_job;
    /* a page is one step of the loop: ~1 us a row here, so a few ms */
    if (cap > BROKER_PAGE_ROWS)
        cap = BROKER_PAGE_ROWS;
    if (limit == 0 || limit > cap)
        limit = cap ? cap : 1;
    if (store_pending(b->store))
        bstudy_commit(b);
    /* the page's size from the study's own count, not a count of the
     * store (that would read every chunk on every page: quadratic) */
    uint64_t done = s->rec.rows_done;
    size_t n = (size_t)(done < limit ? done : limit);
    int rc = proto_rows_alloc(&m->rows, n, md->nparams, md->noutputs, 1);
    if (rc)
        return ts_err(err, errlen, rc, "out of memory");
    for (size_t j = 0; j < md->nparams; j++)
        proto_rows_set_in_name(&m->rows, j, md->params[j].name);
    for (size_t j = 0; j < md->noutputs; j++)
        proto_rows_set_out_name(&m->rows, j, md->outputs[j].name);
    s_page_ctx c = {&m->rows, 0, 0, n};
    long long got = n == 0 ? 0
                           : store_results_scan(b->store, s->rec.id, offset, n + 1, s_page_row,
                                                &c, err, errlen);
    if (got < 0)
        return (int)got;
    m->rows.n = c.k;
    m->next = (uint64_t)got > c.k ? c.last + 1 : 0;
    /* inputs regenerated a run of consecutive rows at a time */
    for (size_t i = 0; i < c.k;) {
        size_t k = i + 1;
        while (k < c.k && m->rows.row[k] == m->rows.row[k - 1] + 1)
            k++;
        if ((rc = plan_rows(s->plan, m->rows.row[i], k - i, m->rows.in + i * md->nparams, err,
                            errlen)))
            return rc;
        i = k;
    }
    m->want_rows = 1;
    return TS_OK;
}

static void s_on_client(broker_t *b, const unsigned char *id, size_t idlen, int empty,
                        const void *body, size_t len, const bauth_conn *conn)
{
    proto_msg m, r;
    char err[TS_ERRLEN];
    int first;
    if (bqueue_over(b->bq, id, idlen, &first)) {
        /* it does not read: drop it, and with its connection what is queued */
        if (first) {
            char ids[64] = "";
            for (size_t i = 0, k = 0; i < idlen && k + 3 < sizeof ids; i++)
                k += (size_t)snprintf(ids + k, sizeof ids - k, "%02x", id[i]);
            slog(SLOG_WARN, "client %s does not read its replies (%zu bytes queued for it, "
                 "max_queued_bytes_per_client %zu): its requests are dropped and its "
                 "connection shut down", ids, bqueue_client(b->bq, id, idlen),
                 bqueue_per_client(b->bq));
        }
        bauth_cut(conn);
        return;
    }
    int rc = proto_decode(body, len, PROTO_FROM_CLIENT, &b->lim, &m, err, sizeof err);
    if (rc) {
        slog(SLOG_INFO, "rejected a client message (%zu bytes): %s", len, err);
        s_reply_error(b, id, idlen, empty, m.req, s_code(rc), err);
        proto_msg_clear(&m);
        return;
    }
    if (m.type == PROTO_RESULTS && m.want_rows && bqueue_total(b->bq) > bqueue_all(b->bq)) {
        snprintf(err, sizeof err, "the broker holds %zu bytes of replies its clients have not "
                 "read yet (max_queued_bytes %zu); ask again in a moment",
                 bqueue_total(b->bq), bqueue_all(b->bq));
        s_reply_error(b, id, idlen, empty, m.req, "limit", err);
        proto_msg_clear(&m);
        return;
    }
    proto_msg_init(&r, PROTO_NONE);
    memcpy(r.req, m.req, sizeof r.req);
    bstudy *s = NULL;
    if (m.type == PROTO_STATUS || m.type == PROTO_RESULTS || m.type == PROTO_CANCEL ||
        m.type == PROTO_DELETE || m.type == PROTO_ANALYZE) {
        s = bstudy_find(b, m.study);
        if (!s) {
            r.type = PROTO_UNKNOWN;
            r.study = m.study;
            snprintf(r.message, sizeof r.message, "no study %" PRIu64 " on this broker",
                     m.study);
            s_reply(b, id, idlen, empty, &r);
            proto_msg_clear(&m);
            return;
        }
    }
    switch (m.type) {
    case PROTO_SUBMIT: {
        char *spec = cJSON_PrintUnformatted(m.spec);
        bstudy *ns = NULL;
        rc = spec ? bstudy_submit(b, spec, strlen(spec), 0, -1, NULL, &ns, err, sizeof err)
                  : ts_err(err, sizeof err, TS_ENOMEM, "out of memory");
        free(spec);
        if (rc) {
            s_reply_error(b, id, idlen, empty, m.req, s_code(rc), err);
            break;
        }
        r.type = PROTO_SUBMITTED;
        r.study = ns->rec.id;
        s_reply(b, id, idlen, empty, &r);
        break;
    }
    case PROTO_STATUS:
        r.type = PROTO_STATE;
        bstudy_info(b, s, &r.info);
        s_reply(b, id, idlen, empty, &r);
        break;
    case PROTO_LIST: {
        size_t n = 0;
        for (bstudy *x = b->studies; x; x = x->next)
            n++;
        r.type = PROTO_STUDIES;
        r.studies = calloc(n ? n : 1, sizeof *r.studies);
        if (!r.studies) {
            s_reply_error(b, id, idlen, empty, m.req, "internal", "out of memory");
            break;
        }
        for (bstudy *x = b->studies; x; x = x->next)
            bstudy_info(b, x, &r.studies[r.nstudies++]);
        s_reply(b, id, idlen, empty, &r);
        break;
    }
    case PROTO_RESULTS:
        r.type = PROTO_TABLES;
        bstudy_info(b, s, &r.info);
        /* tables that cannot be read are an error, not "not finished";
         * a rows request still gets the rows (nothing stored is lost).
         * Done, or ended and analysed since (tsimoa analyze-study). */
        if (!bstudy_active(s) &&
            (rc = bstudy_tables_read(b, s, &r.tables, err, sizeof err)) && !m.want_rows) {
            slog(SLOG_ERROR, "%s", err);
            s_reply_error(b, id, idlen, empty, m.req, s_code(rc), err);
            break;
        }
        if (m.want_rows && s->rec.rows_total > 0 &&
            (rc = s_rows_page(b, s, m.offset, m.limit, &r, err, sizeof err))) {
            s_reply_error(b, id, idlen, empty, m.req, s_code(rc), err);
            break;
        }
        s_reply(b, id, idlen, empty, &r);
        break;
    case PROTO_CANCEL:
        bstudy_cancel(b, s, "cancelled by a client");
        r.type = PROTO_CANCELLED;
        bstudy_info(b, s, &r.info);
        s_reply(b, id, idlen, empty, &r);
        break;
    case PROTO_DELETE: {
        uint64_t sid = s->rec.id;
        if ((rc = bmaint_delete(b, s, err, sizeof err))) {
            s_reply_error(b, id, idlen, empty, m.req, s_code(rc), err);
            break;
        }
        r.type = PROTO_DELETED;
        r.study = sid;
        s_reply(b, id, idlen, empty, &r);
        break;
    }
    case PROTO_ANALYZE:
        if ((rc = bmaint_analyze(b, s, err, sizeof err))) {
            s_reply_error(b, id, idlen, empty, m.req, s_code(rc), err);
            break;
        }
        r.type = PROTO_STATE;
        bstudy_info(b, s, &r.info);
        s_reply(b, id, idlen, empty, &r);
        break;
    case PROTO_PING:
        r.type = PROTO_PONG;
        snprintf(r.version, sizeof r.version, "%s", TSIMOA_VERSION);
        r.workers = b->nworkers;
        for (bstudy *x = b->studies; x; x = x->next)
            r.nstudies_total++;
        s_reply(b, id, idlen, empty, &r);
        break;
    default:
        s_reply_error(b, id, idlen, empty, m.req, "invalid", "unexpected message type");
        break;
    }
    proto_msg_clear(&r);
    proto_msg_clear(&m);
}

/* ---- the loop ------------------------------------------------------- */

/* Read one multipart message: [identity][(empty)][header](, [data]).
 * Returns 1 with the frames in parts[], 0 if none is waiting, -1 on error.
 * A message with too many frames is read completely and flagged in *bad. */
static int s_recv(void *sock, zmq_msg_t *parts, int *nparts, int *bad)
{
    *nparts = 0;
    *bad = 0;
    int more = 1;
    while (more) {
        zmq_msg_t m;
        zmq_msg_init(&m);
        if (zmq_msg_recv(&m, sock, *nparts == 0 ? ZMQ_DONTWAIT : 0) < 0) {
            zmq_msg_close(&m);
            if (*nparts == 0)
                return errno == EAGAIN || errno == EINTR ? 0 : -1;
            return -1;
        }
        more = zmq_msg_more(&m);
        if (*nparts < PROTO_MAX_FRAMES)
            parts[(*nparts)++] = m;
        else {
            *bad = 1;
            zmq_msg_close(&m);
        }
    }
    return 1;
}

static void s_close_parts(zmq_msg_t *parts, int n)
{
    for (int i = 0; i < n; i++)
        zmq_msg_close(&parts[i]);
}

/* Drain up to max messages from one socket. Returns how many were read. */
static int s_drain(broker_t *b, void *sock, int from_workers, int max)
{
    int count = 0;
    while (count < max && !s_stop) {
        zmq_msg_t parts[PROTO_MAX_FRAMES];
        int n = 0, bad = 0;
        int rc = s_recv(sock, parts, &n, &bad);
        if (rc <= 0)
            break;
        count++;
        const unsigned char *id = zmq_msg_data(&parts[0]);
        size_t idlen = zmq_msg_size(&parts[0]);
        /* after the identity: an optional empty delimiter, the header and,
         * from a worker, data frames (a result has one; proto_decode_msg
         * judges the count) */
        int empty = n >= 3 && zmq_msg_size(&parts[1]) == 0;
        int ndata = n - 2 - empty;
        if (n < 2 || bad || ndata < 0 || (!from_workers && ndata > 0) || idlen == 0 ||
            idlen > 255) {
            char msg[128];
            snprintf(msg, sizeof msg,
                     "expected one frame (or an empty delimiter and one frame), got %s",
                     bad ? "more than that" : n < 2 || ndata < 0 ? "none" : "two non-empty frames");
            if (from_workers)
                snprintf(msg, sizeof msg,
                         "expected a header frame and at most one data frame, got %s",
                         bad ? "more than that" : "none");
            slog(SLOG_INFO, "rejected a %s message: %s", from_workers ? "worker" : "client",
                 msg);
            if (!from_workers && idlen > 0 && idlen <= 255)
                s_reply_error(b, id, idlen, empty, "", "invalid", msg);
            s_close_parts(parts, n);
            continue;
        }
        zmq_msg_t *body = &parts[1 + empty];
        zmq_msg_t *data = ndata > 0 ? &parts[2 + empty] : NULL;
        bauth_conn conn;
        bauth_conn_from_fd(&conn, zmq_msg_get(body, ZMQ_SRCFD));
        const char *key = b->zap ? zmq_msg_gets(body, "User-Id") : NULL;
        if (b->zap && !bauth_allowed(b, from_workers, key)) {
            /* connected before its key was removed (SIGHUP): cut off */
            slog(SLOG_INFO, "a %s whose key %s is no longer allowed was cut off",
                 from_workers ? "worker" : "client", key ? key : "(none)");
            if (from_workers)
                bwork_refuse_key(b, id, idlen, &conn);
            else
                bauth_cut(&conn);
            s_close_parts(parts, n);
            continue;
        }
        if (from_workers)
            bwork_on_message(b, id, idlen, zmq_msg_data(body), zmq_msg_size(body),
                             data ? zmq_msg_data(data) : NULL, data ? zmq_msg_size(data) : 0,
                             ndata, key, &conn);
        else
            s_on_client(b, id, idlen, empty, zmq_msg_data(body), zmq_msg_size(body), &conn);
        s_close_parts(parts, n);
    }
    return count;
}

int broker_run(broker_t *b)
{
    zmq_pollitem_t items[3] = {{b->clients, 0, ZMQ_POLLIN, 0}, {b->workers, 0, ZMQ_POLLIN, 0},
                               {b->zap ? zap_socket(b->zap) : NULL, 0, ZMQ_POLLIN, 0}};
    int nitems = b->zap ? 3 : 2;
    int rc = TS_OK, reclaim_due = b->nreclaim > 0;
    slog(SLOG_INFO, "serving (heartbeat %d ms x %d, batches %zu..%zu rows aiming at %d ms)",
         b->conf.heartbeat_ms, b->conf.liveness, b->conf.min_rows_per_job,
         b->conf.max_rows_per_job, b->conf.job_ms);
    while (!s_stop) {
        if (s_reload) {
            s_reload = 0;
            bauth_reload(b);
        }
        double now = broker_now();
        double wait = b->conf.heartbeat_ms / 4000.0;
        if (store_pending(b->store)) {
            double due = b->last_commit + b->conf.commit_ms / 1000.0 - now;
            if (due < wait)
                wait = due;
        }
        if (reclaim_due && wait > 0.002)
            wait = 0.002;
        long timeout = wait <= 0 ? 0 : (long)(wait * 1000) + 1;
        int n = zmq_poll(items, nitems, timeout);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            slog(SLOG_ERROR, "zmq_poll: %s", zmq_strerror(errno));
            rc = TS_EIO;
            break;
        }
        if (b->zap && (items[2].revents & ZMQ_POLLIN) && zap_handle(b->zap) < 0)
            slog(SLOG_ERROR, "ZAP handler: %s", zmq_strerror(errno));
        /* workers first: results free capacity; a bounded number of each
         * so neither side can starve the other */
        int got = 1;
        for (int round = 0; got && round < 8 && !s_stop; round++) {
            got = s_drain(b, b->workers, 1, 64);
            got += s_drain(b, b->clients, 0, 64);
            bwork_dispatch(b);
            if (store_pending(b->store) &&
                broker_now() - b->last_commit >= b->conf.commit_ms / 1000.0)
                bstudy_commit(b);
        }
        bwork_tick(b);
        bwork_dispatch(b);
        /* a deleted study's rows: one slice a turn, the next turn soon */
        if ((b->nreclaim || b->vacuum) && bmaint_step(b))
            reclaim_due = 1;
        else
            reclaim_due = 0;
        bstudy_release_plans(b);
        now = broker_now();
        if (now - b->last_commit >= b->conf.commit_ms / 1000.0 &&
            (store_pending(b->store) || now - b->last_commit >= 1.0))
            bstudy_commit(b);
    }
    bstudy_release_plans(b);
    size_t studies = 0;
    for (bstudy *s = b->studies; s; s = s->next)
        studies++;
    slog(SLOG_INFO, "stopping: committing and telling %zu workers to disconnect (%zu studies, "
         "%zu parsed specs held)", b->nworkers, studies, plan_live());
    bstudy_commit(b);
    bwork_disconnect_all(b, "broker stopping");
    return rc;
}
