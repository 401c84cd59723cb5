/* plot.c - see plot.h. */
#include "client/plot.h"

#include "base/err.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

struct plot {
    FILE *f;
    char script[4096];
    char out[4096];
};

const char *plot_gnuplot(void)
{
    const char *g = getenv("TSIMOA_GNUPLOT");
    return g && *g ? g : "gnuplot";
}

void plot_quote(plot_t *p, const char *s)
{
    /* double quotes: a single-quoted string that starts with '' (a text
     * starting with a quote) is an empty string to gnuplot's scanner */
    fputc('"', p->f);
    for (; *s; s++) {
        if (*s == '"' || *s == '\\')
            fputc('\\', p->f);
        if (*s == '\n') {
            fputs("\\n", p->f);
            continue;
        }
        fputc(*s, p->f);
    }
    fputc('"', p->f);
}

static const char *s_ext(const char *path)
{
    const char *dot = strrchr(path, '.');
    const char *slash = strrchr(path, '/');
    return (dot && (!slash || dot > slash)) ? dot + 1 : "";
}

/* Does this gnuplot have the pngcairo terminal? Asked once. */
static int s_has_pngcairo(void)
{
    static int known = -1;
    if (known >= 0)
        return known;
    char cmd[512];
    snprintf(cmd, sizeof cmd, "%s -e 'set terminal pngcairo' </dev/null >/dev/null 2>&1",
             plot_gnuplot());
    known = system(cmd) == 0;
    return known;
}

plot_t *plot_new(const char *path, int width, int height, char *err, size_t errlen)
{
    const char *ext = s_ext(path);
    int png = strcasecmp(ext, "png") == 0, svg = strcasecmp(ext, "svg") == 0;
    int pdf = strcasecmp(ext, "pdf") == 0;
    const char *tmp = getenv("TMPDIR");
    plot_t *p;

    if (!png && !svg && !pdf) {
        ts_err(err, errlen, TS_EINVAL, "cannot tell the format of '%s' (use -o FILE.png, FILE.svg or FILE.pdf)",
               path);
        return NULL;
    }
    if (strlen(path) >= sizeof p->out) {
        ts_err(err, errlen, TS_EINVAL, "output path too long");
        return NULL;
    }
    p = calloc(1, sizeof *p);
    if (!p) {
        ts_err(err, errlen, TS_ENOMEM, "out of memory");
        return NULL;
    }
    snprintf(p->out, sizeof p->out, "%s", path);
    snprintf(p->script, sizeof p->script, "%s/tsimoa-plot.XXXXXX", tmp && *tmp ? tmp : "/tmp");
    int fd = mkstemp(p->script);
    if (fd < 0 || !(p->f = fdopen(fd, "w"))) {
        ts_err(err, errlen, TS_EIO, "cannot make a temporary file in %s: %s (set TMPDIR)",
               tmp && *tmp ? tmp : "/tmp", strerror(errno));
        if (fd >= 0) {
            close(fd);
            unlink(p->script);
        }
        free(p);
        return NULL;
    }
    if (width <= 0 || height <= 0) {
        width = 800;
        height = 600;
    }
    if (png && s_has_pngcairo())
        fprintf(p->f, "set terminal pngcairo size %d,%d noenhanced font 'sans,10'\n", width, height);
    else if (png)
        fprintf(p->f, "set terminal png size %d,%d noenhanced\n", width, height);
    else if (pdf) /* pdfcairo sizes are inches: 100 pixels an inch */
        fprintf(p->f, "set terminal pdfcairo size %.2f,%.2f noenhanced font 'sans,8'\n",
                width / 100.0, height / 100.0);
    else
        fprintf(p->f, "set terminal svg size %d,%d noenhanced font 'sans,10' background '#ffffff'\n",
                width, height);
    fprintf(p->f, "set output ");
    plot_quote(p, path);
    fprintf(p->f, "\nset encoding utf8\nset grid lc rgb '#dddddd'\n");
    return p;
}

FILE *plot_script(plot_t *p) { return p->f; }

void plot_block_begin(plot_t *p, const char *name)
{
    fprintf(p->f, "$%s << EOD\n", name);
}

void plot_block_end(plot_t *p)
{
    fprintf(p->f, "EOD\n");
}

void plot_abort(plot_t **pp)
{
    if (!pp || !*pp)
        return;
    plot_t *p = *pp;
    if (p->f)
        fclose(p->f);
    unlink(p->script);
    free(p);
    *pp = NULL;
}

int plot_finish(plot_t **pp, char *err, size_t errlen)
{
    plot_t *p = *pp;
    int rc = TS_OK;
    struct stat st;

    fprintf(p->f, "unset output\n");
    if (fclose(p->f) != 0) {
        p->f = NULL;
        rc = ts_err(err, errlen, TS_EIO, "cannot write the gnuplot script %s", p->script);
        plot_abort(pp);
        return rc;
    }
    p->f = NULL;
    unlink(p->out); /* so a stale file cannot pass for a new one */
    fflush(NULL);
    pid_t pid = fork();
    if (pid < 0) {
        rc = ts_err(err, errlen, TS_EIO, "fork: %s", strerror(errno));
    } else if (pid == 0) {
        int devnull = open("/dev/null", O_RDONLY);
        if (devnull >= 0)
            dup2(devnull, STDIN_FILENO);
        execlp(plot_gnuplot(), plot_gnuplot(), p->script, (char *)NULL);
        fprintf(stderr, "tsimoa: cannot run %s: %s\n", plot_gnuplot(), strerror(errno));
        _exit(127);
    } else {
        int status;
        while (waitpid(pid, &status, 0) < 0 && errno == EINTR)
            ;
        if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
            rc = ts_err(err, errlen, TS_EIO,
                        "gnuplot is not installed (apt-get install gnuplot-nox, or set "
                        "TSIMOA_GNUPLOT)");
        else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
            rc = ts_err(err, errlen, TS_EIO, "gnuplot failed on %s (its messages are above)",
                        p->out);
        else if (stat(p->out, &st) != 0 || st.st_size == 0)
            rc = ts_err(err, errlen, TS_EIO, "gnuplot wrote nothing to %s", p->out);
    }
    plot_abort(pp);
    return rc;
}

void plot_area_default(plot_area *a)
{
    a->lat_min = 33.4;
    a->lat_max = 33.8;
    a->lon_min = -106.7;
    a->lon_max = -106.55;
    a->target_lat = 33.6;
    a->target_lon = -106.65;
}

/* The view's range over the finite points and the finite bounds. */
static void s_range(const double *x, const double *y, size_t n, const plot_bounds *b,
                    double r[4], size_t *used, size_t *inside)
{
    r[0] = r[2] = INFINITY;
    r[1] = r[3] = -INFINITY;
    *used = *inside = 0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i]) || !isfinite(y[i]))
            continue;
        (*used)++;
        *inside += !(x[i] < b->xmin) && !(x[i] > b->xmax) && !(y[i] < b->ymin) &&
                   !(y[i] > b->ymax);
        r[0] = fmin(r[0], x[i]);
        r[1] = fmax(r[1], x[i]);
        r[2] = fmin(r[2], y[i]);
        r[3] = fmax(r[3], y[i]);
    }
    const double v[6] = { b->xmin, b->xmax, b->tx, b->ymin, b->ymax, b->ty };
    for (int k = 0; k < 3; k++)
        if (isfinite(v[k])) {
            r[0] = fmin(r[0], v[k]);
            r[1] = fmax(r[1], v[k]);
        }
    for (int k = 3; k < 6; k++)
        if (isfinite(v[k])) {
            r[2] = fmin(r[2], v[k]);
            r[3] = fmax(r[3], v[k]);
        }
}

static int s_has_box(const plot_bounds *b)
{
    return isfinite(b->xmin) || isfinite(b->xmax) || isfinite(b->ymin) || isfinite(b->ymax);
}

/* Points y over x, the box of the bounds (open sides run to the edge of
 * the view), the target point (or line, when only one coordinate has a
 * target). */
static int s_xy(const char *path, int width, int height, const char *title, const char *xlabel,
                const char *ylabel, const double *x, const double *y, size_t n,
                const plot_bounds *b, const char *counted, const char *boxtitle,
                const char *tgttitle, const char *tics, char *err, size_t errlen)
{
    double r[4];
    size_t used, inside;
    char t[600];

    s_range(x, y, n, b, r, &used, &inside);
    if (used == 0)
        return ts_err(err, errlen, TS_EINVAL, "no points to draw (every row failed?)");
    plot_t *p = plot_new(path, width, height, err, errlen);
    if (!p)
        return TS_EINVAL;
    FILE *f = plot_script(p);
    double mx = (r[1] - r[0]) * 0.08 + 1e-4 * (fabs(r[0]) + 1e-3),
           my = (r[3] - r[2]) * 0.08 + 1e-4 * (fabs(r[2]) + 1e-3);
    double x0 = r[0] - mx, x1 = r[1] + mx, y0 = r[2] - my, y1 = r[3] + my;
    if (s_has_box(b))
        snprintf(t, sizeof t, "%s: %zu %s, %.2f %% %s", title, used, counted,
                 100.0 * (double)inside / (double)used,
                 strcmp(counted, "landings") == 0 ? "inside the impact area"
                                                   : "meeting the drawn requirements");
    else
        snprintf(t, sizeof t, "%s: %zu %s", title, used, counted);
    fprintf(f, "set title ");
    plot_quote(p, t);
    fprintf(f, "\nset xlabel ");
    plot_quote(p, xlabel);
    fprintf(f, "\nset ylabel ");
    plot_quote(p, ylabel);
    fprintf(f, "\nset xrange [%.17g:%.17g]\nset yrange [%.17g:%.17g]\n", x0, x1, y0, y1);
    if (tics)
        fprintf(f, "set format x '%s'\nset format y '%s'\n", tics, tics);
    fprintf(f, "set key below\n");
    plot_block_begin(p, "pts");
    for (size_t i = 0; i < n; i++)
        if (isfinite(x[i]) && isfinite(y[i]))
            fprintf(f, "%.10g %.10g\n", x[i], y[i]);
    plot_block_end(p);
    fprintf(f, "plot $pts using 1:2 with points pt 7 ps %.2f lc rgb '#1f5fbf' title '%s'",
            used > 2000 ? 0.25 : 0.5, strcmp(counted, "landings") == 0 ? "landing points" : "rows");
    if (s_has_box(b)) {
        double bx0 = isfinite(b->xmin) ? b->xmin : x0, bx1 = isfinite(b->xmax) ? b->xmax : x1;
        double by0 = isfinite(b->ymin) ? b->ymin : y0, by1 = isfinite(b->ymax) ? b->ymax : y1;
        fprintf(f, ", \\\n     '-' using 1:2 with lines lw 2 lc rgb '#cc0000' title ");
        plot_quote(p, boxtitle);
        if (isfinite(b->tx) || isfinite(b->ty)) {
            fprintf(f, ", \\\n     '-' using 1:2 with %s lw 2 lc rgb '#000000' title ",
                    isfinite(b->tx) && isfinite(b->ty) ? "points pt 3 ps 3" : "lines dt 2");
            plot_quote(p, tgttitle);
        }
        /* inline data ('-') follows the plot command: the box's, then the target's */
        fprintf(f, "\n%.17g %.17g\n%.17g %.17g\n%.17g %.17g\n%.17g %.17g\n%.17g %.17g\ne\n", bx0,
                by0, bx1, by0, bx1, by1, bx0, by1, bx0, by0);
    } else if (isfinite(b->tx) || isfinite(b->ty)) {
        fprintf(f, ", \\\n     '-' using 1:2 with %s lw 2 lc rgb '#000000' title ",
                isfinite(b->tx) && isfinite(b->ty) ? "points pt 3 ps 3" : "lines dt 2");
        plot_quote(p, tgttitle);
        fprintf(f, "\n");
    } else {
        fprintf(f, "\n");
    }
    if (isfinite(b->tx) && isfinite(b->ty))
        fprintf(f, "%.17g %.17g\ne\n", b->tx, b->ty);
    else if (isfinite(b->tx))
        fprintf(f, "%.17g %.17g\n%.17g %.17g\ne\n", b->tx, y0, b->tx, y1);
    else if (isfinite(b->ty))
        fprintf(f, "%.17g %.17g\n%.17g %.17g\ne\n", x0, b->ty, x1, b->ty);
    return plot_finish(&p, err, errlen);
}

int plot_footprint(const char *path, const char *title, const double *lat, const double *lon,
                   size_t n, const plot_area *area, char *err, size_t errlen)
{
    plot_bounds b = { area->lon_min, area->lon_max, area->lat_min, area->lat_max,
                      area->target_lon, area->target_lat };
    char box[160], tgt[96];
    snprintf(box, sizeof box, "impact area (lat %.2f..%.2f, lon %.2f..%.2f)", area->lat_min,
             area->lat_max, area->lon_min, area->lon_max);
    snprintf(tgt, sizeof tgt, "target (%.2f, %.2f)", area->target_lat, area->target_lon);
    return s_xy(path, 800, 700, title, "longitude (deg)", "latitude (deg)", lon, lat, n, &b,
                "landings", box, tgt, "%.2f", err, errlen);
}

int plot_scatter(const char *path, const char *title, const char *xlabel, const char *ylabel,
                 const double *x, const double *y, size_t n, const plot_bounds *b, char *err,
                 size_t errlen)
{
    char box[300] = "requirements", tgt[200] = "target";
    size_t len = 0;
    const char *names[2] = { xlabel, ylabel };
    const double lo[2] = { b->xmin, b->ymin }, hi[2] = { b->xmax, b->ymax };
    const double tv[2] = { b->tx, b->ty };
    /* --scatter y y: both axes are the one output, so its bound and target
     * are named once */
    const int naxes = strcmp(xlabel, ylabel) == 0 ? 1 : 2;
    for (int k = 0; k < naxes; k++) {
        if (!isfinite(lo[k]) && !isfinite(hi[k]))
            continue;
        len += (size_t)snprintf(box + len, sizeof box - len, "%s", len ? ", " : "requirements: ");
        if (len >= sizeof box)
            break;
        if (isfinite(lo[k]) && isfinite(hi[k]))
            len += (size_t)snprintf(box + len, sizeof box - len, "%.6g <= %s <= %.6g", lo[k],
                                    names[k], hi[k]);
        else if (isfinite(lo[k]))
            len += (size_t)snprintf(box + len, sizeof box - len, "%s >= %.6g", names[k], lo[k]);
        else
            len += (size_t)snprintf(box + len, sizeof box - len, "%s <= %.6g", names[k], hi[k]);
        if (len >= sizeof box)
            break;
    }
    len = 0;
    for (int k = 0; k < naxes; k++)
        if (isfinite(tv[k]) && len < sizeof tgt)
            len += (size_t)snprintf(tgt + len, sizeof tgt - len, "%s%s = %.6g",
                                    len ? ", " : "target: ", names[k], tv[k]);
    return s_xy(path, 800, 700, title, xlabel, ylabel, x, y, n, b, "rows", box, tgt, NULL, err,
                errlen);
}

int plot_histogram(const char *path, const char *title, const char *xlabel, const double *x,
                   size_t n, int bins, char *err, size_t errlen)
{
    size_t used = 0;
    double lo = INFINITY, hi = -INFINITY, sum = 0;
    char t[512];

    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i]))
            continue;
        used++;
        sum += x[i];
        lo = fmin(lo, x[i]);
        hi = fmax(hi, x[i]);
    }
    if (used == 0)
        return ts_err(err, errlen, TS_EINVAL, "no values of %s to draw", xlabel);
    if (bins <= 0)
        bins = (int)ceil(log2((double)used)) + 1;
    if (bins > 1000)
        bins = 1000;
    if (hi <= lo) {
        double d = fabs(lo) * 1e-6 + 1e-9;
        lo -= d;
        hi += d;
        bins = 1;
    }
    size_t *count = calloc((size_t)bins, sizeof *count);
    if (!count)
        return ts_err(err, errlen, TS_ENOMEM, "out of memory");
    double w = (hi - lo) / bins;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i]))
            continue;
        int b = (int)((x[i] - lo) / w);
        if (b >= bins)
            b = bins - 1;
        if (b < 0)
            b = 0;
        count[b]++;
    }
    size_t cmax = 0;
    for (int b = 0; b < bins; b++)
        if (count[b] > cmax)
            cmax = count[b];
    double mean = sum / (double)used, ss = 0;
    for (size_t i = 0; i < n; i++)
        if (isfinite(x[i]))
            ss += (x[i] - mean) * (x[i] - mean);
    double sd = used > 1 ? sqrt(ss / (double)(used - 1)) : 0;
    plot_t *p = plot_new(path, 800, 600, err, errlen);
    if (!p) {
        free(count);
        return TS_EINVAL;
    }
    FILE *f = plot_script(p);
    snprintf(t, sizeof t, "%s: n = %zu, mean %.6g, sigma %.4g", title, used, mean, sd);
    fprintf(f, "set title ");
    plot_quote(p, t);
    fprintf(f, "\nset xlabel ");
    plot_quote(p, xlabel);
    fprintf(f, "\nset ylabel 'count'\nset style fill solid 0.6 border lc rgb '#333333'\n"
               "set boxwidth %.17g absolute\nset yrange [0:%g]\nset key top right box opaque\n",
            w, ceil((double)cmax * 1.15) + 1);
    fprintf(f, "set arrow 1 from %.17g, graph 0 to %.17g, graph 1 nohead front lw 2 dt 2 lc rgb '#cc0000'\n",
            mean, mean);
    plot_block_begin(p, "h");
    for (int b = 0; b < bins; b++)
        fprintf(f, "%.17g %zu\n", lo + (b + 0.5) * w, count[b]);
    plot_block_end(p);
    fprintf(f, "plot $h using 1:2 with boxes lc rgb '#1f5fbf' title '%d bins', "
               "NaN with lines lw 2 dt 2 lc rgb '#cc0000' title 'mean'\n", bins);
    free(count);
    return plot_finish(&p, err, errlen);
}

/* Write one panel's data block and plot command. */
static void s_effects_panel(plot_t *p, FILE *f, const plot_effects_panel *pn, size_t k, size_t maxl)
{
    char name[16];
    snprintf(name, sizeof name, "me%zu", k);
    plot_block_begin(p, name);
    for (size_t a = 0; a < pn->nf; a++) {
        const plot_factor *x = &pn->fac[a];
        for (size_t l = 0; l < x->nlevels; l++) {
            double pos = (double)(a * (maxl + 1) + l + 1);
            /* a data-file string: double quotes, none inside */
            if (isfinite(x->mean[l]))
                fprintf(f, "%g %.17g", pos, x->mean[l]);
            else
                fprintf(f, "%g NaN", pos);
            if (x->coded)
                fprintf(f, " \"%s %zu: %.6g\"\n", x->name, l + 1, x->level[l]);
            else
                fprintf(f, " \"%s=%.6g\"\n", x->name, x->level[l]);
        }
        fprintf(f, "\n");
    }
    plot_block_end(p);
    fprintf(f, "set ylabel ");
    plot_quote(p, pn->ylabel);
    fprintf(f, "\nplot $%s using 1:2:xtic(3) with linespoints pt 7 lw 2 lc rgb '#1f5fbf' title 'level mean', \\\n"
               "     %.17g with lines dt 2 lw 1 lc rgb '#cc0000' title 'grand mean %.6g'\n",
            name, pn->grand, pn->grand);
}

int plot_main_effects_panels(const char *path, const char *title, const plot_effects_panel *pn,
                             size_t np, char *err, size_t errlen)
{
    size_t nf = 0, maxl = 0;
    for (size_t k = 0; k < np; k++) {
        if (pn[k].nf > nf)
            nf = pn[k].nf;
        for (size_t a = 0; a < pn[k].nf; a++)
            if (pn[k].fac[a].nlevels > maxl)
                maxl = pn[k].fac[a].nlevels;
    }
    if (np == 0 || nf == 0)
        return ts_err(err, errlen, TS_EINVAL,
                      "no factors to draw (main effects need a study whose inputs take a few "
                      "levels, such as an orthogonal array)");
    if (np > 16)
        return ts_err(err, errlen, TS_EINVAL, "at most 16 panels of main effects (got %zu)", np);
    int width = 160 + 110 * (int)nf;
    if (width < 700)
        width = 700;
    if (width > 3000)
        width = 3000;
    plot_t *p = plot_new(path, width, 500 + 320 * ((int)np - 1), err, errlen);
    if (!p)
        return TS_EINVAL;
    FILE *f = plot_script(p);
    fprintf(f, "set key below\nset xtics rotate by -45 font ',8'\nset bmargin 8\n"
               "set xrange [0:%g]\n", (double)(nf * (maxl + 1)));
    if (np > 1) {
        fprintf(f, "set multiplot layout %zu,1 title ", np);
        plot_quote(p, title);
        fprintf(f, "\n");
    } else {
        fprintf(f, "set title ");
        plot_quote(p, title);
        fprintf(f, "\n");
    }
    for (size_t k = 0; k < np; k++)
        s_effects_panel(p, f, &pn[k], k, maxl);
    if (np > 1)
        fprintf(f, "unset multiplot\n");
    return plot_finish(&p, err, errlen);
}

int plot_main_effects(const char *path, const char *title, const char *response,
                      const plot_factor *fac, size_t nf, double grand_mean, char *err,
                      size_t errlen)
{
    char t[512];
    plot_effects_panel pn = { response, fac, nf, grand_mean };
    snprintf(t, sizeof t, "%s: main effects on %s (level means)", title, response);
    return plot_main_effects_panels(path, t, &pn, 1, err, errlen);
}

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int plot_level_means(const double *x, size_t xs, const double *y, size_t ys, size_t n,
                     size_t maxlev, double *levels, double *means)
{
    size_t nl = 0;
    for (size_t i = 0; i < n; i++) {
        double v = x[i * xs];
        if (!isfinite(v))
            return 0;
        size_t j = 0;
        while (j < nl && levels[j] != v)
            j++;
        if (j == nl) {
            if (nl == maxlev)
                return -1;
            levels[nl++] = v;
        }
    }
    if (nl < 2)
        return 0;
    qsort(levels, nl, sizeof *levels, s_cmp);
    for (size_t j = 0; j < nl; j++) {
        double s = 0;
        size_t c = 0;
        for (size_t i = 0; i < n; i++)
            if (x[i * xs] == levels[j] && isfinite(y[i * ys])) {
                s += y[i * ys];
                c++;
            }
        means[j] = c ? s / (double)c : NAN;
    }
    return (int)nl;
}
