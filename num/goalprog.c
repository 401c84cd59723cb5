/* goalprog.c - lexicographic linear goal programming; see goalprog.h.
 *
 * One GLPK problem holds everything: columns x (nvars), d- (ngoals),
 * d+ (ngoals); rows: the goal equations, the hard constraints, then one
 * row per solved level (z_l <= z_l* + tol). Each level re-optimises from
 * the previous basis (a warm start), so a level costs a few pivots. */
#include "num/goalprog.h"

#include "base/err.h"

#include <glpk.h>
#include <math.h>
#include <stdlib.h>

static int s_bound_type(double lo, double hi)
{
    if (isinf(lo) && isinf(hi)) return GLP_FR;
    if (isinf(hi)) return GLP_LO;
    if (isinf(lo)) return GLP_UP;
    if (lo == hi) return GLP_FX;
    return GLP_DB;
}

static int s_check(const gp_problem *p, char *err, size_t errlen)
{
    if (!p || p->nvars == 0)
        return ts_err(err, errlen, TS_EINVAL, "goal programme has no variables");
    if (p->nvars > GP_MAX_VARS || p->ngoals > GP_MAX_ROWS || p->ncons > GP_MAX_ROWS
        || p->nlevels > GP_MAX_ROWS)
        return ts_err(err, errlen, TS_ELIMIT,
                      "goal programme too large (at most %d variables and %d goals, constraints, levels)",
                      GP_MAX_VARS, GP_MAX_ROWS);
    if (!p->lo || !p->hi || (p->ngoals && (!p->ga || !p->gb))
        || (p->ncons && (!p->ca || !p->clo || !p->chi))
        || (p->nlevels && (!p->wm || !p->wp)))
        return ts_err(err, errlen, TS_EINVAL, "goal programme has a missing array");
    for (size_t j = 0; j < p->nvars; j++) {
        if (isnan(p->lo[j]) || isnan(p->hi[j]) || p->lo[j] > p->hi[j]
            || p->lo[j] == INFINITY || p->hi[j] == -INFINITY)
            return ts_err(err, errlen, TS_EINVAL,
                          "variable %zu has bounds [%g, %g]; give lo <= hi", j, p->lo[j], p->hi[j]);
    }
    for (size_t i = 0; i < p->ngoals; i++) {
        if (!isfinite(p->gb[i]))
            return ts_err(err, errlen, TS_EINVAL, "goal %zu has a non-finite target %g", i, p->gb[i]);
        for (size_t j = 0; j < p->nvars; j++)
            if (!isfinite(p->ga[i * p->nvars + j]))
                return ts_err(err, errlen, TS_EINVAL,
                              "goal %zu has a non-finite coefficient for variable %zu", i, j);
    }
    for (size_t k = 0; k < p->ncons; k++) {
        if (isnan(p->clo[k]) || isnan(p->chi[k]) || p->clo[k] > p->chi[k]
            || p->clo[k] == INFINITY || p->chi[k] == -INFINITY)
            return ts_err(err, errlen, TS_EINVAL,
                          "constraint %zu has bounds [%g, %g]; give lo <= hi", k, p->clo[k], p->chi[k]);
        for (size_t j = 0; j < p->nvars; j++)
            if (!isfinite(p->ca[k * p->nvars + j]))
                return ts_err(err, errlen, TS_EINVAL,
                              "constraint %zu has a non-finite coefficient for variable %zu", k, j);
    }
    for (size_t l = 0; l < p->nlevels * p->ngoals; l++)
        if (!(p->wm[l] >= 0) || !(p->wp[l] >= 0) || isinf(p->wm[l]) || isinf(p->wp[l]))
            return ts_err(err, errlen, TS_EINVAL,
                          "priority level %zu has a weight that is not finite and >= 0",
                          l / (p->ngoals ? p->ngoals : 1) + 1);
    return TS_OK;
}

/* Set row `row` to sum coef[j] x[j] (x only), skipping zeros. */
static void s_set_xrow(glp_prob *lp, int row, const double *coef, size_t n, int *ind, double *val)
{
    int len = 0;
    for (size_t j = 0; j < n; j++) {
        if (coef[j] != 0.0) {
            len++;
            ind[len] = (int)j + 1;
            val[len] = coef[j];
        }
    }
    glp_set_mat_row(lp, row, len, ind, val);
}

static int s_simplex(glp_prob *lp, char *err, size_t errlen, size_t level)
{
    glp_smcp parm;
    glp_init_smcp(&parm);
    parm.msg_lev = GLP_MSG_OFF;
    parm.presolve = GLP_OFF;
    int rc = glp_simplex(lp, &parm);
    if (rc != 0) {
        /* A singular warm-start basis: rebuild and try once more. */
        glp_std_basis(lp);
        rc = glp_simplex(lp, &parm);
    }
    if (rc != 0)
        return ts_err(err, errlen, TS_EMODEL, "GLPK simplex failed (code %d) at level %zu", rc, level);
    int st = glp_get_status(lp);
    if (st == GLP_OPT) return TS_OK;
    if (st == GLP_NOFEAS || st == GLP_INFEAS) return GP_INFEASIBLE;
    if (st == GLP_UNBND)
        return ts_err(err, errlen, TS_EINVAL, "priority level %zu is unbounded", level);
    return ts_err(err, errlen, TS_EMODEL, "GLPK ended with status %d at level %zu", st, level);
}

int gp_solve(const gp_problem *p, gp_solution *s, char *err, size_t errlen)
{
    int rc = s_check(p, err, errlen);
    if (rc) return rc;
    size_t n = p->nvars, m = p->ngoals;
    size_t ncols = n + 2 * m;
    int *ind = malloc((ncols + 1) * sizeof *ind);
    double *val = malloc((ncols + 1) * sizeof *val);
    double *zl = malloc((p->nlevels ? p->nlevels : 1) * sizeof *zl);
    glp_prob *lp = glp_create_prob();
    if (!ind || !val || !zl || !lp) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory building the goal programme");
        goto done;
    }
    glp_set_obj_dir(lp, GLP_MIN);
    glp_add_cols(lp, (int)ncols);
    for (size_t j = 0; j < n; j++)
        glp_set_col_bnds(lp, (int)j + 1, s_bound_type(p->lo[j], p->hi[j]),
                         isinf(p->lo[j]) ? 0.0 : p->lo[j], isinf(p->hi[j]) ? 0.0 : p->hi[j]);
    for (size_t c = n; c < ncols; c++)
        glp_set_col_bnds(lp, (int)c + 1, GLP_LO, 0.0, 0.0);

    int nrows = (int)(m + p->ncons);
    if (nrows > 0) glp_add_rows(lp, nrows);
    for (size_t i = 0; i < m; i++) {
        int row = (int)i + 1, len = 0;
        for (size_t j = 0; j < n; j++) {
            double a = p->ga[i * n + j];
            if (a != 0.0) { len++; ind[len] = (int)j + 1; val[len] = a; }
        }
        len++; ind[len] = (int)(n + i) + 1; val[len] = 1.0;       /* d- */
        len++; ind[len] = (int)(n + m + i) + 1; val[len] = -1.0;  /* d+ */
        glp_set_mat_row(lp, row, len, ind, val);
        glp_set_row_bnds(lp, row, GLP_FX, p->gb[i], p->gb[i]);
    }
    for (size_t k = 0; k < p->ncons; k++) {
        int row = (int)(m + k) + 1;
        s_set_xrow(lp, row, p->ca + k * n, n, ind, val);
        glp_set_row_bnds(lp, row, s_bound_type(p->clo[k], p->chi[k]),
                         isinf(p->clo[k]) ? 0.0 : p->clo[k], isinf(p->chi[k]) ? 0.0 : p->chi[k]);
    }

    /* Level 0: feasibility only (zero objective). */
    glp_std_basis(lp);
    rc = s_simplex(lp, err, errlen, 0);
    if (rc) goto done;

    for (size_t l = 0; l < p->nlevels; l++) {
        const double *wm = p->wm + l * m, *wp = p->wp + l * m;
        for (size_t c = 0; c < ncols; c++) glp_set_obj_coef(lp, (int)c + 1, 0.0);
        for (size_t i = 0; i < m; i++) {
            glp_set_obj_coef(lp, (int)(n + i) + 1, wm[i]);
            glp_set_obj_coef(lp, (int)(n + m + i) + 1, wp[i]);
        }
        rc = s_simplex(lp, err, errlen, l + 1);
        if (rc) goto done;
        double z = glp_get_obj_val(lp);
        if (z < 0) z = 0;
        zl[l] = z;
        /* Fix this level's achievement for the levels below it. */
        int row = glp_add_rows(lp, 1), len = 0;
        for (size_t i = 0; i < m; i++) {
            if (wm[i] != 0.0) { len++; ind[len] = (int)(n + i) + 1; val[len] = wm[i]; }
            if (wp[i] != 0.0) { len++; ind[len] = (int)(n + m + i) + 1; val[len] = wp[i]; }
        }
        glp_set_mat_row(lp, row, len, ind, val);
        glp_set_row_bnds(lp, row, GLP_UP, 0.0, z + GP_LEVEL_TOL * (1.0 + fabs(z)));
        glp_set_row_stat(lp, row, GLP_BS);
    }

    for (size_t j = 0; j < n; j++) {
        double x = glp_get_col_prim(lp, (int)j + 1);
        /* Clip round-off outside the bounds. */
        if (x < p->lo[j]) x = p->lo[j];
        if (x > p->hi[j]) x = p->hi[j];
        s->x[j] = x;
    }
    for (size_t i = 0; i < m; i++) {
        double dm = glp_get_col_prim(lp, (int)(n + i) + 1);
        double dp = glp_get_col_prim(lp, (int)(n + m + i) + 1);
        if (dm < 0) dm = 0;
        if (dp < 0) dp = 0;
        double both = dm < dp ? dm : dp;   /* d- * d+ = 0, see goalprog.h */
        s->dm[i] = dm - both;
        s->dp[i] = dp - both;
    }
    for (size_t l = 0; l < p->nlevels; l++) {
        double z = 0;
        for (size_t i = 0; i < m; i++)
            z += p->wm[l * m + i] * s->dm[i] + p->wp[l * m + i] * s->dp[i];
        if (s->z) s->z[l] = z;
    }
    rc = TS_OK;
done:
    if (lp) glp_delete_prob(lp);
    free(ind);
    free(val);
    free(zl);
    return rc;
}
