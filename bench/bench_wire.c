/* bench_wire.c - what one row costs on its way through the server, piece
 * by piece, in process (no sockets): the parts of the end-to-end figure
 * that are not flying.
 *
 * Workload: jobs of NJOB rows of a LifeSat Monte Carlo study (the Sec. 4.3
 * dispersions, bench/specs/mc.json.in: 22 inputs, 9 of them dispersed) and
 * their results (9 outputs), in protocol version 3. Timed per row,
 * median of REPS rounds after a warm-up:
 *   job encode      broker: proto_encode of the job (row ranges and the
 *                   spec's digest; the spec itself goes once per worker)
 *   job decode      worker: proto_decode of it, and the rows generated from
 *                   the kept spec (worker/wjob.h: study_rows), the dense
 *                   n x 22 array the model flies
 *   result encode   worker: proto_encode_msg of the n x 9 outputs (the
 *                   header and the binary data frame)
 *   result decode   broker: proto_decode_msg of the result
 *   store put       broker: one INSERT per row into a table shaped like the
 *                   store's results (study, row, status, reason, out BLOB;
 *                   WITHOUT ROWID), WAL, synchronous=NORMAL, one commit per
 *                   job; with the default (serialized) SQLite connection and
 *                   with SQLITE_OPEN_NOMUTEX (the broker has one thread);
 *                   and, for comparison, one INSERT per job of the whole
 *                   n x 9 output block (a layout the store could adopt)
 * and the batch kernel's own cost per row on the same rows for scale.
 * Everything twice: first with the C library's default heap, then after
 * heap_keep_large() (num/heap.h), which the broker and workers call.
 * Environment: BENCH_REPS (default 5). */
#include <stdio.h>

#include "num/heap.h"
#include "core/study.h"
#include "proto/proto.h"
#include "worker/wjob.h"
#include "model/flight.h"
#include "model/model.h"

#include <math.h>
#include <sqlite3.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define NJOB 20000

static double s_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double s_median(double *x, int n)
{
    qsort(x, (size_t)n, sizeof *x, s_cmp);
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

/* The Sec. 4.3 Monte Carlo (bench/specs/mc.json.in): nine inputs vary. */
static const char s_spec[] =
    "{\"name\":\"bench-wire\",\"kind\":\"mc\",\"model\":\"lifesat\",\"nominal\":{"
    "\"velocity\":9946.5,\"longitude\":-106.65,\"latitude\":44.2,\"altitude\":121920,"
    "\"flight_path\":-5.88,\"azimuth\":180,\"mass\":1560,\"density\":1.2,\"drag\":0.6679,"
    "\"integrator\":\"paper\"},\"frame\":\"spherical\",\"factors\":["
    "{\"name\":\"density\",\"dist\":\"normal\",\"three_sigma_pct\":30},"
    "{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance_pct\":5},"
    "{\"name\":\"drag\",\"dist\":\"normal\",\"three_sigma_pct\":5},"
    "{\"name\":\"velocity\",\"dist\":\"normal\",\"three_sigma_pct\":2},"
    "{\"name\":\"flight_path\",\"dist\":\"normal\",\"three_sigma_pct\":0.75},"
    "{\"name\":\"altitude\",\"dist\":\"normal\",\"sigma\":250},"
    "{\"name\":\"latitude\",\"dist\":\"normal\",\"sigma\":0.05},"
    "{\"name\":\"azimuth\",\"dist\":\"normal\",\"three_sigma_pct\":1},"
    "{\"name\":\"longitude\",\"dist\":\"normal\",\"sigma\":0.1}],"
    "\"design\":{\"samples\":1000000,\"seed\":11}}";

/* per_job 0: one INSERT per row, as store_result_put; 1: one INSERT per
 * job of the whole n x nout block (the proposed layout, BENCHMARKS.md) */
static int s_store_run(const char *path, int flags, int per_job, const double *out, size_t nout,
                       double *secs)
{
    sqlite3 *db = NULL;
    sqlite3_stmt *q = NULL;
    int rc;
    unlink(path);
    rc = sqlite3_open_v2(path, &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | flags, NULL);
    if (rc == SQLITE_OK)
        rc = sqlite3_exec(db,
                          "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; "
                          "PRAGMA cache_size=-8000;"
                          "CREATE TABLE results(study INTEGER NOT NULL, row INTEGER NOT NULL,"
                          " status TEXT, reason TEXT, out BLOB, PRIMARY KEY(study, row))"
                          " WITHOUT ROWID;"
                          "CREATE TABLE blocks(study INTEGER NOT NULL, first INTEGER NOT NULL,"
                          " n INTEGER NOT NULL, out BLOB, PRIMARY KEY(study, first))"
                          " WITHOUT ROWID;",
                          NULL, NULL, NULL);
    if (rc == SQLITE_OK)
        rc = sqlite3_prepare_v2(db,
                                per_job ? "INSERT OR IGNORE INTO blocks(study,first,n,out) "
                                          "VALUES(?,?,?,?)"
                                        : "INSERT OR IGNORE INTO results(study,row,status,"
                                          "reason,out) VALUES(?,?,?,?,?)",
                                -1, &q, NULL);
    if (rc != SQLITE_OK) {
        fprintf(stderr, "bench_wire: sqlite: %s\n", db ? sqlite3_errmsg(db) : "open");
        sqlite3_close(db);
        return -1;
    }
    double t0 = s_now();
    /* 5 jobs' worth of rows, one transaction per job, as the broker does */
    for (int j = 0; j < 5; j++) {
        sqlite3_exec(db, "BEGIN", NULL, NULL, NULL);
        if (per_job) {
            sqlite3_bind_int64(q, 1, 1);
            sqlite3_bind_int64(q, 2, (sqlite3_int64)j * NJOB);
            sqlite3_bind_int64(q, 3, NJOB);
            sqlite3_bind_blob(q, 4, out, (int)(NJOB * nout * sizeof *out), SQLITE_STATIC);
            if (sqlite3_step(q) != SQLITE_DONE)
                rc = -1;
            sqlite3_reset(q);
        }
        for (size_t i = 0; !per_job && i < NJOB; i++) {
            sqlite3_bind_int64(q, 1, 1);
            sqlite3_bind_int64(q, 2, (sqlite3_int64)(j * NJOB + i));
            sqlite3_bind_null(q, 3);
            sqlite3_bind_null(q, 4);
            sqlite3_bind_blob(q, 5, out + i * nout, (int)(nout * sizeof *out), SQLITE_STATIC);
            if (sqlite3_step(q) != SQLITE_DONE)
                rc = -1;
            sqlite3_reset(q);
            sqlite3_clear_bindings(q);
        }
        sqlite3_exec(db, "COMMIT", NULL, NULL, NULL);
    }
    *secs = (s_now() - t0) / 5;
    sqlite3_finalize(q);
    sqlite3_close(db);
    unlink(path);
    {
        char p2[600];
        snprintf(p2, sizeof p2, "%s-wal", path);
        unlink(p2);
        snprintf(p2, sizeof p2, "%s-shm", path);
        unlink(p2);
    }
    return rc == SQLITE_OK ? 0 : -1;
}

enum { JE, JD, RE, RD, SP, SN, SB, FLY, NT };

static void s_report(const char *heap, double *const *t, const char *const *what, int reps)
{
    double sum_b = 0, sum_w = 0;
    for (int k = 0; k < NT; k++) {
        double lo = t[k][0], hi = t[k][0], med;
        for (int r = 1; r < reps; r++) {
            lo = t[k][r] < lo ? t[k][r] : lo;
            hi = t[k][r] > hi ? t[k][r] : hi;
        }
        med = s_median(t[k], reps);
        printf("wire %s, %s: %.3f us/row (range %.3f..%.3f; reference, no target)\n", what[k],
               heap, 1e6 * med / NJOB, 1e6 * lo / NJOB, 1e6 * hi / NJOB);
        if (k == JE || k == RD || k == SN)
            sum_b += 1e6 * med / NJOB;
        if (k == JD || k == RE)
            sum_w += 1e6 * med / NJOB;
    }
    printf("wire codec (+ NOMUTEX store) per row, %s: broker %.3f us, worker %.3f us "
           "(reference, no target)\n", heap, sum_b, sum_w);
}

int main(void)
{
    int reps = getenv("BENCH_REPS") ? atoi(getenv("BENCH_REPS")) : 5;
    const model_t *m = model_find("lifesat");
    size_t np = m->nparams, no = m->noutputs;
    double *in = malloc(NJOB * np * sizeof *in), *out = malloc(NJOB * no * sizeof *out);
    int *st = malloc(NJOB * sizeof *st);
    static const char *const what[NT] = {
        "job encode (broker)", "job decode + row generation (worker)", "result encode (worker)",
        "result decode (broker)", "store put, serialized connection (broker)",
        "store put, SQLITE_OPEN_NOMUTEX (broker)",
        "store put, one blob per job (proposed layout)", "batch kernel (worker)"};
    double *t[NT];
    size_t jlen = 0, rlen = 0;
    char err[512], path[512];
    int bad = 0;
    if (reps < 1 || reps > 100)
        reps = 5;
    for (int k = 0; k < NT; k++)
        t[k] = calloc((size_t)reps, sizeof **t);
    snprintf(path, sizeof path, "%s/tsimoa-bench-wire.%ld.db",
             getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp", (long)getpid());
    study_t *sp = NULL;
    wspecs *cache = wspecs_new();
    char digest[PROTO_DIGEST_HEX + 1];
    proto_spec_digest(s_spec, strlen(s_spec), digest);
    if (!cache || study_parse(s_spec, strlen(s_spec), NULL, &sp, err, sizeof err) != 0 ||
        study_rows(sp, 1000, NJOB, in, err, sizeof err) != 0) {
        fprintf(stderr, "bench_wire: the study: %s\n", err);
        return 1;
    }
    model_run_batch(m, NJOB, in, out, st);
    double *gen = malloc(NJOB * np * sizeof *gen);
    /* the worker keeps the spec (sent with its first job): prime the cache */
    {
        proto_msg j0;
        study_t *kept = NULL;
        char code[32];
        proto_msg_init(&j0, PROTO_JOB);
        j0.job = j0.study = 1;
        snprintf(j0.digest, sizeof j0.digest, "%s", digest);
        j0.spec_text = strdup(s_spec);
        j0.spec_len = strlen(s_spec);
        if (wspecs_get(cache, &j0, &kept, code, sizeof code, err, sizeof err) != 0) {
            fprintf(stderr, "bench_wire: %s\n", err);
            return 1;
        }
        proto_msg_clear(&j0);
    }

    /* phase 0: the C library's default heap; phase 1: after
     * heap_keep_large() (num/heap.h), as the broker and workers run */
    for (int phase = 0; phase < 2 && !bad; phase++) {
    if (phase == 1 && heap_keep_large() != 0) {
        /* e.g. under AddressSanitizer, whose allocator ignores mallopt */
        printf("# bench_wire: the C library refused heap_keep_large(); no kept-heap figures\n");
        break;
    }
    for (int r = -1; r < reps && !bad; r++) {
        proto_msg job, dj, res, dr;
        char *jb = NULL, *rb = NULL, code[32];
        void *rd = NULL;
        size_t rdl = 0;
        study_t *kept = NULL;
        double t0, t1, t2, t3, t4, t5, ts, tn, tb;
        proto_msg_init(&job, PROTO_JOB);
        job.job = 1;
        job.study = 1;
        snprintf(job.digest, sizeof job.digest, "%s", digest);
        bad |= proto_rows_alloc(&job.rows, NJOB, 0, 0, 0) != 0;
        for (size_t i = 0; !bad && i < NJOB; i++)
            job.rows.row[i] = 1000 + i;
        t0 = s_now();
        bad |= proto_encode(&job, &jb, &jlen, err, sizeof err) != 0;
        t1 = s_now();
        bad |= proto_decode(jb, jlen, PROTO_FROM_BROKER, NULL, &dj, err, sizeof err) != 0;
        bad |= !bad && wspecs_get(cache, &dj, &kept, code, sizeof code, err, sizeof err) != 0;
        bad |= !bad && wjob_inputs(kept, dj.rows.row, dj.rows.n, gen, err, sizeof err) != 0;
        t2 = s_now();
        bad |= !bad && memcmp(gen, in, NJOB * np * sizeof *in) != 0;
        model_run_batch(m, NJOB, gen, out, st);
        t3 = s_now();
        proto_msg_init(&res, PROTO_RESULT);
        res.job = 1;
        res.study = 1;
        bad |= proto_rows_alloc(&res.rows, NJOB, 0, no, 0) != 0;
        for (size_t j = 0; !bad && j < no; j++)
            bad |= proto_rows_set_out_name(&res.rows, j, m->outputs[j].name) != 0;
        if (!bad) {
            memcpy(res.rows.row, job.rows.row, NJOB * sizeof *job.rows.row);
            memcpy(res.rows.out, out, NJOB * no * sizeof *out);
        }
        t4 = s_now();
        bad |= proto_encode_msg(&res, &rb, &rlen, &rd, &rdl, err, sizeof err) != 0;
        t5 = s_now();
        bad |= proto_decode_msg(rb, rlen, rd, rdl, 1, PROTO_FROM_WORKER, NULL, &dr, err,
                                sizeof err) != 0;
        double t6 = s_now();
        rlen += rdl;
        free(rd);
        bad |= !bad && memcmp(dr.rows.out, out, NJOB * no * sizeof *out) != 0;
        bad |= s_store_run(path, 0, 0, out, no, &ts) != 0;
        bad |= s_store_run(path, SQLITE_OPEN_NOMUTEX, 0, out, no, &tn) != 0;
        bad |= s_store_run(path, 0, 1, out, no, &tb) != 0;
        if (bad)
            fprintf(stderr, "bench_wire: %s\n", err);
        if (r >= 0) {
            t[JE][r] = t1 - t0;
            t[JD][r] = t2 - t1;
            t[FLY][r] = t3 - t2;
            t[RE][r] = t5 - t4;
            t[RD][r] = t6 - t5;
            t[SP][r] = ts;
            t[SN][r] = tn;
            t[SB][r] = tb;
        }
        free(jb);
        free(rb);
        proto_msg_clear(&job);
        proto_msg_clear(&dj);
        proto_msg_clear(&res);
        proto_msg_clear(&dr);
    }
    if (bad)
        break;
    if (phase == 0)
        printf("# bench_wire: protocol version %d, jobs of %d LifeSat MC rows (22 inputs, 9 "
               "dispersed; 9 outputs): job %zu bytes (%.2f B/row; the spec, %zu bytes, once per "
               "worker), result %zu bytes with its data frame (%.1f B/row); %d rounds after a "
               "warm-up, median per row; generated rows and round trips checked bit for bit\n",
               PROTO_VERSION,
               NJOB, jlen, (double)jlen / NJOB, strlen(s_spec), rlen, (double)rlen / NJOB, reps);
    s_report(phase ? "kept heap (heap_keep_large)" : "default heap", t, what, reps);
    }
    for (int k = 0; k < NT; k++)
        free(t[k]);
    free(in);
    free(gen);
    free(out);
    free(st);
    wspecs_free(&cache);
    study_destroy(&sp);
    return bad ? 1 : 0;
}
