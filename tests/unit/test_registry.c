/* test_registry.c - the model path and its manifests (model/registry.h,
 * model/manifest.c): models found and left out with a message naming the
 * file and the fix, digests, the manifest written back, bounds applied.
 * The "lines" protocol's own tests are in test_run_lines.c. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "model/model.h"
#include "model/registry.h"
#include "model/runner.h"
#include "tests/unit/model_dir.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static void bad_manifests_are_left_out_with_the_file_and_the_fix(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    s_write("syntax.json", "{ \"name\": \"syntax\",\n  \"inputs\": [ }\n");
    s_write("misnamed.json", "{ \"name\": \"other\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                             " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"lines\","
                             " \"command\": [\"awk\", \"1\"]} }");
    s_write("lifesat.json", "{ \"name\": \"lifesat\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                            " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"lines\","
                            " \"command\": [\"awk\", \"1\"]} }");
    s_write("proto.json", "{ \"name\": \"proto\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                          " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"telepathy\"} }");
    s_write("nocmd.json", "{ \"name\": \"nocmd\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                          " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"lines\","
                          " \"command\": [\"./missing.py\"]} }");
    s_write("nopath.json", "{ \"name\": \"nopath\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                           " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"lines\","
                           " \"command\": [\"no-such-program-tsimoa\"]} }");
    s_write("field.json", "{ \"name\": \"field\", \"inputs\": [{\"name\": \"x\", \"default\": 0, "
                          "\"mn\": 1}], \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": "
                          "\"lines\", \"command\": [\"awk\", \"1\"]} }");
    s_write("bounds.json", "{ \"name\": \"bounds\", \"inputs\": [{\"name\": \"x\", \"default\": 5, "
                           "\"min\": 0, \"max\": 1}], \"outputs\": [{\"name\": \"y\"}], \"run\": "
                           "{\"protocol\": \"lines\", \"command\": [\"awk\", \"1\"]} }");
    s_write("nolib.json", "{ \"name\": \"nolib\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                          " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"plugin\","
                          " \"library\": \"libnone.so\"} }");
    s_write("column.json", "{ \"name\": \"column\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                           " \"outputs\": [{\"name\": \"y\"}, {\"name\": \"status\"}], \"run\": "
                           "{\"protocol\": \"lines\", \"command\": [\"awk\", \"1\"]} }");
    /* names that differ only in case are one column in SQL (export --sqlite) */
    s_write("incase.json", "{ \"name\": \"incase\", \"inputs\": [{\"name\": \"x\", \"default\": 0},"
                           " {\"name\": \"X\", \"default\": 0}], \"outputs\": [{\"name\": \"y\"}],"
                           " \"run\": {\"protocol\": \"lines\", \"command\": [\"awk\", \"1\"]} }");
    s_write("outcase.json", "{ \"name\": \"outcase\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                            " \"outputs\": [{\"name\": \"dv\"}, {\"name\": \"DV\"}], \"run\": "
                            "{\"protocol\": \"lines\", \"command\": [\"awk\", \"1\"]} }");
    s_write("rowcase.json", "{ \"name\": \"rowcase\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                            " \"outputs\": [{\"name\": \"Row\"}], \"run\": "
                            "{\"protocol\": \"lines\", \"command\": [\"awk\", \"1\"]} }");
    /* statuses tsimoa stores for failed rows ("lost", "invalid_output"),
     * and "ok" - what exports write for the normal outcome - as another
     * outcome: a failed row would be counted as flown, two outcomes would
     * print as one */
    s_write("stlost.json", "{ \"name\": \"stlost\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                           " \"outputs\": [{\"name\": \"y\"}], \"statuses\": [\"good\", \"lost\"],"
                           " \"run\": {\"protocol\": \"lines\", \"command\": [\"awk\", \"1\"]} }");
    s_write("stinv.json", "{ \"name\": \"stinv\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                          " \"outputs\": [{\"name\": \"y\"}], \"statuses\": [\"ok\", \"invalid_output\"],"
                          " \"run\": {\"protocol\": \"lines\", \"command\": [\"awk\", \"1\"]} }");
    s_write("stok.json", "{ \"name\": \"stok\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                         " \"outputs\": [{\"name\": \"y\"}], \"statuses\": [\"landed\", \"ok\"],"
                         " \"run\": {\"protocol\": \"lines\", \"command\": [\"awk\", \"1\"]} }");
    s_write("stokfirst.json", "{ \"name\": \"stokfirst\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                              " \"outputs\": [{\"name\": \"y\"}], \"statuses\": [\"ok\", \"OK_2\"],"
                              " \"run\": {\"protocol\": \"lines\", \"command\": [\"awk\", \"1\"]} }");
    /* a \u0000 in a name would cut it there ("y\u0000z" read as "y") */
    s_write("nul.json", "{ \"name\": \"nul\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                        " \"outputs\": [{\"name\": \"y\\u0000z\"}], \"run\": {\"protocol\": \"lines\","
                        " \"command\": [\"awk\", \"1\"]} }");
    s_lines("good", "{\"name\": \"s\"}", "repr(a + b)", "");
    char path[512];
    snprintf(path, sizeof path, "%s/adir.json", s_dir);
    assert_int_equal(mkdir(path, 0700), 0);
    snprintf(path, sizeof path, "%s/afifo.json", s_dir);
    assert_int_equal(mkfifo(path, 0600), 0);
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    assert_non_null(model_find("good"));
    assert_null(model_find("syntax"));
    assert_true(s_problem_has("syntax.json:2:", "JSON syntax error"));
    assert_true(s_problem_has("misnamed.json", "rename the file to other.json"));
    assert_null(model_find("incase"));
    assert_true(s_problem_has("incase.json: inputs[1]: input 'X' differs from inputs[0] 'x' only "
                              "in case", "rename one"));
    assert_null(model_find("outcase"));
    assert_true(s_problem_has("outcase.json: outputs[1]: output 'DV' differs from outputs[0] 'dv'",
                              "export --sqlite"));
    assert_null(model_find("rowcase"));
    assert_true(s_problem_has("rowcase.json: outputs[0]: output name 'Row' is taken by a column",
                              "rename the output"));
    assert_null(model_find("stlost"));
    assert_true(s_problem_has("stlost.json: statuses[1]: 'lost' is reserved for rows that fail",
                              "use another name"));
    assert_null(model_find("stinv"));
    assert_true(s_problem_has("stinv.json: statuses[1]: 'invalid_output' is reserved",
                              "use another name"));
    assert_null(model_find("stok"));
    assert_true(s_problem_has("stok.json: statuses[1]: 'ok' is what results and exports write "
                              "for the normal outcome (statuses[0], 'landed')",
                              "put \"ok\" first"));
    assert_non_null(model_find("stokfirst"));
    assert_null(model_find("nul"));
    assert_true(s_problem_has("nul.json: outputs[0].name holds \\u0000 (a NUL character, byte",
                              "remove it"));
    /* a directory or a FIFO named NAME.json: left out, named as such (a
     * directory read as "read error", a FIFO blocked the load for good) */
    assert_true(s_problem_has("/adir.json: a directory, not a manifest: remove or rename it",
                              "must be a file"));
    assert_false(s_problem_has("adir.json", "read error"));
    assert_true(s_problem_has("/afifo.json: not a regular file (a FIFO, socket or device), "
                              "not a manifest: remove or rename it", NULL));
    assert_true(s_problem_has("lifesat.json", "duplicate model name 'lifesat': built-in"));
    assert_true(s_problem_has("proto.json", "unknown protocol 'telepathy' (known: lines, plugin"));
    assert_true(s_problem_has("nocmd.json", "missing.py does not exist"));
    assert_true(s_problem_has("nopath.json", "'no-such-program-tsimoa' is not found on $PATH"));
    assert_true(s_problem_has("field.json", "inputs[0]: unknown field 'mn'"));
    assert_true(s_problem_has("bounds.json", "default 5 is outside [0, 1]"));
    assert_true(s_problem_has("nolib.json", "libnone.so does not exist: build the library"));
    assert_true(s_problem_has("column.json", "outputs[1]: output name 'status' is taken by a "
                                             "column of every study's results"));
    assert_int_equal(model_registry_nproblems(), 19);
    /* the built-ins are still there, first */
    assert_string_equal(model_at(0)->name, "lifesat");
    assert_int_equal(model_count(), 5); /* three built-ins, good and stokfirst */
}

static void output_ranges_are_read_checked_and_written_back(void **state)
{
    (void)state;
    char err[TS_ERRLEN], why[256];
    s_lines("ranged", "{\"name\": \"p\", \"unit\": \"m\", \"range\": [0, 1]}, {\"name\": \"q\"}",
            "repr(a) + ' ' + repr(b)", "");
    s_write("badrange.json", "{ \"name\": \"badrange\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                             " \"outputs\": [{\"name\": \"y\", \"range\": [1]}], \"run\": {\"protocol\":"
                             " \"lines\", \"command\": [\"awk\", \"1\"]} }");
    s_write("emptyrange.json", "{ \"name\": \"emptyrange\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                               " \"outputs\": [{\"name\": \"y\", \"range\": [2, 1]}], \"run\": {\"protocol\":"
                               " \"lines\", \"command\": [\"awk\", \"1\"]} }");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    assert_true(s_problem_has("badrange.json", "outputs[0]: 'range' must be [lo, hi], two finite numbers"));
    assert_true(s_problem_has("emptyrange.json", "'range' [2, 1] of output 'y' is empty"));
    const model_t *m = model_find("ranged");
    assert_non_null(m);
    assert_non_null(m->out_range);
    assert_true(m->out_range[0] == 0 && m->out_range[1] == 1);
    assert_true(m->out_range[2] == 0 && m->out_range[3] == 0);
    /* inside, at the ends: possible; outside, NaN: not, with the reason */
    assert_int_equal(model_output_invalid(m, 0, 0.5, why, sizeof why), 0);
    assert_int_equal(model_output_invalid(m, 0, 0, why, sizeof why), 0);
    assert_int_equal(model_output_invalid(m, 0, 1, why, sizeof why), 0);
    assert_int_equal(model_output_invalid(m, 0, 1.5, why, sizeof why), 1);
    assert_non_null(strstr(why, "output p is 1.5, outside the range [0, 1] m the model declares"));
    assert_int_equal(model_output_invalid(m, 0, -1e-300, why, sizeof why), 1);
    assert_int_equal(model_output_invalid(m, 1, NAN, why, sizeof why), 1);
    assert_non_null(strstr(why, "output q is nan although the model reported a normal flight"));
    /* no range: any finite value */
    assert_int_equal(model_output_invalid(m, 1, -1e300, why, sizeof why), 0);
    /* a whole row: an infinity is named first (the worker's part), then
     * the first other fault (the broker's) */
    double row[2] = { 1.5, INFINITY };
    assert_int_equal(model_outputs_invalid(m, row, 0, why, sizeof why), 1);
    assert_string_equal(why, "output q is inf although the model reported a normal flight");
    assert_int_equal(model_outputs_invalid(m, row, 1, why, sizeof why), 1);
    assert_string_equal(why, "output q is inf although the model reported a normal flight");
    row[1] = NAN;
    assert_int_equal(model_outputs_invalid(m, row, 0, why, sizeof why), 1);
    assert_non_null(strstr(why, "output p is 1.5, outside the range [0, 1] m"));
    assert_int_equal(model_outputs_invalid(m, row, 1, NULL, 0), 0);
    row[0] = 0.5;
    assert_int_equal(model_outputs_invalid(m, row, 0, why, sizeof why), 1);
    assert_string_equal(why, "output q is nan although the model reported a normal flight");
    row[1] = -1e300;
    assert_int_equal(model_outputs_invalid(m, row, 0, why, sizeof why), 0);
    /* written back with the manifest */
    cJSON *j = model_manifest_json(m);
    cJSON *r = cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(j, "outputs"), 0), "range");
    assert_true(cJSON_IsArray(r) && cJSON_GetArraySize(r) == 2);
    assert_true(cJSON_GetArrayItem(r, 1)->valuedouble == 1);
    assert_null(cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(j, "outputs"), 1), "range"));
    cJSON_Delete(j);
}

static void a_second_directory_duplicate_is_a_problem_unless_identical(void **state)
{
    (void)state;
    char err[TS_ERRLEN], sub[300], path[1024];
    s_lines("dup", "{\"name\": \"s\"}", "repr(a)", "");
    snprintf(sub, sizeof sub, "%s/second", s_dir);
    mkdir(sub, 0755);
    snprintf(path, sizeof path, "%s:%s:%s/none", s_dir, sub, s_dir);
    {
        /* the same manifest in the second directory: the same model */
        char from[300], to[320], cmd[1200];
        snprintf(from, sizeof from, "%s/dup", s_dir);
        snprintf(to, sizeof to, "%s/", sub);
        snprintf(cmd, sizeof cmd, "cp '%s.json' '%s.py' '%s'", from, from, to);
        assert_int_equal(system(cmd), 0);
    }
    assert_int_equal(model_registry_load(path, err, sizeof err), TS_OK);
    assert_int_equal(model_registry_nproblems(), 0);
    assert_non_null(model_find("dup"));
    char dir2[300];
    snprintf(dir2, sizeof dir2, "%s/second", s_dir);
    /* a different one: a problem naming both files */
    {
        char text[] = "{ \"name\": \"dup\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                      " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"lines\","
                      " \"command\": [\"awk\", \"{print 2}\"]} }";
        char p2[400];
        snprintf(p2, sizeof p2, "%s/dup.json", dir2);
        FILE *f = fopen(p2, "w");
        fputs(text, f);
        fclose(f);
    }
    assert_int_equal(model_registry_load(path, err, sizeof err), TS_OK);
    assert_int_equal(model_registry_nproblems(), 1);
    assert_true(s_problem_has("second/dup.json: duplicate model name 'dup'", "/dup.json already defines it"));
    /* the first directory's model is the one loaded */
    assert_int_equal((int)model_find("dup")->nparams, 2);
}

static void digests_tell_versions_apart(void **state)
{
    (void)state;
    char err[TS_ERRLEN], d1[MODEL_DIGEST_HEX], d2[MODEL_DIGEST_HEX];
    s_write("prog.sh", "#!/bin/sh\nexec awk '{ print $1 }'\n");
    char p[400];
    snprintf(p, sizeof p, "%s/prog.sh", s_dir);
    chmod(p, 0755);
    s_write("dg.json", "{ \"name\": \"dg\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                       " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"lines\","
                       " \"command\": [\"./prog.sh\"]} }");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("dg");
    assert_non_null(m);
    assert_int_equal(strlen(model_digest(m)), 64);
    snprintf(d1, sizeof d1, "%s", model_digest(m));
    /* the program changes, the manifest does not: another digest */
    s_write("prog.sh", "#!/bin/sh\nexec awk '{ print $1 * 2 }'\n");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    snprintf(d2, sizeof d2, "%s", model_digest(model_find("dg")));
    assert_string_not_equal(d1, d2);
    /* built-ins have digests too, and the manifest says what they are */
    assert_int_equal(strlen(model_digest(model_find("lifesat"))), 64);
    assert_string_not_equal(model_digest(model_find("lifesat")), model_digest(model_find("sumsq6")));
    assert_string_equal(model_origin(model_find("sumsq6")), "built-in");
    assert_string_equal(model_protocol_name(model_find("dg")), "lines");
    cJSON *j = model_manifest_json(model_find("sumsq6"));
    char *t = cJSON_PrintUnformatted(j);
    assert_non_null(strstr(t, "\"name\":\"x6\""));
    assert_non_null(strstr(t, "\"protocol\":\"built-in\""));
    free(t);
    cJSON_Delete(j);
}

static void model_path_precedence(void **state)
{
    (void)state;
    unsetenv("TSIMOA_MODEL_PATH");
    assert_string_equal(model_path_choose(NULL, NULL), TSIMOA_MODEL_DIR);
    assert_string_equal(model_path_choose(NULL, ""), TSIMOA_MODEL_DIR);
    setenv("TSIMOA_MODEL_PATH", "/env", 1);
    assert_string_equal(model_path_choose(NULL, NULL), "/env");
    assert_string_equal(model_path_choose(NULL, "/conf"), "/conf");
    assert_string_equal(model_path_choose("/cli", "/conf"), "/cli");
    unsetenv("TSIMOA_MODEL_PATH");
    /* a directory that does not exist is skipped, and named (a typo in
     * --model-path); the installed one, which need not exist, is not */
    char err[TS_ERRLEN], path[1024];
    snprintf(path, sizeof path, "/nonexistent-tsimoa-a:%s::/nonexistent-tsimoa-b/", s_dir);
    assert_int_equal(model_registry_load(path, err, sizeof err), TS_OK);
    assert_int_equal(model_registry_nmissing(), 2);
    assert_string_equal(model_registry_missing(0), "/nonexistent-tsimoa-a");
    assert_string_equal(model_registry_missing(1), "/nonexistent-tsimoa-b");
    assert_null(model_registry_missing(2));
    model_registry_free();
    assert_int_equal(model_registry_nmissing(), 0);
}

static void check_applies_bounds(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    s_lines("chk", "{\"name\": \"s\"}", "repr(a)", "");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("chk");
    double in[2] = { 11, 0 };
    assert_int_equal(model_check(m, in, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "a must be within [-10, 10]"));
    in[0] = 3;
    in[1] = NAN;
    assert_int_equal(model_check(m, in, err, sizeof err), TS_EINVAL);
    in[1] = 1e300;
    assert_int_equal(model_check(m, in, err, sizeof err), TS_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(model_path_precedence),
        cmocka_unit_test_setup_teardown(bad_manifests_are_left_out_with_the_file_and_the_fix, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(output_ranges_are_read_checked_and_written_back, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(a_second_directory_duplicate_is_a_problem_unless_identical, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(digests_tell_versions_apart, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(check_applies_bounds, s_setup, s_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
