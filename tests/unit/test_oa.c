/* test_oa.c - the orthogonal-array catalogue: L9, L27 and L8 equal the
 * report's Table 2.3, Figure 2.10 and Table 2.4 entry for entry; every
 * array has strength 2; lookup, choice and refusals. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "num/oa.h"

#include <string.h>

/* Table 2.3 (L9), rows. */
static const char *const s_table_2_3[9] = {
    "1111", "1222", "1333", "2123", "2231", "2312", "3132", "3213", "3321",
};

/* Figure 2.10 (L27), columns A..M as printed (experiments 1..27). */
static const char *const s_figure_2_10[13] = {
    "111111111222222222333333333", /* A */
    "111222333111222333111222333", /* B */
    "111222333222333111333111222", /* C */
    "111222333333111222222333111", /* D */
    "123123123123123123123123123", /* E */
    "123123123231231231312312312", /* F */
    "123123123312312312231231231", /* G */
    "123231312123231312123231312", /* H */
    "123231312231312123312123231", /* I */
    "123231312312123231231312123", /* J */
    "123312231123312231123312231", /* K */
    "123312231231123312312231123", /* L */
    "123312231312231123231123312", /* M */
};

/* Table 2.4 (L8), columns 1..7 (trials 1..8). */
static const char *const s_table_2_4[7] = {
    "11112222", "11221122", "11222211", "12121212", "12122121", "12211221", "12212112",
};

static oa_t *s_new(const char *name)
{
    oa_t *a = NULL;
    char err[TS_ERRLEN];
    int rc = oa_new(name, &a, err, sizeof err);
    if (rc)
        fail_msg("oa_new(%s): %s", name, err);
    return a;
}

static void l9_equals_table_2_3(void **state)
{
    (void)state;
    oa_t *a = s_new("L9");
    assert_int_equal(a->runs, 9);
    assert_int_equal(a->ncols, 4);
    for (int r = 0; r < 9; r++)
        for (int c = 0; c < 4; c++)
            assert_int_equal(oa_at(a, r, c) + 1, s_table_2_3[r][c] - '0');
    oa_destroy(&a);
    assert_null(a);
}

static void l27_equals_figure_2_10(void **state)
{
    (void)state;
    oa_t *a = s_new("L27");
    assert_int_equal(a->runs, 27);
    assert_int_equal(a->ncols, 13);
    for (int c = 0; c < 13; c++)
        for (int r = 0; r < 27; r++)
            assert_int_equal(oa_at(a, r, c) + 1, s_figure_2_10[c][r] - '0');
    oa_destroy(&a);
}

static void l8_equals_table_2_4(void **state)
{
    (void)state;
    oa_t *a = s_new("L8");
    for (int c = 0; c < 7; c++)
        for (int r = 0; r < 8; r++)
            assert_int_equal(oa_at(a, r, c) + 1, s_table_2_4[c][r] - '0');
    oa_destroy(&a);
}

/* The recursion: L81's block 1 repeats each L27 column three times after
 * the block column, and L27 is built from L9 the same way. */
static void l81_is_built_from_l27(void **state)
{
    (void)state;
    oa_t *a = s_new("L81"), *b = s_new("L27");
    assert_int_equal(a->ncols, 40);
    for (int r = 0; r < 81; r++)
        assert_int_equal(oa_at(a, r, 0), r / 27);
    for (int r = 0; r < 27; r++)
        for (int j = 0; j < 13; j++)
            for (int t = 0; t < 3; t++)
                assert_int_equal(oa_at(a, r, 3 * j + 1 + t), oa_at(b, r, j));
    oa_destroy(&a);
    oa_destroy(&b);
}

static void every_array_has_strength_2(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    assert_true(oa_catalogue_count() >= 18);
    for (size_t i = 0; i < oa_catalogue_count(); i++) {
        const oa_info *e = oa_catalogue_at(i);
        oa_t *a = s_new(e->name);
        int by[6] = { 0 };
        assert_int_equal(a->runs, e->runs);
        assert_int_equal(a->ncols, e->ncols);
        for (int c = 0; c < a->ncols; c++)
            by[a->col_levels[c]]++;
        for (int L = 2; L <= 5; L++)
            assert_int_equal(by[L], e->ncols_by_level[L]);
        if (oa_check_strength2(a, err, sizeof err) != TS_OK)
            fail_msg("%s: %s", e->display, err);
        oa_destroy(&a);
    }
}

static void the_catalogue_holds_the_issue_list(void **state)
{
    (void)state;
    static const char *const want[] = {
        "L4(2^3)", "L8(2^7)", "L12(2^11)", "L16(2^15)", "L32(2^31)", "L64(2^63)", "L9(3^4)",
        "L27(3^13)", "L81(3^40)", "L16(4^5)", "L64(4^21)", "L25(5^6)", "L18(2^1 3^7)",
        "L36(2^11 3^12)", "L36(2^3 3^13)", "L32(2^1 4^9)", "L50(2^1 5^11)", "L54(2^1 3^25)",
    };
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++)
        if (!oa_catalogue_find(want[i]))
            fail_msg("%s is not in the catalogue", want[i]);
    assert_non_null(oa_catalogue_find("l27"));
    assert_non_null(oa_catalogue_find("L36 (2^3 3^13)"));
}

static void strength_check_catches_a_broken_array(void **state)
{
    (void)state;
    char err[TS_ERRLEN];
    oa_t *a = s_new("L27");
    a->cells[5 * a->ncols + 7] = (unsigned char)((a->cells[5 * a->ncols + 7] + 1) % 3);
    assert_int_equal(oa_check_strength2(a, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "column 8"));
    oa_destroy(&a);
}

static void unknown_array_is_refused_with_the_list(void **state)
{
    (void)state;
    oa_t *a = (oa_t *)1;
    char err[TS_ERRLEN];
    assert_int_equal(oa_new("L7", &a, err, sizeof err), TS_ENOTFOUND);
    assert_null(a);
    assert_non_null(strstr(err, "unknown array 'L7'"));
    assert_non_null(strstr(err, "L27"));
    assert_null(oa_catalogue_find("L7"));
}

static void choose_picks_the_smallest_array(void **state)
{
    (void)state;
    int n9[6] = { 0, 0, 0, 9, 0, 0 }, n4[6] = { 0, 0, 0, 4, 0, 0 };
    int n7b[6] = { 0, 0, 7, 0, 0, 0 }, mix[6] = { 0, 0, 1, 7, 0, 0 };
    int n14[6] = { 0, 0, 0, 14, 0, 0 }, q4[6] = { 0, 0, 0, 0, 5, 0 }, big[6] = { 0, 0, 0, 41, 0, 0 };
    assert_string_equal(oa_choose(n9)->name, "L27");
    assert_string_equal(oa_choose(n4)->name, "L9");
    assert_string_equal(oa_choose(n7b)->name, "L8");
    assert_string_equal(oa_choose(mix)->name, "L18");
    assert_string_equal(oa_choose(n14)->name, "L54");
    assert_string_equal(oa_choose(q4)->name, "L16_4");
    assert_null(oa_choose(big));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(l9_equals_table_2_3),
        cmocka_unit_test(l27_equals_figure_2_10),
        cmocka_unit_test(l8_equals_table_2_4),
        cmocka_unit_test(l81_is_built_from_l27),
        cmocka_unit_test(every_array_has_strength_2),
        cmocka_unit_test(the_catalogue_holds_the_issue_list),
        cmocka_unit_test(strength_check_catches_a_broken_array),
        cmocka_unit_test(unknown_array_is_refused_with_the_list),
        cmocka_unit_test(choose_picks_the_smallest_array),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
