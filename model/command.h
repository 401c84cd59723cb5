/* command.h - a manifest's "command": the program an external protocol
 * starts (lines, dakota), checked when the manifest is read.
 *
 * "command" is a non-empty array of strings. command[0] with a '/' is a
 * file relative to the manifest's directory (or absolute) and must be an
 * executable file; without one it is searched on $PATH, like a shell
 * does, and must be found there. Every element that names an existing
 * file in the manifest's directory (the program, "mine.py" of
 * ["python3", "mine.py"]) is part of the model: it goes into its digest. */
#ifndef TS_MODEL_COMMAND_H
#define TS_MODEL_COMMAND_H

#include "model/registry.h"

#include <cjson/cJSON.h>
#include <stddef.h>

typedef struct {
    char **argv;  /* NULL-terminated copy of the command */
    size_t argc;
    char *exe;    /* the file to execute: an absolute path */
} model_command;

/* Read run's "command" into c. TS_EINVAL with a message naming the field
 * and the fix ("run.command[0]: ./mine.py does not exist in DIR ...");
 * TS_ENOMEM. Free with model_command_free (also after a failure). */
int model_command_parse(const cJSON *run, model_source *src, model_command *c, char *err,
                        size_t errlen);

void model_command_free(model_command *c);

/* After execv(c->exe) failed with errno e (in the started child): why, on
 * standard error, as "PREFIX: cannot run EXE: CAUSE: FIX". A script
 * whose #! interpreter does not exist fails with ENOENT although the
 * script exists: that is named, with the #! line, and so is a file that
 * is neither a program nor a script (ENOEXEC). */
void model_command_exec_failed(const char *prefix, const model_command *c, int e);

/* A whole number field of run in [lo, hi], def when absent. */
int model_run_int(const cJSON *run, const char *key, long lo, long hi, long def, long *out,
                  char *err, size_t errlen);

/* A true/false field of run, 0 (false) when absent; anything but a JSON
 * boolean is TS_EINVAL ("run.KEY takes true or false"). */
int model_run_bool(const cJSON *run, const char *key, int *out, char *err, size_t errlen);

#endif
