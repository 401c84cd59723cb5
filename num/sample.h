/* sample.h - sampling primitives: per-row random streams, Monte Carlo
 * draws, Latin hypercube strata, quasi-random points mapped through inverse
 * CDFs, and the success-run sample-size rule.
 *
 * Row streams: row i of a study with seed s draws from GSL's taus2
 * generator (L'Ecuyer 1996, gsl_rng_taus2) whose three 32-bit state words
 * are filled from splitmix64 (Steele, Lea and Flood 2014) of a hash of
 * (s, i); so a row's values depend on (s, i) only, never on which worker
 * or batch generates it, and seeding costs a few nanoseconds (no
 * allocation). Normal draws: gsl_ran_gaussian_ziggurat; uniform:
 * gsl_rng_uniform. Latin hypercube (McKay, Beckman and Conover 1979):
 * factor j's stratum of row i is pi_j(i), a pseudo-random permutation of
 * 0..N-1 keyed by (s, j) (a 4-round Feistel network with cycle walking, so no
 * N-sized table is stored), jittered uniformly inside the stratum.
 * Sample size (the report's Sec. 1, success-run theorem):
 * n = ceil(ln(1 - C) / ln R). Pure: no I/O, no globals. */
#ifndef TS_SAMPLE_H
#define TS_SAMPLE_H

#include <gsl/gsl_rng.h>
#include <stddef.h>
#include <stdint.h>

/* splitmix64: advance *x and return the next output. */
uint64_t sample_splitmix64(uint64_t *x);
/* A 64-bit hash of (a, b) (two splitmix64 rounds). */
uint64_t sample_hash2(uint64_t a, uint64_t b);

/* A taus2 generator for row streams (gsl_rng_alloc(gsl_rng_taus2));
 * NULL if out of memory. Free with gsl_rng_free. */
gsl_rng *sample_rng_new(void);
/* Position r at the start of the stream of (seed, row). r must come from
 * sample_rng_new. */
void sample_rng_seed_row(gsl_rng *r, uint64_t seed, uint64_t row);

/* Distributions of factors (same values as study_dist). */
enum { SAMPLE_NORMAL = 0, SAMPLE_UNIFORM = 1 };
/* One draw: normal(mean, spread = sigma) or uniform(mean -+ spread). */
double sample_draw(gsl_rng *r, int dist, double mean, double spread);
/* Inverse CDF at u in (0, 1) (u is clamped into [1e-15, 1 - 1e-15]). */
double sample_quantile(int dist, double mean, double spread, double u);
/* The standard deviation of the distribution (uniform: tol / sqrt 3). */
double sample_sd(int dist, double spread);

/* Latin hypercube: the stratum (0..n-1) of row i for the permutation
 * keyed by key; a bijection of 0..n-1 for n >= 1. */
uint64_t sample_perm(uint64_t i, uint64_t n, uint64_t key);

/* Success-run rule. Each returns TS_EINVAL with a message for values out
 * of range (C and R in (0, 1), n >= 1). sample_size gives the smallest n
 * with 1 - R^n >= C. */
int sample_size(double confidence, double reliability, uint64_t *n, char *err, size_t errlen);
int sample_confidence(uint64_t n, double reliability, double *c, char *err, size_t errlen);
int sample_reliability(uint64_t n, double confidence, double *r, char *err, size_t errlen);

#endif
