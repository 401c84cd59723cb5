/* test_store_rows.c - the result files of the store (PATH.rows/ID): what a
 * power cut can leave behind is found when the store is opened (a file
 * whose tail is missing, a file that is gone: those chunks are dropped,
 * their failures with them, the study recounted and set running again, so
 * its rows are flown again; a chunk past the file's synced mark whose bytes
 * do not match their check, likewise), a reader on another thread reads
 * the files on its own descriptors, and the files take the store's mode. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <pthread.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/err.h"
#include "server/store.h"
#include "tests/unit/scratch_store.h"
#include "server/store_int.h"

static int s_setup(void **state)
{
    s_scratch_path("store-rows");
    return s_teardown(state);
}

static void s_rows_path(char *p, size_t len, uint64_t id)
{
    snprintf(p, len, "%s.rows/%llu", s_path, (unsigned long long)id);
}

typedef struct {
    uint64_t id;
    int state;
} s_study_state;

static int s_get_state(void *ud, store_study *st)
{
    s_study_state *w = ud;
    if (st->id == w->id)
        w->state = st->state;
    free(st->spec);
    free(st->driver);
    return 0;
}

/* a done study of 400 rows in 4 chunks of 100 x 2 outputs (1600 B each),
 * row 350 failed */
static uint64_t s_make(void)
{
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    store_study st;
    memset(&st, 0, sizeof st);
    strcpy(st.name, "rows");
    strcpy(st.kind, "mc");
    strcpy(st.model, "sumsq6");
    st.rows_total = 400;
    st.child_index = -1;
    st.spec = "{}";
    assert_int_equal(store_study_add(s, &st, err, sizeof err), 0);
    double o[200];
    for (uint64_t first = 0; first < 400; first += 100) {
        for (int i = 0; i < 200; i++)
            o[i] = (double)first + i * 0.25;
        assert_int_equal(store_results_put(s, st.id, first, 100, o, 2, err, sizeof err), 1);
    }
    assert_int_equal(store_failure_put(s, st.id, 350, "failed", "x", err, sizeof err), 0);
    st.state = 2; /* done */
    st.rows_done = 400;
    st.rows_failed = 1;
    assert_int_equal(store_study_update(s, &st, err, sizeof err), 0);
    assert_int_equal(store_analysis_put(s, st.id, "{}", err, sizeof err), 0);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    store_close(&s);
    return st.id;
}

static void s_expect(uint64_t id, uint64_t rows, uint64_t failed, int state, uint64_t dropped)
{
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    store_stats st;
    store_get_stats(s, &st);
    assert_int_equal(st.rows_dropped, dropped);
    uint64_t done = 0, nf = 0;
    assert_int_equal(store_results_count(s, id, &done, &nf, err, sizeof err), 0);
    assert_int_equal(done, rows);
    assert_int_equal(nf, failed);
    assert_int_equal(store_scan_results(s, id, 0, NULL, NULL, err, sizeof err), (long long)rows);
    s_study_state w = {id, -1};
    assert_int_equal(store_studies_load(s, s_get_state, &w, err, sizeof err), 0);
    assert_int_equal(w.state, state);
    int rc = 0;
    char *a = store_analysis_get(s, id, &rc, err, sizeof err);
    if (state == 2)
        assert_non_null(a);
    else
        assert_int_equal(rc, TS_ENOTFOUND);
    free(a);
    store_close(&s);
}

/* a power cut took the file's last chunk and a half: the chunks whose
 * bytes are not all there are dropped (and the failure among them); the
 * study is running again with 200 rows */
static void a_short_file_should_drop_its_missing_chunks(void **state)
{
    (void)state;
    uint64_t id = s_make();
    char p[320];
    s_rows_path(p, sizeof p, id);
    assert_int_equal(truncate(p, 2 * 1600 + 800), 0);
    s_expect(id, 200, 0, 1, 2);
    struct stat sb;
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_size, 2 * 1600); /* the half chunk is cut off */
    /* a sound store: nothing dropped, the counts stay */
    s_expect(id, 200, 0, 1, 0);
}

/* the whole file is gone: every chunk in it is dropped */
static void a_missing_file_should_drop_its_chunks(void **state)
{
    (void)state;
    uint64_t id = s_make();
    char p[320];
    s_rows_path(p, sizeof p, id);
    assert_int_equal(unlink(p), 0);
    s_expect(id, 0, 0, 1, 4);
}

/* bytes in a file with no chunk naming them (a batch never committed)
 * are cut off; the indexed ones stay */
static void unindexed_bytes_should_be_cut_off(void **state)
{
    (void)state;
    uint64_t id = s_make();
    char p[320];
    s_rows_path(p, sizeof p, id);
    FILE *f = fopen(p, "ab");
    assert_non_null(f);
    fputs("a batch that never committed", f);
    fclose(f);
    s_expect(id, 400, 1, 2, 0);
    struct stat sb;
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_size, 4 * 1600);
}

typedef struct {
    store_t *r;
    uint64_t id;
    long long rows;
    double first;
} s_reader_job;

static int s_first_value(void *ud, uint64_t first, size_t n, const double *out, size_t nout,
                         const store_fail *fails, size_t nfails)
{
    (void)n, (void)nout, (void)fails, (void)nfails;
    s_reader_job *j = ud;
    if (first == 0)
        j->first = out[0];
    return 0;
}

static void *s_reader(void *arg)
{
    s_reader_job *j = arg;
    char err[TS_ERRLEN];
    for (int k = 0; k < 20; k++)
        j->rows = store_scan_results(j->r, j->id, 0, s_first_value, j, err, sizeof err);
    return NULL;
}

/* a reader connection on another thread reads the files with descriptors
 * of its own while the writer appends */
static void a_reader_thread_should_read_the_files(void **state)
{
    (void)state;
    uint64_t id = s_make();
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    store_t *r = store_open_reader(s_path, err, sizeof err);
    assert_non_null(r);
    s_reader_job j = {r, id, -1, -1};
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, s_reader, &j), 0);
    double o[200] = {0};
    for (int k = 0; k < 20; k++) {
        assert_int_equal(store_results_put(s, id + 1000, (uint64_t)k * 100, 100, o, 2, err,
                                           sizeof err), 1);
        assert_int_equal(store_commit(s, err, sizeof err), 0);
    }
    pthread_join(th, NULL);
    assert_int_equal(j.rows, 400);
    assert_true(j.first == 0.0);
    store_close(&r);
    store_close(&s);
}

/* the files and their directory take the store's mode */
static void the_files_should_take_the_stores_mode(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    assert_int_equal(store_prepare(s_path, NULL, err, sizeof err), 0);
    uint64_t id = s_make();
    char p[320];
    struct stat sb;
    s_rows_path(p, sizeof p, id);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0600);
    snprintf(p, sizeof p, "%s.rows", s_path);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0700);
    /* with a group (store_group): the store, the directory and the files
     * there are set to it; a file made later takes it too */
    char gid[32];
    snprintf(gid, sizeof gid, "%u", (unsigned)getgid());
    assert_int_equal(store_prepare(s_path, gid, err, sizeof err), 0);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0750);
    s_rows_path(p, sizeof p, id);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0640);
    uint64_t id2 = s_make();
    s_rows_path(p, sizeof p, id2);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0640);
    assert_int_equal(sb.st_gid, getgid());
}

/* A store path that is a FIFO, a directory or a device was opened and
 * given the store's mode (--db /dev/null set the device to 0600 as root)
 * and a lock file made beside it: it is refused first, naming what it
 * is, its mode and its directory left alone; so is a -wal, -shm or .lock
 * beside the store that is not a file. */
static void a_store_that_is_not_a_file_should_be_refused_untouched(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "", p[320], lock[330];
    struct stat sb;
    snprintf(p, sizeof p, "%s.fifo", s_path);
    snprintf(lock, sizeof lock, "%s.lock", p);
    assert_int_equal(mkfifo(p, 0600), 0);
    assert_int_equal(chmod(p, 0644), 0);
    assert_int_equal(store_prepare(p, NULL, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "is a FIFO: --db takes the store's file"));
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0644);
    assert_int_not_equal(access(lock, F_OK), 0);
    unlink(p);
    snprintf(p, sizeof p, "%s.dir", s_path);
    assert_int_equal(mkdir(p, 0755), 0);
    assert_int_equal(store_prepare(p, NULL, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "is a directory: --db takes the store's file"));
    assert_non_null(strstr(err, "e.g. --db "));
    assert_non_null(strstr(err, ".dir/tsimoa.db"));
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0755);
    rmdir(p);
    snprintf(p, sizeof p, "%s-wal", s_path);
    assert_int_equal(mkfifo(p, 0644), 0);
    assert_int_equal(store_prepare(s_path, NULL, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "-wal, beside the store, is a FIFO"));
    unlink(p);
}

/* The chunk check: the same bytes give the same sum; any one flipped bit,
 * a zeroed tail, two words swapped or a shorter length change it. */
static void the_check_should_see_every_changed_word(void **state)
{
    (void)state;
    enum { N = 37 }; /* 9 whole 32-byte groups and one word more */
    double x[N], y[N];
    for (int i = 0; i < N; i++)
        x[i] = 1.0 + i / 7.0;
    int64_t h = store_rows_sum(x, sizeof x);
    memcpy(y, x, sizeof x);
    assert_true(store_rows_sum(y, sizeof y) == h);
    for (int i = 0; i < N; i++)
        for (int bit = 0; bit < 64; bit += 7) {
            uint64_t w;
            memcpy(&w, &x[i], 8);
            w ^= 1ULL << bit;
            memcpy(&y[i], &w, 8);
            assert_true(store_rows_sum(y, sizeof y) != h);
            y[i] = x[i];
        }
    memset(y + N - 8, 0, 8 * sizeof *y);
    assert_true(store_rows_sum(y, sizeof y) != h);
    memcpy(y, x, sizeof x);
    y[3] = x[4];
    y[4] = x[3];
    assert_true(store_rows_sum(y, sizeof y) != h);
    assert_true(store_rows_sum(x, sizeof x - 8) != h);
}

/* ---- the synced mark (PATH.rows/ID.synced) --------------------------- */

static void s_mark_path(char *p, size_t len, uint64_t id)
{
    snprintf(p, len, "%s.rows/%llu.synced", s_path, (unsigned long long)id);
}

/* the mark's value, -1 if there is none */
static long long s_mark_get(uint64_t id)
{
    char p[340];
    s_mark_path(p, sizeof p, id);
    FILE *f = fopen(p, "r");
    long long v = -1;
    if (f) {
        if (fscanf(f, "%lld", &v) != 1)
            v = -2;
        fclose(f);
    }
    return v;
}

static void s_mark_set(uint64_t id, const char *text)
{
    char p[340];
    s_mark_path(p, sizeof p, id);
    FILE *f = fopen(p, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* chunk k (of 1600 bytes) of study id's file overwritten with zeros: a
 * power cut that kept the file's length but not the bytes */
static void s_zero_chunk(uint64_t id, int k)
{
    char p[320], z[1600] = {0};
    s_rows_path(p, sizeof p, id);
    FILE *f = fopen(p, "r+b");
    assert_non_null(f);
    assert_int_equal(fseek(f, k * 1600L, SEEK_SET), 0);
    assert_int_equal(fwrite(z, 1, sizeof z, f), sizeof z);
    fclose(f);
}

/* a clean close marks every file synced to its end; at open a mark's
 * leftover temporary file and a mark without its file are removed */
static void a_closed_store_should_mark_its_files_synced(void **state)
{
    (void)state;
    uint64_t id = s_make();
    assert_int_equal(s_mark_get(id), 4 * 1600);
    char p[340];
    snprintf(p, sizeof p, "%s.rows/%llu.synced.tmp", s_path, (unsigned long long)id);
    s_mark_set(id + 7, "1600\n");
    FILE *f = fopen(p, "w");
    assert_non_null(f);
    fclose(f);
    s_expect(id, 400, 1, 2, 0);
    assert_int_equal(access(p, F_OK), -1);
    assert_int_equal(s_mark_get(id + 7), -1);
    assert_int_equal(s_mark_get(id), 4 * 1600);
}

/* the checkpointer marks a file once it has synced it, the store open */
static void the_checkpointer_should_mark_what_it_synced(void **state)
{
    (void)state;
    uint64_t id = s_make();
    char p[340];
    s_mark_path(p, sizeof p, id);
    assert_int_equal(unlink(p), 0);
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    assert_int_equal(s_mark_get(id), 4 * 1600); /* checked whole at open, then marked */
    double o[200] = {0};
    assert_int_equal(store_results_put(s, id + 1, 0, 100, o, 2, err, sizeof err), 1);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    /* the checkpoint comes STORE_CKPT_SECONDS after the commit: wait for
     * its mark (the event), for at most 60 s */
    for (int i = 0; i < 600 && s_mark_get(id + 1) != 1600; i++)
        usleep(100000);
    assert_int_equal(s_mark_get(id + 1), 1600);
    store_close(&s);
}

/* the last chunk zeroed past the mark (after the checkpoint that wrote
 * the mark): found at open, dropped with its failure, its bytes cut off,
 * the study running again; the mark follows the kept chunks */
static void a_zeroed_chunk_past_the_mark_should_be_dropped(void **state)
{
    (void)state;
    uint64_t id = s_make();
    s_zero_chunk(id, 3);
    s_mark_set(id, "4800\n");
    s_expect(id, 300, 0, 1, 1);
    char p[320];
    struct stat sb;
    s_rows_path(p, sizeof p, id);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_size, 3 * 1600);
    assert_int_equal(s_mark_get(id), 3 * 1600);
    s_expect(id, 300, 0, 1, 0);
}

/* without a mark (a store from before the marks) every chunk is checked:
 * a zeroed one in the middle is dropped, the others kept */
static void without_a_mark_every_chunk_should_be_checked(void **state)
{
    (void)state;
    uint64_t id = s_make();
    char p[340];
    s_mark_path(p, sizeof p, id);
    assert_int_equal(unlink(p), 0);
    s_zero_chunk(id, 1);
    s_expect(id, 300, 1, 1, 1);
    assert_int_equal(s_mark_get(id), 4 * 1600);
    /* a mark that is not a number counts as none */
    s_zero_chunk(id, 2);
    s_mark_set(id, "x4800\n");
    s_expect(id, 200, 1, 1, 1);
    assert_int_equal(s_mark_get(id), 4 * 1600);
}

/* below the mark the bytes reached the disk: damage there is not a power
 * cut's, it is not dropped at open but refused when read, naming rows */
static void damage_below_the_mark_should_be_an_error_when_read(void **state)
{
    (void)state;
    uint64_t id = s_make();
    s_zero_chunk(id, 1);
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    store_stats st;
    store_get_stats(s, &st);
    assert_int_equal(st.rows_dropped, 0);
    assert_true(store_scan_results(s, id, 0, NULL, NULL, err, sizeof err) < 0);
    assert_non_null(strstr(err, "rows 100..199"));
    assert_non_null(strstr(err, "do not match their check"));
    store_close(&s);
}

/* a mark past the index (the log lost its last chunks' lines) is lowered
 * to the index's end; nothing is dropped */
static void a_mark_past_the_index_should_be_lowered(void **state)
{
    (void)state;
    uint64_t id = s_make();
    s_mark_set(id, "99999\n");
    s_expect(id, 400, 1, 2, 0);
    assert_int_equal(s_mark_get(id), 4 * 1600);
}

/* chunks cut off below the file's synced mark had reached the disk: they
 * are dropped (their bytes are gone) but counted apart, so the broker
 * does not blame a power cut; past the mark they are a power cut's */
static void chunks_cut_below_the_mark_should_be_counted_apart(void **state)
{
    (void)state;
    uint64_t id = s_make();
    char p[320], err[TS_ERRLEN] = "";
    s_rows_path(p, sizeof p, id);
    assert_int_equal(s_mark_get(id), 4 * 1600);
    assert_int_equal(truncate(p, 2 * 1600 + 800), 0);
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    store_stats st;
    store_get_stats(s, &st);
    assert_int_equal(st.rows_dropped, 2);
    assert_int_equal(st.rows_dropped_synced, 2);
    store_close(&s);
    /* another study's file cut past its mark (set back, as a power cut
     * leaves it): a power cut's, nothing counted apart */
    uint64_t id2 = s_make();
    s_rows_path(p, sizeof p, id2);
    s_mark_set(id2, "3200\n");
    assert_int_equal(truncate(p, 2 * 1600 + 800), 0);
    assert_non_null(s = store_open(s_path, err, sizeof err));
    store_get_stats(s, &st);
    assert_int_equal(st.rows_dropped, 2);
    assert_int_equal(st.rows_dropped_synced, 0);
    store_close(&s);
}

/* a damaged index line whose span reaches into the next chunk (its n
 * changed) is no overlap of two brokers: the sound chunk it reaches into
 * keeps every row (the repair used to trim it in favour of the damaged
 * one), and the damaged one is refused when read, naming it */
static void a_damaged_span_should_not_take_rows_from_a_sound_chunk(void **state)
{
    (void)state;
    uint64_t id = s_make();
    sqlite3 *db = NULL;
    assert_int_equal(sqlite3_open(s_path, &db), SQLITE_OK);
    assert_int_equal(sqlite3_exec(db, "UPDATE results SET n = 150 WHERE first = 100", NULL,
                                  NULL, NULL), SQLITE_OK);
    sqlite3_close(db);
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    uint64_t dropped = 99;
    assert_int_equal(store_repair_overlaps(s, &dropped, err, sizeof err), 0);
    assert_int_equal(dropped, 0);
    assert_true(store_scan_results(s, id, 0, NULL, NULL, err, sizeof err) < 0);
    assert_non_null(strstr(err, "the chunk at row 100 of study"));
    assert_non_null(strstr(err, "is damaged"));
    assert_non_null(strstr(err, "restore the store from a backup, or delete the study"));
    store_close(&s);
    assert_int_equal(sqlite3_open(s_path, &db), SQLITE_OK);
    sqlite3_stmt *q = NULL;
    assert_int_equal(sqlite3_prepare_v2(db, "SELECT group_concat(first || ':' || n, ' ') FROM "
                                        "(SELECT first, n FROM results ORDER BY first)", -1, &q,
                                        NULL), SQLITE_OK);
    assert_int_equal(sqlite3_step(q), SQLITE_ROW);
    assert_string_equal((const char *)sqlite3_column_text(q, 0), "0:100 100:150 200:100 300:100");
    sqlite3_finalize(q);
    sqlite3_close(db);
}

/* a store copied without its result files' directory (or the directory
 * lost) is no power cut: refused naming the directory and the fix, its
 * index kept; the directory back, every row is there. An empty directory,
 * made on purpose, gives the rows up: they are dropped and flown again. */
static void a_missing_rows_directory_should_be_refused_keeping_the_index(void **state)
{
    (void)state;
    uint64_t id = s_make();
    char dir[300], away[310], err[TS_ERRLEN] = "";
    snprintf(dir, sizeof dir, "%s.rows", s_path);
    snprintf(away, sizeof away, "%s.away", dir);
    assert_int_equal(rename(dir, away), 0);
    assert_null(store_open(s_path, err, sizeof err));
    assert_non_null(strstr(err, dir));
    assert_non_null(strstr(err, "is missing"));
    assert_non_null(strstr(err, "restore it"));
    assert_int_equal(rename(away, dir), 0);
    s_expect(id, 400, 1, 2, 0);
    /* a file where the directory should be: refused too */
    assert_int_equal(rename(dir, away), 0);
    FILE *f = fopen(dir, "w");
    assert_non_null(f);
    fclose(f);
    assert_null(store_open(s_path, err, sizeof err));
    assert_non_null(strstr(err, "cannot read the directory"));
    assert_int_equal(unlink(dir), 0);
    assert_int_equal(rename(away, dir), 0);
    s_expect(id, 400, 1, 2, 0);
    /* emptied on purpose: the rows are given up */
    char cmd[700];
    snprintf(cmd, sizeof cmd, "rm -rf '%s' && mkdir -m 700 '%s'", dir, dir);
    assert_int_equal(system(cmd), 0);
    s_expect(id, 0, 0, 1, 4);
}

/* result files beside a store that never held a study (its database
 * file emptied, or lost with its log): refused, the files untouched (they
 * were cut to nothing and removed as no study's) */
static void result_files_beside_an_empty_store_should_be_left_alone(void **state)
{
    (void)state;
    uint64_t id = s_make();
    char p[320], err[TS_ERRLEN] = "";
    s_rows_path(p, sizeof p, id);
    assert_int_equal(truncate(s_path, 0), 0);
    char wal[300];
    snprintf(wal, sizeof wal, "%s-wal", s_path);
    unlink(wal);
    for (int i = 0; i < 2; i++) {
        assert_null(store_open(s_path, err, sizeof err));
        assert_non_null(strstr(err, "never held a study"));
        assert_non_null(strstr(err, p));
        struct stat sb;
        assert_int_equal(stat(p, &sb), 0);
        assert_int_equal(sb.st_size, 4 * 1600);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_check_should_see_every_changed_word),
        cmocka_unit_test_setup_teardown(a_short_file_should_drop_its_missing_chunks, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(a_missing_file_should_drop_its_chunks, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(unindexed_bytes_should_be_cut_off, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(a_reader_thread_should_read_the_files, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(a_store_that_is_not_a_file_should_be_refused_untouched,
                                        s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(the_files_should_take_the_stores_mode, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(a_closed_store_should_mark_its_files_synced, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(the_checkpointer_should_mark_what_it_synced, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(a_zeroed_chunk_past_the_mark_should_be_dropped, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(without_a_mark_every_chunk_should_be_checked, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(damage_below_the_mark_should_be_an_error_when_read,
                                        s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(a_mark_past_the_index_should_be_lowered, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(chunks_cut_below_the_mark_should_be_counted_apart,
                                        s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(
            a_damaged_span_should_not_take_rows_from_a_sound_chunk, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(
            a_missing_rows_directory_should_be_refused_keeping_the_index, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(result_files_beside_an_empty_store_should_be_left_alone,
                                        s_setup, s_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
