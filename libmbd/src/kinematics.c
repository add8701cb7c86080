/* kinematics.c - the forward recursion over the tree (RBDA Table 5.1, first loop) and
 * the queries of poses, velocities and accelerations of bodies and points. */
#include <string.h>

#include "mimic.h"
#include "internal.h"

/* v_i = X_i v_p + vJ, a_i = X_i a_p + aJ + v_i x vJ, root to leaves (the portable kernels:
 * kinematics is not on a hot path) */
void mbd__forward_pass(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                       const double *qdd, const double base_acc[6])
{
    qd = qd ? qd : d->zero_rates;
    qdd = qdd ? qdd : d->zero_rates;
    mbd__joint_angles(m, d, q);
    for (int i = 0; i < m->nbody; i++) {
        int p = m->body[i].parent;
        mbd__body_step(MBD__KERNELS_PORTABLE, m, d, i, q, qd, qdd, p < 0 ? NULL : d->v[p],
                       p < 0 ? base_acc : d->a[p], d->v[i], d->a[i], NULL, NULL);
    }
    d->q_valid = 1;
    d->poses_valid = 0;
    d->kin_valid = 0;
    d->wrench_valid = 0;
}

int mbd__check_state_slow(const mbd_model *m, const double *q, const double *qd,
                          const double *qdd, const char *fn)
{
    int rc = mbd__check_vector(q, m->nq, 1, "q", fn);
    if (!rc && m->quaternion_count)
        rc = mbd__check_quaternions(m, q, fn);
    if (!rc)
        rc = mbd__check_vector(qd, m->nv, 0, "qd", fn);
    if (!rc)
        rc = mbd__check_vector(qdd, m->nv, 0, "qdd", fn);
    return rc;
}

int mbd_kinematics(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                   const double *qdd)
{
    if (mbd__mimic_on(m, d)) return mbd__mimic_kinematics(m, d, q, qd, qdd);
    static const double zero[6] = { 0 };
    int rc = mbd__check_call(m, d, "mbd_kinematics");
    if (!rc)
        rc = mbd__check_state(m, q, qd, qdd, "mbd_kinematics");
    if (rc)
        return rc;
    mbd__forward_pass(m, d, q, qd, qdd, zero);
    mbd__update_poses(m, d);
    d->kin_valid = 1;
    return MBD_OK;
}

/* ---- queries ---- */

static int check_query(const mbd_model *m, mbd_data *d, int body, int need_kin, const char *fn)
{
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_body(m, body, fn);
    if (rc)
        return rc;
    if (!d->q_valid)
        return mbd__fail(MBD_ERR_MISUSE, "%s: no configuration yet: call an algorithm first", fn);
    if (need_kin && !d->kin_valid)
        return mbd__fail(MBD_ERR_MISUSE, "%s: velocities and accelerations need mbd_kinematics", fn);
    mbd__update_poses(m, d);
    return MBD_OK;
}

static int check_axes(mbd_axes axes, const char *fn)
{
    if (axes != MBD_AXES_WORLD && axes != MBD_AXES_BODY)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: axes must be MBD_AXES_WORLD or MBD_AXES_BODY", fn);
    return MBD_OK;
}

/* a body-axes 3-vector into the requested axes */
static void to_axes(double out[3], const double R0[9], const double x[3], mbd_axes axes)
{
    if (axes == MBD_AXES_WORLD)
        mbd__mat3_vec(out, R0, x);
    else
        memcpy(out, x, 3 * sizeof(double));
}

int mbd_body_pose(const mbd_model *m, mbd_data *d, int body, double R[9], double p[3])
{
    int rc = check_query(m, d, body, 0, "mbd_body_pose");
    if (rc)
        return rc;
    if (R)
        memcpy(R, d->R0[body], 9 * sizeof(double));
    if (p)
        memcpy(p, d->p0[body], 3 * sizeof(double));
    return MBD_OK;
}

int mbd_body_velocity(const mbd_model *m, mbd_data *d, int body, mbd_axes axes, double v[6])
{
    int rc = check_query(m, d, body, 1, "mbd_body_velocity");
    if (!rc)
        rc = check_axes(axes, "mbd_body_velocity");
    if (!rc && !v)
        rc = mbd__fail(MBD_ERR_NULL, "mbd_body_velocity: output is NULL");
    if (rc)
        return rc;
    to_axes(v, d->R0[body], d->v[body], axes);
    to_axes(v + 3, d->R0[body], d->v[body] + 3, axes);
    return MBD_OK;
}

/* classical acceleration of a body point P (body coordinates): the spatial acceleration
 * shifted to P plus omega x v_P */
static void point_acc_body(const mbd_data *d, int body, const double P[3], double acc[3])
{
    const double *v = d->v[body], *a = d->a[body];
    double vP[3], t[3];
    mbd__cross3(vP, v, P);
    mbd__cross3(acc, a, P);
    for (int k = 0; k < 3; k++) {
        vP[k] += v[3 + k];
        acc[k] += a[3 + k];
    }
    mbd__cross3(t, v, vP);
    for (int k = 0; k < 3; k++)
        acc[k] += t[k];
}

int mbd_body_acceleration(const mbd_model *m, mbd_data *d, int body, mbd_axes axes, double a[6])
{
    static const double origin[3] = { 0 };
    int rc = check_query(m, d, body, 1, "mbd_body_acceleration");
    if (!rc)
        rc = check_axes(axes, "mbd_body_acceleration");
    if (!rc && !a)
        rc = mbd__fail(MBD_ERR_NULL, "mbd_body_acceleration: output is NULL");
    if (rc)
        return rc;
    double lin[3];
    point_acc_body(d, body, origin, lin);
    to_axes(a, d->R0[body], d->a[body], axes);
    to_axes(a + 3, d->R0[body], lin, axes);
    return MBD_OK;
}

static int check_point(const double *P, const double *out, const char *fn)
{
    if (!P || !out)
        return mbd__fail(MBD_ERR_NULL, "%s: NULL point or output", fn);
    if (mbd__find_nonfinite(P, 3) >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "%s: non-finite point", fn);
    return MBD_OK;
}

int mbd_point_position(const mbd_model *m, mbd_data *d, int body, const double P[3], double p[3])
{
    int rc = check_query(m, d, body, 0, "mbd_point_position");
    if (!rc)
        rc = check_point(P, p, "mbd_point_position");
    if (rc)
        return rc;
    mbd__mat3_vec(p, d->R0[body], P);
    for (int k = 0; k < 3; k++)
        p[k] += d->p0[body][k];
    return MBD_OK;
}

int mbd_point_velocity(const mbd_model *m, mbd_data *d, int body, const double P[3],
                       mbd_axes axes, double vel[3])
{
    int rc = check_query(m, d, body, 1, "mbd_point_velocity");
    if (!rc)
        rc = check_point(P, vel, "mbd_point_velocity");
    if (!rc)
        rc = check_axes(axes, "mbd_point_velocity");
    if (rc)
        return rc;
    const double *v = d->v[body];
    double vP[3];
    mbd__cross3(vP, v, P);
    for (int k = 0; k < 3; k++)
        vP[k] += v[3 + k];
    to_axes(vel, d->R0[body], vP, axes);
    return MBD_OK;
}

int mbd_point_acceleration(const mbd_model *m, mbd_data *d, int body, const double P[3],
                           mbd_axes axes, double acc[3])
{
    int rc = check_query(m, d, body, 1, "mbd_point_acceleration");
    if (!rc)
        rc = check_point(P, acc, "mbd_point_acceleration");
    if (!rc)
        rc = check_axes(axes, "mbd_point_acceleration");
    if (rc)
        return rc;
    double aP[3];
    point_acc_body(d, body, P, aP);
    to_axes(acc, d->R0[body], aP, axes);
    return MBD_OK;
}
