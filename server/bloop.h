/* bloop.h - the broker loop's step timer: every step of a turn of the
 * loop (a client request, a worker message, dispatching jobs, a commit,
 * storing finished tables, the heartbeat sweep, connection events, a
 * slice of reclaiming space) and the turn as a whole are timed with the
 * monotonic clock; one that held the loop longer than slow_step_ms is
 * counted by kind and logged as a warning, the first of a kind at once
 * and the rest at most once per BLOOP_LOG_EVERY seconds as a count with
 * the longest; a summary goes to the log when the broker stops. The time
 * is wall-clock time: on a loaded host it includes the time the loop
 * waited for a core, which holds the clients and workers as much. The
 * fast path is one clock read and a comparison. Internal to server/. */
#ifndef TS_BLOOP_H
#define TS_BLOOP_H

#include <stddef.h>

#define BLOOP_LOG_EVERY 10.0  /* seconds between two lines of one kind */
#define BLOOP_TURN "loop turn" /* the kind of a whole turn (all its steps) */
#define BLOOP_KINDS 48        /* kinds kept (what, detail pairs) */

typedef struct bloop bloop_t;

/* slow: seconds a step may hold the loop before it counts */
bloop_t *bloop_new(double slow);
void bloop_destroy(bloop_t **l);

/* A step of kind what (a static string: "commit", "client request", ...)
 * with an optional static detail (the request's type, or NULL) that began
 * at t0 (broker_now) ends now: counted and logged when over the bound.
 * Returns now. */
double bloop_end(bloop_t *l, const char *what, const char *detail, double t0);

/* Log the counts of kinds not logged for BLOOP_LOG_EVERY seconds; called
 * once a turn (cheap when nothing is pending). */
void bloop_tick(bloop_t *l, double now);

/* Log every kind seen slow since the start (at stop). */
void bloop_summary(const bloop_t *l);

/* Steps of kind (what, detail) over the bound since the start and the
 * longest of them in seconds (0, 0 if none); with what NULL, all kinds but
 * BLOOP_TURN (a slow step makes its turn slow too). */
unsigned long bloop_slow(const bloop_t *l, const char *what, const char *detail,
                         double *longest);

#endif
