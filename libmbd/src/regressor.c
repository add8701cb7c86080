/* regressor.c - the inertial-parameter regressor tau = Y(q, qd, qdd) pi (docs/theory.md,
 * "The regressor"), the parameter vector of a model and a model from parameters.
 *
 * A body's wrench f = I a + v x* I v is linear in its ten parameters (m, m c, the inertia
 * about the body origin): in world axes about the world origin, f = A pi_i, A's ten columns
 * the body's columns of Y_base, and row j of Y in those columns is S_j^T A for the world S_j
 * of each DOF j that carries the body (its own and its ancestors'), zero for the others.
 * One pass over the bodies: the forward step (body axes), the world pose, the world S of
 * the body's DOFs, A, and the body's columns of every row of Y. No 6 x 10 block moves up
 * the tree.
 *
 * A is built by rows (one spatial component over the columns), so that each entry of Y is
 * a six-term dot product of S_j with a column of rows, four columns at a time. With R the
 * body's rotation to world (rows R_r, columns C_k: the body axes), p its origin, w, al the
 * angular velocity and acceleration and c' the origin's classical acceleration (gravity
 * included), all world, and wb, alb the same in body axes:
 *   m:     f = c',                              n = p x c'
 *   m c_k: f_k = al x C_k + w wb_k - |w|^2 C_k,  n_k = C_k x c' + p x f_k
 *   I_kl:  f = 0, n = C_k alb_l + C_l alb_k + (w x C_k) wb_l + (w x C_l) wb_k (k != l;
 *          I_kk: the first and third terms only)
 * The rows of the four columns (m, m c_x, m c_y, m c_z) are frc_r = (c'_r, F_r) with
 * F_r = al_{r+1} R_{r+2} - al_{r+2} R_{r+1} + w_r wb - |w|^2 R_r, and
 * trq_r = p_{r+1} frc_{r+2} - p_{r+2} frc_{r+1} + c'_{r+2} Rs_{r+1} - c'_{r+1} Rs_{r+2} with
 * Rs_r = (0, R_r) (indices mod 3); the inertia columns' torque rows in two groups,
 * (xx, xy, xz, yy) and (yz, zz), from R_r and G_r = w_{r+1} R_{r+2} - w_{r+2} R_{r+1}
 * (row r of the w x C_k). A row of Y: (trq . s_w + frc . s_v) in columns 0-3, the torque
 * groups . s_w in 4-7 and 8-9 (stores of four, four and two entries that do not overlap). */
#include <math.h>
#include <string.h>

#include "derivatives_internal.h"
#include "kernels_regressor.h"
#include "mimic.h"
#include "mbd_derivatives.h"

/* ---- a body's columns: the scalar form (kernels_regressor.h has the four-wide one) ---- */

/* the inertia columns of a group: lane c is I_{K[c] L[c]}; off[c] marks k != l (the
   second group's lanes 2 and 3, a repeat of xz and yy, only in the four-wide form) */
static const int group_k[2][4] = { { 0, 0, 0, 1 }, { 1, 2, 0, 1 } };
static const int group_l[2][4] = { { 0, 1, 2, 1 }, { 2, 2, 2, 1 } };
static const double group_off[2][4] = { { 0, 1, 1, 0 }, { 1, 0, 1, 0 } };

/* body i's columns of Y and Y_base (either may be NULL) from its motion, v at va[0..5]
   and a at va[6..11] (body axes); writes its world pose (w->pose: R0's columns and p0) and
   its DOFs' world S (w->Sb: s_w at 0, s_v at 4); adds to sums the squares of S, of c', al
   and |w|^2, and of p (regressor) */
MBD__INLINE void body_columns1(const mbd_model *m, const mbd_data *d, struct mbd__deriv_ws *w,
                               int i, const double *va, double *Y, double *Yb, double sums[3])
{
    const mbd_body *b = &m->body[i];
    const int p = b->parent, nv = m->nv;
    const size_t np = 10 * (size_t)m->nbody;
    const mbd_xform *X = &d->X[i];
    double C[3][3], pos[3], R[3][4];
    if (p < 0) {   /* R0 = E^T: its columns are E's rows */
        for (int k = 0; k < 3; k++) {
            for (int r = 0; r < 3; r++)
                C[k][r] = X->E[3 * k + r];
            pos[k] = X->r[k];
        }
    } else {   /* R0 = R0_p E^T, p0 = p0_p + R0_p r: column k is sum_l E_kl Cp_l */
        const double *Cp = w->pose[p];
        MBD__UNROLL
        for (int r = 0; r < 3; r++) {
            for (int k = 0; k < 3; k++)
                C[k][r] = Cp[r] * X->E[3 * k] + Cp[4 + r] * X->E[3 * k + 1]
                        + Cp[8 + r] * X->E[3 * k + 2];
            pos[r] = Cp[12 + r] + Cp[r] * X->r[0] + Cp[4 + r] * X->r[1] + Cp[8 + r] * X->r[2];
        }
    }
    double *pose = w->pose[i];
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {
        for (int k = 0; k < 3; k++)
            R[r][k] = pose[4 * k + r] = C[k][r];
        R[r][3] = 0.0;
        pose[4 * r + 3] = 0.0;
        pose[12 + r] = pos[r];
    }
    pose[15] = 0.0;
    for (int k = 0; k < b->nv; k++) {
        const double *s = d->S + 6 * (b->vadr + k);
        double *o = w->Sb + 8 * (b->vadr + k), sw[3], sv[3];
        for (int r = 0; r < 3; r++)
            sw[r] = C[0][r] * s[0] + C[1][r] * s[1] + C[2][r] * s[2];
        mbd__cross3(sv, pos, sw);
        for (int r = 0; r < 3; r++)
            sv[r] += C[0][r] * s[3] + C[1][r] * s[4] + C[2][r] * s[5];
        for (int r = 0; r < 3; r++) {
            o[r] = sw[r];
            o[4 + r] = sv[r];
            sums[0] += sw[r] * sw[r] + sv[r] * sv[r];
        }
    }
    const double *v = va, *a = va + 6;
    double cb[3], om[3], al[3], cp[3];
    mbd__cross3(cb, v, v + 3);
    for (int k = 0; k < 3; k++)
        cb[k] += a[3 + k];
    for (int r = 0; r < 3; r++) {
        om[r] = mbd__dot3(R[r], v);
        al[r] = mbd__dot3(R[r], a);
        cp[r] = mbd__dot3(R[r], cb);
    }
    const double ww = mbd__dot3(v, v);
    sums[1] += mbd__dot3(cp, cp) + mbd__dot3(al, al) + ww * ww;
    sums[2] += mbd__dot3(pos, pos);
    double frc[3][4], trq[3][4], in[2][3][4];
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {
        const int r1 = (r + 1) % 3, r2 = (r + 2) % 3;
        frc[r][0] = cp[r];
        for (int k = 0; k < 3; k++)
            frc[r][1 + k] = al[r1] * R[r2][k] - al[r2] * R[r1][k] + om[r] * v[k] - ww * R[r][k];
    }
    MBD__UNROLL
    for (int r = 0; r < 3; r++) {
        const int r1 = (r + 1) % 3, r2 = (r + 2) % 3;
        double G[3];
        for (int c = 0; c < 4; c++) {
            double rs1 = c ? R[r1][c - 1] : 0.0, rs2 = c ? R[r2][c - 1] : 0.0;
            trq[r][c] = pos[r1] * frc[r2][c] - pos[r2] * frc[r1][c] + cp[r2] * rs1 - cp[r1] * rs2;
        }
        for (int k = 0; k < 3; k++)
            G[k] = om[r1] * R[r2][k] - om[r2] * R[r1][k];
        for (int g = 0; g < 2; g++)
            for (int c = 0; c < (g ? 2 : 4); c++) {
                const int k = group_k[g][c], l = group_l[g][c];
                const double off = group_off[g][c];
                in[g][r][c] = R[r][k] * a[l] + R[r][l] * (a[k] * off) + G[k] * v[l]
                            + G[l] * (v[k] * off);
            }
    }
    if (Yb) {
        for (int r = 0; r < 3; r++) {
            double *t = Yb + (size_t)r * np + 10 * i, *f = t + 3 * np;
            memcpy(t, trq[r], 4 * sizeof *t);
            memcpy(t + 4, in[0][r], 4 * sizeof *t);
            memcpy(t + 8, in[1][r], 2 * sizeof *t);
            memcpy(f, frc[r], 4 * sizeof *f);
            memset(f + 4, 0, 6 * sizeof *f);
        }
    }
    if (!Y)
        return;
    int carry = mbd__regressor_carrying_dof(m, i);
    double *y = Y + (size_t)(nv - 1) * np + 10 * i;
    for (int j = nv - 1; j >= 0; j--, y -= np) {
        if (j != carry) {
            memset(y, 0, 10 * sizeof *y);
            continue;
        }
        carry = m->dof_parent[j];
        const double *o = w->Sb + 8 * j;
        const double s[6] = { o[0], o[1], o[2], o[4], o[5], o[6] };
        MBD__UNROLL
        for (int c = 0; c < 4; c++) {
            y[c] = s[0] * trq[0][c] + s[1] * trq[1][c] + s[2] * trq[2][c] + s[3] * frc[0][c]
                 + s[4] * frc[1][c] + s[5] * frc[2][c];
            y[4 + c] = s[0] * in[0][0][c] + s[1] * in[0][1][c] + s[2] * in[0][2][c];
        }
        y[8] = s[0] * in[1][0][0] + s[1] * in[1][1][0] + s[2] * in[1][2][0];
        y[9] = s[0] * in[1][0][1] + s[1] * in[1][1][1] + s[2] * in[1][2][1];
    }
}

/* body i's columns in kernel set ks (body_columns1) */
MBD__INLINE void body_columns_of(const int ks, const mbd_model *m, const mbd_data *d,
                                 struct mbd__deriv_ws *w, int i, const double *va, double *Y,
                                 double *Yb, mbd__regressor_sums *sums, const int trans)
{
#if defined(MBD__HAVE_AVX2_SET)
    if (ks == MBD__KERNELS_AVX2) {
        mbd__regressor_body_columns4(m, d, w, i, va, Y, Yb, sums->v, trans);
        return;
    }
#endif
    (void)ks, (void)trans;
    body_columns1(m, d, w, i, va, Y, Yb, sums->s);
}

/* the regressor in kernel set ks: the forward steps, then each body's columns */
MBD__INLINE int regressor(const int ks, const int far, const mbd_model *m, mbd_data *d,
                          struct mbd__deriv_ws *w, const double *q, const double *qd,
                          const double *qdd, double *Y, double *Yb)
{
    (void)far;
    const double base_acc[6] = { 0, 0, 0, -m->gravity[0], -m->gravity[1], -m->gravity[2] };
    qd = qd ? qd : d->zero_rates;
    qdd = qdd ? qdd : d->zero_rates;
    MBD__ASSUME(qd && qdd);
    mbd__regressor_sums sums;   /* squares of S and of the columns' bounds */
    mbd__regressor_sums_init(&sums);
    mbd__joint_angles(m, d, q);
    const int trans = mbd__regressor_root_translates(m);
    for (int i = 0; i < m->nbody; i++) {
        /* v and a in the model's motion slots, as RNEA keeps them */
        const int *slot = m->motion_slot[i];
        double *va = d->va[slot[0]];
        const double *pva = slot[1] >= 0 ? d->va[slot[1]] : NULL;
        MBD__ASSUME(va != NULL);
        mbd__body_step(ks, m, d, i, q, qd, qdd, pva, pva ? pva + 6 : base_acc, va, va + 6,
                       NULL, va);
        body_columns_of(ks, m, d, w, i, va, Y, Yb, &sums, trans);
    }
    mbd__regressor_sums_total(ks, &sums);
    d->q_valid = 1;
    d->poses_valid = 0;   /* the poses are in w->pose, not in d->R0, d->p0 */
    d->kin_valid = 0;
    d->wrench_valid = 0;
    /* With T = |c'| + |al| + |w|^2 and P = |p| of a body, each entry of its columns is at most
       6 T (1 + P) in magnitude (the formulas above, |C_k| = 1), and each entry of Y at most
       six times that times the largest entry of S. The sums bound T^2 / 3, P^2 and |S|^2
       over all bodies and DOFs: when they are small (and not NaN) every output is finite,
       and only otherwise are the outputs read again. */
    const double *s = sums.s;
    if (s[1] * (1.0 + s[2]) < 1e280 && s[0] * s[1] * (1.0 + s[2]) < 1e280)
        return MBD_OK;
    const int nv = m->nv, np = 10 * m->nbody;
    if ((Y && !mbd__all_finite(Y, nv * np)) || (Yb && !mbd__all_finite(Yb, 6 * np)))
        return MBD_ERR_NONFINITE;
    return MBD_OK;
}

#define REGRESSOR_PARAMS const mbd_model *m, mbd_data *d, struct mbd__deriv_ws *w, \
    const double *q, const double *qd, const double *qdd, double *Y, double *Yb
#define REGRESSOR_ARGS m, d, w, q, qd, qdd, Y, Yb
MBD__KERNEL_COPIES(int, regressor_dispatch, regressor, REGRESSOR_PARAMS, REGRESSOR_ARGS)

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
    if (regressor_dispatch(m, d, w, q, qd, qdd, Y, Y_base))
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
