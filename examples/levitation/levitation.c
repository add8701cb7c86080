/*
 * levitation.c - bearings, servo, parameter errors and the simulation runs of the levitated
 * H-drive (levitation.h, docs/levitation.md).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mbd_sim.h>

#include "identify/hdrive_identify.h"
#include "levitation.h"

static const double pi = 3.14159265358979323846;

const char *lev_case_name(lev_case c)
{
    switch (c) {
    case LEV_CASE_NO_FF: return "no_ff";
    case LEV_CASE_FF_EXACT: return "ff_exact";
    case LEV_CASE_FF_MODEL: return "ff_model";
    case LEV_CASE_FF_IDENTIFIED: return "ff_identified";
    default: return "?";
    }
}

const char *lev_axis_name(int axis)
{
    static const char *const names[6] = {"x", "y", "z", "theta", "psi", "phi"};
    return axis >= 0 && axis < 6 ? names[axis] : "?";
}

const char *lev_axis_unit(int axis)
{
    return axis >= 0 && axis < 3 ? "m" : axis < 6 ? "rad" : "?";
}

void lev_settings_default(lev_settings *s)
{
    memset(s, 0, sizeof *s);
    /* 80 Hz: the paper's rigid model is meant for the band below 80 Hz and the base plate's
     * first eigenmode is 350 Hz, so the loop stays a factor ~4 below the structure */
    s->bandwidth_hz = 80.0;
    s->zeta = 0.7;
    s->gains = LEV_GAINS_DECOUPLED;
    /* the beam and arm servos 2.5x faster than the bearings, so the manipulator follows
     * its profile while the platform moves */
    s->servo_hz = 200.0;
    s->servo_zeta = 1.0;
    /* RK4 is stable to w dt = 2.8; the fastest pole here, 200 Hz critically damped, has
     * w dt = 0.13 at 1e-4 s, where RK4's error is ~ (w dt)^4 / 120 per unit of motion */
    s->dt = 1e-4;
    s->id_noise = 0.01;
    s->model_error = 0.1;
    s->error_seed = 0;
}

/* ---- case 3: a model with parameters off by a fraction ------------------------------- */

/* small xorshift generator for the error signs (same sequence on every platform) */
static unsigned next_sign_state(unsigned *st)
{
    unsigned x = *st ? *st : 0x9e3779b9u;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *st = x;
    return x;
}

static double sign_of(unsigned *st, unsigned seed)
{
    if (seed == 0)
        return 1.0;
    return (next_sign_state(st) >> 7) & 1u ? 1.0 : -1.0;
}

void lev_perturb_params(const hdrive_params *in, double error, unsigned seed,
                        hdrive_params *out)
{
    hdrive_params p = *in;
    unsigned st = seed * 2654435761u + 1u;
    double *masses[3] = {&p.m1, &p.m2, &p.m3};
    for (int i = 0; i < 3; i++)
        *masses[i] *= 1.0 + sign_of(&st, seed) * error;
    /* one factor per matrix keeps each inertia symmetric positive definite */
    double *inertias[3] = {p.J1, p.J2, p.J3};
    for (int i = 0; i < 3; i++) {
        const double f = 1.0 + sign_of(&st, seed) * error;
        for (int k = 0; k < 9; k++)
            inertias[i][k] *= f;
    }
    double *offsets[5] = {p.r1lcl, p.r21, p.r2lcl, p.r32, p.r3lcl};
    for (int i = 0; i < 5; i++)
        for (int k = 0; k < 3; k++)
            offsets[i][k] *= 1.0 + sign_of(&st, seed) * error;
    *out = p;
}

/* ---- bearing gains ------------------------------------------------------------------- */

int lev_design_gains(const mbd_model *model, mbd_data *data, const double *q_design,
                     double bandwidth_hz, double zeta, lev_gain_mode mode, lev_gains *g)
{
    if (!model || !data || !q_design || !g)
        return MBD_ERR_NULL;
    const int nv = mbd_model_nv(model);
    if (nv < 6 || !(bandwidth_hz > 0.0) || !(zeta >= 0.0) ||
        (mode != LEV_GAINS_DECOUPLED && mode != LEV_GAINS_DIAGONAL))
        return MBD_ERR_ARGUMENT;
    double *M = malloc((size_t)nv * (size_t)nv * sizeof *M);
    if (!M)
        return MBD_ERR_NOMEM;
    const int st = mbd_mass_matrix(model, data, q_design, M);
    if (st < 0) {
        free(M);
        return st;
    }
    memset(g, 0, sizeof *g);
    g->omega = 2.0 * pi * bandwidth_hz;
    g->zeta = zeta;
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++) {
            const double mij = M[i * nv + j];
            g->Mpp[6 * i + j] = mij;
            if (mode == LEV_GAINS_DECOUPLED || i == j) {
                g->Kp[6 * i + j] = g->omega * g->omega * mij;
                g->Kd[6 * i + j] = 2.0 * zeta * g->omega * mij;
            }
        }
    free(M);
    return MBD_OK;
}

/* ---- the controller ------------------------------------------------------------------ */

int lev_controller_init(lev_controller *c, const mbd_model *plant, const mbd_model *ff_model,
                        const lev_settings *s, const double *q_rest, const double *q_design,
                        lev_reference_fn ref, void *ref_ctx)
{
    if (!c)
        return MBD_ERR_NULL;
    memset(c, 0, sizeof *c);
    if (!plant || !s || !q_rest || !q_design || !ref)
        return MBD_ERR_NULL;
    const int nv = mbd_model_nv(plant);
    if (nv < 6 || mbd_model_nq(plant) != nv ||
        mbd_body_dof_count(plant, 0) != 6 || mbd_body_parent(plant, 0) != MBD_WORLD)
        return MBD_ERR_ARGUMENT;   /* platform: body 0, Tait-Bryan floating joint */
    if (ff_model && (mbd_model_nv(ff_model) != nv || mbd_model_nq(ff_model) != nv))
        return MBD_ERR_ARGUMENT;
    c->plant = plant;
    c->ff_model = ff_model;
    c->nv = nv;
    c->ref = ref;
    c->ref_ctx = ref_ctx;
    c->plant_data = mbd_data_create(plant);
    c->ff_data = ff_model ? mbd_data_create(ff_model) : NULL;
    c->buf = calloc(6 * (size_t)nv, sizeof *c->buf);
    int st = MBD_ERR_NOMEM;
    if (!c->plant_data || (ff_model && !c->ff_data) || !c->buf)
        goto fail;
    st = lev_design_gains(plant, c->plant_data, q_design, s->bandwidth_hz, s->zeta, s->gains,
                          &c->gains);
    if (st < 0)
        goto fail;
    const double ws = 2.0 * pi * s->servo_hz;
    c->servo_kp = ws * ws;
    c->servo_kd = 2.0 * s->servo_zeta * ws;

    /* gravity compensation, calibrated at rest: the bias force h(q_rest, 0) of the plant is
     * exactly the generalised force that holds it there (weight and its moment about the
     * platform centre). A real system measures it, so it is the plant's, in every case. */
    double *h = c->buf;
    st = mbd_bias_forces(plant, c->plant_data, q_rest, NULL, h);
    if (st < 0)
        goto fail;
    memcpy(c->static_wrench, h, sizeof c->static_wrench);
    /* the feed-forward model adds only its dynamic part, ID(t) - its own static wrench */
    if (ff_model) {
        st = mbd_bias_forces(ff_model, c->ff_data, q_rest, NULL, h);
        if (st < 0)
            goto fail;
        memcpy(c->ff_static, h, sizeof c->ff_static);
    }
    return MBD_OK;
fail:
    lev_controller_free(c);
    return st;
}

void lev_controller_free(lev_controller *c)
{
    if (!c)
        return;
    mbd_data_free(c->plant_data);
    mbd_data_free(c->ff_data);
    free(c->buf);
    c->plant_data = c->ff_data = NULL;
    c->buf = NULL;
}

int lev_control(void *user, double t, const double *q, const double *qd, double *tau,
                mbd_load *loads, int *nloads)
{
    (void)loads;
    lev_controller *c = user;
    const int nv = c->nv;
    double *qr = c->buf, *qdr = qr + nv, *qddr = qdr + nv, *v = qddr + nv, *tff = v + nv,
           *tsv = tff + nv;
    *nloads = 0;
    c->ref(c->ref_ctx, t, qr, qdr, qddr);

    /* bearings, in the floating joint's generalised coordinates */
    double e[6], ed[6];
    for (int i = 0; i < 6; i++) {
        e[i] = qr[i] - q[i];
        ed[i] = qdr[i] - qd[i];
    }
    for (int i = 0; i < 6; i++) {
        double u = 0.0;
        for (int j = 0; j < 6; j++)
            u += c->gains.Kp[6 * i + j] * e[j] + c->gains.Kd[6 * i + j] * ed[j];
        c->last_pd[i] = u;
        c->last_ff[i] = 0.0;
    }
    /* feed-forward: the wrench that holds the platform on its planned (nominal) pose while
     * the manipulator follows the planned profile, from the feed-forward model */
    if (c->ff_model) {
        const int st = mbd_inverse_dynamics(c->ff_model, c->ff_data, qr, qdr, qddr, NULL, 0,
                                            tff);
        if (st < 0)
            return 1;
        for (int i = 0; i < 6; i++)
            c->last_ff[i] = tff[i] - c->ff_static[i];
    }
    for (int i = 0; i < 6; i++)
        tau[i] = c->static_wrench[i] + c->last_pd[i] + c->last_ff[i];

    /* servo: computed torque on the manipulator's own coordinates (platform acceleration
     * taken as zero: the motors' controller does not measure it) */
    if (nv > 6) {
        for (int i = 0; i < 6; i++)
            v[i] = 0.0;
        for (int i = 6; i < nv; i++)
            v[i] = qddr[i] + c->servo_kd * (qdr[i] - qd[i]) + c->servo_kp * (qr[i] - q[i]);
        const int st = mbd_inverse_dynamics(c->plant, c->plant_data, q, qd, v, NULL, 0, tsv);
        if (st < 0)
            return 1;
        for (int i = 6; i < nv; i++)
            tau[i] = tsv[i];
    }
    return 0;
}

/* ---- simulation ---------------------------------------------------------------------- */

void lev_series_free(lev_series *s)
{
    if (!s)
        return;
    free(s->t);
    free(s->err);
    free(s->servo_err);
    free(s->bearing);
    free(s->pd);
    memset(s, 0, sizeof *s);
}

typedef struct log_ctx {
    lev_controller *c;
    lev_series *out;
    double *tau;   /* nv */
    int failed;
} log_ctx;

static void record(log_ctx *lc, double t, const double *q, const double *qd)
{
    lev_series *s = lc->out;
    lev_controller *c = lc->c;
    const size_t k = s->n;
    if (k >= s->cap) {
        lc->failed = 1;
        return;
    }
    /* the command at this state: bearings and the reference it was taken against */
    mbd_load dummy;
    int nl = 0;
    memset(lc->tau, 0, (size_t)c->nv * sizeof *lc->tau);
    if (lev_control(c, t, q, qd, lc->tau, &dummy, &nl) != 0) {
        lc->failed = 1;
        return;
    }
    const double *qr = c->buf;
    s->t[k] = t;
    for (int i = 0; i < 6; i++) {
        s->err[6 * k + (size_t)i] = q[i] - qr[i];
        s->bearing[6 * k + (size_t)i] = lc->tau[i];
        s->pd[6 * k + (size_t)i] = c->last_pd[i];
    }
    for (int i = 0; i < s->nm; i++)
        s->servo_err[(size_t)s->nm * k + (size_t)i] = q[6 + i] - qr[6 + i];
    s->n = k + 1;
}

static int control_stage(void *user, double t, const double *q, const double *qd,
                         double *tau, mbd_load *loads, int *nloads)
{
    log_ctx *lc = user;
    return lev_control(lc->c, t, q, qd, tau, loads, nloads);
}

static int log_step(void *user, double t, const double *q, const double *qd)
{
    log_ctx *lc = user;
    record(lc, t, q, qd);
    return lc->failed;
}

static double wall_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int lev_simulate(const mbd_model *plant, lev_controller *c, const lev_settings *s,
                 const double *q0, const double *qd0, double t_end, lev_series *out)
{
    if (!plant || !c || !s || !q0 || !out)
        return MBD_ERR_NULL;
    memset(out, 0, sizeof *out);
    if (!(s->dt > 0.0) || !(t_end >= 0.0))
        return MBD_ERR_ARGUMENT;
    const int nv = c->nv;
    const size_t steps = (size_t)ceil(t_end / s->dt - 1e-9);
    out->cap = steps + 2;
    out->nm = nv - 6;
    out->t = malloc(out->cap * sizeof *out->t);
    out->err = malloc(6 * out->cap * sizeof *out->err);
    out->servo_err = malloc((size_t)(out->nm > 0 ? out->nm : 1) * out->cap *
                            sizeof *out->servo_err);
    out->bearing = malloc(6 * out->cap * sizeof *out->bearing);
    out->pd = malloc(6 * out->cap * sizeof *out->pd);
    double *state = malloc(3 * (size_t)nv * sizeof *state);
    if (!out->t || !out->err || !out->servo_err || !out->bearing || !out->pd || !state) {
        free(state);
        lev_series_free(out);
        return MBD_ERR_NOMEM;
    }
    double *q = state, *qd = q + nv, *tau = qd + nv;
    memcpy(q, q0, (size_t)nv * sizeof *q);
    if (qd0)
        memcpy(qd, qd0, (size_t)nv * sizeof *qd);
    else
        memset(qd, 0, (size_t)nv * sizeof *qd);

    log_ctx lc = {c, out, tau, 0};
    mbd_sim_options o = mbd_sim_default_options();
    o.integrator = MBD_INTEGRATOR_RK4;
    o.dt = s->dt;
    o.control = control_stage;
    o.log = log_step;
    o.user = &lc;   /* mbd_sim passes one user pointer to both callbacks */
    mbd_sim *sim = mbd_sim_create(plant, &o);
    if (!sim) {
        free(state);
        lev_series_free(out);
        return MBD_ERR_ARGUMENT;
    }
    double t = 0.0;
    record(&lc, t, q, qd);
    const double w0 = wall_now();
    int st = lc.failed ? MBD_ERR_ARGUMENT : mbd_sim_run(sim, &t, t_end, q, qd);
    out->wall_s = wall_now() - w0;
    mbd_sim_stats(sim, &out->steps, NULL, &out->evaluations);
    mbd_sim_free(sim);
    free(state);
    if (st == MBD_OK && lc.failed)
        st = MBD_ERR_ARGUMENT;
    if (st > 0)   /* a callback stopped the run: the controller's RNEA failed */
        st = MBD_ERR_ARGUMENT;
    return st;
}

/* ---- the H-drive demonstration ------------------------------------------------------- */

static void hdrive_reference(void *ctx, double t, double *q, double *qd, double *qdd)
{
    hdrive_profile_eval(ctx, t, q, qd, qdd);
}

void lev_hdrive_design_pose(const hdrive_profile *prof, double q[HDRIVE_NQ])
{
    memset(q, 0, HDRIVE_NQ * sizeof *q);
    q[HDRIVE_YLM] = prof->beam.start + 0.5 * prof->beam.stroke;
    q[HDRIVE_PHIRM] = prof->arm.start + 0.5 * prof->arm.stroke;
}

int lev_run_hdrive(const hdrive_params *p, const hdrive_profile *prof, const lev_settings *s,
                   lev_case which, lev_series *out)
{
    if (!p || !prof || !s || !out)
        return MBD_ERR_NULL;
    memset(out, 0, sizeof *out);
    if (prof->platform_motion || (int)which < 0 || which >= LEV_NCASES)
        return MBD_ERR_ARGUMENT;   /* the platform's reference is its nominal pose */
    mbd_model *plant = NULL, *ff = NULL;
    int st = hdrive_build_model(p, &plant);
    if (st < 0)
        return st;
    if (which == LEV_CASE_FF_EXACT) {
        st = hdrive_build_model(p, &ff);
    } else if (which == LEV_CASE_FF_MODEL) {
        hdrive_params pe;
        lev_perturb_params(p, s->model_error, s->error_seed, &pe);
        st = hdrive_build_model(&pe, &ff);
    } else if (which == LEV_CASE_FF_IDENTIFIED) {
        st = hid_identified_model(p, s->id_noise, 1, 1u, &ff);
    }
    if (st < 0) {
        mbd_model_free(plant);
        return st;
    }
    /* start at rest at the profile's first point; calibrate the static wrench there */
    double q0[HDRIVE_NQ], qd0[HDRIVE_NQ], qdesign[HDRIVE_NQ];
    hdrive_profile_eval(prof, 0.0, q0, qd0, NULL);
    lev_hdrive_design_pose(prof, qdesign);
    lev_controller c;
    st = lev_controller_init(&c, plant, ff, s, q0, qdesign, hdrive_reference, (void *)prof);
    if (st >= 0)
        st = lev_simulate(plant, &c, s, q0, qd0, hdrive_profile_duration(prof), out);
    lev_controller_free(&c);
    mbd_model_free(ff);
    mbd_model_free(plant);
    return st;
}

/* ---- statistics ---------------------------------------------------------------------- */

void lev_stats_compute(const lev_series *s, lev_stats *st)
{
    memset(st, 0, sizeof *st);
    if (!s || s->n == 0)
        return;
    for (int i = 0; i < 6; i++) {
        double peak = 0.0, integral = 0.0;
        for (size_t k = 0; k < s->n; k++) {
            const double e = s->err[6 * k + (size_t)i];
            peak = fmax(peak, fabs(e));
            if (k > 0) {
                const double e0 = s->err[6 * (k - 1) + (size_t)i];
                integral += 0.5 * (e0 * e0 + e * e) * (s->t[k] - s->t[k - 1]);
            }
        }
        const double T = s->t[s->n - 1] - s->t[0];
        st->peak[i] = peak;
        st->rms[i] = T > 0.0 ? sqrt(integral / T) : peak;
    }
    for (int i = 0; i < s->nm && i < 8; i++)
        for (size_t k = 0; k < s->n; k++)
            st->servo_peak[i] =
                fmax(st->servo_peak[i], fabs(s->servo_err[(size_t)s->nm * k + (size_t)i]));
}
