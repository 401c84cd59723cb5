/* fakebroker.c - a scripted broker for the worker's tests facing a hostile
 * or broken broker (tests/integration/worker_hostile_broker.sh): a ROUTER
 * bound to an endpoint that sends what a script says, whatever the worker
 * asked for, and prints every message that comes back.
 *
 *   fakebroker --endpoint EP --endpoint-file FILE --script FILE [--sndhwm N]
 *
 * EP may be tcp://127.0.0.1:* (the bound endpoint is written to FILE). The
 * script is read line by line:
 *
 *   R          wait up to 60 s for a ready; later messages go to its sender
 *   S TEXT     send the one-frame message TEXT
 *   M TEXT     send the frame TEXT with more frames to come (the next S, M
 *              or E ends or continues the message)
 *   E          send an empty frame (ending the message)
 *   U TYPE     wait up to 60 s for a message of that type ("type":"TYPE")
 *   N TYPE     the next message (within 60 s) must be of that type
 *   W MS       print what comes for MS milliseconds
 *   P PATH     wait up to 60 s for the file PATH to exist (the test's go)
 *   F N BYTES  flood: send N one-frame messages of BYTES bytes of garbage,
 *              each as soon as the worker takes it, and stop when it has
 *              taken none for 2 s; print "== flooded K of N" (K sent)
 *   # TEXT     print the line
 *
 * Every message received is printed as "<< HEADER" (at most 400 bytes of
 * it) and "<< data N bytes" for each frame after the header. --sndhwm
 * sets the ROUTER's ZMQ_SNDHWM (messages queued here for the worker; the
 * libzmq default, 1000, without it). Exit 0 at the
 * end of the script; 1 (saying which) when R or U timed out or N saw another
 * message. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <zmq.h>

#define WAIT_MS 60000

static unsigned char s_id[256];
static size_t s_idlen;

static long long s_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* Receive one message within ms; print it. 1 if its header holds "want"
 * (then its sender is remembered when want is a ready), 0 otherwise or on
 * timeout. */
static int s_recv(void *sock, long long ms, const char *want)
{
    zmq_pollitem_t it = { sock, 0, ZMQ_POLLIN, 0 };
    if (zmq_poll(&it, 1, ms < 0 ? 0 : (long)ms) <= 0)
        return 0;
    unsigned char id[256];
    int idl = zmq_recv(sock, id, sizeof id, 0), more = 1, part = 0, hit = 0;
    size_t ml = sizeof more;
    zmq_getsockopt(sock, ZMQ_RCVMORE, &more, &ml);
    while (more) {
        zmq_msg_t m;
        zmq_msg_init(&m);
        if (zmq_msg_recv(&m, sock, 0) < 0)
            break;
        more = zmq_msg_more(&m);
        size_t n = zmq_msg_size(&m);
        const char *d = zmq_msg_data(&m);
        if (part++ == 0) {
            printf("<< %.*s\n", (int)(n > 400 ? 400 : n), d);
            hit = want && memmem(d, n, want, strlen(want)) != NULL;
        } else {
            printf("<< data %zu bytes\n", n);
        }
        zmq_msg_close(&m);
    }
    fflush(stdout);
    if (hit && strstr(want, "ready") && idl > 0 && (size_t)idl <= sizeof s_id) {
        memcpy(s_id, id, (size_t)idl);
        s_idlen = (size_t)idl;
    }
    return hit;
}

static int s_await(void *sock, const char *type)
{
    char want[80];
    snprintf(want, sizeof want, "\"type\":\"%.60s\"", type);
    for (long long end = s_ms() + WAIT_MS; s_ms() < end;)
        if (s_recv(sock, end - s_ms(), want))
            return 0;
    printf("== timed out waiting for a %s\n", type);
    return 1;
}

/* F N BYTES: see the top. */
static void s_flood(void *sock, long n, long bytes)
{
    size_t len = bytes > 0 ? (size_t)bytes : 1;
    char *buf = malloc(len);
    long k = 0;
    if (!buf) {
        printf("== flood: out of memory\n");
        return;
    }
    memset(buf, 'x', len);
    for (long long last = s_ms(); k < n && s_ms() - last < 2000;) {
        if (zmq_send(sock, s_id, s_idlen, ZMQ_SNDMORE | ZMQ_DONTWAIT) < 0) {
            if (zmq_errno() != EAGAIN)
                break;
            usleep(10000); /* the worker takes no more now */
            continue;
        }
        zmq_send(sock, buf, len, 0); /* the body follows its identity frame */
        k++;
        last = s_ms();
    }
    free(buf);
    printf("== flooded %ld of %ld\n", k, n);
}

int main(int argc, char **argv)
{
    const char *ep = NULL, *epfile = NULL, *script = NULL;
    int sndhwm = -1;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--endpoint")) ep = argv[i + 1];
        else if (!strcmp(argv[i], "--endpoint-file")) epfile = argv[i + 1];
        else if (!strcmp(argv[i], "--script")) script = argv[i + 1];
        else if (!strcmp(argv[i], "--sndhwm")) sndhwm = atoi(argv[i + 1]);
    }
    FILE *f = script ? fopen(script, "r") : NULL;
    if (!ep || !epfile || !f) {
        fprintf(stderr, "usage: fakebroker --endpoint EP --endpoint-file FILE --script FILE\n");
        return 2;
    }
    void *ctx = zmq_ctx_new(), *sock = zmq_socket(ctx, ZMQ_ROUTER);
    int one = 1, rc = 0, inmsg = 0;
    zmq_setsockopt(sock, ZMQ_ROUTER_MANDATORY, &one, sizeof one);
    if (sndhwm >= 0)
        zmq_setsockopt(sock, ZMQ_SNDHWM, &sndhwm, sizeof sndhwm);
    char bound[256];
    size_t bl = sizeof bound;
    FILE *ef;
    if (zmq_bind(sock, ep) != 0 || zmq_getsockopt(sock, ZMQ_LAST_ENDPOINT, bound, &bl) != 0 ||
        !(ef = fopen(epfile, "w"))) {
        fprintf(stderr, "fakebroker: cannot bind %s: %s\n", ep, zmq_strerror(zmq_errno()));
        return 2;
    }
    fprintf(ef, "%s\n", bound);
    fclose(ef);
    char *line = NULL;
    size_t cap = 0;
    ssize_t n;
    while (rc == 0 && (n = getline(&line, &cap, f)) > 0) {
        if (line[n - 1] == '\n')
            line[--n] = '\0';
        char c = line[0], *t = n > 2 ? line + 2 : line + n;
        size_t tl = n > 2 ? (size_t)n - 2 : 0;
        if (c == '#') {
            printf("%s\n", line);
        } else if (c == 'R') {
            rc = s_await(sock, "ready");
        } else if (c == 'U') {
            rc = s_await(sock, t);
        } else if (c == 'N') {
            char want[80];
            snprintf(want, sizeof want, "\"type\":\"%.60s\"", t);
            if (!s_recv(sock, WAIT_MS, want)) {
                printf("== the next message was not a %s\n", t);
                rc = 1;
            }
        } else if (c == 'W') {
            for (long long end = s_ms() + atoll(t); s_ms() < end;)
                s_recv(sock, end - s_ms(), NULL);
        } else if (c == 'P') {
            long long end = s_ms() + WAIT_MS;
            while (access(t, F_OK) != 0 && s_ms() < end)
                usleep(10000);
            if (access(t, F_OK) != 0) {
                printf("== timed out waiting for %s\n", t);
                rc = 1;
            }
        } else if (c == 'F') {
            long fn = 0, fb = 0;
            sscanf(t, "%ld %ld", &fn, &fb);
            s_flood(sock, fn, fb);
        } else if (c == 'S' || c == 'M' || c == 'E') {
            if (!inmsg && zmq_send(sock, s_id, s_idlen, ZMQ_SNDMORE) < 0)
                printf("== sending failed: %s\n", zmq_strerror(zmq_errno()));
            inmsg = c == 'M';
            zmq_send(sock, t, c == 'E' ? 0 : tl, c == 'M' ? ZMQ_SNDMORE : 0);
        }
        fflush(stdout);
    }
    free(line);
    fclose(f);
    int zero = 0;
    zmq_setsockopt(sock, ZMQ_LINGER, &zero, sizeof zero);
    zmq_close(sock);
    zmq_ctx_term(ctx);
    return rc;
}
