/* report_int.h - helpers shared by report.c and report_campaign.c (not
 * an API). */
#ifndef TS_REPORT_INT_H
#define TS_REPORT_INT_H

#include "core/report.h"
#include "num/stats.h"

/* Has a row of status index st a result? A status the model names does
 * (0 = normal, 1.. the model's other outcomes); a row that failed (a
 * stored status the model does not name, e.g. "failed", "lost",
 * "invalid_input", "invalid_output": index nstatuses) or has no result
 * (< 0) does not. A failed row's finite outputs (a row failed as
 * invalid_output keeps its other outputs) still enter the statistics. */
static inline int report_int_has_result(int st, size_t nstatuses)
{
    return st >= 0 && (size_t)st < nstatuses;
}

/* report_req.c: the study's requirements while rows arrive: rows meeting
 * every bound, rows meeting each bound, and the miss from each target
 * (signed and absolute). A plain struct so report_acc embeds it. */
typedef struct {
    const study_requirements *r;
    double n;                       /* rows added (failed ones included) */
    double all;                     /* rows meeting every bound */
    double meet[STUDY_MAX_REQS];    /* rows meeting bound k */
    stats_acc miss[STUDY_MAX_REQS]; /* output - target */
    stats_acc amiss[STUDY_MAX_REQS];/* |output - target| */
} report_req;

void report_req_init(report_req *q, const study_requirements *r);
/* One row's outputs and status (0 = normal; a failed row meets nothing). */
void report_req_add(report_req *q, const double *out, int status);
void report_req_merge(report_req *q, const report_req *b);
/* The "reliability" section (when there are bounds) and the "miss"
 * section (when the spec gave targets) into sec; problems as notes. */
void report_req_sections(const report_req *q, const model_t *m, cJSON *sec, cJSON *rep);

/* report_acc.c: the accumulators of a span of rows, added in row order
 * (one allocation: the arrays follow the struct). */
typedef struct {
    uint64_t n;            /* rows with a result (report_int_has_result) */
    uint64_t *status_n;    /* nstatuses + 1 (the last: rows that failed) */
    uint64_t *failed_nv;   /* per response: failed rows without a finite value */
    stats_acc *acc;        /* per response */
    stats_foot fp;         /* LifeSat: landing footprint about the target */
    report_req req;        /* requirements (the landing area by default) and targets */
} report_part;

/* What report.c reads of a finished accumulator (report_acc_total). */
typedef struct {
    const study_t *s;
    const model_t *m;
    size_t nresp;
    const int *ridx;       /* output index of each response (-1: none) */
    int foot;              /* the footprint is kept */
} report_layout;

/* The design kinds' accumulator (core/report_design.h) fed with the
 * rows, NULL for other kinds. */
struct report_design *report_acc_design(report_acc *a);
/* Merge every block into the total (in block order) and give it; the
 * accumulator takes no more rows afterwards. NULL if out of memory. */
const report_part *report_acc_total(report_acc *a, report_layout *lay);
/* Percentiles of every response at the fractions p[np] into
 * out[i * np + j], have[i] = 1 where response i has them: exact, the values
 * select_percentiles gives over the response's finite values of rows with
 * a result, found from the histograms kept while rows arrived and one
 * sequential pass over the rows (more only where a histogram bucket holds
 * more than RACC_CAP values). Only sampled kinds keep histograms (have[]
 * all 0 otherwise). Errors of the row source are passed on. */
/* tap (may be NULL) sees every batch of rows the first pass reads, in
 * row order (rows first .. first+n-1, outputs out[n * nout], statuses):
 * report_sampled_tap keeps the sensitivity's rows from it, so they are
 * not read again. */
typedef void (*report_tap_fn)(void *tctx, uint64_t first, size_t n, const double *out,
                              size_t nout, const int *status);
int report_acc_percentiles(report_acc *a, report_rows_fn rows, void *ctx, report_tap_fn tap,
                           void *tctx, const double *p, size_t np, double *out, int *have,
                           char *err, size_t errlen);

/* The "counts" object of a report from a part: rows, with_result,
 * failed (when some failed) and the rows of each model status. */
void report_int_counts(cJSON *rep, const model_t *m, const report_part *acc, uint64_t nrows);
/* Response i's failed rows without a finite value (left out of its
 * statistics) as stats section stats's "failed", when there are some. */
void report_int_failed(cJSON *stats, const report_part *acc, size_t i);
/* A new report object: kind, study, study_kind, model, title, sections. */
cJSON *report_int_new(const study_t *s);
/* Append a formatted note to rep's "notes". */
void report_int_note(cJSON *rep, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* report_sampled.c: the input correlations and sensitivity sections of an
 * mc, lhs or qmc study over its first study_sensitivity_rows rows (read
 * through rows; nothing when rows is NULL). sp (may be NULL) holds the
 * columns made beforehand by report_sampled_new, with the responses of
 * the rows report_sampled_tap was given; the rest are read. */
typedef struct report_sampled report_sampled;
/* The columns of the sensitivity's rows, NULL when the study has no
 * sensitivity or no memory for them (report_int_sampled then says so). */
report_sampled *report_sampled_new(const study_t *s);
void report_sampled_tap(void *sp, uint64_t first, size_t n, const double *out, size_t nout,
                        const int *status);
void report_sampled_destroy(report_sampled **sp);
void report_int_sampled(const study_t *s, report_sampled *sp, report_rows_fn rows, void *ctx,
                        cJSON *sec, cJSON *rep);
#endif
