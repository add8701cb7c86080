/* kernels_derivatives.h - the four-wide (AVX2 set) forms of the derivative passes
 * (derivatives.c; the regressor's are in kernels_regressor.h). Each one computes what
 * the scalar form named in its comment computes, with 3-vectors in four-wide registers; the
 * algorithm files hold the scalar forms and pick one per kernel set (kernels.h). All are
 * always inlined, so that they compile into the AVX2 copies of their callers. */
#ifndef MBD_KERNELS_DERIVATIVES_H
#define MBD_KERNELS_DERIVATIVES_H

#include "derivatives_internal.h"
#include "kernels.h"

/* The finiteness of the entries written, summed as they are (x - x, +0 for a finite x and
 * NaN otherwise, or x itself): the total is finite when every entry is (derivatives.c, the
 * entries) */
typedef struct mbd__deriv_finite {
    double s;
#if defined(MBD__HAVE_AVX2_SET)
    mbd__v4 v;
#endif
} mbd__deriv_finite;

#if defined(MBD__HAVE_AVX2_SET)
MBD__INLINE void mbd__deriv_finite_init(mbd__deriv_finite *fin)
{
    fin->s = 0.0;
    fin->v = mbd__bcast(0.0);
}
/* 0 if every entry summed is finite */
MBD__INLINE double mbd__deriv_finite_total(mbd__deriv_finite *fin)
{
    fin->s += (fin->v[0] + fin->v[1]) + (fin->v[2] + fin->v[3]);
    return fin->s;
}
#else
MBD__INLINE void mbd__deriv_finite_init(mbd__deriv_finite *fin)
{
    fin->s = 0.0;
}
MBD__INLINE double mbd__deriv_finite_total(mbd__deriv_finite *fin)
{
    return fin->s;
}
#endif

#if defined(MBD__HAVE_AVX2_SET)
/* gcc 12 at -O2 takes the lanes of mbd__bcast's shuffle (kernels.h) for unset values in
   the arrays of broadcasts below; every element is set before it is read */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

/* ---- derivatives.c: the forward pass ---- */

/* a x b = yzx(MBD__DERIV_PRE(a, yzx(a), b, yzx(b))), so that a sum of cross products
 * shares one final lane-crossing shuffle, and a vector's shuffled form, once formed, serves
 * all its products */
#define MBD__DERIV_PRE(a, as, b, bs) ((a) * (bs) - (as) * (b))

/* The chain of DOFs of a joint other than free, in vector registers (AVX2 set): the same
 * as the scalar loop in forward_impl (derivatives.c). pose: R0's columns and p0; vp, ap:
 * the motion before the joint; v, a and motion: after it (motion: v_w, v_v, a_w, a_v, then
 * their yzx shuffles, kept along the chain by the same sums). s's lanes are broadcast from
 * memory (loads, not shuffles). */
MBD__INLINE void mbd__deriv_chain_motion4(struct mbd__deriv_ws *w, const mbd_data *d,
                                          const mbd_body *b, const mbd__v4 pose[4],
                                          const double *qd, const double *qdd, int want_psi,
                                          int v_zero, int w_zero, const double vp[8],
                                          const double ap[8], double v[8], double a[8],
                                          mbd__v4 motion[8])
{
    const mbd__v4 c0 = pose[0], c1 = pose[1], c2 = pose[2], p = pose[3], ps = MBD__YZX(p);
    mbd__v4 vw = mbd__load4(vp), vu = mbd__load4(vp + 3), aw = mbd__load4(ap);
    mbd__v4 au = mbd__load4(ap + 3);
    mbd__v4 vws = MBD__YZX(vw), vus = MBD__YZX(vu), aws = MBD__YZX(aw), aus = MBD__YZX(au);
    const double *s = d->S + 6 * b->vadr;
    double *S = w->S + 6 * b->vadr, *mo = w->mot + 20 * (size_t)b->vadr;
    unsigned char *stills = w->still + b->vadr;
    qd += b->vadr;
    qdd += b->vadr;
    for (int j = 0; j < b->nv; j++, s += 6, S += 6, mo += 20) {
        const int s_turns = !mbd__deriv_is_zero3(s);
        const mbd__v4 x = mbd__bcast(qd[j]), y = mbd__bcast(qdd[j]);
        const mbd__v4 Rsv = c0 * mbd__bcast(s[3]) + c1 * mbd__bcast(s[4]) + c2 * mbd__bcast(s[5]);
        if (w_zero && !s_turns) {
            /* a translation before any turn: S = [0; R0 s_v], psi = chi = phi = 0, whose
               motion slots keep the zeros written when the DOF was first found so (still 2) */
            const mbd__v4 Svs = MBD__YZX(Rsv);
            mbd__store4(S, mbd__bcast(0.0));
            mbd__store4(S + 3, Rsv);   /* lane 3 (zero) into the next DOF's, written later */
            if (want_psi && stills[j] != 2) {
                memset(mo, 0, 20 * sizeof *mo);
                stills[j] = 2;
            }
            au += Rsv * y;
            vu += Rsv * x;
            aus += Svs * y;
            vus += Svs * x;
            v_zero = v_zero && qd[j] == 0.0;
            continue;
        }
        const mbd__v4 Sw = c0 * mbd__bcast(s[0]) + c1 * mbd__bcast(s[1]) + c2 * mbd__bcast(s[2]);
        const mbd__v4 Sws = MBD__YZX(Sw);
        const mbd__v4 Sv = MBD__YZX(MBD__DERIV_PRE(p, ps, Sw, Sws)) + Rsv, Svs = MBD__YZX(Sv);
        mbd__store4(S, Sw);
        mbd__store4(S + 3, Sv);   /* lane 3 (zero) into the next DOF's, written later */
        mbd__v4 pw = mbd__bcast(0.0), pv = pw, pws = pw, pvs = pw;
        if (!v_zero) {
            const mbd__v4 tw = MBD__DERIV_PRE(vw, vws, Sw, Sws);
            const mbd__v4 tv = MBD__DERIV_PRE(vw, vws, Sv, Svs) + MBD__DERIV_PRE(vu, vus, Sw, Sws);
            pw = MBD__YZX(tw);
            pv = MBD__YZX(tv);
            pws = MBD__ZXY(tw);
            pvs = MBD__ZXY(tv);
        }
        if (want_psi) {
            const int still = v_zero;
            mbd__v4 tw = MBD__DERIV_PRE(aw, aws, Sw, Sws);
            mbd__v4 tv = MBD__DERIV_PRE(aw, aws, Sv, Svs) + MBD__DERIV_PRE(au, aus, Sw, Sws);
            if (!still) {
                tw += MBD__DERIV_PRE(vw, vws, pw, pws);
                tv += MBD__DERIV_PRE(vw, vws, pv, pvs) + MBD__DERIV_PRE(vu, vus, pw, pws);
            }
            stills[j] = (unsigned char)still;
            mbd__store4(mo, MBD__YZX(tw));
            mbd__store4(mo + 4, MBD__YZX(tv));
            mbd__store4(mo + 8, pw);
            mbd__store4(mo + 12, pw + pw);
            mbd__store4(mo + 16, pv + pv);
        }
        aw += Sw * y + pw * x;
        au += Sv * y + pv * x;
        vw += Sw * x;
        vu += Sv * x;
        aws += Sws * y + pws * x;
        aus += Svs * y + pvs * x;
        vws += Sws * x;
        vus += Svs * x;
        v_zero = v_zero && qd[j] == 0.0;
        w_zero = 0;
    }
    mbd__store4(v, vw);
    mbd__store4(v + 3, vu);   /* v[6] takes the spare lane */
    mbd__store4(a, aw);
    mbd__store4(a + 3, au);
    motion[0] = vw; motion[1] = vu; motion[2] = aw; motion[3] = au;
    motion[4] = vws; motion[5] = vus; motion[6] = aws; motion[7] = aus;
}

_Static_assert(sizeof(mbd_inertia) == 13 * sizeof(double), "mbd_inertia: I, h, m contiguous");

/* world_inertia, mbd__body_wrench and body_B of body i in vector registers (AVX2 set).
 * pose: R0's columns and p0, also in memory: R0's entry (r, k) at C[r cr + k ck], p0 at P;
 * motion as mbd__deriv_chain_motion4 leaves it, v and a also in memory. The lanes of
 * vectors in memory are broadcast from it (loads, where lanes of registers would be
 * lane-crossing shuffles). */
MBD__INLINE void mbd__deriv_body_terms4(struct mbd__deriv_ws *w, int i, const mbd__v4 pose[4],
                                        const double *C, int cr, int ck, const double *P,
                                        const mbd_inertia *Ib, const mbd__v4 motion[8],
                                        const double *v, const double *a)
{
    const mbd__v4 c0 = pose[0], c1 = pose[1], c2 = pose[2], p = pose[3];
    const double *Jb = Ib->I, *hb = Ib->h, m = Ib->m;
    const mbd__v4 mass = mbd__bcast(m);
    /* J0 = R0 J R0^T: row k of J R0^T is V_k = sum_l J_kl c_l, row r of J0 sum_k R0_rk V_k */
    mbd__v4 V[3], J[3], Cb[3][3], hb3[3], Pb[3], h0b[3];
    MBD__UNROLL
    for (int k = 0; k < 3; k++) {
        V[k] = c0 * mbd__bcast(Jb[3 * k]) + c1 * mbd__bcast(Jb[3 * k + 1])
             + c2 * mbd__bcast(Jb[3 * k + 2]);
        hb3[k] = mbd__bcast(hb[k]);
    }
    const mbd__v4 h = c0 * hb3[0] + c1 * hb3[1] + c2 * hb3[2];
    const mbd__v4 h0 = mass * p + h, h0s = MBD__YZX(h0);   /* h0 = R0 h + m p */
    mbd_inertia *Ic = &w->Ic[i];
    double *Icw = (double *)Ic;   /* four-wide stores, each lane 3 overwritten by the next */
    mbd__store4(Icw + 9, h0);   /* read back as broadcasts; stored again after J */
    /* the shift to the origin: - (m p + h) p^T - p h^T + (m |p|^2 + 2 p.h) 1, with
       m |p|^2 + 2 p.h = p.(2 h0 - m p); h0's entries broadcast from memory */
    mbd__v4 diag = mbd__bcast(0.0);
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {
        MBD__UNROLL
        for (int k = 0; k < 3; k++)
            Cb[r][k] = mbd__bcast(C[r * cr + k * ck]);
        Pb[r] = mbd__bcast(P[r]);
        h0b[r] = mbd__bcast(Icw[9 + r]);
        diag += Pb[r] * (2.0 * h0b[r] - mass * Pb[r]);
    }
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {
        const mbd__v4 er = { r == 0, r == 1, r == 2, 0.0 };
        J[r] = V[0] * Cb[r][0] + V[1] * Cb[r][1] + V[2] * Cb[r][2];
        J[r] += er * diag - h0b[r] * p - Pb[r] * h;
    }
    mbd__store4(Icw, J[0]);
    mbd__store4(Icw + 3, J[1]);
    mbd__store4(Icw + 6, J[2]);
    mbd__store4(Icw + 9, h0);
    Ic->m = m;
    const mbd__v4 vw = motion[0], vu = motion[1], aw = motion[2], au = motion[3];
    const mbd__v4 vws = motion[4], vus = motion[5], aws = motion[6], aus = motion[7];
    const mbd__v4 w0 = mbd__bcast(v[0]), w1 = mbd__bcast(v[1]), w2 = mbd__bcast(v[2]);
    /* I v = [n; beta], f = I a + v x* I v = [J a_w + h x a_v + w x n + u x beta;
       m a_v - h x a_w + w x beta] */
    const mbd__v4 n = J[0] * w0 + J[1] * w1 + J[2] * w2
                    + MBD__YZX(MBD__DERIV_PRE(h0, h0s, vu, vus));
    const mbd__v4 beta = mass * vu - MBD__YZX(MBD__DERIV_PRE(h0, h0s, vw, vws));
    const mbd__v4 ns = MBD__YZX(n), betas = MBD__YZX(beta);
    const mbd__v4 fw = J[0] * mbd__bcast(a[0]) + J[1] * mbd__bcast(a[1]) + J[2] * mbd__bcast(a[2])
                     + MBD__YZX(MBD__DERIV_PRE(h0, h0s, au, aus) + MBD__DERIV_PRE(vw, vws, n, ns)
                                + MBD__DERIV_PRE(vu, vus, beta, betas));
    const mbd__v4 fv = mass * au + MBD__YZX(MBD__DERIV_PRE(vw, vws, beta, betas)
                                            - MBD__DERIV_PRE(h0, h0s, aw, aws));
    double *f = w->f[i];
    mbd__store4(f, fw);
    mbd__store4(f + 3, fv);   /* lane 3 (zero) into the next body's, written later */
    /* body_B: Ms row r = K_r + (K^T)_r - u_r h - h_r u + 2 (u.h) e_r with K = [w] J: its
       rows from J's rows, its columns w x J_c (J symmetric) */
    double *B = w->B[i];
    const mbd__v4 u0 = mbd__bcast(v[3]), u1 = mbd__bcast(v[4]), u2 = mbd__bcast(v[5]);
    const mbd__v4 ub[3] = { u0, u1, u2 }, uh = 2.0 * (u0 * h0b[0] + u1 * h0b[1] + u2 * h0b[2]);
    const mbd__v4 K0 = J[2] * w1 - J[1] * w2;
    const mbd__v4 K1 = J[0] * w2 - J[2] * w0;
    const mbd__v4 K2 = J[1] * w0 - J[0] * w1;
    const mbd__v4 Kr[3] = { K0, K1, K2 };
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {
        const mbd__v4 er = { r == 0, r == 1, r == 2, 0.0 };
        const mbd__v4 Ms = Kr[r] + MBD__YZX(MBD__DERIV_PRE(vw, vws, J[r], MBD__YZX(J[r])))
                         - ub[r] * h0 - h0b[r] * vu + er * uh;
        mbd__store4(B + 3 * r, Ms);   /* lane 3 overwritten by the next store */
    }
    mbd__store4(B + 9, n);
    mbd__store4(B + 12, beta);   /* lane 3 (zero) into B's spare */
}

/* Body i's world pose as R0's columns and p0, four wide: from the world poses (poses
 * nonzero) or, as mbd__update_poses has them, R0 = R0_p E^T, p0 = p0_p + R0_p r from the
 * parent's, kept in w->pose */
MBD__INLINE void mbd__deriv_pose4(struct mbd__deriv_ws *w, const mbd_model *m,
                                  const mbd_data *d, int i, int own, mbd__v4 pose[4])
{
    if (!own) {
        const double *R0 = d->R0[i], *p0 = d->p0[i];
        pose[0] = mbd__lanes3(R0[0], R0[3], R0[6]);
        pose[1] = mbd__lanes3(R0[1], R0[4], R0[7]);
        pose[2] = mbd__lanes3(R0[2], R0[5], R0[8]);
        pose[3] = mbd__lanes3(p0[0], p0[1], p0[2]);
        return;
    }
    const mbd_xform *X = &d->X[i];
    const double *E = X->E;
    const int p = m->body[i].parent;
    if (p < 0) {   /* R0 = E^T: its columns are E's rows */
        pose[0] = mbd__lanes3(E[0], E[1], E[2]);
        pose[1] = mbd__lanes3(E[3], E[4], E[5]);
        pose[2] = mbd__lanes3(E[6], E[7], E[8]);
        pose[3] = mbd__lanes3(X->r[0], X->r[1], X->r[2]);
    } else {
        const double *P = w->pose[p];
        const mbd__v4 P0 = mbd__load4(P), P1 = mbd__load4(P + 4), P2 = mbd__load4(P + 8);
        MBD__UNROLL
        for (int c = 0; c < 3; c++)   /* column c of R0_p E^T is R0_p times E's row c */
            pose[c] = P0 * mbd__bcast(E[3 * c]) + P1 * mbd__bcast(E[3 * c + 1])
                    + P2 * mbd__bcast(E[3 * c + 2]);
        pose[3] = mbd__load4(P + 12) + P0 * mbd__bcast(X->r[0]) + P1 * mbd__bcast(X->r[1])
                + P2 * mbd__bcast(X->r[2]);
    }
    double *Q = w->pose[i];
    MBD__UNROLL
    for (int c = 0; c < 4; c++)
        mbd__store4(Q + 4 * c, pose[c]);
}

/* forward_impl's step of body i, whose joint is not free: its pose (own: kept in w->pose,
 * else read from d), the chain of its DOFs from the parent's motion vp, ap to the body's
 * v, a and, with want_psi, its terms */
MBD__INLINE void mbd__deriv_body_forward4(struct mbd__deriv_ws *w, const mbd_model *m,
                                          const mbd_data *d, int i, int own, const double *qd,
                                          const double *qdd, int want_psi, const double vp[8],
                                          const double ap[8], double v[8], double a[8])
{
    const mbd_body *b = &m->body[i];
    mbd__v4 motion[8], pose[4];
    mbd__deriv_pose4(w, m, d, i, own, pose);
    if (b->parent < 0)
        mbd__deriv_chain_motion4(w, d, b, pose, qd, qdd, want_psi, 1, 1, vp, ap, v, a, motion);
    else
        mbd__deriv_chain_motion4(w, d, b, pose, qd, qdd, want_psi, 0, 0, vp, ap, v, a, motion);
    if (want_psi) {
        if (own)   /* w->pose: R0's columns four apart, then p0 */
            mbd__deriv_body_terms4(w, i, pose, w->pose[i], 1, 4, w->pose[i] + 12,
                                   &m->inertia[i], motion, v, a);
        else
            mbd__deriv_body_terms4(w, i, pose, d->R0[i], 3, 1, d->p0[i], &m->inertia[i],
                                   motion, v, a);
    }
}

/* derivatives.c: body_terms_of, four wide (the pose from d's) */
MBD__INLINE void mbd__deriv_body_terms_at4(struct mbd__deriv_ws *w, const mbd_model *m,
                                           const mbd_data *d, int i, const double v[8],
                                           const double a[8])
{
    const mbd__v4 vw = mbd__load4(v), vu = mbd__load4(v + 3), aw = mbd__load4(a);
    const mbd__v4 au = mbd__load4(a + 3);
    const mbd__v4 motion[8] = { vw, vu, aw, au, MBD__YZX(vw), MBD__YZX(vu), MBD__YZX(aw),
                                MBD__YZX(au) };
    mbd__v4 pose[4];
    mbd__deriv_pose4(w, m, d, i, 0, pose);
    mbd__deriv_body_terms4(w, i, pose, d->R0[i], 3, 1, d->p0[i], &m->inertia[i], motion, v, a);
}

/* ---- the column operands, four DOFs at a time ---- */

/* the 3-vectors a, b, c, d of four neighbouring DOFs as components: out[0..3] their x,
 * out[4..7] their y, out[8..11] their z (lane 3 of the inputs is dropped) */
MBD__INLINE void mbd__deriv_put_columns3(double *out, mbd__v4 a, mbd__v4 b, mbd__v4 c,
                                         mbd__v4 d)
{
    const mbd__v4 ab0 = __builtin_shufflevector(a, b, 0, 4, 2, 6);   /* a0 b0 a2 b2 */
    const mbd__v4 ab1 = __builtin_shufflevector(a, b, 1, 5, 3, 7);   /* a1 b1 a3 b3 */
    const mbd__v4 cd0 = __builtin_shufflevector(c, d, 0, 4, 2, 6);
    const mbd__v4 cd1 = __builtin_shufflevector(c, d, 1, 5, 3, 7);
    mbd__store4(out, __builtin_shufflevector(ab0, cd0, 0, 1, 4, 5));
    mbd__store4(out + 4, __builtin_shufflevector(ab1, cd1, 0, 1, 4, 5));
    mbd__store4(out + 8, __builtin_shufflevector(ab0, cd0, 2, 3, 6, 7));
}

/* The forward pass's column operands of group g (colq: chi, psi_w; cold: phi, S) from
 * its DOFs' motion records (mot) and S, the lanes of the DOFs past n zero (the slots past
 * nv stay zero): what store_motion (derivatives.c) writes one DOF at a time. The loads are
 * four wide (S and GH have spare doubles past the last DOF). */
MBD__INLINE void mbd__deriv_forward_group4(struct mbd__deriv_ws *w, int g, int n)
{
    double *Q = w->colq + 4 * MBD__DERIV_NQ * (size_t)g;
    double *D = w->cold + 4 * MBD__DERIV_ND * (size_t)g;
    const double *mo = w->mot + 80 * (size_t)g, *S = w->S + 24 * (size_t)g;
    mbd__v4 x[4];
#define MBD__DERIV_PUT(out, rec, size, off)                                                        \
    do {                                                                                           \
        MBD__UNROLL                                                                                \
        for (int l = 0; l < 4; l++)                                                                \
            x[l] = l < n ? mbd__load4((rec) + (size) * l + (off)) : mbd__bcast(0.0);               \
        mbd__deriv_put_columns3(out, x[0], x[1], x[2], x[3]);                                      \
    } while (0)
    MBD__DERIV_PUT(Q, mo, 20, 0);         /* chi_w */
    MBD__DERIV_PUT(Q + 12, mo, 20, 4);    /* chi_v */
    MBD__DERIV_PUT(Q + 24, mo, 20, 8);    /* psi_w */
    MBD__DERIV_PUT(D, mo, 20, 12);        /* phi_w */
    MBD__DERIV_PUT(D + 12, mo, 20, 16);   /* phi_v */
    MBD__DERIV_PUT(D + 24, S, 6, 0);      /* S_w */
    MBD__DERIV_PUT(D + 36, S, 6, 3);      /* S_v */
}

/* The backward pass's column operands of group g (colg: G, H) from GH */
MBD__INLINE void mbd__deriv_backward_group4(struct mbd__deriv_ws *w, int g, int n)
{
    double *U = w->colg + 4 * MBD__DERIV_ND * (size_t)g;
    const double *G = w->GH + 48 * (size_t)g;
    mbd__v4 x[4];
    MBD__DERIV_PUT(U, G, 12, 0);
    MBD__DERIV_PUT(U + 12, G, 12, 3);
    MBD__DERIV_PUT(U + 24, G, 12, 6);
    MBD__DERIV_PUT(U + 36, G, 12, 9);
#undef MBD__DERIV_PUT
}

/* every group's column operands of the forward pass (forward) or of the backward pass */
MBD__INLINE void mbd__deriv_columns4(struct mbd__deriv_ws *w, int nv, int forward)
{
    int g = 0;
    for (; 4 * g + 4 <= nv; g++)
        if (forward)
            mbd__deriv_forward_group4(w, g, 4);
        else
            mbd__deriv_backward_group4(w, g, 4);
    if (4 * g < nv) {
        if (forward)
            mbd__deriv_forward_group4(w, g, nv - 4 * g);
        else
            mbd__deriv_backward_group4(w, g, nv - 4 * g);
    }
}

/* ---- derivatives.c: the backward pass ---- */


/* body i's DOFs' row operands in vector registers (AVX2 set): the same as body_rows_of
 * (derivatives.c). A lane of a vector in memory is broadcast from memory (a load, where a
 * lane of a register is a lane-crossing shuffle), and each sum of cross products shares one
 * final shuffle: a x b + c x d = yzx(MBD__DERIV_PRE(a, b) + MBD__DERIV_PRE(c, d)). The
 * subtree sums' shuffled forms are formed once per body. Lane 3 of the four-wide loads is
 * the next entry, which falls into lanes that are not kept. */
MBD__INLINE void mbd__deriv_body_rows4(struct mbd__deriv_ws *w, const mbd_body *b,
                                       const double *F, const double *B, const mbd_inertia *I)
{
    const double *Iw = (const double *)I;   /* I, h, m: 13 doubles, read four wide */
    const mbd__v4 J0 = mbd__load4(Iw), J1 = mbd__load4(Iw + 3), J2 = mbd__load4(Iw + 6);
    const mbd__v4 h = mbd__load4(Iw + 9), mass = mbd__bcast(I->m);
    const mbd__v4 M0 = mbd__load4(B), M1 = mbd__load4(B + 3), M2 = mbd__load4(B + 6);
    const mbd__v4 n = mbd__load4(B + 9), beta2 = mbd__load4(B + 12) * 2.0;
    const mbd__v4 Fw = mbd__load4(F), Fv = mbd__load4(F + 3);
    const mbd__v4 hs = MBD__YZX(h), ns = MBD__YZX(n), beta2s = MBD__YZX(beta2);
    const mbd__v4 Fws = MBD__YZX(Fw), Fvs = MBD__YZX(Fv);
    /* J x for x in memory; Ms x likewise */
#define MBD__DERIV_JX(x) (J0 * mbd__bcast((x)[0]) + J1 * mbd__bcast((x)[1]) + J2 * mbd__bcast((x)[2]))
#define MBD__DERIV_MSX(x) (M0 * mbd__bcast((x)[0]) + M1 * mbd__bcast((x)[1]) + M2 * mbd__bcast((x)[2]))
    /* the workspace's pointers read once: the four-wide stores may alias them */
    const int nvb = b->nv, j0 = b->vadr;
    const double *S = w->S + 6 * j0, *mo = w->mot + 20 * (size_t)j0;
    double *R = w->rowR + 16 * j0, *G = w->GH + 12 * j0;
    const unsigned char *stills = w->still + j0;
    for (int k = 0; k < nvb; k++, S += 6, mo += 20, R += 16, G += 12) {
        const mbd__v4 Sv = mbd__load4(S + 3), Svs = MBD__YZX(Sv);   /* lane 3: not kept */
        const int still = stills[k];
        if (still == 2) {   /* S_w = 0: R = [h x S_v; m S_v; 2 beta x S_v], G = [S_v x F_v; 0], H = 0 */
            const mbd__v4 zero = mbd__bcast(0.0);
            mbd__store4(G, MBD__YZX(MBD__DERIV_PRE(Sv, Svs, Fv, Fvs)));
            mbd__store4(G + 3, zero);
            mbd__store4(G + 6, zero);
            mbd__store3(G + 9, zero);
            mbd__store4(R, MBD__YZX(MBD__DERIV_PRE(h, hs, Sv, Svs)));
            mbd__store4(R + 3, mass * Sv);
            mbd__store4(R + 6, MBD__YZX(MBD__DERIV_PRE(beta2, beta2s, Sv, Svs)));
            continue;
        }
        const mbd__v4 Sw = mbd__load4(S), Sws = MBD__YZX(Sw);
        /* R = [Ic S; (Bc^T S)_w] = [J S_w + h x S_v; m S_v - h x S_w; Ms S_w + n x S_w +
           beta2 x S_v]; Bc S = [Ms S_w - n x S_w; S_w x beta2] begins H */
        const mbd__v4 MSw = MBD__DERIV_MSX(S), nSw = MBD__DERIV_PRE(n, ns, Sw, Sws);
        mbd__store4(R, MBD__DERIV_JX(S) + MBD__YZX(MBD__DERIV_PRE(h, hs, Sv, Svs)));
        mbd__store4(R + 3, mass * Sv - MBD__YZX(MBD__DERIV_PRE(h, hs, Sw, Sws)));
        mbd__store4(R + 6, MSw + MBD__YZX(nSw + MBD__DERIV_PRE(beta2, beta2s, Sv, Svs)));
        /* G = S x* F + Bc psi + Ic chi = [S_w x F_w + S_v x F_v + J chi_w + h x chi_v
           + Ms psi_w - n x psi_w; S_w x F_v + m chi_v - h x chi_w + psi_w x beta2] */
        const double *cw = mo, *cv = mo + 4;
        const mbd__v4 Cw = mbd__load4(cw), Cv = mbd__load4(cv);
        mbd__v4 gw = MBD__DERIV_PRE(Sw, Sws, Fw, Fws) + MBD__DERIV_PRE(Sv, Svs, Fv, Fvs)
                   + MBD__DERIV_PRE(h, hs, Cv, MBD__YZX(Cv));
        mbd__v4 gv = MBD__DERIV_PRE(Sw, Sws, Fv, Fvs) - MBD__DERIV_PRE(h, hs, Cw, MBD__YZX(Cw));
        mbd__v4 Gw = MBD__DERIV_JX(cw), Hw = MSw, Hv = mbd__bcast(0.0);
        mbd__v4 hw = -nSw, hv = MBD__DERIV_PRE(Sw, Sws, beta2, beta2s);
        if (!still) {
            /* + Bc psi in G; H = Bc S + Ic phi = [.. + J phi_w + h x phi_v; .. + m phi_v
               - h x phi_w] */
            const double *pw = mo + 8, *fw = mo + 12, *fv = mo + 16;
            const mbd__v4 Pw = mbd__load4(pw), Pws = MBD__YZX(Pw);
            const mbd__v4 Phw = mbd__load4(fw), Phv = mbd__load4(fv);
            Gw += MBD__DERIV_MSX(pw);
            gw -= MBD__DERIV_PRE(n, ns, Pw, Pws);
            gv += MBD__DERIV_PRE(Pw, Pws, beta2, beta2s);
            Hw += MBD__DERIV_JX(fw);
            hw += MBD__DERIV_PRE(h, hs, Phv, MBD__YZX(Phv));
            Hv = mass * Phv;
            hv -= MBD__DERIV_PRE(h, hs, Phw, MBD__YZX(Phw));
        }
        mbd__store4(G, Gw + MBD__YZX(gw));
        mbd__store4(G + 3, mass * Cv + MBD__YZX(gv));
        mbd__store4(G + 6, Hw + MBD__YZX(hw));
        mbd__store3(G + 9, Hv + MBD__YZX(hv));
    }
#undef MBD__DERIV_JX
#undef MBD__DERIV_MSX
}

/* derivatives.c: add_to_parent_of, four wide: B's 16 (its spare too), f's first four and the
 * inertia's first twelve */
MBD__INLINE void mbd__deriv_add_to_parent4(struct mbd__deriv_ws *w, int i, int p, int use_L)
{
    const double *F = w->f[i], *B = w->B[i], *L = w->L[i];
    const mbd_inertia *I = &w->Ic[i];
    double *fp = w->f[p], *Bp = w->B[p];
    mbd_inertia *Ip = &w->Ic[p];
    mbd__store4(fp, mbd__load4(fp) + mbd__load4(F));
    fp[4] += F[4];
    fp[5] += F[5];
    MBD__UNROLL
    for (int k = 0; k < 16; k += 4)
        mbd__store4(Bp + k, mbd__load4(Bp + k) + mbd__load4(B + k));
    const double *Iw = (const double *)I;   /* I, h, m: 13 doubles */
    double *Ipw = (double *)Ip;
    MBD__UNROLL
    for (int k = 0; k < 12; k += 4)
        mbd__store4(Ipw + k, mbd__load4(Ipw + k) + mbd__load4(Iw + k));
    Ip->m += I->m;
    if (use_L)
        MBD__UNROLL
        for (int k = 0; k < 36; k += 4)
            mbd__store4(w->L[p] + k, mbd__load4(w->L[p] + k) + mbd__load4(L + k));
}

/* ---- derivatives.c: the entries ---- */

/* lanes a..b of x and y into p[0..3], q[0..3] (either NULL: not stored) */
MBD__INLINE void mbd__deriv_store_lanes(double *p, double *q, mbd__v4 x, mbd__v4 y, int a,
                                        int b, mbd__deriv_finite *fin)
{
    if (a == 0 && b == 3 && p && q) {
        mbd__store4(p, x);
        mbd__store4(q, y);
        fin->v += (x - x) + (y - y);
        return;
    }
    MBD__UNROLL
    for (int l = 0; l < 4; l++)
        if (l >= a && l <= b) {
            if (p) {
                p[l] = x[l];
                fin->s += x[l] - x[l];
            }
            if (q) {
                q[l] = y[l];
                fin->s += y[l] - y[l];
            }
        }
}

/* GROUP(g, a, b) for the groups of four DOFs that hold lo..hi, with a..b the lanes of
 * group g in lo..hi: the first and the last group apart, the ones between whole */
#define MBD__DERIV_GROUPS(GROUP)                                                                   \
    do {                                                                                           \
        const int g0_ = lo >> 2, g1_ = hi >> 2;                                                    \
        if (g0_ == g1_) {                                                                          \
            GROUP(g0_, lo & 3, hi & 3);                                                            \
            break;                                                                                 \
        }                                                                                          \
        GROUP(g0_, lo & 3, 3);                                                                     \
        for (int g_ = g0_ + 1; g_ < g1_; g_++)                                                     \
            GROUP(g_, 0, 3);                                                                       \
        GROUP(g1_, 0, hi & 3);                                                                     \
    } while (0)


/* derivatives.c: lower_run, four wide */
MBD__INLINE void mbd__deriv_lower_run4(const int use_L, const struct mbd__deriv_ws *w,
                                       const double *R, int lo, int hi, double *rq,
                                       double *rqd, mbd__deriv_finite *fin)
{
    mbd__v4 r[15];
    MBD__UNROLL
    for (int c = 0; c < 9; c++)
        r[c] = mbd__bcast(R[c]);
    if (use_L)
        MBD__UNROLL
        for (int c = 9; c < 15; c++)
            r[c] = mbd__bcast(R[c]);
#define MBD__DERIV_LOWER_GROUP(g, a, b)                                                            \
    do {                                                                                           \
        const double *Q = w->colq + 4 * MBD__DERIV_NQ * (size_t)(g);                               \
        const double *D = w->cold + 4 * MBD__DERIV_ND * (size_t)(g);                               \
        mbd__v4 x = r[0] * mbd__load4(Q), y = r[0] * mbd__load4(D);                                \
        MBD__UNROLL                                                                                \
        for (int c = 1; c < 9; c++) {                                                              \
            x += r[c] * mbd__load4(Q + 4 * c);                                                     \
            y += r[c] * mbd__load4(D + 4 * c);                                                     \
        }                                                                                          \
        if (use_L)                                                                                 \
            MBD__UNROLL                                                                            \
            for (int c = 0; c < 6; c++)                                                            \
                x -= r[9 + c] * mbd__load4(D + 4 * (6 + c));                                       \
        mbd__deriv_store_lanes(rq ? rq + 4 * (g) : NULL, rqd ? rqd + 4 * (g) : NULL, x, y, a, b,   \
                               fin);                                                               \
    } while (0)
    MBD__DERIV_GROUPS(MBD__DERIV_LOWER_GROUP);
#undef MBD__DERIV_LOWER_GROUP
}

/* derivatives.c: upper_row, four wide */
MBD__INLINE void mbd__deriv_upper_row4(const struct mbd__deriv_ws *w, const double *S, int lo,
                                       int hi, double *rq, double *rqd, mbd__deriv_finite *fin)
{
    mbd__v4 s[6];
    MBD__UNROLL
    for (int c = 0; c < 6; c++)
        s[c] = mbd__bcast(S[c]);
#define MBD__DERIV_UPPER_GROUP(g, a, b)                                                            \
    do {                                                                                           \
        const double *GH = w->colg + 4 * MBD__DERIV_ND * (size_t)(g);                              \
        mbd__v4 x = s[0] * mbd__load4(GH), y = s[0] * mbd__load4(GH + 24);                         \
        MBD__UNROLL                                                                                \
        for (int c = 1; c < 6; c++) {                                                              \
            x += s[c] * mbd__load4(GH + 4 * c);                                                    \
            y += s[c] * mbd__load4(GH + 24 + 4 * c);                                               \
        }                                                                                          \
        mbd__deriv_store_lanes(rq ? rq + 4 * (g) : NULL, rqd ? rqd + 4 * (g) : NULL, x, y, a, b,   \
                               fin);                                                               \
    } while (0)
    MBD__DERIV_GROUPS(MBD__DERIV_UPPER_GROUP);
#undef MBD__DERIV_UPPER_GROUP
}

/* derivatives.c: upper_run, four wide */
MBD__INLINE void mbd__deriv_upper_run4(const struct mbd__deriv_ws *w, const double *G, int lo,
                                       int hi, int nv, int k, double *dq, double *dqd,
                                       mbd__deriv_finite *fin)
{
    mbd__v4 g[6], h[6];
    MBD__UNROLL
    for (int c = 0; c < 6; c++) {
        g[c] = mbd__bcast(G[c]);
        h[c] = mbd__bcast(G[6 + c]);
    }
    for (int gr = lo >> 2; gr <= hi >> 2; gr++) {
        const double *Sc = w->cold + 4 * MBD__DERIV_ND * (size_t)gr + 4 * 6;
        mbd__v4 s = mbd__load4(Sc), x = g[0] * s, y = h[0] * s;
        MBD__UNROLL
        for (int c = 1; c < 6; c++) {
            s = mbd__load4(Sc + 4 * c);
            x += g[c] * s;
            y += h[c] * s;
        }
        const int j0 = 4 * gr, a = lo > j0 ? lo - j0 : 0, b = hi < j0 + 3 ? hi - j0 : 3;
        double *pq = dq ? dq + (size_t)j0 * nv + k : NULL;
        double *pqd = dqd ? dqd + (size_t)j0 * nv + k : NULL;
        MBD__UNROLL
        for (int l = 0; l < 4; l++)
            if (l >= a && l <= b) {
                if (pq)
                    pq[(size_t)l * nv] = x[l];
                if (pqd)
                    pqd[(size_t)l * nv] = y[l];
            }
        fin->v += (x - x) + (y - y);   /* lanes not stored are entries' too */
    }
}

/* Row k of both matrices when the DOFs form one path (AVX2 set): columns 0..hi = the
 * lower_last of k move S_k, the rest are k's descendants, so the row is lower_run's groups,
 * then upper_row's, the group across hi blended from both. Each phase is its own loop over
 * local pointers (the stores into the matrices cannot move the workspace's). Every group
 * is stored whole but the last row's last: the lanes past nv fall into row k + 1, written
 * after this one. The lanes past nv are sums of products with the zero slots past nv, so
 * they are finite when the row operands are, like the row's own entries. acc: the
 * finiteness sum, returned with the row's entries added. */
/* the workspace's pointers that the rows read, held in registers across the rows' stores
   (which may alias the workspace) */
typedef struct mbd__deriv_row_ops {
    const double *rowR, *S, *colq, *cold, *colg;
    const int *lower_last;
} mbd__deriv_row_ops;

MBD__INLINE mbd__v4 mbd__deriv_path_row4_k(const int use_L, const int still2,
                                           const mbd__deriv_row_ops *w, int k, int nv,
                                           double *rq, double *rqd, mbd__v4 acc)
{
    typedef long long v4i __attribute__((vector_size(32)));
    static const long long below[4][4] = { { -1, 0, 0, 0 }, { -1, -1, 0, 0 },
                                           { -1, -1, -1, 0 }, { -1, -1, -1, -1 } };
    const double *R = w->rowR + 16 * k, *S = w->S + 6 * k;
    const double *Q = w->colq, *D = w->cold;
    const int hi = w->lower_last[k], gb = hi >> 2, glast = (nv - 1) >> 2;
    mbd__v4 x, y;
    if (still2 && !use_L) {   /* S_k and the columns 0..hi are translations before any
                                 turn: chi = psi = phi = 0 and S_w = 0, the products zero */
        x = y = mbd__bcast(0.0);
        for (int g = 0; g < gb; g++) {
            mbd__store4(rq + 4 * g, x);
            mbd__store4(rqd + 4 * g, y);
        }
    } else {   /* lower_run's groups 0..gb; group gb's kept in x, y */
        mbd__v4 r[15];
        MBD__UNROLL
        for (int c = 0; c < 9; c++)
            r[c] = mbd__bcast(R[c]);
        if (use_L)
            MBD__UNROLL
            for (int c = 9; c < 15; c++)
                r[c] = mbd__bcast(R[c]);
        for (int g = 0;; g++, Q += 4 * MBD__DERIV_NQ, D += 4 * MBD__DERIV_ND) {
            x = r[0] * mbd__load4(Q);
            y = r[0] * mbd__load4(D);
            MBD__UNROLL
            for (int c = 1; c < 9; c++) {
                x += r[c] * mbd__load4(Q + 4 * c);
                y += r[c] * mbd__load4(D + 4 * c);
            }
            if (use_L)
                MBD__UNROLL
                for (int c = 0; c < 6; c++)
                    x -= r[9 + c] * mbd__load4(D + 4 * (6 + c));
            if (g == gb)
                break;
            mbd__store4(rq + 4 * g, x);
            mbd__store4(rqd + 4 * g, y);
            acc += x + y;
        }
    }
    if (hi == nv - 1) {   /* no descendants: the row ends in group gb */
        acc += x + y;
        if (k == nv - 1 && (nv & 3) != 0) {
            const int n = nv & 3;
            MBD__UNROLL
            for (int l = 0; l < 3; l++)   /* constant lanes: x, y stay in registers */
                if (l < n) {
                    rq[4 * gb + l] = x[l];
                    rqd[4 * gb + l] = y[l];
                }
        } else {
            mbd__store4(rq + 4 * gb, x);
            mbd__store4(rqd + 4 * gb, y);
        }
        return acc;
    }
    mbd__v4 s[6];
    MBD__UNROLL
    for (int c = 0; c < 6; c++)
        s[c] = mbd__bcast(S[c]);
    const double *U = w->colg + 4 * MBD__DERIV_ND * (size_t)gb;
#define MBD__DERIV_UPPER(ux, uy)                                                                   \
    do {                                                                                           \
        const int c0 = still2 ? 3 : 0;   /* S_w = 0: its products are zeros */                   \
        ux = s[c0] * mbd__load4(U + 4 * c0);                                                       \
        uy = s[c0] * mbd__load4(U + 24 + 4 * c0);                                                  \
        MBD__UNROLL                                                                                \
        for (int c = c0 + 1; c < 6; c++) {                                                         \
            ux += s[c] * mbd__load4(U + 4 * c);                                                    \
            uy += s[c] * mbd__load4(U + 24 + 4 * c);                                               \
        }                                                                                          \
    } while (0)
    if ((hi & 3) != 3) {   /* lanes <= hi lower, the others upper */
        mbd__v4 ux, uy;
        MBD__DERIV_UPPER(ux, uy);
        v4i m;
        memcpy(&m, below[hi & 3], sizeof m);
        x = (mbd__v4)(((v4i)x & m) | ((v4i)ux & ~m));
        y = (mbd__v4)(((v4i)y & m) | ((v4i)uy & ~m));
    }
    mbd__store4(rq + 4 * gb, x);
    mbd__store4(rqd + 4 * gb, y);
    acc += x + y;
    for (int g = gb + 1; g <= glast; g++) {   /* upper_row's groups */
        U += 4 * MBD__DERIV_ND;
        MBD__DERIV_UPPER(x, y);
        mbd__store4(rq + 4 * g, x);
        mbd__store4(rqd + 4 * g, y);
        acc += x + y;
    }
#undef MBD__DERIV_UPPER
    return acc;
}

/* mbd__deriv_path_rows4's loop for a known use_L: on one path the translations before any
 * turn (still 2) are the first DOFs */
MBD__INLINE mbd__v4 mbd__deriv_path_rows4_L(const int use_L, const mbd__deriv_row_ops *ops,
                                            const unsigned char *still, int nv, double *dq,
                                            double *dqd, mbd__v4 acc)
{
    int k = 0;
    for (; k < nv && still[k] == 2; k++)
        acc = mbd__deriv_path_row4_k(use_L, 1, ops, k, nv, dq + (size_t)k * nv,
                                     dqd + (size_t)k * nv, acc);
    for (; k < nv; k++)
        acc = mbd__deriv_path_row4_k(use_L, 0, ops, k, nv, dq + (size_t)k * nv,
                                     dqd + (size_t)k * nv, acc);
    return acc;
}

/* Every row of both matrices when the DOFs form one path (AVX2 set), the finiteness sum in
 * a register throughout */
MBD__INLINE void mbd__deriv_path_rows4(const struct mbd__deriv_ws *w, int nv, double *dq,
                                       double *dqd, mbd__deriv_finite *fin, int use_L)
{
    const mbd__deriv_row_ops ops = { w->rowR, w->S, w->colq, w->cold, w->colg, w->lower_last };
    fin->v = use_L ? mbd__deriv_path_rows4_L(1, &ops, w->still, nv, dq, dqd, fin->v)
                   : mbd__deriv_path_rows4_L(0, &ops, w->still, nv, dq, dqd, fin->v);
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif   /* MBD__HAVE_AVX2_SET */

#endif
