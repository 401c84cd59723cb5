/* statusload.c - status-polling load: C client sockets (DEALER) each asking
 * the broker for one study's status at R Hz for S seconds, in one process
 * and one zmq_poll loop; prints the request count and the latency
 * percentiles (bench/load_status.sh).
 *
 *   statusload --endpoint EP --study ID [--clients 100] [--hz 100] [--seconds 10]
 *
 * Output, one figure a line:
 *   statusload requests N replies N errors N lost N
 *   statusload latency_ms p50 X p90 X p99 X max X */
#include "core/err.h"
#include "proto/proto.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <zmq.h>

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    const char *ep = NULL;
    uint64_t study = 1;
    int nc = 100, hz = 100;
    double secs = 10;
    char err[TS_ERRLEN], *req = NULL;
    size_t reqlen = 0;

    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--endpoint"))
            ep = argv[i + 1];
        else if (!strcmp(argv[i], "--study"))
            study = strtoull(argv[i + 1], NULL, 10);
        else if (!strcmp(argv[i], "--clients"))
            nc = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--hz"))
            hz = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--seconds"))
            secs = atof(argv[i + 1]);
    }
    if (!ep || nc < 1 || nc > 10000 || hz < 1 || hz > 10000 || !(secs > 0)) {
        fprintf(stderr, "usage: statusload --endpoint EP --study ID [--clients N] [--hz R] [--seconds S]\n");
        return 2;
    }
    proto_msg m;
    proto_msg_init(&m, PROTO_STATUS);
    m.study = study;
    if (proto_encode(&m, &req, &reqlen, err, sizeof err)) {
        fprintf(stderr, "statusload: %s\n", err);
        return 2;
    }
    void *ctx = zmq_ctx_new();
    void **s = calloc((size_t)nc, sizeof *s);
    double *sent_at = calloc((size_t)nc, sizeof *sent_at), *next = calloc((size_t)nc, sizeof *next);
    size_t cap = (size_t)(nc * hz * secs * 1.2) + 16, nlat = 0;
    double *lat = malloc(cap * sizeof *lat);
    zmq_pollitem_t *it = calloc((size_t)nc, sizeof *it);
    unsigned long requests = 0, replies = 0, errors = 0, lost = 0;
    double period = 1.0 / hz, t0, end;
    int linger = 0;

    if (!s || !sent_at || !next || !lat || !it)
        return 1;
    for (int i = 0; i < nc; i++) {
        s[i] = zmq_socket(ctx, ZMQ_DEALER);
        zmq_setsockopt(s[i], ZMQ_LINGER, &linger, sizeof linger);
        if (zmq_connect(s[i], ep) != 0) {
            fprintf(stderr, "statusload: connect %s: %s\n", ep, zmq_strerror(errno));
            return 2;
        }
        it[i] = (zmq_pollitem_t){ s[i], 0, ZMQ_POLLIN, 0 };
    }
    t0 = s_now();
    end = t0 + secs;
    for (int i = 0; i < nc; i++)
        next[i] = t0 + period * i / nc; /* spread the clients over one period */
    for (;;) {
        double now = s_now(), wake = end;
        if (now >= end)
            break;
        for (int i = 0; i < nc; i++) {
            if (sent_at[i] == 0 && now >= next[i]) {
                if (zmq_send(s[i], req, reqlen, ZMQ_DONTWAIT) == (int)reqlen) {
                    sent_at[i] = now;
                    requests++;
                }
                next[i] += period;
                if (next[i] < now)
                    next[i] = now + period; /* a client behind schedule skips, it does not burst */
            } else if (sent_at[i] > 0 && now - sent_at[i] > 2.0) {
                lost++; /* no answer in 2 s: counted lost, the client goes on */
                sent_at[i] = 0;
            }
            if (sent_at[i] == 0 && next[i] < wake)
                wake = next[i];
        }
        int ms = (int)((wake - now) * 1000);
        if (ms < 0)
            ms = 0;
        if (ms > 5)
            ms = 5;
        if (zmq_poll(it, nc, ms) < 0 && errno != EINTR)
            break;
        now = s_now();
        for (int i = 0; i < nc; i++) {
            if (!(it[i].revents & ZMQ_POLLIN))
                continue;
            zmq_msg_t msg;
            zmq_msg_init(&msg);
            while (zmq_msg_recv(&msg, s[i], ZMQ_DONTWAIT) >= 0) {
                proto_msg r;
                if (zmq_msg_size(&msg) == 0)
                    continue;
                if (proto_decode(zmq_msg_data(&msg), zmq_msg_size(&msg), PROTO_FROM_BROKER, NULL,
                                 &r, err, sizeof err) != 0 || r.type != PROTO_STATE)
                    errors++;
                proto_msg_clear(&r);
                replies++;
                if (sent_at[i] > 0 && nlat < cap)
                    lat[nlat++] = (now - sent_at[i]) * 1000.0;
                sent_at[i] = 0;
            }
            zmq_msg_close(&msg);
        }
    }
    /* drain: requests still in flight at the end get up to 2 s */
    for (double until = s_now() + 2.0; s_now() < until;) {
        int pending = 0;
        for (int i = 0; i < nc; i++)
            pending += sent_at[i] > 0;
        if (!pending || zmq_poll(it, nc, 10) < 0)
            break;
        double now = s_now();
        for (int i = 0; i < nc; i++) {
            if (!(it[i].revents & ZMQ_POLLIN))
                continue;
            zmq_msg_t msg;
            zmq_msg_init(&msg);
            while (zmq_msg_recv(&msg, s[i], ZMQ_DONTWAIT) >= 0) {
                replies++;
                if (sent_at[i] > 0 && nlat < cap)
                    lat[nlat++] = (now - sent_at[i]) * 1000.0;
                sent_at[i] = 0;
            }
            zmq_msg_close(&msg);
        }
    }
    for (int i = 0; i < nc; i++)
        if (sent_at[i] > 0)
            lost++;
    qsort(lat, nlat, sizeof *lat, s_cmp);
#define PCT(p) (nlat ? lat[(size_t)((p) * (double)(nlat - 1))] : 0.0)
    printf("statusload requests %lu replies %lu errors %lu lost %lu rate %.0f/s\n", requests,
           replies, errors, lost, (double)replies / secs);
    printf("statusload latency_ms p50 %.3f p90 %.3f p99 %.3f max %.3f\n", PCT(0.5), PCT(0.9),
           PCT(0.99), nlat ? lat[nlat - 1] : 0.0);
    for (int i = 0; i < nc; i++)
        zmq_close(s[i]);
    zmq_ctx_term(ctx);
    free(req);
    free(s);
    free(sent_at);
    free(next);
    free(lat);
    free(it);
    return errors || lost ? 1 : 0;
}
