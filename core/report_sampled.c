/* report_sampled.c - the report sections of sampled studies (mc, lhs, qmc)
 * that need the inputs beside the outputs: the sample correlations of the
 * requested correlated pairs ("input_correlations") and the input-output
 * sensitivity of every response ("sensitivity", num/corrsens.h). The
 * inputs are made again from the spec (study_rows: a row is a pure
 * function of the spec and its number); rows without a result, or without
 * a finite value of a response, are left out of that response's figures. */
#include "core/report_int.h"

#include "base/err.h"
#include "num/corrsens.h"

#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define CHUNK 4096

/* inputs x[n * k] (factor order) and outputs out[n * nout], status[n] */
static int s_load(const study_t *s, report_rows_fn rows, void *ctx, size_t n, double *x,
                  double *out, int *status, char *err, size_t errlen)
{
    const study_design *d = study_get_design(s);
    const model_t *m = study_model(s);
    size_t k = d->nfactors, np = m->nparams, nout = m->noutputs;
    double *in = malloc(CHUNK * np * sizeof *in);
    int rc = TS_OK;
    if (!in)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    for (size_t r = 0; r < n && rc == TS_OK; r += CHUNK) {
        size_t c = n - r < CHUNK ? n - r : CHUNK;
        if ((rc = study_rows(s, r, c, in, err, errlen)))
            break;
        for (size_t i = 0; i < c; i++)
            for (size_t f = 0; f < k; f++)
                x[(r + i) * k + f] = in[i * np + (size_t)d->factors[f].param];
        if (rows(ctx, r, c, out + r * nout, status + r))
            rc = ts_err(err, errlen, TS_EIO, "the result rows %zu.. cannot be read", r);
    }
    free(in);
    return rc;
}

static void s_input_corr(const study_t *s, const double *x, size_t n, cJSON *sec, cJSON *rep)
{
    const study_design *d = study_get_design(s);
    size_t k = d->nfactors;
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
        cJSON_AddNumberToObject(p, "pearson", gsl_stats_correlation(x + a, k, x + b, k, n));
        cJSON_AddNumberToObject(p, "spearman", gsl_stats_spearman(x + a, k, x + b, k, n, work));
        cJSON_AddItemToArray(ps, p);
    }
    cJSON_AddItemToArray(sec, o);
    free(work);
}

void report_int_sampled(const study_t *s, report_rows_fn rows, void *ctx, cJSON *sec, cJSON *rep)
{
    const study_design *d = study_get_design(s);
    const model_t *m = study_model(s);
    size_t n = (size_t)study_nrows(s), k = d->nfactors, nout = m->noutputs;
    double *x = NULL, *out = NULL, *xs = NULL, *ys = NULL;
    int *status = NULL;
    const char **names = NULL;
    char err[TS_ERRLEN];

    if (!rows || k == 0 || n < 3)
        return;
    if ((double)n * (double)(k + nout) > REPORT_SAMPLED_MAX) {
        report_int_note(rep, "no sensitivity: %zu rows x %zu values is more than the report reads "
                        "(%.0f)", n, k + nout, (double)REPORT_SAMPLED_MAX);
        return;
    }
    x = malloc(n * k * sizeof *x);
    out = malloc(n * nout * sizeof *out);
    status = malloc(n * sizeof *status);
    xs = malloc(n * k * sizeof *xs);
    ys = malloc(n * sizeof *ys);
    names = malloc(k * sizeof *names);
    if (!x || !out || !status || !xs || !ys || !names) {
        report_int_note(rep, "out of memory: no sensitivity");
        goto out;
    }
    if (s_load(s, rows, ctx, n, x, out, status, err, sizeof err)) {
        report_int_note(rep, "no sensitivity: %s", err);
        goto out;
    }
    if (study_ncorrelations(s) > 0)
        s_input_corr(s, x, n, sec, rep);
    for (size_t f = 0; f < k; f++)
        names[f] = d->factors[f].name;
    for (size_t i = 0; i < study_nresponses(s); i++) {
        size_t idx = (size_t)study_response_index(s, i), nn = 0;
        corrsens *c = NULL;
        for (size_t r = 0; r < n; r++) {
            double y = out[r * nout + idx];
            if (status[r] < 0 || !isfinite(y))
                continue;
            memcpy(xs + nn * k, x + r * k, k * sizeof *xs);
            ys[nn++] = y;
        }
        if (corrsens_compute(xs, ys, nn, k, &c, err, sizeof err)) {
            report_int_note(rep, "sensitivity of %s is unavailable: %s", study_response(s, i), err);
            continue;
        }
        cJSON_AddItemToArray(sec, corrsens_json(c, names, study_response(s, i)));
        corrsens_destroy(&c);
    }
out:
    free(x);
    free(out);
    free(status);
    free(xs);
    free(ys);
    free(names);
}
