/* pool.c - worker threads kept between batch calls (see mbd.h, mbd_pool).
 *
 * A pool of n threads is n - 1 workers waiting for work; the thread that calls a batch is
 * the n-th. A call publishes its job, bumps the generation and wakes the workers; each
 * worker runs the job if the call uses its index, and counts itself done. Between jobs a
 * worker first spins a little on the generation, so that batches called back to back find
 * it awake, then sleeps on a condition variable; the caller waits for the workers the same
 * way. Calls on one pool are serialised by a mutex held for the whole call, so one pool may
 * be shared by threads that call batches at the same time. A fork copies the pool but not
 * its workers: the child may only free it. */
#include <pthread.h>
#include <stdatomic.h>
#include <sys/types.h>
#include <unistd.h>

#include "internal.h"
#include "pool.h"

/* polls before sleeping: tens of microseconds, about what waking a thread costs */
enum { SPINS = 4000 };

static inline void cpu_relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
}

struct mbd_pool {
    pthread_mutex_t call_lock;   /* held by the call that owns the workers */
    pthread_mutex_t lock;        /* for sleeping on the two conditions */
    pthread_cond_t wake;         /* a new generation (or stop) for the workers */
    pthread_cond_t done;         /* the last busy worker has finished */
    atomic_ulong generation;     /* bumped (under lock) by each call */
    atomic_int stop;
    atomic_int busy;             /* workers not yet done with the current call */
    int used;                    /* threads the current call uses, the caller included */
    mbd__pool_job job;
    void *arg;
    int nworkers;
    pid_t pid;                   /* the process whose threads the workers are */
    pthread_t *worker;
    struct worker_arg { mbd_pool *pool; int index; } *warg;
};

/* the generation after `seen`, or 0 when the pool stops */
static unsigned long next_generation(mbd_pool *pool, unsigned long seen)
{
    for (int i = 0; i < SPINS; i++) {
        if (atomic_load_explicit(&pool->stop, memory_order_acquire))
            return 0;
        unsigned long g = atomic_load_explicit(&pool->generation, memory_order_acquire);
        if (g != seen)
            return g;
        cpu_relax();
    }
    pthread_mutex_lock(&pool->lock);
    unsigned long g = seen;
    while (!atomic_load(&pool->stop) && (g = atomic_load(&pool->generation)) == seen)
        pthread_cond_wait(&pool->wake, &pool->lock);
    pthread_mutex_unlock(&pool->lock);
    return atomic_load(&pool->stop) ? 0 : g;
}

static void *worker_main(void *p)
{
    const struct worker_arg *w = p;
    mbd_pool *pool = w->pool;
    unsigned long seen = 0;   /* the generation a pool starts at */
    while ((seen = next_generation(pool, seen)) != 0) {
        /* the call's fields were written before its generation was published, and stay
           until every worker has counted itself done */
        if (w->index < pool->used)
            pool->job(pool->arg, w->index);
        if (atomic_fetch_sub_explicit(&pool->busy, 1, memory_order_acq_rel) == 1) {
            pthread_mutex_lock(&pool->lock);
            pthread_cond_signal(&pool->done);
            pthread_mutex_unlock(&pool->lock);
        }
    }
    return NULL;
}

/* stops and joins the first n workers, then frees the pool; a forked child's copy has no
   workers, and its locks may have been copied held: it only frees the memory */
static void pool_destroy(mbd_pool *pool, int n)
{
    if (pool->pid == getpid()) {
        pthread_mutex_lock(&pool->lock);
        atomic_store(&pool->stop, 1);
        pthread_cond_broadcast(&pool->wake);
        pthread_mutex_unlock(&pool->lock);
        for (int t = 0; t < n; t++)
            pthread_join(pool->worker[t], NULL);
        pthread_cond_destroy(&pool->done);
        pthread_cond_destroy(&pool->wake);
        pthread_mutex_destroy(&pool->lock);
        pthread_mutex_destroy(&pool->call_lock);
    }
    mbd__free(pool->worker);
    mbd__free(pool->warg);
    mbd__free(pool);
}

mbd_pool *mbd_pool_create(int nthreads)
{
    if (nthreads < 1 || nthreads > MBD__MAX_THREADS) {
        mbd__fail(MBD_ERR_ARGUMENT, "mbd_pool_create: %d threads (1 to %d)", nthreads,
                  MBD__MAX_THREADS);
        return NULL;
    }
    mbd_pool *pool = mbd__calloc(1, sizeof *pool);
    int n = nthreads - 1;
    if (pool) {
        pool->worker = mbd__calloc((size_t)(n > 0 ? n : 1), sizeof *pool->worker);
        pool->warg = mbd__calloc((size_t)(n > 0 ? n : 1), sizeof *pool->warg);
    }
    if (!pool || !pool->worker || !pool->warg) {
        if (pool) {
            mbd__free(pool->worker);
            mbd__free(pool->warg);
        }
        mbd__free(pool);
        mbd__fail(MBD_ERR_NOMEM, "mbd_pool_create: out of memory");
        return NULL;
    }
    pthread_mutex_init(&pool->call_lock, NULL);
    pthread_mutex_init(&pool->lock, NULL);
    pthread_cond_init(&pool->wake, NULL);
    pthread_cond_init(&pool->done, NULL);
    pool->pid = getpid();
    atomic_init(&pool->generation, 0);
    atomic_init(&pool->stop, 0);
    atomic_init(&pool->busy, 0);
    for (int t = 0; t < n; t++) {
        pool->warg[t].pool = pool;
        pool->warg[t].index = t + 1;   /* the calling thread is index 0 */
        if (pthread_create(&pool->worker[t], NULL, worker_main, &pool->warg[t]) != 0) {
            pool_destroy(pool, t);
            mbd__fail(MBD_ERR_NOMEM, "mbd_pool_create: could not start thread %d of %d",
                      t + 2, nthreads);
            return NULL;
        }
    }
    pool->nworkers = n;
    return pool;
}

void mbd_pool_free(mbd_pool *pool)
{
    if (pool)
        pool_destroy(pool, pool->nworkers);
}

int mbd_pool_threads(const mbd_pool *pool)
{
    return pool ? pool->nworkers + 1 : 0;
}

int mbd__pool_here(const mbd_pool *pool)
{
    return pool->pid == getpid();
}

void mbd__pool_run(mbd_pool *pool, int nthreads, mbd__pool_job job, void *arg)
{
    pthread_mutex_lock(&pool->call_lock);
    pool->job = job;
    pool->arg = arg;
    pool->used = nthreads;
    atomic_store_explicit(&pool->busy, pool->nworkers, memory_order_relaxed);
    pthread_mutex_lock(&pool->lock);   /* a worker between its test and its sleep holds it */
    atomic_fetch_add_explicit(&pool->generation, 1, memory_order_release);
    pthread_cond_broadcast(&pool->wake);
    pthread_mutex_unlock(&pool->lock);
    job(arg, 0);
    for (int i = 0; i < SPINS && atomic_load_explicit(&pool->busy, memory_order_acquire) > 0;
         i++)
        cpu_relax();
    if (atomic_load_explicit(&pool->busy, memory_order_acquire) > 0) {
        pthread_mutex_lock(&pool->lock);
        while (atomic_load(&pool->busy) > 0)
            pthread_cond_wait(&pool->done, &pool->lock);
        pthread_mutex_unlock(&pool->lock);
    }
    pthread_mutex_unlock(&pool->call_lock);
}
