/* crba.c - the composite-rigid-body algorithm for the joint-space mass matrix
 * (RBDA Table 6.2), into a dense M (mbd_mass_matrix) or the tree-sparse rows that
 * mass_factor.c factors. Composite inertias are accumulated leaf to root in body axes,
 * exactly as RBDA writes them. For the off-diagonal blocks each body's F = Ic S is then
 * carried up its ancestors in world axes: moving a force from a body's origin to its
 * parent's costs one cross product with the arm between them, instead of a full spatial
 * transform, and each block is a dot product with the ancestor's S in world axes.
 *
 * The passes run four wide (kernels.h: mbd__inertia4_apply, mbd__inertia4_add_to_parent)
 * in both kernel sets, so that the mass matrix does not depend on the set (crba.o does not
 * fuse multiply-adds in the default build). book_crba is RBDA's form in scalars, with F
 * carried by X^T in body axes: what compilers without vector extensions run, and the
 * tests' check. */
#include <string.h>

#include "mimic.h"
#include "internal.h"

/* M[a][b] = M[b][a] = x, for DOF b of the body whose column is built and a = b, a DOF of its
 * own joint before b, or one of an ancestor's. Dense (both triangles), or the tree-sparse rows
 * of mass_factor.c: DOF vi+k's row holds first the k DOFs of its own joint below it
 * (vi+k-1 .. vi), then each ancestor joint's DOFs from the last to the first, pos being the
 * entry's place there (unused for a = b); the diagonal is apart, armature included. */
MBD__INLINE void put_entry(const int dense, const mbd_model *m, mbd_data *d, double *M, int a,
                           int b, size_t pos, double x)
{
    if (dense) {
        M[(size_t)a * m->nv + b] = x;
        M[(size_t)b * m->nv + a] = x;
    } else if (a == b) {
        d->Mdiag[b] = x + (m->armature ? m->armature[b] : 0.0);
    } else {
        d->Mrow[m->dof_row[b] + pos] = x;
    }
}

/* dot product of a motion and a force vector */
MBD__INLINE double dot6(const double *s, const double *f)
{
    return s[0] * f[0] + s[1] * f[1] + s[2] * f[2] + s[3] * f[3] + s[4] * f[4] + s[5] * f[5];
}

#if defined(MBD__HAVE_VECTORS)

/* s . f for a motion and a force, each [angular, 0, linear, 0] */
MBD__INLINE double dot8(const double s[8], mbd__v4 n, mbd__v4 f)
{
    const mbd__v4 t = mbd__load4(s) * n + mbd__load4(s + 4) * f;
    return t[0] + t[1] + t[2];
}

MBD__INLINE mbd__m3 rows_of(const mbd__crba_body *c)
{
    return mbd__m3_load(c->E0);
}

MBD__INLINE void crba_passes(const int dense, const mbd_model *m, mbd_data *d, double *M)
{
    const int n = m->nbody;
    mbd__crba_body *c = d->crba;

    /* leaves to root: composite inertias in body axes */
    for (int i = 0; i < n; i++)
        c[i].Ic = m->inertia4[i];
    for (int i = n - 1; i >= 0; i--) {
        const int p = m->body[i].parent;
        if (p >= 0)
            mbd__inertia4_add_to_parent(&c[p].Ic, &d->X[i], &c[i].Ic);
    }

    /* root to leaves: the rotations from world axes, E0_i = E_i E0_p (row a of E0_i is
       sum_k E_ak (row k of E0_p)), the arms E0_p^T r_i, and S in world axes, E0_i^T S */
    for (int i = 0; i < n; i++) {
        const mbd_body *b = &m->body[i];
        const double *E = d->X[i].E;
        const int p = b->parent;
        if (p < 0) {
            MBD__UNROLL
            for (int a = 0; a < 3; a++)
                mbd__store4(c[i].E0[a], mbd__lanes3(E[3 * a], E[3 * a + 1], E[3 * a + 2]));
        } else {
            const mbd__m3 Ep = rows_of(&c[p]);
            MBD__UNROLL
            for (int a = 0; a < 3; a++)
                mbd__store4(c[i].E0[a], mbd__m3_cols_apply(Ep, mbd__lanes3(E[3 * a], E[3 * a + 1],
                                                                           E[3 * a + 2])));
            mbd__store4(c[i].arm, mbd__m3_cols_apply(Ep, mbd__lanes3(d->X[i].r[0], d->X[i].r[1],
                                                                     d->X[i].r[2])));
        }
        const mbd__m3 Ei = rows_of(&c[i]);
        for (int k = 0; k < b->nv; k++) {
            const double *s = d->S + 6 * (b->vadr + k);
            mbd__store4(d->Sw[b->vadr + k], mbd__m3_cols_apply(Ei, mbd__load3(s)));
            mbd__store4(d->Sw[b->vadr + k] + 4, mbd__m3_cols_apply(Ei, mbd__load3(s + 3)));
        }
    }

    /* each body's block column: F = Ic_i S_i in world axes; the entries of its own joint,
       then F shifted up the ancestors, n += arm x f at each step */
    for (int i = 0; i < n; i++) {
        const mbd_body *b = &m->body[i];
        const int ni = b->nv, vi = b->vadr;
        if (ni == 0)
            continue;
        const mbd__m3 Ei = rows_of(&c[i]);
        mbd__v4 fn = { 0 }, ff = { 0 };
        for (int k = 0; k < ni; k++) {
            const double *s = d->S + 6 * (vi + k);
            mbd__inertia4_apply(&c[i].Ic, mbd__load3(s), mbd__load3(s + 3), &fn, &ff);
            fn = mbd__m3_cols_apply(Ei, fn);
            ff = mbd__m3_cols_apply(Ei, ff);
            mbd__store4(d->Fw[k], fn);
            mbd__store4(d->Fw[k] + 4, ff);
            for (int r = k; r >= 0; r--)   /* one value for both triangles: exactly symmetric */
                put_entry(dense, m, d, M, vi + r, vi + k, r < k ? (size_t)(k - 1 - r) : 0,
                          dot8(d->Sw[vi + r], fn, ff));
        }
        size_t pos = 0;   /* entries of ancestor joints written so far, per row */
        for (int j = i; m->body[j].parent >= 0;) {
            const mbd__v4 arm = mbd__load4(c[j].arm);
            j = m->body[j].parent;
            const int nj = m->body[j].nv, vj = m->body[j].vadr;
            if (ni == 1) {   /* F stays in registers */
                fn += MBD__CROSS4(arm, ff);
                if (nj == 1)
                    put_entry(dense, m, d, M, vj, vi, pos, dot8(d->Sw[vj], fn, ff));
                else
                    for (int r = nj - 1; r >= 0; r--)
                        put_entry(dense, m, d, M, vj + r, vi, pos + (size_t)(nj - 1 - r),
                                  dot8(d->Sw[vj + r], fn, ff));
            } else {
                for (int k = 0; k < ni; k++) {
                    const mbd__v4 fk = mbd__load4(d->Fw[k] + 4);
                    const mbd__v4 nk = mbd__load4(d->Fw[k]) + MBD__CROSS4(arm, fk);
                    mbd__store4(d->Fw[k], nk);
                    for (int r = nj - 1; r >= 0; r--)
                        put_entry(dense, m, d, M, vj + r, vi + k,
                                  (size_t)k + pos + (size_t)(nj - 1 - r),
                                  dot8(d->Sw[vj + r], nk, fk));
                }
            }
            pos += (size_t)nj;
        }
    }
}

#endif

/* The same in scalars, as RBDA writes it, with F carried up by X^T in body axes */
MBD__INLINE void book_crba(const int dense, const mbd_model *m, mbd_data *d, double *M)
{
    mbd__composite_inertias(m, d);
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        const int ni = b->nv, vi = b->vadr;
        double *F = d->F;
        const double *Si = d->S + 6 * vi;
        for (int k = 0; k < ni; k++) {
            mbd__inertia_apply(F + 6 * k, &d->Ic[i], Si + 6 * k);
            for (int r = k; r >= 0; r--)
                put_entry(dense, m, d, M, vi + r, vi + k, r < k ? (size_t)(k - 1 - r) : 0,
                          dot6(Si + 6 * r, F + 6 * k));
        }
        size_t pos = 0;
        for (int j = i; ni > 0 && m->body[j].parent >= 0;) {
            for (int k = 0; k < ni; k++)
                mbd__xform_force_inv(F + 6 * k, &d->X[j], F + 6 * k);
            j = m->body[j].parent;
            const int nj = m->body[j].nv, vj = m->body[j].vadr;
            const double *Sj = d->S + 6 * vj;
            for (int k = 0; k < ni; k++)
                for (int r = nj - 1; r >= 0; r--)
                    put_entry(dense, m, d, M, vj + r, vi + k,
                              (size_t)k + pos + (size_t)(nj - 1 - r),
                              dot6(Sj + 6 * r, F + 6 * k));
            pos += (size_t)nj;
        }
    }
}

void mbd__composite_inertias(const mbd_model *m, mbd_data *d)
{
    for (int i = 0; i < m->nbody; i++)
        d->Ic[i] = m->inertia[i];
    for (int i = m->nbody - 1; i >= 0; i--) {
        int p = m->body[i].parent;
        if (p >= 0)
            mbd__inertia_add_to_parent(&d->Ic[p], &d->X[i], &d->Ic[i]);
    }
}

/* the transforms for q (NULL: already in d) and the passes into M (NULL: the rows), the
 * same code for each kernel set; a copy that computes the transforms runs their inline body,
 * so that they too run in its set (performance-notes.md) */
MBD__INLINE void crba_copy(const mbd_model *m, mbd_data *d, const double *q, double *M)
{
    if (q)
        mbd__joint_transforms(m, d, q);
#if defined(MBD__HAVE_VECTORS)
    if (M)
        crba_passes(1, m, d, M);
    else
        crba_passes(0, m, d, M);
#else
    if (M)
        book_crba(1, m, d, M);
    else
        book_crba(0, m, d, M);
#endif
}
static void crba_portable(const mbd_model *m, mbd_data *d, const double *q, double *M)
{
    crba_copy(m, d, q, M);
}
#if defined(MBD__HAVE_AVX2_SET)
MBD__TARGET_AVX2 static void crba_avx2(const mbd_model *m, mbd_data *d, const double *q,
                                       double *M)
{
    crba_copy(m, d, q, M);
}
#endif

/* M's entries (M non-NULL: all nv^2 of it; NULL: the tree-sparse rows and the diagonal)
 * for q (NULL: for the transforms and subspaces already in d); book: the scalar form */
void mbd__crba(const mbd_model *m, mbd_data *d, const double *q, double *M, int book)
{
    if (M)
        memset(M, 0, (size_t)m->nv * (size_t)m->nv * sizeof *M);
    if (book && q)
        mbd__update_transforms(m, d, q);
    if (book && M)
        book_crba(1, m, d, M);
    else if (book)
        book_crba(0, m, d, M);
#if defined(MBD__HAVE_AVX2_SET)
    else if (m->kernels == MBD__KERNELS_AVX2)
        crba_avx2(m, d, q, M);
#endif
    else
        crba_portable(m, d, q, M);
    if (M && m->armature)
        for (int k = 0; k < m->nv; k++)
            M[(size_t)k * m->nv + k] += m->armature[k];
}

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
    mbd__crba(m, d, q, M, 0);
    /* overflow shows on the diagonal: M is positive semi-definite, |M_ij| <= sqrt(M_ii M_jj),
       so an O(nv) check stands for the O(nv^2) one */
    const int nv = m->nv;
    for (int i = 0; i < nv; i++)
        if (mbd__check_result(&M[(size_t)i * nv + i], 1, fn))
            return MBD_ERR_NONFINITE;
    return MBD_OK;
}
