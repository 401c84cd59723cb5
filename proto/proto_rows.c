/* proto_rows.c - row numbers and row data on the wire (docs/PROTOCOL.md,
 * "Row ranges", "The result's data frame" and "Results pages"): ranges, a
 * job's rows, a result's header with its binary data frame, and a results
 * page's header with its binary data frame (nominal inputs, the varying
 * input columns, outputs, status bytes). Every size is checked against
 * the header before anything is read or allocated by it. */
#include "proto/proto.h"

#include "base/err.h"
#include "proto/proto_int.h"

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- ranges ---------------------------------------------------------- */


static int s_decode_ranges(const cJSON *rj, size_t n, uint64_t *row, char *err,
                           size_t errlen)
{
    if (!cJSON_IsArray(rj))
        return ts_err(err, errlen, TS_EINVAL,
                      "rows.ranges must be an array of [first, count] pairs");
    size_t k = 0;
    uint64_t end = 0;
    int first_range = 1;
    for (const cJSON *p = rj->child; p; p = p->next) {
        if (!cJSON_IsArray(p) || cJSON_GetArraySize(p) != 2 ||
            !cJSON_IsNumber(p->child) || !cJSON_IsNumber(p->child->next))
            return ts_err(err, errlen, TS_EINVAL,
                          "rows.ranges entries must be [first, count] pairs of integers");
        double f = p->child->valuedouble, c = p->child->next->valuedouble;
        if (!(f >= 0) || f != floor(f) || f >= (double)PROTO_MAX_ROW ||
            !(c >= 1) || c != floor(c) || c > (double)n || f + c > (double)PROTO_MAX_ROW)
            return ts_err(err, errlen, TS_EINVAL,
                          "rows.ranges entry [%.17g, %.17g] out of range (first >= 0, "
                          "count >= 1, first + count <= 2^53)", f, c);
        uint64_t fu = (uint64_t)f, cu = (uint64_t)c;
        if (!first_range && fu < end)
            return ts_err(err, errlen, TS_EINVAL,
                          "rows.ranges must be increasing and disjoint (range at %" PRIu64
                          " overlaps or goes back)", fu);
        if (k + cu > n)
            return ts_err(err, errlen, TS_EINVAL,
                          "rows.ranges hold more rows than rows.n = %zu", n);
        for (uint64_t r = 0; r < cu; r++)
            row[k++] = fu + r;
        end = fu + cu;
        first_range = 0;
    }
    if (k != n)
        return ts_err(err, errlen, TS_EINVAL,
                      "rows.ranges hold %zu rows but rows.n = %zu", k, n);
    return TS_OK;
}

/* "n" and "ranges" of a rows object into r->n and r->row. */
static int s_decode_n_ranges(const cJSON *rj, const proto_limits *l, int need_rows,
                             proto_rows *r, char *err, size_t errlen)
{
    uint64_t n = 0;
    int rc;
    if ((rc = proto_int_get_uint(rj, "n", 1, l->max_rows, &n, err, errlen))) {
        const cJSON *nj = cJSON_GetObjectItemCaseSensitive(rj, "n");
        if (rc == TS_EINVAL && cJSON_IsNumber(nj) && nj->valuedouble > (double)l->max_rows)
            return ts_err(err, errlen, TS_ELIMIT,
                          "rows.n = %.17g exceeds the limit of %zu rows per message",
                          nj->valuedouble, l->max_rows);
        return rc;
    }
    if (n == 0 && need_rows)
        return ts_err(err, errlen, TS_EINVAL, "rows.n must be >= 1");
    r->n = (size_t)n;
    r->row = malloc((r->n ? r->n : 1) * sizeof *r->row);
    if (!r->row)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    return s_decode_ranges(cJSON_GetObjectItemCaseSensitive(rj, "ranges"), r->n, r->row, err,
                           errlen);
}

/* ---- a job's rows ---------------------------------------------------- */

int proto_int_decode_job_rows(const cJSON *rj, const proto_limits *l, proto_rows *r,
                              char *err, size_t errlen)
{
    if (!cJSON_IsObject(rj))
        return ts_err(err, errlen, TS_EINVAL,
                      "field \"rows\" must be an object {\"n\", \"ranges\"}");
    int rc = proto_int_check_keys(rj, "a job's rows", "n ranges", NULL, err, errlen);
    if (rc)
        return rc;
    return s_decode_n_ranges(rj, l, 1, r, err, errlen);
}

/* ---- a result: header and data frame ---------------------------------- */

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define S_LITTLE_ENDIAN 1
#else
#define S_LITTLE_ENDIAN 0
#endif

void proto_int_get_le_bytes(const unsigned char *p, double *x, size_t n)
{
    for (size_t i = 0; i < n; i++, p += 8) {
        uint64_t u = 0;
        for (int k = 7; k >= 0; k--)
            u = u << 8 | p[k];
        memcpy(&x[i], &u, sizeof u);
    }
}

/* Little-endian doubles from unaligned bytes: a copy where the host's
 * doubles are little-endian, else byte by byte. */
static void s_get_le(const unsigned char *p, double *x, size_t n)
{
#if S_LITTLE_ENDIAN
    memcpy(x, p, n * sizeof *x);
#else
    proto_int_get_le_bytes(p, x, n);
#endif
}

/* reasons: [[i, "text"], ...], i increasing positions of failed rows. */
static int s_decode_reasons(const cJSON *a, proto_rows *r, char *err, size_t errlen)
{
    if (!cJSON_IsArray(a))
        return ts_err(err, errlen, TS_EINVAL,
                      "field \"reasons\" must be an array of [i, \"reason\"] pairs");
    long long last = -1;
    for (const cJSON *e = a->child; e; e = e->next) {
        const cJSON *i = cJSON_IsArray(e) ? e->child : NULL, *t = i ? i->next : NULL;
        if (!i || !t || t->next || !cJSON_IsNumber(i) || !cJSON_IsString(t))
            return ts_err(err, errlen, TS_EINVAL,
                          "reasons entries must be [i, \"reason\"] pairs");
        double d = i->valuedouble;
        if (!(d >= 0) || d != floor(d) || d >= (double)r->n || (long long)d <= last)
            return ts_err(err, errlen, TS_EINVAL,
                          "reasons[][0] must be increasing row positions below rows.n = %zu "
                          "(got %.17g)", r->n, d);
        size_t k = (size_t)d;
        last = (long long)k;
        if (!r->status[k])
            return ts_err(err, errlen, TS_EINVAL,
                          "reasons names row position %zu, whose status byte says it flew "
                          "normally", k);
        if (strlen(t->valuestring) >= PROTO_MAX_REASON)
            return ts_err(err, errlen, TS_ELIMIT,
                          "reasons[%zu] is %zu bytes (at most %d)", k, strlen(t->valuestring),
                          PROTO_MAX_REASON - 1);
        free(r->reason[k]);
        if (!(r->reason[k] = strdup(t->valuestring)))
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    return TS_OK;
}

int proto_int_decode_result(const cJSON *root, const void *data, size_t dlen,
                            const proto_limits *l, proto_rows *r, char *err, size_t errlen)
{
    const cJSON *rj = cJSON_GetObjectItemCaseSensitive(root, "rows");
    const cJSON *oj = cJSON_GetObjectItemCaseSensitive(root, "out");
    const cJSON *sj = cJSON_GetObjectItemCaseSensitive(root, "statuses");
    const cJSON *wj = cJSON_GetObjectItemCaseSensitive(root, "reasons");
    char **st = NULL;
    size_t nst = 0;
    int rc;
    if (!rj)
        return ts_err(err, errlen, TS_EINVAL, "missing field \"rows\"");
    if (!cJSON_IsObject(rj))
        return ts_err(err, errlen, TS_EINVAL,
                      "field \"rows\" must be an object {\"n\", \"ranges\"}");
    if ((rc = proto_int_check_keys(rj, "a result's rows", "n ranges", NULL, err, errlen)) ||
        (rc = s_decode_n_ranges(rj, l, 1, r, err, errlen)))
        return rc;
    if (!oj)
        return ts_err(err, errlen, TS_EINVAL,
                      "missing field \"out\" (the names of the outputs in the data frame)");
    if ((rc = proto_int_get_names(oj, "out", PROTO_MAX_COLS, &r->out_names, &r->nout, err,
                                  errlen)))
        return rc;
    if (r->nout == 0)
        return ts_err(err, errlen, TS_EINVAL, "field \"out\" is empty");
    if (sj) {
        if ((rc = proto_int_get_names(sj, "statuses", PROTO_MAX_STATUSES, &st, &nst, err,
                                      errlen)))
            return rc;
        if (nst == 0) {
            free(st);
            return ts_err(err, errlen, TS_EINVAL,
                          "field \"statuses\" is empty (leave it out when every row flew "
                          "normally)");
        }
    }
    if (wj && !sj)
        return ts_err(err, errlen, TS_EINVAL,
                      "field \"reasons\" without \"statuses\": no row failed");
    size_t nd = r->n * r->nout;
    if (nd > PROTO_MAX_CELLS) {
        proto_int_free_strv(st, nst);
        return ts_err(err, errlen, TS_ELIMIT,
                      "rows.n x outputs = %zu values exceeds the limit of %d per message", nd,
                      PROTO_MAX_CELLS);
    }
    size_t want = nd * 8 + (sj ? r->n : 0);
    if (!data || dlen != want) {
        proto_int_free_strv(st, nst);
        return ts_err(err, errlen, TS_EINVAL,
                      "the data frame has %zu bytes; %zu rows x %zu outputs x 8%s need %zu",
                      data ? dlen : 0, r->n, r->nout, sj ? " + one status byte per row" : "",
                      want);
    }
    if (S_LITTLE_ENDIAN && l->borrow_data && nd > 0 &&
        (uintptr_t)data % _Alignof(double) == 0) {
        /* the frame's bytes are the doubles: read them where they are (no
         * copy, no fresh buffer whose pages fault in for every result) */
        r->out = (double *)(uintptr_t)data;
        r->out_borrowed = 1;
    } else {
        r->out = malloc((nd ? nd : 1) * sizeof *r->out);
        if (!r->out) {
            proto_int_free_strv(st, nst);
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
        }
        s_get_le(data, r->out, nd);
    }
    if (!proto_int_doubles_ok(r->out, nd)) {
        proto_int_free_strv(st, nst);
        return ts_err(err, errlen, TS_EINVAL,
                      "the data frame holds an infinite output (NaN marks a missing one)");
    }
    if (sj) {
        const unsigned char *sb = (const unsigned char *)data + nd * 8;
        r->status = calloc(r->n, sizeof *r->status);
        r->reason = calloc(r->n, sizeof *r->reason);
        if (!r->status || !r->reason) {
            proto_int_free_strv(st, nst);
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
        }
        size_t nfail = 0;
        for (size_t i = 0; i < r->n; i++) {
            if (sb[i] == 0)
                continue;
            if (sb[i] > nst) {
                rc = ts_err(err, errlen, TS_EINVAL,
                            "status byte %u of row position %zu names no entry of "
                            "\"statuses\" (it has %zu)", sb[i], i, nst);
                break;
            }
            nfail++;
            if (!(r->status[i] = strdup(st[sb[i] - 1])) || !(r->reason[i] = strdup(""))) {
                rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
                break;
            }
        }
        if (rc == TS_OK && nfail == 0)
            rc = ts_err(err, errlen, TS_EINVAL,
                        "field \"statuses\" is given but no status byte names a failure");
        proto_int_free_strv(st, nst);
        if (rc)
            return rc;
        if (wj && (rc = s_decode_reasons(wj, r, err, errlen)))
            return rc;
    }
    return TS_OK;
}

/* ---- a results page: header and data frame ---------------------------- */

/* Status bytes sb[0..n) naming st[0..nst) (0 = flew normally) into
 * r->status and r->reason ("" until reasons say otherwise). */
static int s_decode_statuses(const unsigned char *sb, char **st, size_t nst, proto_rows *r,
                             char *err, size_t errlen)
{
    r->status = calloc(r->n ? r->n : 1, sizeof *r->status);
    r->reason = calloc(r->n ? r->n : 1, sizeof *r->reason);
    if (!r->status || !r->reason)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    size_t nfail = 0;
    for (size_t i = 0; i < r->n; i++) {
        if (sb[i] == 0)
            continue;
        if (sb[i] > nst)
            return ts_err(err, errlen, TS_EINVAL,
                          "status byte %u of row position %zu names no entry of "
                          "\"statuses\" (it has %zu)", sb[i], i, nst);
        nfail++;
        if (!(r->status[i] = strdup(st[sb[i] - 1])) || !(r->reason[i] = strdup("")))
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    if (nfail == 0)
        return ts_err(err, errlen, TS_EINVAL,
                      "field \"statuses\" is given but no status byte names a failure");
    return TS_OK;
}

/* "statuses" of a header (NULL: none) into *st, *nst (1..255 names). */
static int s_get_statuses(const cJSON *sj, const char *what, char ***st, size_t *nst,
                          char *err, size_t errlen)
{
    *st = NULL;
    *nst = 0;
    if (!sj)
        return TS_OK;
    int rc = proto_int_get_names(sj, what, PROTO_MAX_STATUSES, st, nst, err, errlen);
    if (rc)
        return rc;
    if (*nst == 0)
        return ts_err(err, errlen, TS_EINVAL,
                      "field \"%s\" is empty (leave it out when every row flew normally)",
                      what);
    return TS_OK;
}

int proto_int_decode_page(const cJSON *rj, const void *data, size_t dlen,
                          const proto_limits *l, proto_rows *r, char *err, size_t errlen)
{
    char **st = NULL;
    size_t nst = 0, vidx[PROTO_MAX_COLS], nv = 0;
    int rc;
    if (!cJSON_IsObject(rj))
        return ts_err(err, errlen, TS_EINVAL, "field \"rows\" must be an object");
    if ((rc = proto_int_check_keys(rj, "a results page's rows",
                                   "n ranges in vary out statuses reasons", NULL, err,
                                   errlen)) ||
        (rc = s_decode_n_ranges(rj, l, 0, r, err, errlen)))
        return rc;
    const cJSON *ij = cJSON_GetObjectItemCaseSensitive(rj, "in");
    const cJSON *vj = cJSON_GetObjectItemCaseSensitive(rj, "vary");
    const cJSON *oj = cJSON_GetObjectItemCaseSensitive(rj, "out");
    const cJSON *sj = cJSON_GetObjectItemCaseSensitive(rj, "statuses");
    const cJSON *wj = cJSON_GetObjectItemCaseSensitive(rj, "reasons");
    if (!ij || !oj)
        return ts_err(err, errlen, TS_EINVAL,
                      "a results page's rows need \"in\" and \"out\" (the column names)");
    if ((rc = proto_int_get_names(ij, "rows.in", PROTO_MAX_COLS, &r->in_names, &r->nin, err,
                                  errlen)) ||
        (rc = proto_int_get_names(oj, "rows.out", PROTO_MAX_COLS, &r->out_names, &r->nout,
                                  err, errlen)))
        return rc;
    if (r->nin == 0 || r->nout == 0)
        return ts_err(err, errlen, TS_EINVAL, "rows.%s is empty", r->nin ? "out" : "in");
    if (vj && !cJSON_IsArray(vj))
        return ts_err(err, errlen, TS_EINVAL,
                      "rows.vary must be an array of increasing input column indices");
    for (const cJSON *e = vj ? vj->child : NULL; e; e = e->next) {
        if (!cJSON_IsNumber(e) || e->valuedouble != floor(e->valuedouble) ||
            !(e->valuedouble >= 0) || e->valuedouble >= (double)r->nin ||
            (nv > 0 && e->valuedouble <= (double)vidx[nv - 1]) || nv >= r->nin)
            return ts_err(err, errlen, TS_EINVAL,
                          "rows.vary must be increasing input column indices in 0..%zu",
                          r->nin - 1);
        vidx[nv++] = (size_t)e->valuedouble;
    }
    if (r->n * r->nin > PROTO_MAX_CELLS || r->n * r->nout > PROTO_MAX_CELLS)
        return ts_err(err, errlen, TS_ELIMIT,
                      "rows.n x columns = %zu values exceeds the limit of %d per message",
                      r->n * (r->nin > r->nout ? r->nin : r->nout), PROTO_MAX_CELLS);
    if (r->n == 0 && (nv || sj || wj))
        return ts_err(err, errlen, TS_EINVAL,
                      "a results page without rows has no \"vary\", \"statuses\" or "
                      "\"reasons\"");
    if (wj && !sj)
        return ts_err(err, errlen, TS_EINVAL,
                      "field \"rows.reasons\" without \"rows.statuses\": no row failed");
    if ((rc = s_get_statuses(sj, "rows.statuses", &st, &nst, err, errlen)))
        return rc;
    size_t nomb = r->n ? r->nin * 8 : 0, inb = r->n * nv * 8, outb = r->n * r->nout * 8;
    size_t want = nomb + inb + outb + (sj ? r->n : 0);
    if (!data || dlen != want) {
        proto_int_free_strv(st, nst);
        if (!data)
            return ts_err(err, errlen, TS_EINVAL,
                          "a results page with rows needs its data frame (%zu bytes)", want);
        return ts_err(err, errlen, TS_EINVAL,
                      "the results page's data frame has %zu bytes; %zu inputs x 8 + %zu rows "
                      "x (%zu varying inputs + %zu outputs) x 8%s need %zu",
                      dlen, r->n ? r->nin : 0, r->n, nv, r->nout,
                      sj ? " + one status byte per row" : "", want);
    }
    const unsigned char *p = data;
    r->in = malloc((r->n ? r->n * r->nin : 1) * sizeof *r->in);
    r->out = malloc((r->n ? r->n * r->nout : 1) * sizeof *r->out);
    if (!r->in || !r->out) {
        proto_int_free_strv(st, nst);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    if (r->n) {
        double nom[PROTO_MAX_COLS], vd[PROTO_MAX_COLS];
        s_get_le(p, nom, r->nin);
        if (!proto_int_doubles_ok(nom, r->nin)) {
            proto_int_free_strv(st, nst);
            return ts_err(err, errlen, TS_EINVAL,
                          "the results page's nominal inputs hold an infinity");
        }
        const unsigned char *vp = p + nomb;
        for (size_t i = 0; i < r->n; i++) {
            double *row = r->in + i * r->nin;
            memcpy(row, nom, r->nin * sizeof *row);
            s_get_le(vp + i * nv * 8, vd, nv);
            for (size_t k = 0; k < nv; k++)
                row[vidx[k]] = vd[k];
        }
        s_get_le(p + nomb + inb, r->out, r->n * r->nout);
        if (!proto_int_doubles_ok(r->in, r->n * r->nin) ||
            !proto_int_doubles_ok(r->out, r->n * r->nout)) {
            proto_int_free_strv(st, nst);
            return ts_err(err, errlen, TS_EINVAL,
                          "the results page's data frame holds an infinity (NaN marks a "
                          "missing value)");
        }
    }
    if (sj) {
        rc = s_decode_statuses(p + nomb + inb + outb, st, nst, r, err, errlen);
        proto_int_free_strv(st, nst);
        if (rc == TS_OK && wj)
            rc = s_decode_reasons(wj, r, err, errlen);
    }
    return rc;
}
