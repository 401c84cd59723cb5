/* plan.c - see plan.h. */
#include "server/plan.h"

#include "core/err.h"

#include <stdlib.h>
#include <string.h>

#if __has_include("core/study.h")
#include "core/study.h"

struct plan {
    study_t *s;
};

const char *plan_backend(void)
{
    return "core/study.h";
}

int plan_parse(const char *spec, size_t len, const plan_limits *lim, plan_t **out,
               char *err, size_t errlen)
{
    *out = NULL;
    study_limits sl;
    study_limits_default(&sl);
    if (lim) {
        sl.max_rows = lim->max_rows;
        sl.max_spec_bytes = lim->max_spec_bytes;
    }
    plan_t *p = calloc(1, sizeof *p);
    if (!p)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    int rc = study_parse(spec, len, &sl, &p->s, err, errlen);
    if (rc) {
        free(p);
        return rc;
    }
    *out = p;
    return TS_OK;
}

void plan_destroy(plan_t **pp)
{
    if (!pp || !*pp)
        return;
    study_destroy(&(*pp)->s);
    free(*pp);
    *pp = NULL;
}

const char *plan_name(const plan_t *p) { return study_name(p->s); }
const char *plan_kind(const plan_t *p) { return study_kind_name(study_get_kind(p->s)); }
const model_t *plan_model(const plan_t *p) { return study_model(p->s); }
uint64_t plan_nrows(const plan_t *p) { return study_nrows(p->s); }
const void *plan_study(const plan_t *p) { return p->s; }

int plan_rows(const plan_t *p, uint64_t first, size_t n, double *in, char *err,
              size_t errlen)
{
    return study_rows(p->s, first, n, in, err, errlen);
}

size_t plan_responses(const plan_t *p, int *idx, size_t cap)
{
    size_t n = study_nresponses(p->s), k = 0;
    for (size_t i = 0; i < n && k < cap; i++) {
        int j = study_response_index(p->s, i);
        if (j >= 0)
            idx[k++] = j;
    }
    if (k == 0) {
        const model_t *m = study_model(p->s);
        for (size_t j = 0; j < m->noutputs && k < cap; j++)
            idx[k++] = (int)j;
    }
    return k;
}

#else /* interim backend until core/study.h lands */

#include <cjson/cJSON.h>
#include <gsl/gsl_cdf.h>
#include <math.h>
#include <stdio.h>

/* The interim subset: {"name", "kind": "single"|"mc", "model",
 * "nominal": {input: value}, "factors": [{"name", "mean"?, "sigma"} or
 * {"name", "mean"?, "tolerance"}], "samples", "seed", "responses": [..]}.
 * Row i of an mc study draws factor j from a counter-based generator
 * (SplitMix64 of seed, i, j), so a row is a pure function of the spec and
 * its number. */

#define PLAN_MAX_FACTORS 64

struct plan {
    char name[128];
    char kind[16];
    const model_t *model;
    double *nominal;
    size_t nf;
    int param[PLAN_MAX_FACTORS];
    int uniform[PLAN_MAX_FACTORS];
    double mean[PLAN_MAX_FACTORS], spread[PLAN_MAX_FACTORS];
    uint64_t samples, seed;
    size_t nresp;
    int resp[64];
};

const char *plan_backend(void)
{
    return "interim";
}

static uint64_t s_mix(uint64_t z)
{
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* A uniform in (0, 1) for (seed, row, factor). */
static double s_u01(uint64_t seed, uint64_t row, size_t j)
{
    uint64_t h = s_mix(s_mix(seed ^ s_mix(row)) + j);
    return ((double)(h >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

static int s_num(const cJSON *o, const char *k, double *v)
{
    const cJSON *j = cJSON_GetObjectItemCaseSensitive(o, k);
    if (!j)
        return 0;
    if (!cJSON_IsNumber(j) || !isfinite(j->valuedouble))
        return -1;
    *v = j->valuedouble;
    return 1;
}

int plan_parse(const char *spec, size_t len, const plan_limits *lim, plan_t **out,
               char *err, size_t errlen)
{
    *out = NULL;
    if (lim && len > lim->max_spec_bytes)
        return ts_err(err, errlen, TS_ELIMIT, "spec of %zu bytes exceeds the limit of %zu",
                      len, lim->max_spec_bytes);
    cJSON *j = cJSON_ParseWithLength(spec, len);
    if (!j || !cJSON_IsObject(j)) {
        cJSON_Delete(j);
        return ts_err(err, errlen, TS_EINVAL, "spec: not a JSON object");
    }
    plan_t *p = calloc(1, sizeof *p);
    int rc = TS_OK;
    if (!p) {
        cJSON_Delete(j);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, "name");
    snprintf(p->name, sizeof p->name, "%s", cJSON_IsString(v) ? v->valuestring : "unnamed");
    v = cJSON_GetObjectItemCaseSensitive(j, "kind");
    if (!cJSON_IsString(v) ||
        (strcmp(v->valuestring, "single") != 0 && strcmp(v->valuestring, "mc") != 0)) {
        rc = ts_err(err, errlen, TS_EINVAL,
                    "spec.kind: this broker's interim spec reader knows \"single\" and \"mc\"");
        goto done;
    }
    snprintf(p->kind, sizeof p->kind, "%s", v->valuestring);
    v = cJSON_GetObjectItemCaseSensitive(j, "model");
    p->model = cJSON_IsString(v) ? model_find(v->valuestring) : model_default();
    if (!p->model) {
        rc = ts_err(err, errlen, TS_EINVAL, "spec.model: unknown model (use lifesat or sumsq6)");
        goto done;
    }
    p->nominal = malloc(p->model->nparams * sizeof *p->nominal);
    if (!p->nominal) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto done;
    }
    model_defaults(p->model, p->nominal);
    const cJSON *nom = cJSON_GetObjectItemCaseSensitive(j, "nominal");
    if (nom && !cJSON_IsObject(nom)) {
        rc = ts_err(err, errlen, TS_EINVAL, "spec.nominal must be an object");
        goto done;
    }
    for (const cJSON *e = nom ? nom->child : NULL; e; e = e->next) {
        int k = model_param_index(p->model, e->string);
        if (k < 0 || !cJSON_IsNumber(e) || !isfinite(e->valuedouble)) {
            rc = ts_err(err, errlen, TS_EINVAL, "spec.nominal.%s: not a finite number of a "
                        "%s input", e->string, p->model->name);
            goto done;
        }
        p->nominal[k] = e->valuedouble;
    }
    const cJSON *fs = cJSON_GetObjectItemCaseSensitive(j, "factors");
    if (fs && (!cJSON_IsArray(fs) || cJSON_GetArraySize(fs) > PLAN_MAX_FACTORS)) {
        rc = ts_err(err, errlen, TS_EINVAL, "spec.factors must be an array of at most %d",
                    PLAN_MAX_FACTORS);
        goto done;
    }
    for (const cJSON *f = fs ? fs->child : NULL; f; f = f->next, p->nf++) {
        const cJSON *n = cJSON_GetObjectItemCaseSensitive(f, "name");
        int k = cJSON_IsString(n) ? model_param_index(p->model, n->valuestring) : -1;
        if (k < 0) {
            rc = ts_err(err, errlen, TS_EINVAL, "spec.factors[%zu].name: not an input of %s",
                        p->nf, p->model->name);
            goto done;
        }
        p->param[p->nf] = k;
        p->mean[p->nf] = p->nominal[k];
        double sd = 0, tol = 0;
        int hs = s_num(f, "sigma", &sd), ht = s_num(f, "tolerance", &tol);
        if (s_num(f, "mean", &p->mean[p->nf]) < 0 || hs < 0 || ht < 0 || hs + ht != 1 ||
            sd < 0 || tol < 0) {
            rc = ts_err(err, errlen, TS_EINVAL,
                        "spec.factors[%zu]: give a finite mean (optional) and exactly one "
                        "of sigma >= 0 or tolerance >= 0", p->nf);
            goto done;
        }
        p->uniform[p->nf] = ht;
        p->spread[p->nf] = ht ? tol : sd;
    }
    double x = 0;
    if (strcmp(p->kind, "mc") == 0) {
        if (s_num(j, "samples", &x) != 1 || x < 1 || x != floor(x) ||
            x > (double)(lim ? lim->max_rows : 10000000)) {
            rc = ts_err(err, errlen, x > 1 ? TS_ELIMIT : TS_EINVAL,
                        "spec.samples must be an integer in 1..%llu",
                        (unsigned long long)(lim ? lim->max_rows : 10000000));
            goto done;
        }
        p->samples = (uint64_t)x;
        x = 1;
        if (s_num(j, "seed", &x) < 0 || x < 0 || x != floor(x)) {
            rc = ts_err(err, errlen, TS_EINVAL, "spec.seed must be an integer >= 0");
            goto done;
        }
        p->seed = (uint64_t)x;
    } else
        p->samples = 1;
    const cJSON *rs = cJSON_GetObjectItemCaseSensitive(j, "responses");
    for (const cJSON *r = cJSON_IsArray(rs) ? rs->child : NULL; r && p->nresp < 64; r = r->next) {
        int k = cJSON_IsString(r) ? model_output_index(p->model, r->valuestring) : -1;
        if (k < 0) {
            rc = ts_err(err, errlen, TS_EINVAL, "spec.responses: not an output of %s",
                        p->model->name);
            goto done;
        }
        p->resp[p->nresp++] = k;
    }
    for (size_t f = 0; f < p->nf; f++)
        p->nominal[p->param[f]] = p->mean[f];
    char e2[256];
    if (p->model->check && p->model->check(p->nominal, e2, sizeof e2)) {
        rc = ts_err(err, errlen, TS_EINVAL, "spec.nominal: %s", e2);
        goto done;
    }
done:
    cJSON_Delete(j);
    if (rc) {
        plan_destroy(&p);
        return rc;
    }
    *out = p;
    return TS_OK;
}

void plan_destroy(plan_t **pp)
{
    if (!pp || !*pp)
        return;
    free((*pp)->nominal);
    free(*pp);
    *pp = NULL;
}

const char *plan_name(const plan_t *p) { return p->name; }
const char *plan_kind(const plan_t *p) { return p->kind; }
const model_t *plan_model(const plan_t *p) { return p->model; }
uint64_t plan_nrows(const plan_t *p) { return p->samples; }
const void *plan_study(const plan_t *p) { (void)p; return NULL; }

int plan_rows(const plan_t *p, uint64_t first, size_t n, double *in, char *err,
              size_t errlen)
{
    if (first >= p->samples || n > p->samples - first)
        return ts_err(err, errlen, TS_EINVAL, "rows %llu..+%zu outside 0..%llu",
                      (unsigned long long)first, n, (unsigned long long)p->samples);
    size_t np = p->model->nparams;
    for (size_t i = 0; i < n; i++) {
        double *row = in + i * np;
        memcpy(row, p->nominal, np * sizeof *row);
        if (strcmp(p->kind, "mc") != 0)
            continue;
        for (size_t f = 0; f < p->nf; f++) {
            double u = s_u01(p->seed, first + i, f);
            row[p->param[f]] = p->uniform[f]
                                   ? p->mean[f] + p->spread[f] * (2 * u - 1)
                                   : p->mean[f] + p->spread[f] * gsl_cdf_ugaussian_Pinv(u);
        }
    }
    return TS_OK;
}

size_t plan_responses(const plan_t *p, int *idx, size_t cap)
{
    size_t k = 0;
    for (size_t i = 0; i < p->nresp && k < cap; i++)
        idx[k++] = p->resp[i];
    if (k == 0)
        for (size_t j = 0; j < p->model->noutputs && k < cap; j++)
            idx[k++] = (int)j;
    return k;
}

#endif
