/* store_int.h - what the store's files share: the store's structure, the
 * fault seam, the open batch, the checkpointer. Private to server/store*.c:
 *   store.c          schema, open (and the upgrade of older schemas),
 *                    close, batches, studies, analyses, notes
 *   store_results.c  result chunks: write, read, the sequential scan, the
 *                    repair of overlapping chunks
 *   store_ckpt.c     the checkpointer thread
 *   store_files.c    the lock, the files' directory, modes and group
 *   store_del.c      deleting studies and handing the space back */
#ifndef TS_STORE_INT_H
#define TS_STORE_INT_H

#include <sqlite3.h>
#include <stddef.h>

#include "server/store.h"

/* Tunables. Pages of new stores (older ones keep theirs); the page cache
 * of each connection, KiB (SQLite's negative cache_size); the log growth
 * and the delay after a commit that start a checkpoint; the most outputs
 * a chunk may have (more is taken as damage). */
#ifndef STORE_PAGE_SIZE_S
#define STORE_PAGE_SIZE_S "32768"
#endif
#define STORE_CACHE_KIB_S "-8000"
#define STORE_CKPT_BYTES (4 << 20)
#define STORE_CKPT_SECONDS 1.0
#define STORE_MAX_OUTPUTS 65536
#define STORE_BATCH_BYTES (2u << 20)
/* A chunk's outputs up to this size are bound to the INSERT; a larger
 * chunk is inserted as a zeroblob and its bytes written into the row's
 * pages (sqlite3_blob_write): SQLite then neither builds a record of the
 * whole blob in a fresh heap buffer nor copies it twice. */
#ifndef STORE_BLOB_INPLACE_BYTES
#define STORE_BLOB_INPLACE_BYTES (64u << 10)
#endif

typedef struct store_ckpt store_ckpt;

struct store {
    sqlite3 *db;
    int reader;             /* opened by store_open_reader: no writes */
    sqlite3_stmt *put, *fput, *upd, *add, *apt;
    sqlite3_stmt *putz, *unput; /* a large chunk: zeroblob, then written in place */
    int in_txn;
    size_t pending;
    size_t batch_bytes;     /* outputs' bytes in the open batch */
    double txn_t0;          /* when the open batch began (monotonic s) */
    store_fault_fn fault;
    void *fault_ud;
    store_ckpt *ck;         /* the checkpointer thread, NULL for a reader */
    store_stats st;         /* the loop's side: commits */
};

sqlite3 *store_int_db(store_t *s);
/* the fault hook's answer for op (SQLITE_OK: go ahead) */
int store_int_seam(store_t *s, const char *op);
/* open the batch (a transaction committed by store_commit) */
int store_int_begin(store_t *s, char *err, size_t errlen);
/* count n more pending changes in the batch */
void store_int_pending(store_t *s, size_t n);
/* "store: WHAT failed: message" (TS_EIO) */
int store_int_dberr(store_t *s, int rc, const char *what, char *err, size_t errlen);
/* the seam, then sqlite3_step */
int store_int_step(store_t *s, const char *op, sqlite3_stmt *st);
/* roll the open batch back (after a failed statement that must not be kept) */
void store_int_rollback(store_t *s);
/* a monotonic clock in seconds */
double store_int_now(void);

/* the checkpointer (store_ckpt.c): a thread with its own connection to
 * path that copies the write-ahead log into the database (PASSIVE: it
 * never waits for nor blocks the broker's connection) when the log has
 * grown by STORE_CKPT_BYTES since the last copy, or a second after a
 * commit left pages uncopied. store_ckpt_wal is the broker connection's
 * wal hook (it wakes the thread). */
store_ckpt *store_ckpt_start(const char *path, char *err, size_t errlen);
void store_ckpt_stop(store_ckpt *c);
int store_ckpt_wal(void *ud, sqlite3 *db, const char *name, int pages);
void store_ckpt_stats(store_ckpt *c, store_stats *st);
int store_ckpt_error(store_ckpt *c, char *err, size_t errlen);

#endif
