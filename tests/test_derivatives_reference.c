/*
 * test_derivatives_reference.c - the analytic derivatives of inverse dynamics, of the base
 * wrench and of forward dynamics against two references that share nothing with the
 * library's recursive derivative algorithm:
 *
 * 1. The H-drive's closed form (examples/hdrive/gen_closed_form.py): SymPy differentiates
 *    Lagrange's lambda(q, qd, qdd) and the base wrench of the three bodies' momentum
 *    balance with respect to q and qd. The closed form's coordinates are the library's
 *    (eq 23: the platform's floating joint is x, y, z then the Tait-Bryan angles; the beam's
 *    y_LM, the arm's phi_RM), lambda is tau (tests/test_hdrive.c) and its base wrench is
 *    mbd_base_wrench's (world axes about the world origin, [torque; force]), so the
 *    matrices compare entry for entry, on random states and parameter sets, to 1e-10.
 *
 * 2. Complex-step differentiation of a textbook RNEA written here in double complex:
 *    d f / d x_j = Im f(x + i h e_j) / h with h = 1e-30 involves no subtraction, so it is
 *    the derivative to rounding. The reference knows only 1-DOF joints (revolute, prismatic,
 *    helical) and a body-axes rotation: a spherical joint is three revolute joints about
 *    x, y', z'', a floating joint three prismatic then those three (massless bodies in
 *    between), a free joint three prismatic then the rotation R(quaternion), perturbed as
 *    R (1 + i h [e_k]x): the tangent convention of mbd_derivatives.h (a turn about the body's
 *    own axis k). Both the library model and the reference are built from one table of
 *    bodies. Loads of all four axes combinations are held as mbd_derivatives.h says: a
 *    world point or vector reaches body axes through the (perturbed) pose, a body one does
 *    not move. On random trees of every joint type with fixed and floating or free roots,
 *    with up to four loads: tau and the base wrench (the real parts) to 1e-12, dtau/dq,
 *    dtau/dqd, dw/dq, dw/dqd and the load derivatives (mbd_load_derivatives) to 1e-13, and
 *    forward dynamics' dqdd/dq, dqdd/dqd, dqdd/dtau (the reference solves its
 *    complex M qdd = tau - h; its rounding grows with M's condition number) to 1e-10, all
 *    relative to max(1, the largest entry): a matrix that is zero but for rounding (a
 *    single revolute joint's dtau/dqd) has no scale of its own.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hdrive/hdrive.h"
#include "mbd.h"
#include "mbd_derivatives.h"
#include "testutil.h"

#define PI 3.14159265358979323846

/* ======================= 1. the H-drive's closed-form derivatives ======================= */

#define NQ HDRIVE_NQ

/* a random state: tilted, displaced and moving platform, any beam and arm position */
static void hdrive_random_state(uint64_t *rng, double q[NQ], double qd[NQ], double qdd[NQ])
{
    for (int i = 0; i < 3; i++) {
        q[i] = tu_xorshift_uniform(rng, -0.3, 0.3);
        qd[i] = tu_xorshift_uniform(rng, -1.0, 1.0);
        qdd[i] = tu_xorshift_uniform(rng, -5.0, 5.0);
    }
    q[3] = tu_xorshift_uniform(rng, -0.6, 0.6);
    q[4] = tu_xorshift_uniform(rng, -0.6, 0.6);
    q[5] = tu_xorshift_uniform(rng, -PI, PI);
    q[6] = tu_xorshift_uniform(rng, -0.12, 0.12);
    q[7] = tu_xorshift_uniform(rng, -PI, PI);
    for (int i = 3; i < NQ; i++) {
        qd[i] = tu_xorshift_uniform(rng, -2.0, 2.0);
        qdd[i] = tu_xorshift_uniform(rng, -10.0, 10.0);
    }
    qd[6] = tu_xorshift_uniform(rng, -1.0, 1.0);
}

/* random symmetric inertia whose principal moments obey the triangle inequality */
static void random_inertia(uint64_t *rng, double J[9], double lo, double hi)
{
    const double a = tu_xorshift_uniform(rng, lo, hi), b = tu_xorshift_uniform(rng, lo, hi);
    const double c = tu_xorshift_uniform(rng, fabs(a - b) + 0.01 * lo, a + b);
    double R[9];
    tu_tait_bryan(R, tu_xorshift_uniform(rng, -PI, PI), tu_xorshift_uniform(rng, -1.5, 1.5),
                  tu_xorshift_uniform(rng, -PI, PI));
    const double D[3] = {a, b, c};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j <= i; j++) {
            double s = 0.0;
            for (int k = 0; k < 3; k++)
                s += R[3 * i + k] * D[k] * R[3 * j + k];
            J[3 * i + j] = J[3 * j + i] = s;   /* exactly symmetric */
        }
}

static void hdrive_random_params(uint64_t *rng, hdrive_params *p)
{
    hdrive_default_params(p);
    p->m1 = tu_xorshift_uniform(rng, 1.0, 5.0);
    p->m2 = tu_xorshift_uniform(rng, 0.3, 2.0);
    p->m3 = tu_xorshift_uniform(rng, 0.05, 0.5);
    random_inertia(rng, p->J1, 1e-4, 5e-3);
    random_inertia(rng, p->J2, 1e-4, 5e-3);
    random_inertia(rng, p->J3, 1e-4, 5e-3);
    double *vecs[5] = {p->r1lcl, p->r21, p->r2lcl, p->r32, p->r3lcl};
    for (int v = 0; v < 5; v++)
        for (int i = 0; i < 3; i++)
            vecs[v][i] = tu_xorshift_uniform(rng, -0.08, 0.08);
    p->gravity = tu_xorshift_uniform(rng, 5.0, 15.0);
}

/* lambda along q + t e_j (qd_dir 0) or qd + t e_j (qd_dir 1), for finite differences */
typedef struct lambda_curve {
    const hdrive_params *p;
    const double *q, *qd, *qdd;
    int j, qd_dir;
} lambda_curve;

static void lambda_along(void *ctx, double t, double *out)
{
    const lambda_curve *c = ctx;
    double q[NQ], qd[NQ];
    memcpy(q, c->q, sizeof q);
    memcpy(qd, c->qd, sizeof qd);
    (c->qd_dir ? qd : q)[c->j] += t;
    hdrive_closed_form_lambda(c->p, q, qd, c->qdd, out);
}

static int hdrive_check_state(const mbd_model *m, mbd_data *d, const hdrive_params *p,
                              const double q[NQ], const double qd[NQ], const double qdd[NQ])
{
    double dq[NQ * NQ], dqd[NQ * NQ], cdq[NQ * NQ], cdqd[NQ * NQ];
    double wq[6 * NQ], wqd[6 * NQ], cwq[6 * NQ], cwqd[6 * NQ];
    double tau[NQ], lam[NQ], w[6], cw[6];
    int ok = 1;

    TU_OK(mbd_inverse_dynamics_derivatives(m, d, q, qd, qdd, NULL, 0, dq, dqd));
    hdrive_closed_form_lambda_derivatives(p, q, qd, qdd, cdq, cdqd);
    ok &= tu_close("H-drive dtau/dq vs closed form", dq, cdq, NQ * NQ, 1e-10, 1e-12);
    ok &= tu_close("H-drive dtau/dqd vs closed form", dqd, cdqd, NQ * NQ, 1e-10, 1e-12);

    TU_OK(mbd_base_wrench_derivatives(m, d, q, qd, qdd, NULL, 0, wq, wqd));
    hdrive_closed_form_base_wrench_derivatives(p, q, qd, qdd, cwq, cwqd);
    ok &= tu_close("H-drive dw/dq vs closed form", wq, cwq, 6 * NQ, 1e-10, 1e-12);
    ok &= tu_close("H-drive dw/dqd vs closed form", wqd, cwqd, 6 * NQ, 1e-10, 1e-12);

    /* the closed forms themselves: the momentum balance's wrench is the library's, and its
     * force is Lagrange's lambda for x, y, z (two derivations in one generated file) */
    TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, tau));
    TU_OK(mbd_base_wrench(m, d, NULL, w));
    hdrive_closed_form_base_wrench(p, q, qd, qdd, cw);
    hdrive_closed_form_lambda(p, q, qd, qdd, lam);
    ok &= tu_close("H-drive base wrench vs closed form", w, cw, 6, 1e-10, 1e-12);
    ok &= tu_close("H-drive closed form: wrench force = lambda xyz", cw + 3, lam, 3, 1e-12,
                   1e-12);
    return ok;
}

static void test_hdrive_closed_form_derivatives(void **state)
{
    (void)state;
    uint64_t rng = 0x5eed0019u;
    int failures = 0;
    for (int set = 0; set < 41; set++) {
        hdrive_params p;
        if (set == 0)
            hdrive_default_params(&p);
        else
            hdrive_random_params(&rng, &p);
        mbd_model *m = NULL;
        assert_true(hdrive_build_model(&p, &m) >= 0);
        assert_non_null(m);
        mbd_data *d = mbd_data_create(m);
        assert_non_null(d);
        const int nstates = set == 0 ? 400 : 10;
        for (int k = 0; k < nstates; k++) {
            double q[NQ], qd[NQ], qdd[NQ];
            hdrive_random_state(&rng, q, qd, qdd);
            failures += !hdrive_check_state(m, d, &p, q, qd, qdd);
        }
        mbd_data_free(d);
        mbd_model_free(m);
    }
    assert_int_equal(failures, 0);
}

/* The generated derivatives are those of the generated lambda: 6th-order central
 * differences of hdrive_closed_form_lambda (a check of the generator's differentiation
 * alone, independent of the library). */
static void test_hdrive_closed_form_self_consistent(void **state)
{
    (void)state;
    uint64_t rng = 0x5eed0020u;
    hdrive_params p;
    hdrive_default_params(&p);
    for (int k = 0; k < 40; k++) {
        double q[NQ], qd[NQ], qdd[NQ], cdq[NQ * NQ], cdqd[NQ * NQ], col[NQ];
        double fdq[NQ * NQ], fdqd[NQ * NQ];
        hdrive_random_state(&rng, q, qd, qdd);
        hdrive_closed_form_lambda_derivatives(&p, q, qd, qdd, cdq, cdqd);
        for (int dir = 0; dir < 2; dir++)
            for (int j = 0; j < NQ; j++) {
                lambda_curve c = {&p, q, qd, qdd, j, dir};
                tu_fd_derivative(lambda_along, &c, NQ, 1e-3, 6, col);
                for (int i = 0; i < NQ; i++)
                    (dir ? fdqd : fdq)[NQ * i + j] = col[i];
            }
        TU_ASSERT_CLOSE("closed form dlambda/dq vs its differences", cdq, fdq, NQ * NQ, 1e-7,
                        1e-12);
        TU_ASSERT_CLOSE("closed form dlambda/dqd vs its differences", cdqd, fdqd, NQ * NQ,
                        1e-7, 1e-12);
    }
}

/* ======================= 2. complex step on a textbook RNEA ============================= */

typedef double complex cplx;

#define MAXT 14            /* bodies in a table */
#define MAXR (6 * MAXT)    /* reference bodies */
#define MAXV (6 * MAXT)    /* DOFs */
#define CS_STEP 1e-30

/* ---- the description both are built from ---------------------------------------------- */

typedef struct tree_body {
    int parent;            /* table index, -1: world */
    mbd_joint_type joint;
    double axis[3], pitch;
    double pos[3], tait_bryan[3];
    double mass, com[3], inertia[9];
} tree_body;

typedef struct tree {
    int n;
    tree_body b[MAXT];
    double gravity[3];
} tree;

static mbd_model *build_library_model(const tree *t)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    TU_OK(mbd_model_set_gravity(m, t->gravity));
    for (int i = 0; i < t->n; i++) {
        const tree_body *b = &t->b[i];
        mbd_body_def d = mbd_body_default();
        d.parent = b->parent < 0 ? MBD_WORLD : b->parent;
        d.joint = b->joint;
        memcpy(d.axis, b->axis, sizeof d.axis);
        d.pitch = b->pitch;
        memcpy(d.pos, b->pos, sizeof d.pos);
        memcpy(d.tait_bryan, b->tait_bryan, sizeof d.tait_bryan);
        d.mass = b->mass;
        memcpy(d.com, b->com, sizeof d.com);
        memcpy(d.inertia, b->inertia, sizeof d.inertia);
        int id;
        TU_OK(mbd_model_add_body(m, &d, &id));
        assert_int_equal(id, i);
    }
    TU_OK(mbd_model_finalize(m));
    return m;
}

/* ---- the reference: 1-DOF joints and a body-axes rotation ------------------------------- */

enum { REF_FIXED, REF_REVOLUTE, REF_PRISMATIC, REF_HELICAL, REF_ROTATION };

typedef struct ref_body {
    int parent;            /* reference body, -1: world */
    int kind;
    double axis[3], pitch; /* unit axis, joint frame = body frame components */
    double pos[3], RT[9];  /* joint frame in the parent: origin, axes as columns */
    double mass, h[3], Io[9];   /* mass, first moment and inertia about the body origin */
    int dof;               /* its first DOF (three for REF_ROTATION) */
    int qi;                /* its coordinate in the library's q (the quaternion's first) */
} ref_body;

typedef struct ref_tree {
    int n, nv;
    ref_body b[MAXR];
    int of_body[MAXT];     /* the reference body carrying table body i's mass */
    double gravity[3];
} ref_tree;

/* the reference's configuration: one coordinate per 1-DOF body, a rotation per REF_ROTATION */
typedef struct ref_config {
    cplx x[MAXR];
    cplx R[MAXR][9];
} ref_config;

#define MAXL 4

/* loads as mbd_load, the vectors complex (for the step along them) */
typedef struct ref_loads {
    int n;
    const mbd_load *lib;      /* body, axes and point of each */
    cplx force[MAXL][3], torque[MAXL][3];
} ref_loads;

static int ref_add(ref_tree *r, int parent, int kind, const double axis[3], double pitch,
                   const double pos[3], const double RT[9], int dof, int qi)
{
    assert_true(r->n < MAXR);
    ref_body *b = &r->b[r->n];
    static const double zero[3] = {0, 0, 0}, eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    memset(b, 0, sizeof *b);
    b->parent = parent;
    b->kind = kind;
    if (axis)
        memcpy(b->axis, axis, sizeof b->axis);
    b->pitch = pitch;
    memcpy(b->pos, pos ? pos : zero, sizeof b->pos);
    memcpy(b->RT, RT ? RT : eye, sizeof b->RT);
    b->dof = dof;
    b->qi = qi;
    return r->n++;
}

/* the reference tree of a table: each table body's joint spelled out in 1-DOF joints */
static void build_reference(const tree *t, const mbd_model *m, ref_tree *r)
{
    static const double ex[3] = {1, 0, 0}, ey[3] = {0, 1, 0}, ez[3] = {0, 0, 1};
    const double *e[3] = {ex, ey, ez};
    int *last = r->of_body;
    memset(r, 0, sizeof *r);
    memcpy(r->gravity, t->gravity, sizeof r->gravity);
    r->nv = mbd_model_nv(m);
    for (int i = 0; i < t->n; i++) {
        const tree_body *b = &t->b[i];
        const int parent = b->parent < 0 ? -1 : last[b->parent];
        const int va = mbd_body_dof_address(m, i), qa = mbd_body_q_address(m, i);
        double RT[9];
        tu_tait_bryan(RT, b->tait_bryan[0], b->tait_bryan[1], b->tait_bryan[2]);
        int k = -1;
        switch (b->joint) {
        case MBD_JOINT_FIXED:
            k = ref_add(r, parent, REF_FIXED, NULL, 0, b->pos, RT, -1, -1);
            break;
        case MBD_JOINT_REVOLUTE:
            k = ref_add(r, parent, REF_REVOLUTE, b->axis, 0, b->pos, RT, va, qa);
            break;
        case MBD_JOINT_PRISMATIC:
            k = ref_add(r, parent, REF_PRISMATIC, b->axis, 0, b->pos, RT, va, qa);
            break;
        case MBD_JOINT_HELICAL:
            k = ref_add(r, parent, REF_HELICAL, b->axis, b->pitch, b->pos, RT, va, qa);
            break;
        case MBD_JOINT_SPHERICAL:   /* turns about x, y', z'' */
            k = ref_add(r, parent, REF_REVOLUTE, ex, 0, b->pos, RT, va, qa);
            k = ref_add(r, k, REF_REVOLUTE, ey, 0, NULL, NULL, va + 1, qa + 1);
            k = ref_add(r, k, REF_REVOLUTE, ez, 0, NULL, NULL, va + 2, qa + 2);
            break;
        case MBD_JOINT_FLOATING:    /* x, y, z along the joint frame's axes, then the turns */
        case MBD_JOINT_FREE:
            k = parent;
            for (int a = 0; a < 3; a++)
                k = ref_add(r, k, REF_PRISMATIC, e[a], 0, a == 0 ? b->pos : NULL,
                            a == 0 ? RT : NULL, va + a, qa + a);
            if (b->joint == MBD_JOINT_FREE)
                k = ref_add(r, k, REF_ROTATION, NULL, 0, NULL, NULL, va + 3, qa + 3);
            else
                for (int a = 0; a < 3; a++)
                    k = ref_add(r, k, REF_REVOLUTE, e[a], 0, NULL, NULL, va + 3 + a,
                                qa + 3 + a);
            break;
        default:
            fail_msg("joint type %d not in the reference", (int)b->joint);
        }
        /* the mass on the last one: inertia about the body origin, I_o = I_c + m ([c]x)^T [c]x */
        ref_body *rb = &r->b[k];
        const double *c = b->com;
        const double cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
        rb->mass = b->mass;
        for (int a = 0; a < 3; a++) {
            rb->h[a] = b->mass * c[a];
            for (int bb = 0; bb < 3; bb++)
                rb->Io[3 * a + bb] = b->inertia[3 * a + bb]
                                     + b->mass * ((a == bb ? cc : 0.0) - c[a] * c[bb]);
        }
        last[i] = k;
    }
}

/* R of a unit quaternion (w, x, y, z): body axes in the joint frame */
static void quaternion_matrix(double R[9], const double *qt)
{
    const double w = qt[0], x = qt[1], y = qt[2], z = qt[3];
    const double M[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                         2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                         2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
    memcpy(R, M, sizeof M);
}

/* The configuration at q (+) step e_j, the tangent convention: q_j + step for the 1-DOF
 * coordinates (all of them are partial derivatives, the Tait-Bryan angles included), R (1 +
 * step [e_k]x) for the k-th turn of a free joint (second order in step is below rounding
 * for step = i 1e-30). j = -1: no step. */
static void ref_configure(const ref_tree *r, const double *q, int j, cplx step, ref_config *c)
{
    for (int i = 0; i < r->n; i++) {
        const ref_body *b = &r->b[i];
        if (b->kind == REF_FIXED)
            continue;
        if (b->kind != REF_ROTATION) {
            c->x[i] = q[b->qi] + (b->dof == j ? step : 0.0);
            continue;
        }
        double R[9];
        quaternion_matrix(R, q + b->qi);
        for (int a = 0; a < 9; a++)
            c->R[i][a] = R[a];
        const int k = j - b->dof;
        if (k < 0 || k > 2)
            continue;
        /* R [e_k]x: column a of [e_k]x is e_k x e_a */
        for (int row = 0; row < 3; row++)
            for (int a = 0; a < 3; a++) {
                const int b1 = (k + 1) % 3, b2 = (k + 2) % 3;
                /* (e_k x e_a) = e_b2 if a == b1, -e_b1 if a == b2, else 0 */
                const double v = a == b1 ? R[3 * row + b2] : a == b2 ? -R[3 * row + b1] : 0.0;
                c->R[i][3 * row + a] += step * v;
            }
    }
}

/* ---- complex 3-vector algebra ----------------------------------------------------------- */

static void c_cross(cplx o[3], const cplx a[3], const cplx b[3])
{
    const cplx t[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                       a[0] * b[1] - a[1] * b[0]};
    memcpy(o, t, sizeof t);
}

static void c_matvec(cplx o[3], const cplx A[9], const cplx v[3])
{
    const cplx t[3] = {A[0] * v[0] + A[1] * v[1] + A[2] * v[2],
                       A[3] * v[0] + A[4] * v[1] + A[5] * v[2],
                       A[6] * v[0] + A[7] * v[1] + A[8] * v[2]};
    memcpy(o, t, sizeof t);
}

static void c_matTvec(cplx o[3], const cplx A[9], const cplx v[3])
{
    const cplx t[3] = {A[0] * v[0] + A[3] * v[1] + A[6] * v[2],
                       A[1] * v[0] + A[4] * v[1] + A[7] * v[2],
                       A[2] * v[0] + A[5] * v[1] + A[8] * v[2]};
    memcpy(o, t, sizeof t);
}

/* spatial motion cross product [w; v] x [w2; v2] and force cross product [w; v] x* [n; f] */
static void c_crm(cplx o[6], const cplx m[6], const cplx u[6])
{
    cplx a[3], b[3], c[3];
    c_cross(a, m, u);
    c_cross(b, m, u + 3);
    c_cross(c, m + 3, u);
    for (int k = 0; k < 3; k++) {
        o[k] = a[k];
        o[3 + k] = b[k] + c[k];
    }
}

static void c_crf(cplx o[6], const cplx m[6], const cplx f[6])
{
    cplx a[3], b[3], c[3];
    c_cross(a, m, f);
    c_cross(b, m + 3, f + 3);
    c_cross(c, m, f + 3);
    for (int k = 0; k < 3; k++) {
        o[k] = a[k] + b[k];
        o[3 + k] = c[k];
    }
}

/* the spatial inertia (about the body origin) times [w; v]: [I_o w + h x v; m v - h x w] */
static void c_inertia(cplx o[6], const ref_body *b, const cplx v[6])
{
    const cplx h[3] = {b->h[0], b->h[1], b->h[2]};
    cplx Iw[3], hv[3], hw[3];
    for (int k = 0; k < 3; k++)
        Iw[k] = b->Io[3 * k] * v[0] + b->Io[3 * k + 1] * v[1] + b->Io[3 * k + 2] * v[2];
    c_cross(hv, h, v + 3);
    c_cross(hw, h, v);
    for (int k = 0; k < 3; k++) {
        o[k] = Iw[k] + hv[k];
        o[3 + k] = b->mass * v[3 + k] - hw[k];
    }
}

/* The body's transform from its parent: E (parent -> body components) and r (the body
 * origin in parent coordinates). Body frame = joint frame moved by the joint: R = RT RJ,
 * origin pos + RT rJ. */
static void ref_transform(const ref_body *b, const ref_config *c, int i, cplx E[9], cplx r[3])
{
    cplx RJ[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, rJ[3] = {0, 0, 0};
    const double *a = b->axis;
    if (b->kind == REF_REVOLUTE || b->kind == REF_HELICAL) {
        /* Rodrigues: 1 + sin q [a]x + (1 - cos q) [a]x^2 */
        const cplx s = csin(c->x[i]), v = 1.0 - ccos(c->x[i]);
        const double K[9] = {0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0};
        for (int row = 0; row < 3; row++)
            for (int col = 0; col < 3; col++) {
                double K2 = 0.0;
                for (int k = 0; k < 3; k++)
                    K2 += K[3 * row + k] * K[3 * k + col];
                RJ[3 * row + col] += s * K[3 * row + col] + v * K2;
            }
    }
    if (b->kind == REF_PRISMATIC)
        for (int k = 0; k < 3; k++)
            rJ[k] = a[k] * c->x[i];
    if (b->kind == REF_HELICAL)
        for (int k = 0; k < 3; k++)
            rJ[k] = b->pitch * a[k] * c->x[i];
    if (b->kind == REF_ROTATION)
        memcpy(RJ, c->R[i], sizeof RJ);
    cplx R[9];
    for (int row = 0; row < 3; row++)
        for (int col = 0; col < 3; col++)
            R[3 * row + col] = b->RT[3 * row] * RJ[col] + b->RT[3 * row + 1] * RJ[3 + col]
                               + b->RT[3 * row + 2] * RJ[6 + col];
    for (int row = 0; row < 3; row++)
        for (int col = 0; col < 3; col++)
            E[3 * row + col] = R[3 * col + row];
    for (int k = 0; k < 3; k++)
        r[k] = b->pos[k] + b->RT[3 * k] * rJ[0] + b->RT[3 * k + 1] * rJ[1]
               + b->RT[3 * k + 2] * rJ[2];
}

/* column s of the body's motion subspace, body components */
static void ref_subspace(const ref_body *b, int s, cplx S[6])
{
    for (int k = 0; k < 6; k++)
        S[k] = 0.0;
    switch (b->kind) {
    case REF_REVOLUTE:
        for (int k = 0; k < 3; k++)
            S[k] = b->axis[k];
        break;
    case REF_PRISMATIC:
        for (int k = 0; k < 3; k++)
            S[3 + k] = b->axis[k];
        break;
    case REF_HELICAL:
        for (int k = 0; k < 3; k++) {
            S[k] = b->axis[k];
            S[3 + k] = b->pitch * b->axis[k];
        }
        break;
    case REF_ROTATION:
        S[s] = 1.0;
        break;
    default:
        break;
    }
}

static int ref_ndof(const ref_body *b)
{
    return b->kind == REF_FIXED ? 0 : b->kind == REF_ROTATION ? 3 : 1;
}

/* RBDA Table 5.1 in body coordinates, the world accelerating at -g (with_gravity):
 * v_i = X_i v_p + S qd_i, a_i = X_i a_p + S qdd_i + v_i x (S qd_i),
 * f_i = I_i a_i + v_i x* I_i v_i - (loads on i), tau_i = S^T f_i, f_p += X_i^T f_i; the
 * roots' X_i^T f_i summed are the base wrench (world axes about the world origin). A load's
 * world point or vectors reach body axes through the body's world pose R0, p0 (R0_i =
 * R0_p E_i^T, p0_i = p0_p + R0_p r_i). loads may be NULL. */
static void ref_rnea(const ref_tree *r, const ref_config *c, const cplx *qd, const cplx *qdd,
                     int with_gravity, const ref_loads *loads, cplx *tau, cplx wrench[6])
{
    static cplx E[MAXR][9], rr[MAXR][3], v[MAXR][6], a[MAXR][6], f[MAXR][6];
    static cplx R0[MAXR][9], p0[MAXR][3];
    for (int k = 0; k < 6; k++)
        wrench[k] = 0.0;
    for (int i = 0; i < r->n; i++) {
        const ref_body *b = &r->b[i];
        ref_transform(b, c, i, E[i], rr[i]);
        cplx vp[6] = {0, 0, 0, 0, 0, 0}, ap[6] = {0, 0, 0, 0, 0, 0};
        cplx Rp[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, pp[3] = {0, 0, 0};
        if (b->parent >= 0) {
            memcpy(vp, v[b->parent], sizeof vp);
            memcpy(ap, a[b->parent], sizeof ap);
            memcpy(Rp, R0[b->parent], sizeof Rp);
            memcpy(pp, p0[b->parent], sizeof pp);
        } else if (with_gravity) {
            for (int k = 0; k < 3; k++)
                ap[3 + k] = -r->gravity[k];
        }
        for (int row = 0; row < 3; row++) {
            for (int col = 0; col < 3; col++)
                R0[i][3 * row + col] = Rp[3 * row] * E[i][3 * col]
                                       + Rp[3 * row + 1] * E[i][3 * col + 1]
                                       + Rp[3 * row + 2] * E[i][3 * col + 2];
            p0[i][row] = pp[row] + Rp[3 * row] * rr[i][0] + Rp[3 * row + 1] * rr[i][1]
                         + Rp[3 * row + 2] * rr[i][2];
        }
        /* X v: [E w; E (v - r x w)] */
        cplx t[3], u[3];
        c_matvec(v[i], E[i], vp);
        c_cross(t, rr[i], vp);
        for (int k = 0; k < 3; k++)
            u[k] = vp[3 + k] - t[k];
        c_matvec(v[i] + 3, E[i], u);
        c_matvec(a[i], E[i], ap);
        c_cross(t, rr[i], ap);
        for (int k = 0; k < 3; k++)
            u[k] = ap[3 + k] - t[k];
        c_matvec(a[i] + 3, E[i], u);
        cplx vJ[6] = {0, 0, 0, 0, 0, 0};
        for (int s = 0; s < ref_ndof(b); s++) {
            cplx S[6];
            ref_subspace(b, s, S);
            for (int k = 0; k < 6; k++) {
                vJ[k] += S[k] * qd[b->dof + s];
                a[i][k] += S[k] * qdd[b->dof + s];
            }
        }
        for (int k = 0; k < 6; k++)
            v[i][k] += vJ[k];
        cplx cor[6], Iv[6], gyro[6];
        c_crm(cor, v[i], vJ);
        for (int k = 0; k < 6; k++)
            a[i][k] += cor[k];
        c_inertia(f[i], b, a[i]);
        c_inertia(Iv, b, v[i]);
        c_crf(gyro, v[i], Iv);
        for (int k = 0; k < 6; k++)
            f[i][k] += gyro[k];
    }
    for (int l = 0; with_gravity && loads && l < loads->n; l++) {
        const mbd_load *ld = &loads->lib[l];
        const int i = r->of_body[ld->body];
        cplx P[3], F[3], T[3], d[3], n[3];
        if (ld->point_axes == MBD_AXES_WORLD) {
            for (int k = 0; k < 3; k++)
                d[k] = ld->point[k] - p0[i][k];
            c_matTvec(P, R0[i], d);
        } else {
            for (int k = 0; k < 3; k++)
                P[k] = ld->point[k];
        }
        if (ld->vector_axes == MBD_AXES_WORLD) {
            c_matTvec(F, R0[i], loads->force[l]);
            c_matTvec(T, R0[i], loads->torque[l]);
        } else {
            memcpy(F, loads->force[l], sizeof F);
            memcpy(T, loads->torque[l], sizeof T);
        }
        c_cross(n, P, F);
        for (int k = 0; k < 3; k++) {
            f[i][k] -= T[k] + n[k];
            f[i][3 + k] -= F[k];
        }
    }
    for (int i = r->n - 1; i >= 0; i--) {
        const ref_body *b = &r->b[i];
        for (int s = 0; s < ref_ndof(b); s++) {
            cplx S[6];
            ref_subspace(b, s, S);
            cplx sum = 0.0;
            for (int k = 0; k < 6; k++)
                sum += S[k] * f[i][k];
            tau[b->dof + s] = sum;
        }
        /* X^T f: [E^T n + r x E^T f; E^T f] */
        cplx fp[6], t[3];
        c_matTvec(fp + 3, E[i], f[i] + 3);
        c_matTvec(fp, E[i], f[i]);
        c_cross(t, rr[i], fp + 3);
        cplx *dst = b->parent >= 0 ? f[b->parent] : wrench;
        for (int k = 0; k < 3; k++) {
            dst[k] += fp[k] + t[k];
            dst[3 + k] += fp[3 + k];
        }
    }
}

/* qdd = M^-1 (tau - h) in complex arithmetic, h with gravity and the loads: M by columns
 * of the reference RNEA without them, elimination without pivoting (M's real part is
 * positive definite). */
static void ref_forward_dynamics(const ref_tree *r, const ref_config *c, const cplx *qd,
                                 const cplx *tau, const ref_loads *loads, cplx *qdd)
{
    static cplx M[MAXV * MAXV], rhs[MAXV], col[MAXV], e[MAXV], zero[MAXV], w[6];
    const int n = r->nv;
    for (int k = 0; k < n; k++)
        e[k] = zero[k] = 0.0;
    for (int k = 0; k < n; k++) {
        e[k] = 1.0;
        ref_rnea(r, c, zero, e, 0, NULL, col, w);
        e[k] = 0.0;
        for (int i = 0; i < n; i++)
            M[n * i + k] = col[i];
    }
    ref_rnea(r, c, qd, zero, 1, loads, col, w);
    for (int i = 0; i < n; i++)
        rhs[i] = tau[i] - col[i];
    for (int k = 0; k < n; k++)
        for (int i = k + 1; i < n; i++) {
            const cplx l = M[n * i + k] / M[n * k + k];
            for (int j = k; j < n; j++)
                M[n * i + j] -= l * M[n * k + j];
            rhs[i] -= l * rhs[k];
        }
    for (int i = n - 1; i >= 0; i--) {
        cplx s = rhs[i];
        for (int j = i + 1; j < n; j++)
            s -= M[n * i + j] * qdd[j];
        qdd[i] = s / M[n * i + i];
    }
}

/* ---- random tables ---------------------------------------------------------------------- */

static void random_unit(unsigned *seed, double a[3])
{
    if (tu_uniform_int(seed, 2)) {   /* aligned with an axis, either sign */
        a[0] = a[1] = a[2] = 0.0;
        a[tu_uniform_int(seed, 3)] = tu_uniform_int(seed, 2) ? 1.0 : -1.0;
        return;
    }
    double n;
    do {
        tu_uniform_vec(seed, a, 3, -1.0, 1.0);
        n = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    } while (n < 0.2 || n > 1.0);
    for (int k = 0; k < 3; k++)
        a[k] /= n;
}

/* root: MBD_JOINT_FLOATING, MBD_JOINT_FREE or -1 (a fixed base: any 1-DOF joint); below
 * it every joint type, floating and free ones now and then */
static void random_tree(unsigned *seed, int n, int root, tree *t)
{
    static const mbd_joint_type inner[] = {
        MBD_JOINT_REVOLUTE, MBD_JOINT_REVOLUTE, MBD_JOINT_REVOLUTE, MBD_JOINT_PRISMATIC,
        MBD_JOINT_PRISMATIC, MBD_JOINT_HELICAL, MBD_JOINT_SPHERICAL, MBD_JOINT_FIXED,
        MBD_JOINT_FLOATING, MBD_JOINT_FREE};
    memset(t, 0, sizeof *t);
    t->n = n;
    tu_uniform_vec(seed, t->gravity, 3, -10.0, 10.0);
    for (int i = 0; i < n; i++) {
        tree_body *b = &t->b[i];
        uint64_t rng = 0x9e3779b97f4a7c15ull ^ ((uint64_t)*seed << 17 | (uint64_t)i);
        b->parent = i == 0 ? -1 : tu_uniform_int(seed, i);
        if (i == 0)
            b->joint = root >= 0 ? (mbd_joint_type)root : MBD_JOINT_REVOLUTE;
        else
            b->joint = inner[tu_uniform_int(seed, (int)(sizeof inner / sizeof inner[0]))];
        random_unit(seed, b->axis);
        b->pitch = tu_uniform(seed, -0.2, 0.2);
        tu_uniform_vec(seed, b->pos, 3, -0.5, 0.5);
        tu_uniform_vec(seed, b->tait_bryan, 3, -PI, PI);
        b->mass = tu_uniform(seed, 0.2, 3.0);
        tu_uniform_vec(seed, b->com, 3, -0.3, 0.3);
        random_inertia(&rng, b->inertia, 0.01, 0.2);
    }
}

/* a random state in the library's coordinates (unit quaternions for free joints) */
static void random_state(unsigned *seed, const tree *t, const mbd_model *m, double *q,
                         double *qd, double *qdd)
{
    const int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
    tu_uniform_vec(seed, q, nq, -PI, PI);
    tu_uniform_vec(seed, qd, nv, -2.0, 2.0);
    tu_uniform_vec(seed, qdd, nv, -3.0, 3.0);
    for (int i = 0; i < t->n; i++) {
        const int qa = mbd_body_q_address(m, i);
        if (t->b[i].joint == MBD_JOINT_PRISMATIC || t->b[i].joint == MBD_JOINT_FLOATING
            || t->b[i].joint == MBD_JOINT_FREE)
            for (int k = 0; k < (t->b[i].joint == MBD_JOINT_PRISMATIC ? 1 : 3); k++)
                q[qa + k] *= 0.2;
        if (t->b[i].joint == MBD_JOINT_FREE) {
            double *qt = q + qa + 3, s = 0.0;
            tu_uniform_vec(seed, qt, 4, -1.0, 1.0);
            for (int k = 0; k < 4; k++)
                s += qt[k] * qt[k];
            for (int k = 0; k < 4; k++)
                qt[k] /= sqrt(s);
        }
    }
}

/* ---- the comparisons -------------------------------------------------------------------- */

typedef struct cs_case {
    const tree *t;
    const mbd_model *m;
    mbd_data *d;
    const ref_tree *r;
    const double *q, *qd, *qdd;
    const mbd_load *lib_loads;
    int nloads;
    ref_loads loads;
} cs_case;

/* nloads random loads on the table's bodies, all four axes combinations; the case's
 * reference copy of them */
static void random_loads(unsigned *seed, int nbodies, mbd_load *loads, int nloads, cs_case *c)
{
    for (int l = 0; l < nloads; l++) {
        mbd_load *ld = &loads[l];
        ld->body = tu_uniform_int(seed, nbodies);
        ld->point_axes = tu_uniform_int(seed, 2) ? MBD_AXES_WORLD : MBD_AXES_BODY;
        ld->vector_axes = tu_uniform_int(seed, 2) ? MBD_AXES_WORLD : MBD_AXES_BODY;
        tu_uniform_vec(seed, ld->point, 3, -0.5, 0.5);
        tu_uniform_vec(seed, ld->force, 3, -5.0, 5.0);
        tu_uniform_vec(seed, ld->torque, 3, -2.0, 2.0);
        for (int k = 0; k < 3; k++) {
            c->loads.force[l][k] = ld->force[k];
            c->loads.torque[l][k] = ld->torque[k];
        }
    }
    c->lib_loads = loads;
    c->nloads = c->loads.n = nloads;
    c->loads.lib = loads;
}

static double *cs_alloc(int n)
{
    return tu_alloc(n > 0 ? n : 1);
}

static int cs_check_inverse(const cs_case *c)
{
    const ref_tree *r = c->r;
    const int nv = r->nv;
    static ref_config cfg;
    static cplx qd[MAXV], qdd[MAXV], tau[MAXV], w[6];
    double *tau_lib = cs_alloc(nv), *re = cs_alloc(nv), *dq = cs_alloc(nv * nv);
    double *dqd = cs_alloc(nv * nv), *cdq = cs_alloc(nv * nv), *cdqd = cs_alloc(nv * nv);
    double *wq = cs_alloc(6 * nv), *wqd = cs_alloc(6 * nv), *cwq = cs_alloc(6 * nv);
    double *cwqd = cs_alloc(6 * nv);
    double w_lib[6], w_re[6];
    int ok = 1;

    for (int k = 0; k < nv; k++) {
        qd[k] = c->qd[k];
        qdd[k] = c->qdd[k];
    }
    /* the primal values first: the reference and the library agree on the conventions */
    ref_configure(r, c->q, -1, 0.0, &cfg);
    ref_rnea(r, &cfg, qd, qdd, 1, &c->loads, tau, w);
    for (int k = 0; k < nv; k++)
        re[k] = creal(tau[k]);
    for (int k = 0; k < 6; k++)
        w_re[k] = creal(w[k]);
    TU_OK(mbd_inverse_dynamics(c->m, c->d, c->q, c->qd, c->qdd, c->lib_loads, c->nloads,
                               tau_lib));
    TU_OK(mbd_base_wrench(c->m, c->d, NULL, w_lib));
    ok &= tu_close("reference tau vs mbd_inverse_dynamics", re, tau_lib, nv, 1e-12, 1.0);
    ok &= tu_close("reference wrench vs mbd_base_wrench", w_re, w_lib, 6, 1e-12, 1.0);

    /* complex step along each coordinate (tangent) direction, then each velocity */
    for (int j = 0; j < nv; j++) {
        ref_configure(r, c->q, j, I * CS_STEP, &cfg);
        ref_rnea(r, &cfg, qd, qdd, 1, &c->loads, tau, w);
        for (int i = 0; i < nv; i++)
            cdq[nv * i + j] = cimag(tau[i]) / CS_STEP;
        for (int i = 0; i < 6; i++)
            cwq[nv * i + j] = cimag(w[i]) / CS_STEP;
    }
    ref_configure(r, c->q, -1, 0.0, &cfg);
    for (int j = 0; j < nv; j++) {
        qd[j] += I * CS_STEP;
        ref_rnea(r, &cfg, qd, qdd, 1, &c->loads, tau, w);
        qd[j] = c->qd[j];
        for (int i = 0; i < nv; i++)
            cdqd[nv * i + j] = cimag(tau[i]) / CS_STEP;
        for (int i = 0; i < 6; i++)
            cwqd[nv * i + j] = cimag(w[i]) / CS_STEP;
    }
    TU_OK(mbd_inverse_dynamics_derivatives(c->m, c->d, c->q, c->qd, c->qdd, c->lib_loads,
                                           c->nloads, dq, dqd));
    TU_OK(mbd_base_wrench_derivatives(c->m, c->d, c->q, c->qd, c->qdd, c->lib_loads, c->nloads,
                                      wq, wqd));
    ok &= tu_close("dtau/dq vs complex step", dq, cdq, nv * nv, 1e-13, 1.0);
    ok &= tu_close("dtau/dqd vs complex step", dqd, cdqd, nv * nv, 1e-13, 1.0);
    ok &= tu_close("dw/dq vs complex step", wq, cwq, 6 * nv, 1e-13, 1.0);
    ok &= tu_close("dw/dqd vs complex step", wqd, cwqd, 6 * nv, 1e-13, 1.0);

    /* along the loads' vectors: torque (x, y, z) then force of each, in its vector_axes */
    if (c->nloads > 0) {
        const int nl = 6 * c->nloads;
        static ref_loads lp;
        double *tl = cs_alloc(nv * nl), *wl = cs_alloc(6 * nl), *ctl = cs_alloc(nv * nl);
        double *cwl = cs_alloc(6 * nl);
        lp = c->loads;
        for (int col = 0; col < nl; col++) {
            cplx *x = col % 6 < 3 ? &lp.torque[col / 6][col % 3] : &lp.force[col / 6][col % 3];
            const cplx keep = *x;
            *x += I * CS_STEP;
            ref_rnea(r, &cfg, qd, qdd, 1, &lp, tau, w);
            *x = keep;
            for (int i = 0; i < nv; i++)
                ctl[nl * i + col] = cimag(tau[i]) / CS_STEP;
            for (int i = 0; i < 6; i++)
                cwl[nl * i + col] = cimag(w[i]) / CS_STEP;
        }
        TU_OK(mbd_load_derivatives(c->m, c->d, c->q, c->lib_loads, c->nloads, tl, wl));
        ok &= tu_close("dtau/dload vs complex step", tl, ctl, nv * nl, 1e-13, 1.0);
        ok &= tu_close("dw/dload vs complex step", wl, cwl, 6 * nl, 1e-13, 1.0);
        free(tl), free(wl), free(ctl), free(cwl);
    }

    free(tau_lib), free(re), free(dq), free(dqd), free(cdq), free(cdqd);
    free(wq), free(wqd), free(cwq), free(cwqd);
    return ok;
}

static int cs_check_forward(const cs_case *c)
{
    const ref_tree *r = c->r;
    const int nv = r->nv;
    static ref_config cfg;
    static cplx qd[MAXV], tau[MAXV], qdd[MAXV];
    double *tau_lib = cs_alloc(nv), *qdd_lib = cs_alloc(nv), *re = cs_alloc(nv);
    double *fq = cs_alloc(nv * nv), *fqd = cs_alloc(nv * nv), *ftau = cs_alloc(nv * nv);
    double *cq = cs_alloc(nv * nv), *cqd = cs_alloc(nv * nv), *ctau = cs_alloc(nv * nv);
    int ok = 1;

    /* tau of the state's qdd, so that forward dynamics returns to it */
    TU_OK(mbd_inverse_dynamics(c->m, c->d, c->q, c->qd, c->qdd, c->lib_loads, c->nloads,
                               tau_lib));
    TU_OK(mbd_forward_dynamics_derivatives(c->m, c->d, c->q, c->qd, tau_lib, c->lib_loads,
                                           c->nloads, qdd_lib, fq, fqd, ftau));
    for (int k = 0; k < nv; k++) {
        qd[k] = c->qd[k];
        tau[k] = tau_lib[k];
    }
    ref_configure(r, c->q, -1, 0.0, &cfg);
    ref_forward_dynamics(r, &cfg, qd, tau, &c->loads, qdd);
    for (int k = 0; k < nv; k++)
        re[k] = creal(qdd[k]);
    ok &= tu_close("reference forward dynamics vs library", re, qdd_lib, nv, 1e-10, 1.0);

    for (int j = 0; j < nv; j++) {
        ref_configure(r, c->q, j, I * CS_STEP, &cfg);
        ref_forward_dynamics(r, &cfg, qd, tau, &c->loads, qdd);
        for (int i = 0; i < nv; i++)
            cq[nv * i + j] = cimag(qdd[i]) / CS_STEP;
    }
    ref_configure(r, c->q, -1, 0.0, &cfg);
    for (int j = 0; j < nv; j++) {
        qd[j] += I * CS_STEP;
        ref_forward_dynamics(r, &cfg, qd, tau, &c->loads, qdd);
        qd[j] = c->qd[j];
        for (int i = 0; i < nv; i++)
            cqd[nv * i + j] = cimag(qdd[i]) / CS_STEP;
        tau[j] += I * CS_STEP;
        ref_forward_dynamics(r, &cfg, qd, tau, &c->loads, qdd);
        tau[j] = tau_lib[j];
        for (int i = 0; i < nv; i++)
            ctau[nv * i + j] = cimag(qdd[i]) / CS_STEP;
    }
    ok &= tu_close("dqdd/dq vs complex step", fq, cq, nv * nv, 1e-10, 1.0);
    ok &= tu_close("dqdd/dqd vs complex step", fqd, cqd, nv * nv, 1e-10, 1.0);
    ok &= tu_close("dqdd/dtau vs complex step", ftau, ctau, nv * nv, 1e-10, 1.0);

    free(tau_lib), free(qdd_lib), free(re), free(fq), free(fqd), free(ftau);
    free(cq), free(cqd), free(ctau);
    return ok;
}

static int cs_run(unsigned *seed, int nbodies, int root, int states, int forward)
{
    static tree t;
    static ref_tree r;
    int failures = 0;
    random_tree(seed, nbodies, root, &t);
    mbd_model *m = build_library_model(&t);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    build_reference(&t, m, &r);
    assert_int_equal(r.nv, mbd_model_nv(m));
    double *q = cs_alloc(mbd_model_nq(m)), *qd = cs_alloc(r.nv), *qdd = cs_alloc(r.nv);
    for (int s = 0; s < states; s++) {
        random_state(seed, &t, m, q, qd, qdd);
        static cs_case c;
        static mbd_load loads[MAXL];
        c = (cs_case){&t, m, d, &r, q, qd, qdd, NULL, 0, {0}};
        random_loads(seed, t.n, loads, tu_uniform_int(seed, MAXL + 1), &c);
        failures += !cs_check_inverse(&c);
        if (forward)
            failures += !cs_check_forward(&c);
    }
    free(q), free(qd), free(qdd);
    mbd_data_free(d);
    mbd_model_free(m);
    return failures;
}

static const int roots[3] = {-1, MBD_JOINT_FLOATING, MBD_JOINT_FREE};

static void test_complex_step_inverse_dynamics(void **state)
{
    (void)state;
    unsigned seed = 0x19c5u;
    int failures = 0;
    for (int k = 0; k < 240; k++)
        failures += cs_run(&seed, 1 + k % MAXT, roots[k % 3], 3, 0);
    assert_int_equal(failures, 0);
}

static void test_complex_step_forward_dynamics(void **state)
{
    (void)state;
    unsigned seed = 0x19c6u;
    int failures = 0;
    for (int k = 0; k < 60; k++)
        failures += cs_run(&seed, 1 + k % 8, roots[k % 3], 1, 1);
    assert_int_equal(failures, 0);
}

/* the H-drive through the reference too: the table of hdrive_model.c */
static void test_complex_step_hdrive(void **state)
{
    (void)state;
    hdrive_params p;
    hdrive_default_params(&p);
    static tree t;
    static ref_tree r;
    memset(&t, 0, sizeof t);
    t.n = 3;
    t.gravity[2] = -p.gravity;
    t.b[0] = (tree_body){.parent = -1, .joint = MBD_JOINT_FLOATING, .mass = p.m1};
    t.b[1] = (tree_body){.parent = 0, .joint = MBD_JOINT_PRISMATIC, .axis = {0, 1, 0},
                         .mass = p.m2};
    t.b[2] = (tree_body){.parent = 1, .joint = MBD_JOINT_REVOLUTE, .axis = {0, 0, 1},
                         .mass = p.m3};
    memcpy(t.b[0].com, p.r1lcl, sizeof p.r1lcl);
    memcpy(t.b[0].inertia, p.J1, sizeof p.J1);
    memcpy(t.b[1].pos, p.r21, sizeof p.r21);
    memcpy(t.b[1].com, p.r2lcl, sizeof p.r2lcl);
    memcpy(t.b[1].inertia, p.J2, sizeof p.J2);
    memcpy(t.b[2].pos, p.r32, sizeof p.r32);
    memcpy(t.b[2].com, p.r3lcl, sizeof p.r3lcl);
    memcpy(t.b[2].inertia, p.J3, sizeof p.J3);
    mbd_model *m = NULL;
    assert_true(hdrive_build_model(&p, &m) >= 0);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    build_reference(&t, m, &r);
    uint64_t rng = 0x5eed0021u;
    unsigned seed = 0x19c7u;
    int failures = 0;
    for (int k = 0; k < 100; k++) {
        double q[NQ], qd[NQ], qdd[NQ];
        hdrive_random_state(&rng, q, qd, qdd);
        static cs_case c;
        static mbd_load loads[MAXL];
        c = (cs_case){&t, m, d, &r, q, qd, qdd, NULL, 0, {0}};
        random_loads(&seed, t.n, loads, k % (MAXL + 1), &c);
        failures += !cs_check_inverse(&c);
        failures += !cs_check_forward(&c);
    }
    mbd_data_free(d);
    mbd_model_free(m);
    assert_int_equal(failures, 0);
}

static int print_margins(void **state)
{
    (void)state;
    tu_print_margins();
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hdrive_closed_form_derivatives),
        cmocka_unit_test(test_hdrive_closed_form_self_consistent),
        cmocka_unit_test(test_complex_step_inverse_dynamics),
        cmocka_unit_test(test_complex_step_forward_dynamics),
        cmocka_unit_test(test_complex_step_hdrive),
    };
    return cmocka_run_group_tests(tests, NULL, print_margins);
}
