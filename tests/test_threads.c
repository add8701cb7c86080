/*
 * test_threads.c - one finalised model shared by several threads, each with its own
 * workspace (mbd.h: "the model is read-only after mbd_model_finalize ... one workspace per
 * thread").
 *
 * Four threads start together (barrier) and compute inverse dynamics, bias forces, the mass
 * matrix, kinematics (poses, point velocities) and energy on states of their own, repeatedly;
 * every result must be bit-identical to the one computed for the same state by a single
 * thread beforehand (same code, same inputs: no tolerance). Also per thread: the last
 * message is thread-local, and models are built and loaded from URDF concurrently.
 * `make tsan` runs this file under ThreadSanitizer, which reports any data race.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd.h"
#include "models/models.h"
#include "testutil.h"

#define NTHREADS 4
#define NSTATES 8     /* per thread */
#define REPS 25       /* each thread goes over its states this many times */

/* everything one state gives, laid out in one array */
typedef struct results {
    double *tau, *h, *M;
    double pose[12];          /* last body: R and p */
    double pointv[3];
    double energy[2];
    double *qdd_fd;
} results;

typedef struct job {
    const mbd_model *model;
    int index;                /* thread number */
    const double *q, *qd, *qdd;   /* NSTATES states, row after row */
    results want[NSTATES];    /* single-threaded */
    int mismatches;
    int failures;             /* library calls that returned an error */
    int message_ok;
    pthread_barrier_t *barrier;
} job;

static double *alloc_doubles(size_t n)
{
    double *p = calloc(n ? n : 1, sizeof *p);
    assert_non_null(p);
    return p;
}

static void results_alloc(results *r, int nv)
{
    memset(r, 0, sizeof *r);
    r->tau = alloc_doubles((size_t)nv);
    r->h = alloc_doubles((size_t)nv);
    r->M = alloc_doubles((size_t)nv * (size_t)nv);
    r->qdd_fd = alloc_doubles((size_t)nv);
}

static void results_free(results *r)
{
    free(r->tau);
    free(r->h);
    free(r->M);
    free(r->qdd_fd);
}

static int results_equal(const results *a, const results *b, int nv)
{
    size_t n = (size_t)nv * sizeof(double);
    return memcmp(a->tau, b->tau, n) == 0 && memcmp(a->h, b->h, n) == 0 &&
           memcmp(a->M, b->M, n * (size_t)nv) == 0 &&
           memcmp(a->pose, b->pose, sizeof a->pose) == 0 &&
           memcmp(a->pointv, b->pointv, sizeof a->pointv) == 0 &&
           memcmp(a->qdd_fd, b->qdd_fd, n) == 0 &&
           memcmp(a->energy, b->energy, sizeof a->energy) == 0;
}

/* Returns the number of failed calls (0 when all succeeded). */
static int compute(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                   const double *qdd, results *r)
{
    int bad = 0, last = mbd_model_body_count(m) - 1;
    const double pt[3] = { 0.05, -0.1, 0.2 };
    bad += mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, r->tau) < 0;
    bad += mbd_bias_forces(m, d, q, qd, r->h) < 0;
    bad += mbd_mass_matrix(m, d, q, r->M) < 0;
    bad += mbd_kinematics(m, d, q, qd, qdd) < 0;
    bad += mbd_body_pose(m, d, last, r->pose, r->pose + 9) < 0;
    bad += mbd_point_velocity(m, d, last, pt, MBD_AXES_WORLD, r->pointv) < 0;
    bad += mbd_energy(m, d, q, qd, &r->energy[0], &r->energy[1]) < 0;
    bad += mbd_forward_dynamics(m, d, q, qd, r->tau, NULL, 0, r->qdd_fd) < 0;
    return bad;
}

static void *worker(void *arg)
{
    job *j = arg;
    const mbd_model *m = j->model;
    int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
    mbd_data *d = mbd_data_create(m);
    results got;
    results_alloc(&got, nv);
    pthread_barrier_wait(j->barrier);
    if (!d) {
        j->failures++;
    } else {
        for (int rep = 0; rep < REPS; rep++)
            for (int s = 0; s < NSTATES; s++) {
                /* each thread starts at a different state so that the calls interleave */
                int k = (s + j->index) % NSTATES;
                j->failures += compute(m, d, j->q + (size_t)k * (size_t)nq,
                                       j->qd + (size_t)k * (size_t)nv,
                                       j->qdd + (size_t)k * (size_t)nv, &got);
                j->mismatches += !results_equal(&got, &j->want[k], nv);
            }
        /* a failure here leaves a message that only this thread sees */
        char want[64];
        snprintf(want, sizeof want, "body index %d", 1000 + j->index);
        double R[9];
        int rc = mbd_body_pose(m, d, 1000 + j->index, R, NULL);
        for (int k = 0; k < 200; k++)   /* others write their messages meanwhile */
            (void)mbd_status_name(rc);
        j->message_ok = rc == MBD_ERR_ARGUMENT && strstr(mbd_last_message(), want) != NULL;
    }
    results_free(&got);
    mbd_data_free(d);
    return NULL;
}

static void run_shared(const mbd_model *m, unsigned seed)
{
    int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
    job jobs[NTHREADS];
    pthread_t tid[NTHREADS];
    pthread_barrier_t barrier;
    assert_int_equal(pthread_barrier_init(&barrier, NULL, NTHREADS), 0);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    for (int t = 0; t < NTHREADS; t++) {
        job *j = &jobs[t];
        memset(j, 0, sizeof *j);
        j->model = m;
        j->index = t;
        j->barrier = &barrier;
        double *q = alloc_doubles((size_t)NSTATES * (size_t)nq);
        double *qd = alloc_doubles((size_t)NSTATES * (size_t)nv);
        double *qdd = alloc_doubles((size_t)NSTATES * (size_t)nv);
        for (int s = 0; s < NSTATES; s++) {
            double *qs = q + (size_t)s * (size_t)nq, *vs = qd + (size_t)s * (size_t)nv;
            /* a valid configuration (unit quaternions too): neutral moved along a velocity;
               angles beyond pi/2 too, where cos < 0 and rounding differs most */
            for (int k = 0; k < nv; k++)
                vs[k] = tu_uniform(&seed, -3.0, 3.0);
            assert_int_equal(mbd_neutral_configuration(m, qs), MBD_OK);
            assert_int_equal(mbd_integrate_configuration(m, qs, vs, 1.0, qs), MBD_OK);
            models_random_state(m, &seed, NULL, NULL, qdd + (size_t)s * (size_t)nv);
            results_alloc(&j->want[s], nv);
            assert_int_equal(compute(m, d, qs, vs, qdd + (size_t)s * (size_t)nv, &j->want[s]), 0);
        }
        j->q = q, j->qd = qd, j->qdd = qdd;
    }
    mbd_data_free(d);
    for (int t = 0; t < NTHREADS; t++)
        assert_int_equal(pthread_create(&tid[t], NULL, worker, &jobs[t]), 0);
    for (int t = 0; t < NTHREADS; t++)
        assert_int_equal(pthread_join(tid[t], NULL), 0);
    pthread_barrier_destroy(&barrier);
    for (int t = 0; t < NTHREADS; t++) {
        job *j = &jobs[t];
        if (j->mismatches || j->failures || !j->message_ok)
            print_error("thread %d: %d results differ from the single-threaded ones, %d calls "
                        "failed, thread-local message %s\n", t, j->mismatches, j->failures,
                        j->message_ok ? "ok" : "wrong");
        assert_int_equal(j->failures, 0);
        assert_int_equal(j->mismatches, 0);
        assert_true(j->message_ok);
        /* the threads' states really differ (not the same computation four times) */
        if (t > 0)
            assert_memory_not_equal(j->want[0].tau, jobs[0].want[0].tau,
                                    (size_t)nv * sizeof(double));
    }
    for (int t = 0; t < NTHREADS; t++) {
        job *j = &jobs[t];
        for (int s = 0; s < NSTATES; s++)
            results_free(&j->want[s]);
        free((void *)j->q), free((void *)j->qd), free((void *)j->qdd);
    }
}

static void test_random_tree_shared_by_four_threads(void **state)
{
    (void)state;
    int all = (1 << MBD_JOINT_FIXED) | (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) |
              (1 << MBD_JOINT_HELICAL) | (1 << MBD_JOINT_SPHERICAL) | (1 << MBD_JOINT_FLOATING);
    mbd_model *m;
    assert_int_equal(models_random_tree(40, 2024u, all, 1, &m), MBD_OK);
    run_shared(m, 11u);
    mbd_model_free(m);
}

static void test_urdf_model_shared_by_four_threads(void **state)
{
    (void)state;
    mbd_urdf_options opt = mbd_urdf_default_options();
    opt.floating_base = 1;
    mbd_model *m;
    assert_true(mbd_urdf_load_file("tests/models/hyq_no_sensors.urdf", &opt, &m) >= 0);
    run_shared(m, 12u);
    mbd_model_free(m);
}

/* building and loading in several threads at once (each its own model) */
static void *loader(void *arg)
{
    int *ok = arg;
    static const char *const files[] = { "tests/models/panda.urdf", "tests/models/solo12.urdf",
                                         "tests/models/ur5_robot.urdf", "tests/models/kinova.urdf" };
    int idx = *ok;
    *ok = 1;
    for (int rep = 0; rep < 5; rep++) {
        mbd_model *m = NULL;
        if (mbd_urdf_load_file(files[idx % 4], NULL, &m) < 0 || !m)
            *ok = 0;
        mbd_model_free(m);
        int mask = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_SPHERICAL);
        if (models_random_tree(20, (unsigned)(idx * 100 + rep), mask, 0, &m) != MBD_OK)
            *ok = 0;
        mbd_model_free(m);
    }
    return NULL;
}

static void test_concurrent_building_and_loading(void **state)
{
    (void)state;
    pthread_t tid[NTHREADS];
    int ok[NTHREADS];
    for (int t = 0; t < NTHREADS; t++) {
        ok[t] = t;
        assert_int_equal(pthread_create(&tid[t], NULL, loader, &ok[t]), 0);
    }
    for (int t = 0; t < NTHREADS; t++) {
        assert_int_equal(pthread_join(tid[t], NULL), 0);
        assert_int_equal(ok[t], 1);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_tree_shared_by_four_threads),
        cmocka_unit_test(test_urdf_model_shared_by_four_threads),
        cmocka_unit_test(test_concurrent_building_and_loading),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
