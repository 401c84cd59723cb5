/* study_law.c - a factor's law other than normal and uniform (truncated
 * normal bounds, lognormal, triangular, beta, gamma, Weibull, exponential,
 * Gumbel, discrete, histogram): which fields each takes, reading them into
 * a dist_t (num/dist.h) and checking it; see docs/STUDY.md, "Factors". */
#include "core/study.h"

#include "base/err.h"
#include "core/study_int.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define EINV(...) ts_err(err, errlen, TS_EINVAL, __VA_ARGS__)

/* the fields of each law, beside name, dist and nlevels */
static const char *const s_fields[DIST_NTYPES][7] = {
    [DIST_NORMAL] = { "mean", "sigma", "sigma_pct", "three_sigma_pct", NULL },
    [DIST_TRUNCNORMAL] = { "mean", "sigma", "sigma_pct", "three_sigma_pct", "lo", "hi", NULL },
    [DIST_UNIFORM] = { "mean", "tolerance", "tolerance_pct", "lo", "hi", NULL },
    [DIST_LOGNORMAL] = { "mean", "sd", "sd_pct", "mu", "sigma", NULL },
    [DIST_TRIANGULAR] = { "lo", "mode", "hi", NULL },
    [DIST_BETA] = { "alpha", "beta", "lo", "hi", NULL },
    [DIST_GAMMA] = { "shape", "scale", "loc", NULL },
    [DIST_WEIBULL] = { "shape", "scale", "loc", NULL },
    [DIST_EXPONENTIAL] = { "rate", "scale", "loc", NULL },
    [DIST_GUMBEL] = { "loc", "scale", NULL },
    [DIST_DISCRETE] = { "values", "weights", NULL },
    [DIST_HISTOGRAM] = { "edges", "counts", NULL },
};

int study_law_keys(const cJSON *f, const char *path, int type, char *err, size_t errlen)
{
    const cJSON *it;
    cJSON_ArrayForEach(it, f) {
        const char *k = it->string;
        int ok = !k || strcmp(k, "name") == 0 || strcmp(k, "dist") == 0 ||
                 strcmp(k, "nlevels") == 0 || strcmp(k, "comment") == 0 || strncmp(k, "x-", 2) == 0;
        char list[160] = "";
        for (int i = 0; !ok && s_fields[type][i]; i++)
            ok = strcmp(k, s_fields[type][i]) == 0;
        if (ok)
            continue;
        for (int i = 0; s_fields[type][i]; i++) {
            size_t l = strlen(list);
            snprintf(list + l, sizeof list - l, "%s%s", i ? ", " : "", s_fields[type][i]);
        }
        return EINV("%s.%s does not belong to dist %s (its fields: %s)", path, k, dist_name(type), list);
    }
    return TS_OK;
}

static int s_num(const cJSON *f, const char *key, const char *path, int required, double *v,
                 int *have, char *err, size_t errlen)
{
    int h = 0, rc = study_json_number(f, key, path, 0, v, &h, err, errlen);
    if (have)
        *have = h;
    if (rc)
        return rc;
    if (required && !h)
        return EINV("%s.%s is missing (give a number)", path, key);
    return TS_OK;
}

static int s_array(const cJSON *f, const char *key, const char *path, int required, double *out,
                   int max, int *n, char *err, size_t errlen)
{
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(f, key), *x;
    int i = 0;
    *n = 0;
    if (!a) {
        if (required)
            return EINV("%s.%s is missing (give an array of numbers)", path, key);
        return TS_OK;
    }
    if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) < 1 || cJSON_GetArraySize(a) > max)
        return EINV("%s.%s must be an array of 1 to %d numbers", path, key, max);
    cJSON_ArrayForEach(x, a) {
        if (!cJSON_IsNumber(x) || !isfinite(x->valuedouble))
            return EINV("%s.%s[%d] must be a finite number", path, key, i);
        out[i++] = x->valuedouble;
    }
    *n = i;
    return TS_OK;
}

int study_parse_law(const cJSON *f, const char *path, int type, double mean, int have_mean,
                    dist_t *law, char *err, size_t errlen)
{
    double *p = law->p;
    int rc, a = 0, b = 0, n = 0, m = 0;
    memset(law, 0, sizeof *law);
    law->type = (dist_type)type;
    switch (type) {
    case DIST_LOGNORMAL: {
        double sd = 0, pct = 0;
        if ((rc = s_num(f, "mu", path, 0, &p[0], &a, err, errlen)) ||
            (rc = s_num(f, "sigma", path, 0, &p[1], &b, err, errlen)) ||
            (rc = s_num(f, "sd", path, 0, &sd, &n, err, errlen)) ||
            (rc = s_num(f, "sd_pct", path, 0, &pct, &m, err, errlen)))
            return rc;
        if (a || b) {
            if (!a || !b || n || m || have_mean)
                return EINV("%s: a lognormal takes either mu and sigma (of log x) or mean and "
                            "sd (or sd_pct), not a mix", path);
            break;
        }
        if (n + m != 1)
            return EINV("%s: a lognormal needs mu and sigma (of log x), or sd or sd_pct (the "
                        "mean defaults to the nominal value)", path);
        if (!(mean > 0) || !isfinite(mean))
            return EINV("%s.mean: a lognormal's mean must be > 0 (got %g%s)", path, mean,
                        have_mean ? "" : ", the input's nominal value: give the factor a mean");
        if (m) {
            if (!(pct > 0))
                return EINV("%s.sd_pct must be a finite number > 0 (got %g)", path, pct);
            sd = pct / 100.0 * mean;
        }
        if (!(sd > 0))
            return EINV("%s.sd must be a finite number > 0 (got %g)", path, sd);
        dist_lognormal_from_mean_sd(mean, sd, &p[0], &p[1]);
        break;
    }
    case DIST_TRIANGULAR:
        p[1] = mean;
        if ((rc = s_num(f, "lo", path, 1, &p[0], NULL, err, errlen)) ||
            (rc = s_num(f, "mode", path, 0, &p[1], &a, err, errlen)) ||
            (rc = s_num(f, "hi", path, 1, &p[2], NULL, err, errlen)))
            return rc;
        if (!a && !isfinite(p[1]))
            return EINV("%s.mode is missing and the input has no nominal value; give mode", path);
        if (!a && p[0] < p[2] && (p[1] < p[0] || p[1] > p[2]))
            return EINV("%s.mode is missing, and its default, the input's nominal value %g, lies "
                        "outside [lo, hi] = [%g, %g]; give mode", path, p[1], p[0], p[2]);
        break;
    case DIST_BETA:
        if ((rc = s_num(f, "alpha", path, 1, &p[0], NULL, err, errlen)) ||
            (rc = s_num(f, "beta", path, 1, &p[1], NULL, err, errlen)) ||
            (rc = s_num(f, "lo", path, 1, &p[2], NULL, err, errlen)) ||
            (rc = s_num(f, "hi", path, 1, &p[3], NULL, err, errlen)))
            return rc;
        break;
    case DIST_GAMMA:
    case DIST_WEIBULL:
        if ((rc = s_num(f, "shape", path, 1, &p[0], NULL, err, errlen)) ||
            (rc = s_num(f, "scale", path, 1, &p[1], NULL, err, errlen)) ||
            (rc = s_num(f, "loc", path, 0, &p[2], NULL, err, errlen)))
            return rc;
        break;
    case DIST_EXPONENTIAL: {
        double rate = 0;
        if ((rc = s_num(f, "rate", path, 0, &rate, &a, err, errlen)) ||
            (rc = s_num(f, "scale", path, 0, &p[0], &b, err, errlen)) ||
            (rc = s_num(f, "loc", path, 0, &p[2], NULL, err, errlen)))
            return rc;
        if (a + b != 1)
            return EINV("%s: an exponential needs exactly one of rate and scale (= 1/rate)", path);
        if (a) {
            if (!(rate > 0))
                return EINV("%s.rate must be a finite number > 0 (got %g)", path, rate);
            p[0] = 1.0 / rate;
        }
        break;
    }
    case DIST_GUMBEL:
        if ((rc = s_num(f, "loc", path, 1, &p[0], NULL, err, errlen)) ||
            (rc = s_num(f, "scale", path, 1, &p[1], NULL, err, errlen)))
            return rc;
        break;
    case DIST_DISCRETE:
        if ((rc = s_array(f, "values", path, 1, law->x, DIST_MAX_POINTS, &n, err, errlen)) ||
            (rc = s_array(f, "weights", path, 0, law->w, DIST_MAX_POINTS, &m, err, errlen)))
            return rc;
        if (m && m != n)
            return EINV("%s.weights has %d numbers but values %d: give one weight a value", path, m, n);
        for (int i = 0; !m && i < n; i++)
            law->w[i] = 1.0;
        law->n = n;
        break;
    case DIST_HISTOGRAM:
        if ((rc = s_array(f, "edges", path, 1, law->x, DIST_MAX_POINTS + 1, &n, err, errlen)) ||
            (rc = s_array(f, "counts", path, 1, law->w, DIST_MAX_POINTS, &m, err, errlen)))
            return rc;
        if (n != m + 1)
            return EINV("%s: edges must hold one number more than counts (got %d edges, %d counts)",
                        path, n, m);
        law->n = m;
        break;
    default:
        return EINV("%s.dist: %s is not read here", path, dist_name(type));
    }
    {
        char msg[256];
        if (dist_check(law, msg, sizeof msg))
            return EINV("%s (dist %s): %s", path, dist_name(type), msg);
    }
    return TS_OK;
}
