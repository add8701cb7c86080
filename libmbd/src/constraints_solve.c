/* constraints_solve.c - preparing a constraint set's workspace (and picking the solver) and
 * solving: the step both solvers share, the Schur complement S lambda = -g factorised by
 * diagonally pivoted Cholesky, which finds dependent rows, and the rank reports. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "constraints_internal.h"

/* below this many DOFs the dense solver is faster (bench_constraints measures it) */
#define MBD__SPARSE_MIN_NV 20
#define MBD__SPARSE_MAX_DENSITY 0.3

void mbd__cs_release_workspace(mbd_constraints *cs)
{
    mbd__csd_release(cs);
    mbd__css_release(cs);
    mbd__free(cs->wbar);
    mbd__free(cs->S);
    mbd__free(cs->gvec);
    mbd__free(cs->lam);
    mbd__free(cs->Sc);
    mbd__free(cs->scale);
    mbd__free(cs->tmp);
    mbd__free(cs->piv);
    mbd__free(cs->dep_in);
    cs->wbar = cs->S = cs->gvec = cs->lam = cs->Sc = cs->scale = cs->tmp = NULL;
    cs->piv = cs->dep_in = NULL;
    cs->prepared = 0;
}

long mbd__cs_tree_nnz(const mbd_model *m)
{
    long nnz = 0;
    for (int i = 0; i < m->nbody; i++) {
        long anc = 0;
        for (int j = m->body[i].parent; j >= 0; j = m->body[j].parent)
            anc += m->body[j].nv;
        long ni = m->body[i].nv;
        nnz += ni * anc + ni * (ni + 1) / 2;
    }
    return nnz;
}

int mbd_constraints_prepare(mbd_constraints *cs)
{
    static const char *fn = "mbd_constraints_prepare";
    if (!cs)
        return mbd__fail(MBD_ERR_NULL, "%s: NULL", fn);
    if (cs->prepared)
        return MBD_OK;
    const int nv = cs->nv;
    size_t m = (size_t)(cs->m > 0 ? cs->m : 1);
    cs->used = cs->solver;
    if (cs->used == MBD_SOLVER_AUTO) {
        double density = nv > 0 ? (2.0 * (double)mbd__cs_tree_nnz(cs->model) - nv)
                                      / ((double)nv * nv) : 1.0;
        cs->used = (nv >= MBD__SPARSE_MIN_NV && density < MBD__SPARSE_MAX_DENSITY)
                       ? MBD_SOLVER_SPARSE : MBD_SOLVER_DENSE;
    }
    cs->wbar = mbd__calloc(m, sizeof *cs->wbar);
    cs->S = mbd__calloc(m * m, sizeof *cs->S);
    cs->Sc = mbd__calloc(m * m, sizeof *cs->Sc);
    cs->gvec = mbd__calloc(m, sizeof *cs->gvec);
    cs->lam = mbd__calloc(m, sizeof *cs->lam);
    cs->scale = mbd__calloc(m, sizeof *cs->scale);
    cs->tmp = mbd__calloc(m, sizeof *cs->tmp);
    cs->piv = mbd__calloc(m, sizeof *cs->piv);
    cs->dep_in = mbd__calloc(m, sizeof *cs->dep_in);
    int rc = (cs->wbar && cs->S && cs->Sc && cs->gvec && cs->lam && cs->scale && cs->tmp
              && cs->piv && cs->dep_in) ? MBD_OK
                                        : mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
    if (!rc)
        rc = cs->used == MBD_SOLVER_SPARSE ? mbd__css_prepare(cs) : mbd__csd_prepare(cs);
    if (rc) {
        mbd__cs_release_workspace(cs);
        return rc;
    }
    cs->rank = cs->m;
    cs->ndep = 0;
    cs->prepared = 1;
    return MBD_OK;
}

/* ---- the shared Schur step ---- */

/* Diagonally pivoted Cholesky of the scaled S (lower triangle of Sc, row-major), stopping
 * at the first pivot below tol: Sc(piv, piv) = L L^T on the leading rank rows. */
static int pivoted_cholesky(double *A, int m, int *piv, double tol)
{
    for (int i = 0; i < m; i++)
        piv[i] = i;
    for (int k = 0; k < m; k++) {
        int p = k;
        for (int i = k + 1; i < m; i++)
            if (A[(size_t)i * m + i] > A[(size_t)p * m + p])
                p = i;
        if (!(A[(size_t)p * m + p] > tol))
            return k;
        if (p != k) {
            double t;
            int ti = piv[k]; piv[k] = piv[p]; piv[p] = ti;
            for (int j = 0; j < k; j++) {
                t = A[(size_t)k * m + j]; A[(size_t)k * m + j] = A[(size_t)p * m + j];
                A[(size_t)p * m + j] = t;
            }
            t = A[(size_t)k * m + k]; A[(size_t)k * m + k] = A[(size_t)p * m + p];
            A[(size_t)p * m + p] = t;
            for (int i = k + 1; i < p; i++) {
                t = A[(size_t)i * m + k]; A[(size_t)i * m + k] = A[(size_t)p * m + i];
                A[(size_t)p * m + i] = t;
            }
            for (int i = p + 1; i < m; i++) {
                t = A[(size_t)i * m + k]; A[(size_t)i * m + k] = A[(size_t)i * m + p];
                A[(size_t)i * m + p] = t;
            }
        }
        double dk = sqrt(A[(size_t)k * m + k]);
        A[(size_t)k * m + k] = dk;
        for (int i = k + 1; i < m; i++)
            A[(size_t)i * m + k] /= dk;
        for (int i = k + 1; i < m; i++) {
            double lik = A[(size_t)i * m + k];
            if (lik == 0.0)
                continue;
            double *Ai = A + (size_t)i * m;
            for (int j = k + 1; j <= i; j++)
                Ai[j] -= lik * A[(size_t)j * m + k];
        }
    }
    return m;
}

/* x = L11^-T L11^-1 b on the leading n rows (in place). */
static void chol_solve_leading(const double *A, int m, int n, double *x)
{
    for (int i = 0; i < n; i++) {
        double s = x[i];
        for (int j = 0; j < i; j++)
            s -= A[(size_t)i * m + j] * x[j];
        x[i] = s / A[(size_t)i * m + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = x[i];
        for (int j = i + 1; j < n; j++)
            s -= A[(size_t)j * m + i] * x[j];
        x[i] = s / A[(size_t)i * m + i];
    }
}

/* lambda from S lambda = -g; sets rank, the dependent rows and the status. */
static int schur_solve(mbd_constraints *cs)
{
    const int m = cs->m;
    double *S = cs->S, *A = cs->Sc;
    double dmax = 0.0;
    for (int i = 0; i < m; i++)
        if (S[(size_t)i * m + i] > dmax)
            dmax = S[(size_t)i * m + i];
    /* rows whose W column is (numerically) zero get scale 0 and a zero pivot */
    for (int i = 0; i < m; i++) {
        double sii = S[(size_t)i * m + i];
        cs->scale[i] = (sii > 1e-300 && sii > dmax * 1e-28) ? 1.0 / sqrt(sii) : 0.0;
    }
    for (int i = 0; i < m; i++)
        for (int j = 0; j <= i; j++)
            A[(size_t)i * m + j] = cs->scale[i] * S[(size_t)i * m + j] * cs->scale[j];
    int rank = pivoted_cholesky(A, m, cs->piv, cs->rank_tol);
    cs->rank = rank;
    cs->ndep = m - rank;
    for (int k = 0; k < rank; k++)
        cs->tmp[k] = -cs->gvec[cs->piv[k]] * cs->scale[cs->piv[k]];
    chol_solve_leading(A, m, rank, cs->tmp);
    for (int i = 0; i < m; i++)
        cs->lam[i] = 0.0;
    for (int k = 0; k < rank; k++)
        cs->lam[cs->piv[k]] = cs->tmp[k] * cs->scale[cs->piv[k]];
    if (rank == m)
        return MBD_OK;
    /* dependent rows: consistent if their equations hold with the basis rows' lambda */
    int conflict = -1;
    for (int k = rank; k < m; k++) {
        int r = cs->piv[k];
        double res = cs->gvec[r], ref = fabs(cs->gvec[r]);
        for (int s = 0; s < m; s++) {
            double x = S[(size_t)(r > s ? r : s) * m + (r > s ? s : r)] * cs->lam[s];
            res += x;
            ref += fabs(x);
        }
        if (fabs(res) > 1e-8 * ref + 1e-300 && conflict < 0)
            conflict = r;
    }
    char list[160];
    size_t len = 0;
    list[0] = '\0';
    for (int k = rank; k < m && len + 16 < sizeof list; k++) {
        int n = snprintf(list + len, sizeof list - len, "%s%d", k > rank ? ", " : "",
                         cs->piv[k]);
        if (n > 0)
            len += (size_t)n;
    }
    if (conflict >= 0)
        return mbd__fail(MBD_ERR_SINGULAR, "mbd_constraints_solve: rank %d of %d rows; "
                         "conflicting constraints (row %d); dependent rows: %s", rank, m,
                         conflict, list);
    return mbd__fail(MBD_WARNING, "mbd_constraints_solve: rank %d of %d rows; redundant "
                     "rows (lambda set to 0): %s", rank, m, list);
}

int mbd_constraints_solve(mbd_constraints *cs, mbd_data *data, double t, const double *q,
                          const double *qd, const double *tau, const mbd_load *loads,
                          int nloads, double *qdd, double *lambda)
{
    static const char *fn = "mbd_constraints_solve";
    if (!cs)
        return mbd__fail(MBD_ERR_NULL, "%s: constraint set is NULL", fn);
    const mbd_model *m = cs->model;
    int rc = mbd__check_call(m, data, fn);
    if (!rc)
        rc = mbd__check_state(m, q, qd, NULL, fn);
    if (!rc)
        rc = mbd__check_vector(tau, m->nv, 0, "tau", fn);
    if (!rc && !qdd)
        rc = mbd__fail(MBD_ERR_NULL, "%s: qdd is NULL", fn);
    if (!rc && !isfinite(t))
        rc = mbd__fail(MBD_ERR_NONFINITE, "%s: t is not finite", fn);
    if (!rc)
        rc = mbd_constraints_prepare(cs);
    if (rc)
        return rc;
    const int nv = cs->nv;
    /* r = tau + J^T loads - h: RNEA at qdd = 0 gives h - J^T loads */
    rc = mbd_inverse_dynamics(m, data, q, qd, NULL, loads, nloads, cs->r);
    if (rc)
        return rc;
    for (int i = 0; i < nv; i++)
        cs->r[i] = (tau ? tau[i] : 0.0) - cs->r[i];
    rc = cs->used == MBD_SOLVER_SPARSE ? mbd__css_schur(cs, data, t, q, qd)
                                       : mbd__csd_schur(cs, data, t, q, qd);
    if (rc)
        return rc;
    int st = cs->m > 0 ? schur_solve(cs) : MBD_OK;
    if (st < 0)
        return st;
    if (cs->used == MBD_SOLVER_SPARSE)
        mbd__css_finish(cs, qdd);
    else
        mbd__csd_finish(cs, qdd);
    if (lambda)
        memcpy(lambda, cs->lam, (size_t)cs->m * sizeof *lambda);
    return st;
}

int mbd_constraints_rank(const mbd_constraints *cs, int *rank, int *rows, int max)
{
    if (!cs)
        return mbd__fail(MBD_ERR_NULL, "mbd_constraints_rank: NULL");
    if (rank)
        *rank = cs->prepared ? cs->rank : cs->m;
    int n = cs->prepared ? cs->ndep : 0;
    for (int k = 0; rows && k < n && k < max; k++)
        rows[k] = cs->piv[cs->rank + k];
    return n;
}

int mbd_constraints_dependency(mbd_constraints *cs, int row, int *rows, int max)
{
    static const char *fn = "mbd_constraints_dependency";
    if (!cs)
        return mbd__fail(MBD_ERR_NULL, "%s: NULL", fn);
    int k = -1;
    for (int i = cs->prepared ? cs->rank : cs->m; i < cs->m; i++)
        if (cs->piv[i] == row)
            k = i;
    if (k < 0)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: row %d is not a dependent row", fn, row);
    const int m = cs->m, rank = cs->rank;
    /* row k of L21 is L11^-1 Sc(B, row): back-substituting it gives the combination of
     * basis rows that reproduces this row */
    double *c = cs->tmp;
    for (int j = 0; j < rank; j++)
        c[j] = cs->Sc[(size_t)k * m + j];
    for (int i = rank - 1; i >= 0; i--) {
        double s = c[i];
        for (int j = i + 1; j < rank; j++)
            s -= cs->Sc[(size_t)j * m + i] * c[j];
        c[i] = s / cs->Sc[(size_t)i * m + i];
    }
    int n = 0;
    if (rows && max > 0)
        rows[n] = row;
    n++;
    for (int j = 0; j < rank; j++)
        if (fabs(c[j]) > 1e-8) {
            if (rows && n < max)
                rows[n] = cs->piv[j];
            n++;
        }
    return n;
}
