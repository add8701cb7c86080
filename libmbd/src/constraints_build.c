/* constraints_build.c - building a constraint set: creating and freeing it, adding its
 * rows (prescribed coordinates, loop closures, user and constant rows, each group with the
 * DOFs it may touch), and the options (solver, Baumgarte stabilisation, rank tolerance). */
#include <math.h>
#include <string.h>

#include "constraints_internal.h"
#include "mimic.h"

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

void mbd_constraints_free(mbd_constraints *cs)
{
    if (!cs)
        return;
    mbd__cs_release_workspace(cs);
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
    mbd__cs_release_workspace(cs);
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
        mbd__cs_release_workspace(cs);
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
