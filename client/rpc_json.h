/* rpc_json.h - the client's --json output: a study's state, a list, a
 * pong, rows, as JSON documents on stdout. This is tsimoa's output format
 * for scripts (documented in tsimoa(1)), built from decoded proto_msg
 * values; it is not the wire format, which only proto/ builds and parses.
 * 64-bit ids are strings, as on the wire. */
#ifndef TS_RPC_JSON_H
#define TS_RPC_JSON_H

#include <cjson/cJSON.h>

#include "proto/proto.h"

/* A study as an object: id, parent, name, kind, model, state, rows_total,
 * rows_done, rows_failed, rate, elapsed, eta (null when unknown),
 * children, message. NULL if out of memory. */
cJSON *rpc_json_study(const proto_study *s);

/* Rows as an array of {"row", "status", "reason", "inputs": {name: x},
 * "outputs": {name: y}}; NaN becomes null. NULL if out of memory. */
cJSON *rpc_json_rows(const proto_rows *r);

/* Print j (pretty) and a newline on stdout and delete it. Returns
 * TS_EXIT_OK, or TS_EXIT_FAIL if j is NULL (out of memory). */
int rpc_json_print(cJSON *j);

/* {"endpoint", "version", "workers", "studies", "ms"} */
int rpc_json_print_pong(const proto_msg *rep, double ms);

/* A number, or null when NaN / infinite. */
cJSON *rpc_json_number(double x);

#endif
