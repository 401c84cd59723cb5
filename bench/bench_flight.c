/* bench_flight.c - the flight kernel's speed on one core, in process.
 *
 * Workload: NROWS paper-mode LifeSat rows (Table 3.6's nominal with the
 * Sec. 4.1 dispersions drawn uniformly: latitude, speed, flight path, mass,
 * density, drag), every one landing after about 300 steps of 1 s. Three
 * ways of flying the same rows, timed in turn in every repetition (so the
 * ratios compare runs made under the same load of this shared machine):
 *   plain loop    the model's arithmetic as the plainest possible C loop:
 *                 one function, libm exp, no model table, no statuses;
 *   scalar kernel flight_model.run() row by row (flight_run_batch_scalar);
 *   batch kernel  flight_run_batch(): lockstep AVX2 lanes.
 * One warm-up round, then REPS rounds; the median and the range [min..max]
 * are printed. The batch results are compared with the scalar ones
 * (memcmp). Output: "figure: value unit (target ..., met|missed)" lines,
 * read by scripts/bench. Environment: BENCH_REPS (default 7). */
#include "bench/bench_util.h"
#include "model/flight.h"
#include "model/model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NROWS 20000

static void s_rows(double *in)
{
    unsigned long long seed = 20261213;
    for (size_t i = 0; i < NROWS; i++) {
        double *r = in + i * FL_NPARAMS;
        model_defaults(&flight_model, r);
        r[FL_LATITUDE] = 43.0 + 1.3 * (2 * bench_uniform(&seed) - 1);
        r[FL_VELOCITY] = 9000.0 * (1 + 0.02 * (2 * bench_uniform(&seed) - 1));
        r[FL_FLIGHT_PATH] = -5.8 * (1 + 0.02 * (2 * bench_uniform(&seed) - 1));
        r[FL_MASS] = 1560.0 * (1 + 0.05 * (2 * bench_uniform(&seed) - 1));
        r[FL_DENSITY] = 1.2 * (1 + 0.3 * (2 * bench_uniform(&seed) - 1));
        r[FL_DRAG] = 0.6679 * (1 + 0.05 * (2 * bench_uniform(&seed) - 1));
    }
}

/* The plain loop: the paper step of flight_kernel.h written out directly,
 * libm exp, landing latitude and longitude at the end. */
static void s_plain(size_t n, const double *in, double *out)
{
    for (size_t i = 0; i < n; i++) {
        const double *r = in + i * FL_NPARAMS;
        double p[3], v[3];
        double R0 = r[FL_EARTH_RADIUS], mu = r[FL_G0] * R0 * R0, hs = r[FL_SCALE_HEIGHT];
        double rho0 = r[FL_DENSITY], k = r[FL_REF_AREA] * r[FL_DRAG] / r[FL_MASS];
        double dt = r[FL_DT], rad, s = 0, pa = 0, pq = 0, t = 0;
        flight_initial_state(r, p, v);
        rad = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        while (rad > R0 && rad < FL_SKIP_RADIUS) {
            double s2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            double rho = rho0 * exp((R0 - rad) / hs);
            double q = 0.5 * rho * s2, g = mu / (rad * rad * rad), a[3], a2;
            s = sqrt(s2);
            for (int c = 0; c < 3; c++)
                a[c] = -g * p[c] - 0.5 * rho * k * s * v[c];
            a2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
            pa = a2 > pa ? a2 : pa;
            pq = q > pq ? q : pq;
            for (int c = 0; c < 3; c++) {
                p[c] += 0.5 * a[c] * dt * dt + v[c] * dt;
                v[c] += a[c] * dt;
            }
            t += dt;
            rad = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        }
        out[i * 4 + 0] = 90.0 - acos(p[2] / rad) * (180.0 / M_PI);
        out[i * 4 + 1] = atan2(p[1], p[0]) * (180.0 / M_PI);
        out[i * 4 + 2] = sqrt(pa);
        out[i * 4 + 3] = pq + t + s;
    }
}

/* "name: F flights/s (U us/flight, range [a..b] us; ...)" from per-round
 * seconds. */
static double s_report_rate(const char *name, double *secs, int reps, const char *target,
                            double want)
{
    double lo, hi, med, rate;
    med = bench_median(secs, reps, &lo, &hi);
    rate = NROWS / med;
    printf("%s: %.0f flights/s (%.2f us/flight, range %.2f..%.2f us", name, rate,
           1e6 * med / NROWS, 1e6 * lo / NROWS, 1e6 * hi / NROWS);
    if (target)
        printf("; target %s, %s)\n", target, rate >= want ? "met" : "missed");
    else
        printf("; reference, no target)\n");
    return rate;
}

static void s_report_ratio(const char *name, double *ratios, int reps, double want)
{
    double lo, hi, med;
    med = bench_median(ratios, reps, &lo, &hi);
    printf("%s: %.2f x (range %.2f..%.2f; target >= %.2f x, %s)\n", name, med, lo, hi, want,
           med >= want ? "met" : "missed");
}

int main(void)
{
    int reps = bench_reps(7, 1000);
    double *in = malloc(NROWS * FL_NPARAMS * sizeof *in);
    double *plain = malloc(NROWS * 4 * sizeof *plain);
    double *a = malloc(NROWS * FL_NOUTPUTS * sizeof *a);
    double *b = malloc(NROWS * FL_NOUTPUTS * sizeof *b);
    int *sa = malloc(NROWS * sizeof *sa), *sb = malloc(NROWS * sizeof *sb);
    double *tp, *ts, *tb, *rs, *rb;
    int identical = 1;
    double steps = 0;

    tp = calloc((size_t)reps, sizeof *tp);
    ts = calloc((size_t)reps, sizeof *ts);
    tb = calloc((size_t)reps, sizeof *tb);
    rs = calloc((size_t)reps, sizeof *rs);
    rb = calloc((size_t)reps, sizeof *rb);
    if (!in || !plain || !a || !b || !sa || !sb || !tp || !ts || !tb || !rs || !rb) {
        fprintf(stderr, "bench_flight: out of memory\n");
        return 1;
    }
    s_rows(in);
    for (int r = -1; r < reps; r++) { /* r = -1: warm-up */
        double t0 = bench_now(), t1, t2, t3;
        s_plain(NROWS, in, plain);
        t1 = bench_now();
        flight_run_batch_scalar(NROWS, in, a, sa);
        t2 = bench_now();
        flight_run_batch(NROWS, in, b, sb);
        t3 = bench_now();
        identical &= memcmp(a, b, NROWS * FL_NOUTPUTS * sizeof *a) == 0 &&
                     memcmp(sa, sb, NROWS * sizeof *sa) == 0;
        if (r < 0)
            continue;
        tp[r] = t1 - t0;
        ts[r] = t2 - t1;
        tb[r] = t3 - t2;
        rs[r] = tp[r] / ts[r];
        rb[r] = tp[r] / tb[r];
    }
    for (size_t i = 0; i < NROWS; i++)
        steps += a[i * FL_NOUTPUTS + FL_OUT_FLIGHT_TIME];
    printf("# bench_flight: %d paper-mode flights (%.0f steps each on average), one core, "
           "%d rounds after a warm-up, median and range; batch kernel: %s\n",
           NROWS, steps / NROWS, reps, flight_batch_kernel());
    s_report_rate("flight plain loop", tp, reps, NULL, 0);
    {
        /* the scalar kernel's target is relative: within 10 % of the loop */
        double lo, hi, med = NROWS / bench_median(ts, reps, &lo, &hi);
        printf("flight scalar kernel: %.0f flights/s (%.2f us/flight, range %.2f..%.2f us)\n",
               med, 1e6 / med, 1e6 * lo / NROWS, 1e6 * hi / NROWS);
    }
    s_report_ratio("flight scalar kernel / plain loop", rs, reps, 0.90);
    s_report_rate("flight batch kernel", tb, reps, ">= 300000 flights/s", 300000);
    s_report_ratio("flight batch kernel / plain loop", rb, reps, 3.5);
    printf("flight batch bit-identical to scalar: %s (target yes, %s)\n",
           identical ? "yes" : "no", identical ? "met" : "missed");
    free(in); free(plain); free(a); free(b); free(sa); free(sb);
    free(tp); free(ts); free(tb); free(rs); free(rb);
    return identical ? 0 : 1;
}
