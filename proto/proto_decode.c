/* proto_decode.c - proto_decode_msg and proto_decode (see proto.h): the
 * JSON header of every message, strictly (keys, types, ranges, finite
 * numbers, no trailing bytes), and the data frames of a result and of a
 * results page through proto_rows.c. */
#include "proto/proto.h"

#include "base/err.h"
#include "proto/proto_int.h"

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- ready.models ----------------------------------------------------- */

static int s_get_models(const cJSON *j, proto_msg *m, char *err, size_t errlen)
{
    if (!cJSON_IsArray(j))
        return ts_err(err, errlen, TS_EINVAL,
                      "models must be an array of {\"name\", \"digest\"} objects");
    size_t n = (size_t)cJSON_GetArraySize(j);
    if (n > PROTO_MAX_MODELS)
        return ts_err(err, errlen, TS_ELIMIT, "models has %zu entries (at most %d)", n,
                      PROTO_MAX_MODELS);
    proto_model *v = calloc(n ? n : 1, sizeof *v);
    if (!v)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    size_t i = 0;
    int rc = TS_OK;
    for (const cJSON *e = j->child; e; e = e->next, i++) {
        char what[32];
        snprintf(what, sizeof what, "models[%zu]", i);
        if (!cJSON_IsObject(e)) {
            rc = ts_err(err, errlen, TS_EINVAL,
                        "%s must be an object {\"name\", \"digest\"} ", what);
            break;
        }
        if ((rc = proto_int_check_keys(e, what, "name digest", NULL, err, errlen)))
            break;
        const cJSON *nm = cJSON_GetObjectItemCaseSensitive(e, "name");
        const cJSON *dg = cJSON_GetObjectItemCaseSensitive(e, "digest");
        if (!cJSON_IsString(nm) || !proto_int_name_ok(nm->valuestring)) {
            rc = ts_err(err, errlen, TS_EINVAL,
                        "%s.name must be a name of 1..%d characters [A-Za-z0-9_.:-]", what,
                        PROTO_MAX_NAME);
            break;
        }
        if (!cJSON_IsString(dg) || !proto_digest_ok(dg->valuestring)) {
            rc = ts_err(err, errlen, TS_EINVAL,
                        "%s.digest must be %d lower-case hex digits (the SHA-256 of the model)",
                        what, PROTO_DIGEST_HEX);
            break;
        }
        for (size_t k = 0; k < i; k++)
            if (strcmp(v[k].name, nm->valuestring) == 0) {
                rc = ts_err(err, errlen, TS_EINVAL, "models has \"%s\" twice", nm->valuestring);
                break;
            }
        if (rc)
            break;
        snprintf(v[i].name, sizeof v[i].name, "%s", nm->valuestring);
        snprintf(v[i].digest, sizeof v[i].digest, "%s", dg->valuestring);
    }
    if (rc) {
        free(v);
        return rc;
    }
    m->models = v;
    m->nmodels = n;
    return TS_OK;
}


/* ---- study info: decode --------------------------------------------- */

static int s_decode_info(const cJSON *j, proto_study *s, char *err, size_t errlen)
{
    if (!cJSON_IsObject(j))
        return ts_err(err, errlen, TS_EINVAL, "study info must be an object");
    int rc = proto_int_check_keys(j, "study info",
                          "study parent name kind model state rows_total rows_done "
                          "rows_failed rate elapsed eta children message",
                          NULL, err, errlen);
    if (rc)
        return rc;
    memset(s, 0, sizeof *s);
    s->eta = -1;
    char st[32] = "";
    if ((rc = proto_int_get_id(j, "study", 1, &s->id, err, errlen)) ||
        (rc = proto_int_get_id(j, "parent", 0, &s->parent, err, errlen)) ||
        (rc = proto_int_get_str(j, "name", 0, s->name, sizeof s->name, err, errlen)) ||
        (rc = proto_int_get_str(j, "kind", 0, s->kind, sizeof s->kind, err, errlen)) ||
        (rc = proto_int_get_str(j, "model", 0, s->model, sizeof s->model, err, errlen)) ||
        (rc = proto_int_get_str(j, "state", 1, st, sizeof st, err, errlen)) ||
        (rc = proto_int_get_uint(j, "rows_total", 0, PROTO_MAX_ROW, &s->rows_total, err, errlen)) ||
        (rc = proto_int_get_uint(j, "rows_done", 0, PROTO_MAX_ROW, &s->rows_done, err, errlen)) ||
        (rc = proto_int_get_uint(j, "rows_failed", 0, PROTO_MAX_ROW, &s->rows_failed, err, errlen)) ||
        (rc = proto_int_get_uint(j, "children", 0, PROTO_MAX_ROW, &s->children, err, errlen)) ||
        (rc = proto_int_get_double(j, "rate", &s->rate, err, errlen)) ||
        (rc = proto_int_get_double(j, "elapsed", &s->elapsed, err, errlen)) ||
        (rc = proto_int_get_double(j, "eta", &s->eta, err, errlen)) ||
        (rc = proto_int_get_str(j, "message", 0, s->message, sizeof s->message, err, errlen)))
        return rc;
    int k = proto_state_from_name(st);
    if (k < 0)
        return ts_err(err, errlen, TS_EINVAL,
                      "state \"%s\" is not one of queued, running, done, failed, cancelled",
                      st);
    s->state = (proto_state)k;
    return TS_OK;
}

/* A reply's "info" (a state, cancelled or tables reply): the study it
 * describes, whose id becomes the message's study. */
static int s_decode_info_field(const cJSON *root, proto_msg *m, char *err, size_t errlen)
{
    const cJSON *j = cJSON_GetObjectItemCaseSensitive(root, "info");
    if (!j)
        return ts_err(err, errlen, TS_EINVAL, "missing field \"info\"");
    int rc = s_decode_info(j, &m->info, err, errlen);
    if (rc == TS_OK)
        m->study = m->info.id;
    return rc;
}

/* ---- decode --------------------------------------------------------- */

static int s_decode_body(const cJSON *root, const void *data, size_t dlen, int from,
                         const proto_limits *l, proto_msg *m, char *err, size_t errlen)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(root, "v");
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(root, "type");
    if (!v)
        return ts_err(err, errlen, TS_EINVAL,
                      "missing field \"v\" (the protocol version, %d)", PROTO_VERSION);
    if (!cJSON_IsNumber(v))
        return ts_err(err, errlen, TS_EINVAL,
                      "protocol version must be a number; this peer speaks \"v\": %d",
                      PROTO_VERSION);
    if (v->valuedouble != PROTO_VERSION)
        return ts_err(err, errlen, TS_EINVAL,
                      "protocol version mismatch: got \"v\": %.6g, this peer speaks \"v\": %d%s "
                      "(run the same tsimoa version on broker, workers and clients)",
                      v->valuedouble, PROTO_VERSION,
                      v->valuedouble == 2   ? "; version 2 sent inputs in every job and "
                                              "outputs as base64, version 3 and later send "
                                              "row ranges and a binary data frame"
                      : v->valuedouble == 3 ? "; version 3 sent a results page's rows as "
                                              "base64 in the JSON header, version 4 sends "
                                              "them in a binary data frame"
                                            : "");
    if (!t || !cJSON_IsString(t))
        return ts_err(err, errlen, TS_EINVAL, "missing or non-string field \"type\"");
    proto_type ty = proto_type_from_name(t->valuestring);
    if (ty == PROTO_NONE)
        return ts_err(err, errlen, TS_EINVAL, "unknown message type \"%.40s\"",
                      t->valuestring);
    if (!(proto_int_type_from(ty) & from))
        return ts_err(err, errlen, TS_EINVAL,
                      "message type \"%s\" is not accepted on this socket",
                      proto_type_name(ty));
    m->type = ty;
    char what[48];
    snprintf(what, sizeof what, "a \"%s\" message", proto_type_name(ty));
    int rc = proto_int_check_keys(root, what, "v type req", proto_int_type_keys(ty), err, errlen);
    if (rc)
        return rc;

    uint64_t u = 0;
    const cJSON *j;
    switch (ty) {
    case PROTO_SUBMIT:
        j = cJSON_GetObjectItemCaseSensitive(root, "spec");
        if (!cJSON_IsObject(j))
            return ts_err(err, errlen, TS_EINVAL,
                          "a submit needs field \"spec\": the study spec as a JSON object");
        m->spec = cJSON_DetachItemViaPointer((cJSON *)root, (cJSON *)j);
        return TS_OK;
    case PROTO_STATUS:
    case PROTO_CANCEL:
    case PROTO_DELETE:
    case PROTO_ANALYZE:
    case PROTO_SUBMITTED:
    case PROTO_DELETED:
        return proto_int_get_id(root, "study", 1, &m->study, err, errlen);
    case PROTO_UNKNOWN:
        if ((rc = proto_int_get_id(root, "study", 1, &m->study, err, errlen)))
            return rc;
        return proto_int_get_str(root, "message", 0, m->message, sizeof m->message, err, errlen);
    case PROTO_RESULTS:
        if ((rc = proto_int_get_id(root, "study", 1, &m->study, err, errlen)))
            return rc;
        j = cJSON_GetObjectItemCaseSensitive(root, "rows");
        if (j && !cJSON_IsBool(j))
            return ts_err(err, errlen, TS_EINVAL, "field \"rows\" must be true or false");
        m->want_rows = cJSON_IsTrue(j);
        if ((rc = proto_int_get_uint(root, "offset", 0, PROTO_MAX_ROW, &m->offset, err, errlen)) ||
            (rc = proto_int_get_uint(root, "limit", 0, PROTO_MAX_ROW, &m->limit, err, errlen)))
            return rc;
        return TS_OK;
    case PROTO_LIST:
    case PROTO_PING:
        return TS_OK;
    case PROTO_STATE:
    case PROTO_CANCELLED:
        return s_decode_info_field(root, m, err, errlen);
    case PROTO_STUDIES: {
        j = cJSON_GetObjectItemCaseSensitive(root, "studies");
        if (!cJSON_IsArray(j))
            return ts_err(err, errlen, TS_EINVAL, "field \"studies\" must be an array");
        size_t n = (size_t)cJSON_GetArraySize(j);
        m->studies = calloc(n ? n : 1, sizeof *m->studies);
        if (!m->studies)
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
        m->nstudies = n;
        size_t i = 0;
        for (const cJSON *e = j->child; e; e = e->next, i++)
            if ((rc = s_decode_info(e, &m->studies[i], err, errlen)))
                return rc;
        return TS_OK;
    }
    case PROTO_TABLES:
        if ((rc = s_decode_info_field(root, m, err, errlen)))
            return rc;
        j = cJSON_GetObjectItemCaseSensitive(root, "tables");
        if (j && !cJSON_IsNull(j)) {
            if (!cJSON_IsObject(j))
                return ts_err(err, errlen, TS_EINVAL, "field \"tables\" must be an object");
            m->tables = cJSON_DetachItemViaPointer((cJSON *)root, (cJSON *)j);
        }
        j = cJSON_GetObjectItemCaseSensitive(root, "rows");
        if (j) {
            m->want_rows = 1;
            if ((rc = proto_int_decode_page(j, data, dlen, l, &m->rows, err, errlen)))
                return rc;
        }
        return proto_int_get_uint(root, "next", 0, PROTO_MAX_ROW, &m->next, err, errlen);
    case PROTO_PONG:
        if ((rc = proto_int_get_str(root, "version", 0, m->version, sizeof m->version, err, errlen)) ||
            (rc = proto_int_get_uint(root, "workers", 0, PROTO_MAX_ROW, &m->workers, err, errlen)) ||
            (rc = proto_int_get_uint(root, "studies", 0, PROTO_MAX_ROW, &m->nstudies_total, err,
                             errlen)) ||
            (rc = proto_int_get_uint(root, "slow_steps", 0, PROTO_MAX_ROW, &m->slow_steps, err,
                                     errlen)) ||
            (rc = proto_int_get_double(root, "slow_step_max_ms", &m->slow_step_max_ms, err,
                                       errlen)))
            return rc;
        if (!(m->slow_step_max_ms >= 0))
            return ts_err(err, errlen, TS_EINVAL, "field \"slow_step_max_ms\" must be >= 0");
        return TS_OK;
    case PROTO_ERROR:
        if ((rc = proto_int_get_str(root, "code", 1, m->code, sizeof m->code, err, errlen)))
            return rc;
        if (!m->code[0]) /* as the encoder: an error names its code (issue 6 fuzzing) */
            return ts_err(err, errlen, TS_EINVAL, "field \"code\" of an error must not be empty");
        return proto_int_get_str(root, "message", 1, m->message, sizeof m->message, err, errlen);
    case PROTO_READY:
        if ((rc = proto_int_get_uint(root, "capacity", 1, 1024, &u, err, errlen)))
            return rc;
        if (u < 1)
            return ts_err(err, errlen, TS_EINVAL, "field \"capacity\" must be 1..1024");
        m->capacity = (uint32_t)u;
        u = 0;
        if ((rc = proto_int_get_uint(root, "max_rows", 0, UINT32_MAX, &u, err, errlen)))
            return rc;
        m->max_rows = (uint32_t)u;
        if ((rc = proto_int_get_str(root, "generator", 1, m->generator, sizeof m->generator,
                                    err, errlen)))
            return rc;
        if (!m->generator[0])
            return ts_err(err, errlen, TS_EINVAL,
                          "field \"generator\" must name the row generator's build");
        j = cJSON_GetObjectItemCaseSensitive(root, "models");
        if (j)
            return s_get_models(j, m, err, errlen);
        return TS_OK;
    case PROTO_JOB:
        if ((rc = proto_int_get_id(root, "job", 1, &m->job, err, errlen)) ||
            (rc = proto_int_get_id(root, "study", 1, &m->study, err, errlen)) ||
            (rc = proto_int_get_str(root, "digest", 1, m->digest, sizeof m->digest, err,
                                    errlen)))
            return rc;
        if (!proto_digest_ok(m->digest))
            return ts_err(err, errlen, TS_EINVAL,
                          "field \"digest\" must be %d lower-case hex digits (the SHA-256 of "
                          "the study's spec)", PROTO_DIGEST_HEX);
        j = cJSON_GetObjectItemCaseSensitive(root, "spec");
        if (j) {
            char hex[PROTO_DIGEST_HEX + 1];
            if (!cJSON_IsString(j) || !j->valuestring[0])
                return ts_err(err, errlen, TS_EINVAL,
                              "field \"spec\" of a job must be the study's spec text as a "
                              "string");
            m->spec_len = strlen(j->valuestring);
            proto_spec_digest(j->valuestring, m->spec_len, hex);
            if (strcmp(hex, m->digest) != 0)
                return ts_err(err, errlen, TS_EINVAL,
                              "field \"spec\" does not match field \"digest\" (its SHA-256 "
                              "is %.16s...)", hex);
            if (!(m->spec_text = strdup(j->valuestring)))
                return ts_err(err, errlen, TS_ENOMEM, "out of memory");
        }
        j = cJSON_GetObjectItemCaseSensitive(root, "rows");
        if (!j)
            return ts_err(err, errlen, TS_EINVAL, "missing field \"rows\"");
        return proto_int_decode_job_rows(j, l, &m->rows, err, errlen);
    case PROTO_RESULT:
        if ((rc = proto_int_get_id(root, "job", 1, &m->job, err, errlen)) ||
            (rc = proto_int_get_id(root, "study", 1, &m->study, err, errlen)))
            return rc;
        return proto_int_decode_result(root, data, dlen, l, &m->rows, err, errlen);
    case PROTO_REJECT:
        if ((rc = proto_int_get_id(root, "job", 1, &m->job, err, errlen)) ||
            (rc = proto_int_get_id(root, "study", 1, &m->study, err, errlen)) ||
            (rc = proto_int_get_str(root, "code", 1, m->code, sizeof m->code, err, errlen)) ||
            (rc = proto_int_get_str(root, "message", 0, m->message, sizeof m->message, err,
                                    errlen)))
            return rc;
        if (!proto_int_name_ok(m->code))
            return ts_err(err, errlen, TS_EINVAL,
                          "field \"code\" of a reject must be a name such as \"bad_spec\"");
        return TS_OK;
    case PROTO_HEARTBEAT:
        if ((rc = proto_int_get_uint(root, "interval_ms", 0, 3600000, &u, err, errlen)))
            return rc;
        m->interval_ms = (uint32_t)u;
        u = 0;
        if ((rc = proto_int_get_uint(root, "liveness", 0, 1000, &u, err, errlen)))
            return rc;
        m->liveness = (uint32_t)u;
        return TS_OK;
    case PROTO_DISCONNECT:
        return proto_int_get_str(root, "message", 0, m->message, sizeof m->message, err, errlen);
    default:
        return ts_err(err, errlen, TS_EINVAL, "unknown message type");
    }
}

int proto_decode_msg(const void *buf, size_t len, const void *data, size_t dlen, int ndata,
                     int from, const proto_limits *l, proto_msg *m, char *err, size_t errlen)
{
    proto_limits def;
    if (!l) {
        proto_limits_default(&def);
        l = &def;
    }
    proto_msg_init(m, PROTO_NONE);
    if (len > l->max_msg)
        return ts_err(err, errlen, TS_ELIMIT,
                      "message of %zu bytes exceeds the limit of %zu bytes", len,
                      l->max_msg);
    if (ndata < 0 || ndata > 1)
        return ts_err(err, errlen, TS_EINVAL,
                      "%d frames after the header: a message is a header and at most one "
                      "data frame", ndata);
    if (ndata && dlen > l->max_msg)
        return ts_err(err, errlen, TS_ELIMIT,
                      "data frame of %zu bytes exceeds the limit of %zu bytes", dlen,
                      l->max_msg);
    if (!buf || len == 0)
        return ts_err(err, errlen, TS_EINVAL, "empty message: expected a JSON object");
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(buf, len, &end, 0);
    if (!root) {
        size_t at = end && end >= (const char *)buf ? (size_t)(end - (const char *)buf) : 0;
        return ts_err(err, errlen, TS_EINVAL,
                      "message is not valid JSON (error at byte %zu of %zu)", at, len);
    }
    const char *p = end, *stop = (const char *)buf + len;
    while (p < stop && (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n'))
        p++;
    int rc = TS_OK;
    const char *where = NULL;
    if (p != stop)
        rc = ts_err(err, errlen, TS_EINVAL,
                    "trailing bytes after the JSON object (at byte %zu of %zu)",
                    (size_t)(p - (const char *)buf), len);
    else if (!cJSON_IsObject(root))
        rc = ts_err(err, errlen, TS_EINVAL, "message must be a JSON object");
    if (rc == TS_OK) {
        const cJSON *rq = cJSON_GetObjectItemCaseSensitive(root, "req");
        if (rq) {
            if (!cJSON_IsString(rq) || strlen(rq->valuestring) > PROTO_MAX_REQ)
                rc = ts_err(err, errlen, TS_EINVAL,
                            "field \"req\" must be a string of at most %d bytes",
                            PROTO_MAX_REQ);
            else
                strcpy(m->req, rq->valuestring);
        }
    }
    if (rc == TS_OK && !proto_int_all_finite(root->child, &where))
        rc = ts_err(err, errlen, TS_EINVAL,
                    "field \"%.64s\" holds a non-finite number (NaN and infinities are "
                    "not allowed)", where);
    if (rc == TS_OK)
        /* an empty data frame is still a frame (a results page without rows) */
        rc = s_decode_body(root, ndata ? (data ? data : "") : NULL, ndata ? dlen : 0, from, l,
                           m, err, errlen);
    if (rc == TS_OK && ndata && m->type != PROTO_RESULT &&
        !(m->type == PROTO_TABLES && m->want_rows))
        rc = ts_err(err, errlen, TS_EINVAL,
                    "a \"%s\" message has no data frame (only a result and a results page "
                    "with rows do); got one of %zu bytes", proto_type_name(m->type), dlen);
    cJSON_Delete(root);
    if (rc != TS_OK) {
        char req[PROTO_MAX_REQ + 1];
        memcpy(req, m->req, sizeof req);
        proto_msg_clear(m);
        memcpy(m->req, req, sizeof req);
    }
    return rc;
}


int proto_decode(const void *buf, size_t len, int from, const proto_limits *l, proto_msg *m,
                 char *err, size_t errlen)
{
    return proto_decode_msg(buf, len, NULL, 0, 0, from, l, m, err, errlen);
}
