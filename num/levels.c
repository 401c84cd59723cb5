/* levels.c - see levels.h. */
#include "num/levels.h"

#include "base/err.h"

#include <math.h>

double levels_normal_z(int n, int j)
{
    return ((double)(j + 1) - (n + 1) / 2.0) * sqrt(12.0 / ((double)n * n - 1.0));
}

static int s_check(double mean, double spread, int n, const char *what, char *err, size_t errlen)
{
    if (n < 2 || n > LEVELS_MAX)
        return ts_err(err, errlen, TS_EINVAL, "level count must be 2..%d (got %d)", LEVELS_MAX, n);
    if (!isfinite(mean))
        return ts_err(err, errlen, TS_EINVAL, "mean must be a finite number (got %g)", mean);
    if (!isfinite(spread) || spread <= 0.0)
        return ts_err(err, errlen, TS_EINVAL, "%s must be a finite number > 0 (got %g)", what, spread);
    return TS_OK;
}

int levels_normal(double mean, double sigma, int n, double *out, char *err, size_t errlen)
{
    int rc = s_check(mean, sigma, n, "sigma", err, errlen);
    if (rc)
        return rc;
    for (int j = 0; j < n; j++)
        out[j] = (n % 2 == 1 && j == n / 2) ? mean : mean + levels_normal_z(n, j) * sigma;
    return TS_OK;
}

int levels_uniform(double mean, double tol, int n, double *out, char *err, size_t errlen)
{
    int rc = s_check(mean, tol, n, "tolerance", err, errlen);
    if (rc)
        return rc;
    for (int j = 0; j < n; j++)
        out[j] = (n % 2 == 1 && j == n / 2) ? mean : mean + tol * (2.0 * j / (n - 1) - 1.0);
    return TS_OK;
}
