/* cmd_status.c - `tsimoa status ID [--watch]`: a study's state and
 * progress (rows done / failed / total, rate, elapsed, ETA); --watch
 * follows it until it ends. */
#include "client/commands.h"
#include "client/rpc.h"
#include "client/rpc_json.h"
#include "client/rpc_watch.h"
#include "core/err.h"

#include <stdio.h>
#include <string.h>

static void s_usage(FILE *f)
{
    fprintf(f, "usage: tsimoa [--broker ENDPOINT] status ID [--watch] [--json]\n"
               "\n"
               "Prints the study's state (queued, running, done, failed, cancelled), rows\n"
               "done, failed and total, rows/s, elapsed time and ETA. --watch follows it\n"
               "until it ends (a progress bar on a terminal, plain lines otherwise, JSON\n"
               "lines with --json) and exits 0 if it is done, 1 if it failed or was\n"
               "cancelled. An id the broker has never seen: 'unknown', exit 1.\n");
}

int cmd_status(int argc, char **argv, const cli_global *g)
{
    const char *idtext = NULL;
    int watch = 0, json = g->json;
    char err[TS_ERRLEN];
    uint64_t id;

    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--watch") == 0) {
            watch = 1;
        } else if (strcmp(argv[i], "--json") == 0) {
            json = 1;
        } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return TS_EXIT_OK;
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "tsimoa status: unknown option '%s' (try 'tsimoa status --help')\n",
                    argv[i]);
            return TS_EXIT_USAGE;
        } else if (!idtext) {
            idtext = argv[i];
        } else {
            fprintf(stderr, "tsimoa status: one study id at a time\n");
            return TS_EXIT_USAGE;
        }
    }
    if (!idtext) {
        fprintf(stderr, "tsimoa status: give a study id (see 'tsimoa list')\n");
        return TS_EXIT_USAGE;
    }
    int rc = rpc_parse_id("status", idtext, &id);
    if (rc != TS_EXIT_OK)
        return rc;
    rpc_t *r = rpc_new(g->broker, g->timeout_ms, err, sizeof err);
    if (!r) {
        fprintf(stderr, "tsimoa status: %s\n", err);
        return TS_EXIT_USAGE;
    }
    if (watch) {
        rc = rpc_watch(r, id, json, NULL);
    } else {
        proto_msg req, rep;
        proto_msg_init(&req, PROTO_STATUS);
        req.study = id;
        rc = rpc_request(r, &req, PROTO_STATE, &rep);
        if (rc == TS_EXIT_OK) {
            if (json) {
                rc = rpc_json_print(rpc_json_study(&rep.info));
            } else {
                char line[1024];
                rpc_format_state(&rep.info, line, sizeof line);
                puts(line);
            }
        } else if (rc == TS_EXIT_FAIL && rep.type == PROTO_UNKNOWN && json) {
            cJSON *o = cJSON_CreateObject();
            if (o) {
                cJSON_AddStringToObject(o, "id", idtext);
                cJSON_AddStringToObject(o, "state", "unknown");
            }
            rpc_json_print(o);
        }
        proto_msg_clear(&req);
        proto_msg_clear(&rep);
    }
    rpc_destroy(&r);
    return rc;
}
