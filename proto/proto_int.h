/* proto_int.h - helpers shared by the protocol's files: proto.c (names,
 * messages in memory, field readers), proto_decode.c (messages),
 * proto_rows.c (row numbers, the data frames of results and pages) and
 * proto_encode.c. Not for use outside proto/. */
#ifndef TS_PROTO_INT_H
#define TS_PROTO_INT_H

#include "proto/proto.h"

#include <stddef.h>
#include <stdint.h>
#include <cjson/cJSON.h>

/* A name: 1..PROTO_MAX_NAME characters of [A-Za-z0-9_.:-]. */
int proto_int_name_ok(const char *s);
/* Every number in the list j (and below) finite? Else *where names the key. */
int proto_int_all_finite(const cJSON *j, const char **where);
/* No infinity among x[0..n) (NaN is allowed). */
int proto_int_doubles_ok(const double *x, size_t n);
/* n little-endian doubles from bytes p (any alignment) into x, byte by
 * byte: the decoder's path on a big-endian host (a copy on others). */
void proto_int_get_le_bytes(const unsigned char *p, double *x, size_t n);
void proto_int_free_strv(char **v, size_t n);

/* The type table: who may send t (PROTO_FROM_*), the keys it may carry
 * besides v, type and req (space-separated). */
int proto_int_type_from(proto_type t);
const char *proto_int_type_keys(proto_type t);

/* Field readers: each fails with a message naming the key. */
/* Keys of o all in allowed (space-separated) or extra, and distinct. */
int proto_int_check_keys(const cJSON *o, const char *what, const char *allowed,
                         const char *extra, char *err, size_t errlen);
int proto_int_get_uint(const cJSON *o, const char *key, int required, uint64_t max,
                       uint64_t *v, char *err, size_t errlen);
int proto_int_get_double(const cJSON *o, const char *key, double *v, char *err,
                         size_t errlen);
/* A string into buf[cap]; absent leaves buf. */
int proto_int_get_str(const cJSON *o, const char *key, int required, char *buf,
                      size_t cap, char *err, size_t errlen);
int proto_int_get_id(const cJSON *o, const char *key, int required, uint64_t *id,
                     char *err, size_t errlen);
/* An array of distinct names -> new char*[n]. */
int proto_int_get_names(const cJSON *j, const char *what, size_t maxn, char ***out,
                        size_t *nout, char *err, size_t errlen);

/* A job's "rows": {"n", "ranges"} only, into r->n and r->row. */
int proto_int_decode_job_rows(const cJSON *rj, const proto_limits *l, proto_rows *r,
                              char *err, size_t errlen);
/* A result: rows {"n", "ranges"}, out names, optional statuses and reasons
 * from the header, outputs and status bytes from the data frame. */
int proto_int_decode_result(const cJSON *root, const void *data, size_t dlen,
                            const proto_limits *l, proto_rows *r, char *err, size_t errlen);
/* A results page: its "rows" object rj (n, ranges, in, vary, out,
 * statuses, reasons) and its data frame (NULL: none came). */
int proto_int_decode_page(const cJSON *rj, const void *data, size_t dlen,
                          const proto_limits *l, proto_rows *r, char *err, size_t errlen);

#endif
