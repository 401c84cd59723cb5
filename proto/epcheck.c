/* epcheck.c - endpoint strings judged (see epcheck.h). */
#include "proto/epcheck.h"

#include <stddef.h>
#include <string.h>

int epcheck_is_loopback(const char *ep)
{
    const char *host, *end;
    size_t n;

    if (!ep)
        return 0;
    if (strncmp(ep, "ipc://", 6) == 0 || strncmp(ep, "inproc://", 9) == 0)
        return 1;
    if (strncmp(ep, "tcp://", 6) != 0)
        return 0; /* pgm, udp, ws...: not loopback as far as we can tell */
    host = ep + 6;
    /* "tcp://iface;host:port" binds a source address: judge the last part */
    if (strchr(host, ';'))
        host = strchr(host, ';') + 1;
    if (*host == '[') {
        end = strchr(host, ']');
        if (!end)
            return 0;
        n = (size_t)(end - host - 1);
        return n == 3 && memcmp(host + 1, "::1", 3) == 0;
    }
    end = strrchr(host, ':');
    n = end ? (size_t)(end - host) : strlen(host);
    if ((n == 9 && memcmp(host, "localhost", 9) == 0) || (n == 2 && memcmp(host, "lo", 2) == 0))
        return 1; /* the name, or Linux's loopback interface */
    if (n >= 4 && memcmp(host, "127.", 4) == 0) {
        for (size_t i = 4; i < n; i++)
            if (!((host[i] >= '0' && host[i] <= '9') || host[i] == '.'))
                return 0;
        return 1;
    }
    return 0;
}

int epcheck_port_ok(const char *ep)
{
    const char *port;
    size_t n;
    unsigned long v = 0;

    if (!ep || strncmp(ep, "tcp://", 6) != 0)
        return 1;
    port = strrchr(ep + 6, ':');
    if (!port)
        return 0;
    port++;
    if (strcmp(port, "*") == 0)
        return 1;
    n = strlen(port);
    if (n == 0 || n > 5 || strspn(port, "0123456789") != n)
        return 0;
    for (size_t i = 0; i < n; i++)
        v = v * 10 + (unsigned long)(port[i] - '0');
    return v >= 1 && v <= 65535;
}

/* 1 if host[0..n) reads as an IPv6 address: a ':' and otherwise only hex
 * digits, ':' and '.' (an IPv4 tail), then an optional %ZONE. An
 * interface alias such as eth0:1 has other letters and is left alone. */
static int s_ipv6_bare(const char *host, size_t n)
{
    const char *zone = memchr(host, '%', n);
    size_t m = zone ? (size_t)(zone - host) : n;
    return m > 0 && memchr(host, ':', m) && strspn(host, "0123456789abcdefABCDEF:.") >= m;
}

const char *epcheck_host_problem(const char *ep)
{
    const char *host, *port, *close;

    if (!ep || strncmp(ep, "tcp://", 6) != 0)
        return NULL;
    host = ep + 6;
    if (strchr(host, ';'))
        host = strchr(host, ';') + 1;
    port = strrchr(host, ':');
    if (*host == '[') {
        close = strchr(host, ']');
        if (!close)
            return "the IPv6 address has no closing ']' (write an IPv6 address in brackets, e.g. "
                   "tcp://[::1]:PORT)";
        if (close == host + 1)
            return "the brackets hold no address (write an IPv6 address in them, e.g. "
                   "tcp://[::1]:PORT)";
        if (!close[1])
            return "no ':PORT' after the IPv6 address (e.g. tcp://[::1]:PORT)";
        if (port != close + 1)
            return "the IPv6 address's ']' must stand directly before ':PORT' (e.g. "
                   "tcp://[::1]:PORT)";
        return NULL;
    }
    if (host == port || !*host)
        return "no host before ':PORT' (give an address or a host name, e.g. "
               "tcp://127.0.0.1:PORT, or an IPv6 address in brackets, tcp://[::1]:PORT)";
    if (strpbrk(host, "[]"))
        return "a '[' or ']' outside the brackets of an IPv6 address (write an IPv6 address in "
               "brackets, e.g. tcp://[::1]:PORT)";
    if (s_ipv6_bare(host, port ? (size_t)(port - host) : strlen(host)))
        return "an IPv6 address not in brackets (which ':' starts the port is a guess: write the "
               "address in brackets, e.g. tcp://[::1]:PORT)";
    return NULL;
}
