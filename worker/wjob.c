/* wjob.c - see wjob.h. */
#include "worker/wjob.h"

#include "base/err.h"

#include <errno.h>
#include <inttypes.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct {
    char digest[PROTO_DIGEST_HEX + 1];
    study_t *st;
    uint64_t used;          /* stamp of the last job that used it */
} s_entry;

struct wspecs {
    s_entry e[PROTO_SPEC_CACHE];
    uint64_t clock;
};

wspecs *wspecs_new(void)
{
    return calloc(1, sizeof(wspecs));
}

void wspecs_free(wspecs **c)
{
    if (!c || !*c)
        return;
    for (size_t i = 0; i < PROTO_SPEC_CACHE; i++)
        study_destroy(&(*c)->e[i].st);
    free(*c);
    *c = NULL;
}

size_t wspecs_count(const wspecs *c)
{
    size_t n = 0;
    for (size_t i = 0; i < PROTO_SPEC_CACHE; i++)
        n += c->e[i].st != NULL;
    return n;
}

static s_entry *s_find(wspecs *c, const char *digest)
{
    for (size_t i = 0; i < PROTO_SPEC_CACHE; i++)
        if (c->e[i].st && strcmp(c->e[i].digest, digest) == 0)
            return &c->e[i];
    return NULL;
}

/* The slot for a new spec: the one with this digest, an empty one, or the
 * least recently used. */
static s_entry *s_slot(wspecs *c, const char *digest)
{
    s_entry *x = s_find(c, digest);
    if (x)
        return x;
    for (size_t i = 0; i < PROTO_SPEC_CACHE; i++)
        if (!c->e[i].st)
            return &c->e[i];
    x = &c->e[0];
    for (size_t i = 1; i < PROTO_SPEC_CACHE; i++)
        if (c->e[i].used < x->used)
            x = &c->e[i];
    return x;
}

/* One spec parsed on a thread of its own (s_parse_ticked). */
typedef struct {
    const char *text;
    size_t len;
    study_limits lim;
    study_t *st;
    int rc;
    char err[TS_ERRLEN];
} s_parse;

static void *s_parse_main(void *arg)
{
    s_parse *p = arg;
    p->rc = study_parse(p->text, p->len, &p->lim, &p->st, p->err, sizeof p->err);
    return NULL;
}

/* study_parse, with tick(arg) every WJOB_PARSE_TICK_MS while it runs: a
 * spec can take seconds to parse (a correlated Latin hypercube's
 * Iman-Conover table of 10^7 strata: 12 s), and a worker must heartbeat
 * meanwhile. The parse runs on a thread of its own (the caller's thread
 * keeps the socket); without a tick, or if no thread can be made, here. */
static int s_parse_ticked(s_parse *p, wjob_tick tick, void *arg)
{
    pthread_t th;
    if (!tick || pthread_create(&th, NULL, s_parse_main, p) != 0) {
        s_parse_main(p);
        return p->rc;
    }
    for (;;) {
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        until.tv_nsec += WJOB_PARSE_TICK_MS * 1000000L;
        until.tv_sec += until.tv_nsec / 1000000000L;
        until.tv_nsec %= 1000000000L;
        int e = pthread_timedjoin_np(th, NULL, &until);
        if (e == 0)
            return p->rc;
        if (e != ETIMEDOUT && e != EINTR) {
            pthread_join(th, NULL);
            return p->rc;
        }
        tick(arg); /* a parse is bounded (the spec's limits): not given up */
    }
}

int wspecs_get(wspecs *c, const proto_msg *job, study_t **out, char *code, size_t codelen,
               char *msg, size_t msglen)
{
    return wspecs_get_ticked(c, job, NULL, NULL, out, code, codelen, msg, msglen);
}

int wspecs_get_ticked(wspecs *c, const proto_msg *job, wjob_tick tick, void *arg, study_t **out,
                      char *code, size_t codelen, char *msg, size_t msglen)
{
    *out = NULL;
    s_entry *x;
    if (job->spec_text) {
        s_parse p;
        memset(&p, 0, sizeof p);
        p.text = job->spec_text;
        p.len = job->spec_len;
        study_limits_default(&p.lim);
        /* the broker's limits were checked where the study was submitted;
         * a worker refuses only what it cannot generate */
        p.lim.max_rows = PROTO_MAX_ROW;
        p.lim.max_spec_bytes = PROTO_MAX_MSG_BYTES;
        p.lim.max_children = (size_t)1 << 20;
        study_t *st;
        const char *err = p.err;
        if (s_parse_ticked(&p, tick, arg) != TS_OK) {
            snprintf(code, codelen, "bad_spec");
            snprintf(msg, msglen,
                     "the spec of study %" PRIu64 " does not parse on this worker: %.380s "
                     "(run the broker's tsimoa version here)",
                     job->study, err);
            return TS_EINVAL;
        }
        st = p.st;
        x = s_slot(c, job->digest);
        study_destroy(&x->st);
        x->st = st;
        snprintf(x->digest, sizeof x->digest, "%s", job->digest);
    } else if (!(x = s_find(c, job->digest))) {
        snprintf(code, codelen, "unknown_spec");
        snprintf(msg, msglen,
                 "job %" PRIu64 " of study %" PRIu64 " names spec %.16s..., which this worker "
                 "does not keep (the broker sends it again)",
                 job->job, job->study, job->digest);
        return TS_EINVAL;
    }
    x->used = ++c->clock;
    if (study_nrows(x->st) == 0 || !study_model(x->st)) {
        snprintf(code, codelen, "bad_rows");
        snprintf(msg, msglen, "study %" PRIu64 " (kind %s) has no rows of its own to fly",
                 job->study, study_kind_name(study_get_kind(x->st)));
        return TS_EINVAL;
    }
    *out = x->st;
    return TS_OK;
}

/* The end of the run of consecutive row numbers starting at rows[i]; a
 * run past the study's nr rows is TS_EINVAL naming its last row. */
static int s_run(const uint64_t *rows, size_t n, size_t i, uint64_t nr, size_t *end, char *err,
                 size_t errlen)
{
    size_t k = i + 1;
    while (k < n && rows[k] == rows[k - 1] + 1)
        k++;
    *end = k;
    if (rows[k - 1] >= nr)
        return ts_err(err, errlen, TS_EINVAL, "row %" PRIu64 " is past the study's %" PRIu64 " rows",
                      rows[k - 1], nr);
    return TS_OK;
}

int wjob_rows_ok(const study_t *st, const uint64_t *rows, size_t n, char *err, size_t errlen)
{
    uint64_t nr = study_nrows(st);
    for (size_t i = 0, k; i < n; i = k) {
        int rc = s_run(rows, n, i, nr, &k, err, errlen);
        if (rc)
            return rc;
    }
    return TS_OK;
}

int wjob_inputs(const study_t *st, const uint64_t *rows, size_t n, double *in, char *err,
                size_t errlen)
{
    return wjob_inputs_ticked(st, rows, n, in, NULL, NULL, err, errlen);
}

int wjob_inputs_ticked(const study_t *st, const uint64_t *rows, size_t n, double *in,
                       wjob_tick tick, void *arg, char *err, size_t errlen)
{
    size_t np = study_model(st)->nparams;
    uint64_t nr = study_nrows(st);
    for (size_t i = 0, k; i < n; i = k) {
        int rc = s_run(rows, n, i, nr, &k, err, errlen);
        /* a run far ahead of a quasi-random cursor: step to it in slices,
         * with the caller's heartbeat between them */
        while (!rc && tick && study_rows_advance(st, rows[i], WJOB_ADVANCE_STEP) > 0)
            if (tick(arg))
                return ts_err(err, errlen, TS_ELIMIT,
                              "given up while stepping the quasi-random sequence to row %" PRIu64,
                              rows[i]);
        if (!rc)
            rc = study_rows(st, rows[i], k - i, in + i * np, err, errlen);
        if (rc)
            return rc;
    }
    return TS_OK;
}
