/* agg.c - see agg.h. Welford (1962) update: mean += d / n, M2 += d (x - mean). */
#include "server/agg.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

void agg_init(agg_t *a, size_t nout)
{
    memset(a, 0, sizeof *a);
    a->nout = nout < AGG_MAX_OUT ? nout : AGG_MAX_OUT;
    for (size_t j = 0; j < a->nout; j++) {
        a->acc[j].min = INFINITY;
        a->acc[j].max = -INFINITY;
    }
}

void agg_add(agg_t *a, const char *status, const double *out)
{
    if (status) {
        a->nfailed++;
        for (size_t k = 0; k < a->nstatus; k++)
            if (strcmp(a->status[k], status) == 0) {
                a->status_n[k]++;
                return;
            }
        if (a->nstatus < AGG_MAX_STATUS) {
            snprintf(a->status[a->nstatus], sizeof a->status[0], "%s", status);
            a->status_n[a->nstatus++] = 1;
        }
        return;
    }
    for (size_t j = 0; j < a->nout; j++) {
        double x = out[j];
        if (!isfinite(x))
            continue;
        agg_acc *c = &a->acc[j];
        c->n += 1;
        double d = x - c->mean;
        c->mean += d / c->n;
        c->m2 += d * (x - c->mean);
        if (x < c->min)
            c->min = x;
        if (x > c->max)
            c->max = x;
    }
}

static cJSON *s_num(double x, int ok)
{
    return ok && isfinite(x) ? cJSON_CreateNumber(x) : cJSON_CreateNull();
}

cJSON *agg_tables(const agg_t *a, const char *title, const char *const *names,
                  const int *idx, size_t nidx, uint64_t rows_total)
{
    cJSON *r = cJSON_CreateObject();
    cJSON *items = cJSON_CreateArray();
    if (!r || !items || !cJSON_AddStringToObject(r, "kind", "report") ||
        !cJSON_AddStringToObject(r, "title", title ? title : "") ||
        !cJSON_AddStringToObject(r, "source", "broker streaming statistics (Welford)") ||
        !cJSON_AddItemToObject(r, "items", items)) {
        cJSON_Delete(r);
        cJSON_Delete(items);
        return NULL;
    }
    for (size_t i = 0; i < nidx; i++) {
        int j = idx[i];
        if (j < 0 || (size_t)j >= a->nout)
            continue;
        const agg_acc *c = &a->acc[j];
        cJSON *o = cJSON_CreateObject();
        if (!o || !cJSON_AddItemToArray(items, o)) {
            cJSON_Delete(o);
            cJSON_Delete(r);
            return NULL;
        }
        double var = c->n >= 2 ? c->m2 / (c->n - 1) : NAN;
        cJSON_AddStringToObject(o, "kind", "stats");
        cJSON_AddStringToObject(o, "name", names[j]);
        cJSON_AddNumberToObject(o, "n", c->n);
        cJSON_AddItemToObject(o, "mean", s_num(c->mean, c->n >= 1));
        cJSON_AddItemToObject(o, "sd", s_num(sqrt(var), c->n >= 2));
        cJSON_AddItemToObject(o, "var", s_num(var, c->n >= 2));
        cJSON_AddItemToObject(o, "min", s_num(c->min, c->n >= 1));
        cJSON_AddItemToObject(o, "max", s_num(c->max, c->n >= 1));
    }
    cJSON *f = cJSON_CreateObject();
    if (!f || !cJSON_AddItemToArray(items, f)) {
        cJSON_Delete(f);
        cJSON_Delete(r);
        return NULL;
    }
    cJSON_AddStringToObject(f, "kind", "failures");
    cJSON_AddNumberToObject(f, "rows", (double)rows_total);
    cJSON_AddNumberToObject(f, "failed", (double)a->nfailed);
    cJSON *by = cJSON_AddObjectToObject(f, "by_status");
    for (size_t k = 0; by && k < a->nstatus; k++)
        cJSON_AddNumberToObject(by, a->status[k], (double)a->status_n[k]);
    return r;
}
