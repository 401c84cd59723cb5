/* main.c - `tsimoa-worker`: a worker host. Reads the configuration, then
 * forks N children (before any ZeroMQ context exists) that take jobs from
 * the broker, fly their rows and send the results back; the parent
 * supervises them (worker/supervisor.h, worker/worker.h). */
#include "base/cliopt.h"
#include "base/err.h"
#include "proto/curve.h"
#include "proto/proto.h"
#include "num/heap.h"
#include "model/registry.h"
#include "worker/supervisor.h"
#include "worker/worker.h"
#include "worker/worker_conf.h"

#include <gsl/gsl_errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void s_usage(FILE *f)
{
    fprintf(f,
            "usage: tsimoa-worker [--broker tcp://HOST:PORT] [-n N] [--config FILE]\n"
            "                     [--model-path DIR[:DIR...]] [--set KEY=VALUE]...\n"
            "                     [--help] [--version]\n"
            "\n"
            "Forks N children that take jobs from the broker, fly their rows and send the\n"
            "results back. The parent restarts a child that dies; SIGTERM or SIGINT lets\n"
            "every child finish its current job and exit.\n"
            "\n"
            "  --broker ENDPOINT  the broker's worker endpoint (default tcp://127.0.0.1:5556,\n"
            "                     or 'broker' in the configuration)\n"
            "  -n N               number of children (default 1, or 'children')\n"
            "  --config FILE      key = value settings (see conf/worker.conf)\n"
            "  --model-path P     directories of model manifests NAME.json (default\n"
            "                     'model_path', else $TSIMOA_MODEL_PATH, else\n"
            "                     " TSIMOA_MODEL_DIR "); see docs/MODELS.md\n"
            "  --set KEY=VALUE    override one setting, e.g. --set heartbeat_ms=1000\n"
            "  -v, -q             more or less logging\n"
            "\n"
            "Settings: broker, children, capacity, max_rows, heartbeat_ms, liveness,\n"
            "reconnect_min_ms, reconnect_max_ms, restart_max, restart_window_s,\n"
            "stop_timeout_s, nice, row_delay_us, max_msg_bytes, log_level,\n"
            "curve_secret_key, curve_broker_key, model_path. See tsimoa-worker(8).\n");
}

/* Its options: one of them as the value of another was almost surely a
 * value forgotten (base/cliopt.h). */
static const char *const s_opts[] = {"--broker", "-n", "--config", "--model-path", "--set",
                                   "-v", "-q", "--help", "-h", "--version", NULL};

/* The exit status of --help or --version: 0 once their text is written,
 * 2 if it could not be (a full disk: it exited 0 with nothing written). */
static int s_printed(void)
{
    return cliopt_close_stdout("tsimoa-worker", 1) ? 2 : 0;
}

static int s_is_option(const char *a)
{
    return cliopt_is(a, s_opts);
}

/* Print that option argv[i] has no value it takes; 2. */
static int s_no_value(char **argv, int argc, int i, const char *what)
{
    return cliopt_no_value("tsimoa-worker", argv, argc, i, what, s_opts);
}

int main(int argc, char **argv)
{
    worker_conf conf;
    char err[TS_ERRLEN];
    const char *config = NULL, *model_path = NULL;
    int verbose = 0;

    /* a GSL failure must come back as a code, never abort a worker */
    gsl_set_error_handler_off();
    /* job and result buffers of megabytes come and go per job: keep them
     * in the heap, not an mmap and its page faults per job (num/heap.h);
     * set before the children are forked, which inherit it */
    heap_keep_large();
    worker_conf_defaults(&conf);
    /* first pass: --help, --version, --config (the file comes before the
     * other options, whatever their order) */
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return s_printed();
        }
        if (strcmp(argv[i], "--version") == 0) {
            printf("tsimoa-worker %s\n", TSIMOA_VERSION);
            return s_printed();
        }
        if (strcmp(argv[i], "--config") == 0) {
            if (i + 1 >= argc || s_is_option(argv[i + 1]))
                return s_no_value(argv, argc, i, "a file (e.g. --config conf/worker.conf)");
            if (config) {
                /* one file: the second was read and the first silently ignored */
                fprintf(stderr, "tsimoa-worker: --config is given twice (%s, then %s): give "
                                "one file (put the keys of both in it), and --set KEY=VALUE "
                                "for what differs\n", config, argv[i + 1]);
                return 2;
            }
            config = argv[++i];
        }
    }
    if (config && worker_conf_load(&conf, config, err, sizeof err) != TS_OK) {
        fprintf(stderr, "tsimoa-worker: %s\n", err);
        return 2;
    }
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int rc = TS_OK;
        /* a refused value's message starts with its option (it named
         * only the key: 'children takes ...' for -n 0) */
        if (strcmp(a, "--config") == 0) {
            i++;
        } else if (strcmp(a, "--broker") == 0 || strcmp(a, "-n") == 0) {
            if (i + 1 >= argc || s_is_option(argv[i + 1]))
                return s_no_value(argv, argc, i, "a value");
            rc = worker_conf_set(&conf, a[1] == 'n' ? "children" : "broker", argv[++i], err,
                                 sizeof err);
        } else if (strcmp(a, "--model-path") == 0) {
            if (i + 1 >= argc || s_is_option(argv[i + 1]))
                return s_no_value(argv, argc, i, "DIR[:DIR...] (e.g. --model-path conf/models)");
            model_path = argv[++i];
        } else if (strcmp(a, "--set") == 0) {
            /* the value as given, however long (one of 512 bytes or more
             * was refused as not KEY=VALUE) */
            const char *eq = i + 1 < argc ? strchr(argv[i + 1], '=') : NULL;
            if (!eq)
                return s_no_value(argv, argc, i, "KEY=VALUE (e.g. --set liveness=3)");
            const char *kv = argv[++i];
            char *key = strndup(kv, (size_t)(eq - kv));
            rc = key ? worker_conf_set(&conf, key, eq + 1, err, sizeof err)
                     : ts_err(err, sizeof err, TS_ENOMEM, "out of memory");
            free(key);
        } else if (strcmp(a, "-v") == 0) {
            verbose++;
        } else if (strcmp(a, "-q") == 0) {
            verbose--;
        } else {
            fprintf(stderr, "tsimoa-worker: unknown option '%s' (try 'tsimoa-worker --help')\n", a);
            return 2;
        }
        if (rc != TS_OK) {
            fprintf(stderr, "tsimoa-worker: %s: %s\n", a, err);
            return 2;
        }
    }
    conf.log_level += verbose;
    if (conf.log_level < 0)
        conf.log_level = 0;
    if (conf.log_level > 3)
        conf.log_level = 3;
    if (worker_conf_check(&conf, err, sizeof err) != TS_OK) {
        fprintf(stderr, "tsimoa-worker: %s\n", err);
        return 2;
    }
    /* the key files now, before any child: an unusable key would fail
     * every child the same way, restart after restart */
    if (curve_setup_client_files(NULL, conf.curve_secret_key, conf.curve_broker_key, err,
                                 sizeof err) != TS_OK) {
        fprintf(stderr, "tsimoa-worker: CURVE: %s\n", err);
        return 2;
    }
    /* the models: loaded once, before the children are forked (a
     * plug-in is loaded here, a lines program is started by each child) */
    if (model_registry_load(model_path_choose(model_path, conf.model_path), err, sizeof err) != TS_OK) {
        fprintf(stderr, "tsimoa-worker: %s\n", err);
        return 1;
    }
    for (size_t i = 0; i < model_registry_nmissing(); i++)
        fprintf(stderr, "tsimoa-worker: warning: the model path's %s does not exist (skipped)\n",
                model_registry_missing(i));
    for (size_t i = 0; i < model_registry_nproblems(); i++)
        fprintf(stderr, "tsimoa-worker: warning: model left out: %s\n", model_registry_problem(i));
    if (model_count() > PROTO_MAX_MODELS) {
        /* ready announces the first PROTO_MAX_MODELS: studies of the
         * others would wait for a worker that never comes */
        fprintf(stderr, "tsimoa-worker: warning: %zu models, but a worker announces at most %d "
                "(the protocol's limit, the built-ins included): this host will not fly",
                model_count(), PROTO_MAX_MODELS);
        for (size_t i = PROTO_MAX_MODELS; i < model_count() && i < PROTO_MAX_MODELS + 8; i++)
            fprintf(stderr, " %s", model_at(i)->name);
        if (model_count() > PROTO_MAX_MODELS + 8)
            fprintf(stderr, " ... (%zu in all)", model_count() - PROTO_MAX_MODELS);
        fprintf(stderr, "; give it a model path with only the models it should fly (hosts may "
                "fly different models)\n");
    }
    if (conf.log_level >= 2) {
        fprintf(stderr, "tsimoa-worker: models:");
        for (size_t i = 0; i < model_count(); i++)
            fprintf(stderr, " %s", model_at(i)->name);
        fprintf(stderr, "\n");
    }
    supervisor_opts so = {
        .children = conf.children,
        .restart_max = conf.restart_max,
        .restart_window_s = conf.restart_window_s,
        .stop_timeout_s = conf.stop_timeout_s,
        .log_level = conf.log_level,
    };
    int rc = supervisor_run(&so, worker_child_main, &conf, err, sizeof err);
    model_registry_free();
    if (rc < 0) {
        fprintf(stderr, "tsimoa-worker: %s\n", err);
        return 1;
    }
    return rc;
}
