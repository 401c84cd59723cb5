/* optview.h - how `optimize` and `explore` answers are shown, from their
 * JSON form (core/optjson.h): the Table 5.3 comparison (design variables,
 * responses, each goal's achievement and deviation, constraints with
 * violations flagged, the deviation function per priority), the iteration
 * history, the explored points, and gnuplot script bodies for the contour
 * plots of Figs. 5.3-5.4 and the convergence plots of Figs. 5.5-5.6.
 *
 * The gnuplot functions write only data blocks and plot commands, no
 * terminal or output lines, so they go into a plot_t script
 * (client/plot.h plot_script()) or after any "set terminal". Functions
 * taking an answer accept a report or the item itself (optjson_item). */
#ifndef TS_OPTVIEW_H
#define TS_OPTVIEW_H

#include <cjson/cJSON.h>
#include <stddef.h>
#include <stdio.h>

/* One column per cdsp answer (labels[i] heads it). Answers should share
 * variables, responses, goals and constraints (as the scenarios do); rows
 * follow the first. TS_EINVAL if one is not a cdsp answer. */
int optview_table(FILE *out, size_t n, const cJSON *const *answers, const char *const *labels);

/* Every trial of a cdsp answer: point, Z per level, violation, box. */
int optview_history(FILE *out, const cJSON *answer);

/* The points of an explore answer with their responses. */
int optview_points(FILE *out, const cJSON *answer);

/* `tsimoa results`: whatever of the above the tables hold (a cdsp answer:
 * table and history; explore: points). TS_EINVAL when they hold neither. */
int optview_render(FILE *out, const cJSON *tables);

/* Filled contours (pm3d map with contour lines) of response resp over
 * factors fx and fy of an explore answer on a grid whose other factors
 * are fixed. TS_EINVAL naming what is wrong (unknown names, not a grid). */
int optview_contour_gnuplot(FILE *script, const cJSON *answer, const char *resp, const char *fx,
                            const char *fy, const char *title, char *err, size_t errlen);

/* Convergence of n cdsp answers: the deviation function of each priority
 * level and each design variable per accepted iteration, one panel each. */
int optview_convergence_gnuplot(FILE *script, size_t n, const cJSON *const *answers,
                                const char *const *labels, char *err, size_t errlen);

#endif
