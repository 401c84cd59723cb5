/* worker_conf.c - see worker_conf.h. */
#include "worker/worker_conf.h"

#include "base/conffile.h"
#include "base/err.h"
#include "proto/epcheck.h"
#include "proto/proto.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const s_levels[] = { "error", "warn", "info", "debug" };

void worker_conf_defaults(worker_conf *c)
{
    memset(c, 0, sizeof *c);
    snprintf(c->broker, sizeof c->broker, "%s", "tcp://127.0.0.1:5556");
    c->children = 1;
    c->capacity = 2;
    c->heartbeat_ms = 2500;
    c->liveness = 3;
    c->reconnect_min_ms = 1000;
    c->reconnect_max_ms = 32000;
    c->restart_max = 10;
    c->restart_window_s = 10;
    c->stop_timeout_s = 30;
    c->nice = 10;
    c->max_msg_bytes = 64L << 20;
    c->log_level = 2;
}

const char *worker_conf_level_name(int level)
{
    if (level < 0 || level > 3)
        return "?";
    return s_levels[level];
}

/* Parse a whole decimal integer in [lo, hi]. */
static int s_int(const char *key, const char *value, long lo, long hi, long *out,
                 char *err, size_t errlen)
{
    char *end;
    errno = 0;
    long v = strtol(value, &end, 10);
    /* strtol skips leading blanks but stops at trailing ones: neither is
     * taken (a file's values are trimmed before they get here) */
    if (end == value || *end || errno || isspace((unsigned char)*value) || v < lo || v > hi)
        return ts_err(err, errlen, TS_EINVAL, "%s takes a whole number from %ld to %ld (got '%s')",
                      key, lo, hi, value);
    *out = v;
    return TS_OK;
}

typedef struct {
    const char *key;
    size_t off;
    long lo, hi;
    const char *help;
} s_intkey;

#define OFF(f) offsetof(worker_conf, f)
static const s_intkey s_intkeys[] = {
    { "children", OFF(children), 1, 256, "forked worker processes" },
    { "capacity", OFF(capacity), 1, 64, "jobs a child accepts at once" },
    { "max_rows", OFF(max_rows), 0, 1000000, "rows per job asked for (0: broker's choice)" },
    { "heartbeat_ms", OFF(heartbeat_ms), 100, 60000, "heartbeat interval" },
    { "liveness", OFF(liveness), 1, 100, "missed heartbeats before the broker is dead" },
    { "reconnect_min_ms", OFF(reconnect_min_ms), 10, 600000, "first reconnect back-off" },
    { "reconnect_max_ms", OFF(reconnect_max_ms), 10, 3600000, "largest reconnect back-off" },
    { "restart_max", OFF(restart_max), 1, 100000, "child restarts per window" },
    { "restart_window_s", OFF(restart_window_s), 1, 86400, "restart rate window" },
    { "stop_timeout_s", OFF(stop_timeout_s), 0, 86400, "grace time on SIGTERM" },
    { "nice", OFF(nice), 0, 19, "niceness the children add to their own" },
    { "row_delay_us", OFF(row_delay_us), 0, 10000000, "sleep per row flown (a throttle)" },
};
#define NINTKEYS (sizeof s_intkeys / sizeof s_intkeys[0])

int worker_conf_set(worker_conf *c, const char *key, const char *value,
                    char *err, size_t errlen)
{
    long v;
    int rc;

    if (!*key) /* it said "unknown key ''" */
        return ts_err(err, errlen, TS_EINVAL, "no key before '=' (got '=%s'; give KEY = VALUE, "
                      "e.g. liveness = 3)", value);
    if (strcmp(key, "broker") == 0) {
        if (!*value || strlen(value) >= sizeof c->broker || !strstr(value, "://"))
            return ts_err(err, errlen, TS_EINVAL,
                          "broker takes a ZeroMQ endpoint such as tcp://127.0.0.1:5556 (got '%s')",
                          value);
        /* libzmq connects to tcp://[::1:5556 without a word, and never
         * reaches it */
        const char *bad = epcheck_host_problem(value);
        if (bad)
            return ts_err(err, errlen, TS_EINVAL, "broker takes an endpoint it can reach (got '%s': %s)", value, bad);
        /* libzmq keeps a port's low 16 bits: :99999 would reach :34463 */
        if (!epcheck_port_ok(value)) {
            const char *port = strrchr(value + 6, ':');
            return ts_err(err, errlen, TS_EINVAL,
                          "broker takes an endpoint whose port is a number from 1 to 65535 "
                          "(got '%s': port '%s' is not; e.g. tcp://127.0.0.1:5556)", value,
                          port ? port + 1 : "");
        }
        snprintf(c->broker, sizeof c->broker, "%s", value);
        return TS_OK;
    }
    if (strcmp(key, "curve_secret_key") == 0 || strcmp(key, "curve_broker_key") == 0) {
        char *dst = key[6] == 's' ? c->curve_secret_key : c->curve_broker_key;
        if (strlen(value) >= sizeof c->curve_secret_key)
            return ts_err(err, errlen, TS_EINVAL, "%s: path too long", key);
        snprintf(dst, sizeof c->curve_secret_key, "%s", value);
        return TS_OK;
    }
    if (strcmp(key, "model_path") == 0) {
        if (strlen(value) >= sizeof c->model_path)
            return ts_err(err, errlen, TS_EINVAL, "model_path: longer than %zu bytes",
                          sizeof c->model_path - 1);
        snprintf(c->model_path, sizeof c->model_path, "%s", value);
        return TS_OK;
    }
    if (strcmp(key, "max_msg_bytes") == 0) {
        /* the protocol's ceiling: more was cut to it without a word */
        rc = s_int(key, value, 4096, (long)PROTO_MAX_MSG_BYTES, &v, err, errlen);
        if (rc == TS_OK)
            c->max_msg_bytes = v;
        return rc;
    }
    if (strcmp(key, "log_level") == 0) {
        for (int i = 0; i < 4; i++)
            if (strcmp(value, s_levels[i]) == 0) {
                c->log_level = i;
                return TS_OK;
            }
        return ts_err(err, errlen, TS_EINVAL,
                      "log_level takes error, warn, info or debug (got '%s')", value);
    }
    for (size_t i = 0; i < NINTKEYS; i++) {
        if (strcmp(key, s_intkeys[i].key) == 0) {
            rc = s_int(key, value, s_intkeys[i].lo, s_intkeys[i].hi, &v, err, errlen);
            if (rc == TS_OK)
                *(int *)((char *)c + s_intkeys[i].off) = (int)v;
            return rc;
        }
    }
    return ts_err(err, errlen, TS_ENOTFOUND,
                  "unknown key '%s' (known: broker, children, capacity, max_rows, heartbeat_ms, liveness, "
                  "reconnect_min_ms, reconnect_max_ms, restart_max, restart_window_s, "
                  "stop_timeout_s, nice, row_delay_us, max_msg_bytes, log_level, curve_secret_key, "
                  "curve_broker_key, model_path)",
                  key);
}

static char *s_trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    char *e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1]))
        *--e = '\0';
    return s;
}

int worker_conf_load(worker_conf *c, const char *path, char *err, size_t errlen)
{
    FILE *f;
    static char line[CONFFILE_LINE_MAX + 1]; /* one load at a time */
    char msg[TS_ERRLEN];
    int lineno = 0, got;
    int rc = conffile_open(path, &f, err, errlen);
    static conffile_keys seen; /* large; one load at a time */

    if (rc != TS_OK)
        return rc;
    memset(&seen, 0, sizeof seen);
    while ((got = conffile_line(f, path, line, &lineno, err, errlen)) != 0) {
        if (got < 0) {
            rc = got;
            break;
        }
        conffile_cut_comment(line);
        char *s = s_trim(line);
        if (!*s)
            continue;
        char *eq = strchr(s, '=');
        if (!eq) {
            rc = ts_err(err, errlen, TS_EINVAL, "%s:%d: expected 'key = value' (got '%s')", path,
                        lineno, s);
            break;
        }
        *eq = '\0';
        char *key = s_trim(s);
        char *value = s_trim(eq + 1);
        int first = conffile_seen(&seen, key, lineno);
        if (first) {
            rc = ts_err(err, errlen, TS_EINVAL, "%s:%d: %s is given twice (first on line %d): "
                        "keep one", path, lineno, key, first);
            break;
        }
        rc = worker_conf_set(c, key, value, msg, sizeof msg);
        if (rc != TS_OK) {
            rc = ts_err(err, errlen, rc, "%s:%d: %s", path, lineno, msg);
            break;
        }
    }
    fclose(f);
    return rc;
}

int worker_conf_check(const worker_conf *c, char *err, size_t errlen)
{
    if (c->reconnect_min_ms > c->reconnect_max_ms)
        return ts_err(err, errlen, TS_EINVAL,
                      "reconnect_min_ms (%d) must not exceed reconnect_max_ms (%d)",
                      c->reconnect_min_ms, c->reconnect_max_ms);
    if (!strstr(c->broker, "://"))
        return ts_err(err, errlen, TS_EINVAL,
                      "broker '%s' is not an endpoint (use tcp://HOST:PORT)", c->broker);
    return TS_OK;
}
