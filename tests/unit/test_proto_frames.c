/* test_proto_frames.c - the frames of protocol version 3: a job names its
 * spec by digest and its rows by ranges (the spec text, when it rides
 * along, must match the digest); a result is a JSON header plus one data
 * frame of exactly n x nout little-endian doubles and, when the header
 * announces statuses, n status bytes; a reject names a code. Every size
 * is checked against the header (short, long, missing and extra frames),
 * infinities are refused and NaN kept, and version-2 peers are told why
 * they are refused. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/err.h"
#include "proto/proto.h"
#include "proto/proto_int.h"

static const char *s_spec = "{\"name\":\"t\",\"kind\":\"mc\",\"model\":\"sumsq6\"}";

/* Decode hdr (+ data, ndata frames) from a worker or the broker. */
static int s_dec(const char *hdr, const void *data, size_t dlen, int ndata, int from, proto_msg *m,
                 char *err)
{
    return proto_decode_msg(hdr, strlen(hdr), data, dlen, ndata, from, NULL, m, err, TS_ERRLEN);
}

static void s_refused(const char *hdr, const void *data, size_t dlen, int ndata, int from,
                      const char *want)
{
    proto_msg m;
    char err[TS_ERRLEN] = "";
    int rc = s_dec(hdr, data, dlen, ndata, from, &m, err);
    if (rc == 0 || !strstr(err, want))
        fprintf(stderr, "header %s (+%d frames of %zu bytes): rc %d \"%s\", wanted \"%s\"\n",
                hdr, ndata, dlen, rc, err, want);
    assert_true(rc < 0);
    assert_non_null(strstr(err, want));
    assert_int_equal(m.type, PROTO_NONE);
    proto_msg_clear(&m);
}

static void a_job_should_carry_ranges_and_its_spec_by_digest(void **state)
{
    (void)state;
    char hdr[1024], d[PROTO_DIGEST_HEX + 1], err[TS_ERRLEN];
    proto_msg m;
    proto_spec_digest(s_spec, strlen(s_spec), d);
    /* SHA-256 of "abc" (FIPS 180-2 B.1) */
    char abc[PROTO_DIGEST_HEX + 1];
    proto_spec_digest("abc", 3, abc);
    assert_string_equal(abc, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");

    snprintf(hdr, sizeof hdr,
             "{\"v\":4,\"type\":\"job\",\"job\":\"2\",\"study\":\"9\",\"digest\":\"%s\","
             "\"rows\":{\"n\":4,\"ranges\":[[0,2],[10,2]]}}", d);
    assert_int_equal(s_dec(hdr, NULL, 0, 0, PROTO_FROM_BROKER, &m, err), 0);
    assert_null(m.spec_text);
    assert_int_equal(m.rows.n, 4);
    assert_true(m.rows.row[2] == 10 && m.rows.row[3] == 11);
    proto_msg_clear(&m);

    /* the spec as a JSON string: escaped on the wire, the bytes restored */
    cJSON *t = cJSON_CreateString(s_spec);
    char *q = cJSON_PrintUnformatted(t);
    snprintf(hdr, sizeof hdr,
             "{\"v\":4,\"type\":\"job\",\"job\":\"2\",\"study\":\"9\",\"digest\":\"%s\","
             "\"spec\":%s,\"rows\":{\"n\":1,\"ranges\":[[3,1]]}}", d, q);
    assert_int_equal(s_dec(hdr, NULL, 0, 0, PROTO_FROM_BROKER, &m, err), 0);
    assert_string_equal(m.spec_text, s_spec);
    proto_msg_clear(&m);
    /* a spec that is not the one its digest names */
    d[0] = d[0] == 'a' ? 'b' : 'a';
    snprintf(hdr, sizeof hdr,
             "{\"v\":4,\"type\":\"job\",\"job\":\"2\",\"study\":\"9\",\"digest\":\"%s\","
             "\"spec\":%s,\"rows\":{\"n\":1,\"ranges\":[[3,1]]}}", d, q);
    s_refused(hdr, NULL, 0, 0, PROTO_FROM_BROKER, "does not match field \"digest\"");
    cJSON_free(q);
    cJSON_Delete(t);

    s_refused("{\"v\":4,\"type\":\"job\",\"job\":\"2\",\"study\":\"9\",\"digest\":\"ABC\","
              "\"rows\":{\"n\":1,\"ranges\":[[3,1]]}}", NULL, 0, 0, PROTO_FROM_BROKER,
              "\"digest\" must be 64 lower-case hex digits");
    s_refused("{\"v\":4,\"type\":\"job\",\"job\":\"2\",\"study\":\"9\",\"rows\":{\"n\":1,"
              "\"ranges\":[[3,1]]}}", NULL, 0, 0, PROTO_FROM_BROKER, "missing field \"digest\"");
    snprintf(hdr, sizeof hdr,
             "{\"v\":4,\"type\":\"job\",\"job\":\"2\",\"study\":\"9\",\"digest\":\"%s\","
             "\"spec\":{\"name\":\"x\"},\"rows\":{\"n\":1,\"ranges\":[[3,1]]}}", abc);
    s_refused(hdr, NULL, 0, 0, PROTO_FROM_BROKER, "spec text as a string");
    /* inputs are no longer a job's: a version-2 row block is refused */
    snprintf(hdr, sizeof hdr,
             "{\"v\":4,\"type\":\"job\",\"job\":\"2\",\"study\":\"9\",\"digest\":\"%s\","
             "\"rows\":{\"n\":1,\"ranges\":[[3,1]],\"in\":{}}}", abc);
    s_refused(hdr, NULL, 0, 0, PROTO_FROM_BROKER, "unknown field \"in\"");
    snprintf(hdr, sizeof hdr,
             "{\"v\":4,\"type\":\"job\",\"job\":\"2\",\"study\":\"9\",\"digest\":\"%s\","
             "\"model\":\"sumsq6\",\"rows\":{\"n\":1,\"ranges\":[[3,1]]}}", abc);
    s_refused(hdr, NULL, 0, 0, PROTO_FROM_BROKER, "unknown field \"model\"");
    snprintf(hdr, sizeof hdr,
             "{\"v\":4,\"type\":\"job\",\"job\":\"2\",\"study\":\"9\",\"digest\":\"%s\","
             "\"rows\":{\"n\":0,\"ranges\":[]}}", abc);
    s_refused(hdr, NULL, 0, 0, PROTO_FROM_BROKER, "rows.n must be >= 1");
    /* a job has no data frame */
    snprintf(hdr, sizeof hdr,
             "{\"v\":4,\"type\":\"job\",\"job\":\"2\",\"study\":\"9\",\"digest\":\"%s\","
             "\"rows\":{\"n\":1,\"ranges\":[[3,1]]}}", abc);
    s_refused(hdr, "x", 1, 1, PROTO_FROM_BROKER, "has no data frame");
}

/* the result header of the tests: 3 rows, 2 outputs */
#define RES "{\"v\":4,\"type\":\"result\",\"job\":\"3\",\"study\":\"1\",\"rows\":{\"n\":3," \
            "\"ranges\":[[5,2],[9,1]]},\"out\":[\"y\",\"z\"]"

static void a_result_should_match_its_data_frame_exactly(void **state)
{
    (void)state;
    double out[6] = { 0.1, -0.0, 5e-324, NAN, 1.7976931348623157e308, -106.65 };
    unsigned char d[64];
    char err[TS_ERRLEN];
    proto_msg m;
    memcpy(d, out, sizeof out);
    assert_int_equal(s_dec(RES "}", d, 48, 1, PROTO_FROM_WORKER, &m, err), 0);
    assert_int_equal(m.rows.n, 3);
    assert_int_equal(m.rows.nout, 2);
    assert_memory_equal(m.rows.out, out, sizeof out); /* NaN, -0 and subnormals intact */
    assert_null(m.rows.status);
    proto_msg_clear(&m);

    s_refused(RES "}", NULL, 0, 0, PROTO_FROM_WORKER, "the data frame has 0 bytes");
    s_refused(RES "}", d, 40, 1, PROTO_FROM_WORKER, "the data frame has 40 bytes");
    s_refused(RES "}", d, 56, 1, PROTO_FROM_WORKER, "need 48");
    s_refused(RES "}", d, 48, 2, PROTO_FROM_WORKER, "2 frames after the header");
    double inf = -INFINITY;
    memcpy(d + 16, &inf, 8);
    s_refused(RES "}", d, 48, 1, PROTO_FROM_WORKER, "infinite output");
    memcpy(d, out, sizeof out);
    s_refused("{\"v\":4,\"type\":\"result\",\"job\":\"3\",\"study\":\"1\",\"rows\":{\"n\":3,"
              "\"ranges\":[[5,2],[9,1]]}}", d, 48, 1, PROTO_FROM_WORKER, "missing field \"out\"");
    s_refused(RES ",\"x\":1}", d, 48, 1, PROTO_FROM_WORKER, "unknown field \"x\"");
    s_refused("{\"v\":4,\"type\":\"result\",\"job\":\"3\",\"study\":\"1\",\"rows\":{\"n\":3,"
              "\"ranges\":[[5,2],[9,1]],\"out\":{}},\"out\":[\"y\",\"z\"]}", d, 48, 1,
              PROTO_FROM_WORKER, "unknown field \"out\" in a result's rows");

    /* statuses: one byte per row after the doubles, k = statuses[k - 1] */
    d[48] = 0, d[49] = 2, d[50] = 1;
    assert_int_equal(s_dec(RES ",\"statuses\":[\"skipped_out\",\"timeout\"],\"reasons\":[[1,"
                           "\"took too long\"]]}", d, 51, 1, PROTO_FROM_WORKER, &m, err), 0);
    assert_null(m.rows.status[0]);
    assert_string_equal(m.rows.status[1], "timeout");
    assert_string_equal(m.rows.reason[1], "took too long");
    assert_string_equal(m.rows.status[2], "skipped_out");
    assert_string_equal(m.rows.reason[2], "");
    proto_msg_clear(&m);
    s_refused(RES ",\"statuses\":[\"timeout\"]}", d, 48, 1, PROTO_FROM_WORKER,
              "one status byte per row");
    s_refused(RES ",\"statuses\":[\"timeout\"]}", d, 51, 1, PROTO_FROM_WORKER,
              "status byte 2 of row position 1 names no entry");
    d[49] = 1, d[50] = 0;
    s_refused(RES ",\"statuses\":[\"timeout\"],\"reasons\":[[0,\"x\"]]}", d, 51, 1,
              PROTO_FROM_WORKER, "flew normally");
    s_refused(RES ",\"statuses\":[\"timeout\"],\"reasons\":[[1,\"x\"],[1,\"y\"]]}", d, 51, 1,
              PROTO_FROM_WORKER, "increasing row positions");
    s_refused(RES ",\"statuses\":[\"timeout\"],\"reasons\":[[3,\"x\"]]}", d, 51, 1,
              PROTO_FROM_WORKER, "below rows.n = 3");
    s_refused(RES ",\"reasons\":[[1,\"x\"]]}", d, 48, 1, PROTO_FROM_WORKER,
              "without \"statuses\"");
    s_refused(RES ",\"statuses\":[]}", d, 48, 1, PROTO_FROM_WORKER, "is empty");
    d[49] = 0;
    s_refused(RES ",\"statuses\":[\"timeout\"]}", d, 51, 1, PROTO_FROM_WORKER,
              "no status byte names a failure");
    s_refused(RES ",\"statuses\":[\"a b\"]}", d, 51, 1, PROTO_FROM_WORKER, "statuses[0]");
}

/* With borrow_data a result's outputs are read where they lie in an
 * aligned data frame (not copied, not freed by proto_msg_clear: ASan
 * would catch a free of the frame); an unaligned frame, or borrow_data
 * off, gives a copy. The byte-by-byte path (a big-endian host's) gives
 * the same bits as the host's doubles for little-endian bytes. */
static void a_result_may_be_read_in_place_from_its_frame(void **state)
{
    (void)state;
    double out[6] = { 0.1, -0.0, 5e-324, NAN, 1.7976931348623157e308, -106.65 };
    double *al = malloc(7 * sizeof *al);
    unsigned char *un = (unsigned char *)al + 1;
    char err[TS_ERRLEN];
    proto_msg m;
    proto_limits l;
    assert_non_null(al);
    proto_limits_default(&l);
    assert_int_equal(l.borrow_data, 0);
    l.borrow_data = 1;
    memcpy(al, out, sizeof out);
    assert_int_equal(proto_decode_msg(RES "}", strlen(RES "}"), al, 48, 1, PROTO_FROM_WORKER, &l,
                                      &m, err, sizeof err), 0);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    assert_ptr_equal(m.rows.out, al);
    assert_int_equal(m.rows.out_borrowed, 1);
#endif
    assert_memory_equal(m.rows.out, out, sizeof out);
    proto_msg_clear(&m);
    assert_memory_equal(al, out, sizeof out); /* the frame is intact after the clear */
    memmove(un, al, sizeof out);              /* one byte off: copied */
    assert_int_equal(proto_decode_msg(RES "}", strlen(RES "}"), un, 48, 1, PROTO_FROM_WORKER, &l,
                                      &m, err, sizeof err), 0);
    assert_true((void *)m.rows.out != (void *)un);
    assert_int_equal(m.rows.out_borrowed, 0);
    assert_memory_equal(m.rows.out, out, sizeof out);
    proto_msg_clear(&m);
    memcpy(al, out, sizeof out);
    l.borrow_data = 0; /* off: copied */
    assert_int_equal(proto_decode_msg(RES "}", strlen(RES "}"), al, 48, 1, PROTO_FROM_WORKER, &l,
                                      &m, err, sizeof err), 0);
    assert_true(m.rows.out != al);
    assert_memory_equal(m.rows.out, out, sizeof out);
    proto_msg_clear(&m);
    /* little-endian bytes written out by hand, decoded byte by byte */
    unsigned char le[6 * 8 + 1];
    for (size_t i = 0; i < 6; i++) {
        uint64_t u;
        memcpy(&u, &out[i], 8);
        for (int k = 0; k < 8; k++)
            le[1 + 8 * i + k] = (unsigned char)(u >> (8 * k));
    }
    double got[6];
    proto_int_get_le_bytes(le + 1, got, 6);
    assert_memory_equal(got, out, sizeof out);
    free(al);
}

static void a_result_should_round_trip_with_statuses(void **state)
{
    (void)state;
    proto_msg m, b;
    char *hdr, err[TS_ERRLEN];
    void *data;
    size_t hl, dl;
    proto_msg_init(&m, PROTO_RESULT);
    m.job = 4;
    m.study = 2;
    assert_int_equal(proto_rows_alloc(&m.rows, 300, 0, 1, 0), 0);
    proto_rows_set_out_name(&m.rows, 0, "y");
    for (size_t i = 0; i < 300; i++) {
        m.rows.row[i] = 1000 + 3 * i;
        m.rows.out[i] = i % 7 ? 1.0 / (double)(i + 1) : NAN;
        if (i % 7 == 0)
            proto_rows_set_failure(&m.rows, i, i % 2 ? "timeout" : "skipped_out",
                                   i % 3 ? "why" : "");
    }
    assert_int_equal(proto_encode_msg(&m, &hdr, &hl, &data, &dl, err, sizeof err), 0);
    assert_int_equal(dl, 300 * 8 + 300);
    assert_non_null(strstr(hdr, "\"statuses\":[\"skipped_out\",\"timeout\"]"));
    assert_int_equal(proto_decode_msg(hdr, hl, data, dl, 1, PROTO_FROM_WORKER, NULL, &b, err,
                                      sizeof err), 0);
    assert_memory_equal(b.rows.out, m.rows.out, 300 * sizeof(double));
    assert_memory_equal(b.rows.row, m.rows.row, 300 * sizeof(uint64_t));
    for (size_t i = 0; i < 300; i++) {
        if (i % 7) {
            assert_null(b.rows.status[i]);
            continue;
        }
        assert_string_equal(b.rows.status[i], m.rows.status[i]);
        assert_string_equal(b.rows.reason[i], m.rows.reason[i]);
    }
    free(hdr);
    free(data);
    proto_msg_clear(&b);
    /* all rows normal: no statuses, the frame is the doubles alone */
    for (size_t i = 0; i < 300; i++) {
        free(m.rows.status[i]);
        m.rows.status[i] = NULL;
    }
    assert_int_equal(proto_encode_msg(&m, &hdr, &hl, &data, &dl, err, sizeof err), 0);
    assert_int_equal(dl, 300 * 8);
    assert_null(strstr(hdr, "statuses"));
    free(hdr);
    free(data);
    proto_msg_clear(&m);
}

/* proto_encode_result_inplace gives the same header and frame bytes as
 * proto_encode_msg, the frame being the outputs block itself */
static void a_result_encoded_in_place_should_equal_the_copied_one(void **state)
{
    (void)state;
    proto_msg m;
    char *hdr, *hdr2, err[TS_ERRLEN];
    void *data;
    size_t hl, dl, hl2, dl2;
    for (int failures = 0; failures < 2; failures++) {
        proto_msg_init(&m, PROTO_RESULT);
        m.job = 5;
        m.study = 3;
        assert_int_equal(proto_rows_alloc(&m.rows, 200, 0, 0, 0), 0);
        m.rows.nout = 2;
        m.rows.out_names = calloc(2, sizeof *m.rows.out_names);
        m.rows.out = proto_result_out_alloc(200, 2);
        assert_non_null(m.rows.out);
        proto_rows_set_out_name(&m.rows, 0, "y");
        proto_rows_set_out_name(&m.rows, 1, "z");
        for (size_t i = 0; i < 200; i++) {
            m.rows.row[i] = 7 + i;
            m.rows.out[2 * i] = 1.0 / (double)(i + 3);
            m.rows.out[2 * i + 1] = failures && i % 5 == 0 ? NAN : -(double)i;
            if (failures && i % 5 == 0)
                proto_rows_set_failure(&m.rows, i, "timeout", "slow");
        }
        assert_int_equal(proto_encode_msg(&m, &hdr, &hl, &data, &dl, err, sizeof err), 0);
        assert_int_equal(proto_encode_result_inplace(&m, &hdr2, &hl2, &dl2, err, sizeof err), 0);
        assert_int_equal(hl2, hl);
        assert_memory_equal(hdr2, hdr, hl);
        assert_int_equal(dl2, dl);
        assert_int_equal(dl, 200 * 16 + (failures ? 200 : 0));
        assert_memory_equal(m.rows.out, data, dl);
        free(hdr);
        free(hdr2);
        free(data);
        proto_msg_clear(&m);
    }
    /* not a result: refused */
    proto_msg_init(&m, PROTO_HEARTBEAT);
    assert_int_not_equal(proto_encode_result_inplace(&m, &hdr, &hl, &dl, err, sizeof err), 0);
    proto_msg_clear(&m);
}

static void a_reject_and_ready_should_round_trip(void **state)
{
    (void)state;
    proto_msg m, b;
    char *hdr, err[TS_ERRLEN];
    size_t hl;
    proto_msg_init(&m, PROTO_REJECT);
    m.job = 8;
    m.study = 3;
    strcpy(m.code, "bad_spec");
    strcpy(m.message, "the spec of study 3 does not parse on this worker: ...");
    assert_int_equal(proto_encode(&m, &hdr, &hl, err, sizeof err), 0);
    assert_int_equal(proto_decode(hdr, hl, PROTO_FROM_WORKER, NULL, &b, err, sizeof err), 0);
    assert_int_equal(b.type, PROTO_REJECT);
    assert_true(b.job == 8 && b.study == 3);
    assert_string_equal(b.code, "bad_spec");
    assert_string_equal(b.message, m.message);
    free(hdr);
    proto_msg_clear(&b);
    s_refused("{\"v\":4,\"type\":\"reject\",\"job\":\"8\",\"study\":\"3\"}", NULL, 0, 0,
              PROTO_FROM_WORKER, "missing field \"code\"");
    s_refused("{\"v\":4,\"type\":\"reject\",\"job\":\"8\",\"study\":\"3\",\"code\":\"no such\"}",
              NULL, 0, 0, PROTO_FROM_WORKER, "\"code\" of a reject");
    s_refused("{\"v\":4,\"type\":\"reject\",\"job\":\"8\",\"study\":\"3\",\"code\":\"x\"}", NULL,
              0, 0, PROTO_FROM_BROKER, "not accepted on this socket");
    strcpy(m.code, "");
    assert_int_equal(proto_encode(&m, &hdr, &hl, err, sizeof err), TS_EINVAL);
}

static void version_2_peers_should_be_told_why(void **state)
{
    (void)state;
    /* a version-2 worker's ready and result, a version-2 broker's job */
    s_refused("{\"v\":2,\"type\":\"ready\",\"capacity\":1}", NULL, 0, 0, PROTO_FROM_WORKER,
              "protocol version mismatch: got \"v\": 2, this peer speaks \"v\": 4; version 2 "
              "sent inputs in every job");
    s_refused("{\"v\":2,\"type\":\"result\",\"job\":\"1\",\"study\":\"1\",\"rows\":{\"n\":1,"
              "\"ranges\":[[0,1]],\"out\":{\"names\":[\"y\"],\"data\":\"AAAAAAAA8D8=\"}}}", NULL, 0,
              0, PROTO_FROM_WORKER, "run the same tsimoa version on broker, workers and clients");
    s_refused("{\"v\":2,\"type\":\"job\",\"job\":\"1\",\"study\":\"1\",\"model\":\"m\"}", NULL, 0,
              0, PROTO_FROM_BROKER, "protocol version mismatch");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_job_should_carry_ranges_and_its_spec_by_digest),
        cmocka_unit_test(a_result_should_match_its_data_frame_exactly),
        cmocka_unit_test(a_result_may_be_read_in_place_from_its_frame),
        cmocka_unit_test(a_result_should_round_trip_with_statuses),
        cmocka_unit_test(a_result_encoded_in_place_should_equal_the_copied_one),
        cmocka_unit_test(a_reject_and_ready_should_round_trip),
        cmocka_unit_test(version_2_peers_should_be_told_why),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
