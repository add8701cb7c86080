/*
 * test_kinematics.c - forward kinematics against finite differences: body velocities are
 * the time derivatives of the poses (p_dot, and omega from R_dot R^T), accelerations the
 * derivatives of the velocities, and the same for body-fixed points; body-axes results are
 * the world ones rotated by R^T. Runs on the standard random trees (every joint type) plus
 * hand checks of the floating joint and of the Tait-Bryan convention.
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
#define PI 3.14159265358979323846

/* per body, what the sampling function writes: R (9), p (3), world velocity (6), point
 * position (3) and point velocity in world axes (3) */
#define PER_BODY 24

typedef struct traj {
    const mbd_model *m;
    mbd_data *d;
    int n, nb;
    const double *q, *qd, *qdd, *pts;
    double *qt, *qdt;
} traj;

static void sample(void *ctx, double t, double *out)
{
    traj *c = ctx;
    int b;
    tu_trajectory(c->n, c->q, c->qd, c->qdd, t, c->qt, c->qdt);
    TU_OK(mbd_kinematics(c->m, c->d, c->qt, c->qdt, c->qdd));
    for (b = 0; b < c->nb; b++) {
        double *o = out + PER_BODY * b;
        TU_OK(mbd_body_pose(c->m, c->d, b, o, o + 9));
        TU_OK(mbd_body_velocity(c->m, c->d, b, MBD_AXES_WORLD, o + 12));
        TU_OK(mbd_point_position(c->m, c->d, b, c->pts + 3 * b, o + 18));
        TU_OK(mbd_point_velocity(c->m, c->d, b, c->pts + 3 * b, MBD_AXES_WORLD, o + 21));
    }
}

/* rotate the two halves of a 6-vector by R^T */
static void rotate6t(double out[6], const double R[9], const double v[6])
{
    tu_mat3t_vec(out, R, v);
    tu_mat3t_vec(out + 3, R, v + 3);
}

static int check_kinematics(const mbd_model *m, mbd_data *d, unsigned *seed,
                            const char *label)
{
    int nb = mbd_model_body_count(m), n = mbd_model_nv(m), b, i, fails = 0;
    int size = PER_BODY * nb;
    double *q = tu_alloc(n), *qd = tu_alloc(n), *qdd = tu_alloc(n), *pts = tu_alloc(3 * nb);
    double *s0 = tu_alloc(size), *ds = tu_alloc(size);
    /* gathered per body: velocities (6), accelerations (6), point pos/vel/acc (3 each) */
    double *v_eng = tu_alloc(6 * nb), *v_fd = tu_alloc(6 * nb);
    double *a_eng = tu_alloc(6 * nb), *a_fd = tu_alloc(6 * nb);
    double *vb_eng = tu_alloc(12 * nb), *vb_ref = tu_alloc(12 * nb);
    double *pp_eng = tu_alloc(3 * nb), *pp_ref = tu_alloc(3 * nb);
    double *pv_eng = tu_alloc(6 * nb), *pv_fd = tu_alloc(6 * nb);
    double *pvb_eng = tu_alloc(6 * nb), *pvb_ref = tu_alloc(6 * nb);
    char what[160];
    traj c;

    assert_int_equal(mbd_model_nq(m), n);
    models_random_state(m, seed, q, qd, qdd);
    tu_uniform_vec(seed, pts, 3 * nb, -0.5, 0.5);
    c.m = m;
    c.d = d;
    c.n = n;
    c.nb = nb;
    c.q = q;
    c.qd = qd;
    c.qdd = qdd;
    c.pts = pts;
    c.qt = tu_alloc(n);
    c.qdt = tu_alloc(n);

    tu_fd_derivative(sample, &c, size, H_TIME, 6, ds);
    sample(&c, 0.0, s0); /* leaves the workspace at t = 0 */
    for (b = 0; b < nb; b++) {
        const double *R = s0 + PER_BODY * b, *p = R + 9, *pt = pts + 3 * b;
        const double *dR = ds + PER_BODY * b;
        double W[9], Rt[9], x[3];
        int k;
        /* omega from the skew matrix R_dot R^T; p_dot directly */
        for (i = 0; i < 3; i++)
            for (k = 0; k < 3; k++)
                Rt[3 * i + k] = R[3 * k + i];
        tu_mat3_mul(W, dR, Rt);
        v_fd[6 * b + 0] = 0.5 * (W[7] - W[5]);
        v_fd[6 * b + 1] = 0.5 * (W[2] - W[6]);
        v_fd[6 * b + 2] = 0.5 * (W[3] - W[1]);
        memcpy(v_fd + 6 * b + 3, dR + 9, 3 * sizeof(double));
        memcpy(v_eng + 6 * b, s0 + PER_BODY * b + 12, 6 * sizeof(double));
        /* accelerations: derivative of the world velocities */
        memcpy(a_fd + 6 * b, dR + 12, 6 * sizeof(double));
        TU_OK(mbd_body_acceleration(m, d, b, MBD_AXES_WORLD, a_eng + 6 * b));
        /* body axes: the world vectors rotated into the body */
        TU_OK(mbd_body_velocity(m, d, b, MBD_AXES_BODY, vb_eng + 12 * b));
        TU_OK(mbd_body_acceleration(m, d, b, MBD_AXES_BODY, vb_eng + 12 * b + 6));
        rotate6t(vb_ref + 12 * b, R, v_eng + 6 * b);
        rotate6t(vb_ref + 12 * b + 6, R, a_eng + 6 * b);
        /* point position by hand, point velocity and acceleration by differences */
        tu_mat3_vec(x, R, pt);
        for (i = 0; i < 3; i++)
            pp_ref[3 * b + i] = x[i] + p[i];
        memcpy(pp_eng + 3 * b, s0 + PER_BODY * b + 18, 3 * sizeof(double));
        memcpy(pv_fd + 6 * b, dR + 18, 3 * sizeof(double));
        memcpy(pv_fd + 6 * b + 3, dR + 21, 3 * sizeof(double));
        memcpy(pv_eng + 6 * b, s0 + PER_BODY * b + 21, 3 * sizeof(double));
        TU_OK(mbd_point_acceleration(m, d, b, pt, MBD_AXES_WORLD, pv_eng + 6 * b + 3));
        TU_OK(mbd_point_velocity(m, d, b, pt, MBD_AXES_BODY, pvb_eng + 6 * b));
        TU_OK(mbd_point_acceleration(m, d, b, pt, MBD_AXES_BODY, pvb_eng + 6 * b + 3));
        rotate6t(pvb_ref + 6 * b, R, pv_eng + 6 * b);
    }
    snprintf(what, sizeof what, "body velocity == d/dt pose%s", label);
    fails += !tu_close(what, v_eng, v_fd, 6 * nb, RTOL_FD, 1e-9);
    snprintf(what, sizeof what, "body acceleration == d/dt velocity%s", label);
    fails += !tu_close(what, a_eng, a_fd, 6 * nb, RTOL_FD, 1e-9);
    snprintf(what, sizeof what, "body axes == R^T world axes%s", label);
    fails += !tu_close(what, vb_eng, vb_ref, 12 * nb, RTOL_EXACT, 1e-9);
    snprintf(what, sizeof what, "point position == R r + p%s", label);
    fails += !tu_close(what, pp_eng, pp_ref, 3 * nb, RTOL_EXACT, 1e-9);
    snprintf(what, sizeof what, "point velocity, acceleration == fd%s", label);
    fails += !tu_close(what, pv_eng, pv_fd, 6 * nb, RTOL_FD, 1e-9);
    snprintf(what, sizeof what, "point body axes == R^T world axes%s", label);
    fails += !tu_close(what, pvb_eng, pvb_ref, 6 * nb, RTOL_EXACT, 1e-9);

    free(c.qt), free(c.qdt), free(q), free(qd), free(qdd), free(pts), free(s0), free(ds);
    free(v_eng), free(v_fd), free(a_eng), free(a_fd), free(vb_eng), free(vb_ref);
    free(pp_eng), free(pp_ref), free(pv_eng), free(pv_fd), free(pvb_eng), free(pvb_ref);
    return fails;
}

static void test_kinematics_random_trees(void **st)
{
    (void)st;
    assert_int_equal(tu_check_cases(check_kinematics, 0x27d4eb2fu), 0);
}

static void test_kinematics_shared_models(void **st)
{
    static const int size5[1] = {5};
    (void)st;
    assert_int_equal(tu_check_shared_models(check_kinematics, size5, 1, 3u, 1u), 0);
}

/* ---- poses by hand: each body from its parent's pose, its placement and its joint ----- */

/* rotation by q about the unit axis a (Rodrigues), written out independently */
static void axis_angle(double R[9], const double a[3], double q)
{
    double c = cos(q), s = sin(q), t = 1.0 - c;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            R[3 * i + j] = t * a[i] * a[j] + (i == j ? c : 0.0);
    R[1] -= s * a[2], R[3] += s * a[2];
    R[2] += s * a[1], R[6] -= s * a[1];
    R[5] -= s * a[0], R[7] += s * a[0];
}

static int check_poses(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label)
{
    int nb = mbd_model_body_count(m), n = mbd_model_nv(m), b, i, fails = 0;
    double *q = tu_alloc(n), *eng = tu_alloc(12 * nb), *ref = tu_alloc(12 * nb);
    char what[160];
    models_random_state(m, seed, q, NULL, NULL);
    TU_OK(mbd_kinematics(m, d, q, NULL, NULL));
    for (b = 0; b < nb; b++) {
        mbd_body_def def;
        int par = mbd_body_parent(m, b), qa = mbd_body_q_address(m, b);
        double Rp[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, op[3] = {0, 0, 0};
        double RJ[9], oJ[3], Rq[9], a[3], x[3], nrm, *R = ref + 12 * b, *o = R + 9;
        TU_OK(mbd_body_pose(m, d, b, eng + 12 * b, eng + 12 * b + 9));
        TU_OK(mbd_body_def_get(m, b, &def));
        if (par >= 0)
            TU_OK(mbd_body_pose(m, d, par, Rp, op));
        /* joint frame: R_J = R_parent Rtb(placement), o_J = o_parent + R_parent pos */
        tu_tait_bryan(Rq, def.tait_bryan[0], def.tait_bryan[1], def.tait_bryan[2]);
        tu_mat3_mul(RJ, Rp, Rq);
        tu_mat3_vec(oJ, Rp, def.pos);
        for (i = 0; i < 3; i++)
            oJ[i] += op[i];
        nrm = sqrt(def.axis[0] * def.axis[0] + def.axis[1] * def.axis[1] +
                   def.axis[2] * def.axis[2]);
        for (i = 0; i < 3; i++)
            a[i] = def.axis[i] / nrm;
        memcpy(R, RJ, sizeof RJ);
        memcpy(o, oJ, sizeof oJ);
        x[0] = x[1] = x[2] = 0.0; /* the joint's translation in joint-frame axes */
        switch (def.joint) {
        case MBD_JOINT_FIXED:
            break;
        case MBD_JOINT_REVOLUTE:
        case MBD_JOINT_HELICAL:
            axis_angle(Rq, a, q[qa]);
            tu_mat3_mul(R, RJ, Rq);
            if (def.joint == MBD_JOINT_HELICAL)
                for (i = 0; i < 3; i++)
                    x[i] = a[i] * def.pitch * q[qa];
            break;
        case MBD_JOINT_PRISMATIC:
            for (i = 0; i < 3; i++)
                x[i] = a[i] * q[qa];
            break;
        case MBD_JOINT_SPHERICAL:
            tu_tait_bryan(Rq, q[qa], q[qa + 1], q[qa + 2]);
            tu_mat3_mul(R, RJ, Rq);
            break;
        case MBD_JOINT_FLOATING:
            tu_tait_bryan(Rq, q[qa + 3], q[qa + 4], q[qa + 5]);
            tu_mat3_mul(R, RJ, Rq);
            memcpy(x, q + qa, sizeof x);
            break;
        case MBD_JOINT_FREE: {
            /* the unit quaternion (w, x, y, z) written out by hand */
            double w = q[qa + 3], u = q[qa + 4], v = q[qa + 5], z = q[qa + 6];
            double Rf[9] = { 1 - 2 * (v * v + z * z), 2 * (u * v - w * z), 2 * (u * z + w * v),
                             2 * (u * v + w * z), 1 - 2 * (u * u + z * z), 2 * (v * z - w * u),
                             2 * (u * z - w * v), 2 * (v * z + w * u), 1 - 2 * (u * u + v * v) };
            tu_mat3_mul(R, RJ, Rf);
            memcpy(x, q + qa, sizeof x);
            break;
        }
        }
        tu_mat3_vec(x, RJ, x);
        for (i = 0; i < 3; i++)
            o[i] += x[i];
    }
    snprintf(what, sizeof what, "pose == parent pose * placement * joint%s", label);
    fails += !tu_close(what, eng, ref, 12 * nb, RTOL_EXACT, 1.0);
    free(q), free(eng), free(ref);
    return fails;
}

static void test_poses_by_hand(void **st)
{
    (void)st;
    assert_int_equal(tu_check_cases(check_poses, 0x9e3779b9u), 0);
}

/* ---- Tait-Bryan rotations and the floating joint by hand ---------------------------------- */

static void test_tait_bryan_rotation_by_hand(void **st)
{
    unsigned seed = 77u;
    int k;
    (void)st;
    for (k = 0; k < 50; k++) {
        double tb[3], R[9], H[9], E[9], Eh[9];
        tu_uniform_vec(&seed, tb, 3, -3.0, 3.0);
        tb[1] *= 0.5;
        mbd_rotation_from_tait_bryan(R, tb);
        tu_tait_bryan(H, tb[0], tb[1], tb[2]);
        TU_ASSERT_CLOSE("R == Rx Ry Rz", R, H, 9, 1e-15, 1.0);
        mbd_tait_bryan_rate_matrix(E, tb);
        tu_rate_matrix(Eh, tb[0], tb[1]);
        TU_ASSERT_CLOSE("E of eq 30", E, Eh, 9, 1e-15, 1.0);
    }
    /* one state written out: theta = pi/2 alone turns e2 into e3 */
    {
        double tb[3] = {PI / 2, 0.0, 0.0}, R[9], e2[3] = {0, 1, 0}, r[3], ez[3] = {0, 0, 1};
        mbd_rotation_from_tait_bryan(R, tb);
        tu_mat3_vec(r, R, e2);
        TU_ASSERT_CLOSE("Rx(pi/2) e2 == e3", r, ez, 3, 1e-15, 1.0);
    }
}

/* single floating body on the world: p = pos + (x, y, z), R = Rx Ry Rz(theta, psi, phi),
 * omega = E rates, origin velocity = (x, y, z)_dot */
static void test_floating_joint_by_hand(void **st)
{
    mbd_model *m = mbd_model_create();
    mbd_data *d;
    mbd_body_def b = mbd_body_default();
    const double q[6] = {0.4, -0.5, 0.6, 0.3, -0.7, 1.1};
    const double qd[6] = {0.2, 0.1, -0.3, 0.5, -0.4, 0.9};
    const double pos0[3] = {0.1, -0.2, 0.3};
    double R[9], p[3], v[6], H[9], E[9], pref[3], vref[6];
    int id;
    (void)st;
    assert_non_null(m);
    b.joint = MBD_JOINT_FLOATING;
    memcpy(b.pos, pos0, sizeof pos0);
    b.mass = 1.0;
    b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.01;
    TU_OK(mbd_model_add_body(m, &b, &id));
    /* a second floating body on a turned parent: its translation is in the parent frame */
    b.parent = id;
    b.pos[0] = 0.2, b.pos[1] = 0.0, b.pos[2] = -0.1;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    TU_OK(mbd_model_finalize(m));
    assert_int_equal(mbd_model_nq(m), 12);
    assert_int_equal(mbd_model_nv(m), 12);
    assert_int_equal(mbd_body_q_address(m, 1), 6);
    d = mbd_data_create(m);
    assert_non_null(d);
    {
        double q2[12], qd2[12];
        int i;
        memcpy(q2, q, sizeof q);
        memcpy(qd2, qd, sizeof qd);
        for (i = 0; i < 6; i++) { /* child: own numbers */
            q2[6 + i] = 0.5 * q[5 - i];
            qd2[6 + i] = -0.5 * qd[i];
        }
        TU_OK(mbd_kinematics(m, d, q2, qd2, NULL));

        TU_OK(mbd_body_pose(m, d, 0, R, p));
        tu_tait_bryan(H, q[3], q[4], q[5]);
        TU_ASSERT_CLOSE("floating R", R, H, 9, 1e-14, 1.0);
        for (i = 0; i < 3; i++)
            pref[i] = pos0[i] + q[i];
        TU_ASSERT_CLOSE("floating p = pos + xyz", p, pref, 3, 1e-14, 1.0);
        TU_OK(mbd_body_velocity(m, d, 0, MBD_AXES_WORLD, v));
        tu_rate_matrix(E, q[3], q[4]);
        tu_mat3_vec(vref, E, qd + 3);
        memcpy(vref + 3, qd, 3 * sizeof(double));
        TU_ASSERT_CLOSE("floating velocity = [E rates; xyz_dot]", v, vref, 6, 1e-14, 1.0);

        /* child: p1 = p0 + R0 (pos1 + xyz1), R1 = R0 Rx Ry Rz */
        {
            double R1[9], p1[3], H1[9], x[3], off[3];
            TU_OK(mbd_body_pose(m, d, 1, R1, p1));
            tu_tait_bryan(H1, q2[9], q2[10], q2[11]);
            tu_mat3_mul(H1, H, H1);
            TU_ASSERT_CLOSE("child floating R = R0 Rtb", R1, H1, 9, 1e-14, 1.0);
            off[0] = 0.2 + q2[6], off[1] = 0.0 + q2[7], off[2] = -0.1 + q2[8];
            tu_mat3_vec(x, H, off);
            for (i = 0; i < 3; i++)
                x[i] += pref[i];
            TU_ASSERT_CLOSE("child floating p = p0 + R0 (pos + xyz)", p1, x, 3, 1e-14, 1.0);
        }
    }
    mbd_data_free(d);
    mbd_model_free(m);
}

/* a spherical joint on a turned, offset placement: R = Rplace Rtb, origin fixed */
static void test_spherical_joint_by_hand(void **st)
{
    mbd_model *m = mbd_model_create();
    mbd_data *d;
    mbd_body_def b = mbd_body_default();
    const double q[3] = {-0.6, 0.9, 2.0}, qd[3] = {0.3, -0.8, 0.4};
    double R[9], p[3], P[9], H[9], v[6], vref[6], E[9], w[3];
    (void)st;
    assert_non_null(m);
    b.joint = MBD_JOINT_SPHERICAL;
    b.pos[0] = 0.3, b.pos[1] = 0.2, b.pos[2] = -0.4;
    b.tait_bryan[0] = 0.2, b.tait_bryan[1] = -0.3, b.tait_bryan[2] = 0.5;
    b.mass = 1.0;
    b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.01;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    TU_OK(mbd_model_finalize(m));
    d = mbd_data_create(m);
    assert_non_null(d);
    TU_OK(mbd_kinematics(m, d, q, qd, NULL));
    TU_OK(mbd_body_pose(m, d, 0, R, p));
    tu_tait_bryan(P, 0.2, -0.3, 0.5);
    tu_tait_bryan(H, q[0], q[1], q[2]);
    tu_mat3_mul(H, P, H);
    TU_ASSERT_CLOSE("spherical R = Rplace Rtb", R, H, 9, 1e-14, 1.0);
    TU_ASSERT_CLOSE("spherical origin fixed", p, b.pos, 3, 1e-14, 1.0);
    /* omega = Rplace E rates: the rates' axes are the joint frame's */
    TU_OK(mbd_body_velocity(m, d, 0, MBD_AXES_WORLD, v));
    tu_rate_matrix(E, q[0], q[1]);
    tu_mat3_vec(w, E, qd);
    tu_mat3_vec(vref, P, w);
    vref[3] = vref[4] = vref[5] = 0.0;
    TU_ASSERT_CLOSE("spherical omega = Rplace E rates", v, vref, 6, 1e-14, 1.0);
    mbd_data_free(d);
    mbd_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tait_bryan_rotation_by_hand),
        cmocka_unit_test(test_floating_joint_by_hand),
        cmocka_unit_test(test_spherical_joint_by_hand),
        cmocka_unit_test(test_poses_by_hand),
        cmocka_unit_test(test_kinematics_random_trees),
        cmocka_unit_test(test_kinematics_shared_models),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
