/* test_report_stream.c - the report's streaming accumulators
 * (core/report_acc.c): the same tables bit for bit whatever order and
 * pieces the rows arrive in, and from the rows read back; percentiles
 * equal to a selection over every value; the statistics equal a plain
 * row-order Welford pass (the previous implementation) to rounding. */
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(any_order_gives_the_same_bits_as_the_rows_read_back),
        cmocka_unit_test(percentiles_are_exact_order_statistics),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
