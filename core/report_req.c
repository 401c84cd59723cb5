/* report_req.c - a study's requirements in its report: the share of rows
 * meeting every bound on the outputs with its Clopper-Pearson interval and
 * the verdict against the required reliability (section "reliability"),
 * and the miss of each output from its target (section "miss"); see
 * report_int.h and docs/STUDY.md "Requirements". */
#include "core/report_int.h"

#include "base/err.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

void report_req_init(report_req *q, const study_requirements *r)
{
    memset(q, 0, sizeof *q);
    q->r = r;
    for (size_t k = 0; k < STUDY_MAX_REQS; k++) {
        stats_acc_init(&q->miss[k]);
        stats_acc_init(&q->amiss[k]);
    }
}

void report_req_add(report_req *q, const double *out, int status)
{
    const study_requirements *r = q->r;
    int all = status == 0;

    q->n += 1;
    for (size_t k = 0; k < r->nbounds; k++) {
        double y = out[r->bound[k].index];
        int ok = status == 0 && isfinite(y) && y >= r->bound[k].min && y <= r->bound[k].max;
        q->meet[k] += ok;
        all = all && ok;
    }
    if (r->nbounds)
        q->all += all;
    if (!r->targets_given || status != 0)
        return;
    for (size_t k = 0; k < r->ntargets; k++) {
        double d = out[r->target[k].index] - r->target[k].value;
        stats_acc_add(&q->miss[k], d);
        stats_acc_add(&q->amiss[k], fabs(d));
    }
}

void report_req_merge(report_req *q, const report_req *b)
{
    q->n += b->n;
    q->all += b->all;
    for (size_t k = 0; k < STUDY_MAX_REQS; k++) {
        q->meet[k] += b->meet[k];
        stats_acc_merge(&q->miss[k], &b->miss[k]);
        stats_acc_merge(&q->amiss[k], &b->amiss[k]);
    }
}

static cJSON *s_num(double v)
{
    return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull();
}

/* The default lifesat box keeps the report's layout: its "area" alone. */
static int s_area(const study_requirements *r, const model_t *m, double a[4])
{
    int lat = -1, lon = -1;
    if (strcmp(m->name, "lifesat") != 0 || r->nbounds != 2)
        return 0;
    for (int k = 0; k < 2; k++) {
        if (strcmp(r->bound[k].output, "latitude") == 0)
            lat = k;
        else if (strcmp(r->bound[k].output, "longitude") == 0)
            lon = k;
    }
    if (lat < 0 || lon < 0 || !isfinite(r->bound[lat].min) || !isfinite(r->bound[lat].max) ||
        !isfinite(r->bound[lon].min) || !isfinite(r->bound[lon].max))
        return 0;
    a[0] = r->bound[lat].min;
    a[1] = r->bound[lat].max;
    a[2] = r->bound[lon].min;
    a[3] = r->bound[lon].max;
    return 1;
}

static void s_reliability(const report_req *q, const model_t *m, cJSON *sec, cJSON *rep)
{
    const study_requirements *r = q->r;
    stats_reliability rel;
    double area[4];
    char err[TS_ERRLEN];
    int have_req = isfinite(r->reliability);
    cJSON *o;

    if (q->n < 1)
        return;
    if (stats_reliability_compute((size_t)q->all, (size_t)q->n, r->confidence,
                                  have_req ? r->reliability : 1.0, &rel, err, sizeof err)) {
        report_int_note(rep, "no reliability: %s", err);
        return;
    }
    if (s_area(r, m, area)) {
        stats_area a = { area[0], area[1], area[2], area[3] };
        o = stats_reliability_json(&rel, &a);
    } else {
        o = stats_reliability_json(&rel, NULL);
    }
    if (!o)
        return;
    if (!have_req) {
        cJSON_ReplaceItemInObject(o, "required", cJSON_CreateNull());
        cJSON_DeleteItemFromObject(o, "point_meets");
        cJSON_DeleteItemFromObject(o, "demonstrated");
    }
    if (r->bounds_given) {
        cJSON *arr = cJSON_AddArrayToObject(o, "requirements");
        for (size_t k = 0; arr && k < r->nbounds; k++) {
            cJSON *b = cJSON_CreateObject();
            if (!b)
                break;
            cJSON_AddStringToObject(b, "output", r->bound[k].output);
            cJSON_AddItemToObject(b, "min", s_num(r->bound[k].min));
            cJSON_AddItemToObject(b, "max", s_num(r->bound[k].max));
            cJSON_AddNumberToObject(b, "meeting", q->meet[k]);
            cJSON_AddItemToArray(arr, b);
        }
    }
    cJSON_AddItemToArray(sec, o);
}

static void s_miss(const report_req *q, cJSON *sec)
{
    const study_requirements *r = q->r;
    cJSON *o = cJSON_CreateObject(), *arr;

    if (!o)
        return;
    cJSON_AddStringToObject(o, "kind", "miss");
    arr = cJSON_AddArrayToObject(o, "targets");
    for (size_t k = 0; arr && k < r->ntargets; k++) {
        stats_summary d, a;
        cJSON *t = cJSON_CreateObject();
        if (!t)
            break;
        stats_acc_summary(&q->miss[k], &d);
        stats_acc_summary(&q->amiss[k], &a);
        cJSON_AddStringToObject(t, "output", r->target[k].output);
        cJSON_AddNumberToObject(t, "target", r->target[k].value);
        cJSON_AddNumberToObject(t, "n", (double)d.n);
        cJSON_AddItemToObject(t, "bias", s_num(d.mean));
        cJSON_AddItemToObject(t, "sd", s_num(d.sd));
        /* root mean square miss: sqrt(mean d^2) = sqrt(bias^2 + (n-1)/n sd^2) */
        cJSON_AddItemToObject(t, "rms", s_num(d.n ? sqrt(d.sumsq / (double)d.n) : NAN));
        cJSON_AddItemToObject(t, "mean_abs", s_num(a.mean));
        cJSON_AddItemToObject(t, "max_abs", s_num(a.max));
        /* a miss past a double (a row's y - target overflows) is not in
         * the figures; squares of misses that underflow leave sd and rms
         * null: say which, and the fix, rather than a bare "-" */
        char why[320];
        if (d.nonfinite > 0)
            snprintf(why, sizeof why,
                     "the miss (%s - target) of %.0f of %.0f rows overflows a double, so they "
                     "are left out of every figure here; give the output and its target in "
                     "other units (scaled down)",
                     r->target[k].output, (double)d.nonfinite, (double)(d.n + d.nonfinite));
        else if (d.underflow)
            snprintf(why, sizeof why,
                     "misses up to %.4g are too small for a double in the sums of squares: "
                     "their squares underflow, so %s unavailable; give the output and its "
                     "target in other units (scaled up)",
                     a.max, isfinite(d.sd) || d.n < 2 ? "the RMS is" : "the sd and the RMS are");
        else if (d.n > 0 && ((!isfinite(d.sd) && d.n >= 2) || !isfinite(d.sumsq)))
            snprintf(why, sizeof why,
                     "misses up to %.4g overflow a double in the sums of squares, so %s "
                     "unavailable; give the output and its target in other units (scaled down)",
                     a.max, isfinite(d.sd) || d.n < 2 ? "the RMS is" : "the sd and the RMS are");
        else
            why[0] = '\0';
        if (why[0])
            cJSON_AddStringToObject(t, "why", why);
        cJSON_AddItemToArray(arr, t);
    }
    cJSON_AddItemToArray(sec, o);
}

void report_req_sections(const report_req *q, const model_t *m, cJSON *sec, cJSON *rep)
{
    if (q->r->nbounds)
        s_reliability(q, m, sec, rep);
    if (q->r->targets_given && q->r->ntargets)
        s_miss(q, sec);
}
