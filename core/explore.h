/* explore.h - design-space exploration (the report's XPLORE, Sec. 5.2.2):
 * points over control factors with bounds, each evaluated as one outer
 * array (outer.h), giving per point a vector of responses (e.g. mean,
 * sigma and SN of latitude, mean of peak_accel) for contour plots.
 *
 * Points: a full grid (counts[j] equally spaced values from lo to hi per
 * factor, the first factor varying slowest) or a Latin hypercube (points
 * strata per factor, midpoints, paired by seeded permutations). Point i is
 * a pure function of (plan, i), so a broker can hand them out in any
 * order. Pure: no I/O, no globals. */
#ifndef TS_EXPLORE_H
#define TS_EXPLORE_H

#include <stddef.h>
#include <stdint.h>

#define EXPLORE_MAX_FACTORS 8
#define EXPLORE_MAX_POINTS 100000

typedef enum { EXPLORE_GRID = 0, EXPLORE_LHS = 1 } explore_method;

typedef struct {
    const char *name;   /* model input */
    double lo, hi;      /* lo <= hi */
    int count;          /* grid: values on this axis (>= 1; 1 gives lo) */
} explore_factor;

typedef struct {
    size_t nfactors;
    const explore_factor *factors;
    explore_method method;
    size_t points;      /* LHS: number of points */
    uint64_t seed;      /* LHS */
} explore_plan;

/* Check a plan; 0 or TS_EINVAL / TS_ELIMIT with a message. */
int explore_check(const explore_plan *p, char *err, size_t errlen);

/* Number of points (0 for a bad plan). */
size_t explore_count(const explore_plan *p);

/* Point i (< explore_count) into x[nfactors]. */
void explore_point(const explore_plan *p, size_t i, double *x);

/* Evaluate responses r[nresp] at x; 0 or a TS_E* code. */
typedef int (*explore_eval_fn)(void *ctx, const double *x, double *r, char *err, size_t errlen);

/* Evaluate every point in-process: x (count x nfactors) and r
 * (count x nresp), both supplied by the caller. */
int explore_run(const explore_plan *p, size_t nresp, explore_eval_fn eval, void *ctx,
                double *x, double *r, char *err, size_t errlen);

#endif
