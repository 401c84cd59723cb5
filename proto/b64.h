/* b64.h - base64 (RFC 4648, standard alphabet, '=' padding) of byte
 * buffers and of little-endian IEEE-754 double arrays, for the wire
 * format's compact row data. Pure; no allocation except where stated. */
#ifndef TS_B64_H
#define TS_B64_H

#include <stddef.h>

/* Encoded length of n bytes (without the NUL). */
size_t b64_encoded_len(size_t n);

/* Encode n bytes into out (b64_encoded_len(n) + 1 bytes, NUL-terminated).
 * Returns the length written. This function can't fail. */
size_t b64_encode(const void *in, size_t n, char *out);

/* Decode len characters into out (room for outcap bytes). Returns the
 * number of bytes, or -1 if the text is not canonical base64 (bad
 * character, bad length, bad padding, non-zero pad bits) or would not fit. */
long long b64_decode(const char *in, size_t len, void *out, size_t outcap);

/* n doubles as little-endian IEEE-754 bytes, base64-encoded into a new
 * malloc'd NUL-terminated string (NULL if out of memory). */
char *b64_encode_doubles(const double *x, size_t n);

/* Decode exactly n doubles from text of len characters into x. Returns 0,
 * or -1 if the text is malformed or holds a different number of doubles. */
int b64_decode_doubles(const char *text, size_t len, double *x, size_t n);

#endif
