/*
 * test_fast_paths.c - the aligned-joint fast paths against the generic joint code.
 *
 * Revolute and prismatic joints along +-e_x, +-e_y, +-e_z take structured code in the
 * forward step, the projection and the backward pass (libmbd/src/joint.h), and so do
 * placements turned about one coordinate axis (one nonzero Tait-Bryan angle: only one plane
 * turns). Each random tree here is built twice: as drawn, and with every such axis tilted by
 * 1e-30 in a second coordinate and every such placement given a second angle of 1e-30, which
 * the library no longer recognises (so it takes the generic path) while the physics moves by
 * ~1e-30. Every algorithm that runs the forward step must then agree between the two: inverse
 * dynamics, bias forces, joint wrenches, kinematics, energy, and forward dynamics by ABA and
 * by CRBA. The trees mix both signs, plain placements, placements turned about one axis and
 * turned generally, floating and spherical joints anywhere, several roots; floating joints
 * with an unturned placement get one turned by 1e-30 (their own fast path is the AVX2 step
 * of rnea.c). A second test checks that a workspace's history (other algorithms at other
 * states) does not change, to the bit, what inverse dynamics and the poses after it give.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <string.h>

#include "mbd.h"
#include "testutil.h"

#define NB 20
#define TREES 200
#define EXACT 1e-13   /* the same arithmetic up to the order of operations */
#define SOLVED 1e-11  /* forward dynamics: the same, through a linear solve */

static void random_tree(unsigned *s, int n, mbd_body_def *def)
{
    for (int i = 0; i < n; i++) {
        mbd_body_def b = mbd_body_default();
        b.parent = i == 0 || tu_uniform_int(s, 6) == 0 ? MBD_WORLD : tu_uniform_int(s, i);
        int r = tu_uniform_int(s, 10);
        b.joint = r < 4 ? MBD_JOINT_REVOLUTE : r < 8 ? MBD_JOINT_PRISMATIC
                : r < 9 ? MBD_JOINT_FLOATING : MBD_JOINT_SPHERICAL;
        memset(b.axis, 0, sizeof b.axis);
        b.axis[tu_uniform_int(s, 3)] = tu_uniform(s, 0.5, 3.0) * (tu_uniform_int(s, 2) ? 1 : -1);
        tu_uniform_vec(s, b.pos, 3, -1.0, 1.0);
        tu_uniform_vec(s, b.com, 3, -0.3, 0.3);
        int turn = tu_uniform_int(s, 3);   /* placement: none, about one axis, any */
        if (turn == 1)
            b.tait_bryan[tu_uniform_int(s, 3)] = tu_uniform(s, -3.0, 3.0);
        else if (turn == 2)
            tu_uniform_vec(s, b.tait_bryan, 3, -3.0, 3.0);
        b.mass = tu_uniform(s, 0.5, 3.0);
        double x = tu_uniform(s, 0.1, 1), y = tu_uniform(s, 0.1, 1), z = tu_uniform(s, 0.1, 1);
        const double I[9] = { x + y, 0.01, -0.02, 0.01, y + z, 0.03, -0.02, 0.03, x + z };
        memcpy(b.inertia, I, sizeof I);
        def[i] = b;
    }
}

static mbd_model *build(const mbd_body_def *def, int n, const double g[3], int tilt)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    assert_int_equal(mbd_model_set_gravity(m, g), MBD_OK);
    for (int i = 0; i < n; i++) {
        mbd_body_def b = def[i];
        if (tilt && (b.joint == MBD_JOINT_REVOLUTE || b.joint == MBD_JOINT_PRISMATIC)) {
            int k = b.axis[0] != 0.0 ? 0 : b.axis[1] != 0.0 ? 1 : 2;
            b.axis[(k + 1) % 3] = 1e-30;
        }
        /* a floating joint with an unturned placement takes its own vector step in AVX2
           builds: a placement turned by 1e-30 sends it down the generic path */
        if (tilt && b.joint == MBD_JOINT_FLOATING && b.tait_bryan[0] == 0.0 &&
            b.tait_bryan[1] == 0.0 && b.tait_bryan[2] == 0.0)
            b.tait_bryan[0] = 1e-30;
        /* a placement turned about one axis becomes a general one */
        int turned = 0;
        for (int k = 0; k < 3; k++)
            turned += b.tait_bryan[k] != 0.0;
        for (int k = 0; tilt && turned == 1 && k < 3; k++)
            if (b.tait_bryan[k] == 0.0) {
                b.tait_bryan[k] = 1e-30;
                break;
            }
        assert_true(mbd_model_add_body(m, &b, NULL) >= 0);
    }
    assert_int_equal(mbd_model_finalize(m), MBD_OK);
    return m;
}

enum { ID, BIAS, WRENCH, VEL, ACC, ENERGY, ABA, CRBA, NOUT };

/* everything the two builds must agree on, for one state */
static void evaluate(const mbd_model *m, const double *q, const double *qd, const double *qdd,
                     double out[NOUT][6 * NB])
{
    mbd_data *d = mbd_data_create(m);
    int n = mbd_model_body_count(m);
    assert_non_null(d);
    assert_int_equal(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, out[ID]), MBD_OK);
    for (int i = 0; i < n; i++)
        assert_int_equal(mbd_joint_wrench(m, d, i, MBD_AXES_WORLD, NULL, out[WRENCH] + 6 * i),
                         MBD_OK);
    assert_int_equal(mbd_bias_forces(m, d, q, qd, out[BIAS]), MBD_OK);
    assert_int_equal(mbd_kinematics(m, d, q, qd, qdd), MBD_OK);
    for (int i = 0; i < n; i++) {
        assert_int_equal(mbd_body_velocity(m, d, i, MBD_AXES_WORLD, out[VEL] + 6 * i), MBD_OK);
        assert_int_equal(mbd_body_acceleration(m, d, i, MBD_AXES_WORLD, out[ACC] + 6 * i),
                         MBD_OK);
    }
    assert_int_equal(mbd_energy(m, d, q, qd, out[ENERGY], out[ENERGY] + 1), MBD_OK);
    /* tau = qdd itself as the applied force: any value does */
    assert_int_equal(mbd_forward_dynamics(m, d, q, qd, qdd, NULL, 0, out[ABA]), MBD_OK);
    assert_int_equal(mbd_forward_dynamics_crba(m, d, q, qd, qdd, NULL, 0, out[CRBA]), MBD_OK);
    mbd_data_free(d);
}

static void test_aligned_equals_generic(void **state)
{
    (void)state;
    static const char *label[NOUT] = { "fast vs generic: inverse dynamics",
        "fast vs generic: bias forces", "fast vs generic: joint wrenches",
        "fast vs generic: body velocities", "fast vs generic: body accelerations",
        "fast vs generic: energy", "fast vs generic: ABA", "fast vs generic: CRBA + LDL" };
    unsigned s = 2026;
    for (int t = 0; t < TREES; t++) {
        mbd_body_def def[NB];
        int n = 2 + tu_uniform_int(&s, NB - 1);
        double g[3] = { tu_uniform(&s, -3, 3), tu_uniform(&s, -3, 3), -9.81 };
        random_tree(&s, n, def);
        mbd_model *fast = build(def, n, g, 0), *generic = build(def, n, g, 1);
        int nq = mbd_model_nq(fast), nv = mbd_model_nv(fast);
        double q[7 * NB], qd[6 * NB], qdd[6 * NB];
        tu_uniform_vec(&s, q, nq, -3.0, 3.0);
        tu_uniform_vec(&s, qd, nv, -2.0, 2.0);
        tu_uniform_vec(&s, qdd, nv, -2.0, 2.0);
        static double a[NOUT][6 * NB], b[NOUT][6 * NB];
        evaluate(fast, q, qd, qdd, a);
        evaluate(generic, q, qd, qdd, b);
        const int len[NOUT] = { nv, nv, 6 * n, 6 * n, 6 * n, 2, nv, nv };
        for (int k = 0; k < NOUT; k++)
            assert_true(tu_close(label[k], a[k], b[k], len[k], k >= ABA ? SOLVED : EXACT, 1.0));
        mbd_model_free(fast);
        mbd_model_free(generic);
    }
    tu_print_margins();
}

/* inverse dynamics and the world poses it leaves, from a fresh workspace and from one that
 * ran the other algorithms first at other states (the aligned joints' steps write only the
 * entries of X that depend on q, so every other writer must leave the rest as they were) */
static void id_and_poses(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                         const double *qdd, double *out)
{
    int n = mbd_model_body_count(m), nv = mbd_model_nv(m);
    assert_int_equal(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, out), MBD_OK);
    for (int i = 0; i < n; i++) {
        double *o = out + nv + 18 * i;
        assert_int_equal(mbd_joint_wrench(m, d, i, MBD_AXES_WORLD, NULL, o), MBD_OK);
        assert_int_equal(mbd_body_pose(m, d, i, o + 6, o + 15), MBD_OK);
    }
}

static void test_workspace_history_does_not_matter(void **state)
{
    (void)state;
    unsigned s = 77;
    for (int t = 0; t < TREES; t++) {
        mbd_body_def def[NB];
        int n = 2 + tu_uniform_int(&s, NB - 1);
        double g[3] = { 0.0, 0.0, -9.81 };
        random_tree(&s, n, def);
        mbd_model *m = build(def, n, g, 0);
        int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
        double q[7 * NB], qd[6 * NB], qdd[6 * NB], q2[7 * NB], out[6 * NB];
        static double M[36 * NB * NB], fresh[6 * NB + 18 * NB], used[6 * NB + 18 * NB];
        tu_uniform_vec(&s, q, nq, -3.0, 3.0);
        tu_uniform_vec(&s, q2, nq, -3.0, 3.0);
        tu_uniform_vec(&s, qd, nv, -2.0, 2.0);
        tu_uniform_vec(&s, qdd, nv, -2.0, 2.0);
        mbd_data *d1 = mbd_data_create(m), *d2 = mbd_data_create(m);
        assert_non_null(d1);
        assert_non_null(d2);
        id_and_poses(m, d1, q, qd, qdd, fresh);
        assert_int_equal(mbd_mass_matrix(m, d2, q2, M), MBD_OK);
        assert_int_equal(mbd_forward_dynamics(m, d2, q2, qd, qdd, NULL, 0, out), MBD_OK);
        assert_int_equal(mbd_kinematics(m, d2, q2, qd, qdd), MBD_OK);
        assert_int_equal(mbd_mass_matrix(m, d2, q, M), MBD_OK);
        id_and_poses(m, d2, q, qd, qdd, used);
        /* the same to the bit */
        assert_memory_equal(fresh, used, (size_t)(nv + 18 * n) * sizeof(double));
        mbd_data_free(d1);
        mbd_data_free(d2);
        mbd_model_free(m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_aligned_equals_generic),
        cmocka_unit_test(test_workspace_history_does_not_matter),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
