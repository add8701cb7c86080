/*
 * mbd_toolkit.h - what a manipulator controller and an actuator-sizing study need next to
 * the dynamics: named frames fixed on bodies, frame Jacobians and their time derivatives,
 * the centre-of-mass Jacobian, joint friction (viscous, smoothed Coulomb, load-dependent)
 * and a joint-space motor and transmission model. docs/api.md shows each in use,
 * docs/theory.md has the equations and docs/conventions.md the axes of the Jacobians.
 *
 * Spatial vectors are [angular; linear] as everywhere in libmbd; a 6 x nv Jacobian is
 * row-major with rows (wx, wy, wz, vx, vy, vz). Pinocchio orders them [linear; angular]:
 * swap the two row blocks to compare.
 */
#ifndef MBD_TOOLKIT_H
#define MBD_TOOLKIT_H

#include "mbd.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- frames ------------------------------------------------------------------------------ *
 * A frame is fixed on a body (or on the world, body MBD_WORLD): its origin pos and its axes,
 * turned by the Tait-Bryan angles tait_bryan, in the body's coordinates. The URDF loader keeps
 * every link that it merges into its parent through a fixed joint as a frame named after the
 * link. Frames are numbered 0, 1, 2, ... in order of addition. */

/* Adds a frame before mbd_model_finalize (MBD_ERR_MISUSE afterwards); pos and tait_bryan
 * may be NULL (zero); name NULL gives "frame<id>"; names are unique among frames
 * (MBD_ERR_ARGUMENT for a second frame of the same name). Its id goes to *id (may be NULL). */
MBD_API int mbd_model_add_frame(mbd_model *model, int body, const double pos[3],
                                const double tait_bryan[3], const char *name, int *id);
MBD_API int mbd_model_frame_count(const mbd_model *model);
/* Frame id by name, or -1. */
MBD_API int mbd_model_find_frame(const mbd_model *model, const char *name);
/* Name, or NULL for a bad id. */
MBD_API const char *mbd_frame_name(const mbd_model *model, int frame);
/* The body it is fixed on (MBD_WORLD for a world frame), -2 for a bad id. */
MBD_API int mbd_frame_body(const mbd_model *model, int frame);
/* Its placement on the body: R (frame axes in body coordinates, row-major) and origin p in
 * body coordinates; either may be NULL. */
MBD_API int mbd_frame_placement(const mbd_model *model, int frame, double R[9], double p[3]);

/* World pose (frame axes in world coordinates, origin) after any algorithm call with q. */
MBD_API int mbd_frame_pose(const mbd_model *model, mbd_data *data, int frame, double R[9],
                           double p[3]);

/* ---- Jacobians ----------------------------------------------------------------------------- *
 * The three ways of writing a frame F's velocity, Pinocchio's definitions (docs/conventions.md):
 *   MBD_REF_WORLD                [omega; v_O]: world axes, v_O the velocity of the body-fixed
 *                                point at the world origin, v_O = pdot - omega x p
 *   MBD_REF_LOCAL                [omega; pdot] in F's own axes (R^T omega, R^T pdot)
 *   MBD_REF_LOCAL_WORLD_ALIGNED  [omega; pdot] in world axes
 * with p, pdot F's origin and its velocity and omega the body's angular velocity; LOCAL is
 * the spatial velocity in F's coordinates and LOCAL_WORLD_ALIGNED is LOCAL with both halves
 * turned into world axes. The Jacobian J of a convention gives velocity = J qd. Its time
 * variation Jdot is Pinocchio's: J qdd + Jdot qd is the frame's spatial acceleration in the
 * same convention (in WORLD and LOCAL that is d/dt (J qd); in LOCAL_WORLD_ALIGNED it is LOCAL's
 * turned into world axes, which lacks the omega x pdot of the classical acceleration).
 * The classical acceleration [omegadot; pddot] of F's origin has its own functions:
 * mbd_frame_classical_acceleration, and mbd_frame_classical_bias, its value at qdd = 0, so
 * that pddot = J_lin qdd + bias_lin with J of LOCAL_WORLD_ALIGNED (world axes) or LOCAL. */
typedef enum mbd_reference_frame {
    MBD_REF_WORLD = 0,
    MBD_REF_LOCAL = 1,
    MBD_REF_LOCAL_WORLD_ALIGNED = 2
} mbd_reference_frame;

/* J (6 x nv, row-major) of a frame at q (q NULL: the configuration of the last algorithm
 * call on the workspace). Columns of DOFs that do not move the frame are zero. The columns
 * are those of qd: a floating or spherical joint's angular ones belong to its Tait-Bryan
 * rates, a free joint's to its body-axes angular velocity (J^T f then gives the generalised
 * forces of mbd_inverse_dynamics, E^T n for Tait-Bryan joints). Like any algorithm call with
 * q, the Jacobian functions below replace the workspace's configuration and invalidate its
 * velocities and joint wrenches. */
MBD_API int mbd_frame_jacobian(const mbd_model *model, mbd_data *data, const double *q,
                               int frame, mbd_reference_frame ref, double *J);
/* The same for a point of a body (body coordinates) with the body's axes: LOCAL is body axes
 * at the point. */
MBD_API int mbd_point_jacobian(const mbd_model *model, mbd_data *data, const double *q,
                               int body, const double point[3], mbd_reference_frame ref,
                               double *J);
/* Jdot qd (6) of a frame at (q, qd), both required; velocity (may be NULL) gets J qd in the
 * same convention. */
MBD_API int mbd_frame_jacobian_dot_qd(const mbd_model *model, mbd_data *data, const double *q,
                                      const double *qd, int frame, mbd_reference_frame ref,
                                      double jdot_qd[6], double velocity[6]);
/* The same for a point of a body with the body's axes (as mbd_point_jacobian). */
MBD_API int mbd_point_jacobian_dot_qd(const mbd_model *model, mbd_data *data, const double *q,
                                      const double *qd, int body, const double point[3],
                                      mbd_reference_frame ref, double jdot_qd[6],
                                      double velocity[6]);

/* The classical bias [omegadot; pddot] at qdd = 0 of the frame's origin at (q, qd), both
 * required, in world axes (MBD_AXES_WORLD) or the frame's own (MBD_AXES_BODY): the classical
 * acceleration is J qdd + bias with J of LOCAL_WORLD_ALIGNED or LOCAL respectively. */
MBD_API int mbd_frame_classical_bias(const mbd_model *model, mbd_data *data, const double *q,
                                     const double *qd, int frame, mbd_axes axes,
                                     double bias[6]);

/* After mbd_kinematics: the frame's velocity J qd and spatial acceleration J qdd + Jdot qd
 * in a convention (see above). */
MBD_API int mbd_frame_velocity(const mbd_model *model, mbd_data *data, int frame,
                               mbd_reference_frame ref, double v[6]);
MBD_API int mbd_frame_acceleration(const mbd_model *model, mbd_data *data, int frame,
                                   mbd_reference_frame ref, double a[6]);
/* After mbd_kinematics: [omegadot; pddot], the classical acceleration of the frame's origin,
 * in world axes (MBD_AXES_WORLD) or the frame's own (MBD_AXES_BODY). */
MBD_API int mbd_frame_classical_acceleration(const mbd_model *model, mbd_data *data, int frame,
                                             mbd_axes axes, double a[6]);

/* The centre of mass c (world coordinates; may be NULL) and its Jacobian, cdot = Jc qd,
 * 3 x nv row-major, at q (required). MBD_ERR_ARGUMENT for a massless model. */
MBD_API int mbd_center_of_mass_jacobian(const mbd_model *model, mbd_data *data,
                                        const double *q, double com[3], double *Jc);

/* ---- joint friction ------------------------------------------------------------------------ *
 * An opt-in generalised force, kept apart from the rigid-body tau (docs/theory.md, "Joint
 * friction"). For each DOF of a joint with rate qd:
 *   tau_friction = b qd + (f_c + mu N_eff) tanh(qd / v_s)
 * tanh(qd / v_s) is the smoothed sign: continuous and differentiable, within 0.5 % of
 * sign(qd) once |qd| > 3 v_s. The load-dependent term (revolute, prismatic and helical joints
 * only) takes the normal load N from the joint's own reaction wrench [n; f] (what
 * mbd_joint_wrench gives, body axes about the body origin, which lies on the joint's axis a):
 *   N = |f - (f.a) a| + |n - (n.a) a| / L      (the moment term only with L = moment_arm > 0)
 * i.e. the force across the axis plus the bending moment over the distance L between the two
 * bearings or the two ends of a carriage; the axial force and the moment about the axis are
 * not counted (the first is the prismatic joint's own drive force, the second the revolute
 * joint's torque). N_eff = N for a prismatic joint (a force), r N for a revolute or helical
 * joint with r = bearing_radius (a torque). Floating, spherical and free joints take b and
 * f_c on each of their DOFs (the angular ones conjugate to their rates: Tait-Bryan rates or
 * the body angular velocity). tau_rigid + tau_friction is what the drives must supply. */
typedef struct mbd_friction_params {
    double viscous;             /* b >= 0: N m s/rad or N s/m */
    double coulomb;             /* f_c >= 0: N m or N */
    double smoothing_velocity;  /* v_s > 0 (needed when f_c or mu is nonzero): rad/s or m/s */
    double load_coefficient;    /* mu >= 0, dimensionless */
    double bearing_radius;      /* r >= 0 [m], revolute and helical joints */
    double moment_arm;          /* L >= 0 [m]; 0: bending moments not counted */
} mbd_friction_params;

/* params[nbody] from the model's definitions: viscous = damping, coulomb = friction (URDF's
 * <dynamics>), smoothing_velocity as given, the load-dependent fields zero. */
MBD_API int mbd_friction_params_from_model(const mbd_model *model, double smoothing_velocity,
                                           mbd_friction_params *params);

/* tau_friction (nv) at the rates qd with one parameter set per body (params[nbody]). The
 * load-dependent terms read the joint wrenches of the last mbd_inverse_dynamics (or
 * mbd_bias_forces) on the workspace: MBD_ERR_MISUSE if there are none; without them the
 * workspace is not read. MBD_ERR_ARGUMENT for a negative or non-finite parameter, v_s = 0
 * with a Coulomb term, or mu on a joint that is not revolute, prismatic or helical. */
MBD_API int mbd_joint_friction(const mbd_model *model, mbd_data *data, const double *qd,
                               const mbd_friction_params *params, double *tau_friction);

/* The normal load N of body's joint from its last joint wrench (see above; L from params,
 * which may be NULL: no moment term). */
MBD_API int mbd_joint_normal_load(const mbd_model *model, mbd_data *data, int body,
                                  const mbd_friction_params *params, double *load);

/* Forward dynamics with friction as an added generalised force:
 * qdd = M^-1 (tau - tau_friction(qd) + sum J^T loads - h), the smoothed law at the current
 * rates (not stick-slip: near qd = 0 it is a steep viscous law of slope f_c / v_s, so that
 * small v_s makes the equations stiff). The load-dependent terms depend on qdd through the
 * joint wrenches and are not available here: MBD_ERR_ARGUMENT when any mu is nonzero. */
MBD_API int mbd_forward_dynamics_friction(const mbd_model *model, mbd_data *data,
                                          const double *q, const double *qd, const double *tau,
                                          const mbd_load *loads, int nloads,
                                          const mbd_friction_params *params, double *qdd);

/* ---- transmissions and motors -------------------------------------------------------------- *
 * A joint-space actuator per DOF: `count` equal motors in parallel, each driving the joint
 * through an ideal transmission of ratio n (motor angle or travel = n q; n = 1 for a direct
 * drive). For a generalised force tau and rate qd at the joint, per motor:
 *   motor torque tau_m = tau / (n count),  current i = tau_m / k_t,
 *   back-EMF k_t n qd (SI units: the voltage constant equals k_t),  voltage u = R i + k_t n qd,
 * and for all motors of the DOF: electrical power P = count u i = count R i^2 + tau qd and
 * copper loss count R i^2. The rotors' inertia reflected onto the joint coordinate is
 * count n^2 J_rotor (mbd_actuator_reflected_inertia): the armature of the DOF, which the
 * model takes in its mbd_body_def so that tau includes it. */
typedef struct mbd_actuator {
    double gear_ratio;       /* n > 0; 0: the DOF has no actuator (outputs zero) */
    double motor_constant;   /* k_t > 0: N m/A (rotary) or N/A (linear), per motor */
    double resistance;       /* R >= 0: winding resistance per motor [ohm] */
    double rotor_inertia;    /* J_rotor >= 0: kg m^2 (rotary) or kg (linear), per motor */
    int count;               /* motors in parallel, >= 1 (0 is taken as 1) */
} mbd_actuator;

typedef struct mbd_actuator_output {
    double motor_torque;     /* per motor [N m or N] */
    double current;          /* per motor [A] */
    double voltage;          /* per motor [V] (R i + back-EMF) */
    double power;            /* electrical input of all motors of the DOF [W]; negative: regenerating */
    double copper_loss;      /* count R i^2 [W] */
} mbd_actuator_output;

/* count n^2 J_rotor [kg m^2 or kg]; 0 for a DOF without actuator or a NULL actuator. */
MBD_API double mbd_actuator_reflected_inertia(const mbd_actuator *actuator);
/* One DOF's outputs at tau and qd. MBD_ERR_ARGUMENT for a negative or non-finite parameter or
 * an actuated DOF with k_t = 0; MBD_ERR_NONFINITE for non-finite tau or qd. */
MBD_API int mbd_actuator_eval(const mbd_actuator *actuator, double tau, double qd,
                              mbd_actuator_output *out);
/* All DOFs: actuators, tau (e.g. tau_rigid + tau_friction), qd (NULL: at rest) and out, nv
 * each; messages name the DOF. */
MBD_API int mbd_actuator_outputs(const mbd_model *model, const mbd_actuator *actuators,
                                 const double *tau, const double *qd, mbd_actuator_output *out);

#ifdef __cplusplus
}
#endif

#endif /* MBD_TOOLKIT_H */
