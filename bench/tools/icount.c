/* icount.c - `icount MODEL ALG N`: ALG (id, fd, fdcrba, M, dd for dtau/dq and dtau/dqd, or Y
 * for the regressor) N times on MODEL (hdrive,
 * arm7, chainN, floatN), cycling through 64 random states, inside counted_loop, the one
 * function bench/instructions.sh has callgrind count. Model building and warm-up are not
 * counted. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hdrive/hdrive.h"
#include "mbd.h"
#include "mbd_derivatives.h"
#include "models/models.h"

#define POOL 64

static const mbd_model *model;
static mbd_data *data;
static int nq, nv;
static double *q, *qd, *qdd, *tau, *out, *out2;

typedef void (*alg_fn)(int k);

static void run_id(int k)
{
    mbd_inverse_dynamics(model, data, q + k * nq, qd + k * nv, qdd + k * nv, NULL, 0, out);
}
static void run_fd(int k)
{
    mbd_forward_dynamics(model, data, q + k * nq, qd + k * nv, tau + k * nv, NULL, 0, out);
}
static void run_fdcrba(int k)
{
    mbd_forward_dynamics_crba(model, data, q + k * nq, qd + k * nv, tau + k * nv, NULL, 0, out);
}
static void run_M(int k)
{
    mbd_mass_matrix(model, data, q + k * nq, out);
}
static void run_dd(int k)
{
    mbd_inverse_dynamics_derivatives(model, data, q + k * nq, qd + k * nv, qdd + k * nv, NULL,
                                     0, out, out2);
}
static void run_Y(int k)
{
    mbd_regressor(model, data, q + k * nq, qd + k * nv, qdd + k * nv, out2, NULL);
}

/* extern and never inlined, so that callgrind finds it by name */
void counted_loop(alg_fn f, long n);
__attribute__((noinline)) void counted_loop(alg_fn f, long n)
{
    for (long i = 0, k = 0; i < n; i++, k = k + 1 == POOL ? 0 : k + 1)
        f((int)k);
}

static mbd_model *build(const char *name)
{
    mbd_model *m = NULL;
    if (strcmp(name, "hdrive") == 0) {
        hdrive_params p;
        hdrive_default_params(&p);
        hdrive_build_model(&p, &m);
    } else if (strcmp(name, "arm7") == 0) {
        models_arm7(&m);
    } else if (strncmp(name, "chain", 5) == 0) {
        models_chain(atoi(name + 5), MBD_JOINT_REVOLUTE, &m);
    } else if (strncmp(name, "float", 5) == 0) {
        models_random_tree(atoi(name + 5), 7, 0x1e, 1, &m);
    }
    return m;
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: icount MODEL ALG N\n");
        return 2;
    }
    mbd_model *m = build(argv[1]);
    if (!m) {
        fprintf(stderr, "icount: no model '%s' (%s)\n", argv[1], mbd_last_message());
        return 1;
    }
    model = m;
    data = mbd_data_create(m);
    nq = mbd_model_nq(m);
    nv = mbd_model_nv(m);
    q = malloc(sizeof(double) * (size_t)(nq * POOL));
    qd = malloc(sizeof(double) * (size_t)(nv * POOL));
    qdd = malloc(sizeof(double) * (size_t)(nv * POOL));
    tau = malloc(sizeof(double) * (size_t)(nv * POOL));
    out = malloc(sizeof(double) * (size_t)(nv * nv + 1));
    int nb = mbd_model_body_count(m);
    out2 = malloc(sizeof(double) * (size_t)(nv * (nv > 10 * nb ? nv : 10 * nb) + 1));
    if (!data || !q || !qd || !qdd || !tau || !out || !out2) {
        fprintf(stderr, "icount: out of memory\n");
        return 1;
    }
    unsigned seed = 1;
    for (int k = 0; k < POOL; k++) {
        models_random_state(m, &seed, q + k * nq, qd + k * nv, qdd + k * nv);
        mbd_inverse_dynamics(m, data, q + k * nq, qd + k * nv, qdd + k * nv, NULL, 0,
                             tau + k * nv);
    }
    const char *a = argv[2];
    alg_fn f = strcmp(a, "id") == 0 ? run_id : strcmp(a, "fd") == 0 ? run_fd
             : strcmp(a, "fdcrba") == 0 ? run_fdcrba : strcmp(a, "M") == 0 ? run_M
             : strcmp(a, "dd") == 0 ? run_dd : strcmp(a, "Y") == 0 ? run_Y : NULL;
    if (!f) {
        fprintf(stderr, "icount: unknown algorithm '%s'\n", a);
        return 2;
    }
    for (int k = 0; k < 4 * POOL; k++)   /* warm-up, outside counted_loop */
        f(k % POOL);
    counted_loop(f, atol(argv[3]));
    free(q); free(qd); free(qdd); free(tau); free(out); free(out2);
    mbd_data_free(data);
    mbd_model_free(m);
    return 0;
}
