/* derivatives.c - analytic derivatives of inverse dynamics (after Carpentier and Mansard,
 * RSS 2018), in world axes about the world origin (docs/theory.md, "Derivatives"), and the
 * forward-dynamics derivatives from them.
 *
 * Every DOF j is one screw S_j (world axes) in a chain of DOFs: a multi-DOF Tait-Bryan joint
 * is its translations along the joint frame's axes, then rotations about x, y', z''; a free
 * joint's translations are such a chain too, but its rotations are about the body's own axes
 * and a tangent perturbation q (+) dq turns the body about any of them: the three are each
 * other's ancestors. Moving q_j moves every body after DOF j rigidly by the twist S_j, and
 * changes its velocity and acceleration by psi_j and psi_j x v + chi_j beyond that;
 * dv/dqd_j = S_j and da/dqd_j = S_j x v + phi_j. With the composite inertia Ic, the
 * composite B (the derivative of v x* I v) and the loads' Lc of a subtree, each entry is one
 * dot product (theory.md). The cost is O(n d) for n DOFs at depth d. */
#include <math.h>
#include <string.h>

#include "derivatives_internal.h"
#include "mimic.h"
#include "mbd_derivatives.h"

/* ---- workspace ---- */

void mbd__deriv_free(struct mbd__deriv_ws *w)
{
    if (!w)
        return;
    mbd__free(w->v);
    mbd__free(w->a);
    mbd__free(w->f);
    mbd__free(w->Ic);
    mbd__free(w->B);
    mbd__free(w->L);
    mbd__free(w->S);
    mbd__free(w->psi);
    mbd__free(w->chi);
    mbd__free(w->phi);
    mbd__free(w->G);
    mbd__free(w->H);
    mbd__free(w->IS);
    mbd__free(w->BS);
    mbd__free(w->LS);
    mbd__free(w->dof_body);
    mbd__free(w->rot_first);
    mbd__free(w->scratch);
    mbd__free(w->R);
    mbd__free(w->P);
    mbd__free(w->Sp);
    mbd__free(w->Sb);
    mbd__free(w->GH);
    mbd__free(w);
}

struct mbd__deriv_ws *mbd__deriv_workspace(const mbd_model *m, mbd_data *d)
{
    if (d->deriv)
        return d->deriv;
    size_t n = (size_t)(m->nbody ? m->nbody : 1), nv = (size_t)(m->nv ? m->nv : 1);
    struct mbd__deriv_ws *w = mbd__calloc(1, sizeof *w);
    if (w) {
        w->v = mbd__calloc(n, sizeof *w->v);
        w->a = mbd__calloc(n, sizeof *w->a);
        w->f = mbd__calloc(n, sizeof *w->f);
        w->Ic = mbd__calloc(n, sizeof *w->Ic);
        w->B = mbd__calloc(n, sizeof *w->B);
        w->L = mbd__calloc(n, sizeof *w->L);
        w->S = mbd__calloc(6 * nv, sizeof *w->S);
        w->psi = mbd__calloc(6 * nv, sizeof *w->psi);
        w->chi = mbd__calloc(6 * nv, sizeof *w->chi);
        w->phi = mbd__calloc(6 * nv, sizeof *w->phi);
        w->G = mbd__calloc(6 * nv, sizeof *w->G);
        w->H = mbd__calloc(6 * nv, sizeof *w->H);
        w->IS = mbd__calloc(6 * nv, sizeof *w->IS);
        w->BS = mbd__calloc(6 * nv, sizeof *w->BS);
        w->LS = mbd__calloc(6 * nv, sizeof *w->LS);
        w->dof_body = mbd__calloc(nv, sizeof *w->dof_body);
        w->rot_first = mbd__calloc(nv, sizeof *w->rot_first);
        w->scratch = mbd__calloc(nv, sizeof *w->scratch);
        w->R = mbd__calloc(12 * nv, sizeof *w->R);   /* zero padding stays zero */
        w->P = mbd__calloc(24 * nv, sizeof *w->P);
        w->Sp = mbd__calloc(8 * nv, sizeof *w->Sp);
        w->GH = mbd__calloc(16 * nv, sizeof *w->GH);
        w->Sb = mbd__calloc(24 * nv, sizeof *w->Sb);
    }
    if (!w || !w->v || !w->a || !w->f || !w->Ic || !w->B || !w->L || !w->S || !w->psi ||
        !w->chi || !w->phi || !w->G || !w->H || !w->IS || !w->BS || !w->LS || !w->dof_body ||
        !w->rot_first || !w->scratch || !w->R || !w->P || !w->Sp || !w->GH ||
        !w->Sb) {
        mbd__deriv_free(w);
        mbd__fail(MBD_ERR_NOMEM, "derivatives: out of memory for the workspace");
        return NULL;
    }
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        for (int k = 0; k < b->nv; k++) {
            w->dof_body[b->vadr + k] = i;
            /* a free joint's rotations (its DOFs 3-5) form one block of mutual ancestors */
            w->rot_first[b->vadr + k] = b->type == MBD_JOINT_FREE && k >= 3 ? b->vadr + 3 : -1;
        }
    }
    d->deriv = w;
    return w;
}

/* ---- small spatial helpers (outputs never alias inputs) ---- */

/* out = v x* f = [w x n + u x g; w x g] */
static inline void cross_force(double out[6], const double v[6], const double f[6])
{
    double t[3];
    mbd__cross3(out, v, f);
    mbd__cross3(t, v + 3, f + 3);
    out[0] += t[0]; out[1] += t[1]; out[2] += t[2];
    mbd__cross3(out + 3, v, f + 3);
}

static inline double dot6(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5];
}

/* skew matrix of x (row-major): [x] y = x x y */
static inline void skew(double K[9], const double x[3])
{
    K[0] = 0.0;   K[1] = -x[2]; K[2] = x[1];
    K[3] = x[2];  K[4] = 0.0;   K[5] = -x[0];
    K[6] = -x[1]; K[7] = x[0];  K[8] = 0.0;
}

/* ---- the world-axes forward pass (shared with regressor.c) ---- */

void mbd__deriv_forward(const mbd_model *m, mbd_data *d, struct mbd__deriv_ws *w,
                        const double *q, const double *qd, const double *qdd, int want_psi)
{
    static const double rest[6] = { 0 };
    const double grav[6] = { 0, 0, 0, -m->gravity[0], -m->gravity[1], -m->gravity[2] };
    if (!qd)
        qd = d->zero_rates;
    if (!qdd)
        qdd = d->zero_rates;
    mbd__update_transforms(m, d, q);
    mbd__update_poses(m, d);
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        const int p = b->parent;
        const double *vp = p < 0 ? rest : w->v[p], *ap = p < 0 ? grav : w->a[p];
        const double *R0 = d->R0[i], *p0 = d->p0[i];
        double vc[6], ac[6], t[6];
        memcpy(vc, vp, sizeof vc);
        memcpy(ac, ap, sizeof ac);
        /* S in world axes about the world origin: [R0 s_w; p0 x (R0 s_w) + R0 s_v] */
        for (int k = 0; k < b->nv; k++) {
            const double *s = d->S + 6 * (b->vadr + k);
            double *S = w->S + 6 * (b->vadr + k);
            mbd__mat3_vec(S, R0, s);
            mbd__mat3_vec(t, R0, s + 3);
            mbd__cross3(S + 3, p0, S);
            S[3] += t[0]; S[4] += t[1]; S[5] += t[2];
        }
        /* the chain of DOFs: S_j moves with the frame before it (v^-, a^-), so dS_j/dt =
           v^- x S_j = psi_j, chi_j = a^- x S_j + v^- x psi_j, phi_j = 2 psi_j */
        const int nchain = b->type == MBD_JOINT_FREE ? 3 : b->nv;
        for (int k = 0; k < nchain; k++) {
            const int j = b->vadr + k;
            const double *S = w->S + 6 * j;
            double ps[6];
            mbd__cross_motion(ps, vc, S);
            if (want_psi) {
                double *chi = w->chi + 6 * j;
                memcpy(w->psi + 6 * j, ps, sizeof ps);
                mbd__cross_motion(chi, ac, S);
                mbd__cross_motion(t, vc, ps);
                for (int r = 0; r < 6; r++) {
                    chi[r] += t[r];
                    w->phi[6 * j + r] = 2.0 * ps[r];
                }
            }
            for (int r = 0; r < 6; r++) {
                ac[r] += S[r] * qdd[j] + ps[r] * qd[j];
                vc[r] += S[r] * qd[j];
            }
        }
        if (b->type == MBD_JOINT_FREE) {
            /* body-fixed rotation axes: dS/dt = v x S, so a = a^t + S wd + v^t x (v - v^t),
               with v^t, a^t the motion after the translations */
            double vt[6], at[6], wr[6];
            memcpy(vt, vc, sizeof vt);
            memcpy(at, ac, sizeof at);
            for (int k = 3; k < 6; k++) {
                const int j = b->vadr + k;
                const double *S = w->S + 6 * j;
                for (int r = 0; r < 6; r++) {
                    vc[r] += S[r] * qd[j];
                    ac[r] += S[r] * qdd[j];
                }
            }
            for (int r = 0; r < 6; r++)
                wr[r] = vc[r] - vt[r];
            mbd__cross_motion(t, vt, wr);
            for (int r = 0; r < 6; r++)
                ac[r] += t[r];
            if (want_psi) {
                /* a turn about a body axis moves the frame after the translations' body:
                   psi = v^t x S, chi = a^t x S + v^t x psi, phi = (v^t + v) x S */
                double vs[6];
                for (int r = 0; r < 6; r++)
                    vs[r] = vt[r] + vc[r];
                for (int k = 3; k < 6; k++) {
                    const int j = b->vadr + k;
                    const double *S = w->S + 6 * j;
                    double *ps = w->psi + 6 * j, *chi = w->chi + 6 * j;
                    mbd__cross_motion(ps, vt, S);
                    mbd__cross_motion(chi, at, S);
                    mbd__cross_motion(t, vt, ps);
                    for (int r = 0; r < 6; r++)
                        chi[r] += t[r];
                    mbd__cross_motion(w->phi + 6 * j, vs, S);
                }
            }
        }
        memcpy(w->v[i], vc, sizeof vc);
        memcpy(w->a[i], ac, sizeof ac);
        if (!want_psi)
            continue;   /* the regressor needs only the motion */
        /* the body's inertia about the world origin in world axes: X^T I X with X the
           world -> body transform {R0^T, p0} */
        mbd_xform X0;
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                X0.E[3 * r + c] = R0[3 * c + r];
        memcpy(X0.r, p0, sizeof X0.r);
        memset(&w->Ic[i], 0, sizeof w->Ic[i]);
        mbd__inertia_add_to_parent(&w->Ic[i], &X0, &m->inertia[i]);
        mbd__body_wrench(w->f[i], &w->Ic[i], w->v[i], w->a[i]);
    }
}

/* ---- loads ---- */

/* Subtracts each load's world wrench from its body's and, for loads with a world-axes
 * point or vectors, adds to L[body] the matrix D with dw/dq_j = S_j x* w + D S_j (a load in
 * body axes only moves with its body: D = 0). */
static void apply_loads(const mbd_model *m, mbd_data *d, struct mbd__deriv_ws *w,
                        const mbd_load *loads, int nloads)
{
    w->has_world_loads = 0;
    for (int l = 0; l < nloads; l++)
        if (loads[l].point_axes == MBD_AXES_WORLD || loads[l].vector_axes == MBD_AXES_WORLD) {
            for (int i = 0; i < m->nbody; i++)   /* L is read only when some load needs it */
                memset(w->L[i], 0, sizeof w->L[i]);
            break;
        }
    for (int l = 0; l < nloads; l++) {
        const mbd_load *L = &loads[l];
        const int i = L->body;
        const double *R0 = d->R0[i], *p0 = d->p0[i];
        double wb[6], ww[6], t[3];
        mbd__load_wrench(d, L, wb);
        mbd__mat3_vec(ww, R0, wb);
        mbd__mat3_vec(ww + 3, R0, wb + 3);
        mbd__cross3(t, p0, ww + 3);
        for (int k = 0; k < 3; k++)
            ww[k] += t[k];
        for (int k = 0; k < 6; k++)
            w->f[i][k] -= ww[k];
        const int point_world = L->point_axes == MBD_AXES_WORLD;
        const int vector_world = L->vector_axes == MBD_AXES_WORLD;
        if (!point_world && !vector_world)
            continue;
        w->has_world_loads = 1;
        /* world point P, force F and torque T */
        double P[3], F[3], T[3];
        if (point_world) {
            memcpy(P, L->point, sizeof P);
        } else {
            mbd__mat3_vec(P, R0, L->point);
            for (int k = 0; k < 3; k++)
                P[k] += p0[k];
        }
        if (vector_world) {
            memcpy(F, L->force, sizeof F);
            memcpy(T, L->torque, sizeof T);
        } else {
            mbd__mat3_vec(F, R0, L->force);
            mbd__mat3_vec(T, R0, L->torque);
        }
        double KF[9], KP[9], KT[9], A[9];
        skew(KF, F);
        skew(KP, P);
        skew(KT, T);
        double *D = w->L[i];
        if (vector_world) {
            /* vectors fixed in the world, point moving: D S = [T x w + P x (F x w); F x w]
               for S = [w; v], i.e. [[T] + [P][F], 0; [F], 0] */
            mbd__mat3_mul(A, KP, KF);
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++) {
                    D[6 * r + c] += KT[3 * r + c] + A[3 * r + c];
                    D[6 * (3 + r) + c] += KF[3 * r + c];
                }
        }
        if (point_world) {
            /* point fixed in the world, vectors turning: D S = [F x (v + w x P); 0], i.e.
               [[-[F][P], [F]]; 0] */
            mbd__mat3_mul(A, KF, KP);
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++) {
                    D[6 * r + c] -= A[3 * r + c];
                    D[6 * r + 3 + c] += KF[3 * r + c];
                }
        }
    }
}

/* ---- the derivative algorithm ---- */

/* B(v) for one body, world axes: B x = v x* (I x) - I (v x x) + x x* (I v), the derivative
 * of v x* I v + I a in the directions the recursion needs. Its blocks reduce to
 * B = [B11, 0; -2 [beta], 0] with beta = (I v)_linear and
 * B11 = [w] J - J [w] + 2 (u.h) 1 - u h^T - h u^T - [(I v)_angular] (theory.md). */
static void body_B(double B[12], const mbd_inertia *I, const double v[6])
{
    const double *w = v, *u = v + 3, *J = I->I, *h = I->h;
    double Iv[6], Kw[9], A1[9], A2[9], Kn[9];
    mbd__inertia_apply(Iv, I, v);
    skew(Kw, w);
    mbd__mat3_mul(A1, Kw, J);
    mbd__mat3_mul(A2, J, Kw);
    skew(Kn, Iv);
    double uh = 2.0 * mbd__dot3(u, h);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            B[3 * r + c] = A1[3 * r + c] - A2[3 * r + c] - u[r] * h[c] - h[r] * u[c]
                         - Kn[3 * r + c] + (r == c ? uh : 0.0);
    B[9] = Iv[3]; B[10] = Iv[4]; B[11] = Iv[5];
}

/* out = Bc x = [B11 x_w; 2 x_w x beta] */
static inline void B_apply(double out[6], const double B[12], const double x[6])
{
    mbd__mat3_vec(out, B, x);
    mbd__cross3(out + 3, x, B + 9);
    out[3] *= 2.0; out[4] *= 2.0; out[5] *= 2.0;
}

/* out = Bc^T y = [B11^T y_w + 2 beta x y_v; 0] */
static inline void Bt_apply(double out[6], const double B[12], const double y[6])
{
    double t[3];
    mbd__mat3t_vec(out, B, y);
    mbd__cross3(t, B + 9, y + 3);
    out[0] += 2.0 * t[0]; out[1] += 2.0 * t[1]; out[2] += 2.0 * t[2];
    out[3] = out[4] = out[5] = 0.0;
}

static inline void mat6_vec(double out[6], const double A[36], const double x[6])
{
    for (int r = 0; r < 6; r++)
        out[r] = dot6(A + 6 * r, x);
}

static inline void mat6t_vec(double out[6], const double A[36], const double x[6])
{
    for (int c = 0; c < 6; c++)
        out[c] = A[c] * x[0] + A[6 + c] * x[1] + A[12 + c] * x[2] + A[18 + c] * x[3]
               + A[24 + c] * x[4] + A[30 + c] * x[5];
}

static int check_inputs(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                        const double *qdd, const mbd_load *loads, int nloads, const char *fn)
{
    if (m && m->mimic)   /* the recursions here run on the full coordinates only */
        return mbd__mimic_unsupported(fn);
    int need_poses = 0;
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, qd, qdd, fn);
    if (!rc)
        rc = mbd__check_loads(m, loads, nloads, &need_poses, fn);
    return rc;
}

/* The whole computation: G, H (the columns for ancestors, which are also the base wrench's
 * derivatives) and IS, BS, LS (the rows for descendants) in the workspace. */
static void derivative_passes(const mbd_model *m, mbd_data *d, struct mbd__deriv_ws *w,
                              const double *q, const double *qd, const double *qdd,
                              const mbd_load *loads, int nloads)
{
    mbd__deriv_forward(m, d, w, q, qd, qdd, 1);
    apply_loads(m, d, w, loads, nloads);
    const int use_L = w->has_world_loads;
    for (int i = 0; i < m->nbody; i++)
        body_B(w->B[i], &w->Ic[i], w->v[i]);
    /* subtree sums: plain additions in world axes */
    for (int i = m->nbody - 1; i >= 0; i--) {
        const int p = m->body[i].parent;
        if (p < 0)
            continue;
        for (int k = 0; k < 6; k++)
            w->f[p][k] += w->f[i][k];
        mbd_inertia *Ip = &w->Ic[p];
        const mbd_inertia *Ii = &w->Ic[i];
        for (int k = 0; k < 9; k++)
            Ip->I[k] += Ii->I[k];
        for (int k = 0; k < 3; k++)
            Ip->h[k] += Ii->h[k];
        Ip->m += Ii->m;
        for (int k = 0; k < 12; k++)
            w->B[p][k] += w->B[i][k];
        if (use_L)
            for (int k = 0; k < 36; k++)
                w->L[p][k] += w->L[i][k];
    }
    for (int j = 0; j < m->nv; j++) {
        const int i = w->dof_body[j];
        const double *S = w->S + 6 * j;
        double *G = w->G + 6 * j, *H = w->H + 6 * j, t[6];
        /* G = S x* F + Bc psi + Ic chi - Lc S; H = Bc S + Ic phi */
        cross_force(G, S, w->f[i]);
        B_apply(t, w->B[i], w->psi + 6 * j);
        for (int r = 0; r < 6; r++)
            G[r] += t[r];
        mbd__inertia_apply(t, &w->Ic[i], w->chi + 6 * j);
        for (int r = 0; r < 6; r++)
            G[r] += t[r];
        B_apply(H, w->B[i], S);
        mbd__inertia_apply(t, &w->Ic[i], w->phi + 6 * j);
        for (int r = 0; r < 6; r++)
            H[r] += t[r];
        mbd__inertia_apply(w->IS + 6 * j, &w->Ic[i], S);
        Bt_apply(w->BS + 6 * j, w->B[i], S);
        if (use_L) {
            mat6_vec(t, w->L[i], S);
            for (int r = 0; r < 6; r++)
                G[r] -= t[r];
            mat6t_vec(w->LS + 6 * j, w->L[i], S);
        }
    }
}

/* The entries, packed per DOF so that each is one short dot product:
 * row k of a column j that moves S_k (j = k, an ancestor, a free joint's other turn):
 *   dq = R_k . Pq_j, dqd = R_k . Pd_j with R_k = [Ic S_k; (Bc^T S_k)_w],
 *   Pq_j = [chi_j; psi_j,w], Pd_j = [phi_j; S_j,w] (minus Lc^T S_k . S_j with world loads);
 * row k of a column j that leaves S_k alone (k an ancestor of j): S_k . G_j, S_k . H_j.
 * Rows of 12 (R, Pq, Pd) and 8 (S, G, H) doubles, zero-padded, four at a time. */
#define ROW 12
#define SROW 8
static void pack(const mbd_model *m, struct mbd__deriv_ws *w)
{
    for (int j = 0; j < m->nv; j++) {
        double *R = w->R + ROW * j, *P = w->P + 2 * ROW * j, *Sp = w->Sp + SROW * j;
        double *GH = w->GH + 2 * SROW * j;
        memcpy(R, w->IS + 6 * j, 6 * sizeof *R);
        memcpy(R + 6, w->BS + 6 * j, 3 * sizeof *R);
        memcpy(P, w->chi + 6 * j, 6 * sizeof *P);
        memcpy(P + 6, w->psi + 6 * j, 3 * sizeof *P);
        memcpy(P + ROW, w->phi + 6 * j, 6 * sizeof *P);
        memcpy(P + ROW + 6, w->S + 6 * j, 3 * sizeof *P);
        memcpy(Sp, w->S + 6 * j, 6 * sizeof *Sp);
        memcpy(GH, w->G + 6 * j, 6 * sizeof *GH);
        memcpy(GH + SROW, w->H + 6 * j, 6 * sizeof *GH);
    }
}


/* rq[j] = R . Pq_j, rqd[j] = R . Pd_j (either may be NULL) */
static inline void descendant_entry(const struct mbd__deriv_ws *w, const double *R, int k,
                                    int j, int use_L, double *rq, double *rqd)
{
    const double *P = w->P + 2 * ROW * j;
    if (rq) {
        double v = 0.0;
        for (int i = 0; i < ROW; i++)
            v += R[i] * P[i];
        if (use_L)
            v -= dot6(w->LS + 6 * k, w->S + 6 * j);
        rq[j] = v;
    }
    if (rqd) {
        double v = 0.0;
        for (int i = 0; i < ROW; i++)
            v += R[i] * P[ROW + i];
        rqd[j] = v;
    }
}

static void fill_matrices(const mbd_model *m, struct mbd__deriv_ws *w, double *dq,
                          double *dqd)
{
    const int nv = m->nv;
    const size_t nn = (size_t)nv * (size_t)nv;
    const int use_L = w->has_world_loads;
    if (dq)
        memset(dq, 0, nn * sizeof *dq);
    if (dqd)
        memset(dqd, 0, nn * sizeof *dqd);
    pack(m, w);
    for (int k = 0; k < nv; k++) {
        double *rq = dq ? dq + (size_t)k * nv : NULL, *rqd = dqd ? dqd + (size_t)k * nv : NULL;
        const double *R = w->R + ROW * k;
        /* columns that move S_k: k, its ancestors, and the rest of a free joint's turns */
        for (int j = k; j >= 0; j = m->dof_parent[j])
            descendant_entry(w, R, k, j, use_L, rq, rqd);
        if (w->rot_first[k] >= 0)
            for (int j = k + 1; j < w->rot_first[k] + 3; j++)
                descendant_entry(w, R, k, j, use_L, rq, rqd);
    }
    /* columns below k that leave S_k alone */
    for (int j = 0; j < nv; j++) {
        const double *GH = w->GH + 2 * SROW * j;
        const int block = w->rot_first[j];
        for (int k = m->dof_parent[j]; k >= 0; k = m->dof_parent[k]) {
            if (block >= 0 && w->rot_first[k] == block)
                continue;   /* the same free joint's turns: done above */
            const double *Sk = w->Sp + SROW * k;
            if (dq)
                dq[(size_t)k * nv + j] = dot6(Sk, GH);
            if (dqd)
                dqd[(size_t)k * nv + j] = dot6(Sk, GH + SROW);
        }
    }
}

static void fill_base(const mbd_model *m, const struct mbd__deriv_ws *w, double *dq,
                      double *dqd)
{
    const int nv = m->nv;
    for (int j = 0; j < nv; j++)
        for (int r = 0; r < 6; r++) {
            if (dq)
                dq[(size_t)r * nv + j] = w->G[6 * j + r];
            if (dqd)
                dqd[(size_t)r * nv + j] = w->H[6 * j + r];
        }
}

static int finish(mbd_data *d, const double *x, size_t n, const char *fn)
{
    d->wrench_valid = 0;
    if (x && !mbd__all_finite(x, (int)n))
        return mbd__fail(MBD_ERR_NONFINITE, "%s: a derivative overflowed", fn);
    return MBD_OK;
}

int mbd_inverse_dynamics_derivatives(const mbd_model *m, mbd_data *d, const double *q,
                                     const double *qd, const double *qdd,
                                     const mbd_load *loads, int nloads, double *dtau_dq,
                                     double *dtau_dqd)
{
    static const char *fn = "mbd_inverse_dynamics_derivatives";
    int rc = check_inputs(m, d, q, qd, qdd, loads, nloads, fn);
    if (rc)
        return rc;
    struct mbd__deriv_ws *w = mbd__deriv_workspace(m, d);
    if (!w)
        return MBD_ERR_NOMEM;
    derivative_passes(m, d, w, q, qd, qdd, loads, nloads);
    fill_matrices(m, w, dtau_dq, dtau_dqd);
    const size_t nn = (size_t)m->nv * (size_t)m->nv;
    rc = finish(d, dtau_dq, nn, fn);
    return rc ? rc : finish(d, dtau_dqd, nn, fn);
}

int mbd_base_wrench_derivatives(const mbd_model *m, mbd_data *d, const double *q,
                                const double *qd, const double *qdd, const mbd_load *loads,
                                int nloads, double *dw_dq, double *dw_dqd)
{
    static const char *fn = "mbd_base_wrench_derivatives";
    int rc = check_inputs(m, d, q, qd, qdd, loads, nloads, fn);
    if (rc)
        return rc;
    struct mbd__deriv_ws *w = mbd__deriv_workspace(m, d);
    if (!w)
        return MBD_ERR_NOMEM;
    derivative_passes(m, d, w, q, qd, qdd, loads, nloads);
    fill_base(m, w, dw_dq, dw_dqd);
    const size_t n6 = 6 * (size_t)m->nv;
    rc = finish(d, dw_dq, n6, fn);
    return rc ? rc : finish(d, dw_dqd, n6, fn);
}

int mbd_load_derivatives(const mbd_model *m, mbd_data *d, const double *q,
                         const mbd_load *loads, int nloads, double *dtau_dload,
                         double *dw_dload)
{
    static const char *fn = "mbd_load_derivatives";
    int rc = check_inputs(m, d, q, NULL, NULL, loads, nloads, fn);
    if (rc)
        return rc;
    struct mbd__deriv_ws *w = mbd__deriv_workspace(m, d);
    if (!w)
        return MBD_ERR_NOMEM;
    mbd__deriv_forward(m, d, w, q, NULL, NULL, 0);
    const int nv = m->nv, ncol = 6 * nloads;
    if (dtau_dload)
        memset(dtau_dload, 0, (size_t)nv * (size_t)ncol * sizeof *dtau_dload);
    for (int l = 0; l < nloads; l++) {
        const mbd_load *L = &loads[l];
        const int i = L->body;
        const double *R0 = d->R0[i], *p0 = d->p0[i];
        /* the load's world wrench about the origin is w = [T + P x F; F], with T, F its
           torque and force in world axes: the columns of dw/d(T, F), for T and F given in
           their axes */
        double P[3], R[9], cols[6][6];
        if (L->point_axes == MBD_AXES_WORLD) {
            memcpy(P, L->point, sizeof P);
        } else {
            mbd__mat3_vec(P, R0, L->point);
            for (int k = 0; k < 3; k++)
                P[k] += p0[k];
        }
        for (int r = 0; r < 9; r++)
            R[r] = L->vector_axes == MBD_AXES_WORLD ? (r % 4 == 0) : R0[r];
        for (int c = 0; c < 3; c++) {
            double e[3] = { R[c], R[3 + c], R[6 + c] };   /* column c of R */
            double *tc = cols[c], *fc = cols[3 + c];
            tc[0] = e[0]; tc[1] = e[1]; tc[2] = e[2]; tc[3] = tc[4] = tc[5] = 0.0;
            mbd__cross3(fc, P, e);
            fc[3] = e[0]; fc[4] = e[1]; fc[5] = e[2];
        }
        /* tau = ... - J^T w: -S_k . column for the DOFs k that carry the body */
        for (int c = 0; c < 6; c++) {
            if (dw_dload)
                for (int r = 0; r < 6; r++)
                    dw_dload[(size_t)r * ncol + 6 * l + c] = -cols[c][r];
            if (!dtau_dload)
                continue;
            for (int b = i; b >= 0; b = m->body[b].parent)
                for (int k = 0; k < m->body[b].nv; k++) {
                    const int j = m->body[b].vadr + k;
                    dtau_dload[(size_t)j * ncol + 6 * l + c] = -dot6(w->S + 6 * j, cols[c]);
                }
        }
    }
    d->wrench_valid = 0;
    return MBD_OK;
}

/* ---- forward dynamics ---- */

/* A = s M^-1 A for the row-major nv x nv A, with M factorised: its columns solved as rows
 * of the transpose */
static int solve_columns(const mbd_model *m, mbd_data *d, double *A, double s)
{
    const int nv = m->nv;
    for (int r = 0; r < nv; r++)
        for (int c = r + 1; c < nv; c++) {
            double t = A[(size_t)r * nv + c];
            A[(size_t)r * nv + c] = A[(size_t)c * nv + r];
            A[(size_t)c * nv + r] = t;
        }
    int rc = mbd_mass_solve(m, d, A, nv);
    if (rc)
        return rc;
    for (int r = 0; r < nv; r++) {
        A[(size_t)r * nv + r] *= s;
        for (int c = r + 1; c < nv; c++) {
            double t = A[(size_t)r * nv + c];
            A[(size_t)r * nv + c] = s * A[(size_t)c * nv + r];
            A[(size_t)c * nv + r] = s * t;
        }
    }
    return MBD_OK;
}

int mbd_forward_dynamics_derivatives(const mbd_model *m, mbd_data *d, const double *q,
                                     const double *qd, const double *tau,
                                     const mbd_load *loads, int nloads, double *qdd,
                                     double *dqdd_dq, double *dqdd_dqd, double *dqdd_dtau)
{
    static const char *fn = "mbd_forward_dynamics_derivatives";
    int rc = check_inputs(m, d, q, qd, NULL, loads, nloads, fn);
    if (!rc)
        rc = mbd__check_vector(tau, m->nv, 1, "tau", fn);
    if (rc)
        return rc;
    struct mbd__deriv_ws *w = mbd__deriv_workspace(m, d);
    if (!w)
        return MBD_ERR_NOMEM;
    double *acc = qdd ? qdd : w->scratch;
    /* qdd through CRBA, which leaves M(q) factorised for the solves */
    rc = mbd_forward_dynamics_crba(m, d, q, qd, tau, loads, nloads, acc);
    if (rc)
        return rc;
    if (dqdd_dq || dqdd_dqd) {
        derivative_passes(m, d, w, q, qd, acc, loads, nloads);
        fill_matrices(m, w, dqdd_dq, dqdd_dqd);
        if (dqdd_dq && (rc = solve_columns(m, d, dqdd_dq, -1.0)) != MBD_OK)
            return rc;
        if (dqdd_dqd && (rc = solve_columns(m, d, dqdd_dqd, -1.0)) != MBD_OK)
            return rc;
    }
    if (dqdd_dtau) {
        const int nv = m->nv;
        memset(dqdd_dtau, 0, (size_t)nv * (size_t)nv * sizeof *dqdd_dtau);
        for (int k = 0; k < nv; k++)
            dqdd_dtau[(size_t)k * nv + k] = 1.0;
        if ((rc = mbd_mass_solve(m, d, dqdd_dtau, nv)) != MBD_OK)   /* symmetric */
            return rc;
    }
    d->wrench_valid = 0;
    return MBD_OK;
}
