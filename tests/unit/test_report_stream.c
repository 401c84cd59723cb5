/* test_report_stream.c - the report's streaming accumulators
 * (core/report_acc.c): the same tables bit for bit whatever order and
 * pieces the rows arrive in, and from the rows read back; percentiles
 * equal to a selection over every value; the statistics equal a plain
 * row-order Welford pass (the previous implementation) to rounding. The
 * design kinds (oa with interactions and weighted means, robust with
 * SN ratios, interactions and weighted means, taylor, sobol): the same
 * tables bit for bit from accumulators fed in several orders, without
 * reading a row back, as from the rows read back; the robust tables equal
 * robust_compute over each inner row's values (the previous way). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/err.h"
#include "core/report.h"
#include "core/tables.h"
#include "num/robust.h"
#include "num/select.h"
#include "num/stats.h"

typedef struct {
    const double *out;   /* every row's outputs */
    const int *status;
    size_t nout;
    uint64_t nrows;
} mem_rows;

static int s_mem(void *ctx, uint64_t first, size_t n, double *out, int *status)
{
    const mem_rows *m = ctx;
    for (size_t i = 0; i < n; i++) {
        uint64_t r = first + i;
        if (r >= m->nrows) {
            status[i] = -1;
            continue;
        }
        memcpy(out + i * m->nout, m->out + r * m->nout, m->nout * sizeof *out);
        status[i] = m->status[r];
    }
    return 0;
}

static study_t *s_parse(const char *json)
{
    study_t *s = NULL;
    char err[TS_ERRLEN];
    if (study_parse(json, strlen(json), NULL, &s, err, sizeof err))
        fail_msg("study_parse: %s", err);
    return s;
}

/* Fly every row of s in process. */
static void s_fly_all(const study_t *s, double **outp, int **stp)
{
    const model_t *m = study_model(s);
    uint64_t n = study_nrows(s);
    double *in = malloc(4096 * m->nparams * sizeof *in);
    double *out = malloc(n * m->noutputs * sizeof *out);
    int *st = malloc(n * sizeof *st);
    assert_non_null(in);
    assert_non_null(out);
    assert_non_null(st);
    for (uint64_t r = 0; r < n; r += 4096) {
        size_t k = n - r < 4096 ? (size_t)(n - r) : 4096;
        assert_int_equal(study_rows(s, r, k, in, NULL, 0), TS_OK);
        for (size_t i = 0; i < k; i++)
            st[r + i] = m->run(in + i * m->nparams, out + (r + i) * m->noutputs);
    }
    free(in);
    *outp = out;
    *stp = st;
}

static cJSON *s_report(const study_t *s, report_acc *a, mem_rows *mr)
{
    cJSON *rep = NULL;
    char err[TS_ERRLEN];
    int rc = report_build(s, a, s_mem, mr, &rep, err, sizeof err);
    if (rc)
        fail_msg("report_build: %d %s", rc, err);
    return rep;
}

/* Two reports equal: the same structure, strings, and numbers bit for bit
 * (the objects' doubles, not their text: cJSON prints 15 digits when they
 * read back within its tolerance). */
static int s_same(const cJSON *a, const cJSON *b)
{
    if (!a || !b)
        return a == b;
    if (a->type != b->type)
        return 0;
    if (cJSON_IsNumber(a))
        return memcmp(&a->valuedouble, &b->valuedouble, sizeof(double)) == 0;
    if (cJSON_IsString(a))
        return strcmp(a->valuestring, b->valuestring) == 0;
    const cJSON *x = a->child, *y = b->child;
    for (; x && y; x = x->next, y = y->next)
        if ((x->string || y->string) &&
            (!x->string || !y->string || strcmp(x->string, y->string) != 0))
            return 0;
        else if (!s_same(x, y))
            return 0;
    return !x && !y;
}

static unsigned long s_rand(unsigned long *x)
{
    *x = *x * 6364136223846793005UL + 1442695040888963407UL;
    return *x >> 33;
}

#define MC "{\"name\":\"mc\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":["         \
           "{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1},"                              \
           "{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":1},"                              \
           "{\"name\":\"x3\",\"dist\":\"uniform\",\"lo\":-1,\"hi\":1}],"                  \
           "\"design\":{\"samples\":%d,\"seed\":7}}"

/* Jobs of random sizes handed to two "workers" whose results come back
 * interleaved, a few rows lost and sent again at the end. */
static void any_order_gives_the_same_bits_as_the_rows_read_back(void **state)
{
    (void)state;
    char spec[1024];
    snprintf(spec, sizeof spec, MC, 50000);
    study_t *s = s_parse(spec);
    const model_t *m = study_model(s);
    double *out;
    int *st;
    s_fly_all(s, &out, &st);
    st[17] = 1; /* a failed row keeps its outputs */
    mem_rows mr = {out, st, m->noutputs, 50000};

    cJSON *back = s_report(s, NULL, &mr);
    report_acc *inorder = report_acc_new(s, NULL, 0);
    assert_int_equal(report_acc_add_rows(inorder, 0, 50000, out, m->noutputs, st), TS_OK);
    cJSON *t1 = s_report(s, inorder, &mr);
    report_acc_destroy(&inorder);
    assert_true(s_same(t1, back));

    /* two workers: jobs of 1..9000 rows alternating, worker B's answers
     * arriving in reverse, every 7th job lost and flown again last in
     * pieces of 3 rows */
    report_acc *a = report_acc_new(s, NULL, 0);
    uint64_t jf[64], jn[64];
    size_t nj = 0;
    unsigned long seed = 11;
    for (uint64_t r = 0; r < 50000 && nj < 64;) {
        uint64_t k = 1 + s_rand(&seed) % 9000;
        if (r + k > 50000 || nj == 63)
            k = 50000 - r;
        jf[nj] = r;
        jn[nj++] = k;
        r += k;
    }
    for (size_t j = 0; j < nj; j += 2)
        if (j % 7)
            report_acc_add_rows(a, jf[j], jn[j], out + jf[j] * m->noutputs, m->noutputs, st + jf[j]);
    for (size_t j = (nj - 1) | 1; j < nj + 1 && j >= 1; j -= 2) {
        if (j < nj && j % 7)
            report_acc_add_rows(a, jf[j], jn[j], out + jf[j] * m->noutputs, m->noutputs, st + jf[j]);
        if (j < 2)
            break;
    }
    /* a duplicate result changes nothing */
    report_acc_add_rows(a, jf[2], jn[2], out + jf[2] * m->noutputs, m->noutputs, st + jf[2]);
    for (size_t j = 0; j < nj; j += 7)
        for (uint64_t r = jf[j]; r < jf[j] + jn[j]; r += 3) {
            size_t k = jf[j] + jn[j] - r < 3 ? (size_t)(jf[j] + jn[j] - r) : 3;
            report_acc_add_rows(a, r, k, out + r * m->noutputs, m->noutputs, st + r);
        }
    assert_int_equal(report_acc_count(a), 50000);
    cJSON *t2 = s_report(s, a, &mr);
    report_acc_destroy(&a);
    assert_true(s_same(t2, back));
    /* rows one at a time, last first */
    a = report_acc_new(s, NULL, 0);
    for (uint64_t r = 50000; r-- > 0;)
        report_acc_add_rows(a, r, 1, out + r * m->noutputs, m->noutputs, st + r);
    cJSON *t3 = s_report(s, a, &mr);
    report_acc_destroy(&a);
    assert_true(s_same(t3, back));
    /* and the check can fail: one row changed by an ulp */
    double keep = out[1234 * m->noutputs];
    out[1234 * m->noutputs] = keep * (1 + 1e-9);
    cJSON *t4 = s_report(s, NULL, &mr);
    assert_false(s_same(t4, back));
    out[1234 * m->noutputs] = keep;
    cJSON_Delete(t4);

    /* the previous implementation: Welford over the rows in row order,
     * a selection over every value for the percentiles */
    const cJSON *sec = cJSON_GetArrayItem(cJSON_GetObjectItem(back, "sections"), 0);
    stats_acc w;
    stats_acc_init(&w);
    double *v = malloc(50000 * sizeof *v), pf[STATS_NPCT], want[STATS_NPCT];
    for (uint64_t r = 0; r < 50000; r++) {
        stats_acc_add(&w, out[r * m->noutputs]);
        v[r] = out[r * m->noutputs];
    }
    for (int k = 0; k < STATS_NPCT; k++)
        pf[k] = stats_pct_levels[k] / 100.0;
    assert_int_equal(select_percentiles(v, 50000, pf, STATS_NPCT, want, NULL, 0), TS_OK);
    stats_summary sum;
    stats_acc_summary(&w, &sum);
    double mean = cJSON_GetObjectItem(sec, "mean")->valuedouble;
    double sd = cJSON_GetObjectItem(sec, "sd")->valuedouble;
    assert_true(fabs(mean - sum.mean) <= 1e-13 * fabs(sum.mean));
    assert_true(fabs(sd - sum.sd) <= 1e-12 * sum.sd);
    const cJSON *pc = cJSON_GetObjectItem(sec, "percentiles");
    assert_non_null(pc);
    for (int k = 0; k < STATS_NPCT; k++) {
        double got = cJSON_GetArrayItem(pc, k)->valuedouble;
        if (cJSON_IsObject(cJSON_GetArrayItem(pc, k)))
            got = cJSON_GetObjectItem(cJSON_GetArrayItem(pc, k), "value")->valuedouble;
        assert_memory_equal(&got, &want[k], sizeof got);
    }
    free(v);
    cJSON_Delete(t1);
    cJSON_Delete(t2);
    cJSON_Delete(t3);
    cJSON_Delete(back);
    free(out);
    free(st);
    study_destroy(&s);
}

/* Percentiles of awkward columns against a selection over all values:
 * heavy ties, a cluster inside one histogram bucket with far outliers
 * (more than one pass), negative and positive zeros, a single value. */
static void percentiles_are_exact_order_statistics(void **state)
{
    (void)state;
    char spec[1024];
    const int N = 150001;
    snprintf(spec, sizeof spec, MC, N);
    study_t *s = s_parse(spec);
    const model_t *m = study_model(s);
    double *out = calloc((size_t)N * m->noutputs, sizeof *out);
    int *st = calloc((size_t)N, sizeof *st);
    double *v = malloc((size_t)N * sizeof *v), pf[STATS_NPCT], want[STATS_NPCT];
    assert_non_null(out);
    for (int k = 0; k < STATS_NPCT; k++)
        pf[k] = stats_pct_levels[k] / 100.0;
    unsigned long seed = 5;
    for (int col = 0; col < 5; col++) {
        size_t nv = 0;
        for (int r = 0; r < N; r++) {
            double x;
            unsigned long u = s_rand(&seed);
            switch (col) {
            case 0: x = (double)(u % 7); break;                               /* ties */
            case 1: x = r % 1000 == 0 ? (u % 2 ? 1e300 : -1e300)
                                      : 1.0 + (double)(u % 100000) * 1e-15; break; /* cluster */
            case 2: x = u % 3 == 0 ? 0.0 : u % 3 == 1 ? -0.0 : (double)u / 1e9 - 1; break;
            case 3: x = r == 5 ? NAN : exp((double)(u % 1000000) / 1e5 - 5); break;
            default: x = 42.0; break;
            }
            out[(size_t)r * m->noutputs] = x;
            st[r] = r == 9 ? -1 : 0; /* a row without a result */
            if (r != 9 && isfinite(x))
                v[nv++] = x;
        }
        mem_rows mr = {out, st, m->noutputs, (uint64_t)N};
        report_acc *a = report_acc_new(s, NULL, 0);
        for (int r = N; r > 0; r -= 1000) { /* pieces of 1000 rows, last first */
            int lo = r - 1000 < 0 ? 0 : r - 1000;
            report_acc_add_rows(a, (uint64_t)lo, (size_t)(r - lo), out + (size_t)lo * m->noutputs,
                                m->noutputs, st + lo);
        }
        cJSON *rep = s_report(s, a, &mr);
        report_acc_destroy(&a);
        const cJSON *pc = cJSON_GetObjectItem(
            cJSON_GetArrayItem(cJSON_GetObjectItem(rep, "sections"), 0), "percentiles");
        assert_non_null(pc);
        assert_int_equal(select_percentiles(v, nv, pf, STATS_NPCT, want, NULL, 0), TS_OK);
        for (int k = 0; k < STATS_NPCT; k++) {
            const cJSON *e = cJSON_GetArrayItem(pc, k);
            double got = cJSON_IsObject(e) ? cJSON_GetObjectItem(e, "value")->valuedouble
                                           : e->valuedouble;
            if (memcmp(&got, &want[k], sizeof got) != 0 && !(got == 0 && want[k] == 0))
                fail_msg("column %d percentile %d: %.17g, want %.17g", col, k, got, want[k]);
        }
        cJSON_Delete(rep);
    }
    free(v);
    free(out);
    free(st);
    study_destroy(&s);
}

#define OA_IX "{\"name\":\"oa\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":["          \
    "{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":1}," \
    "{\"name\":\"x3\",\"dist\":\"uniform\",\"lo\":-1,\"hi\":2}],"                               \
    "\"design\":{\"array\":\"L27\",\"columns\":[1,2,5]},"                                         \
    "\"analysis\":{\"interactions\":[[\"x1\",\"x2\"]],\"weighted_mean\":true}}"
#define ROB_IX "{\"name\":\"rob\",\"kind\":\"robust\",\"model\":\"sumsq6\","                     \
    "\"inner\":{\"array\":\"L8\",\"columns\":[1,2],\"factors\":["                                 \
    "{\"name\":\"x1\",\"levels\":[0,1]},{\"name\":\"x2\",\"levels\":[0,2]}]},"                    \
    "\"factors\":[{\"name\":\"x3\",\"dist\":\"gamma\",\"shape\":3,\"scale\":0.5},"              \
    "{\"name\":\"x4\",\"dist\":\"weibull\",\"shape\":1.5,\"scale\":2}],\"design\":{\"array\":\"L9\"}," \
    "\"analysis\":{\"interactions\":[[\"x1\",\"x2\"]],\"weighted_mean\":true,"                  \
    "\"sn\":[{\"type\":\"smaller\"},{\"type\":\"nominal\",\"target\":4}]}}"
#define TAYLOR "{\"name\":\"t\",\"kind\":\"taylor\",\"model\":\"sumsq6\",\"factors\":["           \
    "{\"name\":\"x1\",\"dist\":\"normal\",\"mean\":1,\"sigma\":0.5},"                           \
    "{\"name\":\"x2\",\"dist\":\"uniform\",\"lo\":-1,\"hi\":3}]}"
#define SOBOL "{\"name\":\"so\",\"kind\":\"sobol\",\"model\":\"sumsq6\",\"factors\":["            \
    "{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x2\",\"dist\":\"uniform\",\"lo\":0,\"hi\":2}]," \
    "\"design\":{\"samples\":300,\"seed\":3}}"

/* The report from accumulators fed the rows by feed(), with no row source. */
static cJSON *s_streamed(const study_t *s, const double *out, const int *st, int order)
{
    const model_t *m = study_model(s);
    uint64_t n = study_nrows(s);
    size_t no = m->noutputs;
    report_acc *a = report_acc_new(s, NULL, 0);
    unsigned long seed = 3 + (unsigned long)order;
    assert_non_null(a);
    switch (order) {
    case 0: /* all at once */
        assert_int_equal(report_acc_add_rows(a, 0, (size_t)n, out, no, st), TS_OK);
        break;
    case 1: /* one at a time, last first, each given twice */
        for (uint64_t r = n; r-- > 0;) {
            assert_int_equal(report_acc_add_rows(a, r, 1, out + r * no, no, st + r), TS_OK);
            assert_int_equal(report_acc_add_rows(a, r, 1, out + r * no, no, st + r), TS_OK);
        }
        break;
    default: { /* two workers: jobs of 1..11 rows, odd jobs answered in reverse, then a replay */
        uint64_t jf[4096], jn[4096];
        size_t nj = 0;
        for (uint64_t r = 0; r < n; r += jn[nj++]) {
            jf[nj] = r;
            jn[nj] = 1 + s_rand(&seed) % 11;
            if (r + jn[nj] > n)
                jn[nj] = n - r;
        }
        for (size_t j = 0; j < nj; j += 2)
            report_acc_add_rows(a, jf[j], (size_t)jn[j], out + jf[j] * no, no, st + jf[j]);
        for (size_t j = nj; j-- > 0;)
            if (j % 2)
                report_acc_add_rows(a, jf[j], (size_t)jn[j], out + jf[j] * no, no, st + jf[j]);
        report_acc_add_rows(a, 0, (size_t)(n / 2), out, no, st);
        break;
    }
    }
    assert_int_equal(report_acc_count(a), n);
    cJSON *rep = NULL;
    char err[TS_ERRLEN];
    int rc = report_build(s, a, NULL, NULL, &rep, err, sizeof err); /* no row read back */
    if (rc)
        fail_msg("report_build without rows: %d %s", rc, err);
    report_acc_destroy(&a);
    return rep;
}

static const cJSON *s_section(const cJSON *rep, const char *kind, int nth)
{
    const cJSON *x;
    cJSON_ArrayForEach(x, cJSON_GetObjectItem(rep, "sections"))
        if (strcmp(cJSON_GetObjectItem(x, "kind")->valuestring, kind) == 0 && nth-- == 0)
            return x;
    return NULL;
}

/* Each design kind, with and without failed rows. */
static void design_kinds_stream_the_same_bits_as_the_rows_read_back(void **state)
{
    (void)state;
    const char *specs[] = {OA_IX, ROB_IX, TAYLOR, SOBOL};
    const char *want[] = {"anova", "robust", "taylor", "sobol"};
    for (size_t k = 0; k < 4; k++)
        for (int broken = 0; broken < 2; broken++) {
            study_t *s = s_parse(specs[k]);
            const model_t *m = study_model(s);
            uint64_t n = study_nrows(s);
            double *out;
            int *st;
            s_fly_all(s, &out, &st);
            if (broken) { /* a row without a result, a failed row, a NaN output */
                st[1] = -1;
                st[3] = 1;
                out[3 * m->noutputs] = NAN;
                out[(n - 1) * m->noutputs] = NAN;
            }
            mem_rows mr = {out, st, m->noutputs, n};
            cJSON *back = s_report(s, NULL, &mr);
            if (!broken)
                assert_non_null(s_section(back, want[k], 0));
            for (int order = 0; order < 3; order++) {
                cJSON *t = s_streamed(s, out, st, order);
                if (!s_same(t, back))
                    fail_msg("%s (broken %d), order %d: not the tables read back", want[k], broken,
                             order);
                cJSON_Delete(t);
            }
            /* a row missing: the accumulators cannot make the tables alone,
             * and with a row source the rows are read back */
            report_acc *a = report_acc_new(s, NULL, 0);
            cJSON *rep = NULL;
            char err[TS_ERRLEN];
            report_acc_add_rows(a, 1, (size_t)n - 1, out + m->noutputs, m->noutputs, st + 1);
            assert_int_equal(report_build(s, a, NULL, NULL, &rep, err, sizeof err), TS_EINVAL);
            assert_int_equal(report_build(s, a, s_mem, &mr, &rep, err, sizeof err), TS_OK);
            assert_true(s_same(rep, back));
            cJSON_Delete(rep);
            report_acc_destroy(&a);
            /* and the comparison can fail: one value changed by a little */
            if (!broken) {
                double keep = out[(n / 2) * m->noutputs];
                out[(n / 2) * m->noutputs] = keep + 1e-9 * (1 + fabs(keep));
                cJSON *t = s_streamed(s, out, st, 2);
                assert_false(s_same(t, back));
                cJSON_Delete(t);
                out[(n / 2) * m->noutputs] = keep;
            }
            cJSON_Delete(back);
            free(out);
            free(st);
            study_destroy(&s);
        }
}

/* The robust tables from the inner rows reduced as they complete equal
 * robust_compute over every inner row's values. */
static void robust_reductions_equal_robust_compute_over_the_values(void **state)
{
    (void)state;
    study_t *s = s_parse(ROB_IX);
    const model_t *m = study_model(s);
    size_t ni = (size_t)study_n_inner(s), no = (size_t)study_n_outer(s), nout = m->noutputs;
    double *out;
    int *st;
    s_fly_all(s, &out, &st);
    cJSON *rep = s_streamed(s, out, st, 2);
    const cJSON *rb = s_section(rep, "robust", 0);
    assert_non_null(rb);

    int lv1[8], lv2[8], ix1[8], tmp[2];
    const double *rows[8];
    size_t ny[8];
    double *y = malloc(ni * no * sizeof *y);
    assert_true(ni == 8);
    for (size_t i = 0; i < ni; i++) {
        study_row_inner_levels(s, i, tmp, NULL, 0);
        lv1[i] = tmp[0] + 1;
        lv2[i] = tmp[1] + 1;
        /* the interaction of columns 1 and 2 of an L8 is column 3 */
        ix1[i] = study_get_inner(s)->cells[i * (size_t)study_get_inner(s)->ncols + 2] + 1;
        for (size_t j = 0; j < no; j++)
            y[i * no + j] = out[(i * no + j) * nout];
        rows[i] = y + i * no;
        ny[i] = no;
    }
    anova_factor f[2] = {{"x1", lv1, NULL, 0}, {"x2", lv2, NULL, 0}};
    anova_factor x[1] = {{"x1 x x2", ix1, NULL, 1}};
    sn_spec sn[2] = {{SN_STB, NAN}, {SN_NTB, 4}};
    unsigned char pool[3] = {0, 0, 0};
    robust_input in = {ni, 2, f, rows, ny, 2, sn, 4, {pool, 0, 0.05}, 1, x, NULL, NULL, NULL, NULL};
    robust_result *rr = NULL;
    char err[TS_ERRLEN];
    assert_int_equal(robust_compute(&in, &rr, err, sizeof err), TS_OK);
    cJSON *direct = robust_json(rr, "f");
    /* the report adds the level values and predictions: compare the rows and tables */
    assert_true(s_same(cJSON_GetObjectItem(direct, "rows"), cJSON_GetObjectItem(rb, "rows")));
    assert_true(s_same(cJSON_GetObjectItem(direct, "tables"), cJSON_GetObjectItem(rb, "tables")));
    cJSON_Delete(direct);
    robust_destroy(&rr);
    free(y);
    cJSON_Delete(rep);
    free(out);
    free(st);
    study_destroy(&s);
}

/* Blocks left incomplete (a study cancelled with rows missing): the rows
 * of a block that came before the rows ahead of them, and those after a
 * gap, are added in row order at the end, as the rows read back give them
 * (the missing ones without a result). Pieces in order, in reverse, one
 * skipped inside a block, rows without a result (status -1) given. */
static void incomplete_blocks_give_the_bits_of_the_rows_read_back(void **state)
{
    (void)state;
    char spec[1024];
    snprintf(spec, sizeof spec, MC, 20000);
    study_t *s = s_parse(spec);
    const model_t *m = study_model(s);
    size_t no = m->noutputs;
    double *out;
    int *st;
    s_fly_all(s, &out, &st);
    st[5000] = -1; /* given, without a result */
    st[5001] = 1;
    report_acc *a = report_acc_new(s, NULL, 0);
    /* block 0: rows 0..99 in order, 100..119 never, 120..4095 in reverse pieces of 500 */
    report_acc_add_rows(a, 0, 60, out, no, st);
    report_acc_add_rows(a, 60, 40, out + 60 * no, no, st + 60);
    for (uint64_t e = 4096; e > 120;) {
        uint64_t b = e - 120 > 500 ? e - 500 : 120;
        report_acc_add_rows(a, b, (size_t)(e - b), out + b * no, no, st + b);
        e = b;
    }
    /* block 1: a piece at its end first, then its start: the start is in order,
     * the rest kept; the row 8000 in between never comes */
    report_acc_add_rows(a, 7000, 1000, out + 7000 * no, no, st + 7000);
    report_acc_add_rows(a, 4096, 2904, out + 4096 * no, no, st + 4096);
    report_acc_add_rows(a, 8001, 191, out + 8001 * no, no, st + 8001);
    /* blocks 2..4 whole, from one result; block 4's tail missing */
    report_acc_add_rows(a, 8192, 19000 - 8192, out + 8192 * no, no, st + 8192);
    for (uint64_t r = 100; r < 120; r++)
        st[r] = -1;
    st[8000] = -1;
    for (uint64_t r = 19000; r < 20000; r++)
        st[r] = -1;
    mem_rows mr = {out, st, no, 20000};
    cJSON *back = s_report(s, NULL, &mr);
    cJSON *got = s_report(s, a, &mr);
    assert_true(s_same(got, back));
    /* and the same rows, each once, in order */
    report_acc_destroy(&a);
    a = report_acc_new(s, NULL, 0);
    for (uint64_t r = 0; r < 20000; r++)
        if (st[r] >= 0 || r == 5000)
            report_acc_add_rows(a, r, 1, out + r * no, no, st + r);
    cJSON *one = s_report(s, a, &mr);
    assert_true(s_same(one, back));
    cJSON_Delete(back);
    cJSON_Delete(got);
    cJSON_Delete(one);
    report_acc_destroy(&a);
    study_destroy(&s);
    free(out);
    free(st);
}

/* Rows the model failed (a status it does not name: "failed", "lost",
 * "invalid_input", "invalid_output"; here index nstatuses) are counted as
 * failed, not as rows with a result under a status "unknown", and a
 * failed row's NaN output is not called a non-finite value that was left
 * out: the stats block says failed rows had no value. A failed row's
 * finite output stays in the statistics (as before); a NaN output of a
 * row with a result is still a non-finite value. */
static void failed_rows_are_counted_as_failed(void **state)
{
    (void)state;
    char spec[1024];
    snprintf(spec, sizeof spec, MC, 100);
    study_t *s = s_parse(spec);
    const model_t *m = study_model(s);
    double *out;
    int *st;
    s_fly_all(s, &out, &st);
    int failed = (int)m->nstatuses;
    for (size_t j = 0; j < m->noutputs; j++)
        out[3 * m->noutputs + j] = out[4 * m->noutputs + j] = out[6 * m->noutputs + j] = NAN;
    st[3] = st[4] = st[5] = failed; /* row 5 failed with its outputs */
    mem_rows mr = {out, st, m->noutputs, 100};
    cJSON *back = s_report(s, NULL, &mr);
    report_acc *a = report_acc_new(s, NULL, 0);
    assert_int_equal(report_acc_add_rows(a, 0, 100, out, m->noutputs, st), TS_OK);
    cJSON *live = report_acc_json(a);
    cJSON *t1 = s_report(s, a, &mr);
    report_acc_destroy(&a);
    assert_true(s_same(t1, back));

    const cJSON *c = cJSON_GetObjectItem(back, "counts");
    assert_int_equal(cJSON_GetObjectItem(c, "rows")->valueint, 100);
    assert_int_equal(cJSON_GetObjectItem(c, "with_result")->valueint, 97);
    assert_int_equal(cJSON_GetObjectItem(c, "failed")->valueint, 3);
    const cJSON *sts = cJSON_GetObjectItem(c, "statuses");
    assert_null(cJSON_GetObjectItem(sts, "unknown"));
    assert_int_equal(cJSON_GetObjectItem(sts, m->statuses[0])->valueint, 97);
    const cJSON *sec = cJSON_GetArrayItem(cJSON_GetObjectItem(back, "sections"), 0);
    assert_string_equal(cJSON_GetObjectItem(sec, "kind")->valuestring, "stats");
    assert_int_equal(cJSON_GetObjectItem(sec, "n")->valueint, 97);
    assert_int_equal(cJSON_GetObjectItem(sec, "failed")->valueint, 2);
    assert_int_equal(cJSON_GetObjectItem(sec, "nonfinite")->valueint, 1);
    /* the running report while rows arrive says the same */
    assert_int_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(live, "counts"), "failed")->valueint, 3);
    sec = cJSON_GetArrayItem(cJSON_GetObjectItem(live, "sections"), 0);
    assert_int_equal(cJSON_GetObjectItem(sec, "failed")->valueint, 2);

    char *text = tables_render_string(back), want[128];
    assert_non_null(text);
    snprintf(want, sizeof want, "Rows: 100, with a result: 97, failed: 3; %s 97\n", m->statuses[0]);
    assert_non_null(strstr(text, want));
    assert_null(strstr(text, "unknown"));
    assert_non_null(strstr(text, "(2 failed rows have no value and were left out)\n"));
    assert_non_null(strstr(text, "(1 non-finite values were left out)\n"));
    assert_non_null(strstr(text, "Note: 3 of 100 rows failed ('tsimoa results' gives each one's reason)"));
    assert_null(strstr(text, "have no result"));
    free(text);
    cJSON_Delete(live);
    cJSON_Delete(t1);
    cJSON_Delete(back);
    free(out);
    free(st);
    study_destroy(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(failed_rows_are_counted_as_failed),
        cmocka_unit_test(any_order_gives_the_same_bits_as_the_rows_read_back),
        cmocka_unit_test(incomplete_blocks_give_the_bits_of_the_rows_read_back),
        cmocka_unit_test(percentiles_are_exact_order_statistics),
        cmocka_unit_test(design_kinds_stream_the_same_bits_as_the_rows_read_back),
        cmocka_unit_test(robust_reductions_equal_robust_compute_over_the_values),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
