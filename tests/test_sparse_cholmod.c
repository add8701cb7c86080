/*
 * test_sparse_cholmod.c - a constraint set that reports the sparse solver solves through
 * CHOLMOD's factor of M, not by the dense path.
 *
 * The Makefile links this test with -Wl,--wrap for CHOLMOD's factorisation and solves, so
 * the library's calls land in the counting wrappers below. Checked, on a 60-body tree with
 * loop closures and prescribed coordinates:
 *   - a SPARSE set (chosen, or picked by AUTO) factorises M with CHOLMOD on every solve, and
 *     a DENSE set never calls CHOLMOD;
 *   - its qdd and lambda agree with the dense solver's to 1e-12;
 *   - its answer depends on the factor's values: with every entry of CHOLMOD's factor scaled
 *     by 1 + 1e-3 right after the factorisation, qdd moves away from the dense solution.
 *     A solver that called CHOLMOD for show and solved densely would not move.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <cholmod.h>

#include "mbd.h"
#include "models/models.h"
#include "testutil.h"

/* ---- the wrappers (-Wl,--wrap=cholmod_...) ----------------------------------------------- */

int __real_cholmod_factorize(cholmod_sparse *A, cholmod_factor *L, cholmod_common *c);
cholmod_dense *__real_cholmod_solve(int sys, cholmod_factor *L, cholmod_dense *B,
                                    cholmod_common *c);
int __real_cholmod_solve2(int sys, cholmod_factor *L, cholmod_dense *B, cholmod_sparse *Bset,
                          cholmod_dense **X, cholmod_sparse **Xset, cholmod_dense **Y,
                          cholmod_dense **E, cholmod_common *c);
int __wrap_cholmod_factorize(cholmod_sparse *A, cholmod_factor *L, cholmod_common *c);
cholmod_dense *__wrap_cholmod_solve(int sys, cholmod_factor *L, cholmod_dense *B,
                                    cholmod_common *c);
int __wrap_cholmod_solve2(int sys, cholmod_factor *L, cholmod_dense *B, cholmod_sparse *Bset,
                          cholmod_dense **X, cholmod_sparse **Xset, cholmod_dense **Y,
                          cholmod_dense **E, cholmod_common *c);

static long n_factorize, n_solve;
static double factor_scale = 1.0;   /* applied to the factor's values after factorising */

int __wrap_cholmod_factorize(cholmod_sparse *A, cholmod_factor *L, cholmod_common *c)
{
    n_factorize++;
    int ok = __real_cholmod_factorize(A, L, c);
    if (ok && factor_scale != 1.0 && L->x != NULL) {
        double *x = L->x;
        const int *p = L->p, *nz = L->nz;
        for (size_t k = 0; k < L->n; k++)
            for (int e = p[k]; e < p[k] + nz[k]; e++)
                x[e] *= factor_scale;
    }
    return ok;
}

cholmod_dense *__wrap_cholmod_solve(int sys, cholmod_factor *L, cholmod_dense *B,
                                    cholmod_common *c)
{
    n_solve++;
    return __real_cholmod_solve(sys, L, B, c);
}

int __wrap_cholmod_solve2(int sys, cholmod_factor *L, cholmod_dense *B, cholmod_sparse *Bset,
                          cholmod_dense **X, cholmod_sparse **Xset, cholmod_dense **Y,
                          cholmod_dense **E, cholmod_common *c)
{
    n_solve++;
    return __real_cholmod_solve2(sys, L, B, Bset, X, Xset, Y, E, c);
}

/* ---- the system ----------------------------------------------------------------------------- */

#define NBODY 60
#define NLOOP 4
#define NPRESCRIBED 3
#define NSTATE 5

typedef struct fixture {
    mbd_model *model;
    mbd_data *data;
    int nv, m;
    double *q, *qd, *tau;
} fixture;

/* a floating tree of revolute, prismatic and spherical joints; point-on-point closures of
 * four bodies to the world and three prescribed joint coordinates */
static mbd_constraints *constraint_set(const fixture *f, mbd_solver solver)
{
    mbd_constraints *cs = mbd_constraints_create(f->model);
    assert_non_null(cs);
    TU_OK(mbd_constraints_set_solver(cs, solver));
    static const int loop_bodies[NLOOP] = {NBODY - 1, NBODY - 9, NBODY / 2, 17};
    for (int k = 0; k < NLOOP; k++) {
        mbd_loop_def d = mbd_loop_default();
        d.body_a = loop_bodies[k];
        d.body_b = MBD_WORLD;
        d.pos_a[0] = 0.1 * k, d.pos_a[1] = -0.05, d.pos_b[2] = 0.2 + 0.1 * k;
        TU_OK(mbd_constraints_add_loop(cs, &d, NULL));
    }
    for (int k = 0; k < NPRESCRIBED; k++)
        TU_OK(mbd_constraints_add_prescribed(cs, f->nv - 1 - 5 * k, NULL, NULL, NULL));
    TU_OK(mbd_constraints_prepare(cs));
    return cs;
}

static void fixture_new(fixture *f)
{
    const int mask = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) |
                     (1 << MBD_JOINT_SPHERICAL);
    TU_OK(models_random_tree(NBODY, 2024u, mask, 1, &f->model));
    f->data = mbd_data_create(f->model);
    assert_non_null(f->data);
    f->nv = mbd_model_nv(f->model);
    f->m = 3 * NLOOP + NPRESCRIBED;
    f->q = tu_alloc(mbd_model_nq(f->model));
    f->qd = tu_alloc(f->nv);
    f->tau = tu_alloc(f->nv);
}

static void fixture_free(fixture *f)
{
    free(f->q), free(f->qd), free(f->tau);
    mbd_data_free(f->data);
    mbd_model_free(f->model);
}

static void random_inputs(fixture *f, unsigned *seed)
{
    models_random_state(f->model, seed, f->q, f->qd, NULL);
    tu_uniform_vec(seed, f->tau, f->nv, -2.0, 2.0);
}

static void solve(mbd_constraints *cs, fixture *f, double t, double *qdd, double *lambda)
{
    int rc = mbd_constraints_solve(cs, f->data, t, f->q, f->qd, f->tau, NULL, 0, qdd, lambda);
    if (rc != MBD_OK)
        printf("mbd_constraints_solve: %s: %s\n", mbd_status_name(rc), mbd_last_message());
    assert_int_equal(rc, MBD_OK);
}

/* ---- tests ---------------------------------------------------------------------------------- */

static void check_sparse_set(mbd_solver requested)
{
    fixture f;
    fixture_new(&f);
    long before = n_factorize;
    mbd_constraints *sparse = constraint_set(&f, requested);
    assert_int_equal(mbd_constraints_solver(sparse), MBD_SOLVER_SPARSE);
    assert_true(n_factorize > before);   /* prepare factorises once to allocate the factor */
    mbd_constraints *dense = constraint_set(&f, MBD_SOLVER_DENSE);
    assert_int_equal(mbd_constraints_solver(dense), MBD_SOLVER_DENSE);
    assert_int_equal(mbd_constraints_row_count(sparse), f.m);

    double *qdd_s = tu_alloc(f.nv), *qdd_d = tu_alloc(f.nv);
    double *lam_s = tu_alloc(f.m), *lam_d = tu_alloc(f.m);
    unsigned seed = 99u;
    double worst = 0.0;
    for (int k = 0; k < NSTATE; k++) {
        random_inputs(&f, &seed);
        long nf = n_factorize, ns = n_solve;
        solve(dense, &f, 0.1 * k, qdd_d, lam_d);
        assert_int_equal(n_factorize, nf);   /* the dense solver never calls CHOLMOD */
        assert_int_equal(n_solve, ns);
        solve(sparse, &f, 0.1 * k, qdd_s, lam_s);
        assert_int_equal(n_factorize, nf + 1);   /* M(q) factorised by CHOLMOD on every solve */
        tu_assert_rel_close(qdd_s, qdd_d, f.nv, 1e-12, 1.0, "qdd sparse vs dense");
        tu_assert_rel_close(lam_s, lam_d, f.m, 1e-12, 1.0, "lambda sparse vs dense");
        worst = fmax(worst, fmax(tu_rel_diff(qdd_s, qdd_d, f.nv, 1.0),
                                 tu_rel_diff(lam_s, lam_d, f.m, 1.0)));
    }

    /* the answer comes from CHOLMOD's factor: a perturbed factor moves qdd */
    factor_scale = 1.0 + 1e-3;
    solve(sparse, &f, 0.0, qdd_s, lam_s);
    factor_scale = 1.0;
    solve(dense, &f, 0.0, qdd_d, lam_d);
    double moved = tu_rel_diff(qdd_s, qdd_d, f.nv, 1.0);
    if (!(moved > 1e-6))
        printf("a factor scaled by 1 + 1e-3 moved qdd by only %.3e: the sparse set does not "
               "solve with CHOLMOD's factor\n", moved);
    assert_true(moved > 1e-6);
    printf("nv %d, %d rows: sparse vs dense within %.1e; a factor off by 1e-3 moves qdd by "
           "%.1e\n", f.nv, f.m, worst, moved);
    /* and the next solve factorises afresh */
    solve(sparse, &f, 0.0, qdd_s, lam_s);
    tu_assert_rel_close(qdd_s, qdd_d, f.nv, 1e-12, 1.0, "qdd sparse vs dense after");

    free(qdd_s), free(qdd_d), free(lam_s), free(lam_d);
    mbd_constraints_free(sparse);
    mbd_constraints_free(dense);
    fixture_free(&f);
}

static void test_sparse_solver_factorises_with_cholmod(void **state)
{
    (void)state;
    check_sparse_set(MBD_SOLVER_SPARSE);
}

/* AUTO picks the sparse solver for this tree, and it is the same CHOLMOD path */
static void test_auto_sparse_factorises_with_cholmod(void **state)
{
    (void)state;
    check_sparse_set(MBD_SOLVER_AUTO);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sparse_solver_factorises_with_cholmod),
        cmocka_unit_test(test_auto_sparse_factorises_with_cholmod),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
