/* cmd_ping.c - `tsimoa ping`: check that the broker answers, and show its
 * version, connected workers and stored studies. */
#include "client/commands.h"
#include "client/rpc.h"
#include "client/rpc_json.h"
#include "core/err.h"

#include <stdio.h>
#include <string.h>
#include <time.h>

static void s_usage(FILE *f)
{
    fprintf(f, "usage: tsimoa [--broker ENDPOINT] ping [--json]\n"
               "\n"
               "Asks the broker for a pong: its version, connected workers and stored\n"
               "studies, and the round-trip time. Exit 3 if it does not answer in time.\n");
}

int cmd_ping(int argc, char **argv, const cli_global *g)
{
    int json = g->json;
    char err[TS_ERRLEN];
    struct timespec t0, t1;

    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--json") == 0) {
            json = 1;
        } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return TS_EXIT_OK;
        } else {
            fprintf(stderr, "tsimoa ping: unknown argument '%s' (try 'tsimoa ping --help')\n",
                    argv[i]);
            return TS_EXIT_USAGE;
        }
    }
    rpc_t *r = rpc_new(g->broker, g->timeout_ms, err, sizeof err);
    if (!r) {
        fprintf(stderr, "tsimoa ping: %s\n", err);
        return TS_EXIT_USAGE;
    }
    proto_msg req, rep;
    proto_msg_init(&req, PROTO_PING);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int rc = rpc_request(r, &req, PROTO_PONG, &rep);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (rc == TS_EXIT_OK) {
        double ms = (double)(t1.tv_sec - t0.tv_sec) * 1e3 + (double)(t1.tv_nsec - t0.tv_nsec) / 1e6;
        if (json)
            rc = rpc_json_print_pong(&rep, ms);
        else
            printf("pong from %s: tsimoa-broker %s, %llu worker%s, %llu stud%s, %.2f ms\n",
                   rpc_endpoint(r), rep.version, (unsigned long long)rep.workers,
                   rep.workers == 1 ? "" : "s", (unsigned long long)rep.nstudies_total,
                   rep.nstudies_total == 1 ? "y" : "ies", ms);
    }
    proto_msg_clear(&req);
    proto_msg_clear(&rep);
    rpc_destroy(&r);
    return rc;
}
