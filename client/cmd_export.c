/* cmd_export.c - `tsimoa export ID --sqlite FILE [--columns NAME,...]
 * [--varying]`: a study's rows (and a composite study's children) into an
 * SQLite file, one table per study (client/export_sqlite.c). */
#include "client/commands.h"
#include "client/export.h"
#include "client/rpc.h"

#include <stdio.h>
#include <string.h>

static void s_usage(FILE *f)
{
    fprintf(f, "usage: tsimoa [--broker ENDPOINT] export ID --sqlite FILE\n"
               "                                      [--columns NAME,...|--varying]\n"
               "\n"
               "Writes the study's rows into the SQLite file FILE (created if missing):\n"
               "a table study_ID with row (INTEGER PRIMARY KEY), status, reason, a REAL\n"
               "column \"in.NAME\" per input and NAME per output, the names of\n"
               "'results --csv' (NaN as NULL; quote the inputs in SQL: SELECT \"in.mass\"\n"
               "FROM study_7), and a line\n"
               "in the table studies (state, counts, the analysis tables as JSON). A\n"
               "composite study's children are written too, a table each. Exporting a\n"
               "study again replaces its table; a failed export leaves FILE as it was.\n"
               "FILE '-' is refused: SQLite cannot write to standard output (./- names a\n"
               "file called '-').\n"
               "  --columns NAME,...  only these columns (as in 'results --csv'; row is\n"
               "          always kept: it indexes the table)\n"
               "  --varying  only the inputs that vary between rows\n"
               "No Parquet: convert the SQLite file (tsimoa(1), export).\n");
}

/* --parquet: refused, with the two commands that make the file */
static void s_no_parquet(const char *idtext, const char *file)
{
    const char *id = idtext && strspn(idtext, "0123456789") == strlen(idtext) && *idtext ? idtext : "ID";
    if (!file || file[0] == '-' || strpbrk(file, "'\"\\"))
        file = "rows.parquet";
    fprintf(stderr,
            "tsimoa export: --parquet is not available: tsimoa has no Parquet writer (Debian\n"
            "packages none). Export to SQLite and convert, for instance with pandas where\n"
            "pyarrow is installed:\n"
            "  tsimoa export %s --sqlite study_%s.db\n"
            "  python3 -c 'import pandas, sqlite3; pandas.read_sql(\"SELECT * FROM study_%s\",\n"
            "    sqlite3.connect(\"study_%s.db\"), index_col=\"row\").to_parquet(\"%s\")'\n",
            id, id, id, id, file);
}

int cmd_export(int argc, char **argv, const cli_global *g)
{
    const char *idtext = NULL, *path = NULL;
    export_opts eo = {NULL, 0};
    uint64_t id;
    char err[256];

    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return TS_EXIT_OK;
        } else if ((strcmp(argv[i], "--sqlite") == 0 || strcmp(argv[i], "--columns") == 0) &&
                   (i + 1 >= argc || !argv[i + 1][0])) {
            fprintf(stderr, "tsimoa export: %s needs a value (see 'tsimoa export --help')\n",
                    argv[i]);
            return TS_EXIT_USAGE;
        } else if (strcmp(argv[i], "--sqlite") == 0) {
            path = argv[++i];
        } else if (strcmp(argv[i], "--columns") == 0) {
            eo.columns = argv[++i];
        } else if (strcmp(argv[i], "--varying") == 0) {
            eo.varying = 1;
        } else if (strcmp(argv[i], "--parquet") == 0) {
            s_no_parquet(idtext, i + 1 < argc ? argv[i + 1] : NULL);
            return TS_EXIT_USAGE;
        } else if (argv[i][0] == '-' || idtext) {
            fprintf(stderr, "tsimoa export: unexpected argument '%s' (try 'tsimoa export --help')\n",
                    argv[i]);
            return TS_EXIT_USAGE;
        } else {
            idtext = argv[i];
        }
    }
    if (!idtext || !path) {
        fprintf(stderr, "tsimoa export: give a study id and --sqlite FILE (see --help)\n");
        return TS_EXIT_USAGE;
    }
    if (eo.columns && eo.varying) {
        fprintf(stderr, "tsimoa export: --columns or --varying, not both\n");
        return TS_EXIT_USAGE;
    }
    /* SQLite opens a file by name: "-" would become a file named "-" */
    if (strcmp(path, "-") == 0) {
        fprintf(stderr, "tsimoa export: --sqlite -: SQLite cannot write a database to standard "
                        "output; give a file name (--sqlite study_%s.db), or ./- if a file named "
                        "'-' is meant\n",
                *idtext && strspn(idtext, "0123456789") == strlen(idtext) ? idtext : "ID");
        return TS_EXIT_USAGE;
    }
    int rc = rpc_parse_id("export", idtext, &id);
    if (rc != TS_EXIT_OK)
        return rc;
    rpc_t *r = rpc_new(g->broker, g->timeout_ms, err, sizeof err);
    if (!r) {
        fprintf(stderr, "tsimoa export: %s\n", err);
        return TS_EXIT_USAGE;
    }
    rc = export_sqlite(r, id, &eo, path);
    rpc_destroy(&r);
    return rc;
}
