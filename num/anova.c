/* anova.c - see anova.h.
 *
 * Steps: check the design (codes, balance, pairwise orthogonality);
 * mean by a corrected two-pass sum; deviations d_i = y_i - ybar less
 * their own mean (what the double ybar could not hold); level
 * effects e_fl = mean of d over level l; SS_f = sum_l n_l e_fl^2; residuals
 * r_i = d_i - sum_f e_f,level(i), SS_e = sum r_i^2; then pooling and the
 * F, SS' and P columns. Every sum over the runs (the mean, the
 * corrections, the level sums, SS_T and SS_e) is added with Neumaier's
 * compensation: a plain sum of 18 009 squares (NIST StRD SmLs03) loses
 * its last three digits, a compensated one keeps the error to that of the
 * terms themselves. */
#include "num/anova.h"
#include "base/err.h"
#include "num/ksum.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_cdf.h>

/* the columns of the factors: factor a's first column is a, a second
 * (interaction) column nf + a' for the a'-th factor with level2 */
typedef struct {
    const char *name;
    const int *level;
    int owner;
} s_col;

static size_t s_columns(const anova_factor *f, size_t nf, s_col *c)
{
    size_t m = 0;
    for (size_t a = 0; a < nf; a++)
        c[m++] = (s_col){ f[a].name, f[a].level, (int)a };
    for (size_t a = 0; a < nf; a++)
        if (f[a].level2)
            c[m++] = (s_col){ f[a].name, f[a].level2, (int)a };
    return m;
}

static int s_check_design(size_t n, const anova_factor *f, size_t nf, const s_col *col, size_t nc,
                          int *nlev, char *err, size_t errlen)
{
    size_t cnt[ANOVA_MAXLEVELS];
    int dof = 0;

    for (size_t a = 0; a < nf; a++) {
        if (!f[a].name || !*f[a].name)
            return ts_err(err, errlen, TS_EINVAL, "factor %zu has no name", a + 1);
        for (size_t b = 0; b < a; b++)
            if (strcmp(f[a].name, f[b].name) == 0)
                return ts_err(err, errlen, TS_EINVAL,
                              "factor '%s' is given twice; name each factor once", f[a].name);
    }
    for (size_t a = 0; a < nc; a++) {
        int maxl = 0;
        memset(cnt, 0, sizeof cnt);
        for (size_t i = 0; i < n; i++) {
            int l = col[a].level[i];
            if (l < 1 || l > ANOVA_MAXLEVELS)
                return ts_err(err, errlen, TS_EINVAL,
                              "factor '%s', run %zu: level %d is not a level code 1..%d",
                              col[a].name, i + 1, l, ANOVA_MAXLEVELS);
            cnt[l - 1]++;
            if (l > maxl)
                maxl = l;
        }
        if (maxl < 2)
            return ts_err(err, errlen, TS_EINVAL,
                          "factor '%s' has only one level; a factor needs 2 or more levels",
                          col[a].name);
        for (int l = 0; l < maxl; l++) {
            if (cnt[l] == 0)
                return ts_err(err, errlen, TS_EINVAL,
                              "factor '%s': level %d never occurs although level %d does; "
                              "levels must be coded 1..k",
                              col[a].name, l + 1, maxl);
            if (cnt[l] != cnt[0])
                return ts_err(err, errlen, TS_EINVAL,
                              "factor '%s' is not balanced: level 1 occurs %zu times, level %d %zu "
                              "times; an orthogonal array gives every level equally often",
                              col[a].name, cnt[0], l + 1, cnt[l]);
        }
        nlev[a] = maxl;
        dof += maxl - 1;
    }
    if ((size_t)dof > n - 1)
        return ts_err(err, errlen, TS_EINVAL,
                      "the factors need %d degrees of freedom but %zu runs give only %zu",
                      dof, n, n - 1);
    /* pairwise orthogonality: n_ab * N == n_a * n_b for every level pair */
    for (size_t a = 0; a < nc; a++) {
        for (size_t b = a + 1; b < nc; b++) {
            size_t *pair = calloc((size_t)nlev[a] * (size_t)nlev[b], sizeof *pair);
            int bp = 0, bq = 0;
            if (!pair)
                return ts_err(err, errlen, TS_ENOMEM, "out of memory checking the design");
            for (size_t i = 0; i < n; i++)
                pair[(size_t)(col[a].level[i] - 1) * (size_t)nlev[b] + (size_t)(col[b].level[i] - 1)]++;
            for (int p = 0; p < nlev[a] && !bp; p++)
                for (int q = 0; q < nlev[b] && !bp; q++)
                    if (pair[(size_t)p * (size_t)nlev[b] + (size_t)q] * (size_t)nlev[a] *
                            (size_t)nlev[b] != n) {
                        bp = p + 1;
                        bq = q + 1;
                    }
            free(pair);
            if (bp && col[a].owner == col[b].owner)
                return ts_err(err, errlen, TS_EINVAL,
                              "the two columns of interaction '%s' are not orthogonal", col[a].name);
            if (bp)
                return ts_err(err, errlen, TS_EINVAL,
                              "factors '%s' and '%s' are not orthogonal: the level pair (%d, %d) "
                              "does not occur %zu times; put them on different columns of an "
                              "orthogonal array",
                              col[a].name, col[b].name, bp, bq, n / ((size_t)nlev[a] * (size_t)nlev[b]));
        }
    }
    return TS_OK;
}

double anova_confidence(double f, int dof, int e_dof)
{
    if (!(f >= 0) || !isfinite(f) || dof <= 0 || e_dof <= 0)
        return NAN;
    return gsl_cdf_fdist_P(f, dof, e_dof);
}

/* F column of factor row against an error of (e_ss, e_dof). */
static void s_ftest(anova_row *r, double e_ss, int e_dof)
{
    double ve;

    r->f_avail = 0;
    r->f = r->conf = r->p = NAN;
    if (e_dof <= 0 || !(e_ss > 0) || r->dof <= 0)
        return;
    ve = e_ss / e_dof;
    r->f = r->v / ve;
    r->conf = gsl_cdf_fdist_P(r->f, r->dof, e_dof);
    r->p = gsl_cdf_fdist_Q(r->f, r->dof, e_dof);
    r->f_avail = isfinite(r->f) && isfinite(r->p);
}

static void s_pool_auto(anova_result *r)
{
    for (;;) {
        anova_row *best = NULL, probe;
        for (size_t a = 0; a < r->nfactors; a++) {
            anova_row *c = &r->rows[a];
            if (c->pooled)
                continue;
            if (!best || c->v < best->v)
                best = c;
        }
        if (!best)
            return;
        if (r->e_dof <= 0 || !(r->e_ss > 0)) {
            best->pooled = 2;
            snprintf(best->reason, sizeof best->reason,
                     "the error had no degrees of freedom: the smallest factor (V = %.6g) was "
                     "pooled to estimate it",
                     best->v);
        } else {
            probe = *best;
            s_ftest(&probe, r->e_ss, r->e_dof);
            if (!probe.f_avail || probe.p < r->alpha)
                return;
            best->pooled = 2;
            snprintf(best->reason, sizeof best->reason,
                     "pooling up: the smallest remaining factor, F = %.4g on (%d, %d), p = %.4g "
                     ">= %.4g, not significant",
                     probe.f, best->dof, r->e_dof, probe.p, r->alpha);
        }
        r->e_ss += best->ss;
        r->e_dof += best->dof;
    }
}

int anova_compute(const double *y, size_t n, const anova_factor *f, size_t nf,
                  const anova_opts *o, anova_result **out, char *err, size_t errlen)
{
    anova_result *r = NULL;
    int *nlev = NULL;
    double *d = NULL;
    s_col *col = NULL;
    size_t nc;
    double mean = 0, corr = 0, sst = 0, sse = 0, sum_pure = 0;
    stats_acc acc;
    int rc, dof = 0;

    *out = NULL;
    if (n < 2)
        return ts_err(err, errlen, TS_EINVAL, "ANOVA needs at least 2 runs (got %zu)", n);
    for (size_t i = 0; i < n; i++)
        if (!isfinite(y[i]))
            return ts_err(err, errlen, TS_EINVAL, "run %zu: the response is not a finite number",
                          i + 1);
    nlev = calloc(2 * nf + 1, sizeof *nlev);
    col = calloc(2 * nf + 1, sizeof *col);
    d = malloc(n * sizeof *d);
    r = calloc(1, sizeof *r);
    if (r)
        r->rows = calloc(nf ? nf : 1, sizeof *r->rows);
    if (!nlev || !col || !d || !r || !r->rows) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory in ANOVA");
        goto fail;
    }
    nc = s_columns(f, nf, col);
    rc = s_check_design(n, f, nf, col, nc, nlev, err, errlen);
    if (rc)
        goto fail;

    /* mean with one correction pass, then deviations. The mean rounded to
     * a double can be off the data's mean by half its ulp (6e-5 at 1e12),
     * which would leave that offset in every deviation and n offset^2 in
     * SS_T and each factor's SS; the deviations' own mean (corr) is that
     * offset, and is taken out of them. */
    ksum ks = { 0, 0 };
    for (size_t i = 0; i < n; i++)
        ksum_add(&ks, y[i]);
    mean = ksum_value(&ks) / (double)n;
    ks = (ksum){ 0, 0 };
    for (size_t i = 0; i < n; i++)
        ksum_add(&ks, y[i] - mean);
    mean += ksum_value(&ks) / (double)n;
    ks = (ksum){ 0, 0 };
    for (size_t i = 0; i < n; i++) {
        d[i] = y[i] - mean;
        ksum_add(&ks, d[i]);
    }
    corr = ksum_value(&ks) / (double)n;
    ks = (ksum){ 0, 0 };
    for (size_t i = 0; i < n; i++) {
        d[i] -= corr;
        ksum_add(&ks, d[i] * d[i]);
    }
    sst = ksum_value(&ks);
    stats_acc_init(&acc);
    stats_acc_add_array(&acc, y, n);
    stats_acc_summary(&acc, &r->data);
    r->data.ss = sst;
    r->data.mean = mean;

    r->n = n;
    r->mean = mean;
    r->alpha = (o && o->alpha > 0) ? o->alpha : 0.05;
    r->nfactors = nf;
    for (size_t c = 0; c < nc; c++) {
        anova_row *row = &r->rows[col[c].owner];
        double sumd[ANOVA_MAXLEVELS], ss;
        ksum ksd[ANOVA_MAXLEVELS] = { { 0, 0 } }, kss = { 0, 0 };
        size_t cnt[ANOVA_MAXLEVELS] = { 0 };
        int first = c < nf;
        for (size_t i = 0; i < n; i++) {
            ksum_add(&ksd[col[c].level[i] - 1], d[i]);
            cnt[col[c].level[i] - 1]++;
        }
        for (int l = 0; l < nlev[c]; l++) {
            double e = ksum_value(&ksd[l]) / (double)cnt[l];
            if (first) {
                row->level_mean[l] = mean + (corr + e);
                row->level_n[l] = cnt[l];
            }
            ksum_add(&kss, (double)cnt[l] * e * e);
            sumd[l] = e;
        }
        ss = ksum_value(&kss);
        if (first) {
            snprintf(row->name, sizeof row->name, "%s", col[c].name);
            row->nlevels = nlev[c];
            row->dof = 0;
            row->ss = 0;
            row->interaction = f[c].interaction || f[c].level2 != NULL;
        }
        row->dof += nlev[c] - 1;
        row->ss += ss;
        for (size_t i = 0; i < n; i++)
            d[i] -= sumd[col[c].level[i] - 1];
        dof += nlev[c] - 1;
    }
    for (size_t a = 0; a < nf; a++)
        r->rows[a].v = r->rows[a].ss / r->rows[a].dof;
    ks = (ksum){ 0, 0 };
    for (size_t i = 0; i < n; i++)
        ksum_add(&ks, d[i] * d[i]);
    sse = ksum_value(&ks);
    int overflow = !isfinite(sst) || !isfinite(sse);
    for (size_t a = 0; a < nf; a++)
        overflow |= !isfinite(r->rows[a].ss) || !isfinite(r->rows[a].level_mean[0]);
    if (overflow) {
        double big = 0;
        for (size_t i = 0; i < n; i++)
            big = fmax(big, fabs(y[i]));
        rc = ts_err(err, errlen, TS_EINVAL,
                    "the sums of squares overflow a double (values up to %.4g): give the "
                    "response in other units (scaled down)",
                    big);
        goto fail;
    }
    /* Rounding floor: a response that is constant but for its last bits
     * (the sigmas of inner rows that see the same noise, each rounded on
     * its own) leaves sums of squares of order n (eps max|y|)^2 that are
     * not variation; taken as they are, they would print F = 1,
     * confidence 50 % and shares of 1e-32. Below the floor SS_T is 0
     * (the response is constant) and so is SS_e (the error is 0). */
    double maxabs = 0, floor_ss;
    for (size_t i = 0; i < n; i++)
        if (fabs(y[i]) > maxabs)
            maxabs = fabs(y[i]);
    floor_ss = (double)n * (8 * DBL_EPSILON * maxabs) * (8 * DBL_EPSILON * maxabs);
    /* Values that differ but whose squared deviations are subnormal or 0
     * (a spread below about 1e-146): the sums lost digits or all of them
     * (1e-200 times Table 2.5's y was "constant", 1e-160 times it gave F
     * 5.451 for 5.452). Refused as an overflow is, with the fix. */
    if (r->data.max > r->data.min &&
        (sst < STATS_SQ_MIN || (sse > floor_ss && sse < STATS_SQ_MIN))) {
        rc = ts_err(err, errlen, TS_EINVAL,
                    "the sums of squares underflow a double (values up to %.4g, spread %.4g): "
                    "give the response in other units (scaled up)",
                    maxabs, r->data.max - r->data.min);
        goto fail;
    }
    r->t_floored = sst > 0 && sst <= floor_ss;
    r->e_floored = !r->t_floored && sse > 0 && sse <= floor_ss;
    if (sst <= floor_ss) {
        sst = 0;
        r->data.ss = 0;
        for (size_t a = 0; a < nf; a++)
            r->rows[a].ss = r->rows[a].v = 0;
    }
    if (sst == 0 || sse <= floor_ss)
        sse = 0;
    r->t_dof = (int)n - 1;
    r->t_ss = sst;
    r->unpooled_e_dof = r->e_dof = (int)n - 1 - dof;
    r->unpooled_e_ss = r->e_ss = sse;

    /* pooling by list, then automatically */
    for (size_t a = 0; a < nf; a++) {
        if (o && o->pool && o->pool[a]) {
            r->rows[a].pooled = 1;
            snprintf(r->rows[a].reason, sizeof r->rows[a].reason, "pooled as asked");
            r->e_ss += r->rows[a].ss;
            r->e_dof += r->rows[a].dof;
        }
    }
    if (o && o->auto_pool)
        s_pool_auto(r);

    r->e_v = r->e_dof > 0 ? r->e_ss / r->e_dof : NAN;
    for (size_t a = 0; a < nf; a++) {
        anova_row *row = &r->rows[a];
        if (row->pooled) {
            row->f_avail = 0;
            row->f = row->conf = row->p = NAN;
            row->ss_pure = row->pct = 0;
            continue;
        }
        s_ftest(row, r->e_ss, r->e_dof);
        row->ss_pure = row->ss - (r->e_dof > 0 ? row->dof * r->e_v : 0.0);
        if (row->ss_pure < 0)
            row->ss_pure = 0;
        row->pct = sst > 0 ? 100.0 * row->ss_pure / sst : 0.0;
        row->significant = row->f_avail && row->p < r->alpha;
        sum_pure += row->ss_pure;
    }
    r->e_ss_pure = sst - sum_pure;
    if (r->e_ss_pure < 0)
        r->e_ss_pure = 0;
    r->e_pct = sst > 0 ? 100.0 * r->e_ss_pure / sst : 0.0;
    free(nlev);
    free(col);
    free(d);
    *out = r;
    return TS_OK;
fail:
    free(nlev);
    free(col);
    free(d);
    anova_destroy(&r);
    return rc;
}

void anova_destroy(anova_result **r)
{
    if (!r || !*r)
        return;
    free((*r)->rows);
    free(*r);
    *r = NULL;
}

int anova_find(const anova_result *r, const char *name)
{
    for (size_t a = 0; a < r->nfactors; a++)
        if (strcmp(r->rows[a].name, name) == 0)
            return (int)a;
    return -1;
}

static cJSON *s_num(double v)
{
    return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull();
}

cJSON *anova_json(const anova_result *r, const char *response)
{
    cJSON *o = cJSON_CreateObject(), *fa, *e, *t, *notes;
    int any_unavail = 0, any_zero = 0;

    if (!o)
        return NULL;
    cJSON_AddStringToObject(o, "kind", "anova");
    if (response)
        cJSON_AddStringToObject(o, "response", response);
    cJSON_AddItemToObject(o, "data", stats_summary_json(response, &r->data, NULL));
    cJSON_AddNumberToObject(o, "alpha", r->alpha);
    fa = cJSON_AddArrayToObject(o, "factors");
    for (size_t a = 0; a < r->nfactors && fa; a++) {
        const anova_row *w = &r->rows[a];
        cJSON *j = cJSON_CreateObject(), *lm;
        cJSON_AddStringToObject(j, "name", w->name);
        cJSON_AddNumberToObject(j, "levels", w->nlevels);
        cJSON_AddNumberToObject(j, "dof", w->dof);
        cJSON_AddNumberToObject(j, "ss", w->ss);
        cJSON_AddNumberToObject(j, "v", w->v);
        cJSON_AddBoolToObject(j, "pooled", w->pooled != 0);
        if (w->pooled)
            cJSON_AddStringToObject(j, "pool_reason", w->reason);
        cJSON_AddItemToObject(j, "f", s_num(w->f_avail ? w->f : NAN));
        cJSON_AddItemToObject(j, "confidence", s_num(w->f_avail ? w->conf : NAN));
        cJSON_AddItemToObject(j, "p", s_num(w->f_avail ? w->p : NAN));
        cJSON_AddNumberToObject(j, "ss_pure", w->ss_pure);
        cJSON_AddNumberToObject(j, "pct", w->pct);
        cJSON_AddBoolToObject(j, "significant", w->significant);
        if (w->interaction)
            cJSON_AddBoolToObject(j, "interaction", 1);
        lm = cJSON_AddArrayToObject(j, "level_means");
        for (int l = 0; !w->interaction && l < w->nlevels; l++)
            cJSON_AddItemToArray(lm, cJSON_CreateNumber(w->level_mean[l]));
        cJSON_AddItemToArray(fa, j);
        if (!w->pooled && !w->f_avail)
            any_unavail = 1;
        if (!w->pooled && w->ss_pure == 0 && w->f_avail)
            any_zero = 1;
    }
    e = cJSON_AddObjectToObject(o, "error");
    cJSON_AddNumberToObject(e, "dof", r->e_dof);
    cJSON_AddNumberToObject(e, "ss", r->e_ss);
    cJSON_AddItemToObject(e, "v", s_num(r->e_v));
    cJSON_AddNumberToObject(e, "ss_pure", r->e_ss_pure);
    cJSON_AddNumberToObject(e, "pct", r->e_pct);
    cJSON_AddNumberToObject(e, "unpooled_dof", r->unpooled_e_dof);
    cJSON_AddNumberToObject(e, "unpooled_ss", r->unpooled_e_ss);
    t = cJSON_AddObjectToObject(o, "total");
    cJSON_AddNumberToObject(t, "dof", r->t_dof);
    cJSON_AddNumberToObject(t, "ss", r->t_ss);
    notes = cJSON_AddArrayToObject(o, "notes");
    if (any_unavail) {
        char fl[400];
        const double big = fmax(fabs(r->data.min), fabs(r->data.max));
        /* a spread within rounding of the values' size: the values are not
         * equal, so say what was taken as 0, and how to see it if real */
        if (r->e_dof > 0 && r->t_ss == 0 && r->t_floored)
            snprintf(fl, sizeof fl,
                     "the response is constant (its total SS is 0) to within rounding: its values "
                     "differ by at most %.4g, which rounding alone leaves in values of %.4g: F, "
                     "confidence and the shares P are unavailable; if that spread is real, "
                     "subtract the offset (analyse y - %.6g) to see it",
                     r->data.max - r->data.min, big, r->mean);
        else if (r->e_dof > 0 && r->e_floored && r->e_ss == 0)
            snprintf(fl, sizeof fl,
                     "the error variance is 0 to within rounding: the additive model's residuals "
                     "are of the size rounding alone leaves in values of %.4g: F and confidence "
                     "are unavailable; if they are real, subtract the offset (analyse y - %.6g) "
                     "to see them",
                     big, r->mean);
        else
            snprintf(fl, sizeof fl, "%s",
                     r->e_dof <= 0 ? "no degrees of freedom are left for the error: F and confidence are "
                                     "unavailable; pool factors (--pool or --auto-pool) to estimate the error"
                     : r->t_ss == 0 ? "the response is constant (its total SS is 0): F, "
                                      "confidence and the shares P are unavailable"
                                    : "the error variance is 0: F and confidence are unavailable");
        cJSON_AddItemToArray(notes, cJSON_CreateString(fl));
    }
    if (any_zero)
        cJSON_AddItemToArray(notes, cJSON_CreateString(
            "a factor whose pure sum of squares SS - f Ve would be negative is shown with 0 %"));
    return o;
}
