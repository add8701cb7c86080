/* constraints_dense.c - the dense constrained solver: M from CRBA as a full matrix,
 * M = L L^T by Cholesky, Y = L^-1 W, S = Y^T Y and g = Y^T L^-1 r + w_bar, then
 * qdd = L^-T (L^-1 r + Y lambda). O(nv^3 + m nv^2); best for small systems. */
#include <math.h>
#include <string.h>

#include "constraints_internal.h"

int mbd__csd_prepare(mbd_constraints *cs)
{
    size_t nv = (size_t)(cs->nv > 0 ? cs->nv : 1), m = (size_t)(cs->m > 0 ? cs->m : 1);
    cs->Md = mbd__calloc(nv * nv, sizeof *cs->Md);
    cs->Wt = mbd__calloc(m * nv, sizeof *cs->Wt);
    if (!cs->Md || !cs->Wt) {
        mbd__csd_release(cs);
        return mbd__fail(MBD_ERR_NOMEM, "mbd_constraints_prepare: out of memory");
    }
    return MBD_OK;
}

void mbd__csd_release(mbd_constraints *cs)
{
    mbd__free(cs->Md);
    mbd__free(cs->Wt);
    cs->Md = cs->Wt = NULL;
}

/* In-place Cholesky of the row-major SPD matrix A (lower triangle); -1 if not PD. */
static int cholesky(double *A, int n)
{
    for (int j = 0; j < n; j++) {
        double *Aj = A + (size_t)j * n;
        double d = Aj[j];
        for (int k = 0; k < j; k++)
            d -= Aj[k] * Aj[k];
        if (!(d > 0.0))
            return -1;
        d = sqrt(d);
        Aj[j] = d;
        for (int i = j + 1; i < n; i++) {
            double *Ai = A + (size_t)i * n;
            double s = Ai[j];
            for (int k = 0; k < j; k++)
                s -= Ai[k] * Aj[k];
            Ai[j] = s / d;
        }
    }
    return 0;
}

static void forward(const double *L, int n, double *x)
{
    for (int i = 0; i < n; i++) {
        const double *Li = L + (size_t)i * n;
        double s = x[i];
        for (int k = 0; k < i; k++)
            s -= Li[k] * x[k];
        x[i] = s / Li[i];
    }
}

static void backward(const double *L, int n, double *x)
{
    for (int i = n - 1; i >= 0; i--) {
        x[i] /= L[(size_t)i * n + i];
        const double xi = x[i];
        const double *Li = L + (size_t)i * n;
        for (int k = 0; k < i; k++)
            x[k] -= Li[k] * xi;
    }
}

int mbd__csd_schur(mbd_constraints *cs, mbd_data *data, double t, const double *q,
                   const double *qd)
{
    const mbd_model *model = cs->model;
    const int nv = cs->nv, m = cs->m;
    int rc = mbd_mass_matrix(model, data, q, cs->Md);
    if (rc)
        return rc;
    if (cholesky(cs->Md, nv))
        return mbd__fail(MBD_ERR_SINGULAR, "mbd_constraints_solve: M is not positive definite");
    rc = mbd_kinematics(model, data, q, qd, NULL);
    if (rc)
        return rc;
    for (int i = 0; i < cs->ng; i++) {
        const mbd__cgroup *g = &cs->g[i];
        double wb[6], ve[6], pe[6];
        rc = mbd__cs_eval_group(cs, data, g, t, q, qd, cs->wrow, wb, ve, pe);
        for (int r = 0; r < g->nrows; r++) {
            memcpy(cs->Wt + (size_t)(g->row0 + r) * nv, cs->wrow + (size_t)r * nv,
                   (size_t)nv * sizeof *cs->wrow);
            cs->wbar[g->row0 + r] = mbd__cs_rhs(cs, wb[r], ve[r], pe[r]);
        }
        mbd__cs_clear_rows(cs, g);
        if (rc)
            return rc;
    }
    memcpy(cs->z, cs->r, (size_t)nv * sizeof *cs->z);
    forward(cs->Md, nv, cs->z);
    for (int r = 0; r < m; r++)
        forward(cs->Md, nv, cs->Wt + (size_t)r * nv);
    for (int i = 0; i < m; i++) {
        const double *Yi = cs->Wt + (size_t)i * nv;
        double s = cs->wbar[i];
        for (int k = 0; k < nv; k++)
            s += Yi[k] * cs->z[k];
        cs->gvec[i] = s;
        for (int j = 0; j <= i; j++) {
            const double *Yj = cs->Wt + (size_t)j * nv;
            double x = 0.0;
            for (int k = 0; k < nv; k++)
                x += Yi[k] * Yj[k];
            cs->S[(size_t)i * m + j] = x;
            cs->S[(size_t)j * m + i] = x;
        }
    }
    return MBD_OK;
}

void mbd__csd_finish(mbd_constraints *cs, double *qdd)
{
    const int nv = cs->nv, m = cs->m;
    memcpy(qdd, cs->z, (size_t)nv * sizeof *qdd);
    for (int r = 0; r < m; r++) {
        const double l = cs->lam[r];
        if (l == 0.0)
            continue;
        const double *Y = cs->Wt + (size_t)r * nv;
        for (int k = 0; k < nv; k++)
            qdd[k] += Y[k] * l;
    }
    backward(cs->Md, nv, qdd);
}
