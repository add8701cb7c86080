/*
 * test_identify.c - base parameters and identification: the planar two-link arm's base
 * parameters against the textbook closed form, the H-drive's base parameters recovered from
 * noise-free platform wrenches and from noise-free motor forces (1e-9 relative), and the
 * physical projection of a fit that is not physical; the SuiteSparseQR path for large
 * stacks against the dense one on the same stacks (rank-deficient and full-rank: the same
 * rank, independent columns and mapping; the same fit), and an identification on a stack
 * above the default threshold.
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
#include <sys/wait.h>
#include <unistd.h>

#include "mbd.h"
#include "mbd_derivatives.h"
#include "models/models.h"
#include "hdrive/hdrive.h"
#include "identify/hdrive_identify.h"
#include "internal_access.h"
#include "testutil.h"

/* the rank of a row-major matrix by the library's pivoted QR */
static int rank_of(const double *A, int rows, int cols)
{
    int rank = 0, *ind = calloc((size_t)cols, sizeof *ind);
    double *K = tu_alloc(cols * cols);
    TU_OK(mbd_base_parameters(A, rows, cols, 1e-9, &rank, ind, K));
    free(ind);
    free(K);
    return rank;
}

/* Planar 2R arm in the x-y plane (joints about z, link 1 of length l along x), gravity in
 * the plane. The base parameters (Khalil and Dombre, "Modeling, identification and control
 * of robots", the planar 2R example) are ZZ1 + m2 l^2, MX1 + m2 l, MY1, ZZ2, MX2, MY2. */
static void test_planar_two_link(void **state)
{
    (void)state;
    const double l = 0.7;
    mbd_model *m = mbd_model_create();
    double g[3] = { 0.0, -9.81, 0.0 };
    TU_OK(mbd_model_set_gravity(m, g));
    mbd_body_def b = mbd_body_default();
    b.joint = MBD_JOINT_REVOLUTE;
    b.mass = 2.0;
    b.com[0] = 0.3; b.com[1] = 0.02;
    double I[9] = { 0.01, 0, 0, 0, 0.08, 0, 0, 0, 0.085 };
    memcpy(b.inertia, I, sizeof I);
    TU_OK(mbd_model_add_body(m, &b, NULL));
    b.parent = 0;
    b.pos[0] = l;
    b.mass = 1.2;
    b.com[0] = 0.25; b.com[1] = -0.03;
    TU_OK(mbd_model_add_body(m, &b, NULL));
    TU_OK(mbd_model_finalize(m));
    mbd_data *d = mbd_data_create(m);
    const int ns = 40, rows = 2 * ns, cols = 20;
    double *W = tu_alloc(rows * cols);
    unsigned seed = 3u;
    for (int s = 0; s < ns; s++) {
        double q[2], qd[2], qdd[2];
        models_random_state(m, &seed, q, qd, qdd);
        TU_OK(mbd_regressor(m, d, q, qd, qdd, W + (size_t)2 * s * cols, NULL));
    }
    int rank, ind[20];
    double K[400];
    TU_OK(mbd_base_parameters(W, rows, cols, 0.0, &rank, ind, K));
    assert_int_equal(rank, 6);
    /* the closed form's six functionals (parameter order m, mcx, mcy, mcz, Ixx, Ixy, Ixz,
       Iyy, Iyz, Izz per body) span the same rows as K: stacked, the rank stays 6 */
    double C[6 * 20] = { 0 };
    C[0 * 20 + 9] = 1.0;  C[0 * 20 + 10] = l * l;   /* ZZ1 + m2 l^2 */
    C[1 * 20 + 1] = 1.0;  C[1 * 20 + 10] = l;       /* MX1 + m2 l */
    C[2 * 20 + 2] = 1.0;                            /* MY1 */
    C[3 * 20 + 19] = 1.0;                           /* ZZ2 */
    C[4 * 20 + 11] = 1.0;                           /* MX2 */
    C[5 * 20 + 12] = 1.0;                           /* MY2 */
    assert_int_equal(rank_of(C, 6, 20), 6);
    double KC[12 * 20];
    memcpy(KC, K, sizeof(double) * 6 * 20);
    memcpy(KC + 6 * 20, C, sizeof C);
    assert_int_equal(rank_of(KC, 12, 20), 6);
    /* and W pi = W_B (K pi) for a random pi */
    double pi[20], beta[6], y1[80], y2[80];
    tu_uniform_vec(&seed, pi, 20, -1.0, 1.0);
    for (int i = 0; i < 6; i++) {
        beta[i] = 0.0;
        for (int j = 0; j < 20; j++)
            beta[i] += K[i * 20 + j] * pi[j];
    }
    for (int r = 0; r < rows; r++) {
        y1[r] = y2[r] = 0.0;
        for (int j = 0; j < 20; j++)
            y1[r] += W[r * 20 + j] * pi[j];
        for (int i = 0; i < 6; i++)
            y2[r] += W[r * 20 + ind[i]] * beta[i];
    }
    TU_ASSERT_CLOSE("W pi = W_B K pi", y2, y1, rows, 1e-12, 1.0);
    free(W);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* The H-drive's manipulator (beam and arm, bodies 1 and 2) from noise-free data on random
 * states: the wrench it takes from the platform (the beam's joint wrench, world axes about
 * the world origin), and separately the motor forces (tau of y_LM and phi_RM). */
static void hdrive_case(int from_wrench)
{
    hdrive_params hp;
    hdrive_default_params(&hp);
    mbd_model *m = NULL;
    TU_OK(hdrive_build_model(&hp, &m));
    mbd_data *d = mbd_data_create(m);
    const int nb = 3, np = 10 * nb, cols = 20, per = from_wrench ? 6 : 2, ns = 200;
    const int rows = per * ns;
    double *W = tu_alloc(rows * cols), *y = tu_alloc(rows), *Y = tu_alloc(8 * np);
    double *Yb = tu_alloc(6 * np), pi[30];
    TU_OK(mbd_model_parameters(m, pi));
    unsigned seed = 11u;
    for (int s = 0; s < ns; s++) {
        double q[8], qd[8], qdd[8], tau[8], w[6];
        static const double origin[3] = { 0, 0, 0 };
        models_random_state(m, &seed, q, qd, qdd);
        TU_OK(mbd_regressor(m, d, q, qd, qdd, Y, Yb));
        assert_true(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, tau) >= 0);
        TU_OK(mbd_joint_wrench(m, d, HDRIVE_BEAM, MBD_AXES_WORLD, origin, w));
        for (int r = 0; r < per; r++) {
            const double *src = from_wrench ? Yb + (size_t)r * np : Y + (size_t)(6 + r) * np;
            memcpy(W + (size_t)(per * s + r) * cols, src + 10, cols * sizeof *W);
            y[per * s + r] = from_wrench ? w[r] : tau[6 + r];
        }
    }
    int rank, ind[20];
    double K[400], beta[20], truth[20], pi_id[20];
    TU_OK(mbd_base_parameters(W, rows, cols, 0.0, &rank, ind, K));
    mbd_identification rep = { 0 };
    double prior[20];
    for (int j = 0; j < 20; j++)   /* a prior 30 % off */
        prior[j] = 1.3 * pi[10 + j];
    int rc = mbd_identify(W, y, NULL, rows, cols, K, ind, rank, prior, beta, pi_id, &rep);
    assert_true(rc >= 0);
    for (int i = 0; i < rank; i++) {
        truth[i] = 0.0;
        for (int j = 0; j < cols; j++)
            truth[i] += K[i * cols + j] * pi[10 + j];
    }
    printf("H-drive from %s: rank %d, condition %.3g, residual %.3g, physical %d\n",
           from_wrench ? "the platform wrench" : "the motor forces", rank, rep.condition,
           rep.residual_rms, rep.physical);
    TU_ASSERT_CLOSE(from_wrench ? "H-drive beta from wrench" : "H-drive beta from motors", beta,
                    truth, rank, 1e-9, 0.0);
    for (int i = 0; i < rank; i++)
        assert_true(fabs(beta[i] - truth[i]) <= 1e-9 * fabs(truth[i]) + 1e-13);
    /* the physical parameters reproduce beta and build a model */
    assert_true(rep.base_mismatch < 1e-9);
    double lo;
    TU_OK(mbd_pseudo_inertia_min_eigenvalue(pi_id, 2, &lo, NULL));
    assert_true(lo >= -1e-12);
    free(W); free(y); free(Y); free(Yb);
    mbd_data_free(d);
    mbd_model_free(m);
}

static void test_hdrive_from_wrench(void **state)
{
    (void)state;
    hdrive_case(1);
}

static void test_hdrive_from_motors(void **state)
{
    (void)state;
    hdrive_case(0);
}

/* One free-floating body: its base wrench identifies all ten parameters. Data from
 * parameters that break the triangle inequality give an unphysical fit, which is projected
 * and reported; physical data give MBD_OK and the parameters back. */
static void test_physical_projection(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def b = mbd_body_default();
    b.joint = MBD_JOINT_FLOATING;
    b.mass = 1.5;
    b.com[0] = 0.05;
    double I[9] = { 0.02, 0, 0, 0, 0.03, 0, 0, 0, 0.04 };
    memcpy(b.inertia, I, sizeof I);
    TU_OK(mbd_model_add_body(m, &b, NULL));
    TU_OK(mbd_model_finalize(m));
    mbd_data *d = mbd_data_create(m);
    const int ns = 30, rows = 6 * ns;
    double *W = tu_alloc(rows * 10), *y = tu_alloc(rows), pi[10], bad[10];
    TU_OK(mbd_model_parameters(m, pi));
    memcpy(bad, pi, sizeof bad);
    bad[9] += 0.1;   /* I_zz > I_xx + I_yy about the centre of mass: not physical */
    unsigned seed = 5u;
    for (int s = 0; s < ns; s++) {
        double q[6], qd[6], qdd[6];
        models_random_state(m, &seed, q, qd, qdd);
        TU_OK(mbd_regressor(m, d, q, qd, qdd, NULL, W + (size_t)6 * s * 10));
    }
    int rank, ind[10];
    double K[100], beta[10], out[10];
    TU_OK(mbd_base_parameters(W, rows, 10, 0.0, &rank, ind, K));
    assert_int_equal(rank, 10);
    mbd_identification rep = { 0 };
    for (int r = 0; r < rows; r++) {
        y[r] = 0.0;
        for (int j = 0; j < 10; j++)
            y[r] += W[r * 10 + j] * pi[j];
    }
    TU_OK(mbd_identify(W, y, NULL, rows, 10, K, ind, rank, NULL, beta, out, &rep));
    assert_true(rep.physical);
    TU_ASSERT_CLOSE("physical fit returns pi", out, pi, 10, 1e-10, 0.0);
    for (int r = 0; r < rows; r++) {
        y[r] = 0.0;
        for (int j = 0; j < 10; j++)
            y[r] += W[r * 10 + j] * bad[j];
    }
    assert_int_equal(mbd_identify(W, y, NULL, rows, 10, K, ind, rank, NULL, beta, out, &rep),
                     MBD_WARNING);
    printf("unphysical fit: min eigenvalue %.3g, projected in %d iterations, base mismatch "
           "%.3g\n", rep.min_eigenvalue, rep.iterations, rep.base_mismatch);
    assert_false(rep.physical);
    assert_true(rep.min_eigenvalue < -1e-3);
    assert_true(rep.base_mismatch > 1e-3);
    double lo;
    TU_OK(mbd_pseudo_inertia_min_eigenvalue(out, 1, &lo, NULL));
    assert_true(lo >= -1e-12);
    mbd_model *m2 = NULL;
    assert_true(mbd_model_with_parameters(m, out, &m2) >= 0);
    mbd_model_free(m2);
    /* bad input */
    assert_int_equal(mbd_base_parameters(NULL, rows, 10, 0.0, &rank, ind, K), MBD_ERR_NULL);
    assert_int_equal(mbd_identify(W, y, NULL, rows, 7, K, ind, rank, NULL, beta, out, &rep),
                     MBD_ERR_ARGUMENT);
    free(W); free(y);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* The example program runs, writes its files and recovers the base parameters from exact
 * data (the first row of its noise table: median relative errors below 1e-9). */
static void test_example_runs(void **state)
{
    (void)state;
    const char *build = getenv("MBD_BUILD");
    char exe[1024], cmd[2600], path[1200];
    snprintf(exe, sizeof exe, "%s/examples/identify", build && *build ? build : "build");
    assert_int_equal(access(exe, X_OK), 0);
    snprintf(path, sizeof path, "%s/identify_test_out", build && *build ? build : "build");
    snprintf(cmd, sizeof cmd, "%s --no-plots --out %s", exe, path);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    static char out[65536];
    size_t n = fread(out, 1, sizeof out - 1, p);
    out[n] = '\0';
    int status = pclose(p);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    const char *row = strstr(out, "\n         0 ");
    assert_non_null(row);
    double lvl, wmed, mmed;
    char dash1[8], dash2[8];
    assert_int_equal(sscanf(row, "%lf %lf %7s %lf %7s", &lvl, &wmed, dash1, &mmed, dash2), 5);
    assert_true(wmed < 1e-9 && mmed < 1e-9);
    char f[1300];
    snprintf(f, sizeof f, "%s/prediction.csv", path);
    assert_int_equal(access(f, R_OK), 0);
    snprintf(f, sizeof f, "%s/noise.csv", path);
    assert_int_equal(access(f, R_OK), 0);
}

/* The one-call pipeline other examples use: from exact data the identified model's
 * disturbance wrench is the true one on states it was not identified on. */
static void test_identified_model(void **state)
{
    (void)state;
    hdrive_params hp;
    hdrive_default_params(&hp);
    mbd_model *truth = NULL, *id = NULL;
    TU_OK(hdrive_build_model(&hp, &truth));
    TU_OK(hid_identified_model(&hp, 0.0, 1, 1u, &id));
    mbd_data *d1 = mbd_data_create(truth), *d2 = mbd_data_create(id);
    unsigned seed = 21u;
    static const double origin[3] = { 0, 0, 0 };
    for (int s = 0; s < 5; s++) {
        double q[8], qd[8], qdd[8], tau[8], w1[6], w2[6];
        models_random_state(truth, &seed, q, qd, qdd);
        assert_true(mbd_inverse_dynamics(truth, d1, q, qd, qdd, NULL, 0, tau) >= 0);
        TU_OK(mbd_joint_wrench(truth, d1, HDRIVE_BEAM, MBD_AXES_WORLD, origin, w1));
        assert_true(mbd_inverse_dynamics(id, d2, q, qd, qdd, NULL, 0, tau) >= 0);
        TU_OK(mbd_joint_wrench(id, d2, HDRIVE_BEAM, MBD_AXES_WORLD, origin, w2));
        TU_ASSERT_CLOSE("identified model's wrench", w2, w1, 6, 1e-8, 1.0);
    }
    mbd_data_free(d1);
    mbd_data_free(d2);
    mbd_model_free(truth);
    mbd_model_free(id);
}


/* A stack of ns samples of the arm's Y (7 rows each, 70 columns): rank deficient, as a
 * regressor is. */
static double *arm_stack(int ns, int *rows, int *cols)
{
    mbd_model *m = NULL;
    TU_OK(models_arm7(&m));
    mbd_data *d = mbd_data_create(m);
    const int np = 70;
    double *W = tu_alloc(7 * ns * np);
    unsigned seed = 21u;
    for (int s = 0; s < ns; s++) {
        double q[7], qd[7], qdd[7];
        models_random_state(m, &seed, q, qd, qdd);
        TU_OK(mbd_regressor(m, d, q, qd, qdd, W + (size_t)7 * s * np, NULL));
    }
    *rows = 7 * ns;
    *cols = np;
    mbd_data_free(d);
    mbd_model_free(m);
    return W;
}

/* both paths' base parameters of one stack: the same rank and columns, K to 1e-9 of its
   largest entry */
static void compare_paths(const double *W, int rows, int cols, const char *label)
{
    const long saved = tu_internal_spqr_min_entries();
    int r1, r2, *i1 = calloc((size_t)cols, sizeof *i1), *i2 = calloc((size_t)cols, sizeof *i2);
    double *K1 = tu_alloc(cols * cols), *K2 = tu_alloc(cols * cols);
    tu_internal_set_spqr_min_entries(0x7fffffffL);   /* dense */
    TU_OK(mbd_base_parameters(W, rows, cols, 0.0, &r1, i1, K1));
    tu_internal_set_spqr_min_entries(0);              /* SuiteSparseQR */
    TU_OK(mbd_base_parameters(W, rows, cols, 0.0, &r2, i2, K2));
    tu_internal_set_spqr_min_entries(saved);
    printf("%s: %d x %d, rank %d\n", label, rows, cols, r1);
    assert_int_equal(r1, r2);
    for (int i = 0; i < r1; i++)
        assert_int_equal(i1[i], i2[i]);
    char what[120];
    snprintf(what, sizeof what, "K by SuiteSparseQR against dense, %s", label);
    TU_ASSERT_CLOSE(what, K2, K1, r1 * cols, 1e-9, 1.0);
    free(i1); free(i2); free(K1); free(K2);
}

static void test_spqr_base_parameters(void **state)
{
    (void)state;
    int rows, cols;
    double *W = arm_stack(60, &rows, &cols);
    compare_paths(W, rows, cols, "the arm's stack (rank deficient)");
    /* full rank: the same stack times a random matrix, plus a column that repeats a
       combination of two others (rank one short again) */
    unsigned seed = 5u;
    const int n = 24;
    double *G = tu_alloc(cols * n), *V = tu_alloc(rows * n);
    tu_uniform_vec(&seed, G, cols * n, -1.0, 1.0);
    for (int i = 0; i < rows; i++)
        for (int j = 0; j < n; j++) {
            double s = 0.0;
            for (int k = 0; k < cols; k++)
                s += W[(size_t)i * cols + k] * G[(size_t)k * n + j];
            V[(size_t)i * n + j] = s;
        }
    compare_paths(V, rows, n, "a full-rank stack");
    for (int i = 0; i < rows; i++)
        V[(size_t)i * n + 7] = 2.0 * V[(size_t)i * n + 3] - 0.5 * V[(size_t)i * n + 11];
    compare_paths(V, rows, n, "a stack one short of full rank");
    int r = 0, ind[24];
    double K[24 * 24];
    const long saved = tu_internal_spqr_min_entries();
    tu_internal_set_spqr_min_entries(0);
    TU_OK(mbd_base_parameters(V, rows, n, 0.0, &r, ind, K));
    tu_internal_set_spqr_min_entries(saved);
    assert_int_equal(r, n - 1);
    free(W); free(G); free(V);
}

/* an identification on a stack above the default threshold (so SuiteSparseQR's path)
   against the dense path on the same stack, and against the true parameters */
static void test_spqr_identification(void **state)
{
    (void)state;
    hdrive_params hp;
    hdrive_default_params(&hp);
    mbd_model *m = NULL;
    TU_OK(hdrive_build_model(&hp, &m));
    mbd_data *d = mbd_data_create(m);
    const int np = 30, cols = 20, ns = 2100, rows = 6 * ns;
    assert_true((long)rows * cols >= tu_internal_spqr_min_entries());
    double *W = tu_alloc(rows * cols), *y = tu_alloc(rows), *Yb = tu_alloc(6 * np);
    double *wts = tu_alloc(rows), pi[30];
    TU_OK(mbd_model_parameters(m, pi));
    unsigned seed = 31u;
    for (int s = 0; s < ns; s++) {
        double q[8], qd[8], qdd[8], tau[8], w[6];
        static const double origin[3] = { 0, 0, 0 };
        models_random_state(m, &seed, q, qd, qdd);
        TU_OK(mbd_regressor(m, d, q, qd, qdd, NULL, Yb));
        assert_true(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, tau) >= 0);
        TU_OK(mbd_joint_wrench(m, d, HDRIVE_BEAM, MBD_AXES_WORLD, origin, w));
        for (int r = 0; r < 6; r++) {
            memcpy(W + (size_t)(6 * s + r) * cols, Yb + (size_t)r * np + 10, cols * sizeof *W);
            y[6 * s + r] = w[r];
            wts[6 * s + r] = 1.0 + (r % 3);
        }
    }
    int rank, rank2, ind[20], ind2[20];
    double K[400], K2[400], beta[20], beta2[20], sd[20], sd2[20], truth[20], pi1[20], pi2[20];
    double prior[20];
    for (int j = 0; j < 20; j++)
        prior[j] = 1.3 * pi[10 + j];
    mbd_identification rep = { 0 }, rep2 = { 0 };
    rep.std_dev = sd;
    rep2.std_dev = sd2;
    TU_OK(mbd_base_parameters(W, rows, cols, 0.0, &rank, ind, K));
    assert_true((long)rows * (rank + 1) >= tu_internal_spqr_min_entries());   /* both paths */
    assert_true(mbd_identify(W, y, wts, rows, cols, K, ind, rank, prior, beta, pi1, &rep) >= 0);
    const long saved = tu_internal_spqr_min_entries();
    tu_internal_set_spqr_min_entries(0x7fffffffL);
    TU_OK(mbd_base_parameters(W, rows, cols, 0.0, &rank2, ind2, K2));
    assert_true(mbd_identify(W, y, wts, rows, cols, K2, ind2, rank2, prior, beta2, pi2, &rep2) >= 0);
    tu_internal_set_spqr_min_entries(saved);
    assert_int_equal(rank, rank2);
    for (int i = 0; i < rank; i++)
        assert_int_equal(ind[i], ind2[i]);
    TU_ASSERT_CLOSE("SuiteSparseQR identification: beta against dense", beta, beta2, rank,
                    1e-10, 0.0);
    TU_ASSERT_CLOSE("SuiteSparseQR identification: pi against dense", pi1, pi2, cols, 1e-8,
                    0.0);
    assert_true(fabs(rep.condition - rep2.condition) <= 1e-8 * rep2.condition);
    assert_true(fabs(rep.residual_rms - rep2.residual_rms) <= 1e-6 * fabs(y[0]) + 1e-12);
    for (int i = 0; i < rank; i++)
        truth[i] = 0.0;
    for (int i = 0; i < rank; i++)
        for (int j = 0; j < cols; j++)
            truth[i] += K[i * cols + j] * pi[10 + j];
    TU_ASSERT_CLOSE("SuiteSparseQR identification: beta against the truth", beta, truth, rank,
                    1e-9, 0.0);
    printf("SuiteSparseQR identification: %d x %d, rank %d, condition %.3g\n", rows, cols,
           rank, rep.condition);
    free(W); free(y); free(Yb); free(wts);
    mbd_data_free(d);
    mbd_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_planar_two_link),
        cmocka_unit_test(test_hdrive_from_wrench),
        cmocka_unit_test(test_hdrive_from_motors),
        cmocka_unit_test(test_physical_projection),
        cmocka_unit_test(test_example_runs),
        cmocka_unit_test(test_identified_model),
        cmocka_unit_test(test_spqr_base_parameters),
        cmocka_unit_test(test_spqr_identification),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
