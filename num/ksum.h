/* ksum.h - a compensated sum (Neumaier's variant of Kahan's summation):
 * s + c is the sum of the terms added with about one rounding of error,
 * not one per term, whatever their count and their signs' mix (a plain sum
 * of 18 009 squares, NIST StRD SmLs03, loses three digits). Inline: it is
 * the inner step of the ANOVA's and the correlations' sums over the rows.
 * Neumaier, "Rundungsfehleranalyse einiger Verfahren zur Summation
 * endlicher Summen", ZAMM 54 (1974) 39-51. */
#ifndef TS_KSUM_H
#define TS_KSUM_H

#include <math.h>

typedef struct {
    double s, c; /* the running sum and its compensation */
} ksum;

static inline void ksum_add(ksum *k, double v)
{
    double t = k->s + v;
    k->c += fabs(k->s) >= fabs(v) ? (k->s - t) + v : (v - t) + k->s;
    k->s = t;
}

static inline double ksum_value(const ksum *k)
{
    return k->s + k->c;
}

#endif
