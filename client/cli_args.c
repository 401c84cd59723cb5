/* cli_args.c - see cli_args.h. */
#include "client/cli_args.h"

#include "client/rpc_json.h"
#include "client/rpc_watch.h"
#include "base/err.h"

#include <ctype.h>
#include <string.h>

int cli_spaced(const char *text)
{
    size_t n = text ? strlen(text) : 0;
    return n && (isspace((unsigned char)text[0]) || isspace((unsigned char)text[n - 1]));
}

int cli_args(int argc, char **argv, const char *cmd, void (*usage)(FILE *),
             const char *const *flags, int *set, const char **id)
{
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int k = 0;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return TS_EXIT_OK;
        }
        if (a[0] == '-') {
            while (flags[k] && strcmp(a, flags[k]) != 0)
                k++;
            if (!flags[k]) {
                fprintf(stderr, "tsimoa %s: unknown option '%s' (try 'tsimoa %s --help')\n", cmd,
                        a, cmd);
                return TS_EXIT_USAGE;
            }
            set[k] = 1;
        } else if (!id) {
            fprintf(stderr, "tsimoa %s: unexpected argument '%s' (try 'tsimoa %s --help')\n", cmd,
                    a, cmd);
            return TS_EXIT_USAGE;
        } else if (*id) {
            fprintf(stderr, "tsimoa %s: one study id at a time (got '%s' and '%s')\n", cmd, *id,
                    a);
            return TS_EXIT_USAGE;
        } else {
            *id = a;
        }
    }
    if (id && !*id) {
        fprintf(stderr, "tsimoa %s: give a study id (see 'tsimoa list')\n", cmd);
        return TS_EXIT_USAGE;
    }
    return -1;
}

rpc_t *cli_connect(const char *cmd, const cli_global *g)
{
    char err[TS_ERRLEN];
    rpc_t *r = rpc_new(g->broker, g->timeout_ms, err, sizeof err);
    if (!r)
        fprintf(stderr, "tsimoa %s: %s\n", cmd, err);
    return r;
}

int cli_print_study(const proto_study *s, int json)
{
    char line[1024];
    if (json)
        return rpc_json_print(rpc_json_study(s));
    rpc_format_state(s, line, sizeof line);
    puts(line);
    return TS_EXIT_OK;
}
