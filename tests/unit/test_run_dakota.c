/* test_run_dakota.c - protocol "dakota": shell drivers run once per row on
 * Dakota's files give what they compute, rows run up to the manifest's
 * concurrency at once, and every way a driver can go wrong (FAIL, no
 * results file, garbage, a wrong count, a non-zero exit, a signal, a
 * hang) fails that row alone with its reason and kept work directory; a
 * work directory that cannot be used is named in every row's reason.
 * The drivers are written by the test into a temporary directory. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/err.h"
#include "model/manifest.h"
#include "model/runner.h"

static char s_dir[64];

static void s_write(const char *name, const char *text, int exec)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", s_dir, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    assert_int_equal(fclose(f), 0);
    if (exec)
        chmod(path, 0755);
}

static model_t *s_model(const char *name, const char *json)
{
    char path[256], err[TS_ERRLEN] = "";
    model_t *m = NULL;
    snprintf(path, sizeof path, "%s.json", name);
    s_write(path, json, 0);
    snprintf(path, sizeof path, "%s/%s.json", s_dir, name);
    int rc = manifest_read(path, &m, err, sizeof err);
    if (rc != TS_OK)
        fprintf(stderr, "# %s\n", err);
    assert_int_equal(rc, TS_OK);
    return m;
}

static int s_rm(const char *p, const struct stat *st, int fl, struct FTW *f)
{
    (void)st, (void)fl, (void)f;
    return remove(p);
}

static int setup(void **state)
{
    (void)state;
    snprintf(s_dir, sizeof s_dir, "/tmp/test_run_dakota.XXXXXX");
    assert_non_null(mkdtemp(s_dir));
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    nftw(s_dir, s_rm, 16, FTW_DEPTH | FTW_PHYS);
    return 0;
}

/* Dakota's text_book function, as the shipped example computes it. */
static const char s_textbook[] =
    "#!/bin/sh\n"
    "# params.in results.out: Dakota's text_book test function\n"
    "awk 'NR == 1 { n = $1 } NR > 1 && NR <= n + 1 { v[$2] = $1 }\n"
    "     END { a = v[\"x1\"] - 1; b = v[\"x2\"] - 1\n"
    "           printf \"%.17g f\\n%.17g c1\\n%.17g c2\\n\", a*a*a*a + b*b*b*b,\n"
    "                  v[\"x1\"]*v[\"x1\"] - v[\"x2\"]/2, v[\"x2\"]*v[\"x2\"] - v[\"x1\"]/2 }' \"$1\" > \"$2\"\n";

static void textbook_rows_are_what_the_driver_computes(void **state)
{
    (void)state;
    s_write("text_book.sh", s_textbook, 1);
    model_t *m = s_model("tb",
        "{\"name\": \"tb\", \"inputs\": [{\"name\": \"x1\", \"default\": 0.5},"
        " {\"name\": \"x2\", \"default\": 0.5}],"
        " \"outputs\": [{\"name\": \"f\"}, {\"name\": \"c1\"}, {\"name\": \"c2\"}],"
        " \"run\": {\"protocol\": \"dakota\", \"command\": [\"./text_book.sh\"],"
        " \"workdir\": \"runs\", \"concurrency\": 3}}");
    enum { N = 7 };
    double in[N * 2], out[N * 3];
    int status[N];
    char reason[N * MODEL_REASON_MAX];
    for (int i = 0; i < N; i++) {
        in[2 * i] = 0.1 * i - 0.3 + 1.0 / 3.0;
        in[2 * i + 1] = 2.0 / 7.0 - 0.25 * i;
    }
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, N, in, out, status, reason, NULL);
    for (int i = 0; i < N; i++) {
        double x1 = in[2 * i], x2 = in[2 * i + 1], a = x1 - 1, b = x2 - 1;
        assert_int_equal(status[i], 0);
        assert_true(out[3 * i] == a * a * a * a + b * b * b * b);
        assert_true(out[3 * i + 1] == x1 * x1 - x2 / 2);
        assert_true(out[3 * i + 2] == x2 * x2 - x1 / 2);
    }
    /* a second batch goes on with the same runner; every work directory
     * of a row that succeeded is gone */
    model_runner_fly(r, 2, in, out, status, reason, NULL);
    assert_int_equal(status[1], 0);
    assert_int_equal(model_runner_starts(r), 1);
    char runs[128];
    snprintf(runs, sizeof runs, "%s/runs", s_dir);
    assert_int_equal(rmdir(runs), 0); /* empty */
    model_runner_free(r);
    manifest_free(m);
}

/* One driver, told by its input what to do wrong. */
static const char s_misbehave[] =
    "#!/bin/sh\n"
    "mode=$(awk '$2 == \"mode\" { print $1 + 0 }' \"$1\")\n"
    "x=$(awk '$2 == \"x\" { print $1 }' \"$1\")\n"
    "case $mode in\n"
    "0) awk -v x=\"$x\" 'BEGIN { printf \"%.17g y\\n\", 2 * x }' > \"$2\" ;;\n"
    "1) echo FAIL > \"$2\" ;;\n"
    "2) echo 'no results today' ;;\n"
    "3) echo 'Segmentation fault' > \"$2\" ;;\n"
    "4) echo 'bad input deck \342\234\223 caf\303\251' >&2; exit 3 ;;\n"
    "5) exec sleep 3600 ;;\n"
    "6) kill -9 $$ ;;\n"
    "7) printf '1\\n2\\n' > \"$2\" ;;\n"
    "esac\n";

static void each_misbehaviour_fails_its_row_alone(void **state)
{
    (void)state;
    s_write("misbehave.sh", s_misbehave, 1);
    model_t *m = s_model("mis",
        "{\"name\": \"mis\", \"inputs\": [{\"name\": \"mode\", \"default\": 0},"
        " {\"name\": \"x\", \"default\": 0}], \"outputs\": [{\"name\": \"y\"}],"
        " \"run\": {\"protocol\": \"dakota\", \"command\": [\"./misbehave.sh\"],"
        " \"workdir\": \"work\", \"concurrency\": 2, \"timeout_ms\": 5000}}");
    const int modes[] = { 0, 1, 0, 2, 3, 0, 4, 5, 6, 7, 0 };
    const char *want[] = { NULL,
                           "the driver reported a failed evaluation",
                           NULL,
                           "the driver wrote no results file; it said: no results today",
                           "results.out line 1: 'Segmentation' is not a number",
                           NULL,
                           "exited with status 3; it said: bad input deck \342\234\223 caf\303\251",
                           "ran past timeout_ms (5000 ms): killed",
                           "was killed by signal 9",
                           "results.out line 2: unexpected '2' after the 1 value expected",
                           NULL };
    enum { N = sizeof modes / sizeof modes[0] };
    double in[2 * N], out[N];
    int status[N];
    char reason[N * MODEL_REASON_MAX];
    for (int i = 0; i < N; i++)
        in[2 * i] = modes[i], in[2 * i + 1] = 0.1 * (i + 1);
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, N, in, out, status, reason, NULL);
    for (int i = 0; i < N; i++) {
        const char *why = reason + i * MODEL_REASON_MAX;
        if (!want[i]) {
            assert_int_equal(status[i], 0);
            assert_true(out[i] == 2 * in[2 * i + 1]);
            continue;
        }
        if (!strstr(why, want[i]))
            fprintf(stderr, "# row %d: %s\n", i, why);
        assert_int_equal(status[i], MODEL_FAILED);
        assert_true(isnan(out[i]));
        assert_non_null(strstr(why, want[i]));
        /* the kept work directory is named, and holds the files */
        const char *kept = strstr(why, "(work directory kept: ");
        assert_non_null(kept);
        char dir[256], path[300];
        snprintf(dir, sizeof dir, "%s", kept + strlen("(work directory kept: "));
        dir[strlen(dir) - 1] = '\0';
        snprintf(path, sizeof path, "%s/params.in", dir);
        assert_int_equal(access(path, R_OK), 0);
        snprintf(path, sizeof path, "%s/driver.log", dir);
        assert_int_equal(access(path, R_OK), 0);
    }
    assert_int_equal(model_runner_starts(r), 1);
    model_runner_free(r);
    manifest_free(m);
}

/* Four drivers that each wait until all four have started: they finish
 * only if they run at the same time (each gives up after 60 s). */
static const char s_rendezvous[] =
    "#!/bin/sh\n"
    "x=$(awk '$2 == \"x\" { print $1 + 0 }' \"$1\")\n"
    "touch \"$TSIMOA_MODEL_DIR/here.$x\"\n"
    "i=0\n"
    "while [ $(ls \"$TSIMOA_MODEL_DIR\" | grep -c '^here\\.') -lt 4 ]; do\n"
    "  i=$((i + 1)); [ $i -gt 1200 ] && { echo FAIL > \"$2\"; exit 0; }\n"
    "  sleep 0.05\n"
    "done\n"
    "echo \"$x\" > \"$2\"\n";

static void rows_run_up_to_the_concurrency_at_once(void **state)
{
    (void)state;
    s_write("rendezvous.sh", s_rendezvous, 1);
    model_t *m = s_model("rv",
        "{\"name\": \"rv\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
        " \"outputs\": [{\"name\": \"y\"}],"
        " \"run\": {\"protocol\": \"dakota\", \"command\": [\"./rendezvous.sh\"],"
        " \"workdir\": \"rv-runs\", \"concurrency\": 4}}");
    double in[4] = { 1, 2, 3, 4 }, out[4];
    int status[4];
    char reason[4 * MODEL_REASON_MAX];
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 4, in, out, status, reason, NULL);
    for (int i = 0; i < 4; i++) {
        assert_int_equal(status[i], 0);
        assert_true(out[i] == in[i]);
    }
    model_runner_free(r);
    manifest_free(m);
}

static void aprepro_and_kept_directories_on_request(void **state)
{
    (void)state;
    s_write("aprepro.sh",
            "#!/bin/sh\n"
            "awk '$2 == \"x\" { printf \"%.17g y\\n\", $4 * 3 }' \"$1\" > \"$2\"\n", 1);
    model_t *m = s_model("ap",
        "{\"name\": \"ap\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
        " \"outputs\": [{\"name\": \"y\"}],"
        " \"run\": {\"protocol\": \"dakota\", \"command\": [\"./aprepro.sh\"],"
        " \"parameters_format\": \"aprepro\", \"labeled\": true, \"keep_workdirs\": true,"
        " \"workdir\": \"ap-runs\", \"analysis_components\": [\"mesh1.exo\"]}}");
    double in[2] = { 0.1, 1e-300 }, out[2];
    int status[2];
    char reason[2 * MODEL_REASON_MAX];
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 2, in, out, status, reason, NULL);
    for (int i = 0; i < 2; i++) {
        assert_int_equal(status[i], 0);
        assert_true(out[i] == in[i] * 3);
    }
    model_runner_free(r);
    manifest_free(m);
    /* both directories stay, named for their eval_id */
    char cmd[256];
    snprintf(cmd, sizeof cmd, "test -f %s/ap-runs/ap.1.*/results.out && "
             "grep -q 'AC_1:aprepro.sh *= *\"mesh1.exo\"' %s/ap-runs/ap.2.*/params.in", s_dir, s_dir);
    assert_int_equal(system(cmd), 0);
}

static void bad_settings_name_the_field(void **state)
{
    (void)state;
    static const char *const bad[][2] = {
        { "\"conc\": 2", "unknown field 'conc'" },
        { "\"concurrency\": 0", "run.concurrency takes a whole number from 1 to 256" },
        { "\"digits\": 15", "run.digits" },
        { "\"parameters_format\": \"json\"", "run.parameters_format takes" },
        { "\"labeled\": 1", "run.labeled takes true or false" },
        { "\"analysis_components\": [\"a\\nb\"]", "run.analysis_components[0]" },
        { "\"workdir\": \"\"", "run.workdir takes a directory name" },
    };
    s_write("ok.sh", "#!/bin/sh\necho 1 > \"$2\"\n", 1);
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char json[512], path[256], err[TS_ERRLEN] = "";
        model_t *m = NULL;
        snprintf(json, sizeof json,
                 "{\"name\": \"bad\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                 " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"dakota\","
                 " \"command\": [\"./ok.sh\"], %s}}", bad[i][0]);
        s_write("bad.json", json, 0);
        snprintf(path, sizeof path, "%s/bad.json", s_dir);
        assert_int_equal(manifest_read(path, &m, err, sizeof err), TS_EINVAL);
        if (!strstr(err, bad[i][1]))
            fprintf(stderr, "# %s\n", err);
        assert_non_null(strstr(err, bad[i][1]));
        assert_null(m);
    }
}

/* Outputs are labels in results.out, and its reader takes a word that
 * starts with a digit or reads as a number for a value, "fail" for a
 * failed evaluation: such output names are refused when the manifest is
 * read, naming the output and the fix; a name that merely holds digits
 * or "fail" later is taken. */
static void outputs_that_cannot_be_labels_are_refused(void **state)
{
    (void)state;
    static const char *const bad[] = { "1e5", "0", "123abc", "inf", "NaN", "Infinity", "FAIL" };
    static const char *const good[] = { "y_1e5", "x0", "failure", "fail_rate", "info" };
    s_write("ok.sh", "#!/bin/sh\necho 1 > \"$2\"\n", 1);
    for (size_t i = 0; i < sizeof bad / sizeof bad[0] + sizeof good / sizeof good[0]; i++) {
        int isbad = i < sizeof bad / sizeof bad[0];
        const char *nm = isbad ? bad[i] : good[i - sizeof bad / sizeof bad[0]];
        char json[512], path[256], err[TS_ERRLEN] = "", want[200];
        model_t *m = NULL;
        snprintf(json, sizeof json,
                 "{\"name\": \"lab\", \"inputs\": [{\"name\": \"1e5\", \"default\": 0}],"
                 " \"outputs\": [{\"name\": \"%s\"}], \"run\": {\"protocol\": \"dakota\","
                 " \"command\": [\"./ok.sh\"], \"labeled\": true}}", nm);
        s_write("lab.json", json, 0);
        snprintf(path, sizeof path, "%s/lab.json", s_dir);
        int rc = manifest_read(path, &m, err, sizeof err);
        if (!isbad) {
            if (rc != TS_OK)
                fprintf(stderr, "# %s: %s\n", nm, err);
            assert_int_equal(rc, TS_OK);
            assert_non_null(m);
            manifest_free(m);
            continue;
        }
        snprintf(want, sizeof want, "output '%s' cannot be a label in results.out", nm);
        if (!strstr(err, want) || !strstr(err, "rename the output"))
            fprintf(stderr, "# %s\n", err);
        assert_int_equal(rc, TS_EINVAL);
        assert_non_null(strstr(err, want));
        assert_non_null(strstr(err, "rename the output"));
        assert_null(m);
    }
}

/* A work directory that cannot be made or is not a directory: every row
 * fails with a reason naming it. */
static void unusable_workdirs_are_named(void **state)
{
    (void)state;
    static const char *const wd[][2] = {
        { "no-such-dir/runs", "cannot make its work directory %s/no-such-dir/runs: No such file" },
        { "ok.sh", "%s/ok.sh is not a directory this worker can write (run.workdir)" },
    };
    s_write("ok.sh", "#!/bin/sh\necho 1 > \"$2\"\n", 1);
    for (size_t i = 0; i < sizeof wd / sizeof wd[0]; i++) {
        char json[512], want[256];
        snprintf(json, sizeof json,
                 "{\"name\": \"wd\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                 " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"dakota\","
                 " \"command\": [\"./ok.sh\"], \"workdir\": \"%s\"}}", wd[i][0]);
        model_t *m = s_model("wd", json);
        double in = 0, out;
        int status;
        char reason[MODEL_REASON_MAX];
        model_runner *r = model_runner_new(m);
        model_runner_fly(r, 1, &in, &out, &status, reason, NULL);
        snprintf(want, sizeof want, wd[i][1], s_dir);
        if (!strstr(reason, want))
            fprintf(stderr, "# %s\n", reason);
        assert_int_equal(status, MODEL_FAILED);
        assert_non_null(strstr(reason, want));
        model_runner_free(r);
        manifest_free(m);
    }
}

static void a_script_with_a_bad_interpreter_is_named(void **state)
{
    (void)state;
    /* the script exists and is executable; its #! interpreter does not:
     * the reason names the #! line, not "No such file or directory" */
    s_write("bang.sh", "#!/no/such/sh -e\necho 1 > \"$2\"\n", 1);
    s_write("odd.sh", "just text, no #! line\n", 1);
    for (int k = 0; k < 2; k++) {
        model_t *m = s_model(k ? "odd" : "bang", k ?
            "{\"name\": \"odd\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
            " \"outputs\": [{\"name\": \"y\"}],"
            " \"run\": {\"protocol\": \"dakota\", \"command\": [\"./odd.sh\"], \"workdir\": \"work\"}}" :
            "{\"name\": \"bang\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
            " \"outputs\": [{\"name\": \"y\"}],"
            " \"run\": {\"protocol\": \"dakota\", \"command\": [\"./bang.sh\"], \"workdir\": \"work\"}}");
        double in[1] = { 0 }, out[1];
        int status[1];
        char reason[MODEL_REASON_MAX];
        model_runner *r = model_runner_new(m);
        model_runner_fly(r, 1, in, out, status, reason, NULL);
        assert_int_equal(status[0], MODEL_FAILED);
        const char *want = k ? "neither a program nor a script" : "no interpreter /no/such/sh (its #! line)";
        if (!strstr(reason, want))
            fail_msg("reason: %s", reason);
        model_runner_free(r);
        manifest_free(m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(textbook_rows_are_what_the_driver_computes),
        cmocka_unit_test(each_misbehaviour_fails_its_row_alone),
        cmocka_unit_test(rows_run_up_to_the_concurrency_at_once),
        cmocka_unit_test(aprepro_and_kept_directories_on_request),
        cmocka_unit_test(bad_settings_name_the_field),
        cmocka_unit_test(outputs_that_cannot_be_labels_are_refused),
        cmocka_unit_test(unusable_workdirs_are_named),
        cmocka_unit_test(a_script_with_a_bad_interpreter_is_named),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
