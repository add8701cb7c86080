/* constraints.c - constraint sets: building rows, evaluating W, w~, w_bar and the
 * position errors, and the step both solvers share: the Schur complement
 * S lambda = -g factorised by diagonally pivoted Cholesky, which finds dependent rows. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "mimic.h"
#include "constraints_internal.h"

/* below this many DOFs the dense solver is faster (bench_constraints measures it) */
#define MBD__SPARSE_MIN_NV 20
#define MBD__SPARSE_MAX_DENSITY 0.3

mbd_constraints *mbd_constraints_create(const mbd_model *model)
{
    if (!model) {
        mbd__fail(MBD_ERR_NULL, "mbd_constraints_create: model is NULL");
        return NULL;
    }
    if (!model->finalized) {
        mbd__fail(MBD_ERR_MISUSE, "mbd_constraints_create: model not finalised");
        return NULL;
    }
    if (model->mimic) {
        mbd__mimic_unsupported("mbd_constraints_create");
        return NULL;
    }
    mbd_constraints *cs = mbd__calloc(1, sizeof *cs);
    if (!cs) {
        mbd__fail(MBD_ERR_NOMEM, "mbd_constraints_create: out of memory");
        return NULL;
    }
    cs->model = model;
    cs->nv = model->nv;
    cs->rank_tol = 1e-10;
    size_t nv = (size_t)(model->nv > 0 ? model->nv : 1);
    cs->r = mbd__calloc(nv, sizeof *cs->r);
    cs->z = mbd__calloc(nv, sizeof *cs->z);
    cs->wrow = mbd__calloc(6 * nv, sizeof *cs->wrow);
    cs->zero = mbd__calloc(nv, sizeof *cs->zero);
    if (!cs->r || !cs->z || !cs->wrow || !cs->zero) {
        mbd_constraints_free(cs);
        mbd__fail(MBD_ERR_NOMEM, "mbd_constraints_create: out of memory");
        return NULL;
    }
    return cs;
}

static void release_workspace(mbd_constraints *cs)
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

void mbd_constraints_free(mbd_constraints *cs)
{
    if (!cs)
        return;
    release_workspace(cs);
    for (int i = 0; i < cs->ng; i++) {
        mbd__free(cs->g[i].support);
        mbd__free(cs->g[i].wconst);
    }
    mbd__free(cs->g);
    mbd__free(cs->r);
    mbd__free(cs->z);
    mbd__free(cs->wrow);
    mbd__free(cs->zero);
    mbd__free(cs);
}

int mbd_constraints_row_count(const mbd_constraints *cs)
{
    return cs ? cs->m : 0;
}

/* ---- building ---- */

/* DOFs of the bodies on the paths from a and b (either may be MBD_WORLD) to the root, in
 * descending order: exactly the entries L^-1 of a vector on them can reach. */
static int chain_support(const mbd_model *m, int a, int b, int **out, int *n)
{
    unsigned char *mark = mbd__calloc((size_t)(m->nv > 0 ? m->nv : 1), 1);
    if (!mark)
        return MBD_ERR_NOMEM;
    int cnt = 0;
    int ends[2] = { a, b };
    for (int e = 0; e < 2; e++)
        for (int j = ends[e]; j >= 0; j = m->body[j].parent)
            for (int k = 0; k < m->body[j].nv; k++)
                if (!mark[m->body[j].vadr + k]) {
                    mark[m->body[j].vadr + k] = 1;
                    cnt++;
                }
    int *s = mbd__alloc((size_t)(cnt > 0 ? cnt : 1) * sizeof *s);
    if (!s) {
        mbd__free(mark);
        return MBD_ERR_NOMEM;
    }
    int c = 0;
    for (int i = m->nv - 1; i >= 0; i--)
        if (mark[i])
            s[c++] = i;
    mbd__free(mark);
    *out = s;
    *n = cnt;
    return MBD_OK;
}

static int all_support(const mbd_model *m, int **out, int *n)
{
    int *s = mbd__alloc((size_t)(m->nv > 0 ? m->nv : 1) * sizeof *s);
    if (!s)
        return MBD_ERR_NOMEM;
    for (int i = 0; i < m->nv; i++)
        s[i] = m->nv - 1 - i;
    *out = s;
    *n = m->nv;
    return MBD_OK;
}

static mbd__cgroup *new_group(mbd_constraints *cs, int nrows, const char *fn)
{
    if (cs->ng == cs->gcap) {
        int cap = cs->gcap ? 2 * cs->gcap : 8;
        mbd__cgroup *g = mbd__realloc(cs->g, (size_t)cap * sizeof *g);
        if (!g) {
            mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
            return NULL;
        }
        cs->g = g;
        cs->gcap = cap;
    }
    mbd__cgroup *g = &cs->g[cs->ng];
    memset(g, 0, sizeof *g);
    g->row0 = cs->m;
    g->nrows = nrows;
    g->qidx = -1;
    return g;
}

/* Commits the group new_group returned: counts its rows, drops the workspace. */
static int commit_group(mbd_constraints *cs, int *row)
{
    mbd__cgroup *g = &cs->g[cs->ng];
    if (row)
        *row = g->row0;
    cs->ng++;
    cs->m += g->nrows;
    release_workspace(cs);
    return MBD_OK;
}

int mbd_constraints_add_prescribed(mbd_constraints *cs, int dof, mbd_time_function fn,
                                   void *ctx, int *row)
{
    static const char *fn_name = "mbd_constraints_add_prescribed";
    if (!cs)
        return mbd__fail(MBD_ERR_NULL, "%s: constraint set is NULL", fn_name);
    const mbd_model *m = cs->model;
    if (dof < 0 || dof >= m->nv)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: DOF %d out of range (nv = %d)", fn_name, dof,
                         m->nv);
    int body = -1;
    for (int i = 0; i < m->nbody; i++)
        if (dof >= m->body[i].vadr && dof < m->body[i].vadr + m->body[i].nv)
            body = i;
    mbd__cgroup *g = new_group(cs, 1, fn_name);
    if (!g)
        return MBD_ERR_NOMEM;
    g->kind = MBD__ROW_PRESCRIBED;
    g->dof = dof;
    g->tfn = fn;
    g->ctx = ctx;
    const mbd_body *b = &m->body[body];
    g->qidx = b->type == MBD_JOINT_FREE ? -1 : b->qadr + (dof - b->vadr);
    if (chain_support(m, body, MBD_WORLD, &g->support, &g->nsupport))
        return mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn_name);
    return commit_group(cs, row);
}

mbd_loop_def mbd_loop_default(void)
{
    mbd_loop_def d;
    memset(&d, 0, sizeof d);
    d.body_a = 0;
    d.body_b = MBD_WORLD;
    d.rows = MBD_LOOP_POINT;
    return d;
}

int mbd_constraints_add_loop(mbd_constraints *cs, const mbd_loop_def *def, int *row)
{
    static const char *fn = "mbd_constraints_add_loop";
    if (!cs || !def)
        return mbd__fail(MBD_ERR_NULL, "%s: NULL argument", fn);
    const mbd_model *m = cs->model;
    if (def->body_a < 0 || def->body_a >= m->nbody)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: body_a %d out of range", fn, def->body_a);
    if (def->body_b < MBD_WORLD || def->body_b >= m->nbody)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: body_b %d out of range", fn, def->body_b);
    if (def->body_a == def->body_b)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: both frames on body %d", fn, def->body_a);
    if (def->rows == 0 || (def->rows & ~63u))
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: rows mask 0x%x invalid", fn, def->rows);
    if (mbd__find_nonfinite(def->pos_a, 3) >= 0 || mbd__find_nonfinite(def->pos_b, 3) >= 0
        || mbd__find_nonfinite(def->tait_bryan_a, 3) >= 0
        || mbd__find_nonfinite(def->tait_bryan_b, 3) >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "%s: non-finite frame", fn);
    int n = 0;
    int axis[6];
    for (int k = 0; k < 6; k++)
        if (def->rows & (1u << k))
            axis[n++] = k;
    mbd__cgroup *g = new_group(cs, n, fn);
    if (!g)
        return MBD_ERR_NOMEM;
    g->kind = MBD__ROW_LOOP;
    g->body_a = def->body_a;
    g->body_b = def->body_b;
    memcpy(g->axis, axis, sizeof axis);
    mbd_rotation_from_tait_bryan(g->Ra, def->tait_bryan_a);
    mbd_rotation_from_tait_bryan(g->Rb, def->tait_bryan_b);
    memcpy(g->pa, def->pos_a, sizeof g->pa);
    memcpy(g->pb, def->pos_b, sizeof g->pb);
    if (chain_support(m, def->body_a, def->body_b, &g->support, &g->nsupport))
        return mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
    return commit_group(cs, row);
}

int mbd_constraints_add_row_function(mbd_constraints *cs, mbd_row_function rfn, void *ctx,
                                     int *row)
{
    static const char *fn = "mbd_constraints_add_row_function";
    if (!cs || !rfn)
        return mbd__fail(MBD_ERR_NULL, "%s: NULL argument", fn);
    mbd__cgroup *g = new_group(cs, 1, fn);
    if (!g)
        return MBD_ERR_NOMEM;
    g->kind = MBD__ROW_USER;
    g->rfn = rfn;
    g->ctx = ctx;
    if (all_support(cs->model, &g->support, &g->nsupport))
        return mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
    return commit_group(cs, row);
}

static int check_row_values(const mbd_model *m, const double *w, double wt, double wb,
                            const char *fn)
{
    if (!w)
        return mbd__fail(MBD_ERR_NULL, "%s: w is NULL", fn);
    if (mbd__find_nonfinite(w, m->nv) >= 0 || !isfinite(wt) || !isfinite(wb))
        return mbd__fail(MBD_ERR_NONFINITE, "%s: non-finite row value", fn);
    return MBD_OK;
}

int mbd_constraints_add_row(mbd_constraints *cs, const double *w, double w_tilde,
                            double w_bar, int *row)
{
    static const char *fn = "mbd_constraints_add_row";
    if (!cs)
        return mbd__fail(MBD_ERR_NULL, "%s: constraint set is NULL", fn);
    int rc = check_row_values(cs->model, w, w_tilde, w_bar, fn);
    if (rc)
        return rc;
    mbd__cgroup *g = new_group(cs, 1, fn);
    if (!g)
        return MBD_ERR_NOMEM;
    g->kind = MBD__ROW_CONST;
    g->wconst = mbd__alloc((size_t)(cs->nv > 0 ? cs->nv : 1) * sizeof *g->wconst);
    if (!g->wconst || all_support(cs->model, &g->support, &g->nsupport)) {
        mbd__free(g->wconst);
        return mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
    }
    memcpy(g->wconst, w, (size_t)cs->nv * sizeof *w);
    g->wt = w_tilde;
    g->wb = w_bar;
    return commit_group(cs, row);
}

int mbd_constraints_set_row(mbd_constraints *cs, int row, const double *w, double w_tilde,
                            double w_bar)
{
    static const char *fn = "mbd_constraints_set_row";
    if (!cs)
        return mbd__fail(MBD_ERR_NULL, "%s: constraint set is NULL", fn);
    int rc = check_row_values(cs->model, w, w_tilde, w_bar, fn);
    if (rc)
        return rc;
    for (int i = 0; i < cs->ng; i++) {
        mbd__cgroup *g = &cs->g[i];
        if (g->row0 == row && g->kind == MBD__ROW_CONST) {
            memcpy(g->wconst, w, (size_t)cs->nv * sizeof *w);
            g->wt = w_tilde;
            g->wb = w_bar;
            return MBD_OK;
        }
    }
    return mbd__fail(MBD_ERR_ARGUMENT, "%s: row %d is not a constant row", fn, row);
}

/* ---- options ---- */

int mbd_constraints_set_solver(mbd_constraints *cs, mbd_solver solver)
{
    if (!cs)
        return mbd__fail(MBD_ERR_NULL, "mbd_constraints_set_solver: NULL");
    if (solver != MBD_SOLVER_AUTO && solver != MBD_SOLVER_DENSE && solver != MBD_SOLVER_SPARSE)
        return mbd__fail(MBD_ERR_ARGUMENT, "mbd_constraints_set_solver: unknown solver %d",
                         (int)solver);
    if (solver != cs->solver) {
        cs->solver = solver;
        release_workspace(cs);
    }
    return MBD_OK;
}

mbd_solver mbd_constraints_solver(const mbd_constraints *cs)
{
    return cs ? (cs->prepared ? cs->used : cs->solver) : MBD_SOLVER_AUTO;
}

int mbd_constraints_set_baumgarte(mbd_constraints *cs, double alpha, double beta)
{
    if (!cs)
        return mbd__fail(MBD_ERR_NULL, "mbd_constraints_set_baumgarte: NULL");
    if (!isfinite(alpha) || !isfinite(beta) || alpha < 0 || beta < 0)
        return mbd__fail(MBD_ERR_ARGUMENT,
                         "mbd_constraints_set_baumgarte: alpha and beta must be finite, >= 0");
    cs->alpha = alpha;
    cs->beta = beta;
    return MBD_OK;
}

int mbd_constraints_set_rank_tolerance(mbd_constraints *cs, double tol)
{
    if (!cs)
        return mbd__fail(MBD_ERR_NULL, "mbd_constraints_set_rank_tolerance: NULL");
    if (!isfinite(tol) || tol <= 0 || tol >= 1)
        return mbd__fail(MBD_ERR_ARGUMENT, "mbd_constraints_set_rank_tolerance: need 0 < tol < 1");
    cs->rank_tol = tol;
    return MBD_OK;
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
        release_workspace(cs);
        return rc;
    }
    cs->rank = cs->m;
    cs->ndep = 0;
    cs->prepared = 1;
    return MBD_OK;
}

/* ---- rows ---- */

static void world_frame(const mbd_data *d, int body, const double Rl[9], const double pl[3],
                        double R[9], double p[3])
{
    if (body < 0) {
        memcpy(R, Rl, 9 * sizeof *R);
        memcpy(p, pl, 3 * sizeof *p);
        return;
    }
    mbd__mat3_mul(R, d->R0[body], Rl);
    mbd__mat3_vec(p, d->R0[body], pl);
    for (int k = 0; k < 3; k++)
        p[k] += d->p0[body][k];
}

/* Velocity state of a body at a world point X: omega and the velocity of X (world axes),
 * the bias angular acceleration and the bias acceleration of X (qdd = 0). Zero for the world. */
static void body_point_state(const mbd_model *m, mbd_data *d, int body, const double X[3],
                             double w[3], double vX[3], double al[3], double aX[3])
{
    if (body < 0) {
        memset(w, 0, 3 * sizeof *w);
        memset(vX, 0, 3 * sizeof *vX);
        memset(al, 0, 3 * sizeof *al);
        memset(aX, 0, 3 * sizeof *aX);
        return;
    }
    double P[3], t[3], v6[6], a6[6];
    for (int k = 0; k < 3; k++)
        t[k] = X[k] - d->p0[body][k];
    mbd__mat3t_vec(P, d->R0[body], t);   /* X in body coordinates */
    mbd_body_velocity(m, d, body, MBD_AXES_WORLD, v6);
    mbd_body_acceleration(m, d, body, MBD_AXES_WORLD, a6);
    memcpy(w, v6, 3 * sizeof *w);
    memcpy(al, a6, 3 * sizeof *al);
    mbd_point_velocity(m, d, body, P, MBD_AXES_WORLD, vX);
    mbd_point_acceleration(m, d, body, P, MBD_AXES_WORLD, aX);
}

/* Adds sign * (the Jacobian of body's chain) to the rows of a loop group: rotation rows get
 * u . omega_j, translation rows u . v_j(X) + (u x e) . omega_j (the latter for body a only). */
static void add_chain(const mbd_model *m, const mbd_data *d, const mbd__cgroup *g, int body,
                      double sign, const double X[3], const double U[6][3],
                      const double UxE[6][3], int with_uxe, double *wrows, int nv)
{
    for (int j = body; j >= 0; j = m->body[j].parent) {
        const mbd_body *b = &m->body[j];
        const double *S = d->S + 6 * b->vadr;
        for (int k = 0; k < b->nv; k++) {
            double om[3], vo[3], rX[3], vX[3];
            mbd__mat3_vec(om, d->R0[j], S + 6 * k);
            mbd__mat3_vec(vo, d->R0[j], S + 6 * k + 3);
            for (int c = 0; c < 3; c++)
                rX[c] = X[c] - d->p0[j][c];
            mbd__cross3(vX, om, rX);
            for (int c = 0; c < 3; c++)
                vX[c] += vo[c];
            const int col = b->vadr + k;
            for (int r = 0; r < g->nrows; r++) {
                double val;
                if (g->axis[r] < 3) {
                    val = mbd__dot3(U[r], om);
                } else {
                    val = mbd__dot3(U[r], vX);
                    if (with_uxe)
                        val += mbd__dot3(UxE[r], om);
                }
                wrows[(size_t)r * nv + col] += sign * val;
            }
        }
    }
}

void mbd__cs_clear_rows(mbd_constraints *cs, const mbd__cgroup *g)
{
    const int nv = cs->nv;
    for (int r = 0; r < g->nrows; r++) {
        double *w = cs->wrow + (size_t)r * nv;
        if (g->kind == MBD__ROW_USER || g->kind == MBD__ROW_CONST)
            memset(w, 0, (size_t)nv * sizeof *w);
        else
            for (int s = 0; s < g->nsupport; s++)
                w[g->support[s]] = 0.0;
    }
}

int mbd__cs_eval_group(mbd_constraints *cs, mbd_data *d, const mbd__cgroup *g, double t,
                       const double *q, const double *qd, double *wrows, double *wbar,
                       double *verr, double *perr)
{
    const mbd_model *m = cs->model;
    const int nv = cs->nv;
    switch (g->kind) {
    case MBD__ROW_PRESCRIBED: {
        double u[3] = { 0, 0, 0 };
        if (g->tfn)
            g->tfn(t, g->ctx, u);
        if (!isfinite(u[0]) || !isfinite(u[1]) || !isfinite(u[2]))
            return mbd__fail(MBD_ERR_NONFINITE, "constraints: time function of row %d gave a "
                             "non-finite value", g->row0);
        wrows[g->dof] = 1.0;
        *wbar = -u[2];
        *verr = (qd ? qd[g->dof] : 0.0) - u[1];
        *perr = g->qidx >= 0 ? q[g->qidx] - u[0] : 0.0;
        return MBD_OK;
    }
    case MBD__ROW_LOOP: {
        double RA[9], pA[3], RB[9], pB[3];
        world_frame(d, g->body_a, g->Ra, g->pa, RA, pA);
        world_frame(d, g->body_b, g->Rb, g->pb, RB, pB);
        double wa[3], vA[3], ala[3], aA[3], wb[3], vB[3], alb[3], aB[3];
        body_point_state(m, d, g->body_a, pA, wa, vA, ala, aA);
        body_point_state(m, d, g->body_b, pB, wb, vB, alb, aB);
        double e[3], dv[3], dw[3], da[3], dal[3];
        for (int k = 0; k < 3; k++) {
            e[k] = pA[k] - pB[k];
            dv[k] = vA[k] - vB[k];
            dw[k] = wa[k] - wb[k];
            da[k] = aA[k] - aB[k];
            dal[k] = ala[k] - alb[k];
        }
        /* rotation error: vee(R_A R_B^T - R_B R_A^T) / 2, world axes */
        double Rr[9], phi[3];
        mbd__mat3_mul_t(Rr, RA, RB);
        phi[0] = 0.5 * (Rr[7] - Rr[5]);
        phi[1] = 0.5 * (Rr[2] - Rr[6]);
        phi[2] = 0.5 * (Rr[3] - Rr[1]);
        double U[6][3], UxE[6][3];
        for (int r = 0; r < g->nrows; r++) {
            int ax = g->axis[r] % 3;
            double *u = U[r];
            u[0] = RA[ax];
            u[1] = RA[3 + ax];
            u[2] = RA[6 + ax];
            double wu[3], wwu[3], alu[3];
            mbd__cross3(wu, wa, u);
            mbd__cross3(UxE[r], u, e);
            if (g->axis[r] < 3) {
                verr[r] = mbd__dot3(u, dw);
                wbar[r] = mbd__dot3(u, dal) + mbd__dot3(wu, dw);
                perr[r] = mbd__dot3(u, phi);
            } else {
                mbd__cross3(wwu, wa, wu);
                mbd__cross3(alu, ala, u);
                verr[r] = mbd__dot3(u, dv) + mbd__dot3(wu, e);
                wbar[r] = mbd__dot3(u, da) + 2.0 * mbd__dot3(wu, dv)
                        + mbd__dot3(alu, e) + mbd__dot3(wwu, e);
                perr[r] = mbd__dot3(u, e);
            }
        }
        add_chain(m, d, g, g->body_a, 1.0, pA, (const double (*)[3])U,
                  (const double (*)[3])UxE, 1, wrows, nv);
        if (g->body_b >= 0)
            add_chain(m, d, g, g->body_b, -1.0, pB, (const double (*)[3])U,
                      (const double (*)[3])UxE, 0, wrows, nv);
        return MBD_OK;
    }
    case MBD__ROW_USER: {
        double wt = 0, wb = 0, c = 0;
        int rc = g->rfn(m, t, q, qd ? qd : cs->zero, g->ctx, wrows, &wt, &wb, &c);
        if (rc < 0)
            return mbd__fail(MBD_ERR_ARGUMENT, "constraints: row function of row %d failed (%d)",
                             g->row0, rc);
        if (mbd__find_nonfinite(wrows, nv) >= 0 || !isfinite(wt) || !isfinite(wb)
            || !isfinite(c))
            return mbd__fail(MBD_ERR_NONFINITE, "constraints: row function of row %d gave a "
                             "non-finite value", g->row0);
        double v = wt;
        if (qd)
            for (int k = 0; k < nv; k++)
                v += wrows[k] * qd[k];
        *wbar = wb;
        *verr = v;
        *perr = c;
        return MBD_OK;
    }
    case MBD__ROW_CONST: {
        memcpy(wrows, g->wconst, (size_t)nv * sizeof *wrows);
        double v = g->wt;
        if (qd)
            for (int k = 0; k < nv; k++)
                v += wrows[k] * qd[k];
        *wbar = g->wb;
        *verr = v;
        *perr = 0.0;
        return MBD_OK;
    }
    }
    return mbd__fail(MBD_ERR_ARGUMENT, "constraints: unknown row kind");
}

int mbd_constraints_evaluate(mbd_constraints *cs, mbd_data *data, double t, const double *q,
                             const double *qd, double *Wt, double *velocity_error,
                             double *position_error)
{
    static const char *fn = "mbd_constraints_evaluate";
    if (!cs)
        return mbd__fail(MBD_ERR_NULL, "%s: constraint set is NULL", fn);
    int rc = mbd__check_call(cs->model, data, fn);
    if (!rc)
        rc = mbd__check_state(cs->model, q, qd, NULL, fn);
    if (!rc && !isfinite(t))
        rc = mbd__fail(MBD_ERR_NONFINITE, "%s: t is not finite", fn);
    if (!rc)
        rc = mbd_constraints_prepare(cs);
    if (!rc)
        rc = mbd_kinematics(cs->model, data, q, qd, NULL);
    if (rc)
        return rc;
    const int nv = cs->nv;
    for (int i = 0; i < cs->ng; i++) {
        const mbd__cgroup *g = &cs->g[i];
        double wb[6], ve[6], pe[6];
        rc = mbd__cs_eval_group(cs, data, g, t, q, qd, cs->wrow, wb, ve, pe);
        for (int r = 0; r < g->nrows; r++) {
            double *w = cs->wrow + (size_t)r * nv;
            if (!rc && Wt)
                memcpy(Wt + (size_t)(g->row0 + r) * nv, w, (size_t)nv * sizeof *w);
            if (!rc && velocity_error)
                velocity_error[g->row0 + r] = ve[r];
            if (!rc && position_error)
                position_error[g->row0 + r] = pe[r];
        }
        mbd__cs_clear_rows(cs, g);
        if (rc)
            return rc;
    }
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
