/*
 * identify - identifying the H-drive's manipulator (beam and arm) from measurements, as a
 * user with a real machine would: the platform levitates and moves a little, the beam and
 * the arm follow an excitation trajectory, a six-axis wrench measurement of what the
 * manipulator takes from the platform and the two motor forces are recorded at 1 kHz with
 * noise, and the inertial parameters are identified from each record separately
 * (mbd_regressor, mbd_base_parameters, mbd_identify). The identified models then predict
 * the disturbance wrench on a fresh trajectory, against the true one.
 *
 * The "true" machine is the library's H-drive model (examples/hdrive); its manipulator's
 * parameters are what is identified, starting from a prior 20 % off (a CAD estimate).
 * Wrenches are [torque; force], world axes, about the world origin (the platform's centre
 * at rest); the measured wrench is the one the platform applies to the beam.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/example_io.h"
#include "hdrive/hdrive.h"
#include "hdrive/hdrive_demo.h"
#include "mbd.h"
#include "mbd_derivatives.h"

#define RATE_HZ 1000.0
#define DURATION_S 10.0
#define NPAR 20   /* beam and arm, ten each */
#define NHARM 5
/* the prior: a CAD estimate 20 % heavy, trusted to 30 % (one standard deviation) */
#define PRIOR_BIAS 1.2
#define PRIOR_STD 0.3
#define PI 3.14159265358979323846

/* ---- trajectories: a platform sway and finite Fourier series for the two axes ---- */

typedef struct trajectory {
    double f0;                       /* fundamental [Hz]: periodic over 1 / f0 */
    double a[2][NHARM], b[2][NHARM]; /* y_LM [m], phi_RM [rad]: sum a sin + b cos */
    double sway_amp[6], sway_freq[6];
} trajectory;

static void trajectory_eval(const trajectory *tr, double t, double q[8], double qd[8],
                            double qdd[8])
{
    memset(q, 0, 8 * sizeof *q);
    memset(qd, 0, 8 * sizeof *qd);
    memset(qdd, 0, 8 * sizeof *qdd);
    for (int i = 0; i < 6; i++) {   /* the levitated platform's small motion */
        double w = 2.0 * PI * tr->sway_freq[i], A = tr->sway_amp[i];
        q[i] = A * sin(w * t);
        qd[i] = A * w * cos(w * t);
        qdd[i] = -A * w * w * sin(w * t);
    }
    for (int axis = 0; axis < 2; axis++)
        for (int k = 0; k < NHARM; k++) {
            double w = 2.0 * PI * tr->f0 * (k + 1), s = sin(w * t), c = cos(w * t);
            double A = tr->a[axis][k], B = tr->b[axis][k];
            q[6 + axis] += A * s + B * c;
            qd[6 + axis] += w * (A * c - B * s);
            qdd[6 + axis] += -w * w * (A * s + B * c);
        }
}

/* coefficients falling with the harmonic's number, scaled to peak amplitudes amp_y, amp_phi */
static void trajectory_make(trajectory *tr, double f0, unsigned seed, double amp_y,
                            double amp_phi)
{
    memset(tr, 0, sizeof *tr);
    tr->f0 = f0;
    const double sway_freq[6] = { 0.7, 0.9, 1.3, 1.1, 1.7, 0.5 };
    for (int i = 0; i < 6; i++) {
        tr->sway_amp[i] = i < 3 ? 1e-3 : 1e-3;   /* 1 mm and 1 mrad, as the levitation holds */
        tr->sway_freq[i] = sway_freq[i] * (1.0 + 0.05 * (seed % 3));
    }
    for (int axis = 0; axis < 2; axis++) {
        double sum = 0.0;
        for (int k = 0; k < NHARM; k++) {
            seed = seed * 1103515245u + 12345u;
            double u = ((seed >> 8) & 0xffff) / 65535.0;
            seed = seed * 1103515245u + 12345u;
            double v = ((seed >> 8) & 0xffff) / 65535.0;
            tr->a[axis][k] = (u - 0.5) / (k + 1);
            tr->b[axis][k] = (v - 0.5) / (k + 1);
            sum += fabs(tr->a[axis][k]) + fabs(tr->b[axis][k]);
        }
        double scale = (axis ? amp_phi : amp_y) / sum;   /* the peak stays below amp */
        for (int k = 0; k < NHARM; k++) {
            tr->a[axis][k] *= scale;
            tr->b[axis][k] *= scale;
        }
    }
}

/* ---- noise ---- */

static unsigned noise_state = 12345u;
static double gauss(void)
{
    double u1, u2;
    do {
        noise_state = noise_state * 1664525u + 1013904223u;
        u1 = (noise_state + 0.5) / 4294967296.0;
        noise_state = noise_state * 1664525u + 1013904223u;
        u2 = (noise_state + 0.5) / 4294967296.0;
    } while (u1 <= 0.0);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * PI * u2);
}

/* ---- the record: regressor rows and true measurements at every sample ---- */

typedef struct record {
    int n;                /* samples */
    double *Ww, *yw;      /* 6 rows per sample: the wrench */
    double *Wm, *ym;      /* 2 rows per sample: the motor forces (y_LM's N, phi_RM's N m) */
    double range[8];      /* each channel's max - min (wrench 0-5, motors 6-7) */
} record;

static int record_make(const mbd_model *m, mbd_data *d, const trajectory *tr, record *r)
{
    r->n = (int)(DURATION_S * RATE_HZ) + 1;
    const int np = 10 * mbd_model_body_count(m);
    r->Ww = calloc((size_t)r->n * 6 * NPAR, sizeof *r->Ww);
    r->yw = calloc((size_t)r->n * 6, sizeof *r->yw);
    r->Wm = calloc((size_t)r->n * 2 * NPAR, sizeof *r->Wm);
    r->ym = calloc((size_t)r->n * 2, sizeof *r->ym);
    double *Y = calloc((size_t)8 * np, sizeof *Y), *Yb = calloc((size_t)6 * np, sizeof *Yb);
    if (!r->Ww || !r->yw || !r->Wm || !r->ym || !Y || !Yb) {
        free(Y);
        free(Yb);
        return -1;
    }
    double lo[8], hi[8];
    for (int c = 0; c < 8; c++) {
        lo[c] = INFINITY;
        hi[c] = -INFINITY;
    }
    static const double origin[3] = { 0, 0, 0 };
    for (int s = 0; s < r->n; s++) {
        double q[8], qd[8], qdd[8], tau[8], w[6];
        trajectory_eval(tr, s / RATE_HZ, q, qd, qdd);
        if (mbd_regressor(m, d, q, qd, qdd, Y, Yb) < 0 ||
            mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, tau) < 0 ||
            mbd_joint_wrench(m, d, HDRIVE_BEAM, MBD_AXES_WORLD, origin, w) < 0) {
            free(Y);
            free(Yb);
            return -1;
        }
        for (int k = 0; k < 6; k++) {   /* the manipulator's columns: bodies 1 and 2 */
            memcpy(r->Ww + ((size_t)6 * s + k) * NPAR, Yb + (size_t)k * np + 10, NPAR * sizeof *Y);
            r->yw[6 * s + k] = w[k];
        }
        for (int k = 0; k < 2; k++) {
            memcpy(r->Wm + ((size_t)2 * s + k) * NPAR, Y + (size_t)(6 + k) * np + 10,
                   NPAR * sizeof *Y);
            r->ym[2 * s + k] = tau[6 + k];
        }
        for (int c = 0; c < 8; c++) {
            double x = c < 6 ? w[c] : tau[c];
            lo[c] = fmin(lo[c], x);
            hi[c] = fmax(hi[c], x);
        }
    }
    for (int c = 0; c < 8; c++)
        r->range[c] = hi[c] - lo[c];
    free(Y);
    free(Yb);
    return 0;
}

static void record_free(record *r)
{
    free(r->Ww);
    free(r->yw);
    free(r->Wm);
    free(r->ym);
}

/* ---- one identification ---- */

typedef struct fit {
    int rank, ind[NPAR];
    double K[NPAR * NPAR], beta[NPAR], truth[NPAR], pi[NPAR], sd[NPAR];
    mbd_identification rep;
    int status;
} fit;

/* noise of `level` times each channel's range on the measurements, weights 1 / sigma^2 */
static int identify(const record *r, int from_wrench, double level, const double *truth_pi,
                    const double *prior, fit *f)
{
    const int per = from_wrench ? 6 : 2, rows = per * r->n;
    const double *W = from_wrench ? r->Ww : r->Wm, *y0 = from_wrench ? r->yw : r->ym;
    double *y = malloc((size_t)rows * sizeof *y), *wt = malloc((size_t)rows * sizeof *wt);
    if (!y || !wt) {
        free(y);
        free(wt);
        return -1;
    }
    for (int i = 0; i < rows; i++) {
        int ch = from_wrench ? i % 6 : 6 + i % 2;
        double sigma = level * r->range[ch];
        y[i] = y0[i] + sigma * gauss();
        wt[i] = sigma > 0.0 ? 1.0 / (sigma * sigma) : 1.0;
    }
    int rc = mbd_base_parameters(W, rows, NPAR, 0.0, &f->rank, f->ind, f->K);
    memset(&f->rep, 0, sizeof f->rep);
    f->rep.std_dev = f->sd;
    f->rep.prior_std = level > 0.0 ? PRIOR_STD : 0.0;   /* exact data need no prior */
    if (rc >= 0)
        rc = mbd_identify(W, y, wt, rows, NPAR, f->K, f->ind, f->rank, prior, f->beta, f->pi,
                          &f->rep);
    f->status = rc;
    for (int i = 0; rc >= 0 && i < f->rank; i++) {
        f->truth[i] = 0.0;
        for (int j = 0; j < NPAR; j++)
            f->truth[i] += f->K[i * NPAR + j] * truth_pi[j];
    }
    free(y);
    free(wt);
    return rc < 0 ? -1 : 0;
}

/* a base parameter's description: its leading parameter and what is lumped into it */
static void describe(const fit *f, int i, char *buf, size_t len)
{
    static const char *names[10] = { "m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Ixz", "Iyy",
                                     "Iyz", "Izz" };
    static const char *bodies[2] = { "beam", "arm" };
    int lead = f->ind[i], used = 0;
    used += snprintf(buf + used, len - used, "%s.%s", bodies[lead / 10], names[lead % 10]);
    int extra = 0;
    for (int j = 0; j < NPAR; j++)
        if (j != lead && f->K[i * NPAR + j] != 0.0)
            extra++;
    if (extra && used < (int)len)
        snprintf(buf + used, len - used, " + %d more", extra);
}

static double rel_err(double est, double truth)
{
    return fabs(est - truth) / fmax(fabs(truth), 1e-12);
}

static void print_fit(const char *title, const fit *f)
{
    printf("\n%s: %d base parameters, condition number %.1f, weighted residual %.3g\n", title,
           f->rank, f->rep.condition, f->rep.residual_rms);
    printf("  %-26s %14s %14s %10s %10s\n", "base parameter", "true", "identified",
           "rel. error", "rel. std");
    for (int i = 0; i < f->rank; i++) {
        char name[64];
        describe(f, i, name, sizeof name);
        printf("  %-26s %14.6g %14.6g %10.2e %10.2e\n", name, f->truth[i], f->beta[i],
               rel_err(f->beta[i], f->truth[i]), f->sd[i] / fmax(fabs(f->beta[i]), 1e-300));
    }
    if (f->rep.physical)
        printf("  physical: yes (smallest pseudo-inertia eigenvalue %.3g kg m^2)\n",
               f->rep.min_eigenvalue);
    else
        printf("  physical: no, smallest pseudo-inertia eigenvalue %.3g kg m^2 (body %s); "
               "projected, moving the base parameters by %.2e relative\n",
               f->rep.min_eigenvalue, f->rep.worst_body == 0 ? "beam" : "arm",
               f->rep.base_mismatch);
}

/* the true model's parameters with the manipulator's replaced */
static int model_with(const mbd_model *truth, const double *manip, mbd_model **out)
{
    double pi[30];
    mbd_model_parameters(truth, pi);
    memcpy(pi + 10, manip, NPAR * sizeof *pi);
    return mbd_model_with_parameters(truth, pi, out);
}

static void usage(FILE *f)
{
    fputs("usage: identify [--noise FRACTION] [--out DIR] [--no-plots] [--help]\n"
          "Identifies the H-drive manipulator's inertial parameters from a noisy platform\n"
          "wrench and, separately, from noisy motor forces, and predicts the disturbance\n"
          "wrench on a fresh trajectory with each identified model.\n"
          "  --noise FRACTION   measurement noise, standard deviation as a fraction of each\n"
          "                     channel's range (default 0.01)\n"
          "  --out DIR          output directory (default build/identify_out)\n"
          "  --no-plots         do not run gnuplot\n"
          "Writes DIR/prediction.csv and DIR/noise.csv (and PNG plots with gnuplot).\n",
          f);
}

/* writes to path.tmp, renamed when complete */
static FILE *open_tmp(const char *dir, const char *name, char *path, size_t len)
{
    snprintf(path, len, "%s/%s.tmp", dir, name);
    return fopen(path, "w");
}

static int close_tmp(FILE *f, const char *dir, const char *name, const char *tmp)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (fclose(f) != 0 || rename(tmp, path) != 0) {
        remove(tmp);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    double noise = 0.01;
    const char *out = "build/identify_out";
    int plots = 1;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--noise") == 0 && i + 1 < argc &&
                   ex_parse_double(argv[i + 1], &noise) == 0 && noise >= 0.0 && noise < 1.0) {
            i++;
        } else if (strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
            out = argv[++i];
        } else if (strcmp(argv[i], "--no-plots") == 0) {
            plots = 0;
        } else {
            fprintf(stderr, "identify: bad argument '%s'\n", argv[i]);
            usage(stderr);
            return 2;
        }
    }
    hdrive_params hp;
    hdrive_default_params(&hp);
    mbd_model *m = NULL;
    if (hdrive_build_model(&hp, &m) < 0) {
        fprintf(stderr, "identify: %s\n", mbd_last_message());
        return 1;
    }
    mbd_data *d = mbd_data_create(m);
    double pi_all[30], truth[NPAR], prior[NPAR];
    mbd_model_parameters(m, pi_all);
    memcpy(truth, pi_all + 10, sizeof truth);
    for (int j = 0; j < NPAR; j++)
        prior[j] = PRIOR_BIAS * truth[j];

    /* excitation: 0.4 Hz fundamental, five harmonics, beam within +-50 mm, arm +-2 rad */
    trajectory ex, fresh;
    trajectory_make(&ex, 0.4, 7u, 0.05, 2.0);
    trajectory_make(&fresh, 0.3, 99u, 0.04, 1.5);
    record rec, rec2;
    if (!d || record_make(m, d, &ex, &rec) != 0 || record_make(m, d, &fresh, &rec2) != 0) {
        fprintf(stderr, "identify: setting up the records failed: %s\n", mbd_last_message());
        return 1;
    }
    printf("H-drive identification: %d samples at %.0f Hz over %.0f s; noise %.2g %% of each "
           "channel's range\n", rec.n, RATE_HZ, DURATION_S, 100.0 * noise);
    printf("ranges: wrench %.3g %.3g %.3g N m, %.3g %.3g %.3g N; motors %.3g N, %.3g N m\n",
           rec.range[0], rec.range[1], rec.range[2], rec.range[3], rec.range[4], rec.range[5],
           rec.range[6], rec.range[7]);

    fit fw, fm;
    if (identify(&rec, 1, noise, truth, prior, &fw) != 0 ||
        identify(&rec, 0, noise, truth, prior, &fm) != 0) {
        fprintf(stderr, "identify: %s\n", mbd_last_message());
        return 1;
    }
    print_fit("from the platform wrench", &fw);
    print_fit("from the motor forces", &fm);

    /* prediction of the disturbance wrench on the fresh trajectory */
    mbd_model *mw = NULL, *mm = NULL;
    if (model_with(m, fw.pi, &mw) < 0 || model_with(m, fm.pi, &mm) < 0) {
        fprintf(stderr, "identify: building the identified models: %s\n", mbd_last_message());
        return 1;
    }
    mbd_data *dw = mbd_data_create(mw), *dm = mbd_data_create(mm);
    if (ex_make_dirs(out) != 0) {
        fprintf(stderr, "identify: cannot create '%s': %s\n", out, strerror(errno));
        return 1;
    }
    char tmp[1024];
    FILE *csv = open_tmp(out, "prediction.csv", tmp, sizeof tmp);
    if (!csv) {
        fprintf(stderr, "identify: cannot write in '%s': %s\n", out, strerror(errno));
        return 1;
    }
    fprintf(csv, "t,true.tx,true.ty,true.tz,true.fx,true.fy,true.fz,"
                 "measured.tx,measured.ty,measured.tz,measured.fx,measured.fy,measured.fz,"
                 "wrench_id.tx,wrench_id.ty,wrench_id.tz,wrench_id.fx,wrench_id.fy,wrench_id.fz,"
                 "motor_id.tx,motor_id.ty,motor_id.tz,motor_id.fx,motor_id.fy,motor_id.fz\n");
    double se[2][2] = { { 0 } };   /* [model][torque, force] */
    static const double origin[3] = { 0, 0, 0 };
    for (int s = 0; s < rec2.n; s++) {
        double q[8], qd[8], qdd[8], tau[8], pw[6], pm[6];
        const double *tw = rec2.yw + 6 * s;
        trajectory_eval(&fresh, s / RATE_HZ, q, qd, qdd);
        mbd_inverse_dynamics(mw, dw, q, qd, qdd, NULL, 0, tau);
        mbd_joint_wrench(mw, dw, HDRIVE_BEAM, MBD_AXES_WORLD, origin, pw);
        mbd_inverse_dynamics(mm, dm, q, qd, qdd, NULL, 0, tau);
        mbd_joint_wrench(mm, dm, HDRIVE_BEAM, MBD_AXES_WORLD, origin, pm);
        fprintf(csv, "%.4f", s / RATE_HZ);
        for (int k = 0; k < 6; k++)
            fprintf(csv, ",%.6g", tw[k]);
        for (int k = 0; k < 6; k++)
            fprintf(csv, ",%.6g", tw[k] + noise * rec2.range[k] * gauss());
        for (int k = 0; k < 6; k++)
            fprintf(csv, ",%.6g", pw[k]);
        for (int k = 0; k < 6; k++)
            fprintf(csv, ",%.6g", pm[k]);
        fputc('\n', csv);
        for (int k = 0; k < 6; k++) {
            se[0][k / 3] += (pw[k] - tw[k]) * (pw[k] - tw[k]);
            se[1][k / 3] += (pm[k] - tw[k]) * (pm[k] - tw[k]);
        }
    }
    if (close_tmp(csv, out, "prediction.csv", tmp) != 0) {
        fprintf(stderr, "identify: writing prediction.csv failed\n");
        return 1;
    }
    const double nn = 3.0 * rec2.n;
    printf("\nprediction on a fresh trajectory (%d samples), RMS error of the disturbance "
           "wrench (per component):\n", rec2.n);
    printf("  identified from the wrench: %.3g N m, %.3g N\n", sqrt(se[0][0] / nn),
           sqrt(se[0][1] / nn));
    printf("  identified from the motors: %.3g N m, %.3g N (the motor forces determine fewer "
           "combinations, some only weakly: see rel. std)\n",
           sqrt(se[1][0] / nn), sqrt(se[1][1] / nn));

    /* parameter errors against the noise level */
    csv = open_tmp(out, "noise.csv", tmp, sizeof tmp);
    if (!csv) {
        fprintf(stderr, "identify: cannot write in '%s': %s\n", out, strerror(errno));
        return 1;
    }
    fprintf(csv, "noise,wrench_median,wrench_worst_sigmas,motor_median,motor_worst_sigmas\n");
    printf("\nbase-parameter errors against noise: median relative error, and the worst error "
           "in standard deviations (about 3 when the errors are the noise's):\n");
    printf("  %8s %12s %12s %12s %12s\n", "noise", "wrench med", "wrench sd", "motor med",
           "motor sd");
    const double levels[6] = { 0.0, 0.001, 0.003, 0.01, 0.03, 0.1 };
    for (int l = 0; l < 6; l++) {
        fit a, b;
        if (identify(&rec, 1, levels[l], truth, prior, &a) != 0 ||
            identify(&rec, 0, levels[l], truth, prior, &b) != 0)
            break;
        double st[2][2];
        for (int which = 0; which < 2; which++) {
            const fit *f = which ? &b : &a;
            double e[NPAR], worst = 0.0;
            for (int i = 0; i < f->rank; i++) {
                e[i] = rel_err(f->beta[i], f->truth[i]);
                if (f->sd[i] > 0.0)
                    worst = fmax(worst, fabs(f->beta[i] - f->truth[i]) / f->sd[i]);
            }
            for (int i = 1; i < f->rank; i++)   /* insertion sort: tiny */
                for (int j = i; j > 0 && e[j] < e[j - 1]; j--) {
                    double t = e[j]; e[j] = e[j - 1]; e[j - 1] = t;
                }
            st[which][0] = e[f->rank / 2];
            st[which][1] = worst;
        }
        if (levels[l] == 0.0)   /* no noise: the deviations are rounding's */
            printf("  %8.3g %12.2e %12s %12.2e %12s\n", levels[l], st[0][0], "-", st[1][0], "-");
        else
            printf("  %8.3g %12.2e %12.2f %12.2e %12.2f\n", levels[l], st[0][0], st[0][1],
                   st[1][0], st[1][1]);
        fprintf(csv, "%g,%.6g,%.6g,%.6g,%.6g\n", levels[l], st[0][0], st[0][1], st[1][0],
                st[1][1]);
    }
    if (close_tmp(csv, out, "noise.csv", tmp) != 0) {
        fprintf(stderr, "identify: writing noise.csv failed\n");
        return 1;
    }
    printf("\nwrote %s/prediction.csv and %s/noise.csv\n", out, out);
    if (plots) {
        FILE *gp = open_tmp(out, "identify.gp", tmp, sizeof tmp);
        if (gp) {
            fputs("# gnuplot script written by build/examples/identify; run it in this "
                  "directory\nset datafile separator ','\nset terminal pngcairo size 1000,700\n"
                  "set output 'prediction.png'\nset multiplot layout 2,1\n"
                  "set ylabel 'F_y [N]'\nplot 'prediction.csv' u 1:12 w l lc rgb '#bbbbbb' "
                  "t 'measured', '' u 1:6 w l lw 2 t 'true', '' u 1:18 w l t 'identified "
                  "from wrench', '' u 1:24 w l t 'identified from motors'\n"
                  "set ylabel 'T_z [N m]'\nset xlabel 't [s]'\nplot 'prediction.csv' u 1:10 w "
                  "l lc rgb '#bbbbbb' t 'measured', '' u 1:4 w l lw 2 t 'true', '' u 1:16 w l "
                  "t 'identified from wrench', '' u 1:22 w l t 'identified from motors'\n"
                  "unset multiplot\nset output 'noise.png'\nset logscale xy\n"
                  "set xlabel 'noise (fraction of range)'\n"
                  "set ylabel 'median relative error of the base parameters'\n"
                  "plot 'noise.csv' every ::2 u 1:2 w lp t 'from the wrench', '' every ::2 u "
                  "1:4 w lp t 'from the motors'\n", gp);
            if (close_tmp(gp, out, "identify.gp", tmp) == 0) {
                int g = ex_run_gnuplot(out, "identify.gp");
                if (g == 0)
                    printf("wrote %s/prediction.png and %s/noise.png\n", out, out);
                else if (g == 1)
                    printf("plots: skipped, gnuplot not found\n");
                else
                    fprintf(stderr, "identify: gnuplot failed\n");
            }
        }
    }
    mbd_data_free(dw);
    mbd_data_free(dm);
    mbd_model_free(mw);
    mbd_model_free(mm);
    record_free(&rec);
    record_free(&rec2);
    mbd_data_free(d);
    mbd_model_free(m);
    return 0;
}
