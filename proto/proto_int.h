/* proto_int.h - validation helpers shared by proto.c (decoding) and
 * proto_encode.c. Not for use outside proto/. */
#ifndef TS_PROTO_INT_H
#define TS_PROTO_INT_H

#include <stddef.h>
#include <cjson/cJSON.h>

/* A name: 1..PROTO_MAX_NAME characters of [A-Za-z0-9_.:-]. */
int proto_int_name_ok(const char *s);
/* Every number in the list j (and below) finite? Else *where names the key. */
int proto_int_all_finite(const cJSON *j, const char **where);
/* No infinity among x[0..n) (NaN is allowed). */
int proto_int_doubles_ok(const double *x, size_t n);

#endif
