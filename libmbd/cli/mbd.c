/*
 * mbd.c - the mbd command: model summaries, inverse dynamics, mass matrices and forward
 * dynamics of URDF models over CSV trajectories, and simulation from an initial state.
 * Built on the public headers only.
 *
 * Exit codes: 0 success, 1 bad input (file, model, row), 2 usage. docs/cli.md has the
 * columns and the sign conventions.
 */
#include "csv.h"

#include "mbd.h"
#include "mbd_sim.h"
#include "mbd_urdf.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { EXIT_OK = 0, EXIT_INPUT = 1, EXIT_USAGE = 2 };

/* ---- help -------------------------------------------------------------------------------- */

static const char help_top[] =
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
    "  help   help on a command (also: mbd COMMAND --help)\n"
    "\n"
    "Exit status: 0 success, 1 bad input (file, model or row), 2 usage error.\n"
    "See docs/cli.md for the columns and conventions.\n";

#define MODEL_OPTIONS                                                                          \
    "  --floating-base   attach the root link to the world by a 6-DOF floating joint\n"        \
    "                    (DOFs base.x base.y base.z base.theta base.psi base.phi)\n"          \
    "  --no-merge        keep bodies joined by fixed joints separate\n"                       \
    "  --strict          reject suspicious inertias instead of warning\n"                    \
    "  --freeze-massless fix the joints of massless leaf links (a warning each)\n"            \
    "  --armature VALUE  rotor inertia on every 1-DOF joint's coordinate\n"                  \
    "  --no-mimic        <mimic> joints as independent DOFs, not coupled\n"

#define IO_OPTIONS                                                                             \
    "  -i, --input FILE  input CSV (required; - for standard input)\n"                        \
    "  -o, --output FILE output CSV (default: standard output); written to a\n"               \
    "                    temporary file and renamed, so it is complete or absent\n"           \
    "  --precision N     significant digits, 1..17 (default 17, which round-trips)\n"

static const char help_info[] =
    "usage: mbd info MODEL [--floating-base] [--no-merge] [--strict]\n"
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
    "  is copied to the output; other columns are ignored.\n"
    "Output columns: [t,] tau.NAME for every DOF, then\n"
    "  base.fx base.fy base.fz base.tx base.ty base.tz: the wrench the world (for a\n"
    "  floating base: the bearings) applies to the root body, in world axes, about the\n"
    "  origin of the root body's frame.\n"
    "\n"
    "options:\n" MODEL_OPTIONS IO_OPTIONS "  -h, --help        this help\n";

static const char help_mass[] =
    "usage: mbd mass MODEL -i STATES.csv [-o OUT.csv] [options]\n"
    "\n"
    "The mass matrix M(q) for each row. Input columns: q.NAME for every DOF (an optional t\n"
    "is copied, other columns are ignored). Output: [t,] M.i.j for i, j = 0 .. nv-1 in\n"
    "row-major order (DOF indices as listed by mbd info).\n"
    "\n"
    "options:\n" MODEL_OPTIONS IO_OPTIONS "  -h, --help        this help\n";

static const char help_fd[] =
    "usage: mbd fd MODEL -i STATES.csv [-o OUT.csv] [options]\n"
    "\n"
    "Forward dynamics for each row: qdd = M(q)^-1 (tau - h(q, qd)), by the articulated-body\n"
    "algorithm. Input columns: q.NAME, qd.NAME, tau.NAME for every DOF (an optional t is\n"
    "copied, other columns are ignored). Output: [t,] qdd.NAME for every DOF.\n"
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
    "  --precision N     significant digits of q and qd, 1..17 (default 17); t is\n"
    "                    written in the fewest digits that read back exactly\n"
    "  -h, --help        this help\n";

/* ---- options ------------------------------------------------------------------------------ */

typedef enum command { CMD_INFO, CMD_ID, CMD_MASS, CMD_FD, CMD_SIMULATE } command;

static const struct {
    const char *name;
    const char *help;
} commands[] = {
    [CMD_INFO] = {"info", help_info},
    [CMD_ID] = {"id", help_id},
    [CMD_MASS] = {"mass", help_mass},
    [CMD_FD] = {"fd", help_fd},
    [CMD_SIMULATE] = {"simulate", help_simulate},
};

typedef struct cli_options {
    command cmd;
    const char *model;
    const char *input;
    const char *output;
    int precision;
    mbd_urdf_options urdf;
    /* simulate */
    const char *q0, *qd0, *tau;
    double t_end, dt, rtol, atol;
    int has_t_end;
    mbd_integrator integrator;
} cli_options;

static int usage_error(command cmd, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "mbd %s: ", commands[cmd].name);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\ntry 'mbd %s --help'\n", commands[cmd].name);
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

/* Returns -1 when the arguments are fine, else the exit code (0 after --help). */
static int parse_options(command cmd, int argc, char **argv, cli_options *o)
{
    memset(o, 0, sizeof *o);
    o->cmd = cmd;
    o->precision = 17;
    o->urdf = mbd_urdf_default_options();
    mbd_sim_options sd = mbd_sim_default_options();
    o->dt = sd.dt;
    o->rtol = sd.rtol;
    o->atol = sd.atol;
    o->integrator = sd.integrator;
    int io = cmd != CMD_INFO;
    int only_positional = 0;
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (only_positional || a[0] != '-' || strcmp(a, "-") == 0) {
            if (o->model)
                return usage_error(cmd, "unexpected argument '%s'", a);
            o->model = a;
            continue;
        }
        int so = cmd == CMD_SIMULATE ? parse_simulate_option(argc, argv, &i, o) : 0;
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
        return usage_error(cmd, "no input: give -i STATES.csv");
    }
    return -1;
}

/* ---- model --------------------------------------------------------------------------------- */

/* Loads the model, prints its warnings on stderr. Returns 0 or EXIT_INPUT. */
static int load_model(const cli_options *o, mbd_model **model)
{
    *model = NULL;
    int st = mbd_urdf_load_file(o->model, &o->urdf, model);
    if (st < 0 || !*model) {
        const char *msg = mbd_last_message();
        fprintf(stderr, "mbd %s: cannot load '%s': %s\n", commands[o->cmd].name, o->model,
                msg && *msg ? msg : mbd_status_name(st));
        if (*model)
            mbd_model_free(*model);
        *model = NULL;
        return EXIT_INPUT;
    }
    const char *w = mbd_model_warnings(*model);
    if (w && *w) {
        /* one warning per line */
        for (const char *s = w; *s;) {
            const char *nl = strchr(s, '\n');
            int len = nl ? (int)(nl - s) : (int)strlen(s);
            if (len > 0)
                fprintf(stderr, "%s: warning: %.*s\n", o->model, len, s);
            s += len + (nl != NULL);
        }
    } else if (st > 0) {
        fprintf(stderr, "%s: warning: %s\n", o->model, mbd_last_message());
    }
    return 0;
}

static const char *joint_type_name(mbd_joint_type t)
{
    switch (t) {
    case MBD_JOINT_FIXED: return "fixed";
    case MBD_JOINT_REVOLUTE: return "revolute";
    case MBD_JOINT_PRISMATIC: return "prismatic";
    case MBD_JOINT_HELICAL: return "helical";
    case MBD_JOINT_SPHERICAL: return "spherical";
    case MBD_JOINT_FLOATING: return "floating";
    case MBD_JOINT_FREE: return "free";
    }
    return "?";
}

static int text_width(const char *s)
{
    return s ? (int)strlen(s) : 1;
}

/* one body line, then its children, depth first */
static void print_subtree(const mbd_model *m, int body, int depth, int wbody, int wparent,
                          int wjoint)
{
    mbd_body_def d;
    mbd_body_def_get(m, body, &d);
    int parent = mbd_body_parent(m, body);
    const char *pname = parent == MBD_WORLD ? "world" : mbd_body_name(m, parent);
    const char *jname = d.joint == MBD_JOINT_FIXED || !d.joint_name ? "-" : d.joint_name;
    int a = mbd_body_dof_address(m, body), n = mbd_body_dof_count(m, body);
    printf("  %*s%-*s  %-*s  %-*s  %-9s  %-*.6g", 2 * depth, "", wbody - 2 * depth,
           mbd_body_name(m, body), wparent, pname, wjoint, jname, joint_type_name(d.joint),
           n > 0 || d.mimic_body >= 0 ? 12 : 1, d.mass);
    for (int k = 0; k < n; k++)
        printf(" %s", mbd_model_dof_name(m, a + k));
    mbd_body_def p;   /* a mimic joint: its coupling instead of a DOF */
    if (d.mimic_body >= 0 && mbd_body_def_get(m, d.mimic_body, &p) == MBD_OK)
        printf(" (mimic: %.15g %s + %.15g)", d.mimic_multiplier, p.joint_name, d.mimic_offset);
    printf("\n");
    int nb = mbd_model_body_count(m);
    for (int c = body + 1; c < nb; c++)
        if (mbd_body_parent(m, c) == body)
            print_subtree(m, c, depth + 1, wbody, wparent, wjoint);
}

static int cmd_info(const cli_options *o)
{
    mbd_model *m;
    int rc = load_model(o, &m);
    if (rc)
        return rc;
    int nb = mbd_model_body_count(m), nv = mbd_model_nv(m), nq = mbd_model_nq(m);
    double g[3];
    mbd_model_gravity(m, g);

    /* column widths; depth is bounded by the body count */
    int *depth = calloc((size_t)nb + 1, sizeof *depth);
    if (!depth) {
        fprintf(stderr, "mbd info: out of memory\n");
        mbd_model_free(m);
        return EXIT_INPUT;
    }
    int wbody = 4, wparent = 6, wjoint = 5;
    for (int b = 0; b < nb; b++) {
        mbd_body_def d;
        mbd_body_def_get(m, b, &d);
        int p = mbd_body_parent(m, b);
        depth[b] = p == MBD_WORLD ? 0 : depth[p] + 1;
        int w = 2 * depth[b] + text_width(mbd_body_name(m, b));
        wbody = w > wbody ? w : wbody;
        w = p == MBD_WORLD ? 5 : text_width(mbd_body_name(m, p));
        wparent = w > wparent ? w : wparent;
        w = d.joint == MBD_JOINT_FIXED ? 1 : text_width(d.joint_name);
        wjoint = w > wjoint ? w : wjoint;
    }
    free(depth);

    printf("model:      %s\n", o->model);
    printf("bodies:     %d\n", nb);
    printf("nq:         %d\n", nq);
    printf("nv:         %d\n", nv);
    printf("total mass: %.15g kg\n", mbd_model_total_mass(m));
    printf("gravity:    %.15g %.15g %.15g m/s^2\n", g[0], g[1], g[2]);
    printf("\ntree:\n");
    printf("  %-*s  %-*s  %-*s  %-9s  %-12s DOFs\n", wbody, "body", wparent, "parent", wjoint,
           "joint", "type", "mass");
    for (int b = 0; b < nb; b++)
        if (mbd_body_parent(m, b) == MBD_WORLD)
            print_subtree(m, b, 0, wbody, wparent, wjoint);
    printf("\ndofs:\n");
    for (int i = 0; i < nv; i++)
        printf("  %d %s\n", i, mbd_model_dof_name(m, i));
    mbd_model_free(m);
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "mbd info: error writing to standard output\n");
        return EXIT_INPUT;
    }
    return EXIT_OK;
}

/* ---- per-row commands ---------------------------------------------------------------------- */

/* Work for one of id, mass, fd: the model, workspace and the row's vectors. */
typedef struct job {
    const cli_options *opt;
    mbd_model *model;
    mbd_data *data;
    int nq, nv;
    int *qidx;            /* q index of DOF i (q columns are named after DOFs) */
    double *q, *qd, *qdd, *tau, *out;
    int nout;
    int root;             /* first body attached to the world */
    int nroots;
} job;

/* An input column the command needs, and where its value goes. */
typedef struct need {
    char *name;
    double *dst;
    int col;              /* header index, -1 if absent */
} need;

static void report(const csv_reader *r, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s:%ld: ", r->name, r->line);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static char *join(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    char *s = malloc(la + lb + 1);
    if (s) {
        memcpy(s, a, la);
        memcpy(s + la, b, lb + 1);
    }
    return s;
}

static void job_free(job *J)
{
    free(J->qidx);
    free(J->q);
    free(J->qd);
    free(J->qdd);
    free(J->tau);
    free(J->out);
    mbd_data_free(J->data);
    mbd_model_free(J->model);
    memset(J, 0, sizeof *J);
}

static double *alloc_vec(int n)
{
    return calloc((size_t)(n > 0 ? n : 1), sizeof(double));
}

static int job_init(job *J, const cli_options *o)
{
    memset(J, 0, sizeof *J);
    J->opt = o;
    int rc = load_model(o, &J->model);
    if (rc)
        return rc;
    const char *cmd = commands[o->cmd].name;
    J->nq = mbd_model_nq(J->model);
    J->nv = mbd_model_nv(J->model);
    int nv = J->nv, nb = mbd_model_body_count(J->model);
    J->qidx = malloc((size_t)(nv > 0 ? nv : 1) * sizeof *J->qidx);
    J->q = alloc_vec(J->nq);
    J->qd = alloc_vec(nv);
    J->qdd = alloc_vec(nv);
    J->tau = alloc_vec(nv);
    J->nout = o->cmd == CMD_ID ? nv + 6 : o->cmd == CMD_MASS ? nv * nv : nv;
    J->out = alloc_vec(J->nout);
    J->data = mbd_data_create(J->model);
    if (!J->qidx || !J->q || !J->qd || !J->qdd || !J->tau || !J->out ||
        !J->data) {
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
        job_free(J);
        return EXIT_INPUT;
    }

    /* q columns carry DOF names, which needs one coordinate per DOF in every joint */
    int ok = J->nq == nv;
    for (int i = 0; i < nv; i++)
        J->qidx[i] = -1;
    J->root = -1;
    for (int b = 0; b < nb && ok; b++) {
        if (mbd_body_parent(J->model, b) == MBD_WORLD) {
            if (J->root < 0)
                J->root = b;
            J->nroots++;
        }
        int a = mbd_body_dof_address(J->model, b), n = mbd_body_dof_count(J->model, b);
        int qa = mbd_body_q_address(J->model, b);
        for (int k = 0; k < n && ok; k++) {
            ok = a + k < nv && qa + k < J->nq && J->qidx[a + k] < 0;
            if (ok)
                J->qidx[a + k] = qa + k;
        }
    }
    for (int i = 0; i < nv && ok; i++)
        ok = J->qidx[i] >= 0;
    if (!ok || J->root < 0) {
        fprintf(stderr, "mbd %s: '%s': %s\n", cmd, o->model,
                J->root < 0 ? "the model has no body attached to the world"
                            : "the model's coordinates do not map one to one to its DOFs");
        job_free(J);
        return EXIT_INPUT;
    }
    return 0;
}

/* Computes one row's outputs into J->out. Returns 0, or -1 after reporting. */
static int job_row(job *J, const csv_reader *r)
{
    const mbd_model *m = J->model;
    int nv = J->nv, st = MBD_OK;
    const char *what = "";
    switch (J->opt->cmd) {
    case CMD_ID: {
        what = "inverse dynamics";
        st = mbd_inverse_dynamics(m, J->data, J->q, J->qd, J->qdd, NULL, 0, J->tau);
        if (st < 0)
            break;
        double p[3], w[6];
        what = "base wrench";
        st = mbd_body_pose(m, J->data, J->root, NULL, p);
        if (st < 0)
            break;
        /* one root: its joint wrench; several: the world's total, about the first root */
        st = J->nroots == 1 ? mbd_joint_wrench(m, J->data, J->root, MBD_AXES_WORLD, p, w)
                            : mbd_base_wrench(m, J->data, p, w);
        if (st < 0)
            break;
        memcpy(J->out, J->tau, (size_t)nv * sizeof(double));
        /* the library's [torque; force] becomes the CSV's fx fy fz tx ty tz */
        for (int k = 0; k < 3; k++) {
            J->out[nv + k] = w[3 + k];
            J->out[nv + 3 + k] = w[k];
        }
        break;
    }
    case CMD_MASS:
        what = "mass matrix";
        st = mbd_mass_matrix(m, J->data, J->q, J->out);
        break;
    case CMD_FD:
        what = "forward dynamics";
        st = mbd_forward_dynamics(m, J->data, J->q, J->qd, J->tau, NULL, 0, J->out);
        break;
    case CMD_INFO:
    case CMD_SIMULATE:
        break;
    }
    if (st < 0) {
        const char *msg = mbd_last_message();
        report(r, "%s failed: %s", what, msg && *msg ? msg : mbd_status_name(st));
        return -1;
    }
    for (int i = 0; i < J->nout; i++) {
        if (!isfinite(J->out[i])) {
            report(r, "%s gave a non-finite result", what);
            return -1;
        }
    }
    return 0;
}

/* Required input columns of the command; NULL when out of memory. */
static need *make_needs(job *J, int *count)
{
    static const char *const prefix[][3] = {
        [CMD_ID] = {"q.", "qd.", "qdd."},
        [CMD_MASS] = {"q.", NULL, NULL},
        [CMD_FD] = {"q.", "qd.", "tau."},
    };
    int nv = J->nv, groups = 0;
    while (groups < 3 && prefix[J->opt->cmd][groups])
        groups++;
    need *nd = calloc((size_t)(groups * nv + 1), sizeof *nd);
    if (!nd)
        return NULL;
    int n = 0;
    for (int g = 0; g < groups; g++) {
        for (int i = 0; i < nv; i++) {
            double *d;
            if (g == 0)
                d = &J->q[J->qidx[i]];
            else if (g == 1)
                d = &J->qd[i];
            else
                d = J->opt->cmd == CMD_ID ? &J->qdd[i] : &J->tau[i];
            nd[n].name = join(prefix[J->opt->cmd][g], mbd_model_dof_name(J->model, i));
            nd[n].dst = d;
            nd[n].col = -1;
            if (!nd[n].name) {
                for (int k = 0; k < n; k++)
                    free(nd[k].name);
                free(nd);
                return NULL;
            }
            n++;
        }
    }
    *count = n;
    return nd;
}

static void free_needs(need *nd, int n)
{
    for (int i = 0; i < n; i++)
        free(nd[i].name);
    free(nd);
}

static void write_header(FILE *fp, const job *J, int with_t)
{
    const char *sep = "";
    if (with_t) {
        fputs("t", fp);
        sep = ",";
    }
    int nv = J->nv;
    switch (J->opt->cmd) {
    case CMD_ID: {
        static const char *const base[6] = {"base.fx", "base.fy", "base.fz",
                                            "base.tx", "base.ty", "base.tz"};
        for (int i = 0; i < nv; i++, sep = ",")
            fprintf(fp, "%stau.%s", sep, mbd_model_dof_name(J->model, i));
        for (int k = 0; k < 6; k++, sep = ",")
            fprintf(fp, "%s%s", sep, base[k]);
        break;
    }
    case CMD_MASS:
        for (int i = 0; i < nv; i++)
            for (int j = 0; j < nv; j++, sep = ",")
                fprintf(fp, "%sM.%d.%d", sep, i, j);
        break;
    case CMD_FD:
        for (int i = 0; i < nv; i++, sep = ",")
            fprintf(fp, "%sqdd.%s", sep, mbd_model_dof_name(J->model, i));
        break;
    case CMD_INFO:
    case CMD_SIMULATE:
        break;
    }
    fputc('\n', fp);
}

/* Matches the header against the needed columns. Returns 0 or -1 after reporting. */
static int read_header(const csv_reader *r, need *nd, int nneed, int *tcol)
{
    int bad = 0;
    *tcol = -1;
    for (size_t j = 0; j < r->nfield; j++) {
        const char *name = r->field[j];
        if (*name == '\0') {
            report(r, "column %zu of the header has no name", j + 1);
            return -1;
        }
        for (size_t k = 0; k < j; k++) {
            if (strcmp(r->field[k], name) == 0) {
                report(r, "column '%s' appears twice (columns %zu and %zu)", name, k + 1,
                       j + 1);
                return -1;
            }
        }
        if (strcmp(name, "t") == 0)
            *tcol = (int)j;
        for (int i = 0; i < nneed; i++)
            if (strcmp(nd[i].name, name) == 0)
                nd[i].col = (int)j;
    }
    for (int i = 0; i < nneed; i++) {
        if (nd[i].col < 0) {
            report(r, "missing column '%s'", nd[i].name);
            bad = 1;
        }
    }
    return bad ? -1 : 0;
}

static int cmd_rows(const cli_options *o)
{
    const char *cmd = commands[o->cmd].name;
    job J;
    int rc = job_init(&J, o);
    if (rc)
        return rc;
    int nneed = 0;
    need *nd = make_needs(&J, &nneed);
    if (!nd) {
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
        job_free(&J);
        return EXIT_INPUT;
    }
    csv_reader r;
    if (csv_open(&r, o->input) != 0) {
        fprintf(stderr, "mbd %s: cannot open '%s': %s\n", cmd, o->input, strerror(errno));
        free_needs(nd, nneed);
        job_free(&J);
        return EXIT_INPUT;
    }

    out_file out = {0};
    int opened = 0, tcol = -1, prec = o->precision;
    size_t ncol = 0;
    rc = EXIT_INPUT;
    int k = csv_next(&r);
    if (k == 0) {
        fprintf(stderr, "%s: no header line (the file is empty)\n", r.name);
        goto done;
    }
    if (k == -2)
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
    if (k < 0 || read_header(&r, nd, nneed, &tcol) != 0)
        goto done;
    ncol = r.nfield;
    if (out_open(&out, o->output) != 0)
        goto done;
    opened = 1;
    write_header(out.fp, &J, tcol >= 0);

    while ((k = csv_next(&r)) == 1) {
        if (r.nfield != ncol) {
            report(&r, "%zu fields, but the header has %zu", r.nfield, ncol);
            goto done;
        }
        for (int i = 0; i < nneed; i++) {
            const char *f = r.field[nd[i].col];
            if (csv_parse_double(f, nd[i].dst) != 0) {
                report(&r, "column '%s': '%s' is not a finite number", nd[i].name, f);
                goto done;
            }
        }
        double t;
        if (tcol >= 0 && csv_parse_double(r.field[tcol], &t) != 0) {
            report(&r, "column 't': '%s' is not a finite number", r.field[tcol]);
            goto done;
        }
        if (job_row(&J, &r) != 0)
            goto done;
        const char *sep = "";
        if (tcol >= 0) {
            fputs(r.field[tcol], out.fp);  /* t passes through as written */
            sep = ",";
        }
        for (int i = 0; i < J.nout; i++, sep = ",")
            fprintf(out.fp, "%s%.*g", sep, prec, J.out[i]);
        fputc('\n', out.fp);
    }
    if (k == -2)
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
    if (k == 0)
        rc = EXIT_OK;
done:
    if (opened) {
        if (rc == EXIT_OK) {
            if (out_commit(&out) != 0)
                rc = EXIT_INPUT;
        } else {
            out_abort(&out);
        }
    }
    csv_close(&r);
    free_needs(nd, nneed);
    job_free(&J);
    return rc;
}

/* ---- simulate ------------------------------------------------------------------------------ */

/* The state of a simulate run, shared with the control and log callbacks. */
typedef struct sim_job {
    mbd_model *model;
    int nq, nv;
    double t0, *q, *qd;
    double *tau_const;           /* NULL: no constant forces */
    double *tau_t, *tau_v;       /* table: rows of t and nv forces */
    int tau_rows, tau_row;       /* rows; the row interval found last */
    out_file out;
    int prec;
} sim_job;

static void sim_job_free(sim_job *S)
{
    free(S->q);
    free(S->qd);
    free(S->tau_const);
    free(S->tau_t);
    free(S->tau_v);
    mbd_model_free(S->model);
}

/* Parses "a,b,c" into n numbers. Returns the count found, or -1 if a field is not a finite
 * number (or there are more than n). */
static int parse_list(const char *text, double *x, int n)
{
    size_t len = strlen(text);
    char *s = malloc(len + 1);
    if (!s)
        return -1;
    memcpy(s, text, len + 1);
    int count = 0;
    char *f = s;
    for (;;) {
        char *comma = strchr(f, ',');
        if (comma)
            *comma = '\0';
        /* csv_parse_double wants no surrounding blanks; the CSV reader trims them */
        while (*f == ' ' || *f == '\t')
            f++;
        char *e = f + strlen(f);
        while (e > f && (e[-1] == ' ' || e[-1] == '\t'))
            *--e = '\0';
        double v;
        if (count >= n || csv_parse_double(f, &v) != 0) {
            free(s);
            return -1;
        }
        x[count++] = v;
        if (!comma)
            break;
        f = comma + 1;
    }
    free(s);
    return count;
}

/* Whether text is entirely a list of numbers (then --tau means constant forces). */
static int is_number_list(const char *text)
{
    int n = 1;
    for (const char *c = text; *c; c++)
        n += *c == ',';
    double *x = malloc((size_t)n * sizeof *x);
    int ok = x && parse_list(text, x, n) == n;
    free(x);
    return ok;
}

/* Looks up the header column of each name (prefix + name i); -1 if absent. Returns 0, or
 * -1 after reporting a bad header (unnamed or repeated column). */
static int header_columns(const csv_reader *r, const char *prefix, int n,
                          const char *(*name_of)(const mbd_model *, int), const mbd_model *m,
                          int *col)
{
    for (size_t j = 0; j < r->nfield; j++) {
        if (*r->field[j] == '\0') {
            report(r, "column %zu of the header has no name", j + 1);
            return -1;
        }
        for (size_t k = 0; k < j; k++) {
            if (strcmp(r->field[k], r->field[j]) == 0) {
                report(r, "column '%s' appears twice (columns %zu and %zu)", r->field[j],
                       k + 1, j + 1);
                return -1;
            }
        }
    }
    size_t lp = strlen(prefix);
    for (int i = 0; i < n; i++) {
        const char *nm = name_of(m, i);
        col[i] = -1;
        for (size_t j = 0; j < r->nfield; j++)
            if (strncmp(r->field[j], prefix, lp) == 0 && strcmp(r->field[j] + lp, nm) == 0)
                col[i] = (int)j;
    }
    return 0;
}

static int find_column(const csv_reader *r, const char *name)
{
    for (size_t j = 0; j < r->nfield; j++)
        if (strcmp(r->field[j], name) == 0)
            return (int)j;
    return -1;
}

/* Reports the first missing column of a group; returns -1 if one is missing. */
static int require_columns(const csv_reader *r, const char *prefix, const int *col, int n,
                           const char *(*name_of)(const mbd_model *, int), const mbd_model *m)
{
    for (int i = 0; i < n; i++) {
        if (col[i] < 0) {
            report(r, "missing column '%s%s'", prefix, name_of(m, i));
            return -1;
        }
    }
    return 0;
}

/* Opens a CSV and reads its header. Returns 0, or EXIT_INPUT after reporting. */
static int open_with_header(csv_reader *r, const char *path)
{
    if (csv_open(r, path) != 0) {
        fprintf(stderr, "mbd simulate: cannot open '%s': %s\n", path, strerror(errno));
        return EXIT_INPUT;
    }
    int k = csv_next(r);
    if (k == 1)
        return 0;
    if (k == 0)
        fprintf(stderr, "%s: no header line (the file is empty)\n", r->name);
    else if (k == -2)
        fprintf(stderr, "mbd simulate: out of memory\n");
    csv_close(r);
    return EXIT_INPUT;
}

/* The initial state from -i FILE: one row of q. (all) and qd. (all or none), optional t. */
static int read_initial(sim_job *S, const char *path)
{
    csv_reader r;
    int rc = open_with_header(&r, path);
    if (rc)
        return rc;
    int nq = S->nq, nv = S->nv, n = nq > nv ? nq : nv;
    int *cq = malloc((size_t)(n + 1) * sizeof *cq), *cv = malloc((size_t)(n + 1) * sizeof *cv);
    rc = EXIT_INPUT;
    if (!cq || !cv) {
        fprintf(stderr, "mbd simulate: out of memory\n");
        goto done;
    }
    if (header_columns(&r, "q.", nq, mbd_model_q_name, S->model, cq) != 0 ||
        header_columns(&r, "qd.", nv, mbd_model_dof_name, S->model, cv) != 0 ||
        require_columns(&r, "q.", cq, nq, mbd_model_q_name, S->model) != 0)
        goto done;
    int nqd = 0;
    for (int i = 0; i < nv; i++)
        nqd += cv[i] >= 0;
    if (nqd > 0 && require_columns(&r, "qd.", cv, nv, mbd_model_dof_name, S->model) != 0)
        goto done;
    int tcol = find_column(&r, "t");
    size_t ncol = r.nfield;
    int k = csv_next(&r);
    if (k == 0) {
        fprintf(stderr, "%s: no data row (the initial state needs one)\n", r.name);
        goto done;
    }
    if (k < 0)
        goto done;
    if (r.nfield != ncol) {
        report(&r, "%zu fields, but the header has %zu", r.nfield, ncol);
        goto done;
    }
    for (int i = 0; i < nq; i++)
        if (csv_parse_double(r.field[cq[i]], &S->q[i]) != 0) {
            report(&r, "column 'q.%s': '%s' is not a finite number",
                   mbd_model_q_name(S->model, i), r.field[cq[i]]);
            goto done;
        }
    for (int i = 0; i < nv && nqd > 0; i++)
        if (csv_parse_double(r.field[cv[i]], &S->qd[i]) != 0) {
            report(&r, "column 'qd.%s': '%s' is not a finite number",
                   mbd_model_dof_name(S->model, i), r.field[cv[i]]);
            goto done;
        }
    if (tcol >= 0 && csv_parse_double(r.field[tcol], &S->t0) != 0) {
        report(&r, "column 't': '%s' is not a finite number", r.field[tcol]);
        goto done;
    }
    k = csv_next(&r);
    if (k == 1) {
        report(&r, "a second data row: the initial state is one row");
        goto done;
    }
    if (k == 0)
        rc = 0;
done:
    free(cq);
    free(cv);
    csv_close(&r);
    return rc;
}

/* The joint forces over time from --tau FILE: columns t and tau.NAME for every DOF. */
static int read_tau_table(sim_job *S, const char *path)
{
    csv_reader r;
    int rc = open_with_header(&r, path);
    if (rc)
        return rc;
    int nv = S->nv, cap = 0;
    int *col = malloc((size_t)(nv + 1) * sizeof *col);
    rc = EXIT_INPUT;
    if (!col) {
        fprintf(stderr, "mbd simulate: out of memory\n");
        goto done;
    }
    if (header_columns(&r, "tau.", nv, mbd_model_dof_name, S->model, col) != 0 ||
        require_columns(&r, "tau.", col, nv, mbd_model_dof_name, S->model) != 0)
        goto done;
    int tcol = find_column(&r, "t");
    if (tcol < 0) {
        report(&r, "missing column 't'");
        goto done;
    }
    size_t ncol = r.nfield;
    int k;
    while ((k = csv_next(&r)) == 1) {
        if (r.nfield != ncol) {
            report(&r, "%zu fields, but the header has %zu", r.nfield, ncol);
            goto done;
        }
        if (S->tau_rows == cap) {
            cap = cap ? 2 * cap : 64;
            double *t = realloc(S->tau_t, (size_t)cap * sizeof *t);
            if (t)
                S->tau_t = t;
            double *v = realloc(S->tau_v, (size_t)cap * (size_t)(nv > 0 ? nv : 1) * sizeof *v);
            if (v)
                S->tau_v = v;
            if (!t || !v) {
                fprintf(stderr, "mbd simulate: out of memory\n");
                goto done;
            }
        }
        int row = S->tau_rows;
        double *t = &S->tau_t[row];
        if (csv_parse_double(r.field[tcol], t) != 0) {
            report(&r, "column 't': '%s' is not a finite number", r.field[tcol]);
            goto done;
        }
        if (row > 0 && !(*t > S->tau_t[row - 1])) {
            report(&r, "t = %s is not after the previous row's %.17g", r.field[tcol],
                   S->tau_t[row - 1]);
            goto done;
        }
        for (int i = 0; i < nv; i++)
            if (csv_parse_double(r.field[col[i]], &S->tau_v[row * nv + i]) != 0) {
                report(&r, "column 'tau.%s': '%s' is not a finite number",
                       mbd_model_dof_name(S->model, i), r.field[col[i]]);
                goto done;
            }
        S->tau_rows++;
    }
    if (k == -2)
        fprintf(stderr, "mbd simulate: out of memory\n");
    if (k == 0 && S->tau_rows == 0)
        fprintf(stderr, "%s: no data rows\n", r.name);
    else if (k == 0)
        rc = 0;
done:
    free(col);
    csv_close(&r);
    return rc;
}

/* control: the constant forces, or the table interpolated linearly in t */
static int sim_control(void *user, double t, const double *q, const double *qd, double *tau,
                       mbd_load *loads, int *nloads)
{
    (void)q; (void)qd; (void)loads; (void)nloads;
    sim_job *S = user;
    int nv = S->nv;
    if (S->tau_const) {
        memcpy(tau, S->tau_const, (size_t)nv * sizeof *tau);
    } else if (S->tau_rows > 0) {
        const double *T = S->tau_t;
        int n = S->tau_rows;
        if (t <= T[0] || n == 1) {
            memcpy(tau, S->tau_v, (size_t)nv * sizeof *tau);
        } else if (t >= T[n - 1]) {
            memcpy(tau, S->tau_v + (size_t)(n - 1) * (size_t)nv, (size_t)nv * sizeof *tau);
        } else {
            /* the interval [T[j], T[j+1]) holding t, searched from the last one found */
            int j = S->tau_row;
            while (j > 0 && T[j] > t)
                j--;
            while (j + 1 < n - 1 && T[j + 1] <= t)
                j++;
            S->tau_row = j;
            double w = (t - T[j]) / (T[j + 1] - T[j]);
            const double *a = S->tau_v + (size_t)j * (size_t)nv, *b = a + nv;
            for (int i = 0; i < nv; i++)
                tau[i] = a[i] + w * (b[i] - a[i]);
        }
    }
    return 0;
}

/* t in the fewest digits that read back to the same double (0.003, not 0.0030000000000000001) */
static void write_time(FILE *fp, double t)
{
    char buf[40];
    for (int p = 15; p <= 17; p++) {
        snprintf(buf, sizeof buf, "%.*g", p, t);
        if (strtod(buf, NULL) == t)
            break;
    }
    fputs(buf, fp);
}

static void write_state_row(sim_job *S, double t, const double *q, const double *qd)
{
    FILE *fp = S->out.fp;
    write_time(fp, t);
    for (int i = 0; i < S->nq; i++)
        fprintf(fp, ",%.*g", S->prec, q[i]);
    for (int i = 0; i < S->nv; i++)
        fprintf(fp, ",%.*g", S->prec, qd[i]);
    fputc('\n', fp);
}

/* log: one row per step; a write error stops the run */
static int sim_log(void *user, double t, const double *q, const double *qd)
{
    sim_job *S = user;
    write_state_row(S, t, q, qd);
    return ferror(S->out.fp) != 0;
}

static int cmd_simulate(const cli_options *o)
{
    sim_job S;
    memset(&S, 0, sizeof S);
    int rc = load_model(o, &S.model);
    if (rc)
        return rc;
    S.nq = mbd_model_nq(S.model);
    S.nv = mbd_model_nv(S.model);
    S.prec = o->precision;
    int nq = S.nq, nv = S.nv, opened = 0;
    mbd_sim *sim = NULL;
    rc = EXIT_INPUT;
    S.q = alloc_vec(nq);
    S.qd = alloc_vec(nv);
    if (!S.q || !S.qd) {
        fprintf(stderr, "mbd simulate: out of memory\n");
        goto done;
    }

    /* initial state */
    if (o->q0) {
        if (parse_list(o->q0, S.q, nq) != nq) {
            fprintf(stderr, "mbd simulate: --q0 needs %d comma-separated finite numbers (the "
                    "coordinates listed by mbd info)\n", nq);
            goto done;
        }
        if (o->qd0 && parse_list(o->qd0, S.qd, nv) != nv) {
            fprintf(stderr, "mbd simulate: --qd0 needs %d comma-separated finite numbers\n", nv);
            goto done;
        }
    } else if (read_initial(&S, o->input) != 0) {
        goto done;
    }
    if (!(o->t_end >= S.t0)) {
        fprintf(stderr, "mbd simulate: --t-end %.17g is before the initial time %.17g\n",
                o->t_end, S.t0);
        goto done;
    }

    /* joint forces */
    if (o->tau && is_number_list(o->tau)) {
        S.tau_const = alloc_vec(nv);
        if (!S.tau_const) {
            fprintf(stderr, "mbd simulate: out of memory\n");
            goto done;
        }
        if (parse_list(o->tau, S.tau_const, nv) != nv) {
            fprintf(stderr, "mbd simulate: --tau needs %d comma-separated numbers (one per "
                    "DOF), or a CSV file\n", nv);
            goto done;
        }
    } else if (o->tau && read_tau_table(&S, o->tau) != 0) {
        goto done;
    }

    mbd_sim_options so = mbd_sim_default_options();
    so.integrator = o->integrator;
    so.dt = o->dt;
    so.rtol = o->rtol;
    so.atol = o->atol;
    if (so.dt_max < so.dt)
        so.dt_max = so.dt;
    so.control = sim_control;
    so.log = sim_log;
    so.user = &S;
    so.max_loads = 0;
    sim = mbd_sim_create(S.model, &so);
    if (!sim) {
        fprintf(stderr, "mbd simulate: %s\n", mbd_last_message());
        goto done;
    }

    if (out_open(&S.out, o->output) != 0)
        goto done;
    opened = 1;
    fputs("t", S.out.fp);
    for (int i = 0; i < nq; i++)
        fprintf(S.out.fp, ",q.%s", mbd_model_q_name(S.model, i));
    for (int i = 0; i < nv; i++)
        fprintf(S.out.fp, ",qd.%s", mbd_model_dof_name(S.model, i));
    fputc('\n', S.out.fp);
    write_state_row(&S, S.t0, S.q, S.qd);

    double t = S.t0;
    int st = mbd_sim_run(sim, &t, o->t_end, S.q, S.qd);
    if (st == MBD_SIM_STOPPED) {
        fprintf(stderr, "mbd simulate: error writing the output at t = %.17g\n", t);
    } else if (st != MBD_OK) {
        const char *msg = mbd_last_message();
        fprintf(stderr, "mbd simulate: the simulation failed at t = %.17g: %s\n", t,
                msg && *msg ? msg : mbd_status_name(st));
    } else if (ferror(S.out.fp)) {
        fprintf(stderr, "mbd simulate: error writing the output\n");
    } else {
        rc = EXIT_OK;
    }
done:
    if (opened) {
        if (rc == EXIT_OK) {
            if (out_commit(&S.out) != 0)
                rc = EXIT_INPUT;
        } else {
            out_abort(&S.out);
        }
    }
    mbd_sim_free(sim);
    sim_job_free(&S);
    return rc;
}

/* ---- dispatch ------------------------------------------------------------------------------ */

static int find_command(const char *name)
{
    for (int c = 0; c < (int)(sizeof commands / sizeof commands[0]); c++)
        if (strcmp(name, commands[c].name) == 0)
            return c;
    return -1;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fputs(help_top, stderr);
        return EXIT_USAGE;
    }
    const char *a = argv[1];
    if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
        fputs(help_top, stdout);
        return EXIT_OK;
    }
    if (strcmp(a, "help") == 0) {
        if (argc == 2) {
            fputs(help_top, stdout);
            return EXIT_OK;
        }
        int c = find_command(argv[2]);
        if (c < 0 || argc > 3) {
            fprintf(stderr, "mbd help: unknown command '%s'\ntry 'mbd --help'\n", argv[2]);
            return EXIT_USAGE;
        }
        fputs(commands[c].help, stdout);
        return EXIT_OK;
    }
    int c = find_command(a);
    if (c < 0) {
        fprintf(stderr, "mbd: unknown command '%s'\ntry 'mbd --help'\n", a);
        return EXIT_USAGE;
    }
    cli_options o;
    int rc = parse_options((command)c, argc - 2, argv + 2, &o);
    if (rc >= 0)
        return rc;
    if (c == CMD_INFO)
        return cmd_info(&o);
    return c == CMD_SIMULATE ? cmd_simulate(&o) : cmd_rows(&o);
}
