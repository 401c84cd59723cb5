/* tables.c - see tables.h. Every renderer reads only the cJSON object,
 * never a C result struct, so the broker's JSON prints the same. */
#include "core/tables.h"
#include "core/tables_int.h"
#include "base/err.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* --- small helpers ----------------------------------------------------- */

static const cJSON *s_get(const cJSON *o, const char *k)
{
    return cJSON_GetObjectItemCaseSensitive(o, k);
}

static double s_d(const cJSON *o, const char *k)
{
    const cJSON *v = s_get(o, k);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static const char *s_s(const cJSON *o, const char *k, const char *def)
{
    const cJSON *v = s_get(o, k);
    return cJSON_IsString(v) && v->valuestring ? v->valuestring : def;
}

/* What goes between a factor's name and a level number in "A2 B3"
 * (Taguchi's notation): nothing, or "=" after a name that ends in a
 * digit, so that level 3 of x1 reads x1=3, not x13. */
static const char *s_level_sep(const char *name)
{
    size_t l = strlen(name);
    return l && name[l - 1] >= '0' && name[l - 1] <= '9' ? "=" : "";
}

static int s_b(const cJSON *o, const char *k)
{
    return cJSON_IsTrue(s_get(o, k));
}

/* v with printf format fmt into buf, "-" if v is not finite. A value
 * whose fixed form does not fit (1e308 in %.4f is 314 characters; cut to
 * the buffer it would read as another number) is given as %.6g. */
static const char *s_f(char *buf, size_t len, const char *fmt, double v)
{
    if (!isfinite(v))
        snprintf(buf, len, "-");
    else {
        int w = snprintf(buf, len, fmt, v);
        if (w < 0 || (size_t)w >= len)
            snprintf(buf, len, "%.6g", v);
    }
    return buf;
}

/* "(text)" into buf, cut to fit a 12-character column. */
static const char *s_paren(char *buf, size_t len, const char *text)
{
    snprintf(buf, len, "(%.10s)", text);
    return buf;
}

/* Digits after the decimal point in v's %.6g form; -1 if that form is
 * exponential (or v is not finite). */
static int s_decimals(double v)
{
    char buf[40];
    const char *dot;

    if (!isfinite(v))
        return -1;
    snprintf(buf, sizeof buf, "%.6g", v);
    if (strchr(buf, 'e'))
        return -1;
    dot = strchr(buf, '.');
    return dot ? (int)strlen(dot + 1) : 0;
}

/* The pure sum of squares SS' at the precision of its row's SS: as many
 * decimals as the SS or SS' shows at 6 significant digits, whichever is
 * more (Table 2.6: SS 6.125 -> SS' 2.000, not 2). */
static const char *s_ss_pure(char *buf, size_t len, double ss, double ssp)
{
    int a = s_decimals(ss), b = s_decimals(ssp);

    if (!isfinite(ssp))
        return s_f(buf, len, "%.6g", ssp);
    if (a < 0 || b < 0)
        snprintf(buf, len, "%.6g", ssp);
    else
        snprintf(buf, len, "%.*f", a > b ? a : b, ssp);
    return buf;
}

static void s_rule(FILE *o, int n, char c)
{
    for (int i = 0; i < n; i++)
        fputc(c, o);
    fputc('\n', o);
}

/* --- stats (Table 4.9's description of data) --------------------------- */

static void s_stats(const cJSON *j, FILE *o, const char *indent)
{
    char b1[32], b2[32];
    const cJSON *iv = s_get(j, "intervals"), *e, *pc = s_get(j, "percentiles");

    fprintf(o, "%sDESCRIPTION OF DATA%s%s\n", indent, s_get(j, "name") ? ": " : "",
            s_s(j, "name", ""));
    fprintf(o, "%s-------------------\n", indent);
    fprintf(o, "%sNumber of points:       %14.0f\n", indent, s_d(j, "n"));
    fprintf(o, "%sMean:                   %14s\n", indent, s_f(b1, sizeof b1, "%.4f", s_d(j, "mean")));
    fprintf(o, "%sStandard deviation:     %14s\n", indent, s_f(b1, sizeof b1, "%.4f", s_d(j, "sd")));
    fprintf(o, "%sVariance:               %14s\n", indent, s_f(b1, sizeof b1, "%.4f", s_d(j, "var")));
    fprintf(o, "%sssTot:                  %14s\n", indent, s_f(b1, sizeof b1, "%.4f", s_d(j, "ss")));
    fprintf(o, "%sSum:                    %14s\n", indent, s_f(b1, sizeof b1, "%.4f", s_d(j, "sum")));
    fprintf(o, "%sSum of squares:         %14s\n", indent, s_f(b1, sizeof b1, "%.4f", s_d(j, "sumsq")));
    fprintf(o, "%sMinimum, maximum:       %14s %s\n", indent, s_f(b1, sizeof b1, "%.4f", s_d(j, "min")),
            s_f(b2, sizeof b2, "%.4f", s_d(j, "max")));
    fprintf(o, "%sStd. error of mean:     %14s\n", indent, s_f(b1, sizeof b1, "%.4f", s_d(j, "se_mean")));
    fprintf(o, "%sStd. error of st.dev.:  %14s\n", indent, s_f(b1, sizeof b1, "%.4f", s_d(j, "se_sd")));
    cJSON_ArrayForEach(e, iv) {
        fprintf(o, "%sInterval mean +- %.0f*st.dev.: (%s, %s)\n", indent, s_d(e, "k"),
                s_f(b1, sizeof b1, "%.4f", s_d(e, "lo")), s_f(b2, sizeof b2, "%.4f", s_d(e, "hi")));
    }
    if (cJSON_IsArray(pc)) {
        fprintf(o, "%sPercentiles:", indent);
        cJSON_ArrayForEach(e, pc)
            fprintf(o, "  %g%% %s", s_d(e, "p"), s_f(b1, sizeof b1, "%.4f", s_d(e, "value")));
        fputc('\n', o);
    }
    if (s_d(j, "failed") > 0)
        fprintf(o, "%s(%.0f failed rows have no value and were left out)\n", indent,
                s_d(j, "failed"));
    if (s_d(j, "nonfinite") > 0)
        fprintf(o, "%s(%.0f non-finite values were left out)\n", indent, s_d(j, "nonfinite"));
    if (s_get(j, "why"))
        fprintf(o, "%s  unavailable: %s\n", indent, s_s(j, "why", ""));
}

/* --- anova (Table 4.9) -------------------------------------------------- */

static void s_anova(const cJSON *j, FILE *o)
{
    const cJSON *fa = s_get(j, "factors"), *f, *e = s_get(j, "error"), *t = s_get(j, "total");
    const cJSON *data = s_get(j, "data"), *notes = s_get(j, "notes");
    char a[32], b[32], c[32], d[32], g[32], h[32], k[32];
    int w = 8, width;
    /* a constant response: no variation to share out, P is undefined */
    int const_y = t && s_d(t, "ss") == 0;

    cJSON_ArrayForEach(f, fa) {
        int l = (int)strlen(s_s(f, "name", ""));
        if (l + 1 > w)
            w = l + 1;
    }
    width = w + 4 + 12 * 2 + 10 + 12 + 9 + 12 + 9;
    fprintf(o, "ANOVA for the variation of %s\n\n", s_s(j, "response", "the response"));
    if (data)
        s_stats(data, o, "    ");
    fprintf(o, "\n    ANOVA TABLE\n    -----------\n");
    fprintf(o, "%-*s %3s %12s %12s %10s %12s %8s %11s %9s\n", w, "Source:", "f", "SS", "V", "F",
            "SS'", "P", "Confidence", "p");
    s_rule(o, width, '-');
    cJSON_ArrayForEach(f, fa) {
        char name[80];
        snprintf(name, sizeof name, "%s:", s_s(f, "name", "?"));
        if (s_b(f, "pooled")) {
            fprintf(o, "%-*s %3.0f %12s %12s %10s\n", w, name, s_d(f, "dof"),
                    s_f(a, sizeof a, "%.6g", s_d(f, "ss")), s_f(b, sizeof b, "%.6g", s_d(f, "v")),
                    "pooled");
            continue;
        }
        if (isfinite(s_d(f, "confidence")))
            snprintf(h, sizeof h, "%.2f%%", 100.0 * s_d(f, "confidence"));
        else
            snprintf(h, sizeof h, "-");
        fprintf(o, "%-*s %3.0f %12s %12s %10s %12s %8s %11s %9s%s\n", w, name, s_d(f, "dof"),
                s_f(a, sizeof a, "%.6g", s_d(f, "ss")), s_f(b, sizeof b, "%.6g", s_d(f, "v")),
                s_f(c, sizeof c, "%.4g", s_d(f, "f")),
                s_ss_pure(d, sizeof d, s_d(f, "ss"), s_d(f, "ss_pure")),
                s_f(g, sizeof g, "%.2f%%", const_y ? NAN : s_d(f, "pct")),
                h,
                s_f(k, sizeof k, s_d(f, "p") >= 1e-4 ? "%.4f" : "%.2e", s_d(f, "p")),
                s_b(f, "significant") ? " *" : "");
    }
    if (e) {
        /* the error row has no F (Table 2.6 prints the trivial 1; left blank) */
        fprintf(o, "%-*s %3.0f %12s %12s %10s %12s %8s\n", w, "Error:", s_d(e, "dof"),
                s_f(a, sizeof a, "%.6g", s_d(e, "ss")), s_f(b, sizeof b, "%.6g", s_d(e, "v")), "",
                s_ss_pure(d, sizeof d, s_d(e, "ss"), s_d(e, "ss_pure")),
                s_f(g, sizeof g, "%.2f%%", const_y ? NAN : s_d(e, "pct")));
    }
    if (t)
        fprintf(o, "%-*s %3.0f %12s %12s %10s %12s %8s\n", w, "Total:", s_d(t, "dof"),
                s_f(a, sizeof a, "%.6g", s_d(t, "ss")), "", "", "", const_y ? "-" : "100.00%");
    s_rule(o, width, '-');
    fprintf(o, "Confidence = P(F' <= F) on (f, f_error) degrees of freedom, as Tables 4.9 and 4.14 print it;\n"
               "p = 1 - confidence; * significant at %g %%.\n",
            100.0 * (isfinite(s_d(j, "alpha")) ? s_d(j, "alpha") : 0.05));
    cJSON_ArrayForEach(f, fa) {
        if (s_b(f, "pooled"))
            fprintf(o, "Pooled %s: %s.\n", s_s(f, "name", "?"), s_s(f, "pool_reason", ""));
    }
    cJSON_ArrayForEach(f, notes) {
        if (cJSON_IsString(f))
            fprintf(o, "Note: %s.\n", f->valuestring);
    }
}

/* --- robust (Tables 4.12-4.14) ----------------------------------------- */

static void s_robust(const cJSON *j, FILE *o)
{
    const cJSON *fac = s_get(j, "factors"), *sn = s_get(j, "sn"), *rows = s_get(j, "rows");
    const cJSON *tabs = s_get(j, "tables"), *x, *y;
    int nf = cJSON_GetArraySize(fac);
    char b[32];

    fprintf(o, "Robust design: inner rows of %s (Table 4.12)\n\n", s_s(j, "response", "the response"));
    int fw[64], fi = 0;
    fprintf(o, "%4s", "Row");
    cJSON_ArrayForEach(x, fac) {
        int l = cJSON_IsString(x) ? (int)strlen(x->valuestring) : 1;
        if (fi < 64)
            fw[fi++] = l < 6 ? 6 : l > 16 ? 16 : l;
        fprintf(o, " %*.*s", fi <= 64 ? fw[fi - 1] : 6, fi <= 64 ? fw[fi - 1] : 6,
                cJSON_IsString(x) ? x->valuestring : "?");
    }
    fprintf(o, " %5s %12s %10s", "n", "mean", "sigma");
    cJSON_ArrayForEach(x, sn)
        fprintf(o, " %14s", x->valuestring);
    fputc('\n', o);
    cJSON_ArrayForEach(x, rows) {
        int li = 0;
        fprintf(o, "%4.0f", s_d(x, "row"));
        cJSON_ArrayForEach(y, s_get(x, "levels")) {
            fprintf(o, " %*.0f", li < fi ? fw[li] : 6, y->valuedouble);
            li++;
        }
        fprintf(o, " %5.0f %12s", s_d(x, "n"), s_f(b, sizeof b, "%.4f", s_d(x, "mean")));
        fprintf(o, " %10s", s_f(b, sizeof b, "%.4f", s_d(x, "sd")));
        cJSON_ArrayForEach(y, s_get(x, "sn"))
            fprintf(o, " %14s", s_f(b, sizeof b, "%.2f", cJSON_IsNumber(y) ? y->valuedouble : NAN));
        fputc('\n', o);
    }
    cJSON_ArrayForEach(x, tabs) {
        const cJSON *tf = s_get(x, "factors"), *f;
        int maxl = 0;
        const char *goal = s_s(x, "goal", "none");
        fprintf(o, "\nResponse table for %s (level means, Table 4.13; goal: %s%s)\n",
                s_s(x, "characteristic", "?"),
                strcmp(goal, "target") == 0 ? "closest to the target"
                : strcmp(goal, "larger") == 0 ? "larger is better"
                : strcmp(goal, "smaller") == 0 ? "smaller is better" : "none",
                "");
        if (!s_b(x, "available")) {
            fprintf(o, "  unavailable: %s\n", s_s(x, "why", "?"));
            continue;
        }
        fprintf(o, "%-7s", "Level");
        cJSON_ArrayForEach(f, tf) {
            int l = cJSON_GetArraySize(s_get(f, "level_means"));
            fprintf(o, " %12.12s", s_s(f, "name", "?"));
            if (l > maxl)
                maxl = l;
        }
        fputc('\n', o);
        for (int l = 0; l < maxl; l++) {
            int fi2 = 0;
            fprintf(o, "%-7d", l + 1);
            cJSON_ArrayForEach(f, tf) {
                const cJSON *lm = cJSON_GetArrayItem(s_get(f, "level_means"), l);
                if (lm)
                    fprintf(o, " %12s", s_f(b, sizeof b, "%.4f", lm->valuedouble));
                else
                    fprintf(o, " %12s", "");
                fi2++;
            }
            fputc('\n', o);
            /* the factors' actual values under the level code */
            if (s_get(j, "factor_levels")) {
                fprintf(o, "%-7s", "  value");
                fi2 = 0;
                cJSON_ArrayForEach(f, tf) {
                    const cJSON *v = cJSON_GetArrayItem(cJSON_GetArrayItem(s_get(j, "factor_levels"), fi2++), l);
                    if (cJSON_IsNumber(v))
                        fprintf(o, " %12s", s_f(b, sizeof b, "(%.6g)", v->valuedouble));
                    else if (cJSON_IsString(v) && v->valuestring) /* a text level */
                        fprintf(o, " %12s", s_paren(b, sizeof b, v->valuestring));
                    else
                        fprintf(o, " %12s", "");
                }
                fputc('\n', o);
            }
        }
        fprintf(o, "%-7s", "Delta");
        cJSON_ArrayForEach(f, tf)
            fprintf(o, " %12s", s_f(b, sizeof b, "%.4f", s_d(f, "delta")));
        fprintf(o, "\n%-7s", "Rank");
        cJSON_ArrayForEach(f, tf)
            fprintf(o, " %12.0f", s_d(f, "rank"));
        /* a factor whose levels all have the same mean has no best level */
        fprintf(o, "\n%-7s", "Best");
        cJSON_ArrayForEach(f, tf)
            fprintf(o, " %12s", s_b(f, "tie") ? "tie" : s_f(b, sizeof b, "%.0f", s_d(f, "best")));
        fputc('\n', o);
        if (cJSON_IsNumber(s_get(x, "predicted_at_recommended"))) {
            fprintf(o, "Recommended levels:");
            cJSON_ArrayForEach(f, tf) {
                const char *name = s_s(f, "name", "?");
                if (s_b(f, "tie"))
                    fprintf(o, " %s(any: the levels tie)", name);
                else
                    fprintf(o, " %s%s%s", name, s_level_sep(name),
                            s_f(b, sizeof b, "%.0f", s_d(f, "best")));
            }
            fprintf(o, "; additive-model prediction there: %.4f",
                    s_d(x, "predicted_at_recommended"));
            if (s_get(x, "ci"))
                fprintf(o, " +- %.4f (%.0f %% confidence)", s_d(s_get(x, "ci"), "half_width"),
                        100 * s_d(s_get(x, "ci"), "confidence"));
            else if (s_get(x, "ci_why"))
                fprintf(o, "; %s", s_s(x, "ci_why", ""));
            fputc('\n', o);
        }
        cJSON_ArrayForEach(f, s_get(x, "warnings"))
            fprintf(o, "Warning: %s\n", cJSON_IsString(f) ? f->valuestring : "?");
        if (s_get(x, "anova")) {
            fputc('\n', o);
            s_anova(s_get(x, "anova"), o);
        }
    }
    cJSON_ArrayForEach(x, s_get(j, "predictions")) {
        const cJSON *lv = s_get(x, "levels"), *v;
        int k = 0;
        fprintf(o, "\nAdditive-model prediction at");
        cJSON_ArrayForEach(v, lv) {
            const cJSON *fn = cJSON_GetArrayItem(fac, k++);
            const char *name = cJSON_IsString(fn) ? fn->valuestring : "?";
            fprintf(o, " %s%s%.0f", name, s_level_sep(name), v->valuedouble);
        }
        fputc(':', o);
        int sep = 0;
        cJSON_ArrayForEach(v, s_get(x, "values")) {
            const cJSON *ci = s_get(s_get(x, "ci"), v->string);
            char h[32];
            /* "; " between the characteristics, none after the last */
            if (sep++)
                fputc(';', o);
            fprintf(o, " %s %s", v->string, s_f(b, sizeof b, "%.4f", cJSON_IsNumber(v) ? v->valuedouble : NAN));
            if (ci)
                fprintf(o, " +- %s", s_f(h, sizeof h, "%.4f", s_d(ci, "half_width")));
            else if (s_get(s_get(x, "ci_why"), v->string))
                fprintf(o, " (no interval)");
        }
        fputc('\n', o);
        cJSON_ArrayForEach(v, s_get(x, "ci_why"))
            fprintf(o, "  (%s: %s)\n", v->string, cJSON_IsString(v) ? v->valuestring : "?");
        if (s_get(s_get(x, "ci"), "mean"))
            fprintf(o, "  (+- the %.0f %% confidence interval of each prediction)\n",
                    100 * s_d(s_get(s_get(x, "ci"), "mean"), "confidence"));
        cJSON_ArrayForEach(v, s_get(x, "warnings"))
            fprintf(o, "  Warning: %s\n", cJSON_IsString(v) ? v->valuestring : "?");
        if (s_get(x, "note"))
            fprintf(o, "  (%s)\n", s_s(x, "note", ""));
    }
    (void)nf;
}

/* --- the rest ------------------------------------------------------------ */

static void s_welch(const cJSON *j, FILE *o)
{
    fprintf(o, "Welch's t-test of %s: %s against %s\n", s_s(j, "response", "the response"),
            s_s(j, "a", "A"), s_s(j, "b", "B"));
    fprintf(o, "  %-24s %5s %12s %12s\n", "sample", "n", "mean", "sd");
    fprintf(o, "  %-24.24s %5.0f %12.6g %12.6g\n", s_s(j, "a", "A"), s_d(j, "n_a"), s_d(j, "mean_a"),
            s_d(j, "sd_a"));
    fprintf(o, "  %-24.24s %5.0f %12.6g %12.6g\n", s_s(j, "b", "B"), s_d(j, "n_b"), s_d(j, "mean_b"),
            s_d(j, "sd_b"));
    fprintf(o, "  difference %.6g, standard error %.6g\n", s_d(j, "mean_a") - s_d(j, "mean_b"),
            s_d(j, "se"));
    fprintf(o, "  t = %.4f, dof = %.2f, two-sided p = %.4g\n", s_d(j, "t"), s_d(j, "dof"), s_d(j, "p"));
    fprintf(o, "%s\n", s_s(j, "sentence", ""));
}

/* A group of runs (Table 4.6): per response, each run's n, mean and sigma,
 * then the average, the spread across runs (Table 4.6's "standard error")
 * and the standard error of the average. */
static void s_repeats(const cJSON *j, FILE *o)
{
    const cJSON *r, *c, *sm;
    char a[32], b[32], d[32];
    int ri = 0;

    fprintf(o, "Runs of group %s (%.0f runs)\n", s_s(j, "group", "?"), s_d(j, "count"));
    cJSON_ArrayForEach(r, s_get(j, "responses")) {
        const cJSON *sum = cJSON_GetArrayItem(s_get(j, "summary"), ri);
        const char *name = cJSON_IsString(r) ? r->valuestring : "?";
        int w = (int)strlen("Standard error (sd of runs)");
        /* the columns are as wide as the response's name: a name past 16
         * characters (peak_dynamic_pressure) is not cut */
        int cw = (int)strlen(name) > 16 ? (int)strlen(name) : 16;
        cJSON_ArrayForEach(c, s_get(j, "children")) {
            int l = (int)strlen(s_s(c, "name", ""));
            if (l > w)
                w = l;
        }
        if (ri > 0)
            fputc('\n', o);
        fprintf(o, "  %-*s %8s %*s %*s\n", w, "run", "n", cw, "mean", cw, "sigma");
        fprintf(o, "  %-*s %8s %*s %*s\n", w, "", "", cw, name, cw, name);
        cJSON_ArrayForEach(c, s_get(j, "children")) {
            const cJSON *v = cJSON_GetArrayItem(s_get(c, "values"), ri);
            fprintf(o, "  %-*s %8s %*s %*s\n", w, s_s(c, "name", "?"),
                    s_f(a, sizeof a, "%.0f", s_d(v, "n")), cw,
                    s_f(b, sizeof b, "%.6g", s_d(v, "mean")), cw,
                    s_f(d, sizeof d, "%.6g", s_d(v, "sd")));
        }
        sm = s_get(sum, "mean");
        {
            const cJSON *ss = s_get(sum, "sd");
            fprintf(o, "  %-*s %8s %*s %*s\n", w, "Average", "", cw,
                    s_f(b, sizeof b, "%.6g", s_d(sm, "average")), cw,
                    s_f(d, sizeof d, "%.6g", s_d(ss, "average")));
            fprintf(o, "  %-*s %8s %*s %*s\n", w, "Standard error (sd of runs)", "", cw,
                    s_f(b, sizeof b, "%.4g", s_d(sm, "sd")), cw,
                    s_f(d, sizeof d, "%.4g", s_d(ss, "sd")));
            fprintf(o, "  %-*s %8s %*s %*s\n", w, "Std. error of the average", "", cw,
                    s_f(b, sizeof b, "%.4g", s_d(sm, "se")), cw,
                    s_f(d, sizeof d, "%.4g", s_d(ss, "se")));
        }
        ri++;
    }
    fprintf(o, "  (standard error as in Table 4.6: the standard deviation of the runs' values, "
               "n - 1; the error of their average is that over sqrt(runs))\n");
}

static void s_footprint(const cJSON *j, FILE *o)
{
    const cJSON *e = s_get(j, "ellipse_3sigma"), *cv = s_get(j, "cov_km2");
    char b[4][32];

    fprintf(o, "Landing footprint (%.0f points; km east and north of the target %.4f, %.4f deg)\n",
            s_d(j, "n"), s_d(j, "target_lat"), s_d(j, "target_lon"));
    fprintf(o, "  mean east %s km, north %s km\n", s_f(b[0], sizeof b[0], "%.3f", s_d(j, "mean_east_km")),
            s_f(b[1], sizeof b[1], "%.3f", s_d(j, "mean_north_km")));
    fprintf(o, "  sd east %s km, north %s km, correlation %s\n",
            s_f(b[0], sizeof b[0], "%.3f", s_d(j, "sd_east_km")),
            s_f(b[1], sizeof b[1], "%.3f", s_d(j, "sd_north_km")),
            s_f(b[2], sizeof b[2], "%.4f", s_d(j, "corr")));
    if (cJSON_GetArraySize(cv) == 2) {
        const cJSON *r0 = cJSON_GetArrayItem(cv, 0), *r1 = cJSON_GetArrayItem(cv, 1);
        const cJSON *c[4] = { cJSON_GetArrayItem(r0, 0), cJSON_GetArrayItem(r0, 1),
                              cJSON_GetArrayItem(r1, 0), cJSON_GetArrayItem(r1, 1) };
        for (int k = 0; k < 4; k++) /* null (not finite) is "-", not 0 */
            s_f(b[k], sizeof b[k], "%.5g", cJSON_IsNumber(c[k]) ? c[k]->valuedouble : NAN);
        fprintf(o, "  covariance (km^2): [%s %s; %s %s]\n", b[0], b[1], b[2], b[3]);
    }
    if (e)
        fprintf(o, "  3-sigma ellipse: semi-axes %s x %s km, major axis %s deg from east "
                   "(holds %.2f %% of a bivariate normal)\n",
                s_f(b[0], sizeof b[0], "%.3f", s_d(e, "a_km")), s_f(b[1], sizeof b[1], "%.3f", s_d(e, "b_km")),
                s_f(b[2], sizeof b[2], "%.1f", s_d(e, "angle_deg")), 100 * s_d(e, "coverage"));
    if (s_get(j, "miss")) {
        const cJSON *m = s_get(j, "miss");
        fprintf(o, "  miss distance: mean %s km, sd %s km, min %s, max %s\n",
                s_f(b[0], sizeof b[0], "%.3f", s_d(m, "mean")), s_f(b[1], sizeof b[1], "%.3f", s_d(m, "sd")),
                s_f(b[2], sizeof b[2], "%.3f", s_d(m, "min")), s_f(b[3], sizeof b[3], "%.3f", s_d(m, "max")));
    }
    if (s_get(j, "why"))
        fprintf(o, "  unavailable: %s\n", s_s(j, "why", ""));
}

/* One bound "lo <= name <= hi" (a side may be open). */
static void s_bound_text(const cJSON *b, char *buf, size_t len)
{
    double lo = s_d(b, "min"), hi = s_d(b, "max");
    const char *name = s_s(b, "output", "?");
    if (isfinite(lo) && isfinite(hi))
        snprintf(buf, len, "%.10g <= %s <= %.10g", lo, name, hi);
    else if (isfinite(lo))
        snprintf(buf, len, "%s >= %.10g", name, lo);
    else
        snprintf(buf, len, "%s <= %.10g", name, hi);
}

static void s_reliability(const cJSON *j, FILE *o)
{
    const cJSON *a = s_get(j, "area"), *req = s_get(j, "requirements"), *b;
    char text[256];

    if (req && !a) {
        fprintf(o, "Reliability: rows meeting every requirement\n");
        cJSON_ArrayForEach(b, req) {
            s_bound_text(b, text, sizeof text);
            fprintf(o, "  %-44s %.0f rows meet it\n", text, s_d(b, "meeting"));
        }
        fprintf(o, "  %.0f of %.0f meet all: %.4f %%, two-sided %.0f %% Clopper-Pearson interval "
                   "[%.4f %%, %.4f %%]\n",
                s_d(j, "inside"), s_d(j, "n"), 100 * s_d(j, "fraction"), 100 * s_d(j, "conf"),
                100 * s_d(j, "lo"), 100 * s_d(j, "hi"));
    } else {
        fprintf(o, "Landing-area reliability");
        if (a)
            fprintf(o, " (latitude %g .. %g deg, longitude %g .. %g deg)", s_d(a, "lat_min"),
                    s_d(a, "lat_max"), s_d(a, "lon_min"), s_d(a, "lon_max"));
        fprintf(o, "\n  %.0f of %.0f inside: %.4f %%, two-sided %.0f %% Clopper-Pearson interval "
                   "[%.4f %%, %.4f %%]\n",
                s_d(j, "inside"), s_d(j, "n"), 100 * s_d(j, "fraction"), 100 * s_d(j, "conf"),
                100 * s_d(j, "lo"), 100 * s_d(j, "hi"));
    }
    if (!cJSON_IsNumber(s_get(j, "required"))) {
        fprintf(o, "  requirement: no required reliability stated (give \"reliability\")\n");
        return;
    }
    fprintf(o, "  requirement %.2f %%: %s\n", 100 * s_d(j, "required"),
            s_b(j, "demonstrated") ? "met (the whole interval is above it)"
            : s_b(j, "point_meets") ? "met by the fraction, but not demonstrated at this confidence"
                                    : "not met");
}

static void s_miss(const cJSON *j, FILE *o)
{
    const cJSON *t;
    char b[5][32];

    fprintf(o, "Miss from the targets (output - target)\n");
    fprintf(o, "  %-20s %14s %8s %14s %14s %14s %14s %14s\n", "Output", "Target", "n", "Bias",
            "Sd", "RMS", "Mean |miss|", "Max |miss|");
    cJSON_ArrayForEach(t, s_get(j, "targets"))
        fprintf(o, "  %-20.20s %14.8g %8.0f %14s %14s %14s %14s %14s\n", s_s(t, "output", "?"),
                s_d(t, "target"), s_d(t, "n"), s_f(b[0], sizeof b[0], "%.6g", s_d(t, "bias")),
                s_f(b[1], sizeof b[1], "%.6g", s_d(t, "sd")),
                s_f(b[2], sizeof b[2], "%.6g", s_d(t, "rms")),
                s_f(b[3], sizeof b[3], "%.6g", s_d(t, "mean_abs")),
                s_f(b[4], sizeof b[4], "%.6g", s_d(t, "max_abs")));
    cJSON_ArrayForEach(t, s_get(j, "targets"))
        if (s_get(t, "why"))
            fprintf(o, "  %s: %s\n", s_s(t, "output", "?"), s_s(t, "why", ""));
}

static void s_oat(const cJSON *j, FILE *o)
{
    const cJSON *f;

    fprintf(o, "One-factor-at-a-time contributions to %s (Table 4.8)\n",
            s_s(j, "response", "the response"));
    fprintf(o, "  %-24s %8s %14s %9s\n", "Parameter", "n", "SS_T", "% contr.");
    cJSON_ArrayForEach(f, s_get(j, "factors"))
        fprintf(o, "  %-24.24s %8.0f %14.6g %8.2f%%\n", s_s(f, "name", "?"), s_d(f, "n"),
                s_d(f, "ss_t"), s_d(f, "pct"));
    fprintf(o, "  %-24s %8s %14.6g %8.2f%%\n", "Sum", "", s_d(j, "sum_ss_t"), 100.0);
    if (cJSON_IsNumber(s_get(j, "all_at_once_ss_t")))
        fprintf(o, "  All factors at once: SS_T = %.6g (n = %.0f)\n  %s\n",
                s_d(j, "all_at_once_ss_t"), s_d(j, "all_at_once_n"), s_s(j, "remark", ""));
}

static void s_sobol(const cJSON *j, FILE *o)
{
    const cJSON *f;
    char a[32], b[32], c[32], d[32], e[32], g[32];

    fprintf(o, "Sobol indices of %s (N = %.0f, V = %s; %s; %.0f %% bootstrap intervals over %.0f resamples)\n",
            s_s(j, "response", "the response"), s_d(j, "n"), s_f(a, sizeof a, "%.6g", s_d(j, "var")),
            s_s(j, "estimators", ""), 100 * s_d(j, "conf"), s_d(j, "nboot"));
    if (s_get(j, "var_why"))
        fprintf(o, "  %s\n", s_s(j, "var_why", ""));
    if (s_d(j, "nboot_zero") > 0)
        fprintf(o, "  %.0f of %.0f resamples had zero variance and were left out of the "
                "intervals\n", s_d(j, "nboot_zero"), s_d(j, "nboot"));
    if (s_get(j, "boot_why"))
        fprintf(o, "  %s\n", s_s(j, "boot_why", ""));
    fprintf(o, "  %-24s %9s %21s %9s %21s\n", "Factor", "S1", "interval", "ST", "interval");
    cJSON_ArrayForEach(f, s_get(j, "factors")) {
        fprintf(o, "  %-24.24s %9s [%9s, %9s] %9s [%9s, %9s]\n", s_s(f, "name", "?"),
                s_f(a, sizeof a, "%.4f", s_d(f, "s1")), s_f(b, sizeof b, "%.4f", s_d(f, "s1_lo")),
                s_f(c, sizeof c, "%.4f", s_d(f, "s1_hi")), s_f(d, sizeof d, "%.4f", s_d(f, "st")),
                s_f(e, sizeof e, "%.4f", s_d(f, "st_lo")), s_f(g, sizeof g, "%.4f", s_d(f, "st_hi")));
    }
    fprintf(o, "  sum of S1: %s\n", s_f(a, sizeof a, "%.4f", s_d(j, "sum_s1")));
}

static void s_taylor(const cJSON *j, FILE *o)
{
    const cJSON *f;
    char a[32];

    char b[32], c[32];

    fprintf(o, "First-order Taylor variance of %s (Eq. 2.9): nominal %s, variance %s, sigma %s\n",
            s_s(j, "response", "the response"), s_f(a, sizeof a, "%.6g", s_d(j, "y0")),
            s_f(b, sizeof b, "%.6g", s_d(j, "var")), s_f(c, sizeof c, "%.6g", s_d(j, "sd")));
    fprintf(o, "  %-24s %14s %14s %9s\n", "Factor", "dF/dx", "(dF/dx s)^2", "share");
    cJSON_ArrayForEach(f, s_get(j, "factors"))
        fprintf(o, "  %-24.24s %14s %14s %9s\n", s_s(f, "name", "?"),
                s_f(b, sizeof b, "%.6g", s_d(f, "deriv")), s_f(c, sizeof c, "%.6g", s_d(f, "contrib")),
                s_f(a, sizeof a, "%.2f%%", s_d(f, "pct")));
    if (s_get(j, "note"))
        fprintf(o, "  Note: %s.\n", s_s(j, "note", ""));
    if (s_get(j, "why"))
        fprintf(o, "  unavailable: %s\n", s_s(j, "why", ""));
}

static void s_sn(const cJSON *j, FILE *o)
{
    char b[32];

    fprintf(o, "%s of %s over %.0f values: %s dB\n", s_s(j, "label", "SN"),
            s_s(j, "response", "the response"), s_d(j, "n"), s_f(b, sizeof b, "%.4f", s_d(j, "value")));
    if (s_get(j, "why"))
        fprintf(o, "  unavailable: %s\n", s_s(j, "why", ""));
}

static int s_render(const cJSON *j, FILE *o, int depth)
{
    const char *k = s_s(j, "kind", "");

    if (strcmp(k, "stats") == 0)
        s_stats(j, o, "");
    else if (strcmp(k, "anova") == 0)
        s_anova(j, o);
    else if (strcmp(k, "robust") == 0)
        s_robust(j, o);
    else if (strcmp(k, "welch") == 0)
        s_welch(j, o);
    else if (strcmp(k, "repeats") == 0)
        s_repeats(j, o);
    else if (strcmp(k, "footprint") == 0)
        s_footprint(j, o);
    else if (strcmp(k, "reliability") == 0)
        s_reliability(j, o);
    else if (strcmp(k, "miss") == 0)
        s_miss(j, o);
    else if (strcmp(k, "oat") == 0)
        s_oat(j, o);
    else if (strcmp(k, "sobol") == 0)
        s_sobol(j, o);
    else if (strcmp(k, "taylor") == 0)
        s_taylor(j, o);
    else if (strcmp(k, "sn") == 0)
        s_sn(j, o);
    else if (tables_more_render(k, j, o) == TS_OK)
        ;
    else if (strcmp(k, "report") == 0 && depth < 4) {
        const cJSON *s, *notes = s_get(j, "notes");
        int first = 1;
        const cJSON *counts = s_get(j, "counts");
        if (s_get(j, "title"))
            fprintf(o, "%s\n", s_s(j, "title", ""));
        if (counts) {
            const cJSON *st;
            fprintf(o, "Rows: %.0f, with a result: %.0f", s_d(counts, "rows"),
                    s_d(counts, "with_result"));
            if (s_d(counts, "failed") > 0)
                fprintf(o, ", failed: %.0f", s_d(counts, "failed"));
            cJSON_ArrayForEach(st, s_get(counts, "statuses"))
                if (cJSON_IsNumber(st))
                    fprintf(o, "; %s %.0f", st->string, st->valuedouble);
            fputc('\n', o);
        }
        cJSON_ArrayForEach(s, s_get(j, "sections")) {
            if (!first || s_get(j, "title"))
                fputc('\n', o);
            first = 0;
            if (s_render(s, o, depth + 1))
                fprintf(o, "(a section of unknown kind '%s')\n", s_s(s, "kind", "?"));
        }
        cJSON_ArrayForEach(s, notes)
            if (cJSON_IsString(s))
                fprintf(o, "Note: %s\n", s->valuestring);
    } else
        return TS_EINVAL;
    return TS_OK;
}

int tables_render(const cJSON *obj, FILE *out)
{
    int rc;

    if (!obj || !out)
        return TS_EINVAL;
    rc = s_render(obj, out, 0);
    if (rc)
        return rc;
    return ferror(out) ? TS_EIO : TS_OK;
}

char *tables_render_string(const cJSON *obj)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    int rc;

    if (!f)
        return NULL;
    rc = tables_render(obj, f);
    if (fclose(f) != 0 || rc) {
        free(buf);
        return NULL;
    }
    return buf;
}
