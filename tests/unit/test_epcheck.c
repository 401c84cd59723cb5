/* test_epcheck.c - endpoint strings judged before libzmq sees them
 * (proto/epcheck.h): loopback or not, tcp ports past 16 bits, tcp hosts
 * libzmq would take and never reach. */
#include "proto/epcheck.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <string.h>

static void loopback_should_be_told_from_other_endpoints(void **state)
{
    (void)state;
    assert_true(epcheck_is_loopback("tcp://127.0.0.1:5555"));
    assert_true(epcheck_is_loopback("tcp://127.0.0.1:*"));
    assert_true(epcheck_is_loopback("tcp://localhost:5556"));
    assert_true(epcheck_is_loopback("tcp://[::1]:5556"));
    assert_true(epcheck_is_loopback("ipc:///tmp/x"));
    assert_true(epcheck_is_loopback("inproc://x"));
    assert_true(epcheck_is_loopback("tcp://lo:5555"));
    assert_false(epcheck_is_loopback("tcp://*:5555"));
    assert_false(epcheck_is_loopback("tcp://0.0.0.0:5555"));
    assert_false(epcheck_is_loopback("tcp://10.0.0.1:5555"));
    assert_false(epcheck_is_loopback("tcp://eth0:5555"));
    assert_false(epcheck_is_loopback("tcp://127.0.0.1.example.com:5555"));
    assert_false(epcheck_is_loopback("tcp://[::]:5555"));
    assert_false(epcheck_is_loopback(NULL));
}

static void tcp_ports_past_16_bits_should_be_refused(void **state)
{
    (void)state;
    assert_true(epcheck_port_ok("tcp://127.0.0.1:5555"));
    assert_true(epcheck_port_ok("tcp://127.0.0.1:1"));
    assert_true(epcheck_port_ok("tcp://127.0.0.1:65535"));
    assert_true(epcheck_port_ok("tcp://127.0.0.1:*"));
    assert_true(epcheck_port_ok("tcp://[::1]:5556"));
    assert_true(epcheck_port_ok("tcp://eth0;10.0.0.1:5556"));
    assert_true(epcheck_port_ok("ipc:///tmp/x:99999"));
    assert_false(epcheck_port_ok("tcp://127.0.0.1:65536"));
    assert_false(epcheck_port_ok("tcp://127.0.0.1:99999"));
    assert_false(epcheck_port_ok("tcp://127.0.0.1:0"));
    assert_false(epcheck_port_ok("tcp://127.0.0.1:"));
    assert_false(epcheck_port_ok("tcp://127.0.0.1:55x"));
    assert_false(epcheck_port_ok("tcp://127.0.0.1:-1"));
    assert_false(epcheck_port_ok("tcp://127.0.0.1:000005555"));
    assert_false(epcheck_port_ok("tcp://127.0.0.1"));
}

/* libzmq connects to a malformed tcp host without an error and never
 * reaches it: the host is judged before any socket sees it */
static void tcp_hosts_libzmq_cannot_reach_should_be_refused(void **state)
{
    const char *p;
    (void)state;
    assert_null(epcheck_host_problem("tcp://127.0.0.1:5556"));
    assert_null(epcheck_host_problem("tcp://[::1]:5556"));
    assert_null(epcheck_host_problem("tcp://[::1]:*"));
    assert_null(epcheck_host_problem("tcp://[fe80::1%lo]:5556"));
    assert_null(epcheck_host_problem("tcp://*:5556"));
    assert_null(epcheck_host_problem("tcp://host.example:5556"));
    assert_null(epcheck_host_problem("tcp://localhost:*"));
    assert_null(epcheck_host_problem("tcp://eth0;10.0.0.1:5556"));
    assert_null(epcheck_host_problem("tcp://eth0;[::1]:5556"));
    assert_null(epcheck_host_problem("tcp://127.0.0.1")); /* the port check's */
    assert_null(epcheck_host_problem("ipc:///tmp/[x"));
    assert_null(epcheck_host_problem("inproc://x]"));
    assert_null(epcheck_host_problem(NULL));

    p = epcheck_host_problem("tcp://[::1:5556");
    assert_non_null(p);
    assert_non_null(strstr(p, "no closing ']'"));
    assert_non_null(strstr(p, "tcp://[::1]:PORT"));
    p = epcheck_host_problem("tcp://eth0;[::1:5556");
    assert_non_null(p);
    assert_non_null(strstr(p, "no closing ']'"));
    p = epcheck_host_problem("tcp://[]:5556");
    assert_non_null(p);
    assert_non_null(strstr(p, "the brackets hold no address"));
    p = epcheck_host_problem("tcp://:5556");
    assert_non_null(p);
    assert_non_null(strstr(p, "no host before ':PORT'"));
    assert_non_null(epcheck_host_problem("tcp://"));
    p = epcheck_host_problem("tcp://[::1]");
    assert_non_null(p);
    assert_non_null(strstr(p, "no ':PORT' after the IPv6 address"));
    p = epcheck_host_problem("tcp://[::1]5556");
    assert_non_null(p);
    assert_non_null(strstr(p, "must stand directly before ':PORT'"));
    assert_non_null(epcheck_host_problem("tcp://[::1]:55:56"));
    p = epcheck_host_problem("tcp://::1]:5556");
    assert_non_null(p);
    assert_non_null(strstr(p, "outside the brackets"));
    assert_non_null(epcheck_host_problem("tcp://a[b:5556"));
}

/* An IPv6 address needs its brackets: in tcp://::1:5556 or
 * tcp://fe80::1:5556 the ':' before the port is one of the address's as
 * far as anything can tell. An interface alias (eth0:1) is not an address. */
static void an_ipv6_address_without_brackets_should_be_refused(void **state)
{
    static const char *const bare[] = { "tcp://::1:5556",          "tcp://fe80::1:5556",
                                        "tcp://2001:DB8::5:*",     "tcp://::ffff:127.0.0.1:5556",
                                        "tcp://fe80::1%lo:5556",   "tcp://eth0;::1:5556",
                                        "tcp://::1",               NULL };
    (void)state;
    for (int i = 0; bare[i]; i++) {
        const char *p = epcheck_host_problem(bare[i]);
        assert_non_null(p);
        assert_non_null(strstr(p, "an IPv6 address not in brackets"));
        assert_non_null(strstr(p, "tcp://[::1]:PORT"));
    }
    assert_null(epcheck_host_problem("tcp://[::ffff:127.0.0.1]:5556"));
    assert_null(epcheck_host_problem("tcp://eth0:1:5556"));
    assert_null(epcheck_host_problem("tcp://beef:5556"));
    assert_null(epcheck_host_problem("tcp://10.0.0.1:5556"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(loopback_should_be_told_from_other_endpoints),
        cmocka_unit_test(tcp_ports_past_16_bits_should_be_refused),
        cmocka_unit_test(tcp_hosts_libzmq_cannot_reach_should_be_refused),
        cmocka_unit_test(an_ipv6_address_without_brackets_should_be_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
