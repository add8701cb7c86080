/* friction.c - joint friction as a generalised force apart from the rigid-body tau: viscous,
 * Coulomb smoothed by tanh, and Coulomb proportional to the normal load that the joint's own
 * reaction wrench puts on it (mbd_toolkit.h states the law; docs/theory.md derives it). */
#include <math.h>
#include <string.h>

#include "mimic.h"
#include "toolkit.h"

/* Models with mimic joints are refused here: each joint's law acts on its own rate and load,
 * and whether the reduced output is G^T tau_friction (a mimic's friction felt by its primary's
 * motor) or a per-joint table is not decided (docs/api.md, "Mimic joints"). */

int mbd_friction_params_from_model(const mbd_model *m, double vs, mbd_friction_params *p)
{
    if (m && m->mimic) return mbd__mimic_unsupported("mbd_friction_params_from_model");
    static const char *fn = "mbd_friction_params_from_model";
    if (!m || !p)
        return mbd__fail(MBD_ERR_NULL, "%s: model or params is NULL", fn);
    if (!(vs >= 0.0) || !isfinite(vs))
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: smoothing velocity %g is not >= 0", fn, vs);
    for (int i = 0; i < m->nbody; i++) {
        memset(&p[i], 0, sizeof p[i]);
        p[i].viscous = m->def[i].damping;
        p[i].coulomb = m->def[i].friction;
        p[i].smoothing_velocity = vs;
    }
    return MBD_OK;
}

static int is_axial(const mbd_body *b)
{
    return b->type == MBD_JOINT_REVOLUTE || b->type == MBD_JOINT_PRISMATIC ||
           b->type == MBD_JOINT_HELICAL;
}

/* body i's parameters: finite, non-negative, a smoothing velocity where a Coulomb term needs
 * one, a load coefficient only on joints with an axis */
static int check_params(const mbd_model *m, int i, const mbd_friction_params *p, const char *fn)
{
    const double x[6] = { p->viscous, p->coulomb, p->smoothing_velocity, p->load_coefficient,
                          p->bearing_radius, p->moment_arm };
    static const char *const name[6] = { "viscous", "coulomb", "smoothing_velocity",
                                         "load_coefficient", "bearing_radius", "moment_arm" };
    const char *body = m->def[i].name;
    for (int k = 0; k < 6; k++)
        if (!(x[k] >= 0.0) || !isfinite(x[k]))
            return mbd__fail(MBD_ERR_ARGUMENT, "%s: body '%s': friction %s = %g is not a "
                             "finite number >= 0", fn, body, name[k], x[k]);
    if ((p->coulomb > 0.0 || p->load_coefficient > 0.0) && !(p->smoothing_velocity > 0.0))
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: body '%s': Coulomb friction needs a "
                         "smoothing_velocity > 0", fn, body);
    if (p->load_coefficient > 0.0 && !is_axial(&m->body[i]))
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: body '%s': load-dependent friction needs a "
                         "revolute, prismatic or helical joint", fn, body);
    return MBD_OK;
}

/* N = |f_perp| + |n_perp| / L from the joint wrench about the body origin, body axes */
static int normal_load(const mbd_model *m, mbd_data *d, int i, double L, double *N,
                       const char *fn)
{
    static const double origin[3] = { 0.0, 0.0, 0.0 };
    double w[6];
    int rc = mbd_joint_wrench(m, d, i, MBD_AXES_BODY, origin, w);
    if (rc)
        return rc == MBD_ERR_MISUSE
                   ? mbd__fail(MBD_ERR_MISUSE, "%s: load-dependent friction reads the joint "
                               "wrenches: call mbd_inverse_dynamics first", fn)
                   : rc;
    const double *a = m->body[i].axis;
    double fa = mbd__dot3(a, w + 3), na = mbd__dot3(a, w), fp[3], np[3];
    for (int k = 0; k < 3; k++) {
        fp[k] = w[3 + k] - fa * a[k];
        np[k] = w[k] - na * a[k];
    }
    *N = sqrt(mbd__dot3(fp, fp));
    if (L > 0.0)
        *N += sqrt(mbd__dot3(np, np)) / L;
    return MBD_OK;
}

int mbd_joint_normal_load(const mbd_model *m, mbd_data *d, int body,
                          const mbd_friction_params *p, double *load)
{
    static const char *fn = "mbd_joint_normal_load";
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_body(m, body, fn);
    if (!rc && !load)
        rc = mbd__fail(MBD_ERR_NULL, "%s: load is NULL", fn);
    if (!rc && !is_axial(&m->body[body]))
        rc = mbd__fail(MBD_ERR_ARGUMENT, "%s: body '%s' has no revolute, prismatic or helical "
                       "joint", fn, m->def[body].name);
    if (!rc && p)
        rc = check_params(m, body, p, fn);
    if (rc)
        return rc;
    return normal_load(m, d, body, p ? p->moment_arm : 0.0, load, fn);
}

/* the law, for all bodies; with_load 0 leaves the load-dependent terms out (checked zero) */
static int friction(const mbd_model *m, mbd_data *d, const double *qd,
                    const mbd_friction_params *params, double *tau, const char *fn)
{
    for (int i = 0; i < m->nbody; i++) {
        int rc = check_params(m, i, &params[i], fn);
        if (rc)
            return rc;
    }
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        const mbd_friction_params *p = &params[i];
        double slip = p->coulomb;
        if (p->load_coefficient > 0.0) {
            double N;
            int rc = normal_load(m, d, i, p->moment_arm, &N, fn);
            if (rc)
                return rc;
            slip += p->load_coefficient * N *
                    (b->type == MBD_JOINT_PRISMATIC ? 1.0 : p->bearing_radius);
        }
        for (int k = b->vadr; k < b->vadr + b->nv; k++) {
            tau[k] = p->viscous * qd[k];
            if (slip > 0.0)
                tau[k] += slip * tanh(qd[k] / p->smoothing_velocity);
        }
    }
    return MBD_OK;
}

static int check_common(const mbd_model *m, const mbd_data *d, const double *qd,
                        const mbd_friction_params *params, const double *out, const char *fn)
{
    int rc = mbd__check_call(m, d, fn);
    if (!rc && (!params || !out))
        rc = mbd__fail(MBD_ERR_NULL, "%s: params or output is NULL", fn);
    if (!rc)
        rc = mbd__check_vector(qd, m->nv, 1, "qd", fn);
    return rc;
}

int mbd_joint_friction(const mbd_model *m, mbd_data *d, const double *qd,
                       const mbd_friction_params *params, double *tau)
{
    if (m && m->mimic) return mbd__mimic_unsupported("mbd_joint_friction");
    static const char *fn = "mbd_joint_friction";
    int rc = check_common(m, d, qd, params, tau, fn);
    return rc ? rc : friction(m, d, qd, params, tau, fn);
}

int mbd_forward_dynamics_friction(const mbd_model *m, mbd_data *d, const double *q,
                                  const double *qd, const double *tau, const mbd_load *loads,
                                  int nloads, const mbd_friction_params *params, double *qdd)
{
    if (m && m->mimic) return mbd__mimic_unsupported("mbd_forward_dynamics_friction");
    static const char *fn = "mbd_forward_dynamics_friction";
    int rc = check_common(m, d, qd, params, qdd, fn);
    if (!rc)
        rc = mbd__check_vector(tau, m->nv, 1, "tau", fn);
    for (int i = 0; !rc && i < m->nbody; i++)
        if (params[i].load_coefficient != 0.0)
            rc = mbd__fail(MBD_ERR_ARGUMENT, "%s: body '%s': load-dependent friction depends on "
                           "qdd through the joint wrenches; forward dynamics takes viscous and "
                           "Coulomb friction only", fn, m->def[i].name);
    if (rc)
        return rc;
    double *net = d->toolkit->tau;
    rc = friction(m, d, qd, params, net, fn);
    if (rc)
        return rc;
    for (int k = 0; k < m->nv; k++)
        net[k] = tau[k] - net[k];
    return mbd_forward_dynamics(m, d, q, qd, net, loads, nloads, qdd);
}
