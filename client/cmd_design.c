/* cmd_design.c - `tsimoa design`: list the orthogonal-array catalogue,
 * print one array, or print the rows a study file would fly (num/oa.h,
 * core/study.h). */
#include "client/cli_args.h"
#include "client/commands.h"

#include "base/dtoa.h"
#include "base/err.h"
#include "num/oa.h"
#include "core/optspec.h"
#include "core/study.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { FMT_TEXT, FMT_CSV, FMT_JSON };

static void s_help(FILE *f)
{
    fprintf(f,
            "usage: tsimoa design --list [--json]\n"
            "       tsimoa design NAME [--csv|--json]\n"
            "       tsimoa design --study FILE [--csv|--json] [--first N] [--count N]\n"
            "\n"
            "--list      every orthogonal array: name, runs, columns and their levels\n"
            "NAME        print that array (levels 1-based, as in the report), e.g. L27\n"
            "--study F   print the rows the study file F would produce (docs/STUDY.md):\n"
            "            text shows the varied inputs, --csv and --json every input\n"
            "--first N, --count N   only rows N .. N+count-1 (0-based)\n");
}

static int s_list(int fmt)
{
    if (fmt == FMT_JSON) {
        printf("[");
        for (size_t i = 0; i < oa_catalogue_count(); i++) {
            const oa_info *e = oa_catalogue_at(i);
            printf("%s{\"name\":\"%s\",\"display\":\"%s\",\"runs\":%d,\"columns\":%d,\"levels\":{",
                   i ? "," : "", e->name, e->display, e->runs, e->ncols);
            for (int L = 2, first = 1; L <= 5; L++)
                if (e->ncols_by_level[L]) {
                    printf("%s\"%d\":%d", first ? "" : ",", L, e->ncols_by_level[L]);
                    first = 0;
                }
            printf("},\"source\":\"%s\"}", e->source);
        }
        printf("]\n");
        return TS_EXIT_OK;
    }
    if (fmt == FMT_CSV)
        printf("name,display,runs,columns,source\n");
    else
        printf("%-6s %-15s %4s %7s  %s\n", "name", "array", "runs", "columns", "construction");
    for (size_t i = 0; i < oa_catalogue_count(); i++) {
        const oa_info *e = oa_catalogue_at(i);
        if (fmt == FMT_CSV)
            printf("%s,%s,%d,%d,\"%s\"\n", e->name, e->display, e->runs, e->ncols, e->source);
        else
            printf("%-6s %-15s %4d %7d  %s\n", e->name, e->display, e->runs, e->ncols, e->source);
    }
    return TS_EXIT_OK;
}

static int s_array(const char *name, int fmt)
{
    oa_t *a = NULL;
    char err[TS_ERRLEN];
    if (oa_new(name, &a, err, sizeof err)) {
        fprintf(stderr, "tsimoa design: %s\n", err);
        return TS_EXIT_USAGE;
    }
    if (fmt == FMT_JSON) {
        printf("{\"name\":\"%s\",\"display\":\"%s\",\"runs\":%d,\"columns\":%d,\"levels\":[",
               a->name, a->display, a->runs, a->ncols);
        for (int c = 0; c < a->ncols; c++)
            printf("%s%d", c ? "," : "", a->col_levels[c]);
        printf("],\"rows\":[");
        for (int r = 0; r < a->runs; r++) {
            printf("%s[", r ? "," : "");
            for (int c = 0; c < a->ncols; c++)
                printf("%s%d", c ? "," : "", oa_at(a, r, c) + 1);
            printf("]");
        }
        printf("]}\n");
    } else if (fmt == FMT_CSV) {
        printf("run");
        for (int c = 0; c < a->ncols; c++)
            printf(",c%d", c + 1);
        printf("\n");
        for (int r = 0; r < a->runs; r++) {
            printf("%d", r + 1);
            for (int c = 0; c < a->ncols; c++)
                printf(",%d", oa_at(a, r, c) + 1);
            printf("\n");
        }
    } else {
        int w = a->ncols > 9 ? 3 : 2;
        printf("%s: %d runs, %d columns\n\n%4s ", a->display, a->runs, a->ncols, "run");
        for (int c = 0; c < a->ncols; c++)
            printf("%*d", w, c + 1);
        printf("\n");
        for (int r = 0; r < a->runs; r++) {
            printf("%4d ", r + 1);
            for (int c = 0; c < a->ncols; c++)
                printf("%*d", w, oa_at(a, r, c) + 1);
            printf("\n");
        }
    }
    oa_destroy(&a);
    return TS_EXIT_OK;
}

/* Read a whole file (at most max bytes) into a malloc'd buffer. */
static char *s_read_file(const char *path, size_t max, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    size_t n;
    if (!f) {
        fprintf(stderr, "tsimoa design: cannot open '%s': %s\n", path, strerror(errno));
        return NULL;
    }
    buf = malloc(max + 1);
    if (!buf) {
        fclose(f);
        fprintf(stderr, "tsimoa design: out of memory\n");
        return NULL;
    }
    n = fread(buf, 1, max + 1, f);
    if (ferror(f)) {
        fprintf(stderr, "tsimoa design: reading '%s': %s\n", path, strerror(errno));
        fclose(f);
        free(buf);
        return NULL;
    }
    fclose(f);
    if (n > max) {
        fprintf(stderr, "tsimoa design: '%s' is larger than %zu bytes\n", path, max);
        free(buf);
        return NULL;
    }
    buf[n] = '\0';
    *len = n;
    return buf;
}

/* a CSV field: the double exactly (shortest round-trip), empty for NaN */
static void s_print_num(double v)
{
    char buf[DTOA_BUFSIZE];
    if (!isnan(v)) {
        dtoa_shortest(v, buf);
        fputs(buf, stdout);
    }
}

static void s_summary(const study_t *s)
{
    const study_design *d = study_get_design(s);
    const study_design *in = study_get_inner(s);
    printf("study %s: kind %s, model %s, %llu row%s\n", study_name(s),
           study_kind_name(study_get_kind(s)), study_model(s)->name,
           (unsigned long long)study_nrows(s), study_nrows(s) == 1 ? "" : "s");
    for (int pass = 0; pass < 2; pass++) {
        const study_design *x = pass ? d : in;
        if (!x)
            continue;
        if (x->array[0]) {
            printf("%s%s, ", in ? (pass ? "outer " : "inner ") : "", x->array);
            if (x->rotation)
                printf("rotation %d, ", x->rotation);
            printf("columns:");
            for (size_t f = 0; f < x->nfactors; f++)
                printf(" %s=%d", x->factors[f].name, x->factors[f].column + 1);
            printf("; unassigned:");
            for (int c = 0, any = 0; c < x->ncols; c++)
                if (x->col_factor[c] < 0) {
                    printf(" %d", c + 1);
                    any = 1;
                } else if (c == x->ncols - 1 && !any) {
                    printf(" none");
                }
            printf("\n");
            for (size_t f = 0; f < x->nfactors; f++) {
                printf("  %-12s levels", x->factors[f].name);
                for (int l = 0; l < x->factors[f].nlevels; l++)
                    printf(" %.10g", x->factors[f].levels[l]);
                printf("\n");
            }
        }
    }
    if (d->samples && d->points == STUDY_POINTS_RANDOM)
        printf("samples %llu, seed %llu\n", (unsigned long long)d->samples, (unsigned long long)d->seed);
    else if (d->samples)
        printf("samples %llu, %s points\n", (unsigned long long)d->samples,
               d->points == STUDY_POINTS_SOBOL ? "sobol" : d->points == STUDY_POINTS_HALTON ? "halton"
                                                                                          : "reversehalton");
}

static int s_campaign(const study_t *s, int fmt)
{
    size_t n = study_nchildren(s);
    const study_compare *c = study_get_compare(s);
    char err[TS_ERRLEN];
    if (fmt == FMT_JSON)
        printf("{\"name\":\"%s\",\"kind\":\"campaign\",\"children\":[", study_name(s));
    else
        printf("campaign %s: %zu children\n", study_name(s), n);
    for (size_t i = 0; i < n; i++) {
        char *txt = NULL;
        study_t *ch = NULL;
        if (study_child_spec(s, i, &txt, err, sizeof err) ||
            study_parse(txt, strlen(txt), NULL, &ch, err, sizeof err)) {
            free(txt);
            fprintf(stderr, "tsimoa design: %s\n", err);
            return TS_EXIT_USAGE;
        }
        if (fmt == FMT_JSON)
            printf("%s{\"group\":\"%s\",\"rows\":%llu,\"spec\":%s}", i ? "," : "",
                   study_child_group(s, i), (unsigned long long)study_nrows(ch), txt);
        else
            printf("  %-4s %-28s kind %-6s %8llu row%s\n", study_child_group(s, i), study_name(ch),
                   study_kind_name(study_get_kind(ch)), (unsigned long long)study_nrows(ch),
                   study_nrows(ch) == 1 ? "" : "s");
        study_destroy(&ch);
        free(txt);
    }
    if (fmt == FMT_JSON) {
        printf("]");
        if (c)
            printf(",\"compare\":{\"test\":\"%s\",\"statistic\":\"%s\",\"response\":\"%s\","
                   "\"groups\":[\"%s\",\"%s\"]}", c->test, c->statistic, c->response, c->group_a,
                   c->group_b);
        printf("}\n");
    } else if (c) {
        printf("compare: %s t-test of the %s of %s between %s and %s\n", c->test, c->statistic,
               c->response, c->group_a, c->group_b);
    }
    return TS_EXIT_OK;
}

/* The inputs the text view of a study's rows shows, as model parameter
 * indices: a robust study's control factors that are not also noise
 * factors (they change from one inner row to the next), then the factors
 * of the (outer) design. Returns how many. */
static size_t s_text_columns(const study_t *s, size_t *cols)
{
    const study_design *d = study_get_design(s), *in = study_get_inner(s);
    size_t n = 0;
    if (in)
        for (size_t f = 0; f < in->nfactors; f++) {
            int noise = 0;
            for (size_t g = 0; g < d->nfactors; g++)
                noise |= d->factors[g].param == in->factors[f].param;
            if (!noise)
                cols[n++] = (size_t)in->factors[f].param;
        }
    for (size_t f = 0; f < d->nfactors; f++)
        cols[n++] = (size_t)d->factors[f].param;
    return n;
}

/* explore and optimize have no rows of their own: each design point flies
 * as an L27 oa study (a child). Say so, and show the points: explore's
 * whole plan, optimize's variables and start (its later points come from
 * the solve). */
static int s_points(const study_t *s, const char *text, size_t len, int fmt)
{
    char err[TS_ERRLEN];
    optspec_t *o = NULL;
    if (fmt != FMT_TEXT) {
        fprintf(stderr,
                "tsimoa design: study %s (kind %s) has no rows of its own: --csv and --json print "
                "rows; leave them out to see its points\n",
                study_name(s), study_kind_name(study_get_kind(s)));
        return TS_EXIT_USAGE;
    }
    if (optspec_parse(text, len, &o, err, sizeof err)) {
        fprintf(stderr, "tsimoa design: %s\n", err);
        return TS_EXIT_USAGE;
    }
    printf("study %s: kind %s, model %s, no rows of its own: each design point flies as an "
           "L27 oa study of 27 rows (a child study)\n",
           study_name(s), study_kind_name(study_get_kind(s)), study_model(s)->name);
    if (optspec_kind_of(o) == OPTSPEC_EXPLORE) {
        const explore_plan *p = optspec_explore(o);
        size_t n = explore_count(p);
        double *x = malloc(sizeof(double) * (p->nfactors ? p->nfactors : 1));
        if (!x) {
            optspec_destroy(&o);
            return TS_EXIT_FAIL;
        }
        printf("%zu point%s (%zu rows)\n\n   point", n, n == 1 ? "" : "s", n * 27);
        for (size_t f = 0; f < p->nfactors; f++)
            printf(" %14s", p->factors[f].name);
        putchar('\n');
        for (size_t i = 0; i < n; i++) {
            explore_point(p, i, x);
            printf("%8zu", i + 1);
            for (size_t f = 0; f < p->nfactors; f++)
                printf(" %14.8g", x[f]);
            putchar('\n');
        }
        free(x);
    } else {
        const cdsp_problem *c = optspec_cdsp(o);
        printf("the points follow the solve from the start, n + 1 a batch (2n + 1 with central differences)\n\n");
        printf("%-14s %14s %14s %14s\n", "variable", "lo", "hi", "start");
        for (size_t v = 0; v < c->nvars; v++)
            printf("%-14s %14.8g %14.8g %14.8g\n", c->vars[v].name, c->vars[v].lo, c->vars[v].hi,
                   c->vars[v].start);
    }
    optspec_destroy(&o);
    return TS_EXIT_OK;
}

static int s_study(const char *path, int fmt, unsigned long long first, long long count)
{
    size_t len = 0;
    char *text = s_read_file(path, STUDY_DEFAULT_MAX_SPEC_BYTES, &len);
    char err[TS_ERRLEN];
    study_t *s = NULL;
    const model_t *m;
    double *row;
    size_t *cols = NULL, ncols = 0;
    uint64_t n, end;
    int rc = TS_EXIT_OK;

    if (!text)
        return TS_EXIT_USAGE;
    if (study_parse(text, len, NULL, &s, err, sizeof err)) {
        fprintf(stderr, "tsimoa design: %s: %s\n", path, err);
        free(text);
        return TS_EXIT_USAGE;
    }
    if (study_get_kind(s) == STUDY_EXPLORE || study_get_kind(s) == STUDY_OPTIMIZE) {
        rc = s_points(s, text, len, fmt);
        free(text);
        study_destroy(&s);
        return rc;
    }
    free(text);
    if (study_get_kind(s) == STUDY_CAMPAIGN) {
        rc = s_campaign(s, fmt);
        study_destroy(&s);
        return rc;
    }
    m = study_model(s);
    n = study_nrows(s);
    if (first >= n && (first > 0 || n == 0)) {
        fprintf(stderr,
                "tsimoa design: --first %llu is past the study's last row (it has %llu rows, "
                "numbered from 0: give --first 0..%llu)\n",
                first, (unsigned long long)n, n ? (unsigned long long)(n - 1) : 0ULL);
        study_destroy(&s);
        return TS_EXIT_USAGE;
    }
    end = (count < 0 || (uint64_t)count > n - first) ? n : first + (uint64_t)count;
    row = malloc(sizeof(double) * m->nparams);
    cols = malloc(sizeof(size_t) * (m->nparams ? m->nparams : 1));
    if (row && cols)
        ncols = s_text_columns(s, cols);
    if (!row || !cols) {
        free(row);
        free(cols);
        study_destroy(&s);
        return TS_EXIT_FAIL;
    }
    if (fmt == FMT_TEXT) {
        const study_design *in = study_get_inner(s);
        s_summary(s);
        if (in)
            printf("(outer levels at the nominal; a control factor's noise is centred on each "
                   "inner row's value)\n");
        printf("\n%8s", "row");
        if (in)
            printf(" %5s %5s", "inner", "outer");
        for (size_t c = 0; c < ncols; c++)
            printf(" %14s", m->params[cols[c]].name);
        printf("\n");
    } else if (fmt == FMT_CSV) {
        printf("row");
        for (size_t p = 0; p < m->nparams; p++)
            printf(",%s", m->params[p].name);
        printf("\n");
    } else {
        printf("{\"name\":\"%s\",\"kind\":\"%s\",\"model\":\"%s\",\"rows\":%llu,\"inputs\":[",
               study_name(s), study_kind_name(study_get_kind(s)), m->name, (unsigned long long)n);
        for (size_t p = 0; p < m->nparams; p++)
            printf("%s\"%s\"", p ? "," : "", m->params[p].name);
        printf("],\"data\":[");
    }
    for (uint64_t i = first; i < end; i++) {
        if (study_rows(s, i, 1, row, err, sizeof err)) {
            fprintf(stderr, "tsimoa design: %s\n", err);
            rc = TS_EXIT_FAIL;
            break;
        }
        if (fmt == FMT_TEXT) {
            const study_design *in = study_get_inner(s);
            printf("%8llu", (unsigned long long)i);
            if (in)
                printf(" %5llu %5llu", (unsigned long long)(i / study_n_outer(s) + 1),
                       (unsigned long long)(i % study_n_outer(s) + 1));
            for (size_t c = 0; c < ncols; c++)
                printf(" %14.8g", row[cols[c]]);
            printf("\n");
        } else if (fmt == FMT_CSV) {
            printf("%llu", (unsigned long long)i);
            for (size_t p = 0; p < m->nparams; p++) {
                printf(",");
                s_print_num(row[p]);
            }
            printf("\n");
        } else {
            printf("%s{\"row\":%llu,\"in\":[", i > first ? "," : "", (unsigned long long)i);
            for (size_t p = 0; p < m->nparams; p++) {
                if (p)
                    printf(",");
                if (isnan(row[p]))
                    printf("null");
                else
                    printf("%.17g", row[p]);
            }
            printf("]}");
        }
    }
    if (fmt == FMT_JSON)
        printf("]}\n");
    free(row);
    free(cols);
    study_destroy(&s);
    return rc;
}

int cmd_design(int argc, char **argv, const cli_global *g)
{
    int fmt = g->json ? FMT_JSON : FMT_TEXT, list = 0, csv = 0, json = 0;
    const char *name = NULL, *study = NULL;
    unsigned long long first = 0;
    long long count = -1;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            s_help(stdout);
            return TS_EXIT_OK;
        } else if (strcmp(a, "--list") == 0) {
            list = 1;
        } else if (strcmp(a, "--csv") == 0) {
            fmt = FMT_CSV;
            csv = 1;
        } else if (strcmp(a, "--json") == 0) {
            fmt = FMT_JSON;
            json = 1;
        } else if (strcmp(a, "--study") == 0 && i + 1 < argc) {
            study = argv[++i];
        } else if ((strcmp(a, "--first") == 0 || strcmp(a, "--count") == 0) && i + 1 < argc) {
            char *end;
            long long v;
            errno = 0;
            v = strtoll(argv[++i], &end, 10);
            if (*end || end == argv[i] || cli_spaced(argv[i]) || v < 0 || errno == ERANGE) {
                fprintf(stderr, "tsimoa design: %s takes a whole number from 0 to %lld (got '%s')\n",
                        a, LLONG_MAX, argv[i]);
                return TS_EXIT_USAGE;
            }
            if (a[2] == 'f')
                first = (unsigned long long)v;
            else
                count = v;
        } else if (a[0] == '-') {
            fprintf(stderr, "tsimoa design: unknown or incomplete option '%s' (try 'tsimoa design --help')\n", a);
            return TS_EXIT_USAGE;
        } else if (!name) {
            name = a;
        } else {
            fprintf(stderr, "tsimoa design: one array name only (got '%s' and '%s')\n", name, a);
            return TS_EXIT_USAGE;
        }
    }
    if (csv && json) {
        fprintf(stderr, "tsimoa design: --csv or --json, not both\n");
        return TS_EXIT_USAGE;
    }
    if (list + !!name + !!study != 1) {
        fprintf(stderr, "tsimoa design: give one of --list, an array NAME (e.g. L27) or --study FILE "
                        "(try 'tsimoa design --help')\n");
        return TS_EXIT_USAGE;
    }
    if (list)
        return s_list(fmt);
    if (name)
        return s_array(name, fmt);
    return s_study(study, fmt, first, count);
}
