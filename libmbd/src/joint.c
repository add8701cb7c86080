/* joint.c - the joints whose motion subspace depends on q: spherical (Tait-Bryan), floating
 * (translation then Tait-Bryan) and free (translation and a unit quaternion). joint.h has
 * the conventions and the 1-DOF joints. */
#include <math.h>
#include <string.h>

#include "internal.h"

/* Tait-Bryan part shared by spherical and floating joints: EJ = R^T, the angular columns
 * of S in body axes (Sw, column-major: column k is the body-axes direction of rate k) and,
 * with rates, (dSw/dt) rates. */
static void tait_bryan_calc(const double tb[3], const double *rates, double EJ[9],
                            double Sw[9], double dSw[3])
{
    double sn[3], cs[3];
    mbd__sincos3(tb, sn, cs);
    double st = sn[0], ct = cs[0], sp = sn[1], cp = cs[1], sf = sn[2], cf = cs[2];
    /* EJ is the transpose of Rx(theta) Ry(psi) Rz(phi): eq 22's A^10 */
    EJ[0] = cp * cf;   EJ[1] = ct * sf + st * sp * cf;  EJ[2] = st * sf - ct * sp * cf;
    EJ[3] = -cp * sf;  EJ[4] = ct * cf - st * sp * sf;  EJ[5] = st * cf + ct * sp * sf;
    EJ[6] = sp;        EJ[7] = -st * cp;                EJ[8] = ct * cp;
    /* omega_body = Rz(phi)^T Ry(psi)^T e1 thd + Rz(phi)^T e2 psd + e3 phd */
    Sw[0] = cp * cf;  Sw[1] = -cp * sf;  Sw[2] = sp;
    Sw[3] = sf;       Sw[4] = cf;        Sw[5] = 0.0;
    Sw[6] = 0.0;      Sw[7] = 0.0;       Sw[8] = 1.0;
    if (!rates)
        return;
    double thd = rates[0], psd = rates[1], phd = rates[2];
    /* d/dt of the first two columns, contracted with (thd, psd) */
    dSw[0] = thd * (-sp * cf * psd - cp * sf * phd) + psd * cf * phd;
    dSw[1] = thd * (sp * sf * psd - cp * cf * phd) - psd * sf * phd;
    dSw[2] = thd * cp * psd;
}

void mbd__joint_calc_multi(const mbd_body *b, const double *q, const double *qd,
                           const double *qdd, mbd_xform *X, double *Sbuf, const double **S,
                           double vJ[6], double aJ[6])
{
    double EJ[9], Sw[9], dSw[3];
    switch (b->type) {
    case MBD_JOINT_SPHERICAL:
        tait_bryan_calc(q, qd, EJ, Sw, dSw);
        mbd__joint_compose(X, b, EJ, NULL);
        /* the constant entries are in place (mbd__joint_init_subspace) */
        Sbuf[0] = Sw[0]; Sbuf[1] = Sw[1]; Sbuf[2] = Sw[2];
        Sbuf[6] = Sw[3]; Sbuf[7] = Sw[4];
        *S = Sbuf;
        memset(vJ, 0, 6 * sizeof(double));
        memset(aJ, 0, 6 * sizeof(double));
        if (qd) {
            vJ[0] = Sw[0] * qd[0] + Sw[3] * qd[1];
            vJ[1] = Sw[1] * qd[0] + Sw[4] * qd[1];
            vJ[2] = Sw[2] * qd[0] + qd[2];
            aJ[0] = dSw[0]; aJ[1] = dSw[1]; aJ[2] = dSw[2];
        }
        if (qdd) {
            aJ[0] += Sw[0] * qdd[0] + Sw[3] * qdd[1];
            aJ[1] += Sw[1] * qdd[0] + Sw[4] * qdd[1];
            aJ[2] += Sw[2] * qdd[0] + qdd[2];
        }
        return;
    case MBD_JOINT_FLOATING:
        tait_bryan_calc(q + 3, qd ? qd + 3 : NULL, EJ, Sw, dSw);
        mbd__joint_compose(X, b, EJ, q);
        /* translation columns: the joint frame's axes seen in body axes (columns of EJ);
           the constant entries are in place (mbd__joint_init_subspace) */
        for (int k = 0; k < 3; k++) {
            double *s = Sbuf + 6 * k;
            s[3] = EJ[k]; s[4] = EJ[3 + k]; s[5] = EJ[6 + k];
        }
        Sbuf[18] = Sw[0]; Sbuf[19] = Sw[1]; Sbuf[20] = Sw[2];
        Sbuf[24] = Sw[3]; Sbuf[25] = Sw[4];
        *S = Sbuf;
        memset(vJ, 0, 6 * sizeof(double));
        memset(aJ, 0, 6 * sizeof(double));
        if (qd) {
            /* vJ = [Sw rates; EJ pd]; d(EJ)/dt = -omega_J x EJ in body axes, so the linear
               part of cJ is -omega_J x (EJ pd) */
            mbd__mat3_vec(vJ + 3, EJ, qd);
            vJ[0] = Sw[0] * qd[3] + Sw[3] * qd[4];
            vJ[1] = Sw[1] * qd[3] + Sw[4] * qd[4];
            vJ[2] = Sw[2] * qd[3] + qd[5];
            mbd__cross3(aJ + 3, vJ + 3, vJ);
            aJ[0] = dSw[0]; aJ[1] = dSw[1]; aJ[2] = dSw[2];
        }
        if (qdd) {
            double t[3];
            mbd__mat3_vec(t, EJ, qdd);
            aJ[0] += Sw[0] * qdd[3] + Sw[3] * qdd[4];
            aJ[1] += Sw[1] * qdd[3] + Sw[4] * qdd[4];
            aJ[2] += Sw[2] * qdd[3] + qdd[5];
            aJ[3] += t[0]; aJ[4] += t[1]; aJ[5] += t[2];
        }
        return;
    case MBD_JOINT_FREE: {
        /* q = (p, quaternion): EJ = R(quat)^T; v = (pd in joint-frame axes, omega in body axes) */
        double R[9];
        mbd__quaternion_rotation(R, q + 3);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                EJ[3 * i + j] = R[3 * j + i];
        mbd__joint_compose(X, b, EJ, q);
        for (int k = 0; k < 3; k++) {
            double *s = Sbuf + 6 * k;
            s[3] = EJ[k]; s[4] = EJ[3 + k]; s[5] = EJ[6 + k];
        }
        *S = Sbuf;
        memset(vJ, 0, 6 * sizeof(double));
        memset(aJ, 0, 6 * sizeof(double));
        if (qd) {
            /* cJ = [0; -omega x (EJ pd)] as for the floating joint, with S_omega = 1 */
            mbd__mat3_vec(vJ + 3, EJ, qd);
            vJ[0] = qd[3]; vJ[1] = qd[4]; vJ[2] = qd[5];
            mbd__cross3(aJ + 3, vJ + 3, vJ);
        }
        if (qdd) {
            double t[3];
            mbd__mat3_vec(t, EJ, qdd);
            aJ[0] += qdd[3]; aJ[1] += qdd[4]; aJ[2] += qdd[5];
            aJ[3] += t[0]; aJ[4] += t[1]; aJ[5] += t[2];
        }
        return;
    }
    default:   /* 1-DOF and fixed joints are in joint.h */
        return;
    }
}

void mbd__joint_init_subspace(const mbd_body *b, double *Sbuf)
{
    /* S = [0 Sw; EJ 0] for floating and free joints, [Sw; 0] for spherical ones, column-major;
       Sw's constant entries: column 1 has no e3 part, column 2 is e3 */
    if (b->nv < 3)
        return;
    int lin = b->type == MBD_JOINT_SPHERICAL ? 0 : 3;
    memset(Sbuf, 0, 6 * (size_t)b->nv * sizeof *Sbuf);
    double *w = Sbuf + 6 * lin;
    if (b->type == MBD_JOINT_FREE)
        w[0] = w[7] = 1.0;   /* the angular columns are the body axes */
    w[14] = 1.0;
}
