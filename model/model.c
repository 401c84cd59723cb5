/* model.c - generic helpers on a model; see model.h. The registry is
 * registry.c. */
#include "model/model.h"

#include "base/err.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int model_param_index(const model_t *m, const char *name)
{
    for (size_t i = 0; name && i < m->nparams; i++)
        if (strcmp(m->params[i].name, name) == 0)
            return (int)i;
    return -1;
}

int model_output_index(const model_t *m, const char *name)
{
    for (size_t i = 0; name && i < m->noutputs; i++)
        if (strcmp(m->outputs[i].name, name) == 0)
            return (int)i;
    return -1;
}

int model_status_index(const model_t *m, const char *name)
{
    for (size_t i = 0; name && i < m->nstatuses; i++)
        if (strcmp(m->statuses[i], name) == 0)
            return (int)i;
    return -1;
}

int model_status_is_failure(const char *name)
{
    static const char *const fail[] = { "failed", "error", "invalid_input", MODEL_INVALID_OUTPUT,
                                        "lost" };
    for (size_t i = 0; name && i < sizeof fail / sizeof *fail; i++)
        if (strcmp(name, fail[i]) == 0)
            return 1;
    return 0;
}

void model_defaults(const model_t *m, double *in)
{
    for (size_t i = 0; i < m->nparams; i++)
        in[i] = m->params[i].def;
}

int model_parse_value(const model_t *m, int p, const char *text, double *v,
                      char *err, size_t errlen)
{
    const model_param *mp;
    if (p < 0 || (size_t)p >= m->nparams)
        return ts_err(err, errlen, TS_EINVAL, "no such input");
    mp = &m->params[p];
    if (mp->kind == MODEL_CHOICE) {
        char names[256] = "";
        for (size_t i = 0; mp->choices[i]; i++) {
            if (strcmp(mp->choices[i], text) == 0) {
                *v = (double)i;
                return TS_OK;
            }
            if (i)
                strncat(names, ", ", sizeof names - strlen(names) - 1);
            strncat(names, mp->choices[i], sizeof names - strlen(names) - 1);
        }
        return ts_err(err, errlen, TS_EINVAL,
                      "%s must be one of %s (got '%s')", mp->name, names, text);
    }
    {
        char *end;
        double x;
        x = strtod(text, &end);
        if (end == text || *end != '\0')
            return ts_err(err, errlen, TS_EINVAL,
                          "%s takes a number%s%s (got '%s')", mp->name,
                          mp->unit[0] ? " in " : "", mp->unit, text);
        /* overflow reads as inf; an underflow (ERANGE too) is the nearest
         * double, a subnormal or 0, as in a study's JSON */
        if (!isfinite(x))
            return ts_err(err, errlen, TS_EINVAL,
                          "%s must be a finite number (got '%s')", mp->name, text);
        *v = x;
    }
    return TS_OK;
}

int model_check(const model_t *m, const double *in, char *err, size_t errlen)
{
    for (size_t i = 0; i < m->nparams; i++) {
        const model_param *p = &m->params[i];
        if (m->src && !isfinite(in[i]))
            return ts_err(err, errlen, TS_EINVAL, "%s must be a finite number (got %g)", p->name,
                          in[i]);
        if (p->min < p->max && !(in[i] >= p->min && in[i] <= p->max))
            return ts_err(err, errlen, TS_EINVAL, "%s must be within [%.17g, %.17g]%s%s (got %.17g)",
                          p->name, p->min, p->max, p->unit && p->unit[0] ? " " : "",
                          p->unit ? p->unit : "", in[i]);
    }
    return model_own_check(m, in, "this row", err, errlen);
}

int model_own_check(const model_t *m, const double *in, const char *what, char *err,
                    size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (m->check && m->check(in, err, errlen) != 0) {
        /* a plug-in's check may return any non-zero value, and may say
         * nothing */
        if (err && errlen && !err[0])
            snprintf(err, errlen, "model %s's check refused %s (it gave no message)", m->name,
                     what);
        return TS_EINVAL;
    }
    return TS_OK;
}

size_t model_check_rows(const model_t *m, size_t n, const double *in, unsigned char *bad)
{
    size_t np = m->nparams, ok = 0;
    int bounded = m->src != NULL;
    for (size_t j = 0; !bounded && j < np; j++)
        bounded = m->params[j].min < m->params[j].max;
    for (size_t i = 0; i < n; i++) {
        const double *row = in + i * np;
        if (bounded)
            bad[i] = model_check(m, row, NULL, 0) != TS_OK;
        else
            bad[i] = m->check && m->check(row, NULL, 0) != 0;
        ok += !bad[i];
    }
    return ok;
}

int model_output_invalid(const model_t *m, size_t j, double v, char *why, size_t len)
{
    const model_output *o = j < m->noutputs ? &m->outputs[j] : NULL;
    const char *name = o ? o->name : "?";
    if (!isfinite(v)) {
        if (why)
            snprintf(why, len, "output %s is %g although the model reported a normal flight",
                     name, v);
        return 1;
    }
    const double *r = o && m->out_range ? &m->out_range[2 * j] : NULL;
    if (r && r[0] < r[1] && !(v >= r[0] && v <= r[1])) {
        if (why)
            snprintf(why, len, "output %s is %.17g, outside the range [%.17g, %.17g]%s%s the "
                     "model declares", name, v, r[0], r[1], o->unit && o->unit[0] ? " " : "",
                     o->unit ? o->unit : "");
        return 1;
    }
    return 0;
}

int model_outputs_invalid(const model_t *m, const double *out, int infinite_only, char *why,
                          size_t len)
{
    for (size_t j = 0; j < m->noutputs; j++)
        if (isinf(out[j]))
            return model_output_invalid(m, j, out[j], why, len);
    for (size_t j = 0; !infinite_only && j < m->noutputs; j++)
        if (model_output_invalid(m, j, out[j], why, len))
            return 1;
    return 0;
}

void model_run_batch(const model_t *m, size_t n, const double *in,
                     double *out, int *status)
{
    if (!m->run) {
        for (size_t i = 0; i < n * m->noutputs; i++)
            out[i] = NAN;
        for (size_t i = 0; i < n; i++)
            status[i] = MODEL_FAILED;
        return;
    }
    if (m->run_batch) {
        m->run_batch(n, in, out, status);
        return;
    }
    for (size_t i = 0; i < n; i++)
        status[i] = m->run(in + i * m->nparams, out + i * m->noutputs);
}

void model_param_names(const model_t *m, char *buf, size_t len)
{
    if (!len)
        return;
    buf[0] = '\0';
    for (size_t i = 0; i < m->nparams; i++) {
        if (i)
            strncat(buf, ", ", len - strlen(buf) - 1);
        strncat(buf, m->params[i].name, len - strlen(buf) - 1);
    }
}
