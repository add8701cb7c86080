/* kernels_regressor.h - the four-wide (AVX2 set) form of the regressor's body columns
 * (regressor.c). It computes what the scalar form named in its comment computes, with
 * 3-vectors in four-wide registers; regressor.c holds the scalar form and picks one per kernel
 * set (kernels.h). Always inlined, so that it compiles into the AVX2 copy of its caller. */
#ifndef MBD_KERNELS_REGRESSOR_H
#define MBD_KERNELS_REGRESSOR_H

#include "derivatives_internal.h"
#include "kernels.h"

/* the last DOF of the bodies that carry body i (mbd__deriv_carrying_dof), its own first */
MBD__INLINE int mbd__regressor_carrying_dof(const mbd_model *m, int i)
{
    const mbd_body *b = &m->body[i];
    return b->nv ? b->vadr + b->nv - 1 : mbd__deriv_carrying_dof(m, i);
}

/* Body 0 is a floating or free root placed without a turn: its DOFs 0-2 translate along the
 * world axes, their world S is (0, e_k), and the row of Y of DOF k in a body's columns is its
 * force row k (zero in the inertia columns), with no dot product. */
MBD__INLINE int mbd__regressor_root_translates(const mbd_model *m)
{
    const mbd_body *b = &m->body[0];
    return (b->type == MBD_JOINT_FLOATING || b->type == MBD_JOINT_FREE) && !b->tree_rotates;
}

/* The sums of squares that bound the regressor's entries (regressor.c): s[0..2], and in
 * the AVX2 set v[0..2] lane by lane, added to s at the end */
typedef struct mbd__regressor_sums {
    double s[3];
#if defined(MBD__HAVE_AVX2_SET)
    mbd__v4 v[3];
#endif
} mbd__regressor_sums;

#if defined(MBD__HAVE_AVX2_SET)
MBD__INLINE void mbd__regressor_sums_init(mbd__regressor_sums *sums)
{
    sums->s[0] = sums->s[1] = sums->s[2] = 0.0;
    sums->v[0] = sums->v[1] = sums->v[2] = mbd__bcast(0.0);
}
/* s += v's lanes, for kernel set ks */
MBD__INLINE void mbd__regressor_sums_total(const int ks, mbd__regressor_sums *sums)
{
    if (ks == MBD__KERNELS_AVX2)
        for (int k = 0; k < 4; k++) {
            sums->s[0] += sums->v[0][k];
            sums->s[1] += sums->v[1][k];
            sums->s[2] += sums->v[2][k];
        }
}
#else
MBD__INLINE void mbd__regressor_sums_init(mbd__regressor_sums *sums)
{
    sums->s[0] = sums->s[1] = sums->s[2] = 0.0;
}
MBD__INLINE void mbd__regressor_sums_total(const int ks, mbd__regressor_sums *sums)
{
    (void)ks, (void)sums;
}
#endif

#if defined(MBD__HAVE_AVX2_SET)
/* ---- regressor.c: a body's columns ---- */

/* lanes 0 and 1 of x at p[0..1] (one 16-byte store: a row's ten entries are two four-wide
   stores and this one, none of them overlapping) */
MBD__INLINE void mbd__regressor_store2(double p[2], mbd__v4 x)
{
    typedef double v2 __attribute__((vector_size(16)));
    const v2 lo = __builtin_shufflevector(x, x, 0, 1);
    memcpy(p, &lo, sizeof lo);
}

/* the rows of (a b c) given as columns, lane 3 of each zero */
MBD__INLINE void mbd__regressor_transpose3(mbd__v4 a, mbd__v4 b, mbd__v4 c, mbd__v4 out[3])
{
    mbd__v4 lo = __builtin_shufflevector(a, b, 0, 4, 2, 6);   /* a0 b0 a2 b2 */
    mbd__v4 hi = __builtin_shufflevector(a, b, 1, 5, 3, 7);   /* a1 b1 a3 b3 */
    out[0] = __builtin_shufflevector(lo, c, 0, 1, 4, 7);
    out[1] = __builtin_shufflevector(hi, c, 0, 1, 5, 7);
    out[2] = __builtin_shufflevector(lo, c, 2, 3, 6, 7);
}

#define MBD__GK1(x) __builtin_shufflevector(x, x, 0, 0, 0, 1)
#define MBD__GL1(x) __builtin_shufflevector(x, x, 0, 1, 2, 1)
#define MBD__GK2(x) __builtin_shufflevector(x, x, 1, 2, 0, 1)
#define MBD__GL2(x) __builtin_shufflevector(x, x, 2, 2, 2, 1)
#define MBD__RSH(x) __builtin_shufflevector(x, x, 3, 0, 1, 2)

/* regressor.c: body_columns1, four wide (four columns or four components per register);
   sums[0] gathers the squares of S, sums[1] and sums[2] those of the magnitudes that bound
   the columns (regressor); trans: mbd__regressor_root_translates(m) */
MBD__INLINE void mbd__regressor_body_columns4(const mbd_model *m, const mbd_data *d,
                                              struct mbd__deriv_ws *w, int i, const double *va,
                                              double *Y, double *Yb, mbd__v4 sums[3],
                                              const int trans)
{
    const mbd_body *b = &m->body[i];
    const int p = b->parent, nv = m->nv;
    const size_t np = 10 * (size_t)m->nbody;
    const mbd_xform *X = &d->X[i];
    const double *E = X->E;
    mbd__v4 c0, c1, c2, pos, R[3];   /* the body's axes, origin and rows, world */
    if (p < 0) {   /* R0 = E^T: its columns are E's rows */
        c0 = mbd__lanes3(E[0], E[1], E[2]);
        c1 = mbd__lanes3(E[3], E[4], E[5]);
        c2 = mbd__lanes3(E[6], E[7], E[8]);
        pos = mbd__lanes3(X->r[0], X->r[1], X->r[2]);
    } else {   /* column k of R0 = R0_p E^T is sum_l E_kl (column l of R0_p) */
        const double *pp = w->pose[p];
        const mbd__v4 P0 = mbd__load4(pp), P1 = mbd__load4(pp + 4), P2 = mbd__load4(pp + 8);
        c0 = P0 * mbd__bcast(E[0]) + P1 * mbd__bcast(E[1]) + P2 * mbd__bcast(E[2]);
        c1 = P0 * mbd__bcast(E[3]) + P1 * mbd__bcast(E[4]) + P2 * mbd__bcast(E[5]);
        c2 = P0 * mbd__bcast(E[6]) + P1 * mbd__bcast(E[7]) + P2 * mbd__bcast(E[8]);
        pos = mbd__load4(pp + 12) + P0 * mbd__bcast(X->r[0]) + P1 * mbd__bcast(X->r[1])
            + P2 * mbd__bcast(X->r[2]);
    }
    double *pose = w->pose[i];
    mbd__store4(pose, c0);
    mbd__store4(pose + 4, c1);
    mbd__store4(pose + 8, c2);
    mbd__store4(pose + 12, pos);
    mbd__regressor_transpose3(c0, c1, c2, R);
    for (int k = trans && i == 0 ? 3 : 0; k < b->nv; k++) {
        const double *s = d->S + 6 * (b->vadr + k);
        const mbd__v4 sa = mbd__load4(s), sb = mbd__load4(s + 2);   /* s[0..3], s[2..5] */
        double *o = w->Sb + 8 * (b->vadr + k);
        const mbd__v4 sw = c0 * MBD__LANE(sa, 0) + c1 * MBD__LANE(sa, 1) + c2 * MBD__LANE(sa, 2);
        const mbd__v4 sv = MBD__CROSS4(pos, sw) + c0 * MBD__LANE(sb, 1) + c1 * MBD__LANE(sb, 2)
                         + c2 * MBD__LANE(sb, 3);
        mbd__store4(o, sw);
        mbd__store4(o + 4, sv);
        sums[0] += sw * sw + sv * sv;
    }
    if (trans && i == 0)   /* the translations' world S: (0, e_k) */
        sums[0] += (mbd__v4){ 3.0, 0.0, 0.0, 0.0 };
    /* the motion w, u, al, li in body axes */
    const mbd__v4 wb = mbd__load3(va), alb = mbd__load3(va + 6);
    const mbd__v4 cb = mbd__load3(va + 9) + MBD__CROSS4(wb, mbd__load3(va + 3));
    const mbd__v4 om = c0 * MBD__LANE(wb, 0) + c1 * MBD__LANE(wb, 1) + c2 * MBD__LANE(wb, 2);
    const mbd__v4 al = c0 * MBD__LANE(alb, 0) + c1 * MBD__LANE(alb, 1) + c2 * MBD__LANE(alb, 2);
    const mbd__v4 cp = c0 * MBD__LANE(cb, 0) + c1 * MBD__LANE(cb, 1) + c2 * MBD__LANE(cb, 2);
    const mbd__v4 w2 = om * om;
    const mbd__v4 ww = MBD__LANE(w2, 0) + MBD__LANE(w2, 1) + MBD__LANE(w2, 2);
    sums[1] += cp * cp + al * al + ww * ww;
    sums[2] += pos * pos;
    const mbd__v4 al0 = MBD__LANE(al, 0), al1 = MBD__LANE(al, 1), al2 = MBD__LANE(al, 2);
    const mbd__v4 om0 = MBD__LANE(om, 0), om1 = MBD__LANE(om, 1), om2 = MBD__LANE(om, 2);
    mbd__v4 frc[3], trq[3], in1[3], in2[3];
    frc[0] = al1 * R[2] - al2 * R[1] + om0 * wb - ww * R[0];
    frc[1] = al2 * R[0] - al0 * R[2] + om1 * wb - ww * R[1];
    frc[2] = al0 * R[1] - al1 * R[0] + om2 * wb - ww * R[2];
    frc[0] = __builtin_shufflevector(cp, frc[0], 0, 4, 5, 6);
    frc[1] = __builtin_shufflevector(cp, frc[1], 1, 4, 5, 6);
    frc[2] = __builtin_shufflevector(cp, frc[2], 2, 4, 5, 6);
    const mbd__v4 h0 = MBD__RSH(R[0]), h1 = MBD__RSH(R[1]), h2 = MBD__RSH(R[2]);
    const mbd__v4 p0 = MBD__LANE(pos, 0), p1 = MBD__LANE(pos, 1), p2 = MBD__LANE(pos, 2);
    const mbd__v4 cp0 = MBD__LANE(cp, 0), cp1 = MBD__LANE(cp, 1), cp2 = MBD__LANE(cp, 2);
    trq[0] = p1 * frc[2] - p2 * frc[1] + cp2 * h1 - cp1 * h2;
    trq[1] = p2 * frc[0] - p0 * frc[2] + cp0 * h2 - cp2 * h0;
    trq[2] = p0 * frc[1] - p1 * frc[0] + cp1 * h0 - cp0 * h1;
    const mbd__v4 off1 = { 0, 1, 1, 0 }, off2 = { 1, 0, 1, 0 };
    const mbd__v4 aL1 = MBD__GL1(alb), aK1 = MBD__GK1(alb) * off1;
    const mbd__v4 wL1 = MBD__GL1(wb), wK1 = MBD__GK1(wb) * off1;
    const mbd__v4 aL2 = MBD__GL2(alb), aK2 = MBD__GK2(alb) * off2;
    const mbd__v4 wL2 = MBD__GL2(wb), wK2 = MBD__GK2(wb) * off2;
#define MBD__INERTIA_ROWS(r, G)                                                                    \
    do {                                                                                           \
        in1[r] = MBD__GK1(R[r]) * aL1 + MBD__GL1(R[r]) * aK1 + MBD__GK1(G) * wL1                   \
               + MBD__GL1(G) * wK1;                                                                \
        in2[r] = MBD__GK2(R[r]) * aL2 + MBD__GL2(R[r]) * aK2 + MBD__GK2(G) * wL2                   \
               + MBD__GL2(G) * wK2;                                                                \
    } while (0)
    MBD__INERTIA_ROWS(0, om1 * R[2] - om2 * R[1]);
    MBD__INERTIA_ROWS(1, om2 * R[0] - om0 * R[2]);
    MBD__INERTIA_ROWS(2, om0 * R[1] - om1 * R[0]);
#undef MBD__INERTIA_ROWS
    const mbd__v4 zero = mbd__bcast(0.0);
    if (Yb) {
        for (int r = 0; r < 3; r++) {
            double *t = Yb + (size_t)r * np + 10 * i, *f = t + 3 * np;
            mbd__store4(t, trq[r]);
            mbd__store4(t + 4, in1[r]);
            mbd__regressor_store2(t + 8, in2[r]);
            mbd__store4(f, frc[r]);
            mbd__store4(f + 4, zero);
            mbd__regressor_store2(f + 8, zero);
        }
    }
    if (!Y)
        return;
    /* the rows that carry body i, descending, run by run (a run: consecutive DOFs, each the
       next's parent: a chain, a multi-DOF joint), with zeros in the rows between them */
    const int *up = m->dof_parent, *run = w->run_start;
    double *col = Y + 10 * i;
    int j = mbd__regressor_carrying_dof(m, i);
    double *yz = col + (size_t)(nv - 1) * np;
    for (int n = nv - 1 - j; n > 0; n--, yz -= np) {
        mbd__store4(yz, zero);
        mbd__store4(yz + 4, zero);
        mbd__regressor_store2(yz + 8, zero);
    }
    while (j >= 0) {
        const int lo = run[j], k = up[lo];
        const int top = trans && lo == 0 ? 3 : lo;   /* rows below top: the translations */
        double *y = col + (size_t)j * np;
        const double *s = w->Sb + 8 * (size_t)j;
        for (int r = j; r >= top; r--, y -= np, s -= 8) {
            const mbd__v4 s0 = mbd__bcast(s[0]), s1 = mbd__bcast(s[1]), s2 = mbd__bcast(s[2]);
            mbd__store4(y, s0 * trq[0] + s1 * trq[1] + s2 * trq[2] + mbd__bcast(s[4]) * frc[0]
                           + mbd__bcast(s[5]) * frc[1] + mbd__bcast(s[6]) * frc[2]);
            mbd__store4(y + 4, s0 * in1[0] + s1 * in1[1] + s2 * in1[2]);
            mbd__regressor_store2(y + 8, s0 * in2[0] + s1 * in2[1] + s2 * in2[2]);
        }
        for (int r = top - 1; r >= lo; r--, y -= np) {   /* S = (0, e_r): the force row */
            mbd__store4(y, frc[r]);
            mbd__store4(y + 4, zero);
            mbd__regressor_store2(y + 8, zero);
        }
        for (int n = lo - 1 - k; n > 0; n--, y -= np) {
            mbd__store4(y, zero);
            mbd__store4(y + 4, zero);
            mbd__regressor_store2(y + 8, zero);
        }
        j = k;
    }
}
#undef MBD__GK1
#undef MBD__GL1
#undef MBD__GK2
#undef MBD__GL2
#undef MBD__RSH
#endif   /* MBD__HAVE_AVX2_SET */

#endif
