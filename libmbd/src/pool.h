/* pool.h - running one job on the threads of a pool (pool.c). */
#ifndef MBD_POOL_H
#define MBD_POOL_H

#include "mbd.h"

/* the most threads a batch or a pool may use */
#define MBD__MAX_THREADS 256

/* job(arg, t) for t = 0..nthreads-1: t = 0 on the calling thread, the others on the pool's
 * workers */
typedef void (*mbd__pool_job)(void *arg, int t);

/* Runs the job on nthreads threads (2 <= nthreads <= mbd_pool_threads(pool)) and returns
 * when every one has finished. */
void mbd__pool_run(mbd_pool *pool, int nthreads, mbd__pool_job job, void *arg);

/* Whether the pool's workers belong to this process (not a forked child's copy). */
int mbd__pool_here(const mbd_pool *pool);

#endif /* MBD_POOL_H */
