/* test_flight.c - the LifeSat model against the report (Tables 3.6-3.7,
 * 4.2-4.4), against an independent transcription of Appendix A's main
 * loop, its invariants, its refusals, its exp, and the batch kernel's
 * bit-identity with the scalar run. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/err.h"
#include "model/flight.h"
#include "model/flight_kernel.h"
#include "model/model.h"

#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define assert_near(a, b, tol)                                                   \
    do {                                                                         \
        double a_ = (a), b_ = (b), t_ = (tol);                                   \
        if (!(fabs(a_ - b_) <= t_))                                              \
            fail_msg("%s = %.12g, expected %.12g +- %g", #a, a_, b_, t_);        \
    } while (0)
#define assert_rel(a, b, rel) assert_near(a, b, fabs(b) * (rel))

static void s_nominal(double *in)
{
    model_defaults(&flight_model, in);
}

/* Sec. 4.1: initial V 9000 m/s, latitude 43.0, flight path -5.8. */
static void s_sec41(double *in)
{
    model_defaults(&flight_model, in);
    in[FL_LATITUDE] = 43.0;
    in[FL_VELOCITY] = 9000.0;
    in[FL_FLIGHT_PATH] = -5.8;
}

static int s_fly(const double *in, double *out)
{
    char err[TS_ERRLEN];
    assert_int_equal(flight_model.check(in, err, sizeof err), TS_OK);
    return flight_model.run(in, out);
}

static void table_3_7_nominal_flight_matches_the_report(void **state)
{
    double in[FL_NPARAMS], out[FL_NOUTPUTS];
    (void)state;
    s_nominal(in);
    assert_int_equal(s_fly(in, out), FL_LANDED);
    assert_near(out[FL_OUT_LATITUDE], 33.71, 0.02);
    assert_near(out[FL_OUT_LONGITUDE], -106.65, 1e-6);
    assert_near(out[FL_OUT_FLIGHT_TIME], 302.0, 1.0);
    assert_rel(out[FL_OUT_IMPACT_SPEED], 112.8, 0.02);
    assert_rel(out[FL_OUT_PEAK_ACCEL], 130.57, 0.005);
    assert_rel(out[FL_OUT_PEAK_G], 130.57 / 9.81, 0.005);
    assert_rel(out[FL_OUT_PEAK_Q], 92995.6, 0.01);
    assert_true(out[FL_OUT_IN_TARGET] == 1.0);
    /* 33.6975 - 33.6 deg of latitude on R0 = 6370 km */
    assert_near(out[FL_OUT_MISS_KM], (out[FL_OUT_LATITUDE] - 33.6) * M_PI / 180 * 6370.0, 1e-6);
}

static void sec_4_1_nominal_flight_matches_tables_4_3_and_4_4(void **state)
{
    double in[FL_NPARAMS], out[FL_NOUTPUTS];
    (void)state;
    s_sec41(in);
    assert_int_equal(s_fly(in, out), FL_LANDED);
    assert_near(out[FL_OUT_LATITUDE], 33.625, 0.01);
    assert_rel(out[FL_OUT_PEAK_ACCEL], 141.569, 0.005);
    assert_rel(out[FL_OUT_PEAK_Q], 100992.8, 0.01);
}

static void sec_4_1_cartesian_state_equals_table_4_2_means(void **state)
{
    double in[FL_NPARAMS], p[3], v[3];
    (void)state;
    s_sec41(in);
    flight_initial_state(in, p, v);
    assert_near(p[0] / 1000, -1360.4, 0.1);
    assert_near(p[1] / 1000, -4548.8, 0.1);
    assert_near(p[2] / 1000, 4427.5, 0.1);
    assert_near(v[0], -1559.1, 0.1);
    assert_near(v[1], -5213.2, 0.1);
    assert_near(v[2], -7168.8, 0.1);
}

static void cartesian_form_of_a_flight_lands_at_the_same_point(void **state)
{
    double in[FL_NPARAMS], cin[FL_NPARAMS], out[FL_NOUTPUTS], cout[FL_NOUTPUTS], p[3], v[3];
    (void)state;
    s_sec41(in);
    flight_initial_state(in, p, v);
    model_defaults(&flight_model, cin);
    for (int i = 0; i < 3; i++) {
        cin[FL_POS_X + i] = p[i];
        cin[FL_VEL_X + i] = v[i];
    }
    cin[FL_LATITUDE] = 0.0; /* ignored when the Cartesian state is given */
    cin[FL_VELOCITY] = 1.0;
    assert_true(flight_is_cartesian(cin));
    assert_int_equal(s_fly(in, out), FL_LANDED);
    assert_int_equal(s_fly(cin, cout), FL_LANDED);
    assert_near(cout[FL_OUT_LATITUDE], out[FL_OUT_LATITUDE], 1e-9);
    assert_near(cout[FL_OUT_LONGITUDE], out[FL_OUT_LONGITUDE], 1e-9);
    assert_near(cout[FL_OUT_PEAK_Q], out[FL_OUT_PEAK_Q], 1e-9 * out[FL_OUT_PEAK_Q]);
}

/* An independent transcription of SPACEFLIGHT's main loop (Appendix A,
 * pages A7-A11) in double: gravity from the polar angles (POLAR, FORCES),
 * drag along LRX = V/|V|, DEPOS = 0.5 ACC DT^2, positions updated before
 * speeds, ACCMAX/DYNMAX inside FORCES (start of the step), exit when
 * RADIUS >= 0.7E7 or RADIUS <= RADINIT, libm exp. */
static int s_appendix_a(const double *in, double *lat, double *lon, double *speed,
                        int *steps, double *accmax, double *dynmax)
{
    double R0 = 6370000.0, mue = 9.81 * R0 * R0, hs = 8620.7, dt = 1.0;
    double mass = in[FL_MASS], cd = in[FL_DRAG], aref = 3.3, dens0 = in[FL_DENSITY];
    double px, py, pz, sx, sy, sz, radius, tet, phi, spd = 0;
    double p[3], v[3];
    flight_initial_state(in, p, v);
    px = p[0]; py = p[1]; pz = p[2]; sx = v[0]; sy = v[1]; sz = v[2];
    radius = sqrt(px * px + py * py + pz * pz);
    tet = acos(pz / radius);
    phi = atan2(py, px);
    *steps = 0;
    *accmax = 0;
    *dynmax = 0;
    while (radius >= R0 && *steps < 100000) {
        double magnit, lrx, lry, lrz, dens, forgrav, dyn, aerodr, ax, ay, az, acc;
        (*steps)++;
        magnit = sqrt(sx * sx + sy * sy + sz * sz);
        lrx = sx / magnit; lry = sy / magnit; lrz = sz / magnit;
        dens = dens0 * exp((R0 - radius) / hs);
        spd = magnit;
        forgrav = mass * mue / (radius * radius);
        dyn = 0.5 * dens * spd * spd;
        aerodr = dyn * aref * cd;
        ax = (-forgrav * cos(phi) * sin(tet) - aerodr * lrx) / mass;
        ay = (-forgrav * sin(phi) * sin(tet) - aerodr * lry) / mass;
        az = (-forgrav * cos(tet) - aerodr * lrz) / mass;
        acc = sqrt(ax * ax + ay * ay + az * az);
        if (acc > *accmax) *accmax = acc;
        if (dyn > *dynmax) *dynmax = dyn;
        px = px + 0.5 * ax * dt * dt + sx * dt;
        py = py + 0.5 * ay * dt * dt + sy * dt;
        pz = pz + 0.5 * az * dt * dt + sz * dt;
        sx += ax * dt; sy += ay * dt; sz += az * dt;
        radius = sqrt(px * px + py * py + pz * pz);
        tet = acos(pz / radius);
        phi = atan2(py, px);
        *lat = 90.0 - tet * 180.0 / M_PI;
        *lon = phi * 180.0 / M_PI;
        *speed = spd;
        if (radius >= 0.7e7)
            return FL_SKIPPED_OUT;
        if (radius <= R0)
            return FL_LANDED;
    }
    return FL_LANDED;
}

static void paper_integrator_follows_appendix_a_step_by_step(void **state)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    int landed = 0;
    (void)state;
    gsl_rng_set(rng, 42);
    for (int k = 0; k < 200; k++) {
        double in[FL_NPARAMS], out[FL_NOUTPUTS], lat = NAN, lon = NAN, speed = NAN, accmax, dynmax;
        int steps, st, ref;
        model_defaults(&flight_model, in);
        if (k > 0) {
            in[FL_LATITUDE] = 40 + 6 * gsl_rng_uniform(rng);
            in[FL_LONGITUDE] = -180 + 360 * gsl_rng_uniform(rng);
            in[FL_AZIMUTH] = 360 * gsl_rng_uniform(rng);
            in[FL_VELOCITY] = 9000 + 1500 * gsl_rng_uniform(rng);
            in[FL_FLIGHT_PATH] = -7 + 3.5 * gsl_rng_uniform(rng);
            in[FL_MAX_TIME] = 1e5; /* the code has no time limit */
            in[FL_MASS] = 1400 + 300 * gsl_rng_uniform(rng);
            in[FL_DENSITY] = 0.8 + 0.8 * gsl_rng_uniform(rng);
            in[FL_DRAG] = 0.6 + 0.12 * gsl_rng_uniform(rng);
        }
        st = s_fly(in, out);
        ref = s_appendix_a(in, &lat, &lon, &speed, &steps, &accmax, &dynmax);
        assert_int_equal(st, ref);
        landed += st == FL_LANDED;
        assert_true(out[FL_OUT_FLIGHT_TIME] == (double)steps);
        if (st == FL_LANDED) {
            assert_near(out[FL_OUT_LATITUDE], lat, 1e-9);
            assert_near(remainder(out[FL_OUT_LONGITUDE] - lon, 360.0), 0.0, 1e-9);
            assert_rel(out[FL_OUT_IMPACT_SPEED], speed, 1e-11);
        }
        assert_rel(out[FL_OUT_PEAK_ACCEL], accmax, 1e-11);
        assert_rel(out[FL_OUT_PEAK_Q], dynmax, 1e-11);
    }
    gsl_rng_free(rng);
    assert_true(landed > 150);
}

static void rk4_converges_when_dt_is_halved_from_0_02(void **state)
{
    double in[FL_NPARAMS], a[FL_NOUTPUTS], b[FL_NOUTPUTS];
    (void)state;
    s_nominal(in);
    in[FL_INTEGRATOR] = FL_RK4;
    in[FL_DT] = 0.02;
    assert_int_equal(s_fly(in, a), FL_LANDED);
    in[FL_DT] = 0.01;
    assert_int_equal(s_fly(in, b), FL_LANDED);
    assert_near(a[FL_OUT_LATITUDE], b[FL_OUT_LATITUDE], 1e-5);
    assert_near(a[FL_OUT_FLIGHT_TIME], b[FL_OUT_FLIGHT_TIME], 1e-3);
    /* and it is near the paper's answer (README: differences) */
    assert_near(b[FL_OUT_LATITUDE], 33.698, 0.005);
}

static void rk4_lands_on_the_surface(void **state)
{
    double in[FL_NPARAMS], out[FL_NOUTPUTS];
    (void)state;
    s_nominal(in);
    in[FL_INTEGRATOR] = FL_RK4;
    in[FL_DT] = 0.5;
    assert_int_equal(s_fly(in, out), FL_LANDED);
    /* the interpolated flight time is not a whole number of steps */
    assert_true(fmod(out[FL_OUT_FLIGHT_TIME], 0.5) > 1e-6);
}

static void azimuth_180_keeps_the_longitude(void **state)
{
    const double lons[] = { -106.65, 0.0, 37.5, 179.0 };
    (void)state;
    for (size_t i = 0; i < sizeof lons / sizeof lons[0]; i++) {
        double in[FL_NPARAMS], out[FL_NOUTPUTS];
        s_nominal(in);
        in[FL_LONGITUDE] = lons[i];
        assert_int_equal(s_fly(in, out), FL_LANDED);
        assert_near(out[FL_OUT_LONGITUDE], lons[i], 1e-9);
    }
}

static void a_heavier_vehicle_flies_shorter_farther_with_lower_peak(void **state)
{
    double in[FL_NPARAMS], light[FL_NOUTPUTS], heavy[FL_NOUTPUTS];
    (void)state;
    s_nominal(in);
    in[FL_MASS] = 1460.0;
    assert_int_equal(s_fly(in, light), FL_LANDED);
    in[FL_MASS] = 1660.0;
    assert_int_equal(s_fly(in, heavy), FL_LANDED);
    assert_true(heavy[FL_OUT_FLIGHT_TIME] < light[FL_OUT_FLIGHT_TIME]);
    /* flying south from 44.3 deg: farther from the entry point = lower */
    assert_true(heavy[FL_OUT_LATITUDE] < light[FL_OUT_LATITUDE]);
    assert_true(heavy[FL_OUT_PEAK_ACCEL] < light[FL_OUT_PEAK_ACCEL]);
}

static void a_steep_upward_flight_path_skips_out(void **state)
{
    double in[FL_NPARAMS], out[FL_NOUTPUTS];
    (void)state;
    s_nominal(in);
    in[FL_FLIGHT_PATH] = 20.0;
    assert_int_equal(s_fly(in, out), FL_SKIPPED_OUT);
    assert_string_equal(flight_model.statuses[FL_SKIPPED_OUT], "skipped_out");
    assert_true(isnan(out[FL_OUT_LATITUDE]));
    assert_true(isnan(out[FL_OUT_IMPACT_SPEED]));
    assert_true(out[FL_OUT_FLIGHT_TIME] > 0);
    in[FL_INTEGRATOR] = FL_RK4;
    in[FL_DT] = 0.5;
    assert_int_equal(s_fly(in, out), FL_SKIPPED_OUT);
}

static void a_flight_past_max_time_times_out(void **state)
{
    double in[FL_NPARAMS], out[FL_NOUTPUTS];
    (void)state;
    s_nominal(in);
    in[FL_MAX_TIME] = 50.0;
    assert_int_equal(s_fly(in, out), FL_TIMEOUT);
    assert_true(out[FL_OUT_FLIGHT_TIME] == 50.0);
    assert_true(isnan(out[FL_OUT_LATITUDE]));
    assert_true(out[FL_OUT_PEAK_Q] > 0);
}

/* check() refuses; the message names the input and the valid range. */
static void s_refused(int idx, double value, const char *msg)
{
    double in[FL_NPARAMS];
    char err[TS_ERRLEN] = "";
    s_nominal(in);
    in[idx] = value;
    assert_int_equal(flight_model.check(in, err, sizeof err), TS_EINVAL);
    if (!strstr(err, msg))
        fail_msg("message '%s' lacks '%s'", err, msg);
}

static void check_refuses_meaningless_inputs(void **state)
{
    double in[FL_NPARAMS];
    char err[TS_ERRLEN] = "";
    (void)state;
    s_refused(FL_MASS, 0.0, "mass must be > 0 kg (got 0)");
    s_refused(FL_MASS, -5.0, "mass must be > 0 kg (got -5)");
    s_refused(FL_DENSITY, -0.1, "density must be >= 0 kg/m^3 (got -0.1)");
    s_refused(FL_DRAG, 0.0, "drag must be > 0 (got 0)");
    s_refused(FL_LATITUDE, 90.5, "latitude must be within -90..90 deg (got 90.5)");
    s_refused(FL_LATITUDE, -91.0, "latitude must be within -90..90 deg");
    s_refused(FL_DT, 0.0, "dt must be > 0 s (got 0)");
    s_refused(FL_DT, -1.0, "dt must be > 0 s");
    s_refused(FL_DT, 3000.5, "dt must be at most max_time (one step no longer than");
    s_refused(FL_MASS, INFINITY, "mass must be a finite number");
    s_refused(FL_VELOCITY, NAN, "velocity must be a finite number");
    s_refused(FL_POS_X, 1e7, "needs all six of pos_x, pos_y, pos_z, vel_x, vel_y, vel_z (got 1");
    s_refused(FL_POS_Y, INFINITY, "pos_y must be a finite number");
    s_refused(FL_EARTH_RADIUS, 8e6, "earth_radius must be > 0 m and below the skip-out radius");
    s_refused(FL_INTEGRATOR, 2.0, "integrator must be paper (0) or rk4 (1)");
    /* every rule of the shared check, each alone (the whole-row test that
     * lets the usual valid row through at once must refuse each) */
    s_refused(FL_REF_AREA, 0.0, "ref_area must be > 0 m^2 (got 0)");
    s_refused(FL_SCALE_HEIGHT, -1.0, "scale_height must be > 0 m (got -1)");
    s_refused(FL_EARTH_RADIUS, 0.0, "earth_radius must be > 0 m");
    s_refused(FL_G0, -9.8, "g0 must be >= 0 m/s^2 (got -9.8)");
    s_refused(FL_LONGITUDE, 360.5, "longitude must be within -360..360 deg (got 360.5)");
    s_refused(FL_LONGITUDE, -INFINITY, "longitude must be a finite number");
    s_refused(FL_ALTITUDE, 0.0, "altitude must be > 0 m");
    s_refused(FL_VELOCITY, -1.0, "velocity must be > 0 m/s (got -1)");
    s_refused(FL_FLIGHT_PATH, -90.5, "flight_path must be within -90..90 deg (got -90.5)");
    s_refused(FL_AZIMUTH, INFINITY, "azimuth must be a finite number");
    s_refused(FL_DENSITY, NAN, "density must be a finite number");
    s_refused(FL_MAX_TIME, NAN, "max_time must be a finite number");
    s_refused(FL_VEL_Z, -INFINITY, "vel_z must be a finite number");
    /* a Cartesian state inside the Earth */
    s_nominal(in);
    for (int i = 0; i < 6; i++)
        in[FL_POS_X + i] = 1000.0;
    assert_int_equal(flight_model.check(in, err, sizeof err), TS_EINVAL);
    assert_non_null(strstr(err, "must lie above the surface"));
    /* and the defaults pass */
    s_nominal(in);
    assert_int_equal(flight_model.check(in, err, sizeof err), TS_OK);
}

static double s_ulps(double a, double b)
{
    if (a == b)
        return 0.0;
    return fabs(a - b) / (nextafter(fabs(b), INFINITY) - fabs(b));
}

static void fk_exp_is_within_one_ulp_of_libm(void **state)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    double worst = 0.0, worst_x = 0.0;
    long differ = 0;
    (void)state;
    gsl_rng_set(rng, 1);
    for (int i = 0; i < 1000000; i++) {
        double x;
        if (i % 4 == 0)
            x = -745.0 + 1454.7 * gsl_rng_uniform(rng);    /* whole range */
        else if (i % 4 == 1)
            x = -80.0 + 81.0 * gsl_rng_uniform(rng);       /* the model's */
        else if (i % 4 == 2)
            x = -1.0 + 2.0 * gsl_rng_uniform(rng);
        else
            x = ldexp(gsl_rng_uniform(rng) - 0.5, -(int)(60 * gsl_rng_uniform(rng)));
        double u = s_ulps(fk_exp(x), exp(x));
        differ += u > 0;
        if (u > worst) {
            worst = u;
            worst_x = x;
        }
    }
    gsl_rng_free(rng);
    if (worst > 1.0)
        fail_msg("fk_exp(%.17g) is %g ulp from exp()", worst_x, worst);
    print_message("fk_exp: max %g ulp from libm, %ld of 1e6 points differ\n", worst, differ);
    assert_true(fk_exp(0.0) == 1.0);
    assert_true(fk_exp(-INFINITY) == 0.0);
    assert_true(isinf(fk_exp(INFINITY)) && fk_exp(INFINITY) > 0);
    assert_true(isnan(fk_exp(NAN)));
    assert_true(isinf(fk_exp(709.79)));
    assert_true(fk_exp(-746.0) == 0.0);
    assert_true(s_ulps(fk_exp(709.7), exp(709.7)) <= 1.0);
    assert_true(s_ulps(fk_exp(-740.0), exp(-740.0)) <= 1.0); /* subnormal */
    assert_true(fk_exp(1.0) == exp(1.0) || s_ulps(fk_exp(1.0), exp(1.0)) <= 1.0);
}

/* Random rows around the report's studies, with skip-outs (upward flight
 * path), timeouts (short max_time), other step sizes and rk4 rows mixed
 * in. */
static double *s_random_rows(size_t n, unsigned long seed)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    double *in = malloc(n * FL_NPARAMS * sizeof *in);
    char err[TS_ERRLEN];
    assert_non_null(in);
    gsl_rng_set(rng, seed);
    for (size_t i = 0; i < n; i++) {
        double *r = in + i * FL_NPARAMS;
        model_defaults(&flight_model, r);
        r[FL_LATITUDE] = 40 + 6 * gsl_rng_uniform(rng);
        r[FL_VELOCITY] = 9000 + 1500 * gsl_rng_uniform(rng);
        r[FL_FLIGHT_PATH] = -7 + 3 * gsl_rng_uniform(rng);
        r[FL_MASS] = 1400 + 300 * gsl_rng_uniform(rng);
        r[FL_DENSITY] = 0.8 + 0.8 * gsl_rng_uniform(rng);
        r[FL_DRAG] = 0.6 + 0.12 * gsl_rng_uniform(rng);
        if (i % 11 == 3)
            r[FL_FLIGHT_PATH] = 10 * gsl_rng_uniform(rng);
        if (i % 13 == 5)
            r[FL_MAX_TIME] = 1 + 300 * gsl_rng_uniform(rng);
        if (i % 17 == 7)
            r[FL_DT] = 0.25 + 2 * gsl_rng_uniform(rng);
        if (i % 97 == 11) {
            r[FL_INTEGRATOR] = FL_RK4;
            r[FL_DT] = 2.0;
        }
        if (i % 31 == 2) { /* Cartesian rows too */
            double p[3], v[3];
            flight_initial_state(r, p, v);
            for (int k = 0; k < 3; k++) {
                r[FL_POS_X + k] = p[k] + 1000 * gsl_rng_uniform(rng);
                r[FL_VEL_X + k] = v[k];
            }
        }
        assert_int_equal(flight_model.check(r, err, sizeof err), TS_OK);
    }
    gsl_rng_free(rng);
    return in;
}

static void batch_is_bit_identical_to_scalar_runs(void **state)
{
    const size_t n = 12000;
    const size_t sizes[] = { 1, 2, 3, 5, 16, 17, 100, 12000 };
    double *in = s_random_rows(n, 7);
    double *a = malloc(n * FL_NOUTPUTS * sizeof *a), *b = malloc(n * FL_NOUTPUTS * sizeof *b);
    int *sa = malloc(n * sizeof *sa), *sb = malloc(n * sizeof *sb);
    int count[3] = { 0, 0, 0 };
    (void)state;
    assert_true(a && b && sa && sb);
    flight_run_batch_scalar(n, in, a, sa);
    for (size_t i = 0; i < n; i++)
        count[sa[i]]++;
    print_message("batch kernel %s; %d landed, %d skipped out, %d timed out\n",
                  flight_batch_kernel(), count[0], count[1], count[2]);
    assert_true(count[FL_LANDED] > 1000 && count[FL_SKIPPED_OUT] > 100 &&
                count[FL_TIMEOUT] > 100);
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        size_t off = 0;
        memset(b, 0xa5, n * FL_NOUTPUTS * sizeof *b);
        memset(sb, 0xa5, n * sizeof *sb);
        while (off < n) { /* the whole set in batches of sizes[k] */
            size_t m = sizes[k] < n - off ? sizes[k] : n - off;
            model_run_batch(&flight_model, m, in + off * FL_NPARAMS,
                            b + off * FL_NOUTPUTS, sb + off);
            off += m;
            if (sizes[k] == 1 && off >= 500)
                break; /* batches of one: the first 500 rows suffice */
        }
        assert_memory_equal(sa, sb, off * sizeof *sa);
        assert_memory_equal(a, b, off * FL_NOUTPUTS * sizeof *a);
    }
    assert_ptr_equal(flight_model.run_batch, flight_run_batch);
    model_run_batch(&flight_model, 0, in, b, sb); /* an empty batch is fine */
    free(in); free(a); free(b); free(sa); free(sb);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(table_3_7_nominal_flight_matches_the_report),
        cmocka_unit_test(sec_4_1_nominal_flight_matches_tables_4_3_and_4_4),
        cmocka_unit_test(sec_4_1_cartesian_state_equals_table_4_2_means),
        cmocka_unit_test(cartesian_form_of_a_flight_lands_at_the_same_point),
        cmocka_unit_test(paper_integrator_follows_appendix_a_step_by_step),
        cmocka_unit_test(rk4_converges_when_dt_is_halved_from_0_02),
        cmocka_unit_test(rk4_lands_on_the_surface),
        cmocka_unit_test(azimuth_180_keeps_the_longitude),
        cmocka_unit_test(a_heavier_vehicle_flies_shorter_farther_with_lower_peak),
        cmocka_unit_test(a_steep_upward_flight_path_skips_out),
        cmocka_unit_test(a_flight_past_max_time_times_out),
        cmocka_unit_test(check_refuses_meaningless_inputs),
        cmocka_unit_test(fk_exp_is_within_one_ulp_of_libm),
        cmocka_unit_test(batch_is_bit_identical_to_scalar_runs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
