/* cmd_plot.c - `tsimoa plot ID KIND -o FILE.png|.svg|.pdf` (footprint,
 * scatter, histogram, main effects, contour, convergence, Pareto,
 * residuals, interaction): fetch a study's rows and report from the
 * broker and draw them with gnuplot (client/plot.h).
 *
 * Each kind is one entry of s_kinds: a flag, whether it takes an argument,
 * and a function from the study's rows to a figure. More kinds (contour,
 * convergence) are added there. */
#include "client/cli_args.h"
#include "client/commands.h"
#include "client/optview.h"
#include "client/plot.h"
#include "client/plot_effects.h"
#include "client/plot_stats.h"
#include "client/rpc.h"
#include "base/err.h"
#include "model/model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_LEVELS 9

typedef int (*s_draw_fn)(const proto_msg *res, const char *arg, const char *arg2,
                         const char *out, const char *title, int bins, char *err,
                         size_t errlen);

/* --x and --y of --contour */
static const char *s_xfactor, *s_yfactor;

static int s_out_column(const proto_rows *r, const char *name, char *err, size_t errlen)
{
    for (size_t j = 0; j < r->nout; j++)
        if (strcmp(r->out_names[j], name) == 0)
            return (int)j;
    char names[1024] = "";
    size_t len = 0;
    for (size_t j = 0; j < r->nout && len + 2 < sizeof names; j++)
        len += (size_t)snprintf(names + len, sizeof names - len, "%s%s", j ? ", " : "",
                                r->out_names[j]);
    ts_err(err, errlen, TS_EINVAL, "the study has no output '%s' (it has: %s)", name,
           r->nout ? names : "no outputs stored yet");
    return -1;
}

/* Column j of the outputs, NaN for failed rows, in a new array. A row of
 * one of the model's other outcomes (LifeSat's skipped_out) has a result,
 * as in the report's statistics, and is drawn. */
static double *s_column(const proto_rows *r, int j)
{
    double *x = malloc((r->n ? r->n : 1) * sizeof *x);
    for (size_t i = 0; x && i < r->n; i++)
        x[i] = (r->status && r->status[i] && model_status_is_failure(r->status[i]))
                   ? NAN
                   : r->out[i * r->nout + (size_t)j];
    return x;
}

/* The section of kind `kind` in the study's report, or NULL. */
static const cJSON *s_section(const cJSON *tables, const char *kind)
{
    const cJSON *x;
    cJSON_ArrayForEach(x, cJSON_GetObjectItemCaseSensitive(tables, "sections")) {
        const cJSON *k = cJSON_GetObjectItemCaseSensitive(x, "kind");
        if (cJSON_IsString(k) && strcmp(k->valuestring, kind) == 0)
            return x;
    }
    return NULL;
}

static double s_num(const cJSON *o, const char *k)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, k);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* The study's own bounds and targets on outputs x and y from its report
 * (the "reliability" section's requirements or area, the "miss" section's
 * targets, the footprint's target); NaN where it has none. */
static void s_study_bounds(const cJSON *tables, const char *x, const char *y, plot_bounds *b)
{
    const cJSON *rel = s_section(tables, "reliability"), *miss = s_section(tables, "miss");
    const cJSON *fp = s_section(tables, "footprint"), *it;
    b->xmin = b->xmax = b->ymin = b->ymax = b->tx = b->ty = NAN;
    const cJSON *area = cJSON_GetObjectItemCaseSensitive(rel, "area");
    if (area && strcmp(x, "longitude") == 0 && strcmp(y, "latitude") == 0) {
        b->xmin = s_num(area, "lon_min");
        b->xmax = s_num(area, "lon_max");
        b->ymin = s_num(area, "lat_min");
        b->ymax = s_num(area, "lat_max");
    }
    cJSON_ArrayForEach(it, cJSON_GetObjectItemCaseSensitive(rel, "requirements")) {
        const cJSON *o = cJSON_GetObjectItemCaseSensitive(it, "output");
        if (!cJSON_IsString(o))
            continue;
        if (strcmp(o->valuestring, x) == 0) {
            b->xmin = s_num(it, "min");
            b->xmax = s_num(it, "max");
        }
        if (strcmp(o->valuestring, y) == 0) {
            b->ymin = s_num(it, "min");
            b->ymax = s_num(it, "max");
        }
    }
    cJSON_ArrayForEach(it, cJSON_GetObjectItemCaseSensitive(miss, "targets")) {
        const cJSON *o = cJSON_GetObjectItemCaseSensitive(it, "output");
        if (!cJSON_IsString(o))
            continue;
        if (strcmp(o->valuestring, x) == 0)
            b->tx = s_num(it, "target");
        if (strcmp(o->valuestring, y) == 0)
            b->ty = s_num(it, "target");
    }
    if (fp && strcmp(x, "longitude") == 0 && strcmp(y, "latitude") == 0) {
        b->tx = s_num(fp, "target_lon");
        b->ty = s_num(fp, "target_lat");
    }
}

static int s_footprint(const proto_msg *res, const char *arg, const char *arg2, const char *out,
                       const char *title, int bins, char *err, size_t errlen)
{
    (void)arg;
    (void)arg2;
    (void)bins;
    const proto_rows *r = &res->rows;
    int jl = s_out_column(r, "latitude", err, errlen), jo = -1;
    if (jl >= 0)
        jo = s_out_column(r, "longitude", err, errlen);
    if (jl < 0 || jo < 0) {
        /* a model that does not land (any model of the model path) */
        size_t l = strlen(err);
        if (r->nout && l < errlen)
            snprintf(err + l, errlen - l, ": --footprint draws the outputs latitude and longitude "
                     "of a landing model (lifesat, lifesat_edl); for two outputs of this one use "
                     "--scatter X Y");
        return TS_EINVAL;
    }
    double *lat = s_column(r, jl), *lon = s_column(r, jo);
    plot_area a;
    plot_bounds b;
    /* the study's own box and target; the report's while it has no tables */
    plot_area_default(&a);
    s_study_bounds(res->tables, "longitude", "latitude", &b);
    if (isfinite(b.xmin) && isfinite(b.xmax) && isfinite(b.ymin) && isfinite(b.ymax)) {
        a.lon_min = b.xmin;
        a.lon_max = b.xmax;
        a.lat_min = b.ymin;
        a.lat_max = b.ymax;
    }
    if (isfinite(b.tx) && isfinite(b.ty)) {
        a.target_lon = b.tx;
        a.target_lat = b.ty;
    }
    int rc = (lat && lon) ? plot_footprint_density(out, title, lat, lon, r->n, a.lat_min, a.lat_max,
                                                   a.lon_min, a.lon_max, a.target_lat, a.target_lon,
                                                   err, errlen)
                          : ts_err(err, errlen, TS_ENOMEM, "out of memory");
    free(lat);
    free(lon);
    return rc;
}

/* Any two outputs of any model, with the study's bounds and targets on them. */
static int s_scatter(const proto_msg *res, const char *arg, const char *arg2, const char *out,
                     const char *title, int bins, char *err, size_t errlen)
{
    (void)bins;
    const proto_rows *r = &res->rows;
    int jx = s_out_column(r, arg, err, errlen);
    if (jx < 0)
        return TS_EINVAL;
    int jy = s_out_column(r, arg2, err, errlen);
    if (jy < 0)
        return TS_EINVAL;
    double *x = s_column(r, jx), *y = s_column(r, jy);
    plot_bounds b;
    s_study_bounds(res->tables, arg, arg2, &b);
    int rc = (x && y) ? plot_scatter(out, title, arg, arg2, x, y, r->n, &b, err, errlen)
                      : ts_err(err, errlen, TS_ENOMEM, "out of memory");
    free(x);
    free(y);
    return rc;
}

static int s_histogram(const proto_msg *res, const char *arg, const char *arg2, const char *out, const char *title,
                       int bins, char *err, size_t errlen)
{
    (void)arg2;
    const proto_rows *r = &res->rows;
    int j = s_out_column(r, arg, err, errlen);
    if (j < 0)
        return TS_EINVAL;
    double *x = s_column(r, j);
    if (!x)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    /* the output's unit from the study's model, when this client knows it */
    char label[200];
    const model_t *m = model_find(res->info.model);
    const char *unit = NULL;
    for (size_t o = 0; m && o < m->noutputs; o++)
        if (strcmp(m->outputs[o].name, arg) == 0 && m->outputs[o].unit && *m->outputs[o].unit)
            unit = m->outputs[o].unit;
    if (unit)
        snprintf(label, sizeof label, "%s (%s)", arg, unit);
    else
        snprintf(label, sizeof label, "%s", arg);
    int rc = plot_histogram(out, title, label, x, r->n, bins, err, errlen);
    free(x);
    return rc;
}

/* Main effects: a robust study's mean, sigma and SN ratios over the
 * inner array (its report's response tables); an array study's factors
 * in the study's order with level codes and values (its report's ANOVA)
 * and the response's level means from the rows; any other study's inputs
 * that take 2 to MAX_LEVELS values. */
static int s_main_effects(const proto_msg *res, const char *arg, const char *arg2, const char *out,
                          const char *title, int bins, char *err, size_t errlen)
{
    (void)arg2;
    (void)bins;
    const proto_rows *r = &res->rows;
    int found = 0, rc = plot_effects_robust(res->tables, arg, out, title, &found, err, errlen);
    if (found)
        return rc;
    int j = s_out_column(r, arg, err, errlen);
    if (j < 0)
        return TS_EINVAL;
    if (r->nin == 0)
        return ts_err(err, errlen, TS_EINVAL, "the broker sent no inputs with the rows");
    double *y = s_column(r, j);
    plot_factor *fac = calloc(r->nin, sizeof *fac);
    double *lev = calloc(r->nin * MAX_LEVELS * 2, sizeof *lev);
    size_t nf = 0;
    double gsum = 0;
    size_t gn = 0;

    if (!y || !fac || !lev) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto done;
    }
    for (size_t i = 0; i < r->n; i++)
        if (isfinite(y[i])) {
            gsum += y[i];
            gn++;
        }
    nf = plot_effects_design(res->tables, r, y, fac, lev, lev + r->nin * MAX_LEVELS, r->nin,
                             MAX_LEVELS);
    for (size_t c = 0; nf == 0 && c < r->nin; c++) {
        double *levels = lev + c * MAX_LEVELS * 2, *means = levels + MAX_LEVELS;
        int nl = plot_level_means(r->in + c, r->nin, y, 1, r->n, MAX_LEVELS, levels, means);
        if (nl <= 0)
            continue; /* constant, absent, or continuous (not a factor) */
        fac[c].name = r->in_names[c];
        fac[c].nlevels = (size_t)nl;
        fac[c].level = levels;
        fac[c].mean = means;
    }
    if (nf == 0) /* the fallback filled fac[c] for factor columns c: close the gaps */
        for (size_t c = 0; c < r->nin; c++)
            if (fac[c].nlevels)
                fac[nf++] = fac[c];
    if (gn == 0) {
        rc = ts_err(err, errlen, TS_EINVAL, "no row of the study has a value of %s", arg);
        goto done;
    }
    rc = plot_main_effects(out, title, arg, fac, nf, gsum / (double)gn, err, errlen);
done:
    free(y);
    free(fac);
    free(lev);
    return rc;
}

/* Contours of an exploration (Figs. 5.3-5.4): RESPONSE is one of the
 * exploration's responses (e.g. sigma_latitude, sn_latitude). */
static int s_contour(const proto_msg *res, const char *arg, const char *arg2, const char *out, const char *title,
                     int bins, char *err, size_t errlen)
{
    (void)arg2;
    (void)bins;
    if (!s_xfactor || !s_yfactor)
        return ts_err(err, errlen, TS_EINVAL, "--contour needs --x FACTOR and --y FACTOR "
                                              "(e.g. --x velocity --y flight_path)");
    plot_t *p = plot_new(out, 0, 0, err, errlen);
    if (!p)
        return TS_EINVAL;
    char t[300];
    snprintf(t, sizeof t, "%s: %s", title, arg);
    int rc = optview_contour_gnuplot(plot_script(p), res->tables, arg, s_xfactor, s_yfactor, t, err,
                                     errlen);
    if (rc) {
        plot_abort(&p);
        return rc;
    }
    return plot_finish(&p, err, errlen);
}

/* Convergence of a compromise DSP (Figs. 5.5-5.6). */
static int s_convergence(const proto_msg *res, const char *arg, const char *arg2, const char *out, const char *title,
                         int bins, char *err, size_t errlen)
{
    (void)arg2;
    (void)arg;
    (void)bins;
    plot_t *p = plot_new(out, 1200, 800, err, errlen);
    if (!p)
        return TS_EINVAL;
    const cJSON *one[1] = { res->tables };
    const char *lab[1] = { title };
    int rc = optview_convergence_gnuplot(plot_script(p), 1, one, lab, err, errlen);
    if (rc) {
        plot_abort(&p);
        return rc;
    }
    return plot_finish(&p, err, errlen);
}

/* Pareto chart of the ANOVA contributions of RESPONSE (the report's). */
static int s_pareto(const proto_msg *res, const char *arg, const char *arg2, const char *out,
                    const char *title, int bins, char *err, size_t errlen)
{
    const cJSON *x, *an = NULL, *f;
    const char *names[130];
    double pct[130];
    size_t n = 0;
    char t[300];
    (void)arg2;
    (void)bins;
    cJSON_ArrayForEach(x, cJSON_GetObjectItemCaseSensitive(res->tables, "sections")) {
        const cJSON *k = cJSON_GetObjectItemCaseSensitive(x, "kind");
        const cJSON *rr = cJSON_GetObjectItemCaseSensitive(x, "response");
        if (cJSON_IsString(k) && strcmp(k->valuestring, "anova") == 0 && cJSON_IsString(rr) &&
            strcmp(rr->valuestring, arg) == 0)
            an = x;
    }
    if (!an) {
        /* the report says why when it could not make that ANOVA */
        char head[160];
        snprintf(head, sizeof head, "ANOVA of %s ", arg);
        cJSON_ArrayForEach(x, cJSON_GetObjectItemCaseSensitive(res->tables, "notes"))
            if (cJSON_IsString(x) && strncmp(x->valuestring, head, strlen(head)) == 0)
                return ts_err(err, errlen, TS_EINVAL, "the study's report has no ANOVA of '%s': %s",
                              arg, x->valuestring);
        return ts_err(err, errlen, TS_EINVAL, "the study's report has no ANOVA of '%s' (an oa "
                      "study analyses every response, or the one analysis.anova names)", arg);
    }
    cJSON_ArrayForEach(f, cJSON_GetObjectItemCaseSensitive(an, "factors")) {
        if (n + 1 >= sizeof pct / sizeof pct[0] || cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(f, "pooled")))
            continue;
        names[n] = cJSON_GetObjectItemCaseSensitive(f, "name")->valuestring;
        pct[n++] = s_num(f, "pct");
    }
    names[n] = "error";
    pct[n++] = s_num(cJSON_GetObjectItemCaseSensitive(an, "error"), "pct");
    snprintf(t, sizeof t, "%s: contributions to the variation of %s", title, arg);
    return plot_pareto(out, t, names, pct, n, err, errlen);
}

/* The study's factor columns: inputs with 2..MAX_LEVELS distinct values,
 * with each row's level index; returns how many (at most r->nin). */
static size_t s_factor_columns(const proto_rows *r, const double *y, size_t *cols, double *lev,
                               size_t *nlev, int *idx)
{
    size_t nf = 0;
    for (size_t c = 0; c < r->nin; c++) {
        double *levels = lev + nf * MAX_LEVELS * 2, *means = levels + MAX_LEVELS;
        int nl = plot_level_means(r->in + c, r->nin, y, 1, r->n, MAX_LEVELS, levels, means);
        if (nl <= 0)
            continue;
        for (size_t i = 0; i < r->n; i++) {
            int l = 0;
            while (l < nl && levels[l] != r->in[i * r->nin + c])
                l++;
            idx[nf * r->n + i] = l;
        }
        cols[nf] = c;
        nlev[nf++] = (size_t)nl;
    }
    return nf;
}

/* Normal probability plot of the additive model's residuals. */
static int s_residuals(const proto_msg *res, const char *arg, const char *arg2, const char *out,
                       const char *title, int bins, char *err, size_t errlen)
{
    const proto_rows *r = &res->rows;
    int j = s_out_column(r, arg, err, errlen), rc;
    (void)arg2;
    (void)bins;
    if (j < 0)
        return TS_EINVAL;
    double *y = s_column(r, j), *lev = calloc(r->nin * MAX_LEVELS * 2 + 1, sizeof *lev);
    size_t *cols = calloc(r->nin + 1, sizeof *cols), *nlev = calloc(r->nin + 1, sizeof *nlev), nf, gn = 0;
    int *idx = calloc(r->nin * r->n + 1, sizeof *idx);
    double g = 0;
    char t[300], what[160];
    if (!y || !lev || !cols || !nlev || !idx) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto done;
    }
    nf = s_factor_columns(r, y, cols, lev, nlev, idx);
    for (size_t i = 0; i < r->n; i++)
        if (isfinite(y[i])) {
            g += y[i];
            gn++;
        }
    if (gn == 0 || nf == 0) {
        rc = ts_err(err, errlen, TS_EINVAL, "no factor columns or no values of %s: residuals "
                    "need an array study", arg);
        goto done;
    }
    g /= (double)gn;
    for (size_t i = 0; i < r->n; i++) {
        double e = y[i] - g;
        for (size_t f = 0; f < nf; f++)
            e -= lev[f * MAX_LEVELS * 2 + MAX_LEVELS + (size_t)idx[f * r->n + i]] - g;
        y[i] = e;
    }
    snprintf(t, sizeof t, "%s: normal probability plot of the residuals of %s", title, arg);
    snprintf(what, sizeof what, "residual of %s (additive model of %zu factors)", arg, nf);
    rc = plot_normal_probability(out, t, what, y, r->n, err, errlen);
done:
    free(y);
    free(lev);
    free(cols);
    free(nlev);
    free(idx);
    return rc;
}

/* Interaction plot of RESPONSE for --x A --y B. */
static int s_interaction(const proto_msg *res, const char *arg, const char *arg2, const char *out,
                         const char *title, int bins, char *err, size_t errlen)
{
    const proto_rows *r = &res->rows;
    int j = s_out_column(r, arg, err, errlen), ca = -1, cb = -1, rc;
    (void)arg2;
    (void)bins;
    if (j < 0)
        return TS_EINVAL;
    if (!s_xfactor || !s_yfactor)
        return ts_err(err, errlen, TS_EINVAL, "--interaction needs --x FACTOR and --y FACTOR "
                                              "(e.g. --x mass --y drag)");
    for (size_t c = 0; c < r->nin; c++) {
        if (strcmp(r->in_names[c], s_xfactor) == 0)
            ca = (int)c;
        if (strcmp(r->in_names[c], s_yfactor) == 0)
            cb = (int)c;
    }
    if (ca < 0 || cb < 0)
        return ts_err(err, errlen, TS_EINVAL, "the study has no input '%s'", ca < 0 ? s_xfactor : s_yfactor);
    double *y = s_column(r, j), la[MAX_LEVELS * 2], lb[MAX_LEVELS * 2], sum[MAX_LEVELS * MAX_LEVELS] = { 0 };
    double lv[MAX_LEVELS];
    double m[MAX_LEVELS * MAX_LEVELS];
    size_t cnt[MAX_LEVELS * MAX_LEVELS] = { 0 };
    int na, nb;
    char t[300];
    if (!y)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    na = plot_level_means(r->in + ca, r->nin, y, 1, r->n, MAX_LEVELS, la, la + MAX_LEVELS);
    nb = plot_level_means(r->in + cb, r->nin, y, 1, r->n, MAX_LEVELS, lb, lb + MAX_LEVELS);
    if (na < 2 || nb < 2) {
        free(y);
        return ts_err(err, errlen, TS_EINVAL, "%s and %s must each take 2 to %d values in the study",
                      s_xfactor, s_yfactor, MAX_LEVELS);
    }
    /* an array study's levels in code order (its report's ANOVA), so the
     * tics' codes are the study's; else the distinct values, sorted */
    if ((int)plot_effects_levels(res->tables, s_xfactor, lv, MAX_LEVELS) == na)
        memcpy(la, lv, (size_t)na * sizeof *la);
    if ((int)plot_effects_levels(res->tables, s_yfactor, lv, MAX_LEVELS) == nb)
        memcpy(lb, lv, (size_t)nb * sizeof *lb);
    for (size_t i = 0; i < r->n; i++) {
        size_t a = plot_effects_code(la, (size_t)na, r->in[i * r->nin + (size_t)ca]);
        size_t b = plot_effects_code(lb, (size_t)nb, r->in[i * r->nin + (size_t)cb]);
        if (!isfinite(y[i]) || a == (size_t)na || b == (size_t)nb)
            continue;
        sum[a * (size_t)nb + b] += y[i];
        cnt[a * (size_t)nb + b]++;
    }
    size_t used = 0;
    for (int k = 0; k < na * nb; k++) {
        m[k] = cnt[k] ? sum[k] / (double)cnt[k] : NAN;
        used += cnt[k];
    }
    if (used == 0) {
        free(y);
        return ts_err(err, errlen, TS_EINVAL, "no row of the study has a value of %s", arg);
    }
    snprintf(t, sizeof t, "%s: interaction of %s and %s on %s", title, s_xfactor, s_yfactor, arg);
    rc = plot_interaction(out, t, arg, s_xfactor, la, (size_t)na, s_yfactor, lb, (size_t)nb, m, err, errlen);
    free(y);
    return rc;
}

typedef struct {
    const char *flag;
    int takes_arg;          /* arguments after the flag: 0, 1 or 2 */
    s_draw_fn fn;
    const char *help;
} s_kind;

static const s_kind s_kinds[] = {
    { "--footprint", 0, s_footprint, "landing points, the study's impact area and target" },
    { "--scatter", 2, s_scatter, "X Y: two outputs of any model, with the study's requirements and targets" },
    { "--histogram", 1, s_histogram, "RESPONSE: a histogram of an output with its mean" },
    { "--main-effects", 1, s_main_effects, "RESPONSE: level means of every factor (robust: of the mean, sigma and each SN ratio)" },
    { "--contour", 1, s_contour, "RESPONSE_STAT --x FACTOR --y FACTOR: filled contours of an exploration" },
    { "--convergence", 0, s_convergence, "deviation function per priority and variables per iteration (optimize)" },
    { "--pareto", 1, s_pareto, "RESPONSE: Pareto chart of the ANOVA contributions (oa)" },
    { "--residuals", 1, s_residuals, "RESPONSE: normal probability plot of the additive model's residuals" },
    { "--interaction", 1, s_interaction, "RESPONSE --x A --y B: mean at each pair of levels of A and B" },
};
#define NKINDS (sizeof s_kinds / sizeof s_kinds[0])

static void s_usage(FILE *f)
{
    fprintf(f, "usage: tsimoa [--broker ENDPOINT] plot ID KIND -o FILE.png|FILE.svg|FILE.pdf\n"
               "                  [--title TEXT] [--bins N]\n"
               "\nKINDS:\n");
    for (size_t k = 0; k < NKINDS; k++)
        fprintf(f, "  %-16s %s\n", s_kinds[k].flag, s_kinds[k].help);
    fprintf(f, "\nDraws the study's stored rows with gnuplot (pngcairo for .png, svg for\n"
               "  .svg, pdfcairo for .pdf). RESPONSE is an output name such as latitude, peak_g or\n"
               "  peak_dynamic_pressure. Main effects show an oa study's factors in the\n"
               "  study's order with each level's code and value, a robust study's mean,\n"
               "  sigma and SN ratios over its control factors (a panel each), any other\n"
               "  study's inputs with 2 to %d distinct values. Failed rows (failed, lost,\n"
               "  invalid_input, invalid_output) are left out; rows of the model's other\n"
               "  outcomes (lifesat's skipped_out) are drawn, as the report counts them.\n"
               "  The footprint and scatter plots draw the study's own requirements\n"
               "  (\"requirements\") and targets (\"target\") from its report; a lifesat\n"
               "  study without them shows the report's impact area and target.\n",
            MAX_LEVELS);
}

int cmd_plot(int argc, char **argv, const cli_global *g)
{
    const char *idtext = NULL, *out = NULL, *title = NULL, *arg = NULL, *arg2 = NULL;
    const s_kind *kind = NULL;
    int bins = 0;
    char err[TS_ERRLEN];
    uint64_t id;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int matched = 0;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            s_usage(stdout);
            return TS_EXIT_OK;
        }
        for (size_t k = 0; k < NKINDS; k++) {
            if (strcmp(a, s_kinds[k].flag) != 0)
                continue;
            matched = 1;
            if (kind) {
                fprintf(stderr, "tsimoa plot: one kind of plot at a time (%s and %s)\n",
                        kind->flag, a);
                return TS_EXIT_USAGE;
            }
            kind = &s_kinds[k];
            if (kind->takes_arg == 2) {
                if (i + 2 >= argc || argv[i + 1][0] == '-' || argv[i + 2][0] == '-') {
                    fprintf(stderr, "tsimoa plot: %s takes two outputs (e.g. %s longitude "
                                    "latitude)\n", a, a);
                    return TS_EXIT_USAGE;
                }
                arg = argv[++i];
                arg2 = argv[++i];
            } else if (kind->takes_arg) {
                if (i + 1 >= argc || argv[i + 1][0] == '-') {
                    fprintf(stderr, "tsimoa plot: %s takes a response (e.g. %s latitude)\n", a, a);
                    return TS_EXIT_USAGE;
                }
                arg = argv[++i];
            }
        }
        if (matched)
            continue;
        if ((strcmp(a, "--x") == 0 || strcmp(a, "--y") == 0 || strcmp(a, "-o") == 0 ||
             strcmp(a, "--title") == 0 || strcmp(a, "--bins") == 0) && i + 1 >= argc) {
            fprintf(stderr, "tsimoa plot: %s needs a value (try 'tsimoa plot --help')\n", a);
            return TS_EXIT_USAGE;
        }
        if ((strcmp(a, "--x") == 0 || strcmp(a, "--y") == 0) && i + 1 < argc) {
            if (a[2] == 'x')
                s_xfactor = argv[++i];
            else
                s_yfactor = argv[++i];
            continue;
        }
        if ((strcmp(a, "-o") == 0 || strcmp(a, "--title") == 0 || strcmp(a, "--bins") == 0) &&
            i + 1 < argc) {
            const char *v = argv[++i];
            if (a[1] == 'o')
                out = v;
            else if (a[2] == 't')
                title = v;
            else {
                char *end;
                long b = strtol(v, &end, 10);
                if (*end || end == v || cli_spaced(v) || b < 1 || b > 1000) {
                    fprintf(stderr, "tsimoa plot: --bins takes 1 to 1000 (got '%s')\n", v);
                    return TS_EXIT_USAGE;
                }
                bins = (int)b;
            }
        } else if (a[0] == '-') {
            fprintf(stderr, "tsimoa plot: unknown option '%s' (try 'tsimoa plot --help')\n", a);
            return TS_EXIT_USAGE;
        } else if (!idtext) {
            idtext = a;
        } else {
            fprintf(stderr, "tsimoa plot: unexpected argument '%s'\n", a);
            return TS_EXIT_USAGE;
        }
    }
    if (!idtext || !kind || !out) {
        fprintf(stderr, "tsimoa plot: give a study id, a kind and -o FILE (e.g. tsimoa plot 3 "
                        "--footprint -o footprint.png)\n");
        return TS_EXIT_USAGE;
    }
    if (bins && kind->fn != s_histogram) {
        fprintf(stderr, "tsimoa plot: --bins goes with --histogram (not %s)\n", kind->flag);
        return TS_EXIT_USAGE;
    }
    int rc = rpc_parse_id("plot", idtext, &id);
    if (rc != TS_EXIT_OK)
        return rc;
    rpc_t *r = rpc_new(g->broker, g->timeout_ms, err, sizeof err);
    if (!r) {
        fprintf(stderr, "tsimoa plot: %s\n", err);
        return TS_EXIT_USAGE;
    }
    proto_msg res;
    rc = rpc_results(r, id, 1, &res);
    rpc_destroy(&r);
    int norows = res.info.rows_total > 0 && res.info.rows_done == 0;
    int notables = res.info.rows_total == 0 && !res.tables; /* a composite study's parent */
    if (rc == TS_EXIT_OK && (norows || notables)) {
        /* a queued study, or one cancelled or failed before its first row
         * (or, for a parent, before its tables) */
        char hint[sizeof res.info.message + 96] = "";
        if (res.info.state == PROTO_QUEUED || res.info.state == PROTO_RUNNING)
            snprintf(hint, sizeof hint, " yet (follow it with tsimoa status %llu --watch, then plot)",
                     (unsigned long long)id);
        else if (res.info.message[0])
            snprintf(hint, sizeof hint, " (%s)", res.info.message);
        fprintf(stderr, "tsimoa plot: study %llu is %s and has no %s to draw%s\n",
                (unsigned long long)id, proto_state_name(res.info.state),
                norows ? "stored rows" : "tables", hint);
        rc = TS_EXIT_USAGE;
    } else if (rc == TS_EXIT_OK) {
        char deftitle[256];
        snprintf(deftitle, sizeof deftitle, "study %llu %.200s", (unsigned long long)id,
                 res.info.name);
        int prc = kind->fn(&res, arg, arg2, out, title ? title : deftitle, bins, err, sizeof err);
        if (prc != TS_OK) {
            fprintf(stderr, "tsimoa plot: %s\n", err);
            rc = TS_EXIT_USAGE; /* a bad request, or gnuplot missing or unable to write FILE */
        } else {
            printf("wrote %s\n", out);
        }
    }
    proto_msg_clear(&res);
    return rc;
}
