/* failio.c - an LD_PRELOAD shim for the storage-fault test
 * (tests/integration/fault_storage_io.sh): while the file named by
 * FAILIO_FLAG exists, every write, sync or truncate of a file whose path
 * starts with FAILIO_PATH fails with EIO, as a failing disk would; reads
 * and every other file are left alone. The test creates and removes the
 * flag to start and end the fault while the broker runs. Built without
 * sanitizers, as a plain shared object (Makefile: $(BUILD)/tests/preload). */
#include <dlfcn.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

/* 1 when the fault is on and fd is a file under FAILIO_PATH. */
static int s_hit(int fd)
{
    const char *flag = getenv("FAILIO_FLAG"), *path = getenv("FAILIO_PATH");
    char link[64], target[4096];
    ssize_t n;

    if (fd < 3 || !flag || !path || !*path || access(flag, F_OK) != 0)
        return 0;
    snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
    n = readlink(link, target, sizeof target - 1);
    if (n <= 0)
        return 0;
    target[n] = '\0';
    return strncmp(target, path, strlen(path)) == 0;
}

#define REAL(ret, name, ...)                                                                  \
    static ret (*real)(__VA_ARGS__);                                                         \
    if (!real)                                                                                \
        *(void **)&real = dlsym(RTLD_NEXT, name)

ssize_t write(int fd, const void *buf, size_t n)
{
    REAL(ssize_t, "write", int, const void *, size_t);
    if (s_hit(fd))
        return errno = EIO, -1;
    return real(fd, buf, n);
}

ssize_t pwrite(int fd, const void *buf, size_t n, off_t off)
{
    REAL(ssize_t, "pwrite", int, const void *, size_t, off_t);
    if (s_hit(fd))
        return errno = EIO, -1;
    return real(fd, buf, n, off);
}

ssize_t pwrite64(int fd, const void *buf, size_t n, off_t off)
{
    REAL(ssize_t, "pwrite64", int, const void *, size_t, off_t);
    if (s_hit(fd))
        return errno = EIO, -1;
    return real(fd, buf, n, off);
}

ssize_t writev(int fd, const struct iovec *iov, int cnt)
{
    REAL(ssize_t, "writev", int, const struct iovec *, int);
    if (s_hit(fd))
        return errno = EIO, -1;
    return real(fd, iov, cnt);
}

int fsync(int fd)
{
    REAL(int, "fsync", int);
    if (s_hit(fd))
        return errno = EIO, -1;
    return real(fd);
}

int fdatasync(int fd)
{
    REAL(int, "fdatasync", int);
    if (s_hit(fd))
        return errno = EIO, -1;
    return real(fd);
}

int ftruncate(int fd, off_t len)
{
    REAL(int, "ftruncate", int, off_t);
    if (s_hit(fd))
        return errno = EIO, -1;
    return real(fd, len);
}

int ftruncate64(int fd, off_t len)
{
    REAL(int, "ftruncate64", int, off_t);
    if (s_hit(fd))
        return errno = EIO, -1;
    return real(fd, len);
}
