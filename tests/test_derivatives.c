/*
 * test_derivatives.c - the analytic derivatives of inverse dynamics, of the base wrench,
 * with respect to the loads and of forward dynamics, against central differences of the
 * library's own RNEA, ABA and base wrench (independent code paths: body-axes recursions),
 * and against each other (dqdd/dtau M = I, dqdd/dq = -M^-1 dtau/dq).
 *
 * Models: the standard random trees (every joint type but free, fixed and floating roots),
 * random trees with free joints (quaternions: derivatives along q (+) t e_j), the 7-DOF arm
 * and the H-drive.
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
#include "mbd_derivatives.h"
#include "models/models.h"
#include "hdrive/hdrive.h"
#include "testutil.h"
#include "internal_access.h"

/* 6th-order central differences: truncation ~ h^6, rounding ~ 1e-16 / h */
#define H_FD 1e-3
#define RTOL_FD 1e-6
#define RTOL_EXACT 1e-12

/* ---- the functions differentiated ---- */

typedef struct fd_ctx {
    const mbd_model *m;
    mbd_data *d;
    const double *q, *qd, *qdd, *tau;
    const mbd_load *loads;
    int nloads;
    int dir;          /* the coordinate moved */
    int what;         /* 0: q, 1: qd, 2: a load's component (dir = 6 l + c) */
    int output;       /* 0: tau, 1: base wrench, 2: forward dynamics qdd */
    double *qt, *vt;  /* scratch */
    mbd_load *lt;
} fd_ctx;

static void eval(void *vctx, double t, double *out)
{
    fd_ctx *c = vctx;
    const int nv = mbd_model_nv(c->m), nq = mbd_model_nq(c->m);
    const double *q = c->q, *qd = c->qd;
    const mbd_load *loads = c->loads;
    if (c->what == 0) {
        memset(c->vt, 0, (size_t)nv * sizeof *c->vt);
        c->vt[c->dir] = 1.0;
        assert_int_equal(mbd_integrate_configuration(c->m, c->q, c->vt, t, c->qt), MBD_OK);
        q = c->qt;
    } else if (c->what == 1) {
        memcpy(c->vt, c->qd, (size_t)nv * sizeof *c->vt);
        c->vt[c->dir] += t;
        qd = c->vt;
    } else {
        memcpy(c->lt, c->loads, (size_t)c->nloads * sizeof *c->lt);
        mbd_load *L = &c->lt[c->dir / 6];
        int k = c->dir % 6;
        if (k < 3)
            L->torque[k] += t;
        else
            L->force[k - 3] += t;
        loads = c->lt;
    }
    (void)nq;
    if (c->output == 2) {
        assert_int_equal(mbd_forward_dynamics(c->m, c->d, q, qd, c->tau, loads, c->nloads, out),
                         MBD_OK);
        return;
    }
    double *tau = tu_alloc(nv ? nv : 1);
    assert_true(mbd_inverse_dynamics(c->m, c->d, q, qd, c->qdd, loads, c->nloads, tau) >= 0);
    if (c->output == 0)
        memcpy(out, tau, (size_t)nv * sizeof *out);
    else
        assert_int_equal(mbd_base_wrench(c->m, c->d, NULL, out), MBD_OK);
    free(tau);
}

/* the numeric Jacobian (rows x ncols, row-major) of the output along each direction */
static void fd_jacobian(fd_ctx *c, int rows, int ncols, double *J)
{
    double *col = tu_alloc(rows);
    for (int j = 0; j < ncols; j++) {
        c->dir = j;
        tu_fd_derivative(eval, c, rows, H_FD, 6, col);
        for (int r = 0; r < rows; r++)
            J[(size_t)r * ncols + j] = col[r];
    }
    free(col);
}

/* random loads of every kind of axes on random bodies */
static void random_loads(const mbd_model *m, unsigned *seed, mbd_load *loads, int n)
{
    for (int l = 0; l < n; l++) {
        mbd_load *L = &loads[l];
        memset(L, 0, sizeof *L);
        L->body = tu_uniform_int(seed, mbd_model_body_count(m));
        L->point_axes = (l & 1) ? MBD_AXES_WORLD : MBD_AXES_BODY;
        L->vector_axes = (l & 2) ? MBD_AXES_WORLD : MBD_AXES_BODY;
        tu_uniform_vec(seed, L->point, 3, -0.5, 0.5);
        tu_uniform_vec(seed, L->force, 3, -3.0, 3.0);
        tu_uniform_vec(seed, L->torque, 3, -1.0, 1.0);
    }
}

/* All the derivatives of one model at one random state against differences. */
static void check_model(const mbd_model *m, mbd_data *d, unsigned seed, int nloads,
                        const char *label)
{
    const int nv = mbd_model_nv(m), nq = mbd_model_nq(m);
    const size_t nn = (size_t)nv * (size_t)nv;
    double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv), *tau = tu_alloc(nv);
    double *A = tu_alloc((int)nn), *B = tu_alloc((int)nn), *N = tu_alloc((int)nn);
    double *Wq = tu_alloc(6 * nv), *Wv = tu_alloc(6 * nv), *Nw = tu_alloc(6 * nv);
    mbd_load loads[4], lt[4];
    char what[160];
    models_random_state(m, &seed, q, qd, qdd);
    random_loads(m, &seed, loads, nloads);
    fd_ctx c = { m, d, q, qd, qdd, tau, loads, nloads, 0, 0, 0, tu_alloc(nq), tu_alloc(nv), lt };

    TU_OK(mbd_inverse_dynamics_derivatives(m, d, q, qd, qdd, loads, nloads, A, B));
    TU_OK(mbd_base_wrench_derivatives(m, d, q, qd, qdd, loads, nloads, Wq, Wv));

    c.what = 0; c.output = 0;
    fd_jacobian(&c, nv, nv, N);
    snprintf(what, sizeof what, "dtau/dq %s", label);
    TU_ASSERT_CLOSE(what, A, N, (int)nn, RTOL_FD, 1.0);
    c.what = 1;
    fd_jacobian(&c, nv, nv, N);
    snprintf(what, sizeof what, "dtau/dqd %s", label);
    TU_ASSERT_CLOSE(what, B, N, (int)nn, RTOL_FD, 1.0);
    c.what = 0; c.output = 1;
    fd_jacobian(&c, 6, nv, Nw);
    snprintf(what, sizeof what, "dbase/dq %s", label);
    TU_ASSERT_CLOSE(what, Wq, Nw, 6 * nv, RTOL_FD, 1.0);
    c.what = 1;
    fd_jacobian(&c, 6, nv, Nw);
    snprintf(what, sizeof what, "dbase/dqd %s", label);
    TU_ASSERT_CLOSE(what, Wv, Nw, 6 * nv, RTOL_FD, 1.0);

    if (nloads) {   /* linear in the loads: the differences are exact up to rounding */
        double *Tl = tu_alloc(nv * 6 * nloads), *Wl = tu_alloc(36 * nloads);
        double *Nl = tu_alloc(nv * 6 * nloads), *Nwl = tu_alloc(36 * nloads);
        TU_OK(mbd_load_derivatives(m, d, q, loads, nloads, Tl, Wl));
        c.what = 2; c.output = 0;
        fd_jacobian(&c, nv, 6 * nloads, Nl);
        snprintf(what, sizeof what, "dtau/dload %s", label);
        TU_ASSERT_CLOSE(what, Tl, Nl, nv * 6 * nloads, 1e-9, 1.0);
        c.output = 1;
        fd_jacobian(&c, 6, 6 * nloads, Nwl);
        snprintf(what, sizeof what, "dbase/dload %s", label);
        TU_ASSERT_CLOSE(what, Wl, Nwl, 36 * nloads, 1e-9, 1.0);
        free(Tl); free(Wl); free(Nl); free(Nwl);
    }

    /* forward dynamics at tau = RNEA(q, qd, qdd): qdd comes back */
    double *Fq = tu_alloc((int)nn), *Fv = tu_alloc((int)nn), *Mi = tu_alloc((int)nn);
    double *M = tu_alloc((int)nn), *P = tu_alloc((int)nn), *acc = tu_alloc(nv);
    assert_true(mbd_inverse_dynamics(m, d, q, qd, qdd, loads, nloads, tau) >= 0);
    int rc = mbd_forward_dynamics_derivatives(m, d, q, qd, tau, loads, nloads, acc, Fq, Fv, Mi);
    if (rc == MBD_ERR_SINGULAR) {   /* a massless leaf: M is singular, nothing to compare */
        goto done;
    }
    TU_OK(rc);
    snprintf(what, sizeof what, "fd qdd %s", label);
    TU_ASSERT_CLOSE(what, acc, qdd, nv, 1e-9, 1.0);
    TU_OK(mbd_mass_matrix(m, d, q, M));

    for (int r = 0; r < nv; r++)
        for (int k = 0; k < nv; k++) {
            double s = 0.0;
            for (int l = 0; l < nv; l++)
                s += Mi[(size_t)r * nv + l] * M[(size_t)l * nv + k];
            P[(size_t)r * nv + k] = s - (r == k);
        }
    {
        /* rounding grows with M's condition, bounded by kappa = nv max|M| max|M^-1|:
           1e-12 for a well-conditioned M (the arm, the H-drive), 1e-15 kappa in general */
        double worst = 0.0, kappa = nv * tu_max_abs(M, (int)nn) * tu_max_abs(Mi, (int)nn);
        for (size_t k = 0; k < nn; k++)
            worst = fabs(P[k]) > worst ? fabs(P[k]) : worst;
        snprintf(what, sizeof what, "M^-1 M = I (/ kappa) %s", label);
        double zero = 0.0, scaled = kappa > 0.0 ? worst / kappa : 0.0;
        TU_ASSERT_CLOSE(what, &scaled, &zero, 1, 1e-15, 1.0);
        if (kappa < 1e3)
            assert_true(worst <= RTOL_EXACT);
    }
    /* -M dqdd/dq = dtau/dq exactly (same algebra), and against differences of ABA */
    for (int r = 0; r < nv; r++)
        for (int k = 0; k < nv; k++) {
            double s = 0.0, t = 0.0;
            for (int l = 0; l < nv; l++) {
                s += M[(size_t)r * nv + l] * Fq[(size_t)l * nv + k];
                t += M[(size_t)r * nv + l] * Fv[(size_t)l * nv + k];
            }
            P[(size_t)r * nv + k] = -s;
            N[(size_t)r * nv + k] = -t;
        }
    snprintf(what, sizeof what, "-M dqdd/dq = dtau/dq %s", label);
    TU_ASSERT_CLOSE(what, P, A, (int)nn, 1e-9, 1.0);
    snprintf(what, sizeof what, "-M dqdd/dqd = dtau/dqd %s", label);
    TU_ASSERT_CLOSE(what, N, B, (int)nn, 1e-9, 1.0);
    c.output = 2; c.what = 0;
    fd_jacobian(&c, nv, nv, N);
    snprintf(what, sizeof what, "dqdd/dq %s", label);
    TU_ASSERT_CLOSE(what, Fq, N, (int)nn, RTOL_FD, 1.0);
    c.what = 1;
    fd_jacobian(&c, nv, nv, N);
    snprintf(what, sizeof what, "dqdd/dqd %s", label);
    TU_ASSERT_CLOSE(what, Fv, N, (int)nn, RTOL_FD, 1.0);
done:
    free(Fq); free(Fv); free(Mi); free(M); free(P); free(acc);
    free(q); free(qd); free(qdd); free(tau); free(A); free(B); free(N);
    free(Wq); free(Wv); free(Nw); free(c.qt); free(c.vt);
}

static void test_random_trees(void **state)
{
    (void)state;
    for (int k = 0; k < tu_case_count(); k++) {
        tu_case c;
        mbd_model *m;
        mbd_data *d;
        tu_case_build(k, &c, &m, &d);
        if (c.n <= 24)   /* the 40-body trees take long at O(n^3) differences */
            check_model(m, d, c.seed ^ 0x2545f491u, (k % 3 == 0) ? 4 : 0, c.label);
        mbd_data_free(d);
        mbd_model_free(m);
    }
}

/* a copy of a model with its spherical and floating joints made free joints (the random
 * tree builder draws no free joints) */
static mbd_model *with_free_joints(const mbd_model *src)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    double g[3];
    mbd_model_gravity(src, g);
    TU_OK(mbd_model_set_gravity(m, g));
    for (int i = 0; i < mbd_model_body_count(src); i++) {
        mbd_body_def def;
        TU_OK(mbd_body_def_get(src, i, &def));
        if (def.joint == MBD_JOINT_SPHERICAL || def.joint == MBD_JOINT_FLOATING)
            def.joint = MBD_JOINT_FREE;
        TU_OK(mbd_model_add_body(m, &def, NULL));
    }
    TU_OK(mbd_model_finalize(m));
    return m;
}

static void test_free_joints(void **state)
{
    (void)state;
    const int masks[2] = { 1 << MBD_JOINT_FLOATING,
                           (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) |
                           (1 << MBD_JOINT_HELICAL) | (1 << MBD_JOINT_SPHERICAL) |
                           (1 << MBD_JOINT_FLOATING) | (1 << MBD_JOINT_FIXED) };
    const int sizes[4] = { 1, 2, 5, 12 };
    for (int mi = 0; mi < 2; mi++)
        for (int s = 0; s < 4; s++)
            for (int fl = 0; fl < 2; fl++) {
                mbd_model *src = NULL;
                unsigned seed = 1000u + 37u * (unsigned)(mi * 8 + s * 2 + fl);
                assert_true(models_random_tree(sizes[s], seed, masks[mi], fl, &src) >= 0);
                mbd_model *m = with_free_joints(src);
                mbd_model_free(src);
                mbd_data *d = mbd_data_create(m);
                assert_non_null(d);
                char label[64];
                snprintf(label, sizeof label, "free mask %d n %d %s", mi, sizes[s],
                         fl ? "free root" : "fixed");
                check_model(m, d, seed, s % 2 ? 4 : 0, label);
                mbd_data_free(d);
                mbd_model_free(m);
            }
}

static void test_arm_and_hdrive(void **state)
{
    (void)state;
    mbd_model *m = NULL;
    TU_OK(models_arm7(&m));
    mbd_data *d = mbd_data_create(m);
    check_model(m, d, 7u, 0, "arm7");
    check_model(m, d, 8u, 4, "arm7 loads");
    mbd_data_free(d);
    mbd_model_free(m);
    hdrive_params p;
    hdrive_default_params(&p);
    TU_OK(hdrive_build_model(&p, &m));
    d = mbd_data_create(m);
    check_model(m, d, 9u, 0, "hdrive");
    check_model(m, d, 10u, 4, "hdrive loads");
    mbd_data_free(d);
    mbd_model_free(m);
}

/* max |a - b| over n entries, relative to 1 + max |b| */
static double rel_diff(const double *a, const double *b, size_t n)
{
    double d = 0.0, s = 0.0;
    for (size_t i = 0; i < n; i++) {
        d = fmax(d, fabs(a[i] - b[i]));
        s = fmax(s, fabs(b[i]));
    }
    return d / (1.0 + s);
}

/* The derivatives, the base wrench's and forward dynamics' at one random state with
 * nloads random loads, in one kernel set: out holds 2 nv^2 + 12 nv + 2 nv^2 doubles */
static void all_derivatives(mbd_model *m, mbd_data *d, int avx2, unsigned seed, int nloads,
                            double *out)
{
    const int nv = mbd_model_nv(m), nq = mbd_model_nq(m);
    const size_t nn = (size_t)nv * (size_t)nv;
    double *q = tu_alloc(nq), *qd = tu_alloc(nv ? nv : 1), *qdd = tu_alloc(nv ? nv : 1);
    mbd_load loads[4];
    unsigned s = seed;
    models_random_state(m, &s, q, qd, qdd);
    random_loads(m, &s, loads, nloads);
    tu_internal_set_kernels(m, avx2);
    TU_OK(mbd_inverse_dynamics_derivatives(m, d, q, qd, qdd, loads, nloads, out, out + nn));
    TU_OK(mbd_base_wrench_derivatives(m, d, q, qd, qdd, loads, nloads, out + 2 * nn,
                                      out + 2 * nn + 6 * nv));
    TU_OK(mbd_forward_dynamics_derivatives(m, d, q, qd, qdd, loads, nloads, NULL,
                                           out + 2 * nn + 12 * nv,
                                           out + 3 * nn + 12 * nv, NULL));
    free(q); free(qd); free(qdd);
}

static void check_sets_agree(mbd_model *m, unsigned seed, int nloads, const char *label)
{
    const int nv = mbd_model_nv(m);
    const size_t n = 4 * (size_t)nv * (size_t)nv + 12 * (size_t)nv;
    double *a = tu_alloc(n ? n : 1), *p = tu_alloc(n ? n : 1);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    all_derivatives(m, d, 1, seed, nloads, a);
    all_derivatives(m, d, 0, seed, nloads, p);
    /* the inverse-dynamics and base-wrench ones to 1e-12; forward dynamics' through M^-1,
       which scales the rounding by M's condition */
    const size_t nid = 2 * (size_t)nv * (size_t)nv + 12 * (size_t)nv;
    double e = rel_diff(a, p, nid), efd = rel_diff(a + nid, p + nid, n - nid);
    if (!(e <= 1e-12) || !(efd <= 1e-10))
        fail_msg("%s: AVX2 and portable derivatives differ by %.3g (forward dynamics %.3g)",
                 label, e, efd);
    mbd_data_free(d);
    free(a); free(p);
}

/* The AVX2 set's vector passes against the portable scalar ones, on every model kind */
static void test_kernel_sets_agree(void **state)
{
    (void)state;
    if (!tu_internal_avx2_set_runs())
        skip();
    for (int k = 0; k < tu_case_count(); k++) {
        tu_case c;
        mbd_model *m;
        mbd_data *d;
        tu_case_build(k, &c, &m, &d);
        mbd_data_free(d);
        check_sets_agree(m, c.seed ^ 0x51u, (k & 1) ? 4 : 0, c.label);
        mbd_model *f = with_free_joints(m);
        check_sets_agree(f, c.seed ^ 0x52u, (k & 1) ? 0 : 4, c.label);
        mbd_model_free(f);
        mbd_model_free(m);
    }
    mbd_model *m = NULL;
    /* short paths: the rows' last groups of four DOFs partly outside the matrix */
    for (int n = 1; n <= 9; n++)
        for (int prismatic = 0; prismatic <= 1; prismatic++) {
            char label[32];
            snprintf(label, sizeof label, "chain%d%s", n, prismatic ? " prismatic" : "");
            TU_OK(models_chain(n, prismatic ? MBD_JOINT_PRISMATIC : MBD_JOINT_REVOLUTE, &m));
            check_sets_agree(m, 40u + (unsigned)n, prismatic ? 4 : 0, label);
            /* without loads: the rows of translations before any turn skip their zeros */
            check_sets_agree(m, 60u + (unsigned)n, 0, label);
            mbd_model_free(m);
            m = NULL;
        }
    TU_OK(models_chain(30, MBD_JOINT_REVOLUTE, &m));
    check_sets_agree(m, 3u, 0, "chain30");
    check_sets_agree(m, 4u, 4, "chain30 loads");
    mbd_model_free(m);
    hdrive_params p;
    hdrive_default_params(&p);
    TU_OK(hdrive_build_model(&p, &m));
    check_sets_agree(m, 5u, 4, "hdrive");
    check_sets_agree(m, 6u, 0, "hdrive no loads");
    mbd_model_free(m);
}

/* One path of DOFs (every pair related: no zeroing) against the same chain with a second
 * root appended (runs that end at the roots, zeros between the two): the chain's block
 * agrees and the blocks between them vanish */
static void test_path_and_tree(void **state)
{
    (void)state;
    mbd_model *c = NULL, *t = mbd_model_create();
    TU_OK(models_chain(9, MBD_JOINT_REVOLUTE, &c));
    assert_non_null(t);
    double g[3];
    mbd_model_gravity(c, g);
    TU_OK(mbd_model_set_gravity(t, g));
    const int nb = mbd_model_body_count(c);
    for (int i = 0; i < nb; i++) {
        mbd_body_def def;
        TU_OK(mbd_body_def_get(c, i, &def));
        TU_OK(mbd_model_add_body(t, &def, NULL));
    }
    mbd_body_def extra;
    TU_OK(mbd_body_def_get(c, nb - 1, &extra));
    extra.parent = MBD_WORLD;
    extra.name = "extra";
    extra.joint_name = "extra";
    TU_OK(mbd_model_add_body(t, &extra, NULL));
    TU_OK(mbd_model_finalize(t));
    const int nv = mbd_model_nv(c), nt = mbd_model_nv(t);
    assert_int_equal(nt, nv + 1);
    double *q = tu_alloc(nt), *qd = tu_alloc(nt), *qdd = tu_alloc(nt);
    double *A = tu_alloc(nv * nv), *B = tu_alloc(nv * nv), *At = tu_alloc(nt * nt),
           *Bt = tu_alloc(nt * nt);
    unsigned s = 77u;
    models_random_state(t, &s, q, qd, qdd);
    mbd_data *dc = mbd_data_create(c), *dt = mbd_data_create(t);
    for (int avx2 = 0; avx2 <= tu_internal_avx2_set_runs(); avx2++) {
        tu_internal_set_kernels(c, avx2);
        tu_internal_set_kernels(t, avx2);
        TU_OK(mbd_inverse_dynamics_derivatives(c, dc, q, qd, qdd, NULL, 0, A, B));
        for (int k = 0; k < nt * nt; k++)
            At[k] = Bt[k] = NAN;   /* every entry must be written */
        TU_OK(mbd_inverse_dynamics_derivatives(t, dt, q, qd, qdd, NULL, 0, At, Bt));
        double e = 0.0;
        for (int r = 0; r < nt; r++)
            for (int k = 0; k < nt; k++) {
                const int in = r < nv && k < nv;
                const double x = in ? A[r * nv + k] : 0.0, y = in ? B[r * nv + k] : 0.0;
                if (r == nv && k == nv)
                    continue;   /* the extra body's own entry */
                e = fmax(e, fmax(fabs(At[r * nt + k] - x), fabs(Bt[r * nt + k] - y)));
            }
        assert_true(isfinite(At[nt * nt - 1]) && isfinite(Bt[nt * nt - 1]));
        if (!(e <= 1e-12 * (1.0 + tu_max_abs(A, nv * nv) + tu_max_abs(B, nv * nv))))
            fail_msg("path and tree differ by %.3g (avx2 %d)", e, avx2);
    }
    mbd_data_free(dc); mbd_data_free(dt);
    free(q); free(qd); free(qdd); free(A); free(B); free(At); free(Bt);
    mbd_model_free(c);
    mbd_model_free(t);
}

/* finite rates so large that dtau/dq overflows: MBD_ERR_NONFINITE from every entry kernel
 * (one path: both matrices at once, or one; a tree), in both kernel sets */
static void test_overflow_is_reported(void **state)
{
    (void)state;
    mbd_model *models[3] = { NULL, NULL, NULL };
    TU_OK(models_chain(3, MBD_JOINT_REVOLUTE, &models[0]));
    TU_OK(models_chain(6, MBD_JOINT_REVOLUTE, &models[1]));
    TU_OK(models_random_tree(7, 11u, 0x1e, 0, &models[2]));
    for (int i = 0; i < 3; i++) {
        mbd_model *m = models[i];
        const int nv = mbd_model_nv(m), nq = mbd_model_nq(m);
        double *q = tu_alloc(nq), *qd = tu_alloc(nv), *qdd = tu_alloc(nv);
        double *A = tu_alloc(nv * nv), *B = tu_alloc(nv * nv);
        unsigned seed = 5u;
        models_random_state(m, &seed, q, qd, qdd);
        qd[nv - 1] = 1e160;   /* the last DOF: its row's entries, reached by every kernel */
        mbd_data *d = mbd_data_create(m);
        assert_non_null(d);
        for (int avx2 = 0; avx2 <= tu_internal_avx2_set_runs(); avx2++) {
            tu_internal_set_kernels(m, avx2);
            assert_int_equal(mbd_inverse_dynamics_derivatives(m, d, q, qd, qdd, NULL, 0, A, B),
                             MBD_ERR_NONFINITE);
            assert_int_equal(mbd_inverse_dynamics_derivatives(m, d, q, qd, qdd, NULL, 0, A,
                                                              NULL), MBD_ERR_NONFINITE);
            /* dtau/dqd is linear in qd: it alone does not overflow */
            TU_OK(mbd_inverse_dynamics_derivatives(m, d, q, qd, qdd, NULL, 0, NULL, B));
            assert_true(tu_max_abs(B, nv * nv) > 1e150 && tu_max_abs(B, nv * nv) < 1e200);
        }
        qd[nv - 1] = 1.0;
        TU_OK(mbd_inverse_dynamics_derivatives(m, d, q, qd, qdd, NULL, 0, A, B));
        mbd_data_free(d);
        free(q); free(qd); free(qdd); free(A); free(B);
        mbd_model_free(m);
    }
}

/* dtau/dqd is linear in qd and vanishes at rest; at rest dtau/dq is the gravity term's
 * derivative alone, which qdd changes only through M(q) */
static void test_rest_and_errors(void **state)
{
    (void)state;
    mbd_model *m = NULL;
    TU_OK(models_arm7(&m));
    mbd_data *d = mbd_data_create(m);
    double q[7] = { 0.1, -0.2, 0.3, -1.2, 0.2, 1.0, -0.4 }, B[49], A[49];
    TU_OK(mbd_inverse_dynamics_derivatives(m, d, q, NULL, NULL, NULL, 0, A, B));
    assert_true(tu_max_abs(B, 49) == 0.0);
    assert_true(tu_max_abs(A, 49) > 0.1);
    assert_int_equal(mbd_inverse_dynamics_derivatives(m, d, NULL, NULL, NULL, NULL, 0, A, B),
                     MBD_ERR_NULL);
    q[3] = NAN;
    assert_int_equal(mbd_inverse_dynamics_derivatives(m, d, q, NULL, NULL, NULL, 0, A, B),
                     MBD_ERR_NONFINITE);
    assert_int_equal(mbd_base_wrench_derivatives(NULL, d, q, NULL, NULL, NULL, 0, A, B),
                     MBD_ERR_NULL);
    mbd_data_free(d);
    mbd_model_free(m);
}

/* the argument checks run inside the kernel copy: every bad argument still gives its
 * error, before the workspace or the model is touched */
static void test_entry_errors(void **state)
{
    (void)state;
    mbd_model *m = NULL;
    TU_OK(models_arm7(&m));
    mbd_data *d = mbd_data_create(m);
    double q[7] = { 0.1, -0.2, 0.3, -1.2, 0.2, 1.0, -0.4 }, B[49], A[49];
    mbd_load load = { 0 };
    load.body = 1;
    assert_int_equal(mbd_inverse_dynamics_derivatives(NULL, d, q, NULL, NULL, NULL, 0, A, B),
                     MBD_ERR_NULL);
    assert_int_equal(mbd_inverse_dynamics_derivatives(m, NULL, q, NULL, NULL, NULL, 0, A, B),
                     MBD_ERR_NULL);
    assert_int_equal(mbd_inverse_dynamics_derivatives(m, d, q, NULL, NULL, NULL, -1, A, B),
                     MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_inverse_dynamics_derivatives(m, d, q, NULL, NULL, NULL, 1, A, B),
                     MBD_ERR_NULL);
    load.body = 99;
    assert_int_equal(mbd_inverse_dynamics_derivatives(m, d, q, NULL, NULL, &load, 1, A, B),
                     MBD_ERR_ARGUMENT);
    load.body = 1;   /* a valid load: the call goes through */
    TU_OK(mbd_inverse_dynamics_derivatives(m, d, q, NULL, NULL, &load, 1, A, B));
    assert_true(tu_max_abs(B, 49) == 0.0);
    mbd_data_free(d);
    mbd_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_trees),
        cmocka_unit_test(test_free_joints),
        cmocka_unit_test(test_arm_and_hdrive),
        cmocka_unit_test(test_rest_and_errors),
        cmocka_unit_test(test_kernel_sets_agree),
        cmocka_unit_test(test_path_and_tree),
        cmocka_unit_test(test_overflow_is_reported),
        cmocka_unit_test(test_entry_errors),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
