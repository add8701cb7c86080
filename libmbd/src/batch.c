/* batch.c - the algorithms over n states at once, split across threads (see mbd.h).
 *
 * Each thread has one workspace and calls the one-call function on every state it takes:
 * the results are those of the one-call functions by construction. The states go in
 * blocks handed out in order from a shared counter, so a thread that gets less of a CPU
 * (other work on the machine) takes fewer blocks instead of holding up the rest. Each
 * thread takes increasing blocks, so its first failure is its smallest; the call's is the
 * smallest of the threads'. The calling thread is one of the threads; the others are
 * started for the call, or are the workers of the batch's pool (pool.c). */
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>

#include "internal.h"
#include "pool.h"

/* which algorithm a batch runs, and its arrays */
typedef enum batch_op { OP_ID, OP_BIAS, OP_MASS, OP_FD, OP_WRENCH } batch_op;

typedef struct batch_call {
    const mbd_model *model;
    batch_op op;
    const double *q, *qd, *in;        /* in: qdd (ID, wrench) or tau (FD) */
    const mbd_load *loads;
    int nloads;
    const mbd_wrench_frame *frame;
    double *out, *wrench;             /* out: tau, h, M or qdd */
    int nq, nv;
} batch_call;

/* the blocks of states still to be taken */
typedef struct batch_queue {
    atomic_int next;                  /* the first state not yet taken */
    int n, block;
} batch_queue;

/* one thread's share */
typedef struct batch_part {
    const batch_call *call;
    batch_queue *queue;
    mbd_data *data;
    double *tau;                      /* nv scratch joint forces when the caller keeps none */
    int failed, status;               /* first failed state the thread met, -1 if none */
    char message[512];
} batch_part;

static int wrench_of_state(const mbd_model *m, mbd_data *d, const mbd_wrench_frame *f,
                           double w[6])
{
    if (!f || (f->point_body == MBD_WORLD && f->axes_body == MBD_WORLD))
        return mbd_base_wrench(m, d, f ? f->point : NULL, w);
    double R[9], p[3], pw[3];
    const double *point = f->point;
    if (f->point_body != MBD_WORLD) {
        int st = mbd_body_pose(m, d, f->point_body, R, p);
        if (st < 0)
            return st;
        if (point) {
            for (int i = 0; i < 3; i++)
                pw[i] = p[i] + (R[3 * i] * point[0] + R[3 * i + 1] * point[1] +
                                R[3 * i + 2] * point[2]);
        } else {
            pw[0] = p[0];
            pw[1] = p[1];
            pw[2] = p[2];
        }
        point = pw;
    }
    int st = mbd_base_wrench(m, d, point, w);
    if (st < 0 || f->axes_body == MBD_WORLD)
        return st;
    st = mbd_body_pose(m, d, f->axes_body, R, NULL);
    if (st < 0)
        return st;
    /* world axes -> body axes: each part times R^T (R's columns are the body axes) */
    double b[6];
    for (int part = 0; part < 2; part++)
        for (int i = 0; i < 3; i++)
            b[3 * part + i] = R[i] * w[3 * part] + R[3 + i] * w[3 * part + 1] +
                              R[6 + i] * w[3 * part + 2];
    memcpy(w, b, sizeof b);
    return MBD_OK;
}

static int run_state(const batch_call *c, batch_part *p, int k)
{
    mbd_data *d = p->data;
    const mbd_model *m = c->model;
    size_t nq = (size_t)c->nq, nv = (size_t)c->nv;
    const double *q = c->q + (size_t)k * nq;
    const double *qd = c->qd ? c->qd + (size_t)k * nv : NULL;
    const double *in = c->in ? c->in + (size_t)k * nv : NULL;
    const mbd_load *loads = c->nloads > 0 ? c->loads + (size_t)k * (size_t)c->nloads : NULL;
    switch (c->op) {
    case OP_ID:
        return mbd_inverse_dynamics(m, d, q, qd, in, loads, c->nloads, c->out + (size_t)k * nv);
    case OP_BIAS:
        return mbd_bias_forces(m, d, q, qd, c->out + (size_t)k * nv);
    case OP_MASS:
        return mbd_mass_matrix(m, d, q, c->out + (size_t)k * nv * nv);
    case OP_FD:
        return mbd_forward_dynamics(m, d, q, qd, in, loads, c->nloads, c->out + (size_t)k * nv);
    case OP_WRENCH: {
        /* the wrench needs the joint forces computed, kept or not */
        double *tau = c->out ? c->out + (size_t)k * nv : p->tau;
        int st = mbd_inverse_dynamics(m, d, q, qd, in, loads, c->nloads, tau);
        if (st < 0)
            return st;
        return wrench_of_state(m, d, c->frame, c->wrench + (size_t)k * 6);
    }
    }
    return MBD_ERR_ARGUMENT;
}

static void *run_part(void *arg)
{
    batch_part *p = arg;
    batch_queue *qu = p->queue;
    for (;;) {
        int begin = atomic_fetch_add_explicit(&qu->next, qu->block, memory_order_relaxed);
        if (begin >= qu->n)
            return NULL;
        int end = qu->n - begin > qu->block ? begin + qu->block : qu->n;
        for (int k = begin; k < end; k++) {
            int st = run_state(p->call, p, k);
            if (st < 0 && p->failed < 0) {
                p->failed = k;
                p->status = st;
                snprintf(p->message, sizeof p->message, "%s", mbd_last_message());
            }
        }
    }
}

/* the pool's job: thread t runs part t */
static void run_part_job(void *arg, int t)
{
    run_part((batch_part *)arg + t);
}

enum {
    MAX_BLOCK = 256,      /* states per block: enough to make taking one cost nothing */
    BLOCKS_PER_THREAD = 16   /* at least, where n allows: room to even out */
};

static int run_batch(const batch_call *c, mbd_batch *b, int n)
{
    if (b)
        b->failed = -1;
    if (!c->model || !c->q || (!c->out && c->op != OP_WRENCH) ||
        (c->op == OP_WRENCH && !c->wrench) || (c->nloads > 0 && !c->loads))
        return mbd__fail(MBD_ERR_NULL, "batch: a required array is NULL");
    if (n < 0 || c->nloads < 0)
        return mbd__fail(MBD_ERR_ARGUMENT, "batch: n = %d and nloads = %d must be >= 0", n,
                         c->nloads);
    int nt = b && b->nthreads > 1 ? b->nthreads : 1;
    if (nt > MBD__MAX_THREADS)
        return mbd__fail(MBD_ERR_ARGUMENT, "batch: %d threads (at most %d)", nt,
                         MBD__MAX_THREADS);
    mbd_pool *pool = b && nt > 1 ? b->pool : NULL;
    if (pool && !mbd__pool_here(pool))
        return mbd__fail(MBD_ERR_MISUSE, "batch: the pool was made by another process (before"
                         " a fork), and its workers are not in this one: make a new pool");
    if (pool && mbd_pool_threads(pool) < nt)
        return mbd__fail(MBD_ERR_ARGUMENT, "batch: %d threads on a pool of %d", nt,
                         mbd_pool_threads(pool));
    if (b && b->data)
        for (int t = 0; t < nt; t++)
            if (!b->data[t])
                return mbd__fail(MBD_ERR_NULL, "batch: workspace %d is NULL", t);
    if (n == 0)
        return MBD_OK;
    if (nt > n)
        nt = n;
    /* per call, not per state: the parts, their threads and any workspaces made here */
    batch_part *part = mbd__calloc((size_t)nt, sizeof *part);
    pthread_t *thread = mbd__calloc((size_t)nt, sizeof *thread);
    if (!part || !thread) {
        mbd__free(part);
        mbd__free(thread);
        return mbd__fail(MBD_ERR_NOMEM, "batch: out of memory for %d threads", nt);
    }
    batch_queue queue;
    atomic_init(&queue.next, 0);
    queue.n = n;
    queue.block = n / (nt * BLOCKS_PER_THREAD);
    queue.block = queue.block < 1 ? 1 : queue.block > MAX_BLOCK ? MAX_BLOCK : queue.block;
    int st = MBD_OK;
    for (int t = 0; t < nt && st == MBD_OK; t++) {
        part[t].call = c;
        part[t].queue = &queue;
        part[t].failed = -1;
        part[t].status = MBD_OK;
        part[t].data = b && b->data ? b->data[t] : mbd_data_create(c->model);
        if (!part[t].data)
            st = MBD_ERR_NOMEM;
        if (st == MBD_OK && c->op == OP_WRENCH && !c->out) {
            part[t].tau = mbd__calloc((size_t)(c->nv > 0 ? c->nv : 1), sizeof(double));
            if (!part[t].tau)
                st = MBD_ERR_NOMEM;
        }
    }
    if (st == MBD_OK) {
        int started = 1;
        if (pool && nt > 1) {
            mbd__pool_run(pool, nt, run_part_job, part);
            started = nt;
        } else {
            for (int t = 1; t < nt; t++, started++)
                if (pthread_create(&thread[t], NULL, run_part, &part[t]) != 0)
                    break;   /* the threads started take every block */
            run_part(&part[0]);
            for (int t = 1; t < started; t++)
                pthread_join(thread[t], NULL);
        }
        int first = -1;
        for (int t = 0; t < started; t++)
            if (part[t].failed >= 0 && (first < 0 || part[t].failed < part[first].failed))
                first = t;
        if (first >= 0) {
            if (b)
                b->failed = part[first].failed;
            st = mbd__fail(part[first].status, "state %d: %s", part[first].failed,
                           part[first].message);
        }
    } else {
        mbd__fail(st, "batch: out of memory for the workspaces");
    }
    for (int t = 0; t < nt; t++) {
        if (!(b && b->data))
            mbd_data_free(part[t].data);
        mbd__free(part[t].tau);
    }
    mbd__free(part);
    mbd__free(thread);
    return st;
}

static batch_call call_of(const mbd_model *m, batch_op op)
{
    batch_call c;
    memset(&c, 0, sizeof c);
    c.model = m;
    c.op = op;
    if (m) {
        c.nq = mbd_model_nq(m);
        c.nv = mbd_model_nv(m);
    }
    return c;
}

int mbd_inverse_dynamics_batch(const mbd_model *model, mbd_batch *batch, int n,
                               const double *q, const double *qd, const double *qdd,
                               const mbd_load *loads, int nloads, double *tau)
{
    batch_call c = call_of(model, OP_ID);
    c.q = q;
    c.qd = qd;
    c.in = qdd;
    c.loads = loads;
    c.nloads = nloads;
    c.out = tau;
    return run_batch(&c, batch, n);
}

int mbd_bias_forces_batch(const mbd_model *model, mbd_batch *batch, int n, const double *q,
                          const double *qd, double *h)
{
    batch_call c = call_of(model, OP_BIAS);
    c.q = q;
    c.qd = qd;
    c.out = h;
    return run_batch(&c, batch, n);
}

int mbd_mass_matrix_batch(const mbd_model *model, mbd_batch *batch, int n, const double *q,
                          double *M)
{
    batch_call c = call_of(model, OP_MASS);
    c.q = q;
    c.out = M;
    return run_batch(&c, batch, n);
}

int mbd_forward_dynamics_batch(const mbd_model *model, mbd_batch *batch, int n,
                               const double *q, const double *qd, const double *tau,
                               const mbd_load *loads, int nloads, double *qdd)
{
    batch_call c = call_of(model, OP_FD);
    c.q = q;
    c.qd = qd;
    c.in = tau;
    c.loads = loads;
    c.nloads = nloads;
    c.out = qdd;
    return run_batch(&c, batch, n);
}

int mbd_base_wrench_batch(const mbd_model *model, mbd_batch *batch, int n, const double *q,
                          const double *qd, const double *qdd, const mbd_load *loads,
                          int nloads, const mbd_wrench_frame *frame, double *tau,
                          double *wrench)
{
    batch_call c = call_of(model, OP_WRENCH);
    c.q = q;
    c.qd = qd;
    c.in = qdd;
    c.loads = loads;
    c.nloads = nloads;
    c.frame = frame;
    c.out = tau;
    c.wrench = wrench;
    return run_batch(&c, batch, n);
}
