/* heap.h - keep large message buffers in the process heap.
 *
 * The broker and the workers allocate and free buffers of megabytes per
 * job (the JSON of a job or result, its decoded n x nin inputs, n x nout
 * outputs). glibc serves blocks that large with a fresh mmap and returns
 * them with munmap, and trims the top of the heap on free, so every job
 * pays page faults and kernel zeroing for every page it touches: on this
 * VM that made encoding and decoding a 20 000-row job 4-6 x slower than
 * the copy itself (bench/bench_wire: 0.4-1.2 us/row per encode or decode
 * against 0.10-0.14 us/row with the heap kept; BENCHMARKS.md).
 * heap_keep_large() raises the mmap threshold to 32 MiB (glibc's ceiling
 * on 64-bit hosts) and the trim threshold to 64 MiB, so freed buffers are
 * reused. The memory stays bounded by the largest job in flight; it only
 * is not handed back between jobs. Call it once at program start, before
 * fork (the setting is inherited). No effect (and TS_OK) off glibc. */
#ifndef TS_HEAP_H
#define TS_HEAP_H

/* Returns TS_OK, or TS_EINVAL if the C library refused a setting (the
 * program works as before, only slower). */
int heap_keep_large(void);

#endif
