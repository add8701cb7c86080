/*
 * test_batch.c - the batch functions against the one-call functions, state by state, bit
 * for bit (memcmp): inverse dynamics with per-state loads, bias forces, mass matrices,
 * forward dynamics and the base wrench in every reference frame, with 1, 2 and 3 threads,
 * workspaces given or created inside, threads started per call or a pool's (one pool used
 * by many calls, by two calling threads at once). The first failing state is reported by
 * index.
 */
#include <pthread.h>
#include <sys/wait.h>
#include <unistd.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hdrive/hdrive.h"
#include "mbd.h"
#include "models/models.h"
#include "testutil.h"

enum { NSTATE = 37 };

typedef struct states {
    int nq, nv, n;
    double *q, *qd, *qdd, *tau;
    mbd_load *loads;   /* 2 per state */
} states;

static void states_make(const mbd_model *m, int n, states *s)
{
    s->nq = mbd_model_nq(m);
    s->nv = mbd_model_nv(m);
    s->n = n;
    s->q = tu_alloc(n * s->nq);
    s->qd = tu_alloc(n * s->nv);
    s->qdd = tu_alloc(n * s->nv);
    s->tau = tu_alloc(n * s->nv);
    s->loads = calloc((size_t)(2 * n), sizeof *s->loads);
    assert_non_null(s->loads);
    unsigned seed = 12345;
    int nb = mbd_model_body_count(m);
    for (int k = 0; k < n; k++) {
        models_random_state(m, &seed, s->q + k * s->nq, s->qd + k * s->nv, s->qdd + k * s->nv);
        tu_uniform_vec(&seed, s->tau + k * s->nv, s->nv, -2.0, 2.0);
        for (int j = 0; j < 2; j++) {
            mbd_load *L = &s->loads[2 * k + j];
            L->body = tu_uniform_int(&seed, nb);
            L->point_axes = j ? MBD_AXES_WORLD : MBD_AXES_BODY;
            L->vector_axes = j ? MBD_AXES_BODY : MBD_AXES_WORLD;
            tu_uniform_vec(&seed, L->point, 3, -0.5, 0.5);
            tu_uniform_vec(&seed, L->force, 3, -3.0, 3.0);
            tu_uniform_vec(&seed, L->torque, 3, -1.0, 1.0);
        }
    }
}

static void states_free(states *s)
{
    free(s->q);
    free(s->qd);
    free(s->qdd);
    free(s->tau);
    free(s->loads);
}

/* the one-call version of a frame's base wrench, written out from the API */
static void single_wrench(const mbd_model *m, mbd_data *d, const mbd_wrench_frame *f,
                          double w[6])
{
    double R[9], p[3], pw[3];
    const double *point = f->point;
    if (f->point_body != MBD_WORLD) {
        TU_OK(mbd_body_pose(m, d, f->point_body, R, p));
        if (point)
            for (int i = 0; i < 3; i++)
                pw[i] = p[i] + (R[3 * i] * point[0] + R[3 * i + 1] * point[1] +
                                R[3 * i + 2] * point[2]);
        else
            memcpy(pw, p, sizeof pw);
        point = pw;
    }
    TU_OK(mbd_base_wrench(m, d, point, w));
    if (f->axes_body != MBD_WORLD) {
        TU_OK(mbd_body_pose(m, d, f->axes_body, R, NULL));
        double b[6];
        for (int part = 0; part < 2; part++)
            for (int i = 0; i < 3; i++)
                b[3 * part + i] = R[i] * w[3 * part] + R[3 + i] * w[3 * part + 1] +
                                  R[6 + i] * w[3 * part + 2];
        memcpy(w, b, sizeof b);
    }
}

static void check_model(const mbd_model *m)
{
    states s;
    states_make(m, NSTATE, &s);
    int nq = s.nq, nv = s.nv, n = s.n;
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    double *tau1 = tu_alloc(n * nv), *h1 = tu_alloc(n * nv), *M1 = tu_alloc(n * nv * nv);
    double *qdd1 = tu_alloc(n * nv), *tauL1 = tu_alloc(n * nv), *qddL1 = tu_alloc(n * nv);
    for (int k = 0; k < n; k++) {
        const double *q = s.q + k * nq, *qd = s.qd + k * nv;
        TU_OK(mbd_inverse_dynamics(m, d, q, qd, s.qdd + k * nv, NULL, 0, tau1 + k * nv));
        TU_OK(mbd_inverse_dynamics(m, d, q, qd, s.qdd + k * nv, s.loads + 2 * k, 2,
                                   tauL1 + k * nv));
        TU_OK(mbd_bias_forces(m, d, q, qd, h1 + k * nv));
        TU_OK(mbd_mass_matrix(m, d, q, M1 + k * nv * nv));
        TU_OK(mbd_forward_dynamics(m, d, q, qd, s.tau + k * nv, NULL, 0, qdd1 + k * nv));
        TU_OK(mbd_forward_dynamics(m, d, q, qd, s.tau + k * nv, s.loads + 2 * k, 2,
                                   qddL1 + k * nv));
    }
    /* frames: world; root origin in world axes; a point of the root in root axes; the
     * world origin in root axes; a world point */
    static const double pt[3] = {0.3, -0.2, 0.7};
    int root = 0;
    const mbd_wrench_frame frames[] = {
        {MBD_WORLD, NULL, MBD_WORLD}, {root, NULL, MBD_WORLD}, {root, pt, root},
        {MBD_WORLD, NULL, root},      {MBD_WORLD, pt, MBD_WORLD}, {root, NULL, root},
    };
    enum { NF = sizeof frames / sizeof frames[0] };
    double *w1 = tu_alloc(NF * n * 6);
    for (int f = 0; f < NF; f++)
        for (int k = 0; k < n; k++) {
            double tmp[64];
            assert_true(nv <= 64);
            TU_OK(mbd_inverse_dynamics(m, d, s.q + k * nq, s.qd + k * nv, s.qdd + k * nv,
                                       s.loads + 2 * k, 2, tmp));
            single_wrench(m, d, &frames[f], w1 + (f * n + k) * 6);
        }

    double *out = tu_alloc(n * nv * nv), *w = tu_alloc(n * 6);
    mbd_data *given[3];
    for (int t = 0; t < 3; t++)
        given[t] = mbd_data_create(m);
    mbd_pool *pool = mbd_pool_create(3);
    assert_non_null(pool);
    for (int threads = 1; threads <= 3; threads++) {
        for (int own = 0; own < 4; own++) {   /* workspaces given or not, a pool or not */
            mbd_batch b = {threads, own % 2 ? given : NULL, 99, own >= 2 ? pool : NULL};
            size_t vb = (size_t)(n * nv) * sizeof(double);
            TU_OK(mbd_inverse_dynamics_batch(m, &b, n, s.q, s.qd, s.qdd, NULL, 0, out));
            assert_int_equal(b.failed, -1);
            assert_memory_equal(out, tau1, vb);
            TU_OK(mbd_inverse_dynamics_batch(m, &b, n, s.q, s.qd, s.qdd, s.loads, 2, out));
            assert_memory_equal(out, tauL1, vb);
            TU_OK(mbd_bias_forces_batch(m, &b, n, s.q, s.qd, out));
            assert_memory_equal(out, h1, vb);
            TU_OK(mbd_mass_matrix_batch(m, &b, n, s.q, out));
            assert_memory_equal(out, M1, vb * (size_t)nv);
            TU_OK(mbd_forward_dynamics_batch(m, &b, n, s.q, s.qd, s.tau, NULL, 0, out));
            assert_memory_equal(out, qdd1, vb);
            TU_OK(mbd_forward_dynamics_batch(m, &b, n, s.q, s.qd, s.tau, s.loads, 2, out));
            assert_memory_equal(out, qddL1, vb);
            for (int f = 0; f < NF; f++) {
                memset(out, 0, vb);
                TU_OK(mbd_base_wrench_batch(m, &b, n, s.q, s.qd, s.qdd, s.loads, 2,
                                            &frames[f], f % 2 ? NULL : out, w));
                assert_memory_equal(w, w1 + f * n * 6, (size_t)n * 6 * sizeof(double));
                if (f % 2 == 0)
                    assert_memory_equal(out, tauL1, vb);
            }
        }
    }
    /* a NULL frame is the world frame; a NULL batch is one thread */
    TU_OK(mbd_base_wrench_batch(m, NULL, n, s.q, s.qd, s.qdd, s.loads, 2, NULL, NULL, w));
    assert_memory_equal(w, w1, (size_t)n * 6 * sizeof(double));

    /* the first failing state (NaN in its q) is named, by index and in the message, and
     * the others are computed */
    s.q[17 * nq] = NAN;
    s.q[30 * nq] = NAN;
    for (int threads = 1; threads <= 6; threads++) {
        mbd_batch b = {threads > 3 ? threads - 3 : threads, NULL, -1, threads > 3 ? pool : NULL};
        memset(out, 0, (size_t)(n * nv) * sizeof(double));
        int st = mbd_inverse_dynamics_batch(m, &b, n, s.q, s.qd, s.qdd, NULL, 0, out);
        assert_int_equal(st, MBD_ERR_NONFINITE);
        assert_int_equal(b.failed, 17);
        assert_true(strncmp(mbd_last_message(), "state 17: ", 10) == 0);
        assert_memory_equal(out + 18 * nv, tau1 + 18 * nv, (size_t)(12 * nv) * sizeof(double));
    }
    /* the first failure wins whichever thread meets it and whenever: every state from 20
     * on fails too (other threads take those blocks while the first is still early), and
     * then only the last state fails */
    for (int k = 20; k < n; k++)
        s.q[k * nq] = NAN;
    for (int threads = 1; threads <= 3; threads++) {
        mbd_batch b = {threads, NULL, -1, NULL};
        assert_int_equal(mbd_mass_matrix_batch(m, &b, n, s.q, out), MBD_ERR_NONFINITE);
        assert_int_equal(b.failed, 17);
    }
    for (int k = 0; k < n; k++)
        s.q[k * nq] = k == n - 1 ? NAN : 0.1;
    for (int threads = 1; threads <= 3; threads++) {
        mbd_batch b = {threads, NULL, -1, NULL};
        assert_int_equal(mbd_forward_dynamics_batch(m, &b, n, s.q, s.qd, s.tau, NULL, 0, out),
                         MBD_ERR_NONFINITE);
        assert_int_equal(b.failed, n - 1);
    }
    mbd_pool_free(pool);
    for (int t = 0; t < 3; t++)
        mbd_data_free(given[t]);
    free(out);
    free(w);
    free(w1);
    free(tau1);
    free(h1);
    free(M1);
    free(qdd1);
    free(tauL1);
    free(qddL1);
    mbd_data_free(d);
    states_free(&s);
}

static void test_hdrive(void **state)
{
    (void)state;
    hdrive_params p;
    hdrive_default_params(&p);
    mbd_model *m = NULL;
    TU_OK(hdrive_build_model(&p, &m));
    check_model(m);
    mbd_model_free(m);
}

static void test_random_trees(void **state)
{
    (void)state;
    int all = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) |
              (1 << MBD_JOINT_HELICAL) | (1 << MBD_JOINT_SPHERICAL);
    for (unsigned seed = 1; seed <= 3; seed++) {
        mbd_model *m = NULL;
        TU_OK(models_random_tree(9, seed, all, (int)(seed & 1), &m));
        check_model(m);
        mbd_model_free(m);
    }
}

static void test_bad_arguments(void **state)
{
    (void)state;
    mbd_model *m = NULL;
    TU_OK(models_chain(3, MBD_JOINT_REVOLUTE, &m));
    double q[3] = {0}, tau[3];
    mbd_batch b = {2, NULL, 0, NULL};
    assert_int_equal(mbd_inverse_dynamics_batch(m, &b, 1, NULL, q, q, NULL, 0, tau),
                     MBD_ERR_NULL);
    assert_int_equal(mbd_inverse_dynamics_batch(m, &b, -1, q, q, q, NULL, 0, tau),
                     MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_inverse_dynamics_batch(m, &b, 1, q, q, q, NULL, 2, tau),
                     MBD_ERR_NULL);
    TU_OK(mbd_inverse_dynamics_batch(m, &b, 0, q, q, q, NULL, 0, tau));
    /* more threads than states */
    b.nthreads = 8;
    TU_OK(mbd_inverse_dynamics_batch(m, &b, 1, q, q, q, NULL, 0, tau));
    mbd_data *none[2] = {NULL, NULL};
    b.nthreads = 2;
    b.data = none;
    assert_int_equal(mbd_inverse_dynamics_batch(m, &b, 4, q, q, q, NULL, 0, tau),
                     MBD_ERR_NULL);
    mbd_model_free(m);
}

/* two threads calling batches on one pool at once: each call's results are its own */
typedef struct pool_user {
    const mbd_model *m;
    mbd_pool *pool;
    const states *s;
    const double *tau1;   /* the one-call inverse dynamics of every state */
    int rounds, mismatches, failures;
} pool_user;

static void *use_pool(void *arg)
{
    pool_user *u = arg;
    int n = u->s->n, nv = u->s->nv;
    double *out = calloc((size_t)(n * nv), sizeof(double));
    if (!out) {
        u->failures++;
        return NULL;
    }
    for (int r = 0; r < u->rounds; r++) {
        int k = 1 + r % n;   /* batches of 1..n states */
        mbd_batch b = {2 + r % 2, NULL, -1, u->pool};
        memset(out, 0, (size_t)(n * nv) * sizeof(double));
        if (mbd_inverse_dynamics_batch(u->m, &b, k, u->s->q, u->s->qd, u->s->qdd, NULL, 0,
                                       out) != MBD_OK)
            u->failures++;
        else if (memcmp(out, u->tau1, (size_t)(k * nv) * sizeof(double)) != 0)
            u->mismatches++;
    }
    free(out);
    return NULL;
}

static void test_pool(void **state)
{
    (void)state;
    mbd_model *m = NULL;
    TU_OK(models_chain(6, MBD_JOINT_REVOLUTE, &m));
    states s;
    states_make(m, NSTATE, &s);
    int nv = s.nv;
    mbd_data *d = mbd_data_create(m);
    double *tau1 = tu_alloc(s.n * nv);
    for (int k = 0; k < s.n; k++)
        TU_OK(mbd_inverse_dynamics(m, d, s.q + k * s.nq, s.qd + k * nv, s.qdd + k * nv, NULL, 0,
                                   tau1 + k * nv));
    mbd_pool *pool = mbd_pool_create(3);
    assert_non_null(pool);
    assert_int_equal(mbd_pool_threads(pool), 3);
    pool_user u[2] = {{m, pool, &s, tau1, 200, 0, 0}, {m, pool, &s, tau1, 200, 0, 0}};
    pthread_t other;
    assert_int_equal(pthread_create(&other, NULL, use_pool, &u[1]), 0);
    use_pool(&u[0]);
    pthread_join(other, NULL);
    for (int i = 0; i < 2; i++) {
        assert_int_equal(u[i].failures, 0);
        assert_int_equal(u[i].mismatches, 0);
    }
    /* more threads than the pool has: refused, by name */
    mbd_batch b = {4, NULL, -1, pool};
    double *out = tu_alloc(s.n * nv);
    assert_int_equal(mbd_inverse_dynamics_batch(m, &b, s.n, s.q, s.qd, s.qdd, NULL, 0, out),
                     MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "pool of 3"));
    mbd_pool_free(pool);
    /* a pool of one thread is the caller alone; bad sizes are refused */
    pool = mbd_pool_create(1);
    assert_non_null(pool);
    b.nthreads = 1;
    b.pool = pool;
    TU_OK(mbd_inverse_dynamics_batch(m, &b, s.n, s.q, s.qd, s.qdd, NULL, 0, out));
    assert_memory_equal(out, tau1, (size_t)(s.n * nv) * sizeof(double));
    mbd_pool_free(pool);
    /* a forked child has the pool's memory but not its workers: refused there, by name,
       and freed without waiting for them; the parent's pool still works. Not under
       memcheck (MBD_TEST_SHORT), which counts the child's copy of the parent's memory as
       leaked when it exits. */
    pool = mbd_pool_create(2);
    assert_non_null(pool);
    fflush(NULL);
    pid_t child = getenv("MBD_TEST_SHORT") ? -1 : fork();
    if (child == 0) {
        mbd_batch bc = {2, NULL, -1, pool};
        int st = mbd_inverse_dynamics_batch(m, &bc, s.n, s.q, s.qd, s.qdd, NULL, 0, out);
        int named = strstr(mbd_last_message(), "another process") != NULL;
        mbd_pool_free(pool);
        _exit(st == MBD_ERR_MISUSE && named ? 0 : 1);
    }
    if (child > 0) {
        int wstatus = 0;
        assert_int_equal(waitpid(child, &wstatus, 0), child);
        assert_true(WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0);
    }
    b.nthreads = 2;
    b.pool = pool;
    TU_OK(mbd_inverse_dynamics_batch(m, &b, s.n, s.q, s.qd, s.qdd, NULL, 0, out));
    assert_memory_equal(out, tau1, (size_t)(s.n * nv) * sizeof(double));
    mbd_pool_free(pool);
    assert_null(mbd_pool_create(0));
    assert_non_null(strstr(mbd_last_message(), "mbd_pool_create: 0 threads"));
    assert_null(mbd_pool_create(257));
    assert_int_equal(mbd_pool_threads(NULL), 0);
    mbd_pool_free(NULL);
    free(out);
    free(tau1);
    mbd_data_free(d);
    states_free(&s);
    mbd_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hdrive),
        cmocka_unit_test(test_random_trees),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_pool),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
