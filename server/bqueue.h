/* bqueue.h - what the broker holds for each client: the bytes of replies
 * handed to ZeroMQ and not yet written to the client's connection.
 *
 * Replies go out without a copy (zmq_msg_init_data); ZeroMQ calls back
 * when it has written (or dropped) one, from its I/O thread, and the
 * callback takes the reply's bytes off its client's count (atomics). A
 * client that sends requests and never reads their replies makes its
 * count grow: past the per-client bound its requests are no longer
 * served and its connection is shut down, which makes ZeroMQ drop what
 * was queued for it. Past the bound for all clients together, requests
 * are answered with a short "limit" error instead of their reply. So the
 * broker's memory for replies is at most max_queued_bytes plus one
 * reply. Internal to server/. */
#ifndef TS_BQUEUE_H
#define TS_BQUEUE_H

#include <stddef.h>

typedef struct bqueue bqueue_t;

bqueue_t *bqueue_new(size_t per_client, size_t total);
/* After zmq_ctx_term (no callback can come any more). */
void bqueue_destroy(bqueue_t **q);

/* Send [id][(empty)][buf] on the ROUTER sock, taking buf (malloc'd).
 * 0 sent, -1 not sent (peer gone, its pipe full: buf freed). */
int bqueue_send(bqueue_t *q, void *sock, const unsigned char *id, size_t idlen, int empty,
                char *buf, size_t len);
/* The same with a data frame after buf: [id][(empty)][buf][data], both
 * taken and counted (data NULL: as bqueue_send). */
int bqueue_send_data(bqueue_t *q, void *sock, const unsigned char *id, size_t idlen, int empty,
                     char *buf, size_t len, char *data, size_t dlen);

/* Bytes queued for one client / for all. */
size_t bqueue_client(bqueue_t *q, const unsigned char *id, size_t idlen);
size_t bqueue_total(const bqueue_t *q);

/* Is this client over its bound? The first time (until it falls back
 * under half of it) *first is set, for a single log line. */
int bqueue_over(bqueue_t *q, const unsigned char *id, size_t idlen, int *first);

/* Bounds. */
size_t bqueue_per_client(const bqueue_t *q);
size_t bqueue_all(const bqueue_t *q);

#endif
