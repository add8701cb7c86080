/*
 * test_cli.c - the mbd command line tool, run as a separate process ($MBD_BUILD/mbd).
 *
 * Its numbers are compared with the C API on the same URDF (they round-trip through %.17g,
 * so they must agree to the last bit), with the momentum balance of the whole mechanism
 * (finite differences of mbd_momentum), with the statics of the double pendulum worked
 * out by hand from the URDF's numbers, and forward dynamics with inverse dynamics and with
 * the API's articulated-body algorithm. simulate is compared with the API's integrator run
 * on the same inputs (bit for bit: the tool is that library), with joint forces from a table
 * interpolated here independently. The error paths check exit codes, FILE:LINE messages
 * and that a failed run leaves no output.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <dirent.h>
#include <glob.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "mbd.h"
#include "mbd_sim.h"
#include "mbd_urdf.h"
#include "cli_harness.h"
#include "testutil.h"

#define PENDULUM "tests/models/double_pendulum.urdf"


/* ---- models and random states --------------------------------------------------------- */

static mbd_model *load(const char *path, int floating)
{
    mbd_urdf_options o = mbd_urdf_default_options();
    o.floating_base = floating;
    mbd_model *m = NULL;
    int st = mbd_urdf_load_file(path, &o, &m);
    if (st < 0)
        print_error("%s: %s\n", path, mbd_last_message());
    assert_true(st >= 0);
    assert_non_null(m);
    return m;
}

static int first_root(const mbd_model *m)
{
    for (int b = 0; b < mbd_model_body_count(m); b++)
        if (mbd_body_parent(m, b) == MBD_WORLD)
            return b;
    fail();
    return -1;
}

/* Writes the rows as CSV with the given column groups ("q.", "qd.", "qdd." or "tau.", the
 * last taken from third[]), a t column, an ignored extra column, comments and a blank line,
 * in a scrambled column order. */
static void write_states(char *path, const mbd_model *m, const tu_states *s, const char *third,
                         const double *third_values)
{
    FILE *f = tu_cli_temp_file(path);
    int nv = s->nv, ncol = 3 * nv + 2;
    int *order = calloc((size_t)ncol, sizeof *order);
    assert_non_null(order);
    for (int k = 0; k < ncol; k++)
        order[k] = k;
    unsigned seed = 99;  /* a fixed shuffle */
    for (int k = ncol - 1; k > 0; k--) {
        int j = tu_uniform_int(&seed, k + 1), x = order[k];
        order[k] = order[j];
        order[j] = x;
    }
    fprintf(f, "# states for test_cli\n\n");
    for (int k = 0; k < ncol; k++) {
        int c = order[k];
        const char *sep = k ? "," : "";
        if (c == 3 * nv)
            fprintf(f, "%st", sep);
        else if (c == 3 * nv + 1)
            fprintf(f, "%snote", sep);
        else
            fprintf(f, "%s%s%s", sep, c < nv ? "q." : c < 2 * nv ? "qd." : third,
                    mbd_model_dof_name(m, c % nv));
    }
    fprintf(f, "\n");
    for (int r = 0; r < s->nrow; r++) {
        if (r == 1)
            fprintf(f, "   # a comment between rows\n\n");
        for (int k = 0; k < ncol; k++) {
            int c = order[k], i = c % nv;
            const char *sep = k ? "," : "";
            double x;
            if (c == 3 * nv) {
                fprintf(f, "%s%.3f", sep, 0.001 * r);
                continue;
            }
            if (c == 3 * nv + 1) {
                fprintf(f, "%s  ignored %d ", sep, r);
                continue;
            }
            if (c < nv)
                x = s->q[r * nv + tu_cli_q_of_dof(m, i)];
            else if (c < 2 * nv)
                x = s->qd[r * nv + i];
            else
                x = third_values[r * nv + i];
            fprintf(f, "%s%.17g", sep, x);
        }
        fprintf(f, r == 2 ? "\r\n" : "\n");  /* one DOS line end */
    }
    free(order);
    assert_int_equal(fclose(f), 0);
}

/* ---- help and usage ---------------------------------------------------------------------- */

static void test_help(void **state)
{
    (void)state;
    static const char *const args[] = {"--help",      "-h",          "help",
                                       "help id",     "info --help", "id --help",
                                       "mass --help", "fd -h",       "id " PENDULUM " --help",
                                       "simulate --help", "help simulate"};
    for (size_t k = 0; k < sizeof args / sizeof args[0]; k++) {
        char *out;
        int rc = tu_cli_run(&out, NULL, "%s", args[k]);
        if (rc != 0 || !strstr(out, "usage: mbd"))
            print_error("mbd %s: exit %d, output:\n%s\n", args[k], rc, out);
        assert_int_equal(rc, 0);
        assert_non_null(strstr(out, "usage: mbd"));
        free(out);
    }
}

static void test_usage_errors(void **state)
{
    (void)state;
    char path[64];
    fclose(tu_cli_temp_file(path));
    static const char *const fmts[] = {
        "",                                      /* no command */
        "frobnicate " PENDULUM,                  /* unknown command */
        "help frobnicate",
        "info",                                  /* no model */
        "info " PENDULUM " --bogus",             /* unknown option */
        "info " PENDULUM " -i %s",               /* info takes no input */
        "id " PENDULUM " -i %s --bogus",
        "id " PENDULUM " -i %s -x",
        "id " PENDULUM,                          /* no input */
        "id " PENDULUM " -i",                    /* option without its value */
        "id " PENDULUM " -i %s --precision 0",
        "id " PENDULUM " -i %s --precision 18",
        "id " PENDULUM " -i %s --precision 3x",
        "id " PENDULUM " " PENDULUM " -i %s",   /* two models */
        "mass " PENDULUM " -i %s --nope",
        "fd -i %s",
    };
    for (size_t k = 0; k < sizeof fmts / sizeof fmts[0]; k++) {
        char *err;
        int rc = tu_cli_run(NULL, &err, fmts[k], path);
        if (rc != 2)
            print_error("'%s': exit %d, stderr:\n%s\n", fmts[k], rc, err);
        assert_int_equal(rc, 2);
        assert_true(strlen(err) > 0);
        free(err);
    }
    unlink(path);
}

/* ---- info ------------------------------------------------------------------------------------ */

/* The value after "KEY" at the start of a line of text. */
static double info_value(const char *text, const char *key)
{
    const char *p = strstr(text, key);
    if (!p) {
        print_error("'%s' not in:\n%s\n", key, text);
        fail();
    }
    return strtod(p + strlen(key), NULL);
}

static void check_info(const char *path, int floating)
{
    char *out, *err;
    int rc = tu_cli_run(&out, &err, "info %s%s", path, floating ? " --floating-base" : "");
    if (rc != 0)
        print_error("mbd info %s: exit %d\n%s\n", path, rc, err);
    assert_int_equal(rc, 0);
    mbd_model *m = load(path, floating);
    int nv = mbd_model_nv(m);
    assert_int_equal((int)info_value(out, "\nnv:"), nv);
    assert_int_equal((int)info_value(out, "\nnq:"), mbd_model_nq(m));
    assert_int_equal((int)info_value(out, "\nbodies:"), mbd_model_body_count(m));
    double mass = info_value(out, "\ntotal mass:"), ref = mbd_model_total_mass(m);
    assert_true(fabs(mass - ref) <= 1e-14 * ref);
    /* the DOF list, in order */
    const char *p = strstr(out, "\ndofs:\n");
    assert_non_null(p);
    for (int i = 0; i < nv; i++) {
        char line[512];
        snprintf(line, sizeof line, "\n  %d %s\n", i, mbd_model_dof_name(m, i));
        const char *q = strstr(p, line);
        if (!q)
            print_error("%s: no line '%s' after the previous DOF\n", path, line + 1);
        assert_non_null(q);
        p = q + strlen(line) - 1;
    }
    /* every body appears in the tree */
    for (int b = 0; b < mbd_model_body_count(m); b++)
        assert_non_null(strstr(out, mbd_body_name(m, b)));
    if (floating)
        assert_non_null(strstr(out, "base.theta"));
    mbd_model_free(m);
    free(out);
    free(err);
}

static void test_info_all_models(void **state)
{
    (void)state;
    glob_t g;
    assert_int_equal(glob("tests/models/*.urdf", 0, NULL, &g), 0);
    assert_true(g.gl_pathc >= 6);  /* the six models of ../shared/models */
    for (size_t k = 0; k < g.gl_pathc; k++) {
        check_info(g.gl_pathv[k], 0);
        check_info(g.gl_pathv[k], 1);
    }
    globfree(&g);
}

/* The pendulum's numbers from the URDF file, by hand. */
static void test_info_pendulum_by_hand(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(tu_cli_run(&out, NULL, "info " PENDULUM), 0);
    double mass = info_value(out, "\ntotal mass:"), ref = 0.10159 + 0.26703 + 0.33238;
    assert_true(fabs(mass - ref) <= 1e-14 * ref);
    assert_int_equal((int)info_value(out, "\nnv:"), 2);
    assert_non_null(strstr(out, "\n  0 joint1\n  1 joint2\n"));
    free(out);
}

/* --no-merge keeps fixed-joint links as bodies; --strict turns hyq's inertia warnings (its
 * feet break the triangle inequality) into a load error; warnings go to stderr. */
static void test_info_options(void **state)
{
    (void)state;
    const char *hyq = "tests/models/hyq_no_sensors.urdf";
    char *out, *err;
    assert_int_equal(tu_cli_run(&out, &err, "info %s", hyq), 0);
    assert_non_null(strstr(err, "warning"));
    assert_null(strstr(out, "warning"));
    free(out);
    free(err);
    assert_int_equal(tu_cli_run(NULL, &err, "info %s --strict", hyq), 1);
    assert_true(strlen(err) > 0);
    free(err);

    mbd_urdf_options o = mbd_urdf_default_options();
    o.merge_fixed = 0;
    mbd_model *m = NULL;
    assert_true(mbd_urdf_load_file(hyq, &o, &m) >= 0);
    mbd_model *merged = load(hyq, 0);
    assert_true(mbd_model_body_count(m) > mbd_model_body_count(merged));
    /* options follow the command */
    assert_int_equal(tu_cli_run(NULL, NULL, "--no-merge info %s", hyq), 2);
    assert_int_equal(tu_cli_run(&out, NULL, "info --no-merge %s", hyq), 0);
    assert_int_equal((int)info_value(out, "\nbodies:"), mbd_model_body_count(m));
    assert_int_equal((int)info_value(out, "\nnv:"), mbd_model_nv(merged));
    free(out);
    mbd_model_free(m);
    mbd_model_free(merged);
}

/* ---- inverse dynamics -------------------------------------------------------------------- */

static int rel_equal(double a, double b, double rtol)
{
    return fabs(a - b) <= rtol * fmax(fabs(a), fabs(b));
}

/* The reference point and axes options of mbd id, and the library's frame for each (the
 * root is body `root`): explicit points are in the chosen axes' coordinates. */
typedef struct wrench_choice {
    const char *args;
    int point_root, axes_root, given;
} wrench_choice;

static const double given_point[3] = {0.25, -0.5, 1.125};
static const wrench_choice wrench_choices[] = {
    {"", 0, 0, 0},
    {" --wrench-point world --wrench-axes world", 0, 0, 0},
    {" --wrench-point root", 1, 0, 0},
    {" --wrench-point 0.25,-0.5,1.125", 0, 0, 1},
    {" --wrench-axes root", 0, 1, 0},
    {" --wrench-axes root --wrench-point root", 1, 1, 0},
    {" --wrench-axes=root --wrench-point=0.25,-0.5,1.125", 1, 1, 1},
};
enum { NCHOICE = sizeof wrench_choices / sizeof wrench_choices[0] };

/* Runs mbd id on random rows and compares every column with the C API (exactly: the tool
 * writes numbers that read back to the same double); returns the parsed output (the
 * caller frees it) for further checks. */
static void id_against_api_with(const char *path, int floating, unsigned seed, tu_table *t,
                                tu_states *s, const wrench_choice *wc)
{
    mbd_model *m = load(path, floating);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    int nv = mbd_model_nv(m), nrow = 7, root = first_root(m);
    tu_states_random(s, m, nrow, seed);
    char in[64], outp[64];
    write_states(in, m, s, "qdd.", s->qdd);
    fclose(tu_cli_temp_file(outp));
    char *err;
    int rc = tu_cli_run(NULL, &err, "id %s%s%s -i %s -o %s", path,
                      floating ? " --floating-base" : "", wc->args, in, outp);
    if (rc != 0)
        print_error("mbd id: exit %d\n%s\n", rc, err);
    assert_int_equal(rc, 0);
    char *text = tu_read_file(outp, NULL);
    tu_table_parse(text, t, 0);
    free(text);
    free(err);

    /* header: t, tau.NAME..., base wrench [torque; force] */
    assert_int_equal(t->ncol, 1 + nv + 6);
    assert_int_equal(t->nrow, nrow);
    assert_string_equal(t->name[0], "t");
    for (int i = 0; i < nv; i++) {
        char name[300];
        snprintf(name, sizeof name, "tau.%s", mbd_model_dof_name(m, i));
        assert_string_equal(t->name[1 + i], name);
    }
    static const char *const base[6] = {"base.tx", "base.ty", "base.tz",
                                        "base.fx", "base.fy", "base.fz"};
    for (int k = 0; k < 6; k++)
        assert_string_equal(t->name[1 + nv + k], base[k]);

    /* the library's answer for every row at once */
    int nq = mbd_model_nq(m);
    assert_int_equal(nq, nv);
    double *qa = tu_alloc(nrow * nq), *tau_b = tu_alloc(nrow * nv), *w_b = tu_alloc(nrow * 6);
    for (int r = 0; r < nrow; r++)
        memcpy(qa + r * nq, s->q + r * nv, (size_t)nq * sizeof(double));
    mbd_wrench_frame frame = {wc->point_root ? root : MBD_WORLD,
                              wc->given ? given_point : NULL,
                              wc->axes_root ? root : MBD_WORLD};
    TU_OK(mbd_base_wrench_batch(m, NULL, nrow, qa, s->qd, s->qdd, NULL, 0, &frame, tau_b,
                                w_b));

    double *tau = tu_alloc(nv), w[6], wj[6], p[3], R[9];
    for (int r = 0; r < nrow; r++) {
        char tt[32];
        snprintf(tt, sizeof tt, "%.3f", 0.001 * r);
        assert_string_equal(t->first[r], tt);  /* t passes through as written */
        TU_OK(mbd_inverse_dynamics(m, d, s->q + r * nv, s->qd + r * nv, s->qdd + r * nv,
                                   NULL, 0, tau));
        const double *row = t->v + r * t->ncol;
        for (int i = 0; i < nv; i++) {
            if (row[1 + i] != tau[i])
                print_error("row %d tau %d: tool %.17g, API %.17g\n", r, i, row[1 + i], tau[i]);
            assert_true(row[1 + i] == tau[i]);
        }
        /* to the last digit: the tool's numbers are the library's */
        assert_memory_equal(row + 1 + nv, w_b + 6 * r, 6 * sizeof(double));
        if (!wc->point_root && !wc->axes_root && !wc->given) {
            /* the default is mbd_base_wrench about the world origin, itself */
            TU_OK(mbd_base_wrench(m, d, NULL, w));
            assert_memory_equal(row + 1 + nv, w, sizeof w);
        }
        /* independently: the root's joint wrench (one root: the world's whole wrench),
         * from the library's own point and axes handling */
        TU_OK(mbd_body_pose(m, d, root, R, p));
        double pt[3] = {0, 0, 0};
        mbd_axes axes = wc->axes_root ? MBD_AXES_BODY : MBD_AXES_WORLD;
        if (wc->given)
            memcpy(pt, given_point, sizeof pt);
        else if (wc->point_root && !wc->axes_root)
            memcpy(pt, p, sizeof pt);
        else if (!wc->point_root && wc->axes_root)
            for (int k = 0; k < 3; k++)   /* the world origin in root coordinates: -R^T p */
                pt[k] = -(R[k] * p[0] + R[3 + k] * p[1] + R[6 + k] * p[2]);
        TU_OK(mbd_joint_wrench(m, d, root, axes, pt, wj));
        TU_ASSERT_CLOSE("cli base wrench vs the root's joint wrench", row + 1 + nv, wj, 6,
                        1e-12, 1e-9);
    }
    free(qa);
    free(tau_b);
    free(w_b);
    free(tau);
    unlink(in);
    unlink(outp);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void id_against_api(const char *path, int floating, unsigned seed, tu_table *t,
                           tu_states *s)
{
    id_against_api_with(path, floating, seed, t, s, &wrench_choices[0]);
}

/* every reference point and axes choice, fixed and floating base */
static void test_id_wrench_options(void **state)
{
    (void)state;
    for (int k = 0; k < NCHOICE; k++) {
        for (int floating = 0; floating < 2; floating++) {
            tu_table t;
            tu_states s;
            id_against_api_with(floating ? "tests/models/solo12.urdf" : PENDULUM, floating,
                                40u + (unsigned)k, &t, &s, &wrench_choices[k]);
            tu_table_free(&t);
            tu_states_free(&s);
        }
    }
}

static void test_id_pendulum_matches_api(void **state)
{
    (void)state;
    tu_table t;
    tu_states s;
    id_against_api(PENDULUM, 0, 11, &t, &s);
    tu_table_free(&t);
    tu_states_free(&s);
}

static void test_id_floating_matches_api(void **state)
{
    (void)state;
    static const char *const models[] = {PENDULUM, "tests/models/panda.urdf",
                                         "tests/models/solo12.urdf"};
    for (int k = 0; k < 3; k++) {
        tu_table t;
        tu_states s;
        id_against_api(models[k], 1, 20u + (unsigned)k, &t, &s);
        tu_table_free(&t);
        tu_states_free(&s);
    }
}

/* Momentum of the whole mechanism along q(t) = q + qd t + qdd t^2/2, about the world origin. */
typedef struct mom_ctx {
    const mbd_model *m;
    mbd_data *d;
    const double *q, *qd, *qdd;
    double *qt, *qdt;
} mom_ctx;

static void momentum_at(void *ctx, double t, double *out)
{
    mom_ctx *c = ctx;
    int nv = mbd_model_nv(c->m);
    tu_trajectory(nv, c->q, c->qd, c->qdd, t, c->qt, c->qdt);
    TU_OK(mbd_momentum(c->m, c->d, c->qt, c->qdt, NULL, out));
}

/* The base wrench columns are what the world applies: they equal the rate of change of the
 * momentum minus gravity, about the world origin (Newton and Euler for the whole
 * mechanism, by finite differences). For a floating base the base DOFs' tau are the same
 * wrench about the root's origin p: tau_xyz = f, tau_rot = E^T n_p (docs/conventions.md). */
static void check_momentum_balance(const char *path, int floating)
{
    tu_table t;
    tu_states s;
    id_against_api(path, floating, 31, &t, &s);
    mbd_model *m = load(path, floating);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    int nv = s.nv, root = first_root(m);
    double g[3], mass = mbd_model_total_mass(m);
    mbd_model_gravity(m, g);
    mom_ctx c = {m, d, NULL, NULL, NULL, tu_alloc(nv), tu_alloc(nv)};
    for (int r = 0; r < s.nrow; r++) {
        c.q = s.q + r * nv;
        c.qd = s.qd + r * nv;
        c.qdd = s.qdd + r * nv;
        double dmom[6], com[3], p[3], wo[6], expect[6], got[6];
        tu_fd_derivative(momentum_at, &c, 6, 1e-3, 6, dmom);
        TU_OK(mbd_center_of_mass(m, d, c.q, com, NULL));
        TU_OK(mbd_kinematics(m, d, c.q, NULL, NULL));
        TU_OK(mbd_body_pose(m, d, root, NULL, p));
        /* about the origin: f = dP/dt - m g, n_O = dL_O/dt - c x m g */
        double mg[3] = {mass * g[0], mass * g[1], mass * g[2]}, cxmg[3], pxf[3];
        tu_cross(cxmg, com, mg);
        for (int k = 0; k < 3; k++) {
            wo[3 + k] = dmom[3 + k] - mg[k];
            wo[k] = dmom[k] - cxmg[k];
        }
        /* CSV order: torque, then force */
        memcpy(expect, wo, sizeof expect);
        memcpy(got, t.v + r * t.ncol + 1 + nv, sizeof got);
        TU_ASSERT_CLOSE("cli base wrench vs momentum balance", got, expect, 6, 1e-10, 1.0);
        /* about the root's origin p: n_p = n_O - p x f, force first for the check below */
        double np[6];
        tu_cross(pxf, p, got + 3);
        for (int k = 0; k < 3; k++) {
            np[k] = got[3 + k];
            np[3 + k] = got[k] - pxf[k];
        }

        if (floating) {
            /* base DOFs are 0..5 of the root: x y z theta psi phi */
            int a = mbd_body_dof_address(m, root), qa = mbd_body_q_address(m, root);
            const double *row = t.v + r * t.ncol + 1;
            double E[9], lam[6], tb[3] = {c.q[qa + 3], c.q[qa + 4], c.q[qa + 5]};
            tu_rate_matrix(E, tb[0], tb[1]);
            for (int k = 0; k < 3; k++) {
                lam[k] = np[k];
                lam[3 + k] = E[0 * 3 + k] * np[3] + E[1 * 3 + k] * np[4] + E[2 * 3 + k] * np[5];
            }
            assert_string_equal(mbd_model_dof_name(m, a), "base.x");
            TU_ASSERT_CLOSE("cli base tau vs E^T base wrench", row + a, lam, 6, 1e-13, 1e-9);
        }
    }
    free(c.qt);
    free(c.qdt);
    tu_table_free(&t);
    tu_states_free(&s);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_id_base_wrench_momentum(void **state)
{
    (void)state;
    check_momentum_balance(PENDULUM, 0);
    check_momentum_balance(PENDULUM, 1);
    check_momentum_balance("tests/models/ur5_robot.urdf", 0);
    check_momentum_balance("tests/models/solo12.urdf", 1);
}

/* The pendulum at rest at q = 0, from the URDF's numbers: all frames are parallel to the
 * world, joint origins at (0.0060872, 0, 0.035) and +(0.023, 0, 0.1); the world holds the
 * weight, f = (0, 0, 9.81 m), with the torque (c - p) x f about the root's origin p = 0,
 * and each joint's torque about x balances the weight of its subtree:
 * tau_i = 9.81 sum_j m_j y_j (the joint origins lie at y = 0). */
static void test_id_pendulum_statics_by_hand(void **state)
{
    (void)state;
    const double m[3] = {0.10159, 0.26703, 0.33238};
    const double c[3][3] = {{0.0030299, 2.6279E-13, 0.02912},
                            {0.0060872 + 0.0086107, 2.1727E-06, 0.035 + 0.036012},
                            {0.0060872 + 0.023 - 0.0050107, 1.9371E-10, 0.035 + 0.1 + 0.10088}};
    double M = m[0] + m[1] + m[2], com[3] = {0, 0, 0};
    for (int b = 0; b < 3; b++)
        for (int k = 0; k < 3; k++)
            com[k] += m[b] * c[b][k] / M;
    double f[3] = {0, 0, 9.81 * M}, n[3];
    tu_cross(n, com, f);
    /* the root's origin is the world's at q = 0 */
    double expect[8] = {9.81 * (m[1] * c[1][1] + m[2] * c[2][1]), 9.81 * m[2] * c[2][1],
                        n[0], n[1], n[2], f[0], f[1], f[2]};

    char in[64];
    FILE *fp = tu_cli_temp_file(in);
    fprintf(fp, "q.joint1,q.joint2,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n0,0,0,0,0,0\n");
    fclose(fp);
    char *out;
    assert_int_equal(tu_cli_run(&out, NULL, "id " PENDULUM " -i %s", in), 0);
    tu_table t;
    tu_table_parse(out, &t, 0);
    assert_int_equal(t.ncol, 8);  /* no t column in, none out */
    assert_int_equal(t.nrow, 1);
    assert_string_equal(t.name[0], "tau.joint1");
    TU_ASSERT_CLOSE("cli pendulum statics", t.v, expect, 8, 1e-12, 1e-12);
    tu_table_free(&t);
    free(out);
    unlink(in);
}

/* ---- mass matrix and forward dynamics ----------------------------------------------------- */

static void test_mass_matches_api(void **state)
{
    (void)state;
    static const char *const models[] = {PENDULUM, "tests/models/ur5_robot.urdf"};
    for (int k = 0; k < 2; k++) {
        mbd_model *m = load(models[k], k);
        mbd_data *d = mbd_data_create(m);
        int nv = mbd_model_nv(m);
        tu_states s;
        tu_states_random(&s, m, 4, 40u + (unsigned)k);
        char in[64];
        write_states(in, m, &s, "qdd.", s.qdd);
        char *out, *err;
        int rc = tu_cli_run(&out, &err, "mass %s%s -i %s", models[k],
                          k ? " --floating-base" : "", in);
        if (rc)
            print_error("%s\n", err);
        assert_int_equal(rc, 0);
        tu_table t;
        tu_table_parse(out, &t, 0);
        assert_int_equal(t.ncol, 1 + nv * nv);
        assert_int_equal(t.nrow, 4);
        char name[64];
        snprintf(name, sizeof name, "M.%d.%d", nv - 1, nv - 2);
        assert_string_equal(t.name[1 + (nv - 1) * nv + nv - 2], name);
        double *M = tu_alloc(nv * nv);
        for (int r = 0; r < 4; r++) {
            TU_OK(mbd_mass_matrix(m, d, s.q + r * nv, M));
            for (int i = 0; i < nv * nv; i++)
                assert_true(rel_equal(t.v[r * t.ncol + 1 + i], M[i], 1e-15));
            /* row-major and symmetric */
            assert_true(t.v[r * t.ncol + 1 + 1] == t.v[r * t.ncol + 1 + nv]);
        }
        free(M);
        tu_table_free(&t);
        tu_states_free(&s);
        free(out);
        free(err);
        unlink(in);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

/* fd on the tau that the C API's inverse dynamics gives must return the accelerations. */
static void test_fd_inverts_id(void **state)
{
    (void)state;
    static const char *const models[] = {"tests/models/ur5_robot.urdf",
                                         "tests/models/panda.urdf", PENDULUM};
    static const int floating[] = {0, 1, 0};
    for (int k = 0; k < 3; k++) {
        mbd_model *m = load(models[k], floating[k]);
        mbd_data *d = mbd_data_create(m);
        int nv = mbd_model_nv(m), nrow = 5;
        tu_states s;
        tu_states_random(&s, m, nrow, 50u + (unsigned)k);
        double *tau = tu_alloc(nrow * nv);
        for (int r = 0; r < nrow; r++)
            TU_OK(mbd_inverse_dynamics(m, d, s.q + r * nv, s.qd + r * nv, s.qdd + r * nv,
                                       NULL, 0, tau + r * nv));
        char in[64];
        write_states(in, m, &s, "tau.", tau);
        char *out, *err;
        int rc = tu_cli_run(&out, &err, "fd %s%s -i %s", models[k],
                          floating[k] ? " --floating-base" : "", in);
        if (rc)
            print_error("%s\n", err);
        assert_int_equal(rc, 0);
        tu_table t;
        tu_table_parse(out, &t, 0);
        assert_int_equal(t.ncol, 1 + nv);
        assert_int_equal(t.nrow, nrow);
        char name[300];
        snprintf(name, sizeof name, "qdd.%s", mbd_model_dof_name(m, 0));
        assert_string_equal(t.name[1], name);
        for (int r = 0; r < nrow; r++)
            TU_ASSERT_CLOSE("cli fd(id(qdd)) = qdd", t.v + r * t.ncol + 1, s.qdd + r * nv, nv,
                            1e-10, 1.0);
        tu_table_free(&t);
        free(tau);
        tu_states_free(&s);
        free(out);
        free(err);
        unlink(in);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

/* ---- number formats, standard streams ----------------------------------------------------- */

static void test_precision_and_stdin(void **state)
{
    (void)state;
    mbd_model *m = load(PENDULUM, 0);
    mbd_data *d = mbd_data_create(m);
    tu_states s;
    tu_states_random(&s, m, 3, 60);
    char in[64];
    write_states(in, m, &s, "qdd.", s.qdd);
    char *out;
    assert_int_equal(tu_cli_run(&out, NULL, "id " PENDULUM " --precision 4 -i - < %s", in), 0);
    /* each field is the API's value printed with %.4g */
    char *save = NULL, *line = strtok_r(out, "\n", &save);
    assert_non_null(line);
    double tau[2];
    for (int r = 0; r < 3; r++) {
        line = strtok_r(NULL, "\n", &save);
        assert_non_null(line);
        TU_OK(mbd_inverse_dynamics(m, d, s.q + 2 * r, s.qd + 2 * r, s.qdd + 2 * r, NULL, 0,
                                   tau));
        char expect[128];
        snprintf(expect, sizeof expect, "%.3f,%.4g,%.4g,", 0.001 * r, tau[0], tau[1]);
        assert_memory_equal(line, expect, strlen(expect));
    }
    assert_null(strtok_r(NULL, "\n", &save));
    free(out);
    unlink(in);
    tu_states_free(&s);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* ---- bad input ------------------------------------------------------------------------------ */

static const char good_header[] = "q.joint1,q.joint2,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n";

/* Runs mbd id on text; returns the exit code and stderr. */
static int id_on_text(const char *text, char *in, char **err, const char *extra)
{
    FILE *f = tu_cli_temp_file(in);
    fputs(text, f);
    fclose(f);
    return tu_cli_run(NULL, err, "id " PENDULUM " -i %s %s", in, extra ? extra : "");
}

static void test_bad_rows_report_line(void **state)
{
    (void)state;
    /* the bad row is on line 6 in every case (comments and blank lines count) */
    static const char *const bad[] = {
        "0.1,0.2,0.3,0.4,0.5,abc\n",      /* not a number */
        "0.1,0.2,0.3,0.4,0.5,1.5x\n",     /* trailing text */
        "0.1,0.2,0.3,0.4,0.5,\n",         /* empty field */
        "0.1,0.2,0.3,0.4,0.5,inf\n",      /* not finite */
        "0.1,0.2,0.3,0.4,nan,0.6\n",
        "0.1,0.2,0.3,0.4,0.5,1e999\n",    /* overflows */
        "0.1,0.2,0.3,0.4,0.5\n",          /* too few fields */
        "0.1,0.2,0.3,0.4,0.5,0.6,0.7\n",  /* too many */
        "0.1 0.2,0.3,0.4,0.5,0.6\n",
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char text[1024], in[64], expect[128], *err;
        snprintf(text, sizeof text, "# test\n%s\n1,2,3,4,5,6\n# comment\n%s1,1,1,1,1,1\n",
                 good_header, bad[k]);
        int rc = id_on_text(text, in, &err, NULL);
        snprintf(expect, sizeof expect, "%s:6: ", in);
        if (rc != 1 || !strstr(err, expect))
            print_error("case %zu: exit %d, stderr:\n%s\n", k, rc, err);
        assert_int_equal(rc, 1);
        assert_non_null(strstr(err, expect));
        free(err);
        unlink(in);
    }
}

static void test_missing_column(void **state)
{
    (void)state;
    static const char *const texts[] = {
        "q.joint1,q.joint2,qd.joint1,qdd.joint1,qdd.joint2\n1,2,3,4,5\n",
        "q.joint1,q.joint2,qd.joint1,qd.joint2,qdd.joint2\n1,2,3,4,5\n",
        "q.joint2,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n1,2,3,4,5\n",
    };
    static const char *const missing[] = {"'qd.joint2'", "'qdd.joint1'", "'q.joint1'"};
    for (int k = 0; k < 3; k++) {
        char in[64], *err;
        int rc = id_on_text(texts[k], in, &err, NULL);
        if (rc != 1 || !strstr(err, missing[k]))
            print_error("case %d: exit %d, stderr:\n%s\n", k, rc, err);
        assert_int_equal(rc, 1);
        assert_non_null(strstr(err, missing[k]));
        free(err);
        unlink(in);
    }
    /* duplicate and unnamed columns, an empty file */
    static const char *const other[] = {
        "q.joint1,q.joint1,q.joint2,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n",
        "q.joint1,,q.joint2,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n",
        "",
        "# only a comment\n\n",
    };
    for (int k = 0; k < 4; k++) {
        char in[64], *err;
        assert_int_equal(id_on_text(other[k], in, &err, NULL), 1);
        assert_true(strlen(err) > 0);
        free(err);
        unlink(in);
    }
}

static void test_missing_files(void **state)
{
    (void)state;
    char in[64], *err;
    FILE *f = tu_cli_temp_file(in);
    fprintf(f, "%s0,0,0,0,0,0\n", good_header);
    fclose(f);
    assert_int_equal(tu_cli_run(NULL, NULL, "id tests/models/no_such.urdf -i %s", in), 1);
    assert_int_equal(tu_cli_run(NULL, NULL, "info tests/models/no_such.urdf"), 1);
    assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i /tmp/no/such/file.csv"), 1);
    assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i /tmp"), 1);
    /* a broken model file: the loader's message, exit 1 */
    char bad[64];
    f = tu_cli_temp_file(bad);
    fprintf(f, "<robot name=\"x\"><link name=\"a\"><inertial><mass value=\"-1\"/>"
               "</inertial></link></robot>\n");
    fclose(f);
    assert_int_equal(tu_cli_run(NULL, &err, "info %s", bad), 1);
    assert_true(strlen(err) > 0);
    free(err);
    assert_int_equal(tu_cli_run(NULL, NULL, "id %s -i %s", bad, in), 1);
    /* an output folder that does not exist */
    assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i %s -o /tmp/no/such/out.csv", in),
                     1);
    unlink(bad);
    unlink(in);
}

static int dir_entries(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        n += strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    closedir(d);
    return n;
}

/* A run that fails leaves neither the output nor a temporary file, and does not touch an
 * existing output; a run that succeeds replaces it whole. */
static void test_output_complete_or_absent(void **state)
{
    (void)state;
    char dir[] = "/tmp/test_cli_dir_XXXXXX", in[64], out[128], text[512];
    assert_non_null(mkdtemp(dir));
    snprintf(out, sizeof out, "%s/out.csv", dir);
    snprintf(text, sizeof text, "%s0,0,0,0,0,0\n1,1,1,1,1,1\n1,1,1,1,1,oops\n", good_header);
    char *err;
    assert_int_equal(id_on_text(text, in, &err, NULL), 1);
    free(err);
    unlink(in);
    FILE *f = tu_cli_temp_file(in);
    fputs(text, f);
    fclose(f);
    assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i %s -o %s", in, out), 1);
    assert_int_equal(dir_entries(dir), 0);

    /* an existing output survives a failed run unchanged */
    f = fopen(out, "w");
    assert_non_null(f);
    fputs("old\n", f);
    fclose(f);
    assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i %s -o %s", in, out), 1);
    assert_int_equal(dir_entries(dir), 1);
    char *old = tu_read_file(out, NULL);
    assert_string_equal(old, "old\n");
    free(old);

    /* success: complete output, no temporary left */
    f = fopen(in, "w");
    assert_non_null(f);
    fprintf(f, "%s0,0,0,0,0,0\n1,1,1,1,1,1\n", good_header);
    fclose(f);
    assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i %s -o %s", in, out), 0);
    assert_int_equal(dir_entries(dir), 1);
    char *text2 = tu_read_file(out, NULL);
    tu_table t;
    tu_table_parse(text2, &t, 0);
    assert_int_equal(t.nrow, 2);
    assert_int_equal(t.ncol, 8);
    tu_table_free(&t);
    free(text2);
    struct stat st;
    assert_int_equal(stat(out, &st), 0);
    assert_true(st.st_mode & S_IRUSR);

    unlink(out);
    unlink(in);
    assert_int_equal(rmdir(dir), 0);
}

/* Corrupted and truncated inputs: the tool reports (exit 1) or accepts (exit 0), never crashes;
 * lines of any length are read whole. */
/* The tool's output for one pendulum row at rest, for the output-target tests. */
static char *expected_rest_output(void)
{
    char in[64];
    char *out;
    FILE *f = tu_cli_temp_file(in);
    fprintf(f, "%s0,0,0,0,0,0\n", good_header);
    fclose(f);
    assert_int_equal(tu_cli_run(&out, NULL, "id " PENDULUM " -i %s", in), 0);
    unlink(in);
    return out;
}

/* -o through a symbolic link writes the link's target and keeps the link, also for a
 * dangling link (the target is created) and a link to a link */
static void test_output_symlink(void **state)
{
    (void)state;
    char dir[] = "/tmp/test_cli_dir_XXXXXX", in[64], target[128], link1[128], link2[128];
    assert_non_null(mkdtemp(dir));
    snprintf(target, sizeof target, "%s/target.csv", dir);
    snprintf(link1, sizeof link1, "%s/link.csv", dir);
    snprintf(link2, sizeof link2, "%s/link2.csv", dir);
    char *expect = expected_rest_output();
    FILE *f = tu_cli_temp_file(in);
    fprintf(f, "%s0,0,0,0,0,0\n", good_header);
    fclose(f);
    for (int existing = 0; existing < 2; existing++) {
        if (existing) {
            f = fopen(target, "w");
            assert_non_null(f);
            fputs("old\n", f);
            fclose(f);
            assert_int_equal(chmod(target, 0640), 0);
        }
        assert_int_equal(symlink("target.csv", link1), 0);   /* relative to the link */
        assert_int_equal(symlink(link1, link2), 0);
        assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i %s -o %s", in, link2), 0);
        struct stat st;
        assert_int_equal(lstat(link1, &st), 0);
        assert_true(S_ISLNK(st.st_mode));
        assert_int_equal(lstat(link2, &st), 0);
        assert_true(S_ISLNK(st.st_mode));
        assert_int_equal(lstat(target, &st), 0);
        assert_true(S_ISREG(st.st_mode));
        if (existing)
            assert_int_equal(st.st_mode & 0777, 0640);   /* the file keeps its permissions */
        char *got = tu_read_file(target, NULL);
        assert_string_equal(got, expect);
        free(got);
        assert_int_equal(dir_entries(dir), 3);   /* no temporary file left */
        /* a failed run leaves the target as it was */
        char bad[64];
        FILE *g = tu_cli_temp_file(bad);
        fprintf(g, "%s0,0,0,0,0,oops\n", good_header);
        fclose(g);
        assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i %s -o %s", bad, link1), 1);
        got = tu_read_file(target, NULL);
        assert_string_equal(got, expect);
        free(got);
        assert_int_equal(dir_entries(dir), 3);
        unlink(bad);
        unlink(link1);
        unlink(link2);
        unlink(target);
    }
    /* a loop of links is an error, not a hang */
    assert_int_equal(symlink("b", link1), 0);
    snprintf(link2, sizeof link2, "%s/b", dir);
    assert_int_equal(symlink("link.csv", link2), 0);
    char *err;
    assert_int_equal(tu_cli_run(NULL, &err, "id " PENDULUM " -i %s -o %s", in, link1), 1);
    assert_true(strlen(err) > 0);
    free(err);
    unlink(link1);
    unlink(link2);
    free(expect);
    unlink(in);
    assert_int_equal(rmdir(dir), 0);
}

/* -o onto a character device or a FIFO streams into it: the node stays what it was */
static void test_output_devices(void **state)
{
    (void)state;
    char dir[] = "/tmp/test_cli_dir_XXXXXX", in[64], fifo[128], got_path[128];
    assert_non_null(mkdtemp(dir));
    FILE *f = tu_cli_temp_file(in);
    fprintf(f, "%s0,0,0,0,0,0\n", good_header);
    fclose(f);
    struct stat before, after;
    assert_int_equal(stat("/dev/null", &before), 0);
    assert_true(S_ISCHR(before.st_mode));
    assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i %s -o /dev/null", in), 0);
    assert_int_equal(stat("/dev/null", &after), 0);
    assert_true(S_ISCHR(after.st_mode));
    assert_true(after.st_ino == before.st_ino && after.st_rdev == before.st_rdev);

    /* a FIFO: a reader (cat, in the same shell line) gets the rows; the FIFO stays */
    snprintf(fifo, sizeof fifo, "%s/pipe", dir);
    snprintf(got_path, sizeof got_path, "%s/got.csv", dir);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    char *expect = expected_rest_output();
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "cat %s > %s & '%s' id " PENDULUM " -i %s -o %s; wait", fifo,
             got_path, tu_cli_tool, in, fifo);
    int st = system(cmd);
    assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    assert_int_equal(lstat(fifo, &after), 0);
    assert_true(S_ISFIFO(after.st_mode));
    char *got = tu_read_file(got_path, NULL);
    assert_string_equal(got, expect);
    free(got);
    free(expect);
    /* a folder is an error */
    char *err;
    assert_int_equal(tu_cli_run(NULL, &err, "id " PENDULUM " -i %s -o %s", in, dir), 1);
    assert_non_null(strstr(err, "folder"));
    free(err);
    unlink(fifo);
    unlink(got_path);
    unlink(in);
    assert_int_equal(rmdir(dir), 0);
}

/* past the file size limit (ulimit -f in a child shell) the run fails with an I/O error,
 * not SIGXFSZ, and leaves no temporary file; the old output survives */
static void test_output_file_size_limit(void **state)
{
    (void)state;
    char dir[] = "/tmp/test_cli_dir_XXXXXX", in[64], out[128];
    assert_non_null(mkdtemp(dir));
    snprintf(out, sizeof out, "%s/out.csv", dir);
    FILE *f = tu_cli_temp_file(in);
    fputs(good_header, f);
    for (int r = 0; r < 20000; r++)   /* about 2 MB of output */
        fprintf(f, "0.%d,0.5,1,2,3,%d\n", r, r);
    fclose(f);
    f = fopen(out, "w");
    assert_non_null(f);
    fputs("old\n", f);
    fclose(f);
    for (int to_stdout = 0; to_stdout < 2; to_stdout++) {
        char cmd[8192], errp[64];
        fclose(tu_cli_temp_file(errp));
        if (to_stdout)
            snprintf(cmd, sizeof cmd, "ulimit -f 64; '%s' id " PENDULUM " -i %s > %s/s.csv "
                     "2>%s", tu_cli_tool, in, dir, errp);
        else
            snprintf(cmd, sizeof cmd, "ulimit -f 64; '%s' id " PENDULUM " -i %s -o %s 2>%s",
                     tu_cli_tool, in, out, errp);
        int st = system(cmd);
        char *err = tu_read_file(errp, NULL);
        unlink(errp);
        if (!WIFEXITED(st) || WEXITSTATUS(st) != 1)
            print_error("status %d, stderr:\n%s\n", st, err);
        assert_true(WIFEXITED(st));   /* not killed by SIGXFSZ */
        assert_int_equal(WEXITSTATUS(st), 1);
        assert_non_null(strstr(err, "File too large"));
        free(err);
    }
    char path[160];
    snprintf(path, sizeof path, "%s/s.csv", dir);
    unlink(path);
    assert_int_equal(dir_entries(dir), 1);   /* out.csv only: no temporary file */
    char *old = tu_read_file(out, NULL);
    assert_string_equal(old, "old\n");
    free(old);
    unlink(out);
    unlink(in);
    assert_int_equal(rmdir(dir), 0);
}

/* a UTF-8 byte-order mark is skipped; quoted header names and fields are unquoted; a
 * malformed quote is reported with its line and field */
static void test_bom_and_quotes(void **state)
{
    (void)state;
    char *expect = expected_rest_output();
    static const char *const good[] = {
        "\xEF\xBB\xBFq.joint1,q.joint2,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n0,0,0,0,0,0\n",
        "\"q.joint1\",\"q.joint2\",\"qd.joint1\",\"qd.joint2\",\"qdd.joint1\",\"qdd.joint2\"\n"
        "0,0,0,0,0,0\n",
        "\xEF\xBB\xBF\"q.joint1\", \"q.joint2\" ,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n"
        "\"0\",0,0,0,0,\"0\"\n",
    };
    for (int k = 0; k < 3; k++) {
        char in[64], *out, *err;
        FILE *f = tu_cli_temp_file(in);
        fputs(good[k], f);
        fclose(f);
        int rc = tu_cli_run(&out, &err, "id " PENDULUM " -i %s", in);
        if (rc != 0)
            print_error("case %d: %s\n", k, err);
        assert_int_equal(rc, 0);
        assert_string_equal(out, expect);
        free(out);
        free(err);
        unlink(in);
    }
    /* a quoted name with a comma is one column (and names no DOF here) */
    static const char *const bad[] = {
        "\"q.joint1,q.joint2,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n",
        "\"q.joint1\"x,q.joint2,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n",
        "q.joint1,q.joint2,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n0,\"0,0,0,0,0\n",
    };
    static const char *const why[] = {":1: field 1: no closing quote",
                                      ":1: field 1: text after the closing quote",
                                      ":2: field 2: no closing quote"};
    for (int k = 0; k < 3; k++) {
        char in[64], *err;
        int rc = id_on_text(bad[k], in, &err, NULL);
        if (rc != 1 || !strstr(err, why[k]))
            print_error("case %d: exit %d, stderr:\n%s\n", k, rc, err);
        assert_int_equal(rc, 1);
        assert_non_null(strstr(err, why[k]));
        free(err);
        unlink(in);
    }
    free(expect);
}

/* columns that name no DOF are an error naming them, with a hint for a floating base;
 * --ignore-unmatched-columns accepts them */
static void test_unmatched_columns(void **state)
{
    (void)state;
    char in[64], *err, *out;
    char text[1024];
    snprintf(text, sizeof text, "q.base.x,q.base.psi,qd.base.x,tau.joint9,%s", good_header);
    snprintf(text + strlen(text) - 1, sizeof text - strlen(text) + 1,
             "\n1,2,3,4,0,0,0,0,0,0\n");
    assert_int_equal(id_on_text(text, in, &err, NULL), 1);
    assert_non_null(strstr(err, ":1: 4 columns name no DOF of the model: 'q.base.x', "
                                "'q.base.psi', 'qd.base.x', 'tau.joint9'"));
    assert_non_null(strstr(err, "--floating-base"));
    assert_non_null(strstr(err, "--ignore-unmatched-columns"));
    free(err);
    unlink(in);
    /* without base DOFs: no floating-base hint */
    snprintf(text, sizeof text, "qdd.elbow,%s", good_header);
    snprintf(text + strlen(text) - 1, sizeof text - strlen(text) + 1, "\n1,0,0,0,0,0,0\n");
    assert_int_equal(id_on_text(text, in, &err, NULL), 1);
    assert_non_null(strstr(err, "1 column names no DOF of the model: 'qdd.elbow'"));
    assert_null(strstr(err, "--floating-base"));
    free(err);
    /* accepted on request, ignored in the results; other columns are ignored anyway */
    char *expect = expected_rest_output();
    assert_int_equal(tu_cli_run(&out, &err, "id " PENDULUM " -i %s --ignore-unmatched-columns",
                              in), 0);
    assert_string_equal(out, expect);
    free(out);
    free(err);
    unlink(in);
    /* simulate's initial state and force table follow the same rule */
    snprintf(text, sizeof text, "q.joint1,q.joint2,q.base.z\n0.1,0.2,1\n");
    FILE *f = tu_cli_temp_file(in);
    fputs(text, f);
    fclose(f);
    assert_int_equal(tu_cli_run(NULL, &err, "simulate " PENDULUM " -i %s --t-end 0.01", in), 1);
    assert_non_null(strstr(err, "1 column names no DOF of the model: 'q.base.z'"));
    assert_non_null(strstr(err, "--floating-base"));
    free(err);
    assert_int_equal(tu_cli_run(NULL, NULL, "simulate " PENDULUM " -i %s --t-end 0.01 "
                              "--ignore-unmatched-columns", in), 0);
    unlink(in);
    f = tu_cli_temp_file(in);
    fputs("t,tau.joint1,tau.joint2,tau.joint3\n0,0,0,0\n", f);
    fclose(f);
    assert_int_equal(tu_cli_run(NULL, &err, "simulate " PENDULUM " --q0 0,0 --tau %s "
                              "--t-end 0.01", in), 1);
    assert_non_null(strstr(err, "'tau.joint3'"));
    free(err);
    unlink(in);
    snprintf(text, sizeof text, "notes,base.fx,%s", good_header);
    snprintf(text + strlen(text) - 1, sizeof text - strlen(text) + 1, "\nx,1,0,0,0,0,0,0\n");
    assert_int_equal(id_on_text(text, in, NULL, NULL), 0);
    unlink(in);
    free(expect);
}

/* Columns the command does not use, in runs of 1 to 25 of short and long fields (the
 * reader skips a run at once, 16 bytes at a time): the results are those of the file without them, and a row with a
 * field more or less is still reported at its line. */
static void test_skipped_column_runs(void **state)
{
    (void)state;
    static const int run_before[7] = {2, 1, 0, 0, 7, 0, 25};   /* before each, and after */
    static const char *const used[6] = {"q.joint1", "q.joint2", "qd.joint1",
                                        "qd.joint2", "qdd.joint1", "qdd.joint2"};
    static const char *const rows[3][6] = {
        {"0.5255388021469116", "-1.25", "3", "0.000012345678901234567", "-7.5e-3", "2"},
        {"1", "2", "3", "4", "5", "6"},
        {"-0.22301101684570312", "0.27367401123046875", "1e-300", "123456.789", "-0", "9"},
    };
    char plain[2048], wide[8192], in[64], *out_plain, *out_wide, *err;
    size_t np = 0, nw = 0;
    np += (size_t)snprintf(plain + np, sizeof plain - np, "%s", good_header);
    for (int c = 0; c < 7; c++) {
        for (int e = 0; e < run_before[c]; e++)
            nw += (size_t)snprintf(wide + nw, sizeof wide - nw, "%sextra%d.%d",
                                   nw && wide[nw - 1] != '\n' ? "," : "", c, e);
        if (c < 6)
            nw += (size_t)snprintf(wide + nw, sizeof wide - nw, "%s%s", nw ? "," : "",
                                   used[c]);
    }
    nw += (size_t)snprintf(wide + nw, sizeof wide - nw, "\n");
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 6; c++)
            np += (size_t)snprintf(plain + np, sizeof plain - np, "%s%s", c ? "," : "",
                                   rows[r][c]);
        np += (size_t)snprintf(plain + np, sizeof plain - np, "\n");
        int first = 1;
        for (int c = 0; c < 7; c++) {
            for (int e = 0; e < run_before[c]; e++, first = 0)
                nw += (size_t)snprintf(wide + nw, sizeof wide - nw,
                                       e % 3 ? "%s%d" : "%s%d234567.89012345", first ? "" : ",",
                                       e + c);
            if (c < 6) {
                nw += (size_t)snprintf(wide + nw, sizeof wide - nw, "%s%s", first ? "" : ",",
                                       rows[r][c]);
                first = 0;
            }
        }
        nw += (size_t)snprintf(wide + nw, sizeof wide - nw, "\n");
    }
    assert_int_equal(id_on_text(plain, in, NULL, NULL), 0);
    assert_int_equal(tu_cli_run(&out_plain, NULL, "id " PENDULUM " -i %s", in), 0);
    unlink(in);
    assert_int_equal(id_on_text(wide, in, NULL, NULL), 0);
    assert_int_equal(tu_cli_run(&out_wide, NULL, "id " PENDULUM " -i %s", in), 0);
    unlink(in);
    assert_string_equal(out_wide, out_plain);
    free(out_plain);
    free(out_wide);
    /* the last row (line 4) with its last field dropped, or with one more */
    size_t keep = (size_t)(strrchr(wide, ',') - wide);
    for (int k = 0; k < 2; k++) {
        char text[8192];
        if (k == 0)
            snprintf(text, sizeof text, "%.*s\n", (int)keep, wide);
        else
            snprintf(text, sizeof text, "%.*s,1\n", (int)(nw - 1), wide);
        char expect[128];
        int rc = id_on_text(text, in, &err, NULL);
        snprintf(expect, sizeof expect, "%s:4: %d fields, but the header has 41", in,
                 k == 0 ? 40 : 42);
        if (rc != 1 || !strstr(err, expect))
            print_error("case %d: exit %d, stderr:\n%s\n", k, rc, err);
        assert_int_equal(rc, 1);
        assert_non_null(strstr(err, expect));
        free(err);
        unlink(in);
    }
}

/* A 20,000-link chain through info, id and fd: the output of info stays linear in the
 * model (no padding to the deepest level), headers of 80,000 columns are matched, and the
 * numbers are the library's. */
static void test_long_chain(void **state)
{
    (void)state;
    enum { N = 20000 };
    char urdf[64], in[64];
    FILE *f = tu_cli_temp_file(urdf);
    fprintf(f, "<?xml version=\"1.0\"?>\n<robot name=\"chain\">\n");
    for (int i = 0; i <= N; i++)
        fprintf(f, "<link name=\"l%d\"><inertial><origin xyz=\"0.05 0 0\"/><mass value=\"1\"/>"
                   "<inertia ixx=\"1e-3\" ixy=\"0\" ixz=\"0\" iyy=\"1e-3\" iyz=\"0\" izz=\"1e-3\"/>"
                   "</inertial></link>\n", i);
    for (int i = 0; i < N; i++)
        fprintf(f, "<joint name=\"j%d\" type=\"revolute\"><parent link=\"l%d\"/><child "
                   "link=\"l%d\"/><origin xyz=\"0.1 0 0\"/><axis xyz=\"0 %d 1\"/><limit "
                   "lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>\n",
                i, i, i + 1, i % 2);
    fprintf(f, "</robot>\n");
    fclose(f);
    mbd_model *m = load(urdf, 0);
    int nv = mbd_model_nv(m);
    assert_int_equal(nv, N);
    char *out;
    assert_int_equal(tu_cli_run(&out, NULL, "info %s", urdf), 0);
    assert_true(strlen(out) < (size_t)N * 200);
    assert_non_null(strstr(out, "\nnv:         20000\n"));
    free(out);

    double *q = tu_alloc(nv), *qd = tu_alloc(nv), *qdd = tu_alloc(nv), *tau = tu_alloc(nv);
    unsigned seed = 5;
    tu_uniform_vec(&seed, q, nv, -0.1, 0.1);
    tu_uniform_vec(&seed, qd, nv, -0.1, 0.1);
    tu_uniform_vec(&seed, qdd, nv, -0.1, 0.1);
    f = tu_cli_temp_file(in);
    const char *prefix[4] = {"q.", "qd.", "qdd.", "tau."};
    for (int g = 0; g < 4; g++)
        for (int i = 0; i < nv; i++)
            fprintf(f, "%s%s%s", g || i ? "," : "", prefix[g], mbd_model_dof_name(m, i));
    fputc('\n', f);
    const double *vals[4] = {q, qd, qdd, qdd};
    for (int g = 0; g < 4; g++)
        for (int i = 0; i < nv; i++)
            fprintf(f, "%s%.17g", g || i ? "," : "", vals[g][i]);
    fputc('\n', f);
    fclose(f);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    for (int fd = 0; fd < 2; fd++) {
        assert_int_equal(tu_cli_run(&out, NULL, "%s %s -i %s", fd ? "fd" : "id", urdf, in), 0);
        tu_table t;
        tu_table_parse(out, &t, 0);
        free(out);
        assert_int_equal(t.nrow, 1);
        assert_int_equal(t.ncol, fd ? nv : nv + 6);
        if (fd)
            TU_OK(mbd_forward_dynamics(m, d, q, qd, qdd, NULL, 0, tau));
        else
            TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, tau));
        assert_memory_equal(t.v, tau, (size_t)nv * sizeof(double));
        tu_table_free(&t);
    }
    mbd_data_free(d);
    free(q);
    free(qd);
    free(qdd);
    free(tau);
    mbd_model_free(m);
    unlink(in);
    unlink(urdf);
}

/* out has nrow rows whose first column (t) counts 0, 1, ...: all rows, in input order */
static void assert_rows_in_order(const char *out, int nrow)
{
    tu_table t;
    tu_table_parse(out, &t, 0);
    assert_int_equal(t.nrow, nrow);
    for (int r = 0; r < nrow; r++) {
        char tt[16];
        snprintf(tt, sizeof tt, "%d", r);
        assert_string_equal(t.first[r], tt);
    }
    tu_table_free(&t);
}

/* Many rows over several threads: the output is the same for any thread count and in input
 * order, and of two bad rows in different threads' parts the first is reported, after
 * the rows before it. */
static void test_threads_keep_order(void **state)
{
    (void)state;
    enum { NROW = 3000 };
    char in[64], bad[64];
    FILE *f = tu_cli_temp_file(in), *g = tu_cli_temp_file(bad);
    fprintf(f, "t,%s", good_header);
    fprintf(g, "t,%s", good_header);
    unsigned seed = 77;
    for (int r = 0; r < NROW; r++) {
        double v[6];
        tu_uniform_vec(&seed, v, 6, -2.0, 2.0);
        fprintf(f, "%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", r, v[0], v[1], v[2], v[3], v[4],
                v[5]);
        if (r == 1700 || r == 2600)
            fprintf(g, "%d,%.17g,x,%.17g,%.17g,%.17g,%.17g\n", r, v[0], v[2], v[3], v[4], v[5]);
        else
            fprintf(g, "%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", r, v[0], v[1], v[2], v[3],
                    v[4], v[5]);
    }
    fclose(f);
    fclose(g);
    char *one, *out, *err;
    assert_int_equal(tu_cli_run(&one, NULL, "id " PENDULUM " -i %s --threads 1", in), 0);
    for (int th = 2; th <= 5; th += 3) {
        assert_int_equal(tu_cli_run(&out, NULL, "id " PENDULUM " -i %s --threads %d", in, th), 0);
        assert_string_equal(out, one);
        free(out);
    }
    assert_rows_in_order(one, NROW);
    for (int th = 1; th <= 4; th += 3) {
        assert_int_equal(tu_cli_run(&out, &err, "id " PENDULUM " -i %s --threads %d", bad, th), 1);
        /* header line 1, row r on line r + 2 */
        if (!strstr(err, ":1702: column 'q.joint2': 'x' is not a finite number"))
            print_error("threads %d: %s\n", th, err);
        assert_non_null(strstr(err, ":1702: column 'q.joint2'"));
        assert_null(strstr(err, ":2602:"));
        /* the stream has the rows before the bad one: the header and 1700 rows */
        size_t lines = 0;
        for (const char *c = out; *c; c++)
            lines += *c == '\n';
        assert_int_equal(lines, 1 + 1700);
        assert_true(strncmp(out, one, strlen(out)) == 0);
        free(out);
        free(err);
    }
    free(one);
    unlink(in);
    unlink(bad);
}

/* Inputs of many chunks (the tool reads whole lines a few hundred KiB at a time): comments,
 * blank lines and DOS line ends anywhere, a comment longer than a chunk, no line end on
 * the last row; the same rows for any thread count, and the line number of a bad row (a
 * bad number, a NUL byte) counted over every chunk before it. */
static void write_chunky(FILE *f, int nrow, int bad_row, int bad_kind, long *bad_line)
{
    long line = 1;
    fprintf(f, "t,%s", good_header);
    unsigned seed = 5;
    for (int r = 0; r < nrow; r++) {
        if (r % 997 == 13) {
            fprintf(f, "# comment before row %d\n", r);
            line++;
        }
        if (r % 1499 == 7) {
            fprintf(f, r % 2 ? "\n" : "   \t\n");
            line++;
        }
        if (r == nrow / 3) {
            fputs("#", f);
            for (int k = 0; k < 700000; k++)
                fputc('a' + k % 26, f);
            fputs("\n", f);
            line++;
        }
        double v[6];
        tu_uniform_vec(&seed, v, 6, -2.0, 2.0);
        line++;
        if (r == bad_row) {
            *bad_line = line;
            if (bad_kind == 0)
                fprintf(f, "%d,%.17g,%.17g,1.5e,%.17g,%.17g,%.17g\n", r, v[0], v[1], v[3], v[4],
                        v[5]);
            else
                fprintf(f, "%d,%.17g,%c,%.17g,%.17g,%.17g,%.17g\n", r, v[0], '\0', v[2], v[3],
                        v[4], v[5]);
            continue;
        }
        fprintf(f, "%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g%s", r, v[0], v[1], v[2], v[3],
                v[4], v[5], r + 1 == nrow ? "" : r % 7 == 3 ? "\r\n" : "\n");
    }
}

static void test_chunks_and_line_numbers(void **state)
{
    (void)state;
    enum { NROW = 25000 };
    char in[64], bad[2][64];
    long bad_line[2] = {0, 0}, unused = 0;
    FILE *f = tu_cli_temp_file(in);
    write_chunky(f, NROW, -1, 0, &unused);
    fclose(f);
    for (int k = 0; k < 2; k++) {
        FILE *g = tu_cli_temp_file(bad[k]);
        write_chunky(g, NROW, k ? 14001 : 19876, k, &bad_line[k]);
        fclose(g);
    }
    char *one, *out, *err;
    assert_int_equal(tu_cli_run(&one, NULL, "id " PENDULUM " -i %s --threads 1", in), 0);
    assert_rows_in_order(one, NROW);
    for (int th = 2; th <= 3; th++) {
        assert_int_equal(tu_cli_run(&out, NULL, "id " PENDULUM " -i %s --threads %d", in, th), 0);
        assert_string_equal(out, one);
        free(out);
        assert_int_equal(tu_cli_run(&out, NULL, "id " PENDULUM " -i - --threads %d < %s", th, in),
                         0);
        assert_string_equal(out, one);
        free(out);
    }
    static const char *const why[2] = {"column 'qd.joint1': '1.5e' is not a finite number",
                                       "NUL byte in the line"};
    for (int k = 0; k < 2; k++)
        for (int th = 1; th <= 3; th++) {
            assert_int_equal(tu_cli_run(&out, &err, "id " PENDULUM " -i %s --threads %d", bad[k],
                                        th), 1);
            char expect[256];
            snprintf(expect, sizeof expect, "%s:%ld: %s", bad[k], bad_line[k], why[k]);
            if (!strstr(err, expect))
                print_error("threads %d: expected '%s', got:\n%s\n", th, expect, err);
            assert_non_null(strstr(err, expect));
            /* the rows before the bad one, as with good input */
            int bad_row = k ? 14001 : 19876;
            size_t lines = 0;
            for (const char *c = out; *c; c++)
                lines += *c == '\n';
            assert_int_equal(lines, 1 + (size_t)bad_row);
            assert_true(strncmp(out, one, strlen(out)) == 0);
            free(out);
            free(err);
        }
    free(one);
    unlink(in);
    unlink(bad[0]);
    unlink(bad[1]);
}

/* every long option of every command's help is in the man page (groff writes '-' as
 * "\-") */
static void test_man_page_covers_help(void **state)
{
    (void)state;
    char *man = tu_read_file("libmbd/cli/mbd.1", NULL);
    static const char *const cmds[] = {"info", "id", "mass", "fd", "simulate", "identify"};
    int checked = 0;
    for (int k = 0; k < 6; k++) {
        char *out;
        assert_int_equal(tu_cli_run(&out, NULL, "%s --help", cmds[k]), 0);
        for (const char *p = out; (p = strstr(p, "--")) != NULL;) {
            const char *e = p + 2;
            while ((*e >= 'a' && *e <= 'z') || *e == '-' || (*e >= '0' && *e <= '9'))
                e++;
            char groff[128];
            size_t n = 0;
            for (const char *c = p; c < e && n + 3 < sizeof groff; c++) {
                if (*c == '-')
                    groff[n++] = '\\';
                groff[n++] = *c;
            }
            groff[n] = '\0';
            if (e - p > 2 && !strstr(man, groff))
                print_error("mbd.1 lacks %.*s (mbd %s --help)\n", (int)(e - p), p, cmds[k]);
            assert_true(e - p <= 2 || strstr(man, groff) != NULL);
            checked++;
            p = e;
        }
        free(out);
    }
    assert_true(checked > 10);
    free(man);
}

/* --version, and the help says what tau of a floating base's angles is */
static void test_version_and_help(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(tu_cli_run(&out, NULL, "--version"), 0);
    assert_true(strncmp(out, "mbd ", 4) == 0 && strstr(out, "libmbd"));
    free(out);
    assert_int_equal(tu_cli_run(&out, NULL, "id --help"), 0);
    assert_non_null(strstr(out, "E^T n"));
    assert_non_null(strstr(out, "--wrench-point"));
    assert_non_null(strstr(out, "--wrench-axes"));
    assert_non_null(strstr(out, "base.tx base.ty base.tz base.fx base.fy base.fz"));
    free(out);
    /* bad values */
    char in[64];
    FILE *f = tu_cli_temp_file(in);
    fprintf(f, "%s0,0,0,0,0,0\n", good_header);
    fclose(f);
    assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i %s --wrench-point 1,2", in), 2);
    assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i %s --wrench-axes body", in), 2);
    assert_int_equal(tu_cli_run(NULL, NULL, "mass " PENDULUM " -i %s --wrench-axes root", in),
                     2);
    assert_int_equal(tu_cli_run(NULL, NULL, "id " PENDULUM " -i %s --threads 0", in), 2);
    unlink(in);
}

static void test_fuzzed_input(void **state)
{
    (void)state;
    static const char good[] = "t,q.joint1,q.joint2,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n"
                               "# c\n0,0.1,0.2,0.3,0.4,0.5,0.6\n\n0.01,1e-3,-2,3.5,4,5,6\n"
                               "0.02,1,2,3,4,5,6\n";
    static const char junk[] = ",,\n\r#.e-+x \t0";
    size_t len = sizeof good - 1;
    unsigned seed = 7;
    for (int k = 0; k < 60; k++) {
        char text[256], in[64], *err;
        memcpy(text, good, len + 1);
        size_t n = len;
        if (k % 3 == 0)
            n = (size_t)tu_uniform_int(&seed, (int)len);  /* truncated */
        int edits = 1 + tu_uniform_int(&seed, 4);
        for (int e = 0; e < edits && n > 0; e++)
            text[tu_uniform_int(&seed, (int)n)] = junk[tu_uniform_int(&seed, (int)sizeof junk)];
        FILE *f = tu_cli_temp_file(in);
        fwrite(text, 1, n, f);  /* may hold a NUL byte (the junk's terminator) */
        fclose(f);
        int rc = tu_cli_run(NULL, &err, "id " PENDULUM " -i %s", in);
        if (rc != 0 && rc != 1)
            print_error("case %d: exit %d\n%s\n", k, rc, err);
        assert_true(rc == 0 || rc == 1);
        if (rc == 1)
            assert_non_null(strstr(err, in));  /* the message names the file */
        free(err);
        unlink(in);
    }

    /* one line of 300000 characters: a number with a long tail of zeros */
    char in[64], *out;
    FILE *f = tu_cli_temp_file(in);
    fputs(good_header, f);
    fputs("0.5", f);
    for (int i = 0; i < 300000; i++)
        fputc('0', f);
    fputs(",0,0,0,0,0\n", f);
    fclose(f);
    assert_int_equal(tu_cli_run(&out, NULL, "mass " PENDULUM " -i %s", in), 0);
    tu_table t;
    tu_table_parse(out, &t, 0);
    assert_int_equal(t.nrow, 1);
    tu_table_free(&t);
    free(out);
    unlink(in);
}

/* fd's numbers are the API's mbd_forward_dynamics to the last bit; a row at the floating
 * base's gimbal lock is reported with its line and the output is absent. */
static void test_fd_matches_api(void **state)
{
    (void)state;
    mbd_model *m = load("tests/models/panda.urdf", 1);
    mbd_data *d = mbd_data_create(m);
    int nv = mbd_model_nv(m), nrow = 4;
    tu_states s;
    tu_states_random(&s, m, nrow, 71u);
    char in[64];
    write_states(in, m, &s, "tau.", s.qdd);   /* the qdd values serve as joint forces */
    char *out, *err;
    int rc = tu_cli_run(&out, &err, "fd tests/models/panda.urdf --floating-base -i %s", in);
    if (rc)
        print_error("%s\n", err);
    assert_int_equal(rc, 0);
    tu_table t;
    tu_table_parse(out, &t, 0);
    assert_int_equal(t.nrow, nrow);
    double *qdd = tu_alloc(nv);
    for (int r = 0; r < nrow; r++) {
        TU_OK(mbd_forward_dynamics(m, d, s.q + r * nv, s.qd + r * nv, s.qdd + r * nv, NULL, 0,
                                   qdd));
        for (int i = 0; i < nv; i++)
            assert_true(t.v[r * t.ncol + 1 + i] == qdd[i]);
    }
    tu_table_free(&t);
    free(out);
    free(err);
    unlink(in);

    /* gimbal lock in row 2 (line 4 of the file: header, two rows before) */
    FILE *f = tu_cli_temp_file(in);
    for (int i = 0; i < nv; i++)
        fprintf(f, "%sq.%s,qd.%s,tau.%s", i ? "," : "", mbd_model_dof_name(m, i),
                mbd_model_dof_name(m, i), mbd_model_dof_name(m, i));
    fprintf(f, "\n");
    for (int r = 0; r < 3; r++) {
        for (int i = 0; i < nv; i++)
            fprintf(f, "%s%.17g,0,0", i ? "," : "",
                    r == 2 && i == 4 ? 1.5707963267948966 : 0.1);
        fprintf(f, "\n");
    }
    fclose(f);
    char dir[] = "/tmp/test_cli_dir_XXXXXX", path[128];
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/fd.csv", dir);
    rc = tu_cli_run(NULL, &err, "fd tests/models/panda.urdf --floating-base -i %s -o %s", in, path);
    assert_int_equal(rc, 1);
    char key[128];
    snprintf(key, sizeof key, "%s:4: forward dynamics failed", in);
    if (!strstr(err, key))
        print_error("'%s' not in:\n%s\n", key, err);
    assert_non_null(strstr(err, key));
    assert_int_equal(dir_entries(dir), 0);
    rmdir(dir);
    free(err);
    unlink(in);
    free(qdd);
    tu_states_free(&s);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* ---- simulate --------------------------------------------------------------------------- */

/* The API's run on the same inputs as the tool: joint forces (constant, or linear between
 * tu_table rows and held at the ends, written here independently of the tool), and a log that
 * compares each step with the tool's rows. */
typedef struct api_run {
    int nq, nv;
    const double *constant, *tt, *tv;   /* forces: constant, or a table */
    int rows;
    const tu_table *t;                       /* the tool's output */
    int row, mismatches;
} api_run;

static int api_control(void *user, double t, const double *q, const double *qd, double *tau,
                       mbd_load *loads, int *nloads)
{
    (void)q; (void)qd; (void)loads; (void)nloads;
    const api_run *s = user;
    for (int i = 0; i < s->nv; i++) {
        if (s->constant) {
            tau[i] = s->constant[i];
        } else if (s->rows == 0) {
            tau[i] = 0.0;
        } else if (t <= s->tt[0]) {
            tau[i] = s->tv[i];
        } else if (t >= s->tt[s->rows - 1]) {
            tau[i] = s->tv[(s->rows - 1) * s->nv + i];
        } else {
            int j = 0;
            while (s->tt[j + 1] <= t)
                j++;
            double w = (t - s->tt[j]) / (s->tt[j + 1] - s->tt[j]);
            tau[i] = s->tv[j * s->nv + i] + w * (s->tv[(j + 1) * s->nv + i] - s->tv[j * s->nv + i]);
        }
    }
    return 0;
}

static int api_log(void *user, double t, const double *q, const double *qd)
{
    api_run *a = user;
    a->row++;
    if (a->row >= a->t->nrow) {
        a->mismatches++;
        return 1;
    }
    const double *v = a->t->v + a->row * a->t->ncol;
    int bad = v[0] != t;
    for (int i = 0; i < a->nq; i++)
        bad |= v[1 + i] != q[i];
    for (int i = 0; i < a->nv; i++)
        bad |= v[1 + a->nq + i] != qd[i];
    if (bad && a->mismatches == 0)
        print_error("row %d differs from the API (t %.17g vs %.17g)\n", a->row, v[0], t);
    a->mismatches += bad;
    return 0;
}

/* The tool's output out must be, row by row and bit for bit, the API's run. */
static void check_against_api(const mbd_model *m, const char *out, mbd_integrator integ,
                              double dt, double t0, double t_end, const double *q0,
                              const double *qd0, api_run *a)
{
    int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
    tu_table t;
    tu_table_parse(out, &t, 0);
    assert_int_equal(t.ncol, 1 + nq + nv);
    char name[300];
    snprintf(name, sizeof name, "q.%s", mbd_model_q_name(m, 0));
    assert_string_equal(t.name[1], name);
    snprintf(name, sizeof name, "qd.%s", mbd_model_dof_name(m, nv - 1));
    assert_string_equal(t.name[nq + nv], name);
    /* the first row is the initial state */
    assert_true(t.v[0] == t0);
    for (int i = 0; i < nq; i++)
        assert_true(t.v[1 + i] == q0[i]);
    for (int i = 0; i < nv; i++)
        assert_true(t.v[1 + nq + i] == qd0[i]);
    a->nq = nq;
    a->nv = nv;
    a->t = &t;
    a->row = 0;
    a->mismatches = 0;
    mbd_sim_options o = mbd_sim_default_options();
    o.integrator = integ;
    o.dt = dt;
    o.control = api_control;
    o.log = api_log;
    o.user = a;
    mbd_sim *sim = mbd_sim_create(m, &o);
    assert_non_null(sim);
    double *q = tu_alloc(nq), *qd = tu_alloc(nv), time = t0;
    memcpy(q, q0, (size_t)nq * sizeof *q);
    memcpy(qd, qd0, (size_t)nv * sizeof *qd);
    TU_OK(mbd_sim_run(sim, &time, t_end, q, qd));
    assert_int_equal(a->mismatches, 0);
    assert_int_equal(a->row + 1, t.nrow);
    assert_true(t.v[(t.nrow - 1) * t.ncol] == t_end);
    mbd_sim_free(sim);
    free(q);
    free(qd);
    tu_table_free(&t);
}

/* simulate from --q0/--qd0 with constant --tau (each integrator), and from -i with a t
 * column and a --tau table, on the double pendulum and the floating panda. */
static void test_simulate_matches_api(void **state)
{
    (void)state;
    mbd_model *m = load(PENDULUM, 0);
    static const char *const names[] = {"euler", "rk4", "dopri5"};
    static const mbd_integrator integ[] = {MBD_INTEGRATOR_SEMI_IMPLICIT_EULER,
                                           MBD_INTEGRATOR_RK4, MBD_INTEGRATOR_DOPRI5};
    double q0[2] = {0.5, -0.25}, qd0[2] = {0.125, 1.0}, tau[2] = {0.01, -0.02};
    for (int k = 0; k < 3; k++) {
        char *out, *err;
        int rc = tu_cli_run(&out, &err, "simulate " PENDULUM " --q0 0.5,-0.25 --qd0=0.125,1 "
                          "--tau 0.01,-0.02 --t-end 0.25 --dt 0.01 --integrator %s", names[k]);
        if (rc)
            print_error("%s\n", err);
        assert_int_equal(rc, 0);
        api_run a = {0};
        a.constant = tau;
        check_against_api(m, out, integ[k], 0.01, 0.0, 0.25, q0, qd0, &a);
        free(out);
        free(err);
    }
    /* no --tau, no --qd0: free swing from rest */
    char *out;
    assert_int_equal(tu_cli_run(&out, NULL, "simulate " PENDULUM " --q0 0.5,-0.25 --t-end 0.1"),
                     0);
    api_run a0 = {0};
    double zero[2] = {0.0, 0.0};
    check_against_api(m, out, MBD_INTEGRATOR_RK4, 1e-3, 0.0, 0.1, q0, zero, &a0);
    free(out);
    mbd_model_free(m);

    /* floating panda: initial state file (scrambled columns, t0 = 0.5), forces table */
    m = load("tests/models/panda.urdf", 1);
    int nv = mbd_model_nv(m);
    tu_states s;
    tu_states_random(&s, m, 1, 81u);
    char in[64], tf[64];
    FILE *f = tu_cli_temp_file(in);
    fprintf(f, "# initial state\nnote");
    for (int i = nv - 1; i >= 0; i--)
        fprintf(f, ",qd.%s,q.%s", mbd_model_dof_name(m, i), mbd_model_dof_name(m, i));
    fprintf(f, ",t\nx");
    for (int i = nv - 1; i >= 0; i--)
        fprintf(f, ",%.17g,%.17g", s.qd[i], s.q[tu_cli_q_of_dof(m, i)]);
    fprintf(f, ",0.5\n");
    fclose(f);
    double tt[3] = {0.45, 0.52, 0.6}, *tv = tu_alloc(3 * nv);
    unsigned seed = 5u;
    tu_uniform_vec(&seed, tv, 3 * nv, -3.0, 3.0);
    f = tu_cli_temp_file(tf);
    fprintf(f, "t");
    for (int i = 0; i < nv; i++)
        fprintf(f, ",tau.%s", mbd_model_dof_name(m, i));
    fprintf(f, "\n");
    for (int r = 0; r < 3; r++) {
        fprintf(f, "%.17g", tt[r]);
        for (int i = 0; i < nv; i++)
            fprintf(f, ",%.17g", tv[r * nv + i]);
        fprintf(f, "\n");
    }
    fclose(f);
    char *err;
    int rc = tu_cli_run(&out, &err, "simulate tests/models/panda.urdf --floating-base -i %s "
                      "--tau %s --t-end 0.65 --dt 0.002", in, tf);
    if (rc)
        print_error("%s\n", err);
    assert_int_equal(rc, 0);
    double *q = tu_alloc(nv);
    for (int i = 0; i < nv; i++)
        q[tu_cli_q_of_dof(m, i)] = s.q[tu_cli_q_of_dof(m, i)];
    api_run a = {0};
    a.tt = tt;
    a.tv = tv;
    a.rows = 3;
    check_against_api(m, out, MBD_INTEGRATOR_RK4, 0.002, 0.5, 0.65, q, s.qd, &a);
    free(out);
    free(err);
    free(q);
    free(tv);
    unlink(in);
    unlink(tf);
    tu_states_free(&s);
    mbd_model_free(m);
}

/* simulate's usage errors (exit 2), input errors (exit 1, with the file and line where
 * there is one) and a failure halfway (gimbal lock of the floating base): output absent. */
static void test_simulate_errors(void **state)
{
    (void)state;
    static const char *const usage[] = {
        "simulate " PENDULUM " --t-end 1",
        "simulate " PENDULUM " --q0 0,0",
        "simulate " PENDULUM " --q0 0,0 -i x.csv --t-end 1",
        "simulate " PENDULUM " --qd0 0,0 -i x.csv --t-end 1",
        "simulate " PENDULUM " --q0 0,0 --t-end 1 --integrator rk45",
        "simulate " PENDULUM " --q0 0,0 --t-end 1 --dt 0",
        "simulate " PENDULUM " --q0 0,0 --t-end 1 --dt -1",
        "simulate " PENDULUM " --q0 0,0 --t-end abc",
        "simulate " PENDULUM " --q0 0,0 --t-end 1 --rtol 0 --atol 0",
        "simulate " PENDULUM " --q0 0,0 --t-end 1 --bogus",
        "simulate " PENDULUM " --q0",
    };
    for (size_t k = 0; k < sizeof usage / sizeof usage[0]; k++) {
        char *err;
        int rc = tu_cli_run(NULL, &err, "%s", usage[k]);
        if (rc != 2)
            print_error("'%s': exit %d\n%s\n", usage[k], rc, err);
        assert_int_equal(rc, 2);
        assert_non_null(strstr(err, "mbd simulate: "));
        free(err);
    }
    char ini[64], tf[64];
    FILE *f = tu_cli_temp_file(ini);
    fprintf(f, "q.joint1,q.joint2,qd.joint1\n0,0,0\n");   /* qd.joint2 missing */
    fclose(f);
    f = tu_cli_temp_file(tf);
    fprintf(f, "t,tau.joint1,tau.joint2\n0,0,0\n0.5,1,1\n0.5,2,2\n");   /* t not increasing */
    fclose(f);
    char two[64];
    f = tu_cli_temp_file(two);
    fprintf(f, "q.joint1,q.joint2\n0,0\n1,1\n");
    fclose(f);
    char notau[64];
    f = tu_cli_temp_file(notau);
    fprintf(f, "t,tau.joint1\n0,0\n");
    fclose(f);
    struct { const char *args; const char *msg; } input[] = {
        {"--q0 1 --t-end 1", "--q0 needs 2"},
        {"--q0 1,2,3 --t-end 1", "--q0 needs 2"},
        {"--q0 1,x --t-end 1", "--q0 needs 2"},
        {"--q0 0,0 --qd0 1 --t-end 1", "--qd0 needs 2"},
        {"--q0 0,0 --t-end 1 --tau 1,2,3", "--tau needs 2"},
        {"--q0 0,0 --t-end 1 --tau /nonexistent/tau.csv", "cannot open"},
        {"--q0 0,0 --t-end -1", "before the initial time"},
        {"-i /nonexistent/x.csv --t-end 1", "cannot open"},
    };
    for (size_t k = 0; k < sizeof input / sizeof input[0]; k++) {
        char *err;
        int rc = tu_cli_run(NULL, &err, "simulate " PENDULUM " %s", input[k].args);
        if (rc != 1 || !strstr(err, input[k].msg))
            print_error("'%s': exit %d\n%s\n", input[k].args, rc, err);
        assert_int_equal(rc, 1);
        assert_non_null(strstr(err, input[k].msg));
        free(err);
    }
    struct { const char *fmt; const char *file; const char *msg; } lines[] = {
        {"-i %s --t-end 1", ini, ":1: missing column 'qd.joint2'"},
        {"-i %s --t-end 1", two, ":3: a second data row"},
        {"--q0 0,0 --tau %s --t-end 1", tf, ":4: t = 0.5 is not after"},
        {"--q0 0,0 --tau %s --t-end 1", notau, ":1: missing column 'tau.joint2'"},
    };
    for (size_t k = 0; k < sizeof lines / sizeof lines[0]; k++) {
        char args[256], key[256], *err;
        snprintf(args, sizeof args, lines[k].fmt, lines[k].file);
        snprintf(key, sizeof key, "%s%s", lines[k].file, lines[k].msg);
        int rc = tu_cli_run(NULL, &err, "simulate " PENDULUM " %s", args);
        if (rc != 1 || !strstr(err, key))
            print_error("'%s': exit %d, wanted '%s' in\n%s\n", args, rc, key, err);
        assert_int_equal(rc, 1);
        assert_non_null(strstr(err, key));
        free(err);
    }
    unlink(ini);
    unlink(tf);
    unlink(two);
    unlink(notau);

    /* the floating base starts in gimbal lock (psi = pi/2): forward dynamics fails in the
       first step, after the header and the first row went to the temporary file, and the
       run leaves no file */
    char dir[] = "/tmp/test_cli_dir_XXXXXX", path[128];
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/sim.csv", dir);
    char *err;
    int rc = tu_cli_run(NULL, &err, "simulate " PENDULUM " --floating-base --q0 0,0,0,0,1.5707963267948966,0,0,0 "
                      "--t-end 0.2 -o %s", path);
    assert_int_equal(rc, 1);
    assert_non_null(strstr(err, "the simulation failed at t = "));
    assert_int_equal(dir_entries(dir), 0);
    free(err);
    rc = tu_cli_run(NULL, &err, "simulate " PENDULUM " --q0 0,0 --t-end 0.01 -o %s", path);
    assert_int_equal(rc, 0);
    assert_int_equal(dir_entries(dir), 1);
    char *text = tu_read_file(path, NULL);
    tu_table t;
    tu_table_parse(text, &t, 0);
    assert_int_equal(t.nrow, 11);
    assert_string_equal(t.first[10], "0.01");
    tu_table_free(&t);
    free(text);
    free(err);
    unlink(path);
    rmdir(dir);
}

int main(void)
{
    const char *b = getenv("MBD_BUILD");
    snprintf(tu_cli_tool, sizeof tu_cli_tool, "%s/mbd", b && *b ? b : "build");
    if (access(tu_cli_tool, X_OK) != 0) {
        fprintf(stderr, "test_cli: %s is not built (set MBD_BUILD to the build folder)\n",
                tu_cli_tool);
        return 1;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_help),
        cmocka_unit_test(test_usage_errors),
        cmocka_unit_test(test_info_all_models),
        cmocka_unit_test(test_info_pendulum_by_hand),
        cmocka_unit_test(test_info_options),
        cmocka_unit_test(test_id_pendulum_matches_api),
        cmocka_unit_test(test_id_floating_matches_api),
        cmocka_unit_test(test_id_base_wrench_momentum),
        cmocka_unit_test(test_id_wrench_options),
        cmocka_unit_test(test_id_pendulum_statics_by_hand),
        cmocka_unit_test(test_mass_matches_api),
        cmocka_unit_test(test_fd_inverts_id),
        cmocka_unit_test(test_fd_matches_api),
        cmocka_unit_test(test_simulate_matches_api),
        cmocka_unit_test(test_simulate_errors),
        cmocka_unit_test(test_precision_and_stdin),
        cmocka_unit_test(test_bad_rows_report_line),
        cmocka_unit_test(test_missing_column),
        cmocka_unit_test(test_missing_files),
        cmocka_unit_test(test_output_complete_or_absent),
        cmocka_unit_test(test_fuzzed_input),
        cmocka_unit_test(test_output_symlink),
        cmocka_unit_test(test_output_devices),
        cmocka_unit_test(test_output_file_size_limit),
        cmocka_unit_test(test_bom_and_quotes),
        cmocka_unit_test(test_unmatched_columns),
        cmocka_unit_test(test_skipped_column_runs),
        cmocka_unit_test(test_version_and_help),
        cmocka_unit_test(test_man_page_covers_help),
        cmocka_unit_test(test_long_chain),
        cmocka_unit_test(test_threads_keep_order),
        cmocka_unit_test(test_chunks_and_line_numbers),
    };
    int fails = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return fails;
}
