/* cmd_results.c - `tsimoa results ID [--rows] [--csv] [--json]
 * [--columns NAME,...] [--varying]`: a study's tables (statistics,
 * footprint and reliability, ANOVA, SN and robust tables, in the report's
 * layout through core/tables.h) and, with --rows, every row with its
 * number, inputs and outputs or failure. --csv and --json --rows stream
 * (client/export.h). */
#include "client/commands.h"
#include "client/export.h"
#include "client/optview.h"
#include "client/rpc.h"
#include "client/rpc_json.h"
#include "client/rpc_watch.h"
#include "base/err.h"

#if defined(__has_include)
#if __has_include("core/tables.h")
#include "core/tables.h"
#define HAVE_TABLES 1
#endif
#endif

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void s_usage(FILE *f)
{
    fprintf(f, "usage: tsimoa [--broker ENDPOINT] results ID [--rows] [--csv|--json]\n"
               "                                       [--columns NAME,...|--varying]\n"
               "\n"
               "Prints the study's state and the tables the broker computed when it\n"
               "finished: statistics, footprint and landing-area reliability, ANOVA, SN\n"
               "and robust-design tables, in the report's layout.\n"
               "  --rows  also every row: its number, the inputs that vary between rows,\n"
               "          and its outputs or its failure\n"
               "  --csv   the rows as CSV: row, status, reason, every input (in.NAME),\n"
               "          every output (NAME), shortest round-trip numbers (each reads\n"
               "          back as the same double); implies --rows, no tables\n"
               "  --json  {\"study\": ..., \"tables\": ..., \"rows\": [...]} on stdout\n"
               "  --columns NAME,...  with --csv or --json --rows: only these columns, in\n"
               "          this order (row, status, reason, in.NAME or NAME, output names)\n"
               "  --varying  with --csv or --json --rows: only the inputs that vary\n"
               "          between rows (the rows are read twice)\n"
               "--csv and --json --rows stream the rows page by page: memory stays\n"
               "small whatever the study's size.\n"
               "Exit status 1 when the study failed or was cancelled (what it stored is\n"
               "printed all the same).\n");
}

static void s_tables_text(const cJSON *t, int state)
{
    if (!t) {
        if (state == PROTO_DONE)
            printf("(no tables: the study's analysis asked for none, or they cannot be read: "
                   "'tsimoa results ID' without --rows says which)\n");
        else if (state == PROTO_FAILED || state == PROTO_CANCELLED_STATE)
            printf("(no tables: the study did not finish)\n");
        else
            printf("(no tables: the study has not finished)\n");
        return;
    }
    /* explore / optimize answers: the Table 5.3 layout (client/optview.h) */
    if (optview_render(stdout, t) == TS_OK)
        return;
#ifdef HAVE_TABLES
    if (tables_render(t, stdout) == TS_OK)
        return;
#endif
    char *s = cJSON_Print(t);
    if (s) {
        puts(s);
        free(s);
    }
}

/* Inputs that take more than one value across the rows (NaN = NaN). */
static int s_varies(const proto_rows *r, size_t j)
{
    for (size_t i = 1; i < r->n; i++) {
        double a = r->in[j], b = r->in[i * r->nin + j];
        if (!(a == b || (isnan(a) && isnan(b))))
            return 1;
    }
    return 0;
}

static void s_rows_text(const proto_rows *r)
{
    unsigned char *show = calloc(r->nin ? r->nin : 1, 1);
    int sw = 12; /* the status column: as wide as the longest status name */
    if (!show)
        return;
    for (size_t i = 0; r->status && i < r->n; i++)
        if (r->status[i] && (int)strlen(r->status[i]) > sw)
            sw = (int)strlen(r->status[i]);
    printf("\n%zu rows\n%8s  %-*s", r->n, "row", sw, "status");
    for (size_t j = 0; j < r->nin; j++)
        if ((show[j] = (unsigned char)s_varies(r, j))) {
            char h[80];
            snprintf(h, sizeof h, "in.%.64s", r->in_names[j]);
            printf(" %13.13s", h);
        }
    for (size_t j = 0; j < r->nout; j++)
        printf(" %13.13s", r->out_names[j]);
    printf("\n");
    for (size_t i = 0; i < r->n; i++) {
        const char *st = r->status ? r->status[i] : NULL;
        printf("%8llu  %-*s", (unsigned long long)r->row[i], sw, st ? st : "ok");
        for (size_t j = 0; j < r->nin; j++)
            if (show[j])
                printf(" %13.7g", r->in[i * r->nin + j]);
        for (size_t j = 0; j < r->nout; j++) {
            double y = r->out[i * r->nout + j];
            if (isnan(y))
                printf(" %13s", "-");
            else
                printf(" %13.7g", y);
        }
        if (st && r->reason && r->reason[i] && r->reason[i][0])
            printf("  %s", r->reason[i]);
        printf("\n");
    }
    free(show);
}

int cmd_results(int argc, char **argv, const cli_global *g)
{
    const char *idtext = NULL;
    int rows = 0, csv = 0, json = g->json;
    export_opts eo = {NULL, 0};
    char err[TS_ERRLEN];
    uint64_t id;

    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--rows") == 0) {
            rows = 1;
        } else if (strcmp(argv[i], "--csv") == 0) {
            csv = rows = 1;
        } else if (strcmp(argv[i], "--json") == 0) {
            json = 1;
        } else if (strcmp(argv[i], "--columns") == 0) {
            if (i + 1 >= argc || !argv[i + 1][0]) {
                fprintf(stderr, "tsimoa results: --columns needs NAME,NAME,... (see --help)\n");
                return TS_EXIT_USAGE;
            }
            eo.columns = argv[++i];
        } else if (strcmp(argv[i], "--varying") == 0) {
            eo.varying = 1;
        } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return TS_EXIT_OK;
        } else if (argv[i][0] == '-' || idtext) {
            fprintf(stderr, "tsimoa results: unexpected argument '%s' (try 'tsimoa results --help')\n",
                    argv[i]);
            return TS_EXIT_USAGE;
        } else {
            idtext = argv[i];
        }
    }
    if (!idtext) {
        fprintf(stderr, "tsimoa results: give a study id (see 'tsimoa list')\n");
        return TS_EXIT_USAGE;
    }
    if (csv && json) {
        fprintf(stderr, "tsimoa results: --csv or --json, not both\n");
        return TS_EXIT_USAGE;
    }
    if ((eo.columns || eo.varying) && !csv && !(json && rows)) {
        fprintf(stderr, "tsimoa results: --columns and --varying go with --csv or --json --rows\n");
        return TS_EXIT_USAGE;
    }
    if (eo.columns && eo.varying) {
        fprintf(stderr, "tsimoa results: --columns or --varying, not both\n");
        return TS_EXIT_USAGE;
    }
    int rc = rpc_parse_id("results", idtext, &id);
    if (rc != TS_EXIT_OK)
        return rc;
    rpc_t *r = rpc_new(g->broker, g->timeout_ms, err, sizeof err);
    if (!r) {
        fprintf(stderr, "tsimoa results: %s\n", err);
        return TS_EXIT_USAGE;
    }
    if (csv || (json && rows)) {
        rc = csv ? export_csv(r, id, &eo, stdout) : export_json(r, id, &eo, stdout);
        rpc_destroy(&r);
        return rc;
    }
    proto_msg res;
    rc = rpc_results(r, id, rows, &res);
    rpc_destroy(&r);
    if (rc == TS_EXIT_OK) {
        if (json) {
            cJSON *o = cJSON_CreateObject();
            if (o) {
                cJSON_AddItemToObject(o, "study", rpc_json_study(&res.info));
                cJSON_AddItemToObject(o, "tables", res.tables ? cJSON_Duplicate(res.tables, 1)
                                                              : cJSON_CreateNull());
            }
            rc = rpc_json_print(o);
        } else {
            char line[1024];
            rpc_format_state(&res.info, line, sizeof line);
            printf("%s\n\n", line);
            s_tables_text(res.tables, (int)res.info.state);
            if (rows)
                s_rows_text(&res.rows);
        }
        if (rc == TS_EXIT_OK &&
            (res.info.state == PROTO_FAILED || res.info.state == PROTO_CANCELLED_STATE))
            rc = TS_EXIT_FAIL;
    }
    proto_msg_clear(&res);
    return rc;
}
