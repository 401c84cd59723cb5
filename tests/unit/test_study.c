/* test_study.c - study specs: every conf/studies file parses; every
 * refusal names the field and the fix; accessors, campaigns, robust
 * children. Run from the repository root (make check does). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "core/study.h"
#include "tests/unit/near.h"
#include "model/flight.h"
#include "model/registry.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char *s_slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    long n;
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = malloc((size_t)n + 1);
    if (fread(buf, 1, (size_t)n, f) != (size_t)n)
        n = 0;
    buf[n] = '\0';
    fclose(f);
    *len = (size_t)n;
    return buf;
}

static study_t *s_load(const char *file)
{
    char path[512], err[TS_ERRLEN];
    size_t len = 0;
    char *text;
    study_t *s = NULL;
    snprintf(path, sizeof path, "conf/studies/%s", file);
    text = s_slurp(path, &len);
    if (!text)
        fail_msg("cannot read %s (run the tests from the repository root)", path);
    if (study_parse(text, len, NULL, &s, err, sizeof err))
        fail_msg("%s: %s", path, err);
    free(text);
    return s;
}

static study_t *s_parse_ok(const char *json)
{
    study_t *s = NULL;
    char err[TS_ERRLEN];
    if (study_parse(json, strlen(json), NULL, &s, err, sizeof err))
        fail_msg("spec refused: %s\n%s", err, json);
    return s;
}

static void every_conf_study_parses(void **state)
{
    (void)state;
    DIR *d = opendir("conf/studies");
    struct dirent *e;
    int n = 0;
    char rerr[TS_ERRLEN];
    if (!d)
        fail_msg("conf/studies not found (run the tests from the repository root)");
    /* some studies name the example models of conf/models */
    assert_int_equal(model_registry_load("conf/models", rerr, sizeof rerr), TS_OK);
    assert_int_equal(model_registry_nproblems(), 0);
    while ((e = readdir(d))) {
        size_t l = strlen(e->d_name);
        study_t *s;
        if (l < 6 || strcmp(e->d_name + l - 5, ".json") != 0)
            continue;
        {
            /* explore and optimize specs are parsed by the optimize issue's
             * core/optspec.c until study_parse learns those kinds */
            char path[512], *text;
            size_t len = 0;
            snprintf(path, sizeof path, "conf/studies/%s", e->d_name);
            text = s_slurp(path, &len);
            assert_non_null(text);
            if (strstr(text, "\"kind\": \"explore\"") || strstr(text, "\"kind\": \"optimize\"") ||
                strstr(text, "\"kind\":\"explore\"") || strstr(text, "\"kind\":\"optimize\"")) {
                free(text);
                continue;
            }
            free(text);
        }
        s = s_load(e->d_name);
        assert_true(study_nrows(s) > 0 || study_nchildren(s) > 0);
        for (size_t i = 0; i < study_nchildren(s); i++) {
            char *txt = NULL;
            study_t *c = NULL;
            assert_int_equal(study_child_spec(s, i, &txt, NULL, 0), TS_OK);
            assert_int_equal(study_parse(txt, strlen(txt), NULL, &c, NULL, 0), TS_OK);
            study_destroy(&c);
            free(txt);
        }
        study_destroy(&s);
        assert_null(s);
        n++;
    }
    closedir(d);
    model_registry_free();
    assert_true(n >= 15);
}

/* A minimal valid spec to break one field at a time. */
#define OA_HEAD "{\"name\":\"t\",\"kind\":\"oa\",\"model\":\"lifesat\","
#define MC_HEAD "{\"name\":\"t\",\"kind\":\"mc\",\"model\":\"lifesat\","

typedef struct {
    const char *spec;
    int code;
    const char *msg; /* a substring of the message */
} s_bad;

static const s_bad s_bads[] = {
    { "{\"name\":\"t\",\"kind\":\"optimise\"}", TS_EINVAL,
      "kind: unknown kind 'optimise' (known: single, oa, mc, lhs, qmc, taylor, sobol, robust, campaign, explore, optimize)" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance_pct\":5}],\"design\":{\"array\":\"L7\"}}",
      TS_EINVAL, "design.array: unknown array 'L7' (known: L4, L8" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance_pct\":5},"
              "{\"name\":\"density\",\"dist\":\"normal\",\"sigma_pct\":10},"
              "{\"name\":\"drag\",\"dist\":\"normal\",\"sigma_pct\":1},"
              "{\"name\":\"velocity\",\"dist\":\"normal\",\"sigma_pct\":1},"
              "{\"name\":\"altitude\",\"dist\":\"normal\",\"sigma\":250}],\"design\":{\"array\":\"L9\"}}",
      TS_EINVAL, "design: 5 factors need 3-level columns but L9 has 4 (use a larger array, e.g. L18" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"normal\",\"sigma\":0}]}", TS_EINVAL,
      "factors[0].sigma must be a finite number > 0 (got 0)" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"normal\",\"sigma\":-5}]}", TS_EINVAL,
      "factors[0].sigma must be a finite number > 0 (got -5)" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"normal\",\"sigma\":1e999}]}", TS_EINVAL,
      "factors[0].sigma must be a finite number" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":0}]}", TS_EINVAL,
      "factors[0].tolerance must be a finite number > 0 (got 0)" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance_pct\":-1}]}", TS_EINVAL,
      "factors[0].tolerance_pct must be a finite number > 0 (got -1)" },
    { OA_HEAD "\"factors\":[{\"name\":\"masss\",\"dist\":\"uniform\",\"tolerance\":1}]}", TS_EINVAL,
      "factors[0].name: 'masss' is not an input of model lifesat (inputs: longitude, latitude" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1},"
              "{\"name\":\"mass\",\"dist\":\"normal\",\"sigma\":1}]}", TS_EINVAL,
      "factors[1].name: 'mass' appears twice (also factors[0])" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1,\"nlevels\":4}],"
              "\"design\":{\"array\":\"L27\"}}", TS_EINVAL,
      "factors[0]: 4 levels, but L27 has no 4-level columns (its columns: L27(3^13)" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"levels\":[1,2,3,4,5,6,7]}]}", TS_EINVAL,
      "factors[0]: 7 levels, but the catalogue's arrays have 2, 3, 4 or 5-level columns" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],\"design\":{\"samples\":0}}",
      TS_EINVAL, "design.samples must be >= 1 (got 0)" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],\"design\":{\"samples\":20000000}}",
      TS_ELIMIT, "the study has 20000000 rows, more than the limit 10000000" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],\"design\":{\"samples\":10,\"sed\":1}}",
      TS_EINVAL, "design.sed: unknown field (known fields: samples, seed, points)" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"levels\":[1,2]}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0].levels: explicit levels need an orthogonal-array kind" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"normal\",\"sigma\":1,\"tolerance\":2}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0].tolerance does not belong to dist normal" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"normal\"}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0]: a normal factor needs exactly one of sigma, sigma_pct, three_sigma_pct (got 0)" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"gauss\",\"sigma\":1}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0].dist: unknown distribution 'gauss' (known: normal, truncated_normal, lognormal, uniform, triangular" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"lognormal\",\"mu\":7,\"sd\":3}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0]: a lognormal takes either mu and sigma (of log x) or mean and sd" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"lognormal\"}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0]: a lognormal needs mu and sigma (of log x), or sd or sd_pct" },
    /* a mean taken from the nominal value says so, and how to give one */
    { MC_HEAD "\"factors\":[{\"name\":\"longitude\",\"dist\":\"lognormal\",\"sd\":1}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0].mean: a lognormal's mean must be > 0 (got -106.65, the input's nominal value: give the factor a mean)" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"triangular\",\"lo\":1500,\"mode\":1700,\"hi\":1600}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0] (dist triangular): triangular needs lo < hi and lo <= mode <= hi (got lo 1500, mode 1700, hi 1600)" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"gamma\",\"shape\":2,\"sigma\":3}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0].sigma does not belong to dist gamma (its fields: shape, scale, loc)" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"beta\",\"beta\":2,\"lo\":1,\"hi\":2}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0].alpha is missing" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"weibull\",\"shape\":-2,\"scale\":1}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0] (dist weibull): shape must be a finite number > 0 (got -2)" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"exponential\",\"rate\":2,\"scale\":0.5}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0]: an exponential needs exactly one of rate and scale" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"gumbel\",\"loc\":1500}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0].scale is missing" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"truncated_normal\",\"sigma\":50,\"lo\":1500}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0].hi is missing" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"discrete\",\"values\":[1500,1600],\"weights\":[1]}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0].weights has 1 numbers but values 2" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"discrete\",\"values\":[1600,1500]}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0] (dist discrete): values must increase (values[1] = 1500 after 1600)" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"histogram\",\"edges\":[1500,1600],\"counts\":[1,2]}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0]: edges must hold one number more than counts (got 2 edges, 2 counts)" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"lo\":1600,\"hi\":1500}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0]: lo must be below hi (got lo 1600, hi 1500)" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"discrete\",\"values\":[1500,1600]}],\"design\":{\"array\":\"L9\"}}",
      TS_EINVAL, "factors[0]: a discrete law with 2 values cannot give 3 levels (use a 2-level column)" },
    { MC_HEAD "\"factors\":[{\"name\":\"pos_x\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "factors[0].name: 'pos_x' is a Cartesian component; set \"frame\": \"cartesian\"" },
    { "{\"name\":\"t\",\"kind\":\"mc\",\"model\":\"sumsq6\",\"frame\":\"cartesian\","
      "\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"samples\":10}}",
      TS_EINVAL, "frame: 'cartesian' needs model lifesat" },
    { "{\"name\":\"t\",\"kind\":\"single\",\"model\":\"lifesat\",\"nominal\":{\"mas\":3}}", TS_EINVAL,
      "nominal.mas: 'mas' is not an input of model lifesat" },
    { "{\"name\":\"t\",\"kind\":\"single\",\"model\":\"lifesat\",\"nominal\":{\"integrator\":\"euler\"}}",
      TS_EINVAL, "nominal.integrator: " },
    { "{\"name\":\"t\",\"kind\":\"single\",\"model\":\"lifesat\",\"nominal\":{\"mass\":-3}}", TS_EINVAL,
      "nominal: " },
    { "{\"name\":\"t\",\"kind\":\"single\",\"model\":\"apollo\"}", TS_EINVAL,
      "model: unknown model 'apollo' (known: lifesat, sumsq6, lifesat_edl; a plug-in model's "
      "NAME.json is found on the model path: --model-path DIR" },
    { "{\"name\":\"t\",\"kind\":\"single\",\"responses\":[\"lat\"]}", TS_EINVAL,
      "responses[0]: 'lat' is not an output of model lifesat (outputs: latitude" },
    { "{\"name\":\"t\",\"kind\":\"single\"} x", TS_EINVAL, "trailing bytes" },
    { "{\"name\":\"t\",\"kind\":", TS_EINVAL, "not valid JSON" },
    { "[1,2]", TS_EINVAL, "the spec must be a JSON object" },
    { "{\"kind\":\"single\"}", TS_EINVAL, "name is missing" },
    { "{\"name\":\"t\",\"kind\":\"single\",\"sample\":3}", TS_EINVAL, "sample: unknown field (known fields: name, kind" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
              "\"design\":{\"array\":\"L9\",\"columns\":[1,2]}}", TS_EINVAL,
      "design.columns must be an array of 1 column numbers (1 to 4), one per factor" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1},"
              "{\"name\":\"drag\",\"dist\":\"uniform\",\"tolerance\":0.01}],"
              "\"design\":{\"array\":\"L9\",\"columns\":[2,2]}}", TS_EINVAL,
      "design.columns[1]: column 2 is already used by factors[0]" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
              "\"design\":{\"array\":\"L18\",\"columns\":[1]}}", TS_EINVAL,
      "design.columns[0]: column 1 of L18 has 2 levels but factors[0] (mass) has 3" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
              "\"design\":{\"array\":\"L9\",\"columns\":[1],\"rotation\":2}}", TS_EINVAL,
      "design: give columns or rotation, not both" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
              "\"analysis\":{\"anova\":{\"pool\":[\"drag\"]}}}", TS_EINVAL,
      "analysis.anova.pool[0] must name one of the study's factors" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],\"design\":{\"samples\":10},"
              "\"analysis\":{\"anova\":{}}}", TS_EINVAL,
      "analysis.anova: ANOVA needs an orthogonal-array kind (oa, robust), not mc" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
              "\"analysis\":{\"sn\":[{\"type\":\"nominal\"}]}}", TS_EINVAL,
      "analysis.sn[0].target is missing" },
    { OA_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
              "\"analysis\":{\"verify\":[]}}", TS_EINVAL,
      "analysis.verify: verification runs belong to kind robust" },
    { "{\"name\":\"t\",\"kind\":\"robust\",\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance_pct\":5}]}",
      TS_EINVAL, "inner is missing" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"studies\":[{\"name\":\"x\",\"kind\":\"single\"}]}],"
      "\"compare\":{\"response\":\"latitude\",\"groups\":[\"a\",\"b\"]}}", TS_EINVAL,
      "compare.groups[1] must name one of the groups" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"studies\":[{\"name\":\"x\",\"kind\":\"campaign\","
      "\"groups\":[{\"name\":\"b\",\"studies\":[{\"name\":\"y\",\"kind\":\"single\"}]}]}]}]}", TS_EINVAL,
      "groups[0].studies[0]: a campaign cannot contain campaigns" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"base\":{\"name\":\"x\",\"kind\":\"mc\","
      "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],\"design\":{\"samples\":0}},"
      "\"repeat\":{\"seeds\":[1,2]}}]}", TS_EINVAL,
      "groups[0].repeat.seeds[0]: design.samples must be >= 1 (got 0)" },
    { "{\"name\":\"t\",\"kind\":\"qmc\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1}],"
      "\"design\":{\"samples\":10,\"points\":\"random\"}}", TS_EINVAL,
      "design.points: kind qmc needs sobol, halton or reversehalton" },
    { "{\"name\":\"t\",\"kind\":\"taylor\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1}],"
      "\"design\":{\"step\":0}}", TS_EINVAL, "design.step must be a finite number > 0" },
    { "{\"name\":\"t\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma_pct\":5}]}",
      TS_EINVAL, "factors[0].sigma_pct: the mean is 0, so a % dispersion is 0; give sigma" },
    /* a key given twice: cJSON reads the first, so the second is refused,
     * not dropped, in any object of the tree */
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
              "\"design\":{\"samples\":10,\"seed\":3,\"samples\":1000}}", TS_EINVAL,
      "design.samples is given twice: keep one" },
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1,\"tolerance\":9}],"
              "\"design\":{\"samples\":10}}", TS_EINVAL,
      "factors[0].tolerance is given twice: keep one" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"studies\":[{\"name\":\"x\","
      "\"kind\":\"single\",\"nominal\":{\"mass\":1500,\"mass\":1600}}]}]}", TS_EINVAL,
      "groups[0].studies[0].nominal.mass is given twice: keep one" },
    /* repeat values past 2^53: x + 1 == x in a double, and the from/to
     * loop wrote past its 1000 values (a crash) */
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"base\":{\"name\":\"x\",\"kind\":\"mc\","
      "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],\"design\":{\"samples\":3}},"
      "\"repeat\":{\"seeds\":{\"from\":9007199254740990,\"to\":9007199254740999}}}]}", TS_EINVAL,
      "groups[0].repeat.seeds must be {\"from\": a, \"to\": b} with integers 0 <= a <= b <= 9007199254740991" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"base\":{\"name\":\"x\",\"kind\":\"mc\","
      "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],\"design\":{\"samples\":3}},"
      "\"repeat\":{\"seeds\":{\"from\":1e17,\"to\":1e17}}}]}", TS_EINVAL,
      "groups[0].repeat.seeds must be {\"from\": a, \"to\": b}" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"base\":{\"name\":\"x\",\"kind\":\"mc\","
      "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],\"design\":{\"samples\":3}},"
      "\"repeat\":{\"seeds\":[9007199254740993]}}]}", TS_EINVAL,
      "groups[0].repeat.seeds[0] must be an integer from 0 to 9007199254740991" },
    /* 2^53 + 1 reads as 2^53: the seed range stops below it */
    { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
              "\"design\":{\"samples\":3,\"seed\":9007199254740993}}", TS_EINVAL,
      "design.seed must be an integer from 0 to 9007199254740991 (got 9007199254740992)" },
    /* explore: counts, points and seeds are integers, not cut to one */
    { "{\"name\":\"e\",\"kind\":\"explore\",\"factors\":[{\"name\":\"mass\",\"lo\":1400,\"hi\":1800,\"count\":2.5}],"
      "\"responses\":[{\"name\":\"m\",\"output\":\"latitude\",\"stat\":\"mean\"}]}", TS_EINVAL,
      "factor mass: \"count\" must be an integer from 1 to 100000 (got 2.5)" },
    { "{\"name\":\"e\",\"kind\":\"explore\",\"method\":\"lhs\",\"points\":4,\"seed\":1e30,"
      "\"factors\":[{\"name\":\"mass\",\"lo\":1400,\"hi\":1800}],"
      "\"responses\":[{\"name\":\"m\",\"output\":\"latitude\",\"stat\":\"mean\"}]}", TS_EINVAL,
      "\"points\" must be an integer from 1 to 100000 and \"seed\" one from 0 to 9007199254740991 (got points 4, seed 1e+30)" },
    /* optimize: a given 0 or negative option, or a cut column, was taken
     * for something else without a word */
    { "{\"name\":\"o\",\"kind\":\"optimize\",\"responses\":[{\"name\":\"m\",\"output\":\"latitude\",\"stat\":\"mean\"}],"
      "\"variables\":[{\"name\":\"mass\",\"lo\":1400,\"hi\":1800,\"start\":1500}],"
      "\"goals\":[{\"name\":\"g\",\"response\":\"m\",\"target\":33.6}],\"priorities\":[\"g\"],"
      "\"options\":{\"delta0\":-1}}", TS_EINVAL, "options: delta0 must be > 0 (got -1; leave it out for the default)" },
    { "{\"name\":\"o\",\"kind\":\"optimize\",\"responses\":[{\"name\":\"m\",\"output\":\"latitude\",\"stat\":\"mean\"}],"
      "\"variables\":[{\"name\":\"mass\",\"lo\":1400,\"hi\":1800,\"start\":1500}],"
      "\"goals\":[{\"name\":\"g\",\"response\":\"m\",\"target\":33.6}],\"priorities\":[\"g\"],"
      "\"options\":{\"max_iter\":2.5}}", TS_EINVAL, "options: max_iter must be an integer from 1 to 10000 (got 2.5)" },
    { "{\"name\":\"o\",\"kind\":\"optimize\",\"responses\":[{\"name\":\"m\",\"output\":\"latitude\",\"stat\":\"mean\"}],"
      "\"variables\":[{\"name\":\"mass\",\"lo\":1400,\"hi\":1800,\"start\":1500}],"
      "\"goals\":[{\"name\":\"g\",\"response\":\"m\",\"target\":33.6}],\"priorities\":[\"g\"],"
      "\"noise\":[{\"name\":\"drag\",\"sigma\":0.01,\"column\":1.5}]}", TS_EINVAL,
      "noise factor drag has column 1.5; give each factor its own L27 column 1..13" },
    { "{\"name\":\"o\",\"kind\":\"optimize\",\"responses\":[{\"name\":\"m\",\"output\":\"latitude\",\"stat\":\"mean\"}],"
      "\"variables\":[{\"name\":\"mass\",\"lo\":1400,\"hi\":1800,\"start\":1500}],"
      "\"goals\":[{\"name\":\"g\",\"response\":\"m\",\"target\":33.6}],\"priorities\":[\"g\"],"
      "\"noise\":[{\"name\":\"drag\",\"sigma\":0.01},{\"name\":\"drag\",\"sigma\":0.02}]}", TS_EINVAL,
      "noise factor drag is given twice (noise[0] and noise[1]); give each input once" },
    /* a triangular mode left out defaults to the nominal value: say so */
    { MC_HEAD "\"factors\":[{\"name\":\"drag\",\"dist\":\"triangular\",\"lo\":0.9,\"hi\":1.1}],"
              "\"design\":{\"samples\":3}}", TS_EINVAL,
      "factors[0].mode is missing, and its default, the input's nominal value 0.6679, lies outside "
      "[lo, hi] = [0.9, 1.1]; give mode" },
    /* names: the limit is in bytes, and control characters would reach
     * the terminal of whoever lists the studies */
    { "{\"name\":\"a\\nb\\u001b[31m\",\"kind\":\"single\"}", TS_EINVAL,
      "name holds a control character (byte 1 is 0x0a): give a name of printable characters" },
    { "{\"name\":\"" "\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9"
      "\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9"
      "\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9"
      "\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9"
      "\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9"
      "\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9"
      "\u00e9\u00e9\u00e9\u00e9\",\"kind\":\"single\"}", TS_EINVAL,
      "name must be 1 to 127 bytes (got 128; a letter outside ASCII takes 2 to 4 bytes in UTF-8)" },
    /* description is free text: a number, object or array there was kept
     * without a word */
    { "{\"name\":\"t\",\"kind\":\"single\",\"description\":5}", TS_EINVAL,
      "description must be a string (free text about the study, e.g. \"description\": "
      "\"Sec. 4.2, 1000 samples\"), not a number" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"description\":{\"text\":\"x\"},\"groups\":[{\"name\":\"a\","
      "\"base\":{\"name\":\"x\",\"kind\":\"mc\",\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
      "\"design\":{\"samples\":3}},\"repeat\":{\"seeds\":[1]}}]}", TS_EINVAL,
      "description must be a string (free text about the study" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"base\":{\"name\":\"x\",\"kind\":\"mc\","
      "\"description\":true,\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
      "\"design\":{\"samples\":3}},\"repeat\":{\"seeds\":[1]}}]}", TS_EINVAL,
      "groups[0].repeat.seeds[0]: description must be a string (free text about the study, e.g. "
      "\"description\": \"Sec. 4.2, 1000 samples\"), not true or false" },
    { "{\"name\":\"e\",\"kind\":\"explore\",\"description\":[\"a\",\"b\"],"
      "\"factors\":[{\"name\":\"mass\",\"lo\":1400,\"hi\":1800}],"
      "\"responses\":[{\"name\":\"m\",\"output\":\"latitude\",\"stat\":\"mean\"}]}", TS_EINVAL,
      "), not an array" },
    { "{\"name\":\"t\",\"kind\":\"single\",\"description\":null}", TS_EINVAL, "), not null" },
    /* the name is a string too */
    { "{\"name\":7,\"kind\":\"single\"}", TS_EINVAL, "name must be a string" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":3,\"studies\":[]}]}", TS_EINVAL,
      "groups[0].name must be a non-empty string" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"base\":{\"name\":{},\"kind\":\"mc\"},"
      "\"repeat\":{\"seeds\":[1]}}]}", TS_EINVAL, "groups[0].base.name must be a string" },
    /* quasi-random points take no seed: a seed would change nothing */
    { "{\"name\":\"t\",\"kind\":\"qmc\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1}],"
      "\"design\":{\"samples\":10,\"seed\":5}}", TS_EINVAL,
      "design.seed: sobol points are a fixed sequence that takes no seed" },
    { "{\"name\":\"t\",\"kind\":\"sobol\",\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1}],"
      "\"design\":{\"samples\":10,\"seed\":5,\"points\":\"halton\"}}", TS_EINVAL,
      "design.seed: halton points are a fixed sequence that takes no seed" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"base\":{\"name\":\"x\",\"kind\":\"qmc\","
      "\"model\":\"sumsq6\",\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"samples\":10}},"
      "\"repeat\":{\"seeds\":[1,2]}}]}", TS_EINVAL,
      "groups[0].repeat.seeds[0]: design.seed: sobol points are a fixed sequence" },
    /* a campaign's compare and repeat objects refuse a misspelt field */
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"studies\":[{\"name\":\"x\",\"kind\":\"single\"}]}],"
      "\"compare\":{\"response\":\"latitude\",\"groups\":[\"a\",\"b\"],\"statistc\":\"mean\"}}", TS_EINVAL,
      "compare.statistc: unknown field (known fields: test, statistic, response, groups)" },
    { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"base\":{\"name\":\"x\",\"kind\":\"mc\"},"
      "\"repeat\":{\"seed\":[1,2]}}]}", TS_EINVAL,
      "groups[0].repeat.seed: unknown field (known fields: seeds, rotations)" },
};

static void bad_specs_are_refused_with_the_field_and_the_fix(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof s_bads / sizeof s_bads[0]; i++) {
        study_t *s = (study_t *)1;
        char err[TS_ERRLEN] = "";
        int rc = study_parse(s_bads[i].spec, strlen(s_bads[i].spec), NULL, &s, err, sizeof err);
        if (rc != s_bads[i].code || !strstr(err, s_bads[i].msg))
            fail_msg("case %zu: got %d '%s', want %d '%s'", i, rc, err, s_bads[i].code, s_bads[i].msg);
        assert_null(s);
    }
}

/* cJSON keeps C strings: a \u0000 escape (or a raw 0 byte) would cut the
 * string there and the rest would vanish without a word. Every string of
 * a spec, and every key, is checked; an escaped backslash before u0000 is
 * text, not a NUL. */
static void nul_characters_are_refused_naming_the_string(void **state)
{
    (void)state;
    static const s_bad nuls[] = {
        { "{\"name\":\"ab\\u0000cd\",\"kind\":\"single\"}", TS_EINVAL,
          "name holds \\u0000 (a NUL character, byte 11), which tsimoa cannot keep; remove it" },
        { "{\"name\":\"t\",\"kind\":\"single\",\"model\":\"sumsq6\\u0000x\"}", TS_EINVAL,
          "model holds \\u0000 (a NUL character" },
        { "{\"name\":\"t\",\"kind\":\"single\",\"description\":\"a\\\\\\u0000\"}", TS_EINVAL,
          "description holds \\u0000" },
        { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1},"
                  "{\"name\":\"dr\\u0000ag\",\"dist\":\"uniform\",\"tolerance\":1}],\"design\":{\"samples\":3}}",
          TS_EINVAL, "factors[1].name holds \\u0000" },
        { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
                  "\"responses\":[\"latitude\",\"long\\u0000itude\"],\"design\":{\"samples\":3}}",
          TS_EINVAL, "responses[1] holds \\u0000" },
        { "{\"name\":\"t\",\"kind\":\"single\",\"x-\\u0000\":1}", TS_EINVAL,
          "a key of the top level holds \\u0000" },
        { MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1,\"comment\\u0000x\":\"\"}],"
                  "\"design\":{\"samples\":3}}", TS_EINVAL, "a key of factors[0] holds \\u0000" },
        { "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"base\":{\"name\":\"x\",\"kind\":\"mc\","
          "\"factors\":[{\"name\":\"mass\\u0000\",\"dist\":\"uniform\",\"tolerance\":1}],\"design\":{\"samples\":3}},"
          "\"repeat\":{\"seeds\":[1]}}]}", TS_EINVAL, "groups[0].base.factors[0].name holds \\u0000" },
        { "{\"name\":\"e\",\"kind\":\"explore\",\"factors\":[{\"name\":\"mass\",\"lo\":1400,\"hi\":1800}],"
          "\"responses\":[{\"name\":\"m\\u0000\",\"output\":\"latitude\",\"stat\":\"mean\"}]}", TS_EINVAL,
          "responses[0].name holds \\u0000" },
    };
    for (size_t i = 0; i < sizeof nuls / sizeof nuls[0]; i++) {
        study_t *s = (study_t *)1;
        char err[TS_ERRLEN] = "";
        int rc = study_parse(nuls[i].spec, strlen(nuls[i].spec), NULL, &s, err, sizeof err);
        if (rc != nuls[i].code || !strstr(err, nuls[i].msg))
            fail_msg("case %zu: got %d '%s', want %d '%s'", i, rc, err, nuls[i].code, nuls[i].msg);
        assert_null(s);
    }
    {
        /* a raw 0 byte, inside a string or between tokens */
        static const char raw[] = "{\"name\":\"ab\0cd\",\"kind\":\"single\"}";
        static const char gap[] = "{\"name\":\"abcd\",\0\"kind\":\"single\"}";
        study_t *s = (study_t *)1;
        char err[TS_ERRLEN] = "";
        assert_int_equal(study_parse(raw, sizeof raw - 1, NULL, &s, err, sizeof err), TS_EINVAL);
        assert_non_null(strstr(err, "name holds a raw 0 byte (a NUL character, byte 11)"));
        assert_null(s);
        assert_int_equal(study_parse(gap, sizeof gap - 1, NULL, &s, err, sizeof err), TS_EINVAL);
        assert_non_null(strstr(err, "the JSON text holds a NUL byte (byte 15)"));
        assert_null(s);
    }
    {
        /* \\u0000 is a backslash then "u0000": kept as written */
        study_t *s = s_parse_ok("{\"name\":\"ab\\\\u0000cd\",\"kind\":\"single\",\"model\":\"sumsq6\","
                                "\"description\":\"\\\\\\\\u0000 \\\\\\\"u0000\"}");
        assert_string_equal(study_name(s), "ab\\u0000cd");
        study_destroy(&s);
    }
}

static void the_row_limit_is_the_callers(void **state)
{
    (void)state;
    const char *spec = MC_HEAD "\"factors\":[{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance\":1}],"
                               "\"design\":{\"samples\":101}}";
    study_limits lim;
    study_t *s = NULL;
    char err[TS_ERRLEN];
    study_limits_default(&lim);
    assert_int_equal(lim.max_rows, 10000000ULL);
    lim.max_rows = 100;
    assert_int_equal(study_parse(spec, strlen(spec), &lim, &s, err, sizeof err), TS_ELIMIT);
    assert_non_null(strstr(err, "the study has 101 rows, more than the limit 100"));
    lim.max_rows = 101;
    assert_int_equal(study_parse(spec, strlen(spec), &lim, &s, err, sizeof err), TS_OK);
    assert_int_equal(study_nrows(s), 101);
    study_destroy(&s);
}

static void sec43_has_the_data_file_column_map(void **state)
{
    (void)state;
    static const char *const names[9] = { "density", "mass", "drag", "velocity", "flight_path",
                                          "altitude", "latitude", "azimuth", "longitude" };
    study_t *s = s_load("sec43_anova.json");
    const study_design *d = study_get_design(s);
    const study_analysis *a = study_get_analysis(s);
    assert_int_equal(study_get_kind(s), STUDY_OA);
    assert_string_equal(d->array, "L27");
    assert_int_equal(d->nfactors, 9);
    for (int f = 0; f < 9; f++) {
        assert_string_equal(d->factors[f].name, names[f]);
        assert_int_equal(d->factors[f].column, f);
        assert_int_equal(d->col_factor[f], f);
    }
    for (int c = 9; c < 13; c++)
        assert_int_equal(d->col_factor[c], -1);
    assert_true(a->anova);
    assert_string_equal(a->anova_response, "latitude");
    assert_int_equal(a->npool, 2);
    assert_string_equal(a->pool[0], "azimuth");
    study_destroy(&s);
}

static void cartesian_frame_takes_means_from_the_spherical_state(void **state)
{
    (void)state;
    study_t *s = s_load("sec41_oa1.json");
    const double *nom = study_nominal(s);
    double p[3], v[3];
    flight_initial_state(nom, p, v);
    assert_int_equal(study_get_frame(s), STUDY_FRAME_CARTESIAN);
    for (int i = 0; i < 3; i++) {
        assert_near(nom[FL_POS_X + i], p[i], 1e-6);
        assert_near(nom[FL_VEL_X + i], v[i], 1e-9);
    }
    /* Table 4.2's means after the transformation */
    assert_near(nom[FL_POS_X] / 1000, -1360.4, 0.05);
    assert_near(nom[FL_POS_Y] / 1000, -4548.8, 0.05);
    assert_near(nom[FL_POS_Z] / 1000, 4427.5, 0.05);
    /* the report printed single-precision values to 0.1 */
    assert_near(nom[FL_VEL_X], -1559.1, 0.1);
    assert_near(nom[FL_VEL_Y], -5213.2, 0.1);
    assert_near(nom[FL_VEL_Z], -7168.8, 0.1);
    study_destroy(&s);
}

static void the_spec_text_is_kept(void **state)
{
    (void)state;
    const char *spec = "{\"name\":\"keep\",\"kind\":\"single\",\"model\":\"sumsq6\"}  \n";
    study_t *s = s_parse_ok(spec);
    size_t len;
    assert_string_equal(study_spec_text(s, &len), spec);
    assert_int_equal(len, strlen(spec));
    assert_string_equal(study_spec_canonical(s), "{\"name\":\"keep\",\"kind\":\"single\",\"model\":\"sumsq6\"}");
    assert_string_equal(study_name(s), "keep");
    assert_int_equal(study_nresponses(s), 1);
    assert_string_equal(study_response(s, 0), "f");
    study_destroy(&s);
}

static void sec42_campaign_has_ten_seeds_ten_rotations_and_a_welch_test(void **state)
{
    (void)state;
    study_t *s = s_load("sec42_compare.json");
    const study_compare *c = study_get_compare(s);
    assert_int_equal(study_get_kind(s), STUDY_CAMPAIGN);
    assert_int_equal(study_nrows(s), 0);
    assert_int_equal(study_nchildren(s), 20);
    assert_non_null(c);
    assert_string_equal(c->test, "welch");
    assert_string_equal(c->statistic, "sigma");
    assert_string_equal(c->group_a, "mc");
    assert_string_equal(c->group_b, "oa");
    for (size_t i = 0; i < 20; i++) {
        char *txt = NULL;
        study_t *ch = NULL;
        assert_int_equal(study_child_spec(s, i, &txt, NULL, 0), TS_OK);
        assert_int_equal(study_parse(txt, strlen(txt), NULL, &ch, NULL, 0), TS_OK);
        if (i < 10) {
            assert_string_equal(study_child_group(s, i), "mc");
            assert_int_equal(study_get_design(ch)->seed, i + 1);
            assert_int_equal(study_nrows(ch), 1000);
        } else {
            assert_string_equal(study_child_group(s, i), "oa");
            assert_int_equal(study_get_design(ch)->rotation, (int)i - 9);
            assert_int_equal(study_nrows(ch), 27);
        }
        study_destroy(&ch);
        free(txt);
    }
    {
        char *txt = NULL;
        char err[TS_ERRLEN];
        assert_int_equal(study_child_spec(s, 20, &txt, err, sizeof err), TS_EINVAL);
        assert_null(txt);
    }
    study_destroy(&s);
}

/* comment and x- keys are free in a campaign's groups, repeats and compare too */
static void campaign_objects_take_notes(void **state)
{
    const char *spec =
        "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[{\"name\":\"a\",\"comment\":\"ten seeds\","
        "\"x-owner\":{\"who\":1},\"base\":{\"name\":\"x\",\"kind\":\"mc\",\"factors\":[{\"name\":\"mass\","
        "\"dist\":\"uniform\",\"tolerance\":1}],\"design\":{\"samples\":3}},\"repeat\":{\"seeds\":[1,2],"
        "\"comment\":\"two\"}},{\"name\":\"b\",\"x-n\":2,\"studies\":[{\"name\":\"y\",\"kind\":\"single\"}]}],"
        "\"compare\":{\"response\":\"latitude\",\"groups\":[\"a\",\"b\"],\"comment\":\"sigma\"}}";
    study_t *s = NULL;
    char err[TS_ERRLEN] = "";
    (void)state;
    if (study_parse(spec, strlen(spec), NULL, &s, err, sizeof err) != TS_OK)
        fail_msg("%s", err);
    assert_int_equal(study_nchildren(s), 3);
    assert_non_null(study_get_compare(s));
    study_destroy(&s);
}

static void robust_verification_runs_are_oa_studies_at_the_point(void **state)
{
    (void)state;
    study_t *s = s_load("sec44_robust.json");
    const study_analysis *a = study_get_analysis(s);
    char *txt = NULL;
    study_t *v = NULL;
    int lv[3] = { 1, 1, 3 };
    const char *names[1] = { "latitude" };
    double vals[1] = { 43.78 };
    assert_int_equal(study_nrows(s), 243);
    assert_int_equal(study_n_inner(s), 9);
    assert_int_equal(study_n_outer(s), 27);
    assert_int_equal(a->nverify, 3);
    assert_int_equal(a->nsn, 3);
    assert_near(a->sn[1].target, 33.5, 0);
    assert_string_equal(a->adjust_factor, "latitude");
    assert_int_equal(study_verify_spec(s, 0, &txt, NULL, 0), TS_OK);
    assert_int_equal(study_parse(txt, strlen(txt), NULL, &v, NULL, 0), TS_OK);
    assert_int_equal(study_get_kind(v), STUDY_OA);
    assert_int_equal(study_nrows(v), 27);
    assert_near(study_nominal(v)[FL_MASS], 1660, 0);       /* A3 */
    assert_near(study_nominal(v)[FL_VELOCITY], 9846.5, 0); /* B1 */
    assert_near(study_nominal(v)[FL_FLIGHT_PATH], -5.98, 0); /* C3 */
    assert_near(study_nominal(v)[FL_LATITUDE], 43.967, 0);
    /* the mass dispersion follows the point: 5 % of 1660 */
    assert_near(study_get_design(v)->factors[1].spread, 83.0, 1e-9);
    study_destroy(&v);
    free(txt);
    assert_int_equal(study_robust_point_spec(s, lv, 1, names, vals, &txt, NULL, 0), TS_OK);
    assert_int_equal(study_parse(txt, strlen(txt), NULL, &v, NULL, 0), TS_OK);
    assert_near(study_nominal(v)[FL_MASS], 1460, 0);
    assert_near(study_nominal(v)[FL_LATITUDE], 43.78, 0);
    study_destroy(&v);
    free(txt);
    study_destroy(&s);
}

/* n copies of the UTF-8 character ch, after head */
static void s_repeat(char *dst, size_t cap, const char *head, const char *ch, int n)
{
    snprintf(dst, cap, "%s", head);
    for (int i = 0; i < n; i++)
        snprintf(dst + strlen(dst), cap - strlen(dst), "%s", ch);
}

/* The name of a child study and its parent's name cut to 100 bytes: the cut
 * must not split a character (an invalid UTF-8 name would reach every
 * listing and every JSON reply). */
static void s_child_name_is(const char *text, const char *want)
{
    study_t *c = s_parse_ok(text);
    assert_string_equal(study_name(c), want);
    study_destroy(&c);
}

static void child_names_are_cut_at_a_character_boundary(void **state)
{
    (void)state;
    /* base names of 122, 121 and 101 bytes, each cut at byte 100 inside a
     * 4-, 3- and 2-byte character */
    static const struct { const char *head, *ch; int n, keep; } g[] = {
        { "ab", "\U0001F600", 30, 24 }, { "a", "\u20ac", 40, 33 }, { "a", "\u00e9", 50, 49 },
    };
    char spec[4096], name[160], want[160];
    study_t *s;
    snprintf(spec, sizeof spec, "{\"name\":\"c\",\"kind\":\"campaign\",\"groups\":[");
    for (int k = 0; k < 3; k++) {
        s_repeat(name, sizeof name, g[k].head, g[k].ch, g[k].n);
        snprintf(spec + strlen(spec), sizeof spec - strlen(spec),
                 "%s{\"name\":\"g%d\",\"base\":{\"name\":\"%s\",\"kind\":\"mc\",\"model\":\"sumsq6\","
                 "\"factors\":[{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"samples\":3}},"
                 "\"repeat\":{\"seeds\":[7]}}", k ? "," : "", k, name);
    }
    snprintf(spec + strlen(spec), sizeof spec - strlen(spec), "]}");
    s = s_parse_ok(spec);
    assert_int_equal(study_nchildren(s), 3);
    for (size_t k = 0; k < 3; k++) {
        char *txt = NULL;
        s_repeat(want, sizeof want, g[k].head, g[k].ch, g[k].keep);
        snprintf(want + strlen(want), sizeof want - strlen(want), "-seed7");
        assert_int_equal(study_child_spec(s, k, &txt, NULL, 0), TS_OK);
        s_child_name_is(txt, want);
        free(txt);
    }
    study_destroy(&s);
    {
        /* a robust study's verification run: 40 euro signs, 120 bytes, cut
         * inside the 34th */
        size_t len = 0;
        char *text = s_slurp("conf/studies/sec44_robust.json", &len), *at, *buf, *txt = NULL;
        assert_non_null(text);
        at = strstr(text, "\"sec44-robust\"");
        assert_non_null(at);
        s_repeat(name, sizeof name, "", "\u20ac", 40);
        buf = malloc(len + sizeof name);
        snprintf(buf, len + sizeof name, "%.*s\"%s\"%s", (int)(at - text), text, name,
                 at + strlen("\"sec44-robust\""));
        s = s_parse_ok(buf);
        assert_int_equal(study_verify_spec(s, 0, &txt, NULL, 0), TS_OK);
        s_repeat(want, sizeof want, "", "\u20ac", 33);
        snprintf(want + strlen(want), sizeof want - strlen(want), "-verify1");
        s_child_name_is(txt, want);
        free(txt);
        study_destroy(&s);
        free(buf);
        free(text);
    }
}

static void automatic_array_choice_and_rotation(void **state)
{
    (void)state;
    study_t *s = s_parse_ok("{\"name\":\"a\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":["
                            "{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1,\"nlevels\":2},"
                            "{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":1},"
                            "{\"name\":\"x3\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"array\":\"auto\"}}");
    const study_design *d = study_get_design(s);
    assert_string_equal(d->array, "L18");
    assert_int_equal(d->factors[0].column, 0);  /* the only 2-level column */
    assert_int_equal(d->factors[1].column, 6);  /* the last two 3-level columns */
    assert_int_equal(d->factors[2].column, 7);
    assert_near(d->factors[0].levels[0], -1.0, 1e-15);
    study_destroy(&s);
    s = s_parse_ok("{\"name\":\"r\",\"kind\":\"oa\",\"model\":\"sumsq6\",\"factors\":["
                   "{\"name\":\"x1\",\"dist\":\"normal\",\"sigma\":1},"
                   "{\"name\":\"x2\",\"dist\":\"normal\",\"sigma\":1}],\"design\":{\"array\":\"L9\",\"rotation\":2}}");
    d = study_get_design(s);
    assert_int_equal(d->factors[0].column, 3); /* default 3,4 (1-based), shifted by one: 4, 1 */
    assert_int_equal(d->factors[1].column, 0);
    assert_int_equal(d->col_factor[1], -1);
    study_destroy(&s);
}

/* Every prefix and many one-byte corruptions of real specs are refused
 * or accepted cleanly: never a crash (run under SAN=1 too). */
static void truncated_and_corrupted_specs_never_crash(void **state)
{
    (void)state;
    static const char *const files[] = { "conf/studies/sec44_robust.json", "conf/studies/sec42_compare.json" };
    static const char junk[] = "{}[]\",:0-1e9 x\\";
    for (size_t k = 0; k < 2; k++) {
        size_t len = 0;
        char *text = s_slurp(files[k], &len);
        char err[TS_ERRLEN];
        unsigned seed = 1;
        assert_non_null(text);
        for (size_t n = 0; n < len; n += (k ? 7 : 1)) {
            study_t *s = NULL;
            int rc = study_parse(text, n, NULL, &s, err, sizeof err);
            assert_true(rc != TS_OK || s != NULL);
            study_destroy(&s);
        }
        for (int t = 0; t < 500; t++) {
            char *c = malloc(len);
            study_t *s = NULL;
            memcpy(c, text, len);
            seed = seed * 1103515245u + 12345u;
            c[(seed >> 8) % len] = junk[(seed >> 20) % (sizeof junk - 1)];
            if (study_parse(c, len, NULL, &s, err, sizeof err) == TS_OK && study_nrows(s) > 0) {
                double *row = malloc(sizeof(double) * study_model(s)->nparams);
                assert_int_equal(study_rows(s, study_nrows(s) - 1, 1, row, err, sizeof err), TS_OK);
                free(row);
            }
            study_destroy(&s);
            free(c);
        }
        free(text);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_conf_study_parses),
        cmocka_unit_test(bad_specs_are_refused_with_the_field_and_the_fix),
        cmocka_unit_test(nul_characters_are_refused_naming_the_string),
        cmocka_unit_test(the_row_limit_is_the_callers),
        cmocka_unit_test(sec43_has_the_data_file_column_map),
        cmocka_unit_test(cartesian_frame_takes_means_from_the_spherical_state),
        cmocka_unit_test(the_spec_text_is_kept),
        cmocka_unit_test(sec42_campaign_has_ten_seeds_ten_rotations_and_a_welch_test),
        cmocka_unit_test(campaign_objects_take_notes),
        cmocka_unit_test(robust_verification_runs_are_oa_studies_at_the_point),
        cmocka_unit_test(child_names_are_cut_at_a_character_boundary),
        cmocka_unit_test(automatic_array_choice_and_rotation),
        cmocka_unit_test(truncated_and_corrupted_specs_never_crash),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
