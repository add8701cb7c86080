/* mimic.c - mimic joints as couplings: the public functions in reduced coordinates, on top of
 * the full-coordinate algorithms (mimic.h has the map G and its equations). Each function
 * checks its reduced inputs, expands them into the workspace, runs the full algorithm with
 * the workspace marked inner (so that its own hook lets it through) and projects the result. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "mimic.h"

/* ---- building ---------------------------------------------------------------------------- */

static int one_dof(mbd_joint_type t)
{
    return t == MBD_JOINT_REVOLUTE || t == MBD_JOINT_PRISMATIC || t == MBD_JOINT_HELICAL;
}

int mbd__mimic_check_def(const mbd_model *m, const char *name, const mbd_body_def *d)
{
    if (d->mimic_body < -1)
        return mbd__fail(MBD_ERR_ARGUMENT, "body '%s': mimic_body %d is neither -1 (none) nor "
                         "a body", name, d->mimic_body);
    if (d->mimic_body < 0)
        return MBD_OK;
    if (d->mimic_body == m->nbody)
        return mbd__fail(MBD_ERR_ARGUMENT, "body '%s': mimic_body is the body itself", name);
    if (!one_dof(d->joint))
        return mbd__fail(MBD_ERR_ARGUMENT, "body '%s': a mimic joint must be revolute, prismatic "
                         "or helical (1 DOF)", name);
    if (!isfinite(d->mimic_multiplier) || !isfinite(d->mimic_offset))
        return mbd__fail(MBD_ERR_NONFINITE, "body '%s': non-finite mimic_multiplier or "
                         "mimic_offset", name);
    return MBD_OK;
}

int mbd__mimic_check(const mbd_model *m)
{
    int any = 0, nfree = 0;
    for (int i = 0; i < m->nbody; i++) {
        any |= m->def[i].mimic_body >= 0;
        nfree += m->def[i].joint == MBD_JOINT_FREE;
    }
    if (!any)
        return MBD_OK;
    if (nfree)
        return mbd__fail(MBD_ERR_ARGUMENT, "mbd_model_finalize: mimic joints in a model with free "
                         "joints are not supported (use MBD_JOINT_FLOATING)");
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body_def *d = &m->def[i];
        if (d->mimic_body < 0)
            continue;
        if (d->mimic_body >= m->nbody)
            return mbd__fail(MBD_ERR_ARGUMENT, "body '%s': mimic_body %d is not a body (0..%d)",
                             d->name, d->mimic_body, m->nbody - 1);
        /* to the root primary; a chain longer than the bodies is a cycle */
        int p = d->mimic_body, steps = 0;
        while (m->def[p].mimic_body >= 0 && p != i && steps <= m->nbody) {
            int next = m->def[p].mimic_body;
            if (next >= m->nbody)
                return mbd__fail(MBD_ERR_ARGUMENT, "body '%s': mimic_body %d is not a body "
                                 "(0..%d)", m->def[p].name, next, m->nbody - 1);
            p = next;
            steps++;
        }
        if (p == i || steps > m->nbody)
            return mbd__fail(MBD_ERR_ARGUMENT, "body '%s': its mimic chain is a cycle (through "
                             "'%s')", d->name, m->def[d->mimic_body].name);
        if (!one_dof(m->def[p].joint))
            return mbd__fail(MBD_ERR_ARGUMENT, "body '%s': its primary '%s' has no 1-DOF joint "
                             "(a mimic follows a revolute, prismatic or helical joint)", d->name,
                             m->def[p].name);
    }
    return MBD_OK;
}

void mbd__mimic_free(struct mbd__mimic *c)
{
    if (!c)
        return;
    mbd__free(c->index);
    mbd__free(c->mult);
    mbd__free(c->offset);
    mbd__free(c->full_of);
    mbd__free(c->body_adr);
    mbd__free(c);
}

int mbd__mimic_build(mbd_model *m)
{
    mbd__mimic_free(m->mimic);
    m->mimic = NULL;
    int any = 0;
    for (int i = 0; i < m->nbody; i++)
        any |= m->def[i].mimic_body >= 0;
    if (!any)
        return MBD_OK;
    size_t nv = (size_t)(m->nv ? m->nv : 1);
    struct mbd__mimic *c = mbd__calloc(1, sizeof *c);
    if (!c)
        return MBD_ERR_NOMEM;
    c->index = mbd__calloc(nv, sizeof *c->index);
    c->mult = mbd__calloc(nv, sizeof *c->mult);
    c->offset = mbd__calloc(nv, sizeof *c->offset);
    c->full_of = mbd__calloc(nv, sizeof *c->full_of);
    c->body_adr = mbd__calloc((size_t)m->nbody, sizeof *c->body_adr);
    if (!c->index || !c->mult || !c->offset || !c->full_of || !c->body_adr) {
        mbd__mimic_free(c);
        return MBD_ERR_NOMEM;
    }
    /* the independent DOFs in order, then each mimic onto its root primary's */
    int n = 0;
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        c->body_adr[i] = n;
        if (m->def[i].mimic_body >= 0)
            continue;
        for (int k = 0; k < b->nv; k++) {
            c->index[b->vadr + k] = n;
            c->mult[b->vadr + k] = 1.0;
            c->full_of[n++] = b->vadr + k;
        }
    }
    for (int i = 0; i < m->nbody; i++) {
        if (m->def[i].mimic_body < 0)
            continue;
        /* q_i = a q_j + b along the chain, with q_j = a_j q_p + b_j at each step */
        double a = 1.0, off = 0.0;
        int j = i;
        while (m->def[j].mimic_body >= 0) {
            off += a * m->def[j].mimic_offset;
            a *= m->def[j].mimic_multiplier;
            j = m->def[j].mimic_body;
        }
        int k = m->body[i].vadr, r = c->index[m->body[j].vadr];
        c->index[k] = r;
        c->mult[k] = a;
        c->offset[k] = off;
        c->body_adr[i] = r;
    }
    c->n = n;
    m->mimic = c;
    return MBD_OK;
}

struct mbd__mimic_work *mbd__mimic_work_create(const mbd_model *m)
{
    size_t nv = (size_t)(m->nv ? m->nv : 1), n = (size_t)(m->mimic->n ? m->mimic->n : 1);
    struct mbd__mimic_work *w = mbd__calloc(1, sizeof *w);
    if (!w)
        return NULL;
    w->q = mbd__calloc(nv, sizeof *w->q);
    w->qd = mbd__calloc(nv, sizeof *w->qd);
    w->qdd = mbd__calloc(nv, sizeof *w->qdd);
    w->tau = mbd__calloc(nv, sizeof *w->tau);
    w->M = mbd__calloc(nv * nv, sizeof *w->M);
    w->L = mbd__calloc(n * n, sizeof *w->L);
    w->h = mbd__calloc(n, sizeof *w->h);
    w->J = mbd__calloc(6 * nv, sizeof *w->J);
    if (!w->q || !w->qd || !w->qdd || !w->tau || !w->M || !w->L || !w->h || !w->J) {
        mbd__mimic_work_free(w);
        return NULL;
    }
    return w;
}

void mbd__mimic_work_free(struct mbd__mimic_work *w)
{
    if (!w)
        return;
    mbd__free(w->q);
    mbd__free(w->qd);
    mbd__free(w->qdd);
    mbd__free(w->tau);
    mbd__free(w->M);
    mbd__free(w->L);
    mbd__free(w->h);
    mbd__free(w->J);
    mbd__free(w);
}

/* ---- queries ------------------------------------------------------------------------------- */

int mbd__mimic_nv(const mbd_model *m)
{
    return m->finalized ? m->mimic->n : 0;
}

const char *mbd__mimic_dof_name(const mbd_model *m, int dof)
{
    if (!m->finalized || dof < 0 || dof >= m->mimic->n)
        return NULL;
    return m->dof_name[m->mimic->full_of[dof]];
}

int mbd__mimic_body_dof_address(const mbd_model *m, int body)
{
    if (!m->finalized || body < 0 || body >= m->nbody)
        return -1;
    return m->mimic->body_adr[body];
}

int mbd__mimic_body_dof_count(const mbd_model *m, int body)
{
    if (body < 0 || body >= m->nbody)
        return -1;
    return m->def[body].mimic_body >= 0 ? 0 : m->body[body].nv;
}

/* ---- expansion and projection --------------------------------------------------------------- */

/* x_full = G x_r (+ the offsets for coordinates) */
static void expand(const mbd_model *m, const double *xr, double *xf, int coordinates)
{
    const struct mbd__mimic *c = m->mimic;
    for (int k = 0; k < m->nv; k++)
        xf[k] = c->mult[k] == 1.0 && c->offset[k] == 0.0
              ? xr[c->index[k]]
              : c->mult[k] * xr[c->index[k]] + (coordinates ? c->offset[k] : 0.0);
}

/* y_r = G^T y_full */
static void project(const mbd_model *m, const double *yf, double *yr)
{
    const struct mbd__mimic *c = m->mimic;
    memset(yr, 0, (size_t)c->n * sizeof *yr);
    for (int k = 0; k < m->nv; k++)
        yr[c->index[k]] += c->mult[k] * yf[k];
}

/* M_r = G^T M G, exactly symmetric */
static void congruence(const mbd_model *m, const double *Mf, double *Mr)
{
    const struct mbd__mimic *c = m->mimic;
    const int nv = m->nv, n = c->n;
    memset(Mr, 0, (size_t)n * (size_t)n * sizeof *Mr);
    for (int k = 0; k < nv; k++)
        for (int l = 0; l < nv; l++) {
            int a = c->index[k], b = c->index[l];
            if (a <= b)
                Mr[(size_t)a * n + b] += c->mult[k] * c->mult[l] * Mf[(size_t)k * nv + l];
        }
    for (int a = 0; a < n; a++)
        for (int b = a + 1; b < n; b++)
            Mr[(size_t)b * n + a] = Mr[(size_t)a * n + b];
}

/* the workspace's buffers for a call of fn, after the model/data check */
static int enter(const mbd_model *m, mbd_data *d, const char *fn, struct mbd__mimic_work **w)
{
    int rc = mbd__check_call(m, d, fn);
    if (rc)
        return rc;
    if (!d->mimic)
        return mbd__fail(MBD_ERR_MISUSE, "%s: the data was created for another model", fn);
    *w = d->mimic;
    return MBD_OK;
}

/* q (required), qd and qdd (optional) of the reduced size, finite; expanded */
static int take_state(const mbd_model *m, struct mbd__mimic_work *w, const double *q,
                      const double *qd, const double *qdd, const char *fn)
{
    int n = m->mimic->n;
    int rc = mbd__check_vector(q, n, 1, "q", fn);
    if (!rc)
        rc = mbd__check_vector(qd, n, 0, "qd", fn);
    if (!rc)
        rc = mbd__check_vector(qdd, n, 0, "qdd", fn);
    if (rc)
        return rc;
    expand(m, q, w->q, 1);
    if (qd)
        expand(m, qd, w->qd, 0);
    if (qdd)
        expand(m, qdd, w->qdd, 0);
    return MBD_OK;
}

/* ---- the algorithms -------------------------------------------------------------------------- */

int mbd__mimic_kinematics(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                          const double *qdd)
{
    static const char *fn = "mbd_kinematics";
    struct mbd__mimic_work *w = NULL;
    int rc = enter(m, d, fn, &w);
    if (!rc)
        rc = take_state(m, w, q, qd, qdd, fn);
    if (rc)
        return rc;
    w->inner = 1;
    rc = mbd_kinematics(m, d, w->q, qd ? w->qd : NULL, qdd ? w->qdd : NULL);
    w->inner = 0;
    return rc;
}

int mbd__mimic_inverse_dynamics(const mbd_model *m, mbd_data *d, const double *q,
                                const double *qd, const double *qdd, const mbd_load *loads,
                                int nloads, double *tau)
{
    static const char *fn = "mbd_inverse_dynamics";
    struct mbd__mimic_work *w = NULL;
    int rc = enter(m, d, fn, &w);
    if (!rc)
        rc = take_state(m, w, q, qd, qdd, fn);
    if (!rc && !tau)
        rc = mbd__fail(MBD_ERR_NULL, "%s: tau is NULL", fn);
    if (rc)
        return rc;
    w->inner = 1;
    rc = mbd_inverse_dynamics(m, d, w->q, qd ? w->qd : NULL, qdd ? w->qdd : NULL, loads,
                              nloads, w->tau);
    w->inner = 0;
    if (rc < 0)
        return rc;
    project(m, w->tau, tau);   /* the mimic joints' generalised forces fold into the primary's */
    return mbd__check_result(tau, m->mimic->n, fn);
}

int mbd__mimic_bias_forces(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                           double *h)
{
    static const char *fn = "mbd_bias_forces";
    struct mbd__mimic_work *w = NULL;
    int rc = enter(m, d, fn, &w);
    if (!rc)
        rc = take_state(m, w, q, qd, NULL, fn);
    if (!rc && !h)
        rc = mbd__fail(MBD_ERR_NULL, "%s: h is NULL", fn);
    if (rc)
        return rc;
    w->inner = 1;
    rc = mbd_bias_forces(m, d, w->q, qd ? w->qd : NULL, w->tau);
    w->inner = 0;
    if (rc < 0)
        return rc;
    project(m, w->tau, h);
    return mbd__check_result(h, m->mimic->n, fn);
}

int mbd__mimic_mass_matrix(const mbd_model *m, mbd_data *d, const double *q, double *M)
{
    static const char *fn = "mbd_mass_matrix";
    struct mbd__mimic_work *w = NULL;
    int rc = enter(m, d, fn, &w);
    if (!rc)
        rc = take_state(m, w, q, NULL, NULL, fn);
    if (!rc && !M)
        rc = mbd__fail(MBD_ERR_NULL, "%s: M is NULL", fn);
    if (rc)
        return rc;
    w->inner = 1;
    rc = mbd_mass_matrix(m, d, w->q, w->M);
    w->inner = 0;
    if (rc < 0)
        return rc;
    congruence(m, w->M, M);
    return MBD_OK;
}

/* M_r (in w->L) factorised in place, L L^T, lower triangle, M_r's diagonal kept in diag;
 * returns the DOF whose pivot is at or below 1e-12 of its diagonal (not positive definite),
 * or -1 */
static int cholesky(int n, double *L, double *diag)
{
    for (int j = 0; j < n; j++) {
        double djj = L[(size_t)j * n + j], p = djj;
        for (int k = 0; k < j; k++)
            p -= L[(size_t)j * n + k] * L[(size_t)j * n + k];
        diag[j] = djj;
        if (!(p > 1e-12 * djj))
            return j;
        double s = sqrt(p);
        L[(size_t)j * n + j] = s;
        for (int i = j + 1; i < n; i++) {
            double x = L[(size_t)i * n + j];
            for (int k = 0; k < j; k++)
                x -= L[(size_t)i * n + k] * L[(size_t)j * n + k];
            L[(size_t)i * n + j] = x / s;
        }
    }
    return -1;
}

/* x = (L L^T)^-1 x */
static void cholesky_solve(int n, const double *L, double *x)
{
    for (int i = 0; i < n; i++) {
        double s = x[i];
        for (int k = 0; k < i; k++)
            s -= L[(size_t)i * n + k] * x[k];
        x[i] = s / L[(size_t)i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = x[i];
        for (int k = i + 1; k < n; k++)
            s -= L[(size_t)k * n + i] * x[k];
        x[i] = s / L[(size_t)i * n + i];
    }
}

/* M_r at w->q into w->L and factorised; w->qdd is scratch */
static int factor(const mbd_model *m, mbd_data *d, struct mbd__mimic_work *w, const char *fn)
{
    w->factor_valid = 0;
    w->inner = 1;
    int rc = mbd_mass_matrix(m, d, w->q, w->M);
    w->inner = 0;
    if (rc < 0)
        return rc;
    congruence(m, w->M, w->L);
    int n = m->mimic->n, bad = cholesky(n, w->L, w->qdd);
    if (bad >= 0)
        return mbd__fail(MBD_ERR_SINGULAR,
                         "%s: the mass matrix in the mimic joints' reduced coordinates is not "
                         "positive definite (DOF '%s', diagonal %.3g): a massless subtree on a "
                         "moving joint, or a Tait-Bryan joint at gimbal lock"
                         MBD__SINGULAR_REMEDIES, fn, mbd__mimic_dof_name(m, bad), w->qdd[bad]);
    w->factor_valid = 1;
    return MBD_OK;
}

int mbd__mimic_forward_dynamics(const mbd_model *m, mbd_data *d, const double *q,
                                const double *qd, const double *tau, const mbd_load *loads,
                                int nloads, double *qdd, const char *fn)
{
    struct mbd__mimic_work *w = NULL;
    int n = m ? (m->mimic ? m->mimic->n : 0) : 0;
    int rc = enter(m, d, fn, &w);
    if (!rc)
        rc = take_state(m, w, q, qd, NULL, fn);
    if (!rc)
        rc = mbd__check_vector(tau, n, 1, "tau", fn);
    if (!rc && !qdd)
        rc = mbd__fail(MBD_ERR_NULL, "%s: qdd is NULL", fn);
    if (rc)
        return rc;
    /* G^T (h - J^T F) from the full RNEA at qdd = 0 */
    w->inner = 1;
    rc = mbd_inverse_dynamics(m, d, w->q, qd ? w->qd : NULL, NULL, loads, nloads, w->tau);
    w->inner = 0;
    if (rc < 0) {
        char msg[512];
        const char *prefix = "mbd_inverse_dynamics: ", *text = mbd_last_message();
        if (strncmp(text, prefix, strlen(prefix)) == 0)
            text += strlen(prefix);
        snprintf(msg, sizeof msg, "%s", text);
        return mbd__fail(rc, "%s: %s", fn, msg);
    }
    project(m, w->tau, w->h);
    for (int k = 0; k < n; k++)
        w->h[k] = tau[k] - w->h[k];   /* tau may be the caller's qdd */
    rc = factor(m, d, w, fn);
    d->wrench_valid = 0;   /* those were the wrenches at qdd = 0 */
    if (rc)
        return rc;
    memcpy(qdd, w->h, (size_t)n * sizeof *qdd);
    cholesky_solve(n, w->L, qdd);
    return mbd__check_result(qdd, n, fn);
}

int mbd__mimic_mass_factor(const mbd_model *m, mbd_data *d, const double *q)
{
    static const char *fn = "mbd_mass_factor";
    struct mbd__mimic_work *w = NULL;
    int rc = enter(m, d, fn, &w);
    if (!rc)
        rc = take_state(m, w, q, NULL, NULL, fn);
    if (rc)
        return rc;
    return factor(m, d, w, fn);
}

int mbd__mimic_mass_solve(const mbd_model *m, mbd_data *d, double *x, int ncols)
{
    static const char *fn = "mbd_mass_solve";
    struct mbd__mimic_work *w = NULL;
    int rc = enter(m, d, fn, &w);
    if (rc)
        return rc;
    int n = m->mimic->n;
    if (ncols < 0)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: negative column count %d", fn, ncols);
    if (!w->factor_valid)
        return mbd__fail(MBD_ERR_MISUSE, "%s: no factorisation: call mbd_mass_factor first", fn);
    if ((size_t)n * (size_t)ncols == 0)
        return MBD_OK;
    if (!x)
        return mbd__fail(MBD_ERR_NULL, "%s: x is NULL", fn);
    for (int c = 0; c < ncols; c++) {
        int k = mbd__find_nonfinite(x + (size_t)c * n, n);
        if (k >= 0)
            return mbd__fail(MBD_ERR_NONFINITE, "%s: x[%d] of column %d is not finite", fn, k, c);
    }
    for (int c = 0; c < ncols && !rc; c++) {
        cholesky_solve(n, w->L, x + (size_t)c * n);
        rc = mbd__check_result(x + (size_t)c * n, n, fn);
    }
    return rc;
}

int mbd__mimic_energy(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                      double *kinetic, double *potential)
{
    static const char *fn = "mbd_energy";
    struct mbd__mimic_work *w = NULL;
    int rc = enter(m, d, fn, &w);
    if (!rc)
        rc = take_state(m, w, q, qd, NULL, fn);
    if (rc)
        return rc;
    w->inner = 1;
    rc = mbd_energy(m, d, w->q, qd ? w->qd : NULL, kinetic, potential);
    w->inner = 0;
    return rc;
}

int mbd__mimic_center_of_mass(const mbd_model *m, mbd_data *d, const double *q,
                              double com[3], double *mass)
{
    static const char *fn = "mbd_center_of_mass";
    struct mbd__mimic_work *w = NULL;
    int rc = enter(m, d, fn, &w);
    if (!rc)
        rc = take_state(m, w, q, NULL, NULL, fn);
    if (rc)
        return rc;
    w->inner = 1;
    rc = mbd_center_of_mass(m, d, w->q, com, mass);
    w->inner = 0;
    return rc;
}

int mbd__mimic_momentum(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                        const double point[3], double momentum[6])
{
    static const char *fn = "mbd_momentum";
    struct mbd__mimic_work *w = NULL;
    int rc = enter(m, d, fn, &w);
    if (!rc)
        rc = take_state(m, w, q, qd, NULL, fn);
    if (rc)
        return rc;
    w->inner = 1;
    rc = mbd_momentum(m, d, w->q, qd ? w->qd : NULL, point, momentum);
    w->inner = 0;
    return rc;
}

/* ---- configurations: every reduced coordinate is a joint coordinate ----------------------- */

static int config_call(const mbd_model *m, const double *a, const double *b, const double *out,
                       const char *bname, const char *fn)
{
    if (!m || !a || !b || !out)
        return mbd__fail(MBD_ERR_NULL, "%s: NULL argument", fn);
    if (!m->finalized)
        return mbd__fail(MBD_ERR_MISUSE, "%s: the model is not finalised", fn);
    int rc = mbd__check_vector(a, m->mimic->n, 1, "q", fn);
    return rc ? rc : mbd__check_vector(b, m->mimic->n, 1, bname, fn);
}

int mbd__mimic_neutral_configuration(const mbd_model *m, double *q)
{
    if (!q)
        return mbd__fail(MBD_ERR_NULL, "mbd_neutral_configuration: NULL argument");
    if (!m->finalized)
        return mbd__fail(MBD_ERR_MISUSE, "mbd_neutral_configuration: the model is not finalised");
    memset(q, 0, (size_t)m->mimic->n * sizeof *q);
    return MBD_OK;
}

int mbd__mimic_integrate_configuration(const mbd_model *m, const double *q, const double *v,
                                       double dt, double *out)
{
    static const char *fn = "mbd_integrate_configuration";
    int rc = config_call(m, q, v, out, "v", fn);
    if (!rc && !isfinite(dt))
        rc = mbd__fail(MBD_ERR_NONFINITE, "%s: dt is not finite", fn);
    if (rc)
        return rc;
    for (int k = 0; k < m->mimic->n; k++)
        out[k] = q[k] + v[k] * dt;
    return MBD_OK;
}

int mbd__mimic_configuration_difference(const mbd_model *m, const double *q0,
                                        const double *q1, double dt, double *v)
{
    static const char *fn = "mbd_configuration_difference";
    int rc = config_call(m, q0, q1, v, "q1", fn);
    if (!rc && !isfinite(dt))
        rc = mbd__fail(MBD_ERR_NONFINITE, "%s: dt is not finite", fn);
    if (!rc && dt == 0.0)
        rc = mbd__fail(MBD_ERR_ARGUMENT, "%s: dt must be nonzero", fn);
    if (rc)
        return rc;
    for (int k = 0; k < m->mimic->n; k++)
        v[k] = (q1[k] - q0[k]) / dt;
    return MBD_OK;
}

/* ---- the toolkit's Jacobians ----------------------------------------------------------------- */

int mbd__mimic_toolkit_state(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                             const double **qf, const double **qdf, const char *fn)
{
    struct mbd__mimic_work *w = NULL;
    int rc = enter(m, d, fn, &w);
    const int n = m->mimic->n;
    if (!rc)
        rc = mbd__check_vector(q, n, 0, "q", fn);
    if (!rc)
        rc = mbd__check_vector(qd, n, 0, "qd", fn);
    if (rc)
        return rc;
    if (q)
        expand(m, q, w->q, 1);
    if (qd)
        expand(m, qd, w->qd, 0);
    *qf = q ? w->q : NULL;
    if (qdf)
        *qdf = qd ? w->qd : NULL;
    return MBD_OK;
}

double *mbd__mimic_jacobian_buffer(mbd_data *d)
{
    return d->mimic->J;
}

void mbd__mimic_fold_columns(const mbd_model *m, const double *Jf, int rows, double *Jr)
{
    const struct mbd__mimic *c = m->mimic;
    const int nv = m->nv, n = c->n;
    memset(Jr, 0, (size_t)rows * (size_t)n * sizeof *Jr);
    for (int r = 0; r < rows; r++)
        for (int k = 0; k < nv; k++)
            Jr[(size_t)r * n + c->index[k]] += c->mult[k] * Jf[(size_t)r * nv + k];
}

int mbd__mimic_unsupported(const char *fn)
{
    return mbd__fail(MBD_ERR_ARGUMENT, "%s: the model has mimic joints, which this function "
                     "does not support yet: load it with no_mimic (mbd --no-mimic) or build it "
                     "without mimic_body", fn);
}
