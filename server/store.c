/* store.c - see store.h: the schema, opening (and upgrading an older
 * schema), closing, batches, studies, analyses and notes. Result chunks
 * are in store_results.c, the checkpointer in store_ckpt.c, the lock and
 * the files' modes in store_files.c, deletes in store_del.c.
 *
 * Schema (version 3):
 *   meta(key PRIMARY KEY, value)              "schema" = 3
 *   studies(id INTEGER PRIMARY KEY AUTOINCREMENT, parent, name, kind, model,
 *           state, rows_total, rows_done, rows_failed, submitted, started,
 *           finished, message, grp, child_index, spec NOT NULL, driver)
 *   results(study, first, n, nout, out BLOB, off, bytes, sum,
 *           UNIQUE(study, first); index results_span(study, first, n)): a
 *           chunk of n consecutive rows from `first` with n x nout outputs
 *           as little-endian IEEE doubles, bit for bit. Where they are:
 *           off NOT NULL - in the study's file PATH.rows/ID at byte off,
 *           `bytes` long, `sum` their check (store_rows.c); out is empty.
 *           The broker writes every chunk so: its bytes go to disk once
 *           (a pwrite on the loop), only this small line goes through the
 *           log and the checkpoint.
 *           off NULL - in `out` (chunks of schema 2 stores, and the kept
 *           part of a chunk store_repair_overlaps trimmed).
 *           Chunks of a study never overlap (the broker stores a row only
 *           if its done bitmap says it has no outcome yet); results_span
 *           gives their spans without reading the table
 *   failures(study, row, status, reason, PRIMARY KEY(study, row)): rows
 *           whose flight failed (their outputs, NaN where none, are in
 *           their chunk)
 *   analyses(study PRIMARY KEY, tables, created)
 *   meta also holds per-study notes under "NAME:ID" (store_study_note_*),
 *           e.g. "digest:12", the digest of the model a study flies
 * Schema 2 had the outputs of every chunk in `out`: each was written into
 * the log at commit and copied into the database by the checkpoint. A
 * schema-2 store is upgraded when it is opened by adding the three columns
 * (no copy: its chunks stay where they are and are read there). Schema 1
 * had results as a WITHOUT ROWID table keyed by (study, first), the
 * outputs inside the key's b-tree: every key comparison of a look-up or an
 * insert read a neighbour's whole blob; it is upgraded to 2 (one copy of
 * the chunks, in key order, in one transaction), then to 3.
 * A row's inputs are not stored: they are a pure function of the stored
 * spec and the row number (core/study.h), regenerated when asked for. */
#include "server/store.h"
#include "server/store_int.h"

#include "base/err.h"

#include <errno.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>

#define S_SCHEMA 3

/* the tables other than results, the same in schemas 1 to 3 */
static const char *s_tables =
    "CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT);"
    "CREATE TABLE IF NOT EXISTS studies(id INTEGER PRIMARY KEY AUTOINCREMENT,"
    " parent INTEGER NOT NULL DEFAULT 0, name TEXT, kind TEXT, model TEXT,"
    " state INTEGER NOT NULL, rows_total INTEGER, rows_done INTEGER, rows_failed INTEGER,"
    " submitted REAL, started REAL, finished REAL, message TEXT, grp TEXT,"
    " child_index INTEGER, spec TEXT NOT NULL, driver TEXT);"
    "CREATE TABLE IF NOT EXISTS failures(study INTEGER NOT NULL, row INTEGER NOT NULL,"
    " status TEXT NOT NULL, reason TEXT, PRIMARY KEY(study, row)) WITHOUT ROWID;"
    "CREATE TABLE IF NOT EXISTS analyses(study INTEGER PRIMARY KEY, tables TEXT, created REAL);";

#define S_RESULTS_COLS                                                                        \
    "(study INTEGER NOT NULL, first INTEGER NOT NULL, n INTEGER NOT NULL,"                    \
    " nout INTEGER NOT NULL, out BLOB NOT NULL, UNIQUE(study, first))"
/* schema 3's columns, added to schema 2's table */
#define S_RESULTS_V3                                                                          \
    "ALTER TABLE results ADD COLUMN off INTEGER;"                                            \
    "ALTER TABLE results ADD COLUMN bytes INTEGER;"                                          \
    "ALTER TABLE results ADD COLUMN sum INTEGER;"

/* ---- the seam ------------------------------------------------------- */

static int s_fault(store_t *s, const char *op)
{
    return s->fault ? s->fault(s->fault_ud, op) : SQLITE_OK;
}

static int s_exec(store_t *s, const char *op, const char *sql)
{
    int rc = s_fault(s, op);
    if (rc != SQLITE_OK)
        return rc;
    return sqlite3_exec(s->db, sql, NULL, NULL, NULL);
}

static int s_step(store_t *s, const char *op, sqlite3_stmt *st)
{
    int rc = s_fault(s, op);
    if (rc != SQLITE_OK) {
        sqlite3_reset(st);
        return rc;
    }
    return sqlite3_step(st);
}

/* an I/O error the file size limit explains: EFBIG, or (SQLite's write of
 * its log leaves no errno) a finite RLIMIT_FSIZE that the database or its
 * log has reached to within a MiB; no other I/O error is blamed on it */
static int s_fsize_hit(store_t *s, int rc)
{
    struct rlimit rl;
    if ((rc & 0xff) != SQLITE_IOERR || (s->db && sqlite3_system_errno(s->db) == EFBIG))
        return (rc & 0xff) == SQLITE_IOERR;
    if (getrlimit(RLIMIT_FSIZE, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY)
        return 0;
    const char *db = s->db ? sqlite3_db_filename(s->db, "main") : NULL;
    char wal[4200];
    struct stat a, b;
    snprintf(wal, sizeof wal, "%s-wal", db ? db : "");
    return !db || !*db || (stat(db, &a) == 0 && (rlim_t)a.st_size + (1u << 20) >= rl.rlim_cur) ||
           (stat(wal, &b) == 0 && (rlim_t)b.st_size + (1u << 20) >= rl.rlim_cur);
}

static int s_dberr(store_t *s, int rc, const char *what, char *err, size_t errlen)
{
    const char *m = (s->db && sqlite3_errcode(s->db) == rc) ? sqlite3_errmsg(s->db)
                                                           : sqlite3_errstr(rc);
    if ((rc & 0xff) == SQLITE_FULL)
        return ts_err(err, errlen, TS_EIO, "store: %s failed: %s (%s)", what, m, STORE_FULL_FIX);
    if (s_fsize_hit(s, rc))
        return ts_err(err, errlen, TS_EIO, "store: %s failed: %s (%s)", what, m, STORE_FSIZE_FIX);
    if ((rc & 0xff) == SQLITE_CORRUPT || (rc & 0xff) == SQLITE_NOTADB)
        return ts_err(err, errlen, TS_EIO, "store: %s failed: %s (%s: %s)", what, m,
                      s->db ? sqlite3_db_filename(s->db, "main") : "?", STORE_CORRUPT_FIX);
    return ts_err(err, errlen, TS_EIO, "store: %s failed: %s", what, m);
}

double store_int_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* ---- open / close ---------------------------------------------------- */

void store_set_fault(store_t *s, store_fault_fn fn, void *ud)
{
    s->fault = fn;
    s->fault_ud = ud;
}

/* A store that cannot be set up at open: a full disk says so and the fix
 * (it is no damaged or foreign file) */
static void s_open_err(store_t *s, const char *path, int rc, const char *msg, char *err,
                       size_t errlen)
{
    if (s_fsize_hit(s, rc))
        ts_err(err, errlen, TS_EIO, "cannot set up the store %s: %s (%s)", path,
               msg ? msg : sqlite3_errstr(rc), STORE_FSIZE_FIX);
    else if ((rc & 0xff) == SQLITE_CORRUPT || (rc & 0xff) == SQLITE_NOTADB)
        ts_err(err, errlen, TS_EIO, "%s is not a usable tsimoa store: %s (%s; or give --db "
               "another path)", path, msg ? msg : sqlite3_errstr(rc), STORE_CORRUPT_FIX);
    else if ((rc & 0xff) == SQLITE_FULL)
        ts_err(err, errlen, TS_EIO, "cannot set up the store %s: %s (the file system of the "
               "store is full: free space there, then start the broker again)", path,
               msg ? msg : sqlite3_errstr(rc));
    else
        ts_err(err, errlen, TS_EIO, "%s is not a usable tsimoa store: %s", path,
               msg ? msg : sqlite3_errstr(rc));
}

/* the value of meta's "schema" (0: none yet), or -1 with a message */
static int s_schema_of(store_t *s, const char *path, char *err, size_t errlen)
{
    sqlite3_stmt *q = NULL;
    int v = 0;
    int rc = sqlite3_prepare_v2(s->db, "SELECT value FROM meta WHERE key='schema'", -1, &q,
                                NULL);
    if (rc != SQLITE_OK) {
        s_open_err(s, path, rc, sqlite3_errmsg(s->db), err, errlen);
        return -1;
    }
    if (sqlite3_step(q) == SQLITE_ROW) {
        const char *t = (const char *)sqlite3_column_text(q, 0);
        v = t && (strcmp(t, "1") == 0 || strcmp(t, "2") == 0 || strcmp(t, "3") == 0) ? atoi(t)
                                                                                   : -2;
        if (v == -2)
            ts_err(err, errlen, TS_EIO,
                   "%s has store schema %s; this broker reads schemas 1 to 3 (use a newer "
                   "broker or another --db)", path, t ? t : "?");
    }
    sqlite3_finalize(q);
    return v < 0 ? -1 : v;
}

/* Before anything is written to it: a database of another program (tables
 * but no tsimoa schema) or of a newer schema is refused untouched (its
 * journal mode and tables were changed before the schema was read). */
static int s_refuse_foreign(store_t *s, const char *path, char *err, size_t errlen)
{
    sqlite3_stmt *q = NULL;
    int rc = sqlite3_prepare_v2(s->db, "SELECT name FROM sqlite_master WHERE type='table' AND "
                                "name NOT IN ('meta','studies','failures','analyses','results') "
                                "AND name NOT LIKE 'sqlite%' ORDER BY name", -1, &q, NULL);
    char names[160] = "";
    int n = 0, meta = 0;
    if (rc == SQLITE_OK)
        while ((rc = sqlite3_step(q)) == SQLITE_ROW) {
            size_t l = strlen(names);
            if (n++ < 3)
                snprintf(names + l, sizeof names - l, "%s%.40s", l ? ", " : "",
                         (const char *)sqlite3_column_text(q, 0));
        }
    sqlite3_finalize(q);
    q = NULL;
    if (rc == SQLITE_DONE)
        rc = sqlite3_prepare_v2(s->db, "SELECT count(*) FROM sqlite_master WHERE type='table' "
                                "AND name='meta'", -1, &q, NULL);
    if (rc == SQLITE_OK && (rc = sqlite3_step(q)) == SQLITE_ROW) {
        meta = sqlite3_column_int(q, 0) > 0;
        rc = SQLITE_OK;
    }
    sqlite3_finalize(q);
    if (rc != SQLITE_OK) {
        s_open_err(s, path, rc, sqlite3_errmsg(s->db), err, errlen);
        return TS_EIO;
    }
    int v = meta ? s_schema_of(s, path, err, errlen) : 0;
    if (v < 0)
        return TS_EIO;
    if (v == 0 && n > 0)
        return ts_err(err, errlen, TS_EIO,
                      "%s is an SQLite database of another program, not a tsimoa store (it "
                      "holds the table%s %s%s): give --db the path of a tsimoa store or of a "
                      "new file; it was left untouched", path, n > 1 ? "s" : "", names,
                      n > 3 ? ", ..." : "");
    return TS_OK;
}

/* schema 1 -> 2: results becomes a rowid table; 2 -> 3: the columns of
 * chunks whose bytes are in the study's file (see the top of the file) */
static int s_upgrade(store_t *s, const char *path, int from, char *err, size_t errlen)
{
    char *msg = NULL;
    int rc = sqlite3_exec(s->db,
                          from == 1 ? "BEGIN IMMEDIATE;"
                                      "CREATE TABLE results_v2" S_RESULTS_COLS ";"
                                      "INSERT INTO results_v2(study, first, n, nout, out) SELECT "
                                      "study, first, n, nout, out FROM results ORDER BY study, "
                                      "first;"
                                      "DROP TABLE results;"
                                      "ALTER TABLE results_v2 RENAME TO results;"
                                      S_RESULTS_V3
                                      "UPDATE meta SET value='3' WHERE key='schema';"
                                      "COMMIT;"
                                    : "BEGIN IMMEDIATE;" S_RESULTS_V3
                                      "UPDATE meta SET value='3' WHERE key='schema';"
                                      "COMMIT;",
                          NULL, NULL, &msg);
    if (rc != SQLITE_OK) {
        ts_err(err, errlen, TS_EIO, "upgrading the store %s from schema %d to %d failed: %s "
               "(the store is unchanged)", path, from, S_SCHEMA, msg ? msg : sqlite3_errstr(rc));
        sqlite3_free(msg);
        sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
        return TS_EIO;
    }
    s->st.upgraded_from = from;
    return TS_OK;
}

static int s_prepare_writes(store_t *s, const char *path, char *err, size_t errlen)
{
    if (sqlite3_prepare_v2(s->db,
                           "INSERT OR IGNORE INTO results(study,first,n,nout,out,off,bytes,sum) "
                           "VALUES(?,?,?,?,x'',?,?,?)", -1, &s->put, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(s->db,
                           "INSERT OR REPLACE INTO failures(study,row,status,reason) "
                           "VALUES(?,?,?,?)", -1, &s->fput, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(s->db,
                           "UPDATE studies SET state=?, rows_total=?, rows_done=?, "
                           "rows_failed=?, started=?, finished=?, message=?, driver=? "
                           "WHERE id=?", -1, &s->upd, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(s->db,
                           "INSERT INTO studies(parent,name,kind,model,state,rows_total,"
                           "rows_done,rows_failed,submitted,started,finished,message,grp,"
                           "child_index,spec,driver) VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                           -1, &s->add, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(s->db,
                           "INSERT OR REPLACE INTO analyses(study,tables,created) VALUES(?,?,?)",
                           -1, &s->apt, NULL) != SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store %s: %s", path, sqlite3_errmsg(s->db));
    return TS_OK;
}

/* a store with its connection opened with flags (NULL with a message) */
static store_t *s_connect(const char *path, int flags, char *err, size_t errlen)
{
    store_t *s = calloc(1, sizeof *s);
    if (!s) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        return NULL;
    }
    s->reader = !(flags & SQLITE_OPEN_READWRITE);
    s->rd_fd = -1;
    s->rows_gid = (gid_t)-1;
    s->rows_mode = 0600;
    size_t pl = strlen(path);
    if (!(s->rows_dir = malloc(pl + 6))) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        free(s);
        return NULL;
    }
    memcpy(s->rows_dir, path, pl);
    memcpy(s->rows_dir + pl, ".rows", 6);
    int rc = sqlite3_open_v2(path, &s->db, flags | SQLITE_OPEN_NOMUTEX, NULL);
    if (rc != SQLITE_OK) {
        ts_err(err, errlen, TS_EIO, "cannot open the store %s%s: %s", path,
               s->reader ? " to read" : "", s->db ? sqlite3_errmsg(s->db) : sqlite3_errstr(rc));
        store_close(&s);
        return NULL;
    }
    sqlite3_busy_timeout(s->db, 2000);
    return s;
}

store_t *store_open(const char *path, char *err, size_t errlen)
{
    store_t *s = s_connect(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, err, errlen);
    if (!s)
        return NULL;
    if (s_refuse_foreign(s, path, err, errlen))
        goto fail;
    char *msg = NULL;
    int rc = sqlite3_exec(s->db,
                      /* page_size and auto_vacuum only take on a new file:
                       * big pages make a study's chunks a few large reads;
                       * a deleted study's pages can be handed back to the
                       * file system (store_del.c). The log is copied into
                       * the database by the checkpointer thread, not by
                       * the commits (wal_autocheckpoint=0), and cut back
                       * to 64 MiB when it restarts. */
                      "PRAGMA page_size=" STORE_PAGE_SIZE_S "; PRAGMA auto_vacuum=INCREMENTAL;"
                      "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;"
                      "PRAGMA foreign_keys=OFF; PRAGMA cache_size=" STORE_CACHE_KIB_S ";"
                      "PRAGMA journal_size_limit=67108864; PRAGMA wal_autocheckpoint=0;"
                      "PRAGMA mmap_size=0;",
                      NULL, NULL, &msg);
    if (rc == SQLITE_OK)
        rc = sqlite3_exec(s->db, s_tables, NULL, NULL, &msg);
    if (rc != SQLITE_OK) {
        s_open_err(s, path, rc, msg, err, errlen);
        sqlite3_free(msg);
        goto fail;
    }
    int v = s_schema_of(s, path, err, errlen);
    if (v < 0)
        goto fail;
    if (v == 0) /* a new store */
        rc = sqlite3_exec(s->db,
                          "CREATE TABLE IF NOT EXISTS results" S_RESULTS_COLS ";" S_RESULTS_V3
                          "INSERT OR IGNORE INTO meta VALUES('schema', '3');",
                          NULL, NULL, &msg);
    if (rc != SQLITE_OK) {
        s_open_err(s, path, rc, msg, err, errlen);
        sqlite3_free(msg);
        goto fail;
    }
    if (v > 0 && v < S_SCHEMA && s_upgrade(s, path, v, err, errlen))
        goto fail;
    /* the chunks' spans alone: the overlap check and the counts read this
     * small index, not the table's pages (built once on an older store) */
    if ((rc = sqlite3_exec(s->db, "CREATE INDEX IF NOT EXISTS results_span ON results(study, "
                           "first, n)", NULL, NULL, &msg)) != SQLITE_OK) {
        ts_err(err, errlen, TS_EIO, "store %s: indexing the results failed: %s", path,
               msg ? msg : sqlite3_errstr(rc));
        sqlite3_free(msg);
        goto fail;
    }
    if (s_prepare_writes(s, path, err, errlen))
        goto fail;
    /* the result files: the store's mode and group; held against the
     * index (what a power cut took from their tails is flown again) */
    struct stat sb;
    if (stat(path, &sb) == 0) {
        s->rows_mode = (sb.st_mode & 040) ? 0640 : 0600;
        s->rows_gid = (sb.st_mode & 040) ? sb.st_gid : (gid_t)-1;
    }
    uint64_t dropped = 0;
    if ((rc = sqlite3_exec(s->db, "BEGIN IMMEDIATE", NULL, NULL, NULL)) != SQLITE_OK) {
        ts_err(err, errlen, TS_EIO, "store %s: %s", path, sqlite3_errmsg(s->db));
        goto fail;
    }
    if (store_rows_check(s, &dropped, err, errlen)) {
        sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
        goto fail;
    }
    if ((rc = sqlite3_exec(s->db, "COMMIT", NULL, NULL, NULL)) != SQLITE_OK) {
        ts_err(err, errlen, TS_EIO, "store %s: %s", path, sqlite3_errmsg(s->db));
        sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
        goto fail;
    }
    s->st.rows_dropped = dropped;
    s->st.schema = S_SCHEMA;
    if (!(s->ck = store_ckpt_start(path, err, errlen)))
        goto fail;
    sqlite3_wal_hook(s->db, store_ckpt_wal, s->ck);
    return s;
fail:
    store_close(&s);
    return NULL;
}

store_t *store_open_reader(const char *path, char *err, size_t errlen)
{
    store_t *s = s_connect(path, SQLITE_OPEN_READONLY, err, errlen);
    if (!s)
        return NULL;
    int rc = sqlite3_exec(s->db, "PRAGMA query_only=1; PRAGMA mmap_size=0; PRAGMA cache_size="
                      STORE_CACHE_KIB_S ";",
                      NULL, NULL, NULL);
    if (rc != SQLITE_OK || s_schema_of(s, path, err, errlen) <= 0) {
        if (rc != SQLITE_OK || !err || !*err)
            s_open_err(s, path, rc != SQLITE_OK ? rc : sqlite3_errcode(s->db),
                       sqlite3_errmsg(s->db), err, errlen);
        goto fail;
    }
    return s;
fail:
    store_close(&s);
    return NULL;
}

void store_close(store_t **sp)
{
    if (!sp || !*sp)
        return;
    store_t *s = *sp;
    if (s->in_txn && s->db)
        store_commit(s, NULL, 0);
    /* the result files reach the disk before the last checkpoint below */
    store_rows_fsync_all(s);
    /* the thread's connection first: closing the last one copies what is
     * left of the log into the database and removes the log */
    store_ckpt_stop(s->ck);
    sqlite3_finalize(s->put);
    sqlite3_finalize(s->fput);
    sqlite3_finalize(s->upd);
    sqlite3_finalize(s->add);
    sqlite3_finalize(s->apt);
    if (s->db)
        sqlite3_close(s->db);
    store_rows_close(s);
    free(s);
    *sp = NULL;
}

void store_get_stats(store_t *s, store_stats *st)
{
    *st = s->st;
    if (s->ck)
        store_ckpt_stats(s->ck, st);
}

int store_health(store_t *s, char *err, size_t errlen)
{
    return s->ck ? store_ckpt_error(s->ck, err, errlen) : 0;
}

/* ---- for the store's other files (store_int.h) ---------------------- */

sqlite3 *store_int_db(store_t *s)
{
    return s->db;
}

int store_int_seam(store_t *s, const char *op)
{
    return s_fault(s, op);
}

int store_int_step(store_t *s, const char *op, sqlite3_stmt *st)
{
    return s_step(s, op, st);
}

int store_int_dberr(store_t *s, int rc, const char *what, char *err, size_t errlen)
{
    return s_dberr(s, rc, what, err, errlen);
}

static int s_begin(store_t *s, char *err, size_t errlen);
int store_int_begin(store_t *s, char *err, size_t errlen)
{
    return s_begin(s, err, errlen);
}

void store_int_pending(store_t *s, size_t n)
{
    s->pending += n;
}

void store_int_rollback(store_t *s)
{
    sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
    s->in_txn = 0;
    s->pending = 0;
    s->batch_bytes = 0;
    store_rows_rolled_back(s);
}

/* ---- transactions ---------------------------------------------------- */

static int s_begin(store_t *s, char *err, size_t errlen)
{
    if (s->in_txn)
        return TS_OK;
    if (s->reader)
        return ts_err(err, errlen, TS_EINVAL, "store: this connection only reads");
    int rc = s_exec(s, "begin", "BEGIN");
    if (rc != SQLITE_OK)
        return s_dberr(s, rc, "begin", err, errlen);
    s->in_txn = 1;
    s->txn_t0 = store_int_now();
    return TS_OK;
}

/* COMMIT, timed */
int store_commit(store_t *s, char *err, size_t errlen)
{
    if (!s->in_txn)
        return TS_OK;
    double t0 = store_int_now();
    int rc = s_exec(s, "commit", "COMMIT");
    if (rc != SQLITE_OK) {
        int r2 = s_dberr(s, rc, "commit", err, errlen);
        store_int_rollback(s);
        return r2;
    }
    double ms = (store_int_now() - t0) * 1e3;
    s->in_txn = 0;
    s->st.commits++;
    s->st.commit_total_ms += ms;
    if (ms > s->st.commit_max_ms)
        s->st.commit_max_ms = ms;
    s->st.commit_rows += s->pending;
    s->pending = s->batch_bytes = 0;
    store_rows_committed(s);
    return TS_OK;
}

void store_rollback(store_t *s)
{
    if (s->in_txn)
        store_int_rollback(s);
}

size_t store_pending(const store_t *s)
{
    return s->pending;
}

int store_batch_full(const store_t *s)
{
    return s->in_txn && s->batch_bytes >= STORE_BATCH_BYTES;
}

/* ---- studies -------------------------------------------------------- */

static void s_bind_text(sqlite3_stmt *q, int i, const char *t)
{
    if (t)
        sqlite3_bind_text(q, i, t, -1, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(q, i);
}

int store_study_add(store_t *s, store_study *st, char *err, size_t errlen)
{
    if (!st->spec)
        return ts_err(err, errlen, TS_EINVAL, "store: a study needs its spec");
    int rc = s_begin(s, err, errlen);
    if (rc)
        return rc;
    sqlite3_stmt *q = s->add;
    sqlite3_reset(q);
    sqlite3_bind_int64(q, 1, (sqlite3_int64)st->parent);
    s_bind_text(q, 2, st->name);
    s_bind_text(q, 3, st->kind);
    s_bind_text(q, 4, st->model);
    sqlite3_bind_int(q, 5, st->state);
    sqlite3_bind_int64(q, 6, (sqlite3_int64)st->rows_total);
    sqlite3_bind_int64(q, 7, (sqlite3_int64)st->rows_done);
    sqlite3_bind_int64(q, 8, (sqlite3_int64)st->rows_failed);
    sqlite3_bind_double(q, 9, st->submitted);
    sqlite3_bind_double(q, 10, st->started);
    sqlite3_bind_double(q, 11, st->finished);
    s_bind_text(q, 12, st->message);
    s_bind_text(q, 13, st->group);
    sqlite3_bind_int64(q, 14, st->child_index);
    s_bind_text(q, 15, st->spec);
    s_bind_text(q, 16, st->driver);
    int r = s_step(s, "study_add", q);
    sqlite3_reset(q);
    if (r != SQLITE_DONE) {
        int e = s_dberr(s, r, "storing the study", err, errlen);
        store_int_rollback(s);
        return e;
    }
    st->id = (uint64_t)sqlite3_last_insert_rowid(s->db);
    return store_commit(s, err, errlen);
}

int store_study_update(store_t *s, const store_study *st, char *err, size_t errlen)
{
    int rc = s_begin(s, err, errlen);
    if (rc)
        return rc;
    sqlite3_stmt *q = s->upd;
    sqlite3_reset(q);
    sqlite3_bind_int(q, 1, st->state);
    sqlite3_bind_int64(q, 2, (sqlite3_int64)st->rows_total);
    sqlite3_bind_int64(q, 3, (sqlite3_int64)st->rows_done);
    sqlite3_bind_int64(q, 4, (sqlite3_int64)st->rows_failed);
    sqlite3_bind_double(q, 5, st->started);
    sqlite3_bind_double(q, 6, st->finished);
    s_bind_text(q, 7, st->message);
    s_bind_text(q, 8, st->driver);
    sqlite3_bind_int64(q, 9, (sqlite3_int64)st->id);
    int r = s_step(s, "study_update", q);
    sqlite3_reset(q);
    if (r != SQLITE_DONE)
        return s_dberr(s, r, "updating a study", err, errlen);
    return TS_OK;
}

static void s_copy(char *dst, size_t cap, const unsigned char *src)
{
    snprintf(dst, cap, "%s", src ? (const char *)src : "");
}

int store_studies_load(store_t *s, int (*cb)(void *ud, store_study *st), void *ud,
                       char *err, size_t errlen)
{
    sqlite3_stmt *q = NULL;
    if (sqlite3_prepare_v2(s->db,
                           "SELECT id,parent,name,kind,model,state,rows_total,rows_done,"
                           "rows_failed,submitted,started,finished,message,grp,child_index,"
                           "spec,driver FROM studies ORDER BY id", -1, &q, NULL) != SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(s->db));
    int r, rc = TS_OK;
    while ((r = s_step(s, "studies_load", q)) == SQLITE_ROW) {
        store_study st;
        memset(&st, 0, sizeof st);
        st.id = (uint64_t)sqlite3_column_int64(q, 0);
        st.parent = (uint64_t)sqlite3_column_int64(q, 1);
        s_copy(st.name, sizeof st.name, sqlite3_column_text(q, 2));
        s_copy(st.kind, sizeof st.kind, sqlite3_column_text(q, 3));
        s_copy(st.model, sizeof st.model, sqlite3_column_text(q, 4));
        st.state = sqlite3_column_int(q, 5);
        st.rows_total = (uint64_t)sqlite3_column_int64(q, 6);
        st.rows_done = (uint64_t)sqlite3_column_int64(q, 7);
        st.rows_failed = (uint64_t)sqlite3_column_int64(q, 8);
        st.submitted = sqlite3_column_double(q, 9);
        st.started = sqlite3_column_double(q, 10);
        st.finished = sqlite3_column_double(q, 11);
        s_copy(st.message, sizeof st.message, sqlite3_column_text(q, 12));
        s_copy(st.group, sizeof st.group, sqlite3_column_text(q, 13));
        st.child_index = sqlite3_column_int64(q, 14);
        const unsigned char *sp = sqlite3_column_text(q, 15);
        const unsigned char *dr = sqlite3_column_text(q, 16);
        st.spec = strdup(sp ? (const char *)sp : "");
        st.driver = dr ? strdup((const char *)dr) : NULL;
        if (!st.spec || (dr && !st.driver)) {
            free(st.spec);
            free(st.driver);
            rc = ts_err(err, errlen, TS_ENOMEM, "out of memory loading studies");
            break;
        }
        if (cb(ud, &st))
            break;
    }
    if (rc == TS_OK && r != SQLITE_ROW && r != SQLITE_DONE)
        rc = s_dberr(s, r, "loading studies", err, errlen);
    sqlite3_finalize(q);
    return rc;
}

/* ---- analyses ------------------------------------------------------- */

int store_analysis_put(store_t *s, uint64_t study, const char *json, char *err, size_t errlen)
{
    int rc = s_begin(s, err, errlen);
    if (rc)
        return rc;
    sqlite3_stmt *q = s->apt;
    sqlite3_reset(q);
    sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
    s_bind_text(q, 2, json);
    sqlite3_bind_double(q, 3, (double)time(NULL));
    int r = s_step(s, "analysis_put", q);
    sqlite3_reset(q);
    if (r != SQLITE_DONE)
        return s_dberr(s, r, "storing an analysis", err, errlen);
    return TS_OK;
}

char *store_analysis_get(store_t *s, uint64_t study, int *rcp, char *err, size_t errlen)
{
    sqlite3_stmt *q = NULL;
    char *out = NULL;
    int rc = TS_OK;
    if (sqlite3_prepare_v2(s->db, "SELECT tables FROM analyses WHERE study=?", -1, &q, NULL) !=
        SQLITE_OK) {
        rc = ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(s->db));
    } else {
        sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
        int r = s_step(s, "analysis_get", q);
        if (r == SQLITE_ROW) {
            const unsigned char *t = sqlite3_column_text(q, 0);
            out = strdup(t ? (const char *)t : "{}");
            if (!out)
                rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        } else if (r == SQLITE_DONE)
            rc = ts_err(err, errlen, TS_ENOTFOUND, "no analysis for study %llu",
                        (unsigned long long)study);
        else
            rc = s_dberr(s, r, "reading an analysis", err, errlen);
    }
    sqlite3_finalize(q);
    if (rcp)
        *rcp = rc;
    return out;
}

/* Per-study notes live in meta under "NAME:ID". */
static void s_note_key(char *key, size_t len, uint64_t study, const char *name)
{
    snprintf(key, len, "%s:%llu", name, (unsigned long long)study);
}

int store_study_note_put(store_t *s, uint64_t study, const char *name, const char *value,
                         char *err, size_t errlen)
{
    char key[128];
    sqlite3_stmt *q = NULL;
    int rc = s_begin(s, err, errlen);
    if (rc)
        return rc;
    s_note_key(key, sizeof key, study, name);
    if (sqlite3_prepare_v2(s->db, "INSERT OR REPLACE INTO meta(key, value) VALUES(?, ?)", -1, &q,
                           NULL) != SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(s->db));
    s_bind_text(q, 1, key);
    s_bind_text(q, 2, value);
    int r = s_step(s, "note_put", q);
    sqlite3_finalize(q);
    if (r != SQLITE_DONE)
        return s_dberr(s, r, "storing a study note", err, errlen);
    return TS_OK;
}

int store_study_note_get(store_t *s, uint64_t study, const char *name, char *buf, size_t len,
                         char *err, size_t errlen)
{
    char key[128];
    sqlite3_stmt *q = NULL;
    int rc;
    s_note_key(key, sizeof key, study, name);
    if (sqlite3_prepare_v2(s->db, "SELECT value FROM meta WHERE key=?", -1, &q, NULL) !=
        SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(s->db));
    s_bind_text(q, 1, key);
    int r = s_step(s, "note_get", q);
    if (r == SQLITE_ROW) {
        const unsigned char *t = sqlite3_column_text(q, 0);
        snprintf(buf, len, "%s", t ? (const char *)t : "");
        rc = TS_OK;
    } else if (r == SQLITE_DONE) {
        rc = ts_err(err, errlen, TS_ENOTFOUND, "study %llu has no note %s",
                    (unsigned long long)study, name);
    } else {
        rc = s_dberr(s, r, "reading a study note", err, errlen);
    }
    sqlite3_finalize(q);
    return rc;
}

int store_check(store_t *s, char *err, size_t errlen)
{
    sqlite3_stmt *q = NULL;
    int rc = TS_OK;
    if (sqlite3_prepare_v2(s->db, "PRAGMA integrity_check", -1, &q, NULL) != SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(s->db));
    if (sqlite3_step(q) == SQLITE_ROW) {
        const char *v = (const char *)sqlite3_column_text(q, 0);
        if (!v || strcmp(v, "ok") != 0)
            rc = ts_err(err, errlen, TS_EIO, "store integrity check: %s", v ? v : "?");
    } else
        rc = ts_err(err, errlen, TS_EIO, "store integrity check failed: %s",
                    sqlite3_errmsg(s->db));
    sqlite3_finalize(q);
    return rc ? rc : store_rows_verify(s, err, errlen);
}
