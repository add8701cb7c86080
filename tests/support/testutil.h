/*
 * testutil.h - the harness shared by the test programs (tests/support): seeded random
 * generators, relative comparison of arrays, finite differences along a curve, small linear
 * algebra, random states, and a standard list of random-tree cases with a runner that
 * applies one check to each of them. Tests that must read the library's internals do so
 * through internal_access.h, nowhere else.
 *
 * Include it after <cmocka.h>: TU_ASSERT_CLOSE expands to a cmocka assertion.
 */
#ifndef TESTUTIL_H
#define TESTUTIL_H

#include <stdint.h>

#include "mbd.h"

/* ---- random numbers (own splitmix-style generator; same sequence everywhere) ------------- */

double tu_uniform(unsigned *state, double lo, double hi);
void tu_uniform_vec(unsigned *state, double *v, int n, double lo, double hi);
int tu_uniform_int(unsigned *state, int n); /* 0 .. n-1 */
/* xorshift64* on a 64-bit state (nonzero): uniform in [lo, hi) with 53 random bits */
double tu_xorshift_uniform(uint64_t *state, double lo, double hi);

/* ---- comparisons ------------------------------------------------------------------------ */

double tu_max_abs(const double *a, int n);
/* max |a_i - b_i| / max(scale_floor, max |a|, max |b|) */
double tu_rel_diff(const double *a, const double *b, int n, double scale_floor);
/* Whether tu_rel_diff(a, b, n, scale_floor) <= rtol. On failure prints what, the worst entry and
 * both arrays (first entries) to stdout. Records the worst ratio diff/rtol seen per label;
 * tu_print_margins prints them (used to show how much room each tolerance leaves). */
int tu_close(const char *what, const double *a, const double *b, int n, double rtol,
             double scale_floor);
void tu_print_margins(void);

#define TU_ASSERT_CLOSE(what, a, b, n, rtol, scale_floor) \
    assert_true(tu_close((what), (a), (b), (n), (rtol), (scale_floor)))
/* an mbd call that must succeed (MBD_OK, or a warning); prints the library's message */
#define TU_OK(call) assert_true(tu_ok((call), #call))
int tu_ok(int status, const char *expr);
/* failures reported by tu_close so far (all labels) */
long tu_failure_count(void);
/* Entrywise |got_i - want_i| <= tol * max(max |want|, scale_floor); fails the test on the
 * first entry that is not, printing it. */
void tu_assert_rel_close(const double *got, const double *want, int n, double tol,
                         double scale_floor, const char *what);

/* ---- files ------------------------------------------------------------------------------ */

/* The whole file, NUL-terminated (asserts it can be read); its length (without the NUL) goes
 * to *length unless length is NULL. Free it with free(). */
char *tu_read_file(const char *path, size_t *length);

/* ---- finite differences ----------------------------------------------------------------- */

/* a vector-valued function of one variable: writes n values of f(t) into out */
typedef void (*tu_curve_fn)(void *ctx, double t, double *out);

/* Central difference of f at t = 0, step h, order 2, 4 or 6 (error O(h^order)). */
void tu_fd_derivative(tu_curve_fn f, void *ctx, int n, double h, int order, double *d);

/* q(t) = q + qd t + qdd t^2 / 2 and qd(t) = qd + qdd t (either output may be NULL);
 * qd or qdd NULL count as zero. Valid when nq == nv (Tait-Bryan coordinates). */
void tu_trajectory(int n, const double *q, const double *qd, const double *qdd, double t,
                   double *qt, double *qdt);

/* ---- small linear algebra --------------------------------------------------------------- */

double *tu_alloc(int n);              /* zeroed, n >= 0, never NULL (fails the test) */
void tu_cross(double out[3], const double a[3], const double b[3]);
void tu_mat3_vec(double out[3], const double R[9], const double v[3]);   /* R v */
void tu_mat3t_vec(double out[3], const double R[9], const double v[3]);  /* R^T v */
void tu_mat3_mul(double out[9], const double A[9], const double B[9]);   /* A B */
void tu_matvec(double *out, const double *A, const double *x, int rows, int cols);
/* Whether the symmetric n x n matrix A is positive definite (a Cholesky factorisation
 * succeeds with all pivots > 0); A is not changed. */
int tu_cholesky_ok(const double *A, int n);
/* Hand-written rotations and the rate matrix E of eq 30 (independent of the library). */
void tu_rot_x(double R[9], double a);
void tu_rot_y(double R[9], double a);
void tu_rot_z(double R[9], double a);
void tu_tait_bryan(double R[9], double theta, double psi, double phi); /* Rx Ry Rz */
void tu_rate_matrix(double E[9], double theta, double psi);
/* dE/dt of eq 30's E along the rates (theta_dot, psi_dot) */
void tu_rate_matrix_dot(double Ed[9], double theta, double psi, double theta_dot,
                        double psi_dot);

/* ---- standard random-tree cases ---------------------------------------------------------- */

typedef struct tu_case {
    int n;             /* bodies */
    unsigned seed;
    int mask;          /* joint types, (1 << MBD_JOINT_*) bits */
    int floating;      /* floating root */
    char label[96];
} tu_case;

/* The cases cover every joint type alone and in mixtures, 1..40 bodies, fixed and floating
 * roots, each with its own seed. */
int tu_case_count(void);
void tu_case_get(int k, tu_case *c);
/* Builds case k's model (asserts success) and its workspace. */
void tu_case_build(int k, tu_case *c, mbd_model **model, mbd_data **data);

/* ---- running a check over models ---------------------------------------------------------- */

/* A check of one model with its workspace: draws its inputs from *seed and returns the
 * number of failed comparisons (0: passed), label naming the model in its messages. */
typedef int (*tu_check_fn)(const mbd_model *m, mbd_data *d, unsigned *seed, const char *label);

/* check on every standard case, each with the seed case.seed ^ salt (a test's own salt
 * keeps its random states apart from other tests'); returns the failures. */
int tu_check_cases(tu_check_fn check, unsigned salt);
/* check on a model (asserted non-NULL) with a new workspace; frees both. */
int tu_check_model(mbd_model *m, tu_check_fn check, unsigned seed, const char *label);
/* check on the hand-made models of examples/models: the arm (models_arm7) and a chain of
 * every joint type in each of the nsizes sizes. The k-th chain of type t gets the seed
 * seed0 + step * (t + 2) + k, the arm seed0 + step. Returns the failures. */
int tu_check_shared_models(tu_check_fn check, const int *sizes, int nsizes, unsigned seed0,
                           unsigned step);

/* ---- random states ------------------------------------------------------------------------- */

/* q, qd, qdd drawn by models_random_state and tau zeroed, each nv long; the model must have
 * nq == nv (Tait-Bryan coordinates). */
typedef struct tu_state {
    int nv;
    double *q, *qd, *qdd, *tau;
} tu_state;
void tu_state_new(tu_state *s, const mbd_model *m, unsigned *seed);
void tu_state_free(tu_state *s);

#endif /* TESTUTIL_H */
