/* export.c - see export.h: column selection, the CSV and JSON streams. */
#include "client/export.h"

#include "base/dtoa.h"
#include "base/err.h"
#include "client/commands.h"
#include "client/rpc_json.h"
#include "num/heap.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

size_t export_number(double x, char *buf, int json)
{
    if (!isfinite(x) && (json || isnan(x))) {
        if (json) {
            memcpy(buf, "null", 5);
            return 4;
        }
        buf[0] = '\0';
        return 0;
    }
    return dtoa_shortest(x, buf);
}

/* ---- columns -------------------------------------------------------- */

static int s_add(export_col **c, size_t *n, size_t *cap, int kind, size_t j, const char *name)
{
    if (*n == *cap) {
        size_t m = *cap ? 2 * *cap : 16;
        export_col *p = realloc(*c, m * sizeof *p);
        if (!p)
            return TS_ENOMEM;
        *c = p;
        *cap = m;
    }
    export_col *x = &(*c)[(*n)++];
    x->kind = kind;
    x->j = j;
    if (kind == EXPORT_IN)
        snprintf(x->name, sizeof x->name, "in.%.64s", name);
    else
        snprintf(x->name, sizeof x->name, "%.64s", name);
    return TS_OK;
}

/* the column called name (len bytes), or -1 */
static int s_lookup(const proto_rows *r, const char *name, size_t len, int *kind, size_t *j)
{
    static const char *fixed[] = {"row", "status", "reason"};
    for (int k = 0; k < 3; k++)
        if (strlen(fixed[k]) == len && memcmp(fixed[k], name, len) == 0) {
            *kind = k;
            *j = 0;
            return 0;
        }
    for (size_t i = 0; i < r->nout; i++)
        if (strlen(r->out_names[i]) == len && memcmp(r->out_names[i], name, len) == 0) {
            *kind = EXPORT_OUT;
            *j = i;
            return 0;
        }
    int pre = len > 3 && memcmp(name, "in.", 3) == 0;
    const char *n = pre ? name + 3 : name;
    size_t l = pre ? len - 3 : len;
    for (size_t i = 0; i < r->nin; i++)
        if (strlen(r->in_names[i]) == l && memcmp(r->in_names[i], n, l) == 0) {
            *kind = EXPORT_IN;
            *j = i;
            return 0;
        }
    return -1;
}

static void s_known(const proto_rows *r, char *buf, size_t len)
{
    size_t o = (size_t)snprintf(buf, len, "row, status, reason");
    for (size_t i = 0; i < r->nin && o < len; i++)
        o += (size_t)snprintf(buf + o, len - o, ", in.%s", r->in_names[i]);
    for (size_t i = 0; i < r->nout && o < len; i++)
        o += (size_t)snprintf(buf + o, len - o, ", %s", r->out_names[i]);
}

int export_columns(const proto_rows *r, const export_opts *o, const unsigned char *vary,
                   export_col **cols, size_t *ncols, char *err, size_t errlen)
{
    export_col *c = NULL;
    size_t n = 0, cap = 0;
    int rc = TS_OK;

    *cols = NULL;
    *ncols = 0;
    if (o && o->columns) {
        const char *p = o->columns;
        for (;;) {
            const char *e = strchr(p, ',');
            size_t len = e ? (size_t)(e - p) : strlen(p);
            int kind;
            size_t j;
            if (len == 0) {
                rc = ts_err(err, errlen, TS_EINVAL,
                            "--columns '%s' has an empty name (give NAME,NAME,...)", o->columns);
                break;
            }
            if (s_lookup(r, p, len, &kind, &j) != 0) {
                char known[2048];
                s_known(r, known, sizeof known);
                rc = ts_err(err, errlen, TS_EINVAL,
                            "--columns: this study has no column '%.*s' (its columns: %s)",
                            (int)(len > 64 ? 64 : len), p, known);
                break;
            }
            const char *nm = kind == EXPORT_IN ? r->in_names[j]
                             : kind == EXPORT_OUT ? r->out_names[j]
                             : kind == EXPORT_ROW ? "row"
                             : kind == EXPORT_STATUS ? "status" : "reason";
            size_t d = 0;
            while (d < n && !(c[d].kind == kind && c[d].j == j))
                d++;
            if (d < n) { /* a CSV header, a JSON object, a table: names once each */
                rc = ts_err(err, errlen, TS_EINVAL,
                            "--columns '%s' names the column %s twice (give each column once)",
                            o->columns, c[d].name);
                break;
            }
            if ((rc = s_add(&c, &n, &cap, kind, j, nm)) != TS_OK)
                break;
            if (!e)
                break;
            p = e + 1;
        }
    } else {
        rc = s_add(&c, &n, &cap, EXPORT_ROW, 0, "row");
        if (!rc)
            rc = s_add(&c, &n, &cap, EXPORT_STATUS, 0, "status");
        if (!rc)
            rc = s_add(&c, &n, &cap, EXPORT_REASON, 0, "reason");
        for (size_t j = 0; !rc && j < r->nin; j++)
            if (!vary || vary[j])
                rc = s_add(&c, &n, &cap, EXPORT_IN, j, r->in_names[j]);
        for (size_t j = 0; !rc && j < r->nout; j++)
            rc = s_add(&c, &n, &cap, EXPORT_OUT, j, r->out_names[j]);
    }
    if (rc == TS_ENOMEM)
        ts_err(err, errlen, rc, "out of memory");
    if (rc) {
        free(c);
        return rc;
    }
    *cols = c;
    *ncols = n;
    return TS_OK;
}

/* ---- which inputs vary ------------------------------------------------ */

typedef struct {
    unsigned char *vary;
    double *first; /* the first row's inputs */
    size_t nin;
    int have;
} s_vary_ctx;

static int s_same(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0 || (isnan(a) && isnan(b));
}

static int s_vary_page(void *ud, const proto_msg *m, int first)
{
    s_vary_ctx *c = ud;
    const proto_rows *r = &m->rows;
    if (first) {
        c->nin = r->nin;
        c->vary = calloc(r->nin ? r->nin : 1, 1);
        c->first = calloc(r->nin ? r->nin : 1, sizeof *c->first);
        if (!c->vary || !c->first) {
            fprintf(stderr, "tsimoa: out of memory\n");
            return TS_EXIT_FAIL;
        }
    }
    for (size_t i = 0; i < r->n; i++) {
        const double *in = r->in + i * r->nin;
        if (!c->have) {
            memcpy(c->first, in, r->nin * sizeof *in);
            c->have = 1;
        }
        for (size_t j = 0; j < r->nin; j++)
            if (!c->vary[j] && !s_same(in[j], c->first[j]))
                c->vary[j] = 1;
    }
    return TS_EXIT_OK;
}

int export_varying(rpc_t *r, uint64_t study, unsigned char **vary, size_t *nin)
{
    s_vary_ctx c = {0};
    int rc = rpc_results_each(r, study, s_vary_page, &c);
    free(c.first);
    if (rc != TS_EXIT_OK) {
        free(c.vary);
        c.vary = NULL;
    }
    *vary = c.vary;
    *nin = c.nin;
    return rc;
}

/* ---- one writer for both formats ------------------------------------ */

/* A column's last text: nominal inputs repeat on every row, their text is
 * reused instead of formatted again (CSV). */
typedef struct {
    double last;
    int have;
    size_t len;
    char text[DTOA_BUFSIZE];
} s_cell;

/* A JSON member's name as written: "NAME": (escaped). */
typedef struct {
    size_t len;
    char text[6 * PROTO_MAX_NAME + 8];
} s_name;

typedef struct s_writer s_writer;

/* What a format adds to the shared page loop: its header once the columns
 * are known (from the first page), each row, and its closing text after
 * the last page when every page went well. */
typedef struct {
    const char *what; /* "CSV", "JSON": for messages */
    int (*start)(s_writer *w, const proto_msg *first);
    int (*row)(s_writer *w, const proto_rows *r, size_t i);
    void (*finish)(s_writer *w);
} s_format;

struct s_writer {
    const s_format *fmt;
    FILE *f;
    const export_opts *o;
    const unsigned char *vary;
    export_col *cols;
    size_t ncols;
    size_t nrows;
    int opened;
    int state;
    s_cell *cell; /* per column: its last number's text */
    s_name *pre;  /* JSON: per column, its member name "NAME": escaped */
    char *line;   /* one line (CSV) or row object (JSON) */
    size_t cap;
};

static int s_page(void *ud, const proto_msg *m, int first)
{
    s_writer *w = ud;
    char err[TS_ERRLEN];
    int rc;

    if (first) {
        w->state = m->info.state;
        if (export_columns(&m->rows, w->o, w->vary, &w->cols, &w->ncols, err, sizeof err) != TS_OK) {
            fprintf(stderr, "tsimoa results: %s\n", err);
            return TS_EXIT_USAGE;
        }
        if ((rc = w->fmt->start(w, m)) != TS_EXIT_OK)
            return rc;
        w->opened = 1;
    }
    for (size_t i = 0; i < m->rows.n; i++)
        if ((rc = w->fmt->row(w, &m->rows, i)) != TS_EXIT_OK)
            return rc;
    return TS_EXIT_OK;
}

static int s_export(rpc_t *r, uint64_t study, const export_opts *o, FILE *f, const s_format *fmt)
{
    unsigned char *vary = NULL;
    size_t nin = 0;
    int rc;
    static char obuf[1 << 20];

    setvbuf(f, obuf, _IOFBF, sizeof obuf);
    heap_keep_large(); /* pages of megabytes, freed and taken again (num/heap.h) */
    if (o->varying && (rc = export_varying(r, study, &vary, &nin)) != TS_EXIT_OK)
        return rc;
    s_writer w = {.fmt = fmt, .f = f, .o = o, .vary = vary};
    rc = rpc_results_each(r, study, s_page, &w);
    /* a page that failed half-way leaves the document open: a reader
     * sees it is cut short, and the exit status says why */
    if (w.opened && rc == TS_EXIT_OK && fmt->finish)
        fmt->finish(&w);
    if (fflush(f) != 0 && rc == TS_EXIT_OK) {
        fprintf(stderr, "tsimoa results: writing the %s: %s\n", fmt->what, strerror(errno));
        rc = TS_EXIT_USAGE; /* the output cannot be written, as a row's write */
    }
    if (rc == TS_EXIT_OK && (w.state == PROTO_FAILED || w.state == PROTO_CANCELLED_STATE))
        rc = TS_EXIT_FAIL; /* as `results`: the rows it stored, and the answer is no */
    free(w.cols);
    free(w.cell);
    free(w.pre);
    free(w.line);
    free(vary);
    return rc;
}

/* ---- CSV ------------------------------------------------------------ */

static size_t s_csv_text(char *p, const char *s) /* a quoted field when needed */
{
    size_t n = 0;
    if (!strpbrk(s, ",\"\n\r")) {
        size_t l = strlen(s);
        memcpy(p, s, l);
        return l;
    }
    p[n++] = '"';
    for (; *s; s++) {
        if (*s == '"')
            p[n++] = '"';
        p[n++] = *s;
    }
    p[n++] = '"';
    return n;
}

static int s_csv_start(s_writer *c, const proto_msg *first)
{
    (void)first;
    c->cell = calloc(c->ncols ? c->ncols : 1, sizeof *c->cell);
    /* a line: every number at most DTOA_BUFSIZE, a reason quoted at most twice its size */
    c->cap = c->ncols * (DTOA_BUFSIZE + 1) + 2 * PROTO_MAX_REASON + 2 * 80 * c->ncols + 64;
    c->line = malloc(c->cap);
    if (!c->cell || !c->line) {
        fprintf(stderr, "tsimoa results: out of memory\n");
        return TS_EXIT_FAIL;
    }
    size_t o = 0;
    for (size_t k = 0; k < c->ncols; k++) {
        if (k)
            c->line[o++] = ',';
        o += s_csv_text(c->line + o, c->cols[k].name);
    }
    c->line[o++] = '\n';
    fwrite(c->line, 1, o, c->f);
    return TS_EXIT_OK;
}

static int s_csv_row(s_writer *c, const proto_rows *r, size_t i)
{
    const char *st = r->status ? r->status[i] : NULL;
    size_t o = 0;
    for (size_t k = 0; k < c->ncols; k++) {
        const export_col *col = &c->cols[k];
        if (k)
            c->line[o++] = ',';
        switch (col->kind) {
        case EXPORT_ROW:
            o += (size_t)sprintf(c->line + o, "%llu", (unsigned long long)r->row[i]);
            break;
        case EXPORT_STATUS:
            o += s_csv_text(c->line + o, st ? st : "ok");
            break;
        case EXPORT_REASON:
            if (st && r->reason && r->reason[i])
                o += s_csv_text(c->line + o, r->reason[i]);
            break;
        default: {
            double x = col->kind == EXPORT_IN ? r->in[i * r->nin + col->j]
                                              : r->out[i * r->nout + col->j];
            s_cell *ce = &c->cell[k];
            if (!ce->have || memcmp(&ce->last, &x, sizeof x) != 0) {
                ce->len = export_number(x, ce->text, 0);
                ce->last = x;
                ce->have = 1;
            }
            memcpy(c->line + o, ce->text, ce->len);
            o += ce->len;
        }
        }
    }
    c->line[o++] = '\n';
    if (fwrite(c->line, 1, o, c->f) != o) {
        perror("tsimoa results: writing the CSV");
        return TS_EXIT_USAGE; /* the output cannot be written */
    }
    return TS_EXIT_OK;
}

static const s_format s_csv = { "CSV", s_csv_start, s_csv_row, NULL };

int export_csv(rpc_t *r, uint64_t study, const export_opts *o, FILE *f)
{
    return s_export(r, study, o, f, &s_csv);
}

/* ---- JSON ----------------------------------------------------------- */

/* s as a JSON string into p (quotes, \" \\ and \u00XX escapes); at most
 * 6 bytes a byte of s plus 2. Returns the length. */
static size_t s_json_text(char *p, const char *s)
{
    static const char hex[] = "0123456789abcdef";
    size_t n = 0;
    p[n++] = '"';
    for (; *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\') {
            p[n++] = '\\';
            p[n++] = (char)ch;
        } else if (ch < 0x20) {
            memcpy(p + n, "\\u00", 4);
            p[n + 4] = hex[ch >> 4];
            p[n + 5] = hex[ch & 15];
            n += 6;
        } else {
            p[n++] = (char)ch;
        }
    }
    p[n++] = '"';
    return n;
}

/* The members of one kind (inputs or outputs) of row i into c->line + o:
 * ", \"inputs\": {\"NAME\": NUMBER, ...}" (nothing when no column of
 * that kind is exported). Returns the new length. */
static size_t s_json_members(s_writer *c, const proto_rows *r, size_t i, int kind,
                             const char *key, size_t o)
{
    int any = 0;
    for (size_t k = 0; k < c->ncols; k++) {
        const export_col *col = &c->cols[k];
        if (col->kind != kind)
            continue;
        if (!any) {
            o += (size_t)sprintf(c->line + o, ", \"%s\": {", key);
            any = 1;
        } else {
            memcpy(c->line + o, ", ", 2);
            o += 2;
        }
        memcpy(c->line + o, c->pre[k].text, c->pre[k].len);
        o += c->pre[k].len;
        double x = kind == EXPORT_IN ? r->in[i * r->nin + col->j] : r->out[i * r->nout + col->j];
        s_cell *ce = &c->cell[k];
        if (!ce->have || memcmp(&ce->last, &x, sizeof x) != 0) {
            ce->len = export_number(x, ce->text, 1);
            ce->last = x;
            ce->have = 1;
        }
        memcpy(c->line + o, ce->text, ce->len);
        o += ce->len;
    }
    if (any)
        c->line[o++] = '}';
    return o;
}

static int s_json_start(s_writer *c, const proto_msg *m)
{
    c->cell = calloc(c->ncols ? c->ncols : 1, sizeof *c->cell);
    c->pre = calloc(c->ncols ? c->ncols : 1, sizeof *c->pre);
    /* a line: every member's name escaped (6 bytes a byte at most) and
     * number, a status and a reason escaped, the keys */
    c->cap = c->ncols * (sizeof c->pre->text + DTOA_BUFSIZE + 2) + 6 * PROTO_MAX_REASON +
             6 * PROTO_MAX_NAME + 128;
    c->line = malloc(c->cap);
    cJSON *st = rpc_json_study(&m->info);
    char *sj = st ? cJSON_PrintUnformatted(st) : NULL;
    char *tj = m->tables ? cJSON_PrintUnformatted(m->tables) : NULL;
    cJSON_Delete(st);
    if (!c->cell || !c->pre || !c->line || !sj || (m->tables && !tj)) {
        free(sj);
        free(tj);
        fprintf(stderr, "tsimoa: out of memory building the JSON output\n");
        return TS_EXIT_FAIL;
    }
    for (size_t k = 0; k < c->ncols; k++) {
        const export_col *col = &c->cols[k];
        if (col->kind != EXPORT_IN && col->kind != EXPORT_OUT)
            continue;
        const char *nm = col->kind == EXPORT_IN ? m->rows.in_names[col->j]
                                                : m->rows.out_names[col->j];
        size_t l = s_json_text(c->pre[k].text, nm);
        memcpy(c->pre[k].text + l, ": ", 2);
        c->pre[k].len = l + 2;
    }
    fprintf(c->f, "{\n\"study\": %s,\n\"tables\": %s,\n\"rows\": [", sj, tj ? tj : "null");
    free(sj);
    free(tj);
    return TS_EXIT_OK;
}

static int s_json_row(s_writer *c, const proto_rows *r, size_t i)
{
    const char *st = r->status ? r->status[i] : NULL;
    size_t o = (size_t)sprintf(c->line, "%s\n{\"row\": %llu, \"status\": ",
                               c->nrows++ ? "," : "", (unsigned long long)r->row[i]);
    o += s_json_text(c->line + o, st ? st : "ok");
    if (st && r->reason && r->reason[i]) {
        char why[PROTO_MAX_REASON];
        snprintf(why, sizeof why, "%s", r->reason[i]); /* as the line's room */
        memcpy(c->line + o, ", \"reason\": ", 12);
        o += 12;
        o += s_json_text(c->line + o, why);
    }
    o = s_json_members(c, r, i, EXPORT_IN, "inputs", o);
    o = s_json_members(c, r, i, EXPORT_OUT, "outputs", o);
    c->line[o++] = '}';
    if (fwrite(c->line, 1, o, c->f) != o) {
        perror("tsimoa results: writing the JSON");
        return TS_EXIT_USAGE; /* the output cannot be written */
    }
    return TS_EXIT_OK;
}

static void s_json_finish(s_writer *c)
{
    fputs("\n]\n}\n", c->f);
}

static const s_format s_json = { "JSON", s_json_start, s_json_row, s_json_finish };

int export_json(rpc_t *r, uint64_t study, const export_opts *o, FILE *f)
{
    return s_export(r, study, o, f, &s_json);
}
