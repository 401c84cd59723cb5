/* broker_int.h - the broker's internal state, shared by broker.c (loop,
 * sockets, client requests), bwork.c (workers, jobs, leases, results),
 * bstudy.c (studies: queue, recording, finishing, resume) and the
 * composite-study drivers (driver.h). Not for use outside server/. */
#ifndef TS_BROKER_INT_H
#define TS_BROKER_INT_H

#include "proto/proto.h"
#include "server/bauth.h"
#include "server/broker.h"
#include "server/conf.h"
#include "server/zap.h"
#include "proto/keys.h"
#include "server/plan.h"
#include "server/store.h"

#include <stddef.h>
#include <stdint.h>

struct driver_ops;

/* A row waiting to be flown again, and how often it was lost already. */
typedef struct {
    uint64_t row;
    uint32_t attempts;
} brow;

typedef struct bstudy {
    store_study rec;          /* the stored record (rec.spec owned) */
    plan_t *plan;             /* parsed spec while active, else NULL */
    const model_t *model;
    uint8_t *bits;            /* done bitmap while active */
    uint64_t cursor;          /* rows below it were dispatched once */
    brow *rq;                 /* re-queued rows */
    size_t nrq, caprq;
    uint64_t inflight;        /* rows out in jobs */
    uint64_t uncommitted;     /* rows recorded since the last commit */
    uint64_t uncommitted_failed; /* of them, failed rows */
    struct report_acc *racc;  /* streaming statistics (core/report.h) */
    int *stbuf;               /* scratch: status indices of a run of rows */
    size_t stbuf_cap;
    double run_t0;            /* monotonic s when this process began running it */
    uint64_t run_done0;       /* rows_done then */
    int dirty;                /* rec changed since last written */
    int analysing;            /* its tables are being made (banalysis.c) */
    const struct driver_ops *driver; /* composite kinds, else NULL */
    char spec_digest[PROTO_DIGEST_HEX + 1]; /* SHA-256 of rec.spec, jobs name it
                                 (bjob.c computes it at the first job) */
    struct bstudy *next;
} bstudy;

typedef struct bjob {
    uint64_t id;
    bstudy *study;
    struct bworker *w;
    size_t n;
    uint64_t *rows;           /* increasing */
    uint32_t *attempts;       /* per row: times lost before */
    double sent, deadline;    /* monotonic s */
    int with_spec;            /* the job carried its study's spec text */
    int alone;                /* one row, sent to a worker that held no other
                                 job and gets none while it holds this one:
                                 only such a job's loss is evidence against
                                 its row (bjob_requeue) */
    struct bjob *next;
} bjob;

/* Jobs of a peer whose lease ended (timed out, or the worker was removed):
 * a late result for one of them is ignored quietly, not held against the
 * peer. */
#define BPEER_RECENT 32
#define BWORKER_EXCLUDED 16   /* studies a worker rejected, remembered */

typedef struct bworker {
    unsigned char id[256];
    size_t idlen;
    uint64_t recent[BPEER_RECENT]; /* ring of job ids whose lease ended */
    size_t nrecent;
    uint32_t refused;         /* results refused from this peer */
    uint32_t timeouts;        /* jobs timed out since its last accepted result */
    uint64_t answered;        /* results accepted */
    double quarantine_until;  /* monotonic s; no jobs before then */
    char key[41];             /* CURVE public key (Z85) it authenticated with, or "" */
    bauth_conn conn;          /* its connection, to cut it off */
    uint32_t capacity, max_rows;
    size_t njobs;
    int alone;                /* it holds an alone job (bjob.alone) */
    double last_seen, last_sent;
    double rate;              /* rows/s estimate, 0 = unknown */
    double busy_until;        /* when its queued work should end (for rate) */
    size_t nmodels;           /* models it announced with the broker's digest */
    const model_t *models[PROTO_MAX_MODELS];
    size_t nother;            /* models it announced with another digest (refused) */
    char other[PROTO_MAX_MODELS][PROTO_MAX_NAME + 1];
    char other_digest[PROTO_MAX_MODELS][PROTO_DIGEST_HEX + 1];
    /* the specs this worker keeps, as far as the broker knows: those sent
     * with its jobs, least recently used dropped first - as the worker
     * does (proto.h PROTO_SPEC_CACHE) */
    char spec[PROTO_SPEC_CACHE][PROTO_DIGEST_HEX + 1];
    uint64_t spec_used[PROTO_SPEC_CACHE], spec_clock;
    /* studies it rejected (cannot fly): it gets no more of their jobs */
    uint64_t excluded[BWORKER_EXCLUDED];
    size_t nexcluded;
    struct bworker *next;
} bworker;

/* A peer on the worker socket that is not a worker (never said ready, or
 * was removed): refused results counted against it, jobs it held. */
typedef struct bpeer {
    unsigned char id[256];
    size_t idlen;
    uint64_t recent[BPEER_RECENT];
    size_t nrecent;
    uint32_t refused;
    int banned;               /* dropped: its messages are ignored */
    double last;              /* monotonic s of its last message */
    struct bpeer *next;
} bpeer;
#define BPEER_MAX 256         /* strangers remembered (oldest forgotten) */

/* A client to answer later (server/banalysis.c). */
typedef struct {
    unsigned char id[256];
    size_t idlen;
    int empty;
    char req[PROTO_MAX_REQ + 1];
    void *sock;               /* the socket it asked on */
    struct bqueue *bq;        /* and that socket's reply queue */
} bclient;

typedef struct banalysis banalysis;

struct broker {
    broker_conf conf;
    void *ctx, *clients, *workers;
    void *admin;              /* local administration (ipc://), or NULL */
    char clients_ep[512], workers_ep[512], admin_ep[512];
    struct bconn *conns;      /* connections per endpoint, their caps (server/bconn.h) */
    size_t cap[3];            /* the caps: clients, workers, admin (BCONN_*) */
    void *reply_sock;         /* the client-side socket (clients or admin) being served */
    struct bqueue *reply_bq;  /* and its replies' accounting */
    struct bqueue *bq_admin;  /* replies queued for admin clients */
    store_t *store;
    int lock_fd;              /* store_lock: one broker per store */
    proto_limits lim;
    bstudy *studies, *studies_tail; /* all, oldest first */
    bstudy *rr;               /* round-robin position */
    bjob *jobs;
    bworker *workers_list;
    bpeer *strangers;         /* at most BPEER_MAX */
    size_t nstrangers;
    uint64_t next_job;
    size_t nworkers;
    double last_commit, last_hb, last_sweep;
    double last_wtick;        /* when bwork_tick last looked at the workers */
    double *inbuf;            /* scratch for rows' inputs */
    size_t inbuf_cap;
    uint64_t rows_recorded;   /* this session, for the log */
    struct bqueue *bq;        /* replies queued per client (server/bqueue.h) */
    zap_t *zap;               /* CURVE: the ZAP handler, NULL = plain sockets */
    keys_pair curve_keys;     /* CURVE: the broker's key pair */
    uint64_t *reclaim;        /* deleted studies whose rows are still stored */
    size_t nreclaim, capreclaim;
    int vacuum;               /* free pages to hand back */
    banalysis *an;            /* the analysis thread (banalysis.c), NULL: none */
    struct bstatus *status;   /* status replies rendered once (server/bstatus.h) */
    struct bloop *loop;       /* the loop's step timer (server/bloop.h) */
    const char *step_detail;  /* what the message being handled asked (static), or NULL */
};

/* monotonic seconds and wall-clock Unix seconds */
double broker_now(void);
double broker_wall(void);

/* bclient.c: answer a client later (queued per client, server/bqueue.h) */
void broker_reply(broker_t *b, const bclient *c, proto_msg *m);
void broker_reply_error(broker_t *b, const bclient *c, const char *code, const char *msg);

/* banalysis.c: tables made off the loop, on a thread with its own store
 * connection. start: at the start of broker_run (without it, analyses run
 * on the loop); fd: poll it, then collect, which stores finished tables
 * (bstudy_done), fails studies whose analysis failed and answers clients;
 * stop: joins the thread (an analysis in hand is dropped). finish and
 * analyze hand a study over (its plan and accumulators go with it; it is
 * marked analysing), starting the thread if it is not running yet, or
 * return non-zero when it cannot run. */
int banalysis_start(broker_t *b, char *err, size_t errlen);
int banalysis_fd(const broker_t *b);
void banalysis_collect(broker_t *b);
void banalysis_stop(broker_t *b);
int banalysis_finish(broker_t *b, bstudy *s);
int banalysis_analyze(broker_t *b, bstudy *s, const bclient *client);

/* bstudy.c, brecord.c, bresume.c, breport.c */
/* the done bitmap of an active study */
#define BSTUDY_BIT(s, r) ((s)->bits[(r) >> 3] & (1u << ((r) & 7)))
#define BSTUDY_SETBIT(s, r) ((s)->bits[(r) >> 3] |= (uint8_t)(1u << ((r) & 7)))
/* shared by the four: the active state (bitmap, accumulators) allocated
 * and released, a study appended to the list, the spec limits, and the
 * model status index of a stored status name (unknown ones count as the
 * report's "unknown") */
int bstudy_activate(bstudy *s);
void bstudy_release(bstudy *s);
void bstudy_append(broker_t *b, bstudy *s);
const plan_limits *bstudy_plan_limits(broker_t *b, plan_limits *l);
int bstudy_status_index(const bstudy *s, const char *status);
bstudy *bstudy_find(broker_t *b, uint64_t id);
int bstudy_submit(broker_t *b, const char *spec, size_t len, uint64_t parent,
                  int64_t child_index, const char *group, bstudy **out, char *err,
                  size_t errlen);
int bstudy_load_all(broker_t *b, char *err, size_t errlen);
int bstudy_active(const bstudy *s);     /* queued or running */
int bstudy_has_work(const bstudy *s);   /* rows left to hand out */
/* Is the next row bstudy_take hands out one that flies alone (a row of a
 * lost job at the last isolation level, ATTEMPT_*)? */
int bstudy_next_alone(const bstudy *s);
/* Take up to max rows to fly (re-queued first); rows[] increasing. */
size_t bstudy_take(bstudy *s, size_t max, uint64_t *rows, uint32_t *attempts);
/* Record the outcomes of rows[n] (increasing; out n x nout; status and
 * reason NULL or n entries, NULL = normal): rows already stored are
 * skipped, each run of new consecutive rows is one store chunk. Returns
 * the number of new rows, or <0 on a store error (the study fails). */
int bstudy_record_block(broker_t *b, bstudy *s, const uint64_t *rows, size_t n,
                        char *const *status, char *const *reason, const double *out,
                        size_t nout);
/* One row; 1 new, 0 duplicate/ignored, <0 store error. */
int bstudy_record(broker_t *b, bstudy *s, uint64_t row, const char *status,
                  const char *reason, const double *out);
/* A row's attempts word: the low byte is its isolation level (0 fresh; a
 * row of a lost job comes back one level up, and rows of level L fly in
 * jobs of at most ATTEMPT_JOB_ROWS(L) rows: 64, 16, 4, then 1; a row of a
 * lost one-row job goes to the last level at once), the rest counts the
 * times it was lost while flying alone (bjob.alone). */
#define ATTEMPT_LEVEL(a) ((a) & 0xffu)
#define ATTEMPT_CHARGED(a) ((a) >> 8)
#define ATTEMPT_MAKE(level, charged) (((uint32_t)(charged) << 8) | ((level) & 0xffu))
#define ATTEMPT_JOB_ROWS(level) ((level) >= 4 ? 1u : 64u >> (2 * ((level) - 1)))

/* Put rows back (a lost job); rows lost alone max_attempts times fail. */
void bstudy_requeue(broker_t *b, bstudy *s, uint64_t row, uint32_t attempts);
/* Done when every row has an outcome: finish (analysis) or hand to the driver. */
void bstudy_check_done(broker_t *b, bstudy *s);
void bstudy_fail(broker_t *b, bstudy *s, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
int bstudy_cancel(broker_t *b, bstudy *s, const char *why);
void bstudy_info(broker_t *b, const bstudy *s, proto_study *info);
/* Write dirty records and commit; studies with uncommitted rows fail if
 * the commit fails. */
void bstudy_commit(broker_t *b);
/* The same, returning TS_OK or the store's error (in err). */
int bstudy_commit_err(broker_t *b, char *err, size_t errlen);
/* The open batch was rolled back (a failed commit or write): every study
 * that had rows in it no longer counts them and fails with err, after
 * BSTUDY_STORE_LOST (the study whose write failed gets the same words). */
#define BSTUDY_STORE_LOST "the store failed while recording its results: "
void bstudy_batch_lost(broker_t *b, const char *err);
/* Tables of a finished study as cJSON (new; NULL if none). */
cJSON *bstudy_tables(broker_t *b, const bstudy *s);
/* The same, telling "none stored" (TS_OK, *out NULL) from tables that
 * cannot be read (a store error, text that is not JSON: TS_EIO with a
 * message naming the study). */
int bstudy_tables_read(broker_t *b, const bstudy *s, cJSON **out, char *err, size_t errlen);
/* The analysis library's report of a study whose rows are all stored
 * (core/report.h report_build, rows read back from the store). */
int bstudy_report(broker_t *b, bstudy *s, cJSON **out, char *err, size_t errlen);
/* Finish with these tables (taken; NULL: the analysis library's, made
 * on the analysis thread when there is one, else here) and wake the
 * parent's driver. */
void bstudy_finish(broker_t *b, bstudy *s, cJSON *tables);
/* Done: store tables (JSON text; NULL: none), mark done, commit, wake the
 * parent (what bstudy_finish ends with). */
void bstudy_done(broker_t *b, bstudy *s, const char *tables);
/* Free the parsed specs of studies that ended (a finished study needs
 * only its record and stored rows; a request that needs its spec parses
 * it again). Called from the loop, where no driver is on the stack. */
void bstudy_release_plans(broker_t *b);
void bstudy_free_all(broker_t *b);
/* Unlink s from the broker's list and free it (no job may point at it). */
void bstudy_remove(broker_t *b, bstudy *s);

/* bmaint.c: ended studies - analysed from their stored rows, deleted with
 * their rows, and the space handed back a slice at a time. */
/* analyze: TS_OK with the client answered now, 1 when the analysis thread
 * answers it later, or an error (nothing answered). */
int bmaint_analyze(broker_t *b, bstudy *s, const bclient *client, char *err, size_t errlen);
int bmaint_delete(broker_t *b, bstudy *s, char *err, size_t errlen);
/* One slice of reclaiming (a few chunks, a few pages); 1 if more is left. */
int bmaint_step(broker_t *b);
/* At start: the rows of studies deleted before a stop are reclaimed too. */
void bmaint_resume(broker_t *b);

/* bclient.c: a request from the clients or admin socket (b->reply_sock),
 * fd: its connection's descriptor (ZMQ_SRCFD, taken as a bauth_conn only
 * to cut it off); an error reply (req: the request's tag, "" if unknown;
 * code: invalid, limit, io, unknown, internal). */
void bclient_on_message(broker_t *b, const unsigned char *id, size_t idlen, int empty,
                        const void *body, size_t len, int fd);
void bclient_reply_error(broker_t *b, const unsigned char *id, size_t idlen, int empty,
                         const char *req, const char *code, const char *msg);

/* bwork.c (its jobs: bjob.c) */
/* A message from the worker socket: the header frame body[len] and ndata
 * frames after it (a result has one, data[dlen]; proto_decode_msg refuses
 * any other count); key: the CURVE key it came with (NULL with CURVE
 * off), conn: its connection. */
void bwork_on_message(broker_t *b, const unsigned char *id, size_t idlen,
                      const void *body, size_t len, const void *data, size_t dlen, int ndata,
                      const char *key, const bauth_conn *conn);
/* Cut off every worker whose key is no longer on the workers' allow-list
 * (connection shut down, jobs re-queued uncharged). */
void bwork_revoke(broker_t *b);
/* A message came from a peer whose key is not allowed (any more): cut its
 * connection; if it was a worker, remove it. */
void bwork_refuse_key(broker_t *b, const unsigned char *id, size_t idlen,
                      const bauth_conn *conn);
void bwork_dispatch(broker_t *b);
void bwork_tick(broker_t *b);          /* heartbeats, lost workers, job leases */
void bwork_disconnect_all(broker_t *b, const char *why);
void bwork_free_all(broker_t *b);
/* Connected workers that fly model m (announced with the broker's digest);
 * *other (may be NULL) gets those that announced it with another digest
 * and were refused for it, *other_digest (may be NULL) one such digest. */
size_t bwork_serving(const broker_t *b, const model_t *m, size_t *other,
                     const char **other_digest);
/* Send [id][body] on a ROUTER socket; 0, or -1 (peer gone / HWM). */
int broker_send(void *sock, const unsigned char *id, size_t idlen, int empty,
                const char *body, size_t len);

#endif
