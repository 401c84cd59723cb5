/* levels.h - the level values an orthogonal array uses for a dispersed
 * factor (Sec. 2.4.1, Appendix A LEVELSNOR / LEVELSUNI).
 *
 * normal(mean, sigma), n levels: equally spaced, equally weighted levels
 *   whose mean and variance equal the distribution's: mean + z_j sigma,
 *   z_j = (j - (n+1)/2) sqrt(12 / (n^2 - 1)), j = 1..n. For n = 3 this is
 *   the report's mean -+ sqrt(3/2) sigma, for n = 2 mean -+ sigma
 *   (Taguchi 1987, whose equal-weight levels match the first two moments,
 *   as D'Errico and Zaino 1988, Technometrics 30(4), point out); for
 *   n >= 4 tsimoa's own generalisation of that property.
 * uniform(mean, tol), n levels: equally spaced from mean - tol to
 *   mean + tol (the report's rule for n = 3: mean - tol, mean, mean + tol;
 *   n = 2: mean -+ tol).
 * Pure. */
#ifndef TS_LEVELS_H
#define TS_LEVELS_H

#include <stddef.h>

#define LEVELS_MAX 16

/* Fill out[n] (n in 2..LEVELS_MAX). TS_EINVAL with a message when n is
 * out of range or spread is not a finite number > 0. */
int levels_normal(double mean, double sigma, int n, double *out, char *err, size_t errlen);
int levels_uniform(double mean, double tol, int n, double *out, char *err, size_t errlen);

/* The standardized offset z_j (0-based j) of the normal rule. */
double levels_normal_z(int n, int j);

#endif
