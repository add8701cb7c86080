/*
 * test_kernels.c - the two kernel sets against each other, in one process.
 *
 * A model runs the AVX2 kernels where the CPU has them (kernels.h); `make test` runs the
 * whole suite once with them and once with MBD_KERNELS=portable. Here each random model is
 * finalised once and run with either set on the same states. RNEA, the bias forces and ABA
 * take the vector forms of the forward step and the body wrench in the AVX2 set, which do
 * the same arithmetic in another order: they agree to rounding, and so does the CRBA path of
 * forward dynamics, whose bias forces are RNEA's. Kinematics and energy run the same scalar
 * code in both sets, the mass matrix the same four-wide code (crba.c): these agree to the
 * bit in the default build, which does not fuse multiply-adds there.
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
#define ROUNDING 1e-12

static int run_rounded(mbd_model *m, mbd_data *d, int set, const double *q, const double *qd,
                   const double *qdd, double *out)
{
    int nv = mbd_model_nv(m);
    tu_internal_set_kernels(m, set);
    double *p = out;
    TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, p));
    p += nv;
    TU_OK(mbd_base_wrench(m, d, NULL, p));
    p += 6;
    TU_OK(mbd_bias_forces(m, d, q, qd, p));
    p += nv;
    TU_OK(mbd_forward_dynamics(m, d, q, qd, out, NULL, 0, p));   /* FD(ID) */
    p += nv;
    TU_OK(mbd_forward_dynamics_crba(m, d, q, qd, out, NULL, 0, p));   /* its h is RNEA's */
    p += nv;
    return (int)(p - out);
}

static int run_exact(mbd_model *m, mbd_data *d, int set, const double *q, const double *qd,
                     const double *qdd, double *out)
{
    int nv = mbd_model_nv(m);
    tu_internal_set_kernels(m, set);
    double *p = out;
    TU_OK(mbd_mass_matrix(m, d, q, p));
    p += nv * nv;
    TU_OK(mbd_kinematics(m, d, q, qd, qdd));
    for (int b = 0; b < mbd_model_body_count(m); b++, p += 12)
        TU_OK(mbd_body_pose(m, d, b, p, p + 9));
    TU_OK(mbd_energy(m, d, q, qd, p, p + 1));
    p += 2;
    return (int)(p - out);
}

static void test_sets_agree(void **state)
{
    (void)state;
    if (!tu_internal_avx2_set_runs())
        skip();   /* no AVX2 set in this build, or the CPU cannot run it */
    unsigned seed = 12345;
    for (int t = 0; t < TREES; t++) {
        mbd_model *m = NULL;
        int mask = t % 2 ? 0x1e : (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC);
        TU_OK(models_random_tree(5 + t, 77u + (unsigned)t, mask, t % 3 == 0, &m));
        mbd_data *d = mbd_data_create(m);
        assert_non_null(d);
        int nq = mbd_model_nq(m), nv = mbd_model_nv(m), nb = mbd_model_body_count(m);
        double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv);
        int nout = 5 * nv + 6, nexact = nv * nv + 12 * nb + 2;
        double *a = tu_alloc(nout), *b = tu_alloc(nout);
        double *ea = tu_alloc(nexact), *eb = tu_alloc(nexact);
        for (int s = 0; s < 5; s++) {
            models_random_state(m, &seed, q, qd, qdd);
            run_rounded(m, d, 0, q, qd, qdd, a);
            run_rounded(m, d, 1, q, qd, qdd, b);
            assert_true(tu_close("RNEA, base wrench, bias, ABA: AVX2 vs portable", b, a, nout,
                                 ROUNDING, 1.0));
            run_exact(m, d, 0, q, qd, qdd, ea);
            run_exact(m, d, 1, q, qd, qdd, eb);
            assert_memory_equal(ea, eb, (size_t)nexact * sizeof(double));
        }
        free(q); free(qd); free(qdd); free(a); free(b); free(ea); free(eb);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

/* the AVX2 set must not be the portable one under another name: on a model whose bodies are
 * all aligned joints the vector step runs, and its rounding differs somewhere */
static void test_sets_differ(void **state)
{
    (void)state;
    if (!tu_internal_avx2_set_runs())
        skip();
    mbd_model *m = NULL;
    TU_OK(models_random_tree(200, 5, (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC), 0, &m));
    mbd_data *d = mbd_data_create(m);
    int nv = mbd_model_nv(m), differ = 0;
    double *q = tu_alloc(nv), *qd = tu_alloc(nv), *qdd = tu_alloc(nv);
    double *a = tu_alloc(5 * nv + 6), *b = tu_alloc(5 * nv + 6);
    unsigned seed = 3;
    for (int s = 0; s < 5 && !differ; s++) {
        models_random_state(m, &seed, q, qd, qdd);
        run_rounded(m, d, 0, q, qd, qdd, a);
        run_rounded(m, d, 1, q, qd, qdd, b);
        differ = memcmp(a, b, sizeof(double) * (size_t)nv) != 0;
    }
    assert_true(differ);
    free(q); free(qd); free(qdd); free(a); free(b);
    mbd_data_free(d);
    mbd_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sets_agree),
        cmocka_unit_test(test_sets_differ),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
