/* study.c - parse and validate a study spec (docs/STUDY.md); see study.h.
 *
 * The parser walks the JSON once, refusing unknown keys (so typos are
 * caught) and naming every bad field by its JSON path. Kinds are a table:
 * a new kind adds a row to s_kinds and a case in s_parse_design and
 * study_rows (study_rows.c). Campaign and robust child specs are built in
 * study_child.c. */
#include "core/study.h"

#include "core/err.h"
#include "core/levels.h"
#include "core/sample.h"
#include "core/study_int.h"
#include "worker/flight.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const s_kinds[STUDY_NKINDS] = {
    [STUDY_SINGLE] = "single", [STUDY_OA] = "oa", [STUDY_MC] = "mc",
    [STUDY_LHS] = "lhs", [STUDY_QMC] = "qmc", [STUDY_TAYLOR] = "taylor",
    [STUDY_SOBOL] = "sobol", [STUDY_ROBUST] = "robust",
    [STUDY_CAMPAIGN] = "campaign",
};

const char *study_kind_name(study_kind k)
{
    return (k >= 0 && k < STUDY_NKINDS) ? s_kinds[k] : NULL;
}

const char *study_kind_list(void)
{
    return "single, oa, mc, lhs, qmc, taylor, sobol, robust, campaign";
}

void study_limits_default(study_limits *lim)
{
    lim->max_rows = STUDY_DEFAULT_MAX_ROWS;
    lim->max_spec_bytes = STUDY_DEFAULT_MAX_SPEC_BYTES;
    lim->max_children = STUDY_DEFAULT_MAX_CHILDREN;
}

/* ---- JSON helpers: every error names the path ---- */

#define EINV(...) ts_err(err, errlen, TS_EINVAL, __VA_ARGS__)

/* Refuse keys of obj not in the NULL-terminated list. Keys starting with
 * "x-" and "comment" are free for notes. */
static int s_known_keys(const cJSON *obj, const char *path, const char *const *keys,
                        char *err, size_t errlen)
{
    const cJSON *it;
    cJSON_ArrayForEach(it, obj) {
        int ok = 0;
        char list[512] = "";
        if (!it->string)
            continue;
        if (strncmp(it->string, "x-", 2) == 0 || strcmp(it->string, "comment") == 0)
            continue;
        for (size_t i = 0; keys[i]; i++)
            if (strcmp(it->string, keys[i]) == 0)
                ok = 1;
        if (ok)
            continue;
        for (size_t i = 0; keys[i]; i++) {
            size_t l = strlen(list);
            snprintf(list + l, sizeof list - l, "%s%s", i ? ", " : "", keys[i]);
        }
        return EINV("%s%s%s: unknown field (known fields: %s)", path, *path ? "." : "",
                    it->string, list);
    }
    return TS_OK;
}

/* Fetch a finite number; *v untouched when absent and !required. */
static int s_number(const cJSON *obj, const char *key, const char *path, int required,
                    double *v, int *present, char *err, size_t errlen)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (present)
        *present = it != NULL;
    if (!it) {
        if (required)
            return EINV("%s.%s is missing (give a number)", path, key);
        return TS_OK;
    }
    if (!cJSON_IsNumber(it) || !isfinite(it->valuedouble))
        return EINV("%s.%s must be a finite number", path, key);
    *v = it->valuedouble;
    return TS_OK;
}

static int s_string(const cJSON *obj, const char *key, const char *path, int required,
                    const char **v, char *err, size_t errlen)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!it) {
        if (required)
            return EINV("%s%s%s is missing (give a string)", path, *path ? "." : "", key);
        return TS_OK;
    }
    if (!cJSON_IsString(it) || !it->valuestring)
        return EINV("%s%s%s must be a string", path, *path ? "." : "", key);
    *v = it->valuestring;
    return TS_OK;
}

/* An integer in [lo, hi]. */
static int s_integer(const cJSON *obj, const char *key, const char *path, int required,
                     double lo, double hi, double *v, int *present, char *err, size_t errlen)
{
    int rc = s_number(obj, key, path, required, v, present, err, errlen);
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (rc || !it)
        return rc;
    if (*v != floor(*v) || *v < lo || *v > hi)
        return EINV("%s.%s must be an integer from %.0f to %.0f (got %g)", path, key, lo, hi, *v);
    return TS_OK;
}

static int s_copy_name(char *dst, const char *src, const char *path, char *err, size_t errlen)
{
    if (!src[0] || strlen(src) >= STUDY_NAME_MAX)
        return EINV("%s must be 1 to %d characters", path, STUDY_NAME_MAX - 1);
    snprintf(dst, STUDY_NAME_MAX, "%s", src);
    return TS_OK;
}

/* ---- factors ---- */

static int s_is_cartesian_param(const model_t *m, int p)
{
    return m == &flight_model && p >= FL_POS_X && p <= FL_VEL_Z;
}

/* Parse factors[i] (path "factors[i]" or "inner.factors[i]"). oa: 1 when
 * the kind uses levels. */
static int s_parse_factor(const study_t *s, const cJSON *f, const char *path, int oa,
                          study_factor *out, char *err, size_t errlen)
{
    static const char *const keys[] = { "name", "dist", "mean", "sigma", "sigma_pct",
                                        "three_sigma_pct", "tolerance", "tolerance_pct",
                                        "levels", "nlevels", NULL };
    const char *name = NULL, *dist = NULL;
    const cJSON *lv;
    int rc, have_mean = 0, np = 0;
    double mean = NAN;
    char names[1024];

    memset(out, 0, sizeof *out);
    out->column = -1;
    if (!cJSON_IsObject(f))
        return EINV("%s must be an object with name and dist", path);
    if ((rc = s_known_keys(f, path, keys, err, errlen)) ||
        (rc = s_string(f, "name", path, 1, &name, err, errlen)) ||
        (rc = s_string(f, "dist", path, 0, &dist, err, errlen)))
        return rc;
    out->param = model_param_index(s->model, name);
    if (out->param < 0) {
        model_param_names(s->model, names, sizeof names);
        return EINV("%s.name: '%s' is not an input of model %s (inputs: %s)", path, name,
                    s->model->name, names);
    }
    if (s->model->params[out->param].kind != MODEL_REAL)
        return EINV("%s.name: '%s' is a choice, not a number, and cannot be dispersed", path, name);
    if (s_is_cartesian_param(s->model, out->param) && s->frame != STUDY_FRAME_CARTESIAN)
        return EINV("%s.name: '%s' is a Cartesian component; set \"frame\": \"cartesian\"", path, name);
    if (!s_is_cartesian_param(s->model, out->param) && s->frame == STUDY_FRAME_CARTESIAN &&
        s->model == &flight_model && out->param <= FL_AZIMUTH)
        return EINV("%s.name: '%s' is part of the spherical state, which the cartesian frame "
                    "replaces; disperse pos_x..vel_z or use \"frame\": \"spherical\"", path, name);
    snprintf(out->name, sizeof out->name, "%s", name);
    if ((rc = s_number(f, "mean", path, 0, &mean, &have_mean, err, errlen)))
        return rc;
    if (!have_mean)
        mean = s->nominal[out->param];
    if (!isfinite(mean))
        return EINV("%s.mean: input '%s' has no nominal value; give mean", path, name);
    out->mean = mean;

    lv = cJSON_GetObjectItemCaseSensitive(f, "levels");
    if (lv) {
        int n = cJSON_GetArraySize(lv), i = 0;
        const cJSON *x;
        if (dist && strcmp(dist, "levels") != 0)
            return EINV("%s: give either dist \"%s\" with its spread or explicit levels, not both", path, dist);
        if (!oa)
            return EINV("%s.levels: explicit levels need an orthogonal-array kind (oa, robust); "
                        "give dist normal or uniform", path);
        if (!cJSON_IsArray(lv) || n < 2 || n > STUDY_MAX_LEVELS)
            return EINV("%s.levels must be an array of 2 to %d numbers", path, STUDY_MAX_LEVELS);
        cJSON_ArrayForEach(x, lv) {
            if (!cJSON_IsNumber(x) || !isfinite(x->valuedouble))
                return EINV("%s.levels[%d] must be a finite number", path, i);
            out->levels[i++] = x->valuedouble;
        }
        out->dist = STUDY_DIST_LEVELS;
        out->nlevels = n;
        if (!have_mean)
            out->mean = (n % 2) ? out->levels[n / 2] : 0.5 * (out->levels[n / 2 - 1] + out->levels[n / 2]);
        if (cJSON_GetObjectItemCaseSensitive(f, "nlevels"))
            return EINV("%s.nlevels: the level count is that of levels; drop nlevels", path);
        return TS_OK;
    }
    if (!dist)
        return EINV("%s.dist is missing (give \"normal\" or \"uniform\", or explicit levels)", path);
    if (strcmp(dist, "normal") == 0) {
        int a, b, c;
        double sg = 0, sp = 0, tp = 0;
        out->dist = STUDY_DIST_NORMAL;
        if ((rc = s_number(f, "sigma", path, 0, &sg, &a, err, errlen)) ||
            (rc = s_number(f, "sigma_pct", path, 0, &sp, &b, err, errlen)) ||
            (rc = s_number(f, "three_sigma_pct", path, 0, &tp, &c, err, errlen)))
            return rc;
        np = a + b + c;
        if (np != 1)
            return EINV("%s: a normal factor needs exactly one of sigma, sigma_pct, three_sigma_pct "
                        "(got %d)", path, np);
        if (cJSON_GetObjectItemCaseSensitive(f, "tolerance") ||
            cJSON_GetObjectItemCaseSensitive(f, "tolerance_pct"))
            return EINV("%s: tolerance belongs to dist uniform; a normal factor takes sigma", path);
        if (a) {
            if (!(sg > 0))
                return EINV("%s.sigma must be a finite number > 0 (got %g)", path, sg);
            out->spread = sg;
        } else {
            const char *k = b ? "sigma_pct" : "three_sigma_pct";
            double pct = b ? sp : tp / 3.0;
            if (!(pct > 0))
                return EINV("%s.%s must be a finite number > 0 (got %g)", path, k, b ? sp : tp);
            if (out->mean == 0.0)
                return EINV("%s.%s: the mean is 0, so a %% dispersion is 0; give sigma", path, k);
            out->spread_rel = pct / 100.0;
            out->spread = out->spread_rel * fabs(out->mean);
            out->relative = 1;
        }
    } else if (strcmp(dist, "uniform") == 0) {
        int a, b;
        double t = 0, tp = 0;
        out->dist = STUDY_DIST_UNIFORM;
        if ((rc = s_number(f, "tolerance", path, 0, &t, &a, err, errlen)) ||
            (rc = s_number(f, "tolerance_pct", path, 0, &tp, &b, err, errlen)))
            return rc;
        if (a + b != 1)
            return EINV("%s: a uniform factor needs exactly one of tolerance, tolerance_pct", path);
        if (cJSON_GetObjectItemCaseSensitive(f, "sigma") ||
            cJSON_GetObjectItemCaseSensitive(f, "sigma_pct") ||
            cJSON_GetObjectItemCaseSensitive(f, "three_sigma_pct"))
            return EINV("%s: sigma belongs to dist normal; a uniform factor takes tolerance", path);
        if (a) {
            if (!(t > 0))
                return EINV("%s.tolerance must be a finite number > 0 (got %g)", path, t);
            out->spread = t;
        } else {
            if (!(tp > 0))
                return EINV("%s.tolerance_pct must be a finite number > 0 (got %g)", path, tp);
            if (out->mean == 0.0)
                return EINV("%s.tolerance_pct: the mean is 0, so a %% tolerance is 0; give tolerance", path);
            out->spread_rel = tp / 100.0;
            out->spread = out->spread_rel * fabs(out->mean);
            out->relative = 1;
        }
    } else {
        return EINV("%s.dist: unknown distribution '%s' (known: normal, uniform, or give levels)",
                    path, dist);
    }
    if (oa) {
        double n = 0;
        int have = 0;
        if ((rc = s_integer(f, "nlevels", path, 0, 2, STUDY_MAX_LEVELS, &n, &have, err, errlen)))
            return rc;
        out->nlevels = have ? (int)n : 0; /* 0: decided with the array */
    } else if (cJSON_GetObjectItemCaseSensitive(f, "nlevels")) {
        return EINV("%s.nlevels: levels are for orthogonal-array kinds (oa, robust)", path);
    }
    return TS_OK;
}

/* Compute level values for a normal or uniform factor with n levels. */
static int s_factor_levels(study_factor *f, int n, const char *path, char *err, size_t errlen)
{
    int rc;
    char msg[256];
    if (f->dist == STUDY_DIST_LEVELS)
        return TS_OK;
    f->nlevels = n;
    rc = f->dist == STUDY_DIST_NORMAL
             ? levels_normal(f->mean, f->spread, n, f->levels, msg, sizeof msg)
             : levels_uniform(f->mean, f->spread, n, f->levels, msg, sizeof msg);
    if (rc)
        return EINV("%s: %s", path, msg);
    return TS_OK;
}

static int s_parse_factors(study_t *s, const cJSON *arr, const char *path, int oa,
                           s_design *d, char *err, size_t errlen)
{
    int n, i = 0, rc;
    const cJSON *f;
    char p[96];

    if (!arr)
        return EINV("%s is missing (give an array of factors: name, dist and spread)", path);
    n = cJSON_GetArraySize(arr);
    if (!cJSON_IsArray(arr) || n < 1)
        return EINV("%s must be a non-empty array of factors", path);
    if (n > STUDY_MAX_FACTORS)
        return EINV("%s: %d factors, more than the limit %d", path, n, STUDY_MAX_FACTORS);
    d->factors = calloc((size_t)n, sizeof *d->factors);
    if (!d->factors)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    cJSON_ArrayForEach(f, arr) {
        snprintf(p, sizeof p, "%s[%d]", path, i);
        if ((rc = s_parse_factor(s, f, p, oa, &d->factors[i], err, errlen)))
            return rc;
        for (int j = 0; j < i; j++)
            if (d->factors[j].param == d->factors[i].param)
                return EINV("%s.name: '%s' appears twice (also %s[%d]); give each input once",
                            p, d->factors[i].name, path, j);
        i++;
    }
    d->d.nfactors = (size_t)n;
    d->d.factors = d->factors;
    return TS_OK;
}

/* ---- designs ---- */

static int s_level_ok(const oa_info *e, int L)
{
    return L >= 2 && L <= 5 && e->ncols_by_level[L] > 0;
}

/* Choose the array, settle each factor's level count, assign columns. */
static int s_parse_oa_design(study_t *s, const cJSON *des, const char *path,
                             const char *fpath, s_design *d, char *err, size_t errlen)
{
    static const char *const keys[] = { "array", "columns", "rotation", NULL };
    const char *arr = "auto";
    const oa_info *e = NULL;
    const cJSON *cols = NULL;
    int need[6] = { 0 }, rc, have_rot = 0;
    double rot = 1;
    char msg[TS_ERRLEN], p[96];

    (void)s;
    if (des) {
        if (!cJSON_IsObject(des))
            return EINV("%s must be an object (array, columns or rotation)", path);
        if ((rc = s_known_keys(des, path, keys, err, errlen)) ||
            (rc = s_string(des, "array", path, 0, &arr, err, errlen)) ||
            (rc = s_integer(des, "rotation", path, 0, 1, 1000, &rot, &have_rot, err, errlen)))
            return rc;
        cols = cJSON_GetObjectItemCaseSensitive(des, "columns");
        if (cols && have_rot)
            return EINV("%s: give columns or rotation, not both", path);
    }
    if (strcmp(arr, "auto") != 0) {
        e = oa_catalogue_find(arr);
        if (!e)
            return EINV("%s.array: unknown array '%s' (known: %s, or \"auto\")", path, arr,
                        oa_catalogue_names());
    }
    /* level counts */
    for (size_t i = 0; i < d->d.nfactors; i++) {
        study_factor *f = &d->factors[i];
        int L = f->nlevels;
        snprintf(p, sizeof p, "%s[%zu]", fpath, i);
        if (L == 0) {
            L = 3;
            if (e && !s_level_ok(e, 3))
                for (int k = 2; k <= 5; k++)
                    if (e->ncols_by_level[k] > 0) {
                        L = k;
                        break;
                    }
        }
        if (L > 5)
            return EINV("%s: %d levels, but the catalogue's arrays have 2, 3, 4 or 5-level columns", p, L);
        if (e && !s_level_ok(e, L))
            return EINV("%s: %d levels, but %s has no %d-level columns (its columns: %s; "
                        "use \"array\": \"auto\" or change nlevels)", p, L, e->name, L, e->display);
        if (f->dist == STUDY_DIST_LEVELS && f->nlevels != L)
            return EINV("%s: internal level count mismatch", p);
        if ((rc = s_factor_levels(f, L, p, err, errlen)))
            return rc;
        need[L]++;
    }
    if (!e) {
        e = oa_choose(need);
        if (!e)
            return EINV("%s.array: no catalogue array has %d 2-level, %d 3-level, %d 4-level and "
                        "%d 5-level columns; use fewer factors", path, need[2], need[3], need[4], need[5]);
    }
    for (int L = 2; L <= 5; L++)
        if (need[L] > e->ncols_by_level[L]) {
            const oa_info *big = oa_choose(need);
            return EINV("%s: %d factors need %d-level columns but %s has %d (use a larger array%s%s, "
                        "or \"array\": \"auto\")", path, need[L], L, e->name, e->ncols_by_level[L],
                        big ? ", e.g. " : "", big ? big->name : "");
        }
    if ((rc = oa_new(e->name, &d->oa, msg, sizeof msg)))
        return ts_err(err, errlen, rc, "%s.array: %s", path, msg);
    d->col_factor = malloc(sizeof(int) * (size_t)d->oa->ncols);
    if (!d->col_factor)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    for (int c = 0; c < d->oa->ncols; c++)
        d->col_factor[c] = -1;
    if (cols) {
        int n = cJSON_GetArraySize(cols), i = 0;
        const cJSON *x;
        if (!cJSON_IsArray(cols) || (size_t)n != d->d.nfactors)
            return EINV("%s.columns must be an array of %zu column numbers (1 to %d), one per factor",
                        path, d->d.nfactors, d->oa->ncols);
        cJSON_ArrayForEach(x, cols) {
            int c;
            if (!cJSON_IsNumber(x) || x->valuedouble != floor(x->valuedouble) ||
                x->valuedouble < 1 || x->valuedouble > d->oa->ncols)
                return EINV("%s.columns[%d] must be a column number from 1 to %d", path, i, d->oa->ncols);
            c = (int)x->valuedouble - 1;
            if (d->col_factor[c] >= 0)
                return EINV("%s.columns[%d]: column %d is already used by %s[%d]", path, i, c + 1,
                            fpath, d->col_factor[c]);
            if (d->oa->col_levels[c] != d->factors[i].nlevels)
                return EINV("%s.columns[%d]: column %d of %s has %d levels but %s[%d] (%s) has %d",
                            path, i, c + 1, d->oa->name, d->oa->col_levels[c], fpath, i,
                            d->factors[i].name, d->factors[i].nlevels);
            d->col_factor[c] = i;
            d->factors[i].column = c;
            i++;
        }
        d->d.rotation = 0;
    } else {
        /* by level: the last n columns of that level, rotated by rot - 1 */
        for (int L = 2; L <= 5; L++) {
            int cl[OA_MAX_COLS], m = oa_columns_with_levels(d->oa, L, cl), j = 0;
            for (size_t i = 0; i < d->d.nfactors; i++) {
                if (d->factors[i].nlevels != L)
                    continue;
                int c = cl[((m - need[L]) + j + ((int)rot - 1)) % m];
                d->col_factor[c] = (int)i;
                d->factors[i].column = c;
                j++;
            }
        }
        d->d.rotation = (int)rot;
    }
    snprintf(d->d.array, sizeof d->d.array, "%s", d->oa->name);
    d->d.runs = d->oa->runs;
    d->d.ncols = d->oa->ncols;
    d->d.col_levels = d->oa->col_levels;
    d->d.cells = d->oa->cells;
    d->d.col_factor = d->col_factor;
    return TS_OK;
}

static int s_parse_points(const cJSON *des, const char *path, int def, int *points,
                          char *err, size_t errlen)
{
    const char *pt = NULL;
    int rc = s_string(des, "points", path, 0, &pt, err, errlen);
    if (rc)
        return rc;
    *points = def;
    if (!pt)
        return TS_OK;
    if (strcmp(pt, "random") == 0)
        *points = STUDY_POINTS_RANDOM;
    else if (strcmp(pt, "sobol") == 0)
        *points = STUDY_POINTS_SOBOL;
    else if (strcmp(pt, "halton") == 0)
        *points = STUDY_POINTS_HALTON;
    else if (strcmp(pt, "reversehalton") == 0)
        *points = STUDY_POINTS_REVERSEHALTON;
    else
        return EINV("%s.points: unknown point set '%s' (known: random, sobol, halton, reversehalton)",
                    path, pt);
    return TS_OK;
}

static int s_parse_sampled_design(study_t *s, const cJSON *des, s_design *d, char *err,
                                  size_t errlen)
{
    static const char *const keys[] = { "samples", "seed", "points", NULL };
    double n = 0, seed = 1;
    int rc, have;
    if (!des)
        return EINV("design is missing (give samples and seed, e.g. {\"samples\": 1000, \"seed\": 1})");
    if (!cJSON_IsObject(des))
        return EINV("design must be an object with samples and seed");
    if ((rc = s_known_keys(des, "design", keys, err, errlen)))
        return rc;
    if ((rc = s_number(des, "samples", "design", 1, &n, &have, err, errlen)))
        return rc;
    if (n < 1)
        return EINV("design.samples must be >= 1 (got %g)", n);
    if ((rc = s_integer(des, "samples", "design", 1, 1, 9007199254740992.0, &n, &have, err, errlen)) ||
        (rc = s_integer(des, "seed", "design", 0, 0, 9007199254740992.0, &seed, &have, err, errlen)))
        return rc;
    d->d.samples = (uint64_t)n;
    d->d.seed = (uint64_t)seed;
    if (s->kind == STUDY_QMC || s->kind == STUDY_SOBOL) {
        if ((rc = s_parse_points(des, "design", s->kind == STUDY_QMC ? STUDY_POINTS_SOBOL
                                                                     : STUDY_POINTS_RANDOM,
                                 &d->d.points, err, errlen)))
            return rc;
        if (s->kind == STUDY_QMC && d->d.points == STUDY_POINTS_RANDOM)
            return EINV("design.points: kind qmc needs sobol, halton or reversehalton "
                        "(for random points use kind mc)");
    } else if (cJSON_GetObjectItemCaseSensitive(des, "points")) {
        return EINV("design.points: only kinds qmc and sobol take points");
    }
    return TS_OK;
}

/* Total rows, refusing overflow and the limit. */
static int s_count_rows(study_t *s, const study_limits *lim, char *err, size_t errlen)
{
    const study_design *d = &s->design.d;
    long double n = 0;
    switch (s->kind) {
    case STUDY_SINGLE: n = 1; break;
    case STUDY_OA: n = d->runs; break;
    case STUDY_MC: case STUDY_LHS: case STUDY_QMC: n = (long double)d->samples; break;
    case STUDY_TAYLOR: n = 1 + 2.0L * (long double)d->nfactors; break;
    case STUDY_SOBOL: n = (long double)d->samples * ((long double)d->nfactors + 2); break;
    case STUDY_ROBUST: n = (long double)s->inner.d.runs * d->runs; break;
    default: n = 0; break;
    }
    if (n > (long double)lim->max_rows)
        return ts_err(err, errlen, TS_ELIMIT,
                      "the study has %.0Lf rows, more than the limit %llu (lower design.samples, "
                      "or raise max_rows in the broker's configuration)",
                      n, (unsigned long long)lim->max_rows);
    s->nrows = (uint64_t)n;
    return TS_OK;
}

/* ---- nominal, frame, responses, analysis ---- */

static int s_parse_nominal(study_t *s, const cJSON *nom, char *err, size_t errlen)
{
    const cJSON *it;
    char names[1024], msg[256], p[160];
    model_defaults(s->model, s->nominal);
    if (!nom)
        return TS_OK;
    if (!cJSON_IsObject(nom))
        return EINV("nominal must be an object of input names and values, e.g. {\"mass\": 1560}");
    cJSON_ArrayForEach(it, nom) {
        int pi = model_param_index(s->model, it->string);
        snprintf(p, sizeof p, "nominal.%s", it->string);
        if (pi < 0) {
            model_param_names(s->model, names, sizeof names);
            return EINV("%s: '%s' is not an input of model %s (inputs: %s)", p, it->string,
                        s->model->name, names);
        }
        if (s->model->params[pi].kind == MODEL_CHOICE) {
            if (!cJSON_IsString(it))
                return EINV("%s must be a string naming a choice", p);
            if (model_parse_value(s->model, pi, it->valuestring, &s->nominal[pi], msg, sizeof msg))
                return EINV("%s: %s", p, msg);
        } else {
            if (!cJSON_IsNumber(it) || !isfinite(it->valuedouble))
                return EINV("%s must be a finite number", p);
            s->nominal[pi] = it->valuedouble;
        }
    }
    return TS_OK;
}

static int s_parse_frame(study_t *s, const cJSON *root, char *err, size_t errlen)
{
    const char *fr = "spherical";
    int rc = s_string(root, "frame", "", 0, &fr, err, errlen);
    if (rc)
        return rc;
    if (strcmp(fr, "spherical") == 0) {
        s->frame = STUDY_FRAME_SPHERICAL;
    } else if (strcmp(fr, "cartesian") == 0) {
        double p[3], v[3];
        if (s->model != &flight_model)
            return EINV("frame: 'cartesian' needs model lifesat (model %s has no state frame)",
                        s->model->name);
        s->frame = STUDY_FRAME_CARTESIAN;
        flight_initial_state(s->nominal, p, v);
        for (int i = 0; i < 3; i++) {
            if (isnan(s->nominal[FL_POS_X + i]))
                s->nominal[FL_POS_X + i] = p[i];
            if (isnan(s->nominal[FL_VEL_X + i]))
                s->nominal[FL_VEL_X + i] = v[i];
        }
    } else {
        return EINV("frame: unknown frame '%s' (known: spherical, cartesian)", fr);
    }
    return TS_OK;
}

static int s_output(const study_t *s, const char *name, const char *path, char *err, size_t errlen)
{
    int o = model_output_index(s->model, name);
    if (o < 0) {
        char list[512] = "";
        for (size_t i = 0; i < s->model->noutputs; i++) {
            size_t l = strlen(list);
            snprintf(list + l, sizeof list - l, "%s%s", i ? ", " : "", s->model->outputs[i].name);
        }
        return EINV("%s: '%s' is not an output of model %s (outputs: %s)", path, name,
                    s->model->name, list);
    }
    return o;
}

static int s_parse_responses(study_t *s, const cJSON *r, char *err, size_t errlen)
{
    const cJSON *x;
    int i = 0;
    char p[64];
    if (!r) {
        s->nresp = s->model->noutputs < STUDY_MAX_RESPONSES ? s->model->noutputs : STUDY_MAX_RESPONSES;
        for (size_t k = 0; k < s->nresp; k++) {
            snprintf(s->resp[k], STUDY_NAME_MAX, "%s", s->model->outputs[k].name);
            s->resp_idx[k] = (int)k;
        }
        return TS_OK;
    }
    if (!cJSON_IsArray(r) || cJSON_GetArraySize(r) < 1 || cJSON_GetArraySize(r) > STUDY_MAX_RESPONSES)
        return EINV("responses must be an array of 1 to %d output names", STUDY_MAX_RESPONSES);
    cJSON_ArrayForEach(x, r) {
        int o;
        snprintf(p, sizeof p, "responses[%d]", i);
        if (!cJSON_IsString(x))
            return EINV("%s must be a string (an output name)", p);
        if ((o = s_output(s, x->valuestring, p, err, errlen)) < 0)
            return o;
        for (int j = 0; j < i; j++)
            if (s->resp_idx[j] == o)
                return EINV("%s: '%s' appears twice", p, x->valuestring);
        snprintf(s->resp[i], STUDY_NAME_MAX, "%s", x->valuestring);
        s->resp_idx[i] = o;
        i++;
    }
    s->nresp = (size_t)i;
    return TS_OK;
}

static int s_factor_named(const s_design *d, const char *name)
{
    for (size_t i = 0; i < d->d.nfactors; i++)
        if (strcmp(d->factors[i].name, name) == 0)
            return (int)i;
    return -1;
}

static int s_parse_sn(study_t *s, const cJSON *sn, char *err, size_t errlen)
{
    const cJSON *x;
    int i = 0, rc;
    char p[64];
    study_analysis *a = &s->analysis;
    if (!cJSON_IsArray(sn) || cJSON_GetArraySize(sn) > 8)
        return EINV("analysis.sn must be an array of up to 8 SN ratios {type, target, response}");
    cJSON_ArrayForEach(x, sn) {
        static const char *const keys[] = { "type", "target", "response", NULL };
        const char *type = NULL, *resp = NULL;
        study_sn *o = &a->sn[i];
        int have;
        snprintf(p, sizeof p, "analysis.sn[%d]", i);
        if (!cJSON_IsObject(x))
            return EINV("%s must be an object {type, target, response}", p);
        if ((rc = s_known_keys(x, p, keys, err, errlen)) ||
            (rc = s_string(x, "type", p, 1, &type, err, errlen)) ||
            (rc = s_string(x, "response", p, 0, &resp, err, errlen)))
            return rc;
        if (strcmp(type, "nominal") == 0) o->type = STUDY_SN_NOMINAL;
        else if (strcmp(type, "mean_var") == 0) o->type = STUDY_SN_NOMINAL_VAR;
        else if (strcmp(type, "smaller") == 0) o->type = STUDY_SN_SMALLER;
        else if (strcmp(type, "larger") == 0) o->type = STUDY_SN_LARGER;
        else
            return EINV("%s.type: unknown SN type '%s' (known: nominal, mean_var, smaller, larger)", p, type);
        o->target = NAN;
        if ((rc = s_number(x, "target", p, o->type == STUDY_SN_NOMINAL, &o->target, &have, err, errlen)))
            return rc;
        if (have && o->type != STUDY_SN_NOMINAL)
            return EINV("%s.target: only type nominal takes a target", p);
        if (!resp)
            resp = s->nresp ? s->resp[0] : s->model->outputs[0].name;
        if ((rc = s_output(s, resp, p, err, errlen)) < 0)
            return rc;
        snprintf(o->response, STUDY_NAME_MAX, "%s", resp);
        i++;
    }
    a->nsn = (size_t)i;
    return TS_OK;
}

static int s_parse_analysis(study_t *s, const cJSON *an, char *err, size_t errlen)
{
    static const char *const keys[] = { "anova", "sn", "verify", "adjust", NULL };
    study_analysis *a = &s->analysis;
    const cJSON *x;
    int rc;
    a->pool_alpha = NAN;
    a->adjust_target = NAN;
    if (!an)
        return TS_OK;
    if (!cJSON_IsObject(an))
        return EINV("analysis must be an object (anova, sn, verify, adjust)");
    if ((rc = s_known_keys(an, "analysis", keys, err, errlen)))
        return rc;
    const s_design *fd = s->has_inner ? &s->inner : &s->design;
    if ((x = cJSON_GetObjectItemCaseSensitive(an, "anova"))) {
        static const char *const ak[] = { "response", "pool", "alpha", NULL };
        const char *resp = NULL;
        const cJSON *pool;
        if (s->kind != STUDY_OA && s->kind != STUDY_ROBUST)
            return EINV("analysis.anova: ANOVA needs an orthogonal-array kind (oa, robust), not %s",
                        s_kinds[s->kind]);
        if (!cJSON_IsObject(x))
            return EINV("analysis.anova must be an object {response, pool, alpha}");
        if ((rc = s_known_keys(x, "analysis.anova", ak, err, errlen)) ||
            (rc = s_string(x, "response", "analysis.anova", 0, &resp, err, errlen)))
            return rc;
        if (!resp)
            resp = s->resp[0];
        if ((rc = s_output(s, resp, "analysis.anova.response", err, errlen)) < 0)
            return rc;
        a->anova = 1;
        snprintf(a->anova_response, STUDY_NAME_MAX, "%s", resp);
        pool = cJSON_GetObjectItemCaseSensitive(x, "pool");
        if (cJSON_IsString(pool) && strcmp(pool->valuestring, "auto") == 0) {
            a->pool_auto = 1;
            a->pool_alpha = 0.1;
            if ((rc = s_number(x, "alpha", "analysis.anova", 0, &a->pool_alpha, NULL, err, errlen)))
                return rc;
            if (!(a->pool_alpha > 0 && a->pool_alpha < 1))
                return EINV("analysis.anova.alpha must be in (0, 1), e.g. 0.1 (got %g)", a->pool_alpha);
        } else if (pool) {
            const cJSON *y;
            int i = 0;
            if (!cJSON_IsArray(pool) || cJSON_GetArraySize(pool) > STUDY_MAX_FACTORS)
                return EINV("analysis.anova.pool must be \"auto\" or an array of factor names");
            if (cJSON_GetObjectItemCaseSensitive(x, "alpha"))
                return EINV("analysis.anova.alpha goes with \"pool\": \"auto\"");
            cJSON_ArrayForEach(y, pool) {
                if (!cJSON_IsString(y) || s_factor_named(fd, y->valuestring) < 0)
                    return EINV("analysis.anova.pool[%d] must name one of the study's factors", i);
                snprintf(a->pool[i++], STUDY_NAME_MAX, "%s", y->valuestring);
            }
            a->npool = (size_t)i;
        }
    }
    if ((x = cJSON_GetObjectItemCaseSensitive(an, "sn")) && (rc = s_parse_sn(s, x, err, errlen)))
        return rc;
    if ((x = cJSON_GetObjectItemCaseSensitive(an, "verify"))) {
        const cJSON *v;
        int i = 0;
        if (s->kind != STUDY_ROBUST)
            return EINV("analysis.verify: verification runs belong to kind robust");
        if (!cJSON_IsArray(x) || cJSON_GetArraySize(x) > 8)
            return EINV("analysis.verify must be an array of up to 8 {levels, nominal}");
        cJSON_ArrayForEach(v, x) {
            static const char *const vk[] = { "levels", "nominal", NULL };
            const cJSON *lv = cJSON_GetObjectItemCaseSensitive(v, "levels"), *y;
            const cJSON *nom = cJSON_GetObjectItemCaseSensitive(v, "nominal");
            char p[64];
            int j = 0;
            snprintf(p, sizeof p, "analysis.verify[%d]", i);
            if (!cJSON_IsObject(v))
                return EINV("%s must be an object {levels, nominal}", p);
            if ((rc = s_known_keys(v, p, vk, err, errlen)))
                return rc;
            if (!cJSON_IsArray(lv) || (size_t)cJSON_GetArraySize(lv) != s->inner.d.nfactors)
                return EINV("%s.levels must be an array of %zu levels (1-based), one per inner factor",
                            p, s->inner.d.nfactors);
            cJSON_ArrayForEach(y, lv) {
                int L = s->inner.factors[j].nlevels;
                if (!cJSON_IsNumber(y) || y->valuedouble != floor(y->valuedouble) ||
                    y->valuedouble < 1 || y->valuedouble > L)
                    return EINV("%s.levels[%d] must be a level from 1 to %d of %s", p, j, L,
                                s->inner.factors[j].name);
                a->verify_levels[i][j++] = (int)y->valuedouble;
            }
            if (nom) {
                int k = 0;
                if (!cJSON_IsObject(nom) || cJSON_GetArraySize(nom) > 4)
                    return EINV("%s.nominal must be an object of up to 4 inputs, e.g. {\"latitude\": 43.967}", p);
                cJSON_ArrayForEach(y, nom) {
                    int pi = model_param_index(s->model, y->string);
                    if (pi < 0 || s->model->params[pi].kind != MODEL_REAL)
                        return EINV("%s.nominal.%s: not a numeric input of model %s", p, y->string,
                                    s->model->name);
                    if (!cJSON_IsNumber(y) || !isfinite(y->valuedouble))
                        return EINV("%s.nominal.%s must be a finite number", p, y->string);
                    snprintf(a->verify_over_name[i][k], STUDY_NAME_MAX, "%s", y->string);
                    a->verify_over_value[i][k++] = y->valuedouble;
                }
                a->verify_nover[i] = (size_t)k;
            }
            i++;
        }
        a->nverify = (size_t)i;
    }
    if ((x = cJSON_GetObjectItemCaseSensitive(an, "adjust"))) {
        static const char *const jk[] = { "factor", "response", "target", NULL };
        const char *fac = NULL, *resp = NULL;
        int pi;
        if (s->kind != STUDY_ROBUST)
            return EINV("analysis.adjust: the adjustment factor belongs to kind robust");
        if (!cJSON_IsObject(x))
            return EINV("analysis.adjust must be an object {factor, response, target}");
        if ((rc = s_known_keys(x, "analysis.adjust", jk, err, errlen)) ||
            (rc = s_string(x, "factor", "analysis.adjust", 1, &fac, err, errlen)) ||
            (rc = s_string(x, "response", "analysis.adjust", 0, &resp, err, errlen)) ||
            (rc = s_number(x, "target", "analysis.adjust", 1, &a->adjust_target, NULL, err, errlen)))
            return rc;
        pi = model_param_index(s->model, fac);
        if (pi < 0 || s->model->params[pi].kind != MODEL_REAL)
            return EINV("analysis.adjust.factor: '%s' is not a numeric input of model %s", fac,
                        s->model->name);
        if (!resp)
            resp = s->resp[0];
        if ((rc = s_output(s, resp, "analysis.adjust.response", err, errlen)) < 0)
            return rc;
        snprintf(a->adjust_factor, STUDY_NAME_MAX, "%s", fac);
        snprintf(a->adjust_response, STUDY_NAME_MAX, "%s", resp);
    }
    return TS_OK;
}

/* ---- robust ---- */

static int s_parse_robust(study_t *s, const cJSON *root, char *err, size_t errlen)
{
    static const char *const keys[] = { "array", "columns", "rotation", "factors", NULL };
    const cJSON *in = cJSON_GetObjectItemCaseSensitive(root, "inner");
    cJSON *des;
    int rc;
    size_t no = s->design.d.nfactors, ni;
    if (!cJSON_IsObject(in))
        return EINV("inner is missing (kind robust needs inner: {array, columns, factors} "
                    "with the control factors' levels)");
    if ((rc = s_known_keys(in, "inner", keys, err, errlen)))
        return rc;
    if ((rc = s_parse_factors(s, cJSON_GetObjectItemCaseSensitive(in, "factors"), "inner.factors",
                              1, &s->inner, err, errlen)))
        return rc;
    /* the inner design block is inner itself minus factors */
    des = cJSON_Duplicate(in, 1);
    if (!des)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    cJSON_DeleteItemFromObjectCaseSensitive(des, "factors");
    rc = s_parse_oa_design(s, des, "inner", "inner.factors", &s->inner, err, errlen);
    cJSON_Delete(des);
    if (rc)
        return rc;
    s->has_inner = 1;
    ni = s->inner.d.nfactors;
    s->outer_ctrl = malloc(sizeof(int) * no);
    s->rvals = calloc((size_t)s->inner.d.runs * no * STUDY_MAX_LEVELS, sizeof(double));
    if (!s->outer_ctrl || !s->rvals)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    for (size_t f = 0; f < no; f++) {
        s->outer_ctrl[f] = -1;
        for (size_t g = 0; g < ni; g++)
            if (s->inner.factors[g].param == s->design.factors[f].param)
                s->outer_ctrl[f] = (int)g;
    }
    /* outer level values at each inner row */
    for (int r = 0; r < s->inner.d.runs; r++)
        for (size_t f = 0; f < no; f++) {
            study_factor t = s->design.factors[f];
            double *dst = &s->rvals[((size_t)r * no + f) * STUDY_MAX_LEVELS];
            int g = s->outer_ctrl[f];
            char p[64], msg[256];
            if (g >= 0 && t.dist != STUDY_DIST_LEVELS) {
                const study_factor *c = &s->inner.factors[g];
                t.mean = c->levels[oa_at(s->inner.oa, r, c->column)];
                if (t.relative)
                    t.spread = t.spread_rel * fabs(t.mean);
                snprintf(p, sizeof p, "factors[%zu]", f);
                rc = t.dist == STUDY_DIST_NORMAL
                         ? levels_normal(t.mean, t.spread, t.nlevels, t.levels, msg, sizeof msg)
                         : levels_uniform(t.mean, t.spread, t.nlevels, t.levels, msg, sizeof msg);
                if (rc)
                    return EINV("%s at inner row %d: %s", p, r + 1, msg);
            }
            memcpy(dst, t.levels, sizeof t.levels);
        }
    return TS_OK;
}

/* ---- the whole spec ---- */

static int s_parse_root(study_t *s, const cJSON *root, const study_limits *lim, char *err,
                        size_t errlen)
{
    static const char *const keys[] = { "name", "kind", "model", "nominal", "frame", "factors",
                                        "design", "responses", "analysis", "inner", "groups",
                                        "compare", "description", NULL };
    const char *name = NULL, *kind = NULL, *model = "lifesat";
    const cJSON *factors, *design;
    int rc, k;

    if (!cJSON_IsObject(root))
        return EINV("the spec must be a JSON object with name, kind, model, factors and design");
    if ((rc = s_known_keys(root, "", keys, err, errlen)) ||
        (rc = s_string(root, "name", "", 1, &name, err, errlen)) ||
        (rc = s_copy_name(s->name, name, "name", err, errlen)) ||
        (rc = s_string(root, "kind", "", 1, &kind, err, errlen)))
        return rc;
    for (k = 0; k < STUDY_NKINDS; k++)
        if (s_kinds[k] && strcmp(kind, s_kinds[k]) == 0)
            break;
    if (k == STUDY_NKINDS)
        return EINV("kind: unknown kind '%s' (known: %s)", kind, study_kind_list());
    s->kind = (study_kind)k;
    if (s->kind == STUDY_CAMPAIGN) {
        static const char *const ck[] = { "name", "kind", "groups", "compare", "description", NULL };
        if ((rc = s_known_keys(root, "", ck, err, errlen)))
            return rc;
        return study_child_build_campaign(s, root, lim, err, errlen);
    }
    if (cJSON_GetObjectItemCaseSensitive(root, "groups") || cJSON_GetObjectItemCaseSensitive(root, "compare"))
        return EINV("groups and compare belong to kind campaign");
    if ((rc = s_string(root, "model", "", 0, &model, err, errlen)))
        return rc;
    s->model = model_find(model);
    if (!s->model) {
        char list[256] = "";
        for (size_t i = 0; i < model_count(); i++) {
            size_t l = strlen(list);
            snprintf(list + l, sizeof list - l, "%s%s", i ? ", " : "", model_at(i)->name);
        }
        return EINV("model: unknown model '%s' (known: %s)", model, list);
    }
    s->nominal = malloc(sizeof(double) * s->model->nparams);
    if (!s->nominal)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    if ((rc = s_parse_nominal(s, cJSON_GetObjectItemCaseSensitive(root, "nominal"), err, errlen)) ||
        (rc = s_parse_frame(s, root, err, errlen)))
        return rc;
    {
        char msg[256];
        if (s->model->check && s->model->check(s->nominal, msg, sizeof msg))
            return EINV("nominal: %s", msg);
    }
    factors = cJSON_GetObjectItemCaseSensitive(root, "factors");
    design = cJSON_GetObjectItemCaseSensitive(root, "design");
    if (s->kind != STUDY_ROBUST && cJSON_GetObjectItemCaseSensitive(root, "inner"))
        return EINV("inner: only kind robust has an inner array");
    if ((rc = s_parse_responses(s, cJSON_GetObjectItemCaseSensitive(root, "responses"), err, errlen)))
        return rc;
    switch (s->kind) {
    case STUDY_SINGLE:
        if ((factors && cJSON_GetArraySize(factors) > 0) || design)
            return EINV("kind single flies the nominal inputs only; drop factors and design "
                        "(or use kind oa or mc)");
        break;
    case STUDY_OA:
    case STUDY_ROBUST:
        if ((rc = s_parse_factors(s, factors, "factors", 1, &s->design, err, errlen)) ||
            (rc = s_parse_oa_design(s, design, "design", "factors", &s->design, err, errlen)))
            return rc;
        if (s->kind == STUDY_ROBUST && (rc = s_parse_robust(s, root, err, errlen)))
            return rc;
        break;
    case STUDY_MC:
    case STUDY_LHS:
    case STUDY_QMC:
    case STUDY_SOBOL:
        if ((rc = s_parse_factors(s, factors, "factors", 0, &s->design, err, errlen)) ||
            (rc = s_parse_sampled_design(s, design, &s->design, err, errlen)))
            return rc;
        break;
    case STUDY_TAYLOR: {
        static const char *const tk[] = { "step", NULL };
        double step = 1.0;
        int have;
        if ((rc = s_parse_factors(s, factors, "factors", 0, &s->design, err, errlen)))
            return rc;
        if (design && (!cJSON_IsObject(design) ||
                       (rc = s_known_keys(design, "design", tk, err, errlen)) ||
                       (rc = s_number(design, "step", "design", 0, &step, &have, err, errlen))))
            return rc ? rc : EINV("design must be an object {step}");
        if (!(step > 0))
            return EINV("design.step must be a finite number > 0, in sigmas (got %g)", step);
        s->design.d.step = step;
        s->steps = malloc(sizeof(double) * s->design.d.nfactors);
        if (!s->steps)
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
        for (size_t i = 0; i < s->design.d.nfactors; i++) {
            const study_factor *f = &s->design.factors[i];
            s->steps[i] = step * sample_sd(f->dist == STUDY_DIST_NORMAL ? SAMPLE_NORMAL : SAMPLE_UNIFORM,
                                           f->spread);
        }
        break;
    }
    default:
        return EINV("kind: '%s' is not handled by this build", kind);
    }
    if ((rc = s_parse_analysis(s, cJSON_GetObjectItemCaseSensitive(root, "analysis"), err, errlen)) ||
        (rc = s_count_rows(s, lim, err, errlen)))
        return rc;
    if ((s->kind == STUDY_QMC || (s->kind == STUDY_SOBOL && s->design.d.points != STUDY_POINTS_RANDOM)) &&
        (rc = study_rows_qmc_init(s, err, errlen)))
        return rc;
    return TS_OK;
}

int study_parse(const char *json, size_t len, const study_limits *lim, study_t **out,
                char *err, size_t errlen)
{
    study_limits def;
    study_t *s;
    const char *end = NULL;
    int rc;

    *out = NULL;
    if (!lim) {
        study_limits_default(&def);
        lim = &def;
    }
    if (!json)
        return EINV("no spec text");
    if (len > lim->max_spec_bytes)
        return ts_err(err, errlen, TS_ELIMIT, "the spec is %zu bytes, more than the limit %zu",
                      len, lim->max_spec_bytes);
    s = calloc(1, sizeof *s);
    if (!s || !(s->text = malloc(len + 1))) {
        free(s);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    }
    memcpy(s->text, json, len);
    s->text[len] = '\0';
    s->textlen = len;
    s->root = cJSON_ParseWithLengthOpts(s->text, len, &end, 0);
    if (!s->root) {
        const char *at = cJSON_GetErrorPtr();
        size_t off = (at && at >= s->text && at <= s->text + len) ? (size_t)(at - s->text) : 0;
        study_destroy(&s);
        return EINV("the spec is not valid JSON (error near byte %zu)", off);
    }
    while (end && end < s->text + len && (*end == ' ' || *end == '\n' || *end == '\r' || *end == '\t'))
        end++;
    if (end && end < s->text + len && *end) {
        size_t off = (size_t)(end - s->text);
        study_destroy(&s);
        return EINV("the spec has trailing bytes after the JSON object (at byte %zu)", off);
    }
    rc = s_parse_root(s, s->root, lim, err, errlen);
    if (rc == TS_OK && !(s->canon = cJSON_PrintUnformatted(s->root)))
        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
    if (rc) {
        study_destroy(&s);
        return rc;
    }
    *out = s;
    return TS_OK;
}

static void s_design_free(s_design *d)
{
    oa_destroy(&d->oa);
    free(d->factors);
    free(d->col_factor);
}

void study_destroy(study_t **sp)
{
    study_t *s;
    if (!sp || !*sp)
        return;
    s = *sp;
    s_design_free(&s->design);
    s_design_free(&s->inner);
    free(s->nominal);
    free(s->text);
    if (s->canon)
        cJSON_free(s->canon);
    cJSON_Delete(s->root);
    free(s->rvals);
    free(s->outer_ctrl);
    free(s->steps);
    for (size_t i = 0; i < s->nchildren; i++)
        free(s->children[i].text);
    free(s->children);
    free(s->groups);
    if (s->cur) {
        if (s->cur->q)
            gsl_qrng_free(s->cur->q);
        free(s->cur);
    }
    free(s);
    *sp = NULL;
}

/* ---- accessors ---- */

const char *study_name(const study_t *s) { return s->name; }
study_kind study_get_kind(const study_t *s) { return s->kind; }
const model_t *study_model(const study_t *s) { return s->model; }
study_frame study_get_frame(const study_t *s) { return s->frame; }
const double *study_nominal(const study_t *s) { return s->nominal; }
const study_design *study_get_design(const study_t *s) { return &s->design.d; }
const study_design *study_get_inner(const study_t *s) { return s->has_inner ? &s->inner.d : NULL; }
size_t study_nresponses(const study_t *s) { return s->nresp; }
const char *study_response(const study_t *s, size_t i) { return i < s->nresp ? s->resp[i] : NULL; }
int study_response_index(const study_t *s, size_t i) { return i < s->nresp ? s->resp_idx[i] : -1; }
const study_analysis *study_get_analysis(const study_t *s) { return &s->analysis; }
const char *study_spec_canonical(const study_t *s) { return s->canon; }
uint64_t study_nrows(const study_t *s) { return s->nrows; }

const char *study_spec_text(const study_t *s, size_t *len)
{
    if (len)
        *len = s->textlen;
    return s->text;
}

uint64_t study_n_inner(const study_t *s) { return s->has_inner ? (uint64_t)s->inner.d.runs : 0; }
uint64_t study_n_outer(const study_t *s) { return s->has_inner ? (uint64_t)s->design.d.runs : 0; }

double study_taylor_step(const study_t *s, size_t i)
{
    return (s->kind == STUDY_TAYLOR && i < s->design.d.nfactors) ? s->steps[i] : NAN;
}

uint64_t study_sobol_n(const study_t *s)
{
    return s->kind == STUDY_SOBOL ? s->design.d.samples : 0;
}
