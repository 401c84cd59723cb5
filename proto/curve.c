/* curve.c - CurveZMQ socket options and loopback endpoints (see curve.h). */
#include "proto/curve.h"

#include "base/err.h"

#include <errno.h>
#include <string.h>
#include <zmq.h>

static int s_opt(void *sock, int opt, const void *val, size_t len, const char *what, char *err,
                 size_t errlen)
{
    if (zmq_setsockopt(sock, opt, val, len) != 0)
        return ts_err(err, errlen, TS_EIO, "cannot set %s: %s", what, zmq_strerror(errno));
    return TS_OK;
}

int curve_setup_server(void *sock, const keys_pair *own, const char *domain, char *err,
                       size_t errlen)
{
    int one = 1, rc;

    if (!zmq_has("curve"))
        return ts_err(err, errlen, TS_EIO, "this libzmq was built without CURVE security");
    if (!own || !keys_z85_valid(own->secret_key, strlen(own->secret_key)))
        return ts_err(err, errlen, TS_EINVAL,
                      "the broker needs its secret key for CURVE (curve_secret_key = FILE.key)");
    if (!domain || !*domain)
        return ts_err(err, errlen, TS_EINVAL, "a CURVE server needs a ZAP domain");
    if ((rc = s_opt(sock, ZMQ_ZAP_DOMAIN, domain, strlen(domain), "ZMQ_ZAP_DOMAIN", err, errlen)) ||
        (rc = s_opt(sock, ZMQ_CURVE_SERVER, &one, sizeof one, "ZMQ_CURVE_SERVER", err, errlen)) ||
        (rc = s_opt(sock, ZMQ_CURVE_SECRETKEY, own->secret_key, KEYS_Z85_LEN,
                    "ZMQ_CURVE_SECRETKEY", err, errlen)))
        return rc;
    return TS_OK;
}

int curve_setup_client(void *sock, const keys_pair *own, const char *server_public, char *err,
                       size_t errlen)
{
    int rc;

    if (!zmq_has("curve"))
        return ts_err(err, errlen, TS_EIO, "this libzmq was built without CURVE security");
    if (!own || !keys_z85_valid(own->secret_key, strlen(own->secret_key)) ||
        !keys_z85_valid(own->public_key, strlen(own->public_key)))
        return ts_err(err, errlen, TS_EINVAL, "a CURVE client needs its own key pair");
    if (!server_public || !keys_z85_valid(server_public, strlen(server_public)))
        return ts_err(err, errlen, TS_EINVAL, "a CURVE client needs the broker's public key");
    if ((rc = s_opt(sock, ZMQ_CURVE_SERVERKEY, server_public, KEYS_Z85_LEN, "ZMQ_CURVE_SERVERKEY",
                    err, errlen)) ||
        (rc = s_opt(sock, ZMQ_CURVE_PUBLICKEY, own->public_key, KEYS_Z85_LEN,
                    "ZMQ_CURVE_PUBLICKEY", err, errlen)) ||
        (rc = s_opt(sock, ZMQ_CURVE_SECRETKEY, own->secret_key, KEYS_Z85_LEN,
                    "ZMQ_CURVE_SECRETKEY", err, errlen)))
        return rc;
    return TS_OK;
}

int curve_setup_client_files(void *sock, const char *secret_path, const char *broker_pub_path,
                             char *err, size_t errlen)
{
    int have_s = secret_path && *secret_path, have_p = broker_pub_path && *broker_pub_path;
    char server_pub[KEYS_Z85_SIZE];
    keys_pair own;
    int rc;

    if (!have_s && !have_p)
        return TS_OK;
    if (!have_s)
        return ts_err(err, errlen, TS_EINVAL,
                      "the broker's public key is set but not this peer's own secret key file "
                      "(make one with 'tsimoa keygen NAME')");
    if (!have_p)
        return ts_err(err, errlen, TS_EINVAL,
                      "a secret key file is set but not the broker's public key file "
                      "(the broker's .pub from 'tsimoa keygen')");
    if ((rc = keys_load_secret(secret_path, &own, err, errlen)))
        return rc;
    if ((rc = keys_load_public(broker_pub_path, server_pub, err, errlen)) == 0 && sock)
        rc = curve_setup_client(sock, &own, server_pub, err, errlen);
    else if (rc == 0 && !zmq_has("curve"))
        rc = ts_err(err, errlen, TS_EIO, "this libzmq was built without CURVE security");
    memset(&own, 0, sizeof own);
    return rc;
}

int curve_endpoint_is_loopback(const char *ep)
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
    if (n == 9 && memcmp(host, "localhost", 9) == 0)
        return 1;
    if (n >= 4 && memcmp(host, "127.", 4) == 0) {
        for (size_t i = 4; i < n; i++)
            if (!((host[i] >= '0' && host[i] <= '9') || host[i] == '.'))
                return 0;
        return 1;
    }
    return 0;
}

int curve_endpoint_port_ok(const char *ep)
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

const char *curve_endpoint_host_problem(const char *ep)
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
                   "tcp://[::1]:5556)";
        if (close == host + 1)
            return "the brackets hold no address (write an IPv6 address in them, e.g. "
                   "tcp://[::1]:5556)";
        if (!close[1])
            return "no ':PORT' after the IPv6 address (e.g. tcp://[::1]:5556)";
        if (port != close + 1)
            return "the IPv6 address's ']' must stand directly before ':PORT' (e.g. "
                   "tcp://[::1]:5556)";
        return NULL;
    }
    if (host == port || !*host)
        return "no host before ':PORT' (give an address or a host name, e.g. "
               "tcp://127.0.0.1:5556, or an IPv6 address in brackets, tcp://[::1]:5556)";
    if (strpbrk(host, "[]"))
        return "a '[' or ']' outside the brackets of an IPv6 address (write an IPv6 address in "
               "brackets, e.g. tcp://[::1]:5556)";
    return NULL;
}
