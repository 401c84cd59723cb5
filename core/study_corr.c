/* study_corr.c - correlated inputs of mc, lhs and qmc studies (docs/STUDY.md,
 * "Correlated inputs"): parse "correlations" (pairs or a matrix), check
 * the matrix is a positive-definite correlation matrix (GSL Cholesky; the
 * smallest eigenvalue names the trouble), and prepare the two methods:
 *
 *  - mc, qmc: a Gaussian copula. The row's independent standard normal
 *    scores z (mc: gsl_ran_gaussian_ziggurat from the row stream; qmc:
 *    Phi^-1 of the point) become w = L z, L the Cholesky factor of the
 *    matrix; factor j takes Q_j(Phi(w_j)) (a normal factor mean + sigma w_j
 *    directly). So r is the correlation of the normal scores: Pearson's r
 *    itself for normal inputs, about (6/pi) asin(r/2) in rank terms.
 *  - lhs: Iman and Conover (1982, Commun. Statist. B 11(3), 311-334). The
 *    independent LHS strata give van der Waerden scores
 *    a_ij = Phi^-1((stratum + 1)/(N + 1)); with E = Q Q^T their sample
 *    correlation and C = P P^T the target (both Cholesky), the scores
 *    R* = R (P Q^-1)^T have correlation C, and each factor's strata are
 *    re-paired to follow the ranks of its column of R*. The marginal
 *    strata are untouched (each still holds one sample), only their
 *    pairing changes. The N x k stratum table is built once at parse time
 *    (at most STUDY_IC_MAX entries). */
#include "core/study.h"

#include "base/err.h"
#include "num/sample.h"
#include "core/study_int.h"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_sort.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define EINV(...) ts_err(err, errlen, TS_EINVAL, __VA_ARGS__)

static int s_pair(study_t *s, int a, int b, double r, const char *path, char *err, size_t errlen)
{
    size_t k = s->design.d.nfactors;
    const char *na = s->design.factors[a].name, *nb = s->design.factors[b].name;
    if (a == b)
        return EINV("%s: a factor's correlation with itself is 1; name two factors", path);
    if (!(r > -1.0 && r < 1.0))
        return EINV("%s%s must be a correlation strictly between -1 and 1 (got %g)", path,
                    path[strlen(path) - 1] == ']' && strstr(path, ".matrix[") ? "" : ".r", r);
    if (s->corr_set[(size_t)a * k + (size_t)b])
        return EINV("%s: %s and %s are correlated twice; give each pair once", path, na, nb);
    s->corr[(size_t)a * k + (size_t)b] = s->corr[(size_t)b * k + (size_t)a] = r;
    s->corr_set[(size_t)a * k + (size_t)b] = s->corr_set[(size_t)b * k + (size_t)a] = 1;
    if (r != 0.0) {
        s->corr_pairs[s->ncorr].a = a;
        s->corr_pairs[s->ncorr].b = b;
        s->corr_pairs[s->ncorr].r = r;
        s->ncorr++;
    }
    return TS_OK;
}

static int s_factor(const study_t *s, const cJSON *x, const char *path, int *idx, char *err,
                    size_t errlen)
{
    if (!cJSON_IsString(x))
        return EINV("%s must name a factor of the study", path);
    *idx = study_factor_named(&s->design, x->valuestring);
    if (*idx < 0)
        return EINV("%s: '%s' is not one of the study's factors", path, x->valuestring);
    return TS_OK;
}

/* the factor L (lower) of s->corr into s->chol, or the reason it fails */
static int s_cholesky(study_t *s, char *err, size_t errlen)
{
    size_t k = s->design.d.nfactors;
    gsl_matrix *m = gsl_matrix_alloc(k, k);
    gsl_error_handler_t *old;
    int st;
    if (!m)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    for (size_t i = 0; i < k; i++)
        for (size_t j = 0; j < k; j++)
            gsl_matrix_set(m, i, j, s->corr[i * k + j]);
    old = gsl_set_error_handler_off();
    st = gsl_linalg_cholesky_decomp1(m);
    gsl_set_error_handler(old);
    if (st) {
        /* the reason: the smallest eigenvalue and its direction */
        gsl_matrix *c = gsl_matrix_alloc(k, k), *ev = gsl_matrix_alloc(k, k);
        gsl_vector *val = gsl_vector_alloc(k);
        gsl_eigen_symmv_workspace *w = gsl_eigen_symmv_alloc(k);
        double lo = NAN;
        char worst[256] = "";
        if (c && ev && val && w) {
            size_t imin = 0;
            for (size_t i = 0; i < k; i++)
                for (size_t j = 0; j < k; j++)
                    gsl_matrix_set(c, i, j, s->corr[i * k + j]);
            gsl_eigen_symmv(c, val, ev, w);
            for (size_t i = 1; i < k; i++)
                if (gsl_vector_get(val, i) < gsl_vector_get(val, imin))
                    imin = i;
            lo = gsl_vector_get(val, imin);
            for (size_t i = 0, n = 0; i < k; i++) {
                size_t l = strlen(worst);
                if (fabs(gsl_matrix_get(ev, i, imin)) > 0.3 && l < sizeof worst - 64)
                    snprintf(worst + l, sizeof worst - l, "%s%s", n++ ? ", " : "",
                             s->design.factors[i].name);
            }
        }
        gsl_matrix_free(c);
        gsl_matrix_free(ev);
        gsl_vector_free(val);
        if (w)
            gsl_eigen_symmv_free(w);
        gsl_matrix_free(m);
        return EINV("correlations: the matrix is not positive definite (smallest eigenvalue %.4g): "
                    "the correlations among %s contradict each other; weaken them (smaller |r|)",
                    lo, worst[0] ? worst : "the factors");
    }
    for (size_t i = 0; i < k; i++)
        for (size_t j = 0; j < k; j++)
            s->chol[i * k + j] = j <= i ? gsl_matrix_get(m, i, j) : 0.0;
    gsl_matrix_free(m);
    return TS_OK;
}

static int s_iman_conover(study_t *s, char *err, size_t errlen);

int study_parse_correlations(study_t *s, const cJSON *c, char *err, size_t errlen)
{
    size_t k = s->design.d.nfactors;
    int rc;
    if (!c)
        return TS_OK;
    if (s->kind != STUDY_MC && s->kind != STUDY_LHS && s->kind != STUDY_QMC)
        return EINV("correlations: correlated inputs need kind mc, lhs or qmc, not %s%s",
                    study_kind_name(s->kind),
                    s->kind == STUDY_SOBOL ? " (Sobol indices assume independent inputs)" : "");
    s->corr = calloc(k * k, sizeof *s->corr);
    s->chol = calloc(k * k, sizeof *s->chol);
    s->corr_set = calloc(k * k, 1);
    s->corr_pairs = calloc(k * k, sizeof *s->corr_pairs);
    if (!s->corr || !s->chol || !s->corr_set || !s->corr_pairs)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    for (size_t i = 0; i < k; i++)
        s->corr[i * k + i] = 1.0;
    if (cJSON_IsArray(c)) {
        const cJSON *x;
        int i = 0;
        if (cJSON_GetArraySize(c) < 1)
            return EINV("correlations must hold at least one {a, b, r}");
        cJSON_ArrayForEach(x, c) {
            static const char *const keys[] = { "a", "b", "r", NULL };
            char p[64];
            int a, b;
            double r = 0;
            snprintf(p, sizeof p, "correlations[%d]", i++);
            if (!cJSON_IsObject(x))
                return EINV("%s must be an object {\"a\": factor, \"b\": factor, \"r\": -1..1}", p);
            if ((rc = study_json_keys(x, p, keys, err, errlen)))
                return rc;
            {
                char pa[80], pb[80];
                snprintf(pa, sizeof pa, "%s.a", p);
                snprintf(pb, sizeof pb, "%s.b", p);
                if ((rc = s_factor(s, cJSON_GetObjectItemCaseSensitive(x, "a"), pa, &a, err, errlen)) ||
                    (rc = s_factor(s, cJSON_GetObjectItemCaseSensitive(x, "b"), pb, &b, err, errlen)) ||
                    (rc = study_json_number(x, "r", p, 1, &r, NULL, err, errlen)) ||
                    (rc = s_pair(s, a, b, r, p, err, errlen)))
                    return rc;
            }
        }
    } else if (cJSON_IsObject(c)) {
        static const char *const keys[] = { "factors", "matrix", NULL };
        const cJSON *fs = cJSON_GetObjectItemCaseSensitive(c, "factors");
        const cJSON *mx = cJSON_GetObjectItemCaseSensitive(c, "matrix"), *row;
        int idx[STUDY_MAX_FACTORS], n, i = 0;
        if ((rc = study_json_keys(c, "correlations", keys, err, errlen)))
            return rc;
        n = cJSON_GetArraySize(fs);
        if (!cJSON_IsArray(fs) || n < 2 || (size_t)n > k)
            return EINV("correlations.factors must be an array of 2 to %zu factor names", k);
        for (int j = 0; j < n; j++) {
            char p[64];
            snprintf(p, sizeof p, "correlations.factors[%d]", j);
            if ((rc = s_factor(s, cJSON_GetArrayItem(fs, j), p, &idx[j], err, errlen)))
                return rc;
            for (int q = 0; q < j; q++)
                if (idx[q] == idx[j])
                    return EINV("%s: '%s' appears twice", p, s->design.factors[idx[j]].name);
        }
        if (!cJSON_IsArray(mx) || cJSON_GetArraySize(mx) != n)
            return EINV("correlations.matrix must be %d rows of %d numbers (one per factor)", n, n);
        cJSON_ArrayForEach(row, mx) {
            if (!cJSON_IsArray(row) || cJSON_GetArraySize(row) != n)
                return EINV("correlations.matrix[%d] must be an array of %d numbers", i, n);
            for (int j = 0; j < n; j++) {
                const cJSON *v = cJSON_GetArrayItem(row, j);
                double r, rt;
                char p[80];
                snprintf(p, sizeof p, "correlations.matrix[%d][%d]", i, j);
                if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble))
                    return EINV("%s must be a finite number", p);
                r = v->valuedouble;
                if (i == j && r != 1.0)
                    return EINV("%s: the diagonal of a correlation matrix is 1 (got %g)", p, r);
                if (j < i) {
                    const cJSON *t = cJSON_GetArrayItem(cJSON_GetArrayItem(mx, j), i);
                    rt = cJSON_IsNumber(t) ? t->valuedouble : NAN;
                    if (rt != r)
                        return EINV("%s: the matrix must be symmetric (%g here, %g at [%d][%d])", p, r,
                                    rt, j, i);
                    snprintf(p, sizeof p, "correlations.matrix[%d][%d]", i, j);
                    if ((rc = s_pair(s, idx[i], idx[j], r, p, err, errlen)))
                        return rc;
                }
            }
            i++;
        }
    } else {
        return EINV("correlations must be an array of {a, b, r} or an object {factors, matrix}");
    }
    if ((rc = s_cholesky(s, err, errlen)))
        return rc;
    s->has_corr = 1;
    if (s->kind == STUDY_LHS)
        return s_iman_conover(s, err, errlen);
    return TS_OK;
}

/* ---- Iman-Conover ---- */

/* in[k x k] lower-triangular: solve L x = b in place */
static void s_lower_solve(const double *L, size_t k, double *b)
{
    for (size_t i = 0; i < k; i++) {
        double v = b[i];
        for (size_t j = 0; j < i; j++)
            v -= L[i * k + j] * b[j];
        b[i] = v / L[i * k + i];
    }
}

static int s_iman_conover(study_t *s, char *err, size_t errlen)
{
    size_t k = s->design.d.nfactors, N = (size_t)s->design.d.samples;
    double *R = NULL, *E = NULL, *Q = NULL, *col = NULL, mean = 0, var = 0;
    size_t *perm = NULL;
    int rc = TS_OK;
    if ((double)N * (double)k > STUDY_IC_MAX)
        return ts_err(err, errlen, TS_ELIMIT,
                      "correlations: a correlated Latin hypercube keeps an N x k table of strata; "
                      "%zu samples x %zu factors is more than %d entries (use kind mc, or fewer samples)",
                      N, k, STUDY_IC_MAX);
    if (N < k + 2)
        return EINV("correlations: a correlated Latin hypercube of %zu factors needs at least %zu samples",
                    k, k + 2);
    s->ic = malloc(N * k * sizeof *s->ic);
    R = malloc(N * k * sizeof *R);
    E = calloc(k * k, sizeof *E);
    Q = calloc(k * k, sizeof *Q);
    col = malloc(N * sizeof *col);
    perm = malloc(N * sizeof *perm);
    if (!s->ic || !R || !E || !Q || !col || !perm) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto out;
    }
    /* van der Waerden scores of the independent strata; all columns share
     * the same set of scores, so the same mean and variance */
    for (size_t i = 0; i < N; i++) {
        double a = gsl_cdf_ugaussian_Pinv((double)(i + 1) / (double)(N + 1));
        mean += a / (double)N;
    }
    for (size_t i = 0; i < N; i++) {
        double a = gsl_cdf_ugaussian_Pinv((double)(i + 1) / (double)(N + 1)) - mean;
        var += a * a;
    }
    for (size_t j = 0; j < k; j++) {
        uint64_t key = sample_hash2(s->design.d.seed, 0x4c4853ULL + j);
        for (size_t i = 0; i < N; i++) {
            uint64_t st = sample_perm(i, N, key);
            R[i * k + j] = gsl_cdf_ugaussian_Pinv((double)(st + 1) / (double)(N + 1)) - mean;
        }
    }
    for (size_t a = 0; a < k; a++)
        for (size_t b = 0; b <= a; b++) {
            double sum = 0;
            for (size_t i = 0; i < N; i++)
                sum += R[i * k + a] * R[i * k + b];
            E[a * k + b] = E[b * k + a] = sum / var;
        }
    {
        gsl_matrix_view ev = gsl_matrix_view_array(E, k, k);
        gsl_error_handler_t *old = gsl_set_error_handler_off();
        int st = gsl_linalg_cholesky_decomp1(&ev.matrix);
        gsl_set_error_handler(old);
        if (st) {
            rc = EINV("correlations: the Latin hypercube's %zu samples are too few for %zu factors "
                      "(their score correlation is singular); use more samples", N, k);
            goto out;
        }
        for (size_t a = 0; a < k; a++)
            for (size_t b = 0; b < k; b++)
                Q[a * k + b] = b <= a ? E[a * k + b] : 0.0;
    }
    /* R* row = P Q^-1 r (r a row of R as a column vector) */
    for (size_t i = 0; i < N; i++) {
        double v[STUDY_MAX_FACTORS], w[STUDY_MAX_FACTORS];
        memcpy(v, R + i * k, k * sizeof *v);
        s_lower_solve(Q, k, v);
        for (size_t a = 0; a < k; a++) {
            double t = 0;
            for (size_t b = 0; b <= a; b++)
                t += s->chol[a * k + b] * v[b];
            w[a] = t;
        }
        memcpy(R + i * k, w, k * sizeof *w);
    }
    /* each factor's strata in the rank order of its column of R* */
    for (size_t j = 0; j < k; j++) {
        for (size_t i = 0; i < N; i++)
            col[i] = R[i * k + j];
        gsl_sort_index(perm, col, 1, N);
        for (size_t r = 0; r < N; r++)
            s->ic[perm[r] * k + j] = (uint32_t)r;
    }
out:
    free(R);
    free(E);
    free(Q);
    free(col);
    free(perm);
    return rc;
}

size_t study_ncorrelations(const study_t *s)
{
    return s->has_corr ? s->ncorr : 0;
}

int study_correlation(const study_t *s, size_t i, int *a, int *b, double *r)
{
    if (!s->has_corr || i >= s->ncorr)
        return TS_EINVAL;
    *a = s->corr_pairs[i].a;
    *b = s->corr_pairs[i].b;
    *r = s->corr_pairs[i].r;
    return TS_OK;
}

/* w = L z for the row's independent scores z[k] (in place) */
void study_corr_apply(const study_t *s, double *z)
{
    size_t k = s->design.d.nfactors;
    double w[STUDY_MAX_FACTORS];
    for (size_t a = 0; a < k; a++) {
        double t = 0;
        for (size_t b = 0; b <= a; b++)
            t += s->chol[a * k + b] * z[b];
        w[a] = t;
    }
    memcpy(z, w, k * sizeof *w);
}
