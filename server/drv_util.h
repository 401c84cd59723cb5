/* drv_util.h - helpers shared by the composite-study drivers: reading a
 * statistic back from a child's report. */
#ifndef TS_DRV_UTIL_H
#define TS_DRV_UTIL_H

#include <cjson/cJSON.h>

/* From a study's report, the field what ("mean", "sd") of the "stats"
 * section named response; NaN if absent. */
double drv_stat(const cJSON *tables, const char *response, const char *what);

#endif
