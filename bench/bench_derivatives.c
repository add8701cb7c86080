/* bench_derivatives.c - the analytic derivatives of inverse dynamics (dtau/dq and dtau/dqd
 * in one call), central differences of RNEA (2 nv calls for the two matrices' columns:
 * nv along q, nv along qd, each a pair) and the regressor, against one RNEA, in the same
 * run, on the H-drive, the 7-DOF arm and a 30-body revolute chain. Medians over samples of
 * the state pool (bench/suite.h). Aims: derivatives <= 3x RNEA, regressor <= 2x RNEA. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hdrive/hdrive.h"
#include "mbd_derivatives.h"
#include "models/models.h"
#include "suite.h"
#include "timing.h"

typedef struct ctx {
    bench_states s;
    double *A, *B, *Y, *tp, *tm, *x;
} ctx;

static void run_rnea(void *p, int k)
{
    ctx *c = p;
    bench_states *s = &c->s;
    mbd_inverse_dynamics(s->m, s->d, s->q + (size_t)k * s->nq, s->qd + (size_t)k * s->nv,
                         s->qdd + (size_t)k * s->nv, NULL, 0, s->out);
}

static void run_derivatives(void *p, int k)
{
    ctx *c = p;
    bench_states *s = &c->s;
    mbd_inverse_dynamics_derivatives(s->m, s->d, s->q + (size_t)k * s->nq,
                                     s->qd + (size_t)k * s->nv, s->qdd + (size_t)k * s->nv,
                                     NULL, 0, c->A, c->B);
}

/* central differences, step h, of both matrices (the models have nq = nv) */
static void run_fd(void *p, int k)
{
    ctx *c = p;
    bench_states *s = &c->s;
    const int nv = s->nv;
    const double h = 1e-6, *q = s->q + (size_t)k * s->nq, *qd = s->qd + (size_t)k * nv;
    const double *qdd = s->qdd + (size_t)k * nv;
    for (int which = 0; which < 2; which++) {
        double *M = which ? c->B : c->A;
        memcpy(c->x, which ? qd : q, (size_t)nv * sizeof *c->x);
        for (int j = 0; j < nv; j++) {
            double x0 = c->x[j];
            c->x[j] = x0 + h;
            mbd_inverse_dynamics(s->m, s->d, which ? q : c->x, which ? c->x : qd, qdd, NULL, 0,
                                 c->tp);
            c->x[j] = x0 - h;
            mbd_inverse_dynamics(s->m, s->d, which ? q : c->x, which ? c->x : qd, qdd, NULL, 0,
                                 c->tm);
            c->x[j] = x0;
            for (int r = 0; r < nv; r++)
                M[(size_t)r * nv + j] = (c->tp[r] - c->tm[r]) / (2.0 * h);
        }
    }
}

static void run_regressor(void *p, int k)
{
    ctx *c = p;
    bench_states *s = &c->s;
    mbd_regressor(s->m, s->d, s->q + (size_t)k * s->nq, s->qd + (size_t)k * s->nv,
                  s->qdd + (size_t)k * s->nv, c->Y, NULL);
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
    c.A = calloc((size_t)nv * nv, sizeof *c.A);
    c.B = calloc((size_t)nv * nv, sizeof *c.B);
    c.Y = calloc((size_t)nv * 10 * nb, sizeof *c.Y);
    c.tp = calloc((size_t)nv, sizeof *c.tp);
    c.tm = calloc((size_t)nv, sizeof *c.tm);
    c.x = calloc((size_t)nv, sizeof *c.x);
    bench_result r[4];
    r[0] = bench_run(run_rnea, &c, BENCH_POOL, 20.0, 15);
    r[1] = bench_run(run_derivatives, &c, BENCH_POOL, 20.0, 15);
    r[2] = bench_run(run_fd, &c, BENCH_POOL, 20.0, 15);
    r[3] = bench_run(run_regressor, &c, BENCH_POOL, 20.0, 15);
    printf("%-22s %4d %9.0f %12.0f %6.2fx %12.0f %7.1fx %10.0f %6.2fx\n", name, nv,
           r[0].median_ns, r[1].median_ns, r[1].median_ns / r[0].median_ns, r[2].median_ns,
           r[2].median_ns / r[0].median_ns, r[3].median_ns, r[3].median_ns / r[0].median_ns);
    if (csv)
        fprintf(csv, "%s,%d,%.1f,%.1f,%.1f,%.1f\n", name, nv, r[0].median_ns, r[1].median_ns,
                r[2].median_ns, r[3].median_ns);
    free(c.A); free(c.B); free(c.Y); free(c.tp); free(c.tm); free(c.x);
    bench_states_free(&c.s);
    mbd_model_free(m);
}

int main(void)
{
    FILE *csv = bench_csv_open("derivatives.csv");
    if (csv)
        fprintf(csv, "model,nv,rnea_ns,derivatives_ns,fd_ns,regressor_ns\n");
    printf("medians in ns per call; ratios to one RNEA in the same run\n");
    printf("%-22s %4s %9s %12s %7s %12s %8s %10s %7s\n", "model", "nv", "RNEA",
           "dtau/dq+dqd", "ratio", "FD of RNEA", "ratio", "regressor", "ratio");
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
    return csv && bench_csv_close(csv, "derivatives.csv") ? 1 : 0;
}
