/* endpoint.c - see endpoint.h. */
#include "server/endpoint.h"

#include "base/err.h"
#include "proto/epcheck.h"
#include "server/slog.h"

#include <arpa/inet.h>
#include <errno.h>
#include <net/if.h>
#include <netdb.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <zmq.h>

#define HOST_MAX 256
#define ADDR_MAX 16 /* addresses of one host name bound */

/* Why a bind failed, in words an operator can act on. */
static int s_bind_error(const char *ep, const char *what, int e, char *err, size_t errlen)
{
    const char *why;
    switch (e) {
    case EADDRINUSE:
        return ts_err(err, errlen, TS_EIO,
                      "cannot bind the %s socket to %s: the port is in use (is another broker "
                      "running? choose another endpoint with --%s)", what, ep, what);
    case EADDRNOTAVAIL:
        why = "this host has no such address (give one of its own, e.g. tcp://127.0.0.1:PORT, "
              "or '*' for every address)";
        break;
    case ENODEV:
        why = "this host has no interface or address of that name";
        break;
    case EINVAL:
        why = "malformed endpoint (tcp://HOST:PORT, e.g. tcp://127.0.0.1:5555, "
              "tcp://[::1]:*, tcp://localhost:5555; '*' as the port picks a free one)";
        break;
    case EACCES:
        why = "permission denied (ports below 1024 need privileges)";
        break;
    case EPROTONOSUPPORT:
    case ENOCOMPATPROTO:
        why = "unknown transport (use tcp:// or ipc://)";
        break;
    default:
        why = zmq_strerror(e);
        break;
    }
    return ts_err(err, errlen, e == EINVAL ? TS_EINVAL : TS_EIO,
                  "cannot bind the %s socket to %s: %s (choose another endpoint with --%s)", what,
                  ep, why, what);
}

static int s_numeric(const char *host)
{
    unsigned char buf[sizeof(struct in6_addr)];
    return strcmp(host, "*") == 0 || inet_pton(AF_INET, host, buf) == 1 ||
           inet_pton(AF_INET6, host, buf) == 1;
}

/* ZMQ_IPV6 for the next bind only: an IPv4 bind without it keeps its
 * plain address (tcp://127.0.0.1:PORT, not an IPv4-mapped [::ffff:...]) */
static void s_ipv6(void *sock, int on)
{
    zmq_setsockopt(sock, ZMQ_IPV6, &on, sizeof on);
}

static void s_last(void *sock, const char *fallback, char *bound, size_t blen)
{
    size_t len = blen;
    if (zmq_getsockopt(sock, ZMQ_LAST_ENDPOINT, bound, &len) != 0)
        snprintf(bound, blen, "%s", fallback);
}

int endpoint_bind(void *sock, const char *ep, const char *what, char *bound, size_t blen,
                  char *err, size_t errlen)
{
    char host[HOST_MAX], port[32];

    s_ipv6(sock, 0);
    if (strncmp(ep, "tcp://", 6) != 0) {
        if (zmq_bind(sock, ep) != 0)
            return s_bind_error(ep, what, errno, err, errlen);
        s_last(sock, ep, bound, blen);
        return TS_OK;
    }
    const char *h = ep + 6, *colon, *bad = epcheck_host_problem(ep);
    size_t hl;
    if (bad)
        return ts_err(err, errlen, TS_EINVAL,
                      "cannot bind the %s socket to %s: %s; choose another endpoint with --%s",
                      what, ep, bad, what);
    if (*h == '[') {
        const char *close = strchr(h, ']');
        if (!close || close[1] != ':')
            return s_bind_error(ep, what, EINVAL, err, errlen);
        h++;
        hl = (size_t)(close - h);
        colon = close + 1;
    } else {
        colon = strrchr(h, ':');
        if (!colon)
            return ts_err(err, errlen, TS_EINVAL,
                          "cannot bind the %s socket to %s: no port (tcp://HOST:PORT; '*' as the "
                          "port picks a free one)", what, ep);
        hl = (size_t)(colon - h);
    }
    if (hl == 0 || hl >= sizeof host || strlen(colon + 1) >= sizeof port || !colon[1])
        return s_bind_error(ep, what, EINVAL, err, errlen);
    memcpy(host, h, hl);
    host[hl] = '\0';
    snprintf(port, sizeof port, "%s", colon + 1);
    /* libzmq keeps only the low 16 bits of a larger number: :99999 would
     * bind :34463 without a word */
    if (!epcheck_port_ok(ep))
        return ts_err(err, errlen, TS_EINVAL,
                      "cannot bind the %s socket to %s: port '%s' is not a number from 1 to 65535 "
                      "(or '*', which picks a free one; choose another endpoint with --%s)",
                      what, ep, port, what);

    /* an address, a wildcard or an interface name: libzmq binds it as is
     * (IPv6 ones with ZMQ_IPV6 set) */
    if (s_numeric(host) || if_nametoindex(host) != 0) {
        s_ipv6(sock, strchr(host, ':') != NULL);
        if (zmq_bind(sock, ep) != 0)
            return s_bind_error(ep, what, errno, err, errlen);
        s_last(sock, ep, bound, blen);
        return TS_OK;
    }

    /* a host name: every address it resolves to, IPv4 first, one port */
    struct addrinfo hints, *res = NULL;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    int g = getaddrinfo(host, NULL, &hints, &res);
    if (g != 0)
        return ts_err(err, errlen, TS_EIO,
                      "cannot bind the %s socket to %s: the host name '%s' does not resolve (%s; "
                      "give an address, e.g. tcp://127.0.0.1:%s)", what, ep, host,
                      gai_strerror(g), port);
    char addr[ADDR_MAX][INET6_ADDRSTRLEN + 2];
    size_t na = 0;
    for (int fam = 0; fam < 2; fam++)
        for (struct addrinfo *a = res; a && na < ADDR_MAX; a = a->ai_next) {
            char txt[INET6_ADDRSTRLEN];
            if (fam == 0 && a->ai_family == AF_INET)
                inet_ntop(AF_INET, &((struct sockaddr_in *)a->ai_addr)->sin_addr, txt, sizeof txt);
            else if (fam == 1 && a->ai_family == AF_INET6)
                inet_ntop(AF_INET6, &((struct sockaddr_in6 *)a->ai_addr)->sin6_addr, txt,
                          sizeof txt);
            else
                continue;
            char one_addr[INET6_ADDRSTRLEN + 2];
            snprintf(one_addr, sizeof one_addr, fam ? "[%s]" : "%s", txt);
            int dup = 0;
            for (size_t k = 0; k < na; k++)
                dup = dup || strcmp(addr[k], one_addr) == 0;
            if (!dup)
                snprintf(addr[na++], sizeof addr[0], "%s", one_addr);
        }
    freeaddrinfo(res);
    if (na == 0)
        return ts_err(err, errlen, TS_EIO,
                      "cannot bind the %s socket to %s: the host name '%s' has no IPv4 or IPv6 "
                      "address", what, ep, host);
    char one_ep[HOST_MAX + 64], first[HOST_MAX + 64];
    snprintf(one_ep, sizeof one_ep, "tcp://%s:%s", addr[0], port);
    s_ipv6(sock, addr[0][0] == '[');
    if (zmq_bind(sock, one_ep) != 0)
        return s_bind_error(ep, what, errno, err, errlen);
    s_last(sock, one_ep, first, sizeof first);
    /* the others on the port the first one got */
    const char *p = strrchr(first, ':');
    for (size_t k = 1; k < na && p; k++) {
        snprintf(one_ep, sizeof one_ep, "tcp://%s%s", addr[k], p);
        s_ipv6(sock, addr[k][0] == '[');
        if (zmq_bind(sock, one_ep) != 0)
            slog(SLOG_WARN, "%s endpoint %s: %s (%s) not bound: %s", what, ep, addr[k], host,
                 zmq_strerror(errno));
        else
            slog(SLOG_INFO, "%s endpoint %s also on %s", what, ep, one_ep);
    }
    snprintf(bound, blen, "%s", first);
    return TS_OK;
}
