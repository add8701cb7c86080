/* aba.c - forward dynamics by the articulated-body algorithm (RBDA Table 7.1), O(n).
 * Three passes over the tree, generic over joint types through S (6 x nv_i); the first is
 * the forward step of kinematics.c with the parent held at rest, which leaves c_i in a_i:
 *   1. root to leaves: v_i, c_i = cJ + v_i x vJ, IA_i = I_i, pA_i = v_i x* I_i v_i - f_ext
 *   2. leaves to root: U_i = IA_i S_i, D_i = S_i^T U_i, u_i = tau_i - S_i^T pA_i and the
 *      articulated inertia and bias force handed to the parent
 *   3. root to leaves: qdd_i = D_i^-1 (u_i - U_i^T a'_i), a_i = a'_i + S_i qdd_i
 * Gravity enters as the world's upward acceleration, as in RNEA. Articulated inertias are
 * kept as 3x3 blocks (articulated.h). An aligned joint (S = +-e_j, joint.h) takes the
 * short form of each step: U is a column of IA, D one of its entries, and its transform a
 * plane rotation and a shift. */
#include <math.h>
#include <string.h>

#include "mimic.h"
#include "articulated.h"
#include "internal.h"

/* a pivot of D_i's Cholesky factor at or below this fraction of its scale is singular:
 * well above the rounding noise (~1e-16) of an exactly singular D, so a massless subtree and
 * a Tait-Bryan joint within |cos psi| < ~1e-6 of gimbal lock are both caught */
#define PIVOT_TOL 1e-12

/* ---- D_i = S^T IA S: its inverse, with the singularity test ---- */

/* The Cholesky factor L of the symmetric k x k matrix D (k <= 6, row-major), lower, its
 * diagonal stored inverted. Pivot j must exceed PIVOT_TOL * scale[j]; otherwise returns j
 * (D is singular or indefinite), else -1. */
MBD__INLINE int spd_factor(const int k, const double *D, const double *scale, double *L)
{
    MBD__UNROLL
    for (int j = 0; j < k; j++) {
        double p = D[j * k + j];
        MBD__UNROLL
        for (int l = 0; l < j; l++)
            p -= L[j * k + l] * L[j * k + l];
        if (!(p > PIVOT_TOL * scale[j]))
            return j;
        double inv = 1.0 / sqrt(p);
        L[j * k + j] = inv;
        MBD__UNROLL
        for (int i = j + 1; i < k; i++) {
            double x = D[i * k + j];
            MBD__UNROLL
            for (int l = 0; l < j; l++)
                x -= L[i * k + l] * L[j * k + l];
            L[i * k + j] = x * inv;
        }
    }
    return -1;
}

/* x = D^-1 x from spd_factor's L: L y = x, then L^T x = y */
MBD__INLINE void spd_solve(const int k, const double *L, double *x)
{
    MBD__UNROLL
    for (int i = 0; i < k; i++) {
        double y = x[i];
        MBD__UNROLL
        for (int l = 0; l < i; l++)
            y -= L[i * k + l] * x[l];
        x[i] = y * L[i * k + i];
    }
    MBD__UNROLL
    for (int i = k - 1; i >= 0; i--) {
        double y = x[i];
        MBD__UNROLL
        for (int l = i + 1; l < k; l++)
            y -= L[l * k + i] * x[l];
        x[i] = y * L[i * k + i];
    }
}

/* the two with k known to the compiler, so that their loops unroll */
#define SPD_BY_SIZE(k, call) switch (k) {                                                   \
    case 1: call(1); break; case 2: call(2); break; case 3: call(3); break;                  \
    case 4: call(4); break; case 5: call(5); break; default: call(6); break; }
static int spd_factor_k(int k, const double *D, const double *scale, double *L)
{
    int bad = -1;
#define CALL(n) bad = spd_factor(n, D, scale, L)
    SPD_BY_SIZE(k, CALL)
#undef CALL
    return bad;
}
static void spd_solve_k(int k, const double *L, double *x)
{
#define CALL(n) spd_solve(n, L, x)
    SPD_BY_SIZE(k, CALL)
#undef CALL
}

/* ---- the algorithm ---- */

static int singular(const mbd_model *m, int i, int j)
{
    return mbd__fail(MBD_ERR_SINGULAR,
                     "mbd_forward_dynamics: the articulated inertia of body '%s' is singular "
                     "along DOF '%s': a massless subtree on a moving joint (give the joint "
                     "armature, mbd_body_def.armature, or make it fixed), or a Tait-Bryan "
                     "joint at gimbal lock (a free joint has none)" MBD__SINGULAR_URDF,
                     m->def[i].name,
                     m->dof_name[m->body[i].vadr + j]);
}

/* A root with six DOFs whose S is [0 W; T 0] (three translations, then three turns: the
 * floating and the free joint) needs no D. S^T (IA a + pA) = tau gives IA a = S^-T tau - pA
 * and then qdd = S^-1 (a - a'), with T a rotation (T^-T = T) and W^-1 = adj(W) / det W.
 * factor_root stores IA's Cholesky factor in Dinv and W^-1 in U when both are well clear
 * of singular and the DOFs have no armature; otherwise the general path runs (and names
 * a singular IA or a gimbal lock). solve_root is pass 3 for such a root. */
static int six_dof_root(const mbd_model *m, const mbd_body *b)
{
    if (b->parent >= 0 || b->nv != 6 ||
        (b->type != MBD_JOINT_FLOATING && b->type != MBD_JOINT_FREE))
        return 0;
    for (int j = 0; m->armature && j < 6; j++)
        if (m->armature[b->vadr + j] != 0.0)
            return 0;
    return 1;
}

/* W's columns are S's angular parts of the turns; T's the linear parts of the translations */
#define S_W(S, r, c) (S)[6 * (3 + (c)) + (r)]
#define S_T(S, r, c) (S)[6 * (c) + 3 + (r)]

MBD__INLINE int factor_root(mbd_data *d, const mbd_body *b, int i)
{
    const mbd__abi *IA = &d->IA[i];
    const double *S = d->S + 6 * b->vadr;
    double *L = d->Dinv + 6 * b->vadr, *Winv = d->U + 6 * b->vadr;
    /* W's columns are unit axes, so |det W| is the cosine a gimbal lock takes to zero */
    double adj[9];
    MBD__UNROLL
    for (int r = 0; r < 3; r++)
        MBD__UNROLL
        for (int c = 0; c < 3; c++) {
            int r1 = (c + 1) % 3, r2 = (c + 2) % 3, c1 = (r + 1) % 3, c2 = (r + 2) % 3;
            adj[3 * r + c] = S_W(S, r1, c1) * S_W(S, r2, c2) - S_W(S, r1, c2) * S_W(S, r2, c1);
        }
    double det = S_W(S, 0, 0) * adj[0] + S_W(S, 0, 1) * adj[3] + S_W(S, 0, 2) * adj[6];
    if (!(fabs(det) > 1e-3))
        return 0;
    const double inv = 1.0 / det;
    MBD__UNROLL
    for (int k = 0; k < 9; k++)
        Winv[k] = adj[k] * inv;
    double M[36], scale[6];
    MBD__UNROLL
    for (int r = 0; r < 3; r++)
        MBD__UNROLL
        for (int c = 0; c < 3; c++) {
            M[6 * r + c] = IA->A[r][c];
            M[6 * r + 3 + c] = IA->B[r][c];
            M[6 * (3 + r) + c] = IA->B[c][r];
            M[6 * (3 + r) + 3 + c] = IA->C[r][c];
        }
    MBD__UNROLL
    for (int j = 0; j < 6; j++)   /* a pivot below 1e-8 of its diagonal: the general path */
        scale[j] = 1e4 * fabs(M[7 * j]);
    return spd_factor(6, M, scale, L) < 0;
}

/* pass 3 of such a root: a' in, a and qdd out */
MBD__INLINE void solve_root(const mbd_data *d, const mbd_body *b, int i, const double *tau,
                            double a[6], double *qdd)
{
    const double *S = d->S + 6 * b->vadr, *t = tau + b->vadr, *pA = d->f[i];
    const double *L = d->Dinv + 6 * b->vadr, *Winv = d->U + 6 * b->vadr;
    double y[6], ap[6];
    memcpy(ap, a, sizeof ap);
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {   /* y = S^-T tau - pA: [W^-T tau_turn; T tau_shift] */
        y[r] = Winv[r] * t[3] + Winv[3 + r] * t[4] + Winv[6 + r] * t[5] - pA[r];
        y[3 + r] = S_T(S, r, 0) * t[0] + S_T(S, r, 1) * t[1] + S_T(S, r, 2) * t[2] - pA[3 + r];
    }
    spd_solve(6, L, y);   /* a = IA^-1 y */
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {   /* qdd = S^-1 (a - a') */
        qdd[b->vadr + r] = S_T(S, 0, r) * (y[3] - ap[3]) + S_T(S, 1, r) * (y[4] - ap[4])
                         + S_T(S, 2, r) * (y[5] - ap[5]);
        qdd[b->vadr + 3 + r] = Winv[3 * r] * (y[0] - ap[0]) + Winv[3 * r + 1] * (y[1] - ap[1])
                             + Winv[3 * r + 2] * (y[2] - ap[2]);
    }
    memcpy(a, y, sizeof y);
}
#undef S_W
#undef S_T

/* Pass 2's step for body i with a joint of k = nv DOFs: U = IA S, D = S^T U (+ armature),
 * D^-1, u = tau - S^T pA, then IA -= U D^-1 U^T and pA += U D^-1 u (for the parent).
 * Returns the DOF along which D is singular, or -1. */
MBD__INLINE int articulate(const int ks, const mbd_model *m, mbd_data *d, int i,
                           const double *tau)
{
    const mbd_body *b = &m->body[i];
    const int k = b->nv, va = b->vadr;
    const double *S = d->S + 6 * va;
    mbd__abi *IA = &d->IA[i];
    double *pA = d->f[i];
    double *U = d->U + 6 * va, *Dinv = d->Dinv + 6 * va, *u = d->u + va;
    if (k == 0)
        return -1;
    d->root_by_IA[i] = six_dof_root(m, b) && factor_root(d, b, i);
    if (d->root_by_IA[i])
        return -1;
    double D[36], scale[6], sq[6];
    /* scale_j = (sum_l |S_lj| sqrt(IA_ll))^2 >= sum |S| |IA| |S|: the size of the terms that
       make up D_jj, whatever the units of the column */
    for (int l = 0; l < 3; l++) {
        sq[l] = sqrt(fabs(IA->A[l][l]));
        sq[3 + l] = sqrt(fabs(IA->C[l][l]));
    }
    mbd__abi_apply_columns_of(ks, U, IA, S, k);
    for (int j = 0; j < k; j++) {
        const double *s = S + 6 * j;
        double sc = 0.0, x = 0.0;
        MBD__UNROLL
        for (int l = 0; l < 6; l++) {
            sc += fabs(s[l]) * sq[l];
            x += s[l] * pA[l];
        }
        double arm = m->armature ? m->armature[va + j] : 0.0;
        scale[j] = sc * sc + arm;
        u[j] = tau[va + j] - x;
        for (int r = 0; r <= j; r++) {
            const double *ur = U + 6 * r;
            double y = s[0] * ur[0] + s[1] * ur[1] + s[2] * ur[2]
                     + s[3] * ur[3] + s[4] * ur[4] + s[5] * ur[5];
            D[j * k + r] = D[r * k + j] = y;
        }
        D[j * k + j] += arm;
    }
    int bad = spd_factor_k(k, D, scale, Dinv);   /* Dinv holds D's factor */
    if (bad >= 0 || b->parent < 0)
        return bad;
    double W[6][6];   /* W = U D^-1, row by row: W_r^T = D^-1 U_r^T */
    for (int r = 0; r < 6; r++) {
        double x[6];
        for (int j = 0; j < k; j++)
            x[j] = U[6 * j + r];
        spd_solve_k(k, Dinv, x);
        for (int j = 0; j < k; j++)
            W[j][r] = x[j];
    }
    for (int j = 0; j < k; j++) {
        mbd__abi_subtract_of(ks, IA, W[j], U + 6 * j);
        MBD__UNROLL
        for (int l = 0; l < 6; l++)
            pA[l] += W[j][l] * u[j];
    }
    return -1;
}

/* the general step out of line, one copy per kernel set: the passes over chains of aligned
   joints stay as small as their step */
MBD__INLINE int articulate_impl(const int ks, const int far, const mbd_model *m, mbd_data *d,
                                int i, const double *tau)
{
    (void)far;
    return articulate(ks, m, d, i, tau);
}
#define ARTICULATE_PARAMS const mbd_model *m, mbd_data *d, int i, const double *tau
#define ARTICULATE_ARGS m, d, i, tau
MBD__KERNEL_COPIES(int, articulate_general, articulate_impl, ARTICULATE_PARAMS, ARTICULATE_ARGS)

/* The same for an aligned joint, S = sg e_j: U = sg (column j of IA), D = IA_jj */
MBD__INLINE int articulate_aligned(const int ks, const mbd_model *m, mbd_data *d, int i,
                                   const double *tau)
{
    const mbd_body *b = &m->body[i];
    double sg = 0.0;
    const int va = b->vadr, j = mbd__aligned_column(b, &sg);
    mbd__abi *IA = &d->IA[i];
    double *pA = d->f[i], Djj = mbd__abi_diagonal(IA, j);
    double arm = m->armature ? m->armature[va] : 0.0, D = Djj + arm;
    if (!(D > PIVOT_TOL * (fabs(Djj) + arm)))
        return 0;
    double Dinv = 1.0 / D, u = tau[va] - sg * pA[j];
    d->Dinv[6 * va] = Dinv;
    d->u[va] = u;
    mbd__abi_aligned_step_of(ks, IA, j, sg, Dinv, u, b->parent >= 0, pA, d->U + 6 * va);
    return -1;
}

/* acc += X^T Ia X for an aligned joint whose placement does not turn: X's rotation is the
 * joint's plane turn (revolute) or none (prismatic), its origin X->r */
MBD__INLINE void add_to_parent_aligned(const int ks, const mbd_body *b, const mbd_xform *X,
                                       const mbd__abi *Ia, mbd__abi *acc)
{
    double sg = 0.0;
    const int j = mbd__aligned_column(b, &sg), k = j % 3, revolute = j < 3;
    const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
    double c = X->E[3 * i1 + i1], s = X->E[3 * i1 + i2];
    switch (k) {
    case 0: mbd__abi_add_to_parent_k_of(ks, 0, revolute, c, s, X->r, acc, Ia); break;
    case 1: mbd__abi_add_to_parent_k_of(ks, 1, revolute, c, s, X->r, acc, Ia); break;
    default: mbd__abi_add_to_parent_k_of(ks, 2, revolute, c, s, X->r, acc, Ia); break;
    }
}

MBD__INLINE int aba_passes(const int ks, const int far, const mbd_model *m, mbd_data *d,
                           const double *q, const double *qd, const double *tau,
                           const mbd_load *loads, int nloads, int need_poses, double *qdd)
{
    const int n = m->nbody;

    /* pass 1, root to leaves: velocities, velocity-product accelerations c_i (kept in a),
       rigid-body inertias and bias forces pA_i (kept in f) */
    mbd__joint_angles(m, d, q);
    for (int i = 0; i < n; i++) {
        const mbd_body *b = &m->body[i];
        /* the forward step with qdd = 0 and the parent at rest (ap NULL) leaves c_i in a_i
           and v x* I v in f_i */
        int p = b->parent;
        if (far)
            MBD__PREFETCH_PARENT_ROW(m, i + MBD__PREFETCH_AHEAD, d->v, 0);
        mbd__body_step(ks, m, d, i, q, qd, d->zero_rates, p < 0 ? NULL : d->v[p], NULL, d->v[i],
                       d->a[i], d->f[i], NULL);
        mbd__abi_from_inertia_of(ks, &d->IA[i], m, i);
    }
    d->q_valid = 1;
    d->poses_valid = 0;
    d->kin_valid = 0;
    d->wrench_valid = 0;
    mbd__subtract_loads(m, d, loads, nloads, need_poses);

    /* pass 2, leaves to root: U = IA S, D = S^T U, u = tau - S^T pA; the parent gets
       Ia = IA - U D^-1 U^T and pa = pA + Ia c + U D^-1 u */
    for (int i = n - 1; i >= 0; i--) {
        const mbd_body *b = &m->body[i];
        if (far) {
            MBD__PREFETCH_PARENT_ROW(m, i - MBD__PREFETCH_AHEAD, d->IA, 1);
            MBD__PREFETCH_PARENT_ROW(m, i - MBD__PREFETCH_AHEAD, d->f, 1);
        }
        int bad = b->axis_k >= 0 ? articulate_aligned(ks, m, d, i, tau)
                                 : articulate_general(m, d, i, tau);
        if (bad >= 0)
            return singular(m, i, bad);
        if (b->parent < 0)
            continue;
        const mbd_xform *X = &d->X[i];
        if (mbd__aligned_unturned(b)) {
            add_to_parent_aligned(ks, b, X, &d->IA[i], &d->IA[b->parent]);
            double pa[6];
            mbd__abi_apply_of(ks, pa, &d->IA[i], d->a[i]);
            MBD__UNROLL
            for (int l = 0; l < 6; l++)
                pa[l] += d->f[i][l];
            mbd__joint_to_parent(b, X, d->trig + 2 * b->angle, q + b->qadr, pa,
                                 d->f[b->parent]);
        } else {
            mbd__abi_add_to_parent_of(ks, &d->IA[b->parent], X, &d->IA[i]);
            mbd__abi_bias_to_parent_of(ks, &d->IA[i], d->a[i], d->f[i], X, d->f[b->parent]);
        }
    }

    /* pass 3, root to leaves: a' = X a_parent + c, qdd = D^-1 (u - U^T a'), a = a' + S qdd */
    const double g[3] = { -m->gravity[0], -m->gravity[1], -m->gravity[2] };
    for (int i = 0; i < n; i++) {
        const mbd_body *b = &m->body[i];
        const int k = b->nv, va = b->vadr;
        const double *U = d->U + 6 * va, *Dinv = d->Dinv + 6 * va;
        double a[6], sg;
        const int col = mbd__aligned_column(b, &sg);
        if (far)
            MBD__PREFETCH_PARENT_ROW(m, i + MBD__PREFETCH_AHEAD, d->a, 0);
        if (col >= 0 && b->parent >= 0) {   /* S = sg e_col; c is in a_i */
            qdd[va] = mbd__aba_aligned_accel_of(ks, &d->X[i], d->a[b->parent], d->a[i], U,
                                                Dinv[0], d->u[va], col, sg);
            continue;
        }
        if (b->parent < 0) {
            a[0] = a[1] = a[2] = 0.0;
            mbd__mat3_vec(a + 3, d->X[i].E, g);
        } else {
            mbd__xform_motion(a, &d->X[i], d->a[b->parent]);
        }
        MBD__UNROLL
        for (int l = 0; l < 6; l++)
            a[l] += d->a[i][l];
        if (col >= 0) {   /* S = sg e_col */
            double x = Dinv[0] * (d->u[va] - (U[0] * a[0] + U[1] * a[1] + U[2] * a[2]
                                             + U[3] * a[3] + U[4] * a[4] + U[5] * a[5]));
            qdd[va] = x;
            a[col] += sg * x;
        } else if (k > 0 && d->root_by_IA[i]) {
            solve_root(d, b, i, tau, a, qdd);
        } else if (k > 0) {
            const double *S = d->S + 6 * va;
            double e[6];
            for (int j = 0; j < k; j++) {
                const double *uj = U + 6 * j;
                e[j] = d->u[va + j] - (uj[0] * a[0] + uj[1] * a[1] + uj[2] * a[2]
                                       + uj[3] * a[3] + uj[4] * a[4] + uj[5] * a[5]);
            }
            spd_solve_k(k, Dinv, e);   /* Dinv holds D's factor */
            for (int j = 0; j < k; j++) {
                double x = e[j];
                qdd[va + j] = x;
                const double *s = S + 6 * j;
                MBD__UNROLL
                for (int l = 0; l < 6; l++)
                    a[l] += s[l] * x;
            }
        }
        memcpy(d->a[i], a, sizeof a);
    }
    return MBD_OK;
}

/* ---- the kernel sets: each a copy of the passes, and one for big trees (kernels.h) ---- */

#define ABA_PARAMS const mbd_model *m, mbd_data *d, const double *q, const double *qd, \
    const double *tau, const mbd_load *loads, int nloads, int need_poses, double *qdd
#define ABA_ARGS m, d, q, qd, tau, loads, nloads, need_poses, qdd
MBD__KERNEL_COPIES(int, aba_copy, aba_passes, ABA_PARAMS, ABA_ARGS)

static int aba(ABA_PARAMS)
{
    qd = qd ? qd : d->zero_rates;
    return aba_copy(ABA_ARGS);
}

int mbd_forward_dynamics(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                         const double *tau, const mbd_load *loads, int nloads, double *qdd)
{
    if (mbd__mimic_on(m, d))
        return mbd__mimic_forward_dynamics(m, d, q, qd, tau, loads, nloads, qdd, "mbd_forward_dynamics");
    static const char *fn = "mbd_forward_dynamics";
    int need_poses = 0;
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, qd, NULL, fn);
    if (!rc)
        rc = mbd__check_vector(tau, m->nv, 1, "tau", fn);
    if (!rc && !qdd)
        rc = mbd__fail(MBD_ERR_NULL, "%s: qdd is NULL", fn);
    if (!rc)
        rc = mbd__check_loads(m, loads, nloads, &need_poses, fn);
    if (rc)
        return rc;
    rc = aba(m, d, q, qd, tau, loads, nloads, need_poses, qdd);
    return rc ? rc : mbd__check_result(qdd, m->nv, fn);
}
