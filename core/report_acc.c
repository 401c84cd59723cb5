/* report_acc.c - the study report's accumulators (core/report.h), fed as
 * rows arrive, in any order, giving the same bits whatever the order.
 *
 * How the order stops mattering. The rows of a study are cut into fixed
 * blocks of RACC_BLOCK consecutive row numbers. A block's statistics
 * (Welford per response, counts, footprint, requirements: a report_part)
 * are always computed from its rows in row order: a block that arrives
 * whole in one call (the usual case: a job is a run of consecutive rows)
 * is added at once, a block that arrives in pieces is kept (its outputs
 * and statuses) until its last row comes and then added in row order. The
 * parts are merged into the total in block order (Chan, Golub and LeVeque's
 * pairwise update): block k as soon as blocks 0..k-1 are in, the rest at
 * the end. The readback path (report_build without accumulators) feeds the
 * same blocks from the stored rows, so both give one result bit for bit.
 * The design kinds' tables need more than these sums: their rows also go
 * to a report_design (core/report_design.h), for them only.
 * Memory: the open blocks (a few per job in flight) and the finished parts
 * not yet mergeable (a pointer per block, a part each; a few KB).
 * The percentiles at the end are core/report_pct.c's. */
#include "core/report.h"
#include "core/report_int.h"
#include "core/report_acc_int.h"

#include "base/err.h"
#include "core/report_design.h"
#include "num/select.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- parts ------------------------------------------------------------ */

static report_part *s_part_new(const report_acc *a)
{
    size_t nst = a->m->nstatuses + 1;
    report_part *p = calloc(1, sizeof *p + (nst + a->nresp + 1) * sizeof *p->status_n +
                                   (a->nresp + 1) * sizeof *p->acc);
    if (!p)
        return NULL;
    p->status_n = (uint64_t *)(p + 1);
    p->failed_nv = p->status_n + nst;
    p->acc = (stats_acc *)(p->failed_nv + a->nresp + 1);
    for (size_t i = 0; i < a->nresp; i++)
        stats_acc_init(&p->acc[i]);
    stats_foot_init(&p->fp, a->foot ? a->tlat : 0, a->foot ? a->tlon : 0);
    report_req_init(&p->req, study_get_requirements(a->s));
    return p;
}

static inline void s_part_add(const report_acc *a, report_part *p, const double *out,
                              int status)
{
    int has = report_int_has_result(status, a->m->nstatuses);
    size_t st = has ? (size_t)status : a->m->nstatuses;
    p->n += (uint64_t)has;
    p->status_n[st]++;
    /* a failed row's value that is not finite is its failure, not a
     * non-finite value of a result: counted apart (stats_acc_add would
     * only have counted it too) */
    for (size_t i = 0; i < a->nresp; i++)
        if (a->ridx[i] >= 0) {
            double v = out[a->ridx[i]];
            if (!has && !isfinite(v))
                p->failed_nv[i]++;
            else
                stats_acc_add(&p->acc[i], v);
        }
    if (a->foot)
        stats_foot_add(&p->fp, out[a->lat], out[a->lon]);
    report_req_add(&p->req, out, status);
}

static void s_part_merge(const report_acc *a, report_part *p, const report_part *q)
{
    p->n += q->n;
    for (size_t k = 0; k <= a->m->nstatuses; k++)
        p->status_n[k] += q->status_n[k];
    for (size_t i = 0; i < a->nresp; i++)
        p->failed_nv[i] += q->failed_nv[i];
    for (size_t i = 0; i < a->nresp; i++)
        stats_acc_merge(&p->acc[i], &q->acc[i]);
    report_req_merge(&p->req, &q->req);
    if (a->foot)
        stats_foot_merge(&p->fp, &q->fp, NULL, 0); /* same target: cannot fail */
}

/* ---- histograms ------------------------------------------------------- */

/* A key outside [minkey, maxkey] (or the first): widen the histogram. */
static void s_hist_widen(rhist *h, uint64_t k)
{
    if (h->n == 0) {
        h->minkey = h->maxkey = h->base = k;
        h->shift = 0;
        memset(h->count, 0, RACC_NB * sizeof *h->count);
    }
    if (k < h->minkey || k > h->maxkey) {
        uint64_t lo = k < h->minkey ? k : h->minkey, hi = k > h->maxkey ? k : h->maxkey;
        unsigned s = h->shift;
        while ((hi >> s) - (lo >> s) >= RACC_NB)
            s++;
        if (s != h->shift) { /* coarser buckets: old bucket j goes to (base + j) >> ds */
            unsigned ds = s - h->shift;
            uint64_t nbase = lo >> s;
            uint32_t tmp[RACC_NB];
            memset(tmp, 0, sizeof tmp);
            for (size_t j = 0; j < RACC_NB; j++)
                if (h->count[j])
                    tmp[((h->base + j) >> ds) - nbase] += h->count[j];
            memcpy(h->count, tmp, sizeof tmp);
            h->shift = s;
            h->base = nbase;
        } else if ((lo >> s) < h->base) { /* a new minimum: slide the buckets up */
            uint64_t d = h->base - (lo >> s);
            memmove(h->count + d, h->count, (RACC_NB - d) * sizeof *h->count);
            memset(h->count, 0, d * sizeof *h->count);
            h->base = lo >> s;
        }
        h->minkey = lo;
        h->maxkey = hi;
    }
    h->count[(k >> h->shift) - h->base]++;
    h->n++;
}

/* Count x; a key within the keys seen so far (nearly every one once a few
 * hundred rows are in) is one increment. */
static inline void s_hist_add(rhist *h, double x)
{
    if (!isfinite(x))
        return;
    uint64_t k = select_key(x);
    if (h->n && k >= h->minkey && k <= h->maxkey) {
        h->count[(k >> h->shift) - h->base]++;
        h->n++;
        return;
    }
    s_hist_widen(h, k);
}

/* ---- the accumulator -------------------------------------------------- */

/* The footprint's origin: the study's latitude and longitude targets
 * (lifesat's default: the report's target point). */
static void s_foot_target(const study_t *s, double *lat, double *lon)
{
    const study_requirements *r = study_get_requirements(s);
    *lat = NAN;
    *lon = NAN;
    for (size_t k = 0; k < r->ntargets; k++) {
        if (strcmp(r->target[k].output, "latitude") == 0)
            *lat = r->target[k].value;
        else if (strcmp(r->target[k].output, "longitude") == 0)
            *lon = r->target[k].value;
    }
}

report_acc *report_acc_new(const study_t *s, char *err, size_t errlen)
{
    report_acc *a = calloc(1, sizeof *a);
    const model_t *m = study_model(s);
    study_kind kind = study_get_kind(s);

    if (!a)
        goto nomem;
    a->s = s;
    a->m = m;
    a->nout = m->noutputs;
    a->nresp = study_nresponses(s);
    a->nrows = study_nrows(s);
    a->nblocks = (a->nrows + RACC_BLOCK - 1) / RACC_BLOCK;
    a->ridx = calloc(a->nresp + 1, sizeof *a->ridx);
    a->part = calloc(a->nblocks + 1, sizeof *a->part);
    if (!a->ridx || !a->part)
        goto nomem;
    for (size_t i = 0; i < a->nresp; i++)
        a->ridx[i] = study_response_index(s, i);
    a->lat = model_output_index(m, "latitude");
    a->lon = model_output_index(m, "longitude");
    s_foot_target(s, &a->tlat, &a->tlon);
    a->foot = strcmp(m->name, "lifesat") == 0 && a->lat >= 0 && a->lon >= 0 &&
              isfinite(a->tlat) && isfinite(a->tlon);
    if (!(a->total = s_part_new(a)))
        goto nomem;
    if (report_design_kind(s) && !(a->des = report_design_new(s, NULL, 0)))
        goto nomem;
    if (kind == STUDY_MC || kind == STUDY_LHS || kind == STUDY_QMC) {
        a->hist = calloc(a->nresp + 1, sizeof *a->hist);
        if (!a->hist)
            goto nomem;
        for (size_t i = 0; i < a->nresp; i++)
            if (!(a->hist[i].count = calloc(RACC_NB, sizeof *a->hist[i].count)))
                goto nomem;
    }
    return a;
nomem:
    report_acc_destroy(&a);
    ts_err(err, errlen, TS_ENOMEM, "out of memory for the study's accumulators");
    return NULL;
}

static void s_block_free(rblock *o)
{
    if (!o)
        return;
    free(o->p);
    free(o->have);
    free(o->out);
    free(o->status);
    free(o);
}

void report_acc_destroy(report_acc **ap)
{
    if (!ap || !*ap)
        return;
    report_acc *a = *ap;
    for (uint64_t b = 0; a->part && b < a->nblocks; b++)
        free(a->part[b]);
    for (rblock *o = a->open, *n; o; o = n) {
        n = o->next;
        s_block_free(o);
    }
    for (rblock *o = a->spare, *n; o; o = n) {
        n = o->next;
        s_block_free(o);
    }
    for (size_t i = 0; a->hist && i < a->nresp; i++)
        free(a->hist[i].count);
    free(a->hist);
    report_design_destroy(&a->des);
    free(a->part);
    free(a->total);
    free(a->ridx);
    free(a);
    *ap = NULL;
}

static uint64_t s_block_rows(const report_acc *a, uint64_t b)
{
    uint64_t lo = b * RACC_BLOCK, hi = lo + RACC_BLOCK;
    return (hi > a->nrows ? a->nrows : hi) - lo;
}

static void s_advance(report_acc *a)
{
    while (a->frontier < a->nblocks && a->part[a->frontier]) {
        s_part_merge(a, a->total, a->part[a->frontier]);
        free(a->part[a->frontier]);
        a->part[a->frontier++] = NULL;
    }
}

/* An open block's part: the rows in it so far, then the kept rows after
 * them (past any missing one), in row order; the block gives it up. */
static report_part *s_block_part(const report_acc *a, rblock *o)
{
    report_part *p = o->p;
    o->p = NULL;
    for (size_t r = o->upto; r < RACC_BLOCK; r++)
        if (o->have[r] && o->status[r] >= 0)
            s_part_add(a, p, o->out + r * a->nout, o->status[r]);
    return p;
}

/* Row k of open block o, status st, outputs y: into its part at once when
 * every row before it is in (a job's rows usually come in order), else
 * kept until they are. Then the kept rows that follow it. */
static void s_block_row(const report_acc *a, rblock *o, size_t k, const double *y, int st)
{
    if (k != o->upto) {
        o->status[k] = st;
        memcpy(o->out + k * a->nout, y, a->nout * sizeof *y);
        return;
    }
    if (st >= 0)
        s_part_add(a, o->p, y, st);
    for (o->upto++; o->upto < RACC_BLOCK && o->have[o->upto]; o->upto++)
        if (o->status[o->upto] >= 0)
            s_part_add(a, o->p, o->out + o->upto * a->nout, o->status[o->upto]);
}

static rblock *s_open(report_acc *a, uint64_t b)
{
    for (rblock *o = a->open; o; o = o->next)
        if (o->b == b)
            return o;
    report_part *p = s_part_new(a);
    rblock *o = a->spare;
    if (!p)
        return NULL;
    if (o) { /* a finished block's memory: no fresh pages to fault in */
        a->spare = o->next;
        a->nspare--;
        memset(o->have, 0, RACC_BLOCK);
        o->filled = 0;
        o->upto = 0;
        o->p = p;
        o->b = b;
        o->next = a->open;
        a->open = o;
        return o;
    }
    o = calloc(1, sizeof *o);
    if (!o) {
        free(p);
        return NULL;
    }
    o->p = p;
    o->b = b;
    o->have = calloc(RACC_BLOCK, 1);
    o->out = malloc(RACC_BLOCK * (a->nout ? a->nout : 1) * sizeof *o->out);
    o->status = malloc(RACC_BLOCK * sizeof *o->status);
    if (!o->have || !o->out || !o->status) {
        s_block_free(o);
        return NULL;
    }
    o->next = a->open;
    a->open = o;
    return o;
}

static void s_unlink(report_acc *a, rblock *o)
{
    for (rblock **pp = &a->open; *pp; pp = &(*pp)->next)
        if (*pp == o) {
            *pp = o->next;
            return;
        }
}

/* An open block is done with: unlink it and keep its memory for the next. */
static void s_retire(report_acc *a, rblock *o)
{
    s_unlink(a, o);
    if (a->nspare >= RACC_SPARE) {
        s_block_free(o);
        return;
    }
    o->next = a->spare;
    a->spare = o;
    a->nspare++;
}

static void s_hist_row(report_acc *a, const double *out, int status)
{
    if (!a->hist || status < 0)
        return;
    for (size_t i = 0; i < a->nresp; i++)
        if (a->ridx[i] >= 0)
            s_hist_add(&a->hist[i], out[a->ridx[i]]);
}

/* n rows out[r * nout] with statuses st (NULL: all 0) into the histograms,
 * a response at a time (each histogram sees its values in row order, as
 * s_hist_row would give them). */
static void s_hist_rows(report_acc *a, const double *out, size_t nout, const int *st, size_t n)
{
    if (!a->hist)
        return;
    for (size_t i = 0; i < a->nresp; i++) {
        if (a->ridx[i] < 0)
            continue;
        rhist *h = &a->hist[i];
        const double *v = out + a->ridx[i];
        for (size_t r = 0; r < n; r++)
            if (!st || st[r] >= 0)
                s_hist_add(h, v[r * nout]);
    }
}

int report_acc_add_rows(report_acc *a, uint64_t first, size_t n, const double *out, size_t nout,
                        const int *status)
{
    if (a->broken)
        return TS_ENOMEM;
    if (a->finished || nout < a->nout)
        return TS_EINVAL;
    if (a->des && report_design_add(a->des, first, n, out, nout, status))
        return a->broken = 1, TS_ENOMEM;
    for (size_t i = 0; i < n;) {
        uint64_t row = first + i;
        if (row >= a->nrows)
            break;
        uint64_t b = row / RACC_BLOCK, lo = b * RACC_BLOCK, nb = s_block_rows(a, b);
        size_t span = (size_t)(lo + nb - row) < n - i ? (size_t)(lo + nb - row) : n - i;
        if (b < a->frontier || a->part[b]) { /* a finished block: rows seen before */
            i += span;
            continue;
        }
        rblock *o = NULL;
        for (rblock *x = a->open; x; x = x->next)
            if (x->b == b)
                o = x;
        if (!o && row == lo && span == nb) { /* the whole block in row order */
            report_part *p = s_part_new(a);
            if (!p)
                return a->broken = 1, TS_ENOMEM;
            const double *y = out + i * nout;
            const int *st = status ? status + i : NULL;
            for (size_t r = 0; r < span; r++)
                if (!st || st[r] >= 0)
                    s_part_add(a, p, y + r * nout, st ? st[r] : 0);
            s_hist_rows(a, y, nout, st, span);
            a->rows_in += span;
            a->part[b] = p;
            s_advance(a);
            i += span;
            continue;
        }
        if (!o && !(o = s_open(a, b)))
            return a->broken = 1, TS_ENOMEM;
        /* none of the span's rows seen before (the usual case): the
         * histograms take them a response at a time */
        int fresh = memchr(o->have + (row - lo), 1, span) == NULL;
        for (size_t r = 0; r < span; r++) {
            size_t k = (size_t)(row - lo) + r;
            if (o->have[k])
                continue;
            int st = status ? status[i + r] : 0;
            const double *y = out + (i + r) * nout;
            o->have[k] = 1;
            s_block_row(a, o, k, y, st);
            o->filled++;
            a->rows_in++;
            if (!fresh)
                s_hist_row(a, y, st);
        }
        if (fresh)
            s_hist_rows(a, out + i * nout, nout, status ? status + i : NULL, span);
        if (o->filled == nb) {
            report_part *p = s_block_part(a, o);
            if (!p)
                return a->broken = 1, TS_ENOMEM;
            s_retire(a, o);
            a->part[b] = p;
            s_advance(a);
        }
        i += span;
    }
    return TS_OK;
}

uint64_t report_acc_count(const report_acc *a)
{
    return a->rows_in;
}

int report_acc_failed(const report_acc *a)
{
    return a->broken;
}

report_design *report_acc_design(report_acc *a)
{
    return a->des;
}

/* Merge what is left in block order: finished parts and open blocks. */
static int s_finish(report_acc *a)
{
    if (a->finished)
        return TS_OK;
    for (uint64_t b = a->frontier; b < a->nblocks; b++) {
        report_part *p = a->part[b];
        if (!p) {
            rblock *o = NULL;
            for (rblock *x = a->open; x; x = x->next)
                if (x->b == b)
                    o = x;
            if (!o)
                continue;
            if (!(p = s_block_part(a, o)))
                return a->broken = 1, TS_ENOMEM;
            s_retire(a, o);
        }
        s_part_merge(a, a->total, p);
        free(p);
        a->part[b] = NULL;
    }
    a->frontier = a->nblocks;
    a->finished = 1;
    return TS_OK;
}

const report_part *report_acc_total(report_acc *a, report_layout *lay)
{
    if (a->broken || s_finish(a))
        return NULL;
    lay->s = a->s;
    lay->m = a->m;
    lay->nresp = a->nresp;
    lay->ridx = a->ridx;
    lay->foot = a->foot;
    return a->total;
}

/* The running statistics: the total so far and the finished blocks above
 * it, merged into a copy (rows of blocks still arriving are left out). */
cJSON *report_acc_json(const report_acc *a)
{
    report_part *p = s_part_new(a);
    cJSON *rep = p ? report_int_new(a->s) : NULL, *sec;
    stats_foot_summary fs;

    if (!rep) {
        free(p);
        return NULL;
    }
    s_part_merge(a, p, a->total);
    for (uint64_t b = a->frontier; b < a->nblocks; b++)
        if (a->part[b])
            s_part_merge(a, p, a->part[b]);
    sec = cJSON_GetObjectItemCaseSensitive(rep, "sections");
    report_int_counts(rep, a->m, p, a->nrows);
    for (size_t i = 0; i < a->nresp; i++) {
        stats_summary sum;
        stats_acc_summary(&p->acc[i], &sum);
        cJSON *sj = stats_summary_json(study_response(a->s, i), &sum, NULL);
        report_int_failed(sj, p, i);
        cJSON_AddItemToArray(sec, sj);
    }
    if (a->foot && stats_foot_summarize(&p->fp, &fs, NULL, 0) == TS_OK)
        cJSON_AddItemToArray(sec, stats_foot_json(&p->fp, &fs));
    free(p);
    return rep;
}
