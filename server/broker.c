/* broker.c - tsimoa's experiment server: one thread, one zmq_poll loop,
 * ROUTER sockets for clients, workers and local administration (their
 * connections counted and capped: server/bconn.h), the SQLite store.
 * Client requests are answered in bclient.c, workers served in bwork.c.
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
#include "server/bconn.h"
#include "server/bloop.h"
#include "server/bqueue.h"
#include "server/bstatus.h"
#include "server/endpoint.h"
#include "server/slog.h"
#include "proto/curve.h"
#include "proto/epcheck.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/un.h>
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

#define S_STR(x) #x
#define S_XSTR(x) S_STR(x)

static void s_zap_log(void *arg, int accepted, const char *msg)
{
    (void)arg;
    slog(accepted ? SLOG_DEBUG : SLOG_WARN, "%s", msg);
}

/* A ROUTER socket for endpoint which (BCONN_*), its connections watched
 * from before the bind. The admin endpoint's socket file is made 0600:
 * only the broker's user (and root) may connect. */
static void *s_router(broker_t *b, int which, const char *ep, char *bound, size_t blen,
                      char *err, size_t errlen)
{
    static const char *const names[BCONN_N] = {"clients", "workers", "admin"};
    static const char *const keys[BCONN_N] = {"max_client_connections",
                                              "max_worker_connections", NULL};
    const char *what = names[which];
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
                                     which == BCONN_WORKERS ? CURVE_DOMAIN_WORKERS
                                                            : CURVE_DOMAIN_CLIENTS,
                                     err, errlen)) {
        zmq_close(s);
        return NULL;
    }
    size_t cap = b->cap[which];
    if (bconn_watch(b->conns, which, s, what, ep, keys[which], cap, err, errlen)) {
        zmq_close(s);
        return NULL;
    }
    mode_t old = which == BCONN_ADMIN ? umask(077) : 0;
    int rc = endpoint_bind(s, ep, what, bound, blen, err, errlen);
    if (which == BCONN_ADMIN)
        umask(old);
    if (rc == TS_OK && which == BCONN_ADMIN && strncmp(bound, "ipc://", 6) == 0 &&
        chmod(bound + 6, 0600) != 0)
        rc = ts_err(err, errlen, TS_EIO, "cannot make the admin socket %s private: %s", bound + 6,
                    strerror(errno));
    if (rc != TS_OK) {
        bconn_unwatch(b->conns, which);
        zmq_close(s);
        return NULL;
    }
    bconn_set_endpoint(b->conns, which, bound);
    if (!epcheck_is_loopback(bound))
        slog(SLOG_WARN, "%s endpoint %s is reachable from other hosts (configured so); %s", what,
             bound,
             b->zap ? "CURVE is on: only keys on its allow-list get in"
                    : "CURVE is off: any peer that reaches it is served (set curve_secret_key "
                      "and the allow-lists to let in only known keys)");
    if (which == BCONN_ADMIN)
        slog(SLOG_INFO, "admin endpoint %s (local administration: at most %zu connections, "
             "never counted against max_client_connections; socket file mode 0600)", bound, cap);
    else
        slog(SLOG_INFO, "%s endpoint %s (at most %zu connections, %s)", what, bound, cap,
             keys[which]);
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
        int e = errno;
        if (fd >= 0)
            close(fd);
        return ts_err(err, errlen, TS_EIO, "cannot write the endpoints file %s (--endpoints-file): "
                      "%s creating %s%s", path, strerror(e), tmp,
                      e == ENOENT ? " (its directory must exist)" : "");
    }
    fprintf(f, "clients=%s\nworkers=%s\n", b->clients_ep, b->workers_ep);
    if (b->admin)
        fprintf(f, "admin=%s\n", b->admin_ep);
    int rc = TS_OK;
    if (fclose(f) != 0)
        rc = ts_err(err, errlen, TS_EIO, "cannot write the endpoints file %s (--endpoints-file): "
                    "%s writing %s", path, strerror(errno), tmp);
    else if (store_set_mode(tmp, b->conf.store_group, err, errlen))
        rc = TS_EIO;
    else if (rename(tmp, path) != 0) {
        int e = errno;
        rc = ts_err(err, errlen, TS_EIO, "cannot write the endpoints file %s (--endpoints-file): "
                    "%s%s", path, strerror(e),
                    e == EISDIR ? " (it names a directory: give a file in it)" : "");
    }
    if (rc)
        unlink(tmp); /* none left behind */
    return rc;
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
    /* connection caps under the descriptor limit (main.c raised it) */
    int want_admin = strcmp(conf->admin, "none") != 0;
    struct rlimit rl;
    size_t nofile = 1024;
    if (getrlimit(RLIMIT_NOFILE, &rl) == 0)
        nofile = rl.rlim_cur == RLIM_INFINITY || rl.rlim_cur > (rlim_t)1 << 30
                     ? (size_t)1 << 30 : (size_t)rl.rlim_cur;
    if (bconn_caps(nofile, conf->max_client_connections, conf->max_worker_connections,
                   want_admin, &b->cap[BCONN_CLIENTS], &b->cap[BCONN_WORKERS], err, errlen))
        goto fail;
    b->cap[BCONN_ADMIN] = BCONN_ADMIN_MAX;
    char db[CONF_STR_MAX];
    if (conf->db[0] && conf->db[0] != '/') {
        /* a relative store is made absolute: the admin endpoint beside it
         * and the endpoints file must name it from any directory */
        char cwd[CONF_STR_MAX];
        if (!getcwd(cwd, sizeof cwd) ||
            (size_t)snprintf(db, sizeof db, "%s/%s", cwd, conf->db) >= sizeof db) {
            ts_err(err, errlen, TS_EINVAL, "the store %s relative to the working directory is "
                   "too long a path (give --db an absolute path of at most %d bytes)", conf->db,
                   CONF_STR_MAX - 1);
            goto fail;
        }
        snprintf(b->conf.db, sizeof b->conf.db, "%s", db);
    } else if (conf->db[0])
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
    b->bq_admin = bqueue_new(conf->max_queued_bytes_per_client, conf->max_queued_bytes);
    if (!b->bq_admin) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto fail;
    }
    b->status = bstatus_new();
    b->loop = bloop_new(conf->slow_step_ms / 1000.0);
    if (!b->status || !b->loop) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto fail;
    }
    b->ctx = zmq_ctx_new();
    b->conns = b->ctx ? bconn_new(b->ctx) : NULL;
    if (!b->conns) {
        ts_err(err, errlen, TS_EIO, "cannot create a ZeroMQ context");
        goto fail;
    }
    /* ZeroMQ's own socket limit (1023 by default) is no connection limit;
     * our sockets are few */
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
    b->clients = s_router(b, BCONN_CLIENTS, conf->clients, b->clients_ep, sizeof b->clients_ep,
                          err, errlen);
    if (!b->clients)
        goto fail;
    b->workers = s_router(b, BCONN_WORKERS, conf->workers, b->workers_ep, sizeof b->workers_ep,
                          err, errlen);
    if (!b->workers)
        goto fail;
    if (want_admin) {
        char aep[CONF_STR_MAX + 16];
        snprintf(aep, sizeof aep, conf->admin[0] ? "%s" : "ipc://%s.admin",
                 conf->admin[0] ? conf->admin : db);
        if (!conf->admin[0] && strlen(aep) - 6 >= sizeof(((struct sockaddr_un *)0)->sun_path))
            slog(SLOG_WARN, "no admin endpoint: the path %s is too long for a socket (at most "
                 "%zu bytes); set admin = ipc://SHORTER_PATH", aep + 6,
                 sizeof(((struct sockaddr_un *)0)->sun_path) - 1);
        else if (!(b->admin = s_router(b, BCONN_ADMIN, aep, b->admin_ep, sizeof b->admin_ep, err,
                                       errlen)))
            goto fail;
    }
    slog(SLOG_INFO, "connections: descriptor limit %zu; clients at most %zu, workers at most "
         "%zu%s", nofile, b->cap[BCONN_CLIENTS], b->cap[BCONN_WORKERS],
         b->admin ? ", admin " S_XSTR(BCONN_ADMIN_MAX) ", the rest kept for the store"
                 : ", the rest kept for the store");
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
    banalysis_stop(b); /* before the studies and the store it reads */
    if (b->store)
        bstudy_commit(b);
    bconn_destroy(&b->conns); /* the monitors, before their sockets */
    if (b->admin)
        zmq_close(b->admin);
    if (b->clients)
        zmq_close(b->clients);
    if (b->workers)
        zmq_close(b->workers);
    zap_destroy(&b->zap);
    memset(&b->curve_keys, 0, sizeof b->curve_keys);
    if (b->ctx)
        zmq_ctx_term(b->ctx);
    bqueue_destroy(&b->bq); /* after the context: no reply is left to call back */
    bqueue_destroy(&b->bq_admin);
    bstatus_destroy(&b->status);
    bloop_destroy(&b->loop);
    bwork_free_all(b);
    bstudy_free_all(b);
    store_close(&b->store);
    store_unlock(b->lock_fd);
    free(b->inbuf);
    free(b->reclaim);
    free(b);
    *bp = NULL;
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

/* The type a worker message says it is, for the step timer's log only
 * (nothing else trusts it; bwork.c decodes the message): proto_encode
 * writes "type" right after "v". NULL if not one of the worker types. */
static const char *s_worker_type(const void *body, size_t len)
{
    static const char *const types[] = {"result", "heartbeat", "ready", "reject",
                                        "disconnect"};
    const char *p = memmem(body, len < 48 ? len : 48, "\"type\":\"", 8);
    if (!p)
        return NULL;
    p += 8;
    size_t left = len - (size_t)(p - (const char *)body);
    for (size_t i = 0; i < sizeof types / sizeof *types; i++) {
        size_t n = strlen(types[i]);
        if (left > n && memcmp(p, types[i], n) == 0 && p[n] == '"')
            return types[i];
    }
    return NULL;
}

/* Messages a drain reads even when its turn is over its budget, so that
 * busy workers never starve clients, nor the other way round. */
#define DRAIN_MIN 8

/* Drain up to max messages from the socket of endpoint which (BCONN_*),
 * and past DRAIN_MIN only until the monotonic time deadline. Returns how
 * many were read. A message that came on a connection the endpoint had no
 * room for is dropped unread. */
static int s_drain(broker_t *b, int which, int max, double deadline)
{
    int count = 0, from_workers = which == BCONN_WORKERS;
    void *sock = which == BCONN_WORKERS ? b->workers : which == BCONN_ADMIN ? b->admin : b->clients;
    b->reply_sock = which == BCONN_ADMIN ? b->admin : b->clients;
    b->reply_bq = which == BCONN_ADMIN ? b->bq_admin : b->bq;
    static const char *const what[BCONN_N] = {"client request", "worker message",
                                              "admin request"};
    double t0 = broker_now();
    for (; count < max && (count < DRAIN_MIN || t0 < deadline) && !s_stop;
         t0 = bloop_end(b->loop, what[which], b->step_detail, t0)) {
        zmq_msg_t parts[PROTO_MAX_FRAMES];
        int n = 0, bad = 0;
        int rc = s_recv(sock, parts, &n, &bad);
        if (rc <= 0)
            break;
        count++;
        b->step_detail = NULL;
        if (!bconn_admitted(b->conns, which, zmq_msg_get(&parts[n - 1], ZMQ_SRCFD), broker_now())) {
            s_close_parts(parts, n);
            continue;
        }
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
                bclient_reply_error(b, id, idlen, empty, "", "invalid", msg);
            s_close_parts(parts, n);
            continue;
        }
        zmq_msg_t *body = &parts[1 + empty];
        zmq_msg_t *data = ndata > 0 ? &parts[2 + empty] : NULL;
        /* a worker's connection is kept (to cut it off later); a client's
         * address is read only when it is cut off */
        bauth_conn conn = {0};
        int fd = zmq_msg_get(body, ZMQ_SRCFD);
        if (from_workers)
            bauth_conn_from_fd(&conn, fd);
        const char *key = b->zap ? zmq_msg_gets(body, "User-Id") : NULL;
        if (b->zap && !bauth_allowed(b, from_workers, key)) {
            /* connected before its key was removed (SIGHUP): cut off */
            slog(SLOG_INFO, "a %s whose key %s is no longer allowed was cut off",
                 from_workers ? "worker" : "client", key ? key : "(none)");
            if (from_workers)
                bwork_refuse_key(b, id, idlen, &conn);
            else {
                bauth_conn_from_fd(&conn, fd);
                bauth_cut(&conn);
            }
            s_close_parts(parts, n);
            continue;
        }
        if (from_workers) {
            b->step_detail = s_worker_type(zmq_msg_data(body), zmq_msg_size(body));
            bwork_on_message(b, id, idlen, zmq_msg_data(body), zmq_msg_size(body),
                             data ? zmq_msg_data(data) : NULL, data ? zmq_msg_size(data) : 0,
                             ndata, key, &conn);
        } else
            bclient_on_message(b, id, idlen, empty, zmq_msg_data(body), zmq_msg_size(body),
                               fd);
        s_close_parts(parts, n);
    }
    return count;
}

int broker_run(broker_t *b)
{
    /* clients, workers, then the analysis thread's pipe, the connection
     * monitors, the admin socket and the ZAP handler when there are */
    char err[TS_ERRLEN];
    if (!b->an && banalysis_start(b, err, sizeof err))
        slog(SLOG_WARN, "%s: studies are analysed on the loop", err);
    zmq_pollitem_t items[5 + BCONN_N] = {{b->clients, 0, ZMQ_POLLIN, 0},
                                         {b->workers, 0, ZMQ_POLLIN, 0}};
    int nitems = 2, i_admin = -1, i_zap = -1;
    /* the analysis thread's pipe: finished tables */
    if (banalysis_fd(b) >= 0)
        items[nitems++] = (zmq_pollitem_t){NULL, banalysis_fd(b), ZMQ_POLLIN, 0};
    /* the connection monitors by their descriptors (bconn_fds): read
     * only when one turned readable, and once at the start */
    int mons[BCONN_N], i_mon = nitems, mon_due = 1;
    size_t nmons = bconn_fds(b->conns, mons, BCONN_N);
    for (size_t i = 0; i < nmons; i++)
        items[nitems++] = (zmq_pollitem_t){NULL, mons[i], ZMQ_POLLIN, 0};
    if (b->admin) {
        i_admin = nitems;
        items[nitems++] = (zmq_pollitem_t){b->admin, 0, ZMQ_POLLIN, 0};
    }
    if (b->zap) {
        i_zap = nitems;
        items[nitems++] = (zmq_pollitem_t){zap_socket(b->zap), 0, ZMQ_POLLIN, 0};
    }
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
        /* each step timed (server/bloop.h): one over slow_step_ms is logged */
        bloop_t *lp = b->loop;
        double turn = broker_now(), t = turn, budget = b->conf.slow_step_ms / 2000.0;
        if (i_zap >= 0 && (items[i_zap].revents & ZMQ_POLLIN)) {
            if (zap_handle(b->zap) < 0)
                slog(SLOG_ERROR, "ZAP handler: %s", zmq_strerror(errno));
            t = bloop_end(lp, "CURVE authentication", NULL, t);
        }
        /* connections first: one past its endpoint's cap is cut before it
         * can be served */
        for (size_t i = 0; i < nmons; i++)
            mon_due |= (items[i_mon + (int)i].revents & ZMQ_POLLIN) != 0;
        if (mon_due) {
            mon_due = bconn_handle(b->conns, t);
            t = bloop_end(lp, "connection events", NULL, t);
        }
        if (i_admin >= 0 && (items[i_admin].revents & ZMQ_POLLIN))
            s_drain(b, BCONN_ADMIN, 16, turn + budget);
        /* workers first: results free capacity; a bounded number of each
         * so neither side can starve the other, and rounds only while the
         * turn is within half of slow_step_ms: the rest waits for the next
         * turn, after the heartbeats, leases and commits of this one */
        /* in the first round only the sockets zmq_poll found readable
         * (it asked each for its events after the wait: a drain of the
         * other finds nothing, at a getpid and a poll inside libzmq) */
        int got = 1;
        for (int round = 0; got && round < 8 && !s_stop && (round == 0 || t < turn + budget);
             round++) {
            got = 0;
            if (round || (items[1].revents & ZMQ_POLLIN))
                got += s_drain(b, BCONN_WORKERS, 64, turn + budget);
            if (round || (items[0].revents & ZMQ_POLLIN))
                got += s_drain(b, BCONN_CLIENTS, 64, turn + budget);
            t = broker_now();
            bwork_dispatch(b);
            t = bloop_end(lp, "dispatching jobs", NULL, t);
            if (store_pending(b->store) &&
                (t - b->last_commit >= b->conf.commit_ms / 1000.0 ||
                 store_batch_full(b->store))) {
                bstudy_commit(b);
                t = bloop_end(lp, "commit", NULL, t);
            }
        }
        banalysis_collect(b);
        t = bloop_end(lp, "storing finished tables", NULL, t);
        bwork_tick(b);
        t = bloop_end(lp, "heartbeats and leases", NULL, t);
        bconn_tick(b->conns, t);
        bwork_dispatch(b);
        t = bloop_end(lp, "dispatching jobs", NULL, t);
        /* a deleted study's rows: one slice a turn, the next turn soon;
         * a checkpoint failure logged */
        reclaim_due = bmaint_step(b);
        t = bloop_end(lp, "reclaiming space", NULL, t);
        bstudy_release_plans(b);
        now = bloop_end(lp, "releasing parsed specs", NULL, t);
        if (now - b->last_commit >= b->conf.commit_ms / 1000.0 &&
            (store_pending(b->store) || now - b->last_commit >= 1.0)) {
            bstudy_commit(b);
            now = bloop_end(lp, "commit", NULL, now);
        }
        /* the turn as a whole: many quick steps can hold the loop too */
        bloop_end(lp, BLOOP_TURN, NULL, turn);
        bloop_tick(lp, now);
    }
    bstudy_release_plans(b);
    size_t studies = 0;
    for (bstudy *s = b->studies; s; s = s->next)
        studies++;
    slog(SLOG_INFO, "stopping: committing and telling %zu workers to disconnect (%zu studies, "
         "%zu parsed specs held)", b->nworkers, studies, plan_live());
    bstudy_commit(b);
    bwork_disconnect_all(b, "broker stopping");
    bloop_summary(b->loop);
    return rc;
}
