/* sn.h - Taguchi signal-to-noise ratios of a set of responses, in dB.
 *
 *   SN_NTB     nominal-the-best with a target y0, the report's Eqs. 2.3-2.4:
 *              -10 log10( (1/N) sum (y_i - y0)^2 )
 *   SN_NTB1    nominal-the-best I:  -10 log10 s^2          (s with N - 1)
 *   SN_NTB2    nominal-the-best II:  10 log10 (ybar^2 / s^2)
 *   SN_STB     smaller-the-better:  -10 log10( (1/N) sum y_i^2 )
 *   SN_LTB     larger-the-better:   -10 log10( (1/N) sum 1/y_i^2 )
 *
 * (Taguchi 1987, Phadke 1989 ch. 5, Ross 1988 ch. 10; the names NTB I/II
 * follow Minitab.) A ratio that would be infinite (all values on target,
 * s = 0, a zero response for LTB) is refused with a message, not returned
 * as inf. Pure: no I/O, no globals. */
#ifndef TS_SN_H
#define TS_SN_H

#include <stddef.h>

typedef enum { SN_NTB = 0, SN_NTB1, SN_NTB2, SN_STB, SN_LTB } sn_type;

typedef struct {
    sn_type type;
    double target;   /* SN_NTB only */
} sn_spec;

/* Parse "ntb:33.7" (also "target:33.7"), "ntb1", "ntb2", "stb" (also
 * "smaller"), "ltb" (also "larger"). TS_EINVAL with the list of valid
 * forms otherwise, and for a target with space around it ("ntb: 33.7"). */
int sn_parse(const char *text, sn_spec *out, char *err, size_t errlen);

/* A short label: "SN(ntb 33.7)", "SN(ntb1)", ... into buf. */
const char *sn_label(const sn_spec *s, char *buf, size_t len);
/* The machine name: "ntb", "ntb1", "ntb2", "stb", "ltb". */
const char *sn_type_name(sn_type t);

/* SN of y[0..n) into *out. TS_EINVAL if n is too small (NTB1, NTB2 need
 * 2 values), a value is not finite, the ratio is unbounded (its mean
 * square is 0: every value on the target, all values equal, all 0, or a
 * value 0 for ltb), or it overflows or underflows (the mean square past a
 * double's range, though the exact one is not 0: ltb of values past about
 * 1.3e154, whose 1/y^2 round to 0, is an underflow, not unbounded). */
int sn_compute(const sn_spec *s, const double *y, size_t n, double *out,
               char *err, size_t errlen);

#endif
