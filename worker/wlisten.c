/* wlisten.c - see wlisten.h. */
#include "worker/wlisten.h"

void wlisten_reset(wlisten *l, int64_t now)
{
    l->last_recv = l->last_look = now;
}

void wlisten_heard(wlisten *l, int64_t now)
{
    l->last_recv = now;
    l->last_look = now;
}

int64_t wlisten_look(wlisten *l, int64_t now, int interval_ms)
{
    int64_t gap = now - l->last_look;
    l->last_look = now;
    if (gap <= (int64_t)interval_ms / 2)
        return 0;
    int64_t away = gap - (int64_t)interval_ms / 4;
    l->last_recv = l->last_recv + away < now ? l->last_recv + away : now;
    return gap;
}

void wlisten_send_failed(wlisten *l, int64_t now)
{
    l->last_look = now;
}

int64_t wlisten_silence(const wlisten *l, int64_t now)
{
    return now - l->last_recv;
}

int wlisten_gap_worth_logging(int64_t gap_ms, int interval_ms)
{
    return gap_ms > interval_ms && gap_ms >= 1000;
}
