/* optview.c - tables and gnuplot bodies of optimize/explore answers from
 * their JSON form; see optview.h and core/optjson.h. */
#include "client/optview.h"

#include "base/err.h"
#include "core/optjson.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define S_COLW 12

static const cJSON *s_get(const cJSON *o, const char *k)
{
    return cJSON_GetObjectItemCaseSensitive(o, k);
}

static double s_numof(const cJSON *o, const char *k)
{
    const cJSON *v = s_get(o, k);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static const char *s_strof(const cJSON *o, const char *k)
{
    const cJSON *v = s_get(o, k);
    return cJSON_IsString(v) ? v->valuestring : "";
}

static double s_at(const cJSON *arr, int i)
{
    const cJSON *v = cJSON_GetArrayItem(arr, i);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* The format for a response's value: fixed (fmt) where it keeps its
 * digits, else %.6g - a sigma of 8e-202 printed as 0.00000, a mean of
 * 1e300 as 300 digits (cut to 63 in a cell). */
static const char *s_rfmt(double v, const char *fmt)
{
    return fabs(v) >= 1e9 || (v != 0 && fabs(v) < 1e-3) ? "%.6g" : fmt;
}

static void s_cell(FILE *out, double v, const char *fmt, int flag)
{
    char cell[64];
    if (isnan(v)) snprintf(cell, sizeof cell, "-");
    else snprintf(cell, sizeof cell, fabs(v) >= 1e9 ? "%.6g" : fmt, v);
    if (flag) strncat(cell, "*", sizeof cell - strlen(cell) - 1);
    fprintf(out, " %*s", S_COLW, cell);
}

/* A design variable's format: one decimal past 100, else three, and at
 * least as many as show 1 % of its range (a model's variable on 0..0.001
 * is not printed 0.000). */
static const char *s_var_format(const cJSON *v)
{
    static const char *const fmt[] = { "%.0f", "%.1f", "%.2f", "%.3f", "%.4f", "%.5f", "%.6f",
                                       "%.7f", "%.8f", "%.9f", "%.10f", "%.11f", "%.12f" };
    double hi = s_numof(v, "hi"), range = hi - s_numof(v, "lo");
    int d = fabs(hi) >= 100 ? 1 : 3;
    if (isfinite(range) && range > 0) {
        double need = ceil(-log10(0.01 * range));
        if (need > d)
            d = need > 12 ? 12 : (int)need;
    }
    return fmt[d];
}

/* Row `name` of array `key` (objects with "name"), field `field`. */
static double s_named(const cJSON *ans, const char *key, const char *name, const char *field)
{
    const cJSON *it;
    cJSON_ArrayForEach(it, s_get(ans, key))
        if (strcmp(s_strof(it, "name"), name) == 0) return s_numof(it, field);
    return NAN;
}

static int s_named_flag(const cJSON *ans, const char *key, const char *name, const char *field)
{
    const cJSON *it;
    cJSON_ArrayForEach(it, s_get(ans, key))
        if (strcmp(s_strof(it, "name"), name) == 0) return cJSON_IsTrue(s_get(it, field));
    return 0;
}

int optview_table(FILE *out, size_t n, const cJSON *const *answers, const char *const *labels)
{
    const cJSON **a = calloc(n ? n : 1, sizeof *a);
    if (!a) return TS_ENOMEM;
    for (size_t i = 0; i < n; i++)
        if (!(a[i] = optjson_item(answers[i], "cdsp"))) {
            free(a);
            return TS_EINVAL;
        }
    if (n == 0) {
        free(a);
        return TS_EINVAL;
    }
    fprintf(out, "%-26s", "");
    for (size_t i = 0; i < n; i++) fprintf(out, " %*s", S_COLW, labels ? labels[i] : "");
    fputc('\n', out);
    const cJSON *it;
    cJSON_ArrayForEach(it, s_get(a[0], "variables")) {
        const char *nm = s_strof(it, "name");
        fprintf(out, "%-26s", nm);
        for (size_t i = 0; i < n; i++)
            s_cell(out, s_named(a[i], "variables", nm, "value"), s_var_format(it), 0);
        fputc('\n', out);
    }
    cJSON_ArrayForEach(it, s_get(a[0], "responses")) {
        const char *nm = s_strof(it, "name");
        fprintf(out, "%-26s", nm);
        for (size_t i = 0; i < n; i++) {
            double v = s_named(a[i], "responses", nm, "value");
            s_cell(out, v, s_rfmt(v, "%.4f"), 0);
        }
        fputc('\n', out);
    }
    cJSON_ArrayForEach(it, s_get(a[0], "goals")) {
        const char *nm = s_strof(it, "name");
        char head[80];
        snprintf(head, sizeof head, "goal %s (%g/%g)", nm, s_numof(it, "target"), s_numof(it, "scale"));
        static const char *const f[3] = { "achievement", "d_minus", "d_plus" };
        static const char *const h[3] = { NULL, "  d-", "  d+" };
        for (int k = 0; k < 3; k++) {
            fprintf(out, "%-26s", k ? h[k] : head);
            for (size_t i = 0; i < n; i++) s_cell(out, s_named(a[i], "goals", nm, f[k]), "%.4f", 0);
            fputc('\n', out);
        }
    }
    int any = 0;
    cJSON_ArrayForEach(it, s_get(a[0], "constraints")) {
        const char *nm = s_strof(it, "name");
        char head[80];
        snprintf(head, sizeof head, "constraint %s%s", nm, cJSON_IsTrue(s_get(it, "enforced")) ? "" : " (monitored)");
        fprintf(out, "%-26s", head);
        for (size_t i = 0; i < n; i++) {
            int v = s_named_flag(a[i], "constraints", nm, "violated");
            any |= v;
            s_cell(out, s_named(a[i], "constraints", nm, "value"), "%.4f", v);
        }
        fputc('\n', out);
    }
    int maxl = 0;
    for (size_t i = 0; i < n; i++) {
        int L = cJSON_GetArraySize(s_get(a[i], "z"));
        if (L > maxl) maxl = L;
    }
    for (int l = 0; l < maxl; l++) {
        char head[32];
        snprintf(head, sizeof head, "Z priority %d", l + 1);
        fprintf(out, "%-26s", head);
        for (size_t i = 0; i < n; i++) s_cell(out, s_at(s_get(a[i], "z"), l), "%.5f", 0);
        fputc('\n', out);
    }
    for (int l = 0; l < maxl; l++) {
        char head[32];
        snprintf(head, sizeof head, "  goals at priority %d", l + 1);
        fprintf(out, "%-26s", head);
        for (size_t i = 0; i < n; i++) {
            char cell[64] = "";
            const cJSON *g, *lv = cJSON_GetArrayItem(s_get(a[i], "levels"), l);
            cJSON_ArrayForEach(g, lv) {
                if (cell[0]) strncat(cell, "+", sizeof cell - strlen(cell) - 1);
                strncat(cell, cJSON_IsString(g) ? g->valuestring : "?", sizeof cell - strlen(cell) - 1);
            }
            fprintf(out, " %*s", S_COLW, cell[0] ? cell : "-");
        }
        fputc('\n', out);
    }
    static const char *const cnt[2] = { "iterations", "evaluations" };
    static const char *const cnth[2] = { "iterations", "evaluations (L27 each)" };
    for (int k = 0; k < 2; k++) {
        fprintf(out, "%-26s", cnth[k]);
        for (size_t i = 0; i < n; i++) s_cell(out, s_numof(a[i], cnt[k]), "%.0f", 0);
        fputc('\n', out);
    }
    fprintf(out, "%-26s", "stopped");
    for (size_t i = 0; i < n; i++) {
        const char *r = s_strof(a[i], "stopped");
        fprintf(out, " %*s", S_COLW,
                strncmp(r, "step", 4) == 0 ? "step" : strncmp(r, "trust", 5) == 0 ? "box"
                : strncmp(r, "iteration", 9) == 0 ? "iterations" : r);
    }
    fputc('\n', out);
    if (any) fprintf(out, "* constraint violated (beyond the tolerance)\n");
    for (size_t i = 0; i < n; i++) {
        const cJSON *w = s_get(a[i], "warning");
        if (cJSON_IsString(w))
            fprintf(out, "Warning%s%s%s: %s.\n", n > 1 && labels ? " (" : "", n > 1 && labels ? labels[i] : "",
                    n > 1 && labels ? ")" : "", w->valuestring);
    }
    free(a);
    return TS_OK;
}

int optview_history(FILE *out, const cJSON *answer)
{
    const cJSON *a = optjson_item(answer, "cdsp");
    if (!a) return TS_EINVAL;
    const cJSON *it, *vars = s_get(a, "variables");
    int nv = cJSON_GetArraySize(vars), L = cJSON_GetArraySize(s_get(a, "z"));
    fprintf(out, "%5s %4s", "iter", "acc");
    cJSON_ArrayForEach(it, vars) fprintf(out, " %12s", s_strof(it, "name"));
    for (int l = 0; l < L; l++) fprintf(out, "  Z%-9d", l + 1);
    fprintf(out, " %10s %8s\n", "violation", "box");
    cJSON_ArrayForEach(it, s_get(a, "history")) {
        fprintf(out, "%5.0f %4s", s_numof(it, "iter"), cJSON_IsTrue(s_get(it, "accepted")) ? "yes" : "no");
        for (int j = 0; j < nv; j++) fprintf(out, " %12.4f", s_at(s_get(it, "x"), j));
        for (int l = 0; l < L; l++) fprintf(out, " %11.6f", s_at(s_get(it, "z"), l));
        /* box: the largest trust box (fraction of a range) that found this
         * trial; the start point was found with none, and shows "-" */
        double box = s_numof(it, "delta");
        fprintf(out, " %10.3g", s_numof(it, "violation"));
        if (isfinite(box) && box > 0) fprintf(out, " %8.4g\n", box);
        else fprintf(out, " %8s\n", "-");
    }
    return TS_OK;
}

int optview_points(FILE *out, const cJSON *answer)
{
    const cJSON *a = optjson_item(answer, "explore");
    if (!a) return TS_EINVAL;
    const cJSON *it, *fs = s_get(a, "factors"), *rs = s_get(a, "responses");
    int nf = cJSON_GetArraySize(fs), nr = cJSON_GetArraySize(rs);
    fprintf(out, "%6s", "point");
    cJSON_ArrayForEach(it, fs) fprintf(out, " %12s", s_strof(it, "name"));
    cJSON_ArrayForEach(it, rs) fprintf(out, " %14s", cJSON_IsString(it) ? it->valuestring : "?");
    fputc('\n', out);
    int i = 0, missing = 0, unbounded = 0;
    cJSON_ArrayForEach(it, s_get(a, "points")) {
        int miss = 0, unb = 0;
        fprintf(out, "%6d", ++i);
        for (int j = 0; j < nf; j++) fprintf(out, " %12.4f", s_at(s_get(it, "x"), j));
        for (int k = 0; k < nr; k++) {
            double v = s_at(s_get(it, "r"), k);
            if (isfinite(v)) {
                char c[32];
                snprintf(c, sizeof c, s_rfmt(v, "%.5f"), v);
                fprintf(out, " %14s", c);
            }
            else {
                const cJSON *w = cJSON_GetArrayItem(s_get(it, "why"), k);
                fprintf(out, " %14s", "-");
                if (cJSON_IsString(w) && strstr(w->valuestring, "unbounded"))
                    unb = 1;
                else
                    miss = 1;
            }
        }
        fputc('\n', out);
        missing += miss;
        unbounded += unb;
    }
    if (unbounded)
        fprintf(out, "Note: %d of %d points have an unbounded SN ratio (\"-\"): every value of the "
                     "output was on the target (the mean squared deviation is 0).\n",
                unbounded, i);
    if (missing)
        fprintf(out, "Note: %d of %d points lack a response (\"-\"): the rows of their L27 child "
                     "studies failed (tsimoa results ID --rows of a child gives the reasons).\n",
                missing, i);
    return TS_OK;
}

int optview_render(FILE *out, const cJSON *tables)
{
    const cJSON *c = optjson_item(tables, "cdsp");
    if (c) {
        const char *title = s_strof(tables, "title");
        fprintf(out, "Compromise DSP %s: design variables, goals (achievement, d-, d+), constraints, "
                     "deviation function\n", title);
        const cJSON *one[1] = { c };
        const char *lab[1] = { "answer" };
        optview_table(out, 1, one, lab);
        fprintf(out, "\nIteration history (every trial; accepted ones are the iterates)\n");
        return optview_history(out, c);
    }
    const cJSON *e = optjson_item(tables, "explore");
    if (e) {
        fprintf(out, "Exploration %s: %d points\n", s_strof(tables, "title"),
                cJSON_GetArraySize(s_get(e, "points")));
        return optview_points(out, e);
    }
    return TS_EINVAL;
}

static int s_index(const cJSON *arr, const char *name, int objects)
{
    int i = 0;
    const cJSON *it;
    cJSON_ArrayForEach(it, arr) {
        const char *n = objects ? s_strof(it, "name") : (cJSON_IsString(it) ? it->valuestring : "");
        if (strcmp(n, name) == 0) return i;
        i++;
    }
    return -1;
}

static void s_names(const cJSON *arr, int objects, char *buf, size_t len)
{
    buf[0] = 0;
    const cJSON *it;
    cJSON_ArrayForEach(it, arr) {
        size_t l = strlen(buf);
        snprintf(buf + l, len - l, "%s%s", l ? ", " : "",
                 objects ? s_strof(it, "name") : (cJSON_IsString(it) ? it->valuestring : "?"));
    }
}

int optview_contour_gnuplot(FILE *script, const cJSON *answer, const char *resp, const char *fx,
                            const char *fy, const char *title, char *err, size_t errlen)
{
    const cJSON *a = optjson_item(answer, "explore");
    if (!a)
        return ts_err(err, errlen, TS_EINVAL, "contours need an exploration (a study of kind explore)");
    const cJSON *fs = s_get(a, "factors"), *rs = s_get(a, "responses"), *pts = s_get(a, "points");
    char names[512];
    int ix = s_index(fs, fx ? fx : "", 1), iy = s_index(fs, fy ? fy : "", 1), ir = s_index(rs, resp ? resp : "", 0);
    if (ix < 0 || iy < 0 || ix == iy) {
        s_names(fs, 1, names, sizeof names);
        return ts_err(err, errlen, TS_EINVAL, "--x and --y must name two different factors of the exploration (%s)", names);
    }
    if (ir < 0) {
        s_names(rs, 0, names, sizeof names);
        return ts_err(err, errlen, TS_EINVAL, "the exploration has no response '%s' (it has: %s)", resp ? resp : "", names);
    }
    if (strcmp(s_strof(a, "method"), "grid") != 0)
        return ts_err(err, errlen, TS_EINVAL, "contours need an exploration on a grid (\"method\": \"grid\")");
    int nf = cJSON_GetArraySize(fs);
    for (int j = 0; j < nf; j++) {
        const cJSON *f = cJSON_GetArrayItem(fs, j);
        if (j != ix && j != iy && s_numof(f, "count") != 1)
            return ts_err(err, errlen, TS_EINVAL, "factor %s varies too; contours need it fixed (count 1)",
                          s_strof(f, "name"));
    }
    const cJSON *f1 = cJSON_GetArrayItem(fs, ix), *f2 = cJSON_GetArrayItem(fs, iy);
    int nx = (int)s_numof(f1, "count"), ny = (int)s_numof(f2, "count");
    if (nx < 2 || ny < 2 || cJSON_GetArraySize(pts) != nx * ny)
        return ts_err(err, errlen, TS_EINVAL, "the exploration has %d points, not a %d x %d grid",
                      cJSON_GetArraySize(pts), nx, ny);
    int have = 0;
    const cJSON *q;
    cJSON_ArrayForEach(q, pts) have += isfinite(s_at(s_get(q, "r"), ir)) != 0;
    if (!have)
        return ts_err(err, errlen, TS_EINVAL, "no point of the exploration has a value of %s: the "
                      "rows of its child studies failed", resp);
    /* Grid order: the first factor slowest. Scan lines along the later of
     * the two factors, one block per value of the earlier one. */
    fprintf(script, "$grid << EOD\n");
    int i = 0, per = ix < iy ? ny : nx;
    const cJSON *p;
    cJSON_ArrayForEach(p, pts) {
        fprintf(script, "%.10g %.10g %.10g\n", s_at(s_get(p, "x"), ix), s_at(s_get(p, "x"), iy),
                s_at(s_get(p, "r"), ir));
        if (++i % per == 0) fprintf(script, "\n");
    }
    fprintf(script, "EOD\n");
    fprintf(script, "set termoption noenhanced\nset title '%s'\n", title ? title : resp);
    fprintf(script, "set xlabel '%s'\nset ylabel '%s'\n", fx, fy);
    fprintf(script, "set xrange [%g:%g]\nset yrange [%g:%g]\n", s_numof(f1, "lo"), s_numof(f1, "hi"),
            s_numof(f2, "lo"), s_numof(f2, "hi"));
    /* the contour lines carry their level as boxed labels (gnuplot's
     * cntrlabel: the 5th point of each line, then every 20th) */
    fprintf(script,
            "set key off\nset palette rgb 33,13,10\nset pm3d map interpolate 4,4\n"
            "set contour base\nset cntrparam levels 10\n"
            "set cntrlabel onecolor format '%%.4g' font ',8' start 5 interval 20\n"
            "splot $grid using 1:2:3 with pm3d notitle, "
            "$grid using 1:2:3 with lines nosurface lc 'black' notitle, "
            "$grid using 1:2:3 with labels boxed nosurface notitle\n");
    return TS_OK;
}

int optview_convergence_gnuplot(FILE *script, size_t n, const cJSON *const *answers,
                                const char *const *labels, char *err, size_t errlen)
{
    const cJSON **a = calloc(n ? n : 1, sizeof *a);
    if (!a) return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    for (size_t i = 0; i < n; i++)
        if (!(a[i] = optjson_item(answers[i], "cdsp"))) {
            free(a);
            return ts_err(err, errlen, TS_EINVAL, "convergence plots need a compromise DSP (a study of kind optimize)");
        }
    if (n == 0) {
        free(a);
        return ts_err(err, errlen, TS_EINVAL, "no answers to plot");
    }
    int L = 0;
    for (size_t i = 0; i < n; i++) {
        int l = cJSON_GetArraySize(s_get(a[i], "z"));
        if (l > L) L = l;
    }
    const cJSON *vars = s_get(a[0], "variables");
    int nv = cJSON_GetArraySize(vars);
    double last = 0;
    for (size_t i = 0; i < n; i++) {
        fprintf(script, "$run%zu << EOD\n", i);
        const cJSON *h;
        cJSON_ArrayForEach(h, s_get(a[i], "history")) {
            if (!cJSON_IsTrue(s_get(h, "accepted"))) continue;
            if (s_numof(h, "iter") > last) last = s_numof(h, "iter");
            fprintf(script, "%.0f", s_numof(h, "iter"));
            for (int l = 0; l < L; l++) {
                double z = s_at(s_get(h, "z"), l);
                if (isnan(z)) fprintf(script, " NaN");
                else fprintf(script, " %.10g", z);
            }
            for (int j = 0; j < nv; j++) fprintf(script, " %.10g", s_at(s_get(h, "x"), j));
            fprintf(script, "\n");
        }
        fprintf(script, "EOD\n");
    }
    int panels = L + nv, cols = panels > 4 ? 3 : 2, rows = (panels + cols - 1) / cols;
    fprintf(script, "set termoption noenhanced\nset multiplot layout %d,%d title 'Convergence'\n", rows, cols);
    fprintf(script, "set xlabel 'iteration'\nset key top right font ',8'\nset grid\n");
    /* iterations are whole: a short solve's axis (0..3) would be
     * autoscaled in halves, 0.5 and 1.5 being no iteration */
    if (last <= 10) fprintf(script, "set xtics 1\n");
    for (int c = 0; c < panels; c++) {
        if (c < L) fprintf(script, "set title 'deviation function, priority %d'\nset yrange [*:*]\n", c + 1);
        else {
            const cJSON *v = cJSON_GetArrayItem(vars, c - L);
            fprintf(script, "set title '%s'\nset yrange [%g:%g]\n", s_strof(v, "name"), s_numof(v, "lo"),
                    s_numof(v, "hi"));
        }
        fprintf(script, "plot ");
        for (size_t i = 0; i < n; i++)
            fprintf(script, "%s$run%zu using 1:%d with linespoints title '%s'", i ? ", " : "", i, c + 2,
                    labels ? labels[i] : "");
        fprintf(script, "\n");
    }
    fprintf(script, "unset multiplot\n");
    free(a);
    return TS_OK;
}
