/* hostile_gen.h - the generator behind tests/tools/hostile: a small
 * deterministic random source, a growing buffer, protocol-level mutations
 * of a valid JSON frame and absurd variants of a valid study spec. */
#ifndef TS_HOSTILE_GEN_H
#define TS_HOSTILE_GEN_H

#include <cjson/cJSON.h>
#include <stddef.h>
#include <stdint.h>

/* xorshift64*; seed it by setting hg_rng. */
extern uint64_t hg_rng;
uint64_t hg_rand(void);
size_t hg_below(size_t n);     /* 0 .. n-1 (0 for n = 0) */

typedef struct {
    char *p;
    size_t len, cap;
} hg_buf;
void hg_put(hg_buf *b, const char *s, size_t n); /* exits when out of memory */
void hg_puts(hg_buf *b, const char *s);
/* A number of n digits (sometimes signed, sometimes with a fraction). */
void hg_digits(hg_buf *b, size_t n);

/* One protocol-level mutation of the valid frame t into out: truncated,
 * a byte inserted, a value of the wrong type, a field missing or extra,
 * NaN/Inf, 63+ digit numbers, deep nesting, another version, an unknown
 * type, trailing bytes, NUL or invalid UTF-8, not an object, random
 * bytes. */
void hg_mutate(const char *t, hg_buf *out);

/* A submit frame with an absurd variant of spec (10^12 rows, samples 0,
 * sigma < 0, an unknown factor, kind or model, more factors than columns,
 * an empty spec, factors not a list); returns the category. */
const char *hg_absurd(const cJSON *spec, hg_buf *out);

#endif
