/* test_stats.c - Welford accumulators (NIST StRD NumAcc1-4, an offset of
 * 2^40), merging, percentiles (tied values give their value), the report's biased variance, footprint
 * and Clopper-Pearson reliability; an overflowing sum, or squares that
 * underflow, say why their figures are null. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_randist.h>

#include "base/err.h"
#include "num/stats.h"
#include "num/select.h"
#include "core/tables.h"

#define CLOSE(a, b, tol) assert_true(fabs((a) - (b)) <= (tol))
#define REL(a, b, tol) assert_true(fabs((a) - (b)) <= (tol) * fabs(b))

static void welford_matches_two_pass_long_double_on_a_million_values(void **state)
{
    enum { N = 1000000 };
    double *x = malloc(N * sizeof *x);
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    long double m = 0, ss = 0;
    stats_acc a, p[4];
    stats_summary s;
    (void)state;
    gsl_rng_set(g, 7);
    for (size_t i = 0; i < N; i++)
        x[i] = 1e6 + gsl_ran_gaussian(g, 0.25);
    for (size_t i = 0; i < N; i++)
        m += x[i];
    m /= N;
    for (size_t i = 0; i < N; i++)
        ss += (x[i] - m) * (x[i] - m);
    stats_acc_init(&a);
    for (int k = 0; k < 4; k++)
        stats_acc_init(&p[k]);
    for (size_t i = 0; i < N; i++) {
        stats_acc_add(&a, x[i]);
        stats_acc_add(&p[i % 4], x[i]); /* four interleaved partial streams */
    }
    stats_acc_summary(&a, &s);
    assert_int_equal(s.n, N);
    REL(s.mean, (double)m, 1e-13);
    REL(s.var, (double)(ss / (N - 1)), 1e-9);
    stats_acc_merge(&p[0], &p[1]);
    stats_acc_merge(&p[2], &p[3]);
    stats_acc_merge(&p[0], &p[2]);
    REL(p[0].m2, (double)ss, 1e-9);
    REL(p[0].shift + p[0].mean, (double)m, 1e-13);
    assert_true(p[0].min == a.min && p[0].max == a.max);
    CLOSE(s.se_mean, s.sd / 1000.0, 1e-15);
    CLOSE(s.se_sd, s.sd / sqrt(2.0 * (N - 1)), 1e-15);
    CLOSE(s.hi[2] - s.mean, 3 * s.sd, 1e-9);
    free(x);
    gsl_rng_free(g);
}

static void nonfinite_values_are_counted_not_added(void **state)
{
    stats_acc a;
    stats_summary s;
    (void)state;
    stats_acc_init(&a);
    stats_acc_add(&a, 1);
    stats_acc_add(&a, NAN);
    stats_acc_add(&a, INFINITY);
    stats_acc_add(&a, 3);
    stats_acc_summary(&a, &s);
    assert_int_equal(s.n, 2);
    assert_int_equal(s.nonfinite, 2);
    CLOSE(s.mean, 2, 0);
    CLOSE(s.var, 2, 1e-15);
    /* one value: no sd, reported as null */
    stats_acc_init(&a);
    stats_acc_add(&a, 5);
    stats_acc_summary(&a, &s);
    assert_true(isnan(s.sd));
    {
        cJSON *j = stats_summary_json("x", &s, NULL);
        assert_true(cJSON_IsNull(cJSON_GetObjectItem(j, "sd")));
        cJSON_Delete(j);
    }
}

static void report_running_variance_is_biased_low(void **state)
{
    /* E[VAR_report] = sigma^2 (1 - (H_n - 1)/(n - 1)) since each term
     * (x_k - M_k)^2 has expectation sigma^2 (k - 1)/k: at n = 27 sigma is
     * 5.7 % low, at n = 1000 0.3 % low. */
    enum { N = 27, REPS = 20000 };
    double x[N], h = 0, sum_b = 0, sum_c = 0;
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    (void)state;
    gsl_rng_set(g, 3);
    for (int k = 1; k <= N; k++)
        h += 1.0 / k;
    for (int r = 0; r < REPS; r++) {
        stats_acc a;
        stats_summary s;
        for (int i = 0; i < N; i++)
            x[i] = 33.6 + gsl_ran_gaussian(g, 0.22);
        stats_acc_init(&a);
        stats_acc_add_array(&a, x, N);
        stats_acc_summary(&a, &s);
        sum_b += stats_report_biased_var(x, N);
        sum_c += s.var;
    }
    CLOSE(sum_b / sum_c, 1 - (h - 1) / (N - 1), 0.005);
    assert_true(sum_b / sum_c < 0.9);
    gsl_rng_free(g);
}

static void percentiles_from_sorted_data(void **state)
{
    double x[5] = { 5, 1, 4, 2, 3 }, out[3];
    const double p[3] = { 0.0, 0.5, 0.25 };
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(stats_percentiles(x, 5, p, 3, out, err, sizeof err), TS_OK);
    CLOSE(out[0], 1, 0);
    CLOSE(out[1], 3, 0);
    CLOSE(out[2], 2, 0);
    {
        const double unsorted[3] = { 3, 1, 2 }, bad[1] = { 1.5 };
        assert_int_equal(stats_percentiles_sorted(unsorted, 3, p, 1, out, err, sizeof err), TS_EINVAL);
        assert_non_null(strstr(err, "ascending"));
        assert_int_equal(stats_percentiles_sorted(x, 5, bad, 1, out, err, sizeof err), TS_EINVAL);
        assert_non_null(strstr(err, "[0, 1]"));
        assert_int_equal(stats_percentiles_sorted(x, 0, p, 1, out, err, sizeof err), TS_EINVAL);
    }
}

static void clopper_pearson_known_values(void **state)
{
    double lo, hi;
    char err[TS_ERRLEN];
    (void)state;
    /* 0 failures in 1109 flights: failure fraction at most 1 - 0.025^(1/1109) */
    assert_int_equal(stats_clopper_pearson(0, 1109, 0.95, &lo, &hi, err, sizeof err), TS_OK);
    CLOSE(lo, 0, 0);
    CLOSE(hi, 1 - pow(0.025, 1.0 / 1109), 1e-10);
    CLOSE(hi, 0.0033, 5e-5);
    assert_int_equal(stats_clopper_pearson(5, 10, 0.95, &lo, &hi, err, sizeof err), TS_OK);
    CLOSE(lo, 0.187086, 1e-6);
    CLOSE(hi, 0.812914, 1e-6);
    assert_int_equal(stats_clopper_pearson(0, 10, 0.95, &lo, &hi, err, sizeof err), TS_OK);
    CLOSE(hi, 0.308497, 1e-6);
    assert_int_equal(stats_clopper_pearson(10, 10, 0.95, &lo, &hi, err, sizeof err), TS_OK);
    CLOSE(hi, 1, 0);
    CLOSE(lo, 1 - 0.308497, 1e-6);
    /* large n: every count of 10 000 (GSL's beta inverse aborted the
     * process at k = 2027), and a million; the bounds are the defining
     * beta quantiles, ordered, around k/n */
    {
        static const size_t ns[2] = { 10000, 1000000 };
        for (int t = 0; t < 2; t++) {
            size_t n = ns[t], step = t ? 997 : 1;
            double plo = -1, phi = -1;
            for (size_t k = 1; k < n; k += step) {
                assert_int_equal(stats_clopper_pearson(k, n, 0.95, &lo, &hi, err, sizeof err), TS_OK);
                assert_true(lo < (double)k / n && (double)k / n < hi);
                assert_true(lo > plo && hi > phi);
                plo = lo;
                phi = hi;
                if (k % 1013 == 0 || k == 2027) {
                    CLOSE(gsl_cdf_beta_P(lo, (double)k, (double)(n - k + 1)), 0.025, 1e-9);
                    CLOSE(gsl_cdf_beta_P(hi, (double)(k + 1), (double)(n - k)), 0.975, 1e-9);
                }
            }
        }
    }
    assert_int_equal(stats_clopper_pearson(3, 2, 0.95, &lo, &hi, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "cannot exceed"));
    assert_int_equal(stats_clopper_pearson(0, 0, 0.95, &lo, &hi, err, sizeof err), TS_EINVAL);
    assert_int_equal(stats_clopper_pearson(1, 2, 1.5, &lo, &hi, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "(0, 1)"));
}

static void reliability_of_1109_clean_landings(void **state)
{
    stats_reliability r;
    cJSON *j;
    char *t;
    (void)state;
    assert_int_equal(stats_reliability_compute(1109, 1109, 0.95, 0.9973, &r, NULL, 0), TS_OK);
    assert_true(r.point_meets);
    /* two-sided 95 %: the lower bound 0.99668 is below 99.73 %, so not demonstrated */
    assert_false(r.demonstrated);
    CLOSE(r.lo, pow(0.025, 1.0 / 1109), 1e-10);
    assert_true(stats_area_contains(&stats_lifesat_area, 33.6, -106.65));
    assert_false(stats_area_contains(&stats_lifesat_area, 33.9, -106.65));
    assert_false(stats_area_contains(&stats_lifesat_area, 33.6, -106.5));
    j = stats_reliability_json(&r, &stats_lifesat_area);
    t = tables_render_string(j);
    assert_non_null(strstr(t, "not demonstrated"));
    free(t);
    cJSON_Delete(j);
    assert_int_equal(stats_reliability_compute(1, 1, 0.95, 0, &r, NULL, 0), TS_EINVAL);
}

static void footprint_in_km_with_ellipse(void **state)
{
    stats_foot f, g;
    stats_foot_summary s;
    const double km_per_deg = STATS_R0_M / 1000.0 * M_PI / 180.0;
    char err[TS_ERRLEN];
    (void)state;
    stats_foot_init(&f, 33.6, -106.65);
    stats_foot_init(&g, 33.6, -106.65);
    /* four points 0.1 deg north/south of the target, none east-west */
    stats_foot_add(&f, 33.7, -106.65);
    stats_foot_add(&f, 33.5, -106.65);
    stats_foot_add(&g, 33.7, -106.65);
    stats_foot_add(&g, 33.5, -106.65);
    stats_foot_add(&g, NAN, -106.65);
    assert_int_equal(stats_foot_merge(&f, &g, err, sizeof err), TS_OK);
    assert_int_equal(stats_foot_summarize(&f, &s, err, sizeof err), TS_OK);
    assert_int_equal(s.n, 4);
    CLOSE(s.mean_north_km, 0, 1e-9);
    CLOSE(s.mean_east_km, 0, 1e-12);
    CLOSE(s.cov[1][1], 4 * pow(0.1 * km_per_deg, 2) / 3, 1e-9);
    CLOSE(s.ell_a_km, 3 * sqrt(s.cov[1][1]), 1e-9);
    CLOSE(s.ell_b_km, 0, 1e-9);
    CLOSE(fabs(s.ell_angle_deg), 90, 1e-9);
    CLOSE(s.miss.mean, 0.1 * km_per_deg, 1e-9);
    CLOSE(s.ell_coverage, 1 - exp(-4.5), 1e-15);
    /* east offset scaled by cos(latitude) */
    stats_foot_init(&g, 33.6, -106.65);
    stats_foot_add(&g, 33.6, -106.55);
    stats_foot_add(&g, 33.6, -106.75);
    assert_int_equal(stats_foot_summarize(&g, &s, err, sizeof err), TS_OK);
    CLOSE(s.miss.mean, 0.1 * km_per_deg * cos(33.6 * M_PI / 180), 1e-9);
    stats_foot_init(&g, 0, 0);
    assert_int_equal(stats_foot_merge(&f, &g, err, sizeof err), TS_EINVAL);
    assert_int_equal(stats_foot_summarize(&g, &s, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "at least 2"));
}

/* The footprint's east scale is computed once per target, not per point:
 * the same bits as the per-point formula km cos(lat0 rad) dlon rad, left
 * to right, then Welford's updates and hypot, point by point. */
static void footprint_bits_equal_the_per_point_formula(void **state)
{
    const double rad = M_PI / 180.0, km = STATS_R0_M / 1000.0;
    const double tlat = 33.6, tlon = -106.65;
    double n = 0, mx = 0, my = 0, cxx = 0, cyy = 0, cxy = 0;
    stats_acc miss;
    stats_foot f;
    uint64_t u = 88172645463325252ULL;
    (void)state;
    stats_acc_init(&miss);
    stats_foot_init(&f, tlat, tlon);
    for (int i = 0; i < 20000; i++) {
        double r[2];
        for (int k = 0; k < 2; k++) { /* xorshift64: points about the target */
            u ^= u << 13, u ^= u >> 7, u ^= u << 17;
            r[k] = (double)(u >> 11) / 9007199254740992.0 - 0.5;
        }
        double lat = tlat + 0.3 * r[0], lon = tlon + 0.5 * r[1];
        double x = km * cos(tlat * rad) * (lon - tlon) * rad, y = km * (lat - tlat) * rad;
        n += 1;
        double dx = x - mx, dy = y - my;
        mx += dx / n;
        my += dy / n;
        cxx += dx * (x - mx);
        cyy += dy * (y - my);
        cxy += dx * (y - my);
        stats_acc_add(&miss, hypot(x, y));
        stats_foot_add(&f, lat, lon);
    }
    assert_memory_equal(&f.n, &n, sizeof n);
    assert_memory_equal(&f.mx, &mx, sizeof mx);
    assert_memory_equal(&f.my, &my, sizeof my);
    assert_memory_equal(&f.cxx, &cxx, sizeof cxx);
    assert_memory_equal(&f.cyy, &cyy, sizeof cyy);
    assert_memory_equal(&f.cxy, &cxy, sizeof cxy);
    assert_memory_equal(&f.miss.mean, &miss.mean, sizeof miss.mean);
    assert_memory_equal(&f.miss.m2, &miss.m2, sizeof miss.m2);
}

/* Values a double holds exactly, 2^40 + k/8 (k = 1..5; NIST SmLs07's
 * shape), whose mean 2^40 + 13/36 it does not: Welford's running mean,
 * rounded to the ulp of 2^40 (2.4e-4) at every step, left 4 correct
 * digits of the sd (0.164254747 for 0.164266854). Exact: SS 487/96 over
 * 189 values. Also merged from three interleaved partial streams. */
static void an_offset_of_1e12_costs_no_digits(void **state)
{
    static const int eighth[9] = { 3, 2, 4, 2, 4, 2, 4, 2, 3 };
    stats_acc a, p[3];
    stats_summary s;
    size_t k = 0;
    (void)state;
    stats_acc_init(&a);
    for (int j = 0; j < 3; j++)
        stats_acc_init(&p[j]);
    for (int g = 0; g < 9; g++)
        for (int j = 0; j < 21; j++) {
            double x = 1099511627776.0 + (eighth[g] + (j == 0 ? 0 : (j % 2 ? -1 : 1))) / 8.0;
            stats_acc_add(&a, x);
            stats_acc_add(&p[k++ % 3], x);
        }
    stats_acc_summary(&a, &s);
    REL(s.ss, 487.0 / 96, 1e-14);
    REL(s.var, 487.0 / 96 / 188, 1e-14);
    REL(s.mean, 1099511627776.0 + 13.0 / 36, 1e-16);
    stats_acc_merge(&p[0], &p[1]);
    stats_acc_merge(&p[0], &p[2]);
    stats_acc_summary(&p[0], &s);
    REL(s.ss, 487.0 / 96, 1e-14);
    REL(s.mean, 1099511627776.0 + 13.0 / 36, 1e-16);
}

/* NIST StRD univariate NumAcc1-4, by their documented construction:
 * NumAcc1 10000001, 10000003, 10000002 (certified mean 10000002, sd 1);
 * NumAcc2-4 B.2, then 500 pairs B.1, B.3 (1001 values, B = 1, 1000000,
 * 10000000; certified mean B.2, sd 0.1), parsed from their decimal text.
 * The sd of NumAcc3 and 4 can keep only 9.46 and 8.25 correct digits in
 * double precision: 10000000.1 is read as 10000000.099999999627, and the
 * parsed values' exact sd (rational arithmetic) is 0.100000000558793545;
 * tsimoa's equals that to 1e-15, the mean is the double nearest B.2. */
static void nist_numacc_certified_values(void **state)
{
    static const char *base[3] = { "1", "1000000", "10000000" };
    static const double exact_sd[3] = { 0.099999999999999978, 0.10000000003492460,
                                        0.10000000055879354 },
                        cert_tol[3] = { 1e-15, 4e-10, 6e-9 };
    char buf[64];
    stats_acc a;
    stats_summary s;
    (void)state;
    stats_acc_init(&a);
    stats_acc_add(&a, strtod("10000001", NULL));
    stats_acc_add(&a, strtod("10000003", NULL));
    stats_acc_add(&a, strtod("10000002", NULL));
    stats_acc_summary(&a, &s);
    assert_true(s.mean == 10000002 && s.sd == 1);
    for (int b = 0; b < 3; b++) {
        stats_acc_init(&a);
        snprintf(buf, sizeof buf, "%s.2", base[b]);
        stats_acc_add(&a, strtod(buf, NULL));
        for (int i = 0; i < 500; i++) {
            snprintf(buf, sizeof buf, "%s.1", base[b]);
            stats_acc_add(&a, strtod(buf, NULL));
            snprintf(buf, sizeof buf, "%s.3", base[b]);
            stats_acc_add(&a, strtod(buf, NULL));
        }
        stats_acc_summary(&a, &s);
        snprintf(buf, sizeof buf, "%s.2", base[b]);
        assert_int_equal(s.n, 1001);
        REL(s.mean, strtod(buf, NULL), 1e-16);
        REL(s.sd, 0.1, cert_tol[b]);
        REL(s.sd, exact_sd[b], 1e-15);
    }
}

static void an_overflowing_sum_says_why_its_figures_are_null(void **state)
{
    /* finite values near the largest double overflow the accumulators:
     * the mean and variance are null, and the section says why (without
     * a reason a "-" mean of three finite values reads as a fault) */
    const double big[3] = { 1e308, -1e308, 1e308 }, ok[3] = { 1, 2, 3 };
    stats_acc a;
    stats_summary s;
    cJSON *j;
    char *t;
    (void)state;
    stats_acc_init(&a);
    stats_acc_add_array(&a, big, 3);
    stats_acc_summary(&a, &s);
    j = stats_summary_json("y", &s, NULL);
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(j, "mean")));
    assert_non_null(cJSON_GetObjectItem(j, "why"));
    assert_non_null(strstr(cJSON_GetObjectItem(j, "why")->valuestring, "overflow"));
    t = tables_render_string(j);
    assert_non_null(strstr(t, "unavailable: values up to 1e+308 overflow a double in the sums"));
    free(t);
    cJSON_Delete(j);
    stats_acc_init(&a);
    stats_acc_add_array(&a, ok, 3);
    stats_acc_summary(&a, &s);
    j = stats_summary_json("y", &s, NULL);
    assert_null(cJSON_GetObjectItem(j, "why"));
    cJSON_Delete(j);
    stats_acc_init(&a);
    stats_acc_add_array(&a, ok, 1);
    stats_acc_summary(&a, &s);
    j = stats_summary_json("y", &s, NULL); /* n = 1: no variance, but no overflow either */
    assert_null(cJSON_GetObjectItem(j, "why"));
    cJSON_Delete(j);
}

/* Tied values: every percentile is their value, through the sort, the
 * selection and the bootstrap's interpolation. GSL's (1 - d) v + d v
 * rounds off v (3, 3, 3 at 2.5 %: 2.9999999999999996, below the minimum). */
static void tied_values_give_their_value_at_every_percentile(void **state)
{
    const double vals[] = { 3, 7, 0.1, 1e15 + 1, 5, -2.5 };
    double p[STATS_NPCT], out[STATS_NPCT], x[64];
    char err[TS_ERRLEN];
    (void)state;
    for (int j = 0; j < STATS_NPCT; j++)
        p[j] = stats_pct_levels[j] / 100;
    for (size_t v = 0; v < sizeof vals / sizeof vals[0]; v++)
        for (size_t n = 1; n <= 64; n++) {
            for (size_t i = 0; i < n; i++)
                x[i] = vals[v];
            assert_int_equal(stats_percentiles(x, n, p, STATS_NPCT, out, err, sizeof err), TS_OK);
            for (int j = 0; j < STATS_NPCT; j++)
                assert_true(out[j] == vals[v]);
            for (size_t i = 0; i < n; i++)
                x[i] = vals[v];
            assert_int_equal(select_percentiles(x, n, p, STATS_NPCT, out, err, sizeof err), TS_OK);
            for (int j = 0; j < STATS_NPCT; j++)
                assert_true(out[j] == vals[v]);
        }
}

/* Values whose squared deviations underflow: the sd of 1e-200, 2e-200
 * was 0 and that of 1e-160 .. 3e-160 9.99994e-161; they now have none,
 * and the section says why. Down to 1e-140 the sd keeps its digits. */
static void an_underflowing_spread_says_why_it_has_no_sd(void **state)
{
    const double t2[2] = { 1e-200, 2e-200 }, t3[3] = { 1e-160, 2e-160, 3e-160 };
    const double k3[3] = { 1e-140, 2e-140, 3e-140 }, c3[3] = { 1e-200, 1e-200, 1e-200 };
    const double *sets[2] = { t2, t3 };
    const size_t ns[2] = { 2, 3 };
    stats_acc a;
    stats_summary s;
    cJSON *j;
    char *t;
    (void)state;
    for (int q = 0; q < 2; q++) {
        stats_acc_init(&a);
        stats_acc_add_array(&a, sets[q], ns[q]);
        stats_acc_summary(&a, &s);
        assert_false(s.sd >= 0); /* NaN: neither 0 nor a wrong value */
        assert_false(s.var >= 0);
        assert_false(s.se_mean >= 0);
        REL(s.mean, q ? 2e-160 : 1.5e-200, 1e-15);
        j = stats_summary_json("y", &s, NULL);
        assert_true(cJSON_IsNull(cJSON_GetObjectItem(j, "sd")));
        assert_non_null(cJSON_GetObjectItem(j, "why"));
        assert_non_null(strstr(cJSON_GetObjectItem(j, "why")->valuestring, "underflow"));
        t = tables_render_string(j);
        assert_non_null(strstr(t, "unavailable: values up to"));
        assert_non_null(strstr(t, "scaled up"));
        free(t);
        cJSON_Delete(j);
    }
    stats_acc_init(&a);
    stats_acc_add_array(&a, k3, 3);
    stats_acc_summary(&a, &s);
    REL(s.sd, 1e-140, 1e-14);
    j = stats_summary_json("y", &s, NULL);
    assert_null(cJSON_GetObjectItem(j, "why"));
    cJSON_Delete(j);
    stats_acc_init(&a); /* equal values: sd 0 is right; only their sum of squares underflows */
    stats_acc_add_array(&a, c3, 3);
    stats_acc_summary(&a, &s);
    assert_true(s.sd == 0);
    j = stats_summary_json("y", &s, NULL);
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(j, "sumsq")));
    assert_non_null(strstr(cJSON_GetObjectItem(j, "why")->valuestring, "the sum of squares is unavailable"));
    cJSON_Delete(j);
}

/* 1e160, 2e160, 3e160: the mean (2e160) and the sum are there, the
 * squares overflow. The reason named "the mean, variance and sums" beside
 * a printed mean; it names what is null. */
static void an_overflow_names_only_the_null_figures(void **state)
{
    const double y[3] = { 1e160, 2e160, 3e160 };
    stats_acc a;
    stats_summary s;
    cJSON *j;
    const char *w;
    (void)state;
    stats_acc_init(&a);
    stats_acc_add_array(&a, y, 3);
    stats_acc_summary(&a, &s);
    REL(s.mean, 2e160, 1e-15);
    j = stats_summary_json("y", &s, NULL);
    assert_false(cJSON_IsNull(cJSON_GetObjectItem(j, "mean")));
    assert_false(cJSON_IsNull(cJSON_GetObjectItem(j, "sum")));
    w = cJSON_GetObjectItem(j, "why")->valuestring;
    assert_null(strstr(w, "the mean"));
    assert_non_null(strstr(w, "the variance (and sd), ssTot and the sum of squares are unavailable"));
    cJSON_Delete(j);
}

/* Landing points absurdly far off (a latitude of 33.6 +- 1e300 degrees):
 * the footprint's sums overflow. Its table printed "sd east nan km",
 * a covariance of [0 0; 0 0] (null read as 0) and an ellipse of
 * "nan x 0.000 km"; now "-" throughout and the reason. */
static void an_overflowing_footprint_says_why(void **state)
{
    const double la[3] = { 33.6 + 1e300, 33.6 - 1e300, 33.7 }, lo[3] = { -106.6, 1e300, -106.5 };
    stats_foot f;
    stats_foot_summary s;
    char err[TS_ERRLEN], *t;
    cJSON *j;
    (void)state;
    stats_foot_init(&f, 33.6, -106.6);
    for (int i = 0; i < 3; i++)
        stats_foot_add(&f, la[i], lo[i]);
    assert_int_equal(stats_foot_summarize(&f, &s, err, sizeof err), TS_OK);
    j = stats_foot_json(&f, &s);
    assert_non_null(cJSON_GetObjectItem(j, "why"));
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(cJSON_GetObjectItem(j, "ellipse_3sigma"), "b_km")));
    t = tables_render_string(j);
    assert_null(strstr(t, "nan"));
    assert_null(strstr(t, "[0 0; 0 0]"));
    assert_non_null(strstr(t, "covariance (km^2): [- -; - -]"));
    assert_non_null(strstr(t, "unavailable: landing points up to"));
    free(t);
    cJSON_Delete(j);
}

/* The sum of finite values that overflows gives a mean of +-inf and a
 * variance of +inf (an overflow), not NaN (the mark of an underflow);
 * a percentile between -0 and +0 is +0 whichever sorted first. */
static void an_overflowing_sum_is_an_overflow_and_zeros_have_one_sign(void **state)
{
    const double big[2] = { 1e308, 1.5e308 }, wide[2] = { -1e200, 1e200 };
    double m = 0, v = 0, p = 0.2, out = 1;
    char err[TS_ERRLEN];
    (void)state;
    stats_mean_var(big, 2, 0, &m, &v);
    assert_true(isinf(m) && m > 0 && isinf(v) && v > 0);
    stats_mean_var(wide, 2, 0, &m, &v);
    assert_true(m == 0 && isinf(v) && v > 0);
    double a[4] = { -0.0, 0.0, 5, 7 }, b[4] = { 0.0, -0.0, 5, 7 };
    assert_int_equal(select_percentiles(a, 4, &p, 1, &out, err, sizeof err), TS_OK);
    assert_true(out == 0 && !signbit(out));
    assert_int_equal(select_percentiles(b, 4, &p, 1, &out, err, sizeof err), TS_OK);
    assert_true(out == 0 && !signbit(out));
    double c[4] = { 0.0, -0.0, 5, 7 };
    assert_int_equal(stats_percentiles(c, 4, &p, 1, &out, err, sizeof err), TS_OK);
    assert_true(out == 0 && !signbit(out));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(welford_matches_two_pass_long_double_on_a_million_values),
        cmocka_unit_test(nonfinite_values_are_counted_not_added),
        cmocka_unit_test(an_offset_of_1e12_costs_no_digits),
        cmocka_unit_test(nist_numacc_certified_values),
        cmocka_unit_test(report_running_variance_is_biased_low),
        cmocka_unit_test(percentiles_from_sorted_data),
        cmocka_unit_test(tied_values_give_their_value_at_every_percentile),
        cmocka_unit_test(an_overflowing_sum_is_an_overflow_and_zeros_have_one_sign),
        cmocka_unit_test(clopper_pearson_known_values),
        cmocka_unit_test(reliability_of_1109_clean_landings),
        cmocka_unit_test(footprint_in_km_with_ellipse),
        cmocka_unit_test(footprint_bits_equal_the_per_point_formula),
        cmocka_unit_test(an_overflowing_sum_says_why_its_figures_are_null),
        cmocka_unit_test(an_underflowing_spread_says_why_it_has_no_sd),
        cmocka_unit_test(an_overflow_names_only_the_null_figures),
        cmocka_unit_test(an_overflowing_footprint_says_why),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
