/* test_store.c - the SQLite store: a row's outcome is stored once and a
 * duplicate ignored, everything committed survives a reopen, an open batch
 * that is never committed leaves nothing behind, outputs come back bit for
 * bit, and an injected I/O error is reported, not crashed on. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

#include "base/err.h"
#include "server/store.h"
#include "tests/unit/scratch_store.h"

static int s_setup(void **state)
{
    s_scratch_path("store");
    return s_teardown(state);
}

static uint64_t s_add(store_t *s, const char *name, uint64_t rows)
{
    store_study st;
    memset(&st, 0, sizeof st);
    snprintf(st.name, sizeof st.name, "%s", name);
    strcpy(st.kind, "mc");
    strcpy(st.model, "sumsq6");
    st.rows_total = rows;
    st.child_index = -1;
    st.spec = "{\"name\":\"x\"}";
    char err[TS_ERRLEN];
    assert_int_equal(store_study_add(s, &st, err, sizeof err), 0);
    assert_true(st.id > 0);
    return st.id;
}

typedef struct {
    uint64_t rows[16];
    double out[16][2];
    char status[16][32];
    size_t n;
} s_seen;

static int s_collect(void *ud, uint64_t row, const char *status, const char *reason,
                     const double *out, size_t nout)
{
    (void)reason;
    s_seen *c = ud;
    assert_int_equal(nout, 2);
    c->rows[c->n] = row;
    memcpy(c->out[c->n], out, 2 * sizeof(double));
    snprintf(c->status[c->n], sizeof c->status[0], "%s", status ? status : "");
    c->n++;
    return 0;
}

static void a_row_should_be_stored_once(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    uint64_t id = s_add(s, "a", 10);
    double o1[2] = {1.5, -0.0}, o2[2] = {99, 99};
    assert_int_equal(store_result_put(s, id, 3, NULL, NULL, o1, 2, err, sizeof err), 1);
    /* a late duplicate, even with other numbers, is ignored */
    assert_int_equal(store_result_put(s, id, 3, NULL, NULL, o2, 2, err, sizeof err), 0);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    assert_int_equal(store_result_put(s, id, 3, "timeout", "x", o2, 2, err, sizeof err), 0);
    s_seen c = {0};
    assert_int_equal(store_results_scan(s, id, 0, 0, s_collect, &c, err, sizeof err), 1);
    assert_memory_equal(c.out[0], o1, sizeof o1);
    assert_string_equal(c.status[0], "");
    store_close(&s);
    assert_null(s);
}

static void committed_rows_should_survive_a_reopen(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    store_t *s = store_open(s_path, err, sizeof err);
    uint64_t id = s_add(s, "b", 5);
    double nanout[2] = {NAN, 5e-324};
    for (uint64_t r = 0; r < 3; r++) {
        double o[2] = {(double)r / 3.0, 1.0 / 7.0};
        assert_int_equal(store_result_put(s, id, r, NULL, NULL, o, 2, err, sizeof err), 1);
    }
    assert_int_equal(store_result_put(s, id, 4, "skipped_out", "radius", nanout, 2, err,
                                      sizeof err), 1);
    assert_int_equal(store_pending(s), 4);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    store_close(&s);

    s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    uint64_t done = 0, failed = 0;
    assert_int_equal(store_results_count(s, id, &done, &failed, err, sizeof err), 0);
    assert_int_equal(done, 4);
    assert_int_equal(failed, 1);
    s_seen c = {0};
    assert_int_equal(store_results_scan(s, id, 1, 2, s_collect, &c, err, sizeof err), 2);
    assert_int_equal(c.rows[0], 1);
    assert_int_equal(c.rows[1], 2);
    assert_true(c.out[0][0] == 1.0 / 3.0 && c.out[1][1] == 1.0 / 7.0);
    c.n = 0;
    store_results_scan(s, id, 4, 0, s_collect, &c, err, sizeof err);
    assert_string_equal(c.status[0], "skipped_out");
    assert_true(isnan(c.out[0][0]));
    assert_memory_equal(&c.out[0][1], &nanout[1], sizeof(double));
    store_close(&s);
}

static void an_uncommitted_batch_should_leave_nothing(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    store_t *s = store_open(s_path, err, sizeof err);
    uint64_t id = s_add(s, "c", 5);
    double o[2] = {1, 2};
    assert_int_equal(store_result_put(s, id, 0, NULL, NULL, o, 2, err, sizeof err), 1);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    assert_int_equal(store_result_put(s, id, 1, NULL, NULL, o, 2, err, sizeof err), 1);
    /* simulate kill -9: a second connection sees only the committed row, and
     * the open transaction dies with its connection */
    sqlite3 *db2;
    assert_int_equal(sqlite3_open(s_path, &db2), SQLITE_OK);
    sqlite3_stmt *q;
    sqlite3_prepare_v2(db2, "SELECT count(*) FROM results WHERE study=?", -1, &q, NULL);
    sqlite3_bind_int64(q, 1, (sqlite3_int64)id);
    assert_int_equal(sqlite3_step(q), SQLITE_ROW);
    assert_int_equal(sqlite3_column_int(q, 0), 1);
    sqlite3_finalize(q);
    sqlite3_close(db2);
    store_close(&s); /* close commits, like a clean stop */
}

typedef struct {
    const char *op;
    int code;
} s_fault_plan;

static int s_fault(void *ud, const char *op)
{
    s_fault_plan *p = ud;
    return strcmp(op, p->op) == 0 ? p->code : SQLITE_OK;
}

static void injected_io_errors_should_be_reported(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    uint64_t id = s_add(s, "d", 5);
    s_fault_plan p = {"result_put", SQLITE_FULL};
    store_set_fault(s, s_fault, &p);
    double o[2] = {1, 2};
    assert_int_equal(store_result_put(s, id, 0, NULL, NULL, o, 2, err, sizeof err), TS_EIO);
    assert_non_null(strstr(err, "full"));
    assert_non_null(strstr(err, "free space there, then submit the study again"));
    p.op = "commit";
    p.code = SQLITE_IOERR;
    assert_int_equal(store_result_put(s, id, 1, NULL, NULL, o, 2, err, sizeof err), 1);
    assert_int_equal(store_commit(s, err, sizeof err), TS_EIO);
    store_set_fault(s, NULL, NULL);
    /* under a file size limit far above the store's files, an I/O error
     * is not blamed on the limit */
    struct rlimit rl0, rl;
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &rl0), 0);
    rl = rl0;
    rl.rlim_cur = (rlim_t)1 << 34; /* 16 GiB */
    if (rl0.rlim_max == RLIM_INFINITY || rl0.rlim_max >= rl.rlim_cur) {
        assert_int_equal(setrlimit(RLIMIT_FSIZE, &rl), 0);
        store_set_fault(s, s_fault, &p);
        assert_int_equal(store_result_put(s, id, 1, NULL, NULL, o, 2, err, sizeof err), 1);
        assert_int_equal(store_commit(s, err, sizeof err), TS_EIO);
        store_set_fault(s, NULL, NULL);
        assert_int_equal(setrlimit(RLIMIT_FSIZE, &rl0), 0);
        assert_null(strstr(err, "file size limit"));
    }
    /* the failed batch was rolled back: row 1 is not there, the store works */
    uint64_t done = 9, failed = 9;
    assert_int_equal(store_results_count(s, id, &done, &failed, err, sizeof err), 0);
    assert_int_equal(done, 0);
    assert_int_equal(store_result_put(s, id, 1, NULL, NULL, o, 2, err, sizeof err), 1);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    p.op = "study_add";
    store_set_fault(s, s_fault, &p);
    store_study st;
    memset(&st, 0, sizeof st);
    st.spec = "{}";
    assert_int_equal(store_study_add(s, &st, err, sizeof err), TS_EIO);
    store_set_fault(s, NULL, NULL);
    assert_int_equal(store_check(s, err, sizeof err), 0);
    store_close(&s);
}

static void chunks_should_read_back_row_by_row(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    store_t *s = store_open(s_path, err, sizeof err);
    uint64_t id = s_add(s, "g", 100);
    double out[10][2];
    for (int i = 0; i < 10; i++)
        out[i][0] = i + 0.25, out[i][1] = -i;
    /* rows 10..14 and 20..24 as two chunks, row 12 failed */
    assert_int_equal(store_results_put(s, id, 10, 5, &out[0][0], 2, err, sizeof err), 1);
    assert_int_equal(store_results_put(s, id, 20, 5, &out[5][0], 2, err, sizeof err), 1);
    assert_int_equal(store_results_put(s, id, 20, 5, &out[5][0], 2, err, sizeof err), 0);
    assert_int_equal(store_failure_put(s, id, 12, "timeout", "3000 s", err, sizeof err), 0);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    s_seen c = {0};
    assert_int_equal(store_results_scan(s, id, 12, 4, s_collect, &c, err, sizeof err), 4);
    uint64_t want[] = {12, 13, 14, 20};
    assert_memory_equal(c.rows, want, sizeof want);
    assert_string_equal(c.status[0], "timeout");
    assert_string_equal(c.status[1], "");
    assert_true(c.out[0][0] == 2.25 && c.out[3][0] == 5.25);
    uint64_t done = 0, failed = 0;
    store_results_count(s, id, &done, &failed, err, sizeof err);
    assert_int_equal(done, 10);
    assert_int_equal(failed, 1);
    store_close(&s);
}

static int s_count_studies(void *ud, store_study *st)
{
    (*(int *)ud)++;
    free(st->spec);
    free(st->driver);
    return 0;
}

static void studies_and_analyses_should_round_trip(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    store_t *s = store_open(s_path, err, sizeof err);
    uint64_t a = s_add(s, "e", 1), b = s_add(s, "f", 1);
    assert_true(b > a);
    store_study st;
    memset(&st, 0, sizeof st);
    st.id = a;
    st.state = 2;
    st.rows_total = 1;
    st.rows_done = 1;
    strcpy(st.message, "ok");
    st.driver = "{\"stage\":2}";
    assert_int_equal(store_study_update(s, &st, err, sizeof err), 0);
    assert_int_equal(store_analysis_put(s, a, "{\"kind\":\"report\"}", err, sizeof err), 0);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    store_close(&s);
    s = store_open(s_path, err, sizeof err);
    int n = 0;
    assert_int_equal(store_studies_load(s, s_count_studies, &n, err, sizeof err), 0);
    assert_int_equal(n, 2);
    int rc = 0;
    char *t = store_analysis_get(s, a, &rc, err, sizeof err);
    assert_string_equal(t, "{\"kind\":\"report\"}");
    free(t);
    assert_null(store_analysis_get(s, b, &rc, err, sizeof err));
    assert_int_equal(rc, TS_ENOTFOUND);
    store_close(&s);
}

/* A large chunk's bytes go to the study's file: it reads back bit for bit,
 * a repeat is ignored, and a write that fails (the seam's "rows_write")
 * rolls the open batch back with a message naming the file: none of its
 * chunks is kept, and the next batch's bytes take their place. */
static void a_failed_rows_write_should_roll_the_batch_back(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    uint64_t id = s_add(s, "big", 40000);
    size_t n = 10000, nout = 4; /* 320 000 bytes */
    double *o = malloc(n * nout * sizeof *o);
    assert_non_null(o);
    for (size_t i = 0; i < n * nout; i++)
        o[i] = (double)i * 1.25 - 3e5 + (i % 7 ? 0.0 : 1e-300);
    o[5] = NAN;
    assert_int_equal(store_results_put(s, id, 0, n, o, nout, err, sizeof err), 1);
    assert_int_equal(store_results_put(s, id, 0, n, o, nout, err, sizeof err), 0);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    /* a batch with one chunk in, the next one's write fails */
    assert_int_equal(store_results_put(s, id, 3 * n, n, o, nout, err, sizeof err), 1);
    s_fault_plan p = {"rows_write", SQLITE_FULL};
    store_set_fault(s, s_fault, &p);
    assert_int_equal(store_results_put(s, id, n, n, o, nout, err, sizeof err), TS_EIO);
    assert_non_null(strstr(err, ".rows/"));
    assert_non_null(strstr(err, "No space left on device"));
    assert_non_null(strstr(err, "rolled back"));
    assert_non_null(strstr(err, "free space there, then submit the study again"));
    assert_int_equal(store_pending(s), 0);
    store_set_fault(s, NULL, NULL);
    assert_int_equal(store_results_put(s, id, 2 * n, n, o, nout, err, sizeof err), 1);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    store_close(&s);
    s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    uint64_t done = 0, failed = 9;
    assert_int_equal(store_results_count(s, id, &done, &failed, err, sizeof err), 0);
    assert_int_equal(done, 2 * n);
    for (uint64_t at = 0; at <= 2 * n; at += 2 * n) {
        uint64_t first = 9, got = 0;
        size_t gn = 0;
        double *back = NULL;
        assert_int_equal(store_chunk_at(s, id, at + 5, &first, &got, &gn, &back, err,
                                        sizeof err), 0);
        assert_int_equal(first, at);
        assert_int_equal(got, n);
        assert_int_equal(gn, nout);
        assert_memory_equal(back, o, n * nout * sizeof *o);
        free(back);
    }
    /* the failed chunk's rows are not there: the chunk before them is found */
    uint64_t first = 9, got = 0;
    size_t gn = 0;
    double *back = NULL;
    assert_int_equal(store_chunk_at(s, id, n + 5, &first, &got, &gn, &back, err, sizeof err),
                     0);
    assert_int_equal(first, 0);
    free(back);
    assert_int_equal(store_check(s, err, sizeof err), 0);
    free(o);
    store_close(&s);
}

static void a_foreign_file_should_be_refused(void **state)
{
    (void)state;
    FILE *f = fopen(s_path, "w");
    fputs("this is not a database, just text long enough to be looked at............", f);
    fclose(f);
    char err[TS_ERRLEN] = "";
    assert_null(store_open(s_path, err, sizeof err));
    assert_non_null(strstr(err, "not a database"));
    assert_non_null(strstr(err, "give --db another path"));
}

/* a store cut short (a copy that stopped half-way) is refused naming the
 * file, the damage and the fix, and left as it was */
static void a_truncated_store_should_be_refused_with_the_fix(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    s_add(s, "a", 10);
    store_close(&s);
    assert_int_equal(truncate(s_path, 4096), 0);
    assert_null(store_open(s_path, err, sizeof err));
    assert_non_null(strstr(err, s_path));
    assert_non_null(strstr(err, "malformed"));
    assert_non_null(strstr(err, "move the file and its -wal and -shm files aside, and restore the store from a backup"));
    FILE *f = fopen(s_path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    assert_int_equal(ftell(f), 4096);
    fclose(f);
}

/* the bytes of the file at p (malloc'd, *len long) */
static char *s_slurp(const char *p, long *len)
{
    FILE *f = fopen(p, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    *len = ftell(f);
    rewind(f);
    char *b = malloc((size_t)*len + 1);
    assert_non_null(b);
    assert_int_equal(fread(b, 1, (size_t)*len, f), (size_t)*len);
    fclose(f);
    return b;
}

/* sql run on the database at s_path with SQLite alone */
static void s_sql(const char *sql)
{
    sqlite3 *db = NULL;
    assert_int_equal(sqlite3_open(s_path, &db), SQLITE_OK);
    assert_int_equal(sqlite3_exec(db, sql, NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(db);
}

/* an SQLite database of another program is refused naming it, and left
 * byte for byte as it was: no tables added, its journal mode kept (it
 * used to be taken for a new store and written into) */
static void another_programs_database_should_be_refused_untouched(void **state)
{
    (void)state;
    s_sql("CREATE TABLE moz_places(id INTEGER PRIMARY KEY, url TEXT);"
          "CREATE TABLE meta(key TEXT, value TEXT);"
          "INSERT INTO moz_places VALUES(1, 'http://example.org/');");
    long n0 = 0, n1 = 0;
    char *before = s_slurp(s_path, &n0), err[TS_ERRLEN] = "";
    assert_null(store_open(s_path, err, sizeof err));
    assert_non_null(strstr(err, s_path));
    assert_non_null(strstr(err, "another program"));
    assert_non_null(strstr(err, "moz_places"));
    char *after = s_slurp(s_path, &n1);
    assert_int_equal(n0, n1);
    assert_memory_equal(before, after, (size_t)n0);
    char wal[300];
    snprintf(wal, sizeof wal, "%s-wal", s_path);
    assert_int_not_equal(access(wal, F_OK), 0);
    free(before);
    free(after);
}

/* a store of a newer schema is refused before anything is written: a
 * table it no longer has is not made again */
static void a_newer_schema_should_be_refused_untouched(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    s_add(s, "a", 10);
    store_close(&s);
    s_sql("UPDATE meta SET value='4' WHERE key='schema'; DROP TABLE failures;");
    long n0 = 0, n1 = 0;
    char *before = s_slurp(s_path, &n0);
    assert_null(store_open(s_path, err, sizeof err));
    assert_non_null(strstr(err, "has store schema 4"));
    char *after = s_slurp(s_path, &n1);
    assert_int_equal(n0, n1);
    assert_memory_equal(before, after, (size_t)n0);
    free(before);
    free(after);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(a_row_should_be_stored_once, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(committed_rows_should_survive_a_reopen, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(an_uncommitted_batch_should_leave_nothing, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(injected_io_errors_should_be_reported, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(studies_and_analyses_should_round_trip, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(chunks_should_read_back_row_by_row, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(a_failed_rows_write_should_roll_the_batch_back, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(a_foreign_file_should_be_refused, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(another_programs_database_should_be_refused_untouched,
                                        s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(a_newer_schema_should_be_refused_untouched, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(a_truncated_store_should_be_refused_with_the_fix,
                                        s_setup, s_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
