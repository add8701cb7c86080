/* rnea.c - inverse dynamics and the bias forces by recursive Newton-Euler (the passes are
 * in rnea_passes.h), and the wrenches the joints transmit. */
#include <string.h>

#include "mimic.h"
#include "rnea_passes.h"

static void rnea(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                 const double *qdd, const mbd_load *loads, int nloads, int need_poses,
                 double *tau)
{
    if (m->nbody >= MBD__PREFETCH_MIN_BODIES)   /* its parents' rows fetched ahead */
        mbd__rnea_prefetching(m, d, q, qd, qdd, loads, nloads, need_poses, tau);
    else
        rnea_passes(m, d, q, qd, qdd, loads, nloads, need_poses, tau, 0);
}

int mbd_inverse_dynamics(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                         const double *qdd, const mbd_load *loads, int nloads, double *tau)
{
    if (mbd__mimic_on(m, d)) return mbd__mimic_inverse_dynamics(m, d, q, qd, qdd, loads, nloads, tau);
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
    if (mbd__mimic_on(m, d)) return mbd__mimic_bias_forces(m, d, q, qd, h);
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
