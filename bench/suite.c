/* suite.c - the models every scaling benchmark runs. */
#include <stdlib.h>
#include <string.h>

#include "models/models.h"
#include "suite.h"

void bench_for_each_scaling_model(void (*fn)(const char *name, mbd_model *model))
{
    static const int sizes[] = { 10, 30, 100, 300, 1000, 3000, 10000 };
    const int n = (int)(sizeof sizes / sizeof sizes[0]);
    const int rev_prism = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC);
    const int all = rev_prism | (1 << MBD_JOINT_HELICAL) | (1 << MBD_JOINT_SPHERICAL) |
                    (1 << MBD_JOINT_FIXED);
    for (int i = 0; i < n; i++) {
        mbd_model *m = NULL;
        models_chain(sizes[i], MBD_JOINT_REVOLUTE, &m);
        fn("chain_revolute", m);
    }
    for (int i = 0; i < n; i++) {
        mbd_model *m = NULL;
        models_random_tree(sizes[i], 7u + (unsigned)i, rev_prism, 0, &m);
        fn("tree_rev_prism", m);
    }
    for (int i = 0; i < n; i++) {
        mbd_model *m = NULL;
        models_random_tree(sizes[i], 99u + (unsigned)i, all, 1, &m);
        fn("tree_all_floating", m);
    }
}

int bench_states_init(bench_states *s, const mbd_model *m, size_t nout)
{
    memset(s, 0, sizeof *s);
    s->m = m;
    s->d = mbd_data_create(m);
    s->nq = mbd_model_nq(m);
    s->nv = mbd_model_nv(m);
    size_t nq = (size_t)s->nq, nv = (size_t)(s->nv ? s->nv : 1);
    s->q = malloc(sizeof(double) * BENCH_POOL * (nq ? nq : 1));
    s->qd = malloc(sizeof(double) * BENCH_POOL * nv);
    s->qdd = malloc(sizeof(double) * BENCH_POOL * nv);
    s->tau = malloc(sizeof(double) * BENCH_POOL * nv);
    s->out = malloc(sizeof(double) * (nout > nv ? nout : nv));
    if (!s->d || !s->q || !s->qd || !s->qdd || !s->tau || !s->out)
        return -1;
    unsigned seed = 12345;
    for (int k = 0; k < BENCH_POOL; k++) {
        double *q = s->q + k * s->nq, *qd = s->qd + k * s->nv, *qdd = s->qdd + k * s->nv;
        models_random_state(m, &seed, q, qd, qdd);
        if (mbd_inverse_dynamics(m, s->d, q, qd, qdd, NULL, 0, s->tau + k * s->nv) != MBD_OK)
            return -1;
    }
    return 0;
}

void bench_states_free(bench_states *s)
{
    mbd_data_free(s->d);
    free(s->q);
    free(s->qd);
    free(s->qdd);
    free(s->tau);
    free(s->out);
    memset(s, 0, sizeof *s);
}
