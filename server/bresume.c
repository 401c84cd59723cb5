/* bresume.c - the broker's studies at start: every stored study loaded,
 * the queued and running ones resumed from their stored rows (their done
 * bitmap and streaming accumulators rebuilt, nothing stored flown again),
 * refused when their spec no longer parses or their model changed. See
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


typedef struct {
    broker_t *b;
    bstudy *s;
} s_scan_ctx;

static int s_scan_row(void *ud, uint64_t row, const char *status, const char *reason,
                      const double *out, size_t nout)
{
    (void)reason;
    bstudy *s = ((s_scan_ctx *)ud)->s;
    if (row >= s->rec.rows_total || BSTUDY_BIT(s, row))
        return 0;
    BSTUDY_SETBIT(s, row);
    s->rec.rows_done++;
    if (status)
        s->rec.rows_failed++;
    if (s->racc && s->model && nout >= s->model->noutputs) {
        int st = bstudy_status_index(s, status);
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
    bstudy_append(b, s);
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
        if (plan_parse(s->rec.spec, strlen(s->rec.spec), bstudy_plan_limits(b, &pl), &s->plan, e2,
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
        if (plan_nrows(s->plan) != s->rec.rows_total || bstudy_activate(s)) {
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

