/* study_int.h - the inside of a study_t, shared by study.c (parse and
 * validate the top level), study_json.c, study_design.c and
 * study_analysis.c (the parts of the spec), study_rows.c (row generation)
 * and study_child.c (campaign and robust child specs). Not for use outside
 * core/study*.c. */
#ifndef TS_STUDY_INT_H
#define TS_STUDY_INT_H

#include "num/oa.h"
#include "core/study.h"

#include <cjson/cJSON.h>
#include <gsl/gsl_qrng.h>

#define STUDY_MAX_RESPONSES 32

/* One design with the storage behind study_design's pointers. */
typedef struct {
    study_design d;          /* the public view */
    oa_t *oa;                /* OA kinds, else NULL */
    study_factor *factors;   /* nfactors */
    int *col_factor;         /* oa->ncols */
} s_design;

/* The quasi-random cursor: the generator and the index of the point it
 * will return next (kinds qmc and sobol with quasi-random points). */
typedef struct {
    gsl_qrng *q;
    uint64_t next;
    unsigned dim;
} s_cursor;

/* A campaign child: its group and its spec text. */
typedef struct {
    int group;
    char *text;
} s_child;

struct study {
    char name[STUDY_NAME_MAX];
    study_kind kind;
    const model_t *model;
    study_frame frame;
    double *nominal;         /* nparams */
    s_design design;         /* the (outer) design */
    s_design inner;          /* robust only */
    int has_inner;
    size_t nresp;
    char resp[STUDY_MAX_RESPONSES][STUDY_NAME_MAX];
    int resp_idx[STUDY_MAX_RESPONSES];
    study_analysis analysis;
    study_requirements req;
    char *text;              /* the spec as given, NUL-terminated */
    size_t textlen;
    char *canon;             /* cJSON_PrintUnformatted(root) */
    cJSON *root;             /* the parsed spec */
    uint64_t nrows;
    /* robust: inner level values replacing outer means, precomputed:
     * rvals[(inner * nout + f) * STUDY_MAX_LEVELS + level] */
    double *rvals;
    int *outer_ctrl;         /* outer factor -> inner factor with its param, or -1 */
    /* taylor */
    double *steps;           /* nfactors */
    /* campaign */
    size_t nchildren;
    s_child *children;
    size_t ngroups;
    char (*groups)[STUDY_NAME_MAX];
    study_compare compare;
    int has_compare;
    /* qmc / sobol */
    s_cursor *cur;
    /* correlated inputs (study_corr.c): the k x k matrix, which entries were
     * given, the non-zero pairs, the Cholesky factor (lower, row-major) and,
     * for lhs, the Iman-Conover strata ic[row * k + factor] */
    int has_corr;
    double *corr;
    unsigned char *corr_set;
    struct { int a, b; double r; } *corr_pairs;
    size_t ncorr;
    double *chol;
    uint32_t *ic;
};

#define STUDY_IC_MAX 10000000 /* entries of a correlated LHS's stratum table */

/* study_corr.c: parse "correlations" (after the factors and design) and
 * apply the Cholesky factor to a row's independent normal scores z[k]. */
int study_parse_correlations(study_t *s, const cJSON *c, char *err, size_t errlen);
void study_corr_apply(const study_t *s, double *z);

int study_rows_qmc_init(study_t *s, char *err, size_t errlen);

/* study_json.c: typed fields of obj at JSON path `path`; an absent
 * optional field leaves *v untouched (and *present 0). */
int study_json_keys(const cJSON *obj, const char *path, const char *const *keys, char *err,
                    size_t errlen);
int study_json_dupkeys(const cJSON *node, const char *path, char *err, size_t errlen);
int study_json_number(const cJSON *obj, const char *key, const char *path, int required,
                      double *v, int *present, char *err, size_t errlen);
int study_json_string(const cJSON *obj, const char *key, const char *path, int required,
                      const char **v, char *err, size_t errlen);
int study_json_integer(const cJSON *obj, const char *key, const char *path, int required,
                       double lo, double hi, double *v, int *present, char *err, size_t errlen);
int study_json_name(char *dst, const char *src, const char *path, char *err, size_t errlen);
/* The length of s cut to at most max bytes without splitting a UTF-8
 * character (for "%.*s"): a cut inside one backs off to its first byte. */
int study_utf8_cut(const char *s, size_t max);
/* The model output index of name, or a negative TS_E* code with a message. */
int study_json_output(const study_t *s, const char *name, const char *path, char *err,
                      size_t errlen);
/* Index of the factor called name in d, or -1. */
int study_factor_named(const s_design *d, const char *name);

/* study_design.c; study_factor_levels fills f's levels and weights for n
 * levels (normal and uniform: num/levels.h; other laws: Gauss, num/dist.h). */
int study_factor_levels(study_factor *f, int n, char *err, size_t errlen);
int study_parse_factors(study_t *s, const cJSON *arr, const char *path, int oa, s_design *d,
                        char *err, size_t errlen);
int study_parse_oa_design(study_t *s, const cJSON *des, const char *path, const char *fpath,
                          s_design *d, char *err, size_t errlen);
/* Every factor of d within its model input's bounds (see study_design.c). */
int study_check_factor_bounds(const study_t *s, const s_design *d, const char *path,
                              char *err, size_t errlen);
int study_parse_sampled_design(study_t *s, const cJSON *des, s_design *d, char *err,
                               size_t errlen);

/* study_law.c: refuse fields of f that dist `type` does not take; read a
 * law other than normal, truncated normal and uniform (mean: the given or
 * nominal mean, have_mean 1 when given) into law and check it. */
int study_law_keys(const cJSON *f, const char *path, int type, char *err, size_t errlen);
int study_parse_law(const cJSON *f, const char *path, int type, double mean, int have_mean,
                    dist_t *law, char *err, size_t errlen);

/* study_req.c: requirements, reliability, confidence and target at the
 * top level of root (and the model's defaults). */
int study_parse_requirements(study_t *s, const cJSON *root, char *err, size_t errlen);

/* study_analysis.c */
int study_parse_analysis(study_t *s, const cJSON *an, char *err, size_t errlen);
int study_child_build_campaign(study_t *s, const cJSON *root, const study_limits *lim,
                               char *err, size_t errlen);

#endif
