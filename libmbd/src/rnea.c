/* rnea.c - inverse dynamics and the bias forces by recursive Newton-Euler (RBDA Table 5.1),
 * and the wrenches the joints transmit. Gravity enters as an upward acceleration of the
 * world, so each f_i comes out as the true wrench across joint i. */
#include <string.h>

#include "mimic.h"
#include "internal.h"

/* big trees: body j's parent's motion, fetched ahead (kernels.h) */
MBD__INLINE void prefetch_parent_motion(const mbd_model *m, const mbd_data *d, int j)
{
    if (j < m->nbody && m->motion_slot[j][1] >= 0)
        MBD__PREFETCH_ROW(d->va[m->motion_slot[j][1]], 12 * sizeof(double), 0);
}

/* forward: v_i = X_i v_p + vJ, a_i = X_i a_p + aJ + v_i x vJ, f_i = I_i a_i + v_i x* I_i v_i.
   v and a live in the model's motion slots, where they stay in cache however big the tree
   (mbd_data.v and .a are left alone) */
MBD__INLINE void forward_pass(const int ks, const int far, const mbd_model *m, mbd_data *d,
                              const double *q, const double *qd, const double *qdd,
                              const double base_acc[6])
{
    for (int i = 0; i < m->nbody; i++) {
        const int *slot = m->motion_slot[i];
        double *va = d->va[slot[0]];
        const double *pva = slot[1] >= 0 ? d->va[slot[1]] : NULL;
        if (far)
            prefetch_parent_motion(m, d, i + MBD__PREFETCH_AHEAD);
        MBD__ASSUME(va && d->f[i]);
        mbd__body_step(ks, m, d, i, q, qd, qdd, pva, pva ? pva + 6 : base_acc, va, va + 6,
                       d->f[i], va);
    }
}

/* backward: tau_i = S_i^T f_i, f_parent += X_i^T f_i */
MBD__INLINE void backward_pass(const int far, const mbd_model *m, mbd_data *d,
                               const double *q, double *tau)
{
    for (int i = m->nbody - 1; i >= 0; i--) {
        const mbd_body *b = &m->body[i];
        const double *f = d->f[i];
        if (far)
            MBD__PREFETCH_PARENT_ROW(m, i - MBD__PREFETCH_AHEAD, d->f, 1);
        mbd__joint_project(b, d->S + 6 * b->vadr, f, tau + b->vadr);
        if (b->parent >= 0)
            mbd__joint_to_parent(b, &d->X[i], d->trig + 2 * b->angle, q + b->qadr, f,
                                 d->f[b->parent]);
    }
}

/* the whole of RNEA with its argument checks (fn names the caller, out its output) */
MBD__INLINE int rnea(const int ks, const int far, const char *fn, const char *out,
                     const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                     const double *qdd, const mbd_load *loads, int nloads, double *tau)
{
    int need_poses = 0;
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, qd, qdd, fn);
    if (!rc && !tau)
        rc = mbd__fail(MBD_ERR_NULL, "%s: %s is NULL", fn, out);
    if (!rc && nloads)
        rc = mbd__check_loads(m, loads, nloads, &need_poses, fn);
    if (rc)
        return rc;
    /* rates that are not given are zeros, so that the steps need no test for NULL */
    qd = qd ? qd : d->zero_rates;
    qdd = qdd ? qdd : d->zero_rates;
    MBD__ASSUME(qd && qdd);
    const double base_acc[6] = { 0, 0, 0, -m->gravity[0], -m->gravity[1], -m->gravity[2] };
    mbd__joint_angles(m, d, q);
    forward_pass(ks, far, m, d, q, qd, qdd, base_acc);
    d->q_valid = 1;
    d->poses_valid = 0;
    d->kin_valid = 0;
    if (nloads)
        mbd__subtract_loads(m, d, loads, nloads, need_poses);
    backward_pass(far, m, d, q, tau);
    if (m->armature)   /* the rotors' inertia on their own coordinates: tau += J_a qdd */
        for (int k = 0; k < m->nv; k++)
            tau[k] += m->armature[k] * qdd[k];
    rc = mbd__check_result(tau, m->nv, fn);
    d->wrench_valid = rc == MBD_OK;
    return rc;
}

/* ---- one copy per kernel set, and one for big trees (kernels.h) ---- */

#define RNEA_PARAMS const char *fn, const char *out, const mbd_model *m, mbd_data *d, \
    const double *q, const double *qd, const double *qdd, const mbd_load *loads, int nloads, \
    double *tau
#define RNEA_ARGS fn, out, m, d, q, qd, qdd, loads, nloads, tau
MBD__KERNEL_COPIES(int, rnea_dispatch, rnea, RNEA_PARAMS, RNEA_ARGS)

int mbd_inverse_dynamics(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                         const double *qdd, const mbd_load *loads, int nloads, double *tau)
{
    if (mbd__mimic_on(m, d))
        return mbd__mimic_inverse_dynamics(m, d, q, qd, qdd, loads, nloads, tau);
    return rnea_dispatch("mbd_inverse_dynamics", "tau", m, d, q, qd, qdd, loads, nloads, tau);
}

int mbd_bias_forces(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                    double *h)
{
    if (mbd__mimic_on(m, d)) return mbd__mimic_bias_forces(m, d, q, qd, h);
    return rnea_dispatch("mbd_bias_forces", "h", m, d, q, qd, NULL, NULL, 0, h);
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
    static const double origin[3] = { 0 };
    if (axes == MBD_AXES_WORLD) {
        world_wrench(m, d, body, point ? point : origin, w);
    } else {
        /* n_P = n_O + (O - P) x f with O the body origin */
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
    static const double origin[3] = { 0 };   /* NULL: the world origin */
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
