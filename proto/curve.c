/* curve.c - CurveZMQ socket options (see curve.h). */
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
