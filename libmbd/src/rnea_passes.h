/* rnea_passes.h - recursive Newton-Euler inverse dynamics (RBDA Table 5.1). Gravity enters
 * as an upward acceleration of the world, so each f_i comes out as the true wrench across
 * joint i. The passes are inline functions of a constant prefetch flag, and each of the two
 * files that include this compiles one copy: rnea.c for models that stay in cache,
 * rnea_prefetch.c for big trees, which fetch their parents' rows ahead. Two files, not two
 * copies in one, because GCC's inlining budget is per file: with both copies in one file it
 * stopped inlining the joint steps and the body wrench into either (at -O2, +3 %
 * instructions on the H-drive and a 30-body chain). */
#ifndef MBD_RNEA_PASSES_H
#define MBD_RNEA_PASSES_H

#include "internal.h"

/* RNEA with the parents' rows fetched ahead (rnea_prefetch.c), for rnea.c */
void mbd__rnea_prefetching(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                           const double *qdd, const mbd_load *loads, int nloads, int need_poses,
                           double *tau);

#if defined(MBD__VECTOR_KERNELS)
/* a body's motion from the AVX2 steps into its slot, and its body wrench */
MBD__INLINE void keep_motion4(double *va, double f[6], const mbd_inertia *I, const mbd__v4 mo[4])
{
    /* in this order, so that each store's fourth lane is overwritten by the next 3-vector's
       first (the last one's goes to the slot's spare doubles) */
    mbd__store4(va, mo[0]);
    mbd__store4(va + 3, mo[1]);
    mbd__store4(va + 6, mo[2]);
    mbd__store4(va + 9, mo[3]);
    mbd__body_wrench4(f, I, mo[0], mo[1], mo[2], mo[3]);
}
#endif

/* forward: motion of each body, then f_i = I a_i + v_i x* I v_i; v and a in the model's
   motion slots, where they stay in cache (mbd_data.v and .a are left alone) */
MBD__INLINE void forward_pass(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                              const double *qdd, const double base_acc[6], const int prefetch)
{
    for (int i = 0; i < m->nbody; i++) {
        const int *slot = m->motion_slot[i];
        double *va = d->va[slot[0]];
        const double *pva = slot[1] >= 0 ? d->va[slot[1]] : NULL;
        const int ahead = i + MBD__PREFETCH_AHEAD;   /* its parent's v and a */
        if (prefetch && ahead < m->nbody && m->motion_slot[ahead][1] >= 0)
            MBD__PREFETCH_ROW(d->va[m->motion_slot[ahead][1]], 12 * sizeof(double), 0);
#if defined(MBD__VECTOR_KERNELS)
        /* aligned joints whose placement turns about one axis at most: the step in AVX2
           registers, which the body wrench takes as they are */
        const mbd_body *b = &m->body[i];
        if (b->axis_k >= 0 && b->tree_rotates != MBD__TURN_GENERAL) {
            static const double rest[6] = { 0 };
            mbd__v4 mo[4];
            mbd__aligned_motion4(b, &m->tree_plane[i], q[b->qadr], d->trig + 2 * b->angle,
                                 qd[b->vadr], qdd[b->vadr], pva ? pva : rest,
                                 pva ? pva + 6 : base_acc, &d->X[i], mo);
            keep_motion4(va, d->f[i], &m->inertia[i], mo);
            continue;
        }
        if (__builtin_expect(b->type == MBD_JOINT_FLOATING && !pva && !b->tree_rotates, 0)) {
            mbd__v4 mo[4];
            mbd__floating_root4(b, q + b->qadr, d->trig + 2 * b->angle, qd + b->vadr,
                                qdd + b->vadr, base_acc + 3, &d->X[i], d->S + 6 * b->vadr, mo);
            keep_motion4(va, d->f[i], &m->inertia[i], mo);
            continue;
        }
#endif
        mbd__body_step(m, d, i, q, qd, qdd, pva, pva ? pva + 6 : base_acc, va, va + 6);
        mbd__body_wrench(d->f[i], &m->inertia[i], va, va + 6);
    }
}

/* backward: tau_i = S_i^T f_i, f_parent += X^T f_i */
MBD__INLINE void backward_pass(const mbd_model *m, mbd_data *d, const double *q, double *tau,
                               const int prefetch)
{
    for (int i = m->nbody - 1; i >= 0; i--) {
        const mbd_body *b = &m->body[i];
        const double *f = d->f[i];
        if (prefetch)
            MBD__PREFETCH_PARENT_ROW(m, i - MBD__PREFETCH_AHEAD, d->f, 1);
        mbd__joint_project(b, d->S + 6 * b->vadr, f, tau + b->vadr);
        if (b->parent >= 0)
            mbd__joint_force_to_parent(b, &d->X[i], d->trig + 2 * b->angle, q + b->qadr, f,
                                       d->f[b->parent]);
    }
}

/* the whole of RNEA: forward pass with gravity, body wrenches, backward pass */
MBD__INLINE void rnea_passes(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                             const double *qdd, const mbd_load *loads, int nloads,
                             int need_poses, double *tau, const int prefetch)
{
    const double base_acc[6] = { 0, 0, 0, -m->gravity[0], -m->gravity[1], -m->gravity[2] };
    /* rates that are not given are zeros, so that the inlined steps need no test for NULL */
    if (!qd)
        qd = d->zero_rates;
    if (!qdd)
        qdd = d->zero_rates;
    MBD__ASSUME(qd && qdd);
    mbd__joint_angles(m, d, q);
    forward_pass(m, d, q, qd, qdd, base_acc, prefetch);
    d->q_valid = 1;
    d->poses_valid = 0;
    d->kin_valid = 0;
    if (nloads)
        mbd__subtract_loads(m, d, loads, nloads, need_poses);
    backward_pass(m, d, q, tau, prefetch);
    d->wrench_valid = 1;
}

#endif
