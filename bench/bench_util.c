/* bench_util.c - shared helpers of the benchmark programs; see bench_util.h. */
#include "bench/bench_util.h"

#include <stdlib.h>
#include <time.h>

double bench_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

double bench_cpu(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

double bench_uniform(unsigned long long *x)
{
    *x = *x * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(*x >> 11) * 0x1p-53;
}

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

double bench_median(double *x, int n, double *lo, double *hi)
{
    qsort(x, (size_t)n, sizeof *x, s_cmp);
    if (lo)
        *lo = x[0];
    if (hi)
        *hi = x[n - 1];
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

int bench_reps(int dflt, int max)
{
    const char *v = getenv("BENCH_REPS");
    int n = v ? atoi(v) : dflt;
    return n >= 1 && n <= max ? n : dflt;
}
