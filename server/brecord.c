/* brecord.c - a study's rows inside the broker: the row queue (fresh rows
 * from the cursor, re-queued rows of lost jobs first) and idempotent
 * recording (the done bitmap drops duplicates; each run of new consecutive
 * rows is one store chunk and goes to the streaming accumulators). See
 * broker_int.h. */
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


static int s_cmp_row(const void *a, const void *b)
{
    const uint64_t *x = a, *y = b;
    return *x < *y ? -1 : *x > *y;
}

int bstudy_next_alone(const bstudy *s)
{
    for (size_t i = s->nrq; i > 0; i--)
        if (!BSTUDY_BIT(s, s->rq[i - 1].row))
            return ATTEMPT_LEVEL(s->rq[i - 1].attempts) >= 4;
    return 0;
}

size_t bstudy_take(bstudy *s, size_t max, uint64_t *rows, uint32_t *attempts)
{
    size_t k = 0;
    int sorted = 1;
    while (k < max && s->nrq > 0) {
        brow r = s->rq[s->nrq - 1];
        if (BSTUDY_BIT(s, r.row)) {
            s->nrq--;
            continue;
        }
        /* rows of a lost job fly in smaller jobs (see s_job_requeue) */
        if (k == 0 && ATTEMPT_LEVEL(r.attempts) > 0 && ATTEMPT_JOB_ROWS(ATTEMPT_LEVEL(r.attempts)) < max)
            max = ATTEMPT_JOB_ROWS(ATTEMPT_LEVEL(r.attempts));
        s->nrq--;
        if (k && r.row < rows[k - 1])
            sorted = 0;
        rows[k] = r.row;
        attempts[k++] = r.attempts;
    }
    if (!sorted) {
        /* sort (row, attempts) pairs by row: pack attempts next to the row */
        uint64_t(*pairs)[2] = malloc(k * sizeof *pairs);
        if (pairs) {
            for (size_t i = 0; i < k; i++) {
                pairs[i][0] = rows[i];
                pairs[i][1] = attempts[i];
            }
            qsort(pairs, k, sizeof *pairs, s_cmp_row);
            for (size_t i = 0; i < k; i++) {
                rows[i] = pairs[i][0];
                attempts[i] = (uint32_t)pairs[i][1];
            }
            free(pairs);
        } else
            qsort(rows, k, sizeof *rows, s_cmp_row), memset(attempts, 0, k * sizeof *attempts);
    }
    /* fresh rows only when no re-queued ones were taken, so rows stay increasing */
    if (k == 0) {
        while (k < max && s->cursor < s->rec.rows_total) {
            uint64_t r = s->cursor++;
            if (BSTUDY_BIT(s, r))
                continue;
            rows[k] = r;
            attempts[k++] = 0;
        }
    }
    s->inflight += k;
    return k;
}

/* Scratch for the status indices of a run of rows (NULL if out of memory). */
static int *s_status_buf(bstudy *s, size_t n)
{
    if (n > s->stbuf_cap) {
        int *p = realloc(s->stbuf, n * sizeof *p);
        if (!p)
            return NULL;
        s->stbuf = p;
        s->stbuf_cap = n;
    }
    return s->stbuf;
}

int bstudy_record_block(broker_t *b, bstudy *s, const uint64_t *rows, size_t n,
                        char *const *status, char *const *reason, const double *out,
                        size_t nout)
{
    if (!bstudy_active(s) || !s->bits)
        return 0;
    char err[TS_ERRLEN];
    int stored = 0;
    for (size_t i = 0; i < n;) {
        uint64_t r = rows[i];
        if (r >= s->rec.rows_total || BSTUDY_BIT(s, r)) {
            i++;
            continue;
        }
        /* a run of consecutive rows, none stored yet: one chunk */
        size_t k = i + 1;
        while (k < n && rows[k] == rows[k - 1] + 1 && rows[k] < s->rec.rows_total &&
               !BSTUDY_BIT(s, rows[k]))
            k++;
        int rc = store_results_put(b->store, s->rec.id, r, k - i, out + i * nout, nout, err,
                                   sizeof err);
        for (size_t j = i; rc >= 0 && j < k; j++)
            if (status && status[j])
                rc = store_failure_put(b->store, s->rec.id, rows[j], status[j],
                                       reason ? reason[j] : NULL, err, sizeof err);
        if (rc < 0) {
            /* the batch is rolled back: the rows of every study in it */
            slog(SLOG_ERROR, "%s", err);
            store_rollback(b->store);
            bstudy_batch_lost(b, err);
            /* failed there already when it had rows in the batch; else
             * here, with the same reason */
            bstudy_fail(b, s, BSTUDY_STORE_LOST "%s", err);
            return rc;
        }
        int *sti = s->racc && status ? s_status_buf(s, k - i) : NULL;
        for (size_t j = i; j < k; j++) {
            BSTUDY_SETBIT(s, rows[j]);
            const char *st = status ? status[j] : NULL;
            s->rec.rows_done++;
            if (st)
                s->rec.rows_failed++, s->uncommitted_failed++;
            if (sti)
                sti[j - i] = bstudy_status_index(s, st);
        }
        /* the streaming analysis: the same bits in any arrival order */
        if (s->racc && ((status && !sti) ||
                        report_acc_add_rows(s->racc, r, k - i, out + i * nout, nout, sti)))
            report_acc_destroy(&s->racc); /* the end reads the rows back instead */
        s->uncommitted += k - i;
        b->rows_recorded += k - i;
        stored += (int)(k - i);
        s->dirty = 1;
        i = k;
    }
    return stored;
}

int bstudy_record(broker_t *b, bstudy *s, uint64_t row, const char *status,
                  const char *reason, const double *out)
{
    char *st[1] = {(char *)status}, *why[1] = {(char *)reason};
    return bstudy_record_block(b, s, &row, 1, st, why, out, s->model ? s->model->noutputs : 0);
}

void bstudy_requeue(broker_t *b, bstudy *s, uint64_t row, uint32_t attempts)
{
    if (!bstudy_active(s) || !s->bits || row >= s->rec.rows_total || BSTUDY_BIT(s, row))
        return;
    if (ATTEMPT_CHARGED(attempts) >= (uint32_t)b->conf.max_attempts) {
        char why[128];
        snprintf(why, sizeof why,
                 "lost %u times flying alone (its worker died or timed out each time)",
                 ATTEMPT_CHARGED(attempts));
        double nan_out[PROTO_MAX_COLS];
        for (size_t j = 0; j < PROTO_MAX_COLS; j++)
            nan_out[j] = NAN;
        bstudy_record(b, s, row, "lost", why, nan_out);
        return;
    }
    if (s->nrq == s->caprq) {
        size_t cap = s->caprq ? s->caprq * 2 : 1024;
        brow *n = realloc(s->rq, cap * sizeof *n);
        if (!n) {
            bstudy_fail(b, s, "out of memory re-queueing rows");
            return;
        }
        s->rq = n;
        s->caprq = cap;
    }
    s->rq[s->nrq].row = row;
    s->rq[s->nrq++].attempts = attempts;
}

