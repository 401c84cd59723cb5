/* slog.c - see slog.h. */
#include "server/slog.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <sys/time.h>
#include <time.h>

static int s_level = SLOG_INFO;
static const char *const s_names[] = {"error", "warn", "info", "debug"};

void slog_set_level(int level)
{
    s_level = level < SLOG_ERROR ? SLOG_ERROR : level > SLOG_DEBUG ? SLOG_DEBUG : level;
}

int slog_get_level(void)
{
    return s_level;
}

int slog_level_from_name(const char *s)
{
    for (int i = 0; i < 4; i++)
        if (strcmp(s, s_names[i]) == 0)
            return i;
    return -1;
}

void slog(int level, const char *fmt, ...)
{
    if (level > s_level || level < 0)
        return;
    struct timeval tv;
    gettimeofday(&tv, NULL);
    struct tm tm;
    gmtime_r(&tv.tv_sec, &tm);
    char line[2048];
    int k = snprintf(line, sizeof line, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ tsimoa-broker %s: ",
                     tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min,
                     tm.tm_sec, (int)(tv.tv_usec / 1000), s_names[level]);
    va_list ap;
    va_start(ap, fmt);
    if (k > 0 && (size_t)k < sizeof line)
        vsnprintf(line + k, sizeof line - (size_t)k, fmt, ap);
    va_end(ap);
    fprintf(stderr, "%s\n", line);
}
