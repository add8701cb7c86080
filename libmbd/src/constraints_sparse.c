/* constraints_sparse.c - the sparse constrained solver on CHOLMOD.
 *
 * M(q) is nonzero only where one DOF's body is an ancestor of (or the same as) the other's:
 * the tree induces its pattern. Numbered leaves first (DOF i becomes nv - 1 - i; bodies come
 * after their parents in libmbd, so this lists every DOF before its ancestors), eliminating
 * a DOF only couples its ancestors, which are already coupled with each other: the LDL^T
 * factor has exactly M's pattern, no fill-in. We store P M P^T's upper triangle in CSC form,
 * let CHOLMOD analyse it once with the natural ordering (no postordering, so the numbering
 * stays ours and CHOLMOD needs no permuted copies), and factorise numerically per call.
 *
 * A row of W on bodies a and b is nonzero only on the DOFs of their root paths, and L^-1
 * keeps it there: Y = L^-1 P W is stored on those supports, S = Y^T D^-1 Y is accumulated
 * DOF by DOF from the rows touching each DOF, and qdd = P^T L^-T D^-1 (L^-1 P r + Y lambda). */
#include <math.h>
#include <string.h>

#include "constraints_internal.h"

/* the body whose joint owns each DOF, found by walking */
static int dof_body(const mbd_model *m, int dof)
{
    for (int i = 0; i < m->nbody; i++)
        if (dof >= m->body[i].vadr && dof < m->body[i].vadr + m->body[i].nv)
            return i;
    return -1;
}

static int find_row(const int *rows, int lo, int hi, int row)
{
    while (lo < hi) {
        int mid = lo + (hi - lo) / 2;
        if (rows[mid] < row)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

void mbd__css_release(mbd_constraints *cs)
{
    if (cs->chol_started) {
        if (cs->L)
            cholmod_free_factor(&cs->L, &cs->cc);
        if (cs->A)
            cholmod_free_sparse(&cs->A, &cs->cc);
        cholmod_finish(&cs->cc);
        cs->chol_started = 0;
    }
    cs->A = NULL;
    cs->L = NULL;
    mbd__free(cs->crba_pos);
    mbd__free(cs->ysup_ptr);
    mbd__free(cs->yval);
    mbd__free(cs->yrow_ptr);
    mbd__free(cs->yrow_col);
    mbd__free(cs->yrow_idx);
    mbd__free(cs->zp);
    cs->crba_pos = cs->ysup_ptr = cs->yrow_ptr = cs->yrow_col = cs->yrow_idx = NULL;
    cs->yval = cs->zp = NULL;
}

int mbd__css_prepare(mbd_constraints *cs)
{
    static const char *fn = "mbd_constraints_prepare";
    const mbd_model *m = cs->model;
    const int nv = cs->nv, nrow = cs->m;
    if (nv == 0)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: the sparse solver needs nv > 0", fn);
    const long nnz = mbd__cs_tree_nnz(m);
    if (nnz > 0x7fffffffL)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: mass matrix too large for int indices", fn);

    if (!cholmod_start(&cs->cc))
        return mbd__fail(MBD_ERR_NOMEM, "%s: cholmod_start failed", fn);
    cs->chol_started = 1;
    cs->cc.print = 0;               /* the library never prints */
    cs->cc.error_handler = NULL;
    cs->cc.nmethods = 1;
    cs->cc.method[0].ordering = CHOLMOD_NATURAL;
    cs->cc.postorder = 0;
    cs->cc.supernodal = CHOLMOD_SIMPLICIAL;
    cs->cc.final_ll = 0;

    int rc = MBD_OK;
    int *owner = mbd__alloc((size_t)nv * sizeof *owner);
    int *next = mbd__calloc((size_t)nv + 1, sizeof *next);
    cs->zp = mbd__calloc((size_t)nv, sizeof *cs->zp);
    cs->crba_pos = mbd__alloc((size_t)nnz * sizeof *cs->crba_pos);
    cs->A = cholmod_allocate_sparse((size_t)nv, (size_t)nv, (size_t)nnz, 1, 1, 1, CHOLMOD_REAL,
                                    &cs->cc);
    if (!owner || !next || !cs->zp || !cs->crba_pos || !cs->A) {
        rc = mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
        goto done;
    }
    for (int i = 0; i < nv; i++)
        owner[i] = dof_body(m, i);

    /* column p(J) of the upper triangle holds rows p(I), I >= J related to J */
    int *Ap = cs->A->p, *Ai = cs->A->i;
    for (int I = 0; I < nv; I++) {
        const mbd_body *b = &m->body[owner[I]];
        next[nv - 1 - I]++;          /* J = I .. vadr within the body, counted below */
        for (int J = b->vadr; J < I; J++)
            next[nv - 1 - J]++;
        for (int j = b->parent; j >= 0; j = m->body[j].parent)
            for (int k = 0; k < m->body[j].nv; k++)
                next[nv - 1 - (m->body[j].vadr + k)]++;
    }
    Ap[0] = 0;
    for (int c = 0; c < nv; c++)
        Ap[c + 1] = Ap[c] + next[c];
    for (int c = 0; c < nv; c++)
        next[c] = Ap[c];
    for (int I = nv - 1; I >= 0; I--) {      /* p(I) ascending: sorted columns */
        const mbd_body *b = &m->body[owner[I]];
        const int row = nv - 1 - I;
        for (int J = b->vadr; J <= I; J++)
            Ai[next[nv - 1 - J]++] = row;
        for (int j = b->parent; j >= 0; j = m->body[j].parent)
            for (int k = 0; k < m->body[j].nv; k++)
                Ai[next[nv - 1 - (m->body[j].vadr + k)]++] = row;
    }

    /* where each CRBA product lands, in the order mbd__css_schur computes them */
    long t = 0;
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        for (int j = i; j >= 0 && b->nv > 0; j = m->body[j].parent)
            for (int r = 0; r < m->body[j].nv; r++)
                for (int k = (j == i ? r : 0); k < b->nv; k++) {
                    int I = b->vadr + k, J = m->body[j].vadr + r;
                    int col = nv - 1 - J, row = nv - 1 - I;
                    cs->crba_pos[t++] = find_row(Ai, Ap[col], Ap[col + 1], row);
                }
    }

    /* symbolic analysis, then one factorisation of the identity so that CHOLMOD allocates
     * its numeric factor and workspace here rather than in the first solve */
    cs->L = cholmod_analyze(cs->A, &cs->cc);
    if (!cs->L) {
        rc = mbd__fail(MBD_ERR_NOMEM, "%s: cholmod_analyze failed (status %d)", fn,
                       cs->cc.status);
        goto done;
    }
    double *Ax = cs->A->x;
    memset(Ax, 0, (size_t)nnz * sizeof *Ax);
    for (int c = 0; c < nv; c++)
        Ax[Ap[c + 1] - 1] = 1.0;
    if (!cholmod_factorize(cs->A, cs->L, &cs->cc) || cs->L->is_super || cs->L->is_ll) {
        rc = mbd__fail(MBD_ERR_NOMEM, "%s: cholmod_factorize failed (status %d)", fn,
                       cs->cc.status);
        goto done;
    }
    {
        const int *Lnz = cs->L->nz;
        long lnz = 0;
        for (int c = 0; c < nv; c++)
            lnz += Lnz[c];
        if (lnz != nnz) {       /* cannot happen for a tree; guards the numbering */
            rc = mbd__fail(MBD_ERR_ARGUMENT, "%s: factor has fill-in (%ld vs %ld)", fn, lnz,
                           nnz);
            goto done;
        }
    }

    /* supports of Y's columns and, per permuted DOF, the rows touching it */
    cs->ysup_ptr = mbd__alloc(((size_t)nrow + 1) * sizeof *cs->ysup_ptr);
    if (!cs->ysup_ptr) {
        rc = mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
        goto done;
    }
    long ny = 0;
    cs->ysup_ptr[0] = 0;
    for (int gi = 0; gi < cs->ng; gi++)
        for (int r = 0; r < cs->g[gi].nrows; r++) {
            ny += cs->g[gi].nsupport;
            if (ny > 0x7fffffffL) {
                rc = mbd__fail(MBD_ERR_ARGUMENT, "%s: too many constraint entries", fn);
                goto done;
            }
            cs->ysup_ptr[cs->g[gi].row0 + r + 1] = (int)ny;
        }
    cs->yval = mbd__calloc((size_t)(ny > 0 ? ny : 1), sizeof *cs->yval);
    cs->yrow_ptr = mbd__calloc((size_t)nv + 1, sizeof *cs->yrow_ptr);
    cs->yrow_col = mbd__alloc((size_t)(ny > 0 ? ny : 1) * sizeof *cs->yrow_col);
    cs->yrow_idx = mbd__alloc((size_t)(ny > 0 ? ny : 1) * sizeof *cs->yrow_idx);
    if (!cs->yval || !cs->yrow_ptr || !cs->yrow_col || !cs->yrow_idx) {
        rc = mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
        goto done;
    }
    memset(next, 0, ((size_t)nv + 1) * sizeof *next);
    for (int gi = 0; gi < cs->ng; gi++)
        for (int s = 0; s < cs->g[gi].nsupport; s++)
            next[nv - 1 - cs->g[gi].support[s]] += cs->g[gi].nrows;
    cs->yrow_ptr[0] = 0;
    for (int k = 0; k < nv; k++)
        cs->yrow_ptr[k + 1] = cs->yrow_ptr[k] + next[k];
    for (int k = 0; k < nv; k++)
        next[k] = cs->yrow_ptr[k];
    for (int gi = 0; gi < cs->ng; gi++) {     /* rows ascending within each DOF's list */
        const mbd__cgroup *g = &cs->g[gi];
        for (int r = 0; r < g->nrows; r++)
            for (int s = 0; s < g->nsupport; s++) {
                int k = nv - 1 - g->support[s];
                cs->yrow_col[next[k]] = g->row0 + r;
                cs->yrow_idx[next[k]] = cs->ysup_ptr[g->row0 + r] + s;
                next[k]++;
            }
    }
done:
    mbd__free(owner);
    mbd__free(next);
    if (rc)
        mbd__css_release(cs);
    return rc;
}

/* M's tree-pattern entries straight into A->x (CRBA, RBDA Table 6.2, upper triangle only). */
static void assemble_mass(mbd_constraints *cs, mbd_data *d)
{
    const mbd_model *m = cs->model;
    double *Ax = cs->A->x;
    mbd__composite_inertias(m, d);
    long t = 0;
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        const int ni = b->nv;
        if (ni == 0)
            continue;
        double *F = d->F;
        for (int k = 0; k < ni; k++)
            mbd__inertia_apply(F + 6 * k, &d->Ic[i], d->S + 6 * (b->vadr + k));
        for (int j = i;;) {
            const double *Sj = d->S + 6 * m->body[j].vadr;
            const int nj = m->body[j].nv;
            for (int r = 0; r < nj; r++)
                for (int k = (j == i ? r : 0); k < ni; k++) {
                    const double *s = Sj + 6 * r, *f = F + 6 * k;
                    double arm = j == i && k == r && m->armature ? m->armature[b->vadr + k] : 0.0;
                    Ax[cs->crba_pos[t++]] = s[0] * f[0] + s[1] * f[1] + s[2] * f[2]
                                          + s[3] * f[3] + s[4] * f[4] + s[5] * f[5] + arm;
                }
            int p = m->body[j].parent;
            if (p < 0)
                break;
            for (int k = 0; k < ni; k++)
                mbd__xform_force_inv(F + 6 * k, &d->X[j], F + 6 * k);
            j = p;
        }
    }
}

int mbd__css_schur(mbd_constraints *cs, mbd_data *data, double t, const double *q,
                   const double *qd)
{
    const mbd_model *model = cs->model;
    const int nv = cs->nv, m = cs->m;
    int rc = mbd_kinematics(model, data, q, qd, NULL);
    if (rc)
        return rc;
    assemble_mass(cs, data);
    if (!cholmod_factorize(cs->A, cs->L, &cs->cc))
        return mbd__fail(MBD_ERR_NOMEM, "mbd_constraints_solve: cholmod_factorize failed "
                         "(status %d)", cs->cc.status);
    const int *Lp = cs->L->p, *Li = cs->L->i, *Lnz = cs->L->nz;
    const double *Lx = cs->L->x;
    if (cs->cc.status == CHOLMOD_NOT_POSDEF || cs->L->minor < (size_t)nv)
        return mbd__fail(MBD_ERR_SINGULAR, "mbd_constraints_solve: M is not positive definite");
    for (int k = 0; k < nv; k++)
        if (!(Lx[Lp[k]] > 0.0))
            return mbd__fail(MBD_ERR_SINGULAR,
                             "mbd_constraints_solve: M is not positive definite");

    /* rows of W gathered on their supports, then Y = L^-1 P W on each support */
    double *zp = cs->zp;
    for (int gi = 0; gi < cs->ng; gi++) {
        const mbd__cgroup *g = &cs->g[gi];
        double wb[6], ve[6], pe[6];
        rc = mbd__cs_eval_group(cs, data, g, t, q, qd, cs->wrow, wb, ve, pe);
        for (int r = 0; r < g->nrows; r++) {
            const int row = g->row0 + r;
            double *w = cs->wrow + (size_t)r * nv;
            double *y = cs->yval + cs->ysup_ptr[row];
            for (int s = 0; s < g->nsupport; s++) {
                y[s] = w[g->support[s]];
                w[g->support[s]] = 0.0;
            }
            cs->wbar[row] = mbd__cs_rhs(cs, wb[r], ve[r], pe[r]);
            if (rc)
                continue;
            for (int s = 0; s < g->nsupport; s++)
                zp[nv - 1 - g->support[s]] = y[s];
            for (int s = 0; s < g->nsupport; s++) {   /* ascending permuted order */
                const int k = nv - 1 - g->support[s];
                const double yk = zp[k];
                if (yk == 0.0)
                    continue;
                for (int e = Lp[k] + 1; e < Lp[k] + Lnz[k]; e++)
                    zp[Li[e]] -= Lx[e] * yk;
            }
            for (int s = 0; s < g->nsupport; s++) {
                const int k = nv - 1 - g->support[s];
                y[s] = zp[k];
                zp[k] = 0.0;
            }
        }
        if (rc)
            return rc;
    }

    /* z = L^-1 P r */
    double *z = cs->z;
    for (int i = 0; i < nv; i++)
        z[nv - 1 - i] = cs->r[i];
    for (int k = 0; k < nv; k++) {
        const double zk = z[k];
        if (zk == 0.0)
            continue;
        for (int e = Lp[k] + 1; e < Lp[k] + Lnz[k]; e++)
            z[Li[e]] -= Lx[e] * zk;
    }

    /* S = Y^T D^-1 Y and g = Y^T D^-1 z + w_bar, one DOF at a time */
    memset(cs->S, 0, (size_t)m * (size_t)m * sizeof *cs->S);
    for (int i = 0; i < m; i++)
        cs->gvec[i] = cs->wbar[i];
    for (int k = 0; k < nv; k++) {
        const double dinv = 1.0 / Lx[Lp[k]];
        const int b0 = cs->yrow_ptr[k], b1 = cs->yrow_ptr[k + 1];
        const double zk = z[k] * dinv;
        for (int a = b0; a < b1; a++) {
            const int ra = cs->yrow_col[a];
            const double ya = cs->yval[cs->yrow_idx[a]];
            if (ya == 0.0)
                continue;
            cs->gvec[ra] += ya * zk;
            const double yad = ya * dinv;
            double *Srow = cs->S + (size_t)ra * m;
            for (int b = b0; b <= a; b++)
                Srow[cs->yrow_col[b]] += yad * cs->yval[cs->yrow_idx[b]];
        }
    }
    for (int i = 0; i < m; i++)
        for (int j = 0; j < i; j++)
            cs->S[(size_t)j * m + i] = cs->S[(size_t)i * m + j];
    return MBD_OK;
}

void mbd__css_finish(mbd_constraints *cs, double *qdd)
{
    const int nv = cs->nv;
    const int *Lp = cs->L->p, *Li = cs->L->i, *Lnz = cs->L->nz;
    const double *Lx = cs->L->x;
    double *x = cs->zp;
    memcpy(x, cs->z, (size_t)nv * sizeof *x);
    for (int gi = 0; gi < cs->ng; gi++) {
        const mbd__cgroup *g = &cs->g[gi];
        for (int r = 0; r < g->nrows; r++) {
            const double l = cs->lam[g->row0 + r];
            if (l == 0.0)
                continue;
            const double *y = cs->yval + cs->ysup_ptr[g->row0 + r];
            for (int s = 0; s < g->nsupport; s++)
                x[nv - 1 - g->support[s]] += y[s] * l;
        }
    }
    for (int k = 0; k < nv; k++)
        x[k] /= Lx[Lp[k]];
    for (int k = nv - 1; k >= 0; k--) {
        double s = x[k];
        for (int e = Lp[k] + 1; e < Lp[k] + Lnz[k]; e++)
            s -= Lx[e] * x[Li[e]];
        x[k] = s;
    }
    for (int i = 0; i < nv; i++)
        qdd[i] = x[nv - 1 - i];
    memset(x, 0, (size_t)nv * sizeof *x);
}
