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
#include "num/stats.h"
#include "num/welch.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_sort.h>

#define BATCH 4096
#define SOBOL_NBOOT 200

void report_int_counts(cJSON *rep, const model_t *m, const report_part *acc, uint64_t nrows)
{
    cJSON *counts = cJSON_AddObjectToObject(rep, "counts"), *st;

    cJSON_AddNumberToObject(counts, "rows", (double)nrows);
    cJSON_AddNumberToObject(counts, "with_result", (double)acc->n);
    st = cJSON_AddObjectToObject(counts, "statuses");
    for (size_t k = 0; k < m->nstatuses; k++)
        cJSON_AddNumberToObject(st, m->statuses[k], (double)acc->status_n[k]);
    if (acc->status_n[m->nstatuses])
        cJSON_AddNumberToObject(st, "unknown", (double)acc->status_n[m->nstatuses]);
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

/* The interactions of an (inner) array as ANOVA rows over their columns
 * (Taguchi's tables, study.h): fac[q] with levels in lv[2 q N ..], names
 * "A x B" in iname[q]. */
static void s_inter_factors(const study_design *d, const study_analysis *an, int *lv,
                            anova_factor *fac, char (*iname)[2 * STUDY_NAME_MAX + 4])
{
    size_t N = (size_t)d->runs;
    for (size_t q = 0; an && q < an->ninter; q++) {
        int *l1 = lv + 2 * q * N, *l2 = l1 + N;
        snprintf(iname[q], sizeof iname[q], "%s x %s", d->factors[an->inter_factor[q][0]].name,
                 d->factors[an->inter_factor[q][1]].name);
        for (size_t r = 0; r < N; r++) {
            l1[r] = d->cells[r * (size_t)d->ncols + (size_t)an->inter_col[q][0]] + 1;
            if (an->inter_ncols[q] > 1)
                l2[r] = d->cells[r * (size_t)d->ncols + (size_t)an->inter_col[q][1]] + 1;
        }
        fac[q].name = iname[q];
        fac[q].level = l1;
        fac[q].level2 = an->inter_ncols[q] > 1 ? l2 : NULL;
        fac[q].interaction = 1;
    }
}

/* Each factor row of ANOVA object aj gets its level values, level 1
 * first ("level_values"), so plots and tables can show them beside the codes. */
static void s_factor_levels(cJSON *aj, const study_design *d)
{
    cJSON *f;
    cJSON_ArrayForEach(f, cJSON_GetObjectItemCaseSensitive(aj, "factors")) {
        const cJSON *nm = cJSON_GetObjectItemCaseSensitive(f, "name");
        for (size_t k = 0; cJSON_IsString(nm) && k < d->nfactors; k++)
            if (strcmp(nm->valuestring, d->factors[k].name) == 0 &&
                !cJSON_GetObjectItemCaseSensitive(f, "interaction")) {
                cJSON *lv = cJSON_AddArrayToObject(f, "level_values");
                for (int l = 0; lv && l < d->factors[k].nlevels; l++)
                    cJSON_AddItemToArray(lv, cJSON_CreateNumber(d->factors[k].levels[l]));
                break;
            }
    }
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
    s_inter_factors(d, an, lv + nf * N, fac + nf, iname);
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
        {
            cJSON *aj = anova_json(ar, name);
            s_factor_levels(aj, d);
            cJSON_AddItemToArray(sec, aj);
        }
        anova_destroy(&ar);
    }
out:
    free(lv);
    free(y);
    free(fac);
    free(pool);
    free(iname);
}

/* A robust study's probability-weighted mean of response idx at each
 * inner row: the outer rows weighed by the noise levels' weights. */
static void s_robust_weighted(const study_t *s, const double *out, int idx, const char *name,
                              cJSON *sec, cJSON *rep)
{
    size_t ni = (size_t)study_n_inner(s), no = (size_t)study_n_outer(s);
    size_t nout = study_model(s)->noutputs;
    double *y = calloc(no + 1, sizeof *y);
    cJSON *w = cJSON_CreateObject(), *rows = w ? cJSON_AddArrayToObject(w, "rows") : NULL;
    char err[TS_ERRLEN];
    if (!y || !rows) {
        report_int_note(rep, "out of memory: no weighted mean of %s", name);
        goto out;
    }
    cJSON_AddStringToObject(w, "kind", "weighted_mean");
    cJSON_AddStringToObject(w, "response", name);
    cJSON_AddNumberToObject(w, "runs", (double)no);
    for (size_t r = 0; r < ni; r++) {
        double wm, plain = 0;
        cJSON *o;
        for (size_t j = 0; j < no; j++) {
            y[j] = out[(r * no + j) * nout + (size_t)idx];
            plain += y[j] / (double)no;
        }
        if (study_weighted_mean(s, y, &wm, err, sizeof err) != TS_OK) {
            report_int_note(rep, "weighted mean of %s at inner row %zu is unavailable: %s", name,
                            r + 1, err);
            goto out;
        }
        o = cJSON_CreateObject();
        cJSON_AddNumberToObject(o, "row", (double)(r + 1));
        cJSON_AddNumberToObject(o, "mean", wm);
        cJSON_AddNumberToObject(o, "unweighted_mean", plain);
        cJSON_AddItemToArray(rows, o);
    }
    cJSON_AddItemToArray(sec, w);
    w = NULL;
out:
    cJSON_Delete(w);
    free(y);
}

static void s_section_robust(const study_t *s, const double *out, cJSON *sec, cJSON *rep)
{
    const study_design *inner = study_get_inner(s);
    const study_analysis *an = study_get_analysis(s);
    const model_t *m = study_model(s);
    size_t ni = (size_t)study_n_inner(s), no = (size_t)study_n_outer(s), nf = inner->nfactors;
    size_t nout = m->noutputs, nx = an ? an->ninter : 0;
    int *lv = calloc((nf + 2 * nx) * ni + 1, sizeof *lv), *tmp = calloc(nf + 1, sizeof *tmp);
    double *vals = calloc(ni * no + 1, sizeof *vals);
    const double **rows = calloc(ni + 1, sizeof *rows);
    size_t *ny = calloc(ni + 1, sizeof *ny);
    anova_factor *fac = calloc(nf + nx + 1, sizeof *fac);
    unsigned char *pool = calloc(nf + nx + 1, 1);
    char (*iname)[2 * STUDY_NAME_MAX + 4] = calloc(nx + 1, sizeof *iname);

    if (!lv || !tmp || !vals || !rows || !ny || !fac || !pool || !iname) {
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
    s_inter_factors(inner, an, lv + nf * ni, fac + nf, iname);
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
        if (an && an->weighted_mean)
            s_robust_weighted(s, out, idx, name, sec, rep);
        memset(&in, 0, sizeof in);
        in.nrows = ni;
        in.nfactors = nf;
        in.factors = fac;
        in.y = rows;
        in.ny = ny;
        in.nsn = nsn;
        in.sn = sn;
        in.target = target;
        in.ninter = nx;
        in.inter = fac + nf;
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
    free(iname);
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

/* The accumulators of the rows read back in row order (the same blocks
 * the broker fills as rows arrive: the same bits). */
static int s_readback(const study_t *s, report_rows_fn rows, void *ctx, const double *all,
                      const int *allst, report_acc **accp, char *err, size_t errlen)
{
    const model_t *m = study_model(s);
    uint64_t nrows = study_nrows(s);
    report_acc *acc = report_acc_new(s, err, errlen);
    int rc = acc ? TS_OK : TS_ENOMEM;

    *accp = NULL;
    if (rc == TS_OK && all)
        rc = report_acc_add_rows(acc, 0, (size_t)nrows, all, m->noutputs, allst);
    for (uint64_t r = 0; rc == TS_OK && !all && r < nrows; r += BATCH) {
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
    int design = kind == STUDY_OA || kind == STUDY_ROBUST || kind == STUDY_TAYLOR || kind == STUDY_SOBOL;
    report_acc *own = NULL, *acc = acc_in;
    const report_part *tot;
    report_layout lay;
    double *all = NULL, *pct = NULL;
    int *status = NULL, *have = NULL;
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
        if ((rc = s_readback(s, rows, ctx, all, status, &own, err, errlen)))
            goto fail;
        acc = own;
    }
    if (!(tot = report_acc_total(acc, &lay))) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory for the study's accumulators");
        goto fail;
    }

    report_int_counts(rep, m, tot, nrows);
    if (tot->n < nrows)
        report_int_note(rep, "%llu of %llu rows have no result", (unsigned long long)(nrows - tot->n),
               (unsigned long long)nrows);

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
        if ((rc = report_acc_percentiles(acc, rows, ctx, pf, STATS_NPCT, pct, have, err, errlen)))
            goto fail;
    }
    for (size_t i = 0; i < lay.nresp; i++) {
        stats_summary sum;
        stats_acc_summary(&tot->acc[i], &sum);
        cJSON_AddItemToArray(sec, stats_summary_json(study_response(s, i), &sum,
                                                     have[i] && sum.n > 0 ? pct + i * STATS_NPCT : NULL));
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
    rc = TS_OK;
    *out = rep;
    rep = NULL;
fail:
    free(all);
    free(status);
    free(pct);
    free(have);
    report_acc_destroy(&own);
    cJSON_Delete(rep);
    return rc;
}
