/* integrate.c - time integration: semi-implicit Euler, RK4 and Dormand-Prince 5(4) over
 * forward dynamics (ABA), with a control callback per stage and a log callback per step.
 *
 * The Runge-Kutta methods work in local coordinates around the step's start q0: the state
 * is (X, V) with q = q0 (+) X (mbd_integrate_configuration with dt = 1) and V = qd. For all
 * joints but the free joint's rotation X' = V; for the free joint's body angular velocity w
 * the quaternion moves as quat = quat0 exp(X/2), so X' = Jr(X)^-1 w with Jr the right
 * Jacobian of SO(3) (Runge-Kutta-Munthe-Kaas). Without that correction a tumbling body
 * would lose the methods' order (the local error of X would be O(h^3)). */
#include <math.h>
#include <string.h>

#include "internal.h"

#define MAX_STAGES 7
/* a remainder within this fraction of a step is taken whole as the last step, so that
   rounding in t never leaves a sliver of a step before an end time */
#define LAND_SLACK 1e-9

struct mbd_sim {
    const mbd_model *model;
    mbd_data *data;
    mbd_sim_options opt;
    int nq, nv;
    int nfree, *free_rot;        /* first angular DOF of each free joint */
    int *qscale_idx;             /* per DOF: coordinate whose size scales its error, -1: 1 */
    double *tau;                 /* control output */
    mbd_load *loads;
    double *X, *V;               /* stage state in local coordinates */
    double *qs;                  /* stage configuration q0 (+) X */
    double *KX[MAX_STAGES], *KV[MAX_STAGES];  /* stage derivatives */
    double *q1, *qd1, *X1, *errX, *errV;
    double h_next;               /* DOPRI5: proposed next step */
    long steps, rejected, evals;
};

mbd_sim_options mbd_sim_default_options(void)
{
    mbd_sim_options o;
    memset(&o, 0, sizeof o);
    o.integrator = MBD_INTEGRATOR_RK4;
    o.dt = 1e-3;
    o.rtol = 1e-8;
    o.atol = 1e-10;
    o.dt_min = 1e-12;
    o.dt_max = 0.1;
    o.max_loads = 16;
    return o;
}

void mbd_sim_free(mbd_sim *s)
{
    if (!s)
        return;
    mbd_data_free(s->data);
    mbd__free(s->free_rot);
    mbd__free(s->qscale_idx);
    mbd__free(s->tau);
    mbd__free(s->loads);
    mbd__free(s->X);
    mbd__free(s->V);
    mbd__free(s->qs);
    for (int k = 0; k < MAX_STAGES; k++) {
        mbd__free(s->KX[k]);
        mbd__free(s->KV[k]);
    }
    mbd__free(s->q1);
    mbd__free(s->qd1);
    mbd__free(s->X1);
    mbd__free(s->errX);
    mbd__free(s->errV);
    mbd__free(s);
}

static int check_options(const mbd_sim_options *o)
{
    static const char *fn = "mbd_sim_create";
    if (o->integrator != MBD_INTEGRATOR_SEMI_IMPLICIT_EULER &&
        o->integrator != MBD_INTEGRATOR_RK4 && o->integrator != MBD_INTEGRATOR_DOPRI5)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: unknown integrator %d", fn, (int)o->integrator);
    if (!(isfinite(o->dt) && o->dt > 0.0))
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: dt must be finite and positive (got %g)", fn,
                         o->dt);
    if (o->max_loads < 0)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: max_loads is negative", fn);
    if (o->integrator != MBD_INTEGRATOR_DOPRI5)
        return MBD_OK;
    if (!(isfinite(o->rtol) && isfinite(o->atol) && o->rtol >= 0.0 && o->atol >= 0.0 &&
          o->rtol + o->atol > 0.0))
        return mbd__fail(MBD_ERR_ARGUMENT,
                         "%s: rtol and atol must be finite, >= 0 and not both 0 (got %g, %g)",
                         fn, o->rtol, o->atol);
    if (!(isfinite(o->dt_min) && isfinite(o->dt_max) && o->dt_min > 0.0 &&
          o->dt_max >= o->dt_min))
        return mbd__fail(MBD_ERR_ARGUMENT,
                         "%s: need 0 < dt_min <= dt_max, both finite (got %g, %g)", fn,
                         o->dt_min, o->dt_max);
    return MBD_OK;
}

static double *vec(int n)
{
    return mbd__calloc((size_t)(n > 0 ? n : 1), sizeof(double));
}

mbd_sim *mbd_sim_create(const mbd_model *m, const mbd_sim_options *options)
{
    static const char *fn = "mbd_sim_create";
    if (!m || !options) {
        mbd__fail(MBD_ERR_NULL, "%s: NULL argument", fn);
        return NULL;
    }
    if (!m->finalized) {
        mbd__fail(MBD_ERR_MISUSE, "%s: the model is not finalised", fn);
        return NULL;
    }
    if (check_options(options))
        return NULL;
    mbd_sim *s = mbd__calloc(1, sizeof *s);
    if (!s) {
        mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
        return NULL;
    }
    s->model = m;
    s->opt = *options;
    s->nq = mbd_model_nq(m);   /* reduced coordinates with mimic joints */
    s->nv = mbd_model_nv(m);
    int nv = s->nv, ok = 1;
    for (int i = 0; i < m->nbody; i++)
        s->nfree += m->body[i].type == MBD_JOINT_FREE;
    s->free_rot = mbd__calloc((size_t)(s->nfree > 0 ? s->nfree : 1), sizeof(int));
    s->qscale_idx = mbd__calloc((size_t)(nv > 0 ? nv : 1), sizeof(int));
    s->tau = vec(nv);
    s->loads = mbd__calloc((size_t)(s->opt.max_loads > 0 ? s->opt.max_loads : 1),
                           sizeof(mbd_load));
    s->X = vec(nv);
    s->V = vec(nv);
    s->qs = vec(s->nq);
    for (int k = 0; k < MAX_STAGES; k++) {
        s->KX[k] = vec(nv);
        s->KV[k] = vec(nv);
        ok = ok && s->KX[k] && s->KV[k];
    }
    s->q1 = vec(s->nq);
    s->qd1 = vec(nv);
    s->X1 = vec(nv);
    s->errX = vec(nv);
    s->errV = vec(nv);
    s->data = mbd_data_create(m);
    if (!ok || !s->free_rot || !s->qscale_idx || !s->tau || !s->loads || !s->X || !s->V ||
        !s->qs || !s->q1 || !s->qd1 || !s->X1 || !s->errX || !s->errV || !s->data) {
        mbd_sim_free(s);
        mbd__fail(MBD_ERR_NOMEM, "%s: out of memory", fn);
        return NULL;
    }
    /* free joints' rotations and the coordinate that sizes each DOF's position error */
    int f = 0;
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        int va = mbd_body_dof_address(m, i), qa = mbd_body_q_address(m, i);
        for (int k = 0; k < mbd_body_dof_count(m, i); k++)
            s->qscale_idx[va + k] = qa + k;
        if (b->type == MBD_JOINT_FREE) {
            s->free_rot[f++] = va + 3;
            for (int k = 3; k < 6; k++)
                s->qscale_idx[va + k] = -1;   /* a rotation vector, size ~1 */
        }
    }
    s->h_next = s->opt.dt;
    if (s->opt.integrator == MBD_INTEGRATOR_DOPRI5) {
        if (s->h_next > s->opt.dt_max)
            s->h_next = s->opt.dt_max;
        if (s->h_next < s->opt.dt_min)
            s->h_next = s->opt.dt_min;
    }
    return s;
}

void mbd_sim_stats(const mbd_sim *s, long *steps, long *rejected, long *evaluations)
{
    if (steps)
        *steps = s ? s->steps : 0;
    if (rejected)
        *rejected = s ? s->rejected : 0;
    if (evaluations)
        *evaluations = s ? s->evals : 0;
}

/* Joint accelerations at (t, q, qd) under the control's forces. Returns MBD_OK,
 * MBD_SIM_STOPPED when the control asks to stop, or an error. */
static int evaluate(mbd_sim *s, double t, const double *q, const double *qd, double *qdd)
{
    int nloads = 0;
    memset(s->tau, 0, (size_t)s->nv * sizeof(double));
    if (s->opt.control) {
        if (s->opt.control(s->opt.user, t, q, qd, s->tau, s->loads, &nloads))
            return mbd__fail(MBD_SIM_STOPPED, "mbd_sim_step: stopped by the control callback "
                                              "at t = %.17g", t);
        if (nloads < 0 || nloads > s->opt.max_loads)
            return mbd__fail(MBD_ERR_ARGUMENT,
                             "mbd_sim_step: the control callback returned %d loads "
                             "(capacity %d)", nloads, s->opt.max_loads);
    }
    s->evals++;
    int rc = mbd_forward_dynamics(s->model, s->data, q, qd, s->tau, s->loads, nloads, qdd);
    return rc < 0 ? rc : MBD_OK;
}

/* x' for the free joints' rotation vectors: overwrites KX[fr..fr+3) = Jr(X)^-1 w. */
static void dexp_inverse(const mbd_sim *s, const double *X, double *KX)
{
    for (int f = 0; f < s->nfree; f++) {
        int a = s->free_rot[f];
        const double *x = X + a;
        double w[3] = { KX[a], KX[a + 1], KX[a + 2] }, xw[3], xxw[3];
        double th2 = mbd__dot3(x, x), th = sqrt(th2), c2;
        /* Jr^-1 = I + [x]/2 + (1/th^2 - (1 + cos th) / (2 th sin th)) [x]^2 */
        if (th < 1e-3)
            c2 = 1.0 / 12.0 + th2 * (1.0 / 720.0 + th2 / 30240.0);
        else
            c2 = 1.0 / th2 - (1.0 + cos(th)) / (2.0 * th * sin(th));
        mbd__cross3(xw, x, w);
        mbd__cross3(xxw, x, xw);
        for (int k = 0; k < 3; k++)
            KX[a + k] = w[k] + 0.5 * xw[k] + c2 * xxw[k];
    }
}

/* Butcher tableaux (lower triangle of a by rows, then b, c) */
static const double rk4_a[MAX_STAGES][MAX_STAGES] = {
    {0}, {0.5}, {0.0, 0.5}, {0.0, 0.0, 1.0},
};
static const double rk4_b[MAX_STAGES] = { 1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0 };
static const double rk4_c[MAX_STAGES] = { 0.0, 0.5, 0.5, 1.0 };

/* Dormand and Prince (1980), RK5(4)7M; the last row of a is b (first same as last) */
static const double dp_a[MAX_STAGES][MAX_STAGES] = {
    {0},
    {1.0 / 5.0},
    {3.0 / 40.0, 9.0 / 40.0},
    {44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0},
    {19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0},
    {9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0},
    {35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0},
};
static const double dp_c[MAX_STAGES] = { 0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0 };
/* b - bhat: the 5th-order weights minus the embedded 4th-order ones */
static const double dp_e[MAX_STAGES] = {
    71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0,
    -1.0 / 40.0,
};

static int finite_vec(const double *x, int n)
{
    return mbd__find_nonfinite(x, n) < 0;
}

/* Stage i of an explicit Runge-Kutta step of length h from (t, q0, qd0): X, V from the
 * earlier stages, then KX[i], KV[i]. */
static int rk_stage(mbd_sim *s, const double a[MAX_STAGES][MAX_STAGES], const double *c,
                    int i, double t, double h, const double *q0, const double *qd0)
{
    int nv = s->nv;
    for (int k = 0; k < nv; k++) {
        double x = 0.0, v = 0.0;
        for (int j = 0; j < i; j++) {
            x += a[i][j] * s->KX[j][k];
            v += a[i][j] * s->KV[j][k];
        }
        s->X[k] = h * x;
        s->V[k] = qd0[k] + h * v;
    }
    if (!finite_vec(s->X, nv) || !finite_vec(s->V, nv))
        return mbd__fail(MBD_ERR_NONFINITE, "mbd_sim_step: non-finite stage state at t = %.17g",
                         t + c[i] * h);
    int rc = i == 0 ? MBD_OK : mbd_integrate_configuration(s->model, q0, s->X, 1.0, s->qs);
    if (rc)
        return rc;
    rc = evaluate(s, t + c[i] * h, i == 0 ? q0 : s->qs, s->V, s->KV[i]);
    if (rc)
        return rc;
    memcpy(s->KX[i], s->V, (size_t)nv * sizeof(double));
    dexp_inverse(s, s->X, s->KX[i]);
    return MBD_OK;
}

/* The end of a step: q1 = q0 (+) h sum b KX, qd1 = qd0 + h sum b KV. */
static int rk_combine(mbd_sim *s, const double *b, int stages, double h, const double *q0,
                      const double *qd0)
{
    int nv = s->nv;
    for (int k = 0; k < nv; k++) {
        double x = 0.0, v = 0.0;
        for (int j = 0; j < stages; j++) {
            x += b[j] * s->KX[j][k];
            v += b[j] * s->KV[j][k];
        }
        s->X1[k] = h * x;
        s->qd1[k] = qd0[k] + h * v;
    }
    if (!finite_vec(s->X1, nv) || !finite_vec(s->qd1, nv))
        return MBD_ERR_NONFINITE;
    int rc = mbd_integrate_configuration(s->model, q0, s->X1, 1.0, s->q1);
    if (!rc && !finite_vec(s->q1, s->nq))
        rc = MBD_ERR_NONFINITE;
    return rc;
}

static int step_euler(mbd_sim *s, double t, double h, const double *q, const double *qd)
{
    int rc = evaluate(s, t, q, qd, s->KV[0]);
    if (rc)
        return rc;
    for (int k = 0; k < s->nv; k++)
        s->qd1[k] = qd[k] + h * s->KV[0][k];
    if (!finite_vec(s->qd1, s->nv))
        return MBD_ERR_NONFINITE;
    rc = mbd_integrate_configuration(s->model, q, s->qd1, h, s->q1);
    if (!rc && !finite_vec(s->q1, s->nq))
        rc = MBD_ERR_NONFINITE;
    return rc;
}

static int step_rk4(mbd_sim *s, double t, double h, const double *q, const double *qd)
{
    for (int i = 0; i < 4; i++) {
        int rc = rk_stage(s, rk4_a, rk4_c, i, t, h, q, qd);
        if (rc)
            return rc;
    }
    return rk_combine(s, rk4_b, 4, h, q, qd);
}

/* Weighted RMS norm of the DOPRI5 error estimate (Hairer, Norsett, Wanner II.4). */
static double error_norm(const mbd_sim *s, double h, const double *q0, const double *qd0)
{
    int nv = s->nv;
    double sum = 0.0;
    for (int k = 0; k < nv; k++) {
        double ex = 0.0, ev = 0.0;
        for (int j = 0; j < MAX_STAGES; j++) {
            ex += dp_e[j] * s->KX[j][k];
            ev += dp_e[j] * s->KV[j][k];
        }
        ex *= h;
        ev *= h;
        int qi = s->qscale_idx[k];
        double mx = qi < 0 ? 1.0 : fmax(fabs(q0[qi]), fabs(s->q1[qi]));
        double mv = fmax(fabs(qd0[k]), fabs(s->qd1[k]));
        double sx = s->opt.atol + s->opt.rtol * mx, sv = s->opt.atol + s->opt.rtol * mv;
        sum += (ex / sx) * (ex / sx) + (ev / sv) * (ev / sv);
    }
    return nv > 0 ? sqrt(sum / (2.0 * nv)) : 0.0;
}

/* One accepted DOPRI5 step of at most h_max; *h_out is its length. k1 is evaluated once
 * and kept through rejections. */
static int step_dopri5(mbd_sim *s, double t, double h_max, const double *q, const double *qd,
                       double *h_out)
{
    const mbd_sim_options *o = &s->opt;
    /* within a hair of h_max: take h_max, so that a run lands on its end time */
    double h = s->h_next * (1.0 + LAND_SLACK) >= h_max ? h_max : s->h_next;
    int clipped = h < s->h_next, first = 1;
    int rc = rk_stage(s, dp_a, dp_c, 0, t, h, q, qd);
    if (rc)
        return rc;
    for (;;) {
        double err = INFINITY;
        for (int i = 1; i < MAX_STAGES && !rc; i++) {
            /* the 7th stage is at the 5th-order solution (its a row is b) */
            if (i == MAX_STAGES - 1)
                rc = rk_combine(s, dp_a[MAX_STAGES - 1], MAX_STAGES - 1, h, q, qd);
            if (!rc)
                rc = rk_stage(s, dp_a, dp_c, i, t, h, q, qd);
        }
        if (rc == MBD_SIM_STOPPED || (rc < 0 && rc != MBD_ERR_NONFINITE))
            return rc;
        if (!rc)
            err = error_norm(s, h, q, qd);
        rc = MBD_OK;
        if (err <= 1.0) {
            double fac = err > 0.0 ? 0.9 * pow(err, -0.2) : 5.0;
            fac = fac < 0.2 ? 0.2 : fac > 5.0 ? 5.0 : fac;
            if (!first && fac > 1.0)
                fac = 1.0;   /* no growth right after a rejection */
            double next = h * fac;
            if (clipped && first && next < s->h_next)
                next = s->h_next;   /* a step shortened to land on a time says nothing */
            s->h_next = next > o->dt_max ? o->dt_max : next < o->dt_min ? o->dt_min : next;
            *h_out = h;
            return MBD_OK;
        }
        s->rejected++;
        first = 0;
        double fac = isfinite(err) ? 0.9 * pow(err, -0.2) : 0.2;
        h *= fac < 0.2 ? 0.2 : fac > 0.9 ? 0.9 : fac;
        if (h < o->dt_min)
            return mbd__fail(MBD_ERR_SINGULAR,
                             "mbd_sim_step: DOPRI5 needs a step below dt_min = %g at t = %.17g "
                             "(error %g of the tolerance)", o->dt_min, t, err);
    }
}

/* One step of at most h_max (fixed-step methods: exactly h_max); commits the new state on
 * success and calls log. A step of the whole h_max ends at t_land when that is finite. */
static int step(mbd_sim *s, double *t, double *q, double *qd, double h_max, double t_land,
                double *dt_used)
{
    static const char *fn = "mbd_sim_step";
    if (!s || !t || !q || !qd)
        return mbd__fail(MBD_ERR_NULL, "%s: NULL argument", fn);
    if (!isfinite(*t))
        return mbd__fail(MBD_ERR_NONFINITE, "%s: t is not finite", fn);
    /* a model with mimic joints integrates its reduced coordinates (no quaternions) */
    int rc = s->model->mimic ? mbd__check_vector(q, s->nq, 1, "q", fn)
                             : mbd__check_state(s->model, q, qd, NULL, fn);
    if (!rc && s->model->mimic)
        rc = mbd__check_vector(qd, s->nv, 1, "qd", fn);
    if (!rc)
        rc = mbd__check_quaternions(s->model, q, fn);
    if (rc)
        return rc;
    double h = h_max;
    switch (s->opt.integrator) {
    case MBD_INTEGRATOR_SEMI_IMPLICIT_EULER:
        rc = step_euler(s, *t, h, q, qd);
        break;
    case MBD_INTEGRATOR_RK4:
        rc = step_rk4(s, *t, h, q, qd);
        break;
    case MBD_INTEGRATOR_DOPRI5:
        rc = step_dopri5(s, *t, h_max, q, qd, &h);
        break;
    }
    if (rc == MBD_ERR_NONFINITE)
        return mbd__fail(rc, "%s: the state became non-finite in the step from t = %.17g", fn,
                         *t);
    if (rc)
        return rc;
    memcpy(q, s->q1, (size_t)s->nq * sizeof(double));
    memcpy(qd, s->qd1, (size_t)s->nv * sizeof(double));
    *t = h == h_max && isfinite(t_land) ? t_land : *t + h;
    s->steps++;
    if (dt_used)
        *dt_used = h;
    if (s->opt.log && s->opt.log(s->opt.user, *t, q, qd))
        return mbd__fail(MBD_SIM_STOPPED, "%s: stopped by the log callback at t = %.17g", fn, *t);
    return MBD_OK;
}

int mbd_sim_step(mbd_sim *s, double *t, double *q, double *qd, double *dt_used)
{
    double h = !s ? 0.0 : s->opt.integrator == MBD_INTEGRATOR_DOPRI5 ? INFINITY : s->opt.dt;
    return step(s, t, q, qd, h, INFINITY, dt_used);
}

int mbd_sim_run(mbd_sim *s, double *t, double t_end, double *q, double *qd)
{
    static const char *fn = "mbd_sim_run";
    if (!s || !t || !q || !qd)
        return mbd__fail(MBD_ERR_NULL, "%s: NULL argument", fn);
    if (!isfinite(*t) || !isfinite(t_end))
        return mbd__fail(MBD_ERR_NONFINITE, "%s: t or t_end is not finite", fn);
    if (t_end < *t)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: t_end %.17g is before t %.17g", fn, t_end, *t);
    int adaptive = s->opt.integrator == MBD_INTEGRATOR_DOPRI5;
    while (*t < t_end) {
        double rest = t_end - *t;
        double nominal = adaptive ? s->h_next : s->opt.dt;
        int last = rest <= nominal * (1.0 + LAND_SLACK);
        double h = last ? rest : adaptive ? INFINITY : s->opt.dt;
        int rc = step(s, t, q, qd, h, last ? t_end : INFINITY, NULL);
        if (rc)
            return rc;
    }
    return MBD_OK;
}
