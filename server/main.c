/* main.c - `tsimoa-broker`: the experiment server's entry point. */
#include "base/err.h"
#include "model/registry.h"
#include "server/broker.h"
#include "base/cliopt.h"
#include "server/conf.h"
#include "server/slog.h"

#include <gsl/gsl_errno.h>
#include <malloc.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

static void s_usage(FILE *f)
{
    fprintf(f,
            "usage: tsimoa-broker [--config FILE] [--clients ENDPOINT] [--workers ENDPOINT]\n"
            "                     [--admin ENDPOINT] [--db PATH] [--endpoints-file PATH]\n"
            "                     [--log-level LEVEL]\n"
            "                     [--model-path DIR[:DIR...]] [--set KEY=VALUE]...\n"
            "\n"
            "Stores studies, hands their rows as jobs to workers, stores every result and\n"
            "analyses finished studies.\n"
            "\n"
            "  --config FILE          key = value settings (conf/broker.conf documents them)\n"
            "  --clients ENDPOINT     client socket (default tcp://127.0.0.1:5555;\n"
            "                         'tcp://127.0.0.1:*' picks a free port)\n"
            "  --workers ENDPOINT     worker socket (default tcp://127.0.0.1:5556)\n"
            "  --admin ENDPOINT       local administration socket, ipc://PATH, never full\n"
            "                         (default ipc://STORE.admin beside the store; none: off)\n"
            "  --db PATH              the store (default $STATE_DIRECTORY/tsimoa.db under\n"
            "                         systemd, else $XDG_STATE_HOME/tsimoa/tsimoa.db, else\n"
            "                         ~/.local/state/tsimoa/tsimoa.db)\n"
            "  --endpoints-file PATH  write clients=..., workers=... and admin=... there once\n"
            "                         bound\n"
            "  --log-level LEVEL      error, warn, info (default) or debug\n"
            "  --model-path PATH      directories of model manifests NAME.json ('model_path';\n"
            "                         default $TSIMOA_MODEL_PATH, else\n"
            "                         " TSIMOA_MODEL_DIR "); docs/MODELS.md\n"
            "  --set KEY=VALUE        any configuration key\n"
            "\n"
            "SIGTERM or SIGINT stops it cleanly: results committed, workers told to\n"
            "disconnect. Unfinished studies resume at the next start on the same store.\n"
            "SIGHUP reloads the CURVE allow-lists; peers whose key was removed are cut off.\n");
}

/* Its options: one of them as the value of another was almost surely a
 * value forgotten (base/cliopt.h). */
static const char *const s_opts[] = {"--config", "--clients", "--workers", "--admin",
                                   "--db", "--endpoints-file", "--log-level",
                                   "--model-path", "--set", "--help", "-h", "--version", NULL};

/* The exit status of --help or --version: 0 once their text is written,
 * 2 if it could not be (a full disk: it exited 0 with nothing written). */
static int s_printed(void)
{
    return cliopt_close_stdout("tsimoa-broker", 1) ? 2 : 0;
}

static int s_is_option(const char *a)
{
    return cliopt_is(a, s_opts);
}

/* Print that option argv[i] has no value it takes; 2. */
static int s_no_value(char **argv, int argc, int i, const char *what)
{
    return cliopt_no_value("tsimoa-broker", argv, argc, i, what, s_opts);
}

static void s_on_signal(int sig)
{
    if (sig == SIGHUP)
        broker_request_reload();
    else
        broker_request_stop();
}

int main(int argc, char **argv)
{
    broker_conf c;
    broker_conf_defaults(&c);
    char err[BROKER_CONF_ERRLEN];
    /* the config file first, then the overrides, whatever their order */
    const char *config = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return s_printed();
        }
        if (strcmp(argv[i], "--version") == 0) {
            printf("tsimoa-broker %s\n", TSIMOA_VERSION);
            return s_printed();
        }
        if (strcmp(argv[i], "--config") == 0) {
            if (i + 1 >= argc || s_is_option(argv[i + 1]))
                return s_no_value(argv, argc, i, "a file (e.g. --config conf/broker.conf)");
            if (config) {
                /* one file: a second would silently override the first's keys */
                fprintf(stderr, "tsimoa-broker: --config is given twice (%s, then %s): give "
                                "one file (put the keys of both in it), and --set KEY=VALUE "
                                "for what differs\n", config, argv[i + 1]);
                return 2;
            }
            config = argv[++i];
            if (broker_conf_load(&c, config, err, sizeof err)) {
                fprintf(stderr, "tsimoa-broker: %s\n", err);
                return 2;
            }
        }
    }
    static const struct {
        const char *flag, *key;
    } map[] = {{"--clients", "clients"}, {"--workers", "workers"}, {"--admin", "admin"},
               {"--db", "db"},
               {"--endpoints-file", "endpoints_file"}, {"--log-level", "log_level"},
               {"--model-path", "model_path"}};
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--config") == 0) {
            i++;
            continue;
        }
        int done = 0;
        for (size_t k = 0; k < sizeof map / sizeof map[0] && !done; k++) {
            if (strcmp(argv[i], map[k].flag) != 0)
                continue;
            if (i + 1 >= argc || s_is_option(argv[i + 1]))
                return s_no_value(argv, argc, i, "a value");
            if (broker_conf_set(&c, map[k].key, argv[++i], err, sizeof err)) {
                fprintf(stderr, "tsimoa-broker: %s: %s\n", map[k].flag, err);
                return 2;
            }
            done = 1;
        }
        if (done)
            continue;
        if (strcmp(argv[i], "--set") == 0) {
            const char *eq = i + 1 < argc ? strchr(argv[i + 1], '=') : NULL;
            if (!eq)
                return s_no_value(argv, argc, i, "KEY=VALUE (e.g. --set heartbeat_ms=500)");
            /* the value as given, however long (a copy cut it at 1023
             * bytes without a word) */
            const char *kv = argv[++i];
            char *key = strndup(kv, (size_t)(eq - kv));
            int rc = key ? broker_conf_set(&c, key, eq + 1, err, sizeof err) : TS_ENOMEM;
            free(key);
            if (rc) {
                fprintf(stderr, "tsimoa-broker: --set: %s\n", rc == TS_ENOMEM ? "out of memory" : err);
                return 2;
            }
            continue;
        }
        fprintf(stderr, "tsimoa-broker: unknown argument \"%s\" (see tsimoa-broker --help)\n",
                argv[i]);
        return 2;
    }
    if (broker_conf_check(&c, err, sizeof err)) {
        fprintf(stderr, "tsimoa-broker: %s\n", err);
        return 2;
    }
    /* GSL's default handler aborts: a numerical failure in an analysis
     * must become that study's error, not the broker's death */
    gsl_set_error_handler_off();
    /* job and result buffers of a few MB come and go all the time: keep
     * them in the heap instead of an mmap (and page faults) per message */
    mallopt(M_MMAP_THRESHOLD, 8 << 20);
    mallopt(M_TRIM_THRESHOLD, 16 << 20);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = s_on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    /* a file size limit (ulimit -f, RLIMIT_FSIZE) reached by the store: a
     * write that fails with EFBIG, its batch rolled back and the study
     * failed with the reason, as on a full disk (SIGXFSZ killed the broker
     * without a word) */
    signal(SIGXFSZ, SIG_IGN);
    /* the models of the model path, before any study is read */
    if (model_registry_load(model_path_choose(NULL, c.model_path), err, sizeof err) != TS_OK) {
        slog(SLOG_ERROR, "%s", err);
        return 1;
    }
    for (size_t i = 0; i < model_registry_nmissing(); i++)
        slog(SLOG_WARN, "the model path's %s does not exist (skipped)", model_registry_missing(i));
    for (size_t i = 0; i < model_registry_nproblems(); i++)
        slog(SLOG_WARN, "model left out: %s", model_registry_problem(i));
    /* every connection is a descriptor: take all the system allows (the
     * systemd unit sets LimitNOFILE) instead of the usual soft 1024 */
    struct rlimit rl;
    if (getrlimit(RLIMIT_NOFILE, &rl) == 0 && rl.rlim_cur < rl.rlim_max) {
        rlim_t was = rl.rlim_cur;
        rl.rlim_cur = rl.rlim_max;
        if (setrlimit(RLIMIT_NOFILE, &rl) == 0)
            slog(SLOG_INFO, "descriptors: limit raised from %llu to %llu (RLIMIT_NOFILE)",
                 (unsigned long long)was, (unsigned long long)rl.rlim_cur);
    }
    broker_t *b = broker_new(&c, err, sizeof err);
    if (!b) {
        slog(SLOG_ERROR, "%s", err);
        return 1;
    }
    int rc = broker_run(b);
    broker_destroy(&b);
    model_registry_free();
    slog(SLOG_INFO, "stopped");
    return rc == 0 ? 0 : 1;
}
