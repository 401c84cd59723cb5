/* store_int.h - what the store's files share: the store's structure, the
 * fault seam, the open batch, the checkpointer. Private to server/store*.c:
 *   store.c          schema, open (and the upgrade of older schemas),
 *                    close, batches, studies, analyses, notes
 *   store_results.c  result chunks: write, read, the sequential scan, the
 *                    repair of overlapping chunks
 *   store_ckpt.c     the checkpointer thread
 *   store_files.c    the lock, the files' directory, modes and group
 *   store_del.c      deleting studies and handing the space back
 *   store_rows.c     the result bytes of a study in its file PATH.rows/ID */
#ifndef TS_STORE_INT_H
#define TS_STORE_INT_H

#include <sqlite3.h>
#include <stddef.h>
#include <sys/types.h>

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

typedef struct store_ckpt store_ckpt;

/* the writer's file of one study's result bytes (store_rows.c) */
typedef struct {
    uint64_t study;
    int fd;
    uint64_t end;       /* the append point: bytes of this batch's chunks included */
    uint64_t committed; /* the end of the committed chunks' bytes */
    int dirty;          /* written in the open batch */
} store_rowfile;

struct store {
    sqlite3 *db;
    int reader;             /* opened by store_open_reader: no writes */
    sqlite3_stmt *put, *fput, *upd, *add, *apt;
    int in_txn;
    size_t pending;
    size_t batch_bytes;     /* outputs' bytes in the open batch */
    double txn_t0;          /* when the open batch began (monotonic s) */
    store_fault_fn fault;
    void *fault_ud;
    store_ckpt *ck;         /* the checkpointer thread, NULL for a reader */
    store_stats st;         /* the loop's side: commits */
    char *rows_dir;         /* PATH.rows: the studies' result files */
    mode_t rows_mode;       /* the store's mode (0600 or 0640) for them */
    gid_t rows_gid;         /* and its group ((gid_t)-1: leave it) */
    store_rowfile *rf;      /* the writer's open files */
    size_t nrf, caprf;
    int rd_fd;              /* the file last read (this connection's own), -1 */
    uint64_t rd_study;
};

sqlite3 *store_int_db(store_t *s);
/* the fault hook's answer for op (SQLITE_OK: go ahead) */
int store_int_seam(store_t *s, const char *op);
/* open the batch (a transaction committed by store_commit) */
int store_int_begin(store_t *s, char *err, size_t errlen);
/* count n more pending changes in the batch */
void store_int_pending(store_t *s, size_t n);
/* "store: WHAT failed: message" (TS_EIO) */
/* What an operator does about a full disk, for the store's messages */
#define STORE_FULL_FIX                                                                        \
    "the file system of the store is full: free space there, then submit the study again; "   \
    "what is stored is kept"
/* ... and about a damaged database file (SQLITE_CORRUPT, SQLITE_NOTADB) */
#define STORE_CORRUPT_FIX                                                                     \
    "the store's database file is damaged: stop the broker, move the file and its -wal and "  \
    "-shm files aside, and restore the store from a backup (SERVER.md: Backing up and "     \
    "restoring the store; sqlite3 FILE .recover may save what is left)"
/* ... and about a file that reached the broker's file size limit (EFBIG) */
#define STORE_FSIZE_FIX                                                                       \
    "the broker runs with a file size limit (RLIMIT_FSIZE: ulimit -f, LimitFSIZE= in a "      \
    "systemd unit), and a write past it fails: raise it, restart the broker and submit a "    \
    "failed study again; what is stored is kept"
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
/* study's file got bytes in a committed batch, its committed chunks now
 * ending at end: sync it (and mark it synced to end) before the next
 * checkpoint syncs the log */
void store_ckpt_note(store_ckpt *c, uint64_t study, uint64_t end);
/* a study whose file is to be synced, and the end of its committed chunks
 * (what its mark will say) */
typedef struct {
    uint64_t study, end;
} store_tosync;

/* the result files (store_rows.c): the check of a chunk's bytes; a
 * study's file name; write bytes at the study's append point (*off: where;
 * the seam's op "rows_write"); the batch committed or rolled back (the
 * append points follow); a study's file closed (it is being deleted);
 * everything closed; a chunk's bytes read back and checked (the seam's op
 * "rows_read"; TS_EIO naming the rows when missing, short or not matching);
 * at open, the files held against the index (*dropped: index rows removed
 * because their bytes are missing, or, past the file's synced mark, do not
 * match their check); result files without a study line or a chunk;
 * fdatasync the files of v[0..n) in dir and mark each synced to its end
 * (PATH.rows/ID.synced: "END\n", replaced by a rename; the first END bytes
 * were on the disk when it was written); every writer's file synced and
 * marked (at close); a study's mark removed (its file is deleted or new) */
int64_t store_rows_sum(const void *p, size_t bytes);
int store_rows_path(const store_t *s, uint64_t study, char *buf, size_t len);
int store_rows_write(store_t *s, uint64_t study, const void *buf, size_t bytes, uint64_t *off,
                     char *err, size_t errlen);
void store_rows_unwrite(store_t *s, uint64_t study, size_t bytes);
void store_rows_committed(store_t *s);
void store_rows_rolled_back(store_t *s);
void store_rows_forget(store_t *s, uint64_t study);
void store_rows_unmark(store_t *s, uint64_t study);
void store_rows_close(store_t *s);
int store_rows_read(store_t *s, uint64_t study, uint64_t first, uint64_t n, uint64_t off,
                    uint64_t bytes, int64_t sum, void *buf, char *err, size_t errlen);
int store_rows_check(store_t *s, uint64_t *dropped, char *err, size_t errlen);
int store_rows_orphans(store_t *s, uint64_t *ids, size_t cap, size_t *n);
void store_rows_sync(const char *dir, const store_tosync *v, size_t n);
void store_rows_fsync_all(store_t *s);
/* every chunk in a file read back and checked (store_check) */
int store_rows_verify(store_t *s, char *err, size_t errlen);

#endif
