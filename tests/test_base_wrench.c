/*
 * test_base_wrench.c - the wrench the world applies to the mechanism, and the joint
 * wrenches: the base wrench is the rate of change of the system's momentum minus gravity
 * and the applied loads (momentum differentiated numerically along the trajectory), it is
 * the sum of the root joints' wrenches, internal load pairs leave it unchanged, joint
 * wrenches about other points and in other axes follow the shift and rotation rules, they
 * project onto tau through each joint's motion (lambda_rot = E^T n for Tait-Bryan joints,
 * docs/paper.md), and at rest the base carries the weight.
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

#define RTOL_EXACT 1e-12
#define RTOL_FD 1e-10
#define H_TIME 2e-3
#define MAX_LOADS 3

typedef int (*model_check)(const mbd_model *m, mbd_data *d, unsigned *seed,
                           const char *label);

/* three roots (revolute, floating, spherical) with children: the base wrench sums them */
static int build_multi_root(unsigned seed, mbd_model **out)
{
    static const mbd_joint_type roots[3] = {MBD_JOINT_REVOLUTE, MBD_JOINT_FLOATING,
                                            MBD_JOINT_SPHERICAL};
    static const mbd_joint_type kids[3] = {MBD_JOINT_HELICAL, MBD_JOINT_PRISMATIC,
                                           MBD_JOINT_REVOLUTE};
    mbd_model *m = mbd_model_create();
    int r, rc = 0;
    if (m == NULL)
        return MBD_ERR_NOMEM;
    for (r = 0; r < 3 && rc >= 0; r++) {
        int id = -1, k;
        for (k = 0; k < 2 && rc >= 0; k++) {
            mbd_body_def b = mbd_body_default();
            int i;
            b.parent = k == 0 ? MBD_WORLD : id;
            b.joint = k == 0 ? roots[r] : kids[r];
            for (i = 0; i < 3; i++) {
                b.axis[i] = models_uniform(&seed, -1.0, 1.0);
                b.pos[i] = models_uniform(&seed, -0.4, 0.4);
                b.tait_bryan[i] = models_uniform(&seed, -1.0, 1.0);
                b.com[i] = models_uniform(&seed, -0.1, 0.1);
            }
            b.axis[2] += 2.0; /* keep it away from zero */
            b.pitch = 0.04;
            b.mass = models_uniform(&seed, 0.5, 2.0);
            b.inertia[0] = 0.02, b.inertia[4] = 0.03, b.inertia[8] = 0.04;
            b.inertia[1] = b.inertia[3] = 0.004;
            b.inertia[5] = b.inertia[7] = -0.003;
            rc = mbd_model_add_body(m, &b, &id);
        }
    }
    if (rc >= 0)
        rc = mbd_model_finalize(m);
    if (rc < 0) {
        mbd_model_free(m);
        return rc;
    }
    *out = m;
    return 0;
}

static void run_all(model_check check)
{
    int k, t, fails = 0;
    for (k = 0; k < tu_case_count(); k++) {
        tu_case c;
        mbd_model *m;
        mbd_data *d;
        unsigned seed;
        tu_case_build(k, &c, &m, &d);
        seed = c.seed ^ 0x68e31da4u;
        fails += check(m, d, &seed, c.label);
        mbd_data_free(d);
        mbd_model_free(m);
    }
    /* fixed bases: the arm and revolute chains (root joint revolute to the world), other
     * chains, and three roots at once */
    for (t = -2; t <= (int)MBD_JOINT_FLOATING; t++) {
        mbd_model *m = NULL;
        mbd_data *d;
        unsigned seed = 31u + (unsigned)(t + 2);
        char label[64];
        if (t == -2)
            TU_OK(build_multi_root(seed, &m));
        else if (t == -1)
            TU_OK(models_arm7(&m));
        else
            TU_OK(models_chain(4, (mbd_joint_type)t, &m));
        snprintf(label, sizeof label, "[%s %d]",
                 t == -2 ? "three roots" : t == -1 ? "arm7" : "chain type", t);
        d = mbd_data_create(m);
        assert_non_null(d);
        fails += check(m, d, &seed, label);
        mbd_data_free(d);
        mbd_model_free(m);
    }
    assert_int_equal(fails, 0);
}

/* ---- helpers ------------------------------------------------------------------------------ */

typedef struct state {
    int nv;
    double *q, *qd, *qdd, *tau;
} state;

static void state_new(state *s, const mbd_model *m, unsigned *seed)
{
    assert_int_equal(mbd_model_nq(m), mbd_model_nv(m));
    s->nv = mbd_model_nv(m);
    s->q = tu_alloc(s->nv);
    s->qd = tu_alloc(s->nv);
    s->qdd = tu_alloc(s->nv);
    s->tau = tu_alloc(s->nv);
    models_random_state(m, seed, s->q, s->qd, s->qdd);
}

static void state_free(state *s)
{
    free(s->q), free(s->qd), free(s->qdd), free(s->tau);
}

/* random loads: body-fixed points in body coordinates, vectors in world axes */
static int random_loads(const mbd_model *m, unsigned *seed, mbd_load *loads)
{
    int nl = tu_uniform_int(seed, MAX_LOADS + 1), k;
    for (k = 0; k < nl; k++) {
        memset(&loads[k], 0, sizeof loads[k]);
        loads[k].body = tu_uniform_int(seed, mbd_model_body_count(m));
        loads[k].point_axes = MBD_AXES_BODY;
        loads[k].vector_axes = MBD_AXES_WORLD;
        tu_uniform_vec(seed, loads[k].point, 3, -0.5, 0.5);
        tu_uniform_vec(seed, loads[k].force, 3, -20.0, 20.0);
        tu_uniform_vec(seed, loads[k].torque, 3, -5.0, 5.0);
    }
    return nl;
}

static double max3(double a, double b, double c)
{
    return a > b ? (a > c ? a : c) : (b > c ? b : c);
}

typedef struct traj {
    const mbd_model *m;
    mbd_data *d;
    int n;
    const double *q, *qd, *qdd, *point;
    double *qt, *qdt;
} traj;

static void momentum_along(void *ctx, double t, double *out)
{
    traj *c = ctx;
    tu_trajectory(c->n, c->q, c->qd, c->qdd, t, c->qt, c->qdt);
    TU_OK(mbd_momentum(c->m, c->d, c->qt, c->qdt, c->point, out));
}

/* ---- base wrench = d/dt momentum - gravity - loads ------------------------------------------ */

static int check_momentum(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    state s;
    traj c;
    mbd_load loads[MAX_LOADS];
    int nl, k, i, b, nb = mbd_model_body_count(m), fails = 0;
    double P[3], W[6], Wsum[6] = {0}, dh[6], G[6], L[6] = {0}, ref[6], com[3], mass, g[3];
    char what[160];

    state_new(&s, m, seed);
    nl = random_loads(m, seed, loads);
    tu_uniform_vec(seed, P, 3, -1.0, 1.0);
    TU_OK(mbd_inverse_dynamics(m, d, s.q, s.qd, s.qdd, loads, nl, s.tau));
    TU_OK(mbd_base_wrench(m, d, P, W));
    /* the sum of the root joints' wrenches, about the same point */
    for (b = 0; b < nb; b++) {
        double w[6];
        if (mbd_body_parent(m, b) != MBD_WORLD)
            continue;
        TU_OK(mbd_joint_wrench(m, d, b, MBD_AXES_WORLD, P, w));
        for (i = 0; i < 6; i++)
            Wsum[i] += w[i];
    }
    snprintf(what, sizeof what, "base wrench == sum of root joint wrenches%s", label);
    fails += !tu_close(what, W, Wsum, 6, RTOL_EXACT, 1e-9);

    /* gravity and loads about P, world axes */
    TU_OK(mbd_center_of_mass(m, d, s.q, com, &mass));
    mbd_model_gravity(m, g);
    {
        double r[3];
        for (i = 0; i < 3; i++) {
            r[i] = com[i] - P[i];
            G[3 + i] = mass * g[i];
        }
        tu_cross(G, r, G + 3);
    }
    TU_OK(mbd_kinematics(m, d, s.q, NULL, NULL));
    for (k = 0; k < nl; k++) {
        double x[3], n[3];
        TU_OK(mbd_point_position(m, d, loads[k].body, loads[k].point, x));
        for (i = 0; i < 3; i++)
            x[i] -= P[i];
        tu_cross(n, x, loads[k].force);
        for (i = 0; i < 3; i++) {
            L[i] += n[i] + loads[k].torque[i];
            L[3 + i] += loads[k].force[i];
        }
    }
    /* rate of change of the momentum about the fixed point P */
    c.m = m;
    c.d = d;
    c.n = s.nv;
    c.q = s.q;
    c.qd = s.qd;
    c.qdd = s.qdd;
    c.point = P;
    c.qt = tu_alloc(s.nv);
    c.qdt = tu_alloc(s.nv);
    tu_fd_derivative(momentum_along, &c, 6, H_TIME, 6, dh);
    for (i = 0; i < 6; i++)
        ref[i] = dh[i] - G[i] - L[i];
    snprintf(what, sizeof what, "base wrench == dh/dt - gravity - loads%s", label);
    fails += !tu_close(what, W, ref, 6, RTOL_FD,
                       max3(tu_max_abs(dh, 6), tu_max_abs(G, 6), tu_max_abs(L, 6)));
    free(c.qt), free(c.qdt);
    state_free(&s);
    return fails;
}

static void test_base_wrench_is_momentum_rate(void **st)
{
    (void)st;
    run_all(check_momentum);
}

/* ---- momentum and centre of mass by hand ------------------------------------------------- */

/* h_P = sum [R I_c R^T w + m (c - P) x v_c; m v_c], com = sum m c / M, from the body
 * velocities and the body definitions */
static int check_momentum_by_hand(const mbd_model *m, mbd_data *d, unsigned *seed,
                                  const char *label)
{
    state s;
    int fails = 0, b, i, nb = mbd_model_body_count(m);
    double P[3], h[6], ref[6] = {0}, mc[4] = {0}, com[4];
    char what[160];
    state_new(&s, m, seed);
    tu_uniform_vec(seed, P, 3, -1.0, 1.0);
    TU_OK(mbd_kinematics(m, d, s.q, s.qd, NULL));
    for (b = 0; b < nb; b++) {
        mbd_body_def def;
        double R[9], v[6], vc[3], c[3], x[3], t[3];
        TU_OK(mbd_body_def_get(m, b, &def));
        TU_OK(mbd_body_pose(m, d, b, R, NULL));
        TU_OK(mbd_body_velocity(m, d, b, MBD_AXES_BODY, v));
        TU_OK(mbd_point_velocity(m, d, b, def.com, MBD_AXES_WORLD, vc));
        TU_OK(mbd_point_position(m, d, b, def.com, c));
        tu_mat3_vec(x, def.inertia, v);
        tu_mat3_vec(x, R, x);
        for (i = 0; i < 3; i++) {
            t[i] = c[i] - P[i];
            vc[i] *= def.mass;
            mc[i] += def.mass * c[i];
        }
        mc[3] += def.mass;
        tu_cross(t, t, vc);
        for (i = 0; i < 3; i++) {
            ref[i] += x[i] + t[i];
            ref[3 + i] += vc[i];
        }
    }
    TU_OK(mbd_momentum(m, d, s.q, s.qd, P, h));
    snprintf(what, sizeof what, "momentum == by hand%s", label);
    fails += !tu_close(what, h, ref, 6, RTOL_EXACT, 1e-9);
    TU_OK(mbd_center_of_mass(m, d, s.q, com, &com[3]));
    for (i = 0; i < 3; i++)
        mc[i] /= mc[3];
    snprintf(what, sizeof what, "centre of mass and mass == by hand%s", label);
    fails += !tu_close(what, com, mc, 4, RTOL_EXACT, 1.0);
    state_free(&s);
    return fails;
}

static void test_momentum_by_hand(void **st)
{
    (void)st;
    run_all(check_momentum_by_hand);
}

/* ---- internal load pairs leave the base wrench alone ---------------------------------------- */

static int check_internal_pair(const mbd_model *m, mbd_data *d, unsigned *seed,
                               const char *label)
{
    state s;
    mbd_load pair[2];
    int nb = mbd_model_body_count(m), fails = 0, i;
    double P[3], W0[6], W1[6], *tau1, sc;
    char what[160];
    if (nb < 2)
        return 0;
    state_new(&s, m, seed);
    tau1 = tu_alloc(s.nv);
    tu_uniform_vec(seed, P, 3, -1.0, 1.0);
    /* equal and opposite force and torque on two bodies along one line of action */
    memset(pair, 0, sizeof pair);
    pair[0].body = tu_uniform_int(seed, nb);
    pair[1].body = (pair[0].body + 1 + tu_uniform_int(seed, nb - 1)) % nb;
    pair[0].point_axes = pair[1].point_axes = MBD_AXES_WORLD;
    pair[0].vector_axes = pair[1].vector_axes = MBD_AXES_WORLD;
    tu_uniform_vec(seed, pair[0].point, 3, -1.0, 1.0);
    tu_uniform_vec(seed, pair[0].force, 3, -20.0, 20.0);
    tu_uniform_vec(seed, pair[0].torque, 3, -5.0, 5.0);
    for (i = 0; i < 3; i++) {
        pair[1].point[i] = pair[0].point[i];
        pair[1].force[i] = -pair[0].force[i];
        pair[1].torque[i] = -pair[0].torque[i];
    }
    TU_OK(mbd_inverse_dynamics(m, d, s.q, s.qd, s.qdd, NULL, 0, s.tau));
    TU_OK(mbd_base_wrench(m, d, P, W0));
    TU_OK(mbd_inverse_dynamics(m, d, s.q, s.qd, s.qdd, pair, 2, tau1));
    TU_OK(mbd_base_wrench(m, d, P, W1));
    sc = max3(tu_max_abs(W0, 6), 20.0, 0.0);
    snprintf(what, sizeof what, "base wrench unchanged by an internal pair%s", label);
    fails += !tu_close(what, W1, W0, 6, RTOL_EXACT, sc);
    free(tau1);
    state_free(&s);
    return fails;
}

static void test_internal_pairs_cancel(void **st)
{
    (void)st;
    run_all(check_internal_pair);
}

/* ---- joint wrenches: shift, rotation and projection onto tau --------------------------------- */

static int check_joint_wrench(const mbd_model *m, mbd_data *d, unsigned *seed,
                              const char *label)
{
    state s;
    mbd_load loads[MAX_LOADS];
    int nl, b, i, nb = mbd_model_body_count(m), fails = 0;
    double *proj;
    char what[160];
    state_new(&s, m, seed);
    proj = tu_alloc(s.nv);
    nl = random_loads(m, seed, loads);
    TU_OK(mbd_inverse_dynamics(m, d, s.q, s.qd, s.qdd, loads, nl, s.tau));
    memcpy(proj, s.tau, sizeof(double) * (size_t)s.nv);
    for (b = 0; b < nb; b++) {
        double R[9], o[3], w0[6], w[6], ref[6], P[3], pb[3], x[3], sc;
        mbd_body_def def;
        int va = mbd_body_dof_address(m, b), qa = mbd_body_q_address(m, b);
        TU_OK(mbd_body_pose(m, d, b, R, o));
        TU_OK(mbd_joint_wrench(m, d, b, MBD_AXES_WORLD, o, w0));   /* about the body origin */
        sc = tu_max_abs(w0, 6);

        /* about a world point P: n_P = n_o + (o - P) x F */
        tu_uniform_vec(seed, P, 3, -1.0, 1.0);
        TU_OK(mbd_joint_wrench(m, d, b, MBD_AXES_WORLD, P, w));
        for (i = 0; i < 3; i++)
            x[i] = o[i] - P[i];
        tu_cross(ref, x, w0 + 3);
        for (i = 0; i < 3; i++) {
            ref[i] += w0[i];
            ref[3 + i] = w0[3 + i];
        }
        snprintf(what, sizeof what, "joint wrench shifted to a world point%s", label);
        fails += !tu_close(what, w, ref, 6, RTOL_EXACT, sc);

        /* body axes about the body origin: R^T */
        TU_OK(mbd_joint_wrench(m, d, b, MBD_AXES_BODY, NULL, w));
        tu_mat3t_vec(ref, R, w0);
        tu_mat3t_vec(ref + 3, R, w0 + 3);
        snprintf(what, sizeof what, "joint wrench in body axes%s", label);
        fails += !tu_close(what, w, ref, 6, RTOL_EXACT, sc);

        /* body axes about a body point pb (world position R pb + o) */
        tu_uniform_vec(seed, pb, 3, -0.5, 0.5);
        TU_OK(mbd_joint_wrench(m, d, b, MBD_AXES_BODY, pb, w));
        tu_mat3_vec(x, R, pb);
        for (i = 0; i < 3; i++)
            x[i] = -x[i]; /* o - (R pb + o) */
        tu_cross(ref, x, w0 + 3);
        for (i = 0; i < 3; i++)
            ref[i] += w0[i];
        tu_mat3t_vec(ref, R, ref);
        tu_mat3t_vec(ref + 3, R, w0 + 3);
        snprintf(what, sizeof what, "joint wrench in body axes about a body point%s", label);
        fails += !tu_close(what, w, ref, 6, RTOL_EXACT, sc);

        /* projection onto the joint's motion gives its tau (power through the joint) */
        TU_OK(mbd_body_def_get(m, b, &def));
        if (def.joint == MBD_JOINT_REVOLUTE || def.joint == MBD_JOINT_PRISMATIC ||
            def.joint == MBD_JOINT_HELICAL) {
            double a[3], nrm = sqrt(def.axis[0] * def.axis[0] + def.axis[1] * def.axis[1] +
                                    def.axis[2] * def.axis[2]);
            for (i = 0; i < 3; i++)
                x[i] = def.axis[i] / nrm;
            tu_mat3_vec(a, R, x); /* the axis is fixed in the body for these joints */
            proj[va] = def.joint == MBD_JOINT_PRISMATIC
                           ? a[0] * w0[3] + a[1] * w0[4] + a[2] * w0[5]
                           : a[0] * w0[0] + a[1] * w0[1] + a[2] * w0[2];
            if (def.joint == MBD_JOINT_HELICAL)
                proj[va] += def.pitch * (a[0] * w0[3] + a[1] * w0[4] + a[2] * w0[5]);
        } else if (def.joint == MBD_JOINT_SPHERICAL || def.joint == MBD_JOINT_FLOATING) {
            /* joint frame in world axes: Rj = R Rtb^T; omega = Rj E rates and, floating,
             * the origin moves by Rj xyz_dot: tau = [Rj^T F; E^T Rj^T n] */
            int r = def.joint == MBD_JOINT_FLOATING ? 3 : 0;
            double T[9], Rj[9], E[9], Tt[9], nj[3], k3[3];
            int k;
            tu_tait_bryan(T, s.q[qa + r], s.q[qa + r + 1], s.q[qa + r + 2]);
            for (i = 0; i < 3; i++)
                for (k = 0; k < 3; k++)
                    Tt[3 * i + k] = T[3 * k + i];
            tu_mat3_mul(Rj, R, Tt);
            tu_rate_matrix(E, s.q[qa + r], s.q[qa + r + 1]);
            tu_mat3t_vec(nj, Rj, w0);
            tu_mat3t_vec(k3, E, nj);
            memcpy(proj + va + r, k3, sizeof k3);
            if (r)
                tu_mat3t_vec(proj + va, Rj, w0 + 3);
        }
    }
    snprintf(what, sizeof what, "tau == joint wrench projected on joint motion%s", label);
    fails += !tu_close(what, proj, s.tau, s.nv, RTOL_EXACT, 1e-9);
    free(proj);
    state_free(&s);
    return fails;
}

static void test_joint_wrench_shift_rotate_project(void **st)
{
    (void)st;
    run_all(check_joint_wrench);
}

/* ---- the floating root's tau in the paper's convention --------------------------------------- */

static void test_floating_root_tau_is_world_wrench(void **st)
{
    int k, fails = 0, cases = 0;
    (void)st;
    for (k = 0; k < tu_case_count(); k++) {
        tu_case c;
        mbd_model *m;
        mbd_data *d;
        unsigned seed;
        state s;
        mbd_load loads[MAX_LOADS];
        double w[6], E[9], ref[6];
        char what[160];
        int nl;
        tu_case_get(k, &c);
        if (!c.floating)
            continue;
        tu_case_build(k, &c, &m, &d);
        seed = c.seed ^ 0x1b873593u;
        state_new(&s, m, &seed);
        nl = random_loads(m, &seed, loads);
        TU_OK(mbd_inverse_dynamics(m, d, s.q, s.qd, s.qdd, loads, nl, s.tau));
        double R0[9], o0[3];
        TU_OK(mbd_body_pose(m, d, 0, R0, o0));
        TU_OK(mbd_joint_wrench(m, d, 0, MBD_AXES_WORLD, o0, w));
        /* lambda = [F_world; E^T n_world], n about the root's origin */
        memcpy(ref, w + 3, 3 * sizeof(double));
        tu_rate_matrix(E, s.q[3], s.q[4]);
        tu_mat3t_vec(ref + 3, E, w);
        snprintf(what, sizeof what, "floating root tau == [F; E^T n]%s", c.label);
        fails += !tu_close(what, s.tau, ref, 6, RTOL_EXACT, 1e-9);
        cases++;
        state_free(&s);
        mbd_data_free(d);
        mbd_model_free(m);
    }
    assert_true(cases > 20);
    assert_int_equal(fails, 0);
}

/* ---- at rest the world holds the weight ------------------------------------------------------- */

static int check_rest(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    state s;
    int fails = 0, i;
    double com[3], mass, W[6], ref[6] = {0}, g[3], Wo[6], x[3];
    char what[160];
    state_new(&s, m, seed);
    TU_OK(mbd_inverse_dynamics(m, d, s.q, NULL, NULL, NULL, 0, s.tau));
    TU_OK(mbd_center_of_mass(m, d, s.q, com, &mass));
    /* com call may overwrite the workspace: run ID again before reading the wrench */
    TU_OK(mbd_inverse_dynamics(m, d, s.q, NULL, NULL, NULL, 0, s.tau));
    TU_OK(mbd_base_wrench(m, d, com, W));
    mbd_model_gravity(m, g);
    /* default gravity (0, 0, -9.81): the base pushes up with 9.81 M */
    assert_true(g[0] == 0.0 && g[1] == 0.0 && g[2] == -9.81);
    ref[5] = 9.81 * mass;
    snprintf(what, sizeof what, "base wrench at rest == weight up, about the com%s", label);
    fails += !tu_close(what, W, ref, 6, RTOL_EXACT, ref[5]);
    /* about the world origin the weight has the moment c x (M 9.81 e_z) */
    TU_OK(mbd_base_wrench(m, d, NULL, Wo));
    for (i = 0; i < 3; i++)
        x[i] = -mass * g[i];
    tu_cross(ref, com, x);
    memcpy(ref + 3, x, sizeof x);
    snprintf(what, sizeof what, "base wrench at rest about the origin%s", label);
    fails += !tu_close(what, Wo, ref, 6, RTOL_EXACT, tu_max_abs(ref, 6));
    /* a floating root supports it through its first three coordinates */
    {
        mbd_body_def def;
        TU_OK(mbd_body_def_get(m, 0, &def));
        if (def.joint == MBD_JOINT_FLOATING && def.tait_bryan[0] == 0.0 && def.tait_bryan[1] == 0.0 &&
            def.tait_bryan[2] == 0.0) {
            int only_root = 1, b;
            for (b = 1; b < mbd_model_body_count(m); b++)
                if (mbd_body_parent(m, b) == MBD_WORLD)
                    only_root = 0;
            if (only_root) {
                snprintf(what, sizeof what, "floating root tau xyz at rest == weight%s",
                         label);
                fails += !tu_close(what, s.tau, x, 3, RTOL_EXACT, tu_max_abs(x, 3));
            }
        }
    }
    state_free(&s);
    return fails;
}

static void test_base_wrench_at_rest_is_weight(void **st)
{
    (void)st;
    run_all(check_rest);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_momentum_by_hand),
        cmocka_unit_test(test_base_wrench_is_momentum_rate),
        cmocka_unit_test(test_internal_pairs_cancel),
        cmocka_unit_test(test_joint_wrench_shift_rotate_project),
        cmocka_unit_test(test_floating_root_tau_is_world_wrench),
        cmocka_unit_test(test_base_wrench_at_rest_is_weight),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
