/* drv_optimize.c - the `explore` and `optimize` drivers (Ch. 5): parents
 * with no rows whose children are ordinary L27 "oa" studies, one per
 * design point (core/optspec.h optspec_point_spec), flown by the workers
 * in parallel.
 *
 * explore: spawns every point of the plan at once; when all are done the
 * tables list each point with its responses (outer_reduce over the
 * child's stored rows).
 * optimize: the compromise DSP (core/cdsp.h). Each time no child is
 * running, the history (every child's point and responses) goes to
 * cdsp_step, which gives the next batch - spawned as children - or the
 * answer. Child i's point is read back from its own spec (written with 17
 * significant digits, so exactly the point asked for), so the driver is
 * stateless: after a restart it rebuilds the history from the children
 * and cdsp_step replays to the same batch (or answer). The responses of
 * finished children are cached in the parent's driver state
 * (optspec_history_write) so they are reduced once. */
#include "server/driver.h"

#include "core/cdsp.h"
#include "base/err.h"
#include "core/optjson.h"
#include "core/optspec.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define O_MAX_CHILDREN 4096

typedef struct {
    const model_t *m;
    size_t nrows;
    double out[27 * 64];
    int status[27];
    int bad;
} s_rows;

static int s_row(void *ud, uint64_t row, const char *status, const char *reason,
                 const double *out, size_t nout)
{
    (void)reason;
    s_rows *c = ud;
    if (row >= 27 || nout != c->m->noutputs || c->m->noutputs > 64) {
        c->bad = 1;
        return 0;
    }
    memcpy(c->out + row * nout, out, nout * sizeof *out);
    c->status[row] = status ? 1 : 0;
    if (row + 1 > c->nrows)
        c->nrows = (size_t)row + 1;
    return 0;
}

static optspec_t *s_spec(const bstudy *p, char *err, size_t errlen)
{
    optspec_t *o = NULL;
    if (optspec_parse(p->rec.spec, strlen(p->rec.spec), &o, err, errlen))
        return NULL;
    return o;
}

/* The point of a child, from its spec's nominal. */
static int s_child_point(const optspec_t *o, const bstudy *c, double *x, char *err, size_t errlen)
{
    const outer_spec *os = optspec_outer(o);
    cJSON *j = cJSON_Parse(c->rec.spec);
    const cJSON *nom = j ? cJSON_GetObjectItemCaseSensitive(j, "nominal") : NULL;
    int rc = TS_OK;
    for (size_t k = 0; k < os->nvars && rc == 0; k++) {
        const cJSON *v = cJSON_GetObjectItemCaseSensitive(nom, os->var_names[k]);
        if (!cJSON_IsNumber(v))
            rc = ts_err(err, errlen, TS_EINVAL, "child study %llu has no %s in its nominal",
                        (unsigned long long)c->rec.id, os->var_names[k]);
        else
            x[k] = v->valuedouble;
    }
    cJSON_Delete(j);
    return rc;
}

/* Responses of a finished child from its stored rows. */
static int s_child_responses(broker_t *b, const optspec_t *o, const bstudy *c, double *r,
                             char *err, size_t errlen)
{
    const outer_spec *os = optspec_outer(o);
    s_rows *rows = calloc(1, sizeof *rows);
    if (!rows)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    rows->m = os->model;
    bstudy_commit(b);
    int rc = TS_OK;
    if (store_results_scan(b->store, c->rec.id, 0, 0, s_row, rows, err, errlen) < 0)
        rc = TS_EIO;
    else if (rows->bad || rows->nrows != 27)
        rc = ts_err(err, errlen, TS_EINVAL, "child study %llu has %zu rows, not the L27's 27",
                    (unsigned long long)c->rec.id, rows->nrows);
    else
        rc = outer_reduce(os, 27, rows->out, rows->status, r, err, errlen);
    free(rows);
    return rc;
}

/* Spawn child index with the spec of point x. */
static int s_spawn_point(broker_t *b, bstudy *p, const optspec_t *o, int64_t index,
                         const double *x, const char *group, char *err, size_t errlen)
{
    char name[160], *spec = NULL;
    snprintf(name, sizeof name, "%.100s-pt%lld", p->rec.name, (long long)index);
    int rc = optspec_point_spec(o, x, name, &spec, err, errlen);
    bstudy *c = NULL;
    if (rc == 0)
        rc = driver_spawn(b, p, index, group, spec, &c, err, errlen);
    free(spec);
    return rc;
}

/* Children in index order; 1 when one is still running, -1 (err set) when
 * one ended other than done. */
static int s_children(broker_t *b, bstudy *p, bstudy **kids, size_t *n, char *err, size_t errlen)
{
    *n = driver_children(b, p, kids, O_MAX_CHILDREN);
    if (*n > O_MAX_CHILDREN) {
        ts_err(err, errlen, TS_ELIMIT, "more than %d children", O_MAX_CHILDREN);
        return -1;
    }
    for (size_t i = 0; i < *n; i++) {
        if (bstudy_active(kids[i]))
            return 1;
        if (kids[i]->rec.state != PROTO_DONE) {
            ts_err(err, errlen, TS_EINVAL, "point %zu (study %llu) ended %s: %s", i,
                   (unsigned long long)kids[i]->rec.id,
                   proto_state_name((proto_state)kids[i]->rec.state), kids[i]->rec.message);
            return -1;
        }
    }
    return 0;
}

/* The history of the finished children: x (n x nvars), r (n x nresp),
 * with responses from the parent's cache where it has them. */
static int s_history(broker_t *b, bstudy *p, const optspec_t *o, bstudy **kids, size_t n,
                     double *x, double *r, char *err, size_t errlen)
{
    const outer_spec *os = optspec_outer(o);
    size_t nv = os->nvars, nr = os->nresp, nc = 0;
    double *cx = NULL, *cr = NULL;
    if (p->rec.driver && p->rec.driver[0])
        optspec_history_read(p->rec.driver, strlen(p->rec.driver), nv, nr, &cx, &cr, &nc, NULL, 0);
    int rc = TS_OK, changed = 0;
    for (size_t i = 0; i < n && rc == 0; i++) {
        rc = s_child_point(o, kids[i], x + i * nv, err, errlen);
        if (rc)
            break;
        if (i < nc && memcmp(cx + i * nv, x + i * nv, nv * sizeof *x) == 0)
            memcpy(r + i * nr, cr + i * nr, nr * sizeof *r);
        else {
            rc = s_child_responses(b, o, kids[i], r + i * nr, err, errlen);
            changed = 1;
        }
    }
    free(cx);
    free(cr);
    if (rc == 0 && changed) {
        cdsp_history h = { n, x, r };
        char *js = NULL;
        if (optspec_history_write(&h, nv, nr, &js, err, errlen) == 0) {
            driver_set_state(p, js);
            free(js);
        }
    }
    return rc;
}

/* ---- optimize ------------------------------------------------------- */

/* Why the starting point xs cannot be evaluated: its first response that
 * is not finite, named, with the cause (an infinite one is an SN ratio
 * whose outputs were all on the target; a NaN one has failed rows). */
static int s_start_failed(const optspec_t *o, const cdsp_problem *pr, size_t n, const double *x,
                          const double *r, const double *xs, char *err, size_t errlen)
{
    for (size_t i = 0; i < n; i++) {
        if (memcmp(x + i * pr->nvars, xs, pr->nvars * sizeof *x) != 0)
            continue;
        for (size_t k = 0; k < pr->nresp; k++) {
            double v = r[i * pr->nresp + k];
            if (isinf(v))
                return ts_err(err, errlen, TS_EMODEL,
                              "the starting point's response '%s' is infinite: an SN ratio is "
                              "unbounded when every value of its output is on the target; give "
                              "the goal another response (mean or sigma) or another target",
                              optspec_response_name(o, k));
            if (isnan(v))
                return ts_err(err, errlen, TS_EMODEL,
                              "the starting point's response '%s' has no value: rows of its L27 "
                              "child study failed ('tsimoa results CHILD --rows' gives the "
                              "reasons)",
                              optspec_response_name(o, k));
        }
    }
    return ts_err(err, errlen, TS_EMODEL, "the starting point has responses that are not finite");
}

static int s_opt_step(broker_t *b, bstudy *p, bstudy *child, char *err, size_t errlen)
{
    (void)child;
    optspec_t *o = s_spec(p, err, errlen);
    if (!o)
        return TS_EINVAL;
    const cdsp_problem *pr = optspec_cdsp(o);
    bstudy **kids = calloc(O_MAX_CHILDREN + 1, sizeof *kids);
    double *x = calloc((size_t)O_MAX_CHILDREN * pr->nvars + 1, sizeof *x);
    double *r = calloc((size_t)O_MAX_CHILDREN * pr->nresp + 1, sizeof *r);
    cdsp_result *res = NULL;
    size_t n = 0;
    int rc = !kids || !x || !r ? ts_err(err, errlen, TS_ENOMEM, "out of memory") : TS_OK;
    int st = rc ? 0 : s_children(b, p, kids, &n, err, errlen);
    if (rc || st != 0) {
        rc = st < 0 ? TS_EINVAL : rc;
        goto done;
    }
    if ((rc = s_history(b, p, o, kids, n, x, r, err, errlen)))
        goto done;
    cdsp_history h = { n, x, r };
    if ((rc = cdsp_step(pr, &h, &res, err, errlen)))
        goto done;
    if (res->reason == CDSP_RUNNING) {
        if (n + res->nneed > O_MAX_CHILDREN) {
            rc = ts_err(err, errlen, TS_ELIMIT, "the optimisation needs more than %d points",
                        O_MAX_CHILDREN);
            goto done;
        }
        for (size_t i = 0; i < res->nneed && rc == 0 && bstudy_active(p); i++)
            rc = s_spawn_point(b, p, o, (int64_t)(n + i), res->need + i * pr->nvars, "point",
                               err, errlen);
        goto done;
    }
    if (res->reason == CDSP_FAILED) {
        rc = s_start_failed(o, pr, n, x, r, res->x, err, errlen);
        goto done;
    }
    cJSON *t = optjson_cdsp(o, res, p->rec.name);
    if (!t) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto done;
    }
    bstudy_finish(b, p, t);
done:
    cdsp_result_destroy(&res);
    optspec_destroy(&o);
    free(kids);
    free(x);
    free(r);
    return rc;
}

static int s_opt_start(broker_t *b, bstudy *p, char *err, size_t errlen)
{
    return s_opt_step(b, p, NULL, err, errlen);
}

const driver_ops drv_optimize_ops = { "optimize", s_opt_start, s_opt_step };

/* ---- explore -------------------------------------------------------- */

static int s_exp_step(broker_t *b, bstudy *p, bstudy *child, char *err, size_t errlen)
{
    (void)child;
    optspec_t *o = s_spec(p, err, errlen);
    if (!o)
        return TS_EINVAL;
    const explore_plan *pl = optspec_explore(o);
    const outer_spec *os = optspec_outer(o);
    size_t np = explore_count(pl), nv = pl->nfactors, nr = os->nresp, n = 0;
    bstudy **kids = calloc(O_MAX_CHILDREN + 1, sizeof *kids);
    double *x = calloc(np * nv + 1, sizeof *x), *r = calloc(np * nr + 1, sizeof *r);
    int rc = !kids || !x || !r ? ts_err(err, errlen, TS_ENOMEM, "out of memory") : TS_OK;
    if (!rc && np > O_MAX_CHILDREN)
        rc = ts_err(err, errlen, TS_ELIMIT, "the exploration has %zu points, more than %d", np,
                    O_MAX_CHILDREN);
    if (rc)
        goto done;
    n = driver_children(b, p, kids, O_MAX_CHILDREN);
    for (size_t i = n; i < np && bstudy_active(p); i++) {
        explore_point(pl, i, x + i * nv);
        if ((rc = s_spawn_point(b, p, o, (int64_t)i, x + i * nv, "point", err, errlen)))
            goto done;
    }
    int st = s_children(b, p, kids, &n, err, errlen);
    if (st != 0 || n < np) {
        rc = st < 0 ? TS_EINVAL : TS_OK;
        goto done;
    }
    if ((rc = s_history(b, p, o, kids, n, x, r, err, errlen)))
        goto done;
    cJSON *t = optjson_explore(o, n, x, r, p->rec.name);
    if (!t) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto done;
    }
    bstudy_finish(b, p, t);
done:
    optspec_destroy(&o);
    free(kids);
    free(x);
    free(r);
    return rc;
}

static int s_exp_start(broker_t *b, bstudy *p, char *err, size_t errlen)
{
    return s_exp_step(b, p, NULL, err, errlen);
}

const driver_ops drv_explore_ops = { "explore", s_exp_start, s_exp_step };
