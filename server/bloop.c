/* bloop.c - see bloop.h. Kinds are (what, detail) pairs of static
 * strings, found by pointer or, failing that, by text, in a small table
 * only when a step was slow. */
#include "server/bloop.h"

#include "server/broker_int.h"
#include "server/slog.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct {
    const char *what, *detail;
    unsigned long count;      /* slow steps since the start */
    unsigned long unlogged;   /* of them, not in a log line yet */
    double longest, longest_unlogged, last_log;
} s_kind;

struct bloop {
    double slow;
    s_kind k[BLOOP_KINDS];
    size_t n;
    int pending;              /* some kind has unlogged steps */
};

bloop_t *bloop_new(double slow)
{
    bloop_t *l = calloc(1, sizeof *l);
    if (l)
        l->slow = slow;
    return l;
}

void bloop_destroy(bloop_t **l)
{
    if (l) {
        free(*l);
        *l = NULL;
    }
}

static int s_eq(const char *a, const char *b)
{
    return a == b || (a && b && strcmp(a, b) == 0);
}

static s_kind *s_find(const bloop_t *l, const char *what, const char *detail)
{
    for (size_t i = 0; i < l->n; i++)
        if (s_eq(l->k[i].what, what) && s_eq(l->k[i].detail, detail))
            return (s_kind *)&l->k[i];
    return NULL;
}

static void s_name(const s_kind *k, char *buf, size_t len)
{
    snprintf(buf, len, "%s%s%s", k->what, k->detail ? " " : "", k->detail ? k->detail : "");
}

static void s_slow(bloop_t *l, const char *what, const char *detail, double dt, double now)
{
    s_kind *k = s_find(l, what, detail);
    if (!k) {
        if (l->n == BLOOP_KINDS)
            k = &l->k[BLOOP_KINDS - 1]; /* never reached: the kinds are few */
        else {
            k = &l->k[l->n++];
            memset(k, 0, sizeof *k);
            k->what = what;
            k->detail = detail;
            k->last_log = now - 2 * BLOOP_LOG_EVERY;
        }
    }
    k->count++;
    if (dt > k->longest)
        k->longest = dt;
    char name[128], more[96] = "";
    s_name(k, name, sizeof name);
    if (now - k->last_log >= BLOOP_LOG_EVERY) {
        /* the host's load tells a busy loop from one that waited for a core */
        double la[1] = {-1};
        if (getloadavg(la, 1) < 1)
            la[0] = -1;
        if (k->unlogged)
            snprintf(more, sizeof more, "; %lu more since the last line, the longest %.1f ms",
                     k->unlogged, k->longest_unlogged * 1e3);
        slog(SLOG_WARN, "slow loop step: %s held the loop %.1f ms (over slow_step_ms %.0f%s; "
             "load average %.2f on %ld cores)", name, dt * 1e3, l->slow * 1e3, more, la[0],
             sysconf(_SC_NPROCESSORS_ONLN));
        k->unlogged = 0;
        k->longest_unlogged = 0;
        k->last_log = now;
        return;
    }
    k->unlogged++;
    if (dt > k->longest_unlogged)
        k->longest_unlogged = dt;
    l->pending = 1;
}

double bloop_end(bloop_t *l, const char *what, const char *detail, double t0)
{
    double now = broker_now();
    if (l && now - t0 > l->slow)
        s_slow(l, what, detail, now - t0, now);
    return now;
}

void bloop_tick(bloop_t *l, double now)
{
    if (!l || !l->pending)
        return;
    l->pending = 0;
    for (size_t i = 0; i < l->n; i++) {
        s_kind *k = &l->k[i];
        if (!k->unlogged)
            continue;
        if (now - k->last_log < BLOOP_LOG_EVERY) {
            l->pending = 1;
            continue;
        }
        char name[128];
        s_name(k, name, sizeof name);
        slog(SLOG_WARN, "slow loop step: %s: %lu more over slow_step_ms %.0f in the last %.0f "
             "s, the longest %.1f ms", name, k->unlogged, l->slow * 1e3, now - k->last_log,
             k->longest_unlogged * 1e3);
        k->unlogged = 0;
        k->longest_unlogged = 0;
        k->last_log = now;
    }
}

void bloop_summary(const bloop_t *l)
{
    if (!l)
        return;
    if (!l->n) {
        slog(SLOG_INFO, "loop: no step held the loop over slow_step_ms %.0f", l->slow * 1e3);
        return;
    }
    for (size_t i = 0; i < l->n; i++) {
        char name[128];
        s_name(&l->k[i], name, sizeof name);
        slog(SLOG_INFO, "loop: %s: %lu steps over slow_step_ms %.0f since the start, the "
             "longest %.1f ms", name, l->k[i].count, l->slow * 1e3, l->k[i].longest * 1e3);
    }
}

unsigned long bloop_slow(const bloop_t *l, const char *what, const char *detail,
                         double *longest)
{
    unsigned long n = 0;
    double m = 0;
    for (size_t i = 0; l && i < l->n; i++)
        if (what ? s_eq(l->k[i].what, what) && s_eq(l->k[i].detail, detail)
                 : !s_eq(l->k[i].what, BLOOP_TURN)) {
            n += l->k[i].count;
            if (l->k[i].longest > m)
                m = l->k[i].longest;
        }
    if (longest)
        *longest = m;
    return n;
}
