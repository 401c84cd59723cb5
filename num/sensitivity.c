/* sensitivity.c - see sensitivity.h. */
#include "num/sensitivity.h"
#include "base/err.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>

static cJSON *s_num(double v)
{
    return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull();
}

cJSON *sens_oat_json(const char *const *names, const stats_acc *per_factor, size_t nf,
                     const stats_acc *all, const char *response, char *err, size_t errlen)
{
    double sum = 0;
    cJSON *o, *fa;

    if (nf < 1) {
        ts_err(err, errlen, TS_EINVAL, "one-at-a-time shares need at least one factor");
        return NULL;
    }
    for (size_t i = 0; i < nf; i++) {
        if (per_factor[i].n < 2) {
            ts_err(err, errlen, TS_EINVAL,
                   "factor '%s': its one-at-a-time run has %.0f value(s); it needs at least 2",
                   names[i], per_factor[i].n);
            return NULL;
        }
        sum += per_factor[i].m2;
    }
    for (size_t i = 0; i < nf; i++)
        if (!isfinite(per_factor[i].m2) || !isfinite(sum)) {
            if (isfinite(per_factor[i].m2))
                ts_err(err, errlen, TS_EINVAL,
                       "the sum of the one-at-a-time SS_T overflows a double: no shares; give "
                       "the response in other units (scaled down)");
            else
                ts_err(err, errlen, TS_EINVAL,
                       "the one-at-a-time SS_T of factor '%s' overflows a double (values up to "
                       "%.4g): no shares; give the response in other units (scaled down)",
                       names[i], fmax(fabs(per_factor[i].min), fabs(per_factor[i].max)));
            return NULL;
        }
    if (sum < STATS_SQ_MIN)
        for (size_t i = 0; i < nf; i++)
            if (per_factor[i].max > per_factor[i].min) {
                ts_err(err, errlen, TS_EINVAL,
                       "the one-at-a-time SS_T underflow a double (factor '%s' has values up to "
                       "%.4g that differ, but their squared deviations sum to %g): no shares; "
                       "give the response in other units (scaled up)",
                       names[i], fmax(fabs(per_factor[i].min), fabs(per_factor[i].max)), sum);
                return NULL;
            }
    if (!(sum > 0)) {
        ts_err(err, errlen, TS_EINVAL, "every one-at-a-time run has SS_T = 0: no shares");
        return NULL;
    }
    o = cJSON_CreateObject();
    if (!o) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        return NULL;
    }
    cJSON_AddStringToObject(o, "kind", "oat");
    if (response)
        cJSON_AddStringToObject(o, "response", response);
    fa = cJSON_AddArrayToObject(o, "factors");
    for (size_t i = 0; i < nf; i++) {
        cJSON *j = cJSON_CreateObject();
        cJSON_AddStringToObject(j, "name", names[i]);
        cJSON_AddNumberToObject(j, "n", per_factor[i].n);
        cJSON_AddNumberToObject(j, "ss_t", per_factor[i].m2);
        cJSON_AddNumberToObject(j, "pct", 100.0 * per_factor[i].m2 / sum);
        cJSON_AddItemToArray(fa, j);
    }
    cJSON_AddNumberToObject(o, "sum_ss_t", sum);
    if (all && all->n >= 2) {
        char buf[256];
        cJSON_AddNumberToObject(o, "all_at_once_ss_t", all->m2);
        cJSON_AddNumberToObject(o, "all_at_once_n", all->n);
        snprintf(buf, sizeof buf,
                 all->m2 < sum
                     ? "the one-at-a-time SS_T add up to %.6g, more than the %.6g of all factors "
                       "varied at once (ratio %.3f): the shares are not a decomposition of the "
                       "all-at-once variation (the report's remark, Sec. 4.3.1)"
                     : "the one-at-a-time SS_T add up to %.6g, not more than the %.6g of all "
                       "factors varied at once (ratio %.3f)",
                 sum, all->m2, sum / all->m2);
        cJSON_AddStringToObject(o, "remark", buf);
    }
    return o;
}

void sens_sobol_destroy(sens_sobol **sp)
{
    sens_sobol *s;

    if (!sp || !*sp)
        return;
    s = *sp;
    free(s->s1);
    free(s->st);
    free(s->s1_lo);
    free(s->s1_hi);
    free(s->st_lo);
    free(s->st_hi);
    free(s);
    *sp = NULL;
}

/* Indices from the rows idx[0..n) (a bootstrap resample or the identity).
 * The first-order sum uses yB - m, m the mean of yA and yB over the same
 * rows: Saltelli's (b) on centred outputs. Uncentred, the term
 * c (1/N) sum (yAB_i - yA) that a constant c adds has expectation 0 but a
 * standard deviation of order c sqrt(2 V ST_i / N) / V, which for the
 * latitude (c ~ 33.6 deg, V ~ 0.05) swamped the index (S1 of the density
 * -17.5 with N = 1000). Centred, every index is invariant under y + c. */
static void s_sobol_est(const double *yA, const double *yB, const double *yAB, size_t n,
                        size_t k, const size_t *idx, double *s1, double *st, double *vout)
{
    double m = 0, v = 0;

    for (size_t j = 0; j < n; j++) {
        size_t r = idx ? idx[j] : j;
        m += yA[r] + yB[r];
    }
    m /= 2.0 * (double)n;
    for (size_t j = 0; j < n; j++) {
        size_t r = idx ? idx[j] : j;
        v += (yA[r] - m) * (yA[r] - m) + (yB[r] - m) * (yB[r] - m);
    }
    v /= 2.0 * (double)n - 1.0;
    for (size_t i = 0; i < k; i++) {
        const double *yi = yAB + i * n;
        double a = 0, b = 0;
        for (size_t j = 0; j < n; j++) {
            size_t r = idx ? idx[j] : j;
            a += (yB[r] - m) * (yi[r] - yA[r]);
            b += (yA[r] - yi[r]) * (yA[r] - yi[r]);
        }
        s1[i] = v > 0 ? a / (double)n / v : NAN;
        st[i] = v > 0 ? b / (2.0 * (double)n) / v : NAN;
    }
    *vout = v;
}

int sens_sobol_compute(const double *yA, const double *yB, const double *yAB, size_t n,
                       size_t k, size_t nboot, unsigned long seed, double conf,
                       sens_sobol **out, char *err, size_t errlen)
{
    sens_sobol *s;
    int rc = TS_OK;

    *out = NULL;
    if (n < 2 || k < 1)
        return ts_err(err, errlen, TS_EINVAL,
                      "Sobol indices need N >= 2 base rows and k >= 1 factors (got N = %zu, k = %zu)",
                      n, k);
    if (!(conf > 0 && conf < 1))
        return ts_err(err, errlen, TS_EINVAL, "confidence must be in (0, 1) (got %g)", conf);
    for (size_t j = 0; j < n; j++)
        if (!isfinite(yA[j]) || !isfinite(yB[j]))
            return ts_err(err, errlen, TS_EINVAL, "Sobol base row %zu: a response is not finite",
                          j + 1);
    for (size_t j = 0; j < n * k; j++)
        if (!isfinite(yAB[j]))
            return ts_err(err, errlen, TS_EINVAL,
                          "Sobol mixed row %zu of factor %zu: the response is not finite",
                          j % n + 1, j / n + 1);
    /* The indices are ratios of sums of squares: responses past 2^400 or
     * below 2^-400 (whose squares overflow or underflow, V inf or 0) are
     * scaled by a power of 2 first, which is exact and leaves the indices
     * as they are; other responses keep their bits. */
    double ymax = 0, *zc = NULL;
    for (size_t j = 0; j < n; j++)
        ymax = fmax(ymax, fmax(fabs(yA[j]), fabs(yB[j])));
    for (size_t j = 0; j < n * k; j++)
        ymax = fmax(ymax, fabs(yAB[j]));
    int e = stats_scale_exp(ymax);
    if (e) {
        zc = malloc((n * (k + 2)) * sizeof *zc);
        if (!zc)
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
        for (size_t j = 0; j < n; j++) {
            zc[j] = ldexp(yA[j], -e);
            zc[n + j] = ldexp(yB[j], -e);
        }
        for (size_t j = 0; j < n * k; j++)
            zc[2 * n + j] = ldexp(yAB[j], -e);
        yA = zc;
        yB = zc + n;
        yAB = zc + 2 * n;
    }
    s = calloc(1, sizeof *s);
    if (!s) {
        free(zc);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    s->ymax = ymax;
    s->n = n;
    s->k = k;
    s->conf = conf;
    s->nboot = nboot;
    s->s1 = calloc(k, sizeof *s->s1);
    s->st = calloc(k, sizeof *s->st);
    s->s1_lo = calloc(k, sizeof *s->s1_lo);
    s->s1_hi = calloc(k, sizeof *s->s1_hi);
    s->st_lo = calloc(k, sizeof *s->st_lo);
    s->st_hi = calloc(k, sizeof *s->st_hi);
    if (!s->s1 || !s->st || !s->s1_lo || !s->s1_hi || !s->st_lo || !s->st_hi) {
        sens_sobol_destroy(&s);
        free(zc);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    s_sobol_est(yA, yB, yAB, n, k, NULL, s->s1, s->st, &s->var);
    if (!(s->var > 0)) {
        sens_sobol_destroy(&s);
        free(zc);
        return ts_err(err, errlen, TS_EINVAL,
                      "the response does not vary over the Sobol rows (V = 0): no indices");
    }
    if (e) { /* V of the response itself; NaN past a double (its why says so) */
        s->var = ldexp(s->var, 2 * e);
        if (!isfinite(s->var) || s->var < DBL_MIN)
            s->var = NAN;
    }
    for (size_t i = 0; i < k; i++)
        s->s1_lo[i] = s->s1_hi[i] = s->st_lo[i] = s->st_hi[i] = NAN;
    if (nboot >= 2) {
        size_t *idx = malloc(n * sizeof *idx);
        double *b1 = malloc(nboot * k * sizeof *b1), *bt = malloc(nboot * k * sizeof *bt);
        double *t1 = malloc(k * sizeof *t1), *tt = malloc(k * sizeof *tt);
        double *col = malloc(nboot * sizeof *col);
        gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
        if (!idx || !b1 || !bt || !t1 || !tt || !col || !g) {
            rc = ts_err(err, errlen, TS_ENOMEM, "out of memory in the bootstrap");
        } else {
            double v, lo = (1 - conf) / 2, hi = 1 - lo;
            gsl_rng_set(g, seed);
            for (size_t b = 0; b < nboot; b++) {
                for (size_t j = 0; j < n; j++)
                    idx[j] = (size_t)gsl_rng_uniform_int(g, n);
                s_sobol_est(yA, yB, yAB, n, k, idx, t1, tt, &v);
                /* indices of a resample without variance are NaN: left
                 * out of the percentiles, and counted */
                if (!(v > 0))
                    s->nboot_zero++;
                for (size_t i = 0; i < k; i++) {
                    b1[i * nboot + b] = t1[i];
                    bt[i * nboot + b] = tt[i];
                }
            }
            for (size_t i = 0; i < k; i++) {
                size_t m = 0;
                for (size_t b = 0; b < nboot; b++)
                    if (isfinite(b1[i * nboot + b]))
                        col[m++] = b1[i * nboot + b];
                if (m >= 2) {
                    gsl_sort(col, 1, m);
                    s->s1_lo[i] = stats_quantile7(col, m, lo);
                    s->s1_hi[i] = stats_quantile7(col, m, hi);
                }
                m = 0;
                for (size_t b = 0; b < nboot; b++)
                    if (isfinite(bt[i * nboot + b]))
                        col[m++] = bt[i * nboot + b];
                if (m >= 2) {
                    gsl_sort(col, 1, m);
                    s->st_lo[i] = stats_quantile7(col, m, lo);
                    s->st_hi[i] = stats_quantile7(col, m, hi);
                }
            }
        }
        if (g)
            gsl_rng_free(g);
        free(idx);
        free(b1);
        free(bt);
        free(t1);
        free(tt);
        free(col);
    }
    free(zc);
    if (rc) {
        sens_sobol_destroy(&s);
        return rc;
    }
    *out = s;
    return TS_OK;
}

cJSON *sens_sobol_json(const sens_sobol *s, const char *const *names, const char *response)
{
    cJSON *o = cJSON_CreateObject(), *fa;
    double sum1 = 0;

    if (!o)
        return NULL;
    cJSON_AddStringToObject(o, "kind", "sobol");
    if (response)
        cJSON_AddStringToObject(o, "response", response);
    cJSON_AddNumberToObject(o, "n", (double)s->n);
    cJSON_AddItemToObject(o, "var", s_num(s->var));
    if (!isfinite(s->var)) {
        char why[240];
        snprintf(why, sizeof why,
                 "V is past a double's range (responses up to %.4g: their squares %s); the "
                 "indices are right (taken on the response scaled by a power of 2); give the "
                 "response in other units (scaled %s) to see V",
                 s->ymax, s->ymax > 1 ? "overflow" : "underflow", s->ymax > 1 ? "down" : "up");
        cJSON_AddStringToObject(o, "var_why", why);
    }
    cJSON_AddNumberToObject(o, "conf", s->conf);
    cJSON_AddNumberToObject(o, "nboot", (double)s->nboot);
    if (s->nboot_zero)
        cJSON_AddNumberToObject(o, "nboot_zero", (double)s->nboot_zero);
    if (s->nboot >= 2 && s->nboot - s->nboot_zero < 2) {
        char why[200];
        snprintf(why, sizeof why, "the intervals cannot be estimated: %s of the %zu resamples had "
                 "zero variance (at least 2 with a variance are needed); use more rows",
                 s->nboot_zero == s->nboot ? "all" : "all but one", s->nboot);
        cJSON_AddStringToObject(o, "boot_why", why);
    }
    cJSON_AddStringToObject(o, "estimators", "first order: Saltelli 2010 (b), centred; total: Jansen 1999 (f)");
    fa = cJSON_AddArrayToObject(o, "factors");
    for (size_t i = 0; i < s->k; i++) {
        cJSON *j = cJSON_CreateObject();
        cJSON_AddStringToObject(j, "name", names ? names[i] : "?");
        cJSON_AddItemToObject(j, "s1", s_num(s->s1[i]));
        cJSON_AddItemToObject(j, "s1_lo", s_num(s->s1_lo[i]));
        cJSON_AddItemToObject(j, "s1_hi", s_num(s->s1_hi[i]));
        cJSON_AddItemToObject(j, "st", s_num(s->st[i]));
        cJSON_AddItemToObject(j, "st_lo", s_num(s->st_lo[i]));
        cJSON_AddItemToObject(j, "st_hi", s_num(s->st_hi[i]));
        cJSON_AddItemToArray(fa, j);
        sum1 += s->s1[i];
    }
    cJSON_AddItemToObject(o, "sum_s1", s_num(sum1));
    return o;
}

void sens_taylor_destroy(sens_taylor **tp)
{
    if (!tp || !*tp)
        return;
    free((*tp)->deriv);
    free((*tp)->contrib);
    free((*tp)->pct);
    free(*tp);
    *tp = NULL;
}

int sens_taylor_compute(double y0, const double *yp, const double *ym, const double *h,
                        const double *sigma, size_t k, sens_taylor **out, char *err,
                        size_t errlen)
{
    sens_taylor *t;

    *out = NULL;
    if (k < 1)
        return ts_err(err, errlen, TS_EINVAL, "a Taylor estimate needs at least one factor");
    if (!isfinite(y0))
        return ts_err(err, errlen, TS_EINVAL, "the nominal response is not finite");
    for (size_t i = 0; i < k; i++) {
        if (!isfinite(yp[i]) || !isfinite(ym[i]))
            return ts_err(err, errlen, TS_EINVAL,
                          "factor %zu: a perturbed response is not finite", i + 1);
        if (!(h[i] > 0) || !isfinite(h[i]))
            return ts_err(err, errlen, TS_EINVAL, "factor %zu: the step must be > 0 (got %g)",
                          i + 1, h[i]);
        if (!(sigma[i] >= 0) || !isfinite(sigma[i]))
            return ts_err(err, errlen, TS_EINVAL, "factor %zu: sigma must be >= 0 (got %g)",
                          i + 1, sigma[i]);
    }
    t = calloc(1, sizeof *t);
    if (!t)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    t->k = k;
    t->y0 = y0;
    t->deriv = calloc(k, sizeof *t->deriv);
    t->contrib = calloc(k, sizeof *t->contrib);
    t->pct = calloc(k, sizeof *t->pct);
    if (!t->deriv || !t->contrib || !t->pct) {
        sens_taylor_destroy(&t);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    for (size_t i = 0; i < k; i++) {
        t->deriv[i] = (yp[i] - ym[i]) / (2.0 * h[i]);
        t->contrib[i] = t->deriv[i] * t->deriv[i] * sigma[i] * sigma[i];
        t->var += t->contrib[i];
        if (t->deriv[i] != 0 && sigma[i] != 0 && t->contrib[i] < DBL_MIN)
            t->underflow = 1;
    }
    t->overflow = !isfinite(t->var);
    for (size_t i = 0; i < k; i++)
        t->pct[i] = t->var > 0 ? 100.0 * t->contrib[i] / t->var : NAN;
    t->sd = sqrt(t->var);
    *out = t;
    return TS_OK;
}

cJSON *sens_taylor_json(const sens_taylor *t, const char *const *names, const char *response)
{
    cJSON *o = cJSON_CreateObject(), *fa;

    if (!o)
        return NULL;
    cJSON_AddStringToObject(o, "kind", "taylor");
    if (response)
        cJSON_AddStringToObject(o, "response", response);
    cJSON_AddNumberToObject(o, "y0", t->y0);
    if (t->overflow || t->underflow) { /* var and sd are null (or lost digits) */
        cJSON_AddNullToObject(o, "var");
        cJSON_AddNullToObject(o, "sd");
    } else {
        cJSON_AddNumberToObject(o, "var", t->var);
        cJSON_AddNumberToObject(o, "sd", t->sd);
    }
    fa = cJSON_AddArrayToObject(o, "factors");
    for (size_t i = 0; i < t->k; i++) {
        cJSON *j = cJSON_CreateObject();
        cJSON_AddStringToObject(j, "name", names ? names[i] : "?");
        cJSON_AddNumberToObject(j, "deriv", t->deriv[i]);
        cJSON_AddItemToObject(j, "contrib", s_num(t->underflow ? NAN : t->contrib[i]));
        cJSON_AddItemToObject(j, "pct", s_num(t->overflow || t->underflow ? NAN : t->pct[i]));
        cJSON_AddItemToArray(fa, j);
    }
    if (t->overflow || t->underflow) {
        char why[240];
        snprintf(why, sizeof why,
                 "the terms (dF/dx s)^2 %s a double: the variance, sigma and shares are "
                 "unavailable; give the response in other units (scaled %s)",
                 t->overflow ? "overflow" : "underflow", t->overflow ? "down" : "up");
        cJSON_AddStringToObject(o, "why", why);
    } else if (!(t->var > 0))
        cJSON_AddStringToObject(o, "note",
                                "every first derivative is 0 at the nominal point: the first-order "
                                "Taylor estimate of the variance is 0 (Sec. 2.2.3 shows this for "
                                "the sum of squares)");
    return o;
}
