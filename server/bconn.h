/* bconn.h - how many connections each of the broker's endpoints holds, and
 * a cap on each, so that idle or hostile peers cannot take every
 * descriptor the broker has (each TCP or ipc connection is one).
 *
 * ZeroMQ has no per-socket connection limit, so the broker watches each
 * ROUTER socket's monitor (ZMQ_EVENT_ACCEPTED and ZMQ_EVENT_DISCONNECTED
 * carry the connection's descriptor) and keeps a table of descriptors per
 * endpoint. A connection accepted while its endpoint holds its cap is shut
 * down at once (shutdown(2); libzmq then closes it) and logged: the first
 * one with the endpoint, the cap and the peer, later ones as a count every
 * 10 s. A message that arrives on a connection that was not admitted is
 * dropped (its ZMQ_EVENT_ACCEPTED is always sent before the connection can
 * carry a message, so the table is brought up to date first).
 *
 * The caps leave BCONN_RESERVE descriptors for the store and ZeroMQ's own
 * and BCONN_ADMIN_MAX for the admin endpoint, a local ipc:// socket served
 * like the clients' one but never counted against it: an operator on the
 * broker's host can always ask for `status`, however many peers hold the
 * other endpoints. Internal to server/. */
#ifndef TS_BCONN_H
#define TS_BCONN_H

#include <stddef.h>

enum { BCONN_CLIENTS, BCONN_WORKERS, BCONN_ADMIN, BCONN_N };

#define BCONN_ADMIN_MAX 16 /* connections the admin endpoint takes */
#define BCONN_RESERVE 64   /* descriptors kept for the store, logs and ZeroMQ */

typedef struct bconn bconn_t;

/* The caps for the clients and workers endpoints under a descriptor limit
 * of nofile (RLIMIT_NOFILE): want_* as configured, 0 = derived (what the
 * limit leaves after BCONN_RESERVE, the admin endpoint's BCONN_ADMIN_MAX
 * when admin is set, and the other endpoint's explicit cap, shared evenly).
 * TS_EINVAL, naming the keys and the fix, when explicit caps do not fit
 * under the limit or it leaves fewer than 2 connections per endpoint. */
int bconn_caps(size_t nofile, size_t want_clients, size_t want_workers, int admin,
               size_t *clients, size_t *workers, char *err, size_t errlen);

bconn_t *bconn_new(void *ctx);

/* Watch the ROUTER sock as endpoint which, named name ("clients"), ep
 * for the log (bconn_set_endpoint gives the bound one), its cap set by the
 * configuration key key (for the log; NULL for the admin endpoint), at most
 * cap connections. Call once per endpoint, before the bind. TS_EIO if the
 * monitor cannot be set up. */
int bconn_watch(bconn_t *c, int which, void *sock, const char *name, const char *ep,
                const char *key, size_t cap, char *err, size_t errlen);
void bconn_set_endpoint(bconn_t *c, int which, const char *ep);
/* Stop watching (before the socket is closed: its bind failed). */
void bconn_unwatch(bconn_t *c, int which);

/* The monitor sockets' descriptors (ZMQ_FD), for a plain poll: up to max
 * of them in fds[]; returns how many. One turns readable when an event
 * arrives after bconn_handle read its monitor empty (it reads until
 * EAGAIN, and nothing else reads or writes a monitor), so the loop calls
 * bconn_handle only then and zmq_poll does not ask each monitor for its
 * events (a getpid and a poll apiece) twice every turn. */
size_t bconn_fds(const bconn_t *c, int *fds, size_t max);

/* Read every waiting monitor event: count, cut connections past the caps,
 * log. Never blocks. Returns 1 if a monitor was not read until EAGAIN (an
 * error: call again next turn, its descriptor may not turn readable), else 0. */
int bconn_handle(bconn_t *c, double now);

/* May a message that came on descriptor fd (ZMQ_SRCFD; <0 unknown) of
 * endpoint which be served? 0 only for a connection that was cut. */
int bconn_admitted(bconn_t *c, int which, int fd, double now);

/* Connections admitted on an endpoint now, its cap, connections cut
 * since the start. */
size_t bconn_count(const bconn_t *c, int which);
size_t bconn_cap(const bconn_t *c, int which);
unsigned long bconn_cut_total(const bconn_t *c, int which);

/* Log the counts of cuts not yet logged (every 10 s). */
void bconn_tick(bconn_t *c, double now);

/* Stop the monitors; before the sockets are closed. */
void bconn_destroy(bconn_t **c);

#endif
