/* hostile.c - hostile-message corpus: generates malformed and hostile
 * frames for every message type, from clients and from workers, and fires
 * them at a running broker (tests/integration/hostile_*.sh).
 *
 *   hostile count  --side client|worker --per-type N [--seed S] [--spec FILE]
 *   hostile dump   --side ... --per-type N [--seed S] [--spec FILE] DIR
 *   hostile fire   --side ... --per-type N [--seed S] [--spec FILE]
 *                  [--big] --endpoint EP [--timeout MS]
 *
 * Every generated frame is one a correct broker must refuse: protocol-level
 * damage (truncated or invalid JSON, wrong types, missing and extra fields,
 * NaN/Inf, numbers of 63+ digits, deep nesting, trailing bytes, NUL and
 * invalid UTF-8, bad ids, unknown types and versions, types of the other
 * side) is checked locally with proto_decode, which must refuse it (frames
 * it happens to accept are regenerated). Submits also carry absurd studies
 * built from a valid spec (--spec): 10^12 rows, 0 or negative samples,
 * unknown factors, sigma < 0, unknown kinds and models, more factors than
 * an array has columns (each checked with study_parse, which must refuse
 * it; those it accepts are regenerated). Worker frames also include forged results
 * and rejects: well formed, some with NaN outputs, for jobs the broker
 * never gave this peer, which must be ignored; and damage to the result's
 * data frame (protocol version 3): none, two of them, short or long by
 * some bytes, an infinity among the doubles, a status byte naming no
 * status, statuses announced but no row failed, and a data frame after a
 * message that has none - each checked locally with proto_decode_msg,
 * which must refuse it. Both sides also send messages of too many frames
 * (5 parts); --big adds a 100 MB frame and a 50 MB spec. dump writes a
 * frame's data frames next to it (NAME.data, concatenated).
 *
 * fire (client side) waits for each reply (a window of 32 in flight) and
 * prints per type: sent, error replies, other replies, missing replies;
 * exit 0 only if every frame got an error reply (frames over the broker's
 * max_msg_bytes may instead be dropped with the connection, as ZMQ_MAXMSGSIZE
 * does: counted as "dropped"). Worker side: nothing is expected back but a
 * disconnect or heartbeat; it prints what came back. */
#include "base/err.h"
#include "core/study.h"
#include "proto/proto.h"
#include "tests/tools/lib/hostile_gen.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <zmq.h>

typedef struct {
    char *buf;
    size_t len;
    unsigned char *data;    /* the data frames, each dlen bytes */
    size_t dlen;
    int ndata;              /* data frames after the header (0, 1 or 2) */
} s_frame;

typedef struct {
    const char *type;
    const char *tmpl; /* a valid frame of that type */
} s_template;

#define S_DIGEST "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef"

/* The data frame of the result template: 3 rows x 2 outputs, then the
 * status bytes (row 1 failed: skipped_out). */
static size_t s_result_data(unsigned char *d)
{
    static const double out[6] = { 0, 1.5, 3, 4.5, 6, 7.5 };
    memcpy(d, out, sizeof out);
    d[48] = 0, d[49] = 1, d[50] = 0;
    return 51;
}

static const s_template s_client_tmpl[] = {
    { "submit", NULL }, /* built from --spec */
    { "status", "{\"v\":4,\"type\":\"status\",\"study\":\"1\"}" },
    { "list", "{\"v\":4,\"type\":\"list\",\"req\":\"r1\"}" },
    { "results", "{\"v\":4,\"type\":\"results\",\"study\":\"1\",\"rows\":true,\"offset\":0,\"limit\":10}" },
    { "cancel", "{\"v\":4,\"type\":\"cancel\",\"study\":\"1\"}" },
    { "ping", "{\"v\":4,\"type\":\"ping\"}" },
    /* types a client may not send */
    { "job", "{\"v\":4,\"type\":\"job\",\"job\":\"3\",\"study\":\"1\",\"digest\":\"" S_DIGEST "\",\"rows\":{\"n\":2,\"ranges\":[[1,2]]}}" },
    { "ready", "{\"v\":4,\"type\":\"ready\",\"capacity\":2,\"max_rows\":50,\"generator\":\"g\",\"models\":[{\"name\":\"lifesat\",\"digest\":\"0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef\"},{\"name\":\"sumsq6\",\"digest\":\"fedcba9876543210fedcba9876543210fedcba9876543210fedcba9876543210\"}]}" },
};

static const s_template s_worker_tmpl[] = {
    { "ready", "{\"v\":4,\"type\":\"ready\",\"capacity\":2,\"max_rows\":50,\"generator\":\"g\",\"models\":[{\"name\":\"lifesat\",\"digest\":\"0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef\"},{\"name\":\"sumsq6\",\"digest\":\"fedcba9876543210fedcba9876543210fedcba9876543210fedcba9876543210\"}]}" },
    /* with its data frame: s_result_data */
    { "result", "{\"v\":4,\"type\":\"result\",\"job\":\"3\",\"study\":\"1\",\"rows\":{\"n\":3,\"ranges\":[[5,2],[9,1]]},\"out\":[\"y\",\"z\"],\"statuses\":[\"skipped_out\"],\"reasons\":[[1,\"atmosphere exit\"]]}" },
    { "reject", "{\"v\":4,\"type\":\"reject\",\"job\":\"3\",\"study\":\"1\",\"code\":\"bad_spec\",\"message\":\"cannot parse\"}" },
    { "heartbeat", "{\"v\":4,\"type\":\"heartbeat\"}" },
    { "disconnect", "{\"v\":4,\"type\":\"disconnect\",\"message\":\"bye\"}" },
    /* types a worker may not send */
    { "job", "{\"v\":4,\"type\":\"job\",\"job\":\"3\",\"study\":\"1\",\"digest\":\"" S_DIGEST "\",\"rows\":{\"n\":2,\"ranges\":[[1,2]]}}" },
    { "submit", "{\"v\":4,\"type\":\"submit\",\"spec\":{\"name\":\"x\"}}" },
    { "status", "{\"v\":4,\"type\":\"status\",\"study\":\"1\"}" },
};

/* A well-formed result (header into out, data frame into *data) or
 * reject for a job the peer never got (forged); some results carry NaN
 * outputs. */
static void s_forged(hg_buf *out, unsigned char **data, size_t *dlen)
{
    proto_msg m;
    char *enc = NULL, err[TS_ERRLEN];
    void *dd = NULL;
    size_t el = 0, dl = 0;
    int reject = hg_below(4) == 0;

    out->len = 0;
    *data = NULL;
    *dlen = 0;
    proto_msg_init(&m, reject ? PROTO_REJECT : PROTO_RESULT);
    m.study = 1 + hg_below(5);
    m.job = 1 + hg_below(1000);
    if (reject) {
        snprintf(m.code, sizeof m.code, "%s", hg_below(2) ? "bad_spec" : "unknown_spec");
        snprintf(m.message, sizeof m.message, "forged");
    } else if (proto_rows_alloc(&m.rows, 4, 0, 2, 0) == 0) {
        uint64_t r0 = hg_below(1000);
        int nan = hg_below(2);
        for (size_t i = 0; i < 4; i++)
            m.rows.row[i] = r0 + i;
        proto_rows_set_out_name(&m.rows, 0, "lat");
        proto_rows_set_out_name(&m.rows, 1, "lon");
        for (size_t i = 0; i < 8; i++)
            m.rows.out[i] = nan && i % 3 == 0 ? NAN : 999.0;
        if (hg_below(3) == 0)
            proto_rows_set_failure(&m.rows, 2, "timeout", "forged");
    }
    if (proto_encode_msg(&m, &enc, &el, &dd, &dl, err, sizeof err) == 0) {
        hg_put(out, enc, el);
        *data = dd;
        *dlen = dl;
    }
    free(enc);
    proto_msg_clear(&m);
    if (!out->len)
        hg_puts(out, "{\"v\":4,\"type\":\"heartbeat\"}");
}

/* Damage to a frame's data frames (f holds a valid header and, for a
 * result, its data frame d[dl]). */
static void s_frame_damage(s_frame *f, const unsigned char *d, size_t dl, int result)
{
    size_t cap = dl + 64;
    f->data = calloc(cap, 1);
    if (!f->data)
        exit(1);
    memcpy(f->data, d, dl);
    f->dlen = dl;
    f->ndata = 1;
    if (!result) { /* a data frame after a message that has none */
        f->dlen = 1 + hg_below(48);
        for (size_t i = 0; i < f->dlen; i++)
            f->data[i] = (unsigned char)hg_below(256);
        return;
    }
    switch (hg_below(7)) {
    case 0: f->ndata = 0; break;                       /* no data frame */
    case 1: f->ndata = 2; break;                       /* two */
    case 2: f->dlen = hg_below(dl); break;             /* short */
    case 3: f->dlen = dl + 1 + hg_below(63); break;    /* long */
    case 4: {                                          /* an infinity */
        double inf = hg_below(2) ? INFINITY : -INFINITY;
        memcpy(f->data + 8 * hg_below(6), &inf, sizeof inf);
        break;
    }
    case 5: f->data[48 + hg_below(3)] = (unsigned char)(2 + hg_below(254)); break;
    default: memset(f->data + 48, 0, 3); break;       /* statuses, no failure */
    }
}

/* Does the study parser accept the spec of this submit frame? */
static int s_study_accepts(const char *frame, size_t len)
{
    cJSON *m = cJSON_ParseWithLength(frame, len), *sp;
    char err[TS_ERRLEN], *txt;
    study_t *st = NULL;
    int ok = 0;

    sp = m ? cJSON_GetObjectItemCaseSensitive(m, "spec") : NULL;
    txt = sp ? cJSON_PrintUnformatted(sp) : NULL;
    if (txt && study_parse(txt, strlen(txt), NULL, &st, err, sizeof err) == 0)
        ok = 1;
    study_destroy(&st);
    cJSON_free(txt);
    cJSON_Delete(m);
    return ok;
}

/* ---- the corpus --------------------------------------------------------- */

typedef struct {
    const char *type;
    s_frame *f;
    size_t n, cap;
    size_t regenerated; /* mutations proto_decode accepted, thrown away */
} s_set;

static s_frame *s_add(s_set *s, const char *p, size_t len)
{
    if (s->n == s->cap) {
        s->cap = s->cap ? s->cap * 2 : 1024;
        s->f = realloc(s->f, s->cap * sizeof *s->f);
        if (!s->f)
            exit(1);
    }
    s->f[s->n].buf = malloc(len ? len : 1);
    if (!s->f[s->n].buf)
        exit(1);
    memcpy(s->f[s->n].buf, p, len);
    s->f[s->n].len = len;
    s->f[s->n].data = NULL;
    s->f[s->n].dlen = 0;
    s->f[s->n].ndata = 0;
    return &s->f[s->n++];
}

static char *s_read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    hg_buf b = { 0 };
    char chunk[65536];
    size_t r;

    if (!f)
        return NULL;
    while ((r = fread(chunk, 1, sizeof chunk, f)) > 0)
        hg_put(&b, chunk, r);
    fclose(f);
    *len = b.len;
    return b.p ? b.p : strdup("");
}

/* Build the sets for one side. */
static size_t s_build(int client, size_t per_type, const cJSON *spec, s_set **sets_p)
{
    const s_template *tm = client ? s_client_tmpl : s_worker_tmpl;
    size_t nt = client ? sizeof s_client_tmpl / sizeof *tm : sizeof s_worker_tmpl / sizeof *tm;
    int from = client ? PROTO_FROM_CLIENT : PROTO_FROM_WORKER;
    s_set *sets = calloc(nt + 1, sizeof *sets);
    hg_buf b = { 0 };
    char err[TS_ERRLEN];
    char *submit_tmpl = NULL;

    if (client) {
        cJSON *m = cJSON_CreateObject();
        cJSON_AddNumberToObject(m, "v", 1);
        cJSON_AddStringToObject(m, "type", "submit");
        cJSON_AddItemToObject(m, "spec", spec ? cJSON_Duplicate(spec, 1) : cJSON_CreateObject());
        submit_tmpl = cJSON_PrintUnformatted(m);
        cJSON_Delete(m);
    }
    for (size_t t = 0; t < nt; t++) {
        const char *tmpl = tm[t].tmpl ? tm[t].tmpl : submit_tmpl;
        int foreign = client ? t >= 6 : t >= 5; /* a type this side may not send */
        int result = !client && strcmp(tm[t].type, "result") == 0;
        unsigned char rd[64];
        size_t rdl = s_result_data(rd);
        sets[t].type = tm[t].type;
        if (foreign) {
            /* the valid frame itself must be refused, then mutations */
            s_add(&sets[t], tmpl, strlen(tmpl));
        }
        if (!client && !foreign && !result) {
            /* the valid frame with a data frame it may not have */
            s_frame *f = s_add(&sets[t], tmpl, strlen(tmpl));
            s_frame_damage(f, rd, rdl, 0);
        }
        while (sets[t].n < per_type) {
            proto_msg m;
            int rc;
            if (client && t == 0 && spec && hg_below(3) == 0) {
                /* passes the protocol; the study parser (default limits) must
                 * refuse it, or it is regenerated */
                hg_absurd(spec, &b);
                if (s_study_accepts(b.p, b.len)) {
                    sets[t].regenerated++;
                    continue;
                }
                s_add(&sets[t], b.p, b.len);
                continue;
            }
            if (result && hg_below(5) == 0) {
                /* well formed, but for a job this peer never got */
                unsigned char *fd;
                size_t fdl;
                s_forged(&b, &fd, &fdl);
                s_frame *f = s_add(&sets[t], b.p, b.len);
                f->data = fd;
                f->dlen = fdl;
                f->ndata = fd != NULL;
                continue;
            }
            s_frame tf = { 0 };
            if (result && hg_below(3) == 0) {
                /* the header intact, its data frame damaged */
                b.len = 0;
                hg_puts(&b, tmpl);
                s_frame_damage(&tf, rd, rdl, 1);
            } else {
                hg_mutate(tmpl, &b);
                if (result) {
                    tf.data = malloc(rdl);
                    memcpy(tf.data, rd, rdl);
                    tf.dlen = rdl;
                    tf.ndata = 1;
                }
            }
            rc = proto_decode_msg(b.p ? b.p : "", b.len, tf.data, tf.dlen, tf.ndata, from, NULL,
                                  &m, err, sizeof err);
            proto_msg_clear(&m);
            if (rc == 0 && !foreign) {
                sets[t].regenerated++;
                free(tf.data);
                continue;
            }
            s_frame *f = s_add(&sets[t], b.p ? b.p : "", b.len);
            f->data = tf.data;
            f->dlen = tf.dlen;
            f->ndata = tf.ndata;
        }
    }
    free(b.p);
    cJSON_free(submit_tmpl);
    *sets_p = sets;
    return nt;
}

/* ---- firing ------------------------------------------------------------- */

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void *s_dealer(void *ctx, const char *ep)
{
    void *d = zmq_socket(ctx, ZMQ_DEALER);
    int linger = 0, hwm = 100000;
    zmq_setsockopt(d, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(d, ZMQ_SNDHWM, &hwm, sizeof hwm);
    zmq_setsockopt(d, ZMQ_RCVHWM, &hwm, sizeof hwm);
    if (zmq_connect(d, ep) != 0) {
        fprintf(stderr, "hostile: cannot connect to %s: %s\n", ep, zmq_strerror(errno));
        exit(2);
    }
    return d;
}

/* Receive one reply (all parts); returns its proto type, PROTO_NONE for
 * an undecodable one, -1 on timeout. */
static int s_recv_reply(void *d, int timeout_ms)
{
    zmq_pollitem_t it = { d, 0, ZMQ_POLLIN, 0 };
    zmq_msg_t msg;
    int more = 1, type = PROTO_NONE;
    size_t ml = sizeof more;

    if (zmq_poll(&it, 1, timeout_ms) <= 0)
        return -1;
    while (more) {
        zmq_msg_init(&msg);
        if (zmq_msg_recv(&msg, d, 0) < 0) {
            zmq_msg_close(&msg);
            return -1;
        }
        if (zmq_msg_size(&msg) > 0) {
            proto_msg m;
            char err[TS_ERRLEN];
            if (proto_decode(zmq_msg_data(&msg), zmq_msg_size(&msg), PROTO_FROM_BROKER, NULL, &m,
                             err, sizeof err) == 0)
                type = m.type;
            proto_msg_clear(&m);
        }
        zmq_msg_close(&msg);
        zmq_getsockopt(d, ZMQ_RCVMORE, &more, &ml);
    }
    return type;
}

typedef struct {
    size_t sent, errors, other, missing, dropped;
} s_tally;

static int s_fire_client(void *ctx, const char *ep, s_set *sets, size_t nt, int big,
                         const cJSON *spec, int timeout_ms)
{
    void *d = s_dealer(ctx, ep);
    int bad = 0;
    s_tally all = { 0 };

    for (size_t t = 0; t < nt; t++) {
        s_tally ty = { 0 };
        size_t next = 0, inflight = 0;
        while (next < sets[t].n || inflight) {
            while (next < sets[t].n && inflight < 32) {
                if (zmq_send(d, sets[t].f[next].buf, sets[t].f[next].len, 0) < 0)
                    break;
                next++;
                inflight++;
                ty.sent++;
            }
            int r = s_recv_reply(d, timeout_ms);
            if (r < 0) {
                ty.missing += inflight;
                inflight = 0;
                /* a new socket: the old one may have been dropped */
                zmq_close(d);
                d = s_dealer(ctx, ep);
                continue;
            }
            inflight--;
            if (r == PROTO_ERROR)
                ty.errors++;
            else
                ty.other++;
        }
        printf("hostile client %-8s sent %zu error %zu other %zu missing %zu (regenerated %zu benign)\n",
               sets[t].type, ty.sent, ty.errors, ty.other, ty.missing, sets[t].regenerated);
        all.sent += ty.sent;
        all.errors += ty.errors;
        all.other += ty.other;
        all.missing += ty.missing;
    }
    {
        /* too many frames: answered */
        for (int k = 0; k < 10; k++) {
            const char *p = "{\"v\":4,\"type\":\"ping\"}";
            for (int i = 0; i < 5; i++)
                zmq_send(d, p, strlen(p), i < 4 ? ZMQ_SNDMORE : 0);
            int r = s_recv_reply(d, timeout_ms);
            all.sent++;
            if (r == PROTO_ERROR)
                all.errors++;
            else if (r < 0)
                all.missing++;
            else
                all.other++;
            printf("hostile client 5-frame message: %s\n",
                   r == PROTO_ERROR ? "error reply" : r < 0 ? "no reply" : "other reply");
        }
    }
    if (big) {
        /* a 50 MB spec and a 100 MB frame: an error, or dropped with the
         * connection when over max_msg_bytes */
        for (int k = 0; k < 2; k++) {
            size_t sz = k == 0 ? (50u << 20) : (100u << 20);
            hg_buf b = { 0 };
            void *d2 = s_dealer(ctx, ep);
            if (k == 0) {
                char *sp = spec ? cJSON_PrintUnformatted(spec) : strdup("{}");
                hg_puts(&b, "{\"v\":4,\"type\":\"submit\",\"spec\":");
                /* pad inside the spec: {"pad":"xxxx...",<spec members>} */
                hg_puts(&b, "{\"pad\":\"");
                char *pad = malloc(sz);
                memset(pad, 'x', sz);
                hg_put(&b, pad, sz);
                free(pad);
                hg_puts(&b, "\"");
                if (sp && strlen(sp) > 2) {
                    hg_puts(&b, ",");
                    hg_put(&b, sp + 1, strlen(sp) - 1);
                } else {
                    hg_puts(&b, "}");
                }
                hg_puts(&b, "}");
                cJSON_free(sp);
            } else {
                char *pad = malloc(sz);
                memset(pad, '[', sz);
                hg_put(&b, pad, sz);
                free(pad);
            }
            double t0 = s_now();
            zmq_send(d2, b.p, b.len, 0);
            int r = s_recv_reply(d2, timeout_ms);
            all.sent++;
            if (r == PROTO_ERROR)
                all.errors++;
            else if (r < 0)
                all.dropped++;
            else
                all.other++;
            printf("hostile client %zu MB frame: %s after %.2f s\n", sz >> 20,
                   r == PROTO_ERROR ? "error reply" : r < 0 ? "dropped (no reply)" : "other reply",
                   s_now() - t0);
            free(b.p);
            zmq_close(d2);
        }
    }
    zmq_close(d);
    printf("hostile client total sent %zu error %zu other %zu missing %zu dropped %zu\n", all.sent,
           all.errors, all.other, all.missing, all.dropped);
    bad = all.other || all.missing;
    return bad ? 1 : 0;
}

static int s_fire_worker(void *ctx, const char *ep, s_set *sets, size_t nt, int big)
{
    size_t back[PROTO_NTYPES + 1] = { 0 }, sent = 0;

    for (size_t t = 0; t < nt; t++) {
        void *d = s_dealer(ctx, ep); /* a fresh peer per type */
        for (size_t i = 0; i < sets[t].n; i++) {
            const s_frame *f = &sets[t].f[i];
            zmq_send(d, f->buf, f->len, f->ndata ? ZMQ_SNDMORE : 0);
            for (int k = 0; k < f->ndata; k++)
                zmq_send(d, f->data, f->dlen, k + 1 < f->ndata ? ZMQ_SNDMORE : 0);
            sent++;
            if ((i & 255) == 0) {
                int r;
                while ((r = s_recv_reply(d, 0)) >= 0)
                    back[r]++;
            }
        }
        double t0 = s_now();
        int r;
        while (s_now() - t0 < 0.2 && (r = s_recv_reply(d, 50)) != -2)
            if (r >= 0)
                back[r]++;
        printf("hostile worker %-10s sent %zu\n", sets[t].type, sets[t].n);
        zmq_close(d);
    }
    {
        void *d = s_dealer(ctx, ep);
        const char *p = "{\"v\":4,\"type\":\"heartbeat\"}";
        for (int k = 0; k < 10; k++)
            for (int i = 0; i < 5; i++)
                zmq_send(d, p, strlen(p), i < 4 ? ZMQ_SNDMORE : 0);
        sent += 10;
        if (big) {
            size_t sz = 100u << 20;
            char *pad = malloc(sz);
            memset(pad, '{', sz);
            zmq_send(d, pad, sz, 0);
            free(pad);
            sent++;
        }
        s_recv_reply(d, 1000);
        zmq_close(d);
        printf("hostile worker 10 5-frame messages%s sent\n", big ? " and a 100 MB frame" : "");
    }
    printf("hostile worker total sent %zu; came back:", sent);
    for (int t = 1; t < PROTO_NTYPES; t++)
        if (back[t])
            printf(" %s %zu", proto_type_name((proto_type)t), back[t]);
    if (back[PROTO_NONE])
        printf(" undecodable %zu", back[PROTO_NONE]);
    printf("\n");
    /* a job sent to a peer that never said ready would be a broker bug */
    return back[PROTO_JOB] ? 1 : 0;
}

static void s_usage(FILE *f)
{
    fprintf(f, "usage: hostile count|dump DIR|fire --side client|worker --per-type N [--seed S]\n"
               "               [--spec FILE] [--big] [--endpoint EP] [--timeout MS]\n");
}

int main(int argc, char **argv)
{
    const char *mode = NULL, *side = "client", *spec_path = NULL, *ep = NULL, *dir = NULL;
    size_t per_type = 10000;
    int big = 0, timeout_ms = 3000, rc = 0;
    cJSON *spec = NULL;
    s_set *sets;
    size_t nt, total = 0;

    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--side") && i + 1 < argc)
            side = argv[++i];
        else if (!strcmp(argv[i], "--per-type") && i + 1 < argc)
            per_type = strtoul(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--seed") && i + 1 < argc)
            hg_rng = strtoull(argv[++i], NULL, 10) * 2654435761ULL + 1;
        else if (!strcmp(argv[i], "--spec") && i + 1 < argc)
            spec_path = argv[++i];
        else if (!strcmp(argv[i], "--endpoint") && i + 1 < argc)
            ep = argv[++i];
        else if (!strcmp(argv[i], "--timeout") && i + 1 < argc)
            timeout_ms = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--big"))
            big = 1;
        else if (!strcmp(argv[i], "--help")) {
            s_usage(stdout);
            return 0;
        } else if (!mode)
            mode = argv[i];
        else if (!dir)
            dir = argv[i];
        else {
            s_usage(stderr);
            return 2;
        }
    }
    if (!mode || (strcmp(side, "client") && strcmp(side, "worker"))) {
        s_usage(stderr);
        return 2;
    }
    if (spec_path) {
        size_t len = 0;
        char *txt = s_read_file(spec_path, &len);
        spec = txt ? cJSON_ParseWithLength(txt, len) : NULL;
        free(txt);
        if (!spec) {
            fprintf(stderr, "hostile: cannot read a JSON spec from %s\n", spec_path);
            return 2;
        }
    }
    nt = s_build(!strcmp(side, "client"), per_type, spec, &sets);
    for (size_t t = 0; t < nt; t++)
        total += sets[t].n;
    if (!strcmp(mode, "count")) {
        for (size_t t = 0; t < nt; t++)
            printf("hostile %s %-10s %zu frames (%zu benign mutations regenerated)\n", side,
                   sets[t].type, sets[t].n, sets[t].regenerated);
        printf("hostile %s total %zu frames\n", side, total);
    } else if (!strcmp(mode, "dump") && dir) {
        mkdir(dir, 0755);
        for (size_t t = 0; t < nt; t++)
            for (size_t i = 0; i < sets[t].n; i++) {
                char path[4096];
                snprintf(path, sizeof path, "%s/%s-%s-%06zu", dir, side, sets[t].type, i);
                FILE *f = fopen(path, "wb");
                if (f) {
                    fwrite(sets[t].f[i].buf, 1, sets[t].f[i].len, f);
                    fclose(f);
                }
                if (sets[t].f[i].ndata) {
                    snprintf(path, sizeof path, "%s/%s-%s-%06zu.data", dir, side, sets[t].type, i);
                    if ((f = fopen(path, "wb"))) {
                        for (int k = 0; k < sets[t].f[i].ndata; k++)
                            fwrite(sets[t].f[i].data, 1, sets[t].f[i].dlen, f);
                        fclose(f);
                    }
                }
            }
        printf("hostile %s: %zu frames in %s\n", side, total, dir);
    } else if (!strcmp(mode, "fire") && ep) {
        void *ctx = zmq_ctx_new();
        rc = !strcmp(side, "client") ? s_fire_client(ctx, ep, sets, nt, big, spec, timeout_ms)
                                     : s_fire_worker(ctx, ep, sets, nt, big);
        zmq_ctx_term(ctx);
    } else {
        s_usage(stderr);
        rc = 2;
    }
    for (size_t t = 0; t < nt; t++) {
        for (size_t i = 0; i < sets[t].n; i++) {
            free(sets[t].f[i].buf);
            free(sets[t].f[i].data);
        }
        free(sets[t].f);
    }
    free(sets);
    cJSON_Delete(spec);
    return rc;
}

