/* kernels.h - the fast kernels, in one place: four-wide vectors and the padded layouts they
 * read, the AVX2 + FMA forms of the forward step and the body wrench, the finiteness checks,
 * and the prefetches of big trees (the sines and cosines are in kernels_trig.h).
 *
 * The algorithms are written once, as the book has them, and compiled into two kernel sets:
 * portable, and AVX2 + FMA through a function target attribute. A model picks its set once,
 * at finalize (kernels.c); the algorithms' entry points branch on it. The vector code uses
 * only GCC/clang vector extensions, so it compiles into both sets; only the AVX2 set runs it.
 * Every vector load and store reads or writes exactly the doubles its type declares. */
#ifndef MBD_KERNELS_H
#define MBD_KERNELS_H

#include <string.h>

#include "spatial.h"
#include "kernels_trig.h"

#if defined(__GNUC__)
#define MBD__ASSUME(c) do { if (!(c)) __builtin_unreachable(); } while (0)
#else
#define MBD__ASSUME(c) ((void)0)
#endif

/* ---- the kernel sets ---- */

enum { MBD__KERNELS_PORTABLE = 0, MBD__KERNELS_AVX2 = 1 };

#if defined(__GNUC__) && defined(__has_builtin)
#if __has_builtin(__builtin_shufflevector)
#define MBD__HAVE_VECTORS 1
#endif
#endif
#if defined(MBD__HAVE_VECTORS) && defined(__x86_64__)
#define MBD__HAVE_AVX2_SET 1
#define MBD__TARGET_AVX2 __attribute__((target("arch=x86-64-v3")))
#endif

/* The set a new model runs: AVX2 where the CPU has AVX2 and FMA, unless the environment
 * variable MBD_KERNELS says "portable" (read once per process). */
int mbd__kernels_default(void);
const char *mbd__kernels_name(int set);

/* The copies of an algorithm: impl(ks, far, ARGS) is its always-inline body for kernel set
 * ks and (far) trees big enough to prefetch in; this defines name(PARAMS), which runs the
 * copy the model's set and size ask for. m is the model among PARAMS (NULL: portable). */
#if defined(MBD__HAVE_AVX2_SET)
#define MBD__KERNEL_COPIES(ret, name, impl, PARAMS, ARGS)                                       \
    static ret name##_portable(PARAMS) { return impl(MBD__KERNELS_PORTABLE, 0, ARGS); }          \
    static ret name##_portable_far(PARAMS) { return impl(MBD__KERNELS_PORTABLE, 1, ARGS); }      \
    MBD__TARGET_AVX2 static ret name##_avx2(PARAMS) { return impl(MBD__KERNELS_AVX2, 0, ARGS); } \
    MBD__TARGET_AVX2 static ret name##_avx2_far(PARAMS) { return impl(MBD__KERNELS_AVX2, 1, ARGS); } \
    static ret name(PARAMS)                                                                     \
    {                                                                                           \
        const int far_ = m && m->nbody >= MBD__PREFETCH_MIN_BODIES;                             \
        if (m && m->kernels == MBD__KERNELS_AVX2)                                               \
            return (far_ ? name##_avx2_far : name##_avx2)(ARGS);                                \
        return (far_ ? name##_portable_far : name##_portable)(ARGS);                            \
    }
#else
#define MBD__KERNEL_COPIES(ret, name, impl, PARAMS, ARGS)                                       \
    static ret name##_portable(PARAMS) { return impl(MBD__KERNELS_PORTABLE, 0, ARGS); }          \
    static ret name##_portable_far(PARAMS) { return impl(MBD__KERNELS_PORTABLE, 1, ARGS); }      \
    static ret name(PARAMS)                                                                     \
    {                                                                                           \
        const int far_ = m && m->nbody >= MBD__PREFETCH_MIN_BODIES;                             \
        return (far_ ? name##_portable_far : name##_portable)(ARGS);                            \
    }
#endif

/* ---- padded layouts for four-wide loads ---- */

/* A spatial inertia with each row of I and the first moment h padded by a zero */
typedef struct mbd__inertia4 {
    double J[3][4];
    double h[4];
    double m;
} mbd__inertia4;

static inline void mbd__inertia4_set(mbd__inertia4 *out, const mbd_inertia *I)
{
    memset(out, 0, sizeof *out);
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            out->J[i][j] = I->I[3 * i + j];
        out->h[i] = I->h[i];
    }
    out->m = I->m;
}

/* An articulated inertia [A B; B^T C] (articulated.h) as nine rows of four, lane 3 zero;
 * A and C are symmetric, so their rows are also their columns */
typedef struct mbd__abi {
    double A[3][4], B[3][4], C[3][4];
} mbd__abi;

/* A rotation E as its three cyclic diagonals, E x = d[0] x + d[1] yzx(x) + d[2] zxy(x), and
 * for a turn about e_j alone (d[1] and d[2] then zero but at j1 and j2 respectively) as
 * E x = d[0] x + q swap(x), swap exchanging lanes j1 and j2 and q = d[1] + d[2]; lane 3 zero */
typedef struct mbd__rot4 {
    double d[3][4];
    double q[4];
} mbd__rot4;

static inline void mbd__rot4_set(mbd__rot4 *out, const double E[9])
{
    memset(out, 0, sizeof *out);
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++)
            out->d[k][i] = E[3 * i + (i + k) % 3];
        out->q[i] = out->d[1][i] + out->d[2][i];
    }
}

#if defined(MBD__HAVE_VECTORS)
#if defined(__GNUC__)
/* the vector functions are always inlined, so no vector crosses a call: the ABI note on
   32-byte vectors without AVX does not apply (gcc and clang both read this pragma) */
#pragma GCC diagnostic ignored "-Wpsabi"
#endif
/* ---- four-wide vectors: a 3-vector in lanes 0-2, lane 3 finite and never read ---- */

typedef double mbd__v4 __attribute__((vector_size(32)));

MBD__INLINE mbd__v4 mbd__load4(const double p[4])
{
    mbd__v4 x;
    memcpy(&x, p, sizeof x);
    return x;
}
MBD__INLINE void mbd__store4(double p[4], mbd__v4 x)
{
    memcpy(p, &x, sizeof x);
}
/* p[0..2] as one 16-byte and one 8-byte load (lane 3 zero), for data in memory; values the
 * compiler may hold in registers are put together by mbd__lanes3 */
MBD__INLINE mbd__v4 mbd__load3(const double p[3])
{
    typedef double v2 __attribute__((vector_size(16)));
    v2 lo, hi = { p[2], 0.0 };
    memcpy(&lo, p, sizeof lo);
    return __builtin_shufflevector(lo, hi, 0, 1, 2, 3);
}
MBD__INLINE void mbd__store3(double p[3], mbd__v4 x)
{
    typedef double v2 __attribute__((vector_size(16)));
    v2 lo = __builtin_shufflevector(x, x, 0, 1);
    memcpy(p, &lo, sizeof lo);
    p[2] = x[2];
}
/* (x, x, x, x) as a shuffle: a constructor of four lanes would be split into halves here,
 * in code compiled for the portable set, before it is inlined into an AVX2 kernel */
MBD__INLINE mbd__v4 mbd__bcast(double x)
{
    const mbd__v4 t = { x };
    return __builtin_shufflevector(t, t, 0, 0, 0, 0);
}
/* (x, y, z, 0); the zero by a mask, so that it is not a separate move */
MBD__INLINE mbd__v4 mbd__lanes3(double x, double y, double z)
{
    typedef long long v4i __attribute__((vector_size(32)));
    return (mbd__v4)((v4i)(mbd__v4){ x, y, z, z } & (v4i){ -1, -1, -1, 0 });
}
#define MBD__YZX(a) __builtin_shufflevector(a, a, 1, 2, 0, 3)
#define MBD__ZXY(a) __builtin_shufflevector(a, a, 2, 0, 1, 3)
#define MBD__LANE(a, k) __builtin_shufflevector(a, a, k, k, k, k)
/* a x b = yzx(a yzx(b) - yzx(a) b) */
#define MBD__CROSS4(a, b) MBD__YZX((a) * MBD__YZX(b) - MBD__YZX(a) * (b))

/* swap lanes (j + 1) % 3 and (j + 2) % 3 */
#define MBD__SWAP4(j, v) ((j) == 0 ? __builtin_shufflevector(v, v, 0, 2, 1, 3) \
                        : (j) == 1 ? __builtin_shufflevector(v, v, 2, 1, 0, 3) \
                                   : __builtin_shufflevector(v, v, 1, 0, 2, 3))

/* [n; g] = I [w; u] = [J w + h x u; m u - h x w] (J symmetric: its rows are its columns;
 * spatial.h has the scalar form); CRBA runs it in both kernel sets */
MBD__INLINE void mbd__inertia4_apply(const mbd__inertia4 *I, mbd__v4 w, mbd__v4 u, mbd__v4 *n,
                                     mbd__v4 *g)
{
    mbd__v4 j0 = mbd__load4(I->J[0]), j1 = mbd__load4(I->J[1]), j2 = mbd__load4(I->J[2]);
    mbd__v4 h = mbd__load4(I->h);
    *n = j0 * MBD__LANE(w, 0) + j1 * MBD__LANE(w, 1) + j2 * MBD__LANE(w, 2) + MBD__CROSS4(h, u);
    *g = mbd__bcast(I->m) * u - MBD__CROSS4(h, w);
}

/* f[0..5] from its two halves in registers */
MBD__INLINE void mbd__store_force4(double f[6], mbd__v4 fa, mbd__v4 fl)
{
    mbd__v4 hi = __builtin_shufflevector(fa, fl, 2, 4, 5, 6);   /* f[2..5] */
    memcpy(f, &fa, 2 * sizeof(double));
    memcpy(f + 2, &hi, sizeof hi);
}

/* f = I a + v x* I v from v = [w; u] and a = [b; c] in registers (spatial.h has the scalar
 * form and the derivation): with I v = [n; g],
 * f = [J b + h x c + w x n + u x g; m c - h x b + w x g] */
MBD__INLINE void mbd__body_wrench4(double f[6], const mbd__inertia4 *I, mbd__v4 w, mbd__v4 u,
                                   mbd__v4 b, mbd__v4 c)
{
    mbd__v4 j0 = mbd__load4(I->J[0]), j1 = mbd__load4(I->J[1]), j2 = mbd__load4(I->J[2]);
    mbd__v4 h = mbd__load4(I->h), m = mbd__bcast(I->m), n, g;
    mbd__inertia4_apply(I, w, u, &n, &g);
    mbd__v4 fa = j0 * MBD__LANE(b, 0) + j1 * MBD__LANE(b, 1) + j2 * MBD__LANE(b, 2)
               + MBD__CROSS4(h, c) + MBD__CROSS4(w, n) + MBD__CROSS4(u, g);
    mbd__v4 fl = m * c - MBD__CROSS4(h, b) + MBD__CROSS4(w, g);
    mbd__store_force4(f, fa, fl);
}

/* f = v x* I v alone (a body at rest but for its velocity, ABA's first pass):
 * f = [w x n + u x g; w x g] */
MBD__INLINE void mbd__velocity_wrench4(double f[6], const mbd__inertia4 *I, mbd__v4 w, mbd__v4 u)
{
    mbd__v4 n, g;
    mbd__inertia4_apply(I, w, u, &n, &g);
    mbd__store_force4(f, MBD__CROSS4(w, n) + MBD__CROSS4(u, g), MBD__CROSS4(w, g));
}

/* The forward step of a revolute (revolute != 0) or prismatic joint along +e_k whose
 * placement is (T, r), turned as for mbd__rot4_apply (turn -1: not at all): from the parent's motion vp, ap to the
 * body's v = [w; u], a = [al; li] in out[0..3]. x is the coordinate along +e_k, (c, s) its
 * cosine and sine (1, 0 when prismatic), xd and xdd its rate and acceleration; ap NULL
 * is a parent at rest, with xdd ignored (it must be 0), which leaves the velocity product in
 * a. The scalar
 * form, with the derivation, is mbd__aligned_motion_k (joint.h); this one differs from it
 * only in the order of its operations. */
MBD__INLINE void mbd__aligned_motion4_k(const int k, int revolute, double x, double c,
                                        double s, double xd, double xdd, const int turn,
                                        const mbd__rot4 *T, const double r[4], const double vp[6],
                                        const double ap[6], mbd__v4 out[4])
{
    const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
    const mbd__v4 ek = { k == 0, k == 1, k == 2, 0.0 };
    const mbd__v4 pm = { i1 == 0 ? 1.0 : i2 == 0 ? -1.0 : 0.0, i1 == 1 ? 1.0 : i2 == 1 ? -1.0 : 0.0,
                         i1 == 2 ? 1.0 : i2 == 2 ? -1.0 : 0.0, 0.0 };   /* +1 at i1, -1 at i2 */
#define MBD__SWAP_K(v) MBD__SWAP4(k, v)
    /* ap NULL: the parent at rest and xdd = 0 (ABA's first pass), so only the velocity
       product enters a */
    const int rest = ap == NULL;
    const mbd__v4 zero = { 0.0, 0.0, 0.0, 0.0 };
    /* the placement: u - r x w = u + w x r, then its turn */
    mbd__v4 w = mbd__load3(vp), u = mbd__load3(vp + 3);
    mbd__v4 al = rest ? zero : mbd__load3(ap), li = rest ? zero : mbd__load3(ap + 3);
    mbd__v4 rv = mbd__load4(r);
    u += MBD__CROSS4(w, rv);
    if (!rest)
        li += MBD__CROSS4(al, rv);
    if (turn >= 0) {
        /* E x = d0 x + q swap(x) for a turn about one axis, d0 x + d1 yzx(x) + d2 zxy(x) else */
        const mbd__v4 d0 = mbd__load4(T->d[0]), q = mbd__load4(T->q);
#define MBD__PLANE(j) do { w = d0 * w + q * MBD__SWAP4(j, w); u = d0 * u + q * MBD__SWAP4(j, u); \
        if (!rest) { al = d0 * al + q * MBD__SWAP4(j, al); li = d0 * li + q * MBD__SWAP4(j, li); } \
    } while (0)
        if (turn == 0) {
            MBD__PLANE(0);
        } else if (turn == 1) {
            MBD__PLANE(1);
        } else if (turn == 2) {
            MBD__PLANE(2);
        } else {
            const mbd__v4 d1 = mbd__load4(T->d[1]), d2 = mbd__load4(T->d[2]);
            w = d0 * w + d1 * MBD__YZX(w) + d2 * MBD__ZXY(w);
            u = d0 * u + d1 * MBD__YZX(u) + d2 * MBD__ZXY(u);
            if (!rest) {
                al = d0 * al + d1 * MBD__YZX(al) + d2 * MBD__ZXY(al);
                li = d0 * li + d1 * MBD__YZX(li) + d2 * MBD__ZXY(li);
            }
        }
#undef MBD__PLANE
    }
    mbd__v4 xdpm = mbd__bcast(xd) * pm;
    if (revolute) {
        /* X_J turns the plane (i1, i2) by -x; v += xd e_k; a += xdd e_k + v x (xd e_k) */
        mbd__v4 P = mbd__bcast(c) * (1.0 - ek) + ek, Q = mbd__bcast(s) * pm;
        w = P * w + Q * MBD__SWAP_K(w);
        u = P * u + Q * MBD__SWAP_K(u);
        w += mbd__bcast(xd) * ek;
        if (rest) {
            al = xdpm * MBD__SWAP_K(w);
            li = xdpm * MBD__SWAP_K(u);
        } else {
            al = P * al + Q * MBD__SWAP_K(al);
            li = P * li + Q * MBD__SWAP_K(li);
            al += mbd__bcast(xdd) * ek + xdpm * MBD__SWAP_K(w);
            li += xdpm * MBD__SWAP_K(u);
        }
    } else {
        /* X_J shifts the origin by x e_k: u -= x e_k x w; v += [0; xd e_k];
           a += [0; xdd e_k] + v x [0; xd e_k] */
        mbd__v4 xpm = mbd__bcast(x) * pm;
        u += xpm * MBD__SWAP_K(w);
        u += mbd__bcast(xd) * ek;
        if (rest) {
            li = xdpm * MBD__SWAP_K(w);
        } else {
            li += xpm * MBD__SWAP_K(al);
            li += mbd__bcast(xdd) * ek + xdpm * MBD__SWAP_K(w);
        }
    }
#undef MBD__SWAP_K
    out[0] = w; out[1] = u; out[2] = al; out[3] = li;
}

/* The forward step of a floating root whose placement does not turn, with the world
 * accelerating by [0; acc]: E = EJ and w, dw from the Tait-Bryan part (mbd__tait_bryan), p
 * and its rates in qd[0..2], qdd[0..2]. v = vJ = [w; EJ pd], a = aJ + [0; E acc]; the
 * linear part of a is EJ (pdd + acc) + u x w, one product with EJ for both. The columns of
 * EJ are S's translation columns: each is stored four wide into S, its fourth lane a zero of
 * S or overwritten by the next store. */
MBD__INLINE void mbd__floating_root4(const double E[9], const double w[3], const double dw[3],
                                     const double qd[3], const double qdd[3],
                                     const double acc[3], double S[36], mbd__v4 out[4])
{
    mbd__v4 c0 = mbd__lanes3(E[0], E[3], E[6]), c1 = mbd__lanes3(E[1], E[4], E[7]),
            c2 = mbd__lanes3(E[2], E[5], E[8]);
    mbd__store4(S + 3, c0);
    mbd__store4(S + 9, c1);
    mbd__store4(S + 15, c2);
    mbd__v4 wv = mbd__lanes3(w[0], w[1], w[2]), dwv = mbd__lanes3(dw[0], dw[1], dw[2]);
    mbd__v4 u = c0 * mbd__bcast(qd[0]) + c1 * mbd__bcast(qd[1]) + c2 * mbd__bcast(qd[2]);
    mbd__v4 li = c0 * mbd__bcast(qdd[0] + acc[0]) + c1 * mbd__bcast(qdd[1] + acc[1])
               + c2 * mbd__bcast(qdd[2] + acc[2]) + MBD__CROSS4(u, wv);
    out[0] = wv; out[1] = u; out[2] = dwv; out[3] = li;
}

/* ---- articulated inertias four wide (articulated.h has the scalar forms and the algebra) ---- */

/* a 3x3 block as three rows in registers */
typedef struct mbd__m3 {
    mbd__v4 r[3];
} mbd__m3;

MBD__INLINE mbd__m3 mbd__m3_load(const double M[3][4])
{
    return (mbd__m3){ { mbd__load4(M[0]), mbd__load4(M[1]), mbd__load4(M[2]) } };
}
MBD__INLINE void mbd__m3_add_to(double M[3][4], mbd__m3 x)
{
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        mbd__store4(M[i], mbd__load4(M[i]) + x.r[i]);
}
/* the columns of M as rows */
MBD__INLINE mbd__m3 mbd__m3_transpose(mbd__m3 M)
{
    const mbd__v4 z = { 0.0, 0.0, 0.0, 0.0 };
    mbd__v4 t0 = __builtin_shufflevector(M.r[0], M.r[1], 0, 4, 2, 6);   /* x0 x1 z0 z1 */
    mbd__v4 t1 = __builtin_shufflevector(M.r[0], M.r[1], 1, 5, 3, 7);   /* y0 y1 -  - */
    mbd__v4 t2 = __builtin_shufflevector(M.r[2], z, 0, 4, 2, 6);        /* x2 0  z2 0 */
    mbd__v4 t3 = __builtin_shufflevector(M.r[2], z, 1, 5, 3, 7);        /* y2 0  -  0 */
    return (mbd__m3){ { __builtin_shufflevector(t0, t2, 0, 1, 4, 5),
                        __builtin_shufflevector(t1, t3, 0, 1, 4, 5),
                        __builtin_shufflevector(t0, t2, 2, 3, 6, 7) } };
}
/* M x = sum_k x_k (column k of M), from the columns as rows */
MBD__INLINE mbd__v4 mbd__m3_cols_apply(mbd__m3 cols, mbd__v4 x)
{
    return cols.r[0] * MBD__LANE(x, 0) + cols.r[1] * MBD__LANE(x, 1) + cols.r[2] * MBD__LANE(x, 2);
}

MBD__INLINE void mbd__abi_from_inertia4(mbd__abi *IA, const mbd__inertia4 *I)
{
    const mbd__v4 h = mbd__load4(I->h), nh = -h, m = mbd__bcast(I->m);   /* h[3] = 0 */
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        mbd__store4(IA->A[i], mbd__load4(I->J[i]));
    mbd__store4(IA->B[0], __builtin_shufflevector(h, nh, 3, 6, 1, 3));   /* B = [h]x */
    mbd__store4(IA->B[1], __builtin_shufflevector(h, nh, 2, 3, 4, 3));
    mbd__store4(IA->B[2], __builtin_shufflevector(h, nh, 5, 0, 3, 3));
    mbd__store4(IA->C[0], m * (mbd__v4){ 1.0, 0.0, 0.0, 0.0 });
    mbd__store4(IA->C[1], m * (mbd__v4){ 0.0, 1.0, 0.0, 0.0 });
    mbd__store4(IA->C[2], m * (mbd__v4){ 0.0, 0.0, 1.0, 0.0 });
}

/* [ow; ov] = IA [w; v] = [A w + B v; B^T w + C v] */
MBD__INLINE void mbd__abi_apply4(const mbd__abi *IA, mbd__v4 w, mbd__v4 v, mbd__v4 *ow,
                                 mbd__v4 *ov)
{
    mbd__m3 B = mbd__m3_load(IA->B);
    *ow = mbd__m3_cols_apply(mbd__m3_load(IA->A), w) + mbd__m3_cols_apply(mbd__m3_transpose(B), v);
    *ov = mbd__m3_cols_apply(B, w) + mbd__m3_cols_apply(mbd__m3_load(IA->C), v);
}

/* U = IA S for the k columns of S, 6 apart, into U's, 6 apart */
MBD__INLINE void mbd__abi_apply_columns4(const mbd__abi *IA, const double *S, int k, double *U)
{
    const mbd__m3 A = mbd__m3_load(IA->A), B = mbd__m3_load(IA->B), C = mbd__m3_load(IA->C);
    const mbd__m3 Bt = mbd__m3_transpose(B);
    for (int j = 0; j < k; j++) {
        mbd__v4 w = mbd__load3(S + 6 * j), v = mbd__load3(S + 6 * j + 3);
        mbd__store3(U + 6 * j, mbd__m3_cols_apply(A, w) + mbd__m3_cols_apply(Bt, v));
        mbd__store3(U + 6 * j + 3, mbd__m3_cols_apply(B, w) + mbd__m3_cols_apply(C, v));
    }
}

/* IA -= W U^T: A -= W_w U_w^T, B -= W_w U_v^T, C -= W_v U_v^T */
MBD__INLINE void mbd__abi_subtract4(mbd__abi *IA, mbd__v4 ww, mbd__v4 wv, mbd__v4 uw,
                                    mbd__v4 uv)
{
    MBD__UNROLL
    for (int s = 0; s < 3; s++) {
        mbd__v4 a = mbd__bcast(ww[s]), c = mbd__bcast(wv[s]);
        mbd__store4(IA->A[s], mbd__load4(IA->A[s]) - a * uw);
        mbd__store4(IA->B[s], mbd__load4(IA->B[s]) - a * uv);
        mbd__store4(IA->C[s], mbd__load4(IA->C[s]) - c * uv);
    }
}

/* articulated.h: mbd__abi_aligned_step, four wide */
MBD__INLINE void mbd__abi_aligned_step4(mbd__abi *IA, int j, double sg, double Dinv, double u,
                                        int has_parent, double pA[6], double U[6])
{
    mbd__v4 cw, cv;   /* column j of IA; A, C symmetric and B^T's columns B's rows */
    if (j < 3) {
        cw = mbd__load4(IA->A[j]);
        cv = mbd__load4(IA->B[j]);
    } else {
        cw = mbd__lanes3(IA->B[0][j - 3], IA->B[1][j - 3], IA->B[2][j - 3]);
        cv = mbd__load4(IA->C[j - 3]);
    }
    const mbd__v4 sgv = mbd__bcast(sg);
    mbd__store3(U, sgv * cw);
    mbd__store3(U + 3, sgv * cv);
    if (!has_parent)
        return;
    const mbd__v4 dv = mbd__bcast(Dinv), ww = cw * dv, wv = cv * dv, su = mbd__bcast(sg * u);
    mbd__abi_subtract4(IA, ww, wv, cw, cv);
    mbd__store3(pA, mbd__load3(pA) + ww * su);
    mbd__store3(pA + 3, mbd__load3(pA + 3) + wv * su);
}

/* E^T M E for a general rotation E (row-major) */
MBD__INLINE mbd__m3 mbd__m3_rotate_back(const double E[9], const double M[3][4])
{
    mbd__v4 e0 = mbd__lanes3(E[0], E[1], E[2]), e1 = mbd__lanes3(E[3], E[4], E[5]),
            e2 = mbd__lanes3(E[6], E[7], E[8]);
    mbd__m3 T, out;
    MBD__UNROLL
    for (int r = 0; r < 3; r++)   /* T = M E */
        T.r[r] = mbd__bcast(M[r][0]) * e0 + mbd__bcast(M[r][1]) * e1 + mbd__bcast(M[r][2]) * e2;
    MBD__UNROLL
    for (int i = 0; i < 3; i++)   /* out = E^T T: row i is sum_k E_ki T_k */
        out.r[i] = mbd__bcast(E[i]) * T.r[0] + mbd__bcast(E[3 + i]) * T.r[1]
                 + mbd__bcast(E[6 + i]) * T.r[2];
    return out;
}

/* the same for a turn by (c, s) in the plane (i1, i2) of e_k alone (articulated.h:
 * mbd__rotate_back_plane): T = M E turns the columns, E^T T the rows */
MBD__INLINE mbd__m3 mbd__m3_rotate_back_plane(const int k, double c, double s,
                                              const double M[3][4])
{
    const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
    /* dd = c at i1 and i2, 1 at k; qq = -s at i1, s at i2: constant patterns times c and s */
    const mbd__v4 ek = { k == 0, k == 1, k == 2, 0.0 };
    const mbd__v4 mp = { i1 == 0 ? -1.0 : i2 == 0 ? 1.0 : 0.0, i1 == 1 ? -1.0 : i2 == 1 ? 1.0 : 0.0,
                         i1 == 2 ? -1.0 : i2 == 2 ? 1.0 : 0.0, 0.0 };
    const mbd__v4 dd = mbd__bcast(c) * (1.0 - ek) + ek, qq = mbd__bcast(s) * mp;
    mbd__m3 T, out;
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {
        mbd__v4 x = mbd__load4(M[r]);
        T.r[r] = dd * x + qq * MBD__SWAP4(k, x);
    }
    mbd__v4 cv = mbd__bcast(c), sv = mbd__bcast(s);
    out.r[k] = T.r[k];
    out.r[i1] = cv * T.r[i1] - sv * T.r[i2];
    out.r[i2] = sv * T.r[i1] + cv * T.r[i2];
    return out;
}

/* acc += the blocks (A, B, C), in the parent's axes at the body origin, moved to the
 * parent's origin by r (articulated.h: mbd__abi_shift_add). With R = [r]x, a row times R is
 * the row x r, so that B'' = B + R C and A'' = A + R B^T - B'' R = A - (B R)^T - B'' R. */
MBD__INLINE void mbd__abi_shift_add4(mbd__abi *acc, const double r[3], mbd__m3 A, mbd__m3 B,
                                     mbd__m3 C)
{
    const mbd__v4 rv = mbd__lanes3(r[0], r[1], r[2]), ryzx = MBD__YZX(rv);
    const mbd__v4 rx = mbd__bcast(r[0]), ry = mbd__bcast(r[1]), rz = mbd__bcast(r[2]);
#define MBD__TIMES_R(a) MBD__YZX((a) * ryzx - MBD__YZX(a) * rv)   /* a x r */
    mbd__m3 Bs, BR, A2;
    Bs.r[0] = B.r[0] - rz * C.r[1] + ry * C.r[2];
    Bs.r[1] = B.r[1] + rz * C.r[0] - rx * C.r[2];
    Bs.r[2] = B.r[2] - ry * C.r[0] + rx * C.r[1];
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        BR.r[i] = MBD__TIMES_R(B.r[i]);
    mbd__m3 BRt = mbd__m3_transpose(BR);
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        A2.r[i] = A.r[i] - BRt.r[i] - MBD__TIMES_R(Bs.r[i]);
#undef MBD__TIMES_R
    mbd__m3_add_to(acc->A, A2);
    mbd__m3_add_to(acc->B, Bs);
    mbd__m3_add_to(acc->C, C);
}

/* articulated.h: mbd__abi_bias_to_parent, four wide. E^T x is the rows of E (row-major)
 * weighted by x's entries. */
MBD__INLINE void mbd__abi_bias_to_parent4(const mbd__abi *IA, const double c[6],
                                          const double pA[6], const mbd_xform *X,
                                          double acc[6])
{
    mbd__v4 n, g;
    mbd__abi_apply4(IA, mbd__load3(c), mbd__load3(c + 3), &n, &g);
    n += mbd__load3(pA);
    g += mbd__load3(pA + 3);
    const mbd__m3 rows = { { mbd__load3(X->E), mbd__load3(X->E + 3), mbd__load3(X->E + 6) } };
    const mbd__v4 gp = mbd__m3_cols_apply(rows, g);
    const mbd__v4 np = mbd__m3_cols_apply(rows, n) + MBD__CROSS4(mbd__load3(X->r), gp);
    mbd__store3(acc, mbd__load3(acc) + np);
    mbd__store3(acc + 3, mbd__load3(acc + 3) + gp);
}

/* articulated.h: mbd__aba_aligned_accel, four wide. E x is the columns of E weighted by x's
 * entries. */
MBD__INLINE double mbd__aba_aligned_accel4(const mbd_xform *X, const double ap[6], double a[6],
                                           const double U[6], double Dinv, double u, int col,
                                           double sg)
{
    const double *E = X->E;
    const mbd__m3 cols = { { mbd__lanes3(E[0], E[3], E[6]), mbd__lanes3(E[1], E[4], E[7]),
                             mbd__lanes3(E[2], E[5], E[8]) } };
    const mbd__v4 w = mbd__load3(ap), v = mbd__load3(ap + 3) - MBD__CROSS4(mbd__load3(X->r), w);
    mbd__v4 aw = mbd__m3_cols_apply(cols, w) + mbd__load3(a);
    mbd__v4 av = mbd__m3_cols_apply(cols, v) + mbd__load3(a + 3);
    const mbd__v4 t = mbd__load3(U) * aw + mbd__load3(U + 3) * av;
    const double x = Dinv * (u - (t[0] + t[1] + t[2]));
    mbd__store3(a, aw);
    mbd__store3(a + 3, av);
    a[col] += sg * x;
    return x;
}

/* ---- rigid-body inertias four wide, for CRBA (crba.c), which runs them in both kernel sets:
 * the same vector arithmetic whatever the set, so that without fused multiply-adds (the
 * default build) the mass matrix agrees to the bit ---- */

/* acc += X^T I X (spatial.h: mbd__inertia_add_to_parent): J and h rotated into the parent's
 * axes, then moved to its origin by r: J'' = J' - r (m r + h')^T - h' r^T + (m r.r + 2 r.h') 1,
 * h'' = h' + m r */
MBD__INLINE void mbd__inertia4_add_to_parent(mbd__inertia4 *acc, const mbd_xform *X,
                                             const mbd__inertia4 *I)
{
    const double *E = X->E;
    const mbd__m3 rows = { { mbd__lanes3(E[0], E[1], E[2]), mbd__lanes3(E[3], E[4], E[5]),
                             mbd__lanes3(E[6], E[7], E[8]) } };
    const mbd__m3 J = mbd__m3_rotate_back(E, I->J);
    const mbd__v4 h = mbd__m3_cols_apply(rows, mbd__load4(I->h));   /* E^T h */
    const mbd__v4 r = mbd__lanes3(X->r[0], X->r[1], X->r[2]), m = mbd__bcast(I->m);
    const mbd__v4 mrh = m * r + h, rr = r * r, rh = r * h;
    const double diag = I->m * (rr[0] + rr[1] + rr[2]) + 2.0 * (rh[0] + rh[1] + rh[2]);
    MBD__UNROLL
    for (int i = 0; i < 3; i++) {
        const mbd__v4 ei = { i == 0, i == 1, i == 2, 0.0 };
        mbd__store4(acc->J[i], mbd__load4(acc->J[i]) + (J.r[i] - mbd__bcast(X->r[i]) * mrh
                                                        - mbd__bcast(h[i]) * r + diag * ei));
    }
    mbd__store4(acc->h, mbd__load4(acc->h) + mrh);
    acc->m += I->m;
}

/* t[2j], t[2j + 1] = s[j], c[j] for j = 0..3 */
MBD__INLINE void mbd__interleave4(const double s[4], const double c[4], double t[8])
{
    mbd__v4 sv = mbd__load4(s), cv = mbd__load4(c);
    mbd__v4 ev = __builtin_shufflevector(sv, cv, 0, 4, 2, 6);   /* s0 c0 s2 c2 */
    mbd__v4 od = __builtin_shufflevector(sv, cv, 1, 5, 3, 7);
    mbd__store4(t, __builtin_shufflevector(ev, od, 0, 1, 4, 5));
    mbd__store4(t + 4, __builtin_shufflevector(ev, od, 2, 3, 6, 7));
}

/* ---- finiteness: x - x is +0 for a finite x and NaN otherwise, summed four lanes wide ---- */

typedef mbd__v4 mbd__finite_acc_t;
#define MBD__FINITE_SUM(acc) (((acc)[0] + (acc)[1]) + ((acc)[2] + (acc)[3]))
/* acc += x - x over x[0..n); the last four overlap the ones before, which a finiteness
 * test does not mind */
MBD__INLINE void mbd__finite_acc(mbd__finite_acc_t *acc, const double *x, int n)
{
    if (n < 4) {
        mbd__v4 t = { n > 0 ? x[0] : 0.0, n > 1 ? x[1] : 0.0, n > 2 ? x[2] : 0.0, 0.0 };
        *acc += t - t;
        return;
    }
    mbd__v4 v;
    for (int i = 0; i + 4 < n; i += 4) {
        v = mbd__load4(x + i);
        *acc += v - v;
    }
    v = mbd__load4(x + n - 4);
    *acc += v - v;
}
/* the same over three vectors of one length n >= 4 in one sweep */
MBD__INLINE void mbd__finite_acc3(mbd__finite_acc_t *acc, const double *x, const double *y,
                                  const double *z, int n)
{
    mbd__v4 a, b, c;
    for (int i = 0; i + 4 < n; i += 4) {
        a = mbd__load4(x + i); b = mbd__load4(y + i); c = mbd__load4(z + i);
        *acc += (a - a) + (b - b) + (c - c);
    }
    a = mbd__load4(x + n - 4); b = mbd__load4(y + n - 4); c = mbd__load4(z + n - 4);
    *acc += (a - a) + (b - b) + (c - c);
}
#else
typedef double mbd__finite_acc_t;
#define MBD__FINITE_SUM(acc) (acc)
static inline void mbd__finite_acc(mbd__finite_acc_t *acc, const double *x, int n)
{
    for (int i = 0; i < n; i++)
        *acc += x[i] - x[i];
}
static inline void mbd__finite_acc3(mbd__finite_acc_t *acc, const double *x, const double *y,
                                    const double *z, int n)
{
    mbd__finite_acc(acc, x, n);
    mbd__finite_acc(acc, y, n);
    mbd__finite_acc(acc, z, n);
}
#endif

/* 1 if x[0..n) are all finite */
static inline int mbd__all_finite(const double *x, int n)
{
    mbd__finite_acc_t acc = { 0.0 };
    mbd__finite_acc(&acc, x, n);
    return MBD__FINITE_SUM(acc) == 0.0;
}

/* ---- prefetch in big trees ----
 * In a big tree a body's parent may be anywhere earlier in the arrays, and its rows have
 * left L2 by the time the body needs them (a chain's parent is the body just done). So the
 * passes over trees of MBD__PREFETCH_MIN_BODIES or more ask for the parent's rows
 * MBD__PREFETCH_AHEAD bodies ahead; in smaller ones everything stays in cache. */
#define MBD__PREFETCH_MIN_BODIES 512
#define MBD__PREFETCH_AHEAD 6
#if defined(__GNUC__)
#define MBD__PREFETCH(p, for_write) __builtin_prefetch(p, for_write)
#else
#define MBD__PREFETCH(p, for_write) ((void)(p))
#endif
/* every cache line of the row of row_bytes at p; for_write must be a constant, hence macros */
#define MBD__PREFETCH_ROW(p, row_bytes, for_write)                                              \
    do {                                                                                        \
        const char *row_ = (const char *)(p);                                                   \
        for (size_t k_ = 0; k_ < (row_bytes); k_ += 64)                                         \
            MBD__PREFETCH(row_ + k_, for_write);                                                \
        MBD__PREFETCH(row_ + (row_bytes) - 1, for_write);                                       \
    } while (0)
/* body j's parent's row of the per-body array rows, if j is a body whose parent is not the
 * body before it (that one is still in cache) */
#define MBD__PREFETCH_PARENT_ROW(m, j, rows, for_write)                                         \
    do {                                                                                        \
        const int j_ = (j);                                                                     \
        if (j_ >= 0 && j_ < (m)->nbody && (m)->body[j_].parent >= 0 &&                          \
            (m)->body[j_].parent != j_ - 1)                                                     \
            MBD__PREFETCH_ROW(&(rows)[(m)->body[j_].parent], sizeof (rows)[0], for_write);      \
    } while (0)

#endif
