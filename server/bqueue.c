/* bqueue.c - see bqueue.h. Clients are kept in a hash table by identity;
 * an entry lives while bytes are queued for it or it was heard from in
 * the last minute, and is freed by a later lookup's sweep otherwise. */
#include "server/bqueue.h"

#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <zmq.h>

#define BQ_BUCKETS 1024

typedef struct bqpeer {
    unsigned char id[256];
    size_t idlen;
    atomic_size_t queued;
    int over;                 /* over its bound (logged once) */
    time_t last;
    struct bqpeer *next;
} bqpeer;

struct bqueue {
    bqpeer *bucket[BQ_BUCKETS];
    atomic_size_t total;
    size_t per_client, all;
    size_t sweep;             /* next bucket to sweep */
};

typedef struct {
    bqueue_t *q;
    bqpeer *p;
    size_t len;
} bqmsg;

bqueue_t *bqueue_new(size_t per_client, size_t total)
{
    bqueue_t *q = calloc(1, sizeof *q);
    if (!q)
        return NULL;
    q->per_client = per_client;
    q->all = total;
    atomic_init(&q->total, 0);
    return q;
}

void bqueue_destroy(bqueue_t **qp)
{
    if (!qp || !*qp)
        return;
    for (size_t i = 0; i < BQ_BUCKETS; i++)
        for (bqpeer *p = (*qp)->bucket[i], *n; p; p = n) {
            n = p->next;
            free(p);
        }
    free(*qp);
    *qp = NULL;
}

static size_t s_hash(const unsigned char *id, size_t idlen)
{
    uint64_t h = 1469598103934665603ULL; /* FNV-1a */
    for (size_t i = 0; i < idlen; i++)
        h = (h ^ id[i]) * 1099511628211ULL;
    return (size_t)(h % BQ_BUCKETS);
}

/* Free one bucket's idle entries (nothing queued, silent for a minute). */
static void s_sweep(bqueue_t *q, time_t now)
{
    size_t i = q->sweep++ % BQ_BUCKETS;
    for (bqpeer **pp = &q->bucket[i]; *pp;) {
        bqpeer *p = *pp;
        if (atomic_load(&p->queued) == 0 && now - p->last > 60) {
            *pp = p->next;
            free(p);
        } else
            pp = &p->next;
    }
}

static bqpeer *s_peer(bqueue_t *q, const unsigned char *id, size_t idlen, int create)
{
    time_t now = time(NULL);
    s_sweep(q, now);
    size_t h = s_hash(id, idlen);
    for (bqpeer *p = q->bucket[h]; p; p = p->next)
        if (p->idlen == idlen && memcmp(p->id, id, idlen) == 0) {
            p->last = now;
            return p;
        }
    if (!create || idlen > sizeof ((bqpeer *)0)->id)
        return NULL;
    bqpeer *p = calloc(1, sizeof *p);
    if (!p)
        return NULL;
    memcpy(p->id, id, idlen);
    p->idlen = idlen;
    atomic_init(&p->queued, 0);
    p->last = now;
    p->next = q->bucket[h];
    q->bucket[h] = p;
    return p;
}

/* ZeroMQ's I/O thread (or ours): the reply was written or dropped. */
static void s_done(void *data, void *hint)
{
    bqmsg *m = hint;
    free(data);
    atomic_fetch_sub(&m->q->total, m->len);
    atomic_fetch_sub(&m->p->queued, m->len); /* the last touch of the peer */
    free(m);
}

/* Send buf (taken) as one frame of a reply to p, counted until ZeroMQ
 * has written or dropped it; more: ZMQ_SNDMORE or 0. */
static int s_send_owned(bqueue_t *q, bqpeer *p, void *sock, char *buf, size_t len, int more)
{
    bqmsg *h = malloc(sizeof *h);
    if (!h) {
        free(buf);
        return -1;
    }
    h->q = q;
    h->p = p;
    h->len = len;
    atomic_fetch_add(&p->queued, len);
    atomic_fetch_add(&q->total, len);
    zmq_msg_t m;
    if (zmq_msg_init_data(&m, buf, len, s_done, h) != 0) {
        s_done(buf, h);
        return -1;
    }
    if (zmq_msg_send(&m, sock, more | ZMQ_DONTWAIT) < 0) {
        zmq_msg_close(&m); /* calls s_done */
        return -1;
    }
    return 0;
}

int bqueue_send_data(bqueue_t *q, void *sock, const unsigned char *id, size_t idlen, int empty,
                     char *buf, size_t len, char *data, size_t dlen)
{
    bqpeer *p = s_peer(q, id, idlen, 1);
    if (!p || zmq_send(sock, id, idlen, ZMQ_SNDMORE | ZMQ_DONTWAIT) < 0 ||
        (empty && zmq_send(sock, "", 0, ZMQ_SNDMORE | ZMQ_DONTWAIT) < 0)) {
        free(buf);
        free(data);
        return -1;
    }
    if (s_send_owned(q, p, sock, buf, len, data ? ZMQ_SNDMORE : 0) < 0) {
        free(data);
        return -1;
    }
    return data ? s_send_owned(q, p, sock, data, dlen, 0) : 0;
}

int bqueue_send(bqueue_t *q, void *sock, const unsigned char *id, size_t idlen, int empty,
                char *buf, size_t len)
{
    return bqueue_send_data(q, sock, id, idlen, empty, buf, len, NULL, 0);
}

size_t bqueue_client(bqueue_t *q, const unsigned char *id, size_t idlen)
{
    bqpeer *p = s_peer(q, id, idlen, 0);
    return p ? atomic_load(&p->queued) : 0;
}

size_t bqueue_total(const bqueue_t *q)
{
    return atomic_load(&((bqueue_t *)q)->total);
}

int bqueue_over(bqueue_t *q, const unsigned char *id, size_t idlen, int *first)
{
    *first = 0;
    bqpeer *p = s_peer(q, id, idlen, 0);
    if (!p)
        return 0;
    size_t n = atomic_load(&p->queued);
    if (n > q->per_client) {
        *first = !p->over;
        p->over = 1;
        return 1;
    }
    if (n < q->per_client / 2)
        p->over = 0;
    return 0;
}

size_t bqueue_per_client(const bqueue_t *q)
{
    return q->per_client;
}

size_t bqueue_all(const bqueue_t *q)
{
    return q->all;
}
