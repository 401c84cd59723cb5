/* cmd_ping.c - `tsimoa ping`: check that the broker answers, and show its
 * version, connected workers and stored studies. */
#include "client/cli_args.h"
#include "client/rpc_json.h"
#include "base/err.h"

#include <stdio.h>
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
    static const char *const flags[] = { "--json", NULL };
    int set[1] = { 0 };
    struct timespec t0, t1;
    int rc = cli_args(argc, argv, "ping", s_usage, flags, set, NULL);
    if (rc >= 0)
        return rc;
    int json = g->json || set[0];
    rpc_t *r = cli_connect("ping", g);
    if (!r)
        return TS_EXIT_USAGE;
    proto_msg req, rep;
    proto_msg_init(&req, PROTO_PING);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    rc = rpc_request(r, &req, PROTO_PONG, &rep);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (rc == TS_EXIT_OK) {
        double ms = (double)(t1.tv_sec - t0.tv_sec) * 1e3 + (double)(t1.tv_nsec - t0.tv_nsec) / 1e6;
        if (json)
            rc = rpc_json_print_pong(&rep, ms);
        else {
            printf("pong from %s: tsimoa-broker %s, %llu worker%s, %llu stud%s, %.2f ms",
                   rpc_endpoint(r), rep.version, (unsigned long long)rep.workers,
                   rep.workers == 1 ? "" : "s", (unsigned long long)rep.nstudies_total,
                   rep.nstudies_total == 1 ? "y" : "ies", ms);
            if (rep.slow_steps) /* the broker's loop held over slow_step_ms */
                printf("; %llu slow loop step%s since it started, the longest %.1f ms",
                       (unsigned long long)rep.slow_steps, rep.slow_steps == 1 ? "" : "s",
                       rep.slow_step_max_ms);
            printf("\n");
        }
    }
    proto_msg_clear(&req);
    proto_msg_clear(&rep);
    rpc_destroy(&r);
    return rc;
}
