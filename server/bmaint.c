/* bmaint.c - ended studies: `analyze` (the tables of a study that ended
 * without them, cancelled or failed, from its stored rows) and `delete`
 * (a study, its rows and a composite study's children, and the space given
 * back). See broker_int.h.
 *
 * Rules. Only a study that has ended (done, failed, cancelled) can be
 * analysed or deleted: a queued or running one is refused with the way out
 * (cancel it first). A child of a composite study is deleted only with its
 * parent, whose tables and driver state speak of it. A delete answers at
 * once: the study's lines go in the open batch and it is gone from every
 * answer; its result chunks are deleted a few per loop turn afterwards
 * and the freed pages handed back to the file system a few at a time
 * (bmaint_step), so no step holds the loop long. */
#include "server/broker_int.h"

#include "base/err.h"
#include "base/jsonprint.h"
#include "server/slog.h"

#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

/* chunks deleted and pages handed back per loop turn: a few ms each */
#define RECLAIM_CHUNKS 16
#define VACUUM_PAGES 64 /* 2 MiB of 32 KiB pages */

static int s_parsed(broker_t *b, bstudy *s, char *err, size_t errlen)
{
    if (s->plan)
        return TS_OK;
    plan_limits pl = {b->conf.max_rows_per_study, b->conf.max_msg_bytes};
    int rc = plan_parse(s->rec.spec, strlen(s->rec.spec), &pl, &s->plan, err, errlen);
    if (rc)
        return rc;
    s->model = plan_model(s->plan);
    return TS_OK;
}

int bmaint_analyze(broker_t *b, bstudy *s, const bclient *client, char *err, size_t errlen)
{
    if (s->analysing)
        return ts_err(err, errlen, TS_EINVAL,
                      "study %" PRIu64 " is being analysed already; its tables come when that "
                      "ends", s->rec.id);
    if (bstudy_active(s))
        return ts_err(err, errlen, TS_EINVAL,
                      "study %" PRIu64 " is still %s: its tables come when it ends (or "
                      "cancel it first: tsimoa cancel %" PRIu64 ")",
                      s->rec.id, proto_state_name(s->rec.state), s->rec.id);
    if (s->rec.rows_total == 0)
        return ts_err(err, errlen, TS_EINVAL,
                      "study %" PRIu64 " has no rows of its own (a composite study: its "
                      "children are analysed one by one)", s->rec.id);
    if (s->rec.rows_done == 0)
        return ts_err(err, errlen, TS_EINVAL,
                      "study %" PRIu64 " has no stored rows to analyse", s->rec.id);
    int rc = s_parsed(b, s, err, errlen);
    if (rc)
        return rc;
    /* off the loop when the analysis thread runs: it answers the client */
    if (banalysis_analyze(b, s, client) == TS_OK)
        return 1;
    cJSON *t = NULL;
    if ((rc = bstudy_report(b, s, &t, err, errlen)))
        return rc;
    char *txt = t ? json_print_exact(t) : NULL;
    cJSON_Delete(t);
    if (!txt)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    rc = store_analysis_put(b->store, s->rec.id, txt, err, errlen);
    free(txt);
    if (rc)
        return rc;
    bstudy_commit(b);
    slog(SLOG_INFO, "study %" PRIu64 " \"%s\" (%s) analysed from its %" PRIu64 " stored rows",
         s->rec.id, s->rec.name, proto_state_name(s->rec.state), s->rec.rows_done);
    return TS_OK;
}

static int s_queue(broker_t *b, uint64_t id)
{
    if (b->nreclaim == b->capreclaim) {
        size_t cap = b->capreclaim ? 2 * b->capreclaim : 16;
        uint64_t *p = realloc(b->reclaim, cap * sizeof *p);
        if (!p)
            return TS_ENOMEM;
        b->reclaim = p;
        b->capreclaim = cap;
    }
    b->reclaim[b->nreclaim++] = id;
    return TS_OK;
}

/* every descendant of s ended? (a child of an ended parent should be) */
static const bstudy *s_active_below(broker_t *b, const bstudy *s, int depth)
{
    for (bstudy *c = b->studies; c; c = c->next) {
        if (c->rec.parent != s->rec.id)
            continue;
        if (bstudy_active(c))
            return c;
        const bstudy *x = depth < 16 ? s_active_below(b, c, depth + 1) : NULL;
        if (x)
            return x;
    }
    return NULL;
}

static int s_delete_tree(broker_t *b, bstudy *s, int depth, char *err, size_t errlen)
{
    for (bstudy *c = b->studies, *n; c; c = n) {
        n = c->next;
        if (c->rec.parent == s->rec.id && depth < 16) {
            int rc = s_delete_tree(b, c, depth + 1, err, errlen);
            if (rc)
                return rc;
            n = b->studies; /* the list changed: start over (children are few) */
        }
    }
    int rc = store_study_delete(b->store, s->rec.id, err, errlen);
    if (rc)
        return rc;
    if (s->rec.rows_done > 0 && s_queue(b, s->rec.id) != TS_OK)
        slog(SLOG_WARN, "study %" PRIu64 ": out of memory queueing its rows for deletion; "
             "they go at the next start", s->rec.id);
    slog(SLOG_INFO, "study %" PRIu64 " \"%s\" deleted", s->rec.id, s->rec.name);
    bstudy_remove(b, s);
    return TS_OK;
}

int bmaint_delete(broker_t *b, bstudy *s, char *err, size_t errlen)
{
    if (bstudy_active(s))
        return ts_err(err, errlen, TS_EINVAL,
                      "study %" PRIu64 " is %s; cancel it first (tsimoa cancel %" PRIu64 ")",
                      s->rec.id, proto_state_name(s->rec.state), s->rec.id);
    if (s->rec.parent && bstudy_find(b, s->rec.parent))
        return ts_err(err, errlen, TS_EINVAL,
                      "study %" PRIu64 " is part of composite study %" PRIu64
                      "; delete that one to remove them together",
                      s->rec.id, s->rec.parent);
    if (s->analysing)
        return ts_err(err, errlen, TS_EINVAL,
                      "study %" PRIu64 " is being analysed (tsimoa analyze-study); delete it "
                      "when that has answered", s->rec.id);
    const bstudy *busy = s_active_below(b, s, 0);
    if (busy)
        return ts_err(err, errlen, TS_EINVAL,
                      "study %" PRIu64 " has a child still %s (study %" PRIu64
                      "); cancel it first", s->rec.id, proto_state_name(busy->rec.state),
                      busy->rec.id);
    /* jobs of ended studies are forgotten by the tick: none may point at s */
    bwork_tick(b);
    int rc = s_delete_tree(b, s, 0, err, errlen);
    if (rc)
        return rc;
    bstudy_commit(b);
    return TS_OK;
}

int bmaint_step(broker_t *b)
{
    char err[TS_ERRLEN];
    if (store_health(b->store, err, sizeof err))
        slog(SLOG_WARN, "%s", err);
    while (b->nreclaim > 0) {
        uint64_t id = b->reclaim[0];
        long long n = store_reclaim(b->store, id, RECLAIM_CHUNKS, err, sizeof err);
        if (n < 0) {
            slog(SLOG_WARN, "reclaiming deleted study %" PRIu64 "'s rows: %s (again at the "
                 "next start)", id, err);
            n = 0;
        }
        if (n > 0) {
            b->vacuum = 1;
            return 1;
        }
        memmove(b->reclaim, b->reclaim + 1, (b->nreclaim - 1) * sizeof *b->reclaim);
        b->nreclaim--;
        slog(SLOG_INFO, "deleted study %" PRIu64 "'s rows are gone", id);
    }
    if (b->vacuum) {
        long long left = store_vacuum_step(b->store, VACUUM_PAGES, err, sizeof err);
        if (left < 0)
            slog(SLOG_WARN, "handing free pages back: %s", err);
        if (left <= 0) {
            b->vacuum = 0;
            bstudy_commit(b);
            return 0;
        }
        return 1;
    }
    return 0;
}

void bmaint_resume(broker_t *b)
{
    uint64_t ids[64];
    size_t n = 0;
    char err[TS_ERRLEN];
    store_stats st;
    store_get_stats(b->store, &st);
    if (st.upgraded_from)
        slog(SLOG_INFO, "store upgraded from schema %d to %d (new results' bytes go to a file "
             "per study beside the store; older chunks are read where they are)",
             st.upgraded_from, st.schema);
    if (st.chunks_read_back)
        slog(SLOG_INFO, "store: %" PRIu64 " result chunks (%.2f MB) written after their files "
             "were last synced were read back and checked", st.chunks_read_back,
             (double)st.bytes_read_back / 1e6);
    if (st.rows_dropped > st.rows_dropped_synced)
        slog(SLOG_WARN, "store: %" PRIu64 " result chunks whose bytes were missing from their "
             "files or did not match their check (the machine stopped before they reached "
             "the disk) were dropped; their rows are flown again",
             st.rows_dropped - st.rows_dropped_synced);
    if (st.rows_dropped_synced)
        slog(SLOG_WARN, "store: %" PRIu64 " result chunks were dropped whose bytes had reached "
             "the disk (below their file's synced mark, DB.rows/ID.synced) but are gone from "
             "it: no power cut's doing, the file was cut short or removed, or the disk is "
             "failing (check it); their rows are flown again", st.rows_dropped_synced);
    if (store_orphans(b->store, ids, 64, &n, err, sizeof err)) {
        slog(SLOG_WARN, "%s", err);
        return;
    }
    for (size_t i = 0; i < n; i++)
        if (s_queue(b, ids[i]) == TS_OK)
            slog(SLOG_INFO, "deleted study %" PRIu64 ": its rows are being removed", ids[i]);
    b->vacuum = 1;
}
