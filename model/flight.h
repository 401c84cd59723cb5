/* flight.h - the LifeSat entry trajectory (NASA CR-4542, Ch. 3 and
 * Appendix A): a point mass over a spherical, non-rotating Earth with an
 * exponential atmosphere and drag only. Pure functions, no I/O.
 *
 * The inputs and outputs below are the interface used everywhere: the
 * `fly` command, job rows, stored results and the analysis. */
#ifndef TS_FLIGHT_H
#define TS_FLIGHT_H

#include "model/model.h"

#include <math.h>
#include <stddef.h>

/* Input indices into a lifesat row (model.h: dense vector of doubles). */
enum {
    FL_LONGITUDE, FL_LATITUDE, FL_ALTITUDE, FL_VELOCITY, FL_FLIGHT_PATH,
    FL_AZIMUTH,
    FL_POS_X, FL_POS_Y, FL_POS_Z, FL_VEL_X, FL_VEL_Y, FL_VEL_Z,
    FL_MASS, FL_DENSITY, FL_DRAG, FL_REF_AREA, FL_SCALE_HEIGHT,
    FL_EARTH_RADIUS, FL_G0, FL_INTEGRATOR, FL_DT, FL_MAX_TIME,
    FL_NPARAMS
};

/* Output indices. */
enum {
    FL_OUT_LATITUDE, FL_OUT_LONGITUDE, FL_OUT_FLIGHT_TIME, FL_OUT_IMPACT_SPEED,
    FL_OUT_PEAK_ACCEL, FL_OUT_PEAK_G, FL_OUT_PEAK_Q, FL_OUT_MISS_KM,
    FL_OUT_IN_TARGET,
    FL_NOUTPUTS
};

/* Outcomes (model_t.statuses). */
enum { FL_LANDED = 0, FL_SKIPPED_OUT = 1, FL_TIMEOUT = 2 };

/* Integrators (the FL_INTEGRATOR input's choices). */
enum { FL_PAPER = 0, FL_RK4 = 1 };

/* The report's target and impact area (docs/LIFESAT-MODEL.md, outputs). */
#define FL_TARGET_LAT 33.6
#define FL_TARGET_LON (-106.65)
#define FL_AREA_LAT_MIN 33.4
#define FL_AREA_LAT_MAX 33.8
#define FL_AREA_LON_MIN (-106.7)
#define FL_AREA_LON_MAX (-106.55)
#define FL_SKIP_RADIUS 7.0e6 /* m: above this the vehicle has skipped out */

/* The input table entries 0 .. FL_G0 (model_param designated
 * initializers), the state and vehicle both LifeSat models share
 * (lifesat here, lifesat_edl in model/edl.c): same names, units, defaults
 * and indices. The four descriptions the models word differently are the
 * arguments (each model's table, and so its digest, stays as it was). */
#define FL_SHARED_PARAMS(VEL_X_HELP, DENSITY_HELP, DRAG_HELP, SCALE_HEIGHT_HELP) \
    [FL_LONGITUDE] = { "longitude", "deg", "initial longitude", MODEL_REAL, -106.65, NULL, 0, 0 }, \
    [FL_LATITUDE] = { "latitude", "deg", "initial (geocentric) latitude", MODEL_REAL, 44.3, NULL, 0, 0 }, \
    [FL_ALTITUDE] = { "altitude", "m", "entry altitude above R0", MODEL_REAL, 121920.0, NULL, 0, 0 }, \
    [FL_VELOCITY] = { "velocity", "m/s", "initial inertial speed", MODEL_REAL, 9946.5, NULL, 0, 0 }, \
    [FL_FLIGHT_PATH] = { "flight_path", "deg", "initial flight path angle (negative = descending)", MODEL_REAL, -5.88, NULL, 0, 0 }, \
    [FL_AZIMUTH] = { "azimuth", "deg", "initial azimuth (180 = due south)", MODEL_REAL, 180.0, NULL, 0, 0 }, \
    [FL_POS_X] = { "pos_x", "m", "Cartesian initial position x (instead of the spherical state)", MODEL_REAL, NAN, NULL, 0, 0 }, \
    [FL_POS_Y] = { "pos_y", "m", "Cartesian initial position y", MODEL_REAL, NAN, NULL, 0, 0 }, \
    [FL_POS_Z] = { "pos_z", "m", "Cartesian initial position z", MODEL_REAL, NAN, NULL, 0, 0 }, \
    [FL_VEL_X] = { "vel_x", "m/s", VEL_X_HELP, MODEL_REAL, NAN, NULL, 0, 0 }, \
    [FL_VEL_Y] = { "vel_y", "m/s", "Cartesian initial velocity y", MODEL_REAL, NAN, NULL, 0, 0 }, \
    [FL_VEL_Z] = { "vel_z", "m/s", "Cartesian initial velocity z", MODEL_REAL, NAN, NULL, 0, 0 }, \
    [FL_MASS] = { "mass", "kg", "vehicle mass", MODEL_REAL, 1560.0, NULL, 0, 0 }, \
    [FL_DENSITY] = { "density", "kg/m^3", DENSITY_HELP, MODEL_REAL, 1.2, NULL, 0, 0 }, \
    [FL_DRAG] = { "drag", "", DRAG_HELP, MODEL_REAL, 0.6679, NULL, 0, 0 }, \
    [FL_REF_AREA] = { "ref_area", "m^2", "vehicle reference area", MODEL_REAL, 3.3, NULL, 0, 0 }, \
    [FL_SCALE_HEIGHT] = { "scale_height", "m", SCALE_HEIGHT_HELP, MODEL_REAL, 8620.7, NULL, 0, 0 }, \
    [FL_EARTH_RADIUS] = { "earth_radius", "m", "Earth radius R0", MODEL_REAL, 6370000.0, NULL, 0, 0 }, \
    [FL_G0] = { "g0", "m/s^2", "surface gravity (mu = g0 R0^2)", MODEL_REAL, 9.81, NULL, 0, 0 }

/* The checks of the shared inputs for a row of a model whose table
 * (params, nparams entries) starts with FL_SHARED_PARAMS: every input but
 * an unset Cartesian component is finite, the Cartesian state is all six
 * or none and lies above the surface, and the shared inputs are in range.
 * TS_OK, or TS_EINVAL with a message naming the input. */
int flight_check_shared(const double *in, const model_param *params, int nparams,
                        char *err, size_t errlen);

/* One range check of a model's check function: return TS_EINVAL with
 * "NAME must be WHAT (got VALUE)" unless cond holds. */
#define FL_RANGE(params, in, err, errlen, idx, cond, what)                    \
    do {                                                                      \
        if (!(cond))                                                          \
            return ts_err(err, errlen, TS_EINVAL, "%s must be %s (got %g)",   \
                          (params)[idx].name, what, (in)[idx]);               \
    } while (0)

extern const model_t flight_model;

/* Appendix A POSIT/VELOC: spherical initial state (in[FL_LONGITUDE ..
 * FL_AZIMUTH] with in[FL_EARTH_RADIUS]) to Cartesian position p[3] (m)
 * and velocity v[3] (m/s), origin at the Earth's centre. */
void flight_initial_state(const double *in, double p[3], double v[3]);

/* Fly n checked rows (in: n x FL_NPARAMS, out: n x FL_NOUTPUTS, status:
 * n), bit-identical to n calls of flight_model.run(): the model's
 * run_batch. Paper rows go through the lockstep AVX2 kernel when the CPU
 * has AVX2 (flight_batch.c), everything else through run(). */
void flight_run_batch(size_t n, const double *in, double *out, int *status);

/* The same through run() one row at a time (the reference for tests and
 * benchmarks). */
void flight_run_batch_scalar(size_t n, const double *in, double *out, int *status);

/* Which kernel flight_run_batch uses on this machine, for reports. */
const char *flight_batch_kernel(void);

/* True when the row gives the Cartesian initial state (pos_x is set). */
int flight_is_cartesian(const double *in);

#endif
