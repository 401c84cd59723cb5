/* fuzz_proto.c - libFuzzer harness for the protocol decoder (proto/proto.h).
 *
 * The first byte picks the expected sender (byte % 3: client, broker or
 * worker) and whether a data frame follows the header ((byte / 3) % 2:
 * then the next two bytes are the header's length, little-endian, and the
 * bytes after the header are the data frame); the rest is the header.
 * Properties checked beyond "no crash, no leak, no UB": a message the
 * decoder accepts must encode (the encoder validates like the decoder),
 * the encoding - header and data frame - must decode again, and
 * re-encoding that gives the same bytes (one canonical form). Any
 * violation aborts. */
#include "proto/proto.h"

#include "base/err.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const int from[3] = { PROTO_FROM_CLIENT, PROTO_FROM_BROKER, PROTO_FROM_WORKER };
    char err[TS_ERRLEN], *enc = NULL, *enc2 = NULL;
    void *d1 = NULL, *d2 = NULL;
    size_t enclen = 0, enc2len = 0, d1len = 0, d2len = 0;
    const uint8_t *hdr, *frame = NULL;
    size_t hlen, flen = 0;
    proto_limits lim;
    proto_msg m, m2;
    int who, nd;

    if (size < 1)
        return 0;
    who = from[data[0] % 3];
    nd = (data[0] / 3) % 2;
    hdr = data + 1;
    hlen = size - 1;
    if (nd) {
        if (size < 3)
            return 0;
        hlen = (size_t)data[1] | (size_t)data[2] << 8;
        if (hlen > size - 3)
            hlen = size - 3;
        hdr = data + 3;
        frame = hdr + hlen;
        flen = size - 3 - hlen;
    }
    proto_limits_default(&lim);
    if (proto_decode_msg(hdr, hlen, frame, flen, nd, who, &lim, &m, err, sizeof err) != 0) {
        if (!err[0])
            abort(); /* every refusal says why */
        proto_msg_clear(&m);
        return 0;
    }
    if (proto_encode_msg(&m, &enc, &enclen, &d1, &d1len, err, sizeof err) != 0)
        abort(); /* accepted but cannot be sent back */
    if (proto_decode_msg(enc, enclen, d1, d1len, d1 != NULL, who, &lim, &m2, err, sizeof err) != 0)
        abort(); /* our own encoding refused */
    if (m2.type != m.type)
        abort();
    if (proto_encode_msg(&m2, &enc2, &enc2len, &d2, &d2len, err, sizeof err) != 0)
        abort();
    if (enc2len != enclen || memcmp(enc, enc2, enclen) != 0)
        abort(); /* encoding is not canonical */
    if (d1len != d2len || (d1len && memcmp(d1, d2, d1len) != 0))
        abort(); /* the data frame neither */
    free(enc);
    free(enc2);
    free(d1);
    free(d2);
    proto_msg_clear(&m);
    proto_msg_clear(&m2);
    return 0;
}
