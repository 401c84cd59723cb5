/* cli_args.h - what the small broker commands (status, cancel, list, ping)
 * share: reading their few flags and one study id from the command line,
 * connecting to the broker, and printing a study's state as a line or as
 * JSON. Each command keeps its own usage text and request. Also the rule
 * every command's numeric option follows (cli_spaced). */
#ifndef TS_CLI_ARGS_H
#define TS_CLI_ARGS_H

#include <stdio.h>

#include "client/commands.h"
#include "client/rpc.h"

/* Read argv[1..argc-1] of command cmd: each of the NULL-terminated flags
 * ("--json", ...) sets set[i] = 1; --help / -h prints usage to stdout; a
 * word not starting with '-' is the study id, stored in *id (id NULL: the
 * command takes none). Returns -1 to go on, or the exit status after the
 * help (0) or after an error printed to stderr (2: unknown option, a
 * second id, an id where none is taken, no id where one is needed). */
int cli_args(int argc, char **argv, const char *cmd, void (*usage)(FILE *),
             const char *const *flags, int *set, const char **id);

/* 1 if text starts or ends with white space. A numeric option's value
 * (--timeout 5000, --alpha 0.05, --set mass=1560, ...) is refused then, as
 * a study id ' 1' is: strtol and strtod skip leading space, which would
 * take ' 5' and refuse '5 '. */
int cli_spaced(const char *text);

/* rpc_new for command cmd with the global options; NULL after printing
 * "tsimoa CMD: reason". */
rpc_t *cli_connect(const char *cmd, const cli_global *g);

/* Print a study's state: one line (rpc_format_state) or, with json, its
 * JSON object. Returns the exit status. */
int cli_print_study(const proto_study *s, int json);

#endif
