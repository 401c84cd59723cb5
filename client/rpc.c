/* rpc.c - see rpc.h. */
#include "client/rpc.h"
#include "proto/curve.h"
#include "proto/epcheck.h"
#include "proto/zmon.h"

#include "client/commands.h"
#include "base/err.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <zmq.h>

struct rpc {
    void *ctx;
    void *sock;
    void *mon;             /* PAIR: the socket's connection and handshake events */
    int timeout_ms;
    unsigned long seq;
    proto_limits limits;
    char endpoint[256];
    int curve;             /* this client uses CURVE (TSIMOA_KEY, TSIMOA_BROKER_KEY) */
    /* what the monitor saw */
    zmon_counts ev;
};

#define MON_EVENTS (ZMQ_EVENT_CONNECTED | ZMQ_EVENT_HANDSHAKE_SUCCEEDED |              \
                    ZMQ_EVENT_HANDSHAKE_FAILED_AUTH | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL | \
                    ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL | ZMQ_EVENT_DISCONNECTED)

/* The broker did not take or answer the request (what: "answer", "take the
 * request"): the message says why when the connection's events tell it
 * (a key the broker refused, a CURVE mismatch), and that authentication may
 * be the cause when CURVE is on. Returns TS_EIO. */
static int s_unanswered(rpc_t *r, const char *what, char *err, size_t errlen)
{
    zmon_drain(r->mon, &r->ev);
    if (r->ev.failed_auth)
        return ts_err(err, errlen, TS_EIO,
                      "the broker at %s refused this client's CURVE key (ZAP status %u): put the "
                      "public key of TSIMOA_KEY's file on the broker's curve_allow_clients list",
                      r->endpoint, r->ev.auth_status);
    if (r->ev.failed_proto && r->ev.proto_error == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH)
        return ts_err(err, errlen, TS_EIO,
                      r->curve ? "the broker at %s does not use CURVE but this client does "
                                 "(unset TSIMOA_KEY and TSIMOA_BROKER_KEY, or give the broker its "
                                 "curve_secret_key)"
                               : "the broker at %s requires CURVE authentication: set TSIMOA_KEY "
                                 "(this client's .key file, on its curve_allow_clients list) and "
                                 "TSIMOA_BROKER_KEY (the broker's .pub file)",
                      r->endpoint);
    /* something else listens there (a web server waiting for its request
     * line, another program), or a broker process that is stopped: the
     * kernel took the connection, nobody greeted */
    if (!r->curve && r->ev.connected && !r->ev.handshakes && !r->ev.disconnected && !r->ev.failed_proto &&
        !r->ev.failed_other) {
        /* a short --timeout can end before a far broker's greeting */
        char short_hint[96] = "";
        if (r->timeout_ms < RPC_DEFAULT_TIMEOUT_MS)
            snprintf(short_hint, sizeof short_hint,
                     ", or --timeout %d is too short for it (the default is %d)", r->timeout_ms,
                     RPC_DEFAULT_TIMEOUT_MS);
        return ts_err(err, errlen, TS_EIO,
                      "the peer at %s took the connection but no ZeroMQ handshake completed "
                      "within %d ms: it is not a tsimoa broker, or the broker is stopped or hung%s; "
                      "check --broker: the broker logs its clients endpoint at start and writes "
                      "it to its endpoints file",
                      r->endpoint, r->timeout_ms, short_hint);
    }
    /* connected and closed again and again: a broker at its connection
     * cap, or a program that is not a broker and hangs up (the two look
     * the same from here: neither completes the handshake) */
    if (r->ev.disconnected >= 2 && r->ev.connected >= 2 && !r->ev.failed_proto &&
        !(r->curve && r->ev.failed_other))
        return ts_err(err, errlen, TS_EIO,
                      "the peer at %s took the connection and closed it again, %d times, "
                      "without answering within %d ms: if it is a tsimoa broker, its endpoint "
                      "may be full (the broker logs \"endpoint ... is full\"; see "
                      "max_client_connections), and on the broker's host its admin endpoint "
                      "(ipc://STORE.admin) still answers; otherwise it is not a tsimoa broker: "
                      "check --broker",
                      r->endpoint, r->ev.disconnected, r->timeout_ms);
    if (r->curve && (r->ev.failed_proto || r->ev.failed_other))
        return ts_err(err, errlen, TS_EIO,
                      "the CURVE handshake with the broker at %s failed: is TSIMOA_BROKER_KEY "
                      "the broker's public key, and TSIMOA_KEY's public key on its "
                      "curve_allow_clients list?", r->endpoint);
    if (r->curve && r->ev.connected && !r->ev.handshakes)
        return ts_err(err, errlen, TS_EIO,
                      "the broker at %s took the connection but did not %s within %d ms and no "
                      "CURVE handshake completed: authentication is the likely cause (is "
                      "TSIMOA_BROKER_KEY the broker's public key, and TSIMOA_KEY's public key on "
                      "its curve_allow_clients list?)", r->endpoint, what, r->timeout_ms);
    if (r->curve && r->mon && !r->ev.connected)
        return ts_err(err, errlen, TS_EIO,
                      "the broker at %s did not %s within %d ms: no connection could be made "
                      "(is tsimoa-broker running there? see --broker and --timeout)",
                      r->endpoint, what, r->timeout_ms);
    if (r->curve)
        return ts_err(err, errlen, TS_EIO,
                      "the broker at %s did not %s within %d ms (is tsimoa-broker running there? "
                      "see --broker and --timeout; CURVE is on, so authentication may be the "
                      "cause: TSIMOA_KEY's public key must be on the broker's curve_allow_clients "
                      "list and TSIMOA_BROKER_KEY must be the broker's public key)",
                      r->endpoint, what, r->timeout_ms);
    return ts_err(err, errlen, TS_EIO,
                  "the broker at %s did not %s within %d ms (is tsimoa-broker running there? see "
                  "--broker and --timeout)", r->endpoint, what, r->timeout_ms);
}

static long long s_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

rpc_t *rpc_new(const char *endpoint, int timeout_ms, char *err, size_t errlen)
{
    rpc_t *r;
    int linger = 0;
    int64_t maxmsg = PROTO_MAX_MSG_BYTES;

    if (!endpoint || !strstr(endpoint, "://") || strlen(endpoint) >= sizeof r->endpoint) {
        ts_err(err, errlen, TS_EINVAL,
               "'%s' is not a broker endpoint (use --broker tcp://HOST:PORT)",
               endpoint ? endpoint : "");
        return NULL;
    }
    /* libzmq connects to tcp://[::1:5555 without a word, and never
     * reaches it */
    const char *bad = epcheck_host_problem(endpoint);
    if (bad) {
        ts_err(err, errlen, TS_EINVAL, "cannot use broker endpoint '%s': %s", endpoint, bad);
        return NULL;
    }
    r = calloc(1, sizeof *r);
    if (!r) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        return NULL;
    }
    snprintf(r->endpoint, sizeof r->endpoint, "%s", endpoint);
    r->timeout_ms = timeout_ms;
    r->seq = (unsigned long)getpid() << 16;
    proto_limits_default(&r->limits);
    r->limits.max_msg = PROTO_MAX_MSG_BYTES;
    r->ctx = zmq_ctx_new();
    if (r->ctx)
        r->sock = zmq_socket(r->ctx, ZMQ_DEALER);
    if (!r->sock) {
        ts_err(err, errlen, TS_EIO, "ZeroMQ: %s", zmq_strerror(errno));
        rpc_destroy(&r);
        return NULL;
    }
    zmq_setsockopt(r->sock, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(r->sock, ZMQ_MAXMSGSIZE, &maxmsg, sizeof maxmsg);
    if (strstr(endpoint, "://[")) { /* an IPv6 address: tcp://[::1]:5555 */
        int one = 1;
        zmq_setsockopt(r->sock, ZMQ_IPV6, &one, sizeof one);
    }
    /* CURVE: key file paths from the environment (never the keys themselves) */
    if (curve_setup_client_files(r->sock, getenv("TSIMOA_KEY"), getenv("TSIMOA_BROKER_KEY"), err,
                                 errlen) != 0) {
        rpc_destroy(&r);
        return NULL;
    }
    r->curve = (getenv("TSIMOA_KEY") && *getenv("TSIMOA_KEY")) ||
               (getenv("TSIMOA_BROKER_KEY") && *getenv("TSIMOA_BROKER_KEY"));
    /* the connection's events, to say why a broker did not answer; without
     * a monitor the message is only less precise */
    char mon_ep[64];
    snprintf(mon_ep, sizeof mon_ep, "inproc://tsimoa-rpc-monitor-%p", (void *)r);
    r->mon = zmon_open(r->ctx, r->sock, mon_ep, MON_EVENTS);
    if (!epcheck_port_ok(endpoint)) {
        ts_err(err, errlen, TS_EINVAL,
               "cannot use broker endpoint '%s': its port is not a number from 1 to 65535 (use "
               "tcp://HOST:PORT, e.g. tcp://127.0.0.1:5555)",
               endpoint);
        rpc_destroy(&r);
        return NULL;
    }
    if (zmq_connect(r->sock, endpoint) != 0) {
        ts_err(err, errlen, TS_EINVAL, "cannot use broker endpoint '%s': %s (use tcp://HOST:PORT)",
               endpoint, zmq_strerror(errno));
        rpc_destroy(&r);
        return NULL;
    }
    return r;
}

void rpc_destroy(rpc_t **rp)
{
    if (!rp || !*rp)
        return;
    rpc_t *r = *rp;
    zmon_close(r->mon, r->sock);
    if (r->sock)
        zmq_close(r->sock);
    if (r->ctx)
        zmq_ctx_term(r->ctx);
    free(r);
    *rp = NULL;
}

const char *rpc_endpoint(const rpc_t *r) { return r->endpoint; }

/* Send req with a fresh tag; the deadline for its answer in *deadline. */
static int s_send(rpc_t *r, proto_msg *req, long long *deadline, char *err, size_t errlen)
{
    char *buf = NULL;
    size_t len = 0;
    int rc;

    snprintf(req->req, sizeof req->req, "%lx", ++r->seq);
    rc = proto_encode(req, &buf, &len, err, errlen);
    if (rc != TS_OK)
        return rc;
    *deadline = s_ms() + r->timeout_ms;
    for (;;) {
        int timeout = (int)(*deadline - s_ms());
        if (timeout < 0)
            timeout = 0;
        zmq_setsockopt(r->sock, ZMQ_SNDTIMEO, &timeout, sizeof timeout);
        if (zmq_send(r->sock, buf, len, 0) >= 0)
            break;
        if (errno == EINTR && s_ms() < *deadline)
            continue;
        free(buf);
        return s_unanswered(r, "take the request", err, errlen);
    }
    free(buf);
    return TS_OK;
}

/* Wait until the deadline for the reply tagged tag (req's tag). */
static int s_wait(rpc_t *r, const proto_msg *req, long long deadline, proto_msg *reply,
                  char *err, size_t errlen)
{
    int rc;
    proto_msg_init(reply, PROTO_NONE);
    for (;;) {
        long long left = deadline - s_ms();
        zmq_pollitem_t items[2] = { { r->sock, 0, ZMQ_POLLIN, 0 }, { r->mon, 0, ZMQ_POLLIN, 0 } };
        if (left < 0)
            left = 0;
        rc = zmq_poll(items, r->mon ? 2 : 1, (long)left);
        if (rc < 0 && errno == EINTR)
            continue;
        if (rc <= 0)
            return s_unanswered(r, "answer", err, errlen);
        if (r->mon && (items[1].revents & ZMQ_POLLIN)) {
            zmon_drain(r->mon, &r->ev);
            /* a refused key or a CURVE mismatch fails every retry the same
             * way: say so now instead of at the timeout */
            if (r->ev.failed_auth || r->ev.failed_proto)
                return s_unanswered(r, "answer", err, errlen);
        }
        if (!(items[0].revents & ZMQ_POLLIN))
            continue;
        /* the header and, for a results page, its data frame (a REQ-style
         * empty delimiter may come first); every frame of the message is
         * read, extra ones counted and refused by the decoder */
        zmq_msg_t fr[3];
        int nf = 0, extra = 0;
        zmq_msg_init(&fr[0]);
        if (zmq_msg_recv(&fr[0], r->sock, ZMQ_DONTWAIT) < 0) {
            zmq_msg_close(&fr[0]);
            continue;
        }
        nf = 1;
        while (zmq_msg_more(&fr[nf - 1])) {
            if (nf == 1 && zmq_msg_size(&fr[0]) == 0) {
                zmq_msg_close(&fr[0]); /* the empty delimiter */
                nf = 0;
            } else if (nf == 3) {
                zmq_msg_close(&fr[2]);
                nf = 2;
                extra++;
            }
            zmq_msg_init(&fr[nf]);
            if (zmq_msg_recv(&fr[nf], r->sock, 0) < 0) {
                zmq_msg_close(&fr[nf]);
                break;
            }
            nf++;
        }
        proto_msg_clear(reply);
        if (nf == 3) {
            extra++;
            zmq_msg_close(&fr[2]);
            nf = 2;
        }
        if (nf == 0)
            rc = ts_err(err, errlen, TS_EINVAL, "the broker sent a message without a header");
        else
            rc = proto_decode_msg(zmq_msg_data(&fr[0]), zmq_msg_size(&fr[0]),
                                  nf > 1 ? zmq_msg_data(&fr[1]) : NULL,
                                  nf > 1 ? zmq_msg_size(&fr[1]) : 0, nf - 1 + extra,
                                  PROTO_FROM_BROKER, &r->limits, reply, err, errlen);
        for (int k = 0; k < nf; k++)
            zmq_msg_close(&fr[k]);
        if (rc != TS_OK) {
            if (reply->req[0] && strcmp(reply->req, req->req) != 0) {
                proto_msg_clear(reply);
                continue; /* a stale reply we cannot read anyway */
            }
            return rc;
        }
        if (strcmp(reply->req, req->req) != 0) {
            /* an untagged error answers this request: the broker could not
             * read our tag (a frame over its limit, unparsable JSON) */
            if (reply->type == PROTO_ERROR && !reply->req[0])
                return TS_OK;
            proto_msg_clear(reply);
            continue; /* the late reply to an earlier request */
        }
        return TS_OK;
    }
}

int rpc_call(rpc_t *r, proto_msg *req, proto_msg *reply, char *err, size_t errlen)
{
    long long deadline;
    proto_msg_init(reply, PROTO_NONE);
    int rc = s_send(r, req, &deadline, err, errlen);
    return rc != TS_OK ? rc : s_wait(r, req, deadline, reply, err, errlen);
}

/* rpc_call's outcome as an exit code, the reason on stderr */
static int s_outcome(int rc, const char *err, const proto_msg *req, proto_type want,
                     const proto_msg *reply)
{
    if (rc == TS_EIO) {
        fprintf(stderr, "tsimoa: %s\n", err);
        return TS_EXIT_UNREACHABLE;
    }
    if (rc != TS_OK) {
        fprintf(stderr, "tsimoa: the broker's reply could not be read: %s\n", err);
        return TS_EXIT_REMOTE;
    }
    if (reply->type == want)
        return TS_EXIT_OK;
    if (reply->type == PROTO_ERROR) {
        fprintf(stderr, "tsimoa: the broker refused the %s request: %s%s%s%s\n",
                proto_type_name(req->type), reply->message, reply->code[0] ? " (" : "",
                reply->code, reply->code[0] ? ")" : "");
        return TS_EXIT_REMOTE;
    }
    if (reply->type == PROTO_UNKNOWN) {
        fprintf(stderr, "tsimoa: the broker has no study %llu (see 'tsimoa list')\n",
                (unsigned long long)(reply->study ? reply->study : req->study));
        return TS_EXIT_FAIL;
    }
    fprintf(stderr, "tsimoa: the broker answered '%s' to a %s request\n",
            proto_type_name(reply->type), proto_type_name(req->type));
    return TS_EXIT_REMOTE;
}

int rpc_request(rpc_t *r, proto_msg *req, proto_type want, proto_msg *reply)
{
    char err[TS_ERRLEN];
    int rc = rpc_call(r, req, reply, err, sizeof err);
    return s_outcome(rc, err, req, want, reply);
}

/* Grow *p (n elements of size sz) to m elements; 0 or -1. */
static int s_grow(void **p, size_t m, size_t sz)
{
    void *q = realloc(*p, (m ? m : 1) * sz);
    if (!q)
        return -1;
    *p = q;
    return 0;
}

/* Append src's rows to dst (same columns): dst's arrays grow in place
 * (realloc, large blocks are remapped rather than copied); src's strings
 * move over. */
static int s_rows_append(proto_rows *dst, proto_rows *src)
{
    size_t n0 = dst->n, n = dst->n + src->n;

    if (dst->n == 0) {
        proto_rows_clear(dst);
        *dst = *src;
        memset(src, 0, sizeof *src);
        return TS_OK;
    }
    if (src->n == 0)
        return TS_OK;
    if (dst->nin != src->nin || dst->nout != src->nout)
        return TS_EINVAL;
    if (s_grow((void **)&dst->row, n, sizeof *dst->row) ||
        (dst->nin && s_grow((void **)&dst->in, n * dst->nin, sizeof *dst->in)) ||
        (dst->nout && s_grow((void **)&dst->out, n * dst->nout, sizeof *dst->out)))
        return TS_ENOMEM;
    int had = dst->status != NULL;
    if ((had || src->status) &&
        (s_grow((void **)&dst->status, n, sizeof *dst->status) ||
         s_grow((void **)&dst->reason, n, sizeof *dst->reason)))
        return TS_ENOMEM;
    if (dst->status && !had) { /* the earlier pages had no failures */
        memset(dst->status, 0, n0 * sizeof *dst->status);
        memset(dst->reason, 0, n0 * sizeof *dst->reason);
    }
    if (dst->status && !src->status) {
        memset(dst->status + n0, 0, src->n * sizeof *dst->status);
        memset(dst->reason + n0, 0, src->n * sizeof *dst->reason);
    }
    memcpy(dst->row + n0, src->row, src->n * sizeof *dst->row);
    if (dst->nin)
        memcpy(dst->in + n0 * dst->nin, src->in, src->n * src->nin * sizeof *dst->in);
    if (dst->nout)
        memcpy(dst->out + n0 * dst->nout, src->out, src->n * src->nout * sizeof *dst->out);
    if (src->status) {
        for (size_t i = 0; i < src->n; i++) {
            dst->status[n0 + i] = src->status[i];
            dst->reason[n0 + i] = src->reason[i];
            src->status[i] = src->reason[i] = NULL;
        }
    }
    dst->n = n;
    return TS_OK;
}

int rpc_results(rpc_t *r, uint64_t study, int want_rows, proto_msg *reply)
{
    proto_msg req, page;
    int rc;

    proto_msg_init(&req, PROTO_RESULTS);
    req.study = study;
    req.want_rows = want_rows;
    rc = rpc_request(r, &req, PROTO_TABLES, reply);
    while (rc == TS_EXIT_OK && want_rows && reply->next != 0) {
        req.offset = reply->next;
        rc = rpc_request(r, &req, PROTO_TABLES, &page);
        if (rc == TS_EXIT_OK) {
            if (s_rows_append(&reply->rows, &page.rows) != TS_OK) {
                fprintf(stderr, "tsimoa: the broker's pages of rows do not fit together\n");
                rc = TS_EXIT_REMOTE;
            }
            reply->next = page.next;
        }
        proto_msg_clear(&page);
    }
    proto_msg_clear(&req);
    return rc;
}

int rpc_results_each(rpc_t *r, uint64_t study, rpc_page_fn fn, void *ud)
{
    proto_msg req, page;
    char err[TS_ERRLEN];
    int rc, first = 1;
    size_t nin = 0, nout = 0;
    long long deadline;

    /* One page ahead: the request for page k+1 goes out as soon as page
     * k's reply names it, so the broker reads and encodes the next page
     * while this process writes the last one. Replies on the connection
     * come back in the order the requests went. */
    proto_msg_init(&req, PROTO_RESULTS);
    req.study = study;
    req.want_rows = 1;
    proto_msg_init(&page, PROTO_NONE);
    rc = s_send(r, &req, &deadline, err, sizeof err);
    if (rc != TS_OK)
        rc = s_outcome(rc, err, &req, PROTO_TABLES, &page);
    for (;;) {
        if (rc != TS_EXIT_OK)
            break;
        rc = s_wait(r, &req, deadline, &page, err, sizeof err);
        rc = s_outcome(rc, err, &req, PROTO_TABLES, &page);
        if (rc == TS_EXIT_OK && !first && page.rows.n &&
            (page.rows.nin != nin || page.rows.nout != nout)) {
            fprintf(stderr, "tsimoa: the broker's pages of rows do not fit together\n");
            rc = TS_EXIT_REMOTE;
        }
        if (rc != TS_EXIT_OK)
            break;
        uint64_t next = page.next;
        if (first) {
            nin = page.rows.nin;
            nout = page.rows.nout;
        }
        if (next) {
            req.offset = next;
            rc = s_send(r, &req, &deadline, err, sizeof err);
            if (rc != TS_OK) {
                rc = s_outcome(rc, err, &req, PROTO_TABLES, &page);
                proto_msg_clear(&page);
                break;
            }
        }
        int frc = fn(ud, &page, first);
        first = 0;
        proto_msg_clear(&page);
        if (frc != TS_EXIT_OK) {
            rc = frc;
            break;
        }
        if (!next)
            break;
    }
    proto_msg_clear(&page);
    proto_msg_clear(&req);
    return rc;
}

int rpc_parse_id(const char *cmd, const char *text, uint64_t *id)
{
    if (proto_id_parse(text, id) != TS_OK) {
        fprintf(stderr, "tsimoa %s: '%s' is not a study id (a number from 'tsimoa list')\n", cmd,
                text);
        return TS_EXIT_USAGE;
    }
    return TS_EXIT_OK;
}
