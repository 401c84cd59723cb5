/* statusload.c - status-polling load: C client sockets (DEALER) each asking
 * the broker for one study's status at R Hz for S seconds, in one process
 * and one loop turning every 1 ms; prints the request count and the latency
 * percentiles (bench/load_status.sh).
 *
 *   statusload --endpoint EP --study ID [--clients 100] [--hz 100] [--seconds 10]
 *              [--slow-ms MS] [--until-done AFTER_S]
 *
 * --until-done: stop AFTER_S seconds after a reply says the study ended
 * (done, failed, cancelled), or at --seconds, whichever comes first.
 *
 * Output, one figure a line:
 *   statusload requests N replies N errors N lost N
 *   statusload latency_ms p50 X p90 X p99 X max X
 *   statusload slow N (replies over MS ms, with --slow-ms; lost ones count)
 *   statusload ended_after_s X (with --until-done: when the end was seen)
 *   statusload cpu_s X (this process, all its threads: user + system) */
#include "base/err.h"
#include "proto/proto.h"

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <zmq.h>

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

#define TICK_NS 1000000L /* 1 ms between turns */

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
    double secs = 10, slow_ms = -1, after = -1, ended_at = -1;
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
        else if (!strcmp(argv[i], "--slow-ms"))
            slow_ms = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--until-done"))
            after = atof(argv[i + 1]);
    }
    if (!ep || nc < 1 || nc > 10000 || hz < 1 || hz > 10000 || !(secs > 0)) {
        fprintf(stderr, "usage: statusload --endpoint EP --study ID [--clients N] [--hz R] "
                        "[--seconds S] [--slow-ms MS] [--until-done AFTER_S]\n");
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
    struct pollfd *pfd = calloc((size_t)nc, sizeof *pfd);
    unsigned long requests = 0, replies = 0, errors = 0, lost = 0, slow = 0;
    double period = 1.0 / hz, t0, end;
    int linger = 0;

    if (!s || !sent_at || !next || !lat || !pfd)
        return 1;
    for (int i = 0; i < nc; i++) {
        s[i] = zmq_socket(ctx, ZMQ_DEALER);
        zmq_setsockopt(s[i], ZMQ_LINGER, &linger, sizeof linger);
        if (zmq_connect(s[i], ep) != 0) {
            fprintf(stderr, "statusload: connect %s: %s\n", ep, zmq_strerror(errno));
            return 2;
        }
        size_t fl = sizeof pfd[i].fd;
        zmq_getsockopt(s[i], ZMQ_FD, &pfd[i].fd, &fl);
        pfd[i].events = POLLIN;
    }
    t0 = s_now();
    end = t0 + secs;
    for (int i = 0; i < nc; i++)
        next[i] = t0 + period * i / nc; /* spread the clients over one period */
    /* One turn per tick: take every reply waiting, then send every request
     * due. Sleeping to the next tick (not zmq_poll over 100 sockets, which
     * costs a system call per socket) keeps the tool's own CPU small, since
     * it shares the cores with the study it measures; each socket's ZMQ_FD,
 * polled in one system call, says which sockets to read. A reply is timed when
     * the turn after its arrival sees it, so latencies are over-stated by up
     * to one tick, never under-stated. */
    struct timespec tick;
    clock_gettime(CLOCK_MONOTONIC, &tick);
    for (int draining = 0;;) {
        double now = s_now();
        if (!draining && now >= end) {
            draining = 1; /* requests in flight at the end get up to 2 s */
            end = now + 2.0;
        }
        int pending = 0;
        if (poll(pfd, (nfds_t)nc, 0) < 0 && errno != EINTR)
            break;
        for (int i = 0; i < nc; i++) {
            /* a socket is read when its ZMQ_FD says something came, or as a
             * fall-back when its answer is 20 ms late */
            if (!(pfd[i].revents & POLLIN) && !(sent_at[i] > 0 && now - sent_at[i] > 0.02))
                goto send;
            zmq_msg_t msg;
            zmq_msg_init(&msg);
            while (zmq_msg_recv(&msg, s[i], ZMQ_DONTWAIT) >= 0) {
                proto_msg r;
                if (zmq_msg_size(&msg) == 0)
                    continue;
                if (proto_decode(zmq_msg_data(&msg), zmq_msg_size(&msg), PROTO_FROM_BROKER, NULL,
                                 &r, err, sizeof err) != 0 || r.type != PROTO_STATE)
                    errors++;
                else if (after >= 0 && ended_at < 0 && r.info.state != PROTO_QUEUED &&
                         r.info.state != PROTO_RUNNING) {
                    ended_at = now;
                    if (now + after < end)
                        end = now + after;
                }
                proto_msg_clear(&r);
                replies++;
                if (sent_at[i] > 0 && nlat < cap)
                    lat[nlat++] = (now - sent_at[i]) * 1000.0;
                if (sent_at[i] > 0 && slow_ms >= 0 && (now - sent_at[i]) * 1000.0 > slow_ms)
                    slow++;
                sent_at[i] = 0;
            }
            zmq_msg_close(&msg);
        send:
            if (sent_at[i] > 0 && now - sent_at[i] > 2.0) {
                lost++; /* no answer in 2 s: counted lost, the client goes on */
                sent_at[i] = 0;
            }
            if (!draining && sent_at[i] == 0 && now >= next[i]) {
                if (zmq_send(s[i], req, reqlen, ZMQ_DONTWAIT) == (int)reqlen) {
                    sent_at[i] = now;
                    requests++;
                }
                next[i] += period;
                if (next[i] < now)
                    next[i] = now + period; /* a client behind schedule skips, it does not burst */
            }
            pending += sent_at[i] > 0;
        }
        if (draining && (!pending || now >= end))
            break;
        tick.tv_nsec += TICK_NS;
        if (tick.tv_nsec >= 1000000000L) {
            tick.tv_sec++;
            tick.tv_nsec -= 1000000000L;
        }
        if (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &tick, NULL) != 0 && errno != EINTR)
            break;
        now = s_now();
        if (now > (double)tick.tv_sec + tick.tv_nsec * 1e-9 + 0.01) /* far behind: no catch-up burst */
            clock_gettime(CLOCK_MONOTONIC, &tick);
    }
    for (int i = 0; i < nc; i++)
        if (sent_at[i] > 0)
            lost++;
    qsort(lat, nlat, sizeof *lat, s_cmp);
#define PCT(p) (nlat ? lat[(size_t)((p) * (double)(nlat - 1))] : 0.0)
    double ran = s_now() - t0;
    printf("statusload requests %lu replies %lu errors %lu lost %lu rate %.0f/s\n", requests,
           replies, errors, lost, (double)replies / (ran < secs ? ran : secs));
    printf("statusload latency_ms p50 %.3f p90 %.3f p99 %.3f max %.3f\n", PCT(0.5), PCT(0.9),
           PCT(0.99), nlat ? lat[nlat - 1] : 0.0);
    if (slow_ms >= 0)
        printf("statusload slow %lu (over %.1f ms, lost ones included)\n", slow + lost, slow_ms);
    if (after >= 0)
        printf("statusload ended_after_s %.3f\n", ended_at < 0 ? -1.0 : ended_at - t0);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("statusload cpu_s %.3f\n", (double)ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 +
                                            (double)ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6);
    for (int i = 0; i < nc; i++)
        zmq_close(s[i]);
    zmq_ctx_term(ctx);
    free(req);
    free(s);
    free(sent_at);
    free(next);
    free(lat);
    free(pfd);
    return errors || lost ? 1 : 0;
}
