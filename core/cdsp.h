/* cdsp.h - the compromise Decision Support Problem (report Ch. 5, Fig. 5.2)
 * solved by sequential linear goal programming, as a resumable pure step
 * function.
 *
 * Problem: system variables x with bounds; responses r(x) (a vector the
 * caller computes, e.g. mean, sigma and SN of latitude and the mean of
 * peak_accel from one outer-array study at x); goals
 * r_g/scale + d- - d+ = target/scale; system constraints
 * lo <= r_c/scale <= hi; a lexicographic deviation function
 * Z = [z_1 .. z_L], z_l a weighted sum of d-/d+ of some goals.
 *
 * Method (an ALP-style sequential linear programme, Mistree et al. 1992):
 *  1. At the iterate x_k evaluate r(x_k) and its differences: forward
 *     r(x_k + h_j e_j) (backward past the upper bound), n + 1 points, or
 *     with opt.central r(x_k +- h_j e_j) (one-sided second order at a
 *     bound), 2n + 1 points; one batch, flown in parallel.
 *  2. Linearise goals and constraints; solve the lexicographic LGP
 *     (goalprog.h) in the trust box |x_j - x_k,j| <= delta_j (hi_j - lo_j),
 *     inside the bounds (one box per variable, delta0 to start). Enforced
 *     constraints are hard rows of the LGP; when they cannot hold in the
 *     box their violation becomes priority 0.
 *  3. Evaluate the candidate x_c together with its difference points (the
 *     next iteration's batch). Compare the true merit
 *     M = [violation of enforced constraints beyond ctol, z_1, ..., z_L]
 *     lexicographically (levels within ftol (1 + |z|) count as equal):
 *     x_c is accepted when M(x_c) < M(x_k). A candidate rejected for an
 *     enforced constraint gets one second-order correction (the LGP again
 *     with each constraint shifted by what the linear model missed at
 *     x_c). Boxes adapt per variable, in the manner of Rprop: the merit
 *     level that decided is differentiated at x_k and x_c; a variable
 *     whose derivative changed sign halves its box, one whose accepted
 *     step ran into its box doubles it (at most 1); a rejection with no
 *     such variable (above delta_min) halves every box.
 *  4. Stop (cdsp_reason) when the LGP step is below xtol (scaled by the
 *     range), when every box is below delta_min a second time without an
 *     accepted step in between (the boxes are reset to delta0 once after
 *     progress: a zig-zag along a curved ridge shrinks them early), or
 *     after max_iter accepted iterations.
 * Violations up to ctol count as none (so steps along a curved constraint
 * boundary, whose tangent steps leave it slightly, are accepted) and a
 * constraint is flagged violated past ctol. A constraint with enforce = 0
 * is only monitored: evaluated, reported and flagged when violated, as the
 * report's scenario 3 result is.
 *
 * Resumable: cdsp_step(problem, history) replays the method from the start
 * point over the history of evaluated points (exact double equality of x,
 * so a store must keep points to 17 significant digits) and returns either
 * the points still missing or the answer. The same history gives the same
 * step, so a broker can fly the batch, append it, call again, and after a
 * restart resume from its stored history to the same answer. */
#ifndef TS_CDSP_H
#define TS_CDSP_H

#include <stddef.h>

#define CDSP_MAX_VARS 32
#define CDSP_MAX_RESP 64
#define CDSP_MAX_LEVELS 16

typedef struct {
    const char *name;  /* model input, e.g. "velocity" */
    double lo, hi;     /* bounds, finite, lo < hi */
    double start;      /* clipped into [lo, hi] */
    double h;          /* finite-difference step; 0: 0.01 (hi - lo) */
} cdsp_var;

typedef struct {
    const char *name;  /* "mean_latitude" */
    size_t resp;       /* index into the response vector */
    double target;
    double scale;      /* 0: |target|, or 1 when target is 0 */
} cdsp_goal;

typedef struct {
    const char *name;
    size_t resp;
    double scale;      /* 0: 1 */
    double lo, hi;     /* lo <= r/scale <= hi; +-INFINITY for none */
    int enforce;       /* 1: hard; 0: monitored and flagged only */
} cdsp_con;

enum { CDSP_DMINUS = 1, CDSP_DPLUS = 2, CDSP_DBOTH = 3 };

typedef struct {
    size_t goal;       /* index into goals */
    int which;         /* CDSP_DMINUS, CDSP_DPLUS or CDSP_DBOTH */
    double weight;     /* > 0 */
} cdsp_term;

typedef struct {
    size_t nterms;
    const cdsp_term *terms;
} cdsp_level;

typedef struct {
    double delta0;     /* initial trust box, fraction of each range (0.25) */
    double delta_min;  /* stop below this (1e-4) */
    double xtol;       /* stop when the LGP step is below this, scaled (1e-4) */
    double ftol;       /* relative tolerance of the merit comparison (1e-6) */
    int max_iter;      /* accepted iterations (50) */
    int central;       /* 1: central differences (2n + 1 points a batch) */
    double ctol;       /* constraint tolerance, scaled units (1e-4) */
} cdsp_options;

typedef struct {
    size_t nvars;
    const cdsp_var *vars;
    size_t nresp;
    size_t ngoals;
    const cdsp_goal *goals;
    size_t ncons;
    const cdsp_con *cons;
    size_t nlevels;
    const cdsp_level *levels;
    cdsp_options opt;  /* zeros take the defaults above */
} cdsp_problem;

/* Every evaluated point: x (n x nvars) and its responses r (n x nresp). */
typedef struct {
    size_t n;
    const double *x;
    const double *r;
} cdsp_history;

typedef enum {
    CDSP_RUNNING = 0,     /* need[] holds the points to evaluate */
    CDSP_DONE_STEP,       /* the LGP step fell below xtol */
    CDSP_DONE_DELTA,      /* the trust box fell below delta_min */
    CDSP_DONE_ITER,       /* max_iter accepted iterations */
    CDSP_FAILED           /* the start point has no finite responses */
} cdsp_reason;

/* One trial of the method: an accepted iterate or a rejected candidate. */
typedef struct {
    int iter;             /* accepted iterations before this trial */
    int accepted;         /* 1 for the start point and accepted candidates */
    double x[CDSP_MAX_VARS];
    double z[CDSP_MAX_LEVELS];
    double violation;     /* enforced constraints */
    double delta;         /* largest box (fraction of a range) used to find it */
} cdsp_trial;

typedef struct {
    cdsp_reason reason;
    size_t nneed;         /* RUNNING: points to evaluate, nneed x nvars */
    double *need;
    /* The current (final when done) iterate and its evaluation. */
    double x[CDSP_MAX_VARS];
    double r[CDSP_MAX_RESP];
    double z[CDSP_MAX_LEVELS];
    double dm[CDSP_MAX_RESP], dp[CDSP_MAX_RESP];  /* per goal */
    double con[CDSP_MAX_RESP];                    /* r/scale per constraint */
    int violated[CDSP_MAX_RESP];                  /* per constraint */
    /* Per goal: 1 when a level counts it and its counted deviation (the
     * side or sides the level counts, in scaled units) was above 0 but at
     * most ftol at the start (below the resolution of the merit
     * comparison, so no step could be seen to improve it), the run did not
     * reduce it, and it moved by no more than ftol over every point
     * evaluated. The fix is a scale of about the response's size. */
    int unresolved[CDSP_MAX_RESP];
    double violation;     /* sum over enforced constraints */
    int iterations;       /* accepted */
    size_t evaluations;   /* distinct points used */
    size_t ntrials;
    cdsp_trial *trials;
} cdsp_result;

/* Check a problem: sizes, bounds, indices, weights. 0 or TS_EINVAL /
 * TS_ELIMIT with a message naming the field. */
int cdsp_check(const cdsp_problem *p, char *err, size_t errlen);

/* One step (see the top of this file). *out is a new result the caller
 * frees with cdsp_result_destroy. Returns 0, or a TS_E* code for a bad
 * problem or an LGP failure. */
int cdsp_step(const cdsp_problem *p, const cdsp_history *h, cdsp_result **out,
              char *err, size_t errlen);

void cdsp_result_destroy(cdsp_result **r);

/* Evaluate responses r[nresp] at x[nvars]; 0 or a TS_E* code. */
typedef int (*cdsp_eval_fn)(void *ctx, const double *x, double *r, char *err, size_t errlen);

/* Drive cdsp_step to the end, evaluating each batch with eval (in order).
 * *out as for cdsp_step. Keeps the whole history; for in-process use. */
int cdsp_solve(const cdsp_problem *p, cdsp_eval_fn eval, void *ctx, cdsp_result **out,
               char *err, size_t errlen);

const char *cdsp_reason_name(cdsp_reason r);

#endif
