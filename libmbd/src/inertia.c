/* inertia.c - checks on user inertias and the spatial inertia of a body. */
#include <math.h>
#include <stdio.h>

#include "internal.h"

void mbd__sym3_eigenvalues(const double A_in[9], double eig[3])
{
    /* closed form for symmetric 3x3 (trigonometric solution of the characteristic cubic),
       on the matrix scaled to unit size so that tiny or huge inertias neither underflow
       nor overflow in the squares */
    double scale = 0.0, A[9];
    for (int i = 0; i < 9; i++)
        scale = fmax(scale, fabs(A_in[i]));
    if (scale == 0.0) {
        eig[0] = eig[1] = eig[2] = 0.0;
        return;
    }
    for (int i = 0; i < 9; i++)
        A[i] = A_in[i] / scale;
    double p1 = A[1] * A[1] + A[2] * A[2] + A[5] * A[5];
    double q = (A[0] + A[4] + A[8]) / 3.0;
    double d0 = A[0] - q, d1 = A[4] - q, d2 = A[8] - q;
    double p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1;
    double e0, e1, e2;
    if (p2 <= 0.0) {
        e0 = e1 = e2 = q;
    } else {
        double p = sqrt(p2 / 6.0);
        double B[9];
        for (int i = 0; i < 9; i++)
            B[i] = (A[i] - (i % 4 == 0 ? q : 0.0)) / p;
        double r = 0.5 * (B[0] * (B[4] * B[8] - B[5] * B[7]) - B[1] * (B[3] * B[8] - B[5] * B[6])
                          + B[2] * (B[3] * B[7] - B[4] * B[6]));
        r = fmin(1.0, fmax(-1.0, r));
        double phi = acos(r) / 3.0;
        e2 = q + 2.0 * p * cos(phi);
        e0 = q + 2.0 * p * cos(phi + 2.0 * MBD_PI / 3.0);
        e1 = 3.0 * q - e0 - e2;
    }
    /* sort ascending */
    if (e0 > e1) { double t = e0; e0 = e1; e1 = t; }
    if (e1 > e2) { double t = e1; e1 = e2; e2 = t; }
    if (e0 > e1) { double t = e0; e0 = e1; e1 = t; }
    eig[0] = e0 * scale; eig[1] = e1 * scale; eig[2] = e2 * scale;
}

int mbd__check_inertia(const char *body, double mass, const double I[9], int strict,
                       char *warning, size_t warning_size)
{
    warning[0] = '\0';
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
    double tol = 1e-12 * scale;
    if (e[0] < -tol)
        return mbd__fail(MBD_ERR_INERTIA,
                         "body '%s': inertia tensor is indefinite (principal moments %g %g %g)",
                         body, e[0], e[1], e[2]);
    /* legal but unphysical cases: warn, or reject in strict mode */
    const char *what = NULL;
    if (mass == 0.0)
        what = "massless body";
    else if (e[2] <= tol)
        what = "point mass (zero rotational inertia)";
    else if (e[0] + e[1] < e[2] - 1e-9 * scale)
        what = "principal moments violate the triangle inequality";
    if (!what)
        return MBD_OK;
    if (strict)
        return mbd__fail(MBD_ERR_INERTIA, "body '%s': %s (strict mode; principal moments %g %g %g)",
                         body, what, e[0], e[1], e[2]);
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
