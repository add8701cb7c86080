/* trig.h - sine and cosine of one angle together, for the joint transforms.
 * libm's sin and cos cost about 110 instructions each here; joint angles are moderate, so
 * a Cody-Waite reduction by pi/2 and the classic minimax kernels on [-pi/4, pi/4]
 * (coefficients from Sun's fdlibm, accurate to about 1 ulp) do the pair in about 50.
 * Angles beyond 1e5 rad fall back to libm. */
#ifndef MBD_TRIG_H
#define MBD_TRIG_H

#include <float.h>
#include <math.h>
#include <string.h>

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
 * back. */
#define MBD__SIN_KERNEL(r, z) ((r) + (r) * (z) * (-1.66666666666666324348e-01 \
    + (z) * (8.33333333332248946124e-03 + (z) * (-1.98412698298579493134e-04 \
    + (z) * (2.75573137070700676789e-06 + (z) * (-2.50507602534068634195e-08 \
    + (z) * 1.58969099521155010221e-10))))))
#define MBD__COS_TAIL(z) ((z) * (z) * (4.16666666666666019037e-02 \
    + (z) * (-1.38888888888741095749e-03 + (z) * (2.48015872894767294178e-05 \
    + (z) * (-2.75573143513906633035e-07 + (z) * (2.08757232129817482790e-09 \
    + (z) * -1.13596475577881948265e-11))))))
#define MBD__COS_KERNEL(z, hz, w) ((w) + (((1.0 - (w)) - (hz)) + MBD__COS_TAIL(z)))

static inline void mbd__sincos(double x, double *s, double *c)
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
    double sr = MBD__SIN_KERNEL(r, z), cr = MBD__COS_KERNEL(z, hz, w);
    /* the quadrant picks and signs without a branch: joint angles are random to a branch
       predictor */
    static const double sign_s[4] = { 1.0, 1.0, -1.0, -1.0 }, sign_c[4] = { 1.0, -1.0, -1.0, 1.0 };
    long quad = (long)n & 3;
    double pick[2] = { sr, cr };
    *s = sign_s[quad] * pick[quad & 1];
    *c = sign_c[quad] * pick[(quad & 1) ^ 1];
}

/* sine and cosine of three angles at once, lane by lane the same kernel as mbd__sincos;
 * the Tait-Bryan joints need three. */
static inline void mbd__sincos3(const double x[3], double s[3], double c[3])
{
#if defined(__GNUC__) && defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
    typedef double v4d __attribute__((vector_size(32)));
    typedef long long v4i __attribute__((vector_size(32)));
    /* one branch for the three; a NaN fails its test, so it goes to libm with the others */
    if ((fabs(x[0]) < 1e5) & (fabs(x[1]) < 1e5) & (fabs(x[2]) < 1e5)) {
        v4d X = { x[0], x[1], x[2], 0.0 };
        v4d y = X * INV_PIO2 + MBD__ROUND_SHIFT;
        v4d n = y - MBD__ROUND_SHIFT;
        v4i quad = (v4i)y & 3;   /* n mod 4 sits in the low bits of y */
        v4d r = ((X - n * PIO2_HI) - n * PIO2_MID) - n * PIO2_LO;
        v4d z = r * r, hz = 0.5 * z, w = 1.0 - hz;
        v4d sr = MBD__SIN_KERNEL(r, z), cr = MBD__COS_KERNEL(z, hz, w);
        /* quadrants 1 and 3 swap sine and cosine; the sign bit flips the sine in 2 and 3,
           the cosine in 1 and 2 */
        v4i swap = (quad & 1) != 0;
        v4i sign = (v4i)(v4d){ -0.0, -0.0, -0.0, -0.0 };
        v4i si = ((v4i)sr & ~swap) | ((v4i)cr & swap);
        v4i ci = ((v4i)cr & ~swap) | ((v4i)sr & swap);
        si ^= sign & ((quad & 2) != 0);
        ci ^= sign & (((quad + 1) & 2) != 0);
        v4d sv = (v4d)si, cv = (v4d)ci;
        s[0] = sv[0]; s[1] = sv[1]; s[2] = sv[2];
        c[0] = cv[0]; c[1] = cv[1]; c[2] = cv[2];
        return;
    }
#endif
    for (int k = 0; k < 3; k++)
        mbd__sincos(x[k], &s[k], &c[k]);
}

#endif
