/*
 * test_armature.c - rotor inertia on the joint coordinates (mbd_body_def.armature).
 *
 * The armature J_a of a DOF adds J_a qdd to its tau and J_a to M's diagonal and nothing
 * else. Each random tree is built twice, without and with armature on every joint, and:
 *   M_with = M_without + diag(J_a), to the bit (the same sums, then one addition);
 *   RNEA_with = RNEA_without + J_a qdd, to the bit; the bias forces are unchanged;
 *   ABA and the CRBA path invert RNEA_with (1e-12), and agree with each other;
 *   T_with = T_without + 1/2 sum J_a qd^2;
 *   a simulation of the model with armature keeps its energy (RK4, no forces).
 * A massless moving link is singular without armature and simulates with it, and bad
 * values are refused.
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

#include "mbd.h"
#include "mbd_sim.h"
#include "models/models.h"
#include "testutil.h"

#define TREES 30

/* a copy of model m with armature arm(k) on every joint with DOFs (none: arm_out NULL) */
static mbd_model *with_armature(const mbd_model *m, double *arm_out)
{
    mbd_model *w = mbd_model_create();
    double g[3];
    mbd_model_gravity(m, g);
    mbd_model_set_gravity(w, g);
    unsigned seed = 99;
    for (int b = 0; b < mbd_model_body_count(m); b++) {
        mbd_body_def d;
        TU_OK(mbd_body_def_get(m, b, &d));
        d.armature = arm_out ? tu_uniform(&seed, 0.01, 0.5) : 0.0;
        for (int k = 0; arm_out && k < mbd_body_dof_count(m, b); k++)
            arm_out[mbd_body_dof_address(m, b) + k] = d.armature;
        TU_OK(mbd_model_add_body(w, &d, NULL));
    }
    TU_OK(mbd_model_finalize(w));
    return w;
}

static void test_armature_identities(void **state)
{
    (void)state;
    unsigned seed = 2024;
    for (int t = 0; t < TREES; t++) {
        mbd_model *tree = NULL;
        int mask = t % 2 ? 0x1e : (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC);
        TU_OK(models_random_tree(3 + t, 500u + (unsigned)t, mask, t % 3 == 0, &tree));
        int nq = mbd_model_nq(tree), nv = mbd_model_nv(tree);
        double *arm = tu_alloc(nv);
        mbd_model *m = with_armature(tree, NULL), *w = with_armature(tree, arm);
        mbd_model_free(tree);
        mbd_data *d = mbd_data_create(m), *dw = mbd_data_create(w);
        double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv);
        double *tau = tu_alloc(nv), *tauw = tu_alloc(nv), *ref = tu_alloc(nv);
        double *M = tu_alloc(nv * nv), *Mw = tu_alloc(nv * nv), *x = tu_alloc(nv), *y = tu_alloc(nv);
        for (int s = 0; s < 4; s++) {
            models_random_state(m, &seed, q, qd, qdd);
            TU_OK(mbd_mass_matrix(m, d, q, M));
            TU_OK(mbd_mass_matrix(w, dw, q, Mw));
            for (int k = 0; k < nv; k++)
                M[k * nv + k] += arm[k];
            assert_memory_equal(M, Mw, sizeof(double) * (size_t)(nv * nv));

            TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, tau));
            TU_OK(mbd_inverse_dynamics(w, dw, q, qd, qdd, NULL, 0, tauw));
            for (int k = 0; k < nv; k++)
                ref[k] = tau[k] + arm[k] * qdd[k];
            assert_memory_equal(ref, tauw, sizeof(double) * (size_t)nv);

            TU_OK(mbd_bias_forces(m, d, q, qd, tau));
            TU_OK(mbd_bias_forces(w, dw, q, qd, ref));
            assert_memory_equal(tau, ref, sizeof(double) * (size_t)nv);

            TU_OK(mbd_forward_dynamics(w, dw, q, qd, tauw, NULL, 0, x));
            TU_OK(mbd_forward_dynamics_crba(w, dw, q, qd, tauw, NULL, 0, y));
            TU_ASSERT_CLOSE("ABA(RNEA) with armature", x, qdd, nv, 1e-12, 1.0);
            TU_ASSERT_CLOSE("CRBA-FD(RNEA) with armature", y, qdd, nv, 1e-12, 1.0);

            double T, V, Tw, Vw, extra = 0.0;
            TU_OK(mbd_energy(m, d, q, qd, &T, &V));
            TU_OK(mbd_energy(w, dw, q, qd, &Tw, &Vw));
            for (int k = 0; k < nv; k++)
                extra += 0.5 * arm[k] * qd[k] * qd[k];
            assert_true(fabs(Tw - (T + extra)) <= 1e-13 * (fabs(Tw) + 1.0));
            assert_true(Vw == V);
        }
        free(arm); free(q); free(qd); free(qdd); free(tau); free(tauw); free(ref);
        free(M); free(Mw); free(x); free(y);
        mbd_data_free(d);
        mbd_data_free(dw);
        mbd_model_free(m);
        mbd_model_free(w);
    }
}

/* energy is kept in a free run of a chain whose joints carry armature */
static void test_armature_energy_in_simulation(void **state)
{
    (void)state;
    mbd_model *c = NULL;
    TU_OK(models_chain(6, MBD_JOINT_REVOLUTE, &c));
    int nv = mbd_model_nv(c);
    double *arm = tu_alloc(nv);
    mbd_model *m = with_armature(c, arm);
    mbd_data *d = mbd_data_create(m);
    double q[6] = { 0.3, -0.4, 0.5, 0.2, -0.1, 0.6 }, qd[6] = { 1, -1, 0.5, 0, 0.3, -0.2 };
    double T0, V0, T1, V1, t = 0.0;
    TU_OK(mbd_energy(m, d, q, qd, &T0, &V0));
    mbd_sim_options o = mbd_sim_default_options();
    o.dt = 1e-3;
    mbd_sim *sim = mbd_sim_create(m, &o);
    assert_non_null(sim);
    TU_OK(mbd_sim_run(sim, &t, 1.0, q, qd));
    TU_OK(mbd_energy(m, d, q, qd, &T1, &V1));
    double E0 = T0 + V0, E1 = T1 + V1;
    printf("  chain with armature, RK4 1 ms, 1 s: energy %.12g -> %.12g (rel %.2e)\n", E0, E1,
           fabs(E1 - E0) / fabs(E0));
    assert_true(fabs(E1 - E0) <= 1e-8 * fabs(E0));
    mbd_sim_free(sim);
    mbd_data_free(d);
    mbd_model_free(m);
    mbd_model_free(c);
    free(arm);
}

/* a massless link on a revolute joint: singular without armature, fine with it */
static void test_armature_massless_link(void **state)
{
    (void)state;
    for (int with = 0; with < 2; with++) {
        mbd_model *m = mbd_model_create();
        mbd_body_def b = mbd_body_default();
        b.joint = MBD_JOINT_REVOLUTE;
        b.axis[0] = 1.0; b.axis[2] = 0.0;
        b.mass = 1.0; b.com[1] = 0.2;
        b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.01;
        TU_OK(mbd_model_add_body(m, &b, NULL));
        mbd_body_def f = mbd_body_default();   /* massless finger */
        f.name = "finger";
        f.parent = 0;
        f.joint = MBD_JOINT_REVOLUTE;
        f.pos[1] = 0.3;
        f.armature = with ? 1e-4 : 0.0;
        mbd_model_add_body(m, &f, NULL);   /* a warning: massless body */
        TU_OK(mbd_model_finalize(m));
        mbd_data *d = mbd_data_create(m);
        double q[2] = { 0.1, 0.2 }, qd[2] = { 0.5, -0.5 }, tau[2] = { 0.0, 0.0 }, qdd[2];
        int rc = mbd_forward_dynamics(m, d, q, qd, tau, NULL, 0, qdd);
        if (with) {
            TU_OK(rc);
            assert_true(qdd[1] == 0.0 || fabs(qdd[1]) < 1e6);
        } else {
            assert_int_equal(rc, MBD_ERR_SINGULAR);
            assert_non_null(strstr(mbd_last_message(), "finger"));
        }
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

static void test_armature_bad_values(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def b = mbd_body_default();
    b.joint = MBD_JOINT_REVOLUTE;
    b.mass = 1.0;
    b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.01;
    b.armature = -1.0;
    assert_int_equal(mbd_model_add_body(m, &b, NULL), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "armature"));
    b.armature = NAN;
    assert_int_equal(mbd_model_add_body(m, &b, NULL), MBD_ERR_NONFINITE);
    assert_non_null(strstr(mbd_last_message(), "armature"));
    b.armature = INFINITY;
    assert_int_equal(mbd_model_add_body(m, &b, NULL), MBD_ERR_NONFINITE);
    mbd_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_armature_identities),
        cmocka_unit_test(test_armature_energy_in_simulation),
        cmocka_unit_test(test_armature_massless_link),
        cmocka_unit_test(test_armature_bad_values),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
