/*
 * test_analytic.c - one- and two-body systems whose dynamics are derived by hand:
 * pendulum, inclined slider, helical joint, a top on a spherical joint (steady precession
 * and Euler's equations about the fixed point), a floating body (at rest and in general
 * motion), energy, centre of mass and momentum.
 *
 * Gravity is the default (0, 0, -9.81), z up. Rotations used by the reference formulas
 * are built here from elementary matrices, not with the library's helpers.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "mbd.h"
#include "testutil.h"

#define PI 3.14159265358979323846
#define G0 9.81

/* ---- helpers ---------------------------------------------------------------------------- */

static uint64_t rng_state = 0x853c49e6748fea9bull;

static double uniform(double lo, double hi)
{
    return tu_xorshift_uniform(&rng_state, lo, hi);
}

static double dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* B = R A R^T */
static void rotate_tensor(double B[9], const double R[9], const double A[9])
{
    double T[9], Rt[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            Rt[3 * j + i] = R[3 * i + j];
    tu_mat3_mul(T, R, A);
    tu_mat3_mul(B, T, Rt);
}

/* R = Rx(theta) Ry(psi) Rz(phi), from the elementary active rotations */
static void rot_tb(double R[9], const double tb[3])
{
    double ct = cos(tb[0]), st = sin(tb[0]), cs = cos(tb[1]), ss = sin(tb[1]);
    double cp = cos(tb[2]), sp = sin(tb[2]);
    double X[9] = {1, 0, 0, 0, ct, -st, 0, st, ct};
    double Y[9] = {cs, 0, ss, 0, 1, 0, -ss, 0, cs};
    double Z[9] = {cp, -sp, 0, sp, cp, 0, 0, 0, 1};
    tu_mat3_mul(R, Y, Z);
    tu_mat3_mul(R, X, R);
}

/* a random inertia about the centre of mass that a real body could have: principal
 * moments from second moments (b+c, a+c, a+b), turned by a random rotation */
static void random_inertia(double I[9], double scale)
{
    double a = uniform(0.1, 1.0) * scale, b = uniform(0.1, 1.0) * scale,
           c = uniform(0.1, 1.0) * scale;
    double D[9] = {b + c, 0, 0, 0, a + c, 0, 0, 0, a + b};
    double tb[3] = {uniform(-PI, PI), uniform(-1.5, 1.5), uniform(-PI, PI)}, R[9];
    rot_tb(R, tb);
    rotate_tensor(I, R, D);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < i; j++)
            I[3 * i + j] = I[3 * j + i] = 0.5 * (I[3 * i + j] + I[3 * j + i]);
}

static void set3(double v[3], double x, double y, double z)
{
    v[0] = x, v[1] = y, v[2] = z;
}

typedef struct sys {
    mbd_model *model;
    mbd_data *data;
} sys;

static void finish(sys *s, mbd_model *m)
{
    assert_true(mbd_model_finalize(m) >= 0);
    s->model = m;
    s->data = mbd_data_create(m);
    assert_non_null(s->data);
}

static void destroy(sys *s)
{
    mbd_data_free(s->data);
    mbd_model_free(s->model);
}

/* ---- pendulum ------------------------------------------------------------------------------ */

/* revolute about x at the world origin, mass m at com (0, 0, -l) (hanging at q = 0) with
 * inertia Ixx about the com. com(q) = Rx(q) (0,0,-l) = (0, l sin q, -l cos q), so
 * V = -m g.c = -m G0 l cos q and tau = (Ixx + m l^2) qdd + m G0 l sin q. */
static void build_pendulum(sys *s, double m, double l, double Ixx, int *status)
{
    mbd_model *model = mbd_model_create();
    assert_non_null(model);
    mbd_body_def d = mbd_body_default();
    d.name = "bob";
    d.joint = MBD_JOINT_REVOLUTE;
    set3(d.axis, 1, 0, 0);
    d.mass = m;
    set3(d.com, 0, 0, -l);
    d.inertia[0] = Ixx, d.inertia[4] = Ixx, d.inertia[8] = Ixx;
    *status = mbd_model_add_body(model, &d, NULL);
    assert_true(*status >= 0);
    finish(s, model);
}

static void test_point_mass_pendulum_tau_is_ml2_qdd_plus_mgl_sin_q(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double m = uniform(0.1, 10.0), l = uniform(0.1, 3.0);
        sys s;
        int st;
        build_pendulum(&s, m, l, 0.0, &st);
        assert_int_equal(st, MBD_WARNING); /* a point mass */
        double q = uniform(-PI, PI), qd = uniform(-5, 5), qdd = uniform(-20, 20), tau;
        assert_int_equal(mbd_inverse_dynamics(s.model, s.data, &q, &qd, &qdd, NULL, 0, &tau),
                         MBD_OK);
        double want = m * l * l * qdd + m * G0 * l * sin(q);
        tu_assert_rel_close(&tau, &want, 1, 1e-12, m * G0 * l, "pendulum tau");
        destroy(&s);
    }
}

static void test_pendulum_with_inertia_adds_parallel_axis_term(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double m = uniform(0.1, 10.0), l = uniform(0.1, 3.0), J = uniform(0.01, 2.0);
        sys s;
        int st;
        build_pendulum(&s, m, l, J, &st);
        assert_int_equal(st, MBD_OK);
        double q = uniform(-PI, PI), qd = uniform(-5, 5), qdd = uniform(-20, 20), tau, M, h;
        assert_int_equal(mbd_inverse_dynamics(s.model, s.data, &q, &qd, &qdd, NULL, 0, &tau),
                         MBD_OK);
        double want = (J + m * l * l) * qdd + m * G0 * l * sin(q);
        tu_assert_rel_close(&tau, &want, 1, 1e-12, m * G0 * l, "pendulum tau");
        assert_int_equal(mbd_mass_matrix(s.model, s.data, &q, &M), MBD_OK);
        double wantM = J + m * l * l;
        tu_assert_rel_close(&M, &wantM, 1, 1e-13, 0.0, "pendulum M");
        /* no velocity-dependent term for one revolute joint */
        assert_int_equal(mbd_bias_forces(s.model, s.data, &q, &qd, &h), MBD_OK);
        double wanth = m * G0 * l * sin(q);
        tu_assert_rel_close(&h, &wanth, 1, 1e-12, m * G0 * l, "pendulum h");
        destroy(&s);
    }
}

/* the pivot supplies F = m (a_c - g) and, about the pivot, n = r_c x F (point mass) */
static void test_pendulum_joint_wrench_is_newton_on_the_bob(void **state)
{
    (void)state;
    for (int k = 0; k < 100; k++) {
        double m = uniform(0.1, 10.0), l = uniform(0.1, 3.0);
        sys s;
        int st;
        build_pendulum(&s, m, l, 0.0, &st);
        double q = uniform(-PI, PI), qd = uniform(-5, 5), qdd = uniform(-20, 20), tau, w[6];
        assert_int_equal(mbd_inverse_dynamics(s.model, s.data, &q, &qd, &qdd, NULL, 0, &tau),
                         MBD_OK);
        assert_int_equal(mbd_joint_wrench(s.model, s.data, 0, MBD_AXES_WORLD, NULL, w), MBD_OK);
        double c = cos(q), sn = sin(q);
        double r[3] = {0, l * sn, -l * c};
        double a[3] = {0, l * (c * qdd - sn * qd * qd), l * (sn * qdd + c * qd * qd)};
        double want[6];
        set3(want + 3, m * a[0], m * a[1], m * (a[2] + G0));
        tu_cross(want, r, want + 3);
        tu_assert_rel_close(w, want, 6, 1e-12, m * G0 * l, "pendulum joint wrench");
        /* the actuator torque is the wrench's component along the axis */
        tu_assert_rel_close(&tau, &want[0], 1, 1e-12, m * G0 * l, "tau vs wrench x");
        destroy(&s);
    }
}

static void test_pendulum_energy_is_half_ml2_qd2_and_minus_mgl_cos_q(void **state)
{
    (void)state;
    for (int k = 0; k < 100; k++) {
        double m = uniform(0.1, 10.0), l = uniform(0.1, 3.0), J = uniform(0.01, 1.0);
        sys s;
        int st;
        build_pendulum(&s, m, l, J, &st);
        double q = uniform(-PI, PI), qd = uniform(-5, 5), T, V;
        assert_int_equal(mbd_energy(s.model, s.data, &q, &qd, &T, &V), MBD_OK);
        double Tw = 0.5 * (J + m * l * l) * qd * qd, Vw = -m * G0 * l * cos(q);
        tu_assert_rel_close(&T, &Tw, 1, 1e-12, 1e-300, "pendulum T");
        tu_assert_rel_close(&V, &Vw, 1, 1e-12, m * G0 * l, "pendulum V");
        destroy(&s);
    }
}

/* ---- slider on an inclined axis -------------------------------------------------------------- */

/* prismatic along u (joint frame), joint frame turned by tb_j: world axis a = R(tb_j) u/|u|.
 * The body only translates, so T = m qd^2 / 2, V = m G0 a_z q, tau = m qdd + m G0 a_z. */
static void test_inclined_slider_tau_is_m_qdd_plus_m_g_axis_z(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double m = uniform(0.1, 10.0), u[3] = {0.0, 2.0, 1.0}, tbj[3], Rj[9], a[3];
        for (int i = 0; i < 3; i++)
            tbj[i] = (k % 2) ? uniform(-1.0, 1.0) : 0.0;
        mbd_model *model = mbd_model_create();
        mbd_body_def d = mbd_body_default();
        d.name = "slider";
        d.joint = MBD_JOINT_PRISMATIC;
        memcpy(d.axis, u, sizeof u); /* not unit: the library normalises */
        memcpy(d.tait_bryan, tbj, sizeof tbj);
        set3(d.pos, uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
        d.mass = m;
        set3(d.com, uniform(-0.5, 0.5), uniform(-0.5, 0.5), uniform(-0.5, 0.5));
        random_inertia(d.inertia, m * 0.1);
        assert_int_equal(mbd_model_add_body(model, &d, NULL), MBD_OK);
        sys s;
        finish(&s, model);

        double n = sqrt(dot(u, u)), un[3] = {u[0] / n, u[1] / n, u[2] / n};
        rot_tb(Rj, tbj);
        tu_mat3_vec(a, Rj, un);
        double q = uniform(-2, 2), qd = uniform(-5, 5), qdd = uniform(-20, 20), tau, M, h;
        assert_int_equal(mbd_inverse_dynamics(s.model, s.data, &q, &qd, &qdd, NULL, 0, &tau),
                         MBD_OK);
        double want = m * qdd + m * G0 * a[2];
        tu_assert_rel_close(&tau, &want, 1, 1e-12, m * G0, "slider tau");
        assert_int_equal(mbd_mass_matrix(s.model, s.data, &q, &M), MBD_OK);
        tu_assert_rel_close(&M, &m, 1, 1e-13, 0.0, "slider M");
        assert_int_equal(mbd_bias_forces(s.model, s.data, &q, &qd, &h), MBD_OK);
        double wanth = m * G0 * a[2];
        tu_assert_rel_close(&h, &wanth, 1, 1e-12, m * G0, "slider h");
        destroy(&s);
    }
}

/* ---- helical joint ---------------------------------------------------------------------------- */

/* rotation q about unit a and translation p q along it; com r in body coordinates.
 * v_com = qd (p a + a x r_q) with the two parts orthogonal, so
 * T = (a^T I a + m (p^2 + |r_perp|^2)) qd^2 / 2: no velocity product terms.
 * V = m G0 (p q a_z + (r_q)_z), dV/dq = m G0 (p a_z + (a x r_q)_z), r_q = Rot(a, q) r. */
static void test_helical_tau_is_J_plus_m_p2_qdd_plus_gravity(void **state)
{
    (void)state;
    for (int k = 0; k < 300; k++) {
        double m = uniform(0.1, 10.0), p = uniform(-0.2, 0.2);
        double u[3] = {uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};
        double n = sqrt(dot(u, u)), a[3] = {u[0] / n, u[1] / n, u[2] / n};
        double r[3], I[9];
        if (k % 3 == 0) /* com on the axis: tau = (J + m p^2) qdd + m G0 p a_z exactly */
            set3(r, 0.3 * a[0], 0.3 * a[1], 0.3 * a[2]);
        else
            set3(r, uniform(-0.5, 0.5), uniform(-0.5, 0.5), uniform(-0.5, 0.5));
        random_inertia(I, m * 0.1);

        mbd_model *model = mbd_model_create();
        mbd_body_def d = mbd_body_default();
        d.name = "screw";
        d.joint = MBD_JOINT_HELICAL;
        memcpy(d.axis, u, sizeof u);
        d.pitch = p;
        d.mass = m;
        memcpy(d.com, r, sizeof r);
        memcpy(d.inertia, I, sizeof I);
        assert_int_equal(mbd_model_add_body(model, &d, NULL), MBD_OK);
        sys s;
        finish(&s, model);

        double q = uniform(-PI, PI), qd = uniform(-5, 5), qdd = uniform(-20, 20), tau;
        double Ia[3], ar, rperp[3], rq[3], axr[3], axrq[3];
        tu_mat3_vec(Ia, I, a);
        ar = dot(a, r);
        for (int i = 0; i < 3; i++)
            rperp[i] = r[i] - ar * a[i];
        double J = dot(a, Ia) + m * (p * p + dot(rperp, rperp));
        /* Rodrigues: r_q = r cos q + (a x r) sin q + a (a.r)(1 - cos q) */
        tu_cross(axr, a, r);
        for (int i = 0; i < 3; i++)
            rq[i] = r[i] * cos(q) + axr[i] * sin(q) + a[i] * ar * (1.0 - cos(q));
        tu_cross(axrq, a, rq);
        double want = J * qdd + m * G0 * (p * a[2] + axrq[2]);
        assert_int_equal(mbd_inverse_dynamics(s.model, s.data, &q, &qd, &qdd, NULL, 0, &tau),
                         MBD_OK);
        tu_assert_rel_close(&tau, &want, 1, 1e-12, m * G0 * 0.5, "helical tau");
        double M;
        assert_int_equal(mbd_mass_matrix(s.model, s.data, &q, &M), MBD_OK);
        tu_assert_rel_close(&M, &J, 1, 1e-13, 0.0, "helical M");
        destroy(&s);
    }
}

/* ---- a top on a spherical joint --------------------------------------------------------------- */

/* Joint frame turned by tb_j = (0, -pi/2, 0): its e1 is world z, so theta precesses about
 * the vertical. At psi = 0 the symmetry axis k = (-cos theta, -sin theta, 0) is horizontal.
 * Body: mass m, com h k, inertia diag(A, A, C) about the com; rates (Omega, 0, sigma),
 * constant. About the pivot L = (A + m h^2) Omega z + C sigma k, so
 * dL/dt = C sigma Omega (z x k); gravity gives h k x (-m G0 z) = m G0 h (z x k);
 * n_joint = (C sigma Omega - m G0 h)(z x k), and E^T R_j^T n = (0, m G0 h - C sigma Omega, 0). */
static void build_top(sys *s, double m, double h, double A, double C)
{
    mbd_model *model = mbd_model_create();
    mbd_body_def d = mbd_body_default();
    d.name = "top";
    d.joint = MBD_JOINT_SPHERICAL;
    set3(d.tait_bryan, 0.0, -PI / 2, 0.0);
    d.mass = m;
    set3(d.com, 0, 0, h);
    d.inertia[0] = A, d.inertia[4] = A, d.inertia[8] = C;
    assert_int_equal(mbd_model_add_body(model, &d, NULL), MBD_OK);
    finish(s, model);
}

static void test_top_steady_precession_needs_only_psi_torque(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double m = uniform(0.1, 5.0), h = uniform(0.02, 0.5), A = uniform(0.001, 0.1);
        double C = A * uniform(0.2, 1.9), Om = uniform(-10, 10), sg = uniform(-300, 300);
        sys s;
        build_top(&s, m, h, A, C);
        double q[3] = {uniform(-PI, PI), 0.0, uniform(-PI, PI)}, qd[3] = {Om, 0.0, sg};
        double qdd[3] = {0, 0, 0}, tau[3];
        assert_int_equal(mbd_inverse_dynamics(s.model, s.data, q, qd, qdd, NULL, 0, tau),
                         MBD_OK);
        double want[3] = {0.0, m * G0 * h - C * sg * Om, 0.0};
        tu_assert_rel_close(tau, want, 3, 1e-11, m * G0 * h, "top tau");

        /* the pivot's wrench in world axes about the pivot (world origin) */
        double kx = -cos(q[0]), ky = -sin(q[0]), K = C * sg * Om - m * G0 * h, w[6];
        double wantw[6] = {K * (-ky), K * kx, 0.0,
                           -m * Om * Om * h * kx, -m * Om * Om * h * ky, m * G0};
        double origin[3] = {0, 0, 0};
        assert_int_equal(mbd_joint_wrench(s.model, s.data, 0, MBD_AXES_WORLD, origin, w),
                         MBD_OK);
        tu_assert_rel_close(w, wantw, 6, 1e-11, m * G0 * h, "top joint wrench");
        destroy(&s);
    }
}

/* the gyroscope balance: with C sigma Omega = m G0 h the horizontal top needs no torque */
static void test_top_precessing_at_gyroscopic_rate_needs_no_torque(void **state)
{
    (void)state;
    double m = 0.5, h = 0.05, A = 2e-4, C = 3e-4, sg = 200.0;
    double Om = m * G0 * h / (C * sg);
    sys s;
    build_top(&s, m, h, A, C);
    double q[3] = {0.4, 0.0, 1.3}, qd[3] = {Om, 0.0, sg}, qdd[3] = {0, 0, 0}, tau[3];
    assert_int_equal(mbd_inverse_dynamics(s.model, s.data, q, qd, qdd, NULL, 0, tau), MBD_OK);
    for (int i = 0; i < 3; i++)
        assert_true(fabs(tau[i]) <= 1e-12 * m * G0 * h);
    destroy(&s);
}

/* general motion: Euler's equations about the fixed pivot, world axes:
 * n = I_O alpha + omega x I_O omega - (R c) x m g, I_O = R (I_c + m(|c|^2 1 - c c^T)) R^T,
 * omega = E qd, alpha = E qdd + Edot qd; tau = E^T n. The pivot's force is m (a_c - g). */
static void test_spherical_joint_matches_euler_equations_about_pivot(void **state)
{
    (void)state;
    for (int k = 0; k < 300; k++) {
        double m = uniform(0.1, 5.0), c[3], Ic[9];
        set3(c, uniform(-0.5, 0.5), uniform(-0.5, 0.5), uniform(-0.5, 0.5));
        random_inertia(Ic, m * 0.05);
        mbd_model *model = mbd_model_create();
        mbd_body_def d = mbd_body_default();
        d.name = "ball";
        d.joint = MBD_JOINT_SPHERICAL;
        d.mass = m;
        memcpy(d.com, c, sizeof c);
        memcpy(d.inertia, Ic, sizeof Ic);
        assert_int_equal(mbd_model_add_body(model, &d, NULL), MBD_OK);
        sys s;
        finish(&s, model);

        double q[3] = {uniform(-PI, PI), uniform(-1.2, 1.2), uniform(-PI, PI)}, qd[3], qdd[3];
        for (int i = 0; i < 3; i++) {
            qd[i] = uniform(-5, 5);
            qdd[i] = uniform(-20, 20);
        }
        double R[9], E[9], Ed[9], w[3], al[3], t3[3];
        rot_tb(R, q);
        tu_rate_matrix(E, q[0], q[1]);
        tu_rate_matrix_dot(Ed, q[0], q[1], qd[0], qd[1]);
        tu_mat3_vec(w, E, qd);
        tu_mat3_vec(al, E, qdd);
        tu_mat3_vec(t3, Ed, qd);
        for (int i = 0; i < 3; i++)
            al[i] += t3[i];
        double IO[9], IOw[9], cc = dot(c, c);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                IO[3 * i + j] = Ic[3 * i + j] + m * ((i == j ? cc : 0.0) - c[i] * c[j]);
        rotate_tensor(IOw, R, IO);
        double n[3], Iw[3], wxIw[3], rc[3], grav[3] = {0, 0, -m * G0}, rxg[3];
        tu_mat3_vec(n, IOw, al);
        tu_mat3_vec(Iw, IOw, w);
        tu_cross(wxIw, w, Iw);
        tu_mat3_vec(rc, R, c);
        tu_cross(rxg, rc, grav);
        for (int i = 0; i < 3; i++)
            n[i] += wxIw[i] - rxg[i];
        double want[3], tau[3];
        tu_mat3t_vec(want, E, n);
        assert_int_equal(mbd_inverse_dynamics(s.model, s.data, q, qd, qdd, NULL, 0, tau),
                         MBD_OK);
        tu_assert_rel_close(tau, want, 3, 1e-12, m * G0 * 0.1, "spherical tau");

        /* pivot wrench: [n; m (alpha x rc + w x (w x rc) + G0 z)] about the pivot */
        double axr[3], wxr[3], wxwxr[3], wrench[6], wantw[6];
        tu_cross(axr, al, rc);
        tu_cross(wxr, w, rc);
        tu_cross(wxwxr, w, wxr);
        memcpy(wantw, n, sizeof n);
        for (int i = 0; i < 3; i++)
            wantw[3 + i] = m * (axr[i] + wxwxr[i]);
        wantw[5] += m * G0;
        assert_int_equal(mbd_joint_wrench(s.model, s.data, 0, MBD_AXES_WORLD, NULL, wrench),
                         MBD_OK);
        tu_assert_rel_close(wrench, wantw, 6, 1e-12, m * G0 * 0.1, "spherical joint wrench");
        destroy(&s);
    }
}

/* ---- a floating body ------------------------------------------------------------------------- */

static void build_floating(sys *s, double m, const double c[3], const double Ic[9])
{
    mbd_model *model = mbd_model_create();
    mbd_body_def d = mbd_body_default();
    d.name = "float";
    d.joint = MBD_JOINT_FLOATING;
    d.mass = m;
    memcpy(d.com, c, 3 * sizeof *c);
    memcpy(d.inertia, Ic, 9 * sizeof *Ic);
    assert_int_equal(mbd_model_add_body(model, &d, NULL), MBD_OK);
    finish(s, model);
}

static void random_floating(double *m, double c[3], double Ic[9], double q[6])
{
    *m = uniform(0.1, 10.0);
    set3(c, uniform(-0.5, 0.5), uniform(-0.5, 0.5), uniform(-0.5, 0.5));
    random_inertia(Ic, *m * 0.05);
    set3(q, uniform(-2, 2), uniform(-2, 2), uniform(-2, 2));
    set3(q + 3, uniform(-PI, PI), uniform(-1.2, 1.2), uniform(-PI, PI));
}

/* at rest the joint holds the weight: tau_lin = (0, 0, m G0) (world force) and
 * tau_rot = E^T ((R c) x (0, 0, m G0)), the torque about the body origin */
static void test_floating_body_at_rest_joint_holds_the_weight(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double m, c[3], Ic[9], q[6], zero[6] = {0}, tau[6];
        random_floating(&m, c, Ic, q);
        sys s;
        build_floating(&s, m, c, Ic);
        assert_int_equal(mbd_model_nq(s.model), 6);
        assert_int_equal(mbd_model_nv(s.model), 6);
        assert_int_equal(mbd_inverse_dynamics(s.model, s.data, q, zero, zero, NULL, 0, tau),
                         MBD_OK);
        double R[9], E[9], rc[3], F[3] = {0, 0, m * G0}, n[3], want[6];
        rot_tb(R, q + 3);
        tu_rate_matrix(E, q[3], q[4]);
        tu_mat3_vec(rc, R, c);
        tu_cross(n, rc, F);
        memcpy(want, F, sizeof F);
        tu_mat3t_vec(want + 3, E, n);
        tu_assert_rel_close(tau, want, 6, 1e-12, 0.0, "floating tau at rest");
        destroy(&s);
    }
}

/* the bearings' wrench: force +m G0 up through the com; about the world origin the torque
 * is c_world x F, about the com it is zero */
static void test_floating_body_at_rest_base_wrench_is_weight_through_com(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double m, c[3], Ic[9], q[6], tau[6];
        random_floating(&m, c, Ic, q);
        sys s;
        build_floating(&s, m, c, Ic);
        assert_int_equal(mbd_inverse_dynamics(s.model, s.data, q, NULL, NULL, NULL, 0, tau),
                         MBD_OK);
        double R[9], cw[3], F[3] = {0, 0, m * G0}, want[6], w[6];
        rot_tb(R, q + 3);
        tu_mat3_vec(cw, R, c);
        for (int i = 0; i < 3; i++)
            cw[i] += q[i];
        tu_cross(want, cw, F);
        memcpy(want + 3, F, sizeof F);
        assert_int_equal(mbd_base_wrench(s.model, s.data, NULL, w), MBD_OK);
        tu_assert_rel_close(w, want, 6, 1e-12, 0.0, "base wrench about origin");
        assert_true(fabs(w[5] - m * G0) <= 1e-13 * m * G0);

        double wantc[6] = {0, 0, 0, 0, 0, m * G0};
        assert_int_equal(mbd_base_wrench(s.model, s.data, cw, w), MBD_OK);
        tu_assert_rel_close(w, wantc, 6, 1e-12, 0.0, "base wrench about com");
        assert_int_equal(mbd_joint_wrench(s.model, s.data, 0, MBD_AXES_WORLD, cw, w), MBD_OK);
        tu_assert_rel_close(w, wantc, 6, 1e-12, 0.0, "joint wrench about com");
        destroy(&s);
    }
}

/* general motion, Newton-Euler at the com: F = m (a_c - g), n_c = I alpha + w x I w,
 * about the body origin n_O = n_c + rc x F; tau = [F; E^T n_O] */
static void test_floating_body_in_motion_matches_newton_euler(void **state)
{
    (void)state;
    for (int k = 0; k < 300; k++) {
        double m, c[3], Ic[9], q[6], qd[6], qdd[6], tau[6];
        random_floating(&m, c, Ic, q);
        for (int i = 0; i < 6; i++) {
            qd[i] = uniform(-3, 3);
            qdd[i] = uniform(-10, 10);
        }
        sys s;
        build_floating(&s, m, c, Ic);
        assert_int_equal(mbd_inverse_dynamics(s.model, s.data, q, qd, qdd, NULL, 0, tau),
                         MBD_OK);
        double R[9], E[9], Ed[9], w[3], al[3], t3[3], rc[3], Icw[9];
        rot_tb(R, q + 3);
        tu_rate_matrix(E, q[3], q[4]);
        tu_rate_matrix_dot(Ed, q[3], q[4], qd[3], qd[4]);
        tu_mat3_vec(w, E, qd + 3);
        tu_mat3_vec(al, E, qdd + 3);
        tu_mat3_vec(t3, Ed, qd + 3);
        for (int i = 0; i < 3; i++)
            al[i] += t3[i];
        tu_mat3_vec(rc, R, c);
        rotate_tensor(Icw, R, Ic);
        double axr[3], wxr[3], wxwxr[3], F[3], nc[3], Iw[3], wxIw[3], rxF[3], nO[3];
        tu_cross(axr, al, rc);
        tu_cross(wxr, w, rc);
        tu_cross(wxwxr, w, wxr);
        for (int i = 0; i < 3; i++)
            F[i] = m * (qdd[i] + axr[i] + wxwxr[i]);
        F[2] += m * G0;
        tu_mat3_vec(nc, Icw, al);
        tu_mat3_vec(Iw, Icw, w);
        tu_cross(wxIw, w, Iw);
        tu_cross(rxF, rc, F);
        for (int i = 0; i < 3; i++)
            nO[i] = nc[i] + wxIw[i] + rxF[i];
        double want[6];
        memcpy(want, F, sizeof F);
        tu_mat3t_vec(want + 3, E, nO);
        tu_assert_rel_close(tau, want, 6, 1e-12, m * G0, "floating tau in motion");
        destroy(&s);
    }
}

/* T = m |v_c|^2 / 2 + w.I w / 2 with v_c = v_O + w x rc; V = m G0 z_com */
static void test_floating_body_energy_by_hand(void **state)
{
    (void)state;
    for (int k = 0; k < 300; k++) {
        double m, c[3], Ic[9], q[6], qd[6];
        random_floating(&m, c, Ic, q);
        for (int i = 0; i < 6; i++)
            qd[i] = uniform(-3, 3);
        sys s;
        build_floating(&s, m, c, Ic);
        double R[9], E[9], w[3], rc[3], Icw[9], wxr[3], vc[3], Iw[3], T, V;
        rot_tb(R, q + 3);
        tu_rate_matrix(E, q[3], q[4]);
        tu_mat3_vec(w, E, qd + 3);
        tu_mat3_vec(rc, R, c);
        rotate_tensor(Icw, R, Ic);
        tu_cross(wxr, w, rc);
        for (int i = 0; i < 3; i++)
            vc[i] = qd[i] + wxr[i];
        tu_mat3_vec(Iw, Icw, w);
        double Tw = 0.5 * m * dot(vc, vc) + 0.5 * dot(w, Iw);
        double Vw = m * G0 * (q[2] + rc[2]);
        assert_int_equal(mbd_energy(s.model, s.data, q, qd, &T, &V), MBD_OK);
        tu_assert_rel_close(&T, &Tw, 1, 1e-12, 0.0, "floating T");
        tu_assert_rel_close(&V, &Vw, 1, 1e-12, m * G0, "floating V");
        /* each output may be NULL */
        double T2 = 0.0, V2 = 0.0;
        assert_int_equal(mbd_energy(s.model, s.data, q, qd, &T2, NULL), MBD_OK);
        assert_int_equal(mbd_energy(s.model, s.data, q, qd, NULL, &V2), MBD_OK);
        assert_true(T2 == T && V2 == V);
        destroy(&s);
    }
}

/* ---- two bodies: centre of mass and momentum ----------------------------------------------- */

/* two free bodies: com = sum m_i c_i / M; momentum about P:
 * [sum I_i w_i + (c_i - P) x m_i v_ci; sum m_i v_ci] */
static void test_two_free_bodies_com_and_momentum_by_hand(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double m[2], c[2][3], Ic[2][9], q[12], qd[12];
        mbd_model *model = mbd_model_create();
        for (int b = 0; b < 2; b++) {
            random_floating(&m[b], c[b], Ic[b], q + 6 * b);
            mbd_body_def d = mbd_body_default();
            d.name = b ? "second" : "first";
            d.joint = MBD_JOINT_FLOATING;
            d.mass = m[b];
            memcpy(d.com, c[b], sizeof c[b]);
            memcpy(d.inertia, Ic[b], sizeof Ic[b]);
            assert_int_equal(mbd_model_add_body(model, &d, NULL), MBD_OK);
        }
        sys s;
        finish(&s, model);
        for (int i = 0; i < 12; i++)
            qd[i] = uniform(-3, 3);
        double P[3] = {uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};

        double Mt = m[0] + m[1], comw[3] = {0, 0, 0}, hw[6] = {0, 0, 0, 0, 0, 0};
        double qe[12], qde[12];
        for (int b = 0; b < 2; b++) {
            int qa = mbd_body_q_address(s.model, b), va = mbd_body_dof_address(s.model, b);
            memcpy(qe + qa, q + 6 * b, 6 * sizeof *q);
            memcpy(qde + va, qd + 6 * b, 6 * sizeof *qd);
            const double *qb = q + 6 * b, *vb = qd + 6 * b;
            double R[9], E[9], w[3], rc[3], cw[3], wxr[3], vc[3], Icw[9], Iw[3], d[3], dxp[3];
            rot_tb(R, qb + 3);
            tu_rate_matrix(E, qb[3], qb[4]);
            tu_mat3_vec(w, E, vb + 3);
            tu_mat3_vec(rc, R, c[b]);
            tu_cross(wxr, w, rc);
            rotate_tensor(Icw, R, Ic[b]);
            tu_mat3_vec(Iw, Icw, w);
            for (int i = 0; i < 3; i++) {
                cw[i] = qb[i] + rc[i];
                vc[i] = vb[i] + wxr[i];
                comw[i] += m[b] * cw[i] / Mt;
                d[i] = cw[i] - P[i];
                hw[3 + i] += m[b] * vc[i];
            }
            tu_cross(dxp, d, vc);
            for (int i = 0; i < 3; i++)
                hw[i] += Iw[i] + m[b] * dxp[i];
        }
        double com[3], mass, h[6];
        assert_int_equal(mbd_center_of_mass(s.model, s.data, qe, com, &mass), MBD_OK);
        tu_assert_rel_close(&mass, &Mt, 1, 1e-15, 0.0, "total mass");
        tu_assert_rel_close(com, comw, 3, 1e-13, 1.0, "centre of mass");
        double Mq = mbd_model_total_mass(s.model);
        tu_assert_rel_close(&Mq, &Mt, 1, 1e-15, 0.0, "model total mass");
        assert_int_equal(mbd_momentum(s.model, s.data, qe, qde, P, h), MBD_OK);
        tu_assert_rel_close(h, hw, 6, 1e-12, 0.0, "momentum about P");
        destroy(&s);
    }
}

/* a chain: body 1 slides along world x, body 2 turns about z on it at (0, dy, 0).
 * c2 = (x, dy, 0) + Rz(phi) r2, v_c2 = (xd, 0, 0) + phid z x Rz(phi) r2, w2 = phid z */
static void test_slider_with_rotor_com_and_momentum_by_hand(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double m1 = uniform(0.5, 5), m2 = uniform(0.1, 3), dy = uniform(-1, 1);
        double r1[3] = {uniform(-0.3, 0.3), uniform(-0.3, 0.3), uniform(-0.3, 0.3)};
        double r2[3] = {uniform(-0.3, 0.3), uniform(-0.3, 0.3), uniform(-0.3, 0.3)};
        double I1[9], I2[9];
        random_inertia(I1, 0.1);
        random_inertia(I2, 0.1);
        mbd_model *model = mbd_model_create();
        mbd_body_def d = mbd_body_default();
        int id1, id2;
        d.name = "carriage";
        d.joint = MBD_JOINT_PRISMATIC;
        set3(d.axis, 1, 0, 0);
        d.mass = m1;
        memcpy(d.com, r1, sizeof r1);
        memcpy(d.inertia, I1, sizeof I1);
        assert_int_equal(mbd_model_add_body(model, &d, &id1), MBD_OK);
        d = mbd_body_default();
        d.name = "rotor";
        d.parent = id1;
        d.joint = MBD_JOINT_REVOLUTE;
        set3(d.axis, 0, 0, 1);
        set3(d.pos, 0, dy, 0);
        d.mass = m2;
        memcpy(d.com, r2, sizeof r2);
        memcpy(d.inertia, I2, sizeof I2);
        assert_int_equal(mbd_model_add_body(model, &d, &id2), MBD_OK);
        sys s;
        finish(&s, model);

        double x = uniform(-1, 1), phi = uniform(-PI, PI), xd = uniform(-3, 3);
        double phid = uniform(-5, 5);
        double q[2], qd[2];
        q[mbd_body_q_address(s.model, id1)] = x;
        q[mbd_body_q_address(s.model, id2)] = phi;
        qd[mbd_body_dof_address(s.model, id1)] = xd;
        qd[mbd_body_dof_address(s.model, id2)] = phid;

        double Rz[9] = {cos(phi), -sin(phi), 0, sin(phi), cos(phi), 0, 0, 0, 1};
        double c1[3] = {x + r1[0], r1[1], r1[2]}, v1[3] = {xd, 0, 0};
        double rr[3], z[3] = {0, 0, 1}, zxr[3], c2[3], v2[3], w2[3] = {0, 0, phid};
        tu_mat3_vec(rr, Rz, r2);
        tu_cross(zxr, z, rr);
        for (int i = 0; i < 3; i++) {
            c2[i] = (i == 0 ? x : i == 1 ? dy : 0.0) + rr[i];
            v2[i] = v1[i] + phid * zxr[i];
        }
        double Mt = m1 + m2, comw[3], hw[6], I2w[9], I2wv[3], a1[3], a2[3];
        for (int i = 0; i < 3; i++) {
            comw[i] = (m1 * c1[i] + m2 * c2[i]) / Mt;
            hw[3 + i] = m1 * v1[i] + m2 * v2[i];
        }
        /* about the world origin */
        rotate_tensor(I2w, Rz, I2);
        tu_mat3_vec(I2wv, I2w, w2);
        tu_cross(a1, c1, v1);
        tu_cross(a2, c2, v2);
        for (int i = 0; i < 3; i++)
            hw[i] = m1 * a1[i] + m2 * a2[i] + I2wv[i];

        double com[3], h[6];
        assert_int_equal(mbd_center_of_mass(s.model, s.data, q, com, NULL), MBD_OK);
        tu_assert_rel_close(com, comw, 3, 1e-13, 1.0, "chain centre of mass");
        assert_int_equal(mbd_momentum(s.model, s.data, q, qd, NULL, h), MBD_OK);
        tu_assert_rel_close(h, hw, 6, 1e-12, 0.0, "chain momentum about origin");
        destroy(&s);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_point_mass_pendulum_tau_is_ml2_qdd_plus_mgl_sin_q),
        cmocka_unit_test(test_pendulum_with_inertia_adds_parallel_axis_term),
        cmocka_unit_test(test_pendulum_joint_wrench_is_newton_on_the_bob),
        cmocka_unit_test(test_pendulum_energy_is_half_ml2_qd2_and_minus_mgl_cos_q),
        cmocka_unit_test(test_inclined_slider_tau_is_m_qdd_plus_m_g_axis_z),
        cmocka_unit_test(test_helical_tau_is_J_plus_m_p2_qdd_plus_gravity),
        cmocka_unit_test(test_top_steady_precession_needs_only_psi_torque),
        cmocka_unit_test(test_top_precessing_at_gyroscopic_rate_needs_no_torque),
        cmocka_unit_test(test_spherical_joint_matches_euler_equations_about_pivot),
        cmocka_unit_test(test_floating_body_at_rest_joint_holds_the_weight),
        cmocka_unit_test(test_floating_body_at_rest_base_wrench_is_weight_through_com),
        cmocka_unit_test(test_floating_body_in_motion_matches_newton_euler),
        cmocka_unit_test(test_floating_body_energy_by_hand),
        cmocka_unit_test(test_two_free_bodies_com_and_momentum_by_hand),
        cmocka_unit_test(test_slider_with_rotor_com_and_momentum_by_hand),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
