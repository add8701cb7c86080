/*
 * test_rotation.c - the Tait-Bryan and rpy helpers of mbd.h against matrices written out
 * by hand from the paper (appendix A, eqs 19-22; eq 30) and against finite differences.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "mbd.h"
#include "testutil.h"

#define PI 3.14159265358979323846

/* ---- small helpers ------------------------------------------------------------------ */

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;

/* xorshift64*: deterministic, so a failure can be reproduced */
static double uniform(double lo, double hi)
{
    return tu_xorshift_uniform(&rng_state, lo, hi);
}

static void random_angles(double tb[3])
{
    tb[0] = uniform(-PI, PI);
    tb[1] = uniform(-0.49 * PI, 0.49 * PI);
    tb[2] = uniform(-PI, PI);
}

static void matmul3(double C[9], const double A[9], const double B[9])
{
    double T[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double s = 0.0;
            for (int k = 0; k < 3; k++)
                s += A[3 * i + k] * B[3 * k + j];
            T[3 * i + j] = s;
        }
    memcpy(C, T, sizeof T);
}

static void transpose3(double At[9], const double A[9])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            At[3 * j + i] = A[3 * i + j];
}

static void matvec3(double y[3], const double A[9], const double x[3])
{
    for (int i = 0; i < 3; i++)
        y[i] = A[3 * i] * x[0] + A[3 * i + 1] * x[1] + A[3 * i + 2] * x[2];
}

static double max_abs_diff(const double *a, const double *b, int n)
{
    double m = 0.0;
    for (int i = 0; i < n; i++) {
        double d = fabs(a[i] - b[i]);
        if (!(d <= m))
            m = d; /* also catches NaN */
    }
    return m;
}

static void assert_close(const double *got, const double *want, int n, double tol,
                         const char *what)
{
    double d = max_abs_diff(got, want, n);
    if (!(d <= tol)) {
        print_error("%s: max abs difference %.3e > %.3e\n", what, d, tol);
        for (int i = 0; i < n; i++)
            print_error("  [%d] got % .17e want % .17e\n", i, got[i], want[i]);
        fail();
    }
}

/* the paper's passive elementary matrices, eqs 19-21 */
static void paper_A_x(double A[9], double t)
{
    double c = cos(t), s = sin(t);
    double M[9] = {1, 0, 0, 0, c, s, 0, -s, c};
    memcpy(A, M, sizeof M);
}
static void paper_A_y(double A[9], double t)
{
    double c = cos(t), s = sin(t);
    double M[9] = {c, 0, -s, 0, 1, 0, s, 0, c};
    memcpy(A, M, sizeof M);
}
static void paper_A_z(double A[9], double t)
{
    double c = cos(t), s = sin(t);
    double M[9] = {c, s, 0, -s, c, 0, 0, 0, 1};
    memcpy(A, M, sizeof M);
}

/* eq 22 typed in element by element: A^10 = A_z(phi) A_y(psi) A_x(theta) */
static void paper_eq22(double A[9], const double tb[3])
{
    double ct = cos(tb[0]), st = sin(tb[0]);
    double cs = cos(tb[1]), ss = sin(tb[1]);
    double cp = cos(tb[2]), sp = sin(tb[2]);
    A[0] = cs * cp;
    A[1] = ct * sp + st * ss * cp;
    A[2] = st * sp - ct * ss * cp;
    A[3] = -cs * sp;
    A[4] = ct * cp - st * ss * sp;
    A[5] = st * cp + ct * ss * sp;
    A[6] = ss;
    A[7] = -st * cs;
    A[8] = ct * cs;
}

/* eq 30 as printed: the world angular velocity for the given rates */
static void paper_eq30_omega(double w[3], const double tb[3], const double rates[3])
{
    double ct = cos(tb[0]), st = sin(tb[0]);
    double cs = cos(tb[1]), ss = sin(tb[1]);
    w[0] = rates[0] + rates[2] * ss;
    w[1] = rates[1] * ct - rates[2] * cs * st;
    w[2] = rates[2] * cs * ct + rates[1] * st;
}

/* active elementary rotations, written by hand (columns are the rotated axes) */
static void active_Rx(double R[9], double t)
{
    double c = cos(t), s = sin(t);
    double M[9] = {1, 0, 0, 0, c, -s, 0, s, c};
    memcpy(R, M, sizeof M);
}
static void active_Ry(double R[9], double t)
{
    double c = cos(t), s = sin(t);
    double M[9] = {c, 0, s, 0, 1, 0, -s, 0, c};
    memcpy(R, M, sizeof M);
}
static void active_Rz(double R[9], double t)
{
    double c = cos(t), s = sin(t);
    double M[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
    memcpy(R, M, sizeof M);
}

/* ---- mbd_rotation_from_tait_bryan --------------------------------------------------- */

/* our typed-in eq 22 is the product of eqs 21, 20, 19 (guards the reference itself) */
static void test_typed_eq22_is_product_of_eqs19_to_21(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double tb[3], Ax[9], Ay[9], Az[9], P[9], A22[9];
        random_angles(tb);
        paper_A_x(Ax, tb[0]);
        paper_A_y(Ay, tb[1]);
        paper_A_z(Az, tb[2]);
        matmul3(P, Ay, Ax);
        matmul3(P, Az, P);
        paper_eq22(A22, tb);
        assert_close(A22, P, 9, 1e-15, "eq 22 vs A_z A_y A_x");
    }
}

/* R = (A^10)^T: the engine's active rotation is the transpose of the paper's eq 22 */
static void test_rotation_from_tait_bryan_is_transpose_of_eq22(void **state)
{
    (void)state;
    for (int k = 0; k < 500; k++) {
        double tb[3], R[9], A[9], At[9];
        random_angles(tb);
        if (k % 5 == 0)
            tb[1] = uniform(-PI, PI); /* also outside the principal range */
        mbd_rotation_from_tait_bryan(R, tb);
        paper_eq22(A, tb);
        transpose3(At, A);
        assert_close(R, At, 9, 1e-15, "R vs (A^10)^T");
    }
}

/* R = Rx(theta) Ry(psi) Rz(phi) with active elementary rotations */
static void test_rotation_from_tait_bryan_is_intrinsic_xyz(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double tb[3], R[9], X[9], Y[9], Z[9], P[9];
        random_angles(tb);
        mbd_rotation_from_tait_bryan(R, tb);
        active_Rx(X, tb[0]);
        active_Ry(Y, tb[1]);
        active_Rz(Z, tb[2]);
        matmul3(P, Y, Z);
        matmul3(P, X, P);
        assert_close(R, P, 9, 1e-15, "R vs Rx Ry Rz");
    }
}

/* a single angle turns the frame the right way: theta about e1 takes e2 towards e3 */
static void test_rotation_single_angles_turn_positive_way(void **state)
{
    (void)state;
    double a = 0.4, R[9];
    double tb_x[3] = {a, 0, 0}, tb_y[3] = {0, a, 0}, tb_z[3] = {0, 0, a};
    /* columns of R are the body axes in parent coordinates */
    mbd_rotation_from_tait_bryan(R, tb_x);
    double e2x[3] = {R[1], R[4], R[7]}, w2x[3] = {0, cos(a), sin(a)};
    assert_close(e2x, w2x, 3, 1e-15, "theta: e2 column");
    mbd_rotation_from_tait_bryan(R, tb_y);
    double e3y[3] = {R[2], R[5], R[8]}, w3y[3] = {sin(a), 0, cos(a)};
    assert_close(e3y, w3y, 3, 1e-15, "psi: e3 column");
    mbd_rotation_from_tait_bryan(R, tb_z);
    double e1z[3] = {R[0], R[3], R[6]}, w1z[3] = {cos(a), sin(a), 0};
    assert_close(e1z, w1z, 3, 1e-15, "phi: e1 column");
}

/* ---- mbd_tait_bryan_rate_matrix ----------------------------------------------------- */

static void test_rate_matrix_matches_eq30(void **state)
{
    (void)state;
    for (int k = 0; k < 300; k++) {
        double tb[3], E[9];
        random_angles(tb);
        mbd_tait_bryan_rate_matrix(E, tb);
        /* column j of E is eq 30 evaluated for the j-th unit rate */
        for (int j = 0; j < 3; j++) {
            double r[3] = {0, 0, 0}, w[3], col[3] = {E[j], E[3 + j], E[6 + j]};
            r[j] = 1.0;
            paper_eq30_omega(w, tb, r);
            assert_close(col, w, 3, 1e-15, "E column vs eq 30");
        }
    }
}

/* E ignores phi: eq 30 depends on theta and psi only */
static void test_rate_matrix_does_not_depend_on_phi(void **state)
{
    (void)state;
    double tb1[3] = {0.3, -0.7, 0.0}, tb2[3] = {0.3, -0.7, 2.1}, E1[9], E2[9];
    mbd_tait_bryan_rate_matrix(E1, tb1);
    mbd_tait_bryan_rate_matrix(E2, tb2);
    assert_close(E1, E2, 9, 0.0, "E(phi=0) vs E(phi=2.1)");
}

/* omega_hat = Rdot R^T by central differences along tb(t) = tb0 + t rates equals E rates */
static void test_rate_matrix_gives_angular_velocity_of_R(void **state)
{
    (void)state;
    const double h = 1e-5;
    for (int k = 0; k < 200; k++) {
        double tb[3], rates[3], tp[3], tm[3], Rp[9], Rm[9], R[9], Rt[9], Rd[9], W[9];
        random_angles(tb);
        for (int i = 0; i < 3; i++) {
            rates[i] = uniform(-2.0, 2.0);
            tp[i] = tb[i] + h * rates[i];
            tm[i] = tb[i] - h * rates[i];
        }
        mbd_rotation_from_tait_bryan(Rp, tp);
        mbd_rotation_from_tait_bryan(Rm, tm);
        mbd_rotation_from_tait_bryan(R, tb);
        for (int i = 0; i < 9; i++)
            Rd[i] = (Rp[i] - Rm[i]) / (2.0 * h);
        transpose3(Rt, R);
        matmul3(W, Rd, Rt);
        /* W must be skew: its symmetric part is zero */
        double sym[9], zero[9] = {0};
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                sym[3 * i + j] = 0.5 * (W[3 * i + j] + W[3 * j + i]);
        assert_close(sym, zero, 9, 1e-8, "symmetric part of Rdot R^T");
        double w_fd[3] = {W[7], W[2], W[3]}, E[9], w[3];
        mbd_tait_bryan_rate_matrix(E, tb);
        matvec3(w, E, rates);
        assert_close(w, w_fd, 3, 1e-8, "E rates vs finite-difference omega");
    }
}

/* ---- mbd_tait_bryan_from_rotation --------------------------------------------------- */

static double wrap_angle(double a)
{
    while (a > PI)
        a -= 2.0 * PI;
    while (a <= -PI)
        a += 2.0 * PI;
    return a;
}

static void test_tait_bryan_from_rotation_round_trip(void **state)
{
    (void)state;
    for (int k = 0; k < 1000; k++) {
        double tb[3], R[9], back[3], R2[9];
        random_angles(tb);
        mbd_rotation_from_tait_bryan(R, tb);
        assert_int_equal(mbd_tait_bryan_from_rotation(back, R), MBD_OK);
        double d[3] = {wrap_angle(back[0] - tb[0]), back[1] - tb[1],
                       wrap_angle(back[2] - tb[2])};
        double zero[3] = {0, 0, 0};
        assert_close(d, zero, 3, 1e-12, "angles back");
        mbd_rotation_from_tait_bryan(R2, back);
        assert_close(R2, R, 9, 1e-14, "R from angles back");
    }
}

/* angles outside the principal range come back as an equivalent triple */
static void test_tait_bryan_from_rotation_any_angles_reconstruct(void **state)
{
    (void)state;
    for (int k = 0; k < 500; k++) {
        double tb[3], R[9], back[3], R2[9];
        for (int i = 0; i < 3; i++)
            tb[i] = uniform(-3.0 * PI, 3.0 * PI);
        mbd_rotation_from_tait_bryan(R, tb);
        assert_int_equal(mbd_tait_bryan_from_rotation(back, R), MBD_OK);
        assert_true(back[1] >= -PI / 2 - 1e-15 && back[1] <= PI / 2 + 1e-15);
        mbd_rotation_from_tait_bryan(R2, back);
        assert_close(R2, R, 9, 1e-14, "R from angles back");
    }
}

static void check_gimbal_lock(double psi)
{
    for (int k = 0; k < 200; k++) {
        double tb[3] = {uniform(-PI, PI), psi, uniform(-PI, PI)}, R[9], back[3], R2[9];
        mbd_rotation_from_tait_bryan(R, tb);
        assert_int_equal(mbd_tait_bryan_from_rotation(back, R), MBD_OK);
        assert_true(isfinite(back[0]) && isfinite(back[1]) && isfinite(back[2]));
        assert_true(fabs(back[1] - psi) < 1e-7);
        /* documented: phi is set to 0 and theta carries the remaining angle */
        assert_true(back[2] == 0.0);
        mbd_rotation_from_tait_bryan(R2, back);
        assert_close(R2, R, 9, 1e-14, "R from angles at gimbal lock");
    }
}

static void test_tait_bryan_from_rotation_gimbal_lock_plus(void **state)
{
    (void)state;
    check_gimbal_lock(PI / 2);
}

static void test_tait_bryan_from_rotation_gimbal_lock_minus(void **state)
{
    (void)state;
    check_gimbal_lock(-PI / 2);
}

/* near (not at) gimbal lock the angles are ill-conditioned but R must still come back.
 * R is passed through (R Q) Q^T so that its small entries carry absolute rounding
 * errors, as a rotation from a kinematic chain would. */
static void test_tait_bryan_from_rotation_near_gimbal_lock_reconstructs(void **state)
{
    (void)state;
    const double delta[] = {1e-2, 1e-4, 1e-6, 1e-8, 1e-13, 1e-15};
    for (int d = 0; d < 6; d++)
        for (int k = 0; k < 100; k++) {
            double sign = (k % 2) ? 1.0 : -1.0;
            double tb[3] = {uniform(-PI, PI), sign * (PI / 2 - delta[d]), uniform(-PI, PI)};
            double tq[3], Q[9], Qt[9], R[9], back[3], R2[9];
            random_angles(tq);
            mbd_rotation_from_tait_bryan(Q, tq);
            transpose3(Qt, Q);
            mbd_rotation_from_tait_bryan(R, tb);
            matmul3(R, R, Q);
            matmul3(R, R, Qt);
            assert_int_equal(mbd_tait_bryan_from_rotation(back, R), MBD_OK);
            mbd_rotation_from_tait_bryan(R2, back);
            assert_close(R2, R, 9, 1e-12, "R from angles near gimbal lock");
        }
}

static void test_tait_bryan_from_rotation_rejects_non_rotations(void **state)
{
    (void)state;
    double tb[3] = {0.2, 0.3, -0.4}, R[9], back[3];
    mbd_rotation_from_tait_bryan(R, tb);

    double scaled[9], reflected[9], sheared[9], perturbed[9];
    for (int i = 0; i < 9; i++) {
        scaled[i] = 1.01 * R[i];
        reflected[i] = R[i];
        sheared[i] = R[i];
        perturbed[i] = R[i];
    }
    for (int i = 0; i < 3; i++)
        reflected[3 * i + 2] = -R[3 * i + 2]; /* det -1, still orthogonal */
    sheared[1] += 0.3;
    perturbed[4] += 1e-6;
    double zero[9] = {0};

    assert_int_equal(mbd_tait_bryan_from_rotation(back, scaled), MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_tait_bryan_from_rotation(back, reflected), MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_tait_bryan_from_rotation(back, sheared), MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_tait_bryan_from_rotation(back, perturbed), MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_tait_bryan_from_rotation(back, zero), MBD_ERR_ARGUMENT);
}

/* within the documented 1e-9 a rotation is accepted */
static void test_tait_bryan_from_rotation_accepts_rounding_noise(void **state)
{
    (void)state;
    double tb[3] = {-1.2, 0.8, 2.5}, R[9], back[3];
    mbd_rotation_from_tait_bryan(R, tb);
    R[0] += 1e-13;
    R[5] -= 1e-13;
    assert_int_equal(mbd_tait_bryan_from_rotation(back, R), MBD_OK);
    assert_true(fabs(back[0] - tb[0]) < 1e-11 && fabs(back[1] - tb[1]) < 1e-11 &&
                fabs(back[2] - tb[2]) < 1e-11);
}

static void test_tait_bryan_from_rotation_nan_is_an_error(void **state)
{
    (void)state;
    double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, NAN}, back[3];
    assert_true(mbd_tait_bryan_from_rotation(back, R) < 0);
}

/* ---- mbd_tait_bryan_rates ------------------------------------------------------------ */

static void test_tait_bryan_rates_inverts_rate_matrix(void **state)
{
    (void)state;
    for (int k = 0; k < 500; k++) {
        double tb[3], omega[3], rates[3], E[9], w[3];
        random_angles(tb);
        for (int i = 0; i < 3; i++)
            omega[i] = uniform(-5.0, 5.0);
        assert_int_equal(mbd_tait_bryan_rates(rates, tb, omega), MBD_OK);
        mbd_tait_bryan_rate_matrix(E, tb);
        matvec3(w, E, rates);
        /* |E^-1| grows like 1/cos psi: scale the tolerance with it */
        double tol = 1e-13 * 5.0 / fabs(cos(tb[1]));
        assert_close(w, omega, 3, tol, "E rates vs omega");
    }
}

static void test_tait_bryan_rates_of_E_times_rates_is_identity(void **state)
{
    (void)state;
    for (int k = 0; k < 500; k++) {
        double tb[3], r[3], E[9], w[3], back[3];
        random_angles(tb);
        for (int i = 0; i < 3; i++)
            r[i] = uniform(-5.0, 5.0);
        mbd_tait_bryan_rate_matrix(E, tb);
        matvec3(w, E, r);
        assert_int_equal(mbd_tait_bryan_rates(back, tb, w), MBD_OK);
        double tol = 1e-13 * 5.0 / (cos(tb[1]) * cos(tb[1]));
        assert_close(back, r, 3, tol, "rates back");
    }
}

static void test_tait_bryan_rates_singular_at_gimbal_lock(void **state)
{
    (void)state;
    const double psis[] = {PI / 2, -PI / 2, 3 * PI / 2, PI / 2 + 1e-14};
    for (int i = 0; i < 4; i++) {
        double tb[3] = {0.3, psis[i], -1.1}, omega[3] = {0.1, 0.2, 0.3};
        double rates[3] = {7.0, 8.0, 9.0};
        assert_int_equal(mbd_tait_bryan_rates(rates, tb, omega), MBD_ERR_SINGULAR);
        /* left untouched: no NaN or Inf written */
        assert_true(rates[0] == 7.0 && rates[1] == 8.0 && rates[2] == 9.0);
        assert_true(strlen(mbd_last_message()) > 0);
    }
}

/* just outside the 1e-12 threshold the rates are computed and finite */
static void test_tait_bryan_rates_close_to_gimbal_lock_still_solves(void **state)
{
    (void)state;
    double tb[3] = {0.3, PI / 2 - 1e-8, -1.1}, omega[3] = {0.1, 0.2, 0.3}, rates[3];
    assert_int_equal(mbd_tait_bryan_rates(rates, tb, omega), MBD_OK);
    assert_true(isfinite(rates[0]) && isfinite(rates[1]) && isfinite(rates[2]));
    double E[9], w[3];
    mbd_tait_bryan_rate_matrix(E, tb);
    matvec3(w, E, rates);
    assert_close(w, omega, 3, 1e-6, "E rates vs omega near lock");
}

/* ---- mbd_rotation_from_rpy ----------------------------------------------------------- */

/* URDF rpy written out by hand: R = Rz(yaw) Ry(pitch) Rx(roll), element by element */
static void test_rotation_from_rpy_matches_RzRyRx(void **state)
{
    (void)state;
    for (int k = 0; k < 300; k++) {
        double rpy[3], R[9], W[9];
        random_angles(rpy);
        double cr = cos(rpy[0]), sr = sin(rpy[0]);
        double cp = cos(rpy[1]), sp = sin(rpy[1]);
        double cy = cos(rpy[2]), sy = sin(rpy[2]);
        W[0] = cy * cp;
        W[1] = cy * sp * sr - sy * cr;
        W[2] = cy * sp * cr + sy * sr;
        W[3] = sy * cp;
        W[4] = sy * sp * sr + cy * cr;
        W[5] = sy * sp * cr - cy * sr;
        W[6] = -sp;
        W[7] = cp * sr;
        W[8] = cp * cr;
        mbd_rotation_from_rpy(R, rpy);
        assert_close(R, W, 9, 1e-15, "rpy vs hand-written Rz Ry Rx");
        /* and the hand-written form is the product of the elementary rotations */
        double X[9], Y[9], Z[9], P[9];
        active_Rx(X, rpy[0]);
        active_Ry(Y, rpy[1]);
        active_Rz(Z, rpy[2]);
        matmul3(P, Y, X);
        matmul3(P, Z, P);
        assert_close(W, P, 9, 1e-15, "hand-written rpy vs product");
    }
}

/* the same three numbers mean different rotations in the two conventions */
static void test_rpy_differs_from_tait_bryan_with_same_numbers(void **state)
{
    (void)state;
    double a[3] = {0.3, 0.5, 0.7}, Rr[9], Rt[9];
    mbd_rotation_from_rpy(Rr, a);
    mbd_rotation_from_tait_bryan(Rt, a);
    assert_true(max_abs_diff(Rr, Rt, 9) > 0.1);
    /* a single-axis rotation is the same in both */
    double b[3] = {0.0, 0.9, 0.0};
    mbd_rotation_from_rpy(Rr, b);
    mbd_rotation_from_tait_bryan(Rt, b);
    assert_close(Rr, Rt, 9, 1e-15, "pitch only");
    /* extrinsic z-y-x with reversed numbers is the intrinsic x-y-z: rpy(phi, psi, theta)
     * = Rz(theta) Ry(psi) Rx(phi), which is not Rx(theta) Ry(psi) Rz(phi) in general */
    double c[3] = {0.7, 0.5, 0.3};
    mbd_rotation_from_rpy(Rr, c);
    mbd_rotation_from_tait_bryan(Rt, a);
    assert_true(max_abs_diff(Rr, Rt, 9) > 0.1);
}

/* the transpose of an rpy rotation is a Tait-Bryan rotation with negated, reversed angles:
 * (Rz(c) Ry(b) Rx(a))^T = Rx(-a) Ry(-b) Rz(-c) */
static void test_rpy_transpose_is_tait_bryan_of_negated_angles(void **state)
{
    (void)state;
    for (int k = 0; k < 200; k++) {
        double a[3], Rr[9], Rrt[9], Rt[9];
        random_angles(a);
        double n[3] = {-a[0], -a[1], -a[2]};
        mbd_rotation_from_rpy(Rr, a);
        transpose3(Rrt, Rr);
        mbd_rotation_from_tait_bryan(Rt, n);
        assert_close(Rrt, Rt, 9, 1e-15, "rpy^T vs tb(-a)");
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_typed_eq22_is_product_of_eqs19_to_21),
        cmocka_unit_test(test_rotation_from_tait_bryan_is_transpose_of_eq22),
        cmocka_unit_test(test_rotation_from_tait_bryan_is_intrinsic_xyz),
        cmocka_unit_test(test_rotation_single_angles_turn_positive_way),
        cmocka_unit_test(test_rate_matrix_matches_eq30),
        cmocka_unit_test(test_rate_matrix_does_not_depend_on_phi),
        cmocka_unit_test(test_rate_matrix_gives_angular_velocity_of_R),
        cmocka_unit_test(test_tait_bryan_from_rotation_round_trip),
        cmocka_unit_test(test_tait_bryan_from_rotation_any_angles_reconstruct),
        cmocka_unit_test(test_tait_bryan_from_rotation_gimbal_lock_plus),
        cmocka_unit_test(test_tait_bryan_from_rotation_gimbal_lock_minus),
        cmocka_unit_test(test_tait_bryan_from_rotation_near_gimbal_lock_reconstructs),
        cmocka_unit_test(test_tait_bryan_from_rotation_rejects_non_rotations),
        cmocka_unit_test(test_tait_bryan_from_rotation_accepts_rounding_noise),
        cmocka_unit_test(test_tait_bryan_from_rotation_nan_is_an_error),
        cmocka_unit_test(test_tait_bryan_rates_inverts_rate_matrix),
        cmocka_unit_test(test_tait_bryan_rates_of_E_times_rates_is_identity),
        cmocka_unit_test(test_tait_bryan_rates_singular_at_gimbal_lock),
        cmocka_unit_test(test_tait_bryan_rates_close_to_gimbal_lock_still_solves),
        cmocka_unit_test(test_rotation_from_rpy_matches_RzRyRx),
        cmocka_unit_test(test_rpy_differs_from_tait_bryan_with_same_numbers),
        cmocka_unit_test(test_rpy_transpose_is_tait_bryan_of_negated_angles),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
