/* kernels_trig.h - sine and cosine of an angle together, for the joint transforms, and of four
 * at once. Joint angles are moderate, so a Cody-Waite reduction by pi/2 and the classic
 * minimax kernels on [-pi/4, pi/4] (coefficients from Sun's fdlibm, accurate to about 1 ulp)
 * do the pair in about half the work of libm's two calls; angles beyond 1e5 rad fall back to
 * libm. */
#ifndef MBD_KERNELS_TRIG_H
#define MBD_KERNELS_TRIG_H

#include <float.h>
#include <math.h>
#include <string.h>

#include "spatial.h"

/* The reduction's rounding by 1.5 * 2^52 and the NaN tests elsewhere need IEEE arithmetic
 * as written: -ffast-math and -ffinite-math-only fold them away, and say so by a macro;
 * -fassociative-math alone, which no macro announces, is caught when a model is created
 * (model.c: ieee_arithmetic). */
#if defined(__FAST_MATH__) || (defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__)
#error "libmbd needs IEEE floating point: build it without -ffast-math / -Ofast / -ffinite-math-only"
#endif

/* pi/2 split so that n * PIO2_HI and n * PIO2_MID are exact for |n| < 2^20 */
#define PIO2_HI  1.57079632673412561417e+00
#define PIO2_MID 6.07710050630396597660e-11
#define PIO2_LO  2.02226624879595063154e-21
#define INV_PIO2 6.36619772367581382433e-01
#define MBD__ROUND_SHIFT 6755399441055744.0   /* 1.5 * 2^52 */

/* The kernels on [-pi/4, pi/4] for r with z = r^2, written once for doubles and for vectors
 * of them: sin r (SR) and cos r (CR) = 1 - z/2 + q with the rounding error of 1 - z/2 put
 * back. K(i) is coefficient i: a literal for doubles, a four-lane memory operand for vectors. */
#define MBD__SIN_COEFFS -1.66666666666666324348e-01, 8.33333333332248946124e-03, \
    -1.98412698298579493134e-04, 2.75573137070700676789e-06, -2.50507602534068634195e-08, \
    1.58969099521155010221e-10
#define MBD__COS_COEFFS 4.16666666666666019037e-02, -1.38888888888741095749e-03, \
    2.48015872894767294178e-05, -2.75573143513906633035e-07, 2.08757232129817482790e-09, \
    -1.13596475577881948265e-11
#define MBD__SIN_POLY(K, r, z) ((r) + (r) * (z) * (K(0) + (z) * (K(1) + (z) * (K(2) \
    + (z) * (K(3) + (z) * (K(4) + (z) * K(5)))))))
#define MBD__COS_POLY(K, z, hz, w) ((w) + (((1.0 - (w)) - (hz)) + (z) * (z) * (K(6) \
    + (z) * (K(7) + (z) * (K(8) + (z) * (K(9) + (z) * (K(10) + (z) * K(11))))))))
static const double mbd__trig_coeff[12] = { MBD__SIN_COEFFS, MBD__COS_COEFFS };
#define MBD__TRIG_K(i) mbd__trig_coeff[i]

MBD__INLINE void mbd__sincos(double x, double *s, double *c)
{
    if (!(fabs(x) < 1e5)) {
        *s = sin(x);
        *c = cos(x);
        return;
    }
    /* n = nearest integer to x / (pi/2), r = x - n pi/2 in [-pi/4, pi/4]; adding 1.5 * 2^52
       rounds to an integer without a libm call (nearbyint is one without SSE4.1) */
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
    double n = (x * INV_PIO2 + MBD__ROUND_SHIFT) - MBD__ROUND_SHIFT;
#else
    double n = nearbyint(x * INV_PIO2);   /* extended-precision evaluation breaks the trick */
#endif
    double r = ((x - n * PIO2_HI) - n * PIO2_MID) - n * PIO2_LO;
    double z = r * r, hz = 0.5 * z, w = 1.0 - hz;
    double sr = MBD__SIN_POLY(MBD__TRIG_K, r, z), cr = MBD__COS_POLY(MBD__TRIG_K, z, hz, w);
    /* the quadrant picks and signs without a branch: joint angles are random to a branch
       predictor */
    static const double sign_s[4] = { 1.0, 1.0, -1.0, -1.0 }, sign_c[4] = { 1.0, -1.0, -1.0, 1.0 };
    long quad = (long)n & 3;
    double pick[2] = { sr, cr };
    *s = sign_s[quad] * pick[quad & 1];
    *c = sign_c[quad] * pick[(quad & 1) ^ 1];
}

#if defined(__GNUC__) && defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
#define MBD__TRIG_VECTORS 1
typedef double mbd__v4t __attribute__((vector_size(32)));
#define MBD__FOUR(c) { c, c, c, c }
#define MBD__FOUR6(a, b, c, d, e, f) MBD__FOUR(a), MBD__FOUR(b), MBD__FOUR(c), MBD__FOUR(d), \
    MBD__FOUR(e), MBD__FOUR(f)
#define MBD__EXPAND(m, list) m(list)
/* the kernels' coefficients (K(0) to K(11)), then the reduction's constants */
enum { MBD__K_INV_PIO2 = 12, MBD__K_SHIFT, MBD__K_PIO2_HI, MBD__K_PIO2_MID, MBD__K_PIO2_LO };
static const mbd__v4t mbd__trig_coeff4[17] = { MBD__EXPAND(MBD__FOUR6, MBD__SIN_COEFFS),
    MBD__EXPAND(MBD__FOUR6, MBD__COS_COEFFS), MBD__FOUR(INV_PIO2), MBD__FOUR(MBD__ROUND_SHIFT),
    MBD__FOUR(PIO2_HI), MBD__FOUR(PIO2_MID), MBD__FOUR(PIO2_LO) };
#endif

/* sine and cosine of four angles at once, lane by lane the same kernel as mbd__sincos: the
 * joint angles of a model go through it four at a time (kernels.h: mbd__joint_angles) */
MBD__INLINE void mbd__sincos4(const double x[4], double s[4], double c[4])
{
#if defined(MBD__TRIG_VECTORS)
    typedef long long v4i __attribute__((vector_size(32)));
    typedef unsigned long long v4u __attribute__((vector_size(32)));
    mbd__v4t X = { x[0], x[1], x[2], x[3] };
    /* the coefficients through a pointer the compiler cannot see into: each stays a memory
       operand of its multiply-add, where as constants the compiler broadcasts them into
       registers, or hoists them out of a loop and spills them */
    const mbd__v4t *K4 = mbd__trig_coeff4;
    __asm__("" : "+r"(K4));
#define MBD__TRIG_K4(i) K4[i]
    /* one branch for the four: a NaN fails its lane's test, so it goes to libm with the
       others */
    v4i in = (mbd__v4t)((v4i)X & 0x7fffffffffffffffll) < 1e5;
    if ((in[0] & in[1]) & (in[2] & in[3])) {
        mbd__v4t y = X * K4[MBD__K_INV_PIO2] + K4[MBD__K_SHIFT];
        mbd__v4t n = y - K4[MBD__K_SHIFT];
        v4i quad = (v4i)y & 3;   /* n mod 4 sits in the low bits of y */
        mbd__v4t r = ((X - n * K4[MBD__K_PIO2_HI]) - n * K4[MBD__K_PIO2_MID])
                   - n * K4[MBD__K_PIO2_LO];
        mbd__v4t z = r * r, hz = 0.5 * z, w = 1.0 - hz;
        mbd__v4t sr = MBD__SIN_POLY(MBD__TRIG_K4, r, z), cr = MBD__COS_POLY(MBD__TRIG_K4, z, hz, w);
        /* quadrants 1 and 3 swap sine and cosine; the sign bit flips the sine in 2 and 3,
           the cosine in 1 and 2 (bit 1 of the quadrant shifted to the sign bit) */
        v4i swap = -(quad & 1);
        v4i si = ((v4i)sr & ~swap) | ((v4i)cr & swap);
        v4i ci = ((v4i)cr & ~swap) | ((v4i)sr & swap);
        si ^= (v4i)(((v4u)quad & 2) << 62);
        ci ^= (v4i)((((v4u)quad + 1) & 2) << 62);
        mbd__v4t sv = (mbd__v4t)si, cv = (mbd__v4t)ci;
        memcpy(s, &sv, sizeof sv);
        memcpy(c, &cv, sizeof cv);
        return;
    }
#undef MBD__TRIG_K4
#endif
    for (int k = 0; k < 4; k++)
        mbd__sincos(x[k], &s[k], &c[k]);
}

#endif
