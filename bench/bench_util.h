/* bench_util.h - what the benchmark programs (bench/bench_*.c) share: a
 * monotonic clock and the process's CPU time, a small deterministic
 * generator for their workloads (so a workload never depends on a
 * library's RNG version), the median and range of per-round figures, and
 * the round count from BENCH_REPS. Linked into every bench program by the
 * Makefile; not a program itself. */
#ifndef TS_BENCH_UTIL_H
#define TS_BENCH_UTIL_H

/* Seconds on CLOCK_MONOTONIC. */
double bench_now(void);

/* CPU seconds of this process, all its threads (CLOCK_PROCESS_CPUTIME_ID:
 * robust to a loaded machine). */
double bench_cpu(void);

/* The next uniform draw in [0, 1) of the 64-bit LCG (Knuth's MMIX
 * constants) whose state is *x; the top 53 bits of the state. */
double bench_uniform(unsigned long long *x);

/* The median of x[0 .. n-1] (n >= 1; the mean of the middle two for even
 * n). Sorts x in place; *lo and *hi, when not NULL, get the smallest and
 * the largest value. */
double bench_median(double *x, int n, double *lo, double *hi);

/* BENCH_REPS from the environment when it is 1 .. max, else dflt. */
int bench_reps(int dflt, int max);

#endif
