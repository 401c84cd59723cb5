/* cliopt.c - see cliopt.h. */
#include "base/cliopt.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

int cliopt_close_stdout(const char *prog, int say)
{
    /* a write that failed earlier leaves fclose nothing to flush: the
     * stream's error flag says it */
    int werr = ferror(stdout), cerr = fclose(stdout) != 0 ? errno : 0;
    if (!werr && !cerr)
        return 0;
    if (say && cerr)
        fprintf(stderr, "%s: writing the output: %s\n", prog, strerror(cerr));
    else if (say)
        fprintf(stderr, "%s: writing the output failed (a full disk?)\n", prog);
    return -1;
}

int cliopt_is(const char *a, const char *const *opts)
{
    for (size_t i = 0; opts[i]; i++)
        if (strcmp(a, opts[i]) == 0)
            return 1;
    return 0;
}

int cliopt_no_value(const char *prog, char **argv, int argc, int i, const char *what,
                    const char *const *opts)
{
    if (i + 1 < argc && cliopt_is(argv[i + 1], opts))
        fprintf(stderr, "%s: %s takes %s, but the next argument is the option %s (give the "
                        "value after %s; see --help)\n", prog, argv[i], what, argv[i + 1],
                argv[i]);
    else if (i + 1 < argc)
        fprintf(stderr, "%s: %s takes %s (got '%s')\n", prog, argv[i], what, argv[i + 1]);
    else
        fprintf(stderr, "%s: %s takes %s (see --help)\n", prog, argv[i], what);
    return 2;
}
