/* report_design.h - the design kinds' part of the study report (oa,
 * robust, taylor, sobol; core/report.h): what their tables need, kept as
 * rows arrive in any order, and the tables built from it. Not an API:
 * report_acc embeds one (core/report_acc.c), report_build reads it.
 *
 * What is kept, so the tables are the same bits whatever the order:
 *  - oa, taylor, sobol: each row's response values and status at its row
 *    number (N runs x responses doubles: an orthogonal array or factorial
 *    is a few hundred runs, Taylor 2k+1, Sobol N(k+2)). The ANOVA needs
 *    each run's value, not only level sums: its error is the sum of
 *    squared residuals of the additive model (num/anova.h) and its data
 *    description has the median. At the end the level sums, the ANOVA of
 *    every response (interaction columns included), the weighted means,
 *    the Taylor estimate and the Sobol indices are taken in row order from
 *    these, exactly as from the rows read back.
 *  - robust (inner x outer): an inner row's outer rows are kept (its
 *    response values only) until the last of them comes; the row is then
 *    reduced in outer-row order to what the tables need per response: the
 *    count of finite values, mean, sigma and each SN ratio (robust_row,
 *    num/robust.h), the plain and probability-weighted means, the outer
 *    flights without a value; the values are freed. Memory: the inner
 *    rows in flight, plus a few doubles per inner row and response.
 * The read-back path (report_build without complete accumulators) feeds
 * the same structure from the stored rows in row order, so both give the
 * same tables bit for bit. */
#ifndef TS_REPORT_DESIGN_H
#define TS_REPORT_DESIGN_H

#include <stddef.h>
#include <stdint.h>
#include <cjson/cJSON.h>
#include "core/study.h"

typedef struct report_design report_design;

/* Whether study s has design tables (kinds oa, robust, taylor, sobol). */
int report_design_kind(const study_t *s);
/* The accumulator of study s (which must outlive it). NULL on allocation
 * failure, with a message. */
report_design *report_design_new(const study_t *s, char *err, size_t errlen);
void report_design_destroy(report_design **d);
/* Rows first .. first+n-1 (out[i * nout + j], nout >= the model's
 * outputs; status[i] < 0: no result, its values are ignored; status NULL:
 * all normal), in any order; a row given again is ignored. TS_ENOMEM (the
 * accumulator lost the rows). */
int report_design_add(report_design *d, uint64_t first, size_t n, const double *out, size_t nout,
                      const int *status);
/* Every row of the study was given. */
int report_design_complete(const report_design *d);
/* The kind's sections into sec (anova and weighted means; robust;
 * taylor; sobol), problems as notes of rep (and, last, the design rows
 * without a result). d must be complete. */
void report_design_sections(const report_design *d, cJSON *sec, cJSON *rep);

#endif
