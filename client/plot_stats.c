/* plot_stats.c - see plot_stats.h. */
#include "client/plot_stats.h"

#include "base/err.h"
#include "client/plot.h"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_sort.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int plot_pareto(const char *path, const char *title, const char *const *names, const double *pct,
                size_t n, char *err, size_t errlen)
{
    size_t *ix;
    plot_t *p;
    FILE *f;
    double cum = 0, total = 0;
    if (n == 0)
        return ts_err(err, errlen, TS_EINVAL, "no contributions to draw");
    ix = malloc(n * sizeof *ix);
    if (!ix)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    gsl_sort_index(ix, pct, 1, n);
    for (size_t i = 0; i < n; i++)
        total += pct[i];
    if (!(p = plot_new(path, 0, 0, err, errlen))) {
        free(ix);
        return TS_EINVAL;
    }
    f = plot_script(p);
    plot_block_begin(p, "bars");
    for (size_t k = 0; k < n; k++) {
        size_t i = ix[n - 1 - k];
        cum += pct[i];
        fprintf(f, "%zu \"", k);
        for (const char *c = names[i]; *c; c++) /* a data-file string: double quotes, none inside */
            fputc(*c == '"' ? '\'' : *c, f);
        fprintf(f, "\" %.17g %.17g\n", pct[i], cum);
    }
    plot_block_end(p);
    fprintf(f, "set title ");
    plot_quote(p, title);
    fprintf(f, "\nset ylabel 'contribution P (%%)'\nset y2label 'cumulative (%%)'\n"
               "set yrange [0:*]\nset y2range [0:%g]\nset y2tics\nset ytics nomirror\n"
               "set style fill solid 0.7 border -1\nset boxwidth 0.7\nset xtics rotate by -30\n"
               "set key top left\n"
               "plot $bars using 1:3:xtic(2) with boxes lc rgb '#4477aa' title 'P', "
               "'' using 1:4 axes x1y2 with linespoints lw 2 pt 7 lc rgb '#cc3311' title 'cumulative'\n",
            total > 100 ? total : 100.0);
    free(ix);
    return plot_finish(&p, err, errlen);
}

int plot_normal_probability(const char *path, const char *title, const char *what,
                            const double *r, size_t n, char *err, size_t errlen)
{
    double *v = malloc((n ? n : 1) * sizeof *v), q1, q3, z1, z3;
    size_t m = 0;
    plot_t *p;
    FILE *f;
    if (!v)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    for (size_t i = 0; i < n; i++)
        if (isfinite(r[i]))
            v[m++] = r[i];
    if (m < 3) {
        free(v);
        return ts_err(err, errlen, TS_EINVAL, "a normal probability plot needs 3 or more values (got %zu)", m);
    }
    gsl_sort(v, 1, m);
    if (!(p = plot_new(path, 0, 0, err, errlen))) {
        free(v);
        return TS_EINVAL;
    }
    f = plot_script(p);
    plot_block_begin(p, "pts");
    for (size_t i = 0; i < m; i++)
        fprintf(f, "%.17g %.17g\n", v[i], gsl_cdf_ugaussian_Pinv(((double)i + 1 - 0.375) / ((double)m + 0.25)));
    plot_block_end(p);
    /* the line through the quartiles */
    q1 = v[(m - 1) / 4];
    q3 = v[(3 * (m - 1)) / 4];
    z1 = gsl_cdf_ugaussian_Pinv(((double)((m - 1) / 4) + 1 - 0.375) / ((double)m + 0.25));
    z3 = gsl_cdf_ugaussian_Pinv(((double)((3 * (m - 1)) / 4) + 1 - 0.375) / ((double)m + 0.25));
    fprintf(f, "set title ");
    plot_quote(p, title);
    fprintf(f, "\nset xlabel ");
    plot_quote(p, what);
    fprintf(f, "\nset ylabel 'normal score'\nset key top left\n");
    if (q3 > q1)
        fprintf(f, "line(x) = %.17g + (x - %.17g) * %.17g\n", z1, q1, (z3 - z1) / (q3 - q1));
    else
        fprintf(f, "line(x) = 0\n");
    fprintf(f, "plot $pts using 1:2 with points pt 7 ps 0.8 lc rgb '#4477aa' title '%zu values', "
               "line(x) with lines lw 2 lc rgb '#cc3311' title 'through the quartiles'\n", m);
    free(v);
    return plot_finish(&p, err, errlen);
}

int plot_interaction(const char *path, const char *title, const char *response,
                     const char *aname, const double *alev, size_t na,
                     const char *bname, const double *blev, size_t nb,
                     const double *means, char *err, size_t errlen)
{
    plot_t *p;
    FILE *f;
    char lab[160];
    if (na < 2 || nb < 2)
        return ts_err(err, errlen, TS_EINVAL, "an interaction plot needs two factors of 2 or more levels");
    if (!(p = plot_new(path, 0, 0, err, errlen)))
        return TS_EINVAL;
    f = plot_script(p);
    plot_block_begin(p, "m");
    for (size_t b = 0; b < nb; b++) {
        for (size_t a = 0; a < na; a++) {
            double v = means[a * nb + b];
            if (isfinite(v))
                fprintf(f, "%zu %.17g\n", a + 1, v);
        }
        fprintf(f, "\n\n");
    }
    plot_block_end(p);
    fprintf(f, "set title ");
    plot_quote(p, title);
    snprintf(lab, sizeof lab, "%s (level: value)", aname);
    fprintf(f, "\nset xlabel ");
    plot_quote(p, lab);
    snprintf(lab, sizeof lab, "mean of %s", response);
    fprintf(f, "\nset ylabel ");
    plot_quote(p, lab);
    fprintf(f, "\nset xrange [0.5:%zu.5]\nset xtics (", na);
    for (size_t a = 0; a < na; a++)
        fprintf(f, "%s'%zu: %.6g' %zu", a ? ", " : "", a + 1, alev[a], a + 1);
    fprintf(f, ")\nset key outside right\nplot ");
    for (size_t b = 0; b < nb; b++) {
        snprintf(lab, sizeof lab, "%s %zu: %.6g", bname, b + 1, blev[b]);
        fprintf(f, "%s$m index %zu using 1:2 with linespoints lw 2 pt 7 title ", b ? ", " : "", b);
        plot_quote(p, lab);
    }
    fputc('\n', f);
    return plot_finish(&p, err, errlen);
}

int plot_footprint_density(const char *path, const char *title, const double *lat,
                           const double *lon, size_t n, double lat_min, double lat_max,
                           double lon_min, double lon_max, double target_lat, double target_lon,
                           char *err, size_t errlen)
{
    enum { G = 40 };
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY, mx = 0, my = 0;
    double sxx = 0, syy = 0, sxy = 0;
    size_t m = 0, inside = 0, *cnt = calloc(G * G, sizeof *cnt);
    plot_t *p;
    FILE *f;
    char t[400];
    if (!cnt)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(lat[i]) || !isfinite(lon[i]))
            continue;
        m++;
        mx += lon[i];
        my += lat[i];
        x0 = fmin(x0, lon[i]);
        x1 = fmax(x1, lon[i]);
        y0 = fmin(y0, lat[i]);
        y1 = fmax(y1, lat[i]);
        inside += lat[i] >= lat_min && lat[i] <= lat_max && lon[i] >= lon_min && lon[i] <= lon_max;
    }
    if (m == 0) {
        free(cnt);
        return ts_err(err, errlen, TS_EINVAL, "no landing points to draw (every row failed?)");
    }
    mx /= (double)m;
    my /= (double)m;
#define CELL(v, lo, hi) ((hi) > (lo) ? (size_t)fmin(G - 1, floor(((v) - (lo)) / ((hi) - (lo)) * G)) : 0)
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(lat[i]) || !isfinite(lon[i]))
            continue;
        sxx += (lon[i] - mx) * (lon[i] - mx);
        syy += (lat[i] - my) * (lat[i] - my);
        sxy += (lon[i] - mx) * (lat[i] - my);
        cnt[CELL(lon[i], x0, x1) * G + CELL(lat[i], y0, y1)]++;
    }
    if (!(p = plot_new(path, 800, 700, err, errlen))) {
        free(cnt);
        return TS_EINVAL;
    }
    f = plot_script(p);
    plot_block_begin(p, "pts");
    for (size_t i = 0; i < n; i++)
        if (isfinite(lat[i]) && isfinite(lon[i]))
            fprintf(f, "%.17g %.17g %zu\n", lon[i], lat[i], cnt[CELL(lon[i], x0, x1) * G + CELL(lat[i], y0, y1)]);
    plot_block_end(p);
#undef CELL
    {
        /* the 3-sigma ellipse: eigen-decomposition of the 2 x 2 covariance */
        double a = m > 1 ? sxx / (double)(m - 1) : 0, d = m > 1 ? syy / (double)(m - 1) : 0;
        double b = m > 1 ? sxy / (double)(m - 1) : 0, tr = a + d, det = a * d - b * b;
        double disc = sqrt(fmax(0.0, tr * tr / 4 - det)), l1 = tr / 2 + disc, l2 = fmax(0.0, tr / 2 - disc);
        double th = 0.5 * atan2(2 * b, a - d), ra = 3 * sqrt(l1), rb = 3 * sqrt(l2);
        fprintf(f, "set parametric\nset trange [0:2*pi]\nset samples 200\n"
                   "ex(t) = %.17g + %.17g * cos(t) * %.17g - %.17g * sin(t) * %.17g\n"
                   "ey(t) = %.17g + %.17g * cos(t) * %.17g + %.17g * sin(t) * %.17g\n",
                mx, ra, cos(th), rb, sin(th), my, ra, sin(th), rb, cos(th));
    }
    {
        /* the view holds the landings, the impact area and the target (gnuplot's
         * autoscale sees only the points: a study whose longitude does not
         * disperse was drawn over the 1e-14 deg of its rounding, the area out
         * of sight), with a margin of 5 % of each side */
        double vx0 = fmin(fmin(x0, lon_min), target_lon), vx1 = fmax(fmax(x1, lon_max), target_lon);
        double vy0 = fmin(fmin(y0, lat_min), target_lat), vy1 = fmax(fmax(y1, lat_max), target_lat);
        double px = 0.05 * (vx1 - vx0), py = 0.05 * (vy1 - vy0);
        if (isfinite(px) && isfinite(py) && px > 0 && py > 0)
            fprintf(f, "set xrange [%.17g:%.17g]\nset yrange [%.17g:%.17g]\n", vx0 - px, vx1 + px,
                    vy0 - py, vy1 + py);
    }
    snprintf(t, sizeof t, "%s: %zu landings, %.2f %% inside the impact area", title, m,
             100.0 * (double)inside / (double)m);
    fprintf(f, "set title ");
    plot_quote(p, t);
    fprintf(f, "\nset xlabel 'longitude (deg)'\nset ylabel 'latitude (deg)'\n"
               "set palette defined (0 '#c6dbef', 1 '#4292c6', 2 '#08306b')\n"
               "set cblabel 'landings in the cell'\nset key outside bottom center horizontal\n"
               "set object 1 rect from %.17g,%.17g to %.17g,%.17g fs empty border lc rgb '#cc3311' lw 2\n",
            lon_min, lat_min, lon_max, lat_max);
    snprintf(t, sizeof t, "impact area (lat %.2f..%.2f, lon %.2f..%.2f)", lat_min, lat_max, lon_min, lon_max);
    fprintf(f, "plot $pts using 1:2:3 with points pt 7 ps 0.5 palette title 'landings (shaded by density)', "
               "ex(t), ey(t) with lines lw 2 lc rgb '#000000' title '3-sigma ellipse', "
               "%.17g, %.17g with points pt 3 ps 2 lw 2 lc rgb '#cc3311' title 'target (%.2f, %.2f)', "
               "1/0, 1/0 with lines lw 2 lc rgb '#cc3311' title ", target_lon, target_lat,
            target_lat, target_lon);
    plot_quote(p, t);
    fputc('\n', f);
    free(cnt);
    return plot_finish(&p, err, errlen);
}
