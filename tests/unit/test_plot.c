/* test_plot.c - client/plot.h: level means, and footprint, histogram and
 * main-effects figures that gnuplot really writes (PNG and SVG). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "client/plot.h"
#include "client/plot_effects.h"
#include "base/err.h"
#include "model/flight.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char s_dir[256];

static int s_setup(void **state)
{
    (void)state;
    snprintf(s_dir, sizeof s_dir, "%s/tsimoa-test-plot.XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    return mkdtemp(s_dir) ? 0 : -1;
}

static int s_teardown(void **state)
{
    (void)state;
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", s_dir);
    if (getenv("TSIMOA_KEEP")) return 0;
    return system(cmd) == 0 ? 0 : -1;
}

static long s_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

static int s_starts_with(const char *path, const char *magic, size_t n)
{
    char buf[64];
    FILE *f = fopen(path, "rb");
    if (!f)
        return 0;
    size_t got = fread(buf, 1, n, f);
    fclose(f);
    return got == n && memcmp(buf, magic, n) == 0;
}

/* 27 flights at three masses and three densities (an L9-like grid, thrice). */
static void s_flights(double *lat, double *lon, double *mass, double *dens, size_t n)
{
    const model_t *m = &flight_model;
    double *in = malloc(n * m->nparams * sizeof *in);
    double *out = malloc(n * m->noutputs * sizeof *out);
    int *st = malloc(n * sizeof *st);
    assert_non_null(in);
    assert_non_null(out);
    assert_non_null(st);
    for (size_t i = 0; i < n; i++) {
        double *x = in + i * m->nparams;
        model_defaults(m, x);
        x[FL_MASS] = mass[i] = 1460.0 + 100.0 * (double)(i % 3);
        x[FL_DENSITY] = dens[i] = 1.2 * (1.0 + 0.05 * ((double)((i / 3) % 3) - 1.0));
        x[FL_FLIGHT_PATH] += 0.01 * ((double)(i % 7) - 3.0);
    }
    model_run_batch(m, n, in, out, st);
    for (size_t i = 0; i < n; i++) {
        lat[i] = out[i * m->noutputs + FL_OUT_LATITUDE];
        lon[i] = out[i * m->noutputs + FL_OUT_LONGITUDE];
    }
    free(in);
    free(out);
    free(st);
}

static void level_means_should_group_rows_by_distinct_value(void **state)
{
    (void)state;
    double x[] = { 3, 1, 2, 1, 3, 2 };
    double y[] = { 30, 10, 20, 12, 34, 22 };
    double lev[9], mean[9];
    assert_int_equal(plot_level_means(x, 1, y, 1, 6, 9, lev, mean), 3);
    assert_true(lev[0] == 1 && lev[1] == 2 && lev[2] == 3);
    assert_true(fabs(mean[0] - 11) < 1e-12 && fabs(mean[1] - 21) < 1e-12 &&
                fabs(mean[2] - 32) < 1e-12);
}

static void level_means_should_refuse_continuous_and_constant_columns(void **state)
{
    (void)state;
    double x[12], y[12], lev[4], mean[4];
    for (int i = 0; i < 12; i++) {
        x[i] = i * 0.1;
        y[i] = i;
    }
    assert_int_equal(plot_level_means(x, 1, y, 1, 12, 4, lev, mean), -1);
    for (int i = 0; i < 12; i++)
        x[i] = 5;
    assert_int_equal(plot_level_means(x, 1, y, 1, 12, 4, lev, mean), 0);
    x[3] = NAN;
    assert_int_equal(plot_level_means(x, 1, y, 1, 12, 4, lev, mean), 0);
}

static void footprint_should_write_a_png_and_an_svg(void **state)
{
    (void)state;
    enum { N = 27 };
    double lat[N], lon[N], mass[N], dens[N];
    char png[300], svg[300], err[TS_ERRLEN];
    plot_area a;
    s_flights(lat, lon, mass, dens, N);
    plot_area_default(&a);
    snprintf(png, sizeof png, "%s/fp.png", s_dir);
    snprintf(svg, sizeof svg, "%s/fp.svg", s_dir);
    assert_int_equal(plot_footprint(png, "test", lat, lon, N, &a, err, sizeof err), TS_OK);
    assert_true(s_size(png) > 1000);
    assert_true(s_starts_with(png, "\x89PNG", 4));
    assert_int_equal(plot_footprint(svg, "test", lat, lon, N, &a, err, sizeof err), TS_OK);
    assert_true(s_size(svg) > 1000);
    assert_true(s_starts_with(svg, "<?xml", 5));
}

static void histogram_and_main_effects_should_write_files(void **state)
{
    (void)state;
    enum { N = 27 };
    double lat[N], lon[N], mass[N], dens[N];
    double lev[2][9], mean[2][9];
    char path[300], err[TS_ERRLEN];
    s_flights(lat, lon, mass, dens, N);
    snprintf(path, sizeof path, "%s/h.png", s_dir);
    assert_int_equal(plot_histogram(path, "test", "latitude (deg)", lat, N, 0, err, sizeof err),
                     TS_OK);
    assert_true(s_size(path) > 1000);
    plot_factor f[2] = {
        { "mass", (size_t)plot_level_means(mass, 1, lat, 1, N, 9, lev[0], mean[0]), lev[0], mean[0], 0 },
        { "density", (size_t)plot_level_means(dens, 1, lat, 1, N, 9, lev[1], mean[1]), lev[1], mean[1], 0 },
    };
    assert_int_equal((int)f[0].nlevels, 3);
    assert_int_equal((int)f[1].nlevels, 3);
    /* the model: heavier lands farther downrange (lower latitude) */
    assert_true(mean[0][0] > mean[0][2]);
    snprintf(path, sizeof path, "%s/me.png", s_dir);
    assert_int_equal(plot_main_effects(path, "test", "latitude", f, 2, 33.6, err, sizeof err),
                     TS_OK);
    assert_true(s_size(path) > 1000);
}

/* PNG width x height from the IHDR chunk, or 0 x 0 */
static void s_png_size(const char *path, unsigned *w, unsigned *h)
{
    unsigned char b[24] = { 0 };
    FILE *f = fopen(path, "rb");
    *w = *h = 0;
    if (!f)
        return;
    if (fread(b, 1, 24, f) == 24 && memcmp(b, "\x89PNG", 4) == 0) {
        *w = (unsigned)b[16] << 24 | (unsigned)b[17] << 16 | (unsigned)b[18] << 8 | b[19];
        *h = (unsigned)b[20] << 24 | (unsigned)b[21] << 16 | (unsigned)b[22] << 8 | b[23];
    }
    fclose(f);
}

static char *s_slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    long n;
    char *t;
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    rewind(f);
    t = malloc((size_t)n + 1);
    assert_non_null(t);
    assert_int_equal(fread(t, 1, (size_t)n, f), (size_t)n);
    t[n] = 0;
    fclose(f);
    return t;
}

/* A robust report's section (two control factors, flight_path's levels
 * in descending order as Sec. 4.4 gives them, the mean, sigma and one SN
 * ratio): one panel per characteristic, tics "code: value" in the study's
 * order, a PNG of 700 x (500 + 2 x 320) and the same as SVG and PDF. */
static void robust_main_effects_have_a_panel_per_characteristic(void **state)
{
    (void)state;
    static const char *rep =
        "{\"sections\":[{\"kind\":\"robust\",\"response\":\"latitude\",\"factors\":[\"mass\",\"flight_path\"],"
        "\"factor_levels\":[[1460,1560,1660],[-5.78,-5.88,-5.98]],\"tables\":["
        "{\"characteristic\":\"mean\",\"available\":true,\"grand\":33.58,\"factors\":["
        "{\"name\":\"mass\",\"level_means\":[33.69,33.57,33.47]},{\"name\":\"flight_path\",\"level_means\":[33.28,33.59,33.87]}]},"
        "{\"characteristic\":\"sd\",\"available\":true,\"grand\":0.22,\"factors\":["
        "{\"name\":\"mass\",\"level_means\":[0.21,0.22,0.23]},{\"name\":\"flight_path\",\"level_means\":[0.25,0.22,0.19]}]},"
        "{\"characteristic\":\"SN(ntb 33.7)\",\"available\":true,\"grand\":10.5,\"factors\":["
        "{\"name\":\"mass\",\"level_means\":[12.1,10.2,9.2]},{\"name\":\"flight_path\",\"level_means\":[6.5,10.8,14.2]}]},"
        "{\"characteristic\":\"SN(ntb 33.5)\",\"available\":false,\"why\":\"unbounded\"}]}]}";
    cJSON *t = cJSON_Parse(rep);
    char path[300], err[TS_ERRLEN], *svg;
    unsigned w, h;
    int found = 0;
    assert_non_null(t);
    snprintf(path, sizeof path, "%s/rme.png", s_dir);
    assert_int_equal(plot_effects_robust(t, "latitude", path, "test", &found, err, sizeof err), TS_OK);
    assert_true(found);
    s_png_size(path, &w, &h);
    assert_int_equal(w, 700);
    assert_int_equal(h, 500 + 2 * 320);
    snprintf(path, sizeof path, "%s/rme.svg", s_dir);
    assert_int_equal(plot_effects_robust(t, "latitude", path, "test", &found, err, sizeof err), TS_OK);
    svg = s_slurp(path);
    assert_non_null(strstr(svg, "mean of latitude"));
    assert_non_null(strstr(svg, "sigma of latitude"));
    assert_non_null(strstr(svg, "SN(ntb 33.7) of latitude (dB)"));
    assert_null(strstr(svg, "SN(ntb 33.5)"));           /* unavailable: no panel */
    assert_non_null(strstr(svg, "flight_path 1: -5.78")); /* code order, not value order */
    assert_non_null(strstr(svg, "flight_path 3: -5.98"));
    assert_true(strstr(svg, "mass 1: 1460") < strstr(svg, "flight_path 1: -5.78"));
    free(svg);
    snprintf(path, sizeof path, "%s/rme.pdf", s_dir);
    assert_int_equal(plot_effects_robust(t, "latitude", path, "test", &found, err, sizeof err), TS_OK);
    assert_true(s_starts_with(path, "%PDF", 4));
    /* another response: no robust section, nothing drawn */
    assert_int_equal(plot_effects_robust(t, "longitude", path, "test", &found, err, sizeof err), TS_OK);
    assert_false(found);
    cJSON_Delete(t);
}

/* An array study's factors from its ANOVA's "level_values", in the study's
 * order (velocity before mass, unlike the rows' inputs), level means
 * by code from the rows. */
static void design_factors_come_in_study_order_with_codes(void **state)
{
    (void)state;
    static const char *rep =
        "{\"sections\":[{\"kind\":\"stats\"},{\"kind\":\"anova\",\"response\":\"y\",\"factors\":["
        "{\"name\":\"velocity\",\"level_values\":[3,1]},{\"name\":\"mass\",\"level_values\":[10,20]},"
        "{\"name\":\"velocity x mass\",\"interaction\":true}]}]}";
    char *in_names[3] = { "mass", "other", "velocity" }, *out_names[1] = { "y" };
    double in[4 * 3] = { 10, 0, 3, 10, 0, 1, 20, 0, 3, 20, 0, 1 }, y[4] = { 1, 2, 5, NAN };
    proto_rows r = { 0 };
    plot_factor fac[3];
    double lev[3 * 9], mean[3 * 9];
    cJSON *t = cJSON_Parse(rep);
    r.n = 4;
    r.nin = 3;
    r.in_names = in_names;
    r.in = in;
    r.nout = 1;
    r.out_names = out_names;
    assert_int_equal(plot_effects_design(t, &r, y, fac, lev, mean, 3, 9), 2);
    assert_string_equal(fac[0].name, "velocity");
    assert_true(fac[0].coded && fac[0].nlevels == 2);
    assert_true(fac[0].level[0] == 3 && fac[0].level[1] == 1);
    assert_true(fac[0].mean[0] == 3 && fac[0].mean[1] == 2);   /* (1 + 5) / 2, then 2 */
    assert_string_equal(fac[1].name, "mass");
    assert_true(fac[1].mean[0] == 1.5 && fac[1].mean[1] == 5); /* the NaN row left out */
    /* one factor's levels in code order, and the code of a value read back
     * from 15 printed digits */
    assert_int_equal(plot_effects_levels(t, "velocity", lev, 9), 2);
    assert_true(lev[0] == 3 && lev[1] == 1);
    assert_int_equal(plot_effects_levels(t, "other", lev, 9), 0);
    assert_int_equal(plot_effects_levels(t, "velocity", lev, 1), 0);
    {
        const double l3[3] = { 1.0530306154330094, 1.2, 1.3469693845669906 };
        assert_int_equal(plot_effects_code(l3, 3, 1.05303061543301), 0);
        assert_int_equal(plot_effects_code(l3, 3, 1.3469693845669906), 2);
        assert_int_equal(plot_effects_code(l3, 3, 1.25), 3); /* none */
    }
    cJSON_Delete(t);
    /* no ANOVA with levels: none */
    t = cJSON_Parse("{\"sections\":[{\"kind\":\"anova\",\"factors\":[{\"name\":\"mass\"}]}]}");
    assert_int_equal(plot_effects_design(t, &r, y, fac, lev, mean, 3, 9), 0);
    cJSON_Delete(t);
}

static void plot_should_refuse_unknown_formats_and_empty_data(void **state)
{
    (void)state;
    char err[TS_ERRLEN], path[300];
    double nan = NAN;
    plot_area a;
    plot_area_default(&a);
    snprintf(path, sizeof path, "%s/x.jpg", s_dir);
    assert_null(plot_new(path, 0, 0, err, sizeof err));
    assert_non_null(strstr(err, ".png"));
    snprintf(path, sizeof path, "%s/x.png", s_dir);
    assert_int_equal(plot_footprint(path, "t", &nan, &nan, 1, &a, err, sizeof err), TS_EINVAL);
    assert_int_equal(plot_main_effects(path, "t", "y", NULL, 0, 0, err, sizeof err), TS_EINVAL);
}

static void plot_should_report_a_missing_gnuplot(void **state)
{
    (void)state;
    char err[TS_ERRLEN], path[300];
    double x[3] = { 1, 2, 3 };
    snprintf(path, sizeof path, "%s/g.png", s_dir);
    setenv("TSIMOA_GNUPLOT", "/nonexistent/gnuplot", 1);
    int rc = plot_histogram(path, "t", "x", x, 3, 0, err, sizeof err);
    unsetenv("TSIMOA_GNUPLOT");
    assert_int_equal(rc, TS_EIO);
    assert_non_null(strstr(err, "gnuplot"));
}

/* --scatter y y: both axes are the one output, so the legend names its
 * requirement and target once, not "2 <= y <= 7.5, 2 <= y <= 7.5". The
 * script gnuplot is given is copied out by a wrapper. */
static void scatter_of_an_output_against_itself_names_its_bound_once(void **state)
{
    (void)state;
    char err[TS_ERRLEN], path[300], wrap[300], gp[300];
    double x[3] = { 1, 4, 8 };
    snprintf(path, sizeof path, "%s/yy.png", s_dir);
    snprintf(wrap, sizeof wrap, "%s/gp-copy", s_dir);
    snprintf(gp, sizeof gp, "%s/yy.gp", s_dir);
    FILE *w = fopen(wrap, "w");
    assert_non_null(w);
    fprintf(w, "#!/bin/sh\nfor a; do last=$a; done\n[ -f \"$last\" ] && cp \"$last\" '%s'\n"
               "exec gnuplot \"$@\"\n", gp);
    fclose(w);
    assert_int_equal(chmod(wrap, 0755), 0);
    plot_bounds b = { 2, 7.5, 2, 7.5, 5, 5 };
    setenv("TSIMOA_GNUPLOT", wrap, 1);
    int rc = plot_scatter(path, "t", "y", "y", x, x, 3, &b, err, sizeof err);
    unsetenv("TSIMOA_GNUPLOT");
    assert_int_equal(rc, TS_OK);
    FILE *f = fopen(gp, "r");
    assert_non_null(f);
    char text[8192];
    size_t got = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[got] = 0;
    assert_non_null(strstr(text, "requirements: 2 <= y <= 7.5"));
    assert_null(strstr(text, "7.5, 2 <= y"));
    assert_non_null(strstr(text, "target: y = 5"));
    assert_null(strstr(text, "y = 5, y = 5"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(level_means_should_group_rows_by_distinct_value),
        cmocka_unit_test(level_means_should_refuse_continuous_and_constant_columns),
        cmocka_unit_test(footprint_should_write_a_png_and_an_svg),
        cmocka_unit_test(histogram_and_main_effects_should_write_files),
        cmocka_unit_test(robust_main_effects_have_a_panel_per_characteristic),
        cmocka_unit_test(design_factors_come_in_study_order_with_codes),
        cmocka_unit_test(plot_should_refuse_unknown_formats_and_empty_data),
        cmocka_unit_test(plot_should_report_a_missing_gnuplot),
        cmocka_unit_test(scatter_of_an_output_against_itself_names_its_bound_once),
    };
    return cmocka_run_group_tests(tests, s_setup, s_teardown);
}
