/* store_ckpt.c - the checkpointer: a thread with its own connection that
 * copies the write-ahead log into the database (see store_int.h).
 *
 * In WAL mode every committed page is written twice: once into the log
 * by COMMIT, once into the database by a checkpoint. SQLite's default
 * runs the checkpoint inside the COMMIT that makes the log pass 1000
 * pages, with its two fsyncs, on the thread that commits - the broker's
 * loop. Here the broker's connection never checkpoints
 * (wal_autocheckpoint=0); its wal hook tells this thread how large the
 * log is after each commit, and the thread runs a PASSIVE checkpoint
 * (which never waits for a lock, so it neither blocks nor is blocked by
 * the broker's commits and reads) when the log has grown by
 * STORE_CKPT_BYTES (4 MiB), or STORE_CKPT_SECONDS after a commit left pages
 * that are not yet in the database. With synchronous=NORMAL the log is
 * synced before the pages are copied and the database after, so what a
 * power cut can take is bounded by that delay (store.h). Before each
 * checkpoint the thread syncs the result files written since the last one
 * (store_rows.c), so the chunks whose lines it copies have their bytes on
 * the disk, and marks each file synced up to the end of the chunks
 * committed before the sync (PATH.rows/ID.synced): at open only the
 * chunks past that mark are read back and checked. */
#include "server/store_int.h"

#include "base/err.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

struct store_ckpt {
    sqlite3 *db;
    pthread_t th;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int stop;
    int wal;          /* the log's size after the last commit, pages */
    int base;         /* the log's size at the last checkpoint that left pages behind */
    int kick;         /* STORE_CKPT_BYTES in pages */
    int last_log, last_copied; /* the last checkpoint's counts */
    int dirty;        /* a commit since the last checkpoint */
    double dirty_t;   /* when the first such commit came */
    store_stats st;   /* the checkpoint figures */
    char err[256];    /* the last checkpoint error, until reported */
    int err_new;
    char *rows_dir;   /* the result files (store_rows.c) */
    store_tosync *sync; /* files written since the last checkpoint, their ends */
    size_t nsync, capsync;
};

static void s_deadline(struct timespec *ts, double at)
{
    ts->tv_sec = (time_t)at;
    ts->tv_nsec = (long)((at - (double)ts->tv_sec) * 1e9);
    if (ts->tv_nsec >= 1000000000L)
        ts->tv_sec++, ts->tv_nsec -= 1000000000L;
}

static int s_grown(const store_ckpt *c)
{
    /* after a checkpoint that copied everything the log restarts from 0 */
    int since = c->wal >= c->base ? c->wal - c->base : c->wal;
    return since >= c->kick;
}

static void *s_run(void *arg)
{
    store_ckpt *c = arg;
    pthread_mutex_lock(&c->mu);
    while (!c->stop) {
        if (!c->dirty) {
            pthread_cond_wait(&c->cv, &c->mu);
            continue;
        }
        double due = c->dirty_t + STORE_CKPT_SECONDS;
        if (!s_grown(c) && store_int_now() < due) {
            struct timespec ts;
            s_deadline(&ts, due);
            pthread_cond_timedwait(&c->cv, &c->mu, &ts);
            continue;
        }
        c->dirty = 0;
        /* the result files first: a chunk's line in the database has its
         * bytes on the disk */
        store_tosync *ids = c->sync;
        size_t nids = c->nsync;
        c->sync = NULL;
        c->nsync = c->capsync = 0;
        pthread_mutex_unlock(&c->mu);
        double t0 = store_int_now();
        store_rows_sync(c->rows_dir, ids, nids);
        free(ids);
        int nlog = 0, ncopied = 0;
        int rc = sqlite3_wal_checkpoint_v2(c->db, NULL, SQLITE_CHECKPOINT_PASSIVE, &nlog,
                                           &ncopied);
        double ms = (store_int_now() - t0) * 1e3;
        pthread_mutex_lock(&c->mu);
        if (rc == SQLITE_OK) {
            c->st.checkpoints++;
            c->st.ckpt_total_ms += ms;
            if (ms > c->st.ckpt_max_ms)
                c->st.ckpt_max_ms = ms;
            /* the counts are the log's since it last restarted */
            if (nlog < c->last_log || ncopied < c->last_copied)
                c->last_copied = 0;
            if (ncopied > c->last_copied)
                c->st.ckpt_pages += (uint64_t)(ncopied - c->last_copied);
            c->last_log = nlog;
            c->last_copied = ncopied;
            if ((uint64_t)nlog > c->st.wal_pages_max)
                c->st.wal_pages_max = (uint64_t)nlog;
            c->base = ncopied < nlog ? nlog : 0;
            if (ncopied < nlog && !c->dirty) {
                /* a reader holds older pages: try again later */
                c->dirty = 1;
                c->dirty_t = store_int_now();
            }
        } else if (rc != SQLITE_BUSY && rc != SQLITE_LOCKED) {
            c->st.ckpt_errors++;
            snprintf(c->err, sizeof c->err, "%s", sqlite3_errmsg(c->db));
            c->err_new = 1;
            if (!c->dirty) {
                c->dirty = 1;
                c->dirty_t = store_int_now();
            }
        }
    }
    pthread_mutex_unlock(&c->mu);
    return NULL;
}

store_ckpt *store_ckpt_start(const char *path, char *err, size_t errlen)
{
    store_ckpt *c = calloc(1, sizeof *c);
    if (!c) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        return NULL;
    }
    int rc = sqlite3_open_v2(path, &c->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX, NULL);
    if (rc == SQLITE_OK) {
        sqlite3_busy_timeout(c->db, 2000);
        rc = sqlite3_exec(c->db,
                          "PRAGMA synchronous=NORMAL; PRAGMA cache_size=-256;"
                          "PRAGMA journal_size_limit=67108864; PRAGMA wal_autocheckpoint=0;",
                          NULL, NULL, NULL);
    }
    sqlite3_stmt *q = NULL;
    if (rc == SQLITE_OK &&
        (rc = sqlite3_prepare_v2(c->db, "PRAGMA page_size", -1, &q, NULL)) == SQLITE_OK &&
        sqlite3_step(q) == SQLITE_ROW) {
        int ps = sqlite3_column_int(q, 0);
        c->kick = ps > 0 ? STORE_CKPT_BYTES / ps : 1024;
    }
    sqlite3_finalize(q);
    if (c->kick < 1)
        c->kick = 1;
    if (rc != SQLITE_OK) {
        ts_err(err, errlen, TS_EIO, "store %s: cannot open its checkpoint connection: %s", path,
               c->db ? sqlite3_errmsg(c->db) : sqlite3_errstr(rc));
        sqlite3_close(c->db);
        free(c);
        return NULL;
    }
    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_mutex_init(&c->mu, NULL);
    pthread_cond_init(&c->cv, &ca);
    pthread_condattr_destroy(&ca);
    size_t pl = strlen(path);
    if ((c->rows_dir = malloc(pl + 6)))
        memcpy(c->rows_dir, path, pl), memcpy(c->rows_dir + pl, ".rows", 6);
    if (!c->rows_dir || pthread_create(&c->th, NULL, s_run, c) != 0) {
        ts_err(err, errlen, TS_EIO, "store %s: cannot start the checkpoint thread", path);
        free(c->rows_dir);
        pthread_cond_destroy(&c->cv);
        pthread_mutex_destroy(&c->mu);
        sqlite3_close(c->db);
        free(c);
        return NULL;
    }
    return c;
}

void store_ckpt_stop(store_ckpt *c)
{
    if (!c)
        return;
    pthread_mutex_lock(&c->mu);
    c->stop = 1;
    pthread_cond_signal(&c->cv);
    pthread_mutex_unlock(&c->mu);
    pthread_join(c->th, NULL);
    pthread_cond_destroy(&c->cv);
    pthread_mutex_destroy(&c->mu);
    sqlite3_close(c->db);
    free(c->sync);
    free(c->rows_dir);
    free(c);
}

int store_ckpt_wal(void *ud, sqlite3 *db, const char *name, int pages)
{
    (void)db, (void)name;
    store_ckpt *c = ud;
    pthread_mutex_lock(&c->mu);
    c->wal = pages;
    if (!c->dirty) {
        c->dirty = 1;
        c->dirty_t = store_int_now();
        pthread_cond_signal(&c->cv);
    } else if (s_grown(c))
        pthread_cond_signal(&c->cv);
    pthread_mutex_unlock(&c->mu);
    return SQLITE_OK;
}

void store_ckpt_note(store_ckpt *c, uint64_t study, uint64_t end)
{
    pthread_mutex_lock(&c->mu);
    size_t i = 0;
    while (i < c->nsync && c->sync[i].study != study)
        i++;
    if (i == c->nsync && c->nsync == c->capsync) {
        size_t cap = c->capsync ? 2 * c->capsync : 8;
        store_tosync *p = realloc(c->sync, cap * sizeof *p);
        if (p) {
            c->sync = p;
            c->capsync = cap;
        }
    }
    if (i < c->nsync) {
        if (end > c->sync[i].end)
            c->sync[i].end = end;
    } else if (c->nsync < c->capsync) /* out of memory: synced (and marked) at close */
        c->sync[c->nsync++] = (store_tosync){study, end};
    pthread_mutex_unlock(&c->mu);
}

void store_ckpt_stats(store_ckpt *c, store_stats *st)
{
    pthread_mutex_lock(&c->mu);
    st->checkpoints = c->st.checkpoints;
    st->ckpt_max_ms = c->st.ckpt_max_ms;
    st->ckpt_total_ms = c->st.ckpt_total_ms;
    st->ckpt_pages = c->st.ckpt_pages;
    st->wal_pages_max = c->st.wal_pages_max;
    st->ckpt_errors = c->st.ckpt_errors;
    pthread_mutex_unlock(&c->mu);
}

int store_ckpt_error(store_ckpt *c, char *err, size_t errlen)
{
    int rc = 0;
    pthread_mutex_lock(&c->mu);
    if (c->err_new) {
        c->err_new = 0;
        rc = ts_err(err, errlen, TS_EIO, "store: copying the log into the database failed: "
                    "%s (tried again; the rows stay in the log meanwhile)", c->err);
    }
    pthread_mutex_unlock(&c->mu);
    return rc;
}
