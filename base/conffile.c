/* conffile.c - see conffile.h. */
#include "base/conffile.h"

#include "base/err.h"

#include <errno.h>
#include <fcntl.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int conffile_open(const char *path, FILE **out, char *err, size_t errlen)
{
    *out = NULL;
    /* without blocking: opening a FIFO for reading waits for a writer,
     * for ever if none comes; it is refused below instead */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        return ts_err(err, errlen, TS_EIO, "cannot read the configuration %s: %s (check the "
                      "file --config names%s)", path, strerror(errno),
                      errno == EACCES ? ", and that this user may read it" : "");
    struct stat st;
    if (fstat(fd, &st) != 0) {
        int e = errno;
        close(fd);
        return ts_err(err, errlen, TS_EIO, "cannot read %s: %s", path, strerror(e));
    }
    if (S_ISDIR(st.st_mode)) {
        close(fd);
        return ts_err(err, errlen, TS_EINVAL,
                      "%s is a directory: --config takes the configuration file itself", path);
    }
    if (!S_ISREG(st.st_mode)) {
        close(fd);
        return ts_err(err, errlen, TS_EINVAL, "%s is not a regular file (%s): --config takes "
                      "the configuration file itself", path,
                      S_ISFIFO(st.st_mode) ? "a FIFO" : S_ISSOCK(st.st_mode) ? "a socket"
                      : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device" : "not a file");
    }
    if (st.st_mode & (S_IWGRP | S_IWOTH)) {
        close(fd);
        return ts_err(err, errlen, TS_EINVAL,
                      "refusing %s: group or others may change it (mode %04o), and whoever "
                      "writes it controls this program's keys and endpoints; run 'chmod go-w %s'",
                      path, (unsigned)(st.st_mode & 07777), path);
    }
    FILE *f;
    if (fcntl(fd, F_SETFL, 0) != 0 || !(f = fdopen(fd, "r"))) {
        int e = errno;
        close(fd);
        return ts_err(err, errlen, TS_EIO, "cannot read %s: %s", path, strerror(e));
    }
    /* a UTF-8 byte-order mark (some editors write one) is no part of the
     * first key: it made 'unknown key "heartbeat_ms"' with the mark
     * invisible in the message */
    unsigned char bom[3];
    if (fread(bom, 1, 3, f) != 3 || bom[0] != 0xEF || bom[1] != 0xBB || bom[2] != 0xBF)
        rewind(f);
    *out = f;
    return TS_OK;
}

int conffile_line(FILE *f, const char *path, char *line, int *no, char *err, size_t errlen)
{
    size_t n = 0;
    int c;
    while ((c = getc(f)) != EOF && c != '\n') {
        if (n == CONFFILE_LINE_MAX)
            return ts_err(err, errlen, TS_EINVAL,
                          "%s:%d: line longer than %d bytes (the longest value, a model_path, "
                          "takes 4095): shorten it", path, *no + 1, CONFFILE_LINE_MAX);
        if (c == '\0')
            return ts_err(err, errlen, TS_EINVAL,
                          "%s:%d: holds a NUL byte (at byte %zu of the line): a configuration "
                          "file is text, and the rest of the line would be lost; remove it",
                          path, *no + 1, n + 1);
        line[n++] = (char)c;
    }
    line[n] = '\0';
    if (c == EOF) {
        if (ferror(f))
            return ts_err(err, errlen, TS_EIO, "reading %s failed: %s", path, strerror(errno));
        if (n == 0)
            return 0;
    }
    ++*no;
    return 1;
}

void conffile_cut_comment(char *line)
{
    for (char *p = line; *p; p++)
        if (*p == '#' && (p == line || p[-1] == ' ' || p[-1] == '\t')) {
            *p = '\0';
            return;
        }
}

int conffile_seen(conffile_keys *k, const char *key, int line)
{
    if (strlen(key) >= sizeof k->key[0])
        return 0;
    for (size_t i = 0; i < k->n; i++)
        if (strcmp(k->key[i], key) == 0)
            return k->line[i];
    if (k->n < CONFFILE_MAX_KEYS) {
        strcpy(k->key[k->n], key);
        k->line[k->n++] = line;
    }
    return 0;
}
