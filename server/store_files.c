/* store_files.c - the store's files (see store.h: store_lock, store_unlock,
 * store_prepare, store_set_mode): one broker per store by a lock the OS
 * drops with its holder, and the store, its -wal, -shm and lock files
 * created and kept 0600 (0640 and a group with store_group) in a directory
 * the broker can write. */
#include "server/store.h"

#include "base/err.h"

#include <dirent.h>

#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- one broker per store ------------------------------------------- */

int store_lock(const char *path, char *err, size_t errlen)
{
    char lp[4096];
    if (snprintf(lp, sizeof lp, "%s.lock", path) >= (int)sizeof lp) {
        ts_err(err, errlen, TS_EINVAL, "store path too long: %s", path);
        return -1;
    }
    int fd = open(lp, O_RDWR | O_CREAT | O_CLOEXEC, 0600);
    if (fd < 0) {
        ts_err(err, errlen, TS_EIO, "cannot open the store's lock file %s: %s", lp,
               strerror(errno));
        return -1;
    }
    /* an open-file-description lock: it conflicts even within one process
     * and the kernel releases it when the descriptor is closed, which
     * happens when the process dies however it dies */
    struct flock fl;
    memset(&fl, 0, sizeof fl);
    fl.l_type = F_WRLCK;
    fl.l_whence = SEEK_SET;
    if (fcntl(fd, F_OFD_SETLK, &fl) != 0) {
        int e = errno;
        char buf[32] = "";
        ssize_t got = pread(fd, buf, sizeof buf - 1, 0);
        long pid = got > 0 ? strtol(buf, NULL, 10) : 0;
        close(fd);
        if (e == EACCES || e == EAGAIN) {
            if (pid > 0)
                ts_err(err, errlen, TS_EIO, "store %s is in use by tsimoa-broker pid %ld (stop "
                       "that broker, or give this one another --db)", path, pid);
            else
                ts_err(err, errlen, TS_EIO, "store %s is in use by another tsimoa-broker (stop "
                       "that broker, or give this one another --db)", path);
        } else
            ts_err(err, errlen, TS_EIO, "cannot lock %s: %s", lp, strerror(e));
        return -1;
    }
    char pid[32];
    int n = snprintf(pid, sizeof pid, "%ld\n", (long)getpid());
    if (ftruncate(fd, 0) != 0 || pwrite(fd, pid, (size_t)n, 0) != n) {
        /* the lock holds without the pid in the file; only the message needs it */
    }
    return fd;
}

void store_unlock(int fd)
{
    if (fd >= 0)
        close(fd);
}

/* ---- the store's files: directory, modes, group ---------------------- */

/* Create path (if missing, and create is set) with mode, or set an
 * existing file's mode to it; give it group gid (-1: leave it). 0, or -1
 * with errno. */
static int s_file_mode(const char *path, mode_t mode, gid_t gid, int create)
{
    int fd = open(path, O_RDWR | O_CLOEXEC | (create ? O_CREAT : 0), mode);
    if (fd < 0)
        return (!create && errno == ENOENT) ? 0 : -1;
    struct stat st;
    int rc = fstat(fd, &st);
    if (rc == 0 && gid != (gid_t)-1 && st.st_gid != gid)
        rc = fchown(fd, (uid_t)-1, gid);
    if (rc == 0 && (st.st_mode & 0777) != mode)
        rc = fchmod(fd, mode);
    int e = errno;
    close(fd);
    errno = e;
    return rc;
}

/* The group's id ((gid_t)-1 for none); TS_EINVAL if there is no such group. */
static int s_gid(const char *group, gid_t *out, char *err, size_t errlen)
{
    gid_t gid = (gid_t)-1;
    if (group && *group) {
        char *end;
        errno = 0;
        unsigned long g = strtoul(group, &end, 10);
        struct group *gr = NULL;
        if (*end || end == group || errno)
            gr = getgrnam(group);
        if (gr)
            gid = gr->gr_gid;
        else if (!*end && end != group && !errno)
            gid = (gid_t)g;
        else
            return ts_err(err, errlen, TS_EINVAL,
                          "store_group: no group '%s' on this host (give a group name or id)",
                          group);
    }
    *out = gid;
    return TS_OK;
}

/* what to do when the store's files cannot be given their mode (a
 * read-only mount, another owner) */
#define MODE_FIX " (the broker sets the mode of the store's files and writes them: run it as " \
                 "their owner, on a file system mounted read-write, or give another --db)"

/* the result files' directory PATH.rows (if there is one: the store makes
 * it with the first results) and its files: the store's mode and group,
 * the directory searchable by whom may read */
static int s_rows_mode(const char *path, mode_t mode, gid_t gid, char *err, size_t errlen)
{
    char dir[4200], f[4500];
    snprintf(dir, sizeof dir, "%s.rows", path);
    DIR *d = opendir(dir);
    if (!d)
        return TS_OK;
    mode_t dmode = mode | 0100 | ((mode & 040) ? 010 : 0);
    int rc = TS_OK;
    if ((gid != (gid_t)-1 && chown(dir, (uid_t)-1, gid) != 0) || chmod(dir, dmode) != 0)
        rc = ts_err(err, errlen, TS_EIO, "cannot set the mode of %s to %04o: %s" MODE_FIX, dir,
                    (unsigned)dmode, strerror(errno));
    struct dirent *e;
    while (rc == TS_OK && (e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        snprintf(f, sizeof f, "%s/%s", dir, e->d_name);
        if (s_file_mode(f, mode, gid, 0) != 0)
            rc = ts_err(err, errlen, TS_EIO, "cannot set the mode of %s to %04o: %s" MODE_FIX, f,
                        (unsigned)mode, strerror(errno));
    }
    closedir(d);
    return rc;
}

int store_set_mode(const char *path, const char *group, char *err, size_t errlen)
{
    gid_t gid;
    int rc = s_gid(group, &gid, err, errlen);
    if (rc)
        return rc;
    mode_t mode = gid != (gid_t)-1 ? 0640 : 0600;
    if (s_file_mode(path, mode, gid, 0) != 0)
        return ts_err(err, errlen, TS_EIO, "cannot set the mode of %s to %04o: %s" MODE_FIX, path,
                      (unsigned)mode, strerror(errno));
    return TS_OK;
}

/* What a file that is not a regular one is, for a message. */
static const char *s_kind(mode_t m)
{
    return S_ISDIR(m) ? "a directory" : S_ISFIFO(m) ? "a FIFO" : S_ISSOCK(m) ? "a socket"
         : S_ISCHR(m) || S_ISBLK(m) ? "a device" : "not a regular file";
}

int store_prepare(const char *path, const char *group, char *err, size_t errlen)
{
    /* before anything is created or has its mode set: --db /dev/null
     * made root's broker set the device to 0600 and create
     * /dev/null.lock beside it */
    struct stat st;
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode))
        return ts_err(err, errlen, TS_EINVAL,
                      "the store %s is %s: --db takes the store's file (an SQLite file, "
                      "created if missing), e.g. --db %s%stsimoa.db", path, s_kind(st.st_mode),
                      S_ISDIR(st.st_mode) ? path : "/var/lib/tsimoa/",
                      S_ISDIR(st.st_mode) && path[strlen(path) - 1] != '/' ? "/" : "");
    char side[4096 + 8];
    for (int i = 0; i < 3; i++) {
        snprintf(side, sizeof side, "%s%s", path, i == 0 ? "-wal" : i == 1 ? "-shm" : ".lock");
        if (stat(side, &st) == 0 && !S_ISREG(st.st_mode))
            return ts_err(err, errlen, TS_EINVAL,
                          "%s, beside the store, is %s: the broker keeps the store's %s file "
                          "there; remove it or give another --db", side, s_kind(st.st_mode),
                          i == 0 ? "write-ahead log" : i == 1 ? "shared-memory" : "lock");
    }
    gid_t gid;
    int grc = s_gid(group, &gid, err, errlen);
    if (grc)
        return grc;
    mode_t mode = gid != (gid_t)-1 ? 0640 : 0600;
    /* the directory: SQLite creates the -wal and -shm files next to the store */
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (!slash)
        snprintf(dir, sizeof dir, ".");
    else if (slash == dir)
        dir[1] = '\0';
    else
        *slash = '\0';
    if (access(dir, W_OK | X_OK) != 0) {
        int e = errno;
        if (e == ENOENT)
            return ts_err(err, errlen, TS_EIO,
                          "the store's directory %s does not exist (create it, or give another "
                          "--db)", dir);
        return ts_err(err, errlen, TS_EIO,
                      "the store's directory %s is not writable: %s (the broker creates %s, "
                      "its -wal and -shm files and its lock there; give a --db in a writable "
                      "directory)", dir, strerror(e), path);
    }
    if (access(path, F_OK) == 0 && access(path, R_OK | W_OK) != 0)
        return ts_err(err, errlen, TS_EIO, "the store %s is not writable: %s (check its owner "
                      "and mode, or give another --db)", path, strerror(errno));
    if (s_file_mode(path, mode, gid, 1) != 0)
        return ts_err(err, errlen, TS_EIO, "cannot create the store %s with mode %04o: %s", path,
                      (unsigned)mode, strerror(errno));
    /* SQLite gives the -wal and -shm files the store's mode; set it on
     * those an older broker left too */
    for (int i = 0; i < 3; i++) {
        snprintf(side, sizeof side, "%s%s", path, i == 0 ? "-wal" : i == 1 ? "-shm" : ".lock");
        if (s_file_mode(side, mode, gid, 0) != 0)
            return ts_err(err, errlen, TS_EIO, "cannot set the mode of %s to %04o: %s" MODE_FIX, side,
                          (unsigned)mode, strerror(errno));
    }
    return s_rows_mode(path, mode, gid, err, errlen);
}
