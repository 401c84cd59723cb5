/* run_plugin.c - protocol "plugin": a shared object exporting the
 * tsimoa_model table of include/tsimoa/model.h, loaded with dlopen when
 * the manifest is read and flown in process (run_batch, or run per row).
 *
 *     "run": {"protocol": "plugin", "library": "libmine.so"}
 *
 * The library is relative to the manifest's directory (or absolute). At
 * load: the table's abi must be TSIMOA_MODEL_ABI, and its name, inputs
 * (names, defaults, bounds), outputs and statuses must be the manifest's. */
#include "model/runner.h"

#include "base/err.h"
#include "include/tsimoa/model.h"

#include <dlfcn.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static int s_same(double a, double b)
{
    return a == b || (isnan(a) && isnan(b));
}

/* Bounds as a message gives them: min = max = 0 is none (the table's
 * "0, 0", a manifest without min and max). */
static const char *s_bounds(char *buf, size_t len, double min, double max)
{
    if (min == 0 && max == 0)
        snprintf(buf, len, "no bounds");
    else
        snprintf(buf, len, "bounds [%.17g, %.17g]", min, max);
    return buf;
}

/* The table must describe the manifest's model. */
static int s_match(const tsimoa_model *t, const model_t *m, const char *lib, char *err,
                   size_t errlen)
{
#define MISMATCH(...) ts_err(err, errlen, TS_EINVAL, __VA_ARGS__)
    const char *fix = "make the manifest and the library's table agree";
    if (!t->name || strcmp(t->name, m->name) != 0)
        return MISMATCH("%s is model '%s', the manifest '%s': %s", lib, t->name ? t->name : "?",
                        m->name, fix);
    if (t->ninputs != m->nparams || !t->inputs)
        return MISMATCH("%s has %zu inputs, the manifest %zu: %s", lib, t->ninputs, m->nparams, fix);
    for (size_t i = 0; i < m->nparams; i++) {
        const tsimoa_input *a = &t->inputs[i];
        const model_param *b = &m->params[i];
        if (!a->name || strcmp(a->name, b->name) != 0)
            return MISMATCH("%s: input %zu is '%s', in the manifest '%s': %s", lib, i + 1,
                            a->name ? a->name : "?", b->name, fix);
        if (!s_same(a->def, b->def) || !s_same(a->min, b->min) || !s_same(a->max, b->max)) {
            char ta[64], tb[64];
            return MISMATCH("%s: input %s has default %.17g, %s; the manifest %.17g, %s: %s", lib,
                            b->name, a->def, s_bounds(ta, sizeof ta, a->min, a->max), b->def,
                            s_bounds(tb, sizeof tb, b->min, b->max), fix);
        }
    }
    if (t->noutputs != m->noutputs || !t->outputs)
        return MISMATCH("%s has %zu outputs, the manifest %zu: %s", lib, t->noutputs, m->noutputs,
                        fix);
    for (size_t i = 0; i < m->noutputs; i++)
        if (!t->outputs[i].name || strcmp(t->outputs[i].name, m->outputs[i].name) != 0)
            return MISMATCH("%s: output %zu is '%s', in the manifest '%s': %s", lib, i + 1,
                            t->outputs[i].name ? t->outputs[i].name : "?", m->outputs[i].name, fix);
    size_t ns = t->nstatuses ? t->nstatuses : 1;
    if (ns != m->nstatuses || (t->nstatuses && !t->statuses))
        return MISMATCH("%s has %zu statuses, the manifest %zu: %s", lib, ns, m->nstatuses, fix);
    for (size_t i = 0; i < ns; i++) {
        const char *s = t->nstatuses ? t->statuses[i] : "ok";
        if (!s || strcmp(s, m->statuses[i]) != 0)
            return MISMATCH("%s: status %zu is '%s', in the manifest '%s': %s", lib, i + 1,
                            s ? s : "?", m->statuses[i], fix);
    }
    if (!t->run)
        return MISMATCH("%s: the table has no run function: set .run", lib);
    return TS_OK;
#undef MISMATCH
}

static int s_parse(const cJSON *run, model_t *m, model_source *src, char *err, size_t errlen)
{
    const cJSON *lib = cJSON_GetObjectItemCaseSensitive(run, "library");
    char path[PATH_MAX];
    struct stat st;
    for (const cJSON *c = run->child; c; c = c->next) {
        if (strcmp(c->string, "numbered") == 0)
            return ts_err(err, errlen, TS_EINVAL,
                          "run.numbered is a setting of protocol lines only (a plug-in is flown "
                          "in process, nothing to number): remove it");
        else if (strcmp(c->string, "protocol") != 0 && strcmp(c->string, "library") != 0)
            return ts_err(err, errlen, TS_EINVAL,
                          "run: unknown field '%s' for protocol plugin (known: protocol, library)",
                          c->string);
    }
    if (!cJSON_IsString(lib) || !lib->valuestring[0])
        return ts_err(err, errlen, TS_EINVAL,
                      "run.library is missing: add \"library\": \"libNAME.so\" (the shared object, "
                      "relative to the manifest's directory)");
    if (model_source_resolve(src, lib->valuestring, path, sizeof path) != TS_OK)
        return ts_err(err, errlen, TS_EINVAL, "run.library: path too long");
    if (stat(path, &st) != 0 || !S_ISREG(st.st_mode))
        return ts_err(err, errlen, TS_EINVAL,
                      "run.library: %s does not exist: build the library (cc -O2 -fPIC -shared "
                      "... -o %s) or fix the name", path, lib->valuestring);
    /* dlopen searches the system's directories for a name without a '/' */
    char abs[PATH_MAX + 2];
    snprintf(abs, sizeof abs, "%s%s", path[0] == '/' ? "" : "./", path);
    void *h = dlopen(abs, RTLD_NOW | RTLD_LOCAL);
    if (!h)
        return ts_err(err, errlen, TS_EINVAL, "run.library: cannot load %s: %s", path, dlerror());
    const tsimoa_model *t = dlsym(h, TSIMOA_MODEL_SYMBOL);
    int rc;
    if (!t) {
        rc = ts_err(err, errlen, TS_EINVAL,
                    "run.library: %s exports no '%s': define const tsimoa_model %s = "
                    "{ TSIMOA_MODEL_ABI, ... } (include <tsimoa/model.h>)", path,
                    TSIMOA_MODEL_SYMBOL, TSIMOA_MODEL_SYMBOL);
    } else if (t->abi != TSIMOA_MODEL_ABI) {
        rc = ts_err(err, errlen, TS_EINVAL,
                    "run.library: %s was built for model ABI %u, this tsimoa has ABI %d: rebuild "
                    "it against this tsimoa's <tsimoa/model.h>", path, t->abi, TSIMOA_MODEL_ABI);
    } else if ((rc = s_match(t, m, path, err, errlen)) == TS_OK) {
        m->check = t->check;
        m->run = t->run;
        m->run_batch = t->run_batch;
        src->conf = h;
        return model_source_add_file(src, path);
    }
    dlclose(h);
    return rc;
}

static void s_free(void *conf)
{
    if (conf)
        dlclose(conf);
}

const model_protocol model_protocol_plugin = {
    .name = "plugin",
    .parse = s_parse,
    .free_conf = s_free,
    .open = NULL, /* flown in process through m->run */
    .fly = NULL,
    .close = NULL,
};
