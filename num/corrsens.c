/* corrsens.c - see corrsens.h. */
#include "num/corrsens.h"

#include "base/bigbuf.h"
#include "base/err.h"
#include "num/ksum.h"
#include "num/select.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define EINV(...) ts_err(err, errlen, TS_EINVAL, __VA_ARGS__)

/* Ranks by an LSD radix sort of the values' order-preserving keys
 * (select_key; -0 keyed as +0, so equal keys are exactly equal values):
 * linear in n, where a comparison sort of a strided column was most of
 * the report's time at 10^6 rows. The sort moves one 64-bit word a row,
 * 32 bits of the key over the row number (n < 2^32): the 32 bits after
 * those every key of the column shares (a narrow range such as a mass of
 * 1560 kg +- 5 % shares its sign, exponent and leading mantissa bits),
 * three passes of 11, 11 and 10 bits, their histograms counted as the
 * words are written (each key made once),
 * passes where every row has the same digit skipped. The key's remaining
 * 32 bits are kept a row beside them. The words go to and fro between
 * the scratch and the ranks' own column: its values are not read again
 * once their keys are made (ranked in place, a value is read before its
 * word is written over it), and the ranks are written last. Rows whose
 * keys agree on the 32 bits sorted on (close neighbours, or ties) are
 * then put in order by the remaining bits, run by run, in place: an
 * insertion sort for short runs, qsort for longer ones, the same radix
 * sort for the longest (through a buffer of the run's size, allocated
 * then: a cluster of rows that close is rare), none for a run of one
 * value (a tie). When no key of the column has bits past the 32
 * sorted on (small integers, short binary fractions: discrete levels),
 * every run is a tie, ranked without those bits. 12 bytes of scratch a
 * row (8 for the words, 4 for the remaining bits: two blocks). */
#define RADIX 2048
#define SHORT_RUN 24
#define LONG_RUN 4096

struct corrsens_scratch {
    size_t cap;
    uint64_t *a;
    uint32_t *low;          /* a row's key bits past those sorted on */
    uint32_t cnt[3][RADIX]; /* n < 2^32 */
};

static void s_scratch_free(struct corrsens_scratch *w)
{
    if (!w)
        return;
    bigbuf_free(w->a);
    bigbuf_free(w->low);
    free(w);
}

/* In huge pages once a block passes 1 MB (bigbuf_alloc: one page fault
 * for 200 000 rows' words, not one a 4 KB page, which on a virtual
 * machine cost the section more than its sort). */
static struct corrsens_scratch *s_scratch_new(size_t n)
{
    struct corrsens_scratch *w = calloc(1, sizeof *w);
    size_t c = n ? n : 1;
    if (!w)
        return NULL;
    w->cap = n;
    if (!(w->a = bigbuf_alloc(c * sizeof *w->a)) || !(w->low = bigbuf_alloc(c * sizeof *w->low))) {
        s_scratch_free(w);
        return NULL;
    }
    return w;
}

static inline uint64_t s_key(double v)
{
    return select_key(v == 0.0 ? 0.0 : v);
}

static inline void s_count(uint32_t (*cnt)[RADIX], uint64_t v)
{
    cnt[0][(v >> 32) & (RADIX - 1)]++;
    cnt[1][(v >> 43) & (RADIX - 1)]++;
    cnt[2][v >> 54]++;
}

/* Stable sort of a[0..n) by the high 32 bits (b: scratch of n; cnt: the
 * digits' histograms, s_count of each word); returns the buffer that
 * holds the order. */
static uint64_t *s_sort_hi(uint64_t *a, uint64_t *b, size_t n, uint32_t (*cnt)[RADIX])
{
    static const unsigned sh[3] = { 32, 43, 54 };
    for (unsigned p = 0; p < 3 && n; p++) {
        uint32_t *c = cnt[p];
        if (c[(a[0] >> sh[p]) & (RADIX - 1)] == n)
            continue; /* one digit for all: nothing moves */
        for (uint32_t d = 0, sum = 0; d < RADIX; d++) {
            uint32_t t = c[d];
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

static int s_cmp_u64(const void *a, const void *b)
{
    uint64_t u = *(const uint64_t *)a, v = *(const uint64_t *)b;
    return (u > v) - (u < v);
}

/* Midranks of x[i * stride], i < n (n <= w->cap, n < 2^32), into r[i]; r
 * may be x itself when stride is 1. */
static void s_ranks(const double *x, size_t stride, size_t n, double *r, struct corrsens_scratch *w)
{
    uint64_t *rw = (uint64_t *)(void *)r, *p, lo = UINT64_MAX, hi = 0, low = 0;
    unsigned c = 0;
    /* the bits every key shares lead; the 32 after them are sorted on */
    for (size_t i = 0; i < n; i++) {
        uint64_t k = s_key(x[i * stride]);
        rw[i] = k;
        lo = k < lo ? k : lo;
        hi = k > hi ? k : hi;
    }
    if (n && lo != hi)
        while (c < 32 && !(((lo ^ hi) << c) >> 63))
            c++;
    memset(w->cnt, 0, sizeof w->cnt);
    for (size_t i = 0; i < n; i++) {
        uint64_t k = rw[i] << c;
        w->low[i] = (uint32_t)k;
        low |= k << 31 << 1; /* the bits not sorted on */
        rw[i] = ((k >> 32) << 32) | (uint64_t)i;
        s_count(w->cnt, rw[i]);
    }
    /* three passes end in the scratch; the words are moved there when
     * fewer did (r takes the ranks) */
    if ((p = s_sort_hi(rw, w->a, n, w->cnt)) == rw) {
        memcpy(w->a, rw, n * sizeof *w->a);
        p = w->a;
    }
    for (size_t s = 0; s < n;) {
        size_t e = s + 1;
        while (e < n && (p[e] >> 32) == (p[s] >> 32))
            e++;
        if (e - s == 1) {
            r[p[s] & 0xffffffffu] = (double)s + 1.0;
            s = e;
            continue;
        }
        if (!low) { /* no key has bits past those sorted on: a run is a tie */
            double rank = (double)s + 0.5 * (double)(e - s - 1) + 1.0;
            for (size_t t = s; t < e; t++)
                r[p[t] & 0xffffffffu] = rank;
            s = e;
            continue;
        }
        /* the run s..e by the key's bits after those, in place as (those
         * bits, row) */
        uint64_t *o = p + s, *tmp, same = 1;
        size_t L = e - s;
        for (size_t t = 0; t < L; t++) {
            uint64_t row = o[t] & 0xffffffffu;
            o[t] = ((uint64_t)w->low[row] << 32) | row;
            same &= (o[t] >> 32) == (o[0] >> 32);
        }
        if (same) { /* one value: a tie, in any order */
        } else if (L <= SHORT_RUN) {
            for (size_t t = 1; t < L; t++) {
                uint64_t v = o[t];
                size_t u = t;
                for (; u > 0 && (o[u - 1] >> 32) > (v >> 32); u--)
                    o[u] = o[u - 1];
                o[u] = v;
            }
        } else if (L <= LONG_RUN || !(tmp = bigbuf_alloc(L * sizeof *tmp))) {
            qsort(o, L, sizeof *o, s_cmp_u64);
        } else { /* the radix sort again, through a buffer of its own */
            memset(w->cnt, 0, sizeof w->cnt);
            for (size_t t = 0; t < L; t++)
                s_count(w->cnt, o[t]);
            uint64_t *q = s_sort_hi(o, tmp, L, w->cnt);
            if (q != o)
                memcpy(o, q, L * sizeof *o);
            bigbuf_free(tmp);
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

int corrsens_ranks(const double *x, size_t stride, size_t n, double *r)
{
    struct corrsens_scratch *w;
    if (n > UINT32_MAX || !(w = s_scratch_new(n)))
        return TS_ENOMEM;
    s_ranks(x, stride, n, r, w);
    s_scratch_free(w);
    return TS_OK;
}

/* Sums of many terms: blocks of BLOCK rows summed plainly, the blocks'
 * sums added with Neumaier's compensation; the error is that of a
 * BLOCK-term sum (a plain sum of 10^6 rank products lost 4e-12 of
 * Spearman's rho, gsl_stats_correlation's running means about 1e-16). */
#define BLOCK 256

/* Four dot products over L rows, u[p] . v[p] for p < 4, each in four
 * running sums (rows t = 0, 1, 2, 3 mod 4, the rows past the last multiple
 * of 4 into the first), added as (s0 + s1) + (s2 + s3): the sums of one
 * product at a time, four products interleaved so that one pass keeps
 * sixteen independent sums in flight, two a vector where the compiler has
 * vectors (GCC, clang: SSE2 on x86-64, the same operations lane by lane
 * in the same order, so the same bits). */
#if defined(__GNUC__)
typedef double s_v2 __attribute__((vector_size(16)));

static inline s_v2 s_ld(const double *p)
{
    s_v2 v;
    memcpy(&v, p, sizeof v);
    return v;
}

static void s_dot4(const double *const *u, const double *const *v, size_t L, double *out)
{
    s_v2 a0 = { 0, 0 }, b0 = a0, a1 = a0, b1 = a0, a2 = a0, b2 = a0, a3 = a0, b3 = a0;
    size_t t = 0;
    for (; t + 4 <= L; t += 4) {
        a0 += s_ld(u[0] + t) * s_ld(v[0] + t);
        b0 += s_ld(u[0] + t + 2) * s_ld(v[0] + t + 2);
        a1 += s_ld(u[1] + t) * s_ld(v[1] + t);
        b1 += s_ld(u[1] + t + 2) * s_ld(v[1] + t + 2);
        a2 += s_ld(u[2] + t) * s_ld(v[2] + t);
        b2 += s_ld(u[2] + t + 2) * s_ld(v[2] + t + 2);
        a3 += s_ld(u[3] + t) * s_ld(v[3] + t);
        b3 += s_ld(u[3] + t + 2) * s_ld(v[3] + t + 2);
    }
    s_v2 a[4] = { a0, a1, a2, a3 }, b[4] = { b0, b1, b2, b3 };
    for (int p = 0; p < 4; p++) {
        double s0 = a[p][0];
        for (size_t r = t; r < L; r++)
            s0 += u[p][r] * v[p][r];
        out[p] = (s0 + a[p][1]) + (b[p][0] + b[p][1]);
    }
}
#else
static void s_dot4(const double *const *u, const double *const *v, size_t L, double *out)
{
    for (int p = 0; p < 4; p++) {
        const double *x = u[p], *y = v[p];
        double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
        size_t t = 0;
        for (; t + 4 <= L; t += 4) {
            s0 += x[t] * y[t];
            s1 += x[t + 1] * y[t + 1];
            s2 += x[t + 2] * y[t + 2];
            s3 += x[t + 3] * y[t + 3];
        }
        for (; t < L; t++)
            s0 += x[t] * y[t];
        out[p] = (s0 + s1) + (s2 + s3);
    }
}
#endif

/* The mean of c[0..n): blocks of BLOCK rows summed plainly (four blocks
 * at once, each its own sum in row order), the block sums added in order
 * with compensation; a constant column's mean is its value. */
static double s_mean(const double *c, size_t n)
{
    ksum t = { 0, 0 };
    size_t i = 0, r = 1;
    for (; i + 4 * BLOCK <= n; i += 4 * BLOCK) {
        double b0 = 0, b1 = 0, b2 = 0, b3 = 0;
        for (size_t q = 0; q < BLOCK; q++) {
            b0 += c[i + q];
            b1 += c[i + BLOCK + q];
            b2 += c[i + 2 * BLOCK + q];
            b3 += c[i + 3 * BLOCK + q];
        }
        ksum_add(&t, b0);
        ksum_add(&t, b1);
        ksum_add(&t, b2);
        ksum_add(&t, b3);
    }
    for (; i < n; i += BLOCK) {
        size_t e = n - i < BLOCK ? n : i + BLOCK;
        double b = 0;
        for (size_t q = i; q < e; q++)
            b += c[q];
        ksum_add(&t, b);
    }
    while (r < n && c[r] == c[0])
        r++;
    return n && r == n ? c[0] /* a constant column: its sums are exactly 0 */
                       : ksum_value(&t) / (double)n;
}

/* Deviations from a column's mean past 2^200 or below 2^-200 are scaled
 * by a power of 2 (exact) before their products are summed, so the sums
 * of squares and their products cannot overflow or underflow: a response
 * of 1e153 x over 1000 rows had B_yy B_xx = inf and Pearson r NaN, one of
 * 1e-200 x B_yy = 0 and "the response is constant". The deviations are
 * also less their own mean, cor, when it matters (as the ANOVA's): the
 * mean of values 1e15 + 0.1 x, summed in blocks of 256, was off by units
 * where the spread is 0.1, which added n cor^2 to B_yy and made r 0.666
 * where it is 0.827. A column within those bounds whose cor moves its
 * B by less than 2^-60 is not touched (its figures are the same bits as
 * ever). */
#define CS_BIG 0x1p200
#define CS_SMALL 0x1p-200

typedef struct {
    double pre, mean, cor, post; /* D = ((x pre - mean) - cor) post */
} cscale;

static cscale s_scale(const double *c, size_t n, double mean)
{
    cscale z = { 1.0, mean, 0.0, 1.0 };
    double md = 0;
    ksum t = { 0, 0 }, q = { 0, 0 };
    for (size_t i = 0; i < n; i++) {
        double d = c[i] - mean;
        md = fmax(md, fabs(d));
        ksum_add(&t, d);
        ksum_add(&q, d * d);
    }
    if (isfinite(mean) && md <= CS_BIG && (md >= CS_SMALL || md == 0)) {
        double cor = ksum_value(&t) / (double)n;
        if ((double)n * cor * cor > ksum_value(&q) * 0x1p-60)
            z.cor = cor;
        return z;
    }
    if (!isfinite(mean) || !isfinite(md)) { /* the sums overflow: about x 2^-64 */
        ksum u = { 0, 0 };
        for (size_t i = 0; i < n; i++)
            ksum_add(&u, c[i] * 0x1p-64);
        z.pre = 0x1p-64;
        z.mean = ksum_value(&u) / (double)n;
    }
    t.s = t.c = 0;
    md = 0;
    for (size_t i = 0; i < n; i++) {
        double d = c[i] * z.pre - z.mean;
        md = fmax(md, fabs(d));
        ksum_add(&t, d);
    }
    z.cor = ksum_value(&t) / (double)n;
    if (md > 0 && isfinite(md))
        z.post = ldexp(1.0, -ilogb(md));
    return z;
}

/* A correlation rounded past +-1 (B_ab^2 = B_aa B_bb to the last bits: a
 * response linear in its factor gave r = 1.0000000000000002) is +-1; NaN
 * stays NaN. */
static double s_unit(double r)
{
    return r > 1 ? 1 : r < -1 ? -1 : r;
}

/* The correlation matrix C[m^2] of the columns col[0..m) of n rows: two
 * passes over the rows (the means, then, a block of rows at a time, the
 * centred block in a scratch and every pair's dot product over it, four
 * running sums a pair, four pairs at a time (s_dot4); pairs of two
 * responses, a >= k and b >= k, a != b, are left out and set to NaN:
 * nothing reads them). Pair by pair through gsl_stats_correlation this
 * made m (m + 1) / 2 strided passes, most of a 10^6-row report's time.
 * zero[a] = 1 when column a is constant (its row and column of C are then
 * NaN). */
static int s_corr(double *const *col, size_t n, size_t m, size_t k, double *C, size_t *zero)
{
    size_t np = 0, *pa = malloc(m * m * sizeof *pa);
    cscale *sc = malloc(m * sizeof *sc);
    double *mean = calloc(m, sizeof *mean), *B = calloc(m * m, sizeof *B), *D = malloc(m * BLOCK * sizeof *D);
    ksum *S = calloc(m * m, sizeof *S);
    if (!mean || !B || !D || !S || !pa || !sc) {
        free(sc);
        free(mean);
        free(B);
        free(D);
        free(S);
        free(pa);
        return TS_ENOMEM;
    }
    for (size_t a = 0; a < m; a++) {
        mean[a] = s_mean(col[a], n);
        sc[a] = s_scale(col[a], n, mean[a]);
    }
    /* the pairs computed, a * m + b with b <= a */
    for (size_t a = 0; a < m; a++)
        for (size_t b = 0; b <= a; b++)
            if (!(a >= k && b >= k && a != b))
                pa[np++] = a * m + b;
    for (size_t i = 0; i < n; i += BLOCK) {
        size_t L = n - i < BLOCK ? n - i : BLOCK;
        for (size_t a = 0; a < m; a++)
            if (sc[a].pre == 1.0 && sc[a].cor == 0.0 && sc[a].post == 1.0)
                for (size_t t = 0; t < L; t++)
                    D[a * BLOCK + t] = col[a][i + t] - mean[a];
            else
                for (size_t t = 0; t < L; t++)
                    D[a * BLOCK + t] = ((col[a][i + t] * sc[a].pre - sc[a].mean) - sc[a].cor) * sc[a].post;
        for (size_t q = 0; q < np; q += 4) {
            const double *u[4], *v[4];
            double d[4];
            for (size_t p = 0; p < 4; p++) {
                size_t e = pa[q + p < np ? q + p : q]; /* the last group padded with its first */
                u[p] = D + (e / m) * BLOCK;
                v[p] = D + (e % m) * BLOCK;
            }
            s_dot4(u, v, L, d);
            for (size_t p = 0; p < 4 && q + p < np; p++)
                ksum_add(&S[pa[q + p]], d[p]);
        }
    }
    for (size_t a = 0; a < m; a++)
        for (size_t b = 0; b <= a; b++)
            B[a * m + b] = ksum_value(&S[a * m + b]);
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
    free(pa);
    return TS_OK;
}

/* The factors' correlation matrix Rxx (k x k) and their correlations
 * with response column y, rxy, out of C */
static void s_fill_xy(const double *C, size_t ld, size_t y, size_t k, gsl_matrix *Rxx,
                      gsl_vector *rxy)
{
    for (size_t a = 0; a < k; a++) {
        gsl_vector_set(rxy, a, C[a * ld + y]);
        for (size_t b = 0; b < k; b++)
            gsl_matrix_set(Rxx, a, b, C[a * ld + b]);
    }
}

/* partial correlations and SRCs from the correlation matrix of the k
 * factors and one response, C[a * ld + b] (a, b < k) and C[a * ld + y]
 * (y the response's column), by the inverse P of the whole matrix; 0 if
 * it is singular */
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
        s_fill_xy(C, ld, y, k, Rxx, rxy);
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
    s_fill_xy(C, ld, y, k, Rxx, rxy);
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

int corrsens_compute_cols(double *const *col, size_t n, size_t k, size_t ny, corrsens **out,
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

int corrsens_compute(const double *x, const double *y, size_t n, size_t k, corrsens **out,
                     char *err, size_t errlen)
{
    size_t m = k + 1;
    double *z = NULL, **col = NULL;
    char why[TS_ERRLEN];
    int rc;
    *out = NULL;
    if (n < 3 || k < 1)
        return EINV("sensitivity needs at least 3 rows and 1 factor (got %zu rows, %zu factors)", n, k);
    z = malloc(n * m * sizeof *z);
    col = malloc(m * sizeof *col);
    if (!z || !col) {
        free(z);
        free(col);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    for (size_t a = 0; a < m; a++)
        col[a] = z + a * n;
    for (size_t i = 0; i < n; i++) {
        for (size_t j = 0; j < k; j++)
            col[j][i] = x[i * k + j];
        col[k][i] = y[i];
    }
    rc = corrsens_compute_cols(col, n, k, 1, out, why, sizeof why, err, errlen);
    if (rc == TS_OK && !*out)
        rc = EINV("%s", why);
    free(z);
    free(col);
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
