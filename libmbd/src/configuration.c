/* configuration.c - moving along velocities in configuration space: q (+) v dt and its
 * inverse, which differ from plain addition only for the quaternions of free joints. */
#include <math.h>
#include <string.h>

#include "mimic.h"
#include "internal.h"

void mbd__quaternion_rotation(double R[9], const double quat[4])
{
    double n = sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3]);
    double w = quat[0] / n, x = quat[1] / n, y = quat[2] / n, z = quat[3] / n;
    R[0] = 1 - 2 * (y * y + z * z);  R[1] = 2 * (x * y - w * z);      R[2] = 2 * (x * z + w * y);
    R[3] = 2 * (x * y + w * z);      R[4] = 1 - 2 * (x * x + z * z);  R[5] = 2 * (y * z - w * x);
    R[6] = 2 * (x * z - w * y);      R[7] = 2 * (y * z + w * x);      R[8] = 1 - 2 * (x * x + y * y);
}

int mbd_rotation_from_quaternion(double R[9], const double quat[4])
{
    if (!R || !quat)
        return mbd__fail(MBD_ERR_NULL, "mbd_rotation_from_quaternion: NULL argument");
    if (mbd__find_nonfinite(quat, 4) >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "mbd_rotation_from_quaternion: non-finite quaternion");
    double n2 = quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3];
    if (!(n2 > 1e-300))
        return mbd__fail(MBD_ERR_ARGUMENT, "mbd_rotation_from_quaternion: zero quaternion");
    mbd__quaternion_rotation(R, quat);
    return MBD_OK;
}

int mbd_quaternion_from_rotation(double quat[4], const double R[9])
{
    double tb[3];
    if (!quat)
        return mbd__fail(MBD_ERR_NULL, "mbd_quaternion_from_rotation: NULL argument");
    int rc = mbd_tait_bryan_from_rotation(tb, R);   /* checks R is a rotation */
    if (rc)
        return rc;
    /* Shepperd's method: divide by the largest of the four candidates */
    double t = R[0] + R[4] + R[8], q[4];
    if (t >= R[0] && t >= R[4] && t >= R[8]) {
        double s = 2.0 * sqrt(1.0 + t);
        q[0] = 0.25 * s; q[1] = (R[7] - R[5]) / s; q[2] = (R[2] - R[6]) / s; q[3] = (R[3] - R[1]) / s;
    } else if (R[0] >= R[4] && R[0] >= R[8]) {
        double s = 2.0 * sqrt(1.0 + R[0] - R[4] - R[8]);
        q[0] = (R[7] - R[5]) / s; q[1] = 0.25 * s; q[2] = (R[1] + R[3]) / s; q[3] = (R[2] + R[6]) / s;
    } else if (R[4] >= R[8]) {
        double s = 2.0 * sqrt(1.0 + R[4] - R[0] - R[8]);
        q[0] = (R[2] - R[6]) / s; q[1] = (R[1] + R[3]) / s; q[2] = 0.25 * s; q[3] = (R[5] + R[7]) / s;
    } else {
        double s = 2.0 * sqrt(1.0 + R[8] - R[0] - R[4]);
        q[0] = (R[3] - R[1]) / s; q[1] = (R[2] + R[6]) / s; q[2] = (R[5] + R[7]) / s; q[3] = 0.25 * s;
    }
    double sign = q[0] < 0 ? -1.0 : 1.0;   /* w >= 0 */
    for (int k = 0; k < 4; k++)
        quat[k] = sign * q[k];
    return MBD_OK;
}

int mbd__check_quaternions(const mbd_model *m, const double *q, const char *fn)
{
    for (int i = 0; i < m->nbody && m->quaternion_count; i++) {
        const mbd_body *b = &m->body[i];
        if (b->type != MBD_JOINT_FREE)
            continue;
        const double *u = q + b->qadr + 3;
        double n2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2] + u[3] * u[3];
        if (!(fabs(n2 - 1.0) <= 1e-6))
            return mbd__fail(MBD_ERR_ARGUMENT,
                             "%s: body '%s': quaternion q[%d..%d] has norm %g, not 1", fn,
                             m->def[i].name, b->qadr + 3, b->qadr + 6, sqrt(n2));
    }
    return MBD_OK;
}

static int check_config_call(const mbd_model *m, const double *a, const double *b, int nb,
                             const double *out, const char *fn)
{
    if (!m || !a || !b || !out)
        return mbd__fail(MBD_ERR_NULL, "%s: NULL argument", fn);
    if (!m->finalized)
        return mbd__fail(MBD_ERR_MISUSE, "%s: the model is not finalised", fn);
    int rc = mbd__check_vector(a, m->nq, 1, "q", fn);
    if (!rc)
        rc = mbd__check_vector(b, nb, 1, nb == m->nq ? "q1" : "v", fn);
    if (!rc)
        rc = mbd__check_quaternions(m, a, fn);
    return rc;
}

int mbd_neutral_configuration(const mbd_model *m, double *q)
{
    if (m && m->mimic) return mbd__mimic_neutral_configuration(m, q);
    if (!m || !q)
        return mbd__fail(MBD_ERR_NULL, "mbd_neutral_configuration: NULL argument");
    if (!m->finalized)
        return mbd__fail(MBD_ERR_MISUSE, "mbd_neutral_configuration: the model is not finalised");
    memset(q, 0, (size_t)m->nq * sizeof *q);
    for (int i = 0; i < m->nbody; i++)
        if (m->body[i].type == MBD_JOINT_FREE)
            q[m->body[i].qadr + 3] = 1.0;
    return MBD_OK;
}

/* quaternion product a b, (w, x, y, z) */
static void quat_mul(double out[4], const double a[4], const double b[4])
{
    double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    out[0] = w; out[1] = x; out[2] = y; out[3] = z;
}

int mbd_integrate_configuration(const mbd_model *m, const double *q, const double *v, double dt,
                                double *out)
{
    if (m && m->mimic) return mbd__mimic_integrate_configuration(m, q, v, dt, out);
    static const char *fn = "mbd_integrate_configuration";
    int rc = check_config_call(m, q, v, m ? m->nv : 0, out, fn);
    if (!rc && !isfinite(dt))
        rc = mbd__fail(MBD_ERR_NONFINITE, "%s: dt is not finite", fn);
    if (rc)
        return rc;
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        const double *qi = q + b->qadr, *vi = v + b->vadr;
        double *oi = out + b->qadr;
        if (b->type != MBD_JOINT_FREE) {
            for (int k = 0; k < b->nq; k++)
                oi[k] = qi[k] + vi[k] * dt;
            continue;
        }
        for (int k = 0; k < 3; k++)
            oi[k] = qi[k] + vi[k] * dt;
        /* body-axes angular velocity: quat <- quat exp(omega dt / 2) */
        double w[3] = { vi[3] * dt, vi[4] * dt, vi[5] * dt };
        double angle = sqrt(mbd__dot3(w, w)), e[4];
        double s = angle > 1e-8 ? sin(0.5 * angle) / angle : 0.5 - angle * angle / 48.0;
        e[0] = cos(0.5 * angle); e[1] = s * w[0]; e[2] = s * w[1]; e[3] = s * w[2];
        double r[4];
        quat_mul(r, qi + 3, e);
        double n = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
        for (int k = 0; k < 4; k++)
            oi[3 + k] = r[k] / n;
    }
    return MBD_OK;
}

int mbd_configuration_difference(const mbd_model *m, const double *q0, const double *q1,
                                 double dt, double *v)
{
    if (m && m->mimic) return mbd__mimic_configuration_difference(m, q0, q1, dt, v);
    static const char *fn = "mbd_configuration_difference";
    int rc = check_config_call(m, q0, q1, m ? m->nq : 0, v, fn);
    if (!rc)
        rc = mbd__check_quaternions(m, q1, fn);
    if (!rc && !isfinite(dt))
        rc = mbd__fail(MBD_ERR_NONFINITE, "%s: dt is not finite", fn);
    if (!rc && dt == 0.0)
        rc = mbd__fail(MBD_ERR_ARGUMENT, "%s: dt must be nonzero", fn);
    if (rc)
        return rc;
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        const double *a = q0 + b->qadr, *c = q1 + b->qadr;
        double *vi = v + b->vadr;
        if (b->type != MBD_JOINT_FREE) {
            for (int k = 0; k < b->nq; k++)
                vi[k] = (c[k] - a[k]) / dt;
            continue;
        }
        for (int k = 0; k < 3; k++)
            vi[k] = (c[k] - a[k]) / dt;
        /* rotation vector of conj(q0) q1, shortest way round */
        double inv[4] = { a[3], -a[4], -a[5], -a[6] }, r[4];
        quat_mul(r, inv, c + 3);
        if (r[0] < 0)
            for (int k = 0; k < 4; k++)
                r[k] = -r[k];
        double sn = sqrt(r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
        double angle = 2.0 * atan2(sn, r[0]);
        double f = sn > 1e-12 ? angle / sn : 2.0;
        for (int k = 0; k < 3; k++)
            vi[3 + k] = f * r[1 + k] / dt;
    }
    return MBD_OK;
}
