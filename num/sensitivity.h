/* sensitivity.h - factor contributions beside the OA ANOVA:
 *
 *  - one-at-a-time Monte Carlo shares (Table 4.8): each factor's SS_T from
 *    an MC run varying only that factor, as a per cent share of their sum;
 *    with the all-at-once SS_T the report's remark that the sum exceeds it
 *    (Sec. 4.3.1: 61.825 against 48.66);
 *  - variance-based (Sobol) indices from a Saltelli design: base matrices
 *    A and B (N rows each) and for each factor i the matrix AB_i (A with
 *    column i taken from B). Estimators of Saltelli et al. 2010 (Comput.
 *    Phys. Commun. 181, 259-270, Table 2): first order (b)
 *    S_i = (1/N) sum (yB - m) (yAB_i - yA) / V, total (f, Jansen 1999)
 *    ST_i = (1/2N) sum (yA - yAB_i)^2 / V, m and V the mean and variance
 *    of yA and yB together; percentile bootstrap confidence intervals over
 *    the N rows. The first-order form is centred (yB - m, not yB) so that
 *    every index is unchanged when a constant is added to the response:
 *    the uncentred form's sampling error grows with the mean (a landing
 *    latitude of ~33.6 deg gave S1 = -17.5 at N = 1000);
 *  - the first-order Taylor variance (Eq. 2.9) from central differences:
 *    var = sum (dF/dx_i)^2 sigma_i^2, dF/dx_i = (F(x+h_i) - F(x-h_i))/(2 h_i).
 * Pure: no I/O, no globals (the bootstrap's generator is local, seeded). */
#ifndef TS_SENSITIVITY_H
#define TS_SENSITIVITY_H

#include <stddef.h>
#include <cjson/cJSON.h>
#include "num/stats.h"

/* One-at-a-time shares. per_factor[nf]: each factor's accumulator (its SS_T
 * is m2); all: the all-at-once run, or NULL. TS_EINVAL if a run has fewer
 * than 2 values or the SS_T sum is 0. */
cJSON *sens_oat_json(const char *const *names, const stats_acc *per_factor, size_t nf,
                     const stats_acc *all, const char *response, char *err, size_t errlen);

typedef struct {
    size_t n, k;
    double var;               /* V; NaN when past a double (the indices are still right) */
    double ymax;              /* the largest |response| */
    double *s1, *st;          /* k */
    double *s1_lo, *s1_hi;    /* bootstrap CI, k */
    double *st_lo, *st_hi;
    double conf;              /* 0.95 */
    size_t nboot;
    size_t nboot_zero;        /* resamples whose variance was 0 (left out) */
} sens_sobol;

/* yA[n], yB[n], yAB[i*n + j] (k blocks of n). nboot bootstrap samples
 * (0: no intervals), seed for the bootstrap. TS_EINVAL if n < 2, k < 1,
 * a value is not finite or V is 0. */
int sens_sobol_compute(const double *yA, const double *yB, const double *yAB, size_t n,
                       size_t k, size_t nboot, unsigned long seed, double conf,
                       sens_sobol **out, char *err, size_t errlen);
void sens_sobol_destroy(sens_sobol **s);
cJSON *sens_sobol_json(const sens_sobol *s, const char *const *names, const char *response);

/* Taylor: y0 the nominal response; yp[i], ym[i] the responses at x_i +- h[i];
 * sigma[i] the factor's standard deviation. */
typedef struct {
    size_t k;
    double y0, var, sd;
    double *deriv, *contrib, *pct; /* k */
    /* a term (dF/dx s)^2 overflows (var inf), or one whose dF/dx and s
     * are not 0 underflows below DBL_MIN: the JSON says so (why), not
     * "every derivative is 0" */
    int overflow, underflow;
} sens_taylor;

int sens_taylor_compute(double y0, const double *yp, const double *ym, const double *h,
                        const double *sigma, size_t k, sens_taylor **out, char *err,
                        size_t errlen);
void sens_taylor_destroy(sens_taylor **t);
cJSON *sens_taylor_json(const sens_taylor *t, const char *const *names, const char *response);

#endif
