/* mass_factor.c - the joint-space mass matrix in tree-sparse form and its factorisation
 * M = L^T D L (RBDA section 6.5), and forward dynamics through it.
 *
 * M[i][j] is nonzero only when DOF j is DOF i, an ancestor or a descendant of it in the tree
 * of DOFs given by lambda = model->dof_parent (the DOFs of a multi-DOF joint form a short
 * chain). So each DOF k keeps one row: M[k][lambda(k)], M[k][lambda(lambda(k))], ... up to
 * the root, at Mrow + dof_row[k]; the diagonal is apart in Mdiag. The factorisation works
 * from the leaves to the root and writes L over the same rows and D over the diagonal: the
 * ancestors of lambda(k) are the tail of k's row, so there is no fill-in, and the cost is
 * O(sum of depth^2) = O(n d^2). */
#include <math.h>
#include <string.h>

#include "mimic.h"
#include "internal.h"

/* a pivot at or below this fraction of M's original diagonal entry is singular (the same
 * threshold the articulated-body algorithm applies to D_i in aba.c) */
#define PIVOT_TOL 1e-12

/* CRBA (crba.c) into the tree-sparse rows; X and S must match q */
static void crba_sparse(const mbd_model *m, mbd_data *d)
{
    mbd__crba(m, d, NULL, NULL, 0);
    memcpy(d->Mdiag0, d->Mdiag, (size_t)m->nv * sizeof *d->Mdiag);
}

/* In-place M = L^T D L (RBDA Table 6.3 on the rows): returns the first singular DOF, or -1 */
static int ltdl(const mbd_model *m, mbd_data *d)
{
    const int *lambda = m->dof_parent;
    for (int k = m->nv - 1; k >= 0; k--) {
        const double Dk = d->Mdiag[k];
        if (!(Dk > PIVOT_TOL * d->Mdiag0[k]))
            return k;
        double *row = d->Mrow + m->dof_row[k];
        const int len = (int)(m->dof_row[k + 1] - m->dof_row[k]);
        int i = lambda[k];
        for (int t = 0; t < len; t++, i = lambda[i]) {
            /* H_ij -= H_kj H_ki / H_kk for i and its ancestors j: row i is row k's tail */
            const double a = row[t] / Dk;
            double *rowi = d->Mrow + m->dof_row[i];
            d->Mdiag[i] -= row[t] * a;
            for (int s = 0; s < len - t - 1; s++)
                rowi[s] -= row[t + 1 + s] * a;
            row[t] = a;
        }
    }
    return -1;
}

static int factor(const mbd_model *m, mbd_data *d, const char *fn)
{
    d->factor_valid = 0;
    crba_sparse(m, d);
    int k = ltdl(m, d);
    if (k >= 0)
        return mbd__fail(MBD_ERR_SINGULAR,
                         "%s: the mass matrix is not positive definite (pivot of DOF '%s' "
                         "%.3g, diagonal %.3g): a massless subtree on a moving joint, or a "
                         "Tait-Bryan joint at gimbal lock" MBD__SINGULAR_REMEDIES, fn,
                         m->dof_name[k], d->Mdiag[k],
                         d->Mdiag0[k]);
    d->factor_valid = 1;
    return MBD_OK;
}

/* x = M^-1 x with the factors: L^T y = x (leaves to root), y = D^-1 y, L x = y (root to
 * leaves), each off-diagonal entry used once per pass */
static void solve(const mbd_model *m, const mbd_data *d, double *x)
{
    const int nv = m->nv, *lambda = m->dof_parent;
    for (int k = nv - 1; k >= 0; k--) {
        const double *row = d->Mrow + m->dof_row[k], xk = x[k];
        const int len = (int)(m->dof_row[k + 1] - m->dof_row[k]);
        int i = lambda[k];
        for (int t = 0; t < len; t++, i = lambda[i])
            x[i] -= row[t] * xk;
    }
    for (int k = 0; k < nv; k++)
        x[k] /= d->Mdiag[k];
    for (int k = 0; k < nv; k++) {
        const double *row = d->Mrow + m->dof_row[k];
        const int len = (int)(m->dof_row[k + 1] - m->dof_row[k]);
        double s = 0.0;
        int i = lambda[k];
        for (int t = 0; t < len; t++, i = lambda[i])
            s += row[t] * x[i];
        x[k] -= s;
    }
}

/* the rows are reserved by mbd_data_create only up to a size (see data.c): a long chain's
 * n^2 / 2 would tie up memory in every workspace */
static int check_room(const mbd_model *m, const mbd_data *d, const char *fn)
{
    if (d->Mrow)
        return MBD_OK;
    size_t n = m->dof_row[m->nv];
    return mbd__fail(MBD_ERR_NOMEM,
                     "%s: the tree-sparse mass matrix of this model needs %zu entries (%.0f MB), "
                     "more than a workspace reserves (2^24): use mbd_forward_dynamics", fn, n,
                     (double)n * sizeof(double) / 1e6);
}

int mbd_mass_factor(const mbd_model *m, mbd_data *d, const double *q)
{
    if (mbd__mimic_on(m, d)) return mbd__mimic_mass_factor(m, d, q);
    static const char *fn = "mbd_mass_factor";
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, NULL, NULL, fn);
    if (!rc)
        rc = check_room(m, d, fn);
    if (rc)
        return rc;
    mbd__update_transforms(m, d, q);
    return factor(m, d, fn);
}

int mbd_mass_solve(const mbd_model *m, mbd_data *d, double *x, int ncols)
{
    if (mbd__mimic_on(m, d)) return mbd__mimic_mass_solve(m, d, x, ncols);
    static const char *fn = "mbd_mass_solve";
    int rc = mbd__check_call(m, d, fn);
    if (rc)
        return rc;
    if (ncols < 0)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: negative column count %d", fn, ncols);
    if (!d->factor_valid)
        return mbd__fail(MBD_ERR_MISUSE, "%s: no factorisation: call mbd_mass_factor first", fn);
    const size_t len = (size_t)m->nv * (size_t)ncols;
    if (len == 0)
        return MBD_OK;
    if (!x)
        return mbd__fail(MBD_ERR_NULL, "%s: x is NULL", fn);
    for (int c = 0; c < ncols; c++) {
        int k = mbd__find_nonfinite(x + (size_t)c * (size_t)m->nv, m->nv);
        if (k >= 0)
            return mbd__fail(MBD_ERR_NONFINITE, "%s: x[%d] of column %d is not finite", fn, k, c);
    }
    for (int c = 0; c < ncols && !rc; c++) {
        solve(m, d, x + (size_t)c * (size_t)m->nv);
        rc = mbd__check_result(x + (size_t)c * (size_t)m->nv, m->nv, fn);
    }
    return rc;
}

int mbd_forward_dynamics_crba(const mbd_model *m, mbd_data *d, const double *q,
                              const double *qd, const double *tau, const mbd_load *loads,
                              int nloads, double *qdd)
{
    if (mbd__mimic_on(m, d))
        return mbd__mimic_forward_dynamics(m, d, q, qd, tau, loads, nloads, qdd, "mbd_forward_dynamics_crba");
    static const char *fn = "mbd_forward_dynamics_crba";
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_vector(tau, m->nv, 1, "tau", fn);
    if (!rc && !qdd)
        rc = mbd__fail(MBD_ERR_NULL, "%s: qdd is NULL", fn);
    if (!rc)
        rc = check_room(m, d, fn);
    if (rc)
        return rc;
    /* RNEA at qdd = 0 gives h - J^T F and leaves X and S for q in the workspace; it checks
       q, qd and the loads, whose message is passed on under this function's name */
    rc = mbd_inverse_dynamics(m, d, q, qd, NULL, loads, nloads, d->fd_h);
    if (rc) {
        char msg[512];
        const char *prefix = "mbd_inverse_dynamics: ";
        const char *text = mbd_last_message();
        if (strncmp(text, prefix, strlen(prefix)) == 0)
            text += strlen(prefix);
        strncpy(msg, text, sizeof msg - 1);
        msg[sizeof msg - 1] = '\0';
        return mbd__fail(rc, "%s: %s", fn, msg);
    }
    d->wrench_valid = 0;   /* those were the wrenches at qdd = 0 */
    rc = factor(m, d, fn);
    if (rc)
        return rc;
    for (int k = 0; k < m->nv; k++)
        qdd[k] = tau[k] - d->fd_h[k];
    solve(m, d, qdd);
    return mbd__check_result(qdd, m->nv, fn);
}
