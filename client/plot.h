/* plot.h - figures drawn with gnuplot (PNG through pngcairo, else png;
 * SVG through svg), from numbers in memory: the landing footprint with the
 * target and the impact area, scatter plots of two outputs with the
 * requirements' box, histograms, main-effects plots.
 *
 * Two layers. The figure layer (plot_new .. plot_finish) writes a gnuplot
 * script with the terminal chosen by the output's extension and inline
 * data blocks into a temporary file, runs gnuplot on it, checks that the
 * output is a non-empty file and removes the script: new plot kinds
 * (contour, convergence) are written on it. The kinds below are built on
 * that layer. Failures return TS_EINVAL (bad arguments: extension, empty
 * data), TS_EIO (gnuplot missing or failed) with a message. */
#ifndef TS_PLOT_H
#define TS_PLOT_H

#include <stddef.h>
#include <stdio.h>

typedef struct plot plot_t;

/* Start a figure that will be written to path (.png, .svg, or .pdf through
 * pdfcairo at 100 pixels an inch), width x
 * height pixels (0: 800 x 600). NULL with a message on failure. */
plot_t *plot_new(const char *path, int width, int height, char *err, size_t errlen);

/* The script being written (after the terminal and output lines). */
FILE *plot_script(plot_t *p);

/* Write s as a gnuplot double-quoted string literal (a backslash before a
 * double quote or a backslash, \n for a newline): gnuplot reads s as given. */
void plot_quote(plot_t *p, const char *s);

/* Open and close an inline data block "$name << EOD" ... "EOD"; write rows
 * with fprintf(plot_script(p), ...) in between (a blank line separates
 * data sets within a block). */
void plot_block_begin(plot_t *p, const char *name);
void plot_block_end(plot_t *p);

/* Run gnuplot on the script and free p (*p = NULL, also on failure).
 * Returns 0 when the output file exists and is not empty. */
int plot_finish(plot_t **p, char *err, size_t errlen);

/* Free p without drawing. NULL ok. */
void plot_abort(plot_t **p);

/* The gnuplot program to run: $TSIMOA_GNUPLOT or "gnuplot". */
const char *plot_gnuplot(void);

/* --- plot kinds ---------------------------------------------------- */

/* The impact area and target drawn on a footprint. */
typedef struct {
    double lat_min, lat_max, lon_min, lon_max;
    double target_lat, target_lon;
} plot_area;

/* The report's area (latitude 33.4..33.8, longitude -106.7..-106.55) and
 * target (33.6, -106.65). */
void plot_area_default(plot_area *a);

/* Landing points (lon[i], lat[i], degrees; NaN skipped), the area
 * rectangle, the target point; the title gets n and the share inside. */
int plot_footprint(const char *path, const char *title, const double *lat, const double *lon,
                   size_t n, const plot_area *area, char *err, size_t errlen);

/* Bounds and a target drawn on a scatter plot: NaN where a side is open or
 * a coordinate has no target. */
typedef struct {
    double xmin, xmax, ymin, ymax;
    double tx, ty;
} plot_bounds;

/* y[i] over x[i] (NaN skipped) with the box of the bounds (open sides run
 * to the edge of the view; the title gets the share of points inside) and
 * the target (a point, or a dashed line when only one coordinate has
 * one); xlabel and ylabel name the outputs. */
int plot_scatter(const char *path, const char *title, const char *xlabel, const char *ylabel,
                 const double *x, const double *y, size_t n, const plot_bounds *b, char *err,
                 size_t errlen);

/* A histogram of x[n] (NaN skipped) with bins bins (0: Sturges' rule
 * ceil(log2 n) + 1) and the mean marked; xlabel names the response and
 * unit. */
int plot_histogram(const char *path, const char *title, const char *xlabel, const double *x,
                   size_t n, int bins, char *err, size_t errlen);

/* One factor's level means for a main-effects plot. */
typedef struct {
    const char *name;      /* "mass" */
    size_t nlevels;
    const double *level;   /* nlevels level values (for the tic labels) */
    const double *mean;    /* nlevels means of the response */
    int coded;             /* 1: level[l] is the value of level code l + 1 (tics
                              "mass 1: 1460"); 0: distinct values (tics "mass=1460") */
} plot_factor;

/* Main effects: each factor's level means joined by lines, factors side by
 * side in the order given, the grand mean as a dashed line. 160 + 110
 * pixels a factor wide (700 to 3000), 500 high. */
int plot_main_effects(const char *path, const char *title, const char *response,
                      const plot_factor *f, size_t nf, double grand_mean, char *err,
                      size_t errlen);

/* One panel of a main-effects figure: a characteristic (the mean of a
 * response, its sigma, an SN ratio) with its level means per factor. */
typedef struct {
    const char *ylabel;    /* "mean of latitude", "SN(ntb 33.7)" */
    const plot_factor *fac;
    size_t nf;
    double grand;
} plot_effects_panel;

/* Panels stacked top to bottom, one per characteristic (Minitab's main
 * effects for means and for SN ratios), same width as plot_main_effects
 * and 500 + 320 pixels for each panel after the first. */
int plot_main_effects_panels(const char *path, const char *title, const plot_effects_panel *p,
                             size_t np, char *err, size_t errlen);

/* Level means of response y[n] for a factor column x[n] (stride xs between
 * consecutive rows' values): the distinct values of x, sorted, at most
 * maxlev of them; levels[] and means[] get them. Returns the number of
 * levels, 0 if x is constant or NaN, or -1 if it has more than maxlev
 * distinct values (a continuous input, not a factor). NaN y are skipped. */
int plot_level_means(const double *x, size_t xs, const double *y, size_t ys, size_t n,
                     size_t maxlev, double *levels, double *means);

#endif
