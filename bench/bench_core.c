/* bench_core.c - ns per call and per body of RNEA, CRBA and the bias forces on the
 * H-drive, a 7-DOF arm, chains and random trees of 10 to 10,000 bodies; and the
 * recursive H-drive against the paper's closed form, in the same run.
 *
 * bench_core --serve MODEL ALG times one algorithm on one model on request, for
 * bench/ab.py, which compares two builds of the library in alternating rounds: MODEL is
 * hdrive, arm7, chainN, treeN (revolute/prismatic) or floatN (every joint type, floating
 * base; the trees of the tables below for their sizes), ALG rnea, bias, crba or aba; each line "N" on stdin times N calls and answers with
 * the ns per call. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "suite.h"
#include "timing.h"
#include "hdrive/hdrive.h"
#include "models/models.h"

typedef bench_states ctx;
static hdrive_params hdrive_hp;   /* the closed form's parameters, for run_closed_form */

static void run_rnea(void *c_, int k)
{
    ctx *c = c_;
    mbd_inverse_dynamics(c->m, c->d, c->q + k * c->nq, c->qd + k * c->nv, c->qdd + k * c->nv,
                         NULL, 0, c->out);
}

static void run_bias(void *c_, int k)
{
    ctx *c = c_;
    mbd_bias_forces(c->m, c->d, c->q + k * c->nq, c->qd + k * c->nv, c->out);
}

static void run_crba(void *c_, int k)
{
    ctx *c = c_;
    mbd_mass_matrix(c->m, c->d, c->q + k * c->nq, c->out);
}

static void run_aba(void *c_, int k)
{
    ctx *c = c_;
    mbd_forward_dynamics(c->m, c->d, c->q + k * c->nq, c->qd + k * c->nv, c->tau + k * c->nv,
                         NULL, 0, c->out);
}

static void run_closed_form(void *c_, int k)
{
    ctx *c = c_;
    hdrive_closed_form_lambda(&hdrive_hp, c->q + k * c->nq, c->qd + k * c->nv,
                              c->qdd + k * c->nv, c->out);
}

/* the shared pool, with room for M when the matrix is timed */
static int ctx_init(ctx *c, const mbd_model *m, int with_matrix)
{
    size_t nv = (size_t)mbd_model_nv(m);
    return bench_states_init(c, m, with_matrix ? nv * nv : nv);
}

static FILE *csv;

static double report(const char *model, int nbody, const char *alg, bench_fn fn, ctx *c)
{
    double target = nbody > 3000 ? 20.0 : 5.0;
    bench_result r = bench_run(fn, c, BENCH_POOL, target, 15);
    printf("%-22s %6d %-12s %12.1f %10.2f %12.1f %12.1f\n", model, nbody, alg, r.median_ns,
           r.median_ns / nbody, r.min_ns, r.max_ns);
    if (csv)
        fprintf(csv, "%s,%d,%s,%.2f,%.3f,%.2f,%.2f\n", model, nbody, alg, r.median_ns,
                r.median_ns / nbody, r.min_ns, r.max_ns);
    return r.median_ns;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* closed form / recursive from interleaved rounds: this VM's clock wanders within a run, and
   two medians taken one after the other can fall on either side of a change of phase */
#define RATIO_ROUNDS 31
static void closed_form_ratio(ctx *c)
{
    double ratio[RATIO_ROUNDS];
    for (int r = 0; r < RATIO_ROUNDS; r++) {
        bench_result rec, cf;
        if (r % 2) {   /* either one first, in turn */
            cf = bench_run(run_closed_form, c, BENCH_POOL, 2.0, 3);
            rec = bench_run(run_rnea, c, BENCH_POOL, 2.0, 3);
        } else {
            rec = bench_run(run_rnea, c, BENCH_POOL, 2.0, 3);
            cf = bench_run(run_closed_form, c, BENCH_POOL, 2.0, 3);
        }
        ratio[r] = cf.median_ns / rec.median_ns;
    }
    qsort(ratio, RATIO_ROUNDS, sizeof ratio[0], cmp_double);
    printf("hdrive: closed form / recursive = %.2f (quartiles %.2f-%.2f over %d interleaved "
           "rounds; aim >= 3)\n", ratio[RATIO_ROUNDS / 2], ratio[RATIO_ROUNDS / 4],
           ratio[3 * RATIO_ROUNDS / 4], RATIO_ROUNDS);
    if (csv)
        fprintf(csv, "hdrive,3,closed_form_over_rnea,%.4f,,%.4f,%.4f\n", ratio[RATIO_ROUNDS / 2],
                ratio[RATIO_ROUNDS / 4], ratio[3 * RATIO_ROUNDS / 4]);
}

static void bench_model(const char *name, mbd_model *m)
{
    if (!m) {
        printf("%-22s could not be built: %s\n", name, mbd_last_message());
        return;
    }
    int n = mbd_model_body_count(m);
    ctx c;
    /* the n^2 mass matrix of 10,000 bodies would be 800 MB: CRBA up to 1000 bodies */
    int with_matrix = n <= 1000;
    if (ctx_init(&c, m, with_matrix) == 0) {
        report(name, n, "rnea", run_rnea, &c);
        report(name, n, "bias", run_bias, &c);
        if (with_matrix)
            report(name, n, "crba", run_crba, &c);
    }
    bench_states_free(&c);
    mbd_model_free(m);
}

/* the model a --serve name stands for (NULL if none), with the families of bench/suite.c */
static mbd_model *serve_model(const char *name)
{
    const int rev_prism = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC);
    const int all = rev_prism | (1 << MBD_JOINT_HELICAL) | (1 << MBD_JOINT_SPHERICAL) |
                    (1 << MBD_JOINT_FIXED);
    static const int sizes[] = { 10, 30, 100, 300, 1000, 3000, 10000 };
    mbd_model *m = NULL;
    int n = 0;
    unsigned i = 0;   /* the suite's seeds: 7 + i, 99 + i for its i-th size */
    if (sscanf(name, "%*[a-z]%d", &n) == 1)
        while (i < sizeof sizes / sizeof sizes[0] && sizes[i] != n)
            i++;
    if (i == sizeof sizes / sizeof sizes[0])
        i = 0;
    if (strcmp(name, "hdrive") == 0) {
        hdrive_params hp;
        hdrive_default_params(&hp);
        hdrive_build_model(&hp, &m);
    } else if (strcmp(name, "arm7") == 0) {
        models_arm7(&m);
    } else if (sscanf(name, "chain%d", &n) == 1 && n > 0) {
        models_chain(n, MBD_JOINT_REVOLUTE, &m);
    } else if (sscanf(name, "tree%d", &n) == 1 && n > 0) {
        models_random_tree(n, 7u + i, rev_prism, 0, &m);
    } else if (sscanf(name, "float%d", &n) == 1 && n > 0) {
        models_random_tree(n, 99u + i, all, 1, &m);
    }
    return m;
}

static int serve(const char *model, const char *alg)
{
    static const struct { const char *name; bench_fn fn; } algs[] = {
        { "rnea", run_rnea }, { "bias", run_bias }, { "crba", run_crba }, { "aba", run_aba },
    };
    bench_fn fn = NULL;
    for (size_t i = 0; i < sizeof algs / sizeof algs[0]; i++)
        if (strcmp(alg, algs[i].name) == 0)
            fn = algs[i].fn;
    mbd_model *m = serve_model(model);
    ctx c;
    int rc = !fn || !m ? 2 : ctx_init(&c, m, fn == run_crba) != 0 ? 1 : 0;
    if (rc) {
        fprintf(stderr, "bench_core --serve: %s\n", !fn ? "unknown algorithm (rnea, bias, crba, aba)"
                : !m ? "unknown model (hdrive, arm7, chainN, treeN, floatN)"
                : mbd_last_message());
        if (rc == 1)
            bench_states_free(&c);
        mbd_model_free(m);
        return 2;
    }
    char line[64];
    while (fgets(line, sizeof line, stdin)) {
        long calls = atol(line);
        if (calls <= 0)
            break;
        for (long i = 0; i < calls / 10 + 1; i++)   /* warm the caches again */
            fn(&c, (int)(i % BENCH_POOL));
        double t0 = bench_now_ns();
        for (long i = 0; i < calls; i++)
            fn(&c, (int)(i % BENCH_POOL));
        printf("%.3f\n", (bench_now_ns() - t0) / (double)calls);
        fflush(stdout);
    }
    bench_states_free(&c);
    mbd_model_free(m);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 4 && strcmp(argv[1], "--serve") == 0)
        return serve(argv[2], argv[3]);

    csv = bench_csv_open("core.csv");
    if (csv)
        fprintf(csv, "model,bodies,algorithm,median_ns,ns_per_body,min_ns,max_ns\n");
    printf("%-22s %6s %-12s %12s %10s %12s %12s\n", "model", "bodies", "algorithm", "median ns",
           "ns/body", "min ns", "max ns");

    /* the H-drive, recursive against the closed form in the same run */
    hdrive_params hp;
    hdrive_default_params(&hp);
    mbd_model *hm = NULL;
    if (hdrive_build_model(&hp, &hm) >= 0 && hm) {
        ctx c;
        if (ctx_init(&c, hm, 1) == 0) {
            hdrive_hp = hp;
            report("hdrive", 3, "rnea", run_rnea, &c);
            report("hdrive", 3, "closed_form", run_closed_form, &c);
            report("hdrive", 3, "bias", run_bias, &c);
            report("hdrive", 3, "crba", run_crba, &c);
            closed_form_ratio(&c);
        }
        bench_states_free(&c);
        mbd_model_free(hm);
    }

    mbd_model *m = NULL;
    models_arm7(&m);
    bench_model("arm7", m);

    bench_for_each_scaling_model(bench_model);
    if (csv && bench_csv_close(csv, "core.csv") == 0)
        printf("results written to core.csv in the bench build folder\n");
    return 0;
}
