/* report_pct.c - the study report's exact percentiles (mc, lhs, qmc),
 * from the accumulators of core/report_acc.c and one pass (or a few) over
 * the rows, through report_acc_percentiles (core/report_int.h).
 *
 * The percentiles are exact order statistics, without keeping
 * the values: per response a histogram of RACC_NB buckets over the value's
 * order-preserving 64-bit key (sign-flipped IEEE bits), each bucket a
 * range of 2^shift consecutive keys, shift the smallest that spans the
 * keys seen so far (so the final histogram depends only on the set of
 * values). At the end the bucket holding each wanted rank is known with
 * the count below it; one pass over the rows gathers that bucket's values
 * (at most RACC_CAP; a fuller bucket is split by a finer histogram over
 * another pass) and a sort of those gives the rank's value. The
 * interpolation is stats_quantile7's (num/stats.h; Hyndman-Fan
 * type 7), so the percentiles are select_percentiles' (num/select.h)
 * over all the values, bit for bit. */
#include "core/report.h"
#include "core/report_int.h"
#include "core/report_acc_int.h"

#include "base/err.h"
#include "num/select.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_sort.h>

/* ---- exact percentiles ------------------------------------------------ */

#define RACC_MAXT (2 * STATS_NPCT)

typedef struct {             /* a range of keys holding wanted ranks */
    size_t resp;
    uint64_t klo, khi;       /* keys klo .. khi (inclusive) */
    uint64_t c;              /* values in it */
    size_t nt;
    uint64_t t[RACC_MAXT];   /* wanted ranks within it (0-based) */
    size_t slot[RACC_MAXT];  /* where each rank's value goes */
    int done;
    unsigned sub;            /* refining: bucket = (key - klo) >> sub */
    double *vals;            /* gathering: c values */
    uint64_t got;
    uint32_t *count;         /* refining: RACC_NB */
} rrange;

/* Bucket j of counts[nb] holding rank r: j and the count below it. */
static size_t s_bucket(const uint32_t *count, uint64_t r, uint64_t *below)
{
    size_t j = 0;
    *below = 0;
    while (j + 1 < RACC_NB && *below + count[j] <= r)
        *below += count[j++];
    return j;
}

static int s_add_rank(rrange *rg, size_t *nrg, size_t cap, size_t resp, uint64_t klo,
                      uint64_t khi, uint64_t c, uint64_t t, size_t slot)
{
    rrange *x = NULL;
    for (size_t k = 0; k < *nrg && !x; k++)
        if (!rg[k].done && rg[k].resp == resp && rg[k].klo == klo && rg[k].khi == khi)
            x = &rg[k];
    if (!x) {
        if (*nrg >= cap)
            return TS_ELIMIT;
        x = &rg[(*nrg)++];
        memset(x, 0, sizeof *x);
        x->resp = resp;
        x->klo = klo;
        x->khi = khi;
        x->c = c;
    }
    if (x->nt >= RACC_MAXT)
        return TS_ELIMIT;
    x->t[x->nt] = t;
    x->slot[x->nt++] = slot;
    return TS_OK;
}

/* Get ready for a pass: gather a small range, split a large one; a range
 * of one key is one value. */
static int s_prepare(rrange *x, double *slotv)
{
    if (x->klo == x->khi) {
        for (size_t q = 0; q < x->nt; q++)
            slotv[x->slot[q]] = select_unkey(x->klo);
        x->done = 1;
        return TS_OK;
    }
    if (x->c <= RACC_CAP) {
        x->vals = malloc((size_t)(x->c ? x->c : 1) * sizeof *x->vals);
        x->got = 0;
        return x->vals ? TS_OK : TS_ENOMEM;
    }
    unsigned s = 0;
    while (((x->khi - x->klo) >> s) >= RACC_NB)
        s++;
    x->sub = s;
    x->count = calloc(RACC_NB, sizeof *x->count);
    return x->count ? TS_OK : TS_ENOMEM;
}

/* After a pass: the ranks' values from the gathered ones, or each rank's
 * finer bucket as a new range. */
static int s_settle(rrange *rg, size_t *nrg, size_t cap, size_t k, double *slotv)
{
    rrange *x = &rg[k];
    if (x->vals) {
        int ok = x->got == x->c; /* else the rows changed under the histogram */
        if (ok) {
            gsl_sort(x->vals, 1, (size_t)x->c);
            for (size_t q = 0; q < x->nt; q++)
                slotv[x->slot[q]] = x->vals[x->t[q]];
        }
        free(x->vals);
        x->vals = NULL;
        x->done = 1;
        return ok ? TS_OK : TS_EIO;
    }
    rrange old = *x;
    uint64_t total = 0;
    x->done = 1;
    x->count = NULL;
    for (size_t j = 0; j < RACC_NB; j++)
        total += old.count[j];
    int rc = total == old.c ? TS_OK : TS_EIO;
    for (size_t q = 0; rc == TS_OK && q < old.nt; q++) {
        uint64_t below;
        size_t j = s_bucket(old.count, old.t[q], &below);
        uint64_t lo = old.klo + ((uint64_t)j << old.sub);
        uint64_t hi = lo + ((1ULL << old.sub) - 1);
        if (hi > old.khi || hi < lo)
            hi = old.khi;
        rc = s_add_rank(rg, nrg, cap, old.resp, lo, hi, old.count[j], old.t[q] - below,
                        old.slot[q]);
    }
    free(old.count);
    return rc;
}

/* One pass over the rows: every open range gathers or counts (a
 * response's ranges are disjoint; each value's key is made once, and only
 * a value in a histogram bucket holding an open range is compared with
 * the ranges: every range lies in one bucket), in row order; tap sees the
 * rows. The open ranges do not change during a pass: each response's are
 * listed once, at its start. */
static int s_pass(report_acc *a, rrange *rg, size_t nrg, report_rows_fn rows, void *ctx,
                  report_tap_fn tap, void *tctx)
{
    size_t nout = a->nout ? a->nout : 1;
    double *out = malloc((size_t)RACC_PASS_ROWS * nout * sizeof *out);
    int *st = malloc(RACC_PASS_ROWS * sizeof *st);
    size_t *open = malloc((nrg ? nrg : 1) * sizeof *open);
    size_t *o0 = malloc((a->nresp + 1) * sizeof *o0); /* response i's: open[o0[i] .. o0[i+1]-1] */
    uint8_t *flag = calloc(a->nresp * RACC_NB + 1, 1);
    int rc = out && st && open && o0 && flag ? TS_OK : TS_ENOMEM;
    for (size_t k = 0; rc == TS_OK && k < nrg; k++) {
        const rrange *x = &rg[k];
        const rhist *h = &a->hist[x->resp];
        uint64_t lo = x->klo >> h->shift, hi = x->khi >> h->shift;
        if (x->done)
            continue;
        if (lo < h->base)
            lo = h->base;
        if (hi > h->base + (RACC_NB - 1))
            hi = h->base + (RACC_NB - 1);
        for (uint64_t b = lo; b <= hi; b++)
            flag[x->resp * RACC_NB + (size_t)(b - h->base)] = 1;
    }
    for (size_t i = 0, no = 0; rc == TS_OK && i < a->nresp; i++) {
        o0[i] = no;
        for (size_t k = 0; k < nrg; k++)
            if (!rg[k].done && rg[k].resp == i)
                open[no++] = k;
        o0[i + 1] = no;
    }
    for (uint64_t r = 0; rc == TS_OK && r < a->nrows; r += RACC_PASS_ROWS) {
        size_t n = (size_t)(a->nrows - r < RACC_PASS_ROWS ? a->nrows - r : RACC_PASS_ROWS);
        if ((rc = rows(ctx, r, n, out, st)))
            break;
        if (tap)
            tap(tctx, r, n, out, nout, st);
        for (size_t i = 0; i < a->nresp; i++) {
            const size_t *op = open + o0[i], no = o0[i + 1] - o0[i];
            if (no == 0)
                continue;
            const rhist *h = &a->hist[i];
            const uint8_t *fl = flag + i * RACC_NB;
            const double *col = out + (size_t)a->ridx[i];
            const unsigned shift = h->shift;
            const uint64_t base = h->base;
            for (size_t j = 0; j < n; j++) {
                double v = col[j * nout];
                uint64_t key = select_key(v), b = (key >> shift) - base;
                if (b >= RACC_NB || !fl[b] || st[j] < 0 || !isfinite(v))
                    continue; /* in no open range, or no value */
                for (size_t q = 0; q < no; q++) {
                    rrange *x = &rg[op[q]];
                    if (key < x->klo || key > x->khi)
                        continue;
                    if (x->vals) {
                        if (x->got < x->c)
                            x->vals[x->got] = v;
                        x->got++;
                    } else
                        x->count[(key - x->klo) >> x->sub]++;
                }
            }
        }
    }
    free(out);
    free(st);
    free(open);
    free(o0);
    free(flag);
    return rc;
}

int report_acc_percentiles(report_acc *a, report_rows_fn rows, void *ctx, report_tap_fn tap,
                           void *tctx, const double *p, size_t np, double *out, int *have,
                           char *err, size_t errlen)
{
    size_t nslot = 0, cap = 4 * a->nresp * RACC_MAXT + 4, nrg = 0;
    int rc = TS_OK;
    for (size_t i = 0; i < a->nresp; i++)
        have[i] = 0;
    if (!a->hist || !rows || np > STATS_NPCT)
        return TS_OK;
    rrange *rg = calloc(cap, sizeof *rg);
    double *slotv = calloc(a->nresp * RACC_MAXT + 1, sizeof *slotv);
    if (!rg || !slotv) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory for the percentiles");
        goto out;
    }
    /* the ranks stats_quantile7 reads: lhs and lhs + 1 of each fraction */
    for (size_t i = 0; i < a->nresp && rc == TS_OK; i++) {
        const rhist *h = &a->hist[i];
        if (a->ridx[i] < 0 || h->n == 0)
            continue;
        for (size_t j = 0; j < np && rc == TS_OK; j++) {
            double delta;
            uint64_t lhs = stats_rank7(p[j], (size_t)h->n, &delta); /* as stats_quantile7 */
            for (uint64_t r = lhs; r <= lhs + 1 && r < h->n && rc == TS_OK; r++) {
                uint64_t below;
                size_t b = s_bucket(h->count, r, &below);
                uint64_t klo = (h->base + b) << h->shift;
                uint64_t khi = klo + ((1ULL << h->shift) - 1);
                rc = s_add_rank(rg, &nrg, cap, i, klo, khi, h->count[b], r - below, nslot);
                nslot++;
            }
        }
    }
    /* passes until every range is gathered: one, unless a bucket is full */
    for (int pass = 0; rc == TS_OK; pass++) {
        size_t open = 0;
        for (size_t k = 0; k < nrg && rc == TS_OK; k++)
            if (!rg[k].done && (rc = s_prepare(&rg[k], slotv)) == TS_OK && !rg[k].done)
                open++;
        if (rc || open == 0)
            break;
        if (pass > 8) {
            rc = TS_EIO;
            break;
        }
        if ((rc = s_pass(a, rg, nrg, rows, ctx, pass == 0 ? tap : NULL, tctx)))
            break;
        size_t n0 = nrg;
        for (size_t k = 0; k < n0 && rc == TS_OK; k++)
            if (!rg[k].done)
                rc = s_settle(rg, &nrg, cap, k, slotv);
    }
    if (rc == TS_EIO)
        rc = ts_err(err, errlen, TS_EIO,
                    "the stored rows do not match the values counted while they arrived");
    else if (rc == TS_ELIMIT)
        rc = ts_err(err, errlen, TS_ELIMIT, "too many percentile ranges");
    else if (rc == TS_ENOMEM)
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory for the percentiles");
    else if (rc)
        rc = ts_err(err, errlen, rc, "reading the result rows for the percentiles failed");
    if (rc)
        goto out;
    /* stats_quantile7's interpolation, rank by rank */
    nslot = 0;
    for (size_t i = 0; i < a->nresp; i++) {
        const rhist *h = &a->hist[i];
        if (a->ridx[i] < 0 || h->n == 0)
            continue;
        for (size_t j = 0; j < np; j++) {
            double delta;
            const size_t lhs = stats_rank7(p[j], (size_t)h->n, &delta);
            double lo = slotv[nslot++];
            if (lhs == h->n - 1)
                out[i * np + j] = lo;
            else
                out[i * np + j] = stats_between(lo, slotv[nslot++], delta);
        }
        have[i] = 1;
    }
out:
    for (size_t k = 0; rg && k < nrg; k++) {
        free(rg[k].vals);
        free(rg[k].count);
    }
    free(rg);
    free(slotv);
    return rc;
}
