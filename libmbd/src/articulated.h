/* articulated.h - articulated-body inertias (RBDA section 7.2) for aba.c. An articulated
 * inertia is kept as three 3x3 blocks [A B; B^T C], A and C symmetric, so that a motion
 * [w; v] gives the force [A w + B v; B^T w + C v]: 27 doubles, A at 0, B at 9, C at 18.
 * Besides the generic operations, the two that an aligned joint (revolute or prismatic
 * along +-e_k, joint.h) makes cheap: S = +-e_j picks a column instead of a product, and
 * a placement that does not turn leaves X = X_J X_T a plane rotation and a shift. */
#ifndef MBD_ARTICULATED_H
#define MBD_ARTICULATED_H

#include <string.h>

#include "spatial.h"

/* IA = I: A = Ibar, B = [h]x, C = m 1 */
MBD__INLINE void mbd__abi_from_inertia(double IA[27], const mbd_inertia *I)
{
    const double *h = I->h;
    double *B = IA + 9, *C = IA + 18;
    memcpy(IA, I->I, 9 * sizeof(double));
    B[0] = 0.0;    B[1] = -h[2]; B[2] = h[1];
    B[3] = h[2];   B[4] = 0.0;   B[5] = -h[0];
    B[6] = -h[1];  B[7] = h[0];  B[8] = 0.0;
    memset(C, 0, 9 * sizeof(double));
    C[0] = C[4] = C[8] = I->m;
}

/* out = IA m (out must not alias) */
MBD__INLINE void mbd__abi_apply(double out[6], const double IA[27], const double m[6])
{
    const double *A = IA, *B = IA + 9, *C = IA + 18;
    MBD__UNROLL
    for (int i = 0; i < 3; i++) {
        out[i] = A[3 * i] * m[0] + A[3 * i + 1] * m[1] + A[3 * i + 2] * m[2]
               + B[3 * i] * m[3] + B[3 * i + 1] * m[4] + B[3 * i + 2] * m[5];
        out[3 + i] = B[i] * m[0] + B[3 + i] * m[1] + B[6 + i] * m[2]
                   + C[3 * i] * m[3] + C[3 * i + 1] * m[4] + C[3 * i + 2] * m[5];
    }
}

/* column j of IA (IA e_j) */
MBD__INLINE void mbd__abi_column(double out[6], const double IA[27], int j)
{
    const double *A = IA, *B = IA + 9, *C = IA + 18;
    if (j < 3) {
        MBD__UNROLL
        for (int r = 0; r < 3; r++) {
            out[r] = A[3 * r + j];
            out[3 + r] = B[3 * j + r];   /* B^T */
        }
    } else {
        MBD__UNROLL
        for (int r = 0; r < 3; r++) {
            out[r] = B[3 * r + j - 3];
            out[3 + r] = C[3 * r + j - 3];
        }
    }
}

/* IA -= W U^T for the symmetric update W = U / D, so that IA stays symmetric: the blocks
 * A -= W_w U_w^T and C -= W_v U_v^T (one triangle, mirrored), B -= W_w U_v^T */
MBD__INLINE void mbd__abi_subtract(double IA[27], const double W[6], const double U[6])
{
    double *A = IA, *B = IA + 9, *C = IA + 18;
    MBD__UNROLL
    for (int s = 0; s < 3; s++) {
        MBD__UNROLL
        for (int t = s; t < 3; t++) {
            A[3 * s + t] -= W[s] * U[t];
            A[3 * t + s] = A[3 * s + t];
            C[3 * s + t] -= W[3 + s] * U[3 + t];
            C[3 * t + s] = C[3 * s + t];
        }
        MBD__UNROLL
        for (int t = 0; t < 3; t++)
            B[3 * s + t] -= W[s] * U[3 + t];
    }
}

/* out = E^T M E for a 3x3 M (out must not alias); sym: M symmetric, out mirrored */
MBD__INLINE void mbd__rotate_back(double out[9], const double E[9], const double M[9],
                                  const int sym)
{
    double T[9];
    mbd__mat3_mul(T, M, E);
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        MBD__UNROLL
        for (int j = sym ? i : 0; j < 3; j++) {
            out[3 * i + j] = E[i] * T[j] + E[3 + i] * T[3 + j] + E[6 + i] * T[6 + j];
            if (sym)
                out[3 * j + i] = out[3 * i + j];
        }
}

/* the same for E a rotation by (c, s) in the plane (i1, i2) = (k + 1, k + 2) mod 3 alone:
 * E_i1i1 = E_i2i2 = c, E_i1i2 = s, E_i2i1 = -s (joint.h: mbd__aligned_transform_k) */
MBD__INLINE void mbd__rotate_back_plane(const int k, double out[9], double c, double s,
                                        const double M[9])
{
    const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
    double T[9];
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {   /* T = M E: columns i1, i2 turn */
        T[3 * r + k] = M[3 * r + k];
        T[3 * r + i1] = c * M[3 * r + i1] - s * M[3 * r + i2];
        T[3 * r + i2] = s * M[3 * r + i1] + c * M[3 * r + i2];
    }
    MBD__UNROLL
    for (int col = 0; col < 3; col++) {   /* out = E^T T: rows i1, i2 turn */
        out[3 * k + col] = T[3 * k + col];
        out[3 * i1 + col] = c * T[3 * i1 + col] - s * T[3 * i2 + col];
        out[3 * i2 + col] = s * T[3 * i1 + col] + c * T[3 * i2 + col];
    }
}

/* acc += the blocks (A, B, C), given in the parent's axes at the body origin, moved to the
 * parent's origin by r (the body origin in the parent), with R = [r]x: C'' = C,
 * B'' = B + R C, A'' = A + R B^T - B'' R (symmetric: one triangle, mirrored) */
MBD__INLINE void mbd__abi_shift_add(double acc[27], const double r[3], const double A[9],
                                    const double B[9], const double C[9])
{
    const double R[9] = { 0.0, -r[2], r[1], r[2], 0.0, -r[0], -r[1], r[0], 0.0 };
    double Bs[9];
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        MBD__UNROLL
        for (int j = 0; j < 3; j++)
            Bs[3 * i + j] = B[3 * i + j] + (R[3 * i] * C[j] + R[3 * i + 1] * C[3 + j]
                                            + R[3 * i + 2] * C[6 + j]);
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        MBD__UNROLL
        for (int j = i; j < 3; j++) {
            /* (R B^T)_ij = row i of R . row j of B; (B'' R)_ij = row i of B'' . column j of R */
            double rb = R[3 * i] * B[3 * j] + R[3 * i + 1] * B[3 * j + 1] + R[3 * i + 2] * B[3 * j + 2];
            double br = Bs[3 * i] * R[j] + Bs[3 * i + 1] * R[3 + j] + Bs[3 * i + 2] * R[6 + j];
            acc[3 * i + j] += A[3 * i + j] + (rb - br);
            if (j != i)
                acc[3 * j + i] = acc[3 * i + j];
        }
    MBD__UNROLL
    for (int q = 0; q < 9; q++) {
        acc[9 + q] += Bs[q];
        acc[18 + q] += C[q];
    }
}

/* acc += X^T Ia X: the blocks rotated into the parent's axes (A' = E^T A E, ...), then
 * moved to its origin */
MBD__INLINE void mbd__abi_add_to_parent(double acc[27], const mbd_xform *X, const double Ia[27])
{
    double A[9], B[9], C[9];
    mbd__rotate_back(A, X->E, Ia, 1);
    mbd__rotate_back(B, X->E, Ia + 9, 0);
    mbd__rotate_back(C, X->E, Ia + 18, 1);
    mbd__abi_shift_add(acc, X->r, A, B, C);
}

/* the same for an aligned joint along e_k whose placement does not turn: a revolute one
 * turns by (c, s) in the plane of k, a prismatic one (revolute 0) does not turn at all */
MBD__INLINE void mbd__abi_add_to_parent_k(const int k, int revolute, double c, double s,
                                          const double r[3], double acc[27],
                                          const double Ia[27])
{
    if (!revolute) {
        mbd__abi_shift_add(acc, r, Ia, Ia + 9, Ia + 18);
        return;
    }
    double A[9], B[9], C[9];
    mbd__rotate_back_plane(k, A, c, s, Ia);
    mbd__rotate_back_plane(k, B, c, s, Ia + 9);
    mbd__rotate_back_plane(k, C, c, s, Ia + 18);
    mbd__abi_shift_add(acc, r, A, B, C);
}

#endif
