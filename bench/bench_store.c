/* bench_store.c - what the broker's store costs its loop, in process (no
 * broker, no sockets): the store's own calls as the broker makes them.
 *
 * Workload: one study of BENCH_STORE_ROWS rows (default 10^6) of 9
 * outputs (a LifeSat row), arriving as the broker records them at
 * 200 000 rows/s (the bench sleeps between its batches): chunks of 2 000
 * rows (one job's result) put into the open batch, a commit every 20 000
 * rows (commit_ms = 100). Figures:
 *   - the longest commit and its 99th percentile (each one holds the
 *     broker's loop: target <= 10 ms), the longest chunk put; then the
 *     same rows as fast as the store takes them, committed whenever the
 *     batch is full (store_batch_full: 2 MiB), the longest commit;
 *   - the checkpointer thread's checkpoints (off the loop: reference);
 *   - the store's CPU per row while writing (this process's CPU, every
 *     thread, less the bench's own making of the outputs);
 *   - store bytes per row (the database and its result files) against the
 *     outputs' 72 bytes;
 *   - the one-pass read of the study (store_scan_results), rows/s;
 *   - reopening: store_open + store_repair_overlaps of a 180 000-row
 *     store in 2 000 chunks of 90 rows (the store of a throttled
 *     restart test), and of the 10^6-row one;
 *   - this process's peak RSS (VmHWM) after writing and reading.
 * Environment: BENCH_STORE_ROWS, TMPDIR. */
#include <stdio.h>

#include "base/err.h"
#include "bench/bench_util.h"
#include "server/store.h"

#include <dirent.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define NOUT 9
#define CHUNK 2000
#define BATCH 20000
#define RATE 200000.0 /* rows/s */

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* the bytes of the store's result files (PATH.rows/ID) */
static long long s_rows_bytes(const char *path)
{
    char p[600], f[1200];
    long long sum = 0;
    snprintf(p, sizeof p, "%s.rows", path);
    DIR *d = opendir(p);
    struct dirent *e;
    while (d && (e = readdir(d))) {
        struct stat sb;
        snprintf(f, sizeof f, "%s/%s", p, e->d_name);
        if (e->d_name[0] != '.' && stat(f, &sb) == 0 && S_ISREG(sb.st_mode))
            sum += (long long)sb.st_size;
    }
    if (d)
        closedir(d);
    return sum;
}

static void s_rm(const char *path)
{
    char p[600];
    snprintf(p, sizeof p, "%s.rows", path);
    DIR *d = opendir(p);
    struct dirent *e;
    while (d && (e = readdir(d))) {
        char f[900];
        snprintf(f, sizeof f, "%s/%s", p, e->d_name);
        if (e->d_name[0] != '.')
            unlink(f);
    }
    if (d)
        closedir(d);
    rmdir(p);
    unlink(path);
    snprintf(p, sizeof p, "%s-wal", path);
    unlink(p);
    snprintf(p, sizeof p, "%s-shm", path);
    unlink(p);
}

static long s_hwm_kb(void)
{
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    long kb = -1;
    while (f && fgets(line, sizeof line, f))
        if (strncmp(line, "VmHWM:", 6) == 0)
            kb = strtol(line + 6, NULL, 10);
    if (f)
        fclose(f);
    return kb;
}

static double s_thread_cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static uint64_t s_study(store_t *s, uint64_t rows)
{
    store_study st;
    memset(&st, 0, sizeof st);
    snprintf(st.name, sizeof st.name, "bench");
    snprintf(st.kind, sizeof st.kind, "mc");
    snprintf(st.model, sizeof st.model, "lifesat");
    st.state = 1;
    st.rows_total = rows;
    st.child_index = -1;
    st.spec = "{}";
    char err[TS_ERRLEN];
    if (store_study_add(s, &st, err, sizeof err)) {
        fprintf(stderr, "bench_store: %s\n", err);
        exit(1);
    }
    return st.id;
}

typedef struct {
    uint64_t rows;
    double sum;
} s_scan;

static int s_scan_chunk(void *ud, uint64_t first, size_t n, const double *out, size_t nout,
                        const store_fail *fails, size_t nfails)
{
    (void)first, (void)fails, (void)nfails;
    s_scan *c = ud;
    for (size_t i = 0; i < n; i++)
        c->sum += out[i * nout];
    c->rows += n;
    return 0;
}

/* write a store of rows in chunks of chunk rows, committing every batch
 * rows; the commit times in *ct (caller frees), their count in *nct */
static int s_write(const char *path, uint64_t rows, size_t chunk, size_t batch, double **ct,
                   size_t *nct, double *put_max, double *wall)
{
    char err[TS_ERRLEN];
    store_t *s = store_open(path, err, sizeof err);
    if (!s) {
        fprintf(stderr, "bench_store: %s\n", err);
        return 1;
    }
    uint64_t id = s_study(s, rows);
    double *out = malloc(chunk * NOUT * sizeof *out);
    size_t cap = (size_t)(rows / (batch ? batch : 1000)) + 2;
    *ct = malloc(cap * sizeof **ct);
    *nct = 0;
    *put_max = 0;
    unsigned long long x = 88172645463325252ULL;
    double t0 = bench_now(), cpu0 = bench_cpu(), gen = 0; /* CPU of all threads, the checkpointer too */
    for (uint64_t r = 0; r < rows; r += chunk) {
        size_t n = rows - r < chunk ? (size_t)(rows - r) : chunk;
        double g0 = s_thread_cpu();
        for (size_t i = 0; i < n * NOUT; i++)
            out[i] = bench_uniform(&x);
        gen += s_thread_cpu() - g0;
        double a = bench_now();
        if (store_results_put(s, id, r, n, out, NOUT, err, sizeof err) != 1) {
            fprintf(stderr, "bench_store: %s\n", err);
            return 1;
        }
        double d = (bench_now() - a) * 1e3;
        if (d > *put_max)
            *put_max = d;
        if (batch ? (r + n) % batch == 0 || r + n == rows
                  : store_batch_full(s) || r + n == rows) {
            a = bench_now();
            if (store_commit(s, err, sizeof err)) {
                fprintf(stderr, "bench_store: %s\n", err);
                return 1;
            }
            if (*nct < cap)
                (*ct)[(*nct)++] = (bench_now() - a) * 1e3;
            /* the rows of the next batch arrive at RATE rows/s (batch 0:
             * as fast as they can be put, committed in full batches) */
            double due = batch ? t0 + (double)(r + n) / RATE : 0, now = bench_now();
            if (due > now) {
                struct timespec ts = {(time_t)(due - now), 0};
                ts.tv_nsec = (long)((due - now - (double)ts.tv_sec) * 1e9);
                nanosleep(&ts, NULL);
            }
        }
    }
    *wall = bench_now() - t0;
    store_stats st;
    store_get_stats(s, &st);
    printf("store checkpoints while writing %llu rows: %llu, %llu pages copied, longest %.2f ms, "
           "%.0f ms in all, log at most %llu pages (checkpointer thread, off the loop; "
           "reference, no target)\n",
           (unsigned long long)rows, (unsigned long long)st.checkpoints,
           (unsigned long long)st.ckpt_pages, st.ckpt_max_ms, st.ckpt_total_ms,
           (unsigned long long)st.wal_pages_max);
    free(out);
    store_close(&s);
    double cpu = bench_cpu() - cpu0 - gen;
    printf("store CPU per row writing %llu rows (chunks of %zu, %s): %.3f us (the loop's "
           "puts and commits, the checkpointer thread, the close; reference, no target)\n",
           (unsigned long long)rows, chunk, batch ? "paced" : "full batches",
           cpu / (double)rows * 1e6);
    return 0;
}

/* open and check a store as the broker's start does; ms */
static double s_reopen(const char *path)
{
    char err[TS_ERRLEN];
    double t0 = bench_now();
    store_t *s = store_open(path, err, sizeof err);
    uint64_t dropped = 0;
    if (!s || store_repair_overlaps(s, &dropped, err, sizeof err)) {
        fprintf(stderr, "bench_store: %s\n", err);
        exit(1);
    }
    double ms = (bench_now() - t0) * 1e3;
    store_close(&s);
    return ms;
}

int main(void)
{
    const char *rs = getenv("BENCH_STORE_ROWS");
    uint64_t rows = rs && atoll(rs) > 0 ? (uint64_t)atoll(rs) : 1000000;
    const char *tmp = getenv("TMPDIR");
    char path[512], small[512];
    snprintf(path, sizeof path, "%s/tsimoa-bench-store.%ld.db", tmp ? tmp : "/tmp",
             (long)getpid());
    snprintf(small, sizeof small, "%s/tsimoa-bench-store-small.%ld.db", tmp ? tmp : "/tmp",
             (long)getpid());
    s_rm(path);
    s_rm(small);

    double *ct = NULL, put_max = 0, wall = 0;
    size_t nct = 0;
    if (s_write(path, rows, CHUNK, BATCH, &ct, &nct, &put_max, &wall))
        return 1;
    qsort(ct, nct, sizeof *ct, s_cmp);
    double cmax = nct ? ct[nct - 1] : 0, p99 = nct ? ct[(size_t)((double)(nct - 1) * 0.99)] : 0;
    double csum = 0;
    for (size_t i = 0; i < nct; i++)
        csum += ct[i];
    printf("store write %llu rows (chunks of %d, a commit every %d rows, %.0f rows/s): %zu "
           "commits taking %.0f ms in all, %.1f %% of the %.2f s (reference, no target)\n",
           (unsigned long long)rows, CHUNK, BATCH, RATE, nct, csum, csum / 10 / wall, wall);
    printf("store longest commit at %llu rows: %.2f ms (p99 %.2f ms; target <= 10 ms, %s)\n",
           (unsigned long long)rows, cmax, p99, cmax <= 10 ? "met" : "missed");
    printf("store longest chunk put at %llu rows: %.2f ms (%d rows; target <= 10 ms, %s)\n",
           (unsigned long long)rows, put_max, CHUNK, put_max <= 10 ? "met" : "missed");
    free(ct);
    long hwm_write = s_hwm_kb();

    struct stat sb;
    if (stat(path, &sb) == 0) {
        double per = (double)(sb.st_size + s_rows_bytes(path)) / (double)rows;
        printf("store bytes per row: %.1f B (the database and its result files) for %d "
               "outputs of 8 B = %.3f x (target <= 1.10 x, "
               "%s)\n", per, NOUT, per / (NOUT * 8.0), per / (NOUT * 8.0) <= 1.10 ? "met"
                                                                            : "missed");
    }

    char err[TS_ERRLEN];
    store_t *s = store_open(path, err, sizeof err);
    if (!s) {
        fprintf(stderr, "bench_store: %s\n", err);
        return 1;
    }
    s_scan c = {0, 0};
    double t0 = bench_now();
    long long got = store_scan_results(s, 1, 0, s_scan_chunk, &c, err, sizeof err);
    double dt = bench_now() - t0;
    if (got != (long long)rows) {
        fprintf(stderr, "bench_store: scan read %lld of %llu rows: %s\n", got,
                (unsigned long long)rows, err);
        return 1;
    }
    printf("store one-pass read of %llu rows: %.0f ms = %.2f M rows/s (reference, no "
           "target)\n", (unsigned long long)rows, dt * 1e3, (double)rows / dt / 1e6);
    store_close(&s);
    long hwm_all = s_hwm_kb();
    printf("store process peak RSS writing and reading %llu rows: %.1f MB (after writing %.1f "
           "MB; target <= 64 MB, %s)\n", (unsigned long long)rows, hwm_all / 1024.0,
           hwm_write / 1024.0, hwm_all / 1024.0 <= 64 ? "met" : "missed");

    /* rows as fast as the store takes them (a broker fed by many workers):
     * commits of full batches */
    s_rm(path);
    double *ct3 = NULL, pm3, w3;
    size_t n3;
    if (s_write(path, rows, CHUNK, 0, &ct3, &n3, &pm3, &w3))
        return 1;
    qsort(ct3, n3, sizeof *ct3, s_cmp);
    double fmax = n3 ? ct3[n3 - 1] : 0;
    printf("store longest commit of a full batch (2 MiB) at %llu rows written as fast as "
           "they can be: %.2f ms (median %.2f ms, %zu commits, %.0f rows/s; target <= 10 ms, "
           "%s)\n", (unsigned long long)rows, fmax, n3 ? ct3[n3 / 2] : 0, n3,
           (double)rows / w3, fmax <= 10 ? "met" : "missed");
    free(ct3);

    double big = s_reopen(path);
    printf("store reopen and overlap check, %llu rows in chunks of %d: %.1f ms (target <= "
           "100 ms, %s)\n", (unsigned long long)rows, CHUNK, big, big <= 100 ? "met"
                                                                            : "missed");
    /* the throttled restart test's store: small chunks */
    double *ct2 = NULL, pm2, w2;
    size_t n2;
    if (s_write(small, 180000, 90, 900, &ct2, &n2, &pm2, &w2))
        return 1;
    free(ct2);
    double sm = s_reopen(small);
    printf("store reopen and overlap check, 180000 rows in chunks of 90: %.1f ms (target <= "
           "100 ms, %s)\n", sm, sm <= 100 ? "met" : "missed");
    s_rm(path);
    s_rm(small);
    return 0;
}
