/* report_sampled.c - the report sections of sampled studies (mc, lhs, qmc)
 * that need the inputs beside the outputs: the sample correlations of the
 * requested correlated pairs ("input_correlations") and the input-output
 * sensitivity of every response ("sensitivity", num/corrsens.h).
 *
 * Both are computed on the study's first N rows, N =
 * study_sensitivity_rows (analysis.sensitivity_rows): the rows of an mc
 * or lhs study are exchangeable (independent draws; an LHS's strata
 * permuted at random), so its leading rows are a random sample of it; a
 * qmc study's are the start of its low-discrepancy sequence, itself such a
 * sequence. Those rows are read once, in row order, into one column per
 * factor and per response (nothing else of the outputs is kept): 8 bytes
 * a value, plus 12 bytes a row of scratch while the ranks are made
 * (num/corrsens.h; the input correlations' Spearman coefficients take 16
 * a row before, gsl_stats_spearman's). The inputs are made again
 * from the spec (study_rows: a row is a pure function of the spec and its
 * number). The report's pass over every row for the percentiles
 * (report_acc_percentiles) hands its rows to report_sampled_tap, which
 * keeps the responses of the leading N, so they are not read twice. Rows
 * without a result, or without a finite value of a
 * response, are left out of that response's figures. When every response
 * has the same rows (the usual case) each factor is ranked once for all
 * responses, in place (corrsens_compute_cols); a response whose rows
 * differ gets its own copy of its rows' factors. */
#include "core/report_int.h"

#include "base/bigbuf.h"
#include "base/err.h"
#include "num/corrsens.h"

#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define CHUNK 4096

struct report_sampled {
    size_t n, k, nr, m;
    double *z;                /* n x m: the factors' columns, then the responses' */
    size_t covered;           /* responses of rows 0 .. covered-1 are in */
    const int *ridx;          /* output index of each response (-1: none) */
    int *ridx_own;
};

/* Response j's values of rows first .. first+c-1 (NaN when the row has
 * no result or no finite value) into y[c]. */
static void s_resp(double *y, size_t c, int idx, const double *out, size_t nout,
                   const int *status)
{
    for (size_t i = 0; i < c; i++) {
        double v = idx >= 0 && status[i] >= 0 ? out[i * nout + (size_t)idx] : NAN;
        y[i] = isfinite(v) ? v : NAN;
    }
}

report_sampled *report_sampled_new(const study_t *s)
{
    const study_design *d = study_get_design(s);
    size_t n = (size_t)study_sensitivity_rows(s), k = d->nfactors, nr = study_nresponses(s);
    size_t m = k + nr;
    report_sampled *sp;
    if (k == 0 || n < 3 || n > UINT32_MAX || n > SIZE_MAX / sizeof(double) / m ||
        !(sp = calloc(1, sizeof *sp)))
        return NULL;
    sp->n = n;
    sp->k = k;
    sp->nr = nr;
    sp->m = m;
    if (!(sp->z = bigbuf_alloc(n * m * sizeof *sp->z)) ||
        !(sp->ridx_own = calloc(nr + 1, sizeof *sp->ridx_own))) {
        report_sampled_destroy(&sp);
        return NULL;
    }
    for (size_t j = 0; j < nr; j++)
        sp->ridx_own[j] = study_response_index(s, j);
    sp->ridx = sp->ridx_own;
    return sp;
}

void report_sampled_tap(void *ud, uint64_t first, size_t n, const double *out, size_t nout,
                        const int *status)
{
    report_sampled *sp = ud;
    if (first != sp->covered || first >= sp->n)
        return;
    size_t c = sp->n - (size_t)first < n ? sp->n - (size_t)first : n;
    for (size_t j = 0; j < sp->nr; j++)
        s_resp(sp->z + (sp->k + j) * sp->n + first, c, sp->ridx[j], out, nout, status);
    sp->covered += c;
}

void report_sampled_destroy(report_sampled **spp)
{
    if (!spp || !*spp)
        return;
    bigbuf_free((*spp)->z);
    free((*spp)->ridx_own);
    free(*spp);
    *spp = NULL;
}

/* The first n rows by columns: factor f's values into col[f][r],
 * response i's into col[k + i][r] (NaN when the row has no result or no
 * finite value); the responses of rows below have are in already. */
static int s_load(const study_t *s, report_rows_fn rows, void *ctx, size_t n, size_t have,
                  double *const *col, char *err, size_t errlen)
{
    const study_design *d = study_get_design(s);
    const model_t *m = study_model(s);
    size_t k = d->nfactors, np = m->nparams, nout = m->noutputs, nr = study_nresponses(s);
    double *in = malloc(CHUNK * np * sizeof *in), *out = malloc(CHUNK * (nout ? nout : 1) * sizeof *out);
    int *status = malloc(CHUNK * sizeof *status), rc = TS_OK;
    if (!in || !out || !status) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto done;
    }
    for (size_t r = 0; r < n && rc == TS_OK; r += CHUNK) {
        size_t c = n - r < CHUNK ? n - r : CHUNK;
        if ((rc = study_rows(s, r, c, in, err, errlen)))
            break;
        for (size_t f = 0; f < k; f++) {
            double *x = col[f] + r;
            size_t p = (size_t)d->factors[f].param;
            for (size_t i = 0; i < c; i++)
                x[i] = in[i * np + p];
        }
        if (r + c <= have)
            continue;
        if (rows(ctx, r, c, out, status)) {
            rc = ts_err(err, errlen, TS_EIO, "the result rows %zu.. cannot be read", r);
            break;
        }
        for (size_t j = 0; j < nr; j++)
            s_resp(col[k + j] + r, c, study_response_index(s, j), out, nout, status);
    }
done:
    free(in);
    free(out);
    free(status);
    return rc;
}

static void s_input_corr(const study_t *s, double *const *col, size_t n, uint64_t nrows, cJSON *sec,
                         cJSON *rep)
{
    const study_design *d = study_get_design(s);
    double *work = malloc(2 * n * sizeof *work);
    cJSON *o = cJSON_CreateObject(), *ps = o ? cJSON_AddArrayToObject(o, "pairs") : NULL;
    if (!work || !ps) {
        free(work);
        cJSON_Delete(o);
        report_int_note(rep, "out of memory: no input correlations");
        return;
    }
    cJSON_AddStringToObject(o, "kind", "input_correlations");
    cJSON_AddNumberToObject(o, "n", (double)n);
    cJSON_AddNumberToObject(o, "rows_of", (double)nrows);
    cJSON_AddStringToObject(o, "method", study_get_kind(s) == STUDY_LHS ? "iman-conover" : "gaussian copula");
    for (size_t i = 0; i < study_ncorrelations(s); i++) {
        int a, b;
        double r;
        cJSON *p = cJSON_CreateObject();
        if (!p || study_correlation(s, i, &a, &b, &r))
            break;
        cJSON_AddStringToObject(p, "a", d->factors[a].name);
        cJSON_AddStringToObject(p, "b", d->factors[b].name);
        cJSON_AddNumberToObject(p, "r", r);
        cJSON_AddNumberToObject(p, "pearson", gsl_stats_correlation(col[a], 1, col[b], 1, n));
        cJSON_AddNumberToObject(p, "spearman", gsl_stats_spearman(col[a], 1, col[b], 1, n, work));
        cJSON_AddItemToArray(ps, p);
    }
    cJSON_AddItemToArray(sec, o);
    free(work);
}

/* A response whose rows differ from the others': its rows' factors and
 * values copied into z[(k + 1) * n] and analysed alone. */
static int s_alone(double *const *col, size_t n, size_t k, size_t y, double *z, double **zc,
                   corrsens **out, char *why, size_t whylen)
{
    size_t nn = 0;
    char err[TS_ERRLEN];
    for (size_t r = 0; r < n; r++)
        if (!isnan(col[y][r]))
            nn++;
    for (size_t a = 0; a <= k; a++)
        zc[a] = z + a * nn;
    for (size_t r = 0, w = 0; r < n; r++) {
        if (isnan(col[y][r]))
            continue;
        for (size_t f = 0; f < k; f++)
            zc[f][w] = col[f][r];
        zc[k][w++] = col[y][r];
    }
    int rc = corrsens_compute_cols(zc, nn, k, 1, out, why, whylen, err, sizeof err);
    if (rc)
        snprintf(why, whylen, "%s", err);
    return rc == TS_ENOMEM ? rc : TS_OK;
}

void report_int_sampled(const study_t *s, report_sampled *sp, report_rows_fn rows, void *ctx,
                        cJSON *sec, cJSON *rep)
{
    const study_design *d = study_get_design(s);
    uint64_t nrows = study_nrows(s);
    size_t n = (size_t)study_sensitivity_rows(s), k = d->nfactors, nr = study_nresponses(s);
    size_t m = k + nr, nfast = 0, ncommon = 0, nalone = 0, have = 0;
    double *z = NULL, **col = NULL, **zc = NULL, *za = NULL;
    size_t *cnt = NULL;
    corrsens **res = NULL;
    char *why = NULL, err[TS_ERRLEN];
    const char **names = NULL;

    if (!rows || k == 0 || n < 3)
        return;
    if (n > UINT32_MAX) { /* "all" of a study past what the ranks number */
        report_int_note(rep, "no sensitivity: %zu rows is more than it is computed over "
                        "(4294967295); set analysis.sensitivity_rows", n);
        return;
    }
    if (sp && sp->z && sp->n == n && sp->m == m) { /* made beforehand: now ours */
        z = sp->z;
        sp->z = NULL;
        have = sp->covered;
    }
    if (n > SIZE_MAX / sizeof *z / m ||
        (!z && !(z = bigbuf_alloc(n * m * sizeof *z))) || !(col = malloc(m * sizeof *col)) ||
        !(zc = malloc(m * sizeof *zc)) || !(cnt = calloc(nr + 1, sizeof *cnt)) ||
        !(res = calloc(nr + 1, sizeof *res)) || !(why = calloc(nr + 1, TS_ERRLEN)) ||
        !(names = malloc(k * sizeof *names))) {
        report_int_note(rep, "no sensitivity: no memory for %zu rows x %zu values (lower "
                        "analysis.sensitivity_rows)", n, m);
        goto out;
    }
    for (size_t a = 0; a < m; a++)
        col[a] = z + a * n;
    for (size_t f = 0; f < k; f++)
        names[f] = d->factors[f].name;
    if (s_load(s, rows, ctx, n, have, col, err, sizeof err)) {
        report_int_note(rep, "no sensitivity: %s", err);
        goto out;
    }
    if (n < nrows)
        report_int_note(rep, "sensitivity%s over the first %zu of %llu rows (analysis.sensitivity_rows; "
                        "the first rows of an mc or lhs study are a random sample of it, those of a qmc "
                        "study the start of its sequence)",
                        study_ncorrelations(s) > 0 ? " and input correlations" : "", n,
                        (unsigned long long)nrows);
    if (study_ncorrelations(s) > 0)
        s_input_corr(s, col, n, nrows, sec, rep);

    /* the rows of each response, and those every response has */
    for (size_t r = 0; r < n; r++) {
        int all = 1;
        for (size_t j = 0; j < nr; j++) {
            int ok = !isnan(col[k + j][r]);
            cnt[j] += (size_t)ok;
            all &= ok;
        }
        ncommon += (size_t)all;
    }
    for (size_t j = 0; j < nr; j++) {
        if (cnt[j] == ncommon)
            nfast++;
        else if (cnt[j] > nalone)
            nalone = cnt[j];
    }
    /* responses with rows of their own first, while the factors are whole */
    if (nalone && !(za = bigbuf_alloc(nalone * (k + 1) * sizeof *za))) {
        report_int_note(rep, "no sensitivity: no memory for %zu rows x %zu values", nalone, k + 1);
        goto out;
    }
    for (size_t j = 0; j < nr; j++)
        if (cnt[j] != ncommon && s_alone(col, n, k, k + j, za, zc, &res[j], why + j * TS_ERRLEN, TS_ERRLEN)) {
            report_int_note(rep, "out of memory: no sensitivity");
            goto out;
        }
    bigbuf_free(za);
    za = NULL;
    if (nfast) {
        /* the shared rows, in place, then all those responses at once */
        size_t w = 0, f0 = 0, t = 0;
        while (cnt[f0] != ncommon)
            f0++;
        if (ncommon < n)
            for (size_t r = 0; r < n; r++) {
                if (isnan(col[k + f0][r]))
                    continue;
                for (size_t a = 0; a < m; a++)
                    col[a][w] = col[a][r];
                w++;
            }
        for (size_t a = 0; a < k; a++)
            zc[t++] = col[a];
        for (size_t j = 0; j < nr; j++)
            if (cnt[j] == ncommon)
                zc[t++] = col[k + j];
        corrsens **fr = calloc(nfast, sizeof *fr);
        char *fw = calloc(nfast, TS_ERRLEN);
        int rc = fr && fw ? corrsens_compute_cols(zc, ncommon, k, nfast, fr, fw, TS_ERRLEN, err, sizeof err)
                          : TS_ENOMEM;
        for (size_t j = 0, q = 0; j < nr && rc != TS_ENOMEM; j++) {
            if (cnt[j] != ncommon)
                continue;
            if (rc)
                snprintf(why + j * TS_ERRLEN, TS_ERRLEN, "%s", err);
            else if (!(res[j] = fr[q]))
                snprintf(why + j * TS_ERRLEN, TS_ERRLEN, "%s", fw + q * TS_ERRLEN);
            q++;
        }
        free(fr);
        free(fw);
        if (rc == TS_ENOMEM) {
            report_int_note(rep, "out of memory: no sensitivity");
            goto out;
        }
    }
    for (size_t j = 0; j < nr; j++) {
        cJSON *o;
        if (!res[j]) {
            report_int_note(rep, "sensitivity of %s is unavailable: %s", study_response(s, j),
                            why + j * TS_ERRLEN);
            continue;
        }
        if ((o = corrsens_json(res[j], names, study_response(s, j)))) {
            cJSON_AddNumberToObject(o, "rows_read", (double)n);
            cJSON_AddNumberToObject(o, "rows_of", (double)nrows);
            cJSON_AddItemToArray(sec, o);
        }
    }
out:
    for (size_t j = 0; res && j < nr; j++)
        corrsens_destroy(&res[j]);
    bigbuf_free(z);
    free(col);
    free(zc);
    bigbuf_free(za);
    free(cnt);
    free(res);
    free(why);
    free(names);
}
