/*
 * main.c - build/examples/levitation: the H-drive on a magnetically levitated platform.
 *
 * The platform floats on bearings modelled as a PD controller on its six coordinates
 * (levitation.h); the beam and the arm run the H-drive's movement profile under their own
 * computed-torque servos. Three cases: no feed-forward, feed-forward of the disturbance
 * wrench by inverse dynamics of the exact model, and of a model with parameters off by 10%.
 * Prints the platform errors and the reduction factors, writes CSV files and, when gnuplot
 * is installed, PNG plots (docs/levitation.md).
 *
 * Exit status: 0 done, 1 a run-time failure (library error, output not written), 2 bad
 * command line.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/example_io.h"
#include "levitation.h"

typedef struct options {
    lev_settings s;
    hdrive_profile prof;
    double csv_rate;     /* rows per second in levitation.csv */
    const char *out;
    int plots;
} options;

static void usage(FILE *f)
{
    fputs("usage: levitation [options]\n"
          "The H-drive on a levitated platform: bearings as a PD on the platform's six\n"
          "coordinates, the manipulator on its movement profile, four cases of feed-forward.\n"
          "\n"
          "  --bandwidth HZ       bearing loop natural frequency (default 80)\n"
          "  --zeta Z             its damping ratio (default 0.7)\n"
          "  --gains MODE         decoupled (default: Kp = w^2 M_pp, all modes at w) or\n"
          "                       diagonal (one PD per coordinate, Kp_i = w^2 M_ii)\n"
          "  --servo HZ           beam and arm computed-torque servo frequency (default 200)\n"
          "  --servo-zeta Z       its damping ratio (default 1)\n"
          "  --dt S               RK4 step (default 1e-4)\n"
          "  --model-error F      case 3: relative parameter error (default 0.1)\n"
          "  --error-seed N       case 3: 0 (default) every parameter +F; N > 0 random signs\n"
          "  --id-noise F         case 4: noise of the identification's wrench record, a\n"
          "                       fraction of each channel's range (default 0.01)\n"
          "  --profile KIND       quintic (default) or jerk\n"
          "  --reps N             back-and-forth cycles (default 2)\n"
          "  --csv-rate HZ        rows per second in levitation.csv (default 1000)\n"
          "  --out DIR            output directory (default build/levitation_out)\n"
          "  --no-plots           do not run gnuplot\n"
          "  --help               this text\n"
          "\n"
          "Writes DIR/levitation.csv (time series), DIR/levitation_summary.csv (peak and RMS\n"
          "errors and reduction factors) and, with gnuplot, DIR/levitation_*.png.\n",
          f);
}

static int parse_long(const char *s, long lo, long hi, long *v)
{
    char *end;
    errno = 0;
    const long x = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno != 0 || x < lo || x > hi)
        return -1;
    *v = x;
    return 0;
}

/* 0 parsed, 1 --help, 2 usage error (message printed) */
static int parse_args(int argc, char **argv, options *o)
{
    lev_settings_default(&o->s);
    hdrive_profile_default(&o->prof);
    o->csv_rate = 1000.0;
    o->out = "build/levitation_out";
    o->plots = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0)
            return 1;
        if (strcmp(a, "--no-plots") == 0) {
            o->plots = 0;
            continue;
        }
        static const char *const with_value[] = {
            "--bandwidth", "--zeta", "--gains", "--servo", "--servo-zeta", "--dt",
            "--model-error", "--error-seed", "--profile", "--reps", "--csv-rate", "--out",
            "--id-noise"};
        int known = 0;
        for (size_t k = 0; k < sizeof with_value / sizeof with_value[0]; k++)
            known |= strcmp(a, with_value[k]) == 0;
        if (!known) {
            fprintf(stderr, "levitation: unknown option '%s' (try --help)\n", a);
            return 2;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "levitation: %s needs a value\n", a);
            return 2;
        }
        const char *val = argv[++i];
        double x = 0.0;
        long n = 0;
        int bad = 0;
        if (strcmp(a, "--gains") == 0) {
            if (strcmp(val, "decoupled") == 0)
                o->s.gains = LEV_GAINS_DECOUPLED;
            else if (strcmp(val, "diagonal") == 0)
                o->s.gains = LEV_GAINS_DIAGONAL;
            else
                bad = 1;
        } else if (strcmp(a, "--profile") == 0) {
            if (strcmp(val, "quintic") == 0)
                o->prof.kind = HDRIVE_PROFILE_QUINTIC;
            else if (strcmp(val, "jerk") == 0)
                o->prof.kind = HDRIVE_PROFILE_JERK;
            else
                bad = 1;
        } else if (strcmp(a, "--out") == 0) {
            bad = val[0] == '\0';
            o->out = val;
        } else if (strcmp(a, "--reps") == 0) {
            bad = parse_long(val, 1, 1000, &n) != 0;
            o->prof.reps = (int)n;
        } else if (strcmp(a, "--error-seed") == 0) {
            bad = parse_long(val, 0, 1000000000L, &n) != 0;
            o->s.error_seed = (unsigned)n;
        } else if (ex_parse_double(val, &x) != 0) {
            bad = 1;
        } else if (strcmp(a, "--bandwidth") == 0) {
            bad = !(x > 0.0);
            o->s.bandwidth_hz = x;
        } else if (strcmp(a, "--zeta") == 0) {
            bad = !(x > 0.0 && x < 1.0);   /* underdamped: rise time and overshoot exist */
            o->s.zeta = x;
        } else if (strcmp(a, "--servo") == 0) {
            bad = !(x > 0.0);
            o->s.servo_hz = x;
        } else if (strcmp(a, "--servo-zeta") == 0) {
            bad = !(x > 0.0);
            o->s.servo_zeta = x;
        } else if (strcmp(a, "--dt") == 0) {
            bad = !(x > 0.0 && x <= 0.01);
            o->s.dt = x;
        } else if (strcmp(a, "--model-error") == 0) {
            bad = !(x >= 0.0 && x < 0.9);
            o->s.model_error = x;
        } else if (strcmp(a, "--id-noise") == 0) {
            bad = !(x >= 0.0 && x < 1.0);
            o->s.id_noise = x;
        } else if (strcmp(a, "--csv-rate") == 0) {
            bad = !(x > 0.0);
            o->csv_rate = x;
        }
        if (bad) {
            fprintf(stderr, "levitation: bad value '%s' for %s (try --help)\n", val, a);
            return 2;
        }
    }
    /* RK4 diverges beyond w dt ~ 2.8; stay well inside with the fastest loop */
    const double wmax = 2.0 * 3.14159265358979323846 * fmax(o->s.bandwidth_hz, o->s.servo_hz);
    if (wmax * o->s.dt > 1.0) {
        fprintf(stderr,
                "levitation: dt %g is too long for a %g Hz loop (need w dt <= 1, dt <= %.3g)\n",
                o->s.dt, fmax(o->s.bandwidth_hz, o->s.servo_hz), 1.0 / wmax);
        return 2;
    }
    return 0;
}

/* display scale: micrometres and microradians */
static const double micro = 1e6;

static const char *micro_unit(int axis)
{
    return axis < 3 ? "um" : "urad";
}

static double ratio(double a, double b)
{
    return b > 0.0 ? a / b : INFINITY;
}

/* An axis carries a disturbance when its no-feed-forward error is at least 1e-3 of the
 * largest among the axes of the same kind; elsewhere the ratios compare noise. */
static int disturbed(const lev_stats *st, int axis)
{
    const int lo = axis < 3 ? 0 : 3;
    double mx = 0.0;
    for (int i = lo; i < lo + 3; i++)
        mx = fmax(mx, st->peak[i]);
    return st->peak[axis] >= 1e-3 * mx;
}

static void print_table(const lev_stats st[LEV_NCASES])
{
    printf("Platform error (q_p - nominal): peak |.| and RMS per axis; reduction = case 1 / "
           "case k\n");
    printf("  %-6s %-5s %11s %11s %11s %11s  %9s %9s %9s\n", "axis", "unit", "peak no_ff",
           "ff_exact", "ff_model", "ff_ident.", "red. 1/2", "red. 1/3", "red. 1/4");
    for (int i = 0; i < 6; i++)
        printf("  %-6s %-5s %11.4g %11.4g %11.4g %11.4g  %9.3g %9.3g %9.3g%s\n",
               lev_axis_name(i), micro_unit(i), st[0].peak[i] * micro, st[1].peak[i] * micro,
               st[2].peak[i] * micro, st[3].peak[i] * micro, ratio(st[0].peak[i], st[1].peak[i]),
               ratio(st[0].peak[i], st[2].peak[i]), ratio(st[0].peak[i], st[3].peak[i]),
               disturbed(&st[0], i) ? "" : "  (no disturbance on this axis)");
    printf("  %-6s %-5s %11s %11s %11s %11s  %9s %9s %9s\n", "axis", "unit", "RMS no_ff",
           "ff_exact", "ff_model", "ff_ident.", "red. 1/2", "red. 1/3", "red. 1/4");
    for (int i = 0; i < 6; i++)
        printf("  %-6s %-5s %11.4g %11.4g %11.4g %11.4g  %9.3g %9.3g %9.3g\n",
               lev_axis_name(i), micro_unit(i), st[0].rms[i] * micro, st[1].rms[i] * micro,
               st[2].rms[i] * micro, st[3].rms[i] * micro, ratio(st[0].rms[i], st[1].rms[i]),
               ratio(st[0].rms[i], st[2].rms[i]), ratio(st[0].rms[i], st[3].rms[i]));
}

static int write_summary(const char *path, const lev_stats st[LEV_NCASES])
{
    static const char *const names[] = {
        "axis", "unit_is_rad", "peak_no_ff", "peak_ff_exact", "peak_ff_model",
        "peak_ff_identified", "rms_no_ff", "rms_ff_exact", "rms_ff_model", "rms_ff_identified",
        "peak_reduction_exact", "peak_reduction_model", "peak_reduction_identified",
        "rms_reduction_exact", "rms_reduction_model", "rms_reduction_identified", "disturbed"};
    enum { NCOL = 17 };
    double rows[6 * NCOL];
    for (int i = 0; i < 6; i++) {
        double *r = rows + NCOL * i;
        r[0] = i;
        r[1] = i >= 3;
        for (int c = 0; c < 4; c++) {
            r[2 + c] = st[c].peak[i];
            r[6 + c] = st[c].rms[i];
        }
        for (int c = 1; c < 4; c++) {
            r[9 + c] = ratio(st[0].peak[i], st[c].peak[i]);
            r[12 + c] = ratio(st[0].rms[i], st[c].rms[i]);
        }
        r[16] = disturbed(&st[0], i);
    }
    return hdrive_write_csv(path, names, NCOL, rows, 6);
}

/* time series: t, then per case the six errors, the two servo errors, the six bearing
 * forces minus the static wrench (what the bearings add to holding the weight) and the PD
 * part of them (what feedback has to supply) */
enum { PER_CASE = 20, SERIES_COLS = 1 + LEV_NCASES * PER_CASE };

static int series_col(int which, int k)   /* 1-based gnuplot column */
{
    return 2 + which * PER_CASE + k;
}

static int write_series(const char *path, const lev_series r[LEV_NCASES], size_t stride)
{
    static char name_buf[SERIES_COLS][40];
    const char *names[SERIES_COLS];
    names[0] = "t";
    for (int c = 0; c < LEV_NCASES; c++) {
        const char *cn = lev_case_name((lev_case)c);
        for (int k = 0; k < PER_CASE; k++) {
            char *b = name_buf[1 + c * PER_CASE + k];
            if (k < 6)
                snprintf(b, 40, "%s.e_%s", cn, lev_axis_name(k));
            else if (k < 8)
                snprintf(b, 40, "%s.servo_%s", cn, k == 6 ? "y_LM" : "phi_RM");
            else if (k < 14)
                snprintf(b, 40, "%s.bearing_%s", cn, lev_axis_name(k - 8));
            else
                snprintf(b, 40, "%s.pd_%s", cn, lev_axis_name(k - 14));
            names[1 + c * PER_CASE + k] = b;
        }
    }
    size_t n = r[0].n;
    for (int c = 1; c < LEV_NCASES; c++)
        if (r[c].n < n)
            n = r[c].n;
    const size_t nrows = (n + stride - 1) / stride;
    double *rows = malloc(nrows * SERIES_COLS * sizeof *rows);
    if (!rows) {
        errno = ENOMEM;
        return -1;
    }
    for (size_t j = 0; j < nrows; j++) {
        const size_t k = j * stride;
        double *row = rows + j * SERIES_COLS;
        row[0] = r[0].t[k];
        for (int c = 0; c < LEV_NCASES; c++) {
            double *x = row + 1 + c * PER_CASE;
            for (int i = 0; i < 6; i++) {
                x[i] = r[c].err[6 * k + (size_t)i];
                /* row 0 is at rest on the reference: the bearing force there is the static
                 * wrench alone (the same plant calibration in every case) */
                x[8 + i] = r[c].bearing[6 * k + (size_t)i] - r[c].bearing[i];
                x[14 + i] = r[c].pd[6 * k + (size_t)i];
            }
            for (int i = 0; i < 2; i++)
                x[6 + i] = i < r[c].nm ? r[c].servo_err[(size_t)r[c].nm * k + (size_t)i] : 0.0;
        }
    }
    const int rc = hdrive_write_csv(path, names, SERIES_COLS, rows, nrows);
    free(rows);
    return rc;
}

/* one 2x3 page: column k of each case (scale, |.| on log pages) */
static void plot_page(FILE *f, const char *file, const char *title,
                      const char *const label[6], int k0, const char *scale, int logy,
                      const int *cases, int ncases)
{
    static const char *const case_title[LEV_NCASES] = {
        "no feed-forward", "exact feed-forward", "feed-forward, model off by 10%",
        "feed-forward, identified model"};
    fprintf(f, "set output '%s'\n", file);
    if (logy)
        fputs("set logscale y\nset format y '10^{%L}'\n", f);
    fprintf(f, "set multiplot layout 2,3 title '%s'\n", title);
    for (int i = 0; i < 6; i++) {
        fprintf(f, "set ylabel '%s'\nplot ", label[i]);
        for (int j = 0; j < ncases; j++) {
            const int c = cases[j];
            if (logy)
                fprintf(f, "%scsv skip 1 using 1:(abs($%d)*%s+1e-12) with lines title '%s'",
                        j ? ", " : "", series_col(c, k0 + i), scale, case_title[c]);
            else
                fprintf(f, "%scsv skip 1 using 1:($%d*%s) with lines lw %d title '%s'",
                        j ? ", " : "", series_col(c, k0 + i), scale, c == 0 ? 2 : 1,
                        case_title[c]);
        }
        fputs("\n", f);
    }
    fputs("unset multiplot\n", f);
    if (logy)
        fputs("unset logscale y\nset format y '%g'\n", f);
}

static int write_plot_script(const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fputs("# gnuplot script written by build/examples/levitation; run it in this directory\n"
          "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
          "  set terminal pngcairo size 1200,760 font ',10'\n"
          "} else {\n"
          "  set terminal png size 1200,760\n"
          "}\n"
          "set datafile separator ','\n"
          "set grid\n"
          "set key top right font ',8' samplen 2\n"
          "set offsets 0, 0, graph 0.3, graph 0.05\n"
          "set xlabel 't [s]'\n"
          "csv = 'levitation.csv'\n",
          f);
    static const char *const elabel[6] = {"x_p [um]", "y_p [um]", "z_p [um]",
                                          "{/Symbol q}_p [urad]", "{/Symbol y}_p [urad]",
                                          "{/Symbol f}_p [urad]"};
    static const char *const flabel[6] = {"F_x [N]", "F_y [N]", "F_z [N]",
                                          "{/Symbol t}_{/Symbol q} [N m]",
                                          "{/Symbol t}_{/Symbol y} [N m]",
                                          "{/Symbol t}_{/Symbol f} [N m]"};
    static const int all[4] = {0, 1, 2, 3}, exact[1] = {1};
    plot_page(f, "levitation_errors.png",
              "platform error q_p - nominal (case 2 is the flat line)", elabel, 0, "1e6", 0,
              all, 4);
    fputs("set offsets 0, 0, 0, 0\n", f);
    plot_page(f, "levitation_errors_log.png",
              "|platform error|, log scale: the reduction factors are vertical distances",
              elabel, 0, "1e6", 1, all, 4);
    fputs("set offsets 0, 0, graph 0.3, graph 0.05\n", f);
    plot_page(f, "levitation_feedforward.png",
              "disturbance wrench fed forward (case 2, minus the static wrench; world axes, "
              "E^T n for the angles)",
              flabel, 8, "1", 0, exact, 1);
    plot_page(f, "levitation_feedback.png",
              "what the PD feedback supplies (generalised forces)", flabel, 14, "1", 0, all, 4);
    const int bad = ferror(f);
    if (fclose(f) != 0 || bad)
        return -1;
    return 0;
}

int main(int argc, char **argv)
{
    options o;
    const int pa = parse_args(argc, argv, &o);
    if (pa == 1) {
        usage(stdout);
        return 0;
    }
    if (pa != 0)
        return 2;

    hdrive_params p;
    hdrive_default_params(&p);
    const double T = hdrive_profile_duration(&o.prof);

    /* the gains, for the summary */
    mbd_model *model = NULL;
    int st = hdrive_build_model(&p, &model);
    mbd_data *data = model ? mbd_data_create(model) : NULL;
    lev_gains g;
    double qdes[HDRIVE_NQ];
    lev_hdrive_design_pose(&o.prof, qdes);
    if (st >= 0)
        st = data ? lev_design_gains(model, data, qdes, o.s.bandwidth_hz, o.s.zeta, o.s.gains,
                                     &g)
                  : MBD_ERR_NOMEM;
    mbd_data_free(data);
    mbd_model_free(model);
    if (st < 0) {
        fprintf(stderr, "levitation: model or gains failed: %s: %s\n", mbd_status_name(st),
                mbd_last_message());
        return 1;
    }
    printf("Levitated H-drive: %s profile, %.4g s, RK4 dt %g s\n",
           o.prof.kind == HDRIVE_PROFILE_JERK ? "bounded-jerk" : "quintic", T, o.s.dt);
    printf("  masses m1 %.4g, m2 %.4g, m3 %.4g kg (total %.4g kg, weight %.4g N)\n", p.m1, p.m2,
           p.m3, p.m1 + p.m2 + p.m3, (p.m1 + p.m2 + p.m3) * p.gravity);
    printf("  bearings: PD in generalised coordinates, f_n %.4g Hz, zeta %.3g, %s gains\n",
           o.s.bandwidth_hz, o.s.zeta,
           o.s.gains == LEV_GAINS_DECOUPLED ? "decoupled (w^2 M_pp)" : "diagonal (w^2 M_ii)");
    printf("    diagonal of Kp: %.4g %.4g %.4g N/m, %.4g %.4g %.4g N m/rad\n", g.Kp[0], g.Kp[7],
           g.Kp[14], g.Kp[21], g.Kp[28], g.Kp[35]);
    printf("    diagonal of Kd: %.4g %.4g %.4g N s/m, %.4g %.4g %.4g N m s/rad\n", g.Kd[0],
           g.Kd[7], g.Kd[14], g.Kd[21], g.Kd[28], g.Kd[35]);
    printf("    + static wrench calibrated at rest at the start pose (gravity compensation)\n");
    printf("  beam and arm: computed-torque servo, f_n %.4g Hz, zeta %.3g\n", o.s.servo_hz,
           o.s.servo_zeta);
    printf("  case 3 model: masses, inertias and offsets %s%.3g%%%s\n",
           o.s.error_seed ? "+-" : "+", 100.0 * o.s.model_error,
           o.s.error_seed ? " (random signs)" : "");
    printf("  case 4 model: the manipulator identified from a platform wrench record with "
           "%.3g%% noise (examples/identify)\n", 100.0 * o.s.id_noise);

    lev_series runs[LEV_NCASES];
    lev_stats stats[LEV_NCASES];
    memset(runs, 0, sizeof runs);
    int rc = 0;
    for (int c = 0; c < LEV_NCASES; c++) {
        st = lev_run_hdrive(&p, &o.prof, &o.s, (lev_case)c, &runs[c]);
        if (st < 0) {
            fprintf(stderr, "levitation: case %s failed: %s: %s\n", lev_case_name((lev_case)c),
                    mbd_status_name(st), mbd_last_message());
            rc = 1;
            goto done;
        }
        lev_stats_compute(&runs[c], &stats[c]);
        printf("  case %d %-8s: %ld steps, %.3g s wall (%.3g simulated s per wall s, recording "
               "included); servo peak error %.3g um, %.3g urad\n",
               c + 1, lev_case_name((lev_case)c), runs[c].steps, runs[c].wall_s,
               runs[c].wall_s > 0.0 ? T / runs[c].wall_s : 0.0, stats[c].servo_peak[0] * micro,
               stats[c].servo_peak[1] * micro);
    }
    printf("\n");
    print_table(stats);
    printf("\n");

    if (ex_make_dirs(o.out) != 0) {
        fprintf(stderr, "levitation: cannot create directory '%s': %s\n", o.out,
                strerror(errno));
        rc = 1;
        goto done;
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/levitation_summary.csv", o.out);
    if (write_summary(path, stats) != 0) {
        fprintf(stderr, "levitation: writing '%s' failed: %s\n", path, strerror(errno));
        rc = 1;
        goto done;
    }
    printf("wrote %s\n", path);
    size_t stride = (size_t)llround(1.0 / (o.csv_rate * o.s.dt));
    if (stride < 1)
        stride = 1;
    snprintf(path, sizeof path, "%s/levitation.csv", o.out);
    if (write_series(path, runs, stride) != 0) {
        fprintf(stderr, "levitation: writing '%s' failed: %s\n", path, strerror(errno));
        rc = 1;
        goto done;
    }
    printf("wrote %s (%d columns, every %zu steps)\n", path, SERIES_COLS, stride);
    snprintf(path, sizeof path, "%s/levitation.gp", o.out);
    if (!o.plots) {
        printf("plots: skipped (--no-plots)\n");
    } else if (write_plot_script(path) != 0) {
        fprintf(stderr, "levitation: writing '%s' failed: %s\n", path, strerror(errno));
        rc = 1;
    } else {
        const int gp = ex_run_gnuplot(o.out, "levitation.gp");
        if (gp == 0)
            printf("wrote %s/levitation_{errors,errors_log,feedforward,feedback}.png\n", o.out);
        else if (gp == 1)
            printf("plots: skipped, gnuplot not found (install gnuplot-nox; the script is %s)\n",
                   path);
        else {
            fprintf(stderr, "levitation: gnuplot failed on %s\n", path);
            rc = 1;
        }
    }

done:
    for (int c = 0; c < LEV_NCASES; c++)
        lev_series_free(&runs[c]);
    return rc;
}
