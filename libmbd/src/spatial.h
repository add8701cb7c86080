/* spatial.h - 6D spatial algebra (Featherstone, RBDA ch. 2) on fixed-size arrays.
 * Motion vectors are [omega; v], force vectors [n; f]. A transform X = (E, r) takes
 * coordinates from frame A to frame B, where E rotates A-components into B-components
 * and r is B's origin in A coordinates. Spatial inertia (m, h = m c, Ibar about the
 * origin) keeps the 6x6 matrix implicit. Everything is inline: these are the
 * inner loops of every algorithm. */
#ifndef MBD_SPATIAL_H
#define MBD_SPATIAL_H

#include <stddef.h>
#include <string.h>

/* inlined wherever used: the algorithms are compiled once per kernel set (kernels.h), and each
   copy must carry its own */
#if defined(__GNUC__)
#define MBD__INLINE static inline __attribute__((always_inline))
#define MBD__UNROLL _Pragma("GCC unroll 9")   /* short fixed loops written out (-O2 does not) */
#else
#define MBD__INLINE static inline
#define MBD__UNROLL
#endif

typedef struct mbd_xform {
    double E[9];   /* row-major */
    double r[3];
} mbd_xform;

typedef struct mbd_inertia {
    double I[9];   /* rotational inertia about the frame origin */
    double h[3];   /* first moment m c */
    double m;      /* mass */
} mbd_inertia;

MBD__INLINE void mbd__cross3(double out[3], const double a[3], const double b[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x; out[1] = y; out[2] = z;
}

MBD__INLINE double mbd__dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* out = A x (out may alias x) */
MBD__INLINE void mbd__mat3_vec(double out[3], const double A[9], const double x[3])
{
    double a = A[0] * x[0] + A[1] * x[1] + A[2] * x[2];
    double b = A[3] * x[0] + A[4] * x[1] + A[5] * x[2];
    double c = A[6] * x[0] + A[7] * x[1] + A[8] * x[2];
    out[0] = a; out[1] = b; out[2] = c;
}

/* out = A^T x (out may alias x) */
MBD__INLINE void mbd__mat3t_vec(double out[3], const double A[9], const double x[3])
{
    double a = A[0] * x[0] + A[3] * x[1] + A[6] * x[2];
    double b = A[1] * x[0] + A[4] * x[1] + A[7] * x[2];
    double c = A[2] * x[0] + A[5] * x[1] + A[8] * x[2];
    out[0] = a; out[1] = b; out[2] = c;
}

/* out = A B (out must not alias) */
MBD__INLINE void mbd__mat3_mul(double out[9], const double A[9], const double B[9])
{
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        MBD__UNROLL
        for (int j = 0; j < 3; j++)
            out[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

/* out = A B^T (out must not alias) */
MBD__INLINE void mbd__mat3_mul_t(double out[9], const double A[9], const double B[9])
{
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        MBD__UNROLL
        for (int j = 0; j < 3; j++)
            out[3 * i + j] = A[3 * i] * B[3 * j] + A[3 * i + 1] * B[3 * j + 1]
                           + A[3 * i + 2] * B[3 * j + 2];
}

/* out = X m for a motion vector: [E w; E (v - r x w)] (out may alias m).
 * Inputs are read into locals first so the compiler need not reload them after stores. */
MBD__INLINE void mbd__xform_motion(double out[6], const mbd_xform *X, const double m[6])
{
    const double *E = X->E;
    double e0 = E[0], e1 = E[1], e2 = E[2], e3 = E[3], e4 = E[4], e5 = E[5];
    double e6 = E[6], e7 = E[7], e8 = E[8];
    double r0 = X->r[0], r1 = X->r[1], r2 = X->r[2];
    double w0 = m[0], w1 = m[1], w2 = m[2];
    double u0 = m[3] - (r1 * w2 - r2 * w1);
    double u1 = m[4] - (r2 * w0 - r0 * w2);
    double u2 = m[5] - (r0 * w1 - r1 * w0);
    out[0] = e0 * w0 + e1 * w1 + e2 * w2;
    out[1] = e3 * w0 + e4 * w1 + e5 * w2;
    out[2] = e6 * w0 + e7 * w1 + e8 * w2;
    out[3] = e0 * u0 + e1 * u1 + e2 * u2;
    out[4] = e3 * u0 + e4 * u1 + e5 * u2;
    out[5] = e6 * u0 + e7 * u1 + e8 * u2;
}

/* out = X^T f for a force vector, B -> A: [E^T n + r x E^T f; E^T f] (out may alias f) */
MBD__INLINE void mbd__xform_force_inv(double out[6], const mbd_xform *X, const double f[6])
{
    const double *E = X->E;
    double e0 = E[0], e1 = E[1], e2 = E[2], e3 = E[3], e4 = E[4], e5 = E[5];
    double e6 = E[6], e7 = E[7], e8 = E[8];
    double r0 = X->r[0], r1 = X->r[1], r2 = X->r[2];
    double n0 = f[0], n1 = f[1], n2 = f[2], f0 = f[3], f1 = f[4], f2 = f[5];
    double g0 = e0 * f0 + e3 * f1 + e6 * f2;
    double g1 = e1 * f0 + e4 * f1 + e7 * f2;
    double g2 = e2 * f0 + e5 * f1 + e8 * f2;
    out[0] = e0 * n0 + e3 * n1 + e6 * n2 + (r1 * g2 - r2 * g1);
    out[1] = e1 * n0 + e4 * n1 + e7 * n2 + (r2 * g0 - r0 * g2);
    out[2] = e2 * n0 + e5 * n1 + e8 * n2 + (r0 * g1 - r1 * g0);
    out[3] = g0;
    out[4] = g1;
    out[5] = g2;
}

/* out = v x m, the motion cross product (out must not alias) */
MBD__INLINE void mbd__cross_motion(double out[6], const double v[6], const double m[6])
{
    double w0 = v[0], w1 = v[1], w2 = v[2], u0 = v[3], u1 = v[4], u2 = v[5];
    double a0 = m[0], a1 = m[1], a2 = m[2], b0 = m[3], b1 = m[4], b2 = m[5];
    out[0] = w1 * a2 - w2 * a1;
    out[1] = w2 * a0 - w0 * a2;
    out[2] = w0 * a1 - w1 * a0;
    out[3] = w1 * b2 - w2 * b1 + (u1 * a2 - u2 * a1);
    out[4] = w2 * b0 - w0 * b2 + (u2 * a0 - u0 * a2);
    out[5] = w0 * b1 - w1 * b0 + (u0 * a1 - u1 * a0);
}

/* out = I m: [Ibar w + h x v; m v - h x w] (out must not alias) */
MBD__INLINE void mbd__inertia_apply(double out[6], const mbd_inertia *I, const double m[6])
{
    const double *J = I->I;
    double h0 = I->h[0], h1 = I->h[1], h2 = I->h[2], mass = I->m;
    double w0 = m[0], w1 = m[1], w2 = m[2], u0 = m[3], u1 = m[4], u2 = m[5];
    out[0] = J[0] * w0 + J[1] * w1 + J[2] * w2 + (h1 * u2 - h2 * u1);
    out[1] = J[3] * w0 + J[4] * w1 + J[5] * w2 + (h2 * u0 - h0 * u2);
    out[2] = J[6] * w0 + J[7] * w1 + J[8] * w2 + (h0 * u1 - h1 * u0);
    out[3] = mass * u0 - (h1 * w2 - h2 * w1);
    out[4] = mass * u1 - (h2 * w0 - h0 * w2);
    out[5] = mass * u2 - (h0 * w1 - h1 * w0);
}

/* f = I a + v x* (I v), the wrench that gives a body of inertia I, moving with v, the
 * acceleration a (RBDA eq 5.9). With v = [w; u], a = [b; c], I v = [J w + h x u; m u - h x w]:
 *   f_lin = m c - h x b + w x g,                       g = m u - h x w
 *   f_ang = J b + w x (J w) + h x c + u x g + w x (h x u)
 * computed in that order so that few values are live at once (no register spills). */
MBD__INLINE void mbd__body_wrench(double f[6], const mbd_inertia *I, const double v[6],
                                    const double a[6])
{
    double w0 = v[0], w1 = v[1], w2 = v[2], u0 = v[3], u1 = v[4], u2 = v[5];
    double b0 = a[0], b1 = a[1], b2 = a[2], c0 = a[3], c1 = a[4], c2 = a[5];
    double h0 = I->h[0], h1 = I->h[1], h2 = I->h[2], mass = I->m;
    double g0 = mass * u0 - (h1 * w2 - h2 * w1);
    double g1 = mass * u1 - (h2 * w0 - h0 * w2);
    double g2 = mass * u2 - (h0 * w1 - h1 * w0);
    f[3] = mass * c0 - (h1 * b2 - h2 * b1) + (w1 * g2 - w2 * g1);
    f[4] = mass * c1 - (h2 * b0 - h0 * b2) + (w2 * g0 - w0 * g2);
    f[5] = mass * c2 - (h0 * b1 - h1 * b0) + (w0 * g1 - w1 * g0);
    /* p = h x c + u x g + w x (h x u) */
    double k0 = h1 * u2 - h2 * u1, k1 = h2 * u0 - h0 * u2, k2 = h0 * u1 - h1 * u0;
    double p0 = (h1 * c2 - h2 * c1) + (u1 * g2 - u2 * g1) + (w1 * k2 - w2 * k1);
    double p1 = (h2 * c0 - h0 * c2) + (u2 * g0 - u0 * g2) + (w2 * k0 - w0 * k2);
    double p2 = (h0 * c1 - h1 * c0) + (u0 * g1 - u1 * g0) + (w0 * k1 - w1 * k0);
    const double *J = I->I;   /* symmetric: one triangle */
    double j0 = J[0], j1 = J[1], j2 = J[2], j4 = J[4], j5 = J[5], j8 = J[8];
    double n0 = j0 * w0 + j1 * w1 + j2 * w2;
    double n1 = j1 * w0 + j4 * w1 + j5 * w2;
    double n2 = j2 * w0 + j5 * w1 + j8 * w2;
    f[0] = j0 * b0 + j1 * b1 + j2 * b2 + (w1 * n2 - w2 * n1) + p0;
    f[1] = j1 * b0 + j4 * b1 + j5 * b2 + (w2 * n0 - w0 * n2) + p1;
    f[2] = j2 * b0 + j5 * b1 + j8 * b2 + (w0 * n1 - w1 * n0) + p2;
}

/* acc += X^T I X: the inertia I given in frame B added to acc in frame A (RBDA eq 2.66). */
MBD__INLINE void mbd__inertia_add_to_parent(mbd_inertia *acc, const mbd_xform *X,
                                              const mbd_inertia *I)
{
    const double *r = X->r;
    double h[3], T[9], Ir[9];
    mbd__mat3t_vec(h, X->E, I->h);            /* h rotated into A axes */
    mbd__mat3_mul(T, I->I, X->E);             /* Ibar E */
    MBD__UNROLL
    for (int i = 0; i < 3; i++)               /* E^T Ibar E */
        MBD__UNROLL
        for (int j = 0; j < 3; j++)
            Ir[3 * i + j] = X->E[i] * T[j] + X->E[3 + i] * T[3 + j] + X->E[6 + i] * T[6 + j];
    /* shift from B's origin to A's: m(|r|^2 1 - r r^T) - (h r^T + r h^T) + 2 (r.h) 1 */
    double rr = mbd__dot3(r, r), rh = mbd__dot3(r, h), m = I->m;
    MBD__UNROLL
    for (int i = 0; i < 3; i++)
        MBD__UNROLL
        for (int j = 0; j < 3; j++)
            acc->I[3 * i + j] += Ir[3 * i + j] - m * r[i] * r[j] - h[i] * r[j] - r[i] * h[j];
    double diag = m * rr + 2.0 * rh;
    acc->I[0] += diag; acc->I[4] += diag; acc->I[8] += diag;
    acc->h[0] += h[0] + m * r[0];
    acc->h[1] += h[1] + m * r[1];
    acc->h[2] += h[2] + m * r[2];
    acc->m += m;
}

#endif
