/* pending.c - commands not built yet: each says so and fails. A command
 * leaves this file when its own client/cmd_NAME.c is written. */
#include "client/commands.h"

#include <stdio.h>

#define PENDING(name)                                                          \
    int cmd_##name(int argc, char **argv, const cli_global *g)                 \
    {                                                                          \
        (void)argc; (void)argv; (void)g;                                       \
        fprintf(stderr, "tsimoa: '" #name "' is not built yet\n");            \
        return TS_EXIT_FAIL;                                                   \
    }

