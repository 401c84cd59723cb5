/* runner.c - model_runner: one model's runner in this process; see
 * runner.h. */
#include "model/runner.h"

#include "base/err.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct model_runner {
    const model_t *m;
    void *state;   /* the protocol's, while open */
    int open;
    unsigned starts;
};

model_runner *model_runner_new(const model_t *m)
{
    model_runner *r = calloc(1, sizeof *r);
    if (r)
        r->m = m;
    return r;
}

unsigned model_runner_starts(const model_runner *r) { return r->starts; }

static void s_close(model_runner *r)
{
    const model_protocol *p = r->m->src ? r->m->src->proto : NULL;
    if (r->open && p && p->close)
        p->close(r->state);
    r->state = NULL;
    r->open = 0;
}

void model_runner_free(model_runner *r)
{
    if (!r)
        return;
    s_close(r);
    free(r);
}

/* Fail rows [from, n) with reason. */
static void s_fail(const model_t *m, size_t from, size_t n, double *out, int *status,
                   char *reason, const char *why)
{
    for (size_t i = from; i < n; i++) {
        for (size_t j = 0; j < m->noutputs; j++)
            out[i * m->noutputs + j] = NAN;
        status[i] = MODEL_FAILED;
        snprintf(reason + i * MODEL_REASON_MAX, MODEL_REASON_MAX, "%s", why);
    }
}

/* In process: run_batch or run(); a negative status is a failed row. */
static void s_fly_local(const model_t *m, size_t n, const double *in, double *out, int *status,
                        char *reason)
{
    if (!m->run) {
        char why[MODEL_REASON_MAX];
        snprintf(why, sizeof why, "model %s has no way to fly in this process", m->name);
        s_fail(m, 0, n, out, status, reason, why);
        return;
    }
    model_run_batch(m, n, in, out, status);
    for (size_t i = 0; i < n; i++) {
        if (status[i] < 0 || (size_t)status[i] >= m->nstatuses) {
            snprintf(reason + i * MODEL_REASON_MAX, MODEL_REASON_MAX,
                     status[i] < 0 ? "model %s could not fly this row (run returned %d)"
                                   : "model %s returned status %d, which it does not have",
                     m->name, status[i]);
            status[i] = MODEL_FAILED;
        }
    }
}

/* Bytes of the printable UTF-8 character at p when it is not ASCII (RFC
 * 3629: no overlong form, no surrogate, at most U+10FFFF; not a C1
 * control U+0080..U+009F), else 0. Stops at the NUL ending p. */
static size_t s_utf8_char(const unsigned char *p)
{
    unsigned lo = 0x80, hi = 0xbf;
    size_t n;
    if (p[0] >= 0xc2 && p[0] <= 0xdf) {
        n = 2;
        if (p[0] == 0xc2)
            lo = 0xa0;
    } else if (p[0] >= 0xe0 && p[0] <= 0xef) {
        n = 3;
        lo = p[0] == 0xe0 ? 0xa0 : lo;
        hi = p[0] == 0xed ? 0x9f : hi;
    } else if (p[0] >= 0xf0 && p[0] <= 0xf4) {
        n = 4;
        lo = p[0] == 0xf0 ? 0x90 : lo;
        hi = p[0] == 0xf4 ? 0x8f : hi;
    } else
        return 0;
    if (p[1] < lo || p[1] > hi)
        return 0;
    for (size_t k = 2; k < n; k++)
        if (p[k] < 0x80 || p[k] > 0xbf)
            return 0;
    return n;
}

/* Reasons travel in JSON, CSV, SQLite and logs: printable UTF-8 text. A
 * control character (a tab, a carriage return) or a byte that is not
 * part of a UTF-8 character (Latin-1 text, a character cut at the end
 * of the room) becomes '?'; UTF-8 text is kept as it is. */
static void s_clean(size_t n, const int *status, char *reason)
{
    for (size_t i = 0; i < n; i++) {
        if (status[i] != MODEL_FAILED)
            continue;
        unsigned char *p = (unsigned char *)reason + i * MODEL_REASON_MAX;
        p[MODEL_REASON_MAX - 1] = '\0';
        while (*p) {
            size_t l = *p >= 0x80 ? s_utf8_char(p) : 0;
            if (l) {
                p += l;
                continue;
            }
            if (*p < 0x20 || *p >= 0x7f)
                *p = '?';
            p++;
        }
    }
}

static void s_fly(model_runner *r, size_t n, const double *in, double *out, int *status,
                  char *reason, const model_tick *tick);

void model_runner_fly(model_runner *r, size_t n, const double *in, double *out, int *status,
                      char *reason, const model_tick *tick)
{
    s_fly(r, n, in, out, status, reason, tick);
    s_clean(n, status, reason);
}

static void s_fly(model_runner *r, size_t n, const double *in, double *out, int *status,
                  char *reason, const model_tick *tick)
{
    const model_t *m = r->m;
    const model_protocol *p = m->src ? m->src->proto : NULL;
    char why[MODEL_REASON_MAX] = "";
    size_t k = 0;
    if (!p || !p->open || !p->fly) {
        s_fly_local(m, n, in, out, status, reason);
        return;
    }
    /* a start that answers no row before failing is fruitless; after
     * MODEL_RESTARTS_PER_BATCH of them in a row the rest of the batch
     * fails (a program that cannot start or dies on every row) */
    int fruitless = 0;
    while (k < n) {
        /* the caller's tick (a worker's heartbeat, sent when due) before
         * every start of the protocol's fly: a program restarted again and
         * again (a row that kills it, a stray line) makes many short flies,
         * none long enough for its own timer to tick, and a worker fell
         * silent for the whole batch (seconds) */
        if (tick && tick->fn)
            tick->fn(tick->arg);
        if (!r->open) {
            char err[TS_ERRLEN];
            if (fruitless > MODEL_RESTARTS_PER_BATCH) {
                char last[MODEL_REASON_MAX];
                snprintf(last, sizeof last, "not flown: model %s failed %d times in a row "
                         "(last: %.150s)", m->name, fruitless, why);
                s_fail(m, k, n, out, status, reason, last);
                return;
            }
            r->starts++;
            if (p->open(m, &r->state, err, sizeof err) != TS_OK) {
                snprintf(why, sizeof why, "%.*s", MODEL_REASON_MAX - 1, err);
                s_fail(m, k, n, out, status, reason, why);
                return;
            }
            r->open = 1;
        }
        size_t done = 0;
        reason[k * MODEL_REASON_MAX] = '\0';
        int rc = p->fly(r->state, n - k, in + k * m->nparams, out + k * m->noutputs, status + k,
                        reason + k * MODEL_REASON_MAX, tick, &done);
        if (rc == TS_OK)
            return;
        if (done > n - k)
            done = n - k;
        const char *last = reason + (k + (done ? done - 1 : 0)) * MODEL_REASON_MAX;
        snprintf(why, sizeof why, "%s", *last ? last : "the runner failed");
        fruitless = done <= 1 ? fruitless + 1 : 0;
        k += done;
        s_close(r);
    }
}
