/* worker_log.h - the worker program's log lines on stderr:
 * "tsimoa-worker[PID] LEVEL: message", filtered by the configured level
 * (0 error, 1 warn, 2 info, 3 debug); warnings about dropped messages
 * thinned out past the first few. */
#ifndef TS_WORKER_LOG_H
#define TS_WORKER_LOG_H

enum { WLOG_ERROR = 0, WLOG_WARN = 1, WLOG_INFO = 2, WLOG_DEBUG = 3 };

/* Print one line if level <= max. This function can't fail. */
void worker_log(int max, int level, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* A warning about a message dropped or ignored, counted in *count (one
 * count per connection): the first WORKER_LOG_DROP_FULL are logged in
 * full, then one in WORKER_LOG_DROP_EVERY with the count so far, so that a
 * broker sending garbage cannot fill the log. */
#define WORKER_LOG_DROP_FULL 20
#define WORKER_LOG_DROP_EVERY 1000
void worker_log_drop(int max, unsigned long long *count, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#endif
