/* bigbuf.c - see bigbuf.h. */
#include "base/bigbuf.h"

#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#if defined(__SANITIZE_ADDRESS__)
#define BB_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define BB_ASAN 1
#endif
#endif
#ifdef BB_ASAN
#include <sanitizer/asan_interface.h>
/* a kept block is poisoned; one reused is filled with garbage */
#define BB_POISON(p, n) ASAN_POISON_MEMORY_REGION((p), (n))
#define BB_UNPOISON(p, n) ASAN_UNPOISON_MEMORY_REGION((p), (n))
#define BB_REUSE(p, n) (BB_UNPOISON((p), (n)), memset((p), 0xbe, (n)))
#else
#define BB_POISON(p, n) ((void)(p), (void)(n))
#define BB_UNPOISON(p, n) ((void)(p), (void)(n))
#define BB_REUSE(p, n) ((void)(p), (void)(n))
#endif

#define HUGE_PAGE ((size_t)2 << 20)
/* blocks of 2 MB at least: the pool never holds more than this many */
#define POOL_MAX (BIGBUF_POOL_CAP / HUGE_PAGE)

struct block {
    void *p;
    size_t bytes;       /* rounded to whole huge pages */
    unsigned long long age; /* when it was freed (pool only) */
};

static pthread_mutex_t s_mu = PTHREAD_MUTEX_INITIALIZER;
static struct block *s_used; /* the huge-page blocks handed out */
static size_t s_nused, s_capused;
static struct block s_pool[POOL_MAX + 1]; /* + 1: the one being added */
static size_t s_npool, s_pooled;
static unsigned long long s_clock;

/* s_used[] has room for one more (under s_mu); 0, or -1 out of memory */
static int s_used_room(void)
{
    if (s_nused < s_capused)
        return 0;
    size_t cap = s_capused ? 2 * s_capused : 8;
    struct block *u = realloc(s_used, cap * sizeof *u);
    if (!u)
        return -1;
    s_used = u;
    s_capused = cap;
    return 0;
}

void *bigbuf_alloc(size_t bytes)
{
    void *p = NULL;
    if (bytes == 0)
        return NULL;
    if (bytes < HUGE_PAGE / 2)
        return malloc(bytes);
    if (bytes > SIZE_MAX - HUGE_PAGE)
        return NULL;
    bytes = (bytes + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE;

    pthread_mutex_lock(&s_mu);
    if (s_used_room()) {
        pthread_mutex_unlock(&s_mu);
        return NULL;
    }
    size_t best = s_npool;
    for (size_t i = 0; i < s_npool; i++)
        if (s_pool[i].bytes >= bytes && (best == s_npool || s_pool[i].bytes < s_pool[best].bytes))
            best = i;
    if (best < s_npool) {
        struct block b = s_pool[best];
        s_pool[best] = s_pool[--s_npool];
        s_pooled -= b.bytes;
        s_used[s_nused++] = b;
        pthread_mutex_unlock(&s_mu);
        BB_REUSE(b.p, b.bytes);
        return b.p;
    }
    pthread_mutex_unlock(&s_mu);

    if (!(p = aligned_alloc(HUGE_PAGE, bytes)))
        return NULL;
#ifdef MADV_HUGEPAGE
    (void)madvise(p, bytes, MADV_HUGEPAGE);
#endif
    pthread_mutex_lock(&s_mu);
    if (s_used_room()) {
        pthread_mutex_unlock(&s_mu);
        free(p);
        return NULL;
    }
    s_used[s_nused++] = (struct block){ p, bytes, 0 };
    pthread_mutex_unlock(&s_mu);
    return p;
}

void bigbuf_free(void *p)
{
    struct block gone[POOL_MAX + 1];
    size_t ngone = 0, i;
    if (!p)
        return;
    pthread_mutex_lock(&s_mu);
    for (i = 0; i < s_nused && s_used[i].p != p; i++)
        ;
    if (i == s_nused) { /* not a huge-page block */
        pthread_mutex_unlock(&s_mu);
        free(p);
        return;
    }
    struct block b = s_used[i];
    s_used[i] = s_used[--s_nused];
    if (b.bytes > BIGBUF_POOL_CAP) {
        pthread_mutex_unlock(&s_mu);
        free(p);
        return;
    }
    BB_POISON(b.p, b.bytes);
    b.age = ++s_clock;
    s_pool[s_npool++] = b;
    s_pooled += b.bytes;
    /* over the cap: the blocks freed longest ago go (never b, the newest,
     * itself within the cap) */
    while (s_pooled > BIGBUF_POOL_CAP || s_npool > POOL_MAX) {
        size_t old = 0;
        for (size_t j = 1; j < s_npool; j++)
            if (s_pool[j].age < s_pool[old].age)
                old = j;
        gone[ngone++] = s_pool[old];
        s_pooled -= s_pool[old].bytes;
        s_pool[old] = s_pool[--s_npool];
    }
    pthread_mutex_unlock(&s_mu);
    for (i = 0; i < ngone; i++) {
        BB_UNPOISON(gone[i].p, gone[i].bytes);
        free(gone[i].p);
    }
}

size_t bigbuf_pooled_bytes(void)
{
    pthread_mutex_lock(&s_mu);
    size_t n = s_pooled;
    pthread_mutex_unlock(&s_mu);
    return n;
}

void bigbuf_release(void)
{
    struct block gone[POOL_MAX + 1];
    pthread_mutex_lock(&s_mu);
    size_t n = s_npool;
    memcpy(gone, s_pool, n * sizeof *gone);
    s_npool = 0;
    s_pooled = 0;
    pthread_mutex_unlock(&s_mu);
    for (size_t i = 0; i < n; i++) {
        BB_UNPOISON(gone[i].p, gone[i].bytes);
        free(gone[i].p);
    }
}
