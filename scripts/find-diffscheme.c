/* find-diffscheme.c - regenerates the difference schemes that num/oa.c
 * keeps as data (num/oa_ds.inc), by exhaustive backtracking.
 *
 *   find-diffscheme R C Q NAME   prints D(R, C; Q) as a C array NAME
 *
 * A difference scheme D(R, C; Q) over Z_Q is an R x C matrix whose every
 * pair of columns has each difference d in Z_Q exactly R / Q times (Bose and
 * Bush 1952; Hedayat, Sloane and Stufken, Orthogonal Arrays, 1999, Ch. 6).
 * The search fixes column 0 at zero and column 1 at 0..0 1..1 ... (sorted),
 * takes as candidates every other balanced column with a leading zero in
 * ascending base-Q order, and returns the first scheme a depth-first search
 * finds, so the output is a pure function of (R, C, Q). `make diffschemes`
 * writes num/oa_ds.inc with it; tests/integration/diffschemes.sh checks
 * that the stored file is what it prints. D(10,10;5) takes a few seconds. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_R = 16, MAX_C = 16, MAX_Q = 8 };

static int r, c, q;
static size_t ncand;
static unsigned char (*cand)[MAX_R];
static size_t chosen[MAX_C];

/* every difference a[i] - b[i] mod q occurs r / q times */
static int s_balanced(const unsigned char *a, const unsigned char *b)
{
    int cnt[MAX_Q] = { 0 };
    for (int i = 0; i < r; i++)
        cnt[(a[i] - b[i] + q) % q]++;
    for (int v = 0; v < q; v++)
        if (cnt[v] != r / q)
            return 0;
    return 1;
}

static int s_search(int depth, size_t start)
{
    if (depth == c)
        return 1;
    for (size_t k = start; k < ncand; k++) {
        int ok = 1;
        for (int j = 1; j < depth && ok; j++)
            ok = s_balanced(cand[k], cand[chosen[j]]);
        if (!ok)
            continue;
        chosen[depth] = k;
        if (s_search(depth + 1, k + 1))
            return 1;
    }
    return 0;
}

static int s_arg(const char *s, int lo, int hi, const char *what)
{
    char *end;
    long v = strtol(s, &end, 10);
    if (*s == '\0' || *end != '\0' || v < lo || v > hi) {
        fprintf(stderr, "find-diffscheme: %s must be an integer in %d..%d (got '%s')\n", what, lo, hi, s);
        exit(2);
    }
    return (int)v;
}

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: find-diffscheme R C Q NAME (e.g. 6 6 3 s_d6)\n");
        return 2;
    }
    r = s_arg(argv[1], 2, MAX_R, "R");
    c = s_arg(argv[2], 2, MAX_C, "C");
    q = s_arg(argv[3], 2, MAX_Q, "Q");
    if (r % q != 0) {
        fprintf(stderr, "find-diffscheme: R (%d) must be a multiple of Q (%d)\n", r, q);
        return 2;
    }
    size_t total = 1;
    for (int i = 1; i < r; i++) {
        if (total > (size_t)-1 / (size_t)q / 2) {
            fprintf(stderr, "find-diffscheme: Q^(R-1) is too large to enumerate\n");
            return 2;
        }
        total *= (size_t)q;
    }
    /* the balanced columns with a leading zero, ascending in base q */
    size_t cap = 1024;
    cand = malloc(cap * sizeof *cand);
    if (!cand)
        return 1;
    for (size_t m = 0; m < total; m++) {
        unsigned char v[MAX_R] = { 0 };
        size_t t = m;
        for (int i = r - 1; i >= 1; i--) {
            v[i] = (unsigned char)(t % (size_t)q);
            t /= (size_t)q;
        }
        int cnt[MAX_Q] = { 0 }, ok = 1;
        for (int i = 0; i < r; i++)
            cnt[v[i]]++;
        for (int x = 0; x < q; x++)
            ok &= cnt[x] == r / q;
        if (!ok)
            continue;
        if (ncand == cap) {
            void *p = realloc(cand, 2 * cap * sizeof *cand);
            if (!p)
                return 1;
            cand = p;
            cap *= 2;
        }
        memcpy(cand[ncand++], v, sizeof v);
    }
    /* column 1: the sorted column 0..0 1..1 ... */
    size_t first = ncand;
    for (size_t k = 0; k < ncand; k++) {
        int s = 1;
        for (int i = 0; i < r; i++)
            s &= cand[k][i] == i / (r / q);
        if (s)
            first = k;
    }
    chosen[1] = first;
    if (first == ncand || !s_search(2, 0)) {
        fprintf(stderr, "find-diffscheme: no D(%d, %d; %d) found\n", r, c, q);
        free(cand);
        return 1;
    }
    printf("static const char *const %s[%d] = {\n", argv[4], r);
    for (int i = 0; i < r; i++) {
        printf("    \"");
        for (int j = 0; j < c; j++)
            printf("%d", j == 0 ? 0 : cand[chosen[j]][i]);
        printf("\",\n");
    }
    printf("};\n");
    free(cand);
    return 0;
}
