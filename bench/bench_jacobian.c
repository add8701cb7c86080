/* bench_jacobian.c - ns per call of one frame Jacobian, of Jdot qd and of the centre-of-mass
 * Jacobian against RNEA on the same states, on the H-drive (its tool frame), the 7-DOF arm
 * and the 30-body revolute chain (a point on the last body); the aim is a Jacobian at most
 * 1x RNEA. Ratios are medians over rounds that time RNEA and the other call alternately (the
 * clock of a shared machine wanders within a run); build/bench/jacobian.csv has the table.
 *
 *   bench_jacobian --count MODEL CALL N   N calls of CALL (rnea, jacobian, jacobian_local,
 *                                         jdot_qd, com) on MODEL (hdrive, arm7, chain30)
 *                                         and nothing else, for instruction counts under
 *                                         callgrind */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd_toolkit.h"
#include "suite.h"
#include "timing.h"
#include "hdrive/hdrive.h"
#include "models/models.h"

typedef struct ctx {
    bench_states s;
    int frame, body;          /* frame >= 0: a frame; otherwise the point on body */
    double point[3];
    double *J;                /* 6 x nv */
} ctx;

static void run_rnea(void *c_, int k)
{
    ctx *c = c_;
    bench_states *s = &c->s;
    mbd_inverse_dynamics(s->m, s->d, s->q + k * s->nq, s->qd + k * s->nv, s->qdd + k * s->nv,
                         NULL, 0, s->out);
}

static void run_jacobian(void *c_, int k)
{
    ctx *c = c_;
    bench_states *s = &c->s;
    if (c->frame >= 0)
        mbd_frame_jacobian(s->m, s->d, s->q + k * s->nq, c->frame, MBD_REF_LOCAL_WORLD_ALIGNED,
                           c->J);
    else
        mbd_point_jacobian(s->m, s->d, s->q + k * s->nq, c->body, c->point,
                           MBD_REF_LOCAL_WORLD_ALIGNED, c->J);
}

static void run_jacobian_local(void *c_, int k)
{
    ctx *c = c_;
    bench_states *s = &c->s;
    if (c->frame >= 0)
        mbd_frame_jacobian(s->m, s->d, s->q + k * s->nq, c->frame, MBD_REF_LOCAL, c->J);
    else
        mbd_point_jacobian(s->m, s->d, s->q + k * s->nq, c->body, c->point, MBD_REF_LOCAL, c->J);
}

static void run_jdot_qd(void *c_, int k)
{
    ctx *c = c_;
    bench_states *s = &c->s;
    if (c->frame >= 0)
        mbd_frame_jacobian_dot_qd(s->m, s->d, s->q + k * s->nq, s->qd + k * s->nv, c->frame,
                                  MBD_REF_LOCAL_WORLD_ALIGNED, s->out, NULL);
    else
        mbd_point_jacobian_dot_qd(s->m, s->d, s->q + k * s->nq, s->qd + k * s->nv, c->body,
                                  c->point, MBD_REF_LOCAL_WORLD_ALIGNED, s->out, NULL);
}

static void run_com_jacobian(void *c_, int k)
{
    ctx *c = c_;
    bench_states *s = &c->s;
    mbd_center_of_mass_jacobian(s->m, s->d, s->q + k * s->nq, NULL, c->J);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

#define ROUNDS 15
static FILE *csv;

/* the call's ns (median over the rounds) and its ratio to RNEA (median and quartiles of the
   rounds' ratios), RNEA and the call timed alternately, either first in turn */
static void compare(const char *model, const char *alg, bench_fn fn, ctx *c, double *rnea_ns)
{
    double ratio[ROUNDS], ns[ROUNDS], base[ROUNDS];
    for (int r = 0; r < ROUNDS; r++) {
        bench_result a, b;
        if (r % 2) {
            b = bench_run(fn, c, BENCH_POOL, 2.0, 3);
            a = bench_run(run_rnea, c, BENCH_POOL, 2.0, 3);
        } else {
            a = bench_run(run_rnea, c, BENCH_POOL, 2.0, 3);
            b = bench_run(fn, c, BENCH_POOL, 2.0, 3);
        }
        ratio[r] = b.median_ns / a.median_ns;
        ns[r] = b.median_ns;
        base[r] = a.median_ns;
    }
    qsort(ratio, ROUNDS, sizeof ratio[0], cmp_double);
    qsort(ns, ROUNDS, sizeof ns[0], cmp_double);
    qsort(base, ROUNDS, sizeof base[0], cmp_double);
    *rnea_ns = base[ROUNDS / 2];
    printf("%-8s %-18s %10.1f %10.1f %8.2f  (%.2f-%.2f)\n", model, alg, ns[ROUNDS / 2],
           base[ROUNDS / 2], ratio[ROUNDS / 2], ratio[ROUNDS / 4], ratio[3 * ROUNDS / 4]);
    if (csv)
        fprintf(csv, "%s,%s,%.2f,%.2f,%.4f,%.4f,%.4f\n", model, alg, ns[ROUNDS / 2],
                base[ROUNDS / 2], ratio[ROUNDS / 2], ratio[ROUNDS / 4], ratio[3 * ROUNDS / 4]);
}

/* the benchmark's models and the frame or point each times */
static mbd_model *setup_model(const char *name, ctx *c)
{
    static const double flange[3] = { 0.0, 0.0, 0.107 }, tip[3] = { 0.3, 0.0, 0.0 };
    mbd_model *m = NULL;
    memset(c, 0, sizeof *c);
    c->frame = -1;
    if (strcmp(name, "hdrive") == 0) {
        hdrive_params hp;
        hdrive_default_params(&hp);
        hdrive_build_model(&hp, &m);
        if (m)
            c->frame = mbd_model_find_frame(m, HDRIVE_FRAME_TOOL);
    } else if (strcmp(name, "arm7") == 0) {
        models_arm7(&m);
        c->body = 6;
        memcpy(c->point, flange, sizeof flange);
    } else if (strcmp(name, "chain30") == 0) {
        models_chain(30, MBD_JOINT_REVOLUTE, &m);
        c->body = 29;
        memcpy(c->point, tip, sizeof tip);
    }
    if (!m)
        return NULL;
    if (bench_states_init(&c->s, m, 6) != 0 ||
        !(c->J = calloc(6 * (size_t)mbd_model_nv(m), sizeof *c->J))) {
        free(c->J);
        bench_states_free(&c->s);
        mbd_model_free(m);
        return NULL;
    }
    return m;
}

static void teardown(ctx *c, mbd_model *m)
{
    free(c->J);
    bench_states_free(&c->s);
    mbd_model_free(m);
}

static const struct {
    const char *name, *label;
    bench_fn fn;
} calls[] = {
    { "rnea", "rnea", run_rnea },
    { "jacobian", "jacobian (LWA)", run_jacobian },
    { "jacobian_local", "jacobian (LOCAL)", run_jacobian_local },
    { "jdot_qd", "jdot_qd (LWA)", run_jdot_qd },
    { "com", "com jacobian", run_com_jacobian },
};
#define NCALLS ((int)(sizeof calls / sizeof calls[0]))

static int count(const char *model, const char *call, long n)
{
    ctx c;
    mbd_model *m = setup_model(model, &c);
    int k = 0;
    while (k < NCALLS && strcmp(calls[k].name, call) != 0)
        k++;
    if (!m || k == NCALLS || n < 1) {
        fprintf(stderr, "bench_jacobian --count: unknown model or call, or bad N\n");
        if (m)
            teardown(&c, m);
        return 2;
    }
    for (long i = 0; i < n; i++)
        calls[k].fn(&c, (int)(i % BENCH_POOL));
    teardown(&c, m);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 5 && strcmp(argv[1], "--count") == 0)
        return count(argv[2], argv[3], atol(argv[4]));
    csv = bench_csv_open("jacobian.csv");
    if (csv)
        fprintf(csv, "model,alg,ns,rnea_ns,ratio,ratio_q1,ratio_q3\n");
    printf("one frame's Jacobian and Jdot qd against RNEA (tau from q, qd, qdd), ns per call;\n"
           "ratio = call / RNEA, median and quartiles of %d alternated rounds\n"
           "%-8s %-18s %10s %10s %8s\n", ROUNDS, "model", "call", "ns", "rnea ns", "ratio");
    static const char *const models[3] = { "hdrive", "arm7", "chain30" };
    for (int i = 0; i < 3; i++) {
        ctx c;
        mbd_model *m = setup_model(models[i], &c);
        if (!m) {
            printf("%-8s could not be set up: %s\n", models[i], mbd_last_message());
            continue;
        }
        double rnea;
        for (int k = 1; k < NCALLS; k++)
            compare(models[i], calls[k].label, calls[k].fn, &c, &rnea);
        teardown(&c, m);
    }
    if (csv && bench_csv_close(csv, "jacobian.csv") != 0)
        return 1;
    return 0;
}
