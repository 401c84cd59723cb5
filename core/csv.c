/* csv.c - see csv.h. The text is copied once; cells point into the copy. */
#include "core/csv.h"
#include "base/err.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

struct csv {
    char *buf;
    size_t ncols, nrows, cap;
    char **cells;     /* (nrows + 1) x ncols, row 0 is the header */
    size_t *lines;    /* file line of each record, header included */
};

void csv_destroy(csv_t **cp)
{
    if (!cp || !*cp)
        return;
    free((*cp)->buf);
    free((*cp)->cells);
    free((*cp)->lines);
    free(*cp);
    *cp = NULL;
}

/* The length of the line end at p: 2 for CRLF, 1 for a lone CR (old Mac
 * files) or LF, 0 if p is not at one. */
static size_t s_eol(const char *p, const char *end)
{
    if (p >= end)
        return 0;
    if (*p == '\r')
        return p + 1 < end && p[1] == '\n' ? 2 : 1;
    return *p == '\n';
}

static char *s_trim(char *s, char *e)
{
    while (s < e && (*s == ' ' || *s == '\t'))
        s++;
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r'))
        e--;
    *e = '\0';
    return s;
}

/* Split one record starting at *pp (inside c->buf) into fields; advances
 * *pp past the record's end of line. Fields are appended to fields[]. */
static int s_record(char **pp, char *end, char ***fields, size_t *nf, size_t *cap, size_t *line,
                    char *err, size_t errlen)
{
    char *p = *pp;
    size_t startline = *line;

    *nf = 0;
    for (;;) {
        char *fs, *w;
        int quoted = 0;
        while (p < end && (*p == ' ' || *p == '\t'))
            p++;
        fs = w = p;
        if (p < end && *p == '"') {
            quoted = 1;
            p++;
            fs = w = p;
            for (;;) {
                if (p >= end)
                    return ts_err(err, errlen, TS_EINVAL,
                                  "line %zu: a quoted field is not closed", startline);
                if (*p == '"') {
                    if (p + 1 < end && p[1] == '"') {
                        *w++ = '"';
                        p += 2;
                        continue;
                    }
                    p++;
                    break;
                }
                /* a line end inside the quotes is part of the field */
                if (*p == '\n' || (*p == '\r' && s_eol(p, end) == 1))
                    (*line)++;
                *w++ = *p++;
            }
            while (p < end && (*p == ' ' || *p == '\t'))
                p++;
            if (p < end && *p != ',' && !s_eol(p, end))
                return ts_err(err, errlen, TS_EINVAL,
                              "line %zu: text after a closing quote", startline);
        } else {
            while (p < end && *p != ',' && !s_eol(p, end))
                p++;
            w = p;
        }
        if (*nf == *cap) {
            size_t nc = *cap ? 2 * *cap : 16;
            char **nfp = realloc(*fields, nc * sizeof *nfp);
            if (!nfp)
                return ts_err(err, errlen, TS_ENOMEM, "out of memory reading the CSV");
            *fields = nfp;
            *cap = nc;
        }
        {
            size_t eol = s_eol(p, end);
            char *cell;
            if (quoted) {
                *w = '\0';
                cell = fs;
            } else {
                cell = s_trim(fs, w);
            }
            (*fields)[(*nf)++] = cell;
            if (eol || p >= end) {
                *pp = p + eol;
                return TS_OK;
            }
            p++; /* the comma */
        }
    }
}

int csv_parse(const char *text, size_t len, csv_t **out, char *err, size_t errlen)
{
    csv_t *c = calloc(1, sizeof *c);
    char *p, *end, **fields = NULL;
    size_t nf = 0, fcap = 0, line = 1, rcap = 0;
    int rc = TS_OK, have_header = 0;

    *out = NULL;
    if (!c || !(c->buf = malloc(len + 1))) {
        free(c);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory reading the CSV");
    }
    memcpy(c->buf, text, len);
    c->buf[len] = '\0';
    p = c->buf;
    end = c->buf + len;
    /* a UTF-8 byte order mark (a spreadsheet's "CSV UTF-8" export) is not
     * part of the first column's name */
    if (len >= 3 && memcmp(p, "\xef\xbb\xbf", 3) == 0)
        p += 3;
    while (p < end) {
        char *q = p;
        size_t thisline = line;
        while (q < end && (*q == ' ' || *q == '\t'))
            q++;
        if (q >= end)
            break;
        if (s_eol(q, end) || *q == '#') {
            while (q < end && !s_eol(q, end))
                q++;
            p = q + s_eol(q, end);
            line++;
            continue;
        }
        rc = s_record(&p, end, &fields, &nf, &fcap, &line, err, errlen);
        if (rc)
            goto fail;
        line++;
        if (c->ncols == 0) {
            /* a spreadsheet in a locale with decimal commas writes ';' */
            const char *sep = nf == 1 ? strpbrk(fields[0], ";\t") : NULL;
            if (sep) {
                rc = ts_err(err, errlen, TS_EINVAL,
                            "line %zu: the header is one column '%.60s': fields are separated by "
                            "commas here, and this file separates them with %s (save it as CSV "
                            "with commas, and '.' as the decimal point)", thisline, fields[0],
                            *sep == ';' ? "';'" : "tabs");
                goto fail;
            }
            c->ncols = nf;
            for (size_t i = 0; i < nf; i++) {
                if (!*fields[i]) {
                    rc = ts_err(err, errlen, TS_EINVAL,
                                "line %zu: header column %zu has no name", thisline, i + 1);
                    goto fail;
                }
                for (size_t k = 0; k < i; k++)
                    if (strcmp(fields[i], fields[k]) == 0) {
                        rc = ts_err(err, errlen, TS_EINVAL,
                                    "line %zu: column name '%s' appears twice in the header",
                                    thisline, fields[i]);
                        goto fail;
                    }
            }
        } else if (nf != c->ncols) {
            rc = ts_err(err, errlen, TS_EINVAL,
                        "line %zu has %zu fields but the header has %zu columns", thisline, nf,
                        c->ncols);
            goto fail;
        }
        if (c->nrows + 1 >= rcap) {
            size_t nc = rcap ? 2 * rcap : 64;
            char **ncells = realloc(c->cells, nc * c->ncols * sizeof *ncells);
            size_t *nl = realloc(c->lines, nc * sizeof *nl);
            if (ncells)
                c->cells = ncells;
            if (nl)
                c->lines = nl;
            if (!ncells || !nl) {
                rc = ts_err(err, errlen, TS_ENOMEM, "out of memory reading the CSV");
                goto fail;
            }
            rcap = nc;
        }
        if (!have_header) {
            memcpy(c->cells, fields, nf * sizeof *fields);
            c->lines[0] = thisline;
            have_header = 1;
            continue;
        }
        memcpy(c->cells + (c->nrows + 1) * c->ncols, fields, nf * sizeof *fields);
        c->lines[c->nrows + 1] = thisline;
        c->nrows++;
    }
    if (c->ncols == 0) {
        rc = ts_err(err, errlen, TS_EINVAL, "the CSV is empty: it needs a header line of column names");
        goto fail;
    }
    free(fields);
    *out = c;
    return TS_OK;
fail:
    free(fields);
    csv_destroy(&c);
    return rc;
}

size_t csv_ncols(const csv_t *c) { return c->ncols; }
size_t csv_nrows(const csv_t *c) { return c->nrows; }
const char *csv_header(const csv_t *c, size_t col) { return col < c->ncols ? c->cells[col] : NULL; }
size_t csv_line(const csv_t *c, size_t row) { return c->lines[row + 1]; }

const char *csv_cell(const csv_t *c, size_t row, size_t col)
{
    if (row >= c->nrows || col >= c->ncols)
        return NULL;
    return c->cells[(row + 1) * c->ncols + col];
}

int csv_find(const csv_t *c, const char *spec)
{
    char *end;
    long k;

    for (size_t i = 0; i < c->ncols; i++)
        if (strcmp(c->cells[i], spec) == 0)
            return (int)i;
    for (size_t i = 0; i < c->ncols; i++)
        if (strcasecmp(c->cells[i], spec) == 0)
            return (int)i;
    if (!*spec || !isdigit((unsigned char)*spec))
        return -1;
    k = strtol(spec, &end, 10);
    if (*end || k < 1 || (size_t)k > c->ncols)
        return -1;
    return (int)(k - 1);
}

int csv_column_double(const csv_t *c, size_t col, double *out, char *err, size_t errlen)
{
    for (size_t r = 0; r < c->nrows; r++) {
        const char *s = csv_cell(c, r, col);
        char *end;
        double v;
        if (!*s)
            return ts_err(err, errlen, TS_EINVAL, "line %zu, column '%s': the cell is empty",
                          csv_line(c, r), csv_header(c, col));
        v = strtod(s, &end);
        if (*end || end == s)
            return ts_err(err, errlen, TS_EINVAL, "line %zu, column '%s': '%s' is not a number",
                          csv_line(c, r), csv_header(c, col), s);
        if (strpbrk(s, "xX")) /* strtod's C hexadecimal: 0x10 would be 16 */
            return ts_err(err, errlen, TS_EINVAL,
                          "line %zu, column '%s': '%s' is not a decimal number (write 16, "
                          "not 0x10)", csv_line(c, r), csv_header(c, col), s);
        if (!isfinite(v))
            return ts_err(err, errlen, TS_EINVAL,
                          "line %zu, column '%s': '%s' is not a finite number", csv_line(c, r),
                          csv_header(c, col), s);
        out[r] = v;
    }
    return TS_OK;
}
