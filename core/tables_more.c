/* tables_more.c - text tables of the sections added beside the report's:
 * "weighted_mean" (an OA's probability-weighted mean, or a robust study's
 * at each inner row), "sensitivity"
 * (sampled input-output measures, num/corrsens.h) and
 * "input_correlations" (requested against sample); see tables_int.h. */
#include "core/tables_int.h"

#include "base/err.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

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

static void s_weighted(const cJSON *j, FILE *o)
{
    const cJSON *r, *rows = s_get(j, "rows");
    if (rows) { /* robust: one weighted mean per inner row, over the outer array */
        fprintf(o, "Probability-weighted mean of %s at each inner row (over %.0f outer runs, "
                   "weighed by the noise levels' probabilities)\n", s_s(j, "response", "the response"),
                s_d(j, "runs"));
        fprintf(o, "  %5s %16s %16s\n", "Row", "weighted", "unweighted");
        cJSON_ArrayForEach(r, rows)
            fprintf(o, "  %5.0f %16.10g %16.10g\n", s_d(r, "row"), s_d(r, "mean"),
                    s_d(r, "unweighted_mean"));
        return;
    }
    fprintf(o, "Probability-weighted mean of %s over %.0f runs: %.10g (unweighted %.10g)\n",
            s_s(j, "response", "the response"), s_d(j, "runs"), s_d(j, "mean"),
            s_d(j, "unweighted_mean"));
}

/* v as %.4f, "-" when null */
static const char *s_f4(char *b, size_t n, double v)
{
    if (isfinite(v)) {
        int w = snprintf(b, n, "%.4f", v);
        if (w < 0 || (size_t)w >= n) /* too long to fit: cut, it would read as another number */
            snprintf(b, n, "%.6g", v);
    } else
        snprintf(b, n, "-");
    return b;
}

static void s_sensitivity(const cJSON *j, FILE *o)
{
    const cJSON *f;
    char a[5][24], r2[24], r2r[24];
    char part[96] = "";
    if (s_d(j, "rows_read") < s_d(j, "rows_of")) /* analysis.sensitivity_rows */
        snprintf(part, sizeof part, " of the first %.0f of %.0f", s_d(j, "rows_read"), s_d(j, "rows_of"));
    fprintf(o, "Sensitivity of %s over %.0f rows%s (R^2 of the linear fit %s, of the rank fit %s)\n",
            s_s(j, "response", "the response"), s_d(j, "n"), part, s_f4(r2, sizeof r2, s_d(j, "r2")),
            s_f4(r2r, sizeof r2r, s_d(j, "r2_rank")));
    fprintf(o, "  %-24s %9s %9s %9s %9s %9s\n", "Factor", "Pearson", "Spearman", "Partial",
            "PRCC", "SRC");
    cJSON_ArrayForEach(f, s_get(j, "factors"))
        fprintf(o, "  %-24.24s %9s %9s %9s %9s %9s\n", s_s(f, "name", "?"),
                s_f4(a[0], sizeof a[0], s_d(f, "pearson")), s_f4(a[1], sizeof a[1], s_d(f, "spearman")),
                s_f4(a[2], sizeof a[2], s_d(f, "partial")), s_f4(a[3], sizeof a[3], s_d(f, "partial_rank")),
                s_f4(a[4], sizeof a[4], s_d(f, "src")));
}

static void s_input_corr(const cJSON *j, FILE *o)
{
    const cJSON *p;
    char a[3][24];
    fprintf(o, "Input correlations over %.0f rows (%s)\n", s_d(j, "n"), s_s(j, "method", "?"));
    fprintf(o, "  %-16s %-16s %9s %9s %9s\n", "Factor", "with", "asked r", "Pearson", "Spearman");
    cJSON_ArrayForEach(p, s_get(j, "pairs"))
        fprintf(o, "  %-16.16s %-16.16s %9s %9s %9s\n", s_s(p, "a", "?"), s_s(p, "b", "?"),
                s_f4(a[0], sizeof a[0], s_d(p, "r")), s_f4(a[1], sizeof a[1], s_d(p, "pearson")),
                s_f4(a[2], sizeof a[2], s_d(p, "spearman")));
}

int tables_more_render(const char *k, const cJSON *j, FILE *o)
{
    if (strcmp(k, "weighted_mean") == 0)
        s_weighted(j, o);
    else if (strcmp(k, "sensitivity") == 0)
        s_sensitivity(j, o);
    else if (strcmp(k, "input_correlations") == 0)
        s_input_corr(j, o);
    else
        return TS_EINVAL;
    return TS_OK;
}
