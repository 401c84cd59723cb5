/* drv_robust.c - the `robust` driver (Sec. 4.4): the study's own rows are
 * every inner-array row flown over the outer array (row = inner * n_outer
 * + outer). When they are all stored this driver
 *   1. computes the per-inner-row table (mean, sigma and the asked SN
 *      ratios of each response, Table 4.12) and the response table of
 *      level means per control factor (Tables 4.13-4.14),
 *   2. spawns the verification runs (analysis.verify, study_verify_spec),
 *   3. once they are done, if analysis.adjust is set, spawns the adjusted
 *      run: the first verification point with the adjustment factor moved
 *      by the observed bias, value + (target - mean of the response),
 *   4. finishes with all of it in the tables.
 * SN ratios: nominal -10 log10 mean (y - y0)^2 (= -10 log10 (M2/n + (ybar
 * - y0)^2)), mean_var 10 log10 ybar^2 / s^2, smaller -10 log10 mean y^2,
 * larger -10 log10 mean 1/y^2 (docs/STUDY.md). Stateless: after a restart
 * it looks at the stored rows and the children again. */
#include "server/driver.h"

#include "core/err.h"
#include "core/study.h"
#include "server/drv_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define R_MAX_RESP 8

typedef struct {
    double n, mean, m2, sumsq, suminv2;
} s_acc;

typedef struct {
    const study_t *s;
    uint64_t n_outer, n_inner;
    size_t nresp;
    int resp[R_MAX_RESP];
    s_acc *acc; /* n_inner x nresp */
} s_ctx;

static int s_row(void *ud, uint64_t row, const char *status, const char *reason,
                 const double *out, size_t nout)
{
    (void)reason;
    s_ctx *c = ud;
    if (status || c->n_outer == 0)
        return 0;
    uint64_t inner = row / c->n_outer;
    if (inner >= c->n_inner)
        return 0;
    for (size_t k = 0; k < c->nresp; k++) {
        if ((size_t)c->resp[k] >= nout)
            continue;
        double y = out[c->resp[k]];
        if (!isfinite(y))
            continue;
        s_acc *a = &c->acc[inner * c->nresp + k];
        a->n += 1;
        double d = y - a->mean;
        a->mean += d / a->n;
        a->m2 += d * (y - a->mean);
        a->sumsq += y * y;
        a->suminv2 += y != 0 ? 1 / (y * y) : INFINITY;
    }
    return 0;
}

static double s_sn(const s_acc *a, const study_sn *sn)
{
    if (a->n < 1)
        return NAN;
    switch (sn->type) {
    case STUDY_SN_NOMINAL:
        return -10 * log10(a->m2 / a->n + (a->mean - sn->target) * (a->mean - sn->target));
    case STUDY_SN_NOMINAL_VAR:
        return a->n >= 2 ? 10 * log10(a->mean * a->mean / (a->m2 / (a->n - 1))) : NAN;
    case STUDY_SN_SMALLER:
        return -10 * log10(a->sumsq / a->n);
    case STUDY_SN_LARGER:
        return -10 * log10(a->suminv2 / a->n);
    }
    return NAN;
}

/* The robust tables from the stored rows. */
static cJSON *s_tables(broker_t *b, bstudy *p, char *err, size_t errlen)
{
    s_ctx c;
    memset(&c, 0, sizeof c);
    c.s = plan_study(p->plan);
    c.n_inner = study_n_inner(c.s);
    c.n_outer = study_n_outer(c.s);
    const model_t *md = study_model(c.s);
    const study_analysis *an = study_get_analysis(c.s);
    c.nresp = plan_responses(p->plan, c.resp, R_MAX_RESP);
    c.acc = calloc(c.n_inner * c.nresp + 1, sizeof *c.acc);
    if (!c.acc) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        return NULL;
    }
    bstudy_commit(b);
    if (store_results_scan(b->store, p->rec.id, 0, 0, s_row, &c, err, errlen) < 0) {
        free(c.acc);
        return NULL;
    }
    const study_design *inner = study_get_inner(c.s);
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "kind", "robust");
    cJSON *fac = cJSON_AddArrayToObject(o, "factors");
    for (size_t f = 0; inner && f < inner->nfactors; f++)
        cJSON_AddItemToArray(fac, cJSON_CreateString(inner->factors[f].name));
    cJSON *rows = cJSON_AddArrayToObject(o, "rows");
    int lev[STUDY_MAX_FACTORS];
    for (uint64_t i = 0; i < c.n_inner; i++) {
        cJSON *r = cJSON_CreateObject();
        cJSON_AddItemToArray(rows, r);
        cJSON_AddNumberToObject(r, "inner", (double)i + 1);
        cJSON *lv = cJSON_AddArrayToObject(r, "levels");
        if (study_row_inner_levels(c.s, i, lev, NULL, 0) == 0)
            for (size_t f = 0; inner && f < inner->nfactors; f++)
                cJSON_AddItemToArray(lv, cJSON_CreateNumber(lev[f] + 1));
        for (size_t k = 0; k < c.nresp; k++) {
            const s_acc *a = &c.acc[i * c.nresp + k];
            cJSON *rj = cJSON_AddObjectToObject(r, md->outputs[c.resp[k]].name);
            cJSON_AddNumberToObject(rj, "n", a->n);
            drv_add_num(rj, "mean", a->n >= 1 ? a->mean : NAN);
            drv_add_num(rj, "sd", a->n >= 2 ? sqrt(a->m2 / (a->n - 1)) : NAN);
            cJSON *sn = cJSON_AddArrayToObject(rj, "sn");
            for (size_t q = 0; an && q < an->nsn; q++)
                if (strcmp(an->sn[q].response, md->outputs[c.resp[k]].name) == 0) {
                    cJSON *e = cJSON_CreateObject();
                    cJSON_AddNumberToObject(e, "type", an->sn[q].type);
                    drv_add_num(e, "target", an->sn[q].target);
                    drv_add_num(e, "sn", s_sn(a, &an->sn[q]));
                    cJSON_AddItemToArray(sn, e);
                }
        }
    }
    /* response table: mean over inner rows at each level of each factor */
    cJSON *resp = cJSON_AddArrayToObject(o, "response_table");
    for (size_t k = 0; inner && k < c.nresp; k++)
        for (size_t f = 0; f < inner->nfactors; f++) {
            int nl = inner->factors[f].nlevels > 0 ? inner->factors[f].nlevels : 3;
            if (nl > STUDY_MAX_LEVELS)
                nl = STUDY_MAX_LEVELS;
            double sum[STUDY_MAX_LEVELS] = {0}, cnt[STUDY_MAX_LEVELS] = {0};
            for (uint64_t i = 0; i < c.n_inner; i++)
                if (study_row_inner_levels(c.s, i, lev, NULL, 0) == 0 && lev[f] >= 0 &&
                    lev[f] < nl && c.acc[i * c.nresp + k].n > 0) {
                    sum[lev[f]] += c.acc[i * c.nresp + k].mean;
                    cnt[lev[f]] += 1;
                }
            cJSON *e = cJSON_CreateObject();
            cJSON_AddItemToArray(resp, e);
            cJSON_AddStringToObject(e, "response", md->outputs[c.resp[k]].name);
            cJSON_AddStringToObject(e, "factor", inner->factors[f].name);
            cJSON *m = cJSON_AddArrayToObject(e, "level_means");
            for (int l = 0; l < nl; l++) {
                double v = cnt[l] > 0 ? sum[l] / cnt[l] : NAN;
                cJSON_AddItemToArray(m, isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull());
            }
        }
    free(c.acc);
    return o;
}

static int s_nverify(const study_t *s)
{
    const study_analysis *an = study_get_analysis(s);
    return an ? (int)an->nverify : 0;
}

static int s_on_child_done(broker_t *b, bstudy *p, bstudy *child, char *err, size_t errlen);

static int s_start(broker_t *b, bstudy *p, char *err, size_t errlen)
{
    const study_t *s = plan_study(p->plan);
    int nv = s_nverify(s);
    for (int i = 0; i < nv; i++) {
        char *spec = NULL;
        bstudy *c = NULL;
        int rc = study_verify_spec(s, (size_t)i, &spec, err, errlen);
        if (rc == 0)
            rc = driver_spawn(b, p, i, "verify", spec, &c, err, errlen);
        free(spec);
        if (rc)
            return rc;
        if (!bstudy_active(p))
            return TS_OK;
    }
    return s_on_child_done(b, p, NULL, err, errlen);
}

/* The adjusted run: verification point 0 with the factor moved by the bias. */
static int s_spawn_adjusted(broker_t *b, bstudy *p, bstudy *v0, char *err, size_t errlen)
{
    const study_t *s = plan_study(p->plan);
    const study_analysis *an = study_get_analysis(s);
    cJSON *vt = bstudy_tables(b, v0);
    double mean = drv_stat(vt, an->adjust_response, "mean");
    cJSON_Delete(vt);
    if (!isfinite(mean))
        return ts_err(err, errlen, TS_EINVAL,
                      "analysis.adjust: the verification run has no mean of %s",
                      an->adjust_response);
    if (!v0->plan) {
        plan_limits pl = {b->conf.max_rows_per_study, b->conf.max_msg_bytes};
        int rc = plan_parse(v0->rec.spec, strlen(v0->rec.spec), &pl, &v0->plan, err, errlen);
        if (rc)
            return rc;
    }
    const study_t *vs = plan_study(v0->plan);
    int k = model_param_index(study_model(vs), an->adjust_factor);
    if (k < 0)
        return ts_err(err, errlen, TS_EINVAL, "analysis.adjust.factor \"%s\" is not an input",
                      an->adjust_factor);
    double value = study_nominal(vs)[k] + (an->adjust_target - mean);
    const char *names[5];
    double values[5];
    size_t nover = 0;
    for (size_t i = 0; i < an->verify_nover[0] && nover < 4; i++)
        if (strcmp(an->verify_over_name[0][i], an->adjust_factor) != 0) {
            names[nover] = an->verify_over_name[0][i];
            values[nover++] = an->verify_over_value[0][i];
        }
    names[nover] = an->adjust_factor;
    values[nover++] = value;
    char *spec = NULL;
    int rc = study_robust_point_spec(s, an->verify_levels[0], nover, names, values, &spec, err,
                                     errlen);
    bstudy *c = NULL;
    if (rc == 0)
        rc = driver_spawn(b, p, s_nverify(s), "adjusted", spec, &c, err, errlen);
    free(spec);
    return rc;
}

static int s_on_child_done(broker_t *b, bstudy *p, bstudy *child, char *err, size_t errlen)
{
    (void)child;
    const study_t *s = plan_study(p->plan);
    const study_analysis *an = study_get_analysis(s);
    int nv = s_nverify(s);
    int adjust = an && an->adjust_factor[0] && nv > 0;
    bstudy *kids[16] = {0};
    size_t n = driver_children(b, p, kids, 16);
    if (n < (size_t)nv)
        return TS_OK; /* s_start is still spawning */
    for (size_t i = 0; i < n && i < 16; i++) {
        if (bstudy_active(kids[i]))
            return TS_OK;
        if (kids[i]->rec.state != PROTO_DONE)
            return ts_err(err, errlen, TS_EINVAL, "%s run (study %llu) ended %s: %s",
                          kids[i]->rec.group, (unsigned long long)kids[i]->rec.id,
                          proto_state_name((proto_state)kids[i]->rec.state),
                          kids[i]->rec.message);
    }
    if (adjust && n == (size_t)nv)
        return s_spawn_adjusted(b, p, kids[0], err, errlen);
    cJSON *t = drv_report(p->rec.name, "robust design: inner x outer, verification, adjustment");
    cJSON *items = t ? cJSON_GetObjectItem(t, "items") : NULL;
    cJSON *rt = s_tables(b, p, err, errlen);
    if (!items || !rt) {
        cJSON_Delete(t);
        cJSON_Delete(rt);
        return err && err[0] ? TS_EIO : TS_ENOMEM;
    }
    cJSON_AddItemToArray(items, rt);
    for (size_t i = 0; i < n && i < 16; i++) {
        cJSON *e = cJSON_CreateObject();
        char id[21];
        proto_id_format(kids[i]->rec.id, id);
        cJSON_AddStringToObject(e, "kind", "child");
        cJSON_AddStringToObject(e, "study", id);
        cJSON_AddStringToObject(e, "name", kids[i]->rec.name);
        cJSON_AddStringToObject(e, "group", kids[i]->rec.group);
        cJSON *ct = bstudy_tables(b, kids[i]);
        if (ct)
            cJSON_AddItemToObject(e, "tables", ct);
        cJSON_AddItemToArray(items, e);
    }
    bstudy_finish(b, p, t);
    return TS_OK;
}

const driver_ops drv_robust_ops = {"robust", s_start, s_on_child_done};
