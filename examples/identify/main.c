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
 * The pipeline is in hdrive_identify.c; this program prints, writes and plots.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/example_io.h"
#include "identify/hdrive_identify.h"

static void usage(FILE *f)
{
    fputs("usage: identify [--noise FRACTION] [--out DIR] [--no-plots] [--help]\n"
          "Identifies the H-drive manipulator's inertial parameters from a noisy platform\n"
          "wrench and, separately, from noisy motor forces, and predicts the disturbance\n"
          "wrench on a fresh hid_trajectory with each identified model.\n"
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
    unsigned noise_state = 12345u;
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
    double pi_all[30], truth[HID_NPAR], prior[HID_NPAR];
    mbd_model_parameters(m, pi_all);
    memcpy(truth, pi_all + 10, sizeof truth);
    for (int j = 0; j < HID_NPAR; j++)
        prior[j] = HID_PRIOR_BIAS * truth[j];

    /* the excitation (hdrive_identify.h) and a fresh trajectory for the prediction */
    hid_trajectory ex, fresh;
    hid_trajectory_make(&ex, HID_EXCITATION_HZ, HID_EXCITATION_SEED, HID_BEAM_AMPLITUDE,
                        HID_ARM_AMPLITUDE);
    hid_trajectory_make(&fresh, 0.3, 99u, 0.04, 1.5);
    hid_record rec, rec2;
    if (!d || hid_record_make(m, d, &ex, &rec) != 0 || hid_record_make(m, d, &fresh, &rec2) != 0) {
        fprintf(stderr, "identify: setting up the records failed: %s\n", mbd_last_message());
        return 1;
    }
    printf("H-drive identification: %d samples at %.0f Hz over %.0f s; noise %.2g %% of each "
           "channel's range\n", rec.n, HID_RATE_HZ, HID_DURATION_S, 100.0 * noise);
    printf("ranges: wrench %.3g %.3g %.3g N m, %.3g %.3g %.3g N; motors %.3g N, %.3g N m\n",
           rec.range[0], rec.range[1], rec.range[2], rec.range[3], rec.range[4], rec.range[5],
           rec.range[6], rec.range[7]);

    hid_fit fw, fm;
    if (hid_identify(&rec, 1, noise, truth, prior, HID_PRIOR_STD, &noise_state, &fw) != 0 ||
        hid_identify(&rec, 0, noise, truth, prior, HID_PRIOR_STD, &noise_state, &fm) != 0) {
        fprintf(stderr, "identify: %s\n", mbd_last_message());
        return 1;
    }
    hid_print_fit("from the platform wrench", &fw);
    hid_print_fit("from the motor forces", &fm);

    /* prediction of the disturbance wrench on the fresh hid_trajectory */
    mbd_model *mw = NULL, *mm = NULL;
    if (hid_model_with(m, fw.pi, &mw) < 0 || hid_model_with(m, fm.pi, &mm) < 0) {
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
        hid_trajectory_eval(&fresh, s / HID_RATE_HZ, q, qd, qdd);
        mbd_inverse_dynamics(mw, dw, q, qd, qdd, NULL, 0, tau);
        mbd_joint_wrench(mw, dw, HDRIVE_BEAM, MBD_AXES_WORLD, origin, pw);
        mbd_inverse_dynamics(mm, dm, q, qd, qdd, NULL, 0, tau);
        mbd_joint_wrench(mm, dm, HDRIVE_BEAM, MBD_AXES_WORLD, origin, pm);
        fprintf(csv, "%.4f", s / HID_RATE_HZ);
        for (int k = 0; k < 6; k++)
            fprintf(csv, ",%.6g", tw[k]);
        for (int k = 0; k < 6; k++)
            fprintf(csv, ",%.6g", tw[k] + noise * rec2.range[k] * hid_gauss(&noise_state));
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
    printf("\nprediction on a fresh hid_trajectory (%d samples), RMS error of the disturbance "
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
        hid_fit a, b;
        if (hid_identify(&rec, 1, levels[l], truth, prior, HID_PRIOR_STD, &noise_state, &a) != 0 ||
            hid_identify(&rec, 0, levels[l], truth, prior, HID_PRIOR_STD, &noise_state, &b) != 0)
            break;
        double st[2][2];
        for (int which = 0; which < 2; which++) {
            const hid_fit *f = which ? &b : &a;
            double e[HID_NPAR], worst = 0.0;
            for (int i = 0; i < f->rank; i++) {
                e[i] = hid_rel_err(f->beta[i], f->truth[i]);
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
    hid_record_free(&rec);
    hid_record_free(&rec2);
    mbd_data_free(d);
    mbd_model_free(m);
    return 0;
}
