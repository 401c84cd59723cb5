/* curve.h - configure CurveZMQ security on a ZeroMQ socket (RFC 26), and
 * tell loopback endpoints from the rest and tcp hosts and ports that do
 * not fit.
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

/* 1 if the endpoint can only be reached from this host (ipc://, inproc://,
 * tcp:// on 127.0.0.0/8, ::1 or localhost), 0 otherwise (a wildcard such as tcp:// then "*:5555",
 * tcp://0.0.0.0:..., an interface name or another address). */
int curve_endpoint_is_loopback(const char *endpoint);

/* 0 if a tcp:// endpoint's port (after its last ':') is neither '*' nor a
 * number from 1 to 65535 (libzmq keeps only the low 16 bits of a larger
 * one: :99999 would be :34463 without a word); 1 otherwise, and for every
 * other transport. */
int curve_endpoint_port_ok(const char *endpoint);

/* NULL if a tcp:// endpoint's host is well formed (and for every other
 * transport); otherwise what is wrong with it and how to write it, e.g.
 * "the IPv6 address has no closing ']' (write an IPv6 address in
 * brackets, e.g. tcp://[::1]:5556)". Refused: a host that starts with '['
 * without its ']' directly before the last ':' (the ':PORT'), an empty
 * host ("tcp://:5556", "tcp://[]:5556"), and a '[' or ']' in a host not in
 * brackets. libzmq connects to such an endpoint without an error and then
 * never reaches anything; its bind says "No such device". Only the part
 * after a "SOURCE;" prefix is judged. */
const char *curve_endpoint_host_problem(const char *endpoint);

#endif
