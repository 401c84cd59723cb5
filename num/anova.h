/* anova.h - analysis of variance of an orthogonal-array experiment, the
 * report's Sec. 2.5 / Appendix C in double precision, with pooling.
 *
 * Formulas (Sec. 2.5, Eqs. 2.12-2.22): SS_T = sum (y - ybar)^2;
 * SS_f = sum_l n_l (ybar_l - ybar)^2; dof f = levels - 1; the error is
 * what the factors leave: SS_e = sum of squared residuals of the additive
 * main-effects model (equal to SS_T - sum SS_f for an orthogonal design,
 * but without the cancellation), f_e = N - 1 - sum f; V = SS/f;
 * F = V/V_e; SS' = SS - f V_e; P = 100 SS'/SS_T. Every sum is taken over
 * deviations about the mean, never as sum y^2 - CF. Columns of the array
 * that carry no factor need no mention: they are part of the residual.
 *
 * "confidence" is what Tables 4.9 and 4.14 print: the F distribution's
 * probability P(F' <= F) on (f, f_e) degrees of freedom; the p-value is
 * 1 - confidence; both from GSL. With no error degrees of freedom (or an
 * error variance of exactly 0) F, confidence and p are unavailable: JSON
 * null, "-" in the tables; SS' is then SS.
 *
 * Pooling: a pooled factor's SS and dof join the error. By list, and/or
 * automatically by Taguchi's "pooling up" (Ross 1988, ch. 6): the factor
 * with the smallest variance is tested against the current error, and
 * pooled while it is not significant at level alpha; if the error has no
 * degrees of freedom the smallest factor is pooled to create one. Every
 * pooled factor carries its reason. A factor whose SS' would be negative
 * is shown with SS' = 0 and P = 0 % (not significant); the error's share
 * is then 100 % minus the factors' shares. Pure: no I/O, no globals. */
#ifndef TS_ANOVA_H
#define TS_ANOVA_H

#include <stddef.h>
#include <cjson/cJSON.h>
#include "num/stats.h"

#define ANOVA_MAXLEVELS 64
#define ANOVA_DEFAULT_ALPHA 0.05 /* significance and pooling level of studies and tsimoa analyze */
#define ANOVA_NAMELEN 64
#define ANOVA_REASONLEN 192

/* One factor: its level code in every run, 1..nlevels. An interaction
 * of two factors of an orthogonal array (Taguchi's interaction tables)
 * is a row of its own spread over the columns it falls on: level (and,
 * on a 3-level array, level2) are those columns' codes; its SS is the sum
 * of the columns' SS and its dof theirs (1 on a 2-level array, 4 on a
 * 3-level one). level2 is NULL for an ordinary factor. */
typedef struct {
    const char *name;
    const int *level;   /* level[run] */
    const int *level2;  /* a second column of an interaction, or NULL */
    int interaction;    /* 1: the row is an interaction (shown without level means) */
} anova_factor;

typedef struct {
    const unsigned char *pool; /* pool[f] != 0: pool factor f into the error; NULL: none */
    int auto_pool;             /* then pool up the remaining factors */
    double alpha;              /* significance level; 0 means 0.05 */
} anova_opts;

typedef struct {
    char name[ANOVA_NAMELEN];
    int nlevels;
    int dof;
    double ss, v;
    int pooled;                 /* 1 by list, 2 automatically */
    char reason[ANOVA_REASONLEN]; /* why pooled, or "" */
    int f_avail;                /* 0: F, confidence, p unavailable */
    double f, conf, p;
    double ss_pure, pct;        /* SS' and P (%), 0 for pooled factors */
    int significant;            /* f_avail and p < alpha */
    int interaction;            /* 1: the row is an interaction (level means: its first column) */
    double level_mean[ANOVA_MAXLEVELS]; /* mean of y at level l+1 */
    size_t level_n[ANOVA_MAXLEVELS];
} anova_row;

typedef struct {
    size_t n;
    double mean;
    stats_summary data;         /* the description of data (Table 4.9) */
    double alpha;
    size_t nfactors;
    anova_row *rows;            /* nfactors, in the order given */
    int e_dof;                  /* after pooling */
    double e_ss, e_v;           /* e_v NaN if e_dof == 0 */
    double e_ss_pure, e_pct;
    int t_dof;
    double t_ss;
    int unpooled_e_dof;         /* before pooling */
    double unpooled_e_ss;
    /* SS_T (t) or SS_e (e) was not 0 but within the rounding floor
     * n (8 eps max|y|)^2 and was taken as 0: the notes say so */
    int t_floored, e_floored;
} anova_result;

/* Analyse y[0..n) with the factors f[0..nf). Refused (TS_EINVAL, with a
 * message naming the factor and run) when: n < 2, a value is not finite,
 * a level code is < 1 or > ANOVA_MAXLEVELS, a level between 1 and the
 * largest code never occurs, the levels of a factor are not equally
 * replicated, two factors are not orthogonal (level pairs not equally
 * frequent), the factors need more degrees of freedom than N - 1, or two
 * factors have the same name. On success *out is a new result the caller
 * frees with anova_destroy. */
int anova_compute(const double *y, size_t n, const anova_factor *f, size_t nf,
                  const anova_opts *o, anova_result **out, char *err, size_t errlen);

void anova_destroy(anova_result **r);

/* The confidence column: P(F' <= f) on (dof, e_dof) degrees of freedom
 * (gsl_cdf_fdist_P); NaN when it is unavailable (e_dof <= 0, f not finite). */
double anova_confidence(double f, int dof, int e_dof);

/* Index of a factor by name, or -1. */
int anova_find(const anova_result *r, const char *name);

/* The result as a cJSON object (kind "anova"): "response", "data" (the
 * description of data, a "stats" object), "factors" [{name, dof, ss, v,
 * f, confidence, p, ss_pure, pct, significant, pooled, pool_reason,
 * level_means}], "error", "total", "alpha", "notes". Unavailable numbers
 * are null. NULL on allocation failure. */
cJSON *anova_json(const anova_result *r, const char *response);

#endif
