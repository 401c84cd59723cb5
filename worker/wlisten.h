/* wlisten.h - how long a worker child has heard nothing from its broker,
 * counting only the time it listened.
 *
 * A child that hears nothing for heartbeat interval x liveness takes the
 * broker for lost and reconnects. Time the child did not listen is no
 * sign of the broker's death: when the child process, or the whole
 * machine, was stopped (SIGSTOP, a suspended VM, a starved CPU), the
 * broker could not be heard meanwhile, and on waking a naive count would
 * drop a broker that is about to speak. The rule is the broker's own for
 * its workers' silence (server/bwork.c bwork_tick): the child looks at
 * its socket at least every quarter interval (its poll loop, and between
 * the chunks, throttle slices and ticks of a job it flies); a gap between
 * two looks longer than half an interval is time it did not listen, and
 * all of it but the quarter interval a look may normally take is credited
 * to the broker (its silence counts from that much later). */
#ifndef TSIMOA_WORKER_WLISTEN_H
#define TSIMOA_WORKER_WLISTEN_H

#include <stdint.h>

typedef struct {
    int64_t last_recv; /* ms: last message from the broker, moved on by the gaps */
    int64_t last_look; /* ms: the last look at the socket */
} wlisten;

/* A new connection at now (ms): nothing heard yet, silence counts from now. */
void wlisten_reset(wlisten *l, int64_t now);

/* A message came from the broker at now. */
void wlisten_heard(wlisten *l, int64_t now);

/* A look at the socket at now, with heartbeat interval interval_ms. If the
 * gap since the last look was longer than interval_ms / 2, it is credited
 * (as above) and returned (ms); else 0. */
int64_t wlisten_look(wlisten *l, int64_t now, int interval_ms);

/* A send that failed at now: it waited (up to the socket's send timeout)
 * for a broker that took no message (no connection to it, or one its
 * handshake refused). That wait was listening, not a gap: it is held
 * against the broker, never credited as time the child was stopped. */
void wlisten_send_failed(wlisten *l, int64_t now);

/* The broker's silence at now (ms): what is held against it. */
int64_t wlisten_silence(const wlisten *l, int64_t now);

/* Whether a gap wlisten_look returned is worth a warning: longer than an
 * interval and at least a second (as the broker's rule logs its own). */
int wlisten_gap_worth_logging(int64_t gap_ms, int interval_ms);

#endif
