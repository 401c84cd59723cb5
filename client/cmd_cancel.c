/* cmd_cancel.c - `tsimoa cancel ID`: stop a queued or running study; rows
 * already stored stay stored. Exit 0 when the study is cancelled
 * afterwards (by this request or an earlier one), 1 when it had already
 * ended done or failed: there was nothing to cancel. */
#include "client/cli_args.h"
#include "base/err.h"

#include <inttypes.h>
#include <stdio.h>

static void s_usage(FILE *f)
{
    fprintf(f, "usage: tsimoa [--broker ENDPOINT] cancel ID [--json]\n"
               "\n"
               "Cancels a queued or running study and prints its state afterwards. Rows\n"
               "already stored stay stored. Exit 0 when the study is cancelled (now or\n"
               "before); 1 when it had already ended done or failed (nothing to cancel: its\n"
               "state is printed, the reason on stderr) and for an id the broker has never\n"
               "seen.\n");
}

int cmd_cancel(int argc, char **argv, const cli_global *g)
{
    static const char *const flags[] = { "--json", NULL };
    int set[1] = { 0 };
    const char *idtext = NULL;
    uint64_t id;
    int rc = cli_args(argc, argv, "cancel", s_usage, flags, set, &idtext);
    if (rc >= 0)
        return rc;
    if ((rc = rpc_parse_id("cancel", idtext, &id)) != TS_EXIT_OK)
        return rc;
    rpc_t *r = cli_connect("cancel", g);
    if (!r)
        return TS_EXIT_USAGE;
    proto_msg req, rep;
    proto_msg_init(&req, PROTO_CANCEL);
    req.study = id;
    rc = rpc_request(r, &req, PROTO_CANCELLED, &rep);
    if (rc == TS_EXIT_OK)
        rc = cli_print_study(&rep.info, g->json || set[0]);
    if (rc == TS_EXIT_OK && (rep.info.state == PROTO_DONE || rep.info.state == PROTO_FAILED)) {
        fprintf(stderr,
                "tsimoa cancel: study %" PRIu64 " had already ended (%s): nothing to cancel\n", id,
                proto_state_name(rep.info.state));
        rc = TS_EXIT_FAIL;
    }
    proto_msg_clear(&req);
    proto_msg_clear(&rep);
    rpc_destroy(&r);
    return rc;
}
