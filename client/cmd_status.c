/* cmd_status.c - `tsimoa status ID [--watch]`: a study's state and
 * progress (rows done / failed / total, rate, elapsed, ETA); --watch
 * follows it until it ends. */
#include "client/cli_args.h"
#include "client/rpc_json.h"
#include "client/rpc_watch.h"
#include "base/err.h"

#include <stdio.h>

static void s_usage(FILE *f)
{
    fprintf(f, "usage: tsimoa [--broker ENDPOINT] status ID [--watch] [--json]\n"
               "\n"
               "Prints the study's state (queued, running, done, failed, cancelled), rows\n"
               "done, failed and total, rows/s, elapsed time and ETA. --watch follows it\n"
               "until it ends (a progress bar on a terminal, plain lines otherwise, JSON\n"
               "lines with --json) and exits 0 if it is done, 1 if it failed or was\n"
               "cancelled. Without --watch: exit 0 while the study is queued, running or\n"
               "done, 1 if it failed or was cancelled (the state is printed either way).\n"
               "An id the broker has never seen: 'the broker has no study ID' on stderr\n"
               "(with --json and without --watch, also {\"id\", \"state\": \"unknown\"}), exit 1.\n");
}

int cmd_status(int argc, char **argv, const cli_global *g)
{
    static const char *const flags[] = { "--watch", "--json", NULL };
    int set[2] = { 0, 0 };
    const char *idtext = NULL;
    uint64_t id;
    int rc = cli_args(argc, argv, "status", s_usage, flags, set, &idtext);
    if (rc >= 0)
        return rc;
    int watch = set[0], json = g->json || set[1];
    if ((rc = rpc_parse_id("status", idtext, &id)) != TS_EXIT_OK)
        return rc;
    rpc_t *r = cli_connect("status", g);
    if (!r)
        return TS_EXIT_USAGE;
    if (watch) {
        rc = rpc_watch(r, id, json, NULL);
    } else {
        proto_msg req, rep;
        proto_msg_init(&req, PROTO_STATUS);
        req.study = id;
        rc = rpc_request(r, &req, PROTO_STATE, &rep);
        if (rc == TS_EXIT_OK) {
            rc = cli_print_study(&rep.info, json);
            /* the answer is no: the study will never be done */
            if (rc == TS_EXIT_OK &&
                (rep.info.state == PROTO_FAILED || rep.info.state == PROTO_CANCELLED_STATE))
                rc = TS_EXIT_FAIL;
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
