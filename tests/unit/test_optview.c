/* test_optview.c - the JSON form of answers (core/optjson.h) and how it is
 * shown (client/optview.h): the Table 5.3 layout with the scenario 3
 * violation flagged, an unresolved goal named with its fix, the history, contour and convergence script bodies,
 * and refusals. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include "client/optview.h"
#include "client/plot.h"
#include "base/err.h"
#include "core/optjson.h"
#include "core/optspec.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static optspec_t *s_load(const char *path)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    char *buf = malloc(1 << 20);
    size_t len = fread(buf, 1, (1 << 20) - 1, f);
    fclose(f);
    optspec_t *s;
    assert_int_equal(optspec_parse(buf, len, &s, NULL, 0), 0);
    free(buf);
    return s;
}

static cJSON *s_answer(const char *path)
{
    optspec_t *s = s_load(path);
    cdsp_result *r;
    assert_int_equal(cdsp_solve(optspec_cdsp(s), optspec_eval, s, &r, NULL, 0), 0);
    cJSON *t = optjson_cdsp(s, r, optspec_name(s));
    assert_non_null(t);
    cdsp_result_destroy(&r);
    optspec_destroy(&s);
    return t;
}

static int s_count(const char *text, const char *what)
{
    int n = 0;
    for (const char *p = text; (p = strstr(p, what)); p += strlen(what)) n++;
    return n;
}

static void table_should_show_goals_constraints_and_the_violation(void **state)
{
    (void)state;
    cJSON *a[2] = { s_answer("conf/studies/cdsp-scenario1-start1.json"),
                    s_answer("conf/studies/cdsp-scenario3-start1.json") };
    const char *lab[2] = { "Scenario 1", "Scenario 3" };
    char *text;
    size_t len;
    FILE *f = open_memstream(&text, &len);
    assert_int_equal(optview_table(f, 2, (const cJSON *const *)a, lab), 0);
    fclose(f);
    assert_non_null(strstr(text, "Scenario 3"));
    assert_non_null(strstr(text, "9800.0"));
    assert_non_null(strstr(text, "goal sigma (0/1)"));
    assert_non_null(strstr(text, "1.0854*"));            /* 151.96 / 140 */
    assert_non_null(strstr(text, "* constraint violated"));
    assert_non_null(strstr(text, "goals at priority 1"));
    assert_null(strstr(text, "Warning"));                 /* ordinary runs */
    free(text);
    {
        /* a variable on a small range keeps its digits: mass on 0..0.001
         * at 0.00042 is 0.00042, not 0.000 */
        cJSON *v;
        cJSON_ArrayForEach(v, cJSON_GetObjectItem((cJSON *)optjson_item(a[0], "cdsp"), "variables"))
            if (strcmp(cJSON_GetObjectItem(v, "name")->valuestring, "mass") == 0) {
                cJSON_SetNumberValue(cJSON_GetObjectItem(v, "lo"), 0);
                cJSON_SetNumberValue(cJSON_GetObjectItem(v, "hi"), 0.001);
                cJSON_SetNumberValue(cJSON_GetObjectItem(v, "value"), 0.00042);
            }
        f = open_memstream(&text, &len);
        assert_int_equal(optview_table(f, 1, (const cJSON *const *)a, lab), 0);
        fclose(f);
        assert_non_null(strstr(text, " 0.00042\n"));
        assert_non_null(strstr(text, " -5.875\n"));        /* flight_path as before */
        assert_non_null(strstr(text, " 9800.0\n"));        /* velocity as before */
        free(text);
        cJSON_Delete(a[0]);
        a[0] = s_answer("conf/studies/cdsp-scenario1-start1.json");
    }
    f = open_memstream(&text, &len);
    assert_int_equal(optview_render(f, a[0]), 0);
    fclose(f);
    assert_non_null(strstr(text, "Iteration history"));
    assert_int_equal(s_count(text, " yes "), 4);          /* start + 3 accepted */
    /* the start point was found with no trust box: its box is "-", not 0 */
    {
        const char *h = strstr(text, "violation      box\n");
        assert_non_null(h);
        const char *row0 = strchr(h, '\n') + 1, *end = strchr(row0, '\n');
        assert_non_null(end);
        assert_memory_equal(end - 10, "0        -", 10);
    }
    free(text);
    /* A monitored constraint is labelled so. */
    f = open_memstream(&text, &len);
    const cJSON *one[1] = { a[1] };
    assert_int_equal(optview_table(f, 1, one, lab + 1), 0);
    fclose(f);
    assert_non_null(strstr(text, "(monitored)"));
    free(text);
    cJSON_Delete(a[0]);
    cJSON_Delete(a[1]);
}

/* A goal the solver flagged unresolved (cdsp.h; test_cdsp makes one) is
 * named in the tables with the fix, a scale of about the response. */
static void unresolved_goal_should_be_named_with_the_fix(void **state)
{
    (void)state;
    optspec_t *s = s_load("conf/studies/cdsp-scenario1-start1.json");
    const cdsp_problem *p = optspec_cdsp(s);
    cdsp_result *r;
    assert_int_equal(cdsp_solve(p, optspec_eval, s, &r, NULL, 0), 0);
    r->unresolved[0] = 1;
    cJSON *t = optjson_cdsp(s, r, optspec_name(s));
    assert_non_null(t);
    const cJSON *a[1] = { t };
    char *text, want[256];
    size_t len;
    FILE *f = open_memstream(&text, &len);
    assert_int_equal(optview_table(f, 1, a, NULL), 0);
    fclose(f);
    snprintf(want, sizeof want, "Warning: goal %s: its deviation", p->goals[0].name);
    assert_non_null(strstr(text, want));
    assert_non_null(strstr(text, "give the goal a scale of about the response's size"));
    assert_int_equal(s_count(text, "Warning"), 1);
    free(text);
    cJSON_Delete(t);
    cdsp_result_destroy(&r);
    optspec_destroy(&s);
}

static void contour_body_should_hold_the_grid_in_scan_lines(void **state)
{
    (void)state;
    optspec_t *s = s_load("conf/studies/explore-velocity-flightpath.json");
    const explore_plan *p = optspec_explore(s);
    size_t n = explore_count(p), m = optspec_outer(s)->nresp;
    double *x = malloc(n * 2 * sizeof *x), *r = malloc(n * m * sizeof *r);
    assert_int_equal(explore_run(p, m, optspec_eval, s, x, r, NULL, 0), 0);
    cJSON *t = optjson_explore(s, n, x, r, "fig53");
    char *text, err[TS_ERRLEN];
    size_t len;
    FILE *f = open_memstream(&text, &len);
    assert_int_equal(optview_contour_gnuplot(f, t, "sigma_latitude", "velocity", "flight_path", NULL, err,
                                             sizeof err), 0);
    fclose(f);
    assert_int_equal(s_count(text, "\n\n"), 20);          /* one block per velocity */
    assert_non_null(strstr(text, "pm3d"));
    assert_non_null(strstr(text, "9800 -6.2 "));
    free(text);
    f = open_memstream(&text, &len);
    assert_int_equal(optview_contour_gnuplot(f, t, "sigma", "velocity", "flight_path", NULL, err, sizeof err),
                     TS_EINVAL);
    assert_non_null(strstr(err, "sigma_latitude"));
    assert_int_equal(optview_contour_gnuplot(f, t, "sigma_latitude", "velocity", "velocity", NULL, err,
                                             sizeof err), TS_EINVAL);
    assert_int_equal(optview_render(f, t), 0);
    fclose(f);
    assert_non_null(strstr(text, "200 points"));
    assert_null(strstr(text, "lack a response"));
    free(text);
    cJSON_Delete(t);
    /* points whose rows all failed: "-" with a note, never "nan"; no contour
     * of a response no point has */
    for (size_t k = 0; k < n * m; k++)
        if (k % m == 0 || k < 2 * m)
            r[k] = NAN;
    t = optjson_explore(s, n, x, r, "fig53");
    f = open_memstream(&text, &len);
    assert_int_equal(optview_render(f, t), 0);
    fclose(f);
    assert_null(strstr(text, "nan"));
    assert_non_null(strstr(text, "Note: 200 of 200 points lack a response"));
    free(text);
    f = open_memstream(&text, &len);
    assert_int_equal(optview_contour_gnuplot(f, t, "mean_latitude", "velocity", "flight_path", NULL, err,
                                             sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "no point of the exploration has a value of mean_latitude"));
    assert_int_equal(optview_contour_gnuplot(f, t, "sigma_latitude", "velocity", "flight_path", NULL, err,
                                             sizeof err), 0);
    fclose(f);
    free(text);
    cJSON_Delete(t);
    /* a point whose outputs were all on an SN target has an unbounded SN
     * (infinite): "-" with that reason, not "its rows failed"; a failed
     * point keeps its own note */
    for (size_t k = 0; k < n * m; k++)
        r[k] = 1;
    r[0] = INFINITY;
    r[m] = NAN;
    t = optjson_explore(s, n, x, r, "fig53");
    f = open_memstream(&text, &len);
    assert_int_equal(optview_render(f, t), 0);
    fclose(f);
    assert_null(strstr(text, "inf"));
    assert_non_null(strstr(text, "Note: 1 of 200 points have an unbounded SN ratio"));
    assert_non_null(strstr(text, "Note: 1 of 200 points lack a response"));
    free(text);
    char *js = cJSON_PrintUnformatted(t);
    assert_non_null(strstr(js, "\"why\":[\"the SN ratio is unbounded: every value is on the target\""));
    assert_non_null(strstr(js, "\"why\":[\"rows of the point's L27 child study failed\""));
    free(js);
    cJSON_Delete(t);
    /* responses far from 1 keep their digits: a sigma of 1.01905e-201
     * printed as 0.00000 and a mean of 1e300 as its 301 digits */
    for (size_t k = 0; k < n * m; k++)
        r[k] = 1;
    r[0] = 1.0190493307301363e-201;
    r[1] = 1e300;
    t = optjson_explore(s, n, x, r, "fig53");
    f = open_memstream(&text, &len);
    assert_int_equal(optview_render(f, t), 0);
    fclose(f);
    if (!strstr(text, "   1.01905e-201         1e+300 ")) fail_msg("%.300s", text);
    assert_non_null(strstr(text, "        1.00000 ")); /* others as before */
    free(text);
    cJSON_Delete(t);
    free(x);
    free(r);
    optspec_destroy(&s);
}

/* The number of labels of font size 8 (the contour levels' boxed labels;
 * tics and titles are 10) in an SVG file, and the text of the first. */
static int s_svg_labels(const char *path, char *first, size_t n)
{
    FILE *f = fopen(path, "r");
    char line[4096];
    int count = 0, in8 = 0;
    assert_non_null(f);
    first[0] = 0;
    while (fgets(line, sizeof line, f)) {
        if (strstr(line, "<g ") && strstr(line, "font-size=\"8.00\""))
            in8 = 1;
        else if (strstr(line, "</g>"))
            in8 = 0;
        char *t = strstr(line, "<text");
        if (in8 && t && (t = strchr(t, '>'))) {
            if (!count++) {
                size_t k = 0;
                for (t++; *t && *t != '<' && k + 1 < n; t++)
                    first[k++] = *t;
                first[k] = 0;
            }
        }
    }
    fclose(f);
    return count;
}

/* PNG width x height from the IHDR chunk */
static void s_png_size(const char *path, unsigned *w, unsigned *h)
{
    unsigned char b[24];
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    assert_int_equal(fread(b, 1, 24, f), 24);
    fclose(f);
    assert_memory_equal(b, "\x89PNG", 4);
    *w = (unsigned)b[16] << 24 | (unsigned)b[17] << 16 | (unsigned)b[18] << 8 | b[19];
    *h = (unsigned)b[20] << 24 | (unsigned)b[21] << 16 | (unsigned)b[22] << 8 | b[23];
}

/* Fig. 5.3 drawn for real: a PNG of 800 x 600 and an SVG whose contour
 * lines carry their levels as labels (values of sigma_latitude). */
static void contour_plot_should_label_its_levels(void **state)
{
    (void)state;
    optspec_t *s = s_load("conf/studies/explore-velocity-flightpath.json");
    const explore_plan *p = optspec_explore(s);
    size_t n = explore_count(p), m = optspec_outer(s)->nresp;
    double *x = malloc(n * 2 * sizeof *x), *r = malloc(n * m * sizeof *r), lo = 1e300, hi = -1e300, v;
    assert_int_equal(explore_run(p, m, optspec_eval, s, x, r, NULL, 0), 0);
    cJSON *t = optjson_explore(s, n, x, r, "fig53");
    char dir[256], path[300], err[TS_ERRLEN], first[64], *end;
    unsigned w, h;
    snprintf(dir, sizeof dir, "%s/tsimoa-test-contour.XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    assert_non_null(mkdtemp(dir));
    for (size_t i = 0; i < n; i++) { /* sigma_latitude is response 1 */
        lo = r[i * m + 1] < lo ? r[i * m + 1] : lo;
        hi = r[i * m + 1] > hi ? r[i * m + 1] : hi;
    }
    static const char *const ext[2] = { "svg", "png" };
    for (int k = 0; k < 2; k++) {
        snprintf(path, sizeof path, "%s/c.%s", dir, ext[k]);
        plot_t *pl = plot_new(path, 0, 0, err, sizeof err);
        assert_non_null(pl);
        assert_int_equal(optview_contour_gnuplot(plot_script(pl), t, "sigma_latitude", "velocity",
                                                 "flight_path", "fig53", err, sizeof err), 0);
        if (plot_finish(&pl, err, sizeof err))
            fail_msg("%s", err);
    }
    snprintf(path, sizeof path, "%s/c.svg", dir);
    assert_true(s_svg_labels(path, first, sizeof first) >= 5);
    v = strtod(first, &end);
    if (end == first || !(v > lo && v < hi))
        fail_msg("the first contour label '%s' is not a level of sigma_latitude in (%g, %g)", first, lo, hi);
    snprintf(path, sizeof path, "%s/c.png", dir);
    s_png_size(path, &w, &h);
    assert_int_equal(w, 800);
    assert_int_equal(h, 600);
    if (!getenv("TSIMOA_KEEP")) {
        unlink(path);
        snprintf(path, sizeof path, "%s/c.svg", dir);
        unlink(path);
        rmdir(dir);
    }
    cJSON_Delete(t);
    free(x);
    free(r);
    optspec_destroy(&s);
}

static void convergence_body_should_have_a_panel_per_level_and_variable(void **state)
{
    (void)state;
    cJSON *a[2] = { s_answer("conf/studies/cdsp-scenario1-start1.json"),
                    s_answer("conf/studies/cdsp-scenario1-start2.json") };
    const char *lab[2] = { "start 1", "start 2" };
    char *text, err[TS_ERRLEN];
    size_t len;
    FILE *f = open_memstream(&text, &len);
    assert_int_equal(optview_convergence_gnuplot(f, 2, (const cJSON *const *)a, lab, err, sizeof err), 0);
    fclose(f);
    assert_int_equal(s_count(text, "\nplot "), 6);        /* 3 levels + 3 variables */
    assert_non_null(strstr(text, "$run1 << EOD"));
    assert_non_null(strstr(text, "'start 2'"));
    /* a few iterations: a tic per iteration, not autoscaled halves */
    assert_non_null(strstr(text, "\nset xtics 1\n"));
    free(text);
    {
        /* drawn for real, as tsimoa plot --convergence does: 1200 x 800 */
        char dir[256], path[300];
        unsigned w, h;
        snprintf(dir, sizeof dir, "%s/tsimoa-test-conv.XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
        assert_non_null(mkdtemp(dir));
        snprintf(path, sizeof path, "%s/conv.png", dir);
        plot_t *pl = plot_new(path, 1200, 800, err, sizeof err);
        assert_non_null(pl);
        assert_int_equal(optview_convergence_gnuplot(plot_script(pl), 1, (const cJSON *const *)a, lab, err,
                                                     sizeof err), 0);
        if (plot_finish(&pl, err, sizeof err))
            fail_msg("%s", err);
        s_png_size(path, &w, &h);
        assert_int_equal(w, 1200);
        assert_int_equal(h, 800);
        unlink(path);
        rmdir(dir);
    }
    f = open_memstream(&text, &len);
    cJSON *bad = cJSON_Parse("{\"kind\":\"report\",\"items\":[]}");
    const cJSON *b1[1] = { bad };
    assert_int_equal(optview_convergence_gnuplot(f, 1, b1, lab, err, sizeof err), TS_EINVAL);
    assert_int_equal(optview_render(f, bad), TS_EINVAL);
    fclose(f);
    free(text);
    cJSON_Delete(bad);
    cJSON_Delete(a[0]);
    cJSON_Delete(a[1]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(table_should_show_goals_constraints_and_the_violation),
        cmocka_unit_test(unresolved_goal_should_be_named_with_the_fix),
        cmocka_unit_test(contour_body_should_hold_the_grid_in_scan_lines),
        cmocka_unit_test(contour_plot_should_label_its_levels),
        cmocka_unit_test(convergence_body_should_have_a_panel_per_level_and_variable),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
