/* store.h - the broker's store: studies with their specs, the outputs of
 * their rows, analyses, in SQLite at PATH, and the outputs' bytes in one
 * append-only file per study, PATH.rows/ID. Outputs are stored in chunks
 * of consecutive rows: one SQLite row per chunk (not per row: at 10^6
 * rows per study the per-row statement cost would dominate the broker)
 * that names where its n x nout doubles are in the study's file and holds
 * a check of them. The bytes are written once, by a pwrite when the chunk
 * is put; only the small index row goes through SQLite's log and its
 * checkpoint. Chunks of stores made before (schema 2) keep their bytes
 * inside SQLite and are read there.
 *
 * Durability. WAL mode, synchronous=NORMAL. Results are written in
 * batches (one transaction) that the broker commits every commit_ms; a
 * chunk's bytes are in its file before its index row commits; a commit
 * writes the log but does not sync it. A checkpointer thread
 * (store_ckpt.c) syncs the result files written since its last checkpoint,
 * then the log, and copies the log into the database, at most
 * STORE_CKPT_SECONDS (1 s) after a commit, off the broker's loop.
 *   - kill -9 (any crash of the process): every committed batch is kept
 *     (the log and the files are in the OS's page cache); the open batch
 *     is lost and its rows are flown again on restart (its bytes, written
 *     but never indexed, are cut off at the next open). Never a
 *     half-written row.
 *   - power cut or OS crash: in addition, what was committed since the
 *     last checkpoint (about the last second) may be lost: results (flown
 *     again), a state change, a delete, and a study submitted in that
 *     second (its client was told it was submitted). The store stays
 *     consistent (SQLite's log checksums); an index row whose bytes did
 *     not reach the disk is found at open when its file is short or gone,
 *     or when it ends past the file's synced mark (store_rows.c) and its
 *     bytes do not match their check (the chunk is dropped and its rows
 *     are flown again, a done study runs again: store_stats.rows_dropped);
 *     below the mark, at read when its bytes do not match their check
 *     (TS_EIO naming the rows: never garbage). No commit waits for the
 *     disk.
 *
 * Every SQLite call that touches the database on the broker's connection,
 * and every write and read of a result file, goes through one seam (s_step
 * / s_exec in store.c, "rows_write" / "rows_read" in store_rows.c) that
 * first asks an optional fault hook: tests inject I/O errors and full disks
 * there. */
#ifndef TS_STORE_H
#define TS_STORE_H

#include <stddef.h>
#include <stdint.h>

typedef struct store store_t;

typedef struct {
    uint64_t id;            /* assigned by store_study_add */
    uint64_t parent;        /* 0: top-level */
    char name[128];
    char kind[32];
    char model[64];
    int state;              /* proto_state */
    uint64_t rows_total, rows_done, rows_failed;
    double submitted, started, finished; /* Unix time, 0 = not yet */
    char message[512];
    char group[128];        /* campaign child: its group */
    int64_t child_index;    /* campaign child: its index, -1 for none */
    char *spec;             /* the spec text (owned, malloc'd) */
    char *driver;           /* composite driver state JSON (owned) or NULL */
} store_study;

/* Open (creating if needed) the store at path (its result files in
 * PATH.rows/, created 0700, or 0750 when the store is group-readable, the
 * files with the store's mode and group). An older schema is upgraded
 * (store_stats.upgraded_from); every study's file is held against its
 * index (store_stats.rows_dropped, see Durability). NULL on failure with
 * a message (cannot open, not a tsimoa store, schema too new). */
store_t *store_open(const char *path, char *err, size_t errlen);
/* One broker per store: take an exclusive lock on PATH.lock (created 0600
 * beside the store) for the caller's lifetime; the OS drops it when the
 * process dies, so a crashed broker never blocks the next start. Returns
 * the lock's descriptor (keep it open; store_unlock closes it), or -1 with
 * "store PATH is in use by tsimoa-broker pid N" (TS_EIO) in err. */
int store_lock(const char *path, char *err, size_t errlen);

/* Before store_lock and store_open: the store's directory must be writable
 * (else a message that says so), and the store file is created, or an
 * existing one and its -wal, -shm and .lock files set, to mode 0600; 0640
 * and that group when group (a name or a gid) is given. SQLite gives
 * the -wal and -shm files it creates the store's mode. A store, -wal,
 * -shm or .lock that exists but is not a regular file (a directory, a
 * FIFO, a device) is refused (TS_EINVAL) before anything is touched.
 * TS_EIO / TS_EINVAL with a message naming the file. */
int store_prepare(const char *path, const char *group, char *err, size_t errlen);
/* The same mode and group for another file of the broker's (the endpoints
 * file); a missing file is left alone. */
int store_set_mode(const char *path, const char *group, char *err, size_t errlen);
void store_unlock(int fd);

/* Chunks of a study must not overlap (two brokers on one store, before
 * store_lock existed, could make them). Keeps, for every row, the chunk
 * that starts first; trims or deletes the later ones and rows past the
 * study's rows_total, recounts rows_done and rows_failed, and sets a
 * repaired study that was done back to running so that its tables are
 * computed again from the kept rows. Commits. *repaired: rows dropped (0
 * for a sound store). TS_EIO on failure. */
int store_repair_overlaps(store_t *s, uint64_t *repaired, char *err, size_t errlen);

/* A second connection that only reads (for a thread of its own: one
 * connection, one thread). It sees what the broker's connection has
 * committed; store_results_scan, store_scan_results, store_chunk_at,
 * store_chunk_next, store_results_count, store_analysis_get and
 * store_studies_load work on it; writes fail with TS_EINVAL. Closed by
 * store_close. NULL on failure with a message. */
store_t *store_open_reader(const char *path, char *err, size_t errlen);

/* Commit what is pending and close; accepts NULL, sets *s = NULL. */
void store_close(store_t **s);

/* The fault seam: fn(ud, op) is called before each statement ("begin",
 * "commit", "study_add", "study_update", "result_put", "analysis_put",
 * ...) and each write or read of a result file ("rows_write", whose
 * failure rolls the open batch back; "rows_read"); a non-zero return is
 * taken as that SQLite error code (e.g. SQLITE_IOERR, SQLITE_FULL) and the
 * step is not run. NULL removes. */
typedef int (*store_fault_fn)(void *ud, const char *op);
void store_set_fault(store_t *s, store_fault_fn fn, void *ud);

/* Insert a study (st->spec required) and commit (with whatever batch is
 * open). Sets st->id. TS_EIO on failure. */
int store_study_add(store_t *s, store_study *st, char *err, size_t errlen);
/* Update state, counts, times, message and driver state (in the open
 * batch; committed by store_commit). TS_EIO on failure. */
int store_study_update(store_t *s, const store_study *st, char *err, size_t errlen);

/* Record the outputs of rows first .. first+n-1 (consecutive) as one
 * chunk in the open batch: out[n * nout], NaN kept; the bytes are written
 * to the study's file now, the index row commits with the batch. The
 * caller (the broker's done bitmap) guarantees none of them is stored yet;
 * a chunk starting at a stored chunk's first row is refused as a
 * duplicate. Returns 1 if stored, 0 if it was a duplicate, TS_EIO on
 * failure (a failed write of the file rolls the whole batch back, with a
 * message naming the file). */
int store_results_put(store_t *s, uint64_t study, uint64_t first, size_t n,
                      const double *out, size_t nout, char *err, size_t errlen);
/* Mark a stored row as failed with the model's status and a reason. */
int store_failure_put(store_t *s, uint64_t study, uint64_t row, const char *status,
                      const char *reason, char *err, size_t errlen);
/* One row: store_results_put with n = 1, plus store_failure_put when
 * status is not NULL. Returns like store_results_put. */
int store_result_put(store_t *s, uint64_t study, uint64_t row, const char *status,
                     const char *reason, const double *out, size_t nout,
                     char *err, size_t errlen);

/* Commit the open batch (no-op if none). TS_EIO on failure: the batch is
 * rolled back and those rows are not stored. */
int store_commit(store_t *s, char *err, size_t errlen);
/* Roll the open batch back (no-op if none): its rows are not stored. */
void store_rollback(store_t *s);
/* Rows written since the last commit. */
size_t store_pending(const store_t *s);
/* The open batch holds STORE_BATCH_BYTES (2 MiB) of outputs or more:
 * commit it now, whatever commit_ms says, so that no commit writes more
 * than that (a few ms) however fast the rows come. */
int store_batch_full(const store_t *s);

/* Call cb for every study, oldest first; st is the callback's to keep
 * (free spec and driver, or take them). A non-zero cb return stops. */
int store_studies_load(store_t *s, int (*cb)(void *ud, store_study *st), void *ud,
                       char *err, size_t errlen);

/* Call cb for each stored row of study with row >= from, ascending, at
 * most limit rows (0 = all). out is valid during the call only. Returns
 * the number of rows visited or a negative code. */
typedef int (*store_row_fn)(void *ud, uint64_t row, const char *status, const char *reason,
                            const double *out, size_t nout);
long long store_results_scan(store_t *s, uint64_t study, uint64_t from, uint64_t limit,
                             store_row_fn cb, void *ud, char *err, size_t errlen);

/* The chunk holding row (the stored chunk with the largest first <= row):
 * *first, *n, *nout and a malloc'd copy of its n x nout outputs in *out
 * (the caller frees). TS_ENOTFOUND if none starts at or before row. */
int store_chunk_at(store_t *s, uint64_t study, uint64_t row, uint64_t *first, uint64_t *n,
                   size_t *nout, double **out, char *err, size_t errlen);

/* The first row of the first chunk starting after row, in *next
 * (UINT64_MAX if none). 0, or a negative code (store_del.c). */
int store_chunk_next(store_t *s, uint64_t study, uint64_t row, uint64_t *next, char *err,
                     size_t errlen);

/* One sequential pass over a study's results: cb gets every stored
 * chunk holding rows >= from (the first may start before from), in row
 * order: rows first .. first+n-1, their outputs out[n * nout] (aligned
 * doubles, valid during the call) and the failed ones among them,
 * ascending by row (status and reason valid during the call). A
 * non-zero cb return stops. Returns the rows of the chunks visited, or a
 * negative code (a damaged chunk is TS_EIO naming its row). */
typedef struct {
    uint64_t row;
    const char *status, *reason;
} store_fail;
typedef int (*store_chunk_fn)(void *ud, uint64_t first, size_t n, const double *out,
                              size_t nout, const store_fail *fails, size_t nfails);
long long store_scan_results(store_t *s, uint64_t study, uint64_t from, store_chunk_fn cb,
                             void *ud, char *err, size_t errlen);

/* Counts of stored rows for a study (all, failed). */
int store_results_count(store_t *s, uint64_t study, uint64_t *done, uint64_t *failed,
                        char *err, size_t errlen);


/* Analysis tables (JSON text) of a study: put replaces (in the batch);
 * get returns a malloc'd copy or NULL with TS_ENOTFOUND in *rc. */
int store_analysis_put(store_t *s, uint64_t study, const char *json, char *err, size_t errlen);
char *store_analysis_get(store_t *s, uint64_t study, int *rc, char *err, size_t errlen);

/* ---- deleting a study (store_del.c) ----------------------------------
 * store_study_delete removes the study's line, its analysis and its
 * failures in the open batch; its results are then removed a few chunks at
 * a time by store_reclaim (returns the chunks deleted, 0 when none are
 * left, or a negative code), and store_vacuum_step hands up to `pages`
 * free pages back to the file system (returns the free pages left, 0 when
 * done or when the store has no auto_vacuum: stores are created with
 * auto_vacuum=INCREMENTAL). The study's result file is removed by the
 * store_reclaim that finds no chunk left (the one returning 0).
 * store_orphans lists up to cap studies whose results or result file
 * outlived their line (a broker stopped mid-reclaim). */
int store_study_delete(store_t *s, uint64_t id, char *err, size_t errlen);
long long store_reclaim(store_t *s, uint64_t study, size_t max_chunks, char *err, size_t errlen);
long long store_vacuum_step(store_t *s, int pages, char *err, size_t errlen);
int store_orphans(store_t *s, uint64_t *ids, size_t cap, size_t *n, char *err, size_t errlen);

/* A short note kept with a study (e.g. "digest": the digest of the model
 * its rows are flown with): put replaces, in the open batch; get copies it
 * into buf (TS_ENOTFOUND if there is none). TS_EIO on store failures. */
int store_study_note_put(store_t *s, uint64_t study, const char *name, const char *value,
                         char *err, size_t errlen);
int store_study_note_get(store_t *s, uint64_t study, const char *name, char *buf, size_t len,
                         char *err, size_t errlen);

/* What the store's steps took, since it was opened: commits of the
 * broker's connection, and the checkpoints
 * of the checkpointer thread (log frames copied into the database, the
 * log's largest size in pages). upgraded_from: the schema a store was upgraded
 * from when it was opened (0: none). */
typedef struct {
    uint64_t commits, commit_rows;
    double commit_max_ms, commit_total_ms;
    uint64_t checkpoints, ckpt_pages, wal_pages_max, ckpt_errors;
    double ckpt_max_ms, ckpt_total_ms;
    int upgraded_from;
    int schema;             /* the schema it has now */
    uint64_t rows_dropped;  /* index rows dropped at open: their bytes were missing, or
                             * past the file's synced mark and not matching their check */
    uint64_t rows_dropped_synced; /* of those, chunks whose bytes were below their file's
                             * synced mark: they had reached the disk (no power cut's) */
    uint64_t chunks_read_back, bytes_read_back; /* at open: the chunks past their files'
                             * synced marks, read back and checked (store_rows.c) */
} store_stats;
void store_get_stats(store_t *s, store_stats *st);
/* A checkpoint failure not reported yet: TS_EIO with its message (once
 * per failure), else 0. The checkpointer keeps trying. */
int store_health(store_t *s, char *err, size_t errlen);

/* PRAGMA integrity_check == "ok", and every chunk's bytes in its study's
 * file there and matching their check (one read of every file)? 0 or
 * TS_EIO with the first problem (naming the rows). */
int store_check(store_t *s, char *err, size_t errlen);

#endif
