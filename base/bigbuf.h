/* bigbuf.h - large scratch buffers (tens of megabytes, e.g. the columns of
 * a 10^6-row sensitivity analysis) in transparent huge pages where the
 * kernel offers them: a 2 MB-aligned block with madvise(MADV_HUGEPAGE),
 * so that filling it takes one page fault per 2 MB, not per 4 KB (on a
 * virtual machine those faults were a fifth of the analysis' time). A
 * hint only: without huge pages the block is ordinary memory. */
#ifndef TS_BIGBUF_H
#define TS_BIGBUF_H

#include <stddef.h>

/* bytes of memory (NULL if out of memory or bytes is 0); free with free().
 * A block from 1 MB (half a huge page) is rounded up to whole 2 MB huge
 * pages; a smaller one is plain malloc. */
void *bigbuf_alloc(size_t bytes);

#endif
