/* cmd_analyze.c - `tsimoa analyze`: statistics, ANOVA, SN ratios and
 * robust-design response tables of any CSV of experiment results (one row
 * per run), like Minitab's Taguchi analysis; and `--compare` for Welch's
 * t-test between two files. All numbers come from the core library
 * (num/anova.c, stats.c, sn.c, robust.c, welch.c); the text is
 * core/tables.c's rendering of the same JSON that --json prints. */
#include "client/analyze_input.h"
#include "client/cli_args.h"
#include "client/commands.h"
#include "num/anova.h"
#include "core/csv.h"
#include "base/err.h"
#include "num/robust.h"
#include "num/sn.h"
#include "num/stats.h"
#include "core/tables.h"
#include "num/welch.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAXF 64
#define MAXR 256
#define MAXSN 16
#define MAXPRED 16

static void s_help(FILE *f)
{
    fprintf(f,
            "usage: tsimoa analyze FILE.csv [--design NAME] [--factor NAME=COLUMN ...]\n"
            "                      --response COLUMN[,COLUMN...]\n"
            "                      [--pool NAME,...|--auto-pool] [--alpha A] [--sn TYPE[:TARGET]]...\n"
            "                      [--target T] [--predict L1,L2,...] [--json]\n"
            "       tsimoa analyze --compare FILE_A FILE_B --response COLUMN [--json]\n"
            "\n"
            "Reads a CSV with a header line, one row per run, and prints the statistics of\n"
            "the response, the ANOVA of the factors (Table 4.9 layout), SN ratios and, with\n"
            "several response columns (one per outer-array run or replicate), the\n"
            "robust-design tables: per-row mean, sigma and SN (Table 4.12), response tables\n"
            "with Delta and Rank (Table 4.13) and their ANOVA (Table 4.14).\n"
            "\n"
            "  --factor NAME=COLUMN  factor NAME's levels are in CSV column COLUMN (a header\n"
            "                        name or a 1-based number); codes 1..k, or any values,\n"
            "                        which are numbered 1..k in ascending order. Columns of\n"
            "                        the array that carry no factor need not be given: they\n"
            "                        are part of the error.\n"
            "  --design NAME         the orthogonal array (tsimoa design --list): then COLUMN in\n"
            "                        --factor is the array's column number, the CSV has one row\n"
            "                        per run (in order, or numbered by a 'run' column), and a\n"
            "                        CSV column named like a factor must match the array\n"
            "  --response COLUMN     the response column; several (comma-separated or repeated)\n"
            "                        make a robust-design (inner x outer) analysis\n"
            "  --pool NAME,...       pool these factors into the error\n"
            "  --auto-pool           pool up (Ross 1988): pool the smallest factor while it is\n"
            "                        not significant at --alpha (default 0.05)\n"
            "  --sn TYPE[:TARGET]    ntb:TARGET (Eq. 2.4), ntb1, ntb2, stb, ltb; repeatable\n"
            "  --predict L1,L2,...   robust: the additive-model prediction at these levels (one\n"
            "                        per factor, in --factor order); repeatable\n"
            "  --target T            robust: target of the mean, for its recommended levels\n"
            "                        (default: the first ntb target)\n"
            "  --compare A B         Welch's t-test of the response column of two files\n"
            "  --json                print the JSON the broker would store\n"
            "\n"
            "Example: tsimoa analyze conf/examples/table25.csv --factor A=A --factor B=B\n"
            "         --factor C=C --response y        (Table 2.6)\n");
}

/* "3,1,3": one 1-based level per factor, in the order of --factor. */
static int s_parse_levels(const char *text, int nfac, int *lv, char *err, size_t errlen)
{
    const char *p = text;
    int k = 0;

    while (*p) {
        char *end;
        long v = strtol(p, &end, 10);
        if (end == p || isspace((unsigned char)*p) || (*end && *end != ',') || v < 1 ||
            v > ANOVA_MAXLEVELS)
            return ts_err(err, errlen, TS_EINVAL,
                          "'%s' must list one level code (1, 2, ...) per factor, e.g. 3,1,3", text);
        if (k >= nfac)
            return ts_err(err, errlen, TS_EINVAL, "'%s' has more levels than the %d factors", text, nfac);
        lv[k++] = (int)v;
        p = *end ? end + 1 : end;
    }
    if (k != nfac)
        return ts_err(err, errlen, TS_EINVAL, "'%s' gives %d levels for %d factors", text, k, nfac);
    return TS_OK;
}

static int s_split_add(const char *list, char **out, int *n, int max, const char *what,
                       char *err, size_t errlen)
{
    const char *p = list;

    while (*p) {
        const char *q = strchr(p, ',');
        size_t len = q ? (size_t)(q - p) : strlen(p);
        if (len == 0)
            return ts_err(err, errlen, TS_EINVAL, "%s '%s' has an empty name", what, list);
        if (*n >= max)
            return ts_err(err, errlen, TS_ELIMIT, "at most %d %s", max, what);
        out[*n] = strndup(p, len);
        if (!out[*n])
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
        (*n)++;
        if (q && !q[1]) /* "a," ends on an empty name, as ",a" starts on one */
            return ts_err(err, errlen, TS_EINVAL, "%s '%s' has an empty name", what, list);
        p = q ? q + 1 : p + len;
    }
    return TS_OK;
}

static int s_compare(const char *fa, const char *fb, const char *resp, int json)
{
    char err[2 * TS_ERRLEN];
    csv_t *ca = NULL, *cb = NULL;
    double *a = NULL, *b = NULL;
    welch_result w;
    cJSON *o = NULL;
    int rc = TS_EXIT_USAGE, ia, ib;

    if (!(ca = analyze_load(fa, err, sizeof err)) || !(cb = analyze_load(fb, err, sizeof err)))
        goto out;
    ia = csv_find(ca, resp);
    ib = csv_find(cb, resp);
    if (ia < 0 || ib < 0) {
        snprintf(err, sizeof err, "%s has no column '%s' (give --response a header name)",
                 ia < 0 ? fa : fb, resp);
        goto out;
    }
    a = malloc((csv_nrows(ca) + 1) * sizeof *a);
    b = malloc((csv_nrows(cb) + 1) * sizeof *b);
    if (!a || !b) {
        snprintf(err, sizeof err, "out of memory");
        goto out;
    }
    {
        char sub[TS_ERRLEN];
        if (csv_column_double(ca, (size_t)ia, a, sub, sizeof sub)) {
            snprintf(err, sizeof err, "%s: %s", fa, sub);
            goto out;
        }
        if (csv_column_double(cb, (size_t)ib, b, sub, sizeof sub)) {
            snprintf(err, sizeof err, "%s: %s", fb, sub);
            goto out;
        }
    }
    {
        char sub[TS_ERRLEN / 2];
        if (welch_test(a, csv_nrows(ca), b, csv_nrows(cb), &w, sub, sizeof sub)) {
            snprintf(err, sizeof err, "%s (A: %.350s, B: %.350s)", sub, fa, fb);
            goto out;
        }
    }
    o = welch_json(&w, fa, fb, resp);
    if (!o) {
        snprintf(err, sizeof err, "out of memory");
        goto out;
    }
    if (json) {
        char *s = cJSON_Print(o);
        if (s)
            printf("%s\n", s);
        free(s);
    } else {
        tables_render(o, stdout);
    }
    rc = TS_EXIT_OK;
out:
    if (rc)
        fprintf(stderr, "tsimoa analyze: %s\n", err);
    cJSON_Delete(o);
    free(a);
    free(b);
    csv_destroy(&ca);
    csv_destroy(&cb);
    return rc;
}

/* The values of a factor column's level codes 1..nl, appended to arr as
 * one array: numbers as numbered (values[]), text levels as written (the
 * first cell of each code). */
static void s_level_values(const csv_t *c, int col, const int *code, size_t n,
                           const double *values, int nl, cJSON *arr)
{
    cJSON *a = cJSON_CreateArray();
    const char *first = n ? csv_cell(c, 0, (size_t)col) : NULL;
    char *end = NULL;
    int text = first && (strtod(first, &end), end == first || *end);
    for (int l = 0; a && l < nl; l++) {
        size_t r = 0;
        while (text && r < n && code[r] != l + 1)
            r++;
        if (text && r < n)
            cJSON_AddItemToArray(a, cJSON_CreateString(csv_cell(c, r, (size_t)col)));
        else
            cJSON_AddItemToArray(a, cJSON_CreateNumber(values[l]));
    }
    cJSON_AddItemToArray(arr, a);
}

int cmd_analyze(int argc, char **argv, const cli_global *g)
{
    const char *file = NULL, *design = NULL, *cmp_a = NULL, *cmp_b = NULL;
    char *fname[MAXF] = { 0 }, *fcol[MAXF] = { 0 }, *resp[MAXR] = { 0 }, *pool[MAXF] = { 0 };
    int nfac = 0, nresp = 0, npool = 0, auto_pool = 0, json = g ? g->json : 0, nsn = 0;
    double alpha = ANOVA_DEFAULT_ALPHA, target = NAN;
    const char *not_cmp = NULL; /* the first option --compare does not take */
    int alpha_given = 0;
    sn_spec sn[MAXSN];
    const char *pred[MAXPRED];
    int npred = 0;
    char err[2 * TS_ERRLEN] = "";
    int rc = TS_EXIT_USAGE;
    csv_t *c = NULL;
    int *codes = NULL;
    double *y = NULL;
    cJSON *rep = NULL, *sections;
    anova_factor fac[MAXF] = { { 0 } };
    unsigned char poolflag[MAXF] = { 0 };

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            s_help(stdout);
            rc = TS_EXIT_OK;
            goto out;
        } else if (strcmp(a, "--json") == 0) {
            json = 1;
        } else if (strcmp(a, "--auto-pool") == 0) {
            auto_pool = 1;
            not_cmp = not_cmp ? not_cmp : a;
        } else if (strcmp(a, "--compare") == 0) {
            if (i + 2 >= argc || strncmp(argv[i + 1], "--", 2) == 0 ||
                strncmp(argv[i + 2], "--", 2) == 0) {
                snprintf(err, sizeof err, "--compare takes two files: --compare FILE_A FILE_B");
                goto out;
            }
            cmp_a = argv[++i];
            cmp_b = argv[++i];
        } else if (!v && (strcmp(a, "--design") == 0 || strcmp(a, "--factor") == 0 ||
                          strcmp(a, "--response") == 0 || strcmp(a, "--pool") == 0 ||
                          strcmp(a, "--alpha") == 0 || strcmp(a, "--target") == 0 ||
                          strcmp(a, "--sn") == 0 || strcmp(a, "--predict") == 0)) {
            snprintf(err, sizeof err, "%s needs a value (try 'tsimoa analyze --help')", a);
            goto out;
        } else if (strcmp(a, "--design") == 0) {
            not_cmp = not_cmp ? not_cmp : a;
            design = argv[++i];
        } else if (strcmp(a, "--factor") == 0) {
            not_cmp = not_cmp ? not_cmp : a;
            const char *eq = strchr(v, '=');
            if (!eq || eq == v || !eq[1]) {
                snprintf(err, sizeof err, "--factor takes NAME=COLUMN (e.g. --factor mass=2), got '%s'", v);
                goto out;
            }
            if (nfac >= MAXF) {
                snprintf(err, sizeof err, "at most %d factors", MAXF);
                goto out;
            }
            fname[nfac] = strndup(v, (size_t)(eq - v));
            fcol[nfac] = strdup(eq + 1);
            nfac++;
            i++;
        } else if (strcmp(a, "--response") == 0) {
            if (s_split_add(v, resp, &nresp, MAXR, "response columns", err, sizeof err))
                goto out;
            i++;
        } else if (strcmp(a, "--pool") == 0) {
            not_cmp = not_cmp ? not_cmp : a;
            if (s_split_add(v, pool, &npool, MAXF, "pooled factors", err, sizeof err))
                goto out;
            i++;
        } else if (strcmp(a, "--alpha") == 0) {
            not_cmp = not_cmp ? not_cmp : a;
            char *end;
            alpha = strtod(v, &end);
            alpha_given = 1;
            if (*end || cli_spaced(v) || !(alpha > 0 && alpha < 1)) {
                snprintf(err, sizeof err, "--alpha takes a significance level in (0, 1), e.g. 0.05 (got '%s')", v);
                goto out;
            }
            i++;
        } else if (strcmp(a, "--target") == 0) {
            not_cmp = not_cmp ? not_cmp : a;
            char *end;
            target = strtod(v, &end);
            if (*end || end == v || cli_spaced(v) || !isfinite(target)) {
                snprintf(err, sizeof err, "--target takes a finite number (got '%s')", v);
                goto out;
            }
            i++;
        } else if (strcmp(a, "--predict") == 0) {
            not_cmp = not_cmp ? not_cmp : a;
            if (npred >= MAXPRED) {
                snprintf(err, sizeof err, "at most %d --predict", MAXPRED);
                goto out;
            }
            pred[npred++] = v;
            i++;
        } else if (strcmp(a, "--sn") == 0) {
            not_cmp = not_cmp ? not_cmp : a;
            if (nsn >= MAXSN) {
                snprintf(err, sizeof err, "at most %d --sn", MAXSN);
                goto out;
            }
            if (sn_parse(v, &sn[nsn], err, sizeof err))
                goto out;
            nsn++;
            i++;
        } else if (a[0] == '-') {
            snprintf(err, sizeof err, "unknown option '%s' (try 'tsimoa analyze --help')", a);
            goto out;
        } else if (!file) {
            file = a;
        } else {
            snprintf(err, sizeof err, "one CSV file at a time (got '%s' and '%s'); --compare takes two", file, a);
            goto out;
        }
    }
    if (nresp == 0) {
        snprintf(err, sizeof err, "--response COLUMN is required (the column of results to analyse)");
        goto out;
    }
    if (cmp_a) {
        if (file || not_cmp) {
            snprintf(err, sizeof err, "--compare takes only the two files and --response (and "
                     "--json); drop %s%s%s", file ? "'" : "", file ? file : not_cmp, file ? "'" : "");
            goto out;
        }
        if (nresp != 1) {
            snprintf(err, sizeof err, "--compare takes one response column");
            goto out;
        }
        rc = s_compare(cmp_a, cmp_b, resp[0], json);
        err[0] = '\0';
        goto out;
    }
    if (!file) {
        snprintf(err, sizeof err, "no CSV file given (try 'tsimoa analyze --help')");
        goto out;
    }
    for (int f = 0; f < nfac; f++)
        for (int h = 0; h < f; h++)
            if (strcmp(fname[f], fname[h]) == 0) {
                snprintf(err, sizeof err, "factor '%s' is given twice (--factor %s=%s and "
                         "--factor %s=%s); name each factor once", fname[f], fname[h], fcol[h],
                         fname[f], fcol[f]);
                goto out;
            }
    if (npool && auto_pool) {
        snprintf(err, sizeof err, "give either --pool NAME,... or --auto-pool, not both");
        goto out;
    }
    if ((alpha_given || design) && nfac == 0) {
        snprintf(err, sizeof err, "%s goes with the factors of an ANOVA: give them with "
                                  "--factor NAME=COLUMN", design ? "--design" : "--alpha");
        goto out;
    }
    if (auto_pool && nfac == 0) {
        snprintf(err, sizeof err, "--auto-pool pools the factors of an ANOVA: give them with "
                                  "--factor NAME=COLUMN");
        goto out;
    }
    if (nresp == 1 && (npred || isfinite(target))) {
        snprintf(err, sizeof err, "%s is for a robust-design analysis: give several response "
                                  "columns (--response y1,y2,...: one per outer run or replicate)",
                 npred ? "--predict" : "--target");
        goto out;
    }
    if (!(c = analyze_load(file, err, sizeof err)))
        goto out;
    {
        size_t n = csv_nrows(c);
        int rcol[MAXR];
        anova_opts ao = { poolflag, auto_pool, alpha };
        double lvals[ANOVA_MAXLEVELS], pct_keep[STATS_NPCT];
        int nl;
        cJSON *flv = NULL; /* each factor's level values (numbers or text), code 1 first */

        if (n < 2) {
            snprintf(err, sizeof err, "%s has %zu data row(s); an analysis needs at least 2", file, n);
            goto out;
        }
        codes = calloc((size_t)(nfac ? nfac : 1) * n, sizeof *codes);
        y = calloc(n * (size_t)nresp, sizeof *y);
        rep = cJSON_CreateObject();
        if (!codes || !y || !rep) {
            snprintf(err, sizeof err, "out of memory");
            goto out;
        }
        cJSON_AddStringToObject(rep, "kind", "report");
        cJSON_AddStringToObject(rep, "file", file);
        sections = cJSON_AddArrayToObject(rep, "sections");
        for (int r = 0; r < nresp; r++) {
            char sub[TS_ERRLEN];
            rcol[r] = csv_find(c, resp[r]);
            if (rcol[r] < 0) {
                char cols[256] = "";
                for (size_t k = 0; k < csv_ncols(c) && strlen(cols) < 200; k++) {
                    strncat(cols, k ? ", " : "", sizeof cols - strlen(cols) - 1);
                    strncat(cols, csv_header(c, k), sizeof cols - strlen(cols) - 1);
                }
                snprintf(err, sizeof err, "%s has no column '%s' for --response (it has: %s)",
                         file, resp[r], cols);
                goto out;
            }
            for (int k = 0; k < r; k++)
                if (rcol[k] == rcol[r]) {
                    snprintf(err, sizeof err,
                             "response column '%s' is given twice (as '%s' and '%s'); name each "
                             "outer-array column once", csv_header(c, (size_t)rcol[r]), resp[k],
                             resp[r]);
                    goto out;
                }
            if (csv_column_double(c, (size_t)rcol[r], y + (size_t)r * n, sub, sizeof sub)) {
                snprintf(err, sizeof err, "%s: %s", file, sub);
                goto out;
            }
        }
        if (design) {
            if (analyze_design(design, c, file, nfac, fname, fcol, codes, y, nresp, err, sizeof err))
                goto out;
            for (int f = 0; f < nfac; f++) {
                fac[f].name = fname[f];
                fac[f].level = codes + (size_t)f * n;
            }
        }
        for (int f = 0; f < nfac && !design; f++) {
            int col = csv_find(c, fcol[f]);
            if (col < 0) {
                snprintf(err, sizeof err,
                         "factor '%s' is mapped to column '%s', which %s does not have",
                         fname[f], fcol[f], file);
                goto out;
            }
            for (int k = 0; k < f; k++)
                if (csv_find(c, fcol[k]) == col) {
                    snprintf(err, sizeof err,
                             "factors '%s' and '%s' are both on column '%s' of %s; give each its "
                             "own column", fname[k], fname[f], fcol[f], file);
                    goto out;
                }
            for (int r = 0; r < nresp; r++)
                if (col == rcol[r]) {
                    snprintf(err, sizeof err, "factor '%s' is mapped to the response column '%s'",
                             fname[f], fcol[f]);
                    goto out;
                }
            if (analyze_levels(c, col, file, codes + (size_t)f * n, lvals, &nl, err, sizeof err))
                goto out;
            if (f == 0)
                flv = cJSON_AddArrayToObject(rep, "x-factor-levels");
            s_level_values(c, col, codes + (size_t)f * n, n, lvals, nl, flv);
            fac[f].name = fname[f];
            fac[f].level = codes + (size_t)f * n;
        }
        for (int p = 0; p < npool; p++) {
            int found = -1;
            for (int f = 0; f < nfac; f++)
                if (strcmp(pool[p], fname[f]) == 0)
                    found = f;
            if (found < 0) {
                snprintf(err, sizeof err, "--pool %s: no factor of that name (give it with --factor)", pool[p]);
                goto out;
            }
            poolflag[found] = 1;
        }
        if (!isfinite(target))
            for (int s = 0; s < nsn; s++)
                if (sn[s].type == SN_NTB) {
                    target = sn[s].target;
                    break;
                }

        if (nresp == 1) {
            stats_acc acc;
            stats_summary sum;
            double pct[STATS_NPCT], pf[STATS_NPCT], *tmp = malloc(n * sizeof *tmp);
            if (!tmp) {
                snprintf(err, sizeof err, "out of memory");
                goto out;
            }
            stats_acc_init(&acc);
            stats_acc_add_array(&acc, y, n);
            stats_acc_summary(&acc, &sum);
            memcpy(tmp, y, n * sizeof *tmp);
            for (int k = 0; k < STATS_NPCT; k++)
                pf[k] = stats_pct_levels[k] / 100.0;
            stats_percentiles(tmp, n, pf, STATS_NPCT, pct, NULL, 0);
            free(tmp);
            /* with an ANOVA its description of data carries the percentiles */
            if (nfac == 0)
                cJSON_AddItemToArray(sections, stats_summary_json(resp[0], &sum, pct));
            else
                memcpy(pct_keep, pct, sizeof pct_keep);
            for (int s = 0; s < nsn; s++) {
                cJSON *o = cJSON_CreateObject();
                char lab[64], sub[TS_ERRLEN];
                double v;
                cJSON_AddStringToObject(o, "kind", "sn");
                cJSON_AddStringToObject(o, "label", sn_label(&sn[s], lab, sizeof lab));
                cJSON_AddStringToObject(o, "type", sn_type_name(sn[s].type));
                if (sn[s].type == SN_NTB)
                    cJSON_AddNumberToObject(o, "target", sn[s].target);
                cJSON_AddStringToObject(o, "response", resp[0]);
                cJSON_AddNumberToObject(o, "n", (double)n);
                if (sn_compute(&sn[s], y, n, &v, sub, sizeof sub) == TS_OK)
                    cJSON_AddNumberToObject(o, "value", v);
                else {
                    cJSON_AddNullToObject(o, "value");
                    cJSON_AddStringToObject(o, "why", sub);
                }
                cJSON_AddItemToArray(sections, o);
            }
            if (nfac > 0) {
                anova_result *ar = NULL;
                if (anova_compute(y, n, fac, (size_t)nfac, &ao, &ar, err, sizeof err)) {
                    analyze_prefix(err, sizeof err, file);
                    goto out;
                }
                {
                    cJSON *aj = anova_json(ar, resp[0]);
                    if (aj)
                        cJSON_ReplaceItemInObjectCaseSensitive(
                            aj, "data", stats_summary_json(resp[0], &ar->data, pct_keep));
                    cJSON_AddItemToArray(sections, aj);
                }
                anova_destroy(&ar);
            }
        } else {
            robust_input in;
            robust_result *rr = NULL;
            const double **rows = malloc(n * sizeof *rows);
            size_t *ny = malloc(n * sizeof *ny);
            double *byrow = malloc(n * (size_t)nresp * sizeof *byrow);
            char label[256];
            int ok;
            if (!rows || !ny || !byrow) {
                free(rows);
                free(ny);
                free(byrow);
                snprintf(err, sizeof err, "out of memory");
                goto out;
            }
            if (nfac == 0) {
                free(rows);
                free(ny);
                free(byrow);
                snprintf(err, sizeof err,
                         "several response columns make a robust-design analysis, which needs "
                         "the control factors: give them with --factor NAME=COLUMN");
                goto out;
            }
            for (size_t i = 0; i < n; i++) {
                for (int r = 0; r < nresp; r++)
                    byrow[i * (size_t)nresp + (size_t)r] = y[(size_t)r * n + i];
                rows[i] = byrow + i * (size_t)nresp;
                ny[i] = (size_t)nresp;
            }
            memset(&in, 0, sizeof in);
            in.nrows = n;
            in.nfactors = (size_t)nfac;
            in.factors = fac;
            in.y = rows;
            in.ny = ny;
            in.nsn = (size_t)nsn;
            in.sn = sn;
            in.target = target;
            in.anova = ao;
            ok = robust_compute(&in, &rr, err, sizeof err) == TS_OK;
            free(rows);
            free(ny);
            free(byrow);
            if (!ok) {
                analyze_prefix(err, sizeof err, file);
                goto out;
            }
            snprintf(label, sizeof label, "%s .. %s (%d columns)", resp[0], resp[nresp - 1], nresp);
            {
                cJSON *rj = robust_json(rr, label);
                /* the factors' values under their codes in the response tables */
                if (rj && flv)
                    cJSON_AddItemToObject(rj, "factor_levels", cJSON_Duplicate(flv, 1));
                for (int k = 0; k < npred; k++) {
                    int lv[MAXF];
                    cJSON *pj;
                    if (s_parse_levels(pred[k], nfac, lv, err, sizeof err) ||
                        !(pj = robust_prediction_json(rr, lv, err, sizeof err))) {
                        analyze_prefix(err, sizeof err, "--predict");
                        cJSON_Delete(rj);
                        robust_destroy(&rr);
                        goto out;
                    }
                    robust_json_add_prediction(rj, pj);
                }
                cJSON_AddItemToArray(sections, rj);
            }
            robust_destroy(&rr);
        }
    }
    cJSON_DeleteItemFromObjectCaseSensitive(rep, "x-factor-levels"); /* scratch, held by rep */
    if (json) {
        char *s = cJSON_Print(rep);
        if (!s) {
            snprintf(err, sizeof err, "out of memory");
            goto out;
        }
        printf("%s\n", s);
        free(s);
    } else if (tables_render(rep, stdout)) {
        snprintf(err, sizeof err, "writing the tables failed");
        goto out;
    }
    rc = TS_EXIT_OK;
out:
    if (rc && err[0])
        fprintf(stderr, "tsimoa analyze: %s\n", err);
    for (int i = 0; i < MAXF; i++) {
        free(fname[i]);
        free(fcol[i]);
        free(pool[i]);
    }
    for (int i = 0; i < MAXR; i++)
        free(resp[i]);
    free(codes);
    free(y);
    cJSON_Delete(rep);
    csv_destroy(&c);
    return rc;
}
