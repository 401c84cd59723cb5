/* optspec.h - the JSON specs of the `explore` and `optimize` study kinds
 * (docs/STUDY.md, "Design decisions"): parse one into an outer-array
 * evaluator (outer.h) plus either a compromise DSP (cdsp.h) or an
 * exploration plan (explore.h). The optspec_t owns every string and array
 * the inner structs point at. Pure: no I/O. */
#ifndef TS_OPTSPEC_H
#define TS_OPTSPEC_H

#include "core/cdsp.h"
#include "core/explore.h"
#include "core/outer.h"

#include <stddef.h>

#define OPTSPEC_MAX_BYTES (1u << 20)

typedef enum { OPTSPEC_OPTIMIZE = 0, OPTSPEC_EXPLORE = 1 } optspec_kind;

typedef struct optspec optspec_t;

/* Parse len bytes of JSON. 0 with *out set, or TS_EINVAL / TS_ENOTFOUND /
 * TS_ELIMIT with a message naming the field and the fix. */
int optspec_parse(const char *json, size_t len, optspec_t **out, char *err, size_t errlen);
void optspec_destroy(optspec_t **s);

optspec_kind optspec_kind_of(const optspec_t *s);
const char *optspec_name(const optspec_t *s);
/* The evaluator (both kinds). */
const outer_spec *optspec_outer(const optspec_t *s);
/* Response names, as the spec gave them (index = response index). */
const char *optspec_response_name(const optspec_t *s, size_t i);
/* OPTSPEC_OPTIMIZE: the problem; NULL otherwise. */
const cdsp_problem *optspec_cdsp(const optspec_t *s);
/* OPTSPEC_EXPLORE: the plan; NULL otherwise. */
const explore_plan *optspec_explore(const optspec_t *s);

/* The evaluator as a cdsp_eval_fn / explore callback (ctx = the optspec). */
int optspec_eval(void *ctx, const double *x, double *r, char *err, size_t errlen);

/* For a broker driver. The spec text (malloc'd, NUL-terminated; the
 * caller frees) of an ordinary "oa" study in the designs library's format
 * (docs/STUDY.md) that flies this spec's outer array at point x: nominal
 * = the spec's nominal with the variables (or exploration factors) set to
 * x, the noise factors with their spreads (% spreads stay % of the
 * point's value) on their L27 columns, responses = the outputs used. Its
 * rows are outer_rows() of the same point up to the last bit of the %
 * spreads' decimal form. TS_ENOMEM / TS_EINVAL with a message. */
int optspec_point_spec(const optspec_t *s, const double *x, const char *name, char **json,
                       char *err, size_t errlen);

/* The evaluated points as JSON text for a driver's stored state:
 * {"x": [[...], ...], "r": [[...], ...]}, numbers round-tripping exactly
 * (NaN as null). *json malloc'd. */
int optspec_history_write(const cdsp_history *h, size_t nvars, size_t nresp, char **json,
                          char *err, size_t errlen);

/* Read it back: *x (n x nvars) and *r (n x nresp) malloc'd, *n set.
 * TS_EINVAL when the text or a row's width is wrong. */
int optspec_history_read(const char *json, size_t len, size_t nvars, size_t nresp, double **x,
                         double **r, size_t *n, char *err, size_t errlen);

#endif
