/* test_bstatus.c - the broker's reused status replies (server/bstatus.h):
 * the bytes sent equal proto_encode's for the same reply, whatever the
 * request tag (plain tags spliced in, others encoded in full); a reply is
 * rendered again as soon as the study's state, counts or message change,
 * and once it is older than BSTATUS_MAX_AGE; reused otherwise. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/err.h"
#include "proto/proto.h"
#include "server/broker_int.h"
#include "server/bstatus.h"

static bstudy *s_study(broker_t *b)
{
    bstudy *s = calloc(1, sizeof *s);
    assert_non_null(s);
    s->rec.id = 7;
    snprintf(s->rec.name, sizeof s->rec.name, "load");
    snprintf(s->rec.kind, sizeof s->rec.kind, "mc");
    snprintf(s->rec.model, sizeof s->rec.model, "lifesat");
    s->rec.state = PROTO_DONE;
    s->rec.rows_total = 1000;
    s->rec.rows_done = 1000;
    s->rec.rows_failed = 3;
    s->rec.started = 1.7e9;
    s->rec.finished = 1.7e9 + 2.5;
    b->studies = b->studies_tail = s;
    return s;
}

/* what bclient.c sent before the cache: the reply encoded in full */
static char *s_full(broker_t *b, const bstudy *s, const char *req, size_t *len)
{
    proto_msg r;
    char err[TS_ERRLEN], *out = NULL;
    proto_msg_init(&r, PROTO_STATE);
    snprintf(r.req, sizeof r.req, "%s", req);
    bstudy_info(b, s, &r.info);
    assert_int_equal(proto_encode(&r, &out, len, err, sizeof err), TS_OK);
    proto_msg_clear(&r);
    return out;
}

static void s_expect(bstatus_t *c, broker_t *b, const bstudy *s, const char *req)
{
    char *got, err[TS_ERRLEN];
    size_t gl, wl;
    assert_int_equal(bstatus_reply(c, b, s, req, &got, &gl, err, sizeof err), TS_OK);
    char *want = s_full(b, s, req, &wl);
    assert_int_equal(gl, wl);
    assert_memory_equal(got, want, wl);
    /* and a client reads it back */
    proto_msg m;
    assert_int_equal(proto_decode(got, gl, PROTO_FROM_BROKER, NULL, &m, err, sizeof err), TS_OK);
    assert_int_equal(m.type, PROTO_STATE);
    assert_string_equal(m.req, req);
    assert_int_equal(m.info.id, s->rec.id);
    assert_int_equal(m.info.rows_done, s->rec.rows_done);
    assert_string_equal(m.info.message, s->rec.message);
    proto_msg_clear(&m);
    free(got);
    free(want);
}

static void same_bytes_as_a_full_encoding(void **state)
{
    (void)state;
    broker_t b;
    memset(&b, 0, sizeof b);
    bstudy *s = s_study(&b);
    bstatus_t *c = bstatus_new();
    assert_non_null(c);
    static const char *const reqs[] = {
        "", "1", "r-42", "a b:c/{}[],'", "0123456789012345678901234567890123456789012345678901234567890123",
        "quote\"d", "back\\slash", "tab\there", "caf\xc3\xa9"};
    for (size_t i = 0; i < sizeof reqs / sizeof *reqs; i++)
        s_expect(c, &b, s, reqs[i]);
    /* a parent, a message */
    s->rec.parent = 3;
    snprintf(s->rec.message, sizeof s->rec.message, "failed: \"x\" \\ \n");
    s_expect(c, &b, s, "r-1");
    bstatus_destroy(&c);
    assert_null(c);
    free(s);
}

static void splice_refuses_tags_that_need_escapes(void **state)
{
    (void)state;
    static const char t[] = "{\"v\":3,\"type\":\"state\",\"info\":{\"study\":\"1\"}}";
    size_t n;
    char *o = bstatus_splice_req(t, sizeof t - 1, "x", &n);
    assert_non_null(o);
    assert_string_equal(o, "{\"v\":3,\"type\":\"state\",\"req\":\"x\",\"info\":{\"study\":\"1\"}}");
    assert_int_equal(n, strlen(o));
    free(o);
    assert_null(bstatus_splice_req(t, sizeof t - 1, "a\"b", &n));
    assert_null(bstatus_splice_req(t, sizeof t - 1, "a\x01", &n));
    assert_null(bstatus_splice_req(t, sizeof t - 1, "\x7f", &n));
}

static void rendered_again_on_every_change(void **state)
{
    (void)state;
    broker_t b;
    memset(&b, 0, sizeof b);
    bstudy *s = s_study(&b);
    s->rec.state = PROTO_RUNNING;
    s->rec.finished = 0;
    s->rec.rows_done = 10;
    bstatus_t *c = bstatus_new();
    unsigned long long ren, reu;
    char *o, err[TS_ERRLEN];
    size_t n;
#define ASK()                                                                             \
    do {                                                                                  \
        assert_int_equal(bstatus_reply(c, &b, s, "q", &o, &n, err, sizeof err), TS_OK);  \
        free(o);                                                                          \
    } while (0)
    /* the same state twice in a row: once rendered, once reused (a test
     * process paused past BSTATUS_MAX_AGE between the two renders twice,
     * which is as correct, so only the total is pinned there) */
    ASK();
    ASK();
    bstatus_counts(c, &ren, &reu);
    assert_int_equal(ren + reu, 2);
    assert_true(ren >= 1);
    /* each change is seen by the next request, however soon */
    unsigned long long before = ren;
    s->rec.rows_done++;
    ASK();
    s->rec.rows_failed++;
    ASK();
    s->analysing = 1;
    ASK();
    snprintf(s->rec.message, sizeof s->rec.message, "m");
    ASK();
    s->rec.state = PROTO_DONE;
    ASK();
    s->rec.finished = 1.7e9 + 9;
    ASK();
    bstatus_counts(c, &ren, &reu);
    assert_int_equal(ren - before, 6);
    /* older than BSTATUS_MAX_AGE: rendered again */
    struct timespec ts = {0, (long)(BSTATUS_MAX_AGE * 1e9) + 1000000L};
    nanosleep(&ts, NULL);
    before = ren;
    ASK();
    bstatus_counts(c, &ren, &reu);
    assert_int_equal(ren - before, 1);
    /* another study in the same slot is never served this one's text */
    bstudy *t = calloc(1, sizeof *t);
    *t = *s;
    t->rec.id = s->rec.id + 64;
    snprintf(t->rec.name, sizeof t->rec.name, "other");
    s->next = t;
    b.studies_tail = t;
    s_expect(c, &b, t, "q");
    s_expect(c, &b, s, "q");
#undef ASK
    bstatus_destroy(&c);
    free(t);
    free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(same_bytes_as_a_full_encoding),
        cmocka_unit_test(splice_refuses_tags_that_need_escapes),
        cmocka_unit_test(rendered_again_on_every_change),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
