/*
 * internal_access.c - reads the internals for the white-box tests (see internal_access.h).
 */
#include "internal_access.h"

#include <math.h>
#include <string.h>

#include "../../libmbd/src/internal.h"
#include "../../libmbd/src/kernels_trig.h"
#include "../../libmbd/src/constraints_internal.h"
#include "../../libmbd/src/identify_internal.h"

int tu_internal_slot_count(const mbd_model *m)
{
    return m->nslot;
}

int tu_internal_motion_slot(const mbd_model *m, int body)
{
    return m->motion_slot[body][0];
}

int tu_internal_parent_slot(const mbd_model *m, int body)
{
    return m->motion_slot[body][1];
}

void tu_internal_sincos(double x, double *s, double *c)
{
    mbd__sincos(x, s, c);
}

void tu_internal_sincos4(const double x[4], double s[4], double c[4])
{
    mbd__sincos4(x, s, c);
}

int tu_internal_crba(const mbd_model *m, mbd_data *d, const double *q, double *M, int book)
{
    if (!m || !d || !q || !M)
        return MBD_ERR_NULL;
    mbd__crba(m, d, q, M, book);
    return MBD_OK;
}

size_t tu_internal_cholmod_malloc_count(const mbd_constraints *cs)
{
    return cs->cc.malloc_count;
}

int tu_internal_avx2_set_runs(void)
{
#if defined(MBD__HAVE_AVX2_SET)
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
    return 0;
#endif
}

void tu_internal_set_kernels(mbd_model *m, int avx2)
{
    m->kernels = avx2 ? MBD__KERNELS_AVX2 : MBD__KERNELS_PORTABLE;
}

long tu_internal_spqr_min_entries(void)
{
    return mbd__spqr_min_entries;
}

void tu_internal_set_spqr_min_entries(long entries)
{
    mbd__spqr_min_entries = entries;
}

int tu_internal_mass_rows(const mbd_model *m, mbd_data *d, const double *q, double *M, int book)
{
    if (!m || !d || !q || !M || !d->Mrow)
        return MBD_ERR_NULL;
    const int nv = m->nv;
    for (size_t t = 0; t < m->dof_row[nv]; t++)
        d->Mrow[t] = NAN;   /* entries the pass misses show */
    mbd__update_transforms(m, d, q);
    mbd__crba(m, d, NULL, NULL, book);
    memset(M, 0, (size_t)nv * (size_t)nv * sizeof *M);
    for (int k = 0; k < nv; k++) {
        M[(size_t)k * nv + k] = d->Mdiag[k];
        int i = m->dof_parent[k];
        for (size_t t = m->dof_row[k]; t < m->dof_row[k + 1]; t++, i = m->dof_parent[i]) {
            M[(size_t)k * nv + i] = d->Mrow[t];
            M[(size_t)i * nv + k] = d->Mrow[t];
        }
    }
    return MBD_OK;
}
