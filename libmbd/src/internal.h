/* internal.h - the model and workspace layouts and the helpers the sources share.
 * Not installed: users see only the opaque types of mbd.h. */
#ifndef MBD_INTERNAL_H
#define MBD_INTERNAL_H

#include <string.h>

#include "mbd.h"
#include "spatial.h"

#define MBD_PI 3.14159265358979323846

/* ---- memory and messages (alloc.c, error.c) ---- */
void *mbd__alloc(size_t size);
void *mbd__calloc(size_t count, size_t size);   /* zeroed; NULL on overflow */
void *mbd__realloc(void *ptr, size_t size);
void mbd__free(void *ptr);
char *mbd__strdup(const char *s);
/* Records a message for mbd_last_message() and returns status. */
int mbd__fail(int status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Appends one line to the model's warnings; returns MBD_WARNING (or MBD_ERR_NOMEM). */
int mbd__model_warn(mbd_model *m, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Index of the first non-finite entry of x[0..n), or -1. */
int mbd__find_nonfinite(const double *x, int n);
#if defined(__GNUC__)
typedef double mbd__v4d __attribute__((vector_size(32)));
/* acc += x - x + y - y + z - z over four entries of each: zeros, or NaN where one is not
 * finite (vectors go through pointers: returning them changes the ABI without AVX) */
static inline void mbd__nan3(mbd__v4d *acc, const double *x, const double *y, const double *z)
{
    mbd__v4d a, b, c;
    memcpy(&a, x, sizeof a);
    memcpy(&b, y, sizeof b);
    memcpy(&c, z, sizeof c);
    *acc += (a - a) + (b - b) + (c - c);
}
/* Sums x - x over x[0..n) into acc: +0 for finite entries, NaN otherwise, four lanes at a
 * time; the last four overlap the ones before, which a finiteness test does not mind (inline:
 * state vectors are short and every call checks them). */
static inline void mbd__finite_acc(mbd__v4d *acc, const double *x, int n)
{
    if (n < 4) {
        mbd__v4d t = { n > 0 ? x[0] : 0.0, n > 1 ? x[1] : 0.0, n > 2 ? x[2] : 0.0, 0.0 };
        *acc += t - t;
        return;
    }
    mbd__v4d v;
    for (int i = 0; i + 4 < n; i += 4) {
        memcpy(&v, x + i, sizeof v);
        *acc += v - v;
    }
    memcpy(&v, x + n - 4, sizeof v);
    *acc += v - v;
}
#define MBD__FINITE_SUM(acc) (((acc)[0] + (acc)[1]) + ((acc)[2] + (acc)[3]))
#else
typedef double mbd__v4d;
static inline void mbd__finite_acc(mbd__v4d *acc, const double *x, int n)
{
    for (int i = 0; i < n; i++)
        *acc += x[i] - x[i];
}
#define MBD__FINITE_SUM(acc) (acc)
#endif
/* 1 if x[0..n) are all finite */
static inline int mbd__all_finite(const double *x, int n)
{
    mbd__v4d acc = { 0.0 };
    mbd__finite_acc(&acc, x, n);
    return MBD__FINITE_SUM(acc) == 0.0;
}

/* MBD_OK if the n outputs are finite, else MBD_ERR_NONFINITE: finite but huge inputs can
 * overflow inside an algorithm. */
int mbd__check_result_slow(const char *fn);
static inline int mbd__check_result(const double *x, int n, const char *fn)
{
    return mbd__all_finite(x, n) ? MBD_OK : mbd__check_result_slow(fn);
}
/* Rotation matrix of a (not necessarily normalised, nonzero) quaternion (w, x, y, z). */
void mbd__quaternion_rotation(double R[9], const double quat[4]);
/* Checks that the quaternions of free joints in q are unit (to 1e-6). */
int mbd__check_quaternions(const mbd_model *m, const double *q, const char *fn);
/* ---- one body of the tree and its joint ---- */
/* How a placement rotates: not at all, about one coordinate axis only (one Tait-Bryan angle,
 * as DH tables and most URDF origins have; the rotation then turns one plane) or otherwise. */
enum { MBD__TURN_NONE, MBD__TURN_X, MBD__TURN_Y, MBD__TURN_Z, MBD__TURN_GENERAL };
/* A placement turned about e_j alone (MBD__TURN_X + j) as the AVX2 step applies it to a
 * 3-vector x in four lanes: P x + Q swap(x), swap exchanging lanes j1, j2 (joint.h) */
typedef struct mbd__plane4 {
    double P[4], Q[4];
    int swap[8];                /* the float lanes of the swap, for vpermps */
} mbd__plane4;

/* Only what the recursions read: 88 bytes on x86-64, so that 10,000 bodies stream through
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
    double tree_r[3];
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
    size_t *dof_row;         /* nv + 1: start of each DOF's row of ancestors in mbd_data.Mrow */
    /* RNEA keeps a body's v and a only until its last child has read them: in slots of
       mbd_data.va, reused, so that they stay in cache however big the tree (model.c) */
    int (*motion_slot)[2];   /* per body: its slot, its parent's (-1 for a root) */
    double (*tree_E)[9];     /* per body: the placement's rotation (mbd_body.tree_E) */
    mbd__plane4 *tree_plane; /* per body: the same, when it turns about one axis */
    mbd_inertia *inertia;    /* per body: spatial inertia about the body origin, body axes;
                                apart from mbd_body, so that RNEA's backward pass, which
                                never reads it, streams the bodies without it */
    int nslot;
    /* the coordinates that are joint angles, whose sines and cosines are taken four at a
       time before each recursion (mbd__joint_angles); nangle is a multiple of 4, the list
       padded with repeats of its last */
    int *angle_q;
    int nangle;
    struct mbd__mimic *mimic;   /* mimic couplings (mimic.h), NULL without */
};

/* ---- the per-call workspace ---- */
struct mbd_data {
    const mbd_model *model;
    mbd_xform *X;            /* parent body frame -> body frame, from the last q */
    double *S;               /* motion subspaces, 6 per DOF: body i's at S + 6 vadr */
    double (*v)[6], (*a)[6]; /* body velocities and accelerations, body axes (RNEA uses va) */
    double (*f)[6];          /* wrench transmitted by each joint, body axes about body origin */
    double (*va)[16];        /* RNEA's v and a (0-5, 6-11), in the model's motion slots;
                                the AVX2 step's four-wide stores reach 12 */
    double *zero_rates;      /* nv zeros: RNEA's qd or qdd when the caller gives none */
    double *trig;            /* the last q's joint angles: angle j's sine at 2 j, its cosine
                                at 2 j + 1 (mbd__joint_angles), where the joint steps read
                                them from 2 mbd_body.angle */
    mbd_inertia *Ic;         /* composite inertias (CRBA) */
    double *F;               /* CRBA scratch: 6 x max_joint_nv */
    double *Sw;              /* CRBA: motion subspaces in world axes, 6 per DOF */
    double (*arm)[3];        /* CRBA: each body origin from its parent's, world axes */
    double (*R0)[9], (*p0)[3];   /* world poses, computed on demand from X */
    int poses_valid;         /* R0, p0 match X */
    int q_valid;             /* X holds a configuration */
    int kin_valid;           /* v and a are true velocities/accelerations (mbd_kinematics) */
    int wrench_valid;        /* f holds joint wrenches (mbd_inverse_dynamics) */
    /* forward dynamics (aba.c, mass_factor.c) */
    double (*IA)[27];        /* articulated inertias, blocks A, B, C (aba.c) */
    double *U, *Dinv, *u;    /* U = IA S (6 per DOF), D^-1 (k x k at 6 vadr), u (per DOF) */
    double *Mrow;            /* tree-sparse M below the diagonal, then L (dof_row[nv]) */
    double *Mdiag, *Mdiag0;  /* M's diagonal, then D; M's diagonal kept for the pivot test */
    double *fd_h;            /* h - J^T F for the CRBA path */
    int factor_valid;        /* Mrow, Mdiag hold a factorisation */
    struct mbd__mimic_work *mimic;   /* the reduced-coordinate layer's buffers (mimic.h) */
};

/* ---- shared steps of the algorithms ---- */
#include "joint.h"

/* In a big tree a body's parent may be anywhere earlier in the arrays, and its rows have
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
/* every cache line of the row of row_bytes at p (points 64 bytes apart from its first byte,
 * and its last byte); for_write must be a constant, hence macros */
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
            MBD__PREFETCH_ROW((rows)[(m)->body[j_].parent], sizeof (rows)[0], for_write);       \
    } while (0)

/* Checks loads (count, bodies, axes flags, finiteness); *need_poses is set when any load
 * is given in world axes. */
int mbd__check_loads(const mbd_model *m, const mbd_load *loads, int n, int *need_poses,
                     const char *fn);
/* One load as a wrench on its body, body axes, about the body origin (world poses valid). */
void mbd__load_wrench(const mbd_data *d, const mbd_load *L, double w[6]);
/* f_i -= each load's wrench on body i (d->f holds the bodies' own wrenches). */
void mbd__subtract_loads(const mbd_model *m, mbd_data *d, const mbd_load *loads, int nloads,
                         int need_poses);
/* Composite inertias Ic (body axes) from the transforms X, leaves to root (crba.c). */
void mbd__composite_inertias(const mbd_model *m, mbd_data *d);
/* Validates model and data pairing; returns MBD_OK or an error with its message. */
int mbd__check_call_slow(const mbd_model *m, const mbd_data *d, const char *fn);
static inline int mbd__check_call(const mbd_model *m, const mbd_data *d, const char *fn)
{
    if (m && d && m->finalized && d->model == m)
        return MBD_OK;
    return mbd__check_call_slow(m, d, fn);
}
/* Checks a state vector: non-NULL when required, finite. */
int mbd__check_vector(const double *x, int n, int required, const char *what, const char *fn);
/* Forward recursion: X, S (where it depends on q), v and a for every body (qd, qdd may be
 * NULL); base_acc is the acceleration of the world, [0; linear] ([0; -g] for RNEA's gravity
 * trick). */
void mbd__forward_pass(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                       const double *qdd, const double base_acc[6]);
/* The sines and cosines of the joint angles in q into d->trig, four at a time, so that no
 * recursion takes one angle's alone; the joint steps read them there (from 2 angle). Every
 * caller of a joint step or transform calls this first for the same q. */
MBD__INLINE void mbd__joint_angles(const mbd_model *m, mbd_data *d, const double *q)
{
    const int *idx = m->angle_q;
    double *t = d->trig;
    for (int j = 0; j < m->nangle; j += 4, idx += 4, t += 8) {
        double x[4] = { q[idx[0]], q[idx[1]], q[idx[2]], q[idx[3]] }, s[4], c[4];
        mbd__sincos4(x, s, c);
#if defined(__GNUC__) && defined(MBD__HAVE_SHUFFLE)
        mbd__v4d sv, cv;
        memcpy(&sv, s, sizeof sv);
        memcpy(&cv, c, sizeof cv);
        mbd__v4d ev = __builtin_shufflevector(sv, cv, 0, 4, 2, 6);   /* s0 c0 s2 c2 */
        mbd__v4d od = __builtin_shufflevector(sv, cv, 1, 5, 3, 7);
        mbd__v4d lo = __builtin_shufflevector(ev, od, 0, 1, 4, 5);   /* s0 c0 s1 c1 */
        mbd__v4d hi = __builtin_shufflevector(ev, od, 2, 3, 6, 7);
        memcpy(t, &lo, sizeof lo);
        memcpy(t + 4, &hi, sizeof hi);
#else
        for (int k = 0; k < 4; k++) {
            t[2 * k] = s[k];
            t[2 * k + 1] = c[k];
        }
#endif
    }
}

/* One step of the forward recursion for body i: X, S, and its motion v, a from the
 * parent's, vp and ap (vp NULL for a root, with ap = [0; the world's acceleration]); d->trig
 * holds q's angles (mbd__joint_angles). */
MBD__INLINE void mbd__body_step(const mbd_model *m, mbd_data *d, int i, const double *q,
                                const double *qd, const double *qdd, const double *vp,
                                const double ap[6], double v[6], double a[6])
{
    static const double rest[6] = { 0 };
    const mbd_body *b = &m->body[i];
    const mbd_xform *X = &d->X[i];
    const double *sc = d->trig + 2 * b->angle;
    if (b->axis_k >= 0) {
        mbd__aligned_motion(b, q[b->qadr], sc, qd ? qd[b->vadr] : 0.0,
                            qdd ? qdd[b->vadr] : 0.0, vp ? vp : rest, ap, &d->X[i], v, a);
        return;
    }
    double vJ[6], aJ[6], t[6];
    mbd__joint_calc(b, q + b->qadr, sc, qd ? qd + b->vadr : NULL, qdd ? qdd + b->vadr : NULL,
                    &d->X[i], d->S + 6 * b->vadr, vJ, aJ);
    if (!vp) {
        /* the world does not turn: v_i = vJ, a_i = X a_world + aJ = [0; E a_world] + aJ */
        mbd__mat3_vec(t, X->E, ap + 3);
        for (int k = 0; k < 3; k++) {
            v[k] = vJ[k];
            v[3 + k] = vJ[3 + k];
            a[k] = aJ[k];
            a[3 + k] = t[k] + aJ[3 + k];
        }
        return;
    }
    /* v_i = X v_parent + vJ; a_i = X a_parent + aJ + v_i x vJ */
    double vi[6], ai[6];
    mbd__xform_motion(vi, X, vp);
    for (int k = 0; k < 6; k++)
        vi[k] += vJ[k];
    mbd__xform_motion(ai, X, ap);
    mbd__cross_motion(t, vi, vJ);
    for (int k = 0; k < 6; k++) {
        v[k] = vi[k];
        a[k] = ai[k] + t[k] + aJ[k];
    }
}

/* The step with the parent's motion from the workspace (its parent done): the true v_i, a_i
 * when the world accelerates with base_acc = [0; linear]. */
MBD__INLINE void mbd__body_motion(const mbd_model *m, mbd_data *d, int i, const double *q,
                                    const double *qd, const double *qdd,
                                    const double base_acc[6])
{
    int p = m->body[i].parent;
    mbd__body_step(m, d, i, q, qd, qdd, p < 0 ? NULL : d->v[p], p < 0 ? base_acc : d->a[p],
                   d->v[i], d->a[i]);
}

/* Checks q (required), qd and qdd (optional) for NULL and NaN/Inf, and free joints'
 * quaternions; the slow path names what is wrong. */
int mbd__check_state_slow(const mbd_model *m, const double *q, const double *qd,
                          const double *qdd, const char *fn);
static inline int mbd__check_state(const mbd_model *m, const double *q, const double *qd,
                                   const double *qdd, const char *fn)
{
#if defined(__GNUC__)
    if (q && qd && qdd && m->nq == m->nv) {
        /* the usual call (nq == nv: no free joints, no quaternions): the three vectors in one
           sweep, as mbd__finite_acc does for one */
        mbd__v4d acc = { 0.0 };
        double sum = 0.0;
        int n = m->nv;
        if (n >= 4) {
            for (int i = 0; i + 4 < n; i += 4)
                mbd__nan3(&acc, q + i, qd + i, qdd + i);
            mbd__nan3(&acc, q + n - 4, qd + n - 4, qdd + n - 4);   /* overlapping */
        } else {
            for (int i = 0; i < n; i++)
                sum += (q[i] - q[i]) + (qd[i] - qd[i]) + (qdd[i] - qdd[i]);
        }
        if (sum + MBD__FINITE_SUM(acc) == 0.0)
            return MBD_OK;
    } else
#endif
    if (q && !m->quaternion_count) {
        mbd__v4d acc = { 0.0 };
        mbd__finite_acc(&acc, q, m->nq);
        if (qd)
            mbd__finite_acc(&acc, qd, m->nv);
        if (qdd)
            mbd__finite_acc(&acc, qdd, m->nv);
        if (MBD__FINITE_SUM(acc) == 0.0)
            return MBD_OK;
    }
    return mbd__check_state_slow(m, q, qd, qdd, fn);
}
/* Joint transforms for q, and zero-velocity terms; marks poses stale. */
void mbd__update_transforms(const mbd_model *m, mbd_data *d, const double *q);
/* World poses R0, p0 from X (if stale). */
void mbd__update_poses(const mbd_model *m, mbd_data *d);
/* Checks a body index. */
int mbd__check_body(const mbd_model *m, int body, const char *fn);
/* What a user can do about a DOF without inertia, appended to the singular messages of
 * forward dynamics (aba.c, mass_factor.c) */
#define MBD__SINGULAR_REMEDIES                                                                 \
    "; remedies: joint armature (mbd_body_def.armature, mbd --armature VALUE) or frozen "     \
    "joints of massless leaf links (mbd_urdf_options.freeze_massless, mbd --freeze-massless)"
/* Inertia checks for add_body (inertia.c, docs/conventions.md): MBD_OK, MBD_WARNING with
 * text in warning, or an error. length is the model's length scale; repaired receives the
 * tensor to use: I, or its nearest PSD tensor when I is indefinite beyond the tolerance
 * (non-strict mode; a warning says so). */
int mbd__check_inertia(const char *body, double mass, const double I[9], double length,
                       int strict, double repaired[9], char *warning, size_t warning_size);
/* The tolerance of the PSD test: max(1e-12 max|I_ij|, (1e-5 length)^2 mass, 1e-18 kg m^2). */
double mbd__inertia_tolerance(double mass, double length, const double I[9]);
/* How far a body's mass reaches from its origin: |com| plus the largest radius of gyration. */
double mbd__body_extent(double mass, const double com[3], const double I[9]);
/* The nearest positive semi-definite tensor: negative principal moments clipped to zero. */
void mbd__nearest_psd3(const double I[9], double out[9]);
/* Spatial inertia about the body origin from mass, centre of mass and inertia about it. */
void mbd__spatial_inertia(mbd_inertia *out, double mass, const double com[3], const double Ic[9]);
/* 3x3 symmetric eigenvalues, ascending. */
void mbd__sym3_eigenvalues(const double A[9], double eig[3]);

#endif
