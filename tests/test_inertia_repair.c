/*
 * test_inertia_repair.c - the tolerance of the inertia tensors' PSD test and the repair of
 * the tensors beyond it (libmbd/src/inertia.c; docs/urdf.md, "Inertias").
 *
 * Independent references: tensors are built here as Q diag(e) Q^T with a known rotation Q
 * and known principal moments e, so the nearest PSD tensor Q diag(max(e, 0)) Q^T is known
 * without an eigen-solver; the tolerance is recomputed here from the documented rule; the
 * line numbers of the URDF messages are found here by scanning the files.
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
#include "mbd_urdf.h"
#include "testutil.h"

/* ---- tensors with known principal moments ----------------------------------------------- */

/* I = Q diag(e) Q^T */
static void tensor(double I[9], const double Q[9], const double e[3])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double x = 0.0;
            for (int k = 0; k < 3; k++)
                x += Q[3 * i + k] * e[k] * Q[3 * j + k];
            I[3 * i + j] = x;
        }
    for (int i = 0; i < 3; i++)   /* exactly symmetric, as a file gives it */
        for (int j = i + 1; j < 3; j++)
            I[3 * j + i] = I[3 * i + j];
}

static double max_abs9(const double *I)
{
    double s = 0.0;
    for (int i = 0; i < 9; i++)
        s = fmax(s, fabs(I[i]));
    return s;
}

/* the documented rule: max(1e-12 max|I_ij|, (1e-5 L)^2 m, 1e-18 kg m^2) */
static double rule_tolerance(double mass, double L, const double I[9])
{
    return fmax(1e-12 * max_abs9(I), fmax(1e-10 * mass * L * L, 1e-18));
}

static mbd_body_def body(const char *name, double mass, const double pos[3],
                         const double com[3], const double I[9])
{
    mbd_body_def d = mbd_body_default();
    d.name = name;
    d.joint = MBD_JOINT_REVOLUTE;
    d.axis[0] = 0.0, d.axis[1] = 1.0, d.axis[2] = 0.0;
    d.mass = mass;
    memcpy(d.pos, pos, sizeof d.pos);
    memcpy(d.com, com, sizeof d.com);
    memcpy(d.inertia, I, sizeof d.inertia);
    return d;
}

/* Indefinite tensors given through mbd_model_add_body are repaired to Q diag(max(e, 0)) Q^T,
 * with a warning in the model's warnings naming the body and both sets of moments; strict
 * mode refuses them and adds nothing. */
static void test_add_body_repairs(void **state)
{
    (void)state;
    static const struct {
        double mass, e[3], angles[3];
    } cases[] = {
        { 1e-6, { -3.5e-8, 3.5e-8, 9.1e-8 }, { 0.3, -0.7, 1.1 } },   /* the antenna */
        { 1.0, { -1.0, 1.0, 3.0 }, { 0.0, 0.0, 0.785 } },            /* grossly indefinite */
        { 2.5, { -2e-3, -1e-3, 4e-3 }, { -1.2, 0.4, 0.2 } },         /* two negative moments */
        { 0.0, { -1e-9, 0.0, 0.0 }, { 0.5, 0.5, 0.5 } },             /* a massless body */
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        double Q[9], I[9], Iexp[9], clipped[3];
        tu_tait_bryan(Q, cases[c].angles[0], cases[c].angles[1], cases[c].angles[2]);
        tensor(I, Q, cases[c].e);
        for (int k = 0; k < 3; k++)
            clipped[k] = fmax(cases[c].e[k], 0.0);
        tensor(Iexp, Q, clipped);
        double pos[3] = { 0.1, 0.0, 0.2 }, com[3] = { 0.0, 0.01, 0.0 };
        mbd_body_def d = body("antenna", cases[c].mass, pos, com, I);

        mbd_model *m = mbd_model_create();
        assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_WARNING);
        assert_int_equal(mbd_model_body_count(m), 1);
        const char *w = mbd_model_warnings(m);
        if (!strstr(w, "repaired"))
            printf("case %zu: %s", c, w);
        assert_non_null(strstr(w, "'antenna'"));
        assert_non_null(strstr(w, "repaired to the nearest positive semi-definite tensor"));
        char moments[96];
        snprintf(moments, sizeof moments, "raised by up to %g", -cases[c].e[0]);
        assert_non_null(strstr(w, moments));
        mbd_body_def got;
        TU_OK(mbd_body_def_get(m, 0, &got));
        double scale = fmax(fabs(cases[c].e[0]), fabs(cases[c].e[2]));
        TU_ASSERT_CLOSE("repaired tensor", got.inertia, Iexp, 9, 1e-13, scale);
        TU_OK(mbd_model_finalize(m));
        mbd_model_free(m);

        m = mbd_model_create();
        assert_int_equal(mbd_model_set_strict(m, 1), MBD_OK);
        assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_ERR_INERTIA);
        assert_non_null(strstr(mbd_last_message(), "indefinite"));
        assert_non_null(strstr(mbd_last_message(), "'antenna'"));
        assert_int_equal(mbd_model_body_count(m), 0);
        mbd_model_free(m);
    }
}

/* Tensors within the documented tolerance are accepted unchanged, bit for bit; just beyond
 * it they are repaired. The length scale L is the largest joint offset or body extent so far
 * (the extent |com| + sqrt(e_max / m)). */
static void test_tolerance_rule(void **state)
{
    (void)state;
    double Q[9];
    tu_tait_bryan(Q, 0.2, 0.9, -0.4);
    double pos[3] = { 0.3, 0.0, 0.0 }, com[3] = { 0.0, 0.05, 0.0 };
    double emax = 0.012, mass = 2.0;
    /* L = max(|pos|, |com| + sqrt(emax / m)) = max(0.3, 0.1275) */
    double L = fmax(0.3, 0.05 + sqrt(emax / mass));
    for (int beyond = 0; beyond < 2; beyond++) {
        double e[3] = { -1.0, emax, emax }, I[9];
        tensor(I, Q, e);
        double tol = rule_tolerance(mass, L, I);
        assert_true(tol > 1e-11);   /* the m L^2 term decides here */
        e[0] = beyond ? -2.0 * tol : -0.5 * tol;
        tensor(I, Q, e);
        mbd_body_def d = body("plate", mass, pos, com, I);
        mbd_model *m = mbd_model_create();
        int rc = mbd_model_add_body(m, &d, NULL);
        mbd_body_def got;
        TU_OK(mbd_body_def_get(m, 0, &got));
        if (beyond) {
            assert_int_equal(rc, MBD_WARNING);
            assert_non_null(strstr(mbd_model_warnings(m), "repaired"));
            assert_true(memcmp(got.inertia, I, sizeof I) != 0);
        } else {
            if (rc != MBD_OK)
                printf("%s\n", mbd_model_warnings(m));
            assert_int_equal(rc, MBD_OK);
            assert_int_equal(mbd_model_warning_count(m), 0);
            assert_memory_equal(got.inertia, I, sizeof I);
        }
        /* a second body: L is now at least the first body's; a body of its own at the
           origin with the same tensor shape gets the model's L */
        double zero[3] = { 0.0, 0.0, 0.0 };
        d = body("second", mass, zero, zero, I);
        d.parent = 0;
        rc = mbd_model_add_body(m, &d, NULL);
        assert_int_equal(rc, beyond ? MBD_WARNING : MBD_OK);
        mbd_model_free(m);
    }
    /* the absolute floor: a massless body's noise of 5e-19 passes, 2e-18 does not */
    for (int beyond = 0; beyond < 2; beyond++) {
        double e[3] = { beyond ? -2e-18 : -5e-19, 0.0, 0.0 }, I[9];
        tensor(I, Q, e);
        double zero[3] = { 0.0, 0.0, 0.0 };
        mbd_body_def d = body("frame", 0.0, zero, zero, I);
        mbd_model *m = mbd_model_create();
        assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_WARNING);   /* massless anyway */
        const char *w = mbd_model_warnings(m);
        assert_non_null(strstr(w, "massless"));
        assert_true((strstr(w, "repaired") != NULL) == beyond);
        mbd_model_free(m);
    }
}

/* ---- the URDF files of tests/urdf ---------------------------------------------------------- */

static void urdf_path(char *out, size_t size, const char *name)
{
    const char *f = __FILE__, *slash = strrchr(f, '/');
    int n = slash ? (int)(slash - f + 1) : 0;
    snprintf(out, size, "%.*surdf/%s", n, f, name);
}

/* the line of the first occurrence of `what` after the first occurrence of `after` */
static unsigned long line_of(const char *path, const char *after, const char *what)
{
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char buf[512];
    unsigned long line = 0, found = 0;
    int seen = 0;
    while (!found && fgets(buf, sizeof buf, f)) {
        line++;
        if (!seen && strstr(buf, after))
            seen = 1;
        if (seen && strstr(buf, what))
            found = line;
    }
    fclose(f);
    assert_true(found > 0);
    return found;
}

static mbd_model *load(const char *name, int strict, int expect)
{
    char path[600];
    urdf_path(path, sizeof path, name);
    mbd_urdf_options o = mbd_urdf_default_options();
    o.strict = strict;
    mbd_model *m = (mbd_model *)1;
    int rc = mbd_urdf_load_file(path, &o, &m);
    if (rc != expect)
        printf("%s (strict %d): %s: %s\n", name, strict, mbd_status_name(rc), mbd_last_message());
    assert_int_equal(rc, expect);
    if (rc < 0)
        assert_null(m);
    return m;
}

static void expect_in(const char *text, const char *what)
{
    if (!strstr(text, what))
        printf("'%s' not in:\n%s\n", what, text);
    assert_non_null(strstr(text, what));
}

/* forward dynamics of a loaded model runs and inverts inverse dynamics */
static void check_simulates(mbd_model *m)
{
    int nv = mbd_model_nv(m);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    double q[8], qd[8], tau[8], qdd[8], back[8];
    unsigned seed = 77u;
    for (int t = 0; t < 5; t++) {
        tu_uniform_vec(&seed, q, nv, -1.0, 1.0);
        tu_uniform_vec(&seed, qd, nv, -1.0, 1.0);
        tu_uniform_vec(&seed, tau, nv, -1.0, 1.0);
        TU_OK(mbd_forward_dynamics(m, d, q, qd, tau, NULL, 0, qdd));
        TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, back));
        TU_ASSERT_CLOSE("ID(FD(tau)) on a repaired model", back, tau, nv, 1e-9, 1.0);
    }
    mbd_data_free(d);
}

/* The first case: a zero tensor but one product of inertia of 2.4e-35 on a 1.3 kg
 * head. Within the tolerance: loaded as the point mass it is; strict refuses the point mass. */
static void test_rounding_noise(void **state)
{
    (void)state;
    mbd_model *m = load("inertia_rounding_noise.urdf", 0, MBD_WARNING);
    const char *w = mbd_model_warnings(m);
    expect_in(w, "'head'");
    expect_in(w, "point mass");
    assert_null(strstr(w, "repaired"));
    assert_int_equal(mbd_model_warning_count(m), 1);
    mbd_model_free(m);
    load("inertia_rounding_noise.urdf", 1, MBD_ERR_INERTIA);
    char where[64];
    char path[600];
    urdf_path(path, sizeof path, "inertia_rounding_noise.urdf");
    snprintf(where, sizeof where, "inertia_rounding_noise.urdf:%lu:",
             line_of(path, "name=\"head\"", "name=\"head\""));
    expect_in(mbd_last_message(), where);
    expect_in(mbd_last_message(), "point mass");
}

/* The second case: the 1e-6 kg antenna with moments (-3.5e-8, 3.5e-8, 9.1e-8). */
static void test_indefinite_tiny_link(void **state)
{
    (void)state;
    char path[600], where[96];
    urdf_path(path, sizeof path, "inertia_indefinite_tiny_link.urdf");
    unsigned long line = line_of(path, "name=\"antenna\"", "<inertia ");
    mbd_model *m = load("inertia_indefinite_tiny_link.urdf", 0, MBD_WARNING);
    const char *w = mbd_model_warnings(m);
    snprintf(where, sizeof where, "link 'antenna' (line %lu): inertia tensor is indefinite", line);
    expect_in(w, where);
    expect_in(w, "principal moments -3.5e-08 3.5e-08 9.1e-08");
    expect_in(w, "principal moments 0 3.5e-08 9.1e-08");
    expect_in(w, "raised by up to 3.5e-08");
    /* the stored tensor: [[0, 3.5e-8, 0], [3.5e-8, 0, 0], [0, 0, 9.1e-8]] with the negative
       moment along (1, -1, 0)/sqrt(2) clipped: 1.75e-8 [[1, 1, 0], [1, 1, 0], [0, 0, 0]]
       + diag(0, 0, 9.1e-8) */
    int b = mbd_model_find_body(m, "antenna");
    assert_true(b >= 0);
    mbd_body_def d;
    TU_OK(mbd_body_def_get(m, b, &d));
    double expect[9] = { 1.75e-8, 1.75e-8, 0, 1.75e-8, 1.75e-8, 0, 0, 0, 9.1e-8 };
    TU_ASSERT_CLOSE("antenna repaired", d.inertia, expect, 9, 1e-13, 9.1e-8);
    check_simulates(m);
    mbd_model_free(m);
    load("inertia_indefinite_tiny_link.urdf", 1, MBD_ERR_INERTIA);
    snprintf(where, sizeof where, "inertia_indefinite_tiny_link.urdf:%lu:", line);
    expect_in(mbd_last_message(), where);
    expect_in(mbd_last_message(), "indefinite");
    expect_in(mbd_last_message(), "'antenna'");
}

/* An indefinite link merged into its parent: repaired before the merge, the warning names the
 * link and its line; the merged body's tensor is the repaired one's, shifted and rotated. */
static void test_indefinite_merged(void **state)
{
    (void)state;
    char path[600], where[96];
    urdf_path(path, sizeof path, "inertia_indefinite_merged.urdf");
    unsigned long line = line_of(path, "name=\"camera_bracket\"", "<inertia ");
    mbd_model *m = load("inertia_indefinite_merged.urdf", 0, MBD_WARNING);
    snprintf(where, sizeof where, "link 'camera_bracket' (line %lu): inertia tensor is indefinite",
             line);
    expect_in(mbd_model_warnings(m), where);
    expect_in(mbd_model_warnings(m), "principal moments 0 0.0015 0.002");
    assert_int_equal(mbd_model_find_body(m, "camera_bracket"), -1);   /* merged away */
    check_simulates(m);
    mbd_model_free(m);
    /* the same without merging: the bracket is a body of its own with the repaired tensor
       ixx = iyy = ixy = 0.00075 (the moment -0.0005 along (1, -1, 0)/sqrt(2) clipped) */
    mbd_urdf_options o = mbd_urdf_default_options();
    o.merge_fixed = 0;
    TU_OK(mbd_urdf_load_file(path, &o, &m));
    mbd_body_def d;
    TU_OK(mbd_body_def_get(m, mbd_model_find_body(m, "camera_bracket"), &d));
    double expect[9] = { 0.00075, 0.00075, 0, 0.00075, 0.00075, 0, 0, 0, 0.002 };
    TU_ASSERT_CLOSE("bracket repaired", d.inertia, expect, 9, 1e-13, 0.002);
    mbd_model_free(m);
    load("inertia_indefinite_merged.urdf", 1, MBD_ERR_INERTIA);
    snprintf(where, sizeof where, "inertia_indefinite_merged.urdf:%lu:", line);
    expect_in(mbd_last_message(), where);
}

/* A moment of -1e-14 on a 2 kg link is PSD within the tolerance: loaded unchanged, without a
 * warning, in strict mode too. */
static void test_slightly_negative(void **state)
{
    (void)state;
    for (int strict = 0; strict < 2; strict++) {
        mbd_model *m = load("inertia_slightly_negative.urdf", strict, MBD_OK);
        assert_int_equal(mbd_model_warning_count(m), 0);
        mbd_body_def d;
        TU_OK(mbd_body_def_get(m, mbd_model_find_body(m, "plate"), &d));
        assert_true(d.inertia[8] == -1e-14);
        mbd_model_free(m);
    }
}

/* A URDF's grossly indefinite tensor (moments -1, 1, 3 on 1 kg) is repaired too. */
static void test_urdf_string(void **state)
{
    (void)state;
    const char *xml = "<robot name=\"x\">\n<link name=\"a\"><inertial>\n<mass value=\"1\"/>\n"
        "<inertia ixx=\"1\" ixy=\"2\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n"
        "</robot>\n";
    mbd_model *m = (mbd_model *)1;
    assert_int_equal(mbd_urdf_load_string(xml, strlen(xml), NULL, &m), MBD_WARNING);
    expect_in(mbd_model_warnings(m), "link 'a' (line 4): inertia tensor is indefinite");
    expect_in(mbd_model_warnings(m), "principal moments 0 1 3");
    mbd_model_free(m);
    mbd_urdf_options o = mbd_urdf_default_options();
    o.strict = 1;
    m = (mbd_model *)1;
    assert_int_equal(mbd_urdf_load_string(xml, strlen(xml), &o, &m), MBD_ERR_INERTIA);
    assert_null(m);
    expect_in(mbd_last_message(), "<string>:4:");
    expect_in(mbd_last_message(), "indefinite");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_add_body_repairs),
        cmocka_unit_test(test_tolerance_rule),
        cmocka_unit_test(test_rounding_noise),
        cmocka_unit_test(test_indefinite_tiny_link),
        cmocka_unit_test(test_indefinite_merged),
        cmocka_unit_test(test_slightly_negative),
        cmocka_unit_test(test_urdf_string),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
