/* cdsp.c - the compromise DSP by sequential linear goal programming; see
 * cdsp.h for the method and the stopping criteria.
 *
 * cdsp_step replays the whole method from the start point each call: the
 * history is a cache of evaluated points, looked up by exact equality of
 * x. Every point the method asks for is a deterministic function of the
 * problem and of earlier responses, so the replay retraces the same path
 * and stops at the first point not yet in the history. Replay costs one
 * LGP per trial (milliseconds); the evaluations are what is expensive. */
#include "core/cdsp.h"

#include "base/err.h"
#include "num/goalprog.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const cdsp_problem *p;
    cdsp_options o;
    const cdsp_history *h;
    cdsp_result *res;
    size_t cap_trials;
    size_t cap_need;
    unsigned char *used;  /* history rows the method has used */
    double r0[CDSP_MAX_RESP];  /* the responses at the start */
} s_ctx;

static cdsp_options s_options(const cdsp_options *in)
{
    cdsp_options o = *in;
    if (!(o.delta0 > 0)) o.delta0 = 0.25;
    if (!(o.delta_min > 0)) o.delta_min = 1e-4;
    if (!(o.xtol > 0)) o.xtol = 1e-4;
    if (!(o.ftol > 0)) o.ftol = 1e-6;
    if (o.max_iter <= 0) o.max_iter = 50;
    if (!(o.ctol > 0)) o.ctol = 1e-4;
    return o;
}

int cdsp_check(const cdsp_problem *p, char *err, size_t errlen)
{
    if (!p || p->nvars == 0)
        return ts_err(err, errlen, TS_EINVAL, "the compromise DSP has no system variables");
    if (p->nvars > CDSP_MAX_VARS || p->nresp > CDSP_MAX_RESP || p->ngoals > CDSP_MAX_RESP
        || p->ncons > CDSP_MAX_RESP || p->nlevels > CDSP_MAX_LEVELS - 1)
        return ts_err(err, errlen, TS_ELIMIT,
                      "the compromise DSP is too large (at most %d variables, %d responses, goals and constraints, %d levels)",
                      CDSP_MAX_VARS, CDSP_MAX_RESP, CDSP_MAX_LEVELS - 1);
    if (p->nlevels == 0)
        return ts_err(err, errlen, TS_EINVAL, "the deviation function has no priority levels");
    for (size_t j = 0; j < p->nvars; j++) {
        const cdsp_var *v = &p->vars[j];
        if (!isfinite(v->lo) || !isfinite(v->hi) || !(v->lo < v->hi))
            return ts_err(err, errlen, TS_EINVAL, "variable %s has bounds [%g, %g]; give finite lo < hi",
                          v->name ? v->name : "?", v->lo, v->hi);
        if (!isfinite(v->start))
            return ts_err(err, errlen, TS_EINVAL, "variable %s has no finite start", v->name ? v->name : "?");
        if (!(v->h >= 0) || !(v->h < v->hi - v->lo))
            return ts_err(err, errlen, TS_EINVAL,
                          "variable %s has difference step %g; give 0 (default) or 0 < h < hi - lo",
                          v->name ? v->name : "?", v->h);
    }
    for (size_t g = 0; g < p->ngoals; g++) {
        if (p->goals[g].resp >= p->nresp)
            return ts_err(err, errlen, TS_EINVAL, "goal %zu names response %zu of %zu", g, p->goals[g].resp, p->nresp);
        if (!isfinite(p->goals[g].target) || !(p->goals[g].scale >= 0) || isinf(p->goals[g].scale))
            return ts_err(err, errlen, TS_EINVAL, "goal %s needs a finite target and a scale >= 0",
                          p->goals[g].name ? p->goals[g].name : "?");
    }
    for (size_t c = 0; c < p->ncons; c++) {
        const cdsp_con *k = &p->cons[c];
        if (k->resp >= p->nresp)
            return ts_err(err, errlen, TS_EINVAL, "constraint %zu names response %zu of %zu", c, k->resp, p->nresp);
        if (isnan(k->lo) || isnan(k->hi) || !(k->lo <= k->hi) || k->lo == INFINITY || k->hi == -INFINITY
            || !(k->scale >= 0) || isinf(k->scale))
            return ts_err(err, errlen, TS_EINVAL, "constraint %s needs lo <= hi and a scale >= 0",
                          k->name ? k->name : "?");
    }
    for (size_t l = 0; l < p->nlevels; l++) {
        if (p->levels[l].nterms == 0)
            return ts_err(err, errlen, TS_EINVAL, "priority level %zu is empty", l + 1);
        for (size_t t = 0; t < p->levels[l].nterms; t++) {
            const cdsp_term *tm = &p->levels[l].terms[t];
            if (tm->goal >= p->ngoals || tm->which < CDSP_DMINUS || tm->which > CDSP_DBOTH
                || !(tm->weight > 0) || isinf(tm->weight))
                return ts_err(err, errlen, TS_EINVAL,
                              "priority level %zu term %zu needs a goal index < %zu, d-/d+/both and a weight > 0",
                              l + 1, t + 1, p->ngoals);
        }
    }
    return TS_OK;
}

static double s_gscale(const cdsp_goal *g)
{
    return g->scale > 0 ? g->scale : g->target != 0 ? fabs(g->target) : 1.0;
}

static double s_cscale(const cdsp_con *c)
{
    return c->scale > 0 ? c->scale : 1.0;
}

static double s_step_of(const cdsp_var *v)
{
    return v->h > 0 ? v->h : 0.01 * (v->hi - v->lo);
}

/* Points per batch: the base point and one (forward) or two (central)
 * difference points per variable. */
static size_t s_batch_size(const cdsp_problem *p)
{
    return 1 + (p->opt.central ? 2 : 1) * p->nvars;
}

/* Offsets of variable j's difference points at x, in units of h:
 * forward +1 (-1 past the upper bound); central +1, -1, or at a bound the
 * one-sided second-order pair -1, -2 / +1, +2. */
static void s_offsets(const cdsp_problem *p, const double *x, size_t j, double off[2])
{
    const cdsp_var *v = &p->vars[j];
    double h = s_step_of(v);
    if (!p->opt.central) {
        off[0] = x[j] + h <= v->hi ? 1.0 : -1.0;
        off[1] = 0;
        return;
    }
    if (x[j] + h > v->hi) { off[0] = -1; off[1] = -2; }
    else if (x[j] - h < v->lo) { off[0] = 1; off[1] = 2; }
    else { off[0] = 1; off[1] = -1; }
}

static void s_batch(const cdsp_problem *p, const double *x, double *pts)
{
    size_t n = p->nvars, k = 1, per = p->opt.central ? 2 : 1;
    memcpy(pts, x, n * sizeof *pts);
    for (size_t j = 0; j < n; j++) {
        double off[2], h = s_step_of(&p->vars[j]);
        s_offsets(p, x, j, off);
        for (size_t e = 0; e < per; e++, k++) {
            double *q = pts + k * n;
            memcpy(q, x, n * sizeof *q);
            q[j] = x[j] + off[e] * h;
        }
    }
}

static long s_find(s_ctx *c, const double *x)
{
    size_t n = c->p->nvars;
    for (size_t i = 0; i < c->h->n; i++)
        if (memcmp(c->h->x + i * n, x, n * sizeof *x) == 0) {
            c->used[i] = 1;
            return (long)i;
        }
    return -1;
}

static int s_need(s_ctx *c, const double *x)
{
    size_t n = c->p->nvars;
    cdsp_result *r = c->res;
    for (size_t i = 0; i < r->nneed; i++)
        if (memcmp(r->need + i * n, x, n * sizeof *x) == 0) return TS_OK;
    if (r->nneed == c->cap_need) {
        size_t cap = c->cap_need ? 2 * c->cap_need : 8;
        double *nn = realloc(r->need, cap * n * sizeof *nn);
        if (!nn) return TS_ENOMEM;
        r->need = nn;
        c->cap_need = cap;
    }
    memcpy(r->need + r->nneed * n, x, n * sizeof *x);
    r->nneed++;
    return TS_OK;
}

/* Look up the batch of x; rows[] get history indices. Missing points go to
 * need[]; returns 1 if any is missing. */
static int s_lookup(s_ctx *c, const double *x, long *rows, int *rc)
{
    double pts[(2 * CDSP_MAX_VARS + 1) * CDSP_MAX_VARS];
    size_t n = c->p->nvars, nb = s_batch_size(c->p);
    int missing = 0;
    s_batch(c->p, x, pts);
    for (size_t i = 0; i < nb; i++) {
        rows[i] = s_find(c, pts + i * n);
        if (rows[i] < 0) {
            missing = 1;
            if (s_need(c, pts + i * n)) *rc = TS_ENOMEM;
        }
    }
    return missing;
}

/* A goal's signed deviation at responses r, in scaled units: target - r
 * (d- where positive, d+ where negative). */
static double s_dev(const cdsp_goal *g, const double *r)
{
    return (g->target - r[g->resp]) / s_gscale(g);
}

/* True merit at responses r: M[0] = violation, M[1..L] = z. Also fills
 * the per-goal deviations and constraint values when out is set. */
static int s_merit(const cdsp_problem *p, double ctol, const double *r, double *M, cdsp_result *out)
{
    double dm[CDSP_MAX_RESP], dp[CDSP_MAX_RESP];
    for (size_t i = 0; i < p->nresp; i++)
        if (!isfinite(r[i])) return 0;
    double viol = 0;
    for (size_t k = 0; k < p->ncons; k++) {
        const cdsp_con *c = &p->cons[k];
        double v = r[c->resp] / s_cscale(c);
        double e = v > c->hi ? v - c->hi : v < c->lo ? c->lo - v : 0.0;
        if (c->enforce) viol += e;
        if (out) {
            out->con[k] = v;
            out->violated[k] = e > ctol;
        }
    }
    for (size_t g = 0; g < p->ngoals; g++) {
        double d = s_dev(&p->goals[g], r);
        dm[g] = d > 0 ? d : 0;
        dp[g] = d < 0 ? -d : 0;
    }
    M[0] = viol > ctol ? viol - ctol : 0.0;
    for (size_t l = 0; l < p->nlevels; l++) {
        double z = 0;
        for (size_t t = 0; t < p->levels[l].nterms; t++) {
            const cdsp_term *tm = &p->levels[l].terms[t];
            if (tm->which & CDSP_DMINUS) z += tm->weight * dm[tm->goal];
            if (tm->which & CDSP_DPLUS) z += tm->weight * dp[tm->goal];
        }
        M[l + 1] = z;
    }
    if (out) {
        memcpy(out->dm, dm, p->ngoals * sizeof *dm);
        memcpy(out->dp, dp, p->ngoals * sizeof *dp);
        out->violation = viol;
        memcpy(out->z, M + 1, p->nlevels * sizeof *M);
        memcpy(out->r, r, p->nresp * sizeof *r);
    }
    return 1;
}

/* Lexicographic a < b, levels within ftol (1 + max |.|) equal. */
static int s_better(const double *a, const double *b, size_t len, double ftol)
{
    for (size_t l = 0; l < len; l++) {
        double tol = ftol * (1.0 + fmax(fabs(a[l]), fabs(b[l])));
        if (a[l] < b[l] - tol) return 1;
        if (a[l] > b[l] + tol) return 0;
    }
    return 0;
}

/* Solve the linearised LGP at xk in the trust box delta; u[] gets the
 * scaled step (x = xk + u (hi - lo)). */
static int s_lgp(const cdsp_problem *p, const double *xk, const double *rk, const double *Ju,
                 const double *delta, const double *shift, double *u, char *err, size_t errlen)
{
    size_t n = p->nvars, G = p->ngoals, C = 0, L = p->nlevels;
    for (size_t k = 0; k < p->ncons; k++) C += p->cons[k].enforce != 0;
    /* Room for the elastic form: each enforced constraint may add a goal. */
    size_t Gmax = G + C, Lmax = L + 1;
    double lo[CDSP_MAX_VARS], hi[CDSP_MAX_VARS];
    double *ga = calloc(Gmax * n + C * n + 1, sizeof *ga);
    double *gb = calloc(Gmax + 1, sizeof *gb);
    double *ca = calloc(C * n + 1, sizeof *ca);
    double *clo = calloc(C + 1, sizeof *clo), *chi = calloc(C + 1, sizeof *chi);
    double *wm = calloc(Lmax * Gmax + 1, sizeof *wm), *wp = calloc(Lmax * Gmax + 1, sizeof *wp);
    double *dm = calloc(Gmax + 1, sizeof *dm), *dp = calloc(Gmax + 1, sizeof *dp);
    double *z = calloc(Lmax + 1, sizeof *z);
    int rc = TS_OK;
    if (!ga || !gb || !ca || !clo || !chi || !wm || !wp || !dm || !dp || !z) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory for the linear goal programme");
        goto done;
    }
    for (size_t j = 0; j < n; j++) {
        double range = p->vars[j].hi - p->vars[j].lo;
        lo[j] = fmax((p->vars[j].lo - xk[j]) / range, -delta[j]);
        hi[j] = fmin((p->vars[j].hi - xk[j]) / range, delta[j]);
        if (lo[j] > hi[j]) lo[j] = hi[j];
    }
    for (size_t g = 0; g < G; g++) {
        double s = s_gscale(&p->goals[g]);
        for (size_t j = 0; j < n; j++) ga[g * n + j] = Ju[p->goals[g].resp * n + j] / s;
        gb[g] = (p->goals[g].target - rk[p->goals[g].resp]) / s;
    }
    size_t c = 0;
    for (size_t k = 0; k < p->ncons; k++) {
        const cdsp_con *q = &p->cons[k];
        if (!q->enforce) continue;
        double s = s_cscale(q), v = (rk[q->resp] + (shift ? shift[k] : 0.0)) / s;
        for (size_t j = 0; j < n; j++) ca[c * n + j] = Ju[q->resp * n + j] / s;
        clo[c] = q->lo - v;
        chi[c] = q->hi - v;
        c++;
    }
    for (size_t l = 0; l < L; l++)
        for (size_t t = 0; t < p->levels[l].nterms; t++) {
            const cdsp_term *tm = &p->levels[l].terms[t];
            if (tm->which & CDSP_DMINUS) wm[l * G + tm->goal] += tm->weight;
            if (tm->which & CDSP_DPLUS) wp[l * G + tm->goal] += tm->weight;
        }
    gp_problem gp = { n, lo, hi, G, ga, gb, C, ca, clo, chi, L, wm, wp };
    gp_solution sol = { u, dm, dp, z };
    rc = gp_solve(&gp, &sol, err, errlen);
    if (rc == GP_INFEASIBLE) {
        /* Elastic form: the enforced constraints' violation is level 0.
         * Each constraint becomes a goal a.u + d- - d+ = bound, with d+
         * (upper) or d- (lower) counted; a two-sided one uses its upper
         * bound unless only the lower is finite. Goal rows follow the
         * original goals; weights are rebuilt with one more level. */
        size_t G2 = G;
        for (size_t k = 0; k < C; k++) {
            memcpy(ga + G2 * n, ca + k * n, n * sizeof *ga);
            gb[G2] = isinf(chi[k]) ? clo[k] : chi[k];
            G2++;
        }
        memset(wm, 0, Lmax * Gmax * sizeof *wm);
        memset(wp, 0, Lmax * Gmax * sizeof *wp);
        for (size_t k = 0; k < C; k++) {
            if (isinf(chi[k])) wm[G + k] = 1.0;
            else wp[G + k] = 1.0;
        }
        for (size_t l = 0; l < L; l++)
            for (size_t t = 0; t < p->levels[l].nterms; t++) {
                const cdsp_term *tm = &p->levels[l].terms[t];
                if (tm->which & CDSP_DMINUS) wm[(l + 1) * G2 + tm->goal] += tm->weight;
                if (tm->which & CDSP_DPLUS) wp[(l + 1) * G2 + tm->goal] += tm->weight;
            }
        gp_problem ge = { n, lo, hi, G2, ga, gb, 0, NULL, NULL, NULL, L + 1, wm, wp };
        gp_solution se = { u, dm, dp, z };
        rc = gp_solve(&ge, &se, err, errlen);
        if (rc == GP_INFEASIBLE)
            rc = ts_err(err, errlen, TS_EMODEL, "the trust box has no point inside the bounds");
    }
done:
    free(ga); free(gb); free(ca); free(clo); free(chi);
    free(wm); free(wp); free(dm); free(dp); free(z);
    return rc;
}

static int s_trial(s_ctx *c, int iter, int accepted, const double *x, const double *M, double delta)
{
    cdsp_result *r = c->res;
    if (r->ntrials == c->cap_trials) {
        size_t cap = c->cap_trials ? 2 * c->cap_trials : 16;
        cdsp_trial *nt = realloc(r->trials, cap * sizeof *nt);
        if (!nt) return TS_ENOMEM;
        r->trials = nt;
        c->cap_trials = cap;
    }
    cdsp_trial *t = &r->trials[r->ntrials++];
    memset(t, 0, sizeof *t);
    t->iter = iter;
    t->accepted = accepted;
    memcpy(t->x, x, c->p->nvars * sizeof *x);
    if (M) {
        t->violation = M[0];
        memcpy(t->z, M + 1, c->p->nlevels * sizeof *M);
    } else {
        t->violation = NAN;
        for (size_t l = 0; l < c->p->nlevels; l++) t->z[l] = NAN;
    }
    t->delta = delta;
    return TS_OK;
}

/* Jacobian in scaled units from the batch rows (s_batch's order); NaN
 * differences count 0. */
static void s_jacobian(const cdsp_problem *p, const cdsp_history *h, const long *rows,
                       const double *xk, double *Ju)
{
    size_t n = p->nvars, m = p->nresp;
    const double *r0 = h->r + (size_t)rows[0] * m;
    for (size_t j = 0; j < n; j++) {
        double off[2], range = p->vars[j].hi - p->vars[j].lo, hj = s_step_of(&p->vars[j]);
        s_offsets(p, xk, j, off);
        const double *r1, *r2 = NULL;
        if (p->opt.central) {
            r1 = h->r + (size_t)rows[1 + 2 * j] * m;
            r2 = h->r + (size_t)rows[2 + 2 * j] * m;
        } else
            r1 = h->r + (size_t)rows[1 + j] * m;
        for (size_t i = 0; i < m; i++) {
            double d;
            if (!p->opt.central) d = (r1[i] - r0[i]) / (off[0] * hj);
            else if (off[1] == -off[0]) d = (r1[i] - r2[i]) / (2 * hj);
            else /* one-sided, second order: (-3 f0 + 4 f1 - f2) / (2 h s) */
                d = (-3 * r0[i] + 4 * r1[i] - r2[i]) / (2 * hj * off[0]);
            d *= range;
            Ju[i * n + j] = isfinite(d) ? d : 0.0;
        }
    }
}

/* The first merit level where a and b differ (beyond ftol), else the
 * first level of b that is not zero, else the last. */
static size_t s_decisive(const double *a, const double *b, size_t len, double ftol)
{
    for (size_t l = 0; l < len; l++) {
        double tol = ftol * (1.0 + fmax(fabs(a[l]), fabs(b[l])));
        if (fabs(a[l] - b[l]) > tol) return l;
    }
    for (size_t l = 0; l < len; l++)
        if (b[l] > ftol) return l;
    return len - 1;
}

/* Gradient (scaled units) of merit level lv (0 = violation, l >= 1 = z_l)
 * at responses r with Jacobian Ju. */
static void s_level_grad(const cdsp_problem *p, const double *r, const double *Ju, size_t lv, double *g)
{
    size_t n = p->nvars;
    for (size_t j = 0; j < n; j++) g[j] = 0;
    if (lv == 0) {
        for (size_t k = 0; k < p->ncons; k++) {
            const cdsp_con *c = &p->cons[k];
            if (!c->enforce) continue;
            double s = s_cscale(c), v = r[c->resp] / s;
            double sg = v > c->hi ? 1.0 : v < c->lo ? -1.0 : 0.0;
            for (size_t j = 0; j < n; j++) g[j] += sg * Ju[c->resp * n + j] / s;
        }
        return;
    }
    const cdsp_level *L = &p->levels[lv - 1];
    for (size_t t = 0; t < L->nterms; t++) {
        const cdsp_term *tm = &L->terms[t];
        const cdsp_goal *q = &p->goals[tm->goal];
        double s = s_gscale(q), d = (r[q->resp] - q->target) / s;   /* d+ - d- */
        double sg = 0;
        if (d > 0 && (tm->which & CDSP_DPLUS)) sg = 1.0;
        if (d < 0 && (tm->which & CDSP_DMINUS)) sg = -1.0;
        for (size_t j = 0; j < n; j++) g[j] += tm->weight * sg * Ju[q->resp * n + j] / s;
    }
}

/* x_k + u (hi - lo), inside the bounds, with the LP's round-off at a
 * bound (GLPK's feasibility tolerance) snapped onto it. */
static double s_move(const cdsp_var *v, double xk, double u)
{
    double range = v->hi - v->lo, x = xk + u * range;
    if (x >= v->hi - 1e-6 * range) return v->hi;
    if (x <= v->lo + 1e-6 * range) return v->lo;
    return x;
}

static int s_replay(s_ctx *c, char *err, size_t errlen)
{
    const cdsp_problem *p = c->p;
    cdsp_result *res = c->res;
    size_t n = p->nvars, m = p->nresp, len = p->nlevels + 1;
    double xk[CDSP_MAX_VARS], xc[CDSP_MAX_VARS], u[CDSP_MAX_VARS];
    double Mk[CDSP_MAX_LEVELS + 1], Mc[CDSP_MAX_LEVELS + 1];
    double Ju[CDSP_MAX_RESP * CDSP_MAX_VARS];
    long rows[2 * CDSP_MAX_VARS + 1], crows[2 * CDSP_MAX_VARS + 1];
    int rc = TS_OK;

    for (size_t j = 0; j < n; j++)
        xk[j] = fmin(fmax(p->vars[j].start, p->vars[j].lo), p->vars[j].hi);
    memcpy(res->x, xk, n * sizeof *xk);
    if (s_lookup(c, xk, rows, &rc)) return rc;
    const double *rk = c->h->r + (size_t)rows[0] * m;
    if (!s_merit(p, c->o.ctol, rk, Mk, res)) {
        res->reason = CDSP_FAILED;
        return TS_OK;
    }
    memcpy(c->r0, res->r, p->nresp * sizeof *res->r);
    if ((rc = s_trial(c, 0, 1, xk, Mk, 0))) return rc;
    double delta[CDSP_MAX_VARS];
    for (size_t j = 0; j < n; j++) delta[j] = c->o.delta0;
    int iter = 0, restart_iter = -1;
    for (;;) {
        if (iter >= c->o.max_iter) {
            res->reason = CDSP_DONE_ITER;
            return TS_OK;
        }
        double dmax = 0;
        for (size_t j = 0; j < n; j++) dmax = fmax(dmax, delta[j]);
        if (dmax < c->o.delta_min) {
            /* Restart the boxes once per run of progress: a zig-zag along
             * a curved ridge shrinks them long before the optimum. */
            if (iter == restart_iter) {
                res->reason = CDSP_DONE_DELTA;
                return TS_OK;
            }
            restart_iter = iter;
            for (size_t j = 0; j < n; j++) delta[j] = c->o.delta0;
            continue;
        }
        s_jacobian(p, c->h, rows, xk, Ju);
        rc = s_lgp(p, xk, rk, Ju, delta, NULL, u, err, errlen);
        if (rc) return rc;
        double step = 0;
        for (size_t j = 0; j < n; j++) {
            step = fmax(step, fabs(u[j]));
            xc[j] = s_move(&p->vars[j], xk[j], u[j]);
        }
        if (step < c->o.xtol) {
            res->reason = CDSP_DONE_STEP;
            return TS_OK;
        }
        if (s_lookup(c, xc, crows, &rc)) return rc;
        const double *rc_ = c->h->r + (size_t)crows[0] * m;
        int ok = s_merit(p, c->o.ctol, rc_, Mc, NULL);
        int better = ok && s_better(Mc, Mk, len, c->o.ftol);
        if (ok && !better && s_decisive(Mc, Mk, len, c->o.ftol) == 0) {
            /* Second-order correction: the candidate broke an enforced
             * constraint by its curvature. Shift each constraint by what
             * the linear model missed at x_c and solve once more. */
            double shift[CDSP_MAX_RESP], us[CDSP_MAX_VARS], xs[CDSP_MAX_VARS], Ms[CDSP_MAX_LEVELS + 1];
            long srows[2 * CDSP_MAX_VARS + 1];
            for (size_t k = 0; k < p->ncons; k++) {
                size_t q = p->cons[k].resp;
                double pred = rk[q];
                for (size_t j = 0; j < n; j++) pred += Ju[q * n + j] * u[j];
                shift[k] = rc_[q] - pred;
            }
            rc = s_lgp(p, xk, rk, Ju, delta, shift, us, err, errlen);
            if (rc) return rc;
            for (size_t j = 0; j < n; j++) {
                xs[j] = s_move(&p->vars[j], xk[j], us[j]);
            }
            if (memcmp(xs, xc, n * sizeof *xs) != 0) {
                if ((rc = s_trial(c, iter, 0, xc, Mc, dmax))) return rc;
                if (s_lookup(c, xs, srows, &rc)) return rc;
                const double *rs = c->h->r + (size_t)srows[0] * m;
                memcpy(xc, xs, n * sizeof *xs);
                memcpy(u, us, n * sizeof *us);
                memcpy(crows, srows, sizeof srows);
                rc_ = rs;
                ok = s_merit(p, c->o.ctol, rs, Ms, NULL);
                if (ok) memcpy(Mc, Ms, len * sizeof *Ms);
                better = ok && s_better(Mc, Mk, len, c->o.ftol);
            }
        }
        /* Move limits per variable (in the manner of Rprop): the level
         * that decided between x_k and x_c is differentiated at both; a
         * variable whose derivative changes sign overshot and halves its
         * box. An accepted step doubles the box of a variable that ran
         * into it; a rejected one with no such sign change (above
         * delta_min) halves all. */
        int flip[CDSP_MAX_VARS] = { 0 };
        if (ok) {
            double Jc[CDSP_MAX_RESP * CDSP_MAX_VARS], gk[CDSP_MAX_VARS], gc[CDSP_MAX_VARS];
            size_t lv = s_decisive(Mc, Mk, len, c->o.ftol);
            s_jacobian(p, c->h, crows, xc, Jc);
            s_level_grad(p, rk, Ju, lv, gk);
            s_level_grad(p, rc_, Jc, lv, gc);
            for (size_t j = 0; j < n; j++)
                flip[j] = gk[j] * gc[j] < 0;
        }
        if (better) {
            iter++;
            if ((rc = s_trial(c, iter, 1, xc, Mc, dmax))) return rc;
            for (size_t j = 0; j < n; j++) {
                if (flip[j]) delta[j] *= 0.5;
                else if (fabs(u[j]) >= delta[j] * (1 - 1e-9)) delta[j] = fmin(2 * delta[j], 1.0);
            }
            memcpy(xk, xc, n * sizeof *xk);
            memcpy(rows, crows, sizeof rows);
            memcpy(Mk, Mc, len * sizeof *Mk);
            rk = rc_;
            memcpy(res->x, xk, n * sizeof *xk);
            s_merit(p, c->o.ctol, rk, Mk, res);
            res->iterations = iter;
        } else {
            if ((rc = s_trial(c, iter, 0, xc, ok ? Mc : NULL, dmax))) return rc;
            /* Each rejection halves at least one box that is still above
             * delta_min, so rejections cannot repeat forever. */
            int shrunk = 0;
            for (size_t j = 0; j < n; j++)
                if (flip[j] && delta[j] >= c->o.delta_min) {
                    delta[j] *= 0.5;
                    shrunk++;
                }
            if (!shrunk)
                for (size_t j = 0; j < n; j++) delta[j] *= 0.5;
        }
    }
}

/* A term's deviation of goal g at responses r: the side(s) it counts, in
 * scaled units (s_merit's). */
static double s_counted(const cdsp_problem *p, const cdsp_term *tm, const double *r)
{
    double d = s_dev(&p->goals[tm->goal], r);
    return ((tm->which & CDSP_DMINUS) && d > 0 ? d : 0) + ((tm->which & CDSP_DPLUS) && d < 0 ? -d : 0);
}

/* Flag the goals too small for the merit comparison to see
 * (cdsp_result.unresolved): a term whose counted deviation at the start
 * was above 0 but at most ftol, was not reduced, and moved by no more
 * than ftol over every point the run evaluated (so no step could be seen
 * to change it: a goal met at the start, or one near its optimum that
 * varies visibly around it, is not flagged). */
static void s_unresolved(s_ctx *c)
{
    const cdsp_problem *p = c->p;
    cdsp_result *res = c->res;
    const cdsp_history *h = c->h;
    for (size_t l = 0; l < p->nlevels; l++)
        for (size_t t = 0; t < p->levels[l].nterms; t++) {
            const cdsp_term *tm = &p->levels[l].terms[t];
            double d0 = s_counted(p, tm, c->r0), d1 = s_counted(p, tm, res->r);
            if (!(d0 > 0 && d0 <= c->o.ftol && !(d1 < d0))) continue;
            double lo = d0, hi = d0;
            for (size_t i = 0; i < h->n; i++) {
                if (!c->used[i]) continue;
                const double *r = h->r + i * p->nresp;
                double d = s_counted(p, tm, r);
                if (!isfinite(d)) continue;
                lo = fmin(lo, d);
                hi = fmax(hi, d);
            }
            if (hi - lo <= c->o.ftol) res->unresolved[tm->goal] = 1;
        }
}

int cdsp_step(const cdsp_problem *p, const cdsp_history *h, cdsp_result **out, char *err, size_t errlen)
{
    *out = NULL;
    int rc = cdsp_check(p, err, errlen);
    if (rc) return rc;
    cdsp_history empty = { 0, NULL, NULL };
    if (!h) h = &empty;
    if (h->n && (!h->x || !h->r))
        return ts_err(err, errlen, TS_EINVAL, "the history has points without arrays");
    cdsp_result *res = calloc(1, sizeof *res);
    unsigned char *used = calloc(h->n + 1, 1);
    if (!res || !used) {
        free(res);
        free(used);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory for the compromise DSP");
    }
    s_ctx c = { p, s_options(&p->opt), h, res, 0, 0, used, { 0 } };
    res->reason = CDSP_RUNNING;
    rc = s_replay(&c, err, errlen);
    if (rc == TS_ENOMEM) ts_err(err, errlen, rc, "out of memory for the compromise DSP");
    if (res->nneed) res->reason = CDSP_RUNNING;
    if (!rc && res->reason != CDSP_RUNNING && res->reason != CDSP_FAILED) s_unresolved(&c);
    for (size_t i = 0; i < h->n; i++) res->evaluations += used[i];
    free(used);
    if (rc) {
        cdsp_result_destroy(&res);
        return rc;
    }
    *out = res;
    return TS_OK;
}

void cdsp_result_destroy(cdsp_result **r)
{
    if (!r || !*r) return;
    free((*r)->need);
    free((*r)->trials);
    free(*r);
    *r = NULL;
}

int cdsp_solve(const cdsp_problem *p, cdsp_eval_fn eval, void *ctx, cdsp_result **out,
               char *err, size_t errlen)
{
    *out = NULL;
    int rc = cdsp_check(p, err, errlen);
    if (rc) return rc;
    size_t n = p->nvars, m = p->nresp, len = 0, cap = 0;
    double *X = NULL, *R = NULL;
    for (;;) {
        cdsp_history h = { len, X, R };
        cdsp_result *res = NULL;
        rc = cdsp_step(p, &h, &res, err, errlen);
        if (rc) break;
        if (res->reason != CDSP_RUNNING) {
            *out = res;
            break;
        }
        if (len + res->nneed > cap) {
            cap = 2 * (len + res->nneed);
            double *nx = realloc(X, cap * n * sizeof *nx);
            if (nx) X = nx;
            double *nr = realloc(R, cap * m * sizeof *nr);
            if (nr) R = nr;
            if (!nx || !nr) {
                cdsp_result_destroy(&res);
                rc = ts_err(err, errlen, TS_ENOMEM, "out of memory for the history");
                break;
            }
        }
        for (size_t i = 0; i < res->nneed && rc == 0; i++) {
            memcpy(X + len * n, res->need + i * n, n * sizeof *X);
            rc = eval(ctx, X + len * n, R + len * m, err, errlen);
            len++;
        }
        cdsp_result_destroy(&res);
        if (rc) break;
    }
    free(X);
    free(R);
    return rc;
}

const char *cdsp_reason_name(cdsp_reason r)
{
    switch (r) {
    case CDSP_RUNNING: return "running";
    case CDSP_DONE_STEP: return "step below xtol";
    case CDSP_DONE_DELTA: return "trust region below delta_min";
    case CDSP_DONE_ITER: return "iteration limit";
    case CDSP_FAILED: return "start point not evaluable";
    }
    return "?";
}
