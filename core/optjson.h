/* optjson.h - the JSON form of `optimize` and `explore` answers, as the
 * broker stores them for a finished study (its tables) and the client
 * reads them back for `tsimoa results` and `tsimoa plot`:
 *
 *   {"kind": "report", "title": T, "source": S, "items": [ITEM]}
 *   cdsp ITEM: {"kind": "cdsp", "stopped", "iterations", "evaluations",
 *     "variables": [{name, value, lo, hi, start}], "responses": [{name, value}],
 *     "goals": [{name, target, scale, achievement, d_minus, d_plus, [unresolved]}],
 *     ["warning": the unresolved goals (cdsp.h) and the scale each needs],
 *     "constraints": [{name, value, min, max, enforced, violated}],
 *     "levels": [[goal names]], "z": [...],
 *     "history": [{iter, accepted, x: [...], z: [...], violation, delta}]}
 *   explore ITEM: {"kind": "explore", "factors": [{name, lo, hi, count}],
 *     "method", "responses": [names], "points": [{x: [...], r: [...]}]}
 *
 * Non-finite numbers are null. Pure: builds cJSON trees only. */
#ifndef TS_OPTJSON_H
#define TS_OPTJSON_H

#include "core/cdsp.h"
#include "core/optspec.h"

#include <cjson/cJSON.h>

/* The tables of an answer; NULL when out of memory. */
cJSON *optjson_cdsp(const optspec_t *s, const cdsp_result *res, const char *title);
cJSON *optjson_explore(const optspec_t *s, size_t n, const double *x, const double *r,
                       const char *title);

/* The first item of that kind in a report (or the object itself); NULL. */
const cJSON *optjson_item(const cJSON *tables, const char *kind);

#endif
