/* flight.c - the LifeSat entry trajectory; see flight.h and docs/LIFESAT-MODEL.md
 * (the flight model).
 *
 * paper: the report's explicit update (Appendix A, SPACEFLIGHT's main
 *   loop; the arithmetic is in flight_kernel.h, shared with the batch
 *   kernel), p += a dt^2/2 + v dt; v += a dt, peaks taken at the start of
 *   each step, stopping at the first state with r <= R0 (not interpolated)
 *   or r >= 7e6 m (skipped out, the code's "landing on Pluto").
 * rk4: classical Runge-Kutta on (p, v) with the same acceleration; the step
 *   that reaches the surface is re-flown with a shorter step found by
 *   bisection so that the impact lies on r = R0. */
#include "model/flight.h"
#include "model/flight_kernel.h"

#include "base/err.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define DEG (M_PI / 180.0)

static const char *const s_integrators[] = { "paper", "rk4", NULL };

static const model_param s_params[FL_NPARAMS] = {
    FL_SHARED_PARAMS("Cartesian initial velocity x", "sea-level atmospheric density rho0",
                     "drag coefficient Cd", "atmospheric scale height"),
    [FL_INTEGRATOR] = { "integrator", "", "paper (the report's Euler, 1 s) or rk4", MODEL_CHOICE, FL_PAPER, s_integrators, 0, 0 },
    [FL_DT] = { "dt", "s", "time step", MODEL_REAL, 1.0, NULL, 0, 0 },
    [FL_MAX_TIME] = { "max_time", "s", "give up (status timeout) after this flight time", MODEL_REAL, 3000.0, NULL, 0, 0 },
};

static const model_output s_outputs[FL_NOUTPUTS] = {
    [FL_OUT_LATITUDE] = { "latitude", "deg", "landing (geocentric) latitude" },
    [FL_OUT_LONGITUDE] = { "longitude", "deg", "landing longitude" },
    [FL_OUT_FLIGHT_TIME] = { "flight_time", "s", "time from entry to landing" },
    [FL_OUT_IMPACT_SPEED] = { "impact_speed", "m/s", "speed at landing (paper: at the start of the landing step, as the report's flight log; rk4: at r = R0)" },
    [FL_OUT_PEAK_ACCEL] = { "peak_accel", "m/s^2", "peak acceleration J1 (gravity included)" },
    [FL_OUT_PEAK_G] = { "peak_g", "g", "peak acceleration J1 / g0" },
    [FL_OUT_PEAK_Q] = { "peak_dynamic_pressure", "Pa", "peak dynamic pressure J2" },
    [FL_OUT_MISS_KM] = { "miss_distance_km", "km", "great-circle distance to the target (33.6, -106.65)" },
    [FL_OUT_IN_TARGET] = { "in_target_area", "", "1 inside latitude 33.4..33.8 and longitude -106.7..-106.55, else 0" },
};

static const char *const s_statuses[] = { "landed", "skipped_out", "timeout" };

void flight_initial_state(const double *in, double p[3], double v[3])
{
    double phi = in[FL_LONGITUDE] * DEG;
    double tet = (90.0 - in[FL_LATITUDE]) * DEG;
    double r = in[FL_EARTH_RADIUS] + in[FL_ALTITUDE];
    double V = in[FL_VELOCITY];
    double gam = in[FL_FLIGHT_PATH] * DEG;
    double az = in[FL_AZIMUTH] * DEG;
    double u = V * cos(gam) * cos(az);
    double w = V * cos(gam) * sin(az);
    double h = V * sin(gam);

    p[0] = r * cos(phi) * sin(tet);
    p[1] = r * sin(phi) * sin(tet);
    p[2] = r * cos(tet);
    v[0] = cos(phi) * (-u * cos(tet) + h * sin(tet)) + w * sin(phi);
    v[1] = sin(phi) * (-u * cos(tet) + h * sin(tet)) - w * cos(phi);
    v[2] = u * sin(tet) + h * cos(tet);
}

int flight_is_cartesian(const double *in)
{
    return !isnan(in[FL_POS_X]);
}

/* Acceleration at (p, v) and the dynamic pressure q, with the paper
 * step's formulas (flight_kernel.h), for the rk4 integrator. */
static void s_accel(const fk_env *e, const double p[3], const double v[3],
                    double a[3], double *q)
{
    double r = sqrt((p[0] * p[0] + p[1] * p[1]) + p[2] * p[2]);
    double s2 = (v[0] * v[0] + v[1] * v[1]) + v[2] * v[2];
    double s = sqrt(s2);
    double hr = 0.5 * (e->rho0 * fk_exp((e->R0 - r) / e->hs));
    double g = e->mu / ((r * r) * r);
    double d = (hr * e->k) * s;
    for (int i = 0; i < 3; i++)
        a[i] = -(g * p[i] + d * v[i]);
    *q = hr * s2;
}

static double s_norm(const double x[3])
{
    return sqrt((x[0] * x[0] + x[1] * x[1]) + x[2] * x[2]);
}

/* One classical RK4 step of length h from (p, v) into (pn, vn). */
static void s_rk4_step(const fk_env *e, const double p[3], const double v[3],
                       double h, double pn[3], double vn[3])
{
    double k1v[3], k2p[3], k2v[3], k3p[3], k3v[3], k4p[3], k4v[3];
    double tp[3], q;
    int i;

    s_accel(e, p, v, k1v, &q);
    for (i = 0; i < 3; i++) { tp[i] = p[i] + 0.5 * h * v[i]; k2p[i] = v[i] + 0.5 * h * k1v[i]; }
    s_accel(e, tp, k2p, k2v, &q);
    for (i = 0; i < 3; i++) { tp[i] = p[i] + 0.5 * h * k2p[i]; k3p[i] = v[i] + 0.5 * h * k2v[i]; }
    s_accel(e, tp, k3p, k3v, &q);
    for (i = 0; i < 3; i++) { tp[i] = p[i] + h * k3p[i]; k4p[i] = v[i] + h * k3v[i]; }
    s_accel(e, tp, k4p, k4v, &q);
    for (i = 0; i < 3; i++) {
        pn[i] = p[i] + h / 6.0 * (v[i] + 2.0 * k2p[i] + 2.0 * k3p[i] + k4p[i]);
        vn[i] = v[i] + h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
    }
}

/* Great-circle distance in km on a sphere of radius R (m), haversine. */
static double s_great_circle_km(double lat1, double lon1, double lat2,
                                double lon2, double R)
{
    double dlat = (lat2 - lat1) * DEG, dlon = (lon2 - lon1) * DEG;
    double a = sin(dlat / 2) * sin(dlat / 2) +
               cos(lat1 * DEG) * cos(lat2 * DEG) * sin(dlon / 2) * sin(dlon / 2);
    return 2.0 * R * asin(fmin(1.0, sqrt(a))) / 1000.0;
}

/* The landing outputs from the state p (|p| = r) and the speed given.
 * Latitude 90 - acos(z/r), longitude atan2(y, x) (POLAR). */
static void s_landing(const double *in, const double p[3], double r,
                      double speed, double *out)
{
    double lat = 90.0 - acos(p[2] / r) / DEG;
    double lon = atan2(p[1], p[0]) / DEG;
    out[FL_OUT_LATITUDE] = lat;
    out[FL_OUT_LONGITUDE] = lon;
    out[FL_OUT_IMPACT_SPEED] = speed;
    out[FL_OUT_MISS_KM] = s_great_circle_km(lat, lon, FL_TARGET_LAT, FL_TARGET_LON,
                                            in[FL_EARTH_RADIUS]);
    out[FL_OUT_IN_TARGET] = (lat >= FL_AREA_LAT_MIN && lat <= FL_AREA_LAT_MAX &&
                             lon >= FL_AREA_LON_MIN && lon <= FL_AREA_LON_MAX) ? 1.0 : 0.0;
}

void fk_init(const double *in, fk_env *e, fk_state *st)
{
    e->R0 = in[FL_EARTH_RADIUS];
    e->mu = in[FL_G0] * e->R0 * e->R0;
    e->hs = in[FL_SCALE_HEIGHT];
    e->rho0 = in[FL_DENSITY];
    e->k = in[FL_REF_AREA] * in[FL_DRAG] / in[FL_MASS];
    e->dt = in[FL_DT];
    e->dt2 = e->dt * e->dt;
    e->tmax = in[FL_MAX_TIME];
    if (flight_is_cartesian(in)) {
        for (int i = 0; i < 3; i++) {
            st->p[i] = in[FL_POS_X + i];
            st->v[i] = in[FL_VEL_X + i];
        }
    } else {
        flight_initial_state(in, st->p, st->v);
    }
    st->r = s_norm(st->p);
    st->s = NAN;
    st->n = 0.0;
    st->peak_a2 = 0.0;
    st->peak_q = 0.0;
}

static void s_outputs_nan(double *out)
{
    for (int i = 0; i < FL_NOUTPUTS; i++)
        out[i] = NAN;
}

void fk_finish(const double *in, const fk_env *e, const fk_state *st,
               int status, double *out)
{
    double peak_a = sqrt(st->peak_a2);

    s_outputs_nan(out);
    /* The report's code has no impact speed output; its flight log pairs
     * the landing state with SPEED, the speed at the start of the last
     * step, and so do we (Table 3.7's "Velocity"). */
    if (status == FL_LANDED)
        s_landing(in, st->p, st->r, st->s, out);
    out[FL_OUT_FLIGHT_TIME] = st->n * e->dt;
    out[FL_OUT_PEAK_ACCEL] = peak_a;
    out[FL_OUT_PEAK_G] = peak_a / in[FL_G0];
    out[FL_OUT_PEAK_Q] = st->peak_q;
}

static int s_run_paper(const double *in, double *out)
{
    fk_env e;
    fk_state st;
    int rc;

    fk_init(in, &e, &st);
    while ((rc = fk_step(&e, &st)) == 0)
        ;
    fk_finish(in, &e, &st, rc - 1, out);
    return rc - 1;
}

/* rk4: classical Runge-Kutta with step dt, peaks at the start of each
 * step, the step that reaches r <= R0 re-flown with the length found by
 * bisection so that the impact lies on r = R0 (to 1e-12 dt). */
static int s_run_rk4(const double *in, double *out)
{
    fk_env e;
    fk_state st;
    double a[3], q, t = 0.0, peak_a = 0.0, peak_q = 0.0;
    int status = FL_TIMEOUT;

    fk_init(in, &e, &st);
    s_outputs_nan(out);
    for (double n = 1.0;; n += 1.0) {
        double pn[3], vn[3], rn;
        s_accel(&e, st.p, st.v, a, &q);
        peak_a = fmax(peak_a, s_norm(a));
        peak_q = fmax(peak_q, q);
        s_rk4_step(&e, st.p, st.v, e.dt, pn, vn);
        rn = s_norm(pn);
        if (rn >= FL_SKIP_RADIUS) {
            t = n * e.dt;
            status = FL_SKIPPED_OUT;
            break;
        }
        if (rn <= e.R0) {
            double lo = 0.0, hi = e.dt;
            for (int it = 0; it < 200 && hi - lo > 1e-12 * e.dt; it++) {
                double mid = 0.5 * (lo + hi);
                s_rk4_step(&e, st.p, st.v, mid, pn, vn);
                if (s_norm(pn) <= e.R0) hi = mid; else lo = mid;
            }
            s_rk4_step(&e, st.p, st.v, hi, pn, vn);
            t = (n - 1.0) * e.dt + hi;
            s_landing(in, pn, s_norm(pn), s_norm(vn), out);
            status = FL_LANDED;
            break;
        }
        memcpy(st.p, pn, sizeof pn);
        memcpy(st.v, vn, sizeof vn);
        if (n * e.dt >= e.tmax) {
            t = n * e.dt;
            break;
        }
    }
    out[FL_OUT_FLIGHT_TIME] = t;
    out[FL_OUT_PEAK_ACCEL] = peak_a;
    out[FL_OUT_PEAK_G] = peak_a / in[FL_G0];
    out[FL_OUT_PEAK_Q] = peak_q;
    return status;
}

static int s_run(const double *in, double *out)
{
    if ((int)in[FL_INTEGRATOR] == FL_RK4)
        return s_run_rk4(in, out);
    return s_run_paper(in, out);
}

/* 1 only if flight_check_shared(in, ..., nparams) passes: the same rules
 * as one expression of the whole row, without a branch per input (every
 * row of a study is checked before it flies, and nearly all pass); 0
 * sends the caller to the rules one by one, which name the problem. */
static int s_shared_ok(const double *in, int nparams)
{
    int bad = 0, ncart = 0;
    for (int i = 0; i < FL_POS_X; i++)
        bad |= !isfinite(in[i]);
    for (int i = FL_POS_X; i <= FL_VEL_Z; i++) {
        ncart += !isnan(in[i]);
        bad |= isinf(in[i]) != 0;
    }
    for (int i = FL_VEL_Z + 1; i < nparams; i++)
        bad |= !isfinite(in[i]);
    bad |= (ncart != 0) & (ncart != 6);
    bad |= !(in[FL_MASS] > 0) | !(in[FL_DENSITY] >= 0) | !(in[FL_DRAG] > 0) |
           !(in[FL_REF_AREA] > 0) | !(in[FL_SCALE_HEIGHT] > 0) |
           !((in[FL_EARTH_RADIUS] > 0) & (in[FL_EARTH_RADIUS] < FL_SKIP_RADIUS)) |
           !(in[FL_G0] >= 0) | !(fabs(in[FL_LATITUDE]) <= 90) | !(fabs(in[FL_LONGITUDE]) <= 360) |
           !(in[FL_ALTITUDE] > 0) | !(in[FL_VELOCITY] > 0) | !(fabs(in[FL_FLIGHT_PATH]) <= 90);
    return !bad && ncart == 0; /* a Cartesian state: the rules one by one */
}

int flight_check_shared(const double *in, const model_param *params, int nparams,
                        char *err, size_t errlen)
{
    if (nparams > FL_VEL_Z && s_shared_ok(in, nparams))
        return TS_OK;
    int ncart = 0;
    for (int i = 0; i < nparams; i++) {
        if (i >= FL_POS_X && i <= FL_VEL_Z) {
            ncart += !isnan(in[i]);
            if (!isnan(in[i]) && !isfinite(in[i]))
                return ts_err(err, errlen, TS_EINVAL, "%s must be a finite number",
                              params[i].name);
            continue;
        }
        if (!isfinite(in[i]))
            return ts_err(err, errlen, TS_EINVAL, "%s must be a finite number (got %g)",
                          params[i].name, in[i]);
    }
    if (ncart != 0 && ncart != 6)
        return ts_err(err, errlen, TS_EINVAL,
                      "a Cartesian initial state needs all six of pos_x, pos_y, pos_z, "
                      "vel_x, vel_y, vel_z (got %d of them)", ncart);
#define RANGE(idx, cond, what) FL_RANGE(params, in, err, errlen, idx, cond, what)
    RANGE(FL_MASS, in[FL_MASS] > 0, "> 0 kg");
    RANGE(FL_DENSITY, in[FL_DENSITY] >= 0, ">= 0 kg/m^3");
    RANGE(FL_DRAG, in[FL_DRAG] > 0, "> 0");
    RANGE(FL_REF_AREA, in[FL_REF_AREA] > 0, "> 0 m^2");
    RANGE(FL_SCALE_HEIGHT, in[FL_SCALE_HEIGHT] > 0, "> 0 m");
    RANGE(FL_EARTH_RADIUS, in[FL_EARTH_RADIUS] > 0 && in[FL_EARTH_RADIUS] < FL_SKIP_RADIUS,
          "> 0 m and below the skip-out radius 7e6 m");
    RANGE(FL_G0, in[FL_G0] >= 0, ">= 0 m/s^2");
    RANGE(FL_LATITUDE, fabs(in[FL_LATITUDE]) <= 90, "within -90..90 deg");
    RANGE(FL_LONGITUDE, fabs(in[FL_LONGITUDE]) <= 360, "within -360..360 deg");
    RANGE(FL_ALTITUDE, in[FL_ALTITUDE] > 0, "> 0 m (the flight starts above the surface)");
    RANGE(FL_VELOCITY, in[FL_VELOCITY] > 0, "> 0 m/s");
    RANGE(FL_FLIGHT_PATH, fabs(in[FL_FLIGHT_PATH]) <= 90, "within -90..90 deg");
#undef RANGE
    if (ncart == 6) {
        double r = sqrt(in[FL_POS_X] * in[FL_POS_X] + in[FL_POS_Y] * in[FL_POS_Y] +
                        in[FL_POS_Z] * in[FL_POS_Z]);
        if (!(r > in[FL_EARTH_RADIUS]))
            return ts_err(err, errlen, TS_EINVAL,
                          "the Cartesian initial position must lie above the surface "
                          "(|pos| = %g m, earth_radius = %g m)", r, in[FL_EARTH_RADIUS]);
    }
    return TS_OK;
}

static int s_check(const double *in, char *err, size_t errlen)
{
    int rc = flight_check_shared(in, s_params, FL_NPARAMS, err, errlen);
    if (rc != TS_OK)
        return rc;
#define RANGE(idx, cond, what) FL_RANGE(s_params, in, err, errlen, idx, cond, what)
    RANGE(FL_INTEGRATOR, in[FL_INTEGRATOR] == FL_PAPER || in[FL_INTEGRATOR] == FL_RK4,
          "paper (0) or rk4 (1)");
    RANGE(FL_DT, in[FL_DT] > 0, "> 0 s");
    RANGE(FL_MAX_TIME, in[FL_MAX_TIME] > 0, "> 0 s");
    RANGE(FL_DT, in[FL_MAX_TIME] / in[FL_DT] <= 1e8,
          "at least max_time / 1e8 (at most 1e8 steps per flight)");
    RANGE(FL_DT, in[FL_DT] <= in[FL_MAX_TIME],
          "at most max_time (one step no longer than the whole flight allowed)");
#undef RANGE
    return TS_OK;
}

const model_t flight_model = {
    .name = "lifesat",
    .help = "LifeSat entry trajectory (NASA CR-4542 Ch. 3, Appendix A)",
    .nparams = FL_NPARAMS,
    .params = s_params,
    .noutputs = FL_NOUTPUTS,
    .outputs = s_outputs,
    .nstatuses = 3,
    .statuses = s_statuses,
    .check = s_check,
    .run = s_run,
    .run_batch = flight_run_batch,
};
