/*
 * test_frames.c - named frames: adding and finding them, their placement, their world pose
 * against the body pose composed by hand, the errors, and the URDF loader's frames of merged
 * links against the same links loaded as bodies (merge_fixed off).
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
#include "models/models.h"
#include "testutil.h"

static void model_dir(char *dir, size_t size)
{
    const char *f = __FILE__;
    const char *slash = strrchr(f, '/');
    size_t n = slash ? (size_t)(slash - f + 1) : 0;
    snprintf(dir, size, "%.*smodels", (int)n, f);
}

static void test_add_find(void **state)
{
    (void)state;
    mbd_model *m = NULL;
    assert_int_equal(models_random_tree(4, 11u, 1 << MBD_JOINT_REVOLUTE, 0, &m), MBD_OK);
    /* models_random_tree finalises: frames go on a model being built */
    int id = -1;
    const double pos[3] = { 0.1, 0.2, 0.3 }, tb[3] = { 0.3, -0.4, 1.1 };
    assert_int_equal(mbd_model_add_frame(m, 0, pos, tb, "tcp", &id), MBD_ERR_MISUSE);
    mbd_model_free(m);

    m = mbd_model_create();
    mbd_body_def b = mbd_body_default();
    b.joint = MBD_JOINT_REVOLUTE;
    b.mass = 1.0;
    b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.1;
    b.name = "link";
    TU_OK(mbd_model_add_body(m, &b, NULL));
    assert_int_equal(mbd_model_frame_count(m), 0);
    assert_int_equal(mbd_model_find_frame(m, "tcp"), -1);
    TU_OK(mbd_model_add_frame(m, 0, pos, tb, "tcp", &id));
    assert_int_equal(id, 0);
    TU_OK(mbd_model_add_frame(m, MBD_WORLD, pos, NULL, NULL, &id));
    assert_int_equal(id, 1);
    assert_string_equal(mbd_frame_name(m, 1), "frame1");
    /* errors: a taken name, a body that does not exist, NaN, empty name */
    assert_int_equal(mbd_model_add_frame(m, 0, NULL, NULL, "tcp", NULL), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "tcp"));
    assert_int_equal(mbd_model_add_frame(m, 1, NULL, NULL, "x", NULL), MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_model_add_frame(m, -2, NULL, NULL, "x", NULL), MBD_ERR_ARGUMENT);
    double bad[3] = { 0.0, NAN, 0.0 };
    assert_int_equal(mbd_model_add_frame(m, 0, bad, NULL, "x", NULL), MBD_ERR_NONFINITE);
    assert_int_equal(mbd_model_add_frame(m, 0, NULL, bad, "x", NULL), MBD_ERR_NONFINITE);
    assert_int_equal(mbd_model_add_frame(m, 0, NULL, NULL, "", NULL), MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_model_add_frame(NULL, 0, NULL, NULL, "x", NULL), MBD_ERR_NULL);
    assert_int_equal(mbd_model_frame_count(m), 2);
    TU_OK(mbd_model_finalize(m));
    assert_int_equal(mbd_model_add_frame(m, 0, NULL, NULL, "late", NULL), MBD_ERR_MISUSE);

    assert_int_equal(mbd_model_find_frame(m, "tcp"), 0);
    assert_int_equal(mbd_model_find_frame(m, "frame1"), 1);
    assert_int_equal(mbd_model_find_frame(m, "link"), -1);   /* bodies are not frames */
    assert_int_equal(mbd_frame_body(m, 0), 0);
    assert_int_equal(mbd_frame_body(m, 1), MBD_WORLD);
    assert_int_equal(mbd_frame_body(m, 2), -2);
    assert_null(mbd_frame_name(m, -1));
    double R[9], p[3], Rh[9];
    TU_OK(mbd_frame_placement(m, 0, R, p));
    tu_tait_bryan(Rh, tb[0], tb[1], tb[2]);
    TU_ASSERT_CLOSE("placement R", R, Rh, 9, 1e-15, 1.0);
    TU_ASSERT_CLOSE("placement p", p, pos, 3, 0.0, 1.0);
    assert_int_equal(mbd_frame_placement(m, 5, R, p), MBD_ERR_ARGUMENT);

    /* world pose = body pose composed with the placement, by hand */
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    assert_int_equal(mbd_frame_pose(m, d, 0, R, p), MBD_ERR_MISUSE);   /* no q yet */
    const double q[1] = { 0.7 };
    TU_OK(mbd_kinematics(m, d, q, NULL, NULL));
    TU_OK(mbd_frame_pose(m, d, 0, R, p));
    double Rz[9], Rw[9], pw[3];
    tu_rot_z(Rz, 0.7);
    tu_mat3_mul(Rw, Rz, Rh);
    tu_mat3_vec(pw, Rz, pos);
    TU_ASSERT_CLOSE("frame R", R, Rw, 9, 1e-15, 1.0);
    TU_ASSERT_CLOSE("frame p", p, pw, 3, 1e-15, 1.0);
    TU_OK(mbd_frame_pose(m, d, 1, R, p));   /* the world frame does not move */
    TU_ASSERT_CLOSE("world frame p", p, pos, 3, 0.0, 1.0);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* every merged link of hyq is a frame; its pose equals the link's body pose when the same
 * file is loaded without merging */
static void test_urdf_merged_links(void **state)
{
    (void)state;
    char dir[512], path[600];
    model_dir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/hyq_no_sensors.urdf", dir);
    mbd_urdf_options opt = mbd_urdf_default_options();
    opt.floating_base = 1;
    mbd_model *merged = NULL, *plain = NULL;
    TU_OK(mbd_urdf_load_file(path, &opt, &merged));
    opt.merge_fixed = 0;
    TU_OK(mbd_urdf_load_file(path, &opt, &plain));
    assert_int_equal(mbd_model_nv(merged), mbd_model_nv(plain));
    int nb_m = mbd_model_body_count(merged), nb_p = mbd_model_body_count(plain);
    assert_int_equal(mbd_model_frame_count(merged), nb_p - nb_m);
    assert_int_equal(mbd_model_frame_count(plain), 0);
    const char *feet[] = { "lf_foot", "rf_foot", "lh_foot", "rh_foot", "trunk_imu" };
    for (int k = 0; k < 5; k++) {
        assert_int_equal(mbd_model_find_body(merged, feet[k]), -1);
        assert_true(mbd_model_find_frame(merged, feet[k]) >= 0);
    }
    mbd_data *dm = mbd_data_create(merged), *dp = mbd_data_create(plain);
    assert_non_null(dm);
    assert_non_null(dp);
    int nq = mbd_model_nq(merged);
    double q[64], qp[64];
    assert_true(nq <= 64);
    unsigned seed = 5u;
    models_random_state(merged, &seed, q, NULL, NULL);
    /* the same coordinates by name */
    for (int i = 0; i < nq; i++) {
        int found = -1;
        for (int j = 0; j < nq; j++)
            if (strcmp(mbd_model_q_name(merged, i), mbd_model_q_name(plain, j)) == 0)
                found = j;
        assert_true(found >= 0);
        qp[found] = q[i];
    }
    TU_OK(mbd_kinematics(merged, dm, q, NULL, NULL));
    TU_OK(mbd_kinematics(plain, dp, qp, NULL, NULL));
    for (int f = 0; f < mbd_model_frame_count(merged); f++) {
        const char *name = mbd_frame_name(merged, f);
        int b = mbd_model_find_body(plain, name);
        assert_true(b >= 0);
        double R[9], p[3], Rb[9], pb[3];
        TU_OK(mbd_frame_pose(merged, dm, f, R, p));
        TU_OK(mbd_body_pose(plain, dp, b, Rb, pb));
        TU_ASSERT_CLOSE(name, R, Rb, 9, 1e-13, 1.0);
        TU_ASSERT_CLOSE(name, p, pb, 3, 1e-13, 1.0);
    }
    mbd_data_free(dm);
    mbd_data_free(dp);
    mbd_model_free(merged);
    mbd_model_free(plain);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_add_find),
        cmocka_unit_test(test_urdf_merged_links),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
