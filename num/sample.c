/* sample.c - see sample.h. */
#include "num/sample.h"

#include "base/err.h"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_randist.h>
#include <math.h>

uint64_t sample_splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

uint64_t sample_hash2(uint64_t a, uint64_t b)
{
    uint64_t x = a;
    uint64_t h = sample_splitmix64(&x);
    x = h ^ b;
    return sample_splitmix64(&x);
}

gsl_rng *sample_rng_new(void)
{
    gsl_rng *r = gsl_rng_alloc(gsl_rng_taus2);
    /* the state layout filled below: three unsigned longs (GSL taus.c) */
    if (r && gsl_rng_size(r) != 3 * sizeof(unsigned long)) {
        gsl_rng_free(r);
        return NULL;
    }
    return r;
}

void sample_rng_seed_row(gsl_rng *r, uint64_t seed, uint64_t row)
{
    unsigned long *st = gsl_rng_state(r);
    uint64_t x = sample_hash2(seed, row);
    uint64_t a = sample_splitmix64(&x), b = sample_splitmix64(&x);
    /* taus2 needs s1 > 1, s2 > 7, s3 > 15 (L'Ecuyer 1996) */
    st[0] = (unsigned long)(a & 0xffffffffUL) | 2UL;
    st[1] = (unsigned long)(a >> 32) | 8UL;
    st[2] = (unsigned long)(b & 0xffffffffUL) | 16UL;
}

double sample_draw(gsl_rng *r, int dist, double mean, double spread)
{
    if (dist == SAMPLE_NORMAL)
        return mean + gsl_ran_gaussian_ziggurat(r, spread);
    return mean + spread * (2.0 * gsl_rng_uniform(r) - 1.0);
}

double sample_quantile(int dist, double mean, double spread, double u)
{
    if (!(u >= 1e-15))
        u = 1e-15;
    if (u > 1.0 - 1e-15)
        u = 1.0 - 1e-15;
    if (dist == SAMPLE_NORMAL)
        return mean + gsl_cdf_gaussian_Pinv(u, spread);
    return mean + spread * (2.0 * u - 1.0);
}

double sample_sd(int dist, double spread)
{
    return dist == SAMPLE_NORMAL ? spread : spread / sqrt(3.0);
}

/* Feistel network on 2h bits (the smallest even width holding n - 1), 4
 * rounds (Luby and Rackoff 1988; round function: the splitmix64 finalizer
 * of the half, the key and the round), cycle-walked into [0, n). */
uint64_t sample_perm(uint64_t i, uint64_t n, uint64_t key)
{
    int bits, h;
    uint64_t mask, x = i;
    if (n <= 1)
        return 0;
    bits = 64 - __builtin_clzll(n - 1);
    h = (bits + 1) / 2;
    mask = ((uint64_t)1 << h) - 1;
    do {
        uint64_t L = x >> h, R = x & mask;
        for (int round = 0; round < 4; round++) {
            uint64_t z = R * 0x9e3779b97f4a7c15ULL + key + (uint64_t)round * 0xd1b54a32d192ed03ULL;
            uint64_t t;
            z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
            z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
            t = L ^ ((z ^ (z >> 31)) & mask);
            L = R;
            R = t;
        }
        x = (L << h) | R;
    } while (x >= n);
    return x;
}

static int s_prob(double p, const char *what, char *err, size_t errlen)
{
    if (!isfinite(p) || p <= 0.0 || p >= 1.0)
        return ts_err(err, errlen, TS_EINVAL,
                      "%s must be a probability strictly between 0 and 1, e.g. 0.95 (got %g)", what, p);
    return TS_OK;
}

int sample_size(double confidence, double reliability, uint64_t *n, char *err, size_t errlen)
{
    int rc;
    double x;
    if ((rc = s_prob(confidence, "--confidence", err, errlen)) ||
        (rc = s_prob(reliability, "--reliability", err, errlen)))
        return rc;
    x = log1p(-confidence) / log(reliability);
    if (!(x < 1e18))
        return ts_err(err, errlen, TS_ELIMIT, "the sample size %g is too large to count", x);
    /* smallest integer n with 1 - R^n >= C: guard against x landing a hair
     * above an integer through rounding */
    *n = (uint64_t)ceil(x);
    if (*n > 1 && 1.0 - pow(reliability, (double)(*n - 1)) >= confidence)
        (*n)--;
    if (*n < 1)
        *n = 1;
    return TS_OK;
}

int sample_confidence(uint64_t n, double reliability, double *c, char *err, size_t errlen)
{
    int rc = s_prob(reliability, "--reliability", err, errlen);
    if (rc)
        return rc;
    if (n < 1)
        return ts_err(err, errlen, TS_EINVAL, "--samples must be >= 1 (got 0)");
    *c = -expm1((double)n * log(reliability));
    return TS_OK;
}

int sample_reliability(uint64_t n, double confidence, double *r, char *err, size_t errlen)
{
    int rc = s_prob(confidence, "--confidence", err, errlen);
    if (rc)
        return rc;
    if (n < 1)
        return ts_err(err, errlen, TS_EINVAL, "--samples must be >= 1 (got 0)");
    *r = exp(log1p(-confidence) / (double)n);
    return TS_OK;
}
