/* test_store_scan.c - the store's reading side and its upkeep: a study's
 * chunks come back in one pass in row order with their failures, a
 * reader connection sees what is committed and cannot write, a schema-1
 * store (results WITHOUT ROWID) is upgraded at open with every row kept,
 * overlapping chunks are repaired in one pass keeping the first outcome
 * of every row, the checkpointer thread copies the log into the database
 * (not the commits), a batch is full at 2 MiB of outputs, and a process
 * that dies without closing keeps every committed batch. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "base/err.h"
#include "server/store.h"
#include "tests/unit/scratch_store.h"

static int s_setup(void **state)
{
    s_scratch_path("store-scan");
    return s_teardown(state);
}

static uint64_t s_add(store_t *s, uint64_t rows)
{
    store_study st;
    memset(&st, 0, sizeof st);
    snprintf(st.name, sizeof st.name, "scan");
    strcpy(st.kind, "mc");
    strcpy(st.model, "sumsq6");
    st.rows_total = rows;
    st.child_index = -1;
    st.state = 1;
    st.spec = "{\"name\":\"x\"}";
    char err[TS_ERRLEN];
    assert_int_equal(store_study_add(s, &st, err, sizeof err), 0);
    return st.id;
}

/* row r's outputs: (r + 0.5, -r) */
static void s_fill(double *out, uint64_t first, size_t n)
{
    for (size_t i = 0; i < n; i++)
        out[2 * i] = (double)(first + i) + 0.5, out[2 * i + 1] = -(double)(first + i);
}

static void s_put(store_t *s, uint64_t id, uint64_t first, size_t n)
{
    double *o = malloc(n * 2 * sizeof *o);
    char err[TS_ERRLEN];
    s_fill(o, first, n);
    assert_int_equal(store_results_put(s, id, first, n, o, 2, err, sizeof err), 1);
    free(o);
}

typedef struct {
    uint64_t firsts[16], ns[16];
    size_t nchunks;
    uint64_t fail_rows[16];
    char fail_status[16][32];
    size_t nfails;
    int bad_values;
    size_t stop_after;
} s_chunks;

static int s_chunk(void *ud, uint64_t first, size_t n, const double *out, size_t nout,
                   const store_fail *fails, size_t nfails)
{
    s_chunks *c = ud;
    assert_int_equal(nout, 2);
    assert_true(((uintptr_t)out % sizeof(double)) == 0);
    c->firsts[c->nchunks] = first;
    c->ns[c->nchunks++] = n;
    for (size_t i = 0; i < n; i++)
        if (out[2 * i] != (double)(first + i) + 0.5 || out[2 * i + 1] != -(double)(first + i))
            c->bad_values++;
    for (size_t k = 0; k < nfails; k++) {
        assert_true(fails[k].row >= first && fails[k].row < first + n);
        c->fail_rows[c->nfails] = fails[k].row;
        snprintf(c->fail_status[c->nfails++], 32, "%s:%s", fails[k].status, fails[k].reason);
    }
    return c->stop_after && c->nchunks >= c->stop_after;
}

static void a_study_should_read_back_in_one_pass_in_row_order(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    uint64_t id = s_add(s, 1000), other = s_add(s, 1000);
    /* written out of order, as two workers return them, with another study between */
    s_put(s, id, 500, 300);
    s_put(s, other, 0, 100);
    s_put(s, id, 0, 200);
    s_put(s, id, 200, 300);
    assert_int_equal(store_failure_put(s, id, 201, "timeout", "3000 s", err, sizeof err), 0);
    assert_int_equal(store_failure_put(s, id, 799, "skipped_out", "", err, sizeof err), 0);
    assert_int_equal(store_failure_put(s, id, 5, "crashed", "signal 11", err, sizeof err), 0);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    s_chunks c;
    memset(&c, 0, sizeof c);
    assert_int_equal(store_scan_results(s, id, 0, s_chunk, &c, err, sizeof err), 800);
    assert_int_equal(c.nchunks, 3);
    uint64_t want[] = {0, 200, 500}, wantn[] = {200, 300, 300};
    assert_memory_equal(c.firsts, want, sizeof want);
    assert_memory_equal(c.ns, wantn, sizeof wantn);
    assert_int_equal(c.bad_values, 0);
    assert_int_equal(c.nfails, 3);
    assert_int_equal(c.fail_rows[0], 5);
    assert_string_equal(c.fail_status[0], "crashed:signal 11");
    assert_int_equal(c.fail_rows[1], 201);
    assert_string_equal(c.fail_status[1], "timeout:3000 s");
    assert_int_equal(c.fail_rows[2], 799);
    /* from a row inside a chunk: that chunk (with its failures) and the rest */
    memset(&c, 0, sizeof c);
    assert_int_equal(store_scan_results(s, id, 250, s_chunk, &c, err, sizeof err), 600);
    assert_int_equal(c.firsts[0], 200);
    assert_int_equal(c.nfails, 2);
    assert_int_equal(c.fail_rows[0], 201);
    /* a non-zero return stops */
    memset(&c, 0, sizeof c);
    c.stop_after = 1;
    assert_int_equal(store_scan_results(s, id, 0, s_chunk, &c, err, sizeof err), 200);
    assert_int_equal(c.nchunks, 1);
    store_close(&s);
}

static void a_damaged_chunk_should_be_named(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    uint64_t id = s_add(s, 100);
    s_put(s, id, 0, 10);
    s_put(s, id, 10, 10);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    store_close(&s);
    /* a flipped bit in the second chunk's bytes (160 .. 319 of the file) */
    char p[320];
    snprintf(p, sizeof p, "%s.rows/%llu", s_path, (unsigned long long)id);
    FILE *f = fopen(p, "r+b");
    assert_non_null(f);
    assert_int_equal(fseek(f, 200, SEEK_SET), 0);
    int ch = fgetc(f);
    assert_int_equal(fseek(f, 200, SEEK_SET), 0);
    fputc(ch ^ 0x10, f);
    fclose(f);
    s = store_open(s_path, err, sizeof err);
    s_chunks c;
    memset(&c, 0, sizeof c);
    assert_int_equal(store_scan_results(s, id, 0, s_chunk, &c, err, sizeof err), TS_EIO);
    assert_non_null(strstr(err, "rows 10..19 of study"));
    assert_non_null(strstr(err, "do not match their check"));
    assert_int_equal(c.nchunks, 1);
    uint64_t first = 0, n = 0;
    size_t nout = 0;
    double *out = NULL;
    assert_int_equal(store_chunk_at(s, id, 12, &first, &n, &nout, &out, err, sizeof err),
                     TS_EIO);
    assert_null(out);
    /* the store's check reads every file and names the rows */
    err[0] = '\0';
    assert_int_equal(store_check(s, err, sizeof err), TS_EIO);
    assert_non_null(strstr(err, "rows 10..19 of study"));
    /* a chunk of the table (as schema 2 wrote them) whose blob is short */
    store_close(&s);
    sqlite3 *db;
    assert_int_equal(sqlite3_open(s_path, &db), SQLITE_OK);
    assert_int_equal(sqlite3_exec(db, "UPDATE results SET out = zeroblob(24), off = NULL WHERE "
                                      "first = 10", NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(db);
    s = store_open(s_path, err, sizeof err);
    memset(&c, 0, sizeof c);
    assert_int_equal(store_scan_results(s, id, 0, s_chunk, &c, err, sizeof err), TS_EIO);
    assert_non_null(strstr(err, "chunk at row 10 of study"));
    store_close(&s);
}

static void a_reader_should_see_commits_and_not_write(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    uint64_t id = s_add(s, 100);
    s_put(s, id, 0, 10);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    s_put(s, id, 10, 10); /* in the open batch */
    store_t *r = store_open_reader(s_path, err, sizeof err);
    assert_non_null(r);
    assert_int_equal(store_results_scan(r, id, 0, 0, NULL, NULL, err, sizeof err), 10);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    assert_int_equal(store_results_scan(r, id, 0, 0, NULL, NULL, err, sizeof err), 20);
    double o[2] = {1, 2};
    assert_int_equal(store_results_put(r, id, 50, 1, o, 2, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "only reads"));
    store_close(&r);
    assert_null(r);
    store_close(&s);
    /* a reader of a file that is not a store */
    FILE *f = fopen(s_path, "w");
    fputs("not a database, only text long enough to be looked at..................", f);
    fclose(f);
    err[0] = '\0';
    assert_null(store_open_reader(s_path, err, sizeof err));
    assert_true(strlen(err) > 0);
}

/* a store as the broker of schema 1 (v = 1) or 2 made it */
static void s_make_schema(uint64_t *id, int v)
{
    sqlite3 *db;
    assert_int_equal(sqlite3_open(s_path, &db), SQLITE_OK);
    const char *ddl =
        "PRAGMA journal_mode=WAL;"
        "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT);"
        "CREATE TABLE studies(id INTEGER PRIMARY KEY AUTOINCREMENT,"
        " parent INTEGER NOT NULL DEFAULT 0, name TEXT, kind TEXT, model TEXT,"
        " state INTEGER NOT NULL, rows_total INTEGER, rows_done INTEGER, rows_failed INTEGER,"
        " submitted REAL, started REAL, finished REAL, message TEXT, grp TEXT,"
        " child_index INTEGER, spec TEXT NOT NULL, driver TEXT);"
        "CREATE TABLE failures(study INTEGER NOT NULL, row INTEGER NOT NULL,"
        " status TEXT NOT NULL, reason TEXT, PRIMARY KEY(study, row)) WITHOUT ROWID;"
        "CREATE TABLE analyses(study INTEGER PRIMARY KEY, tables TEXT, created REAL);"
        "INSERT INTO studies(state, rows_total, rows_done, rows_failed, spec, child_index)"
        " VALUES(1, 3000, 3000, 1, '{}', -1);"
        "INSERT INTO failures VALUES(1, 1500, 'timeout', 'slow');";
    assert_int_equal(sqlite3_exec(db, ddl, NULL, NULL, NULL), SQLITE_OK);
    assert_int_equal(sqlite3_exec(db, v == 1 ?
        "CREATE TABLE results(study INTEGER NOT NULL, first INTEGER NOT NULL,"
        " n INTEGER NOT NULL, nout INTEGER NOT NULL, out BLOB NOT NULL,"
        " PRIMARY KEY(study, first)) WITHOUT ROWID;"
        "INSERT INTO meta VALUES('schema', '1');" :
        "CREATE TABLE results(study INTEGER NOT NULL, first INTEGER NOT NULL,"
        " n INTEGER NOT NULL, nout INTEGER NOT NULL, out BLOB NOT NULL, UNIQUE(study, first));"
        "CREATE INDEX results_span ON results(study, first, n);"
        "INSERT INTO meta VALUES('schema', '2');", NULL, NULL, NULL), SQLITE_OK);
    sqlite3_stmt *q;
    sqlite3_prepare_v2(db, "INSERT INTO results VALUES(1, ?, 1000, 2, ?)", -1, &q, NULL);
    double *o = malloc(1000 * 2 * sizeof *o);
    for (uint64_t first = 2000;; first -= 1000) {
        s_fill(o, first, 1000);
        sqlite3_bind_int64(q, 1, (sqlite3_int64)first);
        sqlite3_bind_blob(q, 2, o, 1000 * 2 * sizeof *o, SQLITE_STATIC);
        assert_int_equal(sqlite3_step(q), SQLITE_DONE);
        sqlite3_reset(q);
        if (first == 0)
            break;
    }
    free(o);
    sqlite3_finalize(q);
    sqlite3_close(db);
    *id = 1;
}

static void a_schema1_store_should_be_upgraded_with_every_row(void **state)
{
    (void)state;
    uint64_t id;
    s_make_schema(&id, 1);
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    store_stats st;
    store_get_stats(s, &st);
    assert_int_equal(st.upgraded_from, 1);
    s_chunks c;
    memset(&c, 0, sizeof c);
    assert_int_equal(store_scan_results(s, id, 0, s_chunk, &c, err, sizeof err), 3000);
    assert_int_equal(c.nchunks, 3);
    assert_int_equal(c.bad_values, 0);
    assert_int_equal(c.nfails, 1);
    assert_int_equal(c.fail_rows[0], 1500);
    /* the keys still refuse a second copy of a chunk */
    double o[2] = {0, 0};
    assert_int_equal(store_results_put(s, id, 1000, 1, o, 2, err, sizeof err), 0);
    store_close(&s);
    sqlite3 *db;
    assert_int_equal(sqlite3_open(s_path, &db), SQLITE_OK);
    sqlite3_stmt *q;
    sqlite3_prepare_v2(db, "SELECT (SELECT value FROM meta WHERE key='schema'), (SELECT sql "
                           "FROM sqlite_master WHERE name='results')", -1, &q, NULL);
    assert_int_equal(sqlite3_step(q), SQLITE_ROW);
    assert_string_equal((const char *)sqlite3_column_text(q, 0), "3");
    assert_null(strstr((const char *)sqlite3_column_text(q, 1), "WITHOUT ROWID"));
    sqlite3_finalize(q);
    sqlite3_close(db);
    /* opened again: nothing more to upgrade */
    s = store_open(s_path, err, sizeof err);
    store_get_stats(s, &st);
    assert_int_equal(st.upgraded_from, 0);
    store_close(&s);
}

/* A schema-2 store (every chunk's outputs in the table) is upgraded
 * in place: its chunks stay and read as before, new chunks go to the
 * study's file, and one scan reads both in row order. */
static void a_schema2_store_should_keep_its_chunks_and_write_new_ones_to_files(void **state)
{
    (void)state;
    uint64_t id;
    s_make_schema(&id, 2);
    sqlite3 *db;
    assert_int_equal(sqlite3_open(s_path, &db), SQLITE_OK);
    assert_int_equal(sqlite3_exec(db, "DELETE FROM results WHERE first=2000; UPDATE studies "
                                      "SET rows_done=2000", NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(db);
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    store_stats st;
    store_get_stats(s, &st);
    assert_int_equal(st.upgraded_from, 2);
    assert_int_equal(st.schema, 3);
    s_put(s, id, 2000, 1000);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    store_close(&s);
    s = store_open(s_path, err, sizeof err);
    store_get_stats(s, &st);
    assert_int_equal(st.upgraded_from, 0);
    s_chunks c;
    memset(&c, 0, sizeof c);
    assert_int_equal(store_scan_results(s, id, 0, s_chunk, &c, err, sizeof err), 3000);
    assert_int_equal(c.nchunks, 3);
    assert_int_equal(c.bad_values, 0);
    assert_int_equal(c.nfails, 1);
    uint64_t done = 0, failed = 0;
    assert_int_equal(store_results_count(s, id, &done, &failed, err, sizeof err), 0);
    assert_int_equal(done, 3000);
    assert_int_equal(store_check(s, err, sizeof err), 0);
    store_close(&s);
    assert_int_equal(sqlite3_open(s_path, &db), SQLITE_OK);
    sqlite3_stmt *q;
    sqlite3_prepare_v2(db, "SELECT sum(off IS NULL), sum(off IS NOT NULL) FROM results", -1,
                       &q, NULL);
    assert_int_equal(sqlite3_step(q), SQLITE_ROW);
    assert_int_equal(sqlite3_column_int(q, 0), 2);
    assert_int_equal(sqlite3_column_int(q, 1), 1);
    sqlite3_finalize(q);
    sqlite3_close(db);
}

static void overlapping_chunks_should_be_repaired_keeping_first_outcomes(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    uint64_t id = s_add(s, 100), sound = s_add(s, 100);
    s_put(s, id, 0, 50);
    s_put(s, id, 50, 40);
    s_put(s, sound, 0, 100);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    store_close(&s);
    /* as two brokers made them: [10, 30) inside [0, 50); [40, 70) across
     * two chunks; [60, 80) inside the second; [95, 105) past the end;
     * [90, 95) sound, between them. A chunk that overlaps an earlier one
     * keeps only the rows no other chunk holds: the wrong values of the
     * first three are never kept. */
    sqlite3 *db;
    assert_int_equal(sqlite3_open(s_path, &db), SQLITE_OK);
    sqlite3_stmt *q;
    sqlite3_prepare_v2(db, "INSERT INTO results(study, first, n, nout, out) VALUES(?, ?, ?, 2, "
                       "?)", -1, &q, NULL);
    uint64_t ch[][2] = {{10, 20}, {40, 30}, {60, 20}, {95, 10}, {90, 5}};
    double o[60];
    for (size_t i = 0; i < 5; i++) {
        for (size_t k = 0; k < 60; k++)
            o[k] = 1e300;
        if (ch[i][0] == 90 || ch[i][0] == 95)
            s_fill(o, ch[i][0], (size_t)ch[i][1]);
    sqlite3_bind_int64(q, 1, (sqlite3_int64)id);
        sqlite3_bind_int64(q, 2, (sqlite3_int64)ch[i][0]);
        sqlite3_bind_int64(q, 3, (sqlite3_int64)ch[i][1]);
        sqlite3_bind_blob(q, 4, o, (int)(ch[i][1] * 2 * sizeof(double)), SQLITE_STATIC);
        assert_int_equal(sqlite3_step(q), SQLITE_DONE);
        sqlite3_reset(q);
    }
    sqlite3_finalize(q);
    sqlite3_close(db);
    s = store_open(s_path, err, sizeof err);
    uint64_t dropped = 0;
    assert_int_equal(store_repair_overlaps(s, &dropped, err, sizeof err), 0);
    /* 20 + 30 + 20 duplicated rows, 5 past the end */
    assert_int_equal(dropped, 75);
    s_chunks c;
    memset(&c, 0, sizeof c);
    assert_int_equal(store_scan_results(s, id, 0, s_chunk, &c, err, sizeof err), 100);
    assert_int_equal(c.bad_values, 0);
    uint64_t want[] = {0, 50, 90, 95}, wantn[] = {50, 40, 5, 5};
    assert_int_equal(c.nchunks, 4);
    assert_memory_equal(c.firsts, want, sizeof want);
    assert_memory_equal(c.ns, wantn, sizeof wantn);
    memset(&c, 0, sizeof c);
    assert_int_equal(store_scan_results(s, sound, 0, s_chunk, &c, err, sizeof err), 100);
    /* a sound store: nothing to do */
    assert_int_equal(store_repair_overlaps(s, &dropped, err, sizeof err), 0);
    assert_int_equal(dropped, 0);
    store_close(&s);
}

static void the_checkpointer_should_copy_the_log_not_the_commits(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    uint64_t id = s_add(s, 1000000);
    /* 40 batches of 5000 rows x 2 outputs: 80 KB each, 3.2 MB in all */
    for (uint64_t b = 0; b < 40; b++) {
        s_put(s, id, b * 5000, 5000);
        assert_int_equal(store_commit(s, err, sizeof err), 0);
    }
    store_stats st;
    store_get_stats(s, &st);
    assert_true(st.commits >= 40);
    assert_int_equal(st.commit_rows, 200000);
    /* the thread copies within a second of the last commit: wait for it
     * (an event, bounded at 60 s for a loaded machine) */
    struct stat sb;
    for (int i = 0; i < 6000; i++) {
        store_get_stats(s, &st);
        if (st.checkpoints >= 1 && st.ckpt_pages >= 1)
            break;
        struct timespec ts = {0, 10000000L};
        nanosleep(&ts, NULL);
    }
    assert_true(st.checkpoints >= 1);
    /* the batches' pages went into the database, by the thread */
    assert_true(st.checkpoints >= 1 && st.ckpt_pages >= 1);
    assert_int_equal(st.ckpt_errors, 0);
    assert_int_equal(store_health(s, err, sizeof err), 0);
    /* the outputs' bytes are in the study's file, written once; the
     * database holds their index lines, far smaller */
    char p[320];
    snprintf(p, sizeof p, "%s.rows/%llu", s_path, (unsigned long long)id);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_size, 3200000);
    assert_int_equal(stat(s_path, &sb), 0);
    assert_true(sb.st_size < 800000);
    store_close(&s);
}

static void a_batch_should_be_full_at_2_mib_of_outputs(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    uint64_t id = s_add(s, 1000000);
    assert_false(store_batch_full(s));
    /* chunks of 16 384 rows x 2 outputs = 256 KiB: full at the 8th */
    for (int k = 0; k < 8; k++) {
        assert_false(store_batch_full(s));
        s_put(s, id, (uint64_t)k * 16384, 16384);
    }
    assert_true(store_batch_full(s));
    /* a duplicate adds nothing; a commit empties the batch */
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    assert_false(store_batch_full(s));
    double o[2] = {0, 0};
    assert_int_equal(store_results_put(s, id, 0, 1, o, 2, err, sizeof err), 0);
    assert_false(store_batch_full(s));
    store_close(&s);
}

static void a_process_killed_without_closing_should_keep_its_commits(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    uint64_t id = s_add(s, 100000);
    store_close(&s);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        store_t *c = store_open(s_path, err, sizeof err);
        if (!c)
            _exit(2);
        double *o = malloc(10000 * 2 * sizeof *o);
        for (uint64_t b = 0; b < 5; b++) {
            s_fill(o, b * 10000, 10000);
            if (store_results_put(c, id, b * 10000, 10000, o, 2, err, sizeof err) != 1 ||
                store_commit(c, err, sizeof err))
                _exit(3);
        }
        s_fill(o, 50000, 10000); /* the open batch, never committed */
        store_results_put(c, id, 50000, 10000, o, 2, err, sizeof err);
        _exit(0); /* as kill -9: no close, no checkpoint, no commit */
    }
    int wst = 0;
    assert_int_equal(waitpid(pid, &wst, 0), pid);
    assert_true(WIFEXITED(wst) && WEXITSTATUS(wst) == 0);
    s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    s_chunks c;
    memset(&c, 0, sizeof c);
    assert_int_equal(store_scan_results(s, id, 0, s_chunk, &c, err, sizeof err), 50000);
    assert_int_equal(c.nchunks, 5);
    assert_int_equal(c.bad_values, 0);
    assert_int_equal(store_check(s, err, sizeof err), 0);
    /* the open batch's bytes, written but never indexed, are cut off */
    char p[320];
    struct stat sb;
    snprintf(p, sizeof p, "%s.rows/%llu", s_path, (unsigned long long)id);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_size, 50000 * 2 * 8);
    /* and the rows flown again take their place */
    s_put(s, id, 50000, 10000);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    store_close(&s);
    s = store_open(s_path, err, sizeof err);
    memset(&c, 0, sizeof c);
    assert_int_equal(store_scan_results(s, id, 0, s_chunk, &c, err, sizeof err), 60000);
    assert_int_equal(c.bad_values, 0);
    store_close(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(a_study_should_read_back_in_one_pass_in_row_order,
                                        s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(a_damaged_chunk_should_be_named, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(a_reader_should_see_commits_and_not_write, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(a_schema1_store_should_be_upgraded_with_every_row,
                                        s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(
            a_schema2_store_should_keep_its_chunks_and_write_new_ones_to_files, s_setup,
            s_teardown),
        cmocka_unit_test_setup_teardown(
            overlapping_chunks_should_be_repaired_keeping_first_outcomes, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(the_checkpointer_should_copy_the_log_not_the_commits,
                                        s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(a_batch_should_be_full_at_2_mib_of_outputs, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(
            a_process_killed_without_closing_should_keep_its_commits, s_setup, s_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
