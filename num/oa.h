/* oa.h - the orthogonal-array catalogue: L9/L27/L81 by the report's
 * Latin-square recursion (Sec. 2.3.3, Appendix A CREATE_ORT_ARRAY) and the
 * standard arrays by algebraic constructions (README "Orthogonal arrays").
 *
 * An array is built on demand into memory the caller owns (oa_new /
 * oa_destroy); levels are stored 0-based (printed 1-based, as in the
 * report). Pure: no I/O, no globals. */
#ifndef TS_OA_H
#define TS_OA_H

#include <stddef.h>

#define OA_MAX_COLS 64
#define OA_MAX_RUNS 81

typedef struct {
    char name[16];        /* "L27", "L36_3" */
    char display[40];     /* "L36(2^3 3^13)" */
    int runs;
    int ncols;
    int col_levels[OA_MAX_COLS];   /* levels of each column */
    unsigned char *cells;          /* runs x ncols, row-major, 0-based */
} oa_t;

/* One catalogue entry (constant; no array built). */
typedef struct {
    const char *name;     /* "L18" */
    const char *display;  /* "L18(2^1 3^7)" */
    const char *source;   /* how it is built */
    int runs;
    int ncols;
    int ncols_by_level[6]; /* columns with 2..5 levels at [2]..[5] */
} oa_info;

size_t oa_catalogue_count(void);
const oa_info *oa_catalogue_at(size_t i);
/* By name ("L27") or display ("L36(2^3 3^13)", spaces ignored); NULL if
 * unknown. */
const oa_info *oa_catalogue_find(const char *name);
/* "L4, L8, ..." for messages. */
const char *oa_catalogue_names(void);

/* Build an array by name. TS_ENOTFOUND with the list of names for an
 * unknown one, TS_ENOMEM. *out is NULL on failure. */
int oa_new(const char *name, oa_t **out, char *err, size_t errlen);
/* Accepts NULL; sets *a = NULL. */
void oa_destroy(oa_t **a);

/* Level (0-based) of row r, column c. */
static inline int oa_at(const oa_t *a, int r, int c)
{
    return a->cells[(size_t)r * (size_t)a->ncols + (size_t)c];
}

/* Check strength 2: every column balanced and every pair of columns holds
 * every level pair equally often. 0, or TS_EINVAL naming the columns. */
int oa_check_strength2(const oa_t *a, char *err, size_t errlen);

/* The smallest catalogue array with at least need[L] columns of L levels
 * for each L in 2..5 (need[0], need[1] ignored); NULL if none. */
const oa_info *oa_choose(const int need[6]);

/* Columns of `levels` levels, ascending (0-based) into cols; returns count. */
int oa_columns_with_levels(const oa_t *a, int levels, int *cols);

#endif
