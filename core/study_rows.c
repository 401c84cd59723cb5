/* study_rows.c - row generation for every kind; see study.h.
 *
 * Row i is a pure function of (spec, i):
 *  - oa: factor f takes level oa[i][column(f)] of its level values;
 *  - robust: i = inner * n_outer + outer; the control factors take their
 *    inner level, then the outer array's noise levels are applied, a
 *    control factor's dispersion centred on its inner value (in % when
 *    given in %, Sec. 4.4);
 *  - mc: draws in factor order from the taus2 stream of (seed, i)
 *    (sample.h);
 *  - lhs: factor j in stratum pi_j(i) of N, jittered by the row's stream;
 *  - qmc: point i of the GSL Sobol / Halton sequence of dimension k (the
 *    cursor steps forward from the last point; going back restarts it);
 *  - taylor: 0 nominal, 2j+1 = mean_j + h_j, 2j+2 = mean_j - h_j;
 *  - sobol (Saltelli 2010): base point j of 2k uniforms (A: the first k,
 *    B: the last k), rows 0..N-1 = A, N..2N-1 = B, block 2+f = A with
 *    factor f from B.
 * The only allocation is one generator per study_rows call. */
#include "core/study.h"

#include "base/err.h"
#include "num/sample.h"
#include "core/study_int.h"

#include <gnu/libc-version.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_version.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#ifndef TSIMOA_VERSION
#define TSIMOA_VERSION "0.0.0"
#endif

#define EINV(...) ts_err(err, errlen, TS_EINVAL, __VA_ARGS__)

const char *study_generator(void)
{
    static char g[128];
    if (!g[0])
        snprintf(g, sizeof g, "tsimoa %s gsl %s glibc %s", TSIMOA_VERSION, gsl_version,
                 gnu_get_libc_version());
    return g;
}

int study_rows_qmc_init(study_t *s, char *err, size_t errlen)
{
    const study_design *d = &s->design.d;
    unsigned dim = (unsigned)d->nfactors * (s->kind == STUDY_SOBOL ? 2u : 1u);
    const gsl_qrng_type *t = d->points == STUDY_POINTS_HALTON ? gsl_qrng_halton
                             : d->points == STUDY_POINTS_REVERSEHALTON ? gsl_qrng_reversehalton
                                                                       : gsl_qrng_sobol;
    unsigned maxdim = d->points == STUDY_POINTS_SOBOL ? 40u : 1229u;
    if (dim > maxdim)
        return EINV("design.points: %s points have at most %u dimensions; this study needs %u "
                    "(use fewer factors or points \"halton\")",
                    d->points == STUDY_POINTS_SOBOL ? "sobol" : "halton", maxdim, dim);
    s->cur = calloc(1, sizeof *s->cur);
    if (!s->cur || !(s->cur->q = gsl_qrng_alloc(t, dim)))
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    s->cur->dim = dim;
    return TS_OK;
}

/* Point j of the quasi-random sequence into u[dim]. */
static void s_qmc_point(const study_t *s, uint64_t j, double *u)
{
    s_cursor *c = s->cur;
    if (j < c->next) {
        gsl_qrng_init(c->q);
        c->next = 0;
    }
    while (c->next <= j) {
        gsl_qrng_get(c->q, u);
        c->next++;
    }
}

uint64_t study_rows_advance(const study_t *s, uint64_t row, uint64_t max_steps)
{
    s_cursor *c = s->cur;
    double u[2 * STUDY_MAX_FACTORS];
    if (!c || row >= s->nrows)
        return 0;
    uint64_t j = s->kind == STUDY_SOBOL ? row % s->design.d.samples : row;
    if (j < c->next) {
        gsl_qrng_init(c->q);
        c->next = 0;
    }
    for (uint64_t k = 0; k < max_steps && c->next < j; k++) {
        gsl_qrng_get(c->q, u);
        c->next++;
    }
    return j - c->next;
}

/* factor x at the (correlated) normal score w */
static double s_from_score(const study_factor *x, double w)
{
    if (x->law.type == DIST_NORMAL)
        return x->law.p[0] + x->law.p[1] * w;
    return dist_quantile(&x->law, w < 0 ? gsl_cdf_ugaussian_P(w) : 1.0 - gsl_cdf_ugaussian_Q(w));
}

static void s_row_oa(const s_design *d, int r, double *row)
{
    for (size_t f = 0; f < d->d.nfactors; f++) {
        const study_factor *x = &d->factors[f];
        row[x->param] = x->levels[oa_at(d->oa, r, x->column)];
    }
}

static void s_row_robust(const study_t *s, uint64_t i, double *row)
{
    const s_design *o = &s->design;
    int inner = (int)(i / (uint64_t)o->d.runs), outer = (int)(i % (uint64_t)o->d.runs);
    s_row_oa(&s->inner, inner, row);
    for (size_t f = 0; f < o->d.nfactors; f++) {
        const study_factor *x = &o->factors[f];
        const double *lv = &s->rvals[((size_t)inner * o->d.nfactors + f) * STUDY_MAX_LEVELS];
        row[x->param] = lv[oa_at(o->oa, outer, x->column)];
    }
}

int study_rows(const study_t *s, uint64_t first, size_t n, double *in, char *err, size_t errlen)
{
    const s_design *d = &s->design;
    size_t np = s->model ? s->model->nparams : 0, k = d->d.nfactors;
    gsl_rng *r = NULL;
    double u[2 * STUDY_MAX_FACTORS];
    uint64_t key[STUDY_MAX_FACTORS];

    if (s->kind == STUDY_CAMPAIGN)
        return EINV("study '%s' is a campaign: it has no rows, only children", s->name);
    if (first > s->nrows || n > s->nrows - first)
        return EINV("rows %llu..%llu are out of range (the study has %llu rows)",
                    (unsigned long long)first, (unsigned long long)(first + n),
                    (unsigned long long)s->nrows);
    if (n == 0)
        return TS_OK;
    for (size_t f = 0; s->kind == STUDY_LHS && f < k; f++)
        key[f] = sample_hash2(d->d.seed, 0x4c4853ULL + f);
    if (s->kind == STUDY_MC || s->kind == STUDY_LHS ||
        (s->kind == STUDY_SOBOL && d->d.points == STUDY_POINTS_RANDOM)) {
        r = sample_rng_new();
        if (!r)
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    for (size_t m = 0; m < n; m++) {
        uint64_t i = first + m;
        double *row = in + m * np;
        memcpy(row, s->nominal, sizeof(double) * np);
        switch (s->kind) {
        case STUDY_SINGLE:
            break;
        case STUDY_OA:
            s_row_oa(d, (int)i, row);
            break;
        case STUDY_ROBUST:
            s_row_robust(s, i, row);
            break;
        case STUDY_MC:
            sample_rng_seed_row(r, d->d.seed, i);
            if (s->has_corr) {
                for (size_t f = 0; f < k; f++)
                    u[f] = gsl_ran_gaussian_ziggurat(r, 1.0);
                study_corr_apply(s, u);
                for (size_t f = 0; f < k; f++)
                    row[d->factors[f].param] = s_from_score(&d->factors[f], u[f]);
                break;
            }
            for (size_t f = 0; f < k; f++) {
                const study_factor *x = &d->factors[f];
                row[x->param] = dist_draw(&x->law, r);
            }
            break;
        case STUDY_LHS: {
            uint64_t N = d->d.samples;
            sample_rng_seed_row(r, d->d.seed, i);
            for (size_t f = 0; f < k; f++) {
                const study_factor *x = &d->factors[f];
                uint64_t st = s->ic ? s->ic[i * k + f] : sample_perm(i, N, key[f]);
                double v = ((double)st + gsl_rng_uniform_pos(r)) / (double)N;
                row[x->param] = dist_quantile(&x->law, v);
            }
            break;
        }
        case STUDY_QMC:
            s_qmc_point(s, i, u);
            if (s->has_corr) {
                for (size_t f = 0; f < k; f++) {
                    double v = u[f] < 1e-15 ? 1e-15 : u[f] > 1 - 1e-15 ? 1 - 1e-15 : u[f];
                    u[f] = gsl_cdf_ugaussian_Pinv(v);
                }
                study_corr_apply(s, u);
                for (size_t f = 0; f < k; f++)
                    row[d->factors[f].param] = s_from_score(&d->factors[f], u[f]);
                break;
            }
            for (size_t f = 0; f < k; f++) {
                const study_factor *x = &d->factors[f];
                row[x->param] = dist_quantile(&x->law, u[f]);
            }
            break;
        case STUDY_TAYLOR:
            if (i > 0) {
                size_t f = (size_t)(i - 1) / 2;
                const study_factor *x = &d->factors[f];
                row[x->param] = x->mean + (((i - 1) % 2 == 0) ? s->steps[f] : -s->steps[f]);
            }
            for (size_t f = 0; f < k; f++)
                if (i == 0 || (size_t)(i - 1) / 2 != f)
                    row[d->factors[f].param] = d->factors[f].mean;
            break;
        case STUDY_SOBOL: {
            uint64_t N = d->d.samples, j = i % N, b = i / N;
            if (d->d.points == STUDY_POINTS_RANDOM) {
                sample_rng_seed_row(r, d->d.seed, j);
                for (size_t f = 0; f < 2 * k; f++)
                    u[f] = gsl_rng_uniform_pos(r);
            } else {
                s_qmc_point(s, j, u);
            }
            for (size_t f = 0; f < k; f++) {
                const study_factor *x = &d->factors[f];
                int fromB = (b == 1) || (b >= 2 && (size_t)(b - 2) == f);
                row[x->param] = dist_quantile(&x->law, u[fromB ? k + f : f]);
            }
            break;
        }
        default:
            if (r)
                gsl_rng_free(r);
            return EINV("kind %d has no rows in this build", (int)s->kind);
        }
    }
    if (r)
        gsl_rng_free(r);
    return TS_OK;
}

int study_row_levels(const study_t *s, uint64_t row, int *levels, char *err, size_t errlen)
{
    const s_design *d = &s->design;
    uint64_t r = row;
    if (s->kind != STUDY_OA && s->kind != STUDY_ROBUST)
        return EINV("study '%s' (kind %s) has no array levels", s->name, study_kind_name(s->kind));
    if (row >= s->nrows)
        return EINV("row %llu is out of range (the study has %llu rows)", (unsigned long long)row,
                    (unsigned long long)s->nrows);
    if (s->kind == STUDY_ROBUST)
        r = row % (uint64_t)d->d.runs;
    for (size_t f = 0; f < d->d.nfactors; f++)
        levels[f] = oa_at(d->oa, (int)r, d->factors[f].column);
    return TS_OK;
}

int study_row_inner_levels(const study_t *s, uint64_t inner, int *levels, char *err, size_t errlen)
{
    if (s->kind != STUDY_ROBUST)
        return EINV("study '%s' is not robust: it has no inner array", s->name);
    if (inner >= (uint64_t)s->inner.d.runs)
        return EINV("inner row %llu is out of range (the inner array has %d rows)",
                    (unsigned long long)inner, s->inner.d.runs);
    for (size_t f = 0; f < s->inner.d.nfactors; f++)
        levels[f] = oa_at(s->inner.oa, (int)inner, s->inner.factors[f].column);
    return TS_OK;
}

int study_weighted_mean(const study_t *s, const double *y, double *mean, char *err, size_t errlen)
{
    const s_design *d = &s->design;
    int N = d->d.runs;
    double grand = 0, m;
    if (s->kind != STUDY_OA && s->kind != STUDY_ROBUST)
        return EINV("study '%s' (kind %s): the weighted mean needs kind oa or robust", s->name,
                    study_kind_name(s->kind));
    for (int r = 0; r < N; r++) {
        if (!isfinite(y[r]))
            return EINV("row %d has no finite value", r);
        grand += y[r];
    }
    grand /= N;
    m = grand * (1.0 - (double)d->d.nfactors);
    for (size_t f = 0; f < d->d.nfactors; f++) {
        const study_factor *x = &d->factors[f];
        double sum[STUDY_MAX_LEVELS] = { 0 };
        int cnt[STUDY_MAX_LEVELS] = { 0 };
        for (int r = 0; r < N; r++) {
            int l = oa_at(d->oa, r, x->column);
            sum[l] += y[r];
            cnt[l]++;
        }
        for (int l = 0; l < x->nlevels; l++) {
            if (!cnt[l])
                return EINV("level %d of %s never occurs in the array", l + 1, x->name);
            m += x->weights[l] * sum[l] / cnt[l];
        }
    }
    *mean = m;
    return TS_OK;
}
