/* drv_campaign.c - the `campaign` driver: a parent with no rows of its own
 * whose children are the spec's groups of repeats (core/study.h
 * study_child_spec); when all have ended, the tables list each child's
 * statistics and, if the spec asks for it, a Welch t-test of one statistic
 * of one response between two groups (Sec. 4.2, Table 4.6; Welch 1947,
 * Welch-Satterthwaite degrees of freedom, two-sided p from GSL's t CDF).
 * Stateless: everything follows from the children, so it resumes after a
 * restart by looking at them again. */
#include "server/driver.h"

#include "core/err.h"
#include "core/study.h"
#include "server/drv_util.h"

#include <gsl/gsl_cdf.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int s_start(broker_t *b, bstudy *p, char *err, size_t errlen);

static int s_spawn_all(broker_t *b, bstudy *p, char *err, size_t errlen)
{
    const study_t *s = plan_study(p->plan);
    size_t n = study_nchildren(s);
    for (size_t i = 0; i < n; i++) {
        char *spec = NULL;
        int rc = study_child_spec(s, i, &spec, err, errlen);
        bstudy *c = NULL;
        if (rc == 0)
            rc = driver_spawn(b, p, (int64_t)i, study_child_group(s, i), spec, &c, err, errlen);
        free(spec);
        if (rc)
            return rc;
        if (!bstudy_active(p))
            return TS_OK;
    }
    return TS_OK;
}

/* Welch's test of x[0..na) against y[0..nb). */
static cJSON *s_welch(const study_compare *cmp, const double *x, size_t na, const double *y,
                      size_t nb)
{
    cJSON *o = cJSON_CreateObject();
    if (!o)
        return NULL;
    cJSON_AddStringToObject(o, "kind", "welch");
    cJSON_AddStringToObject(o, "response", cmp->response);
    cJSON_AddStringToObject(o, "statistic", cmp->statistic);
    double m[2] = {0, 0}, v[2] = {0, 0};
    size_t n[2] = {na, nb};
    const double *d[2] = {x, y};
    const char *g[2] = {cmp->group_a, cmp->group_b};
    for (int k = 0; k < 2; k++) {
        for (size_t i = 0; i < n[k]; i++)
            m[k] += d[k][i] / (double)n[k];
        for (size_t i = 0; i < n[k]; i++)
            v[k] += (d[k][i] - m[k]) * (d[k][i] - m[k]);
        v[k] = n[k] > 1 ? v[k] / (double)(n[k] - 1) : NAN;
        cJSON *gj = cJSON_AddObjectToObject(o, k ? "group_b" : "group_a");
        if (!gj)
            continue;
        cJSON_AddStringToObject(gj, "name", g[k]);
        cJSON_AddNumberToObject(gj, "n", (double)n[k]);
        drv_add_num(gj, "mean", n[k] ? m[k] : NAN);
        drv_add_num(gj, "sd", sqrt(v[k]));
        drv_add_num(gj, "se", sqrt(v[k] / (double)n[k]));
    }
    double se2 = v[0] / (double)na + v[1] / (double)nb;
    double t = (m[0] - m[1]) / sqrt(se2);
    double df = se2 * se2 / (v[0] * v[0] / ((double)na * na * (na - 1.0)) +
                             v[1] * v[1] / ((double)nb * nb * (nb - 1.0)));
    double p = isfinite(t) && df > 0 ? 2 * gsl_cdf_tdist_Q(fabs(t), df) : NAN;
    drv_add_num(o, "t", t);
    drv_add_num(o, "df", df);
    drv_add_num(o, "p", p);
    return o;
}

static int s_on_child_done(broker_t *b, bstudy *p, bstudy *child, char *err, size_t errlen)
{
    (void)child;
    const study_t *s = plan_study(p->plan);
    size_t want = study_nchildren(s);
    bstudy **kids = calloc(want ? want : 1, sizeof *kids);
    if (!kids)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    size_t n = driver_children(b, p, kids, want);
    int rc = TS_OK;
    if (n < want) {
        free(kids);
        return s_start(b, p, err, errlen); /* a restart between spawns */
    }
    for (size_t i = 0; i < n; i++)
        if (bstudy_active(kids[i])) {
            free(kids);
            return TS_OK;
        }
    for (size_t i = 0; i < n; i++)
        if (kids[i]->rec.state != PROTO_DONE) {
            rc = ts_err(err, errlen, TS_EINVAL, "child study %llu (%s) ended %s: %s",
                        (unsigned long long)kids[i]->rec.id, kids[i]->rec.name,
                        proto_state_name((proto_state)kids[i]->rec.state),
                        kids[i]->rec.message);
            free(kids);
            return rc;
        }
    cJSON *t = drv_report(p->rec.name, "campaign: each child's statistics");
    cJSON *items = t ? cJSON_GetObjectItem(t, "items") : NULL;
    const study_compare *cmp = study_get_compare(s);
    double *xa = calloc(n + 1, sizeof *xa), *xb = calloc(n + 1, sizeof *xb);
    size_t na = 0, nb = 0;
    for (size_t i = 0; items && i < n; i++) {
        cJSON *ct = bstudy_tables(b, kids[i]);
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "kind", "child");
        char id[21];
        proto_id_format(kids[i]->rec.id, id);
        cJSON_AddStringToObject(e, "study", id);
        cJSON_AddStringToObject(e, "name", kids[i]->rec.name);
        cJSON_AddStringToObject(e, "group", kids[i]->rec.group);
        if (cmp && xa && xb) {
            const char *what = strcmp(cmp->statistic, "mean") == 0 ? "mean" : "sd";
            double v = drv_stat(ct, cmp->response, what);
            if (strcmp(kids[i]->rec.group, cmp->group_a) == 0 && isfinite(v))
                xa[na++] = v;
            else if (strcmp(kids[i]->rec.group, cmp->group_b) == 0 && isfinite(v))
                xb[nb++] = v;
        }
        if (ct)
            cJSON_AddItemToObject(e, "tables", ct);
        cJSON_AddItemToArray(items, e);
    }
    if (cmp && items && xa && xb)
        cJSON_AddItemToArray(items, s_welch(cmp, xa, na, xb, nb));
    free(xa);
    free(xb);
    free(kids);
    bstudy_finish(b, p, t);
    return TS_OK;
}

static int s_start(broker_t *b, bstudy *p, char *err, size_t errlen)
{
    int rc = s_spawn_all(b, p, err, errlen);
    if (rc || !bstudy_active(p))
        return rc;
    return s_on_child_done(b, p, NULL, err, errlen);
}

const driver_ops drv_campaign_ops = {"campaign", s_start, s_on_child_done};
