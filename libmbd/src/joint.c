/* joint.c - the joints whose motion subspace depends on q: spherical (Tait-Bryan), floating
 * (translation then Tait-Bryan) and free (translation and a unit quaternion). joint.h has
 * the conventions and the 1-DOF joints. */
#include <math.h>
#include <string.h>

#include "internal.h"

void mbd__joint_calc_multi(const mbd_body *b, const double *q, const double *sc,
                           const double *qd, const double *qdd, mbd_xform *X, double *Sbuf,
                           double vJ[6], double aJ[6])
{
    double EJ[9], Sw[5];
    switch (b->type) {
    case MBD_JOINT_SPHERICAL:
        mbd__tait_bryan(sc, qd, qdd, EJ, Sw, vJ, aJ);
        mbd__joint_compose(X, b, EJ, NULL);
        Sbuf[0] = Sw[0]; Sbuf[1] = Sw[1]; Sbuf[2] = Sw[2];
        Sbuf[6] = Sw[3]; Sbuf[7] = Sw[4];
        vJ[3] = vJ[4] = vJ[5] = aJ[3] = aJ[4] = aJ[5] = 0.0;
        return;
    case MBD_JOINT_FLOATING:
        mbd__tait_bryan(sc, qd ? qd + 3 : NULL, qdd ? qdd + 3 : NULL, EJ, Sw, vJ, aJ);
        mbd__joint_compose(X, b, EJ, q);
        /* translation columns: the joint frame's axes seen in body axes (columns of EJ) */
        Sbuf[3] = EJ[0]; Sbuf[4] = EJ[3]; Sbuf[5] = EJ[6];
        Sbuf[9] = EJ[1]; Sbuf[10] = EJ[4]; Sbuf[11] = EJ[7];
        Sbuf[15] = EJ[2]; Sbuf[16] = EJ[5]; Sbuf[17] = EJ[8];
        Sbuf[18] = Sw[0]; Sbuf[19] = Sw[1]; Sbuf[20] = Sw[2];
        Sbuf[24] = Sw[3]; Sbuf[25] = Sw[4];
        /* vJ = [w; EJ pd], aJ = [dw; EJ pdd - w x (EJ pd)]: d(EJ)/dt = -w x EJ in body axes */
        vJ[3] = vJ[4] = vJ[5] = aJ[3] = aJ[4] = aJ[5] = 0.0;
        if (qd) {
            mbd__mat3_vec(vJ + 3, EJ, qd);
            mbd__cross3(aJ + 3, vJ + 3, vJ);
        }
        if (qdd) {
            double t[3];
            mbd__mat3_vec(t, EJ, qdd);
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
    if (b->nv == 1) {
        /* all of it: [a; 0] (revolute), [0; a] (prismatic), [a; pitch a] (helical) */
        for (int k = 0; k < 3; k++) {
            Sbuf[k] = b->turns * b->axis[k];
            Sbuf[3 + k] = b->lead * b->axis[k];
        }
        return;
    }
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

void mbd__joint_init_transform(const mbd_body *b, mbd_xform *X)
{
    if (b->axis_k >= 0) {   /* at q = 0 the joint adds nothing to its placement */
        memcpy(X->E, b->tree_E, sizeof X->E);
        memcpy(X->r, b->tree_r, sizeof X->r);
    }
}
