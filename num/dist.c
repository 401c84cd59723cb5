/* dist.c - see dist.h. */
#include "num/dist.h"

#include "base/err.h"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_math.h>
#include <gsl/gsl_poly.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_sf_gamma.h>
#include <math.h>
#include <string.h>

#define EINV(...) ts_err(err, errlen, TS_EINVAL, __VA_ARGS__)

static const char *const s_names[DIST_NTYPES] = {
    [DIST_NORMAL] = "normal", [DIST_UNIFORM] = "uniform",
    [DIST_TRUNCNORMAL] = "truncated_normal", [DIST_LOGNORMAL] = "lognormal",
    [DIST_TRIANGULAR] = "triangular", [DIST_BETA] = "beta", [DIST_GAMMA] = "gamma",
    [DIST_WEIBULL] = "weibull", [DIST_EXPONENTIAL] = "exponential", [DIST_GUMBEL] = "gumbel",
    [DIST_DISCRETE] = "discrete", [DIST_HISTOGRAM] = "histogram",
};

const char *dist_name(dist_type t)
{
    return (t >= 0 && t < DIST_NTYPES) ? s_names[t] : NULL;
}

const char *dist_names(void)
{
    return "normal, truncated_normal, lognormal, uniform, triangular, beta, gamma, weibull, "
           "exponential, gumbel, discrete, histogram";
}

int dist_find(const char *name)
{
    for (int t = 0; t < DIST_NTYPES; t++)
        if (strcmp(name, s_names[t]) == 0)
            return t;
    return -1;
}

static int s_pos(double v, const char *what, char *err, size_t errlen)
{
    if (!(v > 0) || !isfinite(v))
        return EINV("%s must be a finite number > 0 (got %g)", what, v);
    return TS_OK;
}

static int s_fin(double v, const char *what, char *err, size_t errlen)
{
    if (!isfinite(v))
        return EINV("%s must be a finite number (got %g)", what, v);
    return TS_OK;
}

static int s_cumulate(dist_t *d, const char *wname, char *err, size_t errlen)
{
    double sum = 0;
    for (int i = 0; i < d->n; i++) {
        if (!(d->w[i] >= 0) || !isfinite(d->w[i]))
            return EINV("%s[%d] must be a finite number >= 0 (got %g)", wname, i, d->w[i]);
        sum += d->w[i];
    }
    if (!(sum > 0))
        return EINV("%s must not all be 0", wname);
    for (int i = 0; i < d->n; i++) {
        d->w[i] /= sum;
        d->c[i] = (i ? d->c[i - 1] : 0.0) + d->w[i];
    }
    d->c[d->n - 1] = 1.0;
    return TS_OK;
}

int dist_check(dist_t *d, char *err, size_t errlen)
{
    const double *p = d->p;
    int rc;
    switch (d->type) {
    case DIST_NORMAL:
        return (rc = s_fin(p[0], "mean", err, errlen)) ? rc : s_pos(p[1], "sigma", err, errlen);
    case DIST_UNIFORM:
        return (rc = s_fin(p[0], "mean", err, errlen)) ? rc : s_pos(p[1], "tolerance", err, errlen);
    case DIST_TRUNCNORMAL:
        if ((rc = s_fin(p[0], "mean", err, errlen)) || (rc = s_pos(p[1], "sigma", err, errlen)) ||
            (rc = s_fin(p[2], "lo", err, errlen)) || (rc = s_fin(p[3], "hi", err, errlen)))
            return rc;
        if (!(p[2] < p[3]))
            return EINV("lo must be below hi (got lo %g, hi %g)", p[2], p[3]);
        if (gsl_cdf_ugaussian_P((p[3] - p[0]) / p[1]) - gsl_cdf_ugaussian_P((p[2] - p[0]) / p[1]) < 1e-300 &&
            gsl_cdf_ugaussian_Q((p[2] - p[0]) / p[1]) - gsl_cdf_ugaussian_Q((p[3] - p[0]) / p[1]) < 1e-300)
            return EINV("[lo, hi] = [%g, %g] lies too far out in the tail of normal(%g, %g) to hold "
                        "any probability; move the bounds nearer the mean", p[2], p[3], p[0], p[1]);
        return TS_OK;
    case DIST_LOGNORMAL:
        return (rc = s_fin(p[0], "mu", err, errlen)) ? rc : s_pos(p[1], "sigma", err, errlen);
    case DIST_TRIANGULAR:
        if ((rc = s_fin(p[0], "lo", err, errlen)) || (rc = s_fin(p[1], "mode", err, errlen)) ||
            (rc = s_fin(p[2], "hi", err, errlen)))
            return rc;
        if (!(p[0] < p[2]) || p[1] < p[0] || p[1] > p[2])
            return EINV("triangular needs lo < hi and lo <= mode <= hi (got lo %g, mode %g, hi %g)",
                        p[0], p[1], p[2]);
        return TS_OK;
    case DIST_BETA:
        if ((rc = s_pos(p[0], "alpha", err, errlen)) || (rc = s_pos(p[1], "beta", err, errlen)) ||
            (rc = s_fin(p[2], "lo", err, errlen)) || (rc = s_fin(p[3], "hi", err, errlen)))
            return rc;
        if (!(p[2] < p[3]))
            return EINV("lo must be below hi (got lo %g, hi %g)", p[2], p[3]);
        return TS_OK;
    case DIST_GAMMA:
    case DIST_WEIBULL:
        if ((rc = s_pos(p[0], "shape", err, errlen)) || (rc = s_pos(p[1], "scale", err, errlen)))
            return rc;
        return s_fin(p[2], "loc", err, errlen);
    case DIST_EXPONENTIAL:
        return (rc = s_pos(p[0], "scale (1/rate)", err, errlen)) ? rc : s_fin(p[2], "loc", err, errlen);
    case DIST_GUMBEL:
        return (rc = s_fin(p[0], "loc", err, errlen)) ? rc : s_pos(p[1], "scale", err, errlen);
    case DIST_DISCRETE:
        if (d->n < 1 || d->n > DIST_MAX_POINTS)
            return EINV("values must hold 1 to %d numbers (got %d)", DIST_MAX_POINTS, d->n);
        for (int i = 0; i < d->n; i++) {
            if (!isfinite(d->x[i]))
                return EINV("values[%d] must be a finite number", i);
            if (i && !(d->x[i] > d->x[i - 1]))
                return EINV("values must increase (values[%d] = %g after %g)", i, d->x[i], d->x[i - 1]);
        }
        return s_cumulate(d, "weights", err, errlen);
    case DIST_HISTOGRAM:
        if (d->n < 1 || d->n > DIST_MAX_POINTS)
            return EINV("edges must hold 2 to %d numbers (one more than counts; got %d bins)",
                        DIST_MAX_POINTS + 1, d->n);
        for (int i = 0; i <= d->n; i++) {
            if (!isfinite(d->x[i]))
                return EINV("edges[%d] must be a finite number", i);
            if (i && !(d->x[i] > d->x[i - 1]))
                return EINV("edges must increase (edges[%d] = %g after %g)", i, d->x[i], d->x[i - 1]);
        }
        return s_cumulate(d, "counts", err, errlen);
    default:
        return EINV("unknown distribution %d", (int)d->type);
    }
}

void dist_lognormal_from_mean_sd(double mean, double sd, double *mu, double *sigma)
{
    double s2 = log1p((sd / mean) * (sd / mean));
    *sigma = sqrt(s2);
    *mu = log(mean) - 0.5 * s2;
}

/* ---- inverse CDFs ---- */

/* standard normal truncated to [a, b], at u */
static double s_tn_std(double a, double b, double u)
{
    if (a > 0) /* upper tail: the mirror image keeps the digits */
        return -s_tn_std(-b, -a, 1.0 - u);
    double pa = gsl_cdf_ugaussian_P(a), pb = gsl_cdf_ugaussian_P(b);
    double z = gsl_cdf_ugaussian_Pinv(pa + u * (pb - pa));
    return z < a ? a : z > b ? b : z;
}

/* index of the first cumulative value >= u */
static int s_search(const double *c, int n, double u)
{
    int lo = 0, hi = n - 1;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (c[mid] >= u)
            hi = mid;
        else
            lo = mid + 1;
    }
    return lo;
}

static double s_quantile(const dist_t *d, double u)
{
    const double *p = d->p;
    switch (d->type) {
    case DIST_NORMAL: return p[0] + gsl_cdf_gaussian_Pinv(u, p[1]);
    case DIST_UNIFORM: return p[0] + p[1] * (2.0 * u - 1.0);
    case DIST_TRUNCNORMAL: return p[0] + p[1] * s_tn_std((p[2] - p[0]) / p[1], (p[3] - p[0]) / p[1], u);
    case DIST_LOGNORMAL: return gsl_cdf_lognormal_Pinv(u, p[0], p[1]);
    case DIST_TRIANGULAR: {
        double lo = p[0], m = p[1], hi = p[2], fm = (m - lo) / (hi - lo);
        return u <= fm ? lo + sqrt(u * (hi - lo) * (m - lo)) : hi - sqrt((1.0 - u) * (hi - lo) * (hi - m));
    }
    case DIST_BETA: return p[2] + (p[3] - p[2]) * gsl_cdf_beta_Pinv(u, p[0], p[1]);
    case DIST_GAMMA: return p[2] + gsl_cdf_gamma_Pinv(u, p[0], p[1]);
    case DIST_WEIBULL: return p[2] + gsl_cdf_weibull_Pinv(u, p[1], p[0]);
    case DIST_EXPONENTIAL: return p[2] + gsl_cdf_exponential_Pinv(u, p[0]);
    case DIST_GUMBEL: return p[0] + p[1] * gsl_cdf_gumbel1_Pinv(u, 1.0, 1.0);
    case DIST_DISCRETE: return d->x[s_search(d->c, d->n, u)];
    case DIST_HISTOGRAM: {
        int i = s_search(d->c, d->n, u);
        double c0 = i ? d->c[i - 1] : 0.0, t = d->w[i] > 0 ? (u - c0) / d->w[i] : 0.5;
        t = t < 0 ? 0 : t > 1 ? 1 : t;
        return d->x[i] + t * (d->x[i + 1] - d->x[i]);
    }
    default: return NAN;
    }
}

double dist_quantile(const dist_t *d, double u)
{
    if (!(u >= 1e-15))
        u = 1e-15;
    if (u > 1.0 - 1e-15)
        u = 1.0 - 1e-15;
    return s_quantile(d, u);
}

double dist_draw(const dist_t *d, gsl_rng *r)
{
    const double *p = d->p;
    switch (d->type) {
    case DIST_NORMAL: return p[0] + gsl_ran_gaussian_ziggurat(r, p[1]);
    case DIST_UNIFORM: return p[0] + p[1] * (2.0 * gsl_rng_uniform(r) - 1.0);
    case DIST_LOGNORMAL: return gsl_ran_lognormal(r, p[0], p[1]);
    case DIST_BETA: return p[2] + (p[3] - p[2]) * gsl_ran_beta(r, p[0], p[1]);
    case DIST_GAMMA: return p[2] + gsl_ran_gamma(r, p[0], p[1]);
    case DIST_WEIBULL: return p[2] + gsl_ran_weibull(r, p[1], p[0]);
    case DIST_EXPONENTIAL: return p[2] + gsl_ran_exponential(r, p[0]);
    case DIST_GUMBEL: return p[0] + p[1] * gsl_ran_gumbel1(r, 1.0, 1.0);
    default: return s_quantile(d, gsl_rng_uniform_pos(r));
    }
}

double dist_cdf(const dist_t *d, double x)
{
    const double *p = d->p;
    switch (d->type) {
    case DIST_NORMAL: return gsl_cdf_gaussian_P(x - p[0], p[1]);
    case DIST_UNIFORM: return gsl_cdf_flat_P(x, p[0] - p[1], p[0] + p[1]);
    case DIST_TRUNCNORMAL: {
        double a = (p[2] - p[0]) / p[1], b = (p[3] - p[0]) / p[1], z = (x - p[0]) / p[1];
        if (z <= a)
            return 0.0;
        if (z >= b)
            return 1.0;
        if (a > 0)
            return (gsl_cdf_ugaussian_Q(a) - gsl_cdf_ugaussian_Q(z)) /
                   (gsl_cdf_ugaussian_Q(a) - gsl_cdf_ugaussian_Q(b));
        return (gsl_cdf_ugaussian_P(z) - gsl_cdf_ugaussian_P(a)) /
               (gsl_cdf_ugaussian_P(b) - gsl_cdf_ugaussian_P(a));
    }
    case DIST_LOGNORMAL: return x <= 0 ? 0.0 : gsl_cdf_lognormal_P(x, p[0], p[1]);
    case DIST_TRIANGULAR: {
        double lo = p[0], m = p[1], hi = p[2];
        if (x <= lo)
            return 0.0;
        if (x >= hi)
            return 1.0;
        return x <= m ? (x - lo) * (x - lo) / ((hi - lo) * (m - lo))
                      : 1.0 - (hi - x) * (hi - x) / ((hi - lo) * (hi - m));
    }
    case DIST_BETA: return gsl_cdf_beta_P((x - p[2]) / (p[3] - p[2]), p[0], p[1]);
    case DIST_GAMMA: return x <= p[2] ? 0.0 : gsl_cdf_gamma_P(x - p[2], p[0], p[1]);
    case DIST_WEIBULL: return x <= p[2] ? 0.0 : gsl_cdf_weibull_P(x - p[2], p[1], p[0]);
    case DIST_EXPONENTIAL: return x <= p[2] ? 0.0 : gsl_cdf_exponential_P(x - p[2], p[0]);
    case DIST_GUMBEL: return gsl_cdf_gumbel1_P((x - p[0]) / p[1], 1.0, 1.0);
    case DIST_DISCRETE: {
        double c = 0;
        for (int i = 0; i < d->n && d->x[i] <= x; i++)
            c = d->c[i];
        return c;
    }
    case DIST_HISTOGRAM: {
        if (x <= d->x[0])
            return 0.0;
        for (int i = 0; i < d->n; i++)
            if (x < d->x[i + 1])
                return (i ? d->c[i - 1] : 0.0) + d->w[i] * (x - d->x[i]) / (d->x[i + 1] - d->x[i]);
        return 1.0;
    }
    default: return NAN;
    }
}

/* ---- moments ---- */

static void s_moments2(const dist_t *d, double *mean, double *var)
{
    const double *p = d->p;
    double m = NAN, v = NAN;
    switch (d->type) {
    case DIST_NORMAL: m = p[0]; v = p[1] * p[1]; break;
    case DIST_UNIFORM: m = p[0]; v = p[1] * p[1] / 3.0; break;
    case DIST_TRUNCNORMAL: {
        double a = (p[2] - p[0]) / p[1], b = (p[3] - p[0]) / p[1];
        double Z = a > 0 ? gsl_cdf_ugaussian_Q(a) - gsl_cdf_ugaussian_Q(b)
                         : gsl_cdf_ugaussian_P(b) - gsl_cdf_ugaussian_P(a);
        double pa = gsl_ran_ugaussian_pdf(a), pb = gsl_ran_ugaussian_pdf(b);
        double r = (pa - pb) / Z;
        m = p[0] + p[1] * r;
        v = p[1] * p[1] * (1.0 + (a * pa - b * pb) / Z - r * r);
        break;
    }
    case DIST_LOGNORMAL:
        m = exp(p[0] + 0.5 * p[1] * p[1]);
        v = expm1(p[1] * p[1]) * exp(2.0 * p[0] + p[1] * p[1]);
        break;
    case DIST_TRIANGULAR:
        m = (p[0] + p[1] + p[2]) / 3.0;
        v = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] - p[0] * p[1] - p[0] * p[2] - p[1] * p[2]) / 18.0;
        break;
    case DIST_BETA: {
        double s = p[0] + p[1], w = p[3] - p[2];
        m = p[2] + w * p[0] / s;
        v = w * w * p[0] * p[1] / (s * s * (s + 1.0));
        break;
    }
    case DIST_GAMMA: m = p[2] + p[0] * p[1]; v = p[0] * p[1] * p[1]; break;
    case DIST_WEIBULL: {
        double g1 = gsl_sf_gamma(1.0 + 1.0 / p[0]), g2 = gsl_sf_gamma(1.0 + 2.0 / p[0]);
        m = p[2] + p[1] * g1;
        v = p[1] * p[1] * (g2 - g1 * g1);
        break;
    }
    case DIST_EXPONENTIAL: m = p[2] + p[0]; v = p[0] * p[0]; break;
    case DIST_GUMBEL: m = p[0] + M_EULER * p[1]; v = M_PI * M_PI * p[1] * p[1] / 6.0; break;
    case DIST_DISCRETE: {
        double s1 = 0, s2 = 0;
        for (int i = 0; i < d->n; i++)
            s1 += d->w[i] * d->x[i];
        for (int i = 0; i < d->n; i++)
            s2 += d->w[i] * (d->x[i] - s1) * (d->x[i] - s1);
        m = s1;
        v = s2;
        break;
    }
    case DIST_HISTOGRAM: {
        double s1 = 0, s2 = 0;
        for (int i = 0; i < d->n; i++) {
            double a = d->x[i], b = d->x[i + 1];
            s1 += d->w[i] * 0.5 * (a + b);
            s2 += d->w[i] * (a * a + a * b + b * b) / 3.0;
        }
        m = s1;
        v = s2 - s1 * s1;
        if (v < 0)
            v = 0;
        break;
    }
    default: break;
    }
    *mean = m;
    *var = v;
}

double dist_mean(const dist_t *d)
{
    double m, v;
    s_moments2(d, &m, &v);
    return m;
}

double dist_sd(const dist_t *d)
{
    double m, v;
    s_moments2(d, &m, &v);
    return sqrt(v);
}

typedef struct {
    const dist_t *d;
    double mean, sd;
    int j;
} s_mom_ctx;

/* z^j at the normal score t: u = Phi(t), weighted by phi(t) */
static double s_mom_f(double t, void *vp)
{
    const s_mom_ctx *c = vp;
    double u = t < 0 ? gsl_cdf_ugaussian_P(t) : 1.0 - gsl_cdf_ugaussian_Q(t);
    double z = (dist_quantile(c->d, u) - c->mean) / c->sd;
    return gsl_pow_int(z, c->j) * gsl_ran_ugaussian_pdf(t);
}

/* standardized raw moments m[0..2n-1] of z = (x - mean) / sd */
static int s_std_moments(const dist_t *d, double mean, double sd, int nm, double *m, char *err,
                         size_t errlen)
{
    if (d->type == DIST_DISCRETE || d->type == DIST_HISTOGRAM) {
        for (int j = 0; j < nm; j++) {
            double s = 0;
            for (int i = 0; i < d->n; i++) {
                if (d->type == DIST_DISCRETE) {
                    s += d->w[i] * gsl_pow_int((d->x[i] - mean) / sd, j);
                } else { /* mean of z^j over the bin: (b^{j+1} - a^{j+1}) / ((j+1)(b - a)) */
                    double a = (d->x[i] - mean) / sd, b = (d->x[i + 1] - mean) / sd;
                    s += d->w[i] * (gsl_pow_int(b, j + 1) - gsl_pow_int(a, j + 1)) / ((j + 1) * (b - a));
                }
            }
            m[j] = s;
        }
        return TS_OK;
    }
    gsl_integration_workspace *w = gsl_integration_workspace_alloc(200);
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    int rc = TS_OK;
    if (!w) {
        gsl_set_error_handler(old);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    m[0] = 1.0;
    for (int j = 1; j < nm && rc == TS_OK; j++) {
        s_mom_ctx c = { d, mean, sd, j };
        gsl_function F = { s_mom_f, &c };
        double r, e;
        int st = gsl_integration_qagi(&F, 1e-9, 1e-9, 200, w, &r, &e);
        if ((st && st != GSL_EROUND) || !isfinite(r))
            rc = EINV("the moment of order %d of the %s law cannot be integrated (%s)", j,
                      dist_name(d->type), gsl_strerror(st));
        m[j] = r;
    }
    gsl_set_error_handler(old);
    gsl_integration_workspace_free(w);
    return rc;
}

int dist_gauss(const dist_t *d, int n, double *x, double *w, char *err, size_t errlen)
{
    double mean, var, sd, m[10], a[25], b[5], coef[6], z[10];
    int rc, sgn;
    if (n < 2 || n > 5)
        return EINV("Gauss levels need 2 to 5 points (got %d)", n);
    if (d->type == DIST_DISCRETE && d->n == n) {
        for (int i = 0; i < n; i++) {
            x[i] = d->x[i];
            w[i] = d->w[i];
        }
        return TS_OK;
    }
    if (d->type == DIST_DISCRETE && d->n < n)
        return EINV("a discrete law with %d values cannot give %d levels (use a %d-level column)",
                    d->n, n, d->n);
    s_moments2(d, &mean, &var);
    sd = sqrt(var);
    if (!(sd > 0))
        return EINV("the %s law has no spread, so no levels", dist_name(d->type));
    if ((rc = s_std_moments(d, mean, sd, 2 * n, m, err, errlen)))
        return rc;
    /* sum_k c_k m_{j+k} = -m_{j+n}, j = 0..n-1 */
    for (int j = 0; j < n; j++) {
        for (int k = 0; k < n; k++)
            a[j * n + k] = m[j + k];
        b[j] = -m[j + n];
    }
    gsl_matrix_view A = gsl_matrix_view_array(a, (size_t)n, (size_t)n);
    gsl_vector_view B = gsl_vector_view_array(b, (size_t)n);
    gsl_vector_view C = gsl_vector_view_array(coef, (size_t)n);
    gsl_permutation *perm = gsl_permutation_alloc((size_t)n);
    gsl_poly_complex_workspace *pw = gsl_poly_complex_workspace_alloc((size_t)n + 1);
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    rc = TS_OK;
    if (!perm || !pw) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
    } else if (gsl_linalg_LU_decomp(&A.matrix, perm, &sgn) ||
               fabs(gsl_linalg_LU_det(&A.matrix, sgn)) < 1e-12 ||
               gsl_linalg_LU_solve(&A.matrix, perm, &B.vector, &C.vector)) {
        rc = EINV("the %s law has too few support points for %d levels", dist_name(d->type), n);
    } else {
        coef[n] = 1.0;
        if (gsl_poly_complex_solve(coef, (size_t)n + 1, pw, z))
            rc = EINV("the %d-point Gauss rule of the %s law did not converge", n, dist_name(d->type));
    }
    gsl_set_error_handler(old);
    gsl_permutation_free(perm);
    if (pw)
        gsl_poly_complex_workspace_free(pw);
    if (rc)
        return rc;
    for (int i = 0; i < n; i++) {
        if (fabs(z[2 * i + 1]) > 1e-8 * (1.0 + fabs(z[2 * i])))
            return EINV("the %d-point Gauss rule of the %s law has complex nodes", n, dist_name(d->type));
        x[i] = z[2 * i];
    }
    for (int i = 1; i < n; i++) /* ascending */
        for (int j = i; j > 0 && x[j] < x[j - 1]; j--) {
            double t = x[j];
            x[j] = x[j - 1];
            x[j - 1] = t;
        }
    /* weights: Vandermonde sum_i w_i x_i^j = m_j */
    for (int j = 0; j < n; j++) {
        for (int i = 0; i < n; i++)
            a[j * n + i] = gsl_pow_int(x[i], j);
        b[j] = m[j];
    }
    A = gsl_matrix_view_array(a, (size_t)n, (size_t)n);
    B = gsl_vector_view_array(b, (size_t)n);
    gsl_vector_view W = gsl_vector_view_array(w, (size_t)n);
    perm = gsl_permutation_alloc((size_t)n);
    old = gsl_set_error_handler_off();
    if (!perm || gsl_linalg_LU_decomp(&A.matrix, perm, &sgn) ||
        gsl_linalg_LU_solve(&A.matrix, perm, &B.vector, &W.vector))
        rc = EINV("the %d-point Gauss weights of the %s law cannot be solved", n, dist_name(d->type));
    gsl_set_error_handler(old);
    gsl_permutation_free(perm);
    if (rc)
        return rc;
    for (int i = 0; i < n; i++) {
        if (!(w[i] > 0))
            return EINV("the %d-point Gauss rule of the %s law has a weight <= 0", n, dist_name(d->type));
        x[i] = mean + sd * x[i];
    }
    return TS_OK;
}
