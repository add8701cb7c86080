/* derivatives_internal.h - the workspace of the derivative and regressor algorithms
 * (derivatives.c, regressor.c): everything in world axes about the world origin, where
 * sums over a subtree need no transforms. Allocated on the first call that needs it and
 * freed with the mbd_data (data.c). */
#ifndef MBD_DERIVATIVES_INTERNAL_H
#define MBD_DERIVATIVES_INTERNAL_H

#include "internal.h"

struct mbd__deriv_ws {
    /* per body */
    double (*v)[8], (*a)[8];  /* world velocity, acceleration with gravity (8 wide: the AVX2
                                 body wrench reads one double past each 3-vector) */
    double (*f)[6];           /* body wrench, then the subtree's sum (the joint wrench) */
    mbd_inertia *Ic;          /* world inertia about the world origin, then composite */
    double (*B)[12];          /* B11 (row-major 3x3) and beta of B(v) (derivatives.c), composite */
    double (*L)[36];          /* loads' derivative matrices D (row-major 6x6), composite */
    /* per DOF, 6 each: the motion subspace in world axes and psi, chi, phi (derivatives.c) */
    double *S, *psi, *chi, *phi;
    double *G, *H;            /* the columns' force vectors for ancestors (derivatives.c) */
    double *IS, *BS, *LS;     /* Ic S, Bc^T S, Lc^T S for descendants' rows */
    int *dof_body;            /* per DOF: its body */
    int *rot_first;           /* per DOF: first DOF of its free joint's turns, or -1 */
    double *scratch;          /* nv doubles */
    double *R, *P, *Sp, *GH;  /* the same packed for the entries: 12, 24, 8, 16 per DOF */
    double *Sb;               /* regressor.c: the world S, each entry four times (24 per DOF) */
    int has_world_loads;
};

/* The workspace, allocated on first use (NULL and a message when out of memory). */
struct mbd__deriv_ws *mbd__deriv_workspace(const mbd_model *m, mbd_data *d);
/* World-axes forward pass at (q, qd, qdd): X, S, poses; world S, v, a (with gravity), and
 * with want_psi psi, chi, phi, world inertias Ic (not yet composite) and body wrenches f
 * (without loads). qd, qdd may be NULL. */
void mbd__deriv_forward(const mbd_model *m, mbd_data *d, struct mbd__deriv_ws *w,
                        const double *q, const double *qd, const double *qdd, int want_psi);

#endif
