/* heap.c - keep large message buffers in the process heap (heap.h). */
#include "num/heap.h"

#include "base/err.h"

#include <stdlib.h> /* defines __GLIBC__ on glibc */

#if defined(__GLIBC__)
#include <malloc.h>
#endif

int heap_keep_large(void)
{
#if defined(__GLIBC__)
    int ok = mallopt(M_MMAP_THRESHOLD, 32 << 20);
    ok &= mallopt(M_TRIM_THRESHOLD, 64 << 20);
    return ok ? TS_OK : TS_EINVAL;
#else
    return TS_OK;
#endif
}
