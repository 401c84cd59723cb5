/* stats.h - descriptive statistics of experiment results: one-pass
 * accumulators that stream any number of values and merge, percentiles,
 * the landing footprint in km and landing-area reliability with a
 * Clopper-Pearson interval. Pure: no I/O, no globals.
 *
 * The accumulators are plain structs so the broker can keep one per
 * response while results arrive and merge partial ones (per worker, per
 * chunk). The update is Welford's (Welford 1962, the merge Chan, Golub and
 * LeVeque 1979): mean and M2 = sum (x - mean)^2 are carried, on the values
 * less the first one (shift), so a constant offset costs no digits: x -
 * shift is exact for values within a factor of 2 of it, and the running
 * mean is rounded at the scale of the spread, not of the offset (without
 * the shift, values 1e12 + 0.1 k kept 4 digits of their sd). The report's Appendix A running update
 * VAR = (VAR*(n-2) + (x - MEAN_n)^2)/(n-1) is NOT this recursion: it lacks
 * the factor n/(n-1) on the new term and uses the new mean; it
 * underestimates sigma by a few per cent (see stats_report_biased_var and
 * README "Analysis"). */
#ifndef TS_STATS_H
#define TS_STATS_H

#include <math.h>
#include <stddef.h>
#include <cjson/cJSON.h>

/* Welford accumulator of one response. Zero-initialise or stats_acc_init. */
typedef struct {
    double n;     /* count (a double so merges of huge counts stay exact to 2^53) */
    double shift; /* the first value added (0 until then) */
    double mean;  /* mean of x - shift: the mean is shift + mean */
    double m2;    /* sum of squared deviations about the mean */
    double min, max;
    double nonfinite; /* values refused by stats_acc_add (NaN, inf) */
} stats_acc;

void stats_acc_init(stats_acc *a);
/* Add one value. NaN and infinities are not added; they are counted in
 * a->nonfinite so the caller can report them. Can't fail. Inline: the
 * broker calls it several times per result row (the same operations, in
 * the same order, wherever it is compiled; the build does not contract
 * them into fused multiply-adds). */
static inline void stats_acc_add(stats_acc *a, double x)
{
    double d, u;

    if (!isfinite(x)) {
        a->nonfinite += 1;
        return;
    }
    if (a->n == 0) {
        a->min = INFINITY;
        a->max = -INFINITY;
        a->shift = x;
        a->mean = a->m2 = 0;
    }
    a->n += 1;
    u = x - a->shift;
    d = u - a->mean;
    a->mean += d / a->n;
    a->m2 += d * (u - a->mean);
    if (x < a->min)
        a->min = x;
    if (x > a->max)
        a->max = x;
}
/* Add n values x[0..n). */
void stats_acc_add_array(stats_acc *a, const double *x, size_t n);
/* a += b (the statistics of the union of both streams). Can't fail. */
void stats_acc_merge(stats_acc *a, const stats_acc *b);

/* The summary the tables print. Fields that need n >= 2 are NaN below.
 * Values that differ but whose squared deviations sum below STATS_SQ_MIN
 * (a spread below about 1e-146) have no var, sd, ss, standard errors or
 * intervals (NaN, underflow set; the JSON says why), and sumsq is NaN
 * when the values are not all 0 and their squares sum below it. */
typedef struct {
    size_t n;
    double mean, sd, var;     /* var and sd with n - 1 */
    double min, max;
    double sum, sumsq;        /* sum y and sum y^2 (Table 4.9's "Sum" and "Sum of squares") */
    double ss;                /* sum (y - mean)^2 (Table 4.9's "ssTot") */
    double lo[3], hi[3];      /* mean -+ k sd, k = 1, 2, 3 */
    double se_mean;           /* sd / sqrt(n) */
    double se_sd;             /* sd / sqrt(2 (n - 1)), the normal-theory standard error of sigma */
    size_t nonfinite;
    int underflow;            /* the squares underflow: var, sd, ss (and sumsq) are NaN */
} stats_summary;

/* The smallest sum of squared deviations (or of squares) kept: below it
 * the squares of the values' deviations (of the values) are subnormal or
 * 0, and the sum lost digits or all of them (1e-200 and 2e-200 gave sd 0,
 * 1e-160 .. 3e-160 an sd off in its fifth digit). At or above it the
 * squares that rounded below DBL_MIN cost at most n 2^-107 of it. */
#define STATS_SQ_MIN 0x1p-968

void stats_acc_summary(const stats_acc *a, stats_summary *s);

/* The report's biased running variance (Appendix A) of x[0..n), for the
 * documentation and the test that shows the difference. Not for use. */
double stats_report_biased_var(const double *x, size_t n);

/* Mean and variance (n - 1; NaN for n < 2) of x[n] by two passes: the mean
 * with one correction pass, then the squared deviations less their own
 * mean (the part of the data's mean the double *mean could not hold, up
 * to half its ulp: 6e-5 at 1e12, which would add n of its square to the
 * sum). *mean is the mean of x - origin (origin 0: the mean; a value of
 * the data: a mean that keeps the digits below the data's offset, so the
 * difference of two samples' means about one origin is exact where that
 * of their rounded means is not). Either output may be NULL. The variance
 * is NaN when the values differ but their squared deviations sum below
 * STATS_SQ_MIN (they underflow: 0 or a few digits, where the sd is not 0),
 * and +inf when their sum or their squares overflow (the mean is then +-inf
 * if the sum overflowed). */
void stats_mean_var(const double *x, size_t n, double origin, double *mean, double *var);

/* The percentiles the tables print, in per cent. */
#define STATS_NPCT 5
extern const double stats_pct_levels[STATS_NPCT]; /* 0.135 2.5 50 97.5 99.865 */

/* Hyndman-Fan type 7 between the order statistics lo <= hi around a
 * fraction, delta of the way from lo (GSL's (1 - delta) lo + delta hi),
 * kept in [lo, hi]: rounded, that sum can miss both - tied values 3, 3, 3
 * gave a 2.5 % point of 2.9999999999999996, below the minimum. */
static inline double stats_between(double lo, double hi, double delta)
{
    double v;

    if (lo == hi) /* -0 and +0 alike, whichever sorted first: +0 as GSL's */
        return lo == 0 ? lo + hi : lo;
    v = (1 - delta) * lo + delta * hi;
    return v < lo ? lo : v > hi ? hi : v;
}

/* The power of 2 that brings the largest magnitude m of some values near
 * 1 when their squares, sums or differences would leave a double's range
 * (m past 2^400 or below 2^-400), else 0: scaling by it (ldexp(x, -e)) is
 * exact, so a sigma of 1e-200 values, the mean of values near 1e308 or a
 * Sobol variance of 1e200 responses keeps its digits, and values inside
 * that range keep their bits. */
static inline int stats_scale_exp(double m)
{
    int e = 0;
    if (m > 0x1p400 || (m > 0 && m < 0x1p-400))
        frexp(m, &e);
    return e;
}

/* The type 7 quantile at fraction f of sorted[0..n) (n >= 1), reading only
 * its ranks floor(f (n - 1)) and the next: GSL's
 * gsl_stats_quantile_from_sorted_data, through stats_between, and with the
 * rank a size_t (GSL converts it to int first, which is undefined past
 * 2^31 values). */
static inline size_t stats_rank7(double f, size_t n, double *delta)
{
    const double index = f * (double)(n - 1);
    const size_t lhs = (size_t)index;

    *delta = index - (double)lhs;
    return lhs;
}

static inline double stats_quantile7(const double *sorted, size_t n, double f)
{
    double delta;
    size_t lhs = stats_rank7(f, n, &delta);

    return lhs >= n - 1 ? sorted[n - 1] : stats_between(sorted[lhs], sorted[lhs + 1], delta);
}

/* Percentiles of sorted[0..n) (ascending, finite) at the fractions
 * p[0..np) in [0, 1] into out[np], by linear interpolation between order
 * statistics (stats_quantile7: Hyndman-Fan type 7, as GSL's
 * gsl_stats_quantile_from_sorted_data but never outside its two values).
 * TS_EINVAL if n == 0 or a fraction is outside [0, 1] or the data are not
 * sorted. */
int stats_percentiles_sorted(const double *sorted, size_t n, const double *p,
                             size_t np, double *out, char *err, size_t errlen);
/* The same on unsorted x[0..n), which is sorted in place. */
int stats_percentiles(double *x, size_t n, const double *p, size_t np,
                      double *out, char *err, size_t errlen);

/* cJSON object of a summary (kind "stats", with name), with the five
 * percentiles if pct is not NULL (pct[STATS_NPCT] in stats_pct_levels'
 * order). NULL on allocation failure. */
cJSON *stats_summary_json(const char *name, const stats_summary *s, const double *pct);

/* --- Landing footprint --------------------------------------------------
 * Landing points as km east and north of the target on the sphere of
 * radius R0 (x = R0 cos(lat0) dlon, y = R0 dlat, angles in radians): a
 * local tangent plane, accurate to well under 0.1 % over the tens of km of
 * a footprint. */
#define STATS_R0_M 6370000.0

typedef struct {
    double target_lat, target_lon; /* degrees */
    double n;
    double mx, my;                 /* mean east, north (km) */
    double cxx, cyy, cxy;          /* co-moments sum dx^2, dy^2, dx dy */
    stats_acc miss;                /* distance from the target (km) */
    double east_km;                /* R0 (km) cos(target_lat): set by stats_foot_init */
} stats_foot;

/* Set the target (and the east scale, computed once, not per point). */
void stats_foot_init(stats_foot *f, double target_lat_deg, double target_lon_deg);
/* Add one landing point (degrees); non-finite points are ignored. */
void stats_foot_add(stats_foot *f, double lat_deg, double lon_deg);
/* f += g; both must have the same target (else TS_EINVAL). */
int stats_foot_merge(stats_foot *f, const stats_foot *g, char *err, size_t errlen);

typedef struct {
    size_t n;
    double mean_east_km, mean_north_km;
    double cov[2][2];          /* east, north; n - 1 */
    double sd_east_km, sd_north_km, corr;
    double ell_a_km, ell_b_km; /* 3-sigma ellipse semi-axes (major, minor) */
    double ell_angle_deg;      /* major axis, degrees from east towards north */
    double ell_coverage;       /* probability inside it for a bivariate normal: 1 - exp(-9/2) */
    stats_summary miss;        /* miss distance in km */
} stats_foot_summary;

/* TS_EINVAL if fewer than 2 points. */
int stats_foot_summarize(const stats_foot *f, stats_foot_summary *s, char *err, size_t errlen);
cJSON *stats_foot_json(const stats_foot *f, const stats_foot_summary *s);

/* --- Landing-area reliability ------------------------------------------ */
typedef struct {
    double lat_min, lat_max, lon_min, lon_max; /* degrees */
} stats_area;

/* The report's impact area (Sec. 1): 33.4 .. 33.8 deg, -106.7 .. -106.55 deg. */
extern const stats_area stats_lifesat_area;

int stats_area_contains(const stats_area *a, double lat_deg, double lon_deg);

/* Two-sided Clopper-Pearson interval for k successes in n trials at
 * confidence conf (0.95) from beta quantiles (bisection on GSL's beta
 * CDF; gsl_cdf_beta_Pinv aborts the process on some n = 10 000 cases):
 * lo = B^-1(alpha/2; k, n-k+1) (0 if k = 0), hi = B^-1(1-alpha/2; k+1, n-k)
 * (1 if k = n). TS_EINVAL if n == 0, k > n or conf not in (0, 1). */
int stats_clopper_pearson(size_t k, size_t n, double conf, double *lo, double *hi,
                          char *err, size_t errlen);

typedef struct {
    size_t n, inside;
    double fraction;          /* inside / n */
    double conf;              /* 0.95 */
    double lo, hi;            /* two-sided Clopper-Pearson interval of the fraction */
    double required;          /* 0.9973 */
    int point_meets;          /* fraction >= required */
    int demonstrated;         /* lo >= required: met with the interval's confidence */
} stats_reliability;

int stats_reliability_compute(size_t inside, size_t n, double conf, double required,
                              stats_reliability *r, char *err, size_t errlen);
cJSON *stats_reliability_json(const stats_reliability *r, const stats_area *a);

#endif
