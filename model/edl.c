/* edl.c - the refined LifeSat entry, descent and landing model; see edl.h
 * and docs/EDL.md for the sources of every number.
 *
 * Flown in the inertial frame of the Earth's centre (the paper model's
 * frame) with classical rk4 at a fixed step dt. The atmosphere (and the
 * wind, which blows relative to the ground) turns with the Earth when
 * rotation is on, so drag acts on v_air = v - omega x p - wind(p); the
 * landing longitude is read in the rotating frame, lon = atan2(y, x) -
 * omega t. Phase changes and the landing are events: a step that crosses
 * one is re-flown with the length found by bisection, so each event lies
 * on its condition (Mach = drogue_mach, altitude = main_altitude, r = R0)
 * to 1e-12 dt, and the next step starts there with the new drag area. */
#include "model/edl.h"

#include "base/err.h"

#include <math.h>
#include <string.h>

#define DEG (M_PI / 180.0)

static const char *const s_atm[] = { "exponential", "us76", NULL };
static const char *const s_onoff[] = { "off", "on", NULL };
static const char *const s_winds[] = { "off", "constant", "profile", NULL };

static const model_param s_params[EDL_NPARAMS] = {
    FL_SHARED_PARAMS("Cartesian initial (inertial) velocity x",
                     "sea-level density (us76: the profile is scaled by density / 1.225)",
                     "vehicle drag coefficient Cd", "scale height of the exponential atmosphere"),
    [EDL_DT] = { "dt", "s", "rk4 time step", MODEL_REAL, 0.25, NULL, 0, 0 },
    [EDL_MAX_TIME] = { "max_time", "s", "give up (status timeout) after this flight time", MODEL_REAL, 5000.0, NULL, 0, 0 },
    [EDL_ATMOSPHERE] = { "atmosphere", "", "exponential (the report's) or us76 (1976 US Standard Atmosphere)", MODEL_CHOICE, EDL_ATM_US76, s_atm, 0, 0 },
    [EDL_CHUTES] = { "chutes", "", "on: drogue at drogue_mach, main at main_altitude; off: no chutes", MODEL_CHOICE, EDL_ON, s_onoff, 0, 0 },
    [EDL_DROGUE_MACH] = { "drogue_mach", "", "Mach number at which the drogue chute opens", MODEL_REAL, 1.5, NULL, 0, 0 },
    [EDL_DROGUE_CD] = { "drogue_cd", "", "drogue chute drag coefficient (report Sec. 3.2: 0.55, 3 sigma 5 %)", MODEL_REAL, 0.55, NULL, 0, 0 },
    [EDL_DROGUE_AREA] = { "drogue_area", "m^2", "drogue chute reference area (4.1, 3 sigma 1 %)", MODEL_REAL, 4.1, NULL, 0, 0 },
    [EDL_MAIN_ALTITUDE] = { "main_altitude", "m", "altitude at which the main chute opens (the drogue is released)", MODEL_REAL, 3000.0, NULL, 0, 0 },
    [EDL_MAIN_CD] = { "main_cd", "", "main chute drag coefficient (0.8, 3 sigma 5 %)", MODEL_REAL, 0.8, NULL, 0, 0 },
    [EDL_MAIN_AREA] = { "main_area", "m^2", "main chute reference area (51.24, 3 sigma 1 %)", MODEL_REAL, 51.24, NULL, 0, 0 },
    [EDL_WINDS] = { "winds", "", "off, constant (wind_speed at every altitude) or profile (wind_speed times the profile's factor)", MODEL_CHOICE, EDL_WINDS_OFF, s_winds, 0, 0 },
    [EDL_WIND_SPEED] = { "wind_speed", "m/s", "wind speed (profile: at 1 km)", MODEL_REAL, 0.0, NULL, 0, 0 },
    [EDL_WIND_DIR] = { "wind_dir", "deg", "direction the wind blows from, clockwise from north (270 = a west wind, blowing east)", MODEL_REAL, 270.0, NULL, 0, 0 },
    [EDL_ROTATION] = { "rotation", "", "on: the Earth (and its atmosphere) rotates at omega about its axis", MODEL_CHOICE, EDL_OFF, s_onoff, 0, 0 },
    [EDL_OMEGA] = { "omega", "rad/s", "Earth rotation rate", MODEL_REAL, EDL_OMEGA_EARTH, NULL, 0, 0 },
};

static const model_output s_outputs[EDL_NOUTPUTS] = {
    [EDL_OUT_LATITUDE] = { "latitude", "deg", "landing latitude (geocentric = geodetic on the spherical Earth)" },
    [EDL_OUT_LONGITUDE] = { "longitude", "deg", "landing longitude, Earth-fixed" },
    [EDL_OUT_FLIGHT_TIME] = { "flight_time", "s", "time from entry to landing" },
    [EDL_OUT_IMPACT_SPEED] = { "impact_speed", "m/s", "speed over the ground at r = R0 (under the main chute: the landing speed)" },
    [EDL_OUT_PEAK_ACCEL] = { "peak_accel", "m/s^2", "peak acceleration (gravity included), whole flight" },
    [EDL_OUT_PEAK_G] = { "peak_g", "g", "peak_accel / g0" },
    [EDL_OUT_PEAK_Q] = { "peak_dynamic_pressure", "Pa", "peak dynamic pressure, whole flight" },
    [EDL_OUT_DROGUE_TIME] = { "drogue_time", "s", "time of the drogue deployment (NaN: none)" },
    [EDL_OUT_DROGUE_ALTITUDE] = { "drogue_altitude", "m", "altitude at the drogue deployment" },
    [EDL_OUT_DROGUE_MACH] = { "drogue_mach", "", "Mach number at the drogue deployment" },
    [EDL_OUT_DROGUE_SPEED] = { "drogue_speed", "m/s", "air speed at the drogue deployment" },
    [EDL_OUT_MAIN_TIME] = { "main_time", "s", "time of the main chute deployment" },
    [EDL_OUT_MAIN_SPEED] = { "main_speed", "m/s", "air speed at the main chute deployment" },
    [EDL_OUT_PEAK_ACCEL_ENTRY] = { "peak_accel_entry", "m/s^2", "peak acceleration before the drogue" },
    [EDL_OUT_PEAK_ACCEL_DROGUE] = { "peak_accel_drogue", "m/s^2", "peak acceleration under the drogue (its opening included)" },
    [EDL_OUT_PEAK_ACCEL_MAIN] = { "peak_accel_main", "m/s^2", "peak acceleration under the main chute (its opening included)" },
    [EDL_OUT_PEAK_Q_DROGUE] = { "peak_q_drogue", "Pa", "peak dynamic pressure under the drogue" },
    [EDL_OUT_PEAK_Q_MAIN] = { "peak_q_main", "Pa", "peak dynamic pressure under the main chute" },
    [EDL_OUT_DRIFT_NORTH] = { "drift_north_km", "km", "landing point minus the ground point of the drogue deployment, northward" },
    [EDL_OUT_DRIFT_EAST] = { "drift_east_km", "km", "the same, eastward" },
};

static const char *const s_statuses[] = { "landed", "skipped_out", "timeout" };

/* ---- the 1976 US Standard Atmosphere (NOAA/NASA/USAF, 1976, Sec. 1.2-1.3) */

#define US76_R0 6356766.0      /* m, effective Earth radius for geopotential */
#define US76_G0 9.80665        /* m/s^2 */
#define US76_M0 28.9644        /* kg/kmol, sea-level mean molar mass */
#define US76_RSTAR 8314.32     /* J/(kmol K) */
#define US76_GAMMA 1.4

/* Layer bases: geopotential altitude (m), molecular-scale temperature (K),
 * lapse rate (K/m) and pressure (Pa), the standard's Table 4 values. */
static const double s_us76[8][4] = {
    { 0.0, 288.15, -0.0065, 101325.0 },
    { 11000.0, 216.65, 0.0, 22632.06 },
    { 20000.0, 216.65, 0.001, 5474.889 },
    { 32000.0, 228.65, 0.0028, 868.0187 },
    { 47000.0, 270.65, 0.0, 110.9063 },
    { 51000.0, 270.65, -0.0028, 66.93887 },
    { 71000.0, 214.65, -0.002, 3.956420 },
    { 84852.0, 186.946, 0.0, 0.3733836 },
};

void edl_us76(double z, double *rho, double *sound)
{
    double H = US76_R0 * z / (US76_R0 + z);
    int b = 0;
    while (b < 7 && H >= s_us76[b + 1][0])
        b++;
    double Hb = s_us76[b][0], Tb = s_us76[b][1], L = s_us76[b][2], Pb = s_us76[b][3];
    double gmr = US76_G0 * US76_M0 / US76_RSTAR;
    double T, P;
    if (L == 0.0) {
        T = Tb;
        P = Pb * exp(-gmr * (H - Hb) / Tb);
    } else {
        T = Tb + L * (H - Hb);
        P = Pb * pow(Tb / T, gmr / L);
    }
    *rho = P * US76_M0 / (US76_RSTAR * T);
    *sound = sqrt(US76_GAMMA * US76_RSTAR * T / US76_M0);
}

/* The wind profile's shape: the 1/7 power law of the surface layer up to
 * 1 km, then linear to three times that at 12 km (a mid-latitude jet
 * stream level) and back to one at 20 km, constant above. */
double edl_wind_profile(double z)
{
    if (z <= 0.0)
        return 0.0;
    if (z < 1000.0)
        return pow(z / 1000.0, 1.0 / 7.0);
    if (z < 12000.0)
        return 1.0 + 2.0 * (z - 1000.0) / 11000.0;
    if (z < 20000.0)
        return 3.0 - 2.0 * (z - 12000.0) / 8000.0;
    return 1.0;
}

/* ---- the flight */

typedef struct {
    double R0, mu, omega, rho0, hs, dscale;
    int atm, winds, chutes;
    double mass, cda[3];         /* drag area Cd*A per phase, m^2 */
    double wspeed, wsin, wcos;   /* wind speed, sin/cos of its from-direction */
    double drogue_mach, main_alt, dt, tmax;
} edl_env;

typedef struct {
    double air[3];  /* velocity relative to the air */
    double alt, s, q, mach;
} edl_air;

static double s_norm(const double x[3])
{
    return sqrt((x[0] * x[0] + x[1] * x[1]) + x[2] * x[2]);
}

/* The air around the vehicle at (p, v): relative velocity, altitude, speed,
 * dynamic pressure and (mach set) the Mach number, else NaN; *rho gets the
 * density. The exponential atmosphere takes its speed of sound from US76. */
static void s_air_at(const edl_env *e, const double p[3], const double v[3],
                     int mach, edl_air *a, double *rho)
{
    double r = s_norm(p), sound = NAN, r76;
    a->alt = r - e->R0;
    if (e->atm == EDL_ATM_US76) {
        edl_us76(a->alt, rho, &sound);
        *rho *= e->dscale;
    } else {
        if (mach)
            edl_us76(a->alt, &r76, &sound);
        *rho = e->rho0 * exp(-a->alt / e->hs);
    }
    a->air[0] = v[0] + e->omega * p[1];
    a->air[1] = v[1] - e->omega * p[0];
    a->air[2] = v[2];
    if (e->winds != EDL_WINDS_OFF && e->wspeed != 0.0) {
        double w = e->wspeed * (e->winds == EDL_WINDS_PROFILE ? edl_wind_profile(a->alt) : 1.0);
        double rxy = hypot(p[0], p[1]);
        double cl = rxy > 0 ? p[0] / rxy : 1.0, sl = rxy > 0 ? p[1] / rxy : 0.0;
        double cb = rxy / r, sb = p[2] / r;
        /* east (-sl, cl, 0), north (-sb cl, -sb sl, cb); the wind blows
         * towards -(sin d east + cos d north) */
        double we = -w * e->wsin, wn = -w * e->wcos;
        a->air[0] -= -we * sl - wn * sb * cl;
        a->air[1] -= we * cl - wn * sb * sl;
        a->air[2] -= wn * cb;
    }
    a->s = s_norm(a->air);
    a->q = 0.5 * *rho * a->s * a->s;
    a->mach = a->s / sound;
}

static void s_air(const edl_env *e, const double p[3], const double v[3], edl_air *a,
                  double *rho)
{
    s_air_at(e, p, v, 1, a, rho);
}

static void s_accel(const edl_env *e, int phase, const double p[3],
                    const double v[3], double acc[3], edl_air *air)
{
    double rho, r = s_norm(p);
    s_air_at(e, p, v, 0, air, &rho);
    double g = e->mu / ((r * r) * r);
    double d = air->s > 0 ? air->q * e->cda[phase] / (e->mass * air->s) : 0.0;
    for (int i = 0; i < 3; i++)
        acc[i] = -(g * p[i] + d * air->air[i]);
}

/* One rk4 step of length h from (p, v), k1v the acceleration at (p, v). */
static void s_rk4_step(const edl_env *e, int phase, const double p[3],
                       const double v[3], const double k1v[3], double h, double pn[3],
                       double vn[3])
{
    double k2p[3], k2v[3], k3p[3], k3v[3], k4p[3], k4v[3], tp[3];
    edl_air a;
    int i;

    for (i = 0; i < 3; i++) { tp[i] = p[i] + 0.5 * h * v[i]; k2p[i] = v[i] + 0.5 * h * k1v[i]; }
    s_accel(e, phase, tp, k2p, k2v, &a);
    for (i = 0; i < 3; i++) { tp[i] = p[i] + 0.5 * h * k2p[i]; k3p[i] = v[i] + 0.5 * h * k2v[i]; }
    s_accel(e, phase, tp, k3p, k3v, &a);
    for (i = 0; i < 3; i++) { tp[i] = p[i] + h * k3p[i]; k4p[i] = v[i] + h * k3v[i]; }
    s_accel(e, phase, tp, k4p, k4v, &a);
    for (i = 0; i < 3; i++) {
        pn[i] = p[i] + h / 6.0 * (v[i] + 2.0 * k2p[i] + 2.0 * k3p[i] + k4p[i]);
        vn[i] = v[i] + h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
    }
}

enum { EV_NONE, EV_LAND, EV_DROGUE, EV_MAIN };

/* The event function of ev for the air a: positive before, <= 0 once it
 * has happened. */
static double s_event(const edl_env *e, int ev, const edl_air *a)
{
    switch (ev) {
    case EV_LAND: return a->alt;
    case EV_DROGUE: return a->mach - e->drogue_mach;
    default: return a->alt - e->main_alt;
    }
}

/* The shortest step length in (0, dt] after which ev has happened, by
 * bisection (the event happened at dt); k1v the acceleration at (p, v). */
static double s_locate(const edl_env *e, int phase, int ev, const double p[3],
                       const double v[3], const double k1v[3])
{
    double lo = 0.0, hi = e->dt, pn[3], vn[3], rho;
    edl_air a;
    for (int it = 0; it < 200 && hi - lo > 1e-12 * e->dt; it++) {
        double mid = 0.5 * (lo + hi);
        s_rk4_step(e, phase, p, v, k1v, mid, pn, vn);
        s_air(e, pn, vn, &a, &rho);
        if (s_event(e, ev, &a) <= 0.0) hi = mid; else lo = mid;
    }
    return hi;
}

/* Earth-fixed latitude and longitude (deg) of p at time t. */
static void s_ground(const edl_env *e, const double p[3], double t, double *lat,
                     double *lon)
{
    double r = s_norm(p);
    *lat = 90.0 - acos(p[2] / r) / DEG;
    double l = atan2(p[1], p[0]) - e->omega * t;
    l = remainder(l, 2.0 * M_PI);
    *lon = l / DEG;
}

static void s_init(const double *in, edl_env *e, double p[3], double v[3])
{
    e->R0 = in[FL_EARTH_RADIUS];
    e->mu = in[FL_G0] * e->R0 * e->R0;
    e->omega = (int)in[EDL_ROTATION] == EDL_ON ? in[EDL_OMEGA] : 0.0;
    e->rho0 = in[FL_DENSITY];
    e->hs = in[FL_SCALE_HEIGHT];
    e->dscale = in[FL_DENSITY] / 1.225;
    e->atm = (int)in[EDL_ATMOSPHERE];
    e->winds = (int)in[EDL_WINDS];
    e->chutes = (int)in[EDL_CHUTES] == EDL_ON;
    e->mass = in[FL_MASS];
    /* Eq. (3.16): the drag areas of what is deployed add up; the drogue is
     * released when the main chute opens. */
    e->cda[0] = in[FL_DRAG] * in[FL_REF_AREA];
    e->cda[1] = e->cda[0] + in[EDL_DROGUE_CD] * in[EDL_DROGUE_AREA];
    e->cda[2] = e->cda[0] + in[EDL_MAIN_CD] * in[EDL_MAIN_AREA];
    e->wspeed = in[EDL_WIND_SPEED];
    e->wsin = sin(in[EDL_WIND_DIR] * DEG);
    e->wcos = cos(in[EDL_WIND_DIR] * DEG);
    e->drogue_mach = in[EDL_DROGUE_MACH];
    e->main_alt = in[EDL_MAIN_ALTITUDE];
    e->dt = in[EDL_DT];
    e->tmax = in[EDL_MAX_TIME];
    if (flight_is_cartesian(in)) {
        for (int i = 0; i < 3; i++) {
            p[i] = in[FL_POS_X + i];
            v[i] = in[FL_VEL_X + i];
        }
    } else {
        flight_initial_state(in, p, v);
    }
}

static int s_run(const double *in, double *out)
{
    edl_env e;
    double p[3], v[3], t = 0.0, peak_a = 0.0, peak_q = 0.0;
    double pa[3] = { 0.0, 0.0, 0.0 }, pq[3] = { 0.0, 0.0, 0.0 };
    double dlat = NAN, dlon = NAN;
    int phase = 0, status = FL_TIMEOUT;

    s_init(in, &e, p, v);
    for (int i = 0; i < EDL_NOUTPUTS; i++)
        out[i] = NAN;
    for (;;) {
        double acc[3], pn[3], vn[3], a_now;
        edl_air air;
        int ev = EV_NONE;

        s_accel(&e, phase, p, v, acc, &air);
        a_now = s_norm(acc);
        peak_a = fmax(peak_a, a_now);
        peak_q = fmax(peak_q, air.q);
        pa[phase] = fmax(pa[phase], a_now);
        pq[phase] = fmax(pq[phase], air.q);
        if (t >= e.tmax)
            break;

        s_rk4_step(&e, phase, p, v, acc, e.dt, pn, vn);
        if (s_norm(pn) >= FL_SKIP_RADIUS) {
            t += e.dt;
            status = FL_SKIPPED_OUT;
            break;
        }
        /* The earliest of the events this step crosses. */
        edl_air an;
        double h = e.dt, rho;
        int cand[3] = { EV_LAND, EV_NONE, EV_NONE };
        if (e.chutes && phase == 0)
            cand[1] = EV_DROGUE;
        if (e.chutes && phase < 2)
            cand[2] = EV_MAIN;
        s_air(&e, pn, vn, &an, &rho);
        for (int c = 0; c < 3; c++) {
            if (cand[c] == EV_NONE || s_event(&e, cand[c], &an) > 0.0)
                continue;
            edl_air a0;
            s_air(&e, p, v, &a0, &rho);
            if (s_event(&e, cand[c], &a0) <= 0.0) {
                h = 0.0; /* already past it at the step's start */
                ev = cand[c];
                break;
            }
            double hc = s_locate(&e, phase, cand[c], p, v, acc);
            if (ev == EV_NONE || hc < h) {
                h = hc;
                ev = cand[c];
            }
        }
        if (ev != EV_NONE && h > 0.0)
            s_rk4_step(&e, phase, p, v, acc, h, pn, vn);
        else if (ev != EV_NONE)
            memcpy(pn, p, sizeof pn), memcpy(vn, v, sizeof vn);
        memcpy(p, pn, sizeof pn);
        memcpy(v, vn, sizeof vn);
        t += h;
        if (ev == EV_LAND) {
            status = FL_LANDED;
            break;
        }
        if (ev == EV_DROGUE || ev == EV_MAIN) {
            s_air(&e, p, v, &air, &rho);
            if (ev == EV_DROGUE || phase == 0) {
                /* A main deployment straight from the entry phase (Mach
                 * drogue_mach never reached above main_altitude) also
                 * marks where the chute phase began. */
                s_ground(&e, p, t, &dlat, &dlon);
                if (ev == EV_DROGUE) {
                    out[EDL_OUT_DROGUE_TIME] = t;
                    out[EDL_OUT_DROGUE_ALTITUDE] = air.alt;
                    out[EDL_OUT_DROGUE_MACH] = air.mach;
                    out[EDL_OUT_DROGUE_SPEED] = air.s;
                }
            }
            if (ev == EV_MAIN) {
                out[EDL_OUT_MAIN_TIME] = t;
                out[EDL_OUT_MAIN_SPEED] = air.s;
            }
            phase = ev == EV_DROGUE ? 1 : 2;
        }
    }

    out[EDL_OUT_FLIGHT_TIME] = t;
    out[EDL_OUT_PEAK_ACCEL] = peak_a;
    out[EDL_OUT_PEAK_G] = peak_a / in[FL_G0];
    out[EDL_OUT_PEAK_Q] = peak_q;
    out[EDL_OUT_PEAK_ACCEL_ENTRY] = pa[0];
    if (e.chutes) {
        out[EDL_OUT_PEAK_ACCEL_DROGUE] = isnan(out[EDL_OUT_DROGUE_TIME]) ? NAN : pa[1];
        out[EDL_OUT_PEAK_Q_DROGUE] = isnan(out[EDL_OUT_DROGUE_TIME]) ? NAN : pq[1];
        out[EDL_OUT_PEAK_ACCEL_MAIN] = isnan(out[EDL_OUT_MAIN_TIME]) ? NAN : pa[2];
        out[EDL_OUT_PEAK_Q_MAIN] = isnan(out[EDL_OUT_MAIN_TIME]) ? NAN : pq[2];
    }
    if (status == FL_LANDED) {
        double lat, lon;
        s_ground(&e, p, t, &lat, &lon);
        out[EDL_OUT_LATITUDE] = lat;
        out[EDL_OUT_LONGITUDE] = lon;
        double g[3] = { v[0] + e.omega * p[1], v[1] - e.omega * p[0], v[2] };
        out[EDL_OUT_IMPACT_SPEED] = s_norm(g);
        if (!isnan(dlat)) {
            double dl = remainder((lon - dlon) * DEG, 2.0 * M_PI);
            out[EDL_OUT_DRIFT_NORTH] = e.R0 * (lat - dlat) * DEG / 1000.0;
            out[EDL_OUT_DRIFT_EAST] = e.R0 * cos(0.5 * (lat + dlat) * DEG) * dl / 1000.0;
        }
    }
    return status;
}

static void s_run_batch(size_t n, const double *in, double *out, int *status)
{
    for (size_t i = 0; i < n; i++)
        status[i] = s_run(in + i * EDL_NPARAMS, out + i * EDL_NOUTPUTS);
}

static int s_check(const double *in, char *err, size_t errlen)
{
    int rc = flight_check_shared(in, s_params, EDL_NPARAMS, err, errlen);
    if (rc != TS_OK)
        return rc;
#define RANGE(idx, cond, what) FL_RANGE(s_params, in, err, errlen, idx, cond, what)
#define CHOICE(idx, n) RANGE(idx, in[idx] >= 0 && in[idx] < (n) && in[idx] == floor(in[idx]), \
                             "one of its choices (see tsimoa fly --model lifesat_edl --help)")
    RANGE(EDL_DT, in[EDL_DT] > 0, "> 0 s");
    RANGE(EDL_MAX_TIME, in[EDL_MAX_TIME] > 0, "> 0 s");
    RANGE(EDL_DT, in[EDL_MAX_TIME] / in[EDL_DT] <= 1e8,
          "at least max_time / 1e8 (at most 1e8 steps per flight)");
    RANGE(EDL_DT, in[EDL_DT] <= in[EDL_MAX_TIME],
          "at most max_time (one step no longer than the whole flight allowed)");
    CHOICE(EDL_ATMOSPHERE, 2);
    CHOICE(EDL_CHUTES, 2);
    CHOICE(EDL_WINDS, 3);
    CHOICE(EDL_ROTATION, 2);
    RANGE(EDL_DROGUE_MACH, in[EDL_DROGUE_MACH] > 0, "> 0");
    RANGE(EDL_DROGUE_CD, in[EDL_DROGUE_CD] > 0, "> 0");
    RANGE(EDL_DROGUE_AREA, in[EDL_DROGUE_AREA] > 0, "> 0 m^2");
    RANGE(EDL_MAIN_ALTITUDE, in[EDL_MAIN_ALTITUDE] >= 0, ">= 0 m");
    RANGE(EDL_MAIN_CD, in[EDL_MAIN_CD] > 0, "> 0");
    RANGE(EDL_MAIN_AREA, in[EDL_MAIN_AREA] > 0, "> 0 m^2");
    RANGE(EDL_WIND_SPEED, in[EDL_WIND_SPEED] >= 0 && in[EDL_WIND_SPEED] <= 200,
          "within 0..200 m/s");
    RANGE(EDL_WIND_DIR, fabs(in[EDL_WIND_DIR]) <= 720, "within -720..720 deg");
    RANGE(EDL_OMEGA, fabs(in[EDL_OMEGA]) <= 1e-3, "within -1e-3..1e-3 rad/s");
#undef CHOICE
#undef RANGE
    return TS_OK;
}

int edl_has_lifesat_state(const model_t *m)
{
    return m == &flight_model || m == &edl_model;
}

const model_t edl_model = {
    .name = "lifesat_edl",
    .help = "LifeSat entry, descent and landing refined: drogue and main chutes, winds, "
            "Earth rotation, 1976 US Standard Atmosphere, rk4 with located events",
    .nparams = EDL_NPARAMS,
    .params = s_params,
    .noutputs = EDL_NOUTPUTS,
    .outputs = s_outputs,
    .nstatuses = 3,
    .statuses = s_statuses,
    .check = s_check,
    .run = s_run,
    .run_batch = s_run_batch,
};
