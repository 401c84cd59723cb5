/* curve.h - configure CurveZMQ security on a ZeroMQ socket (RFC 26).
 * (Whether an endpoint is loopback, and tcp hosts and ports that do not
 * fit, are told by proto/epcheck.h.)
 *
 * Server side (the broker's ROUTER sockets): curve_setup_server() before
 * zmq_bind(), and a ZAP handler (server/zap.h) bound BEFORE that bind: a
 * CURVE server without a ZAP handler accepts every client key.
 * Peer side (worker and client DEALERs): curve_setup_client() before
 * zmq_connect(), with the peer's own key pair and the broker's public key. */
#ifndef TS_CURVE_H
#define TS_CURVE_H

#include "proto/keys.h"

#include <stddef.h>

/* The ZAP domains the broker sets on its two sockets; the ZAP handler
 * checks workers against one allow-list and clients against the other. */
#define CURVE_DOMAIN_WORKERS "tsimoa-workers"
#define CURVE_DOMAIN_CLIENTS "tsimoa-clients"

/* Make sock a CURVE server with the secret key own->secret_key and the ZAP
 * domain (CURVE_DOMAIN_*). Fails (TS_EINVAL) without a secret key, TS_EIO
 * when libzmq refuses an option. */
int curve_setup_server(void *sock, const keys_pair *own, const char *domain, char *err,
                       size_t errlen);

/* Make sock a CURVE client with its own key pair and the server's public
 * key (Z85). */
int curve_setup_client(void *sock, const keys_pair *own, const char *server_public, char *err,
                       size_t errlen);

/* Load the key files a worker or client needs (its own secret key file and
 * the broker's public key file) and configure sock with them. Both paths
 * NULL or "": nothing to do (plain, unauthenticated connection), returns 0.
 * One given without the other is an error that names the missing one.
 * sock NULL: only check that the files are usable (a configuration check
 * before any socket exists). */
int curve_setup_client_files(void *sock, const char *secret_path, const char *broker_pub_path,
                             char *err, size_t errlen);

#endif
