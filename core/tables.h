/* tables.h - text tables of the analysis results in the report's layout,
 * rendered from their cJSON form, so the client prints exactly what the
 * broker sends (kind "stats", "anova", "robust", "welch", "repeats", "footprint",
 * "reliability", "oat", "sobol", "taylor", "sn", and "report", a titled
 * list of those). ANOVA follows Table 4.9 (description of data, then
 * Source / f / SS / V / F / SS' / P / confidence, with p added);
 * robust follows Tables 4.12-4.14 and Minitab's response tables.
 * Unavailable numbers (JSON null) print as "-". Writes only to the stream
 * it is given. */
#ifndef TS_TABLES_H
#define TS_TABLES_H

#include <stdio.h>
#include <cjson/cJSON.h>

/* Render obj to out. TS_EINVAL if obj has no known "kind" (nothing is
 * written then), TS_EIO if writing fails. */
int tables_render(const cJSON *obj, FILE *out);

/* The same into a new NUL-terminated string (free() it); NULL on failure. */
char *tables_render_string(const cJSON *obj);

#endif
