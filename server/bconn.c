/* bconn.c - see bconn.h.
 *
 * Per descriptor one byte: 0 unknown, which+1 admitted on endpoint which,
 * S_CUT|(which+1) shut down for lack of room (until its
 * ZMQ_EVENT_DISCONNECTED). libzmq sends a connection's DISCONNECTED event
 * before it closes the descriptor, and events of one socket arrive in
 * order, so a descriptor number seen again in ACCEPTED is a new
 * connection. A connection that libzmq closes without that event (its
 * session terminated by the socket) leaves a stale entry: before refusing
 * anyone, an endpoint at its cap checks its entries (at most once a
 * second) and forgets those whose descriptor is no longer a connection to
 * it. */
#include "server/bconn.h"

#include "base/err.h"
#include "server/slog.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <zmq.h>

#define S_CUT 0x80u
#define S_BATCH 256        /* events of one monitor read before acting on them */
#define S_LOG_EVERY 10.0   /* s between the counts of cut connections */
#define S_SWEEP_EVERY 1.0  /* s between checks of a full endpoint's entries */

typedef struct {
    uint16_t event;
    uint32_t fd;
} s_event;

typedef struct {
    void *sock, *mon;
    char name[16], ep[512], key[40];
    size_t cap, n;
    unsigned long cut_total, cut_unlogged;
    int full;                 /* the "is full" line was logged */
    double last_log, last_sweep;
    int have_local;           /* the local address connections come to */
    int family;
    unsigned port;
    char path[sizeof(((struct sockaddr_un *)0)->sun_path)];
} s_ep;

struct bconn {
    void *ctx;
    s_ep ep[BCONN_N];
    unsigned char *st;
    size_t nst;
};

int bconn_caps(size_t nofile, size_t want_clients, size_t want_workers, int admin,
               size_t *clients, size_t *workers, char *err, size_t errlen)
{
    size_t keep = BCONN_RESERVE + (admin ? BCONN_ADMIN_MAX : 0);
    size_t room = nofile > keep ? nofile - keep : 0;
    const char *fix = "raise the descriptor limit (LimitNOFILE= in the systemd unit, ulimit -n) "
                      "or lower the caps";
    if (want_clients + want_workers > room)
        return ts_err(err, errlen, TS_EINVAL,
                      "max_client_connections (%zu) and max_worker_connections (%zu) need more "
                      "descriptors than the limit of %zu leaves (%zu, after %zu kept for the "
                      "store%s): %s", want_clients, want_workers, nofile, room, keep,
                      admin ? " and the admin endpoint" : "", fix);
    size_t left = room - want_clients - want_workers;
    size_t autos = (want_clients == 0) + (want_workers == 0);
    *clients = want_clients ? want_clients : left / (autos ? autos : 1);
    *workers = want_workers ? want_workers : left / (autos ? autos : 1);
    if (*clients < 2 || *workers < 2)
        return ts_err(err, errlen, TS_EINVAL,
                      "the descriptor limit of %zu leaves %zu client and %zu worker connections "
                      "(%zu descriptors are kept for the store%s): %s", nofile, *clients, *workers,
                      keep, admin ? " and the admin endpoint" : "", fix);
    return TS_OK;
}

bconn_t *bconn_new(void *ctx)
{
    bconn_t *c = calloc(1, sizeof *c);
    if (c)
        c->ctx = ctx;
    return c;
}

int bconn_watch(bconn_t *c, int which, void *sock, const char *name, const char *ep,
                const char *key, size_t cap, char *err, size_t errlen)
{
    s_ep *e = &c->ep[which];
    char mon_ep[80];
    snprintf(mon_ep, sizeof mon_ep, "inproc://tsimoa-conns-%d-%p", which, (void *)c);
    if (zmq_socket_monitor(sock, mon_ep, ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED) != 0)
        return ts_err(err, errlen, TS_EIO, "cannot watch the %s socket's connections: %s", name,
                      zmq_strerror(errno));
    void *m = zmq_socket(c->ctx, ZMQ_PAIR);
    /* no high-water mark: libzmq's I/O thread must never wait on us (it
     * holds the monitor's lock while it sends an event) */
    int zero = 0, linger = 0;
    if (!m || zmq_setsockopt(m, ZMQ_RCVHWM, &zero, sizeof zero) ||
        zmq_setsockopt(m, ZMQ_LINGER, &linger, sizeof linger) || zmq_connect(m, mon_ep)) {
        int e2 = errno;
        if (m)
            zmq_close(m);
        zmq_socket_monitor(sock, NULL, 0);
        return ts_err(err, errlen, TS_EIO, "cannot watch the %s socket's connections: %s", name,
                      zmq_strerror(e2));
    }
    e->sock = sock;
    e->mon = m;
    e->cap = cap;
    snprintf(e->name, sizeof e->name, "%s", name);
    snprintf(e->ep, sizeof e->ep, "%s", ep);
    snprintf(e->key, sizeof e->key, "%s", key ? key : "");
    return TS_OK;
}

void bconn_set_endpoint(bconn_t *c, int which, const char *ep)
{
    snprintf(c->ep[which].ep, sizeof c->ep[which].ep, "%s", ep);
}

void bconn_unwatch(bconn_t *c, int which)
{
    s_ep *e = &c->ep[which];
    if (!e->mon)
        return;
    zmq_socket_monitor(e->sock, NULL, 0);
    zmq_close(e->mon);
    memset(e, 0, sizeof *e);
    for (size_t fd = 0; fd < c->nst; fd++)
        if ((c->st[fd] & ~S_CUT) == (unsigned)(which + 1))
            c->st[fd] = 0;
}

size_t bconn_fds(const bconn_t *c, int *fds, size_t max)
{
    size_t n = 0;
    for (int i = 0; i < BCONN_N && n < max; i++) {
        int fd = -1;
        size_t fl = sizeof fd;
        if (c->ep[i].mon && zmq_getsockopt(c->ep[i].mon, ZMQ_FD, &fd, &fl) == 0 && fd >= 0)
            fds[n++] = fd;
    }
    return n;
}

/* The local address of a connected socket: 0, or -1 if fd is none. */
static int s_local(int fd, int *family, unsigned *port, char *path, size_t plen)
{
    struct sockaddr_storage a, p;
    socklen_t al = sizeof a, pl = sizeof p;
    if (getsockname(fd, (struct sockaddr *)&a, &al) != 0 ||
        getpeername(fd, (struct sockaddr *)&p, &pl) != 0)
        return -1;
    *family = a.ss_family;
    *port = 0;
    path[0] = '\0';
    if (a.ss_family == AF_INET)
        *port = ntohs(((struct sockaddr_in *)&a)->sin_port);
    else if (a.ss_family == AF_INET6)
        *port = ntohs(((struct sockaddr_in6 *)&a)->sin6_port);
    else if (a.ss_family == AF_UNIX) {
        const char *sp = ((struct sockaddr_un *)&a)->sun_path;
        size_t n = strnlen(sp, sizeof((struct sockaddr_un *)0)->sun_path);
        if (n >= plen)
            n = plen - 1;
        memcpy(path, sp, n);
        path[n] = '\0';
    }
    else
        return -1;
    return 0;
}

/* Is fd (still) a connection to endpoint e? The first connection seen
 * tells e's local port (or ipc path); IPv4 and IPv6 listeners of a host
 * name share the port. */
static int s_ours(s_ep *e, int fd)
{
    int fam;
    unsigned port;
    char path[sizeof e->path];
    if (s_local(fd, &fam, &port, path, sizeof path))
        return 0;
    if (!e->have_local) {
        e->have_local = 1;
        e->family = fam;
        e->port = port;
        snprintf(e->path, sizeof e->path, "%s", path);
        return 1;
    }
    if (fam == AF_UNIX || e->family == AF_UNIX)
        return fam == e->family && strcmp(path, e->path) == 0;
    return port == e->port;
}

static void s_peer(int fd, char *out, size_t len)
{
    struct sockaddr_storage p;
    socklen_t pl = sizeof p;
    char host[INET6_ADDRSTRLEN] = "?";
    snprintf(out, len, "a local process");
    if (getpeername(fd, (struct sockaddr *)&p, &pl) != 0)
        return;
    if (p.ss_family == AF_INET) {
        inet_ntop(AF_INET, &((struct sockaddr_in *)&p)->sin_addr, host, sizeof host);
        snprintf(out, len, "%s:%u", host, ntohs(((struct sockaddr_in *)&p)->sin_port));
    } else if (p.ss_family == AF_INET6) {
        inet_ntop(AF_INET6, &((struct sockaddr_in6 *)&p)->sin6_addr, host, sizeof host);
        snprintf(out, len, "[%s]:%u", host, ntohs(((struct sockaddr_in6 *)&p)->sin6_port));
    }
}

static int s_grow(bconn_t *c, size_t fd)
{
    if (fd < c->nst)
        return 0;
    size_t n = c->nst ? c->nst : 1024;
    while (n <= fd)
        n *= 2;
    unsigned char *st = realloc(c->st, n);
    if (!st)
        return -1;
    memset(st + c->nst, 0, n - c->nst);
    c->st = st;
    c->nst = n;
    return 0;
}

/* Forget what fd was (a connection closed without its event). */
static void s_forget(bconn_t *c, size_t fd)
{
    unsigned s = c->st[fd];
    if (s && !(s & S_CUT) && c->ep[s - 1].n)
        c->ep[s - 1].n--;
    c->st[fd] = 0;
}

/* A full endpoint: forget entries whose descriptor is no longer one of
 * its connections. */
static void s_sweep(bconn_t *c, int which, double now)
{
    s_ep *e = &c->ep[which];
    if (now - e->last_sweep < S_SWEEP_EVERY)
        return;
    e->last_sweep = now;
    for (size_t fd = 0; fd < c->nst; fd++)
        if (c->st[fd] == (unsigned char)(which + 1) && !s_ours(e, (int)fd)) {
            slog(SLOG_DEBUG, "%s endpoint: descriptor %zu closed without notice, forgotten",
                 e->name, fd);
            s_forget(c, fd);
        }
}

static void s_log_full(s_ep *e, int fd)
{
    char peer[INET6_ADDRSTRLEN + 16];
    s_peer(fd, peer, sizeof peer);
    if (e->key[0])
        slog(SLOG_WARN, "%s endpoint %s is full: %zu connections (%s %zu); a new connection "
             "from %s was closed at once, and so will be the next ones until one ends "
             "(counted every %.0f s); local administration has the admin endpoint",
             e->name, e->ep, e->n, e->key, e->cap, peer, S_LOG_EVERY);
    else
        slog(SLOG_WARN, "%s endpoint %s is full: %zu connections (at most %zu); a new "
             "connection from %s was closed at once", e->name, e->ep, e->n, e->cap, peer);
}

static void s_accepted(bconn_t *c, int which, const s_event *ev, size_t i, size_t nev,
                       double now)
{
    s_ep *e = &c->ep[which];
    size_t fd = ev[i].fd;
    if (s_grow(c, fd))
        return; /* out of memory: not counted, not cut */
    if (c->st[fd])
        s_forget(c, fd); /* closed without its event; this is a new one */
    if (e->n >= e->cap)
        s_sweep(c, which, now);
    if (e->n < e->cap) {
        e->n++;
        c->st[fd] = (unsigned char)(which + 1);
        if (e->full && e->n + (e->cap > 10 ? e->cap / 10 : 1) <= e->cap)
            e->full = 0;
        return;
    }
    c->st[fd] = (unsigned char)(S_CUT | (which + 1));
    /* already gone (its DISCONNECTED is in this batch) or the number taken
     * by another connection since: nothing to shut down */
    for (size_t j = i + 1; j < nev; j++)
        if (ev[j].event == ZMQ_EVENT_DISCONNECTED && ev[j].fd == ev[i].fd)
            return;
    if (!s_ours(e, (int)fd))
        return;
    if (!e->full) {
        e->full = 1;
        e->last_log = now;
        s_log_full(e, (int)fd);
    } else {
        e->cut_unlogged++;
    }
    e->cut_total++;
    shutdown((int)fd, SHUT_RDWR);
}

static void s_disconnected(bconn_t *c, int which, size_t fd)
{
    if (fd >= c->nst || (c->st[fd] & ~S_CUT) != (unsigned)(which + 1))
        return;
    s_forget(c, fd);
    s_ep *e = &c->ep[which];
    if (e->full && e->n + (e->cap > 10 ? e->cap / 10 : 1) <= e->cap) {
        e->full = 0;
        slog(SLOG_INFO, "%s endpoint %s has room again: %zu of %zu connections", e->name, e->ep,
             e->n, e->cap);
    }
}

/* Read up to S_BATCH events of one monitor; returns how many. *empty is
 * set when it was read until EAGAIN. */
static size_t s_read(void *mon, s_event *ev, int *empty)
{
    size_t n = 0;
    *empty = 0;
    while (n < S_BATCH) {
        zmq_msg_t a;
        zmq_msg_init(&a);
        if (zmq_msg_recv(&a, mon, ZMQ_DONTWAIT) < 0) {
            *empty = errno == EAGAIN;
            zmq_msg_close(&a);
            break;
        }
        int ok = zmq_msg_size(&a) == 6;
        if (ok) {
            memcpy(&ev[n].event, zmq_msg_data(&a), 2);
            memcpy(&ev[n].fd, (char *)zmq_msg_data(&a) + 2, 4);
        }
        int more = zmq_msg_more(&a);
        zmq_msg_close(&a);
        while (more) { /* the endpoint frame */
            zmq_msg_t b;
            zmq_msg_init(&b);
            if (zmq_msg_recv(&b, mon, 0) < 0) {
                zmq_msg_close(&b);
                break;
            }
            more = zmq_msg_more(&b);
            zmq_msg_close(&b);
        }
        if (ok)
            n++;
    }
    return n;
}

int bconn_handle(bconn_t *c, double now)
{
    s_event ev[S_BATCH];
    int all_empty = 1;
    for (int w = 0; w < BCONN_N; w++) {
        if (!c->ep[w].mon)
            continue;
        size_t n;
        int empty = 0;
        do {
            n = s_read(c->ep[w].mon, ev, &empty);
            for (size_t i = 0; i < n; i++) {
                if (ev[i].event == ZMQ_EVENT_ACCEPTED)
                    s_accepted(c, w, ev, i, n, now);
                else if (ev[i].event == ZMQ_EVENT_DISCONNECTED)
                    s_disconnected(c, w, ev[i].fd);
            }
        } while (n == S_BATCH);
        all_empty &= empty;
    }
    return !all_empty;
}

int bconn_admitted(bconn_t *c, int which, int fd, double now)
{
    if (fd < 0 || !c->ep[which].mon)
        return 1;
    if ((size_t)fd < c->nst && c->st[fd] == (unsigned char)(which + 1))
        return 1;
    /* its ACCEPTED event was sent before it could carry a message */
    bconn_handle(c, now);
    return (size_t)fd >= c->nst || c->st[fd] != (unsigned char)(S_CUT | (which + 1));
}

size_t bconn_count(const bconn_t *c, int which)
{
    return c->ep[which].n;
}

size_t bconn_cap(const bconn_t *c, int which)
{
    return c->ep[which].cap;
}

unsigned long bconn_cut_total(const bconn_t *c, int which)
{
    return c->ep[which].cut_total;
}

void bconn_tick(bconn_t *c, double now)
{
    for (int w = 0; w < BCONN_N; w++) {
        s_ep *e = &c->ep[w];
        if (!e->cut_unlogged || now - e->last_log < S_LOG_EVERY)
            continue;
        slog(SLOG_WARN, "%s endpoint %s: %lu more connections closed in the last %.0f s, "
             "%zu connections held (%s %zu)", e->name, e->ep, e->cut_unlogged, now - e->last_log,
             e->n, e->key[0] ? e->key : "at most", e->cap);
        e->cut_unlogged = 0;
        e->last_log = now;
    }
}

void bconn_destroy(bconn_t **cp)
{
    if (!cp || !*cp)
        return;
    bconn_t *c = *cp;
    for (int w = 0; w < BCONN_N; w++)
        bconn_unwatch(c, w);
    free(c->st);
    free(c);
    *cp = NULL;
}
