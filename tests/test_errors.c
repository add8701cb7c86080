/*
 * test_errors.c - the documented error paths of mbd.h: NULL pointers, bad indices and
 * flags, invalid inertia, NaN/Inf inputs, calls out of order, warnings and strict mode,
 * out of memory, and a floating joint at gimbal lock.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mbd.h"

#define PI 3.14159265358979323846
#define BUF 256

/* ---- fixtures ------------------------------------------------------------------------------ */

/* a floating base with a revolute arm: nq = nv = 7, two bodies */
static mbd_model *build_model(int finalize)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    mbd_body_def d = mbd_body_default();
    d.name = "base";
    d.joint = MBD_JOINT_FLOATING;
    d.mass = 2.0;
    d.com[2] = 0.1;
    d.inertia[0] = 0.1, d.inertia[4] = 0.2, d.inertia[8] = 0.25;
    assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_OK);
    d = mbd_body_default();
    d.name = "arm";
    d.parent = 0;
    d.joint = MBD_JOINT_REVOLUTE;
    d.axis[0] = 0.0, d.axis[1] = 1.0, d.axis[2] = 0.0;
    d.pos[0] = 0.3;
    d.mass = 0.5;
    d.com[0] = 0.2;
    d.inertia[0] = 0.01, d.inertia[4] = 0.01, d.inertia[8] = 0.01;
    assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_OK);
    if (finalize)
        assert_int_equal(mbd_model_finalize(m), MBD_OK);
    return m;
}

/* a valid one-DOF body to start error cases from */
static mbd_body_def good_def(const char *name, int parent)
{
    mbd_body_def d = mbd_body_default();
    d.name = name;
    d.parent = parent;
    d.joint = MBD_JOINT_REVOLUTE;
    d.axis[0] = 1.0, d.axis[1] = 0.0, d.axis[2] = 0.0;
    d.mass = 1.0;
    d.inertia[0] = 0.1, d.inertia[4] = 0.1, d.inertia[8] = 0.1;
    return d;
}

static int message_names(const char *name)
{
    const char *msg = mbd_last_message();
    return msg != NULL && strstr(msg, name) != NULL;
}

/* valid state vectors for build_model, big enough for every output */
typedef struct state {
    double q[BUF], qd[BUF], qdd[BUF], out[BUF * 4];
    mbd_load load;
} io_state;

static void init_state(io_state *s)
{
    memset(s, 0, sizeof *s);
    for (int i = 0; i < 7; i++) {
        s->q[i] = 0.1 * (i + 1);
        s->qd[i] = -0.2 * i;
        s->qdd[i] = 0.3;
    }
    s->load.body = 1;
    s->load.point_axes = MBD_AXES_BODY;
    s->load.vector_axes = MBD_AXES_WORLD;
    s->load.force[2] = 1.0;
    s->load.torque[0] = 0.5;
}

/* every call that takes a model and a workspace, with all inputs valid; each must return
 * `expect`. Result queries are called after the algorithms, so they are legal. */
static void all_calls_return(const mbd_model *m, mbd_data *d, io_state *s, int expect)
{
    double pt[3] = {0.1, 0.2, 0.3}, w[6], R[9], p[3];
    struct {
        const char *name;
        int status;
    } r[16];
    int n = 0;
#define CALL(expr) (r[n].name = #expr, r[n].status = (expr), n++)
    CALL(mbd_kinematics(m, d, s->q, s->qd, s->qdd));
    CALL(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, &s->load, 1, s->out));
    CALL(mbd_bias_forces(m, d, s->q, s->qd, s->out));
    CALL(mbd_mass_matrix(m, d, s->q, s->out));
    CALL(mbd_energy(m, d, s->q, s->qd, &w[0], &w[1]));
    CALL(mbd_center_of_mass(m, d, s->q, p, &w[0]));
    CALL(mbd_momentum(m, d, s->q, s->qd, pt, w));
    CALL(mbd_kinematics(m, d, s->q, s->qd, s->qdd));
    CALL(mbd_body_pose(m, d, 1, R, p));
    CALL(mbd_body_velocity(m, d, 1, MBD_AXES_WORLD, w));
    CALL(mbd_body_acceleration(m, d, 1, MBD_AXES_BODY, w));
    CALL(mbd_point_position(m, d, 1, pt, p));
    CALL(mbd_point_velocity(m, d, 1, pt, MBD_AXES_WORLD, p));
    CALL(mbd_point_acceleration(m, d, 1, pt, MBD_AXES_WORLD, p));
    CALL(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, NULL, 0, s->out));
    CALL(mbd_joint_wrench(m, d, 1, MBD_AXES_WORLD, pt, w));
#undef CALL
    int bad = 0;
    for (int i = 0; i < n; i++)
        if (r[i].status != expect) {
            print_error("%s returned %s, expected %s\n", r[i].name,
                        mbd_status_name(r[i].status), mbd_status_name(expect));
            bad = 1;
        }
    if (bad)
        fail();
    int st = mbd_base_wrench(m, d, pt, w);
    if (st != expect) {
        print_error("mbd_base_wrench returned %s, expected %s\n", mbd_status_name(st),
                    mbd_status_name(expect));
        fail();
    }
}

static void expect_status(int got, int want, const char *what)
{
    if (got != want) {
        print_error("%s: returned %s (%d), expected %s\n", what, mbd_status_name(got), got,
                    mbd_status_name(want));
        fail();
    }
}

/* ---- status names and messages --------------------------------------------------------- */

static void test_status_name_names_every_code(void **state)
{
    (void)state;
    assert_string_equal(mbd_status_name(MBD_OK), "MBD_OK");
    assert_string_equal(mbd_status_name(MBD_WARNING), "MBD_WARNING");
    assert_string_equal(mbd_status_name(MBD_ERR_NULL), "MBD_ERR_NULL");
    assert_string_equal(mbd_status_name(MBD_ERR_ARGUMENT), "MBD_ERR_ARGUMENT");
    assert_string_equal(mbd_status_name(MBD_ERR_INERTIA), "MBD_ERR_INERTIA");
    assert_string_equal(mbd_status_name(MBD_ERR_NONFINITE), "MBD_ERR_NONFINITE");
    assert_string_equal(mbd_status_name(MBD_ERR_NOMEM), "MBD_ERR_NOMEM");
    assert_string_equal(mbd_status_name(MBD_ERR_SINGULAR), "MBD_ERR_SINGULAR");
    assert_string_equal(mbd_status_name(MBD_ERR_MISUSE), "MBD_ERR_MISUSE");
    assert_string_equal(mbd_status_name(MBD_ERR_PARSE), "MBD_ERR_PARSE");
    assert_string_equal(mbd_status_name(MBD_ERR_IO), "MBD_ERR_IO");
}

static void test_status_name_of_unknown_code_is_a_string(void **state)
{
    (void)state;
    const int codes[] = {2, 100, -10, -1000, 1 << 30};
    for (int i = 0; i < 5; i++) {
        const char *s = mbd_status_name(codes[i]);
        assert_non_null(s);
        assert_true(strlen(s) > 0);
    }
}

static void test_last_message_is_never_null(void **state)
{
    (void)state;
    assert_non_null(mbd_last_message());
    mbd_model *m = mbd_model_create();
    assert_int_equal(mbd_model_add_body(m, NULL, NULL), MBD_ERR_NULL);
    assert_non_null(mbd_last_message());
    assert_true(strlen(mbd_last_message()) > 0);
    mbd_model_free(m);
}

/* ---- NULL pointers ------------------------------------------------------------------------- */

static void test_free_functions_accept_null(void **state)
{
    (void)state;
    mbd_model_free(NULL);
    mbd_data_free(NULL);
}

static void test_rotation_helpers_reject_null(void **state)
{
    (void)state;
    double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, tb[3] = {0, 0, 0}, w[3] = {0, 0, 0}, r[3];
    expect_status(mbd_tait_bryan_from_rotation(NULL, R), MBD_ERR_NULL, "from_rotation tb");
    expect_status(mbd_tait_bryan_from_rotation(tb, NULL), MBD_ERR_NULL, "from_rotation R");
    expect_status(mbd_tait_bryan_rates(NULL, tb, w), MBD_ERR_NULL, "rates rates");
    expect_status(mbd_tait_bryan_rates(r, NULL, w), MBD_ERR_NULL, "rates tb");
    expect_status(mbd_tait_bryan_rates(r, tb, NULL), MBD_ERR_NULL, "rates omega");
}

static void test_rotation_helpers_reject_nonfinite(void **state)
{
    (void)state;
    double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, tb[3] = {0, 0, 0}, w[3] = {0, 0, 0}, r[3];
    R[4] = NAN;
    expect_status(mbd_tait_bryan_from_rotation(tb, R), MBD_ERR_NONFINITE, "from_rotation NaN");
    R[4] = INFINITY;
    expect_status(mbd_tait_bryan_from_rotation(tb, R), MBD_ERR_NONFINITE, "from_rotation Inf");
    w[1] = NAN;
    expect_status(mbd_tait_bryan_rates(r, tb, w), MBD_ERR_NONFINITE, "rates omega NaN");
    w[1] = 0.0;
    tb[0] = -INFINITY;
    expect_status(mbd_tait_bryan_rates(r, tb, w), MBD_ERR_NONFINITE, "rates tb Inf");
}

static void test_builder_rejects_null(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def d = good_def("b", MBD_WORLD);
    double g[3] = {0, 0, -9.81};
    int id = 12345;
    expect_status(mbd_model_set_gravity(NULL, g), MBD_ERR_NULL, "set_gravity model");
    expect_status(mbd_model_set_gravity(m, NULL), MBD_ERR_NULL, "set_gravity gravity");
    expect_status(mbd_model_set_strict(NULL, 1), MBD_ERR_NULL, "set_strict");
    expect_status(mbd_model_add_body(NULL, &d, &id), MBD_ERR_NULL, "add_body model");
    expect_status(mbd_model_add_body(m, NULL, &id), MBD_ERR_NULL, "add_body def");
    expect_status(mbd_model_finalize(NULL), MBD_ERR_NULL, "finalize");
    assert_int_equal(mbd_model_body_count(m), 0);
    /* id is optional */
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_OK, "add_body id NULL");
    assert_int_equal(mbd_model_body_count(m), 1);
    mbd_model_free(m);
}

static void test_model_queries_tolerate_null(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    double g[3] = {1, 2, 3};
    mbd_body_def d;
    assert_true(mbd_model_body_count(NULL) <= 0);
    assert_true(mbd_model_nq(NULL) <= 0);
    assert_true(mbd_model_nv(NULL) <= 0);
    assert_true(mbd_model_warning_count(NULL) <= 0);
    (void)mbd_model_total_mass(NULL);
    (void)mbd_model_warnings(NULL);
    mbd_model_gravity(NULL, g);
    mbd_model_gravity(m, NULL);
    assert_int_equal(mbd_model_find_body(NULL, "base"), -1);
    assert_int_equal(mbd_model_find_body(m, NULL), -1);
    assert_null(mbd_body_name(NULL, 0));
    /* the header says -1, which is also MBD_WORLD; only "not a body" is checked */
    assert_true(mbd_body_parent(NULL, 0) < 0);
    assert_int_equal(mbd_body_dof_address(NULL, 0), -1);
    assert_int_equal(mbd_body_dof_count(NULL, 0), -1);
    assert_int_equal(mbd_body_q_address(NULL, 0), -1);
    assert_null(mbd_model_dof_name(NULL, 0));
    expect_status(mbd_body_def_get(NULL, 0, &d), MBD_ERR_NULL, "def_get model");
    expect_status(mbd_body_def_get(m, 0, NULL), MBD_ERR_NULL, "def_get def");
    mbd_model_free(m);
}

static void test_data_create_rejects_null_and_unfinalised_model(void **state)
{
    (void)state;
    assert_null(mbd_data_create(NULL));
    mbd_model *m = build_model(0);
    assert_null(mbd_data_create(m));
    assert_true(strlen(mbd_last_message()) > 0);
    mbd_model_free(m);
}

static void test_algorithms_reject_null_model_or_data(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    init_state(s);
    all_calls_return(m, d, s, MBD_OK); /* sanity: the fixture is valid */
    all_calls_return(NULL, d, s, MBD_ERR_NULL);
    all_calls_return(m, NULL, s, MBD_ERR_NULL);
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_algorithms_reject_null_required_arrays(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    init_state(s);
    double *q = s->q, *qd = s->qd, *qdd = s->qdd, *o = s->out, pt[3] = {0, 0, 0}, w[6];
    const int E = MBD_ERR_NULL;
    /* q is always required */
    expect_status(mbd_kinematics(m, d, NULL, qd, qdd), E, "kinematics q");
    expect_status(mbd_inverse_dynamics(m, d, NULL, qd, qdd, NULL, 0, o), E, "rnea q");
    expect_status(mbd_bias_forces(m, d, NULL, qd, o), E, "bias q");
    expect_status(mbd_mass_matrix(m, d, NULL, o), E, "crba q");
    expect_status(mbd_energy(m, d, NULL, qd, &w[0], &w[1]), E, "energy q");
    expect_status(mbd_center_of_mass(m, d, NULL, w, &w[3]), E, "com q");
    expect_status(mbd_momentum(m, d, NULL, qd, NULL, w), E, "momentum q");
    /* outputs */
    expect_status(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, NULL), E, "rnea tau");
    expect_status(mbd_bias_forces(m, d, q, qd, NULL), E, "bias h");
    expect_status(mbd_mass_matrix(m, d, q, NULL), E, "crba M");
    expect_status(mbd_center_of_mass(m, d, q, NULL, &w[3]), E, "com com");
    expect_status(mbd_momentum(m, d, q, qd, NULL, NULL), E, "momentum out");
    /* loads NULL with a count */
    expect_status(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 1, o), E, "rnea loads");
    /* result queries */
    assert_int_equal(mbd_kinematics(m, d, q, qd, qdd), MBD_OK);
    expect_status(mbd_body_velocity(m, d, 1, MBD_AXES_WORLD, NULL), E, "velocity out");
    expect_status(mbd_body_acceleration(m, d, 1, MBD_AXES_WORLD, NULL), E, "accel out");
    expect_status(mbd_point_position(m, d, 1, NULL, w), E, "point_position point");
    expect_status(mbd_point_position(m, d, 1, pt, NULL), E, "point_position out");
    expect_status(mbd_point_velocity(m, d, 1, NULL, MBD_AXES_WORLD, w), E, "point_vel point");
    expect_status(mbd_point_velocity(m, d, 1, pt, MBD_AXES_WORLD, NULL), E, "point_vel out");
    expect_status(mbd_point_acceleration(m, d, 1, NULL, MBD_AXES_WORLD, w), E, "point_acc pt");
    expect_status(mbd_point_acceleration(m, d, 1, pt, MBD_AXES_WORLD, NULL), E, "point_acc o");
    assert_int_equal(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, o), MBD_OK);
    expect_status(mbd_joint_wrench(m, d, 1, MBD_AXES_WORLD, NULL, NULL), E, "joint_wrench");
    expect_status(mbd_base_wrench(m, d, NULL, NULL), E, "base_wrench");
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_algorithms_accept_documented_optional_nulls(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    init_state(s);
    double *q = s->q, *o = s->out, w[6], R[9], p[3];
    expect_status(mbd_kinematics(m, d, q, NULL, NULL), MBD_OK, "kinematics qd qdd");
    expect_status(mbd_inverse_dynamics(m, d, q, NULL, NULL, NULL, 0, o), MBD_OK, "rnea");
    expect_status(mbd_bias_forces(m, d, q, NULL, o), MBD_OK, "bias qd");
    expect_status(mbd_energy(m, d, q, s->qd, NULL, NULL), MBD_OK, "energy outputs");
    expect_status(mbd_center_of_mass(m, d, q, w, NULL), MBD_OK, "com mass");
    expect_status(mbd_momentum(m, d, q, s->qd, NULL, w), MBD_OK, "momentum point");
    expect_status(mbd_body_pose(m, d, 1, NULL, p), MBD_OK, "pose R");
    expect_status(mbd_body_pose(m, d, 1, R, NULL), MBD_OK, "pose p");
    /* the other algorithms reuse the wrench storage: run RNEA again first */
    expect_status(mbd_inverse_dynamics(m, d, q, NULL, NULL, NULL, 0, o), MBD_OK, "rnea again");
    expect_status(mbd_joint_wrench(m, d, 1, MBD_AXES_BODY, NULL, w), MBD_OK, "wrench point");
    expect_status(mbd_base_wrench(m, d, NULL, w), MBD_OK, "base wrench point");
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_result_queries_reject_null_model_or_data(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    double R[9], p[3];
    expect_status(mbd_body_pose(NULL, d, 0, R, p), MBD_ERR_NULL, "pose model");
    expect_status(mbd_body_pose(m, NULL, 0, R, p), MBD_ERR_NULL, "pose data");
    mbd_data_free(d);
    mbd_model_free(m);
}

/* ---- builder: bad arguments ------------------------------------------------------------------ */

static void test_bad_parent_index_is_rejected(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def d = good_def("orphan", 0); /* parent >= own id (0) */
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_ARGUMENT, "parent 0 for body 0");
    assert_true(message_names("orphan"));
    d.parent = -2;
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_ARGUMENT, "parent -2");
    d.parent = MBD_WORLD;
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_OK, "valid root");
    d.parent = 1; /* its own id */
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_ARGUMENT, "parent = own id");
    d.parent = 7;
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_ARGUMENT, "parent beyond");
    d.parent = -100;
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_ARGUMENT, "parent -100");
    assert_int_equal(mbd_model_body_count(m), 1);
    mbd_model_free(m);
}

static void test_zero_axis_is_rejected_for_every_axis_joint(void **state)
{
    (void)state;
    const mbd_joint_type types[] = {MBD_JOINT_REVOLUTE, MBD_JOINT_PRISMATIC,
                                    MBD_JOINT_HELICAL};
    for (int i = 0; i < 3; i++) {
        mbd_model *m = mbd_model_create();
        mbd_body_def d = good_def("axisless", MBD_WORLD);
        d.joint = types[i];
        d.pitch = 0.01;
        d.axis[0] = d.axis[1] = d.axis[2] = 0.0;
        expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_ARGUMENT, "zero axis");
        assert_true(message_names("axisless"));
        assert_int_equal(mbd_model_body_count(m), 0);
        mbd_model_free(m);
    }
}

static void test_unknown_joint_type_is_rejected(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def d = good_def("weird", MBD_WORLD);
    d.joint = (mbd_joint_type)42;
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_ARGUMENT, "joint 42");
    assert_true(message_names("weird"));
    d.joint = (mbd_joint_type)-1;
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_ARGUMENT, "joint -1");
    assert_int_equal(mbd_model_body_count(m), 0);
    mbd_model_free(m);
}

static void test_negative_mass_is_rejected(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def d = good_def("antimatter", MBD_WORLD);
    d.mass = -1.0;
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_INERTIA, "negative mass");
    assert_true(message_names("antimatter"));
    assert_int_equal(mbd_model_body_count(m), 0);
    mbd_model_free(m);
}

static void test_non_symmetric_inertia_is_rejected(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def d = good_def("skewed", MBD_WORLD);
    d.inertia[1] = 0.01; /* I_xy != I_yx */
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_INERTIA, "non-symmetric");
    assert_true(message_names("skewed"));
    d.inertia[1] = 0.0;
    d.inertia[5] = -0.02;
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_INERTIA, "non-symmetric yz");
    assert_int_equal(mbd_model_body_count(m), 0);
    mbd_model_free(m);
}

static void test_indefinite_inertia_is_rejected(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    /* strict mode (non-strict repairs them with a warning: test_inertia_repair.c) */
    assert_int_equal(mbd_model_set_strict(m, 1), MBD_OK);
    /* positive diagonal, eigenvalues 3, -1, 1 */
    mbd_body_def d = good_def("indefinite", MBD_WORLD);
    double I[9] = {1, 2, 0, 2, 1, 0, 0, 0, 1};
    memcpy(d.inertia, I, sizeof I);
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_INERTIA, "eigenvalue -1");
    assert_true(message_names("indefinite"));
    double J[9] = {1, 0, 0, 0, 1, 0, 0, 0, -0.5};
    memcpy(d.inertia, J, sizeof J);
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_INERTIA, "negative diagonal");
    assert_int_equal(mbd_model_body_count(m), 0);
    mbd_model_free(m);
}

/* each double of the definition, NaN, +Inf and -Inf in turn */
static void test_nonfinite_body_fields_are_rejected(void **state)
{
    (void)state;
    const double bad[3] = {NAN, INFINITY, -INFINITY};
    for (int b = 0; b < 3; b++)
        for (int field = 0; field < 26; field++) {
            mbd_model *m = mbd_model_create();
            mbd_body_def d = good_def("nonfinite_body", MBD_WORLD);
            d.joint = MBD_JOINT_HELICAL; /* so that the pitch is used */
            d.pitch = 0.01;
            double *slot;
            if (field < 3)
                slot = &d.axis[field];
            else if (field < 6)
                slot = &d.pos[field - 3];
            else if (field < 9)
                slot = &d.tait_bryan[field - 6];
            else if (field < 12)
                slot = &d.com[field - 9];
            else if (field < 21)
                slot = &d.inertia[field - 12];
            else if (field == 21)
                slot = &d.mass;
            else if (field == 22)
                slot = &d.pitch;
            else if (field == 23) {
                /* the same inertia entry on both sides keeps it symmetric */
                d.inertia[1] = d.inertia[3] = bad[b];
                slot = &d.inertia[1];
            } else if (field == 24) {
                d.joint = MBD_JOINT_FLOATING;
                slot = &d.com[0];
            } else {
                d.joint = MBD_JOINT_SPHERICAL;
                slot = &d.tait_bryan[1];
            }
            *slot = bad[b];
            int st = mbd_model_add_body(m, &d, NULL);
            if (st != MBD_ERR_NONFINITE) {
                print_error("field %d = %g: returned %s\n", field, bad[b], mbd_status_name(st));
                fail();
            }
            assert_true(message_names("nonfinite_body"));
            assert_int_equal(mbd_model_body_count(m), 0);
            mbd_model_free(m);
        }
}

static void test_set_gravity_rejects_nonfinite(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    double g[3] = {0, NAN, -9.81}, back[3];
    expect_status(mbd_model_set_gravity(m, g), MBD_ERR_NONFINITE, "gravity NaN");
    g[1] = INFINITY;
    expect_status(mbd_model_set_gravity(m, g), MBD_ERR_NONFINITE, "gravity Inf");
    /* unchanged: still the default */
    mbd_model_gravity(m, back);
    assert_true(back[0] == 0.0 && back[1] == 0.0 && back[2] == -9.81);
    mbd_model_free(m);
}

/* a failed add changes nothing: the next body still gets id 0 and no warning is left */
static void test_failed_add_body_leaves_model_unchanged(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def d = good_def("first", MBD_WORLD);
    d.mass = -3.0;
    int id = 77;
    assert_true(mbd_model_add_body(m, &d, &id) < 0);
    assert_int_equal(mbd_model_body_count(m), 0);
    assert_int_equal(mbd_model_nv(m), 0);
    assert_int_equal(mbd_model_warning_count(m), 0);
    assert_int_equal(mbd_model_find_body(m, "first"), -1);
    d.mass = 1.0;
    assert_int_equal(mbd_model_add_body(m, &d, &id), MBD_OK);
    assert_int_equal(id, 0);
    assert_int_equal(mbd_model_body_count(m), 1);
    mbd_model_free(m);
}

/* ---- calls out of order ------------------------------------------------------------------------ */

static void test_add_body_and_set_gravity_after_finalize_are_misuse(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_body_def d = good_def("late", 0);
    double g[3] = {0, 0, -1.62};
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_MISUSE, "add after finalize");
    expect_status(mbd_model_set_gravity(m, g), MBD_ERR_MISUSE, "gravity after finalize");
    assert_int_equal(mbd_model_body_count(m), 2);
    mbd_model_gravity(m, g);
    assert_true(g[2] == -9.81);
    mbd_model_free(m);
}

static void test_algorithms_on_unfinalised_model_are_misuse(void **state)
{
    (void)state;
    mbd_model *done = build_model(1), *open = build_model(0);
    mbd_data *d = mbd_data_create(done);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    init_state(s);
    all_calls_return(open, d, s, MBD_ERR_MISUSE);
    free(s);
    mbd_data_free(d);
    mbd_model_free(done);
    mbd_model_free(open);
}

/* two identical, finalised models: the workspace belongs to one only */
static void test_data_of_another_model_is_misuse(void **state)
{
    (void)state;
    mbd_model *a = build_model(1), *b = build_model(1);
    mbd_data *da = mbd_data_create(a), *db = mbd_data_create(b);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    init_state(s);
    all_calls_return(a, da, s, MBD_OK);
    all_calls_return(b, db, s, MBD_OK);
    all_calls_return(b, da, s, MBD_ERR_MISUSE);
    all_calls_return(a, db, s, MBD_ERR_MISUSE);
    assert_true(strlen(mbd_last_message()) > 0);
    free(s);
    mbd_data_free(da);
    mbd_data_free(db);
    mbd_model_free(a);
    mbd_model_free(b);
}

/* results are documented as valid only after the algorithm that makes them */
static void test_results_before_the_algorithm_that_makes_them_are_misuse(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    init_state(s);
    double R[9], p[3], w[6], pt[3] = {0, 0, 0};
    /* a fresh workspace holds no pose */
    expect_status(mbd_body_pose(m, d, 1, R, p), MBD_ERR_MISUSE, "pose on fresh data");
    expect_status(mbd_point_position(m, d, 1, pt, p), MBD_ERR_MISUSE, "point on fresh data");
    /* the mass matrix sets poses but not velocities or wrenches */
    assert_int_equal(mbd_mass_matrix(m, d, s->q, s->out), MBD_OK);
    expect_status(mbd_body_pose(m, d, 1, R, p), MBD_OK, "pose after CRBA");
    expect_status(mbd_body_velocity(m, d, 1, MBD_AXES_WORLD, w), MBD_ERR_MISUSE,
                  "velocity without kinematics");
    expect_status(mbd_joint_wrench(m, d, 1, MBD_AXES_WORLD, NULL, w), MBD_ERR_MISUSE,
                  "wrench without inverse dynamics");
    expect_status(mbd_base_wrench(m, d, NULL, w), MBD_ERR_MISUSE,
                  "base wrench without inverse dynamics");
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_dof_name_is_null_before_finalize(void **state)
{
    (void)state;
    mbd_model *m = build_model(0);
    assert_null(mbd_model_dof_name(m, 0));
    assert_int_equal(mbd_model_finalize(m), MBD_OK);
    assert_non_null(mbd_model_dof_name(m, 0));
    mbd_model_free(m);
}

/* ---- NaN/Inf in states and loads ------------------------------------------------------------------ */

static void test_nonfinite_state_is_rejected_by_every_algorithm(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    const double bad[3] = {NAN, INFINITY, -INFINITY};
    const int E = MBD_ERR_NONFINITE;
    for (int b = 0; b < 3; b++)
        for (int i = 0; i < 7; i += 3) {
            double w[6];
            init_state(s);
            s->q[i] = bad[b];
            expect_status(mbd_kinematics(m, d, s->q, s->qd, s->qdd), E, "kinematics q");
            expect_status(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, NULL, 0, s->out), E,
                          "rnea q");
            expect_status(mbd_bias_forces(m, d, s->q, s->qd, s->out), E, "bias q");
            expect_status(mbd_mass_matrix(m, d, s->q, s->out), E, "crba q");
            expect_status(mbd_energy(m, d, s->q, s->qd, &w[0], &w[1]), E, "energy q");
            expect_status(mbd_center_of_mass(m, d, s->q, w, NULL), E, "com q");
            expect_status(mbd_momentum(m, d, s->q, s->qd, NULL, w), E, "momentum q");
            init_state(s);
            s->qd[i] = bad[b];
            expect_status(mbd_kinematics(m, d, s->q, s->qd, s->qdd), E, "kinematics qd");
            expect_status(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, NULL, 0, s->out), E,
                          "rnea qd");
            expect_status(mbd_bias_forces(m, d, s->q, s->qd, s->out), E, "bias qd");
            expect_status(mbd_energy(m, d, s->q, s->qd, &w[0], &w[1]), E, "energy qd");
            expect_status(mbd_momentum(m, d, s->q, s->qd, NULL, w), E, "momentum qd");
            init_state(s);
            s->qdd[i] = bad[b];
            expect_status(mbd_kinematics(m, d, s->q, s->qd, s->qdd), E, "kinematics qdd");
            expect_status(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, NULL, 0, s->out), E,
                          "rnea qdd");
        }
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_nonfinite_points_are_rejected_by_queries(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    init_state(s);
    double pt[3] = {0, NAN, 0}, w[6];
    const int E = MBD_ERR_NONFINITE;
    assert_int_equal(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, NULL, 0, s->out), MBD_OK);
    assert_int_equal(mbd_kinematics(m, d, s->q, s->qd, s->qdd), MBD_OK);
    expect_status(mbd_point_position(m, d, 1, pt, w), E, "point_position");
    expect_status(mbd_point_velocity(m, d, 1, pt, MBD_AXES_WORLD, w), E, "point_velocity");
    expect_status(mbd_point_acceleration(m, d, 1, pt, MBD_AXES_WORLD, w), E, "point_acc");
    expect_status(mbd_momentum(m, d, s->q, s->qd, pt, w), E, "momentum point");
    assert_int_equal(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, NULL, 0, s->out), MBD_OK);
    expect_status(mbd_joint_wrench(m, d, 1, MBD_AXES_WORLD, pt, w), E, "joint_wrench point");
    expect_status(mbd_base_wrench(m, d, pt, w), E, "base_wrench point");
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_nonfinite_loads_are_rejected(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    for (int field = 0; field < 9; field++) {
        init_state(s);
        double *slot = field < 3 ? &s->load.point[field]
                     : field < 6 ? &s->load.force[field - 3]
                                 : &s->load.torque[field - 6];
        *slot = (field % 2) ? INFINITY : NAN;
        expect_status(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, &s->load, 1, s->out),
                      MBD_ERR_NONFINITE, "load field");
    }
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_bad_loads_are_rejected(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    const int E = MBD_ERR_ARGUMENT;
    init_state(s);
    expect_status(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, &s->load, -1, s->out), E,
                  "nloads -1");
    s->load.body = 2;
    expect_status(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, &s->load, 1, s->out), E,
                  "load body = nbody");
    s->load.body = -1;
    expect_status(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, &s->load, 1, s->out), E,
                  "load body -1");
    init_state(s);
    s->load.point_axes = (mbd_axes)5;
    expect_status(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, &s->load, 1, s->out), E,
                  "load point_axes");
    init_state(s);
    s->load.vector_axes = (mbd_axes)-3;
    expect_status(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, &s->load, 1, s->out), E,
                  "load vector_axes");
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* ---- bad indices and flags in queries ----------------------------------------------------------- */

static void test_bad_body_index_in_model_queries(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_body_def d;
    const int bad[] = {-1, 2, 1000, -77};
    for (int i = 0; i < 4; i++) {
        assert_null(mbd_body_name(m, bad[i]));
        assert_true(mbd_body_parent(m, bad[i]) < 0); /* see test_model_queries_tolerate_null */
        assert_int_equal(mbd_body_dof_address(m, bad[i]), -1);
        assert_int_equal(mbd_body_dof_count(m, bad[i]), -1);
        assert_int_equal(mbd_body_q_address(m, bad[i]), -1);
        assert_true(mbd_body_def_get(m, bad[i], &d) < 0);
    }
    assert_null(mbd_model_dof_name(m, -1));
    assert_null(mbd_model_dof_name(m, 7));
    assert_non_null(mbd_model_dof_name(m, 6));
    assert_int_equal(mbd_model_find_body(m, "no such body"), -1);
    mbd_model_free(m);
}

static void test_bad_body_index_in_result_queries(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    init_state(s);
    assert_int_equal(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, NULL, 0, s->out), MBD_OK);
    assert_int_equal(mbd_kinematics(m, d, s->q, s->qd, s->qdd), MBD_OK);
    assert_int_equal(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, NULL, 0, s->out), MBD_OK);
    const int bad[] = {-1, 2, 1000};
    const int E = MBD_ERR_ARGUMENT;
    double R[9], p[3], w[6], pt[3] = {0, 0, 0};
    for (int i = 0; i < 3; i++) {
        int b = bad[i];
        expect_status(mbd_body_pose(m, d, b, R, p), E, "pose");
        expect_status(mbd_body_velocity(m, d, b, MBD_AXES_WORLD, w), E, "velocity");
        expect_status(mbd_body_acceleration(m, d, b, MBD_AXES_WORLD, w), E, "acceleration");
        expect_status(mbd_point_position(m, d, b, pt, p), E, "point_position");
        expect_status(mbd_point_velocity(m, d, b, pt, MBD_AXES_WORLD, p), E, "point_velocity");
        expect_status(mbd_point_acceleration(m, d, b, pt, MBD_AXES_WORLD, p), E, "point_acc");
        expect_status(mbd_joint_wrench(m, d, b, MBD_AXES_WORLD, NULL, w), E, "joint_wrench");
    }
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_bad_axes_flag_is_rejected(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    init_state(s);
    double w[6], pt[3] = {0, 0, 0};
    const mbd_axes bad = (mbd_axes)9;
    const int E = MBD_ERR_ARGUMENT;
    assert_int_equal(mbd_kinematics(m, d, s->q, s->qd, s->qdd), MBD_OK);
    expect_status(mbd_body_velocity(m, d, 1, bad, w), E, "velocity axes");
    expect_status(mbd_body_acceleration(m, d, 1, bad, w), E, "acceleration axes");
    expect_status(mbd_point_velocity(m, d, 1, pt, bad, w), E, "point_velocity axes");
    expect_status(mbd_point_acceleration(m, d, 1, pt, bad, w), E, "point_acc axes");
    assert_int_equal(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, NULL, 0, s->out), MBD_OK);
    expect_status(mbd_joint_wrench(m, d, 1, bad, NULL, w), E, "joint_wrench axes");
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* ---- warnings and strict mode ------------------------------------------------------------------- */

typedef enum { W_TRIANGLE, W_POINT_MASS, W_MASSLESS } warn_kind;

static mbd_body_def suspicious_def(warn_kind k, const char *name)
{
    mbd_body_def d = good_def(name, MBD_WORLD);
    memset(d.inertia, 0, sizeof d.inertia);
    if (k == W_TRIANGLE) {
        d.inertia[0] = 1.0, d.inertia[4] = 1.0, d.inertia[8] = 3.0; /* 3 > 1 + 1 */
    } else if (k == W_MASSLESS) {
        d.mass = 0.0;
    } /* W_POINT_MASS: mass 1, zero inertia */
    return d;
}

static void check_warning(warn_kind k, const char *name)
{
    mbd_model *m = mbd_model_create();
    mbd_body_def d = suspicious_def(k, name);
    int id = -5;
    expect_status(mbd_model_add_body(m, &d, &id), MBD_WARNING, name);
    /* the body was added all the same */
    assert_int_equal(id, 0);
    assert_int_equal(mbd_model_body_count(m), 1);
    assert_int_equal(mbd_model_warning_count(m), 1);
    assert_non_null(strstr(mbd_model_warnings(m), name));
    assert_true(message_names(name));
    /* and a second suspicious body adds a second warning */
    d.name = "again";
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_WARNING, "second");
    assert_int_equal(mbd_model_warning_count(m), 2);
    assert_int_equal(mbd_model_finalize(m), MBD_OK);
    mbd_model_free(m);
}

static void test_triangle_inequality_violation_warns(void **state)
{
    (void)state;
    check_warning(W_TRIANGLE, "flat_impossible");
}

static void test_point_mass_warns(void **state)
{
    (void)state;
    check_warning(W_POINT_MASS, "point_bob");
}

static void test_massless_body_warns(void **state)
{
    (void)state;
    check_warning(W_MASSLESS, "ghost_link");
}

static void test_valid_body_gives_no_warning(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    assert_int_equal(mbd_model_warning_count(m), 0);
    assert_string_equal(mbd_model_warnings(m), "");
    mbd_model_free(m);
}

static void check_strict(warn_kind k, const char *name)
{
    mbd_model *m = mbd_model_create();
    assert_int_equal(mbd_model_set_strict(m, 1), MBD_OK);
    mbd_body_def d = suspicious_def(k, name);
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_INERTIA, name);
    assert_true(message_names(name));
    assert_int_equal(mbd_model_body_count(m), 0);
    /* a sound body is still accepted in strict mode */
    d = good_def("sound", MBD_WORLD);
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_OK, "sound body in strict mode");
    mbd_model_free(m);
}

static void test_strict_mode_rejects_triangle_violation(void **state)
{
    (void)state;
    check_strict(W_TRIANGLE, "flat_impossible");
}

static void test_strict_mode_rejects_point_mass(void **state)
{
    (void)state;
    check_strict(W_POINT_MASS, "point_bob");
}

static void test_strict_mode_rejects_massless_body(void **state)
{
    (void)state;
    check_strict(W_MASSLESS, "ghost_link");
}

/* ---- gimbal lock of a floating joint ------------------------------------------------------------ */

static void gimbal_state(io_state *s, double psi)
{
    init_state(s);
    s->q[4] = psi; /* floating: x y z theta psi phi */
}

static void assert_all_finite(const double *x, int n, const char *what)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i])) {
            print_error("%s[%d] = %g\n", what, i, x[i]);
            fail();
        }
}

static void test_gimbal_lock_floating_inverse_dynamics_is_ok_and_finite(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    const double psis[] = {PI / 2, -PI / 2};
    for (int i = 0; i < 2; i++) {
        gimbal_state(s, psis[i]);
        expect_status(mbd_inverse_dynamics(m, d, s->q, s->qd, s->qdd, &s->load, 1, s->out),
                      MBD_OK, "rnea at gimbal lock");
        assert_all_finite(s->out, 7, "tau");
        double w[6];
        assert_int_equal(mbd_base_wrench(m, d, NULL, w), MBD_OK);
        assert_all_finite(w, 6, "base wrench");
    }
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_gimbal_lock_floating_mass_matrix_bias_and_energy_are_finite(void **state)
{
    (void)state;
    mbd_model *m = build_model(1);
    mbd_data *d = mbd_data_create(m);
    io_state *s = malloc(sizeof *s);
    assert_non_null(s);
    gimbal_state(s, PI / 2);
    expect_status(mbd_mass_matrix(m, d, s->q, s->out), MBD_OK, "crba at gimbal lock");
    assert_all_finite(s->out, 49, "M");
    expect_status(mbd_bias_forces(m, d, s->q, s->qd, s->out), MBD_OK, "bias at gimbal lock");
    assert_all_finite(s->out, 7, "h");
    double e[2], w[6];
    expect_status(mbd_energy(m, d, s->q, s->qd, &e[0], &e[1]), MBD_OK, "energy");
    assert_all_finite(e, 2, "energy");
    expect_status(mbd_kinematics(m, d, s->q, s->qd, s->qdd), MBD_OK, "kinematics");
    expect_status(mbd_body_velocity(m, d, 1, MBD_AXES_WORLD, w), MBD_OK, "velocity");
    assert_all_finite(w, 6, "velocity");
    free(s);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* ---- out of memory -------------------------------------------------------------------------------- */

typedef struct budget {
    long left; /* allocations still allowed; negative: unlimited */
    long live;
} budget;

static void *budget_alloc(size_t size, void *ctx)
{
    budget *b = ctx;
    if (b->left == 0)
        return NULL;
    if (b->left > 0)
        b->left--;
    void *p = malloc(size ? size : 1);
    if (p)
        b->live++;
    return p;
}

static void *budget_realloc(void *ptr, size_t size, void *ctx)
{
    budget *b = ctx;
    if (b->left == 0)
        return NULL;
    if (b->left > 0)
        b->left--;
    void *p = realloc(ptr, size ? size : 1);
    if (p && !ptr)
        b->live++;
    return p;
}

static void budget_free(void *ptr, void *ctx)
{
    budget *b = ctx;
    if (ptr)
        b->live--;
    free(ptr);
}

/* build, finalise, create a workspace and run RNEA with a limited number of allocations:
 * every step either works or fails with MBD_ERR_NOMEM / NULL, and nothing leaks */
static int build_under_budget(budget *b, long n)
{
    b->left = n;
    mbd_model *m = mbd_model_create();
    if (!m)
        return 0;
    int done = 0;
    for (int i = 0; i < 3; i++) {
        mbd_body_def d = good_def(i == 0 ? "alpha" : i == 1 ? "beta" : "gamma", i - 1);
        int st = mbd_model_add_body(m, &d, NULL);
        if (st == MBD_ERR_NOMEM) {
            assert_int_equal(mbd_model_body_count(m), i);
            goto out;
        }
        assert_int_equal(st, MBD_OK);
    }
    int st = mbd_model_finalize(m);
    if (st == MBD_ERR_NOMEM)
        goto out;
    assert_int_equal(st, MBD_OK);
    mbd_data *d = mbd_data_create(m);
    if (!d)
        goto out;
    double q[3] = {0.1, 0.2, 0.3}, tau[3];
    assert_int_equal(mbd_inverse_dynamics(m, d, q, NULL, NULL, NULL, 0, tau), MBD_OK);
    mbd_data_free(d);
    done = 1;
out:
    mbd_model_free(m);
    return done;
}

static void test_out_of_memory_is_reported_cleanly(void **state)
{
    (void)state;
    budget b = {0, 0};
    mbd_allocator a = {budget_alloc, budget_realloc, budget_free, &b};
    mbd_set_allocator(&a);

    b.left = 0;
    assert_null(mbd_model_create());
    assert_true(strlen(mbd_last_message()) > 0);

    b.left = -1;
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    b.left = 0;
    mbd_body_def d = good_def("starved", MBD_WORLD);
    expect_status(mbd_model_add_body(m, &d, NULL), MBD_ERR_NOMEM, "add_body without memory");
    assert_int_equal(mbd_model_body_count(m), 0);
    b.left = -1;
    assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_OK);
    assert_int_equal(mbd_model_finalize(m), MBD_OK);
    b.left = 0;
    assert_null(mbd_data_create(m));
    mbd_model_free(m);
    assert_int_equal(b.live, 0);

    /* every allocation in turn fails once */
    int succeeded = 0;
    for (long n = 0; n < 400 && !succeeded; n++) {
        succeeded = build_under_budget(&b, n);
        if (b.live != 0) {
            print_error("budget %ld: %ld blocks leaked\n", n, b.live);
            fail();
        }
    }
    assert_true(succeeded);
    mbd_set_allocator(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_status_name_names_every_code),
        cmocka_unit_test(test_status_name_of_unknown_code_is_a_string),
        cmocka_unit_test(test_last_message_is_never_null),
        cmocka_unit_test(test_free_functions_accept_null),
        cmocka_unit_test(test_rotation_helpers_reject_null),
        cmocka_unit_test(test_rotation_helpers_reject_nonfinite),
        cmocka_unit_test(test_builder_rejects_null),
        cmocka_unit_test(test_model_queries_tolerate_null),
        cmocka_unit_test(test_data_create_rejects_null_and_unfinalised_model),
        cmocka_unit_test(test_algorithms_reject_null_model_or_data),
        cmocka_unit_test(test_algorithms_reject_null_required_arrays),
        cmocka_unit_test(test_algorithms_accept_documented_optional_nulls),
        cmocka_unit_test(test_result_queries_reject_null_model_or_data),
        cmocka_unit_test(test_bad_parent_index_is_rejected),
        cmocka_unit_test(test_zero_axis_is_rejected_for_every_axis_joint),
        cmocka_unit_test(test_unknown_joint_type_is_rejected),
        cmocka_unit_test(test_negative_mass_is_rejected),
        cmocka_unit_test(test_non_symmetric_inertia_is_rejected),
        cmocka_unit_test(test_indefinite_inertia_is_rejected),
        cmocka_unit_test(test_nonfinite_body_fields_are_rejected),
        cmocka_unit_test(test_set_gravity_rejects_nonfinite),
        cmocka_unit_test(test_failed_add_body_leaves_model_unchanged),
        cmocka_unit_test(test_add_body_and_set_gravity_after_finalize_are_misuse),
        cmocka_unit_test(test_algorithms_on_unfinalised_model_are_misuse),
        cmocka_unit_test(test_data_of_another_model_is_misuse),
        cmocka_unit_test(test_results_before_the_algorithm_that_makes_them_are_misuse),
        cmocka_unit_test(test_dof_name_is_null_before_finalize),
        cmocka_unit_test(test_nonfinite_state_is_rejected_by_every_algorithm),
        cmocka_unit_test(test_nonfinite_points_are_rejected_by_queries),
        cmocka_unit_test(test_nonfinite_loads_are_rejected),
        cmocka_unit_test(test_bad_loads_are_rejected),
        cmocka_unit_test(test_bad_body_index_in_model_queries),
        cmocka_unit_test(test_bad_body_index_in_result_queries),
        cmocka_unit_test(test_bad_axes_flag_is_rejected),
        cmocka_unit_test(test_triangle_inequality_violation_warns),
        cmocka_unit_test(test_point_mass_warns),
        cmocka_unit_test(test_massless_body_warns),
        cmocka_unit_test(test_valid_body_gives_no_warning),
        cmocka_unit_test(test_strict_mode_rejects_triangle_violation),
        cmocka_unit_test(test_strict_mode_rejects_point_mass),
        cmocka_unit_test(test_strict_mode_rejects_massless_body),
        cmocka_unit_test(test_gimbal_lock_floating_inverse_dynamics_is_ok_and_finite),
        cmocka_unit_test(test_gimbal_lock_floating_mass_matrix_bias_and_energy_are_finite),
        cmocka_unit_test(test_out_of_memory_is_reported_cleanly),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
