/* breport.c - a study's tables inside the broker: the report built from
 * its stored rows on the loop (bstudy_report: composite drivers, and the
 * fallback when the analysis thread is not running; banalysis.c does the
 * rest off the loop) and the stored tables read back. A design study
 * whose every row went to its streaming accumulators (s->racc) reads no
 * row here (core/report_design.h). See broker_int.h. */
#include "server/broker_int.h"

#include "base/err.h"
#include "core/report.h"
#include "core/study.h"
#include "model/registry.h"
#include "server/driver.h"
#include "server/slog.h"

#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>


/* Row source for report_build: reads whole chunks and keeps the last one,
 * since the report asks for consecutive batches; failures come from a
 * scan of the (few) failed rows in the batch range. */
typedef struct {
    broker_t *b;
    bstudy *s;
    size_t nout;
    uint64_t cfirst, cn;      /* cached chunk */
    size_t cnout;
    double *cout;
    int *status;              /* current batch */
    uint64_t first, n;
    uint64_t gap_lo, gap_hi;  /* rows known to have no result: [lo, hi) */
    uint64_t read;            /* rows asked for */
    char why[512];            /* the store's reason a read failed */
} s_rows_ctx;

static int s_fail_row(void *ud, uint64_t row, const char *status, const char *reason,
                      const double *out, size_t nout)
{
    (void)reason, (void)out, (void)nout;
    s_rows_ctx *c = ud;
    if (row < c->first || row >= c->first + c->n)
        return 1;
    if (status)
        c->status[row - c->first] = bstudy_status_index(c->s, status);
    return 0;
}

static int s_rows_fn(void *ctx, uint64_t first, size_t n, double *out, int *status)
{
    s_rows_ctx *c = ctx;
    c->read += n;
    for (size_t i = 0; i < n; i++)
        status[i] = -1;
    for (size_t i = 0; i < n * c->nout; i++)
        out[i] = NAN;
    int any_failed = c->s->rec.rows_failed > 0;
    for (size_t i = 0; i < n;) {
        uint64_t row = first + i;
        if (row >= c->gap_lo && row < c->gap_hi) { /* no result up to gap_hi */
            uint64_t skip = c->gap_hi - row;
            i = skip < n - i ? i + (size_t)skip : n;
            continue;
        }
        if (!c->cout || row < c->cfirst || row >= c->cfirst + c->cn) {
            free(c->cout);
            c->cout = NULL;
            int rc = store_chunk_at(c->b->store, c->s->rec.id, row, &c->cfirst, &c->cn,
                                    &c->cnout, &c->cout, c->why, sizeof c->why);
            if (rc == TS_ENOTFOUND || (rc == 0 && row >= c->cfirst + c->cn)) {
                /* no result for this row, nor for any before the next chunk
                 * (a cancelled study's rows are sparse: one look-up a gap) */
                c->why[0] = '\0';
                uint64_t next = UINT64_MAX;
                if (store_chunk_next(c->b->store, c->s->rec.id, row, &next, NULL, 0) < 0)
                    next = row + 1;
                c->gap_lo = row;
                c->gap_hi = next;
                continue;
            }
            if (rc)
                return rc;
        }
        size_t k = (size_t)(row - c->cfirst), m = c->nout < c->cnout ? c->nout : c->cnout;
        for (; i < n && k < c->cn; i++, k++) {
            memcpy(out + i * c->nout, c->cout + k * c->cnout, m * sizeof *out);
            status[i] = 0;
        }
    }
    if (any_failed) {
        c->status = status;
        c->first = first;
        c->n = n;
        long long got = store_results_scan(c->b->store, c->s->rec.id, first, n, s_fail_row, c,
                                           c->why, sizeof c->why);
        if (got < 0)
            return (int)got;
    }
    return 0;
}

int bstudy_report(broker_t *b, bstudy *s, cJSON **out, char *err, size_t errlen)
{
    *out = NULL;
    if (!s->plan) {
        /* an ended study's spec was released (bstudy_release_plans) */
        plan_limits pl;
        int rc = plan_parse(s->rec.spec, strlen(s->rec.spec), bstudy_plan_limits(b, &pl), &s->plan,
                            err, errlen);
        if (rc)
            return rc;
        s->model = plan_model(s->plan);
    }
    if (!s->model)
        return ts_err(err, errlen, TS_EINVAL, "study %" PRIu64 " has no model", s->rec.id);
    if (store_pending(b->store))
        bstudy_commit(b);
    s_rows_ctx c;
    memset(&c, 0, sizeof c);
    c.b = b;
    c.s = s;
    c.nout = s->model->noutputs;
    /* The streaming accumulators (s->racc, taken) give the same bits as
     * the rows read back in row order, however the study was flown; the
     * rows are read once more for the exact percentiles. */
    report_acc *acc = s->racc;
    s->racc = NULL;
    double t0 = broker_now();
    int rc = report_build(plan_study(s->plan), acc, s_rows_fn, &c, out, err, errlen);
    if (rc != TS_OK && c.why[0]) /* which rows, which file, why: not just "failed" */
        ts_err(err, errlen, rc, "%s", c.why);
    report_acc_destroy(&acc);
    if (rc == TS_OK)
        slog(SLOG_INFO, "study %" PRIu64 " \"%s\": tables built on the loop in %.3f s (%" PRIu64
             " rows read back)", s->rec.id, s->rec.name, broker_now() - t0, c.read);
    free(c.cout);
    return rc;
}

int bstudy_tables_read(broker_t *b, const bstudy *s, cJSON **out, char *err, size_t errlen)
{
    int rc = 0;
    char e2[TS_ERRLEN] = "";
    *out = NULL;
    char *t = store_analysis_get(b->store, s->rec.id, &rc, e2, sizeof e2);
    if (!t)
        return rc == TS_ENOTFOUND ? TS_OK
                                  : ts_err(err, errlen, TS_EIO,
                                           "the tables of study %" PRIu64 " cannot be read from "
                                           "the store: %s", s->rec.id, e2);
    *out = cJSON_Parse(t);
    free(t);
    if (!*out)
        return ts_err(err, errlen, TS_EIO,
                      "the stored tables of study %" PRIu64 " cannot be read: they are not "
                      "valid JSON (the store is damaged; its rows are still served with "
                      "--rows and --csv)", s->rec.id);
    return TS_OK;
}

cJSON *bstudy_tables(broker_t *b, const bstudy *s)
{
    int rc = 0;
    char *t = store_analysis_get(b->store, s->rec.id, &rc, NULL, 0);
    if (!t)
        return NULL;
    cJSON *j = cJSON_Parse(t);
    free(t);
    return j;
}

