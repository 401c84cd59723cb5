/* report.c - see report.h. */
#include "core/report.h"
#include "core/report_int.h"
#include "core/tables.h"

char *report_text(const cJSON *rep)
{
    return tables_render_string(rep);
}

#include "base/err.h"
#include "core/report_design.h"
#include "num/stats.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_sort.h>

#define BATCH 4096

void report_int_counts(cJSON *rep, const model_t *m, const report_part *acc, uint64_t nrows)
{
    cJSON *counts = cJSON_AddObjectToObject(rep, "counts"), *st;

    cJSON_AddNumberToObject(counts, "rows", (double)nrows);
    cJSON_AddNumberToObject(counts, "with_result", (double)acc->n);
    /* rows that failed have no result: counted apart, not as a status */
    if (acc->status_n[m->nstatuses])
        cJSON_AddNumberToObject(counts, "failed", (double)acc->status_n[m->nstatuses]);
    st = cJSON_AddObjectToObject(counts, "statuses");
    for (size_t k = 0; k < m->nstatuses; k++)
        cJSON_AddNumberToObject(st, m->statuses[k], (double)acc->status_n[k]);
}

void report_int_failed(cJSON *stats, const report_part *acc, size_t i)
{
    if (stats && acc->failed_nv[i])
        cJSON_AddNumberToObject(stats, "failed", (double)acc->failed_nv[i]);
}

/* --- helpers -------------------------------------------------------------- */

void report_int_note(cJSON *rep, const char *fmt, ...)
{
    char buf[768];
    va_list ap;
    cJSON *notes = cJSON_GetObjectItemCaseSensitive(rep, "notes");

    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (!notes)
        notes = cJSON_AddArrayToObject(rep, "notes");
    cJSON_AddItemToArray(notes, cJSON_CreateString(buf));
}

/* Rows first .. first+n-1 into new arrays out[n * nout], status[n]. */
static int s_fetch(report_rows_fn rows, void *ctx, size_t nout, uint64_t first, uint64_t n,
                   double **outp, int **statusp, char *err, size_t errlen)
{
    double *out = malloc((size_t)(n ? n : 1) * nout * sizeof *out);
    int *status = malloc((size_t)(n ? n : 1) * sizeof *status);
    int rc;

    *outp = NULL;
    *statusp = NULL;
    if (!out || !status) {
        free(out);
        free(status);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory reading %llu result rows",
                      (unsigned long long)n);
    }
    for (uint64_t r = 0; r < n; r += BATCH) {
        size_t k = (size_t)(n - r < BATCH ? n - r : BATCH);
        rc = rows(ctx, first + r, k, out + (size_t)r * nout, status + r);
        if (rc) {
            free(out);
            free(status);
            return ts_err(err, errlen, rc, "reading result rows %llu..%llu failed",
                          (unsigned long long)(first + r), (unsigned long long)(first + r + k - 1));
        }
    }
    *outp = out;
    *statusp = status;
    return TS_OK;
}

/* --- the report ------------------------------------------------------------ */

cJSON *report_int_new(const study_t *s)
{
    cJSON *rep = cJSON_CreateObject();
    const model_t *m = study_model(s);
    char title[256];

    if (!rep)
        return NULL;
    cJSON_AddStringToObject(rep, "kind", "report");
    cJSON_AddStringToObject(rep, "study", study_name(s));
    cJSON_AddStringToObject(rep, "study_kind", study_kind_name(study_get_kind(s)));
    if (m) {
        cJSON_AddStringToObject(rep, "model", m->name);
        snprintf(title, sizeof title, "Study %s (%s, model %s)", study_name(s),
                 study_kind_name(study_get_kind(s)), m->name);
    } else {
        snprintf(title, sizeof title, "Study %s (%s)", study_name(s),
                 study_kind_name(study_get_kind(s)));
    }
    cJSON_AddStringToObject(rep, "title", title);
    cJSON_AddArrayToObject(rep, "sections");
    return rep;
}

/* The accumulators of the rows read back in row order (the same blocks
 * the broker fills as rows arrive, and the same design accumulator: the
 * same bits). */
static int s_readback(const study_t *s, report_rows_fn rows, void *ctx, report_acc **accp,
                      char *err, size_t errlen)
{
    const model_t *m = study_model(s);
    uint64_t nrows = study_nrows(s);
    report_acc *acc = report_acc_new(s, err, errlen);
    int rc = acc ? TS_OK : TS_ENOMEM;

    *accp = NULL;
    for (uint64_t r = 0; rc == TS_OK && r < nrows; r += BATCH) {
        double *o;
        int *stb;
        uint64_t k = nrows - r < BATCH ? nrows - r : BATCH;
        if ((rc = s_fetch(rows, ctx, m->noutputs, r, k, &o, &stb, err, errlen)))
            break;
        rc = report_acc_add_rows(acc, r, (size_t)k, o, m->noutputs, stb);
        free(o);
        free(stb);
    }
    if (rc && acc && report_acc_failed(acc))
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory for the study's accumulators");
    if (rc) {
        report_acc_destroy(&acc);
        return rc;
    }
    *accp = acc;
    return TS_OK;
}

int report_build(const study_t *s, report_acc *acc_in, report_rows_fn rows, void *ctx,
                 cJSON **out, char *err, size_t errlen)
{
    study_kind kind = study_get_kind(s);
    const model_t *m = study_model(s);
    uint64_t nrows = study_nrows(s);
    int sampled = kind == STUDY_MC || kind == STUDY_LHS || kind == STUDY_QMC;
    int design = report_design_kind(s);
    report_acc *own = NULL, *acc = acc_in;
    const report_part *tot;
    report_layout lay;
    double *pct = NULL;
    int *have = NULL;
    report_sampled *sp = NULL;
    cJSON *rep = NULL, *sec;
    int rc;

    *out = NULL;
    if (kind == STUDY_CAMPAIGN)
        return ts_err(err, errlen, TS_EINVAL,
                      "study '%s' is a campaign: its report is report_campaign over its children",
                      study_name(s));
    /* the design tables come from the accumulators when every row was
     * given to them, else from the rows read back */
    if (acc && design && !report_design_complete(report_acc_design(acc)))
        acc = NULL;
    if (!rows && !acc)
        return ts_err(err, errlen, TS_EINVAL,
                      "the report of study '%s' (kind %s) needs its result rows", study_name(s),
                      study_kind_name(kind));
    rep = report_int_new(s);
    if (!rep)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    sec = cJSON_GetObjectItemCaseSensitive(rep, "sections");

    if (!acc) {
        if ((rc = s_readback(s, rows, ctx, &own, err, errlen)))
            goto fail;
        acc = own;
    }
    if (!(tot = report_acc_total(acc, &lay))) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory for the study's accumulators");
        goto fail;
    }

    report_int_counts(rep, m, tot, nrows);
    uint64_t failed = tot->status_n[m->nstatuses];
    if (tot->n + failed < nrows)
        report_int_note(rep, "%llu of %llu rows have no result",
                        (unsigned long long)(nrows - tot->n - failed), (unsigned long long)nrows);
    if (failed)
        report_int_note(rep, "%llu of %llu rows failed ('tsimoa results' gives each one's reason)",
                        (unsigned long long)failed, (unsigned long long)nrows);

    /* statistics per response, percentiles by exact selection */
    pct = calloc(lay.nresp * STATS_NPCT + 1, sizeof *pct);
    have = calloc(lay.nresp + 1, sizeof *have);
    if (!pct || !have) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto fail;
    }
    if (sampled && rows) {
        double pf[STATS_NPCT];
        for (int k = 0; k < STATS_NPCT; k++)
            pf[k] = stats_pct_levels[k] / 100.0;
        /* the sensitivity's rows are kept from the percentiles' pass */
        sp = report_sampled_new(s);
        if ((rc = report_acc_percentiles(acc, rows, ctx, sp ? report_sampled_tap : NULL, sp, pf,
                                         STATS_NPCT, pct, have, err, errlen)))
            goto fail;
    }
    for (size_t i = 0; i < lay.nresp; i++) {
        stats_summary sum;
        stats_acc_summary(&tot->acc[i], &sum);
        cJSON *sj = stats_summary_json(study_response(s, i), &sum,
                                       have[i] && sum.n > 0 ? pct + i * STATS_NPCT : NULL);
        report_int_failed(sj, tot, i);
        cJSON_AddItemToArray(sec, sj);
    }

    if (sampled && lay.foot) {
        stats_foot_summary fs;
        char e2[TS_ERRLEN];
        if (stats_foot_summarize(&tot->fp, &fs, e2, sizeof e2) == TS_OK)
            cJSON_AddItemToArray(sec, stats_foot_json(&tot->fp, &fs));
        else
            report_int_note(rep, "no footprint: %s", e2);
    }
    if (sampled)
        report_req_sections(&tot->req, m, sec, rep);

    if (sampled)
        report_int_sampled(s, sp, rows, ctx, sec, rep);
    if (design)
        report_design_sections(report_acc_design(acc), sec, rep);
    rc = TS_OK;
    *out = rep;
    rep = NULL;
fail:
    report_sampled_destroy(&sp);
    free(pct);
    free(have);
    report_acc_destroy(&own);
    cJSON_Delete(rep);
    return rc;
}
