/* bstatus.h - the broker's `status` replies rendered once and reused.
 *
 * A status reply is the same text for every client that asks within a few
 * milliseconds: it is encoded (proto_encode, cJSON) once, kept per study,
 * and sent again, with the asking client's request tag spliced in, until
 * the study's state, counts or message change or the text is older than
 * BSTATUS_MAX_AGE (the elapsed time, rate and ETA it carries are then at
 * most that old). The bytes sent are those proto_encode gives for the
 * same reply. Internal to server/. */
#ifndef TS_BSTATUS_H
#define TS_BSTATUS_H

#include <stddef.h>

/* seconds a rendered reply is reused while its study does not change */
#define BSTATUS_MAX_AGE 0.002

typedef struct bstatus bstatus_t;
struct broker;
struct bstudy;

bstatus_t *bstatus_new(void);
void bstatus_destroy(bstatus_t **c);

/* The state reply for study s with request tag req ("" for none) in *out
 * (malloc'd, *len bytes, no terminating NUL counted): the cached text
 * when still valid, else rendered anew. TS_OK, or an error with err. */
int bstatus_reply(bstatus_t *c, struct broker *b, const struct bstudy *s, const char *req,
                  char **out, size_t *len, char *err, size_t errlen);

/* Replies rendered and replies served from the cache, since the start. */
void bstatus_counts(const bstatus_t *c, unsigned long long *rendered,
                    unsigned long long *reused);

/* Splice ,"req":"REQ" into text (a reply proto_encode made without a
 * tag) where proto_encode would have put it: right after the type.
 * Returns a malloc'd copy (*outlen bytes), or NULL when req needs JSON
 * escaping (the caller encodes the reply in full then) or memory is
 * short. Exposed for tests. */
char *bstatus_splice_req(const char *text, size_t len, const char *req, size_t *outlen);

#endif
