/* transmission.c - the joint-space motor and transmission model (mbd_toolkit.h): motor
 * torques, currents, voltages and electrical power from the generalised forces, and the
 * rotor inertia reflected onto the joint. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "mimic.h"
#include "toolkit.h"

static int motors(const mbd_actuator *a)
{
    return a->count > 0 ? a->count : 1;
}

double mbd_actuator_reflected_inertia(const mbd_actuator *a)
{
    if (!a || !(a->gear_ratio > 0.0))
        return 0.0;
    return motors(a) * a->gear_ratio * a->gear_ratio * a->rotor_inertia;
}

/* the parameters' check; what names the DOF in messages */
static int check_actuator(const mbd_actuator *a, const char *what, const char *fn)
{
    const double x[4] = { a->gear_ratio, a->motor_constant, a->resistance, a->rotor_inertia };
    static const char *const name[4] = { "gear_ratio", "motor_constant", "resistance",
                                         "rotor_inertia" };
    for (int k = 0; k < 4; k++)
        if (!(x[k] >= 0.0) || !isfinite(x[k]))
            return mbd__fail(MBD_ERR_ARGUMENT, "%s: %s: %s = %g is not a finite number >= 0", fn,
                             what, name[k], x[k]);
    if (a->count < 0)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: %s: count %d is negative", fn, what, a->count);
    if (a->gear_ratio > 0.0 && !(a->motor_constant > 0.0))
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: %s: an actuated DOF needs motor_constant > 0",
                         fn, what);
    return MBD_OK;
}

/* the model, parameters checked */
static void eval(const mbd_actuator *a, double tau, double qd, mbd_actuator_output *out)
{
    memset(out, 0, sizeof *out);
    if (!(a->gear_ratio > 0.0))
        return;
    const double c = motors(a), n = a->gear_ratio, k = a->motor_constant;
    out->motor_torque = tau / (n * c);
    out->current = out->motor_torque / k;
    out->voltage = a->resistance * out->current + k * n * qd;
    out->power = c * out->voltage * out->current;
    out->copper_loss = c * a->resistance * out->current * out->current;
}

int mbd_actuator_eval(const mbd_actuator *a, double tau, double qd, mbd_actuator_output *out)
{
    static const char *fn = "mbd_actuator_eval";
    if (!a || !out)
        return mbd__fail(MBD_ERR_NULL, "%s: actuator or output is NULL", fn);
    int rc = check_actuator(a, "actuator", fn);
    if (rc)
        return rc;
    if (!isfinite(tau) || !isfinite(qd))
        return mbd__fail(MBD_ERR_NONFINITE, "%s: non-finite tau or qd", fn);
    eval(a, tau, qd, out);
    return MBD_OK;
}

int mbd_actuator_outputs(const mbd_model *m, const mbd_actuator *act, const double *tau,
                         const double *qd, mbd_actuator_output *out)
{
    /* mimic joints: one actuator per reduced DOF or per joint is not decided (docs/api.md) */
    if (m && m->mimic) return mbd__mimic_unsupported("mbd_actuator_outputs");
    static const char *fn = "mbd_actuator_outputs";
    if (!m || !act || !out)
        return mbd__fail(MBD_ERR_NULL, "%s: model, actuators or output is NULL", fn);
    if (!m->finalized)
        return mbd__fail(MBD_ERR_MISUSE, "%s: the model is not finalised", fn);
    int rc = mbd__check_vector(tau, m->nv, 1, "tau", fn);
    if (!rc)
        rc = mbd__check_vector(qd, m->nv, 0, "qd", fn);
    for (int k = 0; !rc && k < m->nv; k++) {
        char what[160];
        snprintf(what, sizeof what, "DOF %d ('%s')", k, mbd_model_dof_name(m, k));
        rc = check_actuator(&act[k], what, fn);
    }
    if (rc)
        return rc;
    for (int k = 0; k < m->nv; k++)
        eval(&act[k], tau[k], qd ? qd[k] : 0.0, &out[k]);
    return MBD_OK;
}
