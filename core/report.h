/* report.h - the study report: the one call the broker makes when a study
 * finishes, turning the parsed study (core/study.h) and its result rows
 * into the study's tables as one cJSON object (kind "report", rendered by
 * core/tables.c), and the comparison tables of a campaign from its
 * children's reports. Pure: no I/O, no globals.
 *
 * Two parts, so the broker never holds a million rows:
 *  - report_acc: streaming accumulators the broker keeps while results
 *    arrive, in any order (per response Welford statistics, status
 *    counts, the landing footprint for the LifeSat model, rows meeting
 *    the study's requirements, misses from its targets, histograms for
 *    the percentiles, and for the design kinds what their ANOVA, robust,
 *    Taylor and Sobol tables need: core/report_design.h), giving the
 *    same bits whatever the order;
 *  - report_build: at the end, the tables from the accumulators; a design
 *    study whose every row was given reads no row back; sampled studies
 *    read their rows in one sequential pass for the exact percentiles
 *    and the input correlations.
 *
 * What a report holds, by kind (the sections, in order):
 *   every kind    "stats" per response (percentiles for mc, lhs, qmc)
 *   mc, lhs, qmc  "footprint" (LifeSat model, about the study's target),
 *                 "reliability" (the share of rows meeting the study's
 *                 requirements: by default LifeSat's impact area) and
 *                 "miss" (when the spec gives targets)
 *   oa            "anova" of analysis.anova.response (pooling as asked), or
 *                 of every response when no ANOVA response is named
 *   robust        "robust" per response named by the SN list or the ANOVA
 *                 (Tables 4.12-4.14; the mean's target is the adjustment
 *                 target, else the first SN target of that response)
 *   taylor        "taylor" per response (Eq. 2.9)
 *   sobol         "sobol" per response (bootstrap: 200 resamples, the study seed)
 *   campaign      report_campaign: "repeats" per group (each child's n,
 *                 mean and sigma of every response, the group's average,
 *                 spread and standard error of those: Table 4.6's layout),
 *                 "welch" for compare, "oat" for a group
 *                 whose children each disperse one factor (Table 4.8), with
 *                 the all-at-once SS_T of a child of another group that
 *                 disperses several factors, if there is one
 * A section that cannot be computed (a failed row in an OA, a constant
 * response) becomes a note in "notes" naming the reason, not a failure. */
#ifndef TS_REPORT_H
#define TS_REPORT_H

#include <stddef.h>
#include <stdint.h>
#include <cjson/cJSON.h>
#include "core/study.h"

typedef struct report_acc report_acc;

/* Accumulators for study s (which must outlive them). NULL on allocation
 * failure, with a message. */
report_acc *report_acc_new(const study_t *s, char *err, size_t errlen);
void report_acc_destroy(report_acc **a);
/* Rows first .. first+n-1: their outputs out[i * nout + j] (nout >= the
 * model's outputs; NaN where the model gave none) and status[i] their
 * model status index (0 = normal, < 0: the row has no result; status NULL:
 * all normal). Rows may come in any order and in any pieces: the tables
 * are the same bits (rows are kept in fixed blocks of row numbers, each
 * added in row order, the blocks merged in block order; see
 * report_acc.c). A row given again is ignored. TS_EINVAL if nout is too
 * small or the report was built; TS_ENOMEM (the accumulators are then
 * unusable, report_acc_failed). */
int report_acc_add_rows(report_acc *a, uint64_t first, size_t n, const double *out, size_t nout,
                        const int *status);
/* Rows given so far (with or without a result). */
uint64_t report_acc_count(const report_acc *a);
/* An allocation failed: the accumulators lost rows. */
int report_acc_failed(const report_acc *a);
/* The running statistics as a report object (kind "report": counts and a
 * "stats" section per response, plus the footprint once it has 2
 * points) of the rows of the blocks complete so far, e.g. for a status
 * query while the study runs. NULL on allocation failure. */
cJSON *report_acc_json(const report_acc *a);

/* Row source: fill out[n * noutputs] and status[n] for rows first ..
 * first + n - 1 (status -1: the row has no result). Return 0 or a
 * negative TS_E* code. */
typedef int (*report_rows_fn)(void *ctx, uint64_t first, size_t n, double *out, int *status);

/* The report of a finished (non-campaign) study. acc may be NULL: the
 * statistics are then computed from the rows, read in row order (the
 * same bits as accumulators fed in any order; so are they when acc of a
 * design kind has not been given every row). rows may be NULL when acc
 * is given and the kind needs none (single, oa, robust, taylor, sobol
 * with every row given; mc, lhs, qmc: then without percentiles). The
 * percentiles of a sampled study take one sequential pass over the rows
 * (exact: see report_acc.c). acc takes no rows afterwards. On success
 * *out is a new cJSON object the caller deletes. TS_EINVAL for a campaign
 * (use report_campaign), or when rows are needed and not given; errors
 * from the row source are passed on. */
int report_build(const study_t *s, report_acc *acc, report_rows_fn rows, void *ctx,
                 cJSON **out, char *err, size_t errlen);

/* The report of a campaign from its children's reports (child[i] is the
 * report of study_child_spec(s, i), NULL if that child did not finish). */
int report_campaign(const study_t *s, const cJSON *const *child, size_t nchild, cJSON **out,
                    char *err, size_t errlen);

/* The text tables of a report (or any analysis object): a new string the
 * caller frees, NULL on failure. Same as tables_render_string. */
char *report_text(const cJSON *rep);

#endif
