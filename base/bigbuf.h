/* bigbuf.h - large scratch buffers (tens of megabytes, e.g. the columns of
 * a 10^6-row sensitivity analysis) in transparent huge pages where the
 * kernel offers them, kept after they are freed for the next caller.
 *
 * A block from 1 MB (half a huge page) is rounded up to whole 2 MB huge
 * pages, 2 MB-aligned, with madvise(MADV_HUGEPAGE), so that filling it
 * takes one page fault per 2 MB, not per 4 KB (on a virtual machine those
 * faults were a fifth of the analysis' time). A hint only: without huge
 * pages the block is ordinary memory. A smaller block is plain malloc.
 *
 * The pool: bigbuf_free keeps a freed huge-page block, and bigbuf_alloc
 * hands out the smallest kept block that is large enough before it asks
 * for new memory. Memory a process has not touched lately is slow to
 * fault in on a virtual machine whose host backs the guest's pages lazily
 * and takes back the pages the guest frees (free page reporting): there a
 * fresh 20 MB block took ~40 ms to fill, the same block reused 1.3 ms, and
 * every large study's analysis paid again for the 26 MB of its columns
 * and rank scratch. The pool holds at most BIGBUF_POOL_CAP bytes in all
 * (64 MB, at most 32 blocks); past that the blocks freed longest ago are
 * given back, and a block larger than the cap is never kept. So an idle
 * process holds at most 64 MB here; bigbuf_release gives it all back.
 *
 * How bigbuf_free tells the two kinds apart: a table of the huge-page
 * blocks handed out and not yet freed (their address and rounded size;
 * an analysis has two or three at a time, searched linearly). A header in
 * front of the block would cost a whole 2 MB page to keep the alignment.
 * Anything not in the table is a small block and goes to free().
 *
 * A block reused holds what its last user left: callers must write before
 * they read (as with fresh memory, which aligned_alloc never promised to
 * zero). In a build with AddressSanitizer a kept block is poisoned (a use
 * after bigbuf_free is reported as with free) and a reused one is filled
 * with 0xbe bytes, so a caller that reads before writing shows.
 *
 * Thread-safe: one mutex over the table and the pool (the broker's loop
 * and analysis threads both allocate); the memory itself is allocated and
 * released outside it. */
#ifndef TS_BIGBUF_H
#define TS_BIGBUF_H

#include <stddef.h>

/* the most the pool keeps, in bytes */
#define BIGBUF_POOL_CAP ((size_t)64 << 20)

/* bytes of memory, not zeroed (NULL if out of memory or bytes is 0); free
 * with bigbuf_free, never free(). */
void *bigbuf_alloc(size_t bytes);

/* Frees p (from bigbuf_alloc; NULL: nothing): a huge-page block is kept
 * in the pool (see above), a small one freed. */
void bigbuf_free(void *p);

/* bytes the pool holds now (blocks freed and kept, not those in use) */
size_t bigbuf_pooled_bytes(void);

/* Gives every block the pool holds back to the system (blocks in use stay
 * in use, and are kept when freed as before). */
void bigbuf_release(void);

#endif
