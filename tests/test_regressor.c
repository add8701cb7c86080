/*
 * test_regressor.c - the inertial-parameter regressor against RNEA and the base wrench
 * (Y pi = tau, Y_base pi = w to 1e-12 on random trees of every joint type, free joints
 * included, the arm and the H-drive), the parameter vector and its round trip through a
 * model, and the regressor's structure (a body's columns vanish in the rows of DOFs that
 * do not carry it); every column against central differences of RNEA and of the base
 * wrench in that parameter (models rebuilt by mbd_model_with_parameters: tau is linear in
 * pi, so the differences are exact but for rounding), and the two kernel sets against each
 * other.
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
#include "mbd_derivatives.h"
#include "models/models.h"
#include "hdrive/hdrive.h"
#include "internal_access.h"
#include "testutil.h"

#define RTOL_EXACT 1e-12

static void check_model(const mbd_model *m, unsigned seed, const char *label)
{
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    const int nv = mbd_model_nv(m), nq = mbd_model_nq(m), nb = mbd_model_body_count(m);
    const int np = 10 * nb;
    double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv), *tau = tu_alloc(nv);
    double *Y = tu_alloc(nv * np), *Yb = tu_alloc(6 * np), *pi = tu_alloc(np);
    double *t2 = tu_alloc(nv), w[6], w2[6];
    char what[160];
    TU_OK(mbd_model_parameters(m, pi));
    for (int rep = 0; rep < 3; rep++) {
        models_random_state(m, &seed, q, qd, qdd);
        for (int k = 0; k < nv * np; k++)   /* every entry must be written, zeros too */
            Y[k] = NAN;
        for (int k = 0; k < 6 * np; k++)
            Yb[k] = NAN;
        TU_OK(mbd_regressor(m, d, q, qd, qdd, Y, Yb));
        assert_true(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, tau) >= 0);
        TU_OK(mbd_base_wrench(m, d, NULL, w));
        tu_matvec(t2, Y, pi, nv, np);
        tu_matvec(w2, Yb, pi, 6, np);
        snprintf(what, sizeof what, "Y pi = tau %s", label);
        TU_ASSERT_CLOSE(what, t2, tau, nv, RTOL_EXACT, 1.0);
        snprintf(what, sizeof what, "Y_base pi = w %s", label);
        TU_ASSERT_CLOSE(what, w2, w, 6, RTOL_EXACT, 1.0);
        /* rows of DOFs that do not carry body i are zero in its columns */
        for (int i = 0; i < nb; i++)
            for (int j = 0; j < nb; j++) {
                int carries = 0;
                for (int b = i; b >= 0; b = mbd_body_parent(m, b))
                    carries |= b == j;
                if (carries)
                    continue;
                for (int k = 0; k < mbd_body_dof_count(m, j); k++)
                    for (int c = 0; c < 10; c++)
                        assert_true(Y[(size_t)(mbd_body_dof_address(m, j) + k) * np + 10 * i + c] == 0.0);
            }
    }
    /* the round trip: the same parameters from the rebuilt model, the same tau */
    mbd_model *m2 = NULL;
    assert_true(mbd_model_with_parameters(m, pi, &m2) >= 0);
    double *pi2 = tu_alloc(np);
    TU_OK(mbd_model_parameters(m2, pi2));
    snprintf(what, sizeof what, "parameters round trip %s", label);
    TU_ASSERT_CLOSE(what, pi2, pi, np, 1e-14, 1.0);
    mbd_data *d2 = mbd_data_create(m2);
    assert_true(mbd_inverse_dynamics(m2, d2, q, qd, qdd, NULL, 0, t2) >= 0);
    snprintf(what, sizeof what, "rebuilt model tau %s", label);
    TU_ASSERT_CLOSE(what, t2, tau, nv, RTOL_EXACT, 1.0);
    mbd_data_free(d2);
    mbd_model_free(m2);
    free(pi2);
    free(q); free(qd); free(qdd); free(tau); free(Y); free(Yb); free(pi); free(t2);
    mbd_data_free(d);
}

static void test_random_trees(void **state)
{
    (void)state;
    for (int k = 0; k < tu_case_count(); k++) {
        tu_case c;
        mbd_model *m;
        mbd_data *d;
        tu_case_build(k, &c, &m, &d);
        mbd_data_free(d);
        check_model(m, c.seed, c.label);
        mbd_model_free(m);
    }
}

static void test_free_joint(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def b = mbd_body_default();
    b.joint = MBD_JOINT_FREE;
    b.mass = 2.0;
    b.com[0] = 0.1; b.com[1] = -0.05; b.com[2] = 0.2;
    double I[9] = { 0.05, 0.001, 0.002, 0.001, 0.06, -0.003, 0.002, -0.003, 0.07 };
    memcpy(b.inertia, I, sizeof I);
    TU_OK(mbd_model_add_body(m, &b, NULL));
    b.parent = 0;
    b.joint = MBD_JOINT_REVOLUTE;
    b.pos[0] = 0.3;
    b.axis[0] = 0.0; b.axis[1] = 1.0; b.axis[2] = 0.0;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    b.parent = 1;
    b.joint = MBD_JOINT_FREE;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    TU_OK(mbd_model_finalize(m));
    check_model(m, 77u, "free joints");
    mbd_model_free(m);
}

/* A floating or free body 0 placed without a turn translates along the world axes (rows 0-2
 * of Y are its force rows, a path of their own in the AVX2 set); with a turned placement,
 * behind a fixed root, or as a second root it takes the general path. Each case with a
 * chain of a revolute and a prismatic joint below it, and a second floating root. */
static void test_root_translations(void **state)
{
    (void)state;
    static const mbd_joint_type roots[2] = { MBD_JOINT_FLOATING, MBD_JOINT_FREE };
    for (int jt = 0; jt < 2; jt++)
        for (int turned = 0; turned < 3; turned++) {
            mbd_model *m = mbd_model_create();
            mbd_body_def b = mbd_body_default();
            b.mass = 1.5;
            b.com[0] = 0.1; b.com[1] = -0.2; b.com[2] = 0.05;
            double I[9] = { 0.04, 0.002, -0.001, 0.002, 0.05, 0.003, -0.001, 0.003, 0.06 };
            memcpy(b.inertia, I, sizeof I);
            b.pos[0] = 0.3; b.pos[1] = -0.1; b.pos[2] = 0.2;
            if (turned == 2) {   /* a fixed root first: the floating body is body 1 */
                b.joint = MBD_JOINT_FIXED;
                TU_OK(mbd_model_add_body(m, &b, NULL));
                b.parent = 0;
            }
            b.joint = roots[jt];
            if (turned == 1) {
                b.tait_bryan[0] = 0.3; b.tait_bryan[1] = -0.4; b.tait_bryan[2] = 0.7;
            }
            int root = -1;
            TU_OK(mbd_model_add_body(m, &b, &root));
            memset(b.tait_bryan, 0, sizeof b.tait_bryan);
            b.parent = root;
            b.joint = MBD_JOINT_REVOLUTE;
            b.axis[0] = 0.0; b.axis[1] = 0.6; b.axis[2] = 0.8;
            int arm = -1;
            TU_OK(mbd_model_add_body(m, &b, &arm));
            b.parent = arm;
            b.joint = MBD_JOINT_PRISMATIC;
            b.axis[0] = 1.0; b.axis[1] = 0.0; b.axis[2] = 0.0;
            TU_OK(mbd_model_add_body(m, &b, NULL));
            b.parent = root;   /* a second branch on the root */
            b.joint = MBD_JOINT_REVOLUTE;
            b.axis[0] = 0.0; b.axis[1] = 0.0; b.axis[2] = 1.0;
            TU_OK(mbd_model_add_body(m, &b, NULL));
            b.parent = MBD_WORLD;   /* a second root, floating */
            b.joint = MBD_JOINT_FLOATING;
            int second = -1;
            TU_OK(mbd_model_add_body(m, &b, &second));
            b.parent = second;
            b.joint = MBD_JOINT_REVOLUTE;
            TU_OK(mbd_model_add_body(m, &b, NULL));
            TU_OK(mbd_model_finalize(m));
            char label[64];
            snprintf(label, sizeof label, "%s root, %s", jt ? "free" : "floating",
                     turned == 0 ? "no turn" : turned == 1 ? "turned" : "behind a fixed root");
            check_model(m, 90u + 3u * (unsigned)jt + (unsigned)turned, label);
            mbd_model_free(m);
        }
}

/* One path of DOFs with bodies without DOFs beside it and inside it (fixed leaves on the
 * path's bodies, added before and after the path goes on, and a fixed body the path runs
 * through), on a revolute and on a floating root: a fixed leaf's columns are zero in every
 * row after its carrying DOF, also in the rows of the DOFs of bodies added before it. */
static void test_path_with_fixed_bodies(void **state)
{
    (void)state;
    for (int floating = 0; floating < 2; floating++) {
        mbd_model *m = mbd_model_create();
        mbd_body_def b = mbd_body_default();
        b.mass = 0.8;
        b.com[0] = 0.05; b.com[1] = 0.1; b.com[2] = -0.1;
        double I[9] = { 0.02, 0.001, 0.0, 0.001, 0.03, -0.002, 0.0, -0.002, 0.025 };
        memcpy(b.inertia, I, sizeof I);
        b.pos[0] = 0.2; b.pos[2] = 0.1;
        b.joint = floating ? MBD_JOINT_FLOATING : MBD_JOINT_REVOLUTE;
        b.axis[0] = 0.0; b.axis[1] = 0.0; b.axis[2] = 1.0;
        int last = -1;
        TU_OK(mbd_model_add_body(m, &b, &last));
        const mbd_joint_type path[5] = { MBD_JOINT_FIXED, MBD_JOINT_REVOLUTE,
                                         MBD_JOINT_PRISMATIC, MBD_JOINT_FIXED,
                                         MBD_JOINT_REVOLUTE };
        int first = last;
        for (int k = 0; k < 5; k++) {
            b.parent = last;
            b.joint = path[k];
            b.axis[0] = k % 2 ? 1.0 : 0.0; b.axis[1] = k % 2 ? 0.0 : 1.0; b.axis[2] = 0.0;
            int id = -1;
            TU_OK(mbd_model_add_body(m, &b, &id));
            if (path[k] != MBD_JOINT_FIXED || k == 0) {   /* a fixed leaf on the path so far */
                mbd_body_def leaf = b;
                leaf.parent = k == 0 ? first : id;
                leaf.joint = MBD_JOINT_FIXED;
                TU_OK(mbd_model_add_body(m, &leaf, NULL));
            }
            last = id;
        }
        b.parent = first;   /* a fixed leaf on the first body, after the path has gone on */
        b.joint = MBD_JOINT_FIXED;
        TU_OK(mbd_model_add_body(m, &b, NULL));
        TU_OK(mbd_model_finalize(m));
        check_model(m, 120u + (unsigned)floating, floating ? "path on a floating root"
                                                           : "path on a revolute root");
        mbd_model_free(m);
    }
}

static void test_arm_and_hdrive(void **state)
{
    (void)state;
    mbd_model *m = NULL;
    TU_OK(models_arm7(&m));
    check_model(m, 5u, "arm7");
    mbd_model_free(m);
    hdrive_params p;
    hdrive_default_params(&p);
    TU_OK(hdrive_build_model(&p, &m));
    check_model(m, 6u, "hdrive");
    mbd_model_free(m);
}

static void test_bad_parameters(void **state)
{
    (void)state;
    mbd_model *m = NULL, *m2 = NULL;
    TU_OK(models_arm7(&m));
    double pi[70];
    TU_OK(mbd_model_parameters(m, pi));
    pi[20] = -1.0;   /* body 2's mass */
    assert_int_equal(mbd_model_with_parameters(m, pi, &m2), MBD_ERR_INERTIA);
    assert_null(m2);
    assert_non_null(strstr(mbd_last_message(), "mass"));
    TU_OK(mbd_model_parameters(m, pi));
    pi[14] = -5.0;   /* body 1's I_xx: indefinite */
    assert_true(mbd_model_with_parameters(m, pi, &m2) < 0);
    assert_null(m2);
    pi[14] = NAN;
    assert_int_equal(mbd_model_with_parameters(m, pi, &m2), MBD_ERR_NONFINITE);
    assert_int_equal(mbd_regressor(m, NULL, pi, NULL, NULL, pi, NULL), MBD_ERR_NULL);
    mbd_model_free(m);
}


/* Column c of Y and Y_base against (tau(pi + h e_c) - tau(pi - h e_c)) / 2h and the same of
 * the base wrench, at one state. Linear in pi: compared as differences, 2 h Y e_c against
 * tau+ - tau-, relative to |tau| (the rounding of tau+ and tau-). */
static void check_columns_by_differences(const mbd_model *m, unsigned seed, const char *label)
{
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    const int nv = mbd_model_nv(m), nq = mbd_model_nq(m), np = 10 * mbd_model_body_count(m);
    double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv);
    double *Y = tu_alloc(nv * np), *Yb = tu_alloc(6 * np), *pi = tu_alloc(np);
    double *got = tu_alloc((nv + 6) * np), *want = tu_alloc((nv + 6) * np);
    double *tp = tu_alloc(nv), *tm = tu_alloc(nv), wp[6], wm[6], big = 1.0;
    models_random_state(m, &seed, q, qd, qdd);
    TU_OK(mbd_model_parameters(m, pi));
    TU_OK(mbd_regressor(m, d, q, qd, qdd, Y, Yb));
    for (int c = 0; c < np; c++) {
        const double *blk = pi + 10 * (c / 10);
        double h = 1e-3 * (fabs(pi[c]) + 1e-2 * tu_max_abs(blk, 10)), p0 = pi[c];
        mbd_model *mp = NULL, *mm = NULL;
        /* a step small enough to keep both models physical */
        for (int tries = 0; tries < 8; tries++, h *= 0.1) {
            pi[c] = p0 + h;
            int rp = mbd_model_with_parameters(m, pi, &mp);
            pi[c] = p0 - h;
            int rm = mbd_model_with_parameters(m, pi, &mm);
            pi[c] = p0;
            if (rp >= 0 && rm >= 0)
                break;
            mbd_model_free(mp);
            mbd_model_free(mm);
            mp = mm = NULL;
        }
        assert_non_null(mp);
        assert_non_null(mm);
        mbd_data *dp = mbd_data_create(mp), *dm = mbd_data_create(mm);
        assert_true(mbd_inverse_dynamics(mp, dp, q, qd, qdd, NULL, 0, tp) >= 0);
        TU_OK(mbd_base_wrench(mp, dp, NULL, wp));
        assert_true(mbd_inverse_dynamics(mm, dm, q, qd, qdd, NULL, 0, tm) >= 0);
        TU_OK(mbd_base_wrench(mm, dm, NULL, wm));
        for (int r = 0; r < nv; r++) {
            got[(size_t)r * np + c] = 2.0 * h * Y[(size_t)r * np + c];
            want[(size_t)r * np + c] = tp[r] - tm[r];
            big = fmax(big, fmax(fabs(tp[r]), fabs(tm[r])));
        }
        for (int r = 0; r < 6; r++) {
            got[(size_t)(nv + r) * np + c] = 2.0 * h * Yb[(size_t)r * np + c];
            want[(size_t)(nv + r) * np + c] = wp[r] - wm[r];
            big = fmax(big, fmax(fabs(wp[r]), fabs(wm[r])));
        }
        mbd_data_free(dp);
        mbd_data_free(dm);
        mbd_model_free(mp);
        mbd_model_free(mm);
    }
    char what[160];
    snprintf(what, sizeof what, "Y, Y_base columns by differences %s", label);
    TU_ASSERT_CLOSE(what, got, want, (nv + 6) * np, 1e-12, big);
    free(q); free(qd); free(qdd); free(Y); free(Yb); free(pi); free(got); free(want);
    free(tp); free(tm);
    mbd_data_free(d);
}

static void test_columns_by_differences(void **state)
{
    (void)state;
    mbd_model *m = NULL;
    TU_OK(models_arm7(&m));
    check_columns_by_differences(m, 11u, "arm7");
    mbd_model_free(m);
    hdrive_params p;
    hdrive_default_params(&p);
    TU_OK(hdrive_build_model(&p, &m));
    check_columns_by_differences(m, 12u, "hdrive");
    mbd_model_free(m);
    for (int k = 0; k < tu_case_count(); k += 5) {
        tu_case c;
        mbd_data *d;
        tu_case_build(k, &c, &m, &d);
        mbd_data_free(d);
        check_columns_by_differences(m, c.seed, c.label);
        mbd_model_free(m);
    }
}

/* the AVX2 set's Y and Y_base against the portable set's, where the CPU runs both */
static void test_kernel_sets_agree(void **state)
{
    (void)state;
    if (!tu_internal_avx2_set_runs())
        skip();
    for (int k = 0; k < tu_case_count(); k++) {
        tu_case c;
        mbd_model *m;
        mbd_data *d;
        tu_case_build(k, &c, &m, &d);
        const int nv = mbd_model_nv(m), nq = mbd_model_nq(m), np = 10 * mbd_model_body_count(m);
        double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv);
        double *Y1 = tu_alloc((nv + 6) * np), *Y2 = tu_alloc((nv + 6) * np);
        unsigned seed = c.seed;
        models_random_state(m, &seed, q, qd, qdd);
        tu_internal_set_kernels(m, 1);
        TU_OK(mbd_regressor(m, d, q, qd, qdd, Y1, Y1 + (size_t)nv * np));
        tu_internal_set_kernels(m, 0);
        TU_OK(mbd_regressor(m, d, q, qd, qdd, Y2, Y2 + (size_t)nv * np));
        char what[160];
        snprintf(what, sizeof what, "AVX2 set against portable %s", c.label);
        TU_ASSERT_CLOSE(what, Y1, Y2, (nv + 6) * np, 1e-12, 1.0);
        free(q); free(qd); free(qdd); free(Y1); free(Y2);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

/* outputs that overflow are an error, not infinities (the cheap bound fails, the scan
   finds them) */
static void test_overflow(void **state)
{
    (void)state;
    mbd_model *m = NULL;
    TU_OK(models_arm7(&m));
    mbd_data *d = mbd_data_create(m);
    double q[7] = { 0 }, qd[7], Y[7 * 70];
    for (int k = 0; k < 7; k++)
        qd[k] = 1e160;
    assert_int_equal(mbd_regressor(m, d, q, qd, NULL, Y, NULL), MBD_ERR_NONFINITE);
    assert_non_null(strstr(mbd_last_message(), "mbd_regressor"));
    for (int k = 0; k < 7; k++)
        qd[k] = 1e100;   /* large, finite: the bound fails but the scan passes */
    TU_OK(mbd_regressor(m, d, q, qd, NULL, Y, NULL));
    mbd_data_free(d);
    mbd_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_trees),
        cmocka_unit_test(test_free_joint),
        cmocka_unit_test(test_root_translations),
        cmocka_unit_test(test_path_with_fixed_bodies),
        cmocka_unit_test(test_arm_and_hdrive),
        cmocka_unit_test(test_bad_parameters),
        cmocka_unit_test(test_columns_by_differences),
        cmocka_unit_test(test_kernel_sets_agree),
        cmocka_unit_test(test_overflow),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
