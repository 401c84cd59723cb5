/* test_bigbuf.c - the large-scratch allocator's pool: a freed huge-page
 * block is handed back for a request it covers (the best fit), a larger
 * request gets a new block, small blocks are plain malloc and never kept,
 * the pool stays within its cap (the blocks freed longest ago go, a block
 * past the cap is not kept), two threads allocating and freeing at once
 * leave it consistent, and bigbuf_free(NULL) does nothing. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <pthread.h>
#include <stdint.h>
#include <string.h>

#include "base/bigbuf.h"

#define MB ((size_t)1 << 20)

static int s_setup(void **state)
{
    (void)state;
    bigbuf_release();
    assert_int_equal(bigbuf_pooled_bytes(), 0);
    return 0;
}

static void s_fill(unsigned char *p, size_t n, unsigned char v)
{
    memset(p, v, n);
    assert_int_equal(p[0], v);
    assert_int_equal(p[n - 1], v);
}

static void reuse_same_or_smaller(void **state)
{
    (void)state;
    unsigned char *p = bigbuf_alloc(3 * MB), *q, *r;
    assert_non_null(p);
    assert_int_equal((uintptr_t)p % (2 * MB), 0);
    s_fill(p, 4 * MB, 1); /* rounded up to whole 2 MB pages */
    bigbuf_free(p);
    assert_int_equal(bigbuf_pooled_bytes(), 4 * MB);
    q = bigbuf_alloc(4 * MB); /* the same size */
    assert_ptr_equal(q, p);
    assert_int_equal(bigbuf_pooled_bytes(), 0);
    s_fill(q, 4 * MB, 2);
    bigbuf_free(q);
    r = bigbuf_alloc(MB); /* smaller, still a huge-page request */
    assert_ptr_equal(r, p);
    s_fill(r, MB, 3);
    bigbuf_free(r);
    assert_int_equal(bigbuf_pooled_bytes(), 4 * MB);
}

static void best_fit(void **state)
{
    (void)state;
    unsigned char *big = bigbuf_alloc(8 * MB), *mid = bigbuf_alloc(4 * MB), *p, *q;
    assert_non_null(big);
    assert_non_null(mid);
    bigbuf_free(big);
    bigbuf_free(mid);
    assert_int_equal(bigbuf_pooled_bytes(), 12 * MB);
    p = bigbuf_alloc(3 * MB); /* fits both: the smaller */
    assert_ptr_equal(p, mid);
    q = bigbuf_alloc(5 * MB); /* fits the larger only */
    assert_ptr_equal(q, big);
    assert_int_equal(bigbuf_pooled_bytes(), 0);
    bigbuf_free(p);
    bigbuf_free(q);
}

static void larger_request_is_new(void **state)
{
    (void)state;
    unsigned char *p = bigbuf_alloc(4 * MB), *q;
    assert_non_null(p);
    bigbuf_free(p);
    q = bigbuf_alloc(6 * MB);
    assert_non_null(q);
    assert_ptr_not_equal(q, p);
    assert_int_equal((uintptr_t)q % (2 * MB), 0);
    assert_int_equal(bigbuf_pooled_bytes(), 4 * MB); /* the 4 MB one still kept */
    s_fill(q, 6 * MB, 4);
    bigbuf_free(q);
    assert_int_equal(bigbuf_pooled_bytes(), 10 * MB);
}

static void small_blocks_are_plain(void **state)
{
    (void)state;
    size_t sizes[] = { 1, 1000, 64 * 1024, MB - 1 };
    for (size_t i = 0; i < sizeof sizes / sizeof *sizes; i++) {
        unsigned char *p = bigbuf_alloc(sizes[i]);
        assert_non_null(p);
        s_fill(p, sizes[i], 5);
        bigbuf_free(p);
        assert_int_equal(bigbuf_pooled_bytes(), 0);
    }
    assert_null(bigbuf_alloc(0));
    /* a small block freed is not handed out for a large request */
    unsigned char *s = bigbuf_alloc(MB - 1), *l;
    bigbuf_free(s);
    l = bigbuf_alloc(MB);
    assert_non_null(l);
    assert_int_equal((uintptr_t)l % (2 * MB), 0);
    bigbuf_free(l);
    assert_int_equal(bigbuf_pooled_bytes(), 2 * MB);
}

static void cap_holds(void **state)
{
    (void)state;
    enum { N = (int)(BIGBUF_POOL_CAP / (2 * MB)) + 8 };
    void *b[N];
    for (int i = 0; i < N; i++)
        assert_non_null(b[i] = bigbuf_alloc(2 * MB));
    for (int i = 0; i < N; i++) {
        bigbuf_free(b[i]);
        assert_true(bigbuf_pooled_bytes() <= BIGBUF_POOL_CAP);
    }
    assert_int_equal(bigbuf_pooled_bytes(), BIGBUF_POOL_CAP);
    /* the first 8 freed went; the pool hands out the others, each once */
    void *got[N - 8];
    for (int i = 0; i < N - 8; i++) {
        int found = 0;
        assert_non_null(got[i] = bigbuf_alloc(2 * MB));
        for (int j = 8; j < N; j++)
            found += b[j] == got[i];
        for (int j = 0; j < i; j++)
            found += got[j] == got[i] ? 10 : 0;
        assert_int_equal(found, 1);
    }
    assert_int_equal(bigbuf_pooled_bytes(), 0);
    for (int i = 0; i < N - 8; i++)
        bigbuf_free(got[i]);
    assert_int_equal(bigbuf_pooled_bytes(), BIGBUF_POOL_CAP);
    bigbuf_release();
    assert_int_equal(bigbuf_pooled_bytes(), 0);
    /* a block past the cap is never kept, and evicts nothing */
    void *k = bigbuf_alloc(4 * MB), *huge = bigbuf_alloc(BIGBUF_POOL_CAP + MB);
    assert_non_null(k);
    assert_non_null(huge);
    bigbuf_free(k);
    bigbuf_free(huge);
    assert_int_equal(bigbuf_pooled_bytes(), 4 * MB);
}

/* Two threads, each holding up to three blocks of 1..7 MB (and a small
 * one) at once, each block filled with its owner's mark and checked
 * before it is freed: a block handed to both would show a mark not its
 * own. */
struct worker {
    unsigned seed;
    unsigned char mark;
    int bad;
};

static void *s_worker(void *arg)
{
    struct worker *w = arg;
    unsigned char *held[3] = { 0 };
    size_t len[3] = { 0 };
    for (int it = 0; it < 300; it++) {
        int s = it % 3;
        if (held[s]) {
            for (size_t i = 0; i < len[s]; i += 4096)
                w->bad += held[s][i] != w->mark;
            w->bad += held[s][len[s] - 1] != w->mark;
            bigbuf_free(held[s]);
        }
        w->seed = w->seed * 1103515245u + 12345u;
        len[s] = (w->seed >> 16) % 7 == 0 ? 500 : (1 + (w->seed >> 16) % 7) * MB - 4096;
        if (!(held[s] = bigbuf_alloc(len[s]))) {
            w->bad++;
            continue;
        }
        memset(held[s], w->mark, len[s]);
    }
    for (int s = 0; s < 3; s++)
        bigbuf_free(held[s]);
    return NULL;
}

static void two_threads(void **state)
{
    (void)state;
    struct worker w[2] = { { 1, 0x11, 0 }, { 2, 0x22, 0 } };
    pthread_t t[2];
    for (int i = 0; i < 2; i++)
        assert_int_equal(pthread_create(&t[i], NULL, s_worker, &w[i]), 0);
    for (int i = 0; i < 2; i++)
        assert_int_equal(pthread_join(t[i], NULL), 0);
    assert_int_equal(w[0].bad, 0);
    assert_int_equal(w[1].bad, 0);
    size_t kept = bigbuf_pooled_bytes();
    assert_true(kept <= BIGBUF_POOL_CAP);
    assert_int_equal(kept % (2 * MB), 0);
    assert_true(kept > 0);
    /* consistent: every kept block is handed out once, then the pool is empty */
    void *got[BIGBUF_POOL_CAP / (2 * MB)];
    size_t n = 0;
    while (bigbuf_pooled_bytes() > 0) {
        assert_true(n < sizeof got / sizeof *got);
        assert_non_null(got[n] = bigbuf_alloc(MB));
        for (size_t i = 0; i < n; i++)
            assert_ptr_not_equal(got[i], got[n]);
        n++;
    }
    for (size_t i = 0; i < n; i++)
        bigbuf_free(got[i]);
    assert_int_equal(bigbuf_pooled_bytes(), kept);
}

static void free_null(void **state)
{
    (void)state;
    void *p = bigbuf_alloc(2 * MB);
    bigbuf_free(p);
    bigbuf_free(NULL);
    assert_int_equal(bigbuf_pooled_bytes(), 2 * MB);
    bigbuf_release();
    bigbuf_free(NULL);
    assert_int_equal(bigbuf_pooled_bytes(), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(reuse_same_or_smaller, s_setup),
        cmocka_unit_test_setup(best_fit, s_setup),
        cmocka_unit_test_setup(larger_request_is_new, s_setup),
        cmocka_unit_test_setup(small_blocks_are_plain, s_setup),
        cmocka_unit_test_setup(cap_holds, s_setup),
        cmocka_unit_test_setup(two_threads, s_setup),
        cmocka_unit_test_setup(free_null, s_setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
