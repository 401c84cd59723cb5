/* cmd_samples.c - `tsimoa samples`: the success-run sample size
 * n = ceil(ln(1 - C) / ln R) (the report's 1109 for C = 0.95,
 * R = 0.9973) and its inverses; see num/sample.h. */
#include "client/cli_args.h"
#include "client/commands.h"

#include "base/dtoa.h"
#include "base/err.h"
#include "num/sample.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void s_help(FILE *f)
{
    fprintf(f,
            "usage: tsimoa samples --confidence C --reliability R [--json]\n"
            "       tsimoa samples --samples N --reliability R [--json]\n"
            "       tsimoa samples --samples N --confidence C [--json]\n"
            "\n"
            "Monte Carlo sample size by the success-run rule: n flights that all\n"
            "land inside show, with confidence C, that the reliability is at\n"
            "least R when 1 - R^n >= C, so n = ceil(ln(1 - C) / ln R). Given two\n"
            "of n, C, R it prints the third. The report: C 0.95, R 0.9973 -> 1109.\n");
}

static int s_prob(const char *opt, const char *v, double *out)
{
    char *end;
    *out = strtod(v, &end);
    if (*end || end == v || cli_spaced(v) || !isfinite(*out) || *out <= 0 || *out >= 1) {
        fprintf(stderr, "tsimoa samples: %s takes a probability strictly between 0 and 1, "
                        "e.g. 0.95 (got '%s')\n", opt, v);
        return -1;
    }
    return 0;
}

/* the shortest text that reads back as x: 0.95, not %.17g's 0.94999999999999996 */
static const char *s_num(double x, char *buf)
{
    dtoa_shortest(x, buf);
    return buf;
}

int cmd_samples(int argc, char **argv, const cli_global *g)
{
    double C = NAN, R = NAN;
    long long n = -1;
    int json = g->json, have = 0;
    char err[TS_ERRLEN], cb[DTOA_BUFSIZE], rb[DTOA_BUFSIZE];

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            s_help(stdout);
            return TS_EXIT_OK;
        } else if (strcmp(a, "--json") == 0) {
            json = 1;
        } else if ((strcmp(a, "--confidence") == 0 || strcmp(a, "--reliability") == 0 ||
                    strcmp(a, "--samples") == 0) && i + 1 < argc) {
            const char *v = argv[++i];
            if (strcmp(a, "--samples") == 0) {
                char *end;
                errno = 0;
                n = strtoll(v, &end, 10);
                if (*end || end == v || cli_spaced(v) || n < 1 || errno == ERANGE) {
                    fprintf(stderr, "tsimoa samples: --samples takes a whole number from 1 to %lld "
                                    "(got '%s')\n", LLONG_MAX, v);
                    return TS_EXIT_USAGE;
                }
            } else if (s_prob(a, v, strcmp(a, "--confidence") == 0 ? &C : &R)) {
                return TS_EXIT_USAGE;
            }
            have++;
        } else {
            fprintf(stderr, "tsimoa samples: unknown or incomplete option '%s' (try 'tsimoa samples --help')\n", a);
            return TS_EXIT_USAGE;
        }
    }
    if (have != 2) {
        fprintf(stderr, "tsimoa samples: give two of --confidence, --reliability, --samples "
                        "(e.g. --confidence 0.95 --reliability 0.9973)\n");
        return TS_EXIT_USAGE;
    }
    if (n < 0) {
        uint64_t m;
        if (sample_size(C, R, &m, err, sizeof err)) {
            fprintf(stderr, "tsimoa samples: %s\n", err);
            return TS_EXIT_USAGE;
        }
        if (json)
            printf("{\"samples\":%llu,\"confidence\":%s,\"reliability\":%s,\"exact\":%.6f}\n",
                   (unsigned long long)m, s_num(C, cb), s_num(R, rb), log1p(-C) / log(R));
        else
            printf("%llu samples: n = ceil(ln(1 - %s) / ln(%s)) = ceil(%.4f)\n",
                   (unsigned long long)m, s_num(C, cb), s_num(R, rb), log1p(-C) / log(R));
    } else if (isnan(C)) {
        if (sample_confidence((uint64_t)n, R, &C, err, sizeof err)) {
            fprintf(stderr, "tsimoa samples: %s\n", err);
            return TS_EXIT_USAGE;
        }
        if (json)
            printf("{\"samples\":%lld,\"confidence\":%s,\"reliability\":%s}\n", n, s_num(C, cb),
                   s_num(R, rb));
        else
            printf("confidence %.6f: C = 1 - %s^%lld\n", C, s_num(R, rb), n);
    } else {
        if (sample_reliability((uint64_t)n, C, &R, err, sizeof err)) {
            fprintf(stderr, "tsimoa samples: %s\n", err);
            return TS_EXIT_USAGE;
        }
        if (json)
            printf("{\"samples\":%lld,\"confidence\":%s,\"reliability\":%s}\n", n, s_num(C, cb),
                   s_num(R, rb));
        else
            printf("reliability %.6f: R = (1 - %s)^(1/%lld)\n", R, s_num(C, cb), n);
    }
    return TS_EXIT_OK;
}
