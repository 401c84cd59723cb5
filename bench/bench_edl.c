/* bench_edl.c - the refined model's speed (lifesat_edl) beside the paper
 * model's, one core, in process, through each model's run_batch.
 *
 * Workload: NROWS rows of the Sec. 4.3 nominal with mass, density, speed
 * and flight path drawn uniformly (+-5 %, +-30 %, +-2 %, +-2 %); the paper
 * model flies them in paper mode (the batch kernel) and with rk4 (dt 1 s),
 * the refined model with every refinement on (chutes, profile wind of
 * 10 m/s from 270 deg, Earth rotation, US76; rk4 at dt 0.25 s with located
 * events). One warm-up round, then BENCH_REPS (default 5) rounds; medians
 * and ranges. Output lines "figure: value unit (...)" for scripts/bench. */
#include "bench/bench_util.h"
#include "model/edl.h"
#include "model/flight.h"
#include "model/model.h"

#include <stdio.h>
#include <stdlib.h>

#define NROWS 2000

/* Fill rows of model m (stride np) with the dispersed Sec. 4.3 nominal. */
static void s_rows(const model_t *m, size_t np, double *in)
{
    unsigned long long seed = 20261217;
    for (size_t i = 0; i < NROWS; i++) {
        double *r = in + i * np;
        model_defaults(m, r);
        r[FL_LATITUDE] = 44.2;
        r[FL_MASS] = 1560.0 * (1 + 0.05 * (2 * bench_uniform(&seed) - 1));
        r[FL_DENSITY] = 1.2 * (1 + 0.3 * (2 * bench_uniform(&seed) - 1));
        r[FL_VELOCITY] = 9946.5 * (1 + 0.02 * (2 * bench_uniform(&seed) - 1));
        r[FL_FLIGHT_PATH] = -5.88 * (1 + 0.02 * (2 * bench_uniform(&seed) - 1));
    }
}

static void s_report(const char *name, double *secs, int reps)
{
    double med = bench_median(secs, reps, NULL, NULL);
    printf("%s: %.0f flights/s (%.1f us/flight, range %.1f..%.1f us; reference, no target)\n",
           name, NROWS / med, 1e6 * med / NROWS, 1e6 * secs[0] / NROWS,
           1e6 * secs[reps - 1] / NROWS);
}

int main(void)
{
    int reps = bench_reps(5, 1000);
    double *pin = malloc(NROWS * FL_NPARAMS * sizeof *pin);
    double *rin = malloc(NROWS * FL_NPARAMS * sizeof *rin);
    double *ein = malloc(NROWS * EDL_NPARAMS * sizeof *ein);
    double *out = malloc(NROWS * EDL_NOUTPUTS * sizeof *out);
    int *st = malloc(NROWS * sizeof *st);
    double *tp = calloc((size_t)reps, sizeof *tp), *tr = calloc((size_t)reps, sizeof *tr);
    double *te = calloc((size_t)reps, sizeof *te);
    if (!pin || !rin || !ein || !out || !st || !tp || !tr || !te) {
        fprintf(stderr, "bench_edl: out of memory\n");
        return 1;
    }
    s_rows(&flight_model, FL_NPARAMS, pin);
    s_rows(&flight_model, FL_NPARAMS, rin);
    for (size_t i = 0; i < NROWS; i++)
        rin[i * FL_NPARAMS + FL_INTEGRATOR] = FL_RK4;
    s_rows(&edl_model, EDL_NPARAMS, ein);
    for (size_t i = 0; i < NROWS; i++) {
        double *r = ein + i * EDL_NPARAMS;
        r[EDL_WINDS] = EDL_WINDS_PROFILE;
        r[EDL_WIND_SPEED] = 10.0;
        r[EDL_ROTATION] = EDL_ON;
    }
    double steps = 0;
    for (int r = -1; r < reps; r++) {
        double t0 = bench_now(), t1, t2, t3;
        model_run_batch(&flight_model, NROWS, pin, out, st);
        t1 = bench_now();
        model_run_batch(&flight_model, NROWS, rin, out, st);
        t2 = bench_now();
        model_run_batch(&edl_model, NROWS, ein, out, st);
        t3 = bench_now();
        if (r < 0) {
            for (size_t i = 0; i < NROWS; i++)
                steps += out[i * EDL_NOUTPUTS + EDL_OUT_FLIGHT_TIME] / ein[EDL_DT];
            continue;
        }
        tp[r] = t1 - t0;
        tr[r] = t2 - t1;
        te[r] = t3 - t2;
    }
    printf("# bench_edl: %d flights of the Sec. 4.3 nominal (mass, density, speed, flight path "
           "dispersed), one core, %d rounds after a warm-up; refined: about %.0f rk4 steps "
           "of 0.25 s per flight\n", NROWS, reps, steps / NROWS);
    s_report("lifesat paper (batch kernel)", tp, reps);
    s_report("lifesat rk4 dt 1 s", tr, reps);
    s_report("lifesat_edl refined (chutes, wind, rotation, us76)", te, reps);
    free(pin); free(rin); free(ein); free(out); free(st); free(tp); free(tr); free(te);
    return 0;
}
