/* proto_rows.c - row numbers and row data on the wire (docs/PROTOCOL.md,
 * "Row blocks" and "The result's data frame"): ranges, the JSON row block
 * of a results page (base64 of little-endian doubles), a job's rows, and a
 * result's header with its binary data frame. Every size is checked
 * against the header before anything is read or allocated by it. */
#include "proto/proto.h"

#include "base/err.h"
#include "proto/b64.h"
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

/* ---- the row block of a results page -------------------------------- */

static int s_decode_in(const cJSON *ij, proto_rows *r, char *err, size_t errlen)
{
    int rc = proto_int_check_keys(ij, "rows.in", "names nominal vary data", NULL, err, errlen);
    if (rc)
        return rc;
    rc = proto_int_get_names(cJSON_GetObjectItemCaseSensitive(ij, "names"), "rows.in.names",
                     PROTO_MAX_COLS, &r->in_names, &r->nin, err, errlen);
    if (rc)
        return rc;
    if (r->nin == 0)
        return ts_err(err, errlen, TS_EINVAL, "rows.in.names is empty");
    const cJSON *nom = cJSON_GetObjectItemCaseSensitive(ij, "nominal");
    const cJSON *vary = cJSON_GetObjectItemCaseSensitive(ij, "vary");
    const cJSON *data = cJSON_GetObjectItemCaseSensitive(ij, "data");
    if (!cJSON_IsString(nom) || !cJSON_IsArray(vary) || !cJSON_IsString(data))
        return ts_err(err, errlen, TS_EINVAL,
                      "rows.in needs nominal (base64 string), vary (array of column "
                      "indices) and data (base64 string)");
    double nomv[PROTO_MAX_COLS];
    if (b64_decode_doubles(nom->valuestring, strlen(nom->valuestring), nomv, r->nin))
        return ts_err(err, errlen, TS_EINVAL,
                      "rows.in.nominal is not base64 of %zu little-endian doubles",
                      r->nin);
    if (!proto_int_doubles_ok(nomv, r->nin))
        return ts_err(err, errlen, TS_EINVAL, "rows.in.nominal holds an infinity");
    size_t vidx[PROTO_MAX_COLS], nv = 0;
    for (const cJSON *e = vary->child; e; e = e->next) {
        if (!cJSON_IsNumber(e) || e->valuedouble != floor(e->valuedouble) ||
            !(e->valuedouble >= 0) || e->valuedouble >= (double)r->nin ||
            (nv > 0 && e->valuedouble <= (double)vidx[nv - 1]) || nv >= r->nin)
            return ts_err(err, errlen, TS_EINVAL,
                          "rows.in.vary must be increasing column indices in 0..%zu",
                          r->nin - 1);
        vidx[nv++] = (size_t)e->valuedouble;
    }
    size_t nd = r->n * nv;
    if (r->n * r->nin > PROTO_MAX_CELLS)
        return ts_err(err, errlen, TS_ELIMIT,
                      "rows.n x inputs = %zu values exceeds the limit of %d per message",
                      r->n * r->nin, PROTO_MAX_CELLS);
    if (strlen(data->valuestring) != b64_encoded_len(nd * 8))
        return ts_err(err, errlen, TS_EINVAL,
                      "rows.in.data has %zu characters; %zu rows x %zu varying columns "
                      "need %zu", strlen(data->valuestring), r->n, nv,
                      b64_encoded_len(nd * 8));
    double *d = malloc((nd > 0 ? nd : 1) * sizeof *d);
    r->in = malloc(r->n * r->nin * sizeof *r->in);
    if (!d || !r->in) {
        free(d);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    if (b64_decode_doubles(data->valuestring, strlen(data->valuestring), d, nd)) {
        free(d);
        return ts_err(err, errlen, TS_EINVAL,
                      "rows.in.data is not base64 of %zu rows x %zu varying columns "
                      "of little-endian doubles", r->n, nv);
    }
    if (!proto_int_doubles_ok(d, nd)) {
        free(d);
        return ts_err(err, errlen, TS_EINVAL, "rows.in.data holds an infinity");
    }
    for (size_t i = 0; i < r->n; i++) {
        double *row = r->in + i * r->nin;
        memcpy(row, nomv, r->nin * sizeof *row);
        for (size_t k = 0; k < nv; k++)
            row[vidx[k]] = d[i * nv + k];
    }
    free(d);
    return TS_OK;
}

static int s_decode_out(const cJSON *oj, proto_rows *r, char *err, size_t errlen)
{
    int rc = proto_int_check_keys(oj, "rows.out", "names data", NULL, err, errlen);
    if (rc)
        return rc;
    rc = proto_int_get_names(cJSON_GetObjectItemCaseSensitive(oj, "names"), "rows.out.names",
                     PROTO_MAX_COLS, &r->out_names, &r->nout, err, errlen);
    if (rc)
        return rc;
    if (r->nout == 0)
        return ts_err(err, errlen, TS_EINVAL, "rows.out.names is empty");
    const cJSON *data = cJSON_GetObjectItemCaseSensitive(oj, "data");
    if (!cJSON_IsString(data))
        return ts_err(err, errlen, TS_EINVAL, "rows.out.data must be a base64 string");
    size_t nd = r->n * r->nout;
    if (nd > PROTO_MAX_CELLS)
        return ts_err(err, errlen, TS_ELIMIT,
                      "rows.n x outputs = %zu values exceeds the limit of %d per message",
                      nd, PROTO_MAX_CELLS);
    if (strlen(data->valuestring) != b64_encoded_len(nd * 8))
        return ts_err(err, errlen, TS_EINVAL,
                      "rows.out.data has %zu characters; %zu rows x %zu outputs need %zu",
                      strlen(data->valuestring), r->n, r->nout, b64_encoded_len(nd * 8));
    r->out = malloc(nd * sizeof *r->out);
    if (!r->out)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    if (b64_decode_doubles(data->valuestring, strlen(data->valuestring), r->out, nd))
        return ts_err(err, errlen, TS_EINVAL,
                      "rows.out.data is not base64 of %zu rows x %zu outputs of "
                      "little-endian doubles", r->n, r->nout);
    if (!proto_int_doubles_ok(r->out, nd))
        return ts_err(err, errlen, TS_EINVAL, "rows.out.data holds an infinity");
    return TS_OK;
}

static int s_decode_fail(const cJSON *fj, proto_rows *r, char *err, size_t errlen)
{
    if (!cJSON_IsArray(fj))
        return ts_err(err, errlen, TS_EINVAL,
                      "rows.fail must be an array of {i, status, reason}");
    r->status = calloc(r->n, sizeof *r->status);
    r->reason = calloc(r->n, sizeof *r->reason);
    if (!r->status || !r->reason)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    long long last = -1;
    for (const cJSON *e = fj->child; e; e = e->next) {
        if (!cJSON_IsObject(e))
            return ts_err(err, errlen, TS_EINVAL,
                          "rows.fail entries must be objects {i, status, reason}");
        int rc = proto_int_check_keys(e, "rows.fail[]", "i status reason", NULL, err, errlen);
        if (rc)
            return rc;
        uint64_t i = 0;
        rc = proto_int_get_uint(e, "i", 1, r->n ? r->n - 1 : 0, &i, err, errlen);
        if (rc)
            return rc;
        if (r->n == 0 || (long long)i <= last)
            return ts_err(err, errlen, TS_EINVAL,
                          "rows.fail[].i must be increasing row positions below n = %zu",
                          r->n);
        last = (long long)i;
        char st[PROTO_MAX_NAME + 1] = "", why[PROTO_MAX_REASON + 1] = "";
        if ((rc = proto_int_get_str(e, "status", 1, st, sizeof st, err, errlen)) ||
            (rc = proto_int_get_str(e, "reason", 0, why, sizeof why, err, errlen)))
            return rc;
        if (!proto_int_name_ok(st))
            return ts_err(err, errlen, TS_EINVAL,
                          "rows.fail[].status must be a status name such as \"skipped_out\"");
        r->status[i] = strdup(st);
        r->reason[i] = strdup(why);
        if (!r->status[i] || !r->reason[i])
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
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

int proto_int_decode_rows(const cJSON *rj, const proto_limits *l, int need, proto_rows *r,
                          char *err, size_t errlen)
{
    if (!cJSON_IsObject(rj))
        return ts_err(err, errlen, TS_EINVAL, "field \"rows\" must be an object");
    int rc = proto_int_check_keys(rj, "rows", "n ranges in out fail", NULL, err, errlen);
    if (rc || (rc = s_decode_n_ranges(rj, l, need & 3, r, err, errlen)))
        return rc;
    const cJSON *ij = cJSON_GetObjectItemCaseSensitive(rj, "in");
    const cJSON *oj = cJSON_GetObjectItemCaseSensitive(rj, "out");
    const cJSON *fj = cJSON_GetObjectItemCaseSensitive(rj, "fail");
    if ((need & 1) && !ij)
        return ts_err(err, errlen, TS_EINVAL, "missing field \"rows.in\"");
    if ((need & 2) && !oj)
        return ts_err(err, errlen, TS_EINVAL, "missing field \"rows.out\"");
    if (ij) {
        if (!cJSON_IsObject(ij))
            return ts_err(err, errlen, TS_EINVAL, "rows.in must be an object");
        if ((rc = s_decode_in(ij, r, err, errlen)))
            return rc;
    }
    if (oj) {
        if (!cJSON_IsObject(oj))
            return ts_err(err, errlen, TS_EINVAL, "rows.out must be an object");
        if ((rc = s_decode_out(oj, r, err, errlen)))
            return rc;
    }
    if (fj && (rc = s_decode_fail(fj, r, err, errlen)))
        return rc;
    return TS_OK;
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

/* Little-endian doubles from unaligned bytes. */
static void s_get_le(const unsigned char *p, double *x, size_t n)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    memcpy(x, p, n * sizeof *x);
#else
    for (size_t i = 0; i < n; i++, p += 8) {
        uint64_t u = 0;
        for (int k = 7; k >= 0; k--)
            u = u << 8 | p[k];
        memcpy(&x[i], &u, sizeof u);
    }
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
    r->out = malloc((nd ? nd : 1) * sizeof *r->out);
    if (!r->out) {
        proto_int_free_strv(st, nst);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    s_get_le(data, r->out, nd);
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
