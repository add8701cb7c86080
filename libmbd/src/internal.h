/* internal.h - what the sources share: the layouts (layout.h), the joint model (joint.h),
 * the kernels (kernels.h), and the helpers below. Not installed. */
#ifndef MBD_INTERNAL_H
#define MBD_INTERNAL_H

#include <string.h>

#include "joint.h"
#include "kernels.h"
#include "layout.h"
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
/* ---- the toolkit's storage (frames.c, jacobian.c; toolkit.h has the layouts) ---- */
void mbd__frames_free(struct mbd__frame_set *frames);
struct mbd__toolkit_work *mbd__toolkit_work_create(const mbd_model *m);
void mbd__toolkit_work_free(struct mbd__toolkit_work *w);
/* Frees the derivatives' workspace (derivatives.c; NULL is fine). */
void mbd__deriv_free(struct mbd__deriv_ws *w);
/* Index of the first non-finite entry of x[0..n), or -1. */
int mbd__find_nonfinite(const double *x, int n);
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
/* CRBA (crba.c) for q, or with q NULL for the transforms and subspaces in d: into M
   (nv x nv, dense) or, with M NULL, into the tree-sparse rows of mass_factor.c; book: its
   scalar form */
void mbd__crba(const mbd_model *m, mbd_data *d, const double *q, double *M, int book);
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
/* Checks q (required), qd and qdd (optional) for NULL and NaN/Inf, and free joints'
 * quaternions; the slow path names what is wrong. */
int mbd__check_state_slow(const mbd_model *m, const double *q, const double *qd,
                          const double *qdd, const char *fn);
MBD__INLINE int mbd__check_state(const mbd_model *m, const double *q, const double *qd,
                                 const double *qdd, const char *fn)
{
    if (q && !m->quaternion_count) {
        mbd__finite_acc_t acc = { 0.0 };
        if (qd && qdd && m->nq == m->nv && m->nv >= 4) {
            mbd__finite_acc3(&acc, q, qd, qdd, m->nv);   /* the usual call, in one sweep */
        } else {
            mbd__finite_acc(&acc, q, m->nq);
            if (qd)
                mbd__finite_acc(&acc, qd, m->nv);
            if (qdd)
                mbd__finite_acc(&acc, qdd, m->nv);
        }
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
 * forward dynamics (aba.c, mass_factor.c, mimic.c): the loader's two options */
#define MBD__SINGULAR_URDF                                                                     \
    "; from a URDF: mbd_urdf_options.armature_default or .freeze_massless (mbd --armature "  \
    "VALUE, --freeze-massless)"
#define MBD__SINGULAR_REMEDIES                                                                 \
    "; remedies: joint armature (mbd_body_def.armature) or a fixed joint for a massless "    \
    "leaf link" MBD__SINGULAR_URDF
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
