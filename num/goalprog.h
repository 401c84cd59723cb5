/* goalprog.h - lexicographic (preemptive) linear goal programming with GLPK.
 *
 * The problem (all arrays row-major, owned by the caller):
 *
 *   variables     lo[j] <= x[j] <= hi[j]            (+-INFINITY allowed)
 *   goals         sum_j ga[i][j] x[j] + dm[i] - dp[i] = gb[i],  dm, dp >= 0
 *   constraints   clo[k] <= sum_j ca[k][j] x[j] <= chi[k]  (+-INFINITY allowed)
 *   levels        Z = [ z_1, ..., z_L ],
 *                 z_l = sum_i ( wm[l][i] dm[i] + wp[l][i] dp[i] ),  w >= 0
 *
 * Z is minimised lexicographically: level 1 first; its optimum z_1* is then
 * fixed as the hard constraint z_1 <= z_1* + tol and level 2 is minimised,
 * and so on (Ignizio 1985; the report's Sec. 5.1). tol is
 * GP_LEVEL_TOL (1 + |z_l*|), which keeps later levels from failing on the
 * round-off of earlier ones.
 *
 * d- * d+ = 0: the columns of dm[i] and dp[i] are each other's negatives,
 * so no simplex basis contains both and every vertex solution has one of
 * them at zero. gp_solve does not rely on that alone: after the last level
 * it subtracts min(dm[i], dp[i]) from both, which keeps the goal equations
 * and can only lower each z_l (weights are >= 0), so the lexicographic
 * optimum is kept and the product is exactly zero.
 *
 * Pure apart from GLPK's own allocation; GLPK's terminal output is off. */
#ifndef TS_GOALPROG_H
#define TS_GOALPROG_H

#include <stddef.h>

#define GP_LEVEL_TOL 1e-9
#define GP_MAX_VARS 1000
#define GP_MAX_ROWS 10000

typedef struct {
    size_t nvars;
    const double *lo, *hi;       /* nvars */
    size_t ngoals;
    const double *ga;            /* ngoals x nvars */
    const double *gb;            /* ngoals */
    size_t ncons;
    const double *ca;            /* ncons x nvars (NULL when ncons == 0) */
    const double *clo, *chi;     /* ncons */
    size_t nlevels;
    const double *wm, *wp;       /* nlevels x ngoals, weights on d-, d+ */
} gp_problem;

/* Filled by gp_solve; the caller supplies the arrays. */
typedef struct {
    double *x;                   /* nvars */
    double *dm, *dp;             /* ngoals */
    double *z;                   /* nlevels: achieved deviation per level */
} gp_solution;

/* Outcomes of gp_solve beyond the TS_E* codes. */
enum {
    GP_INFEASIBLE = 1  /* bounds and hard constraints have no common point */
};

/* Solve p. Returns 0 with s filled; GP_INFEASIBLE (s untouched) when the
 * bounds and constraints cannot all hold; TS_EINVAL for a malformed
 * problem (sizes, NaN, lo > hi, negative weight) or an unbounded level;
 * TS_ELIMIT past GP_MAX_*; TS_EMODEL when GLPK fails. Messages say which. */
int gp_solve(const gp_problem *p, gp_solution *s, char *err, size_t errlen);

#endif
