/* proto.c - see proto.h; the field-by-field format is docs/PROTOCOL.md.
 * This file: the type table, names, ids, messages and rows in memory, the
 * spec digest and the strict field readers; proto_decode.c decodes
 * messages, proto_rows.c row numbers, row blocks and the result's data
 * frame, proto_encode.c encodes.
 *
 * Decoding is strict: every object's keys are checked against the list its
 * type allows (unknown or duplicate keys are errors), every number in the
 * whole message must be finite, integers must be integral and in range,
 * ids are canonical decimal strings, and row data must have exactly the
 * size its header announces. The encoder builds the same shapes with
 * cJSON and refuses what the decoder would refuse. */
#include "proto/proto.h"

#include "base/err.h"
#include "proto/proto_int.h"

#include <inttypes.h>
#include <math.h>
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- names --------------------------------------------------------- */

typedef struct {
    const char *name;
    int from;               /* PROTO_FROM_* allowed senders */
    const char *keys;       /* space-separated keys besides v, type, req */
} s_type_def;

static const s_type_def s_types[PROTO_NTYPES] = {
    [PROTO_NONE] = {"", 0, ""},
    [PROTO_SUBMIT] = {"submit", PROTO_FROM_CLIENT, "spec"},
    [PROTO_STATUS] = {"status", PROTO_FROM_CLIENT, "study"},
    [PROTO_LIST] = {"list", PROTO_FROM_CLIENT, ""},
    [PROTO_RESULTS] = {"results", PROTO_FROM_CLIENT, "study rows offset limit"},
    [PROTO_CANCEL] = {"cancel", PROTO_FROM_CLIENT, "study"},
    [PROTO_DELETE] = {"delete", PROTO_FROM_CLIENT, "study"},
    [PROTO_ANALYZE] = {"analyze", PROTO_FROM_CLIENT, "study"},
    [PROTO_DELETED] = {"deleted", PROTO_FROM_BROKER, "study"},
    [PROTO_PING] = {"ping", PROTO_FROM_CLIENT, ""},
    [PROTO_SUBMITTED] = {"submitted", PROTO_FROM_BROKER, "study"},
    [PROTO_STATE] = {"state", PROTO_FROM_BROKER, "info"},
    [PROTO_STUDIES] = {"studies", PROTO_FROM_BROKER, "studies"},
    [PROTO_TABLES] = {"tables", PROTO_FROM_BROKER, "info tables rows next"},
    [PROTO_CANCELLED] = {"cancelled", PROTO_FROM_BROKER, "info"},
    [PROTO_PONG] = {"pong", PROTO_FROM_BROKER,
                    "version workers studies slow_steps slow_step_max_ms"},
    [PROTO_ERROR] = {"error", PROTO_FROM_BROKER, "code message"},
    [PROTO_UNKNOWN] = {"unknown", PROTO_FROM_BROKER, "study message"},
    [PROTO_READY] = {"ready", PROTO_FROM_WORKER, "capacity max_rows models generator"},
    [PROTO_JOB] = {"job", PROTO_FROM_BROKER, "job study digest spec rows"},
    [PROTO_RESULT] = {"result", PROTO_FROM_WORKER, "job study rows out statuses reasons"},
    [PROTO_REJECT] = {"reject", PROTO_FROM_WORKER, "job study code message"},
    [PROTO_HEARTBEAT] = {"heartbeat", PROTO_FROM_BROKER | PROTO_FROM_WORKER,
                         "interval_ms liveness"},
    [PROTO_DISCONNECT] = {"disconnect", PROTO_FROM_BROKER | PROTO_FROM_WORKER,
                          "message"},
};

int proto_int_type_from(proto_type t)
{
    return t > PROTO_NONE && t < PROTO_NTYPES ? s_types[t].from : 0;
}

const char *proto_int_type_keys(proto_type t)
{
    return t > PROTO_NONE && t < PROTO_NTYPES ? s_types[t].keys : "";
}

static const char *const s_states[PROTO_NSTATES] = {
    "queued", "running", "done", "failed", "cancelled"};

const char *proto_type_name(proto_type t)
{
    return t > PROTO_NONE && t < PROTO_NTYPES ? s_types[t].name : "?";
}

proto_type proto_type_from_name(const char *s)
{
    for (int t = PROTO_NONE + 1; t < PROTO_NTYPES; t++)
        if (strcmp(s, s_types[t].name) == 0)
            return (proto_type)t;
    return PROTO_NONE;
}

const char *proto_state_name(proto_state s)
{
    return s < PROTO_NSTATES ? s_states[s] : "?";
}

int proto_state_from_name(const char *s)
{
    for (int i = 0; i < PROTO_NSTATES; i++)
        if (strcmp(s, s_states[i]) == 0)
            return i;
    return -1;
}

/* ---- ids ----------------------------------------------------------- */

int proto_id_parse(const char *s, uint64_t *id)
{
    size_t n = strlen(s);
    if (n == 0 || n > 20 || s[0] == '0')
        return TS_EINVAL;
    uint64_t v = 0;
    for (size_t i = 0; i < n; i++) {
        if (s[i] < '0' || s[i] > '9')
            return TS_EINVAL;
        unsigned d = (unsigned)(s[i] - '0');
        if (v > (UINT64_MAX - d) / 10)
            return TS_EINVAL;
        v = v * 10 + d;
    }
    *id = v;
    return TS_OK;
}

void proto_id_format(uint64_t id, char buf[21])
{
    snprintf(buf, 21, "%" PRIu64, id);
}

/* ---- init / clear --------------------------------------------------- */

void proto_limits_default(proto_limits *l)
{
    l->max_msg = PROTO_DEF_MSG_BYTES;
    l->max_rows = PROTO_DEF_ROWS_PER_MSG;
    l->borrow_data = 0;
}

void proto_msg_init(proto_msg *m, proto_type type)
{
    memset(m, 0, sizeof *m);
    m->type = type;
    m->info.eta = -1;
}

void proto_int_free_strv(char **v, size_t n)
{
    if (!v)
        return;
    for (size_t i = 0; i < n; i++)
        free(v[i]);
    free(v);
}

void proto_rows_clear(proto_rows *r)
{
    if (!r)
        return;
    free(r->row);
    proto_int_free_strv(r->in_names, r->nin);
    proto_int_free_strv(r->out_names, r->nout);
    free(r->in);
    if (!r->out_borrowed)
        free(r->out);
    proto_int_free_strv(r->status, r->n);
    proto_int_free_strv(r->reason, r->n);
    memset(r, 0, sizeof *r);
}

void proto_msg_clear(proto_msg *m)
{
    if (!m)
        return;
    cJSON_Delete(m->spec);
    cJSON_Delete(m->tables);
    free(m->spec_text);
    free(m->models);
    proto_rows_clear(&m->rows);
    free(m->studies);
    proto_msg_init(m, PROTO_NONE);
}

int proto_rows_alloc(proto_rows *r, size_t n, size_t nin, size_t nout,
                     int with_status)
{
    memset(r, 0, sizeof *r);
    if (n > PROTO_MAX_MSG_BYTES || nin > PROTO_MAX_COLS || nout > PROTO_MAX_COLS)
        return TS_ENOMEM;
    r->n = n;
    r->nin = nin;
    r->nout = nout;
    r->row = calloc(n ? n : 1, sizeof *r->row);
    if (nin) {
        r->in_names = calloc(nin, sizeof *r->in_names);
        r->in = calloc(n * nin > 0 ? n * nin : 1, sizeof *r->in);
    }
    if (nout) {
        r->out_names = calloc(nout, sizeof *r->out_names);
        r->out = calloc(n * nout > 0 ? n * nout : 1, sizeof *r->out);
    }
    if (with_status) {
        r->status = calloc(n ? n : 1, sizeof *r->status);
        r->reason = calloc(n ? n : 1, sizeof *r->reason);
    }
    if (!r->row || (nin && (!r->in_names || !r->in)) ||
        (nout && (!r->out_names || !r->out)) ||
        (with_status && (!r->status || !r->reason))) {
        proto_rows_clear(r);
        return TS_ENOMEM;
    }
    return TS_OK;
}

static char *s_strndup(const char *s, size_t max)
{
    size_t n = strnlen(s, max);
    char *d = malloc(n + 1);
    if (d) {
        memcpy(d, s, n);
        d[n] = '\0';
    }
    return d;
}

static int s_set(char **slot, const char *s, size_t max)
{
    char *d = s_strndup(s ? s : "", max);
    if (!d)
        return TS_ENOMEM;
    free(*slot);
    *slot = d;
    return TS_OK;
}

int proto_rows_set_in_name(proto_rows *r, size_t j, const char *s)
{
    return j < r->nin ? s_set(&r->in_names[j], s, PROTO_MAX_NAME) : TS_EINVAL;
}

int proto_rows_set_out_name(proto_rows *r, size_t j, const char *s)
{
    return j < r->nout ? s_set(&r->out_names[j], s, PROTO_MAX_NAME) : TS_EINVAL;
}

int proto_rows_set_failure(proto_rows *r, size_t i, const char *status,
                           const char *reason)
{
    if (i >= r->n)
        return TS_EINVAL;
    if (!r->status) {
        r->status = calloc(r->n, sizeof *r->status);
        r->reason = calloc(r->n, sizeof *r->reason);
        if (!r->status || !r->reason) {
            free(r->status);
            free(r->reason);
            r->status = r->reason = NULL;
            return TS_ENOMEM;
        }
    }
    int rc = s_set(&r->status[i], status && *status ? status : "failed",
                   PROTO_MAX_NAME);
    if (rc == 0)
        rc = s_set(&r->reason[i], reason ? reason : "", PROTO_MAX_REASON);
    return rc;
}

/* ---- the spec digest ------------------------------------------------ */

void proto_spec_digest(const char *text, size_t len, char hex[PROTO_DIGEST_HEX + 1])
{
    struct sha256_ctx ctx;
    uint8_t d[SHA256_DIGEST_SIZE];
    static const char x[] = "0123456789abcdef";
    sha256_init(&ctx);
    sha256_update(&ctx, len, (const uint8_t *)text);
    sha256_digest(&ctx, sizeof d, d);
    for (size_t i = 0; i < sizeof d; i++) {
        hex[2 * i] = x[d[i] >> 4];
        hex[2 * i + 1] = x[d[i] & 15];
    }
    hex[PROTO_DIGEST_HEX] = '\0';
}

/* ---- validation helpers --------------------------------------------- */

/* A name: 1..PROTO_MAX_NAME of [A-Za-z0-9_.:-]. */
int proto_int_name_ok(const char *s)
{
    size_t n = strlen(s);
    if (n == 0 || n > PROTO_MAX_NAME)
        return 0;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
              (c >= '0' && c <= '9') || c == '_' || c == '.' || c == ':' ||
              c == '-'))
            return 0;
    }
    return 1;
}

int proto_digest_ok(const char *s)
{
    size_t n = 0;
    for (; s[n]; n++)
        if (!((s[n] >= '0' && s[n] <= '9') || (s[n] >= 'a' && s[n] <= 'f')))
            return 0;
    return n == PROTO_DIGEST_HEX;
}

/* Every number in the tree finite? On failure *where names the key. */
int proto_int_all_finite(const cJSON *j, const char **where)
{
    for (; j; j = j->next) {
        if (cJSON_IsNumber(j) && !isfinite(j->valuedouble)) {
            *where = j->string ? j->string : "(array element)";
            return 0;
        }
        if (j->child && !proto_int_all_finite(j->child, where))
            return 0;
    }
    return 1;
}

int proto_int_check_keys(const cJSON *o, const char *what, const char *allowed,
                        const char *extra, char *err, size_t errlen)
{
    for (const cJSON *a = o->child; a; a = a->next) {
        const char *k = a->string ? a->string : "";
        size_t kl = strlen(k);
        int ok = 0;
        for (int pass = 0; pass < 2 && !ok; pass++) {
            const char *p = pass ? extra : allowed;
            while (p && *p && !ok) {
                const char *e = strchr(p, ' ');
                size_t l = e ? (size_t)(e - p) : strlen(p);
                if (l == kl && strncmp(p, k, l) == 0)
                    ok = 1;
                p = e ? e + 1 : p + l;
            }
        }
        if (!ok)
            return ts_err(err, errlen, TS_EINVAL,
                          "unknown field \"%.64s\" in %s (allowed: %s%s%s)", k,
                          what, allowed, extra && *extra ? " " : "",
                          extra ? extra : "");
        for (const cJSON *b = o->child; b != a; b = b->next)
            if (b->string && strcmp(b->string, k) == 0)
                return ts_err(err, errlen, TS_EINVAL,
                              "duplicate field \"%.64s\" in %s", k, what);
    }
    return TS_OK;
}

int proto_int_get_uint(const cJSON *o, const char *key, int required,
                      uint64_t max, uint64_t *v, char *err, size_t errlen)
{
    const cJSON *j = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!j) {
        if (required)
            return ts_err(err, errlen, TS_EINVAL, "missing field \"%s\"", key);
        return TS_OK;
    }
    if (!cJSON_IsNumber(j))
        return ts_err(err, errlen, TS_EINVAL,
                      "field \"%s\" must be a number", key);
    double d = j->valuedouble;
    if (!(d >= 0) || d != floor(d) || d > (double)max)
        return ts_err(err, errlen, TS_EINVAL,
                      "field \"%s\" must be an integer in 0..%" PRIu64 " (got %.17g)",
                      key, max, d);
    *v = (uint64_t)d;
    return TS_OK;
}

int proto_int_get_double(const cJSON *o, const char *key, double *v,
                        char *err, size_t errlen)
{
    const cJSON *j = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!j)
        return TS_OK;
    if (!cJSON_IsNumber(j))
        return ts_err(err, errlen, TS_EINVAL, "field \"%s\" must be a number", key);
    *v = j->valuedouble;
    return TS_OK;
}

/* String field into buf[cap]; absent leaves buf. */
int proto_int_get_str(const cJSON *o, const char *key, int required, char *buf,
                     size_t cap, char *err, size_t errlen)
{
    const cJSON *j = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!j) {
        if (required)
            return ts_err(err, errlen, TS_EINVAL, "missing field \"%s\"", key);
        return TS_OK;
    }
    if (!cJSON_IsString(j))
        return ts_err(err, errlen, TS_EINVAL, "field \"%s\" must be a string", key);
    size_t n = strlen(j->valuestring);
    if (n >= cap)
        return ts_err(err, errlen, TS_ELIMIT,
                      "field \"%s\" is too long (%zu bytes, at most %zu)", key, n,
                      cap - 1);
    memcpy(buf, j->valuestring, n + 1);
    return TS_OK;
}

int proto_int_get_id(const cJSON *o, const char *key, int required, uint64_t *id,
                    char *err, size_t errlen)
{
    const cJSON *j = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!j) {
        if (required)
            return ts_err(err, errlen, TS_EINVAL, "missing field \"%s\"", key);
        return TS_OK;
    }
    if (!cJSON_IsString(j))
        return ts_err(err, errlen, TS_EINVAL,
                      "field \"%s\" must be a decimal id in a string, e.g. \"42\"",
                      key);
    if (proto_id_parse(j->valuestring, id) != 0)
        return ts_err(err, errlen, TS_EINVAL,
                      "field \"%s\" is not an id (\"%.32s\"): use 1..18446744073709551615 "
                      "in decimal, no sign or leading zeros",
                      key, j->valuestring);
    return TS_OK;
}

/* Array of names -> new char*[n]; names valid and distinct. */
int proto_int_get_names(const cJSON *j, const char *what, size_t maxn,
                       char ***out, size_t *nout, char *err, size_t errlen)
{
    if (!cJSON_IsArray(j))
        return ts_err(err, errlen, TS_EINVAL, "%s must be an array of names", what);
    size_t n = (size_t)cJSON_GetArraySize(j);
    if (n > maxn)
        return ts_err(err, errlen, TS_ELIMIT, "%s has %zu names (at most %zu)",
                      what, n, maxn);
    char **v = calloc(n ? n : 1, sizeof *v);
    if (!v)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    size_t i = 0;
    for (const cJSON *e = j->child; e; e = e->next, i++) {
        if (!cJSON_IsString(e) || !proto_int_name_ok(e->valuestring)) {
            proto_int_free_strv(v, n);
            return ts_err(err, errlen, TS_EINVAL,
                          "%s[%zu] must be a name of 1..%d characters [A-Za-z0-9_.:-]",
                          what, i, PROTO_MAX_NAME);
        }
        for (size_t k = 0; k < i; k++)
            if (strcmp(v[k], e->valuestring) == 0) {
                proto_int_free_strv(v, n);
                return ts_err(err, errlen, TS_EINVAL, "%s has \"%s\" twice", what,
                              e->valuestring);
            }
        v[i] = strdup(e->valuestring);
        if (!v[i]) {
            proto_int_free_strv(v, n);
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
        }
    }
    *out = v;
    *nout = n;
    return TS_OK;
}

/* ready.models: [{"name": ..., "digest": ...}, ...], names distinct. */
int proto_int_doubles_ok(const double *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (isinf(x[i]))
            return 0;
    return 1;
}

