/* stats.c - see stats.h. */
#include "num/stats.h"
#include "base/err.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>

const double stats_pct_levels[STATS_NPCT] = { 0.135, 2.5, 50.0, 97.5, 99.865 };

const stats_area stats_lifesat_area = { 33.4, 33.8, -106.7, -106.55 };

void stats_acc_init(stats_acc *a)
{
    memset(a, 0, sizeof *a);
    a->min = INFINITY;
    a->max = -INFINITY;
}

void stats_acc_add_array(stats_acc *a, const double *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        stats_acc_add(a, x[i]);
}

void stats_acc_merge(stats_acc *a, const stats_acc *b)
{
    double n, d;

    a->nonfinite += b->nonfinite;
    if (b->n == 0)
        return;
    if (a->n == 0) {
        double nf = a->nonfinite;
        *a = *b;
        a->nonfinite = nf;
        return;
    }
    n = a->n + b->n;
    d = (b->shift - a->shift) + (b->mean - a->mean);
    a->m2 += b->m2 + d * d * (a->n * b->n / n);
    a->mean += d * (b->n / n);
    a->n = n;
    if (b->min < a->min)
        a->min = b->min;
    if (b->max > a->max)
        a->max = b->max;
}

void stats_acc_summary(const stats_acc *a, stats_summary *s)
{
    memset(s, 0, sizeof *s);
    s->n = (size_t)a->n;
    s->nonfinite = (size_t)a->nonfinite;
    s->mean = a->n > 0 ? a->shift + a->mean : NAN;
    s->min = a->n > 0 ? a->min : NAN;
    s->max = a->n > 0 ? a->max : NAN;
    s->ss = a->m2;
    s->sum = a->n > 0 ? s->mean * a->n : 0;
    s->sumsq = a->n > 0 ? a->m2 + a->n * s->mean * s->mean : 0;
    if (a->n >= 2) {
        s->var = a->m2 / (a->n - 1);
        s->sd = sqrt(s->var);
        s->se_mean = s->sd / sqrt(a->n);
        s->se_sd = s->sd / sqrt(2.0 * (a->n - 1));
    } else {
        s->var = s->sd = s->se_mean = s->se_sd = NAN;
    }
    if (a->n >= 2 && a->max > a->min && a->m2 < STATS_SQ_MIN) {
        s->underflow = 1;
        s->var = s->sd = s->se_mean = s->se_sd = s->ss = NAN;
    }
    if (a->n > 0 && (a->min != 0 || a->max != 0) && s->sumsq < STATS_SQ_MIN) {
        s->underflow = 1;
        s->sumsq = NAN;
    }
    for (int k = 0; k < 3; k++) {
        s->lo[k] = s->mean - (k + 1) * s->sd;
        s->hi[k] = s->mean + (k + 1) * s->sd;
    }
}

double stats_report_biased_var(const double *x, size_t n)
{
    /* Appendix A (STATISTICS): MEAN_n = MEAN_{n-1} + (x - MEAN_{n-1})/n,
     * VAR = (VAR*(n-2) + (x - MEAN_n)^2)/(n-1) for n >= 2. */
    double mean = 0, var = 0;

    for (size_t i = 0; i < n; i++) {
        double k = (double)(i + 1);
        mean += (x[i] - mean) / k;
        if (i >= 1)
            var = (var * (k - 2) + (x[i] - mean) * (x[i] - mean)) / (k - 1);
    }
    return n >= 2 ? var : NAN;
}

void stats_mean_var(const double *x, size_t n, double origin, double *mean, double *var)
{
    double m = 0, c = 0, ss = 0;

    for (size_t i = 0; i < n; i++)
        m += x[i] - origin;
    if (isinf(m)) { /* finite values whose sum overflows: no mean, no variance */
        if (mean)
            *mean = m;
        if (var)
            *var = n >= 2 ? INFINITY : NAN;
        return;
    }
    m /= (double)n;
    for (size_t i = 0; i < n; i++)
        c += (x[i] - origin) - m;
    m += c / (double)n;
    c = 0;
    for (size_t i = 0; i < n; i++)
        c += (x[i] - origin) - m;
    c /= (double)n;
    for (size_t i = 0; i < n; i++) {
        double d = ((x[i] - origin) - m) - c;
        ss += d * d;
    }
    if (mean)
        *mean = n ? m + c : NAN;
    if (var) {
        *var = n >= 2 ? ss / (double)(n - 1) : NAN;
        if (n >= 2 && ss < STATS_SQ_MIN) /* underflow, unless the values are equal */
            for (size_t i = 1; i < n; i++)
                if (x[i] != x[0]) {
                    *var = NAN;
                    break;
                }
    }
}

int stats_percentiles_sorted(const double *sorted, size_t n, const double *p,
                             size_t np, double *out, char *err, size_t errlen)
{
    if (n == 0)
        return ts_err(err, errlen, TS_EINVAL, "percentiles need at least one value");
    for (size_t i = 1; i < n; i++)
        if (!(sorted[i - 1] <= sorted[i]))
            return ts_err(err, errlen, TS_EINVAL,
                          "percentiles need finite values in ascending order (value %zu is out of order)",
                          i + 1);
    for (size_t j = 0; j < np; j++) {
        if (!(p[j] >= 0 && p[j] <= 1))
            return ts_err(err, errlen, TS_EINVAL,
                          "a percentile fraction must be in [0, 1] (got %g)", p[j]);
        out[j] = stats_quantile7(sorted, n, p[j]);
    }
    return TS_OK;
}

int stats_percentiles(double *x, size_t n, const double *p, size_t np,
                      double *out, char *err, size_t errlen)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return ts_err(err, errlen, TS_EINVAL,
                          "percentiles need finite values (value %zu is %g)", i + 1, x[i]);
    gsl_sort(x, 1, n);
    return stats_percentiles_sorted(x, n, p, np, out, err, errlen);
}

/* A number, or null when it is not finite ("unavailable"). */
static cJSON *s_num(double v)
{
    return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull();
}

static void s_add(cJSON *o, const char *k, double v)
{
    cJSON_AddItemToObject(o, k, s_num(v));
}

cJSON *stats_summary_json(const char *name, const stats_summary *s, const double *pct)
{
    cJSON *o = cJSON_CreateObject();
    cJSON *iv;

    if (!o)
        return NULL;
    cJSON_AddStringToObject(o, "kind", "stats");
    if (name)
        cJSON_AddStringToObject(o, "name", name);
    cJSON_AddNumberToObject(o, "n", (double)s->n);
    s_add(o, "mean", s->mean);
    s_add(o, "sd", s->sd);
    s_add(o, "var", s->var);
    s_add(o, "min", s->min);
    s_add(o, "max", s->max);
    s_add(o, "sum", s->sum);
    s_add(o, "sumsq", s->sumsq);
    s_add(o, "ss", s->ss);
    s_add(o, "se_mean", s->se_mean);
    s_add(o, "se_sd", s->se_sd);
    iv = cJSON_AddArrayToObject(o, "intervals");
    for (int k = 0; k < 3 && iv; k++) {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddNumberToObject(e, "k", k + 1);
        s_add(e, "lo", s->lo[k]);
        s_add(e, "hi", s->hi[k]);
        cJSON_AddItemToArray(iv, e);
    }
    if (s->nonfinite)
        cJSON_AddNumberToObject(o, "nonfinite", (double)s->nonfinite);
    if (s->underflow) {
        char why[240];
        snprintf(why, sizeof why,
                 "values up to %.4g (spread %.4g) are too small for a double in the sums of "
                 "squares: their squares underflow, so %s unavailable; give the response in "
                 "other units (scaled up)",
                 fmax(fabs(s->min), fabs(s->max)), s->max - s->min,
                 isfinite(s->var) || s->n < 2 ? "the sum of squares is"
                                              : "the variance, sd, ssTot and sums of squares are");
        cJSON_AddStringToObject(o, "why", why);
    }
    /* the values are finite, so a figure that is not is an overflow */
    else if (s->n > 0 && (!isfinite(s->mean) || !isfinite(s->sum) || !isfinite(s->sumsq) ||
                     !isfinite(s->ss) || (s->n >= 2 && !isfinite(s->var)))) {
        /* name only the figures that are null: the mean of values of
         * 1e200 is there when their sum of squares is not */
        const char *part[5];
        int np = 0;
        char list[120] = "", why[240];
        if (!isfinite(s->mean))
            part[np++] = "the mean";
        if (s->n >= 2 && !isfinite(s->var))
            part[np++] = "the variance (and sd)";
        if (!isfinite(s->ss))
            part[np++] = "ssTot";
        if (!isfinite(s->sum))
            part[np++] = "the sum";
        if (!isfinite(s->sumsq))
            part[np++] = "the sum of squares";
        for (int k = 0; k < np; k++)
            snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s",
                     k == 0 ? "" : k == np - 1 ? " and " : ", ", part[k]);
        snprintf(why, sizeof why,
                 "values up to %.4g overflow a double in the sums: %s %s unavailable; give the "
                 "response in other units (scaled down)",
                 fmax(fabs(s->min), fabs(s->max)), list, np > 1 ? "are" : "is");
        cJSON_AddStringToObject(o, "why", why);
    }
    if (pct) {
        cJSON *pa = cJSON_AddArrayToObject(o, "percentiles");
        for (int j = 0; j < STATS_NPCT && pa; j++) {
            cJSON *e = cJSON_CreateObject();
            cJSON_AddNumberToObject(e, "p", stats_pct_levels[j]);
            s_add(e, "value", pct[j]);
            cJSON_AddItemToArray(pa, e);
        }
    }
    return o;
}

/* --- footprint --------------------------------------------------------- */

void stats_foot_init(stats_foot *f, double target_lat_deg, double target_lon_deg)
{
    memset(f, 0, sizeof *f);
    f->target_lat = target_lat_deg;
    f->target_lon = target_lon_deg;
    /* the first product of stats_foot_add's x, rounded as there */
    f->east_km = STATS_R0_M / 1000.0 * cos(target_lat_deg * (M_PI / 180.0));
    stats_acc_init(&f->miss);
}

void stats_foot_add(stats_foot *f, double lat_deg, double lon_deg)
{
    const double rad = M_PI / 180.0, km = STATS_R0_M / 1000.0;
    double x, y, dx, dy;

    if (!isfinite(lat_deg) || !isfinite(lon_deg))
        return;
    x = f->east_km * (lon_deg - f->target_lon) * rad; /* km cos(lat0) dlon, left to right */
    y = km * (lat_deg - f->target_lat) * rad;
    f->n += 1;
    dx = x - f->mx;
    dy = y - f->my;
    f->mx += dx / f->n;
    f->my += dy / f->n;
    f->cxx += dx * (x - f->mx);
    f->cyy += dy * (y - f->my);
    f->cxy += dx * (y - f->my);
    stats_acc_add(&f->miss, hypot(x, y));
}

int stats_foot_merge(stats_foot *f, const stats_foot *g, char *err, size_t errlen)
{
    double n, dx, dy, w;

    if (f->target_lat != g->target_lat || f->target_lon != g->target_lon)
        return ts_err(err, errlen, TS_EINVAL,
                      "footprints with different targets cannot be merged");
    if (g->n == 0)
        return TS_OK;
    n = f->n + g->n;
    dx = g->mx - f->mx;
    dy = g->my - f->my;
    w = f->n * g->n / n;
    f->cxx += g->cxx + dx * dx * w;
    f->cyy += g->cyy + dy * dy * w;
    f->cxy += g->cxy + dx * dy * w;
    f->mx += dx * g->n / n;
    f->my += dy * g->n / n;
    f->n = n;
    stats_acc_merge(&f->miss, &g->miss);
    return TS_OK;
}

int stats_foot_summarize(const stats_foot *f, stats_foot_summary *s, char *err, size_t errlen)
{
    double a, b, c, tr, det, disc, l1, l2;

    memset(s, 0, sizeof *s);
    if (f->n < 2)
        return ts_err(err, errlen, TS_EINVAL,
                      "a footprint needs at least 2 landing points (got %.0f)", f->n);
    s->n = (size_t)f->n;
    s->mean_east_km = f->mx;
    s->mean_north_km = f->my;
    a = f->cxx / (f->n - 1);
    b = f->cxy / (f->n - 1);
    c = f->cyy / (f->n - 1);
    s->cov[0][0] = a;
    s->cov[0][1] = s->cov[1][0] = b;
    s->cov[1][1] = c;
    s->sd_east_km = sqrt(a);
    s->sd_north_km = sqrt(c);
    s->corr = (a > 0 && c > 0) ? b / sqrt(a * c) : NAN;
    /* eigenvalues of the symmetric 2x2 covariance */
    tr = a + c;
    det = a * c - b * b;
    disc = sqrt(fmax(0.0, 0.25 * (a - c) * (a - c) + b * b));
    l1 = 0.5 * tr + disc;
    l2 = fmax(0.0, det / (l1 > 0 ? l1 : 1)); /* stable smaller root */
    if (l1 <= 0)
        l2 = 0;
    s->ell_a_km = 3.0 * sqrt(fmax(0.0, l1));
    s->ell_b_km = 3.0 * sqrt(l2);
    s->ell_angle_deg = 0.5 * atan2(2.0 * b, a - c) * 180.0 / M_PI;
    s->ell_coverage = 1.0 - exp(-4.5);
    if (!isfinite(a) || !isfinite(b) || !isfinite(c)) /* overflow: no ellipse either */
        s->ell_a_km = s->ell_b_km = s->ell_angle_deg = NAN;
    stats_acc_summary(&f->miss, &s->miss);
    return TS_OK;
}

cJSON *stats_foot_json(const stats_foot *f, const stats_foot_summary *s)
{
    cJSON *o = cJSON_CreateObject(), *m, *c, *e;

    if (!o)
        return NULL;
    cJSON_AddStringToObject(o, "kind", "footprint");
    cJSON_AddNumberToObject(o, "n", (double)s->n);
    cJSON_AddNumberToObject(o, "target_lat", f->target_lat);
    cJSON_AddNumberToObject(o, "target_lon", f->target_lon);
    s_add(o, "mean_east_km", s->mean_east_km);
    s_add(o, "mean_north_km", s->mean_north_km);
    s_add(o, "sd_east_km", s->sd_east_km);
    s_add(o, "sd_north_km", s->sd_north_km);
    s_add(o, "corr", s->corr);
    c = cJSON_AddArrayToObject(o, "cov_km2");
    for (int i = 0; i < 2 && c; i++) {
        cJSON *row = cJSON_CreateArray();
        cJSON_AddItemToArray(row, s_num(s->cov[i][0]));
        cJSON_AddItemToArray(row, s_num(s->cov[i][1]));
        cJSON_AddItemToArray(c, row);
    }
    e = cJSON_AddObjectToObject(o, "ellipse_3sigma");
    if (e) {
        s_add(e, "a_km", s->ell_a_km);
        s_add(e, "b_km", s->ell_b_km);
        s_add(e, "angle_deg", s->ell_angle_deg);
        s_add(e, "coverage", s->ell_coverage);
    }
    if (!isfinite(s->mean_east_km) || !isfinite(s->mean_north_km) || !isfinite(s->cov[0][0]) ||
        !isfinite(s->cov[0][1]) || !isfinite(s->cov[1][1])) {
        char why[240];
        snprintf(why, sizeof why,
                 "landing points up to %.4g km from the target overflow a double in the footprint's "
                 "sums: the figures shown - are unavailable; a latitude or longitude that far off "
                 "is no landing point (check that the model's outputs are degrees)",
                 s->miss.max);
        cJSON_AddStringToObject(o, "why", why);
    }
    m = stats_summary_json("miss_km", &s->miss, NULL);
    if (m)
        cJSON_AddItemToObject(o, "miss", m);
    return o;
}

/* --- reliability ------------------------------------------------------- */

int stats_area_contains(const stats_area *a, double lat_deg, double lon_deg)
{
    return lat_deg >= a->lat_min && lat_deg <= a->lat_max && lon_deg >= a->lon_min &&
           lon_deg <= a->lon_max;
}

/* The q quantile of the Beta(a, b) distribution by bisection on GSL's
 * CDF. Not gsl_cdf_beta_Pinv: its Newton refinement fails to converge for
 * many ordinary cases (k = 2027 of n = 10 000 at 97.5 %), and GSL's default
 * error handler then aborts the process. The CDF is monotone, so halving
 * [0, 1] until the bracket stops shrinking is exact to the last bit. */
static double s_beta_quantile(double q, double a, double b)
{
    double lo = 0.0, hi = 1.0;

    for (int i = 0; i < 200; i++) {
        double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi)
            break;
        if (gsl_cdf_beta_P(mid, a, b) < q)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

int stats_clopper_pearson(size_t k, size_t n, double conf, double *lo, double *hi,
                          char *err, size_t errlen)
{
    double alpha;

    if (n == 0)
        return ts_err(err, errlen, TS_EINVAL, "a Clopper-Pearson interval needs n >= 1 trials");
    if (k > n)
        return ts_err(err, errlen, TS_EINVAL,
                      "successes (%zu) cannot exceed trials (%zu)", k, n);
    if (!(conf > 0 && conf < 1))
        return ts_err(err, errlen, TS_EINVAL, "confidence must be in (0, 1) (got %g)", conf);
    alpha = 1.0 - conf;
    *lo = k == 0 ? 0.0 : s_beta_quantile(alpha / 2, (double)k, (double)(n - k + 1));
    *hi = k == n ? 1.0 : s_beta_quantile(1 - alpha / 2, (double)(k + 1), (double)(n - k));
    return TS_OK;
}

int stats_reliability_compute(size_t inside, size_t n, double conf, double required,
                              stats_reliability *r, char *err, size_t errlen)
{
    int rc;

    memset(r, 0, sizeof *r);
    if (!(required > 0 && required <= 1))
        return ts_err(err, errlen, TS_EINVAL,
                      "the required reliability must be in (0, 1] (got %g)", required);
    rc = stats_clopper_pearson(inside, n, conf, &r->lo, &r->hi, err, errlen);
    if (rc)
        return rc;
    r->n = n;
    r->inside = inside;
    r->fraction = (double)inside / (double)n;
    r->conf = conf;
    r->required = required;
    r->point_meets = r->fraction >= required;
    r->demonstrated = r->lo >= required;
    return TS_OK;
}

cJSON *stats_reliability_json(const stats_reliability *r, const stats_area *a)
{
    cJSON *o = cJSON_CreateObject();

    if (!o)
        return NULL;
    cJSON_AddStringToObject(o, "kind", "reliability");
    cJSON_AddNumberToObject(o, "n", (double)r->n);
    cJSON_AddNumberToObject(o, "inside", (double)r->inside);
    cJSON_AddNumberToObject(o, "fraction", r->fraction);
    cJSON_AddNumberToObject(o, "conf", r->conf);
    cJSON_AddNumberToObject(o, "lo", r->lo);
    cJSON_AddNumberToObject(o, "hi", r->hi);
    cJSON_AddNumberToObject(o, "required", r->required);
    cJSON_AddBoolToObject(o, "point_meets", r->point_meets);
    cJSON_AddBoolToObject(o, "demonstrated", r->demonstrated);
    if (a) {
        cJSON *ar = cJSON_AddObjectToObject(o, "area");
        cJSON_AddNumberToObject(ar, "lat_min", a->lat_min);
        cJSON_AddNumberToObject(ar, "lat_max", a->lat_max);
        cJSON_AddNumberToObject(ar, "lon_min", a->lon_min);
        cJSON_AddNumberToObject(ar, "lon_max", a->lon_max);
    }
    return o;
}
