/* bigbuf.c - see bigbuf.h. */
#include "base/bigbuf.h"

#include <stdlib.h>
#include <sys/mman.h>

#define HUGE_PAGE ((size_t)2 << 20)

void *bigbuf_alloc(size_t bytes)
{
    void *p;
    if (bytes == 0)
        return NULL;
    if (bytes < HUGE_PAGE / 2)
        return malloc(bytes);
    bytes = (bytes + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE;
    if (!(p = aligned_alloc(HUGE_PAGE, bytes)))
        return NULL;
#ifdef MADV_HUGEPAGE
    (void)madvise(p, bytes, MADV_HUGEPAGE);
#endif
    return p;
}
