/* registry.c - see registry.h. The registry is the built-in models
 * followed by those loaded from manifests, in path order, then file-name
 * order within a directory. */
#include "model/registry.h"

#include "base/err.h"
#include "model/edl.h"
#include "model/flight.h"
#include "model/manifest.h"
#include "model/runner.h"
#include "model/sumsq6.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const model_t *const s_builtin[] = { &flight_model, &sumsq6_model, &edl_model };
#define NBUILTIN (sizeof s_builtin / sizeof s_builtin[0])

static struct {
    model_t **ext;        /* models from manifests */
    size_t next;
    char **problems;
    size_t nproblems;
    char **missing;       /* directories on the path that do not exist */
    size_t nmissing;
    char *path;
    char builtin_digest[NBUILTIN][MODEL_DIGEST_HEX];
} s_reg;

const model_t *model_default(void) { return s_builtin[0]; }
size_t model_count(void) { return NBUILTIN + s_reg.next; }

const model_t *model_at(size_t i)
{
    if (i < NBUILTIN)
        return s_builtin[i];
    i -= NBUILTIN;
    return i < s_reg.next ? s_reg.ext[i] : NULL;
}

const model_t *model_find(const char *name)
{
    if (!name)
        return NULL;
    for (size_t i = 0; i < model_count(); i++)
        if (strcmp(model_at(i)->name, name) == 0)
            return model_at(i);
    return NULL;
}

const char *model_path_choose(const char *cli, const char *conf)
{
    const char *env = getenv("TSIMOA_MODEL_PATH");
    if (cli)
        return cli;
    if (conf && *conf)
        return conf;
    if (env)
        return env;
    return TSIMOA_MODEL_DIR;
}

size_t model_registry_nproblems(void) { return s_reg.nproblems; }
const char *model_registry_problem(size_t i) { return i < s_reg.nproblems ? s_reg.problems[i] : NULL; }
const char *model_registry_path(void) { return s_reg.path ? s_reg.path : ""; }
size_t model_registry_nmissing(void) { return s_reg.nmissing; }
const char *model_registry_missing(size_t i) { return i < s_reg.nmissing ? s_reg.missing[i] : NULL; }

void model_registry_free(void)
{
    for (size_t i = 0; i < s_reg.next; i++)
        manifest_free(s_reg.ext[i]);
    for (size_t i = 0; i < s_reg.nproblems; i++)
        free(s_reg.problems[i]);
    for (size_t i = 0; i < s_reg.nmissing; i++)
        free(s_reg.missing[i]);
    free(s_reg.ext);
    free(s_reg.problems);
    free(s_reg.missing);
    free(s_reg.path);
    memset(&s_reg, 0, sizeof s_reg);
}

/* A copy of text appended to the list *v of *n strings. */
static int s_push(char ***v, size_t *n, const char *text)
{
    char **p = realloc(*v, (*n + 1) * sizeof *p);
    if (!p)
        return TS_ENOMEM;
    *v = p;
    if (!(p[*n] = strdup(text)))
        return TS_ENOMEM;
    (*n)++;
    return TS_OK;
}

/* A directory of the path that does not exist, kept to be named (not the
 * installed one, which need not exist). */
static int s_missing(const char *dir)
{
    if (strcmp(dir, TSIMOA_MODEL_DIR) == 0)
        return TS_OK;
    return s_push(&s_reg.missing, &s_reg.nmissing, dir);
}

static int s_problem(const char *msg)
{
    return s_push(&s_reg.problems, &s_reg.nproblems, msg);
}

static int s_cmp(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Add one manifest: a model of a name already loaded is the same model
 * (same digest: skipped) or a problem; so is a NAME.json that is not a
 * regular file. */
static int s_add(const char *file)
{
    char msg[TS_ERRLEN];
    model_t *m = NULL;
    struct stat st;
    /* a directory reads as "read error", a FIFO blocks the load for good:
     * only a regular file (or a link to one) is read */
    if (stat(file, &st) == 0 && !S_ISREG(st.st_mode)) {
        snprintf(msg, sizeof msg, "%s: %s, not a manifest: remove or rename it (every NAME.json "
                 "in a model path directory must be a file holding a manifest)", file,
                 S_ISDIR(st.st_mode) ? "a directory" : "not a regular file (a FIFO, socket or "
                 "device)");
        return s_problem(msg);
    }
    int rc = manifest_read(file, &m, msg, sizeof msg);
    if (rc == TS_ENOMEM)
        return rc;
    if (rc != TS_OK)
        return s_problem(msg);
    const model_t *old = model_find(m->name);
    if (old) {
        int same = old->src && strcmp(old->src->digest, m->src->digest) == 0;
        if (!same) {
            snprintf(msg, sizeof msg,
                     "%s: duplicate model name '%s': %s already defines it; rename one of them "
                     "(\"name\" and the file) or take one directory off the model path", file,
                     m->name, model_origin(old));
            rc = s_problem(msg);
        }
        manifest_free(m);
        return rc;
    }
    model_t **e = realloc(s_reg.ext, (s_reg.next + 1) * sizeof *e);
    if (!e) {
        manifest_free(m);
        return TS_ENOMEM;
    }
    s_reg.ext = e;
    e[s_reg.next++] = m;
    return TS_OK;
}

/* Every NAME.json in dir, in name order. A directory that does not exist
 * is skipped (the default one need not), and named by
 * model_registry_missing. */
static int s_scan(const char *dir)
{
    char msg[TS_ERRLEN];
    struct stat st;
    if (stat(dir, &st) != 0)
        return errno == ENOENT || errno == ENOTDIR ? s_missing(dir) : TS_OK;
    if (!S_ISDIR(st.st_mode)) {
        snprintf(msg, sizeof msg, "%s: on the model path but not a directory: the path lists "
                 "directories (DIR[:DIR...]) holding NAME.json manifests", dir);
        return s_problem(msg);
    }
    DIR *d = opendir(dir);
    if (!d) {
        snprintf(msg, sizeof msg, "%s: cannot read the directory: %s", dir, strerror(errno));
        return s_problem(msg);
    }
    char **names = NULL;
    size_t n = 0;
    int rc = TS_OK;
    struct dirent *de;
    while ((de = readdir(d))) {
        size_t l = strlen(de->d_name);
        if (l <= 5 || de->d_name[0] == '.' || strcmp(de->d_name + l - 5, ".json") != 0)
            continue;
        char **nn = realloc(names, (n + 1) * sizeof *nn);
        if (!nn || !(nn[n] = malloc(strlen(dir) + l + 2))) {
            if (nn)
                names = nn;
            rc = TS_ENOMEM;
            break;
        }
        names = nn;
        sprintf(names[n++], "%s/%s", dir, de->d_name);
    }
    closedir(d);
    if (names)
        qsort(names, n, sizeof *names, s_cmp);
    for (size_t i = 0; i < n; i++) {
        if (rc == TS_OK)
            rc = s_add(names[i]);
        free(names[i]);
    }
    free(names);
    return rc;
}

/* Built-in digests: the manifest as printed, and the version. */
static void s_builtin_digests(void)
{
    for (size_t i = 0; i < NBUILTIN; i++) {
        struct sha256_ctx ctx;
        uint8_t d[SHA256_DIGEST_SIZE];
        cJSON *j = model_manifest_json(s_builtin[i]);
        char *text = j ? cJSON_PrintUnformatted(j) : NULL;
        sha256_init(&ctx);
        if (text)
            sha256_update(&ctx, strlen(text), (const uint8_t *)text);
        sha256_update(&ctx, strlen("tsimoa " TSIMOA_VERSION), (const uint8_t *)"tsimoa " TSIMOA_VERSION);
        sha256_digest(&ctx, sizeof d, d);
        for (size_t k = 0; k < sizeof d; k++)
            snprintf(s_reg.builtin_digest[i] + 2 * k, 3, "%02x", d[k]);
        free(text);
        cJSON_Delete(j);
    }
}

int model_registry_load(const char *path, char *err, size_t errlen)
{
    model_registry_free();
    s_builtin_digests();
    if (!(s_reg.path = strdup(path ? path : "")))
        return ts_err(err, errlen, TS_ENOMEM, "out of memory loading the model path");
    const char *p = s_reg.path;
    int rc = TS_OK;
    while (rc == TS_OK) {
        const char *colon = strchr(p, ':');
        size_t l = colon ? (size_t)(colon - p) : strlen(p);
        char dir[4096];
        if (l == 0) {
            /* an empty entry: the installed directory (a path "" is none) */
            if (*s_reg.path)
                rc = s_scan(TSIMOA_MODEL_DIR);
        } else if (l >= sizeof dir) {
            rc = s_problem("a directory on the model path is longer than 4095 bytes");
        } else {
            memcpy(dir, p, l);
            dir[l] = '\0';
            while (l > 1 && dir[l - 1] == '/')
                dir[--l] = '\0';
            rc = s_scan(dir);
        }
        if (!colon)
            break;
        p = colon + 1;
    }
    if (rc != TS_OK)
        return ts_err(err, errlen, rc, "out of memory loading the model path");
    return TS_OK;
}

const char *model_digest(const model_t *m)
{
    if (m->src)
        return m->src->digest;
    for (size_t i = 0; i < NBUILTIN; i++)
        if (m == s_builtin[i]) {
            if (!s_reg.builtin_digest[i][0])
                s_builtin_digests();
            return s_reg.builtin_digest[i];
        }
    return "";
}

const char *model_origin(const model_t *m)
{
    return m->src ? m->src->path : "built-in";
}

const char *model_protocol_name(const model_t *m)
{
    return m->src && m->src->proto ? m->src->proto->name : "built-in";
}

cJSON *model_manifest_json(const model_t *m)
{
    cJSON *j = cJSON_CreateObject(), *a, *e, *run;
    int ok = j != NULL;
    ok = ok && cJSON_AddStringToObject(j, "name", m->name);
    ok = ok && cJSON_AddStringToObject(j, "help", m->help ? m->help : "");
    ok = ok && (a = cJSON_AddArrayToObject(j, "inputs"));
    for (size_t i = 0; ok && i < m->nparams; i++) {
        const model_param *p = &m->params[i];
        ok = (e = cJSON_CreateObject()) && cJSON_AddItemToArray(a, e) &&
             cJSON_AddStringToObject(e, "name", p->name) &&
             cJSON_AddStringToObject(e, "unit", p->unit ? p->unit : "") &&
             cJSON_AddStringToObject(e, "help", p->help ? p->help : "");
        if (ok && p->kind == MODEL_CHOICE) {
            cJSON *c = cJSON_AddArrayToObject(e, "choices");
            ok = c != NULL;
            for (size_t k = 0; ok && p->choices[k]; k++)
                ok = cJSON_AddItemToArray(c, cJSON_CreateString(p->choices[k]));
            if (ok && isfinite(p->def) && p->def >= 0)
                ok = cJSON_AddStringToObject(e, "default", p->choices[(size_t)p->def]) != NULL;
        } else if (ok && isfinite(p->def)) {
            ok = cJSON_AddNumberToObject(e, "default", p->def) != NULL;
        }
        if (ok && p->min < p->max)
            ok = cJSON_AddNumberToObject(e, "min", p->min) && cJSON_AddNumberToObject(e, "max", p->max);
    }
    ok = ok && (a = cJSON_AddArrayToObject(j, "outputs"));
    for (size_t i = 0; ok && i < m->noutputs; i++) {
        const model_output *o = &m->outputs[i];
        cJSON *r;
        ok = (e = cJSON_CreateObject()) && cJSON_AddItemToArray(a, e) &&
             cJSON_AddStringToObject(e, "name", o->name) &&
             cJSON_AddStringToObject(e, "unit", o->unit ? o->unit : "") &&
             cJSON_AddStringToObject(e, "help", o->help ? o->help : "");
        if (ok && m->out_range && m->out_range[2 * i] < m->out_range[2 * i + 1])
            ok = (r = cJSON_CreateDoubleArray(&m->out_range[2 * i], 2)) &&
                 cJSON_AddItemToObject(e, "range", r);
    }
    ok = ok && (a = cJSON_AddArrayToObject(j, "statuses"));
    for (size_t i = 0; ok && i < m->nstatuses; i++)
        ok = cJSON_AddItemToArray(a, cJSON_CreateString(m->statuses[i]));
    if (ok && m->src && m->src->run) {
        ok = (run = cJSON_Duplicate(m->src->run, 1)) && cJSON_AddItemToObject(j, "run", run);
    } else if (ok) {
        ok = (run = cJSON_AddObjectToObject(j, "run")) &&
             cJSON_AddStringToObject(run, "protocol", "built-in");
    }
    if (!ok) {
        cJSON_Delete(j);
        return NULL;
    }
    return j;
}
