/*
 * test_jacobian.c - frame Jacobians in the three conventions, Jdot qd, frame velocities and
 * accelerations and the centre-of-mass Jacobian:
 *  - against central differences of frame poses along the curve q(t) = q (+) t qd (on which
 *    qd is constant, so d/dt (J qd) = Jdot qd): velocities by their definitions (world
 *    origin, frame origin, world or frame axes) and Jdot qd from J(q(t)) qd, to 1e-7;
 *  - the identities v = J qd and a = J qdd + Jdot qd against the forward recursion of
 *    mbd_kinematics, to 1e-12;
 *  - random trees of every joint type (quaternion free joints, Tait-Bryan floating bases
 *    and spherical joints anywhere in the tree), and the library's standard random cases;
 *  - a planar two-link arm by hand.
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

#include "mbd_toolkit.h"
#include "models/models.h"
#include "testutil.h"

#define RTOL_FD 1e-7
#define RTOL_EXACT 1e-12
#define H_TIME 1e-3
#define NFRAMES 4   /* per random model: three on random bodies, one on the world */

/* the case being checked, printed when a comparison fails (the comparisons' labels stay
 * generic, so that tu_print_margins sums them up per kind) */
static const char *current_case = "";
#define CHECK(what, a, b, n, rtol)                                                           \
    do {                                                                                     \
        if (!tu_close((what), (a), (b), (n), (rtol), 1.0)) {                                 \
            printf("  in %s\n", current_case);                                               \
            fail();                                                                          \
        }                                                                                    \
    } while (0)

static const mbd_reference_frame refs[3] = { MBD_REF_WORLD, MBD_REF_LOCAL,
                                             MBD_REF_LOCAL_WORLD_ALIGNED };
static const char *const ref_names[3] = { "WORLD", "LOCAL", "LOCAL_WORLD_ALIGNED" };

/* A random tree whose joints are drawn from all seven types (free joints too), with
 * NFRAMES frames. */
static mbd_model *random_model(int n, unsigned seed, int floating_root)
{
    unsigned s = seed;
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    for (int i = 0; i < n; i++) {
        mbd_body_def b = mbd_body_default();
        b.parent = i == 0 ? MBD_WORLD : tu_uniform_int(&s, i);
        b.joint = (mbd_joint_type)tu_uniform_int(&s, 7);
        if (i == 0 && floating_root)
            b.joint = floating_root == 1 ? MBD_JOINT_FLOATING : MBD_JOINT_FREE;
        tu_uniform_vec(&s, b.axis, 3, -1.0, 1.0);
        b.axis[2] += 0.1;   /* never zero */
        b.pitch = tu_uniform(&s, -0.1, 0.1);
        tu_uniform_vec(&s, b.pos, 3, -0.3, 0.3);
        b.tait_bryan[0] = tu_uniform(&s, -3.0, 3.0);
        b.tait_bryan[1] = tu_uniform(&s, -1.2, 1.2);
        b.tait_bryan[2] = tu_uniform(&s, -3.0, 3.0);
        b.mass = tu_uniform(&s, 0.5, 2.0);
        tu_uniform_vec(&s, b.com, 3, -0.1, 0.1);
        for (int k = 0; k < 3; k++)
            b.inertia[4 * k] = tu_uniform(&s, 0.05, 0.09);
        TU_OK(mbd_model_add_body(m, &b, NULL));
    }
    for (int f = 0; f < NFRAMES; f++) {
        double pos[3], tb[3];
        tu_uniform_vec(&s, pos, 3, -0.4, 0.4);
        tu_uniform_vec(&s, tb, 3, -1.2, 1.2);
        int body = f == NFRAMES - 1 ? MBD_WORLD : tu_uniform_int(&s, n);
        TU_OK(mbd_model_add_frame(m, body, pos, tb, NULL, NULL));
    }
    TU_OK(mbd_model_finalize(m));
    return m;
}

/* ---- sampling along q(t) = q (+) t qd ---- */

typedef struct curve {
    const mbd_model *m;
    mbd_data *d;
    const double *q, *qd;
    double *qt, *J;
    int frame;                 /* -1: the body point below */
    int body;
    const double *point;
} curve;

static void at(curve *c, double t)
{
    TU_OK(mbd_integrate_configuration(c->m, c->q, c->qd, t, c->qt));
}

static void jacobian_at(curve *c, const double *q, mbd_reference_frame ref, double *J)
{
    if (c->frame >= 0)
        TU_OK(mbd_frame_jacobian(c->m, c->d, q, c->frame, ref, J));
    else
        TU_OK(mbd_point_jacobian(c->m, c->d, q, c->body, c->point, ref, J));
}

/* pose: R (9), p (3); a body point's frame has the body's axes */
static void pose_sample(void *ctx, double t, double *out)
{
    curve *c = ctx;
    at(c, t);
    TU_OK(mbd_kinematics(c->m, c->d, c->qt, NULL, NULL));
    if (c->frame >= 0) {
        TU_OK(mbd_frame_pose(c->m, c->d, c->frame, out, out + 9));
    } else {
        TU_OK(mbd_body_pose(c->m, c->d, c->body, out, NULL));
        TU_OK(mbd_point_position(c->m, c->d, c->body, c->point, out + 9));
    }
}

/* J(q(t)) qd in the three conventions (18) */
static void jqd_sample(void *ctx, double t, double *out)
{
    curve *c = ctx;
    int nv = mbd_model_nv(c->m);
    at(c, t);
    for (int r = 0; r < 3; r++) {
        jacobian_at(c, c->qt, refs[r], c->J);
        tu_matvec(out + 6 * r, c->J, c->qd, 6, nv);
    }
}

/* the three conventions' velocities from a pose's derivative, by their definitions */
static void velocities_from_pose(const double pose[12], const double dpose[12], double v[3][6])
{
    const double *R = pose, *p = pose + 9, *Rd = dpose, *pd = dpose + 9;
    double W[9], RT[9], w[3], t[3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            RT[3 * i + j] = R[3 * j + i];
    tu_mat3_mul(W, Rd, RT);   /* [omega]x = Rdot R^T */
    w[0] = 0.5 * (W[7] - W[5]);
    w[1] = 0.5 * (W[2] - W[6]);
    w[2] = 0.5 * (W[3] - W[1]);
    tu_cross(t, w, p);
    for (int k = 0; k < 3; k++) {
        v[0][k] = w[k];                 /* WORLD: [w; pdot - w x p] */
        v[0][3 + k] = pd[k] - t[k];
        v[2][k] = w[k];                 /* LOCAL_WORLD_ALIGNED: [w; pdot] */
        v[2][3 + k] = pd[k];
    }
    tu_mat3t_vec(v[1], R, w);           /* LOCAL: [R^T w; R^T pdot] */
    tu_mat3t_vec(v[1] + 3, R, pd);
}

/* one frame (or point) of one model at one state: finite differences and identities */
static void check_frame(curve *c, const double *qdd, const char *label)
{
    current_case = label;
    const mbd_model *m = c->m;
    mbd_data *d = c->d;
    int nv = mbd_model_nv(m);
    double pose[12], dpose[12], vdef[3][6], jqd[18], djqd[18];
    char what[160];
    /* velocities: J qd against the pose's derivative */
    pose_sample(c, 0.0, pose);
    tu_fd_derivative(pose_sample, c, 12, H_TIME, 6, dpose);
    velocities_from_pose(pose, dpose, vdef);
    /* every entry of J is written, the zeros of the DOFs off the path included */
    for (int k = 0; k < 6 * nv; k++)
        c->J[k] = NAN;
    jqd_sample(c, 0.0, jqd);
    for (int r = 0; r < 3; r++) {
        snprintf(what, sizeof what, "J qd %s vs pose FD", ref_names[r]);
        CHECK(what, jqd + 6 * r, vdef[r], 6, RTOL_FD);
    }
    if (c->frame < 0)
        return;
    /* Jdot qd against d/dt (J qd) along the curve: equal in WORLD and LOCAL; in
       LOCAL_WORLD_ALIGNED the derivative is the classical acceleration, omega x pdot more */
    tu_fd_derivative(jqd_sample, c, 18, H_TIME, 6, djqd);
    double jd[3][6], vel[6], expect_jd[6], wxp[3];
    for (int r = 0; r < 3; r++) {
        TU_OK(mbd_frame_jacobian_dot_qd(m, d, c->q, c->qd, c->frame, refs[r], jd[r], vel));
        memcpy(expect_jd, djqd + 6 * r, sizeof expect_jd);
        if (refs[r] == MBD_REF_LOCAL_WORLD_ALIGNED) {
            tu_cross(wxp, jqd + 6 * r, jqd + 6 * r + 3);
            for (int k = 0; k < 3; k++)
                expect_jd[3 + k] -= wxp[k];
        }
        snprintf(what, sizeof what, "Jdot qd %s vs FD", ref_names[r]);
        CHECK(what, jd[r], expect_jd, 6, RTOL_FD);
        snprintf(what, sizeof what, "velocity of jacobian_dot_qd %s", ref_names[r]);
        CHECK(what, vel, jqd + 6 * r, 6, RTOL_EXACT);
    }
    /* Pinocchio's LOCAL_WORLD_ALIGNED: LOCAL's Jdot qd turned into world axes */
    double RF[9], turned[6], bias[6], bias_f[6];
    TU_OK(mbd_frame_pose(m, d, c->frame, RF, NULL));
    tu_mat3_vec(turned, RF, jd[1]);
    tu_mat3_vec(turned + 3, RF, jd[1] + 3);
    CHECK("Jdot qd LWA = R Jdot qd LOCAL", jd[2], turned, 6, RTOL_EXACT);
    /* the classical bias is the derivative of the LOCAL_WORLD_ALIGNED velocity */
    TU_OK(mbd_frame_classical_bias(m, d, c->q, c->qd, c->frame, MBD_AXES_WORLD, bias));
    CHECK("classical bias vs FD", bias, djqd + 12, 6, RTOL_FD);
    TU_OK(mbd_frame_classical_bias(m, d, c->q, c->qd, c->frame, MBD_AXES_BODY, bias_f));
    tu_mat3t_vec(turned, RF, bias);
    tu_mat3t_vec(turned + 3, RF, bias + 3);
    CHECK("classical bias in frame axes", bias_f, turned, 6, RTOL_EXACT);
    /* identities against the forward recursion */
    TU_OK(mbd_kinematics(m, d, c->q, c->qd, qdd));
    for (int r = 0; r < 3; r++) {
        double v[6], a[6], Jqdd[6], expect[6];
        TU_OK(mbd_frame_velocity(m, d, c->frame, refs[r], v));
        TU_OK(mbd_frame_acceleration(m, d, c->frame, refs[r], a));
        snprintf(what, sizeof what, "v = J qd %s", ref_names[r]);
        CHECK(what, v, jqd + 6 * r, 6, RTOL_EXACT);
        TU_OK(mbd_frame_jacobian(m, d, c->q, c->frame, refs[r], c->J));
        tu_matvec(Jqdd, c->J, qdd, 6, nv);
        for (int k = 0; k < 6; k++)
            expect[k] = Jqdd[k] + jd[r][k];
        snprintf(what, sizeof what, "a = J qdd + Jdot qd %s", ref_names[r]);
        /* mbd_frame_jacobian reset the workspace: the acceleration was read before */
        CHECK(what, a, expect, 6, RTOL_EXACT);
        TU_OK(mbd_kinematics(m, d, c->q, c->qd, qdd));
    }
    /* the classical acceleration is J qdd + the classical bias, in world and frame axes */
    double acl[6], aloc[6], Jqdd[6], expect[6];
    TU_OK(mbd_frame_jacobian(m, d, c->q, c->frame, MBD_REF_LOCAL_WORLD_ALIGNED, c->J));
    tu_matvec(Jqdd, c->J, qdd, 6, nv);
    TU_OK(mbd_kinematics(m, d, c->q, c->qd, qdd));
    TU_OK(mbd_frame_classical_acceleration(m, d, c->frame, MBD_AXES_WORLD, acl));
    TU_OK(mbd_frame_classical_acceleration(m, d, c->frame, MBD_AXES_BODY, aloc));
    for (int k = 0; k < 6; k++)
        expect[k] = Jqdd[k] + bias[k];
    CHECK("classical acceleration = J qdd + bias", acl, expect, 6, RTOL_EXACT);
    tu_mat3t_vec(turned, RF, acl);
    tu_mat3t_vec(turned + 3, RF, acl + 3);
    CHECK("classical acceleration in frame axes", aloc, turned, 6, 1e-15);
}

static void check_model(const mbd_model *m, unsigned seed, const char *label, int use_frames)
{
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    int nq = mbd_model_nq(m), nv = mbd_model_nv(m), nb = mbd_model_body_count(m);
    double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv), *qt = tu_alloc(nq);
    double *J = tu_alloc(6 * nv);
    unsigned s = seed;
    models_random_state(m, &s, q, qd, qdd);
    curve c = { m, d, q, qd, qt, J, -1, 0, NULL };
    char what[200];
    if (use_frames) {
        for (int f = 0; f < mbd_model_frame_count(m); f++) {
            c.frame = f;
            snprintf(what, sizeof what, "%s frame %d", label, f);
            check_frame(&c, qdd, what);
        }
    }
    /* body points: the point Jacobian against the pose of the point in the body's axes */
    double point[3];
    tu_uniform_vec(&s, point, 3, -0.5, 0.5);
    c.frame = -1;
    c.point = point;
    for (int b = 0; b < nb; b += 1 + nb / 6) {
        c.body = b;
        snprintf(what, sizeof what, "%s point on body %d", label, b);
        check_frame(&c, qdd, what);
    }
    free(q);
    free(qd);
    free(qdd);
    free(qt);
    free(J);
    mbd_data_free(d);
}

static void test_random_all_joints(void **state)
{
    (void)state;
    static const int sizes[] = { 1, 2, 4, 7, 12, 20 };
    for (int k = 0; k < 6; k++)
        for (int root = 0; root < 3; root++) {
            unsigned seed = 100u + 31u * (unsigned)(3 * k + root);
            mbd_model *m = random_model(sizes[k], seed, root);
            char label[96];
            snprintf(label, sizeof label, "[all joints, %d bodies, root %s, seed %u]", sizes[k],
                     root == 0 ? "random" : root == 1 ? "floating" : "free", seed);
            check_model(m, seed + 1u, label, 1);
            mbd_model_free(m);
        }
}

/* the library's standard cases: body-point Jacobians */
static void test_standard_cases(void **state)
{
    (void)state;
    for (int k = 0; k < tu_case_count(); k += 3) {
        tu_case c;
        mbd_model *m;
        mbd_data *d;
        tu_case_build(k, &c, &m, &d);
        mbd_data_free(d);
        check_model(m, c.seed + 5u, c.label, 0);
        mbd_model_free(m);
    }
}

/* J^T [n; f] is the generalised force of a wrench at the frame's origin: mbd_inverse_dynamics
 * with the wrench as a load gives tau - J^T w (loads enter as -J^T F), every joint type */
static void test_transpose_is_load(void **state)
{
    (void)state;
    for (int root = 0; root < 3; root++) {
        mbd_model *m = random_model(8, 300u + (unsigned)root, root);
        mbd_data *d = mbd_data_create(m);
        int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
        double *q = tu_alloc(nq), *qd = tu_alloc(nv), *J = tu_alloc(6 * nv);
        double *t0 = tu_alloc(nv), *t1 = tu_alloc(nv), *jt = tu_alloc(nv);
        unsigned s = 41u + (unsigned)root;
        models_random_state(m, &s, q, qd, NULL);
        for (int f = 0; f < NFRAMES - 1; f++) {
            double R[9], p[3], w[6];
            TU_OK(mbd_frame_jacobian(m, d, q, f, MBD_REF_LOCAL_WORLD_ALIGNED, J));
            TU_OK(mbd_frame_pose(m, d, f, R, p));
            tu_uniform_vec(&s, w, 6, -2.0, 2.0);
            mbd_load L;
            memset(&L, 0, sizeof L);
            L.body = mbd_frame_body(m, f);
            L.point_axes = MBD_AXES_WORLD;
            memcpy(L.point, p, sizeof p);
            L.vector_axes = MBD_AXES_WORLD;
            memcpy(L.torque, w, 3 * sizeof *w);
            memcpy(L.force, w + 3, 3 * sizeof *w);
            TU_OK(mbd_inverse_dynamics(m, d, q, qd, NULL, NULL, 0, t0));
            TU_OK(mbd_inverse_dynamics(m, d, q, qd, NULL, &L, 1, t1));
            for (int j = 0; j < nv; j++) {
                jt[j] = 0.0;
                for (int r = 0; r < 6; r++)
                    jt[j] += J[r * nv + j] * w[r];
                t1[j] = t0[j] - t1[j];
            }
            TU_ASSERT_CLOSE("J^T w = tau(no load) - tau(load)", jt, t1, nv, RTOL_EXACT, 1.0);
        }
        free(q);
        free(qd);
        free(J);
        free(t0);
        free(t1);
        free(jt);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

/* a point Jacobian is the Jacobian of a frame with the body's axes at that point */
static void test_point_is_frame(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    unsigned s = 7u;
    for (int i = 0; i < 5; i++) {
        mbd_body_def b = mbd_body_default();
        b.parent = i - 1;
        b.joint = i == 0 ? MBD_JOINT_FREE : i == 2 ? MBD_JOINT_SPHERICAL : MBD_JOINT_REVOLUTE;
        tu_uniform_vec(&s, b.axis, 3, 0.2, 1.0);
        tu_uniform_vec(&s, b.pos, 3, -0.3, 0.3);
        b.mass = 1.0;
        b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.05;
        TU_OK(mbd_model_add_body(m, &b, NULL));
    }
    const double P[3] = { 0.2, -0.1, 0.3 };
    TU_OK(mbd_model_add_frame(m, 4, P, NULL, "p", NULL));
    TU_OK(mbd_model_finalize(m));
    mbd_data *d = mbd_data_create(m);
    int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
    double *q = tu_alloc(nq), *qd = tu_alloc(nv), *J1 = tu_alloc(6 * nv), *J2 = tu_alloc(6 * nv);
    models_random_state(m, &s, q, qd, NULL);
    for (int r = 0; r < 3; r++) {
        TU_OK(mbd_frame_jacobian(m, d, q, 0, refs[r], J1));
        TU_OK(mbd_point_jacobian(m, d, NULL, 4, P, refs[r], J2));   /* q NULL: the same q */
        TU_ASSERT_CLOSE("point Jacobian = frame Jacobian", J1, J2, 6 * nv, 0.0, 1.0);
        double a1[6], a2[6], v1[6], v2[6];
        TU_OK(mbd_frame_jacobian_dot_qd(m, d, q, qd, 0, refs[r], a1, v1));
        TU_OK(mbd_point_jacobian_dot_qd(m, d, q, qd, 4, P, refs[r], a2, v2));
        TU_ASSERT_CLOSE("point Jdot qd = frame Jdot qd", a1, a2, 6, 0.0, 1.0);
        TU_ASSERT_CLOSE("point velocity = frame velocity", v1, v2, 6, 0.0, 1.0);
    }
    free(q);
    free(qd);
    free(J1);
    free(J2);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* planar two-link arm about z: J by hand */
static void test_two_link_by_hand(void **state)
{
    (void)state;
    const double L1 = 0.7, L2 = 0.4;
    mbd_model *m = mbd_model_create();
    mbd_body_def b = mbd_body_default();
    b.joint = MBD_JOINT_REVOLUTE;
    b.mass = 1.0;
    b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.01;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    b.parent = 0;
    b.pos[0] = L1;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    const double tip[3] = { L2, 0.0, 0.0 }, tb[3] = { 0.0, 0.0, 0.5 };
    TU_OK(mbd_model_add_frame(m, 1, tip, tb, "tip", NULL));
    TU_OK(mbd_model_finalize(m));
    mbd_data *d = mbd_data_create(m);
    const double q[2] = { 0.3, -1.1 };
    double J[12];
    const double s1 = sin(q[0]), c1 = cos(q[0]), s12 = sin(q[0] + q[1]), c12 = cos(q[0] + q[1]);
    TU_OK(mbd_frame_jacobian(m, d, q, 0, MBD_REF_LOCAL_WORLD_ALIGNED, J));
    const double lwa[12] = { 0, 0, 0, 0, 1, 1,
                             -L1 * s1 - L2 * s12, -L2 * s12, L1 * c1 + L2 * c12, L2 * c12, 0, 0 };
    TU_ASSERT_CLOSE("two-link LWA", J, lwa, 12, 1e-15, 1.0);
    /* WORLD: the linear rows at the world origin are the joints' own, -w x 0 + (p_joint x w) */
    TU_OK(mbd_frame_jacobian(m, d, q, 0, MBD_REF_WORLD, J));
    const double world[12] = { 0, 0, 0, 0, 1, 1, 0, L1 * s1, 0, -L1 * c1, 0, 0 };
    TU_ASSERT_CLOSE("two-link WORLD", J, world, 12, 1e-15, 1.0);
    /* LOCAL: the frame is turned by q1 + q2 + 0.5 about z */
    TU_OK(mbd_frame_jacobian(m, d, q, 0, MBD_REF_LOCAL, J));
    const double a = q[0] + q[1] + 0.5, ca = cos(a), sa = sin(a);
    double local[12] = { 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 0, 0 };
    for (int j = 0; j < 2; j++) {
        local[6 + j] = ca * lwa[6 + j] + sa * lwa[8 + j];
        local[8 + j] = -sa * lwa[6 + j] + ca * lwa[8 + j];
    }
    TU_ASSERT_CLOSE("two-link LOCAL", J, local, 12, 1e-15, 1.0);
    /* the tip's classical bias is its centripetal acceleration,
       -(q1d)^2 L1 e1 - (q1d + q2d)^2 L2 e12; Jdot qd of LOCAL_WORLD_ALIGNED lacks omega x pdot */
    const double qd[2] = { 0.8, -0.3 };
    double jd[6], bias[6], v[6];
    TU_OK(mbd_frame_classical_bias(m, d, q, qd, 0, MBD_AXES_WORLD, bias));
    const double w1 = qd[0], w12 = qd[0] + qd[1];
    const double expect[6] = { 0, 0, 0, -w1 * w1 * L1 * c1 - w12 * w12 * L2 * c12,
                               -w1 * w1 * L1 * s1 - w12 * w12 * L2 * s12, 0 };
    TU_ASSERT_CLOSE("two-link classical bias", bias, expect, 6, 1e-15, 1.0);
    TU_OK(mbd_frame_jacobian_dot_qd(m, d, q, qd, 0, MBD_REF_LOCAL_WORLD_ALIGNED, jd, v));
    const double pdot[3] = { -w1 * L1 * s1 - w12 * L2 * s12, w1 * L1 * c1 + w12 * L2 * c12, 0 };
    double spatial[6] = { 0, 0, 0, expect[3] + w12 * pdot[1], expect[4] - w12 * pdot[0], 0 };
    TU_ASSERT_CLOSE("two-link velocity", v + 3, pdot, 3, 1e-15, 1.0);
    TU_ASSERT_CLOSE("two-link Jdot qd LWA", jd, spatial, 6, 1e-15, 1.0);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* centre of mass: Jc qd against the derivative of the centre of mass, and Jc against the
 * mass-weighted point Jacobians of the bodies' centres of mass */
static void test_com_jacobian(void **state)
{
    (void)state;
    for (int root = 0; root < 3; root++) {
        mbd_model *m = random_model(9, 900u + (unsigned)root, root);
        mbd_data *d = mbd_data_create(m);
        int nq = mbd_model_nq(m), nv = mbd_model_nv(m), nb = mbd_model_body_count(m);
        double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qt = tu_alloc(nq);
        double *Jc = tu_alloc(3 * nv), *Jp = tu_alloc(6 * nv), *sum = tu_alloc(3 * nv);
        unsigned s = 77u + (unsigned)root;
        models_random_state(m, &s, q, qd, NULL);
        double com[3], com2[3], mass = 0.0;
        TU_OK(mbd_center_of_mass_jacobian(m, d, q, com, Jc));
        TU_OK(mbd_center_of_mass(m, d, q, com2, &mass));
        TU_ASSERT_CLOSE("com", com, com2, 3, 1e-14, 1.0);
        for (int b = 0; b < nb; b++) {
            mbd_body_def def;
            TU_OK(mbd_body_def_get(m, b, &def));
            TU_OK(mbd_point_jacobian(m, d, q, b, def.com, MBD_REF_LOCAL_WORLD_ALIGNED, Jp));
            for (int k = 0; k < 3 * nv; k++)
                sum[k] += def.mass / mass * Jp[3 * nv + k];
        }
        TU_ASSERT_CLOSE("Jc = sum m_i J_ci / M", Jc, sum, 3 * nv, RTOL_EXACT, 1.0);
        /* derivative of the centre of mass along q (+) t qd */
        double cp[3], cm[3], h = H_TIME, cd[3], jqd[3];
        TU_OK(mbd_integrate_configuration(m, q, qd, h, qt));
        TU_OK(mbd_center_of_mass(m, d, qt, cp, NULL));
        TU_OK(mbd_integrate_configuration(m, q, qd, -h, qt));
        TU_OK(mbd_center_of_mass(m, d, qt, cm, NULL));
        double cp2[3], cm2[3];
        TU_OK(mbd_integrate_configuration(m, q, qd, 2 * h, qt));
        TU_OK(mbd_center_of_mass(m, d, qt, cp2, NULL));
        TU_OK(mbd_integrate_configuration(m, q, qd, -2 * h, qt));
        TU_OK(mbd_center_of_mass(m, d, qt, cm2, NULL));
        for (int k = 0; k < 3; k++)
            cd[k] = (8.0 * (cp[k] - cm[k]) - (cp2[k] - cm2[k])) / (12.0 * h);
        tu_matvec(jqd, Jc, qd, 3, nv);
        TU_ASSERT_CLOSE("Jc qd vs FD", jqd, cd, 3, RTOL_FD, 1.0);
        free(q);
        free(qd);
        free(qt);
        free(Jc);
        free(Jp);
        free(sum);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

static void test_errors(void **state)
{
    (void)state;
    mbd_model *m = random_model(3, 5u, 0);
    mbd_data *d = mbd_data_create(m);
    int nv = mbd_model_nv(m), nq = mbd_model_nq(m);
    double *J = tu_alloc(6 * nv), *q = tu_alloc(nq), *qd = tu_alloc(nv), v[6];
    models_random_state(m, &(unsigned){ 3u }, q, qd, NULL);
    /* no configuration yet */
    assert_int_equal(mbd_frame_jacobian(m, d, NULL, 0, MBD_REF_WORLD, J), MBD_ERR_MISUSE);
    assert_int_equal(mbd_frame_jacobian(m, d, q, 0, (mbd_reference_frame)7, J), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "ref"));
    assert_int_equal(mbd_frame_jacobian(m, d, q, 99, MBD_REF_WORLD, J), MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_frame_jacobian(m, d, q, 0, MBD_REF_WORLD, NULL), MBD_ERR_NULL);
    assert_int_equal(mbd_point_jacobian(m, d, q, 9, v, MBD_REF_WORLD, J), MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_point_jacobian(m, d, q, 0, NULL, MBD_REF_WORLD, J), MBD_ERR_NULL);
    assert_int_equal(mbd_frame_jacobian_dot_qd(m, d, q, NULL, 0, MBD_REF_WORLD, v, NULL),
                     MBD_ERR_NULL);
    qd[0] = NAN;
    assert_int_equal(mbd_frame_jacobian_dot_qd(m, d, q, qd, 0, MBD_REF_WORLD, v, NULL),
                     MBD_ERR_NONFINITE);
    /* velocities need mbd_kinematics; a Jacobian call invalidates it */
    TU_OK(mbd_frame_jacobian(m, d, q, 0, MBD_REF_WORLD, J));
    assert_int_equal(mbd_frame_velocity(m, d, 0, MBD_REF_WORLD, v), MBD_ERR_MISUSE);
    TU_OK(mbd_kinematics(m, d, q, NULL, NULL));
    TU_OK(mbd_frame_velocity(m, d, 0, MBD_REF_WORLD, v));
    assert_int_equal(mbd_frame_classical_acceleration(m, d, 0, (mbd_axes)5, v), MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_center_of_mass_jacobian(m, d, q, NULL, NULL), MBD_ERR_NULL);
    free(J);
    free(q);
    free(qd);
    mbd_data_free(d);
    mbd_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_link_by_hand),
        cmocka_unit_test(test_point_is_frame),
        cmocka_unit_test(test_random_all_joints),
        cmocka_unit_test(test_standard_cases),
        cmocka_unit_test(test_com_jacobian),
        cmocka_unit_test(test_transpose_is_load),
        cmocka_unit_test(test_errors),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
