/* worker_log.h - the worker program's log lines on stderr:
 * "tsimoa-worker[PID] LEVEL: message", filtered by the configured level
 * (0 error, 1 warn, 2 info, 3 debug). */
#ifndef TS_WORKER_LOG_H
#define TS_WORKER_LOG_H

enum { WLOG_ERROR = 0, WLOG_WARN = 1, WLOG_INFO = 2, WLOG_DEBUG = 3 };

/* Print one line if level <= max. This function can't fail. */
void worker_log(int max, int level, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#endif
