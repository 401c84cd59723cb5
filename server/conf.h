/* conf.h - the broker's settings: defaults, conf/broker.conf (documented
 * `key = value` lines) and command-line overrides, each validated with a
 * message naming the key and what it takes. */
#ifndef TS_SERVER_CONF_H
#define TS_SERVER_CONF_H

#include <stddef.h>
#include <stdint.h>

#define CONF_STR_MAX 512

typedef struct {
    char clients[CONF_STR_MAX];   /* client ROUTER endpoint */
    char workers[CONF_STR_MAX];   /* worker ROUTER endpoint */
    char admin[CONF_STR_MAX];     /* local administration: ipc://PATH; "" = beside
                                     the store (STORE.admin), "none" = no such endpoint */
    size_t max_client_connections; /* per endpoint; 0 = from the descriptor limit */
    size_t max_worker_connections;
    char db[CONF_STR_MAX];        /* store path; "" = default (conf_default_db) */
    char endpoints_file[CONF_STR_MAX]; /* write the bound endpoints here; "" = no */
    int log_level;                /* SLOG_* */
    int heartbeat_ms;             /* interval both ways */
    int liveness;                 /* missed intervals before a worker is lost */
    size_t max_msg_bytes;         /* frame size cap (ZMQ_MAXMSGSIZE too) */
    uint64_t max_rows_per_study;
    size_t max_studies_queued;    /* studies queued or running at once */
    size_t max_rows_per_job;      /* also rows per results page */
    size_t min_rows_per_job;      /* adaptive batches never go below */
    size_t first_rows_per_job;    /* batch before a worker's speed is known */
    int job_ms;                   /* adaptive batches aim at this much work */
    int job_timeout_ms;           /* a job not answered by then is re-queued */
    int max_attempts;             /* times a row is re-queued before it fails */
    int commit_ms;                /* store: results committed at least this often */
    char analysis_hold[CONF_STR_MAX]; /* tests: each analysis, its tables built, waits until
                                     this file exists before handing them back; "" = no */
    int slow_step_ms;             /* a loop step longer than this is counted and logged */
    int status_delay_us;          /* tests: each status reply sleeps this long on the loop */
    int hwm;                      /* ZMQ send/receive high-water marks (messages) */
    int linger_ms;                /* on stop: how long unsent messages may wait */
    int max_refused_results;      /* refused results before a peer is dropped */
    int quarantine_after;         /* jobs timed out in a row before a worker is quarantined */
    int quarantine_ms;            /* how long a quarantined worker gets no jobs */
    size_t max_queued_bytes_per_client; /* unread replies before a client is dropped */
    size_t max_queued_bytes;      /* unread replies of all clients before rows are refused */
    char curve_secret_key[CONF_STR_MAX];    /* CURVE: the broker's .key file; "" = plain */
    char curve_allow_workers[CONF_STR_MAX]; /* CURVE: allowed worker public keys */
    char curve_allow_clients[CONF_STR_MAX]; /* CURVE: allowed client public keys */
    char store_group[CONF_STR_MAX]; /* group that may read the store: mode 0640; "" = 0600 */
    char model_path[4096];        /* model manifest directories DIR[:DIR...]; "" = unset */
} broker_conf;

/* Defaults: tcp://127.0.0.1:5555 and :5556, heartbeat 1000 ms x 3, 16 MiB
 * messages, 10^7 rows per study, 1000 studies queued, 20 000 rows per
 * job, adaptive batches 1..20000 aiming at 25 ms, first batch 1000, job
 * timeout 60 s, 10 attempts, commit every 100 ms, HWM 1000, linger 1000 ms,
 * 3 refused results, quarantine after 2 timeouts in a row for 60 s, log
 * level info, connection caps from the descriptor limit, the admin
 * endpoint beside the store. Can't fail. */
void broker_conf_defaults(broker_conf *c);

/* Room for any message of broker_conf_set and broker_conf_load: the
 * unknown-key message lists every key (over 500 bytes), after the file
 * and line of a configuration file. */
#define BROKER_CONF_ERRLEN 1024

/* Set one key. TS_EINVAL (bad value) or TS_ENOTFOUND (unknown key, the
 * message lists the known ones). */
int broker_conf_set(broker_conf *c, const char *key, const char *value,
                    char *err, size_t errlen);

/* Read a key = value file ('#' comments). TS_EIO if unreadable; errors
 * carry file:line. */
int broker_conf_load(broker_conf *c, const char *path, char *err, size_t errlen);

/* Cross-checks (min <= first <= max rows per job, ...). */
int broker_conf_check(const broker_conf *c, char *err, size_t errlen);

/* The default store path, never under the working directory:
 * $STATE_DIRECTORY/tsimoa.db under systemd (StateDirectory=), else
 * $XDG_STATE_HOME/tsimoa/tsimoa.db, else $HOME/.local/state/tsimoa/tsimoa.db
 * (the XDG default). Creates the directory (TS_EIO if it cannot); TS_EINVAL
 * if none of the three is an absolute path. */
int broker_conf_default_db(char *path, size_t len, char *err, size_t errlen);

#endif
