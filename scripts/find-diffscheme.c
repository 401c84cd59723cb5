/* backtracking search for a difference scheme D(r, c; q) over Z_q */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
static int r, c, q, ncand;
static unsigned char (*cand)[32];
static int chosen[64];
static long nodes;
static int balanced(const unsigned char *a, const unsigned char *b) {
    int cnt[8] = {0};
    for (int i = 0; i < r; i++) cnt[(a[i] - b[i] + q) % q]++;
    for (int v = 0; v < q; v++) if (cnt[v] != r / q) return 0;
    return 1;
}
static int rec(int depth, int start) {
    if (depth == c) return 1;
    for (int k = start; k < ncand; k++) {
        int ok = 1;
        nodes++;
        for (int j = 1; j < depth && ok; j++) ok = balanced(cand[k], cand[chosen[j]]);
        if (!ok) continue;
        chosen[depth] = k;
        if (rec(depth + 1, k + 1)) return 1;
    }
    return 0;
}
int main(int argc, char **argv) {
    r = atoi(argv[1]); c = atoi(argv[2]); q = atoi(argv[3]);
    long total = 1; for (int i = 1; i < r; i++) total *= q;
    cand = malloc(sizeof *cand * 200000);
    unsigned char v[32];
    for (long m = 0; m < total; m++) {
        long t = m; v[0] = 0;
        for (int i = r - 1; i >= 1; i--) { v[i] = t % q; t /= q; }
        int cnt[8] = {0}; for (int i = 0; i < r; i++) cnt[v[i]]++;
        int ok = 1; for (int x = 0; x < q; x++) if (cnt[x] != r / q) ok = 0;
        if (ok) { memcpy(cand[ncand++], v, r); }
    }
    /* column 1: sorted */
    int first = -1;
    for (int k = 0; k < ncand; k++) { int s = 1; for (int i = 0; i < r; i++) if (cand[k][i] != i / (r / q)) s = 0; if (s) first = k; }
    chosen[1] = first;
    fprintf(stderr, "%d candidates\n", ncand);
    if (!rec(2, 0)) { printf("none\n"); return 1; }
    for (int i = 0; i < r; i++) { for (int j = 0; j < c; j++) printf("%d", j == 0 ? 0 : cand[chosen[j]][i]); printf("\n"); }
    fprintf(stderr, "nodes %ld\n", nodes);
}
