/* keys.c - CurveZMQ key files and allow-lists (see keys.h for the formats).
 *
 * Files are written through a temporary file in the same directory and
 * then linked (no --force: an existing file is never replaced) or renamed
 * into place, so a reader never sees half a key. A secret key file is
 * checked with fstat() on the descriptor that is read, so the mode checked
 * is the mode of the file read. */
#include "proto/keys.h"

#include "base/err.h"

#include <errno.h>
#include <fcntl.h>
#include <pwd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zmq.h>

struct keys_allow {
    unsigned char (*key)[32]; /* sorted, for bsearch */
    size_t n;
};

static const char s_z85_chars[] =
    "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";

int keys_z85_valid(const char *z, size_t len)
{
    if (!z || len != KEYS_Z85_LEN)
        return 0;
    for (size_t i = 0; i < len; i++)
        if (z[i] == '\0' || !strchr(s_z85_chars, z[i]))
            return 0;
    /* 40 Z85 characters encode 32 bytes only when no 5-character group
     * overflows 2^32 (85^5 > 2^32); zmq_z85_decode does not check that. */
    for (size_t g = 0; g < len; g += 5) {
        unsigned long long v = 0;
        for (size_t k = 0; k < 5; k++)
            v = v * 85 + (unsigned long long)(strchr(s_z85_chars, z[g + k]) - s_z85_chars);
        if (v > 0xffffffffULL)
            return 0;
    }
    return 1;
}

int keys_make_pair(keys_pair *kp, char *err, size_t errlen)
{
    memset(kp, 0, sizeof *kp);
    if (!zmq_has("curve"))
        return ts_err(err, errlen, TS_EIO,
                      "this libzmq was built without CURVE security; install Debian's libzmq5");
    if (zmq_curve_keypair(kp->public_key, kp->secret_key) != 0)
        return ts_err(err, errlen, TS_EIO, "zmq_curve_keypair failed: %s", zmq_strerror(errno));
    return TS_OK;
}

/* Read at most KEYS_FILE_MAX bytes of fd into a new buffer. */
static int s_read_fd(int fd, const char *path, char **buf_p, size_t *len_p, char *err,
                     size_t errlen)
{
    size_t cap = 4096, len = 0;
    char *buf = malloc(cap);

    if (!buf)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory reading %s", path);
    for (;;) {
        if (len == cap) {
            char *nb;
            if (cap >= KEYS_FILE_MAX) {
                free(buf);
                return ts_err(err, errlen, TS_ELIMIT, "%s is larger than %u bytes; is it a key file?",
                              path, KEYS_FILE_MAX);
            }
            cap *= 2;
            nb = realloc(buf, cap);
            if (!nb) {
                free(buf);
                return ts_err(err, errlen, TS_ENOMEM, "out of memory reading %s", path);
            }
            buf = nb;
        }
        ssize_t r = read(fd, buf + len, cap - len);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            int e = errno;
            free(buf);
            return ts_err(err, errlen, TS_EIO, "cannot read %s: %s", path, strerror(e));
        }
        if (r == 0)
            break;
        len += (size_t)r;
    }
    *buf_p = buf;
    *len_p = len;
    return TS_OK;
}

static int s_is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r';
}

/* One line [s, e): trimmed into *ls, *le. */
static void s_trim(const char **ls, const char **le)
{
    while (*ls < *le && s_is_space(**ls))
        (*ls)++;
    while (*le > *ls && s_is_space((*le)[-1]))
        (*le)--;
}

/* If the line is "NAME = VALUE", point *v at VALUE and return 1. */
static int s_field(const char *s, const char *e, const char *name, const char **v)
{
    size_t n = strlen(name);

    if ((size_t)(e - s) < n || memcmp(s, name, n) != 0)
        return 0;
    s += n;
    while (s < e && s_is_space(*s))
        s++;
    if (s >= e || *s != '=')
        return 0;
    s++;
    while (s < e && s_is_space(*s))
        s++;
    *v = s;
    return 1;
}

int keys_parse(const char *text, size_t len, keys_pair *kp, char *err, size_t errlen)
{
    const char *p = text, *end = text + len;
    int line = 0;

    memset(kp, 0, sizeof *kp);
    while (p < end) {
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        const char *ls = p, *le = nl ? nl : end, *v;
        char *dst;

        p = nl ? nl + 1 : end;
        line++;
        s_trim(&ls, &le);
        if (ls == le || *ls == '#')
            continue;
        if (s_field(ls, le, "public-key", &v))
            dst = kp->public_key;
        else if (s_field(ls, le, "secret-key", &v))
            dst = kp->secret_key;
        else
            return ts_err(err, errlen, TS_EINVAL,
                          "line %d: expected 'public-key = KEY' or 'secret-key = KEY' "
                          "(a file written by 'tsimoa keygen')", line);
        if (!keys_z85_valid(v, (size_t)(le - v)))
            return ts_err(err, errlen, TS_EINVAL,
                          "line %d: a key is 40 Z85 characters (got %d characters)", line,
                          (int)(le - v));
        if (*dst)
            return ts_err(err, errlen, TS_EINVAL, "line %d: the key is given twice", line);
        memcpy(dst, v, KEYS_Z85_LEN);
        dst[KEYS_Z85_LEN] = '\0';
    }
    if (!*kp->public_key && !*kp->secret_key)
        return ts_err(err, errlen, TS_EINVAL, "no 'public-key = KEY' line");
    if (*kp->secret_key) {
        char derived[KEYS_Z85_SIZE];
        if (zmq_curve_public(derived, kp->secret_key) != 0)
            return ts_err(err, errlen, TS_EIO, "cannot derive the public key (libzmq without CURVE?)");
        if (*kp->public_key && strcmp(derived, kp->public_key) != 0)
            return ts_err(err, errlen, TS_EINVAL,
                          "the public key does not belong to the secret key; make a new pair "
                          "with 'tsimoa keygen'");
        memcpy(kp->public_key, derived, KEYS_Z85_SIZE);
    }
    return TS_OK;
}

/* The error of an open(path) that failed with errno e; a file this
 * process may not read (a key made by root for a service that runs as
 * its own user) names the user and the fix: give the file to that user,
 * or, when it is already the user's, its mode; or the directories on the
 * way, when one of them may not be searched. */
static int s_open_failed(const char *path, int secret, int e, char *err, size_t errlen)
{
    if (e != EACCES)
        return ts_err(err, errlen, e == ENOENT ? TS_ENOTFOUND : TS_EIO, "cannot open %s: %s",
                      path, strerror(e));
    uid_t uid = geteuid();
    const struct passwd *pw = getpwuid(uid);
    char who[64];
    struct stat st;
    if (pw && pw->pw_name)
        snprintf(who, sizeof who, "%s", pw->pw_name);
    else
        snprintf(who, sizeof who, "%ld", (long)uid);
    if (stat(path, &st) != 0)
        return ts_err(err, errlen, TS_EIO,
                      "cannot open %s: %s (this program runs as user %s (uid %ld), who may not "
                      "search a directory on the way to it: let that user search the "
                      "directories above it, or move the file)", path, strerror(e), who,
                      (long)uid);
    if (st.st_uid == uid)
        return ts_err(err, errlen, TS_EIO,
                      "cannot open %s: %s (this program runs as user %s (uid %ld), whose file "
                      "it is, but its mode %04o does not let it read it: 'chmod %s %s')", path,
                      strerror(e), who, (long)uid, (unsigned)(st.st_mode & 07777),
                      secret ? "600" : "644", path);
    return ts_err(err, errlen, TS_EIO,
                  "cannot open %s: %s (this program runs as user %s (uid %ld), who may not read "
                  "it: give it to that user, 'chown %s %s'%s)",
                  path, strerror(e), who, (long)uid, who, path,
                  secret ? ", keeping it mode 0600" : ", or make it readable, 'chmod 644' it");
}

static int s_load(const char *path, int secret, keys_pair *kp, char *err, size_t errlen)
{
    char msg[TS_ERRLEN];
    struct stat st;
    char *buf = NULL;
    size_t len = 0;
    int rc, fd;

    memset(kp, 0, sizeof *kp);
    if (!path || !*path)
        return ts_err(err, errlen, TS_EINVAL, "no key file given");
    fd = open(path, O_RDONLY | O_CLOEXEC | O_NOCTTY);
    if (fd < 0)
        return s_open_failed(path, secret, errno, err, errlen);
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        close(fd);
        return ts_err(err, errlen, TS_EINVAL, "%s is not a regular file", path);
    }
    if (secret && (st.st_mode & (S_IRWXG | S_IRWXO))) {
        close(fd);
        return ts_err(err, errlen, TS_EINVAL,
                      "refusing secret key file %s: group or others may read or write it "
                      "(mode %04o); run 'chmod 600 %s'", path, (unsigned)(st.st_mode & 07777), path);
    }
    rc = s_read_fd(fd, path, &buf, &len, err, errlen);
    close(fd);
    if (rc)
        return rc;
    rc = keys_parse(buf, len, kp, msg, sizeof msg);
    if (len)
        memset(buf, 0, len); /* do not leave a secret in freed memory */
    free(buf);
    if (rc)
        return ts_err(err, errlen, rc, "%s: %s", path, msg);
    if (secret && !*kp->secret_key)
        return ts_err(err, errlen, TS_EINVAL,
                      "%s has no 'secret-key = KEY' line: give the .key file, not the .pub file",
                      path);
    return TS_OK;
}

int keys_load_secret(const char *path, keys_pair *kp, char *err, size_t errlen)
{
    return s_load(path, 1, kp, err, errlen);
}

int keys_load_public(const char *path, char out[KEYS_Z85_SIZE], char *err, size_t errlen)
{
    keys_pair kp;
    int rc = s_load(path, 0, &kp, err, errlen);

    out[0] = '\0';
    if (rc == 0)
        memcpy(out, kp.public_key, KEYS_Z85_SIZE);
    memset(&kp, 0, sizeof kp);
    return rc;
}

static int s_name_ok(const char *name)
{
    if (!name || !*name || name[0] == '.' || strlen(name) > 100)
        return 0;
    for (const char *c = name; *c; c++)
        if (!((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9') ||
              *c == '-' || *c == '_' || *c == '.'))
            return 0;
    return 1;
}

/* Write text to DIR/FILE atomically with the given mode. */
static int s_write_file(const char *dir, const char *path, const char *text, mode_t mode, int force,
                        char *err, size_t errlen)
{
    char tmp[4096];
    size_t len = strlen(text), off = 0;
    int fd;

    if (snprintf(tmp, sizeof tmp, "%s/.tsimoa-key.XXXXXX", dir) >= (int)sizeof tmp)
        return ts_err(err, errlen, TS_EINVAL, "directory name too long: %s", dir);
    fd = mkstemp(tmp);
    if (fd < 0) {
        int e = errno;
        struct stat st;
        if (stat(dir, &st) != 0)
            return ts_err(err, errlen, TS_EINVAL,
                          "cannot create a file in %s: no such directory (make it first: mkdir -m 700 %s)",
                          dir, dir);
        if (!S_ISDIR(st.st_mode))
            return ts_err(err, errlen, TS_EINVAL,
                          "cannot create a file in %s: not a directory (give --dir a directory)", dir);
        if (e == EACCES || e == EPERM || e == EROFS || e == ENOENT)
            return ts_err(err, errlen, TS_EINVAL,
                          "cannot create a file in %s: %s (give --dir a directory you can write)", dir,
                          strerror(e));
        return ts_err(err, errlen, TS_EIO, "cannot create a file in %s: %s", dir, strerror(e));
    }
    if (fchmod(fd, mode) != 0)
        goto fail;
    while (off < len) {
        ssize_t w = write(fd, text + off, len - off);
        if (w < 0 && errno == EINTR)
            continue;
        if (w < 0)
            goto fail;
        off += (size_t)w;
    }
    if (fsync(fd) != 0)
        goto fail;
    if (close(fd) != 0) {
        fd = -1;
        goto fail;
    }
    fd = -1;
    if (force ? rename(tmp, path) != 0 : link(tmp, path) != 0)
        goto fail;
    if (!force)
        unlink(tmp);
    return TS_OK;
fail: {
        int e = errno;
        if (fd >= 0)
            close(fd);
        unlink(tmp);
        if (e == EEXIST)
            return ts_err(err, errlen, TS_EINVAL,
                          "%s exists; choose another name or give --force to replace it", path);
        return ts_err(err, errlen, TS_EIO, "cannot write %s: %s", path, strerror(e));
    }
}

int keys_write_pair(const keys_pair *kp, const char *dir, const char *name, int force,
                    char *key_path, char *pub_path, size_t pathlen, char *err, size_t errlen)
{
    char kpath[4096], ppath[4096], text[512];
    struct stat st;
    int rc;

    if (!s_name_ok(name))
        return ts_err(err, errlen, TS_EINVAL,
                      "key name '%s': use letters, digits, '-', '_' and '.' (not first), "
                      "at most 100 characters", name ? name : "");
    if (!dir || !*dir)
        dir = ".";
    if (snprintf(kpath, sizeof kpath, "%s/%s.key", dir, name) >= (int)sizeof kpath ||
        snprintf(ppath, sizeof ppath, "%s/%s.pub", dir, name) >= (int)sizeof ppath)
        return ts_err(err, errlen, TS_EINVAL, "directory name too long: %s", dir);
    /* lstat: a dangling symbolic link is there too (link() would fail on it) */
    if (!force && (lstat(kpath, &st) == 0 || lstat(ppath, &st) == 0))
        return ts_err(err, errlen, TS_EINVAL,
                      "%s or %s exists; choose another name or give --force to replace them",
                      kpath, ppath);
    snprintf(text, sizeof text,
             "# tsimoa CurveZMQ SECRET key '%s' (Z85). Keep it private: mode 0600,\n"
             "# never copied to other hosts, never given on a command line.\n"
             "public-key = %s\n"
             "secret-key = %s\n",
             name, kp->public_key, kp->secret_key);
    rc = s_write_file(dir, kpath, text, 0600, force, err, errlen);
    memset(text, 0, sizeof text);
    if (rc)
        return rc;
    snprintf(text, sizeof text,
             "# tsimoa CurveZMQ public key '%s' (Z85). Give it to the broker's allow-list\n"
             "# (or, for the broker's own key, to its workers and clients).\n"
             "public-key = %s\n",
             name, kp->public_key);
    rc = s_write_file(dir, ppath, text, 0644, force, err, errlen);
    if (rc)
        return rc;
    if (key_path && pathlen)
        snprintf(key_path, pathlen, "%s", kpath);
    if (pub_path && pathlen)
        snprintf(pub_path, pathlen, "%s", ppath);
    return TS_OK;
}

static int s_key_cmp(const void *a, const void *b)
{
    return memcmp(a, b, 32);
}

int keys_allow_parse(const char *text, size_t len, keys_allow **out, char *err, size_t errlen)
{
    const char *p = text, *end = text + len;
    keys_allow *a = calloc(1, sizeof *a);
    size_t cap = 0;
    int line = 0;

    *out = NULL;
    if (!a)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    while (p < end) {
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        const char *ls = p, *le = nl ? nl : end, *v, *ve;
        char z[KEYS_Z85_SIZE];

        p = nl ? nl + 1 : end;
        line++;
        s_trim(&ls, &le);
        if (ls == le || *ls == '#')
            continue;
        /* a bare key first: Z85 has '-' and '=', so "public-key=..." may
         * itself be a 40-character key */
        v = ls;
        ve = v;
        while (ve < le && !s_is_space(*ve))
            ve++;
        if (!keys_z85_valid(v, (size_t)(ve - v))) {
            if (!s_field(ls, le, "public-key", &v))
                goto bad;
            ve = v;
            while (ve < le && !s_is_space(*ve))
                ve++;
            if (!keys_z85_valid(v, (size_t)(ve - v)))
                goto bad;
        }
        if (a->n == KEYS_ALLOW_MAX) {
            keys_allow_destroy(&a);
            return ts_err(err, errlen, TS_ELIMIT, "more than %d keys on the allow-list",
                          KEYS_ALLOW_MAX);
        }
        if (a->n == cap) {
            size_t nc = cap ? cap * 2 : 16;
            void *nk = realloc(a->key, nc * sizeof *a->key);
            if (!nk) {
                keys_allow_destroy(&a);
                return ts_err(err, errlen, TS_ENOMEM, "out of memory");
            }
            a->key = nk;
            cap = nc;
        }
        memcpy(z, v, KEYS_Z85_LEN);
        z[KEYS_Z85_LEN] = '\0';
        if (!zmq_z85_decode(a->key[a->n], z))
            goto bad;
        a->n++;
        continue;
bad:
        keys_allow_destroy(&a);
        return ts_err(err, errlen, TS_EINVAL,
                      "line %d: expected a public key (40 Z85 characters, as 'KEY [label]' or "
                      "'public-key = KEY', e.g. a .pub file from 'tsimoa keygen')", line);
    }
    if (a->n)
        qsort(a->key, a->n, sizeof *a->key, s_key_cmp);
    *out = a;
    return TS_OK;
}

int keys_allow_load(const char *path, keys_allow **out, char *err, size_t errlen)
{
    char msg[TS_ERRLEN];
    char *buf = NULL;
    size_t len = 0;
    int rc, fd;

    *out = NULL;
    if (!path || !*path)
        return ts_err(err, errlen, TS_EINVAL, "no allow-list file given");
    fd = open(path, O_RDONLY | O_CLOEXEC | O_NOCTTY);
    if (fd < 0)
        return s_open_failed(path, 0, errno, err, errlen);
    /* whoever can write an allow-list can let their own key in */
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        close(fd);
        return ts_err(err, errlen, TS_EINVAL, "allow-list %s is not a regular file", path);
    }
    if (st.st_mode & (S_IWGRP | S_IWOTH)) {
        close(fd);
        return ts_err(err, errlen, TS_EINVAL,
                      "allow-list %s is writable by %s (mode %04o): whoever can write it can "
                      "let a key in; run 'chmod go-w %s'", path,
                      (st.st_mode & S_IWOTH) ? "others" : "its group",
                      (unsigned)(st.st_mode & 07777), path);
    }
    rc = s_read_fd(fd, path, &buf, &len, err, errlen);
    close(fd);
    if (rc)
        return rc;
    rc = keys_allow_parse(buf, len, out, msg, sizeof msg);
    free(buf);
    if (rc)
        return ts_err(err, errlen, rc, "%s: %s", path, msg);
    return TS_OK;
}

int keys_allow_has(const keys_allow *a, const unsigned char key[32])
{
    if (!a || !a->n || !key)
        return 0;
    return bsearch(key, a->key, a->n, sizeof *a->key, s_key_cmp) != NULL;
}

const unsigned char *keys_allow_key(const keys_allow *a, size_t i)
{
    return a && i < a->n ? a->key[i] : NULL;
}

size_t keys_allow_count(const keys_allow *a)
{
    return a ? a->n : 0;
}

void keys_allow_destroy(keys_allow **a_p)
{
    if (!a_p || !*a_p)
        return;
    free((*a_p)->key);
    free(*a_p);
    *a_p = NULL;
}
