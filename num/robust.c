/* robust.c - see robust.h. The level means of every characteristic come
 * from anova_compute (which also checks the inner design), so the
 * response tables and the ANOVA of Table 4.14 cannot disagree. */
#include "num/robust.h"
#include "base/err.h"
#include "num/stats.h"

#include <gsl/gsl_cdf.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void s_table_free(robust_table *t)
{
    free(t->level_mean);
    free(t->nlevels);
    free(t->delta);
    free(t->rank);
    free(t->best);
    anova_destroy(&t->anova);
}

void robust_destroy(robust_result **rp)
{
    robust_result *r;

    if (!rp || !*rp)
        return;
    r = *rp;
    if (r->tables)
        for (size_t c = 0; c < r->nchar; c++)
            s_table_free(&r->tables[c]);
    free(r->tables);
    free(r->factor);
    free(r->level);
    free(r->n);
    free(r->mean);
    free(r->sd);
    free(r->sn);
    free(r->sn_label);
    free(r);
    *rp = NULL;
}

/* Fill table t from the characteristic's values v[nrows]. */
static int s_table(robust_result *r, const robust_input *in, const anova_factor *afac,
                   robust_table *t, const double *v, char *err, size_t errlen)
{
    size_t nf = r->nfactors;
    int rc;

    t->level_mean = calloc(nf * ANOVA_MAXLEVELS + 1, sizeof *t->level_mean);
    t->nlevels = calloc(nf + 1, sizeof *t->nlevels);
    t->delta = calloc(nf + 1, sizeof *t->delta);
    t->rank = calloc(nf + 1, sizeof *t->rank);
    t->best = calloc(nf + 1, sizeof *t->best);
    if (!t->level_mean || !t->nlevels || !t->delta || !t->rank || !t->best)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory in the response tables");
    for (size_t i = 0; i < r->nrows; i++) {
        if (!isfinite(v[i])) {
            /* an SN ratio is unbounded (a sigma of 0, every value on the
             * target), overflows or underflows; a mean can only overflow,
             * a sigma overflow (inf) or underflow (NaN: the values differ
             * but their squared deviations round below STATS_SQ_MIN) */
            int sn = strcmp(t->name, "mean") != 0 && strcmp(t->name, "sd") != 0;
            t->available = 0;
            if (sn)
                snprintf(t->why, sizeof t->why,
                         "%s is unbounded in inner row %zu (a sigma of 0 or all values on "
                         "target), or its values overflow or underflow a double there",
                         t->name, i + 1);
            else if (isnan(v[i]))
                snprintf(t->why, sizeof t->why,
                         "%s of inner row %zu underflows a double (its values' deviations are "
                         "too small to square): give the response in other units (scaled up)",
                         t->name, i + 1);
            else
                snprintf(t->why, sizeof t->why,
                         "%s of inner row %zu overflows a double (its values are too large): give "
                         "the response in other units (scaled down)",
                         t->name, i + 1);
            return TS_OK;
        }
    }
    rc = anova_compute(v, r->nrows, afac, nf + in->ninter, &in->anova, &t->anova, t->anova_err,
                       sizeof t->anova_err);
    if (rc) {
        /* the design was checked with the means; a failure here is the data */
        t->available = 0;
        snprintf(t->why, sizeof t->why, "%s", t->anova_err);
        return TS_OK;
    }
    t->available = 1;
    t->grand = t->anova->mean;
    for (size_t a = 0; a < nf; a++) {
        const anova_row *w = &t->anova->rows[a];
        double lo = INFINITY, hi = -INFINITY, bestd = INFINITY;
        t->nlevels[a] = w->nlevels;
        for (int l = 0; l < w->nlevels; l++) {
            double m = w->level_mean[l];
            t->level_mean[a * ANOVA_MAXLEVELS + (size_t)l] = m;
            if (m < lo)
                lo = m;
            if (m > hi)
                hi = m;
        }
        t->delta[a] = hi - lo;
        t->best[a] = 0;
        /* every level's mean the same: no level is better than another */
        if (hi == lo && t->goal != 2) {
            t->best[a] = ROBUST_TIE;
            continue;
        }
        for (int l = 0; l < w->nlevels; l++) {
            double m = w->level_mean[l];
            if (t->goal == 1 && m == hi && !t->best[a])
                t->best[a] = l + 1;
            else if (t->goal == -1 && m == lo && !t->best[a])
                t->best[a] = l + 1;
            else if (t->goal == 0 && fabs(m - r->target) < bestd) {
                bestd = fabs(m - r->target);
                t->best[a] = l + 1;
            }
        }
    }
    for (size_t a = 0; a < nf; a++) {
        int rank = 1;
        for (size_t b = 0; b < nf; b++)
            if (t->delta[b] > t->delta[a] || (t->delta[b] == t->delta[a] && b < a))
                rank++;
        t->rank[a] = rank;
    }
    return TS_OK;
}

void robust_row(const double *y, size_t n, const sn_spec *sn, size_t nsn, double *mean,
                double *sd, double *snv)
{
    double var;
    stats_mean_var(y, n, 0, mean, &var);
    *sd = sqrt(var);
    for (size_t s = 0; s < nsn; s++) {
        double x;
        snv[s] = sn_compute(&sn[s], y, n, &x, NULL, 0) == TS_OK ? x : NAN;
    }
}

int robust_compute(const robust_input *in, robust_result **out, char *err, size_t errlen)
{
    robust_result *r;
    double *v = NULL;
    anova_factor *afac = NULL;
    int rc = TS_ENOMEM;
    size_t nr = in->nrows, nf = in->nfactors;

    *out = NULL;
    if (nr < 2 || nf < 1)
        return ts_err(err, errlen, TS_EINVAL,
                      "a robust-design analysis needs at least 2 inner rows and 1 control factor");
    r = calloc(1, sizeof *r);
    if (!r)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    r->nrows = nr;
    r->nfactors = nf;
    r->nsn = in->nsn;
    r->nchar = 2 + in->nsn;
    r->target = in->target;
    r->factor = calloc(nf, sizeof *r->factor);
    r->level = calloc(nr * nf, sizeof *r->level);
    r->n = calloc(nr, sizeof *r->n);
    r->mean = calloc(nr, sizeof *r->mean);
    r->sd = calloc(nr, sizeof *r->sd);
    r->sn = calloc(nr * (in->nsn + 1), sizeof *r->sn);
    r->sn_label = calloc(in->nsn + 1, sizeof *r->sn_label);
    r->tables = calloc(r->nchar, sizeof *r->tables);
    /* the ANOVA's rows: the factors, then the interactions */
    afac = calloc(nf + in->ninter, sizeof *afac);
    v = calloc(nr, sizeof *v);
    if (!r->factor || !r->level || !r->n || !r->mean || !r->sd || !r->sn || !r->sn_label ||
        !r->tables || !afac || !v) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory in the robust analysis");
        goto fail;
    }
    for (size_t a = 0; a < nf; a++)
        snprintf(r->factor[a], sizeof r->factor[a], "%s", in->factors[a].name ? in->factors[a].name : "");
    memcpy(afac, in->factors, nf * sizeof *afac);
    if (in->ninter)
        memcpy(afac + nf, in->inter, in->ninter * sizeof *afac);
    for (size_t s = 0; s < in->nsn; s++)
        sn_label(&in->sn[s], r->sn_label[s], sizeof r->sn_label[s]);

    for (size_t i = 0; i < nr; i++) {
        size_t n = in->y ? in->ny[i] : in->row_n[i];
        if (n < 2) {
            rc = ts_err(err, errlen, TS_EINVAL,
                        "inner row %zu has %zu value(s); mean and sigma need at least 2", i + 1, n);
            goto fail;
        }
        r->n[i] = n;
        if (in->y) {
            const double *y = in->y[i];
            for (size_t j = 0; j < n; j++)
                if (!isfinite(y[j])) {
                    rc = ts_err(err, errlen, TS_EINVAL, "inner row %zu, value %zu is not finite",
                                i + 1, j + 1);
                    goto fail;
                }
            robust_row(y, n, in->sn, in->nsn, &r->mean[i], &r->sd[i], r->sn + i * in->nsn);
        } else {
            r->mean[i] = in->row_mean[i];
            r->sd[i] = in->row_sd[i];
            if (in->nsn)
                memcpy(r->sn + i * in->nsn, in->row_sn + i * in->nsn, in->nsn * sizeof *r->sn);
        }
        for (size_t a = 0; a < nf; a++)
            r->level[i * nf + a] = in->factors[a].level[i];
    }

    /* the design check, on a response of zeros: the data's own troubles
     * (means that overflow) belong to each characteristic's table, which
     * says why it is unavailable, not to the whole analysis */
    {
        anova_result *probe = NULL;
        double *zero = calloc(nr, sizeof *zero);
        rc = zero ? anova_compute(zero, nr, afac, nf + in->ninter, &in->anova, &probe, err, errlen)
                  : ts_err(err, errlen, TS_ENOMEM, "out of memory");
        free(zero);
        anova_destroy(&probe);
        if (rc)
            goto fail;
    }
    for (size_t c = 0; c < r->nchar; c++) {
        robust_table *t = &r->tables[c];
        if (c == 0) {
            snprintf(t->name, sizeof t->name, "mean");
            t->goal = isfinite(in->target) ? 0 : 2;
            memcpy(v, r->mean, nr * sizeof *v);
        } else if (c == 1) {
            snprintf(t->name, sizeof t->name, "sd");
            t->goal = -1;
            memcpy(v, r->sd, nr * sizeof *v);
        } else {
            size_t s = c - 2;
            snprintf(t->name, sizeof t->name, "%s", r->sn_label[s]);
            t->goal = 1;
            for (size_t i = 0; i < nr; i++)
                v[i] = r->sn[i * in->nsn + s];
        }
        rc = s_table(r, in, afac, t, v, err, errlen);
        if (rc)
            goto fail;
        if (!t->available && !t->why[0])
            snprintf(t->why, sizeof t->why,
                     "%s is unbounded in some inner row (a sigma of 0 or all values on target)",
                     t->name);
    }
    free(v);
    free(afac);
    *out = r;
    return TS_OK;
fail:
    free(v);
    free(afac);
    robust_destroy(&r);
    return rc;
}

int robust_predict(const robust_result *r, size_t c, const int *levels, double *out,
                   char *err, size_t errlen)
{
    const robust_table *t;
    double p;

    if (c >= r->nchar)
        return ts_err(err, errlen, TS_EINVAL, "no characteristic %zu", c);
    t = &r->tables[c];
    if (!t->available)
        return ts_err(err, errlen, TS_EINVAL, "%s is unavailable: %s", t->name, t->why);
    p = t->grand;
    for (size_t a = 0; a < r->nfactors; a++) {
        if (levels[a] < 1 || levels[a] > t->nlevels[a])
            return ts_err(err, errlen, TS_EINVAL, "factor '%s' has levels 1..%d (got %d)",
                          r->factor[a], t->nlevels[a], levels[a]);
        p += t->level_mean[a * ANOVA_MAXLEVELS + (size_t)(levels[a] - 1)] - t->grand;
    }
    *out = p;
    return TS_OK;
}

static cJSON *s_num(double v)
{
    return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull();
}

int robust_predict_ci(const robust_result *r, size_t c, const int *levels, double *pred,
                      double *half, double *conf, char *err, size_t errlen)
{
    const robust_table *t;
    int rc = robust_predict(r, c, levels, pred, err, errlen), dof = 0;
    double neff;
    *half = *conf = NAN;
    if (rc)
        return rc;
    t = &r->tables[c];
    if (!t->anova)
        return ts_err(err, errlen, TS_EINVAL, "the interval cannot be estimated: the ANOVA of %s "
                      "is unavailable (%s)", t->name, t->anova_err);
    if (t->anova->e_dof <= 0 || !isfinite(t->anova->e_v))
        return ts_err(err, errlen, TS_EINVAL, "the interval cannot be estimated: the ANOVA of %s "
                      "has no error degrees of freedom (pool factors)", t->name);
    /* an interval of width 0 would claim a certainty the data do not give */
    if (!(t->anova->e_v > 0))
        return ts_err(err, errlen, TS_EINVAL, "the interval cannot be estimated: the error "
                      "variance of the ANOVA of %s is 0 (the factors' main effects fit every "
                      "inner row exactly)", t->name);
    for (size_t a = 0; a < r->nfactors; a++)
        dof += t->nlevels[a] - 1;
    neff = (double)r->nrows / (1.0 + dof);
    *conf = 1.0 - t->anova->alpha;
    *half = sqrt(gsl_cdf_fdist_Pinv(*conf, 1.0, t->anova->e_dof) * t->anova->e_v / neff);
    return TS_OK;
}

/* the warning for a negative predicted sigma, or none */
static void s_sd_warning(cJSON *o, const robust_result *r, size_t c, double p)
{
    char msg[256];
    cJSON *w;
    if (c != 1 || !(p < 0))
        return;
    snprintf(msg, sizeof msg, "the additive model predicts a negative sigma (%.4g) at these "
             "levels: the factors' effects on sigma are not additive there; trust the rows "
             "flown, or the SN ratio, rather than this sigma", p);
    (void)r;
    if (!(w = cJSON_GetObjectItemCaseSensitive(o, "warnings")))
        w = cJSON_AddArrayToObject(o, "warnings");
    cJSON_AddItemToArray(w, cJSON_CreateString(msg));
}

/* "ci": {half_width, confidence}, or "ci_why" saying why there is none */
static void s_ci_json(cJSON *o, const robust_result *r, size_t c, const int *lv)
{
    double p, h, cf;
    char why[512];
    if (robust_predict_ci(r, c, lv, &p, &h, &cf, why, sizeof why) == TS_OK) {
        cJSON *ci = cJSON_AddObjectToObject(o, "ci");
        cJSON_AddNumberToObject(ci, "half_width", h);
        cJSON_AddNumberToObject(ci, "confidence", cf);
    } else {
        cJSON_AddStringToObject(o, "ci_why", why);
    }
}

cJSON *robust_json(const robust_result *r, const char *response)
{
    cJSON *o = cJSON_CreateObject(), *rows, *tabs, *fac;
    size_t nf = r->nfactors;

    if (!o)
        return NULL;
    cJSON_AddStringToObject(o, "kind", "robust");
    if (response)
        cJSON_AddStringToObject(o, "response", response);
    cJSON_AddItemToObject(o, "target", s_num(r->target));
    fac = cJSON_AddArrayToObject(o, "factors");
    for (size_t a = 0; a < nf; a++)
        cJSON_AddItemToArray(fac, cJSON_CreateString(r->factor[a]));
    {
        cJSON *sl = cJSON_AddArrayToObject(o, "sn");
        for (size_t s = 0; s < r->nsn; s++)
            cJSON_AddItemToArray(sl, cJSON_CreateString(r->sn_label[s]));
    }
    rows = cJSON_AddArrayToObject(o, "rows");
    for (size_t i = 0; i < r->nrows; i++) {
        cJSON *j = cJSON_CreateObject(), *lv, *sn;
        cJSON_AddNumberToObject(j, "row", (double)(i + 1));
        lv = cJSON_AddArrayToObject(j, "levels");
        for (size_t a = 0; a < nf; a++)
            cJSON_AddItemToArray(lv, cJSON_CreateNumber(r->level[i * nf + a]));
        cJSON_AddNumberToObject(j, "n", (double)r->n[i]);
        cJSON_AddNumberToObject(j, "mean", r->mean[i]);
        cJSON_AddNumberToObject(j, "sd", r->sd[i]);
        sn = cJSON_AddArrayToObject(j, "sn");
        for (size_t s = 0; s < r->nsn; s++)
            cJSON_AddItemToArray(sn, s_num(r->sn[i * r->nsn + s]));
        cJSON_AddItemToArray(rows, j);
    }
    tabs = cJSON_AddArrayToObject(o, "tables");
    for (size_t c = 0; c < r->nchar; c++) {
        const robust_table *t = &r->tables[c];
        cJSON *j = cJSON_CreateObject(), *tf, *best;
        static const char *goals[] = { "target", "larger", "?", "smaller", "none" };
        cJSON_AddStringToObject(j, "characteristic", t->name);
        cJSON_AddStringToObject(j, "goal", t->goal == 1 ? goals[1] : t->goal == -1 ? goals[3]
                                           : t->goal == 0 ? goals[0] : goals[4]);
        cJSON_AddBoolToObject(j, "available", t->available);
        if (!t->available) {
            cJSON_AddStringToObject(j, "why", t->why);
            cJSON_AddItemToArray(tabs, j);
            continue;
        }
        cJSON_AddNumberToObject(j, "grand", t->grand);
        tf = cJSON_AddArrayToObject(j, "factors");
        best = cJSON_CreateArray();
        for (size_t a = 0; a < nf; a++) {
            cJSON *fj = cJSON_CreateObject(), *lm;
            cJSON_AddStringToObject(fj, "name", r->factor[a]);
            lm = cJSON_AddArrayToObject(fj, "level_means");
            for (int l = 0; l < t->nlevels[a]; l++)
                cJSON_AddItemToArray(lm, cJSON_CreateNumber(t->level_mean[a * ANOVA_MAXLEVELS + (size_t)l]));
            cJSON_AddNumberToObject(fj, "delta", t->delta[a]);
            cJSON_AddNumberToObject(fj, "rank", t->rank[a]);
            if (t->best[a] > 0)
                cJSON_AddNumberToObject(fj, "best", t->best[a]);
            else
                cJSON_AddNullToObject(fj, "best");
            if (t->best[a] == ROBUST_TIE)
                cJSON_AddTrueToObject(fj, "tie");
            cJSON_AddItemToArray(tf, fj);
            cJSON_AddItemToArray(best, t->best[a] > 0 ? cJSON_CreateNumber(t->best[a])
                                                      : cJSON_CreateNull());
        }
        cJSON_AddItemToObject(j, "recommended", best);
        if (t->goal != 2) {
            int *lv = malloc(nf * sizeof *lv);
            double p;
            if (lv) {
                for (size_t a = 0; a < nf; a++)
                    lv[a] = t->best[a] > 0 ? t->best[a] : 1; /* a tie: any level */
                if (robust_predict(r, c, lv, &p, NULL, 0) == TS_OK) {
                    cJSON_AddNumberToObject(j, "predicted_at_recommended", p);
                    s_ci_json(j, r, c, lv);
                    s_sd_warning(j, r, c, p);
                }
                free(lv);
            }
        }
        if (t->anova)
            cJSON_AddItemToObject(j, "anova", anova_json(t->anova, t->name));
        cJSON_AddItemToArray(tabs, j);
    }
    return o;
}

cJSON *robust_prediction_json(const robust_result *r, const int *levels, char *err, size_t errlen)
{
    cJSON *o, *lv, *vals;

    for (size_t a = 0; a < r->nfactors; a++)
        if (levels[a] < 1 || levels[a] > r->tables[0].nlevels[a]) {
            ts_err(err, errlen, TS_EINVAL, "factor '%s' has levels 1..%d (got %d)", r->factor[a],
                   r->tables[0].nlevels[a], levels[a]);
            return NULL;
        }
    o = cJSON_CreateObject();
    if (!o) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        return NULL;
    }
    lv = cJSON_AddArrayToObject(o, "levels");
    for (size_t a = 0; a < r->nfactors; a++)
        cJSON_AddItemToArray(lv, cJSON_CreateNumber(levels[a]));
    vals = cJSON_AddObjectToObject(o, "values");
    cJSON *cis = cJSON_AddObjectToObject(o, "ci"), *whys = NULL;
    for (size_t c = 0; c < r->nchar; c++) {
        double p, h, cf;
        char why[512];
        if (robust_predict(r, c, levels, &p, NULL, 0) == TS_OK) {
            cJSON_AddNumberToObject(vals, r->tables[c].name, p);
            s_sd_warning(o, r, c, p);
            if (cis && robust_predict_ci(r, c, levels, &p, &h, &cf, why, sizeof why) == TS_OK) {
                cJSON *ci = cJSON_AddObjectToObject(cis, r->tables[c].name);
                cJSON_AddNumberToObject(ci, "half_width", h);
                cJSON_AddNumberToObject(ci, "confidence", cf);
            } else if (cis && (whys || (whys = cJSON_AddObjectToObject(o, "ci_why")))) {
                cJSON_AddStringToObject(whys, r->tables[c].name, why);
            }
        } else {
            cJSON_AddNullToObject(vals, r->tables[c].name);
        }
    }
    return o;
}

void robust_json_add_prediction(cJSON *o, cJSON *p)
{
    cJSON *arr = cJSON_GetObjectItemCaseSensitive(o, "predictions");

    if (!p)
        return;
    if (!arr)
        arr = cJSON_AddArrayToObject(o, "predictions");
    cJSON_AddItemToArray(arr, p);
}
