/* dakota_io.c - Dakota's parameters and results files; see dakota_io.h.
 *
 * The layouts follow the Dakota User's Manual ("Dakota Parameters File
 * Data Formats", "Dakota Results File Data Format", "Simulation Failure
 * Capturing") and the files Dakota 6.16+ writes: each standard-format line
 * is 21 blanks, the value right-aligned in precision + 7 characters, a
 * blank and the tag; each APREPRO line is 20 blanks, "{ ", the tag
 * left-aligned in 15 characters, " = ", the value as before and " }".
 * APREPRO strings are quoted, the quote being what is right-aligned. */
#include "model/dakota_io.h"

#include "base/err.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define SP21 "                     "
#define SP20 "                    "

/* A descriptor: not empty, no white space or control characters. */
static int s_check_label(const char *what, size_t i, const char *s, char *err,
                         size_t errlen)
{
    if (!s || !*s)
        return ts_err(err, errlen, TS_EINVAL, "%s %zu has no name", what, i + 1);
    for (const unsigned char *c = (const unsigned char *)s; *c; c++)
        if (isspace(*c) || iscntrl(*c))
            return ts_err(err, errlen, TS_EINVAL,
                          "%s name '%s' contains a blank or control character; "
                          "Dakota descriptors are single words", what, s);
    return TS_OK;
}

/* A string value: not empty, no newline or other control character. */
static int s_check_string(const char *what, const char *s, char *err, size_t errlen)
{
    if (!s || !*s)
        return ts_err(err, errlen, TS_EINVAL, "%s is empty", what);
    for (const unsigned char *c = (const unsigned char *)s; *c; c++)
        if (iscntrl(*c))
            return ts_err(err, errlen, TS_EINVAL,
                          "%s '%s' contains a newline or control character", what, s);
    return TS_OK;
}

static int s_check(const dakota_params *p, char *err, size_t errlen)
{
    int rc;
    if (p->format != DAKOTA_STANDARD && p->format != DAKOTA_APREPRO)
        return ts_err(err, errlen, TS_EINVAL, "unknown parameters file format %d",
                      p->format);
    if (p->digits != 0 && p->digits != 16 && p->digits != 17)
        return ts_err(err, errlen, TS_EINVAL,
                      "digits must be 16 (as Dakota writes) or 17 (exact), got %d",
                      p->digits);
    for (size_t i = 0; i < p->nvars; i++)
        if ((rc = s_check_label("variable", i, p->var_names[i], err, errlen)))
            return rc;
    for (size_t i = 0; i < p->nfns; i++)
        if ((rc = s_check_label("function", i, p->fn_names[i], err, errlen)))
            return rc;
    for (size_t i = 0; i < p->ncomps; i++)
        if ((rc = s_check_string("analysis component", p->comps[i], err, errlen)))
            return rc;
    if (p->ncomps && (rc = s_check_label("driver", 0, p->driver, err, errlen)))
        return rc;
    if ((rc = s_check_label("eval_id", 0, p->eval_id, err, errlen)))
        return rc;
    return TS_OK;
}

static void s_standard(FILE *f, const dakota_params *p, int prec)
{
    int w = prec + 7;
    fprintf(f, SP21 "%*zu variables\n", w, p->nvars);
    for (size_t i = 0; i < p->nvars; i++)
        fprintf(f, SP21 "%*.*e %s\n", w, prec, p->vars[i], p->var_names[i]);
    fprintf(f, SP21 "%*zu functions\n", w, p->nfns);
    for (size_t i = 0; i < p->nfns; i++)
        fprintf(f, SP21 "%*d ASV_%zu:%s\n", w, 1, i + 1, p->fn_names[i]);
    fprintf(f, SP21 "%*zu derivative_variables\n", w, p->nvars);
    for (size_t i = 0; i < p->nvars; i++)
        fprintf(f, SP21 "%*zu DVV_%zu:%s\n", w, i + 1, i + 1, p->var_names[i]);
    fprintf(f, SP21 "%*zu analysis_components\n", w, p->ncomps);
    for (size_t i = 0; i < p->ncomps; i++)
        fprintf(f, SP21 "%*s AC_%zu:%s\n", w, p->comps[i], i + 1, p->driver);
    fprintf(f, SP21 "%*s eval_id\n", w, p->eval_id);
    fprintf(f, SP21 "%*d metadata\n", w, 0);
}

/* One "{ tag = value }" line; the tag is built from fmt. */
static void s_tag(FILE *f, const char *tag, int w, const char *value)
{
    fprintf(f, SP20 "{ %-15s = %*s }\n", tag, w, value);
}

static void s_aprepro(FILE *f, const dakota_params *p, int prec)
{
    int w = prec + 7;
    char tag[600], val[600];
    fprintf(f, SP20 "{ DAKOTA_VARS     = %*zu }\n", w, p->nvars);
    for (size_t i = 0; i < p->nvars; i++) {
        snprintf(val, sizeof val, "%.*e", prec, p->vars[i]);
        s_tag(f, p->var_names[i], w, val);
    }
    fprintf(f, SP20 "{ DAKOTA_FNS      = %*zu }\n", w, p->nfns);
    for (size_t i = 0; i < p->nfns; i++) {
        snprintf(tag, sizeof tag, "ASV_%zu:%s", i + 1, p->fn_names[i]);
        s_tag(f, tag, w, "1");
    }
    fprintf(f, SP20 "{ DAKOTA_DER_VARS = %*zu }\n", w, p->nvars);
    for (size_t i = 0; i < p->nvars; i++) {
        snprintf(tag, sizeof tag, "DVV_%zu:%s", i + 1, p->var_names[i]);
        snprintf(val, sizeof val, "%zu", i + 1);
        s_tag(f, tag, w, val);
    }
    fprintf(f, SP20 "{ DAKOTA_AN_COMPS = %*zu }\n", w, p->ncomps);
    for (size_t i = 0; i < p->ncomps; i++) {
        /* Dakota right-aligns the opening quote alone. */
        snprintf(tag, sizeof tag, "AC_%zu:%s", i + 1, p->driver);
        fprintf(f, SP20 "{ %-15s = %*s%s\" }\n", tag, w, "\"", p->comps[i]);
    }
    fprintf(f, SP20 "{ DAKOTA_EVAL_ID  = %*s }\n", w, p->eval_id);
    fprintf(f, SP20 "{ DAKOTA_METADATA = %*d }\n", w, 0);
}

int dakota_params_format(const dakota_params *p, char **out, size_t *len,
                         char *err, size_t errlen)
{
    int rc = s_check(p, err, errlen);
    if (rc)
        return rc;
    int prec = (p->digits == 16 ? 16 : 17) - 1;
    char *buf = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&buf, &n);
    if (!f)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory formatting a parameters file");
    if (p->format == DAKOTA_APREPRO)
        s_aprepro(f, p, prec);
    else
        s_standard(f, p, prec);
    if (ferror(f) | fclose(f)) {
        free(buf);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory formatting a parameters file");
    }
    *out = buf;
    *len = n;
    return TS_OK;
}

int dakota_params_write(const char *path, const dakota_params *p, char *err,
                        size_t errlen)
{
    char *buf;
    size_t len;
    int rc = dakota_params_format(p, &buf, &len, err, errlen);
    if (rc)
        return rc;
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
        rc = ts_err(err, errlen, TS_EIO, "cannot create %s: %s", path, strerror(errno));
        free(buf);
        return rc;
    }
    size_t off = 0;
    while (off < len) {
        ssize_t k = write(fd, buf + off, len - off);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0) {
            rc = ts_err(err, errlen, TS_EIO, "cannot write %s: %s", path,
                        k < 0 ? strerror(errno) : "short write");
            break;
        }
        off += (size_t)k;
    }
    if (close(fd) != 0 && rc == TS_OK)
        rc = ts_err(err, errlen, TS_EIO, "cannot write %s: %s", path, strerror(errno));
    free(buf);
    return rc;
}

/* ---- results ---- */

typedef struct {
    const char *s, *end;
    int line;      /* line of the next character */
    const char *tok; /* the last word read, its length and line */
    size_t toklen;
    int tokline;
} s_lexer;

/* The next white-space separated word, or 0 at the end. */
static int s_next(s_lexer *lx)
{
    while (lx->s < lx->end && isspace((unsigned char)*lx->s)) {
        if (*lx->s == '\n')
            lx->line++;
        lx->s++;
    }
    if (lx->s == lx->end)
        return 0;
    lx->tok = lx->s;
    lx->tokline = lx->line;
    while (lx->s < lx->end && !isspace((unsigned char)*lx->s))
        lx->s++;
    lx->toklen = (size_t)(lx->s - lx->tok);
    return 1;
}

/* A word that begins with "fail", any case (Dakota: FAIL, Fail, fail). */
static int s_is_fail(const s_lexer *lx, int whole)
{
    if (lx->toklen < 4 || (whole && lx->toklen != 4))
        return 0;
    return strncasecmp(lx->tok, "fail", 4) == 0;
}

/* Parse the last word as a number, the whole word. */
static int s_number(const s_lexer *lx, double *v)
{
    char buf[128];
    if (lx->toklen == 0 || lx->toklen >= sizeof buf)
        return 0;
    memcpy(buf, lx->tok, lx->toklen);
    buf[lx->toklen] = '\0';
    char *e;
    errno = 0;
    *v = strtod(buf, &e);
    if (e != buf + lx->toklen)
        return 0;
    /* strtod sets ERANGE for under- and overflow; Dakota's reader takes
     * what the C++ stream gives, so accept the rounded value (0 or inf). */
    return 1;
}

/* Could the last word be meant as a number (a digit first, or a sign or
 * point and then a digit)? Such a word is never taken for a label, nor
 * is a bracket (a gradient). */
static int s_numeric_start(const s_lexer *lx)
{
    const char *t = lx->tok;
    size_t i = 0;
    if (t[0] == '[')
        return 1;
    if (i < lx->toklen && (t[i] == '+' || t[i] == '-'))
        i++;
    if (i < lx->toklen && t[i] == '.')
        i++;
    return i < lx->toklen && isdigit((unsigned char)t[i]);
}

/* The last word, quoted and shortened for a message. */
static const char *s_word(const s_lexer *lx, char *buf, size_t n)
{
    size_t k = lx->toklen < n - 4 ? lx->toklen : n - 4;
    size_t j = 0;
    for (size_t i = 0; i < k; i++) {
        unsigned char c = (unsigned char)lx->tok[i];
        buf[j++] = isprint(c) ? (char)c : '?';
    }
    if (k < lx->toklen) {
        buf[j++] = '.';
        buf[j++] = '.';
        buf[j++] = '.';
    }
    buf[j] = '\0';
    return buf;
}

int dakota_results_parse(const char *text, size_t len, const char *name,
                         size_t nfns, const char *const *fn_names, int labeled,
                         double *out, char *err, size_t errlen)
{
    char w[64];
    if (memchr(text, '\0', len))
        return ts_err(err, errlen, TS_EINVAL,
                      "%s: contains a NUL byte; a results file is text, one value "
                      "per line", name);
    s_lexer lx = { text, text + len, 1, NULL, 0, 0 };
    int have = s_next(&lx);
    for (size_t i = 0; i < nfns; i++) {
        if (!have)
            return ts_err(err, errlen, TS_EINVAL,
                          "%s line %d: %zu value%s, expected %zu: '%s' is missing "
                          "(one line '<value> %s' per output, in manifest order)",
                          name, lx.line, i, i == 1 ? "" : "s", nfns, fn_names[i],
                          fn_names[i]);
        if (s_is_fail(&lx, 0))
            return ts_err(err, errlen, TS_EMODEL,
                          "%s line %d: the driver reported a failed evaluation ('%s')",
                          name, lx.tokline, s_word(&lx, w, sizeof w));
        if (!s_number(&lx, &out[i]))
            return ts_err(err, errlen, TS_EINVAL,
                          "%s line %d: '%s' is not a number (value %zu of %zu, "
                          "output '%s')", name, lx.tokline, s_word(&lx, w, sizeof w),
                          i + 1, nfns, fn_names[i]);
        int vline = lx.tokline;
        have = s_next(&lx);
        double dummy;
        /* An optional label: the next word, if it is no number (Dakota
         * allows any white space, newlines too, before it). */
        if (have && !s_number(&lx, &dummy) && !s_numeric_start(&lx)) {
            if (s_is_fail(&lx, 1))
                return ts_err(err, errlen, TS_EMODEL,
                              "%s line %d: the driver reported a failed evaluation ('%s')",
                              name, lx.tokline, s_word(&lx, w, sizeof w));
            if (labeled && (lx.toklen != strlen(fn_names[i]) ||
                            memcmp(lx.tok, fn_names[i], lx.toklen) != 0))
                return ts_err(err, errlen, TS_EINVAL,
                              "%s line %d: label '%s' where '%s' was expected (value "
                              "%zu of %zu; labeled results must follow manifest order)",
                              name, lx.tokline, s_word(&lx, w, sizeof w), fn_names[i],
                              i + 1, nfns);
            /* unlabeled, a label is not checked - but one naming another
             * output says the values are not in manifest order */
            for (size_t k = 0; k < nfns && !labeled; k++)
                if (k != i && lx.toklen == strlen(fn_names[k]) &&
                    memcmp(lx.tok, fn_names[k], lx.toklen) == 0)
                    return ts_err(err, errlen, TS_EINVAL,
                                  "%s line %d: value %zu of %zu is labelled '%s', but value "
                                  "%zu is output '%s': values are taken in manifest order, "
                                  "not by label; write them in that order", name,
                                  lx.tokline, i + 1, nfns, fn_names[k], i + 1, fn_names[i]);
            have = s_next(&lx);
        } else if (labeled) {
            return ts_err(err, errlen, TS_EINVAL,
                          "%s line %d: value %zu of %zu has no label (labeled results: "
                          "write '<value> %s')", name, vline, i + 1, nfns, fn_names[i]);
        }
    }
    if (have) {
        if (s_is_fail(&lx, 0))
            return ts_err(err, errlen, TS_EMODEL,
                          "%s line %d: the driver reported a failed evaluation ('%s')",
                          name, lx.tokline, s_word(&lx, w, sizeof w));
        int line = lx.tokline;
        char first[64];
        s_word(&lx, first, sizeof first);
        while (s_next(&lx))
            if (s_is_fail(&lx, 0))
                return ts_err(err, errlen, TS_EMODEL,
                              "%s line %d: the driver reported a failed evaluation ('%s')",
                              name, lx.tokline, s_word(&lx, w, sizeof w));
        return ts_err(err, errlen, TS_EINVAL,
                      "%s line %d: unexpected '%s' after the %zu value%s expected "
                      "(one per output; no gradients or Hessians are requested)",
                      name, line, first, nfns, nfns == 1 ? "" : "s");
    }
    return TS_OK;
}

int dakota_results_read(const char *path, const char *name, size_t nfns,
                        const char *const *fn_names, int labeled, double *out, char *err,
                        size_t errlen)
{
    const char *full = path;
    if (name)
        path = name; /* for the messages; full is opened */
    /* O_NONBLOCK: a FIFO nobody writes would block the open for ever */
    int fd = open(full, O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
    if (fd < 0) {
        if (errno == ENOENT)
            return ts_err(err, errlen, TS_ENOTFOUND,
                          "%s: the driver wrote no results file", path);
        return ts_err(err, errlen, TS_EIO, "cannot open %s: %s", path, strerror(errno));
    }
    struct stat st;
    if (fstat(fd, &st) != 0) {
        int e = errno;
        close(fd);
        return ts_err(err, errlen, TS_EIO, "cannot read %s: %s", path, strerror(e));
    }
    if (!S_ISREG(st.st_mode)) {
        /* a FIFO or device could be read for ever, a directory not at all */
        const char *what = S_ISDIR(st.st_mode) ? "a directory" : S_ISFIFO(st.st_mode) ? "a FIFO"
                           : S_ISSOCK(st.st_mode) ? "a socket" : "a device";
        close(fd);
        return ts_err(err, errlen, TS_EINVAL,
                      "%s is %s, not a file: the driver must write its results to a regular "
                      "file of that name", path, what);
    }
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) & ~O_NONBLOCK);
    if (st.st_size > (off_t)DAKOTA_RESULTS_MAX) {
        close(fd);
        return ts_err(err, errlen, TS_ELIMIT,
                      "%s: larger than %u bytes; a results file holds one value "
                      "per output", path, DAKOTA_RESULTS_MAX);
    }
    size_t cap = (S_ISREG(st.st_mode) ? (size_t)st.st_size : 4096) + 1;
    char *buf = malloc(cap);
    if (!buf) {
        close(fd);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory reading %s", path);
    }
    size_t n = 0;
    int rc = TS_OK;
    for (;;) {
        if (n == cap) { /* the file grew: read on, up to the limit */
            size_t ncap = cap * 2 > DAKOTA_RESULTS_MAX + 1 ? DAKOTA_RESULTS_MAX + 1 : cap * 2;
            char *nb = ncap > cap ? realloc(buf, ncap) : NULL;
            if (!nb) {
                rc = ts_err(err, errlen, ncap > cap ? TS_ENOMEM : TS_ELIMIT,
                            "%s: larger than %u bytes; a results file holds one "
                            "value per output", path, DAKOTA_RESULTS_MAX);
                break;
            }
            buf = nb;
            cap = ncap;
        }
        ssize_t k = read(fd, buf + n, cap - n);
        if (k < 0 && errno == EINTR)
            continue;
        if (k < 0) {
            rc = ts_err(err, errlen, TS_EIO, "cannot read %s: %s", path, strerror(errno));
            break;
        }
        if (k == 0)
            break;
        n += (size_t)k;
    }
    close(fd);
    if (rc == TS_OK)
        rc = dakota_results_parse(buf, n, path, nfns, fn_names, labeled, out, err, errlen);
    free(buf);
    return rc;
}
