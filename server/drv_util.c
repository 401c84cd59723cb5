/* drv_util.c - see drv_util.h. */
#include "server/drv_util.h"

#include <math.h>
#include <string.h>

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
