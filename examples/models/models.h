/*
 * models.h - model builders shared by the tests, benchmarks and examples.
 *
 * Every builder returns a finalised model in *out (free it with mbd_model_free) and a
 * status: MBD_OK, or the negative mbd status of the step that failed (then *out is NULL).
 * The builders are deterministic: random ones use their own small generator seeded by the
 * caller, never rand(), so the same seed gives the same model on every platform.
 */
#ifndef MODELS_H
#define MODELS_H

#include "mbd.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A serial chain of n bodies (n >= 1), each joint 0.3 m from its parent's origin along the
 * parent's x axis, all joints of one type. 1-DOF joint axes cycle z, y, x along the chain;
 * the links are uniform rods 0.3 m long along x (1.5 kg shrinking by 10 % per link, restarting every 20 links). */
int models_chain(int n, mbd_joint_type type, mbd_model **out);

/* A 7-DOF revolute arm with Panda-like link lengths and masses: joint frames placed and
 * rotated like the Franka Panda's (modified DH), full inertia tensors with off-diagonal
 * terms and centres of mass off the joint axes. All values are assumed, not measured. */
int models_arm7(mbd_model **out);

/* A random tree of n bodies (1 <= n): body i's parent is the world for i = 0, a random
 * earlier body otherwise. joint_mask is a nonzero set of (1 << MBD_JOINT_*) bits; each
 * joint's type is drawn from it. With floating_base nonzero body 0 is attached to the world
 * by a floating joint instead. Placements (offset and Tait-Bryan angles), axes (any unit
 * vector), helical pitch, masses, centres of mass and inertias (positive definite, strictly
 * satisfying the triangle inequality, principal axes rotated) are all random. */
int models_random_tree(int n, unsigned seed, int joint_mask, int floating_base,
                       mbd_model **out);

/* A random state for a finalised model (free joints: a random unit quaternion): revolute
 * and helical angles in [-pi, pi],
 * translations in [-1, 1] m, Tait-Bryan theta and phi in [-pi, pi] and psi in (-1.2, 1.2)
 * (away from gimbal lock), rates and accelerations in [-1, 1]. Any of q, qd, qdd may be
 * NULL; *seed advances by the same amount either way. */
void models_random_state(const mbd_model *model, unsigned *seed, double *q, double *qd,
                         double *qdd);

#ifdef __cplusplus
}
#endif

#endif /* MODELS_H */
