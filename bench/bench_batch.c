/*
 * bench_batch.c - the batch functions on 2 threads against 1, N = 100,000 H-drive states:
 * inverse dynamics, forward dynamics, mass matrices and the base wrench. Each figure is the
 * median of SAMPLES whole-batch runs, one- and two-thread runs alternated so that both see
 * the same machine load, with the process's CPU time of the two-thread runs over the
 * one-thread runs (the cost of splitting the work, whatever else the machine runs).
 * Then three checks of what limits the speedup: the same 1-thread inverse dynamics batch
 * in two processes at once against one process alone (what the machine gives two
 * independent loops: threads cannot do better), 1 against 2 threads on 2,000 states that
 * stay in the caches (the share of the limit that is memory traffic), with threads started
 * per call and on a pool (mbd_pool), and what the second thread costs a call (a batch of 2
 * states): started and joined, or a pool's worker woken. The load average is printed with
 * them: other work on the machine takes CPUs from both threads and processes.
 * Writes BUILD/bench/batch.csv.
 */
#include <stdio.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "hdrive/hdrive.h"
#include "mbd.h"
#include "models/models.h"
#include "timing.h"

enum { N = 100000, SAMPLES = 7 };

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return v[n / 2];
}

typedef enum op { OP_ID, OP_FD, OP_MASS, OP_WRENCH } op;
static const char *const op_name[] = {"inverse dynamics", "forward dynamics", "mass matrix",
                                      "ID + base wrench"};

/* CPU time of the whole process (all threads), ns */
static double cpu_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

static double last_cpu_ns;

static double run(op o, const mbd_model *m, mbd_batch *b, const double *q, const double *qd,
                  const double *x, double *out, double *w)
{
    double c0 = cpu_now_ns();
    double t0 = bench_now_ns();
    int st = 0;
    switch (o) {
    case OP_ID: st = mbd_inverse_dynamics_batch(m, b, N, q, qd, x, NULL, 0, out); break;
    case OP_FD: st = mbd_forward_dynamics_batch(m, b, N, q, qd, x, NULL, 0, out); break;
    case OP_MASS: st = mbd_mass_matrix_batch(m, b, N, q, out); break;
    case OP_WRENCH:
        st = mbd_base_wrench_batch(m, b, N, q, qd, x, NULL, 0, NULL, out, w);
        break;
    }
    double t = bench_now_ns() - t0;
    last_cpu_ns = cpu_now_ns() - c0;
    if (st < 0) {
        printf("batch failed: %s\n", mbd_last_message());
        exit(1);
    }
    return t;
}

/* the 1-minute load average, or -1 */
static double load_average(void)
{
    FILE *f = fopen("/proc/loadavg", "r");
    double l = -1;
    if (f) {
        if (fscanf(f, "%lf", &l) != 1)
            l = -1;
        fclose(f);
    }
    return l;
}

/* median wall ns per state of `reps` 1-thread ID batches of n states, `samples` times */
static double id_loop(const mbd_model *m, mbd_data *d, int n, int reps, const double *q,
                      const double *qd, const double *qdd, double *out)
{
    double t[SAMPLES];
    mbd_batch b = {1, &d, -1, NULL};
    for (int s = 0; s < SAMPLES; s++) {
        double t0 = bench_now_ns();
        for (int r = 0; r < reps; r++)
            mbd_inverse_dynamics_batch(m, &b, n, q, qd, qdd, NULL, 0, out);
        t[s] = (bench_now_ns() - t0) / ((double)n * reps);
    }
    return median(t, SAMPLES);
}

/* The 1-thread loop alone, then in two processes at once (each its own copy of the
 * arrays, after fork): the throughput of the two over the one's. */
static double two_processes(const mbd_model *m, mbd_data *d, const double *q,
                            const double *qd, const double *qdd, double *out, double *alone)
{
    *alone = id_loop(m, d, N, 1, q, qd, qdd, out);
    int fd[2][2];
    pid_t pid[2];
    for (int c = 0; c < 2; c++) {
        if (pipe(fd[c]) != 0)
            return 0;
        pid[c] = fork();
        if (pid[c] < 0)
            return 0;
        if (pid[c] == 0) {
            double t = id_loop(m, d, N, 1, q, qd, qdd, out);
            ssize_t w = write(fd[c][1], &t, sizeof t);
            _exit(w == (ssize_t)sizeof t ? 0 : 1);
        }
        close(fd[c][1]);
    }
    double sum = 0;
    int got = 0;
    for (int c = 0; c < 2; c++) {
        double t;
        if (read(fd[c][0], &t, sizeof t) == (ssize_t)sizeof t) {
            sum += *alone / t;
            got++;
        }
        close(fd[c][0]);
        waitpid(pid[c], NULL, 0);
    }
    return got == 2 ? sum : 0;
}

int main(void)
{
    hdrive_params p;
    hdrive_default_params(&p);
    mbd_model *m = NULL;
    if (hdrive_build_model(&p, &m) < 0) {
        printf("hdrive model: %s\n", mbd_last_message());
        return 1;
    }
    int nq = mbd_model_nq(m), nv = mbd_model_nv(m);
    double *q = malloc(sizeof(double) * N * (size_t)nq);
    double *qd = malloc(sizeof(double) * N * (size_t)nv);
    double *qdd = malloc(sizeof(double) * N * (size_t)nv);
    double *out = malloc(sizeof(double) * N * (size_t)(nv * nv));
    double *w = malloc(sizeof(double) * N * 6);
    if (!q || !qd || !qdd || !out || !w)
        return 1;
    unsigned seed = 7;
    for (int k = 0; k < N; k++)
        models_random_state(m, &seed, q + (size_t)k * nq, qd + (size_t)k * nv,
                            qdd + (size_t)k * nv);
    mbd_data *data[2] = {mbd_data_create(m), mbd_data_create(m)};
    FILE *csv = bench_csv_open("batch.csv");
    if (csv)
        fprintf(csv, "function,states,ns_per_state_1thread,ns_per_state_2threads,speedup,"
                     "cpu_ratio_2_to_1\n");
    printf("H-drive (%d DOF), %d states, median of %d runs; wall ns per state, and the CPU\n"
           "time of 2 threads over 1 (1.00: splitting the work costs nothing)\n", nv, N,
           SAMPLES);
    printf("  %-18s %14s %14s %8s %8s\n", "", "1 thread ns", "2 threads ns", "speedup",
           "CPU 2/1");
    for (int o = OP_ID; o <= OP_WRENCH; o++) {
        double t1[SAMPLES], t2[SAMPLES], c1[SAMPLES], c2[SAMPLES];
        mbd_batch b1 = {1, data, -1, NULL}, b2 = {2, data, -1, NULL};
        run((op)o, m, &b2, q, qd, qdd, out, w);   /* warm up */
        for (int s = 0; s < SAMPLES; s++) {
            t1[s] = run((op)o, m, &b1, q, qd, qdd, out, w);
            c1[s] = last_cpu_ns;
            t2[s] = run((op)o, m, &b2, q, qd, qdd, out, w);
            c2[s] = last_cpu_ns;
        }
        double m1 = median(t1, SAMPLES) / N, m2 = median(t2, SAMPLES) / N;
        double cr = median(c2, SAMPLES) / median(c1, SAMPLES);
        printf("  %-18s %14.1f %14.1f %7.2fx %8.2f\n", op_name[o], m1, m2, m1 / m2, cr);
        if (csv)
            fprintf(csv, "%s,%d,%.2f,%.2f,%.3f,%.3f\n", op_name[o], N, m1, m2, m1 / m2, cr);
    }
    /* what limits it */
    double load0 = load_average(), alone = 0;
    double pair = two_processes(m, data[0], q, qd, qdd, out, &alone);
    enum { SMALL = 2000, REPS = 50 };
    mbd_pool *pool = mbd_pool_create(2);
    if (!pool) {
        printf("mbd_pool_create: %s\n", mbd_last_message());
        return 1;
    }
    /* 2 threads on SMALL states, started per call (k = 0) or a pool's (k = 1) */
    double s1 = id_loop(m, data[0], SMALL, REPS, q, qd, qdd, out), small2[2];
    for (int k = 0; k < 2; k++) {
        mbd_batch b2 = {2, data, -1, k ? pool : NULL};
        double s2[SAMPLES];
        for (int s = 0; s < SAMPLES; s++) {
            double t0 = bench_now_ns();
            for (int r = 0; r < REPS; r++)
                mbd_inverse_dynamics_batch(m, &b2, SMALL, q, qd, qdd, NULL, 0, out);
            s2[s] = (bench_now_ns() - t0) / ((double)SMALL * REPS);
        }
        small2[k] = median(s2, SAMPLES);
    }
    /* what a second thread costs a call: a batch of 2 states on 2 threads against 1, the
       thread started and joined (k = 0) or a pool's worker woken (k = 1) */
    double tiny[3][SAMPLES];
    for (int th = 0; th < 3; th++) {
        mbd_batch bt = {th ? 2 : 1, data, -1, th == 2 ? pool : NULL};
        for (int s = 0; s < SAMPLES; s++) {
            double t0 = bench_now_ns();
            for (int r = 0; r < 100; r++)
                mbd_inverse_dynamics_batch(m, &bt, 2, q, qd, qdd, NULL, 0, out);
            tiny[th][s] = (bench_now_ns() - t0) / 100;
        }
    }
    double tiny1 = median(tiny[0], SAMPLES);
    double start_us = (median(tiny[1], SAMPLES) - tiny1) * 1e-3;
    double wake_us = (median(tiny[2], SAMPLES) - tiny1) * 1e-3;
    mbd_pool_free(pool);
    printf("  inverse dynamics, 1 thread in 2 processes at once: %.2fx the throughput of one"
           " alone (%.1f ns per state)\n", pair, alone);
    printf("  inverse dynamics on %d cache-resident states (x %d): 1 thread %.1f ns; 2 threads"
           " %.1f ns (%.2fx), on a pool %.1f ns (%.2fx)\n", SMALL, REPS, s1, small2[0],
           s1 / small2[0], small2[1], s1 / small2[1]);
    printf("  a second thread a call: %.1f us started and joined, %.1f us a pool's worker"
           " (the %d-state ID batch takes %.1f ms on 1 thread)\n", start_us, wake_us, N,
           alone * N * 1e-6);
    printf("  load average %.2f before these checks, %.2f after (2 CPUs)\n", load0,
           load_average());
    if (csv) {
        fprintf(csv, "inverse dynamics 2 processes,%d,%.2f,,%.3f,\n", N, alone, pair);
        fprintf(csv, "inverse dynamics cache-resident,%d,%.2f,%.2f,%.3f,\n", SMALL, s1,
                small2[0], s1 / small2[0]);
        fprintf(csv, "inverse dynamics cache-resident pool,%d,%.2f,%.2f,%.3f,\n", SMALL, s1,
                small2[1], s1 / small2[1]);
        bench_csv_close(csv, "batch.csv");
    }
    mbd_data_free(data[0]);
    mbd_data_free(data[1]);
    mbd_model_free(m);
    free(q);
    free(qd);
    free(qdd);
    free(out);
    free(w);
    return 0;
}
