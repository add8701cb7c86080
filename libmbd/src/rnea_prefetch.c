/* rnea_prefetch.c - RNEA for trees too big for the caches: the passes of rnea_passes.h with
 * their parents' rows fetched ahead, compiled in a file of their own (see there). */
#include "rnea_passes.h"

void mbd__rnea_prefetching(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                           const double *qdd, const mbd_load *loads, int nloads, int need_poses,
                           double *tau)
{
    rnea_passes(m, d, q, qd, qdd, loads, nloads, need_poses, tau, 1);
}
