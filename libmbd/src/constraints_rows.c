/* constraints_rows.c - evaluating a constraint set's rows at (t, q, qd): W, the velocity
 * error w~, w_bar and the position errors, for each kind of group. */
#include <math.h>
#include <string.h>

#include "constraints_internal.h"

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
