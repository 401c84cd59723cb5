/* sn.c - see sn.h. Means and variances by two passes about the mean
 * (stats_mean_var). */
#include "num/sn.h"
#include "base/err.h"
#include "num/stats.h"

#include <ctype.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

const char *sn_type_name(sn_type t)
{
    switch (t) {
    case SN_NTB: return "ntb";
    case SN_NTB1: return "ntb1";
    case SN_NTB2: return "ntb2";
    case SN_STB: return "stb";
    case SN_LTB: return "ltb";
    }
    return "?";
}

int sn_parse(const char *text, sn_spec *out, char *err, size_t errlen)
{
    const char *colon = strchr(text, ':');
    size_t len = colon ? (size_t)(colon - text) : strlen(text);

    memset(out, 0, sizeof *out);
#define IS(w) (len == strlen(w) && strncasecmp(text, w, len) == 0)
    if (IS("ntb") || IS("target")) {
        char *end;
        if (!colon || !colon[1])
            return ts_err(err, errlen, TS_EINVAL,
                          "SN type '%s' needs a target: ntb:TARGET (e.g. ntb:33.7)", text);
        out->type = SN_NTB;
        out->target = strtod(colon + 1, &end);
        if (*end || isspace((unsigned char)colon[1]) || !isfinite(out->target))
            return ts_err(err, errlen, TS_EINVAL,
                          "SN target '%s' is not a finite number (e.g. ntb:33.7)", colon + 1);
        return TS_OK;
    }
    if (colon)
        return ts_err(err, errlen, TS_EINVAL,
                      "only the ntb SN type takes a target (got '%s')", text);
    if (IS("ntb1"))
        out->type = SN_NTB1;
    else if (IS("ntb2"))
        out->type = SN_NTB2;
    else if (IS("stb") || IS("smaller"))
        out->type = SN_STB;
    else if (IS("ltb") || IS("larger"))
        out->type = SN_LTB;
    else
        return ts_err(err, errlen, TS_EINVAL,
                      "unknown SN type '%s'; use ntb:TARGET, ntb1, ntb2, stb or ltb", text);
#undef IS
    return TS_OK;
}

const char *sn_label(const sn_spec *s, char *buf, size_t len)
{
    if (s->type == SN_NTB)
        snprintf(buf, len, "SN(ntb %g)", s->target);
    else
        snprintf(buf, len, "SN(%s)", sn_type_name(s->type));
    return buf;
}

/* -10 log10 of a mean square that is subnormal (0 < msd < DBL_MIN, so it
 * keeps only a few digits): of (y - t)^2, or of 1/y^2 when inv, over
 * terms scaled by a power of 2 (exact) so their mean is near 1. */
static double s_db_scaled(const double *y, size_t n, double t, int inv)
{
    double m = inv ? INFINITY : 0;
    for (size_t i = 0; i < n; i++) {
        double a = fabs(y[i] - t);
        m = inv ? fmin(m, a) : fmax(m, a);
    }
    int k;
    frexp(m, &k);
    double acc = 0;
    for (size_t i = 0; i < n; i++) {
        double z = ldexp(y[i] - t, -k);
        acc += inv ? 1.0 / (z * z) : z * z;
    }
    /* msd = acc/n 2^(2k) for squares, acc/n 2^(-2k) for inverse squares */
    return -10.0 * log10(acc / (double)n) + (inv ? 20.0 : -20.0) * k * log10(2.0);
}

/* -10 log10(msd). exact says whether msd can be 0 only because every
 * term is 0 (the ratio is then unbounded); when a term is not 0, an msd of
 * 0 is an underflow (the terms' squares are below the smallest double),
 * and scale says which way to rescale the response. A subnormal msd is
 * taken again from the terms y[n] (of (y - t)^2, or of 1/y^2 when inv)
 * scaled, so it keeps its digits. */
static int s_db(double msd, const char *what, int exact, const char *scale, const double *y,
                size_t n, double t, int inv, double *out, char *err, size_t errlen)
{
    if (isnan(msd) || isinf(msd))
        return ts_err(err, errlen, TS_EINVAL,
                      "the SN ratio overflows: %s exceeds the largest double; give the response "
                      "in other units (scaled down)",
                      what);
    if (!(msd > 0) && !exact)
        return ts_err(err, errlen, TS_EINVAL,
                      "the SN ratio underflows: %s is below the smallest double (it is not 0, "
                      "but its terms round to 0); give the response in other units (scaled %s)",
                      what, scale);
    if (!(msd > 0))
        return ts_err(err, errlen, TS_EINVAL,
                      "the SN ratio is unbounded: %s is %g", what, msd);
    if (msd < DBL_MIN && y) {
        *out = s_db_scaled(y, n, t, inv);
        return TS_OK;
    }
    /* An MSD of exactly 1 is 0 dB, not -0 dB (-10 * +0 is -0, printed "-0.0000"). */
    *out = msd == 1.0 ? 0.0 : -10.0 * log10(msd);
    return TS_OK;
}

/* Is every value of y[n] equal to c? */
static int s_all(const double *y, size_t n, double c)
{
    for (size_t i = 0; i < n; i++)
        if (y[i] != c)
            return 0;
    return 1;
}

int sn_compute(const sn_spec *s, const double *y, size_t n, double *out,
               char *err, size_t errlen)
{
    double mean = 0, var = 0, acc = 0;
    char lab[64];

    if (n < 1 || ((s->type == SN_NTB1 || s->type == SN_NTB2) && n < 2))
        return ts_err(err, errlen, TS_EINVAL, "%s needs at least %d values (got %zu)",
                      sn_label(s, lab, sizeof lab),
                      (s->type == SN_NTB1 || s->type == SN_NTB2) ? 2 : 1, n);
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(y[i]))
            return ts_err(err, errlen, TS_EINVAL, "%s: value %zu is not finite",
                          sn_label(s, lab, sizeof lab), i + 1);
        mean += y[i];
    }
    mean /= (double)n;
    switch (s->type) {
    case SN_NTB:
        for (size_t i = 0; i < n; i++)
            acc += (y[i] - s->target) * (y[i] - s->target);
        return s_db(acc / (double)n, "the mean squared deviation from the target",
                    s_all(y, n, s->target), "up", y, n, s->target, 0, out, err, errlen);
    case SN_NTB1:
    case SN_NTB2:
        stats_mean_var(y, n, 0, &mean, &var);
        if (isnan(var)) /* stats_mean_var: the squared deviations underflow */
            var = 0;
        if (s->type == SN_NTB1)
            return s_db(var, "the variance", s_all(y, n, y[0]), "up", NULL, 0, 0, 0, out, err,
                        errlen); /* var is 0 or normal (stats_mean_var) */
        if (!(var > 0) && !s_all(y, n, y[0]))
            return ts_err(err, errlen, TS_EINVAL,
                          "the SN ratio underflows: the variance is below the smallest double "
                          "(the values differ, but their deviations' squares round to 0); give "
                          "the response in other units (scaled up)");
        if (!(var > 0))
            return ts_err(err, errlen, TS_EINVAL,
                          "the SN ratio is unbounded: the variance is 0");
        if (mean == 0)
            return ts_err(err, errlen, TS_EINVAL,
                          "the SN ratio is unbounded: the mean is 0 (use ntb1 or ntb:TARGET)");
        if (isfinite(mean * mean / var) && mean * mean / var > 0) {
            *out = 10.0 * log10(mean * mean / var);
            return TS_OK;
        }
        /* mean^2 or the ratio past a double's range (a mean of 1e160,
         * a sd of 1e150): its logarithm is not */
        if (isfinite(mean) && isfinite(var)) {
            *out = 20.0 * log10(fabs(mean)) - 10.0 * log10(var);
            return TS_OK;
        }
        return ts_err(err, errlen, TS_EINVAL,
                      "the SN ratio overflows: the %s exceeds the largest double; give the "
                      "response in other units (scaled down)", isfinite(mean) ? "variance" : "mean");
    case SN_STB:
        for (size_t i = 0; i < n; i++)
            acc += y[i] * y[i];
        return s_db(acc / (double)n, "the mean square", s_all(y, n, 0), "up", y, n, 0, 0, out, err,
                    errlen);
    case SN_LTB:
        for (size_t i = 0; i < n; i++) {
            if (y[i] == 0)
                return ts_err(err, errlen, TS_EINVAL,
                              "larger-the-better SN is unbounded: value %zu is 0", i + 1);
            acc += 1.0 / (y[i] * y[i]);
        }
        /* no value is 0: a mean of 1/y^2 of 0 is always an underflow
         * (values past about 1.3e154, whose squares overflow) */
        return s_db(acc / (double)n, "the mean of 1/y^2", 0, "down", y, n, 0, 1, out, err, errlen);
    }
    return ts_err(err, errlen, TS_EINVAL, "unknown SN type %d", (int)s->type);
}
