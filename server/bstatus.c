/* bstatus.c - see bstatus.h. A small direct-mapped table by study id; an
 * entry is valid for the study it was rendered for (pointer and id) while
 * what a client would see change in it does not (state, the three row
 * counts, start and end times, the analysing flag, the stored message)
 * and for at most BSTATUS_MAX_AGE seconds: the elapsed time, rate, ETA,
 * the count of children and a "waiting for a worker" message derived
 * from the connected workers are then at most that stale. */
#include "server/bstatus.h"

#include "base/err.h"
#include "server/broker_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define BSTATUS_SLOTS 64

typedef struct {
    const bstudy *s;
    uint64_t id, done, failed, total;
    int state, analysing;
    double started, finished;
    char message[sizeof ((store_study *)0)->message];
} s_key;

typedef struct {
    s_key key;
    double at;                /* monotonic s when rendered; 0 = empty */
    char *text;               /* the reply without a request tag */
    size_t len;
} s_entry;

struct bstatus {
    s_entry slot[BSTATUS_SLOTS];
    unsigned long long rendered, reused;
};

bstatus_t *bstatus_new(void)
{
    return calloc(1, sizeof(bstatus_t));
}

void bstatus_destroy(bstatus_t **cp)
{
    if (!cp || !*cp)
        return;
    for (size_t i = 0; i < BSTATUS_SLOTS; i++)
        free((*cp)->slot[i].text);
    free(*cp);
    *cp = NULL;
}

void bstatus_counts(const bstatus_t *c, unsigned long long *rendered,
                    unsigned long long *reused)
{
    *rendered = c ? c->rendered : 0;
    *reused = c ? c->reused : 0;
}

static int s_same(const s_key *k, const bstudy *s)
{
    const store_study *r = &s->rec;
    return k->s == s && k->id == r->id && k->state == r->state && k->done == r->rows_done &&
           k->failed == r->rows_failed && k->total == r->rows_total &&
           k->analysing == s->analysing && k->started == r->started &&
           k->finished == r->finished && strcmp(k->message, r->message) == 0;
}

static void s_set(s_key *k, const bstudy *s)
{
    const store_study *r = &s->rec;
    k->s = s;
    k->id = r->id;
    k->state = r->state;
    k->done = r->rows_done;
    k->failed = r->rows_failed;
    k->total = r->rows_total;
    k->analysing = s->analysing;
    k->started = r->started;
    k->finished = r->finished;
    memcpy(k->message, r->message, sizeof k->message);
    k->message[sizeof k->message - 1] = '\0';
}

/* cJSON writes these bytes of a string as they are; any other needs an
 * escape, and such a tag is left to proto_encode */
static int s_plain(const char *req)
{
    for (const unsigned char *p = (const unsigned char *)req; *p; p++)
        if (*p < 0x20 || *p > 0x7e || *p == '"' || *p == '\\')
            return 0;
    return 1;
}

char *bstatus_splice_req(const char *text, size_t len, const char *req, size_t *outlen)
{
    static const char at[] = ",\"info\":";
    size_t rl = strlen(req);
    if (!s_plain(req))
        return NULL;
    const char *p = rl ? memmem(text, len, at, sizeof at - 1) : text + len;
    if (!p)
        return NULL;
    size_t head = (size_t)(p - text), extra = rl ? rl + 9 : 0; /* ,"req":"" */
    char *out = malloc(len + extra + 1);
    if (!out)
        return NULL;
    memcpy(out, text, head);
    if (rl) {
        memcpy(out + head, ",\"req\":\"", 8);
        memcpy(out + head + 8, req, rl);
        out[head + 8 + rl] = '"';
    }
    memcpy(out + head + extra, text + head, len - head);
    out[len + extra] = '\0';
    *outlen = len + extra;
    return out;
}

static int s_render(broker_t *b, const bstudy *s, const char *req, char **out, size_t *len,
                    char *err, size_t errlen)
{
    proto_msg r;
    proto_msg_init(&r, PROTO_STATE);
    snprintf(r.req, sizeof r.req, "%s", req);
    bstudy_info(b, s, &r.info);
    int rc = proto_encode(&r, out, len, err, errlen);
    proto_msg_clear(&r);
    return rc;
}

int bstatus_reply(bstatus_t *c, broker_t *b, const bstudy *s, const char *req, char **out,
                  size_t *len, char *err, size_t errlen)
{
    s_entry *e = &c->slot[s->rec.id % BSTATUS_SLOTS];
    double now = broker_now();
    if (!(e->text && now - e->at < BSTATUS_MAX_AGE && now >= e->at && s_same(&e->key, s))) {
        char *t;
        size_t tl;
        int rc = s_render(b, s, "", &t, &tl, err, errlen);
        if (rc)
            return rc;
        free(e->text);
        e->text = t;
        e->len = tl;
        e->at = now;
        s_set(&e->key, s);
        c->rendered++;
    } else
        c->reused++;
    if ((*out = bstatus_splice_req(e->text, e->len, req, len)))
        return TS_OK;
    if (s_plain(req))
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    return s_render(b, s, req, out, len, err, errlen); /* a tag that needs escapes */
}
