/* bstudy.c - studies inside the broker: submit, resume, the row queue,
 * idempotent recording, finishing and failing. The transitions are listed
 * in broker.c's state diagram. */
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

#define BIT(s, r) ((s)->bits[(r) >> 3] & (1u << ((r) & 7)))
#define SETBIT(s, r) ((s)->bits[(r) >> 3] |= (uint8_t)(1u << ((r) & 7)))

bstudy *bstudy_find(broker_t *b, uint64_t id)
{
    for (bstudy *s = b->studies; s; s = s->next)
        if (s->rec.id == id)
            return s;
    return NULL;
}

int bstudy_active(const bstudy *s)
{
    return s->rec.state == PROTO_QUEUED || s->rec.state == PROTO_RUNNING;
}

int bstudy_has_work(const bstudy *s)
{
    return bstudy_active(s) && s->bits && (s->nrq > 0 || s->cursor < s->rec.rows_total);
}

static void s_release(bstudy *s)
{
    report_acc_destroy(&s->racc);
    free(s->stbuf);
    s->stbuf = NULL;
    s->stbuf_cap = 0;
    free(s->bits);
    s->bits = NULL;
    free(s->rq);
    s->rq = NULL;
    s->nrq = s->caprq = 0;
}

static void s_append(broker_t *b, bstudy *s)
{
    if (b->studies_tail)
        b->studies_tail->next = s;
    else
        b->studies = s;
    b->studies_tail = s;
}

static void s_free(bstudy *s)
{
    s_release(s);
    report_acc_destroy(&s->racc);
    plan_destroy(&s->plan);
    free(s->rec.spec);
    free(s->rec.driver);
    free(s);
}

void bstudy_remove(broker_t *b, bstudy *s)
{
    bstudy *prev = NULL;
    for (bstudy *x = b->studies; x && x != s; x = x->next)
        prev = x;
    if (prev)
        prev->next = s->next;
    else if (b->studies == s)
        b->studies = s->next;
    if (b->studies_tail == s)
        b->studies_tail = prev;
    if (b->rr == s)
        b->rr = prev;
    s_free(s);
}

void bstudy_release_plans(broker_t *b)
{
    for (bstudy *s = b->studies; s; s = s->next)
        if (s->plan && !bstudy_active(s))
            plan_destroy(&s->plan);
}

void bstudy_free_all(broker_t *b)
{
    for (bstudy *s = b->studies, *n; s; s = n) {
        n = s->next;
        s_free(s);
    }
    b->studies = b->studies_tail = b->rr = NULL;
}

/* Allocate the active state (bitmap, statistics) of a parsed study. */
static int s_activate(bstudy *s)
{
    uint64_t n = s->rec.rows_total;
    s->bits = calloc((size_t)(n / 8 + 1), 1);
    if (!s->bits)
        return TS_ENOMEM;
    s->cursor = 0;
    report_acc_destroy(&s->racc);
    if (s->plan && study_get_kind(plan_study(s->plan)) != STUDY_CAMPAIGN) {
        s->racc = report_acc_new(plan_study(s->plan), NULL, 0);
        if (!s->racc)
            return TS_ENOMEM;
    }
    return TS_OK;
}

static const plan_limits *s_plan_limits(broker_t *b, plan_limits *l)
{
    l->max_rows = b->conf.max_rows_per_study;
    l->max_spec_bytes = b->conf.max_msg_bytes;
    return l;
}

static size_t s_active_top(broker_t *b)
{
    size_t n = 0;
    for (bstudy *s = b->studies; s; s = s->next)
        n += bstudy_active(s) && s->rec.parent == 0;
    return n;
}

int bstudy_submit(broker_t *b, const char *spec, size_t len, uint64_t parent,
                  int64_t child_index, const char *group, bstudy **out, char *err,
                  size_t errlen)
{
    *out = NULL;
    if (parent == 0 && s_active_top(b) >= b->conf.max_studies_queued)
        return ts_err(err, errlen, TS_ELIMIT,
                      "%zu studies are queued or running, the limit (max_studies_queued); "
                      "wait for some to finish or cancel one", b->conf.max_studies_queued);
    plan_limits pl;
    plan_t *p = NULL;
    int rc = plan_parse(spec, len, s_plan_limits(b, &pl), &p, err, errlen);
    if (rc)
        return rc;
    if (plan_nrows(p) > b->conf.max_rows_per_study) {
        rc = ts_err(err, errlen, TS_ELIMIT,
                    "the study has %" PRIu64 " rows; this broker takes at most %" PRIu64
                    " (max_rows_per_study)", plan_nrows(p), b->conf.max_rows_per_study);
        plan_destroy(&p);
        return rc;
    }
    bstudy *s = calloc(1, sizeof *s);
    if (!s) {
        plan_destroy(&p);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    s->plan = p;
    s->model = plan_model(p);
    s->driver = driver_find(plan_kind(p));
    store_study *r = &s->rec;
    r->parent = parent;
    snprintf(r->name, sizeof r->name, "%s", plan_name(p));
    snprintf(r->kind, sizeof r->kind, "%s", plan_kind(p));
    snprintf(r->model, sizeof r->model, "%s", s->model ? s->model->name : "");
    snprintf(r->group, sizeof r->group, "%s", group ? group : "");
    r->child_index = child_index;
    r->state = PROTO_QUEUED;
    r->rows_total = plan_nrows(p);
    r->submitted = broker_wall();
    r->spec = malloc(len + 1);
    if (!r->spec || s_activate(s)) {
        s_free(s);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    memcpy(r->spec, spec, len);
    r->spec[len] = '\0';
    /* flush the batch first so a commit failure cannot be blamed on this study */
    bstudy_commit(b);
    rc = store_study_add(b->store, r, err, errlen);
    if (rc) {
        s_free(s);
        return rc;
    }
    s_append(b, s);
    /* the version of the model its rows are flown with, for a resume */
    if (s->model && store_study_note_put(b->store, r->id, "digest", model_digest(s->model), err,
                                         errlen) != TS_OK)
        slog(SLOG_WARN, "study %" PRIu64 ": %s", r->id, err);
    slog(SLOG_INFO, "study %" PRIu64 " \"%s\" (%s, %s, %" PRIu64 " rows%s) queued", r->id,
         r->name, r->kind, r->model, r->rows_total, parent ? ", child" : "");
    *out = s;
    if (s->driver && r->rows_total == 0) {
        char e2[TS_ERRLEN];
        r->state = PROTO_RUNNING;
        r->started = broker_wall();
        s->run_t0 = broker_now();
        s->dirty = 1;
        if (s->driver->start(b, s, e2, sizeof e2))
            bstudy_fail(b, s, "%s", e2);
    } else if (r->rows_total == 0)
        bstudy_finish(b, s, NULL);
    return TS_OK;
}

/* The model status index of a stored status name (unknown ones, such as
 * "lost" or "invalid_input", count as the report's "unknown"). */
static int s_status_index(const bstudy *s, const char *status)
{
    if (!status)
        return 0;
    int k = s->model ? model_status_index(s->model, status) : -1;
    return k > 0 ? k : (int)(s->model ? s->model->nstatuses : 1);
}

/* ---- resume --------------------------------------------------------- */

typedef struct {
    broker_t *b;
    bstudy *s;
} s_scan_ctx;

static int s_scan_row(void *ud, uint64_t row, const char *status, const char *reason,
                      const double *out, size_t nout)
{
    (void)reason;
    bstudy *s = ((s_scan_ctx *)ud)->s;
    if (row >= s->rec.rows_total || BIT(s, row))
        return 0;
    SETBIT(s, row);
    s->rec.rows_done++;
    if (status)
        s->rec.rows_failed++;
    if (s->racc && s->model && nout >= s->model->noutputs) {
        int st = s_status_index(s, status);
        report_acc_add_rows(s->racc, row, 1, out, nout, &st);
    }
    return 0;
}

static int s_load_one(void *ud, store_study *st)
{
    broker_t *b = ud;
    bstudy *s = calloc(1, sizeof *s);
    if (!s) {
        free(st->spec);
        free(st->driver);
        return 1;
    }
    s->rec = *st;
    s_append(b, s);
    return 0;
}

/* A resumed study flies the version of its model it was submitted with:
 * rows of two versions never mix in one study. */
static int s_same_model(broker_t *b, bstudy *s, char *err, size_t errlen)
{
    char was[PROTO_DIGEST_HEX + 8] = "", e2[TS_ERRLEN];
    const char *now = model_digest(s->model);
    int rc = store_study_note_get(b->store, s->rec.id, "digest", was, sizeof was, e2, sizeof e2);
    if (rc == TS_ENOTFOUND) { /* a store of before: this version from now on */
        if (store_study_note_put(b->store, s->rec.id, "digest", now, e2, sizeof e2))
            slog(SLOG_WARN, "study %" PRIu64 ": %s", s->rec.id, e2);
        return TS_OK;
    }
    if (rc)
        return ts_err(err, errlen, rc, "%s", e2);
    if (strcmp(was, now) != 0)
        return ts_err(err, errlen, TS_EINVAL,
                      "model '%s' changed since the study was submitted (digest %.12s..., now "
                      "%.12s...): its rows would mix two versions of the model; submit the "
                      "study again",
                      s->model->name, was, now);
    return TS_OK;
}

int bstudy_load_all(broker_t *b, char *err, size_t errlen)
{
    int rc = store_studies_load(b->store, s_load_one, b, err, errlen);
    if (rc)
        return rc;
    size_t resumed = 0;
    for (bstudy *s = b->studies; s; s = s->next) {
        if (!bstudy_active(s))
            continue;
        char e2[TS_ERRLEN];
        plan_limits pl;
        if (plan_parse(s->rec.spec, strlen(s->rec.spec), s_plan_limits(b, &pl), &s->plan, e2,
                       sizeof e2)) {
            s->driver = NULL;
            bstudy_fail(b, s, "cannot resume: the stored spec no longer parses: %s", e2);
            continue;
        }
        s->model = plan_model(s->plan);
        s->driver = driver_find(plan_kind(s->plan));
        if (s->model && s_same_model(b, s, e2, sizeof e2)) {
            s->driver = NULL;
            bstudy_fail(b, s, "cannot resume: %s", e2);
            continue;
        }
        if (plan_nrows(s->plan) != s->rec.rows_total || s_activate(s)) {
            bstudy_fail(b, s, "cannot resume: the spec now gives %" PRIu64
                        " rows, the store says %" PRIu64, plan_nrows(s->plan),
                        s->rec.rows_total);
            continue;
        }
        s->rec.rows_done = s->rec.rows_failed = 0;
        s_scan_ctx c = {b, s};
        long long n = store_results_scan(b->store, s->rec.id, 0, 0, s_scan_row, &c, e2,
                                         sizeof e2);
        if (n < 0) {
            bstudy_fail(b, s, "cannot resume: %s", e2);
            continue;
        }
        s->run_t0 = broker_now();
        s->run_done0 = s->rec.rows_done;
        s->dirty = 1;
        resumed++;
        slog(SLOG_INFO, "study %" PRIu64 " \"%s\" resumed: %" PRIu64 " of %" PRIu64
             " rows stored", s->rec.id, s->rec.name, s->rec.rows_done, s->rec.rows_total);
    }
    /* studies whose rows were all stored before the crash, and parents */
    for (bstudy *s = b->studies; s; s = s->next) {
        if (!bstudy_active(s))
            continue;
        if (s->rec.rows_total > 0 && s->rec.rows_done == s->rec.rows_total)
            bstudy_check_done(b, s);
        else if (s->driver && s->rec.rows_total == 0) {
            char e2[TS_ERRLEN];
            if (s->driver->start(b, s, e2, sizeof e2) ||
                s->driver->on_child_done(b, s, NULL, e2, sizeof e2))
                bstudy_fail(b, s, "%s", e2);
        }
    }
    if (resumed)
        slog(SLOG_INFO, "%zu unfinished studies resumed", resumed);
    bstudy_commit(b);
    return TS_OK;
}

/* ---- the row queue --------------------------------------------------- */

static int s_cmp_row(const void *a, const void *b)
{
    const uint64_t *x = a, *y = b;
    return *x < *y ? -1 : *x > *y;
}

size_t bstudy_take(bstudy *s, size_t max, uint64_t *rows, uint32_t *attempts)
{
    size_t k = 0;
    int sorted = 1;
    while (k < max && s->nrq > 0) {
        brow r = s->rq[s->nrq - 1];
        if (BIT(s, r.row)) {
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
            if (BIT(s, r))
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
        if (r >= s->rec.rows_total || BIT(s, r)) {
            i++;
            continue;
        }
        /* a run of consecutive rows, none stored yet: one chunk */
        size_t k = i + 1;
        while (k < n && rows[k] == rows[k - 1] + 1 && rows[k] < s->rec.rows_total &&
               !BIT(s, rows[k]))
            k++;
        int rc = store_results_put(b->store, s->rec.id, r, k - i, out + i * nout, nout, err,
                                   sizeof err);
        for (size_t j = i; rc >= 0 && j < k; j++)
            if (status && status[j])
                rc = store_failure_put(b->store, s->rec.id, rows[j], status[j],
                                       reason ? reason[j] : NULL, err, sizeof err);
        if (rc < 0) {
            bstudy_fail(b, s, "%s", err);
            return rc;
        }
        int *sti = s->racc && status ? s_status_buf(s, k - i) : NULL;
        for (size_t j = i; j < k; j++) {
            SETBIT(s, rows[j]);
            const char *st = status ? status[j] : NULL;
            s->rec.rows_done++;
            if (st)
                s->rec.rows_failed++;
            if (sti)
                sti[j - i] = s_status_index(s, st);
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
    if (!bstudy_active(s) || !s->bits || row >= s->rec.rows_total || BIT(s, row))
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

/* ---- the report ------------------------------------------------------ */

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
} s_rows_ctx;

static int s_fail_row(void *ud, uint64_t row, const char *status, const char *reason,
                      const double *out, size_t nout)
{
    (void)reason, (void)out, (void)nout;
    s_rows_ctx *c = ud;
    if (row < c->first || row >= c->first + c->n)
        return 1;
    if (status)
        c->status[row - c->first] = s_status_index(c->s, status);
    return 0;
}

static int s_rows_fn(void *ctx, uint64_t first, size_t n, double *out, int *status)
{
    s_rows_ctx *c = ctx;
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
                                    &c->cnout, &c->cout, NULL, 0);
            if (rc == TS_ENOTFOUND || (rc == 0 && row >= c->cfirst + c->cn)) {
                /* no result for this row, nor for any before the next chunk
                 * (a cancelled study's rows are sparse: one look-up a gap) */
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
                                           NULL, 0);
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
        int rc = plan_parse(s->rec.spec, strlen(s->rec.spec), s_plan_limits(b, &pl), &s->plan,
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
    int rc = report_build(plan_study(s->plan), acc, s_rows_fn, &c, out, err, errlen);
    report_acc_destroy(&acc);
    free(c.cout);
    return rc;
}

/* ---- ends of a study's life ----------------------------------------- */

static void s_wake_parent(broker_t *b, bstudy *s)
{
    if (!s->rec.parent)
        return;
    bstudy *p = bstudy_find(b, s->rec.parent);
    if (!p || !bstudy_active(p) || !p->driver)
        return;
    char e2[TS_ERRLEN];
    if (p->driver->on_child_done(b, p, s, e2, sizeof e2))
        bstudy_fail(b, p, "%s", e2);
}

void bstudy_finish(broker_t *b, bstudy *s, cJSON *tables)
{
    if (!bstudy_active(s)) {
        cJSON_Delete(tables);
        return;
    }
    char err[TS_ERRLEN];
    if (!tables && s->plan && bstudy_report(b, s, &tables, err, sizeof err)) {
        bstudy_fail(b, s, "the analysis failed: %s", err);
        return;
    }
    if (tables) {
        char *txt = cJSON_PrintUnformatted(tables);
        cJSON_Delete(tables);
        if (!txt || store_analysis_put(b->store, s->rec.id, txt, err, sizeof err)) {
            free(txt);
            bstudy_fail(b, s, "storing the analysis failed: %s", txt ? err : "out of memory");
            return;
        }
        free(txt);
    }
    s->rec.state = PROTO_DONE;
    s->rec.finished = broker_wall();
    s->rec.message[0] = '\0';
    s->dirty = 1;
    s_release(s);
    bstudy_commit(b);
    slog(SLOG_INFO, "study %" PRIu64 " \"%s\" done: %" PRIu64 " rows, %" PRIu64 " failed",
         s->rec.id, s->rec.name, s->rec.rows_done, s->rec.rows_failed);
    s_wake_parent(b, s);
}

void bstudy_check_done(broker_t *b, bstudy *s)
{
    if (!bstudy_active(s) || s->rec.rows_total == 0 || s->rec.rows_done < s->rec.rows_total)
        return;
    slog(SLOG_INFO, "study %" PRIu64 " \"%s\": all %" PRIu64 " rows stored, analysing",
         s->rec.id, s->rec.name, s->rec.rows_total);
    if (s->driver) {
        char e2[TS_ERRLEN];
        s_release(s);
        if (s->driver->start(b, s, e2, sizeof e2))
            bstudy_fail(b, s, "%s", e2);
        return;
    }
    bstudy_finish(b, s, NULL);
}

void bstudy_fail(broker_t *b, bstudy *s, const char *fmt, ...)
{
    if (!bstudy_active(s))
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->rec.message, sizeof s->rec.message, fmt, ap);
    va_end(ap);
    s->rec.state = PROTO_FAILED;
    s->rec.finished = broker_wall();
    s->dirty = 1;
    s_release(s);
    slog(SLOG_WARN, "study %" PRIu64 " \"%s\" failed: %s", s->rec.id, s->rec.name,
         s->rec.message);
    for (bstudy *c = b->studies; c; c = c->next)
        if (c->rec.parent == s->rec.id && bstudy_active(c))
            bstudy_cancel(b, c, "its parent study failed");
    s_wake_parent(b, s);
}

int bstudy_cancel(broker_t *b, bstudy *s, const char *why)
{
    if (!bstudy_active(s))
        return 0;
    s->rec.state = PROTO_CANCELLED_STATE;
    s->rec.finished = broker_wall();
    snprintf(s->rec.message, sizeof s->rec.message, "%s", why);
    s->dirty = 1;
    s_release(s);
    slog(SLOG_INFO, "study %" PRIu64 " \"%s\" cancelled: %s", s->rec.id, s->rec.name, why);
    for (bstudy *c = b->studies; c; c = c->next)
        if (c->rec.parent == s->rec.id && bstudy_active(c))
            bstudy_cancel(b, c, "its parent study was cancelled");
    s_wake_parent(b, s);
    return 1;
}

/* Why a study with rows to fly waits: no connected worker has its model
 * (with the broker's digest). "" when some worker serves it. */
static void s_waiting(broker_t *b, const bstudy *s, char *buf, size_t len)
{
    size_t other = 0;
    const char *od = NULL;
    buf[0] = '\0';
    if (!s->model || !bstudy_active(s) || !bstudy_has_work(s) ||
        bwork_serving(b, s->model, &other, &od) > 0)
        return;
    const char *d = model_digest(s->model);
    if (other)
        snprintf(buf, len,
                 "waiting for a worker with model '%s' (digest %s); %zu connected worker%s %s "
                 "another version of it (digest %s)",
                 s->model->name, d, other, other == 1 ? "" : "s", other == 1 ? "has" : "have",
                 od ? od : "?");
    else
        snprintf(buf, len, "waiting for a worker with model '%s' (digest %s)", s->model->name, d);
}

void bstudy_info(broker_t *b, const bstudy *s, proto_study *in)
{
    memset(in, 0, sizeof *in);
    in->id = s->rec.id;
    in->parent = s->rec.parent;
    snprintf(in->name, sizeof in->name, "%s", s->rec.name);
    snprintf(in->kind, sizeof in->kind, "%s", s->rec.kind);
    snprintf(in->model, sizeof in->model, "%s", s->rec.model);
    snprintf(in->message, sizeof in->message, "%s", s->rec.message);
    if (!in->message[0])
        s_waiting(b, s, in->message, sizeof in->message);
    in->state = (proto_state)s->rec.state;
    in->rows_total = s->rec.rows_total;
    in->rows_done = s->rec.rows_done;
    in->rows_failed = s->rec.rows_failed;
    double now = broker_now();
    in->eta = -1;
    if (s->rec.started > 0) {
        double end = s->rec.finished > 0 ? s->rec.finished : broker_wall();
        in->elapsed = end - s->rec.started;
        if (in->elapsed < 0)
            in->elapsed = 0;
    }
    if (bstudy_active(s) && s->run_t0 > 0 && now > s->run_t0) {
        in->rate = (double)(s->rec.rows_done - s->run_done0) / (now - s->run_t0);
        if (in->rate > 0)
            in->eta = (double)(s->rec.rows_total - s->rec.rows_done) / in->rate;
    } else if (in->elapsed > 0)
        in->rate = (double)s->rec.rows_done / in->elapsed;
    if (s->rec.state == PROTO_DONE)
        in->eta = 0;
    for (bstudy *c = b->studies; c; c = c->next)
        in->children += c->rec.parent == s->rec.id;
}

void bstudy_commit(broker_t *b)
{
    char err[TS_ERRLEN];
    int rc = TS_OK;
    for (bstudy *s = b->studies; s && rc == TS_OK; s = s->next)
        if (s->dirty)
            rc = store_study_update(b->store, &s->rec, err, sizeof err);
    if (rc == TS_OK)
        rc = store_commit(b->store, err, sizeof err);
    b->last_commit = broker_now();
    if (rc == TS_OK) {
        for (bstudy *s = b->studies; s; s = s->next)
            s->dirty = 0, s->uncommitted = 0;
        return;
    }
    slog(SLOG_ERROR, "%s", err);
    store_commit(b->store, NULL, 0); /* roll back what is left */
    for (bstudy *s = b->studies; s; s = s->next)
        if (s->uncommitted) {
            s->uncommitted = 0;
            bstudy_fail(b, s, "the store failed while recording its results: %s", err);
        }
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
