/* outer.h - one design point evaluated by flying an outer orthogonal array:
 * the in-process evaluator of the compromise DSP and of explorations.
 *
 * A point gives the means of some control inputs (e.g. velocity, mass,
 * flight_path); every noise factor is set to three levels around its mean
 * (normal: mean -+ sqrt(3/2) sigma, uniform: mean -+ tol; docs/DESIGNS.md,
 * "Levels") on its column of the L27, and control factors that are also
 * noise factors keep their relative (%) dispersion around the point's value
 * (report Sec. 5.2.1). The 27 rows are flown through model.h and reduced to
 * responses: a statistic of a named output. Pure (no I/O, no globals).
 *
 * The broker runs the same evaluation as an ordinary L27 child study; this
 * module is what unit tests, benchmarks and `explore`/`optimize` use
 * in-process. */
#ifndef TS_OUTER_H
#define TS_OUTER_H

#include "model/model.h"

#include <stddef.h>

#define OUTER_ROWS 27       /* L27 */
#define OUTER_MAX_NOISE 13  /* columns of the L27 */
#define OUTER_MAX_INPUTS 64

typedef enum { OUTER_NORMAL = 0, OUTER_UNIFORM = 1 } outer_dist;

typedef struct {
    const char *name;   /* model input */
    outer_dist dist;
    double spread;      /* sigma (normal) or tolerance (uniform) */
    int relative;       /* 1: spread is a fraction of |mean| */
    int column;         /* 1-based column of the L27 (1..13), one factor each */
} outer_noise;

typedef enum {
    OUTER_MEAN = 0,
    OUTER_SIGMA,        /* sample standard deviation (n - 1) */
    OUTER_SIGMA_PAPER,  /* the report's running recursion (docs/ANALYSIS.md) */
    OUTER_SN,           /* nominal-the-best -10 log10(mean (y - target)^2) */
    OUTER_MIN,
    OUTER_MAX
} outer_stat;

typedef struct {
    const char *output; /* model output, e.g. "latitude" */
    outer_stat stat;
    double target;      /* OUTER_SN only */
} outer_response;

typedef struct {
    const model_t *model;
    size_t nbase;                 /* input overrides of the defaults */
    const char *const *base_names;
    const double *base_values;
    size_t nnoise;
    const outer_noise *noise;     /* at most OUTER_MAX_NOISE */
    size_t nvars;                 /* control inputs set by a point */
    const char *const *var_names;
    size_t nresp;
    const outer_response *resp;
} outer_spec;

/* The noise of Table 4.7 (Secs. 4.3-5) with the data file's columns. */
extern const outer_noise outer_table47[9];

/* Check a spec (names exist, columns distinct and in range, sizes);
 * 0 or TS_EINVAL / TS_ENOTFOUND with a message. */
int outer_check(const outer_spec *s, char *err, size_t errlen);

/* The 27 rows (27 x model->nparams) of the outer array at point x[nvars]. */
int outer_rows(const outer_spec *s, const double *x, double *rows,
               char *err, size_t errlen);

/* Fly the outer array at x and fill resp[nresp]. A response whose output
 * is NaN in any row (e.g. a skip-out) is NaN. Checks the spec and rows. */
int outer_eval(const outer_spec *s, const double *x, double *resp,
               char *err, size_t errlen);

/* The responses from flown rows: out (nrows x model->noutputs) with each
 * row's status (NULL: all normal) in row order, as a broker has them from
 * a child study. A row with a non-zero status counts as NaN. */
#define OUTER_MAX_REDUCE 10000000
int outer_reduce(const outer_spec *s, size_t nrows, const double *out, const int *status,
                 double *resp, char *err, size_t errlen);

/* Reduce n values to a statistic (target for OUTER_SN). NaN if any is;
 * +inf for an SN ratio with every value on the target. Values whose
 * squares or sums leave a double's range are scaled by a power of 2 first,
 * so the mean, sigmas and SN ratio keep their digits at any magnitude. */
double outer_stat_of(outer_stat st, const double *y, size_t n, double target);

/* Name of a statistic ("mean", "sigma", "sigma_paper", "sn", "min",
 * "max") and back (-1 if unknown). */
const char *outer_stat_name(outer_stat st);
int outer_stat_parse(const char *name);

/* The L27 (Figure 2.10) as levels 1..3, 27 x 13, built as in Appendix A. */
void outer_l27(int l27[27][13]);

#endif
