/* rnea.c - recursive Newton-Euler inverse dynamics (RBDA Table 5.1) and the wrenches
 * the joints transmit. Gravity enters as an upward acceleration of the world, so each
 * f_i comes out as the true wrench across joint i. */
#include <string.h>

#include "internal.h"

#if defined(MBD__VECTOR_KERNELS)
/* a body's motion from the AVX2 steps into its slot, and its body wrench */
MBD__INLINE void keep_motion4(double *va, double f[6], const mbd_inertia *I, const mbd__v4 mo[4])
{
    /* in this order, so that each store's fourth lane is overwritten by the next 3-vector's
       first (the last one's goes to the slot's spare doubles) */
    mbd__store4(va, mo[0]);
    mbd__store4(va + 3, mo[1]);
    mbd__store4(va + 6, mo[2]);
    mbd__store4(va + 9, mo[3]);
    mbd__body_wrench4(f, I, mo[0], mo[1], mo[2], mo[3]);
}
#endif

/* In a big tree a body's parent may be anywhere earlier in the arrays, and its motion slot
 * and wrench have left L2 by the time the body needs them (a chain's parent is the body
 * just done). So the passes over trees of PREFETCH_MIN_BODIES or more ask for the parent's
 * rows PREFETCH_AHEAD bodies ahead. Each pass is compiled a second time without, for
 * smaller models, where everything stays in cache and the fetches would be work for
 * nothing. (ABA, with its larger rows, gained nothing from the same: it is bound by the
 * streams, not by the parents.) */
#define PREFETCH_MIN_BODIES 512
#define PREFETCH_AHEAD 6
#if defined(__GNUC__)
#define PREFETCH(p, for_write) __builtin_prefetch(p, for_write)
#else
#define PREFETCH(p, for_write) ((void)(p))
#endif

/* every cache line of the row of row_bytes at p (points 64 bytes apart from its first byte,
 * and its last byte); for_write must be a constant, hence a macro */
#define PREFETCH_ROW(p, row_bytes, for_write)                                                   \
    do {                                                                                        \
        const char *row_ = (const char *)(p);                                                   \
        for (size_t k_ = 0; k_ < (row_bytes); k_ += 64)                                         \
            PREFETCH(row_ + k_, for_write);                                                     \
        PREFETCH(row_ + (row_bytes) - 1, for_write);                                            \
    } while (0)

/* forward: motion of each body, then f_i = I a_i + v_i x* I v_i; v and a in the model's
   motion slots, where they stay in cache (mbd_data.v and .a are left alone) */
MBD__INLINE void forward_pass(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                              const double *qdd, const double base_acc[6], const int prefetch)
{
    for (int i = 0; i < m->nbody; i++) {
        const int *slot = m->motion_slot[i];
        double *va = d->va[slot[0]];
        const double *pva = slot[1] >= 0 ? d->va[slot[1]] : NULL;
        const int ahead = i + PREFETCH_AHEAD;   /* its parent's v and a */
        if (prefetch && ahead < m->nbody && m->motion_slot[ahead][1] >= 0)
            PREFETCH_ROW(d->va[m->motion_slot[ahead][1]], 12 * sizeof(double), 0);
#if defined(MBD__VECTOR_KERNELS)
        /* aligned joints whose placement turns about one axis at most: the step in AVX2
           registers, which the body wrench takes as they are */
        const mbd_body *b = &m->body[i];
        if (b->axis_k >= 0 && b->tree_rotates != MBD__TURN_GENERAL) {
            static const double rest[6] = { 0 };
            mbd__v4 mo[4];
            mbd__aligned_motion4(b, &m->tree_plane[i], q[b->qadr], d->trig + 2 * b->angle,
                                 qd[b->vadr], qdd[b->vadr], pva ? pva : rest,
                                 pva ? pva + 6 : base_acc, &d->X[i], mo);
            keep_motion4(va, d->f[i], &m->inertia[i], mo);
            continue;
        }
        if (__builtin_expect(b->type == MBD_JOINT_FLOATING && !pva && !b->tree_rotates, 0)) {
            mbd__v4 mo[4];
            mbd__floating_root4(b, q + b->qadr, d->trig + 2 * b->angle, qd + b->vadr,
                                qdd + b->vadr, base_acc + 3, &d->X[i], d->S + 6 * b->vadr, mo);
            keep_motion4(va, d->f[i], &m->inertia[i], mo);
            continue;
        }
#endif
        mbd__body_step(m, d, i, q, qd, qdd, pva, pva ? pva + 6 : base_acc, va, va + 6);
        mbd__body_wrench(d->f[i], &m->inertia[i], va, va + 6);
    }
}

/* backward: tau_i = S_i^T f_i, f_parent += X^T f_i */
MBD__INLINE void backward_pass(const mbd_model *m, mbd_data *d, const double *q, double *tau,
                               const int prefetch)
{
    for (int i = m->nbody - 1; i >= 0; i--) {
        const mbd_body *b = &m->body[i];
        const double *f = d->f[i];
        const int ahead = i - PREFETCH_AHEAD;   /* its parent's wrench */
        if (prefetch && ahead >= 0 && m->body[ahead].parent >= 0)
            PREFETCH_ROW(d->f[m->body[ahead].parent], sizeof d->f[0], 1);
        mbd__joint_project(b, d->S + 6 * b->vadr, f, tau + b->vadr);
        if (b->parent >= 0)
            mbd__joint_force_to_parent(b, &d->X[i], d->trig + 2 * b->angle, q + b->qadr, f,
                                       d->f[b->parent]);
    }
}

/* the core: forward pass with gravity, body wrenches, backward pass */
static void rnea(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                 const double *qdd, const mbd_load *loads, int nloads, int need_poses,
                 double *tau)
{
    const double base_acc[6] = { 0, 0, 0, -m->gravity[0], -m->gravity[1], -m->gravity[2] };
    const int big = m->nbody >= PREFETCH_MIN_BODIES;
    /* rates that are not given are zeros, so that the inlined steps need no test for NULL */
    if (!qd)
        qd = d->zero_rates;
    if (!qdd)
        qdd = d->zero_rates;
    MBD__ASSUME(qd && qdd);
    mbd__joint_angles(m, d, q);
    if (big)
        forward_pass(m, d, q, qd, qdd, base_acc, 1);
    else
        forward_pass(m, d, q, qd, qdd, base_acc, 0);
    d->q_valid = 1;
    d->poses_valid = 0;
    d->kin_valid = 0;
    if (nloads)
        mbd__subtract_loads(m, d, loads, nloads, need_poses);
    if (big)
        backward_pass(m, d, q, tau, 1);
    else
        backward_pass(m, d, q, tau, 0);
    d->wrench_valid = 1;
}

int mbd_inverse_dynamics(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                         const double *qdd, const mbd_load *loads, int nloads, double *tau)
{
    static const char *fn = "mbd_inverse_dynamics";
    int need_poses = 0;
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, qd, qdd, fn);
    if (!rc && !tau)
        rc = mbd__fail(MBD_ERR_NULL, "%s: tau is NULL", fn);
    if (!rc && nloads)
        rc = mbd__check_loads(m, loads, nloads, &need_poses, fn);
    if (rc)
        return rc;
    rnea(m, d, q, qd, qdd, loads, nloads, need_poses, tau);
    rc = mbd__check_result(tau, m->nv, fn);
    d->wrench_valid = rc == MBD_OK;
    return rc;
}

int mbd_bias_forces(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                    double *h)
{
    static const char *fn = "mbd_bias_forces";
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, qd, NULL, fn);
    if (!rc && !h)
        rc = mbd__fail(MBD_ERR_NULL, "%s: h is NULL", fn);
    if (rc)
        return rc;
    rnea(m, d, q, qd, NULL, NULL, 0, 0, h);
    rc = mbd__check_result(h, m->nv, fn);
    d->wrench_valid = rc == MBD_OK;
    return rc;
}

/* ---- joint wrenches ---- */

static int check_wrench_query(const mbd_model *m, mbd_data *d, const double *point,
                              const double *out, const char *fn)
{
    int rc = mbd__check_call(m, d, fn);
    if (rc)
        return rc;
    if (!out)
        return mbd__fail(MBD_ERR_NULL, "%s: output is NULL", fn);
    if (!d->wrench_valid)
        return mbd__fail(MBD_ERR_MISUSE, "%s: call mbd_inverse_dynamics first", fn);
    if (point && mbd__find_nonfinite(point, 3) >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "%s: non-finite point", fn);
    return MBD_OK;
}

/* body i's joint wrench in world axes about the world point P (NULL: the body origin).
 * A root's pose is its joint transform, so the base wrench needs no world poses. */
static void world_wrench(const mbd_model *m, mbd_data *d, int i, const double *P, double w[6])
{
    const double *f = d->f[i], *p0;
    if (m->body[i].parent < 0) {
        const mbd_xform *X = &d->X[i];   /* R0 = E^T, p0 = r */
        mbd__mat3t_vec(w, X->E, f);
        mbd__mat3t_vec(w + 3, X->E, f + 3);
        p0 = X->r;
    } else {
        mbd__update_poses(m, d);
        mbd__mat3_vec(w, d->R0[i], f);
        mbd__mat3_vec(w + 3, d->R0[i], f + 3);
        p0 = d->p0[i];
    }
    if (P) {
        double t[3], arm[3] = { p0[0] - P[0], p0[1] - P[1], p0[2] - P[2] };
        mbd__cross3(t, arm, w + 3);
        for (int k = 0; k < 3; k++)
            w[k] += t[k];
    }
}

int mbd_joint_wrench(const mbd_model *m, mbd_data *d, int body, mbd_axes axes,
                     const double point[3], double w[6])
{
    static const char *fn = "mbd_joint_wrench";
    int rc = check_wrench_query(m, d, point, w, fn);
    if (!rc)
        rc = mbd__check_body(m, body, fn);
    if (!rc && axes != MBD_AXES_WORLD && axes != MBD_AXES_BODY)
        rc = mbd__fail(MBD_ERR_ARGUMENT, "%s: axes must be MBD_AXES_WORLD or MBD_AXES_BODY", fn);
    if (rc)
        return rc;
    if (axes == MBD_AXES_WORLD) {
        world_wrench(m, d, body, point, w);
    } else {
        /* n_P = n_O + (O - P) x f with O the body origin */
        static const double origin[3] = { 0 };
        const double *P = point ? point : origin, *f = d->f[body];
        double t[3], arm[3] = { -P[0], -P[1], -P[2] };
        mbd__cross3(t, arm, f + 3);
        for (int k = 0; k < 3; k++) {
            w[k] = f[k] + t[k];
            w[3 + k] = f[3 + k];
        }
    }
    return MBD_OK;
}

int mbd_base_wrench(const mbd_model *m, mbd_data *d, const double point[3], double w[6])
{
    static const char *fn = "mbd_base_wrench";
    int rc = check_wrench_query(m, d, point, w, fn);
    if (rc)
        return rc;
    static const double origin[3] = { 0 };
    memset(w, 0, 6 * sizeof(double));
    for (int i = 0; i < m->nbody; i++) {
        if (m->body[i].parent >= 0)
            continue;
        double wi[6];
        world_wrench(m, d, i, point ? point : origin, wi);
        for (int k = 0; k < 6; k++)
            w[k] += wi[k];
    }
    return MBD_OK;
}
