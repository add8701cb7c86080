/* suite.h - the models every scaling benchmark runs, in one place so that the tables of
 * bench_core, bench_fd and the plots compare the same trees. */
#ifndef BENCH_SUITE_H
#define BENCH_SUITE_H

#include "mbd.h"

/* Calls fn(name, model) for revolute chains, revolute/prismatic random trees and random
 * trees of every joint type on a floating base, each of 10 to 10,000 bodies. fn owns the
 * model (NULL if it could not be built; mbd_last_message says why). */
void bench_for_each_scaling_model(void (*fn)(const char *name, mbd_model *model));

/* The random states the benchmarks time on, with a workspace: BENCH_POOL states of q, qd,
 * qdd (models_random_state, fixed seed), tau = RNEA's at each (which also proves every state
 * valid before anything is timed), and nout doubles of output. */
#define BENCH_POOL 64
typedef struct bench_states {
    const mbd_model *m;
    mbd_data *d;
    int nq, nv;
    double *q, *qd, *qdd, *tau;   /* state k at k * nq or k * nv */
    double *out;
} bench_states;

/* 0, or -1 (out of memory, or a state RNEA rejects: mbd_last_message says why) */
int bench_states_init(bench_states *s, const mbd_model *m, size_t nout);
void bench_states_free(bench_states *s);

#endif
