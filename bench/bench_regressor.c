/* bench_regressor.c - the inertial-parameter regressor (Y alone, and Y with Y_base) against
 * one RNEA in the same run, on the H-drive, the 7-DOF arm and a 30-body revolute chain, in
 * the kernel set the environment picks (MBD_KERNELS=portable for the portable one). Medians
 * over samples of the state pool (bench/suite.h), and the fastest of short bursts taking
 * turns. Aim: Y <= 2x RNEA. */
#include <stdio.h>
#include <stdlib.h>

#include "hdrive/hdrive.h"
#include "mbd_derivatives.h"
#include "models/models.h"
#include "suite.h"
#include "timing.h"

typedef struct ctx {
    bench_states s;
    double *Y, *Yb;
} ctx;

static void run_rnea(void *p, int k)
{
    ctx *c = p;
    bench_states *s = &c->s;
    mbd_inverse_dynamics(s->m, s->d, s->q + (size_t)k * s->nq, s->qd + (size_t)k * s->nv,
                         s->qdd + (size_t)k * s->nv, NULL, 0, s->out);
}

static void run_Y(void *p, int k)
{
    ctx *c = p;
    bench_states *s = &c->s;
    mbd_regressor(s->m, s->d, s->q + (size_t)k * s->nq, s->qd + (size_t)k * s->nv,
                  s->qdd + (size_t)k * s->nv, c->Y, NULL);
}

static void run_Y_base(void *p, int k)
{
    ctx *c = p;
    bench_states *s = &c->s;
    mbd_regressor(s->m, s->d, s->q + (size_t)k * s->nq, s->qd + (size_t)k * s->nv,
                  s->qdd + (size_t)k * s->nv, c->Y, c->Yb);
}

/* The fastest of `rounds` bursts (one pass over the state pool) of each function, the
 * three taking turns, into best[3] in ns per call: on a shared machine a burst of a few
 * microseconds often runs undisturbed where a sample of milliseconds does not. */
static void fastest_bursts(ctx *c, int rounds, double best[3])
{
    void (*fn[3])(void *, int) = { run_rnea, run_Y, run_Y_base };
    best[0] = best[1] = best[2] = 1e300;
    for (int r = 0; r < rounds; r++)
        for (int f = 0; f < 3; f++) {
            const double t0 = bench_now_ns();
            for (int k = 0; k < BENCH_POOL; k++)
                fn[f](c, k);
            const double t = (bench_now_ns() - t0) / BENCH_POOL;
            best[f] = t < best[f] ? t : best[f];
        }
}

static void bench_model(const char *name, mbd_model *m, FILE *csv)
{
    ctx c;
    if (!m || bench_states_init(&c.s, m, (size_t)mbd_model_nv(m))) {
        printf("%s: could not be set up: %s\n", name, mbd_last_message());
        mbd_model_free(m);
        return;
    }
    const int nv = c.s.nv, nb = mbd_model_body_count(m);
    c.Y = calloc((size_t)nv * 10 * nb, sizeof *c.Y);
    c.Yb = calloc((size_t)6 * 10 * nb, sizeof *c.Yb);
    bench_result r[3];
    r[0] = bench_run(run_rnea, &c, BENCH_POOL, 20.0, 15);
    r[1] = bench_run(run_Y, &c, BENCH_POOL, 20.0, 15);
    r[2] = bench_run(run_Y_base, &c, BENCH_POOL, 20.0, 15);
    double best[3];
    fastest_bursts(&c, 300, best);
    printf("%-22s %4d %9.0f %10.0f %6.2fx %12.0f %6.2fx %9.2fx %9.2fx\n", name, nv,
           r[0].median_ns, r[1].median_ns, r[1].median_ns / r[0].median_ns, r[2].median_ns,
           r[2].median_ns / r[0].median_ns, best[1] / best[0], best[2] / best[0]);
    if (csv)
        fprintf(csv, "%s,%d,%.1f,%.1f,%.1f,%.1f,%.1f,%.1f\n", name, nv, r[0].median_ns,
                r[1].median_ns, r[2].median_ns, best[0], best[1], best[2]);
    free(c.Y);
    free(c.Yb);
    bench_states_free(&c.s);
    mbd_model_free(m);
}

int main(void)
{
    const char *ks = getenv("MBD_KERNELS");
    FILE *csv = bench_csv_open("regressor.csv");
    if (csv)
        fprintf(csv, "model,nv,rnea_ns,regressor_ns,regressor_base_ns,rnea_fastest_ns,"
                "regressor_fastest_ns,regressor_base_fastest_ns\n");
    printf("kernels: %s; medians in ns per call and their ratios to one RNEA in the same run;\n"
           "then the ratios of the fastest of 300 bursts of %d calls, RNEA, Y and Y with\n"
           "Y_base taking turns\n", ks ? ks : "auto", BENCH_POOL);
    printf("%-22s %4s %9s %10s %7s %12s %7s %10s %10s\n", "model", "nv", "RNEA", "Y", "ratio",
           "Y and Y_base", "ratio", "Y bursts", "Y, Y_base");
    hdrive_params p;
    hdrive_default_params(&p);
    mbd_model *m = NULL;
    hdrive_build_model(&p, &m);
    bench_model("H-drive", m, csv);
    m = NULL;
    models_arm7(&m);
    bench_model("7-DOF arm", m, csv);
    m = NULL;
    models_chain(30, MBD_JOINT_REVOLUTE, &m);
    bench_model("30-body revolute chain", m, csv);
    return csv && bench_csv_close(csv, "regressor.csv") ? 1 : 0;
}
