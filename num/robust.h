/* robust.h - robust-design analysis of an inner x outer study (Sec. 4.4):
 * control factors on an inner array, each inner row flown over an outer
 * noise array (or replicated). Per inner row: mean, sigma and SN ratios
 * (Table 4.12); response tables of level means for the mean, sigma and
 * each SN with Delta (max - min) and Rank (Table 4.13, Minitab's
 * convention: Rank 1 is the largest Delta, ties in factor order); ANOVA
 * of each characteristic over the inner array (Table 4.14); the level
 * each table recommends (largest SN, smallest sigma, mean closest to the
 * target when one is given); the additive-model prediction at any level
 * combination: grand mean + sum over factors of (level mean - grand mean).
 * Interactions of control factors (on the inner array's interaction
 * columns) are rows of each ANOVA, after the factors; the response tables
 * and the prediction stay the main-effects model (their error is what the
 * factors and interactions leave).
 * Pure: no I/O, no globals. */
#ifndef TS_ROBUST_H
#define TS_ROBUST_H

#include <stddef.h>
#include <cjson/cJSON.h>
#include "num/anova.h"
#include "num/sn.h"

typedef struct {
    size_t nrows;                 /* inner rows */
    size_t nfactors;
    const anova_factor *factors;  /* control factors, level[inner row] */
    const double *const *y;       /* y[row][0..ny[row]): the row's responses over the outer array */
    const size_t *ny;
    size_t nsn;
    const sn_spec *sn;            /* SN ratios to compute, e.g. ntb:33.7, ntb:33.3 */
    double target;                /* target of the mean for its recommendation; NaN: none */
    anova_opts anova;             /* pooling for the characteristics' ANOVA */
    size_t ninter;                /* interactions of control factors (anova_factor with */
    const anova_factor *inter;    /* interaction set): rows of each ANOVA after the factors,
                                     not in the response tables or the prediction */
    /* or, with y NULL, each row's values reduced already (robust_row): */
    const size_t *row_n;          /* values per row */
    const double *row_mean, *row_sd;
    const double *row_sn;         /* nrows x nsn */
} robust_input;

#define ROBUST_TIE (-1)

/* One response table: a characteristic's level means per factor. */
typedef struct {
    char name[64];               /* "mean", "sd", "SN(ntb 33.7)" */
    int goal;                    /* +1 larger is better, -1 smaller, 0 closest to target, 2 none */
    double grand;                /* mean of the characteristic over the inner rows */
    double *level_mean;          /* nfactors x ANOVA_MAXLEVELS */
    int *nlevels;                /* nfactors */
    double *delta;               /* nfactors */
    int *rank;                   /* nfactors, 1 = largest delta */
    int *best;                   /* nfactors, recommended level 1..k, 0 if none
                                  * (no goal), ROBUST_TIE if every level's mean
                                  * is the same (no level is better) */
    anova_result *anova;         /* NULL if it could not be computed (see anova_err) */
    char anova_err[256];
    int available;               /* 0 if some row's value is unavailable (then no table) */
    char why[256];
} robust_table;

typedef struct {
    size_t nrows, nfactors, nsn, nchar;
    char (*factor)[ANOVA_NAMELEN];
    int *level;                  /* nrows x nfactors */
    size_t *n;                   /* values per row */
    double *mean, *sd;           /* per row */
    double *sn;                  /* nrows x nsn, NaN where unavailable */
    char (*sn_label)[64];
    double target;
    robust_table *tables;        /* nchar = 2 + nsn: mean, sd, each SN */
} robust_result;

/* One inner row's characteristics from its n >= 2 finite values y[0..n),
 * as robust_compute takes them: the mean, sigma (N - 1) and each SN
 * (NaN where it is unbounded) into snv[nsn]. Lets a caller reduce a row
 * as soon as its values are in and pass robust_compute the results
 * (row_n, row_mean, row_sd, row_sn) instead of the values: the same bits. */
void robust_row(const double *y, size_t n, const sn_spec *sn, size_t nsn, double *mean,
                double *sd, double *snv);

/* TS_EINVAL when the inner design is refused (see anova_compute: an
 * interaction's columns must be orthogonal to the factors), a row
 * has fewer than 2 values, or a value is not finite. An SN that is
 * unbounded in some row makes that characteristic unavailable, with the
 * reason, rather than failing the whole analysis. */
int robust_compute(const robust_input *in, robust_result **out, char *err, size_t errlen);
void robust_destroy(robust_result **r);

/* Additive prediction of characteristic c (0 mean, 1 sd, 2.. SN) at the
 * levels[nfactors] (1..k). TS_EINVAL for a level out of range or an
 * unavailable characteristic. */
int robust_predict(const robust_result *r, size_t c, const int *levels, double *out,
                   char *err, size_t errlen);

/* The prediction's confidence interval (Taguchi's textbook formula, e.g.
 * Ross 1988, ch. 8; Roy 1990): half-width
 *   sqrt(F(1 - alpha; 1, f_e) * V_e / n_eff),  n_eff = N / (1 + sum of
 * the factors' dof), N the inner rows, V_e and f_e the error of that
 * characteristic's ANOVA (after pooling), alpha its level. *pred is
 * robust_predict's value. TS_EINVAL as robust_predict, or when the
 * interval cannot be estimated (then *half is NaN, and err says which):
 * the ANOVA is unavailable, has no error degrees of freedom, or has an
 * error variance of 0 (a zero-width interval would claim a certainty the
 * data do not give). */
int robust_predict_ci(const robust_result *r, size_t c, const int *levels, double *pred,
                      double *half, double *conf, char *err, size_t errlen);

/* The additive prediction of every characteristic at levels[nfactors]
 * (1-based): {"levels": [...], "values": {"mean": .., "sd": .., "SN(..)": ..}}
 * (null for an unavailable characteristic), with "ci": {"half_width",
 * "confidence"} per characteristic where the interval exists, "ci_why":
 * {name: why} where it cannot be estimated (robust_predict_ci), and
 * "warnings" when a predicted sd is negative (the additive model does not
 * hold for sigma there). NULL, with a message, for a
 * level out of range. Attach it to robust_json's "predictions" array
 * with robust_json_add_prediction. */
cJSON *robust_prediction_json(const robust_result *r, const int *levels, char *err, size_t errlen);
/* Append prediction p (taken over) to robust object o's "predictions". */
void robust_json_add_prediction(cJSON *o, cJSON *p);

/* kind "robust": rows (Table 4.12), tables (Table 4.13) with their ANOVA
 * (Table 4.14), recommended levels and the prediction there. */
cJSON *robust_json(const robust_result *r, const char *response);

#endif
