/* jsontext.c - the raw-text checks of jsontext.h: a JSON lexer that
 * keeps the path of the string it is in. One frame per open object or
 * array: its kind, the index of its current element, and the length of
 * its own path in path[]. */
#include "base/jsontext.h"

#include "base/err.h"

#include <stdio.h>
#include <string.h>

typedef struct {
    char kind; /* '{' or '[' */
    unsigned short plen;
    int idx;
} s_frame;

static void s_elem(char *path, size_t cap, const s_frame *f)
{
    size_t l = f->plen < cap ? f->plen : cap - 1;
    if (f->kind == '[')
        snprintf(path + l, cap - l, "[%d]", f->idx);
    else
        path[l] = '\0';
}

/* The length of the UTF-8 sequence at p (avail bytes there), 0 when it is
 * not one: a stray continuation byte, a sequence cut short, an overlong
 * form, a surrogate (U+D800..U+DFFF) or past U+10FFFF (RFC 3629). */
static size_t s_utf8_len(const unsigned char *p, size_t avail)
{
    size_t n = p[0] >= 0xf0 ? 4 : p[0] >= 0xe0 ? 3 : p[0] >= 0xc0 ? 2 : 0;
    if (n == 0 || p[0] >= 0xf5 || p[0] == 0xc0 || p[0] == 0xc1 || avail < n)
        return 0;
    for (size_t k = 1; k < n; k++)
        if ((p[k] & 0xc0) != 0x80)
            return 0;
    if ((p[0] == 0xe0 && p[1] < 0xa0) || (p[0] == 0xed && p[1] >= 0xa0) ||
        (p[0] == 0xf0 && p[1] < 0x90) || (p[0] == 0xf4 && p[1] >= 0x90))
        return 0;
    return n;
}

int json_text_check(const char *text, size_t len, char *err, size_t errlen)
{
    s_frame st[JSON_TEXT_MAX_DEPTH + 1];
    char path[256] = "";
    size_t depth = 0, i = 0;
    int want_key = 0;
    while (i < len) {
        char c = text[i];
        s_frame *top = depth ? &st[depth - 1] : NULL;
        if (c == '\0')
            return ts_err(err, errlen, TS_EINVAL,
                          "the JSON text holds a NUL byte (byte %zu), which tsimoa cannot keep; "
                          "remove it", i);
        if (c == '{' || c == '[') {
            if (depth > JSON_TEXT_MAX_DEPTH)
                return ts_err(err, errlen, TS_EINVAL,
                              "the JSON text nests deeper than %d objects and arrays",
                              JSON_TEXT_MAX_DEPTH);
            st[depth].kind = c;
            st[depth].idx = 0;
            st[depth].plen = (unsigned short)strlen(path);
            s_elem(path, sizeof path, &st[depth]);
            depth++;
            want_key = c == '{';
            i++;
        } else if (c == '}' || c == ']') {
            if (depth) {
                depth--;
                path[st[depth].plen < sizeof path ? st[depth].plen : sizeof path - 1] = '\0';
            }
            i++;
        } else if (c == ',') {
            if (top) {
                top->idx++;
                s_elem(path, sizeof path, top);
                want_key = top->kind == '{';
            }
            i++;
        } else if (c == ':') {
            want_key = 0;
            i++;
        } else if (c == '"') {
            size_t b = ++i, nul = (size_t)-1, bad = (size_t)-1;
            for (; i < len && text[i] != '"'; i++) {
                if (text[i] == '\0' && nul == (size_t)-1)
                    nul = i;
                else if ((unsigned char)text[i] >= 0x80) {
                    size_t k = s_utf8_len((const unsigned char *)text + i, len - i);
                    if (k)
                        i += k - 1;
                    else if (bad == (size_t)-1)
                        bad = i;
                } else if (text[i] == '\\' && i + 1 < len) {
                    /* \u0000 is a NUL; in \\u0000 the backslash is escaped */
                    if (text[i + 1] == 'u' && i + 5 < len && memcmp(text + i + 2, "0000", 4) == 0 &&
                        nul == (size_t)-1)
                        nul = i;
                    i++;
                }
            }
            if (want_key && top) {
                size_t l = strlen(path);
                snprintf(path + l, sizeof path - l, "%s%.*s", l ? "." : "", (int)(i - b), text + b);
            }
            if (nul != (size_t)-1) {
                const char *what = text[nul] ? "\\u0000" : "a raw 0 byte";
                if (want_key && top) {
                    size_t l = top->plen < sizeof path ? top->plen : sizeof path - 1;
                    path[l] = '\0';
                    return ts_err(err, errlen, TS_EINVAL,
                                  "a key of %s holds %s (a NUL character, byte %zu), which "
                                  "tsimoa cannot keep; remove it",
                                  l ? path : "the top level", what, nul);
                }
                return ts_err(err, errlen, TS_EINVAL,
                              "%s holds %s (a NUL character, byte %zu), which tsimoa cannot "
                              "keep; remove it", *path ? path : "a string", what, nul);
            }
            if (bad != (size_t)-1) {
                unsigned byte = (unsigned char)text[bad];
                if (want_key && top) {
                    size_t l = top->plen < sizeof path ? top->plen : sizeof path - 1;
                    path[l] = '\0';
                    return ts_err(err, errlen, TS_EINVAL,
                                  "a key of %s is not UTF-8 text (byte 0x%02x at byte %zu): save "
                                  "the file as UTF-8", l ? path : "the top level", byte, bad);
                }
                return ts_err(err, errlen, TS_EINVAL,
                              "%s is not UTF-8 text (byte 0x%02x at byte %zu): save the file as "
                              "UTF-8", *path ? path : "a string", byte, bad);
            }
            i++;
        } else {
            i++;
        }
    }
    return TS_OK;
}
