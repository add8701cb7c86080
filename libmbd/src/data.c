/* data.c - the per-call workspace: everything an algorithm writes, allocated once. */
#include <string.h>

#include "internal.h"
#include "mimic.h"

mbd_data *mbd_data_create(const mbd_model *m)
{
    if (!m) {
        mbd__fail(MBD_ERR_NULL, "mbd_data_create: model is NULL");
        return NULL;
    }
    if (!m->finalized) {
        mbd__fail(MBD_ERR_MISUSE, "mbd_data_create: finalise the model first (mbd_model_finalize)");
        return NULL;
    }
    size_t n = (size_t)m->nbody, nv = (size_t)(m->nv ? m->nv : 1);
    mbd_data *d = mbd__calloc(1, sizeof *d);
    if (d) {
        d->model = m;
        d->X = mbd__calloc(n, sizeof *d->X);
        d->S = mbd__calloc(6 * nv, sizeof *d->S);
        d->v = mbd__calloc(n, sizeof *d->v);
        d->a = mbd__calloc(n, sizeof *d->a);
        d->f = mbd__calloc(n, sizeof *d->f);
        d->va = mbd__calloc((size_t)m->nslot, sizeof *d->va);
        d->zero_rates = mbd__calloc(nv, sizeof *d->zero_rates);
        d->trig = mbd__calloc(2 * (size_t)(m->nangle ? m->nangle : 1), sizeof *d->trig);
        d->Ic = mbd__calloc(n, sizeof *d->Ic);
        d->crba = mbd__calloc(n ? n : 1, sizeof *d->crba);
        d->Sw = mbd__calloc(nv, sizeof *d->Sw);
        d->Fw = mbd__calloc((size_t)(m->max_joint_nv ? m->max_joint_nv : 1), sizeof *d->Fw);
        d->F = mbd__calloc(6 * (size_t)(m->max_joint_nv ? m->max_joint_nv : 1), sizeof *d->F);
        d->R0 = mbd__calloc(n, sizeof *d->R0);
        d->p0 = mbd__calloc(n, sizeof *d->p0);
    }
    if (!d || !d->X || !d->S || !d->v || !d->a || !d->f || !d->va || !d->zero_rates ||
        !d->trig || !d->Ic || !d->F || !d->crba || !d->Sw || !d->Fw || !d->R0 || !d->p0) {
        mbd_data_free(d);
        mbd__fail(MBD_ERR_NOMEM, "mbd_data_create: out of memory");
        return NULL;
    }
    /* the entries of S and X that never change, once for the workspace's life */
    for (int i = 0; i < m->nbody; i++) {
        mbd__joint_init_subspace(&m->body[i], d->S + 6 * m->body[i].vadr);
        mbd__joint_init_transform(&m->body[i], &d->X[i]);
    }
    /* forward dynamics (aba.c, mass_factor.c); the tree-sparse mass matrix (n^2 / 2 entries
       for a chain) only up to 2^24 entries, beyond which mbd_mass_factor is unavailable */
    size_t nrow = m->dof_row[m->nv], row_limit = (size_t)1 << 24;
    d->IA = mbd__calloc(n, sizeof *d->IA);
    d->root_by_IA = mbd__calloc(n, sizeof *d->root_by_IA);
    d->U = mbd__calloc(6 * nv, sizeof *d->U);
    d->Dinv = mbd__calloc(6 * nv, sizeof *d->Dinv);
    d->u = mbd__calloc(nv, sizeof *d->u);
    d->Mrow = nrow <= row_limit ? mbd__calloc(nrow ? nrow : 1, sizeof *d->Mrow) : NULL;
    d->Mdiag = mbd__calloc(nv, sizeof *d->Mdiag);
    d->Mdiag0 = mbd__calloc(nv, sizeof *d->Mdiag0);
    d->fd_h = mbd__calloc(nv, sizeof *d->fd_h);
    if (!d->IA || !d->root_by_IA || !d->U || !d->Dinv || !d->u || (!d->Mrow && nrow <= row_limit) ||
        !d->Mdiag || !d->Mdiag0 || !d->fd_h || !(d->toolkit = mbd__toolkit_work_create(m))) {
        mbd_data_free(d);
        mbd__fail(MBD_ERR_NOMEM, "mbd_data_create: out of memory");
        return NULL;
    }
    if (m->mimic && !(d->mimic = mbd__mimic_work_create(m))) {
        mbd_data_free(d);
        mbd__fail(MBD_ERR_NOMEM, "mbd_data_create: out of memory");
        return NULL;
    }
    return d;
}

void mbd_data_free(mbd_data *d)
{
    if (!d)
        return;
    mbd__free(d->X);
    mbd__free(d->S);
    mbd__free(d->v);
    mbd__free(d->a);
    mbd__free(d->f);
    mbd__free(d->va);
    mbd__free(d->Ic);
    mbd__free(d->F);
    mbd__free(d->crba);
    mbd__free(d->Sw);
    mbd__free(d->Fw);
    mbd__free(d->R0);
    mbd__free(d->p0);
    /* forward dynamics (aba.c, mass_factor.c) */
    mbd__free(d->IA);
    mbd__free(d->root_by_IA);
    mbd__free(d->U);
    mbd__free(d->Dinv);
    mbd__free(d->u);
    mbd__free(d->Mrow);
    mbd__free(d->Mdiag);
    mbd__free(d->Mdiag0);
    mbd__free(d->fd_h);
    mbd__free(d->zero_rates);
    mbd__free(d->trig);
    mbd__mimic_work_free(d->mimic);
    mbd__toolkit_work_free(d->toolkit);
    mbd__deriv_free(d->deriv);
    mbd__free(d);
}

int mbd__check_call_slow(const mbd_model *m, const mbd_data *d, const char *fn)
{
    if (!m)
        return mbd__fail(MBD_ERR_NULL, "%s: model is NULL", fn);
    if (!d)
        return mbd__fail(MBD_ERR_NULL, "%s: data is NULL", fn);
    if (!m->finalized)
        return mbd__fail(MBD_ERR_MISUSE, "%s: the model is not finalised", fn);
    if (d->model != m)
        return mbd__fail(MBD_ERR_MISUSE, "%s: the data was created for another model", fn);
    return MBD_OK;
}

int mbd__check_vector(const double *x, int n, int required, const char *what, const char *fn)
{
    if (!x)
        return required && n > 0 ? mbd__fail(MBD_ERR_NULL, "%s: %s is NULL", fn, what) : MBD_OK;
    int k = mbd__find_nonfinite(x, n);
    if (k >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "%s: %s[%d] is not finite", fn, what, k);
    return MBD_OK;
}

void mbd__update_transforms(const mbd_model *m, mbd_data *d, const double *q)
{
    mbd__joint_transforms(m, d, q);
}

void mbd__update_poses(const mbd_model *m, mbd_data *d)
{
    mbd__world_poses(m, d);
}
