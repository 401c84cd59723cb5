/* worker_log.c - see worker_log.h. */
#include "worker/worker_log.h"

#include <stdarg.h>
#include <stdio.h>
#include <unistd.h>

void worker_log(int max, int level, const char *fmt, ...)
{
    static const char *const names[] = { "error", "warn", "info", "debug" };
    char buf[768];
    va_list ap;

    if (level > max || level < 0 || level > 3)
        return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    /* one write per line so children's lines do not interleave */
    fprintf(stderr, "tsimoa-worker[%d] %s: %s\n", (int)getpid(), names[level], buf);
}
