/* bench_corrsens.c - the sensitivity section's cost (num/corrsens.h), one
 * core, in process: corrsens_compute_cols over 200 000 rows of 13 columns
 * (9 factors, 4 responses, the shape of a LifeSat Monte Carlo study's
 * first 200 000 rows, analysis.sensitivity_rows' default), and the
 * midranks alone of 200 000 and 10^6 values of four kinds of column.
 *
 * Workload (bench_uniform, seeded): factors normal about a nominal with a
 * few per cent sd (mass, density, speed, flight path, ...) or uniform; the
 * responses smooth functions of them plus noise, one of them rounded to
 * 0.1 (ties). Columns are copied fresh before each call (the call
 * overwrites them by their ranks); only the call is timed, in CPU time of the process. One warm-up
 * round, then BENCH_REPS (default 5) rounds; medians and ranges. Output
 * lines "figure: value unit (...)" for scripts/bench. With the argument
 * "cols" only the first figure (to profile the section alone). */
#include "bench/bench_util.h"
#include "num/corrsens.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define NROWS 200000
#define NF 9
#define NY 4
#define NM (NF + NY)

static double s_normal(unsigned long long *s)
{
    double u = bench_uniform(s), v = bench_uniform(s);
    return sqrt(-2.0 * log(1.0 - u)) * cos(6.283185307179586 * v);
}

static void s_columns(double *z, size_t n)
{
    static const double nom[NF] = { 1560, 1.2, 9946.5, -5.88, 0.3, 44.2, 1, 12.0, 0.05 };
    unsigned long long seed = 20261217;
    for (size_t i = 0; i < n; i++) {
        double *f = z, y[NY];
        for (int j = 0; j < NF; j++)
            f[j * n + i] = j % 3 == 2 ? nom[j] * (1 + 0.1 * (2 * bench_uniform(&seed) - 1))
                                      : nom[j] * (1 + 0.03 * s_normal(&seed));
        y[0] = f[0 * n + i] / f[1 * n + i] + 3 * f[3 * n + i] + s_normal(&seed);
        y[1] = f[2 * n + i] * f[2 * n + i] * 1e-6 - f[4 * n + i];
        y[2] = round(10 * (f[5 * n + i] + 2 * f[6 * n + i] + s_normal(&seed))) / 10;
        y[3] = exp(f[7 * n + i] / 12.0) + f[8 * n + i] * s_normal(&seed);
        for (int j = 0; j < NY; j++)
            z[(NF + j) * n + i] = y[j];
    }
}

/* kind 0 normal, 1 uniform, 2 five levels, 3 heavy tailed (lognormal, sd 3) */
static void s_kind(double *x, size_t n, int kind)
{
    unsigned long long seed = 42u + (unsigned)kind;
    for (size_t i = 0; i < n; i++)
        x[i] = kind == 0   ? s_normal(&seed)
               : kind == 1 ? bench_uniform(&seed)
               : kind == 2 ? (double)(int)(5 * bench_uniform(&seed))
                           : exp(3 * s_normal(&seed));
}

static void s_line(const char *name, double *t, int reps, double per, const char *unit)
{
    double lo, hi, med = bench_median(t, reps, &lo, &hi);
    printf("%s: %.4f %s (range %.4f..%.4f; reference, no target)\n", name, med / per, unit,
           lo / per, hi / per);
}

int main(int argc, char **argv)
{
    int reps = bench_reps(5, 1000);
    size_t big = 1000000;
    double *z0 = malloc(NROWS * NM * sizeof *z0), *z = malloc(NROWS * NM * sizeof *z);
    double *x0 = malloc(big * sizeof *x0), *x = malloc(big * sizeof *x);
    double *t = calloc((size_t)reps, sizeof *t);
    double *col[NM];
    char why[NY][256], err[256];
    static const char *const kinds[4] = { "normal", "uniform", "levels5", "lognormal" };
    if (!z0 || !z || !x0 || !x || !t) {
        fprintf(stderr, "bench_corrsens: out of memory\n");
        return 1;
    }
    s_columns(z0, NROWS);
    for (int j = 0; j < NM; j++)
        col[j] = z + (size_t)j * NROWS;
    for (int r = -1; r < reps; r++) {
        corrsens *out[NY];
        memcpy(z, z0, NROWS * NM * sizeof *z);
        double t0 = bench_cpu();
        int rc = corrsens_compute_cols(col, NROWS, NF, NY, out, why[0], sizeof why[0], err, sizeof err);
        double t1 = bench_cpu();
        if (rc) {
            fprintf(stderr, "bench_corrsens: %s\n", err);
            return 1;
        }
        for (int j = 0; j < NY; j++) {
            if (!out[j]) {
                fprintf(stderr, "bench_corrsens: response %d: %s\n", j, why[j]);
                return 1;
            }
            corrsens_destroy(&out[j]);
        }
        if (r >= 0)
            t[r] = t1 - t0;
    }
    s_line("corrsens_cols_200000x13", t, reps, 1e-6 * NROWS, "us/row");
    if (argc > 1 && !strcmp(argv[1], "cols"))
        return 0; /* the section alone (for a profile) */
    for (int k = 0; k < 4; k++)
        for (size_t n = NROWS; n <= big; n += big - NROWS) {
            char name[64];
            s_kind(x0, n, k);
            for (int r = -1; r < reps; r++) {
                memcpy(x, x0, n * sizeof *x);
                double t0 = bench_cpu();
                if (corrsens_ranks(x, 1, n, x)) {
                    fprintf(stderr, "bench_corrsens: out of memory\n");
                    return 1;
                }
                if (r >= 0)
                    t[r] = bench_cpu() - t0;
            }
            snprintf(name, sizeof name, "corrsens_ranks_%s_%zu", kinds[k], n);
            s_line(name, t, reps, 1e-9 * (double)n, "ns/value");
        }
    free(z0);
    free(z);
    free(x0);
    free(x);
    free(t);
    return 0;
}
