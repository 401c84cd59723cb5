/* rpc_watch.h - follow a study until it ends: a progress bar on a terminal
 * (done/total, rows/s, ETA), plain lines otherwise, JSON lines with --json.
 * Used by `status --watch` and `submit --wait`. */
#ifndef TS_RPC_WATCH_H
#define TS_RPC_WATCH_H

#include <stdint.h>

#include "client/rpc.h"

/* Poll the study's status (every 100 ms) until it is done, failed or
 * cancelled, showing progress on stdout. *final (may be NULL) gets the
 * last state. Returns TS_EXIT_OK when done, TS_EXIT_FAIL when failed or
 * cancelled, or rpc_request's exit code when the broker stops answering. */
int rpc_watch(rpc_t *r, uint64_t study, int json, proto_study *final);

/* One study's state as a line: "study 3 sec41-mc: running 512/1000 rows
 * (0 failed), 41234 rows/s, 0.0 s elapsed, ETA 0.0 s". A parent study
 * (child studies, no rows of its own) shows no rows, rate or ETA:
 * "study 1 opt: done, 0.3 s elapsed, 16 child studies". */
void rpc_format_state(const proto_study *s, char *buf, size_t len);

/* The progress bar a terminal shows (without its carriage return):
 * "3    sec41-mc                [############------------] 512/1000  51%
 * 41234 rows/s  ETA 0.0 s"; a parent study's shows its child studies,
 * state and elapsed time instead of rows, rate and ETA. */
void rpc_format_bar(const proto_study *s, char *buf, size_t len);

#endif
