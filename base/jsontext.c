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

int json_text_nul(const char *text, size_t len, char *err, size_t errlen)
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
            size_t b = ++i, nul = (size_t)-1;
            for (; i < len && text[i] != '"'; i++) {
                if (text[i] == '\0' && nul == (size_t)-1)
                    nul = i;
                else if (text[i] == '\\' && i + 1 < len) {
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
            i++;
        } else {
            i++;
        }
    }
    return TS_OK;
}
