/* peer.c - see peer.h. */
#include "tests/tools/lib/peer.h"

#include "base/err.h"
#include "proto/curve.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <zmq.h>

double peer_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

void *peer_dealer(void *ctx, const char *ep, const char *key, const char *bkey)
{
    void *s = zmq_socket(ctx, ZMQ_DEALER);
    int linger = 0;
    char err[TS_ERRLEN];
    zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger);
    if (curve_setup_client_files(s, key, bkey, err, sizeof err)) {
        fprintf(stderr, "rogue: %s\n", err);
        exit(2);
    }
    if (zmq_connect(s, ep) != 0) {
        fprintf(stderr, "rogue: cannot connect to %s: %s\n", ep, zmq_strerror(errno));
        exit(2);
    }
    return s;
}

int peer_send_as(void *s, const proto_msg *m, long dsize, int ndata)
{
    char *buf;
    void *data = NULL;
    size_t len, dlen = 0;
    char err[TS_ERRLEN];
    if (proto_encode_msg(m, &buf, &len, &data, &dlen, err, sizeof err)) {
        fprintf(stderr, "rogue: encoding: %s\n", err);
        exit(2);
    }
    if (!data)
        ndata = 0;
    int rc = zmq_send(s, buf, len, ndata ? ZMQ_SNDMORE : 0);
    size_t dl = (size_t)((long)dlen + dsize);
    unsigned char *d2 = calloc(dl + 1, 1);
    if (d2 && data)
        memcpy(d2, data, dl < dlen ? dl : dlen);
    for (int k = 0; rc >= 0 && k < ndata; k++)
        rc = zmq_send(s, d2, dl, k + 1 < ndata ? ZMQ_SNDMORE : 0);
    free(d2);
    free(buf);
    free(data);
    return rc < 0 ? -1 : 0;
}

int peer_send(void *s, const proto_msg *m)
{
    return peer_send_as(s, m, 0, 1);
}

int peer_recv(void *s, long ms, proto_msg *m)
{
    zmq_pollitem_t it = {s, 0, ZMQ_POLLIN, 0};
    proto_msg_init(m, PROTO_NONE);
    if (zmq_poll(&it, 1, ms) <= 0)
        return 0;
    zmq_msg_t f;
    zmq_msg_init(&f);
    if (zmq_msg_recv(&f, s, 0) < 0) {
        zmq_msg_close(&f);
        return 0;
    }
    char err[TS_ERRLEN];
    int rc = proto_decode(zmq_msg_data(&f), zmq_msg_size(&f), PROTO_FROM_BROKER, NULL, m, err,
                          sizeof err);
    zmq_msg_close(&f);
    if (rc) {
        proto_msg_clear(m);
        fprintf(stderr, "rogue: undecodable message from the broker: %s\n", err);
        return 0;
    }
    return 1;
}
