/*
 * test_crba.c - the mass matrix's two forms of CRBA against each other, and its tree-sparse
 * rows against the dense matrix.
 *
 * The library runs CRBA four wide, with F carried up the tree in world axes; its scalar
 * book form carries F by X^T in body axes (crba.c). Both must give the same M to rounding on
 * random trees of every joint type but the free one (which the random trees do not draw), with fixed and floating bases. The tree-sparse rows that
 * mbd_mass_factor factors are written by the same passes: solving M x = M e_j through the
 * factor must give back e_j.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdlib.h>
#include <string.h>

#include "internal_access.h"
#include "models/models.h"
#include "testutil.h"

#define TREES 40
#define EVERY_JOINT ((1 << MBD_JOINT_FIXED) | (1 << MBD_JOINT_REVOLUTE) | \
                     (1 << MBD_JOINT_PRISMATIC) | (1 << MBD_JOINT_HELICAL) | \
                     (1 << MBD_JOINT_SPHERICAL) | (1 << MBD_JOINT_FLOATING))

static mbd_model *random_tree(int t)
{
    mbd_model *m = NULL;
    int mask = t % 3 == 2 ? (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) : EVERY_JOINT;
    TU_OK(models_random_tree(2 + 3 * t, 901u + (unsigned)t, mask, t % 2, &m));
    return m;
}

static void test_four_wide_matches_book(void **state)
{
    (void)state;
    unsigned seed = 7;
    for (int t = 0; t < TREES; t++) {
        mbd_model *m = random_tree(t);
        mbd_data *d = mbd_data_create(m);
        assert_non_null(d);
        int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
        double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv);
        double *M = tu_alloc(nv * nv), *Mbook = tu_alloc(nv * nv), *Mapi = tu_alloc(nv * nv);
        for (int s = 0; s < 4; s++) {
            models_random_state(m, &seed, q, qd, qdd);
            TU_OK(tu_internal_crba(m, d, q, M, 0));
            TU_OK(tu_internal_crba(m, d, q, Mbook, 1));
            TU_ASSERT_CLOSE("CRBA four wide vs book", M, Mbook, nv * nv, 1e-12, 1.0);
            TU_OK(mbd_mass_matrix(m, d, q, Mapi));   /* the API adds armature: none here */
            assert_memory_equal(M, Mapi, sizeof(double) * (size_t)(nv * nv));
            for (int i = 0; i < nv; i++)   /* symmetric to the bit: one value per pair */
                for (int j = 0; j < i; j++)
                    assert_true(M[i * nv + j] == M[j * nv + i]);
        }
        free(q); free(qd); free(qdd); free(M); free(Mbook); free(Mapi);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

static void test_sparse_rows_match_dense(void **state)
{
    (void)state;
    unsigned seed = 11;
    for (int t = 0; t < TREES; t++) {
        mbd_model *m = random_tree(t);
        mbd_data *d = mbd_data_create(m);
        assert_non_null(d);
        int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
        double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv);
        double *M = tu_alloc(nv * nv), *X = tu_alloc(nv * nv), *I = tu_alloc(nv * nv);
        models_random_state(m, &seed, q, qd, qdd);
        TU_OK(mbd_mass_matrix(m, d, q, M));
        memcpy(X, M, sizeof(double) * (size_t)(nv * nv));   /* columns of M (symmetric) */
        TU_OK(mbd_mass_factor(m, d, q));
        TU_OK(mbd_mass_solve(m, d, X, nv));
        for (int j = 0; j < nv; j++)
            I[j * nv + j] = 1.0;
        TU_ASSERT_CLOSE("M^-1 M from the sparse factor", X, I, nv * nv, 1e-8, 1.0);
        free(q); free(qd); free(qdd); free(M); free(X); free(I);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_four_wide_matches_book),
        cmocka_unit_test(test_sparse_rows_match_dense),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
