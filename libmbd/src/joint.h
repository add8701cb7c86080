/* joint.h - the joint model (RBDA's jcalc), the one place that knows joint types, with
 * joint.c for the multi-DOF joints. For a body's joint at (q, qd, qdd) it gives the
 * transform X from the parent body frame to the body frame, the motion subspace S in body
 * axes (6 x nv, column-major), the joint velocity vJ = S qd and the joint acceleration
 * aJ = S qdd + cJ, with cJ = (dS/dt) qd taken in body axes. The algorithms call it through
 * four operations:
 *   mbd__joint_angles      the sines and cosines of q's joint angles, before a recursion
 *   mbd__body_step         X_i, v_i = X_i v_p + vJ, a_i = X_i a_p + aJ + v_i x vJ
 *   mbd__joint_project     tau_i = S_i^T f_i
 *   mbd__joint_to_parent   f_p += X_i^T f_i
 * Revolute and prismatic joints along a coordinate axis (most real joints) take shorter
 * forms of the same arithmetic: X_J is then a plane rotation or a shift, S = +-e_k. */
#ifndef MBD_JOINT_H
#define MBD_JOINT_H

#include <string.h>

#include "kernels.h"
#include "layout.h"

/* E_J = R^T for the rotation by angle q about the unit axis a (Rodrigues), with
 * sc = (sin q, cos q) */
MBD__INLINE void mbd__axis_rotation(double E[9], const double a[3], const double sc[2])
{
    double s = sc[0], c = sc[1];
    double t = 1.0 - c;
    double tx = t * a[0], ty = t * a[1], tz = t * a[2];
    double sx = s * a[0], sy = s * a[1], sz = s * a[2];
    E[0] = c + tx * a[0];   E[1] = tx * a[1] + sz;  E[2] = tx * a[2] - sy;
    E[3] = tx * a[1] - sz;  E[4] = c + ty * a[1];   E[5] = ty * a[2] + sx;
    E[6] = tx * a[2] + sy;  E[7] = ty * a[2] - sx;  E[8] = c + tz * a[2];
}

/* X = X_J X_tree, with the joint's rotation EJ (NULL: none) and its displacement rJ in
 * joint-frame coordinates (NULL: none) */
MBD__INLINE void mbd__joint_compose(mbd_xform *X, const mbd_body *b, const double *EJ, const double *rJ)
{
    const double *TE = b->tree_E;
    if (!EJ)
        memcpy(X->E, TE, sizeof X->E);
    else if (b->tree_rotates)
        mbd__mat3_mul(X->E, EJ, TE);
    else
        memcpy(X->E, EJ, sizeof X->E);
    double d[3] = { 0.0, 0.0, 0.0 };
    if (rJ && b->tree_rotates)
        mbd__mat3t_vec(d, TE, rJ);
    else if (rJ)
        memcpy(d, rJ, sizeof d);
    X->r[0] = b->tree_r[0] + d[0];
    X->r[1] = b->tree_r[1] + d[1];
    X->r[2] = b->tree_r[2] + d[2];
}

/* Writes the entries of the joint's S that never change into Sbuf (once, when the workspace
 * is made): all of a 1-DOF joint's; mbd__joint_calc_multi then writes only the others
 * (joint.c). */
void mbd__joint_init_subspace(const mbd_body *b, double *Sbuf);
/* Writes the transform of an aligned joint (axis_k >= 0) at q = 0, X_T itself, into X (once,
 * when the workspace is made): the entries that do not depend on q stay, and
 * mbd__aligned_transform_k writes only the others. */
void mbd__joint_init_transform(const mbd_body *b, mbd_xform *X);
/* Spherical, floating and free joints (joint.c). */
void mbd__joint_calc_multi(const mbd_body *b, const double *q, const double *sc,
                           const double *qd, const double *qdd, mbd_xform *X, double *Sbuf,
                           double vJ[6], double aJ[6]);

/* ---- revolute and prismatic joints along a coordinate axis +-e_k ----
 * Most real joints are. Their X_J is a plane rotation or a shift along e_k and S = +-e_k,
 * so the step v_i = X v_p + vJ, a_i = X a_p + aJ + v_i x vJ is done as X_J (X_T v_p) with
 * the zeros left out, and tau = S^T f is one component. The results are the generic path's up
 * to rounding; k is a constant in each inlined copy, so the vectors stay in registers. */

/* w = E w and u = E u for a rotation E about e_j alone: only the plane (j1, j2) turns */
MBD__INLINE void mbd__plane_turn(const int j, const double E[9], double w[3], double u[3])
{
    const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
    const double a = E[3 * j1 + j1], b = E[3 * j1 + j2], c = E[3 * j2 + j1], d = E[3 * j2 + j2];
    double t = a * w[j1] + b * w[j2]; w[j2] = c * w[j1] + d * w[j2]; w[j1] = t;
    t = a * u[j1] + b * u[j2]; u[j2] = c * u[j1] + d * u[j2]; u[j1] = t;
}

/* a motion vector [w; u] from parent axes to joint-frame axes through the fixed placement
 * X_T: [E_T w; E_T (u - r x w)] */
MBD__INLINE void mbd__tree_motion(const mbd_body *b, double w[3], double u[3])
{
    const double *r = b->tree_r, *E = b->tree_E;
    /* u - r x w as two multiply-adds onto u, without forming r x w */
    double u0 = (u[0] + r[2] * w[1]) - r[1] * w[2];
    double u1 = (u[1] + r[0] * w[2]) - r[2] * w[0];
    double u2 = (u[2] + r[1] * w[0]) - r[0] * w[1];
    u[0] = u0; u[1] = u1; u[2] = u2;
    if (!b->tree_rotates)
        return;
    if (b->tree_rotates == MBD__TURN_GENERAL) {
        mbd__mat3_vec(w, E, w);
        mbd__mat3_vec(u, E, u);
    } else if (b->tree_rotates == MBD__TURN_X) {
        mbd__plane_turn(0, E, w, u);
    } else if (b->tree_rotates == MBD__TURN_Y) {
        mbd__plane_turn(1, E, w, u);
    } else {
        mbd__plane_turn(2, E, w, u);
    }
}

/* The transform X of a joint along +e_k at coordinate x (the axis's sign taken out), and for a
 * revolute joint c = cos x, s = sin x (1, 0 for a prismatic one), from sc = (sin q, cos q) of
 * its coordinate q = +-x (mbd__joint_angles). Only the entries of X that depend on x: the
 * others were written when the workspace was made (mbd__joint_init_transform). Every writer of
 * an aligned joint's X goes through here (its steps, and mbd__update_transforms for CRBA and
 * the energies; mbd__joint_calc never gets an aligned joint), so X does not depend on which
 * algorithm ran before. */
MBD__INLINE void mbd__aligned_transform_k(const int k, const mbd_body *b, double x,
                                          const double sc[2], mbd_xform *X, double *cp,
                                          double *sp)
{
    const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
    double c = 1.0, s = 0.0;
    if (b->type == MBD_JOINT_REVOLUTE) {
        s = b->axis[k] * sc[0];   /* sin is odd: exactly sin x */
        c = sc[1];
        /* E = E_J E_T: rows i1, i2 of E_T turn, row k stays; r = r_T */
        if (b->tree_rotates) {
            const double *T = b->tree_E;
            for (int j = 0; j < 3; j++) {
                X->E[3 * i1 + j] = c * T[3 * i1 + j] + s * T[3 * i2 + j];
                X->E[3 * i2 + j] = c * T[3 * i2 + j] - s * T[3 * i1 + j];
            }
        } else {
            X->E[3 * i1 + i1] = c; X->E[3 * i1 + i2] = s;
            X->E[3 * i2 + i1] = -s; X->E[3 * i2 + i2] = c;
        }
    } else if (b->tree_rotates) {
        /* E = E_T, r = r_T + E_T^T (x e_k) */
        const double *T = b->tree_E;
        for (int j = 0; j < 3; j++)
            X->r[j] = b->tree_r[j] + x * T[3 * k + j];
    } else {
        X->r[k] = b->tree_r[k] + x;
    }
    *cp = c;
    *sp = s;
}

/* mbd__aligned_transform_k for the body's own k, at its coordinate q */
MBD__INLINE void mbd__aligned_transform(const mbd_body *b, double q, const double sc[2],
                                        mbd_xform *X)
{
    double c, s, x = b->axis[b->axis_k] * q;
    switch (b->axis_k) {
    case 0: mbd__aligned_transform_k(0, b, x, sc, X, &c, &s); break;
    case 1: mbd__aligned_transform_k(1, b, x, sc, X, &c, &s); break;
    default: mbd__aligned_transform_k(2, b, x, sc, X, &c, &s); break;
    }
}

/* Joint transform X, vJ = S qd and aJ = S qdd + (dS/dt) qd for body b at its coordinates q,
 * rates qd and accelerations qdd (NULL: zero), and sc the (sin, cos) pairs of its joint
 * angles (mbd__joint_angles). A multi-DOF joint writes the entries of its S
 * that depend on q into Sbuf, whose constant entries mbd__joint_init_subspace put there when
 * the workspace was made; a 1-DOF joint's S is all constant and taken from the body. */
MBD__INLINE void mbd__joint_calc(const mbd_body *b, const double *q, const double *sc,
                                   const double *qd, const double *qdd, mbd_xform *X,
                                   double *Sbuf, double vJ[6], double aJ[6])
{
    double EJ[9], rJ[3];
    switch (b->type) {
    case MBD_JOINT_FIXED:
        mbd__joint_compose(X, b, NULL, NULL);
        break;
    case MBD_JOINT_REVOLUTE:
        mbd__axis_rotation(EJ, b->axis, sc);
        mbd__joint_compose(X, b, EJ, NULL);
        break;
    case MBD_JOINT_PRISMATIC:
        rJ[0] = b->axis[0] * q[0]; rJ[1] = b->axis[1] * q[0]; rJ[2] = b->axis[2] * q[0];
        mbd__joint_compose(X, b, NULL, rJ);
        break;
    case MBD_JOINT_HELICAL: {
        double d = b->lead * q[0];   /* the axis is fixed by the rotation about it */
        mbd__axis_rotation(EJ, b->axis, sc);
        rJ[0] = b->axis[0] * d; rJ[1] = b->axis[1] * d; rJ[2] = b->axis[2] * d;
        mbd__joint_compose(X, b, EJ, rJ);
        break;
    }
    default:
        mbd__joint_calc_multi(b, q, sc, qd, qdd, X, Sbuf, vJ, aJ);
        return;
    }
    /* constant S = [turns a; lead a] (1-DOF joints; a fixed joint's axis is zero): cJ = 0,
       vJ = S qd, aJ = S qdd, from the body rather than the workspace's copy of S, which
       the recursions would have to stream in */
    double v = b->nv == 1 && qd ? qd[0] : 0.0, a = b->nv == 1 && qdd ? qdd[0] : 0.0;
    double wa = b->turns, wl = b->lead;
    for (int k = 0; k < 3; k++) {
        vJ[k] = wa * b->axis[k] * v;
        aJ[k] = wa * b->axis[k] * a;
        vJ[3 + k] = wl * b->axis[k] * v;
        aJ[3 + k] = wl * b->axis[k] * a;
    }
}

/* the body's motion (v, a) and transform X from its parent's motion (vp, ap), joint along
 * axis[k] e_k (axis[k] = +-1); x, xd, xdd are the joint's coordinate, rate and acceleration,
 * and sc = (sin x, cos x) of that coordinate (mbd__joint_angles). X first, then v, then a, so
 * that few values are live at once. */
MBD__INLINE void mbd__aligned_motion_k(const int k, const mbd_body *b, double x,
                                       const double sc[2], double xd, double xdd,
                                       const double vp[6], const double ap[6], mbd_xform *X,
                                       double v[6], double a[6])
{
    const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
    const int revolute = b->type == MBD_JOINT_REVOLUTE;
    double sg = b->axis[k], c, s;
    x *= sg; xd *= sg; xdd *= sg;   /* now along +e_k */
    mbd__aligned_transform_k(k, b, x, sc, X, &c, &s);
    /* X_J turns components i1, i2 by -x (revolute) or shifts the origin by x e_k, so that
       u -= x e_k x w (prismatic) */
#define MBD__JOINT_XFORM(w, u) do { \
        if (revolute) { \
            double t1 = c * w[i1] + s * w[i2]; w[i2] = c * w[i2] - s * w[i1]; w[i1] = t1; \
            t1 = c * u[i1] + s * u[i2]; u[i2] = c * u[i2] - s * u[i1]; u[i1] = t1; \
        } else { \
            u[i1] += x * w[i2]; u[i2] -= x * w[i1]; \
        } } while (0)
    /* v = X v_p + vJ */
    double w[3] = { vp[0], vp[1], vp[2] }, u[3] = { vp[3], vp[4], vp[5] };
    mbd__tree_motion(b, w, u);
    MBD__JOINT_XFORM(w, u);
    if (revolute)
        w[k] += xd;
    else
        u[k] += xd;
    v[0] = w[0]; v[1] = w[1]; v[2] = w[2]; v[3] = u[0]; v[4] = u[1]; v[5] = u[2];
    /* a = X a_p + aJ + v x vJ, with v x vJ = xd [w x e_k; u x e_k] (revolute) or
       xd [0; w x e_k] (prismatic) */
    double aw[3] = { ap[0], ap[1], ap[2] }, au[3] = { ap[3], ap[4], ap[5] };
    mbd__tree_motion(b, aw, au);
    MBD__JOINT_XFORM(aw, au);
#undef MBD__JOINT_XFORM
    if (revolute) {
        aw[k] += xdd;
        aw[i1] += xd * w[i2]; aw[i2] -= xd * w[i1];
        au[i1] += xd * u[i2]; au[i2] -= xd * u[i1];
    } else {
        au[k] += xdd;
        au[i1] += xd * w[i2]; au[i2] -= xd * w[i1];
    }
    a[0] = aw[0]; a[1] = aw[1]; a[2] = aw[2]; a[3] = au[0]; a[4] = au[1]; a[5] = au[2];
}

/* mbd__aligned_motion_k for the body's own k (b->axis_k >= 0) */
MBD__INLINE void mbd__aligned_motion(const mbd_body *b, double x, const double sc[2],
                                     double xd, double xdd, const double vp[6],
                                     const double ap[6], mbd_xform *X, double v[6], double a[6])
{
    switch (b->axis_k) {
    case 0: mbd__aligned_motion_k(0, b, x, sc, xd, xdd, vp, ap, X, v, a); break;
    case 1: mbd__aligned_motion_k(1, b, x, sc, xd, xdd, vp, ap, X, v, a); break;
    default: mbd__aligned_motion_k(2, b, x, sc, xd, xdd, vp, ap, X, v, a); break;
    }
}

/* ---- Tait-Bryan joints (spherical, floating) ---- */

/* Tait-Bryan part shared by spherical and floating joints, the angles' (sin, cos) pairs in sc
 * (mbd__joint_angles), their rates rd and accelerations rdd (NULL: zero): EJ = R^T (eq 22's
 * A^10, the transpose of Rx(theta) Ry(psi) Rz(phi)); the angular columns of S in body axes,
 * whose variable entries go to Sw (column 0 is (EJ[0], EJ[3], EJ[6]), column 1 is
 * (sin phi, cos phi, 0), column 2 is e3); w = Sw rd, the angular velocity, and
 * dw = Sw rdd + (dSw/dt) rd. */
MBD__INLINE void mbd__tait_bryan(const double sc[6], const double *rd, const double *rdd,
                                 double EJ[9], double Sw[5], double w[3], double dw[3])
{
    double st = sc[0], ct = sc[1], sp = sc[2], cp = sc[3], sf = sc[4], cf = sc[5];
    double spcf = sp * cf, spsf = sp * sf;
    EJ[0] = cp * cf;   EJ[1] = ct * sf + st * spcf;  EJ[2] = st * sf - ct * spcf;
    EJ[3] = -cp * sf;  EJ[4] = ct * cf - st * spsf;  EJ[5] = st * cf + ct * spsf;
    EJ[6] = sp;        EJ[7] = -st * cp;             EJ[8] = ct * cp;
    /* omega_body = Rz(phi)^T Ry(psi)^T e1 thd + Rz(phi)^T e2 psd + e3 phd */
    Sw[0] = EJ[0]; Sw[1] = EJ[3]; Sw[2] = sp; Sw[3] = sf; Sw[4] = cf;
    w[0] = w[1] = w[2] = dw[0] = dw[1] = dw[2] = 0.0;
    if (rd) {
        double thd = rd[0], psd = rd[1], phd = rd[2];
        w[0] = EJ[0] * thd + sf * psd;
        w[1] = EJ[3] * thd + cf * psd;
        w[2] = sp * thd + phd;
        /* d/dt of the first two columns, contracted with (thd, psd) */
        dw[0] = thd * (-spcf * psd - cp * sf * phd) + psd * cf * phd;
        dw[1] = thd * (spsf * psd - cp * cf * phd) - psd * sf * phd;
        dw[2] = thd * cp * psd;
    }
    if (rdd) {
        dw[0] += EJ[0] * rdd[0] + sf * rdd[1];
        dw[1] += EJ[3] * rdd[0] + cf * rdd[1];
        dw[2] += sp * rdd[0] + rdd[2];
    }
}

/* acc += X^T f: the wrench f on the body carried to its parent, for an aligned joint with
 * no placement rotation (E = I for prismatic, a plane rotation about e_k for revolute). X is
 * rebuilt from the joint's (sin, cos) sc and coordinate q as mbd__aligned_transform_k made
 * it, to the bit, so that the backward pass need not stream X in again. */
MBD__INLINE void mbd__aligned_force_k(const int k, const mbd_body *b, const double sc[2],
                                      double q, const double f[6], double acc[6])
{
    const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
    double n[3] = { f[0], f[1], f[2] }, g[3] = { f[3], f[4], f[5] };
    double r[3] = { b->tree_r[0], b->tree_r[1], b->tree_r[2] };
    if (b->type == MBD_JOINT_REVOLUTE) {
        double c = sc[1], s = b->axis[k] * sc[0];
#define MBD__UNTURN(p) do { double t1 = c * p[i1] - s * p[i2]; \
                            p[i2] = s * p[i1] + c * p[i2]; p[i1] = t1; } while (0)
        MBD__UNTURN(n); MBD__UNTURN(g);
#undef MBD__UNTURN
    } else {
        r[k] += b->axis[k] * q;
    }
    acc[0] += n[0] + (r[1] * g[2] - r[2] * g[1]);
    acc[1] += n[1] + (r[2] * g[0] - r[0] * g[2]);
    acc[2] += n[2] + (r[0] * g[1] - r[1] * g[0]);
    acc[3] += g[0]; acc[4] += g[1]; acc[5] += g[2];
}

/* acc += X^T f for body b's transform X (X^T f is f in the parent's frame); sc and q are
 * the joint's (sin, cos) pairs and coordinates, as for mbd__joint_calc */
MBD__INLINE void mbd__joint_to_parent(const mbd_body *b, const mbd_xform *X,
                                      const double *sc, const double *q, const double f[6],
                                      double acc[6])
{
    if (b->axis_k >= 0 && !b->tree_rotates) {
        switch (b->axis_k) {
        case 0: mbd__aligned_force_k(0, b, sc, q[0], f, acc); return;
        case 1: mbd__aligned_force_k(1, b, sc, q[0], f, acc); return;
        default: mbd__aligned_force_k(2, b, sc, q[0], f, acc); return;
        }
    }
    double t[6];
    mbd__xform_force_inv(t, X, f);
    for (int k = 0; k < 6; k++)
        acc[k] += t[k];
}

/* tau = S^T f for the body's joint (S its motion subspace, nv columns) */
MBD__INLINE void mbd__joint_project(const mbd_body *b, const double *S, const double f[6],
                                    double *tau)
{
    if (b->axis_k >= 0) {
        tau[0] = b->axis[b->axis_k] * f[b->type == MBD_JOINT_REVOLUTE ? b->axis_k : 3 + b->axis_k];
        return;
    }
    if (b->nv <= 1) {   /* fixed joints have no DOF */
        if (b->nv == 1) {   /* S = [turns a; lead a], from the body (see mbd__joint_calc) */
            const double *x = b->axis;
            tau[0] = b->turns * (x[0] * f[0] + x[1] * f[1] + x[2] * f[2])
                   + b->lead * (x[0] * f[3] + x[1] * f[4] + x[2] * f[5]);
        }
        return;
    }
    /* the columns of multi-DOF joints are purely angular (spherical) or three linear then
       three angular (floating, free) */
    if (b->type != MBD_JOINT_SPHERICAL) {
        for (int j = 0; j < 3; j++, S += 6)
            tau[j] = S[3] * f[3] + S[4] * f[4] + S[5] * f[5];
        tau += 3;
    }
    if (b->type == MBD_JOINT_FREE) {   /* the angular columns are the body axes */
        tau[0] = f[0]; tau[1] = f[1]; tau[2] = f[2];
        return;
    }
    /* Tait-Bryan: the angular columns are (EJ[0], EJ[3], sin psi), (sin phi, cos phi, 0), e3
       (mbd__tait_bryan) */
    tau[0] = S[0] * f[0] + S[1] * f[1] + S[2] * f[2];
    tau[1] = S[6] * f[0] + S[7] * f[1];
    tau[2] = f[2];
}


/* An aligned joint's S = sg e_j as (j, sg): j = k for a revolute joint along +-e_k, 3 + k
 * for a prismatic one; j = -1 for every other joint */
MBD__INLINE int mbd__aligned_column(const mbd_body *b, double *sg)
{
    if (b->axis_k < 0)
        return -1;
    *sg = b->axis[b->axis_k];
    return b->type == MBD_JOINT_REVOLUTE ? b->axis_k : 3 + b->axis_k;
}

/* Whether X_i of an aligned joint is its own plane turn (revolute) or shift (prismatic)
 * alone, its placement not turning: X's rotation then has entries c = E[i1][i1] and
 * s = E[i1][i2] in the plane (i1, i2) = (k + 1, k + 2) mod 3 */
MBD__INLINE int mbd__aligned_unturned(const mbd_body *b)
{
    return b->axis_k >= 0 && !b->tree_rotates;
}

/* ---- the four operations the algorithms call ---- */

/* The sines and cosines of the joint angles in q into d->trig, four at a time, so that no
 * recursion takes one angle's alone; the joint steps read them there (from 2 angle). Every
 * caller of a joint step or transform calls this first for the same q. */
MBD__INLINE void mbd__joint_angles(const mbd_model *m, mbd_data *d, const double *q)
{
    const int *idx = m->angle_q;
    double *t = d->trig;
    for (int j = 0; j < m->nangle; j += 4, idx += 4, t += 8) {
        double x[4] = { q[idx[0]], q[idx[1]], q[idx[2]], q[idx[3]] }, s[4], c[4];
        mbd__sincos4(x, s, c);
#if defined(MBD__HAVE_VECTORS)
        mbd__interleave4(s, c, t);
#else
        for (int k = 0; k < 4; k++) {
            t[2 * k] = s[k];
            t[2 * k + 1] = c[k];
        }
#endif
    }
}

/* f = I a + v x* I v for body i (ks: the kernel set); a NULL: v x* I v alone */
MBD__INLINE void mbd__body_wrench_of(const int ks, const mbd_model *m, int i, const double v[6],
                                     const double *a, double f[6])
{
    static const double rest[6] = { 0 };
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        if (!a)
            mbd__velocity_wrench4(f, &m->inertia4[i], mbd__load3(v), mbd__load3(v + 3));
        else
            mbd__body_wrench4(f, &m->inertia4[i], mbd__load3(v), mbd__load3(v + 3),
                              mbd__load3(a), mbd__load3(a + 3));
        return;
    }
#endif
    (void)ks;
    mbd__body_wrench(f, &m->inertia[i], v, a ? a : rest);
}

#if defined(MBD__HAVE_AVX2_SET)
/* The forward step in vector registers, for the joints that have one (an aligned joint, or
 * a floating root whose placement does not turn); 0 for the others. slot non-NULL: v and a
 * are its two halves (0-5, 6-11), and it takes four-wide stores. */
MBD__INLINE int mbd__body_step4(const mbd_model *m, mbd_data *d, int i, const double *q,
                                const double *qd, const double *qdd, const double *vp,
                                const double ap[6], double v[6], double a[6], double *f,
                                double *slot)
{
    static const double rest[6] = { 0 };
    const mbd_body *b = &m->body[i];
    const double *sc = d->trig + 2 * b->angle;
    mbd_xform *X = &d->X[i];
    mbd__v4 mo[4];
    if (b->axis_k >= 0) {
        const int revolute = b->type == MBD_JOINT_REVOLUTE;
        const int turn = b->tree_rotates - 1;   /* -1 none, 0-2 about e_0..e_2, 3 general */
        const mbd__rot4 *T = m->tree_rot4 + i;
        const double *pv = vp ? vp : rest, qi = q[b->qadr], qdi = qd[b->vadr], qddi = qdd[b->vadr];
#define MBD__STEP4(k) do { \
            double sg = b->axis[k], x = sg * qi, c, s; \
            mbd__aligned_transform_k(k, b, x, sc, X, &c, &s); \
            mbd__aligned_motion4_k(k, revolute, x, c, s, sg * qdi, sg * qddi, turn, T, b->tree_r, \
                                   pv, ap, mo); \
        } while (0)
        switch (b->axis_k) {
        case 0: MBD__STEP4(0); break;
        case 1: MBD__STEP4(1); break;
        default: MBD__STEP4(2); break;
        }
#undef MBD__STEP4
    } else if (b->type == MBD_JOINT_FLOATING && !vp && !b->tree_rotates) {
        const double *qi = q + b->qadr, *qdi = qd + b->vadr, *qddi = qdd + b->vadr;
        double Sw[5], w[3], dw[3], *S = d->S + 6 * b->vadr;
        mbd__tait_bryan(sc, qdi + 3, qddi + 3, X->E, Sw, w, dw);   /* E = EJ: no turn */
        for (int k = 0; k < 3; k++)
            X->r[k] = b->tree_r[k] + qi[k];
        mbd__floating_root4(X->E, w, dw, qdi, qddi, ap ? ap + 3 : rest, S, mo);
        S[18] = Sw[0]; S[19] = Sw[1]; S[20] = Sw[2]; S[24] = Sw[3]; S[25] = Sw[4];
    } else {
        return 0;
    }
    if (slot) {
        /* in this order, each store's fourth lane overwritten by the next one's first, the
           last one's in the slot's spare doubles */
        mbd__store4(slot, mo[0]);
        mbd__store4(slot + 3, mo[1]);
        mbd__store4(slot + 6, mo[2]);
        mbd__store4(slot + 9, mo[3]);
    } else {
        mbd__store3(v, mo[0]);
        mbd__store3(v + 3, mo[1]);
        mbd__store3(a, mo[2]);
        mbd__store3(a + 3, mo[3]);
    }
    if (f && !ap)
        mbd__velocity_wrench4(f, &m->inertia4[i], mo[0], mo[1]);
    else if (f)
        mbd__body_wrench4(f, &m->inertia4[i], mo[0], mo[1], mo[2], mo[3]);
    return 1;
}
#endif

/* The forward step of body i (RBDA Table 5.1): X_i, v_i = X_i v_p + vJ and
 * a_i = X_i a_p + aJ + v_i x vJ from the parent's vp, ap (vp NULL for a root, with ap =
 * [0; the world's acceleration]); with f non-NULL also the body wrench
 * f_i = I_i a_i + v_i x* I_i v_i. qd and qdd are never NULL (d->zero_rates stands for
 * rates not given); d->trig holds q's angles (mbd__joint_angles). ks is the kernel set;
 * slot as for mbd__body_step4. ap NULL: the parent at rest and qdd zero (ABA's first pass),
 * so that a gets the velocity product c = v x vJ and f, if asked, v x* I v alone. */
MBD__INLINE void mbd__body_step(const int ks, const mbd_model *m, mbd_data *d, int i,
                                const double *q, const double *qd, const double *qdd,
                                const double *vp, const double ap[6], double v[6],
                                double a[6], double *f, double slot[16])
{
    static const double rest[6] = { 0 };
    const mbd_body *b = &m->body[i];
    const double *sc = d->trig + 2 * b->angle;
    mbd_xform *X = &d->X[i];
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2 && mbd__body_step4(m, d, i, q, qd, qdd, vp, ap, v, a, f, slot))
        return;
#endif
    (void)slot;
    const int still = ap == NULL;
    ap = still ? rest : ap;
    if (b->axis_k >= 0) {
        mbd__aligned_motion(b, q[b->qadr], sc, qd[b->vadr], qdd[b->vadr], vp ? vp : rest, ap,
                            X, v, a);
    } else {
        double vJ[6], aJ[6], t[6];
        mbd__joint_calc(b, q + b->qadr, sc, qd + b->vadr, qdd + b->vadr, X,
                        d->S + 6 * b->vadr, vJ, aJ);
        if (!vp) {
            /* the world does not turn: v_i = vJ, a_i = X a_world + aJ = [0; E a_world] + aJ */
            mbd__mat3_vec(t, X->E, ap + 3);
            for (int k = 0; k < 3; k++) {
                v[k] = vJ[k];
                v[3 + k] = vJ[3 + k];
                a[k] = aJ[k];
                a[3 + k] = t[k] + aJ[3 + k];
            }
        } else {
            double vi[6], ai[6];
            mbd__xform_motion(vi, X, vp);
            mbd__xform_motion(ai, X, ap);
            for (int k = 0; k < 6; k++)
                vi[k] += vJ[k];
            mbd__cross_motion(t, vi, vJ);
            for (int k = 0; k < 6; k++) {
                v[k] = vi[k];
                a[k] = ai[k] + t[k] + aJ[k];
            }
        }
    }
    if (f)
        mbd__body_wrench_of(ks, m, i, v, still ? NULL : a, f);
}

/* X_i of every body for q, and S where it depends on q (mbd__update_transforms) */
MBD__INLINE void mbd__joint_transforms(const mbd_model *m, mbd_data *d, const double *q)
{
    mbd__joint_angles(m, d, q);
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        const double *sc = d->trig + 2 * b->angle;
        double vJ[6], aJ[6];
        if (b->axis_k >= 0)   /* as the aligned steps write it, to the bit (joint.h) */
            mbd__aligned_transform(b, q[b->qadr], sc, &d->X[i]);
        else
            mbd__joint_calc(b, q + b->qadr, sc, NULL, NULL, &d->X[i], d->S + 6 * b->vadr, vJ,
                            aJ);
    }
    d->q_valid = 1;
    d->poses_valid = 0;
    d->kin_valid = 0;
    d->wrench_valid = 0;
}


/* the world poses R0_i, p0_i from the X_i, root to leaves, if stale (mbd__update_poses) */
MBD__INLINE void mbd__world_poses(const mbd_model *m, mbd_data *d)
{
    if (d->poses_valid)
        return;
    for (int i = 0; i < m->nbody; i++) {
        const mbd_xform *X = &d->X[i];
        int p = m->body[i].parent;
        if (p < 0) {
            /* R0 = E^T, p0 = r */
            for (int j = 0; j < 3; j++)
                for (int k = 0; k < 3; k++)
                    d->R0[i][3 * j + k] = X->E[3 * k + j];
            memcpy(d->p0[i], X->r, sizeof d->p0[i]);
        } else {
            mbd__mat3_mul_t(d->R0[i], d->R0[p], X->E);
            mbd__mat3_vec(d->p0[i], d->R0[p], X->r);
            for (int k = 0; k < 3; k++)
                d->p0[i][k] += d->p0[p][k];
        }
    }
    d->poses_valid = 1;
}

#endif
