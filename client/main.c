/* main.c - `tsimoa`: the client of the experiment server and the local
 * commands (fly, design, samples, analyze). Dispatches to client/cmd_*.c. */
#include "client/cli_args.h"
#include "client/commands.h"
#include "client/rpc.h"

#include "base/cliopt.h"
#include "base/err.h"
#include "model/registry.h"

#include <gsl/gsl_errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const char *name;
    int (*fn)(int, char **, const cli_global *);
    const char *summary;
    int models; /* reads the model path */
} s_command;

static const s_command s_commands[] = {
    { "fly", cmd_fly, "fly one trajectory locally and print landing and peak loads", 1 },
    { "design", cmd_design, "list orthogonal arrays, print one, or print a study's rows", 1 },
    { "samples", cmd_samples, "Monte Carlo sample size from confidence and reliability", 0 },
    { "analyze", cmd_analyze, "statistics, ANOVA, SN and response tables of a CSV", 0 },
    { "submit", cmd_submit, "submit a study file to the broker (--wait to follow it)", 1 },
    { "status", cmd_status, "a study's state and progress (--watch to follow it)", 0 },
    { "list", cmd_list, "the studies the broker knows", 0 },
    { "results", cmd_results, "a study's tables (--rows, --csv, --json)", 0 },
    { "export", cmd_export, "a study's rows into an SQLite file (--sqlite FILE)", 0 },
    { "cancel", cmd_cancel, "cancel a study", 0 },
    { "analyze-study", cmd_analyze_study, "tables of an ended study from its stored rows", 0 },
    { "delete", cmd_delete, "delete an ended study with its rows (and children)", 0 },
    { "ping", cmd_ping, "check that the broker answers", 0 },
    { "plot", cmd_plot, "draw footprint, scatter, histogram, main effects, contour or convergence plots", 0 },
    { "keygen", cmd_keygen, "write a CurveZMQ key pair for the broker, a worker or a client", 0 },
    { "models", cmd_models, "the models this host can fly (built-in and on the model path)", 1 },
};
#define NCOMMANDS (sizeof s_commands / sizeof s_commands[0])

static void s_usage(FILE *f)
{
    fprintf(f,
            "usage: tsimoa [--broker ENDPOINT] [--timeout MS] COMMAND [ARGS...]\n"
            "\n"
            "Dispersion studies of a simulation (the built-in LifeSat entry trajectory\n"
            "of NASA CR-4542, or your own model) on a broker and workers, and the same\n"
            "designs and analyses locally.\n"
            "\n"
            "commands:\n");
    for (size_t i = 0; i < NCOMMANDS; i++)
        fprintf(f, "  %-13s %s\n", s_commands[i].name, s_commands[i].summary);
    fprintf(f,
            "\n"
            "global options:\n"
            "  --broker ENDPOINT  the broker's client endpoint (default $TSIMOA_BROKER\n"
            "                     or tcp://127.0.0.1:5555)\n"
            "  --timeout MS       how long to wait for the broker (default 5000)\n"
            "  --model-path P     directories of model manifests, DIR[:DIR...] (default\n"
            "                     $TSIMOA_MODEL_PATH, else " TSIMOA_MODEL_DIR ");\n"
            "                     for fly, design, submit and models; docs/MODELS.md\n"
            "  --help, --version\n"
            "\n"
            "'tsimoa COMMAND --help' describes a command. Exit status: 0 ok, 1 the\n"
            "answer is no (a study failed), 2 bad arguments or input, 3 the broker\n"
            "did not answer, 4 the broker answered with an error.\n");
}

/* Close stdout after rc's output: a write that failed (a full disk) is
 * exit 2 unless the command already said what went wrong. A write that
 * failed earlier leaves fclose nothing to flush: the stream's error flag
 * says it. */
static int s_finish(int rc)
{
    /* the command said what went wrong already unless rc is 0 or 1 */
    int said = rc != TS_EXIT_OK && rc != TS_EXIT_FAIL;
    if (cliopt_close_stdout("tsimoa", !said) != 0)
        return said ? rc : TS_EXIT_USAGE;
    return rc;
}

int main(int argc, char **argv)
{
    cli_global g = { .broker = getenv("TSIMOA_BROKER"), .timeout_ms = RPC_DEFAULT_TIMEOUT_MS,
                     .json = 0 };
    int i = 1;
    int rc;

    /* a GSL failure in a local analysis must come back as a code, never
     * abort the client */
    gsl_set_error_handler_off();
    if (!g.broker || !*g.broker)
        g.broker = "tcp://127.0.0.1:5555";
    /* --model-path P, before the command or after it: taken out here */
    const char *model_path = NULL;
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "--model-path") != 0)
            continue;
        if (k + 1 >= argc) {
            fprintf(stderr, "tsimoa: --model-path takes DIR[:DIR...] (e.g. --model-path conf/models)\n");
            return TS_EXIT_USAGE;
        }
        model_path = argv[k + 1];
        memmove(argv + k, argv + k + 2, (size_t)(argc - k - 1) * sizeof *argv);
        argc -= 2;
        k--;
    }
    for (; i < argc && argv[i][0] == '-'; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return s_finish(TS_EXIT_OK);
        } else if (strcmp(argv[i], "--version") == 0) {
            printf("tsimoa %s\n", TSIMOA_VERSION);
            return s_finish(TS_EXIT_OK);
        } else if (strcmp(argv[i], "--broker") == 0 && i + 1 < argc) {
            g.broker = argv[++i];
        } else if (strcmp(argv[i], "--timeout") == 0 && i + 1 < argc) {
            char *end;
            long ms = strtol(argv[++i], &end, 10);
            if (*end || end == argv[i] || cli_spaced(argv[i]) || ms <= 0 || ms > 3600000) {
                fprintf(stderr, "tsimoa: --timeout takes milliseconds, 1 to 3600000 (got '%s')\n",
                        argv[i]);
                return TS_EXIT_USAGE;
            }
            g.timeout_ms = (int)ms;
        } else if (strcmp(argv[i], "--json") == 0) {
            g.json = 1;
        } else if (strcmp(argv[i], "--broker") == 0 || strcmp(argv[i], "--timeout") == 0) {
            fprintf(stderr, "tsimoa: %s needs a value (e.g. %s), then the command\n", argv[i],
                    argv[i][2] == 'b' ? "--broker tcp://127.0.0.1:5555" : "--timeout 5000");
            return TS_EXIT_USAGE;
        } else {
            fprintf(stderr, "tsimoa: unknown option '%s' (try 'tsimoa --help')\n", argv[i]);
            return TS_EXIT_USAGE;
        }
    }
    if (i >= argc) {
        s_usage(stderr);
        return TS_EXIT_USAGE;
    }
    for (size_t c = 0; c < NCOMMANDS; c++) {
        if (strcmp(argv[i], s_commands[c].name) == 0) {
            if (s_commands[c].models) {
                char err[TS_ERRLEN];
                if (model_registry_load(model_path_choose(model_path, NULL), err, sizeof err) != TS_OK) {
                    fprintf(stderr, "tsimoa: %s\n", err);
                    return TS_EXIT_FAIL;
                }
                /* 'models' shows the problems itself */
                for (size_t k = 0; s_commands[c].fn != cmd_models && k < model_registry_nproblems(); k++)
                    fprintf(stderr, "tsimoa: warning: model left out: %s\n", model_registry_problem(k));
            }
            rc = s_commands[c].fn(argc - i, argv + i, &g);
            model_registry_free();
            return s_finish(rc);
        }
    }
    fprintf(stderr, "tsimoa: unknown command '%s' (try 'tsimoa --help' for the list)\n", argv[i]);
    return TS_EXIT_USAGE;
}
