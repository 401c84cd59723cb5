/* test_tables.c - the text renderer works from JSON alone: unknown kinds
 * are refused, nulls print as "-", reports nest sections and notes, and
 * every kind the library produces renders; a value too long for its
 * fixed form prints in %g form, never cut. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/err.h"
#include "num/stats.h"
#include "core/tables.h"

static void unknown_kind_is_refused_and_writes_nothing(void **state)
{
    cJSON *j = cJSON_Parse("{\"kind\":\"frobnicate\"}");
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    (void)state;
    assert_int_equal(tables_render(j, f), TS_EINVAL);
    fclose(f);
    assert_int_equal(len, 0);
    free(buf);
    assert_null(tables_render_string(j));
    assert_int_equal(tables_render(NULL, stdout), TS_EINVAL);
    cJSON_Delete(j);
}

static void a_report_from_the_wire_renders_with_nulls_as_dashes(void **state)
{
    /* what the broker would send: hand-written JSON, no C structs behind it */
    const char *wire =
        "{\"kind\":\"report\",\"title\":\"Study x\",\"counts\":{\"rows\":3,\"with_result\":3,"
        "\"statuses\":{\"landed\":3}},\"sections\":["
        "{\"kind\":\"stats\",\"name\":\"latitude\",\"n\":1,\"mean\":33.6,\"sd\":null,\"var\":null,"
        "\"min\":33.6,\"max\":33.6,\"sum\":33.6,\"sumsq\":1128.96,\"ss\":0,\"se_mean\":null,\"se_sd\":null,"
        "\"intervals\":[{\"k\":1,\"lo\":null,\"hi\":null}]},"
        "{\"kind\":\"reliability\",\"n\":1109,\"inside\":1109,\"fraction\":1,\"conf\":0.95,"
        "\"lo\":0.99668,\"hi\":1,\"required\":0.9973,\"point_meets\":true,\"demonstrated\":false},"
        "{\"kind\":\"sn\",\"label\":\"SN(ntb 33.7)\",\"response\":\"latitude\",\"n\":3,\"value\":null,"
        "\"why\":\"the SN ratio is unbounded\"}],"
        "\"notes\":[\"2 rows have no result\"]}";
    cJSON *j = cJSON_Parse(wire);
    char *t;
    (void)state;
    assert_non_null(j);
    t = tables_render_string(j);
    assert_non_null(t);
    assert_non_null(strstr(t, "Study x"));
    assert_non_null(strstr(t, "Rows: 3, with a result: 3; landed 3"));
    assert_non_null(strstr(t, "Standard deviation:                  -"));
    assert_non_null(strstr(t, "Interval mean +- 1*st.dev.: (-, -)"));
    assert_non_null(strstr(t, "1109 of 1109 inside"));
    assert_non_null(strstr(t, "met by the fraction, but not demonstrated"));
    assert_non_null(strstr(t, "unavailable: the SN ratio is unbounded"));
    assert_non_null(strstr(t, "Note: 2 rows have no result"));
    assert_null(strstr(t, "nan"));
    free(t);
    cJSON_Delete(j);
}

/* every line of the description of data in four decimals, the standard
 * errors too (they printed 0.5 and 0.25 among 2.0000 and 1.0000) */
static void the_standard_errors_print_in_four_decimals_like_the_other_lines(void **state)
{
    const char *wire = "{\"kind\":\"stats\",\"name\":\"y\",\"n\":9,\"mean\":2,\"sd\":1.5,\"var\":2.25,"
                       "\"min\":0,\"max\":4,\"sum\":18,\"sumsq\":54,\"ss\":18,\"se_mean\":0.25,"
                       "\"se_sd\":0.5}";
    cJSON *j = cJSON_Parse(wire);
    char *t;
    (void)state;
    assert_non_null(j);
    t = tables_render_string(j);
    assert_non_null(t);
    assert_non_null(strstr(t, "Mean:                           2.0000\n"));
    assert_non_null(strstr(t, "Std. error of mean:             0.2500\n"));
    assert_non_null(strstr(t, "Std. error of st.dev.:          0.5000\n"));
    free(t);
    cJSON_Delete(j);
}

static void a_value_too_long_for_four_decimals_prints_in_g_form(void **state)
{
    /* 1e308 in %.4f is 314 characters: cut to the column's buffer it read
     * as -100000000000000001097906362944 (1e29, a number it is not) */
    const char *wire = "{\"kind\":\"stats\",\"name\":\"y\",\"n\":3,\"mean\":null,\"sd\":null,"
                       "\"var\":null,\"min\":-1e308,\"max\":1e308,\"sum\":null,\"sumsq\":null,"
                       "\"ss\":null,\"se_mean\":null,\"se_sd\":null,"
                       "\"percentiles\":[{\"p\":50,\"value\":-9.9e307}]}";
    cJSON *j = cJSON_Parse(wire);
    char *t;
    (void)state;
    assert_non_null(j);
    t = tables_render_string(j);
    assert_non_null(t);
    assert_non_null(strstr(t, "Minimum, maximum:              -1e+308 1e+308\n"));
    assert_non_null(strstr(t, "50% -9.9e+307"));
    assert_null(strstr(t, "00000000"));
    free(t);
    cJSON_Delete(j);
}

static void footprint_json_renders(void **state)
{
    stats_foot f;
    stats_foot_summary s;
    cJSON *j;
    char *t;
    (void)state;
    stats_foot_init(&f, 33.6, -106.65);
    stats_foot_add(&f, 33.7, -106.60);
    stats_foot_add(&f, 33.5, -106.70);
    stats_foot_add(&f, 33.62, -106.64);
    assert_int_equal(stats_foot_summarize(&f, &s, NULL, 0), TS_OK);
    j = stats_foot_json(&f, &s);
    t = tables_render_string(j);
    assert_non_null(strstr(t, "Landing footprint (3 points"));
    assert_non_null(strstr(t, "3-sigma ellipse"));
    assert_non_null(strstr(t, "miss distance"));
    free(t);
    cJSON_Delete(j);
}

/* A campaign's runs: a response name past 16 characters heads its columns
 * whole (peak_dynamic_pressure, not "peak_dynamic_pre"), the columns as
 * wide as the name. */
static void a_campaign_response_name_is_not_cut(void **state)
{
    (void)state;
    cJSON *j = cJSON_Parse(
        "{\"kind\":\"repeats\",\"group\":\"mc\",\"count\":1,"
        "\"responses\":[\"peak_dynamic_pressure\"],"
        "\"children\":[{\"name\":\"mc-seed1\",\"values\":[{\"n\":1000,\"mean\":100660,"
        "\"sd\":7900.15}]}],"
        "\"summary\":[{\"mean\":{\"average\":100660,\"sd\":0,\"se\":0},"
        "\"sd\":{\"average\":7900.15,\"sd\":0,\"se\":0}}]}");
    assert_non_null(j);
    char *t = tables_render_string(j);
    assert_non_null(t);
    assert_non_null(strstr(t, " peak_dynamic_pressure peak_dynamic_pressure\n"));
    assert_non_null(strstr(t, "                  mean                 sigma\n"));
    assert_non_null(strstr(t, " 1000                100660               7900.15\n"));
    free(t);
    cJSON_Delete(j);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(unknown_kind_is_refused_and_writes_nothing),
        cmocka_unit_test(a_report_from_the_wire_renders_with_nulls_as_dashes),
        cmocka_unit_test(the_standard_errors_print_in_four_decimals_like_the_other_lines),
        cmocka_unit_test(a_value_too_long_for_four_decimals_prints_in_g_form),
        cmocka_unit_test(footprint_json_renders),
        cmocka_unit_test(a_campaign_response_name_is_not_cut),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
