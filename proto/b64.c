/* b64.c - see b64.h. */
#include "proto/b64.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static const char s_alpha[] =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/* 0..63 for an alphabet character, 64 for '=', 255 otherwise. */
static unsigned char s_rev[256];
static int s_rev_ready;

static void s_rev_init(void)
{
    if (s_rev_ready)
        return;
    memset(s_rev, 255, sizeof s_rev);
    for (int i = 0; i < 64; i++)
        s_rev[(unsigned char)s_alpha[i]] = (unsigned char)i;
    s_rev['='] = 64;
    s_rev_ready = 1;
}

size_t b64_encoded_len(size_t n)
{
    return (n + 2) / 3 * 4;
}

size_t b64_encode(const void *in, size_t n, char *out)
{
    const unsigned char *p = in;
    size_t o = 0, i = 0;
    for (; i + 3 <= n; i += 3) {
        uint32_t v = (uint32_t)p[i] << 16 | (uint32_t)p[i + 1] << 8 | p[i + 2];
        out[o++] = s_alpha[v >> 18];
        out[o++] = s_alpha[(v >> 12) & 63];
        out[o++] = s_alpha[(v >> 6) & 63];
        out[o++] = s_alpha[v & 63];
    }
    if (n - i == 1) {
        uint32_t v = (uint32_t)p[i] << 16;
        out[o++] = s_alpha[v >> 18];
        out[o++] = s_alpha[(v >> 12) & 63];
        out[o++] = '=';
        out[o++] = '=';
    } else if (n - i == 2) {
        uint32_t v = (uint32_t)p[i] << 16 | (uint32_t)p[i + 1] << 8;
        out[o++] = s_alpha[v >> 18];
        out[o++] = s_alpha[(v >> 12) & 63];
        out[o++] = s_alpha[(v >> 6) & 63];
        out[o++] = '=';
    }
    out[o] = '\0';
    return o;
}

long long b64_decode(const char *in, size_t len, void *out, size_t outcap)
{
    s_rev_init();
    if (len % 4 != 0)
        return -1;
    unsigned char *q = out;
    size_t o = 0;
    for (size_t i = 0; i < len; i += 4) {
        unsigned a = s_rev[(unsigned char)in[i]];
        unsigned b = s_rev[(unsigned char)in[i + 1]];
        unsigned c = s_rev[(unsigned char)in[i + 2]];
        unsigned d = s_rev[(unsigned char)in[i + 3]];
        int last = i + 4 == len;
        if (a > 63 || b > 63 || c == 255 || d == 255)
            return -1;
        if (c == 64 || d == 64) {
            if (!last)
                return -1;
            if (c == 64 && d != 64)
                return -1;
        }
        uint32_t v = a << 18 | b << 12 | (c & 63) << 6 | (d & 63);
        size_t k = c == 64 ? 1 : d == 64 ? 2 : 3;
        if (k == 1 && (b & 15))
            return -1; /* non-canonical: stray pad bits */
        if (k == 2 && (c & 3))
            return -1;
        if (o + k > outcap)
            return -1;
        q[o++] = (unsigned char)(v >> 16);
        if (k > 1)
            q[o++] = (unsigned char)(v >> 8);
        if (k > 2)
            q[o++] = (unsigned char)v;
    }
    return (long long)o;
}

/* Doubles travel little-endian; swap on a big-endian host. */
static void s_to_le(const double *x, unsigned char *b, size_t n)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    for (size_t i = 0; i < n; i++) {
        uint64_t u;
        memcpy(&u, &x[i], 8);
        for (int k = 0; k < 8; k++)
            b[i * 8 + k] = (unsigned char)(u >> (8 * k));
    }
#else
    memcpy(b, x, n * 8);
#endif
}

static void s_from_le(const unsigned char *b, double *x, size_t n)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    for (size_t i = 0; i < n; i++) {
        uint64_t u = 0;
        for (int k = 0; k < 8; k++)
            u |= (uint64_t)b[i * 8 + k] << (8 * k);
        memcpy(&x[i], &u, 8);
    }
#else
    memcpy(x, b, n * 8);
#endif
}

char *b64_encode_doubles(const double *x, size_t n)
{
    if (n > SIZE_MAX / 16)
        return NULL;
    char *s = malloc(b64_encoded_len(n * 8) + 1);
    if (!s)
        return NULL;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    unsigned char *b = malloc(n * 8 + 1);
    if (!b) {
        free(s);
        return NULL;
    }
    s_to_le(x, b, n);
    b64_encode(b, n * 8, s);
    free(b);
#else
    (void)s_to_le;
    b64_encode(x, n * 8, s);
#endif
    return s;
}

int b64_decode_doubles(const char *text, size_t len, double *x, size_t n)
{
    if (n > SIZE_MAX / 16 || len != b64_encoded_len(n * 8))
        return -1;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    unsigned char *b = malloc(n * 8 + 1);
    if (!b)
        return -1;
    long long got = b64_decode(text, len, b, n * 8);
    if (got == (long long)(n * 8))
        s_from_le(b, x, n);
    free(b);
    return got == (long long)(n * 8) ? 0 : -1;
#else
    (void)s_from_le;
    long long got = b64_decode(text, len, x, n * 8);
    return got == (long long)(n * 8) ? 0 : -1;
#endif
}
