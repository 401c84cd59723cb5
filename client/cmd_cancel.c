/* cmd_cancel.c - `tsimoa cancel ID`: stop a queued or running study; rows
 * already stored stay stored. */
#include "client/commands.h"
#include "client/rpc.h"
#include "client/rpc_json.h"
#include "client/rpc_watch.h"
#include "core/err.h"

#include <stdio.h>
#include <string.h>

static void s_usage(FILE *f)
{
    fprintf(f, "usage: tsimoa [--broker ENDPOINT] cancel ID [--json]\n"
               "\n"
               "Cancels a queued or running study and prints its state afterwards. Rows\n"
               "already stored stay stored. An id the broker has never seen: exit 1.\n");
}

int cmd_cancel(int argc, char **argv, const cli_global *g)
{
    const char *idtext = NULL;
    int json = g->json;
    char err[TS_ERRLEN];
    uint64_t id;

    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--json") == 0) {
            json = 1;
        } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return TS_EXIT_OK;
        } else if (argv[i][0] == '-' || idtext) {
            fprintf(stderr, "tsimoa cancel: unexpected argument '%s' (try 'tsimoa cancel --help')\n",
                    argv[i]);
            return TS_EXIT_USAGE;
        } else {
            idtext = argv[i];
        }
    }
    if (!idtext) {
        fprintf(stderr, "tsimoa cancel: give a study id (see 'tsimoa list')\n");
        return TS_EXIT_USAGE;
    }
    int rc = rpc_parse_id("cancel", idtext, &id);
    if (rc != TS_EXIT_OK)
        return rc;
    rpc_t *r = rpc_new(g->broker, g->timeout_ms, err, sizeof err);
    if (!r) {
        fprintf(stderr, "tsimoa cancel: %s\n", err);
        return TS_EXIT_USAGE;
    }
    proto_msg req, rep;
    proto_msg_init(&req, PROTO_CANCEL);
    req.study = id;
    rc = rpc_request(r, &req, PROTO_CANCELLED, &rep);
    if (rc == TS_EXIT_OK) {
        if (json) {
            rc = rpc_json_print(rpc_json_study(&rep.info));
        } else {
            char line[1024];
            rpc_format_state(&rep.info, line, sizeof line);
            puts(line);
        }
    }
    proto_msg_clear(&req);
    proto_msg_clear(&rep);
    rpc_destroy(&r);
    return rc;
}
