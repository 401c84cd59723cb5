/* cmd_list.c - `tsimoa list`: every study the broker knows, one line each. */
#include "client/cli_args.h"
#include "client/rpc_json.h"
#include "base/err.h"

#include <stdio.h>
#include <string.h>

static void s_usage(FILE *f)
{
    fprintf(f, "usage: tsimoa [--broker ENDPOINT] list [--json]\n"
               "\n"
               "Lists the studies in the broker's store: id, state, rows done/total\n"
               "(a parent study: children=N, its child studies), failed rows, kind,\n"
               "model and name.\n");
}

int cmd_list(int argc, char **argv, const cli_global *g)
{
    static const char *const flags[] = { "--json", NULL };
    int set[1] = { 0 };
    int rc = cli_args(argc, argv, "list", s_usage, flags, set, NULL);
    if (rc >= 0)
        return rc;
    int json = g->json || set[0];
    rpc_t *r = cli_connect("list", g);
    if (!r)
        return TS_EXIT_USAGE;
    proto_msg req, rep;
    proto_msg_init(&req, PROTO_LIST);
    rc = rpc_request(r, &req, PROTO_STUDIES, &rep);
    if (rc == TS_EXIT_OK && json) {
        cJSON *a = cJSON_CreateArray();
        for (size_t i = 0; a && i < rep.nstudies; i++)
            cJSON_AddItemToArray(a, rpc_json_study(&rep.studies[i]));
        rc = rpc_json_print(a);
    } else if (rc == TS_EXIT_OK) {
        /* the kind and model columns as wide as their longest entry
         * (campaign, lifesat_edl, a model of the model path) */
        int wk = 7, wm = 7;
        for (size_t i = 0; i < rep.nstudies; i++) {
            int lk = (int)strlen(rep.studies[i].kind), lm = (int)strlen(rep.studies[i].model);
            wk = lk > wk ? lk : wk;
            wm = lm > wm ? lm : wm;
        }
        printf("%6s  %-9s  %17s  %6s  %-*s  %-*s  %s\n", "id", "state", "rows done/total",
               "failed", wk, "kind", wm, "model", "name");
        for (size_t i = 0; i < rep.nstudies; i++) {
            const proto_study *s = &rep.studies[i];
            char rows[48];
            /* a parent study's rows are its children's: say how many, in
             * one word, so the columns after it stay where they are */
            if (s->children > 0 && s->rows_total == 0 && s->rows_done == 0)
                snprintf(rows, sizeof rows, "children=%llu", (unsigned long long)s->children);
            else
                snprintf(rows, sizeof rows, "%llu/%llu", (unsigned long long)s->rows_done,
                         (unsigned long long)s->rows_total);
            printf("%6llu  %-9s  %17s  %6llu  %-*s  %-*s  %s\n", (unsigned long long)s->id,
                   proto_state_name(s->state), rows, (unsigned long long)s->rows_failed, wk,
                   s->kind, wm, s->model, s->name);
        }
        if (rep.nstudies == 0)
            printf("(no studies yet: tsimoa submit conf/studies/FILE.json)\n");
    }
    proto_msg_clear(&req);
    proto_msg_clear(&rep);
    rpc_destroy(&r);
    return rc;
}
