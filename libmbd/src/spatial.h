/* spatial.h - 6D spatial algebra (Featherstone, RBDA ch. 2) on fixed-size arrays.
 * Motion vectors are [omega; v], force vectors [n; f]. A transform X = (E, r) takes
 * coordinates from frame A to frame B, where E rotates A-components into B-components
 * and r is B's origin in A coordinates. Spatial inertia (m, h = m c, Ibar about the
 * origin) keeps the 6x6 matrix implicit. Everything is static inline: these are the
 * inner loops of every algorithm. */
#ifndef MBD_SPATIAL_H
#define MBD_SPATIAL_H

#include <stddef.h>
#include <string.h>

typedef struct mbd_xform {
    double E[9];   /* row-major */
    double r[3];
} mbd_xform;

typedef struct mbd_inertia {
    double I[9];   /* rotational inertia about the frame origin */
    double h[3];   /* first moment m c */
    double m;      /* last: four-wide loads of a row of I or of h stay inside the struct */
} mbd_inertia;

static inline void mbd__cross3(double out[3], const double a[3], const double b[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x; out[1] = y; out[2] = z;
}

static inline double mbd__dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* out = A x (out may alias x) */
static inline void mbd__mat3_vec(double out[3], const double A[9], const double x[3])
{
    double a = A[0] * x[0] + A[1] * x[1] + A[2] * x[2];
    double b = A[3] * x[0] + A[4] * x[1] + A[5] * x[2];
    double c = A[6] * x[0] + A[7] * x[1] + A[8] * x[2];
    out[0] = a; out[1] = b; out[2] = c;
}

/* out = A^T x (out may alias x) */
static inline void mbd__mat3t_vec(double out[3], const double A[9], const double x[3])
{
    double a = A[0] * x[0] + A[3] * x[1] + A[6] * x[2];
    double b = A[1] * x[0] + A[4] * x[1] + A[7] * x[2];
    double c = A[2] * x[0] + A[5] * x[1] + A[8] * x[2];
    out[0] = a; out[1] = b; out[2] = c;
}

/* out = A B (out must not alias) */
static inline void mbd__mat3_mul(double out[9], const double A[9], const double B[9])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

/* out = A B^T (out must not alias) */
static inline void mbd__mat3_mul_t(double out[9], const double A[9], const double B[9])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[3 * i + j] = A[3 * i] * B[3 * j] + A[3 * i + 1] * B[3 * j + 1]
                           + A[3 * i + 2] * B[3 * j + 2];
}

/* out = X m for a motion vector: [E w; E (v - r x w)] (out may alias m).
 * Inputs are read into locals first so the compiler need not reload them after stores. */
static inline void mbd__xform_motion(double out[6], const mbd_xform *X, const double m[6])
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
static inline void mbd__xform_force_inv(double out[6], const mbd_xform *X, const double f[6])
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
static inline void mbd__cross_motion(double out[6], const double v[6], const double m[6])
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
static inline void mbd__inertia_apply(double out[6], const mbd_inertia *I, const double m[6])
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

#if defined(__has_builtin)
#if __has_builtin(__builtin_shufflevector)
#define MBD__HAVE_SHUFFLE 1
#endif
#endif
#if defined(__AVX2__) && defined(__FMA__) && defined(MBD__HAVE_SHUFFLE)
/* The same with AVX2: each 3-vector in the first three lanes of one register, cross products
 * as a x b = yzx(a yzx(b) - yzx(a) b). Four-wide loads read one double past each 3-vector:
 * v and a are read from offsets 0 and 3 of their six, so the caller keeps one readable
 * double after each (mbd_data's v rows have one spare row, RNEA's slots are 16 doubles wide
 * for 12); the inertia's rows and h are read as parts of the whole struct, whose layout is
 * fixed below. */
_Static_assert(sizeof(mbd_inertia) == 13 * sizeof(double) &&
               offsetof(mbd_inertia, I) == 0 && offsetof(mbd_inertia, h) == 9 * sizeof(double) &&
               offsetof(mbd_inertia, m) == 12 * sizeof(double),
               "mbd_inertia: I, h, m packed in this order");
#define MBD__VECTOR_KERNELS 1
typedef double mbd__v4 __attribute__((vector_size(32)));
static inline mbd__v4 mbd__load4(const double *p)
{
    mbd__v4 x;
    memcpy(&x, p, sizeof x);
    return x;
}
static inline void mbd__store4(double *p, mbd__v4 x)
{
    memcpy(p, &x, sizeof x);
}
/* p[0..2] into lanes 0-2 (lane 3 zero) as one 16-byte and one 8-byte load, each inside the
 * four-wide store of an AVX2 step that wrote it, so that the processor forwards it (after a
 * scalar step's 8-byte stores the 16-byte load waits for them to reach the cache instead) */
static inline mbd__v4 mbd__load3(const double *p)
{
    typedef double v2 __attribute__((vector_size(16)));
    v2 lo, hi = { p[2], 0.0 };
    memcpy(&lo, p, sizeof lo);
    return __builtin_shufflevector(lo, hi, 0, 1, 2, 3);
}
static inline mbd__v4 mbd__bcast(double x)
{
    return (mbd__v4){ x, x, x, x };
}
/* (x, y, z, 0) */
static inline mbd__v4 mbd__lanes3(double x, double y, double z)
{
    typedef long long v4i __attribute__((vector_size(32)));
    return (mbd__v4)((v4i)(mbd__v4){ x, y, z, z } & (v4i){ -1, -1, -1, 0 });
}
#define MBD__YZX(a) __builtin_shufflevector(a, a, 1, 2, 0, 3)
#define MBD__LANE(a, k) __builtin_shufflevector(a, a, k, k, k, k)
/* the body wrench from v = [w; u] and a = [b; c] in registers */
static inline void mbd__body_wrench4(double f[6], const mbd_inertia *I, mbd__v4 w, mbd__v4 u,
                                     mbd__v4 b, mbd__v4 c)
{
    const unsigned char *In = (const unsigned char *)I;   /* doubles: I 0-8, h 9-11, m 12 */
    mbd__v4 h, j0, j1, j2;
    memcpy(&h, In + 9 * sizeof(double), sizeof h);
    memcpy(&j0, In, sizeof j0);
    memcpy(&j1, In + 3 * sizeof(double), sizeof j1);
    memcpy(&j2, In + 6 * sizeof(double), sizeof j2);
    mbd__v4 m = { I->m, I->m, I->m, I->m };
    mbd__v4 wy = MBD__YZX(w), uy = MBD__YZX(u), hy = MBD__YZX(h);
    /* I v = [n; g] = [J w + h x u; m u - h x w] */
    mbd__v4 n = j0 * MBD__LANE(w, 0) + j1 * MBD__LANE(w, 1) + j2 * MBD__LANE(w, 2)
              + MBD__YZX(h * uy - hy * u);
    mbd__v4 g = m * u - MBD__YZX(h * wy - hy * w);
    mbd__v4 ny = MBD__YZX(n), gy = MBD__YZX(g);
    /* I a + v x* (I v) = [J b + h x c + w x n + u x g; m c - h x b + w x g] */
    mbd__v4 fa = j0 * MBD__LANE(b, 0) + j1 * MBD__LANE(b, 1) + j2 * MBD__LANE(b, 2)
               + MBD__YZX(h * MBD__YZX(c) - hy * c) + MBD__YZX(w * ny - wy * n)
               + MBD__YZX(u * gy - uy * g);
    mbd__v4 fl = m * c - MBD__YZX(h * MBD__YZX(b) - hy * b) + MBD__YZX(w * gy - wy * g);
    mbd__v4 hi = __builtin_shufflevector(fa, fl, 2, 4, 5, 6);   /* f[2..5] */
    memcpy(f, &fa, 2 * sizeof(double));
    memcpy(f + 2, &hi, sizeof hi);
}
static inline void mbd__body_wrench(double f[6], const mbd_inertia *I, const double v[6],
                                    const double a[6])
{
    /* 3-vectors in the first three lanes; the fourth holds the next double in memory (u[0]
       after w; after u the next row, the spare row or the slot's own doubles 12-15: finite
       numbers of the same kinds; the next field of the inertia), which never reaches lanes
       0-2 (MBD__YZX keeps lane 3 in place, MBD__LANE reads 0-2) and is not stored */
    mbd__body_wrench4(f, I, mbd__load4(v), mbd__load4(v + 3), mbd__load4(a), mbd__load4(a + 3));
}
#else
/* f = I a + v x* (I v), the wrench that gives a body of inertia I, moving with v, the
 * acceleration a (RBDA eq 5.9). With v = [w; u], a = [b; c], I v = [J w + h x u; m u - h x w]:
 *   f_lin = m c - h x b + w x g,                       g = m u - h x w
 *   f_ang = J b + w x (J w) + h x c + u x g + w x (h x u)
 * computed in that order so that few values are live at once (no register spills). */
static inline void mbd__body_wrench(double f[6], const mbd_inertia *I, const double v[6],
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
#endif

/* acc += X^T I X: the inertia I given in frame B added to acc in frame A (RBDA eq 2.66). */
static inline void mbd__inertia_add_to_parent(mbd_inertia *acc, const mbd_xform *X,
                                              const mbd_inertia *I)
{
    const double *r = X->r;
    double h[3], T[9], Ir[9];
    mbd__mat3t_vec(h, X->E, I->h);            /* h rotated into A axes */
    mbd__mat3_mul(T, I->I, X->E);             /* Ibar E */
    for (int i = 0; i < 3; i++)               /* E^T Ibar E */
        for (int j = 0; j < 3; j++)
            Ir[3 * i + j] = X->E[i] * T[j] + X->E[3 + i] * T[3 + j] + X->E[6 + i] * T[6 + j];
    /* shift from B's origin to A's: m(|r|^2 1 - r r^T) - (h r^T + r h^T) + 2 (r.h) 1 */
    double rr = mbd__dot3(r, r), rh = mbd__dot3(r, h), m = I->m;
    for (int i = 0; i < 3; i++)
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
