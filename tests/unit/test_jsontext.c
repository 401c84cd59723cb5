/* test_jsontext.c - the raw-text checks of JSON documents (base/jsontext.h):
 * a NUL character in a string or key, and text that is not UTF-8, named
 * by the string's JSON path and the byte; valid UTF-8 and an escaped
 * backslash before u0000 pass. */
#include "base/jsontext.h"

#include "base/err.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <string.h>

/* rc of json_text_check over text; its message into err */
static int s_check(const char *text, char *err, size_t errlen)
{
    err[0] = '\0';
    return json_text_check(text, strlen(text), err, errlen);
}

static void s_refused(const char *text, const char *msg)
{
    char err[TS_ERRLEN];
    if (s_check(text, err, sizeof err) != TS_EINVAL || !strstr(err, msg))
        fail_msg("%s: got '%s', want '%s'", text, err, msg);
}

static void valid_text_passes(void **state)
{
    char err[TS_ERRLEN];
    (void)state;
    assert_int_equal(s_check("{\"name\": \"plain\", \"n\": [1, 2, {\"k\": \"v\"}]}", err, sizeof err),
                     TS_OK);
    /* two-, three- and four-byte characters, the last ones of their ranges */
    assert_int_equal(s_check("{\"name\": \"caf\xc3\xa9 \xe2\x82\xac \xf0\x9d\x84\x9e \xef\xbf\xbd "
                             "\xf4\x8f\xbf\xbf \xed\x9f\xbf\"}", err, sizeof err), TS_OK);
    assert_int_equal(s_check("{\"k\\u00e9y\": \"a\\\\u0000b\"}", err, sizeof err), TS_OK);
}

static void nul_characters_are_refused(void **state)
{
    (void)state;
    s_refused("{\"name\": \"ab\\u0000cd\"}", "name holds \\u0000 (a NUL character, byte 12)");
    s_refused("{\"f\": [{\"name\": \"x\"}, {\"name\": \"\\u0000\"}]}", "f[1].name holds \\u0000");
    s_refused("{\"a\": {\"b\\u0000c\": 1}}", "a key of a holds \\u0000");
}

static void text_that_is_not_utf8_is_refused(void **state)
{
    (void)state;
    /* Latin-1 e-acute, as a file saved in a Western code page has it */
    s_refused("{\"description\": \"caf\xe9\"}",
              "description is not UTF-8 text (byte 0xe9 at byte 20): save the file as UTF-8");
    s_refused("{\"f\": [{\"name\": \"\x80\"}]}", "f[0].name is not UTF-8 text (byte 0x80");
    s_refused("{\"n\": \"\xc0\xaf\"}", "n is not UTF-8 text (byte 0xc0");         /* overlong '/' */
    s_refused("{\"n\": \"\xe0\x80\xaf\"}", "n is not UTF-8 text (byte 0xe0");     /* overlong */
    s_refused("{\"n\": \"\xed\xa0\x80\"}", "n is not UTF-8 text (byte 0xed");     /* a surrogate */
    s_refused("{\"n\": \"\xf4\x90\x80\x80\"}", "n is not UTF-8 text (byte 0xf4"); /* > U+10FFFF */
    s_refused("{\"n\": \"\xf5\x80\x80\x80\"}", "n is not UTF-8 text (byte 0xf5");
    s_refused("{\"n\": \"\xe2\x82\"}", "n is not UTF-8 text (byte 0xe2");         /* cut short */
    s_refused("{\"ke\xffy\": 1}", "a key of the top level is not UTF-8 text (byte 0xff");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(valid_text_passes),
        cmocka_unit_test(nul_characters_are_refused),
        cmocka_unit_test(text_that_is_not_utf8_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
