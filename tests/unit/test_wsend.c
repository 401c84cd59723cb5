/* test_wsend.c - worker/wsend.h: a message no connection takes within the
 * socket's send timeout fails, and the log line says so (the broker is
 * down, unreachable or refused the connection) with the timeout, not
 * libzmq's "Resource temporarily unavailable". The socket has no
 * connection at all, so every send waits its whole timeout: no race. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "proto/proto.h"
#include "worker/worker_log.h"
#include "worker/wsend.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zmq.h>

static void a_send_no_connection_takes_should_say_so(void **state)
{
    (void)state;
    void *ctx = zmq_ctx_new();
    void *s = zmq_socket(ctx, ZMQ_DEALER);
    int ms = 50, linger = 0;
    assert_int_equal(zmq_setsockopt(s, ZMQ_SNDTIMEO, &ms, sizeof ms), 0);
    assert_int_equal(zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger), 0);
    char path[] = "/tmp/test_wsend.XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    fflush(stderr);
    int saved = dup(STDERR_FILENO);
    assert_true(saved >= 0);
    assert_true(dup2(fd, STDERR_FILENO) >= 0);
    int rc = wsend_simple(s, WLOG_WARN, PROTO_HEARTBEAT, NULL);
    fflush(stderr);
    dup2(saved, STDERR_FILENO);
    close(saved);
    char buf[1024] = "";
    ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
    close(fd);
    unlink(path);
    buf[n > 0 ? n : 0] = '\0';
    assert_int_equal(rc, -1);
    assert_non_null(strstr(buf, "sending heartbeat failed: no connection to the broker took it "
                                "within 50 ms (the broker is down or unreachable, or refused "
                                "this worker's connection)"));
    assert_null(strstr(buf, "Resource temporarily unavailable"));
    zmq_close(s);
    zmq_ctx_term(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_send_no_connection_takes_should_say_so),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
