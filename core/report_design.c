/* report_design.c - see report_design.h. */
#include "core/report_design.h"
#include "core/report_int.h"

#include "base/err.h"
#include "num/anova.h"
#include "num/robust.h"
#include "num/sensitivity.h"
#include "num/sn.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SOBOL_NBOOT 200

typedef struct {            /* robust: a response's reductions per inner row */
    int wanted;             /* the response has robust tables */
    size_t nsn;
    sn_spec sn[8];
    double target;          /* the mean's target, NaN: none */
    size_t *n;              /* finite values of the row */
    double *mean, *sd, *snv;/* snv: ni x nsn */
    double *wm, *plain;     /* weighted and plain means (analysis.weighted_mean) */
    uint64_t dropped;       /* outer flights without a value */
    uint64_t werr_row;      /* first inner row whose weighted mean failed (ni: none) */
    char werr[TS_ERRLEN];
} rd_resp;

typedef struct rd_group {   /* robust: an inner row whose outer rows are arriving */
    uint64_t inner;
    uint64_t filled;
    uint8_t *have;          /* no */
    double *y;              /* nresp x no: response i's value of outer row j at y[i * no + j] */
    struct rd_group *next;
} rd_group;

struct report_design {
    const study_t *s;
    const model_t *m;
    study_kind kind;
    size_t nresp, nout;
    int *ridx;              /* output index of each response (-1: none) */
    uint64_t nrows, rows_in, missing;
    /* oa, taylor, sobol */
    uint8_t *have;          /* nrows */
    double *val;            /* nrows x nresp */
    int *status;            /* nrows */
    /* robust */
    uint64_t ni, no;
    uint8_t *done;          /* ni: reduced */
    rd_group *open;
    rd_resp *resp;          /* nresp */
    double *scratch;        /* no */
};

static int s_sn_from_study(const study_sn *in, sn_spec *out);

int report_design_kind(const study_t *s)
{
    study_kind k = study_get_kind(s);
    return k == STUDY_OA || k == STUDY_ROBUST || k == STUDY_TAYLOR || k == STUDY_SOBOL;
}

/* Robust: whether response name has tables, its SN ratios and the mean's
 * target (the adjustment target, else the first SN target). */
static int s_robust_plan(const study_t *s, const char *name, sn_spec *sn, size_t *nsn,
                         double *target)
{
    const study_analysis *an = study_get_analysis(s);
    int wanted = 0, any = 0;
    *nsn = 0;
    *target = NAN;
    for (size_t k = 0; an && k < an->nsn; k++) {
        any = 1;
        if (!an->sn[k].response[0] || strcmp(an->sn[k].response, name) == 0) {
            wanted = 1;
            if (s_sn_from_study(&an->sn[k], &sn[*nsn]))
                (*nsn)++;
            if (!isfinite(*target) && an->sn[k].type == STUDY_SN_NOMINAL)
                *target = an->sn[k].target;
        }
    }
    if (an && an->anova && an->anova_response[0]) {
        any = 1;
        if (strcmp(an->anova_response, name) == 0)
            wanted = 1;
    }
    if (any && !wanted)
        return 0;
    if (an && an->adjust_response[0] && strcmp(an->adjust_response, name) == 0 &&
        isfinite(an->adjust_target))
        *target = an->adjust_target;
    return 1;
}

report_design *report_design_new(const study_t *s, char *err, size_t errlen)
{
    report_design *d = calloc(1, sizeof *d);
    if (!d)
        goto nomem;
    d->s = s;
    d->m = study_model(s);
    d->kind = study_get_kind(s);
    d->nresp = study_nresponses(s);
    d->nout = d->m->noutputs;
    d->nrows = study_nrows(s);
    if (!(d->ridx = calloc(d->nresp + 1, sizeof *d->ridx)))
        goto nomem;
    for (size_t i = 0; i < d->nresp; i++)
        d->ridx[i] = study_response_index(s, i);
    if (d->kind != STUDY_ROBUST) {
        d->have = calloc(d->nrows + 1, 1);
        d->val = malloc((d->nrows * d->nresp + 1) * sizeof *d->val);
        d->status = malloc((d->nrows + 1) * sizeof *d->status);
        if (!d->have || !d->val || !d->status)
            goto nomem;
        return d;
    }
    d->ni = study_n_inner(s);
    d->no = study_n_outer(s);
    d->done = calloc(d->ni + 1, 1);
    d->resp = calloc(d->nresp + 1, sizeof *d->resp);
    d->scratch = malloc((d->no + 1) * sizeof *d->scratch);
    if (!d->done || !d->resp || !d->scratch)
        goto nomem;
    for (size_t i = 0; i < d->nresp; i++) {
        rd_resp *r = &d->resp[i];
        r->wanted = s_robust_plan(s, study_response(s, i), r->sn, &r->nsn, &r->target);
        r->werr_row = d->ni;
        if (!r->wanted)
            continue;
        r->n = calloc(d->ni + 1, sizeof *r->n);
        r->mean = malloc((d->ni + 1) * sizeof *r->mean);
        r->sd = malloc((d->ni + 1) * sizeof *r->sd);
        r->snv = malloc((d->ni * r->nsn + 1) * sizeof *r->snv);
        r->wm = malloc((d->ni + 1) * sizeof *r->wm);
        r->plain = malloc((d->ni + 1) * sizeof *r->plain);
        if (!r->n || !r->mean || !r->sd || !r->snv || !r->wm || !r->plain)
            goto nomem;
    }
    return d;
nomem:
    report_design_destroy(&d);
    ts_err(err, errlen, TS_ENOMEM, "out of memory for the study's design accumulators");
    return NULL;
}

static void s_group_free(rd_group *g)
{
    if (!g)
        return;
    free(g->have);
    free(g->y);
    free(g);
}

void report_design_destroy(report_design **dp)
{
    if (!dp || !*dp)
        return;
    report_design *d = *dp;
    for (size_t i = 0; d->resp && i < d->nresp; i++) {
        rd_resp *r = &d->resp[i];
        free(r->n);
        free(r->mean);
        free(r->sd);
        free(r->snv);
        free(r->wm);
        free(r->plain);
    }
    for (rd_group *g = d->open, *n; g; g = n) {
        n = g->next;
        s_group_free(g);
    }
    free(d->resp);
    free(d->done);
    free(d->scratch);
    free(d->have);
    free(d->val);
    free(d->status);
    free(d->ridx);
    free(d);
    *dp = NULL;
}

int report_design_complete(const report_design *d)
{
    return d && d->rows_in == d->nrows;
}

/* A complete inner row, in outer-row order, into each response's
 * reductions (what s_section_robust reads). */
static void s_reduce(report_design *d, const rd_group *g)
{
    const study_analysis *an = study_get_analysis(d->s);
    uint64_t i = g->inner;
    size_t no = (size_t)d->no;
    for (size_t q = 0; q < d->nresp; q++) {
        rd_resp *r = &d->resp[q];
        const double *y = g->y + q * no;
        size_t k = 0;
        if (!r->wanted)
            continue;
        for (size_t j = 0; j < no; j++) {
            if (isfinite(y[j]))
                d->scratch[k++] = y[j];
            else
                r->dropped++;
        }
        r->n[i] = k;
        r->mean[i] = r->sd[i] = NAN;
        for (size_t c = 0; c < r->nsn; c++)
            r->snv[i * r->nsn + c] = NAN;
        if (k >= 2)
            robust_row(d->scratch, k, r->sn, r->nsn, &r->mean[i], &r->sd[i], r->snv + i * r->nsn);
        if (an && an->weighted_mean) {
            double plain = 0;
            char err[TS_ERRLEN];
            for (size_t j = 0; j < no; j++)
                plain += y[j] / (double)no;
            r->plain[i] = plain;
            if (study_weighted_mean(d->s, y, &r->wm[i], err, sizeof err) != TS_OK &&
                i < r->werr_row) {
                r->werr_row = i;
                snprintf(r->werr, sizeof r->werr, "%s", err);
            }
        }
    }
}

static rd_group *s_group(report_design *d, uint64_t inner)
{
    for (rd_group *g = d->open; g; g = g->next)
        if (g->inner == inner)
            return g;
    rd_group *g = calloc(1, sizeof *g);
    if (!g)
        return NULL;
    g->inner = inner;
    g->have = calloc((size_t)d->no + 1, 1);
    g->y = malloc(((size_t)d->no * d->nresp + 1) * sizeof *g->y);
    if (!g->have || !g->y) {
        s_group_free(g);
        return NULL;
    }
    g->next = d->open;
    d->open = g;
    return g;
}

static void s_group_close(report_design *d, rd_group *g)
{
    s_reduce(d, g);
    d->done[g->inner] = 1;
    for (rd_group **pp = &d->open; *pp; pp = &(*pp)->next)
        if (*pp == g) {
            *pp = g->next;
            break;
        }
    s_group_free(g);
}

static double s_value(const report_design *d, const double *out, int st, size_t i)
{
    return st < 0 || d->ridx[i] < 0 ? NAN : out[d->ridx[i]];
}

int report_design_add(report_design *d, uint64_t first, size_t n, const double *out, size_t nout,
                      const int *status)
{
    for (size_t k = 0; k < n && first + k < d->nrows; k++) {
        uint64_t row = first + k;
        int st = status ? status[k] : 0;
        const double *y = out + k * nout;
        if (d->kind != STUDY_ROBUST) {
            if (d->have[row])
                continue;
            d->have[row] = 1;
            d->status[row] = st;
            for (size_t i = 0; i < d->nresp; i++)
                d->val[row * d->nresp + i] = s_value(d, y, st, i);
        } else {
            uint64_t inner = row / d->no, j = row % d->no;
            if (d->done[inner])
                continue;
            rd_group *g = s_group(d, inner);
            if (!g)
                return TS_ENOMEM;
            if (g->have[j])
                continue;
            g->have[j] = 1;
            for (size_t i = 0; i < d->nresp; i++)
                g->y[i * d->no + j] = s_value(d, y, st, i);
            if (++g->filled == d->no)
                s_group_close(d, g);
        }
        d->rows_in++;
        if (st < 0)
            d->missing++;
    }
    return TS_OK;
}

/* --- the sections ----------------------------------------------------------- */

static const char *s_status_name(const model_t *m, int st)
{
    if (st < 0)
        return "no result";
    if ((size_t)st < m->nstatuses)
        return m->statuses[st];
    return "the row failed";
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

static void s_section_oa(const report_design *D, cJSON *sec, cJSON *rep)
{
    const study_t *s = D->s;
    const study_design *d = study_get_design(s);
    const study_analysis *an = study_get_analysis(s);
    const model_t *m = study_model(s);
    size_t nf = d->nfactors, N = (size_t)d->runs;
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
        int bad = -1;
        anova_result *ar = NULL;
        char err[TS_ERRLEN];
        if (an && an->anova && an->anova_response[0] && strcmp(an->anova_response, name) != 0)
            continue;
        for (size_t r = 0; r < N; r++) {
            y[r] = D->val[r * D->nresp + i];
            if (!isfinite(y[r]) && bad < 0)
                bad = (int)r;
        }
        if (bad >= 0) {
            report_int_note(rep, "ANOVA of %s is unavailable: row %d has no value (%s)", name, bad,
                   s_status_name(m, D->status[bad]));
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

/* A robust study's probability-weighted mean of response q at each inner
 * row: the outer rows weighed by the noise levels' weights. */
static void s_robust_weighted(const report_design *D, const rd_resp *r, const char *name,
                              cJSON *sec, cJSON *rep)
{
    cJSON *w = cJSON_CreateObject(), *rows = w ? cJSON_AddArrayToObject(w, "rows") : NULL;
    if (!rows) {
        report_int_note(rep, "out of memory: no weighted mean of %s", name);
        cJSON_Delete(w);
        return;
    }
    if (r->werr_row < D->ni) {
        report_int_note(rep, "weighted mean of %s at inner row %zu is unavailable: %s", name,
                        (size_t)r->werr_row + 1, r->werr);
        cJSON_Delete(w);
        return;
    }
    cJSON_AddStringToObject(w, "kind", "weighted_mean");
    cJSON_AddStringToObject(w, "response", name);
    cJSON_AddNumberToObject(w, "runs", (double)D->no);
    for (size_t i = 0; i < D->ni; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddNumberToObject(o, "row", (double)(i + 1));
        cJSON_AddNumberToObject(o, "mean", r->wm[i]);
        cJSON_AddNumberToObject(o, "unweighted_mean", r->plain[i]);
        cJSON_AddItemToArray(rows, o);
    }
    cJSON_AddItemToArray(sec, w);
}

static void s_section_robust(const report_design *D, cJSON *sec, cJSON *rep)
{
    const study_t *s = D->s;
    const study_design *inner = study_get_inner(s);
    const study_analysis *an = study_get_analysis(s);
    size_t ni = (size_t)D->ni, nf = inner->nfactors;
    size_t nx = an ? an->ninter : 0;
    int *lv = calloc((nf + 2 * nx) * ni + 1, sizeof *lv), *tmp = calloc(nf + 1, sizeof *tmp);
    anova_factor *fac = calloc(nf + nx + 1, sizeof *fac);
    unsigned char *pool = calloc(nf + nx + 1, 1);
    char (*iname)[2 * STUDY_NAME_MAX + 4] = calloc(nx + 1, sizeof *iname);

    if (!lv || !tmp || !fac || !pool || !iname) {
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
    for (size_t i = 0; i < D->nresp; i++) {
        const char *name = study_response(s, i);
        const rd_resp *r = &D->resp[i];
        robust_input in;
        robust_result *rr = NULL;
        char err[TS_ERRLEN];

        if (!r->wanted)
            continue;
        if (r->dropped)
            report_int_note(rep, "robust tables of %s: %zu outer flights without a value were left out",
                   name, (size_t)r->dropped);
        if (an && an->weighted_mean)
            s_robust_weighted(D, r, name, sec, rep);
        memset(&in, 0, sizeof in);
        in.nrows = ni;
        in.nfactors = nf;
        in.factors = fac;
        in.row_n = r->n;
        in.row_mean = r->mean;
        in.row_sd = r->sd;
        in.row_sn = r->snv;
        in.nsn = r->nsn;
        in.sn = r->sn;
        in.target = r->target;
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
    free(fac);
    free(pool);
    free(iname);
}

static void s_section_taylor(const report_design *D, cJSON *sec, cJSON *rep)
{
    const study_t *s = D->s;
    const study_design *d = study_get_design(s);
    const double *out = D->val;
    size_t k = d->nfactors, nout = D->nresp;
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
        size_t idx = i;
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

static void s_section_sobol(const report_design *D, cJSON *sec, cJSON *rep)
{
    const study_t *s = D->s;
    const study_design *d = study_get_design(s);
    const double *out = D->val;
    size_t k = d->nfactors, nout = D->nresp, N = (size_t)study_sobol_n(s);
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
        size_t idx = i;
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

void report_design_sections(const report_design *d, cJSON *sec, cJSON *rep)
{
    switch (d->kind) {
    case STUDY_OA: s_section_oa(d, sec, rep); break;
    case STUDY_ROBUST: s_section_robust(d, sec, rep); break;
    case STUDY_TAYLOR: s_section_taylor(d, sec, rep); break;
    case STUDY_SOBOL: s_section_sobol(d, sec, rep); break;
    default: break;
    }
    if (d->missing && d->kind != STUDY_OA)
        report_int_note(rep, "%llu design rows have no result; the analyses above treat them as missing",
                        (unsigned long long)d->missing);
}
