/* test_csv.c - the CSV reader: headers, quotes, comments, and errors that
 * name the line and the column. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/csv.h"
#include "base/err.h"

static void parses_header_rows_quotes_and_comments(void **state)
{
    const char *t = "# a comment\nrun, A ,\"B, quoted\",y\n\n1,1,2,7.5\r\n2,2,\"1\",-3e2\n# end\n3,1,1,4";
    csv_t *c = NULL;
    double y[3];
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(csv_parse(t, strlen(t), &c, err, sizeof err), TS_OK);
    assert_int_equal(csv_ncols(c), 4);
    assert_int_equal(csv_nrows(c), 3);
    assert_string_equal(csv_header(c, 1), "A");
    assert_string_equal(csv_header(c, 2), "B, quoted");
    assert_int_equal(csv_find(c, "a"), 1);
    assert_int_equal(csv_find(c, "4"), 3);
    assert_int_equal(csv_find(c, "9"), -1);
    assert_int_equal(csv_find(c, "nope"), -1);
    assert_int_equal(csv_line(c, 0), 4);
    assert_int_equal(csv_line(c, 2), 7);
    assert_int_equal(csv_column_double(c, 3, y, err, sizeof err), TS_OK);
    assert_true(y[0] == 7.5 && y[1] == -300 && y[2] == 4);
    assert_string_equal(csv_cell(c, 1, 2), "1");
    csv_destroy(&c);
    assert_null(c);
}

/* A spreadsheet's "CSV UTF-8" export starts with a byte order mark: it is
 * not part of the first column's name */
static void a_utf8_byte_order_mark_is_skipped(void **state)
{
    const char *t = "\xef\xbb\xbf" "a,b,y\r\n1,2,3.5\r\n";
    csv_t *c = NULL;
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(csv_parse(t, strlen(t), &c, err, sizeof err), TS_OK);
    assert_string_equal(csv_header(c, 0), "a");
    assert_int_equal(csv_find(c, "a"), 0);
    assert_int_equal(csv_line(c, 0), 2);
    csv_destroy(&c);
}

/* Old Mac files end their lines with a lone CR; CR, CRLF and LF read
 * alike, in one file too; a line end inside quotes stays in the field and
 * still counts as a file line */
static void cr_crlf_and_lf_line_ends_read_alike(void **state)
{
    const char *t = "a,b,y\r1,2,3.5\r# note\r\r2,\"two\rlines\",4\r\n3,\"x\",5 \r4,1,6\n5,1,7\r";
    csv_t *c = NULL;
    double y[5];
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(csv_parse(t, strlen(t), &c, err, sizeof err), TS_OK);
    assert_int_equal(csv_ncols(c), 3);
    assert_int_equal(csv_nrows(c), 5);
    assert_string_equal(csv_header(c, 2), "y");
    assert_int_equal(csv_column_double(c, 2, y, err, sizeof err), TS_OK);
    assert_true(y[0] == 3.5 && y[1] == 4 && y[2] == 5 && y[3] == 6 && y[4] == 7);
    assert_string_equal(csv_cell(c, 1, 1), "two\rlines");
    assert_string_equal(csv_cell(c, 2, 1), "x");
    assert_int_equal(csv_line(c, 0), 2);
    assert_int_equal(csv_line(c, 1), 5);
    assert_int_equal(csv_line(c, 2), 7);
    assert_int_equal(csv_line(c, 4), 9);
    csv_destroy(&c);
    /* a CR-ended file's errors name its lines */
    t = "a,y\r1,2\r2,x\r";
    assert_int_equal(csv_parse(t, strlen(t), &c, err, sizeof err), TS_OK);
    assert_int_equal(csv_column_double(c, 1, y, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "line 3, column 'y': 'x' is not a number"));
    csv_destroy(&c);
}

static void s_bad_parse(const char *t, const char *msg)
{
    csv_t *c = NULL;
    char err[TS_ERRLEN] = "";
    assert_int_equal(csv_parse(t, strlen(t), &c, err, sizeof err), TS_EINVAL);
    assert_null(c);
    if (!strstr(err, msg))
        fail_msg("expected '%s' in '%s'", msg, err);
}

static void s_bad_value(const char *t, const char *msg)
{
    csv_t *c = NULL;
    double y[8];
    char err[TS_ERRLEN] = "";
    assert_int_equal(csv_parse(t, strlen(t), &c, err, sizeof err), TS_OK);
    assert_int_equal(csv_column_double(c, 1, y, err, sizeof err), TS_EINVAL);
    if (!strstr(err, msg))
        fail_msg("expected '%s' in '%s'", msg, err);
    csv_destroy(&c);
}

static void refusals_name_line_and_column(void **state)
{
    (void)state;
    s_bad_parse("", "empty");
    s_bad_parse("# only a comment\n", "empty");
    s_bad_parse("a,b\n1,2\n3\n", "line 3 has 1 fields but the header has 2");
    s_bad_parse("a,a\n1,2\n", "'a' appears twice");
    s_bad_parse("a,,c\n", "header column 2 has no name");
    s_bad_parse("a,b\n1,\"2\n", "line 2: a quoted field is not closed");
    s_bad_parse("a;b;y\n1;1;3,2\n", "line 1: the header is one column 'a;b;y': fields are "
                "separated by commas here, and this file separates them with ';'");
    s_bad_parse("# tabs\na\tb\n1\t2\n", "line 2: the header is one column 'a\tb'");
    s_bad_value("a,y\n1,2\n2,abc\n", "line 3, column 'y': 'abc' is not a number");
    s_bad_value("a,y\n1,2\n2,inf\n", "line 3, column 'y': 'inf' is not a finite number");
    s_bad_value("a,y\n1,nan\n", "line 2, column 'y': 'nan' is not a finite number");
    s_bad_value("a,y\n1,\n", "line 2, column 'y': the cell is empty");
    /* strtod reads C's hexadecimal numbers; a CSV's numbers are decimal */
    s_bad_value("a,y\n1,0x10\n", "line 2, column 'y': '0x10' is not a decimal number");
    s_bad_value("a,y\n1,-0X1p3\n", "line 2, column 'y': '-0X1p3' is not a decimal number");
}

static void random_bytes_never_crash_the_reader(void **state)
{
    /* bytes drawn from a small alphabet of CSV-significant characters */
    static const char alpha[] = "a1,\"\n\r #.-e\t";
    unsigned long x = 12345;
    char buf[200];
    (void)state;
    for (int k = 0; k < 3000; k++) {
        size_t n = (size_t)(k % 199) + 1;
        csv_t *c = NULL;
        int rc;
        for (size_t i = 0; i < n; i++) {
            x = x * 6364136223846793005UL + 1442695040888963407UL;
            buf[i] = alpha[(x >> 33) % (sizeof alpha - 1)];
        }
        rc = csv_parse(buf, n, &c, NULL, 0);
        assert_true(rc == TS_OK || rc == TS_EINVAL);
        if (rc == TS_OK) {
            double *v = malloc((csv_nrows(c) + 1) * sizeof *v);
            for (size_t col = 0; col < csv_ncols(c); col++)
                (void)csv_column_double(c, col, v, NULL, 0);
            free(v);
        }
        csv_destroy(&c);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(parses_header_rows_quotes_and_comments),
        cmocka_unit_test(a_utf8_byte_order_mark_is_skipped),
        cmocka_unit_test(cr_crlf_and_lf_line_ends_read_alike),
        cmocka_unit_test(refusals_name_line_and_column),
        cmocka_unit_test(random_bytes_never_crash_the_reader),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
