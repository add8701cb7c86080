/*
 * test_transmission.c - the motor and transmission model: currents, voltages and power on
 * hand cases, the power balance P = count R i^2 + tau qd, the reflected inertia, DOFs
 * without actuator, and the errors naming the DOF.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "mbd_toolkit.h"
#include "testutil.h"

static void test_hand_values(void **state)
{
    (void)state;
    /* a geared motor: n = 50, k_t = 0.05 N m/A, R = 1.2 ohm; the joint needs 12 N m at 2 rad/s */
    mbd_actuator a = { 50.0, 0.05, 1.2, 2e-5, 1 };
    mbd_actuator_output o;
    TU_OK(mbd_actuator_eval(&a, 12.0, 2.0, &o));
    const double got[5] = { o.motor_torque, o.current, o.voltage, o.power, o.copper_loss };
    /* tau_m = 12 / 50 = 0.24 N m, i = 4.8 A, u = 1.2 * 4.8 + 0.05 * 50 * 2 = 10.76 V,
       P = 10.76 * 4.8 = 51.648 W = 1.2 * 4.8^2 (27.648) + 12 * 2 (24) */
    const double expect[5] = { 0.24, 4.8, 10.76, 51.648, 27.648 };
    TU_ASSERT_CLOSE("geared motor", got, expect, 5, 1e-15, 0.0);
    assert_true(fabs(mbd_actuator_reflected_inertia(&a) - 0.05) < 1e-17);
    /* two linear motors in parallel, direct drive: each carries half the force */
    mbd_actuator lin = { 1.0, 11.4, 8.0, 0.0, 2 };
    TU_OK(mbd_actuator_eval(&lin, 5.7, -0.5, &o));
    const double got2[5] = { o.motor_torque, o.current, o.voltage, o.power, o.copper_loss };
    const double i = 5.7 / 2.0 / 11.4;   /* 0.25 A */
    const double expect2[5] = { 2.85, i, 8.0 * i - 11.4 * 0.5, 2.0 * (8.0 * i - 5.7) * i,
                                2.0 * 8.0 * i * i };
    TU_ASSERT_CLOSE("two linear motors", got2, expect2, 5, 1e-15, 0.0);
    /* no actuator: zeros whatever tau */
    mbd_actuator none = { 0 };
    TU_OK(mbd_actuator_eval(&none, 3.0, 1.0, &o));
    assert_true(o.current == 0.0 && o.power == 0.0 && o.voltage == 0.0);
    assert_true(mbd_actuator_reflected_inertia(&none) == 0.0);
    assert_true(mbd_actuator_reflected_inertia(NULL) == 0.0);
}

/* power balance on many random actuators and loads */
static void test_power_balance(void **state)
{
    (void)state;
    unsigned s = 17u;
    for (int k = 0; k < 200; k++) {
        mbd_actuator a = { tu_uniform(&s, 0.1, 200.0), tu_uniform(&s, 0.01, 20.0),
                           tu_uniform(&s, 0.0, 10.0), tu_uniform(&s, 0.0, 1e-3),
                           1 + tu_uniform_int(&s, 4) };
        const double tau = tu_uniform(&s, -50.0, 50.0), qd = tu_uniform(&s, -5.0, 5.0);
        mbd_actuator_output o;
        TU_OK(mbd_actuator_eval(&a, tau, qd, &o));
        double P[1] = { o.power }, bal[1] = { o.copper_loss + tau * qd };
        TU_ASSERT_CLOSE("P = count R i^2 + tau qd", P, bal, 1, 1e-13, 1e-3);
        /* the motors together give tau back through the ratio */
        double back[1] = { o.current * a.motor_constant * a.gear_ratio * a.count }, t[1] = { tau };
        TU_ASSERT_CLOSE("count n k_t i = tau", back, t, 1, 1e-14, 1e-3);
    }
}

static void test_model_outputs(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def b = mbd_body_default();
    b.name = "base";
    b.joint = MBD_JOINT_FLOATING;
    b.mass = 2.0;
    b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.1;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    b.name = "wheel";
    b.joint_name = "drive";
    b.parent = 0;
    b.joint = MBD_JOINT_REVOLUTE;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    TU_OK(mbd_model_finalize(m));
    mbd_actuator act[7];
    memset(act, 0, sizeof act);
    act[6] = (mbd_actuator){ 10.0, 0.1, 0.5, 1e-4, 1 };
    double tau[7] = { 1, 2, 3, 4, 5, 6, 7 }, qd[7] = { 0, 0, 0, 0, 0, 0, 3.0 };
    mbd_actuator_output out[7];
    TU_OK(mbd_actuator_outputs(m, act, tau, qd, out));
    for (int k = 0; k < 6; k++)
        assert_true(out[k].current == 0.0);
    mbd_actuator_output one;
    TU_OK(mbd_actuator_eval(&act[6], 7.0, 3.0, &one));
    assert_memory_equal(&one, &out[6], sizeof one);
    TU_OK(mbd_actuator_outputs(m, act, tau, NULL, out));   /* at rest: no back-EMF */
    assert_true(out[6].voltage == 0.5 * out[6].current);
    /* errors name the DOF */
    act[6].motor_constant = 0.0;
    assert_int_equal(mbd_actuator_outputs(m, act, tau, qd, out), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "drive"));
    act[6].motor_constant = 0.1;
    act[6].resistance = -1.0;
    assert_int_equal(mbd_actuator_outputs(m, act, tau, qd, out), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "resistance"));
    act[6].resistance = 0.5;
    tau[2] = NAN;
    assert_int_equal(mbd_actuator_outputs(m, act, tau, qd, out), MBD_ERR_NONFINITE);
    assert_int_equal(mbd_actuator_outputs(m, NULL, tau, qd, out), MBD_ERR_NULL);
    assert_int_equal(mbd_actuator_eval(&act[6], INFINITY, 0.0, &one), MBD_ERR_NONFINITE);
    mbd_model_free(m);
}

/* the reflected inertia given to the model as armature: M's diagonal grows by exactly it */
static void test_reflected_inertia_as_armature(void **state)
{
    (void)state;
    const mbd_actuator motor = { 80.0, 0.05, 1.0, 4e-6, 2 };
    const double Ja = mbd_actuator_reflected_inertia(&motor);   /* 2 * 6400 * 4e-6 */
    assert_true(fabs(Ja - 0.0512) < 1e-17);
    double M[2][4];
    for (int with = 0; with < 2; with++) {
        mbd_model *m = mbd_model_create();
        mbd_body_def b = mbd_body_default();
        b.joint = MBD_JOINT_REVOLUTE;
        b.mass = 1.0;
        b.com[0] = 0.2;
        b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.01;
        b.armature = with ? Ja : 0.0;
        TU_OK(mbd_model_add_body(m, &b, NULL));
        b.parent = 0;
        b.pos[0] = 0.4;
        b.armature = 0.0;
        TU_OK(mbd_model_add_body(m, &b, NULL));
        TU_OK(mbd_model_finalize(m));
        mbd_data *d = mbd_data_create(m);
        const double q[2] = { 0.3, -0.8 };
        TU_OK(mbd_mass_matrix(m, d, q, M[with]));
        mbd_data_free(d);
        mbd_model_free(m);
    }
    double expect[4] = { M[0][0] + Ja, M[0][1], M[0][2], M[0][3] };
    TU_ASSERT_CLOSE("M with armature", M[1], expect, 4, 1e-15, 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hand_values),
        cmocka_unit_test(test_power_balance),
        cmocka_unit_test(test_model_outputs),
        cmocka_unit_test(test_reflected_inertia_as_armature),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
