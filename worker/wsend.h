/* wsend.h - a worker child's messages to its broker: encoded
 * (proto/proto.h) and sent on its DEALER socket, a result's outputs block
 * handed to ZeroMQ as its data frame without a copy; the ready message
 * that announces what the child flies. A failure to encode or send is
 * logged here at the child's log level. */
#ifndef TSIMOA_WORKER_WSEND_H
#define TSIMOA_WORKER_WSEND_H

#include "proto/proto.h"
#include "worker/worker_conf.h"

#include <stddef.h>

/* Send one message without a data frame. 0, or -1 (it cannot be encoded,
 * or the broker is not taking messages). */
int wsend_msg(void *sock, int log_level, const proto_msg *m);

/* Send a result: its outputs block (made by proto_result_out_alloc) is the
 * data frame, encoded in place and handed to ZeroMQ (res->rows.out is
 * NULL after). 0 or -1. */
int wsend_result(void *sock, int log_level, proto_msg *res);

/* Send a message of type t with an optional message text. 0 or -1. */
int wsend_simple(void *sock, int log_level, proto_type t, const char *message);

/* The most rows this worker takes in one job: its max_rows, else what its
 * decoder takes by default (PROTO_DEF_ROWS_PER_MSG), and no more than a
 * result of its widest model can carry (PROTO_MAX_CELLS values). It is the
 * decoder's limit and is announced in ready, so the broker, whatever its
 * max_rows_per_job, never sends a job this worker would refuse or could not
 * answer. */
size_t wsend_job_rows(const worker_conf *c);

/* ready: every model of the registry with its digest, so the broker sends
 * only jobs of the same version of a model, and the row generator's build,
 * so it sends jobs only if this worker generates the rows it would; its
 * capacity and the most rows it takes in a job (max_rows, from
 * wsend_job_rows). 0 or -1. */
int wsend_ready(void *sock, int log_level, int capacity, size_t max_rows);

#endif
