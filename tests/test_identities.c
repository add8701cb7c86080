/*
 * test_identities.c - the dynamics algorithms checked against each other and against the
 * energy: RNEA = M qdd + h, M symmetric positive definite, gravity terms, M from the
 * kinetic energy, power balance, Lagrange's equations by finite differences of the energy,
 * and external loads as generalised forces J^T F (eq 7 of the paper).
 *
 * Every check runs on the standard random trees (testutil.c: every joint type alone and
 * mixed, 1..40 bodies, fixed and floating roots), the 7-DOF arm and chains of every type.
 * The finite-difference checks use only mbd_energy, mbd_point_position and
 * mbd_body_velocity, so they are independent of the recursive dynamics.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd.h"
#include "models/models.h"
#include "testutil.h"

/* exact identities (same math done two ways) and finite-difference checks */
#define RTOL_EXACT 1e-12
#define RTOL_FD 1e-9
/* steps of the 6th-order central differences: truncation ~ h^6, rounding ~ eps / h */
#define H_TIME 2e-3
#define H_Q 2e-3

/* ---- running a check over every model ------------------------------------------------- */

static void run_all(tu_check_fn check)
{
    static const int sizes[3] = {1, 3, 6};
    int fails = tu_check_cases(check, 0x5bd1e995u);
    /* the shared hand-made models too */
    fails += tu_check_shared_models(check, sizes, 3, 99u, 17u);
    assert_int_equal(fails, 0);
}

/* ---- small wrappers ---------------------------------------------------------------------- */

static void id(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
               const double *qdd, const mbd_load *loads, int nloads, double *tau)
{
    TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, loads, nloads, tau));
}

static double kinetic(const mbd_model *m, mbd_data *d, const double *q, const double *qd)
{
    double T = NAN;
    TU_OK(mbd_energy(m, d, q, qd, &T, NULL));
    return T;
}

static void label_with(char *buf, size_t size, const char *what, const char *label)
{
    snprintf(buf, size, "%s%s", what, label);
}

/* ---- RNEA against CRBA and bias forces -------------------------------------------------- */

static int check_rnea_crba(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    tu_state s;
    int fails = 0, rep, j, n;
    char what[160];
    tu_state_new(&s, m, seed);
    n = s.nv;
    for (rep = 0; rep < 2; rep++) {
        double *tau = tu_alloc(n), *M = tu_alloc(n * n), *h = tu_alloc(n), *r = tu_alloc(n);
        double *e = tu_alloc(n), *t0 = tu_alloc(n), *col = tu_alloc(n), *Mcol = tu_alloc(n);
        double scale;
        if (rep == 1)
            models_random_state(m, seed, s.q, s.qd, s.qdd);
        id(m, d, s.q, s.qd, s.qdd, NULL, 0, tau);
        TU_OK(mbd_mass_matrix(m, d, s.q, M));
        TU_OK(mbd_bias_forces(m, d, s.q, s.qd, h));
        tu_matvec(r, M, s.qdd, n, n);
        scale = tu_max_abs(r, n) > tu_max_abs(h, n) ? tu_max_abs(r, n) : tu_max_abs(h, n);
        for (j = 0; j < n; j++)
            r[j] += h[j];
        label_with(what, sizeof what, "rnea == M qdd + h", label);
        fails += !tu_close(what, tau, r, n, RTOL_EXACT, scale);

        /* column j of M is the change of ID when qdd = e_j (velocity held fixed) */
        id(m, d, s.q, s.qd, NULL, NULL, 0, t0);
        label_with(what, sizeof what, "rnea(e_j) - rnea(0) == M e_j", label);
        for (j = 0; j < n; j++) {
            int i;
            e[j] = 1.0;
            id(m, d, s.q, s.qd, e, NULL, 0, col);
            e[j] = 0.0;
            for (i = 0; i < n; i++) {
                col[i] -= t0[i];
                Mcol[i] = M[(size_t)i * n + j];
            }
            fails += !tu_close(what, col, Mcol, n, RTOL_EXACT,
                               tu_max_abs(t0, n) > tu_max_abs(M, n * n) ? tu_max_abs(t0, n)
                                                                         : tu_max_abs(M, n * n));
        }
        free(tau), free(M), free(h), free(r), free(e), free(t0), free(col), free(Mcol);
    }
    tu_state_free(&s);
    return fails;
}

static void test_rnea_equals_crba_plus_bias(void **st)
{
    (void)st;
    run_all(check_rnea_crba);
}

/* ---- M symmetric positive definite ------------------------------------------------------ */

static int check_mass_spd(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    tu_state s;
    int fails = 0, i, j, n;
    double *M, *Mt;
    char what[160];
    tu_state_new(&s, m, seed);
    n = s.nv;
    M = tu_alloc(n * n);
    Mt = tu_alloc(n * n);
    TU_OK(mbd_mass_matrix(m, d, s.q, M));
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            Mt[(size_t)j * n + i] = M[(size_t)i * n + j];
    label_with(what, sizeof what, "M == M^T", label);
    fails += !tu_close(what, M, Mt, n * n, 1e-14, 0.0);
    if (!tu_cholesky_ok(M, n)) {
        printf("M not positive definite %s\n", label);
        fails++;
    }
    free(M);
    free(Mt);
    tu_state_free(&s);
    return fails;
}

static void test_mass_matrix_symmetric_positive_definite(void **st)
{
    (void)st;
    run_all(check_mass_spd);
}

/* ---- gravity and bias terms --------------------------------------------------------------- */

typedef struct qline {
    const mbd_model *m;
    mbd_data *d;
    int n, i;
    const double *q, *qd;
    double *qs;
} qline;

/* [T, V] at q + s e_i (velocity held) */
static void energy_along_qi(void *ctx, double s, double *out)
{
    qline *c = ctx;
    memcpy(c->qs, c->q, sizeof(double) * (size_t)c->n);
    c->qs[c->i] += s;
    TU_OK(mbd_energy(c->m, c->d, c->qs, c->qd, &out[0], &out[1]));
}

/* dT/dq and dV/dq by 6th-order central differences */
static void energy_gradients(const mbd_model *m, mbd_data *d, const double *q,
                             const double *qd, double *dT, double *dV)
{
    int n = mbd_model_nv(m), i;
    qline c;
    c.m = m;
    c.d = d;
    c.n = n;
    c.q = q;
    c.qd = qd;
    c.qs = tu_alloc(n);
    for (i = 0; i < n; i++) {
        double g[2];
        c.i = i;
        tu_fd_derivative(energy_along_qi, &c, 2, H_Q, 6, g);
        if (dT)
            dT[i] = g[0];
        if (dV)
            dV[i] = g[1];
    }
    free(c.qs);
}

static int check_gravity(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    tu_state s;
    int fails = 0, n;
    double *g_bias, *g_id, *g_zero, *zero, *h, *h_id, *dV, V, T, com[3], mass, grav[3];
    char what[160];
    tu_state_new(&s, m, seed);
    n = s.nv;
    g_bias = tu_alloc(n), g_id = tu_alloc(n), g_zero = tu_alloc(n), zero = tu_alloc(n);
    h = tu_alloc(n), h_id = tu_alloc(n), dV = tu_alloc(n);

    /* gravity forces: bias at rest == ID at rest, NULL and explicit zeros alike */
    TU_OK(mbd_bias_forces(m, d, s.q, NULL, g_bias));
    id(m, d, s.q, NULL, NULL, NULL, 0, g_id);
    id(m, d, s.q, zero, zero, NULL, 0, g_zero);
    label_with(what, sizeof what, "bias(q, 0) == rnea(q, 0, 0)", label);
    fails += !tu_close(what, g_bias, g_id, n, 1e-12, 0.0);
    label_with(what, sizeof what, "rnea NULL == rnea zeros", label);
    fails += !tu_close(what, g_zero, g_id, n, 1e-12, 0.0);
    TU_OK(mbd_bias_forces(m, d, s.q, zero, h));
    label_with(what, sizeof what, "bias(q, zeros) == bias(q, NULL)", label);
    fails += !tu_close(what, h, g_bias, n, 1e-12, 0.0);

    /* bias forces are ID without acceleration */
    TU_OK(mbd_bias_forces(m, d, s.q, s.qd, h));
    id(m, d, s.q, s.qd, NULL, NULL, 0, h_id);
    label_with(what, sizeof what, "bias(q, qd) == rnea(q, qd, 0)", label);
    fails += !tu_close(what, h, h_id, n, 1e-12, 0.0);

    /* gravity forces are the gradient of the potential energy */
    energy_gradients(m, d, s.q, s.qd, NULL, dV);
    label_with(what, sizeof what, "g(q) == dV/dq (fd)", label);
    fails += !tu_close(what, g_bias, dV, n, RTOL_FD, 1e-12);

    /* V = -M g . c with the centre of mass from its own routine */
    TU_OK(mbd_energy(m, d, s.q, s.qd, &T, &V));
    TU_OK(mbd_center_of_mass(m, d, s.q, com, &mass));
    mbd_model_gravity(m, grav);
    {
        double v2 = -mass * (grav[0] * com[0] + grav[1] * com[1] + grav[2] * com[2]);
        double sc = mass * sqrt(grav[0] * grav[0] + grav[1] * grav[1] + grav[2] * grav[2]) *
                    sqrt(com[0] * com[0] + com[1] * com[1] + com[2] * com[2]);
        label_with(what, sizeof what, "V == -M g . com", label);
        fails += !tu_close(what, &V, &v2, 1, 1e-12, sc);
    }
    free(g_bias), free(g_id), free(g_zero), free(zero), free(h), free(h_id), free(dV);
    tu_state_free(&s);
    return fails;
}

static void test_gravity_and_bias_terms(void **st)
{
    (void)st;
    run_all(check_gravity);
}

/* ---- energy by hand from the body velocities and the body definitions ------------------- */

/* T = sum m |v_c|^2 / 2 + w_b . I_c w_b / 2 and V = -sum m g . c: this ties the spatial
 * inertias used by every algorithm to the mass, com and inertia the user gave */
static int check_energy_by_hand(const mbd_model *m, mbd_data *d, unsigned *seed,
                                const char *label)
{
    tu_state s;
    int fails = 0, b, i, nb = mbd_model_body_count(m);
    double T = 0.0, V = 0.0, e[2], ref[2], g[3];
    char what[160];
    tu_state_new(&s, m, seed);
    mbd_model_gravity(m, g);
    TU_OK(mbd_kinematics(m, d, s.q, s.qd, NULL));
    for (b = 0; b < nb; b++) {
        mbd_body_def def;
        double v[6], vc[3], c[3], Iw[3];
        TU_OK(mbd_body_def_get(m, b, &def));
        TU_OK(mbd_body_velocity(m, d, b, MBD_AXES_BODY, v));
        TU_OK(mbd_point_velocity(m, d, b, def.com, MBD_AXES_WORLD, vc));
        TU_OK(mbd_point_position(m, d, b, def.com, c));
        tu_mat3_vec(Iw, def.inertia, v);
        for (i = 0; i < 3; i++) {
            T += 0.5 * def.mass * vc[i] * vc[i] + 0.5 * v[i] * Iw[i];
            V -= def.mass * g[i] * c[i];
        }
    }
    TU_OK(mbd_energy(m, d, s.q, s.qd, &e[0], &e[1]));
    ref[0] = T;
    ref[1] = V;
    label_with(what, sizeof what, "T and V == by hand from velocities", label);
    fails += !tu_close(what, e, ref, 2, RTOL_EXACT, 1e-9);
    tu_state_free(&s);
    return fails;
}

static void test_energy_by_hand(void **st)
{
    (void)st;
    run_all(check_energy_by_hand);
}

/* ---- M from the kinetic energy ------------------------------------------------------------ */

static int check_mass_from_energy(const mbd_model *m, mbd_data *d, unsigned *seed,
                                  const char *label)
{
    tu_state s;
    int fails = 0, i, j, n;
    double *M, *Me, *Ti, *v, *Mv, T, T2;
    char what[160];
    tu_state_new(&s, m, seed);
    n = s.nv;
    M = tu_alloc(n * n), Me = tu_alloc(n * n), Ti = tu_alloc(n), v = tu_alloc(n);
    Mv = tu_alloc(n);
    TU_OK(mbd_mass_matrix(m, d, s.q, M));

    /* T is exactly quadratic in qd, so polarisation gives M without truncation error:
     * M_ii = 2 T(e_i), M_ij = T(e_i + e_j) - T(e_i) - T(e_j) */
    for (i = 0; i < n; i++) {
        v[i] = 1.0;
        Ti[i] = kinetic(m, d, s.q, v);
        v[i] = 0.0;
    }
    for (i = 0; i < n; i++) {
        Me[(size_t)i * n + i] = 2.0 * Ti[i];
        for (j = 0; j < i; j++) {
            double x;
            v[i] = v[j] = 1.0;
            x = kinetic(m, d, s.q, v) - Ti[i] - Ti[j];
            v[i] = v[j] = 0.0;
            Me[(size_t)i * n + j] = Me[(size_t)j * n + i] = x;
        }
    }
    label_with(what, sizeof what, "M == d2T/dqd2", label);
    fails += !tu_close(what, M, Me, n * n, RTOL_EXACT, 0.0);

    /* and T = qd^T M qd / 2 at the random velocity */
    T = kinetic(m, d, s.q, s.qd);
    tu_matvec(Mv, M, s.qd, n, n);
    T2 = 0.0;
    for (i = 0; i < n; i++)
        T2 += 0.5 * s.qd[i] * Mv[i];
    label_with(what, sizeof what, "T == qd^T M qd / 2", label);
    fails += !tu_close(what, &T, &T2, 1, RTOL_EXACT, 0.0);
    free(M), free(Me), free(Ti), free(v), free(Mv);
    tu_state_free(&s);
    return fails;
}

static void test_mass_matrix_from_kinetic_energy(void **st)
{
    (void)st;
    run_all(check_mass_from_energy);
}

/* ---- power balance and Lagrange's equations ---------------------------------------------- */

typedef struct traj {
    const mbd_model *m;
    mbd_data *d;
    int n;
    const double *q, *qd, *qdd;
    double *qt, *qdt;
} traj;

static void traj_init(traj *c, const mbd_model *m, mbd_data *d, const tu_state *s)
{
    c->m = m;
    c->d = d;
    c->n = s->nv;
    c->q = s->q;
    c->qd = s->qd;
    c->qdd = s->qdd;
    c->qt = tu_alloc(s->nv);
    c->qdt = tu_alloc(s->nv);
}

static void traj_free(traj *c)
{
    free(c->qt);
    free(c->qdt);
}

static void kinetic_along(void *ctx, double t, double *out)
{
    traj *c = ctx;
    tu_trajectory(c->n, c->q, c->qd, c->qdd, t, c->qt, c->qdt);
    out[0] = kinetic(c->m, c->d, c->qt, c->qdt);
}

/* dT/dqd along the trajectory; exact differences because T is quadratic in qd */
static void dT_dqd_along(void *ctx, double t, double *out)
{
    traj *c = ctx;
    int i;
    tu_trajectory(c->n, c->q, c->qd, c->qdd, t, c->qt, c->qdt);
    for (i = 0; i < c->n; i++) {
        double v = c->qdt[i], tp, tm;
        c->qdt[i] = v + 1.0;
        tp = kinetic(c->m, c->d, c->qt, c->qdt);
        c->qdt[i] = v - 1.0;
        tm = kinetic(c->m, c->d, c->qt, c->qdt);
        c->qdt[i] = v;
        out[i] = 0.5 * (tp - tm);
    }
}

static int check_power(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    tu_state s;
    traj c;
    int fails = 0, i, n;
    double *tau, *g, dT, p = 0.0, sc = 0.0;
    char what[160];
    tu_state_new(&s, m, seed);
    n = s.nv;
    tau = tu_alloc(n), g = tu_alloc(n);
    id(m, d, s.q, s.qd, s.qdd, NULL, 0, tau);
    id(m, d, s.q, NULL, NULL, NULL, 0, g);
    for (i = 0; i < n; i++) {
        p += s.qd[i] * (tau[i] - g[i]);
        sc += fabs(s.qd[i] * tau[i]) + fabs(s.qd[i] * g[i]);
    }
    traj_init(&c, m, d, &s);
    tu_fd_derivative(kinetic_along, &c, 1, H_TIME, 6, &dT);
    label_with(what, sizeof what, "dT/dt == qd . (tau - g)", label);
    fails += !tu_close(what, &dT, &p, 1, RTOL_FD, sc);
    traj_free(&c);
    free(tau), free(g);
    tu_state_free(&s);
    return fails;
}

static void test_power_balance(void **st)
{
    (void)st;
    run_all(check_power);
}

static int check_lagrange(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    tu_state s;
    traj c;
    int fails = 0, i, n;
    double *tau, *dp, *dT, *dV, *lhs, sc = 0.0;
    char what[160];
    tu_state_new(&s, m, seed);
    n = s.nv;
    tau = tu_alloc(n), dp = tu_alloc(n), dT = tu_alloc(n), dV = tu_alloc(n), lhs = tu_alloc(n);
    id(m, d, s.q, s.qd, s.qdd, NULL, 0, tau);

    /* tau = d/dt (dT/dqd) - dT/dq + dV/dq */
    traj_init(&c, m, d, &s);
    tu_fd_derivative(dT_dqd_along, &c, n, H_TIME, 6, dp);
    energy_gradients(m, d, s.q, s.qd, dT, dV);
    for (i = 0; i < n; i++) {
        lhs[i] = dp[i] - dT[i] + dV[i];
        if (fabs(dp[i]) > sc)
            sc = fabs(dp[i]);
        if (fabs(dT[i]) > sc)
            sc = fabs(dT[i]);
        if (fabs(dV[i]) > sc)
            sc = fabs(dV[i]);
    }
    label_with(what, sizeof what, "rnea == Lagrange (fd of energy)", label);
    fails += !tu_close(what, tau, lhs, n, RTOL_FD, sc);
    traj_free(&c);
    free(tau), free(dp), free(dT), free(dV), free(lhs);
    tu_state_free(&s);
    return fails;
}

static void test_lagrange_equations(void **st)
{
    (void)st;
    run_all(check_lagrange);
}

/* ---- external loads as generalised forces -------------------------------------------------- */

typedef struct pline {
    const mbd_model *m;
    mbd_data *d;
    int n, i, body;
    const double *q, *point;
    double *qs;
} pline;

static void point_along_qi(void *ctx, double s, double *out)
{
    pline *c = ctx;
    memcpy(c->qs, c->q, sizeof(double) * (size_t)c->n);
    c->qs[c->i] += s;
    TU_OK(mbd_kinematics(c->m, c->d, c->qs, NULL, NULL));
    TU_OK(mbd_point_position(c->m, c->d, c->body, c->point, out));
}

/* Q += (dr/dq)^T F for a body-fixed point (body coordinates), F in world axes */
static void add_force_q(const mbd_model *m, mbd_data *d, const double *q, int body,
                        const double point[3], const double F[3], double *Q)
{
    int n = mbd_model_nv(m), i;
    pline c;
    c.m = m;
    c.d = d;
    c.n = n;
    c.body = body;
    c.q = q;
    c.point = point;
    c.qs = tu_alloc(n);
    for (i = 0; i < n; i++) {
        double J[3];
        c.i = i;
        tu_fd_derivative(point_along_qi, &c, 3, H_Q, 6, J);
        Q[i] += J[0] * F[0] + J[1] * F[1] + J[2] * F[2];
    }
    free(c.qs);
}

/* Q += (d omega / d qd)^T T, omega the body's world angular velocity (linear in qd) */
static void add_torque_q(const mbd_model *m, mbd_data *d, const double *q, int body,
                         const double T[3], double *Q)
{
    int n = mbd_model_nv(m), i;
    double *e = tu_alloc(n), v[6];
    for (i = 0; i < n; i++) {
        e[i] = 1.0;
        TU_OK(mbd_kinematics(m, d, q, e, NULL));
        TU_OK(mbd_body_velocity(m, d, body, MBD_AXES_WORLD, v));
        e[i] = 0.0;
        Q[i] += v[0] * T[0] + v[1] * T[1] + v[2] * T[2];
    }
    free(e);
}

#define MAX_LOADS 4

static int check_loads(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    tu_state s;
    int fails = 0, i, k, n, nb = mbd_model_body_count(m), nl;
    double *tau0, *tau, *Q, *ref, sc;
    mbd_load fl[MAX_LOADS], tl[MAX_LOADS], both[2 * MAX_LOADS], alt[2 * MAX_LOADS];
    char what[160];
    tu_state_new(&s, m, seed);
    n = s.nv;
    tau0 = tu_alloc(n), tau = tu_alloc(n), Q = tu_alloc(n), ref = tu_alloc(n);
    nl = 1 + tu_uniform_int(seed, MAX_LOADS);
    id(m, d, s.q, s.qd, s.qdd, NULL, 0, tau0);

    /* forces through body-fixed points: tau = tau0 - sum J^T F */
    for (k = 0; k < nl; k++) {
        memset(&fl[k], 0, sizeof fl[k]);
        fl[k].body = tu_uniform_int(seed, nb);
        fl[k].point_axes = MBD_AXES_BODY;
        fl[k].vector_axes = MBD_AXES_WORLD;
        tu_uniform_vec(seed, fl[k].point, 3, -0.5, 0.5);
        tu_uniform_vec(seed, fl[k].force, 3, -20.0, 20.0);
        add_force_q(m, d, s.q, fl[k].body, fl[k].point, fl[k].force, Q);
    }
    id(m, d, s.q, s.qd, s.qdd, fl, nl, tau);
    for (i = 0; i < n; i++)
        ref[i] = tau0[i] - Q[i];
    sc = tu_max_abs(tau0, n) > tu_max_abs(Q, n) ? tu_max_abs(tau0, n) : tu_max_abs(Q, n);
    label_with(what, sizeof what, "rnea(force loads) == rnea - J^T F", label);
    fails += !tu_close(what, tau, ref, n, RTOL_FD, sc);

    /* pure torques: tau = tau0 - sum Jw^T T */
    memset(Q, 0, sizeof(double) * (size_t)n);
    for (k = 0; k < nl; k++) {
        memset(&tl[k], 0, sizeof tl[k]);
        tl[k].body = tu_uniform_int(seed, nb);
        tl[k].point_axes = MBD_AXES_BODY;
        tl[k].vector_axes = MBD_AXES_WORLD;
        tu_uniform_vec(seed, tl[k].point, 3, -0.5, 0.5); /* irrelevant for a pure torque */
        tu_uniform_vec(seed, tl[k].torque, 3, -5.0, 5.0);
        add_torque_q(m, d, s.q, tl[k].body, tl[k].torque, Q);
    }
    id(m, d, s.q, s.qd, s.qdd, tl, nl, tau);
    for (i = 0; i < n; i++)
        ref[i] = tau0[i] - Q[i];
    sc = tu_max_abs(tau0, n) > tu_max_abs(Q, n) ? tu_max_abs(tau0, n) : tu_max_abs(Q, n);
    label_with(what, sizeof what, "rnea(torque loads) == rnea - Jw^T T", label);
    fails += !tu_close(what, tau, ref, n, RTOL_EXACT, sc);

    /* the same loads, all at once, and written in every combination of axes */
    for (k = 0; k < nl; k++) {
        both[k] = fl[k];
        both[nl + k] = tl[k];
    }
    id(m, d, s.q, s.qd, s.qdd, both, 2 * nl, ref);
    TU_OK(mbd_kinematics(m, d, s.q, NULL, NULL));
    for (k = 0; k < 2 * nl; k++) {
        double R[9], p[3];
        TU_OK(mbd_body_pose(m, d, both[k].body, R, p));
        alt[k] = both[k];
        /* point in world coordinates at the current pose for odd k */
        if (k % 2) {
            alt[k].point_axes = MBD_AXES_WORLD;
            tu_mat3_vec(alt[k].point, R, both[k].point);
            for (i = 0; i < 3; i++)
                alt[k].point[i] += p[i];
        }
        /* vectors in body axes for k = 1, 2 mod 4 */
        if (k % 4 == 1 || k % 4 == 2) {
            alt[k].vector_axes = MBD_AXES_BODY;
            tu_mat3t_vec(alt[k].force, R, both[k].force);
            tu_mat3t_vec(alt[k].torque, R, both[k].torque);
        }
    }
    id(m, d, s.q, s.qd, s.qdd, alt, 2 * nl, tau);
    label_with(what, sizeof what, "loads in body axes == loads in world axes", label);
    fails += !tu_close(what, tau, ref, n, RTOL_EXACT, tu_max_abs(tau0, n));
    /* superposition: forces and torques together == each alone */
    id(m, d, s.q, s.qd, s.qdd, fl, nl, tau);
    id(m, d, s.q, s.qd, s.qdd, tl, nl, Q);
    for (i = 0; i < n; i++)
        tau[i] += Q[i] - tau0[i];
    label_with(what, sizeof what, "loads superpose", label);
    fails += !tu_close(what, tau, ref, n, RTOL_EXACT, tu_max_abs(tau0, n));

    free(tau0), free(tau), free(Q), free(ref);
    tu_state_free(&s);
    return fails;
}

static void test_loads_are_generalised_forces(void **st)
{
    (void)st;
    run_all(check_loads);
}

/* a force on a body that no joint moves changes nothing */
static void test_load_on_welded_body(void **st)
{
    mbd_model *m;
    mbd_data *d;
    mbd_body_def b = mbd_body_default();
    mbd_load L;
    double q[1] = {0.4}, qd[1] = {0.3}, qdd[1] = {-0.2}, t0[1], t1[1];
    (void)st;
    m = mbd_model_create();
    assert_non_null(m);
    b.mass = 2.0;
    b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.1;
    TU_OK(mbd_model_add_body(m, &b, NULL)); /* welded to the world */
    b.parent = MBD_WORLD;
    b.joint = MBD_JOINT_REVOLUTE;
    b.pos[0] = 1.0;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    TU_OK(mbd_model_finalize(m));
    d = mbd_data_create(m);
    assert_non_null(d);
    memset(&L, 0, sizeof L);
    L.body = 0;
    L.force[0] = 10.0;
    L.torque[2] = 3.0;
    TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, t0));
    TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, &L, 1, t1));
    assert_true(tu_close("welded load", t1, t0, 1, 1e-15, 0.0));
    mbd_data_free(d);
    mbd_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rnea_equals_crba_plus_bias),
        cmocka_unit_test(test_mass_matrix_symmetric_positive_definite),
        cmocka_unit_test(test_gravity_and_bias_terms),
        cmocka_unit_test(test_energy_by_hand),
        cmocka_unit_test(test_mass_matrix_from_kinetic_energy),
        cmocka_unit_test(test_power_balance),
        cmocka_unit_test(test_lagrange_equations),
        cmocka_unit_test(test_loads_are_generalised_forces),
        cmocka_unit_test(test_load_on_welded_body),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
