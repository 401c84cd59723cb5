/* statusload.c - status-polling load: C client sockets (DEALER) each asking
 * the broker for one study's status at R Hz for S seconds, in one process
 * and one loop turning every 1 ms; prints the request count and the latency
 * percentiles (bench/load_status.sh).
 *
 *   statusload --endpoint EP --study ID [--clients 100] [--hz 100] [--seconds 10]
 *              [--slow-ms MS] [--until-done AFTER_S] [--control EP2]
 *
 * --until-done: stop AFTER_S seconds after a reply says the study ended
 * (done, failed, cancelled), or at --seconds, whichever comes first.
 *
 * --control: a second broker, idle, asked for the same study each time the
 * first client asks (its answer, whatever it says, is only timed). A reply
 * of the broker under test is then judged against the control's reply to
 * the request sent with it (or the last one before it): what the machine
 * did to both (this process not scheduled, every core busy) is not the
 * broker's, what only the broker under test took is.
 *
 * Output, one figure a line:
 *   statusload requests N replies N errors N lost N
 *   statusload latency_ms p50 X p90 X p99 X max X
 *   statusload slow N (replies over MS ms, with --slow-ms; lost ones count)
 *   statusload ended_after_s X (with --until-done: when the end was seen)
 *   statusload control latency_ms p50 X max X (with --control)
 *   statusload slow_beyond_control N (with --slow-ms and --control: replies
 *       over MS ms slower than the control's, lost ones included)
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
    const char *ep = NULL, *cep = NULL;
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
        else if (!strcmp(argv[i], "--control"))
            cep = argv[i + 1];
    }
    if (!ep || nc < 1 || nc > 10000 || hz < 1 || hz > 10000 || !(secs > 0)) {
        fprintf(stderr, "usage: statusload --endpoint EP --study ID [--clients N] [--hz R] "
                        "[--seconds S] [--slow-ms MS] [--until-done AFTER_S] [--control EP2]\n");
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
    /* the control's rounds (send time, latency in ms, -1 while unanswered)
     * and the slow replies of the broker under test (send time, latency) */
    void *cs = NULL;
    double *csent = malloc(cap * sizeof *csent), *clat = malloc(cap * sizeof *clat);
    double *ssent = malloc(cap * sizeof *ssent), *slat = malloc(cap * sizeof *slat);
    size_t nctl = 0, nslow = 0;
    double period = 1.0 / hz, t0, end;
    int linger = 0;

    if (!s || !sent_at || !next || !lat || !pfd || !csent || !clat || !ssent || !slat)
        return 1;
    if (cep) {
        cs = zmq_socket(ctx, ZMQ_DEALER);
        zmq_setsockopt(cs, ZMQ_LINGER, &linger, sizeof linger);
        if (zmq_connect(cs, cep) != 0) {
            fprintf(stderr, "statusload: connect %s: %s\n", cep, zmq_strerror(errno));
            return 2;
        }
    }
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
        if (cs) { /* the control's replies, in the order of its requests */
            zmq_msg_t msg;
            zmq_msg_init(&msg);
            while (zmq_msg_recv(&msg, cs, ZMQ_DONTWAIT) >= 0) {
                size_t k = 0;
                if (zmq_msg_size(&msg) == 0)
                    continue;
                while (k < nctl && clat[k] >= 0)
                    k++;
                if (k < nctl)
                    clat[k] = (now - csent[k]) * 1000.0;
            }
            zmq_msg_close(&msg);
        }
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
                if (sent_at[i] > 0 && slow_ms >= 0 && (now - sent_at[i]) * 1000.0 > slow_ms &&
                    nslow < cap) {
                    slow++;
                    ssent[nslow] = sent_at[i];
                    slat[nslow++] = (now - sent_at[i]) * 1000.0;
                }
                sent_at[i] = 0;
            }
            zmq_msg_close(&msg);
        send:
            if (sent_at[i] > 0 && now - sent_at[i] > 2.0) {
                lost++; /* no answer in 2 s: counted lost, the client goes on */
                if (nslow < cap) {
                    ssent[nslow] = sent_at[i];
                    slat[nslow++] = 1e9;
                }
                sent_at[i] = 0;
            }
            if (!draining && sent_at[i] == 0 && now >= next[i]) {
                if (zmq_send(s[i], req, reqlen, ZMQ_DONTWAIT) == (int)reqlen) {
                    sent_at[i] = now;
                    requests++;
                }
                if (cs && i == 0 && nctl < cap &&
                    zmq_send(cs, req, reqlen, ZMQ_DONTWAIT) == (int)reqlen) {
                    csent[nctl] = now;
                    clat[nctl++] = -1;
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
    if (cs) {
        /* a slow reply is the broker's when it took MS ms more than the
         * control's reply to the round sent with it or last before it (a
         * control request never answered: the machine stalled them both) */
        unsigned long beyond = 0;
        double cmax = 0;
        for (size_t k = 0; k < nctl; k++) {
            if (clat[k] < 0)
                clat[k] = 1e9;
            if (clat[k] > cmax)
                cmax = clat[k];
        }
        for (size_t j = 0; j < nslow; j++) {
            double c = 0;
            for (size_t k = 0; k < nctl && csent[k] <= ssent[j]; k++)
                c = clat[k];
            beyond += slat[j] - c > slow_ms;
        }
        memcpy(csent, clat, nctl * sizeof *clat);
        qsort(csent, nctl, sizeof *csent, s_cmp);
        printf("statusload control latency_ms p50 %.3f max %.3f\n", nctl ? csent[nctl / 2] : 0.0,
               cmax);
        if (slow_ms >= 0)
            printf("statusload slow_beyond_control %lu (over %.1f ms more than the control's reply)\n",
                   beyond, slow_ms);
        zmq_close(cs);
    }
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
    free(csent);
    free(clat);
    free(ssent);
    free(slat);
    return errors || lost ? 1 : 0;
}
