/* study_json.c - the spec parser's JSON helpers: typed field access that
 * names the JSON path in every error, the unknown-field check, output and
 * factor lookups; see study_int.h. */
#include "core/study.h"

#include "base/err.h"
#include "core/study_int.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define EINV(...) ts_err(err, errlen, TS_EINVAL, __VA_ARGS__)

/* Refuse keys of obj not in the NULL-terminated list. Keys starting with
 * "x-" and "comment" are free for notes. */
int study_json_keys(const cJSON *obj, const char *path, const char *const *keys,
                        char *err, size_t errlen)
{
    const cJSON *it;
    cJSON_ArrayForEach(it, obj) {
        int ok = 0;
        char list[512] = "";
        if (!it->string)
            continue;
        if (strncmp(it->string, "x-", 2) == 0 || strcmp(it->string, "comment") == 0)
            continue;
        for (size_t i = 0; keys[i]; i++)
            if (strcmp(it->string, keys[i]) == 0)
                ok = 1;
        if (ok)
            continue;
        for (size_t i = 0; keys[i]; i++) {
            size_t l = strlen(list);
            snprintf(list + l, sizeof list - l, "%s%s", i ? ", " : "", keys[i]);
        }
        return EINV("%s%s%s: unknown field (known fields: %s)", path, *path ? "." : "",
                    it->string, list);
    }
    return TS_OK;
}

static int s_key_cmp(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

/* Refuse a key given twice in any object of the tree: the parser reads the
 * first and would silently drop the second. */
int study_json_dupkeys(const cJSON *node, const char *path, char *err, size_t errlen)
{
    const cJSON *it;
    int i = 0, n = cJSON_GetArraySize(node), rc = TS_OK;
    if (cJSON_IsObject(node) && n > 1) {
        const char **k = malloc((size_t)n * sizeof *k);
        if (!k)
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
        cJSON_ArrayForEach(it, node)
            k[i++] = it->string ? it->string : "";
        qsort(k, (size_t)n, sizeof *k, s_key_cmp);
        for (i = 1; i < n && !rc; i++)
            if (strcmp(k[i - 1], k[i]) == 0)
                rc = EINV("%s%s%s is given twice: keep one (the second would be ignored)", path,
                          *path ? "." : "", k[i]);
        free(k);
        if (rc)
            return rc;
    }
    i = 0;
    cJSON_ArrayForEach(it, node) {
        char sub[256];
        if (!cJSON_IsObject(it) && !cJSON_IsArray(it)) {
            i++;
            continue;
        }
        if (cJSON_IsObject(node))
            snprintf(sub, sizeof sub, "%s%s%s", path, *path ? "." : "", it->string ? it->string : "");
        else
            snprintf(sub, sizeof sub, "%s[%d]", path, i);
        i++;
        if ((rc = study_json_dupkeys(it, sub, err, errlen)))
            return rc;
    }
    return TS_OK;
}

/* Fetch a finite number; *v untouched when absent and !required. */
int study_json_number(const cJSON *obj, const char *key, const char *path, int required,
                    double *v, int *present, char *err, size_t errlen)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (present)
        *present = it != NULL;
    if (!it) {
        if (required)
            return EINV("%s.%s is missing (give a number)", path, key);
        return TS_OK;
    }
    if (!cJSON_IsNumber(it) || !isfinite(it->valuedouble))
        return EINV("%s.%s must be a finite number", path, key);
    *v = it->valuedouble;
    return TS_OK;
}

int study_json_string(const cJSON *obj, const char *key, const char *path, int required,
                    const char **v, char *err, size_t errlen)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!it) {
        if (required)
            return EINV("%s%s%s is missing (give a string)", path, *path ? "." : "", key);
        return TS_OK;
    }
    if (!cJSON_IsString(it) || !it->valuestring)
        return EINV("%s%s%s must be a string", path, *path ? "." : "", key);
    *v = it->valuestring;
    return TS_OK;
}

/* An integer in [lo, hi]. */
int study_json_integer(const cJSON *obj, const char *key, const char *path, int required,
                     double lo, double hi, double *v, int *present, char *err, size_t errlen)
{
    int rc = study_json_number(obj, key, path, required, v, present, err, errlen);
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (rc || !it)
        return rc;
    if (*v != floor(*v) || *v < lo || *v > hi) {
        char got[32];
        /* an integer in full: %g would show 2^53 as 9.0072e+15 */
        if (*v == floor(*v) && fabs(*v) < 1e18)
            snprintf(got, sizeof got, "%.0f", *v);
        else
            snprintf(got, sizeof got, "%g", *v);
        return EINV("%s.%s must be an integer from %.0f to %.0f (got %s)", path, key, lo, hi, got);
    }
    return TS_OK;
}

int study_json_name(char *dst, const char *src, const char *path, char *err, size_t errlen)
{
    size_t n = strlen(src);
    if (!src[0] || n >= STUDY_NAME_MAX)
        return EINV("%s must be 1 to %d bytes (got %zu; a letter outside ASCII takes 2 to 4 "
                    "bytes in UTF-8)", path, STUDY_NAME_MAX - 1, n);
    /* a newline or an escape sequence would break every listing of studies
     * and reach the terminal of whoever lists them */
    for (size_t i = 0; i < n; i++)
        if ((unsigned char)src[i] < 0x20 || src[i] == 0x7f)
            return EINV("%s holds a control character (byte %zu is 0x%02x): give a name of "
                        "printable characters", path, i, (unsigned)(unsigned char)src[i]);
    snprintf(dst, STUDY_NAME_MAX, "%s", src);
    return TS_OK;
}
int study_utf8_cut(const char *s, size_t max)
{
    size_t n = strlen(s);
    if (n <= max)
        return (int)n;
    /* s[max] is the first byte left out: while it continues a character
     * (10xxxxxx), that character started before the cut; a character has
     * at most 3 continuation bytes (past that s is not UTF-8: cut at max) */
    n = max;
    for (int k = 0; k < 3 && n > 0 && ((unsigned char)s[n] & 0xc0) == 0x80; k++)
        n--;
    if (((unsigned char)s[n] & 0xc0) == 0x80)
        n = max;
    return (int)n;
}

int study_json_output(const study_t *s, const char *name, const char *path, char *err, size_t errlen)
{
    int o = model_output_index(s->model, name);
    if (o < 0) {
        char list[512] = "";
        for (size_t i = 0; i < s->model->noutputs; i++) {
            size_t l = strlen(list);
            snprintf(list + l, sizeof list - l, "%s%s", i ? ", " : "", s->model->outputs[i].name);
        }
        return EINV("%s: '%s' is not an output of model %s (outputs: %s)", path, name,
                    s->model->name, list);
    }
    return o;
}

int study_factor_named(const s_design *d, const char *name)
{
    for (size_t i = 0; i < d->d.nfactors; i++)
        if (strcmp(d->factors[i].name, name) == 0)
            return (int)i;
    return -1;
}
