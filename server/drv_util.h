/* drv_util.h - small helpers shared by the composite-study drivers:
 * building report tables and reading statistics back from a child's. */
#ifndef TS_DRV_UTIL_H
#define TS_DRV_UTIL_H

#include <cjson/cJSON.h>

/* {"kind": "report", "title": title, "source": source, "items": []}; NULL
 * if out of memory. */
cJSON *drv_report(const char *title, const char *source);
/* Add a number, or null when x is not finite. */
void drv_add_num(cJSON *o, const char *key, double x);
/* From a study's tables (agg_tables' layout, or any "stats" item with a
 * "name"), the field what ("mean", "sd") of the response; NaN if absent. */
double drv_stat(const cJSON *tables, const char *response, const char *what);

#endif
