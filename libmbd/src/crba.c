/* crba.c - the composite-rigid-body algorithm for the joint-space mass matrix
 * (RBDA Table 6.2). Composite inertias are accumulated leaf to root in body axes, exactly
 * as RBDA writes them. For the off-diagonal blocks each body's F = Ic S is then carried up
 * its ancestors in world axes: moving a force from a body's origin to its parent's costs
 * one cross product with the (locally computed) arm between them, instead of a full
 * spatial transform, and each block is a dot product with the ancestor's S in world axes. */
#include <string.h>

#include "mimic.h"
#include "internal.h"

/* dot product of a motion and a force vector */
static inline double dot6(const double *s, const double *f)
{
    return s[0] * f[0] + s[1] * f[1] + s[2] * f[2] + s[3] * f[3] + s[4] * f[4] + s[5] * f[5];
}

/* a 6-vector's two halves from body axes to world axes */
static inline void rotate6(double out[6], const double R0[9], const double x[6])
{
    mbd__mat3_vec(out, R0, x);
    mbd__mat3_vec(out + 3, R0, x + 3);
}

MBD__INLINE void composite_inertias(const mbd_model *m, mbd_data *d)
{
    /* backward pass over bodies, accumulate composite inertias */
    for (int i = 0; i < m->nbody; i++)
        d->Ic[i] = m->inertia[i];
    for (int i = m->nbody - 1; i >= 0; i--) {
        int p = m->body[i].parent;
        if (p >= 0)
            mbd__inertia_add_to_parent(&d->Ic[p], &d->X[i], &d->Ic[i]);
    }
}

void mbd__composite_inertias(const mbd_model *m, mbd_data *d)
{
    composite_inertias(m, d);
}

MBD__INLINE void crba(const mbd_model *m, mbd_data *d, const double *q, double *M)
{
    const int nv = m->nv;
    mbd__joint_transforms(m, d, q);
    mbd__world_poses(m, d);
    memset(M, 0, (size_t)nv * (size_t)nv * sizeof *M);

    composite_inertias(m, d);

    /* world-axes motion subspaces, and the arms from parent origins to body origins */
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        for (int k = 0; k < b->nv; k++)
            rotate6(d->Sw + 6 * (b->vadr + k), d->R0[i], d->S + 6 * (b->vadr + k));
        if (b->parent >= 0)
            mbd__mat3_vec(d->arm[i], d->R0[b->parent], d->X[i].r);
    }

    /* each body's block column: F = Ic_i S_i; the diagonal block in body axes, then F in
       world axes shifted up the ancestors, n += arm x f at each step */
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        const int ni = b->nv, vi = b->vadr;
        double *F = d->F;
        for (int k = 0; k < ni; k++) {
            double f[6];
            mbd__inertia_apply(f, &d->Ic[i], d->S + 6 * (vi + k));
            for (int r = 0; r <= k; r++) {   /* one value for both triangles: exactly symmetric */
                double x = dot6(d->S + 6 * (vi + r), f);
                M[(size_t)(vi + r) * nv + vi + k] = x;
                M[(size_t)(vi + k) * nv + vi + r] = x;
            }
            if (b->parent >= 0)   /* a root's F goes nowhere */
                rotate6(F + 6 * k, d->R0[i], f);
        }
        for (int j = i; ni > 0 && m->body[j].parent >= 0;) {
            const double *arm = d->arm[j];
            for (int k = 0; k < ni; k++) {
                double *f = F + 6 * k, t[3];
                mbd__cross3(t, arm, f + 3);
                f[0] += t[0]; f[1] += t[1]; f[2] += t[2];
            }
            j = m->body[j].parent;
            const int nj = m->body[j].nv, vj = m->body[j].vadr;
            for (int r = 0; r < nj; r++)
                for (int k = 0; k < ni; k++) {
                    double x = dot6(d->Sw + 6 * (vj + r), F + 6 * k);
                    M[(size_t)(vj + r) * nv + vi + k] = x;
                    M[(size_t)(vi + k) * nv + vj + r] = x;
                }
        }
    }
    if (m->armature)
        for (int k = 0; k < nv; k++)
            M[(size_t)k * nv + k] += m->armature[k];
}

/* one copy per kernel set (kernels.h): the same scalar code, compiled for each */
static void crba_portable(const mbd_model *m, mbd_data *d, const double *q, double *M)
{
    crba(m, d, q, M);
}
#if defined(MBD__HAVE_AVX2_SET)
MBD__TARGET_AVX2 static void crba_avx2(const mbd_model *m, mbd_data *d, const double *q,
                                       double *M)
{
    crba(m, d, q, M);
}
#endif

int mbd_mass_matrix(const mbd_model *m, mbd_data *d, const double *q, double *M)
{
    if (mbd__mimic_on(m, d)) return mbd__mimic_mass_matrix(m, d, q, M);
    static const char *fn = "mbd_mass_matrix";
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, NULL, NULL, fn);
    if (!rc && !M)
        rc = mbd__fail(MBD_ERR_NULL, "%s: M is NULL", fn);
    if (rc)
        return rc;
#if defined(MBD__HAVE_AVX2_SET)
    if (m->kernels == MBD__KERNELS_AVX2)
        crba_avx2(m, d, q, M);
    else
#endif
        crba_portable(m, d, q, M);
    /* overflow shows on the diagonal: M is positive semi-definite, |M_ij| <= sqrt(M_ii M_jj),
       so an O(nv) check stands for the O(nv^2) one */
    const int nv = m->nv;
    for (int i = 0; i < nv; i++)
        if (mbd__check_result(&M[(size_t)i * nv + i], 1, fn))
            return MBD_ERR_NONFINITE;
    return MBD_OK;
}
