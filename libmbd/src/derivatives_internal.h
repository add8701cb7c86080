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
                                 passes read and write four at 0 and at 3) */
    double (*f)[6];           /* body wrench, then the subtree's sum (the joint wrench;
                                 a spare row: four-wide loads of the last F_v) */
    mbd_inertia *Ic;          /* world inertia about the world origin, then composite */
    double (*B)[16];          /* B(v) (derivatives.c: body_B), then composite */
    double (*L)[36];          /* loads' derivative matrices D (row-major 6x6), composite */
    double (*pose)[16];       /* world pose: R0's columns and p0, four wide (AVX2 set) */
    double *S;                /* per DOF, 6 each: the motion subspace in world axes (and
                                 two spare doubles: four-wide loads of the last S_v) */
    /* The entries' operands (derivatives.c). A DOF's column operands are stored in groups
       of four DOFs, component by component (DOF j's component c at group j / 4, slot
       4 c + j % 4), so that one component of four neighbouring DOFs is one four-wide load:
       colq 9 components (chi, psi's angular part), cold 12 (phi, S), colg 12 (G, H); the
       slots past nv stay zero. Its row operands are stored by DOF: rowR 16 each (Ic S,
       (Bc^T S) angular, Lc^T S, a spare), GH 12 each (G, H; and four spare doubles). */
    double *colq, *cold, *colg, *rowR, *GH;
    double *mot;              /* per DOF, 20 each: chi_w, chi_v, psi_w, phi_w, phi_v (four apart) */
    unsigned char *still;     /* per DOF: 2 psi = chi = phi = 0, 1 psi = phi = 0, 0 neither */
    int *rot_first;           /* per DOF: first DOF of its free joint's turns, or -1 */
    int *run_start;           /* per DOF: first DOF of the run j, j+1, ... each the next's
                                 parent that ends at it */
    int *upper_first;         /* per DOF: its nearest ancestor outside its free joint's
                                 turns, or -1 */
    int *lower_last;          /* per DOF: itself, or the last of its free joint's turns */
    int *subtree_last;        /* per DOF: the last DOF of its subtree */
    int dof_path;             /* every DOF's parent is the DOF before it: one path */
    int dof_dfs;              /* every DOF's subtree is the DOFs from it to subtree_last */
    double *scratch;          /* nv doubles (first the subtree sizes, while the workspace
                                 is built) */
    double *Sb;               /* regressor.c: the world S, s_w at 8 j and s_v at 8 j + 4 */
    int has_world_loads;
    int has_free;             /* some joint is free */
};

/* The column operands' components: colq, cold (colg has MBD__DERIV_ND too) */
enum { MBD__DERIV_NQ = 9, MBD__DERIV_ND = 12 };

/* DOF j's slot of component 0 in a column block of nc components (the layout above) */
MBD__INLINE size_t mbd__deriv_column_at(int nc, int j)
{
    return 4 * (size_t)nc * (size_t)(j >> 2) + (size_t)(j & 3);
}

static inline int mbd__deriv_is_zero3(const double x[3])
{
    return x[0] == 0.0 && x[1] == 0.0 && x[2] == 0.0;
}

/* the last DOF of the bodies that carry body i (its own, else its nearest ancestor's with
   any), or -1: the rows carrying i are this one and its dof_parent chain, descending */
static inline int mbd__deriv_carrying_dof(const mbd_model *m, int i)
{
    for (int b = i; b >= 0; b = m->body[b].parent)
        if (m->body[b].nv)
            return m->body[b].vadr + m->body[b].nv - 1;
    return -1;
}

/* The workspace, allocated on first use (NULL and a message when out of memory). */
struct mbd__deriv_ws *mbd__deriv_workspace(const mbd_model *m, mbd_data *d);
/* World-axes forward pass at (q, qd, qdd): X, S, poses (d->R0, d->p0); world S, v, a (with
 * gravity), and with want_psi psi, chi, phi (mot, colq, cold), world inertias Ic (not yet
 * composite), B and body wrenches f (without loads). qd, qdd may be NULL. */
void mbd__deriv_forward(const mbd_model *m, mbd_data *d, struct mbd__deriv_ws *w,
                        const double *q, const double *qd, const double *qdd, int want_psi);

#endif
