/*
 * bench_batch.c - the batch functions on 2 threads against 1, N = 100,000 H-drive states:
 * inverse dynamics, forward dynamics, mass matrices and the base wrench. Each figure is the
 * median of SAMPLES whole-batch runs, one- and two-thread runs alternated so that both see
 * the same machine load, with the process's CPU time of the two-thread runs over the
 * one-thread runs (the cost of splitting the work, whatever else the machine runs).
 * Writes BUILD/bench/batch.csv.
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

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
        mbd_batch b1 = {1, data, -1}, b2 = {2, data, -1};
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
    if (csv)
        bench_csv_close(csv, "batch.csv");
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
