/* study.h - a study specification (JSON, docs/STUDY.md): parse and
 * validate it, then generate its rows, each a full model input vector.
 *
 * A study names a model, its nominal inputs, the dispersed factors and a
 * design (an orthogonal array, or a sample count and a seed); row i is a
 * pure function of (spec, i), so any worker may fly any row in any order
 * or batch. Composite studies (kind "campaign": repeated runs and a
 * comparison) have no rows of their own; they hand out child specs that
 * are run as ordinary studies. Pure: no I/O, no globals. A study_t is
 * immutable after study_parse except for an internal quasi-random cursor
 * (kinds qmc and sobol with "points": "sobol"/"halton"), so do not call
 * study_rows on one study_t from two threads at once. */
#ifndef TS_STUDY_H
#define TS_STUDY_H

#include "num/dist.h"
#include "model/model.h"

#include <stddef.h>
#include <stdint.h>

typedef struct study study_t;

/* Limits the caller configures (the broker's configuration). */
typedef struct {
    uint64_t max_rows;      /* refuse studies with more rows (default 10 000 000) */
    size_t max_spec_bytes;  /* refuse longer spec texts (default 1 MiB) */
    size_t max_children;    /* campaign children (default 1000) */
} study_limits;

#define STUDY_DEFAULT_MAX_ROWS 10000000ULL
#define STUDY_DEFAULT_MAX_SPEC_BYTES (1u << 20)
#define STUDY_DEFAULT_MAX_CHILDREN 1000u
#define STUDY_MAX_FACTORS 256  /* factors in one design: as many as a model has inputs */
#define STUDY_MAX_POOL 64      /* analysis.anova.pool names (an array has at most 63 columns) */
#define STUDY_MAX_LEVELS 16    /* levels of one factor */
#define STUDY_NAME_MAX 128
/* 2^53 - 1: the largest seed, sample count or repeat value; every integer
 * up to it is exact in a JSON number (a double), and 2^53 + 1 would read
 * as 2^53 */
#define STUDY_MAX_INTEGER 9007199254740991.0
#define STUDY_MAX_INTER 16     /* interactions in one ANOVA */

/* Fill lim with the defaults above. */
void study_limits_default(study_limits *lim);

typedef enum {
    STUDY_SINGLE = 0, /* one row: the nominal inputs */
    STUDY_OA,         /* one row per row of an orthogonal array */
    STUDY_MC,         /* Monte Carlo: `samples` random rows from `seed` */
    STUDY_LHS,        /* Latin hypercube: stratified per factor, random pairing */
    STUDY_QMC,        /* quasi-random points (GSL Sobol or Halton) through inverse CDFs */
    STUDY_TAYLOR,     /* nominal + central differences (Eq. 2.9): 1 + 2k rows */
    STUDY_SOBOL,      /* Saltelli design: A, B and k mixed blocks, N (k + 2) rows */
    STUDY_ROBUST,     /* inner array of control factors x outer array of noise */
    STUDY_CAMPAIGN,   /* no rows: children (repeats, comparisons, verification) */
    STUDY_EXPLORE,    /* no rows: one outer-array child per point (core/optspec.h) */
    STUDY_OPTIMIZE,   /* no rows: compromise DSP, children chosen as it goes (core/cdsp.h) */
    STUDY_NKINDS
} study_kind;

/* "oa", "mc", ... ; NULL for an out-of-range kind. */
const char *study_kind_name(study_kind k);
/* The known kinds as "single, oa, mc, ..." (for messages). */
const char *study_kind_list(void);

typedef enum { STUDY_FRAME_SPHERICAL = 0, STUDY_FRAME_CARTESIAN = 1 } study_frame;

typedef enum {
    STUDY_DIST_NORMAL = 0,  /* mean, sigma */
    STUDY_DIST_UNIFORM = 1, /* mean +- tolerance */
    STUDY_DIST_LEVELS = 2,  /* explicit level values (OA designs only) */
    STUDY_DIST_LAW = 3      /* any other law of num/dist.h, in `law` */
} study_dist;

/* One dispersed factor, as parsed and resolved. */
typedef struct {
    char name[STUDY_NAME_MAX]; /* the model input's name */
    int param;           /* its index in the model's inputs */
    study_dist dist;
    double mean;         /* resolved mean (nominal value unless given) */
    double spread;       /* normal: sigma; uniform: tolerance (absolute, at `mean`);
                            other laws: the standard deviation */
    dist_t law;          /* the law sampled (every dist but levels; normal and
                            uniform too, with p0 = mean, p1 = spread) */
    double spread_rel;   /* spread / |mean| when given in %, else 0 */
    int relative;        /* 1: the dispersion was given in % of the mean, so a
                            robust outer array keeps the % around the inner
                            row's value (Sec. 4.4); 0: absolute */
    int nlevels;         /* OA levels (2, 3, ...); 0 for sampled kinds */
    double levels[STUDY_MAX_LEVELS]; /* level values at `mean` (level 1 first) */
    double weights[STUDY_MAX_LEVELS]; /* the probability of each level: 1/n for
                            normal, uniform and explicit levels (the report's
                            equal-weight rules), the Gauss weights for other
                            laws (num/dist.h) */
    int column;          /* 0-based OA column it sits on, -1 for none */
} study_factor;

/* A design: the array (OA kinds) or the sample plan (sampled kinds), with
 * the factors it disperses. Robust studies have two: the inner (control
 * factors) and the outer (noise factors). */
typedef struct {
    char array[16];      /* "L27"; "" for sampled kinds */
    int runs;            /* OA rows, or 0 */
    int ncols;           /* OA columns, or 0 */
    const int *col_levels;   /* ncols: the levels of each column */
    const unsigned char *cells; /* runs x ncols, 0-based levels, row-major */
    int rotation;        /* the rotation index used (1 = default), 0 if columns given */
    size_t nfactors;
    const study_factor *factors;
    const int *col_factor;   /* ncols: factor index on that column, -1 unassigned */
    uint64_t samples;    /* sampled kinds: N */
    uint64_t seed;       /* sampled kinds */
    int points;          /* qmc/sobol: STUDY_POINTS_* */
    double step;         /* taylor: step as a multiple of each factor's sigma */
} study_design;

enum { STUDY_POINTS_RANDOM = 0, STUDY_POINTS_SOBOL = 1, STUDY_POINTS_HALTON = 2,
       STUDY_POINTS_REVERSEHALTON = 3 };

/* SN ratio forms (Eqs. 2.3-2.4 and the classic three). */
typedef enum {
    STUDY_SN_NOMINAL = 0,  /* nominal-the-best with target: -10 log10 mean (y - y0)^2 */
    STUDY_SN_NOMINAL_VAR,  /* 10 log10 (ybar^2 / s^2) */
    STUDY_SN_SMALLER,      /* -10 log10 mean y^2 */
    STUDY_SN_LARGER        /* -10 log10 mean 1/y^2 */
} study_sn_type;

typedef struct {
    study_sn_type type;
    double target;       /* STUDY_SN_NOMINAL only, else NaN */
    char response[STUDY_NAME_MAX];
} study_sn;

/* The analysis block. Everything optional; absent numbers are NaN. */
typedef struct {
    int anova;                          /* 1 if an ANOVA was asked for */
    char anova_response[STUDY_NAME_MAX];
    int pool_auto;                      /* pool automatically ... */
    double pool_alpha;                  /* ... factors not significant at alpha */
    size_t npool;                       /* explicit pooling: factor names */
    char pool[STUDY_MAX_POOL][STUDY_NAME_MAX];
    size_t nsn;
    study_sn sn[8];
    int weighted_mean;                  /* oa, robust: report the level-weighted mean */
    /* oa, robust (control factors on the inner array): two-factor
     * interactions, each on the columns Taguchi's interaction tables give
     * it (1 column on a 2-level array, 2 on a 3-level one; 0-based) */
    size_t ninter;
    int inter_factor[STUDY_MAX_INTER][2];
    int inter_col[STUDY_MAX_INTER][2];
    int inter_ncols[STUDY_MAX_INTER];
    /* robust (Sec. 4.4): verification level combinations (1-based level
     * of each inner factor) with optional nominal overrides, and an
     * adjustment factor moved to bring `adjust_response` to its target. */
    size_t nverify;
    int verify_levels[8][STUDY_MAX_FACTORS];
    size_t verify_nover[8];
    char verify_over_name[8][4][STUDY_NAME_MAX];
    double verify_over_value[8][4];
    char adjust_factor[STUDY_NAME_MAX];  /* "" for none */
    char adjust_response[STUDY_NAME_MAX];
    double adjust_target;
    /* mc, lhs, qmc: the sensitivity and input-correlation sections are
     * computed on the study's first rows, at most this many (0: the
     * default, STUDY_SENS_ROWS_DEFAULT; UINT64_MAX: every row, from
     * "sensitivity_rows": 0 or "all") */
    uint64_t sensitivity_rows;
} study_analysis;

/* The default of analysis.sensitivity_rows: a study of up to 200 000 rows
 * uses every row, a larger one its first 200 000 (the first rows of an mc
 * or lhs study are a random sample of it). 200 000 rows give a correlation
 * to about 0.002 (one standard error) and keep the broker's peak memory
 * within 64 MB for a 10^6-row LifeSat study (9 factors, 4 responses). */
#define STUDY_SENS_ROWS_DEFAULT 200000u
/* The rows the sensitivity section of s reads: min(rows, the limit). */
uint64_t study_sensitivity_rows(const study_t *s);

/* Requirements on the outputs (top-level "requirements", "reliability",
 * "confidence" and "target"; sampled kinds mc, lhs, qmc). A row meets the
 * requirements when it flew normally and every bounded output lies in
 * [min, max]; the report gives the share of rows meeting all of them with
 * its Clopper-Pearson interval and whether the required reliability is
 * met. Targets give miss distances (output - target). Model lifesat has
 * defaults for every kind: the report's impact box (latitude 33.4 .. 33.8,
 * longitude -106.7 .. -106.55), 99.73 % at 95 % confidence and the target
 * (33.6, -106.65), which is also the footprint's origin. */
#define STUDY_MAX_REQS 16

typedef struct {
    char output[STUDY_NAME_MAX];
    int index;              /* the model output's index */
    double min, max;        /* -INFINITY / INFINITY where not bounded */
} study_bound;

typedef struct {
    char output[STUDY_NAME_MAX];
    int index;
    double value;
} study_target;

typedef struct {
    size_t nbounds;         /* 0: no requirements */
    study_bound bound[STUDY_MAX_REQS];
    double reliability;     /* required share of rows, (0, 1]; NaN: none stated */
    double confidence;      /* of the interval, (0, 1); default 0.95 */
    int bounds_given;       /* 1: from the spec, 0: the model's defaults (or none) */
    size_t ntargets;
    study_target target[STUDY_MAX_REQS];
    int targets_given;      /* 1: from the spec (the report then has a "miss" section) */
} study_requirements;

/* A campaign's comparison: a test of one statistic of one response
 * between two groups of children (Sec. 4.2: Welch t on the sigmas). */
typedef struct {
    char test[16];        /* "welch" */
    char statistic[16];   /* "sigma" or "mean" */
    char response[STUDY_NAME_MAX];
    char group_a[STUDY_NAME_MAX], group_b[STUDY_NAME_MAX];
} study_compare;

/* Parse and validate a spec text of len bytes (need not be
 * NUL-terminated). On success *out is a new study (free with
 * study_destroy). On failure returns TS_EINVAL (or TS_ELIMIT, TS_ENOMEM)
 * with a message naming the field as a JSON path ("factors[3].sigma") and
 * the fix; *out is NULL. lim may be NULL for the defaults. */
int study_parse(const char *json, size_t len, const study_limits *lim,
                study_t **out, char *err, size_t errlen);
/* Free a study; accepts NULL and sets *s = NULL. */
void study_destroy(study_t **s);

/* Accessors. Pointers stay valid until study_destroy. A campaign has no
 * model, nominal vector or design of its own: study_model and
 * study_nominal return NULL, study_get_design an empty design (nfactors
 * 0), study_nrows 0; its children are ordinary studies. */
const char *study_name(const study_t *s);
study_kind study_get_kind(const study_t *s);
const model_t *study_model(const study_t *s);
study_frame study_get_frame(const study_t *s);
/* The nominal input vector (model->nparams doubles: defaults overridden by
 * the spec's "nominal"; the Cartesian frame also fills pos_x..vel_z from
 * flight_initial_state()). */
const double *study_nominal(const study_t *s);
/* The (outer) design; for robust studies also the inner one (else NULL). */
const study_design *study_get_design(const study_t *s);
const study_design *study_get_inner(const study_t *s);
/* Responses to analyse: output names and their model output indices. */
size_t study_nresponses(const study_t *s);
const char *study_response(const study_t *s, size_t i);
int study_response_index(const study_t *s, size_t i);
const study_analysis *study_get_analysis(const study_t *s);
/* The requirements, targets and required reliability (never NULL; no
 * bounds and no targets for a model without defaults and a spec without
 * them). */
const study_requirements *study_get_requirements(const study_t *s);
/* The spec text exactly as given (NUL-terminated copy) and its length. */
const char *study_spec_text(const study_t *s, size_t *len);
/* The spec re-printed compactly by cJSON (NUL-terminated, owned by s). */
const char *study_spec_canonical(const study_t *s);

/* The row generator's build: "tsimoa VERSION gsl VERSION glibc VERSION".
 * Rows are bit-identical between processes whose generators are equal
 * (the same code and the same GSL and C libraries; a worker generates the
 * rows of its jobs itself, and the broker gives jobs only to workers with
 * its own generator). A static string. */
const char *study_generator(void);

/* Rows. study_nrows is 0 for campaigns. */
uint64_t study_nrows(const study_t *s);
/* Fill in[n * nparams] with rows first .. first+n-1 (each the nominal
 * vector overridden by its factor values; NaN for unset optional inputs).
 * TS_EINVAL if the range passes study_nrows. No allocation per row. */
int study_rows(const study_t *s, uint64_t first, size_t n, double *in,
               char *err, size_t errlen);
/* Kinds with a quasi-random cursor (qmc, sobol with quasi-random points)
 * step the sequence one point at a time from the last row generated (or
 * from 0, going back) to the first row asked for: a row far ahead costs
 * as many steps as it is far (10^9 rows ahead are seconds; 2^53 are
 * years). study_rows_advance steps the cursor towards the point row needs
 * by at most max_steps points and returns how many steps are still left
 * (0: study_rows(s, row, ...) steps no more); a caller that must stay
 * responsive (a worker's heartbeats) calls it in a loop with its own work
 * in between. 0 at once for other kinds and for a row past study_nrows. */
uint64_t study_rows_advance(const study_t *s, uint64_t row, uint64_t max_steps);
/* OA and robust kinds: the 0-based level of every factor of the design in
 * this row (levels[nfactors] of study_get_design(); for robust the outer
 * design's factors). TS_EINVAL for other kinds or a bad row. */
int study_row_levels(const study_t *s, uint64_t row, int *levels,
                     char *err, size_t errlen);
/* OA kind: the mean of y[runs] (one value per array row) weighed by the
 * probabilities of the factors' levels (study_factor.weights); robust
 * kind: y[n_outer] are one inner row's values over the outer array, and
 * the weights are the noise factors':
 *   sum_f sum_l w_fl ybar_fl - (k - 1) ybar,
 * ybar_fl the mean of the rows where factor f is at level l, ybar the
 * grand mean, k the number of factors. On a balanced array of strength 2
 * this is exact for responses additive in the factors (each factor's
 * contribution averaged over its own levels' weights; a product of the
 * row's level weights is not, as the other factors' levels do not
 * balance within the rows of one level). Equal weights give ybar.
 * TS_EINVAL for other kinds or a value that is not finite. */
int study_weighted_mean(const study_t *s, const double *y, double *mean, char *err,
                        size_t errlen);
/* Correlated inputs (mc, lhs, qmc): the non-zero pairs requested, factor
 * indices a < b or not, and r. study_correlation is TS_EINVAL out of range. */
size_t study_ncorrelations(const study_t *s);
int study_correlation(const study_t *s, size_t i, int *a, int *b, double *r);
/* Robust: rows are inner * n_outer + outer. */
uint64_t study_n_inner(const study_t *s);
uint64_t study_n_outer(const study_t *s);
int study_row_inner_levels(const study_t *s, uint64_t inner, int *levels,
                           char *err, size_t errlen);
/* Taylor: the step h_i of factor i (row 2i+1 is mean + h_i, row 2i+2 is
 * mean - h_i, row 0 the nominal). */
double study_taylor_step(const study_t *s, size_t i);
/* Sobol: N (rows are A: 0..N-1, B: N..2N-1, then block 2+i holds A with
 * factor i's column taken from B). */
uint64_t study_sobol_n(const study_t *s);

/* Campaigns: children as spec texts (malloc'd, NUL-terminated; the caller
 * frees), the group each belongs to, and the comparison (NULL if none). */
size_t study_nchildren(const study_t *s);
int study_child_spec(const study_t *s, size_t i, char **json, char *err,
                     size_t errlen);
const char *study_child_group(const study_t *s, size_t i);
const study_compare *study_get_compare(const study_t *s);

/* Robust: the spec text (malloc'd) of an "oa" study flying the outer
 * array at one inner point: inner factor f at 1-based level levels[f]
 * (levels may be NULL when every inner factor is overridden), nominal
 * inputs names[j] = values[j] overridden after that (the verification
 * runs and the adjusted run of Sec. 4.4). */
int study_robust_point_spec(const study_t *s, const int *levels, size_t nover,
                            const char *const *names, const double *values,
                            char **json, char *err, size_t errlen);
/* The verification children of a robust study (analysis.verify). */
int study_verify_spec(const study_t *s, size_t i, char **json, char *err,
                      size_t errlen);

#endif
