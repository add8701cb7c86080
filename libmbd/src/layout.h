/* layout.h - the model and the workspace: what each algorithm reads and writes. Not
 * installed: users see only the opaque types of mbd.h. */
#ifndef MBD_LAYOUT_H
#define MBD_LAYOUT_H

#include "kernels.h"
#include "mbd.h"
#include "spatial.h"

/* ---- one body of the tree and its joint ---- */
/* How a placement rotates: not at all, about one coordinate axis only (one Tait-Bryan angle,
 * as DH tables and most URDF origins have; the rotation then turns one plane) or otherwise. */
enum { MBD__TURN_NONE, MBD__TURN_X, MBD__TURN_Y, MBD__TURN_Z, MBD__TURN_GENERAL };
/* Only what the recursions read: 96 bytes on x86-64, so that 10,000 bodies stream through
 * the caches in as few lines as they can; the names live in the model's def, the inertias
 * in mbd_model.inertia. */
typedef struct mbd_body {
    int parent;                 /* index of the parent body, MBD_WORLD for a root */
    int qadr, vadr;             /* first coordinate in q, first DOF in qd */
    unsigned char type;         /* mbd_joint_type */
    unsigned char nq, nv;       /* coordinates and DOFs of the joint */
    signed char axis_k;         /* revolute/prismatic along +-e_k: k in 0..2 (joint.h's fast path), else -1 */
    unsigned char tree_rotates; /* the placement's rotation: MBD__TURN_NONE (0), _X/_Y/_Z, _GENERAL */
    unsigned char turns;        /* 1-DOF joints: S = [turns a; lead a]; 1 revolute and helical */
    int angle;                  /* its first joint angle's number in mbd__joint_angles' list */
    /* the fixed placement, parent body frame -> joint frame: its rotation (row-major, in the
       model's tree_E, set at finalize; the rotating steps read it, and the ones that copy it
       whole, but the revolute ones need nothing of it when it does not turn: most
       placements, and the bodies stream through the caches without it) and its origin */
    const double *tree_E;
    double tree_r[4];           /* lane 3 zero: one four-wide load */
    double axis[3];             /* unit axis a in joint frame (+-e_k on the fast path) */
    double lead;                /* advance along a per radian (helical: the pitch), 1 prismatic, 0 revolute */
} mbd_body;

struct mbd_model {
    int finalized, strict;
    int nbody, capacity;
    int nq, nv, max_joint_nv;
    double gravity[3];
    mbd_body *body;
    mbd_body_def *def;       /* each body as the user defined it; owns the names */
    int *name_slot;          /* hash table of body indices by name, -1 empty */
    size_t name_cap;         /* its size, a power of two */
    char **dof_name;         /* nv names, built by finalize */
    char **q_name;           /* nq names */
    int quaternion_count;    /* free joints, whose quaternions the state checks test */
    double length_scale;     /* largest joint offset or body extent so far (inertia checks) */
    char *warnings;          /* newline-separated */
    size_t warnings_len;
    int warning_count;
    /* forward dynamics (aba.c, mass_factor.c) */
    int *dof_parent;         /* nv: the DOF before each DOF on its path to the root, or -1 */
    double *armature;        /* nv: each DOF's armature, or NULL when every one is zero */
    size_t *dof_row;         /* nv + 1: start of each DOF's row of ancestors in mbd_data.Mrow */
    /* RNEA keeps a body's v and a only until its last child has read them: in slots of
       mbd_data.va, reused, so that they stay in cache however big the tree (model.c) */
    int (*motion_slot)[2];   /* per body: its slot, its parent's (-1 for a root) */
    double (*tree_E)[9];     /* per body: the placement's rotation (mbd_body.tree_E) */
    mbd__rot4 *tree_rot4;    /* per body: the same for the vector kernels */
    mbd_inertia *inertia;    /* per body: spatial inertia about the body origin, body axes;
                                apart from mbd_body, so that RNEA's backward pass, which
                                never reads it, streams the bodies without it */
    mbd__inertia4 *inertia4; /* per body: the same for the vector kernels */
    int kernels;             /* the kernel set the algorithms run (kernels.h) */
    int nslot;
    /* the coordinates that are joint angles, whose sines and cosines are taken four at a
       time before each recursion (mbd__joint_angles); nangle is a multiple of 4, the list
       padded with repeats of its last */
    int *angle_q;
    int nangle;
    struct mbd__frame_set *frames;   /* named frames on bodies (frames.c), NULL if none */
    struct mbd__mimic *mimic;   /* mimic couplings (mimic.h), NULL without */
};

/* ---- the per-call workspace ---- */
/* CRBA's record of a body, padded for four-wide loads: its composite inertia (body axes),
 * the rotation from world to body axes by rows, and its origin from its parent's origin in
 * world axes (lane 3 zero) */
typedef struct mbd__crba_body {
    mbd__inertia4 Ic;
    double E0[3][4];
    double arm[4];
} mbd__crba_body;

struct mbd_data {
    const mbd_model *model;
    mbd_xform *X;            /* parent body frame -> body frame, from the last q */
    double *S;               /* motion subspaces, 6 per DOF: body i's at S + 6 vadr */
    double (*v)[6], (*a)[6]; /* body velocities and accelerations, body axes (RNEA uses va) */
    double (*f)[6];          /* wrench transmitted by each joint, body axes about body origin */
    double (*va)[16];        /* RNEA's v and a (0-5, 6-11), in the model's motion slots;
                                12-15 take the last four-wide store's spare lane */
    double *zero_rates;      /* nv zeros: RNEA's qd or qdd when the caller gives none */
    double *trig;            /* the last q's joint angles: angle j's sine at 2 j, its cosine
                                at 2 j + 1 (mbd__joint_angles), where the joint steps read
                                them from 2 mbd_body.angle */
    mbd_inertia *Ic;         /* composite inertias (the sparse constraint solver, book_crba) */
    double *F;               /* its scratch: 6 x max_joint_nv */
    mbd__crba_body *crba;    /* CRBA's per-body records (crba.c) */
    double (*Sw)[8];         /* CRBA: motion subspaces in world axes, per DOF [w, 0, v, 0] */
    double (*Fw)[8];         /* CRBA: F = Ic S in world axes, max_joint_nv of them */
    double (*R0)[9], (*p0)[3];   /* world poses, computed on demand from X */
    int poses_valid;         /* R0, p0 match X */
    int q_valid;             /* X holds a configuration */
    int kin_valid;           /* v and a are true velocities/accelerations (mbd_kinematics) */
    int wrench_valid;        /* f holds joint wrenches (mbd_inverse_dynamics) */
    /* forward dynamics (aba.c, mass_factor.c) */
    mbd__abi *IA;            /* articulated inertias (aba.c, articulated.h) */
    unsigned char *root_by_IA;   /* per body: ABA solved this six-DOF root through IA's
                                    factor (aba.c: factor_root) */
    double *U, *Dinv, *u;    /* U = IA S (6 per DOF); D^-1 of an aligned joint, else D's
                                Cholesky factor (k x k at 6 vadr); u (per DOF) */
    double *Mrow;            /* tree-sparse M below the diagonal, then L (dof_row[nv]) */
    double *Mdiag, *Mdiag0;  /* M's diagonal, then D; M's diagonal kept for the pivot test */
    double *fd_h;            /* h - J^T F for the CRBA path */
    int factor_valid;        /* Mrow, Mdiag hold a factorisation */
    struct mbd__toolkit_work *toolkit;   /* Jacobians' work arrays (jacobian.c) */
    struct mbd__deriv_ws *deriv;  /* derivatives and regressor (derivatives.c): allocated on
                                     their first call */
    struct mbd__mimic_work *mimic;   /* the reduced-coordinate layer's buffers (mimic.h) */
};

#endif
