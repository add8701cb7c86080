/*
 * test_hdrive.c - the H-drive example model against the paper's closed forms and hand checks.
 *
 * - The recursive engine (mass matrix, bias forces, inverse dynamics) against the 3D closed
 *   form that gen_closed_form.py derives with Lagrange's equations, on hundreds of random
 *   states (tilted and moving platform) and on random parameter sets.
 * - The platform's generalised forces against the joint wrench: [F ; E^T n] (docs/paper.md).
 * - Hand-derived cases: platform at rest (weight and torques of the com offsets), the beam
 *   accelerating along y, the arm spinning at a constant rate, a tilted platform at rest.
 * - The 2D model of appendix C (eqs 44-45) against finite differences of its T and V
 *   (eqs 40-41, typed here): the Lagrange identity.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hdrive/hdrive.h"

#define NQ 8
#define PI 3.14159265358979323846

/* ---- small helpers (own, independent of the library) ------------------------------------ */

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;

static double urand(double lo, double hi)
{
    /* splitmix64 */
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return lo + (hi - lo) * ((double)(z >> 11) / 9007199254740992.0);
}

static double max_abs(const double *a, int n)
{
    double m = 0.0;
    for (int i = 0; i < n; i++)
        m = fmax(m, fabs(a[i]));
    return m;
}

/* max |a - b| relative to the largest entry of a or b (floor: absolute scale for zeros) */
static double rel_diff(const double *a, const double *b, int n, double floor)
{
    double d = 0.0;
    for (int i = 0; i < n; i++)
        d = fmax(d, fabs(a[i] - b[i]));
    return d / fmax(floor, fmax(max_abs(a, n), max_abs(b, n)));
}

static double worst[24];   /* worst relative difference per check, printed at the end */
static const char *worst_name[24];

static void expect_close(int slot, const char *what, const double *a, const double *b, int n,
                         double rtol, double floor)
{
    const double d = rel_diff(a, b, n, floor);
    worst_name[slot] = what;
    if (d > worst[slot])
        worst[slot] = d;
    if (!(d <= rtol)) {
        printf("%s: relative difference %.3e > %.1e\n", what, d, rtol);
        for (int i = 0; i < n; i++)
            printf("  [%d] %.17g  %.17g\n", i, a[i], b[i]);
    }
    assert_true(d <= rtol);
}

static void rot_x(double R[9], double a)
{
    const double c = cos(a), s = sin(a);
    const double r[9] = {1, 0, 0, 0, c, -s, 0, s, c};
    memcpy(R, r, sizeof r);
}

static void rot_y(double R[9], double a)
{
    const double c = cos(a), s = sin(a);
    const double r[9] = {c, 0, s, 0, 1, 0, -s, 0, c};
    memcpy(R, r, sizeof r);
}

static void rot_z(double R[9], double a)
{
    const double c = cos(a), s = sin(a);
    const double r[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
    memcpy(R, r, sizeof r);
}

static void mat3_mul(double out[9], const double A[9], const double B[9])
{
    double t[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            t[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
    memcpy(out, t, sizeof t);
}

static void cross(double out[3], const double a[3], const double b[3])
{
    const double t[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                         a[0] * b[1] - a[1] * b[0]};
    memcpy(out, t, sizeof t);
}

/* active rotation body -> world, R = Rx(theta) Ry(psi) Rz(phi) (the transpose of eq 22) */
static void tait_bryan(double R[9], double theta, double psi, double phi)
{
    double A[9], B[9];
    rot_x(R, theta);
    rot_y(A, psi);
    rot_z(B, phi);
    mat3_mul(R, R, A);
    mat3_mul(R, R, B);
}

/* E of eq 30: omega_world = E [theta_dot psi_dot phi_dot] */
static void rate_matrix(double E[9], double theta, double psi)
{
    const double e[9] = {1, 0, sin(psi), 0, cos(theta), -sin(theta) * cos(psi),
                         0, sin(theta), cos(theta) * cos(psi)};
    memcpy(E, e, sizeof e);
}

static void matvec(double *out, const double *A, const double *x, int n)
{
    for (int i = 0; i < n; i++) {
        double s = 0.0;
        for (int j = 0; j < n; j++)
            s += A[n * i + j] * x[j];
        out[i] = s;
    }
}

/* ---- fixtures ------------------------------------------------------------------------- */

typedef struct fixture {
    hdrive_params p;
    mbd_model *model;
    mbd_data *data;
} fixture;

static int setup(void **state)
{
    static fixture f;
    hdrive_default_params(&f.p);
    if (hdrive_build_model(&f.p, &f.model) < 0 || !f.model)
        return -1;
    f.data = mbd_data_create(f.model);
    if (!f.data)
        return -1;
    *state = &f;
    return 0;
}

static int teardown(void **state)
{
    fixture *f = *state;
    mbd_data_free(f->data);
    mbd_model_free(f->model);
    return 0;
}

/* a random state: tilted (up to 0.5 rad), displaced and moving platform, any beam and arm */
static void random_state(double q[NQ], double qd[NQ], double qdd[NQ])
{
    for (int i = 0; i < 3; i++) {
        q[i] = urand(-0.3, 0.3);
        qd[i] = urand(-1.0, 1.0);
        qdd[i] = urand(-5.0, 5.0);
    }
    q[3] = urand(-0.5, 0.5);
    q[4] = urand(-0.5, 0.5);
    q[5] = urand(-PI, PI);
    q[6] = urand(-0.12, 0.12);
    q[7] = urand(-PI, PI);
    for (int i = 3; i < NQ; i++) {
        qd[i] = urand(-2.0, 2.0);
        qdd[i] = urand(-10.0, 10.0);
    }
    qd[6] = urand(-1.0, 1.0);
}

enum { N_STATES = 400 };

/* ---- the engine against the 3D closed form -------------------------------------------- */

static void check_state(fixture *f, const hdrive_params *p, const double q[NQ],
                        const double qd[NQ], const double qdd[NQ])
{
    double M_e[64], M_c[64], h_e[NQ], h_c[NQ], tau_e[NQ], lam_c[NQ], Mq[NQ], lam_mh[NQ];

    assert_true(mbd_mass_matrix(f->model, f->data, q, M_e) >= 0);
    hdrive_closed_form_M(p, q, M_c);
    expect_close(0, "mass matrix: engine vs closed form", M_e, M_c, 64, 1e-10, 1e-12);

    assert_true(mbd_bias_forces(f->model, f->data, q, qd, h_e) >= 0);
    hdrive_closed_form_H(p, q, qd, h_c);
    expect_close(1, "bias forces: engine vs closed-form H", h_e, h_c, NQ, 1e-10, 1e-12);

    assert_true(mbd_inverse_dynamics(f->model, f->data, q, qd, qdd, NULL, 0, tau_e) >= 0);
    hdrive_closed_form_lambda(p, q, qd, qdd, lam_c);
    expect_close(2, "inverse dynamics: engine vs closed-form lambda", tau_e, lam_c, NQ,
                 1e-10, 1e-12);

    /* the generated lambda is M qdd + H of the same generated file */
    matvec(Mq, M_c, qdd, NQ);
    for (int i = 0; i < NQ; i++)
        lam_mh[i] = Mq[i] + h_c[i];
    expect_close(3, "closed form: lambda vs M qdd + H", lam_mh, lam_c, NQ, 1e-12, 1e-12);
}

static void test_engine_matches_closed_form(void **state)
{
    fixture *f = *state;
    double q[NQ], qd[NQ], qdd[NQ];
    for (int k = 0; k < N_STATES; k++) {
        random_state(q, qd, qdd);
        check_state(f, &f->p, q, qd, qdd);
    }
}

/* random symmetric inertia with principal moments obeying the triangle inequality */
static void random_inertia(double J[9])
{
    const double a = urand(1e-4, 5e-3), b = urand(1e-4, 5e-3);
    const double c = urand(fabs(a - b) + 1e-5, a + b);
    double R[9], RD[9];
    tait_bryan(R, urand(-PI, PI), urand(-1.5, 1.5), urand(-PI, PI));
    const double D[9] = {a, 0, 0, 0, b, 0, 0, 0, c};
    mat3_mul(RD, R, D);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            J[3 * i + j] = RD[3 * i] * R[3 * j] + RD[3 * i + 1] * R[3 * j + 1]
                           + RD[3 * i + 2] * R[3 * j + 2];
    /* exact symmetry, as the closed form reads the upper triangle only */
    J[3] = J[1];
    J[6] = J[2];
    J[7] = J[5];
}

static void test_random_parameters(void **state)
{
    (void)state;
    double q[NQ], qd[NQ], qdd[NQ];
    for (int k = 0; k < 60; k++) {
        fixture f;
        hdrive_default_params(&f.p);
        f.p.m1 = urand(1.0, 5.0);
        f.p.m2 = urand(0.3, 2.0);
        f.p.m3 = urand(0.05, 0.5);
        random_inertia(f.p.J1);
        random_inertia(f.p.J2);
        random_inertia(f.p.J3);
        double *vecs[5] = {f.p.r1lcl, f.p.r21, f.p.r2lcl, f.p.r32, f.p.r3lcl};
        for (int v = 0; v < 5; v++)
            for (int i = 0; i < 3; i++)
                vecs[v][i] = urand(-0.08, 0.08);
        f.p.gravity = urand(5.0, 15.0);
        assert_true(hdrive_build_model(&f.p, &f.model) >= 0);
        assert_non_null(f.model);
        f.data = mbd_data_create(f.model);
        assert_non_null(f.data);
        for (int s = 0; s < 5; s++) {
            random_state(q, qd, qdd);
            check_state(&f, &f.p, q, qd, qdd);
        }
        mbd_data_free(f.data);
        mbd_model_free(f.model);
    }
}

/* ---- the platform's generalised forces are [F ; E^T n] of the joint wrench ----------- */

static void test_platform_wrench(void **state)
{
    fixture *f = *state;
    double q[NQ], qd[NQ], qdd[NQ], tau[NQ], w[6], w0[6], E[9], mine[6];
    for (int k = 0; k < N_STATES; k++) {
        random_state(q, qd, qdd);
        assert_true(mbd_inverse_dynamics(f->model, f->data, q, qd, qdd, NULL, 0, tau) >= 0);
        /* about the platform's geometric centre, world axes: [n ; F] */
        assert_true(mbd_joint_wrench(f->model, f->data, HDRIVE_PLATFORM, MBD_AXES_WORLD, q, w)
                    >= 0);
        rate_matrix(E, q[3], q[4]);
        for (int i = 0; i < 3; i++) {
            mine[i] = w[3 + i];
            mine[3 + i] = E[i] * w[0] + E[3 + i] * w[1] + E[6 + i] * w[2];
        }
        expect_close(4, "platform tau vs [F ; E^T n] of the joint wrench", tau, mine, 6,
                     1e-10, 1e-12);
        /* NULL point in world axes: the world origin, as for mbd_base_wrench */
        static const double world_origin[3] = { 0 };
        double wb[6];
        assert_true(mbd_joint_wrench(f->model, f->data, HDRIVE_PLATFORM, MBD_AXES_WORLD, NULL,
                                     w0) >= 0);
        assert_true(mbd_joint_wrench(f->model, f->data, HDRIVE_PLATFORM, MBD_AXES_WORLD,
                                     world_origin, w) >= 0);
        expect_close(5, "joint wrench about NULL vs about the world origin", w, w0, 6,
                     1e-12, 1e-12);
        assert_true(mbd_base_wrench(f->model, f->data, NULL, wb) >= 0);
        expect_close(5, "joint wrench about NULL vs the base wrench", wb, w0, 6, 1e-12, 1e-12);
    }
}

/* ---- hand-checked cases -------------------------------------------------------------- */

/* Platform level at (x, y, z), phi_p = 0, everything at rest: the bearings carry the weight
 * (0, 0, m g) and the torque of the weights about the geometric centre,
 * n = sum m_i g (c_i - o) x e3 = g (sum m_i dy_i, -sum m_i dx_i, 0). */
static void test_rest_level(void **state)
{
    fixture *f = *state;
    const hdrive_params *p = &f->p;
    const double g = p->gravity;
    for (int variant = 0; variant < 2; variant++) {
        const double y_LM = variant ? -0.07 : 0.05;
        double q[NQ] = {0.1, -0.2, 0.3, 0, 0, 0, y_LM, 0};
        /* the arm's com offset in beam axes, turned by phi_RM about e3 */
        double rho[3];
        if (variant) {
            q[7] = PI / 2; /* Rz(90 deg) (x, y, z) = (-y, x, z) */
            rho[0] = -p->r3lcl[1];
            rho[1] = p->r3lcl[0];
            rho[2] = p->r3lcl[2];
        } else {
            memcpy(rho, p->r3lcl, sizeof rho);
        }
        /* com offsets from the geometric centre, world axes = platform axes */
        double d1[3], d2[3], d3[3];
        for (int i = 0; i < 3; i++) {
            const double slide = i == 1 ? y_LM : 0.0;
            d1[i] = p->r1lcl[i];
            d2[i] = p->r21[i] + slide + p->r2lcl[i];
            d3[i] = p->r21[i] + slide + p->r32[i] + rho[i];
        }
        const double mtot = p->m1 + p->m2 + p->m3;
        double expect[NQ] = {0};
        expect[2] = mtot * g;
        expect[3] = g * (p->m1 * d1[1] + p->m2 * d2[1] + p->m3 * d3[1]);
        expect[4] = -g * (p->m1 * d1[0] + p->m2 * d2[0] + p->m3 * d3[0]);
        /* beam and arm: gravity is normal to e2 and parallel to e3, no actuator load */

        double tau[NQ], lam[NQ];
        assert_true(mbd_inverse_dynamics(f->model, f->data, q, NULL, NULL, NULL, 0, tau) >= 0);
        expect_close(6, "platform at rest: engine vs hand", tau, expect, NQ, 1e-12, 1e-12);
        const double zero[NQ] = {0};
        hdrive_closed_form_lambda(p, q, zero, zero, lam);
        expect_close(13, "platform at rest: closed form vs hand", lam, expect, NQ, 1e-12, 1e-12);
        /* and the total mass */
        assert_true(fabs(mbd_model_total_mass(f->model) - mtot) <= 1e-14 * mtot);
    }
}

/* Tilted platform at rest: the force is still the weight, straight up; the beam's actuator
 * holds beam + arm against the component of gravity along e2: (m2 + m3) g (R e2)_z. */
static void test_rest_tilted(void **state)
{
    fixture *f = *state;
    const hdrive_params *p = &f->p;
    for (int k = 0; k < 50; k++) {
        double q[NQ], qd[NQ], qdd[NQ], tau[NQ], R[9];
        random_state(q, qd, qdd);
        assert_true(mbd_inverse_dynamics(f->model, f->data, q, NULL, NULL, NULL, 0, tau) >= 0);
        tait_bryan(R, q[3], q[4], q[5]);
        const double mtot = p->m1 + p->m2 + p->m3;
        const double force[3] = {0.0, 0.0, mtot * p->gravity};
        expect_close(7, "tilted at rest: force = weight", tau, force, 3, 1e-12, 1e-12);
        const double beam = (p->m2 + p->m3) * p->gravity * R[7];
        expect_close(14, "tilted at rest: beam actuator", &tau[6], &beam, 1, 1e-12,
                     mtot * p->gravity);
    }
}

/* Platform fixed and level, beam starting from rest with acceleration a along y, arm at rest
 * (phi_RM = 0). Beam and arm translate: the bearings add F_y = (m2 + m3) a and, about the
 * geometric centre, sum d_i x m_i (0, a, 0) = a (-sum m_i h_i, 0, sum m_i dx_i), with h_i the
 * heights of the coms above the centre: h2 = z21 + z2lcl, h3 = z21 + z32 + z3lcl. So
 * T_x = -(m2 + m3) a h with h the mass-weighted height. The actuator pushes (m2 + m3) a. */
static void test_beam_accelerating(void **state)
{
    fixture *f = *state;
    const hdrive_params *p = &f->p;
    const double g = p->gravity;
    const double a = 3.5, y_LM = 0.02;
    const double m23 = p->m2 + p->m3;
    /* com offsets from the geometric centre (platform axes = world axes) */
    const double dx2 = p->r21[0] + p->r2lcl[0], dx3 = p->r21[0] + p->r32[0] + p->r3lcl[0];
    const double dy2 = p->r21[1] + y_LM + p->r2lcl[1];
    const double dy3 = p->r21[1] + y_LM + p->r32[1] + p->r3lcl[1];
    const double h2 = p->r21[2] + p->r2lcl[2], h3 = p->r21[2] + p->r32[2] + p->r3lcl[2];
    const double h = (p->m2 * h2 + p->m3 * h3) / m23;

    /* the same with the beam already moving at constant speed adds nothing */
    for (int moving = 0; moving < 2; moving++) {
        const double q[NQ] = {0, 0, 0, 0, 0, 0, y_LM, 0};
        double qd[NQ] = {0}, qdd[NQ] = {0};
        qd[6] = moving ? 0.4 : 0.0;
        qdd[6] = a;
        double expect[NQ] = {0};
        expect[1] = m23 * a;
        expect[2] = (p->m1 + m23) * g;
        expect[3] = -m23 * a * h
                    + g * (p->m1 * p->r1lcl[1] + p->m2 * dy2 + p->m3 * dy3);
        expect[4] = -g * (p->m1 * p->r1lcl[0] + p->m2 * dx2 + p->m3 * dx3);
        expect[5] = a * (p->m2 * dx2 + p->m3 * dx3);
        expect[6] = m23 * a;
        /* the rotary motor keeps the arm from turning: its com, rho = r3lcl from the axis,
         * is dragged along y, torque about e3 = rho_x m3 a */
        expect[7] = p->m3 * a * p->r3lcl[0];

        double tau[NQ], w[6];
        assert_true(mbd_inverse_dynamics(f->model, f->data, q, qd, qdd, NULL, 0, tau) >= 0);
        expect_close(8, "beam accelerating: engine vs hand", tau, expect, NQ, 1e-12, 1e-12);
        double lam[NQ];
        hdrive_closed_form_lambda(p, q, qd, qdd, lam);
        expect_close(15, "beam accelerating: closed form vs hand", lam, expect, NQ, 1e-12,
                     1e-12);
        /* world-axes wrench at the origin: same force and torque (E = I when level) */
        assert_true(mbd_joint_wrench(f->model, f->data, HDRIVE_PLATFORM, MBD_AXES_WORLD, NULL,
                                     w) >= 0);
        const double nf[6] = {expect[3], expect[4], expect[5], expect[0], expect[1], expect[2]};
        expect_close(16, "beam accelerating: joint wrench vs hand", w, nf, 6, 1e-12, 1e-12);
        /* the dynamic part of T_x alone: compare with the static case */
        double tau0[NQ];
        assert_true(mbd_inverse_dynamics(f->model, f->data, q, qd, NULL, NULL, 0, tau0) >= 0);
        const double tx = tau[3] - tau0[3], want = -m23 * a * h;
        assert_true(fabs(tx - want) <= 1e-12 * fabs(want));
        assert_true(tx < 0.0);  /* coms above the centre: pushing +y tips the platform -x */
    }
}

/* Platform fixed and level, beam at rest, arm spinning at constant rate w. The arm's com
 * d3 = r21 + y_LM e2 + r32 + rho, rho = Rz(phi_RM) r3lcl, accelerates by -w^2 (rho_x, rho_y, 0)
 * (centripetal). With omega = w e3 constant, the arm's angular momentum Jw omega turns:
 * d/dt (Jw omega) = omega x Jw omega = w^2 e3 x Rz (J3_xz, J3_yz, J3_zz). So the bearings add
 * F = m3 a3 and n = d3 x m3 a3 + w^2 e3 x Rz J3 e3 to the static load; the beam's actuator
 * supplies the y part of m3 a3; the rotary motor supplies nothing. */
static void test_arm_spinning(void **state)
{
    fixture *f = *state;
    const hdrive_params *p = &f->p;
    const double wr = 6.0, phi = 0.7, y_LM = -0.03;
    const double c = cos(phi), s = sin(phi);
    const double *r3 = p->r3lcl;
    const double rho[3] = {c * r3[0] - s * r3[1], s * r3[0] + c * r3[1], r3[2]};
    double d3[3];
    for (int i = 0; i < 3; i++)
        d3[i] = p->r21[i] + (i == 1 ? y_LM : 0.0) + p->r32[i] + rho[i];
    const double a3[3] = {-wr * wr * rho[0], -wr * wr * rho[1], 0.0};
    const double ma3[3] = {p->m3 * a3[0], p->m3 * a3[1], 0.0};
    double n[3];
    cross(n, d3, ma3);
    /* gyroscopic part: Rz J3 e3 is the third column of J3 turned by phi */
    const double J3e3[3] = {p->J3[2], p->J3[5], p->J3[8]};
    const double L[3] = {c * J3e3[0] - s * J3e3[1], s * J3e3[0] + c * J3e3[1], J3e3[2]};
    n[0] += wr * wr * -L[1];
    n[1] += wr * wr * L[0];

    const double q[NQ] = {0.05, 0.02, -0.1, 0, 0, 0, y_LM, phi};
    double qd[NQ] = {0};
    qd[7] = wr;
    double tau[NQ], tau0[NQ], lam[NQ], dyn[NQ], lam_dyn[NQ];
    assert_true(mbd_inverse_dynamics(f->model, f->data, q, qd, NULL, NULL, 0, tau) >= 0);
    assert_true(mbd_inverse_dynamics(f->model, f->data, q, NULL, NULL, NULL, 0, tau0) >= 0);
    for (int i = 0; i < NQ; i++)
        dyn[i] = tau[i] - tau0[i];
    const double expect[NQ] = {ma3[0], ma3[1], 0.0, n[0], n[1], n[2], ma3[1], 0.0};
    expect_close(9, "arm spinning: engine vs hand", dyn, expect, NQ, 1e-12, 1e-12);
    const double zero[NQ] = {0};
    hdrive_closed_form_lambda(p, q, qd, zero, lam);
    hdrive_closed_form_lambda(p, q, zero, zero, lam_dyn);
    for (int i = 0; i < NQ; i++)
        lam_dyn[i] = lam[i] - lam_dyn[i];
    expect_close(17, "arm spinning: closed form vs hand", lam_dyn, expect, NQ, 1e-12, 1e-12);
    /* the centripetal force has the size m3 w^2 |rho_xy| */
    const double fmag = hypot(dyn[0], dyn[1]);
    assert_true(fabs(fmag - p->m3 * wr * wr * hypot(rho[0], rho[1])) <= 1e-12 * fmag);
}

/* The example's parameters are what hdrive_params.c says they are derived from. */
static void test_parameters(void **state)
{
    fixture *f = *state;
    const hdrive_params *p = &f->p;
    /* the base plate alone is 0.3 * 0.3 * 0.01 * 2700 = 2.43 kg; the platform is heavier */
    assert_true(p->m1 > 2.43);
    assert_true(p->m2 > 0.3 && p->m2 < 3.0);
    assert_true(p->m3 > 0.05 && p->m3 < 1.0);
    assert_true(p->r1lcl[2] > 0.0); /* com slightly above the geometric centre (appendix B) */
    /* offsets with x and y parts and a non-diagonal J3, so every term is exercised */
    assert_true(p->r1lcl[0] != 0.0 && p->r1lcl[1] != 0.0);
    assert_true(p->r21[0] != 0.0 && p->r21[1] != 0.0 && p->r32[0] != 0.0);
    assert_true(p->r3lcl[0] != 0.0 && p->r3lcl[1] != 0.0);
    assert_true(p->J3[1] != 0.0 && p->J3[2] != 0.0 && p->J3[5] != 0.0);
    for (int k = 0; k < 3; k++) {
        const double *J = k == 0 ? p->J1 : k == 1 ? p->J2 : p->J3;
        assert_true(J[1] == J[3] && J[2] == J[6] && J[5] == J[7]);
        /* principal-axis triangle inequality via the diagonal (a necessary condition) */
        assert_true(J[0] + J[4] >= J[8] && J[4] + J[8] >= J[0] && J[0] + J[8] >= J[4]);
    }
    /* Table I */
    assert_true(p->lin_motor_constant == 11.4 && p->rot_motor_constant == 0.144);
    assert_true(p->lin_actuator_count == 2 && p->lin_friction == 2.0);
    assert_true(p->gravity == 9.81);
    /* the model: three bodies, eight DOF named after the paper */
    assert_int_equal(mbd_model_body_count(f->model), 3);
    assert_int_equal(mbd_model_nv(f->model), HDRIVE_NQ);
    assert_int_equal(mbd_model_nq(f->model), HDRIVE_NQ);
    assert_string_equal(mbd_model_dof_name(f->model, 6), "y_LM");
    assert_string_equal(mbd_model_dof_name(f->model, 7), "phi_RM");
    assert_int_equal(mbd_model_find_body(f->model, HDRIVE_BODY_BEAM), HDRIVE_BEAM);
    assert_int_equal(mbd_model_find_body(f->model, HDRIVE_BODY_ARM), HDRIVE_ARM);
}

/* bad arguments: a status, no model */
static void test_build_errors(void **state)
{
    fixture *f = *state;
    mbd_model *m = (mbd_model *)&m;
    assert_int_equal(hdrive_build_model(NULL, &m), MBD_ERR_NULL);
    assert_null(m);
    assert_int_equal(hdrive_build_model(&f->p, NULL), MBD_ERR_NULL);
    /* a negative mass is refused by the library and passed on */
    hdrive_params bad = f->p;
    bad.m2 = -1.0;
    m = (mbd_model *)&m;
    assert_true(hdrive_build_model(&bad, &m) < 0);
    assert_null(m);
}

/* ---- the 2D model of appendix C ------------------------------------------------------ */

static const hdrive2d_params P2 = {2.43, 1.1, 0.0182, 0.0071, 0.045, -9.81};

/* eq 40 and eq 41, q = [y_p z_p y_LM theta_p] */
static double T2(const double q[4], const double qd[4])
{
    const double m1 = P2.m1, m2 = P2.m2, z21 = P2.z21;
    const double y_LM = q[2], th = q[3];
    const double ypd = qd[0], zpd = qd[1], yd = qd[2], thd = qd[3];
    const double vy = ypd + yd * cos(th) + thd * (-y_LM * sin(th) - z21 * cos(th));
    const double vz = zpd + yd * sin(th) + thd * (y_LM * cos(th) - z21 * sin(th));
    return 0.5 * (m1 * (ypd * ypd + zpd * zpd) + m2 * (vy * vy + vz * vz)
                  + (P2.J1 + P2.J2) * thd * thd);
}

static double V2(const double q[4])
{
    return -P2.g * (P2.m1 * q[1] + P2.m2 * (q[1] + q[2] * sin(q[3]) + P2.z21 * cos(q[3])));
}

/* dT/dqd_i by central difference: exact for T quadratic in qd (up to rounding) */
static double T2_qd(const double q[4], const double qd[4], int i)
{
    double a[4], b[4];
    memcpy(a, qd, sizeof a);
    memcpy(b, qd, sizeof b);
    a[i] += 1.0;
    b[i] -= 1.0;
    return 0.5 * (T2(q, a) - T2(q, b));
}

/* 6th-order central difference weights for the first derivative */
static const double FD6[3] = {45.0 / 60.0, -9.0 / 60.0, 1.0 / 60.0};

static void test_2d_mass_matrix_fd(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double q[4], qd[4], M[16], Mfd[16];
        for (int i = 0; i < 4; i++) {
            q[i] = urand(-0.5, 0.5);
            qd[i] = urand(-1.0, 1.0);
        }
        hdrive2d_M(&P2, q, M);
        /* M_ij = d2T / dqd_i dqd_j, exact for a quadratic with unit steps */
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) {
                double a[4];
                memcpy(a, qd, sizeof a);
                a[j] += 1.0;
                const double up = T2_qd(q, a, i);
                a[j] -= 2.0;
                Mfd[4 * i + j] = 0.5 * (up - T2_qd(q, a, i));
            }
        expect_close(10, "2D M (eq 44) vs d2T/dqd2 of eq 40", M, Mfd, 16, 1e-12, 1e-12);
    }
}

/* Lagrange: M qdd + H = d/dt dT/dqd - dT/dq + dV/dq along q(t) = q + qd t + qdd t^2/2. */
static void test_2d_lagrange_fd(void **state)
{
    (void)state;
    const double h = 1e-2;
    for (int k = 0; k < 200; k++) {
        double q[4], qd[4], qdd[4], M[16], H[4], lhs[4], rhs[4];
        for (int i = 0; i < 4; i++) {
            q[i] = urand(-0.5, 0.5);
            qd[i] = urand(-1.0, 1.0);
            qdd[i] = urand(-3.0, 3.0);
        }
        hdrive2d_M(&P2, q, M);
        hdrive2d_H(&P2, q, qd, H);
        matvec(lhs, M, qdd, 4);
        for (int i = 0; i < 4; i++)
            lhs[i] += H[i];
        for (int i = 0; i < 4; i++) {
            double ddt = 0.0, dTq = 0.0, dVq = 0.0;
            for (int s = 1; s <= 3; s++) {
                /* d/dt of dT/dqd_i along the trajectory */
                for (int sign = -1; sign <= 1; sign += 2) {
                    const double t = sign * s * h;
                    double qt[4], qdt[4];
                    for (int j = 0; j < 4; j++) {
                        qt[j] = q[j] + qd[j] * t + 0.5 * qdd[j] * t * t;
                        qdt[j] = qd[j] + qdd[j] * t;
                    }
                    ddt += sign * FD6[s - 1] * T2_qd(qt, qdt, i) / h;
                    /* dT/dq_i and dV/dq_i at fixed qd */
                    double qs[4];
                    memcpy(qs, q, sizeof qs);
                    qs[i] += sign * s * h;
                    dTq += sign * FD6[s - 1] * T2(qs, qd) / h;
                    dVq += sign * FD6[s - 1] * V2(qs) / h;
                }
            }
            rhs[i] = ddt - dTq + dVq;
        }
        /* finite differences of order 6 with h = 1e-2: truncation ~1e-12, rounding ~1e-13 */
        expect_close(11, "2D M qdd + H (eqs 44-45) vs Lagrange on eqs 40-41", lhs, rhs, 4,
                     1e-9, 1e-12);
    }
}

/* At rest, level: the 2D platform's support force is the weight, -g (m1 + m2) > 0 (eq 45). */
static void test_2d_rest(void **state)
{
    (void)state;
    const double q[4] = {0.3, -0.1, 0.05, 0.0}, qd[4] = {0};
    double H[4];
    hdrive2d_H(&P2, q, qd, H);
    const double expect[4] = {0.0, 9.81 * (P2.m1 + P2.m2), 0.0, -P2.g * P2.m2 * 0.05};
    expect_close(12, "2D at rest", H, expect, 4, 1e-14, 1e-12);
}

static int print_margins(void **state)
{
    (void)state;
    for (int i = 0; i < 24; i++)
        if (worst_name[i])
            printf("  worst %-52s %.2e\n", worst_name[i], worst[i]);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parameters),
        cmocka_unit_test(test_build_errors),
        cmocka_unit_test(test_engine_matches_closed_form),
        cmocka_unit_test(test_random_parameters),
        cmocka_unit_test(test_platform_wrench),
        cmocka_unit_test(test_rest_level),
        cmocka_unit_test(test_rest_tilted),
        cmocka_unit_test(test_beam_accelerating),
        cmocka_unit_test(test_arm_spinning),
        cmocka_unit_test(test_2d_mass_matrix_fd),
        cmocka_unit_test(test_2d_lagrange_fd),
        cmocka_unit_test(test_2d_rest),
    };
    int rc = cmocka_run_group_tests(tests, setup, teardown);
    fflush(stderr);
    print_margins(NULL);
    fflush(stdout);
    return rc;
}
