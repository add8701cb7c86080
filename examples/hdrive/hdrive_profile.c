/*
 * hdrive_profile.c - movement profiles of the beam (u_1 = y_LM) and the arm (u_2 = phi_RM),
 * like the paper's Figs 17-18, plus an optional small motion of the platform.
 *
 * Each move is rest-to-rest, so position, velocity and acceleration are continuous across
 * moves and rests; everything is evaluated in closed form, no integration.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hdrive_demo.h"

static const double pi = 3.14159265358979323846;

void hdrive_profile_default(hdrive_profile *p)
{
    memset(p, 0, sizeof *p);
    p->kind = HDRIVE_PROFILE_QUINTIC;
    p->accel_fraction = 1.0 / 3.0;
    p->jerk_fraction = 0.5;
    /* beam: 100 mm stroke centred on the platform (the 300 mm plate leaves room for it;
     * assumed, the paper's Fig 17 gives the shape, not the numbers) */
    p->beam.start = -0.05;
    p->beam.stroke = 0.10;
    p->beam.time = 0.5;
    p->beam.delay = 0.0;
    /* arm: a quarter turn, starting halfway through the beam's move so that the two
     * axes' reactions overlap in part (assumed) */
    p->arm.start = -pi / 4.0;
    p->arm.stroke = pi / 2.0;
    p->arm.time = 0.5;
    p->arm.delay = 0.25;
    p->dwell = 0.25;
    p->reps = 2;
    /* general case: a slow hover motion of 1 mm / 1 mrad, distinct frequencies so that
     * no two coordinates move in step */
    static const double amp[6] = {1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3};
    static const double freq[6] = {0.5, 0.7, 1.1, 1.3, 1.7, 1.9};
    static const double phase[6] = {0.0, 0.5, 1.0, 1.5, 2.0, 2.5};
    memcpy(p->platform_amp, amp, sizeof amp);
    memcpy(p->platform_freq, freq, sizeof freq);
    memcpy(p->platform_phase, phase, sizeof phase);
}

static int fail(char *why, size_t n, const char *msg)
{
    if (why && n > 0)
        snprintf(why, n, "%s", msg);
    return -1;
}

static int axis_ok(const hdrive_axis_move *m)
{
    return isfinite(m->start) && isfinite(m->stroke) && isfinite(m->time) && m->time > 0.0 &&
           isfinite(m->delay) && m->delay >= 0.0;
}

int hdrive_profile_check(const hdrive_profile *p, char *why, size_t why_size)
{
    if (!p)
        return fail(why, why_size, "no profile");
    if (p->kind != HDRIVE_PROFILE_QUINTIC && p->kind != HDRIVE_PROFILE_JERK)
        return fail(why, why_size, "unknown profile kind");
    if (!(p->accel_fraction > 0.0 && p->accel_fraction <= 0.5))
        return fail(why, why_size, "accel_fraction must be in (0, 0.5]");
    if (!(p->jerk_fraction > 0.0 && p->jerk_fraction <= 1.0))
        return fail(why, why_size, "jerk_fraction must be in (0, 1]");
    if (!axis_ok(&p->beam))
        return fail(why, why_size, "beam move: finite start and stroke, time > 0, delay >= 0");
    if (!axis_ok(&p->arm))
        return fail(why, why_size, "arm move: finite start and stroke, time > 0, delay >= 0");
    if (!(isfinite(p->dwell) && p->dwell >= 0.0))
        return fail(why, why_size, "dwell must be >= 0");
    if (p->reps < 1)
        return fail(why, why_size, "reps must be >= 1");
    for (int i = 0; i < 6; i++)
        if (!isfinite(p->platform_amp[i]) || !isfinite(p->platform_freq[i]) ||
            !isfinite(p->platform_phase[i]))
            return fail(why, why_size, "platform motion: non-finite amplitude/frequency/phase");
    return 0;
}

static double half_cycle(const hdrive_profile *p)
{
    return fmax(p->beam.delay + p->beam.time, p->arm.delay + p->arm.time) + p->dwell;
}

double hdrive_profile_duration(const hdrive_profile *p)
{
    return p->dwell + 2.0 * p->reps * half_cycle(p);
}

/* quintic s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its derivatives, scaled to D and T */
static void quintic(double D, double T, double t, double s[3])
{
    const double iT = 1.0 / T;   /* one division: the profile is evaluated a million times */
    const double u = t * iT;
    const double u2 = u * u;
    s[0] = D * u2 * u * (10.0 + u * (-15.0 + 6.0 * u));
    s[1] = D * iT * u2 * (30.0 + u * (-60.0 + 30.0 * u));
    s[2] = D * iT * iT * u * (60.0 + u * (-180.0 + 120.0 * u));
}

/* Segment times and levels of the symmetric 7-segment s-curve: accelerating time
 * Ta = alpha T with jerk ramps tj = beta Ta / 2, cruise T - 2 Ta. The accelerating phase
 * covers V Ta / 2 by symmetry, so D = V (T - Ta), V = A (Ta - tj), J = A / tj. */
typedef struct scurve {
    double dur[7];
    double jerk[7];
    double A, J, V;
} scurve;

static void scurve_plan(double alpha, double beta, double D, double T, scurve *c)
{
    const double Ta = alpha * T;
    const double tj = 0.5 * beta * Ta;
    c->V = D / (T - Ta);
    c->A = c->V / (Ta - tj);
    c->J = c->A / tj;
    const double d[7] = {tj, Ta - 2.0 * tj, tj, T - 2.0 * Ta, tj, Ta - 2.0 * tj, tj};
    const double j[7] = {c->J, 0.0, -c->J, 0.0, -c->J, 0.0, c->J};
    memcpy(c->dur, d, sizeof d);
    memcpy(c->jerk, j, sizeof j);
}

static void scurve_eval(double alpha, double beta, double D, double T, double t, double s[3])
{
    scurve c;
    scurve_plan(alpha, beta, D, T, &c);
    /* walk the segments, carrying the state at each boundary in closed form */
    double x = 0.0, v = 0.0, a = 0.0;
    for (int k = 0; k < 7; k++) {
        const double j = c.jerk[k];
        const double h = t < c.dur[k] ? t : c.dur[k];
        const double xe = x + h * (v + h * (0.5 * a + h * j / 6.0));
        const double ve = v + h * (a + 0.5 * h * j);
        const double ae = a + h * j;
        if (t <= c.dur[k]) {
            s[0] = xe;
            s[1] = ve;
            s[2] = ae;
            return;
        }
        x = xe;
        v = ve;
        a = ae;
        t -= c.dur[k];
    }
    s[0] = D;
    s[1] = 0.0;
    s[2] = 0.0;
}

void hdrive_move_eval(hdrive_profile_kind kind, double accel_fraction, double jerk_fraction,
                      double D, double T, double t, double s[3])
{
    if (t <= 0.0) {
        s[0] = s[1] = s[2] = 0.0;
        return;
    }
    if (t >= T) {
        s[0] = D;
        s[1] = s[2] = 0.0;
        return;
    }
    if (kind == HDRIVE_PROFILE_JERK)
        scurve_eval(accel_fraction, jerk_fraction, D, T, t, s);
    else
        quintic(D, T, t, s);
}

void hdrive_move_peaks(hdrive_profile_kind kind, double accel_fraction, double jerk_fraction,
                       double D, double T, double *peak_accel, double *peak_jerk)
{
    double A, J;
    if (kind == HDRIVE_PROFILE_JERK) {
        scurve c;
        scurve_plan(accel_fraction, jerk_fraction, D, T, &c);
        A = c.A;
        J = c.J;
    } else {
        /* s'' = 0 where 360 u^2 - 360 u + 60 = 0: u = 1/2 -+ sqrt(3)/6, |s''| = 10 sqrt(3)/3 */
        A = 10.0 * sqrt(3.0) / 3.0 * D / (T * T);
        J = 60.0 * D / (T * T * T);
    }
    if (peak_accel)
        *peak_accel = fabs(A);
    if (peak_jerk)
        *peak_jerk = fabs(J);
}

/* one axis: rests, then forward and backward moves in alternate half cycles */
static void axis_eval(const hdrive_profile *p, const hdrive_axis_move *m, double t, double s[3])
{
    const double th = half_cycle(p);
    const double tr = t - p->dwell;
    double k = tr > 0.0 ? floor(tr / th) : 0.0;
    if (k > 2.0 * p->reps - 1.0)
        k = 2.0 * p->reps - 1.0;   /* after the last half cycle: its end state holds */
    double mv[3];
    hdrive_move_eval(p->kind, p->accel_fraction, p->jerk_fraction, m->stroke, m->time,
                     tr - k * th - m->delay, mv);
    if (((long)k & 1) == 0) {   /* k is a whole number in [0, 2 reps) */
        s[0] = m->start + mv[0];
        s[1] = mv[1];
        s[2] = mv[2];
    } else {
        s[0] = m->start + m->stroke - mv[0];
        s[1] = -mv[1];
        s[2] = -mv[2];
    }
}

void hdrive_profile_eval(const hdrive_profile *p, double t, double q[HDRIVE_NQ],
                         double qd[HDRIVE_NQ], double qdd[HDRIVE_NQ])
{
    double v[3][HDRIVE_NQ];
    memset(v, 0, sizeof v);
    if (p->platform_motion) {
        for (int i = 0; i < 6; i++) {
            const double w = 2.0 * pi * p->platform_freq[i];
            const double a = p->platform_amp[i];
            const double arg = w * t + p->platform_phase[i];
            const double sn = sin(arg), cs = cos(arg);   /* one sincos call */
            v[0][i] = a * sn;
            v[1][i] = a * w * cs;
            v[2][i] = -w * w * v[0][i];
        }
    }
    double s[3];
    axis_eval(p, &p->beam, t, s);
    for (int k = 0; k < 3; k++)
        v[k][HDRIVE_YLM] = s[k];
    axis_eval(p, &p->arm, t, s);
    for (int k = 0; k < 3; k++)
        v[k][HDRIVE_PHIRM] = s[k];
    if (q)
        memcpy(q, v[0], sizeof v[0]);
    if (qd)
        memcpy(qd, v[1], sizeof v[1]);
    if (qdd)
        memcpy(qdd, v[2], sizeof v[2]);
}
