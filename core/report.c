/* report.c - see report.h. */
#include "core/report.h"
#include "core/report_int.h"
#include "core/tables.h"

char *report_text(const cJSON *rep)
{
    return tables_render_string(rep);
}

#include "num/anova.h"
#include "base/err.h"
#include "num/robust.h"
#include "num/sensitivity.h"
#include "num/sn.h"
#include "num/select.h"
#include "num/stats.h"
#include "num/welch.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_sort.h>

#define BATCH 4096
#define MAX_PCT_ROWS 20000000ULL
#define SOBOL_NBOOT 200

struct report_acc {
    const study_t *s;
    const model_t *m;
    size_t nresp;
    int *ridx;
    stats_acc *acc;
    uint64_t n;
    uint64_t *status_n;   /* nstatuses + 1 (the last: out-of-range status) */
    int foot;             /* LifeSat: landing footprint about the target */
    int lat, lon;
    stats_foot fp;
    report_req req;       /* requirements (the landing area by default) and targets */
};

/* The footprint's origin: the study's latitude and longitude targets
 * (lifesat's default: the report's target point). */
static void s_foot_target(const study_t *s, double *lat, double *lon)
{
    const study_requirements *r = study_get_requirements(s);
    *lat = NAN;
    *lon = NAN;
    for (size_t k = 0; k < r->ntargets; k++) {
        if (strcmp(r->target[k].output, "latitude") == 0)
            *lat = r->target[k].value;
        else if (strcmp(r->target[k].output, "longitude") == 0)
            *lon = r->target[k].value;
    }
}

report_acc *report_acc_new(const study_t *s, char *err, size_t errlen)
{
    report_acc *a = calloc(1, sizeof *a);
    const model_t *m = study_model(s);

    if (!a)
        goto nomem;
    a->s = s;
    a->m = m;
    a->nresp = study_nresponses(s);
    a->ridx = calloc(a->nresp + 1, sizeof *a->ridx);
    a->acc = calloc(a->nresp + 1, sizeof *a->acc);
    a->status_n = calloc(m->nstatuses + 1, sizeof *a->status_n);
    if (!a->ridx || !a->acc || !a->status_n)
        goto nomem;
    for (size_t i = 0; i < a->nresp; i++) {
        a->ridx[i] = study_response_index(s, i);
        stats_acc_init(&a->acc[i]);
    }
    a->lat = model_output_index(m, "latitude");
    a->lon = model_output_index(m, "longitude");
    {
        double tlat, tlon;
        s_foot_target(s, &tlat, &tlon);
        a->foot = strcmp(m->name, "lifesat") == 0 && a->lat >= 0 && a->lon >= 0 &&
                  isfinite(tlat) && isfinite(tlon);
        stats_foot_init(&a->fp, a->foot ? tlat : 0, a->foot ? tlon : 0);
    }
    report_req_init(&a->req, study_get_requirements(s));
    return a;
nomem:
    report_acc_destroy(&a);
    ts_err(err, errlen, TS_ENOMEM, "out of memory for the study's accumulators");
    return NULL;
}

void report_acc_destroy(report_acc **ap)
{
    if (!ap || !*ap)
        return;
    free((*ap)->ridx);
    free((*ap)->acc);
    free((*ap)->status_n);
    free(*ap);
    *ap = NULL;
}

void report_acc_add(report_acc *a, const double *out, int status)
{
    size_t st = (status >= 0 && (size_t)status < a->m->nstatuses) ? (size_t)status : a->m->nstatuses;

    a->n++;
    a->status_n[st]++;
    for (size_t i = 0; i < a->nresp; i++)
        if (a->ridx[i] >= 0)
            stats_acc_add(&a->acc[i], out[a->ridx[i]]);
    if (a->foot)
        stats_foot_add(&a->fp, out[a->lat], out[a->lon]);
    report_req_add(&a->req, out, status);
}

int report_acc_merge(report_acc *a, const report_acc *b, char *err, size_t errlen)
{
    if (a->s != b->s)
        return ts_err(err, errlen, TS_EINVAL, "accumulators of different studies cannot be merged");
    a->n += b->n;
    for (size_t k = 0; k <= a->m->nstatuses; k++)
        a->status_n[k] += b->status_n[k];
    for (size_t i = 0; i < a->nresp; i++)
        stats_acc_merge(&a->acc[i], &b->acc[i]);
    report_req_merge(&a->req, &b->req);
    return a->foot ? stats_foot_merge(&a->fp, &b->fp, err, errlen) : TS_OK;
}

uint64_t report_acc_count(const report_acc *a)
{
    return a->n;
}

static void s_counts(cJSON *rep, const report_acc *acc, uint64_t nrows)
{
    const model_t *m = acc->m;
    cJSON *counts = cJSON_AddObjectToObject(rep, "counts"), *st;

    cJSON_AddNumberToObject(counts, "rows", (double)nrows);
    cJSON_AddNumberToObject(counts, "with_result", (double)acc->n);
    st = cJSON_AddObjectToObject(counts, "statuses");
    for (size_t k = 0; k < m->nstatuses; k++)
        cJSON_AddNumberToObject(st, m->statuses[k], (double)acc->status_n[k]);
    if (acc->status_n[m->nstatuses])
        cJSON_AddNumberToObject(st, "unknown", (double)acc->status_n[m->nstatuses]);
}

cJSON *report_acc_json(const report_acc *a)
{
    cJSON *rep = report_int_new(a->s), *sec;
    stats_foot_summary fs;

    if (!rep)
        return NULL;
    sec = cJSON_GetObjectItemCaseSensitive(rep, "sections");
    s_counts(rep, a, study_nrows(a->s));
    for (size_t i = 0; i < a->nresp; i++) {
        stats_summary sum;
        stats_acc_summary(&a->acc[i], &sum);
        cJSON_AddItemToArray(sec, stats_summary_json(study_response(a->s, i), &sum, NULL));
    }
    if (a->foot && stats_foot_summarize(&a->fp, &fs, NULL, 0) == TS_OK)
        cJSON_AddItemToArray(sec, stats_foot_json(&a->fp, &fs));
    return rep;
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

static const char *s_status_name(const model_t *m, int st)
{
    if (st < 0)
        return "no result";
    if ((size_t)st < m->nstatuses)
        return m->statuses[st];
    return "unknown status";
}

static void s_pool_flags(const study_analysis *an, const study_factor *f, size_t nf,
                         unsigned char *flags, cJSON *rep, int warn)
{
    memset(flags, 0, nf ? nf : 1);
    for (size_t p = 0; an && p < an->npool; p++) {
        int found = 0;
        for (size_t k = 0; k < nf; k++)
            if (strcmp(an->pool[p], f[k].name) == 0) {
                flags[k] = 1;
                found = 1;
            }
        if (!found && warn)
            report_int_note(rep, "pool: '%s' is not a factor of this design; it was not pooled", an->pool[p]);
    }
}

static int s_sn_from_study(const study_sn *in, sn_spec *out)
{
    switch (in->type) {
    case STUDY_SN_NOMINAL: out->type = SN_NTB; out->target = in->target; return 1;
    case STUDY_SN_NOMINAL_VAR: out->type = SN_NTB2; out->target = NAN; return 1;
    case STUDY_SN_SMALLER: out->type = SN_STB; out->target = NAN; return 1;
    case STUDY_SN_LARGER: out->type = SN_LTB; out->target = NAN; return 1;
    }
    return 0;
}

/* --- sections by kind ---------------------------------------------------- */

static void s_section_oa(const study_t *s, const double *out, const int *status, cJSON *sec,
                         cJSON *rep)
{
    const study_design *d = study_get_design(s);
    const study_analysis *an = study_get_analysis(s);
    const model_t *m = study_model(s);
    size_t nf = d->nfactors, nout = m->noutputs, N = (size_t)d->runs;
    size_t ni = an ? an->ninter : 0, nt = nf + ni;
    int *lv = calloc((nf + 2 * ni) * N + 1, sizeof *lv);
    double *y = calloc(N + 1, sizeof *y);
    anova_factor *fac = calloc(nt + 1, sizeof *fac);
    unsigned char *pool = calloc(nt + 1, 1);
    char (*iname)[2 * STUDY_NAME_MAX + 4] = calloc(ni + 1, sizeof *iname);
    anova_opts o;

    if (!lv || !y || !fac || !pool || !iname) {
        report_int_note(rep, "out of memory: no ANOVA");
        goto out;
    }
    for (size_t f = 0; f < nf; f++) {
        for (size_t r = 0; r < N; r++)
            lv[f * N + r] = d->cells[r * (size_t)d->ncols + (size_t)d->factors[f].column] + 1;
        fac[f].name = d->factors[f].name;
        fac[f].level = lv + f * N;
    }
    /* interactions: a row over their columns (Taguchi's tables, study.h) */
    for (size_t q = 0; q < ni; q++) {
        int *l1 = lv + (nf + 2 * q) * N, *l2 = l1 + N;
        snprintf(iname[q], sizeof iname[q], "%s x %s", d->factors[an->inter_factor[q][0]].name,
                 d->factors[an->inter_factor[q][1]].name);
        for (size_t r = 0; r < N; r++) {
            l1[r] = d->cells[r * (size_t)d->ncols + (size_t)an->inter_col[q][0]] + 1;
            if (an->inter_ncols[q] > 1)
                l2[r] = d->cells[r * (size_t)d->ncols + (size_t)an->inter_col[q][1]] + 1;
        }
        fac[nf + q].name = iname[q];
        fac[nf + q].level = l1;
        fac[nf + q].level2 = an->inter_ncols[q] > 1 ? l2 : NULL;
        fac[nf + q].interaction = 1;
    }
    s_pool_flags(an, d->factors, nf, pool, rep, 1);
    o.pool = pool;
    o.auto_pool = an ? an->pool_auto : 0;
    o.alpha = (an && isfinite(an->pool_alpha) && an->pool_alpha > 0) ? an->pool_alpha : 0.05;
    for (size_t i = 0; i < study_nresponses(s); i++) {
        const char *name = study_response(s, i);
        int idx = study_response_index(s, i), bad = -1;
        anova_result *ar = NULL;
        char err[TS_ERRLEN];
        if (an && an->anova && an->anova_response[0] && strcmp(an->anova_response, name) != 0)
            continue;
        for (size_t r = 0; r < N; r++) {
            y[r] = out[r * nout + (size_t)idx];
            if (!isfinite(y[r]) && bad < 0)
                bad = (int)r;
        }
        if (bad >= 0) {
            report_int_note(rep, "ANOVA of %s is unavailable: row %d has no value (%s)", name, bad,
                   s_status_name(m, status[bad]));
            continue;
        }
        if (an && an->weighted_mean) {
            double wm, plain = 0;
            cJSON *w = cJSON_CreateObject();
            for (size_t r = 0; r < N; r++)
                plain += y[r] / (double)N;
            if (w && study_weighted_mean(s, y, &wm, err, sizeof err) == TS_OK) {
                cJSON_AddStringToObject(w, "kind", "weighted_mean");
                cJSON_AddStringToObject(w, "response", name);
                cJSON_AddNumberToObject(w, "mean", wm);
                cJSON_AddNumberToObject(w, "unweighted_mean", plain);
                cJSON_AddNumberToObject(w, "runs", (double)N);
                cJSON_AddItemToArray(sec, w);
            } else {
                cJSON_Delete(w);
                report_int_note(rep, "weighted mean of %s is unavailable: %s", name, err);
            }
        }
        if (anova_compute(y, N, fac, nt, &o, &ar, err, sizeof err)) {
            report_int_note(rep, "ANOVA of %s is unavailable: %s", name, err);
            continue;
        }
        cJSON_AddItemToArray(sec, anova_json(ar, name));
        anova_destroy(&ar);
    }
out:
    free(lv);
    free(y);
    free(fac);
    free(pool);
    free(iname);
}

static void s_section_robust(const study_t *s, const double *out, cJSON *sec, cJSON *rep)
{
    const study_design *inner = study_get_inner(s);
    const study_analysis *an = study_get_analysis(s);
    const model_t *m = study_model(s);
    size_t ni = (size_t)study_n_inner(s), no = (size_t)study_n_outer(s), nf = inner->nfactors;
    size_t nout = m->noutputs;
    int *lv = calloc(nf * ni + 1, sizeof *lv), *tmp = calloc(nf + 1, sizeof *tmp);
    double *vals = calloc(ni * no + 1, sizeof *vals);
    const double **rows = calloc(ni + 1, sizeof *rows);
    size_t *ny = calloc(ni + 1, sizeof *ny);
    anova_factor *fac = calloc(nf + 1, sizeof *fac);
    unsigned char *pool = calloc(nf + 1, 1);

    if (!lv || !tmp || !vals || !rows || !ny || !fac || !pool) {
        report_int_note(rep, "out of memory: no robust tables");
        goto out;
    }
    for (size_t i = 0; i < ni; i++) {
        study_row_inner_levels(s, i, tmp, NULL, 0);
        for (size_t f = 0; f < nf; f++)
            lv[f * ni + i] = tmp[f] + 1;
    }
    for (size_t f = 0; f < nf; f++) {
        fac[f].name = inner->factors[f].name;
        fac[f].level = lv + f * ni;
    }
    s_pool_flags(an, inner->factors, nf, pool, rep, 0);
    for (size_t i = 0; i < study_nresponses(s); i++) {
        const char *name = study_response(s, i);
        int idx = study_response_index(s, i), wanted = 0, any = 0;
        sn_spec sn[8];
        size_t nsn = 0, dropped = 0;
        double target = NAN;
        robust_input in;
        robust_result *rr = NULL;
        char err[TS_ERRLEN];

        for (size_t k = 0; an && k < an->nsn; k++) {
            any = 1;
            if (!an->sn[k].response[0] || strcmp(an->sn[k].response, name) == 0) {
                wanted = 1;
                if (s_sn_from_study(&an->sn[k], &sn[nsn]))
                    nsn++;
                if (!isfinite(target) && an->sn[k].type == STUDY_SN_NOMINAL)
                    target = an->sn[k].target;
            }
        }
        if (an && an->anova && an->anova_response[0]) {
            any = 1;
            if (strcmp(an->anova_response, name) == 0)
                wanted = 1;
        }
        if (any && !wanted)
            continue;
        if (an && an->adjust_response[0] && strcmp(an->adjust_response, name) == 0 &&
            isfinite(an->adjust_target))
            target = an->adjust_target;
        for (size_t r = 0; r < ni; r++) {
            size_t k = 0;
            for (size_t j = 0; j < no; j++) {
                double v = out[(r * no + j) * nout + (size_t)idx];
                if (isfinite(v))
                    vals[r * no + k++] = v;
                else
                    dropped++;
            }
            rows[r] = vals + r * no;
            ny[r] = k;
        }
        if (dropped)
            report_int_note(rep, "robust tables of %s: %zu outer flights without a value were left out",
                   name, dropped);
        memset(&in, 0, sizeof in);
        in.nrows = ni;
        in.nfactors = nf;
        in.factors = fac;
        in.y = rows;
        in.ny = ny;
        in.nsn = nsn;
        in.sn = sn;
        in.target = target;
        in.anova.pool = pool;
        in.anova.auto_pool = an ? an->pool_auto : 0;
        in.anova.alpha = (an && isfinite(an->pool_alpha) && an->pool_alpha > 0) ? an->pool_alpha : 0.05;
        if (robust_compute(&in, &rr, err, sizeof err)) {
            report_int_note(rep, "robust tables of %s are unavailable: %s", name, err);
            continue;
        }
        {
            cJSON *rj = robust_json(rr, name);
            cJSON *fl = rj ? cJSON_AddArrayToObject(rj, "factor_levels") : NULL;
            /* the control factors' actual level values, level 1 first */
            for (size_t f = 0; fl && f < inner->nfactors; f++) {
                cJSON *vals = cJSON_CreateArray();
                for (int l = 0; vals && l < inner->factors[f].nlevels; l++)
                    cJSON_AddItemToArray(vals, cJSON_CreateNumber(inner->factors[f].levels[l]));
                cJSON_AddItemToArray(fl, vals);
            }
            /* the additive prediction at each verification point (Sec. 4.4) */
            for (size_t v = 0; an && rj && v < an->nverify; v++) {
                cJSON *pj = robust_prediction_json(rr, an->verify_levels[v], err, sizeof err);
                if (!pj) {
                    report_int_note(rep, "verification %zu: %s", v + 1, err);
                    continue;
                }
                if (an->verify_nover[v])
                    cJSON_AddStringToObject(pj, "note",
                                            "the verification run also moves nominal inputs, "
                                            "which the additive model does not see");
                robust_json_add_prediction(rj, pj);
            }
            cJSON_AddItemToArray(sec, rj);
        }
        robust_destroy(&rr);
    }
out:
    free(lv);
    free(tmp);
    free(vals);
    free(rows);
    free(ny);
    free(fac);
    free(pool);
}

static void s_section_taylor(const study_t *s, const double *out, cJSON *sec, cJSON *rep)
{
    const study_design *d = study_get_design(s);
    const model_t *m = study_model(s);
    size_t k = d->nfactors, nout = m->noutputs;
    double *yp = calloc(k + 1, sizeof *yp), *ym = calloc(k + 1, sizeof *ym);
    double *h = calloc(k + 1, sizeof *h), *sg = calloc(k + 1, sizeof *sg);
    const char **names = calloc(k + 1, sizeof *names);

    if (!yp || !ym || !h || !sg || !names) {
        report_int_note(rep, "out of memory: no Taylor estimate");
        goto out;
    }
    for (size_t f = 0; f < k; f++) {
        const study_factor *x = &d->factors[f];
        names[f] = x->name;
        h[f] = study_taylor_step(s, f);
        sg[f] = x->dist == STUDY_DIST_LEVELS ? NAN : dist_sd(&x->law);
    }
    for (size_t i = 0; i < study_nresponses(s); i++) {
        const char *name = study_response(s, i);
        size_t idx = (size_t)study_response_index(s, i);
        sens_taylor *t = NULL;
        char err[TS_ERRLEN];
        for (size_t f = 0; f < k; f++) {
            yp[f] = out[(2 * f + 1) * nout + idx];
            ym[f] = out[(2 * f + 2) * nout + idx];
        }
        if (sens_taylor_compute(out[idx], yp, ym, h, sg, k, &t, err, sizeof err)) {
            report_int_note(rep, "Taylor estimate of %s is unavailable: %s", name, err);
            continue;
        }
        cJSON_AddItemToArray(sec, sens_taylor_json(t, names, name));
        sens_taylor_destroy(&t);
    }
out:
    free(yp);
    free(ym);
    free(h);
    free(sg);
    free(names);
}

static void s_section_sobol(const study_t *s, const double *out, cJSON *sec, cJSON *rep)
{
    const study_design *d = study_get_design(s);
    const model_t *m = study_model(s);
    size_t k = d->nfactors, nout = m->noutputs, N = (size_t)study_sobol_n(s);
    double *yA = calloc(N + 1, sizeof *yA), *yB = calloc(N + 1, sizeof *yB);
    double *yAB = calloc(N * k + 1, sizeof *yAB);
    const char **names = calloc(k + 1, sizeof *names);

    if (!yA || !yB || !yAB || !names) {
        report_int_note(rep, "out of memory: no Sobol indices");
        goto out;
    }
    for (size_t f = 0; f < k; f++)
        names[f] = d->factors[f].name;
    for (size_t i = 0; i < study_nresponses(s); i++) {
        const char *name = study_response(s, i);
        size_t idx = (size_t)study_response_index(s, i);
        sens_sobol *so = NULL;
        char err[TS_ERRLEN];
        for (size_t j = 0; j < N; j++) {
            yA[j] = out[j * nout + idx];
            yB[j] = out[(N + j) * nout + idx];
            for (size_t f = 0; f < k; f++)
                yAB[f * N + j] = out[((2 + f) * N + j) * nout + idx];
        }
        if (sens_sobol_compute(yA, yB, yAB, N, k, SOBOL_NBOOT, (unsigned long)d->seed, 0.95, &so,
                               err, sizeof err)) {
            report_int_note(rep, "Sobol indices of %s are unavailable: %s", name, err);
            continue;
        }
        cJSON_AddItemToArray(sec, sens_sobol_json(so, names, name));
        sens_sobol_destroy(&so);
    }
out:
    free(yA);
    free(yB);
    free(yAB);
    free(names);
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

int report_build(const study_t *s, const report_acc *acc_in, report_rows_fn rows, void *ctx,
                 cJSON **out, char *err, size_t errlen)
{
    study_kind kind = study_get_kind(s);
    const model_t *m = study_model(s);
    uint64_t nrows = study_nrows(s);
    int sampled = kind == STUDY_MC || kind == STUDY_LHS || kind == STUDY_QMC;
    int design = kind == STUDY_OA || kind == STUDY_ROBUST || kind == STUDY_TAYLOR || kind == STUDY_SOBOL;
    report_acc *own = NULL;
    const report_acc *acc = acc_in;
    double *all = NULL;
    int *status = NULL;
    cJSON *rep = NULL, *sec;
    int rc;

    *out = NULL;
    if (kind == STUDY_CAMPAIGN)
        return ts_err(err, errlen, TS_EINVAL,
                      "study '%s' is a campaign: its report is report_campaign over its children",
                      study_name(s));
    if (!rows && (design || !acc))
        return ts_err(err, errlen, TS_EINVAL,
                      "the report of study '%s' (kind %s) needs its result rows", study_name(s),
                      study_kind_name(kind));
    rep = report_int_new(s);
    if (!rep)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    sec = cJSON_GetObjectItemCaseSensitive(rep, "sections");

    if (design) {
        rc = s_fetch(rows, ctx, m->noutputs, 0, nrows, &all, &status, err, errlen);
        if (rc)
            goto fail;
        /* a row without a result has no outputs, whatever the buffer holds */
        for (uint64_t r = 0; r < nrows; r++)
            if (status[r] < 0)
                for (size_t j = 0; j < m->noutputs; j++)
                    all[r * m->noutputs + j] = NAN;
    }
    if (!acc) {
        if (!(own = report_acc_new(s, err, errlen))) {
            rc = TS_ENOMEM;
            goto fail;
        }
        if (all) {
            for (uint64_t r = 0; r < nrows; r++)
                if (status[r] >= 0)
                    report_acc_add(own, all + r * m->noutputs, status[r]);
        } else {
            for (uint64_t r = 0; r < nrows; r += BATCH) {
                double *o;
                int *stb;
                uint64_t k = nrows - r < BATCH ? nrows - r : BATCH;
                rc = s_fetch(rows, ctx, m->noutputs, r, k, &o, &stb, err, errlen);
                if (rc)
                    goto fail;
                for (uint64_t j = 0; j < k; j++)
                    if (stb[j] >= 0)
                        report_acc_add(own, o + j * m->noutputs, stb[j]);
                free(o);
                free(stb);
            }
        }
        acc = own;
    }

    s_counts(rep, acc, nrows);
    if (acc->n < nrows)
        report_int_note(rep, "%llu of %llu rows have no result", (unsigned long long)(nrows - acc->n),
               (unsigned long long)nrows);

    /* statistics per response */
    for (size_t i = 0; i < acc->nresp; i++) {
        stats_summary sum;
        double pct[STATS_NPCT], *p = NULL;
        stats_acc_summary(&acc->acc[i], &sum);
        if (sampled && rows && nrows <= MAX_PCT_ROWS && sum.n > 0) {
            double *v = malloc((size_t)nrows * sizeof *v);
            size_t nv = 0;
            if (v) {
                for (uint64_t r = 0; r < nrows; r += BATCH) {
                    double *o;
                    int *stb;
                    uint64_t k = nrows - r < BATCH ? nrows - r : BATCH;
                    rc = s_fetch(rows, ctx, m->noutputs, r, k, &o, &stb, err, errlen);
                    if (rc) {
                        free(v);
                        goto fail;
                    }
                    for (uint64_t j = 0; j < k; j++) {
                        double x = o[j * m->noutputs + (size_t)acc->ridx[i]];
                        if (stb[j] >= 0 && isfinite(x))
                            v[nv++] = x;
                    }
                    free(o);
                    free(stb);
                }
                if (nv > 0) {
                    double pf[STATS_NPCT];
                    for (int k = 0; k < STATS_NPCT; k++)
                        pf[k] = stats_pct_levels[k] / 100.0;
                    /* selection, not a sort: the same values bit for bit
                     * (num/select.h), a third of the broker's CPU less */
                    if (select_percentiles(v, nv, pf, STATS_NPCT, pct, NULL, 0) == TS_OK)
                        p = pct;
                }
                free(v);
            }
        }
        cJSON_AddItemToArray(sec, stats_summary_json(study_response(s, i), &sum, p));
    }

    if (sampled && acc->foot) {
        stats_foot_summary fs;
        char e2[TS_ERRLEN];
        if (stats_foot_summarize(&acc->fp, &fs, e2, sizeof e2) == TS_OK)
            cJSON_AddItemToArray(sec, stats_foot_json(&acc->fp, &fs));
        else
            report_int_note(rep, "no footprint: %s", e2);
    }
    if (sampled)
        report_req_sections(&acc->req, m, sec, rep);

    if (sampled)
        report_int_sampled(s, rows, ctx, sec, rep);
    switch (kind) {
    case STUDY_OA: s_section_oa(s, all, status, sec, rep); break;
    case STUDY_ROBUST: s_section_robust(s, all, sec, rep); break;
    case STUDY_TAYLOR: s_section_taylor(s, all, sec, rep); break;
    case STUDY_SOBOL: s_section_sobol(s, all, sec, rep); break;
    default: break;
    }
    if (design) {
        uint64_t missing = 0;
        for (uint64_t r = 0; r < nrows; r++)
            if (status[r] < 0)
                missing++;
        if (missing && kind != STUDY_OA)
            report_int_note(rep, "%llu design rows have no result; the analyses above treat them as missing",
                   (unsigned long long)missing);
    }
    free(all);
    free(status);
    report_acc_destroy(&own);
    *out = rep;
    return TS_OK;
fail:
    free(all);
    free(status);
    report_acc_destroy(&own);
    cJSON_Delete(rep);
    return rc;
}

