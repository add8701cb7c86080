/*
 * levitation.h - the H-drive on a levitated platform (issue 5, docs/levitation.md).
 *
 * The platform (body 0, Tait-Bryan floating joint, q[0..5] = x y z theta psi phi) floats on
 * magnetic bearings, modelled as a PD controller on its six generalised coordinates plus a
 * calibrated static wrench (gravity compensation) plus, optionally, a feed-forward of the
 * disturbance wrench that a model computes by inverse dynamics along the planned profile.
 * The manipulator (every DOF after the sixth) tracks its profile with a computed-torque
 * servo on its own coordinates. Time integration is libmbd's (mbd_sim.h), forward dynamics
 * by ABA; nothing here integrates.
 *
 * Generalised forces of the floating joint: tau[0..2] is the force on the platform in world
 * axes, tau[3..5] = E^T n with n the torque about the platform origin in world axes. The
 * bearing law is written directly in these coordinates (see lev_gains).
 */
#ifndef LEVITATION_H
#define LEVITATION_H

#include <stddef.h>

#include <mbd.h>

#include "hdrive/hdrive.h"
#include "hdrive/hdrive_demo.h"

/* The four cases of the demonstration. */
typedef enum lev_case {
    LEV_CASE_NO_FF = 0,   /* bearings: static wrench + PD only */
    LEV_CASE_FF_EXACT,    /* + feed-forward from the plant's own model */
    LEV_CASE_FF_MODEL,    /* + feed-forward from a model with parameters off by model_error */
    LEV_CASE_FF_IDENTIFIED, /* + feed-forward from the manipulator identified from a noisy
                               platform wrench (examples/identify, noise id_noise) */
    LEV_NCASES
} lev_case;

/* "no_ff", "ff_exact", "ff_model", "ff_identified" */
const char *lev_case_name(lev_case c);

typedef enum lev_gain_mode {
    /* Kp = w^2 M_pp, Kd = 2 zeta w M_pp with M_pp the 6x6 platform block of the mass matrix
     * (platform + locked payload) at the design pose: every rigid-body mode of the
     * levitated platform gets the same natural frequency w and damping zeta */
    LEV_GAINS_DECOUPLED = 0,
    /* one independent PD per coordinate, Kp_i = w^2 M_ii, Kd_i = 2 zeta w M_ii (what a
     * per-axis tuning gives; the centre-of-mass offset couples the loops) */
    LEV_GAINS_DIAGONAL = 1
} lev_gain_mode;

typedef struct lev_settings {
    double bandwidth_hz;    /* bearing closed loop: natural frequency f_n [Hz]; default 80 */
    double zeta;            /* its damping ratio; default 0.7 */
    lev_gain_mode gains;    /* default LEV_GAINS_DECOUPLED */
    double servo_hz;        /* beam and arm computed-torque servo, natural freq.; default 200 */
    double servo_zeta;      /* default 1 (critically damped) */
    double dt;              /* RK4 step [s]; default 1e-4 */
    double model_error;     /* case 3: relative parameter error; default 0.1 */
    unsigned error_seed;    /* case 3: 0 every parameter off by +model_error; otherwise each
                               parameter group off by +-model_error, signs from this seed */
    double id_noise;        /* case 4: the identification's measurement noise, a fraction of
                               each wrench channel's range; default 0.01 */
} lev_settings;

void lev_settings_default(lev_settings *s);

/* Parameters of the feed-forward model of case 3: masses m1..m3 and inertias J1..J3 scaled
 * by (1 + s e), every component of the offsets r1lcl, r21, r2lcl, r32, r3lcl by (1 + s e),
 * s = +1 (seed 0) or +-1 from the seed (one sign per mass, per inertia matrix, per offset
 * component). Gravity and actuator data are left alone. */
void lev_perturb_params(const hdrive_params *in, double error, unsigned seed,
                        hdrive_params *out);

/* Bearing gains (6x6, row-major, in the floating joint's generalised coordinates). */
typedef struct lev_gains {
    double Mpp[36];           /* platform block of M at the design pose */
    double Kp[36], Kd[36];
    double omega, zeta;       /* 2 pi f_n, zeta */
} lev_gains;

/* Designs the gains from M(q_design) of model (first six DOF = the floating platform). */
int lev_design_gains(const mbd_model *model, mbd_data *data, const double *q_design,
                     double bandwidth_hz, double zeta, lev_gain_mode mode, lev_gains *g);

/* Reference of every coordinate at time t (q, qd, qdd, nv each; the platform's entries are
 * its nominal pose). */
typedef void (*lev_reference_fn)(void *ctx, double t, double *q, double *qd, double *qdd);

/* The controller of bearings and servo: a valid mbd_control_fn user pointer. */
typedef struct lev_controller {
    const mbd_model *plant;      /* the simulated system (servo's computed torque) */
    mbd_data *plant_data;
    const mbd_model *ff_model;   /* feed-forward model; NULL: none (case 1) */
    mbd_data *ff_data;
    int nv;
    lev_gains gains;
    double servo_kp, servo_kd;   /* w_s^2 and 2 zeta_s w_s [1/s^2, 1/s] */
    double static_wrench[6];     /* gravity compensation: the plant's h(q_rest, 0)[0..5] */
    double ff_static[6];         /* the feed-forward model's h(q_rest, 0)[0..5] */
    lev_reference_fn ref;
    void *ref_ctx;
    double *buf;                 /* 6 nv scratch: q_r qd_r qdd_r v tau_ff tau_servo */
    /* last bearing command split into its parts (written by lev_control) */
    double last_pd[6], last_ff[6];
} lev_controller;

/* Sets up c for plant (first body floating, nv >= 6) and an optional feed-forward model with
 * the same structure. q_rest: the pose at which the static wrench is calibrated (at rest);
 * q_design: the pose of the gain design. Returns an mbd status. */
int lev_controller_init(lev_controller *c, const mbd_model *plant, const mbd_model *ff_model,
                        const lev_settings *s, const double *q_rest, const double *q_design,
                        lev_reference_fn ref, void *ref_ctx);
void lev_controller_free(lev_controller *c);

/* mbd_control_fn: bearings tau[0..5] = static + Kp e + Kd e_dot + ff(t) with
 * ff(t) = ID_ff(q_r, qd_r, qdd_r)[0..5] - ff_static; servo tau[6..] = the plant's
 * M_mm v + h_m by RNEA at (q, qd, [0; v]), v = qdd_r + Kd_s e_dot + Kp_s e. */
int lev_control(void *user, double t, const double *q, const double *qd, double *tau,
                mbd_load *loads, int *nloads);

/* A run's record, one row per step (row 0 = initial state). */
typedef struct lev_series {
    size_t n, cap;
    int nm;              /* manipulator DOF */
    double *t;           /* n */
    double *err;         /* n x 6: q_p - q_p,ref (m, rad) */
    double *servo_err;   /* n x nm: q_m - q_m,ref */
    double *bearing;     /* n x 6: bearing generalised force tau[0..5] applied */
    double *pd;          /* n x 6: of which PD */
    long steps, evaluations;
    double wall_s;       /* wall time of the integration */
} lev_series;

void lev_series_free(lev_series *s);

/* Integrates plant under controller c from (q0, qd0) at t = 0 to t_end with RK4 (dt from s),
 * recording every step into *out (allocated here; free with lev_series_free). */
int lev_simulate(const mbd_model *plant, lev_controller *c, const lev_settings *s,
                 const double *q0, const double *qd0, double t_end, lev_series *out);

/* Peak |.| and RMS (trapezoidal in time) per platform axis, peak servo error per DOF. */
typedef struct lev_stats {
    double peak[6], rms[6];
    double servo_peak[8];
} lev_stats;
void lev_stats_compute(const lev_series *s, lev_stats *st);

/* The H-drive demonstration: one case with parameters p, profile prof (the platform's own
 * motion must be off) and settings s. Builds the models, runs, fills *out. */
int lev_run_hdrive(const hdrive_params *p, const hdrive_profile *prof, const lev_settings *s,
                   lev_case which, lev_series *out);

/* The pose the H-drive's gains are designed at: platform nominal, beam and arm at the
 * middle of their strokes. */
void lev_hdrive_design_pose(const hdrive_profile *prof, double q[HDRIVE_NQ]);

/* Platform axis names and units: "x", "y", "z", "theta", "psi", "phi"; "m" or "rad". */
const char *lev_axis_name(int axis);
const char *lev_axis_unit(int axis);

#endif /* LEVITATION_H */
