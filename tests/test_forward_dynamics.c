/*
 * test_forward_dynamics.c - mbd_forward_dynamics (ABA), mbd_forward_dynamics_crba and
 * mbd_mass_factor / mbd_mass_solve, checked against inverse dynamics (ID(FD(tau)) = tau
 * and FD(ID(qdd)) = qdd), against each other, against the dense mass matrix, against the
 * H-drive's closed form of the paper (qdd = M^-1 (tau - H)) and against hand-derived closed
 * forms (a pendulum, a free body's Euler equations); the singular cases (a massless leaf,
 * a massless body between two joints on one axis, Tait-Bryan gimbal lock); loads; bad
 * input; and that no call allocates.
 *
 * Models: the standard random trees (testutil.c: every joint type alone and mixed, 1..40
 * bodies, fixed and floating roots), chains of every type, the 7-DOF arm and random trees
 * with free (quaternion) joints built here, since models_random_tree makes none.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd.h"
#include "hdrive/hdrive.h"
#include "models/models.h"
#include "testutil.h"

#define PI 3.14159265358979323846
/* Exact identities are compared to RTOL relative, or, where the mass matrix is badly
 * conditioned, to COND_FACTOR eps kappa_1(M): any solution of M x = b in double precision
 * has a forward error (and a residual, relative to b) of order eps kappa. kappa_1 is
 * computed here from the dense M (mbd_mass_matrix) with our own Cholesky. The worst trees
 * (40 bodies, all floating joints: 240 DOFs) reach kappa_1 ~ 1e7; the others stay below
 * ~1e5, where RTOL governs. */
#define RTOL 1e-10
#define COND_FACTOR 4.0

typedef int (*fd_fn)(const mbd_model *, mbd_data *, const double *, const double *,
                     const double *, const mbd_load *, int, double *);
static const fd_fn fd_paths[2] = { mbd_forward_dynamics, mbd_forward_dynamics_crba };
static const char *const fd_names[2] = { "aba", "crba" };

/* ---- dense linear algebra, independent of the library --------------------------------------- */

/* In-place Cholesky A = L L^T of the symmetric positive definite n x n A (lower triangle
 * used and overwritten by L); returns 0 if a pivot is not positive. */
static int dense_cholesky(double *A, int n)
{
    for (int j = 0; j < n; j++) {
        double p = A[j * n + j];
        for (int k = 0; k < j; k++)
            p -= A[j * n + k] * A[j * n + k];
        if (!(p > 0.0))
            return 0;
        A[j * n + j] = sqrt(p);
        for (int i = j + 1; i < n; i++) {
            double x = A[i * n + j];
            for (int k = 0; k < j; k++)
                x -= A[i * n + k] * A[j * n + k];
            A[i * n + j] = x / A[j * n + j];
        }
    }
    return 1;
}

/* b = A^-1 b with the factor of dense_cholesky */
static void dense_cholesky_solve(const double *L, double *b, int n)
{
    for (int i = 0; i < n; i++) {
        double x = b[i];
        for (int k = 0; k < i; k++)
            x -= L[i * n + k] * b[k];
        b[i] = x / L[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double x = b[i];
        for (int k = i + 1; k < n; k++)
            x -= L[k * n + i] * b[k];
        b[i] = x / L[i * n + i];
    }
}

/* kappa_1(M) = |M|_1 |M^-1|_1 of the model's mass matrix at q */
static double condition_number(const mbd_model *m, mbd_data *d, const double *q)
{
    int nv = mbd_model_nv(m);
    if (nv == 0)
        return 1.0;
    double *M = tu_alloc(nv * nv), *L = tu_alloc(nv * nv), *e = tu_alloc(nv);
    TU_OK(mbd_mass_matrix(m, d, q, M));
    memcpy(L, M, sizeof(double) * (size_t)nv * (size_t)nv);
    assert_true(dense_cholesky(L, nv));
    double norm = 0.0, inv_norm = 0.0;
    for (int j = 0; j < nv; j++) {
        double col = 0.0, icol = 0.0;
        memset(e, 0, sizeof(double) * (size_t)nv);
        e[j] = 1.0;
        dense_cholesky_solve(L, e, nv);
        for (int i = 0; i < nv; i++) {
            col += fabs(M[i * nv + j]);
            icol += fabs(e[i]);
        }
        norm = col > norm ? col : norm;
        inv_norm = icol > inv_norm ? icol : inv_norm;
    }
    free(M), free(L), free(e);
    return norm * inv_norm;
}

static double tolerance(const mbd_model *m, mbd_data *d, const double *q)
{
    double t = COND_FACTOR * DBL_EPSILON * condition_number(m, d, q);
    return t > RTOL ? t : RTOL;
}

/* tu_close under a short label (for the margins), with the model named on failure */
static int close_to(const char *what, const char *label, const double *a, const double *b, int n,
                    double rtol)
{
    int ok = tu_close(what, a, b, n, rtol, 1.0);
    if (!ok)
        printf("    in %s, rtol %.2e\n", label, rtol);
    return ok;
}

/* ---- random trees with free joints ---------------------------------------------------------- */

/* a random unit vector */
static void unit_vec(unsigned *s, double v[3])
{
    double n;
    do {
        tu_uniform_vec(s, v, 3, -1.0, 1.0);
        n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    } while (n < 0.1 || n > 1.0);
    v[0] /= n, v[1] /= n, v[2] /= n;
}

/* inertia of a solid box of mass m and edges a, b, c, principal axes turned by R */
static void box_inertia(double I[9], double m, double a, double b, double c, const double R[9])
{
    double d[3] = { m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0,
                    m * (a * a + b * b) / 12.0 };
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            I[3 * i + j] = R[3 * i] * d[0] * R[3 * j] + R[3 * i + 1] * d[1] * R[3 * j + 1]
                         + R[3 * i + 2] * d[2] * R[3 * j + 2];
}

/* A random tree of n bodies whose joints are drawn from every type including free joints;
 * the root's joint is root_type. Every body has mass. */
static mbd_model *free_tree(int n, unsigned seed, mbd_joint_type root_type)
{
    static const mbd_joint_type types[] = {
        MBD_JOINT_FREE, MBD_JOINT_REVOLUTE, MBD_JOINT_PRISMATIC, MBD_JOINT_HELICAL,
        MBD_JOINT_SPHERICAL, MBD_JOINT_FLOATING, MBD_JOINT_FIXED, MBD_JOINT_FREE };
    unsigned s = seed;
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    for (int i = 0; i < n; i++) {
        mbd_body_def d = mbd_body_default();
        double R[9];
        d.parent = i == 0 ? MBD_WORLD : tu_uniform_int(&s, i);
        d.joint = i == 0 ? root_type : types[tu_uniform_int(&s, 8)];
        unit_vec(&s, d.axis);
        d.pitch = tu_uniform(&s, -0.2, 0.2);
        tu_uniform_vec(&s, d.pos, 3, -0.4, 0.4);
        tu_uniform_vec(&s, d.tait_bryan, 3, -1.0, 1.0);
        d.mass = tu_uniform(&s, 0.5, 3.0);
        tu_uniform_vec(&s, d.com, 3, -0.2, 0.2);
        tu_tait_bryan(R, tu_uniform(&s, -PI, PI), tu_uniform(&s, -1.2, 1.2),
                      tu_uniform(&s, -PI, PI));
        box_inertia(d.inertia, d.mass, tu_uniform(&s, 0.05, 0.4), tu_uniform(&s, 0.05, 0.4),
                    tu_uniform(&s, 0.05, 0.4), R);
        TU_OK(mbd_model_add_body(m, &d, NULL));
    }
    TU_OK(mbd_model_finalize(m));
    return m;
}

/* A random state: models_random_state draws the coordinates (free joints get a random unit
 * quaternion); with neutral nonzero q starts at mbd_neutral_configuration and only the
 * quaternions are random. */
static void random_state(const mbd_model *m, unsigned *seed, int neutral, double *q, double *qd,
                         double *qdd)
{
    models_random_state(m, seed, q, qd, qdd);
    if (!neutral)
        return;
    TU_OK(mbd_neutral_configuration(m, q));
    for (int i = 0; i < mbd_model_body_count(m); i++) {
        mbd_body_def def;
        TU_OK(mbd_body_def_get(m, i, &def));
        if (def.joint != MBD_JOINT_FREE)
            continue;
        double u[4], nrm = 0.0;
        do {
            tu_uniform_vec(seed, u, 4, -1.0, 1.0);
            nrm = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2] + u[3] * u[3]);
        } while (nrm < 0.2);
        for (int k = 0; k < 4; k++)
            q[mbd_body_q_address(m, i) + 3 + k] = u[k] / nrm;
    }
}

/* ---- the checks on one model ------------------------------------------------------------------ */

typedef struct buffers {
    int nq, nv;
    double *q, *qd, *qdd, *tau, *x, *y, *M;
} buffers;

static void buffers_init(buffers *b, const mbd_model *m, int with_matrix)
{
    b->nq = mbd_model_nq(m);
    b->nv = mbd_model_nv(m);
    b->q = tu_alloc(b->nq);
    b->qd = tu_alloc(b->nv);
    b->qdd = tu_alloc(b->nv);
    b->tau = tu_alloc(b->nv);
    b->x = tu_alloc(b->nv);
    b->y = tu_alloc(b->nv);
    b->M = with_matrix ? tu_alloc(b->nv * b->nv) : NULL;
}

static void buffers_free(buffers *b)
{
    free(b->q), free(b->qd), free(b->qdd), free(b->tau), free(b->x), free(b->y), free(b->M);
}

/* ID(FD(tau)) = tau and FD(ID(qdd)) = qdd on both paths, and the paths agree; states from
 * the model's generator, one of them at the neutral configuration */
static int check_round_trips(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    static const char *const fdid[2] = { "aba FD(ID(qdd)) = qdd", "crba FD(ID(qdd)) = qdd" };
    static const char *const idfd[2] = { "aba ID(FD(tau)) = tau", "crba ID(FD(tau)) = tau" };
    buffers b;
    int fails = 0;
    buffers_init(&b, m, 0);
    double *qdd_aba = tu_alloc(b.nv);
    for (int trial = 0; trial < 3; trial++) {
        random_state(m, seed, trial == 2, b.q, b.qd, b.qdd);
        double rtol = tolerance(m, d, b.q);
        /* FD(ID(qdd)) = qdd */
        TU_OK(mbd_inverse_dynamics(m, d, b.q, b.qd, b.qdd, NULL, 0, b.tau));
        for (int p = 0; p < 2; p++) {
            TU_OK(fd_paths[p](m, d, b.q, b.qd, b.tau, NULL, 0, b.x));
            fails += !close_to(fdid[p], label, b.x, b.qdd, b.nv, rtol);
        }
        /* ID(FD(tau)) = tau for random joint forces, and ABA = CRBA */
        tu_uniform_vec(seed, b.tau, b.nv, -5.0, 5.0);
        for (int p = 0; p < 2; p++) {
            TU_OK(fd_paths[p](m, d, b.q, b.qd, b.tau, NULL, 0, p ? b.x : qdd_aba));
            TU_OK(mbd_inverse_dynamics(m, d, b.q, b.qd, p ? b.x : qdd_aba, NULL, 0, b.y));
            fails += !close_to(idfd[p], label, b.y, b.tau, b.nv, rtol);
        }
        fails += !close_to("aba = crba", label, qdd_aba, b.x, b.nv, rtol);
    }
    free(qdd_aba);
    buffers_free(&b);
    return fails;
}

/* the factorisation against the dense M of mbd_mass_matrix: M x = b for three columns at
 * once, and M^-1 applied to M's own columns gives the identity */
static int check_mass_solve(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    buffers b;
    int fails = 0, nv = mbd_model_nv(m);
    buffers_init(&b, m, 1);
    random_state(m, seed, 0, b.q, b.qd, b.qdd);
    double rtol = tolerance(m, d, b.q);
    TU_OK(mbd_mass_matrix(m, d, b.q, b.M));
    TU_OK(mbd_mass_factor(m, d, b.q));
    double *rhs = tu_alloc(3 * nv), *x = tu_alloc(3 * nv), *Mx = tu_alloc(nv);
    tu_uniform_vec(seed, rhs, 3 * nv, -1.0, 1.0);
    memcpy(x, rhs, sizeof(double) * 3 * (size_t)nv);
    TU_OK(mbd_mass_solve(m, d, x, 3));
    for (int c = 0; c < 3; c++) {
        tu_matvec(Mx, b.M, x + c * nv, nv, nv);
        fails += !close_to("M solve(b) = b", label, Mx, rhs + c * nv, nv, rtol);
    }
    /* M^-1 M e_j = e_j, one column at a time (M is symmetric: its row j is column j) */
    for (int j = 0; j < nv; j++) {
        memcpy(x, b.M + (size_t)j * nv, sizeof(double) * (size_t)nv);
        TU_OK(mbd_mass_solve(m, d, x, 1));
        memset(Mx, 0, sizeof(double) * (size_t)nv);
        Mx[j] = 1.0;
        fails += !close_to("solve(M e_j) = e_j", label, x, Mx, nv, rtol);
    }
    free(rhs), free(x), free(Mx);
    buffers_free(&b);
    return fails;
}

/* check_round_trips on a model of its own, which it frees */
static void assert_round_trips(mbd_model *m, unsigned seed, const char *label)
{
    assert_int_equal(tu_check_model(m, check_round_trips, seed, label), 0);
}

/* a check over the standard random trees, chains of every type, the arm and free trees */
static void run_all(tu_check_fn check)
{
    static const int sizes[3] = { 1, 3, 7 };
    int fails = tu_check_cases(check, 0x2545f491u);
    fails += tu_check_shared_models(check, sizes, 3, 77u, 31u);
    char label[128];
    static const int free_sizes[] = { 1, 2, 4, 9, 20, 40 };
    for (int k = 0; k < 6; k++)
        for (int root = 0; root < 3; root++) {
            static const mbd_joint_type roots[3] = { MBD_JOINT_FREE, MBD_JOINT_REVOLUTE,
                                                     MBD_JOINT_FIXED };
            unsigned seed = 4242u + 13u * (unsigned)k + (unsigned)root;
            snprintf(label, sizeof label, "[free tree, %d bodies, root joint %d, seed %u]",
                     free_sizes[k], (int)roots[root], seed);
            fails += tu_check_model(free_tree(free_sizes[k], seed, roots[root]), check, seed,
                                    label);
        }
    assert_int_equal(fails, 0);
}

static void test_round_trips(void **state)
{
    (void)state;
    run_all(check_round_trips);
}

/* a tree big enough that ABA fetches parents' rows ahead (internal.h: from 512 bodies) */
static void test_big_random_tree_round_trips(void **state)
{
    (void)state;
    /* 1-DOF joints, so that the round trips' dense conditioning estimate stays quick */
    const int joints = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) |
                       (1 << MBD_JOINT_HELICAL) | (1 << MBD_JOINT_FIXED);
    mbd_model *m = NULL;
    TU_OK(models_random_tree(600, 2026u, joints, 1, &m));
    assert_round_trips(m, 99u, "[random tree, 600 bodies]");
}

static void test_mass_solve_against_dense_matrix(void **state)
{
    (void)state;
    run_all(check_mass_solve);
}

/* ---- loads ------------------------------------------------------------------------------ */

/* FD with loads: ID with the same loads gives tau back; and the loads act as the
 * generalised force J^T F = ID(q, qd, 0) - ID(q, qd, 0, loads), so FD(tau, loads) =
 * FD(tau + J^T F). Loads in world and body axes, through points given either way. */
static int check_loads(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    static const char *const idfd[2] = { "aba ID(FD(tau, F), F) = tau",
                                         "crba ID(FD(tau, F), F) = tau" };
    static const char *const jtf[2] = { "aba FD(tau, F) = FD(tau + J^T F)",
                                        "crba FD(tau, F) = FD(tau + J^T F)" };
    buffers b;
    int fails = 0, nb = mbd_model_body_count(m);
    buffers_init(&b, m, 0);
    random_state(m, seed, 0, b.q, b.qd, b.qdd);
    double rtol = tolerance(m, d, b.q);
    mbd_load loads[4];
    for (int i = 0; i < 4; i++) {
        loads[i].body = tu_uniform_int(seed, nb);
        loads[i].point_axes = (i & 1) ? MBD_AXES_WORLD : MBD_AXES_BODY;
        loads[i].vector_axes = (i & 2) ? MBD_AXES_WORLD : MBD_AXES_BODY;
        tu_uniform_vec(seed, loads[i].point, 3, -0.5, 0.5);
        tu_uniform_vec(seed, loads[i].force, 3, -10.0, 10.0);
        tu_uniform_vec(seed, loads[i].torque, 3, -2.0, 2.0);
    }
    tu_uniform_vec(seed, b.tau, b.nv, -5.0, 5.0);
    double *JtF = tu_alloc(b.nv), *tau2 = tu_alloc(b.nv);
    TU_OK(mbd_inverse_dynamics(m, d, b.q, b.qd, NULL, NULL, 0, b.y));
    TU_OK(mbd_inverse_dynamics(m, d, b.q, b.qd, NULL, loads, 4, JtF));
    for (int k = 0; k < b.nv; k++) {
        JtF[k] = b.y[k] - JtF[k];
        tau2[k] = b.tau[k] + JtF[k];
    }
    for (int p = 0; p < 2; p++) {
        TU_OK(fd_paths[p](m, d, b.q, b.qd, b.tau, loads, 4, b.x));
        TU_OK(mbd_inverse_dynamics(m, d, b.q, b.qd, b.x, loads, 4, b.y));
        fails += !close_to(idfd[p], label, b.y, b.tau, b.nv, rtol);
        TU_OK(fd_paths[p](m, d, b.q, b.qd, tau2, NULL, 0, b.qdd));
        fails += !close_to(jtf[p], label, b.x, b.qdd, b.nv, rtol);
    }
    free(JtF), free(tau2);
    buffers_free(&b);
    return fails;
}

static void test_loads(void **state)
{
    (void)state;
    run_all(check_loads);
}

/* ---- closed forms ---------------------------------------------------------------------------- */

/* the H-drive on its floating platform: qdd = M^-1 (tau - H) from the paper's closed forms
 * (gen_closed_form.py), at random states and joint forces */
static void test_hdrive_closed_form(void **state)
{
    (void)state;
    hdrive_params p;
    hdrive_default_params(&p);
    mbd_model *m = NULL;
    assert_true(hdrive_build_model(&p, &m) >= 0);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    assert_int_equal(mbd_model_nv(m), HDRIVE_NQ);
    unsigned seed = 2024u;
    for (int trial = 0; trial < 50; trial++) {
        double q[8], qd[8], tau[8], M[64], H[8], rhs[8], qdd[8];
        tu_uniform_vec(&seed, q, 8, -1.0, 1.0);
        q[HDRIVE_PSI] = tu_uniform(&seed, -1.2, 1.2);
        q[HDRIVE_PHIRM] = tu_uniform(&seed, -PI, PI);
        tu_uniform_vec(&seed, qd, 8, -2.0, 2.0);
        tu_uniform_vec(&seed, tau, 8, -20.0, 20.0);
        hdrive_closed_form_M(&p, q, M);
        hdrive_closed_form_H(&p, q, qd, H);
        for (int k = 0; k < 8; k++)
            rhs[k] = tau[k] - H[k];
        assert_true(dense_cholesky(M, 8));
        dense_cholesky_solve(M, rhs, 8);
        for (int path = 0; path < 2; path++) {
            TU_OK(fd_paths[path](m, d, q, qd, tau, NULL, 0, qdd));
            TU_ASSERT_CLOSE(path ? "hdrive crba vs closed form" : "hdrive aba vs closed form",
                            qdd, rhs, 8, RTOL, 1.0);
        }
    }
    mbd_data_free(d);
    mbd_model_free(m);
}

/* A rod on a revolute joint about the world y axis, centre of mass at (l, 0, 0), under
 * gravity -z: the gravity torque about +y is m g l cos q, so
 * qdd = (tau + m g l cos q) / (J_yy + m l^2). */
static void test_pendulum_closed_form(void **state)
{
    (void)state;
    const double mass = 1.7, l = 0.45, Jyy = 0.031, g = 9.81;
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    mbd_body_def b = mbd_body_default();
    b.joint = MBD_JOINT_REVOLUTE;
    b.axis[0] = 0.0, b.axis[1] = 1.0, b.axis[2] = 0.0;
    b.mass = mass;
    b.com[0] = l;
    b.inertia[0] = 0.002, b.inertia[4] = Jyy, b.inertia[8] = 0.03;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    TU_OK(mbd_model_finalize(m));
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    for (int k = 0; k < 12; k++) {
        double q = -PI + 0.53 * k, qd = 0.7 * k - 3.0, tau = 0.25 * k - 1.0, qdd;
        double expect = (tau + mass * g * l * cos(q)) / (Jyy + mass * l * l);
        for (int p = 0; p < 2; p++) {
            TU_OK(fd_paths[p](m, d, &q, &qd, &tau, NULL, 0, &qdd));
            TU_ASSERT_CLOSE("pendulum qdd", &qdd, &expect, 1, 1e-13, 1.0);
        }
    }
    mbd_data_free(d);
    mbd_model_free(m);
}

/* A free body (quaternion joint), centre of mass at its origin, no forces but gravity:
 * the origin falls with g (velocity in parent axes) and the body-axes angular velocity
 * follows Euler's equations J wdot = -w x J w. Also with a floating (Tait-Bryan) joint,
 * whose linear coordinates are also the origin's position in the parent. */
static void test_free_body_euler_equations(void **state)
{
    (void)state;
    const double J[9] = { 0.30, 0.02, -0.01, 0.02, 0.45, 0.03, -0.01, 0.03, 0.60 };
    for (int type = 0; type < 2; type++) {
        mbd_model *m = mbd_model_create();
        assert_non_null(m);
        mbd_body_def b = mbd_body_default();
        b.joint = type ? MBD_JOINT_FLOATING : MBD_JOINT_FREE;
        b.mass = 2.5;
        memcpy(b.inertia, J, sizeof J);
        TU_OK(mbd_model_add_body(m, &b, NULL));
        TU_OK(mbd_model_finalize(m));
        mbd_data *d = mbd_data_create(m);
        assert_non_null(d);
        unsigned seed = 91u;
        double q[7], qd[6], tau[6] = { 0 }, qdd[6], expect[6];
        random_state(m, &seed, 0, q, qd, NULL);
        if (type == 0) {
            /* w x J w in body axes */
            const double *w = qd + 3;
            double Jw[3], c[3], A[9];
            tu_matvec(Jw, J, w, 3, 3);
            tu_cross(c, w, Jw);
            memcpy(A, J, sizeof A);
            expect[3] = -c[0], expect[4] = -c[1], expect[5] = -c[2];
            assert_true(dense_cholesky(A, 3));
            dense_cholesky_solve(A, expect + 3, 3);
            expect[0] = 0.0, expect[1] = 0.0, expect[2] = -9.81;
            for (int p = 0; p < 2; p++) {
                TU_OK(fd_paths[p](m, d, q, qd, tau, NULL, 0, qdd));
                TU_ASSERT_CLOSE("free body: Euler's equations", qdd, expect, 6, 1e-13, 1.0);
            }
        } else {
            /* the translation decouples: x, y, z accelerate with g whatever the rotation */
            for (int p = 0; p < 2; p++) {
                TU_OK(fd_paths[p](m, d, q, qd, tau, NULL, 0, qdd));
                double g[3] = { 0.0, 0.0, -9.81 };
                TU_ASSERT_CLOSE("floating body falls with g", qdd, g, 3, 1e-13, 1.0);
            }
        }
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

/* ---- singular cases -------------------------------------------------------------------------- */

/* every entry of x equals the sentinel (the call wrote nothing) */
static int untouched(const double *x, int n, double sentinel)
{
    for (int k = 0; k < n; k++)
        if (x[k] != sentinel)
            return 0;
    return 1;
}

/* both forward-dynamics paths and the factorisation must report MBD_ERR_SINGULAR, leave
 * qdd alone, and mbd_mass_solve must then refuse to use the failed factorisation */
static void expect_singular(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                            const char *what)
{
    int nv = mbd_model_nv(m);
    double *tau = tu_alloc(nv), *qdd = tu_alloc(nv);
    for (int k = 0; k < nv; k++)
        tau[k] = 0.1 * (k + 1);
    for (int p = 0; p < 2; p++) {
        for (int k = 0; k < nv; k++)
            qdd[k] = 12345.0;
        int rc = fd_paths[p](m, d, q, qd, tau, NULL, 0, qdd);
        if (rc != MBD_ERR_SINGULAR)
            printf("%s, %s: %s (%s)\n", what, fd_names[p], mbd_status_name(rc),
                   mbd_last_message());
        assert_int_equal(rc, MBD_ERR_SINGULAR);
        assert_true(strlen(mbd_last_message()) > 0);
        assert_true(untouched(qdd, nv, 12345.0));
    }
    assert_int_equal(mbd_mass_factor(m, d, q), MBD_ERR_SINGULAR);
    assert_int_equal(mbd_mass_solve(m, d, qdd, 1), MBD_ERR_MISUSE);
    assert_true(untouched(qdd, nv, 12345.0));
    free(tau), free(qdd);
}

static mbd_body_def rod(int parent, const double axis[3], double mass)
{
    mbd_body_def b = mbd_body_default();
    b.parent = parent;
    b.joint = MBD_JOINT_REVOLUTE;
    memcpy(b.axis, axis, sizeof b.axis);
    b.pos[0] = parent >= 0 ? 0.4 : 0.0;
    b.mass = mass;
    b.com[0] = mass > 0 ? 0.2 : 0.0;
    if (mass > 0)
        b.inertia[0] = 0.01, b.inertia[4] = 0.02, b.inertia[8] = 0.025;
    return b;
}

/* a massless leaf on a revolute, prismatic, spherical or helical joint (D_i = 0 exactly, and
 * M has zero rows), and a massless body between two revolute joints on one line (D_i = 0
 * only up to rounding, of either sign: the test must be relative to the inertia behind it) */
static void test_singular_massless(void **state)
{
    (void)state;
    static const double z[3] = { 0, 0, 1 }, y[3] = { 0, 1, 0 };
    for (int variant = 0; variant < 10; variant++) {
        mbd_model *m = mbd_model_create();
        assert_non_null(m);
        mbd_body_def b = rod(MBD_WORLD, y, 1.0);
        TU_OK(mbd_model_add_body(m, &b, NULL));
        if (variant == 0) {
            b = rod(0, z, 0.0);   /* massless leaf */
        } else if (variant >= 4) {
            /* massless middle body on an oblique axis, its child turning about the same
               line (placed along it): D is zero only up to rounding, whose sign varies
               with the axis */
            double w[3] = { 1.0 + 0.3 * variant, 2.0 - 0.5 * variant, 3.0 + 0.1 * variant };
            double nw = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            w[0] /= nw, w[1] /= nw, w[2] /= nw;
            b = rod(0, w, 0.0);
            assert_true(mbd_model_add_body(m, &b, NULL) >= 0);
            b = rod(1, w, 1.0);
            for (int k = 0; k < 3; k++)
                b.pos[k] = 0.37 * w[k];
        } else if (variant == 1) {
            b = rod(0, z, 0.0);
            b.joint = MBD_JOINT_PRISMATIC;
        } else if (variant == 2) {
            b = rod(0, z, 0.0);
            b.joint = MBD_JOINT_SPHERICAL;
        } else {
            b = rod(0, z, 0.0);
            b.joint = MBD_JOINT_HELICAL;
            b.pitch = 0.05;
        }
        assert_true(mbd_model_add_body(m, &b, NULL) >= 0);
        TU_OK(mbd_model_finalize(m));
        mbd_data *d = mbd_data_create(m);
        assert_non_null(d);
        double q[6] = { 0.3, -0.7, 0.4, 0.2, 0.1, 0.5 }, qd[6] = { 0.5, 1.0, -0.3, 0.2, 0.4, 0.1 };
        char what[64];
        snprintf(what, sizeof what, "massless variant %d", variant);
        expect_singular(m, d, q, qd, what);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

/* a massless body is fine where it does not make the system singular: a massless link
 * between joints on different axes, and a massless leaf on a fixed joint */
static void test_massless_but_regular(void **state)
{
    (void)state;
    static const double z[3] = { 0, 0, 1 }, x[3] = { 1, 0, 0 }, y[3] = { 0, 1, 0 };
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    mbd_body_def b = rod(MBD_WORLD, y, 1.0);
    TU_OK(mbd_model_add_body(m, &b, NULL));
    b = rod(0, z, 0.0);
    assert_true(mbd_model_add_body(m, &b, NULL) >= 0);
    b = rod(1, x, 1.0);
    assert_true(mbd_model_add_body(m, &b, NULL) >= 0);
    b = rod(2, x, 0.0);
    b.joint = MBD_JOINT_FIXED;
    assert_true(mbd_model_add_body(m, &b, NULL) >= 0);
    TU_OK(mbd_model_finalize(m));
    assert_round_trips(m, 5u, "[massless link]");
}

/* Tait-Bryan joints at gimbal lock (psi = +-pi/2: the first and last angular columns of S
 * coincide): spherical and floating joints, alone, under a chain, and the H-drive's
 * platform. Just off the lock the result is finite and still inverts ID. */
static void test_gimbal_lock(void **state)
{
    (void)state;
    for (int type = 0; type < 3; type++) {
        mbd_model *m = NULL;
        int psi_index;
        if (type < 2) {
            m = mbd_model_create();
            assert_non_null(m);
            mbd_body_def b = mbd_body_default();
            b.joint = type ? MBD_JOINT_FLOATING : MBD_JOINT_SPHERICAL;
            b.mass = 2.0;
            b.com[2] = type ? 0.0 : 0.3;
            b.inertia[0] = 0.1, b.inertia[4] = 0.2, b.inertia[8] = 0.3;
            TU_OK(mbd_model_add_body(m, &b, NULL));
            b = rod(0, (const double[3]){ 0, 1, 0 }, 0.7);
            TU_OK(mbd_model_add_body(m, &b, NULL));
            TU_OK(mbd_model_finalize(m));
            psi_index = type ? 4 : 1;
        } else {
            hdrive_params p;
            hdrive_default_params(&p);
            assert_true(hdrive_build_model(&p, &m) >= 0);
            psi_index = HDRIVE_PSI;
        }
        mbd_data *d = mbd_data_create(m);
        assert_non_null(d);
        int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
        double *q = tu_alloc(nq), *qd = tu_alloc(nv), *tau = tu_alloc(nv), *qdd = tu_alloc(nv),
               *t2 = tu_alloc(nv);
        unsigned seed = 17u + (unsigned)type;
        for (int sign = -1; sign <= 1; sign += 2) {
            models_random_state(m, &seed, q, qd, NULL);
            q[psi_index] = sign * PI / 2;
            expect_singular(m, d, q, qd, "gimbal lock");
            /* zero velocities too */
            memset(qd, 0, sizeof(double) * (size_t)nv);
            expect_singular(m, d, q, NULL, "gimbal lock, at rest");
            /* 1e-3 rad away: regular, though M's condition grows like 1 / cos^2 psi; a
               floating root is solved through the general path below |cos psi| = 1e-3 and
               through its articulated inertia above (aba.c: factor_root), both checked */
            static const double away[3] = { 1e-3, 2e-3, 1e-2 };
            for (int w = 0; w < 3; w++) {
                q[psi_index] = sign * (PI / 2 - away[w]);
                tu_uniform_vec(&seed, tau, nv, -1.0, 1.0);
                double rtol = tolerance(m, d, q);
                for (int p = 0; p < 2; p++) {
                    TU_OK(fd_paths[p](m, d, q, qd, tau, NULL, 0, qdd));
                    assert_true(tu_max_abs(qdd, nv) < 1e300);
                    TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, t2));
                    assert_true(close_to("near gimbal lock: ID(FD(tau)) = tau", "gimbal test",
                                         t2, tau, nv, rtol));
                }
            }
        }
        free(q), free(qd), free(tau), free(qdd), free(t2);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

/* ---- bad input ------------------------------------------------------------------------------ */

static void test_bad_input(void **state)
{
    (void)state;
    mbd_model *m = free_tree(4, 8u, MBD_JOINT_FREE), *other = NULL;
    TU_OK(models_arm7(&other));
    mbd_data *d = mbd_data_create(m), *od = mbd_data_create(other);
    assert_non_null(d);
    assert_non_null(od);
    int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
    double *q = tu_alloc(nq), *qd = tu_alloc(nv), *tau = tu_alloc(nv), *qdd = tu_alloc(nv);
    unsigned seed = 3u;
    random_state(m, &seed, 0, q, qd, NULL);
    for (int p = 0; p < 2; p++) {
        fd_fn f = fd_paths[p];
        for (int k = 0; k < nv; k++)
            qdd[k] = -1.0;
        assert_int_equal(f(NULL, d, q, qd, tau, NULL, 0, qdd), MBD_ERR_NULL);
        assert_int_equal(f(m, NULL, q, qd, tau, NULL, 0, qdd), MBD_ERR_NULL);
        assert_int_equal(f(m, od, q, qd, tau, NULL, 0, qdd), MBD_ERR_MISUSE);
        assert_int_equal(f(m, d, NULL, qd, tau, NULL, 0, qdd), MBD_ERR_NULL);
        assert_int_equal(f(m, d, q, qd, NULL, NULL, 0, qdd), MBD_ERR_NULL);
        assert_int_equal(f(m, d, q, qd, tau, NULL, 0, NULL), MBD_ERR_NULL);
        assert_int_equal(f(m, d, q, qd, tau, NULL, -1, qdd), MBD_ERR_ARGUMENT);
        assert_int_equal(f(m, d, q, qd, tau, NULL, 1, qdd), MBD_ERR_NULL);
        mbd_load L = { 99, MBD_AXES_BODY, { 0 }, MBD_AXES_BODY, { 1, 0, 0 }, { 0 } };
        assert_int_equal(f(m, d, q, qd, tau, &L, 1, qdd), MBD_ERR_ARGUMENT);
        L.body = 1;
        L.vector_axes = (mbd_axes)7;
        assert_int_equal(f(m, d, q, qd, tau, &L, 1, qdd), MBD_ERR_ARGUMENT);
        L.vector_axes = MBD_AXES_WORLD;
        L.force[1] = NAN;
        assert_int_equal(f(m, d, q, qd, tau, &L, 1, qdd), MBD_ERR_NONFINITE);
        /* the message names the function that was called */
        assert_non_null(strstr(mbd_last_message(), p ? "mbd_forward_dynamics_crba"
                                                      : "mbd_forward_dynamics"));
        double keep = q[nq - 1];
        q[nq - 1] = INFINITY;
        assert_int_equal(f(m, d, q, qd, tau, NULL, 0, qdd), MBD_ERR_NONFINITE);
        q[nq - 1] = keep;
        qd[0] = NAN;
        assert_int_equal(f(m, d, q, qd, tau, NULL, 0, qdd), MBD_ERR_NONFINITE);
        qd[0] = 0.0;
        tau[nv - 1] = NAN;
        assert_int_equal(f(m, d, q, qd, tau, NULL, 0, qdd), MBD_ERR_NONFINITE);
        assert_non_null(strstr(mbd_last_message(), "tau"));
        tau[nv - 1] = 0.0;
        /* a quaternion far from unit (body 0's is q[3..6]) */
        double w = q[3];
        q[3] = 3.0;
        assert_true(f(m, d, q, qd, tau, NULL, 0, qdd) < 0);
        q[3] = w;
        assert_true(untouched(qdd, nv, -1.0));
        /* qd may be NULL: zero rates */
        TU_OK(f(m, d, q, NULL, tau, NULL, 0, qdd));
    }
    /* factorisation and solve */
    assert_int_equal(mbd_mass_factor(NULL, d, q), MBD_ERR_NULL);
    assert_int_equal(mbd_mass_factor(m, NULL, q), MBD_ERR_NULL);
    assert_int_equal(mbd_mass_factor(m, od, q), MBD_ERR_MISUSE);
    assert_int_equal(mbd_mass_factor(m, d, NULL), MBD_ERR_NULL);
    mbd_data *fresh = mbd_data_create(m);
    assert_non_null(fresh);
    assert_int_equal(mbd_mass_solve(m, fresh, qdd, 1), MBD_ERR_MISUSE);
    mbd_data_free(fresh);
    TU_OK(mbd_mass_factor(m, d, q));
    assert_int_equal(mbd_mass_solve(NULL, d, qdd, 1), MBD_ERR_NULL);
    assert_int_equal(mbd_mass_solve(m, NULL, qdd, 1), MBD_ERR_NULL);
    assert_int_equal(mbd_mass_solve(m, od, qdd, 1), MBD_ERR_MISUSE);
    assert_int_equal(mbd_mass_solve(m, d, NULL, 1), MBD_ERR_NULL);
    assert_int_equal(mbd_mass_solve(m, d, qdd, -1), MBD_ERR_ARGUMENT);
    TU_OK(mbd_mass_solve(m, d, NULL, 0));
    qdd[1] = NAN;
    assert_int_equal(mbd_mass_solve(m, d, qdd, 1), MBD_ERR_NONFINITE);
    free(q), free(qd), free(tau), free(qdd);
    mbd_data_free(d);
    mbd_data_free(od);
    mbd_model_free(m);
    mbd_model_free(other);
}

/* a model whose joints are all fixed: nv = 0, nothing to solve, and tau may be NULL */
static void test_no_dofs(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    mbd_body_def b = mbd_body_default();
    b.mass = 1.0;
    b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.1;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    TU_OK(mbd_model_finalize(m));
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    double q[1] = { 0 }, qdd[1] = { 7.0 };
    TU_OK(mbd_forward_dynamics(m, d, q, NULL, NULL, NULL, 0, qdd));
    TU_OK(mbd_forward_dynamics_crba(m, d, q, NULL, NULL, NULL, 0, qdd));
    TU_OK(mbd_mass_factor(m, d, q));
    TU_OK(mbd_mass_solve(m, d, qdd, 1));
    assert_true(qdd[0] == 7.0);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* a chain long enough that its tree-sparse M (n^2 / 2 entries) exceeds what a workspace
 * reserves: the factorisation reports MBD_ERR_NOMEM and changes nothing, ABA still works */
static void test_factor_too_large_for_workspace(void **state)
{
    (void)state;
    mbd_model *m = NULL;
    TU_OK(models_chain(6000, MBD_JOINT_REVOLUTE, &m));   /* 17,997,000 > 2^24 entries */
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    int nv = mbd_model_nv(m);
    double *q = tu_alloc(nv), *tau = tu_alloc(nv), *qdd = tu_alloc(nv), *t2 = tu_alloc(nv);
    unsigned seed = 8u;
    models_random_state(m, &seed, q, NULL, NULL);
    for (int k = 0; k < nv; k++)
        qdd[k] = 5.0;
    assert_int_equal(mbd_mass_factor(m, d, q), MBD_ERR_NOMEM);
    assert_non_null(strstr(mbd_last_message(), "mbd_forward_dynamics"));
    assert_int_equal(mbd_forward_dynamics_crba(m, d, q, NULL, tau, NULL, 0, qdd), MBD_ERR_NOMEM);
    assert_true(untouched(qdd, nv, 5.0));
    assert_int_equal(mbd_mass_solve(m, d, qdd, 1), MBD_ERR_MISUSE);
    TU_OK(mbd_forward_dynamics(m, d, q, NULL, tau, NULL, 0, qdd));
    TU_OK(mbd_inverse_dynamics(m, d, q, NULL, qdd, NULL, 0, t2));
    /* tau = 0: ID(FD(0)) is what is left of the gravity torques' cancellation, so their
       size is the scale of its rounding */
    double *h = tu_alloc(nv);
    TU_OK(mbd_bias_forces(m, d, q, NULL, h));
    assert_true(tu_close("6000-body chain: ID(FD(0)) = 0, to the gravity torques' scale", t2,
                         tau, nv, 1e-13, tu_max_abs(h, nv)));
    free(h);
    free(q), free(tau), free(qdd), free(t2);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* finite inputs so large that the dynamics overflows: MBD_ERR_NONFINITE, not NaN with OK */
static void test_overflow_is_reported(void **state)
{
    (void)state;
    mbd_model *m = NULL;
    TU_OK(models_chain(3, MBD_JOINT_REVOLUTE, &m));
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    double q[3] = { 0.1, 0.2, 0.3 }, qd[3] = { 1e160, 1.0, 1.0 }, tau[3] = { 0 }, qdd[3];
    for (int p = 0; p < 2; p++)
        assert_int_equal(fd_paths[p](m, d, q, qd, tau, NULL, 0, qdd), MBD_ERR_NONFINITE);
    qd[0] = 0.0;
    TU_OK(mbd_mass_factor(m, d, q));
    double x[3] = { 1e308, -1e308, 1e308 };
    assert_int_equal(mbd_mass_solve(m, d, x, 1), MBD_ERR_NONFINITE);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* ---- no allocation in the calls ------------------------------------------------------------- */

static long alloc_calls;
static void *count_alloc(size_t n, void *ctx)
{
    (void)ctx;
    alloc_calls++;
    return malloc(n);
}
static void *count_realloc(void *p, size_t n, void *ctx)
{
    (void)ctx;
    alloc_calls++;
    return realloc(p, n);
}
static void count_free(void *p, void *ctx)
{
    (void)ctx;
    free(p);
}

static void test_no_allocation(void **state)
{
    (void)state;
    mbd_allocator a = { count_alloc, count_realloc, count_free, NULL };
    mbd_set_allocator(&a);
    mbd_model *m = free_tree(12, 99u, MBD_JOINT_FREE);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
    double *q = tu_alloc(nq), *qd = tu_alloc(nv), *tau = tu_alloc(nv), *qdd = tu_alloc(nv);
    unsigned seed = 1u;
    random_state(m, &seed, 0, q, qd, NULL);
    mbd_load L = { 3, MBD_AXES_WORLD, { 0.1, 0.2, 0.3 }, MBD_AXES_WORLD, { 1, 2, 3 }, { 0.1, 0, 0 } };
    long before = alloc_calls;
    for (int k = 0; k < 3; k++) {
        TU_OK(mbd_forward_dynamics(m, d, q, qd, tau, &L, 1, qdd));
        TU_OK(mbd_forward_dynamics_crba(m, d, q, qd, tau, &L, 1, qdd));
        TU_OK(mbd_mass_factor(m, d, q));
        TU_OK(mbd_mass_solve(m, d, qdd, 1));
    }
    assert_int_equal(alloc_calls, before);
    free(q), free(qd), free(tau), free(qdd);
    mbd_data_free(d);
    mbd_model_free(m);
    mbd_set_allocator(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trips),
        cmocka_unit_test(test_big_random_tree_round_trips),
        cmocka_unit_test(test_mass_solve_against_dense_matrix),
        cmocka_unit_test(test_loads),
        cmocka_unit_test(test_hdrive_closed_form),
        cmocka_unit_test(test_pendulum_closed_form),
        cmocka_unit_test(test_free_body_euler_equations),
        cmocka_unit_test(test_singular_massless),
        cmocka_unit_test(test_massless_but_regular),
        cmocka_unit_test(test_gimbal_lock),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_no_dofs),
        cmocka_unit_test(test_factor_too_large_for_workspace),
        cmocka_unit_test(test_overflow_is_reported),
        cmocka_unit_test(test_no_allocation),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
