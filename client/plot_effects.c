/* plot_effects.c - see plot_effects.h. */
#include "client/plot_effects.h"

#include "base/err.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const cJSON *s_get(const cJSON *o, const char *k)
{
    return cJSON_GetObjectItemCaseSensitive(o, k);
}

static double s_num(const cJSON *v)
{
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static const cJSON *s_section(const cJSON *tables, const char *kind, const char *resp)
{
    const cJSON *x;
    cJSON_ArrayForEach(x, s_get(tables, "sections")) {
        const cJSON *k = s_get(x, "kind"), *r = s_get(x, "response");
        if (cJSON_IsString(k) && strcmp(k->valuestring, kind) == 0 &&
            (!resp || (cJSON_IsString(r) && strcmp(r->valuestring, resp) == 0)))
            return x;
    }
    return NULL;
}

int plot_effects_robust(const cJSON *tables, const char *resp, const char *path,
                        const char *title, int *found, char *err, size_t errlen)
{
    const cJSON *sec = s_section(tables, "robust", resp), *names, *fl, *t;
    size_t nf, nt, np = 0, maxl = 0;
    int rc;
    *found = 0;
    if (!sec)
        return TS_OK;
    *found = 1;
    names = s_get(sec, "factors");
    fl = s_get(sec, "factor_levels");
    nf = (size_t)cJSON_GetArraySize(names);
    nt = (size_t)cJSON_GetArraySize(s_get(sec, "tables"));
    for (size_t a = 0; a < nf; a++) {
        size_t l = (size_t)cJSON_GetArraySize(cJSON_GetArrayItem(fl, (int)a));
        if (l > maxl)
            maxl = l;
    }
    if (nf == 0 || nt == 0 || maxl == 0)
        return ts_err(err, errlen, TS_EINVAL, "the robust tables of %s have no factors or levels", resp);
    plot_effects_panel *pn = calloc(nt, sizeof *pn);
    plot_factor *fac = calloc(nt * nf, sizeof *fac);
    double *lev = calloc(nf * maxl, sizeof *lev), *mean = calloc(nt * nf * maxl, sizeof *mean);
    char (*lab)[96] = calloc(nt, sizeof *lab), tt[400];
    if (!pn || !fac || !lev || !mean || !lab) {
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        goto out;
    }
    for (size_t a = 0; a < nf; a++)
        for (size_t l = 0; l < maxl; l++)
            lev[a * maxl + l] = s_num(cJSON_GetArrayItem(cJSON_GetArrayItem(fl, (int)a), (int)l));
    cJSON_ArrayForEach(t, s_get(sec, "tables")) {
        const cJSON *ch = s_get(t, "characteristic"), *tf = s_get(t, "factors");
        const char *c = cJSON_IsString(ch) ? ch->valuestring : "?";
        if (!cJSON_IsTrue(s_get(t, "available")) || (size_t)cJSON_GetArraySize(tf) != nf)
            continue;
        if (strcmp(c, "mean") == 0)
            snprintf(lab[np], sizeof lab[np], "mean of %s", resp);
        else if (strcmp(c, "sd") == 0)
            snprintf(lab[np], sizeof lab[np], "sigma of %s", resp);
        else
            snprintf(lab[np], sizeof lab[np], "%s of %s (dB)", c, resp);
        for (size_t a = 0; a < nf; a++) {
            const cJSON *lm = s_get(cJSON_GetArrayItem(tf, (int)a), "level_means");
            plot_factor *x = &fac[np * nf + a];
            double *m = mean + (np * nf + a) * maxl;
            x->name = cJSON_IsString(cJSON_GetArrayItem(names, (int)a))
                          ? cJSON_GetArrayItem(names, (int)a)->valuestring : "?";
            x->nlevels = (size_t)cJSON_GetArraySize(lm);
            if (x->nlevels > maxl)
                x->nlevels = maxl;
            for (size_t l = 0; l < x->nlevels; l++)
                m[l] = s_num(cJSON_GetArrayItem(lm, (int)l));
            x->level = lev + a * maxl;
            x->mean = m;
            x->coded = 1;
        }
        pn[np].ylabel = lab[np];
        pn[np].fac = fac + np * nf;
        pn[np].nf = nf;
        pn[np].grand = s_num(s_get(t, "grand"));
        np++;
    }
    if (np == 0) {
        rc = ts_err(err, errlen, TS_EINVAL, "no characteristic of %s has response tables", resp);
        goto out;
    }
    snprintf(tt, sizeof tt, "%s: main effects on the mean, sigma and SN ratios of %s (inner array)",
             title, resp);
    rc = plot_main_effects_panels(path, tt, pn, np, err, errlen);
out:
    free(pn);
    free(fac);
    free(lev);
    free(mean);
    free(lab);
    return rc;
}

size_t plot_effects_code(const double *lev, size_t nl, double v)
{
    size_t best = nl;
    double bd = INFINITY;
    for (size_t l = 0; l < nl; l++) {
        double d = fabs(v - lev[l]);
        if (d < bd) {
            bd = d;
            best = l;
        }
    }
    return best < nl && bd <= 1e-9 * (fabs(v) + 1e-300) ? best : nl;
}

size_t plot_effects_levels(const cJSON *tables, const char *name, double *lev, size_t maxl)
{
    const cJSON *x, *f;
    cJSON_ArrayForEach(x, s_get(tables, "sections")) {
        const cJSON *k = s_get(x, "kind");
        if (!cJSON_IsString(k) || strcmp(k->valuestring, "anova") != 0)
            continue;
        cJSON_ArrayForEach(f, s_get(x, "factors")) {
            const cJSON *nm = s_get(f, "name"), *lv = s_get(f, "level_values");
            size_t nl = (size_t)cJSON_GetArraySize(lv);
            if (!cJSON_IsString(nm) || strcmp(nm->valuestring, name) != 0 || !cJSON_IsArray(lv) ||
                nl < 2 || nl > maxl)
                continue;
            for (size_t l = 0; l < nl; l++)
                lev[l] = s_num(cJSON_GetArrayItem(lv, (int)l));
            return nl;
        }
    }
    return 0;
}

size_t plot_effects_design(const cJSON *tables, const proto_rows *r, const double *y,
                           plot_factor *fac, double *lev, double *mean, size_t maxf,
                           size_t maxl)
{
    const cJSON *x, *an = NULL, *f;
    size_t nf = 0;
    cJSON_ArrayForEach(x, s_get(tables, "sections")) {
        const cJSON *k = s_get(x, "kind"), *f0 = cJSON_GetArrayItem(s_get(x, "factors"), 0);
        if (cJSON_IsString(k) && strcmp(k->valuestring, "anova") == 0 && s_get(f0, "level_values")) {
            an = x;
            break;
        }
    }
    cJSON_ArrayForEach(f, s_get(an, "factors")) {
        const cJSON *nm = s_get(f, "name"), *lv = s_get(f, "level_values");
        size_t nl = (size_t)cJSON_GetArraySize(lv), c = 0;
        double sum[64] = { 0 };
        size_t cnt[64] = { 0 };
        if (!lv || cJSON_IsTrue(s_get(f, "interaction")))
            continue; /* interactions have no levels of their own */
        if (!cJSON_IsString(nm) || nf == maxf || nl < 2 || nl > maxl || nl > 64)
            return 0;
        while (c < r->nin && strcmp(r->in_names[c], nm->valuestring) != 0)
            c++;
        if (c == r->nin)
            return 0;
        for (size_t l = 0; l < nl; l++)
            lev[nf * maxl + l] = s_num(cJSON_GetArrayItem(lv, (int)l));
        for (size_t i = 0; i < r->n; i++) {
            /* the level this value is (stored tables print numbers to 15
             * digits, so the match allows for the last ones) */
            size_t l = plot_effects_code(lev + nf * maxl, nl, r->in[i * r->nin + c]);
            if (!isfinite(y[i]) || l == nl)
                continue;
            sum[l] += y[i];
            cnt[l]++;
        }
        for (size_t l = 0; l < nl; l++)
            mean[nf * maxl + l] = cnt[l] ? sum[l] / (double)cnt[l] : NAN;
        fac[nf].name = nm->valuestring;
        fac[nf].nlevels = nl;
        fac[nf].level = lev + nf * maxl;
        fac[nf].mean = mean + nf * maxl;
        fac[nf].coded = 1;
        nf++;
    }
    return nf;
}
