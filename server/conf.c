/* conf.c - see conf.h. */
#include "server/conf.h"

#include "base/conffile.h"
#include "base/err.h"
#include "proto/proto.h"
#include "server/slog.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

void broker_conf_defaults(broker_conf *c)
{
    memset(c, 0, sizeof *c);
    strcpy(c->clients, "tcp://127.0.0.1:5555");
    strcpy(c->workers, "tcp://127.0.0.1:5556");
    c->log_level = SLOG_INFO;
    c->heartbeat_ms = PROTO_DEF_HEARTBEAT_MS;
    c->liveness = PROTO_DEF_LIVENESS;
    c->max_msg_bytes = PROTO_DEF_MSG_BYTES;
    c->max_rows_per_study = 10000000;
    c->max_studies_queued = 1000;
    c->max_rows_per_job = 20000;
    c->min_rows_per_job = 1;
    c->first_rows_per_job = 1000;
    c->job_ms = 25;
    c->job_timeout_ms = 60000;
    c->max_attempts = 10;
    c->commit_ms = 100;
    c->slow_step_ms = 10;
    c->hwm = 1000;
    c->linger_ms = 1000;
    c->max_refused_results = 3;
    c->quarantine_after = 2;
    c->quarantine_ms = 60000;
    c->max_queued_bytes_per_client = (size_t)64 << 20;
    c->max_queued_bytes = (size_t)512 << 20;
}

static int s_int(const char *key, const char *v, long long lo, long long hi, long long *out,
                 char *err, size_t errlen)
{
    char *end;
    errno = 0;
    long long x = strtoll(v, &end, 10);
    /* strtoll skips leading blanks but stops at trailing ones: neither is
     * taken (a file's values are trimmed before they get here) */
    if (errno || end == v || *end || isspace((unsigned char)*v) || x < lo || x > hi)
        return ts_err(err, errlen, TS_EINVAL,
                      "%s takes an integer in %lld..%lld (got \"%s\")", key, lo, hi, v);
    *out = x;
    return TS_OK;
}

static int s_str(char *dst, const char *key, const char *v, char *err, size_t errlen)
{
    if (strlen(v) >= CONF_STR_MAX)
        return ts_err(err, errlen, TS_EINVAL, "%s is too long (at most %d bytes)", key,
                      CONF_STR_MAX - 1);
    strcpy(dst, v);
    return TS_OK;
}

#define KEYS "clients, workers, admin, db, endpoints_file, log_level, heartbeat_ms, liveness, " \
             "max_msg_bytes, max_rows_per_study, max_studies_queued, max_rows_per_job, "  \
             "min_rows_per_job, first_rows_per_job, job_ms, job_timeout_ms, "             \
             "max_attempts, commit_ms, hwm, linger_ms, curve_secret_key, "                  \
             "curve_allow_workers, curve_allow_clients, model_path, max_refused_results, " \
             "quarantine_after, quarantine_ms, max_queued_bytes_per_client, "               \
             "max_queued_bytes, store_group, max_client_connections, "                     \
             "max_worker_connections, analysis_hold, slow_step_ms, "                  \
             "status_delay_us"

int broker_conf_set(broker_conf *c, const char *key, const char *v, char *err,
                    size_t errlen)
{
    long long x = 0;
    int rc;
    if (!*key) /* it said 'unknown key ""' */
        return ts_err(err, errlen, TS_EINVAL, "no key before '=' (got \"=%s\"; give KEY = VALUE, "
                      "e.g. heartbeat_ms = 500)", v);
    if (strcmp(key, "clients") == 0)
        return s_str(c->clients, key, v, err, errlen);
    if (strcmp(key, "workers") == 0)
        return s_str(c->workers, key, v, err, errlen);
    if (strcmp(key, "admin") == 0)
        return s_str(c->admin, key, v, err, errlen);
    if (strcmp(key, "db") == 0)
        return s_str(c->db, key, v, err, errlen);
    if (strcmp(key, "endpoints_file") == 0)
        return s_str(c->endpoints_file, key, v, err, errlen);
    if (strcmp(key, "curve_secret_key") == 0)
        return s_str(c->curve_secret_key, key, v, err, errlen);
    if (strcmp(key, "curve_allow_workers") == 0)
        return s_str(c->curve_allow_workers, key, v, err, errlen);
    if (strcmp(key, "curve_allow_clients") == 0)
        return s_str(c->curve_allow_clients, key, v, err, errlen);
    if (strcmp(key, "store_group") == 0)
        return s_str(c->store_group, key, v, err, errlen);
    if (strcmp(key, "analysis_hold") == 0)
        return s_str(c->analysis_hold, key, v, err, errlen);
    if (strcmp(key, "model_path") == 0) {
        if (strlen(v) >= sizeof c->model_path)
            return ts_err(err, errlen, TS_EINVAL, "model_path: longer than %zu bytes",
                          sizeof c->model_path - 1);
        snprintf(c->model_path, sizeof c->model_path, "%s", v);
        return TS_OK;
    }
    if (strcmp(key, "log_level") == 0) {
        int l = slog_level_from_name(v);
        if (l < 0)
            return ts_err(err, errlen, TS_EINVAL,
                          "log_level takes error, warn, info or debug (got \"%s\")", v);
        c->log_level = l;
        return TS_OK;
    }
    struct {
        const char *k;
        long long lo, hi;
    } ints[] = {
        {"heartbeat_ms", 10, 3600000},    {"liveness", 1, 1000},
        {"max_msg_bytes", 4096, PROTO_MAX_MSG_BYTES},
        {"max_rows_per_study", 1, (long long)1 << 40},
        {"max_studies_queued", 1, 1000000}, {"max_rows_per_job", 1, 10000000},
        {"min_rows_per_job", 1, 10000000},  {"first_rows_per_job", 1, 10000000},
        {"job_ms", 1, 3600000},             {"job_timeout_ms", 100, 86400000},
        {"max_attempts", 1, 100},           {"commit_ms", 0, 60000},
        {"hwm", 10, 1000000},               {"linger_ms", 0, 60000},
        {"max_refused_results", 1, 1000000}, {"quarantine_after", 1, 1000},
        {"quarantine_ms", 0, 86400000},
        {"max_queued_bytes_per_client", 1 << 20, (long long)1 << 40},
        {"max_queued_bytes", 1 << 20, (long long)1 << 40},
        {"max_client_connections", 0, 100000000}, {"max_worker_connections", 0, 100000000},
        {"slow_step_ms", 1, 60000},          {"status_delay_us", 0, 1000000},
    };
    for (size_t i = 0; i < sizeof ints / sizeof ints[0]; i++) {
        if (strcmp(key, ints[i].k) != 0)
            continue;
        if ((rc = s_int(key, v, ints[i].lo, ints[i].hi, &x, err, errlen)))
            return rc;
        switch (i) {
        case 0: c->heartbeat_ms = (int)x; break;
        case 1: c->liveness = (int)x; break;
        case 2: c->max_msg_bytes = (size_t)x; break;
        case 3: c->max_rows_per_study = (uint64_t)x; break;
        case 4: c->max_studies_queued = (size_t)x; break;
        case 5: c->max_rows_per_job = (size_t)x; break;
        case 6: c->min_rows_per_job = (size_t)x; break;
        case 7: c->first_rows_per_job = (size_t)x; break;
        case 8: c->job_ms = (int)x; break;
        case 9: c->job_timeout_ms = (int)x; break;
        case 10: c->max_attempts = (int)x; break;
        case 11: c->commit_ms = (int)x; break;
        case 12: c->hwm = (int)x; break;
        case 13: c->linger_ms = (int)x; break;
        case 14: c->max_refused_results = (int)x; break;
        case 15: c->quarantine_after = (int)x; break;
        case 16: c->quarantine_ms = (int)x; break;
        case 17: c->max_queued_bytes_per_client = (size_t)x; break;
        case 18: c->max_queued_bytes = (size_t)x; break;
        case 19: c->max_client_connections = (size_t)x; break;
        case 20: c->max_worker_connections = (size_t)x; break;
        case 21: c->slow_step_ms = (int)x; break;
        case 22: c->status_delay_us = (int)x; break;
        }
        return TS_OK;
    }
    return ts_err(err, errlen, TS_ENOTFOUND, "unknown key \"%s\" (known: " KEYS ")", key);
}

static char *s_trim(char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    size_t n = strlen(s);
    while (n && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\n' || s[n - 1] == '\r'))
        s[--n] = '\0';
    return s;
}

int broker_conf_load(broker_conf *c, const char *path, char *err, size_t errlen)
{
    FILE *f;
    int rc = conffile_open(path, &f, err, errlen);
    if (rc)
        return rc;
    static conffile_keys seen; /* large; one load at a time */
    memset(&seen, 0, sizeof seen);
    static char line[CONFFILE_LINE_MAX + 1];
    int no = 0, got;
    while (rc == TS_OK && (got = conffile_line(f, path, line, &no, err, errlen)) != 0) {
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
            rc = ts_err(err, errlen, TS_EINVAL, "%s:%d: expected key = value", path, no);
            break;
        }
        *eq = '\0';
        char *k = s_trim(s), *v = s_trim(eq + 1);
        char e2[BROKER_CONF_ERRLEN];
        int first = conffile_seen(&seen, k, no);
        if (first) {
            rc = ts_err(err, errlen, TS_EINVAL,
                        "%s:%d: %s is given twice (first on line %d): keep one", path, no, k,
                        first);
            break;
        }
        rc = broker_conf_set(c, k, v, e2, sizeof e2);
        if (rc)
            ts_err(err, errlen, rc, "%s:%d: %s", path, no, e2);
    }
    fclose(f);
    return rc;
}

int broker_conf_check(const broker_conf *c, char *err, size_t errlen)
{
    if (c->min_rows_per_job > c->max_rows_per_job)
        return ts_err(err, errlen, TS_EINVAL,
                      "min_rows_per_job (%zu) must not exceed max_rows_per_job (%zu)",
                      c->min_rows_per_job, c->max_rows_per_job);
    if (c->first_rows_per_job < c->min_rows_per_job ||
        c->first_rows_per_job > c->max_rows_per_job)
        return ts_err(err, errlen, TS_EINVAL,
                      "first_rows_per_job (%zu) must lie in min_rows_per_job..max_rows_per_job",
                      c->first_rows_per_job);
    for (int i = 0; i < 2; i++) {
        const char *ep = i ? c->workers : c->clients;
        if (!strstr(ep, "://"))
            return ts_err(err, errlen, TS_EINVAL,
                          "%s (--%s) must be a ZeroMQ endpoint such as tcp://127.0.0.1:%s, "
                          "tcp://127.0.0.1:* or ipc://PATH (got \"%s\")", i ? "workers" : "clients",
                          i ? "workers" : "clients", i ? "5556" : "5555", ep);
    }
    size_t n = strlen(c->clients);
    int wildcard = strchr(c->clients, '*') || (n >= 2 && strcmp(c->clients + n - 2, ":0") == 0);
    if (strcmp(c->clients, c->workers) == 0 && !wildcard)
        return ts_err(err, errlen, TS_EINVAL, "clients and workers must be different endpoints");
    if (c->admin[0] && strcmp(c->admin, "none") != 0 &&
        (strncmp(c->admin, "ipc://", 6) != 0 || !c->admin[6]))
        return ts_err(err, errlen, TS_EINVAL,
                      "admin must be an ipc:// endpoint (a socket file only the broker's user may "
                      "use, e.g. ipc:///var/lib/tsimoa/admin.sock), empty for STORE.admin beside "
                      "the store, or none (got \"%s\")", c->admin);
    return TS_OK;
}

static int s_mkdirs(char *path)
{
    for (char *p = path + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = '\0';
        int rc = mkdir(path, 0750); /* the store is not for others */
        *p = '/';
        if (rc && errno != EEXIST)
            return -1;
    }
    return 0;
}

int broker_conf_default_db(char *path, size_t len, char *err, size_t errlen)
{
    /* systemd's StateDirectory= sets STATE_DIRECTORY (a ':'-separated list:
     * the first is ours); a user's state goes under the XDG base directory */
    const char *sd = getenv("STATE_DIRECTORY"), *x = getenv("XDG_STATE_HOME"), *h = getenv("HOME");
    int n;
    if (sd && *sd == '/')
        n = snprintf(path, len, "%.*s/tsimoa.db", (int)strcspn(sd, ":"), sd);
    else if (x && *x == '/')
        n = snprintf(path, len, "%s/tsimoa/tsimoa.db", x);
    else if (h && *h == '/')
        n = snprintf(path, len, "%s/.local/state/tsimoa/tsimoa.db", h);
    else
        return ts_err(err, errlen, TS_EINVAL,
                      "no place for the store: neither STATE_DIRECTORY, XDG_STATE_HOME nor HOME is "
                      "an absolute path; give one with --db PATH or 'db' in the configuration");
    if (n < 0 || (size_t)n >= len)
        return ts_err(err, errlen, TS_EINVAL, "store path too long");
    if (s_mkdirs(path))
        return ts_err(err, errlen, TS_EIO, "cannot create the directory of %s: %s", path,
                      strerror(errno));
    return TS_OK;
}
