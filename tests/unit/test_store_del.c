/* test_store_del.c - deleting a study from the store: its lines at once,
 * its result chunks a few at a time, the free pages handed back, orphans
 * (rows whose study line is gone) found again, and the next-chunk look-up
 * that lets a sparse (cancelled) study be read without one query a row. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/err.h"
#include "server/store.h"
#include "tests/unit/scratch_store.h"

static int s_setup(void **state)
{
    s_scratch_path("store-del");
    return s_teardown(state);
}

/* the size of study id's result file, -1 if there is none */
static long long s_file_size(uint64_t id)
{
    char p[320];
    struct stat sb;
    snprintf(p, sizeof p, "%s.rows/%llu", s_path, (unsigned long long)id);
    return stat(p, &sb) == 0 ? (long long)sb.st_size : -1;
}

static uint64_t s_add(store_t *s, uint64_t rows)
{
    store_study st;
    memset(&st, 0, sizeof st);
    snprintf(st.name, sizeof st.name, "del");
    strcpy(st.kind, "mc");
    strcpy(st.model, "sumsq6");
    st.rows_total = rows;
    st.child_index = -1;
    st.spec = "{\"name\":\"x\"}";
    char err[TS_ERRLEN];
    assert_int_equal(store_study_add(s, &st, err, sizeof err), 0);
    return st.id;
}

static long long s_count(store_t *s, uint64_t study)
{
    return store_results_scan(s, study, 0, 0, NULL, NULL, NULL, 0);
}

/* 40 chunks of 500 rows x 8 outputs (about 1.3 MB) */
static void s_fill(store_t *s, uint64_t study)
{
    char err[TS_ERRLEN];
    double *out = malloc(500 * 8 * sizeof *out);
    assert_non_null(out);
    for (int c = 0; c < 40; c++) {
        for (int i = 0; i < 500 * 8; i++)
            out[i] = c * 1000.0 + i + 0.5;
        assert_int_equal(store_results_put(s, study, (uint64_t)c * 500, 500, out, 8, err,
                                           sizeof err), 1);
    }
    free(out);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
}

static int s_study_seen(void *ud, store_study *st)
{
    uint64_t *ids = ud;
    ids[ids[0]++ + 1] = st->id;
    free(st->spec);
    free(st->driver);
    return 0;
}

static void a_deleted_study_leaves_the_store_in_slices(void **state)
{
    char err[TS_ERRLEN];
    (void)state;
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    uint64_t a = s_add(s, 20000), b = s_add(s, 20000);
    s_fill(s, a);
    s_fill(s, b);
    assert_int_equal(store_analysis_put(s, a, "{}", err, sizeof err), 0);
    assert_int_equal(store_commit(s, err, sizeof err), 0);

    assert_int_equal(store_study_delete(s, a, err, sizeof err), 0);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    uint64_t ids[8] = {0};
    assert_int_equal(store_studies_load(s, s_study_seen, ids, err, sizeof err), 0);
    assert_int_equal(ids[0], 1); /* only b's line is left */
    assert_int_equal(ids[1], b);
    int rc = 0;
    assert_null(store_analysis_get(s, a, &rc, NULL, 0));
    assert_int_equal(rc, TS_ENOTFOUND);
    uint64_t orphans[4];
    size_t n = 0;
    assert_int_equal(store_orphans(s, orphans, 4, &n, err, sizeof err), 0);
    assert_int_equal(n, 1);
    assert_int_equal(orphans[0], a);
    long long abytes = s_file_size(a), bbytes = s_file_size(b);
    assert_true(abytes > 0);
    assert_true(bbytes > 0);

    /* the chunks go 16 at a time: 16, 16, 8, then none */
    assert_int_equal(store_reclaim(s, a, 16, err, sizeof err), 16);
    assert_int_equal(store_reclaim(s, a, 16, err, sizeof err), 16);
    assert_int_equal(store_reclaim(s, a, 16, err, sizeof err), 8);
    assert_true(s_file_size(a) == abytes); /* its file goes with its last chunk */
    assert_int_equal(store_reclaim(s, a, 16, err, sizeof err), 0);
    assert_int_equal(s_file_size(a), -1);
    assert_int_equal(s_file_size(b), bbytes);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    assert_int_equal(s_count(s, a), 0);
    assert_int_equal(s_count(s, b), 20000);
    assert_int_equal(store_orphans(s, orphans, 4, &n, err, sizeof err), 0);
    assert_int_equal(n, 0);

    /* the free pages go back a slice at a time until none is left */
    long long left, steps = 0, first = -1;
    while ((left = store_vacuum_step(s, 8, err, sizeof err)) > 0) {
        if (first < 0)
            first = left;
        steps++;
        assert_true(steps < 1000);
    }
    assert_int_equal(left, 0);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    assert_int_equal(store_check(s, err, sizeof err), 0);
    assert_int_equal(s_count(s, b), 20000);
    store_close(&s);
}

/* A result file that neither a study line nor a chunk names (a broker
 * stopped between deleting a study's last chunks and its file) is listed
 * as an orphan and removed by its reclaim. */
static void an_orphan_result_file_should_be_removed(void **state)
{
    (void)state;
    char err[TS_ERRLEN] = "";
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    uint64_t a = s_add(s, 100);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    char p[320];
    snprintf(p, sizeof p, "%s.rows", s_path);
    mkdir(p, 0700);
    snprintf(p, sizeof p, "%s.rows/%llu", s_path, (unsigned long long)(a + 40));
    FILE *f = fopen(p, "w");
    assert_non_null(f);
    fputs("left behind", f);
    fclose(f);
    uint64_t orphans[4];
    size_t n = 0;
    assert_int_equal(store_orphans(s, orphans, 4, &n, err, sizeof err), 0);
    assert_int_equal(n, 1);
    assert_int_equal(orphans[0], a + 40);
    assert_int_equal(store_reclaim(s, a + 40, 16, err, sizeof err), 0);
    assert_int_equal(s_file_size(a + 40), -1);
    assert_int_equal(store_orphans(s, orphans, 4, &n, err, sizeof err), 0);
    assert_int_equal(n, 0);
    store_close(&s);
}

static void the_next_chunk_skips_a_gap(void **state)
{
    char err[TS_ERRLEN];
    double out[4 * 2] = {1, 2, 3, 4, 5, 6, 7, 8};
    (void)state;
    store_t *s = store_open(s_path, err, sizeof err);
    assert_non_null(s);
    uint64_t a = s_add(s, 100000);
    assert_int_equal(store_results_put(s, a, 10, 4, out, 2, err, sizeof err), 1);
    assert_int_equal(store_results_put(s, a, 90000, 4, out, 2, err, sizeof err), 1);
    assert_int_equal(store_commit(s, err, sizeof err), 0);
    uint64_t next = 0;
    assert_int_equal(store_chunk_next(s, a, 0, &next, err, sizeof err), 0);
    assert_int_equal(next, 10);
    assert_int_equal(store_chunk_next(s, a, 14, &next, err, sizeof err), 0);
    assert_int_equal(next, 90000);
    assert_int_equal(store_chunk_next(s, a, 90000, &next, err, sizeof err), 0);
    assert_true(next == UINT64_MAX);
    store_close(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(a_deleted_study_leaves_the_store_in_slices, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(the_next_chunk_skips_a_gap, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(an_orphan_result_file_should_be_removed, s_setup,
                                        s_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
