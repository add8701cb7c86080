/*
 * hdrive_demo.h - the H-drive demonstration: movement profiles (the paper's Figs 17-18),
 * inverse dynamics along them with the platform held on its trajectory, the disturbance
 * wrench on the platform (Figs 19-21), actuator loads with Coulomb friction, motor currents
 * against Table I, a Butterworth low-pass like the paper's, and the CSV output.
 *
 *   hdrive_profile.c    profiles: quintic and bounded-jerk point-to-point moves
 *   hdrive_actuators.c  inverse dynamics along a profile, wrench, sensor, friction, currents
 *   hdrive_filter.c     4th-order Butterworth low-pass and the CSV writer
 *   main.c              the program build/examples/hdrive (make demo)
 *
 * Sign conventions of every wrench here: [torque; force] (libmbd's order).
 *  - "bearing wrench": what the bearings (or whatever holds the platform) apply TO the
 *    platform, world axes, about the platform's geometric centre (the platform body origin).
 *    This is the disturbance to feed forward: at rest it holds the weight, F_z > 0.
 *  - "sensor wrench": what the platform applies TO a 6-DOF sensor that holds it, i.e. the
 *    negative of the bearing wrench, about the sensor's origin and in the sensor's axes.
 */
#ifndef HDRIVE_DEMO_H
#define HDRIVE_DEMO_H

#include <stddef.h>
#include <stdio.h>

#include "hdrive.h"

/* ---- movement profiles (hdrive_profile.c) ------------------------------------------------ */

typedef enum hdrive_profile_kind {
    HDRIVE_PROFILE_QUINTIC = 0,  /* s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5: smooth acceleration */
    HDRIVE_PROFILE_JERK = 1      /* 7-segment s-curve: piecewise-constant jerk, bounded */
} hdrive_profile_kind;

/* One axis (the beam's y_LM or the arm's phi_RM) moving back and forth. */
typedef struct hdrive_axis_move {
    double start;   /* rest position before the first move [m or rad] */
    double stroke;  /* signed travel of each forward move; the backward move returns */
    double time;    /* duration of one move [s], > 0 */
    double delay;   /* start of the move after the beginning of each half cycle [s], >= 0 */
} hdrive_axis_move;

/* The whole profile. Timeline: an initial rest of `dwell`, then `reps` cycles, each a
 * forward half cycle (both axes move start -> start + stroke, each after its own delay)
 * and a backward half (back to start); every half cycle ends with a rest of `dwell`.
 * Half-cycle length: max(beam.delay + beam.time, arm.delay + arm.time) + dwell. */
typedef struct hdrive_profile {
    hdrive_profile_kind kind;
    double accel_fraction;  /* jerk profile: accelerating time / move time, (0, 0.5] */
    double jerk_fraction;   /* jerk profile: time with nonzero jerk / accelerating time, (0, 1] */
    hdrive_axis_move beam;  /* u_1(t) = y_LM */
    hdrive_axis_move arm;   /* u_2(t) = phi_RM */
    double dwell;           /* rest [s], >= 0 */
    int reps;               /* cycles, >= 1 */
    /* general case: the platform follows q_i(t) = amp_i sin(2 pi freq_i t + phase_i),
     * i = x_p .. phi_p, when platform_motion is nonzero (otherwise it stays at zero) */
    int platform_motion;
    double platform_amp[6];    /* m (x, y, z) and rad (theta, psi, phi) */
    double platform_freq[6];   /* Hz */
    double platform_phase[6];  /* rad */
} hdrive_profile;

/* Defaults: quintic moves, beam -50 mm -> +50 mm in 0.5 s, arm -45 deg -> +45 deg in 0.5 s
 * starting 0.25 s after the beam, 0.25 s rests, 2 cycles (4.25 s); jerk profile fractions
 * 1/3 and 1/2; platform motion off, its amplitudes 1 mm and 1 mrad at 0.5 .. 1.9 Hz. */
void hdrive_profile_default(hdrive_profile *p);

/* Checks the profile's numbers (finite, in range); 0 if valid, else -1 with a reason in
 * why (may be NULL, at least 128 bytes). */
int hdrive_profile_check(const hdrive_profile *p, char *why, size_t why_size);

/* Total length of the profile [s]. */
double hdrive_profile_duration(const hdrive_profile *p);

/* One rest-to-rest move of distance D in time T starting at t = 0: position, velocity and
 * acceleration in s[0..2] (t <= 0 gives 0, t >= T gives D; both at rest).
 * accel_fraction and jerk_fraction are used by HDRIVE_PROFILE_JERK only. */
void hdrive_move_eval(hdrive_profile_kind kind, double accel_fraction, double jerk_fraction,
                      double D, double T, double t, double s[3]);

/* Peak |acceleration| and |jerk| of such a move (the jerk of the quintic is its maximum,
 * 60 D / T^3 at the ends). */
void hdrive_move_peaks(hdrive_profile_kind kind, double accel_fraction, double jerk_fraction,
                       double D, double T, double *peak_accel, double *peak_jerk);

/* q, qd, qdd (8 each, eq 23's order) of the profile at time t; any output may be NULL. */
void hdrive_profile_eval(const hdrive_profile *p, double t, double q[HDRIVE_NQ],
                         double qd[HDRIVE_NQ], double qdd[HDRIVE_NQ]);

/* ---- loads along the profile (hdrive_actuators.c) ---------------------------------------- */

/* A 6-DOF force-torque sensor fixed to the platform: origin and orientation (Tait-Bryan
 * angles, the same convention as the joints) in platform body coordinates. */
typedef struct hdrive_sensor {
    double pos[3];
    double tait_bryan[3];
} hdrive_sensor;

/* Default sensor: 50 mm below the platform's geometric centre, axes aligned with the
 * platform's (assumed; the paper's sensor sits under the base plate, Fig 5). */
void hdrive_sensor_default(hdrive_sensor *s);

/* Everything computed at one instant. */
typedef struct hdrive_sample {
    double t;
    double q[HDRIVE_NQ], qd[HDRIVE_NQ], qdd[HDRIVE_NQ];
    double lambda[HDRIVE_NQ];  /* generalised constraint forces, eq 16 with W = I, no friction:
                                  platform entries conjugate to x, y, z and the Tait-Bryan
                                  rates, then beam force and arm torque */
    double wrench[6];   /* bearing wrench [T; F]: bearings -> platform, world axes, about the
                           platform's geometric centre */
    double sensor[6];   /* sensor wrench [T; F]: platform -> sensor, sensor axes, about the
                           sensor's origin (= -wrench, moved and rotated) */
    double n_lin;       /* normal load of the beam's guides from its joint wrench [N]
                           (mbd_joint_normal_load, moment arm lin_guide_spacing) */
    double f_lin;       /* total linear actuator force (both legs), friction included [N] */
    double f_leg[2];    /* per leg: legs at x = +lin_leg_offset and x = -lin_leg_offset */
    double t_rot;       /* rotary motor torque, friction included [N m] */
    double i_lin;       /* current of each linear actuator [A] */
    double i_rot;       /* rotary motor current [A] */
    double power;       /* electrical input of all three motors [W] (mbd_actuator_outputs) */
    double tool[3];     /* the tool point in the world [m] */
} hdrive_sample;

/* Coulomb friction smoothed near zero velocity: c tanh(v / v_s); v_s <= 0 gives c sign(v). */
double hdrive_friction(double coulomb, double v, double v_s);

/* Per-leg forces from the total force and the yaw torque (about the beam's e3) the legs
 * must produce: legs at x = +-d along the beam give F/2 + T/(2d) and F/2 - T/(2d).
 * The single-force model of the paper lets the beam's guides carry every torque, so the
 * demo passes yaw = 0 and each leg carries half (issue 6 computes the real split). */
void hdrive_leg_forces(double f_total, double yaw, double offset, double legs[2]);

/* The library's models of the H-drive's drives: friction per body (platform none; beam
 * Coulomb lin_friction plus lin_friction_mu times the guides' normal load, moment arm
 * lin_guide_spacing; arm Coulomb rot_friction; all smoothed by friction_smoothing_velocity)
 * and actuators per DOF (platform none; beam lin_actuator_count direct linear motors of
 * lin_motor_constant; arm one direct rotary motor of rot_motor_constant). The moving parts
 * of the motors are parts of the bodies, so no rotor inertia is reflected. */
void hdrive_friction_params(const hdrive_params *p, mbd_friction_params fp[3]);
void hdrive_actuator_models(const hdrive_params *p, mbd_actuator act[HDRIVE_NQ]);

/* Currents from loads through the actuator models: per linear actuator I = F / (count K),
 * rotary I = T / K. */
double hdrive_linear_current(const hdrive_params *p, double f_total);
double hdrive_rotary_current(const hdrive_params *p, double torque);

/* The sensor's reading of a bearing wrench w (see the top of this file), given the
 * platform's pose R (platform axes in world, row-major) and the sensor's mounting. */
void hdrive_sensor_wrench(const hdrive_sensor *s, const double R[9], const double w[6],
                          double reading[6]);

/* Inverse dynamics at one instant: fills *out from t, q, qd, qdd (the platform held on its
 * trajectory, every coordinate prescribed). Returns an mbd status (negative on failure). */
int hdrive_evaluate(const hdrive_params *p, const mbd_model *model, mbd_data *data,
                    const hdrive_sensor *sensor, double t, const double q[HDRIVE_NQ],
                    const double qd[HDRIVE_NQ], const double qdd[HDRIVE_NQ],
                    hdrive_sample *out);

/* The constant friction of hdrive_evaluate (lin_friction_mu = 0), written instead as
 * internal load pairs for mbd_inverse_dynamics: the linear friction on the beam and its
 * reaction on the platform (through the beam's origin), the rotary friction torque on the
 * arm and its reaction on the beam. Needs the poses for q: calls mbd_kinematics. Writes 4
 * loads; returns an mbd status. Used to show that friction leaves the platform wrench alone. */
int hdrive_friction_loads(const hdrive_params *p, const mbd_model *model, mbd_data *data,
                          const double q[HDRIVE_NQ], const double qd[HDRIVE_NQ],
                          mbd_load loads[4]);

/* Evaluates n >= 2 samples evenly spaced over the profile, t_k = k T / (n - 1). */
int hdrive_run(const hdrive_params *p, const mbd_model *model, mbd_data *data,
               const hdrive_profile *prof, const hdrive_sensor *sensor, size_t n,
               hdrive_sample *samples);

/* Peak and continuous (RMS over the profile, trapezoidal rule in time) loads and currents. */
typedef struct hdrive_load_stats {
    double lin_force_peak, lin_force_rms;     /* per linear actuator [N] */
    double lin_current_peak, lin_current_rms; /* per linear actuator [A] */
    double rot_torque_peak, rot_torque_rms;   /* [N m] */
    double rot_current_peak, rot_current_rms; /* [A] */
    double wrench_peak[6];                    /* max |bearing wrench| per component */
    double sensor_peak[6];                    /* max |sensor wrench| per component */
} hdrive_load_stats;

/* RMS of n >= 1 values spaced evenly in time (trapezoidal rule; one value: its magnitude). */
double hdrive_rms(const double *x, size_t n, size_t stride);
void hdrive_load_stats_compute(const hdrive_params *p, const hdrive_sample *s, size_t n,
                               hdrive_load_stats *st);

/* One row of the limit table: value against the Table I limit. */
typedef struct hdrive_limit_check {
    const char *name;
    const char *unit;
    double value, limit;
    double margin;      /* limit - value */
    int pass;           /* value <= limit */
} hdrive_limit_check;

enum { HDRIVE_NCHECKS = 6 };
/* Fills the six checks (linear peak and continuous current, continuous force per actuator,
 * rotary peak and continuous current, continuous torque); returns how many fail. */
int hdrive_limit_checks(const hdrive_params *p, const hdrive_load_stats *st,
                        hdrive_limit_check checks[HDRIVE_NCHECKS]);
void hdrive_print_limit_table(FILE *f, const hdrive_limit_check *checks, int n);

/* ---- filter and output (hdrive_filter.c) ------------------------------------------------- */

/* One second-order section, transposed direct form II. */
typedef struct hdrive_biquad {
    double b0, b1, b2, a1, a2;
    double z1, z2;
} hdrive_biquad;

/* 4th-order Butterworth low-pass: two biquads in cascade. */
typedef struct hdrive_lowpass {
    hdrive_biquad sec[2];
} hdrive_lowpass;

/* Designs the filter by the bilinear transform with the cutoff prewarped, so the digital
 * filter is -3 dB exactly at cutoff_hz. Needs 0 < cutoff_hz < sample_hz / 2; returns -1
 * otherwise. The state is zeroed. */
int hdrive_lowpass_design(hdrive_lowpass *f, double cutoff_hz, double sample_hz);
/* Sets the state to the steady state of a constant input x0 (no start-up transient). */
void hdrive_lowpass_reset(hdrive_lowpass *f, double x0);
double hdrive_lowpass_step(hdrive_lowpass *f, double x);
/* |H(e^{j 2 pi f / fs})| of the designed filter (from its coefficients). */
double hdrive_lowpass_gain(const hdrive_lowpass *f, double freq_hz, double sample_hz);
/* Filters n values x[0], x[stride], ... in place, causally, from the steady state of x[0]. */
void hdrive_lowpass_apply(hdrive_lowpass *f, double *x, size_t n, size_t stride);

/* Low-passes the bearing and sensor wrench of n samples (fs = (n-1)/duration) in place.
 * Actuator loads and currents are left as computed: they are what the motors deliver. */
int hdrive_filter_samples(hdrive_sample *s, size_t n, double cutoff_hz, double sample_hz);

/* CSV columns of a sample row, in order; names[i] for i < hdrive_csv_ncols(). */
int hdrive_csv_ncols(void);
const char *hdrive_csv_name(int col);
/* Index of a named column, or -1. */
int hdrive_csv_find(const char *name);
/* The row of one sample (hdrive_csv_ncols() values). */
void hdrive_csv_row(const hdrive_sample *s, double *row);

/* Writes a CSV file (header line, then one line per row, %.12g) to a temporary file in the
 * same directory and renames it over path: the file is complete or absent. Returns 0, or
 * -1 with errno set and nothing left behind. */
int hdrive_write_csv(const char *path, const char *const *names, int ncols,
                     const double *rows, size_t nrows);
/* The samples as CSV with the columns above. */
int hdrive_write_samples_csv(const char *path, const hdrive_sample *s, size_t n);

#endif /* HDRIVE_DEMO_H */
