/* test_wjob.c - a worker regenerates exactly the rows the broker would
 * have sent (protocol version 2 sent them; version 3 sends row numbers).
 * For every study spec of conf/studies (every kind with rows: single, oa,
 * mc, lhs, qmc, taylor, sobol, robust; correlated inputs; the built-in
 * models lifesat, lifesat_edl and sumsq6 and the plug-in, lines and dakota
 * models of conf/models), a few more kinds written here (lhs with
 * correlations, qmc with Sobol and Halton points, Sobol with quasi-random
 * points), and the child studies of the composite kinds (campaign
 * children, robust verification runs, explore and optimize points): the
 * broker's rows (server/plan.h plan_rows, the whole study in order) equal
 * bit for bit those a worker generates (worker/wjob.h) from the spec text
 * it was sent through the wire - jobs encoded and decoded, rows in
 * scattered order and broken runs, the spec sent only with the first job.
 * Also: a spec the worker cannot parse, an unknown digest, a composite
 * spec and rows past the study are refused with the reason, the cache
 * keeps the last PROTO_SPEC_CACHE specs, and rows far ahead of a
 * quasi-random cursor are reached in slices with a tick between them; a
 * spec parsed on the worker's parse thread equals one parsed in place. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "core/optspec.h"
#include "core/study.h"
#include "model/registry.h"
#include "proto/proto.h"
#include "server/plan.h"
#include "worker/wjob.h"

#include <dirent.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_CHECK 6000 /* rows compared per study (all of smaller ones) */

static size_t s_nstudies, s_nrows;
static int s_kinds[STUDY_NKINDS];
static char s_models[512];

/* A job of rows[n] for spec through the wire (encoded, decoded). */
static void s_wire_job(const char *spec, const char *digest, int with_spec, uint64_t job,
                       const uint64_t *rows, size_t n, proto_msg *out)
{
    proto_msg m;
    char *buf, err[TS_ERRLEN];
    size_t len;
    proto_msg_init(&m, PROTO_JOB);
    m.job = job;
    m.study = 1;
    snprintf(m.digest, sizeof m.digest, "%s", digest);
    m.spec_text = with_spec ? (char *)spec : NULL;
    m.rows.n = n;
    m.rows.row = (uint64_t *)rows;
    assert_int_equal(proto_encode(&m, &buf, &len, err, sizeof err), 0);
    m.spec_text = NULL;
    m.rows.row = NULL;
    if (proto_decode(buf, len, PROTO_FROM_BROKER, NULL, out, err, sizeof err))
        fail_msg("decode: %s", err);
    free(buf);
}

/* The broker's rows of spec against a worker's, jobs in scattered order. */
static void s_check_spec(const char *what, const char *spec)
{
    plan_t *p = NULL;
    char err[TS_ERRLEN], code[32], msg[PROTO_MAX_REASON];
    plan_limits pl = { STUDY_DEFAULT_MAX_ROWS, STUDY_DEFAULT_MAX_SPEC_BYTES };
    if (plan_parse(spec, strlen(spec), &pl, &p, err, sizeof err))
        fail_msg("%s: the broker does not parse it: %s", what, err);
    uint64_t N = plan_nrows(p);
    if (N == 0) {
        plan_destroy(&p);
        return; /* composite: its children are checked */
    }
    size_t n = N < MAX_CHECK ? (size_t)N : MAX_CHECK, np = plan_model(p)->nparams;
    double *ref = malloc(n * np * sizeof *ref), *got = malloc(n * np * sizeof *got);
    double *tmp = malloc(n * np * sizeof *tmp);
    uint64_t *rows = malloc(n * sizeof *rows);
    assert_true(ref && got && tmp && rows);
    /* the broker: the study's rows in order, as it generated them */
    assert_int_equal(plan_rows(p, 0, n, ref, err, sizeof err), 0);
    /* the worker: jobs of 1..97 rows, the later half first (a re-queue),
     * every third row of the first half in its own job at the end */
    wspecs *c = wspecs_new();
    char digest[PROTO_DIGEST_HEX + 1];
    proto_spec_digest(spec, strlen(spec), digest);
    uint64_t jobid = 1;
    size_t half = n / 2, k = 0;
    int first = 1;
    for (int pass = 0; pass < 3; pass++) {
        size_t lo = pass == 0 ? half : 0, hi = pass == 0 ? n : half;
        for (size_t i = lo; i < hi;) {
            size_t m = 0, len = 1 + (size_t)(jobid * 37 % 97);
            for (; i < hi && m < len; i++) {
                int third = i % 3 == 1;
                if (pass < 2 && (pass == 0 || !third))
                    rows[m++] = i;
                else if (pass == 2 && third)
                    rows[m++] = i;
            }
            if (m == 0)
                continue;
            proto_msg job;
            s_wire_job(spec, digest, first, jobid++, rows, m, &job);
            first = 0;
            study_t *st = NULL;
            if (wspecs_get(c, &job, &st, code, sizeof code, msg, sizeof msg))
                fail_msg("%s: the worker refuses job %" PRIu64 ": %s: %s", what, job.job, code, msg);
            assert_int_equal(study_model(st)->nparams, np);
            assert_int_equal(wjob_inputs(st, job.rows.row, m, tmp, err, sizeof err), 0);
            for (size_t r = 0; r < m; r++)
                memcpy(got + rows[r] * np, tmp + r * np, np * sizeof *got);
            k += m;
            proto_msg_clear(&job);
        }
    }
    assert_int_equal(k, n);
    for (size_t i = 0; i < n; i++)
        if (memcmp(ref + i * np, got + i * np, np * sizeof *ref) != 0)
            fail_msg("%s: row %zu differs between the broker and the worker", what, i);
    s_nstudies++;
    s_nrows += n;
    s_kinds[study_get_kind(plan_study(p))]++;
    char key[80];
    snprintf(key, sizeof key, " %s ", plan_model(p)->name);
    if (!strstr(s_models, key) && strlen(s_models) + strlen(key) < sizeof s_models)
        snprintf(s_models + strlen(s_models), sizeof s_models - strlen(s_models), "%s",
                 s_models[0] ? key + 1 : key);
    wspecs_free(&c);
    free(ref), free(got), free(tmp), free(rows);
    plan_destroy(&p);
}

/* A spec and its children (campaigns, robust verification runs, explore
 * and optimize points). */
static void s_check_with_children(const char *what, const char *spec)
{
    char err[TS_ERRLEN], name[256];
    study_t *s = NULL;
    s_check_spec(what, spec);
    if (study_parse(spec, strlen(spec), NULL, &s, err, sizeof err) == 0) {
        for (size_t i = 0; i < study_nchildren(s); i++) {
            char *child = NULL;
            assert_int_equal(study_child_spec(s, i, &child, err, sizeof err), 0);
            snprintf(name, sizeof name, "%s, child %zu", what, i);
            s_check_with_children(name, child);
            free(child);
        }
        for (size_t i = 0; study_get_kind(s) == STUDY_ROBUST &&
                           i < study_get_analysis(s)->nverify; i++) {
            char *child = NULL;
            assert_int_equal(study_verify_spec(s, i, &child, err, sizeof err), 0);
            snprintf(name, sizeof name, "%s, verification %zu", what, i);
            s_check_spec(name, child);
            free(child);
        }
        study_destroy(&s);
        return;
    }
    optspec_t *o = NULL;
    if (optspec_parse(spec, strlen(spec), &o, err, sizeof err))
        fail_msg("%s: neither a study nor an explore/optimize spec: %s", what, err);
    double x[64];
    size_t nx = 0;
    if (optspec_kind_of(o) == OPTSPEC_OPTIMIZE) {
        const cdsp_problem *pr = optspec_cdsp(o);
        for (nx = 0; nx < pr->nvars && nx < 64; nx++)
            x[nx] = pr->vars[nx].start;
    } else {
        const explore_plan *pl = optspec_explore(o);
        explore_point(pl, explore_count(pl) / 2, x);
    }
    char *child = NULL;
    assert_int_equal(optspec_point_spec(o, x, "point", &child, err, sizeof err), 0);
    snprintf(name, sizeof name, "%s, a point", what);
    s_check_spec(name, child);
    free(child);
    optspec_destroy(&o);
}

static char *s_read(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        fail_msg("cannot read %s (run the tests from the repository root)", path);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    assert_non_null(b);
    assert_int_equal(fread(b, 1, (size_t)n, f), (size_t)n);
    b[n] = '\0';
    fclose(f);
    return b;
}

static int s_cmp(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static void workers_should_regenerate_the_brokers_rows_for_every_kind_and_model(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    /* the external models of conf/models (plug-in, lines, dakota) */
    assert_int_equal(model_registry_load("conf/models", err, sizeof err), 0);
    for (size_t i = 0; i < model_registry_nproblems(); i++)
        fprintf(stderr, "# model problem: %s\n", model_registry_problem(i));
    assert_non_null(model_find("borehole"));
    assert_non_null(model_find("ishigami"));
    assert_non_null(model_find("text_book"));

    DIR *d = opendir("conf/studies");
    assert_non_null(d);
    char *names[256];
    size_t nn = 0;
    struct dirent *e;
    while ((e = readdir(d)) && nn < 256)
        if (strstr(e->d_name, ".json"))
            names[nn++] = strdup(e->d_name);
    closedir(d);
    qsort(names, nn, sizeof *names, s_cmp);
    for (size_t i = 0; i < nn; i++) {
        char path[512];
        snprintf(path, sizeof path, "conf/studies/%s", names[i]);
        char *spec = s_read(path);
        s_check_with_children(names[i], spec);
        free(spec);
        free(names[i]);
    }
    static const char *const more[] = {
        "{\"name\":\"lhs\",\"kind\":\"lhs\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\","
        "\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x2\",\"dist\":\"uniform\",\"tolerance\":2}],"
        "\"design\":{\"samples\":3000,\"seed\":3}}",
        "{\"name\":\"lhs-corr\",\"kind\":\"lhs\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\","
        "\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":2}],"
        "\"correlations\":[{\"a\":\"x1\",\"b\":\"x2\",\"r\":0.6}],"
        "\"design\":{\"samples\":2000,\"seed\":4}}",
        "{\"name\":\"qmc-sobol\",\"kind\":\"qmc\",\"model\":\"lifesat\",\"factors\":[{\"name\":"
        "\"mass\",\"dist\":\"normal\",\"sigma\":10},{\"name\":\"drag\",\"dist\":\"uniform\","
        "\"tolerance\":0.01}],\"design\":{\"samples\":4000,\"points\":\"sobol\"}}",
        "{\"name\":\"qmc-halton-corr\",\"kind\":\"qmc\",\"model\":\"sumsq6\",\"factors\":[{\"name\":"
        "\"x1\",\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":1}],"
        "\"correlations\":[{\"a\":\"x1\",\"b\":\"x2\",\"r\":-0.5}],"
        "\"design\":{\"samples\":1500,\"points\":\"halton\"}}",
        "{\"name\":\"sobol-q\",\"kind\":\"sobol\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\","
        "\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x2\",\"dist\":\"uniform\",\"tolerance\":2}],"
        "\"design\":{\"samples\":300,\"points\":\"sobol\"}}",
    };
    for (size_t i = 0; i < sizeof more / sizeof *more; i++)
        s_check_with_children("inline spec", more[i]);
    static const study_kind need[] = { STUDY_SINGLE, STUDY_OA, STUDY_MC, STUDY_LHS, STUDY_QMC,
                                       STUDY_TAYLOR, STUDY_SOBOL, STUDY_ROBUST };
    for (size_t i = 0; i < sizeof need / sizeof *need; i++)
        if (!s_kinds[need[i]])
            fail_msg("no study of kind %s was checked", study_kind_name(need[i]));
    static const char *const models[] = { " lifesat ", " lifesat_edl ", " sumsq6 ", " borehole ",
                                          " ishigami ", " text_book " };
    for (size_t i = 0; i < sizeof models / sizeof *models; i++)
        if (!strstr(s_models, models[i]))
            fail_msg("no study of model%s was checked (checked:%s)", models[i], s_models);
    fprintf(stderr, "# %zu studies, %zu rows, models%s: the broker's rows and the workers' agree "
            "bit for bit\n", s_nstudies, s_nrows, s_models);
    model_registry_free();
}

static void jobs_a_worker_cannot_fly_should_be_refused_with_the_reason(void **state)
{
    (void)state;
    wspecs *c = wspecs_new();
    char code[32], msg[PROTO_MAX_REASON], err[TS_ERRLEN], d[PROTO_DIGEST_HEX + 1];
    study_t *st;
    proto_msg job;
    uint64_t row = 0;
    const char *bad = "{\"name\":\"b\",\"kind\":\"mc\",\"model\":\"nonesuch\",\"design\":{\"samples\":5}}";
    proto_spec_digest(bad, strlen(bad), d);
    s_wire_job(bad, d, 1, 1, &row, 1, &job);
    assert_int_equal(wspecs_get(c, &job, &st, code, sizeof code, msg, sizeof msg), TS_EINVAL);
    assert_string_equal(code, "bad_spec");
    assert_non_null(strstr(msg, "nonesuch"));
    assert_null(st);
    proto_msg_clear(&job);
    /* not kept: the next job of that digest is unknown */
    s_wire_job(bad, d, 0, 2, &row, 1, &job);
    assert_int_equal(wspecs_get(c, &job, &st, code, sizeof code, msg, sizeof msg), TS_EINVAL);
    assert_string_equal(code, "unknown_spec");
    proto_msg_clear(&job);
    /* a campaign has no rows of its own */
    char *camp = s_read("conf/studies/sec42_compare.json");
    proto_spec_digest(camp, strlen(camp), d);
    s_wire_job(camp, d, 1, 3, &row, 1, &job);
    assert_int_equal(wspecs_get(c, &job, &st, code, sizeof code, msg, sizeof msg), TS_EINVAL);
    assert_string_equal(code, "bad_rows");
    proto_msg_clear(&job);
    free(camp);
    /* rows past the study */
    const char *ok = "{\"name\":\"k\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":[{\"name\":"
                     "\"x1\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"samples\":10,\"seed\":1}}";
    proto_spec_digest(ok, strlen(ok), d);
    row = 10;
    s_wire_job(ok, d, 1, 4, &row, 1, &job);
    assert_int_equal(wspecs_get(c, &job, &st, code, sizeof code, msg, sizeof msg), 0);
    double in[6];
    assert_int_equal(wjob_inputs(st, &row, 1, in, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "row 10 is past the study's 10 rows"));
    proto_msg_clear(&job);
    /* the cache keeps the last PROTO_SPEC_CACHE specs used */
    char specs[PROTO_SPEC_CACHE + 1][256], dg[PROTO_SPEC_CACHE + 1][PROTO_DIGEST_HEX + 1];
    row = 0;
    for (int i = 0; i <= PROTO_SPEC_CACHE; i++) {
        snprintf(specs[i], sizeof specs[i],
                 "{\"name\":\"c%d\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":[{\"name\":"
                 "\"x1\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"samples\":10,\"seed\":%d}}",
                 i, i + 1);
        proto_spec_digest(specs[i], strlen(specs[i]), dg[i]);
        s_wire_job(specs[i], dg[i], 1, 10 + (uint64_t)i, &row, 1, &job);
        assert_int_equal(wspecs_get(c, &job, &st, code, sizeof code, msg, sizeof msg), 0);
        proto_msg_clear(&job);
    }
    assert_int_equal(wspecs_count(c), PROTO_SPEC_CACHE);
    /* dropped, least recently used first: "ok", then the first of the nine */
    s_wire_job(ok, d, 0, 30, &row, 1, &job);
    assert_int_equal(wspecs_get(c, &job, &st, code, sizeof code, msg, sizeof msg), TS_EINVAL);
    assert_string_equal(code, "unknown_spec");
    proto_msg_clear(&job);
    s_wire_job(specs[0], dg[0], 0, 31, &row, 1, &job);
    assert_int_equal(wspecs_get(c, &job, &st, code, sizeof code, msg, sizeof msg), TS_EINVAL);
    proto_msg_clear(&job);
    s_wire_job(specs[1], dg[1], 0, 32, &row, 1, &job); /* kept */
    assert_int_equal(wspecs_get(c, &job, &st, code, sizeof code, msg, sizeof msg), 0);
    proto_msg_clear(&job);
    wspecs_free(&c);
    assert_null(c);
}

static int s_ticks, s_give_up_after;
static int s_count_tick(void *arg)
{
    (void)arg;
    return ++s_ticks >= s_give_up_after;
}

/* Rows far ahead of a quasi-random cursor (qmc; sobol with quasi-random
 * points): the worker steps the sequence in slices of WJOB_ADVANCE_STEP
 * points with its heartbeat (the tick) between them, the rows it then
 * generates are bit for bit those of a plain study_rows, and a tick that
 * asks to stop gives the job up (TS_ELIMIT) instead of stepping on. */
static void far_rows_of_a_quasi_random_study_should_be_reached_in_ticked_slices(void **state)
{
    (void)state;
    static const char *const specs[] = {
        "{\"name\":\"q\",\"kind\":\"qmc\",\"model\":\"sumsq6\",\"factors\":[{\"name\":"
        "\"x1\",\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x2\",\"dist\":\"uniform\","
        "\"tolerance\":1}],\"design\":{\"samples\":1000000,\"points\":\"sobol\"}}",
        "{\"name\":\"s\",\"kind\":\"sobol\",\"model\":\"sumsq6\",\"factors\":[{\"name\":"
        "\"x1\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"samples\":1000000,"
        "\"points\":\"halton\"}}",
    };
    char err[TS_ERRLEN];
    for (size_t k = 0; k < sizeof specs / sizeof *specs; k++) {
        study_t *a = NULL, *b = NULL;
        assert_int_equal(study_parse(specs[k], strlen(specs[k]), NULL, &a, err, sizeof err), 0);
        assert_int_equal(study_parse(specs[k], strlen(specs[k]), NULL, &b, err, sizeof err), 0);
        size_t np = study_model(a)->nparams;
        /* sobol: row 1300000 is base point 300000 of block 1 */
        uint64_t rows[3] = { k ? 1300000 : 300000, k ? 1300001 : 300001, 0 };
        double *x = calloc(3 * np, sizeof *x), *y = calloc(3 * np, sizeof *y);
        assert_non_null(x);
        assert_non_null(y);
        s_ticks = 0;
        s_give_up_after = 1000;
        assert_int_equal(wjob_inputs_ticked(a, rows, 2, x, s_count_tick, NULL, err, sizeof err), 0);
        /* 300000 points in slices of 65536: four ticks before the last slice */
        assert_int_equal(s_ticks, (int)(300000 / WJOB_ADVANCE_STEP));
        assert_int_equal(study_rows(b, rows[0], 2, y, err, sizeof err), 0);
        assert_memory_equal(x, y, 2 * np * sizeof *x);
        /* going back restarts the sequence: row 0 is near, no tick */
        s_ticks = 0;
        assert_int_equal(wjob_inputs_ticked(a, rows + 2, 1, x, s_count_tick, NULL, err, sizeof err), 0);
        assert_int_equal(s_ticks, 0);
        assert_int_equal(study_rows(b, 0, 1, y, err, sizeof err), 0);
        assert_memory_equal(x, y, np * sizeof *x);
        /* a stop during the steps gives the job up */
        s_ticks = 0;
        s_give_up_after = 2;
        assert_int_equal(wjob_inputs_ticked(a, rows, 2, x, s_count_tick, NULL, err, sizeof err),
                         TS_ELIMIT);
        assert_int_equal(s_ticks, 2);
        assert_non_null(strstr(err, "given up while stepping the quasi-random sequence"));
        free(x);
        free(y);
        study_destroy(&a);
        study_destroy(&b);
    }
    /* a kind without a cursor never ticks */
    const char *mc = "{\"name\":\"m\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"factors\":[{"
                     "\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"samples\":"
                     "9007199254740991}}";
    study_t *m = NULL;
    study_limits lim;
    study_limits_default(&lim);
    lim.max_rows = PROTO_MAX_ROW; /* as a worker parses */
    assert_int_equal(study_parse(mc, strlen(mc), &lim, &m, err, sizeof err), 0);
    uint64_t far = 9007199254740990;
    double in[6];
    s_ticks = 0;
    assert_int_equal(wjob_inputs_ticked(m, &far, 1, in, s_count_tick, NULL, err, sizeof err), 0);
    assert_int_equal(s_ticks, 0);
    assert_int_equal(study_rows_advance(m, far, 1), 0);
    study_destroy(&m);
}

/* A spec parsed on the worker's parse thread (wspecs_get_ticked, the
 * tick its heartbeat) is the spec parsed in place: the same rows bit for
 * bit, the same refusal of a spec that does not parse. */
static void specs_parsed_on_a_thread_should_equal_those_parsed_in_place(void **state)
{
    (void)state;
    const char *spec = "{\"name\":\"c\",\"kind\":\"lhs\",\"model\":\"sumsq6\",\"factors\":[{"
                       "\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1},{\"name\":\"x2\","
                       "\"dist\":\"uniform\",\"tolerance\":1}],\"correlations\":[{\"a\":\"x1\","
                       "\"b\":\"x2\",\"r\":0.5}],\"design\":{\"samples\":20000,\"seed\":3}}";
    const char *bad = "{\"name\":\"c\",\"kind\":\"lhs\"";
    char d[PROTO_DIGEST_HEX + 1], code[32], msg[PROTO_MAX_REASON], code2[32], msg2[PROTO_MAX_REASON];
    char err[TS_ERRLEN];
    wspecs *a = wspecs_new(), *b = wspecs_new();
    study_t *sa, *sb;
    proto_msg job;
    uint64_t rows[4] = { 0, 1, 9999, 19999 };
    double x[4 * 6], y[4 * 6];
    assert_non_null(a);
    assert_non_null(b);
    proto_spec_digest(spec, strlen(spec), d);
    s_wire_job(spec, d, 1, 1, rows, 4, &job);
    s_ticks = 0;
    s_give_up_after = 1 << 30;
    assert_int_equal(wspecs_get_ticked(a, &job, s_count_tick, NULL, &sa, code, sizeof code, msg,
                                       sizeof msg), 0);
    assert_int_equal(wspecs_get(b, &job, &sb, code, sizeof code, msg, sizeof msg), 0);
    proto_msg_clear(&job);
    assert_int_equal(wjob_inputs(sa, rows, 4, x, err, sizeof err), 0);
    assert_int_equal(wjob_inputs(sb, rows, 4, y, err, sizeof err), 0);
    assert_memory_equal(x, y, 4 * study_model(sa)->nparams * sizeof *x);
    proto_spec_digest(bad, strlen(bad), d);
    s_wire_job(bad, d, 1, 2, rows, 1, &job);
    assert_int_equal(wspecs_get_ticked(a, &job, s_count_tick, NULL, &sa, code, sizeof code, msg,
                                       sizeof msg), TS_EINVAL);
    assert_int_equal(wspecs_get(b, &job, &sb, code2, sizeof code2, msg2, sizeof msg2), TS_EINVAL);
    proto_msg_clear(&job);
    assert_string_equal(code, "bad_spec");
    assert_string_equal(code2, "bad_spec");
    assert_string_equal(msg, msg2);
    wspecs_free(&a);
    wspecs_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(workers_should_regenerate_the_brokers_rows_for_every_kind_and_model),
        cmocka_unit_test(jobs_a_worker_cannot_fly_should_be_refused_with_the_reason),
        cmocka_unit_test(far_rows_of_a_quasi_random_study_should_be_reached_in_ticked_slices),
        cmocka_unit_test(specs_parsed_on_a_thread_should_equal_those_parsed_in_place),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
