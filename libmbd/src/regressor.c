/* regressor.c - the inertial-parameter regressor tau = Y(q, qd, qdd) pi (docs/theory.md,
 * "The regressor"), the parameter vector of a model and a model from parameters.
 *
 * A body's wrench f = I a + v x* I v is linear in its ten parameters (m, m c, the inertia
 * about the body origin), in body axes: f = A(v, a) pi_i with v, a the body's velocity and
 * acceleration (gravity included) in body axes. A's ten columns, carried to world axes
 * about the world origin, are the body's columns of the base wrench's regressor, and their
 * dot products with the world-axes S of the DOFs that carry the body (its own and its
 * ancestors') are its columns of Y: O(n d) dot products after an O(n) pass. */
#include <math.h>
#include <string.h>

#include "derivatives_internal.h"
#include "mimic.h"
#include "mbd_derivatives.h"

/* the ten columns of A(v, a) in body axes, col[c] a wrench [n; f] about the body origin */
static void body_columns(const double v[6], const double a[6], double col[10][6])
{
    const double *w = v, *u = v + 3, *al = a;
    double cp[3], t[3];
    mbd__cross3(t, w, u);
    for (int k = 0; k < 3; k++)
        cp[k] = a[3 + k] + t[k];   /* the origin's classical acceleration (and gravity) */
    memset(col, 0, 10 * sizeof col[0]);
    /* m: [0; c'] */
    col[0][3] = cp[0]; col[0][4] = cp[1]; col[0][5] = cp[2];
    /* h = m c: n = h x c' = e_k x c' per unit h_k, f = al x e_k + w x (w x e_k) */
    for (int k = 0; k < 3; k++) {
        double e[3] = { k == 0, k == 1, k == 2 }, x[3];
        mbd__cross3(col[1 + k], e, cp);
        mbd__cross3(col[1 + k] + 3, al, e);
        mbd__cross3(t, w, e);
        mbd__cross3(x, w, t);
        col[1 + k][3] += x[0]; col[1 + k][4] += x[1]; col[1 + k][5] += x[2];
    }
    /* inertia (xx, xy, xz, yy, yz, zz): n = I al + w x (I w), I x = L(x) pi_I */
    static const int rows[6][2][2] = {   /* for each parameter: (row, component of x) pairs */
        { { 0, 0 }, { -1, -1 } }, { { 0, 1 }, { 1, 0 } }, { { 0, 2 }, { 2, 0 } },
        { { 1, 1 }, { -1, -1 } }, { { 1, 2 }, { 2, 1 } }, { { 2, 2 }, { -1, -1 } } };
    for (int p = 0; p < 6; p++) {
        double La[3] = { 0 }, Lw[3] = { 0 }, x[3];
        for (int e = 0; e < 2; e++) {
            int r = rows[p][e][0], c = rows[p][e][1];
            if (r < 0)
                continue;
            La[r] += al[c];
            Lw[r] += w[c];
        }
        mbd__cross3(x, w, Lw);
        double *n = col[4 + p];
        n[0] = La[0] + x[0]; n[1] = La[1] + x[1]; n[2] = La[2] + x[2];
    }
}

int mbd_regressor(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                  const double *qdd, double *Y, double *Y_base)
{
    static const char *fn = "mbd_regressor";
    if (m && m->mimic)   /* Y in the full coordinates only */
        return mbd__mimic_unsupported(fn);
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, qd, qdd, fn);
    if (rc)
        return rc;
    struct mbd__deriv_ws *w = mbd__deriv_workspace(m, d);
    if (!w)
        return MBD_ERR_NOMEM;
    mbd__deriv_forward(m, d, w, q, qd, qdd, 0);
    const int nv = m->nv, np = 10 * m->nbody;
    if (Y)
        memset(Y, 0, (size_t)nv * (size_t)np * sizeof *Y);
    for (int i = 0; i < m->nbody; i++) {
        const double *R0 = d->R0[i], *p0 = d->p0[i];
        mbd_xform X0;   /* world -> body */
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                X0.E[3 * r + c] = R0[3 * c + r];
        memcpy(X0.r, p0, sizeof X0.r);
        double vb[6], ab[6], col[10][6];
        mbd__xform_motion(vb, &X0, w->v[i]);
        mbd__xform_motion(ab, &X0, w->a[i]);
        body_columns(vb, ab, col);
        /* the columns in world axes about the world origin, [R0 n + p0 x R0 f; R0 f],
           stored by component: cw[r][c] is component r of column c */
        double cw[6][10];
        for (int c = 0; c < 10; c++) {
            double x[6], t[3];
            mbd__mat3_vec(x, R0, col[c]);
            mbd__mat3_vec(x + 3, R0, col[c] + 3);
            mbd__cross3(t, p0, x + 3);
            cw[0][c] = x[0] + t[0]; cw[1][c] = x[1] + t[1]; cw[2][c] = x[2] + t[2];
            cw[3][c] = x[3]; cw[4][c] = x[4]; cw[5][c] = x[5];
        }
        if (Y_base)
            for (int r = 0; r < 6; r++)
                memcpy(Y_base + (size_t)r * np + 10 * i, cw[r], sizeof cw[r]);
        if (!Y)
            continue;
        /* rows of the DOFs that carry the body: S^T times the columns, ten at a time */
        for (int b = i; b >= 0; b = m->body[b].parent)
            for (int k = 0; k < m->body[b].nv; k++) {
                const int j = m->body[b].vadr + k;
                const double *S = w->S + 6 * j;
                const double s0 = S[0], s1 = S[1], s2 = S[2], s3 = S[3], s4 = S[4], s5 = S[5];
                double *y = Y + (size_t)j * np + 10 * i;
                for (int c = 0; c < 10; c++)
                    y[c] = s0 * cw[0][c] + s1 * cw[1][c] + s2 * cw[2][c] + s3 * cw[3][c]
                         + s4 * cw[4][c] + s5 * cw[5][c];
            }
    }
    d->wrench_valid = 0;
    if (Y && !mbd__all_finite(Y, nv * np))
        return mbd__fail(MBD_ERR_NONFINITE, "%s: the regressor overflowed", fn);
    if (Y_base && !mbd__all_finite(Y_base, 6 * np))
        return mbd__fail(MBD_ERR_NONFINITE, "%s: the regressor overflowed", fn);
    return MBD_OK;
}

int mbd_model_parameters(const mbd_model *m, double *pi)
{
    static const char *fn = "mbd_model_parameters";
    if (!m || !pi)
        return mbd__fail(MBD_ERR_NULL, "%s: %s is NULL", fn, m ? "pi" : "model");
    if (!m->finalized)
        return mbd__fail(MBD_ERR_MISUSE, "%s: the model is not finalised", fn);
    for (int i = 0; i < m->nbody; i++) {
        const mbd_inertia *I = &m->inertia[i];
        double *p = pi + 10 * i;
        p[0] = I->m;
        p[1] = I->h[0]; p[2] = I->h[1]; p[3] = I->h[2];
        p[4] = I->I[0]; p[5] = I->I[1]; p[6] = I->I[2];
        p[7] = I->I[4]; p[8] = I->I[5]; p[9] = I->I[8];
    }
    return MBD_OK;
}

int mbd_model_with_parameters(const mbd_model *m, const double *pi, mbd_model **out)
{
    static const char *fn = "mbd_model_with_parameters";
    if (out)
        *out = NULL;
    if (!m || !pi || !out)
        return mbd__fail(MBD_ERR_NULL, "%s: %s is NULL", fn, !m ? "model" : !pi ? "pi" : "out");
    if (!m->finalized)
        return mbd__fail(MBD_ERR_MISUSE, "%s: the model is not finalised", fn);
    int k = mbd__find_nonfinite(pi, 10 * m->nbody);
    if (k >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "%s: pi[%d] is not finite", fn, k);
    mbd_model *n = mbd_model_create();
    if (!n)
        return mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
    int rc = mbd_model_set_gravity(n, m->gravity);
    if (!rc && m->strict)
        rc = mbd_model_set_strict(n, 1);
    int warned = 0;
    for (int i = 0; i < m->nbody && rc >= 0; i++) {
        mbd_body_def def = m->def[i];   /* names borrowed: add_body copies them */
        const double *p = pi + 10 * i;
        double mass = p[0], c[3] = { 0, 0, 0 };
        double Io[9] = { p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9] };
        if (mass > 0.0) {
            for (int r = 0; r < 3; r++)
                c[r] = p[1 + r] / mass;
        } else if (p[1] != 0.0 || p[2] != 0.0 || p[3] != 0.0 || mass < 0.0) {
            rc = mbd__fail(MBD_ERR_INERTIA, "%s: body '%s': mass %g with first moment "
                           "(%g, %g, %g) is not physical", fn, def.name, mass, p[1], p[2], p[3]);
            break;
        }
        /* about the centre of mass: I_c = I_o - m (|c|^2 1 - c c^T) */
        double cc = mbd__dot3(c, c);
        for (int r = 0; r < 3; r++)
            for (int s = 0; s < 3; s++)
                def.inertia[3 * r + s] = Io[3 * r + s] - mass * ((r == s ? cc : 0.0) - c[r] * c[s]);
        def.mass = mass;
        memcpy(def.com, c, sizeof c);
        /* parameters are data, not a file to be tolerant of: an indefinite tensor is an
           error here, where mbd_model_add_body would repair it with a warning */
        double eig[3], big = 0.0;
        mbd__sym3_eigenvalues(def.inertia, eig);
        for (int e = 0; e < 9; e++)
            big = fmax(big, fabs(def.inertia[e]));
        if (eig[0] < -1e-12 * big) {
            rc = mbd__fail(MBD_ERR_INERTIA, "%s: body '%s': the inertia about the centre of "
                           "mass is indefinite (principal moments %g %g %g): not physical "
                           "parameters (mbd_identify keeps them physical)", fn, def.name,
                           eig[0], eig[1], eig[2]);
            break;
        }
        rc = mbd_model_add_body(n, &def, NULL);
        if (rc < 0) {
            char msg[400];
            strncpy(msg, mbd_last_message(), sizeof msg - 1);
            msg[sizeof msg - 1] = '\0';
            rc = mbd__fail(rc, "%s: %s", fn, msg);
        }
        warned |= rc > 0;
    }
    if (rc >= 0)
        rc = mbd_model_finalize(n);
    if (rc < 0) {
        mbd_model_free(n);
        return rc;
    }
    *out = n;
    return warned ? MBD_WARNING : rc;
}
