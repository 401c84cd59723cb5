/* agg.h - a study's statistics kept incrementally while its results
 * arrive: one Welford accumulator (count, mean, M2, min, max) per model
 * output over the rows that flew normally, and the count of failed rows
 * per status. Pure, no I/O. (Interim: core/stats.h's stats_acc does the
 * same and replaces this once it is in the tree.) */
#ifndef TS_AGG_H
#define TS_AGG_H

#include <stddef.h>
#include <stdint.h>

#include <cjson/cJSON.h>

#define AGG_MAX_OUT 64
#define AGG_MAX_STATUS 8

typedef struct {
    double n, mean, m2, min, max;
} agg_acc;

typedef struct {
    size_t nout;
    agg_acc acc[AGG_MAX_OUT];
    uint64_t nfailed;
    size_t nstatus;
    char status[AGG_MAX_STATUS][64];
    uint64_t status_n[AGG_MAX_STATUS];
} agg_t;

/* Start empty for nout outputs (at most AGG_MAX_OUT are kept). */
void agg_init(agg_t *a, size_t nout);
/* One row: status NULL (normal: outputs added; NaN outputs skipped) or
 * a failure status (counted). Can't fail. */
void agg_add(agg_t *a, const char *status, const double *out);

/* The tables of a finished study: {"kind": "report", "title": name,
 * "items": [{"kind": "stats", "name": output, "n", "mean", "sd", "min",
 * "max"} for each of idx[nidx], {"kind": "failures", ...}]}. Numbers that
 * need more rows are null. NULL if out of memory. */
cJSON *agg_tables(const agg_t *a, const char *title, const char *const *names,
                  const int *idx, size_t nidx, uint64_t rows_total);

#endif
