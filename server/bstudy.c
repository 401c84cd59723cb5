/* bstudy.c - studies inside the broker: the list, submit, the ends of a
 * study's life (finish, done, fail, cancel), status and commits. The
 * transitions are listed in broker.c's state diagram. The rest of a
 * study's life: brecord.c (the row queue and idempotent recording),
 * bresume.c (studies loaded and resumed at start), breport.c (its tables:
 * the report from stored rows, stored tables read back). */
#include "server/broker_int.h"

#include "base/err.h"
#include "base/jsonprint.h"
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
#include <sys/resource.h>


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

void bstudy_release(bstudy *s)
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

void bstudy_append(broker_t *b, bstudy *s)
{
    if (b->studies_tail)
        b->studies_tail->next = s;
    else
        b->studies = s;
    b->studies_tail = s;
}

static void s_free(bstudy *s)
{
    bstudy_release(s);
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
int bstudy_activate(bstudy *s)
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

const plan_limits *bstudy_plan_limits(broker_t *b, plan_limits *l)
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
    int rc = plan_parse(spec, len, bstudy_plan_limits(b, &pl), &p, err, errlen);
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
    if (!r->spec || bstudy_activate(s)) {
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
    bstudy_append(b, s);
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
int bstudy_status_index(const bstudy *s, const char *status)
{
    if (!status)
        return 0;
    int k = s->model ? model_status_index(s->model, status) : -1;
    return k > 0 ? k : (int)(s->model ? s->model->nstatuses : 1);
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
    if (!tables && s->plan) {
        /* off the loop when the thread runs: banalysis_collect ends it */
        if (banalysis_finish(b, s) == TS_OK)
            return;
        if (bstudy_report(b, s, &tables, err, sizeof err)) {
            bstudy_fail(b, s, "the analysis failed: %s", err);
            return;
        }
    }
    char *txt = NULL;
    if (tables) {
        txt = json_print_exact(tables);
        cJSON_Delete(tables);
        if (!txt) {
            bstudy_fail(b, s, "storing the analysis failed: out of memory");
            return;
        }
    }
    bstudy_done(b, s, txt);
    free(txt);
}

void bstudy_done(broker_t *b, bstudy *s, const char *tables)
{
    char err[TS_ERRLEN];
    if (!bstudy_active(s))
        return;
    if (tables && store_analysis_put(b->store, s->rec.id, tables, err, sizeof err)) {
        bstudy_fail(b, s, "storing the analysis failed: %s", err);
        return;
    }
    s->rec.state = PROTO_DONE;
    s->rec.finished = broker_wall();
    s->rec.message[0] = '\0';
    s->dirty = 1;
    bstudy_release(s);
    if (bstudy_commit_err(b, err, sizeof err) != TS_OK) {
        /* its state and its tables went with the rolled-back batch: not
         * done (it is written as failed at the next commit, or analysed
         * again at the next start if none comes) */
        s->rec.state = PROTO_FAILED;
        snprintf(s->rec.message, sizeof s->rec.message,
                 "storing its tables failed: %.300s (its rows are stored: tsimoa analyze-study "
                 "%" PRIu64 " once the store is healthy)", err, s->rec.id);
        s->dirty = 1;
        slog(SLOG_WARN, "study %" PRIu64 " \"%s\" failed: %s", s->rec.id, s->rec.name,
             s->rec.message);
        s_wake_parent(b, s);
        return;
    }
    slog(SLOG_INFO, "study %" PRIu64 " \"%s\" done: %" PRIu64 " rows, %" PRIu64 " failed",
         s->rec.id, s->rec.name, s->rec.rows_done, s->rec.rows_failed);
    s_wake_parent(b, s);
}

void bstudy_check_done(broker_t *b, bstudy *s)
{
    if (!bstudy_active(s) || s->analysing || s->rec.rows_total == 0 ||
        s->rec.rows_done < s->rec.rows_total)
        return;
    /* the broker's CPU time at this moment: what the flight of the rows
     * cost it, before the analysis (bench/fanout.sh reads it) */
    struct rusage ru;
    double cpu = -1;
    if (getrusage(RUSAGE_SELF, &ru) == 0)
        cpu = (double)ru.ru_utime.tv_sec + (double)ru.ru_stime.tv_sec +
              1e-6 * (double)(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
    slog(SLOG_INFO, "study %" PRIu64 " \"%s\": all %" PRIu64 " rows stored, analysing "
         "(broker CPU %.3f s since it started)", s->rec.id, s->rec.name, s->rec.rows_total,
         cpu);
    if (s->driver) {
        char e2[TS_ERRLEN];
        /* the driver's report (drv_robust) takes the accumulators: its
         * design tables need no row read back */
        struct report_acc *acc = s->racc;
        s->racc = NULL;
        bstudy_release(s);
        s->racc = acc;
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
    bstudy_release(s);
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
    bstudy_release(s);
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
                 "another version of it (digest %s): give the worker hosts the broker's files "
                 "of the model and restart them",
                 s->model->name, d, other, other == 1 ? "" : "s", other == 1 ? "has" : "have",
                 od ? od : "?");
    else if (!s->model->src) /* built in: every tsimoa-worker of this version has it */
        snprintf(buf, len, "waiting for a worker with model '%s' (digest %s): start a worker "
                 "host (tsimoa-worker --broker ...)", s->model->name, d);
    else
        snprintf(buf, len, "waiting for a worker with model '%s' (digest %s): start a worker "
                 "host whose --model-path holds %s.json", s->model->name, d, s->model->name);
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
    if (!in->message[0] && s->analysing && bstudy_active(s))
        snprintf(in->message, sizeof in->message, "analysing its %" PRIu64 " rows",
                 s->rec.rows_done);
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
    bstudy_commit_err(b, err, sizeof err);
}

int bstudy_commit_err(broker_t *b, char *err, size_t errlen)
{
    int rc = TS_OK;
    for (bstudy *s = b->studies; s && rc == TS_OK; s = s->next)
        if (s->dirty)
            rc = store_study_update(b->store, &s->rec, err, errlen);
    if (rc == TS_OK)
        rc = store_commit(b->store, err, errlen);
    b->last_commit = broker_now();
    if (rc == TS_OK) {
        for (bstudy *s = b->studies; s; s = s->next)
            s->dirty = 0, s->uncommitted = s->uncommitted_failed = 0;
        return TS_OK;
    }
    slog(SLOG_ERROR, "%s", err);
    store_rollback(b->store); /* what is left */
    bstudy_batch_lost(b, err);
    return rc;
}

void bstudy_batch_lost(broker_t *b, const char *err)
{
    for (bstudy *s = b->studies; s; s = s->next) {
        if (!s->uncommitted)
            continue;
        /* those rows are not stored: the counts say what the store holds
         * (the done bitmap goes with the failed study) */
        s->rec.rows_done -= s->uncommitted <= s->rec.rows_done ? s->uncommitted : s->rec.rows_done;
        s->rec.rows_failed -= s->uncommitted_failed <= s->rec.rows_failed ? s->uncommitted_failed
                                                                          : s->rec.rows_failed;
        s->uncommitted = s->uncommitted_failed = 0;
        s->dirty = 1;
        bstudy_fail(b, s, BSTUDY_STORE_LOST "%s", err);
    }
}

