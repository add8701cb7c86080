/* options.c - the mbd tool's help texts and argument parsing (see cli.h). */
#include "cli.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- help -------------------------------------------------------------------------------- */

const char cli_help_top[] =
    "usage: mbd COMMAND MODEL [options]\n"
    "\n"
    "Multibody dynamics of a URDF model, row by row over a CSV trajectory.\n"
    "\n"
    "commands:\n"
    "  info   the tree: bodies, joints, DOF names in order, nq, nv, total mass\n"
    "  id     inverse dynamics: joint forces and the base wrench per row\n"
    "  mass   the joint-space mass matrix per row\n"
    "  fd     forward dynamics: joint accelerations per row\n"
    "  simulate  integrate the motion from an initial state under given joint forces\n"
    "  identify  the inertial parameters from measured joint forces or base wrench\n"
    "  help   help on a command (also: mbd COMMAND --help)\n"
    "\n"
    "Exit status: 0 success, 1 bad input (file, model or row), 2 usage error.\n"
    "  --version         the version of mbd and libmbd\n"
    "\n"
    "See man mbd, or docs/cli.md, for the columns and conventions.\n";

#define MODEL_OPTIONS                                                                          \
    "  --floating-base   attach the root link to the world by a 6-DOF floating joint\n"        \
    "                    named base (DOFs base.x base.y base.z base.theta base.psi\n"          \
    "                    base.phi)\n"                                                         \
    "  --no-merge        keep bodies joined by fixed joints separate\n"                       \
    "  --strict          reject suspicious inertias instead of warning\n"                     \
    "  --freeze-massless fix the joints of massless leaf links (a warning each)\n"            \
    "  --armature VALUE  rotor inertia on every 1-DOF joint's coordinate\n"                  \
    "  --no-mimic        <mimic> joints as independent DOFs, not coupled\n"

#define IO_OPTIONS                                                                             \
    "  -i, --input FILE  input CSV (required; - for standard input)\n"                        \
    "  -o, --output FILE output CSV (default: standard output). A regular file (also\n"       \
    "                    through a symbolic link, which stays) is written to a temporary\n"  \
    "                    file and renamed: complete or absent. Devices, FIFOs and - are\n"   \
    "                    written as a stream.\n"                                              \
    "  --precision N     significant digits, 1..17 (default: the fewest that read back\n"    \
    "                    to the same double, so the output is exact)\n"                      \
    "  --threads N       worker threads (default: one per CPU); the output keeps the\n"      \
    "                    input's row order\n"                                                 \
    "  --ignore-unmatched-columns\n"                                                           \
    "                    accept q., qd., qdd. and tau. columns that name no DOF of the\n"    \
    "                    model (by default an error)\n"

static const char help_info[] =
    "usage: mbd info MODEL [--floating-base] [--no-merge] [--strict] [--freeze-massless]\n"
    "                [--armature VALUE] [--no-mimic]\n"
    "\n"
    "Prints the model's tree (each body with its parent, joint, joint type, mass and DOF\n"
    "names), the DOF names in order, nq, nv and the total mass. Model warnings go to stderr.\n"
    "\n"
    "options:\n" MODEL_OPTIONS "  -h, --help        this help\n";

static const char help_id[] =
    "usage: mbd id MODEL -i STATES.csv [-o OUT.csv] [options]\n"
    "\n"
    "Inverse dynamics for each row. Input columns (by header name, any order):\n"
    "  q.NAME, qd.NAME, qdd.NAME for every DOF NAME (see mbd info); an optional t column\n"
    "  is copied to the output; columns without these prefixes are ignored.\n"
    "Output columns: [t,] tau.NAME for every DOF, then\n"
    "  base.tx base.ty base.tz base.fx base.fy base.fz: the wrench [torque; force] the\n"
    "  world (for a floating base: the bearings) applies to the mechanism, by default in\n"
    "  world axes about the world origin (as mbd_base_wrench with point NULL).\n"
    "tau of a translation or rotation axis is a force or torque. For the angular DOFs of\n"
    "a floating (base.theta base.psi base.phi) or spherical joint it is E^T n: the torque\n"
    "n the joint transmits (about its origin, in its parent's axes: the world's for the\n"
    "floating base) times the transpose of the matrix E that maps the Tait-Bryan rates to\n"
    "the angular velocity in those axes (omega = E qd); a generalised force conjugate to\n"
    "the angle rates, not a torque component (see docs/conventions.md).\n"
    "\n"
    "base wrench:\n"
    "  --wrench-axes world|root\n"
    "                    the axes of base.*: the world's (default) or the root body's\n"
    "  --wrench-point world|root|X,Y,Z\n"
    "                    the point the torque is taken about: the world origin (default),\n"
    "                    the root body's origin, or the point X,Y,Z given in the\n"
    "                    coordinates of the chosen axes (world, or root body frame)\n"
    "\n"
    "derivatives:\n"
    "  --derivatives     after base.*, also dtau/dq and dtau/dqd (nv x nv each, as\n"
    "                    mbd_inverse_dynamics_derivatives): columns dtau_dq.ROW.COL for\n"
    "                    every DOF ROW and COL in row-major order (ROW the tau, COL the\n"
    "                    DOF moved), then dtau_dqd.ROW.COL. Column COL of dtau_dq is the\n"
    "                    derivative along the velocity space: for a free joint a\n"
    "                    tangent-space perturbation (translation in parent axes, rotation\n"
    "                    about the body's own axes), for every other joint d/dq.COL\n"
    "\n"
    "options:\n" MODEL_OPTIONS IO_OPTIONS "  -h, --help        this help\n";

static const char help_mass[] =
    "usage: mbd mass MODEL -i STATES.csv [-o OUT.csv] [options]\n"
    "\n"
    "The mass matrix M(q) for each row. Input columns: q.NAME for every DOF (an optional t\n"
    "is copied, columns without the q., qd., qdd., tau. prefixes are ignored). Output:\n"
    "[t,] M.i.j for i, j = 0 .. nv-1 in row-major order (DOF indices as listed by mbd info).\n"
    "\n"
    "options:\n" MODEL_OPTIONS IO_OPTIONS "  -h, --help        this help\n";

static const char help_fd[] =
    "usage: mbd fd MODEL -i STATES.csv [-o OUT.csv] [options]\n"
    "\n"
    "Forward dynamics for each row: qdd = M(q)^-1 (tau - h(q, qd)), by the articulated-body\n"
    "algorithm. Input columns: q.NAME, qd.NAME, tau.NAME for every DOF (an optional t is\n"
    "copied, columns without these prefixes are ignored). Output: [t,] qdd.NAME for every\n"
    "DOF. tau of a floating or spherical joint's angular DOFs is E^T n (see mbd id --help).\n"
    "\n"
    "options:\n" MODEL_OPTIONS IO_OPTIONS "  -h, --help        this help\n";

static const char help_simulate[] =
    "usage: mbd simulate MODEL (--q0 LIST [--qd0 LIST] | -i INITIAL.csv) --t-end T\n"
    "                    [--tau LIST | --tau FORCES.csv] [--dt DT] [--integrator NAME]\n"
    "                    [--rtol R] [--atol A] [-o OUT.csv] [options]\n"
    "\n"
    "Integrates the model's motion from t0 to T under the given joint forces (no external\n"
    "loads). Output: t, q.NAME for every coordinate, qd.NAME for every DOF; the first row is\n"
    "the initial state, then one row per step (DOPRI5: per accepted step).\n"
    "\n"
    "initial state (one of):\n"
    "  --q0 LIST         comma-separated coordinates in the order of mbd info (t0 = 0)\n"
    "  --qd0 LIST        their rates (default: all zero); only with --q0\n"
    "  -i, --input FILE  a CSV with one row: q.NAME for every coordinate, qd.NAME for every\n"
    "                    DOF (all or none; none: at rest), optional t (t0; default 0)\n"
    "joint forces:\n"
    "  --tau LIST        constant joint forces, one per DOF (default: all zero)\n"
    "  --tau FILE        a CSV with columns t and tau.NAME for every DOF, t increasing:\n"
    "                    linear in t between rows, held before the first and after the last\n"
    "integration:\n"
    "  --t-end T         end time (required, >= t0); the last step lands on it\n"
    "  --dt DT           step (default 1e-3); DOPRI5: the first step\n"
    "  --integrator NAME rk4 (default), euler (semi-implicit), dopri5 (adaptive)\n"
    "  --rtol R, --atol A  DOPRI5 error tolerances (default 1e-8, 1e-10)\n"
    "\n"
    "options:\n" MODEL_OPTIONS
    "  -o, --output FILE output CSV (default: standard output); written to a\n"
    "                    temporary file and renamed, so it is complete or absent\n"
    "  --precision N     significant digits of q and qd, 1..17 (default: the fewest\n"
    "                    that read back exactly); t is always written that way\n"
    "  --ignore-unmatched-columns\n"
    "                    accept q., qd., qdd. and tau. columns in -i and --tau files that\n"
    "                    name no coordinate or DOF of the model (by default an error)\n"
    "  -h, --help        this help\n";

static const char help_identify[] =
    "usage: mbd identify MODEL -i DATA.csv [-o PARAMS.csv] [--from tau|base|both]\n"
    "                    [--sigma-tau S] [--sigma-torque S] [--sigma-force S]\n"
    "                    [--prior-std R] [--rank-tol TOL] [--base-out BASE.csv] [options]\n"
    "\n"
    "Identifies the inertial parameters of the model's bodies from measurements. Each row\n"
    "of DATA.csv (columns by header name, any order, others ignored) has q.NAME, qd.NAME,\n"
    "qdd.NAME for every DOF NAME and the measured joint forces tau.NAME (as mbd id writes\n"
    "them, armature included: it is subtracted) and/or the measured base wrench base.tx\n"
    "base.ty base.tz base.fx base.fy base.fz (world axes about the world origin, mbd id's\n"
    "default). The regressor rows of every sample are stacked, the base parameters (the\n"
    "identifiable combinations) found by QR with column pivoting, and fitted by weighted\n"
    "least squares; then full parameters that are physical (positive mass, inertia PSD\n"
    "with the triangle inequality), nearest the model's own among those with the same\n"
    "base parameters. The report (base parameters with standard deviations, condition\n"
    "number, residual, physicality) goes to standard output, or to standard error when\n"
    "the parameters go to standard output.\n"
    "Output: body,m,mc_x,mc_y,mc_z,I_xx,I_xy,I_xz,I_yy,I_yz,I_zz per body (mass, first\n"
    "moment m c, inertia about the body origin in body axes).\n"
    "\n"
    "fit:\n"
    "  --from tau|base|both\n"
    "                    the measurements to fit: the joint forces (default), the base\n"
    "                    wrench, or both\n"
    "  --sigma-tau S     noise standard deviation of tau (default 1); rows are weighted\n"
    "                    by 1/S^2\n"
    "  --sigma-torque S  of base.tx, base.ty, base.tz (default 1)\n"
    "  --sigma-force S   of base.fx, base.fy, base.fz (default 1)\n"
    "  --prior-std R     a Gaussian prior on each base parameter: mean that of the model,\n"
    "                    standard deviation R times its magnitude (default: no prior)\n"
    "  --rank-tol TOL    pivots below TOL times the first are not identifiable (default\n"
    "                    1e-9)\n"
    "  --base-out FILE   also write the base parameters: base,value,std_dev, each named\n"
    "                    by its independent column (BODY.m, BODY.mc_x, ..., BODY.I_zz)\n"
    "\n"
    "options:\n" MODEL_OPTIONS
    "  -i, --input FILE  input CSV (required; - for standard input)\n"
    "  -o, --output FILE output CSV (default: standard output); written to a\n"
    "                    temporary file and renamed, so it is complete or absent\n"
    "  --precision N     significant digits, 1..17 (default: the fewest that read back\n"
    "                    exactly)\n"
    "  --ignore-unmatched-columns\n"
    "                    accept q., qd., qdd. and tau. columns that name no DOF of the\n"
    "                    model (by default an error)\n"
    "  -h, --help        this help\n";

/* ---- options ------------------------------------------------------------------------------ */

static const struct {
    const char *name;
    const char *help;
} commands[] = {
    [CMD_INFO] = {"info", help_info},
    [CMD_ID] = {"id", help_id},
    [CMD_MASS] = {"mass", help_mass},
    [CMD_FD] = {"fd", help_fd},
    [CMD_SIMULATE] = {"simulate", help_simulate},
    [CMD_IDENTIFY] = {"identify", help_identify},
};

const char *cli_command_name(command cmd)
{
    return commands[cmd].name;
}

const char *cli_command_help(command cmd)
{
    return commands[cmd].help;
}

int cli_find_command(const char *name)
{
    for (int c = 0; c < CMD_COUNT; c++)
        if (strcmp(name, commands[c].name) == 0)
            return c;
    return -1;
}

static int usage_error(command cmd, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "mbd %s: ", commands[cmd].name);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\ntry 'mbd %s --help'\n", cli_command_name(cmd));
    return EXIT_USAGE;
}

/* The value of an option that takes one: "--opt=V", "-oV" or the next argument. */
static const char *option_value(int argc, char **argv, int *i, const char *arg,
                                size_t namelen)
{
    if (arg[namelen] == '=')
        return arg + namelen + 1;
    if (arg[namelen] != '\0')  /* only short options get here with attached text */
        return arg + namelen;
    if (*i + 1 >= argc)
        return NULL;
    return argv[++*i];
}

/* Length of the long option name if arg is "--name" or "--name=...", else 0. */
static size_t long_option(const char *arg, const char *name)
{
    size_t n = strlen(name);
    return strncmp(arg, name, n) == 0 && (arg[n] == '\0' || arg[n] == '=') ? n : 0;
}

/* The simulate command's own options; returns 1 if arg was one (value checked), 0 if not,
 * or -2 - exit code on a usage error. */
static int parse_simulate_option(int argc, char **argv, int *i, cli_options *o)
{
    const char *a = argv[*i];
    static const char *const lists[] = {"--q0", "--qd0", "--tau"};
    static const char *const numbers[] = {"--t-end", "--dt", "--rtol", "--atol"};
    size_t n;
    for (int k = 0; k < 3; k++) {
        if ((n = long_option(a, lists[k])) != 0) {
            const char *v = option_value(argc, argv, i, a, n);
            if (!v || !*v)
                return -2 - usage_error(CMD_SIMULATE, "option '%s' needs a value", lists[k]);
            *(k == 0 ? &o->q0 : k == 1 ? &o->qd0 : &o->tau) = v;
            return 1;
        }
    }
    for (int k = 0; k < 4; k++) {
        if ((n = long_option(a, numbers[k])) != 0) {
            const char *v = option_value(argc, argv, i, a, n);
            double x;
            if (!v || csv_parse_double(v, &x) != 0)
                return -2 - usage_error(CMD_SIMULATE, "option '%s' needs a finite number",
                                        numbers[k]);
            if ((k == 1 && !(x > 0.0)) || (k >= 2 && x < 0.0))
                return -2 - usage_error(CMD_SIMULATE, "option '%s' must be %s", numbers[k],
                                        k == 1 ? "positive" : "zero or positive");
            *(k == 0 ? &o->t_end : k == 1 ? &o->dt : k == 2 ? &o->rtol : &o->atol) = x;
            o->has_t_end |= k == 0;
            return 1;
        }
    }
    if ((n = long_option(a, "--integrator")) != 0) {
        const char *v = option_value(argc, argv, i, a, n);
        if (v && strcmp(v, "rk4") == 0)
            o->integrator = MBD_INTEGRATOR_RK4;
        else if (v && strcmp(v, "euler") == 0)
            o->integrator = MBD_INTEGRATOR_SEMI_IMPLICIT_EULER;
        else if (v && strcmp(v, "dopri5") == 0)
            o->integrator = MBD_INTEGRATOR_DOPRI5;
        else
            return -2 - usage_error(CMD_SIMULATE, "--integrator needs rk4, euler or dopri5");
        return 1;
    }
    return 0;
}

/* The identify command's own options, as parse_simulate_option. */
static int parse_identify_option(int argc, char **argv, int *i, cli_options *o)
{
    const char *a = argv[*i];
    static const char *const numbers[] = {"--sigma-tau", "--sigma-torque", "--sigma-force",
                                          "--prior-std", "--rank-tol"};
    size_t n;
    for (int k = 0; k < 5; k++) {
        if ((n = long_option(a, numbers[k])) != 0) {
            const char *v = option_value(argc, argv, i, a, n);
            double x;
            if (!v || csv_parse_double(v, &x) != 0)
                return -2 - usage_error(CMD_IDENTIFY, "option '%s' needs a finite number",
                                        numbers[k]);
            if ((k < 3 && !(x > 0.0)) || (k >= 3 && x < 0.0))
                return -2 - usage_error(CMD_IDENTIFY, "option '%s' must be %s", numbers[k],
                                        k < 3 ? "positive" : "zero or positive");
            double *dst[] = {&o->sigma_tau, &o->sigma_torque, &o->sigma_force, &o->prior_std,
                             &o->rank_tol};
            *dst[k] = x;
            return 1;
        }
    }
    if ((n = long_option(a, "--from")) != 0) {
        const char *v = option_value(argc, argv, i, a, n);
        if (v && strcmp(v, "tau") == 0)
            o->from = FROM_TAU;
        else if (v && strcmp(v, "base") == 0)
            o->from = FROM_BASE;
        else if (v && strcmp(v, "both") == 0)
            o->from = FROM_BOTH;
        else
            return -2 - usage_error(CMD_IDENTIFY, "--from needs tau, base or both");
        return 1;
    }
    if ((n = long_option(a, "--base-out")) != 0) {
        const char *v = option_value(argc, argv, i, a, n);
        if (!v || !*v)
            return -2 - usage_error(CMD_IDENTIFY, "option '--base-out' needs a file name");
        o->base_out = v;
        return 1;
    }
    return 0;
}

/* "X,Y,Z" into p: 0, or -1 unless it is three finite numbers */
static int parse_point(const char *v, double p[3])
{
    char buf[256];
    size_t n = strlen(v);
    if (n >= sizeof buf)
        return -1;
    memcpy(buf, v, n + 1);
    char *f[3];
    size_t count = 0;
    const char *err;
    if (csv_split(buf, f, NULL, 3, &count, &err) != 0 || count != 3)
        return -1;
    for (int k = 0; k < 3; k++)
        if (csv_parse_double(f[k], &p[k]) != 0)
            return -1;
    return 0;
}

/* Returns -1 when the arguments are fine, else the exit code (0 after --help). */
int cli_parse_options(command cmd, int argc, char **argv, cli_options *o)
{
    memset(o, 0, sizeof *o);
    o->cmd = cmd;
    o->precision = 0;
    o->urdf = mbd_urdf_default_options();
    mbd_sim_options sd = mbd_sim_default_options();
    o->dt = sd.dt;
    o->rtol = sd.rtol;
    o->atol = sd.atol;
    o->integrator = sd.integrator;
    o->from = FROM_TAU;
    o->sigma_tau = o->sigma_force = o->sigma_torque = 1.0;
    int io = cmd != CMD_INFO;
    int rows = cmd == CMD_ID || cmd == CMD_MASS || cmd == CMD_FD;
    int only_positional = 0;
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (only_positional || a[0] != '-' || strcmp(a, "-") == 0) {
            if (o->model)
                return usage_error(cmd, "unexpected argument '%s'", a);
            o->model = a;
            continue;
        }
        int so = cmd == CMD_SIMULATE   ? parse_simulate_option(argc, argv, &i, o)
                 : cmd == CMD_IDENTIFY ? parse_identify_option(argc, argv, &i, o)
                                       : 0;
        if (so < 0)
            return -2 - so;
        if (so) {
            continue;
        } else if (strcmp(a, "--") == 0) {
            only_positional = 1;
        } else if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            fputs(commands[cmd].help, stdout);
            return EXIT_OK;
        } else if (strcmp(a, "--floating-base") == 0) {
            o->urdf.floating_base = 1;
        } else if (strcmp(a, "--no-merge") == 0) {
            o->urdf.merge_fixed = 0;
        } else if (strcmp(a, "--strict") == 0) {
            o->urdf.strict = 1;
        } else if (strcmp(a, "--freeze-massless") == 0) {
            o->urdf.freeze_massless = 1;
        } else if (strcmp(a, "--no-mimic") == 0) {
            o->urdf.no_mimic = 1;
        } else if (long_option(a, "--armature")) {
            const char *v = option_value(argc, argv, &i, a, 10);
            if (!v || csv_parse_double(v, &o->urdf.armature_default) || o->urdf.armature_default < 0)
                return usage_error(cmd, "--armature needs a finite number >= 0");
        } else if (io && (strncmp(a, "-i", 2) == 0 || strncmp(a, "--input", 7) == 0) &&
                   (a[1] == 'i' || a[7] == '\0' || a[7] == '=')) {
            const char *v = option_value(argc, argv, &i, a, a[1] == 'i' ? 2 : 7);
            if (!v || !*v)
                return usage_error(cmd, "option '%s' needs a file name", a);
            o->input = v;
        } else if (io && (strncmp(a, "-o", 2) == 0 || strncmp(a, "--output", 8) == 0) &&
                   (a[1] == 'o' || a[8] == '\0' || a[8] == '=')) {
            const char *v = option_value(argc, argv, &i, a, a[1] == 'o' ? 2 : 8);
            if (!v || !*v)
                return usage_error(cmd, "option '%s' needs a file name", a);
            o->output = v;
        } else if (io && strncmp(a, "--precision", 11) == 0 && (a[11] == '\0' || a[11] == '=')) {
            const char *v = option_value(argc, argv, &i, a, 11);
            char *end;
            long p = v ? (errno = 0, strtol(v, &end, 10)) : 0;
            if (!v || end == v || *end != '\0' || errno || p < 1 || p > 17)
                return usage_error(cmd, "--precision needs a whole number from 1 to 17");
            o->precision = (int)p;
        } else if (rows && long_option(a, "--threads")) {
            const char *v = option_value(argc, argv, &i, a, 9);
            char *end;
            long p = v ? (errno = 0, strtol(v, &end, 10)) : 0;
            if (!v || end == v || *end != '\0' || errno || p < 1 || p > 256)
                return usage_error(cmd, "--threads needs a whole number from 1 to 256");
            o->threads = (int)p;
        } else if ((rows || cmd == CMD_SIMULATE || cmd == CMD_IDENTIFY) &&
                   strcmp(a, "--ignore-unmatched-columns") == 0) {
            o->ignore_unmatched = 1;
        } else if (cmd == CMD_ID && strcmp(a, "--derivatives") == 0) {
            o->derivatives = 1;
        } else if (cmd == CMD_ID && long_option(a, "--wrench-axes")) {
            const char *v = option_value(argc, argv, &i, a, 13);
            if (v && strcmp(v, "world") == 0)
                o->wrench_axes = WRENCH_WORLD;
            else if (v && strcmp(v, "root") == 0)
                o->wrench_axes = WRENCH_ROOT;
            else
                return usage_error(cmd, "--wrench-axes needs world or root");
        } else if (cmd == CMD_ID && long_option(a, "--wrench-point")) {
            const char *v = option_value(argc, argv, &i, a, 14);
            if (v && strcmp(v, "world") == 0) {
                o->wrench_point = WRENCH_WORLD;
            } else if (v && strcmp(v, "root") == 0) {
                o->wrench_point = WRENCH_ROOT;
            } else if (v && parse_point(v, o->wrench_xyz) == 0) {
                o->wrench_point = WRENCH_GIVEN;
            } else {
                return usage_error(cmd, "--wrench-point needs world, root or X,Y,Z (three "
                                        "finite numbers)");
            }
        } else {
            return usage_error(cmd, "unknown option '%s'", a);
        }
    }
    if (!o->model)
        return usage_error(cmd, "no MODEL given");
    if (cmd == CMD_SIMULATE) {
        if (!o->input == !o->q0)
            return usage_error(cmd, "give the initial state by either --q0 or -i INITIAL.csv");
        if (o->qd0 && !o->q0)
            return usage_error(cmd, "--qd0 goes with --q0 (with -i, the rates are qd. columns)");
        if (!o->has_t_end)
            return usage_error(cmd, "no end time: give --t-end T");
        if (!(o->rtol + o->atol > 0.0))
            return usage_error(cmd, "--rtol and --atol cannot both be 0");
    } else if (io && !o->input) {
        return usage_error(cmd, cmd == CMD_IDENTIFY ? "no input: give -i DATA.csv"
                                                    : "no input: give -i STATES.csv");
    }
    return -1;
}
