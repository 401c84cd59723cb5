/* peer.h - the socket chores of tests/tools/rogue's misbehaving peers: a
 * monotonic clock, a DEALER connected to the broker (CURVE when key files
 * are given), and sending and receiving one protocol message. Errors the
 * test cannot go on from print "rogue: ..." and exit 2. */
#ifndef TS_TOOLS_PEER_H
#define TS_TOOLS_PEER_H

#include "proto/proto.h"

/* Seconds on the monotonic clock. */
double peer_now(void);

/* A DEALER (linger 0) connected to ep; key and bkey are this peer's and the
 * broker's CURVE key files, NULL for a plain connection. */
void *peer_dealer(void *ctx, const char *ep, const char *key, const char *bkey);

/* Send m; a result as its header and data frame, the data frame resized by
 * dsize bytes (0: as encoded), ndata data frames (1 normally). 0 sent,
 * -1 not. */
int peer_send_as(void *s, const proto_msg *m, long dsize, int ndata);
int peer_send(void *s, const proto_msg *m); /* as encoded */

/* Receive one message from the broker within ms; 1 got it (m to be cleared
 * by the caller), 0 none or undecodable (said on stderr). */
int peer_recv(void *s, long ms, proto_msg *m);

#endif
