/* welch.c - see welch.h. */
#include "num/welch.h"
#include "base/err.h"
#include "num/stats.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <gsl/gsl_cdf.h>

double welch_p_two_sided(double t, double dof)
{
    return 2.0 * gsl_cdf_tdist_Q(fabs(t), dof);
}

/* mean of x - origin and variance (stats_mean_var) */
static int s_meanvar(const double *x, size_t n, const char *which, double origin, double *m,
                     double *v, char *err, size_t errlen)
{
    if (n < 2)
        return ts_err(err, errlen, TS_EINVAL, "sample %s needs at least 2 values (got %zu)",
                      which, n);
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return ts_err(err, errlen, TS_EINVAL, "sample %s: value %zu is not finite", which,
                          i + 1);
    stats_mean_var(x, n, origin, m, v);
    if (isnan(*v))
        return ts_err(err, errlen, TS_EINVAL,
                      "sample %s: its values' deviations are too small to square in a double "
                      "(they underflow): give the response in other units (scaled up)",
                      which);
    return TS_OK;
}

/* Both means about one origin, A's first value: their difference keeps the
 * digits below the samples' common offset (the difference of the rounded
 * means lost them: 2^40 + k/8 gave t = -0.89355 for -0.894427). */
int welch_test(const double *a, size_t na, const double *b, size_t nb,
               welch_result *r, char *err, size_t errlen)
{
    double ma, va, mb, vb, origin = na > 0 && isfinite(a[0]) ? a[0] : 0;
    int rc;

    if ((rc = s_meanvar(a, na, "A", origin, &ma, &va, err, errlen)) ||
        (rc = s_meanvar(b, nb, "B", origin, &mb, &vb, err, errlen)) ||
        (rc = welch_test_summary(ma, va, na, mb, vb, nb, r, err, errlen)))
        return rc;
    r->mean_a = origin + ma;
    r->mean_b = origin + mb;
    return TS_OK;
}

int welch_test_summary(double mean_a, double var_a, size_t na, double mean_b,
                       double var_b, size_t nb, welch_result *r, char *err, size_t errlen)
{
    double qa, qb;

    memset(r, 0, sizeof *r);
    if (na < 2 || nb < 2)
        return ts_err(err, errlen, TS_EINVAL,
                      "Welch's test needs at least 2 values in each sample (got %zu and %zu)", na,
                      nb);
    if (!isfinite(mean_a) || !isfinite(mean_b) || !(var_a >= 0) || !(var_b >= 0) ||
        !isfinite(var_a) || !isfinite(var_b))
        return ts_err(err, errlen, TS_EINVAL, "Welch's test needs finite means and variances >= 0");
    if (var_a == 0 && var_b == 0)
        return ts_err(err, errlen, TS_EINVAL,
                      "both samples have zero variance: the t statistic is undefined");
    qa = var_a / (double)na;
    qb = var_b / (double)nb;
    r->na = na;
    r->nb = nb;
    r->mean_a = mean_a;
    r->mean_b = mean_b;
    r->sd_a = sqrt(var_a);
    r->sd_b = sqrt(var_b);
    r->se = sqrt(qa + qb);
    r->t = (mean_a - mean_b) / r->se;
    r->dof = (qa + qb) * (qa + qb) / (qa * qa / (double)(na - 1) + qb * qb / (double)(nb - 1));
    r->p = welch_p_two_sided(r->t, r->dof);
    r->alpha = 0.05;
    r->significant = r->p < r->alpha;
    /* p below 1e-4 in exponent form (as the ANOVA table's p), never "0.0000" */
    char ptxt[32];
    snprintf(ptxt, sizeof ptxt, r->p >= 1e-4 ? "%.4f" : "%.2e", r->p);
    snprintf(r->sentence, sizeof r->sentence,
             r->significant
                 ? "The means differ significantly at the 5 %% level (t = %.3f on %.1f degrees of "
                   "freedom, two-sided p = %s): the two samples do not estimate the same value."
                 : "The difference is not significant at the 5 %% level (t = %.3f on %.1f degrees "
                   "of freedom, two-sided p = %s): the samples are consistent with one value.",
             r->t, r->dof, ptxt);
    return TS_OK;
}

cJSON *welch_json(const welch_result *r, const char *name_a, const char *name_b,
                  const char *response)
{
    cJSON *o = cJSON_CreateObject();

    if (!o)
        return NULL;
    cJSON_AddStringToObject(o, "kind", "welch");
    if (response)
        cJSON_AddStringToObject(o, "response", response);
    cJSON_AddStringToObject(o, "a", name_a ? name_a : "A");
    cJSON_AddStringToObject(o, "b", name_b ? name_b : "B");
    cJSON_AddNumberToObject(o, "n_a", (double)r->na);
    cJSON_AddNumberToObject(o, "n_b", (double)r->nb);
    cJSON_AddNumberToObject(o, "mean_a", r->mean_a);
    cJSON_AddNumberToObject(o, "mean_b", r->mean_b);
    cJSON_AddNumberToObject(o, "sd_a", r->sd_a);
    cJSON_AddNumberToObject(o, "sd_b", r->sd_b);
    cJSON_AddNumberToObject(o, "se", r->se);
    cJSON_AddNumberToObject(o, "t", r->t);
    cJSON_AddNumberToObject(o, "dof", r->dof);
    cJSON_AddNumberToObject(o, "p", r->p);
    cJSON_AddNumberToObject(o, "alpha", r->alpha);
    cJSON_AddBoolToObject(o, "significant", r->significant);
    cJSON_AddStringToObject(o, "sentence", r->sentence);
    return o;
}
