/* articulated.h - articulated-body inertias (RBDA section 7.2) for aba.c. An articulated
 * inertia is kept as three 3x3 blocks [A B; B^T C], A and C symmetric, so that a motion
 * [w; v] gives the force [A w + B v; B^T w + C v]: mbd__abi (kernels.h), each block as
 * three rows padded to four. Besides the generic operations, the two that an aligned joint
 * (revolute or prismatic along +-e_k, joint.h) makes cheap: S = +-e_j picks a column
 * instead of a product, and a placement that does not turn leaves X = X_J X_T a plane
 * rotation and a shift. Each operation has its scalar form here and, where the AVX2 set
 * has one, a mbd__*_of(ks, ...) that picks the four-wide kernel of kernels.h. */
#ifndef MBD_ARTICULATED_H
#define MBD_ARTICULATED_H

#include <string.h>

#include "layout.h"

/* IA = I: A = Ibar, B = [h]x, C = m 1 */
MBD__INLINE void mbd__abi_from_inertia(mbd__abi *IA, const mbd_inertia *I)
{
    const double *h = I->h;
    memset(IA, 0, sizeof *IA);
    MBD__UNROLL
    for (int r = 0; r < 3; r++)
        MBD__UNROLL
        for (int c = 0; c < 3; c++)
            IA->A[r][c] = I->I[3 * r + c];
    IA->B[0][1] = -h[2]; IA->B[0][2] = h[1];
    IA->B[1][0] = h[2];  IA->B[1][2] = -h[0];
    IA->B[2][0] = -h[1]; IA->B[2][1] = h[0];
    IA->C[0][0] = IA->C[1][1] = IA->C[2][2] = I->m;
}

/* out = IA m (out must not alias) */
MBD__INLINE void mbd__abi_apply(double out[6], const mbd__abi *IA, const double m[6])
{
    MBD__UNROLL
    for (int i = 0; i < 3; i++) {
        const double *A = IA->A[i], *B = IA->B[i], *C = IA->C[i];
        out[i] = A[0] * m[0] + A[1] * m[1] + A[2] * m[2]
               + B[0] * m[3] + B[1] * m[4] + B[2] * m[5];
        out[3 + i] = IA->B[0][i] * m[0] + IA->B[1][i] * m[1] + IA->B[2][i] * m[2]
                   + C[0] * m[3] + C[1] * m[4] + C[2] * m[5];
    }
}

/* column j of IA (IA e_j) */
MBD__INLINE void mbd__abi_column(double out[6], const mbd__abi *IA, int j)
{
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {
        if (j < 3) {
            out[r] = IA->A[r][j];
            out[3 + r] = IA->B[j][r];   /* B^T */
        } else {
            out[r] = IA->B[r][j - 3];
            out[3 + r] = IA->C[r][j - 3];
        }
    }
}

/* IA_jj */
MBD__INLINE double mbd__abi_diagonal(const mbd__abi *IA, int j)
{
    return j < 3 ? IA->A[j][j] : IA->C[j - 3][j - 3];
}

/* IA -= W U^T for the symmetric update W = U / D, so that IA stays symmetric: the blocks
 * A -= W_w U_w^T and C -= W_v U_v^T (one triangle, mirrored), B -= W_w U_v^T */
MBD__INLINE void mbd__abi_subtract(mbd__abi *IA, const double W[6], const double U[6])
{
    MBD__UNROLL
    for (int s = 0; s < 3; s++) {
        MBD__UNROLL
        for (int t = s; t < 3; t++) {
            IA->A[s][t] -= W[s] * U[t];
            IA->A[t][s] = IA->A[s][t];
            IA->C[s][t] -= W[3 + s] * U[3 + t];
            IA->C[t][s] = IA->C[s][t];
        }
        MBD__UNROLL
        for (int t = 0; t < 3; t++)
            IA->B[s][t] -= W[s] * U[3 + t];
    }
}

/* out = E^T M E for a 3x3 M (out must not alias); sym: M symmetric, out mirrored */
MBD__INLINE void mbd__rotate_back(double out[3][4], const double E[9], const double M[3][4],
                                  const int sym)
{
    double T[9];
    MBD__UNROLL
    for (int r = 0; r < 3; r++)   /* T = M E */
        MBD__UNROLL
        for (int c = 0; c < 3; c++)
            T[3 * r + c] = M[r][0] * E[c] + M[r][1] * E[3 + c] + M[r][2] * E[6 + c];
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        MBD__UNROLL
        for (int j = sym ? i : 0; j < 3; j++) {
            out[i][j] = E[i] * T[j] + E[3 + i] * T[3 + j] + E[6 + i] * T[6 + j];
            if (sym)
                out[j][i] = out[i][j];
        }
}

/* the same for E a rotation by (c, s) in the plane (i1, i2) = (k + 1, k + 2) mod 3 alone:
 * E_i1i1 = E_i2i2 = c, E_i1i2 = s, E_i2i1 = -s (joint.h: mbd__aligned_transform_k) */
MBD__INLINE void mbd__rotate_back_plane(const int k, double out[3][4], double c, double s,
                                        const double M[3][4])
{
    const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
    double T[3][3];
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {   /* T = M E: columns i1, i2 turn */
        T[r][k] = M[r][k];
        T[r][i1] = c * M[r][i1] - s * M[r][i2];
        T[r][i2] = s * M[r][i1] + c * M[r][i2];
    }
    MBD__UNROLL
    for (int col = 0; col < 3; col++) {   /* out = E^T T: rows i1, i2 turn */
        out[k][col] = T[k][col];
        out[i1][col] = c * T[i1][col] - s * T[i2][col];
        out[i2][col] = s * T[i1][col] + c * T[i2][col];
    }
}

/* acc += the blocks (A, B, C), given in the parent's axes at the body origin, moved to the
 * parent's origin by r (the body origin in the parent), with R = [r]x: C'' = C,
 * B'' = B + R C, A'' = A + R B^T - B'' R (symmetric: one triangle, mirrored) */
MBD__INLINE void mbd__abi_shift_add(mbd__abi *acc, const double r[3], const mbd__abi *M)
{
    const double (*A)[4] = M->A, (*B)[4] = M->B, (*C)[4] = M->C;
    const double R[3][3] = { { 0.0, -r[2], r[1] }, { r[2], 0.0, -r[0] }, { -r[1], r[0], 0.0 } };
    double Bs[3][3];
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        MBD__UNROLL
        for (int j = 0; j < 3; j++)
            Bs[i][j] = B[i][j] + (R[i][0] * C[0][j] + R[i][1] * C[1][j] + R[i][2] * C[2][j]);
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        MBD__UNROLL
        for (int j = i; j < 3; j++) {
            /* (R B^T)_ij = row i of R . row j of B; (B'' R)_ij = row i of B'' . column j of R */
            double rb = R[i][0] * B[j][0] + R[i][1] * B[j][1] + R[i][2] * B[j][2];
            double br = Bs[i][0] * R[0][j] + Bs[i][1] * R[1][j] + Bs[i][2] * R[2][j];
            acc->A[i][j] += A[i][j] + (rb - br);
            if (j != i)
                acc->A[j][i] = acc->A[i][j];
        }
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        MBD__UNROLL
        for (int j = 0; j < 3; j++) {
            acc->B[i][j] += Bs[i][j];
            acc->C[i][j] += C[i][j];
        }
}

/* acc += X^T Ia X: the blocks rotated into the parent's axes (A' = E^T A E, ...), then
 * moved to its origin */
MBD__INLINE void mbd__abi_add_to_parent(mbd__abi *acc, const mbd_xform *X, const mbd__abi *Ia)
{
    mbd__abi T;
    mbd__rotate_back(T.A, X->E, Ia->A, 1);
    mbd__rotate_back(T.B, X->E, Ia->B, 0);
    mbd__rotate_back(T.C, X->E, Ia->C, 1);
    mbd__abi_shift_add(acc, X->r, &T);
}

/* the same for an aligned joint along e_k whose placement does not turn: a revolute one
 * turns by (c, s) in the plane of k, a prismatic one (revolute 0) does not turn at all */
MBD__INLINE void mbd__abi_add_to_parent_k(const int k, int revolute, double c, double s,
                                          const double r[3], mbd__abi *acc, const mbd__abi *Ia)
{
    if (!revolute) {
        mbd__abi_shift_add(acc, r, Ia);
        return;
    }
    mbd__abi T;
    mbd__rotate_back_plane(k, T.A, c, s, Ia->A);
    mbd__rotate_back_plane(k, T.B, c, s, Ia->B);
    mbd__rotate_back_plane(k, T.C, c, s, Ia->C);
    mbd__abi_shift_add(acc, r, &T);
}

/* acc += X^T (IA c + pA): the bias force pa = pA + Ia c that pass 2 hands the parent
 * (aba.c), carried into the parent's axes and to its origin */
MBD__INLINE void mbd__abi_bias_to_parent(const mbd__abi *IA, const double c[6],
                                         const double pA[6], const mbd_xform *X, double acc[6])
{
    double pa[6], t[6];
    mbd__abi_apply(pa, IA, c);
    MBD__UNROLL
    for (int l = 0; l < 6; l++)
        pa[l] += pA[l];
    mbd__xform_force_inv(t, X, pa);
    MBD__UNROLL
    for (int l = 0; l < 6; l++)
        acc[l] += t[l];
}

/* Pass 3 of a body with a parent and an aligned joint S = sg e_col (aba.c): with c in a,
 * a' = X a_parent + c, qdd = D^-1 (u - U^T a') and a = a' + S qdd. Returns qdd. */
MBD__INLINE double mbd__aba_aligned_accel(const mbd_xform *X, const double ap[6], double a[6],
                                          const double U[6], double Dinv, double u, int col,
                                          double sg)
{
    double t[6];
    mbd__xform_motion(t, X, ap);
    MBD__UNROLL
    for (int l = 0; l < 6; l++)
        a[l] += t[l];
    double x = Dinv * (u - (U[0] * a[0] + U[1] * a[1] + U[2] * a[2]
                            + U[3] * a[3] + U[4] * a[4] + U[5] * a[5]));
    a[col] += sg * x;
    return x;
}

/* Pass 2 of an aligned joint, S = sg e_j (aba.c), after D: with col = IA e_j, U = sg col;
 * and for a body with a parent, IA -= W col^T and pA += W sg u with W = col D^-1, which
 * leaves IA - U D^-1 U^T and pA + U D^-1 u */
MBD__INLINE void mbd__abi_aligned_step(mbd__abi *IA, int j, double sg, double Dinv, double u,
                                       int has_parent, double pA[6], double U[6])
{
    double col[6], W[6];
    mbd__abi_column(col, IA, j);
    MBD__UNROLL
    for (int l = 0; l < 6; l++)
        U[l] = sg * col[l];
    if (!has_parent)
        return;
    MBD__UNROLL
    for (int l = 0; l < 6; l++)
        W[l] = col[l] * Dinv;
    mbd__abi_subtract(IA, W, col);
    MBD__UNROLL
    for (int l = 0; l < 6; l++)
        pA[l] += W[l] * (sg * u);
}

/* ---- the kernel set's choice (ks: MBD__KERNELS_*) ---- */

MBD__INLINE void mbd__abi_from_inertia_of(const int ks, mbd__abi *IA, const mbd_model *m, int i)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__abi_from_inertia4(IA, &m->inertia4[i]);
        return;
    }
#endif
    (void)ks;
    mbd__abi_from_inertia(IA, &m->inertia[i]);
}

MBD__INLINE void mbd__abi_apply_of(const int ks, double out[6], const mbd__abi *IA,
                                   const double x[6])
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__v4 ow, ov;
        mbd__abi_apply4(IA, mbd__load3(x), mbd__load3(x + 3), &ow, &ov);
        mbd__store3(out, ow);
        mbd__store3(out + 3, ov);
        return;
    }
#endif
    (void)ks;
    mbd__abi_apply(out, IA, x);
}

/* U = IA S for the k columns of S (6 apart; U's too) */
MBD__INLINE void mbd__abi_apply_columns_of(const int ks, double *U, const mbd__abi *IA,
                                           const double *S, int k)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__abi_apply_columns4(IA, S, k, U);
        return;
    }
#endif
    (void)ks;
    for (int j = 0; j < k; j++)
        mbd__abi_apply(U + 6 * j, IA, S + 6 * j);
}

MBD__INLINE void mbd__abi_subtract_of(const int ks, mbd__abi *IA, const double W[6],
                                      const double U[6])
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        /* W and U are usually in registers: lanes3 (kernels.h) */
        mbd__abi_subtract4(IA, mbd__lanes3(W[0], W[1], W[2]), mbd__lanes3(W[3], W[4], W[5]),
                           mbd__lanes3(U[0], U[1], U[2]), mbd__lanes3(U[3], U[4], U[5]));
        return;
    }
#endif
    (void)ks;
    mbd__abi_subtract(IA, W, U);
}

MBD__INLINE void mbd__abi_aligned_step_of(const int ks, mbd__abi *IA, int j, double sg,
                                          double Dinv, double u, int has_parent, double pA[6],
                                          double U[6])
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__abi_aligned_step4(IA, j, sg, Dinv, u, has_parent, pA, U);
        return;
    }
#endif
    (void)ks;
    mbd__abi_aligned_step(IA, j, sg, Dinv, u, has_parent, pA, U);
}

MBD__INLINE void mbd__abi_add_to_parent_of(const int ks, mbd__abi *acc, const mbd_xform *X,
                                           const mbd__abi *Ia)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__abi_shift_add4(acc, X->r, mbd__m3_rotate_back(X->E, Ia->A),
                            mbd__m3_rotate_back(X->E, Ia->B), mbd__m3_rotate_back(X->E, Ia->C));
        return;
    }
#endif
    (void)ks;
    mbd__abi_add_to_parent(acc, X, Ia);
}

MBD__INLINE void mbd__abi_add_to_parent_k_of(const int ks, const int k, int revolute, double c,
                                             double s, const double r[3], mbd__abi *acc,
                                             const mbd__abi *Ia)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        if (revolute)
            mbd__abi_shift_add4(acc, r, mbd__m3_rotate_back_plane(k, c, s, Ia->A),
                                mbd__m3_rotate_back_plane(k, c, s, Ia->B),
                                mbd__m3_rotate_back_plane(k, c, s, Ia->C));
        else
            mbd__abi_shift_add4(acc, r, mbd__m3_load(Ia->A), mbd__m3_load(Ia->B),
                                mbd__m3_load(Ia->C));
        return;
    }
#endif
    (void)ks;
    mbd__abi_add_to_parent_k(k, revolute, c, s, r, acc, Ia);
}

MBD__INLINE void mbd__abi_bias_to_parent_of(const int ks, const mbd__abi *IA, const double c[6],
                                            const double pA[6], const mbd_xform *X,
                                            double acc[6])
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__abi_bias_to_parent4(IA, c, pA, X, acc);
        return;
    }
#endif
    (void)ks;
    mbd__abi_bias_to_parent(IA, c, pA, X, acc);
}

MBD__INLINE double mbd__aba_aligned_accel_of(const int ks, const mbd_xform *X,
                                             const double ap[6], double a[6], const double U[6],
                                             double Dinv, double u, int col, double sg)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2)
        return mbd__aba_aligned_accel4(X, ap, a, U, Dinv, u, col, sg);
#endif
    (void)ks;
    return mbd__aba_aligned_accel(X, ap, a, U, Dinv, u, col, sg);
}

#endif
