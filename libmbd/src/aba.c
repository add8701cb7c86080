/* aba.c - forward dynamics by the articulated-body algorithm (RBDA Table 7.1), O(n).
 * Three passes over the tree, generic over joint types through S (6 x nv_i); the first is
 * the forward step of kinematics.c with the parent held at rest, which leaves c_i in a_i:
 *   1. root to leaves: v_i, c_i = cJ + v_i x vJ, IA_i = I_i, pA_i = v_i x* I_i v_i - f_ext
 *   2. leaves to root: U_i = IA_i S_i, D_i = S_i^T U_i, u_i = tau_i - S_i^T pA_i and the
 *      articulated inertia and bias force handed to the parent
 *   3. root to leaves: qdd_i = D_i^-1 (u_i - U_i^T a'_i), a_i = a'_i + S_i qdd_i
 * Gravity enters as the world's upward acceleration, as in RNEA. An articulated inertia is
 * kept as three 3x3 blocks [A B; B^T C] (force = [A w + B v; B^T w + C v]): 27 doubles. */
#include <math.h>
#include <string.h>

#include "mimic.h"
#include "internal.h"

/* a pivot of D_i's Cholesky factor at or below this fraction of its scale is singular:
 * well above the rounding noise (~1e-16) of an exactly singular D, so a massless subtree and
 * a Tait-Bryan joint within |cos psi| < ~1e-6 of gimbal lock are both caught */
#define PIVOT_TOL 1e-12

/* ---- articulated inertias as blocks A (angular), B (coupling), C (linear) ---- */

static inline void abi_from_inertia(double IA[27], const mbd_inertia *I)
{
    const double *h = I->h;
    memcpy(IA, I->I, 9 * sizeof(double));
    /* B v = h x v */
    double *B = IA + 9, *C = IA + 18;
    B[0] = 0.0;    B[1] = -h[2]; B[2] = h[1];
    B[3] = h[2];   B[4] = 0.0;   B[5] = -h[0];
    B[6] = -h[1];  B[7] = h[0];  B[8] = 0.0;
    memset(C, 0, 9 * sizeof(double));
    C[0] = C[4] = C[8] = I->m;
}

/* out = IA m (out must not alias) */
static inline void abi_apply(double out[6], const double IA[27], const double m[6])
{
    const double *A = IA, *B = IA + 9, *C = IA + 18;
    for (int i = 0; i < 3; i++) {
        out[i] = A[3 * i] * m[0] + A[3 * i + 1] * m[1] + A[3 * i + 2] * m[2]
               + B[3 * i] * m[3] + B[3 * i + 1] * m[4] + B[3 * i + 2] * m[5];
        out[3 + i] = B[i] * m[0] + B[3 + i] * m[1] + B[6 + i] * m[2]
                   + C[3 * i] * m[3] + C[3 * i + 1] * m[4] + C[3 * i + 2] * m[5];
    }
}

/* out = E^T M E for a 3x3 M (out must not alias) */
static inline void rotate_back(double out[9], const double E[9], const double M[9])
{
    double T[9];
    mbd__mat3_mul(T, M, E);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[3 * i + j] = E[i] * T[j] + E[3 + i] * T[3 + j] + E[6 + i] * T[6 + j];
}

/* the same for a symmetric M: the upper triangle, mirrored */
static inline void rotate_back_sym(double out[9], const double E[9], const double M[9])
{
    double T[9];
    mbd__mat3_mul(T, M, E);
    for (int i = 0; i < 3; i++)
        for (int j = i; j < 3; j++)
            out[3 * i + j] = out[3 * j + i] =
                E[i] * T[j] + E[3 + i] * T[3 + j] + E[6 + i] * T[6 + j];
}

/* acc += X^T Ia X: rotate the blocks into the parent's axes (A' = E^T A E, ...), then move
 * the reference point by r: C'' = C', B'' = B' + rx C', A'' = A' + rx B'^T - B'' rx */
static inline void abi_add_to_parent(double acc[27], const mbd_xform *X, const double Ia[27])
{
    const double *r = X->r;
    double A[9], B[9], C[9], rC[9];
    rotate_back_sym(A, X->E, Ia);
    rotate_back(B, X->E, Ia + 9);
    rotate_back_sym(C, X->E, Ia + 18);
    /* rx C', column by column */
    for (int j = 0; j < 3; j++) {
        double col[3] = { C[j], C[3 + j], C[6 + j] }, t[3];
        mbd__cross3(t, r, col);
        rC[j] = t[0]; rC[3 + j] = t[1]; rC[6 + j] = t[2];
    }
    for (int k = 0; k < 9; k++)
        B[k] += rC[k];
    /* rx B'^T has column j = r x (row j of B'), with B' = B'' - rx C' */
    double rBt[9], Brx[9];
    for (int j = 0; j < 3; j++) {
        double row[3] = { B[3 * j] - rC[3 * j], B[3 * j + 1] - rC[3 * j + 1],
                          B[3 * j + 2] - rC[3 * j + 2] }, t[3];
        mbd__cross3(t, r, row);
        rBt[j] = t[0]; rBt[3 + j] = t[1]; rBt[6 + j] = t[2];
        /* row j of B'' rx = (row j of B'') x r */
        double b[3] = { B[3 * j], B[3 * j + 1], B[3 * j + 2] };
        mbd__cross3(Brx + 3 * j, b, r);
    }
    for (int k = 0; k < 9; k++) {
        acc[k] += A[k] + rBt[k] - Brx[k];
        acc[9 + k] += B[k];
        acc[18 + k] += C[k];
    }
}

/* ---- D_i = S^T IA S: its inverse, with the singularity test ---- */

/* Inverts the symmetric k x k matrix D (k <= 6, row-major) by Cholesky. Pivot j must exceed
 * PIVOT_TOL * scale[j]; otherwise returns j (D is singular or indefinite), else -1. */
static int spd_inverse(int k, const double *D, const double *scale, double *Dinv)
{
    if (k == 1) {
        if (!(D[0] > PIVOT_TOL * scale[0]))
            return 0;
        Dinv[0] = 1.0 / D[0];
        return -1;
    }
    double L[36], Li[36];
    for (int j = 0; j < k; j++) {
        double p = D[j * k + j];
        for (int l = 0; l < j; l++)
            p -= L[j * k + l] * L[j * k + l];
        if (!(p > PIVOT_TOL * scale[j]))
            return j;
        double s = sqrt(p);
        L[j * k + j] = s;
        for (int i = j + 1; i < k; i++) {
            double x = D[i * k + j];
            for (int l = 0; l < j; l++)
                x -= L[i * k + l] * L[j * k + l];
            L[i * k + j] = x / s;
        }
    }
    /* Li = L^-1 (lower triangular), then D^-1 = Li^T Li */
    for (int j = 0; j < k; j++) {
        Li[j * k + j] = 1.0 / L[j * k + j];
        for (int i = j + 1; i < k; i++) {
            double x = 0.0;
            for (int l = j; l < i; l++)
                x -= L[i * k + l] * Li[l * k + j];
            Li[i * k + j] = x / L[i * k + i];
        }
    }
    for (int i = 0; i < k; i++)
        for (int j = i; j < k; j++) {
            double x = 0.0;
            for (int l = j; l < k; l++)
                x += Li[l * k + i] * Li[l * k + j];
            Dinv[i * k + j] = Dinv[j * k + i] = x;
        }
    return -1;
}

/* ---- the algorithm ---- */

static int singular(const mbd_model *m, int i, int j)
{
    return mbd__fail(MBD_ERR_SINGULAR,
                     "mbd_forward_dynamics: the articulated inertia of body '%s' is singular "
                     "along DOF '%s' (a massless subtree on a moving joint, or a Tait-Bryan "
                     "joint at gimbal lock)" MBD__SINGULAR_REMEDIES, m->def[i].name,
                     m->dof_name[m->body[i].vadr + j]);
}

static int aba(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
               const double *tau, const mbd_load *loads, int nloads, int need_poses,
               double *qdd)
{
    const int n = m->nbody;
    /* a big tree's parents' rows fetched ahead, in each pass (internal.h) */
    const int far = n >= MBD__PREFETCH_MIN_BODIES;

    /* pass 1, root to leaves: velocities, velocity-product accelerations c_i (kept in a),
       rigid-body inertias and bias forces pA_i (kept in f) */
    static const double still[7] = { 0 };   /* 7: mbd__body_wrench reads a[6] */
    mbd__joint_angles(m, d, q);
    for (int i = 0; i < n; i++) {
        const mbd_body *b = &m->body[i];
        /* the forward step with qdd = 0 and the parent at rest leaves c_i in a_i */
        int p = b->parent;
        if (far)
            MBD__PREFETCH_PARENT_ROW(m, i + MBD__PREFETCH_AHEAD, d->v, 0);
        mbd__body_step(m, d, i, q, qd, NULL, p < 0 ? NULL : d->v[p], still, d->v[i], d->a[i]);
        const double *v = d->v[i];
        abi_from_inertia(d->IA[i], &m->inertia[i]);
        mbd__body_wrench(d->f[i], &m->inertia[i], v, still);   /* v x* I v */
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
        const int k = b->nv, va = b->vadr;
        const double *S = d->S + 6 * va;
        double *IA = d->IA[i], *pA = d->f[i];
        double *U = d->U + 6 * va, *Dinv = d->Dinv + 6 * va, *u = d->u + va;
        if (far) {
            MBD__PREFETCH_PARENT_ROW(m, i - MBD__PREFETCH_AHEAD, d->IA, 1);
            MBD__PREFETCH_PARENT_ROW(m, i - MBD__PREFETCH_AHEAD, d->f, 1);
        }
        if (k > 0) {
            double D[36], scale[6], sq[6];
            /* scale_j = (sum_l |S_lj| sqrt(IA_ll))^2 >= sum |S| |IA| |S|: the size of the
               terms that make up D_jj, whatever the units of the column */
            sq[0] = sqrt(fabs(IA[0]));  sq[1] = sqrt(fabs(IA[4]));  sq[2] = sqrt(fabs(IA[8]));
            sq[3] = sqrt(fabs(IA[18])); sq[4] = sqrt(fabs(IA[22])); sq[5] = sqrt(fabs(IA[26]));
            for (int j = 0; j < k; j++) {
                const double *s = S + 6 * j;
                abi_apply(U + 6 * j, IA, s);
                double sc = 0.0, x = 0.0;
                for (int l = 0; l < 6; l++) {
                    sc += fabs(s[l]) * sq[l];
                    x += s[l] * pA[l];
                }
                scale[j] = sc * sc;
                u[j] = tau[va + j] - x;
                for (int r = 0; r <= j; r++) {
                    const double *ur = U + 6 * r;
                    double y = s[0] * ur[0] + s[1] * ur[1] + s[2] * ur[2]
                             + s[3] * ur[3] + s[4] * ur[4] + s[5] * ur[5];
                    D[j * k + r] = D[r * k + j] = y;
                }
            }
            int bad = spd_inverse(k, D, scale, Dinv);
            if (bad >= 0)
                return singular(m, i, bad);
        }
        if (b->parent < 0)
            continue;
        /* W = U D^-1; Ia = IA - W U^T (symmetric), pa = pA + Ia c + W u */
        double pa[6];
        for (int j = 0; j < k; j++) {
            double W[6] = { 0 };
            for (int r = 0; r < k; r++) {
                const double *ur = U + 6 * r, dr = Dinv[r * k + j];
                for (int l = 0; l < 6; l++)
                    W[l] += ur[l] * dr;
            }
            const double *uj = U + 6 * j;
            double *A = IA, *B = IA + 9, *C = IA + 18;
            for (int s = 0; s < 3; s++)
                for (int t = 0; t < 3; t++) {
                    A[3 * s + t] -= W[s] * uj[t];
                    B[3 * s + t] -= W[s] * uj[3 + t];
                    C[3 * s + t] -= W[3 + s] * uj[3 + t];
                }
            for (int l = 0; l < 6; l++)
                pA[l] += W[l] * u[j];
        }
        abi_apply(pa, IA, d->a[i]);
        for (int l = 0; l < 6; l++)
            pa[l] += pA[l];
        abi_add_to_parent(d->IA[b->parent], &d->X[i], IA);
        double t[6];
        mbd__xform_force_inv(t, &d->X[i], pa);
        for (int l = 0; l < 6; l++)
            d->f[b->parent][l] += t[l];
    }

    /* pass 3, root to leaves: a' = X a_parent + c, qdd = D^-1 (u - U^T a'), a = a' + S qdd */
    const double g[3] = { -m->gravity[0], -m->gravity[1], -m->gravity[2] };
    for (int i = 0; i < n; i++) {
        const mbd_body *b = &m->body[i];
        const int k = b->nv, va = b->vadr;
        double a[6];
        if (far)
            MBD__PREFETCH_PARENT_ROW(m, i + MBD__PREFETCH_AHEAD, d->a, 0);
        if (b->parent < 0) {
            a[0] = a[1] = a[2] = 0.0;
            mbd__mat3_vec(a + 3, d->X[i].E, g);
        } else {
            mbd__xform_motion(a, &d->X[i], d->a[b->parent]);
        }
        for (int l = 0; l < 6; l++)
            a[l] += d->a[i][l];
        if (k > 0) {
            const double *U = d->U + 6 * va, *Dinv = d->Dinv + 6 * va, *S = d->S + 6 * va;
            double e[6];
            for (int j = 0; j < k; j++) {
                const double *uj = U + 6 * j;
                e[j] = d->u[va + j] - (uj[0] * a[0] + uj[1] * a[1] + uj[2] * a[2]
                                       + uj[3] * a[3] + uj[4] * a[4] + uj[5] * a[5]);
            }
            for (int j = 0; j < k; j++) {
                double x = 0.0;
                for (int r = 0; r < k; r++)
                    x += Dinv[j * k + r] * e[r];
                qdd[va + j] = x;
                const double *s = S + 6 * j;
                for (int l = 0; l < 6; l++)
                    a[l] += s[l] * x;
            }
        }
        memcpy(d->a[i], a, sizeof a);
    }
    return MBD_OK;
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
