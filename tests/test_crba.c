/*
 * test_crba.c - the mass matrix's two forms of CRBA against each other, against RNEA, and
 * its tree-sparse rows against the dense matrix.
 *
 * The library runs CRBA four wide, with F carried up the tree in world axes; its scalar
 * book form carries F by X^T in body axes (crba.c). Both must give the same M to rounding,
 * on the example models' random trees and on trees of every joint type with armature and
 * fixed bodies. The tree-sparse rows that mbd_mass_factor factors are written by the same
 * pass, so they must hold the dense entries to the bit.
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
            TU_OK(mbd_mass_matrix(m, d, q, Mapi));   /* the API's M is the internal one */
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

#define MIXED_TREES 60

/* trees of every joint type, free ones included, with armature on about half the DOFs,
 * fixed bodies (some massless) between moving ones, and several roots */
static mbd_model *mixed_tree(int t, unsigned *s)
{
    int n = 2 + (t * 7) % 23;
    mbd_model *m = mbd_model_create();
    for (int i = 0; i < n; i++) {
        mbd_body_def b = mbd_body_default();
        b.parent = i == 0 || tu_uniform_int(s, 5) == 0 ? MBD_WORLD : tu_uniform_int(s, i);
        b.joint = (mbd_joint_type)tu_uniform_int(s, 7);   /* FIXED .. FREE */
        if (b.parent != MBD_WORLD && b.joint == MBD_JOINT_FREE && t % 2)
            b.joint = MBD_JOINT_FLOATING;
        tu_uniform_vec(s, b.axis, 3, -1, 1);
        b.axis[tu_uniform_int(s, 3)] += 2.0;
        if (t % 3 == 0) {   /* aligned axes: the vector step */
            memset(b.axis, 0, sizeof b.axis);
            b.axis[tu_uniform_int(s, 3)] = tu_uniform_int(s, 2) ? 1.0 : -1.0;
        }
        b.pitch = tu_uniform(s, -0.1, 0.1);
        tu_uniform_vec(s, b.pos, 3, -0.3, 0.3);
        tu_uniform_vec(s, b.tait_bryan, 3, -1.2, 1.2);
        b.mass = (b.joint == MBD_JOINT_FIXED && tu_uniform_int(s, 2)) ? 0.0 : tu_uniform(s, 0.5, 3);
        tu_uniform_vec(s, b.com, 3, -0.1, 0.1);
        double a = tu_uniform(s, 0.01, 0.1), c = tu_uniform(s, 0.01, 0.1);
        double e = tu_uniform(s, 0.01, 0.1);
        b.inertia[0] = b.mass * (c + e);
        b.inertia[4] = b.mass * (a + e);
        b.inertia[8] = b.mass * (a + c);
        b.armature = tu_uniform_int(s, 2) ? tu_uniform(s, 0.0, 0.5) : 0.0;
        int rc = mbd_model_add_body(m, &b, NULL);
        assert_true(rc >= 0);
    }
    TU_OK(mbd_model_finalize(m));
    return m;
}

/* on those: four wide against book, symmetric to the bit, M against RNEA's columns, the kernel
 * sets to the bit, the tree-sparse rows equal to the dense entries to the bit (and the book's
 * to rounding), and both forward dynamics through them */
static void test_mixed_trees(void **state)
{
    (void)state;
    unsigned s = 99, seed = 5;
    int avx = tu_internal_avx2_set_runs();
    for (int t = 0; t < MIXED_TREES; t++) {
        mbd_model *m = mixed_tree(t, &s);
        mbd_data *d = mbd_data_create(m);
        assert_non_null(d);
        int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
        if (nv == 0) { mbd_data_free(d); mbd_model_free(m); continue; }
        double *q = tu_alloc(nq), *qd = tu_alloc(nv), *tau = tu_alloc(nv);
        double *M = tu_alloc(nv * nv), *Mb = tu_alloc(nv * nv), *Mr = tu_alloc(nv * nv);
        double *Mp = tu_alloc(nv * nv), *X = tu_alloc(nv * nv), *I = tu_alloc(nv * nv);
        double *e = tu_alloc(nv), *t0 = tu_alloc(nv), *t1 = tu_alloc(nv);
        double *a1 = tu_alloc(nv), *a2 = tu_alloc(nv);
        models_random_state(m, &seed, q, qd, tau);
        TU_OK(mbd_mass_matrix(m, d, q, M));
        TU_OK(tu_internal_crba(m, d, q, Mb, 1));
        TU_ASSERT_CLOSE("mixed: four wide vs book (armature)", M, Mb, nv * nv, 1e-12, 1.0);
        for (int i = 0; i < nv; i++)
            for (int j = 0; j < i; j++)
                assert_true(memcmp(&M[i * nv + j], &M[j * nv + i], sizeof(double)) == 0);
        /* RNEA columns: M e_j = ID(q, 0, e_j) - ID(q, 0, 0) */
        TU_OK(mbd_inverse_dynamics(m, d, q, NULL, e, NULL, 0, t0));
        for (int j = 0; j < nv; j++) {
            memset(e, 0, sizeof(double) * (size_t)nv);
            e[j] = 1.0;
            TU_OK(mbd_inverse_dynamics(m, d, q, NULL, e, NULL, 0, t1));
            for (int i = 0; i < nv; i++)
                Mr[i * nv + j] = t1[i] - t0[i];
        }
        TU_ASSERT_CLOSE("mixed: CRBA vs RNEA columns", M, Mr, nv * nv, 1e-9, 1.0);
        if (avx) {
            tu_internal_set_kernels(m, 0);
            TU_OK(mbd_mass_matrix(m, d, q, Mp));
            tu_internal_set_kernels(m, 1);
            TU_OK(mbd_mass_matrix(m, d, q, M));
            if (memcmp(M, Mp, sizeof(double) * (size_t)(nv * nv)))
                print_error("tree %d: M differs between kernel sets\n", t);
            assert_memory_equal(M, Mp, sizeof(double) * (size_t)(nv * nv));
        }
        /* the sparse rows hold exactly the dense entries (same arithmetic, other place) */
        TU_OK(tu_internal_mass_rows(m, d, q, Mp, 0));
        if (memcmp(M, Mp, sizeof(double) * (size_t)(nv * nv)))
            print_error("tree %d: rows differ from dense\n", t);
        assert_memory_equal(M, Mp, sizeof(double) * (size_t)(nv * nv));
        TU_OK(tu_internal_mass_rows(m, d, q, Mp, 1));
        TU_ASSERT_CLOSE("mixed: book rows vs dense", Mp, M, nv * nv, 1e-12, 1.0);
        memcpy(X, M, sizeof(double) * (size_t)(nv * nv));
        TU_OK(mbd_mass_factor(m, d, q));
        TU_OK(mbd_mass_solve(m, d, X, nv));
        for (int j = 0; j < nv; j++)
            I[j * nv + j] = 1.0;
        TU_ASSERT_CLOSE("mixed: M^-1 M sparse", X, I, nv * nv, 1e-8, 1.0);
        TU_OK(mbd_forward_dynamics(m, d, q, qd, tau, NULL, 0, a1));
        TU_OK(mbd_forward_dynamics_crba(m, d, q, qd, tau, NULL, 0, a2));
        TU_ASSERT_CLOSE("mixed: FD crba vs aba", a2, a1, nv, 1e-9, 1.0);
        free(q); free(qd); free(tau); free(M); free(Mb); free(Mr); free(Mp); free(X); free(I);
        free(e); free(t0); free(t1); free(a1); free(a2);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_four_wide_matches_book),
        cmocka_unit_test(test_mixed_trees),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
