/* manifest.c - see manifest.h. */
#include "model/manifest.h"

#include "base/err.h"
#include "base/jsontext.h"
#include "model/runner.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* A model from a manifest owns everything it points to. */
typedef struct {
    model_t m;
    model_source src;
    model_param *params;
    model_output *outputs;
    double *out_range;        /* 2 per output, when one declares a range */
    char **statuses;
} s_model;

int manifest_name_ok(const char *s, int model)
{
    size_t n = 0;
    if (!s || !*s)
        return 0;
    for (; s[n]; n++)
        if (!isalnum((unsigned char)s[n]) && s[n] != '_' && !(model && s[n] == '-'))
            return 0;
    return n < MODEL_MAX_NAME;
}

static char *s_dup(const char *s)
{
    return strdup(s ? s : "");
}

void manifest_free(model_t *mp)
{
    s_model *sm = (s_model *)mp;
    if (!sm)
        return;
    if (sm->src.proto && sm->src.proto->free_conf)
        sm->src.proto->free_conf(sm->src.conf);
    for (size_t i = 0; sm->params && i < sm->m.nparams; i++) {
        free((char *)sm->params[i].name);
        free((char *)sm->params[i].unit);
        free((char *)sm->params[i].help);
    }
    for (size_t i = 0; sm->outputs && i < sm->m.noutputs; i++) {
        free((char *)sm->outputs[i].name);
        free((char *)sm->outputs[i].unit);
        free((char *)sm->outputs[i].help);
    }
    for (size_t i = 0; sm->statuses && i < sm->m.nstatuses; i++)
        free(sm->statuses[i]);
    for (size_t i = 0; i < sm->src.nfiles; i++)
        free(sm->src.files[i]);
    free(sm->src.files);
    free(sm->params);
    free(sm->outputs);
    free(sm->out_range);
    free(sm->statuses);
    free((char *)sm->m.name);
    free((char *)sm->m.help);
    free(sm->src.path);
    free(sm->src.dir);
    cJSON_Delete(sm->src.run);
    free(sm);
}

int model_source_add_file(model_source *src, const char *file)
{
    char **f = realloc(src->files, (src->nfiles + 1) * sizeof *f);
    if (!f)
        return TS_ENOMEM;
    src->files = f;
    if (!(f[src->nfiles] = strdup(file)))
        return TS_ENOMEM;
    src->nfiles++;
    return TS_OK;
}

int model_source_resolve(const model_source *src, const char *name, char *buf, size_t len)
{
    int n = name[0] == '/' ? snprintf(buf, len, "%s", name)
                           : snprintf(buf, len, "%s/%s", src->dir, name);
    return n < 0 || (size_t)n >= len ? TS_ELIMIT : TS_OK;
}

/* Read a whole file (at most max bytes) into a NUL-terminated buffer. */
static int s_slurp(const char *path, size_t max, char **text, size_t *len, char *err,
                   size_t errlen)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return ts_err(err, errlen, TS_EIO, "%s: cannot read: %s", path, strerror(errno));
    size_t cap = 4096, n = 0;
    char *b = malloc(cap + 1);
    int rc = TS_OK;
    while (b) {
        if (n == cap) {
            if (cap >= max) {
                rc = ts_err(err, errlen, TS_ELIMIT, "%s: larger than %zu bytes", path, max);
                break;
            }
            char *nb = realloc(b, cap * 2 + 1);
            if (!nb) {
                free(b);
                b = NULL;
                break;
            }
            b = nb;
            cap *= 2;
        }
        size_t r = fread(b + n, 1, cap - n, f);
        n += r;
        if (r == 0)
            break;
    }
    if (!b)
        rc = ts_err(err, errlen, TS_ENOMEM, "%s: out of memory", path);
    else if (rc == TS_OK && ferror(f))
        rc = ts_err(err, errlen, TS_EIO, "%s: read error", path);
    fclose(f);
    if (rc != TS_OK) {
        free(b);
        return rc;
    }
    b[n] = '\0';
    *text = b;
    *len = n;
    return TS_OK;
}

/* Line and column (from 1) of offset off in text. */
static void s_position(const char *text, size_t off, int *line, int *col)
{
    *line = 1;
    *col = 1;
    for (size_t i = 0; i < off && text[i]; i++) {
        if (text[i] == '\n') {
            (*line)++;
            *col = 1;
        } else {
            (*col)++;
        }
    }
}

#define BAD(...) ts_err(err, errlen, TS_EINVAL, __VA_ARGS__)

/* Every member of object o is one of the NULL-terminated names, none twice. */
static int s_fields(const cJSON *o, const char *where, const char *const *known, char *err,
                    size_t errlen)
{
    for (const cJSON *c = o->child; c; c = c->next) {
        size_t k = 0;
        while (known[k] && strcmp(known[k], c->string) != 0)
            k++;
        if (!known[k]) {
            char list[256] = "";
            for (size_t i = 0; known[i]; i++)
                snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", i ? ", " : "",
                         known[i]);
            return BAD("%s: unknown field '%s' (known: %s)", where, c->string, list);
        }
        for (const cJSON *d = o->child; d != c; d = d->next)
            if (strcmp(d->string, c->string) == 0)
                return BAD("%s: field '%s' given twice: keep one", where, c->string);
    }
    return TS_OK;
}

/* An optional string field; *out is "" when absent. */
static int s_str(const cJSON *o, const char *key, const char *where, int required,
                 const char **out, char *err, size_t errlen)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    *out = "";
    if (!v) {
        if (required)
            return BAD("%s: '%s' is missing: add \"%s\": \"...\"", where, key, key);
        return TS_OK;
    }
    if (!cJSON_IsString(v))
        return BAD("%s: '%s' must be a string", where, key);
    *out = v->valuestring;
    return TS_OK;
}

static int s_num(const cJSON *o, const char *key, const char *where, double *out, int *given,
                 char *err, size_t errlen)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    *given = 0;
    if (!v)
        return TS_OK;
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble))
        return BAD("%s: '%s' must be a finite number", where, key);
    *out = v->valuedouble;
    *given = 1;
    return TS_OK;
}

static int s_inputs(s_model *sm, const cJSON *a, char *err, size_t errlen)
{
    static const char *const known[] = { "name", "unit", "help", "default", "min", "max", NULL };
    size_t n;
    if (!cJSON_IsArray(a) || (n = (size_t)cJSON_GetArraySize(a)) == 0)
        return BAD("'inputs' must be a non-empty array of {\"name\": ..., \"default\": ...}");
    if (n > MODEL_MAX_COLS)
        return BAD("'inputs': %zu inputs, at most %d", n, MODEL_MAX_COLS);
    if (!(sm->params = calloc(n, sizeof *sm->params)))
        return TS_ENOMEM;
    size_t i = 0;
    for (const cJSON *e = a->child; e; e = e->next, i++) {
        char where[64];
        const char *name, *unit, *help;
        double def = NAN, lo = 0, hi = 0;
        int hasdef, haslo, hashi, rc;
        snprintf(where, sizeof where, "inputs[%zu]", i);
        if (!cJSON_IsObject(e))
            return BAD("%s must be an object {\"name\": ..., \"default\": ...}", where);
        if ((rc = s_fields(e, where, known, err, errlen)) ||
            (rc = s_str(e, "name", where, 1, &name, err, errlen)) ||
            (rc = s_str(e, "unit", where, 0, &unit, err, errlen)) ||
            (rc = s_str(e, "help", where, 0, &help, err, errlen)) ||
            (rc = s_num(e, "default", where, &def, &hasdef, err, errlen)) ||
            (rc = s_num(e, "min", where, &lo, &haslo, err, errlen)) ||
            (rc = s_num(e, "max", where, &hi, &hashi, err, errlen)))
            return rc;
        if (!manifest_name_ok(name, 0))
            return BAD("%s: name '%s' must be 1 to %d letters, digits or '_'", where, name,
                       MODEL_MAX_NAME - 1);
        for (size_t k = 0; k < i; k++) {
            if (strcmp(sm->params[k].name, name) == 0)
                return BAD("%s: input '%s' is already inputs[%zu]: rename one", where, name, k);
            if (strcasecmp(sm->params[k].name, name) == 0)
                return BAD("%s: input '%s' differs from inputs[%zu] '%s' only in case, and "
                           "column names in SQL (export --sqlite) and many tools ignore case: "
                           "rename one", where, name, k, sm->params[k].name);
        }
        if (haslo != hashi)
            return BAD("%s (%s): give both 'min' and 'max', or neither", where, name);
        if (haslo && !(lo < hi))
            return BAD("%s (%s): min %.17g must be below max %.17g", where, name, lo, hi);
        if (!hasdef)
            return BAD("%s (%s): 'default' is missing: add \"default\": VALUE (the value a "
                       "study that does not set %s gets)", where, name, name);
        if (haslo && (def < lo || def > hi))
            return BAD("%s (%s): default %.17g is outside [%.17g, %.17g]", where, name, def, lo,
                       hi);
        model_param *p = &sm->params[i];
        p->kind = MODEL_REAL;
        p->def = def;
        p->min = lo;
        p->max = hi;
        p->choices = NULL;
        sm->m.nparams = i + 1; /* manifest_free frees what the next line takes */
        if (!(p->name = s_dup(name)) || !(p->unit = s_dup(unit)) || !(p->help = s_dup(help)))
            return TS_ENOMEM;
    }
    sm->m.params = sm->params;
    return TS_OK;
}

static int s_outputs(s_model *sm, const cJSON *a, char *err, size_t errlen)
{
    static const char *const known[] = { "name", "unit", "help", "range", NULL };
    size_t n;
    if (!cJSON_IsArray(a) || (n = (size_t)cJSON_GetArraySize(a)) == 0)
        return BAD("'outputs' must be a non-empty array of {\"name\": ...}");
    if (n > MODEL_MAX_COLS)
        return BAD("'outputs': %zu outputs, at most %d", n, MODEL_MAX_COLS);
    if (!(sm->outputs = calloc(n, sizeof *sm->outputs)))
        return TS_ENOMEM;
    size_t i = 0;
    for (const cJSON *e = a->child; e; e = e->next, i++) {
        char where[64];
        const char *name, *unit, *help;
        int rc;
        snprintf(where, sizeof where, "outputs[%zu]", i);
        if (!cJSON_IsObject(e))
            return BAD("%s must be an object {\"name\": ...}", where);
        if ((rc = s_fields(e, where, known, err, errlen)) ||
            (rc = s_str(e, "name", where, 1, &name, err, errlen)) ||
            (rc = s_str(e, "unit", where, 0, &unit, err, errlen)) ||
            (rc = s_str(e, "help", where, 0, &help, err, errlen)))
            return rc;
        if (!manifest_name_ok(name, 0))
            return BAD("%s: name '%s' must be 1 to %d letters, digits or '_'", where, name,
                       MODEL_MAX_NAME - 1);
        for (size_t k = 0; k < i; k++) {
            if (strcmp(sm->outputs[k].name, name) == 0)
                return BAD("%s: output '%s' is already outputs[%zu]: rename one", where, name, k);
            if (strcasecmp(sm->outputs[k].name, name) == 0)
                return BAD("%s: output '%s' differs from outputs[%zu] '%s' only in case, and "
                           "column names in SQL (export --sqlite) and many tools ignore case: "
                           "rename one", where, name, k, sm->outputs[k].name);
        }
        if (strcasecmp(name, "row") == 0 || strcasecmp(name, "status") == 0 ||
            strcasecmp(name, "reason") == 0)
            return BAD("%s: output name '%s' is taken by a column of every study's results (row, "
                       "status, reason; SQL ignores case): rename the output", where, name);
        model_output *o = &sm->outputs[i];
        sm->m.noutputs = i + 1; /* from here manifest_free frees this output's strings */
        if (!(o->name = s_dup(name)) || !(o->unit = s_dup(unit)) || !(o->help = s_dup(help)))
            return TS_ENOMEM;
        /* "range": [lo, hi], what the model can produce: a row flown
         * normally with a value outside it is recorded as failed */
        const cJSON *r = cJSON_GetObjectItemCaseSensitive(e, "range");
        if (r) {
            const cJSON *lo = cJSON_GetArrayItem(r, 0), *hi = cJSON_GetArrayItem(r, 1);
            if (!cJSON_IsArray(r) || cJSON_GetArraySize(r) != 2 || !cJSON_IsNumber(lo) ||
                !cJSON_IsNumber(hi) || !isfinite(lo->valuedouble) || !isfinite(hi->valuedouble))
                return BAD("%s: 'range' must be [lo, hi], two finite numbers (the values output "
                           "'%s' can take), e.g. \"range\": [0, 1]", where, name);
            if (!(lo->valuedouble < hi->valuedouble))
                return BAD("%s: 'range' [%.17g, %.17g] of output '%s' is empty: lo must be below "
                           "hi", where, lo->valuedouble, hi->valuedouble, name);
            if (!sm->out_range && !(sm->out_range = calloc(2 * n, sizeof *sm->out_range)))
                return TS_ENOMEM;
            sm->out_range[2 * i] = lo->valuedouble;
            sm->out_range[2 * i + 1] = hi->valuedouble;
        }
    }
    sm->m.outputs = sm->outputs;
    sm->m.out_range = sm->out_range;
    return TS_OK;
}

static int s_statuses(s_model *sm, const cJSON *a, char *err, size_t errlen)
{
    size_t n = a ? (size_t)cJSON_GetArraySize(a) : 1;
    if (a && (!cJSON_IsArray(a) || n == 0))
        return BAD("'statuses' must be a non-empty array of names, the normal outcome first "
                   "(e.g. [\"ok\", \"diverged\"])");
    if (n > 64)
        return BAD("'statuses': %zu names, at most 64", n);
    if (!(sm->statuses = calloc(n, sizeof *sm->statuses)))
        return TS_ENOMEM;
    if (!a) {
        if (!(sm->statuses[0] = strdup("ok")))
            return TS_ENOMEM;
        sm->m.nstatuses = 1;
    }
    size_t i = 0;
    for (const cJSON *e = a ? a->child : NULL; e; e = e->next, i++) {
        if (!cJSON_IsString(e) || !manifest_name_ok(e->valuestring, 0))
            return BAD("statuses[%zu] must be a name of letters, digits or '_'", i);
        /* the names tsimoa itself stores for a row that failed ("lost": its
         * worker died on it; invalid_output: an output out of its range):
         * a model outcome of that name would count such rows as flown */
        if (model_status_is_failure(e->valuestring))
            return BAD("statuses[%zu]: '%s' is reserved for rows that fail (failed, error, "
                       "invalid_input, invalid_output, lost): use another name", i,
                       e->valuestring);
        /* results, exports and plots write "ok" for a row of the normal
         * outcome (statuses[0], whatever its name): "ok" as another outcome
         * would be one word for two outcomes */
        if (i > 0 && strcmp(e->valuestring, "ok") == 0)
            return BAD("statuses[%zu]: 'ok' is what results and exports write for the normal "
                       "outcome (statuses[0], '%s'): name this outcome otherwise, or put "
                       "\"ok\" first", i, sm->statuses[0]);
        for (size_t k = 0; k < i; k++)
            if (strcmp(sm->statuses[k], e->valuestring) == 0)
                return BAD("statuses[%zu]: '%s' is given twice", i, e->valuestring);
        if (!(sm->statuses[i] = strdup(e->valuestring)))
            return TS_ENOMEM;
        sm->m.nstatuses = i + 1;
    }
    sm->m.statuses = (const char *const *)sm->statuses;
    return TS_OK;
}

/* The digest: SHA-256 of the manifest's bytes, then per file a NUL, its
 * name relative to the manifest's directory, a NUL and its bytes. */
static int s_digest(s_model *sm, const char *text, size_t len, char *err, size_t errlen)
{
    struct sha256_ctx ctx;
    uint8_t d[SHA256_DIGEST_SIZE];
    sha256_init(&ctx);
    sha256_update(&ctx, len, (const uint8_t *)text);
    for (size_t i = 0; i < sm->src.nfiles; i++) {
        FILE *f = fopen(sm->src.files[i], "rb");
        uint8_t buf[65536];
        size_t r;
        if (!f)
            return BAD("cannot read %s for the model's digest: %s", sm->src.files[i],
                       strerror(errno));
        /* the name as the manifest gives it, not where the directory is:
         * the same model installed elsewhere has the same digest */
        const char *name = sm->src.files[i];
        size_t dl = strlen(sm->src.dir);
        if (strncmp(name, sm->src.dir, dl) == 0 && name[dl] == '/')
            name += dl + 1;
        sha256_update(&ctx, 1, (const uint8_t *)"");
        sha256_update(&ctx, strlen(name) + 1, (const uint8_t *)name);
        while ((r = fread(buf, 1, sizeof buf, f)) > 0)
            sha256_update(&ctx, r, buf);
        int bad = ferror(f);
        fclose(f);
        if (bad)
            return BAD("reading %s for the model's digest failed", sm->src.files[i]);
    }
    sha256_digest(&ctx, sizeof d, d);
    for (size_t i = 0; i < sizeof d; i++)
        snprintf(sm->src.digest + 2 * i, 3, "%02x", d[i]);
    return TS_OK;
}

/* The manifest's own checks, then its protocol's. */
static int s_parse(s_model *sm, const cJSON *root, const char *base, char *err, size_t errlen)
{
    static const char *const known[] = { "name", "help", "inputs", "outputs", "statuses", "run",
                                         NULL };
    const char *name, *help;
    int rc;
    if (!cJSON_IsObject(root))
        return BAD("a manifest is one JSON object {\"name\": ..., \"inputs\": [...], "
                   "\"outputs\": [...], \"run\": {...}}");
    if ((rc = s_fields(root, "manifest", known, err, errlen)) ||
        (rc = s_str(root, "name", "manifest", 1, &name, err, errlen)) ||
        (rc = s_str(root, "help", "manifest", 0, &help, err, errlen)))
        return rc;
    if (!manifest_name_ok(name, 1))
        return BAD("name '%s' must be 1 to %d letters, digits, '_' or '-'", name,
                   MODEL_MAX_NAME - 1);
    if (strcmp(name, base) != 0)
        return BAD("the file is %s.json but the model is named '%s': rename the file to "
                   "%s.json or the model to '%s'", base, name, name, base);
    if (!(sm->m.name = strdup(name)) || !(sm->m.help = strdup(help)))
        return TS_ENOMEM;
    if ((rc = s_inputs(sm, cJSON_GetObjectItemCaseSensitive(root, "inputs"), err, errlen)) ||
        (rc = s_outputs(sm, cJSON_GetObjectItemCaseSensitive(root, "outputs"), err, errlen)) ||
        (rc = s_statuses(sm, cJSON_GetObjectItemCaseSensitive(root, "statuses"), err, errlen)))
        return rc;

    const cJSON *run = cJSON_GetObjectItemCaseSensitive(root, "run");
    const cJSON *proto = run ? cJSON_GetObjectItemCaseSensitive(run, "protocol") : NULL;
    char names[128];
    model_protocol_names(names, sizeof names);
    if (!cJSON_IsObject(run) || !cJSON_IsString(proto))
        return BAD("'run' must be an object with a \"protocol\" (one of: %s)", names);
    sm->src.proto = model_protocol_find(proto->valuestring);
    if (!sm->src.proto)
        return BAD("run.protocol: unknown protocol '%s' (known: %s)", proto->valuestring, names);
    if (!(sm->src.run = cJSON_Duplicate(run, 1)))
        return TS_ENOMEM;
    sm->m.src = &sm->src;
    return sm->src.proto->parse(run, &sm->m, &sm->src, err, errlen);
}

int manifest_read(const char *path, model_t **out, char *err, size_t errlen)
{
    char *text = NULL;
    size_t len = 0;
    char msg[TS_ERRLEN];
    int rc;
    *out = NULL;
    if ((rc = s_slurp(path, MODEL_MAX_MANIFEST, &text, &len, err, errlen)) != TS_OK)
        return rc;
    if (strlen(text) != len) {
        free(text);
        return ts_err(err, errlen, TS_EINVAL, "%s: a NUL byte in the file: a manifest is JSON text",
                      path);
    }
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithOpts(text, &end, 1);
    if (!root) {
        int line, col;
        size_t off = end ? (size_t)(end - text) : 0;
        s_position(text, off, &line, &col);
        char near[24];
        size_t k = 0;
        for (; k < sizeof near - 1 && text[off + k] && text[off + k] != '\n'; k++)
            near[k] = text[off + k];
        near[k] = '\0';
        rc = ts_err(err, errlen, TS_EINVAL,
                    "%s:%d:%d: JSON syntax error %s%s%s: fix the JSON there (a missing comma, "
                    "quote or bracket?)", path, line, col, k ? "at '" : "at the end of the file",
                    near, k ? "'" : "");
        free(text);
        return rc;
    }
    if (json_text_check(text, len, msg, sizeof msg) != TS_OK) {
        cJSON_Delete(root);
        free(text);
        return ts_err(err, errlen, TS_EINVAL, "%s: %s", path, msg);
    }

    s_model *sm = calloc(1, sizeof *sm);
    const char *slash = strrchr(path, '/');
    const char *file = slash ? slash + 1 : path;
    size_t blen = strlen(file);
    char base[MODEL_MAX_NAME + 8];
    if (blen > 5 && strcmp(file + blen - 5, ".json") == 0 && blen - 5 < sizeof base) {
        memcpy(base, file, blen - 5);
        base[blen - 5] = '\0';
    } else {
        snprintf(base, sizeof base, "%s", "?");
    }
    if (!sm || !(sm->src.path = strdup(path)) ||
        !(sm->src.dir = slash ? strndup(path, (size_t)(slash - path) ? (size_t)(slash - path) : 1)
                              : strdup("."))) {
        rc = ts_err(err, errlen, TS_ENOMEM, "%s: out of memory", path);
    } else if ((rc = s_parse(sm, root, base, msg, sizeof msg)) != TS_OK) {
        rc = ts_err(err, errlen, rc == TS_ENOMEM ? TS_ENOMEM : TS_EINVAL, "%s: %s", path,
                    rc == TS_ENOMEM ? "out of memory" : msg);
    } else if ((rc = s_digest(sm, text, len, msg, sizeof msg)) != TS_OK) {
        rc = ts_err(err, errlen, rc, "%s: %s", path, msg);
    }
    cJSON_Delete(root);
    free(text);
    if (rc != TS_OK) {
        manifest_free(sm ? &sm->m : NULL);
        return rc;
    }
    *out = &sm->m;
    return TS_OK;
}
