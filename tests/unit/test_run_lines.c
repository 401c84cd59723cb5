/* test_run_lines.c - the "lines" protocol through model_runner
 * (model/runner.h, model/run_lines.c) with small Python programs: answers
 * row for row, failed rows with reasons, a program that dies, hangs,
 * closes its output, leaves a child or writes the wrong fields is
 * restarted (and leaves no process) and the rest of the batch is flown;
 * with "numbered", rows and answers carry tags and a stray number or a
 * wrong tag fails its row instead of shifting the answers after it. */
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

#define N 7

static void lines_rows_come_back_row_for_row(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    /* row 2 fails with the program's reason, row 4 reports status slow,
     * row 5 answers a word that is not a number, row 6 two fields too many
     * (both restart the program); row i has a = 0.1 (i + 1) */
    s_lines("sum", "{\"name\": \"s\"}, {\"name\": \"d\"}",
            "('error a is %r' % a) if round(a * 10) == 3 else ('%r nan slow' % (a + b)) if "
            "round(a * 10) == 5 else '1 banana' if round(a * 10) == 6 else '1 2 ok 4' if "
            "round(a * 10) == 7 else '%r %r' % (a + b, a - b)", "");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    assert_int_equal(model_registry_nproblems(), 0);
    const model_t *m = model_find("sum");
    assert_non_null(m);
    double in[2 * N], out[2 * N];
    int st[N];
    char reason[N * MODEL_REASON_MAX];
    for (int i = 0; i < N; i++) {
        in[2 * i] = 0.1 * (i + 1);
        in[2 * i + 1] = 1.0 / 3.0;
    }
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, N, in, out, st, reason, NULL);
    for (int i = 0; i < 4; i++) {
        if (i == 2)
            continue;
        assert_int_equal(st[i], 0);
        /* exact both ways: the program saw the exact doubles */
        assert_true(out[2 * i] == in[2 * i] + in[2 * i + 1]);
        assert_true(out[2 * i + 1] == in[2 * i] - in[2 * i + 1]);
    }
    assert_int_equal(st[2], MODEL_FAILED);
    assert_string_equal(reason + 2 * MODEL_REASON_MAX, "a is 0.30000000000000004");
    assert_int_equal(st[4], 1);
    assert_true(isnan(out[9]));
    assert_int_equal(st[5], MODEL_FAILED);
    assert_non_null(strstr(reason + 5 * MODEL_REASON_MAX, "'banana' for output d"));
    /* the usual cause, a banner or a debug print on standard output, and its fix */
    assert_non_null(strstr(reason + 5 * MODEL_REASON_MAX, "then optionally a status; write a "
                                                          "banner or debug print to standard "
                                                          "error; restarted"));
    assert_int_equal(st[6], MODEL_FAILED);
    assert_non_null(strstr(reason + 6 * MODEL_REASON_MAX, "answered 4 fields"));
    assert_non_null(strstr(reason + 6 * MODEL_REASON_MAX, "; restarted"));
    /* started, restarted for row 6, stopped after it (the last row) */
    assert_int_equal(model_runner_starts(r), 2);
    /* a second batch starts it again; the program is kept: a third batch
     * needs no new start */
    model_runner_fly(r, 2, in, out, st, reason, NULL);
    assert_int_equal(model_runner_starts(r), 3);
    model_runner_fly(r, 2, in, out, st, reason, NULL);
    assert_true(st[0] == 0 && st[1] == 0 && out[2] == in[2] + in[3]);
    assert_int_equal(model_runner_starts(r), 3);
    model_runner_free(r);
}

static void lines_program_that_dies_is_restarted_for_the_rest(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    /* it exits when a is 3: that row fails, the others are flown */
    s_lines("die", "{\"name\": \"s\"}", "sys.exit(3) if a == 3 else repr(a * 2)", "");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("die");
    double in[2 * 6], out[6];
    int st[6];
    char reason[6 * MODEL_REASON_MAX];
    for (int i = 0; i < 6; i++) {
        in[2 * i] = i;
        in[2 * i + 1] = 0;
    }
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 6, in, out, st, reason, NULL);
    for (int i = 0; i < 6; i++) {
        if (i == 3) {
            assert_int_equal(st[i], MODEL_FAILED);
            assert_non_null(strstr(reason + i * MODEL_REASON_MAX, "exited with status 3 before answering this row"));
        } else {
            assert_int_equal(st[i], 0);
            assert_true(out[i] == 2.0 * i);
        }
    }
    assert_int_equal(model_runner_starts(r), 2);
    /* every row kills it: after MODEL_RESTARTS_PER_BATCH restarts the rest
     * fail with the last reason, nothing is left unset */
    for (int i = 0; i < 6; i++)
        in[2 * i] = 3;
    model_runner_fly(r, 6, in, out, st, reason, NULL);
    for (int i = 0; i < 6; i++)
        assert_int_equal(st[i], MODEL_FAILED);
    assert_non_null(strstr(reason + 5 * MODEL_REASON_MAX, "not flown: model die failed"));
    model_runner_free(r);
}


/* A lines model "NAME" (inputs a, b; output s) whose program answers
 * a + b for each row, tagged when numbered (it checks that the tag is
 * its own count of rows, from 1, and answers an error if not); on the
 * row with round(10 a) == 3 it first prints a stray number, on the one
 * with 5 it tags its answer as the next row's, on 6 it answers an
 * error. */
static void s_numbered(const char *name, const char *run_extra)
{
    char text[2048], file[128];
    snprintf(text, sizeof text,
             "{ \"name\": \"%s\", \"inputs\": [{\"name\": \"a\", \"default\": 0},"
             " {\"name\": \"b\", \"default\": 0}], \"outputs\": [{\"name\": \"s\"}],"
             " \"run\": {\"protocol\": \"lines\", \"command\": [\"python3\", \"%s.py\"]%s} }",
             name, name, run_extra);
    snprintf(file, sizeof file, "%s.json", name);
    s_write(file, text);
    snprintf(text, sizeof text,
             "import sys\n"
             "for n, line in enumerate(sys.stdin, 1):\n"
             "    f = line.split()\n"
             "    tag = f.pop(0) if len(f) == 3 else None\n"
             "    a, b = map(float, f)\n"
             "    k = round(a * 10)\n"
             "    pre = '' if tag is None else tag + ' '\n"
             "    if tag is not None and tag != str(n):\n"
             "        out = pre + 'error tag %%s on the program\\'s row %%d' %% (tag, n)\n"
             "    elif k == 3:\n"
             "        out = '12345\\n' + pre + repr(a + b)\n"
             "    elif k == 5 and tag is not None:\n"
             "        out = '%%d %%r' %% (n + 1, a + b)\n"
             "    elif k == 6:\n"
             "        out = pre + 'error too wet'\n"
             "    else:\n"
             "        out = pre + repr(a + b)\n"
             "    sys.stdout.write(out + '\\n')\n"
             "    sys.stdout.flush()\n");
    snprintf(file, sizeof file, "%s.py", name);
    s_write(file, text);
}

static void lines_numbered_answers_must_carry_their_rows_tag(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    s_numbered("num", ", \"numbered\": true");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    assert_int_equal(model_registry_nproblems(), 0);
    const model_t *m = model_find("num");
    assert_non_null(m);
    double in[2 * N], out[N];
    int st[N];
    char reason[N * MODEL_REASON_MAX];
    for (int i = 0; i < N; i++) {
        in[2 * i] = 0.1 * (i + 1);
        in[2 * i + 1] = 1.0 / 3.0;
    }
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, N, in, out, st, reason, NULL);
    /* row 2 (tag 3): the stray number is not its answer; restarted */
    assert_int_equal(st[2], MODEL_FAILED);
    assert_true(isnan(out[2]));
    assert_string_equal(reason + 2 * MODEL_REASON_MAX,
                        "the program's answer '12345' does not start with this row's tag 3 and a "
                        "space (numbered: answer '3 ' then the outputs); restarted");
    /* row 4 is the fresh program's second row (tag 2) but answers tag 3 */
    assert_int_equal(st[4], MODEL_FAILED);
    assert_non_null(strstr(reason + 4 * MODEL_REASON_MAX,
                           "answer '3 0.8333333333333333' does not start with this row's tag 2 "
                           "and a space"));
    assert_non_null(strstr(reason + 4 * MODEL_REASON_MAX, "; restarted"));
    /* row 5: a tagged error fails only that row, the program goes on */
    assert_int_equal(st[5], MODEL_FAILED);
    assert_string_equal(reason + 5 * MODEL_REASON_MAX, "too wet");
    /* every other row is its own answer, exactly */
    for (int i = 0; i < N; i++) {
        if (i == 2 || i == 4 || i == 5)
            continue;
        assert_int_equal(st[i], 0);
        assert_true(out[i] == in[2 * i] + in[2 * i + 1]);
    }
    assert_int_equal(model_runner_starts(r), 3);
    /* the next batch goes to the same program, its tags counting on (the
     * program answers an error for a tag that is not its count) */
    in[0] = in[2] = 0.1;
    model_runner_fly(r, 2, in, out, st, reason, NULL);
    assert_true(st[0] == 0 && st[1] == 0);
    assert_true(out[0] == 0.1 + 1.0 / 3.0 && out[1] == out[0]);
    assert_int_equal(model_runner_starts(r), 3);
    model_runner_free(r);
}

static void lines_unnumbered_rows_are_untagged_and_a_stray_number_shifts(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    /* "numbered": false is the default: no tags (the program would see
     * three fields), and the stray number is taken as row 2's answer and
     * row 2's as row 3's - what numbered exists to prevent */
    s_numbered("plain", ", \"numbered\": false");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("plain");
    assert_non_null(m);
    double in[8], out[4];
    int st[4];
    char reason[4 * MODEL_REASON_MAX];
    for (int i = 0; i < 4; i++) {
        in[2 * i] = 0.1 * (i + 1);
        in[2 * i + 1] = 0;
    }
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 4, in, out, st, reason, NULL);
    assert_true(st[0] == 0 && out[0] == 0.1 && st[1] == 0 && out[1] == 0.2);
    assert_true(st[2] == 0 && out[2] == 12345);
    assert_true(st[3] == 0 && out[3] == in[4]);
    model_runner_free(r);
}

static void numbered_is_a_boolean_of_protocol_lines_only(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    s_numbered("yes", ", \"numbered\": \"yes\"");
    s_numbered("one", ", \"numbered\": 1");
    s_numbered("on", ", \"numbered\": true");
    s_write("plug.json", "{ \"name\": \"plug\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                         " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"plugin\","
                         " \"library\": \"libplug.so\", \"numbered\": true} }");
    s_write("dak.json", "{ \"name\": \"dak\", \"inputs\": [{\"name\": \"x\", \"default\": 0}],"
                        " \"outputs\": [{\"name\": \"y\"}], \"run\": {\"protocol\": \"dakota\","
                        " \"command\": [\"awk\", \"1\"], \"numbered\": false} }");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    assert_true(s_problem_has("/yes.json: ", "run.numbered takes true or false"));
    assert_true(s_problem_has("/one.json: ", "run.numbered takes true or false"));
    assert_true(s_problem_has("/plug.json: ", "run.numbered is a setting of protocol lines only"));
    assert_true(s_problem_has("/dak.json: ", "run.numbered is a setting of protocol lines only"));
    assert_int_equal(model_registry_nproblems(), 4);
    assert_null(model_find("yes"));
    /* accepted, and written back with the manifest */
    cJSON *j = model_manifest_json(model_find("on"));
    assert_true(cJSON_IsTrue(cJSON_GetObjectItem(cJSON_GetObjectItem(j, "run"), "numbered")));
    cJSON_Delete(j);
}

static int s_ticks;
static void s_count_tick(void *arg)
{
    (void)arg;
    s_ticks++;
}

static void lines_program_that_hangs_times_out(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    /* a == 1 sleeps far past timeout_ms (by construction, not by race);
     * a shell program, which starts in far less than timeout_ms */
    s_lines("hang", "{\"name\": \"s\"}", "repr(a)", ", \"timeout_ms\": 5000");
    s_write("hang.json", "{ \"name\": \"hang\", \"inputs\": [{\"name\": \"a\", \"default\": 0},"
                         " {\"name\": \"b\", \"default\": 0}], \"outputs\": [{\"name\": \"s\"}],"
                         " \"run\": {\"protocol\": \"lines\", \"command\": [\"sh\", \"hang.sh\"],"
                         " \"timeout_ms\": 5000} }");
    s_write("hang.sh", "while read a b; do\n  [ \"$a\" = 1 ] && sleep 3600\n  echo \"$a\"\ndone\n");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("hang");
    assert_non_null(m);
    double in[6] = { 0, 0, 1, 0, 2, 0 }, out[3];
    int st[3];
    char reason[3 * MODEL_REASON_MAX];
    model_tick tick = { s_count_tick, NULL, 100 };
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 3, in, out, st, reason, &tick);
    assert_int_equal(st[0], 0);
    assert_int_equal(st[1], MODEL_FAILED);
    assert_non_null(strstr(reason + MODEL_REASON_MAX, "no answer for 5000 ms"));
    assert_int_equal(st[2], 0);
    assert_true(out[2] == 2.0);
    assert_true(s_ticks >= 5); /* heartbeats went on while it waited */
    model_runner_free(r);
}

/* A program that answers one row and exits: a start every other row,
 * each fly short. The tick (a worker's heartbeat) must come at every
 * start, not only after every_ms within one fly: a batch of restarts
 * lasting seconds ticked never, and a broker dropped the worker as silent.
 * every_ms is huge, so only the starts can tick: no timing involved. */
static void lines_program_restarted_on_every_row_still_ticks(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    s_write("once.json", "{ \"name\": \"once\", \"inputs\": [{\"name\": \"a\", \"default\": 0},"
                         " {\"name\": \"b\", \"default\": 0}], \"outputs\": [{\"name\": \"s\"}],"
                         " \"run\": {\"protocol\": \"lines\", \"command\": [\"sh\", \"once.sh\"]} }");
    s_write("once.sh", "read a b\necho \"$a\"\n");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("once");
    assert_non_null(m);
    double in[2 * 8] = { 0 }, out[8];
    int st[8];
    char reason[8 * MODEL_REASON_MAX];
    for (int i = 0; i < 8; i++)
        in[2 * i] = i;
    s_ticks = 0;
    model_tick tick = { s_count_tick, NULL, 1000000 };
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 8, in, out, st, reason, &tick);
    /* the row after each answer finds the program gone and fails (it
     * died on that row); every other row is answered */
    for (int i = 0; i < 8; i++)
        assert_true(i % 2 ? st[i] == MODEL_FAILED : st[i] == 0 && out[i] == (double)i);
    int starts = (int)model_runner_starts(r);
    assert_true(starts >= 4);
    if (s_ticks < starts)
        fail_msg("%d ticks for %d starts", s_ticks, starts);
    model_runner_free(r);
}

static int64_t s_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static void lines_program_that_closes_its_output_is_killed_within_its_timeout(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    /* a == 1: the program closes its stdout and goes on running (by
     * construction): the row fails within timeout_ms (2000, wide enough for
     * the healthy rows on a loaded machine), not after a fixed 10 s grace, and the reason says what happened */
    s_write("shut.json", "{ \"name\": \"shut\", \"inputs\": [{\"name\": \"a\", \"default\": 0},"
                         " {\"name\": \"b\", \"default\": 0}], \"outputs\": [{\"name\": \"s\"}],"
                         " \"run\": {\"protocol\": \"lines\", \"command\": [\"sh\", \"shut.sh\"],"
                         " \"timeout_ms\": 2000} }");
    s_write("shut.sh", "while read a b; do\n  if [ \"$a\" = 1 ]; then exec 1>&-; sleep 3600; fi\n"
                       "  echo \"$a\"\ndone\n");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("shut");
    assert_non_null(m);
    double in[6] = { 0, 0, 1, 0, 2, 0 }, out[3];
    int st[3];
    char reason[3 * MODEL_REASON_MAX];
    model_runner *r = model_runner_new(m);
    int64_t t0 = s_now_ms();
    model_runner_fly(r, 3, in, out, st, reason, NULL);
    int64_t took = s_now_ms() - t0;
    assert_int_equal(st[0], 0);
    assert_int_equal(st[1], MODEL_FAILED);
    if (!strstr(reason + MODEL_REASON_MAX, "closed its output before answering this row but did "
                                           "not exit within 2000 ms: killed and restarted"))
        fail_msg("reason: %s", reason + MODEL_REASON_MAX);
    assert_int_equal(st[2], 0);
    assert_true(out[2] == 2.0);
    if (took > 5000)
        fail_msg("the batch took %lld ms, timeout_ms is 2000", (long long)took);
    model_runner_free(r);
}

/* Whether process pid runs (not gone, not a zombie). */
static int s_alive(long pid)
{
    char path[64], buf[512];
    snprintf(path, sizeof path, "/proc/%ld/stat", pid);
    FILE *f = fopen(path, "r");
    if (!f)
        return 0;
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    const char *p = strrchr(buf, ')');
    return p && p[1] == ' ' && p[2] != 'Z' && p[2] != 'X';
}

static void lines_program_that_leaves_a_child_leaves_no_process(void **state)
{
    (void)state;
    char err[TS_ERRLEN], path[512];
    /* a == 1: the program starts a background child that keeps its
     * stdout, writes the child's pid, and exits: the row fails at the
     * timeout and the child is killed with it, not left running */
    s_write("orphan.json", "{ \"name\": \"orphan\", \"inputs\": [{\"name\": \"a\", \"default\": 0},"
                           " {\"name\": \"b\", \"default\": 0}], \"outputs\": [{\"name\": \"s\"}],"
                           " \"run\": {\"protocol\": \"lines\", \"command\": [\"sh\", \"orphan.sh\"],"
                           " \"timeout_ms\": 2000} }");
    s_write("orphan.sh", "while read a b; do\n  if [ \"$a\" = 1 ]; then sleep 3600 & echo $! > child.pid;"
                         " exit 0; fi\n  echo \"$a\"\ndone\n");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("orphan");
    assert_non_null(m);
    double in[6] = { 0, 0, 1, 0, 2, 0 }, out[3];
    int st[3];
    char reason[3 * MODEL_REASON_MAX];
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 3, in, out, st, reason, NULL);
    assert_int_equal(st[0], 0);
    assert_int_equal(st[1], MODEL_FAILED);
    assert_non_null(strstr(reason + MODEL_REASON_MAX, "no answer for 2000 ms"));
    assert_int_equal(st[2], 0);
    assert_true(out[2] == 2.0);
    model_runner_free(r);
    long child = 0;
    snprintf(path, sizeof path, "%s/child.pid", s_dir);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    assert_int_equal(fscanf(f, "%ld", &child), 1);
    fclose(f);
    /* SIGKILL was sent before model_runner_fly returned; its delivery
     * takes a moment */
    for (int i = 0; i < 500 && s_alive(child); i++) {
        struct timespec ts = { 0, 10 * 1000000L };
        nanosleep(&ts, NULL);
    }
    if (s_alive(child)) {
        kill((pid_t)child, SIGKILL);
        fail_msg("the model's background child %ld was left running", child);
    }
}

static void lines_answer_with_a_nul_byte_fails_its_row(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    /* a == 1: '3', a NUL, then junk: not taken for the answer 3 */
    s_write("nul.json", "{ \"name\": \"nul\", \"inputs\": [{\"name\": \"a\", \"default\": 0},"
                        " {\"name\": \"b\", \"default\": 0}], \"outputs\": [{\"name\": \"s\"}],"
                        " \"run\": {\"protocol\": \"lines\", \"command\": [\"sh\", \"nul.sh\"],"
                        " \"timeout_ms\": 5000} }");
    s_write("nul.sh", "while read a b; do\n  if [ \"$a\" = 1 ]; then printf '3\\000junk\\n';"
                      " else echo \"$a\"; fi\ndone\n");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("nul");
    assert_non_null(m);
    double in[6] = { 0, 0, 1, 0, 2, 0 }, out[3];
    int st[3];
    char reason[3 * MODEL_REASON_MAX];
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 3, in, out, st, reason, NULL);
    assert_int_equal(st[0], 0);
    assert_int_equal(st[1], MODEL_FAILED);
    assert_true(isnan(out[1]));
    if (!strstr(reason + MODEL_REASON_MAX, "holds a NUL byte (at byte 2 of 6)"))
        fail_msg("reason: %s", reason + MODEL_REASON_MAX);
    assert_int_equal(st[2], 0);
    assert_true(out[2] == 2.0);
    model_runner_free(r);
}

/* A failure reason is kept as the UTF-8 text the model wrote (results,
 * exports and plots carry it); what is not printable UTF-8 - a control
 * character, a Latin-1 byte, an overlong form, a surrogate, a character
 * cut by the reason's room - becomes '?', so every reason is valid
 * UTF-8 for JSON, CSV and SQLite. */
static void lines_reasons_keep_utf8_and_mark_what_is_not(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    s_write("utf.json", "{ \"name\": \"utf\", \"inputs\": [{\"name\": \"a\", \"default\": 0},"
                        " {\"name\": \"b\", \"default\": 0}], \"outputs\": [{\"name\": \"s\"}],"
                        " \"run\": {\"protocol\": \"lines\", \"command\": [\"sh\", \"utf.sh\"],"
                        " \"timeout_ms\": 5000} }");
    s_write("utf.sh",
            "long=''; i=0\n"
            "while [ $i -lt 300 ]; do long=\"$long\\303\\251\"; i=$((i + 1)); done\n"
            "while read a b; do\n"
            "  case $a in\n"
            "  0) printf 'error caf\\303\\251, \"x\" \\342\\234\\223 \\360\\237\\232\\200\\n' ;;\n"
            "  1) printf 'error tab\\there\\rcr\\n' ;;\n"
            "  2) printf 'error latin1 \\351t\\351\\n' ;;\n"
            "  3) printf 'error over\\300\\251long sur\\355\\240\\200gate\\n' ;;\n"
            "  4) printf \"error $long\\n\" ;;\n"
            "  5) printf 'error c1\\302\\205nel\\n' ;;\n"
            "  *) echo \"$a\" ;;\n"
            "  esac\n"
            "done\n");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("utf");
    assert_non_null(m);
    double in[14] = { 0, 0, 1, 0, 2, 0, 3, 0, 4, 0, 5, 0, 6, 0 }, out[7];
    int st[7];
    char reason[7 * MODEL_REASON_MAX];
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 7, in, out, st, reason, NULL);
    for (int i = 0; i < 6; i++)
        assert_int_equal(st[i], MODEL_FAILED);
    assert_string_equal(reason, "caf\303\251, \"x\" \342\234\223 \360\237\232\200");
    assert_string_equal(reason + MODEL_REASON_MAX, "tab?here?cr");
    assert_string_equal(reason + 2 * MODEL_REASON_MAX, "latin1 ?t?");
    assert_string_equal(reason + 3 * MODEL_REASON_MAX, "over??long sur???gate");
    char want[MODEL_REASON_MAX];
    size_t n = 0;
    while (n + 2 < MODEL_REASON_MAX - 1) { /* whole characters, then the cut one */
        want[n++] = '\303';
        want[n++] = '\251';
    }
    want[n++] = '?';
    want[n] = '\0';
    assert_string_equal(reason + 4 * MODEL_REASON_MAX, want);
    assert_string_equal(reason + 5 * MODEL_REASON_MAX, "c1??nel");
    assert_int_equal(st[6], 0);
    assert_true(out[6] == 6.0);
    model_runner_free(r);
}

static void lines_answer_without_a_newline_is_named_at_the_timeout(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    /* a == 1: the answer is written without its newline, then the program
     * waits for input that never comes (by construction, not by race) */
    s_write("nonl.json", "{ \"name\": \"nonl\", \"inputs\": [{\"name\": \"a\", \"default\": 0},"
                         " {\"name\": \"b\", \"default\": 0}], \"outputs\": [{\"name\": \"s\"}],"
                         " \"run\": {\"protocol\": \"lines\", \"command\": [\"sh\", \"nonl.sh\"],"
                         " \"timeout_ms\": 2000} }");
    s_write("nonl.sh", "while read a b; do\n  if [ \"$a\" = 1 ]; then printf '%s' 1.5; sleep 3600; fi\n"
                       "  echo \"$a\"\ndone\n");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("nonl");
    assert_non_null(m);
    double in[6] = { 0, 0, 1, 0, 2, 0 }, out[3];
    int st[3];
    char reason[3 * MODEL_REASON_MAX];
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 3, in, out, st, reason, NULL);
    assert_int_equal(st[0], 0);
    assert_int_equal(st[1], MODEL_FAILED);
    if (!strstr(reason + MODEL_REASON_MAX, "the program wrote '1.5' (3 bytes) but no newline for "
                                           "2000 ms") ||
        !strstr(reason + MODEL_REASON_MAX, "end every answer with a newline and flush"))
        fail_msg("reason: %s", reason + MODEL_REASON_MAX);
    assert_int_equal(st[2], 0);
    assert_true(out[2] == 2.0);
    model_runner_free(r);
}

static void lines_answer_longer_than_the_limit_fails_its_row(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    /* a == 1: a valid answer padded with blanks to 100 bytes past 1 MiB,
     * in one write; a == 2: padded to just 1 MiB, which is allowed */
    s_write("long.json", "{ \"name\": \"long\", \"inputs\": [{\"name\": \"a\", \"default\": 0},"
                         " {\"name\": \"b\", \"default\": 0}], \"outputs\": [{\"name\": \"s\"}],"
                         " \"run\": {\"protocol\": \"lines\", \"command\": [\"python3\", \"long.py\"]} }");
    s_write("long.py", "import sys\n"
                       "for line in sys.stdin:\n"
                       "    a = line.split()[0]\n"
                       "    n = {'1': (1 << 20) + 100, '2': 1 << 20}.get(a, 0)\n"
                       "    sys.stdout.write(a.ljust(n) + '\\n')\n"
                       "    sys.stdout.flush()\n");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("long");
    assert_non_null(m);
    double in[8] = { 0, 0, 1, 0, 2, 0, 3, 0 }, out[4];
    int st[4];
    char reason[4 * MODEL_REASON_MAX];
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 4, in, out, st, reason, NULL);
    assert_int_equal(st[0], 0);
    assert_int_equal(st[1], MODEL_FAILED);
    if (!strstr(reason + MODEL_REASON_MAX, "wrote a line of more than 1048576 bytes"))
        fail_msg("reason: %s", reason + MODEL_REASON_MAX);
    assert_int_equal(st[2], 0);
    assert_true(out[2] == 2.0);
    assert_int_equal(st[3], 0);
    assert_true(out[3] == 3.0);
    model_runner_free(r);
}

static void lines_rows_are_written_in_shortest_round_trip_decimals(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    /* the program fails every row with the row's line as its reason */
    s_write("raw.json", "{ \"name\": \"raw\", \"inputs\": [{\"name\": \"a\", \"default\": 0},"
                        " {\"name\": \"b\", \"default\": 0}, {\"name\": \"c\", \"default\": 0},"
                        " {\"name\": \"d\", \"default\": 0}, {\"name\": \"e\", \"default\": 0}],"
                        " \"outputs\": [{\"name\": \"s\"}], \"run\": {\"protocol\": \"lines\","
                        " \"command\": [\"python3\", \"raw.py\"]} }");
    s_write("raw.py", "import sys\n"
                      "for line in sys.stdin:\n"
                      "    print('error ' + line.rstrip('\\n'), flush=True)\n");
    assert_int_equal(model_registry_load(s_dir, err, sizeof err), TS_OK);
    const model_t *m = model_find("raw");
    assert_non_null(m);
    double in[5] = { 0.1, 0.1 + 0.2, -0.0, 1e-320, -1.7976931348623157e308 }, out[1];
    int st[1];
    char reason[MODEL_REASON_MAX];
    model_runner *r = model_runner_new(m);
    model_runner_fly(r, 1, in, out, st, reason, NULL);
    assert_int_equal(st[0], MODEL_FAILED);
    /* exact, and as short as exact allows (%.17g wrote 0.10000000000000001) */
    assert_string_equal(reason, "0.1 0.30000000000000004 -0 1e-320 -1.7976931348623157e+308");
    model_runner_free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(lines_rows_come_back_row_for_row, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(lines_program_that_dies_is_restarted_for_the_rest, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(lines_program_restarted_on_every_row_still_ticks, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(lines_program_that_hangs_times_out, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(lines_program_that_closes_its_output_is_killed_within_its_timeout, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(lines_program_that_leaves_a_child_leaves_no_process, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(lines_reasons_keep_utf8_and_mark_what_is_not, s_setup,
                                        s_teardown),
        cmocka_unit_test_setup_teardown(lines_answer_with_a_nul_byte_fails_its_row, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(lines_answer_without_a_newline_is_named_at_the_timeout, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(lines_answer_longer_than_the_limit_fails_its_row, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(lines_rows_are_written_in_shortest_round_trip_decimals, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(lines_numbered_answers_must_carry_their_rows_tag, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(lines_unnumbered_rows_are_untagged_and_a_stray_number_shifts, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(numbered_is_a_boolean_of_protocol_lines_only, s_setup, s_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
