/* dist.h - the input distributions of sampled and array studies: their
 * parameters, random variates, inverse CDFs, CDFs, moments and the
 * Gauss-quadrature levels an orthogonal array uses for them.
 *
 * Variates and inverses come from GSL where it has them:
 *   normal        gsl_ran_gaussian_ziggurat, gsl_cdf_gaussian_Pinv
 *   uniform       gsl_rng_uniform, closed form
 *   lognormal     gsl_ran_lognormal, gsl_cdf_lognormal_Pinv
 *   beta          gsl_ran_beta, gsl_cdf_beta_Pinv (scaled to [lo, hi])
 *   gamma         gsl_ran_gamma, gsl_cdf_gamma_Pinv
 *   weibull       gsl_ran_weibull, gsl_cdf_weibull_Pinv
 *   exponential   gsl_ran_exponential, gsl_cdf_exponential_Pinv
 *   gumbel        gsl_ran_gumbel1, gsl_cdf_gumbel1_Pinv (type I, maxima:
 *                 F(x) = exp(-exp(-(x - loc)/scale)), as loc + scale z with
 *                 z of GSL's a = b = 1, so a large loc/scale cannot
 *                 overflow GSL's b = exp(loc/scale))
 * GSL has no inverse for the others; they are inverted in closed form or
 * by search, and drawn by inversion of one uniform (gsl_rng_uniform_pos):
 *   truncated normal  x = mu + sigma Phi^-1(Phi(a) + u (Phi(b) - Phi(a))),
 *                 a, b the standardized bounds; in the upper tail (a > 0)
 *                 by the mirror image -Phi^-1(Q(-a)...) so that a bound
 *                 8 sigma out keeps its digits;
 *   triangular    x = lo + sqrt(u (hi-lo)(mode-lo)) for u <= F(mode),
 *                 else hi - sqrt((1-u)(hi-lo)(hi-mode));
 *   discrete      the smallest value whose cumulative weight reaches u
 *                 (binary search over the cumulative weights);
 *   histogram     the bin whose cumulative count reaches u, then linear
 *                 inside it (the CDF is piecewise linear).
 *
 * Array levels for a factor that is neither normal nor uniform (those keep
 * the report's rules, num/levels.h): the n-point Gauss quadrature of the
 * distribution, n the column's level count (2..5): the nodes are the roots
 * of the degree-n orthogonal polynomial of the distribution, found from
 * its first 2n moments (m_{j+n} + c_{n-1} m_{j+n-1} + ... + c_0 m_j = 0,
 * j = 0..n-1, solved by GSL's LU, roots by gsl_poly_complex_solve), and
 * the weights solve sum_i w_i x_i^j = m_j, j = 0..n-1; the levels match
 * the distribution's moments up to order 2n - 1 (Golub and Welsch 1969,
 * Math. Comp. 23, 221-230, state the same rule through the Jacobi
 * matrix). Moments are those of the standardized variable z, computed
 * by adaptive quadrature over the whole line (gsl_integration_qagi) of
 * z(Q(Phi(t)))^j phi(t), Q the inverse CDF and t a normal score (smooth
 * in the tails where the integral over u in (0, 1) is not), or exactly
 * for discrete and histogram laws. A
 * discrete law with exactly n values uses them and their weights.
 * Pure: no I/O, no globals. */
#ifndef TS_DIST_H
#define TS_DIST_H

#include <gsl/gsl_rng.h>
#include <stddef.h>

#define DIST_MAX_POINTS 64 /* values of a discrete law, bins of a histogram */

typedef enum {
    DIST_NORMAL = 0,   /* p0 mean, p1 sigma */
    DIST_UNIFORM,      /* p0 mean, p1 half-width */
    DIST_TRUNCNORMAL,  /* p0 mu, p1 sigma (of the parent normal), p2 lo, p3 hi */
    DIST_LOGNORMAL,    /* p0 mu, p1 sigma of log x */
    DIST_TRIANGULAR,   /* p0 lo, p1 mode, p2 hi */
    DIST_BETA,         /* p0 alpha, p1 beta, p2 lo, p3 hi */
    DIST_GAMMA,        /* p0 shape k, p1 scale theta, p2 loc */
    DIST_WEIBULL,      /* p0 shape k, p1 scale lambda, p2 loc */
    DIST_EXPONENTIAL,  /* p0 scale (1/rate), p2 loc */
    DIST_GUMBEL,       /* p0 loc, p1 scale */
    DIST_DISCRETE,     /* n values x[], probabilities w[] (cumulative in c[]) */
    DIST_HISTOGRAM,    /* n bins: edges x[0..n], probabilities w[] (cumulative c[]) */
    DIST_NTYPES
} dist_type;

typedef struct {
    dist_type type;
    double p[4];
    int n;
    double x[DIST_MAX_POINTS + 1];
    double w[DIST_MAX_POINTS];
    double c[DIST_MAX_POINTS];
} dist_t;

/* "normal", "lognormal", ...; NULL out of range. */
const char *dist_name(dist_type t);
/* The names accepted in a study's "dist", for messages. */
const char *dist_names(void);
/* The type called name, or -1. */
int dist_find(const char *name);

/* Check the parameters (finite, spreads > 0, lo < hi, mode inside, weights
 * >= 0 with a positive sum, edges increasing, ...) and, for discrete and
 * histogram, normalize w and fill c. TS_EINVAL with a message naming the
 * parameter as it appears in a study ("lo", "shape", "weights[2]", ...). */
int dist_check(dist_t *d, char *err, size_t errlen);

/* The lognormal's mu and sigma (of log x) from its mean (> 0) and sd (> 0):
 * sigma^2 = ln(1 + sd^2/mean^2), mu = ln(mean) - sigma^2/2. */
void dist_lognormal_from_mean_sd(double mean, double sd, double *mu, double *sigma);

/* One variate from r. */
double dist_draw(const dist_t *d, gsl_rng *r);
/* The inverse CDF at u (clamped into [1e-15, 1 - 1e-15]). */
double dist_quantile(const dist_t *d, double u);
/* The CDF at x. */
double dist_cdf(const dist_t *d, double x);
double dist_mean(const dist_t *d);
double dist_sd(const dist_t *d);

/* n-point Gauss quadrature (n in 2..5): nodes x[n] ascending, weights
 * w[n] summing to 1. Normal and uniform laws too (Gauss-Hermite and
 * Gauss-Legendre). TS_EINVAL with a message when n is out of range or
 * the law has fewer than n support points. */
int dist_gauss(const dist_t *d, int n, double *x, double *w, char *err, size_t errlen);

#endif
