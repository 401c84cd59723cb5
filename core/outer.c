/* outer.c - outer-array evaluation of a design point; see outer.h.
 *
 * The L27 comes from the designs library's catalogue (num/oa.h, the
 * report's recursion) and the level values from num/levels.h, so a point
 * flies exactly the rows of the "oa" child study optspec_point_spec()
 * writes for it (tests/unit/test_optspec.c checks that bit for bit). */
#include "core/outer.h"

#include "base/err.h"
#include "num/levels.h"
#include "num/oa.h"
#include "num/stats.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Table 4.7 and the flightsim.dat columns (Appendix A): 3-sigma values in
 * the data file are divided by 3; longitude, latitude and altitude spreads
 * are absolute sigmas; mass is uniform +-5 %. The data file's column
 * numbers are taken as L27 columns 1..9 (as conf/studies/sec43_anova.json
 * of the designs library does): that reproduces the report's Chapter 5
 * sigmas (its running recursion) within 0.5 % - 0.2155 at the scenario 1
 * design of Table 5.3 (report 0.215), 0.1941 at scenario 3 (0.193), 0.378
 * at scenario 4 (0.376) - where the last nine columns (5..13) give 1.5 %
 * less. */
const outer_noise outer_table47[9] = {
    { "density", OUTER_NORMAL, 0.10, 1, 1 },
    { "mass", OUTER_UNIFORM, 0.05, 1, 2 },
    { "drag", OUTER_NORMAL, 0.05 / 3.0, 1, 3 },
    { "velocity", OUTER_NORMAL, 0.02 / 3.0, 1, 4 },
    { "flight_path", OUTER_NORMAL, 0.0075 / 3.0, 1, 5 },
    { "altitude", OUTER_NORMAL, 250.0, 0, 6 },
    { "latitude", OUTER_NORMAL, 0.05, 0, 7 },
    { "azimuth", OUTER_NORMAL, 0.01 / 3.0, 1, 8 },
    { "longitude", OUTER_NORMAL, 0.1, 0, 9 },
};

void outer_l27(int l27[27][13])
{
    oa_t *a = NULL;
    /* L27 is a fixed catalogue array: oa_new can only fail out of memory. */
    if (oa_new("L27", &a, NULL, 0) != 0) {
        memset(l27, 0, 27 * sizeof l27[0]);
        return;
    }
    for (int r = 0; r < 27; r++)
        for (int c = 0; c < 13; c++) l27[r][c] = oa_at(a, r, c) + 1;
    oa_destroy(&a);
}

int outer_check(const outer_spec *s, char *err, size_t errlen)
{
    if (!s || !s->model)
        return ts_err(err, errlen, TS_EINVAL, "outer-array spec has no model");
    const model_t *m = s->model;
    if (m->nparams > OUTER_MAX_INPUTS)
        return ts_err(err, errlen, TS_ELIMIT, "model %s has more than %d inputs", m->name, OUTER_MAX_INPUTS);
    if (s->nnoise > OUTER_MAX_NOISE)
        return ts_err(err, errlen, TS_EINVAL, "at most %d noise factors fit an L27 (got %zu)",
                      OUTER_MAX_NOISE, s->nnoise);
    for (size_t i = 0; i < s->nbase; i++)
        if (model_param_index(m, s->base_names[i]) < 0)
            return ts_err(err, errlen, TS_ENOTFOUND, "model %s has no input '%s'", m->name, s->base_names[i]);
    for (size_t i = 0; i < s->nvars; i++)
        if (model_param_index(m, s->var_names[i]) < 0)
            return ts_err(err, errlen, TS_ENOTFOUND, "model %s has no input '%s' (a design variable)",
                          m->name, s->var_names[i]);
    unsigned used = 0;
    for (size_t i = 0; i < s->nnoise; i++) {
        const outer_noise *n = &s->noise[i];
        if (model_param_index(m, n->name) < 0)
            return ts_err(err, errlen, TS_ENOTFOUND, "model %s has no input '%s' (a noise factor)", m->name, n->name);
        if (n->column < 1 || n->column > 13 || (used & (1u << n->column)))
            return ts_err(err, errlen, TS_EINVAL,
                          "noise factor %s has column %d; give each factor its own L27 column 1..13",
                          n->name, n->column);
        used |= 1u << n->column;
        if (!(n->spread > 0) || isinf(n->spread))
            return ts_err(err, errlen, TS_EINVAL, "noise factor %s has spread %g; give a finite value > 0",
                          n->name, n->spread);
    }
    for (size_t i = 0; i < s->nresp; i++) {
        if (model_output_index(m, s->resp[i].output) < 0)
            return ts_err(err, errlen, TS_ENOTFOUND, "model %s has no output '%s'", m->name, s->resp[i].output);
        if ((int)s->resp[i].stat < 0 || s->resp[i].stat > OUTER_MAX)
            return ts_err(err, errlen, TS_EINVAL, "response %zu has an unknown statistic", i);
    }
    return TS_OK;
}

int outer_rows(const outer_spec *s, const double *x, double *rows, char *err, size_t errlen)
{
    int rc = outer_check(s, err, errlen);
    if (rc) return rc;
    const model_t *m = s->model;
    double mean[OUTER_MAX_INPUTS];
    model_defaults(m, mean);
    for (size_t i = 0; i < s->nbase; i++)
        mean[model_param_index(m, s->base_names[i])] = s->base_values[i];
    for (size_t i = 0; i < s->nvars; i++) {
        if (!isfinite(x[i]))
            return ts_err(err, errlen, TS_EINVAL, "design variable %s is not finite", s->var_names[i]);
        mean[model_param_index(m, s->var_names[i])] = x[i];
    }
    int l27[27][13];
    outer_l27(l27);
    for (int r = 0; r < OUTER_ROWS; r++) {
        double *row = rows + (size_t)r * m->nparams;
        memcpy(row, mean, m->nparams * sizeof *row);
        for (size_t i = 0; i < s->nnoise; i++) {
            const outer_noise *n = &s->noise[i];
            int p = model_param_index(m, n->name);
            double mu = mean[p];
            double sp = n->relative ? n->spread * fabs(mu) : n->spread;
            double lv[3];
            int lrc = n->dist == OUTER_NORMAL ? levels_normal(mu, sp, 3, lv, err, errlen)
                                              : levels_uniform(mu, sp, 3, lv, err, errlen);
            if (lrc) return lrc;
            row[p] = lv[l27[r][n->column - 1] - 1];
        }
        if (m->check) {
            char what[32];
            snprintf(what, sizeof what, "outer row %d", r + 1);
            if ((rc = model_own_check(m, row, what, err, errlen)) != 0) return rc;
        }
    }
    return TS_OK;
}

static double s_stat(outer_stat st, const double *y, size_t n, double target, int e)
{
    double sum = 0, lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        sum += y[i];
        if (y[i] < lo) lo = y[i];
        if (y[i] > hi) hi = y[i];
    }
    double mean = sum / (double)n;
    switch (st) {
    case OUTER_MEAN: return ldexp(mean, e);
    case OUTER_MIN: return ldexp(lo, e);
    case OUTER_MAX: return ldexp(hi, e);
    case OUTER_SIGMA: {
        if (n < 2) return NAN;
        double var;
        stats_mean_var(y, n, 0, NULL, &var); /* the deviations less their own mean */
        return ldexp(sqrt(var), e);
    }
    case OUTER_SIGMA_PAPER: {
        /* Appendix A: VAR = (VAR (n-2) + (x - MEAN_n)^2) / (n-1), with the
         * running mean MEAN_n that includes x. */
        if (n < 2) return NAN;
        double m = y[0], var = 0;
        for (size_t k = 2; k <= n; k++) {
            m += (y[k - 1] - m) / (double)k;
            var = (var * (double)(k - 2) + (y[k - 1] - m) * (y[k - 1] - m)) / (double)(k - 1);
        }
        return ldexp(sqrt(var), e);
    }
    case OUTER_SN: {
        double msd = 0;
        for (size_t i = 0; i < n; i++) msd += (y[i] - target) * (y[i] - target);
        msd /= (double)n;
        if (!(msd > 0)) return INFINITY;
        double sn = -10.0 * log10(msd);
        return e ? sn - 20.0 * e * log10(2.0) : sn; /* msd = msd' 2^(2e) */
    }
    }
    return NAN;
}

double outer_stat_of(outer_stat st, const double *y, size_t n, double target)
{
    if (n == 0) return NAN;
    double m = st == OUTER_SN ? fabs(target) : 0;
    for (size_t i = 0; i < n; i++) {
        if (isnan(y[i])) return NAN;
        if (fabs(y[i]) > m) m = fabs(y[i]);
    }
    int e = st == OUTER_MIN || st == OUTER_MAX || !isfinite(m) ? 0 : stats_scale_exp(m);
    if (e == 0) return s_stat(st, y, n, target, 0);
    double *z = malloc(n * sizeof *z);
    if (!z) return NAN;
    for (size_t i = 0; i < n; i++) z[i] = ldexp(y[i], -e);
    double v = s_stat(st, z, n, ldexp(target, -e), e);
    free(z);
    return v;
}

static const char *const s_stat_names[] = { "mean", "sigma", "sigma_paper", "sn", "min", "max" };

const char *outer_stat_name(outer_stat st)
{
    return (int)st >= 0 && st <= OUTER_MAX ? s_stat_names[st] : "?";
}

int outer_stat_parse(const char *name)
{
    for (int i = 0; i <= OUTER_MAX; i++)
        if (name && strcmp(name, s_stat_names[i]) == 0) return i;
    return -1;
}

int outer_reduce(const outer_spec *s, size_t nrows, const double *out, const int *status,
                 double *resp, char *err, size_t errlen)
{
    int rc = outer_check(s, err, errlen);
    if (rc) return rc;
    if (nrows == 0 || nrows > OUTER_MAX_REDUCE)
        return ts_err(err, errlen, TS_EINVAL, "cannot reduce %zu rows (1..%d)", nrows, OUTER_MAX_REDUCE);
    const model_t *m = s->model;
    double *y = malloc(nrows * sizeof *y);
    if (!y) return ts_err(err, errlen, TS_ENOMEM, "out of memory reducing rows");
    for (size_t k = 0; k < s->nresp; k++) {
        int o = model_output_index(m, s->resp[k].output);
        for (size_t r = 0; r < nrows; r++)
            y[r] = !status || status[r] == 0 ? out[r * m->noutputs + (size_t)o] : NAN;
        resp[k] = outer_stat_of(s->resp[k].stat, y, nrows, s->resp[k].target);
    }
    free(y);
    return TS_OK;
}

int outer_eval(const outer_spec *s, const double *x, double *resp, char *err, size_t errlen)
{
    int rc = outer_check(s, err, errlen);
    if (rc) return rc;
    const model_t *m = s->model;
    double *rows = malloc((size_t)OUTER_ROWS * m->nparams * sizeof *rows);
    double *out = malloc((size_t)OUTER_ROWS * m->noutputs * sizeof *out);
    int status[OUTER_ROWS];
    if (!rows || !out) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory for the outer array");
        goto done;
    }
    rc = outer_rows(s, x, rows, err, errlen);
    if (rc) goto done;
    model_run_batch(m, OUTER_ROWS, rows, out, status);
    rc = outer_reduce(s, OUTER_ROWS, out, status, resp, err, errlen);
done:
    free(rows);
    free(out);
    return rc;
}
