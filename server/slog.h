/* slog.h - the broker's log: one line per event on stderr,
 * "2026-12-13T07:40:00.123Z tsimoa-broker LEVEL: message", filtered by the
 * configured level. Process-wide (the broker is one thread). */
#ifndef TS_SLOG_H
#define TS_SLOG_H

enum { SLOG_ERROR = 0, SLOG_WARN = 1, SLOG_INFO = 2, SLOG_DEBUG = 3 };

/* Set the most verbose level printed (default SLOG_INFO). */
void slog_set_level(int level);
int slog_get_level(void);

/* "error", "warn", "info", "debug" -> level; -1 if unknown. */
int slog_level_from_name(const char *s);

/* Print one line if level <= the set level. This function can't fail. */
void slog(int level, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#endif
