/* hostile_gen.c - see hostile_gen.h. */
#include "tests/tools/lib/hostile_gen.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- a small deterministic generator (xorshift64*) ------------------ */

uint64_t hg_rng = 88172645463325252ULL;

uint64_t hg_rand(void)
{
    hg_rng ^= hg_rng >> 12;
    hg_rng ^= hg_rng << 25;
    hg_rng ^= hg_rng >> 27;
    return hg_rng * 2685821657736338717ULL;
}

size_t hg_below(size_t n)
{
    return n ? (size_t)(hg_rand() % n) : 0;
}

/* ---- growing text buffer -------------------------------------------- */


void hg_put(hg_buf *b, const char *s, size_t n)
{
    if (b->len + n + 1 > b->cap) {
        size_t nc = (b->cap ? b->cap : 256);
        while (nc < b->len + n + 1)
            nc *= 2;
        b->p = realloc(b->p, nc);
        if (!b->p) {
            fprintf(stderr, "hostile: out of memory\n");
            exit(1);
        }
        b->cap = nc;
    }
    memcpy(b->p + b->len, s, n);
    b->len += n;
    b->p[b->len] = '\0';
}

void hg_puts(hg_buf *b, const char *s)
{
    hg_put(b, s, strlen(s));
}

/* ---- mutations on the JSON tree --------------------------------------- */

/* Collect every item of the tree (objects' members and array elements). */
static void s_collect(cJSON *j, cJSON **all, size_t *n, size_t max)
{
    for (cJSON *c = j ? j->child : NULL; c && *n < max; c = c->next) {
        all[(*n)++] = c;
        s_collect(c, all, n, max);
    }
}

/* The item whose child c is (root itself if c is a top-level member). */
static cJSON *s_parent_of(cJSON *j, const cJSON *c)
{
    for (cJSON *k = j ? j->child : NULL; k; k = k->next) {
        if (k == c)
            return j;
        cJSON *p = s_parent_of(k, c);
        if (p)
            return p;
    }
    return NULL;
}

static const char *const s_bad_values[] = {
    "null", "true", "false", "0", "-1", "1.5", "\"\"", "\"x\"", "[]", "{}", "[1,2]",
    "{\"a\":1}", "\"0\"", "\"-1\"", "\"01\"", "\"18446744073709551616\"", "\"1e3\"",
    "18446744073709551616", "-9223372036854775809", "1e308", "-1e308", "4.9e-324",
    "\"\\u0000\"", "\"\\ud800\"", "9007199254740993",
};
#define N_BAD_VALUES (sizeof s_bad_values / sizeof s_bad_values[0])

static const char *const s_nonfinite[] = { "NaN", "nan", "Infinity", "-Infinity", "inf",
                                           "1e999", "-1e999", "1e400" };

/* Replace one random item's value by raw text (the placeholder trick: the
 * item becomes a unique string, printed, then substituted). */
static int s_replace_raw(cJSON *root, const char *raw, hg_buf *out)
{
    cJSON *all[4096];
    size_t n = 0;
    char *txt, *at;
    const char *ph = "\"@@HOSTILE@@\"";

    s_collect(root, all, &n, 4096);
    if (!n)
        return -1;
    cJSON *it = all[hg_below(n)];
    cJSON *parent = s_parent_of(root, it);
    cJSON *rep = cJSON_CreateString("@@HOSTILE@@");
    if (!rep || !parent) {
        cJSON_Delete(rep);
        return -1;
    }
    cJSON_ReplaceItemViaPointer(parent, it, rep);
    txt = cJSON_PrintUnformatted(root);
    if (!txt)
        return -1;
    at = strstr(txt, ph);
    if (!at) {
        cJSON_free(txt);
        return -1;
    }
    hg_put(out, txt, (size_t)(at - txt));
    hg_puts(out, raw);
    hg_puts(out, at + strlen(ph));
    cJSON_free(txt);
    return 0;
}

void hg_digits(hg_buf *b, size_t n)
{
    hg_puts(b, hg_below(2) ? "-" : "");
    hg_put(b, "9", 1);
    for (size_t i = 1; i < n; i++) {
        char d = (char)('0' + hg_below(10));
        hg_put(b, &d, 1);
    }
    if (hg_below(2))
        hg_puts(b, ".5e3");
}

static void s_nest(hg_buf *b, size_t depth, int obj)
{
    for (size_t i = 0; i < depth; i++)
        hg_puts(b, obj ? "{\"a\":" : "[");
    hg_puts(b, "1");
    for (size_t i = 0; i < depth; i++)
        hg_puts(b, obj ? "}" : "]");
}

/* One protocol-level mutation of template text t into out. */
void hg_mutate(const char *t, hg_buf *out)
{
    size_t tl = strlen(t);
    cJSON *root = cJSON_Parse(t);
    int op = (int)hg_below(14);
    hg_buf tmp = { 0 };
    char *txt;

    out->len = 0;
    if (!root) {
        hg_put(out, t, tl);
        return;
    }
    switch (op) {
    case 0: /* truncated */
        hg_put(out, t, 1 + hg_below(tl - 1));
        break;
    case 1: { /* invalid JSON: a byte inserted */
        static const char junk[] = "{}[],:\"\\x 0-.e";
        size_t at = hg_below(tl);
        char c = hg_below(4) ? junk[hg_below(sizeof junk - 1)] : (char)hg_below(256);
        hg_put(out, t, at);
        hg_put(out, &c, 1);
        hg_put(out, t + at, tl - at);
        break;
    }
    case 2: /* a value of the wrong type */
        if (s_replace_raw(root, s_bad_values[hg_below(N_BAD_VALUES)], out))
            hg_put(out, t, tl - 1);
        break;
    case 3: { /* a field missing: top-level keys most of the time */
        cJSON *all[4096], *victim = NULL;
        size_t n = 0;
        if (hg_below(3)) {
            for (cJSON *c = root->child; c; c = c->next)
                all[n++] = c;
        } else {
            s_collect(root, all, &n, 4096);
        }
        if (n)
            victim = all[hg_below(n)];
        if (victim)
            cJSON_Delete(cJSON_DetachItemViaPointer(s_parent_of(root, victim), victim));
        txt = cJSON_PrintUnformatted(root);
        hg_puts(out, txt ? txt : "{");
        cJSON_free(txt);
        break;
    }
    case 4: { /* an extra field */
        char key[32];
        snprintf(key, sizeof key, "x%u", (unsigned)hg_below(1000));
        cJSON_AddNumberToObject(root, key, (double)hg_below(100));
        txt = cJSON_PrintUnformatted(root);
        hg_puts(out, txt ? txt : "{");
        cJSON_free(txt);
        break;
    }
    case 5: /* NaN / Inf */
        if (s_replace_raw(root, s_nonfinite[hg_below(8)], out))
            hg_put(out, t, tl - 1);
        break;
    case 6: /* 63+ digit number */
        hg_digits(&tmp, 63 + hg_below(300));
        if (s_replace_raw(root, tmp.p, out))
            hg_put(out, t, tl - 1);
        break;
    case 7: /* deep nesting */
        s_nest(&tmp, 100 + hg_below(5000), (int)hg_below(2));
        if (s_replace_raw(root, tmp.p, out))
            hg_put(out, t, tl - 1);
        break;
    case 8: { /* version */
        /* 2: a peer of the previous version */
        static const char *const v[] = { "0", "1", "2", "\"3\"", "2.5", "-1", "1e300", "null",
                                         "999999999999" };
        cJSON *vi = cJSON_GetObjectItemCaseSensitive(root, "v");
        if (vi)
            cJSON_ReplaceItemViaPointer(root, vi, cJSON_CreateString("@@V@@"));
        txt = cJSON_PrintUnformatted(root);
        char *at = txt ? strstr(txt, "\"@@V@@\"") : NULL;
        if (at) {
            hg_put(out, txt, (size_t)(at - txt));
            hg_puts(out, v[hg_below(9)]);
            hg_puts(out, at + 7);
        } else {
            hg_puts(out, "{\"type\":\"ping\"}"); /* no version at all */
        }
        cJSON_free(txt);
        break;
    }
    case 9: { /* unknown type */
        static const char *const ty[] = { "", "PING", "frobnicate", "ping ", "pong", "error",
                                          "state", "tables", "submitted", "unknown" };
        char name[96];
        cJSON *ti = cJSON_GetObjectItemCaseSensitive(root, "type");
        if (hg_below(3) == 0)
            snprintf(name, sizeof name, "t%016" PRIx64, hg_rand());
        else
            snprintf(name, sizeof name, "%s", ty[hg_below(10)]);
        if (ti)
            cJSON_ReplaceItemViaPointer(root, ti, cJSON_CreateString(name));
        txt = cJSON_PrintUnformatted(root);
        hg_puts(out, txt ? txt : "{");
        cJSON_free(txt);
        break;
    }
    case 10: { /* trailing bytes */
        static const char *const tr[] = { "x", " {}", "{\"v\":2,\"type\":\"ping\"}", "]", "\n\n1",
                                          "\x00", "//", "," };
        const char *s = tr[hg_below(8)];
        hg_put(out, t, tl);
        hg_put(out, s, *s ? strlen(s) : 1);
        break;
    }
    case 11: { /* NUL or invalid UTF-8 inside the text */
        static const char *const bad[] = { "\xff", "\xc3\x28", "\xed\xa0\x80", "\xf8\x88\x80\x80\x80",
                                           "\x01", "\x7f\x00" };
        size_t at = 1 + hg_below(tl - 2);
        const char *b = bad[hg_below(6)];
        hg_put(out, t, at);
        hg_put(out, b, strlen(b) ? strlen(b) : 1);
        hg_put(out, t + at, tl - at);
        break;
    }
    case 12: /* not an object at all */
        switch (hg_below(5)) {
        case 0: hg_puts(out, "[]"); break;
        case 1: hg_puts(out, "\"ping\""); break;
        case 2: hg_puts(out, "null"); break;
        case 3: hg_puts(out, ""); break;
        default: hg_digits(out, 64 + hg_below(64)); break;
        }
        break;
    default: { /* random bytes */
        size_t n = 1 + hg_below(200);
        for (size_t i = 0; i < n; i++) {
            char c = (char)hg_below(256);
            hg_put(out, &c, 1);
        }
        break;
    }
    }
    cJSON_Delete(root);
    free(tmp.p);
}

/* ---- absurd studies --------------------------------------------------- */

/* Find the first item named key anywhere in the tree. */
static cJSON *s_find(cJSON *j, const char *key)
{
    for (cJSON *c = j ? j->child : NULL; c; c = c->next) {
        if (c->string && strcmp(c->string, key) == 0)
            return c;
        cJSON *d = s_find(c, key);
        if (d)
            return d;
    }
    return NULL;
}

static void s_set_num(cJSON *parent_item, double v)
{
    if (parent_item && cJSON_IsNumber(parent_item))
        cJSON_SetNumberValue(parent_item, v);
}

/* A submit frame with an absurd variant of spec; returns its category. */
const char *hg_absurd(const cJSON *spec, hg_buf *out)
{
    cJSON *s = cJSON_Duplicate(spec, 1), *msg = cJSON_CreateObject(), *it;
    const char *cat = NULL;
    char name[64];
    char *txt;

    out->len = 0;
    for (int tries = 0; tries < 20 && !cat; tries++) {
        switch (hg_below(9)) {
        case 0: /* 10^12 rows or more */
            if ((it = s_find(s, "samples"))) {
                s_set_num(it, hg_below(2) ? 1e12 : 1e12 * (double)(1 + hg_below(1000)));
                cat = "rows 1e12";
            }
            break;
        case 1:
            if ((it = s_find(s, "samples"))) {
                static const double v[] = { 0, -1, -1e9, 0.5, 1e300 };
                s_set_num(it, v[hg_below(5)]);
                cat = "samples 0 or negative";
            }
            break;
        case 2: /* sigma < 0 */
            if ((it = s_find(s, "sigma")) && cJSON_IsNumber(it)) {
                s_set_num(it, -(double)(1 + hg_below(1000)) / 7.0);
                cat = "sigma < 0";
            }
            break;
        case 3: { /* an unknown factor */
            cJSON *f = s_find(s, "factors");
            if (f && cJSON_IsArray(f) && f->child) {
                cJSON *nf = cJSON_Duplicate(f->child, 1);
                cJSON *nm = cJSON_GetObjectItemCaseSensitive(nf, "name");
                snprintf(name, sizeof name, "no_such_input_%u", (unsigned)hg_below(100000));
                if (nm)
                    cJSON_ReplaceItemViaPointer(nf, nm, cJSON_CreateString(name));
                else
                    cJSON_AddStringToObject(nf, "name", name);
                cJSON_AddItemToArray(f, nf);
                cat = "unknown factor";
            }
            break;
        }
        case 4: /* unknown kind */
            if ((it = cJSON_GetObjectItemCaseSensitive(s, "kind"))) {
                snprintf(name, sizeof name, "kind%u", (unsigned)hg_below(100000));
                cJSON_ReplaceItemViaPointer(s, it, cJSON_CreateString(name));
                cat = "unknown kind";
            }
            break;
        case 5: /* unknown model */
            if ((it = cJSON_GetObjectItemCaseSensitive(s, "model"))) {
                snprintf(name, sizeof name, "model%u", (unsigned)hg_below(100000));
                cJSON_ReplaceItemViaPointer(s, it, cJSON_CreateString(name));
                cat = "unknown model";
            }
            break;
        case 6: { /* more factors than the array has columns: an L4 with many */
            cJSON *f = s_find(s, "factors");
            if (f && cJSON_IsArray(f) && f->child) {
                cJSON_DeleteItemFromObjectCaseSensitive(s, "kind");
                cJSON_AddStringToObject(s, "kind", "oa");
                cJSON_DeleteItemFromObjectCaseSensitive(s, "array");
                cJSON_AddStringToObject(s, "array", "L4");
                size_t extra = 4 + hg_below(60);
                for (size_t i = 0; i < extra; i++)
                    cJSON_AddItemToArray(f, cJSON_Duplicate(f->child, 1));
                cat = "more factors than columns";
            }
            break;
        }
        case 7: /* spec not an object / empty */
            cJSON_Delete(s);
            s = hg_below(2) ? cJSON_CreateObject() : cJSON_CreateArray();
            cat = "empty spec";
            break;
        default: /* factors of the wrong shape */
            if ((it = s_find(s, "factors"))) {
                cJSON *p = s;
                cJSON_DeleteItemFromObjectCaseSensitive(p, "factors");
                cJSON_AddItemToObject(p, "factors", hg_below(2) ? cJSON_CreateString("all")
                                                               : cJSON_CreateNumber(-3));
                cat = "factors not a list";
            }
            break;
        }
    }
    if (!cat) {
        cJSON_Delete(s);
        s = cJSON_CreateObject();
        cat = "empty spec";
    }
    cJSON_AddNumberToObject(msg, "v", 1);
    cJSON_AddStringToObject(msg, "type", "submit");
    cJSON_AddItemToObject(msg, "spec", s);
    txt = cJSON_PrintUnformatted(msg);
    hg_puts(out, txt ? txt : "{}");
    cJSON_free(txt);
    cJSON_Delete(msg);
    return cat;
}

/* A well-formed result for a job the peer never got (forged). */
