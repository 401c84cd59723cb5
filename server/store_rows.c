/* store_rows.c - the result bytes of schema-3 chunks (see store.c's
 * schema): one append-only file per study, PATH.rows/ID, beside the store.
 * SQLite keeps a chunk's index row (study, first, n, nout, off, bytes,
 * sum); the n x nout doubles are written once, by the broker's loop, with
 * a pwrite at the study's end of file, before the index row commits.
 *
 *   - the writing connection keeps one descriptor per study it wrote to,
 *     its append point and the end of its committed chunks; a rolled-back
 *     batch moves the append point back (the bytes are overwritten);
 *   - a reader (store_open_reader, another thread) opens the files on its
 *     own and reads them with pread: no descriptor or offset is shared;
 *   - at open (store_rows_check) every study's file is held against its
 *     index: chunks whose bytes are missing or short (a power cut took the
 *     file's tail but not the log), and chunks past the file's synced mark
 *     (below) whose bytes do not match their check, are dropped with their
 *     failures and the study's counts recounted, so their rows are flown
 *     again; bytes past the last indexed chunk (a batch that never
 *     committed) are cut off; a directory of files that is missing or
 *     cannot be read while chunks name it is no power cut's: the store is
 *     refused, nothing changed; so is a store that never held a study
 *     with result files beside it (its database file emptied or lost);
 *   - every chunk's bytes carry a 64-bit check (s_sum); a chunk whose bytes
 *     do not match is reported as damage naming its rows when it is read,
 *     never handed on;
 *   - the checkpointer thread syncs the files written since its last
 *     checkpoint before it syncs the log (store_rows_sync), so an index
 *     row that reached the database file has its bytes on the disk. */
#include "server/store_int.h"

#include "base/err.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* A cheap check of a chunk's bytes: four interleaved multiply-xor chains
 * over its 64-bit words (word i goes to chain i mod 4 of its 32-byte
 * group; the words past the last whole group to chain 0), folded into one
 * at the end. Four chains, not one, so that the multiplications overlap:
 * about a cycle and a half a word, far below the cost of writing them.
 * Each step is a bijection of its chain's state, so one changed word
 * always changes the sum; it tells missing bytes (zeros), a stale or
 * shifted tail and flipped bits apart from the chunk written. No
 * cryptographic digest. Kept in the index as a signed 64-bit integer. */
static inline uint64_t s_mix(uint64_t h, uint64_t w)
{
    h = (h ^ w) * 0x100000001b3ULL;
    return h ^ (h >> 29);
}

int64_t store_rows_sum(const void *p, size_t bytes)
{
    const unsigned char *b = p;
    uint64_t h0 = 0x9e3779b97f4a7c15ULL ^ (uint64_t)bytes, h1 = 0xc2b2ae3d27d4eb4fULL,
             h2 = 0x165667b19e3779f9ULL, h3 = 0x27d4eb2f165667c5ULL, w[4];
    size_t i = 0;
    for (; i + 32 <= bytes; i += 32) {
        memcpy(w, b + i, 32);
        h0 = s_mix(h0, w[0]);
        h1 = s_mix(h1, w[1]);
        h2 = s_mix(h2, w[2]);
        h3 = s_mix(h3, w[3]);
    }
    for (; i + 8 <= bytes; i += 8) {
        memcpy(w, b + i, 8);
        h0 = s_mix(h0, w[0]);
    }
    return (int64_t)s_mix(s_mix(s_mix(h0, h1), h2), h3);
}

int store_rows_path(const store_t *s, uint64_t study, char *buf, size_t len)
{
    int n = snprintf(buf, len, "%s/%" PRIu64, s->rows_dir, study);
    return n < 0 || (size_t)n >= len ? -1 : 0;
}

/* ---- the synced mark: PATH.rows/ID.synced ----------------------------
 * "END\n" in decimal: when it was written, the first END bytes of study
 * ID's file had been synced (fdatasync returned) and were the end of
 * committed chunks. Written whole to ID.synced.tmp, synced, renamed over
 * the old mark: a power cut leaves the old mark or the new one, both true.
 * At open the chunks that end past the mark (the ones a power cut may
 * have left as zeros or stale bytes in a file of the right length) are
 * read back and checked; no mark (a store from before the marks, a
 * study's first second) means every chunk of the file. */

/* dir/STUDY followed by ext ("" for the result file itself) */
static void s_dir_path(const char *dir, uint64_t study, const char *ext, char *p, size_t len)
{
    snprintf(p, len, "%s/%" PRIu64 "%s", dir, study, ext);
}

static void s_mark(const char *dir, uint64_t study, uint64_t end)
{
    char p[4200], t[4200], line[32];
    s_dir_path(dir, study, ".synced", p, sizeof p);
    s_dir_path(dir, study, ".synced.tmp", t, sizeof t);
    int n = snprintf(line, sizeof line, "%" PRIu64 "\n", end);
    int fd = open(t, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0)
        return;
    int ok = write(fd, line, (size_t)n) == n && fdatasync(fd) == 0;
    close(fd);
    if (!ok || rename(t, p) != 0)
        (void)unlink(t);
}

/* the study's mark, 0 when there is none or it is not one line of digits */
static uint64_t s_mark_read(const char *dir, uint64_t study)
{
    char p[4200], line[32];
    s_dir_path(dir, study, ".synced", p, sizeof p);
    int fd = open(p, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return 0;
    ssize_t g = read(fd, line, sizeof line - 1);
    close(fd);
    if (g < 2 || line[g - 1] != '\n' || line[0] < '0' || line[0] > '9')
        return 0;
    line[g - 1] = 0;
    char *e;
    errno = 0;
    unsigned long long v = strtoull(line, &e, 10);
    return *e || errno ? 0 : (uint64_t)v;
}

void store_rows_unmark(store_t *s, uint64_t study)
{
    char p[4200];
    s_dir_path(s->rows_dir, study, ".synced", p, sizeof p);
    (void)unlink(p);
}

/* the writer's file of study (created on first use), or NULL with errno */
static store_rowfile *s_file(store_t *s, uint64_t study)
{
    for (size_t i = 0; i < s->nrf; i++)
        if (s->rf[i].study == study)
            return &s->rf[i];
    if (s->nrf == s->caprf) {
        size_t cap = s->caprf ? 2 * s->caprf : 8;
        store_rowfile *p = realloc(s->rf, cap * sizeof *p);
        if (!p) {
            errno = ENOMEM;
            return NULL;
        }
        s->rf = p;
        s->caprf = cap;
    }
    /* the directory and the file get the store's mode whatever the umask */
    mode_t dmode = s->rows_mode | 0100 | ((s->rows_mode & 040) ? 010 : 0);
    if (mkdir(s->rows_dir, dmode) == 0) {
        if (chmod(s->rows_dir, dmode) != 0 ||
            (s->rows_gid != (gid_t)-1 && chown(s->rows_dir, (uid_t)-1, s->rows_gid) != 0))
            return NULL;
    } else if (errno != EEXIST)
        return NULL;
    char p[4200];
    if (store_rows_path(s, study, p, sizeof p)) {
        errno = ENAMETOOLONG;
        return NULL;
    }
    int fd = open(p, O_RDWR | O_CREAT | O_CLOEXEC, s->rows_mode);
    if (fd < 0)
        return NULL;
    struct stat st;
    if (fstat(fd, &st) != 0) {
        int e = errno;
        close(fd);
        errno = e;
        return NULL;
    }
    if ((s->rows_gid != (gid_t)-1 && st.st_gid != s->rows_gid &&
         fchown(fd, (uid_t)-1, s->rows_gid) != 0) ||
        ((st.st_mode & 0777) != s->rows_mode && fchmod(fd, s->rows_mode) != 0)) {
        int e = errno;
        close(fd);
        errno = e;
        return NULL;
    }
    /* the file was cut back to its indexed end at open (or is new: a mark
     * left by a file deleted meanwhile must not vouch for its bytes) */
    if (st.st_size == 0)
        store_rows_unmark(s, study);
    store_rowfile *f = &s->rf[s->nrf++];
    f->study = study;
    f->fd = fd;
    f->end = f->committed = (uint64_t)st.st_size;
    f->dirty = 0;
    return f;
}

int store_rows_write(store_t *s, uint64_t study, const void *buf, size_t bytes, uint64_t *off,
                     char *err, size_t errlen)
{
    char p[4200];
    store_rows_path(s, study, p, sizeof p);
    int r = store_int_seam(s, "rows_write");
    if (r != SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: writing results to %s failed: %s (the batch "
                      "is rolled back%s%s)", p,
                      r == SQLITE_FULL ? "No space left on device" : "Input/output error",
                      r == SQLITE_FULL ? "; " : "", r == SQLITE_FULL ? STORE_FULL_FIX : "");
    store_rowfile *f = s_file(s, study);
    if (!f)
        return ts_err(err, errlen, TS_EIO, "store: cannot open the results file %s: %s (the "
                      "batch is rolled back)", p, strerror(errno));
    const char *b = buf;
    size_t done = 0;
    while (done < bytes) {
        ssize_t w = pwrite(f->fd, b + done, bytes - done, (off_t)(f->end + done));
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            int full = w < 0 && (errno == ENOSPC || errno == EDQUOT);
            int big = w < 0 && errno == EFBIG;
            return ts_err(err, errlen, TS_EIO, "store: writing results to %s failed: %s (the "
                          "batch is rolled back%s%s)", p,
                          w < 0 ? strerror(errno) : "nothing written", full || big ? "; " : "",
                          full ? STORE_FULL_FIX : big ? STORE_FSIZE_FIX : "");
        }
        done += (size_t)w;
    }
    *off = f->end;
    f->end += bytes;
    f->dirty = 1;
    return TS_OK;
}

void store_rows_unwrite(store_t *s, uint64_t study, size_t bytes)
{
    for (size_t i = 0; i < s->nrf; i++)
        if (s->rf[i].study == study && s->rf[i].end >= s->rf[i].committed + bytes)
            s->rf[i].end -= bytes;
}

void store_rows_fsync_all(store_t *s)
{
    for (size_t i = 0; i < s->nrf; i++)
        if (fdatasync(s->rf[i].fd) == 0)
            s_mark(s->rows_dir, s->rf[i].study, s->rf[i].committed);
}

void store_rows_committed(store_t *s)
{
    for (size_t i = 0; i < s->nrf; i++) {
        store_rowfile *f = &s->rf[i];
        if (f->dirty && s->ck)
            store_ckpt_note(s->ck, f->study, f->end);
        f->committed = f->end;
        f->dirty = 0;
    }
}

void store_rows_rolled_back(store_t *s)
{
    for (size_t i = 0; i < s->nrf; i++) {
        s->rf[i].end = s->rf[i].committed;
        s->rf[i].dirty = 0;
    }
}

void store_rows_forget(store_t *s, uint64_t study)
{
    for (size_t i = 0; i < s->nrf; i++)
        if (s->rf[i].study == study) {
            close(s->rf[i].fd);
            s->rf[i] = s->rf[--s->nrf];
            break;
        }
    if (s->rd_fd >= 0 && s->rd_study == study) {
        close(s->rd_fd);
        s->rd_fd = -1;
    }
}

void store_rows_close(store_t *s)
{
    for (size_t i = 0; i < s->nrf; i++)
        close(s->rf[i].fd);
    free(s->rf);
    s->rf = NULL;
    s->nrf = s->caprf = 0;
    if (s->rd_fd >= 0)
        close(s->rd_fd);
    s->rd_fd = -1;
    free(s->rows_dir);
    s->rows_dir = NULL;
}

int store_rows_read(store_t *s, uint64_t study, uint64_t first, uint64_t n, uint64_t off,
                    uint64_t bytes, int64_t sum, void *buf, char *err, size_t errlen)
{
    char p[4200];
    store_rows_path(s, study, p, sizeof p);
    int r = store_int_seam(s, "rows_read");
    if (r != SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: reading results from %s failed: "
                      "Input/output error", p);
    if (s->rd_fd < 0 || s->rd_study != study) {
        if (s->rd_fd >= 0)
            close(s->rd_fd);
        s->rd_fd = open(p, O_RDONLY | O_CLOEXEC);
        s->rd_study = study;
        if (s->rd_fd < 0)
            return ts_err(err, errlen, TS_EIO, "store: rows %" PRIu64 "..%" PRIu64 " of study "
                          "%" PRIu64 " are damaged: their file %s cannot be opened: %s", first,
                          first + n - 1, study, p, strerror(errno));
    }
    size_t done = 0;
    while (done < bytes) {
        ssize_t g = pread(s->rd_fd, (char *)buf + done, (size_t)bytes - done,
                          (off_t)(off + done));
        if (g < 0 && errno == EINTR)
            continue;
        if (g < 0)
            return ts_err(err, errlen, TS_EIO, "store: reading rows %" PRIu64 "..%" PRIu64
                          " of study %" PRIu64 " from %s failed: %s", first, first + n - 1,
                          study, p, strerror(errno));
        if (g == 0)
            return ts_err(err, errlen, TS_EIO, "store: rows %" PRIu64 "..%" PRIu64 " of study "
                          "%" PRIu64 " are damaged: %s ends before their bytes", first,
                          first + n - 1, study, p);
        done += (size_t)g;
    }
    if (store_rows_sum(buf, (size_t)bytes) != sum)
        return ts_err(err, errlen, TS_EIO, "store: rows %" PRIu64 "..%" PRIu64 " of study %"
                      PRIu64 " are damaged: their bytes in %s do not match their check (a "
                      "changed file or a failing disk): restore the store and its result files "
                      "from a backup, or, to fly these rows and those stored after them again, "
                      "stop the broker, truncate -s %" PRIu64 " that file and start it", first,
                      first + n - 1, study, p, off);
    return TS_OK;
}

/* *buf (*cap bytes) holds at least need bytes */
static int s_room(void **buf, size_t *cap, size_t need, char *err, size_t errlen)
{
    if (need <= *cap)
        return TS_OK;
    void *p = realloc(*buf, need);
    if (!p)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    *buf = p;
    *cap = need;
    return TS_OK;
}

int store_rows_verify(store_t *s, char *err, size_t errlen)
{
    sqlite3_stmt *q = NULL;
    if (sqlite3_prepare_v2(s->db, "SELECT study, first, n, off, bytes, sum FROM results WHERE "
                           "off IS NOT NULL ORDER BY study, first", -1, &q, NULL) != SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(s->db));
    void *buf = NULL;
    size_t cap = 0;
    int r, rc = TS_OK;
    while (rc == TS_OK && (r = sqlite3_step(q)) == SQLITE_ROW) {
        sqlite3_int64 bytes = sqlite3_column_int64(q, 4);
        if (bytes < 0 || bytes > (sqlite3_int64)INT32_MAX) {
            rc = ts_err(err, errlen, TS_EIO, "store: the chunk at row %lld of study %lld is "
                        "damaged (%lld bytes)", sqlite3_column_int64(q, 1),
                        sqlite3_column_int64(q, 0), bytes);
            break;
        }
        if ((rc = s_room(&buf, &cap, (size_t)bytes, err, errlen)))
            break;
        rc = store_rows_read(s, (uint64_t)sqlite3_column_int64(q, 0),
                             (uint64_t)sqlite3_column_int64(q, 1),
                             (uint64_t)sqlite3_column_int64(q, 2),
                             (uint64_t)sqlite3_column_int64(q, 3), (uint64_t)bytes,
                             sqlite3_column_int64(q, 5), buf, err, errlen);
    }
    if (rc == TS_OK && r != SQLITE_DONE)
        rc = ts_err(err, errlen, TS_EIO, "store: reading the results index failed: %s",
                    sqlite3_errmsg(s->db));
    sqlite3_finalize(q);
    free(buf);
    return rc;
}

/* ---- at open: the files against the index --------------------------- */

/* run one statement of the drops at open (its message names study) */
static int s_drop_exec(store_t *s, uint64_t study, const char *sql, char *err, size_t errlen)
{
    char *msg = NULL;
    int rc = sqlite3_exec(s->db, sql, NULL, NULL, &msg);
    if (rc != SQLITE_OK) {
        ts_err(err, errlen, TS_EIO, "store: dropping the rows of study %" PRIu64 " whose "
               "bytes are missing or damaged failed: %s", study, msg ? msg : sqlite3_errstr(rc));
        sqlite3_free(msg);
        return TS_EIO;
    }
    return TS_OK;
}

/* recount study after some of its chunks were dropped; a done study is
 * running again (its rows are flown again, its tables computed anew) */
static int s_recount(store_t *s, uint64_t study, char *err, size_t errlen)
{
    char sql[640];
    snprintf(sql, sizeof sql,
             "UPDATE studies SET rows_done=(SELECT coalesce(sum(n),0) FROM results WHERE "
             "study=%1$" PRIu64 "), rows_failed=(SELECT count(*) FROM failures WHERE study=%1$"
             PRIu64 "), state=CASE WHEN state=2 THEN 1 ELSE state END, finished=CASE WHEN "
             "state=2 THEN 0 ELSE finished END WHERE id=%1$" PRIu64 ";"
             "DELETE FROM analyses WHERE study=%1$" PRIu64 " AND (SELECT state FROM studies "
             "WHERE id=%1$" PRIu64 ") = 1", study);
    return s_drop_exec(s, study, sql, err, errlen);
}

/* drop study's chunks whose bytes end past size (their failures with them) */
static int s_drop_short(store_t *s, uint64_t study, uint64_t size, uint64_t *dropped,
                        char *err, size_t errlen)
{
    char sql[2][640];
    snprintf(sql[0], sizeof sql[0],
             "DELETE FROM failures WHERE study=%1$" PRIu64 " AND EXISTS (SELECT 1 FROM results r "
             "WHERE r.study=%1$" PRIu64 " AND r.off IS NOT NULL AND r.off + r.bytes > %2$" PRIu64
             " AND failures.row >= r.first AND failures.row < r.first + r.n)", study, size);
    snprintf(sql[1], sizeof sql[1],
             "DELETE FROM results WHERE study=%1$" PRIu64 " AND off IS NOT NULL AND "
             "off + bytes > %2$" PRIu64, study, size);
    for (int i = 0; i < 2; i++) {
        if (s_drop_exec(s, study, sql[i], err, errlen))
            return TS_EIO;
        if (i == 1)
            *dropped += (uint64_t)sqlite3_changes(s->db);
    }
    return s_recount(s, study, err, errlen);
}

/* Append x to the growing array *v (*n used of *cap). */
static int s_push(uint64_t **v, size_t *n, size_t *cap, uint64_t x, char *err, size_t errlen)
{
    if (*n == *cap) {
        size_t c = *cap ? 2 * *cap : 16;
        uint64_t *p = realloc(*v, c * sizeof *p);
        if (!p)
            return ts_err(err, errlen, TS_ENOMEM, "out of memory");
        *v = p;
        *cap = c;
    }
    (*v)[(*n)++] = x;
    return TS_OK;
}

/* read back study's chunks that end past mark and drop those whose bytes
 * cannot be read whole or do not match their check (a power cut that left
 * the file's length but not its bytes), with their failures */
static int s_drop_damaged(store_t *s, uint64_t study, uint64_t mark, uint64_t *dropped,
                          char *err, size_t errlen)
{
    sqlite3_stmt *q = NULL;
    if (sqlite3_prepare_v2(s->db, "SELECT first, n, off, bytes, sum FROM results WHERE study=? "
                           "AND off IS NOT NULL AND off + bytes > ? ORDER BY first", -1, &q,
                           NULL) != SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(s->db));
    sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
    sqlite3_bind_int64(q, 2, (sqlite3_int64)mark);
    void *buf = NULL;
    size_t cap = 0, nbad = 0, capbad = 0;
    uint64_t *bad = NULL; /* first, n of each damaged chunk */
    int r, rc = TS_OK;
    char why[256];
    while (rc == TS_OK && (r = sqlite3_step(q)) == SQLITE_ROW) {
        sqlite3_int64 first = sqlite3_column_int64(q, 0), n = sqlite3_column_int64(q, 1);
        sqlite3_int64 bytes = sqlite3_column_int64(q, 3);
        int ok = bytes >= 0 && bytes <= (sqlite3_int64)INT32_MAX;
        if (ok && (rc = s_room(&buf, &cap, (size_t)bytes, err, errlen)))
            break;
        if (ok) {
            s->st.chunks_read_back++;
            s->st.bytes_read_back += (uint64_t)bytes;
        }
        ok = ok && store_rows_read(s, study, (uint64_t)first, (uint64_t)n,
                                   (uint64_t)sqlite3_column_int64(q, 2), (uint64_t)bytes,
                                   sqlite3_column_int64(q, 4), buf, why, sizeof why) == TS_OK;
        if (ok)
            continue;
        if ((rc = s_push(&bad, &nbad, &capbad, (uint64_t)first, err, errlen)) == TS_OK)
            rc = s_push(&bad, &nbad, &capbad, (uint64_t)n, err, errlen);
    }
    if (rc == TS_OK && r != SQLITE_DONE)
        rc = ts_err(err, errlen, TS_EIO, "store: reading the results index failed: %s",
                    sqlite3_errmsg(s->db));
    sqlite3_finalize(q);
    free(buf);
    for (size_t i = 0; rc == TS_OK && i < nbad; i += 2) {
        char sql[400];
        snprintf(sql, sizeof sql, "DELETE FROM failures WHERE study=%1$" PRIu64 " AND row >= "
                 "%2$" PRIu64 " AND row < %2$" PRIu64 " + %3$" PRIu64 "; DELETE FROM results "
                 "WHERE study=%1$" PRIu64 " AND first=%2$" PRIu64, study, bad[i], bad[i + 1]);
        rc = s_drop_exec(s, study, sql, err, errlen);
    }
    if (rc == TS_OK && nbad) {
        *dropped += nbad / 2;
        rc = s_recount(s, study, err, errlen);
    }
    free(bad);
    return rc;
}

/* the end of study's indexed bytes, 0 if none; -1 on failure */
static long long s_indexed_end(store_t *s, uint64_t study)
{
    sqlite3_stmt *q = NULL;
    long long end = -1;
    if (sqlite3_prepare_v2(s->db, "SELECT coalesce(max(off + bytes), 0) FROM results WHERE "
                           "study=? AND off IS NOT NULL", -1, &q, NULL) == SQLITE_OK) {
        sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
        if (sqlite3_step(q) == SQLITE_ROW)
            end = sqlite3_column_int64(q, 0);
    }
    sqlite3_finalize(q);
    return end;
}

/* hold one study's file (size: -1 if there is none) against its index:
 * chunks past the file's end dropped, chunks past its synced mark read
 * back and the damaged ones dropped, bytes past the last chunk cut off,
 * and the mark moved to the end of the chunks kept (after a sync) */
static int s_check_one(store_t *s, uint64_t study, long long size, uint64_t *dropped,
                       int *marked, char *err, size_t errlen)
{
    long long end = s_indexed_end(s, study);
    if (end < 0)
        return ts_err(err, errlen, TS_EIO, "store: reading the results index failed: %s",
                      sqlite3_errmsg(s->db));
    long long have = size < 0 ? 0 : size;
    if (end > have) {
        /* the chunks the file's mark vouches for: cut off by something else */
        uint64_t m0 = size < 0 ? 0 : s_mark_read(s->rows_dir, study);
        sqlite3_stmt *q = NULL;
        if (m0 > (uint64_t)have &&
            sqlite3_prepare_v2(s->db, "SELECT count(*) FROM results WHERE study=? AND off IS "
                               "NOT NULL AND off + bytes > ? AND off + bytes <= ?", -1, &q,
                               NULL) == SQLITE_OK) {
            sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
            sqlite3_bind_int64(q, 2, have);
            sqlite3_bind_int64(q, 3, (sqlite3_int64)m0);
            if (sqlite3_step(q) == SQLITE_ROW)
                s->st.rows_dropped_synced += (uint64_t)sqlite3_column_int64(q, 0);
        }
        sqlite3_finalize(q);
        int rc = s_drop_short(s, study, (uint64_t)have, dropped, err, errlen);
        if (rc)
            return rc;
        if ((end = s_indexed_end(s, study)) < 0)
            return ts_err(err, errlen, TS_EIO, "store: reading the results index failed: %s",
                          sqlite3_errmsg(s->db));
    }
    if (size < 0) {
        store_rows_unmark(s, study);
        return TS_OK;
    }
    /* a mark past the index (the log lost its last chunks' lines) still
     * vouches for the bytes below it */
    uint64_t mark = s_mark_read(s->rows_dir, study), was = mark;
    if (mark > (uint64_t)end)
        mark = (uint64_t)end;
    if ((uint64_t)end > mark) {
        int rc = s_drop_damaged(s, study, mark, dropped, err, errlen);
        if (rc)
            return rc;
        if ((end = s_indexed_end(s, study)) < 0)
            return ts_err(err, errlen, TS_EIO, "store: reading the results index failed: %s",
                          sqlite3_errmsg(s->db));
    }
    char p[4200];
    store_rows_path(s, study, p, sizeof p);
    if (size > end && truncate(p, (off_t)end) != 0)
        return ts_err(err, errlen, TS_EIO, "store: cannot cut %s back to its %lld indexed "
                      "bytes: %s", p, end, strerror(errno));
    if (was != (uint64_t)end) {
        /* every chunk kept was checked or below the mark: on the disk once
         * synced */
        *marked = 1;
        int fd = open(p, O_RDONLY | O_CLOEXEC);
        if (fd >= 0 && fdatasync(fd) == 0 && end > 0)
            s_mark(s->rows_dir, study, (uint64_t)end);
        else
            store_rows_unmark(s, study);
        if (fd >= 0)
            close(fd);
    }
    return TS_OK;
}

/* the chunks whose bytes are in the result files, and their studies */
static int s_file_chunks(store_t *s, long long *chunks, long long *studies, char *err,
                         size_t errlen)
{
    sqlite3_stmt *q = NULL;
    int rc = sqlite3_prepare_v2(s->db, "SELECT count(*), count(DISTINCT study) FROM results "
                                "WHERE off IS NOT NULL", -1, &q, NULL);
    if (rc == SQLITE_OK && (rc = sqlite3_step(q)) == SQLITE_ROW) {
        *chunks = sqlite3_column_int64(q, 0);
        *studies = sqlite3_column_int64(q, 1);
        rc = SQLITE_OK;
    }
    sqlite3_finalize(q);
    if (rc != SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: reading the results index failed: %s",
                      sqlite3_errmsg(s->db));
    return TS_OK;
}

/* The directory of the result files cannot be read (errno says why): a
 * store whose chunks are in it is refused, nothing changed. A store
 * copied without it (or a directory lost) is not a power cut: dropping
 * the chunks would throw away their index, which the files, restored,
 * would need. */
static int s_no_dir(store_t *s, int why, char *err, size_t errlen)
{
    long long chunks = 0, studies = 0;
    if (s_file_chunks(s, &chunks, &studies, err, errlen))
        return TS_EIO;
    if (chunks == 0)
        return TS_OK; /* made when first written */
    if (why == ENOENT)
        return ts_err(err, errlen, TS_EIO,
                      "store: the directory of its result files, %s, is missing, and the store "
                      "names %lld chunks of %lld studies in it: restore it beside the store (a "
                      "copy of the store is the file, its -wal file and that directory, taken "
                      "together); to give those rows up and fly them again instead, create it "
                      "empty (mkdir -m 700 %s); nothing was changed", s->rows_dir, chunks,
                      studies, s->rows_dir);
    return ts_err(err, errlen, TS_EIO,
                  "store: cannot read the directory of its result files, %s: %s (the store "
                  "names %lld chunks of %lld studies in it): make it a directory the broker can "
                  "read; nothing was changed", s->rows_dir, strerror(why), chunks, studies);
}

/* A result file (p) beside a store that never had a study: the store that
 * wrote it is not this one (an emptied or lost database file, a log
 * deleted that held everything): refused, the files left as they are.
 * Cutting them back to their index, none, and removing them as no
 * study's would destroy every row they hold. */
static int s_foreign_files(store_t *s, const char *p, char *err, size_t errlen)
{
    sqlite3_stmt *q = NULL;
    long long used = 1;
    if (sqlite3_prepare_v2(s->db, "SELECT (SELECT count(*) FROM sqlite_sequence WHERE "
                           "name='studies') + (SELECT count(*) FROM studies) + (SELECT "
                           "count(*) FROM results)", -1, &q, NULL) == SQLITE_OK &&
        sqlite3_step(q) == SQLITE_ROW)
        used = sqlite3_column_int64(q, 0);
    sqlite3_finalize(q);
    if (used)
        return TS_OK;
    return ts_err(err, errlen, TS_EIO,
                  "store: the store has never held a study, but %s holds result files (%s): "
                  "they are another store's, whose database file is missing, empty or lost "
                  "its log: restore that file (with its -wal file) from a backup, or move %s "
                  "aside to start a new store here; the result files were left as they are",
                  s->rows_dir, p, s->rows_dir);
}

int store_rows_check(store_t *s, uint64_t *dropped, char *err, size_t errlen)
{
    *dropped = 0;
    int rc = TS_OK, marked = 0;
    /* the files there are */
    DIR *d = opendir(s->rows_dir);
    if (!d && s_no_dir(s, errno, err, errlen))
        return TS_EIO;
    uint64_t *seen = NULL;
    size_t nseen = 0, cap = 0;
    if (d) {
        struct dirent *e;
        while (rc == TS_OK && (e = readdir(d))) {
            char *end;
            errno = 0;
            unsigned long long id = strtoull(e->d_name, &end, 10);
            if (end == e->d_name || errno || e->d_name[0] == '0')
                continue;
            char p[4200];
            struct stat st;
            store_rows_path(s, id, p, sizeof p);
            /* a mark's temporary file (a stop between its write and its
             * rename), a mark whose file is gone (deleted meanwhile) */
            if (!strcmp(end, ".synced.tmp") ||
                (!strcmp(end, ".synced") && stat(p, &st) != 0 && errno == ENOENT)) {
                s_dir_path(s->rows_dir, id, end, p, sizeof p);
                (void)unlink(p);
                continue;
            }
            if (*end)
                continue;
            if (stat(p, &st) != 0 || !S_ISREG(st.st_mode))
                continue;
            if (nseen == 0 && (rc = s_foreign_files(s, p, err, errlen)))
                break;
            if ((rc = s_push(&seen, &nseen, &cap, id, err, errlen)))
                break;
            rc = s_check_one(s, id, (long long)st.st_size, dropped, &marked, err, errlen);
        }
        closedir(d);
    }
    /* studies whose chunks point into a file that is not there */
    sqlite3_stmt *q = NULL;
    if (rc == TS_OK &&
        sqlite3_prepare_v2(s->db, "SELECT DISTINCT study FROM results WHERE off IS NOT NULL",
                           -1, &q, NULL) == SQLITE_OK) {
        uint64_t *gone = NULL;
        size_t ngone = 0, gcap = 0;
        while (rc == TS_OK && sqlite3_step(q) == SQLITE_ROW) {
            uint64_t id = (uint64_t)sqlite3_column_int64(q, 0);
            size_t i = 0;
            while (i < nseen && seen[i] != id)
                i++;
            if (i < nseen)
                continue;
            if ((rc = s_push(&gone, &ngone, &gcap, id, err, errlen)))
                break;
        }
        sqlite3_finalize(q);
        for (size_t i = 0; rc == TS_OK && i < ngone; i++)
            rc = s_check_one(s, gone[i], -1, dropped, &marked, err, errlen);
        free(gone);
    }
    free(seen);
    /* the marks moved above: their renames on the disk */
    int fd = marked ? open(s->rows_dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC) : -1;
    if (fd >= 0) {
        (void)fsync(fd);
        close(fd);
    }
    return rc;
}

int store_rows_orphans(store_t *s, uint64_t *ids, size_t cap, size_t *n)
{
    DIR *d = opendir(s->rows_dir);
    if (!d)
        return TS_OK;
    sqlite3_stmt *q = NULL;
    if (sqlite3_prepare_v2(s->db, "SELECT (SELECT count(*) FROM studies WHERE id=?1) + "
                           "(SELECT count(*) FROM results WHERE study=?1)", -1, &q,
                           NULL) != SQLITE_OK) {
        closedir(d);
        return TS_EIO;
    }
    struct dirent *e;
    while (*n < cap && (e = readdir(d))) {
        char *end;
        errno = 0;
        unsigned long long id = strtoull(e->d_name, &end, 10);
        if (*end || end == e->d_name || errno || e->d_name[0] == '0')
            continue;
        sqlite3_bind_int64(q, 1, (sqlite3_int64)id);
        if (sqlite3_step(q) == SQLITE_ROW && sqlite3_column_int64(q, 0) == 0)
            ids[(*n)++] = id;
        sqlite3_reset(q);
    }
    sqlite3_finalize(q);
    closedir(d);
    return TS_OK;
}

void store_rows_sync(const char *dir, const store_tosync *v, size_t n)
{
    char p[4200];
    for (size_t i = 0; i < n; i++) {
        s_dir_path(dir, v[i].study, "", p, sizeof p);
        int fd = open(p, O_RDONLY | O_CLOEXEC);
        if (fd >= 0) {
            int ok = fdatasync(fd) == 0;
            close(fd);
            if (ok)
                s_mark(dir, v[i].study, v[i].end);
        }
    }
    /* the directory too: a new file's name, the marks' renames */
    int fd = n ? open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC) : -1;
    if (fd >= 0) {
        (void)fsync(fd);
        close(fd);
    }
}
