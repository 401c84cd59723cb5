/* drv_util.c - see drv_util.h. */
#include "server/drv_util.h"

#include <math.h>
#include <string.h>

cJSON *drv_report(const char *title, const char *source)
{
    cJSON *r = cJSON_CreateObject();
    if (!r)
        return NULL;
    cJSON_AddStringToObject(r, "kind", "report");
    cJSON_AddStringToObject(r, "title", title ? title : "");
    cJSON_AddStringToObject(r, "source", source ? source : "");
    if (!cJSON_AddArrayToObject(r, "items")) {
        cJSON_Delete(r);
        return NULL;
    }
    return r;
}

void drv_add_num(cJSON *o, const char *key, double x)
{
    if (isfinite(x))
        cJSON_AddNumberToObject(o, key, x);
    else
        cJSON_AddNullToObject(o, key);
}

static double s_find(const cJSON *j, const char *response, const char *what, int depth)
{
    if (!j || depth > 8)
        return NAN;
    if (cJSON_IsObject(j)) {
        const cJSON *k = cJSON_GetObjectItemCaseSensitive(j, "kind");
        const cJSON *n = cJSON_GetObjectItemCaseSensitive(j, "name");
        if (cJSON_IsString(k) && strcmp(k->valuestring, "stats") == 0 && cJSON_IsString(n) &&
            strcmp(n->valuestring, response) == 0) {
            const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, what);
            return cJSON_IsNumber(v) ? v->valuedouble : NAN;
        }
    }
    for (const cJSON *c = j->child; c; c = c->next) {
        double v = s_find(c, response, what, depth + 1);
        if (!isnan(v))
            return v;
    }
    return NAN;
}

double drv_stat(const cJSON *tables, const char *response, const char *what)
{
    return s_find(tables, response, what, 0);
}
