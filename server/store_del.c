/* store_del.c - removing studies from the store and handing the space
 * back (see store.h: store_study_delete, store_reclaim, store_orphans,
 * store_vacuum_step), and store_chunk_next for reading a study whose rows
 * have gaps (a cancelled one).
 *
 * A delete is in two parts so that no step holds the broker long: the
 * study's own lines (studies, analyses, failures) go at once, in the open
 * batch; its chunks of results, which can be gigabytes, are deleted a few
 * at a time afterwards (store_reclaim), and the freed pages are handed
 * back to the file system a few at a time (store_vacuum_step: SQLite's
 * incremental vacuum, on stores created with auto_vacuum=INCREMENTAL).
 * The chunks' bytes (schema 3) are in the study's file, which is removed
 * when its last chunk is (store_reclaim returning 0).
 * Study ids are never reused (AUTOINCREMENT), so results whose study line
 * is gone are known to be garbage: a broker killed half-way finds them
 * again at start (store_orphans) and goes on. */
#include "server/store_int.h"

#include "base/err.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

static int s_dberr(store_t *s, int rc, const char *what, char *err, size_t errlen)
{
    sqlite3 *db = store_int_db(s);
    const char *m = sqlite3_errcode(db) == rc ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    return ts_err(err, errlen, TS_EIO, "store: %s failed: %s", what, m);
}

/* run one statement with a study id (and an optional second integer) */
static int s_run(store_t *s, const char *op, const char *sql, uint64_t id, long long arg,
                 int *changes, char *err, size_t errlen)
{
    sqlite3 *db = store_int_db(s);
    sqlite3_stmt *q = NULL;
    int rc = store_int_seam(s, op);
    if (rc != SQLITE_OK)
        return s_dberr(s, rc, op, err, errlen);
    if ((rc = sqlite3_prepare_v2(db, sql, -1, &q, NULL)) != SQLITE_OK)
        return s_dberr(s, rc, op, err, errlen);
    sqlite3_bind_int64(q, 1, (sqlite3_int64)id);
    if (sqlite3_bind_parameter_count(q) >= 2)
        sqlite3_bind_int64(q, 2, arg);
    rc = sqlite3_step(q);
    sqlite3_finalize(q);
    if (rc != SQLITE_DONE)
        return s_dberr(s, rc, op, err, errlen);
    if (changes)
        *changes = sqlite3_changes(db);
    return TS_OK;
}

int store_study_delete(store_t *s, uint64_t id, char *err, size_t errlen)
{
    int rc = store_int_begin(s, err, errlen);
    if (rc)
        return rc;
    if ((rc = s_run(s, "study_delete", "DELETE FROM studies WHERE id=?", id, 0, NULL, err,
                    errlen)) ||
        (rc = s_run(s, "study_delete", "DELETE FROM analyses WHERE study=?", id, 0, NULL, err,
                    errlen)) ||
        (rc = s_run(s, "study_delete", "DELETE FROM failures WHERE study=?", id, 0, NULL, err,
                    errlen)) ||
        /* its notes (meta keys "NAME:ID", store_study_note_put) */
        (rc = s_run(s, "study_delete", "DELETE FROM meta WHERE key LIKE '%:' || ?1", id, 0,
                    NULL, err, errlen)))
        return rc;
    store_int_pending(s, 1);
    return TS_OK;
}

long long store_reclaim(store_t *s, uint64_t study, size_t max_chunks, char *err, size_t errlen)
{
    int n = 0;
    int rc = store_int_begin(s, err, errlen);
    if (rc)
        return rc;
    rc = s_run(s, "reclaim",
               "DELETE FROM results WHERE study=?1 AND first IN (SELECT first FROM results "
               "WHERE study=?1 ORDER BY first LIMIT ?2)",
               study, (long long)max_chunks, &n, err, errlen);
    if (rc)
        return rc;
    store_int_pending(s, (size_t)n);
    if (n == 0) {
        /* no chunk names the study's file any more: the space goes back.
         * Should the batch that deleted the last chunks be lost, their
         * index rows find no bytes at the next open and are dropped. */
        char p[4200];
        store_rows_forget(s, study);
        store_rows_unmark(s, study);
        if (store_rows_path(s, study, p, sizeof p) == 0 && unlink(p) != 0 && errno != ENOENT)
            return ts_err(err, errlen, TS_EIO, "store: cannot remove %s: %s", p,
                          strerror(errno));
    }
    return n;
}

int store_orphans(store_t *s, uint64_t *ids, size_t cap, size_t *n, char *err, size_t errlen)
{
    sqlite3 *db = store_int_db(s);
    sqlite3_stmt *q = NULL;
    *n = 0;
    int rc = store_int_seam(s, "orphans");
    if (rc == SQLITE_OK)
        rc = sqlite3_prepare_v2(db,
                                "SELECT DISTINCT study FROM results WHERE study NOT IN "
                                "(SELECT id FROM studies) ORDER BY study", -1, &q, NULL);
    if (rc != SQLITE_OK)
        return s_dberr(s, rc, "looking for deleted studies' rows", err, errlen);
    while ((rc = sqlite3_step(q)) == SQLITE_ROW && *n < cap)
        ids[(*n)++] = (uint64_t)sqlite3_column_int64(q, 0);
    sqlite3_finalize(q);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        return s_dberr(s, rc, "looking for deleted studies' rows", err, errlen);
    /* and result files that neither a study nor a chunk names (a broker
     * stopped between the last chunk's delete and the file's) */
    if (store_rows_orphans(s, ids, cap, n))
        return s_dberr(s, sqlite3_errcode(db), "looking for deleted studies' rows", err,
                       errlen);
    return TS_OK;
}

long long store_vacuum_step(store_t *s, int pages, char *err, size_t errlen)
{
    sqlite3 *db = store_int_db(s);
    sqlite3_stmt *q = NULL;
    long long left = 0;
    int rc = store_int_seam(s, "vacuum");
    if (rc == SQLITE_OK)
        rc = sqlite3_prepare_v2(db, "PRAGMA freelist_count", -1, &q, NULL);
    if (rc != SQLITE_OK)
        return s_dberr(s, rc, "reading the free pages", err, errlen);
    if (sqlite3_step(q) == SQLITE_ROW)
        left = sqlite3_column_int64(q, 0);
    sqlite3_finalize(q);
    if (left == 0)
        return 0;
    if ((rc = store_int_begin(s, err, errlen)))
        return rc;
    char sql[64];
    snprintf(sql, sizeof sql, "PRAGMA incremental_vacuum(%d)", pages > 0 ? pages : 1);
    if ((rc = sqlite3_exec(db, sql, NULL, NULL, NULL)) != SQLITE_OK)
        return s_dberr(s, rc, "handing free pages back", err, errlen);
    store_int_pending(s, 1);
    /* on a store without auto_vacuum nothing moves: report none left */
    q = NULL;
    long long now = 0;
    if (sqlite3_prepare_v2(db, "PRAGMA freelist_count", -1, &q, NULL) == SQLITE_OK &&
        sqlite3_step(q) == SQLITE_ROW)
        now = sqlite3_column_int64(q, 0);
    sqlite3_finalize(q);
    return now < left ? now : 0;
}

int store_chunk_next(store_t *s, uint64_t study, uint64_t row, uint64_t *next, char *err,
                     size_t errlen)
{
    sqlite3 *db = store_int_db(s);
    sqlite3_stmt *q = NULL;
    *next = UINT64_MAX;
    int rc = store_int_seam(s, "chunk_next");
    if (rc == SQLITE_OK)
        rc = sqlite3_prepare_v2(db,
                                "SELECT first FROM results WHERE study=? AND first>? "
                                "ORDER BY first LIMIT 1", -1, &q, NULL);
    if (rc != SQLITE_OK)
        return s_dberr(s, rc, "reading results", err, errlen);
    sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
    sqlite3_bind_int64(q, 2, (sqlite3_int64)row);
    rc = sqlite3_step(q);
    if (rc == SQLITE_ROW)
        *next = (uint64_t)sqlite3_column_int64(q, 0);
    sqlite3_finalize(q);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        return s_dberr(s, rc, "reading results", err, errlen);
    return 0;
}
