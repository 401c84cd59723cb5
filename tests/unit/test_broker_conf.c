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
    /* a blank on either side (--set "hwm= 20") is refused alike */
    assert_int_equal(broker_conf_set(&c, "hwm", " 20", err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "hwm takes an integer"));
    assert_int_equal(broker_conf_set(&c, "hwm", "20 ", err, sizeof err), TS_EINVAL);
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
    /* an endpoint that is not one: the message names which and what it got
     * (it said 'clients and workers must be ZeroMQ endpoints') */
    broker_conf_set(&c, "workers", "", NULL, 0);
    assert_int_equal(broker_conf_check(&c, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "workers (--workers) must be a ZeroMQ endpoint such as "
                                "tcp://127.0.0.1:5556"));
    assert_non_null(strstr(err, "(got \"\")"));
    broker_conf_set(&c, "clients", "127.0.0.1:5555", NULL, 0);
    assert_int_equal(broker_conf_check(&c, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "clients (--clients) must be"));
    assert_non_null(strstr(err, "(got \"127.0.0.1:5555\")"));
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

/* Write n bytes to a fresh configuration file; its path in path. */
static void s_write(char *path, size_t len, const char *bytes, size_t n)
{
    snprintf(path, len, "/tmp/tsimoa-test-conf-bytes-%d", (int)getpid());
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    assert_int_equal(fwrite(bytes, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

/* A line longer than the reader's buffer was cut in two and its rest read
 * as a line of its own: a long comment ending in 'liveness = 7' set
 * liveness, and a long model_path was cut and its rest refused as the
 * next line. A line may be CONFFILE_LINE_MAX bytes; a longer one is
 * refused, naming its line. */
static void a_long_line_should_be_read_whole_or_refused(void **state)
{
    (void)state;
    static char text[20000];
    char path[64], err[BROKER_CONF_ERRLEN];
    broker_conf c;
    size_t n = (size_t)snprintf(text, sizeof text, "# %2045s liveness = 7\nhwm = 20\n", "");
    memset(text + 2, 'a', 2045); /* the old buffer: 2047 bytes and the rest */
    s_write(path, sizeof path, text, n);
    broker_conf_defaults(&c);
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_OK);
    assert_int_equal(c.liveness, 3); /* all of it a comment */
    assert_int_equal(c.hwm, 20);
    /* the longest model_path, 4095 bytes, from a file */
    n = (size_t)snprintf(text, sizeof text, "model_path = /%4094s\n", "");
    memset(text + 14, 'm', 4094);
    s_write(path, sizeof path, text, n);
    broker_conf_defaults(&c);
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_OK);
    assert_int_equal(strlen(c.model_path), 4095);
    /* past CONFFILE_LINE_MAX: refused with its line */
    n = (size_t)snprintf(text, sizeof text, "hwm = 20\n# %9000s\n", "");
    s_write(path, sizeof path, text, n);
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, ":2: line longer than 8192 bytes"));
    /* a last line without its newline is a line; CRLF lines are read */
    s_write(path, sizeof path, "hwm = 30\r\nliveness = 4", 22);
    broker_conf_defaults(&c);
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_OK);
    assert_int_equal(c.hwm, 30);
    assert_int_equal(c.liveness, 4);
    unlink(path);
}

/* A comment starts at a '#' at the start of a line or after a blank; a
 * '#' inside a value is kept (db = /tmp/run#2/x.db was cut to /tmp/run). */
static void a_hash_inside_a_value_should_be_kept(void **state)
{
    (void)state;
    char path[64], err[BROKER_CONF_ERRLEN];
    broker_conf c;
    broker_conf_defaults(&c);
    const char *text = "#comment\ndb = /tmp/run#2/x.db   # the store\nhwm = 20\t# tab\n"
                       "  # indented comment\nliveness = 4#\n";
    s_write(path, sizeof path, text, strlen(text));
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, ":5: liveness takes an integer in 1..1000 (got \"4#\")"));
    assert_string_equal(c.db, "/tmp/run#2/x.db");
    assert_int_equal(c.hwm, 20);
    /* no key before '=': said so, not 'unknown key ""' */
    s_write(path, sizeof path, "hwm = 20\n = 5\n", 14);
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, ":2: no key before '=' (got \"=5\"; give KEY = VALUE"));
    unlink(path);
}

/* A UTF-8 byte-order mark at the start is skipped: it was read as part of
 * the first key ('unknown key "heartbeat_ms"', the mark invisible). */
static void a_byte_order_mark_should_be_skipped(void **state)
{
    (void)state;
    char path[64], err[BROKER_CONF_ERRLEN];
    broker_conf c;
    broker_conf_defaults(&c);
    s_write(path, sizeof path, "\xef\xbb\xbfhwm = 20\n", 12);
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_OK);
    assert_int_equal(c.hwm, 20);
    s_write(path, sizeof path, "hw", 2); /* shorter than a mark: read as it is */
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, ":1: expected key = value"));
    unlink(path);
}

/* A NUL byte ended the line's string there: 'hwm = 20<NUL>00' set hwm to
 * 20, the rest unseen. It is refused, naming the line and the byte. */
static void a_nul_byte_should_be_refused(void **state)
{
    (void)state;
    char path[64], err[BROKER_CONF_ERRLEN];
    broker_conf c;
    broker_conf_defaults(&c);
    s_write(path, sizeof path, "liveness = 4\nhwm = 20\00000\n", 25);
    assert_int_equal(broker_conf_load(&c, path, err, sizeof err), TS_EINVAL);
    unlink(path);
    assert_non_null(strstr(err, ":2: holds a NUL byte (at byte 9 of the line)"));
    assert_int_equal(c.hwm, 1000);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(defaults_should_be_loopback_and_documented_limits),
        cmocka_unit_test(bad_values_should_name_the_key),
        cmocka_unit_test(a_file_should_be_read_with_line_numbers_in_errors),
        cmocka_unit_test(an_unknown_key_should_list_every_key_whole),
        cmocka_unit_test(a_fifo_should_be_refused_without_waiting),
        cmocka_unit_test(a_long_line_should_be_read_whole_or_refused),
        cmocka_unit_test(a_nul_byte_should_be_refused),
        cmocka_unit_test(a_hash_inside_a_value_should_be_kept),
        cmocka_unit_test(a_byte_order_mark_should_be_skipped),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
