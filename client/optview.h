/* optview.h - how `optimize` and `explore` answers are shown: the Table 5.3
 * comparison (design variables, each goal's achievement and deviation,
 * constraints with violations flagged, the deviation function per
 * priority), the iteration history, and gnuplot script bodies for the
 * contour plots of Figs. 5.3-5.4 and the convergence plots of Figs.
 * 5.5-5.6.
 *
 * The gnuplot functions write only data blocks and plot commands, no
 * terminal or output lines, so they can be written into a plot_t script
 * (client/plot.h: plot_script()) or after any "set terminal". */
#ifndef TS_OPTVIEW_H
#define TS_OPTVIEW_H

#include "core/cdsp.h"
#include "core/optspec.h"

#include <stdio.h>

/* The comparison table: one column per answer (label[i] heads it), rows
 * for variables, responses, goals (achievement, d-, d+), constraints
 * (value, "*" when violated, with a footnote), Z per priority level,
 * iterations, evaluations and why it stopped. All specs must share the
 * variables, responses, goals and constraints (as the scenarios do); the
 * priority rows show each answer's own levels. */
void optview_table(FILE *out, size_t n, const optspec_t *const *specs,
                   const cdsp_result *const *res, const char *const *labels);

/* The iteration history of one answer: every trial, accepted or not, with
 * its point, the deviation function per level and the trust box. */
void optview_history(FILE *out, const optspec_t *spec, const cdsp_result *res);

/* Filled contours (pm3d map with contour lines) of response resp over
 * factors fx, fy of an exploration with n points x (n x nfactors) and
 * responses r (n x nresp). Needs a full grid over (fx, fy); other factors
 * must be fixed (count 1). Returns 0 or TS_EINVAL with a message. */
int optview_contour_gnuplot(FILE *script, const optspec_t *spec, size_t n, const double *x,
                            const double *r, size_t resp, size_t fx, size_t fy, const char *title,
                            char *err, size_t errlen);

/* Convergence of one or more answers (labels name them): the deviation
 * function of each priority level and each design variable per accepted
 * iteration, as a multiplot of (levels + variables) panels. */
void optview_convergence_gnuplot(FILE *script, size_t n, const optspec_t *const *specs,
                                 const cdsp_result *const *res, const char *const *labels);

#endif
