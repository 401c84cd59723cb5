/* rpc.h - the client's side of the broker conversation: one DEALER socket,
 * one request at a time, an answer or a clear "did not answer" after the
 * timeout, and the mapping of outcomes to tsimoa's exit codes.
 *
 * Every request and reply goes through proto/proto.h. Each request carries
 * a fresh tag ("req"); a late reply to an earlier request that timed out is
 * recognised by its tag and dropped. */
#ifndef TS_RPC_H
#define TS_RPC_H

#include <stddef.h>
#include <stdint.h>

#include "proto/proto.h"

typedef struct rpc rpc_t;

/* How long the client waits for the broker unless --timeout says (ms). */
#define RPC_DEFAULT_TIMEOUT_MS 5000

/* Connect to the broker's client endpoint (nothing is sent yet, so this
 * succeeds whether or not a broker is there). NULL with a message if the
 * endpoint is malformed or ZeroMQ fails. */
rpc_t *rpc_new(const char *endpoint, int timeout_ms, char *err, size_t errlen);

/* Close the socket and the context at once (linger 0); *r = NULL. NULL ok. */
void rpc_destroy(rpc_t **r);

/* Send req (its req tag is set here) and wait up to the timeout for the
 * reply with the same tag, decoded into *reply (the caller clears it,
 * also on failure). Returns 0 when a reply came, whatever its type
 * (PROTO_ERROR and PROTO_UNKNOWN included); TS_EIO when the broker did not
 * answer in time ("the broker at ... did not answer within N ms ..."),
 * TS_EINVAL when the reply could not be decoded. */
int rpc_call(rpc_t *r, proto_msg *req, proto_msg *reply, char *err, size_t errlen);

/* The endpoint given to rpc_new. */
const char *rpc_endpoint(const rpc_t *r);

/* One request by type with a study id (0 for none) and the reply checked:
 * returns TS_EXIT_OK with *reply of type want, or prints the reason to
 * stderr and returns the exit code (3 unreachable, 4 broker error, 1
 * unknown study, 4 unexpected reply type). prog is "tsimoa". */
int rpc_request(rpc_t *r, proto_msg *req, proto_type want, proto_msg *reply);

/* Fetch a study's tables and, if want_rows, every page of its rows merged
 * into reply->rows. Returns like rpc_request. */
int rpc_results(rpc_t *r, uint64_t study, int want_rows, proto_msg *reply);

/* Stream a study's rows: fetch its tables and rows a page at a time
 * (the broker's `results` paging) and call fn(ud, page, first) for each
 * reply as it arrives (first = 1 for the first, which carries the state
 * and tables; every page has the same columns). Only one page is held at
 * a time, so memory stays constant whatever the study's size. A non-zero
 * fn return stops and is returned; otherwise returns like rpc_request. */
typedef int (*rpc_page_fn)(void *ud, const proto_msg *page, int first);
int rpc_results_each(rpc_t *r, uint64_t study, rpc_page_fn fn, void *ud);

/* Parse a study id from the command line ("7"); prints an error and
 * returns TS_EXIT_USAGE if it is not one. */
int rpc_parse_id(const char *cmd, const char *text, uint64_t *id);

#endif
