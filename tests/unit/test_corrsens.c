/* test_corrsens.c - sampled sensitivity against a regression worked by hand
 * on five rows (x1 = 1..5, x2 = 2 1 4 3 6, y = 4 3 8 9 12):
 *   S11 = 10, S22 = 74/5, S12 = 10, S1y = 22, S2y = 134/5, Syy = 274/5;
 *   least squares y = b0 + 6/5 x1 + x2, R^2 = 133/137;
 *   SRC_j = b_j sqrt(Sjj / Syy); partial r_1y.2 = sqrt(108/145), r_2y.1 = sqrt(3)/2;
 *   ranks x1 1 2 3 4 5, x2 2 1 4 3 5, y 2 1 3 4 5: Spearman 9/10 both,
 *   PRCC 3/sqrt(19) both, rank R^2 9/10. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "num/corrsens.h"
#include "tests/unit/near.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const double X[10] = { 1, 2, 2, 1, 3, 4, 4, 3, 5, 6 };
static const double Y[5] = { 4, 3, 8, 9, 12 };

static void the_hand_regression(void **state)
{
    (void)state;
    corrsens *c = NULL;
    assert_int_equal(corrsens_compute(X, Y, 5, 2, &c, NULL, 0), TS_OK);
    assert_true(c->have_partial);
    assert_near(c->pearson[0], 22 / sqrt(548.0), 1e-14);
    assert_near(c->pearson[1], 134 / sqrt(20276.0), 1e-14);
    assert_near(c->spearman[0], 0.9, 1e-14);
    assert_near(c->spearman[1], 0.9, 1e-14);
    assert_near(c->src[0], 1.2 * sqrt(10 / (274 / 5.0)), 1e-13);
    assert_near(c->src[1], 1.0 * sqrt((74 / 5.0) / (274 / 5.0)), 1e-13);
    assert_near(c->r2, 133.0 / 137.0, 1e-13);
    assert_near(c->partial[0], sqrt(108.0 / 145.0), 1e-13);
    assert_near(c->partial[1], sqrt(3.0) / 2, 1e-13);
    assert_near(c->partial_rank[0], 3 / sqrt(19.0), 1e-13);
    assert_near(c->partial_rank[1], 3 / sqrt(19.0), 1e-13);
    assert_near(c->r2_rank, 0.9, 1e-13);
    {
        const char *names[2] = { "x1", "x2" };
        cJSON *j = corrsens_json(c, names, "y");
        const cJSON *f = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "factors"), 1);
        assert_string_equal(cJSON_GetObjectItem(j, "kind")->valuestring, "sensitivity");
        assert_near(cJSON_GetObjectItem(f, "partial")->valuedouble, sqrt(3.0) / 2, 1e-13);
        cJSON_Delete(j);
    }
    corrsens_destroy(&c);
    assert_null(c);
}

static void ties_share_their_mean_rank(void **state)
{
    (void)state;
    double x[6] = { 3, 1, 3, 2, 3, 0 }, r[6];
    assert_int_equal(corrsens_ranks(x, 1, 6, r), TS_OK);
    assert_near(r[0], 5, 0);
    assert_near(r[2], 5, 0);
    assert_near(r[4], 5, 0);
    assert_near(r[1], 2, 0);
    assert_near(r[3], 3, 0);
    assert_near(r[5], 1, 0);
    /* -0 and +0 are one value (a tie), negatives below them, a strided column */
    double y[12] = { 0.0, 9, -0.0, 9, 1, 9, 1, 9, -2, 9, -1e-300, 9 }, q[6];
    assert_int_equal(corrsens_ranks(y, 2, 6, q), TS_OK);
    assert_near(q[0], 3.5, 0);
    assert_near(q[1], 3.5, 0);
    assert_near(q[2], 5.5, 0);
    assert_near(q[3], 5.5, 0);
    assert_near(q[4], 1, 0);
    assert_near(q[5], 2, 0);
}

/* A response that is an exact linear function of independent factors (a
 * deterministic model, the first thing a sampling study is checked on):
 * y = 2 x1 + x2 over the 3 x 3 grid of -1, 0, 1. The inputs are not
 * collinear, so the fit and the partials exist: SRC 2/sqrt(5), 1/sqrt(5),
 * R^2 1, partial correlations 1 (y less its fit on x2 is 2 x1). And y = x^3
 * on x = -2 -1 -1 0 1 1 2: the ranks of y are those of x, so Spearman,
 * PRCC and the rank R^2 are 1; Pearson 36/sqrt(12 * 132). */
static void an_exact_fit_has_its_partials(void **state)
{
    (void)state;
    double x[18], y[9], u[7] = { -2, -1, -1, 0, 1, 1, 2 }, v[7];
    size_t i = 0;
    corrsens *c = NULL;
    for (int a = -1; a <= 1; a++)
        for (int b = -1; b <= 1; b++, i++) {
            x[2 * i] = a;
            x[2 * i + 1] = b;
            y[i] = 2 * a + b;
        }
    assert_int_equal(corrsens_compute(x, y, 9, 2, &c, NULL, 0), TS_OK);
    assert_true(c->have_partial);
    assert_near(c->pearson[0], 2 / sqrt(5.0), 1e-15);
    assert_near(c->pearson[1], 1 / sqrt(5.0), 1e-15);
    assert_near(c->src[0], 2 / sqrt(5.0), 1e-15);
    assert_near(c->src[1], 1 / sqrt(5.0), 1e-15);
    assert_near(c->r2, 1, 1e-15);
    assert_near(c->partial[0], 1, 1e-15);
    assert_near(c->partial[1], 1, 1e-15);
    assert_true(c->r2_rank > 0.99 && c->r2_rank < 1); /* ties in y: not rank-exact */
    corrsens_destroy(&c);
    for (int j = 0; j < 7; j++)
        v[j] = u[j] * u[j] * u[j];
    assert_int_equal(corrsens_compute(u, v, 7, 1, &c, NULL, 0), TS_OK);
    assert_near(c->pearson[0], 36 / sqrt(12.0 * 132), 1e-15);
    assert_near(c->partial[0], 36 / sqrt(12.0 * 132), 1e-15);
    assert_near(c->src[0], 36 / sqrt(12.0 * 132), 1e-15);
    assert_near(c->r2, 36.0 * 36 / (12.0 * 132), 1e-15);
    assert_near(c->spearman[0], 1, 1e-15);
    assert_near(c->partial_rank[0], 1, 1e-15);
    assert_near(c->r2_rank, 1, 1e-15);
    corrsens_destroy(&c);
}

static void collinear_inputs_give_no_partials(void **state)
{
    (void)state;
    double x[10] = { 1, 2, 2, 4, 3, 6, 4, 8, 5, 10 }; /* x2 = 2 x1 */
    corrsens *c = NULL;
    char err[TS_ERRLEN];
    assert_int_equal(corrsens_compute(x, Y, 5, 2, &c, err, sizeof err), TS_OK);
    assert_false(c->have_partial);
    assert_true(isnan(c->src[0]) && isnan(c->r2) && isnan(c->partial_rank[1]));
    assert_near(c->pearson[0], c->pearson[1], 1e-14);
    corrsens_destroy(&c);
    double yc[5] = { 1, 1, 1, 1, 1 };
    assert_int_equal(corrsens_compute(X, yc, 5, 2, &c, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "the response is constant"));
    assert_int_equal(corrsens_compute(X, Y, 2, 2, &c, err, sizeof err), TS_EINVAL);
}

/* midranks by a comparison sort, the reference for the radix ranks */
typedef struct {
    double v;
    size_t i;
} s_vi;

static int s_cmp_vi(const void *a, const void *b)
{
    double u = ((const s_vi *)a)->v, v = ((const s_vi *)b)->v;
    return (u > v) - (u < v); /* -0 == +0 */
}

static void s_ref_ranks(const double *x, size_t n, double *r)
{
    s_vi *p = malloc(n * sizeof *p);
    assert_non_null(p);
    for (size_t i = 0; i < n; i++)
        p[i] = (s_vi){ x[i], i };
    qsort(p, n, sizeof *p, s_cmp_vi);
    for (size_t i = 0; i < n;) {
        size_t j = i;
        while (j + 1 < n && p[j + 1].v == p[i].v)
            j++;
        for (size_t t = i; t <= j; t++)
            r[p[t].i] = 0.5 * (double)(i + j) + 1.0;
        i = j + 1;
    }
    free(p);
}

/* a deterministic uniform in (0, 1) and a normal (Box-Muller) */
static uint64_t s_rng = 88172645463325252ULL;
static double s_unif(void)
{
    s_rng ^= s_rng << 13;
    s_rng ^= s_rng >> 7;
    s_rng ^= s_rng << 17;
    return ((double)(s_rng >> 11) + 0.5) / 9007199254740992.0;
}
static double s_norm(void)
{
    return sqrt(-2 * log(s_unif())) * cos(6.283185307179586 * s_unif());
}

/* every kind of column the radix ranks meet: spread normals, a narrow
 * range (the keys share their leading bits), values rounded to a grid
 * (runs of neighbours for the insertion sort and qsort), a discrete input
 * (runs longer than the radix threshold), signed zeros, a constant */
static void radix_ranks_equal_a_sort(void **state)
{
    (void)state;
    enum { N = 30000, KINDS = 7 };
    double *x = malloc(N * sizeof *x), *r = malloc(N * sizeof *r), *q = malloc(N * sizeof *q);
    assert_true(x && r && q);
    for (int kind = 0; kind < KINDS; kind++) {
        for (size_t i = 0; i < N; i++) {
            double z = s_norm();
            switch (kind) {
            case 0: x[i] = z * 1e3; break;
            case 1: x[i] = 1560.0 * (1 + 0.05 * (2 * s_unif() - 1)); break;
            case 2: x[i] = 121920.0 + round(250.0 * z); break;
            case 3: x[i] = round(z * 100) / 100; break;
            case 4: x[i] = (double)(int)(5 * s_unif()); break;
            case 5: x[i] = i % 3 == 0 ? 0.0 : i % 3 == 1 ? -0.0 : z; break;
            default: x[i] = 2.5; break;
            }
        }
        s_ref_ranks(x, N, q);
        assert_int_equal(corrsens_ranks(x, 1, N, r), TS_OK);
        for (size_t i = 0; i < N; i++)
            if (r[i] != q[i])
                fail_msg("kind %d row %zu: rank %g, the sort says %g", kind, i, r[i], q[i]);
    }
    free(x);
    free(r);
    free(q);
}

/* Spearman's rho and the PRCC at 7 x 10^5 rows against exact sums of the
 * integer (doubled) midranks: past ~5 x 10^5 rows the sums of the centred
 * rank products pass 2^53, and one plain sum of them lost ~1e-12 here
 * (4e-12 at 10^6 rows) */
static void rank_figures_are_exact_at_many_rows(void **state)
{
    (void)state;
    enum { N = 700000, K = 3, M = K + 1 };
    double *x = malloc(N * K * sizeof *x), *y = malloc(N * sizeof *y), *rk = malloc(N * M * sizeof *rk);
    long double C[M][M], R[M][2 * M];
    corrsens *c = NULL;
    assert_true(x && y && rk);
    for (size_t i = 0; i < N; i++) {
        for (size_t j = 0; j < K; j++)
            x[i * K + j] = s_norm() + (j ? 0.5 * x[i * K] : 0);
        y[i] = x[i * K] - 2 * x[i * K + 1] * x[i * K + 1] + 0.3 * x[i * K + 2] + s_norm();
    }
    assert_int_equal(corrsens_compute(x, y, N, K, &c, NULL, 0), TS_OK);
    for (size_t a = 0; a < M; a++)
        assert_int_equal(corrsens_ranks(a < K ? x + a : y, a < K ? K : 1, N, rk + a * N), TS_OK);
    for (size_t a = 0; a < M; a++)
        for (size_t b = 0; b <= a; b++) {
            __int128 t = 0;
            for (size_t i = 0; i < N; i++)
                t += (__int128)((long long)(2 * rk[a * N + i]) - (N + 1)) *
                     ((long long)(2 * rk[b * N + i]) - (N + 1));
            C[a][b] = C[b][a] = (long double)t;
        }
    for (size_t a = 0; a < M; a++)
        for (size_t b = 0; b < M; b++) {
            R[a][b] = C[a][b] / sqrtl(C[a][a] * C[b][b]);
            R[a][M + b] = a == b;
        }
    for (size_t j = 0; j < K; j++)
        assert_near(c->spearman[j], (double)R[j][K], 2e-15);
    for (size_t p = 0; p < M; p++) { /* Gauss-Jordan: R's right half becomes the inverse */
        long double d = R[p][p];
        for (size_t b = 0; b < 2 * M; b++)
            R[p][b] /= d;
        for (size_t a = 0; a < M; a++)
            if (a != p) {
                long double f = R[a][p];
                for (size_t b = 0; b < 2 * M; b++)
                    R[a][b] -= f * R[p][b];
            }
    }
    for (size_t j = 0; j < K; j++)
        assert_near(c->partial_rank[j], (double)(-R[j][M + K] / sqrtl(R[j][M + j] * R[K][M + K])), 2e-15);
    corrsens_destroy(&c);
    free(x);
    free(y);
    free(rk);
}

/* corrsens_compute_cols: several responses at once give what each gives
 * alone; a constant one is refused alone, a constant factor refuses all */
static void many_responses_at_once(void **state)
{
    (void)state;
    enum { N = 5000, K = 3, NY = 3 };
    double *z = malloc(N * (K + NY) * sizeof *z), *x = malloc(N * K * sizeof *x), *y = malloc(N * NY * sizeof *y);
    double *col[K + NY];
    corrsens *out[NY], *one = NULL;
    char why[NY][TS_ERRLEN], err[TS_ERRLEN];
    assert_true(z && x && y);
    for (size_t i = 0; i < N; i++) {
        for (size_t j = 0; j < K; j++)
            x[i * K + j] = round(10 * s_norm()) / 10; /* ties */
        y[0 * N + i] = x[i * K] + 2 * x[i * K + 1] + s_norm();
        y[1 * N + i] = 0.1; /* its sum is not 0.1 N */
        y[2 * N + i] = exp(x[i * K + 2]) - x[i * K];
    }
    for (size_t a = 0; a < K + NY; a++) {
        col[a] = z + a * N;
        for (size_t i = 0; i < N; i++)
            col[a][i] = a < K ? x[i * K + a] : y[(a - K) * N + i];
    }
    assert_int_equal(corrsens_compute_cols(col, N, K, NY, out, why[0], TS_ERRLEN, err, sizeof err), TS_OK);
    assert_null(out[1]);
    assert_non_null(strstr(why[1], "the response is constant"));
    for (size_t r = 0; r < NY; r += 2) {
        assert_non_null(out[r]);
        assert_int_equal(corrsens_compute(x, y + r * N, N, K, &one, err, sizeof err), TS_OK);
        assert_int_equal(out[r]->n, N);
        assert_near(out[r]->r2, one->r2, 1e-15);
        assert_near(out[r]->r2_rank, one->r2_rank, 1e-15);
        for (size_t j = 0; j < K; j++) {
            assert_near(out[r]->pearson[j], one->pearson[j], 1e-15);
            assert_near(out[r]->spearman[j], one->spearman[j], 1e-15);
            assert_near(out[r]->partial[j], one->partial[j], 1e-15);
            assert_near(out[r]->partial_rank[j], one->partial_rank[j], 1e-15);
            assert_near(out[r]->src[j], one->src[j], 1e-15);
        }
        corrsens_destroy(&one);
        corrsens_destroy(&out[r]);
    }
    for (size_t i = 0; i < N; i++)
        col[1][i] = 3.0;
    assert_int_equal(corrsens_compute_cols(col, N, K, NY, out, NULL, 0, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "factor 2 is constant"));
    for (size_t r = 0; r < NY; r++)
        assert_null(out[r]);
    free(z);
    free(x);
    free(y);
}

/* Responses at the ends of a double's range: x 1e153 (the sums of squares
 * multiplied past 1e308: Pearson r was NaN), x 1e-200 (the squares
 * underflowed: "the response is constant") and values near +-1e308 (the
 * sums overflow). Exact r from the rows' doubles in rational arithmetic. */
static void extreme_magnitudes_keep_their_correlations(void **state)
{
    enum { N = 1000 };
    double *x = malloc(N * sizeof *x), *y[4];
    corrsens *out[4];
    char why[4 * 128], err[TS_ERRLEN];
    (void)state;
    for (int k = 0; k < 4; k++)
        y[k] = malloc(N * sizeof *y[k]);
    for (size_t i = 0; i < N; i++) {
        x[i] = (double)(i % 37) / 37.0;
        y[0][i] = 1e153 * x[i] + 1e152 * (double)((i * 7) % 11);
        y[1][i] = 1e-200 * x[i];
        y[2][i] = (i % 2 ? 1.7e308 : -1.7e308) * (0.5 + 0.5 * x[i]);
        y[3][i] = 3 * x[i] + 0.1;
    }
    double *cols[5] = { x, y[0], y[1], y[2], y[3] };
    assert_int_equal(corrsens_compute_cols(cols, N, 1, 4, out, why, 128, err, sizeof err), TS_OK);
    for (int k = 0; k < 4; k++)
        assert_non_null(out[k]);
    assert_near(out[0]->pearson[0], 0.67450024398981227, 1e-14);
    assert_near(out[1]->pearson[0], 1.0, 1e-15);
    assert_near(out[3]->pearson[0], 1.0, 1e-15);
    assert_near(out[2]->pearson[0], -0.0016845173845668207, 1e-16);
    for (int k = 0; k < 4; k++)
        corrsens_destroy(&out[k]);
    free(x);
    for (int k = 0; k < 4; k++)
        free(y[k]);
}

/* A large offset and a small spread: 1e15 + 0.1 x (the values are
 * multiples of 1/8). The block sums of the mean lost units where the
 * spread is 0.1, and the deviations about that mean gave r 0.666; exact
 * (rational arithmetic on the rows' doubles) 0.82701228282880688, and
 * 0.81015245340187738 against the factor 1e15 + x. */
static void an_offset_of_1e15_costs_no_digits_of_r(void **state)
{
    enum { N = 1000 };
    double *x = malloc(N * sizeof *x), *y = malloc(N * sizeof *y), *z = malloc(N * sizeof *z);
    corrsens *out[1];
    char why[128], err[TS_ERRLEN];
    (void)state;
    for (size_t i = 0; i < N; i++) {
        x[i] = (double)(i % 37) / 37.0;
        y[i] = 1e15 + x[i] * 1e-1;
        z[i] = 1e15 + x[i]; /* the factor with an offset too */
    }
    double *cols[2] = { x, y };
    assert_int_equal(corrsens_compute_cols(cols, N, 1, 1, out, why, 128, err, sizeof err), TS_OK);
    assert_near(out[0]->pearson[0], 0.82701228282880688, 1e-14);
    corrsens_destroy(&out[0]);
    for (size_t i = 0; i < N; i++) { /* the call ranked its columns in place */
        x[i] = (double)(i % 37) / 37.0;
        y[i] = 1e15 + x[i] * 1e-1;
    }
    double *cols2[2] = { z, y };
    assert_int_equal(corrsens_compute_cols(cols2, N, 1, 1, out, why, 128, err, sizeof err), TS_OK);
    assert_near(out[0]->pearson[0], 0.81015245340187738, 1e-14);
    corrsens_destroy(&out[0]);
    free(x);
    free(y);
    free(z);
}

/* Responses linear in a factor (and in a second one every third case):
 * r^2 B_xx B_yy = B_xy^2 to the last bits, and r or R^2 rounded past 1
 * (54 correlations of 1.0000000000000002 in magnitude, 90 R^2 above 1 in
 * these 291 cases). Every figure stays in its range. */
static void correlations_and_fits_stay_within_1(void **state)
{
    enum { N = 500 };
    double *x = malloc(N * sizeof *x), *x2 = malloc(N * sizeof *x2), *y = malloc(N * sizeof *y);
    corrsens *out[1];
    char why[128], err[TS_ERRLEN];
    (void)state;
    for (int t = 1; t < 300; t++) {
        if (t % 37 == 0)
            continue; /* x constant */
        for (size_t i = 0; i < N; i++) {
            x[i] = (double)((i * (size_t)t) % 37) / 37.0 + t;
            x2[i] = (double)((i * 13 + (size_t)t) % 23);
            y[i] = (t * 0.37) * x[i] + 0.1 * t + (t % 3 == 0 ? 0.5 * x2[i] : 0);
        }
        double *cols[3] = { x, x2, y };
        assert_int_equal(corrsens_compute_cols(cols, N, 2, 1, out, why, 128, err, sizeof err), TS_OK);
        assert_non_null(out[0]);
        for (int j = 0; j < 2; j++) {
            assert_true(fabs(out[0]->pearson[j]) <= 1);
            assert_true(fabs(out[0]->spearman[j]) <= 1);
            assert_true(!(fabs(out[0]->partial[j]) > 1));
        }
        assert_true(out[0]->r2 >= 0 && out[0]->r2 <= 1);
        assert_true(out[0]->r2_rank >= 0 && out[0]->r2_rank <= 1);
        corrsens_destroy(&out[0]);
    }
    free(x);
    free(x2);
    free(y);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_hand_regression),
        cmocka_unit_test(ties_share_their_mean_rank),
        cmocka_unit_test(collinear_inputs_give_no_partials),
        cmocka_unit_test(an_exact_fit_has_its_partials),
        cmocka_unit_test(radix_ranks_equal_a_sort),
        cmocka_unit_test(rank_figures_are_exact_at_many_rows),
        cmocka_unit_test(many_responses_at_once),
        cmocka_unit_test(extreme_magnitudes_keep_their_correlations),
        cmocka_unit_test(an_offset_of_1e15_costs_no_digits_of_r),
        cmocka_unit_test(correlations_and_fits_stay_within_1),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
