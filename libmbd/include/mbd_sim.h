/*
 * mbd_sim.h - time integration of libmbd models (docs/simulation.md).
 *
 * A simulation advances the state (t, q, qd) of a finalised model under joint forces and
 * loads supplied by a control callback, with forward dynamics by the articulated-body
 * algorithm (mbd_forward_dynamics). Positions always advance through
 * mbd_integrate_configuration, so free-joint quaternions stay on the unit sphere.
 *
 * Integrators:
 *   SEMI_IMPLICIT_EULER  qd += dt qdd(t, q, qd); q = q (+) qd dt   (symplectic, 1st order)
 *   RK4                  classical 4-stage Runge-Kutta, fixed step
 *   DOPRI5               Dormand-Prince 5(4), adaptive step with error control
 * mbd_sim_step never allocates.
 */
#ifndef MBD_SIM_H
#define MBD_SIM_H

#include "mbd.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The status of a step or run that a callback stopped (a positive status: not an error). */
#define MBD_SIM_STOPPED MBD_WARNING

typedef enum mbd_integrator {
    MBD_INTEGRATOR_SEMI_IMPLICIT_EULER,
    MBD_INTEGRATOR_RK4,
    MBD_INTEGRATOR_DOPRI5
} mbd_integrator;

/* Called at the start of every step (and at every stage of RK4/DOPRI5 with the stage's t,
 * q, qd): writes the joint forces tau (nv, zeroed before the call) and up to max_loads
 * loads, their number to *nloads (0 before the call); returns 0 to go on, nonzero to stop
 * the run. */
typedef int (*mbd_control_fn)(void *user, double t, const double *q, const double *qd,
                              double *tau, mbd_load *loads, int *nloads);
/* Called after every accepted step (by mbd_sim_step and so by mbd_sim_run) with the new
 * state; nonzero stops the run. */
typedef int (*mbd_log_fn)(void *user, double t, const double *q, const double *qd);

typedef struct mbd_sim_options {
    mbd_integrator integrator;   /* default RK4 */
    double dt;                   /* fixed step, or the first step of DOPRI5; default 1e-3 */
    double rtol, atol;           /* DOPRI5 error control; defaults 1e-8, 1e-10 */
    double dt_min, dt_max;       /* DOPRI5 step bounds; defaults 1e-12, 0.1 */
    int max_loads;               /* capacity of the load array passed to control; default 16 */
    mbd_control_fn control;      /* NULL: no joint forces, no loads */
    mbd_log_fn log;              /* NULL: no logging */
    void *user;                  /* passed to control and log */
} mbd_sim_options;

MBD_API mbd_sim_options mbd_sim_default_options(void);

/* Integrator workspace: owns an mbd_data and the stage buffers. One per thread. */
typedef struct mbd_sim mbd_sim;

/* NULL (and mbd_last_message) on error: NULL or unfinalised model, bad options. The model
 * must outlive the simulation. */
MBD_API mbd_sim *mbd_sim_create(const mbd_model *model, const mbd_sim_options *options);
MBD_API void mbd_sim_free(mbd_sim *sim);

/* One step (DOPRI5: one accepted step) from (t, q, qd), updated in place; the step length
 * goes to *dt_used (may be NULL). Returns MBD_OK; MBD_SIM_STOPPED when a callback asked to
 * stop (control: the state is unchanged; log: the step is done); or a negative error with
 * the state unchanged: bad input (NULL, non-finite, a quaternion not of unit norm), forward
 * dynamics failed (e.g. MBD_ERR_SINGULAR at gimbal lock), the state became non-finite
 * (MBD_ERR_NONFINITE), or DOPRI5 needed a step below dt_min (MBD_ERR_SINGULAR). */
MBD_API int mbd_sim_step(mbd_sim *sim, double *t, double *q, double *qd, double *dt_used);

/* Steps until t_end (the last step shortened to land exactly on t_end); calls log after
 * every step. Returns as mbd_sim_step; on a stop or an error *t, q, qd hold the last state
 * reached. */
MBD_API int mbd_sim_run(mbd_sim *sim, double *t, double t_end, double *q, double *qd);

/* Steps taken (accepted), rejected (DOPRI5), and forward-dynamics evaluations so far
 * (any output may be NULL). */
MBD_API void mbd_sim_stats(const mbd_sim *sim, long *steps, long *rejected, long *evaluations);

/* Conversions between a Tait-Bryan floating joint's state and a free joint's (same pose and
 * motion): q (x, y, z, theta, psi, phi vs x, y, z, qw, qx, qy, qz) and qd (x, y, z and
 * angle rates vs the origin velocity in parent axes and the angular velocity in body
 * axes). The velocities may both be NULL (positions only). MBD_ERR_SINGULAR at gimbal lock
 * for free->floating rates (q6 is then still written, qd6 not). */
MBD_API int mbd_floating_to_free(const double q6[6], const double qd6[6],
                                 double q7[7], double v6[6]);
MBD_API int mbd_free_to_floating(const double q7[7], const double v6[6],
                                 double q6[6], double qd6[6]);

#ifdef __cplusplus
}
#endif

#endif /* MBD_SIM_H */
