/* plot_effects.h - the data of main-effects plots from a finished study
 * (client/plot.h draws them): the robust tables' level means of the mean,
 * sigma and every SN ratio of a response over the inner array, and the
 * factors of an array study in the study's order with each level's code
 * and value (from the "level_values" of its report's ANOVA) and the response's
 * mean at each level, from the rows. */
#ifndef TS_PLOT_EFFECTS_H
#define TS_PLOT_EFFECTS_H

#include "client/plot.h"
#include "proto/proto.h"

#include <cjson/cJSON.h>
#include <stddef.h>

/* If the report `tables` has a robust section for response `resp`, draw
 * one panel per available characteristic (mean, sigma, each SN ratio) to
 * path, factors in the inner array's order with "code: value" tics, and
 * set *found = 1; *found = 0 (and nothing drawn) when it has none. */
int plot_effects_robust(const cJSON *tables, const char *resp, const char *path,
                        const char *title, int *found, char *err, size_t errlen);

/* The factors of an array study in the study's order, from the first
 * ANOVA section of `tables` whose factors carry "level_values": fac[k] gets the
 * name, the level values by code (coded = 1) and the mean of y at each
 * level over the rows whose input equals that value (NaN y skipped).
 * Storage: lev and mean hold maxf * maxl values each. Returns the number
 * of factors, 0 when the report has no such section (or a factor is not
 * among the rows' inputs). */
size_t plot_effects_design(const cJSON *tables, const proto_rows *r, const double *y,
                           plot_factor *fac, double *lev, double *mean, size_t maxf,
                           size_t maxl);

/* The level values of factor `name`, code 1 first, from the first ANOVA
 * section of `tables` that has them: the number of levels (at most maxl),
 * 0 when the report does not give them. */
size_t plot_effects_levels(const cJSON *tables, const char *name, double *lev, size_t maxl);

/* The index of the level in lev[nl] that v is (within 1e-9 relative, as
 * printed numbers read back), or nl for none. */
size_t plot_effects_code(const double *lev, size_t nl, double v);

#endif
