/* report_int.h - helpers shared by report.c and report_campaign.c (not
 * an API). */
#ifndef TS_REPORT_INT_H
#define TS_REPORT_INT_H

#include "core/report.h"

/* A new report object: kind, study, study_kind, model, title, sections. */
cJSON *report_int_new(const study_t *s);
/* Append a formatted note to rep's "notes". */
void report_int_note(cJSON *rep, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
#endif
