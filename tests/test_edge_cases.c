/*
 * test_edge_cases.c - numerical edge cases with stated behaviour (docs/reliability.md):
 *   - gimbal lock of the Tait-Bryan joints: inverse dynamics stays defined and finite (checked
 *     against a closed form at the lock), mbd_tait_bryan_rates reports MBD_ERR_SINGULAR,
 *     forward dynamics (where the library has it) reports MBD_ERR_SINGULAR, never NaN;
 *   - massless bodies: allowed where a child carries mass (closed-form mass matrix of a
 *     universal joint made of two revolutes); a massless leaf on a moving joint transmits
 *     nothing, and its mass matrix row is zero;
 *   - extreme scales: a micro-positioning stage (1e-3 kg, 1e-3 m) beside and on a 10 m,
 *     1e4 kg crane, in one model: ID against M qdd + h row by row, closed forms for the stage;
 *   - chains of 100,000 bodies, run on a thread with a 256 KiB stack (a recursive algorithm
 *     would overflow it): static torques and the tip position against closed forms, also a
 *     100,000-link URDF;
 *   - NaN and +-Inf in every entry of every input vector of every call: MBD_ERR_NONFINITE,
 *     and the workspace's earlier results are still there afterwards;
 *   - a workspace used with another model: MBD_ERR_MISUSE from every call.
 * Closed forms are derived in the comments; the rotations come from testutil (hand-written).
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "mbd.h"
#include "models/models.h"
#include "testutil.h"

#define PI 3.14159265358979323846

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int all_finite(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

/* tau = M qdd + h, row by row: each row compared relative to the size of its own terms,
 * sum_j |M_ij qdd_j| + |h_i| + |tau_i|, the scale that rounding errors are relative to */
static void assert_id_matches_crba(const char *what, const mbd_model *m, mbd_data *d,
                                   const double *q, const double *qd, const double *qdd,
                                   double rtol)
{
    int nv = mbd_model_nv(m);
    double *tau = tu_alloc(nv), *h = tu_alloc(nv), *M = tu_alloc(nv * nv);
    TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, tau));
    TU_OK(mbd_bias_forces(m, d, q, qd, h));
    TU_OK(mbd_mass_matrix(m, d, q, M));
    assert_true(all_finite(tau, nv) && all_finite(h, nv) && all_finite(M, nv * nv));
    for (int i = 0; i < nv; i++) {
        double r = h[i], scale = fabs(h[i]) + fabs(tau[i]);
        for (int j = 0; j < nv; j++) {
            r += M[i * nv + j] * qdd[j];
            scale += fabs(M[i * nv + j] * qdd[j]);
        }
        char label[160];
        snprintf(label, sizeof label, "%s row %d", what, i);
        if (scale > 0.0)
            TU_ASSERT_CLOSE(label, &tau[i], &r, 1, rtol, scale);
        else
            assert_true(tau[i] == 0.0);
    }
    free(tau), free(h), free(M);
}

/* ---- gimbal lock ------------------------------------------------------------------------------ */

/* R (parent <- body) times diag(I) times R^T: the body's inertia in parent axes */
static void inertia_in_parent(double out[9], const double R[9], const double I[3])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double s = 0.0;
            for (int k = 0; k < 3; k++)
                s += R[3 * i + k] * I[k] * R[3 * j + k];
            out[3 * i + j] = s;
        }
}

static void test_tait_bryan_rates_at_gimbal_lock_are_singular(void **state)
{
    (void)state;
    const double locks[] = { PI / 2, -PI / 2, PI / 2 - 1e-13, -PI / 2 + 5e-13, 3 * PI / 2 };
    unsigned seed = 3u;
    for (size_t k = 0; k < sizeof locks / sizeof locks[0]; k++)
        for (int rep = 0; rep < 10; rep++) {
            double tb[3] = { tu_uniform(&seed, -PI, PI), locks[k], tu_uniform(&seed, -PI, PI) };
            double omega[3], rates[3] = { 7.0, 7.0, 7.0 };
            tu_uniform_vec(&seed, omega, 3, -2.0, 2.0);
            assert_int_equal(mbd_tait_bryan_rates(rates, tb, omega), MBD_ERR_SINGULAR);
            assert_true(rates[0] == 7.0 && rates[1] == 7.0 && rates[2] == 7.0);  /* untouched */
            assert_true(strlen(mbd_last_message()) > 0);
        }
    /* close to the lock, but outside the threshold: rates exist and give omega back */
    for (int rep = 0; rep < 10; rep++) {
        double tb[3] = { tu_uniform(&seed, -PI, PI), PI / 2 - 1e-6, tu_uniform(&seed, -PI, PI) };
        double omega[3], rates[3], E[9], back[3];
        tu_uniform_vec(&seed, omega, 3, -2.0, 2.0);
        assert_int_equal(mbd_tait_bryan_rates(rates, tb, omega), MBD_OK);
        assert_true(all_finite(rates, 3));
        tu_rate_matrix(E, tb[0], tb[1]);
        tu_mat3_vec(back, E, rates);
        /* E has condition ~1e6 here: the residual is relative to |rates| */
        TU_ASSERT_CLOSE("rates near lock", back, omega, 3, 1e-9, tu_max_abs(rates, 3));
    }
}

/* One body on a spherical (or floating) joint, centre of mass at the joint centre, principal
 * inertia I in body axes. */
static mbd_model *ball_model(mbd_joint_type type, const double I[3], double mass)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    mbd_body_def d = mbd_body_default();
    d.joint = type;
    d.mass = mass;
    d.inertia[0] = I[0], d.inertia[4] = I[1], d.inertia[8] = I[2];
    TU_OK(mbd_model_add_body(m, &d, NULL));
    TU_OK(mbd_model_finalize(m));
    return m;
}

/* Spherical joint at psi = +-pi/2. The angular velocity in parent axes is omega = E qd and
 * its derivative E qdd + Edot qd; with the centre of mass at the joint centre gravity has no
 * moment, so the torque about the centre is n = Iw omegadot + omega x Iw omega (Iw = R I R^T),
 * and the generalised forces, conjugate to the rates, are tau = E^T n. All finite at the lock. */
static void test_spherical_inverse_dynamics_at_gimbal_lock(void **state)
{
    (void)state;
    const double I[3] = { 0.3, 0.5, 0.7 };
    mbd_model *m = ball_model(MBD_JOINT_SPHERICAL, I, 2.0);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    unsigned seed = 21u;
    for (int rep = 0; rep < 40; rep++) {
        double q[3] = { tu_uniform(&seed, -PI, PI), rep % 2 ? PI / 2 : -PI / 2,
                        tu_uniform(&seed, -PI, PI) };
        double qd[3], qdd[3], tau[3];
        tu_uniform_vec(&seed, qd, 3, -2.0, 2.0);
        tu_uniform_vec(&seed, qdd, 3, -2.0, 2.0);
        TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, tau));
        assert_true(all_finite(tau, 3));

        double R[9], Iw[9], E[9], Ed[9], w[3], wd[3], t[3], Iww[3], n[3], want[3];
        tu_tait_bryan(R, q[0], q[1], q[2]);
        inertia_in_parent(Iw, R, I);
        tu_rate_matrix(E, q[0], q[1]);
        tu_rate_matrix_dot(Ed, q[0], q[1], qd[0], qd[1]);
        tu_mat3_vec(w, E, qd);
        tu_mat3_vec(wd, E, qdd);
        tu_mat3_vec(t, Ed, qd);
        for (int k = 0; k < 3; k++)
            wd[k] += t[k];
        tu_mat3_vec(n, Iw, wd);
        tu_mat3_vec(Iww, Iw, w);
        tu_cross(t, w, Iww);
        for (int k = 0; k < 3; k++)
            n[k] += t[k];
        tu_mat3t_vec(want, E, n);
        TU_ASSERT_CLOSE("spherical ID at gimbal lock", tau, want, 3, 1e-12, 1.0);
        assert_id_matches_crba("spherical at lock", m, d, q, qd, qdd, 1e-12);
    }
    mbd_data_free(d);
    mbd_model_free(m);
}

/* The floating joint (x, y, z, Tait-Bryan) at the lock, on a random tree: ID, CRBA, energy
 * finite; ID = M qdd + h. */
static void test_floating_base_tree_at_gimbal_lock(void **state)
{
    (void)state;
    int mask = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_SPHERICAL) | (1 << MBD_JOINT_PRISMATIC);
    mbd_model *m;
    assert_int_equal(models_random_tree(12, 808u, mask, 1, &m), MBD_OK);
    int nq = mbd_model_nq(m), nv = mbd_model_nv(m), nb = mbd_model_body_count(m);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv);
    unsigned seed = 4u;
    for (int rep = 0; rep < 10; rep++) {
        models_random_state(m, &seed, q, qd, qdd);
        /* every Tait-Bryan joint (the base and the spherical ones) at the lock */
        for (int b = 0; b < nb; b++) {
            int qa = mbd_body_q_address(m, b), nd = mbd_body_dof_count(m, b);
            if (nd == 3)
                q[qa + 1] = rep % 2 ? PI / 2 : -PI / 2;
            else if (nd == 6)
                q[qa + 4] = PI / 2;
        }
        assert_id_matches_crba("tree at lock", m, d, q, qd, qdd, 1e-11);
        double ek, ep;
        TU_OK(mbd_energy(m, d, q, qd, &ek, &ep));
        assert_true(isfinite(ek) && isfinite(ep) && ek >= 0.0);
    }
    free(q), free(qd), free(qdd);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_forward_dynamics_at_gimbal_lock_is_singular(void **state)
{
    (void)state;
    const double I[3] = { 0.3, 0.5, 0.7 };
    mbd_joint_type types[2] = { MBD_JOINT_SPHERICAL, MBD_JOINT_FLOATING };
    for (int t = 0; t < 2; t++) {
        mbd_model *m = ball_model(types[t], I, 2.0);
        int nv = mbd_model_nv(m), pa = nv == 3 ? 1 : 4;
        mbd_data *d = mbd_data_create(m);
        assert_non_null(d);
        double q[6] = { 0 }, qd[6] = { 0.1, -0.2, 0.3, 0.1, 0.2, -0.3 }, tau[6] = { 1, 2, 3, 4, 5, 6 };
        double qdd[6];
        q[pa] = PI / 2;
        for (int k = 0; k < 6; k++)
            qdd[k] = 7.0;
        assert_int_equal(mbd_forward_dynamics(m, d, q, qd, tau, NULL, 0, qdd), MBD_ERR_SINGULAR);
        for (int k = 0; k < nv; k++)
            assert_false(isnan(qdd[k]));
        for (int k = 0; k < 6; k++)
            qdd[k] = 7.0;
        assert_int_equal(mbd_forward_dynamics_crba(m, d, q, qd, tau, NULL, 0, qdd),
                         MBD_ERR_SINGULAR);
        for (int k = 0; k < nv; k++)
            assert_false(isnan(qdd[k]));
        /* away from the lock it solves M qdd = tau - h */
        q[pa] = PI / 2 - 0.1;
        TU_OK(mbd_forward_dynamics(m, d, q, qd, tau, NULL, 0, qdd));
        double back[6];
        TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, back));
        TU_ASSERT_CLOSE("FD then ID near lock", back, tau, nv, 1e-9, 1.0);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

/* ---- massless bodies ------------------------------------------------------------------------- */

/* A universal joint made of a massless body: revolute about z, then revolute about x of the
 * massless body, carrying a body with principal inertia (a, b, c) and its centre of mass on
 * both axes. Angular velocity in the carried body's axes: w = Rx(q2)^T e_z qd1 + e_x qd2 =
 * (qd2, sin q2 qd1, cos q2 qd1), so T = (a qd2^2 + (b sin^2 q2 + c cos^2 q2) qd1^2) / 2:
 * M = diag(b sin^2 q2 + c cos^2 q2, a); gravity has no moment about the centre of mass. */
static void test_massless_body_with_massive_child(void **state)
{
    (void)state;
    const double a = 0.2, b = 0.35, c = 0.5;
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    mbd_body_def d = mbd_body_default();
    d.name = "cross";
    d.joint = MBD_JOINT_REVOLUTE;       /* massless, axis z */
    assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_WARNING);
    assert_int_equal(mbd_model_warning_count(m), 1);
    d = mbd_body_default();
    d.name = "yoke";
    d.parent = 0;
    d.joint = MBD_JOINT_REVOLUTE;
    d.axis[0] = 1.0, d.axis[2] = 0.0;
    d.mass = 3.0;
    d.inertia[0] = a, d.inertia[4] = b, d.inertia[8] = c;
    assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_OK);
    assert_true(mbd_model_finalize(m) >= 0);
    mbd_data *w = mbd_data_create(m);
    assert_non_null(w);
    unsigned seed = 9u;
    for (int rep = 0; rep < 20; rep++) {
        double q[2], qd[2], qdd[2], M[4];
        tu_uniform_vec(&seed, q, 2, -PI, PI);
        tu_uniform_vec(&seed, qd, 2, -2.0, 2.0);
        tu_uniform_vec(&seed, qdd, 2, -2.0, 2.0);
        TU_OK(mbd_mass_matrix(m, w, q, M));
        double s = sin(q[1]), co = cos(q[1]);
        double want[4] = { b * s * s + c * co * co, 0.0, 0.0, a };
        TU_ASSERT_CLOSE("universal joint M", M, want, 4, 1e-12, 1.0);
        assert_true(tu_cholesky_ok(M, 2));
        assert_id_matches_crba("universal joint", m, w, q, qd, qdd, 1e-12);
        double ek;
        TU_OK(mbd_energy(m, w, q, qd, &ek, NULL));
        double tk = 0.5 * (a * qd[1] * qd[1] + want[0] * qd[0] * qd[0]);
        TU_ASSERT_CLOSE("universal joint T", &ek, &tk, 1, 1e-12, 1.0);
        double tau[2], back[2];
        tu_uniform_vec(&seed, tau, 2, -1.0, 1.0);
        TU_OK(mbd_forward_dynamics(m, w, q, qd, tau, NULL, 0, qdd));
        TU_OK(mbd_inverse_dynamics(m, w, q, qd, qdd, NULL, 0, back));
        TU_ASSERT_CLOSE("universal joint FD", back, tau, 2, 1e-10, 1.0);
    }
    mbd_data_free(w);
    mbd_model_free(m);
}

/* A massless leaf on a moving joint carries nothing: its generalised force is zero whatever
 * its acceleration, its mass-matrix row and column are zero, and forward dynamics (which
 * would divide by its zero articulated inertia) reports MBD_ERR_SINGULAR. */
static void test_massless_leaf_on_moving_joint(void **state)
{
    (void)state;
    mbd_joint_type leaf_types[] = { MBD_JOINT_REVOLUTE, MBD_JOINT_PRISMATIC, MBD_JOINT_SPHERICAL };
    for (size_t t = 0; t < sizeof leaf_types / sizeof leaf_types[0]; t++) {
        mbd_model *m = mbd_model_create();
        assert_non_null(m);
        mbd_body_def d = mbd_body_default();
        d.joint = MBD_JOINT_REVOLUTE;
        d.axis[0] = 0.0, d.axis[1] = 1.0, d.axis[2] = 0.0;
        d.mass = 1.5;
        d.com[0] = 0.2;
        d.inertia[0] = 0.01, d.inertia[4] = 0.02, d.inertia[8] = 0.02;
        TU_OK(mbd_model_add_body(m, &d, NULL));
        d = mbd_body_default();
        d.parent = 0;
        d.joint = leaf_types[t];
        d.pos[0] = 0.4;
        d.axis[0] = 1.0, d.axis[1] = 1.0, d.axis[2] = 0.0;
        assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_WARNING);
        TU_OK(mbd_model_finalize(m));
        int nv = mbd_model_nv(m);
        mbd_data *w = mbd_data_create(m);
        assert_non_null(w);
        unsigned seed = 31u;
        double q[4], qd[4], qdd[4], tau[4], M[16];
        models_random_state(m, &seed, q, qd, qdd);
        TU_OK(mbd_inverse_dynamics(m, w, q, qd, qdd, NULL, 0, tau));
        TU_OK(mbd_mass_matrix(m, w, q, M));
        for (int i = 1; i < nv; i++) {
            assert_true(tau[i] == 0.0);
            for (int j = 0; j < nv; j++)
                assert_true(M[i * nv + j] == 0.0 && M[j * nv + i] == 0.0);
        }
        assert_true(M[0] > 0.0);
        for (int k = 0; k < 4; k++)
            qdd[k] = 7.0;
        assert_int_equal(mbd_forward_dynamics(m, w, q, qd, tau, NULL, 0, qdd), MBD_ERR_SINGULAR);
        for (int k = 0; k < nv; k++)
            assert_false(isnan(qdd[k]));
        assert_int_equal(mbd_mass_factor(m, w, q), MBD_ERR_SINGULAR);
        mbd_data_free(w);
        mbd_model_free(m);
    }
}

/* ---- extreme scales -------------------------------------------------------------------------- */

static int add_body(mbd_model *m, int parent, mbd_joint_type type, double ax, double ay, double az,
                    double px, double py, double pz, double mass, double cx, double ix, double iy,
                    double iz)
{
    mbd_body_def d = mbd_body_default();
    d.parent = parent;
    d.joint = type;
    d.axis[0] = ax, d.axis[1] = ay, d.axis[2] = az;
    d.pos[0] = px, d.pos[1] = py, d.pos[2] = pz;
    d.mass = mass;
    d.com[0] = cx;
    d.inertia[0] = ix, d.inertia[4] = iy, d.inertia[8] = iz;
    int id = -1;
    TU_OK(mbd_model_add_body(m, &d, &id));
    return id;
}

/* A micro-positioning stage: x carriage and y carriage of 1 g, millimetre offsets, and a
 * rotary table of 1 g, 1 mm across. */
static int add_stage(mbd_model *m, int parent, double px)
{
    const double g1 = 1e-3, mm = 1e-3;
    int x = add_body(m, parent, MBD_JOINT_PRISMATIC, 1, 0, 0, px, 2 * mm, 0, g1, 0.5 * mm,
                     g1 * mm * mm / 6, g1 * mm * mm / 6, g1 * mm * mm / 6);
    int y = add_body(m, x, MBD_JOINT_PRISMATIC, 0, 1, 0, 0, 0, 1.5 * mm, g1, -0.3 * mm,
                     g1 * mm * mm / 6, g1 * mm * mm / 6, g1 * mm * mm / 6);
    add_body(m, y, MBD_JOINT_REVOLUTE, 0, 0, 1, 0.2 * mm, 0, mm, g1, 0.1 * mm,
             g1 * mm * mm / 12, g1 * mm * mm / 12, g1 * mm * mm / 6);
    return x;
}

/* Crane: 10 m tower of 1e4 kg slewing about z, a 10 m boom of 1e4 kg luffing about y at
 * the top, a 500 kg trolley along the boom; one micro stage on the ground and one on the
 * trolley. */
static mbd_model *crane_model(int *ground_stage)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    const double M = 1e4, L = 10.0;
    int tower = add_body(m, MBD_WORLD, MBD_JOINT_REVOLUTE, 0, 0, 1, 0, 0, 0, M, 0,
                         M * L * L / 12, M * L * L / 12, M);
    int boom = add_body(m, tower, MBD_JOINT_REVOLUTE, 0, 1, 0, 0, 0, L, M, L / 2,
                        M, M * L * L / 12, M * L * L / 12);
    int trolley = add_body(m, boom, MBD_JOINT_PRISMATIC, 1, 0, 0, 1.0, 0, 0, 500.0, 0,
                           50.0, 60.0, 70.0);
    *ground_stage = add_stage(m, MBD_WORLD, 3.0);
    add_stage(m, trolley, 0.0);
    TU_OK(mbd_model_finalize(m));
    return m;
}

static void test_micro_stage_next_to_crane(void **state)
{
    (void)state;
    int gs;
    mbd_model *m = crane_model(&gs);
    int nv = mbd_model_nv(m), nq = mbd_model_nq(m);
    assert_int_equal(nv, 9);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv), *tau = tu_alloc(nv);
    double *M = tu_alloc(nv * nv);
    unsigned seed = 17u;
    int xs = mbd_body_dof_address(m, gs);
    for (int rep = 0; rep < 30; rep++) {
        tu_uniform_vec(&seed, q, nq, -1.0, 1.0);
        tu_uniform_vec(&seed, qd, nv, -1.0, 1.0);
        tu_uniform_vec(&seed, qdd, nv, -1.0, 1.0);
        /* the stages move by millimetres, at millimetres per second (squared) */
        for (int k = 3; k < nv; k++) {
            q[k] *= 1e-3;
            qd[k] *= 1e-3;
            qdd[k] *= 1e-3;
        }
        assert_id_matches_crba("crane + stages", m, d, q, qd, qdd, 1e-10);
        /* The ground stage by Lagrange: carriages x, y and the table's centre of mass at
         * (x + r cos th, y + r sin th) + const (r = 0.1 mm), gravity along the table's axis.
         * The centre-of-mass acceleration of the table is (xdd + ax, ydd + ay) with
         * ax = -r (sin th thdd + cos th thd^2), ay = r (cos th thdd - sin th thd^2), so
         * tau_x = 2 g1 xdd + g1 (xdd + ax), tau_y = g1 ydd + g1 (ydd + ay), and
         * tau_th = g1 r (-sin th (xdd + ax) + cos th (ydd + ay)) + Izz thdd
         *        = (Izz + g1 r^2) thdd + g1 r (-sin th xdd + cos th ydd). */
        TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, tau));
        const double mm = 1e-3, g1 = 1e-3, r = 0.1 * mm, Izz = g1 * mm * mm / 6;
        double th = q[xs + 2], thd = qd[xs + 2], thdd = qdd[xs + 2];
        double xdd = qdd[xs], ydd = qdd[xs + 1];
        double ax = -r * (sin(th) * thdd + cos(th) * thd * thd);
        double ay = r * (cos(th) * thdd - sin(th) * thd * thd);
        double want[3] = { 3 * g1 * xdd + g1 * ax, 2 * g1 * ydd + g1 * ay,
                           (Izz + g1 * r * r) * thdd + g1 * r * (-sin(th) * xdd + cos(th) * ydd) };
        double scale[3] = { 3 * g1 * fabs(xdd) + g1 * r * (fabs(thdd) + thd * thd),
                            2 * g1 * fabs(ydd) + g1 * r * (fabs(thdd) + thd * thd),
                            (Izz + g1 * r * r) * fabs(thdd) + g1 * r * (fabs(xdd) + fabs(ydd)) };
        for (int k = 0; k < 3; k++)
            TU_ASSERT_CLOSE("ground stage closed form", &tau[xs + k], &want[k], 1, 1e-12,
                            scale[k]);
        TU_OK(mbd_mass_matrix(m, d, q, M));
        assert_true(tu_cholesky_ok(M, nv));
        /* the two trees do not couple */
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < nv; j++)
                if (j < xs || j >= xs + 3)
                    assert_true(M[(xs + i) * nv + j] == 0.0);
        /* kinetic energy against qd^T M qd / 2, relative to the sum of its terms' sizes */
        double ek, t = 0.0, tscale = 0.0;
        TU_OK(mbd_energy(m, d, q, qd, &ek, NULL));
        for (int i = 0; i < nv; i++)
            for (int j = 0; j < nv; j++) {
                t += 0.5 * qd[i] * M[i * nv + j] * qd[j];
                tscale += fabs(0.5 * qd[i] * M[i * nv + j] * qd[j]);
            }
        TU_ASSERT_CLOSE("crane + stages T", &ek, &t, 1, 1e-12, tscale);
    }
    free(q), free(qd), free(qdd), free(tau), free(M);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* ---- chains of 100,000 bodies ---------------------------------------------------------------- */

/* Bodies in the long chain: 100,000 by default (about 1.5 s); MBD_CHAIN_BODIES overrides
 * it (make valgrind runs fewer). Building is O(n) (names are hashed) and a workspace caps
 * the tree-sparse mass-matrix factor, so a chain this long gets one in milliseconds. */
static int long_n = 100000;

/* N uniform rods of length L and mass mr along x, each on a revolute joint about y at the
 * end of the previous one. */
static mbd_model *long_chain(int n, double L, double mr)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    for (int i = 0; i < n; i++) {
        mbd_body_def d = mbd_body_default();
        d.parent = i == 0 ? MBD_WORLD : i - 1;
        d.joint = MBD_JOINT_REVOLUTE;
        d.axis[1] = 1.0, d.axis[2] = 0.0;
        d.pos[0] = i == 0 ? 0.0 : L;
        d.mass = mr;
        d.com[0] = L / 2;
        d.inertia[0] = 1e-6 * mr, d.inertia[4] = d.inertia[8] = mr * L * L / 12;
        int rc = mbd_model_add_body(m, &d, NULL);
        if (rc != MBD_OK)
            fail_msg("body %d: %s", i, mbd_last_message());
    }
    TU_OK(mbd_model_finalize(m));
    return m;
}

typedef struct chain_job {
    int ok;
    double seconds[5];
} chain_job;

/* Holding the chain straight and still against gravity (0, 0, -g): the gravity force of rod j,
 * -mr g e_z at x = (j + 1/2) L, has moment (x - x_k) mr g about the +y axis of joint k, so
 * tau_k = -mr g L sum_{j>=k} (j - k + 1/2) = -mr g L (N - k)^2 / 2. Bent uniformly by angle a
 * at every joint, the tip sits at sum_{j=1..N} L (cos j a, 0, -sin j a) (Ry turns x to -z). */
static void *chain_body(void *arg)
{
    chain_job *job = arg;
    const double L = 0.01, mr = 1e-3, g = 9.81;
    double t0 = now();
    mbd_model *m = long_chain(long_n, L, mr);
    double t1 = now();
    mbd_data *d = mbd_data_create(m);
    if (!d)
        fail_msg("mbd_data_create for %d bodies: %s", long_n, mbd_last_message());
    job->seconds[4] = now() - t1;
    t1 = now();
    double *q = tu_alloc(long_n), *tau = tu_alloc(long_n), *want = tu_alloc(long_n);
    TU_OK(mbd_inverse_dynamics(m, d, q, NULL, NULL, NULL, 0, tau));
    for (int k = 0; k < long_n; k++) {
        double r = (double)(long_n - k);
        want[k] = -mr * g * L * r * r / 2;
    }
    /* 1e5 sums of 1e5 terms: rounding grows like n eps ~ 1e-11 */
    TU_ASSERT_CLOSE("long chain static torques", tau, want, long_n, 1e-10, 0.0);
    double t2 = now();
    const double a = 2e-5;
    for (int k = 0; k < long_n; k++)
        q[k] = a;
    TU_OK(mbd_kinematics(m, d, q, NULL, NULL));
    double p[3], tip[3] = { L, 0, 0 }, wtip[3] = { 0, 0, 0 };
    TU_OK(mbd_point_position(m, d, long_n - 1, tip, p));
    for (int j = 1; j <= long_n; j++) {
        wtip[0] += L * cos(j * a);
        wtip[2] -= L * sin(j * a);
    }
    TU_ASSERT_CLOSE("long chain tip", p, wtip, 3, 1e-10, long_n * L);
    /* ABA is O(n) and iterative too: it runs, and its answer is finite */
    TU_OK(mbd_forward_dynamics(m, d, q, NULL, want, NULL, 0, tau));
    assert_true(all_finite(tau, long_n));
    double h0, ek, ep;
    TU_OK(mbd_bias_forces(m, d, q, NULL, tau));
    h0 = tau[0];
    TU_OK(mbd_energy(m, d, q, NULL, &ek, &ep));
    assert_true(isfinite(h0) && ek == 0.0 && isfinite(ep));
    double t3 = now();
    job->seconds[0] = t1 - t0;
    job->seconds[1] = t2 - t1;
    job->seconds[2] = t3 - t2;
    free(q), free(tau), free(want);
    mbd_data_free(d);
    mbd_model_free(m);

    /* the same length as a URDF file: the loader sorts the tree without recursion too */
    size_t cap = (size_t)long_n * 400, len = 0;
    char *xml = malloc(cap);
    assert_non_null(xml);
    len += (size_t)snprintf(xml + len, cap - len, "<robot name=\"long\">\n");
    for (int i = 0; i <= long_n; i++) {
        len += (size_t)snprintf(xml + len, cap - len,
                                "<link name=\"l%d\"><inertial><mass value=\"0.001\"/>"
                                "<inertia ixx=\"1e-9\" iyy=\"1e-8\" izz=\"1e-8\" ixy=\"0\" "
                                "ixz=\"0\" iyz=\"0\"/></inertial></link>\n", i);
        if (i > 0)
            len += (size_t)snprintf(xml + len, cap - len,
                                    "<joint name=\"j%d\" type=\"continuous\"><parent link=\"l%d\"/>"
                                    "<child link=\"l%d\"/><origin xyz=\"0.01 0 0\"/>"
                                    "<axis xyz=\"0 1 0\"/></joint>\n", i, i - 1, i);
    }
    len += (size_t)snprintf(xml + len, cap - len, "</robot>\n");
    assert_true(len < cap);
    double t4 = now();
    mbd_model *u = NULL;
    TU_OK(mbd_urdf_load_string(xml, len, NULL, &u));
    assert_int_equal(mbd_model_nv(u), long_n);
    d = mbd_data_create(u);
    assert_non_null(d);
    q = tu_alloc(long_n);
    tau = tu_alloc(long_n);
    TU_OK(mbd_inverse_dynamics(u, d, q, NULL, NULL, NULL, 0, tau));
    assert_true(all_finite(tau, long_n));
    job->seconds[3] = now() - t4;
    free(q), free(tau), free(xml);
    mbd_data_free(d);
    mbd_model_free(u);
    job->ok = 1;
    return NULL;
}

static void test_long_chain_on_a_small_stack(void **state)
{
    (void)state;
    pthread_attr_t attr;
    pthread_t tid;
    chain_job job = { 0, { 0, 0, 0, 0, 0 } };
    assert_int_equal(pthread_attr_init(&attr), 0);
    /* 256 KiB: 100,000 nested calls would need several MiB */
    assert_int_equal(pthread_attr_setstacksize(&attr, 256 * 1024), 0);
    assert_int_equal(pthread_create(&tid, &attr, chain_body, &job), 0);
    assert_int_equal(pthread_join(tid, NULL), 0);
    pthread_attr_destroy(&attr);
    assert_true(job.ok);
    printf("  %d bodies: build %.3f s, workspace %.3f s, ID %.3f s, kinematics+FD+bias+energy "
           "%.3f s, URDF load+ID %.3f s\n", long_n, job.seconds[0], job.seconds[4],
           job.seconds[1], job.seconds[2], job.seconds[3]);
}

/* ---- NaN and Inf anywhere -------------------------------------------------------------------- */

/* a floating base with a free-jointed child, a spherical and a helical joint */
static mbd_model *small_model(void)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    mbd_body_def d = mbd_body_default();
    d.name = "base";
    d.joint = MBD_JOINT_FLOATING;
    d.mass = 2.0;
    d.com[2] = 0.1;
    d.inertia[0] = 0.1, d.inertia[4] = 0.2, d.inertia[8] = 0.25;
    TU_OK(mbd_model_add_body(m, &d, NULL));
    d.name = "ball";
    d.parent = 0;
    d.joint = MBD_JOINT_SPHERICAL;
    d.pos[0] = 0.3;
    TU_OK(mbd_model_add_body(m, &d, NULL));
    d.name = "screw";
    d.parent = 1;
    d.joint = MBD_JOINT_HELICAL;
    d.pitch = 0.01;
    d.axis[0] = 1.0;
    TU_OK(mbd_model_add_body(m, &d, NULL));
    d.name = "drone";
    d.parent = 0;
    d.joint = MBD_JOINT_FREE;
    TU_OK(mbd_model_add_body(m, &d, NULL));
    TU_OK(mbd_model_finalize(m));
    return m;
}

static const double bad_values[3] = { NAN, INFINITY, -INFINITY };

typedef struct state_in {
    double q[24], qd[24], qdd[24], tau[24], q1[24];
    mbd_load load[2];
    double point[3];
    double dt;
} state_in;

enum { CALL_KIN, CALL_ID, CALL_BIAS, CALL_CRBA, CALL_ENERGY, CALL_COM, CALL_MOMENTUM,
       CALL_INTEGRATE, CALL_DIFFERENCE, CALL_POINT_POS, CALL_POINT_VEL, CALL_POINT_ACC,
       CALL_JOINT_WRENCH, CALL_BASE_WRENCH, CALL_FD, CALL_FD_CRBA, NCALLS };

static const char *const call_names[NCALLS] = {
    "kinematics", "inverse_dynamics", "bias_forces", "mass_matrix", "energy", "center_of_mass",
    "momentum", "integrate_configuration", "configuration_difference", "point_position",
    "point_velocity", "point_acceleration", "joint_wrench", "base_wrench", "forward_dynamics",
    "forward_dynamics_crba",
};

/* Calls number `call` with the inputs in s; the outputs go to scratch. Returns its status,
 * or 1000 when the library has no such function. */
static int do_call(int call, const mbd_model *m, mbd_data *d, state_in *s, double *out)
{
    double e1, e2, c[3];
    switch (call) {
    case CALL_KIN: return mbd_kinematics(m, d, s->q, s->qd, s->qdd);
    case CALL_ID: return mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, s->load, 2, out);
    case CALL_BIAS: return mbd_bias_forces(m, d, s->q, s->qd, out);
    case CALL_CRBA: return mbd_mass_matrix(m, d, s->q, out);
    case CALL_ENERGY: return mbd_energy(m, d, s->q, s->qd, &e1, &e2);
    case CALL_COM: return mbd_center_of_mass(m, d, s->q, c, &e1);
    case CALL_MOMENTUM: return mbd_momentum(m, d, s->q, s->qd, s->point, out);
    case CALL_INTEGRATE: return mbd_integrate_configuration(m, s->q, s->qd, s->dt, out);
    case CALL_DIFFERENCE: return mbd_configuration_difference(m, s->q, s->q1, s->dt, out);
    case CALL_POINT_POS: return mbd_point_position(m, d, 2, s->point, out);
    case CALL_POINT_VEL: return mbd_point_velocity(m, d, 2, s->point, MBD_AXES_WORLD, out);
    case CALL_POINT_ACC: return mbd_point_acceleration(m, d, 2, s->point, MBD_AXES_BODY, out);
    case CALL_JOINT_WRENCH: return mbd_joint_wrench(m, d, 1, MBD_AXES_WORLD, s->point, out);
    case CALL_BASE_WRENCH: return mbd_base_wrench(m, d, s->point, out);
    case CALL_FD: return mbd_forward_dynamics(m, d, s->q, s->qd, s->tau, s->load, 2, out);
    case CALL_FD_CRBA: return mbd_forward_dynamics_crba(m, d, s->q, s->qd, s->tau, s->load, 2, out);
    default: return 1000;
    }
}

/* the doubles each call reads, as (address, count) pairs within s */
static int call_inputs(int call, const mbd_model *m, state_in *s, double **where, int *count)
{
    int nq = mbd_model_nq(m), nv = mbd_model_nv(m), n = 0;
#define IN(p, k) (where[n] = (p), count[n] = (k), n++)
    switch (call) {
    case CALL_KIN: IN(s->q, nq); IN(s->qd, nv); IN(s->qdd, nv); break;
    case CALL_ID: case CALL_FD: case CALL_FD_CRBA:
        IN(s->q, nq); IN(s->qd, nv);
        if (call == CALL_ID)
            IN(s->qdd, nv);
        else
            IN(s->tau, nv);
        for (int l = 0; l < 2; l++) {
            IN(s->load[l].point, 3); IN(s->load[l].force, 3); IN(s->load[l].torque, 3);
        }
        break;
    case CALL_BIAS: case CALL_ENERGY: IN(s->q, nq); IN(s->qd, nv); break;
    case CALL_CRBA: case CALL_COM: IN(s->q, nq); break;
    case CALL_MOMENTUM: IN(s->q, nq); IN(s->qd, nv); IN(s->point, 3); break;
    case CALL_INTEGRATE: IN(s->q, nq); IN(s->qd, nv); IN(&s->dt, 1); break;
    case CALL_DIFFERENCE: IN(s->q, nq); IN(s->q1, nq); IN(&s->dt, 1); break;
    default: IN(s->point, 3); break;
    }
#undef IN
    return n;
}

static void good_state(const mbd_model *m, state_in *s)
{
    memset(s, 0, sizeof *s);
    unsigned seed = 1u;
    int nv = mbd_model_nv(m);
    tu_uniform_vec(&seed, s->qd, nv, -1.0, 1.0);
    tu_uniform_vec(&seed, s->qdd, nv, -1.0, 1.0);
    tu_uniform_vec(&seed, s->tau, nv, -1.0, 1.0);
    assert_int_equal(mbd_neutral_configuration(m, s->q), MBD_OK);
    assert_int_equal(mbd_integrate_configuration(m, s->q, s->qd, 0.7, s->q), MBD_OK);
    assert_int_equal(mbd_integrate_configuration(m, s->q, s->qdd, 0.1, s->q1), MBD_OK);
    s->load[0] = (mbd_load){ 2, MBD_AXES_BODY, { 0.1, 0, 0 }, MBD_AXES_WORLD, { 1, 2, 3 }, { 0.1, 0.2, 0.3 } };
    s->load[1] = (mbd_load){ 3, MBD_AXES_WORLD, { 0, 0.2, 0 }, MBD_AXES_BODY, { -1, 0, 1 }, { 0, 0, 0.5 } };
    s->point[0] = 0.05, s->point[1] = -0.02, s->point[2] = 0.3;
    s->dt = 0.01;
}

/* What the workspace holds, read back through the queries: values and statuses (a query
 * whose results are not valid at the moment says MBD_ERR_MISUSE, and must keep saying so). */
#define SNAP_PER_BODY 34
static void snapshot(const mbd_model *m, mbd_data *d, double *out)
{
    const double pt[3] = { 0.01, 0.02, 0.03 };
    int nb = mbd_model_body_count(m), k = 0;
    for (int b = 0; b < nb; b++) {
        memset(out + k, 0, SNAP_PER_BODY * sizeof *out);
        out[k] = mbd_body_pose(m, d, b, out + k + 4, out + k + 13);
        out[k + 1] = mbd_body_velocity(m, d, b, MBD_AXES_WORLD, out + k + 16);
        out[k + 2] = mbd_body_acceleration(m, d, b, MBD_AXES_WORLD, out + k + 22);
        out[k + 3] = mbd_joint_wrench(m, d, b, MBD_AXES_BODY, pt, out + k + 28);
        k += SNAP_PER_BODY;
    }
}

/* Makes the workspace hold what `call` needs: the joint wrenches for the wrench queries
 * (kinematics, then inverse dynamics), kinematics for the rest (the other way round). */
static void prepare(int call, const mbd_model *m, mbd_data *d, state_in *s, double *out)
{
    if (call == CALL_JOINT_WRENCH || call == CALL_BASE_WRENCH) {
        TU_OK(mbd_kinematics(m, d, s->q, s->qd, s->qdd));
        TU_OK(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, s->load, 2, out));
    } else {
        TU_OK(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, s->load, 2, out));
        TU_OK(mbd_kinematics(m, d, s->q, s->qd, s->qdd));
    }
}

/* Every call, every input entry, NaN, +Inf and -Inf: MBD_ERR_NONFINITE with a message. The
 * workspace's results from the last successful calls (kinematics then inverse dynamics) are
 * still readable and unchanged afterwards: a failed call changes nothing the caller can see
 * but its output arrays. */
static void test_nonfinite_input_anywhere_is_rejected(void **state)
{
    (void)state;
    mbd_model *m = small_model();
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    state_in good, s;
    good_state(m, &good);
    double out[1024], before[4 * SNAP_PER_BODY], after[4 * SNAP_PER_BODY];
    int checked = 0;
    for (int call = 0; call < NCALLS; call++) {
        s = good;
        /* the good inputs work */
        prepare(call, m, d, &s, out);
        int rc = do_call(call, m, d, &s, out);
        if (rc == 1000)
            continue;   /* not in this library build */
        if (rc < 0)
            fail_msg("%s with good inputs: %s (%s)", call_names[call], mbd_status_name(rc),
                     mbd_last_message());
        prepare(call, m, d, &s, out);
        snapshot(m, d, before);
        double *where[16];
        int count[16];
        int nin = call_inputs(call, m, &s, where, count);
        for (int a = 0; a < nin; a++)
            for (int e = 0; e < count[a]; e++)
                for (int v = 0; v < 3; v++) {
                    s = good;
                    double *w[16];
                    int c[16];
                    call_inputs(call, m, &s, w, c);   /* the same fields of this copy */
                    w[a][e] = bad_values[v];
                    rc = do_call(call, m, d, &s, out);
                    if (rc != MBD_ERR_NONFINITE)
                        fail_msg("%s: input %d entry %d = %g: %s, want MBD_ERR_NONFINITE (%s)",
                                 call_names[call], a, e, bad_values[v], mbd_status_name(rc),
                                 mbd_last_message());
                    assert_true(strlen(mbd_last_message()) > 0);
                    checked++;
                }
        snapshot(m, d, after);
        if (memcmp(before, after, sizeof before) != 0)
            fail_msg("%s: a rejected call changed the workspace's results", call_names[call]);
    }
    printf("  %d non-finite inputs rejected\n", checked);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* Model building: every double of mbd_body_def and of the gravity, each entry in turn. */
static void test_nonfinite_model_input_is_rejected(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    mbd_body_def base = mbd_body_default();
    base.joint = MBD_JOINT_HELICAL;
    base.mass = 1.0;
    base.inertia[0] = base.inertia[4] = base.inertia[8] = 0.1;
    TU_OK(mbd_model_add_body(m, &base, NULL));
    base.parent = 0;
    double *fields[] = { base.axis, &base.pitch, base.pos, base.tait_bryan, &base.mass, base.com,
                         base.inertia };
    int counts[] = { 3, 1, 3, 3, 1, 3, 9 };
    for (size_t f = 0; f < sizeof counts / sizeof counts[0]; f++)
        for (int e = 0; e < counts[f]; e++)
            for (int v = 0; v < 3; v++) {
                double keep = fields[f][e];
                fields[f][e] = bad_values[v];
                if (f == 6) {   /* symmetric partner too, so only finiteness is wrong */
                    int i = e / 3, j = e % 3;
                    base.inertia[3 * j + i] = bad_values[v];
                }
                assert_int_equal(mbd_model_add_body(m, &base, NULL), MBD_ERR_NONFINITE);
                assert_int_equal(mbd_model_body_count(m), 1);
                fields[f][e] = keep;
                if (f == 6) {
                    int i = e / 3, j = e % 3;
                    base.inertia[3 * j + i] = base.inertia[3 * i + j];
                }
            }
    base.has_limits = 1;
    base.lower = -1, base.upper = 1, base.effort = 10, base.velocity = 2;
    double *lim[] = { &base.lower, &base.upper, &base.effort, &base.velocity, &base.damping,
                      &base.friction };
    for (size_t f = 0; f < sizeof lim / sizeof lim[0]; f++) {
        double keep = *lim[f];
        *lim[f] = NAN;
        assert_int_equal(mbd_model_add_body(m, &base, NULL), MBD_ERR_NONFINITE);
        *lim[f] = keep;
    }
    for (int e = 0; e < 3; e++)
        for (int v = 0; v < 3; v++) {
            double g[3] = { 0, 0, -9.81 };
            g[e] = bad_values[v];
            assert_int_equal(mbd_model_set_gravity(m, g), MBD_ERR_NONFINITE);
        }
    double g[3];
    mbd_model_gravity(m, g);
    assert_true(g[0] == 0.0 && g[1] == 0.0 && g[2] == -9.81);
    TU_OK(mbd_model_add_body(m, &base, NULL));   /* the good definition still works */
    mbd_model_free(m);

    /* the rotation helpers */
    for (int e = 0; e < 3; e++)
        for (int v = 0; v < 3; v++) {
            double tb[3] = { 0.1, 0.2, 0.3 }, w[3] = { 1, 2, 3 }, rates[3];
            tb[e] = bad_values[v];
            assert_int_equal(mbd_tait_bryan_rates(rates, tb, w), MBD_ERR_NONFINITE);
            tb[e] = 0.2;
            w[e] = bad_values[v];
            assert_int_equal(mbd_tait_bryan_rates(rates, tb, w), MBD_ERR_NONFINITE);
        }
    for (int e = 0; e < 4; e++)
        for (int v = 0; v < 3; v++) {
            double quat[4] = { 1, 0, 0, 0 }, R[9];
            quat[e] = bad_values[v];
            assert_true(mbd_rotation_from_quaternion(R, quat) < 0);
        }
    for (int e = 0; e < 9; e++)
        for (int v = 0; v < 3; v++) {
            double R[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 }, tb[3], quat[4];
            R[e] = bad_values[v];
            assert_true(mbd_tait_bryan_from_rotation(tb, R) < 0);
            assert_true(mbd_quaternion_from_rotation(quat, R) < 0);
        }
}

/* ---- a workspace used with another model --------------------------------------------------- */

static void test_workspace_of_another_model_is_misuse(void **state)
{
    (void)state;
    /* two models of the same shape: the pairing is checked, not just the sizes */
    mbd_model *a = small_model(), *b = small_model();
    mbd_data *da = mbd_data_create(a), *db = mbd_data_create(b);
    assert_non_null(da);
    assert_non_null(db);
    state_in s;
    good_state(a, &s);
    double out[1024];
    for (int call = 0; call < NCALLS; call++) {
        if (call == CALL_INTEGRATE || call == CALL_DIFFERENCE)
            continue;   /* no workspace */
        /* make the workspace of b hold results, so only the pairing is wrong */
        prepare(call, b, db, &s, out);
        int rc = do_call(call, a, db, &s, out);
        if (rc == 1000)
            continue;
        if (rc != MBD_ERR_MISUSE)
            fail_msg("%s(a, data of b): %s, want MBD_ERR_MISUSE", call_names[call],
                     mbd_status_name(rc));
        assert_non_null(strstr(mbd_last_message(), "another model"));
    }
    double R[9], v[6];
    assert_int_equal(mbd_body_pose(a, db, 0, R, NULL), MBD_ERR_MISUSE);
    assert_int_equal(mbd_body_velocity(a, db, 0, MBD_AXES_BODY, v), MBD_ERR_MISUSE);
    assert_int_equal(mbd_body_acceleration(a, db, 0, MBD_AXES_BODY, v), MBD_ERR_MISUSE);
    assert_int_equal(mbd_mass_factor(a, db, s.q), MBD_ERR_MISUSE);
    /* and the right pairs still work */
    TU_OK(mbd_inverse_dynamics(a, da, s.q, s.qd, s.qdd, NULL, 0, out));
    TU_OK(mbd_inverse_dynamics(b, db, s.q, s.qd, s.qdd, NULL, 0, out));
    mbd_data_free(da);
    mbd_data_free(db);
    mbd_model_free(a);
    mbd_model_free(b);
}

int main(void)
{
    const char *env = getenv("MBD_CHAIN_BODIES");
    if (env && atoi(env) > 0)
        long_n = atoi(env);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tait_bryan_rates_at_gimbal_lock_are_singular),
        cmocka_unit_test(test_spherical_inverse_dynamics_at_gimbal_lock),
        cmocka_unit_test(test_floating_base_tree_at_gimbal_lock),
        cmocka_unit_test(test_forward_dynamics_at_gimbal_lock_is_singular),
        cmocka_unit_test(test_massless_body_with_massive_child),
        cmocka_unit_test(test_massless_leaf_on_moving_joint),
        cmocka_unit_test(test_micro_stage_next_to_crane),
        cmocka_unit_test(test_long_chain_on_a_small_stack),
        cmocka_unit_test(test_nonfinite_input_anywhere_is_rejected),
        cmocka_unit_test(test_nonfinite_model_input_is_rejected),
        cmocka_unit_test(test_workspace_of_another_model_is_misuse),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
