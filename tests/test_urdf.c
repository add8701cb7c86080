/*
 * test_urdf.c - the URDF loader (libmbd/src/urdf_parse.c, urdf_build.c; docs/urdf.md).
 *
 * Independent references: masses and DOF counts of the real models come from a tiny string
 * scanner written here, not from the loader; hand-written URDFs are compared with the same
 * trees built through mbd.h (M(q) and inverse dynamics on random states); rpy conventions
 * with rotation matrices multiplied out here; fixed-joint merging against the unmerged tree.
 * Fuzz-style cases (truncated and corrupted files) must fail cleanly or load; the suite runs
 * under ASan in `make sanitize`, which catches leaks and bad accesses.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <dirent.h>
#include <sys/wait.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd.h"
#include "mbd_urdf.h"
#include "testutil.h"

/* ---- files ------------------------------------------------------------------------------- */

/* tests/models next to this source file (the tests run from the repository root) */
static void model_dir(char *dir, size_t size)
{
    const char *f = __FILE__;
    const char *slash = strrchr(f, '/');
    size_t n = slash ? (size_t)(slash - f + 1) : 0;
    snprintf(dir, size, "%.*smodels", (int)n, f);
}

#define MAX_MODELS 32
static char model_path[MAX_MODELS][1024];
static int nmodels;

static void find_models(void)
{
    char dir[400];
    model_dir(dir, sizeof dir);
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *e;
    nmodels = 0;
    while ((e = readdir(d)) && nmodels < MAX_MODELS) {
        size_t n = strlen(e->d_name);
        if (n > 5 && strcmp(e->d_name + n - 5, ".urdf") == 0)
            snprintf(model_path[nmodels++], sizeof model_path[0], "%s/%s", dir, e->d_name);
    }
    closedir(d);
    assert_true(nmodels >= 6);
}

/* ---- an independent scan of a URDF: sum of <mass value>, DOFs by joint type ---------------- */

static void strip_comments(char *s)
{
    char *p;
    while ((p = strstr(s, "<!--"))) {
        char *e = strstr(p, "-->");
        size_t n = e ? (size_t)(e + 3 - p) : strlen(p);
        memset(p, ' ', n);
    }
}

/* value of attribute name inside the tag starting at tag (up to '>'), copied to out */
static int tag_attr(const char *tag, const char *name, char *out, size_t size)
{
    const char *end = strchr(tag, '>');
    size_t k = strlen(name);
    for (const char *p = tag; p && p < end; p++) {
        if (strncmp(p, name, k) == 0 && (p[-1] == ' ' || p[-1] == '\n' || p[-1] == '\t')) {
            const char *q = p + k;
            while (*q == ' ')
                q++;
            if (*q != '=')
                continue;
            q++;
            while (*q == ' ')
                q++;
            char quote = *q++;
            const char *z = strchr(q, quote);
            snprintf(out, size, "%.*s", (int)(z - q), q);
            return 1;
        }
    }
    return 0;
}

static void scan_model(const char *path, double *mass, int *dofs, int *movable)
{
    size_t len;
    char *s = tu_read_file(path, &len);
    strip_comments(s);
    char v[128];
    *mass = 0.0;
    for (char *p = s; (p = strstr(p, "<mass")); p++) {
        assert_true(tag_attr(p, "value", v, sizeof v));
        *mass += strtod(v, NULL);
    }
    *dofs = *movable = 0;
    for (char *p = s; (p = strstr(p, "<joint")); p++) {
        if (!tag_attr(p, "type", v, sizeof v))
            continue;   /* <joint name=...> of a <transmission> */
        int n = strcmp(v, "fixed") == 0 ? 0 : strcmp(v, "floating") == 0 ? 6
              : strcmp(v, "planar") == 0 ? 3 : 1;
        *dofs += n;
        *movable += n > 0;
    }
    /* a <mimic> joint is coupled to its primary: no DOF of its own (it is still a body) */
    for (char *p = s; (p = strstr(p, "<mimic")); p++)
        (*dofs)--;
    free(s);
}

/* ---- helpers ------------------------------------------------------------------------------ */

static mbd_model *load_text(const char *xml, const mbd_urdf_options *o, int expect_ok)
{
    mbd_model *m = (mbd_model *)1;
    int rc = mbd_urdf_load_string(xml, strlen(xml), o, &m);
    if (expect_ok) {
        if (rc < 0)
            printf("load failed: %s: %s\n", mbd_status_name(rc), mbd_last_message());
        assert_true(rc >= 0);
        assert_non_null(m);
    }
    return m;
}

/* M(q) and tau = ID(q, qd, qdd) of two models with the same coordinates agree at random states */
static void compare_dynamics(const char *what, mbd_model *a, mbd_model *b, unsigned seed,
                             int trials, double rtol)
{
    int nv = mbd_model_nv(a);
    assert_int_equal(nv, mbd_model_nv(b));
    assert_int_equal(mbd_model_nq(a), mbd_model_nq(b));
    int nq = mbd_model_nq(a);
    mbd_data *da = mbd_data_create(a), *db = mbd_data_create(b);
    assert_non_null(da);
    assert_non_null(db);
    double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv);
    double *Ma = tu_alloc(nv * nv), *Mb = tu_alloc(nv * nv), *ta = tu_alloc(nv), *tb = tu_alloc(nv);
    char label[96];
    for (int t = 0; t < trials; t++) {
        tu_uniform_vec(&seed, q, nq, -1.2, 1.2);
        tu_uniform_vec(&seed, qd, nv, -2.0, 2.0);
        tu_uniform_vec(&seed, qdd, nv, -3.0, 3.0);
        TU_OK(mbd_mass_matrix(a, da, q, Ma));
        TU_OK(mbd_mass_matrix(b, db, q, Mb));
        snprintf(label, sizeof label, "%s M", what);
        TU_ASSERT_CLOSE(label, Ma, Mb, nv * nv, rtol, 1e-300);
        TU_OK(mbd_inverse_dynamics(a, da, q, qd, qdd, NULL, 0, ta));
        TU_OK(mbd_inverse_dynamics(b, db, q, qd, qdd, NULL, 0, tb));
        snprintf(label, sizeof label, "%s ID", what);
        TU_ASSERT_CLOSE(label, ta, tb, nv, rtol, 1e-300);
    }
    free(q); free(qd); free(qdd); free(Ma); free(Mb); free(ta); free(tb);
    mbd_data_free(da);
    mbd_data_free(db);
}

static void mat3_transpose(double out[9], const double A[9])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[3 * j + i] = A[3 * i + j];
}

/* R diag(d) R^T plus symmetric off-diagonals: I given in a frame rotated by R */
static void rotate_inertia(double out[9], const double R[9], const double I[9])
{
    double T[9], Rt[9];
    tu_mat3_mul(T, R, I);
    mat3_transpose(Rt, R);
    tu_mat3_mul(out, T, Rt);
}

/* Tait-Bryan angles of R = Rx(theta) Ry(psi) Rz(phi), away from gimbal lock, written out here:
   R[0][2] = sin psi, R[1][2] = -sin theta cos psi, R[2][2] = cos theta cos psi,
   R[0][1] = -cos psi sin phi, R[0][0] = cos psi cos phi */
static void tait_bryan_of(double tb[3], const double R[9])
{
    tb[1] = asin(R[2]);
    tb[0] = atan2(-R[5], R[8]);
    tb[2] = atan2(-R[1], R[0]);
}

static void rpy_matrix(double R[9], double roll, double pitch, double yaw)
{
    double X[9], Y[9], Z[9], T[9];
    tu_rot_x(X, roll);
    tu_rot_y(Y, pitch);
    tu_rot_z(Z, yaw);
    tu_mat3_mul(T, Y, X);
    tu_mat3_mul(R, Z, T);
}

/* ---- every model in tests/models loads, with the scanned masses and DOF counts ------------- */

static void test_models_load(void **state)
{
    (void)state;
    find_models();
    for (int i = 0; i < nmodels; i++) {
        double mass;
        int dofs, movable;
        scan_model(model_path[i], &mass, &dofs, &movable);
        for (int fb = 0; fb < 2; fb++)
            for (int merge = 0; merge < 2; merge++) {
                mbd_urdf_options o = mbd_urdf_default_options();
                o.floating_base = fb;
                o.merge_fixed = merge;
                mbd_model *m = (mbd_model *)1;
                int rc = mbd_urdf_load_file(model_path[i], &o, &m);
                if (rc < 0)
                    printf("%s: %s\n", model_path[i], mbd_last_message());
                assert_true(rc == MBD_OK || rc == MBD_WARNING);
                assert_non_null(m);
                assert_int_equal(mbd_model_nv(m), dofs + 6 * fb);
                assert_int_equal(mbd_model_nq(m), dofs + 6 * fb);
                assert_true(fabs(mbd_model_total_mass(m) - mass) <= 1e-12 * mass);
                /* one body per moving joint (and the root), more when fixed links stay */
                if (merge && !fb)
                    assert_true(mbd_model_body_count(m) <= movable + 1);
                /* the warnings agree with the status */
                assert_int_equal(rc == MBD_WARNING, mbd_model_warning_count(m) > 0);
                mbd_model_free(m);
            }
    }
}

/* hyq's feet and base_link break the triangle inequality, trunk_imu is a point mass: each
   warned about by name, also when merged away; strict mode rejects the file */
static void test_hyq_warnings(void **state)
{
    (void)state;
    char dir[400], path[512];
    model_dir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/hyq_no_sensors.urdf", dir);
    static const char *bad[] = { "'base_link'", "'lf_foot'", "'rf_foot'", "'lh_foot'",
                                 "'rh_foot'", "'trunk_imu'" };
    for (int merge = 0; merge < 2; merge++) {
        mbd_urdf_options o = mbd_urdf_default_options();
        o.merge_fixed = merge;
        mbd_model *m;
        assert_int_equal(mbd_urdf_load_file(path, &o, &m), MBD_WARNING);
        const char *w = mbd_model_warnings(m);
        for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
            if (!strstr(w, bad[k]))
                printf("no warning for %s in:\n%s", bad[k], w);
            assert_non_null(strstr(w, bad[k]));
        }
        assert_non_null(strstr(w, "triangle"));
        assert_non_null(strstr(w, "point mass"));
        mbd_model_free(m);
        o.strict = 1;
        m = (mbd_model *)1;
        assert_int_equal(mbd_urdf_load_file(path, &o, &m), MBD_ERR_INERTIA);
        assert_null(m);
        assert_non_null(strstr(mbd_last_message(), "hyq_no_sensors.urdf:"));
    }
    /* without merging, panda's massless links are warned about; merged away they are fine
       (its one warning: the mimic finger) */
    snprintf(path, sizeof path, "%s/panda.urdf", dir);
    mbd_urdf_options o = mbd_urdf_default_options();
    mbd_model *m;
    assert_int_equal(mbd_urdf_load_file(path, &o, &m), MBD_WARNING);
    assert_int_equal(mbd_model_warning_count(m), 1);
    assert_non_null(strstr(mbd_model_warnings(m), "'panda_finger_joint2'"));
    assert_non_null(strstr(mbd_model_warnings(m), "coupled to joint 'panda_finger_joint1'"));
    mbd_model_free(m);
    o.merge_fixed = 0;
    assert_int_equal(mbd_urdf_load_file(path, &o, &m), MBD_WARNING);
    assert_non_null(strstr(mbd_model_warnings(m), "'panda_link8'"));
    assert_non_null(strstr(mbd_model_warnings(m), "massless"));
    mbd_model_free(m);
}

/* ---- a hand-written URDF equals the same tree built in C --------------------------------- */

static const char *hand_urdf =
    "<?xml version=\"1.0\"?>\n"
    "<robot name=\"hand\">\n"
    "  <link name=\"base\">\n"
    "    <inertial><origin xyz=\"0.1 0 0.05\" rpy=\"0 0 0\"/><mass value=\"2.0\"/>\n"
    "      <inertia ixx=\"0.02\" ixy=\"0.001\" ixz=\"0\" iyy=\"0.03\" iyz=\"0.002\" izz=\"0.04\"/></inertial>\n"
    "    <visual><geometry><mesh filename=\"x.stl\"/></geometry></visual>\n"
    "  </link>\n"
    "  <link name=\"arm\">\n"
    "    <inertial><origin xyz=\"0.2 0.01 -0.03\" rpy=\"0 0 0.5\"/><mass value=\"1.5\"/>\n"
    "      <inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.05\" iyz=\"0\" izz=\"0.055\"/></inertial>\n"
    "  </link>\n"
    "  <joint name=\"shoulder\" type=\"revolute\">\n"
    "    <origin xyz=\"0.1 0.2 0.3\" rpy=\"0 0 1.2\"/>\n"
    "    <parent link=\"base\"/><child link=\"arm\"/>\n"
    "    <axis xyz=\"0 1 0\"/>\n"
    "    <limit lower=\"-1.5\" upper=\"2.0\" effort=\"30\" velocity=\"3\"/>\n"
    "    <dynamics damping=\"0.7\" friction=\"0.2\"/>\n"
    "  </joint>\n"
    "  <gazebo reference=\"arm\"><joint name=\"not_a_joint\"/><link name=\"nor_a_link\"/></gazebo>\n"
    "  <link name=\"slider\">\n"
    "    <inertial><origin xyz=\"0 0.05 0\" rpy=\"0.7 0 0\"/><mass value=\"0.8\"/>\n"
    "      <inertia ixx=\"0.003\" ixy=\"0.0001\" ixz=\"0.0002\" iyy=\"0.004\" iyz=\"0.0003\" izz=\"0.005\"/></inertial>\n"
    "  </link>\n"
    "  <joint name=\"slide\" type=\"prismatic\">\n"
    "    <origin xyz=\"0.4 0 0\" rpy=\"0.7 0 0\"/>\n"
    "    <parent link=\"arm\"/><child link=\"slider\"/>\n"
    "    <axis xyz=\"1 0 0\"/><limit lower=\"0\" upper=\"0.5\" effort=\"100\" velocity=\"1\"/>\n"
    "  </joint>\n"
    "  <link name=\"tool\">\n"
    "    <inertial><origin xyz=\"0.02 0 0.01\"/><mass value=\"0.3\"/>\n"
    "      <inertia ixx=\"0.0004\" ixy=\"0\" ixz=\"0\" iyy=\"0.0005\" iyz=\"0\" izz=\"0.0006\"/></inertial>\n"
    "  </link>\n"
    "  <joint name=\"tool_mount\" type=\"fixed\">\n"
    "    <origin xyz=\"0.1 0.02 0\" rpy=\"0 0.4 0\"/><parent link=\"slider\"/><child link=\"tool\"/>\n"
    "  </joint>\n"
    "  <link name=\"wheel\">\n"
    "    <inertial><origin xyz=\"0.01 0.02 0.03\"/><mass value=\"0.5\"/>\n"
    "      <inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.0015\"/></inertial>\n"
    "  </link>\n"
    "  <joint name=\"spin\" type=\"continuous\">\n"
    "    <origin xyz=\"0 0 0.1\" rpy=\"0 0.4 0\"/><parent link=\"tool\"/><child link=\"wheel\"/>\n"
    "    <axis xyz=\"0 0 2\"/><limit effort=\"5\" velocity=\"20\"/>\n"
    "  </joint>\n"
    "  <transmission name=\"t\"><joint name=\"spin\"><hardwareInterface>x</hardwareInterface></joint></transmission>\n"
    "</robot>\n";

static int add(mbd_model *m, const char *name, int parent, mbd_joint_type type, double ax,
               double ay, double az, const double pos[3], const double tb[3], double mass,
               const double com[3], const double I[9])
{
    mbd_body_def d = mbd_body_default();
    d.name = name;
    d.parent = parent;
    d.joint = type;
    d.axis[0] = ax; d.axis[1] = ay; d.axis[2] = az;
    memcpy(d.pos, pos, sizeof d.pos);
    memcpy(d.tait_bryan, tb, sizeof d.tait_bryan);
    d.mass = mass;
    memcpy(d.com, com, sizeof d.com);
    memcpy(d.inertia, I, sizeof d.inertia);
    int id = -1;
    TU_OK(mbd_model_add_body(m, &d, &id));
    return id;
}

/* the hand URDF in C, the fixed joint as a fixed body (no merging), inertial frames rotated
   here: R I R^T with R from the single-axis rpy of each <inertial> */
static mbd_model *hand_in_c(void)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    double R[9], I[9];
    double Ib[9] = { 0.02, 0.001, 0, 0.001, 0.03, 0.002, 0, 0.002, 0.04 };
    double zero[3] = { 0, 0, 0 };
    int base = add(m, "base", MBD_WORLD, MBD_JOINT_FIXED, 0, 0, 1, zero, zero, 2.0,
                   (double[3]){ 0.1, 0, 0.05 }, Ib);
    double Ia[9] = { 0.01, 0, 0, 0, 0.05, 0, 0, 0, 0.055 };
    tu_rot_z(R, 0.5);
    rotate_inertia(I, R, Ia);
    int arm = add(m, "arm", base, MBD_JOINT_REVOLUTE, 0, 1, 0, (double[3]){ 0.1, 0.2, 0.3 },
                  (double[3]){ 0, 0, 1.2 }, 1.5, (double[3]){ 0.2, 0.01, -0.03 }, I);
    double Is[9] = { 0.003, 0.0001, 0.0002, 0.0001, 0.004, 0.0003, 0.0002, 0.0003, 0.005 };
    tu_rot_x(R, 0.7);
    rotate_inertia(I, R, Is);
    int slider = add(m, "slider", arm, MBD_JOINT_PRISMATIC, 1, 0, 0, (double[3]){ 0.4, 0, 0 },
                     (double[3]){ 0.7, 0, 0 }, 0.8, (double[3]){ 0, 0.05, 0 }, I);
    double It[9] = { 0.0004, 0, 0, 0, 0.0005, 0, 0, 0, 0.0006 };
    int tool = add(m, "tool", slider, MBD_JOINT_FIXED, 0, 0, 1, (double[3]){ 0.1, 0.02, 0 },
                   (double[3]){ 0, 0.4, 0 }, 0.3, (double[3]){ 0.02, 0, 0.01 }, It);
    double Iw[9] = { 0.001, 0, 0, 0, 0.001, 0, 0, 0, 0.0015 };
    add(m, "wheel", tool, MBD_JOINT_REVOLUTE, 0, 0, 1, (double[3]){ 0, 0, 0.1 },
        (double[3]){ 0, 0.4, 0 }, 0.5, (double[3]){ 0.01, 0.02, 0.03 }, Iw);
    TU_OK(mbd_model_finalize(m));
    return m;
}

static void test_hand_written(void **state)
{
    (void)state;
    mbd_model *c = hand_in_c();
    for (int merge = 0; merge < 2; merge++) {
        mbd_urdf_options o = mbd_urdf_default_options();
        o.merge_fixed = merge;
        mbd_model *u = load_text(hand_urdf, &o, 1);
        assert_int_equal(mbd_model_warning_count(u), 0);
        assert_int_equal(mbd_model_body_count(u), merge ? 4 : 5);
        assert_int_equal(mbd_model_find_body(u, "tool") >= 0, !merge);
        assert_true(fabs(mbd_model_total_mass(u) - 5.1) < 1e-14);
        assert_int_equal(mbd_model_nv(u), 3);
        assert_string_equal(mbd_model_dof_name(u, 0), "shoulder");
        assert_string_equal(mbd_model_dof_name(u, 1), "slide");
        assert_string_equal(mbd_model_dof_name(u, 2), "spin");
        compare_dynamics(merge ? "hand merged" : "hand unmerged", u, c, 11u + (unsigned)merge,
                         20, 1e-12);

        /* <limit> and <dynamics> are kept */
        mbd_body_def d;
        TU_OK(mbd_body_def_get(u, mbd_model_find_body(u, "arm"), &d));
        assert_int_equal(d.joint, MBD_JOINT_REVOLUTE);
        assert_true(d.has_limits);
        assert_true(d.lower == -1.5 && d.upper == 2.0 && d.effort == 30.0 && d.velocity == 3.0);
        assert_true(d.damping == 0.7 && d.friction == 0.2);
        TU_OK(mbd_body_def_get(u, mbd_model_find_body(u, "slider"), &d));
        assert_int_equal(d.joint, MBD_JOINT_PRISMATIC);
        assert_true(d.has_limits && d.lower == 0.0 && d.upper == 0.5);
        assert_true(d.damping == 0.0 && d.friction == 0.0);
        TU_OK(mbd_body_def_get(u, mbd_model_find_body(u, "wheel"), &d));
        assert_int_equal(d.joint, MBD_JOINT_REVOLUTE);
        assert_false(d.has_limits);   /* continuous: no position limits */
        assert_true(fabs(d.axis[2] - 1.0) < 1e-15);
        mbd_model_free(u);
    }
    mbd_model_free(c);
}

/* ---- rpy conventions on rotated frames -------------------------------------------------- */

static void test_rpy_convention(void **state)
{
    (void)state;
    const char *xml =
        "<robot name=\"r\">\n"
        "<link name=\"a\"><inertial><mass value=\"1\"/>"
        "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n"
        "<link name=\"b\"><inertial><origin xyz=\"0.3 -0.1 0.2\" rpy=\"0.5 -0.4 1.1\"/><mass value=\"2\"/>"
        "<inertia ixx=\"0.1\" ixy=\"0.01\" ixz=\"0.02\" iyy=\"0.2\" iyz=\"0.03\" izz=\"0.25\"/></inertial></link>\n"
        "<joint name=\"j\" type=\"revolute\"><origin xyz=\"0.1 -0.2 0.3\" rpy=\"0.3 0.2 0.1\"/>\n"
        "<parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0.6 0 0.8\"/></joint>\n"
        "</robot>\n";
    mbd_model *u = load_text(xml, NULL, 1);
    mbd_data *d = mbd_data_create(u);
    assert_non_null(d);
    int b = mbd_model_find_body(u, "b");
    assert_true(b >= 0);
    double Rj[9];
    rpy_matrix(Rj, 0.3, 0.2, 0.1);   /* Rz(0.1) Ry(0.2) Rx(0.3) */
    for (int t = 0; t < 5; t++) {
        double q = -1.0 + 0.5 * t, R[9], p[3], Ra[9], Rexp[9];
        TU_OK(mbd_kinematics(u, d, &q, NULL, NULL));
        TU_OK(mbd_body_pose(u, d, b, R, p));
        /* rotation by q about the unit axis (0.6, 0, 0.8), Rodrigues written out */
        double n[3] = { 0.6, 0.0, 0.8 }, c = cos(q), s = sin(q);
        for (int i = 0; i < 3; i++)
            for (int k = 0; k < 3; k++)
                Ra[3 * i + k] = (i == k ? c : 0.0) + (1.0 - c) * n[i] * n[k];
        Ra[1] -= s * n[2]; Ra[2] += s * n[1];
        Ra[3] += s * n[2]; Ra[5] -= s * n[0];
        Ra[6] -= s * n[1]; Ra[7] += s * n[0];
        tu_mat3_mul(Rexp, Rj, Ra);
        TU_ASSERT_CLOSE("rpy pose R", R, Rexp, 9, 1e-14, 1.0);
        double pexp[3] = { 0.1, -0.2, 0.3 };
        TU_ASSERT_CLOSE("rpy pose p", p, pexp, 3, 1e-15, 1.0);
    }

    /* the same tree in C: Tait-Bryan angles of Rz Ry Rx taken out by hand */
    mbd_model *c = mbd_model_create();
    assert_non_null(c);
    double tb[3], Rin[9], I[9];
    tait_bryan_of(tb, Rj);
    double I1[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 }, zero[3] = { 0, 0, 0 };
    add(c, "a", MBD_WORLD, MBD_JOINT_FIXED, 0, 0, 1, zero, zero, 1.0, zero, I1);
    double Ib[9] = { 0.1, 0.01, 0.02, 0.01, 0.2, 0.03, 0.02, 0.03, 0.25 };
    rpy_matrix(Rin, 0.5, -0.4, 1.1);
    rotate_inertia(I, Rin, Ib);
    add(c, "b", 0, MBD_JOINT_REVOLUTE, 0.6, 0, 0.8, (double[3]){ 0.1, -0.2, 0.3 }, tb, 2.0,
        (double[3]){ 0.3, -0.1, 0.2 }, I);
    TU_OK(mbd_model_finalize(c));
    compare_dynamics("rpy", u, c, 5u, 20, 1e-12);
    mbd_model_free(c);
    mbd_data_free(d);
    mbd_model_free(u);
}

/* ---- merging on and off: identical dynamics on every real model ------------------------- */

static void test_merge_equivalence(void **state)
{
    (void)state;
    find_models();
    for (int i = 0; i < nmodels; i++)
        for (int fb = 0; fb < 2; fb++) {
            mbd_urdf_options o = mbd_urdf_default_options();
            o.floating_base = fb;
            mbd_model *a, *b;
            assert_true(mbd_urdf_load_file(model_path[i], &o, &a) >= 0);
            o.merge_fixed = 0;
            assert_true(mbd_urdf_load_file(model_path[i], &o, &b) >= 0);
            assert_true(mbd_model_body_count(a) <= mbd_model_body_count(b));
            for (int k = 0; k < mbd_model_nv(a); k++)
                assert_string_equal(mbd_model_dof_name(a, k), mbd_model_dof_name(b, k));
            char label[64];
            const char *base = strrchr(model_path[i], '/');
            snprintf(label, sizeof label, "merge %.40s%s", base ? base + 1 : model_path[i],
                     fb ? " floating" : "");
            compare_dynamics(label, a, b, 100u + (unsigned)i, 10, 1e-12);
            mbd_model_free(a);
            mbd_model_free(b);
        }
}

/* ---- the floating base, URDF floating and planar joints ------------------------------------ */

static void test_floating_base(void **state)
{
    (void)state;
    static const char *names[] = { "base.x", "base.y", "base.z", "base.theta", "base.psi",
                                   "base.phi" };
    mbd_urdf_options o = mbd_urdf_default_options();
    o.floating_base = 1;
    mbd_model *u = load_text(hand_urdf, &o, 1);
    assert_int_equal(mbd_model_nv(u), 9);
    for (int k = 0; k < 6; k++)
        assert_string_equal(mbd_model_dof_name(u, k), names[k]);
    assert_string_equal(mbd_model_dof_name(u, 6), "shoulder");
    mbd_body_def d;
    TU_OK(mbd_body_def_get(u, 0, &d));
    assert_int_equal(d.joint, MBD_JOINT_FLOATING);
    assert_string_equal(d.name, "base");
    mbd_model_free(u);

    /* a root link "world" is the world frame; with a floating base its one fixed child floats */
    char dir[400], path[512];
    model_dir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/ur5_robot.urdf", dir);
    for (int fb = 0; fb < 2; fb++) {
        o.floating_base = fb;
        assert_true(mbd_urdf_load_file(path, &o, &u) >= 0);
        assert_int_equal(mbd_model_find_body(u, "world"), -1);
        assert_int_equal(mbd_model_find_body(u, "base_link"), 0);
        assert_int_equal(mbd_body_parent(u, 0), MBD_WORLD);
        TU_OK(mbd_body_def_get(u, 0, &d));
        assert_int_equal(d.joint, fb ? MBD_JOINT_FLOATING : MBD_JOINT_FIXED);
        mbd_model_free(u);
    }
}

static const char *floating_planar_urdf =
    "<robot name=\"fp\">\n"
    "<link name=\"ground\"><inertial><mass value=\"3\"/>"
    "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n"
    "<link name=\"puck\"><inertial><origin xyz=\"0.05 0.02 0.01\"/><mass value=\"1.5\"/>"
    "<inertia ixx=\"0.01\" ixy=\"0.001\" ixz=\"0\" iyy=\"0.02\" iyz=\"0\" izz=\"0.025\"/></inertial></link>\n"
    "<joint name=\"slide2d\" type=\"planar\"><origin xyz=\"0 0 0.1\" rpy=\"0 0 0.3\"/>\n"
    "<parent link=\"ground\"/><child link=\"puck\"/><axis xyz=\"0 0 1\"/></joint>\n"
    "<link name=\"drone\"><inertial><origin xyz=\"0.01 0 -0.02\"/><mass value=\"0.7\"/>"
    "<inertia ixx=\"0.003\" ixy=\"0\" ixz=\"0.0001\" iyy=\"0.004\" iyz=\"0\" izz=\"0.006\"/></inertial></link>\n"
    "<joint name=\"fly\" type=\"floating\"><origin xyz=\"1 2 3\" rpy=\"0.2 0 0\"/>\n"
    "<parent link=\"ground\"/><child link=\"drone\"/></joint>\n"
    "</robot>\n";

static void test_planar_and_floating_joints(void **state)
{
    (void)state;
    mbd_urdf_options o = mbd_urdf_default_options();
    for (int strict = 0; strict < 2; strict++) {
        o.strict = strict;
        mbd_model *u = load_text(floating_planar_urdf, &o, 1);
        /* the planar joint's massless sliders are by design: no warning, strict loads it */
        assert_int_equal(mbd_model_warning_count(u), 0);
        static const char *names[] = { "slide2d.x", "slide2d.y", "slide2d.theta", "fly.x",
                                       "fly.y", "fly.z", "fly.theta", "fly.psi", "fly.phi" };
        assert_int_equal(mbd_model_nv(u), 9);
        for (int k = 0; k < 9; k++)
            assert_string_equal(mbd_model_dof_name(u, k), names[k]);
        assert_true(fabs(mbd_model_total_mass(u) - 5.2) < 1e-14);

        /* the same in C: slide along x, along y, turn about z, all in the rotated frame */
        mbd_model *c = mbd_model_create();
        assert_non_null(c);
        double I1[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 }, zero[3] = { 0, 0, 0 };
        double Ip[9] = { 0.01, 0.001, 0, 0.001, 0.02, 0, 0, 0, 0.025 };
        double Id[9] = { 0.003, 0, 0.0001, 0, 0.004, 0, 0.0001, 0, 0.006 };
        add(c, "ground", MBD_WORLD, MBD_JOINT_FIXED, 0, 0, 1, zero, zero, 3.0, zero, I1);
        mbd_body_def d = mbd_body_default();
        d.parent = 0;
        d.joint = MBD_JOINT_PRISMATIC;
        d.axis[0] = 1; d.axis[2] = 0;
        d.pos[2] = 0.1;
        d.tait_bryan[2] = 0.3;
        int id;
        assert_true(mbd_model_add_body(c, &d, &id) >= 0);   /* massless: a warning */
        d = mbd_body_default();
        d.parent = id;
        d.joint = MBD_JOINT_PRISMATIC;
        d.axis[1] = 1; d.axis[2] = 0;
        assert_true(mbd_model_add_body(c, &d, &id) >= 0);
        add(c, "puck", id, MBD_JOINT_REVOLUTE, 0, 0, 1, zero, zero, 1.5,
            (double[3]){ 0.05, 0.02, 0.01 }, Ip);
        add(c, "drone", 0, MBD_JOINT_FLOATING, 0, 0, 1, (double[3]){ 1, 2, 3 },
            (double[3]){ 0.2, 0, 0 }, 0.7, (double[3]){ 0.01, 0, -0.02 }, Id);
        TU_OK(mbd_model_finalize(c));
        compare_dynamics("planar+floating", u, c, 21u, 20, 1e-12);
        mbd_model_free(c);
        mbd_model_free(u);
    }
    /* an axis along x: the sliders span y and z */
    const char *xml =
        "<robot name=\"p\"><link name=\"g\"><inertial><mass value=\"1\"/>"
        "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>"
        "<link name=\"c\"><inertial><mass value=\"1\"/>"
        "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>"
        "<joint name=\"pl\" type=\"planar\"><parent link=\"g\"/><child link=\"c\"/>"
        "<axis xyz=\"2 0 0\"/></joint></robot>";
    mbd_model *u = load_text(xml, NULL, 1);
    mbd_body_def d1, d2, d3;
    TU_OK(mbd_body_def_get(u, 1, &d1));
    TU_OK(mbd_body_def_get(u, 2, &d2));
    TU_OK(mbd_body_def_get(u, 3, &d3));
    double ax[3];
    tu_cross(ax, d1.axis, d2.axis);   /* (u, v, n) right-handed and orthonormal */
    assert_true(fabs(d1.axis[0]) < 1e-15 && fabs(d2.axis[0]) < 1e-15);
    assert_true(fabs(ax[0] - 1.0) < 1e-15 && fabs(d3.axis[0] - 1.0) < 1e-15);
    mbd_model_free(u);
}

/* ---- malformed files: an error naming the element and its line, nothing built ------------ */

typedef struct bad_case {
    const char *label;
    int status;
    const char *where;    /* must appear in the message, e.g. "<string>:4:" */
    const char *what;     /* and this */
    const char *xml;
} bad_case;

#define LINK(n) "<link name=\"" n "\"><inertial><mass value=\"1\"/>" \
    "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n"
#define JOINT(n, t, p, c) "<joint name=\"" n "\" type=\"" t "\"><parent link=\"" p "\"/>" \
    "<child link=\"" c "\"/></joint>\n"

static const bad_case bad_cases[] = {
    { "xml syntax", MBD_ERR_PARSE, "<string>:4:", "XML", "<robot name=\"x\">\n" LINK("a") "<link name=\"b\"\n</robot>\n" },
    { "truncated", MBD_ERR_PARSE, "<string>:", "XML", "<robot name=\"x\">\n" LINK("a") },
    { "not robot", MBD_ERR_PARSE, "<string>:1:", "<sdf>", "<sdf>\n" LINK("a") "</sdf>\n" },
    { "no links", MBD_ERR_PARSE, "<string>:2:", "no <link>", "\n<robot name=\"x\"></robot>" },
    { "missing parent", MBD_ERR_PARSE, "<string>:4:", "'j'",
      "<robot name=\"x\">\n" LINK("a") LINK("b")
      "<joint name=\"j\" type=\"revolute\"><child link=\"b\"/></joint>\n</robot>\n" },
    { "unknown link", MBD_ERR_PARSE, "<string>:5:", "'c'",
      "<robot name=\"x\">\n" LINK("a") LINK("b") "<joint name=\"j\" type=\"revolute\">\n"
      "<parent link=\"a\"/><child link=\"c\"/></joint>\n</robot>\n" },
    { "cycle", MBD_ERR_PARSE, "<string>:", "cycle",
      "<robot name=\"x\">\n" LINK("a") LINK("b") LINK("c")
      JOINT("j2", "revolute", "b", "c") JOINT("j3", "revolute", "c", "b") "</robot>\n" },
    { "cycle, no root", MBD_ERR_PARSE, "<string>:", "cycle",
      "<robot name=\"x\">\n" LINK("a") LINK("b") JOINT("j1", "revolute", "a", "b")
      JOINT("j2", "revolute", "b", "a") "</robot>\n" },
    { "two roots", MBD_ERR_PARSE, "<string>:3:", "two root",
      "<robot name=\"x\">\n" LINK("a") LINK("b") "</robot>\n" },
    { "duplicate link", MBD_ERR_PARSE, "<string>:4:", "'a' is defined twice",
      "<robot name=\"x\">\n" LINK("a") LINK("b") LINK("a") JOINT("j", "fixed", "a", "b") "</robot>\n" },
    { "duplicate joint", MBD_ERR_PARSE, "<string>:6:", "'j' is defined twice",
      "<robot name=\"x\">\n" LINK("a") LINK("b") LINK("c") JOINT("j", "fixed", "a", "b")
      JOINT("j", "fixed", "a", "c") "</robot>\n" },
    { "two parents", MBD_ERR_PARSE, "<string>:", "two joints",
      "<robot name=\"x\">\n" LINK("a") LINK("b") LINK("c") JOINT("j1", "fixed", "a", "c")
      JOINT("j2", "fixed", "b", "c") JOINT("j3", "fixed", "a", "b") "</robot>\n" },
    { "negative mass", MBD_ERR_INERTIA, "<string>:3:", "negative mass",
      "<robot name=\"x\">\n<link name=\"a\"><inertial>\n<mass value=\"-1\"/>"
      "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n</robot>\n" },
    { "bad number", MBD_ERR_PARSE, "<string>:4:", "1.0.0",
      "<robot name=\"x\">\n" LINK("a") LINK("b") "<joint name=\"j\" type=\"revolute\"><origin xyz=\"1.0.0 0 0\"/>"
      "<parent link=\"a\"/><child link=\"b\"/></joint>\n</robot>\n" },
    { "nan", MBD_ERR_PARSE, "<string>:3:", "nan",
      "<robot name=\"x\">\n<link name=\"a\"><inertial><mass value=\"1\"/>\n"
      "<inertia ixx=\"nan\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n</robot>\n" },
    { "inf", MBD_ERR_PARSE, "<string>:2:", "1e999",
      "<robot name=\"x\">\n<link name=\"a\"><inertial><mass value=\"1e999\"/>"
      "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n</robot>\n" },
    { "two numbers for three", MBD_ERR_PARSE, "<string>:4:", "xyz",
      "<robot name=\"x\">\n" LINK("a") LINK("b") "<joint name=\"j\" type=\"revolute\"><axis xyz=\"1 0\"/>"
      "<parent link=\"a\"/><child link=\"b\"/></joint>\n</robot>\n" },
    { "unknown type", MBD_ERR_PARSE, "<string>:4:", "\"ball\"",
      "<robot name=\"x\">\n" LINK("a") LINK("b") JOINT("j", "ball", "a", "b") "</robot>\n" },
    { "zero axis", MBD_ERR_PARSE, "<string>:5:", "zero",
      "<robot name=\"x\">\n" LINK("a") LINK("b") "<joint name=\"j\" type=\"prismatic\">\n"
      "<axis xyz=\"0 0 0\"/><parent link=\"a\"/><child link=\"b\"/></joint>\n</robot>\n" },
    { "mass missing", MBD_ERR_PARSE, "<string>:2:", "without <mass>",
      "<robot name=\"x\">\n<link name=\"a\"><inertial>"
      "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n</robot>\n" },
    { "entity", MBD_ERR_PARSE, "<string>:1:", "ENTITY",
      "<!DOCTYPE robot [<!ENTITY a \"aaaaaaaaaa\">]>\n<robot name=\"x\">" LINK("&a;") "</robot>" },
};

static void test_bad_files(void **state)
{
    (void)state;
    for (size_t k = 0; k < sizeof bad_cases / sizeof bad_cases[0]; k++) {
        const bad_case *c = &bad_cases[k];
        mbd_model *m = (mbd_model *)1;
        int rc = mbd_urdf_load_string(c->xml, strlen(c->xml), NULL, &m);
        const char *msg = mbd_last_message();
        if (rc != c->status || !strstr(msg, c->where) || !strstr(msg, c->what))
            printf("case '%s': %s: %s\n", c->label, mbd_status_name(rc), msg);
        assert_int_equal(rc, c->status);
        assert_null(m);
        assert_non_null(strstr(msg, c->where));
        assert_non_null(strstr(msg, c->what));
    }
    /* a missing <axis> is fine: x */
    const char *xml = "<robot name=\"x\">\n" LINK("a") LINK("b") JOINT("j", "revolute", "a", "b") "</robot>\n";
    mbd_model *m = load_text(xml, NULL, 1);
    mbd_body_def d;
    TU_OK(mbd_body_def_get(m, 1, &d));
    assert_true(d.axis[0] == 1.0 && d.axis[1] == 0.0 && d.axis[2] == 0.0);
    mbd_model_free(m);
    /* NULL arguments and a missing file */
    assert_int_equal(mbd_urdf_load_string(xml, strlen(xml), NULL, NULL), MBD_ERR_NULL);
    assert_int_equal(mbd_urdf_load_string(NULL, 0, NULL, &m), MBD_ERR_NULL);
    assert_null(m);
    assert_int_equal(mbd_urdf_load_file("/nonexistent/dir/x.urdf", NULL, &m), MBD_ERR_IO);
    assert_null(m);
    assert_non_null(strstr(mbd_last_message(), "/nonexistent/dir/x.urdf"));
}

/* ---- fuzz-style: truncations and corrupted bytes never crash or leak ---------------------- */

static int load_any(const char *buf, size_t len)
{
    mbd_model *m = (mbd_model *)1;
    int rc = mbd_urdf_load_string(buf, len, NULL, &m);
    if (rc < 0) {
        assert_null(m);
        assert_true(mbd_last_message()[0] != '\0');
    } else {
        assert_non_null(m);
        assert_true(mbd_model_nv(m) >= 0);
        mbd_model_free(m);
    }
    return rc;
}

static void test_fuzz(void **state)
{
    (void)state;
    find_models();
    unsigned seed = 12345u;
    for (int i = 0; i < nmodels; i++) {
        size_t len;
        char *text = tu_read_file(model_path[i], &len);
        int failures = 0, cuts = 0;
        size_t end = (size_t)(strrchr(text, '>') - text);
        for (size_t cut = 0; cut <= end; cut += 97, cuts++)
            failures += load_any(text, cut) < 0;
        /* a file cut before its end tag is never a complete document */
        assert_int_equal(failures, cuts);
        char *copy = malloc(len);
        assert_non_null(copy);
        for (int t = 0; t < 300; t++) {
            memcpy(copy, text, len);
            int nbytes = 1 + tu_uniform_int(&seed, 4);
            for (int k = 0; k < nbytes; k++) {
                size_t at = (size_t)tu_uniform_int(&seed, (int)len);
                static const char pool[] = "<>/\"=&;. -+e0123456789xyz\n";
                copy[at] = t % 2 ? pool[tu_uniform_int(&seed, (int)sizeof pool - 1)]
                                 : (char)tu_uniform_int(&seed, 256);
            }
            load_any(copy, len);
        }
        free(copy);
        free(text);
    }
}

/* ---- xacro files and the warnings mbd info lists ------------------------------------------ */

/* tests/urdf next to this source file */
static void hostile_path(char *out, size_t size, const char *name)
{
    const char *f = __FILE__, *slash = strrchr(f, '/');
    int n = slash ? (int)(slash - f + 1) : 0;
    snprintf(out, size, "%.*surdf/%s", n, f, name);
}

/* an unexpanded xacro file is refused at its first xacro construct, with the line */
static void test_xacro(void **state)
{
    (void)state;
    static const struct {
        const char *file, *where, *what;
    } cases[] = {
        { "xacro_macro.urdf.xacro", "xacro_macro.urdf.xacro:4:", "<xacro:property> is a xacro element" },
        { "xacro_expression.urdf", "xacro_expression.urdf:13:", "value=\"${upper_mass}\"" },
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char path[600];
        hostile_path(path, sizeof path, cases[k].file);
        mbd_model *m = (mbd_model *)1;
        assert_int_equal(mbd_urdf_load_file(path, NULL, &m), MBD_ERR_PARSE);
        assert_null(m);
        const char *msg = mbd_last_message();
        if (!strstr(msg, cases[k].where) || !strstr(msg, "run xacro first"))
            printf("%s\n", msg);
        assert_non_null(strstr(msg, cases[k].where));
        assert_non_null(strstr(msg, cases[k].what));
        assert_non_null(strstr(msg, "run xacro first"));
    }
    /* in a part the loader skips, and as $(find ...) */
    const char *xml = "<robot name=\"x\">\n" LINK("a")
        "<link name=\"b\"><visual><geometry>\n<mesh filename=\"$(find pkg)/b.stl\"/></geometry>"
        "</visual></link>\n" JOINT("j", "revolute", "a", "b") "</robot>\n";
    mbd_model *m = (mbd_model *)1;
    assert_int_equal(mbd_urdf_load_string(xml, strlen(xml), NULL, &m), MBD_ERR_PARSE);
    assert_non_null(strstr(mbd_last_message(), "<string>:4:"));
    assert_non_null(strstr(mbd_last_message(), "run xacro first"));
}

/* the mbd tool next to the test binaries (MBD_BUILD, default build) */
static int tool_stderr(const char *args, char *err, size_t size)
{
    const char *b = getenv("MBD_BUILD");
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "'%s/mbd' %s 2>&1 >/dev/null", b && *b ? b : "build", args);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    size_t n = fread(err, 1, size - 1, p);
    err[n] = '\0';
    return pclose(p);
}

/* mbd info lists every warning of the model, one per line */
static void test_info_lists_warnings(void **state)
{
    (void)state;
    static const char *files[] = { "inertia_indefinite_tiny_link.urdf",
                                   "inertia_indefinite_merged.urdf",
                                   "inertia_rounding_noise.urdf" };
    for (size_t k = 0; k < sizeof files / sizeof files[0]; k++) {
        char path[600], args[700];
        static char err[1 << 16];
        hostile_path(path, sizeof path, files[k]);
        mbd_model *m;
        assert_int_equal(mbd_urdf_load_file(path, NULL, &m), MBD_WARNING);
        snprintf(args, sizeof args, "info '%s'", path);
        assert_int_equal(tool_stderr(args, err, sizeof err), 0);
        const char *w = mbd_model_warnings(m);
        int lines = 0;
        for (const char *e = w; *e; lines++) {
            const char *nl = strchr(e, '\n');
            char line[1024];
            snprintf(line, sizeof line, "warning: %.*s\n", (int)(nl - e), e);
            if (!strstr(err, line))
                printf("not listed: %s", line);
            assert_non_null(strstr(err, line));
            e = nl + 1;
        }
        assert_int_equal(lines, mbd_model_warning_count(m));
        mbd_model_free(m);
    }
    /* the loader's options on the command line */
    static char err[1 << 16];
    char path[600], args[700];
    hostile_path(path, sizeof path, "massless_fingers.urdf");
    snprintf(args, sizeof args, "info --freeze-massless '%s'", path);
    assert_int_equal(tool_stderr(args, err, sizeof err), 0);
    assert_non_null(strstr(err, "joint 'index_pip' (line 37) frozen (freeze_massless)"));
    snprintf(args, sizeof args, "info --armature -1 '%s'", path);
    assert_int_equal(WEXITSTATUS(tool_stderr(args, err, sizeof err)), 2);
    assert_non_null(strstr(err, "--armature"));
    hostile_path(path, sizeof path, "mimic_gripper.urdf");
    snprintf(args, sizeof args, "info --no-mimic '%s'", path);
    assert_int_equal(tool_stderr(args, err, sizeof err), 0);
    assert_non_null(strstr(err, "is ignored (no_mimic)"));
}

/* ---- massless moving links --------------------------------------------------------------- */

static int dof_index(const mbd_model *m, const char *name)
{
    for (int i = 0; i < mbd_model_nv(m); i++)
        if (strcmp(mbd_model_dof_name(m, i), name) == 0)
            return i;
    return -1;
}

/* A hand with massless fingers: forward dynamics is singular, and says which DOF and what to
 * do; freeze_massless fixes exactly the joints of massless leaf subtrees (a warning each), and
 * the frozen model is the full one at those coordinates held at 0: its M and inverse dynamics
 * are the full model's restricted to the DOFs left. */
static void test_massless_fingers(void **state)
{
    (void)state;
    char path[600];
    hostile_path(path, sizeof path, "massless_fingers.urdf");
    mbd_model *full;
    TU_OK(mbd_urdf_load_file(path, NULL, &full));
    int nv = mbd_model_nv(full);
    assert_int_equal(nv, 7);
    mbd_data *df = mbd_data_create(full);
    double q[7] = { 0.1, 0.2, 0.3, 0.4, 0.01, 0.5, 0.6 }, qd[7] = { 0 }, tau[7] = { 0 }, qdd[7];
    assert_int_equal(mbd_forward_dynamics(full, df, q, qd, tau, NULL, 0, qdd), MBD_ERR_SINGULAR);
    const char *msg = mbd_last_message();
    assert_non_null(strstr(msg, "singular along DOF '"));
    assert_non_null(strstr(msg, "armature"));
    assert_non_null(strstr(msg, "--freeze-massless"));
    assert_int_equal(mbd_forward_dynamics_crba(full, df, q, qd, tau, NULL, 0, qdd),
                     MBD_ERR_SINGULAR);
    assert_non_null(strstr(mbd_last_message(), "freeze_massless"));

    mbd_urdf_options o = mbd_urdf_default_options();
    o.freeze_massless = 1;
    mbd_model *frozen;
    assert_int_equal(mbd_urdf_load_file(path, &o, &frozen), MBD_WARNING);
    static const char *gone[] = { "index_mcp", "index_pip", "middle_mcp", "pointer_slide",
                                  "thumb_ip" };
    const char *w = mbd_model_warnings(frozen);
    for (size_t k = 0; k < sizeof gone / sizeof gone[0]; k++) {
        char text[96];
        snprintf(text, sizeof text, "joint '%s' (line ", gone[k]);
        if (!strstr(w, text))
            printf("%s not frozen in:\n%s", gone[k], w);
        assert_non_null(strstr(w, text));
        assert_int_equal(dof_index(frozen, gone[k]), -1);
    }
    /* five frozen joints and the middle finger's point mass */
    assert_int_equal(mbd_model_warning_count(frozen), 6);
    int nr = mbd_model_nv(frozen);
    assert_int_equal(nr, 2);
    int keep[2] = { dof_index(full, mbd_model_dof_name(frozen, 0)),
                    dof_index(full, mbd_model_dof_name(frozen, 1)) };
    assert_true(keep[0] >= 0 && keep[1] >= 0);
    mbd_data *dr = mbd_data_create(frozen);
    unsigned seed = 4242u;
    for (int t = 0; t < 10; t++) {
        double qr[2], qdr[2], qddr[2], Mr[4], Mf[49], tr[2], tf[7], back[2];
        tu_uniform_vec(&seed, qr, 2, -1.0, 1.0);
        tu_uniform_vec(&seed, qdr, 2, -1.0, 1.0);
        tu_uniform_vec(&seed, qddr, 2, -1.0, 1.0);
        double qf[7] = { 0 }, qdf[7] = { 0 }, qddf[7] = { 0 };
        for (int k = 0; k < 2; k++) {
            qf[keep[k]] = qr[k];
            qdf[keep[k]] = qdr[k];
            qddf[keep[k]] = qddr[k];
        }
        TU_OK(mbd_mass_matrix(frozen, dr, qr, Mr));
        TU_OK(mbd_mass_matrix(full, df, qf, Mf));
        double sub[4] = { Mf[keep[0] * 7 + keep[0]], Mf[keep[0] * 7 + keep[1]],
                          Mf[keep[1] * 7 + keep[0]], Mf[keep[1] * 7 + keep[1]] };
        TU_ASSERT_CLOSE("frozen M = full M restricted", Mr, sub, 4, 1e-12, 1e-300);
        TU_OK(mbd_inverse_dynamics(frozen, dr, qr, qdr, qddr, NULL, 0, tr));
        TU_OK(mbd_inverse_dynamics(full, df, qf, qdf, qddf, NULL, 0, tf));
        double tsub[2] = { tf[keep[0]], tf[keep[1]] };
        TU_ASSERT_CLOSE("frozen ID = full ID restricted", tr, tsub, 2, 1e-12, 1e-300);
        TU_OK(mbd_forward_dynamics(frozen, dr, qr, qdr, tr, NULL, 0, back));
        TU_ASSERT_CLOSE("frozen FD(ID)", back, qddr, 2, 1e-10, 1.0);
    }
    mbd_data_free(dr);
    mbd_model_free(frozen);

    /* armature on every joint instead */
    o = mbd_urdf_default_options();
    o.armature_default = 1e-4;
    mbd_model *arm = (mbd_model *)1;
    int rc = mbd_urdf_load_file(path, &o, &arm);
    assert_true(rc >= 0);
    mbd_data *da = mbd_data_create(arm);
    TU_OK(mbd_forward_dynamics(arm, da, q, qd, tau, NULL, 0, qdd));
    TU_OK(mbd_forward_dynamics_crba(arm, da, q, qd, tau, NULL, 0, qdd));
    mbd_body_def ad;
    TU_OK(mbd_body_def_get(arm, mbd_model_find_body(arm, "index_distal"), &ad));
    assert_true(ad.armature == 1e-4);
    TU_OK(mbd_body_def_get(arm, 0, &ad));
    assert_true(ad.armature == 0.0);   /* the fixed root has no joint coordinate */
    mbd_data_free(da);
    mbd_model_free(arm);
    o.armature_default = -1.0;
    assert_int_equal(mbd_urdf_load_file(path, &o, &arm), MBD_ERR_ARGUMENT);
    mbd_data_free(df);
    mbd_model_free(full);
}

/* ---- allocation failures: every one reported cleanly ------------------------------------- */

static long alloc_budget;
static void *fail_alloc(size_t n, void *ctx) { (void)ctx; return alloc_budget-- > 0 ? malloc(n) : NULL; }
static void *fail_realloc(void *p, size_t n, void *ctx) { (void)ctx; return alloc_budget-- > 0 ? realloc(p, n) : NULL; }
static void fail_free(void *p, void *ctx) { (void)ctx; free(p); }

static void test_allocation_failures(void **state)
{
    (void)state;
    mbd_allocator a = { fail_alloc, fail_realloc, fail_free, NULL };
    int ok = 0;
    for (long budget = 0; budget < 100000 && !ok; budget++) {
        alloc_budget = budget;
        mbd_set_allocator(&a);
        mbd_model *m = (mbd_model *)1;
        int rc = mbd_urdf_load_string(hand_urdf, strlen(hand_urdf), NULL, &m);
        if (rc == MBD_OK) {
            ok = 1;
            assert_int_equal(mbd_model_nv(m), 3);
            mbd_model_free(m);
        } else {
            if (rc != MBD_ERR_NOMEM)
                printf("budget %ld: %s: %s\n", budget, mbd_status_name(rc), mbd_last_message());
            assert_int_equal(rc, MBD_ERR_NOMEM);
            assert_null(m);
        }
        mbd_set_allocator(NULL);
    }
    assert_true(ok);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_models_load),
        cmocka_unit_test(test_hyq_warnings),
        cmocka_unit_test(test_hand_written),
        cmocka_unit_test(test_rpy_convention),
        cmocka_unit_test(test_merge_equivalence),
        cmocka_unit_test(test_floating_base),
        cmocka_unit_test(test_planar_and_floating_joints),
        cmocka_unit_test(test_bad_files),
        cmocka_unit_test(test_fuzz),
        cmocka_unit_test(test_xacro),
        cmocka_unit_test(test_info_lists_warnings),
        cmocka_unit_test(test_massless_fingers),
        cmocka_unit_test(test_allocation_failures),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
