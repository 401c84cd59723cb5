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

void worker_log_drop(int max, unsigned long long *count, const char *fmt, ...)
{
    char buf[700];
    va_list ap;
    unsigned long long n = ++*count;

    if (n > WORKER_LOG_DROP_FULL && n % WORKER_LOG_DROP_EVERY != 0)
        return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (n == WORKER_LOG_DROP_FULL)
        worker_log(max, WLOG_WARN, "%s (%d messages dropped on this connection: from now on one "
                   "line in %d)", buf, WORKER_LOG_DROP_FULL, WORKER_LOG_DROP_EVERY);
    else if (n > WORKER_LOG_DROP_FULL)
        worker_log(max, WLOG_WARN, "%s (%llu messages dropped on this connection)", buf, n);
    else
        worker_log(max, WLOG_WARN, "%s", buf);
}
