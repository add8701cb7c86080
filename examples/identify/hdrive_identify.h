/*
 * hdrive_identify.h - identifying the H-drive's manipulator (beam and arm) from a recorded
 * excitation (examples/identify): trajectories, the record of regressor rows and true
 * measurements, noisy identification from the platform wrench or the motor forces, and a
 * model with the identified parameters. main.c prints and plots; other examples (the
 * levitation's feed-forward) can take an identified model from hid_identified_model.
 *
 * Wrenches are [torque; force], world axes, about the world origin; the measured wrench is
 * the one the platform applies to the beam (mbd_joint_wrench of the beam).
 */
#ifndef HDRIVE_IDENTIFY_H
#define HDRIVE_IDENTIFY_H

#include "hdrive/hdrive.h"
#include "mbd.h"
#include "mbd_derivatives.h"

#define HID_RATE_HZ 1000.0
#define HID_DURATION_S 10.0
#define HID_NPAR 20   /* beam and arm, ten each */
#define HID_NHARM 5
#define HID_PI 3.14159265358979323846
/* the prior: a CAD estimate 20 % heavy, trusted to 30 % (one standard deviation) */
#define HID_PRIOR_BIAS 1.2
#define HID_PRIOR_STD 0.3
/* the excitation: 0.4 Hz fundamental, beam within +-50 mm, arm within +-2 rad */
#define HID_EXCITATION_HZ 0.4
#define HID_EXCITATION_SEED 7u
#define HID_BEAM_AMPLITUDE 0.05
#define HID_ARM_AMPLITUDE 2.0

/* A platform sway (1 mm, 1 mrad sinusoids) and finite Fourier series for the two axes. */
typedef struct hid_trajectory {
    double f0;                               /* fundamental [Hz]: periodic over 1 / f0 */
    double a[2][HID_NHARM], b[2][HID_NHARM]; /* y_LM [m], phi_RM [rad]: sum a sin + b cos */
    double sway_amp[6], sway_freq[6];
} hid_trajectory;

/* coefficients from seed, falling with the harmonic's number, peaks below amp_y, amp_phi */
void hid_trajectory_make(hid_trajectory *tr, double f0, unsigned seed, double amp_y,
                         double amp_phi);
void hid_trajectory_eval(const hid_trajectory *tr, double t, double q[8], double qd[8],
                         double qdd[8]);

/* One standard normal number from the generator state. */
double hid_gauss(unsigned *state);

/* Regressor rows (the manipulator's 20 columns) and true measurements at every sample. */
typedef struct hid_record {
    int n;                /* samples, HID_DURATION_S at HID_RATE_HZ */
    double *Ww, *yw;      /* 6 rows per sample: the wrench */
    double *Wm, *ym;      /* 2 rows per sample: the motor forces (y_LM's N, phi_RM's N m) */
    double range[8];      /* each channel's max - min (wrench 0-5, motors 6-7) */
} hid_record;

/* 0, or -1 (out of memory or a failed call; mbd_last_message says which). */
int hid_record_make(const mbd_model *m, mbd_data *d, const hid_trajectory *tr, hid_record *r);
void hid_record_free(hid_record *r);

typedef struct hid_fit {
    int rank, ind[HID_NPAR];
    double K[HID_NPAR * HID_NPAR], beta[HID_NPAR], truth[HID_NPAR], pi[HID_NPAR], sd[HID_NPAR];
    mbd_identification rep;
    int status;
} hid_fit;

/* Noise of `level` times each channel's range added to the measurements (weights
 * 1 / sigma^2, generator state *noise), base parameters, the fit with a prior (prior_std,
 * not used for level 0), and the true base parameters K truth_pi. 0, or -1. */
int hid_identify(const hid_record *r, int from_wrench, double level, const double *truth_pi,
                 const double *prior, double prior_std, unsigned *noise, hid_fit *f);

/* Base parameter i's leading parameter and how many more it lumps ("arm.Izz + 2 more"). */
void hid_describe(const hid_fit *f, int i, char *buf, size_t len);
double hid_rel_err(double est, double truth);
void hid_print_fit(const char *title, const hid_fit *f);

/* The model truth with the manipulator's parameters replaced by manip (20). */
int hid_model_with(const mbd_model *truth, const double *manip, mbd_model **out);

/* The whole pipeline on the default H-drive p: record the default excitation, identify from
 * the wrench (from_wrench nonzero) or the motors with noise (fraction of range, generator
 * seed) and the default prior, and return the identified model in *out. An mbd status. */
int hid_identified_model(const hdrive_params *p, double noise, int from_wrench, unsigned seed,
                         mbd_model **out);

#endif
