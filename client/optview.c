/* optview.c - tables and gnuplot bodies for optimize/explore answers; see
 * optview.h. */
#include "client/optview.h"

#include "core/err.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define S_COLW 12

static void s_row(FILE *out, const char *name, size_t n, const double *v, const int *flag,
                  const char *fmt)
{
    fprintf(out, "%-24s", name);
    for (size_t i = 0; i < n; i++) {
        char cell[64];
        if (isnan(v[i])) snprintf(cell, sizeof cell, "-");
        else snprintf(cell, sizeof cell, fmt, v[i]);
        if (flag && flag[i]) strncat(cell, "*", sizeof cell - strlen(cell) - 1);
        fprintf(out, " %*s", S_COLW, cell);
    }
    fputc('\n', out);
}

static const char *s_which(int w)
{
    return w == CDSP_DMINUS ? "-" : w == CDSP_DPLUS ? "+" : "-+";
}

void optview_table(FILE *out, size_t n, const optspec_t *const *specs,
                   const cdsp_result *const *res, const char *const *labels)
{
    if (n == 0) return;
    const cdsp_problem *p0 = optspec_cdsp(specs[0]);
    double *v = calloc(n, sizeof *v);
    int *flag = calloc(n, sizeof *flag);
    if (!v || !flag) {
        free(v);
        free(flag);
        return;
    }
    fprintf(out, "%-24s", "");
    for (size_t i = 0; i < n; i++) fprintf(out, " %*s", S_COLW, labels[i]);
    fputc('\n', out);
    for (size_t j = 0; j < p0->nvars; j++) {
        for (size_t i = 0; i < n; i++) v[i] = res[i]->x[j];
        s_row(out, p0->vars[j].name, n, v, NULL, fabs(p0->vars[j].hi) >= 100 ? "%.1f" : "%.3f");
    }
    for (size_t k = 0; k < p0->nresp; k++) {
        for (size_t i = 0; i < n; i++) v[i] = res[i]->r[k];
        s_row(out, optspec_response_name(specs[0], k), n, v, NULL, "%.4f");
    }
    for (size_t g = 0; g < p0->ngoals; g++) {
        char name[80];
        const cdsp_goal *q = &p0->goals[g];
        double sc = q->scale > 0 ? q->scale : q->target != 0 ? fabs(q->target) : 1.0;
        snprintf(name, sizeof name, "goal %s (%g/%g)", q->name, q->target, sc);
        for (size_t i = 0; i < n; i++) v[i] = res[i]->r[q->resp] / sc;
        s_row(out, name, n, v, NULL, "%.4f");
        snprintf(name, sizeof name, "  d-");
        for (size_t i = 0; i < n; i++) v[i] = res[i]->dm[g];
        s_row(out, name, n, v, NULL, "%.4f");
        snprintf(name, sizeof name, "  d+");
        for (size_t i = 0; i < n; i++) v[i] = res[i]->dp[g];
        s_row(out, name, n, v, NULL, "%.4f");
    }
    int any = 0;
    for (size_t c = 0; c < p0->ncons; c++) {
        char name[80];
        const cdsp_con *k = &p0->cons[c];
        snprintf(name, sizeof name, "constraint %s", k->name);
        for (size_t i = 0; i < n; i++) {
            v[i] = res[i]->con[c];
            flag[i] = res[i]->violated[c];
            any |= flag[i];
        }
        s_row(out, name, n, v, flag, "%.4f");
        memset(flag, 0, n * sizeof *flag);
    }
    size_t maxl = 0;
    for (size_t i = 0; i < n; i++) {
        size_t L = optspec_cdsp(specs[i])->nlevels;
        if (L > maxl) maxl = L;
    }
    for (size_t l = 0; l < maxl; l++) {
        char name[32];
        snprintf(name, sizeof name, "Z priority %zu", l + 1);
        for (size_t i = 0; i < n; i++)
            v[i] = l < optspec_cdsp(specs[i])->nlevels ? res[i]->z[l] : NAN;
        s_row(out, name, n, v, NULL, "%.5f");
    }
    fprintf(out, "%-24s", "  levels");
    for (size_t i = 0; i < n; i++) {
        const cdsp_problem *p = optspec_cdsp(specs[i]);
        char cell[128] = "";
        for (size_t l = 0; l < p->nlevels; l++) {
            const cdsp_term *t = &p->levels[l].terms[0];
            char w[40];
            snprintf(w, sizeof w, "%s%s%s", l ? "," : "", p->goals[t->goal].name,
                     t->which == CDSP_DBOTH ? "" : s_which(t->which));
            strncat(cell, w, sizeof cell - strlen(cell) - 1);
        }
        fprintf(out, " %*s", S_COLW, cell);
    }
    fputc('\n', out);
    for (size_t i = 0; i < n; i++) v[i] = res[i]->iterations;
    s_row(out, "iterations", n, v, NULL, "%.0f");
    for (size_t i = 0; i < n; i++) v[i] = (double)res[i]->evaluations;
    s_row(out, "evaluations (L27 each)", n, v, NULL, "%.0f");
    fprintf(out, "%-24s", "stopped");
    for (size_t i = 0; i < n; i++) {
        const char *r = res[i]->reason == CDSP_DONE_STEP ? "step" : res[i]->reason == CDSP_DONE_DELTA ? "box"
                        : res[i]->reason == CDSP_DONE_ITER ? "iterations" : cdsp_reason_name(res[i]->reason);
        fprintf(out, " %*s", S_COLW, r);
    }
    fputc('\n', out);
    if (any) fprintf(out, "* constraint violated (beyond the tolerance)\n");
    free(v);
    free(flag);
}

void optview_history(FILE *out, const optspec_t *spec, const cdsp_result *res)
{
    const cdsp_problem *p = optspec_cdsp(spec);
    fprintf(out, "%5s %4s", "iter", "acc");
    for (size_t j = 0; j < p->nvars; j++) fprintf(out, " %12s", p->vars[j].name);
    for (size_t l = 0; l < p->nlevels; l++) fprintf(out, "  Z%-9zu", l + 1);
    fprintf(out, " %10s %8s\n", "violation", "box");
    for (size_t t = 0; t < res->ntrials; t++) {
        const cdsp_trial *tr = &res->trials[t];
        fprintf(out, "%5d %4s", tr->iter, tr->accepted ? "yes" : "no");
        for (size_t j = 0; j < p->nvars; j++) fprintf(out, " %12.4f", tr->x[j]);
        for (size_t l = 0; l < p->nlevels; l++) fprintf(out, " %11.6f", tr->z[l]);
        fprintf(out, " %10.3g %8.4g\n", tr->violation, tr->delta);
    }
}

int optview_contour_gnuplot(FILE *script, const optspec_t *spec, size_t n, const double *x,
                            const double *r, size_t resp, size_t fx, size_t fy, const char *title,
                            char *err, size_t errlen)
{
    const explore_plan *pl = optspec_explore(spec);
    if (!pl || pl->method != EXPLORE_GRID)
        return ts_err(err, errlen, TS_EINVAL, "contours need an exploration on a grid (\"method\": \"grid\")");
    if (fx >= pl->nfactors || fy >= pl->nfactors || fx == fy)
        return ts_err(err, errlen, TS_EINVAL, "--x and --y must name two different factors of the exploration");
    if (resp >= optspec_outer(spec)->nresp)
        return ts_err(err, errlen, TS_EINVAL, "no such response");
    for (size_t j = 0; j < pl->nfactors; j++)
        if (j != fx && j != fy && pl->factors[j].count != 1)
            return ts_err(err, errlen, TS_EINVAL, "factor %s varies too; contours need it fixed (count 1)",
                          pl->factors[j].name);
    if (n != explore_count(pl))
        return ts_err(err, errlen, TS_EINVAL, "the exploration has %zu of %zu points", n, explore_count(pl));
    size_t m = optspec_outer(spec)->nresp, k = pl->nfactors;
    int nx = pl->factors[fx].count, ny = pl->factors[fy].count;
    fprintf(script, "$grid << EOD\n");
    /* Scan lines along y, one block per x value (pm3d's layout). */
    for (int ix = 0; ix < nx; ix++) {
        for (int iy = 0; iy < ny; iy++) {
            for (size_t i = 0; i < n; i++) {
                double vx = pl->factors[fx].lo + (nx > 1 ? (pl->factors[fx].hi - pl->factors[fx].lo) * ix / (nx - 1) : 0);
                double vy = pl->factors[fy].lo + (ny > 1 ? (pl->factors[fy].hi - pl->factors[fy].lo) * iy / (ny - 1) : 0);
                if (fabs(x[i * k + fx] - vx) <= 1e-9 * (1 + fabs(vx)) && fabs(x[i * k + fy] - vy) <= 1e-9 * (1 + fabs(vy))) {
                    fprintf(script, "%.10g %.10g %.10g\n", x[i * k + fx], x[i * k + fy], r[i * m + resp]);
                    break;
                }
            }
        }
        fprintf(script, "\n");
    }
    fprintf(script, "EOD\n");
    fprintf(script, "set termoption noenhanced\nset title '%s'\n", title ? title : optspec_response_name(spec, resp));
    fprintf(script, "set xlabel '%s'\nset ylabel '%s'\n", pl->factors[fx].name, pl->factors[fy].name);
    fprintf(script, "set xrange [%g:%g]\nset yrange [%g:%g]\n", pl->factors[fx].lo, pl->factors[fx].hi,
            pl->factors[fy].lo, pl->factors[fy].hi);
    fprintf(script,
            "set key off\nset palette rgb 33,13,10\nset pm3d map interpolate 4,4\n"
            "set contour base\nset cntrparam levels 10\nset cntrlabel onecolor\n"
            "splot $grid using 1:2:3 with pm3d notitle, $grid using 1:2:3 with lines nosurface lc 'black' notitle\n");
    return TS_OK;
}

void optview_convergence_gnuplot(FILE *script, size_t n, const optspec_t *const *specs,
                                 const cdsp_result *const *res, const char *const *labels)
{
    if (n == 0) return;
    const cdsp_problem *p0 = optspec_cdsp(specs[0]);
    size_t L = 0;
    for (size_t i = 0; i < n; i++)
        if (optspec_cdsp(specs[i])->nlevels > L) L = optspec_cdsp(specs[i])->nlevels;
    for (size_t i = 0; i < n; i++) {
        const cdsp_problem *p = optspec_cdsp(specs[i]);
        fprintf(script, "$run%zu << EOD\n", i);
        for (size_t t = 0; t < res[i]->ntrials; t++) {
            const cdsp_trial *tr = &res[i]->trials[t];
            if (!tr->accepted) continue;
            fprintf(script, "%d", tr->iter);
            for (size_t l = 0; l < L; l++) fprintf(script, " %.10g", l < p->nlevels ? tr->z[l] : NAN);
            for (size_t j = 0; j < p->nvars; j++) fprintf(script, " %.10g", tr->x[j]);
            fprintf(script, "\n");
        }
        fprintf(script, "EOD\n");
    }
    size_t panels = L + p0->nvars;
    int cols = panels > 4 ? 3 : 2, rows = (int)((panels + (size_t)cols - 1) / (size_t)cols);
    fprintf(script, "set termoption noenhanced\nset multiplot layout %d,%d title 'Convergence'\n", rows, cols);
    fprintf(script, "set xlabel 'iteration'\nset key top right font ',8'\nset grid\n");
    for (size_t c = 0; c < panels; c++) {
        if (c < L) fprintf(script, "set title 'deviation function, priority %zu'\nset yrange [*:*]\n", c + 1);
        else {
            const cdsp_var *v = &p0->vars[c - L];
            fprintf(script, "set title '%s'\nset yrange [%g:%g]\n", v->name, v->lo, v->hi);
        }
        fprintf(script, "plot ");
        for (size_t i = 0; i < n; i++)
            fprintf(script, "%s$run%zu using 1:%zu with linespoints title '%s'", i ? ", " : "", i, c + 2,
                    labels[i]);
        fprintf(script, "\n");
    }
    fprintf(script, "unset multiplot\n");
}
