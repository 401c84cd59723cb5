/* test_export.c - the export's column selection: the default columns,
 * --columns (order, an input by its bare name, an output winning a clash,
 * an unknown name named with the columns there are), --varying's mask. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/err.h"
#include "base/dtoa.h"
#include "client/export.h"

static void s_names(proto_rows *r)
{
    assert_int_equal(proto_rows_alloc(r, 0, 3, 2, 0), TS_OK);
    proto_rows_set_in_name(r, 0, "mass");
    proto_rows_set_in_name(r, 1, "drag");
    proto_rows_set_in_name(r, 2, "latitude"); /* also an output */
    proto_rows_set_out_name(r, 0, "latitude");
    proto_rows_set_out_name(r, 1, "peak_g");
}

static void default_columns_and_varying(void **state)
{
    proto_rows r;
    export_col *c;
    size_t n;
    char err[TS_ERRLEN];
    (void)state;
    memset(&r, 0, sizeof r);
    s_names(&r);
    assert_int_equal(export_columns(&r, NULL, NULL, &c, &n, err, sizeof err), TS_OK);
    assert_int_equal(n, 8);
    assert_string_equal(c[0].name, "row");
    assert_string_equal(c[2].name, "reason");
    assert_string_equal(c[3].name, "in.mass");
    assert_int_equal(c[5].kind, EXPORT_IN);
    assert_string_equal(c[6].name, "latitude");
    assert_int_equal(c[6].kind, EXPORT_OUT);
    free(c);
    const unsigned char vary[3] = {0, 1, 0};
    export_opts o = {NULL, 1};
    assert_int_equal(export_columns(&r, &o, vary, &c, &n, err, sizeof err), TS_OK);
    assert_int_equal(n, 6);
    assert_string_equal(c[3].name, "in.drag");
    assert_string_equal(c[4].name, "latitude");
    free(c);
    proto_rows_clear(&r);
}

static void named_columns(void **state)
{
    proto_rows r;
    export_col *c;
    size_t n;
    char err[TS_ERRLEN];
    (void)state;
    memset(&r, 0, sizeof r);
    s_names(&r);
    export_opts o = {"peak_g,mass,latitude,in.latitude,row", 0};
    assert_int_equal(export_columns(&r, &o, NULL, &c, &n, err, sizeof err), TS_OK);
    assert_int_equal(n, 5);
    assert_string_equal(c[0].name, "peak_g");
    assert_string_equal(c[1].name, "in.mass"); /* bare input name */
    assert_int_equal(c[1].j, 0);
    assert_int_equal(c[2].kind, EXPORT_OUT); /* the output wins the bare name */
    assert_int_equal(c[3].kind, EXPORT_IN);
    assert_int_equal(c[3].j, 2);
    assert_int_equal(c[4].kind, EXPORT_ROW);
    free(c);
    export_opts bad = {"mass,nope", 0};
    assert_int_equal(export_columns(&r, &bad, NULL, &c, &n, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "no column 'nope'"));
    assert_non_null(strstr(err, "in.drag, in.latitude, latitude, peak_g"));
    assert_null(c);
    export_opts empty = {"mass,,drag", 0};
    assert_int_equal(export_columns(&r, &empty, NULL, &c, &n, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "empty name"));
    /* a column named twice, in two spellings of one input too */
    export_opts twice = {"latitude,row,latitude", 0}, spelt = {"drag,in.drag", 0};
    assert_int_equal(export_columns(&r, &twice, NULL, &c, &n, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "names the column latitude twice"));
    assert_null(c);
    assert_int_equal(export_columns(&r, &spelt, NULL, &c, &n, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "names the column in.drag twice"));
    assert_null(c);
    proto_rows_clear(&r);
}

static void numbers_for_csv_and_json(void **state)
{
    char b[DTOA_BUFSIZE + 8];
    (void)state;
    assert_int_equal(export_number(0.1, b, 0), 3);
    assert_string_equal(b, "0.1");
    assert_int_equal(export_number(NAN, b, 0), 0);
    assert_string_equal(b, "");
    assert_int_equal(export_number(NAN, b, 1), 4);
    assert_string_equal(b, "null");
    export_number(INFINITY, b, 1);
    assert_string_equal(b, "null");
    export_number(-INFINITY, b, 0);
    assert_string_equal(b, "-inf");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(default_columns_and_varying),
        cmocka_unit_test(named_columns),
        cmocka_unit_test(numbers_for_csv_and_json),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
