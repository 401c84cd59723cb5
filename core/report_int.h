/* report_int.h - helpers shared by report.c and report_campaign.c (not
 * an API). */
#ifndef TS_REPORT_INT_H
#define TS_REPORT_INT_H

#include "core/report.h"
#include "num/stats.h"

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

/* A new report object: kind, study, study_kind, model, title, sections. */
cJSON *report_int_new(const study_t *s);
/* Append a formatted note to rep's "notes". */
void report_int_note(cJSON *rep, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* report_sampled.c: the input correlations and sensitivity sections of an
 * mc, lhs or qmc study (read through rows; nothing when rows is NULL or the
 * study has more than REPORT_SAMPLED_MAX input and output values). */
#define REPORT_SAMPLED_MAX 50000000.0
void report_int_sampled(const study_t *s, report_rows_fn rows, void *ctx, cJSON *sec, cJSON *rep);
#endif
