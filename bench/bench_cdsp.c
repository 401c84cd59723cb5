/* bench_cdsp.c - design decisions in-process: the time of the 200-point
 * explorations (Figs. 5.3-5.4) and of each compromise DSP solve (Tables
 * 5.1 x 5.2), one core, every evaluation an L27 of Table 4.7 noise; and the
 * in-process way to the Table 5.3-5.5 comparisons and the plots until the
 * broker runs `explore`/`optimize` studies.
 *
 *   bench_cdsp                       figures for scripts/bench
 *   bench_cdsp --table M             Table 5.(2+M): scenarios 1-4 from start M
 *   bench_cdsp --history SPEC        one solve's iteration history
 *   bench_cdsp --contour SPEC RESPONSE XFACTOR YFACTOR OUT.png
 *   bench_cdsp --convergence OUT.png SPEC...
 *
 * --contour and --convergence print "wrote OUT.png" once the file is
 * written. Specs are read from conf/studies/ (run from the repository root). */
#include "bench/bench_util.h"
#include "client/optview.h"
#include "base/err.h"
#include "core/optjson.h"
#include "core/optspec.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static optspec_t *s_load(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "bench_cdsp: cannot open %s (run from the repository root)\n", path);
        exit(2);
    }
    char *buf = malloc(OPTSPEC_MAX_BYTES);
    size_t len = buf ? fread(buf, 1, OPTSPEC_MAX_BYTES, f) : 0;
    fclose(f);
    optspec_t *s = NULL;
    char err[TS_ERRLEN];
    if (!buf || optspec_parse(buf, len, &s, err, sizeof err)) {
        fprintf(stderr, "bench_cdsp: %s: %s\n", path, buf ? err : "out of memory");
        exit(2);
    }
    free(buf);
    return s;
}

static cdsp_result *s_solve(const optspec_t *s, const char *path)
{
    cdsp_result *r;
    char err[TS_ERRLEN];
    if (cdsp_solve(optspec_cdsp(s), optspec_eval, (void *)s, &r, err, sizeof err)) {
        fprintf(stderr, "bench_cdsp: %s: %s\n", path, err);
        exit(1);
    }
    return r;
}

static int s_explore(const optspec_t *s, double **x, double **r, size_t *n)
{
    const explore_plan *p = optspec_explore(s);
    if (!p) return TS_EINVAL;
    *n = explore_count(p);
    size_t m = optspec_outer(s)->nresp;
    *x = malloc(*n * p->nfactors * sizeof **x);
    *r = malloc(*n * m * sizeof **r);
    char err[TS_ERRLEN];
    if (!*x || !*r || explore_run(p, m, optspec_eval, (void *)s, *x, *r, err, sizeof err)) {
        fprintf(stderr, "bench_cdsp: exploration failed: %s\n", err);
        exit(1);
    }
    return 0;
}

static int s_gnuplot(const char *out, const char *body_path)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "gnuplot '%s'", body_path);
    int rc = system(cmd);
    FILE *f = fopen(out, "rb");
    long size = 0;
    if (f) {
        fseek(f, 0, SEEK_END);
        size = ftell(f);
        fclose(f);
    }
    if (rc != 0 || size <= 0) return 1;
    printf("wrote %s\n", out);
    return 0;
}

static int s_figures(void)
{
    static const struct { const char *path, *label; } ex[] = {
        { "conf/studies/explore-velocity-flightpath.json", "explore 200 points velocity x flight_path (Fig. 5.3)" },
        { "conf/studies/explore-mass-flightpath.json", "explore 200 points mass x flight_path (Fig. 5.4)" },
    };
    printf("# bench_cdsp: one core, in-process, every point one L27 (27 flights) of Table 4.7 noise\n");
    for (size_t i = 0; i < 2; i++) {
        optspec_t *s = s_load(ex[i].path);
        double *x, *r;
        size_t n;
        double t0 = bench_now();
        s_explore(s, &x, &r, &n);
        double dt = bench_now() - t0;
        printf("%s: %.3f s (%zu flights; report ~10 min; target < 600 s, %s)\n", ex[i].label, dt,
               n * 27, dt < 600 ? "met" : "missed");
        free(x);
        free(r);
        optspec_destroy(&s);
    }
    for (int sc = 1; sc <= 4; sc++)
        for (int st = 1; st <= 3; st++) {
            char path[96];
            snprintf(path, sizeof path, "conf/studies/cdsp-scenario%d-start%d.json", sc, st);
            optspec_t *s = s_load(path);
            double t0 = bench_now();
            cdsp_result *r = s_solve(s, path);
            double dt = bench_now() - t0;
            printf("cdsp scenario %d start %d solve: %.3f s (%d iterations, %zu evaluations, %zu flights; "
                   "report 3-5 min; target < 300 s, %s)\n",
                   sc, st, dt, r->iterations, r->evaluations, r->evaluations * 27, dt < 300 ? "met" : "missed");
            cdsp_result_destroy(&r);
            optspec_destroy(&s);
        }
    return 0;
}

static int s_table(int st)
{
    cJSON *t[4];
    const char *labels[4] = { "Scenario 1", "Scenario 2", "Scenario 3", "Scenario 4" };
    for (int sc = 0; sc < 4; sc++) {
        char path[96];
        snprintf(path, sizeof path, "conf/studies/cdsp-scenario%d-start%d.json", sc + 1, st);
        optspec_t *s = s_load(path);
        cdsp_result *r = s_solve(s, path);
        t[sc] = optjson_cdsp(s, r, path);
        cdsp_result_destroy(&r);
        optspec_destroy(&s);
    }
    printf("Table 5.%d - results with starting point %d (sigma: sample n-1; sigma_paper: the report's recursion)\n",
           2 + st, st);
    int rc = optview_table(stdout, 4, (const cJSON *const *)t, labels);
    for (int sc = 0; sc < 4; sc++) cJSON_Delete(t[sc]);
    return rc;
}

static int s_contour(const char *path, const char *resp, const char *fx, const char *fy, const char *out)
{
    optspec_t *s = s_load(path);
    double *x, *r;
    size_t n;
    if (s_explore(s, &x, &r, &n)) {
        fprintf(stderr, "bench_cdsp: %s is not an exploration\n", path);
        return 2;
    }
    cJSON *t = optjson_explore(s, n, x, r, path);
    char tmp[] = "/tmp/bench_cdsp.XXXXXX";
    int fd = mkstemp(tmp);
    FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!f || !t) return 1;
    fprintf(f, "set terminal pngcairo size 800,600\nset output '%s'\n", out);
    char err[TS_ERRLEN];
    int rc = optview_contour_gnuplot(f, t, resp, fx, fy, NULL, err, sizeof err);
    fclose(f);
    if (rc) fprintf(stderr, "bench_cdsp: %s\n", err);
    else rc = s_gnuplot(out, tmp);
    remove(tmp);
    cJSON_Delete(t);
    free(x);
    free(r);
    optspec_destroy(&s);
    return rc ? 2 : 0;
}

static int s_convergence(const char *out, int n, char **paths)
{
    cJSON **t = calloc((size_t)n, sizeof *t);
    const char **labels = calloc((size_t)n, sizeof *labels);
    optspec_t **s = calloc((size_t)n, sizeof *s);
    for (int i = 0; i < n; i++) {
        s[i] = s_load(paths[i]);
        cdsp_result *r = s_solve(s[i], paths[i]);
        t[i] = optjson_cdsp(s[i], r, paths[i]);
        labels[i] = optspec_name(s[i]);
        cdsp_result_destroy(&r);
    }
    char tmp[] = "/tmp/bench_cdsp.XXXXXX";
    int fd = mkstemp(tmp);
    FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!f) return 1;
    fprintf(f, "set terminal pngcairo size 1200,800\nset output '%s'\n", out);
    char err[TS_ERRLEN];
    int rc = optview_convergence_gnuplot(f, (size_t)n, (const cJSON *const *)t, labels, err, sizeof err);
    fclose(f);
    if (rc) fprintf(stderr, "bench_cdsp: %s\n", err);
    else rc = s_gnuplot(out, tmp);
    remove(tmp);
    for (int i = 0; i < n; i++) {
        cJSON_Delete(t[i]);
        optspec_destroy(&s[i]);
    }
    free(t);
    free(s);
    free(labels);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc == 1) return s_figures();
    if (argc == 3 && strcmp(argv[1], "--table") == 0 && atoi(argv[2]) >= 1 && atoi(argv[2]) <= 3)
        return s_table(atoi(argv[2]));
    if (argc == 3 && strcmp(argv[1], "--history") == 0) {
        optspec_t *s = s_load(argv[2]);
        cdsp_result *r = s_solve(s, argv[2]);
        cJSON *t = optjson_cdsp(s, r, argv[2]);
        int rc = optview_history(stdout, t);
        cJSON_Delete(t);
        cdsp_result_destroy(&r);
        optspec_destroy(&s);
        return rc;
    }
    if (argc == 7 && strcmp(argv[1], "--contour") == 0)
        return s_contour(argv[2], argv[3], argv[4], argv[5], argv[6]);
    if (argc >= 4 && strcmp(argv[1], "--convergence") == 0)
        return s_convergence(argv[2], argc - 3, argv + 3);
    fprintf(stderr, "usage: bench_cdsp [--table 1|2|3 | --history SPEC | --contour SPEC RESPONSE X Y OUT.png |"
                    " --convergence OUT.png SPEC...]\n");
    return 2;
}
