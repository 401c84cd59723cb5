/* test_broker_conf.c - the broker's settings: defaults, key = value files,
 * and every bad value refused with a message naming the key. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/err.h"
#include "server/conf.h"

static void defaults_should_be_loopback_and_documented_limits(void **state)
{
    (void)state;
    broker_conf c;
    broker_conf_defaults(&c);
    assert_string_equal(c.clients, "tcp://127.0.0.1:5555");
    assert_string_equal(c.workers, "tcp://127.0.0.1:5556");
    assert_int_equal(c.heartbeat_ms, 1000);
    assert_int_equal(c.liveness, 3);
    assert_int_equal(c.max_rows_per_job, 20000);
    assert_int_equal(broker_conf_check(&c, NULL, 0), 0);
}

static void bad_values_should_name_the_key(void **state)
{
    (void)state;
    broker_conf c;
    broker_conf_defaults(&c);
    char err[TS_ERRLEN];
    assert_int_equal(broker_conf_set(&c, "liveness", "0", err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "liveness"));
    assert_int_equal(broker_conf_set(&c, "heartbeat_ms", "12x", err, sizeof err), TS_EINVAL);
    assert_int_equal(broker_conf_set(&c, "max_msg_bytes", "999999999999", err, sizeof err),
                     TS_EINVAL);
    assert_int_equal(broker_conf_set(&c, "log_level", "loud", err, sizeof err), TS_EINVAL);
    assert_int_equal(broker_conf_set(&c, "colour", "red", err, sizeof err), TS_ENOTFOUND);
    assert_non_null(strstr(err, "max_rows_per_study")); /* lists the known keys */
    assert_int_equal(broker_conf_set(&c, "min_rows_per_job", "50000", err, sizeof err), 0);
    assert_int_equal(broker_conf_check(&c, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "min_rows_per_job"));
    broker_conf_defaults(&c);
    broker_conf_set(&c, "workers", c.clients, NULL, 0);
    assert_int_equal(broker_conf_check(&c, err, sizeof err), TS_EINVAL);
    broker_conf_set(&c, "clients", "tcp://127.0.0.1:*", NULL, 0);
    broker_conf_set(&c, "workers", "tcp://127.0.0.1:*", NULL, 0);
    assert_int_equal(broker_conf_check(&c, err, sizeof err), 0); /* two free ports */
}

static void a_file_should_be_read_with_line_numbers_in_errors(void **state)
{
    (void)state;
    char path[64];
    snprintf(path, sizeof path, "/tmp/tsimoa-test-conf-%d", (int)getpid());
    FILE *f = fopen(path, "w");
    fputs("# comment\n\nheartbeat_ms = 250   # trailing comment\nclients=ipc:///tmp/x\n", f);
    fclose(f);
    broker_conf c;
    broker_conf_defaults(&c);
    char err[TS_ERRLEN];
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), 0);
    assert_int_equal(c.heartbeat_ms, 250);
    assert_string_equal(c.clients, "ipc:///tmp/x");
    f = fopen(path, "w");
    fputs("liveness = 3\nno equals sign here\n", f);
    fclose(f);
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, ":2:"));
    unlink(path);
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_EIO);
}

/* The message for an unknown key lists every key, whole: the list must fit
 * in the buffer the broker's main gives it (BROKER_CONF_ERRLEN), from the
 * command line and from a file, and every key it names must be one
 * broker_conf_set takes. */
static void an_unknown_key_should_list_every_key_whole(void **state)
{
    (void)state;
    broker_conf c;
    broker_conf_defaults(&c);
    char err[BROKER_CONF_ERRLEN];
    assert_int_equal(broker_conf_set(&c, "colour", "red", err, sizeof err), TS_ENOTFOUND);
    size_t n = strlen(err);
    assert_true(n > 0 && n < sizeof err - 1);
    assert_int_equal(err[n - 1], ')'); /* not cut off */
    char *list = strstr(err, "(known: ");
    assert_non_null(list);
    list += strlen("(known: ");
    err[n - 1] = '\0';
    int keys = 0;
    char *save = NULL;
    for (char *k = strtok_r(list, ", ", &save); k; k = strtok_r(NULL, ", ", &save)) {
        broker_conf t;
        broker_conf_defaults(&t);
        char e2[BROKER_CONF_ERRLEN];
        /* a key it knows may refuse this value, but not as unknown */
        assert_int_not_equal(broker_conf_set(&t, k, "1", e2, sizeof e2), TS_ENOTFOUND);
        keys++;
    }
    assert_true(keys >= 35); /* every key of conf/broker.conf */
    /* the same message from a file, with the file and line in front */
    char path[64];
    snprintf(path, sizeof path, "/tmp/tsimoa-test-conf-key-%d", (int)getpid());
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("colour = red\n", f);
    fclose(f);
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_ENOTFOUND);
    unlink(path);
    n = strlen(err);
    assert_non_null(strstr(err, ":1: unknown key"));
    assert_non_null(strstr(err, "status_delay_us)"));
    assert_int_equal(err[n - 1], ')');
}

/* A configuration that is a FIFO is refused at once, saying what it is:
 * opening it for reading waited for a writer, for ever (the alarm fails
 * the test instead of hanging it). */
static void a_fifo_should_be_refused_without_waiting(void **state)
{
    (void)state;
    char path[64];
    snprintf(path, sizeof path, "/tmp/tsimoa-test-conf-fifo-%d", (int)getpid());
    unlink(path);
    assert_int_equal(mkfifo(path, 0600), 0);
    broker_conf c;
    broker_conf_defaults(&c);
    char err[BROKER_CONF_ERRLEN];
    alarm(10);
    int rc = broker_conf_load(&c, path, err, sizeof err);
    alarm(0);
    unlink(path);
    assert_int_equal(rc, TS_EINVAL);
    assert_non_null(strstr(err, "is not a regular file (a FIFO)"));
    assert_non_null(strstr(err, "--config takes the configuration file itself"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(defaults_should_be_loopback_and_documented_limits),
        cmocka_unit_test(bad_values_should_name_the_key),
        cmocka_unit_test(a_file_should_be_read_with_line_numbers_in_errors),
        cmocka_unit_test(an_unknown_key_should_list_every_key_whole),
        cmocka_unit_test(a_fifo_should_be_refused_without_waiting),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
