/* report_campaign.c - the report of a campaign from its children's
 * reports: per group the table of its runs (each child's n, mean and
 * sigma, their average and spread: Table 4.6's layout), the Welch test
 * its "compare" asks for (Sec. 4.2, Table 4.6) and the one-at-a-time shares of a group whose children each disperse
 * one factor (Table 4.8). See report.h. */
#include "core/report.h"

#include "base/err.h"
#include "core/report_int.h"
#include "num/sensitivity.h"
#include "num/stats.h"
#include "num/welch.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* --- campaigns --------------------------------------------------------------- */

/* The "stats" section of response name in a child report. */
static const cJSON *s_child_stats(const cJSON *child, const char *name)
{
    const cJSON *x;

    cJSON_ArrayForEach(x, cJSON_GetObjectItemCaseSensitive(child, "sections")) {
        const cJSON *k = cJSON_GetObjectItemCaseSensitive(x, "kind");
        const cJSON *n = cJSON_GetObjectItemCaseSensitive(x, "name");
        if (cJSON_IsString(k) && strcmp(k->valuestring, "stats") == 0 && cJSON_IsString(n) &&
            strcmp(n->valuestring, name) == 0)
            return x;
    }
    return NULL;
}

static double s_num(const cJSON *o, const char *k)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, k);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* Parse child i; NULL on failure. */
static study_t *s_child(const study_t *s, size_t i)
{
    char *text = NULL;
    study_t *c = NULL;

    if (study_child_spec(s, i, &text, NULL, 0))
        return NULL;
    if (study_parse(text, strlen(text), NULL, &c, NULL, 0))
        c = NULL;
    free(text);
    return c;
}

static void s_campaign_compare(const study_t *s, const cJSON *const *child, size_t nchild,
                               cJSON *sec, cJSON *rep)
{
    const study_compare *c = study_get_compare(s);
    size_t n = study_nchildren(s);
    double *a = calloc(n + 1, sizeof *a), *b = calloc(n + 1, sizeof *b);
    size_t na = 0, nb = 0, missing = 0;
    int sigma = strcmp(c->statistic, "sigma") == 0;
    welch_result w;
    char err[TS_ERRLEN], label[2 * STUDY_NAME_MAX + 16];

    if (!a || !b) {
        report_int_note(rep, "out of memory: no comparison");
        goto out;
    }
    for (size_t i = 0; i < n; i++) {
        const char *g = study_child_group(s, i);
        const cJSON *st = i < nchild && child[i] ? s_child_stats(child[i], c->response) : NULL;
        double v = st ? s_num(st, sigma ? "sd" : "mean") : NAN;
        if (!g)
            continue;
        if (!isfinite(v)) {
            if (strcmp(g, c->group_a) == 0 || strcmp(g, c->group_b) == 0)
                missing++;
            continue;
        }
        if (strcmp(g, c->group_a) == 0)
            a[na++] = v;
        else if (strcmp(g, c->group_b) == 0)
            b[nb++] = v;
    }
    if (missing)
        report_int_note(rep, "comparison: %zu children have no %s of %s and were left out", missing,
               c->statistic, c->response);
    snprintf(label, sizeof label, "%s of %s", c->statistic, c->response);
    if (welch_test(a, na, b, nb, &w, err, sizeof err)) {
        report_int_note(rep, "comparison %s: %s", label, err);
        goto out;
    }
    cJSON_AddItemToArray(sec, welch_json(&w, c->group_a, c->group_b, label));
out:
    free(a);
    free(b);
}

static void s_campaign_oat(const study_t *s, const cJSON *const *child, size_t nchild,
                           cJSON *sec, cJSON *rep)
{
    size_t n = study_nchildren(s);
    char (*done)[STUDY_NAME_MAX] = calloc(n + 1, sizeof *done);
    size_t ndone = 0;

    if (!done)
        return;
    for (size_t i = 0; i < n; i++) {
        const char *g = study_child_group(s, i);
        size_t members = 0, ok = 1, seen = 0;
        stats_acc *acc = calloc(n + 1, sizeof *acc);
        const char **names = calloc(n + 1, sizeof *names);
        char (*fname)[STUDY_NAME_MAX] = calloc(n + 1, sizeof *fname);
        char resp[STUDY_NAME_MAX] = "";
        if (!g || !acc || !names || !fname) {
            free(acc);
            free(names);
            free(fname);
            continue;
        }
        for (size_t k = 0; k < ndone; k++)
            if (strcmp(done[k], g) == 0)
                seen = 1;
        if (seen) {
            free(acc);
            free(names);
            free(fname);
            continue;
        }
        snprintf(done[ndone++], STUDY_NAME_MAX, "%s", g);
        for (size_t j = 0; j < n && ok; j++) {
            const char *gj = study_child_group(s, j);
            study_t *c;
            const study_design *d;
            const cJSON *st;
            if (!gj || strcmp(gj, g) != 0)
                continue;
            c = s_child(s, j);
            d = c ? study_get_design(c) : NULL;
            if (!c || !d || d->nfactors != 1 || study_nresponses(c) < 1) {
                ok = 0;
                study_destroy(&c);
                break;
            }
            if (!resp[0])
                snprintf(resp, sizeof resp, "%s", study_response(c, 0));
            snprintf(fname[members], STUDY_NAME_MAX, "%s", d->factors[0].name);
            names[members] = fname[members];
            st = j < nchild && child[j] ? s_child_stats(child[j], resp) : NULL;
            stats_acc_init(&acc[members]);
            if (st) {
                acc[members].n = s_num(st, "n");
                acc[members].mean = s_num(st, "mean");
                acc[members].m2 = s_num(st, "ss");
            }
            if (!st || !isfinite(acc[members].m2))
                ok = 0;
            members++;
            study_destroy(&c);
        }
        if (ok && members >= 2) {
            char err[TS_ERRLEN];
            stats_acc all;
            int have_all = 0;
            cJSON *o;
            /* the all-at-once run: a child of another group dispersing more
             * than one factor, with the same response */
            for (size_t j = 0; j < n && !have_all; j++) {
                const char *gj = study_child_group(s, j);
                study_t *c;
                const study_design *d;
                const cJSON *st;
                if (!gj || strcmp(gj, g) == 0 || j >= nchild || !child[j])
                    continue;
                c = s_child(s, j);
                d = c ? study_get_design(c) : NULL;
                st = s_child_stats(child[j], resp);
                if (d && d->nfactors > 1 && st && isfinite(s_num(st, "ss"))) {
                    stats_acc_init(&all);
                    all.n = s_num(st, "n");
                    all.mean = s_num(st, "mean");
                    all.m2 = s_num(st, "ss");
                    have_all = 1;
                }
                study_destroy(&c);
            }
            o = sens_oat_json(names, acc, members, have_all ? &all : NULL, resp, err, sizeof err);
            if (o)
                cJSON_AddItemToArray(sec, o);
            else
                report_int_note(rep, "one-at-a-time shares of group %s: %s", g, err);
        }
        free(acc);
        free(names);
        free(fname);
    }
    free(done);
}

/* The statistic (mean or sd) of k values: average, standard deviation
 * across them (n - 1; what Table 4.6 calls the standard error, after
 * Sokal and Rohlf: the spread of one run's estimate) and the standard error
 * of the average (that over sqrt(k)). */
static cJSON *s_spread(const double *v, size_t k)
{
    cJSON *o = cJSON_CreateObject();
    stats_acc a;
    stats_summary sum;

    if (!o)
        return NULL;
    stats_acc_init(&a);
    for (size_t i = 0; i < k; i++)
        if (isfinite(v[i]))
            stats_acc_add(&a, v[i]);
    stats_acc_summary(&a, &sum);
    cJSON_AddNumberToObject(o, "runs", a.n);
    if (a.n >= 1)
        cJSON_AddNumberToObject(o, "average", sum.mean);
    else
        cJSON_AddNullToObject(o, "average");
    if (a.n >= 2) {
        cJSON_AddNumberToObject(o, "sd", sum.sd);
        cJSON_AddNumberToObject(o, "se", sum.sd / sqrt(a.n));
    } else {
        cJSON_AddNullToObject(o, "sd");
        cJSON_AddNullToObject(o, "se");
    }
    return o;
}

static void s_add_num(cJSON *o, const char *k, double v)
{
    if (isfinite(v))
        cJSON_AddNumberToObject(o, k, v);
    else
        cJSON_AddNullToObject(o, k);
}

/* One "repeats" section per group: each child's n, mean and sigma of every
 * response its report has statistics of, and the group's average, spread
 * and standard error of those means and sigmas (Table 4.6's layout, also
 * for plain repeats such as the six seeds of Figures 2.4-2.6). */
static void s_campaign_repeats(const study_t *s, const cJSON *const *child, size_t nchild,
                               cJSON *sec, cJSON *rep)
{
    size_t n = study_nchildren(s), ndone = 0;
    char (*done)[STUDY_NAME_MAX] = calloc(n + 1, sizeof *done);
    size_t *member = calloc(n + 1, sizeof *member);
    double *mv = calloc(n + 1, sizeof *mv), *sv = calloc(n + 1, sizeof *sv);

    if (!done || !member || !mv || !sv) {
        report_int_note(rep, "out of memory: no table of the runs");
        goto out;
    }
    for (size_t i = 0; i < n; i++) {
        const char *g = study_child_group(s, i);
        size_t nm = 0, seen = 0, missing = 0;
        cJSON *o, *resp, *ch, *summ;
        if (!g)
            continue;
        for (size_t k = 0; k < ndone; k++)
            if (strcmp(done[k], g) == 0)
                seen = 1;
        if (seen)
            continue;
        snprintf(done[ndone++], STUDY_NAME_MAX, "%s", g);
        for (size_t j = i; j < n; j++) {
            const char *gj = study_child_group(s, j);
            if (gj && strcmp(gj, g) == 0)
                member[nm++] = j;
        }
        o = cJSON_CreateObject();
        if (!o)
            break;
        cJSON_AddStringToObject(o, "kind", "repeats");
        cJSON_AddStringToObject(o, "group", g);
        cJSON_AddNumberToObject(o, "count", (double)nm);
        resp = cJSON_AddArrayToObject(o, "responses");
        /* the responses: every stats section of the members, in order */
        for (size_t m = 0; m < nm; m++) {
            size_t j = member[m];
            const cJSON *x;
            if (j >= nchild || !child[j]) {
                missing++;
                continue;
            }
            cJSON_ArrayForEach(x, cJSON_GetObjectItemCaseSensitive(child[j], "sections")) {
                const cJSON *k = cJSON_GetObjectItemCaseSensitive(x, "kind");
                const cJSON *nmj = cJSON_GetObjectItemCaseSensitive(x, "name");
                const cJSON *r;
                int have = 0;
                if (!cJSON_IsString(k) || strcmp(k->valuestring, "stats") != 0 ||
                    !cJSON_IsString(nmj))
                    continue;
                cJSON_ArrayForEach(r, resp)
                    if (strcmp(r->valuestring, nmj->valuestring) == 0)
                        have = 1;
                if (!have)
                    cJSON_AddItemToArray(resp, cJSON_CreateString(nmj->valuestring));
            }
        }
        ch = cJSON_AddArrayToObject(o, "children");
        for (size_t m = 0; m < nm; m++) {
            size_t j = member[m];
            cJSON *c = cJSON_CreateObject(), *vals;
            const cJSON *r, *nmc = j < nchild && child[j]
                                        ? cJSON_GetObjectItemCaseSensitive(child[j], "study")
                                        : NULL;
            study_t *cs = NULL;
            if (!c)
                break;
            if (cJSON_IsString(nmc)) {
                cJSON_AddStringToObject(c, "name", nmc->valuestring);
            } else if ((cs = s_child(s, j)) != NULL) {
                cJSON_AddStringToObject(c, "name", study_name(cs));
                study_destroy(&cs);
            } else {
                char nm2[32];
                snprintf(nm2, sizeof nm2, "child %zu", j + 1);
                cJSON_AddStringToObject(c, "name", nm2);
            }
            cJSON_AddNumberToObject(c, "child", (double)j);
            cJSON_AddBoolToObject(c, "finished", j < nchild && child[j] != NULL);
            vals = cJSON_AddArrayToObject(c, "values");
            cJSON_ArrayForEach(r, resp) {
                const cJSON *st = j < nchild && child[j] ? s_child_stats(child[j], r->valuestring)
                                                         : NULL;
                cJSON *v = cJSON_CreateObject();
                cJSON_AddStringToObject(v, "response", r->valuestring);
                s_add_num(v, "n", st ? s_num(st, "n") : NAN);
                s_add_num(v, "mean", st ? s_num(st, "mean") : NAN);
                s_add_num(v, "sd", st ? s_num(st, "sd") : NAN);
                cJSON_AddItemToArray(vals, v);
            }
            cJSON_AddItemToArray(ch, c);
        }
        summ = cJSON_AddArrayToObject(o, "summary");
        {
            const cJSON *r;
            cJSON_ArrayForEach(r, resp) {
                cJSON *v = cJSON_CreateObject();
                for (size_t m = 0; m < nm; m++) {
                    size_t j = member[m];
                    const cJSON *st = j < nchild && child[j]
                                          ? s_child_stats(child[j], r->valuestring)
                                          : NULL;
                    mv[m] = st ? s_num(st, "mean") : NAN;
                    sv[m] = st ? s_num(st, "sd") : NAN;
                }
                cJSON_AddStringToObject(v, "response", r->valuestring);
                cJSON_AddItemToObject(v, "mean", s_spread(mv, nm));
                cJSON_AddItemToObject(v, "sd", s_spread(sv, nm));
                cJSON_AddItemToArray(summ, v);
            }
        }
        if (missing)
            report_int_note(rep, "group %s: %zu of %zu runs have no report and are left out of "
                                 "its averages", g, missing, nm);
        cJSON_AddItemToArray(sec, o);
    }
out:
    free(done);
    free(member);
    free(mv);
    free(sv);
}

int report_campaign(const study_t *s, const cJSON *const *child, size_t nchild, cJSON **out,
                    char *err, size_t errlen)
{
    cJSON *rep, *sec;

    *out = NULL;
    if (study_get_kind(s) != STUDY_CAMPAIGN)
        return ts_err(err, errlen, TS_EINVAL,
                      "study '%s' is not a campaign: its report is report_build", study_name(s));
    rep = report_int_new(s);
    if (!rep)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    sec = cJSON_GetObjectItemCaseSensitive(rep, "sections");
    cJSON_AddNumberToObject(rep, "children", (double)study_nchildren(s));
    s_campaign_repeats(s, child, nchild, sec, rep);
    if (study_get_compare(s))
        s_campaign_compare(s, child, nchild, sec, rep);
    s_campaign_oat(s, child, nchild, sec, rep);
    *out = rep;
    return TS_OK;
}

