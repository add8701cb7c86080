/*
 * main.c - build/examples/hdrive, the H-drive demonstration (make demo).
 *
 * Moves the beam and the arm along point-to-point profiles (the paper's Figs 17-18) with the
 * platform held (fixed, or on a small prescribed motion), computes by inverse dynamics the
 * wrench the bearings must supply (Figs 19-21), the reading of a 6-DOF sensor, the actuator
 * forces and torques with friction and the motor currents, checks them against Table I,
 * and writes a CSV file and, when gnuplot is installed, PNG plots.
 *
 * Exit status: 0 done and every limit met, 1 a limit exceeded or a run-time failure
 * (library error, output not written), 2 bad command line.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/example_io.h"
#include "hdrive_demo.h"

static const double pi = 3.14159265358979323846;

typedef struct options {
    hdrive_profile prof;
    hdrive_sensor sensor;
    double lin_friction, rot_friction;  /* < 0: the parameter file's values */
    double guide_mu;                    /* the second run's load-dependent guide friction */
    int filter;
    double cutoff;
    long samples;                       /* 0: 1 kHz over the profile */
    const char *out;
    int plots;
} options;

static void usage(FILE *f)
{
    fputs("usage: hdrive [options]\n"
          "H-drive on a floating platform: disturbance wrench, actuator loads and currents\n"
          "along a movement profile (inverse dynamics with every coordinate prescribed).\n"
          "\n"
          "  --profile quintic|jerk   move shape: quintic polynomial (default) or 7-segment\n"
          "                           bounded-jerk s-curve\n"
          "  --stroke M               beam stroke [m], centred on the platform (default 0.1)\n"
          "  --arm-stroke RAD         arm stroke [rad], centred (default pi/2)\n"
          "  --duration S             time of each move [s] (default 0.5); the arm starts\n"
          "                           halfway through the beam's move\n"
          "  --dwell S                rest after each move and at the start [s] (default 0.25)\n"
          "  --reps N                 back-and-forth cycles (default 2)\n"
          "  --platform-motion        the platform also moves (1 mm / 1 mrad sinusoids)\n"
          "  --sensor X,Y,Z           6-DOF sensor origin in platform coordinates [m]\n"
          "                           (default 0,0,-0.05)\n"
          "  --sensor-angles A,B,C    sensor orientation, Tait-Bryan angles [rad] (default 0,0,0)\n"
          "  --friction N             Coulomb friction of the linear axis [N] (default 2)\n"
          "  --rot-friction NM        Coulomb friction of the rotary axis [N m] (default 0.005)\n"
          "  --guide-mu MU            the second run adds MU times the guides' normal load to\n"
          "                           the linear friction (default 0.003)\n"
          "  --filter                 4th-order Butterworth low-pass of the wrench outputs\n"
          "  --cutoff HZ              its cutoff (default 80, as in the paper)\n"
          "  --samples N              samples over the whole profile (default: 1 kHz)\n"
          "  --out DIR                output directory (default build/hdrive_out)\n"
          "  --no-plots               do not run gnuplot\n"
          "  --help                   this text\n"
          "\n"
          "Writes DIR/hdrive.csv (and PNG plots with gnuplot). Exit status: 0 every current\n"
          "limit met, 1 a limit exceeded or a run-time failure, 2 bad command line.\n",
          f);
}

static int parse_vec3(const char *s, double v[3])
{
    char buf[128];
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    char *parts[3];
    char *p = buf;
    for (int i = 0; i < 3; i++) {
        parts[i] = p;
        char *comma = strchr(p, ',');
        if (i < 2) {
            if (!comma)
                return -1;
            *comma = '\0';
            p = comma + 1;
        } else if (comma) {
            return -1;
        }
    }
    for (int i = 0; i < 3; i++)
        if (ex_parse_double(parts[i], &v[i]) != 0)
            return -1;
    return 0;
}

/* 0 parsed, 1 --help, 2 usage error (message printed) */
static int parse_args(int argc, char **argv, options *o)
{
    hdrive_profile_default(&o->prof);
    hdrive_sensor_default(&o->sensor);
    o->lin_friction = o->rot_friction = -1.0;
    o->guide_mu = 0.003;
    o->filter = 0;
    o->cutoff = 80.0;
    o->samples = 0;
    o->out = "build/hdrive_out";
    o->plots = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
        double x;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0)
            return 1;
        if (strcmp(a, "--filter") == 0) {
            o->filter = 1;
            continue;
        }
        if (strcmp(a, "--platform-motion") == 0) {
            o->prof.platform_motion = 1;
            continue;
        }
        if (strcmp(a, "--no-plots") == 0) {
            o->plots = 0;
            continue;
        }
        /* the rest take a value */
        static const char *const with_value[] = {
            "--profile", "--stroke", "--arm-stroke", "--duration", "--dwell", "--reps",
            "--sensor", "--sensor-angles", "--friction", "--rot-friction", "--guide-mu", "--cutoff",
            "--samples", "--out"};
        int known = 0;
        for (size_t k = 0; k < sizeof with_value / sizeof with_value[0]; k++)
            known |= strcmp(a, with_value[k]) == 0;
        if (!known) {
            fprintf(stderr, "hdrive: unknown option '%s' (try --help)\n", a);
            return 2;
        }
        if (!val) {
            fprintf(stderr, "hdrive: %s needs a value\n", a);
            return 2;
        }
        i++;
        int bad = 0;
        if (strcmp(a, "--profile") == 0) {
            if (strcmp(val, "quintic") == 0)
                o->prof.kind = HDRIVE_PROFILE_QUINTIC;
            else if (strcmp(val, "jerk") == 0)
                o->prof.kind = HDRIVE_PROFILE_JERK;
            else
                bad = 1;
        } else if (strcmp(a, "--out") == 0) {
            bad = val[0] == '\0';
            o->out = val;
        } else if (strcmp(a, "--sensor") == 0) {
            bad = parse_vec3(val, o->sensor.pos) != 0;
        } else if (strcmp(a, "--sensor-angles") == 0) {
            bad = parse_vec3(val, o->sensor.tait_bryan) != 0;
        } else if (strcmp(a, "--reps") == 0 || strcmp(a, "--samples") == 0) {
            char *end;
            errno = 0;
            const long n = strtol(val, &end, 10);
            bad = end == val || *end != '\0' || errno != 0 || n < 1 ||
                  n > (strcmp(a, "--reps") == 0 ? 1000L : 100000000L);
            if (!bad && strcmp(a, "--reps") == 0)
                o->prof.reps = (int)n;
            else if (!bad)
                o->samples = n;
            if (!bad && strcmp(a, "--samples") == 0 && n < 2)
                bad = 1;
        } else if (ex_parse_double(val, &x) != 0) {
            bad = 1;
        } else if (strcmp(a, "--stroke") == 0) {
            o->prof.beam.stroke = x;
            o->prof.beam.start = -0.5 * x;
        } else if (strcmp(a, "--arm-stroke") == 0) {
            o->prof.arm.stroke = x;
            o->prof.arm.start = -0.5 * x;
        } else if (strcmp(a, "--duration") == 0) {
            bad = !(x > 0.0);
            o->prof.beam.time = o->prof.arm.time = x;
            o->prof.arm.delay = 0.5 * x;
        } else if (strcmp(a, "--dwell") == 0) {
            bad = !(x >= 0.0);
            o->prof.dwell = x;
        } else if (strcmp(a, "--friction") == 0) {
            bad = !(x >= 0.0);
            o->lin_friction = x;
        } else if (strcmp(a, "--rot-friction") == 0) {
            bad = !(x >= 0.0);
            o->rot_friction = x;
        } else if (strcmp(a, "--guide-mu") == 0) {
            bad = !(x >= 0.0);
            o->guide_mu = x;
        } else if (strcmp(a, "--cutoff") == 0) {
            bad = !(x > 0.0);
            o->cutoff = x;
        }
        if (bad) {
            fprintf(stderr, "hdrive: bad value '%s' for %s (try --help)\n", val, a);
            return 2;
        }
    }
    char why[160];
    if (hdrive_profile_check(&o->prof, why, sizeof why) != 0) {
        fprintf(stderr, "hdrive: %s\n", why);
        return 2;
    }
    return 0;
}

/* gnuplot column (1-based) of a CSV column */
static int col(const char *name)
{
    return hdrive_csv_find(name) + 1;
}

static int write_plot_script(const char *path, const hdrive_params *p)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fputs("# gnuplot script written by build/examples/hdrive; run it in this directory\n"
          "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
          "  set terminal pngcairo size 1000,640 font ',10'\n"
          "} else {\n"
          "  set terminal png size 1000,640\n"
          "}\n"
          "set datafile separator ','\n"
          "set grid\n"
          "set key top right\n"
          "set xlabel 't [s]'\n"
          "csv = 'hdrive.csv'\n",
          f);
    /* the paper's Figs 17-18: the profiles, with velocity and acceleration */
    fprintf(f,
            "set output 'profiles.png'\n"
            "set multiplot layout 3,2 title 'movement profiles (Figs 17-18)'\n"
            "set ylabel 'y_{LM} [mm]'\n"
            "plot csv skip 1 using 1:($%d*1000) with lines lw 2 title 'beam u_1'\n"
            "set ylabel '{/Symbol f}_{RM} [deg]'\n"
            "plot csv skip 1 using 1:($%d*180/pi) with lines lw 2 lc 2 title 'arm u_2'\n"
            "set ylabel 'velocity [m/s]'\n"
            "plot csv skip 1 using 1:%d with lines title 'beam'\n"
            "set ylabel 'rate [rad/s]'\n"
            "plot csv skip 1 using 1:%d with lines lc 2 title 'arm'\n"
            "set ylabel 'acceleration [m/s^2]'\n"
            "plot csv skip 1 using 1:%d with lines title 'beam'\n"
            "set ylabel 'acceleration [rad/s^2]'\n"
            "plot csv skip 1 using 1:%d with lines lc 2 title 'arm'\n"
            "unset multiplot\n",
            col("q.y_LM"), col("q.phi_RM"), col("qd.y_LM"), col("qd.phi_RM"), col("qdd.y_LM"),
            col("qdd.phi_RM"));
    /* Figs 19-21: F_y, T_x, T_z on the platform */
    static const struct {
        const char *file, *name, *label, *title;
    } figs[] = {
        {"fig19_force_y.png", "bearing.fy", "F_y [N]", "force on the platform along e_0^2 (Fig 19)"},
        {"fig20_torque_x.png", "bearing.tx", "T_x [N m]", "torque on the platform about e_0^1 (Fig 20)"},
        {"fig21_torque_z.png", "bearing.tz", "T_z [N m]", "torque on the platform about e_0^3 (Fig 21)"},
    };
    for (size_t i = 0; i < sizeof figs / sizeof figs[0]; i++)
        fprintf(f,
                "set output '%s'\n"
                "set title '%s: bearings on platform, world axes, about its centre'\n"
                "set ylabel '%s'\n"
                "plot csv skip 1 using 1:%d with lines lw 2 title '%s'\n"
                "unset title\n",
                figs[i].file, figs[i].title, figs[i].label, col(figs[i].name), figs[i].label);
    /* all six components, bearing side and sensor side */
    static const char *const comp[6] = {"tx", "ty", "tz", "fx", "fy", "fz"};
    static const char *const unit[6] = {"T_x [N m]", "T_y [N m]", "T_z [N m]",
                                        "F_x [N]", "F_y [N]", "F_z [N]"};
    fputs("set output 'wrench.png'\n"
          "set multiplot layout 2,3 title 'bearing wrench (world axes, about the centre) and "
          "sensor reading (sensor axes, about its origin)'\n",
          f);
    for (int i = 0; i < 6; i++) {
        char b[32], s[32];
        snprintf(b, sizeof b, "bearing.%s", comp[i]);
        snprintf(s, sizeof s, "sensor.%s", comp[i]);
        fprintf(f,
                "set ylabel '%s'\n"
                "plot csv skip 1 using 1:%d with lines lw 2 title 'bearing', "
                "'' skip 1 using 1:%d with lines title 'sensor'\n",
                unit[i], col(b), col(s));
    }
    fputs("unset multiplot\n", f);
    /* actuator loads and currents with the Table I peak limits */
    fprintf(f,
            "set output 'actuators.png'\n"
            "set multiplot layout 2,2 title 'actuator loads (friction included) and currents'\n"
            "set ylabel 'force [N]'\n"
            "plot csv skip 1 using 1:%d with lines lw 2 title 'linear, total', "
            "'' skip 1 using 1:%d with lines title 'per leg'\n"
            "set ylabel 'torque [N m]'\n"
            "plot csv skip 1 using 1:%d with lines lw 2 lc 2 title 'rotary'\n"
            "set ylabel 'current [A]'\n"
            "plot csv skip 1 using 1:%d with lines lw 2 title 'per linear actuator', "
            "%g with lines dt 2 lc 7 title 'continuous limit', "
            "%g with lines dt 2 lc 7 notitle\n"
            "set ylabel 'current [A]'\n"
            "plot csv skip 1 using 1:%d with lines lw 2 lc 2 title 'rotary', "
            "%g with lines dt 2 lc 7 title 'continuous limit', "
            "%g with lines dt 2 lc 7 notitle\n"
            "unset multiplot\n",
            col("lin.force"), col("lin.leg1"), col("rot.torque"), col("lin.current"),
            p->lin_cont_current, -p->lin_cont_current, col("rot.current"), p->rot_cont_current,
            -p->rot_cont_current);
    /* the tool point's path (the frame "tool"), seen from above and in height */
    fputs("set output 'tool_path.png'\n"
          "set multiplot layout 1,2 title 'tool point of the rotary arm (frame \"tool\"), world'\n"
          "set size ratio -1\n"
          "set xtics 25\n"
          "set xlabel 'x [mm]'\n"
          "set ylabel 'y [mm]'\n"
          "plot 'tool_path.csv' skip 1 using ($2*1000):($3*1000) with lines lw 2 notitle\n"
          "set size noratio\n"
          "set xtics autofreq\n"
          "set key bottom right\n"
          "set xlabel 't [s]'\n"
          "set ylabel 'position [mm]'\n"
          "plot 'tool_path.csv' skip 1 using 1:($2*1000) with lines lw 2 title 'x', "
          "'' skip 1 using 1:($3*1000) with lines lw 2 title 'y', "
          "'' skip 1 using 1:($4*1000) with lines lw 2 title 'z'\n"
          "unset multiplot\n",
          f);
    const int bad = ferror(f);
    if (fclose(f) != 0 || bad)
        return -1;
    return 0;
}

/* t and the tool point of every sample */
static int write_tool_path(const char *path, const hdrive_sample *s, size_t n)
{
    static const char *const names[4] = {"t", "tool.x", "tool.y", "tool.z"};
    double *rows = malloc(4 * n * sizeof *rows);
    if (!rows) {
        errno = ENOMEM;
        return -1;
    }
    for (size_t k = 0; k < n; k++) {
        rows[4 * k] = s[k].t;
        memcpy(rows + 4 * k + 1, s[k].tool, 3 * sizeof *rows);
    }
    const int rc = hdrive_write_csv(path, names, 4, rows, n);
    free(rows);
    return rc;
}

/* the tool frame's Jacobian (LOCAL_WORLD_ALIGNED: world axes at the tool point) at the
 * profile's time t, one row per velocity component, one column per DOF */
static int print_tool_jacobian(const mbd_model *model, mbd_data *data, const hdrive_profile *pr,
                               double t)
{
    double q[HDRIVE_NQ], qd[HDRIVE_NQ], J[6 * HDRIVE_NQ], p[3], v[6];
    hdrive_profile_eval(pr, t, q, qd, NULL);
    const int tool = mbd_model_find_frame(model, HDRIVE_FRAME_TOOL);
    int st = mbd_frame_jacobian(model, data, q, tool, MBD_REF_LOCAL_WORLD_ALIGNED, J);
    if (st >= 0)
        st = mbd_frame_pose(model, data, tool, NULL, p);
    if (st < 0)
        return st;
    for (int r = 0; r < 6; r++) {
        v[r] = 0.0;
        for (int c = 0; c < HDRIVE_NQ; c++)
            v[r] += J[HDRIVE_NQ * r + c] * qd[c];
    }
    printf("Tool point (frame \"%s\") at t = %.4g s: y_LM = %.4g mm, phi_RM = %.4g deg, at "
           "(%.4g, %.4g, %.4g) mm\n"
           "Jacobian, world axes at the tool point (LOCAL_WORLD_ALIGNED): rows wx wy wz vx vy vz;\n"
           "the platform's angular columns are conjugate to its Tait-Bryan rates\n  %-3s",
           HDRIVE_FRAME_TOOL, t, q[HDRIVE_YLM] * 1000.0, q[HDRIVE_PHIRM] * 180.0 / pi,
           p[0] * 1000.0, p[1] * 1000.0, p[2] * 1000.0, "");
    for (int c = 0; c < HDRIVE_NQ; c++)
        printf(" %10s", mbd_model_dof_name(model, c));
    static const char *const rows[6] = {"wx", "wy", "wz", "vx", "vy", "vz"};
    for (int r = 0; r < 6; r++) {
        printf("\n  %-3s", rows[r]);
        for (int c = 0; c < HDRIVE_NQ; c++)
            printf(" %10.5f", J[HDRIVE_NQ * r + c]);
    }
    printf("\n  tool velocity J qd: (%.4g, %.4g, %.4g) m/s, |v| %.4g m/s\n\n", v[3], v[4], v[5],
           sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]));
    return MBD_OK;
}

/* the second run: the same profile with load-dependent guide friction; what it changes */
static void print_load_dependent(const hdrive_params *p, const hdrive_params *p2,
                                 const hdrive_sample *s, const hdrive_sample *s2, size_t n)
{
    double dw[6] = {0}, di = 0.0, nmin = INFINITY, nmax = 0.0;
    for (size_t k = 0; k < n; k++) {
        for (int i = 0; i < 6; i++)
            dw[i] = fmax(dw[i], fabs(s2[k].wrench[i] - s[k].wrench[i]));
        di = fmax(di, fabs(s2[k].i_lin - s[k].i_lin));
        nmin = fmin(nmin, s2[k].n_lin);
        nmax = fmax(nmax, s2[k].n_lin);
    }
    hdrive_load_stats a, b;
    hdrive_load_stats_compute(p, s, n, &a);
    hdrive_load_stats_compute(p2, s2, n, &b);
    printf("Second run, load-dependent guide friction: %.3g N + mu N, mu = %.4g, N the normal "
           "load of the beam's guides\n"
           "from its joint wrench (force across the slide plus "
           "bending moment / %.3g m rail spacing):\n"
           "  normal load N: %.4g .. %.4g N (the weight of beam and arm alone is %.4g N)\n"
           "  extra friction mu N: %.4g .. %.4g N\n"
           "  linear current per actuator: peak %.5g -> %.5g A (%+.3g %%), RMS %.5g -> %.5g A "
           "(%+.3g %%), largest change %.3g A\n"
           "  rotary current: peak %.5g -> %.5g A (its friction is not load-dependent)\n"
           "  disturbance wrench, largest change: T %.3g %.3g %.3g N m, F %.3g %.3g %.3g N\n"
           "  (the guide friction acts between beam and platform: internal to the platform's "
           "subtree, it does not reach the bearings)\n\n",
           p->lin_friction, p2->lin_friction_mu, p2->lin_guide_spacing, nmin, nmax,
           (p->m2 + p->m3) * p->gravity, p2->lin_friction_mu * nmin, p2->lin_friction_mu * nmax,
           a.lin_current_peak, b.lin_current_peak,
           100.0 * (b.lin_current_peak / a.lin_current_peak - 1.0), a.lin_current_rms,
           b.lin_current_rms, 100.0 * (b.lin_current_rms / a.lin_current_rms - 1.0), di,
           a.rot_current_peak, b.rot_current_peak, dw[0], dw[1], dw[2], dw[3], dw[4], dw[5]);
}

static void print_wrench_table(const char *title, const hdrive_sample *s, size_t n, int sensor)
{
    static const char *const names[6] = {"T_x", "T_y", "T_z", "F_x", "F_y", "F_z"};
    printf("%s\n  %-4s %12s %12s %12s\n", title, "", "min", "max", "peak |.|");
    for (int i = 0; i < 6; i++) {
        double lo = INFINITY, hi = -INFINITY;
        for (size_t k = 0; k < n; k++) {
            const double v = sensor ? s[k].sensor[i] : s[k].wrench[i];
            lo = fmin(lo, v);
            hi = fmax(hi, v);
        }
        printf("  %-4s %12.5g %12.5g %12.5g %s\n", names[i], lo, hi, fmax(fabs(lo), fabs(hi)),
               i < 3 ? "N m" : "N");
    }
}

static void print_move(const char *what, const hdrive_profile *pr, const hdrive_axis_move *m,
                       double scale, const char *unit, const char *vunit)
{
    double A, J;
    hdrive_move_peaks(pr->kind, pr->accel_fraction, pr->jerk_fraction, m->stroke, m->time, &A,
                      &J);
    printf("  %-4s %+.4g -> %+.4g %s in %.3g s, %.3g s into each half cycle; peak acceleration"
           " %.4g %s/s^2, jerk %.4g %s/s^3\n",
           what, m->start * scale, (m->start + m->stroke) * scale, unit, m->time, m->delay, A,
           vunit, J, vunit);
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
    if (o.lin_friction >= 0.0)
        p.lin_friction = o.lin_friction;
    if (o.rot_friction >= 0.0)
        p.rot_friction = o.rot_friction;

    const double T = hdrive_profile_duration(&o.prof);
    const size_t n = o.samples > 0 ? (size_t)o.samples : (size_t)llround(T * 1000.0) + 1;
    const double fs = (double)(n - 1) / T;
    if (o.filter && !(o.cutoff < 0.5 * fs)) {
        fprintf(stderr,
                "hdrive: --filter at %g Hz needs a sample rate above %g Hz; this run has "
                "%.4g Hz (raise --samples)\n",
                o.cutoff, 2.0 * o.cutoff, fs);
        return 2;
    }

    mbd_model *model = NULL;
    int st = hdrive_build_model(&p, &model);
    if (st < 0) {
        fprintf(stderr, "hdrive: building the model failed: %s: %s\n", mbd_status_name(st),
                mbd_last_message());
        return 1;
    }
    mbd_data *data = mbd_data_create(model);
    hdrive_sample *s = calloc(n, sizeof *s), *s2 = calloc(n, sizeof *s2);
    int rc = 0;
    if (!data || !s || !s2) {
        fprintf(stderr, "hdrive: out of memory\n");
        rc = 1;
        goto done;
    }
    st = hdrive_run(&p, model, data, &o.prof, &o.sensor, n, s);
    if (st < 0) {
        fprintf(stderr, "hdrive: inverse dynamics failed: %s: %s\n", mbd_status_name(st),
                mbd_last_message());
        rc = 1;
        goto done;
    }
    hdrive_params p2 = p;
    p2.lin_friction_mu = o.guide_mu;
    st = hdrive_run(&p2, model, data, &o.prof, &o.sensor, n, s2);
    if (st < 0) {
        fprintf(stderr, "hdrive: inverse dynamics with load-dependent friction failed: %s: %s\n",
                mbd_status_name(st), mbd_last_message());
        rc = 1;
        goto done;
    }
    if (o.filter && (hdrive_filter_samples(s, n, o.cutoff, fs) != 0 ||
                     hdrive_filter_samples(s2, n, o.cutoff, fs) != 0)) {
        fprintf(stderr, "hdrive: filter design failed\n");
        rc = 1;
        goto done;
    }

    /* ---- summary ---- */
    printf("H-drive demo: %s profile, %.4g s, %zu samples (%.4g Hz), platform %s%s\n",
           o.prof.kind == HDRIVE_PROFILE_JERK ? "bounded-jerk" : "quintic", T, n, fs,
           o.prof.platform_motion ? "moving (1 mm / 1 mrad sinusoids)" : "held still",
           o.filter ? "" : ", unfiltered");
    print_move("beam", &o.prof, &o.prof.beam, 1000.0, "mm", "m");
    print_move("arm", &o.prof, &o.prof.arm, 180.0 / pi, "deg", "rad");
    printf("  dwell %.3g s, %d cycles; masses m1 %.4g kg, m2 %.4g kg, m3 %.4g kg "
           "(weight %.4g N); friction %.3g N, %.3g N m\n",
           o.prof.dwell, o.prof.reps, p.m1, p.m2, p.m3, (p.m1 + p.m2 + p.m3) * p.gravity,
           p.lin_friction, p.rot_friction);
    if (o.filter)
        printf("  wrench outputs low-passed: 4th-order Butterworth, %.4g Hz\n", o.cutoff);
    printf("\n");
    print_wrench_table("Disturbance wrench: bearings -> platform, world axes, about the "
                       "platform's geometric centre",
                       s, n, 0);
    char title[256];
    snprintf(title, sizeof title,
             "Sensor reading: platform -> sensor at (%.4g, %.4g, %.4g) m in platform "
             "coordinates, sensor axes",
             o.sensor.pos[0], o.sensor.pos[1], o.sensor.pos[2]);
    print_wrench_table(title, s, n, 1);

    hdrive_load_stats ls;
    hdrive_load_stats_compute(&p, s, n, &ls);
    printf("\nActuators (friction included):\n"
           "  linear: total force peak %.4g N; per actuator peak %.4g N, RMS %.4g N\n"
           "          (%d in parallel, legs at +-%.3g m; single-force model: each leg carries half)\n"
           "  rotary: torque peak %.4g N m, RMS %.4g N m\n\n",
           ls.lin_force_peak * p.lin_actuator_count, ls.lin_force_peak, ls.lin_force_rms,
           p.lin_actuator_count, p.lin_leg_offset, ls.rot_torque_peak, ls.rot_torque_rms);
    hdrive_limit_check checks[HDRIVE_NCHECKS];
    const int failed = hdrive_limit_checks(&p, &ls, checks);
    hdrive_print_limit_table(stdout, checks, HDRIVE_NCHECKS);
    printf("%s\n\n", failed ? "SOME LIMITS EXCEEDED" : "all limits met");
    print_load_dependent(&p, &p2, s, s2, n);
    /* the tool's Jacobian at 70 % of the beam's first move, both axes on their way (with the
       default profile) */
    st = print_tool_jacobian(model, data, &o.prof,
                             o.prof.dwell + o.prof.beam.delay + 0.7 * o.prof.beam.time);
    if (st < 0) {
        fprintf(stderr, "hdrive: tool Jacobian failed: %s: %s\n", mbd_status_name(st),
                mbd_last_message());
        rc = 1;
        goto done;
    }

    /* ---- output ---- */
    if (ex_make_dirs(o.out) != 0) {
        fprintf(stderr, "hdrive: cannot create directory '%s': %s\n", o.out, strerror(errno));
        rc = 1;
        goto done;
    }
    const size_t dl = strlen(o.out);
    char *csv = malloc(dl + 32), *gp = malloc(dl + 32), *tp = malloc(dl + 32);
    if (!csv || !gp || !tp) {
        free(csv);
        free(gp);
        free(tp);
        fprintf(stderr, "hdrive: out of memory\n");
        rc = 1;
        goto done;
    }
    snprintf(csv, dl + 32, "%s/hdrive.csv", o.out);
    snprintf(gp, dl + 32, "%s/hdrive.gp", o.out);
    snprintf(tp, dl + 32, "%s/tool_path.csv", o.out);
    if (hdrive_write_samples_csv(csv, s, n) != 0) {
        fprintf(stderr, "hdrive: writing '%s' failed: %s\n", csv, strerror(errno));
        rc = 1;
    } else if (write_tool_path(tp, s, n) != 0) {
        fprintf(stderr, "hdrive: writing '%s' failed: %s\n", tp, strerror(errno));
        rc = 1;
    } else {
        printf("wrote %s (t and the tool point)\n", tp);
        printf("wrote %s (%d columns, %zu rows)\n", csv, hdrive_csv_ncols(), n);
        if (!o.plots) {
            printf("plots: skipped (--no-plots)\n");
        } else if (write_plot_script(gp, &p) != 0) {
            fprintf(stderr, "hdrive: writing '%s' failed: %s\n", gp, strerror(errno));
            rc = 1;
        } else {
            const int g = ex_run_gnuplot(o.out, "hdrive.gp");
            if (g == 0)
                printf("wrote %s/{profiles,fig19_force_y,fig20_torque_x,fig21_torque_z,wrench,"
                       "actuators,tool_path}.png\n",
                       o.out);
            else if (g == 1)
                printf("plots: skipped, gnuplot not found (install gnuplot-nox; the script "
                       "is %s)\n",
                       gp);
            else {
                fprintf(stderr, "hdrive: gnuplot failed on %s\n", gp);
                rc = 1;
            }
        }
    }
    free(csv);
    free(gp);
    free(tp);
    if (!rc && failed)
        rc = 1;

done:
    free(s);
    free(s2);
    mbd_data_free(data);
    mbd_model_free(model);
    return rc;
}
