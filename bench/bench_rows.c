/* bench_rows.c - how fast the designs library generates rows: a
 * 1 000 000-row Monte Carlo study of the nine Sec. 4.3 factors (LifeSat,
 * 22 inputs per row), generated in chunks of 1000 as the broker does;
 * also LHS, the robust L9 x L27 and a Sobol-point QMC study. Prints
 * "rows generated: N rows/s" for the MC study first. */
#include "bench/bench_util.h"
#include "base/err.h"
#include "core/study.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FACTORS                                                                        \
    "\"factors\":[{\"name\":\"density\",\"dist\":\"normal\",\"three_sigma_pct\":30},"  \
    "{\"name\":\"mass\",\"dist\":\"uniform\",\"tolerance_pct\":5},"                    \
    "{\"name\":\"drag\",\"dist\":\"normal\",\"three_sigma_pct\":5},"                   \
    "{\"name\":\"velocity\",\"dist\":\"normal\",\"three_sigma_pct\":2},"               \
    "{\"name\":\"flight_path\",\"dist\":\"normal\",\"three_sigma_pct\":0.75},"         \
    "{\"name\":\"altitude\",\"dist\":\"normal\",\"sigma\":250},"                       \
    "{\"name\":\"latitude\",\"dist\":\"normal\",\"sigma\":0.05},"                      \
    "{\"name\":\"azimuth\",\"dist\":\"normal\",\"three_sigma_pct\":1},"                \
    "{\"name\":\"longitude\",\"dist\":\"normal\",\"sigma\":0.1}]"

static double s_rate(const char *spec, double *sink)
{
    study_t *s = NULL;
    char err[TS_ERRLEN];
    uint64_t n;
    size_t np, chunk = 1000;
    double *in, t0, t;
    if (study_parse(spec, strlen(spec), NULL, &s, err, sizeof err)) {
        fprintf(stderr, "bench_rows: %s\n", err);
        exit(1);
    }
    n = study_nrows(s);
    np = study_model(s)->nparams;
    in = malloc(sizeof(double) * np * chunk);
    t0 = bench_now();
    for (uint64_t first = 0; first < n; first += chunk) {
        size_t m = (size_t)(n - first < chunk ? n - first : chunk);
        if (study_rows(s, first, m, in, err, sizeof err)) {
            fprintf(stderr, "bench_rows: %s\n", err);
            exit(1);
        }
        *sink += in[0];
    }
    t = bench_now() - t0;
    free(in);
    study_destroy(&s);
    return (double)n / t;
}

int main(void)
{
    double sink = 0;
    double mc = s_rate("{\"name\":\"mc\",\"kind\":\"mc\"," FACTORS ",\"design\":{\"samples\":1000000,\"seed\":1}}", &sink);
    double lhs = s_rate("{\"name\":\"lhs\",\"kind\":\"lhs\"," FACTORS ",\"design\":{\"samples\":1000000,\"seed\":1}}", &sink);
    double qmc = s_rate("{\"name\":\"qmc\",\"kind\":\"qmc\"," FACTORS ",\"design\":{\"samples\":1000000,\"points\":\"sobol\"}}", &sink);
    printf("# bench_rows: 1 000 000-row studies of the nine Table 4.7 factors (LifeSat, 22 inputs a row), "
           "generated in chunks of 1000, one core\n");
    printf("rows generated: %.0f rows/s\n", mc);
    printf("mc row generation: %.0f rows/s (target >= 1000000 rows/s, %s)\n", mc,
           mc >= 1e6 ? "met" : "missed");
    printf("lhs row generation: %.0f rows/s (reference, no target)\n", lhs);
    printf("qmc sobol row generation: %.0f rows/s (reference, no target)\n", qmc);
    return sink == 12345.678 ? 1 : 0;
}
