/*
 * test_hdrive_demo.c - the H-drive demonstration's pieces: movement profiles (derivatives by
 * finite differences, boundary values, peaks in closed form), friction as an internal force,
 * motor currents and limits on hand cases, the Butterworth filter's defining properties,
 * the CSV writer, and a hand-derived wrench for the beam accelerating on a fixed platform.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "hdrive/hdrive_demo.h"

static const double pi = 3.14159265358979323846;

/* ---- small helpers (own code, independent of the example) -------------------------------- */

/* |a - b| <= rtol * max(floor, |a|, |b|) */
static int close_to(double a, double b, double rtol, double floor)
{
    const double s = fmax(floor, fmax(fabs(a), fabs(b)));
    return fabs(a - b) <= rtol * s;
}

static void assert_close(const char *what, double a, double b, double rtol, double floor)
{
    if (!close_to(a, b, rtol, floor)) {
        printf("%s: %.17g vs %.17g (diff %.3g, rtol %.3g, floor %.3g)\n", what, a, b,
               fabs(a - b), rtol, floor);
        fail();
    }
}

static void assert_vec_close(const char *what, const double *a, const double *b, int n,
                             double rtol, double floor)
{
    /* scale: the largest entry of either vector (or floor) */
    double s = floor;
    for (int i = 0; i < n; i++)
        s = fmax(s, fmax(fabs(a[i]), fabs(b[i])));
    for (int i = 0; i < n; i++)
        if (fabs(a[i] - b[i]) > rtol * s) {
            printf("%s[%d]: %.17g vs %.17g (scale %.3g, rtol %.3g)\n", what, i, a[i], b[i], s,
                   rtol);
            fail();
        }
}

static double lcg(unsigned *s)
{
    *s = *s * 1664525u + 1013904223u;
    return (*s >> 8) / 16777216.0;
}

static void cross3(double o[3], const double a[3], const double b[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

/* 4th-order central difference of f(t), using values at t -+ h, t -+ 2h */
static double fd4(double fm2, double fm1, double fp1, double fp2, double h)
{
    return (fm2 - 8.0 * fm1 + 8.0 * fp1 - fp2) / (12.0 * h);
}

/* ---- profiles ----------------------------------------------------------------------------- */

static void test_quintic_move(void **state)
{
    (void)state;
    const double D = 0.137, T = 0.61;
    double s[3];
    hdrive_move_eval(HDRIVE_PROFILE_QUINTIC, 0.3, 0.5, D, T, -0.1, s);
    assert_true(s[0] == 0.0 && s[1] == 0.0 && s[2] == 0.0);
    hdrive_move_eval(HDRIVE_PROFILE_QUINTIC, 0.3, 0.5, D, T, T + 0.1, s);
    assert_true(s[0] == D && s[1] == 0.0 && s[2] == 0.0);
    /* midpoint: half way, the peak velocity 15 D / (8 T), zero acceleration */
    hdrive_move_eval(HDRIVE_PROFILE_QUINTIC, 0.3, 0.5, D, T, 0.5 * T, s);
    assert_close("s(T/2)", s[0], 0.5 * D, 1e-14, 0.0);
    assert_close("s'(T/2)", s[1], 15.0 * D / (8.0 * T), 1e-14, 0.0);
    assert_close("s''(T/2)", s[2], 0.0, 1e-13, D / (T * T));
    /* just inside the ends the move is continuous with rest: s ~ 10 D u^3 */
    const double e = 1e-4;
    hdrive_move_eval(HDRIVE_PROFILE_QUINTIC, 0.3, 0.5, D, T, e * T, s);
    assert_close("s(eps)", s[0], D * (10 * e * e * e - 15 * pow(e, 4) + 6 * pow(e, 5)), 1e-13,
                 0.0);
    /* peak acceleration at u = 1/2 - sqrt(3)/6, value 10 sqrt(3)/3 D/T^2; jerk 60 D/T^3 */
    double A, J;
    hdrive_move_peaks(HDRIVE_PROFILE_QUINTIC, 0.3, 0.5, D, T, &A, &J);
    hdrive_move_eval(HDRIVE_PROFILE_QUINTIC, 0.3, 0.5, D, T, (0.5 - sqrt(3.0) / 6.0) * T, s);
    assert_close("peak accel", s[2], A, 1e-13, 0.0);
    assert_close("peak accel hand", A, 5.773502691896258 * D / (T * T), 1e-13, 0.0);
    assert_close("peak jerk", J, 60.0 * D / (T * T * T), 1e-14, 0.0);
}

/* segment boundaries of the s-curve, written out independently of hdrive_profile.c */
static void scurve_bounds(double alpha, double beta, double T, double b[8])
{
    const double Ta = alpha * T, tj = 0.5 * beta * Ta;
    b[0] = 0.0;
    b[1] = tj;
    b[2] = Ta - tj;
    b[3] = Ta;
    b[4] = T - Ta;
    b[5] = T - Ta + tj;
    b[6] = T - tj;
    b[7] = T;
}

static void test_jerk_move(void **state)
{
    (void)state;
    static const double cases[][2] = {{1.0 / 3.0, 0.5}, {0.5, 1.0}, {0.25, 0.2}, {0.5, 0.3}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        const double alpha = cases[c][0], beta = cases[c][1];
        const double D = -0.42, T = 0.8;   /* a negative move too */
        double s[3], b[8];
        scurve_bounds(alpha, beta, T, b);
        /* hand values: V = D / (T (1 - alpha)), A = V / (Ta - tj), J = A / tj */
        const double Ta = alpha * T, tj = 0.5 * beta * Ta;
        const double V = D / (T * (1.0 - alpha)), A = V / (Ta - tj), J = A / tj;
        double pa, pj;
        hdrive_move_peaks(HDRIVE_PROFILE_JERK, alpha, beta, D, T, &pa, &pj);
        assert_close("A", pa, fabs(A), 1e-13, 0.0);
        assert_close("J", pj, fabs(J), 1e-13, 0.0);
        /* at the end of the jerk ramp: a = A, v = A tj / 2, x = A tj^2 / 6 */
        hdrive_move_eval(HDRIVE_PROFILE_JERK, alpha, beta, D, T, b[1], s);
        assert_close("x(tj)", s[0], A * tj * tj / 6.0, 1e-12, 0.0);
        assert_close("v(tj)", s[1], 0.5 * A * tj, 1e-12, 0.0);
        assert_close("a(tj)", s[2], A, 1e-12, 0.0);
        /* end of accelerating: v = V, x = V Ta / 2 (symmetry), a = 0 */
        hdrive_move_eval(HDRIVE_PROFILE_JERK, alpha, beta, D, T, b[3], s);
        assert_close("x(Ta)", s[0], 0.5 * V * Ta, 1e-12, 0.0);
        assert_close("v(Ta)", s[1], V, 1e-12, 0.0);
        assert_close("a(Ta)", s[2], 0.0, 1e-12, fabs(A));
        /* midpoint: half the distance at full speed */
        hdrive_move_eval(HDRIVE_PROFILE_JERK, alpha, beta, D, T, 0.5 * T, s);
        assert_close("x(T/2)", s[0], 0.5 * D, 1e-12, 0.0);
        assert_close("v(T/2)", s[1], V, 1e-12, 0.0);
        /* arrives at rest: just before T the state tends to (D, 0, 0) like J (T-t)^3 / 6 */
        const double e = 1e-3 * T;   /* inside the last jerk ramp for every case here */
        hdrive_move_eval(HDRIVE_PROFILE_JERK, alpha, beta, D, T, T - e, s);
        assert_close("x(T-)", s[0], D - J * e * e * e / 6.0, 1e-12, 0.0);
        assert_close("v(T-)", s[1], 0.5 * J * e * e, 1e-10, 0.0);
        assert_close("a(T-)", s[2], -J * e, 1e-10, 0.0);
        /* inside each segment x is a cubic: a 4th-order difference is exact up to rounding */
        unsigned seed = 17u + (unsigned)c;
        for (int k = 0; k < 7; k++) {
            const double len = b[k + 1] - b[k];
            if (len <= 0.0)
                continue;
            for (int r = 0; r < 5; r++) {
                const double t = b[k] + (0.1 + 0.8 * lcg(&seed)) * len;
                const double h = 0.02 * len;
                double f[4][3];
                const double off[4] = {-2.0, -1.0, 1.0, 2.0};
                for (int i = 0; i < 4; i++)
                    hdrive_move_eval(HDRIVE_PROFILE_JERK, alpha, beta, D, T, t + off[i] * h,
                                     f[i]);
                hdrive_move_eval(HDRIVE_PROFILE_JERK, alpha, beta, D, T, t, s);
                assert_close("x' fd", fd4(f[0][0], f[1][0], f[2][0], f[3][0], h), s[1], 1e-10,
                             fabs(V));
                assert_close("v' fd", fd4(f[0][1], f[1][1], f[2][1], f[3][1], h), s[2], 1e-10,
                             fabs(A));
                /* and the jerk of this segment is +-J or 0 */
                const double jfd = fd4(f[0][2], f[1][2], f[2][2], f[3][2], h);
                const double jexp = (k == 0 || k == 6) ? J : (k == 2 || k == 4) ? -J : 0.0;
                assert_close("jerk fd", jfd, jexp, 1e-8, fabs(J));
            }
        }
        /* bounded jerk everywhere (across segment joints too): |a(t2) - a(t1)| <= J dt */
        double prev[3];
        const int N = 4000;
        hdrive_move_eval(HDRIVE_PROFILE_JERK, alpha, beta, D, T, 0.0, prev);
        for (int i = 1; i <= N; i++) {
            hdrive_move_eval(HDRIVE_PROFILE_JERK, alpha, beta, D, T, T * i / N, s);
            assert_true(fabs(s[2] - prev[2]) <= fabs(J) * T / N * (1.0 + 1e-9));
            assert_true(fabs(s[2]) <= fabs(A) * (1.0 + 1e-12));
            prev[0] = s[0];
            prev[2] = s[2];
        }
    }
}

static void test_profile_timeline(void **state)
{
    (void)state;
    hdrive_profile p;
    hdrive_profile_default(&p);
    assert_int_equal(hdrive_profile_check(&p, NULL, 0), 0);
    p.beam.time = 0.4;
    p.arm.time = 0.3;
    p.arm.delay = 0.2;
    p.dwell = 0.15;
    p.reps = 3;
    /* half cycle max(0.4, 0.5) + 0.15 = 0.65; total 0.15 + 6 * 0.65 = 4.05 */
    assert_close("duration", hdrive_profile_duration(&p), 4.05, 1e-14, 0.0);
    double q[8], qd[8], qdd[8];
    hdrive_profile_eval(&p, 0.0, q, qd, qdd);
    assert_close("beam at start", q[HDRIVE_YLM], p.beam.start, 1e-15, 1.0);
    assert_close("arm at start", q[HDRIVE_PHIRM], p.arm.start, 1e-15, 1.0);
    /* end of the first half cycle: both at start + stroke, at rest */
    hdrive_profile_eval(&p, 0.15 + 0.65 - 1e-9, q, qd, qdd);
    assert_close("beam forward", q[HDRIVE_YLM], p.beam.start + p.beam.stroke, 1e-12, 1.0);
    assert_close("arm forward", q[HDRIVE_PHIRM], p.arm.start + p.arm.stroke, 1e-12, 1.0);
    assert_true(qd[HDRIVE_YLM] == 0.0 && qdd[HDRIVE_PHIRM] == 0.0);
    /* in the second half, the arm moves back: at its midpoint, velocity -15 D / (8 T) */
    hdrive_profile_eval(&p, 0.15 + 0.65 + 0.2 + 0.15, q, qd, qdd);
    assert_close("arm back mid", q[HDRIVE_PHIRM], p.arm.start + 0.5 * p.arm.stroke, 1e-12, 1.0);
    assert_close("arm back rate", qd[HDRIVE_PHIRM], -15.0 * p.arm.stroke / (8.0 * 0.3), 1e-12,
                 0.0);
    /* after the end (and at it) everything is back at the start, at rest */
    hdrive_profile_eval(&p, 4.05, q, qd, qdd);
    assert_close("beam end", q[HDRIVE_YLM], p.beam.start, 1e-12, 1.0);
    hdrive_profile_eval(&p, 10.0, q, qd, qdd);
    assert_close("arm after", q[HDRIVE_PHIRM], p.arm.start, 1e-12, 1.0);
    for (int i = 0; i < 8; i++)
        assert_true(qd[i] == 0.0 && qdd[i] == 0.0 && (i >= 6 || q[i] == 0.0));
    /* bad values are refused */
    p.reps = 0;
    assert_int_equal(hdrive_profile_check(&p, NULL, 0), -1);
    p.reps = 1;
    p.accel_fraction = 0.6;
    char why[128];
    assert_int_equal(hdrive_profile_check(&p, why, sizeof why), -1);
    assert_true(strstr(why, "accel_fraction") != NULL);
}

/* finite differences of q and qd along the whole profile, away from the moves' ends where
 * the quintic's jerk jumps (there a difference stencil would straddle the jump) */
static void test_profile_derivatives(void **state)
{
    (void)state;
    for (int kind = 0; kind < 2; kind++) {
        hdrive_profile p;
        hdrive_profile_default(&p);
        p.kind = kind ? HDRIVE_PROFILE_JERK : HDRIVE_PROFILE_QUINTIC;
        p.platform_motion = 1;
        const double T = hdrive_profile_duration(&p);
        const double th = (T - p.dwell) / (2.0 * p.reps);
        /* every time where the profile's pieces join: move starts and ends, and for the jerk
         * profile its segment joints */
        double joints[64][2];
        int nj = 0;
        const hdrive_axis_move *ax[2] = {&p.beam, &p.arm};
        for (int a = 0; a < 2; a++) {
            joints[nj][0] = ax[a]->delay;
            joints[nj][1] = ax[a]->time;
            nj++;
        }
        unsigned seed = 99u;
        int tested = 0;
        const double h = 1e-4;
        for (int r = 0; r < 400; r++) {
            const double t = T * lcg(&seed);
            int near = 0;
            const double tl = fmod(t - p.dwell + 10.0 * th, th);   /* time in its half cycle */
            for (int a = 0; a < nj; a++) {
                double b[8];
                scurve_bounds(p.accel_fraction, p.jerk_fraction, joints[a][1], b);
                for (int k = 0; k < 8; k++) {
                    const double tb = joints[a][0] + (kind ? b[k] : (k == 0 ? 0.0 : joints[a][1]));
                    if (fabs(tl - tb) < 3.0 * h || fabs(tl - tb - th) < 3.0 * h ||
                        fabs(tl - tb + th) < 3.0 * h)
                        near = 1;
                }
            }
            if (near || t < 3.0 * h || t > T - 3.0 * h)
                continue;
            double f[4][3][8], q[8], qd[8], qdd[8];
            const double off[4] = {-2.0, -1.0, 1.0, 2.0};
            for (int i = 0; i < 4; i++)
                hdrive_profile_eval(&p, t + off[i] * h, f[i][0], f[i][1], f[i][2]);
            hdrive_profile_eval(&p, t, q, qd, qdd);
            for (int c = 0; c < 8; c++) {
                /* scales: the largest rate and acceleration of each coordinate */
                const double vs = c < 6 ? 2 * pi * p.platform_freq[c] * p.platform_amp[c]
                                        : (c == 6 ? 0.3 : 5.0);
                const double as = c < 6 ? 2 * pi * p.platform_freq[c] * vs : (c == 6 ? 3.0 : 40.0);
                assert_close("qd fd", fd4(f[0][0][c], f[1][0][c], f[2][0][c], f[3][0][c], h), qd[c],
                             1e-9, vs);
                assert_close("qdd fd", fd4(f[0][1][c], f[1][1][c], f[2][1][c], f[3][1][c], h),
                             qdd[c], 1e-9, as);
            }
            tested++;
        }
        assert_true(tested > 300);
    }
}

/* ---- model-based checks ------------------------------------------------------------------- */

typedef struct fixture {
    hdrive_params p;
    mbd_model *model;
    mbd_data *data;
    hdrive_sensor sensor;
} fixture;

static int setup(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    if (!f)
        return -1;
    hdrive_default_params(&f->p);
    if (hdrive_build_model(&f->p, &f->model) < 0 || !f->model) {
        free(f);
        return -1;
    }
    f->data = mbd_data_create(f->model);
    if (!f->data) {
        mbd_model_free(f->model);
        free(f);
        return -1;
    }
    hdrive_sensor_default(&f->sensor);
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture *f = *state;
    mbd_data_free(f->data);
    mbd_model_free(f->model);
    free(f);
    return 0;
}

/* centres of mass of the three bodies, world coordinates, platform at the origin and level */
static void hand_coms(const hdrive_params *p, double yLM, double phi, double c[3][3])
{
    const double cp = cos(phi), sp = sin(phi);
    const double rho[3] = {cp * p->r3lcl[0] - sp * p->r3lcl[1],
                           sp * p->r3lcl[0] + cp * p->r3lcl[1], p->r3lcl[2]};
    for (int i = 0; i < 3; i++) {
        const double beam = p->r21[i] + (i == 1 ? yLM : 0.0);
        c[0][i] = p->r1lcl[i];
        c[1][i] = beam + p->r2lcl[i];
        c[2][i] = beam + p->r32[i] + rho[i];
    }
}

/* the beam accelerating at a on the fixed, level platform, arm at rest: by hand from the
 * momentum balance about the platform centre, n = sum c_i x m_i (a_i - g), F = sum m_i (a_i - g) */
static void test_hand_beam_acceleration(void **state)
{
    fixture *f = *state;
    const hdrive_params *p = &f->p;
    const double a = 1.7, yLM = 0.021, phi = 0.4, g = p->gravity;
    double q[8] = {0}, qd[8] = {0}, qdd[8] = {0};
    q[HDRIVE_YLM] = yLM;
    q[HDRIVE_PHIRM] = phi;
    qd[HDRIVE_YLM] = 0.3;   /* moving: a constant-velocity slide adds nothing, friction on */
    qdd[HDRIVE_YLM] = a;
    hdrive_sample s;
    assert_true(hdrive_evaluate(p, f->model, f->data, &f->sensor, 0.0, q, qd, qdd, &s) >= 0);

    double c[3][3];
    hand_coms(p, yLM, phi, c);
    const double m[3] = {p->m1, p->m2, p->m3};
    const double M = m[0] + m[1] + m[2];
    double T[3] = {0}, F[3] = {0};
    for (int b = 0; b < 3; b++) {
        const double acc[3] = {0.0, b ? a : 0.0, g};   /* a_i - gravity */
        double mf[3] = {m[b] * acc[0], m[b] * acc[1], m[b] * acc[2]}, r[3];
        cross3(r, c[b], mf);
        for (int i = 0; i < 3; i++) {
            T[i] += r[i];
            F[i] += mf[i];
        }
    }
    assert_close("F_y = (m2 + m3) a", s.wrench[4], (p->m2 + p->m3) * a, 1e-12, 0.0);
    assert_close("F_z = weight", s.wrench[5], M * g, 1e-12, 0.0);
    assert_close("F_x = 0", s.wrench[3], 0.0, 1e-12, M * g);
    const double expect[6] = {T[0], T[1], T[2], F[0], F[1], F[2]};
    assert_vec_close("wrench", s.wrench, expect, 6, 1e-12, 0.0);
    /* actuator: (m2 + m3) a plus the full Coulomb friction (0.3 m/s >> v_s); the rotor
     * must hold the arm's centre of mass against the slide: m3 rho_x a */
    assert_close("lambda y_LM", s.lambda[HDRIVE_YLM], (p->m2 + p->m3) * a, 1e-12, 0.0);
    assert_close("f_lin", s.f_lin, (p->m2 + p->m3) * a + p->lin_friction * tanh(0.3 / p->friction_smoothing_velocity), 1e-12, 0.0);
    const double rho_x = cos(phi) * p->r3lcl[0] - sin(phi) * p->r3lcl[1];
    assert_close("lambda phi_RM", s.lambda[HDRIVE_PHIRM], p->m3 * rho_x * a, 1e-12, 1e-12);
    /* no arm motion: rotor friction tanh(0) = 0 */
    assert_close("t_rot", s.t_rot, s.lambda[HDRIVE_PHIRM], 1e-14, 1e-12);
    assert_close("leg 1", s.f_leg[0], 0.5 * s.f_lin, 1e-15, 0.0);
    assert_close("leg 2", s.f_leg[1], 0.5 * s.f_lin, 1e-15, 0.0);
    /* sensor 50 mm below, aligned: reads -F and -(n - d x F) with d = (0, 0, -0.05) */
    const double d[3] = {0.0, 0.0, -0.05};
    double dxf[3];
    cross3(dxf, d, F);
    const double sens[6] = {-(T[0] - dxf[0]), -(T[1] - dxf[1]), -(T[2] - dxf[2]),
                            -F[0], -F[1], -F[2]};
    assert_vec_close("sensor", s.sensor, sens, 6, 1e-12, 0.0);
}

/* along a whole profile with the arm still: F_y = (m2 + m3) u1'' at every sample */
static void test_hand_profile_force(void **state)
{
    fixture *f = *state;
    hdrive_profile prof;
    hdrive_profile_default(&prof);
    prof.kind = HDRIVE_PROFILE_JERK;
    prof.arm.stroke = 0.0;
    prof.reps = 1;
    const size_t n = 801;
    hdrive_sample *s = calloc(n, sizeof *s);
    assert_non_null(s);
    assert_true(hdrive_run(&f->p, f->model, f->data, &prof, &f->sensor, n, s) >= 0);
    const double T = hdrive_profile_duration(&prof);
    double A;
    hdrive_move_peaks(prof.kind, prof.accel_fraction, prof.jerk_fraction, prof.beam.stroke,
                      prof.beam.time, &A, NULL);
    const double mb = f->p.m2 + f->p.m3, M = f->p.m1 + mb;
    for (size_t k = 0; k < n; k++) {
        assert_close("t", s[k].t, T * k / (n - 1), 1e-14, 1.0);
        assert_close("F_y", s[k].wrench[4], mb * s[k].qdd[HDRIVE_YLM], 1e-12, mb * A);
        assert_close("F_z", s[k].wrench[5], M * f->p.gravity, 1e-12, 0.0);
    }
    free(s);
}

/* the rates' conjugate forces: lambda_xyz = F (world), lambda_rot = E^T n (docs/paper.md) */
static void test_wrench_matches_lambda(void **state)
{
    fixture *f = *state;
    hdrive_profile prof;
    hdrive_profile_default(&prof);
    prof.platform_motion = 1;
    for (int i = 0; i < 6; i++)
        prof.platform_amp[i] = i < 3 ? 0.02 : 0.3;   /* large tilts: E far from I */
    unsigned seed = 5u;
    const double T = hdrive_profile_duration(&prof);
    for (int r = 0; r < 50; r++) {
        double q[8], qd[8], qdd[8];
        hdrive_profile_eval(&prof, T * lcg(&seed), q, qd, qdd);
        hdrive_sample s;
        assert_true(hdrive_evaluate(&f->p, f->model, f->data, &f->sensor, 0.0, q, qd, qdd, &s) >= 0);
        const double th = q[HDRIVE_THETA], ps = q[HDRIVE_PSI];
        /* eq 30: columns of E are the rate axes in world components */
        const double E[9] = {1.0, 0.0, sin(ps), 0.0, cos(th), -sin(th) * cos(ps),
                             0.0, sin(th), cos(th) * cos(ps)};
        double lam[6];
        for (int j = 0; j < 3; j++) {
            lam[j] = s.wrench[3 + j];
            lam[3 + j] = E[j] * s.wrench[0] + E[3 + j] * s.wrench[1] + E[6 + j] * s.wrench[2];
        }
        assert_vec_close("lambda platform", lam, s.lambda, 6, 1e-10, 0.0);
    }
}

/* friction as internal load pairs gives the same platform wrench and the same actuator
 * loads as friction added to the actuator loads; a one-sided friction force would not */
static void test_friction_is_internal(void **state)
{
    fixture *f = *state;
    hdrive_params p = f->p;
    p.lin_friction = 2.0;
    p.rot_friction = 0.03;
    hdrive_profile prof;
    hdrive_profile_default(&prof);
    prof.platform_motion = 1;
    for (int i = 0; i < 6; i++)
        prof.platform_amp[i] = i < 3 ? 0.01 : 0.2;
    unsigned seed = 11u;
    const double T = hdrive_profile_duration(&prof);
    int moving = 0;
    for (int r = 0; r < 40; r++) {
        double q[8], qd[8], qdd[8];
        hdrive_profile_eval(&prof, T * lcg(&seed), q, qd, qdd);
        /* make sure both axes slide: friction at full value */
        if (fabs(qd[HDRIVE_YLM]) < 0.01)
            qd[HDRIVE_YLM] = 0.01;
        if (fabs(qd[HDRIVE_PHIRM]) < 0.02)
            qd[HDRIVE_PHIRM] = -0.02;
        hdrive_sample s, s0;
        assert_true(hdrive_evaluate(&p, f->model, f->data, &f->sensor, 0.0, q, qd, qdd, &s) >= 0);
        hdrive_params nofr = p;
        nofr.lin_friction = nofr.rot_friction = 0.0;
        assert_true(hdrive_evaluate(&nofr, f->model, f->data, &f->sensor, 0.0, q, qd, qdd, &s0) >= 0);
        /* friction changed the actuator loads by its full value */
        const double ff = p.lin_friction * tanh(qd[HDRIVE_YLM] / p.friction_smoothing_velocity);
        const double tf = p.rot_friction * tanh(qd[HDRIVE_PHIRM] / p.friction_smoothing_velocity);
        assert_close("f_lin - friction", s.f_lin - ff, s0.f_lin, 1e-12, 1.0);
        assert_close("t_rot - friction", s.t_rot - tf, s0.t_rot, 1e-12, 0.1);
        moving += fabs(ff) > 1.9 && fabs(tf) > 0.028;

        /* the same friction as load pairs inside the dynamics */
        mbd_load loads[4];
        assert_true(hdrive_friction_loads(&p, f->model, f->data, q, qd, loads) >= 0);
        double tau[8], w[6], Rp[9], c[3];
        assert_true(mbd_inverse_dynamics(f->model, f->data, q, qd, qdd, loads, 4, tau) >= 0);
        assert_true(mbd_body_pose(f->model, f->data, HDRIVE_PLATFORM, Rp, c) >= 0);
        assert_true(mbd_joint_wrench(f->model, f->data, HDRIVE_PLATFORM, MBD_AXES_WORLD, c, w) >= 0);
        assert_vec_close("wrench with friction loads", w, s.wrench, 6, 1e-10, 0.0);
        assert_vec_close("wrench without friction", s0.wrench, s.wrench, 6, 1e-14, 0.0);
        assert_vec_close("platform lambda", tau, s.lambda, 6, 1e-10, 0.0);
        assert_close("linear actuator", tau[HDRIVE_YLM], s.f_lin, 1e-10, 1.0);
        assert_close("rotary actuator", tau[HDRIVE_PHIRM], s.t_rot, 1e-10, 0.1);

        /* the test can fail: friction on the beam alone, without its reaction on the
         * platform, is an external force and shows up in the wrench as -(-ff e2) */
        assert_true(mbd_inverse_dynamics(f->model, f->data, q, qd, qdd, loads, 1, tau) >= 0);
        assert_true(mbd_joint_wrench(f->model, f->data, HDRIVE_PLATFORM, MBD_AXES_WORLD, c, w) >= 0);
        for (int i = 0; i < 3; i++)
            assert_close("one-sided force", w[3 + i] - s.wrench[3 + i], ff * Rp[3 * i + 1], 1e-10,
                         1.0);
    }
    assert_true(moving == 40);
}

/* the sensor's reading: a hand case (yawed platform, sensor turned a quarter turn) and the
 * inverse map (back to world axes and the platform centre) for tilted poses */
static void test_sensor_reading(void **state)
{
    (void)state;
    const double a = 0.3, h = 0.07;
    const double R[9] = {cos(a), -sin(a), 0.0, sin(a), cos(a), 0.0, 0.0, 0.0, 1.0};
    hdrive_sensor sen = {{0.0, 0.0, -h}, {0.0, 0.0, 0.5 * pi}};
    /* bearings push the platform along world y with 2 N through its centre, no torque */
    const double w[6] = {0.0, 0.0, 0.0, 0.0, 2.0, 0.0};
    double r[6];
    hdrive_sensor_wrench(&sen, R, w, r);
    /* world: force -2 y; torque about the sensor -(0 - d x F) with d = (0, 0, -h):
     * d x F = (2h, 0, 0). Sensor axes = Rz(a + pi/2): v_s = Rz(-b) v */
    const double b = a + 0.5 * pi;
    const double expect[6] = {cos(b) * 2.0 * h, -sin(b) * 2.0 * h, 0.0,
                              sin(b) * -2.0, cos(b) * -2.0, 0.0};
    assert_vec_close("sensor hand", r, expect, 6, 1e-14, 0.0);

    unsigned seed = 3u;
    for (int k = 0; k < 20; k++) {
        double tb[3], wr[6], Rp[9], Rm[9], Rs[9];
        for (int i = 0; i < 3; i++) {
            tb[i] = lcg(&seed) - 0.5;
            sen.tait_bryan[i] = 2.0 * lcg(&seed) - 1.0;
            sen.pos[i] = 0.1 * lcg(&seed) - 0.05;
        }
        for (int i = 0; i < 6; i++)
            wr[i] = 10.0 * lcg(&seed) - 5.0;
        mbd_rotation_from_tait_bryan(Rp, tb);
        mbd_rotation_from_tait_bryan(Rm, sen.tait_bryan);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                Rs[3 * i + j] = Rp[3 * i] * Rm[j] + Rp[3 * i + 1] * Rm[3 + j] + Rp[3 * i + 2] * Rm[6 + j];
        hdrive_sensor_wrench(&sen, Rp, wr, r);
        /* back to world axes (R_s v), negate, shift to the centre: n_c = n_s + d x f */
        double nw[3], fw[3], d[3], dxf[3], back[6];
        for (int i = 0; i < 3; i++) {
            nw[i] = -(Rs[3 * i] * r[0] + Rs[3 * i + 1] * r[1] + Rs[3 * i + 2] * r[2]);
            fw[i] = -(Rs[3 * i] * r[3] + Rs[3 * i + 1] * r[4] + Rs[3 * i + 2] * r[5]);
            d[i] = Rp[3 * i] * sen.pos[0] + Rp[3 * i + 1] * sen.pos[1] + Rp[3 * i + 2] * sen.pos[2];
        }
        cross3(dxf, d, fw);
        for (int i = 0; i < 3; i++) {
            back[i] = nw[i] + dxf[i];
            back[3 + i] = fw[i];
        }
        assert_vec_close("sensor inverse", back, wr, 6, 1e-13, 0.0);
    }
}


/* the load-dependent guide friction by hand: the beam accelerating at a on the level, fixed
 * platform, the arm at rest. The platform holds beam and arm with f = sum m_b (a_b - g),
 * (0, (m2 + m3) a, (m2 + m3) g), and n = sum (c_b - o) x m_b (a_b - g) about the beam's
 * origin o; N = |f across e2| + |n across e2| / L = (m2 + m3) g + sqrt(n_x^2 + n_z^2) / L */
static void test_load_dependent_friction_hand(void **state)
{
    fixture *f = *state;
    hdrive_params p = f->p;
    p.lin_friction_mu = 0.004;
    const double a = -2.3, yLM = -0.031, phi = 1.1, v = 0.25, g = p.gravity;
    double q[8] = {0}, qd[8] = {0}, qdd[8] = {0};
    q[HDRIVE_YLM] = yLM;
    q[HDRIVE_PHIRM] = phi;
    qd[HDRIVE_YLM] = v;
    qdd[HDRIVE_YLM] = a;
    hdrive_sample s;
    assert_true(hdrive_evaluate(&p, f->model, f->data, &f->sensor, 0.0, q, qd, qdd, &s) >= 0);
    double c[3][3];
    hand_coms(&p, yLM, phi, c);
    const double o[3] = {p.r21[0], p.r21[1] + yLM, p.r21[2]};
    const double m[3] = {p.m1, p.m2, p.m3};
    double n[3] = {0};
    for (int b = 1; b < 3; b++) {
        const double mf[3] = {0.0, m[b] * a, m[b] * g};
        double r[3] = {c[b][0] - o[0], c[b][1] - o[1], c[b][2] - o[2]}, t[3];
        cross3(t, r, mf);
        for (int i = 0; i < 3; i++)
            n[i] += t[i];
    }
    const double N = (p.m2 + p.m3) * g + sqrt(n[0] * n[0] + n[2] * n[2]) / p.lin_guide_spacing;
    assert_close("normal load", s.n_lin, N, 1e-12, 0.0);
    const double fric = (p.lin_friction + p.lin_friction_mu * N) * tanh(v / p.friction_smoothing_velocity);
    assert_close("f_lin", s.f_lin, (p.m2 + p.m3) * a + fric, 1e-12, 1.0);
    /* the test can fail: without mu the friction is the constant 2 N */
    p.lin_friction_mu = 0.0;
    hdrive_sample s0;
    assert_true(hdrive_evaluate(&p, f->model, f->data, &f->sensor, 0.0, q, qd, qdd, &s0) >= 0);
    assert_true(fabs(s.f_lin - s0.f_lin) > 0.9 * 0.004 * N);
    /* the bearings see none of it */
    assert_vec_close("wrench", s.wrench, s0.wrench, 6, 1e-15, 0.0);
}

/* the tool frame: its position by hand, and its Jacobian's J qd against the derivative of the
 * sampled tool point along a profile with the platform moving */
static void test_tool_frame(void **state)
{
    fixture *f = *state;
    const hdrive_params *p = &f->p;
    double q[8] = {0}, qd[8] = {0}, qdd[8] = {0};
    q[HDRIVE_YLM] = 0.04;
    q[HDRIVE_PHIRM] = -0.7;
    hdrive_sample s;
    assert_true(hdrive_evaluate(p, f->model, f->data, &f->sensor, 0.0, q, qd, qdd, &s) >= 0);
    const double cp = cos(q[HDRIVE_PHIRM]), sp = sin(q[HDRIVE_PHIRM]);
    const double tool[3] = {p->r21[0] + p->r32[0] + cp * p->tool[0] - sp * p->tool[1],
                            p->r21[1] + 0.04 + p->r32[1] + sp * p->tool[0] + cp * p->tool[1],
                            p->r21[2] + p->r32[2] + p->tool[2]};
    assert_vec_close("tool point", s.tool, tool, 3, 1e-15, 0.0);

    hdrive_profile prof;
    hdrive_profile_default(&prof);
    prof.platform_motion = 1;
    const int frame = mbd_model_find_frame(f->model, HDRIVE_FRAME_TOOL);
    assert_true(frame == 0);
    const double h = 1e-4;
    for (int k = 1; k < 8; k++) {
        const double t = 0.5 * k;
        double x[4][3];
        const double dt[4] = {-2 * h, -h, h, 2 * h};
        for (int j = 0; j < 4; j++) {
            hdrive_profile_eval(&prof, t + dt[j], q, qd, qdd);
            assert_true(hdrive_evaluate(p, f->model, f->data, &f->sensor, t, q, qd, qdd, &s) >= 0);
            memcpy(x[j], s.tool, sizeof x[j]);
        }
        double J[6 * 8], v[3] = {0}, fd[3];
        hdrive_profile_eval(&prof, t, q, qd, qdd);
        assert_true(mbd_frame_jacobian(f->model, f->data, q, frame, MBD_REF_LOCAL_WORLD_ALIGNED, J) >= 0);
        for (int i = 0; i < 3; i++) {
            for (int c = 0; c < 8; c++)
                v[i] += J[8 * (3 + i) + c] * qd[c];
            fd[i] = fd4(x[0][i], x[1][i], x[2][i], x[3][i], h);
        }
        assert_vec_close("tool velocity J qd vs FD", v, fd, 3, 1e-7, 1e-3);
    }
}

/* ---- currents and limits ------------------------------------------------------------------ */

static void test_currents_hand(void **state)
{
    (void)state;
    hdrive_params p;
    hdrive_default_params(&p);
    p.lin_actuator_count = 2;
    p.lin_motor_constant = 11.4;
    p.rot_motor_constant = 0.144;
    assert_close("I_lin", hdrive_linear_current(&p, 5.7), 0.25, 1e-15, 0.0);
    assert_close("I_rot", hdrive_rotary_current(&p, -0.288), -2.0, 1e-15, 0.0);
    /* friction: tanh smoothing and the hard sign */
    assert_close("friction", hdrive_friction(2.0, 1e-3, 1e-3), 2.0 * tanh(1.0), 1e-15, 0.0);
    assert_true(hdrive_friction(2.0, -0.5, 0.0) == -2.0 && hdrive_friction(2.0, 0.0, 0.0) == 0.0);
    /* legs */
    double legs[2];
    hdrive_leg_forces(10.0, 0.0, 0.12, legs);
    assert_true(legs[0] == 5.0 && legs[1] == 5.0);
    hdrive_leg_forces(10.0, 1.2, 0.12, legs);
    assert_close("leg+", legs[0], 10.0, 1e-15, 0.0);
    assert_close("leg-", legs[1], 0.0, 1e-15, 1.0);
    /* RMS by the trapezoidal rule over two intervals: (9/2 + 16 + 9/2) / 2 = 12.5 */
    const double x[3] = {3.0, -4.0, 3.0};
    assert_close("rms", hdrive_rms(x, 3, 1), sqrt(12.5), 1e-15, 0.0);
    assert_close("rms 1", hdrive_rms(x + 1, 1, 1), 4.0, 0.0, 0.0);

    /* three samples with hand-chosen loads */
    hdrive_sample s[3];
    memset(s, 0, sizeof s);
    const double fl[3] = {2.0, -8.0, 4.0}, tr[3] = {0.1, 0.0, -0.3};
    for (int k = 0; k < 3; k++) {
        s[k].f_lin = fl[k];
        s[k].t_rot = tr[k];
        s[k].i_lin = fl[k] / (2 * 11.4);
        s[k].i_rot = tr[k] / 0.144;
        s[k].wrench[4] = -fl[k];
    }
    hdrive_load_stats st;
    hdrive_load_stats_compute(&p, s, 3, &st);
    assert_close("lin peak per actuator", st.lin_force_peak, 4.0, 1e-15, 0.0);
    const double fr = sqrt((0.5 * 4.0 + 64.0 + 0.5 * 16.0) / 2.0) / 2.0;
    assert_close("lin rms per actuator", st.lin_force_rms, fr, 1e-15, 0.0);
    assert_close("lin current peak", st.lin_current_peak, 8.0 / 22.8, 1e-15, 0.0);
    assert_close("lin current rms", st.lin_current_rms, fr / 11.4, 1e-14, 0.0);
    assert_close("rot current peak", st.rot_current_peak, 0.3 / 0.144, 1e-15, 0.0);
    assert_close("rot rms", st.rot_torque_rms, sqrt((0.5 * 0.01 + 0.5 * 0.09) / 2.0), 1e-15, 0.0);
    assert_close("F_y peak", st.wrench_peak[4], 8.0, 0.0, 0.0);

    /* limits: all pass with Table I, then fail the rotary peak on purpose */
    hdrive_limit_check ch[HDRIVE_NCHECKS];
    assert_int_equal(hdrive_limit_checks(&p, &st, ch), 0);
    assert_close("margin", ch[0].margin, 3.1 - 8.0 / 22.8, 1e-15, 0.0);
    p.rot_peak_current = 2.0;
    assert_int_equal(hdrive_limit_checks(&p, &st, ch), 1);
    assert_false(ch[3].pass);
    assert_true(ch[3].margin < 0.0);
    /* the table prints one FAIL */
    char buf[4096] = {0};
    FILE *mf = fmemopen(buf, sizeof buf - 1, "w");
    assert_non_null(mf);
    hdrive_print_limit_table(mf, ch, HDRIVE_NCHECKS);
    fclose(mf);
    const char *fl1 = strstr(buf, "FAIL");
    assert_non_null(fl1);
    assert_null(strstr(fl1 + 4, "FAIL"));
}

/* ---- filter ------------------------------------------------------------------------------- */

static void test_butterworth(void **state)
{
    (void)state;
    const double fc = 80.0, fs = 2000.0;
    hdrive_lowpass f;
    assert_int_equal(hdrive_lowpass_design(&f, fc, fs), 0);
    /* DC gain 1; exactly -3 dB at the cutoff; the Butterworth magnitude of the prewarped
     * bilinear design, |H|^2 = 1 / (1 + (tan(pi f/fs) / tan(pi fc/fs))^8), everywhere */
    assert_close("DC", hdrive_lowpass_gain(&f, 0.0, fs), 1.0, 1e-13, 0.0);
    assert_close("-3 dB", hdrive_lowpass_gain(&f, fc, fs), sqrt(0.5), 1e-12, 0.0);
    const double freqs[] = {1.0, 20.0, 60.0, 100.0, 160.0, 400.0, 800.0, 999.0};
    for (size_t i = 0; i < sizeof freqs / sizeof freqs[0]; i++) {
        const double r = tan(pi * freqs[i] / fs) / tan(pi * fc / fs);
        assert_close("magnitude", hdrive_lowpass_gain(&f, freqs[i], fs),
                     1.0 / sqrt(1.0 + pow(r, 8.0)), 1e-10, 0.0);
    }
    /* attenuation: 10 fc is at least 80 dB down (4th order: ~ -80 dB/decade) */
    assert_true(hdrive_lowpass_gain(&f, 10.0 * fc, fs) < 1e-4);
    /* coefficients sum: b0+b1+b2 = 1+a1+a2 per section (DC gain 1 each) */
    for (int k = 0; k < 2; k++) {
        const hdrive_biquad *b = &f.sec[k];
        assert_close("section DC", b->b0 + b->b1 + b->b2, 1.0 + b->a1 + b->a2, 1e-14, 1.0);
    }
    /* hand design at fs = 4 fc: K = tan(pi/4) = 1, 1/Q = 2 cos(pi/8) and 2 cos(3 pi/8) */
    hdrive_lowpass h;
    assert_int_equal(hdrive_lowpass_design(&h, 100.0, 400.0), 0);
    for (int k = 0; k < 2; k++) {
        const double iq = 2.0 * cos((2 * k + 1) * pi / 8.0);
        assert_close("b0", h.sec[k].b0, 1.0 / (2.0 + iq), 1e-14, 0.0);
        assert_close("a1", h.sec[k].a1, 0.0, 1e-14, 1.0);
        assert_close("a2", h.sec[k].a2, (2.0 - iq) / (2.0 + iq), 1e-14, 0.0);
    }

    /* time domain: a constant passes unchanged from the steady state */
    double x[400];
    for (int i = 0; i < 400; i++)
        x[i] = 3.5;
    hdrive_lowpass_apply(&f, x, 400, 1);
    for (int i = 0; i < 400; i++)
        assert_close("constant", x[i], 3.5, 1e-13, 0.0);
    /* a sine at the cutoff settles to amplitude 1/sqrt(2), one at 10 fc to < 1e-4 */
    const double ftest[2] = {fc, 10.0 * fc}, gexp[2] = {sqrt(0.5), 0.0};
    for (int j = 0; j < 2; j++) {
        hdrive_lowpass_reset(&f, 0.0);
        double amp = 0.0;
        for (int i = 0; i < 8000; i++) {
            const double y = hdrive_lowpass_step(&f, sin(2.0 * pi * ftest[j] * i / fs));
            if (i > 4000)
                amp = fmax(amp, fabs(y));
        }
        if (j == 0)
            assert_true(fabs(amp - gexp[0]) < 2e-3);   /* sampled peak of a 25-point period */
        else
            assert_true(amp < 1e-4);
    }
    /* on samples: the wrench and sensor channels are filtered, actuator loads are not */
    hdrive_sample smp[50];
    memset(smp, 0, sizeof smp);
    for (int k = 0; k < 50; k++) {
        for (int i = 0; i < 6; i++)
            smp[k].wrench[i] = smp[k].sensor[i] = 1.0 + i;
        smp[k].f_lin = k % 2 ? 1.0 : -1.0;   /* a Nyquist-rate square: the filter would kill it */
        smp[k].wrench[4] = k % 2 ? 1.0 : -1.0;
    }
    assert_int_equal(hdrive_filter_samples(smp, 50, fc, fs), 0);
    for (int k = 0; k < 50; k++) {
        assert_close("const channel", smp[k].sensor[2], 3.0, 1e-13, 0.0);
        assert_true(smp[k].f_lin == (k % 2 ? 1.0 : -1.0));
    }
    assert_true(fabs(smp[49].wrench[4]) < 0.05);
    /* invalid designs */
    assert_int_equal(hdrive_lowpass_design(&f, 80.0, 160.0), -1);
    assert_int_equal(hdrive_lowpass_design(&f, 0.0, 1000.0), -1);
}

/* ---- CSV ------------------------------------------------------------------------------------ */

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        n += strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    closedir(d);
    return n;
}

static void test_csv(void **state)
{
    (void)state;
    char dir[] = "/tmp/hdrive_csv_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256];
    snprintf(path, sizeof path, "%s/out.csv", dir);
    static const char *const names[3] = {"t", "a.b", "c"};
    const double rows[4][3] = {{0.0, 1.5, -2.25}, {0.1, 1e-300, 123456789.123}, {0.2, -0.0, pi},
                               {0.3, 7.0, 1.0 / 3.0}};
    assert_int_equal(hdrive_write_csv(path, names, 3, &rows[0][0], 4), 0);
    assert_int_equal(count_entries(dir), 1);   /* no temporary left behind */
    FILE *fp = fopen(path, "r");
    assert_non_null(fp);
    char line[512];
    assert_non_null(fgets(line, sizeof line, fp));
    assert_string_equal(line, "t,a.b,c\n");
    int nr = 0;
    while (fgets(line, sizeof line, fp)) {
        assert_true(nr < 4);
        assert_true(strchr(line, '\n') != NULL);
        char *p = line;
        for (int c = 0; c < 3; c++) {
            char *end;
            const double v = strtod(p, &end);
            assert_true(end != p);
            assert_close("csv value", v, rows[nr][c], 1e-11, 1e-300);
            p = end + (c < 2);
        }
        nr++;
    }
    fclose(fp);
    assert_int_equal(nr, 4);
    /* overwriting replaces the file whole */
    assert_int_equal(hdrive_write_csv(path, names, 3, &rows[0][0], 1), 0);
    fp = fopen(path, "r");
    assert_non_null(fp);
    nr = 0;
    while (fgets(line, sizeof line, fp))
        nr++;
    fclose(fp);
    assert_int_equal(nr, 2);
    /* a directory that does not exist: failure, nothing created anywhere */
    char bad[300];
    snprintf(bad, sizeof bad, "%s/missing/out.csv", dir);
    assert_int_equal(hdrive_write_csv(bad, names, 3, &rows[0][0], 4), -1);
    assert_int_equal(count_entries(dir), 1);

    /* the samples' CSV: header of hdrive_csv_ncols() names, one line per sample */
    hdrive_sample s[2];
    memset(s, 0, sizeof s);
    s[1].t = 0.5;
    s[1].wrench[4] = 3.25;
    s[1].i_rot = -1.5;
    snprintf(path, sizeof path, "%s/samples.csv", dir);
    assert_int_equal(hdrive_write_samples_csv(path, s, 2), 0);
    fp = fopen(path, "r");
    assert_non_null(fp);
    char big[4096];
    assert_non_null(fgets(big, sizeof big, fp));
    int commas = 0;
    for (char *c = big; *c; c++)
        commas += *c == ',';
    assert_int_equal(commas + 1, hdrive_csv_ncols());
    assert_true(strncmp(big, "t,q.x_p,", 8) == 0);
    assert_int_equal(hdrive_csv_find("bearing.fy"), 1 + 32 + 4);
    assert_int_equal(hdrive_csv_find("rot.current"), hdrive_csv_ncols() - 1);
    assert_int_equal(hdrive_csv_find("nope"), -1);
    assert_non_null(fgets(big, sizeof big, fp));
    assert_non_null(fgets(big, sizeof big, fp));
    /* second data row: column bearing.fy is 3.25, the last is -1.5 */
    char *p = big;
    for (int c = 0; c < hdrive_csv_find("bearing.fy"); c++)
        p = strchr(p, ',') + 1;
    assert_close("fy", strtod(p, NULL), 3.25, 0.0, 0.0);
    p = strrchr(big, ',') + 1;
    assert_close("i_rot", strtod(p, NULL), -1.5, 0.0, 0.0);
    assert_null(fgets(big, sizeof big, fp));
    fclose(fp);
    unlink(path);
    snprintf(path, sizeof path, "%s/out.csv", dir);
    unlink(path);
    assert_int_equal(rmdir(dir), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_quintic_move),
        cmocka_unit_test(test_jerk_move),
        cmocka_unit_test(test_profile_timeline),
        cmocka_unit_test(test_profile_derivatives),
        cmocka_unit_test(test_sensor_reading),
        cmocka_unit_test(test_currents_hand),
        cmocka_unit_test(test_butterworth),
        cmocka_unit_test(test_csv),
        cmocka_unit_test_setup_teardown(test_hand_beam_acceleration, setup, teardown),
        cmocka_unit_test_setup_teardown(test_hand_profile_force, setup, teardown),
        cmocka_unit_test_setup_teardown(test_wrench_matches_lambda, setup, teardown),
        cmocka_unit_test_setup_teardown(test_friction_is_internal, setup, teardown),
        cmocka_unit_test_setup_teardown(test_load_dependent_friction_hand, setup, teardown),
        cmocka_unit_test_setup_teardown(test_tool_frame, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
