/* analyze_input.h - the input side of `tsimoa analyze`: load a CSV file,
 * number a factor column's levels, check the file against an orthogonal
 * array of the catalogue (--design). Messages name the file, line and
 * column. */
#ifndef TS_ANALYZE_INPUT_H
#define TS_ANALYZE_INPUT_H

#include <stddef.h>
#include "core/csv.h"

#include "num/oa.h"

/* Turn the message in err into "prefix: message", in place. */
void analyze_prefix(char *err, size_t len, const char *prefix);

/* Read and parse the CSV file at path (at most 256 MiB); NULL with a
 * message naming the file on failure. Free with csv_destroy. */
csv_t *analyze_load(const char *path, char *err, size_t errlen);

/* Level codes of CSV column col into code[nrows]: the distinct values in
 * ascending order are numbered 1..k (so codes 1..k stay as they are);
 * values[k] gets them, *nlev = k. A column that is not all numbers holds
 * text levels ('none', 'low', 'high'): numbered 1..k in the order they
 * first appear, values[l] = l + 1. TS_EINVAL for an empty cell or more
 * than ANOVA_MAXLEVELS values. */
int analyze_levels(const csv_t *c, int col, const char *path, int *code, double *values,
                   int *nlev, char *err, size_t errlen);

/* --design: factor f sits on array column fcol[f] (1-based). Fills
 * codes[f * n + run] from the array, puts y (nresp columns of n) in run
 * order, and checks the row count, the run column and any CSV column
 * named like a factor. */
int analyze_design(const char *design, const csv_t *c, const char *file, int nfac, char **fname,
                   char **fcol, int *codes, double *y, int nresp, char *err, size_t errlen);

#endif
