/* test_dakota_io.c - Dakota's parameters and results files: the files
 * written byte for byte as Dakota 6.16+ writes them (standard and
 * APREPRO), full-precision files that read back exactly, and results
 * files as drivers write them, failures and garbage included. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/err.h"
#include "model/dakota_io.h"

static const char *const s_x12[] = { "x1", "x2" };
static const char *const s_objfn[] = { "obj_fn" };

/* A standard-format file as Dakota writes it for one evaluation of a
 * batch (16 significant digits, 21 blanks and a 22-character field). */
static const char s_dakota_std[] =
    "                                          2 variables\n"
    "                      2.109465794009156e-01 x1\n"
    "                     -9.675715913879684e-01 x2\n"
    "                                          1 functions\n"
    "                                          1 ASV_1:obj_fn\n"
    "                                          2 derivative_variables\n"
    "                                          1 DVV_1:x1\n"
    "                                          2 DVV_2:x2\n"
    "                                          0 analysis_components\n"
    "                                        1:1 eval_id\n"
    "                                          0 metadata\n";

static char *s_format(const dakota_params *p)
{
    char *buf = NULL, err[TS_ERRLEN];
    size_t len = 0;
    assert_int_equal(dakota_params_format(p, &buf, &len, err, sizeof err), TS_OK);
    assert_int_equal(strlen(buf), len);
    return buf;
}

static void standard_file_is_byte_for_byte_dakotas(void **state)
{
    (void)state;
    const double x[] = { 2.109465794009156e-01, -9.675715913879684e-01 };
    dakota_params p = { .format = DAKOTA_STANDARD, .digits = 16, .nvars = 2,
                        .var_names = s_x12, .vars = x, .nfns = 1,
                        .fn_names = s_objfn, .eval_id = "1:1" };
    char *buf = s_format(&p);
    assert_string_equal(buf, s_dakota_std);
    free(buf);
}

static void analysis_components_are_right_aligned_strings(void **state)
{
    (void)state;
    static const char *const names[] = { "x1", "x2", "x3" };
    static const char *const fns[] = { "f", "c1", "c2" };
    static const char *const comps[] = { "a b", "b" };
    const double x[] = { 7.488318331306800e-01, 2.188638686202466e-01, 1.5 };
    dakota_params p = { .format = DAKOTA_STANDARD, .digits = 16, .nvars = 3,
                        .var_names = names, .vars = x, .nfns = 3, .fn_names = fns,
                        .ncomps = 2, .comps = comps, .driver = "first.sh",
                        .eval_id = "12" };
    const char *want =
        "                                          3 variables\n"
        "                      7.488318331306800e-01 x1\n"
        "                      2.188638686202466e-01 x2\n"
        "                      1.500000000000000e+00 x3\n"
        "                                          3 functions\n"
        "                                          1 ASV_1:f\n"
        "                                          1 ASV_2:c1\n"
        "                                          1 ASV_3:c2\n"
        "                                          3 derivative_variables\n"
        "                                          1 DVV_1:x1\n"
        "                                          2 DVV_2:x2\n"
        "                                          3 DVV_3:x3\n"
        "                                          2 analysis_components\n"
        "                                        a b AC_1:first.sh\n"
        "                                          b AC_2:first.sh\n"
        "                                         12 eval_id\n"
        "                                          0 metadata\n";
    char *buf = s_format(&p);
    assert_string_equal(buf, want);
    free(buf);
}

static void aprepro_file_is_byte_for_byte_dakotas(void **state)
{
    (void)state;
    static const char *const fns[] = { "response_fn_1" };
    static const char *const comps[] = { "a b", "b" };
    const double x[] = { 7.488318331306800e-01, 2.188638686202466e-01 };
    dakota_params p = { .format = DAKOTA_APREPRO, .digits = 16, .nvars = 2,
                        .var_names = s_x12, .vars = x, .nfns = 1, .fn_names = fns,
                        .ncomps = 2, .comps = comps, .driver = "first.sh",
                        .eval_id = "1" };
    const char *want =
        "                    { DAKOTA_VARS     =                      2 }\n"
        "                    { x1              =  7.488318331306800e-01 }\n"
        "                    { x2              =  2.188638686202466e-01 }\n"
        "                    { DAKOTA_FNS      =                      1 }\n"
        "                    { ASV_1:response_fn_1 =                      1 }\n"
        "                    { DAKOTA_DER_VARS =                      2 }\n"
        "                    { DVV_1:x1        =                      1 }\n"
        "                    { DVV_2:x2        =                      2 }\n"
        "                    { DAKOTA_AN_COMPS =                      2 }\n"
        "                    { AC_1:first.sh   =                      \"a b\" }\n"
        "                    { AC_2:first.sh   =                      \"b\" }\n"
        "                    { DAKOTA_EVAL_ID  =                      1 }\n"
        "                    { DAKOTA_METADATA =                      0 }\n";
    char *buf = s_format(&p);
    assert_string_equal(buf, want);
    free(buf);
}

/* Read the standard file back the way a driver does: the first word of
 * each variable line. */
static void s_read_back(const char *buf, size_t n, double *x)
{
    const char *s = strchr(buf, '\n') + 1;
    for (size_t i = 0; i < n; i++) {
        char *e;
        x[i] = strtod(s, &e);
        assert_true(e != s);
        s = strchr(e, '\n') + 1;
    }
}

static void default_17_digits_read_back_exactly(void **state)
{
    (void)state;
    enum { N = 2000 };
    static const char *names[N];
    static char store[N][16];
    double *x = malloc(N * sizeof *x), *y = malloc(N * sizeof *y);
    unsigned long long r = 88172645463325252ull;
    for (size_t i = 0; i < N; i++) {
        snprintf(store[i], sizeof store[i], "v%zu", i + 1);
        names[i] = store[i];
        r ^= r << 13, r ^= r >> 7, r ^= r << 17; /* xorshift64 */
        double u;
        unsigned long long bits = r;
        memcpy(&u, &bits, sizeof u);
        x[i] = isfinite(u) ? u : (double)r * 1e-300;
    }
    x[0] = 0.1, x[1] = -1e-310, x[2] = 1.7976931348623157e308, x[3] = 2.0 / 3.0;
    dakota_params p = { .nvars = N, .var_names = names, .vars = x, .nfns = 1,
                        .fn_names = s_objfn, .eval_id = "1" };
    char *buf = s_format(&p);
    s_read_back(buf, N, y);
    for (size_t i = 0; i < N; i++)
        assert_memory_equal(&x[i], &y[i], sizeof x[i]);
    /* same layout, one character wider */
    assert_non_null(strstr(buf, "\n                      1.0000000000000001e-01 v1\n"));
    assert_non_null(strstr(buf, "\n                                           1 ASV_1:obj_fn\n"));
    free(buf);
    /* 16 digits, as Dakota writes them, do not always come back */
    p.digits = 16;
    buf = s_format(&p);
    s_read_back(buf, N, y);
    size_t differ = 0;
    for (size_t i = 0; i < N; i++)
        differ += memcmp(&x[i], &y[i], sizeof x[i]) != 0;
    assert_true(differ > 0);
    free(buf);
    free(x);
    free(y);
}

static void unwritable_names_are_refused(void **state)
{
    (void)state;
    const double x[] = { 1, 2 };
    char *buf = NULL, err[TS_ERRLEN];
    size_t len;
    static const char *const blank[] = { "x1", "x 2" };
    dakota_params p = { .nvars = 2, .var_names = blank, .vars = x, .nfns = 1,
                        .fn_names = s_objfn, .eval_id = "1" };
    assert_int_equal(dakota_params_format(&p, &buf, &len, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "'x 2'"));
    p.var_names = s_x12;
    static const char *const nl[] = { "mesh\n.exo" };
    p.ncomps = 1, p.comps = nl, p.driver = "drv";
    assert_int_equal(dakota_params_format(&p, &buf, &len, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "analysis component"));
    p.ncomps = 0;
    p.eval_id = "";
    assert_int_equal(dakota_params_format(&p, &buf, &len, err, sizeof err), TS_EINVAL);
    p.eval_id = "1";
    p.digits = 12;
    assert_int_equal(dakota_params_format(&p, &buf, &len, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "digits"));
    assert_null(buf);
}

static int s_parse(const char *text, size_t n, const char *const *names,
                   int labeled, double *out, char *err)
{
    return dakota_results_parse(text, strlen(text), "results.out", n, names, labeled,
                                out, err, TS_ERRLEN);
}

static void results_as_drivers_write_them(void **state)
{
    (void)state;
    static const char *const fns[] = { "f", "c1", "c2" };
    double y[3];
    char err[TS_ERRLEN];
    /* the manual's example, labeled and not */
    assert_int_equal(s_parse("1.250000000000000e-01 f\n1.500000000000000e+00 c1\n"
                             "1.500000000000000e+00 c2\n", 3, fns, 0, y, err), TS_OK);
    assert_true(y[0] == 0.125 && y[1] == 1.5 && y[2] == 1.5);
    assert_int_equal(s_parse("1.250000000000000e-01\n1.500000000000000e+00\n"
                             "1.500000000000000e+00\n", 3, fns, 0, y, err), TS_OK);
    assert_true(y[0] == 0.125 && y[2] == 1.5);
    /* other labels are ignored unless labeled; CRLF, tabs, no final newline */
    assert_int_equal(s_parse("  0.5 obj\r\n\t-2E3\tcon_a\r\n7 con_b", 3, fns, 0, y, err),
                     TS_OK);
    assert_true(y[0] == 0.5 && y[1] == -2000 && y[2] == 7);
    /* awk's %.17g, nan, inf, a label on the next line */
    assert_int_equal(s_parse("0.10000000000000001 f\nnan c1\n-inf\nc2\n", 3, fns, 0, y, err),
                     TS_OK);
    assert_true(y[0] == 0.1 && isnan(y[1]) && isinf(y[2]) && y[2] < 0);
    /* a label beginning with "fail" is still a label */
    assert_int_equal(s_parse("1 failure_prob\n2\n3\n", 3, fns, 0, y, err), TS_OK);
    assert_true(y[0] == 1 && y[2] == 3);
    /* unlabeled, a label naming another output: the values are out of
     * manifest order, not taken as they stand */
    assert_int_equal(s_parse("2 c1\n1 f\n3 c2\n", 3, fns, 0, y, err), TS_EINVAL);
    assert_non_null(strstr(err, "results.out line 1: value 1 of 3 is labelled 'c1', but value "
                                "1 is output 'f': values are taken in manifest order"));
    assert_int_equal(s_parse("1 f\n3\nc2\n2 c1\n", 3, fns, 0, y, err), TS_EINVAL);
    assert_non_null(strstr(err, "results.out line 3: value 2 of 3 is labelled 'c2'"));
    /* labeled: the labels must be the outputs, in order */
    assert_int_equal(s_parse("1 f\n2 c1\n3 c2\n", 3, fns, 1, y, err), TS_OK);
    assert_int_equal(s_parse("1 f\n2 c2\n3 c1\n", 3, fns, 1, y, err), TS_EINVAL);
    assert_non_null(strstr(err, "results.out line 2: label 'c2' where 'c1' was expected"));
    assert_int_equal(s_parse("1 f\n2\n3 c2\n", 3, fns, 1, y, err), TS_EINVAL);
    assert_non_null(strstr(err, "results.out line 2: value 2 of 3 has no label"));
}

static void fail_anywhere_marks_a_failed_evaluation(void **state)
{
    (void)state;
    static const char *const fns[] = { "f", "c1" };
    const char *fails[] = { "FAIL\n", "fail", "  Failed to converge\n1 2\n",
                            "1.0 f\nFAIL\n", "1.0 FAIL\n", "1 f\n2 c1\nfail\n",
                            "1 f\n2 c1\nextra words\nFAIL: diverged\n" };
    const int lines[] = { 1, 1, 1, 2, 1, 3, 4 };
    double y[2];
    char err[TS_ERRLEN], want[64];
    for (size_t i = 0; i < sizeof fails / sizeof fails[0]; i++) {
        assert_int_equal(s_parse(fails[i], 2, fns, 0, y, err), TS_EMODEL);
        snprintf(want, sizeof want, "results.out line %d: the driver reported", lines[i]);
        assert_non_null(strstr(err, want));
    }
}

static void wrong_counts_and_garbage_name_the_file_and_line(void **state)
{
    (void)state;
    static const char *const fns[] = { "f", "c1", "c2" };
    double y[3];
    char err[TS_ERRLEN];
    assert_int_equal(s_parse("", 3, fns, 0, y, err), TS_EINVAL);
    assert_non_null(strstr(err, "results.out line 1: 0 values, expected 3: 'f' is missing"));
    assert_int_equal(s_parse("1 f\n2 c1\n", 3, fns, 0, y, err), TS_EINVAL);
    assert_non_null(strstr(err, "results.out line 3: 2 values, expected 3: 'c2' is missing"));
    assert_int_equal(s_parse("1\n2\n3\n4\n", 3, fns, 0, y, err), TS_EINVAL);
    assert_non_null(strstr(err, "results.out line 4: unexpected '4' after the 3 values"));
    assert_int_equal(s_parse("1\n2\n3\n[ 1 2 ]\n", 3, fns, 0, y, err), TS_EINVAL);
    assert_non_null(strstr(err, "line 4: unexpected '['"));
    assert_int_equal(s_parse("1\nSegmentation fault\n3\n", 3, fns, 0, y, err), TS_EINVAL);
    assert_non_null(strstr(err, "results.out line 2: 'fault' is not a number (value 2 of 3"));
    assert_int_equal(s_parse("1\n2\n1.0D+00\n", 3, fns, 0, y, err), TS_EINVAL);
    assert_non_null(strstr(err, "line 3: '1.0D+00' is not a number"));
    assert_int_equal(s_parse("abc\n", 3, fns, 0, y, err), TS_EINVAL);
    assert_non_null(strstr(err, "results.out line 1: 'abc' is not a number (value 1 of 3, output 'f')"));
    const char nul[] = "1\n2\0\n3\n";
    assert_int_equal(dakota_results_parse(nul, sizeof nul - 1, "r.out", 3, fns, 0, y, err,
                                          sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "r.out: contains a NUL byte"));
    /* an endless word is cut short in the message */
    char big[4096];
    memset(big, 'z', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    assert_int_equal(s_parse(big, 3, fns, 0, y, err), TS_EINVAL);
    assert_true(strlen(err) < 300);
}

static void files_are_written_and_read(void **state)
{
    (void)state;
    char dir[] = "/tmp/test_dakota_io.XXXXXX", path[128], err[TS_ERRLEN];
    assert_non_null(mkdtemp(dir));
    const double x[] = { 2.109465794009156e-01, -9.675715913879684e-01 };
    dakota_params p = { .digits = 16, .nvars = 2, .var_names = s_x12, .vars = x,
                        .nfns = 1, .fn_names = s_objfn, .eval_id = "1:1" };
    snprintf(path, sizeof path, "%s/params.in", dir);
    assert_int_equal(dakota_params_write(path, &p, err, sizeof err), TS_OK);
    FILE *f = fopen(path, "r");
    char buf[2048];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    assert_string_equal(buf, s_dakota_std);
    unlink(path);
    double y[1];
    snprintf(path, sizeof path, "%s/results.out", dir);
    assert_int_equal(dakota_results_read(path, NULL, 1, s_objfn, 0, y, err, sizeof err),
                     TS_ENOTFOUND);
    assert_non_null(strstr(err, "results.out: the driver wrote no results file"));
    f = fopen(path, "w");
    fputs("  3.5 obj_fn\n", f);
    fclose(f);
    assert_int_equal(dakota_results_read(path, NULL, 1, s_objfn, 1, y, err, sizeof err), TS_OK);
    assert_true(y[0] == 3.5);
    f = fopen(path, "w");
    for (unsigned i = 0; i <= DAKOTA_RESULTS_MAX / 8; i++)
        fputs("1234567\n", f);
    fclose(f);
    assert_int_equal(dakota_results_read(path, NULL, 1, s_objfn, 0, y, err, sizeof err),
                     TS_ELIMIT);
    assert_non_null(strstr(err, "larger than"));
    unlink(path);
    snprintf(path, sizeof path, "%s/no/such/dir/params.in", dir);
    assert_int_equal(dakota_params_write(path, &p, err, sizeof err), TS_EIO);
    assert_non_null(strstr(err, "cannot create"));
    rmdir(dir);
}

static void a_results_file_that_is_not_a_file_is_refused_at_once(void **state)
{
    (void)state;
    char dir[] = "/tmp/test_dakota_io.XXXXXX", path[128], err[TS_ERRLEN];
    double y[1];
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/results.out", dir);
    /* a FIFO nobody writes: opening it to read would wait for ever (the
     * alarm turns such a hang into a failure of this test) */
    assert_int_equal(mkfifo(path, 0644), 0);
    alarm(20);
    assert_int_equal(dakota_results_read(path, "results.out", 1, s_objfn, 0, y, err, sizeof err),
                     TS_EINVAL);
    alarm(0);
    if (!strstr(err, "results.out is a FIFO, not a file"))
        fail_msg("err: %s", err);
    unlink(path);
    assert_int_equal(mkdir(path, 0755), 0);
    assert_int_equal(dakota_results_read(path, "results.out", 1, s_objfn, 0, y, err, sizeof err),
                     TS_EINVAL);
    if (!strstr(err, "results.out is a directory, not a file"))
        fail_msg("err: %s", err);
    rmdir(path);
    /* a device (a link to /dev/zero) is refused before it is read */
    assert_int_equal(symlink("/dev/zero", path), 0);
    assert_int_equal(dakota_results_read(path, "results.out", 1, s_objfn, 0, y, err, sizeof err),
                     TS_EINVAL);
    if (!strstr(err, "results.out is a device, not a file"))
        fail_msg("err: %s", err);
    unlink(path);
    rmdir(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(standard_file_is_byte_for_byte_dakotas),
        cmocka_unit_test(analysis_components_are_right_aligned_strings),
        cmocka_unit_test(aprepro_file_is_byte_for_byte_dakotas),
        cmocka_unit_test(default_17_digits_read_back_exactly),
        cmocka_unit_test(unwritable_names_are_refused),
        cmocka_unit_test(results_as_drivers_write_them),
        cmocka_unit_test(fail_anywhere_marks_a_failed_evaluation),
        cmocka_unit_test(wrong_counts_and_garbage_name_the_file_and_line),
        cmocka_unit_test(files_are_written_and_read),
        cmocka_unit_test(a_results_file_that_is_not_a_file_is_refused_at_once),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
