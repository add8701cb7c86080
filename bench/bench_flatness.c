/* bench_flatness.c - is RNEA's cost per body flat from 10 to 10,000 bodies? On this VM the
 * clock wanders by 30 % or more within a minute, so the sizes are not timed one after the
 * other: every round times every size of a family back to back, each size's ns/body is
 * divided by the 10-body figure of the same round, and the table gives the median over the
 * rounds of both. Same models and random-state pool as bench_core (bench/suite.c). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "models/models.h"
#include "suite.h"
#include "timing.h"

#define POOL 64
#define ROUNDS 9
#define MAX_MODELS 32

typedef struct entry {
    const char *family;
    mbd_model *m;
    mbd_data *d;
    int nbody, nq, nv;
    double *q, *qd, *qdd, *tau;
    double ns_per_body[ROUNDS], ratio[ROUNDS];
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
    memset(e, 0, sizeof *e);
    e->family = family;
    e->m = m;
    e->d = mbd_data_create(m);
    e->nbody = mbd_model_body_count(m);
    e->nq = mbd_model_nq(m);
    e->nv = mbd_model_nv(m);
    e->q = malloc(sizeof(double) * POOL * (size_t)e->nq);
    e->qd = malloc(sizeof(double) * POOL * (size_t)e->nv);
    e->qdd = malloc(sizeof(double) * POOL * (size_t)e->nv);
    e->tau = malloc(sizeof(double) * (size_t)e->nv);
    if (!e->d || !e->q || !e->qd || !e->qdd || !e->tau) {
        printf("%s, %d bodies: out of memory\n", family, e->nbody);
        mbd_data_free(e->d);
        mbd_model_free(m);
        free(e->q);
        free(e->qd);
        free(e->qdd);
        free(e->tau);
        return;
    }
    unsigned seed = 12345;
    for (int k = 0; k < POOL; k++)
        models_random_state(m, &seed, e->q + k * e->nq, e->qd + k * e->nv, e->qdd + k * e->nv);
    for (int k = 0; k < POOL; k++)   /* every state must work before any is timed */
        if (mbd_inverse_dynamics(m, e->d, e->q + k * e->nq, e->qd + k * e->nv,
                                 e->qdd + k * e->nv, NULL, 0, e->tau) != MBD_OK) {
            printf("%s, %d bodies: state %d fails: %s\n", family, e->nbody, k,
                   mbd_last_message());
            exit(1);
        }
    nmodels++;
}

static void run_rnea(void *c_, int k)
{
    entry *e = c_;
    mbd_inverse_dynamics(e->m, e->d, e->q + k * e->nq, e->qd + k * e->nv, e->qdd + k * e->nv,
                         NULL, 0, e->tau);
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
    bench_for_each_scaling_model(collect);
    double t0 = bench_now_ns();
    for (int r = 0; r < ROUNDS; r++) {
        int first = 0;   /* the smallest model of the family being timed */
        for (int i = 0; i < nmodels; i++) {
            entry *e = &models[i];
            if (strcmp(e->family, models[first].family) != 0)
                first = i;
            bench_result b = bench_run(run_rnea, e, POOL, e->nbody > 3000 ? 8.0 : 2.0, 3);
            e->ns_per_body[r] = b.median_ns / e->nbody;
            e->ratio[r] = e->ns_per_body[r] / models[first].ns_per_body[r];
        }
    }

    FILE *csv = bench_csv_open("flatness.csv");
    if (csv)
        fprintf(csv, "model,bodies,ns_per_body_median,ratio_to_smallest_median\n");
    printf("RNEA ns per body, medians over %d interleaved rounds (%.1f s); ratio = ns/body over "
           "the smallest model's in the same round\n", ROUNDS, (bench_now_ns() - t0) * 1e-9);
    printf("%-20s %7s %12s %9s\n", "model", "bodies", "ns/body", "ratio");
    double worst = 0.0;
    const char *worst_family = "";
    int worst_n = 0;
    for (int i = 0; i < nmodels; i++) {
        entry *e = &models[i];
        double nb = median(e->ns_per_body, ROUNDS), ratio = median(e->ratio, ROUNDS);
        printf("%-20s %7d %12.2f %9.3f\n", e->family, e->nbody, nb, ratio);
        if (csv)
            fprintf(csv, "%s,%d,%.3f,%.4f\n", e->family, e->nbody, nb, ratio);
        if (ratio > worst) {
            worst = ratio;
            worst_family = e->family;
            worst_n = e->nbody;
        }
    }
    printf("largest growth: %s, %d bodies, %+.0f %% over the smallest (aim: within 25 %%)\n",
           worst_family, worst_n, 100.0 * (worst - 1.0));
    if (csv && bench_csv_close(csv, "flatness.csv") == 0)
        printf("results written to flatness.csv in the bench build folder\n");
    for (int i = 0; i < nmodels; i++) {
        mbd_data_free(models[i].d);
        mbd_model_free(models[i].m);
        free(models[i].q);
        free(models[i].qd);
        free(models[i].qdd);
        free(models[i].tau);
    }
    return 0;
}
