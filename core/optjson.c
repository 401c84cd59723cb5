/* optjson.c - see optjson.h. */
#include "core/optjson.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static void s_num(cJSON *o, const char *key, double x)
{
    if (isfinite(x)) cJSON_AddNumberToObject(o, key, x);
    else cJSON_AddNullToObject(o, key);
}

static cJSON *s_nums(const double *v, size_t n)
{
    cJSON *a = cJSON_CreateArray();
    for (size_t i = 0; a && i < n; i++)
        cJSON_AddItemToArray(a, isfinite(v[i]) ? cJSON_CreateNumber(v[i]) : cJSON_CreateNull());
    return a;
}

static cJSON *s_report(const char *title, const char *source, cJSON **items)
{
    cJSON *t = cJSON_CreateObject();
    if (!t) return NULL;
    cJSON_AddStringToObject(t, "kind", "report");
    cJSON_AddStringToObject(t, "title", title ? title : "");
    cJSON_AddStringToObject(t, "source", source);
    *items = cJSON_AddArrayToObject(t, "items");
    if (!*items) {
        cJSON_Delete(t);
        return NULL;
    }
    return t;
}

/* "warning": the goals whose deviations were below the optimizer's
 * resolution (cdsp_result.unresolved), each with the scale to give. */
static void s_warning(cJSON *c, const cdsp_problem *pr, const cdsp_result *res)
{
    char w[1024] = "";
    size_t len = 0;
    for (size_t g = 0; g < pr->ngoals && len < sizeof w; g++) {
        if (!res->unresolved[g]) continue;
        double r = fabs(res->r[pr->goals[g].resp]);
        int k = snprintf(w + len, sizeof w - len,
                         "%sgoal %s: its deviation (%.3g, scaled) is below the optimizer's resolution "
                         "(ftol), so no step could be seen to improve it and it was not optimized; "
                         "give the goal a scale of about the response's size (%.3g)",
                         len ? ". " : "", pr->goals[g].name ? pr->goals[g].name : "?",
                         res->dm[g] + res->dp[g], r > 0 ? r : 1.0);
        if (k < 0) break;
        len += (size_t)k;
    }
    if (w[0]) cJSON_AddStringToObject(c, "warning", w);
}

/* A cJSON_Add* that runs out of memory leaves its field out; the item's
 * last field, "complete": true, tells a reader the tree was built to the
 * end (it is not proof that no earlier field was dropped). */
cJSON *optjson_cdsp(const optspec_t *s, const cdsp_result *res, const char *title)
{
    const cdsp_problem *pr = optspec_cdsp(s);
    cJSON *items, *t = pr ? s_report(title, "compromise DSP (Fig. 5.2), sequential lexicographic LGP", &items)
                          : NULL;
    cJSON *c = t ? cJSON_CreateObject() : NULL;
    if (!c || !cJSON_AddItemToArray(items, c)) {
        cJSON_Delete(c);
        cJSON_Delete(t);
        return NULL;
    }
    cJSON_AddStringToObject(c, "kind", "cdsp");
    cJSON_AddStringToObject(c, "stopped", cdsp_reason_name(res->reason));
    cJSON_AddNumberToObject(c, "iterations", res->iterations);
    cJSON_AddNumberToObject(c, "evaluations", (double)res->evaluations);
    cJSON *vars = cJSON_AddArrayToObject(c, "variables");
    for (size_t j = 0; vars && j < pr->nvars; j++) {
        cJSON *v = cJSON_CreateObject();
        if (!v || !cJSON_AddItemToArray(vars, v)) { cJSON_Delete(v); break; }
        cJSON_AddStringToObject(v, "name", pr->vars[j].name);
        s_num(v, "value", res->x[j]);
        s_num(v, "lo", pr->vars[j].lo);
        s_num(v, "hi", pr->vars[j].hi);
        s_num(v, "start", pr->vars[j].start);
    }
    cJSON *rs = cJSON_AddArrayToObject(c, "responses");
    for (size_t k = 0; rs && k < pr->nresp; k++) {
        cJSON *v = cJSON_CreateObject();
        if (!v || !cJSON_AddItemToArray(rs, v)) { cJSON_Delete(v); break; }
        cJSON_AddStringToObject(v, "name", optspec_response_name(s, k));
        s_num(v, "value", res->r[k]);
    }
    cJSON *gs = cJSON_AddArrayToObject(c, "goals");
    for (size_t g = 0; gs && g < pr->ngoals; g++) {
        const cdsp_goal *q = &pr->goals[g];
        double sc = q->scale > 0 ? q->scale : q->target != 0 ? fabs(q->target) : 1.0;
        cJSON *v = cJSON_CreateObject();
        if (!v || !cJSON_AddItemToArray(gs, v)) { cJSON_Delete(v); break; }
        cJSON_AddStringToObject(v, "name", q->name);
        s_num(v, "target", q->target);
        s_num(v, "scale", sc);
        s_num(v, "achievement", res->r[q->resp] / sc);
        s_num(v, "d_minus", res->dm[g]);
        s_num(v, "d_plus", res->dp[g]);
        if (res->unresolved[g]) cJSON_AddTrueToObject(v, "unresolved");
    }
    s_warning(c, pr, res);
    cJSON *cs = cJSON_AddArrayToObject(c, "constraints");
    for (size_t k = 0; cs && k < pr->ncons; k++) {
        cJSON *v = cJSON_CreateObject();
        if (!v || !cJSON_AddItemToArray(cs, v)) { cJSON_Delete(v); break; }
        cJSON_AddStringToObject(v, "name", pr->cons[k].name);
        s_num(v, "value", res->con[k]);
        s_num(v, "min", pr->cons[k].lo);
        s_num(v, "max", pr->cons[k].hi);
        cJSON_AddBoolToObject(v, "enforced", pr->cons[k].enforce);
        cJSON_AddBoolToObject(v, "violated", res->violated[k]);
    }
    cJSON *lv = cJSON_AddArrayToObject(c, "levels");
    for (size_t l = 0; lv && l < pr->nlevels; l++) {
        cJSON *a = cJSON_CreateArray();
        if (!a || !cJSON_AddItemToArray(lv, a)) { cJSON_Delete(a); break; }
        for (size_t t2 = 0; t2 < pr->levels[l].nterms; t2++)
            cJSON_AddItemToArray(a, cJSON_CreateString(pr->goals[pr->levels[l].terms[t2].goal].name));
    }
    cJSON_AddItemToObject(c, "z", s_nums(res->z, pr->nlevels));
    cJSON *hist = cJSON_AddArrayToObject(c, "history");
    for (size_t i = 0; hist && i < res->ntrials; i++) {
        const cdsp_trial *tr = &res->trials[i];
        cJSON *v = cJSON_CreateObject();
        if (!v || !cJSON_AddItemToArray(hist, v)) { cJSON_Delete(v); break; }
        cJSON_AddNumberToObject(v, "iter", tr->iter);
        cJSON_AddBoolToObject(v, "accepted", tr->accepted);
        cJSON_AddItemToObject(v, "x", s_nums(tr->x, pr->nvars));
        cJSON_AddItemToObject(v, "z", s_nums(tr->z, pr->nlevels));
        s_num(v, "violation", tr->violation);
        s_num(v, "delta", tr->delta);
    }
    if (!cJSON_AddTrueToObject(c, "complete")) {
        cJSON_Delete(t);
        return NULL;
    }
    return t;
}

cJSON *optjson_explore(const optspec_t *s, size_t n, const double *x, const double *r, const char *title)
{
    const explore_plan *pl = optspec_explore(s);
    size_t nv = pl ? pl->nfactors : 0, nr = optspec_outer(s)->nresp;
    cJSON *items, *t = pl ? s_report(title, "design-space exploration (XPLORE, Figs. 5.3-5.4)", &items) : NULL;
    cJSON *e = t ? cJSON_CreateObject() : NULL;
    if (!e || !cJSON_AddItemToArray(items, e)) {
        cJSON_Delete(e);
        cJSON_Delete(t);
        return NULL;
    }
    cJSON_AddStringToObject(e, "kind", "explore");
    cJSON_AddStringToObject(e, "method", pl->method == EXPLORE_GRID ? "grid" : "lhs");
    cJSON *fs = cJSON_AddArrayToObject(e, "factors");
    for (size_t j = 0; fs && j < nv; j++) {
        cJSON *f = cJSON_CreateObject();
        if (!f || !cJSON_AddItemToArray(fs, f)) { cJSON_Delete(f); break; }
        cJSON_AddStringToObject(f, "name", pl->factors[j].name);
        s_num(f, "lo", pl->factors[j].lo);
        s_num(f, "hi", pl->factors[j].hi);
        cJSON_AddNumberToObject(f, "count", pl->method == EXPLORE_GRID ? pl->factors[j].count : 0);
    }
    cJSON *rn = cJSON_AddArrayToObject(e, "responses");
    for (size_t k = 0; rn && k < nr; k++) cJSON_AddItemToArray(rn, cJSON_CreateString(optspec_response_name(s, k)));
    cJSON *pts = cJSON_AddArrayToObject(e, "points");
    for (size_t i = 0; pts && i < n; i++) {
        cJSON *q = cJSON_CreateObject();
        if (!q || !cJSON_AddItemToArray(pts, q)) { cJSON_Delete(q); break; }
        cJSON_AddItemToObject(q, "x", s_nums(x + i * nv, nv));
        cJSON_AddItemToObject(q, "r", s_nums(r + i * nr, nr));
        /* why a response is null: an infinite one is an SN ratio whose
         * outputs were all on the target, a NaN one has failed rows */
        cJSON *why = NULL;
        for (size_t k = 0; k < nr; k++)
            if (!isfinite(r[i * nr + k])) {
                why = cJSON_AddArrayToObject(q, "why");
                break;
            }
        for (size_t k = 0; why && k < nr; k++) {
            double v = r[i * nr + k];
            cJSON_AddItemToArray(why, isfinite(v) ? cJSON_CreateNull()
                                 : isinf(v) ? cJSON_CreateString("the SN ratio is unbounded: every "
                                                                 "value is on the target")
                                            : cJSON_CreateString("rows of the point's L27 child "
                                                                 "study failed"));
        }
    }
    if (!cJSON_AddTrueToObject(e, "complete")) {
        cJSON_Delete(t);
        return NULL;
    }
    return t;
}

const cJSON *optjson_item(const cJSON *tables, const char *kind)
{
    if (!tables) return NULL;
    const cJSON *k = cJSON_GetObjectItemCaseSensitive(tables, "kind");
    if (cJSON_IsString(k) && strcmp(k->valuestring, kind) == 0) return tables;
    const cJSON *items = cJSON_GetObjectItemCaseSensitive(tables, "items"), *it;
    cJSON_ArrayForEach(it, items) {
        k = cJSON_GetObjectItemCaseSensitive(it, "kind");
        if (cJSON_IsString(k) && strcmp(k->valuestring, kind) == 0) return it;
    }
    return NULL;
}
