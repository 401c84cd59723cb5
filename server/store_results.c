/* store_results.c - result chunks (see store.h): writing them in the open
 * batch, reading them back (a row range, one chunk, counts), the one-pass
 * sequential scan of a study, and the repair of overlapping chunks.
 *
 * Reading a study is one pass over its key index (study, first) in row
 * order with the chunks' blobs read as they come; the failures of the rows
 * come from a second cursor running alongside. Chunks are written roughly
 * in row order, so their pages follow one another in the file. */
#include "server/store_int.h"

#include "base/err.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void s_bind_text(sqlite3_stmt *q, int i, const char *t)
{
    if (t)
        sqlite3_bind_text(q, i, t, -1, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(q, i);
}

/* ---- writing ------------------------------------------------------- */

int store_results_put(store_t *s, uint64_t study, uint64_t first, size_t n,
                      const double *out, size_t nout, char *err, size_t errlen)
{
    if (n == 0 || nout == 0 || nout > STORE_MAX_OUTPUTS ||
        n * nout > (size_t)INT32_MAX / sizeof(double))
        return ts_err(err, errlen, TS_EINVAL, "store: bad chunk of %zu rows", n);
    int rc = store_int_begin(s, err, errlen);
    if (rc)
        return rc;
    size_t bytes = n * nout * sizeof(double);
    /* the bytes first, at the study's append point (x86 and every
     * little-endian host store the doubles as they are); the index row
     * names them. A failed write rolls the batch back: no index row may
     * name bytes that are not there. */
    uint64_t off = 0;
    if ((rc = store_rows_write(s, study, out, bytes, &off, err, errlen))) {
        store_int_rollback(s);
        return rc;
    }
    sqlite3_stmt *q = s->put;
    sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
    sqlite3_bind_int64(q, 2, (sqlite3_int64)first);
    sqlite3_bind_int64(q, 3, (sqlite3_int64)n);
    sqlite3_bind_int64(q, 4, (sqlite3_int64)nout);
    sqlite3_bind_int64(q, 5, (sqlite3_int64)off);
    sqlite3_bind_int64(q, 6, (sqlite3_int64)bytes);
    sqlite3_bind_int64(q, 7, store_rows_sum(out, bytes));
    int r = store_int_step(s, "result_put", q);
    sqlite3_reset(q);
    if (r != SQLITE_DONE) {
        store_rows_unwrite(s, study, bytes);
        return store_int_dberr(s, r, "storing results", err, errlen);
    }
    int changed = sqlite3_changes(s->db) > 0;
    if (!changed) /* a duplicate: its bytes are overwritten by the next chunk */
        store_rows_unwrite(s, study, bytes);
    if (changed)
        s->batch_bytes += bytes;
    s->pending += changed ? n : 0;
    return changed;
}

int store_failure_put(store_t *s, uint64_t study, uint64_t row, const char *status,
                      const char *reason, char *err, size_t errlen)
{
    int rc = store_int_begin(s, err, errlen);
    if (rc)
        return rc;
    sqlite3_stmt *q = s->fput;
    sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
    sqlite3_bind_int64(q, 2, (sqlite3_int64)row);
    s_bind_text(q, 3, status ? status : "failed");
    s_bind_text(q, 4, reason ? reason : "");
    int r = store_int_step(s, "failure_put", q);
    sqlite3_reset(q);
    if (r != SQLITE_DONE)
        return store_int_dberr(s, r, "storing a failure", err, errlen);
    return TS_OK;
}

int store_result_put(store_t *s, uint64_t study, uint64_t row, const char *status,
                     const char *reason, const double *out, size_t nout, char *err,
                     size_t errlen)
{
    int rc = store_results_put(s, study, row, 1, out, nout, err, errlen);
    if (rc == 1 && status) {
        int r2 = store_failure_put(s, study, row, status, reason, err, errlen);
        if (r2)
            return r2;
    }
    return rc;
}

/* ---- the sequential scan -------------------------------------------- */

/* the failures of one chunk's rows: entries and their strings (copied:
 * SQLite's text is only valid until the cursor moves) */
typedef struct {
    store_fail *f;
    size_t n, cap;
    char *txt;
    size_t used, txtcap;
} s_fails;

static int s_fails_add(s_fails *fs, uint64_t row, const unsigned char *st,
                       const unsigned char *why)
{
    const char *a = st ? (const char *)st : "failed", *b = why ? (const char *)why : "";
    size_t la = strlen(a) + 1, lb = strlen(b) + 1;
    if (fs->n == fs->cap) {
        size_t cap = fs->cap ? 2 * fs->cap : 16;
        store_fail *p = realloc(fs->f, cap * sizeof *p);
        if (!p)
            return TS_ENOMEM;
        fs->f = p;
        fs->cap = cap;
    }
    if (fs->used + la + lb > fs->txtcap) {
        size_t cap = 2 * (fs->txtcap + la + lb);
        char *p = realloc(fs->txt, cap);
        if (!p)
            return TS_ENOMEM;
        fs->txt = p;
        fs->txtcap = cap;
    }
    /* offsets now, pointers once the chunk's failures are all in */
    fs->f[fs->n].row = row;
    fs->f[fs->n].status = (const char *)(uintptr_t)fs->used;
    memcpy(fs->txt + fs->used, a, la);
    fs->used += la;
    fs->f[fs->n].reason = (const char *)(uintptr_t)fs->used;
    memcpy(fs->txt + fs->used, b, lb);
    fs->used += lb;
    fs->n++;
    return TS_OK;
}

long long store_scan_results(store_t *s, uint64_t study, uint64_t from, store_chunk_fn cb,
                             void *ud, char *err, size_t errlen)
{
    sqlite3 *db = store_int_db(s);
    sqlite3_stmt *q = NULL, *f = NULL;
    if (sqlite3_prepare_v2(db,
                           "SELECT first,n,nout,out,off,bytes,sum FROM results WHERE study=?1 "
                           "AND first >= "
                           "(SELECT coalesce(max(first), 0) FROM results WHERE study=?1 AND "
                           "first <= ?2) ORDER BY first", -1, &q, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(db,
                           "SELECT row,status,reason FROM failures WHERE study=? AND row>=? "
                           "ORDER BY row", -1, &f, NULL) != SQLITE_OK) {
        sqlite3_finalize(q);
        return ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(db));
    }
    sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
    sqlite3_bind_int64(q, 2, (sqlite3_int64)from);
    sqlite3_bind_int64(f, 1, (sqlite3_int64)study);
    int fr = -1; /* the failures cursor starts at the first chunk's first row */
    s_fails fs;
    memset(&fs, 0, sizeof fs);
    double *buf = NULL;
    size_t bufcap = 0;
    long long rows = 0;
    int r = SQLITE_DONE, stop = 0, rc = TS_OK;
    while (!stop && (r = store_int_step(s, "results_scan", q)) == SQLITE_ROW) {
        uint64_t first = (uint64_t)sqlite3_column_int64(q, 0);
        uint64_t n = (uint64_t)sqlite3_column_int64(q, 1);
        uint64_t nout = (uint64_t)sqlite3_column_int64(q, 2);
        int infile = sqlite3_column_type(q, 4) != SQLITE_NULL;
        const void *blob = infile ? NULL : sqlite3_column_blob(q, 3);
        size_t bytes = infile ? (size_t)sqlite3_column_int64(q, 5)
                              : (size_t)sqlite3_column_bytes(q, 3);
        if (n == 0 || nout == 0 || nout > STORE_MAX_OUTPUTS ||
            bytes != n * nout * sizeof(double)) {
            rc = ts_err(err, errlen, TS_EIO,
                        "store: the chunk at row %llu of study %llu is damaged (%llu rows of "
                        "%llu outputs in %zu bytes: its line in the store's results table was "
                        "changed): restore the store from a backup, or delete the study and "
                        "submit it again", (unsigned long long)first,
                        (unsigned long long)study, (unsigned long long)n,
                        (unsigned long long)nout, bytes);
            break;
        }
        /* an aligned copy: SQLite's blob need not be */
        if (bytes > bufcap) {
            double *p = realloc(buf, bytes);
            if (!p) {
                rc = ts_err(err, errlen, TS_ENOMEM, "out of memory reading results");
                break;
            }
            buf = p;
            bufcap = bytes;
        }
        if (!infile)
            memcpy(buf, blob, bytes);
        else if ((rc = store_rows_read(s, study, first, n, (uint64_t)sqlite3_column_int64(q, 4),
                                       bytes, sqlite3_column_int64(q, 6), buf, err, errlen)))
            break;
        fs.n = fs.used = 0;
        if (fr == -1) {
            sqlite3_bind_int64(f, 2, (sqlite3_int64)first);
            fr = store_int_step(s, "results_scan", f);
        }
        while (fr == SQLITE_ROW && (uint64_t)sqlite3_column_int64(f, 0) < first)
            fr = store_int_step(s, "results_scan", f);
        while (rc == TS_OK && fr == SQLITE_ROW &&
               (uint64_t)sqlite3_column_int64(f, 0) < first + n) {
            if (s_fails_add(&fs, (uint64_t)sqlite3_column_int64(f, 0),
                            sqlite3_column_text(f, 1), sqlite3_column_text(f, 2)))
                rc = ts_err(err, errlen, TS_ENOMEM, "out of memory reading results");
            fr = store_int_step(s, "results_scan", f);
        }
        if (rc)
            break;
        for (size_t i = 0; i < fs.n; i++) {
            fs.f[i].status = fs.txt + (uintptr_t)fs.f[i].status;
            fs.f[i].reason = fs.txt + (uintptr_t)fs.f[i].reason;
        }
        rows += (long long)n;
        if (cb && cb(ud, first, (size_t)n, buf, (size_t)nout, fs.f, fs.n))
            stop = 1;
    }
    if (rc == TS_OK && !stop && r != SQLITE_DONE)
        rc = store_int_dberr(s, r, "reading results", err, errlen);
    if (rc == TS_OK && fr != -1 && fr != SQLITE_ROW && fr != SQLITE_DONE)
        rc = store_int_dberr(s, fr, "reading failures", err, errlen);
    sqlite3_finalize(q);
    sqlite3_finalize(f);
    free(buf);
    free(fs.f);
    free(fs.txt);
    return rc ? rc : rows;
}

/* store_results_scan: the chunk scan, row by row */
typedef struct {
    uint64_t from, limit;
    long long n;
    store_row_fn cb;
    void *ud;
} s_rows;

static int s_rows_chunk(void *ud, uint64_t first, size_t n, const double *out, size_t nout,
                        const store_fail *fails, size_t nfails)
{
    s_rows *c = ud;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        uint64_t row = first + i;
        if (row < c->from)
            continue;
        if (c->limit && (uint64_t)c->n >= c->limit)
            return 1;
        while (k < nfails && fails[k].row < row)
            k++;
        const store_fail *f = k < nfails && fails[k].row == row ? &fails[k] : NULL;
        c->n++;
        if (c->cb && c->cb(c->ud, row, f ? f->status : NULL, f ? f->reason : NULL,
                           out + i * nout, nout))
            return 1;
    }
    return 0;
}

long long store_results_scan(store_t *s, uint64_t study, uint64_t from, uint64_t limit,
                             store_row_fn cb, void *ud, char *err, size_t errlen)
{
    s_rows c = {from, limit, 0, cb, ud};
    long long rc = store_scan_results(s, study, from, s_rows_chunk, &c, err, errlen);
    return rc < 0 ? rc : c.n;
}

/* ---- reading ------------------------------------------------------- */

int store_chunk_at(store_t *s, uint64_t study, uint64_t row, uint64_t *first, uint64_t *n,
                   size_t *nout, double **out, char *err, size_t errlen)
{
    sqlite3_stmt *q = NULL;
    *out = NULL;
    if (sqlite3_prepare_v2(s->db,
                           "SELECT first,n,nout,out,off,bytes,sum FROM results WHERE study=? "
                           "AND first<=? ORDER BY first DESC LIMIT 1", -1, &q, NULL) !=
        SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(s->db));
    sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
    sqlite3_bind_int64(q, 2, (sqlite3_int64)row);
    int r = store_int_step(s, "chunk_at", q), rc = TS_OK;
    if (r == SQLITE_ROW) {
        *first = (uint64_t)sqlite3_column_int64(q, 0);
        *n = (uint64_t)sqlite3_column_int64(q, 1);
        *nout = (size_t)sqlite3_column_int64(q, 2);
        int infile = sqlite3_column_type(q, 4) != SQLITE_NULL;
        size_t bytes = infile ? (size_t)sqlite3_column_int64(q, 5)
                              : (size_t)sqlite3_column_bytes(q, 3);
        if (*nout == 0 || *nout > STORE_MAX_OUTPUTS || bytes != *n * *nout * sizeof(double))
            rc = ts_err(err, errlen, TS_EIO, "store: chunk at row %llu is damaged",
                        (unsigned long long)*first);
        else if (!(*out = malloc(bytes ? bytes : 1)))
            rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
        else if (!infile)
            memcpy(*out, sqlite3_column_blob(q, 3), bytes);
        else if ((rc = store_rows_read(s, study, *first, *n,
                                       (uint64_t)sqlite3_column_int64(q, 4), bytes,
                                       sqlite3_column_int64(q, 6), *out, err, errlen))) {
            free(*out);
            *out = NULL;
        }
    } else if (r == SQLITE_DONE)
        rc = TS_ENOTFOUND;
    else
        rc = store_int_dberr(s, r, "reading results", err, errlen);
    sqlite3_finalize(q);
    return rc;
}

int store_results_count(store_t *s, uint64_t study, uint64_t *done, uint64_t *failed,
                        char *err, size_t errlen)
{
    sqlite3_stmt *q = NULL;
    if (sqlite3_prepare_v2(s->db,
                           "SELECT (SELECT coalesce(sum(n), 0) FROM results WHERE study=?1),"
                           " (SELECT count(*) FROM failures WHERE study=?1)", -1, &q,
                           NULL) != SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(s->db));
    sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
    int r = store_int_step(s, "results_count", q), rc = TS_OK;
    if (r == SQLITE_ROW) {
        *done = (uint64_t)sqlite3_column_int64(q, 0);
        *failed = (uint64_t)sqlite3_column_int64(q, 1);
    } else
        rc = store_int_dberr(s, r, "counting results", err, errlen);
    sqlite3_finalize(q);
    return rc;
}


/* ---- repair of overlapping chunks ----------------------------------- */

/* proto_state values as stored: running 1, done 2 */
#define S_STATE_DONE 2

typedef struct {
    uint64_t study, first, n, nout, total;
    uint64_t lo, hi; /* the rows kept: none when hi <= lo */
    int state;
} s_chunk;

/* one pass over every chunk's span in key order (the index results_span
 * alone, never the table): the chunks that reach into rows an
 * earlier chunk holds, or past the study's end, with the rows to keep:
 * those no other chunk holds (after the sound rows before it, before the
 * next chunk's first row, within the study) */
/* whether study's chunk at first is malformed: its rows and outputs do
 * not fill its bytes (a damaged index line, whose span is not to be
 * believed: it must not take rows from the sound chunk it reaches into) */
static int s_malformed(sqlite3 *db, uint64_t study, uint64_t first)
{
    sqlite3_stmt *q = NULL;
    int bad = 0;
    if (sqlite3_prepare_v2(db, "SELECT n, nout, CASE WHEN off IS NULL THEN length(out) ELSE "
                           "bytes END FROM results WHERE study=? AND first=?", -1, &q,
                           NULL) == SQLITE_OK) {
        sqlite3_bind_int64(q, 1, (sqlite3_int64)study);
        sqlite3_bind_int64(q, 2, (sqlite3_int64)first);
        if (sqlite3_step(q) == SQLITE_ROW) {
            sqlite3_int64 n = sqlite3_column_int64(q, 0), k = sqlite3_column_int64(q, 1);
            sqlite3_int64 b = sqlite3_column_int64(q, 2);
            bad = n <= 0 || k <= 0 || k > STORE_MAX_OUTPUTS || n > INT64_MAX / 8 / k ||
                  b != n * k * 8;
        }
    }
    sqlite3_finalize(q);
    return bad;
}

static int s_find_bad(store_t *s, s_chunk **out, size_t *nout, char *err, size_t errlen)
{
    sqlite3 *db = store_int_db(s);
    sqlite3_stmt *q = NULL;
    *out = NULL;
    *nout = 0;
    if (sqlite3_prepare_v2(db,
                           "SELECT r.study, r.first, r.n, s.rows_total, s.state "
                           "FROM studies s JOIN results r ON r.study = s.id "
                           "ORDER BY r.study, r.first", -1, &q, NULL) != SQLITE_OK)
        return ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(db));
    s_chunk *bad = NULL, c, prev;
    size_t nbad = 0, cap = 0;
    uint64_t end = 0; /* the end of the sound rows before prev in its study */
    uint64_t efirst = 0; /* the first row of the chunk that ends there */
    int r, rc = TS_OK, have = 0;
    do {
        r = sqlite3_step(q);
        int more = r == SQLITE_ROW;
        if (more) {
            memset(&c, 0, sizeof c);
            c.study = (uint64_t)sqlite3_column_int64(q, 0);
            c.first = (uint64_t)sqlite3_column_int64(q, 1);
            c.n = (uint64_t)sqlite3_column_int64(q, 2);
            c.total = (uint64_t)sqlite3_column_int64(q, 3);
            c.state = sqlite3_column_int(q, 4);
        }
        /* judge prev, now that the chunk after it is known */
        if (have) {
            int next_here = more && c.study == prev.study;
            int sound = prev.first >= end && prev.first + prev.n <= prev.total;
            /* the chunk it reaches into is itself damaged: keep prev whole
             * (the damaged one is refused when read, naming it) */
            if (!sound && prev.first < end && prev.first + prev.n <= prev.total &&
                s_malformed(db, prev.study, efirst))
                sound = 1;
            if (sound) {
                end = prev.first + prev.n;
                efirst = prev.first;
            } else {
                prev.lo = end > prev.first ? end : prev.first;
                prev.hi = prev.first + prev.n < prev.total ? prev.first + prev.n : prev.total;
                if (next_here && c.first < prev.hi)
                    prev.hi = c.first;
                if (prev.hi > prev.lo) {
                    end = prev.hi;
                    efirst = prev.first;
                }
                if (nbad == cap) {
                    cap = cap ? cap * 2 : 16;
                    s_chunk *nb = realloc(bad, cap * sizeof *nb);
                    if (!nb) {
                        rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
                        break;
                    }
                    bad = nb;
                }
                bad[nbad++] = prev;
            }
            if (!next_here)
                end = 0;
        }
        prev = c;
        have = more;
    } while (r == SQLITE_ROW);
    sqlite3_finalize(q);
    if (rc == TS_OK && r != SQLITE_DONE)
        rc = store_int_dberr(s, r, "checking results for overlaps", err, errlen);
    if (rc) {
        free(bad);
        return rc;
    }
    *out = bad;
    *nout = nbad;
    return TS_OK;
}

/* replace chunk c by the rows it keeps (none: deleted) */
static int s_trim(store_t *s, s_chunk *c, sqlite3_stmt *g, sqlite3_stmt *d,
                  sqlite3_stmt *ins, char *err, size_t errlen)
{
    double *keep = NULL;
    size_t bytes = 0;
    int rc = TS_OK;
    sqlite3_bind_int64(g, 1, (sqlite3_int64)c->study);
    sqlite3_bind_int64(g, 2, (sqlite3_int64)c->first);
    if (c->hi > c->lo && sqlite3_step(g) == SQLITE_ROW &&
        (c->nout = (uint64_t)sqlite3_column_int64(g, 0)) > 0 && c->nout <= STORE_MAX_OUTPUTS) {
        int infile = sqlite3_column_type(g, 2) != SQLITE_NULL;
        size_t all = infile ? (size_t)sqlite3_column_int64(g, 3)
                            : (size_t)sqlite3_column_bytes(g, 1);
        double *whole = all == c->n * c->nout * sizeof(double) ? malloc(all ? all : 1) : NULL;
        char e2[TS_ERRLEN];
        /* the kept rows go into the table (off NULL): a repair is rare */
        if (whole && (infile ? store_rows_read(s, c->study, c->first, c->n,
                                               (uint64_t)sqlite3_column_int64(g, 2), all,
                                               sqlite3_column_int64(g, 4), whole, e2,
                                               sizeof e2) == TS_OK
                             : (memcpy(whole, sqlite3_column_blob(g, 1), all), 1))) {
            bytes = (size_t)((c->hi - c->lo) * c->nout * sizeof(double));
            keep = malloc(bytes ? bytes : 1);
            if (!keep)
                rc = ts_err(err, errlen, TS_ENOMEM, "out of memory");
            else
                memcpy(keep, (const char *)whole + (c->lo - c->first) * c->nout *
                                                         sizeof(double), bytes);
        }
        free(whole);
    }
    sqlite3_reset(g);
    sqlite3_bind_int64(d, 1, (sqlite3_int64)c->study);
    sqlite3_bind_int64(d, 2, (sqlite3_int64)c->first);
    if (rc == TS_OK && sqlite3_step(d) != SQLITE_DONE)
        rc = store_int_dberr(s, sqlite3_errcode(store_int_db(s)), "repairing results", err,
                             errlen);
    sqlite3_reset(d);
    if (rc == TS_OK && keep) {
        sqlite3_bind_int64(ins, 1, (sqlite3_int64)c->study);
        sqlite3_bind_int64(ins, 2, (sqlite3_int64)c->lo);
        sqlite3_bind_int64(ins, 3, (sqlite3_int64)(c->hi - c->lo));
        sqlite3_bind_int64(ins, 4, (sqlite3_int64)c->nout);
        sqlite3_bind_blob(ins, 5, keep, (int)bytes, SQLITE_STATIC);
        if (sqlite3_step(ins) != SQLITE_DONE)
            rc = store_int_dberr(s, sqlite3_errcode(store_int_db(s)), "repairing results",
                                 err, errlen);
        sqlite3_reset(ins);
    }
    free(keep);
    return rc;
}

int store_repair_overlaps(store_t *s, uint64_t *repaired, char *err, size_t errlen)
{
    *repaired = 0;
    s_chunk *bad;
    size_t nbad;
    int rc = s_find_bad(s, &bad, &nbad, err, errlen);
    if (rc || nbad == 0)
        return rc;
    sqlite3 *db = store_int_db(s);
    sqlite3_stmt *g = NULL, *d = NULL, *ins = NULL;
    rc = store_int_begin(s, err, errlen);
    if (rc == TS_OK &&
        (sqlite3_prepare_v2(db, "SELECT nout, out, off, bytes, sum FROM results WHERE study=? "
                            "AND first=?", -1, &g, NULL) != SQLITE_OK ||
         sqlite3_prepare_v2(db, "DELETE FROM results WHERE study=? AND first=?", -1, &d,
                            NULL) != SQLITE_OK ||
         sqlite3_prepare_v2(db, "INSERT INTO results(study,first,n,nout,out) "
                            "VALUES(?,?,?,?,?)", -1, &ins, NULL) != SQLITE_OK))
        rc = ts_err(err, errlen, TS_EIO, "store: %s", sqlite3_errmsg(db));
    /* the last first: a kept piece starts at or past its own first row
     * and ends before the next chunk's, so the only key it can meet is a
     * later bad chunk's (at lo), already gone or trimmed by then */
    for (size_t i = nbad; rc == TS_OK && i-- > 0;) {
        rc = s_trim(s, &bad[i], g, d, ins, err, errlen);
        *repaired += bad[i].n - (bad[i].hi > bad[i].lo ? bad[i].hi - bad[i].lo : 0);
    }
    sqlite3_finalize(g);
    sqlite3_finalize(d);
    sqlite3_finalize(ins);
    /* recount the repaired studies; a done one is analysed again */
    for (size_t i = 0; rc == TS_OK && i < nbad; i++) {
        if (i > 0 && bad[i].study == bad[i - 1].study)
            continue;
        char sql[512];
        snprintf(sql, sizeof sql,
                 "DELETE FROM failures WHERE study=%1$llu AND row >= %2$llu;"
                 "UPDATE studies SET rows_done=(SELECT coalesce(sum(n),0) FROM results WHERE "
                 "study=%1$llu), rows_failed=(SELECT count(*) FROM failures WHERE study=%1$llu)"
                 "%3$s WHERE id=%1$llu;",
                 (unsigned long long)bad[i].study, (unsigned long long)bad[i].total,
                 bad[i].state == S_STATE_DONE ? ", state=1, finished=0" : "");
        int x = sqlite3_exec(db, sql, NULL, NULL, NULL);
        if (x == SQLITE_OK && bad[i].state == S_STATE_DONE) {
            snprintf(sql, sizeof sql, "DELETE FROM analyses WHERE study=%llu",
                     (unsigned long long)bad[i].study);
            x = sqlite3_exec(db, sql, NULL, NULL, NULL);
        }
        if (x != SQLITE_OK)
            rc = store_int_dberr(s, x, "recounting repaired results", err, errlen);
    }
    free(bad);
    if (rc == TS_OK)
        return store_commit(s, err, errlen);
    store_int_rollback(s);
    return rc;
}
