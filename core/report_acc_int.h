/* report_acc_int.h - what core/report_acc.c (the accumulators fed as rows
 * arrive) and core/report_pct.c (the exact percentiles at the end, from
 * the accumulators' histograms) share: the accumulator's structure, its
 * blocks and histograms. Private to those two files. */
#ifndef TS_REPORT_ACC_INT_H
#define TS_REPORT_ACC_INT_H

#include "core/report.h"
#include "core/report_int.h"
#include "core/report_design.h"

#include <stddef.h>
#include <stdint.h>

#define RACC_BLOCK 4096u     /* rows per block */
#define RACC_NB 4096u        /* histogram buckets */
#define RACC_CAP 65536u      /* values gathered for one rank at most */
#define RACC_PASS_ROWS 4096  /* rows read per call in a pass */
#define RACC_SPARE 8         /* finished open blocks kept for reuse */

typedef struct rblock {      /* a block arriving in pieces */
    uint64_t b;              /* block number */
    size_t filled;
    size_t upto;             /* rows 0 .. upto-1 of the block are in p, in row order */
    report_part *p;          /* the block's part so far */
    uint8_t *have;           /* RACC_BLOCK flags */
    double *out;             /* RACC_BLOCK x nout: rows that came before upto reached them */
    int *status;             /* RACC_BLOCK */
    struct rblock *next;
} rblock;

typedef struct {
    uint64_t n;              /* finite values */
    uint64_t minkey, maxkey;
    unsigned shift;
    uint64_t base;           /* minkey >> shift */
    uint32_t *count;         /* RACC_NB */
} rhist;

struct report_acc {
    const study_t *s;
    const model_t *m;
    size_t nresp, nout;
    int *ridx;
    int foot, lat, lon;
    double tlat, tlon;
    uint64_t nrows, nblocks, frontier, rows_in;
    report_part *total;      /* blocks below frontier */
    report_part **part;      /* finished blocks at or above frontier */
    rblock *open;
    rblock *spare;           /* finished blocks' memory, for the next ones */
    unsigned nspare;
    rhist *hist;             /* per response (sampled kinds), else NULL */
    report_design *des;      /* design kinds: what their tables need, else NULL */
    int finished, broken;
};

#endif
