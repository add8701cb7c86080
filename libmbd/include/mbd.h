/*
 * mbd.h - the public interface of libmbd, a recursive multibody dynamics engine.
 *
 * Workflow: create a model, add bodies (each with its parent, joint, joint placement and
 * inertia), finalise it, create one workspace (mbd_data) per thread, then call the
 * algorithms. The model is read-only after mbd_model_finalize; algorithm calls never
 * allocate and write only into the workspace and the caller's output arrays.
 *
 * Conventions (docs/conventions.md): SI units; z up, gravity (0, 0, -9.81) by default;
 * Tait-Bryan angles (theta, psi, phi) are intrinsic x-y'-z'' rotations, the active rotation
 * of a frame in its parent being R = Rx(theta) Ry(psi) Rz(phi); matrices are row-major;
 * spatial vectors are [angular; linear]; a wrench is [torque; force]. "Eq N" and "the
 * paper" in these headers are the equations of the paper libmbd started from, restated
 * under the same numbers in docs/paper.md.
 *
 * Status codes: zero is success, positive is a warning (the call did its work), negative an
 * error (the call changed nothing the caller can see, except output arrays). The library
 * never prints or aborts; the message of the last failure or warning in the calling
 * thread is mbd_last_message().
 */
#ifndef MBD_H
#define MBD_H

#include <stddef.h>

/* MBD_API marks the functions libmbd.so exports; everything else in the library is hidden. */
#if defined(__GNUC__) && !defined(MBD_STATIC_ONLY)
#define MBD_API __attribute__((visibility("default")))
#else
#define MBD_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---- status codes ------------------------------------------------------------------- */

enum mbd_status {
    MBD_OK = 0,
    MBD_WARNING = 1,           /* done, with a warning (legal but suspicious input) */
    MBD_ERR_NULL = -1,         /* a required pointer argument is NULL */
    MBD_ERR_ARGUMENT = -2,     /* an argument is out of range (index, axis, flag) */
    MBD_ERR_INERTIA = -3,      /* negative mass, non-symmetric or indefinite inertia */
    MBD_ERR_NONFINITE = -4,    /* NaN or Inf in an input, or a result that overflowed */
    MBD_ERR_NOMEM = -5,        /* an allocation failed */
    MBD_ERR_SINGULAR = -6,     /* a singular configuration (e.g. Tait-Bryan gimbal lock) */
    MBD_ERR_MISUSE = -7,       /* call out of order: model not finalised, data of another model */
    MBD_ERR_PARSE = -8,        /* malformed or inconsistent model file */
    MBD_ERR_IO = -9            /* a file could not be read or written */
};

/* Short constant name of a status code, e.g. "MBD_ERR_INERTIA". */
MBD_API const char *mbd_status_name(int status);

/* Message of the most recent failure or warning of a libmbd call in this thread ("" if none). */
MBD_API const char *mbd_last_message(void);

/* ---- memory -------------------------------------------------------------------------- */

/* All allocation in libmbd goes through these; NULL restores malloc/realloc/free.
 * Set it before creating any object; objects must be freed by the allocator that made them.
 * One exception: the sparse constraint solver's CHOLMOD factorisations allocate through
 * SuiteSparse's own allocator (SuiteSparse_config), which is process-wide. */
typedef struct mbd_allocator {
    void *(*alloc)(size_t size, void *ctx);
    void *(*realloc)(void *ptr, size_t size, void *ctx);
    void (*free)(void *ptr, void *ctx);
    void *ctx;
} mbd_allocator;
MBD_API void mbd_set_allocator(const mbd_allocator *allocator);

/* ---- rotations (the paper's Tait-Bryan convention and URDF's rpy) --------------------- */

/* R = Rx(theta) Ry(psi) Rz(phi): the active rotation of a frame turned by theta about its
 * e1, then psi about the new e2, then phi about the newest e3 (the paper's A^10 is R^T). */
MBD_API void mbd_rotation_from_tait_bryan(double R[9], const double tb[3]);
/* Angles (theta, psi, phi) of a rotation matrix; psi in [-pi/2, pi/2]. At gimbal lock
 * (cos psi < 1e-12) phi is set to 0 and theta carries the whole remaining angle. Returns
 * MBD_ERR_ARGUMENT if R is not a rotation (to 1e-9). */
MBD_API int mbd_tait_bryan_from_rotation(double tb[3], const double R[9]);
/* URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll). */
MBD_API void mbd_rotation_from_rpy(double R[9], const double rpy[3]);
/* Unit quaternion (w, x, y, z) <-> rotation matrix (active, row-major). The quaternion
 * is normalised first; MBD_ERR_ARGUMENT for a zero quaternion or a non-rotation. */
MBD_API int mbd_rotation_from_quaternion(double R[9], const double quat[4]);
MBD_API int mbd_quaternion_from_rotation(double quat[4], const double R[9]);
/* E(theta, psi) of eq 30: omega_parent = E [theta_dot psi_dot phi_dot]. */
MBD_API void mbd_tait_bryan_rate_matrix(double E[9], const double tb[3]);
/* Inverse of eq 30: rates from an angular velocity in parent axes.
 * MBD_ERR_SINGULAR at gimbal lock (|cos psi| < 1e-12); rates are then left untouched. */
MBD_API int mbd_tait_bryan_rates(double rates[3], const double tb[3], const double omega[3]);

/* ---- model building ------------------------------------------------------------------ */

typedef struct mbd_model mbd_model;
typedef struct mbd_data mbd_data;

#define MBD_WORLD (-1)

typedef enum mbd_joint_type {
    MBD_JOINT_FIXED = 0,   /* 0 DOF */
    MBD_JOINT_REVOLUTE,    /* 1 DOF: rotation q about axis */
    MBD_JOINT_PRISMATIC,   /* 1 DOF: translation q along axis */
    MBD_JOINT_HELICAL,     /* 1 DOF: rotation q about axis and translation pitch*q along it */
    MBD_JOINT_SPHERICAL,   /* 3 DOF: Tait-Bryan (theta, psi, phi) */
    MBD_JOINT_FLOATING,    /* 6 DOF: x, y, z in the parent frame, then Tait-Bryan angles */
    MBD_JOINT_FREE         /* 6 DOF, 7 coordinates: x, y, z in the parent frame and a unit
                              quaternion (w, x, y, z); velocities: the origin's velocity in
                              parent axes, then the angular velocity in body axes.
                              Singularity-free, for simulation. */
} mbd_joint_type;

/* Everything about one body and the joint that attaches it to its parent.
 * The joint frame is placed in the parent's body frame by pos and tait_bryan; the joint
 * moves the body frame relative to it (at q = 0 they coincide). Inertia is about the centre
 * of mass, in body axes. Start from mbd_body_default(). */
typedef struct mbd_body_def {
    const char *name;          /* body name (copied); NULL gives "body<id>" */
    const char *joint_name;    /* joint name for DOF names (copied); NULL: the body's name */
    int parent;                /* MBD_WORLD or the id of a body added before */
    mbd_joint_type joint;
    double axis[3];            /* revolute/prismatic/helical axis in joint frame; normalised */
    double pitch;              /* helical: metres of travel per radian */
    double pos[3];             /* joint frame origin in parent body coordinates */
    double tait_bryan[3];      /* joint frame orientation in the parent (theta, psi, phi) */
    double mass;               /* kg, >= 0 */
    double com[3];             /* centre of mass in body coordinates */
    double inertia[9];         /* about the centre of mass, body axes, symmetric PSD */
    /* joint data kept for users (URDF <limit>, <dynamics>); the algorithms do not use it */
    int has_limits;            /* nonzero: lower..upper (rad or m), effort, velocity are set */
    double lower, upper, effort, velocity;
    double damping, friction;  /* viscous (N m s/rad or N s/m) and Coulomb (N m or N); the
                                  opt-in friction term of mbd_toolkit.h takes them
                                  (mbd_friction_params_from_model) */
    /* rotor inertia reflected onto each DOF of the joint (kg m^2 for a rotation, kg for a
       translation; a gear of ratio n on a rotor of inertia J gives n^2 J): M gains it on
       its diagonal, and every algorithm uses it (RNEA, CRBA, ABA, energy, constraints) */
    double armature;
    /* a mimic joint (URDF <mimic>): mimic_body >= 0 couples this body's 1-DOF joint to the
       1-DOF joint of body mimic_body (added before or after), q = mimic_multiplier q_primary
       + mimic_offset; it then has no DOF of its own and every state vector of the model is in
       the reduced coordinates (docs/api.md, "Mimic joints"). A mimic of a mimic follows the
       root primary; cycles and primaries without a 1-DOF joint are refused at finalize.
       mbd_body_default: -1 (none), 1, 0. */
    int mimic_body;
    double mimic_multiplier, mimic_offset;
} mbd_body_def;

/* A fixed, massless body at the parent's origin, axis z; parent MBD_WORLD. */
MBD_API mbd_body_def mbd_body_default(void);

/* A new empty model (NULL when out of memory). */
MBD_API mbd_model *mbd_model_create(void);
MBD_API void mbd_model_free(mbd_model *model);

/* Gravity acceleration in world axes; default (0, 0, -9.81). Any time before finalising. */
MBD_API int mbd_model_set_gravity(mbd_model *model, const double gravity[3]);
/* Strict mode turns inertia warnings (triangle inequality, point mass, massless body) into
 * MBD_ERR_INERTIA. Set it before adding bodies (MBD_ERR_MISUSE afterwards). */
MBD_API int mbd_model_set_strict(mbd_model *model, int strict);

/* Adds a body; its id (0, 1, 2, ... in order of addition) goes to *id (may be NULL).
 * Returns MBD_WARNING if the body was added with a warning (see mbd_model_warnings). */
MBD_API int mbd_model_add_body(mbd_model *model, const mbd_body_def *def, int *id);

/* Validates and freezes the model; afterwards it is read-only and can be shared. */
MBD_API int mbd_model_finalize(mbd_model *model);

/* Warnings collected while building, one per line ("" if none), and their number. */
MBD_API const char *mbd_model_warnings(const mbd_model *model);
MBD_API int mbd_model_warning_count(const mbd_model *model);

/* ---- model queries (any time) --------------------------------------------------------- */

MBD_API int mbd_model_body_count(const mbd_model *model);
MBD_API int mbd_model_nq(const mbd_model *model);     /* number of position coordinates */
MBD_API int mbd_model_nv(const mbd_model *model);     /* number of velocity coordinates (DOF) */
MBD_API double mbd_model_total_mass(const mbd_model *model);
MBD_API void mbd_model_gravity(const mbd_model *model, double gravity[3]);
/* Body id by name, or -1. */
MBD_API int mbd_model_find_body(const mbd_model *model, const char *name);
/* Body properties. For a bad id: NULL, parent -2 (MBD_WORLD is -1), counts and
 * addresses -1, and mbd_body_def_get returns MBD_ERR_ARGUMENT. */
MBD_API const char *mbd_body_name(const mbd_model *model, int body);
MBD_API int mbd_body_parent(const mbd_model *model, int body);
/* The body's definition; its name pointers are borrowed from the model. */
MBD_API int mbd_body_def_get(const mbd_model *model, int body, mbd_body_def *def);
MBD_API int mbd_body_dof_address(const mbd_model *model, int body);  /* first DOF in qd, qdd, tau */
MBD_API int mbd_body_dof_count(const mbd_model *model, int body);
MBD_API int mbd_body_q_address(const mbd_model *model, int body);    /* first coordinate in q */
/* DOF name: the joint's name for 1-DOF joints, JOINT.x/.y/.z/.theta/.psi/.phi otherwise
 * (free joints: JOINT.vx/.vy/.vz/.wx/.wy/.wz). Valid after finalising; NULL for a bad index. */
MBD_API const char *mbd_model_dof_name(const mbd_model *model, int dof);
/* Coordinate name: the DOF name, except for free joints: JOINT.x/.y/.z/.qw/.qx/.qy/.qz. */
MBD_API const char *mbd_model_q_name(const mbd_model *model, int index);

/* ---- configurations (any time after finalising; no workspace) --------------------------- */

/* The zero configuration: all coordinates 0, free-joint quaternions (1, 0, 0, 0). */
MBD_API int mbd_neutral_configuration(const mbd_model *model, double *q);
/* q_out = q (+) v dt: coordinates moved along the velocity v for time dt (q_out may be q).
 * Exact for free joints with constant body angular velocity; quaternions renormalised. */
MBD_API int mbd_integrate_configuration(const mbd_model *model, const double *q, const double *v,
                                        double dt, double *q_out);
/* v = (q1 (-) q0) / dt, the inverse of mbd_integrate_configuration (dt != 0). */
MBD_API int mbd_configuration_difference(const mbd_model *model, const double *q0, const double *q1,
                                         double dt, double *v);

/* ---- workspace --------------------------------------------------------------------------- */

/* Workspace for one finalised model. Any number per model; one per thread. */
MBD_API mbd_data *mbd_data_create(const mbd_model *model);
MBD_API void mbd_data_free(mbd_data *data);

/* ---- loads: external forces and torques (the paper's eq 7) ------------------------------- */

typedef enum mbd_axes {
    MBD_AXES_WORLD = 0,
    MBD_AXES_BODY = 1
} mbd_axes;

/* A force through a point of a body plus a pure torque, applied to the body by its
 * surroundings. The point is body-fixed: given in body coordinates (point_axes BODY) or in
 * world coordinates at the current pose (WORLD). force and torque are in vector_axes. */
typedef struct mbd_load {
    int body;
    mbd_axes point_axes;
    double point[3];
    mbd_axes vector_axes;
    double force[3];
    double torque[3];
} mbd_load;

/* ---- algorithms -------------------------------------------------------------------------- *
 * All take the finalised model and a workspace created for it, check their inputs (NULL,
 * NaN/Inf) and return a status; finite inputs so large that the result overflows give
 * MBD_ERR_NONFINITE too. Vectors: q has nq entries, qd/qdd/tau have nv. */

/* Forward kinematics: body poses, velocities (qd may be NULL: zero) and accelerations
 * (qdd may be NULL: zero). Fills the workspace for the body and point queries below. */
MBD_API int mbd_kinematics(const mbd_model *model, mbd_data *data,
                           const double *q, const double *qd, const double *qdd);

/* Recursive Newton-Euler inverse dynamics: tau = M(q) qdd + h(q, qd) - sum J^T loads.
 * qd or qdd may be NULL (zero); loads may be NULL when nloads is 0.
 * Afterwards the joint wrenches below are available. */
MBD_API int mbd_inverse_dynamics(const mbd_model *model, mbd_data *data,
                                 const double *q, const double *qd, const double *qdd,
                                 const mbd_load *loads, int nloads, double *tau);

/* Bias forces h(q, qd) (Coriolis, centrifugal and gravity; the paper's H). qd may be NULL. */
MBD_API int mbd_bias_forces(const mbd_model *model, mbd_data *data,
                            const double *q, const double *qd, double *h);

/* Composite-rigid-body mass matrix M(q), nv x nv, row-major, both triangles filled. */
MBD_API int mbd_mass_matrix(const mbd_model *model, mbd_data *data, const double *q, double *M);

/* Forward dynamics qdd = M^-1 (tau + sum J^T loads - h) by the articulated-body algorithm
 * (O(n)). MBD_ERR_SINGULAR where an articulated inertia is singular (e.g. a massless leaf
 * on a moving joint) or at the gimbal lock of a Tait-Bryan joint. */
MBD_API int mbd_forward_dynamics(const mbd_model *model, mbd_data *data,
                                 const double *q, const double *qd, const double *tau,
                                 const mbd_load *loads, int nloads, double *qdd);
/* The same through CRBA and the tree-sparse factorisation M = L^T D L (no fill-in).
 * MBD_ERR_NOMEM (and this for mbd_mass_factor too) when the factor, the sum of the DOFs'
 * depths (n^2/2 for a serial chain), exceeds the 2^24 entries a workspace reserves:
 * mbd_forward_dynamics has no such limit. */
MBD_API int mbd_forward_dynamics_crba(const mbd_model *model, mbd_data *data,
                                      const double *q, const double *qd, const double *tau,
                                      const mbd_load *loads, int nloads, double *qdd);
/* Factorises M(q) = L^T D L in the workspace, exploiting the tree's sparsity (RBDA 6.5);
 * MBD_ERR_SINGULAR if M is not positive definite. */
MBD_API int mbd_mass_factor(const mbd_model *model, mbd_data *data, const double *q);
/* Solves M x = b in place with the last factorisation, for ncols right-hand sides stored
 * one after another (each nv long). */
MBD_API int mbd_mass_solve(const mbd_model *model, mbd_data *data, double *x, int ncols);

/* Kinetic and potential energy, V = -sum m_i g . c_i (either output may be NULL). */
MBD_API int mbd_energy(const mbd_model *model, mbd_data *data, const double *q, const double *qd,
                       double *kinetic, double *potential);

/* Total mass and centre of mass in world coordinates (mass may be NULL). */
MBD_API int mbd_center_of_mass(const mbd_model *model, mbd_data *data, const double *q,
                               double com[3], double *mass);

/* Spatial momentum of the whole system [angular about point; linear], world axes;
 * point in world coordinates, NULL for the world origin. */
MBD_API int mbd_momentum(const mbd_model *model, mbd_data *data, const double *q, const double *qd,
                         const double point[3], double momentum[6]);

/* ---- results held in the workspace -------------------------------------------------------- */

/* Pose of a body frame: R (body axes in world coordinates, row-major) and origin p.
 * Valid after any algorithm call with q. Either output may be NULL. */
MBD_API int mbd_body_pose(const mbd_model *model, mbd_data *data, int body,
                          double R[9], double p[3]);

/* Velocity [omega; velocity of the body origin] in world or body axes (after mbd_kinematics). */
MBD_API int mbd_body_velocity(const mbd_model *model, mbd_data *data, int body, mbd_axes axes,
                              double v[6]);
/* Acceleration [angular acceleration; acceleration of the body origin] (after mbd_kinematics). */
MBD_API int mbd_body_acceleration(const mbd_model *model, mbd_data *data, int body, mbd_axes axes,
                                  double a[6]);

/* Position (world coordinates), velocity and acceleration of a body-fixed point given in
 * body coordinates; velocity and acceleration in the requested axes (after mbd_kinematics). */
MBD_API int mbd_point_position(const mbd_model *model, mbd_data *data, int body,
                               const double point[3], double p[3]);
MBD_API int mbd_point_velocity(const mbd_model *model, mbd_data *data, int body,
                               const double point[3], mbd_axes axes, double v[3]);
MBD_API int mbd_point_acceleration(const mbd_model *model, mbd_data *data, int body,
                                   const double point[3], mbd_axes axes, double a[3]);

/* The wrench [torque; force] that body's joint transmits: what the parent (the world, for a
 * root body) applies to the body and its subtree, after mbd_inverse_dynamics (or
 * mbd_bias_forces, which gives the wrenches at qdd = 0). Written in
 * `axes` about `point`, which is given in the same axes (body coordinates or world
 * coordinates); point NULL is the origin of those axes: the body origin in body axes, the
 * world origin in world axes, as for mbd_base_wrench. A force-torque sensor in the joint reads
 * the negative. Any other algorithm call on the same workspace invalidates the wrenches
 * (MBD_ERR_MISUSE until the next mbd_inverse_dynamics or mbd_bias_forces). */
MBD_API int mbd_joint_wrench(const mbd_model *model, mbd_data *data, int body, mbd_axes axes,
                             const double point[3], double wrench[6]);

/* The wrench the world applies to the whole mechanism (sum over the joints of all root
 * bodies), world axes, about a point in world coordinates (NULL: world origin). For a
 * floating base it is what the bearings must supply; it equals the rate of change of the
 * system's momentum minus gravity and the loads. */
MBD_API int mbd_base_wrench(const mbd_model *model, mbd_data *data, const double point[3],
                            double wrench[6]);

/* ---- batches: one call over n states stored row after row -------------------------------- *
 * q is n x nq, qd, qdd and tau n x nv, row-major (state k at q + k*nq, ...); loads, when
 * nloads > 0, are nloads per state (state k's at loads + k*nloads). The states are split in
 * nthreads contiguous parts, one workspace each, and every state gives exactly what the
 * one-call function gives for it (the same code on the same inputs). No allocation per
 * state; with batch->data NULL the call creates one workspace per thread and frees it.
 * On failure: the status and message (prefixed "state K: ") of the first failing state,
 * whose index goes to batch->failed; the other states are still computed. */
typedef struct mbd_pool mbd_pool;
typedef struct mbd_batch {
    int nthreads;          /* threads to use, at most 256; 0 or 1: the calling thread only */
    mbd_data **data;       /* NULL, or max(nthreads, 1) workspaces of the model */
    int failed;            /* out: index of the first failed state, -1 if none */
    mbd_pool *pool;        /* NULL: the call starts its threads and joins them; or a pool of
                              at least nthreads threads, whose workers run the call */
} mbd_batch;

/* Threads kept for batches: a pool of nthreads threads is nthreads - 1 workers waiting for
 * work, and the thread that calls a batch. Starting and joining a thread costs tens of
 * microseconds, as much as hundreds of states; a pool pays it once. Batches that share a
 * pool run one after another. NULL on failure (message set). */
MBD_API mbd_pool *mbd_pool_create(int nthreads);
/* Stops and joins the workers (no batch may be running on the pool); NULL is ignored. A
 * forked child gets a copy of the pool without its workers: batches refuse it there
 * (MBD_ERR_MISUSE), and freeing it only frees the memory. */
MBD_API void mbd_pool_free(mbd_pool *pool);
/* the threads of a pool, the caller's included (0 for NULL) */
MBD_API int mbd_pool_threads(const mbd_pool *pool);

/* The reference point and axes of a batch's base wrench: about a point fixed in
 * point_body (MBD_WORLD: fixed in the world), given by its coordinates in that frame (point
 * NULL: the frame's origin), written in the axes of axes_body (MBD_WORLD: world axes). The
 * wrench equals mbd_base_wrench about that point's world coordinates (for a body frame:
 * p + R point from mbd_body_pose), each part rotated by R^T of axes_body when it is a body.
 * A NULL frame is {MBD_WORLD, NULL, MBD_WORLD}: mbd_base_wrench(NULL). */
typedef struct mbd_wrench_frame {
    int point_body;
    const double *point;
    int axes_body;
} mbd_wrench_frame;

/* batch may be NULL (one thread, workspace created inside). */
MBD_API int mbd_inverse_dynamics_batch(const mbd_model *model, mbd_batch *batch, int n,
                                       const double *q, const double *qd, const double *qdd,
                                       const mbd_load *loads, int nloads, double *tau);
MBD_API int mbd_bias_forces_batch(const mbd_model *model, mbd_batch *batch, int n,
                                  const double *q, const double *qd, double *h);
MBD_API int mbd_mass_matrix_batch(const mbd_model *model, mbd_batch *batch, int n,
                                  const double *q, double *M);
MBD_API int mbd_forward_dynamics_batch(const mbd_model *model, mbd_batch *batch, int n,
                                       const double *q, const double *qd, const double *tau,
                                       const mbd_load *loads, int nloads, double *qdd);
/* Inverse dynamics, then the base wrench (n x 6, [torque; force]) of each state; tau may be
 * NULL (not kept). */
MBD_API int mbd_base_wrench_batch(const mbd_model *model, mbd_batch *batch, int n,
                                  const double *q, const double *qd, const double *qdd,
                                  const mbd_load *loads, int nloads,
                                  const mbd_wrench_frame *frame, double *tau,
                                  double *wrench);

#ifdef __cplusplus
}
#endif

#include "mbd_urdf.h"   /* models from URDF files */
#include "mbd_constraints.h"  /* Lagrange-multiplier constraints (eqs 8-16) */
#include "mbd_sim.h"    /* time integration */

#endif /* MBD_H */
