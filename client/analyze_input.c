/* analyze_input.c - reading the CSV of `tsimoa analyze` and checking it
 * against a design; see analyze_input.h. */
#include "client/analyze_input.h"
#include "num/anova.h"
#include "base/err.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAXFILE (256L * 1024 * 1024)

/* Turn the message in err into "prefix: message", in place. */
void analyze_prefix(char *err, size_t len, const char *prefix)
{
    size_t pl = strlen(prefix) + 2, el = strlen(err);

    if (pl + 1 >= len)
        return;
    if (pl + el + 1 > len)
        el = len - pl - 1;
    memmove(err + pl, err, el);
    err[pl + el] = '\0';
    memcpy(err, prefix, pl - 2);
    err[pl - 2] = ':';
    err[pl - 1] = ' ';
}

/* Read a whole file into a new buffer. */
static char *s_slurp(const char *path, size_t *len, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t cap = 0, n = 0;

    if (!f) {
        ts_err(err, errlen, TS_EIO, "cannot open '%s': %s", path, strerror(errno));
        return NULL;
    }
    for (;;) {
        size_t got;
        if (n + 65536 + 1 > cap) {
            size_t nc = cap ? 2 * cap : 65536 * 2;
            char *nb;
            if (nc > (size_t)MAXFILE) {
                ts_err(err, errlen, TS_ELIMIT, "'%s' is larger than %ld MiB", path, MAXFILE >> 20);
                free(buf);
                fclose(f);
                return NULL;
            }
            nb = realloc(buf, nc);
            if (!nb) {
                ts_err(err, errlen, TS_ENOMEM, "out of memory reading '%s'", path);
                free(buf);
                fclose(f);
                return NULL;
            }
            buf = nb;
            cap = nc;
        }
        got = fread(buf + n, 1, 65536, f);
        n += got;
        if (got < 65536)
            break;
    }
    if (ferror(f)) {
        int e = errno;
        if (e == EISDIR)
            ts_err(err, errlen, TS_EIO, "'%s' is a directory: give the CSV file of results", path);
        else
            ts_err(err, errlen, TS_EIO, "reading '%s' failed: %s", path, strerror(e));
        free(buf);
        fclose(f);
        return NULL;
    }
    fclose(f);
    buf[n] = '\0';
    *len = n;
    return buf;
}

csv_t *analyze_load(const char *path, char *err, size_t errlen)
{
    size_t len;
    char *text = s_slurp(path, &len, err, errlen);
    csv_t *c = NULL;
    char sub[TS_ERRLEN];

    if (!text)
        return NULL;
    if (csv_parse(text, len, &c, sub, sizeof sub))
        ts_err(err, errlen, TS_EINVAL, "%s: %s", path, sub);
    free(text);
    return c;
}

/* Level codes of CSV column col: distinct values in ascending order are
 * numbered 1..k (so codes 1..k stay as they are). */
int analyze_levels(const csv_t *c, int col, const char *path, int *code, double *values,
                    int *nlev, char *err, size_t errlen)
{
    size_t n = csv_nrows(c);
    double *v = malloc((n ? n : 1) * sizeof *v);
    char sub[TS_ERRLEN];
    int k = 0;

    if (!v)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    if (csv_column_double(c, (size_t)col, v, sub, sizeof sub)) {
        /* text levels ('none', 'low', 'high'): numbered 1..k in the order
         * they first appear (an array's first run holds level 1) */
        const char *names[ANOVA_MAXLEVELS];
        free(v);
        for (size_t i = 0; i < n; i++) {
            const char *t = csv_cell(c, i, (size_t)col);
            int l = 0;
            if (!t || !*t)
                return ts_err(err, errlen, TS_EINVAL, "%s: column '%s', row %zu is empty; give "
                              "every run its level", path, csv_header(c, (size_t)col), i + 1);
            while (l < k && strcmp(names[l], t) != 0)
                l++;
            if (l == k) {
                if (k == ANOVA_MAXLEVELS)
                    return ts_err(err, errlen, TS_EINVAL,
                                  "%s: column '%s' has more than %d distinct values; is it really "
                                  "a factor's levels?", path, csv_header(c, (size_t)col), ANOVA_MAXLEVELS);
                names[k] = t;
                values[k] = k + 1;
                k++;
            }
            code[i] = l + 1;
        }
        *nlev = k;
        return TS_OK;
    }
    for (size_t i = 0; i < n; i++) {
        int found = 0;
        for (int l = 0; l < k; l++)
            if (values[l] == v[i])
                found = 1;
        if (!found) {
            if (k == ANOVA_MAXLEVELS) {
                free(v);
                return ts_err(err, errlen, TS_EINVAL,
                              "%s: column '%s' has more than %d distinct values; is it really "
                              "a factor's levels?",
                              path, csv_header(c, (size_t)col), ANOVA_MAXLEVELS);
            }
            values[k++] = v[i];
        }
    }
    for (int a = 1; a < k; a++)
        for (int b = a; b > 0 && values[b - 1] > values[b]; b--) {
            double t = values[b];
            values[b] = values[b - 1];
            values[b - 1] = t;
        }
    for (size_t i = 0; i < n; i++)
        for (int l = 0; l < k; l++)
            if (values[l] == v[i])
                code[i] = l + 1;
    *nlev = k;
    free(v);
    return TS_OK;
}

/* --design: factor f sits on array column fcol[f] (1-based); the CSV has
 * one row per run, in the array's order or numbered by a "run" column; a
 * CSV column named like a factor must hold that array column's levels.
 * Fills codes[f * n + run] from the array and puts y (nresp columns of n)
 * in run order. */
int analyze_design(const char *design, const csv_t *c, const char *file, int nfac,
                    char **fname, char **fcol, int *codes, double *y, int nresp, char *err,
                    size_t errlen)
{
    oa_t *a = NULL;
    size_t n = csv_nrows(c);
    size_t *perm = NULL, *line_of = NULL;
    double *tmp = NULL, lvals[ANOVA_MAXLEVELS];
    int *csvc = NULL, used[OA_MAX_COLS + 1] = { 0 };
    char sub[TS_ERRLEN];
    int rc, runcol;

    if ((rc = oa_new(design, &a, sub, sizeof sub)))
        return ts_err(err, errlen, TS_EINVAL, "--design %s: %s", design, sub);
    if (n != (size_t)a->runs) {
        rc = ts_err(err, errlen, TS_EINVAL,
                    "%s has %zu data rows but %s has %d runs: give one row per run, in the "
                    "array's order or numbered by a run column",
                    file, n, a->name, a->runs);
        goto out;
    }
    perm = calloc(n, sizeof *perm);
    line_of = calloc(n, sizeof *line_of);
    tmp = calloc(n, sizeof *tmp);
    csvc = calloc(n, sizeof *csvc);
    if (!perm || !line_of || !tmp || !csvc) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto out;
    }
    for (size_t i = 0; i < n; i++)
        perm[i] = i;
    runcol = csv_find(c, "run");
    if (runcol >= 0) {
        if ((rc = csv_column_double(c, (size_t)runcol, tmp, sub, sizeof sub))) {
            rc = ts_err(err, errlen, TS_EINVAL, "%s: %s", file, sub);
            goto out;
        }
        for (size_t i = 0; i < n; i++) {
            double r = tmp[i];
            size_t k;
            if (r != floor(r) || r < 1 || r > a->runs) {
                rc = ts_err(err, errlen, TS_EINVAL,
                            "%s: line %zu, column '%s': %g is not a run of %s (1..%d)", file,
                            csv_line(c, i), csv_header(c, (size_t)runcol), r, a->name, a->runs);
                goto out;
            }
            k = (size_t)r - 1;
            if (line_of[k]) {
                rc = ts_err(err, errlen, TS_EINVAL,
                            "%s: line %zu, column '%s': run %zu appears twice (also on line %zu)",
                            file, csv_line(c, i), csv_header(c, (size_t)runcol), k + 1, line_of[k]);
                goto out;
            }
            line_of[k] = csv_line(c, i);
            perm[k] = i;
        }
    }
    for (int r = 0; r < nresp; r++) {
        for (size_t i = 0; i < n; i++)
            tmp[i] = y[(size_t)r * n + perm[i]];
        memcpy(y + (size_t)r * n, tmp, n * sizeof *tmp);
    }
    for (int f = 0; f < nfac; f++) {
        char *end;
        long k = strtol(fcol[f], &end, 10);
        int named, nl;
        if (*end || end == fcol[f] || isspace((unsigned char)fcol[f][0]) || k < 1 ||
            k > a->ncols) {
            rc = ts_err(err, errlen, TS_EINVAL,
                        "factor '%s' is mapped to column '%s', but %s has columns 1..%d (with "
                        "--design, COLUMN is the array's column number)",
                        fname[f], fcol[f], a->name, a->ncols);
            goto out;
        }
        if (used[k]) {
            rc = ts_err(err, errlen, TS_EINVAL,
                        "factors '%s' and '%s' are both on column %ld of %s; give each its own column",
                        fname[used[k] - 1], fname[f], k, a->name);
            goto out;
        }
        used[k] = f + 1;
        for (size_t i = 0; i < n; i++)
            codes[(size_t)f * n + i] = oa_at(a, (int)i, (int)k - 1) + 1;
        named = csv_find(c, fname[f]);
        if (named < 0 || strspn(fname[f], "0123456789") == strlen(fname[f]))
            continue;
        if ((rc = analyze_levels(c, named, file, csvc, lvals, &nl, err, errlen)))
            goto out;
        for (size_t i = 0; i < n; i++) {
            if (csvc[perm[i]] != codes[(size_t)f * n + i]) {
                rc = ts_err(err, errlen, TS_EINVAL,
                            "%s: line %zu, column '%s': level %d, but column %ld of %s has level "
                            "%d in run %zu; the factor's levels must follow its array column",
                            file, csv_line(c, perm[i]), csv_header(c, (size_t)named),
                            csvc[perm[i]], k, a->name, codes[(size_t)f * n + i], i + 1);
                goto out;
            }
        }
    }
    rc = TS_OK;
out:
    free(perm);
    free(line_of);
    free(tmp);
    free(csvc);
    oa_destroy(&a);
    return rc;
}

