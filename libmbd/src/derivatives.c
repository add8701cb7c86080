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
 * dot product (theory.md). The cost is O(n d) for n DOFs at depth d.
 *
 * Three passes, each compiled into both kernel sets (kernels.h): forward (motion, psi, chi,
 * phi, the world inertias, wrenches and B; the entries' column operands), backward (the
 * subtree sums and each DOF's row operands, as soon as its body's sums are complete) and
 * the entries, along each DOF's path four DOFs at a time. This file has the scalar forms,
 * which the portable set runs; the AVX2 set runs the same equations with 3-vectors in
 * four-wide registers (kernels_derivatives.h). */
#include <math.h>
#include <string.h>

#include "derivatives_internal.h"
#include "kernels_derivatives.h"
#include "mimic.h"
#include "mbd_derivatives.h"

enum { NQ = MBD__DERIV_NQ, ND = MBD__DERIV_ND };   /* the column operands' components */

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
    mbd__free(w->colq);
    mbd__free(w->cold);
    mbd__free(w->colg);
    mbd__free(w->pose);
    mbd__free(w->subtree_last);
    mbd__free(w->rowR);
    mbd__free(w->Sb);
    mbd__free(w->GH);
    mbd__free(w->mot);
    mbd__free(w->still);
    mbd__free(w->rot_first);
    mbd__free(w->run_start);
    mbd__free(w->upper_first);
    mbd__free(w->lower_last);
    mbd__free(w->scratch);
    mbd__free(w);
}

struct mbd__deriv_ws *mbd__deriv_workspace(const mbd_model *m, mbd_data *d)
{
    if (d->deriv)
        return d->deriv;
    size_t n = (size_t)(m->nbody ? m->nbody : 1), nv = (size_t)(m->nv ? m->nv : 1);
    struct mbd__deriv_ws *w = mbd__calloc(1, sizeof *w);
    if (w) {
        const size_t ng = (nv + 3) / 4;   /* groups of four DOFs */
        w->v = mbd__calloc(n, sizeof *w->v);
        w->a = mbd__calloc(n, sizeof *w->a);
        w->f = mbd__calloc(n + 1, sizeof *w->f);   /* + 1: F_v's four-wide loads */
        w->Ic = mbd__calloc(n, sizeof *w->Ic);
        w->B = mbd__calloc(n, sizeof *w->B);
        w->L = mbd__calloc(n, sizeof *w->L);
        w->S = mbd__calloc(6 * nv + 2, sizeof *w->S);   /* + 2: S_v's four-wide loads */
        w->colq = mbd__calloc(4 * NQ * ng, sizeof *w->colq);
        w->cold = mbd__calloc(4 * ND * ng, sizeof *w->cold);
        w->colg = mbd__calloc(4 * ND * ng, sizeof *w->colg);
        w->pose = mbd__calloc(n, sizeof *w->pose);
        w->subtree_last = mbd__calloc(nv, sizeof *w->subtree_last);
        w->rowR = mbd__calloc(16 * nv, sizeof *w->rowR);
        w->GH = mbd__calloc(12 * nv + 4, sizeof *w->GH);   /* + 4: H_v's */
        w->mot = mbd__calloc(20 * nv, sizeof *w->mot);
        w->still = mbd__calloc(nv, sizeof *w->still);
        w->rot_first = mbd__calloc(nv, sizeof *w->rot_first);
        w->run_start = mbd__calloc(nv, sizeof *w->run_start);
        w->upper_first = mbd__calloc(nv, sizeof *w->upper_first);
        w->lower_last = mbd__calloc(nv, sizeof *w->lower_last);
        w->scratch = mbd__calloc(nv, sizeof *w->scratch);
        w->Sb = mbd__calloc(24 * nv, sizeof *w->Sb);
    }
    if (!w || !w->v || !w->a || !w->f || !w->Ic || !w->B || !w->L || !w->pose || !w->S ||
        !w->colq || !w->cold || !w->colg || !w->rowR || !w->GH || !w->mot || !w->still ||
        !w->rot_first || !w->run_start || !w->upper_first || !w->lower_last ||
        !w->subtree_last || !w->scratch || !w->Sb) {
        mbd__deriv_free(w);
        mbd__fail(MBD_ERR_NOMEM, "derivatives: out of memory for the workspace");
        return NULL;
    }
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        for (int k = 0; k < b->nv; k++) {
            w->has_free |= b->type == MBD_JOINT_FREE;
            /* a free joint's rotations (its DOFs 3-5) form one block of mutual ancestors */
            w->rot_first[b->vadr + k] = b->type == MBD_JOINT_FREE && k >= 3 ? b->vadr + 3 : -1;
        }
    }
    w->dof_path = 1;
    for (int j = 0; j < m->nv; j++) {
        const int p = m->dof_parent[j], r = w->rot_first[j];
        w->dof_path &= p == j - 1;
        w->run_start[j] = j > 0 && p == j - 1 ? w->run_start[j - 1] : j;
        w->upper_first[j] = r >= 0 ? m->dof_parent[r] : p;
        w->lower_last[j] = r >= 0 ? r + 2 : j;
        w->subtree_last[j] = j;
        w->scratch[j] = 1.0;   /* the subtree's size, while the workspace is new */
    }
    for (int j = m->nv - 1; j >= 0; j--) {
        const int p = m->dof_parent[j];
        if (p >= 0) {
            if (w->subtree_last[j] > w->subtree_last[p])
                w->subtree_last[p] = w->subtree_last[j];
            w->scratch[p] += w->scratch[j];
        }
    }
    w->dof_dfs = 1;
    for (int j = 0; j < m->nv; j++)
        w->dof_dfs &= w->subtree_last[j] - j + 1 == (int)w->scratch[j];
    d->deriv = w;
    return w;
}

/* ---- small spatial helpers (outputs never alias inputs) ---- */

/* out = v x* f = [w x n + u x g; w x g] */
MBD__INLINE void cross_force(double out[6], const double v[6], const double f[6])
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

/* The body's inertia about the world origin in world axes, X^T I X with X the world ->
 * body transform {R0^T, p0}: J0 = R0 J R0^T shifted to the origin, h0 = R0 h + m p0.
 * J0 is symmetric: one triangle computed, mirrored. */
MBD__INLINE void world_inertia(mbd_inertia *out, const double R0[9], const double p[3],
                               const mbd_inertia *I)
{
    const double *J = I->I, m = I->m;
    double h[3], T[9];
    mbd__mat3_vec(h, R0, I->h);
    mbd__mat3_mul(T, R0, J);
    const double diag = m * mbd__dot3(p, p) + 2.0 * mbd__dot3(p, h);
    MBD__UNROLL
    for (int r = 0; r < 3; r++)
        MBD__UNROLL
        for (int c = r; c < 3; c++) {
            double x = T[3 * r] * R0[3 * c] + T[3 * r + 1] * R0[3 * c + 1]
                     + T[3 * r + 2] * R0[3 * c + 2] - m * p[r] * p[c] - h[r] * p[c]
                     - p[r] * h[c];
            if (r == c)
                x += diag;
            out->I[3 * r + c] = out->I[3 * c + r] = x;
        }
    MBD__UNROLL
    for (int k = 0; k < 3; k++)
        out->h[k] = h[k] + m * p[k];
    out->m = m;
}

/* B(v) for one body, world axes: B x = v x* (I x) - I (v x x) + x x* (I v), the derivative
 * of v x* I v + I a in the directions the recursion needs. Its blocks reduce to
 * B = [B11, 0; -2 [beta], 0] with beta = (I v)_linear and
 * B11 = [w] J - J [w] + 2 (u.h) 1 - u h^T - h u^T - [n], n = (I v)_angular (theory.md),
 * kept as its symmetric part Ms = K + K^T + 2 (u.h) 1 - u h^T - h u^T with K = [w] J
 * (-J [w] = K^T for the symmetric J) and n: B[0..8] Ms (row-major), B[9..11] n,
 * B[12..14] beta, B[15] a spare (four-wide loads). */
MBD__INLINE void body_B(double B[16], const mbd_inertia *I, const double v[6])
{
    const double *w = v, *u = v + 3, *J = I->I, *h = I->h;
    double *n = B + 9, *beta = B + 12, K[9];
    mbd__cross3(n, h, u);
    MBD__UNROLL
    for (int r = 0; r < 3; r++)
        n[r] += J[3 * r] * w[0] + J[3 * r + 1] * w[1] + J[3 * r + 2] * w[2];
    mbd__cross3(beta, w, h);
    MBD__UNROLL
    for (int r = 0; r < 3; r++)
        beta[r] += I->m * u[r];   /* m u - h x w */
    MBD__UNROLL
    for (int c = 0; c < 3; c++) {   /* K = [w] J, column by column: w x J_c */
        K[c] = w[1] * J[6 + c] - w[2] * J[3 + c];
        K[3 + c] = w[2] * J[c] - w[0] * J[6 + c];
        K[6 + c] = w[0] * J[3 + c] - w[1] * J[c];
    }
    const double uh = 2.0 * mbd__dot3(u, h);
    B[0] = 2.0 * (K[0] - u[0] * h[0]) + uh;
    B[4] = 2.0 * (K[4] - u[1] * h[1]) + uh;
    B[8] = 2.0 * (K[8] - u[2] * h[2]) + uh;
    B[1] = B[3] = K[1] + K[3] - u[0] * h[1] - h[0] * u[1];
    B[2] = B[6] = K[2] + K[6] - u[0] * h[2] - h[0] * u[2];
    B[5] = B[7] = K[5] + K[7] - u[1] * h[2] - h[1] * u[2];
    B[15] = 0.0;
}

/* body i's world inertia, wrench (without loads) and B from its world motion v, a */
MBD__INLINE void body_terms_of(const int ks, struct mbd__deriv_ws *w, const mbd_model *m,
                               const mbd_data *d, int i, const double v[8], const double a[8])
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__deriv_body_terms_at4(w, m, d, i, v, a);
        return;
    }
#endif
    (void)ks;
    world_inertia(&w->Ic[i], d->R0[i], d->p0[i], &m->inertia[i]);
    mbd__body_wrench(w->f[i], &w->Ic[i], v, a);
    body_B(w->B[i], &w->Ic[i], v);
}

/* out = Bc x = [Ms x_w - n x x_w; 2 x_w x beta] (x_w alone: 3 numbers) */
MBD__INLINE void B_apply(double out[6], const double B[16], const double x[3])
{
    double t[3];
    mbd__mat3_vec(out, B, x);
    mbd__cross3(t, B + 9, x);
    out[0] -= t[0]; out[1] -= t[1]; out[2] -= t[2];
    mbd__cross3(out + 3, x, B + 12);
    out[3] *= 2.0; out[4] *= 2.0; out[5] *= 2.0;
}

/* out = (Bc^T y)_w = Ms y_w + n x y_w + 2 beta x y_v (its linear part is zero) */
MBD__INLINE void Bt_apply(double out[3], const double B[16], const double y[6])
{
    double t[3], t2[3];
    mbd__mat3_vec(out, B, y);
    mbd__cross3(t, B + 9, y);
    mbd__cross3(t2, B + 12, y + 3);
    out[0] += t[0] + 2.0 * t2[0]; out[1] += t[1] + 2.0 * t2[1]; out[2] += t[2] + 2.0 * t2[2];
}

MBD__INLINE void mat6_vec(double out[6], const double A[36], const double x[6])
{
    MBD__UNROLL
    for (int r = 0; r < 6; r++)
        out[r] = dot6(A + 6 * r, x);
}

MBD__INLINE void mat6t_vec(double out[6], const double A[36], const double x[6])
{
    MBD__UNROLL
    for (int c = 0; c < 6; c++)
        out[c] = A[c] * x[0] + A[6 + c] * x[1] + A[12 + c] * x[2] + A[18 + c] * x[3]
               + A[24 + c] * x[4] + A[30 + c] * x[5];
}

/* ---- the world-axes forward pass (shared with regressor.c) ---- */

/* The AVX2 set's passes keep each DOF's vectors (mot and S forward, GH backward) and form
 * their column operands four DOFs at a time at the end of the pass (forward or not); the
 * scalar forms store them one DOF at a time. */
MBD__INLINE void group_columns_of(const int ks, struct mbd__deriv_ws *w, int nv, int forward)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__deriv_columns4(w, nv, forward);
        return;
    }
#endif
    (void)ks, (void)w, (void)nv, (void)forward;
}

/* DOF j's motion terms: in mot (20 each: chi_w, chi_v, psi_w, phi_w, phi_v, four apart)
 * for the backward pass, and as column operands (colq, cold) for the entries */
MBD__INLINE void store_motion(struct mbd__deriv_ws *w, int j, const double chi[6],
                              const double psi[6], const double phi[6])
{
    double *mo = w->mot + 20 * (size_t)j;
    double *cq = w->colq + mbd__deriv_column_at(NQ, j), *cd = w->cold + mbd__deriv_column_at(ND, j);
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {
        mo[r] = chi[r];
        mo[4 + r] = chi[3 + r];
        mo[8 + r] = psi[r];
        mo[12 + r] = phi[r];
        mo[16 + r] = phi[3 + r];
        cq[4 * r] = chi[r];
        cq[4 * (3 + r)] = chi[3 + r];
        cq[4 * (6 + r)] = psi[r];
        cd[4 * r] = phi[r];
        cd[4 * (3 + r)] = phi[3 + r];
    }
}

MBD__INLINE int forward_impl(const int ks, const int far, const mbd_model *m, mbd_data *d,
                             struct mbd__deriv_ws *w, const double *q, const double *qd,
                             const double *qdd, int want_psi, int need_poses)
{
    (void)ks, (void)far;
    /* the AVX2 set takes the poses it needs on its way when no one else reads them (loads,
       the regressor, a free joint's scalar steps): d's stay marked stale */
    const int own_poses = ks == MBD__KERNELS_AVX2 && want_psi && !need_poses && !w->has_free;
    static const double rest[8] = { 0 };   /* 8 wide as w->v, w->a */
    const double grav[8] = { 0, 0, 0, -m->gravity[0], -m->gravity[1], -m->gravity[2], 0, 0 };
    if (!qd)
        qd = d->zero_rates;
    if (!qdd)
        qdd = d->zero_rates;
    mbd__joint_transforms(m, d, q);   /* inline: compiled into each kernel set */
    if (!own_poses)
        mbd__world_poses(m, d);
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        const int p = b->parent;
        const double *vp = p < 0 ? rest : w->v[p], *ap = p < 0 ? grav : w->a[p];
        double *vc = w->v[i], *ac = w->a[i], t[6];
        /* the chain of DOFs: S_j moves with the frame before it (v^-, a^-), so dS_j/dt =
           v^- x S_j = psi_j, chi_j = a^- x S_j + v^- x psi_j, phi_j = 2 psi_j. Known
           zeros mark the DOFs that need less (still): psi = phi = 0 while a root's frame
           has not moved (v^- = 0), and chi = 0 too for a translation while it has not
           turned (v^-, a^- without angular part: a root's first translations) */
        int v_zero = p < 0, w_zero = p < 0;
#if defined(MBD__HAVE_AVX2_SET)
        if (ks == MBD__KERNELS_AVX2 && b->type != MBD_JOINT_FREE) {
            mbd__deriv_body_forward4(w, m, d, i, own_poses, qd, qdd, want_psi, vp, ap, vc, ac);
            continue;
        }
#endif
        const double *R0 = d->R0[i], *p0 = d->p0[i];
        memcpy(vc, vp, 6 * sizeof *vc);
        memcpy(ac, ap, 6 * sizeof *ac);
        /* S in world axes about the world origin: [R0 s_w; p0 x (R0 s_w) + R0 s_v] */
        for (int k = 0; k < b->nv; k++) {
            const double *s = d->S + 6 * (b->vadr + k);
            double *S = w->S + 6 * (b->vadr + k);
            mbd__mat3_vec(S, R0, s);
            mbd__mat3_vec(t, R0, s + 3);
            mbd__cross3(S + 3, p0, S);
            S[3] += t[0]; S[4] += t[1]; S[5] += t[2];
            if (want_psi) {
                double *cd = w->cold + mbd__deriv_column_at(ND, b->vadr + k);
                MBD__UNROLL
                for (int r = 0; r < 6; r++)
                    cd[4 * (6 + r)] = S[r];
            }
        }
        const int nchain = b->type == MBD_JOINT_FREE ? 3 : b->nv;
        for (int k = 0; k < nchain; k++) {
            const int j = b->vadr + k;
            const double *S = w->S + 6 * j;
            const int s_turns = !mbd__deriv_is_zero3(d->S + 6 * j);
            double ps[6] = { 0 };
            if (!v_zero && !(w_zero && !s_turns))
                mbd__cross_motion(ps, vc, S);
            if (want_psi) {
                double chi[6] = { 0 }, phi[6];
                const int still = w_zero && !s_turns ? 2 : v_zero;
                w->still[j] = (unsigned char)still;
                if (still < 2)
                    mbd__cross_motion(chi, ac, S);
                if (!still) {
                    mbd__cross_motion(t, vc, ps);
                    MBD__UNROLL
                    for (int r = 0; r < 6; r++)
                        chi[r] += t[r];
                }
                MBD__UNROLL
                for (int r = 0; r < 6; r++)
                    phi[r] = 2.0 * ps[r];
                store_motion(w, j, chi, ps, phi);
            }
            MBD__UNROLL
            for (int r = 0; r < 6; r++) {
                ac[r] += S[r] * qdd[j] + ps[r] * qd[j];
                vc[r] += S[r] * qd[j];
            }
            v_zero = v_zero && qd[j] == 0.0;
            w_zero = w_zero && !s_turns;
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
                MBD__UNROLL
                for (int r = 0; r < 6; r++) {
                    vc[r] += S[r] * qd[j];
                    ac[r] += S[r] * qdd[j];
                }
            }
            MBD__UNROLL
            for (int r = 0; r < 6; r++)
                wr[r] = vc[r] - vt[r];
            mbd__cross_motion(t, vt, wr);
            MBD__UNROLL
            for (int r = 0; r < 6; r++)
                ac[r] += t[r];
            if (want_psi) {
                /* a turn about a body axis moves the frame after the translations' body:
                   psi = v^t x S, chi = a^t x S + v^t x psi, phi = (v^t + v) x S */
                double vs[6];
                MBD__UNROLL
                for (int r = 0; r < 6; r++)
                    vs[r] = vt[r] + vc[r];
                for (int k = 3; k < 6; k++) {
                    const int j = b->vadr + k;
                    const double *S = w->S + 6 * j;
                    double ps[6], chi[6], phi[6];
                    w->still[j] = 0;
                    mbd__cross_motion(ps, vt, S);
                    mbd__cross_motion(chi, at, S);
                    mbd__cross_motion(t, vt, ps);
                    MBD__UNROLL
                    for (int r = 0; r < 6; r++)
                        chi[r] += t[r];
                    mbd__cross_motion(phi, vs, S);
                    store_motion(w, j, chi, ps, phi);
                }
            }
        }
        if (!want_psi)
            continue;   /* the regressor needs only the motion */
        body_terms_of(ks, w, m, d, i, vc, ac);
    }
    if (want_psi)
        group_columns_of(ks, w, m->nv, 1);
    return 0;
}

#define FORWARD_PARAMS const mbd_model *m, mbd_data *d, struct mbd__deriv_ws *w, \
    const double *q, const double *qd, const double *qdd, int want_psi, int need_poses
#define FORWARD_ARGS m, d, w, q, qd, qdd, want_psi, need_poses
MBD__KERNEL_COPIES(int, forward_dispatch, forward_impl, FORWARD_PARAMS, FORWARD_ARGS)

void mbd__deriv_forward(const mbd_model *m, mbd_data *d, struct mbd__deriv_ws *w,
                        const double *q, const double *qd, const double *qdd, int want_psi)
{
    (void)forward_dispatch(m, d, w, q, qd, qdd, want_psi, 1);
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
        MBD__UNROLL
        for (int k = 0; k < 3; k++)
            ww[k] += t[k];
        MBD__UNROLL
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
            MBD__UNROLL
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
            MBD__UNROLL
            for (int r = 0; r < 3; r++)
                MBD__UNROLL
                for (int c = 0; c < 3; c++) {
                    D[6 * r + c] += KT[3 * r + c] + A[3 * r + c];
                    D[6 * (3 + r) + c] += KF[3 * r + c];
                }
        }
        if (point_world) {
            /* point fixed in the world, vectors turning: D S = [F x (v + w x P); 0], i.e.
               [[-[F][P], [F]]; 0] */
            mbd__mat3_mul(A, KF, KP);
            MBD__UNROLL
            for (int r = 0; r < 3; r++)
                MBD__UNROLL
                for (int c = 0; c < 3; c++) {
                    D[6 * r + c] -= A[3 * r + c];
                    D[6 * r + 3 + c] += KF[3 * r + c];
                }
        }
    }
}

/* ---- the derivative algorithm ---- */

MBD__INLINE int check_inputs(const mbd_model *m, mbd_data *d, const double *q,
                             const double *qd, const double *qdd, const mbd_load *loads,
                             int nloads, const char *fn)
{
    if (m && m->mimic)   /* the recursions here run on the full coordinates only */
        return mbd__mimic_unsupported(fn);
    int need_poses = 0;
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, qd, qdd, fn);
    if (!rc && nloads != 0)   /* no loads (nloads 0) pass */
        rc = mbd__check_loads(m, loads, nloads, &need_poses, fn);
    return rc;
}

/* Leaves to root: each body's subtree sums F, Ic, Bc, Lc are complete when it is reached
 * (plain additions in world axes); then its DOFs' row operands Ic S, (Bc^T S)_w, Lc^T S
 * and G = S x* F + Bc psi + Ic chi - Lc S, H = Bc S + Ic phi, which are also the columns
 * of the base wrench's derivatives. */

/* body b's DOFs' row operands from its subtree sums F, B and I */
MBD__INLINE void body_rows_of(const int ks, struct mbd__deriv_ws *w, const mbd_body *b,
                              const double *F, const double *B, const mbd_inertia *I)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__deriv_body_rows4(w, b, F, B, I);
        return;
    }
#endif
    (void)ks;
    for (int k = 0; k < b->nv; k++) {
        const int j = b->vadr + k;
        const double *S = w->S + 6 * j, *mo = w->mot + 20 * (size_t)j;
        double *R = w->rowR + 16 * j, *G = w->GH + 12 * j, *H = G + 6, t[6], x[6];
        mbd__inertia_apply(R, I, S);
        Bt_apply(R + 6, B, S);
        cross_force(G, S, F);
        B_apply(H, B, S);
        const int still = w->still[j];
        if (still < 2) {
            MBD__UNROLL
            for (int r = 0; r < 3; r++) {
                x[r] = mo[r];
                x[3 + r] = mo[4 + r];
            }
            mbd__inertia_apply(t, I, x);
            MBD__UNROLL
            for (int r = 0; r < 6; r++)
                G[r] += t[r];
        }
        if (!still) {
            B_apply(t, B, mo + 8);
            MBD__UNROLL
            for (int r = 0; r < 6; r++)
                G[r] += t[r];
            MBD__UNROLL
            for (int r = 0; r < 3; r++) {
                x[r] = mo[12 + r];
                x[3 + r] = mo[16 + r];
            }
            mbd__inertia_apply(t, I, x);
            MBD__UNROLL
            for (int r = 0; r < 6; r++)
                H[r] += t[r];
        }
    }
}

/* body i's subtree sums added to its parent p's */
MBD__INLINE void add_to_parent_of(const int ks, struct mbd__deriv_ws *w, int i, int p,
                                  int use_L)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__deriv_add_to_parent4(w, i, p, use_L);
        return;
    }
#endif
    (void)ks;
    const double *F = w->f[i], *B = w->B[i], *L = w->L[i];
    const mbd_inertia *I = &w->Ic[i];
    MBD__UNROLL
    for (int k = 0; k < 6; k++)
        w->f[p][k] += F[k];
    mbd_inertia *Ip = &w->Ic[p];
    MBD__UNROLL
    for (int k = 0; k < 9; k++)
        Ip->I[k] += I->I[k];
    MBD__UNROLL
    for (int k = 0; k < 3; k++)
        Ip->h[k] += I->h[k];
    Ip->m += I->m;
    MBD__UNROLL
    for (int k = 0; k < 15; k++)
        w->B[p][k] += B[k];
    if (use_L)
        MBD__UNROLL
        for (int k = 0; k < 36; k++)
            w->L[p][k] += L[k];
}

MBD__INLINE int backward_impl(const int ks, const int far, const mbd_model *m,
                              struct mbd__deriv_ws *w)
{
    (void)ks, (void)far;
    const int use_L = w->has_world_loads;
    for (int i = m->nbody - 1; i >= 0; i--) {
        const mbd_body *b = &m->body[i];
        const double *L = w->L[i];
        /* the sums first: the rows' loads of them then come a body after the children's
           stores into them, not right after (the four-wide loads span two stores each) */
        if (b->parent >= 0)
            add_to_parent_of(ks, w, i, b->parent, use_L);
        body_rows_of(ks, w, b, w->f[i], w->B[i], &w->Ic[i]);
        if (use_L)
            for (int k = 0; k < b->nv; k++) {
                const int j = b->vadr + k;
                const double *S = w->S + 6 * j;
                double *R = w->rowR + 16 * j, *G = w->GH + 12 * j, t[6];
                mat6_vec(t, L, S);
                MBD__UNROLL
                for (int r = 0; r < 6; r++)
                    G[r] -= t[r];
                mat6t_vec(R + 9, L, S);
            }
        if (ks != MBD__KERNELS_AVX2)   /* the AVX2 set's are formed at the end */
            for (int k = 0; k < b->nv; k++) {   /* G, H as column operands too */
                const int j = b->vadr + k;
                double *cg = w->colg + mbd__deriv_column_at(ND, j);
                MBD__UNROLL
                for (int r = 0; r < 12; r++)
                    cg[4 * r] = w->GH[12 * j + r];
            }
    }
    group_columns_of(ks, w, m->nv, 0);
    return 0;
}

#define BACKWARD_PARAMS const mbd_model *m, struct mbd__deriv_ws *w
#define BACKWARD_ARGS m, w
MBD__KERNEL_COPIES(int, backward_dispatch, backward_impl, BACKWARD_PARAMS, BACKWARD_ARGS)

/* The whole computation: the column operands (forward) and the row operands (backward)
 * in the workspace. */
static void derivative_passes(const mbd_model *m, mbd_data *d, struct mbd__deriv_ws *w,
                              const double *q, const double *qd, const double *qdd,
                              const mbd_load *loads, int nloads)
{
    (void)forward_dispatch(m, d, w, q, qd, qdd, 1, nloads > 0);
    apply_loads(m, d, w, loads, nloads);
    (void)backward_dispatch(m, w);
}

/* ---- the entries ----
 * Row k of a column j that moves S_k (j = k, an ancestor, a free joint's other turn):
 *   dq = R_k . [chi_j; psi_j,w] - (Lc^T S_k) . S_j,  dqd = R_k . [phi_j; S_j,w]
 * with R_k = [Ic S_k; (Bc^T S_k)_w]; row k of a column j that leaves S_k alone (k an
 * ancestor of j): S_k . G_j, S_k . H_j. Both kinds are walked along j's or k's path to
 * the root in runs of consecutive DOFs, whose column operands are four-wide loads: the
 * first kind fills runs of row k, the second runs of column k. */

/* row k's entries in the columns lo..hi, which move S_k: group by group, the lanes of a
 * group outside lo..hi computed and not stored */
MBD__INLINE void lower_run(const int ks, const int use_L, const struct mbd__deriv_ws *w,
                           const double *R, int lo, int hi, double *rq, double *rqd,
                           mbd__deriv_finite *fin)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__deriv_lower_run4(use_L, w, R, lo, hi, rq, rqd, fin);
        return;
    }
#endif
    (void)ks;
    double r[15];
    MBD__UNROLL
    for (int c = 0; c < 9; c++)
        r[c] = R[c];
    if (use_L)
        MBD__UNROLL
        for (int c = 9; c < 15; c++)
            r[c] = R[c];
    for (int g = lo >> 2; g <= hi >> 2; g++) {
        const double *Q = w->colq + 4 * NQ * (size_t)g, *D = w->cold + 4 * ND * (size_t)g;
        const int a = g == lo >> 2 ? lo & 3 : 0, b = g == hi >> 2 ? hi & 3 : 3;
        for (int l = a; l <= b; l++) {
            double x = r[0] * Q[l], y = r[0] * D[l];
            MBD__UNROLL
            for (int c = 1; c < 9; c++) {
                x += r[c] * Q[4 * c + l];
                y += r[c] * D[4 * c + l];
            }
            if (use_L)
                MBD__UNROLL
                for (int c = 0; c < 6; c++)
                    x -= r[9 + c] * D[4 * (6 + c) + l];
            if (rq) {
                rq[4 * g + l] = x;
                fin->s += x - x;
            }
            if (rqd) {
                rqd[4 * g + l] = y;
                fin->s += y - y;
            }
        }
    }
}

/* row k's entries in the columns lo..hi, descendants of k that leave S_k alone (the DOFs
 * in depth-first order: a subtree is a range of columns) */
MBD__INLINE void upper_row(const int ks, const struct mbd__deriv_ws *w, const double *S,
                           int lo, int hi, double *rq, double *rqd, mbd__deriv_finite *fin)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__deriv_upper_row4(w, S, lo, hi, rq, rqd, fin);
        return;
    }
#endif
    (void)ks;
    double s[6];
    MBD__UNROLL
    for (int c = 0; c < 6; c++)
        s[c] = S[c];
    for (int g = lo >> 2; g <= hi >> 2; g++) {
        const double *GH = w->colg + 4 * ND * (size_t)g;
        const int a = g == lo >> 2 ? lo & 3 : 0, b = g == hi >> 2 ? hi & 3 : 3;
        for (int l = a; l <= b; l++) {
            double x = s[0] * GH[l], y = s[0] * GH[24 + l];
            MBD__UNROLL
            for (int c = 1; c < 6; c++) {
                x += s[c] * GH[4 * c + l];
                y += s[c] * GH[24 + 4 * c + l];
            }
            if (rq) {
                rq[4 * g + l] = x;
                fin->s += x - x;
            }
            if (rqd) {
                rqd[4 * g + l] = y;
                fin->s += y - y;
            }
        }
    }
}

/* column k's entries in the rows lo..hi, ancestors of k that it leaves alone (any order
 * of the DOFs) */
MBD__INLINE void upper_run(const int ks, const struct mbd__deriv_ws *w, const double *G,
                           int lo, int hi, int nv, int k, double *dq, double *dqd,
                           mbd__deriv_finite *fin)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__deriv_upper_run4(w, G, lo, hi, nv, k, dq, dqd, fin);
        return;
    }
#endif
    (void)ks;
    for (int j = lo; j <= hi; j++) {
        const double *Sc = w->cold + mbd__deriv_column_at(ND, j) + 4 * 6;
        double x = G[0] * Sc[0], y = G[6] * Sc[0];
        MBD__UNROLL
        for (int c = 1; c < 6; c++) {
            x += G[c] * Sc[4 * c];
            y += G[6 + c] * Sc[4 * c];
        }
        if (dq)
            dq[(size_t)j * nv + k] = x;
        if (dqd)
            dqd[(size_t)j * nv + k] = y;
        fin->s += (x - x) + (y - y);
    }
}

/* Both matrices (either may be NULL); 1 if all their entries are finite */
MBD__INLINE int fill_impl(const int ks, const int far, const mbd_model *m,
                          const struct mbd__deriv_ws *w, double *dq, double *dqd)
{
    (void)far;
    const int nv = m->nv, use_L = w->has_world_loads;
    const size_t nn = (size_t)nv * (size_t)nv;
    if (!w->dof_path) {   /* on one path every pair is an ancestor and a descendant */
        if (dq)
            memset(dq, 0, nn * sizeof *dq);
        if (dqd)
            memset(dqd, 0, nn * sizeof *dqd);
    }
    mbd__deriv_finite fin;
    mbd__deriv_finite_init(&fin);
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2 && w->dof_path && dq && dqd) {   /* whole rows, one sweep each */
        mbd__deriv_path_rows4(w, nv, dq, dqd, &fin, use_L);
        return isfinite(mbd__deriv_finite_total(&fin));
    }
#endif
    for (int k = 0; k < nv; k++) {
        const double *R = w->rowR + 16 * k;
        double *rq = dq ? dq + (size_t)k * nv : NULL, *rqd = dqd ? dqd + (size_t)k * nv : NULL;
        if (w->still[k] == 2 && !use_L) {
            /* S_k and its ancestors are a root's translations before any turn: the products
               of chi = psi = phi = 0 and S_w = 0 are zeros (the same in the AVX2 set) */
            for (int j = k; j >= 0; j = m->dof_parent[j]) {
                if (rq)
                    rq[j] = 0.0;
                if (rqd)
                    rqd[j] = 0.0;
            }
        } else
        for (int hi = w->lower_last[k], lo; hi >= 0; hi = m->dof_parent[lo]) {
            lo = w->run_start[hi];
            if (use_L)
                lower_run(ks, 1, w, R, lo, hi, rq, rqd, &fin);
            else
                lower_run(ks, 0, w, R, lo, hi, rq, rqd, &fin);
        }
        if (w->dof_dfs) {
            if (w->subtree_last[k] > w->lower_last[k])
                upper_row(ks, w, w->S + 6 * k, w->lower_last[k] + 1, w->subtree_last[k], rq,
                          rqd, &fin);
            continue;
        }
        for (int hi = w->upper_first[k], lo; hi >= 0; hi = m->dof_parent[lo]) {
            lo = w->run_start[hi];
            upper_run(ks, w, w->GH + 12 * k, lo, hi, nv, k, dq, dqd, &fin);
        }
    }
    return isfinite(mbd__deriv_finite_total(&fin));
}

#define FILL_PARAMS const mbd_model *m, const struct mbd__deriv_ws *w, double *dq, double *dqd
#define FILL_ARGS m, w, dq, dqd
MBD__KERNEL_COPIES(int, fill_dispatch, fill_impl, FILL_PARAMS, FILL_ARGS)

/* mbd_inverse_dynamics_derivatives whole in one kernel copy, its checks too: one call and
 * one prologue instead of several */
MBD__INLINE int id_derivatives_impl(const int ks, const int far, const mbd_model *m,
                                    mbd_data *d, const double *q, const double *qd,
                                    const double *qdd, const mbd_load *loads, int nloads,
                                    double *dq, double *dqd)
{
    static const char *fn = "mbd_inverse_dynamics_derivatives";
    const int rc = check_inputs(m, d, q, qd, qdd, loads, nloads, fn);
    if (rc)
        return rc;
    struct mbd__deriv_ws *w = d->deriv ? d->deriv : mbd__deriv_workspace(m, d);
    if (!w)
        return MBD_ERR_NOMEM;
    (void)forward_impl(ks, far, m, d, w, q, qd, qdd, 1, nloads > 0);
    apply_loads(m, d, w, loads, nloads);
    (void)backward_impl(ks, far, m, w);
    const int finite = fill_impl(ks, far, m, w, dq, dqd);
    d->wrench_valid = 0;
    if (!finite)
        return mbd__fail(MBD_ERR_NONFINITE, "%s: a derivative overflowed", fn);
    return MBD_OK;
}

#define ID_DERIVATIVES_PARAMS const mbd_model *m, mbd_data *d, const double *q, \
    const double *qd, const double *qdd, const mbd_load *loads, int nloads, double *dq, \
    double *dqd
#define ID_DERIVATIVES_ARGS m, d, q, qd, qdd, loads, nloads, dq, dqd
MBD__KERNEL_COPIES(int, id_derivatives_dispatch, id_derivatives_impl, ID_DERIVATIVES_PARAMS,
                   ID_DERIVATIVES_ARGS)

static int fill_matrices(const mbd_model *m, mbd_data *d, const struct mbd__deriv_ws *w,
                         double *dq, double *dqd, const char *fn)
{
    d->wrench_valid = 0;
    if (!fill_dispatch(m, w, dq, dqd))
        return mbd__fail(MBD_ERR_NONFINITE, "%s: a derivative overflowed", fn);
    return MBD_OK;
}

static void fill_base(const mbd_model *m, const struct mbd__deriv_ws *w, double *dq,
                      double *dqd)
{
    const int nv = m->nv;
    for (int j = 0; j < nv; j++)
        MBD__UNROLL
        for (int r = 0; r < 6; r++) {
            if (dq)
                dq[(size_t)r * nv + j] = w->GH[12 * j + r];
            if (dqd)
                dqd[(size_t)r * nv + j] = w->GH[12 * j + 6 + r];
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
    return id_derivatives_dispatch(m, d, q, qd, qdd, loads, nloads, dtau_dq, dtau_dqd);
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
            MBD__UNROLL
            for (int k = 0; k < 3; k++)
                P[k] += p0[k];
        }
        MBD__UNROLL
        for (int r = 0; r < 9; r++)
            R[r] = L->vector_axes == MBD_AXES_WORLD ? (r % 4 == 0) : R0[r];
        MBD__UNROLL
        for (int c = 0; c < 3; c++) {
            double e[3] = { R[c], R[3 + c], R[6 + c] };   /* column c of R */
            double *tc = cols[c], *fc = cols[3 + c];
            tc[0] = e[0]; tc[1] = e[1]; tc[2] = e[2]; tc[3] = tc[4] = tc[5] = 0.0;
            mbd__cross3(fc, P, e);
            fc[3] = e[0]; fc[4] = e[1]; fc[5] = e[2];
        }
        /* tau = ... - J^T w: -S_k . column for the DOFs k that carry the body */
        MBD__UNROLL
        for (int c = 0; c < 6; c++) {
            if (dw_dload)
                MBD__UNROLL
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
        if ((rc = fill_matrices(m, d, w, dqdd_dq, dqdd_dqd, fn)) != MBD_OK)
            return rc;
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
