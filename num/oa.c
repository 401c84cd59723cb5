/* oa.c - the orthogonal-array catalogue; see oa.h.
 *
 * Constructions (references in docs/DESIGNS.md, "Orthogonal arrays"):
 *  - L9, L27, L81: the report's recursion (Appendix A CREATE_ORT_ARRAY):
 *    from an old array of R rows and C columns, 3R rows and 3C + 1
 *    columns; column 1 is the block number; in block 1 every old entry o
 *    fills three columns with o, o, o; in block 2 with row o of Latin
 *    square LS1, in block 3 with row o of LS2.
 *  - L4, L8, L16, L32, L64 (two levels), L16_4, L64_4 (GF(4)), L25 (GF(5)):
 *    Rao-Hamming (Rao 1947, Bose 1938): rows are the points x of GF(q)^k,
 *    columns the projective points a (last nonzero coordinate 1), entry
 *    a . x. For q = 2 the column order is Taguchi's (col 1 the most
 *    significant row bit, col 3 = cols 1 + 2, ...), which gives Table 2.4.
 *  - L12: Plackett-Burman (1946) / Paley: cyclic shifts of the quadratic
 *    residues mod 11, plus a constant row.
 *  - L18: Taguchi's published table (data).
 *  - L36, L36_3, L50, L54: the "difference scheme" construction (Bose and
 *    Bush 1952; Hedayat, Sloane and Stufken 1999, Ch. 6): a difference
 *    scheme D(R, C; q) gives the C columns D[r][j] + s over the rows (r, s),
 *    s in Z_q; any columns that depend on r alone, forming an orthogonal
 *    array on the R values of r, are orthogonal to all of those. The
 *    schemes D(6,6;3), D(10,10;5), D(12,12;3) were found by exhaustive
 *    backtracking (scripts/find-diffscheme.c, `make diffschemes`) and are
 *    kept as data in num/oa_ds.inc;
 *    D(18,18;3) = D(6,6;3) (x) D(3,3;3) (Kronecker sum).
 *  - L32_4: GF(2)^5 with nine 4-level columns from a partial spread of
 *    nine pairwise disjoint 2-dimensional subspaces (found by a
 *    deterministic backtracking search) and one 2-level column from a
 *    point outside them ("method of replacement", Phadke 1989 Ch. 7).
 * Every array is checked for strength 2 by tests/unit/test_oa.c. */
#include "num/oa.h"

#include "base/err.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef int (*s_builder)(oa_t *a);

typedef struct {
    oa_info info;
    s_builder build;
} s_entry;

static int s_build_l4(oa_t *a);
static int s_build_l8(oa_t *a);
static int s_build_l12(oa_t *a);
static int s_build_l16(oa_t *a);
static int s_build_l32(oa_t *a);
static int s_build_l64(oa_t *a);
static int s_build_l9(oa_t *a);
static int s_build_l27(oa_t *a);
static int s_build_l81(oa_t *a);
static int s_build_l16_4(oa_t *a);
static int s_build_l64_4(oa_t *a);
static int s_build_l25(oa_t *a);
static int s_build_l18(oa_t *a);
static int s_build_l36(oa_t *a);
static int s_build_l36_3(oa_t *a);
static int s_build_l32_4(oa_t *a);
static int s_build_l50(oa_t *a);
static int s_build_l54(oa_t *a);

#define RH "Rao-Hamming over GF"
#define DS "difference scheme D"
static const s_entry s_catalogue[] = {
    { { "L4", "L4(2^3)", RH "(2), Taguchi column order", 4, 3, { 0, 0, 3, 0, 0, 0 } }, s_build_l4 },
    { { "L8", "L8(2^7)", RH "(2), Taguchi column order (Table 2.4)", 8, 7, { 0, 0, 7, 0, 0, 0 } }, s_build_l8 },
    { { "L9", "L9(3^4)", "report's Latin-square recursion (Table 2.3)", 9, 4, { 0, 0, 0, 4, 0, 0 } }, s_build_l9 },
    { { "L12", "L12(2^11)", "Plackett-Burman / Paley, quadratic residues mod 11", 12, 11, { 0, 0, 11, 0, 0, 0 } }, s_build_l12 },
    { { "L16", "L16(2^15)", RH "(2), Taguchi column order", 16, 15, { 0, 0, 15, 0, 0, 0 } }, s_build_l16 },
    { { "L16_4", "L16(4^5)", RH "(4)", 16, 5, { 0, 0, 0, 0, 5, 0 } }, s_build_l16_4 },
    { { "L18", "L18(2^1 3^7)", "Taguchi's published table", 18, 8, { 0, 0, 1, 7, 0, 0 } }, s_build_l18 },
    { { "L25", "L25(5^6)", RH "(5)", 25, 6, { 0, 0, 0, 0, 0, 6 } }, s_build_l25 },
    { { "L27", "L27(3^13)", "report's Latin-square recursion (Figure 2.10)", 27, 13, { 0, 0, 0, 13, 0, 0 } }, s_build_l27 },
    { { "L32", "L32(2^31)", RH "(2), Taguchi column order", 32, 31, { 0, 0, 31, 0, 0, 0 } }, s_build_l32 },
    { { "L32_4", "L32(2^1 4^9)", "GF(2)^5, partial spread of 9 planes", 32, 10, { 0, 0, 1, 0, 9, 0 } }, s_build_l32_4 },
    { { "L36", "L36(2^11 3^12)", DS "(12,12;3) + L12", 36, 23, { 0, 0, 11, 12, 0, 0 } }, s_build_l36 },
    { { "L36_3", "L36(2^3 3^13)", DS "(12,12;3) + 3 x L4", 36, 16, { 0, 0, 3, 13, 0, 0 } }, s_build_l36_3 },
    { { "L50", "L50(2^1 5^11)", DS "(10,10;5) + 2 x 5 factorial", 50, 12, { 0, 0, 1, 0, 0, 11 } }, s_build_l50 },
    { { "L54", "L54(2^1 3^25)", DS "(18,18;3) + L18", 54, 26, { 0, 0, 1, 25, 0, 0 } }, s_build_l54 },
    { { "L64", "L64(2^63)", RH "(2), Taguchi column order", 64, 63, { 0, 0, 63, 0, 0, 0 } }, s_build_l64 },
    { { "L64_4", "L64(4^21)", RH "(4)", 64, 21, { 0, 0, 0, 0, 21, 0 } }, s_build_l64_4 },
    { { "L81", "L81(3^40)", "report's Latin-square recursion", 81, 40, { 0, 0, 0, 40, 0, 0 } }, s_build_l81 },
};
#define NCAT (sizeof s_catalogue / sizeof s_catalogue[0])

size_t oa_catalogue_count(void) { return NCAT; }

const oa_info *oa_catalogue_at(size_t i)
{
    return i < NCAT ? &s_catalogue[i].info : NULL;
}

/* Compare ignoring spaces and case. */
static int s_same_name(const char *a, const char *b)
{
    for (;;) {
        while (*a == ' ') a++;
        while (*b == ' ') b++;
        if (!*a || !*b)
            return *a == *b;
        if (tolower((unsigned char)*a) != tolower((unsigned char)*b))
            return 0;
        a++, b++;
    }
}

static const s_entry *s_find(const char *name)
{
    for (size_t i = 0; name && i < NCAT; i++)
        if (s_same_name(name, s_catalogue[i].info.name) ||
            s_same_name(name, s_catalogue[i].info.display))
            return &s_catalogue[i];
    return NULL;
}

const oa_info *oa_catalogue_find(const char *name)
{
    const s_entry *e = s_find(name);
    return e ? &e->info : NULL;
}

const char *oa_catalogue_names(void)
{
    return "L4, L8, L9, L12, L16, L16_4 (4^5), L18 (2^1 3^7), L25, L27, L32, "
           "L32_4 (2^1 4^9), L36 (2^11 3^12), L36_3 (2^3 3^13), L50 (2^1 5^11), "
           "L54 (2^1 3^25), L64, L64_4 (4^21), L81";
}

int oa_new(const char *name, oa_t **out, char *err, size_t errlen)
{
    const s_entry *e = s_find(name);
    oa_t *a;

    *out = NULL;
    if (!e)
        return ts_err(err, errlen, TS_ENOTFOUND, "unknown array '%s' (known: %s)",
                      name ? name : "", oa_catalogue_names());
    a = calloc(1, sizeof *a);
    if (!a)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory building %s", e->info.name);
    a->cells = calloc((size_t)e->info.runs * (size_t)e->info.ncols, 1);
    if (!a->cells) {
        free(a);
        return ts_err(err, errlen, TS_ENOMEM, "out of memory building %s", e->info.name);
    }
    snprintf(a->name, sizeof a->name, "%s", e->info.name);
    snprintf(a->display, sizeof a->display, "%s", e->info.display);
    a->runs = e->info.runs;
    a->ncols = e->info.ncols;
    if (e->build(a) != 0 || a->runs != e->info.runs || a->ncols != e->info.ncols) {
        oa_destroy(&a);
        return ts_err(err, errlen, TS_EINVAL, "internal error building %s", e->info.name);
    }
    *out = a;
    return TS_OK;
}

void oa_destroy(oa_t **a)
{
    if (!a || !*a)
        return;
    free((*a)->cells);
    free(*a);
    *a = NULL;
}

static void s_set(oa_t *a, int r, int c, int v)
{
    a->cells[(size_t)r * (size_t)a->ncols + (size_t)c] = (unsigned char)v;
}

/* ---- the report's recursion (Appendix A) ---- */

static const int s_ls1[3][3] = { { 1, 2, 3 }, { 2, 3, 1 }, { 3, 1, 2 } };
static const int s_ls2[3][3] = { { 1, 3, 2 }, { 2, 1, 3 }, { 3, 2, 1 } };

/* Run `gen` generations from [1,2,3]^T (1: L9, 2: L27, 3: L81). Levels are
 * 1-based inside, as in the FORTRAN, and stored 0-based. */
static int s_build_recursion(oa_t *a, int gen)
{
    int R = 3, C = 1;
    int (*o)[40] = malloc(sizeof(int[81][40]));
    int (*n)[40] = malloc(sizeof(int[81][40]));
    if (!o || !n) {
        free(o); free(n);
        return -1;
    }
    o[0][0] = 1; o[1][0] = 2; o[2][0] = 3;
    for (int g = 0; g < gen; g++) {
        for (int i = 0; i < R; i++) {
            for (int j = 0; j < C; j++) {
                int v = o[i][j];
                for (int t = 0; t < 3; t++) {
                    n[i][3 * j + 1 + t] = v;                   /* block 1 */
                    n[i + R][3 * j + 1 + t] = s_ls1[v - 1][t]; /* block 2 */
                    n[i + 2 * R][3 * j + 1 + t] = s_ls2[v - 1][t]; /* block 3 */
                }
            }
            n[i][0] = 1;
            n[i + R][0] = 2;
            n[i + 2 * R][0] = 3;
        }
        R *= 3;
        C = 3 * C + 1;
        memcpy(o, n, sizeof(int[81][40]));
    }
    if (R != a->runs || C != a->ncols) {
        free(o);
        free(n);
        return -1;
    }
    for (int i = 0; i < R; i++) {
        for (int j = 0; j < C; j++) {
            a->col_levels[j] = 3;
            s_set(a, i, j, o[i][j] - 1);
        }
    }
    free(o);
    free(n);
    return 0;
}

static int s_build_l9(oa_t *a) { return s_build_recursion(a, 1); }
static int s_build_l27(oa_t *a) { return s_build_recursion(a, 2); }
static int s_build_l81(oa_t *a) { return s_build_recursion(a, 3); }

/* ---- Rao-Hamming ---- */

static const int s_gf4_mul[4][4] = {
    { 0, 0, 0, 0 }, { 0, 1, 2, 3 }, { 0, 2, 3, 1 }, { 0, 3, 1, 2 }
};

static int s_gf_add(int q, int x, int y) { return q == 4 ? (x ^ y) : (x + y) % q; }
static int s_gf_mul(int q, int x, int y) { return q == 4 ? s_gf4_mul[x][y] : (x * y) % q; }

/* Rows: x in GF(q)^k, digit 0 most significant. Columns: for j = 0..k-1,
 * the vectors with a_j = 1, a_i = 0 for i > j, and (a_0 .. a_{j-1}) over
 * GF(q)^j with a_0 varying fastest. */
static int s_build_rh(oa_t *a, int q, int k)
{
    int runs = 1, col = 0;
    int x[8], coef[8];
    for (int i = 0; i < k; i++)
        runs *= q;
    if (runs != a->runs)
        return -1;
    for (int j = 0; j < k; j++) {
        int m_max = 1;
        for (int i = 0; i < j; i++)
            m_max *= q;
        for (int m = 0; m < m_max; m++, col++) {
            int t = m;
            for (int i = 0; i < k; i++)
                coef[i] = 0;
            for (int i = 0; i < j; i++) {
                coef[i] = t % q;
                t /= q;
            }
            coef[j] = 1;
            if (col >= a->ncols)
                return -1;
            a->col_levels[col] = q;
            for (int r = 0; r < runs; r++) {
                int t2 = r, v = 0;
                for (int i = k - 1; i >= 0; i--) {
                    x[i] = t2 % q;
                    t2 /= q;
                }
                for (int i = 0; i < k; i++)
                    v = s_gf_add(q, v, s_gf_mul(q, coef[i], x[i]));
                s_set(a, r, col, v);
            }
        }
    }
    return col == a->ncols ? 0 : -1;
}

static int s_build_l4(oa_t *a) { return s_build_rh(a, 2, 2); }
static int s_build_l8(oa_t *a) { return s_build_rh(a, 2, 3); }
static int s_build_l16(oa_t *a) { return s_build_rh(a, 2, 4); }
static int s_build_l32(oa_t *a) { return s_build_rh(a, 2, 5); }
static int s_build_l64(oa_t *a) { return s_build_rh(a, 2, 6); }
static int s_build_l16_4(oa_t *a) { return s_build_rh(a, 4, 2); }
static int s_build_l64_4(oa_t *a) { return s_build_rh(a, 4, 3); }
static int s_build_l25(oa_t *a) { return s_build_rh(a, 5, 2); }

/* ---- Plackett-Burman L12 ---- */

static int s_is_qr11(int d)
{
    return d == 1 || d == 3 || d == 4 || d == 5 || d == 9;
}

/* Row 0 all level 1; row i (1..11), column j: level 2 when (j - i + 1)
 * mod 11 is 0 or a quadratic residue (the generator + + - + + + - - - + -
 * read as 2 2 1 2 2 2 1 1 1 2 1). */
static void s_fill_l12(int cell[12][11])
{
    for (int j = 0; j < 11; j++)
        cell[0][j] = 0;
    for (int i = 0; i < 11; i++)
        for (int j = 0; j < 11; j++) {
            int d = ((j - i) % 11 + 11) % 11;
            cell[i + 1][j] = (d == 0 || s_is_qr11(d)) ? 1 : 0;
        }
}

static int s_build_l12(oa_t *a)
{
    int cell[12][11];
    s_fill_l12(cell);
    for (int j = 0; j < 11; j++)
        a->col_levels[j] = 2;
    for (int i = 0; i < 12; i++)
        for (int j = 0; j < 11; j++)
            s_set(a, i, j, cell[i][j]);
    return 0;
}

/* ---- L18, Taguchi's table (levels 1-based) ---- */

static const char *const s_l18[18] = {
    "11111111", "11222222", "11333333", "12112233", "12223311", "12331122",
    "13121323", "13232131", "13313212", "21133221", "21211332", "21322113",
    "22123132", "22231213", "22312321", "23132312", "23213123", "23321231",
};

static int s_build_l18(oa_t *a)
{
    a->col_levels[0] = 2;
    for (int j = 1; j < 8; j++)
        a->col_levels[j] = 3;
    for (int i = 0; i < 18; i++)
        for (int j = 0; j < 8; j++)
            s_set(a, i, j, s_l18[i][j] - '1');
    return 0;
}

/* ---- difference schemes ---- */

/* s_d6, s_d10, s_d12: D(6,6;3), D(10,10;5), D(12,12;3), generated by
 * `make diffschemes` (scripts/find-diffscheme.c) */
#include "num/oa_ds.inc"

/* Rows (r, s) -> r * q + s. First the m columns that depend on r alone
 * (rf[r * m + c], levels rl[c]), then the C columns D[r][j] + s mod q. */
static int s_build_shift(oa_t *a, int R, int m, const int *rf, const int *rl,
                         int C, const int *D, int q)
{
    if (R * q != a->runs || m + C != a->ncols)
        return -1;
    for (int c = 0; c < m; c++)
        a->col_levels[c] = rl[c];
    for (int j = 0; j < C; j++)
        a->col_levels[m + j] = q;
    for (int r = 0; r < R; r++)
        for (int s = 0; s < q; s++) {
            int row = r * q + s;
            for (int c = 0; c < m; c++)
                s_set(a, row, c, rf[r * m + c]);
            for (int j = 0; j < C; j++)
                s_set(a, row, m + j, (D[r * C + j] + s) % q);
        }
    return 0;
}

static void s_ds_from_text(const char *const *t, int R, int C, int *D)
{
    for (int r = 0; r < R; r++)
        for (int j = 0; j < C; j++)
            D[r * C + j] = t[r][j] - '0';
}

static int s_build_l36(oa_t *a)
{
    int D[144], rf[12 * 11], rl[11], cell[12][11];
    s_ds_from_text(s_d12, 12, 12, D);
    s_fill_l12(cell);
    for (int r = 0; r < 12; r++)
        for (int c = 0; c < 11; c++)
            rf[r * 11 + c] = cell[r][c];
    for (int c = 0; c < 11; c++)
        rl[c] = 2;
    return s_build_shift(a, 12, 11, rf, rl, 12, D, 3);
}

/* r = t * 4 + u: three 2-level columns of L4 on u, then t (3 levels). */
static int s_build_l36_3(oa_t *a)
{
    static const int l4[4][3] = { { 0, 0, 0 }, { 0, 1, 1 }, { 1, 0, 1 }, { 1, 1, 0 } };
    int D[144], rf[12 * 4], rl[4] = { 2, 2, 2, 3 };
    s_ds_from_text(s_d12, 12, 12, D);
    for (int r = 0; r < 12; r++) {
        for (int c = 0; c < 3; c++)
            rf[r * 4 + c] = l4[r % 4][c];
        rf[r * 4 + 3] = r / 4;
    }
    return s_build_shift(a, 12, 4, rf, rl, 12, D, 3);
}

/* r = b * 2 + h: h (2 levels), b (5 levels). */
static int s_build_l50(oa_t *a)
{
    int D[100], rf[10 * 2], rl[2] = { 2, 5 };
    s_ds_from_text(s_d10, 10, 10, D);
    for (int r = 0; r < 10; r++) {
        rf[r * 2 + 0] = r % 2;
        rf[r * 2 + 1] = r / 2;
    }
    return s_build_shift(a, 10, 2, rf, rl, 10, D, 5);
}

/* D(18,18;3)[(i1,i2),(j1,j2)] = D6[i1][j1] + i2 * j2 (mod 3); the columns
 * depending on r are L18's. */
static int s_build_l54(oa_t *a)
{
    int D6[36], D[18 * 18], rf[18 * 8], rl[8];
    s_ds_from_text(s_d6, 6, 6, D6);
    for (int i1 = 0; i1 < 6; i1++)
        for (int i2 = 0; i2 < 3; i2++)
            for (int j1 = 0; j1 < 6; j1++)
                for (int j2 = 0; j2 < 3; j2++)
                    D[(i1 * 3 + i2) * 18 + j1 * 3 + j2] = (D6[i1 * 6 + j1] + i2 * j2) % 3;
    for (int r = 0; r < 18; r++)
        for (int c = 0; c < 8; c++)
            rf[r * 8 + c] = s_l18[r][c] - '1';
    rl[0] = 2;
    for (int c = 1; c < 8; c++)
        rl[c] = 3;
    return s_build_shift(a, 18, 8, rf, rl, 18, D, 3);
}

/* ---- L32(2^1 4^9) ---- */

static int s_parity(unsigned v)
{
    return __builtin_parity(v);
}

/* Lines of PG(4,2): {p, q, p ^ q} with p < q < p ^ q. */
static int s_spread(const unsigned (*lines)[2], int nlines, int start,
                    unsigned used, int depth, int want, int *pick)
{
    if (depth == want)
        return 1;
    for (int l = start; l < nlines; l++) {
        unsigned p = lines[l][0], q = lines[l][1];
        unsigned mask = (1u << p) | (1u << q) | (1u << (p ^ q));
        if (used & mask)
            continue;
        pick[depth] = l;
        if (s_spread(lines, nlines, l + 1, used | mask, depth + 1, want, pick))
            return 1;
    }
    return 0;
}

static int s_build_l32_4(oa_t *a)
{
    unsigned lines[155][2];
    int n = 0, pick[9];
    unsigned used = 0, w = 0;
    for (unsigned p = 1; p < 32; p++)
        for (unsigned q = p + 1; q < 32; q++)
            if ((p ^ q) > q && n < 155) {
                lines[n][0] = p;
                lines[n][1] = q;
                n++;
            }
    if (!s_spread((const unsigned (*)[2])lines, n, 0, 0, 0, 9, pick))
        return -1;
    for (int l = 0; l < 9; l++) {
        unsigned p = lines[pick[l]][0], q = lines[pick[l]][1];
        used |= (1u << p) | (1u << q) | (1u << (p ^ q));
    }
    for (unsigned v = 1; v < 32 && !w; v++)
        if (!(used & (1u << v)))
            w = v;
    if (!w)
        return -1;
    a->col_levels[0] = 2;
    for (int l = 0; l < 9; l++)
        a->col_levels[1 + l] = 4;
    for (unsigned x = 0; x < 32; x++) {
        s_set(a, (int)x, 0, s_parity(w & x));
        for (int l = 0; l < 9; l++) {
            unsigned p = lines[pick[l]][0], q = lines[pick[l]][1];
            s_set(a, (int)x, 1 + l, 2 * s_parity(p & x) + s_parity(q & x));
        }
    }
    return 0;
}

/* ---- checks and choice ---- */

int oa_check_strength2(const oa_t *a, char *err, size_t errlen)
{
    int cnt[5][5];
    for (int c = 0; c < a->ncols; c++) {
        int L = a->col_levels[c], n1[5] = { 0 };
        if (L < 2 || L > 5 || a->runs % L)
            return ts_err(err, errlen, TS_EINVAL, "%s column %d: %d levels", a->name, c + 1, L);
        for (int r = 0; r < a->runs; r++) {
            int v = oa_at(a, r, c);
            if (v < 0 || v >= L)
                return ts_err(err, errlen, TS_EINVAL, "%s row %d column %d: level %d out of 1..%d",
                              a->name, r + 1, c + 1, v + 1, L);
            n1[v]++;
        }
        for (int v = 0; v < L; v++)
            if (n1[v] != a->runs / L)
                return ts_err(err, errlen, TS_EINVAL, "%s column %d: level %d appears %d times, not %d",
                              a->name, c + 1, v + 1, n1[v], a->runs / L);
    }
    for (int c = 0; c < a->ncols; c++)
        for (int d = c + 1; d < a->ncols; d++) {
            int L1 = a->col_levels[c], L2 = a->col_levels[d];
            memset(cnt, 0, sizeof cnt);
            if (a->runs % (L1 * L2))
                return ts_err(err, errlen, TS_EINVAL, "%s columns %d and %d: %d runs cannot balance %d x %d levels",
                              a->name, c + 1, d + 1, a->runs, L1, L2);
            for (int r = 0; r < a->runs; r++)
                cnt[oa_at(a, r, c)][oa_at(a, r, d)]++;
            for (int u = 0; u < L1; u++)
                for (int v = 0; v < L2; v++)
                    if (cnt[u][v] != a->runs / (L1 * L2))
                        return ts_err(err, errlen, TS_EINVAL,
                                      "%s columns %d and %d: level pair (%d,%d) appears %d times, not %d",
                                      a->name, c + 1, d + 1, u + 1, v + 1, cnt[u][v],
                                      a->runs / (L1 * L2));
        }
    return TS_OK;
}

const oa_info *oa_choose(const int need[6])
{
    const oa_info *best = NULL;
    for (size_t i = 0; i < NCAT; i++) {
        const oa_info *e = &s_catalogue[i].info;
        int ok = 1;
        for (int L = 2; L <= 5; L++)
            if (need[L] > e->ncols_by_level[L])
                ok = 0;
        if (ok && (!best || e->runs < best->runs))
            best = e;
    }
    return best;
}

int oa_columns_with_levels(const oa_t *a, int levels, int *cols)
{
    int n = 0;
    for (int c = 0; c < a->ncols; c++)
        if (a->col_levels[c] == levels)
            cols[n++] = c;
    return n;
}
