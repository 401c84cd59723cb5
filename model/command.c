/* command.c - see command.h. */
#include "model/command.h"

#include "base/err.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

void model_command_exec_failed(const char *prefix, const model_command *c, int e)
{
    /* in a child forked from a process with threads (ZeroMQ's): open and
     * read, not stdio's fopen, which may take a lock another thread held */
    char line[128] = "";
    int fd = e == ENOENT || e == ENOEXEC ? open(c->exe, O_RDONLY | O_CLOEXEC) : -1, f = fd >= 0;
    if (f) {
        ssize_t k = read(fd, line, sizeof line - 1);
        line[k > 0 ? k : 0] = '\0';
        close(fd);
        line[strcspn(line, "\r\n")] = '\0';
    }
    if (f && e == ENOENT && strncmp(line, "#!", 2) == 0) {
        char *ip = line + 2;
        ip += strspn(ip, " \t");
        ip[strcspn(ip, " \t")] = '\0';
        fprintf(stderr, "%s: cannot run %s: no interpreter %s (its #! line): fix the #! line\n",
                prefix, c->exe, ip);
    }
    else if (f && e == ENOENT)
        fprintf(stderr, "%s: cannot run %s: a library or loader it needs does not exist "
                "(ldd %s lists them)\n", prefix, c->exe, c->exe);
    else if (f && e == ENOEXEC)
        fprintf(stderr, "%s: cannot run %s: neither a program nor a script: start a script "
                "with a #! line (#!/bin/sh) or run it through its interpreter\n", prefix, c->exe);
    else
        fprintf(stderr, "%s: cannot run %s: %s\n", prefix, c->exe, strerror(e));
}

void model_command_free(model_command *c)
{
    for (size_t i = 0; c->argv && i < c->argc; i++)
        free(c->argv[i]);
    free(c->argv);
    free(c->exe);
    memset(c, 0, sizeof *c);
}

static int s_executable(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode) && access(path, X_OK) == 0;
}

/* Search $PATH for name; an absolute path into buf, or -1. */
static int s_on_path(const char *name, char *buf, size_t len)
{
    const char *path = getenv("PATH");
    if (!path || !*path)
        path = "/usr/local/bin:/usr/bin:/bin";
    while (*path) {
        const char *colon = strchr(path, ':');
        size_t l = colon ? (size_t)(colon - path) : strlen(path);
        int n = snprintf(buf, len, "%.*s/%s", (int)l, l ? path : ".", name);
        if (n > 0 && (size_t)n < len && s_executable(buf))
            return 0;
        if (!colon)
            break;
        path = colon + 1;
    }
    return -1;
}

int model_command_parse(const cJSON *run, model_source *src, model_command *c, char *err,
                        size_t errlen)
{
    const cJSON *cmd = cJSON_GetObjectItemCaseSensitive(run, "command");
    char buf[PATH_MAX], real[PATH_MAX];
    size_t n;
    memset(c, 0, sizeof *c);
    if (!cmd)
        return ts_err(err, errlen, TS_EINVAL,
                      "run.command is missing: add \"command\": [\"PROGRAM\", \"ARG\", ...] "
                      "(e.g. [\"python3\", \"mine.py\"])");
    if (!cJSON_IsArray(cmd) || (n = (size_t)cJSON_GetArraySize(cmd)) == 0)
        return ts_err(err, errlen, TS_EINVAL,
                      "run.command must be a non-empty array of strings, the program first "
                      "(e.g. [\"python3\", \"mine.py\"])");
    if (n > 256)
        return ts_err(err, errlen, TS_EINVAL, "run.command: %zu arguments, at most 256", n);
    if (!(c->argv = calloc(n + 1, sizeof *c->argv)))
        return TS_ENOMEM;
    size_t i = 0;
    for (const cJSON *e = cmd->child; e; e = e->next, i++) {
        if (!cJSON_IsString(e) || !e->valuestring[0])
            return ts_err(err, errlen, TS_EINVAL, "run.command[%zu] must be a non-empty string", i);
        if (!(c->argv[i] = strdup(e->valuestring)))
            return TS_ENOMEM;
        c->argc = i + 1;
    }
    const char *prog = c->argv[0];
    if (strchr(prog, '/')) {
        struct stat st;
        if (model_source_resolve(src, prog, buf, sizeof buf) != TS_OK)
            return ts_err(err, errlen, TS_EINVAL, "run.command[0]: path too long");
        if (stat(buf, &st) != 0)
            return ts_err(err, errlen, TS_EINVAL,
                          "run.command[0]: %s does not exist (a program with a '/' is relative "
                          "to the manifest's directory %s): fix the name or install the program",
                          buf, src->dir);
        if (!S_ISREG(st.st_mode) || access(buf, X_OK) != 0)
            return ts_err(err, errlen, TS_EINVAL,
                          "run.command[0]: %s is not an executable file: chmod +x it, or run it "
                          "through its interpreter ([\"sh\", \"%s\"])", buf, prog);
    } else if (s_on_path(prog, buf, sizeof buf) != 0) {
        return ts_err(err, errlen, TS_EINVAL,
                      "run.command[0]: '%s' is not found on $PATH: install it, or give its path "
                      "(\"/usr/bin/%s\", or \"./%s\" for a program next to the manifest)",
                      prog, prog, prog);
    }
    if (!realpath(buf, real))
        return ts_err(err, errlen, TS_EINVAL, "run.command[0]: %s: %s", buf, strerror(errno));
    if (!(c->exe = strdup(real)))
        return TS_ENOMEM;
    /* the program itself when it is the model's own, and every argument
     * naming a file next to the manifest */
    for (i = 0; i < c->argc; i++) {
        struct stat st;
        if (i == 0 && !strchr(prog, '/'))
            continue;
        if (model_source_resolve(src, c->argv[i], buf, sizeof buf) == TS_OK &&
            stat(buf, &st) == 0 && S_ISREG(st.st_mode) &&
            model_source_add_file(src, buf) != TS_OK)
            return TS_ENOMEM;
    }
    return TS_OK;
}

int model_run_int(const cJSON *run, const char *key, long lo, long hi, long def, long *out,
                  char *err, size_t errlen)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(run, key);
    *out = def;
    if (!v)
        return TS_OK;
    if (!cJSON_IsNumber(v) || v->valuedouble != floor(v->valuedouble) || v->valuedouble < lo ||
        v->valuedouble > hi)
        return ts_err(err, errlen, TS_EINVAL, "run.%s takes a whole number from %ld to %ld", key,
                      lo, hi);
    *out = (long)v->valuedouble;
    return TS_OK;
}

int model_run_bool(const cJSON *run, const char *key, int *out, char *err, size_t errlen)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(run, key);
    *out = 0;
    if (!v)
        return TS_OK;
    if (!cJSON_IsBool(v))
        return ts_err(err, errlen, TS_EINVAL, "run.%s takes true or false", key);
    *out = cJSON_IsTrue(v);
    return TS_OK;
}
