/* test_constraints.c - constrained dynamics (issue 6): the paper's inverse dynamics as
 * eqs 33-34 and 16, the free platform with prescribed beam and arm, two legs closing a loop
 * through the beam, a four-bar against its closed form, a 1000-body tree with 100 loops
 * (sparse against dense), and the machinery: W and w_bar against finite differences, hybrid
 * dynamics against RNEA, rank deficiency, Baumgarte, no allocation per solve. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd.h"
#include "internal_access.h"   /* only to read CHOLMOD's malloc count */
#include "hdrive/hdrive.h"
#include "hdrive/hdrive_demo.h"
#include "models/models.h"
#include "testutil.h"

static const mbd_solver both[2] = { MBD_SOLVER_DENSE, MBD_SOLVER_SPARSE };

/* ---- time functions ---- */

typedef struct profile_axis {
    const hdrive_profile *prof;
    int index;          /* HDRIVE_YLM or HDRIVE_PHIRM */
} profile_axis;

static void profile_fn(double t, void *ctx, double u[3])
{
    const profile_axis *a = ctx;
    double q[HDRIVE_NQ], qd[HDRIVE_NQ], qdd[HDRIVE_NQ];
    hdrive_profile_eval(a->prof, t, q, qd, qdd);
    u[0] = q[a->index];
    u[1] = qd[a->index];
    u[2] = qdd[a->index];
}

/* u = c0 + c1 t + c2 t^2 */
typedef struct poly2 { double c[3]; } poly2;
static void poly_fn(double t, void *ctx, double u[3])
{
    const poly2 *p = ctx;
    u[0] = p->c[0] + p->c[1] * t + p->c[2] * t * t;
    u[1] = p->c[1] + 2.0 * p->c[2] * t;
    u[2] = 2.0 * p->c[2];
}

/* ---- 1. eqs 33-34 solved by eq 16 == RNEA ----------------------------------------------- */

/* a user row exactly as eq 34: W column e_i, w~ = -u_i'(t), w_bar = -u_i''(t) */
typedef struct eq34_row { const hdrive_profile *prof; int i; } eq34_row;
static int eq34_fn(const mbd_model *model, double t, const double *q, const double *qd,
                   void *ctx, double *w, double *w_tilde, double *w_bar, double *c)
{
    const eq34_row *r = ctx;
    double uq[HDRIVE_NQ], ud[HDRIVE_NQ], udd[HDRIVE_NQ];
    (void)qd;
    hdrive_profile_eval(r->prof, t, uq, ud, udd);
    for (int k = 0; k < mbd_model_nv(model); k++)
        w[k] = k == r->i ? 1.0 : 0.0;
    *w_tilde = -ud[r->i];
    *w_bar = -udd[r->i];
    *c = q[r->i] - uq[r->i];
    return 0;
}

static void test_paper_inverse_dynamics(void **state)
{
    (void)state;
    hdrive_params p;
    hdrive_default_params(&p);
    mbd_model *model;
    assert_true(hdrive_build_model(&p, &model) >= 0);
    mbd_data *data = mbd_data_create(model);
    hdrive_profile prof;
    hdrive_profile_default(&prof);
    prof.platform_motion = 1;   /* the general case: the platform follows a trajectory too */
    eq34_row rows[HDRIVE_NQ];
    for (int variant = 0; variant < 2; variant++)
        for (int s = 0; s < 2; s++) {
            mbd_constraints *cs = mbd_constraints_create(model);
            assert_non_null(cs);
            TU_OK(mbd_constraints_set_solver(cs, both[s]));
            for (int i = 0; i < HDRIVE_NQ; i++) {
                rows[i].prof = &prof;
                rows[i].i = i;
                int row = -1;
                if (variant == 0) {
                    TU_OK(mbd_constraints_add_row_function(cs, eq34_fn, &rows[i], &row));
                } else {
                    static profile_axis ax[HDRIVE_NQ];
                    ax[i].prof = &prof;
                    ax[i].index = i;
                    TU_OK(mbd_constraints_add_prescribed(cs, i, profile_fn, &ax[i], &row));
                }
                assert_int_equal(row, i);
            }
            assert_int_equal(mbd_constraints_row_count(cs), HDRIVE_NQ);
            for (int k = 0; k < 9; k++) {
                double t = 0.1 + 0.45 * k;
                double q[8], qd[8], qdd_ref[8], qdd[8], lam[8], tau_rnea[8];
                double tau[8] = { 0.3, -0.2, 1.0, 0.01, -0.02, 0.03, 0.5, -0.05 };
                hdrive_profile_eval(&prof, t, q, qd, qdd_ref);
                assert_int_equal(mbd_constraints_solve(cs, data, t, q, qd, tau, NULL, 0, qdd,
                                                       lam), MBD_OK);
                TU_ASSERT_CLOSE("eq 16: qdd = u''", qdd, qdd_ref, 8, 1e-12, 1.0);
                TU_OK(mbd_inverse_dynamics(model, data, q, qd, qdd_ref, NULL, 0, tau_rnea));
                for (int i = 0; i < 8; i++)
                    tau_rnea[i] -= tau[i];     /* lambda = M qdd + H - S tau */
                TU_ASSERT_CLOSE("eq 16 lambda vs RNEA", lam, tau_rnea, 8, 1e-10, 1.0);
                /* the paper's own case: tau = 0, lambda = hdrive_closed_form_lambda */
                double lam0[8], lcf[8];
                assert_int_equal(mbd_constraints_solve(cs, data, t, q, qd, NULL, NULL, 0, qdd,
                                                       lam0), MBD_OK);
                hdrive_closed_form_lambda(&p, q, qd, qdd_ref, lcf);
                TU_ASSERT_CLOSE("eq 16 lambda vs closed form", lam0, lcf, 8, 1e-9, 1.0);
            }
            mbd_constraints_free(cs);
        }
    mbd_data_free(data);
    mbd_model_free(model);
}

/* ---- 2. free platform, beam and arm prescribed ------------------------------------------ */

typedef struct sim2 {
    const mbd_model *model;
    mbd_data *data;
    mbd_constraints *cs;
} sim2;

/* y = [q; qd] (nq = nv = 8 for the Tait-Bryan platform) */
static void rhs2(sim2 *s, double t, const double *y, double *dy)
{
    double lam[2];
    assert_int_equal(mbd_constraints_solve(s->cs, s->data, t, y, y + 8, NULL, NULL, 0,
                                           dy + 8, lam), MBD_OK);
    memcpy(dy, y + 8, 8 * sizeof *dy);
}

static void test_free_platform(void **state)
{
    (void)state;
    hdrive_params p;
    hdrive_default_params(&p);
    p.gravity = 0.0;
    mbd_model *model;
    assert_true(hdrive_build_model(&p, &model) >= 0);
    mbd_data *data = mbd_data_create(model);
    hdrive_profile prof;
    hdrive_profile_default(&prof);
    profile_axis beam = { &prof, HDRIVE_YLM }, arm = { &prof, HDRIVE_PHIRM };
    for (int s = 0; s < 2; s++) {
        mbd_constraints *cs = mbd_constraints_create(model);
        TU_OK(mbd_constraints_set_solver(cs, both[s]));
        TU_OK(mbd_constraints_add_prescribed(cs, HDRIVE_YLM, profile_fn, &beam, NULL));
        TU_OK(mbd_constraints_add_prescribed(cs, HDRIVE_PHIRM, profile_fn, &arm, NULL));
        /* instantaneous: a platform in a general state, beam and arm on their profiles */
        unsigned seed = 11;
        for (int k = 0; k < 6; k++) {
            double t = 0.3 + 0.4 * k, q[8], qd[8], qdd[8], lam[2], u[8], ud[8], udd[8];
            hdrive_profile_eval(&prof, t, u, ud, udd);
            models_random_state(model, &seed, q, qd, NULL);
            for (int i = 0; i < 6; i++) {
                q[i] *= 0.1;
                qd[i] *= 0.1;
            }
            q[6] = u[6]; q[7] = u[7]; qd[6] = ud[6]; qd[7] = ud[7];
            assert_int_equal(mbd_constraints_solve(cs, data, t, q, qd, NULL, NULL, 0, qdd, lam),
                             MBD_OK);
            assert_true(fabs(qdd[6] - udd[6]) <= 1e-12 * (1 + fabs(udd[6])));
            assert_true(fabs(qdd[7] - udd[7]) <= 1e-12 * (1 + fabs(udd[7])));
            /* eq 14 holds: M qdd + h = W lambda, zero on the platform's coordinates */
            double tid[8];
            TU_OK(mbd_inverse_dynamics(model, data, q, qd, qdd, NULL, 0, tid));
            double want[8] = { 0, 0, 0, 0, 0, 0, lam[0], lam[1] };
            TU_ASSERT_CLOSE("free platform: eq 14", tid, want, 8, 1e-10, 1.0);
            /* d/dt momentum = 0 without gravity, by finite differences along the solved
             * accelerations (independent of the solver's algebra) */
            double mom[6][7];
            const double h = 1e-4;
            double dmom[6], hm[6];
            for (int j = 0; j < 6; j++) {
                double st = (j < 3 ? -(3 - j) : j - 2) * h;
                double qt[8], qdt[8];
                tu_trajectory(8, q, qd, qdd, st, qt, qdt);
                TU_OK(mbd_momentum(model, data, qt, qdt, NULL, mom[j]));
            }
            TU_OK(mbd_momentum(model, data, q, qd, NULL, hm));
            double scale = tu_max_abs(hm, 6);
            for (int c = 0; c < 6; c++)    /* 6th-order central difference, steps -3h..3h */
                dmom[c] = (45.0 * (mom[3][c] - mom[2][c]) - 9.0 * (mom[4][c] - mom[1][c])
                           + (mom[5][c] - mom[0][c])) / (60.0 * h);
            double ref = 0.0;
            for (int c = 0; c < 8; c++)
                ref = fmax(ref, fabs(qdd[c]));
            assert_true(tu_max_abs(dmom, 6) <= 1e-8 * (scale + ref * p.m2));
            (void)scale;
        }
        /* recoil: from rest, the beam's profile acceleration pushes the platform back; the
         * centre of mass and the momentum stay put. RK4, 1 ms steps over 0.3 s of the move */
        sim2 sm = { model, data, cs };
        double y[16] = { 0 }, k1[16], k2[16], k3[16], k4[16], yt[16];
        double t = 0.2, dt = 1e-3;
        double u[8], ud[8];
        hdrive_profile_eval(&prof, t, u, ud, NULL);
        y[6] = u[6]; y[7] = u[7]; y[14] = ud[6]; y[15] = ud[7];
        double com0[3], comt[3], m0[6], mt[6];
        TU_OK(mbd_center_of_mass(model, data, y, com0, NULL));
        TU_OK(mbd_momentum(model, data, y, y + 8, NULL, m0));
        double vmax = 0.0, recoil = 0.0;
        for (int n = 0; n < 300; n++) {
            rhs2(&sm, t, y, k1);
            for (int i = 0; i < 16; i++) yt[i] = y[i] + 0.5 * dt * k1[i];
            rhs2(&sm, t + 0.5 * dt, yt, k2);
            for (int i = 0; i < 16; i++) yt[i] = y[i] + 0.5 * dt * k2[i];
            rhs2(&sm, t + 0.5 * dt, yt, k3);
            for (int i = 0; i < 16; i++) yt[i] = y[i] + dt * k3[i];
            rhs2(&sm, t + dt, yt, k4);
            for (int i = 0; i < 16; i++)
                y[i] += dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
            t += dt;
            vmax = fmax(vmax, fabs(y[14]));
            recoil = fmax(recoil, fabs(k1[9]));
        }
        TU_OK(mbd_center_of_mass(model, data, y, comt, NULL));
        TU_OK(mbd_momentum(model, data, y, y + 8, NULL, mt));
        /* RK4 is not exact: its error here is O(dt^4), far below the tolerances */
        assert_true(tu_max_abs(mt, 6) <= 1e-9 * p.m2 * vmax);
        for (int c = 0; c < 3; c++)
            assert_true(fabs(comt[c] - com0[c]) <= 1e-10);
        assert_true(recoil > 1e-3);          /* the platform does move */
        /* the platform recoils against the beam: y_p moves opposite to y_LM */
        assert_true(y[1] * (y[6] - u[6]) < 0);
        mbd_constraints_free(cs);
    }
    mbd_data_free(data);
    mbd_model_free(model);
}

/* ---- 3. two legs and the beam: a loop ------------------------------------------------- */

static void add_body(mbd_model *m, const char *name, int parent, mbd_joint_type type,
                     double ax, double ay, double az, const double pos[3], double mass,
                     const double com[3], const double J[9], int *id)
{
    mbd_body_def d = mbd_body_default();
    d.name = name;
    d.parent = parent;
    d.joint = type;
    d.axis[0] = ax; d.axis[1] = ay; d.axis[2] = az;
    memcpy(d.pos, pos, sizeof d.pos);
    d.mass = mass;
    memcpy(d.com, com, sizeof d.com);
    memcpy(d.inertia, J, sizeof d.inertia);
    assert_true(mbd_model_add_body(m, &d, id) >= 0);
}

/* inertia about a new point of a body of mass mb, com c (relative to that point), Jc about com */
static void shift_inertia(double out[9], double mb, const double c[3], const double Jc[9])
{
    double cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[3 * i + j] = Jc[3 * i + j] + mb * ((i == j ? cc : 0.0) - c[i] * c[j]);
}

static void test_two_legs(void **state)
{
    (void)state;
    hdrive_params p;
    hdrive_default_params(&p);
    p.r32[0] = 0.06;          /* the arm off-centre along the beam */
    const double d = p.lin_leg_offset, ml = 0.15;
    const double Jl[9] = { 2e-5, 0, 0, 0, 3e-5, 0, 0, 0, 4e-5 };   /* leg sliders, com at origin */
    const double zero3[3] = { 0, 0, 0 };
    const double g[3] = { 0, 0, -p.gravity };
    /* two-leg model: platform, leg 1 (prismatic at +d), beam pinned to leg 1 (yaw), arm,
     * leg 2 (prismatic at -d) */
    mbd_model *m2 = mbd_model_create();
    mbd_model_set_gravity(m2, g);
    int plat, leg1, beam, arm, leg2;
    add_body(m2, "platform", MBD_WORLD, MBD_JOINT_FLOATING, 0, 0, 1, zero3, p.m1, p.r1lcl, p.J1,
             &plat);
    double pl1[3] = { p.r21[0] + d, p.r21[1], p.r21[2] };
    double pl2[3] = { p.r21[0] - d, p.r21[1], p.r21[2] };
    add_body(m2, "leg1", plat, MBD_JOINT_PRISMATIC, 0, 1, 0, pl1, ml, zero3, Jl, &leg1);
    double cbeam[3] = { p.r2lcl[0] - d, p.r2lcl[1], p.r2lcl[2] };
    add_body(m2, "beam", leg1, MBD_JOINT_REVOLUTE, 0, 0, 1, zero3, p.m2, cbeam, p.J2, &beam);
    double parm[3] = { p.r32[0] - d, p.r32[1], p.r32[2] };
    add_body(m2, "arm", beam, MBD_JOINT_REVOLUTE, 0, 0, 1, parm, p.m3, p.r3lcl, p.J3, &arm);
    add_body(m2, "leg2", plat, MBD_JOINT_PRISMATIC, 0, 1, 0, pl2, ml, zero3, Jl, &leg2);
    assert_true(mbd_model_finalize(m2) >= 0);
    assert_int_equal(mbd_model_nv(m2), 10);
    /* single-force model: beam and both sliders as one body on the prismatic joint */
    double mc = p.m2 + 2 * ml, cc[3], Jc[9] = { 0 };
    for (int k = 0; k < 3; k++)
        cc[k] = (p.m2 * p.r2lcl[k] + ml * (k == 0 ? d : 0.0) + ml * (k == 0 ? -d : 0.0)) / mc;
    {
        double a[3], Js[9];
        for (int k = 0; k < 3; k++) a[k] = p.r2lcl[k] - cc[k];
        shift_inertia(Js, p.m2, a, p.J2);
        for (int k = 0; k < 9; k++) Jc[k] += Js[k];
        for (int s = -1; s <= 1; s += 2) {
            for (int k = 0; k < 3; k++) a[k] = (k == 0 ? s * d : 0.0) - cc[k];
            shift_inertia(Js, ml, a, Jl);
            for (int k = 0; k < 9; k++) Jc[k] += Js[k];
        }
    }
    mbd_model *m1 = mbd_model_create();
    mbd_model_set_gravity(m1, g);
    int pp, bb;
    add_body(m1, "platform", MBD_WORLD, MBD_JOINT_FLOATING, 0, 0, 1, zero3, p.m1, p.r1lcl, p.J1,
             &pp);
    add_body(m1, "beam", pp, MBD_JOINT_PRISMATIC, 0, 1, 0, p.r21, mc, cc, Jc, &bb);
    add_body(m1, "arm", bb, MBD_JOINT_REVOLUTE, 0, 0, 1, p.r32, p.m3, p.r3lcl, p.J3, NULL);
    assert_true(mbd_model_finalize(m1) >= 0);
    mbd_data *d1 = mbd_data_create(m1), *d2 = mbd_data_create(m2);

    hdrive_profile prof;
    hdrive_profile_default(&prof);
    profile_axis ybeam = { &prof, HDRIVE_YLM }, parm_ax = { &prof, HDRIVE_PHIRM };
    for (int s = 0; s < 2; s++) {
        mbd_constraints *c2 = mbd_constraints_create(m2), *c1 = mbd_constraints_create(m1);
        TU_OK(mbd_constraints_set_solver(c2, both[s]));
        TU_OK(mbd_constraints_set_solver(c1, both[s]));
        for (int i = 0; i < 6; i++) {
            TU_OK(mbd_constraints_add_prescribed(c2, i, NULL, NULL, NULL));
            TU_OK(mbd_constraints_add_prescribed(c1, i, NULL, NULL, NULL));
        }
        int r_l1, r_l2, r_arm, r_loop;
        TU_OK(mbd_constraints_add_prescribed(c2, 6, profile_fn, &ybeam, &r_l1));
        TU_OK(mbd_constraints_add_prescribed(c2, 8, profile_fn, &parm_ax, &r_arm));
        TU_OK(mbd_constraints_add_prescribed(c2, 9, profile_fn, &ybeam, &r_l2));
        mbd_loop_def lp = mbd_loop_default();
        lp.body_a = leg2;              /* leg 2's origin stays on the beam's point at -d */
        lp.body_b = beam;
        lp.pos_b[0] = -2 * d;
        lp.rows = MBD_LOOP_TY;
        TU_OK(mbd_constraints_add_loop(c2, &lp, &r_loop));
        assert_int_equal(mbd_constraints_row_count(c2), 10);
        TU_OK(mbd_constraints_add_prescribed(c1, 6, profile_fn, &ybeam, NULL));
        TU_OK(mbd_constraints_add_prescribed(c1, 7, profile_fn, &parm_ax, NULL));
        double maxdiff = 0.0;
        for (int k = 0; k < 12; k++) {
            double t = 0.05 + 0.35 * k, u[8], ud[8], udd[8];
            hdrive_profile_eval(&prof, t, u, ud, udd);
            double q2[10] = { 0 }, qd2[10] = { 0 }, qdd2[10], l2[10];
            q2[6] = q2[9] = u[6]; qd2[6] = qd2[9] = ud[6];
            q2[8] = u[7]; qd2[8] = ud[7];
            double q1[8] = { 0 }, qd1[8] = { 0 }, qdd1[8], l1[8];
            q1[6] = u[6]; qd1[6] = ud[6]; q1[7] = u[7]; qd1[7] = ud[7];
            assert_int_equal(mbd_constraints_solve(c2, d2, t, q2, qd2, NULL, NULL, 0, qdd2, l2),
                             MBD_OK);
            assert_int_equal(mbd_constraints_solve(c1, d1, t, q1, qd1, NULL, NULL, 0, qdd1, l1),
                             MBD_OK);
            double F1 = l2[r_l1], F2 = l2[r_l2], F = l1[6];
            double fs = fabs(F) + mc * 9.81 * 1e-3 + 1e-3;
            /* the sum of the legs is the single force */
            assert_true(fabs(F1 + F2 - F) <= 1e-10 * fs);
            /* the beam does not turn on its pin */
            assert_true(fabs(qdd2[7]) <= 1e-9);
            /* the split is the single model's guide torque shared by the legs */
            double w[6], legs[2];
            double tid[8];
            TU_OK(mbd_inverse_dynamics(m1, d1, q1, qd1, qdd1, NULL, 0, tid));
            TU_OK(mbd_joint_wrench(m1, d1, bb, MBD_AXES_BODY, NULL, w));
            hdrive_leg_forces(F, w[2], d, legs);
            assert_true(fabs(F1 - legs[0]) <= 1e-10 * fs);
            assert_true(fabs(F2 - legs[1]) <= 1e-10 * fs);
            /* leg 2 by Newton: F2 + (force from the beam) = ml y'' */
            assert_true(fabs(F2 + l2[r_loop] - ml * udd[6]) <= 1e-10 * fs);
            maxdiff = fmax(maxdiff, fabs(F1 - F2));
        }
        assert_true(maxdiff > 0.05);    /* off-centre arm: the legs carry different forces */
        mbd_constraints_free(c1);
        mbd_constraints_free(c2);
    }
    mbd_data_free(d1);
    mbd_data_free(d2);
    mbd_model_free(m1);
    mbd_model_free(m2);
}

/* ---- 4. four-bar linkage against its closed form ---------------------------------------- */

typedef struct fourbar {
    double a, b, c, g;          /* crank, coupler, rocker, ground (O_B at (g, 0)) */
    double m2, m3, m4, dI;      /* rod masses; extra inertia about the rods' own axes */
    double grav;                /* gravity along -y */
} fourbar;

static double cr2(const double r[2], const double f[2]) { return r[0] * f[1] - r[1] * f[0]; }

/* Solves [c0 c1] x = rhs for 2-vectors c0, c1. */
static void solve2(const double c0[2], const double c1[2], const double rhs[2], double x[2])
{
    double det = c0[0] * c1[1] - c1[0] * c0[1];
    x[0] = (rhs[0] * c1[1] - c1[0] * rhs[1]) / det;
    x[1] = (c0[0] * rhs[1] - rhs[0] * c0[1]) / det;
}

/* Angles, rates and accelerations of coupler and rocker, the rocker pin force F_D (on the
 * rocker, from the coupler, world axes) and the crank torque, for crank angle th2, rate w2,
 * acceleration a2. Derived by hand: loop closure a e2 + b e3 = g ex + c e4 and Newton-Euler
 * on each rod (uniform, centre of mass at mid-length). */
static void fourbar_closed_form(const fourbar *f, double th2, double w2, double a2,
                                double th[3], double w[3], double al[3], double FD[2],
                                double *torque)
{
    double C[2] = { f->a * cos(th2), f->a * sin(th2) }, OB[2] = { f->g, 0.0 };
    double v[2] = { OB[0] - C[0], OB[1] - C[1] };
    double s = hypot(v[0], v[1]);
    double l = (f->b * f->b - f->c * f->c + s * s) / (2 * s), h = sqrt(f->b * f->b - l * l);
    double D[2] = { C[0] + (l * v[0] - h * v[1]) / s, C[1] + (l * v[1] + h * v[0]) / s };
    double th3 = atan2(D[1] - C[1], D[0] - C[0]), th4 = atan2(D[1] - OB[1], D[0] - OB[0]);
    double e2[2] = { cos(th2), sin(th2) }, p2[2] = { -sin(th2), cos(th2) };
    double e3[2] = { cos(th3), sin(th3) }, p3[2] = { -sin(th3), cos(th3) };
    double e4[2] = { cos(th4), sin(th4) }, p4[2] = { -sin(th4), cos(th4) };
    double c0[2] = { f->b * p3[0], f->b * p3[1] }, c1[2] = { -f->c * p4[0], -f->c * p4[1] };
    double rhs[2] = { -f->a * w2 * p2[0], -f->a * w2 * p2[1] }, x[2];
    solve2(c0, c1, rhs, x);
    double w3 = x[0], w4 = x[1];
    for (int k = 0; k < 2; k++)
        rhs[k] = -f->a * a2 * p2[k] + f->a * w2 * w2 * e2[k] + f->b * w3 * w3 * e3[k]
               - f->c * w4 * w4 * e4[k];
    solve2(c0, c1, rhs, x);
    double a3 = x[0], a4 = x[1];
    th[0] = th2; th[1] = th3; th[2] = th4;
    w[0] = w2; w[1] = w3; w[2] = w4;
    al[0] = a2; al[1] = a3; al[2] = a4;
    /* forces */
    double gv[2] = { 0.0, -f->grav };
    double I2 = f->m2 * f->a * f->a / 12 + f->dI, I3 = f->m3 * f->b * f->b / 12 + f->dI,
           I4 = f->m4 * f->c * f->c / 12 + f->dI;
    double aC[2], aG3[2], G2[2], G3[2], G4r[2];
    for (int k = 0; k < 2; k++) {
        aC[k] = f->a * (a2 * p2[k] - w2 * w2 * e2[k]);
        aG3[k] = aC[k] + 0.5 * f->b * (a3 * p3[k] - w3 * w3 * e3[k]);
        G2[k] = 0.5 * f->a * e2[k];
        G3[k] = C[k] + 0.5 * f->b * e3[k];
        G4r[k] = 0.5 * f->c * e4[k];
    }
    double m4g[2] = { f->m4 * gv[0], f->m4 * gv[1] };
    double DOB[2] = { D[0] - OB[0], D[1] - OB[1] }, CD[2] = { C[0] - D[0], C[1] - D[1] };
    double CG3[2] = { C[0] - G3[0], C[1] - G3[1] };
    double in3[2] = { f->m3 * (aG3[0] - gv[0]), f->m3 * (aG3[1] - gv[1]) };
    /* rows: r x F = r_x F_y - r_y F_x */
    double r0 = (I4 + f->m4 * 0.25 * f->c * f->c) * a4 - cr2(G4r, m4g);
    double r1 = I3 * a3 - cr2(CG3, in3);
    double A0[2] = { -DOB[1], -CD[1] }, A1[2] = { DOB[0], CD[0] }, rr[2] = { r0, r1 };
    solve2(A0, A1, rr, FD);
    double FC[2] = { in3[0] + FD[0], in3[1] + FD[1] };
    double m2g[2] = { f->m2 * gv[0], f->m2 * gv[1] };
    *torque = (I2 + f->m2 * 0.25 * f->a * f->a) * a2 + cr2(C, FC) - cr2(G2, m2g);
}

static mbd_model *fourbar_model(const fourbar *f, int *crank, int *coupler, int *rocker)
{
    mbd_model *m = mbd_model_create();
    const double gv[3] = { 0, -f->grav, 0 };
    mbd_model_set_gravity(m, gv);
    const double L[3] = { f->a, f->b, f->c }, ms[3] = { f->m2, f->m3, f->m4 };
    int parent[3] = { MBD_WORLD, 0, MBD_WORLD };
    double pos[3][3] = { { 0, 0, 0 }, { f->a, 0, 0 }, { f->g, 0, 0 } };
    int ids[3];
    for (int i = 0; i < 3; i++) {
        double J[9] = { f->dI, 0, 0, 0, ms[i] * L[i] * L[i] / 12, 0, 0, 0,
                        ms[i] * L[i] * L[i] / 12 + f->dI };
        double com[3] = { 0.5 * L[i], 0, 0 };
        add_body(m, i == 0 ? "crank" : i == 1 ? "coupler" : "rocker", parent[i],
                 MBD_JOINT_REVOLUTE, 0, 0, 1, pos[i], ms[i], com, J, &ids[i]);
    }
    assert_true(mbd_model_finalize(m) >= 0);
    *crank = ids[0];
    *coupler = ids[1];
    *rocker = ids[2];
    return m;
}

static void test_four_bar(void **state)
{
    (void)state;
    const fourbar f = { 0.1, 0.35, 0.3, 0.4, 0.2, 0.5, 0.4, 1e-4, 9.81 };
    int crank, coupler, rocker;
    mbd_model *model = fourbar_model(&f, &crank, &coupler, &rocker);
    mbd_data *data = mbd_data_create(model);
    poly2 drive = { { 0.3, 2.0, 0.0 } };      /* constant crank rate 2 rad/s */
    for (int variant = 0; variant < 2; variant++)
        for (int s = 0; s < 2; s++) {
            mbd_constraints *cs = mbd_constraints_create(model);
            TU_OK(mbd_constraints_set_solver(cs, both[s]));
            int rc_row, loop_row;
            TU_OK(mbd_constraints_add_prescribed(cs, 0, poly_fn, &drive, &rc_row));
            mbd_loop_def lp = mbd_loop_default();
            lp.body_a = rocker;
            lp.pos_a[0] = f.c;
            lp.body_b = coupler;
            lp.pos_b[0] = f.b;
            /* variant 1: a full point constraint; its z row is empty in a planar linkage */
            lp.rows = variant == 0 ? (MBD_LOOP_TX | MBD_LOOP_TY) : MBD_LOOP_POINT;
            TU_OK(mbd_constraints_add_loop(cs, &lp, &loop_row));
            for (int k = 0; k < 16; k++) {
                double t = 0.2 * k, th[3], w[3], al[3], FD[2], torque;
                fourbar_closed_form(&f, drive.c[0] + drive.c[1] * t, drive.c[1], 0.0, th, w, al,
                                    FD, &torque);
                double q[3] = { th[0], th[1] - th[0], th[2] };
                double qd[3] = { w[0], w[1] - w[0], w[2] };
                double want[3] = { al[0], al[1] - al[0], al[2] }, qdd[3], lam[4];
                int st = mbd_constraints_solve(cs, data, t, q, qd, NULL, NULL, 0, qdd, lam);
                assert_int_equal(st, variant == 0 ? MBD_OK : MBD_WARNING);
                TU_ASSERT_CLOSE("four-bar qdd", qdd, want, 3, 1e-10, 1.0);
                double e4[2] = { cos(th[2]), sin(th[2]) };
                double lw[3] = { torque, FD[0] * e4[0] + FD[1] * e4[1],
                                 -FD[0] * e4[1] + FD[1] * e4[0] };
                double lg[3] = { lam[rc_row], lam[loop_row], lam[loop_row + 1] };
                TU_ASSERT_CLOSE("four-bar lambda", lg, lw, 3, 1e-10, 1.0);
                if (variant == 1) {
                    int rank, dep[4];
                    assert_int_equal(mbd_constraints_rank(cs, &rank, dep, 4), 1);
                    assert_int_equal(rank, 3);
                    assert_int_equal(dep[0], loop_row + 2);
                    assert_true(lam[loop_row + 2] == 0.0);
                }
            }
            mbd_constraints_free(cs);
        }
    mbd_data_free(data);
    mbd_model_free(model);
}

/* ---- random trees with loops ----------------------------------------------------------- */

/* DOFs on the path between bodies a and b (b may be the world) */
static int path_dofs(const mbd_model *m, int a, int b)
{
    int n = 0;
    for (int x = a; x >= 0; x = mbd_body_parent(m, x)) {
        int anc = 0;
        for (int y = b; y >= 0; y = mbd_body_parent(m, y))
            if (y == x)
                anc = 1;
        if (anc)
            break;
        n += mbd_body_dof_count(m, x);
    }
    for (int y = b; y >= 0; y = mbd_body_parent(m, y)) {
        int anc = 0;
        for (int x = a; x >= 0; x = mbd_body_parent(m, x))
            if (y == x)
                anc = 1;
        if (anc)
            break;
        n += mbd_body_dof_count(m, y);
    }
    return n;
}

/* Adds nloops random loops (point, weld, partial masks; some to the world), keeping loops
 * whose path has at least 2 DOFs per row. */
static void add_random_loops(mbd_constraints *cs, const mbd_model *m, unsigned *seed,
                             int nloops, mbd_loop_def *defs)
{
    const int nb = mbd_model_body_count(m);
    static const unsigned masks[] = { MBD_LOOP_POINT, MBD_LOOP_POINT, MBD_LOOP_POINT,
                                      MBD_LOOP_WELD, MBD_LOOP_TX | MBD_LOOP_RZ, MBD_LOOP_RX,
                                      MBD_LOOP_TY | MBD_LOOP_TZ | MBD_LOOP_RY };
    for (int n = 0; n < nloops;) {
        mbd_loop_def d = mbd_loop_default();
        d.body_a = tu_uniform_int(seed, nb);
        d.body_b = tu_uniform_int(seed, 8) == 0 ? MBD_WORLD : tu_uniform_int(seed, nb);
        d.rows = masks[tu_uniform_int(seed, (int)(sizeof masks / sizeof masks[0]))];
        tu_uniform_vec(seed, d.pos_a, 3, -0.3, 0.3);
        tu_uniform_vec(seed, d.pos_b, 3, -0.3, 0.3);
        tu_uniform_vec(seed, d.tait_bryan_a, 3, -1.0, 1.0);
        tu_uniform_vec(seed, d.tait_bryan_b, 3, -1.0, 1.0);
        int rows = 0;
        for (int k = 0; k < 6; k++)
            rows += (d.rows >> k) & 1;
        if (d.body_a == d.body_b || path_dofs(m, d.body_a, d.body_b) < 2 * rows)
            continue;
        TU_OK(mbd_constraints_add_loop(cs, &d, NULL));
        if (defs)
            defs[n] = d;
        n++;
    }
}

static void test_scale_sparse_vs_dense(void **state)
{
    (void)state;
    const int mask = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC)
                   | (1 << MBD_JOINT_HELICAL);
    mbd_model *model;
    assert_int_equal(models_random_tree(1000, 2024, mask, 0, &model), MBD_OK);
    const int nv = mbd_model_nv(model);
    mbd_data *data = mbd_data_create(model);
    mbd_constraints *cs[2];
    unsigned seed0 = 99;
    for (int s = 0; s < 2; s++) {
        unsigned seed = seed0;
        cs[s] = mbd_constraints_create(model);
        TU_OK(mbd_constraints_set_solver(cs[s], both[s]));
        add_random_loops(cs[s], model, &seed, 100, NULL);
    }
    const int m = mbd_constraints_row_count(cs[0]);
    assert_int_equal(m, mbd_constraints_row_count(cs[1]));
    mbd_constraints *autocs = mbd_constraints_create(model);
    TU_OK(mbd_constraints_prepare(autocs));
    assert_int_equal(mbd_constraints_solver(autocs), MBD_SOLVER_SPARSE);
    mbd_constraints_free(autocs);
    double *q = tu_alloc(nv), *qd = tu_alloc(nv), *tau = tu_alloc(nv);
    double *qdd[2] = { tu_alloc(nv), tu_alloc(nv) }, *lam[2] = { tu_alloc(m), tu_alloc(m) };
    unsigned st = 5;
    for (int trial = 0; trial < 2; trial++) {
        models_random_state(model, &st, q, qd, tau);
        for (int s = 0; s < 2; s++) {
            int rc = mbd_constraints_solve(cs[s], data, 0.0, q, qd, tau, NULL, 0, qdd[s], lam[s]);
            if (rc)
                printf("%s\n", mbd_last_message());
            assert_int_equal(rc, MBD_OK);
            int rank;
            mbd_constraints_rank(cs[s], &rank, NULL, 0);
            assert_int_equal(rank, m);
        }
        TU_ASSERT_CLOSE("1000 bodies: qdd sparse vs dense", qdd[1], qdd[0], nv, 1e-10, 1.0);
        TU_ASSERT_CLOSE("1000 bodies: lambda sparse vs dense", lam[1], lam[0], m, 1e-10, 1.0);
    }
    /* no allocation in later solves: neither libmbd's allocator nor CHOLMOD's */
    size_t mc = tu_internal_cholmod_malloc_count(cs[1]);
    TU_OK(mbd_constraints_solve(cs[1], data, 0.0, q, qd, tau, NULL, 0, qdd[1], lam[1]));
    assert_true(tu_internal_cholmod_malloc_count(cs[1]) == mc);
    printf("1000-body tree: nv %d, %d constraint rows\n", nv, m);
    for (int s = 0; s < 2; s++) {
        free(qdd[s]);
        free(lam[s]);
        mbd_constraints_free(cs[s]);
    }
    free(q); free(qd); free(tau);
    mbd_data_free(data);
    mbd_model_free(model);
}

/* counting allocator */
static long n_alloc;
static void *count_alloc(size_t n, void *ctx) { (void)ctx; n_alloc++; return malloc(n); }
static void *count_realloc(void *p, size_t n, void *ctx) { (void)ctx; n_alloc++; return realloc(p, n); }
static void count_free(void *p, void *ctx) { (void)ctx; free(p); }

static void test_no_allocation_per_solve(void **state)
{
    (void)state;
    const mbd_allocator a = { count_alloc, count_realloc, count_free, NULL };
    mbd_set_allocator(&a);
    mbd_model *model;
    assert_int_equal(models_random_tree(60, 7, (1 << MBD_JOINT_REVOLUTE)
                                        | (1 << MBD_JOINT_SPHERICAL), 1, &model), MBD_OK);
    mbd_data *data = mbd_data_create(model);
    const int nv = mbd_model_nv(model);
    for (int s = 0; s < 2; s++) {
        mbd_constraints *cs = mbd_constraints_create(model);
        TU_OK(mbd_constraints_set_solver(cs, both[s]));
        unsigned seed = 3;
        add_random_loops(cs, model, &seed, 5, NULL);
        TU_OK(mbd_constraints_add_prescribed(cs, nv - 1, NULL, NULL, NULL));
        TU_OK(mbd_constraints_prepare(cs));
        double *q = tu_alloc(nv), *qd = tu_alloc(nv), *qdd = tu_alloc(nv);
        double lam[64];
        unsigned st = 1;
        models_random_state(model, &st, q, qd, NULL);
        long before = n_alloc;
        size_t mc = s == 1 ? tu_internal_cholmod_malloc_count(cs) : 0;
        for (int k = 0; k < 3; k++)
            assert_true(mbd_constraints_solve(cs, data, 0.1 * k, q, qd, NULL, NULL, 0, qdd, lam)
                        >= 0);
        assert_int_equal(n_alloc, before);
        if (s == 1)
            assert_true(tu_internal_cholmod_malloc_count(cs) == mc);
        free(q); free(qd); free(qdd);
        mbd_constraints_free(cs);
    }
    mbd_data_free(data);
    mbd_model_free(model);
    mbd_set_allocator(NULL);
}

/* ---- W, w_bar and lambda's meaning on random trees --------------------------------------- */

typedef struct verr_ctx {
    mbd_constraints *cs;
    mbd_data *data;
    int nv;
    const double *q, *qd, *qdd;
    int what;      /* 0: velocity error along the trajectory, 1: position error along q + qd t */
} verr_ctx;

static void verr_curve(void *vctx, double t, double *out)
{
    verr_ctx *c = vctx;
    double *qt = tu_alloc(c->nv), *qdt = tu_alloc(c->nv);
    tu_trajectory(c->nv, c->q, c->qd, c->what == 0 ? c->qdd : NULL, t, qt, qdt);
    TU_OK(mbd_constraints_evaluate(c->cs, c->data, 0.0, qt, qdt, NULL,
                                   c->what == 0 ? out : NULL, c->what == 1 ? out : NULL));
    free(qt);
    free(qdt);
}

static void test_rows_and_lambda_meaning(void **state)
{
    (void)state;
    const int mask = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC)
                   | (1 << MBD_JOINT_HELICAL) | (1 << MBD_JOINT_SPHERICAL);
    for (int tree = 0; tree < 6; tree++) {
        mbd_model *model;
        assert_int_equal(models_random_tree(14 + 3 * tree, 40 + tree, mask, tree & 1, &model),
                         MBD_OK);
        mbd_data *data = mbd_data_create(model);
        const int nv = mbd_model_nv(model);
        for (int s = 0; s < 2; s++) {
            mbd_constraints *cs = mbd_constraints_create(model);
            TU_OK(mbd_constraints_set_solver(cs, both[s]));
            unsigned seed = 17 + tree;
            mbd_loop_def defs[4];
            add_random_loops(cs, model, &seed, 4, defs);
            int prow;
            TU_OK(mbd_constraints_add_prescribed(cs, nv / 2, NULL, NULL, &prow));
            const int m = mbd_constraints_row_count(cs);
            double *q = tu_alloc(nv), *qd = tu_alloc(nv), *tau = tu_alloc(nv);
            double *qdd = tu_alloc(nv), *lam = tu_alloc(m), *Wt = tu_alloc(m * nv);
            double *ve = tu_alloc(m), *pe = tu_alloc(m), *fd = tu_alloc(m), *wq = tu_alloc(m);
            unsigned st = 100 + tree;
            models_random_state(model, &st, q, qd, tau);
            TU_OK(mbd_constraints_solve(cs, data, 0.0, q, qd, tau, NULL, 0, qdd, lam));
            /* velocity error is W^T qd (w~ = 0 for these rows) */
            TU_OK(mbd_constraints_evaluate(cs, data, 0.0, q, qd, Wt, ve, pe));
            tu_matvec(wq, Wt, qd, m, nv);
            TU_ASSERT_CLOSE("W^T qd = c'", wq, ve, m, 1e-12, 1.0);
            /* eq 12 along the solved motion: d/dt (W^T qd + w~) = 0 */
            verr_ctx vc = { cs, data, nv, q, qd, qdd, 0 };
            tu_fd_derivative(verr_curve, &vc, m, 1e-3, 6, fd);
            double zero[64] = { 0 };
            TU_ASSERT_CLOSE("d/dt c' = 0 at the solved qdd", fd, zero, m, 1e-7,
                            tu_max_abs(qdd, nv) + tu_max_abs(ve, m) + 1.0);
            /* translation rows: the position error's rate is the velocity error */
            vc.what = 1;
            tu_fd_derivative(verr_curve, &vc, m, 1e-4, 6, fd);
            for (int g = 0, row = 0; g < 4; g++)
                for (int k = 0; k < 6; k++)
                    if (defs[g].rows & (1u << k)) {
                        if (k >= 3)
                            assert_true(fabs(fd[row] - ve[row]) <= 1e-8 * (1 + fabs(ve[row])));
                        row++;
                    }
            /* lambda's meaning: the loop wrenches as loads on bodies a and b reproduce tau */
            TU_OK(mbd_kinematics(model, data, q, qd, NULL));
            mbd_load loads[8];
            int nl = 0;
            for (int g = 0, row = 0; g < 4; g++) {
                double Ra[9], RA[9], Rb0[9], pB[3], fw[3] = { 0 }, tw[3] = { 0 };
                TU_OK(mbd_body_pose(model, data, defs[g].body_a, Ra, NULL));
                tu_tait_bryan(Rb0, defs[g].tait_bryan_a[0], defs[g].tait_bryan_a[1],
                              defs[g].tait_bryan_a[2]);
                tu_mat3_mul(RA, Ra, Rb0);
                if (defs[g].body_b >= 0)
                    TU_OK(mbd_point_position(model, data, defs[g].body_b, defs[g].pos_b, pB));
                else
                    memcpy(pB, defs[g].pos_b, sizeof pB);
                for (int k = 0; k < 6; k++)
                    if (defs[g].rows & (1u << k)) {
                        for (int c = 0; c < 3; c++)
                            (k < 3 ? tw : fw)[c] += lam[row] * RA[3 * c + k % 3];
                        row++;
                    }
                for (int side = 0; side < 2; side++) {
                    int body = side == 0 ? defs[g].body_a : defs[g].body_b;
                    if (body < 0)
                        continue;
                    double sg = side == 0 ? 1.0 : -1.0;
                    mbd_load *L = &loads[nl++];
                    L->body = body;
                    L->point_axes = MBD_AXES_WORLD;
                    memcpy(L->point, pB, sizeof pB);
                    L->vector_axes = MBD_AXES_WORLD;
                    for (int c = 0; c < 3; c++) {
                        L->force[c] = sg * fw[c];
                        L->torque[c] = sg * tw[c];
                    }
                }
            }
            double *tid = tu_alloc(nv);
            TU_OK(mbd_inverse_dynamics(model, data, q, qd, qdd, loads, nl, tid));
            tau[nv / 2] += lam[prow];
            TU_ASSERT_CLOSE("loop lambda as wrenches: RNEA gives tau", tid, tau, nv, 1e-10, 1.0);
            free(tid); free(q); free(qd); free(tau); free(qdd); free(lam); free(Wt);
            free(ve); free(pe); free(fd); free(wq);
            mbd_constraints_free(cs);
        }
        mbd_data_free(data);
        mbd_model_free(model);
    }
}

/* ---- hybrid dynamics, rank deficiency, Baumgarte ---------------------------------------- */

static void test_hybrid(void **state)
{
    (void)state;
    const int mask = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC)
                   | (1 << MBD_JOINT_SPHERICAL);
    for (int tree = 0; tree < 4; tree++) {
        mbd_model *model;
        assert_int_equal(models_random_tree(20, 70 + tree, mask, 1, &model), MBD_OK);
        mbd_data *data = mbd_data_create(model);
        const int nv = mbd_model_nv(model), nq = mbd_model_nq(model);
        poly2 fns[64];
        int dofs[64], np = 0;
        unsigned seed = 9 + tree;
        for (int i = 0; i < nv && np < 64; i++)
            if (tu_uniform_int(&seed, 3) == 0) {
                dofs[np] = i;
                tu_uniform_vec(&seed, fns[np].c, 3, -1, 1);
                np++;
            }
        for (int s = 0; s < 2; s++) {
            mbd_constraints *cs = mbd_constraints_create(model);
            TU_OK(mbd_constraints_set_solver(cs, both[s]));
            for (int k = 0; k < np; k++)
                TU_OK(mbd_constraints_add_prescribed(cs, dofs[k], poly_fn, &fns[k], NULL));
            double *q = tu_alloc(nq), *qd = tu_alloc(nv), *tau = tu_alloc(nv);
            double *qdd = tu_alloc(nv), *tid = tu_alloc(nv), lam[64];
            unsigned st = 3 + tree;
            models_random_state(model, &st, q, qd, tau);
            const double t = 0.7;
            TU_OK(mbd_constraints_solve(cs, data, t, q, qd, tau, NULL, 0, qdd, lam));
            TU_OK(mbd_inverse_dynamics(model, data, q, qd, qdd, NULL, 0, tid));
            for (int k = 0; k < np; k++) {
                double u[3];
                poly_fn(t, &fns[k], u);
                assert_true(fabs(qdd[dofs[k]] - u[2]) <= 1e-12 * (1 + fabs(u[2])));
                tau[dofs[k]] += lam[k];
            }
            TU_ASSERT_CLOSE("hybrid: RNEA of the solved qdd", tid, tau, nv, 1e-10, 1.0);
            free(q); free(qd); free(tau); free(qdd); free(tid);
            mbd_constraints_free(cs);
        }
        mbd_data_free(data);
        mbd_model_free(model);
    }
}

static void test_rank_deficiency(void **state)
{
    (void)state;
    mbd_model *model;
    assert_int_equal(models_chain(4, MBD_JOINT_REVOLUTE, &model), MBD_OK);
    mbd_data *data = mbd_data_create(model);
    double q[4] = { 0.1, 0.2, -0.3, 0.4 }, qd[4] = { 0.5, -0.1, 0.2, 0.3 }, qdd[4], lam[4];
    poly2 f1 = { { 0, 0, 0.5 } }, f2 = { { 0, 0, 0.7 } };
    for (int s = 0; s < 2; s++) {
        /* the same coordinate prescribed twice, consistently: redundant */
        mbd_constraints *cs = mbd_constraints_create(model);
        TU_OK(mbd_constraints_set_solver(cs, both[s]));
        TU_OK(mbd_constraints_add_prescribed(cs, 0, NULL, NULL, NULL));
        TU_OK(mbd_constraints_add_prescribed(cs, 2, poly_fn, &f1, NULL));
        TU_OK(mbd_constraints_add_prescribed(cs, 2, poly_fn, &f1, NULL));
        assert_int_equal(mbd_constraints_solve(cs, data, 0, q, qd, NULL, NULL, 0, qdd, lam),
                         MBD_WARNING);
        assert_non_null(strstr(mbd_last_message(), "redundant"));
        int rank, dep[3], inv[4];
        assert_int_equal(mbd_constraints_rank(cs, &rank, dep, 3), 1);
        assert_int_equal(rank, 2);
        assert_true(dep[0] == 1 || dep[0] == 2);
        assert_int_equal(mbd_constraints_dependency(cs, dep[0], inv, 4), 2);
        assert_int_equal(inv[0], dep[0]);
        assert_int_equal(inv[1], 3 - dep[0]);
        assert_true(fabs(qdd[2] - 1.0) < 1e-12 && fabs(qdd[0]) < 1e-12);
        /* the pair carries what one row would */
        double lam1[2], qdd1[4];
        mbd_constraints *c1 = mbd_constraints_create(model);
        TU_OK(mbd_constraints_set_solver(c1, both[s]));
        TU_OK(mbd_constraints_add_prescribed(c1, 0, NULL, NULL, NULL));
        TU_OK(mbd_constraints_add_prescribed(c1, 2, poly_fn, &f1, NULL));
        assert_int_equal(mbd_constraints_solve(c1, data, 0, q, qd, NULL, NULL, 0, qdd1, lam1),
                         MBD_OK);
        assert_true(fabs(lam[1] + lam[2] - lam1[1]) <= 1e-10 * (1 + fabs(lam1[1])));
        TU_ASSERT_CLOSE("redundant rows: same qdd", qdd, qdd1, 4, 1e-12, 1.0);
        mbd_constraints_free(c1);
        mbd_constraints_free(cs);
        /* conflicting: qdd[2] = 1 and qdd[2] = 1.4 */
        cs = mbd_constraints_create(model);
        TU_OK(mbd_constraints_set_solver(cs, both[s]));
        TU_OK(mbd_constraints_add_prescribed(cs, 2, poly_fn, &f1, NULL));
        TU_OK(mbd_constraints_add_prescribed(cs, 2, poly_fn, &f2, NULL));
        assert_int_equal(mbd_constraints_solve(cs, data, 0, q, qd, NULL, NULL, 0, qdd, lam),
                         MBD_ERR_SINGULAR);
        assert_non_null(strstr(mbd_last_message(), "conflicting"));
        mbd_constraints_free(cs);
        /* a user row that repeats a combination of two others: W = e0 + 2 e1 */
        cs = mbd_constraints_create(model);
        TU_OK(mbd_constraints_set_solver(cs, both[s]));
        double w[4] = { 1, 2, 0, 0 };
        TU_OK(mbd_constraints_add_prescribed(cs, 0, NULL, NULL, NULL));
        TU_OK(mbd_constraints_add_prescribed(cs, 3, NULL, NULL, NULL));
        TU_OK(mbd_constraints_add_prescribed(cs, 1, NULL, NULL, NULL));
        TU_OK(mbd_constraints_add_row(cs, w, 0.0, 0.0, NULL));
        assert_int_equal(mbd_constraints_solve(cs, data, 0, q, qd, NULL, NULL, 0, qdd, lam),
                         MBD_WARNING);
        assert_int_equal(mbd_constraints_rank(cs, &rank, dep, 3), 1);
        int n = mbd_constraints_dependency(cs, dep[0], inv, 4);
        assert_int_equal(n, 3);    /* rows 0, 2 and 3 take part; row 1 (DOF 3) does not */
        for (int k = 0; k < n; k++)
            assert_true(inv[k] != 1);
        mbd_constraints_free(cs);
    }
    mbd_data_free(data);
    mbd_model_free(model);
}

static void test_baumgarte(void **state)
{
    (void)state;
    mbd_model *model;
    assert_int_equal(models_chain(3, MBD_JOINT_REVOLUTE, &model), MBD_OK);
    mbd_data *data = mbd_data_create(model);
    poly2 f = { { 0.2, -0.4, 0.3 } };
    const double alpha = 4.0, beta = 5.0, t = 0.5;
    double q[3] = { 0.25, 0.1, -0.2 }, qd[3] = { -0.1, 0.3, 0.2 }, qdd[3], lam[1];
    for (int s = 0; s < 2; s++) {
        mbd_constraints *cs = mbd_constraints_create(model);
        TU_OK(mbd_constraints_set_solver(cs, both[s]));
        TU_OK(mbd_constraints_add_prescribed(cs, 1, poly_fn, &f, NULL));
        TU_OK(mbd_constraints_set_baumgarte(cs, alpha, beta));
        TU_OK(mbd_constraints_solve(cs, data, t, q, qd, NULL, NULL, 0, qdd, lam));
        double u[3];
        poly_fn(t, &f, u);
        double want = u[2] - 2 * alpha * (qd[1] - u[1]) - beta * beta * (q[1] - u[0]);
        assert_true(fabs(qdd[1] - want) <= 1e-12 * (1 + fabs(want)));
        assert_int_equal(mbd_constraints_set_baumgarte(cs, -1.0, 0.0), MBD_ERR_ARGUMENT);
        mbd_constraints_free(cs);
    }
    mbd_data_free(data);
    mbd_model_free(model);
    /* the four-bar driven by its crank, integrated by explicit Euler (which drifts on
     * purpose): stabilisation keeps the loop closed */
    const fourbar fb = { 0.1, 0.35, 0.3, 0.4, 0.2, 0.5, 0.4, 1e-4, 9.81 };
    int crank, coupler, rocker;
    model = fourbar_model(&fb, &crank, &coupler, &rocker);
    data = mbd_data_create(model);
    poly2 drive = { { 0.3, 2.0, 0.0 } };
    double drift[2];
    for (int stab = 0; stab < 2; stab++) {
        mbd_constraints *cs = mbd_constraints_create(model);
        TU_OK(mbd_constraints_add_prescribed(cs, 0, poly_fn, &drive, NULL));
        mbd_loop_def lp = mbd_loop_default();
        lp.body_a = rocker;
        lp.pos_a[0] = fb.c;
        lp.body_b = coupler;
        lp.pos_b[0] = fb.b;
        lp.rows = MBD_LOOP_TX | MBD_LOOP_TY;
        TU_OK(mbd_constraints_add_loop(cs, &lp, NULL));
        if (stab)
            TU_OK(mbd_constraints_set_baumgarte(cs, 20.0, 20.0));
        double th[3], w[3], al[3], FD[2], torque, y[6], dt = 2e-3, tt = 0.0;
        fourbar_closed_form(&fb, 0.3, 2.0, 0.0, th, w, al, FD, &torque);
        y[0] = th[0]; y[1] = th[1] - th[0]; y[2] = th[2];
        y[3] = w[0]; y[4] = w[1] - w[0]; y[5] = w[2];
        double pe[3], qdd3[3];
        for (int n = 0; n < 500; n++) {
            TU_OK(mbd_constraints_solve(cs, data, tt, y, y + 3, NULL, NULL, 0, qdd3, NULL));
            for (int i = 0; i < 3; i++) {
                y[i] += dt * y[3 + i];
                y[3 + i] += dt * qdd3[i];
            }
            tt += dt;
        }
        TU_OK(mbd_constraints_evaluate(cs, data, tt, y, y + 3, NULL, NULL, pe));
        drift[stab] = fmax(fabs(pe[1]), fabs(pe[2]));
        mbd_constraints_free(cs);
    }
    printf("four-bar, 1 s of explicit Euler at 2 ms: loop error %.3g m without, %.3g m with "
           "Baumgarte (20/s, 20/s)\n", drift[0], drift[1]);
    assert_true(drift[1] < 0.1 * drift[0]);
    mbd_data_free(data);
    mbd_model_free(model);
}

static void test_errors(void **state)
{
    (void)state;
    mbd_model *model = mbd_model_create();
    assert_null(mbd_constraints_create(model));     /* not finalised */
    assert_null(mbd_constraints_create(NULL));
    mbd_model_free(model);
    assert_int_equal(models_chain(2, MBD_JOINT_REVOLUTE, &model), MBD_OK);
    mbd_constraints *cs = mbd_constraints_create(model);
    assert_int_equal(mbd_constraints_add_prescribed(cs, 2, NULL, NULL, NULL), MBD_ERR_ARGUMENT);
    mbd_loop_def lp = mbd_loop_default();
    lp.body_b = 0;
    assert_int_equal(mbd_constraints_add_loop(cs, &lp, NULL), MBD_ERR_ARGUMENT);
    lp.body_b = 1;
    lp.rows = 64;
    assert_int_equal(mbd_constraints_add_loop(cs, &lp, NULL), MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_constraints_set_solver(cs, (mbd_solver)7), MBD_ERR_ARGUMENT);
    assert_int_equal(mbd_constraints_row_count(cs), 0);
    mbd_data *data = mbd_data_create(model);
    double q[2] = { 0, NAN }, qdd[2];
    assert_int_equal(mbd_constraints_solve(cs, data, 0, q, NULL, NULL, NULL, 0, qdd, NULL),
                     MBD_ERR_NONFINITE);
    q[1] = 0;
    assert_int_equal(mbd_constraints_solve(cs, data, 0, q, NULL, NULL, NULL, 0, NULL, NULL),
                     MBD_ERR_NULL);
    /* no rows: plain forward dynamics */
    assert_int_equal(mbd_constraints_solve(cs, data, 0, q, NULL, NULL, NULL, 0, qdd, NULL),
                     MBD_OK);
    mbd_constraints_free(cs);
    mbd_data_free(data);
    mbd_model_free(model);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_paper_inverse_dynamics),
        cmocka_unit_test(test_free_platform),
        cmocka_unit_test(test_two_legs),
        cmocka_unit_test(test_four_bar),
        cmocka_unit_test(test_scale_sparse_vs_dense),
        cmocka_unit_test(test_no_allocation_per_solve),
        cmocka_unit_test(test_rows_and_lambda_meaning),
        cmocka_unit_test(test_hybrid),
        cmocka_unit_test(test_rank_deficiency),
        cmocka_unit_test(test_baumgarte),
        cmocka_unit_test(test_errors),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
