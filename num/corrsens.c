/* corrsens.c - see corrsens.h. */
#include "num/corrsens.h"

#include "base/err.h"
#include "num/select.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define EINV(...) ts_err(err, errlen, TS_EINVAL, __VA_ARGS__)

/* The order of x by an LSD radix sort of the values' order-preserving keys
 * (sign-flipped IEEE bits; -0 and +0 end up next to each other), 11 bits a
 * pass, passes where every key has the same digit skipped: linear in n,
 * where a comparison sort of a strided column was most of the report's
 * time at 10^6 rows. */
typedef struct {
    uint64_t key;
    size_t i;
} s_kv;

/* Sorts the keys of x's column into a (b and cnt[2048] are scratch; a
 * and b hold n each) and returns the buffer that holds the order. -0 is
 * keyed as +0, so equal keys are exactly equal values. */
static s_kv *s_order(const double *x, size_t stride, size_t n, s_kv *a, s_kv *b, size_t *cnt)
{
    for (size_t i = 0; i < n; i++) {
        double v = x[i * stride];
        a[i].key = select_key(v == 0.0 ? 0.0 : v);
        a[i].i = i;
    }
    for (unsigned sh = 0; sh < 64; sh += 11) {
        memset(cnt, 0, 2048 * sizeof *cnt);
        for (size_t i = 0; i < n; i++)
            cnt[(a[i].key >> sh) & 2047]++;
        if (n && cnt[(a[0].key >> sh) & 2047] == n)
            continue; /* one digit for all: nothing moves */
        for (size_t d = 0, sum = 0; d < 2048; d++) {
            size_t c = cnt[d];
            cnt[d] = sum;
            sum += c;
        }
        for (size_t i = 0; i < n; i++)
            b[cnt[(a[i].key >> sh) & 2047]++] = a[i];
        s_kv *t = a;
        a = b;
        b = t;
    }
    return a;
}

/* ranks of one column with the scratch buffers given (ties by the keys,
 * which are equal exactly when the values are) */
static void s_ranks(const double *x, size_t stride, size_t n, double *r, s_kv *a, s_kv *b,
                    size_t *cnt)
{
    s_kv *p = s_order(x, stride, n, a, b, cnt);
    for (size_t i = 0; i < n;) {
        size_t j = i;
        while (j + 1 < n && p[j + 1].key == p[i].key)
            j++;
        for (size_t t = i; t <= j; t++)
            r[p[t].i] = 0.5 * (double)(i + j) + 1.0;
        i = j + 1;
    }
}

int corrsens_ranks(const double *x, size_t stride, size_t n, double *r)
{
    s_kv *a = malloc((n ? n : 1) * sizeof *a), *b = malloc((n ? n : 1) * sizeof *b);
    size_t *cnt = malloc(2048 * sizeof *cnt);
    if (a && b && cnt)
        s_ranks(x, stride, n, r, a, b, cnt);
    int rc = a && b && cnt ? TS_OK : TS_ENOMEM;
    free(a);
    free(b);
    free(cnt);
    return rc;
}

/* the correlation matrix C[m^2] of the columns of z[n x m]: two passes
 * over the rows (the means, then the centred cross-products of every pair
 * of columns at once), reading z in order. Pair by pair through
 * gsl_stats_correlation this made m (m + 1) / 2 strided passes over all of
 * z, most of a 10^6-row report's time; the centred two-pass sums are as
 * accurate as its running ones. */
static int s_corr(const double *z, size_t n, size_t m, double *C)
{
    double *mean = calloc(m, sizeof *mean), *S = calloc(m * m, sizeof *S), *d = malloc(m * sizeof *d);
    if (!mean || !S || !d) {
        free(mean);
        free(S);
        free(d);
        return TS_ENOMEM;
    }
    for (size_t i = 0; i < n; i++)
        for (size_t a = 0; a < m; a++)
            mean[a] += (z[i * m + a] - mean[a]) / (double)(i + 1);
    for (size_t i = 0; i < n; i++) {
        for (size_t a = 0; a < m; a++)
            d[a] = z[i * m + a] - mean[a];
        for (size_t a = 0; a < m; a++)
            for (size_t b = 0; b <= a; b++)
                S[a * m + b] += d[a] * d[b];
    }
    for (size_t a = 0; a < m; a++)
        for (size_t b = 0; b <= a; b++)
            C[a * m + b] = C[b * m + a] =
                a == b ? 1.0 : S[a * m + b] / sqrt(S[a * m + a] * S[b * m + b]);
    free(mean);
    free(S);
    free(d);
    return TS_OK;
}

/* partial correlations and SRCs from C (m = k + 1, y last); 0 if singular */
static int s_partials(const double *C, size_t k, double *partial, double *src, double *r2)
{
    size_t m = k + 1;
    int ok = 1, sgn;
    gsl_matrix *A = gsl_matrix_alloc(m, m), *P = gsl_matrix_alloc(m, m);
    gsl_matrix *Rxx = gsl_matrix_alloc(k, k);
    gsl_vector *rxy = gsl_vector_alloc(k), *beta = gsl_vector_alloc(k);
    gsl_permutation *pm = gsl_permutation_alloc(m), *pk = gsl_permutation_alloc(k);
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    if (!A || !P || !Rxx || !rxy || !beta || !pm || !pk) {
        ok = 0;
        goto out;
    }
    for (size_t a = 0; a < m; a++)
        for (size_t b = 0; b < m; b++)
            gsl_matrix_set(A, a, b, C[a * m + b]);
    if (gsl_linalg_LU_decomp(A, pm, &sgn) || fabs(gsl_linalg_LU_det(A, sgn)) < 1e-13 ||
        gsl_linalg_LU_invert(A, pm, P)) {
        ok = 0;
        goto out;
    }
    for (size_t j = 0; j < k; j++)
        partial[j] = -gsl_matrix_get(P, j, k) / sqrt(gsl_matrix_get(P, j, j) * gsl_matrix_get(P, k, k));
    if (src) {
        for (size_t a = 0; a < k; a++) {
            gsl_vector_set(rxy, a, C[a * m + k]);
            for (size_t b = 0; b < k; b++)
                gsl_matrix_set(Rxx, a, b, C[a * m + b]);
        }
        if (gsl_linalg_LU_decomp(Rxx, pk, &sgn) || gsl_linalg_LU_solve(Rxx, pk, rxy, beta)) {
            ok = 0;
            goto out;
        }
        *r2 = 0;
        for (size_t j = 0; j < k; j++) {
            src[j] = gsl_vector_get(beta, j);
            *r2 += src[j] * C[j * m + k];
        }
    } else {
        /* R^2 = 1 - 1 / P_yy */
        *r2 = 1.0 - 1.0 / gsl_matrix_get(P, k, k);
    }
out:
    gsl_set_error_handler(old);
    gsl_matrix_free(A);
    gsl_matrix_free(P);
    gsl_matrix_free(Rxx);
    gsl_vector_free(rxy);
    gsl_vector_free(beta);
    gsl_permutation_free(pm);
    gsl_permutation_free(pk);
    return ok;
}

int corrsens_compute(const double *x, const double *y, size_t n, size_t k, corrsens **out,
                     char *err, size_t errlen)
{
    size_t m = k + 1;
    corrsens *c = NULL;
    double *z = NULL, *zr = NULL, *C = NULL, *work = NULL;
    s_kv *ka = NULL, *kb = NULL;
    size_t *cnt = NULL;
    int rc = TS_OK;
    *out = NULL;
    if (n < 3 || k < 1)
        return EINV("sensitivity needs at least 3 rows and 1 factor (got %zu rows, %zu factors)", n, k);
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(y[i]))
            return EINV("row %zu has no finite response", i);
        for (size_t j = 0; j < k; j++)
            if (!isfinite(x[i * k + j]))
                return EINV("row %zu has no finite value of factor %zu", i, j + 1);
    }
    if (gsl_stats_variance(y, 1, n) == 0.0)
        return EINV("the response is constant over the %zu rows", n);
    for (size_t j = 0; j < k; j++)
        if (gsl_stats_variance(x + j, k, n) == 0.0)
            return EINV("factor %zu is constant over the %zu rows", j + 1, n);
    c = calloc(1, sizeof *c);
    z = malloc(n * m * sizeof *z);
    zr = malloc(n * m * sizeof *zr);
    C = malloc(m * m * sizeof *C);
    work = malloc(n * sizeof *work);
    if (!c || !z || !zr || !C || !work ||
        !(c->pearson = calloc(k, sizeof(double))) || !(c->spearman = calloc(k, sizeof(double))) ||
        !(c->partial = calloc(k, sizeof(double))) || !(c->partial_rank = calloc(k, sizeof(double))) ||
        !(c->src = calloc(k, sizeof(double)))) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto out;
    }
    c->n = n;
    c->k = k;
    for (size_t i = 0; i < n; i++) {
        memcpy(z + i * m, x + i * k, k * sizeof *z);
        z[i * m + k] = y[i];
    }
    if (!(ka = malloc(n * sizeof *ka)) || !(kb = malloc(n * sizeof *kb)) ||
        !(cnt = malloc(2048 * sizeof *cnt))) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto out;
    }
    for (size_t a = 0; a < m; a++) {
        double *col = work;
        s_ranks(z + a, m, n, col, ka, kb, cnt);
        for (size_t i = 0; i < n; i++)
            zr[i * m + a] = col[i];
    }
    for (size_t j = 0; j < k; j++) {
        c->pearson[j] = gsl_stats_correlation(z + j, m, z + k, m, n);
        /* Spearman's rho: Pearson's r of the ranks (average ranks for
         * ties, as gsl_stats_spearman), from the ranks made once above */
        c->spearman[j] = gsl_stats_correlation(zr + j, m, zr + k, m, n);
    }
    if (s_corr(z, n, m, C)) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto out;
    }
    c->have_partial = n > k + 1 && s_partials(C, k, c->partial, c->src, &c->r2);
    if (!c->have_partial) {
        for (size_t j = 0; j < k; j++)
            c->partial[j] = c->src[j] = NAN;
        c->r2 = NAN;
    }
    if (s_corr(zr, n, m, C)) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto out;
    }
    if (!(n > k + 1 && s_partials(C, k, c->partial_rank, NULL, &c->r2_rank))) {
        for (size_t j = 0; j < k; j++)
            c->partial_rank[j] = NAN;
        c->r2_rank = NAN;
    }
out:
    free(z);
    free(zr);
    free(C);
    free(work);
    free(ka);
    free(kb);
    free(cnt);
    if (rc)
        corrsens_destroy(&c);
    *out = c;
    return rc;
}

void corrsens_destroy(corrsens **cp)
{
    corrsens *c;
    if (!cp || !*cp)
        return;
    c = *cp;
    free(c->pearson);
    free(c->spearman);
    free(c->partial);
    free(c->partial_rank);
    free(c->src);
    free(c);
    *cp = NULL;
}

static void s_num(cJSON *o, const char *k, double v)
{
    if (isfinite(v))
        cJSON_AddNumberToObject(o, k, v);
    else
        cJSON_AddNullToObject(o, k);
}

cJSON *corrsens_json(const corrsens *c, const char *const *names, const char *response)
{
    cJSON *o = cJSON_CreateObject(), *fs;
    if (!o)
        return NULL;
    cJSON_AddStringToObject(o, "kind", "sensitivity");
    cJSON_AddStringToObject(o, "response", response);
    cJSON_AddNumberToObject(o, "n", (double)c->n);
    s_num(o, "r2", c->r2);
    s_num(o, "r2_rank", c->r2_rank);
    fs = cJSON_AddArrayToObject(o, "factors");
    for (size_t j = 0; fs && j < c->k; j++) {
        cJSON *f = cJSON_CreateObject();
        if (!f)
            break;
        cJSON_AddStringToObject(f, "name", names[j]);
        s_num(f, "pearson", c->pearson[j]);
        s_num(f, "spearman", c->spearman[j]);
        s_num(f, "partial", c->partial[j]);
        s_num(f, "partial_rank", c->partial_rank[j]);
        s_num(f, "src", c->src[j]);
        cJSON_AddItemToArray(fs, f);
    }
    return o;
}
