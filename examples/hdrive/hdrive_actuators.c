/*
 * hdrive_actuators.c - inverse dynamics along a profile with every coordinate prescribed
 * (the paper's eqs 33-34, W = I): the wrench the bearings must supply, the same wrench as a
 * 6-DOF sensor reads it, the actuator loads with Coulomb friction, the motor currents and
 * their check against Table I.
 */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "hdrive_demo.h"

void hdrive_sensor_default(hdrive_sensor *s)
{
    memset(s, 0, sizeof *s);
    s->pos[2] = -0.05;   /* assumed: 50 mm under the plate's centre plane */
}

double hdrive_friction(double coulomb, double v, double v_s)
{
    if (v_s > 0.0)
        return coulomb * tanh(v / v_s);
    return v > 0.0 ? coulomb : v < 0.0 ? -coulomb : 0.0;
}

void hdrive_leg_forces(double f_total, double yaw, double offset, double legs[2])
{
    /* yaw about e3 from legs at x = +d and x = -d pushing along e2: d (F1 - F2) */
    const double dy = offset > 0.0 ? yaw / (2.0 * offset) : 0.0;
    legs[0] = 0.5 * f_total + dy;
    legs[1] = 0.5 * f_total - dy;
}

void hdrive_friction_params(const hdrive_params *p, mbd_friction_params fp[3])
{
    memset(fp, 0, 3 * sizeof *fp);
    for (int i = 0; i < 3; i++)
        fp[i].smoothing_velocity = p->friction_smoothing_velocity;
    fp[HDRIVE_BEAM].coulomb = p->lin_friction;
    fp[HDRIVE_BEAM].load_coefficient = p->lin_friction_mu;
    fp[HDRIVE_BEAM].moment_arm = p->lin_guide_spacing;
    fp[HDRIVE_ARM].coulomb = p->rot_friction;
}

void hdrive_actuator_models(const hdrive_params *p, mbd_actuator act[HDRIVE_NQ])
{
    memset(act, 0, HDRIVE_NQ * sizeof *act);
    act[HDRIVE_YLM].gear_ratio = 1.0;   /* direct linear motors */
    act[HDRIVE_YLM].motor_constant = p->lin_motor_constant;
    act[HDRIVE_YLM].resistance = p->lin_resistance;
    act[HDRIVE_YLM].count = p->lin_actuator_count;
    act[HDRIVE_PHIRM].gear_ratio = 1.0;   /* direct-drive rotary motor */
    act[HDRIVE_PHIRM].motor_constant = p->rot_motor_constant;
    act[HDRIVE_PHIRM].resistance = p->rot_resistance;
    act[HDRIVE_PHIRM].count = 1;
}

/* one DOF's current through the library's model (NaN for parameters it refuses) */
static double current(const hdrive_params *p, int dof, double load)
{
    mbd_actuator act[HDRIVE_NQ];
    mbd_actuator_output o;
    hdrive_actuator_models(p, act);
    return mbd_actuator_eval(&act[dof], load, 0.0, &o) == MBD_OK ? o.current : NAN;
}

double hdrive_linear_current(const hdrive_params *p, double f_total)
{
    return current(p, HDRIVE_YLM, f_total);
}

double hdrive_rotary_current(const hdrive_params *p, double torque)
{
    return current(p, HDRIVE_PHIRM, torque);
}

static void cross(double out[3], const double a[3], const double b[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

void hdrive_sensor_wrench(const hdrive_sensor *s, const double R[9], const double w[6],
                          double reading[6])
{
    /* sensor axes in world: R_s = R R_mount */
    double Rm[9], Rs[9];
    mbd_rotation_from_tait_bryan(Rm, s->tait_bryan);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            Rs[3 * i + j] = R[3 * i] * Rm[j] + R[3 * i + 1] * Rm[3 + j] + R[3 * i + 2] * Rm[6 + j];
    /* from the platform centre c to the sensor origin, world axes: d = R pos */
    double d[3];
    for (int i = 0; i < 3; i++)
        d[i] = R[3 * i] * s->pos[0] + R[3 * i + 1] * s->pos[1] + R[3 * i + 2] * s->pos[2];
    /* torque about the sensor origin: n_s = n + (c - s) x f = n - d x f; then negate
     * (the platform pushes on the sensor) and write it in sensor axes (R_s^T) */
    double dxf[3], nw[3], fw[3];
    cross(dxf, d, w + 3);
    for (int i = 0; i < 3; i++) {
        nw[i] = -(w[i] - dxf[i]);
        fw[i] = -w[3 + i];
    }
    for (int j = 0; j < 3; j++) {
        reading[j] = Rs[j] * nw[0] + Rs[3 + j] * nw[1] + Rs[6 + j] * nw[2];
        reading[3 + j] = Rs[j] * fw[0] + Rs[3 + j] * fw[1] + Rs[6 + j] * fw[2];
    }
}

int hdrive_evaluate(const hdrive_params *p, const mbd_model *model, mbd_data *data,
                    const hdrive_sensor *sensor, double t, const double q[HDRIVE_NQ],
                    const double qd[HDRIVE_NQ], const double qdd[HDRIVE_NQ],
                    hdrive_sample *out)
{
    if (!p || !model || !data || !sensor || !q || !qd || !qdd || !out)
        return MBD_ERR_NULL;
    if (mbd_model_nv(model) != HDRIVE_NQ || mbd_model_nq(model) != HDRIVE_NQ)
        return MBD_ERR_ARGUMENT;
    double tau[HDRIVE_NQ];
    int st = mbd_inverse_dynamics(model, data, q, qd, qdd, NULL, 0, tau);
    if (st < 0)
        return st;
    double R[9], c[3];
    int st2 = mbd_body_pose(model, data, HDRIVE_PLATFORM, R, c);
    if (st2 < 0)
        return st2;
    /* what the world (the bearings) applies to the platform and everything on it */
    st2 = mbd_joint_wrench(model, data, HDRIVE_PLATFORM, MBD_AXES_WORLD, c, out->wrench);
    if (st2 < 0)
        return st2;

    out->t = t;
    memcpy(out->q, q, sizeof out->q);
    memcpy(out->qd, qd, sizeof out->qd);
    memcpy(out->qdd, qdd, sizeof out->qdd);
    memcpy(out->lambda, tau, sizeof out->lambda);
    hdrive_sensor_wrench(sensor, R, out->wrench, out->sensor);

    /* friction acts between beam and platform (and arm and beam): the actuators must
     * overcome it, the platform's total wrench does not see it (an internal force). The
     * load-dependent part reads the beam's joint wrench of the inverse dynamics above. */
    mbd_friction_params fp[3];
    double tf[HDRIVE_NQ], total[HDRIVE_NQ];
    hdrive_friction_params(p, fp);
    if ((st2 = mbd_joint_friction(model, data, qd, fp, tf)) < 0 ||
        (st2 = mbd_joint_normal_load(model, data, HDRIVE_BEAM, &fp[HDRIVE_BEAM], &out->n_lin)) < 0)
        return st2;
    for (int k = 0; k < HDRIVE_NQ; k++)
        total[k] = tau[k] + tf[k];
    out->f_lin = total[HDRIVE_YLM];
    out->t_rot = total[HDRIVE_PHIRM];
    /* single-force model: the guides carry the yaw torque, each leg half the force */
    hdrive_leg_forces(out->f_lin, 0.0, p->lin_leg_offset, out->f_leg);
    mbd_actuator act[HDRIVE_NQ];
    mbd_actuator_output ao[HDRIVE_NQ];
    hdrive_actuator_models(p, act);
    if ((st2 = mbd_actuator_outputs(model, act, total, qd, ao)) < 0)
        return st2;
    out->i_lin = ao[HDRIVE_YLM].current;
    out->i_rot = ao[HDRIVE_PHIRM].current;
    out->power = ao[HDRIVE_YLM].power + ao[HDRIVE_PHIRM].power;
    /* the tool point (frame poses hold for the q of the inverse dynamics) */
    const int tool = mbd_model_find_frame(model, HDRIVE_FRAME_TOOL);
    if (tool < 0)
        return MBD_ERR_ARGUMENT;
    if ((st2 = mbd_frame_pose(model, data, tool, NULL, out->tool)) < 0)
        return st2;
    return st;
}

int hdrive_friction_loads(const hdrive_params *p, const mbd_model *model, mbd_data *data,
                          const double q[HDRIVE_NQ], const double qd[HDRIVE_NQ],
                          mbd_load loads[4])
{
    if (!p || !model || !data || !q || !qd || !loads)
        return MBD_ERR_NULL;
    int st = mbd_kinematics(model, data, q, qd, NULL);
    if (st < 0)
        return st;
    double Rp[9], Rb[9], pb[3];
    st = mbd_body_pose(model, data, HDRIVE_PLATFORM, Rp, NULL);
    if (st < 0)
        return st;
    st = mbd_body_pose(model, data, HDRIVE_BEAM, Rb, pb);
    if (st < 0)
        return st;
    const double vs = p->friction_smoothing_velocity;
    /* the same law as mbd_joint_friction's constant part */
    const double ff = hdrive_friction(p->lin_friction, qd[HDRIVE_YLM], vs);
    const double tf = hdrive_friction(p->rot_friction, qd[HDRIVE_PHIRM], vs);
    const double e2[3] = {Rp[1], Rp[4], Rp[7]};   /* platform's e2: the slide direction */
    const double e3[3] = {Rb[2], Rb[5], Rb[8]};   /* beam's e3: the rotor axis */
    memset(loads, 0, 4 * sizeof *loads);
    /* linear friction: on the beam against its sliding, the reaction on the platform,
     * both through the beam's origin so that the pair has no net moment */
    loads[0].body = HDRIVE_BEAM;
    loads[0].point_axes = MBD_AXES_BODY;
    loads[0].vector_axes = MBD_AXES_WORLD;
    loads[1].body = HDRIVE_PLATFORM;
    loads[1].point_axes = MBD_AXES_WORLD;
    memcpy(loads[1].point, pb, sizeof pb);
    loads[1].vector_axes = MBD_AXES_WORLD;
    /* rotary friction: a pure torque on the arm against its turning, the reaction on the
     * beam that carries the stator */
    loads[2].body = HDRIVE_ARM;
    loads[2].point_axes = MBD_AXES_BODY;
    loads[2].vector_axes = MBD_AXES_WORLD;
    loads[3].body = HDRIVE_BEAM;
    loads[3].point_axes = MBD_AXES_BODY;
    loads[3].vector_axes = MBD_AXES_WORLD;
    for (int i = 0; i < 3; i++) {
        loads[0].force[i] = -ff * e2[i];
        loads[1].force[i] = ff * e2[i];
        loads[2].torque[i] = -tf * e3[i];
        loads[3].torque[i] = tf * e3[i];
    }
    return MBD_OK;
}

int hdrive_run(const hdrive_params *p, const mbd_model *model, mbd_data *data,
               const hdrive_profile *prof, const hdrive_sensor *sensor, size_t n,
               hdrive_sample *samples)
{
    if (!p || !model || !data || !prof || !sensor || !samples)
        return MBD_ERR_NULL;
    if (n < 2 || hdrive_profile_check(prof, NULL, 0) != 0)
        return MBD_ERR_ARGUMENT;
    const double T = hdrive_profile_duration(prof);
    int warn = 0;
    for (size_t k = 0; k < n; k++) {
        const double t = k == n - 1 ? T : T * (double)k / (double)(n - 1);
        double q[HDRIVE_NQ], qd[HDRIVE_NQ], qdd[HDRIVE_NQ];
        hdrive_profile_eval(prof, t, q, qd, qdd);
        const int st = hdrive_evaluate(p, model, data, sensor, t, q, qd, qdd, &samples[k]);
        if (st < 0)
            return st;
        warn |= st;
    }
    return warn > 0 ? MBD_WARNING : MBD_OK;
}

/* trapezoidal weight of sample k of n: the mean over the time span, endpoints at half */
static double trap_weight(size_t k, size_t n)
{
    return (k == 0 || k == n - 1 ? 0.5 : 1.0) / (double)(n - 1);
}

double hdrive_rms(const double *x, size_t n, size_t stride)
{
    if (n == 0)
        return 0.0;
    if (n == 1)
        return fabs(x[0]);
    double sum = 0.0;
    for (size_t k = 0; k < n; k++)
        sum += trap_weight(k, n) * x[k * stride] * x[k * stride];
    return sqrt(sum);
}

/* peak |x| and RMS of the double member at byte offset off of every sample */
static void series(const hdrive_sample *s, size_t n, size_t off, double *pk, double *rms)
{
    const unsigned char *base = (const unsigned char *)s;
    double m = 0.0, sum = 0.0;
    for (size_t k = 0; k < n; k++) {
        double v;
        memcpy(&v, base + k * sizeof *s + off, sizeof v);
        m = fmax(m, fabs(v));
        sum += (n > 1 ? trap_weight(k, n) : 1.0) * v * v;
    }
    *pk = m;
    if (rms)
        *rms = sqrt(sum);
}

void hdrive_load_stats_compute(const hdrive_params *p, const hdrive_sample *s, size_t n,
                               hdrive_load_stats *st)
{
    memset(st, 0, sizeof *st);
    if (n == 0)
        return;
    const double count = p->lin_actuator_count;
    series(s, n, offsetof(hdrive_sample, f_lin), &st->lin_force_peak, &st->lin_force_rms);
    st->lin_force_peak /= count;
    st->lin_force_rms /= count;
    series(s, n, offsetof(hdrive_sample, i_lin), &st->lin_current_peak, &st->lin_current_rms);
    series(s, n, offsetof(hdrive_sample, t_rot), &st->rot_torque_peak, &st->rot_torque_rms);
    series(s, n, offsetof(hdrive_sample, i_rot), &st->rot_current_peak, &st->rot_current_rms);
    for (size_t i = 0; i < 6; i++) {
        series(s, n, offsetof(hdrive_sample, wrench) + i * sizeof(double), &st->wrench_peak[i],
               NULL);
        series(s, n, offsetof(hdrive_sample, sensor) + i * sizeof(double), &st->sensor_peak[i],
               NULL);
    }
}

static void set_check(hdrive_limit_check *c, const char *name, const char *unit, double value,
                      double limit)
{
    c->name = name;
    c->unit = unit;
    c->value = value;
    c->limit = limit;
    c->margin = limit - value;
    c->pass = value <= limit;
}

int hdrive_limit_checks(const hdrive_params *p, const hdrive_load_stats *st,
                        hdrive_limit_check checks[HDRIVE_NCHECKS])
{
    set_check(&checks[0], "linear current per actuator, peak", "A", st->lin_current_peak,
              p->lin_peak_current);
    set_check(&checks[1], "linear current per actuator, RMS", "A", st->lin_current_rms,
              p->lin_cont_current);
    set_check(&checks[2], "linear force per actuator, RMS", "N", st->lin_force_rms,
              p->lin_cont_force);
    set_check(&checks[3], "rotary current, peak", "A", st->rot_current_peak,
              p->rot_peak_current);
    set_check(&checks[4], "rotary current, RMS", "A", st->rot_current_rms,
              p->rot_cont_current);
    set_check(&checks[5], "rotary torque, RMS", "N m", st->rot_torque_rms,
              p->rot_cont_torque);
    int failed = 0;
    for (int i = 0; i < HDRIVE_NCHECKS; i++)
        failed += !checks[i].pass;
    return failed;
}

void hdrive_print_limit_table(FILE *f, const hdrive_limit_check *checks, int n)
{
    fprintf(f, "%-36s %11s %11s %11s %7s  %s\n", "check (Table I limit)", "value", "limit",
            "margin", "used", "result");
    for (int i = 0; i < n; i++) {
        const hdrive_limit_check *c = &checks[i];
        char v[32], l[32], m[32];
        snprintf(v, sizeof v, "%.4g %s", c->value, c->unit);
        snprintf(l, sizeof l, "%.4g %s", c->limit, c->unit);
        snprintf(m, sizeof m, "%.4g %s", c->margin, c->unit);
        const double used = c->limit > 0.0 ? 100.0 * c->value / c->limit : 0.0;
        fprintf(f, "%-36s %11s %11s %11s %6.1f%%  %s\n", c->name, v, l, m, used,
                c->pass ? "pass" : "FAIL");
    }
}
