/* energy.c - kinetic and potential energy, centre of mass and spatial momentum. */
#include <string.h>

#include "mimic.h"
#include "internal.h"

int mbd_energy(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
               double *kinetic, double *potential)
{
    if (mbd__mimic_on(m, d)) return mbd__mimic_energy(m, d, q, qd, kinetic, potential);
    static const char *fn = "mbd_energy";
    static const double zero[6] = { 0 };
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, qd, NULL, fn);
    if (rc)
        return rc;
    mbd__forward_pass(m, d, q, qd, NULL, zero);
    mbd__update_poses(m, d);
    double T = 0.0, V = 0.0;
    for (int i = 0; i < m->nbody; i++) {
        const mbd_inertia *I = &m->inertia[i];
        double Iv[6], c[3];
        mbd__inertia_apply(Iv, I, d->v[i]);
        for (int k = 0; k < 6; k++)
            T += 0.5 * d->v[i][k] * Iv[k];
        /* V = -m g . c_world with m c_world = m p0 + R0 h */
        mbd__mat3_vec(c, d->R0[i], I->h);
        for (int k = 0; k < 3; k++)
            V -= m->gravity[k] * (I->m * d->p0[i][k] + c[k]);
    }
    if (m->armature && qd)   /* the rotors: 1/2 J_a qd^2 */
        for (int k = 0; k < m->nv; k++)
            T += 0.5 * m->armature[k] * qd[k] * qd[k];
    if (kinetic)
        *kinetic = T;
    if (potential)
        *potential = V;
    double TV[2] = { T, V };
    return mbd__check_result(TV, 2, fn);
}

int mbd_center_of_mass(const mbd_model *m, mbd_data *d, const double *q, double com[3],
                       double *mass)
{
    if (mbd__mimic_on(m, d)) return mbd__mimic_center_of_mass(m, d, q, com, mass);
    static const char *fn = "mbd_center_of_mass";
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, NULL, NULL, fn);
    if (!rc && !com)
        rc = mbd__fail(MBD_ERR_NULL, "%s: com is NULL", fn);
    if (rc)
        return rc;
    mbd__update_transforms(m, d, q);
    mbd__update_poses(m, d);
    double mc[3] = { 0 }, mt = 0.0;
    for (int i = 0; i < m->nbody; i++) {
        const mbd_inertia *I = &m->inertia[i];
        double c[3];
        mbd__mat3_vec(c, d->R0[i], I->h);
        for (int k = 0; k < 3; k++)
            mc[k] += I->m * d->p0[i][k] + c[k];
        mt += I->m;
    }
    if (mass)
        *mass = mt;
    if (mt <= 0.0) {
        memset(com, 0, 3 * sizeof(double));
        return mbd__fail(MBD_WARNING, "%s: the model has no mass; centre of mass set to 0", fn);
    }
    for (int k = 0; k < 3; k++)
        com[k] = mc[k] / mt;
    return MBD_OK;
}

int mbd_momentum(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                 const double point[3], double h[6])
{
    if (mbd__mimic_on(m, d)) return mbd__mimic_momentum(m, d, q, qd, point, h);
    static const char *fn = "mbd_momentum";
    static const double zero[6] = { 0 };
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_state(m, q, qd, NULL, fn);
    if (!rc && !h)
        rc = mbd__fail(MBD_ERR_NULL, "%s: momentum is NULL", fn);
    if (!rc && point && mbd__find_nonfinite(point, 3) >= 0)
        rc = mbd__fail(MBD_ERR_NONFINITE, "%s: non-finite point", fn);
    if (rc)
        return rc;
    mbd__forward_pass(m, d, q, qd, NULL, zero);
    mbd__update_poses(m, d);
    const double *P = point ? point : zero;
    memset(h, 0, 6 * sizeof(double));
    for (int i = 0; i < m->nbody; i++) {
        double hb[6], L[3], p[3], t[3];
        mbd__inertia_apply(hb, &m->inertia[i], d->v[i]);
        mbd__mat3_vec(L, d->R0[i], hb);
        mbd__mat3_vec(p, d->R0[i], hb + 3);
        double arm[3] = { d->p0[i][0] - P[0], d->p0[i][1] - P[1], d->p0[i][2] - P[2] };
        mbd__cross3(t, arm, p);
        for (int k = 0; k < 3; k++) {
            h[k] += L[k] + t[k];
            h[3 + k] += p[k];
        }
    }
    return mbd__check_result(h, 6, fn);
}
