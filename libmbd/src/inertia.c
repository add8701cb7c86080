/* inertia.c - checks on user inertias, the repair of indefinite ones, and the spatial
 * inertia of a body. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"

/* the PSD test's tolerance (mbd__inertia_tolerance): a relative one for the rounding of the
 * tensor's entries, the moment of the body's mass at this fraction of the model's length
 * scale, and an absolute floor in kg m^2 (1 mg at 1 micrometre) */
#define MBD__INERTIA_ROUNDING 1e-12
#define MBD__INERTIA_SHIFT 1e-5
#define MBD__INERTIA_FLOOR 1e-18

/* Jacobi rotations to the eigenbasis of a symmetric 3x3 matrix: A = V diag(e) V^T, V's
 * columns the eigenvectors (not sorted). Converges quadratically; a few sweeps reach the
 * rounding level. */
static void sym3_eigen(const double A_in[9], double e[3], double V[9])
{
    double A[9];
    memcpy(A, A_in, sizeof A);
    for (int i = 0; i < 9; i++)
        V[i] = i % 4 == 0 ? 1.0 : 0.0;
    for (int sweep = 0; sweep < 50; sweep++) {
        double off = fabs(A[1]) + fabs(A[2]) + fabs(A[5]);
        double diag = fabs(A[0]) + fabs(A[4]) + fabs(A[8]);
        if (off == 0.0 || off <= 1e-300 || off < 1e-18 * diag)
            break;
        for (int p = 0; p < 2; p++)
            for (int q = p + 1; q < 3; q++) {
                double apq = A[3 * p + q];
                if (apq == 0.0)
                    continue;
                double theta = (A[3 * q + q] - A[3 * p + p]) / (2.0 * apq);
                double t = (theta >= 0.0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
                /* A = J^T A J with J the rotation in the (p, q) plane */
                for (int k = 0; k < 3; k++) {
                    double akp = A[3 * k + p], akq = A[3 * k + q];
                    A[3 * k + p] = c * akp - s * akq;
                    A[3 * k + q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; k++) {
                    double apk = A[3 * p + k], aqk = A[3 * q + k];
                    A[3 * p + k] = c * apk - s * aqk;
                    A[3 * q + k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; k++) {
                    double vkp = V[3 * k + p], vkq = V[3 * k + q];
                    V[3 * k + p] = c * vkp - s * vkq;
                    V[3 * k + q] = s * vkp + c * vkq;
                }
            }
    }
    e[0] = A[0];
    e[1] = A[4];
    e[2] = A[8];
}


void mbd__sym3_eigenvalues(const double A_in[9], double eig[3])
{
    /* Jacobi, on the matrix scaled to unit size so that tiny or huge inertias neither
       underflow nor overflow in the squares; accurate to rounding relative to the largest
       entry, also for repeated moments (where the cubic's closed form loses half the digits) */
    double scale = 0.0, A[9], V[9];
    for (int i = 0; i < 9; i++)
        scale = fmax(scale, fabs(A_in[i]));
    if (scale == 0.0) {
        eig[0] = eig[1] = eig[2] = 0.0;
        return;
    }
    for (int i = 0; i < 9; i++)
        A[i] = A_in[i] / scale;
    double e0, e1, e2, e[3];
    sym3_eigen(A, e, V);
    e0 = e[0], e1 = e[1], e2 = e[2];
    /* sort ascending */
    if (e0 > e1) { double t = e0; e0 = e1; e1 = t; }
    if (e1 > e2) { double t = e1; e1 = e2; e2 = t; }
    if (e0 > e1) { double t = e0; e0 = e1; e1 = t; }
    eig[0] = e0 * scale; eig[1] = e1 * scale; eig[2] = e2 * scale;
}

/* ---- the tolerance of the PSD test and the repair (docs/urdf.md, "Inertias") ---- */

double mbd__body_extent(double mass, const double com[3], const double I[9])
{
    /* how far the body's mass reaches from its origin: the centre of mass, plus the radius of
       gyration about the principal axis of the largest moment */
    double e[3], r = sqrt(mbd__dot3(com, com));
    mbd__sym3_eigenvalues(I, e);
    if (mass > 0.0 && e[2] > 0.0)
        r += sqrt(e[2] / mass);
    return r;
}

double mbd__inertia_tolerance(double mass, double length, const double I[9])
{
    double scale = 0.0;
    for (int i = 0; i < 9; i++)
        scale = fmax(scale, fabs(I[i]));
    /* rounding of the tensor's own entries; the moment of the body's mass at 1e-5 of the
       model's length scale; and an absolute floor (1 mg at 1 micrometre) */
    double shift = MBD__INERTIA_SHIFT * fmin(length, 1e100);   /* no overflow to inf */
    return fmax(MBD__INERTIA_ROUNDING * scale,
                fmax(mass * shift * shift,
                     MBD__INERTIA_FLOOR));
}

void mbd__nearest_psd3(const double I[9], double out[9])
{
    /* the nearest PSD matrix in the Frobenius norm: the negative eigenvalues set to zero */
    double e[3], V[9], A[9], scale = 0.0;
    for (int i = 0; i < 9; i++)
        scale = fmax(scale, fabs(I[i]));
    if (scale == 0.0) {
        memset(out, 0, 9 * sizeof(double));
        return;
    }
    for (int i = 0; i < 9; i++)
        A[i] = I[i] / scale;
    sym3_eigen(A, e, V);
    for (int k = 0; k < 3; k++)
        e[k] = fmax(e[k], 0.0) * scale;
    for (int i = 0; i < 3; i++)
        for (int j = i; j < 3; j++) {
            double x = 0.0;
            for (int k = 0; k < 3; k++)
                x += V[3 * i + k] * e[k] * V[3 * j + k];
            out[3 * i + j] = out[3 * j + i] = x;
        }
}

int mbd__check_inertia(const char *body, double mass, const double I[9], double length,
                       int strict, double repaired[9], char *warning, size_t warning_size)
{
    warning[0] = '\0';
    memcpy(repaired, I, 9 * sizeof(double));
    if (mass < 0.0)
        return mbd__fail(MBD_ERR_INERTIA, "body '%s': negative mass %g", body, mass);
    double scale = 0.0;
    for (int i = 0; i < 9; i++)
        scale = fmax(scale, fabs(I[i]));
    double asym = fmax(fabs(I[1] - I[3]), fmax(fabs(I[2] - I[6]), fabs(I[5] - I[7])));
    if (asym > 1e-10 * scale)
        return mbd__fail(MBD_ERR_INERTIA, "body '%s': inertia tensor is not symmetric (%g)",
                         body, asym);
    double e[3];
    mbd__sym3_eigenvalues(I, e);
    double tol = mbd__inertia_tolerance(mass, length, I);
    size_t used = 0;
    if (e[0] < -tol) {
        if (strict)
            return mbd__fail(MBD_ERR_INERTIA,
                             "body '%s': inertia tensor is indefinite (principal moments %g %g "
                             "%g; tolerance %g kg m^2; strict mode)", body, e[0], e[1], e[2], tol);
        /* the repaired tensor's principal moments are the clipped ones (to rounding) */
        double r[3] = { fmax(e[0], 0.0), fmax(e[1], 0.0), fmax(e[2], 0.0) };
        mbd__nearest_psd3(I, repaired);
        int n = snprintf(warning, warning_size,
                         "body '%s': inertia tensor is indefinite beyond the tolerance %g kg m^2 "
                         "(principal moments %g %g %g): repaired to the nearest positive "
                         "semi-definite tensor, principal moments %g %g %g (negative ones "
                         "raised by up to %g)", body, tol, e[0], e[1], e[2],
                         fmax(r[0], 0.0), fmax(r[1], 0.0), fmax(r[2], 0.0), -e[0]);
        used = n < 0 ? 0 : (size_t)n < warning_size ? (size_t)n : warning_size - 1;
        memcpy(e, r, sizeof e);
        scale = 0.0;
        for (int i = 0; i < 9; i++)
            scale = fmax(scale, fabs(repaired[i]));
    }
    /* legal but unphysical cases: warn, or reject in strict mode */
    const char *what = NULL;
    if (mass == 0.0)
        what = "massless body";
    else if (e[2] <= tol)
        what = "point mass (zero rotational inertia)";
    else if (e[0] + e[1] < e[2] - 1e-9 * scale)
        what = "principal moments violate the triangle inequality";
    if (!what && !used)
        return MBD_OK;
    if (what && strict)
        return mbd__fail(MBD_ERR_INERTIA, "body '%s': %s (strict mode; principal moments %g %g %g)",
                         body, what, e[0], e[1], e[2]);
    if (what && used)
        snprintf(warning + used, warning_size - used, "; then: %s", what);
    else if (what)
        snprintf(warning, warning_size, "body '%s': %s (principal moments %g %g %g)", body, what,
                 e[0], e[1], e[2]);
    return mbd__fail(MBD_WARNING, "%s", warning);
}

void mbd__spatial_inertia(mbd_inertia *out, double mass, const double com[3], const double Ic[9])
{
    /* parallel-axis shift from the centre of mass to the body origin; the tensor is made
       exactly symmetric (the check allows 1e-10) since the kernels read one triangle */
    double cc = mbd__dot3(com, com);
    out->m = mass;
    for (int i = 0; i < 3; i++) {
        out->h[i] = mass * com[i];
        for (int j = 0; j < 3; j++)
            out->I[3 * i + j] = 0.5 * (Ic[3 * i + j] + Ic[3 * j + i])
                              + mass * ((i == j ? cc : 0.0) - com[i] * com[j]);
    }
}
