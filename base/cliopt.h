/* cliopt.h - what the three programs' command lines share: closing
 * standard output so that a write that failed (a full disk) is an error,
 * not a silent exit 0, and saying that an option has no value (none left,
 * or the next argument is another option: '--db --clients tcp://...' would
 * take '--clients' as the store). */
#ifndef TS_CLIOPT_H
#define TS_CLIOPT_H

/* Close stdout. 0 if everything written reached it; else -1, after
 * printing "PROG: writing the output..." on stderr when say is set. */
int cliopt_close_stdout(const char *prog, int say);

/* 1 if a is one of opts (a NULL-terminated list), else 0. */
int cliopt_is(const char *a, const char *const *opts);

/* Print that option argv[i] has no value it takes ("PROG: OPT takes
 * WHAT", saying whether the next argument is another of opts, something
 * else, or missing); returns 2, the exit status of bad arguments. */
int cliopt_no_value(const char *prog, char **argv, int argc, int i, const char *what,
                    const char *const *opts);

#endif
