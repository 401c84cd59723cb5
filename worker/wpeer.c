/* wpeer.c - see wpeer.h. */
#include "worker/wpeer.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <zmq.h>

#define WPEER_EVENTS (ZMQ_EVENT_CONNECTED | ZMQ_EVENT_CONNECT_RETRIED |                      \
                      ZMQ_EVENT_HANDSHAKE_SUCCEEDED | ZMQ_EVENT_HANDSHAKE_FAILED_AUTH |       \
                      ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL | ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL | \
                      ZMQ_EVENT_DISCONNECTED)

void wpeer_start(wpeer *p, void *ctx, void *sock, int tag)
{
    static unsigned seq; /* a new socket per reconnect: a new endpoint each */
    char ep[80];

    memset(p, 0, sizeof *p);
    snprintf(ep, sizeof ep, "inproc://tsimoa-wpeer-%d-%u", tag, seq++);
    p->mon = zmon_open(ctx, sock, ep, WPEER_EVENTS);
}

void wpeer_drain(wpeer *p)
{
    zmon_drain(p->mon, &p->n);
}

int wpeer_explain(wpeer *p, const char *ep, int curve, char *buf, size_t len)
{
    if (len)
        buf[0] = '\0';
    if (!p->mon)
        return 0;
    wpeer_drain(p);
    /* a ZeroMQ peer that is there and silent; but a refusal after a
     * handshake (the key taken off the broker's allow-list meanwhile, the
     * connection cut and the reconnection refused) is the news */
    if (p->n.handshakes && !p->n.failed_auth)
        return 0;
    if (p->n.failed_auth)
        snprintf(buf, len,
                 "the broker at %s refused this worker's CURVE key (ZAP status %u): put this "
                 "host's public key (the .pub of curve_secret_key) on the broker's "
                 "curve_allow_workers list",
                 ep, p->n.auth_status);
    else if (p->n.failed_proto && p->n.proto_error == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH)
        snprintf(buf, len,
                 curve ? "the broker at %s does not use CURVE but this worker does (unset "
                         "curve_secret_key and curve_broker_key, or give the broker its "
                         "curve_secret_key)"
                       : "the broker at %s requires CURVE authentication: set curve_secret_key "
                         "(this host's .key file, on the broker's curve_allow_workers list) and "
                         "curve_broker_key (the broker's .pub file)",
                 ep);
    else if (curve && (p->n.failed_proto || p->n.failed_other))
        snprintf(buf, len,
                 "the CURVE handshake with the broker at %s failed: is curve_broker_key the "
                 "broker's public key, and this host's public key on its curve_allow_workers "
                 "list?",
                 ep);
    else if (p->n.failed_proto)
        snprintf(buf, len,
                 "%s took the connection but the ZeroMQ handshake failed (protocol error 0x%x): "
                 "it is not a tsimoa broker, or one that requires CURVE authentication (then set "
                 "curve_secret_key and curve_broker_key): check --broker",
                 ep, p->n.proto_error);
    else if (!curve && (p->n.failed_other || (p->n.connected && p->n.disconnected)))
        /* hung up on before the greetings were through: a program that
         * closes what it accepts, a CURVE broker hanging up on a plain
         * worker, a broker whose endpoint is full */
        snprintf(buf, len,
                 "%s took the connection and closed it before the ZeroMQ handshake completed, "
                 "%d times: it is not a tsimoa broker, or one that requires CURVE "
                 "authentication (then set curve_secret_key and curve_broker_key) or whose "
                 "endpoint is full (its max_worker_connections): check --broker",
                 ep, p->n.failed_other > p->n.disconnected ? p->n.failed_other : p->n.disconnected);
    else if (curve && p->n.connected)
        snprintf(buf, len,
                 "%s took the connection but no ZeroMQ handshake completed: it is not a tsimoa "
                 "broker, or the CURVE keys do not match (is curve_broker_key the broker's public "
                 "key, and this host's on its curve_allow_workers list?): check --broker",
                 ep);
    else if (p->n.connected)
        /* the connection is held open and nobody greets: a web server
         * waiting for its request line, another program, a stopped broker */
        snprintf(buf, len,
                 "%s took the connection but is not a tsimoa broker (no ZeroMQ handshake), or "
                 "the broker there is stopped or hung: check --broker (the broker logs its "
                 "workers endpoint at start and writes it to its endpoints file)",
                 ep);
    else if (p->n.retried)
        snprintf(buf, len,
                 "nothing listens at %s (the connection was refused): check --broker and that "
                 "tsimoa-broker runs there",
                 ep);
    else
        snprintf(buf, len,
                 "no connection to %s could be made (no answer to the attempt: a host that is "
                 "down, or a firewall): check --broker and that tsimoa-broker runs there",
                 ep);
    return 1;
}

void wpeer_stop(wpeer *p, void *sock)
{
    zmon_close(p->mon, sock);
    p->mon = NULL;
}
