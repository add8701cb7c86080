/*
 * test_friction.c - joint friction: tau_friction against the law written out here for every
 * joint type (to 1e-14), the load-dependent law on hand-solved cases (a carriage on a linear
 * guide under a known offset load, a wheel on an axle with an overhung load), forward
 * dynamics with friction against inverse dynamics plus friction, and the errors.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd_toolkit.h"
#include "models/models.h"
#include "testutil.h"

#define G 9.81

static void test_law_all_joints(void **state)
{
    (void)state;
    const int all = (1 << (MBD_JOINT_FLOATING + 1)) - 1;
    for (int k = 0; k < 4; k++) {
        mbd_model *m = NULL;
        assert_int_equal(models_random_tree(12, 40u + (unsigned)k, all, k & 1, &m), MBD_OK);
        mbd_data *d = mbd_data_create(m);
        int nb = mbd_model_body_count(m), nv = mbd_model_nv(m);
        mbd_friction_params *p = calloc((size_t)nb, sizeof *p);
        double *qd = tu_alloc(nv), *tau = tu_alloc(nv), *expect = tu_alloc(nv);
        unsigned s = 9u + (unsigned)k;
        for (int i = 0; i < nb; i++) {
            p[i].viscous = tu_uniform(&s, 0.0, 2.0);
            p[i].coulomb = i % 3 ? tu_uniform(&s, 0.0, 5.0) : 0.0;
            p[i].smoothing_velocity = tu_uniform(&s, 0.01, 0.5);
            int va = mbd_body_dof_address(m, i);
            for (int j = 0; j < mbd_body_dof_count(m, i); j++) {
                qd[va + j] = tu_uniform(&s, -1.0, 1.0);
                expect[va + j] = p[i].viscous * qd[va + j] +
                                 p[i].coulomb * tanh(qd[va + j] / p[i].smoothing_velocity);
            }
        }
        /* without load-dependent terms the workspace holds nothing it needs */
        TU_OK(mbd_joint_friction(m, d, qd, p, tau));
        TU_ASSERT_CLOSE("tau_friction = b qd + f_c tanh(qd / v_s)", tau, expect, nv, 1e-14, 0.0);
        free(p);
        free(qd);
        free(tau);
        free(expect);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

/* A carriage on a guide along the world's x axis, its centre of mass at its origin, loaded
 * by a force (Fx, 0, -Fz) at the point (dx, 0, h) of the carriage. The guide holds it with
 * f = (m a - Fx, 0, m g + Fz) and the moment n = -(r x F) = (0, -(dx Fz + h Fx), 0) about the
 * origin, so N = (m g + Fz) + |dx Fz + h Fx| / L. */
static void test_carriage_on_guide(void **state)
{
    (void)state;
    const double mass = 1.7, Fx = 3.0, Fz = 25.0, dx = 0.04, h = 0.03, L = 0.08;
    const double mu = 0.004, b = 1.5, fc = 2.0, vs = 1e-3;
    mbd_model *m = mbd_model_create();
    mbd_body_def def = mbd_body_default();
    def.name = "carriage";
    def.joint = MBD_JOINT_PRISMATIC;
    def.axis[0] = 1.0;
    def.axis[2] = 0.0;
    def.mass = mass;
    def.inertia[0] = def.inertia[4] = def.inertia[8] = 0.01;
    TU_OK(mbd_model_add_body(m, &def, NULL));
    TU_OK(mbd_model_finalize(m));
    mbd_data *d = mbd_data_create(m);
    mbd_load load;
    memset(&load, 0, sizeof load);
    load.body = 0;
    load.point_axes = MBD_AXES_BODY;
    load.point[0] = dx;
    load.point[2] = h;
    load.vector_axes = MBD_AXES_WORLD;
    load.force[0] = Fx;
    load.force[2] = -Fz;
    const double q[1] = { 0.2 }, qd[1] = { 0.35 }, qdd[1] = { 2.0 };
    double tau[1], tf[1], N;
    TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, &load, 1, tau));
    assert_true(fabs(tau[0] - (mass * qdd[0] - Fx)) < 1e-14 * mass * qdd[0]);
    mbd_friction_params p;
    memset(&p, 0, sizeof p);
    p.viscous = b;
    p.coulomb = fc;
    p.smoothing_velocity = vs;
    p.load_coefficient = mu;
    p.moment_arm = L;
    p.bearing_radius = 0.5;   /* a prismatic joint ignores it */
    const double N_hand = (mass * G + Fz) + fabs(dx * Fz + h * Fx) / L;
    TU_OK(mbd_joint_normal_load(m, d, 0, &p, &N));
    TU_ASSERT_CLOSE("carriage normal load", &N, &N_hand, 1, 1e-14, 0.0);
    TU_OK(mbd_joint_friction(m, d, qd, &p, tf));
    const double law = b * qd[0] + (fc + mu * N_hand) * tanh(qd[0] / vs);
    double expect[1] = { law };
    TU_ASSERT_CLOSE("carriage tau_friction", tf, expect, 1, 1e-14, 0.0);
    /* without the moment term: N = m g + Fz */
    p.moment_arm = 0.0;
    TU_OK(mbd_joint_friction(m, d, qd, &p, tf));
    expect[0] = b * qd[0] + (fc + mu * (mass * G + Fz)) * tanh(qd[0] / vs);
    TU_ASSERT_CLOSE("carriage without moment arm", tf, expect, 1, 1e-14, 0.0);
    /* moving backwards: friction changes sign, the load does not */
    const double back[1] = { -0.35 };
    TU_OK(mbd_inverse_dynamics(m, d, q, back, qdd, &load, 1, tau));
    TU_OK(mbd_joint_friction(m, d, back, &p, tf));
    expect[0] = -expect[0];
    TU_ASSERT_CLOSE("carriage backwards", tf, expect, 1, 1e-14, 0.0);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* A wheel on a horizontal axle (revolute about y), its centre of mass on the axle at an
 * overhang e from the bearing centre: radial load m g, bending moment m g e; the friction
 * torque is mu r (m g + m g e / L) tanh(w / v_s) at any angle and any constant speed. */
static void test_wheel_bearing(void **state)
{
    (void)state;
    const double mass = 3.0, e = 0.05, r = 0.01, L = 0.1, mu = 0.002, vs = 0.01;
    mbd_model *m = mbd_model_create();
    mbd_body_def def = mbd_body_default();
    def.joint = MBD_JOINT_REVOLUTE;
    def.axis[1] = 1.0;
    def.axis[2] = 0.0;
    def.mass = mass;
    def.com[1] = e;
    def.inertia[0] = def.inertia[8] = 0.02;
    def.inertia[4] = 0.03;
    TU_OK(mbd_model_add_body(m, &def, NULL));
    TU_OK(mbd_model_finalize(m));
    mbd_data *d = mbd_data_create(m);
    mbd_friction_params p;
    memset(&p, 0, sizeof p);
    p.smoothing_velocity = vs;
    p.load_coefficient = mu;
    p.bearing_radius = r;
    p.moment_arm = L;
    for (int k = 0; k < 5; k++) {
        const double q[1] = { -2.0 + 1.1 * k }, qd[1] = { 0.3 * (k - 2) };
        double tau[1], tf[1];
        TU_OK(mbd_inverse_dynamics(m, d, q, qd, NULL, NULL, 0, tau));
        TU_OK(mbd_joint_friction(m, d, qd, &p, tf));
        double expect[1] = { mu * r * (mass * G + mass * G * e / L) * tanh(qd[0] / vs) };
        TU_ASSERT_CLOSE("wheel bearing friction torque", tf, expect, 1, 1e-14, 1e-300);
    }
    mbd_data_free(d);
    mbd_model_free(m);
}

/* forward dynamics with friction: inverse dynamics of its qdd plus friction gives tau back */
static void test_forward_dynamics(void **state)
{
    (void)state;
    const int mask = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) |
                     (1 << MBD_JOINT_HELICAL) | (1 << MBD_JOINT_SPHERICAL);
    for (int k = 0; k < 4; k++) {
        mbd_model *m = NULL;
        assert_int_equal(models_random_tree(10, 70u + (unsigned)k, mask, k & 1, &m), MBD_OK);
        mbd_data *d = mbd_data_create(m);
        int nb = mbd_model_body_count(m), nv = mbd_model_nv(m), nq = mbd_model_nq(m);
        mbd_friction_params *p = calloc((size_t)nb, sizeof *p);
        double *q = tu_alloc(nq), *qd = tu_alloc(nv), *tau = tu_alloc(nv), *qdd = tu_alloc(nv);
        double *qdd0 = tu_alloc(nv), *back = tu_alloc(nv), *tf = tu_alloc(nv);
        unsigned s = 3u + (unsigned)k;
        models_random_state(m, &s, q, qd, tau);
        for (int i = 0; i < nb; i++) {
            p[i].viscous = tu_uniform(&s, 0.0, 1.0);
            p[i].coulomb = tu_uniform(&s, 0.0, 2.0);
            p[i].smoothing_velocity = 0.1;
        }
        TU_OK(mbd_forward_dynamics_friction(m, d, q, qd, tau, NULL, 0, p, qdd));
        TU_OK(mbd_forward_dynamics(m, d, q, qd, tau, NULL, 0, qdd0));
        /* friction changed the motion */
        assert_true(tu_rel_diff(qdd, qdd0, nv, 1.0) > 1e-3);
        TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, back));
        TU_OK(mbd_joint_friction(m, d, qd, p, tf));
        for (int j = 0; j < nv; j++)
            back[j] += tf[j];
        TU_ASSERT_CLOSE("ID(FD_friction(tau)) + tau_friction = tau", back, tau, nv, 1e-11, 1.0);
        /* load-dependent friction is refused */
        p[nb - 1].load_coefficient = 0.01;
        assert_int_equal(mbd_forward_dynamics_friction(m, d, q, qd, tau, NULL, 0, p, qdd),
                         MBD_ERR_ARGUMENT);
        assert_non_null(strstr(mbd_last_message(), "load-dependent"));
        free(p);
        free(q);
        free(qd);
        free(tau);
        free(qdd);
        free(qdd0);
        free(back);
        free(tf);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

static void test_errors(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def def = mbd_body_default();
    def.name = "slider";
    def.joint = MBD_JOINT_PRISMATIC;
    def.mass = 1.0;
    def.inertia[0] = def.inertia[4] = def.inertia[8] = 0.1;
    def.damping = 0.7;
    def.friction = 1.2;
    TU_OK(mbd_model_add_body(m, &def, NULL));
    def.name = "ball";
    def.parent = 0;
    def.joint = MBD_JOINT_SPHERICAL;
    TU_OK(mbd_model_add_body(m, &def, NULL));
    TU_OK(mbd_model_finalize(m));
    mbd_data *d = mbd_data_create(m);
    mbd_friction_params p[2];
    TU_OK(mbd_friction_params_from_model(m, 0.01, p));
    assert_true(p[0].viscous == 0.7 && p[0].coulomb == 1.2 && p[0].smoothing_velocity == 0.01);
    assert_true(p[1].load_coefficient == 0.0);
    double qd[4] = { 0.1, 0.2, -0.3, 0.4 }, tf[4];
    TU_OK(mbd_joint_friction(m, d, qd, p, tf));
    /* load-dependent friction needs joint wrenches */
    p[0].load_coefficient = 0.01;
    assert_int_equal(mbd_joint_friction(m, d, qd, p, tf), MBD_ERR_MISUSE);
    assert_non_null(strstr(mbd_last_message(), "mbd_inverse_dynamics"));
    /* and an axis */
    p[1].load_coefficient = 0.01;
    assert_int_equal(mbd_joint_friction(m, d, qd, p, tf), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "ball"));
    p[1].load_coefficient = 0.0;
    p[0].viscous = -1.0;
    assert_int_equal(mbd_joint_friction(m, d, qd, p, tf), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "viscous"));
    p[0].viscous = 0.0;
    p[0].smoothing_velocity = 0.0;
    assert_int_equal(mbd_joint_friction(m, d, qd, p, tf), MBD_ERR_ARGUMENT);
    p[0].smoothing_velocity = NAN;
    assert_int_equal(mbd_joint_friction(m, d, qd, p, tf), MBD_ERR_ARGUMENT);
    p[0].smoothing_velocity = 0.01;
    qd[2] = INFINITY;
    assert_int_equal(mbd_joint_friction(m, d, qd, p, tf), MBD_ERR_NONFINITE);
    assert_int_equal(mbd_joint_friction(m, d, NULL, p, tf), MBD_ERR_NULL);
    assert_int_equal(mbd_joint_normal_load(m, d, 1, NULL, tf), MBD_ERR_ARGUMENT);
    mbd_data_free(d);
    mbd_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_law_all_joints),
        cmocka_unit_test(test_carriage_on_guide),
        cmocka_unit_test(test_wheel_bearing),
        cmocka_unit_test(test_forward_dynamics),
        cmocka_unit_test(test_errors),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
