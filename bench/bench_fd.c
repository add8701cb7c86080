/* bench_fd.c - forward dynamics: ns per call and per body of the articulated-body
 * algorithm (mbd_forward_dynamics) and of CRBA + tree-sparse L^T D L
 * (mbd_forward_dynamics_crba), with RNEA timed in the same run on the same states, on the
 * models of bench_core.c: the H-drive, the 7-DOF arm, chains and random trees of 10 to
 * 10,000 bodies (the CRBA path up to 1000 bodies). Aim: ABA's cost per body within 3x of
 * RNEA's and flat from 10 to 10,000 bodies. CSV: build/bench/fd.csv. */
#include <stdio.h>
#include <stdlib.h>

#include "suite.h"
#include "timing.h"
#include "hdrive/hdrive.h"
#include "models/models.h"

typedef bench_states ctx;

static void run_rnea(void *c_, int k)
{
    ctx *c = c_;
    mbd_inverse_dynamics(c->m, c->d, c->q + k * c->nq, c->qd + k * c->nv, c->qdd + k * c->nv,
                         NULL, 0, c->out);
}

static void run_aba(void *c_, int k)
{
    ctx *c = c_;
    mbd_forward_dynamics(c->m, c->d, c->q + k * c->nq, c->qd + k * c->nv, c->tau + k * c->nv,
                         NULL, 0, c->out);
}

static void run_crba(void *c_, int k)
{
    ctx *c = c_;
    mbd_forward_dynamics_crba(c->m, c->d, c->q + k * c->nq, c->qd + k * c->nv,
                              c->tau + k * c->nv, NULL, 0, c->out);
}

/* the shared pool (tau from RNEA, so the forces have the size RNEA gives), and every state
 * regular for ABA, or the timings would be of the error path */
static int ctx_init(ctx *c, const mbd_model *m)
{
    if (bench_states_init(c, m, 0) != 0)
        return -1;
    for (int k = 0; k < BENCH_POOL; k++)
        if (mbd_forward_dynamics(m, c->d, c->q + k * c->nq, c->qd + k * c->nv,
                                 c->tau + k * c->nv, NULL, 0, c->out) != MBD_OK)
            return -1;
    return 0;
}

static FILE *csv;

static double report(const char *model, int nbody, const char *alg, bench_fn fn, ctx *c,
                     double rnea_ns)
{
    double target = nbody > 3000 ? 20.0 : 5.0;
    bench_result r = bench_run(fn, c, BENCH_POOL, target, 15);
    double ratio = rnea_ns > 0.0 ? r.median_ns / rnea_ns : 1.0;
    printf("%-20s %6d %-6s %12.1f %10.2f %10.2f %12.1f %12.1f\n", model, nbody, alg,
           r.median_ns, r.median_ns / nbody, ratio, r.min_ns, r.max_ns);
    if (csv)
        fprintf(csv, "%s,%d,%s,%.2f,%.3f,%.3f,%.2f,%.2f\n", model, nbody, alg, r.median_ns,
                r.median_ns / nbody, ratio, r.min_ns, r.max_ns);
    return r.median_ns;
}

static void bench_model(const char *name, mbd_model *m)
{
    if (!m) {
        printf("%-20s could not be built: %s\n", name, mbd_last_message());
        return;
    }
    int n = mbd_model_body_count(m);
    ctx c;
    if (ctx_init(&c, m) == 0) {
        double rnea = report(name, n, "rnea", run_rnea, &c, 0.0);
        report(name, n, "aba", run_aba, &c, rnea);
        /* the CRBA path builds the nv^2-sized problem: up to 1000 bodies, as bench_core */
        if (n <= 1000)
            report(name, n, "crba", run_crba, &c, rnea);
    } else {
        printf("%-20s %6d set-up failed: %s\n", name, n, mbd_last_message());
    }
    bench_states_free(&c);
    mbd_model_free(m);
}

int main(void)
{
    csv = bench_csv_open("fd.csv");
    if (csv)
        fprintf(csv, "model,bodies,algorithm,median_ns,ns_per_body,ratio_to_rnea,min_ns,max_ns\n");
    printf("%-20s %6s %-6s %12s %10s %10s %12s %12s\n", "model", "bodies", "alg", "median ns",
           "ns/body", "/ rnea", "min ns", "max ns");

    hdrive_params hp;
    hdrive_default_params(&hp);
    mbd_model *m = NULL;
    if (hdrive_build_model(&hp, &m) >= 0)
        bench_model("hdrive", m);
    m = NULL;
    models_arm7(&m);
    bench_model("arm7", m);

    bench_for_each_scaling_model(bench_model);
    if (csv && bench_csv_close(csv, "fd.csv") == 0)
        printf("results written to fd.csv in the bench build folder\n");
    return 0;
}
