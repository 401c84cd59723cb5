/* bench_models.c - what each way of adding a model costs per row, in one
 * worker child (model/runner.h), measured in the same run:
 *
 *   lines    a trivial program (cat: one input, its answer the same number)
 *            kept running, batches of BATCH rows written to its stdin and
 *            read back from its stdout, every row formatted with %.17g and
 *            parsed back (protocol "lines");
 *   dakota   one process per row, as Dakota's fork interface: a fresh work
 *            directory, params.in, a trivial driver (#!/bin/sh, echo 0 >
 *            "$2"), results.out read back, the directory removed (protocol
 *            "dakota", concurrency 1). Target: lines >= 50 x dakota rows/s.
 *   plugin   the shipped C plug-in model (conf/models/borehole.json, built
 *            by make) loaded with dlopen, against the same function built
 *            into this program as a model table (never registered in the
 *            product), both flown through model_runner_fly in batches.
 *            The outputs must be bit-identical (same function), and the
 *            plug-in within 5 % of the built-in's time per row
 *            (PLUGIN_PASSES passes over PLUGIN_ROWS rows a round, the two
 *            taking turns to go first).
 *
 * The programs are written to a temporary directory. One warm-up, then
 * BENCH_REPS rounds (default 5), each round timing every way in turn so
 * that the ratios compare runs made under the same load; the median and
 * the range are printed as "figure: value unit (...; target ..., met|
 * missed)" lines for scripts/bench. Environment: BENCH_REPS, and
 * BENCH_PLUGIN (the plug-in's manifest, default conf/models/borehole.json
 * from the source tree). */
#include "bench/bench_util.h"
#include "base/err.h"
#include "model/manifest.h"
#include "model/model.h"
#include "model/runner.h"

#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define BATCH 1000
#define LINES_ROWS 100000
#define DAKOTA_ROWS 200
#define PLUGIN_ROWS 200000
#define PLUGIN_PASSES 20
#define MAXREPS 50

/* ---- the borehole function, built in (the plug-in's twin) ----
 * Water flow through a borehole (Harper and Gupta 1983; Morris, Mitchell
 * and Ylvisaker 1993), m^3/yr. */
static const model_param s_bh_in[] = {
    { "rw", "m", "radius of the borehole", MODEL_REAL, 0.10, NULL, 0.05, 0.15 },
    { "r", "m", "radius of influence", MODEL_REAL, 25050, NULL, 100, 50000 },
    { "Tu", "m2/yr", "transmissivity of the upper aquifer", MODEL_REAL, 89335, NULL, 63070, 115600 },
    { "Hu", "m", "potentiometric head of the upper aquifer", MODEL_REAL, 1050, NULL, 990, 1110 },
    { "Tl", "m2/yr", "transmissivity of the lower aquifer", MODEL_REAL, 89.55, NULL, 63.1, 116 },
    { "Hl", "m", "potentiometric head of the lower aquifer", MODEL_REAL, 760, NULL, 700, 820 },
    { "L", "m", "length of the borehole", MODEL_REAL, 1400, NULL, 1120, 1680 },
    { "Kw", "m/yr", "hydraulic conductivity of the borehole", MODEL_REAL, 10950, NULL, 9855, 12045 },
};
static const model_output s_bh_out[] = { { "flow", "m3/yr", "water flow rate" } };
static const char *const s_bh_st[] = { "ok" };

static int s_bh_run(const double *x, double *out)
{
    double lr = log(x[1] / x[0]);
    out[0] = 2 * M_PI * x[2] * (x[3] - x[5]) /
             (lr * (1 + 2 * x[6] * x[2] / (lr * x[0] * x[0] * x[7]) + x[2] / x[4]));
    return 0;
}

static const model_t s_borehole = {
    .name = "borehole", .help = "built into bench_models only", .nparams = 8,
    .params = s_bh_in, .noutputs = 1, .outputs = s_bh_out, .nstatuses = 1,
    .statuses = s_bh_st, .run = s_bh_run,
};

/* ---- helpers ---- */

static char s_dir[64];

static int s_rm(const char *p, const struct stat *st, int fl, struct FTW *f)
{
    (void)st, (void)fl, (void)f;
    return remove(p);
}

static int s_write(const char *name, const char *text, int exec)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", s_dir, name);
    FILE *f = fopen(path, "w");
    if (!f || fputs(text, f) < 0 || fclose(f) != 0)
        return -1;
    return exec ? chmod(path, 0755) : 0;
}

static model_t *s_manifest(const char *path)
{
    char err[TS_ERRLEN];
    model_t *m = NULL;
    if (manifest_read(path, &m, err, sizeof err) != TS_OK) {
        fprintf(stderr, "bench_models: %s\n", err);
        return NULL;
    }
    return m;
}

/* Fly rows in batches of BATCH through r; seconds taken; the number of
 * rows that did not come back with status 0 in *bad. */
static double s_fly(model_runner *r, const model_t *m, size_t rows, const double *in,
                    double *out, size_t *bad)
{
    static int status[BATCH];
    static char reason[BATCH * MODEL_REASON_MAX];
    double t0 = bench_now();
    *bad = 0;
    for (size_t i = 0; i < rows; i += BATCH) {
        size_t n = rows - i < BATCH ? rows - i : BATCH;
        model_runner_fly(r, n, in + i * m->nparams, out + i * m->noutputs, status, reason, NULL);
        for (size_t k = 0; k < n; k++)
            if (status[k] != 0) {
                if (!*bad)
                    fprintf(stderr, "# row failed: %s\n", reason + k * MODEL_REASON_MAX);
                (*bad)++;
            }
    }
    return bench_now() - t0;
}

static void s_figure(const char *name, double *v, int n, const char *unit, const char *cmp,
                     double want)
{
    double lo, hi, med = bench_median(v, n, &lo, &hi);
    int met = strcmp(cmp, ">=") == 0 ? med >= want : med <= want;
    printf("%s: %.4g %s (range %.4g..%.4g; ", name, med, unit, lo, hi);
    if (cmp[0])
        printf("target %s %g %s, %s)\n", cmp, want, unit, met ? "met" : "missed");
    else
        printf("reference, no target)\n");
}

int main(void)
{
    int reps = bench_reps(5, MAXREPS);
    snprintf(s_dir, sizeof s_dir, "%s/bench_models.XXXXXX",
             getenv("TMPDIR") && getenv("TMPDIR")[0] == '/' ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(s_dir)) {
        perror("bench_models: mkdtemp");
        return 1;
    }
    char path[256];
    int rc = 1;
    model_t *lines = NULL, *dakota = NULL, *plugin = NULL;
    model_runner *rl = NULL, *rd = NULL, *rp = NULL, *rb = NULL;
    double *in = malloc(LINES_ROWS * sizeof *in), *out = malloc(LINES_ROWS * sizeof *out);
    double *bin = NULL, *bout1 = NULL, *bout2 = NULL;
    if (!in || !out) {
        fprintf(stderr, "bench_models: out of memory\n");
        goto done;
    }
    unsigned long long seed = 20261217;
    for (size_t i = 0; i < LINES_ROWS; i++)
        in[i] = 2 * bench_uniform(&seed) - 1;

    const char *io = "\"inputs\": [{\"name\": \"x\", \"default\": 0}], "
                     "\"outputs\": [{\"name\": \"y\"}], ";
    char json[512];
    snprintf(json, sizeof json, "{\"name\": \"trivial_lines\", %s\"run\": {\"protocol\": "
             "\"lines\", \"command\": [\"cat\"]}}\n", io);
    if (s_write("trivial_lines.json", json, 0) != 0)
        goto done;
    snprintf(json, sizeof json, "{\"name\": \"trivial_dakota\", %s\"run\": {\"protocol\": "
             "\"dakota\", \"command\": [\"./driver.sh\"], \"workdir\": \"runs\"}}\n", io);
    if (s_write("trivial_dakota.json", json, 0) != 0 ||
        s_write("driver.sh", "#!/bin/sh\necho 0 > \"$2\"\n", 1) != 0)
        goto done;
    snprintf(path, sizeof path, "%s/trivial_lines.json", s_dir);
    if (!(lines = s_manifest(path)))
        goto done;
    snprintf(path, sizeof path, "%s/trivial_dakota.json", s_dir);
    if (!(dakota = s_manifest(path)))
        goto done;
    const char *pm = getenv("BENCH_PLUGIN") ? getenv("BENCH_PLUGIN") : "conf/models/borehole.json";
    if (access(pm, R_OK) == 0 && !(plugin = s_manifest(pm)))
        goto done;
    rl = model_runner_new(lines);
    rd = model_runner_new(dakota);
    rb = model_runner_new(&s_borehole);
    rp = plugin ? model_runner_new(plugin) : NULL;
    if (!rl || !rd || !rb || (plugin && !rp))
        goto done;

    printf("# bench_models: lines = cat over the lines protocol, %d rows in batches of %d; "
           "dakota = one sh driver per row, %d rows, concurrency 1; plugin = %s, %d x %d rows; "
           "warm-up + %d rounds, one worker child\n", LINES_ROWS, BATCH, DAKOTA_ROWS,
           plugin ? pm : "(no plug-in manifest found)", PLUGIN_PASSES, PLUGIN_ROWS, reps);
    double vl[MAXREPS], vd[MAXREPS], ratio[MAXREPS], vp[MAXREPS], vb[MAXREPS], rr[MAXREPS];
    double sb = 0, sp = 0;
    static double pr[MAXREPS * PLUGIN_PASSES];
    int npr = 0;
    size_t bad = 0, b;
    int same = 1, same_lines = 1;
    /* the process protocols first, while this process is small (a fork
     * copies its page tables, as a worker child's would be) */
    for (int k = -1; k < reps; k++) {
        double tl = s_fly(rl, lines, LINES_ROWS, in, out, &b);
        bad += b;
        for (size_t i = 0; i < LINES_ROWS && k < 0; i++)
            same_lines &= memcmp(&in[i], &out[i], sizeof in[i]) == 0;
        double td = s_fly(rd, dakota, DAKOTA_ROWS, in, out, &b);
        bad += b;
        if (k < 0)
            continue;
        vl[k] = LINES_ROWS / tl;
        vd[k] = DAKOTA_ROWS / td;
        ratio[k] = vl[k] / vd[k];
        printf("# round %d: lines %.0f rows/s, dakota %.0f rows/s\n", k + 1, vl[k], vd[k]);
    }
    bin = malloc((size_t)PLUGIN_ROWS * 8 * sizeof *bin);
    bout1 = malloc(PLUGIN_ROWS * sizeof *bout1);
    bout2 = malloc(PLUGIN_ROWS * sizeof *bout2);
    if (!bin || !bout1 || !bout2) {
        fprintf(stderr, "bench_models: out of memory\n");
        goto done;
    }
    for (size_t i = 0; i < PLUGIN_ROWS; i++)
        for (size_t j = 0; j < 8; j++) {
            const model_param *p = &s_bh_in[j];
            bin[i * 8 + j] = p->min + (p->max - p->min) * bench_uniform(&seed);
        }
    for (int k = -1; k < reps; k++) {
        double tb = 0, tp = 0;
        /* PLUGIN_PASSES passes over the rows (they stay in cache), the
         * order of the two alternating from round to round */
        for (int pass = 0; pass < PLUGIN_PASSES; pass++) {
            int first_plugin = rp && (k + pass) % 2;
            double b1 = 0, p1 = 0;
            if (first_plugin) {
                p1 = s_fly(rp, plugin, PLUGIN_ROWS, bin, bout2, &b);
                bad += b;
            }
            b1 = s_fly(rb, &s_borehole, PLUGIN_ROWS, bin, bout1, &b);
            bad += b;
            if (rp && !first_plugin) {
                p1 = s_fly(rp, plugin, PLUGIN_ROWS, bin, bout2, &b);
                bad += b;
            }
            tb += b1;
            tp += p1;
            if (rp && k >= 0)
                pr[npr++] = p1 / b1; /* a pair run back to back */
        }
        if (rp && k < 0)
            same &= memcmp(bout1, bout2, PLUGIN_ROWS * sizeof *bout1) == 0;
        if (k < 0)
            continue;
        vb[k] = 1e9 * tb / ((double)PLUGIN_ROWS * PLUGIN_PASSES);
        vp[k] = 1e9 * tp / ((double)PLUGIN_ROWS * PLUGIN_PASSES);
        rr[k] = tp / tb;
        sb += tb;
        sp += tp;
        printf("# round %d: built-in %.1f ns/row", k + 1, vb[k]);
        if (rp)
            printf(", plug-in %.1f ns/row", vp[k]);
        printf("\n");
    }
    s_figure("lines protocol, trivial program", vl, reps, "rows/s", "", 0);
    s_figure("dakota protocol (one process per row)", vd, reps, "rows/s", "", 0);
    s_figure("lines / one process per row", ratio, reps, "x", ">=", 50);
    s_figure("built-in borehole", vb, reps, "ns/row", "", 0);
    if (rp) {
        s_figure("plug-in borehole", vp, reps, "ns/row", "", 0);
        /* all rounds' time together: a burst of load on this shared
         * machine lands on one pass of one of the two, and weighs less */
        double lo, hi;
        bench_median(rr, reps, &lo, &hi);
        printf("plug-in / built-in time per row: %.3f x (all rounds; per round %.3f..%.3f; "
               "target <= 1.05 x, %s)\n", sp / sb, lo, hi, sp / sb <= 1.05 ? "met" : "missed");
        s_figure("plug-in / built-in, back-to-back pairs", pr, npr, "x", "", 0);
        printf("plug-in bit-identical to built-in: %s (target yes, %s)\n", same ? "yes" : "no",
               same ? "met" : "missed");
    } else {
        printf("# no plug-in: %s not found (make builds it; BENCH_PLUGIN names another)\n", pm);
    }
    printf("lines answers bit-identical to the inputs: %s (target yes, %s)\n",
           same_lines ? "yes" : "no", same_lines ? "met" : "missed");
    rc = bad ? 1 : 0;
    if (bad)
        fprintf(stderr, "bench_models: %zu rows failed\n", bad);
done:
    model_runner_free(rl);
    model_runner_free(rd);
    model_runner_free(rp);
    model_runner_free(rb);
    if (lines)
        manifest_free(lines);
    if (dakota)
        manifest_free(dakota);
    if (plugin)
        manifest_free(plugin);
    free(in);
    free(out);
    free(bin);
    free(bout1);
    free(bout2);
    nftw(s_dir, s_rm, 16, FTW_DEPTH | FTW_PHYS);
    return rc;
}
