/* driver.h - composite studies: a parent study that runs by spawning
 * ordinary child studies (campaigns of repeats with a comparison, the
 * stages of a robust study; later `explore` and `optimize`). A driver is a
 * table of two functions the broker calls; it keeps whatever it needs in
 * the parent's stored driver state (rec.driver, JSON) and its children
 * (found by parent id and child index), so it survives a broker restart:
 * both functions must be idempotent. Adding a kind = adding a driver_ops
 * to driver.c's table; the broker core does not change. */
#ifndef TS_DRIVER_H
#define TS_DRIVER_H

#include "server/broker_int.h"

typedef struct driver_ops {
    const char *kind;
    /* The parent's own rows (if any) are all done, or it has none: spawn
     * the first children, or finish. Also called after a restart. */
    int (*start)(broker_t *b, bstudy *parent, char *err, size_t errlen);
    /* A child reached done, failed or cancelled (child NULL after a
     * restart: look at every child). Spawn more children, or finish the
     * parent with broker_parent_finish / fail it with bstudy_fail. */
    int (*on_child_done)(broker_t *b, bstudy *parent, bstudy *child, char *err,
                         size_t errlen);
} driver_ops;

/* The driver for a kind name, or NULL (an ordinary study). */
const driver_ops *driver_find(const char *kind);

/* For drivers. Spawn (or find, when it exists) child number index with
 * this spec and group; the child is stored and queued. */
int driver_spawn(broker_t *b, bstudy *parent, int64_t index, const char *group,
                 const char *spec, bstudy **child, char *err, size_t errlen);
/* Children of a parent in index order; returns the count (fills up to cap). */
size_t driver_children(broker_t *b, const bstudy *parent, bstudy **out, size_t cap);
/* Set the parent's driver state (copied; written at the next commit). */
int driver_set_state(bstudy *parent, const char *json);

#endif
