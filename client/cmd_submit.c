/* cmd_submit.c - `tsimoa submit STUDY.json [--wait]`: send a study spec to
 * the broker, which stores it before it answers with the study's id;
 * --wait follows it to the end with a progress bar (plain lines when
 * stdout is not a terminal). */
#include "client/commands.h"
#include "client/rpc.h"
#include "client/rpc_json.h"
#include "client/rpc_watch.h"
#include "base/err.h"
#include "core/study.h"
#include "model/model.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* A spec travels in one message: a broker takes at most its max_msg_bytes
 * (16 MiB unless broker.conf raises it), and no broker more than 64 MiB.
 * Here the ceiling; the broker enforces its own. */
#define SPEC_MAX_BYTES (PROTO_MAX_MSG_BYTES)

static void s_usage(FILE *f)
{
    fprintf(f, "usage: tsimoa [--broker ENDPOINT] submit STUDY.json [--wait] [--json]\n"
               "\n"
               "Submits the study file (docs/STUDY.md; the report's studies are in\n"
               "conf/studies/) and prints its id. --wait follows it until it ends and\n"
               "exits 0 if it is done, 1 if it failed or was cancelled. '-' reads stdin.\n"
               "The file is checked here first, as the broker would check it: a bad spec\n"
               "exits 2 with the field and the fix, before any network. (A model this\n"
               "host does not have is left to the broker to judge.) Limits the broker\n"
               "sets (max_rows_per_study, ...) are its to enforce: exit 4. A spec is\n"
               "sent as one message: at most the broker's max_msg_bytes (16 MiB unless\n"
               "its broker.conf raises it, 64 MiB at most); a larger study is split.\n");
}

/* Does every "model" named anywhere in the spec exist here (the lookup
 * `tsimoa fly --model` uses)? Otherwise the local check cannot judge it:
 * the model may live on the broker's and workers' hosts only. */
static int s_models_known(const cJSON *j)
{
    for (const cJSON *c = j ? j->child : NULL; c; c = c->next) {
        if (c->string && strcmp(c->string, "model") == 0 && cJSON_IsString(c) &&
            !model_find(c->valuestring))
            return 0;
        if ((cJSON_IsObject(c) || cJSON_IsArray(c)) && !s_models_known(c))
            return 0;
    }
    return 1;
}

/* The spec as the broker will read it (core/study.h), before any network,
 * with limits no broker configuration goes beyond (the broker's own are
 * its to enforce). TS_OK, or the parser's error naming the field. */
static int s_check_local(const char *text, size_t len, const cJSON *spec, char *err,
                         size_t errlen)
{
    if (!s_models_known(spec))
        return TS_OK;
    study_limits lim;
    study_limits_default(&lim);
    lim.max_rows = (uint64_t)1 << 40;
    lim.max_spec_bytes = SPEC_MAX_BYTES;
    study_t *s = NULL;
    int rc = study_parse(text, len, &lim, &s, err, errlen);
    study_destroy(&s);
    return rc;
}

/* Read the whole file (at most max bytes) into a NUL-terminated buffer. */
static char *s_slurp(const char *path, size_t max, size_t *len, char *err, size_t errlen)
{
    FILE *f = strcmp(path, "-") == 0 ? stdin : fopen(path, "rb");
    char *buf = NULL;
    size_t n = 0, cap = 0;

    if (!f) {
        ts_err(err, errlen, TS_EIO, "cannot read %s: %s", path, strerror(errno));
        return NULL;
    }
    for (;;) {
        if (n + 4096 + 1 > cap) {
            cap = cap ? cap * 2 : 65536;
            char *p = realloc(buf, cap);
            if (!p) {
                ts_err(err, errlen, TS_ENOMEM, "out of memory reading %s", path);
                free(buf);
                buf = NULL;
                break;
            }
            buf = p;
        }
        size_t got = fread(buf + n, 1, cap - n - 1, f);
        n += got;
        if (n > max) {
            struct stat st;
            char size[64] = "";
            if (f != stdin && fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode))
                snprintf(size, sizeof size, "%lld bytes, ", (long long)st.st_size);
            ts_err(err, errlen, TS_ELIMIT,
                   "%s is %smore than %zu bytes (%zu MiB), the largest message a broker takes "
                   "(its max_msg_bytes cannot go higher): split the study into smaller studies",
                   path, size, max, max >> 20);
            free(buf);
            buf = NULL;
            break;
        }
        if (got == 0) {
            if (ferror(f)) {
                ts_err(err, errlen, TS_EIO, "reading %s failed: %s%s", path, strerror(errno),
                       errno == EISDIR ? " (give the study's JSON file)" : "");
                free(buf);
                buf = NULL;
            }
            break;
        }
    }
    if (f != stdin)
        fclose(f);
    if (buf) {
        buf[n] = '\0';
        *len = n;
    }
    return buf;
}

/* After a refused or unanswered submit: the fix when the spec's size is
 * the likely cause. The broker answers a message over its max_msg_bytes
 * (or a spec over it) with a limit error, and drops one over twice that
 * unread: then no answer comes. */
static void s_size_hint(int rc, const proto_msg *rep, const char *path, size_t len)
{
    if (strcmp(path, "-") == 0)
        path = "the spec on stdin";
    int refused = rc == TS_EXIT_REMOTE && rep->type == PROTO_ERROR &&
                  strcmp(rep->code, "limit") == 0 && strstr(rep->message, " bytes") &&
                  (strstr(rep->message, "message of") || strstr(rep->message, "spec is"));
    int dropped = rc == TS_EXIT_UNREACHABLE && len > PROTO_DEF_MSG_BYTES;
    if (refused)
        fprintf(stderr, "tsimoa submit: %s is %zu bytes, more than the broker's max_msg_bytes "
                        "allows: raise max_msg_bytes in its broker.conf (default %u MiB, at most "
                        "%u MiB) and restart it, or split the study into smaller studies\n",
                path, len, PROTO_DEF_MSG_BYTES >> 20, PROTO_MAX_MSG_BYTES >> 20);
    else if (dropped)
        fprintf(stderr, "tsimoa submit: %s is %zu bytes, more than the default max_msg_bytes "
                        "(%u MiB): a broker drops a message over twice its max_msg_bytes "
                        "without an answer; if that is why, raise max_msg_bytes in its "
                        "broker.conf (at most %u MiB) and restart it, or split the study into "
                        "smaller studies\n",
                path, len, PROTO_DEF_MSG_BYTES >> 20, PROTO_MAX_MSG_BYTES >> 20);
}

int cmd_submit(int argc, char **argv, const cli_global *g)
{
    const char *path = NULL;
    int wait = 0, json = g->json;
    char err[TS_ERRLEN];

    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--wait") == 0) {
            wait = 1;
        } else if (strcmp(argv[i], "--json") == 0) {
            json = 1;
        } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            s_usage(stdout);
            return TS_EXIT_OK;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "tsimoa submit: unknown option '%s' (try 'tsimoa submit --help')\n",
                    argv[i]);
            return TS_EXIT_USAGE;
        } else if (!path) {
            path = argv[i];
        } else {
            fprintf(stderr, "tsimoa submit: one study file at a time (got '%s' and '%s')\n", path,
                    argv[i]);
            return TS_EXIT_USAGE;
        }
    }
    if (!path) {
        fprintf(stderr, "tsimoa submit: give a study file (e.g. tsimoa submit "
                        "conf/studies/nominal.json)\n");
        return TS_EXIT_USAGE;
    }
    size_t len = 0;
    char *text = s_slurp(path, SPEC_MAX_BYTES, &len, err, sizeof err);
    if (!text) {
        fprintf(stderr, "tsimoa submit: %s\n", err);
        return TS_EXIT_USAGE;
    }
    const char *end = NULL;
    cJSON *spec = cJSON_ParseWithLengthOpts(text, len, &end, 0);
    if (!spec || !cJSON_IsObject(spec)) {
        size_t line = 1;
        const char *at = end ? end : cJSON_GetErrorPtr();
        for (const char *p = text; at && p < at && *p; p++)
            line += *p == '\n';
        fprintf(stderr, "tsimoa submit: %s is not a JSON object (%s near line %zu)\n", path,
                spec ? "a study is an object {...}" : "syntax error", line);
        cJSON_Delete(spec);
        free(text);
        return TS_EXIT_USAGE;
    }
    if (s_check_local(text, len, spec, err, sizeof err) != TS_OK) {
        fprintf(stderr, "tsimoa submit: %s: %s\n", path, err);
        cJSON_Delete(spec);
        free(text);
        return TS_EXIT_USAGE;
    }
    free(text);

    rpc_t *r = rpc_new(g->broker, g->timeout_ms, err, sizeof err);
    if (!r) {
        fprintf(stderr, "tsimoa submit: %s\n", err);
        cJSON_Delete(spec);
        return TS_EXIT_USAGE;
    }
    proto_msg req, rep;
    proto_msg_init(&req, PROTO_SUBMIT);
    req.spec = spec; /* owned by req now */
    int rc = rpc_request(r, &req, PROTO_SUBMITTED, &rep);
    proto_msg_clear(&req);
    s_size_hint(rc, &rep, path, len);
    if (rc == TS_EXIT_OK) {
        uint64_t id = rep.study;
        char ids[21];
        proto_id_format(id, ids);
        if (json && !wait) {
            cJSON *o = cJSON_CreateObject();
            if (o) {
                cJSON_AddStringToObject(o, "study", ids);
                cJSON_AddStringToObject(o, "file", path);
            }
            rc = rpc_json_print(o);
        } else if (!json) {
            printf("submitted %s as study %s\n", path, ids);
            fflush(stdout);
        }
        if (wait) {
            proto_study fin;
            rc = rpc_watch(r, id, json, &fin);
            /* plain mode has printed the last state already */
            if (!json && isatty(STDOUT_FILENO) && (rc == TS_EXIT_OK || rc == TS_EXIT_FAIL)) {
                char line[1024];
                rpc_format_state(&fin, line, sizeof line);
                puts(line);
            }
        }
    }
    proto_msg_clear(&rep);
    rpc_destroy(&r);
    return rc;
}
