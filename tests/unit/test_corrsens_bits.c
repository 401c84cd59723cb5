/* test_corrsens_bits.c - corrsens_compute_cols gives exactly the doubles
 * (bit for bit) of its first implementation, kept below as the reference
 * (the radix ranks, one pair's dot product at a time, the means block by
 * block): random, tied, discrete, constant, signed-zero, huge and tiny
 * columns, n from 3 to 200 000 (not multiples of 4 or of the 256-row
 * block), 1 to 9 factors and 1 to 4 responses; the midranks also against
 * gsl_sort_index. The figures, the reasons and the ranked columns are
 * compared with memcmp. The reference's partials gained, as the code did,
 * the fallback for a response that is an exact function of the factors
 * (s_partials_exact, the same code), and its correlations the scaling of
 * columns past 2^200 or below 2^-200 and the correction of a mean the
 * deviations do not sum to 0 about (s_scale, the same code; the figures
 * it changes are checked against exact values in test_corrsens), and
 * its clamp of a correlation rounded past +-1 (s_unit). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/bigbuf.h"
#include "base/err.h"
#include "num/corrsens.h"
#include "num/select.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_sort.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define EINV(...) ts_err(err, errlen, TS_EINVAL, __VA_ARGS__)

/* ---- the reference: the first implementation, unchanged but for names */
#define RADIX 2048
#define SHORT_RUN 24
#define LONG_RUN 4096

struct corrsens_scratch {
    size_t cap;
    uint64_t *a, *b;
    size_t cnt[3][RADIX];
};

static void s_scratch_free(struct corrsens_scratch *w)
{
    if (!w)
        return;
    bigbuf_free(w->a);
    bigbuf_free(w->b);
    free(w);
}

static struct corrsens_scratch *s_scratch_new(size_t n)
{
    struct corrsens_scratch *w = calloc(1, sizeof *w);
    size_t c = n ? n : 1;
    if (!w)
        return NULL;
    w->cap = n;
    w->a = bigbuf_alloc(c * sizeof *w->a);
    w->b = bigbuf_alloc(c * sizeof *w->b);
    if (!w->a || !w->b) {
        s_scratch_free(w);
        return NULL;
    }
    return w;
}

static inline uint64_t s_key(double v)
{
    return select_key(v == 0.0 ? 0.0 : v);
}

/* Stable sort of a[0..n) by the high 32 bits (b: scratch of n); returns
 * the buffer that holds the order. */
static uint64_t *s_sort_hi(uint64_t *a, uint64_t *b, size_t n, size_t (*cnt)[RADIX])
{
    static const unsigned sh[3] = { 32, 43, 54 };
    memset(cnt, 0, 3 * sizeof *cnt);
    for (size_t i = 0; i < n; i++) {
        uint64_t v = a[i];
        cnt[0][(v >> 32) & (RADIX - 1)]++;
        cnt[1][(v >> 43) & (RADIX - 1)]++;
        cnt[2][v >> 54]++;
    }
    for (unsigned p = 0; p < 3 && n; p++) {
        size_t *c = cnt[p];
        if (c[(a[0] >> sh[p]) & (RADIX - 1)] == n)
            continue; /* one digit for all: nothing moves */
        for (size_t d = 0, sum = 0; d < RADIX; d++) {
            size_t t = c[d];
            c[d] = sum;
            sum += t;
        }
        for (size_t i = 0; i < n; i++)
            b[c[(a[i] >> sh[p]) & (RADIX - 1)]++] = a[i];
        uint64_t *t = a;
        a = b;
        b = t;
    }
    return a;
}

/* Midranks of x[i * stride], i < n (n <= w->cap, n < 2^32), into r[i]; r
 * may be x itself when stride is 1 (a value is read before its rank is
 * written, and never after). */
static int s_cmp_u64(const void *a, const void *b)
{
    uint64_t u = *(const uint64_t *)a, v = *(const uint64_t *)b;
    return (u > v) - (u < v);
}

static void s_ranks(const double *x, size_t stride, size_t n, double *r, struct corrsens_scratch *w)
{
    uint64_t *a = w->a, *b = w->b, *p, *q, lo = UINT64_MAX, hi = 0;
    unsigned c = 0;
    /* the bits every key shares lead; the 32 after them are sorted on */
    for (size_t i = 0; i < n; i++) {
        uint64_t k = s_key(x[i * stride]);
        lo = k < lo ? k : lo;
        hi = k > hi ? k : hi;
    }
    if (n && lo != hi)
        while (c < 32 && !(((lo ^ hi) << c) >> 63))
            c++;
    for (size_t i = 0; i < n; i++)
        a[i] = (((s_key(x[i * stride]) << c) >> 32) << 32) | (uint64_t)i;
    p = s_sort_hi(a, b, n, w->cnt);
    q = p == a ? b : a; /* free now */
    for (size_t s = 0; s < n;) {
        size_t e = s + 1;
        while (e < n && (p[e] >> 32) == (p[s] >> 32))
            e++;
        if (e - s == 1) {
            r[p[s] & 0xffffffffu] = (double)s + 1.0;
            s = e;
            continue;
        }
        /* the run s..e by the key's bits after those, into q[s..e) as
         * (those bits, row) */
        uint64_t *o = q + s;
        size_t L = e - s;
        for (size_t t = 0; t < L; t++) {
            uint64_t row = p[s + t] & 0xffffffffu;
            o[t] = ((s_key(x[row * stride]) << c) << 32) | row;
        }
        if (L <= SHORT_RUN) {
            for (size_t t = 1; t < L; t++) {
                uint64_t v = o[t];
                size_t u = t;
                for (; u > 0 && (o[u - 1] >> 32) > (v >> 32); u--)
                    o[u] = o[u - 1];
                o[u] = v;
            }
        } else if (L <= LONG_RUN) {
            qsort(o, L, sizeof *o, s_cmp_u64);
        } else {
            o = s_sort_hi(o, p + s, L, w->cnt);
        }
        for (size_t i = 0; i < L;) {
            size_t j = i;
            while (j + 1 < L && (o[j + 1] >> 32) == (o[i] >> 32))
                j++;
            double rank = (double)s + 0.5 * (double)(i + j) + 1.0;
            for (size_t t = i; t <= j; t++)
                r[o[t] & 0xffffffffu] = rank;
            i = j + 1;
        }
        s = e;
    }
}

/* Sums of many terms: blocks of BLOCK rows summed plainly, the blocks'
 * sums added with Neumaier's compensation; the error is that of a
 * BLOCK-term sum (a plain sum of 10^6 rank products lost 4e-12 of
 * Spearman's rho, gsl_stats_correlation's running means about 1e-16). */
#define BLOCK 256

typedef struct {
    double s, c;
} s_ksum;

static void s_kadd(s_ksum *k, double v)
{
    double t = k->s + v;
    k->c += fabs(k->s) >= fabs(v) ? (k->s - t) + v : (v - t) + k->s;
    k->s = t;
}

/* the scaling and centring correction of the code's columns (s_scale,
 * the same code), and its correlations kept in [-1, 1] (s_unit) */
static double s_unit(double r)
{
    return r > 1 ? 1 : r < -1 ? -1 : r;
}

#define CS_BIG 0x1p200
#define CS_SMALL 0x1p-200

typedef struct {
    double pre, mean, cor, post; /* D = ((x pre - mean) - cor) post */
} cscale;

static cscale s_scale(const double *c, size_t n, double mean)
{
    cscale z = { 1.0, mean, 0.0, 1.0 };
    double md = 0;
    s_ksum t = { 0, 0 }, q = { 0, 0 };
    for (size_t i = 0; i < n; i++) {
        double d = c[i] - mean;
        md = fmax(md, fabs(d));
        s_kadd(&t, d);
        s_kadd(&q, d * d);
    }
    if (isfinite(mean) && md <= CS_BIG && (md >= CS_SMALL || md == 0)) {
        double cor = (t.s + t.c) / (double)n;
        if ((double)n * cor * cor > (q.s + q.c) * 0x1p-60)
            z.cor = cor;
        return z;
    }
    if (!isfinite(mean) || !isfinite(md)) { /* the sums overflow: about x 2^-64 */
        s_ksum u = { 0, 0 };
        for (size_t i = 0; i < n; i++)
            s_kadd(&u, c[i] * 0x1p-64);
        z.pre = 0x1p-64;
        z.mean = (u.s + u.c) / (double)n;
    }
    t.s = t.c = 0;
    md = 0;
    for (size_t i = 0; i < n; i++) {
        double d = c[i] * z.pre - z.mean;
        md = fmax(md, fabs(d));
        s_kadd(&t, d);
    }
    z.cor = (t.s + t.c) / (double)n;
    if (md > 0 && isfinite(md))
        z.post = ldexp(1.0, -ilogb(md));
    return z;
}

/* The correlation matrix C[m^2] of the columns col[0..m) of n rows: two
 * passes over the rows (the means, then, a block of rows at a time, the
 * centred block in a scratch and every pair's dot product over it, four
 * running sums a pair; pairs of two responses, a >= k and b >= k, a != b,
 * are left out and set to NaN: nothing reads them). Pair by pair through gsl_stats_correlation this made m (m + 1) / 2
 * strided passes, most of a 10^6-row report's time. zero[a] = 1 when
 * column a is constant (its row and column of C are then NaN). */
static int s_corr(double *const *col, size_t n, size_t m, size_t k, double *C, size_t *zero)
{
    double *mean = calloc(m, sizeof *mean), *B = calloc(m * m, sizeof *B), *D = malloc(m * BLOCK * sizeof *D);
    s_ksum *S = calloc(m * m, sizeof *S);
    cscale *sc = malloc(m * sizeof *sc);
    if (!mean || !B || !D || !S || !sc) {
        free(sc);
        free(mean);
        free(B);
        free(D);
        free(S);
        return TS_ENOMEM;
    }
    for (size_t a = 0; a < m; a++) {
        const double *c = col[a];
        s_ksum t = { 0, 0 };
        for (size_t i = 0; i < n; i += BLOCK) {
            size_t e = n - i < BLOCK ? n : i + BLOCK;
            double b = 0;
            for (size_t r = i; r < e; r++)
                b += c[r];
            s_kadd(&t, b);
        }
        mean[a] = (t.s + t.c) / (double)n;
        size_t r = 1;
        while (r < n && c[r] == c[0])
            r++;
        if (n && r == n)
            mean[a] = c[0]; /* a constant column: its sums are exactly 0 */
        sc[a] = s_scale(c, n, mean[a]);
    }
    for (size_t i = 0; i < n; i += BLOCK) {
        size_t L = n - i < BLOCK ? n - i : BLOCK;
        for (size_t a = 0; a < m; a++)
            for (size_t t = 0; t < L; t++)
                D[a * BLOCK + t] = ((col[a][i + t] * sc[a].pre - sc[a].mean) - sc[a].cor) * sc[a].post;
        for (size_t a = 0; a < m; a++)
            for (size_t b = 0; b <= a; b++) {
                const double *u = D + a * BLOCK, *v = D + b * BLOCK;
                double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
                size_t t = 0;
                if (a >= k && b >= k && a != b)
                    continue; /* two responses: not needed */
                for (; t + 4 <= L; t += 4) {
                    s0 += u[t] * v[t];
                    s1 += u[t + 1] * v[t + 1];
                    s2 += u[t + 2] * v[t + 2];
                    s3 += u[t + 3] * v[t + 3];
                }
                for (; t < L; t++)
                    s0 += u[t] * v[t];
                s_kadd(&S[a * m + b], (s0 + s1) + (s2 + s3));
            }
    }
    for (size_t a = 0; a < m; a++)
        for (size_t b = 0; b <= a; b++)
            B[a * m + b] = S[a * m + b].s + S[a * m + b].c;
    for (size_t a = 0; a < m; a++)
        zero[a] = B[a * m + a] == 0.0;
    for (size_t a = 0; a < m; a++)
        for (size_t b = 0; b <= a; b++)
            C[a * m + b] = C[b * m + a] = a >= k && b >= k && a != b ? NAN
                                          : a == b ? 1.0
                                                   : s_unit(B[a * m + b] / sqrt(B[a * m + a] * B[b * m + b]));
    free(sc);
    free(mean);
    free(B);
    free(D);
    free(S);
    return TS_OK;
}

/* partial correlations and SRCs from the correlation matrix of the k
 * factors and one response, C[a * ld + b] (a, b < k) and C[a * ld + y]
 * (y the response's column); 0 if singular */
static int s_partials_full(const double *C, size_t ld, size_t y, size_t k, double *partial, double *src,
                      double *r2)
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
        for (size_t b = 0; b < m; b++) {
            size_t ca = a < k ? a : y, cb = b < k ? b : y;
            gsl_matrix_set(A, a, b, C[ca * ld + cb]);
        }
    if (gsl_linalg_LU_decomp(A, pm, &sgn) || fabs(gsl_linalg_LU_det(A, sgn)) < 1e-13 ||
        gsl_linalg_LU_invert(A, pm, P)) {
        ok = 0;
        goto out;
    }
    for (size_t j = 0; j < k; j++)
        partial[j] = -gsl_matrix_get(P, j, k) / sqrt(gsl_matrix_get(P, j, j) * gsl_matrix_get(P, k, k));
    if (src) {
        for (size_t a = 0; a < k; a++) {
            gsl_vector_set(rxy, a, C[a * ld + y]);
            for (size_t b = 0; b < k; b++)
                gsl_matrix_set(Rxx, a, b, C[a * ld + b]);
        }
        if (gsl_linalg_LU_decomp(Rxx, pk, &sgn) || gsl_linalg_LU_solve(Rxx, pk, rxy, beta)) {
            ok = 0;
            goto out;
        }
        *r2 = 0;
        for (size_t j = 0; j < k; j++) {
            src[j] = gsl_vector_get(beta, j);
            *r2 += src[j] * C[j * ld + y];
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

/* The same when the whole matrix is singular, from the factors' matrix
 * Rxx alone (Q = Rxx^-1): beta = Q rxy, R^2 = rxy' beta, and the partial
 * correlation -P_jy / sqrt(P_jj P_yy) is beta_j / sqrt(beta_j^2 + Q_jj
 * (1 - R^2)) (P's blocks by the Schur complement 1 - R^2). That is the
 * case of a response that is an exact function of independent factors:
 * R^2 = 1, SRCs, partials +-1. 1 - R^2 is taken as at least DBL_EPSILON
 * there, as if y carried a rounding's worth of noise, so a factor the fit
 * does not use (beta_j zero but for rounding) gets a partial of ~1e-8, not
 * +-1 or 0/0. 0 if Rxx is singular too (collinear factors). */
static int s_partials_exact(const double *C, size_t ld, size_t y, size_t k, double *partial,
                            double *src, double *r2)
{
    int ok = 1, sgn;
    double fit = 0, rest;
    gsl_matrix *Rxx = gsl_matrix_alloc(k, k), *Q = gsl_matrix_alloc(k, k);
    gsl_vector *rxy = gsl_vector_alloc(k), *beta = gsl_vector_alloc(k);
    gsl_permutation *pk = gsl_permutation_alloc(k);
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    if (!Rxx || !Q || !rxy || !beta || !pk) {
        ok = 0;
        goto out;
    }
    for (size_t a = 0; a < k; a++) {
        gsl_vector_set(rxy, a, C[a * ld + y]);
        for (size_t b = 0; b < k; b++)
            gsl_matrix_set(Rxx, a, b, C[a * ld + b]);
    }
    if (gsl_linalg_LU_decomp(Rxx, pk, &sgn) || fabs(gsl_linalg_LU_det(Rxx, sgn)) < 1e-13 ||
        gsl_linalg_LU_solve(Rxx, pk, rxy, beta) || gsl_linalg_LU_invert(Rxx, pk, Q)) {
        ok = 0;
        goto out;
    }
    for (size_t j = 0; j < k; j++)
        fit += gsl_vector_get(beta, j) * C[j * ld + y];
    rest = fit < 1 - DBL_EPSILON ? 1 - fit : DBL_EPSILON; /* 1 - R^2 */
    for (size_t j = 0; j < k; j++) {
        double bj = gsl_vector_get(beta, j), q = gsl_matrix_get(Q, j, j);
        double den = sqrt(bj * bj + (q > 0 ? q : 0) * rest);
        partial[j] = den > 0 ? bj / den : NAN;
        if (src)
            src[j] = bj;
    }
    *r2 = fit;
out:
    gsl_set_error_handler(old);
    gsl_matrix_free(Rxx);
    gsl_matrix_free(Q);
    gsl_vector_free(rxy);
    gsl_vector_free(beta);
    gsl_permutation_free(pk);
    return ok;
}

static int s_partials(const double *C, size_t ld, size_t y, size_t k, double *partial, double *src,
                      double *r2)
{
    int ok = s_partials_full(C, ld, y, k, partial, src, r2) ||
             s_partials_exact(C, ld, y, k, partial, src, r2);
    if (ok) /* a fit's R^2 rounded past 1 (or below 0) */
        *r2 = *r2 > 1 ? 1 : *r2 < 0 ? 0 : *r2;
    return ok;
}


static corrsens *s_new(size_t n, size_t k)
{
    corrsens *c = calloc(1, sizeof *c);
    if (!c || !(c->pearson = calloc(k, sizeof(double))) || !(c->spearman = calloc(k, sizeof(double))) ||
        !(c->partial = calloc(k, sizeof(double))) || !(c->partial_rank = calloc(k, sizeof(double))) ||
        !(c->src = calloc(k, sizeof(double)))) {
        corrsens_destroy(&c);
        return NULL;
    }
    c->n = n;
    c->k = k;
    return c;
}

static int ref_compute_cols(double *const *col, size_t n, size_t k, size_t ny, corrsens **out,
                          char *why, size_t whylen, char *err, size_t errlen)
{
    size_t m = k + ny, *zero = NULL;
    double *C = NULL, *Cr = NULL;
    struct corrsens_scratch *w = NULL;
    int rc = TS_OK, *bad = NULL;
    for (size_t i = 0; i < ny; i++) {
        out[i] = NULL;
        if (why && whylen)
            why[i * whylen] = '\0';
    }
    if (n < 3 || k < 1)
        return EINV("sensitivity needs at least 3 rows and 1 factor (got %zu rows, %zu factors)", n, k);
    if (n > UINT32_MAX)
        return EINV("sensitivity is computed over at most %u rows (got %zu)", (unsigned)UINT32_MAX, n);
    for (size_t j = 0; j < k; j++)
        for (size_t i = 0; i < n; i++)
            if (!isfinite(col[j][i]))
                return EINV("row %zu has no finite value of factor %zu", i, j + 1);
    C = malloc(m * m * sizeof *C);
    Cr = malloc(m * m * sizeof *Cr);
    zero = malloc(m * sizeof *zero);
    bad = calloc(ny ? ny : 1, sizeof *bad);
    if (!C || !Cr || !zero || !bad || !(w = s_scratch_new(n))) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto out;
    }
    for (size_t y = 0; y < ny; y++)
        for (size_t i = 0; i < n; i++)
            if (!isfinite(col[k + y][i])) {
                if (why && whylen)
                    snprintf(why + y * whylen, whylen, "row %zu has no finite response", i);
                bad[y] = 1;
                break;
            }
    if (s_corr(col, n, m, k, C, zero)) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto out;
    }
    for (size_t j = 0; j < k; j++)
        if (zero[j]) {
            rc = EINV("factor %zu is constant over the %zu rows", j + 1, n);
            goto out;
        }
    for (size_t y = 0; y < ny; y++)
        if (!bad[y] && zero[k + y]) {
            if (why && whylen)
                snprintf(why + y * whylen, whylen, "the response is constant over the %zu rows", n);
            bad[y] = 1;
        }
    /* the ranks replace the values (NaN of a refused response rank
     * anywhere: its figures are not made) */
    for (size_t a = 0; a < m; a++)
        s_ranks(col[a], 1, n, col[a], w);
    if (s_corr(col, n, m, k, Cr, zero)) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto out;
    }
    for (size_t y = 0; y < ny; y++) {
        size_t cy = k + y;
        corrsens *c;
        if (bad[y])
            continue;
        if (!(c = s_new(n, k))) {
            rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
            goto out;
        }
        out[y] = c;
        for (size_t j = 0; j < k; j++) {
            c->pearson[j] = C[j * m + cy];
            /* Spearman's rho: Pearson's r of the midranks (average ranks
             * for ties, as gsl_stats_spearman) */
            c->spearman[j] = Cr[j * m + cy];
        }
        c->have_partial = n > k + 1 && s_partials(C, m, cy, k, c->partial, c->src, &c->r2);
        if (!c->have_partial) {
            for (size_t j = 0; j < k; j++)
                c->partial[j] = c->src[j] = NAN;
            c->r2 = NAN;
        }
        if (!(n > k + 1 && s_partials(Cr, m, cy, k, c->partial_rank, NULL, &c->r2_rank))) {
            for (size_t j = 0; j < k; j++)
                c->partial_rank[j] = NAN;
            c->r2_rank = NAN;
        }
    }
out:
    if (rc)
        for (size_t y = 0; y < ny; y++)
            corrsens_destroy(&out[y]);
    free(C);
    free(Cr);
    free(zero);
    free(bad);
    s_scratch_free(w);
    return rc;
}

/* ---- the tests */

static uint64_t g_seed = 0x9e3779b97f4a7c15u;

static double s_unif(void)
{
    g_seed = g_seed * 6364136223846793005u + 1442695040888963407u;
    return (double)(g_seed >> 11) * 0x1p-53;
}

static double s_gauss(void)
{
    return sqrt(-2.0 * log(1.0 - s_unif())) * cos(6.283185307179586 * s_unif());
}

enum { K_NORMAL, K_UNIFORM, K_LEVELS, K_TIES, K_ZEROS, K_HUGE, K_TINY, K_WIDE, K_LOGN, K_NARROW, K_CLUSTER, NKIND };

/* a value of a column of kind kind (row i) */
static double s_value(int kind, size_t i)
{
    switch (kind) {
    case K_NORMAL: return s_gauss();
    case K_UNIFORM: return s_unif();
    case K_LEVELS: return (double)(int)(3 * s_unif()) - 1.0;      /* -1 0 1 */
    case K_TIES: return round(4 * s_gauss()) / 4 + (i % 7 == 0);  /* many ties */
    case K_ZEROS: return s_unif() < 0.5 ? (i % 2 ? 0.0 : -0.0) : s_gauss(); /* -0 and +0 */
    case K_HUGE: return 1e300 * s_gauss();
    case K_TINY: return 1e-310 * s_gauss(); /* subnormal */
    case K_WIDE: return ldexp(s_gauss(), (int)(200 * s_unif()) - 100);
    case K_LOGN: return exp(3 * s_gauss());
    /* one far value, the rest within 1e-7: the others agree on the 32
     * bits sorted on, one run of n - 1 rows (past 4096 at n = 4099) */
    case K_CLUSTER: return i == 0 ? 1e6 : 1.0 + 1e-7 * s_unif();
    default: return 1560 * (1 + 0.05 * (2 * s_unif() - 1)); /* K_NARROW: shares leading bits */
    }
}

static void s_fill(double *c, size_t n, int kind, double *dep, double w)
{
    for (size_t i = 0; i < n; i++)
        c[i] = s_value(kind, i) + (dep ? w * dep[i] : 0);
}

/* both implementations on copies of z (m columns of n); every output
 * compared bit for bit */
static void s_same(const double *z, size_t n, size_t k, size_t ny)
{
    size_t m = k + ny;
    double *a = malloc(n * m * sizeof *a), *b = malloc(n * m * sizeof *b), *ca[16], *cb[16];
    corrsens *oa[8], *ob[8];
    char wa[8][200], wb[8][200], ea[200] = "", eb[200] = "";
    assert_non_null(a);
    assert_non_null(b);
    memcpy(a, z, n * m * sizeof *a);
    memcpy(b, z, n * m * sizeof *b);
    for (size_t j = 0; j < m; j++) {
        ca[j] = a + j * n;
        cb[j] = b + j * n;
    }
    int ra = corrsens_compute_cols(ca, n, k, ny, oa, wa[0], sizeof wa[0], ea, sizeof ea);
    int rb = ref_compute_cols(cb, n, k, ny, ob, wb[0], sizeof wb[0], eb, sizeof eb);
    assert_int_equal(ra, rb);
    assert_string_equal(ea, eb);
    if (ra == TS_OK)
        assert_memory_equal(a, b, n * m * sizeof *a); /* the midranks */
    for (size_t y = 0; y < ny; y++) {
        assert_string_equal(wa[y], wb[y]);
        assert_int_equal(oa[y] == NULL, ob[y] == NULL);
        if (!oa[y])
            continue;
        assert_int_equal(oa[y]->n, ob[y]->n);
        assert_int_equal(oa[y]->have_partial, ob[y]->have_partial);
        assert_memory_equal(oa[y]->pearson, ob[y]->pearson, k * sizeof(double));
        assert_memory_equal(oa[y]->spearman, ob[y]->spearman, k * sizeof(double));
        assert_memory_equal(oa[y]->partial, ob[y]->partial, k * sizeof(double));
        assert_memory_equal(oa[y]->partial_rank, ob[y]->partial_rank, k * sizeof(double));
        assert_memory_equal(oa[y]->src, ob[y]->src, k * sizeof(double));
        assert_memory_equal(&oa[y]->r2, &ob[y]->r2, sizeof(double));
        assert_memory_equal(&oa[y]->r2_rank, &ob[y]->r2_rank, sizeof(double));
        corrsens_destroy(&oa[y]);
        corrsens_destroy(&ob[y]);
    }
    free(a);
    free(b);
}

/* midranks by a comparison sort (gsl_sort_index; -0 and +0 one value) */
static void s_sort_ranks(const double *x, size_t n, double *r)
{
    size_t *p = malloc(n * sizeof *p);
    assert_non_null(p);
    gsl_sort_index(p, x, 1, n);
    for (size_t i = 0; i < n;) {
        size_t j = i;
        while (j + 1 < n && x[p[j + 1]] == x[p[i]])
            j++;
        for (size_t t = i; t <= j; t++)
            r[p[t]] = 0.5 * (double)(i + j) + 1.0;
        i = j + 1;
    }
    free(p);
}

static void s_ranks_same(const double *x, size_t n)
{
    double *r = malloc(n * sizeof *r), *q = malloc(n * sizeof *q), *s = malloc(n * sizeof *s);
    struct corrsens_scratch *w = s_scratch_new(n);
    assert_true(r && q && s && w);
    assert_int_equal(corrsens_ranks(x, 1, n, r), TS_OK);
    s_ranks(x, 1, n, q, w);
    s_sort_ranks(x, n, s);
    assert_memory_equal(r, q, n * sizeof *r);
    assert_memory_equal(r, s, n * sizeof *r);
    s_scratch_free(w);
    free(r);
    free(q);
    free(s);
}

static const size_t g_ns[] = { 3, 4, 5, 7, 8, 13, 255, 256, 257, 1023, 1024, 1025, 2051, 4099 };

static void ranks_equal_a_sort_and_the_reference(void **state)
{
    (void)state;
    for (size_t t = 0; t < sizeof g_ns / sizeof g_ns[0]; t++)
        for (int kind = 0; kind < NKIND; kind++) {
            double *x = malloc(g_ns[t] * sizeof *x);
            assert_non_null(x);
            s_fill(x, g_ns[t], kind, NULL, 0);
            s_ranks_same(x, g_ns[t]);
            free(x);
        }
}

/* k factors of kinds kinds[j % nk], ny responses mixing them with noise */
static void s_study(size_t n, size_t k, size_t ny, const int *kinds, size_t nk, int rkind)
{
    double *z = malloc(n * (k + ny) * sizeof *z);
    assert_non_null(z);
    for (size_t j = 0; j < k; j++)
        s_fill(z + j * n, n, kinds[j % nk], j ? z : NULL, 0.3);
    for (size_t y = 0; y < ny; y++)
        s_fill(z + (k + y) * n, n, (rkind + (int)y) % NKIND, z + (y % k) * n, y % 2 ? -2.0 : 1.5);
    s_same(z, n, k, ny);
    free(z);
}

static void figures_equal_the_reference(void **state)
{
    (void)state;
    static const int normal[] = { K_NORMAL }, mixed[] = { K_NORMAL, K_UNIFORM, K_NARROW, K_LEVELS, K_TIES };
    static const int odd[] = { K_ZEROS, K_HUGE, K_TINY, K_WIDE, K_LOGN };
    for (size_t t = 0; t < sizeof g_ns / sizeof g_ns[0]; t++)
        for (size_t k = 1; k <= 9; k += 4)
            for (size_t ny = 1; ny <= 4; ny += 3) {
                s_study(g_ns[t], k, ny, normal, 1, K_NORMAL);
                s_study(g_ns[t], k, ny, mixed, 5, (int)(t % NKIND));
                s_study(g_ns[t], k, ny, odd, 5, (int)((t + 3) % NKIND));
            }
}

/* a constant factor, a constant response, a response not finite, -0/+0
 * as the only values: the same errors and reasons */
static void refusals_equal_the_reference(void **state)
{
    (void)state;
    size_t n = 300, k = 3, ny = 3;
    double *z = malloc(n * (k + ny) * sizeof *z);
    assert_non_null(z);
    for (int c = 0; c < 5; c++) {
        for (size_t j = 0; j < k + ny; j++)
            s_fill(z + j * n, n, K_NORMAL, NULL, 0);
        if (c == 0)
            for (size_t i = 0; i < n; i++)
                z[1 * n + i] = 2.5; /* a constant factor */
        if (c == 1)
            for (size_t i = 0; i < n; i++)
                z[(k + 1) * n + i] = i % 2 ? 0.0 : -0.0; /* a constant response (signed zeros) */
        if (c == 2) {
            z[(k + 0) * n + 17] = NAN;
            z[(k + 2) * n + 299] = INFINITY;
        }
        if (c == 3)
            z[0 * n + 5] = -INFINITY; /* a factor not finite */
        if (c == 4)
            for (size_t i = 0; i < n; i++)
                z[(k + 2) * n + i] = z[0 * n + i]; /* a response equal to a factor */
        s_same(z, n, k, ny);
    }
    free(z);
}

/* the shape of a LifeSat sensitivity section: 200 000 rows, 9 factors, 4
 * responses */
static void many_rows_equal_the_reference(void **state)
{
    (void)state;
    static const int kinds[] = { K_NARROW, K_NORMAL, K_UNIFORM, K_NORMAL, K_NARROW, K_TIES };
    s_study(200000, 9, 4, kinds, 6, K_NORMAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ranks_equal_a_sort_and_the_reference),
        cmocka_unit_test(figures_equal_the_reference),
        cmocka_unit_test(refusals_equal_the_reference),
        cmocka_unit_test(many_rows_equal_the_reference),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
