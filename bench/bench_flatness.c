/* bench_flatness.c - is the cost per body of RNEA (and of ABA) flat from 10 to 10,000
 * bodies? On this VM the clock wanders by 30 % or more within a minute, so the sizes are not
 * timed one after the other: every round times every size of a family back to back, each
 * size's ns/body is divided by the 10-body figure of the same round, and the table gives the
 * median over the rounds of both. Same models and random-state pool as bench_core
 * (bench/suite.c). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "models/models.h"
#include "suite.h"
#include "timing.h"

#define ROUNDS 9
#define MAX_MODELS 32
#define NALG 2   /* RNEA, then ABA */

typedef struct entry {
    const char *family;
    int nbody;
    mbd_model *model;
    bench_states s;   /* its workspace and random states */
    double ns_per_body[NALG][ROUNDS], ratio[NALG][ROUNDS];
} entry;

static entry models[MAX_MODELS];
static int nmodels;

static void collect(const char *family, mbd_model *m)
{
    if (!m || nmodels == MAX_MODELS) {
        printf("%s: could not be built: %s\n", family, m ? "too many models" : mbd_last_message());
        mbd_model_free(m);
        return;
    }
    entry *e = &models[nmodels];
    e->family = family;
    e->model = m;
    e->nbody = mbd_model_body_count(m);
    if (bench_states_init(&e->s, m, 0) != 0) {
        printf("%s, %d bodies: set-up failed: %s\n", family, e->nbody, mbd_last_message());
        exit(1);
    }
    nmodels++;
}

static void run_rnea(void *c_, int k)
{
    bench_states *c = c_;
    mbd_inverse_dynamics(c->m, c->d, c->q + k * c->nq, c->qd + k * c->nv, c->qdd + k * c->nv,
                         NULL, 0, c->out);
}

static void run_aba(void *c_, int k)
{
    bench_states *c = c_;
    mbd_forward_dynamics(c->m, c->d, c->q + k * c->nq, c->qd + k * c->nv, c->tau + k * c->nv,
                         NULL, 0, c->out);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(const double *x, int n)
{
    double s[ROUNDS];
    memcpy(s, x, sizeof(double) * (size_t)n);
    qsort(s, (size_t)n, sizeof s[0], cmp_double);
    return s[n / 2];
}

int main(void)
{
    static const char *const alg_name[NALG] = { "rnea", "aba" };
    static const bench_fn alg_fn[NALG] = { run_rnea, run_aba };
    bench_for_each_scaling_model(collect);
    FILE *csv = bench_csv_open("flatness.csv");
    if (csv)
        fprintf(csv, "model,bodies,algorithm,ns_per_body_median,ratio_to_smallest_median\n");
    double worst_rnea = 0.0;
    for (int a = 0; a < NALG; a++) {
        double t0 = bench_now_ns();
        for (int r = 0; r < ROUNDS; r++) {
            int first = 0;   /* the smallest model of the family being timed */
            for (int i = 0; i < nmodels; i++) {
                entry *e = &models[i];
                if (strcmp(e->family, models[first].family) != 0)
                    first = i;
                bench_result b = bench_run(alg_fn[a], &e->s, BENCH_POOL,
                                           e->nbody > 3000 ? 8.0 : 2.0, 3);
                e->ns_per_body[a][r] = b.median_ns / e->nbody;
                e->ratio[a][r] = e->ns_per_body[a][r] / models[first].ns_per_body[a][r];
            }
        }
        printf("%s ns per body, medians over %d interleaved rounds (%.1f s); ratio = ns/body over "
               "the smallest model's in the same round\n", a ? "ABA" : "RNEA", ROUNDS,
               (bench_now_ns() - t0) * 1e-9);
        printf("%-20s %7s %12s %9s\n", "model", "bodies", "ns/body", "ratio");
        double worst = 0.0;
        const char *worst_family = "";
        int worst_n = 0;
        for (int i = 0; i < nmodels; i++) {
            entry *e = &models[i];
            double nb = median(e->ns_per_body[a], ROUNDS), ratio = median(e->ratio[a], ROUNDS);
            printf("%-20s %7d %12.2f %9.3f\n", e->family, e->nbody, nb, ratio);
            if (csv)
                fprintf(csv, "%s,%d,%s,%.3f,%.4f\n", e->family, e->nbody, alg_name[a], nb, ratio);
            if (ratio > worst) {
                worst = ratio;
                worst_family = e->family;
                worst_n = e->nbody;
            }
        }
        printf("largest growth: %s, %d bodies, %+.0f %% over the smallest%s\n\n", worst_family,
               worst_n, 100.0 * (worst - 1.0), a ? "" : " (aim: within 25 %)");
        if (a == 0)
            worst_rnea = worst;
    }
    printf("RNEA's largest growth: %+.0f %% (aim: within 25 %%)\n", 100.0 * (worst_rnea - 1.0));
    if (csv && bench_csv_close(csv, "flatness.csv") == 0)
        printf("results written to flatness.csv in the bench build folder\n");
    for (int i = 0; i < nmodels; i++) {
        bench_states_free(&models[i].s);
        mbd_model_free(models[i].model);
    }
    return 0;
}
