/* hdrive_identify.c - the H-drive manipulator's identification (hdrive_identify.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "identify/hdrive_identify.h"

#define PI 3.14159265358979323846

/* ---- trajectories: a platform sway and finite Fourier series for the two axes ---- */


void hid_trajectory_eval(const hid_trajectory *tr, double t, double q[8], double qd[8],
                            double qdd[8])
{
    memset(q, 0, 8 * sizeof *q);
    memset(qd, 0, 8 * sizeof *qd);
    memset(qdd, 0, 8 * sizeof *qdd);
    for (int i = 0; i < 6; i++) {   /* the levitated platform's small motion */
        double w = 2.0 * HID_PI * tr->sway_freq[i], A = tr->sway_amp[i];
        q[i] = A * sin(w * t);
        qd[i] = A * w * cos(w * t);
        qdd[i] = -A * w * w * sin(w * t);
    }
    for (int axis = 0; axis < 2; axis++)
        for (int k = 0; k < HID_NHARM; k++) {
            double w = 2.0 * HID_PI * tr->f0 * (k + 1), s = sin(w * t), c = cos(w * t);
            double A = tr->a[axis][k], B = tr->b[axis][k];
            q[6 + axis] += A * s + B * c;
            qd[6 + axis] += w * (A * c - B * s);
            qdd[6 + axis] += -w * w * (A * s + B * c);
        }
}

/* coefficients falling with the harmonic's number, scaled to peak amplitudes amp_y, amp_phi */
void hid_trajectory_make(hid_trajectory *tr, double f0, unsigned seed, double amp_y,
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
        for (int k = 0; k < HID_NHARM; k++) {
            seed = seed * 1103515245u + 12345u;
            double u = ((seed >> 8) & 0xffff) / 65535.0;
            seed = seed * 1103515245u + 12345u;
            double v = ((seed >> 8) & 0xffff) / 65535.0;
            tr->a[axis][k] = (u - 0.5) / (k + 1);
            tr->b[axis][k] = (v - 0.5) / (k + 1);
            sum += fabs(tr->a[axis][k]) + fabs(tr->b[axis][k]);
        }
        double scale = (axis ? amp_phi : amp_y) / sum;   /* the peak stays below amp */
        for (int k = 0; k < HID_NHARM; k++) {
            tr->a[axis][k] *= scale;
            tr->b[axis][k] *= scale;
        }
    }
}

/* ---- noise ---- */

double hid_gauss(unsigned *state)
{
    double u1, u2;
    do {
        *state = *state * 1664525u + 1013904223u;
        u1 = (*state + 0.5) / 4294967296.0;
        *state = *state * 1664525u + 1013904223u;
        u2 = (*state + 0.5) / 4294967296.0;
    } while (u1 <= 0.0);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * HID_PI * u2);
}

/* ---- the hid_record: regressor rows and true measurements at every sample ---- */


int hid_record_make(const mbd_model *m, mbd_data *d, const hid_trajectory *tr, hid_record *r)
{
    r->n = (int)(HID_DURATION_S * HID_RATE_HZ) + 1;
    const int np = 10 * mbd_model_body_count(m);
    r->Ww = calloc((size_t)r->n * 6 * HID_NPAR, sizeof *r->Ww);
    r->yw = calloc((size_t)r->n * 6, sizeof *r->yw);
    r->Wm = calloc((size_t)r->n * 2 * HID_NPAR, sizeof *r->Wm);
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
        hid_trajectory_eval(tr, s / HID_RATE_HZ, q, qd, qdd);
        if (mbd_regressor(m, d, q, qd, qdd, Y, Yb) < 0 ||
            mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, tau) < 0 ||
            mbd_joint_wrench(m, d, HDRIVE_BEAM, MBD_AXES_WORLD, origin, w) < 0) {
            free(Y);
            free(Yb);
            return -1;
        }
        for (int k = 0; k < 6; k++) {   /* the manipulator's columns: bodies 1 and 2 */
            memcpy(r->Ww + ((size_t)6 * s + k) * HID_NPAR, Yb + (size_t)k * np + 10, HID_NPAR * sizeof *Y);
            r->yw[6 * s + k] = w[k];
        }
        for (int k = 0; k < 2; k++) {
            memcpy(r->Wm + ((size_t)2 * s + k) * HID_NPAR, Y + (size_t)(6 + k) * np + 10,
                   HID_NPAR * sizeof *Y);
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

void hid_record_free(hid_record *r)
{
    free(r->Ww);
    free(r->yw);
    free(r->Wm);
    free(r->ym);
}

/* ---- one identification ---- */


/* noise of `level` times each channel's range on the measurements, weights 1 / sigma^2 */
int hid_identify(const hid_record *r, int from_wrench, double level, const double *truth_pi,
                 const double *prior, double prior_std, unsigned *noise, hid_fit *f)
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
        y[i] = y0[i] + sigma * hid_gauss(noise);
        wt[i] = sigma > 0.0 ? 1.0 / (sigma * sigma) : 1.0;
    }
    int rc = mbd_base_parameters(W, rows, HID_NPAR, 0.0, &f->rank, f->ind, f->K);
    memset(&f->rep, 0, sizeof f->rep);
    f->rep.std_dev = f->sd;
    f->rep.prior_std = level > 0.0 ? prior_std : 0.0;   /* exact data need no prior */
    if (rc >= 0)
        rc = mbd_identify(W, y, wt, rows, HID_NPAR, f->K, f->ind, f->rank, prior, f->beta, f->pi,
                          &f->rep);
    f->status = rc;
    for (int i = 0; rc >= 0 && i < f->rank; i++) {
        f->truth[i] = 0.0;
        for (int j = 0; j < HID_NPAR; j++)
            f->truth[i] += f->K[i * HID_NPAR + j] * truth_pi[j];
    }
    free(y);
    free(wt);
    return rc < 0 ? -1 : 0;
}

/* a base parameter's description: its leading parameter and what is lumped into it */
void hid_describe(const hid_fit *f, int i, char *buf, size_t len)
{
    static const char *names[10] = { "m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Ixz", "Iyy",
                                     "Iyz", "Izz" };
    static const char *bodies[2] = { "beam", "arm" };
    int lead = f->ind[i], used = 0;
    used += snprintf(buf + used, len - used, "%s.%s", bodies[lead / 10], names[lead % 10]);
    int extra = 0;
    for (int j = 0; j < HID_NPAR; j++)
        if (j != lead && f->K[i * HID_NPAR + j] != 0.0)
            extra++;
    if (extra && used < (int)len)
        snprintf(buf + used, len - used, " + %d more", extra);
}

double hid_rel_err(double est, double truth)
{
    return fabs(est - truth) / fmax(fabs(truth), 1e-12);
}

void hid_print_fit(const char *title, const hid_fit *f)
{
    printf("\n%s: %d base parameters, condition number %.1f, weighted residual %.3g\n", title,
           f->rank, f->rep.condition, f->rep.residual_rms);
    printf("  %-26s %14s %14s %10s %10s\n", "base parameter", "true", "identified",
           "rel. error", "rel. std");
    for (int i = 0; i < f->rank; i++) {
        char name[64];
        hid_describe(f, i, name, sizeof name);
        printf("  %-26s %14.6g %14.6g %10.2e %10.2e\n", name, f->truth[i], f->beta[i],
               hid_rel_err(f->beta[i], f->truth[i]), f->sd[i] / fmax(fabs(f->beta[i]), 1e-300));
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
int hid_model_with(const mbd_model *truth, const double *manip, mbd_model **out)
{
    double pi[30];
    mbd_model_parameters(truth, pi);
    memcpy(pi + 10, manip, HID_NPAR * sizeof *pi);
    return mbd_model_with_parameters(truth, pi, out);
}

int hid_identified_model(const hdrive_params *p, double noise, int from_wrench, unsigned seed,
                         mbd_model **out)
{
    *out = NULL;
    mbd_model *m = NULL;
    int rc = hdrive_build_model(p, &m);
    if (rc < 0)
        return rc;
    mbd_data *d = mbd_data_create(m);
    double pi[30], prior[HID_NPAR];
    mbd_model_parameters(m, pi);
    for (int j = 0; j < HID_NPAR; j++)
        prior[j] = HID_PRIOR_BIAS * pi[10 + j];
    hid_trajectory ex;
    hid_trajectory_make(&ex, HID_EXCITATION_HZ, HID_EXCITATION_SEED, HID_BEAM_AMPLITUDE,
                        HID_ARM_AMPLITUDE);
    hid_record rec;
    memset(&rec, 0, sizeof rec);
    hid_fit *f = calloc(1, sizeof *f);
    unsigned noise_state = seed;
    rc = !d || !f ? MBD_ERR_NOMEM : MBD_OK;
    if (rc == MBD_OK && hid_record_make(m, d, &ex, &rec) != 0)
        rc = MBD_ERR_NOMEM;
    if (rc == MBD_OK &&
        hid_identify(&rec, from_wrench, noise, pi + 10, prior, HID_PRIOR_STD, &noise_state, f) != 0)
        rc = f->status < 0 ? f->status : MBD_ERR_SINGULAR;
    if (rc == MBD_OK)
        rc = hid_model_with(m, f->pi, out);
    hid_record_free(&rec);
    free(f);
    mbd_data_free(d);
    mbd_model_free(m);
    return rc;
}
