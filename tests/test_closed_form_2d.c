/*
 * test_closed_form_2d.c - the paper's 2D model (appendix C, eqs 35-45) built through the
 * public API and compared with the closed-form M (eq 44), H (eq 45), T (eq 40), V (eq 41).
 *
 * As docs/paper.md explains, eqs 44 and 45 use the order q = [y_p z_p y_LM theta_p]
 * (not eq 35's). The engine's DOF order follows the tree, [y_p z_p theta_p y_LM], so every
 * comparison goes through the permutation below. Eq 45 writes g for the signed z
 * component of gravity: g = -9.81 for the default (0, 0, -9.81).
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "mbd.h"

#define PI 3.14159265358979323846
#define NSTATE 400

enum { P_YP = 0, P_ZP = 1, P_YLM = 2, P_TH = 3 }; /* paper order of eqs 44/45 */

static uint64_t rng_state = 0x2545f4914f6cdd1dull;

static double uniform(double lo, double hi)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    uint64_t r = rng_state * 0x2545f4914f6cdd1dull;
    return lo + (hi - lo) * ((double)(r >> 11) / 9007199254740992.0);
}

typedef struct params {
    double m1, m2, J1, J2, z21, g; /* g: signed z component of gravity */
} params;

typedef struct model2d {
    mbd_model *model;
    mbd_data *data;
    int perm[4];  /* engine DOF index of paper coordinate i */
    int qperm[4]; /* engine q index of paper coordinate i */
    int status[4];
} model2d;

static void random_params(params *p)
{
    p->m1 = uniform(0.5, 20.0);
    p->m2 = uniform(0.1, 5.0);
    p->J1 = uniform(0.01, 2.0);
    p->J2 = uniform(0.001, 0.5);
    p->z21 = uniform(-0.3, 0.3);
    p->g = -9.81;
}

/* paper-order state */
static void random_state(double q[4], double qd[4], double qdd[4])
{
    q[P_YP] = uniform(-1.0, 1.0);
    q[P_ZP] = uniform(-1.0, 1.0);
    q[P_YLM] = uniform(-0.5, 0.5);
    q[P_TH] = uniform(-PI, PI);
    for (int i = 0; i < 4; i++) {
        qd[i] = uniform(-3.0, 3.0);
        qdd[i] = uniform(-10.0, 10.0);
    }
}

/* world -> slider y (massless) -> slider z (massless) -> platform (revolute x) -> beam */
static void build(model2d *s, const params *p)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    double grav[3] = {0.0, 0.0, p->g};
    assert_int_equal(mbd_model_set_gravity(m, grav), MBD_OK);

    int id_y, id_z, id_p, id_b;
    mbd_body_def d = mbd_body_default();
    d.name = "slider_y";
    d.parent = MBD_WORLD;
    d.joint = MBD_JOINT_PRISMATIC;
    d.axis[0] = 0.0, d.axis[1] = 1.0, d.axis[2] = 0.0;
    s->status[0] = mbd_model_add_body(m, &d, &id_y);

    d = mbd_body_default();
    d.name = "slider_z";
    d.parent = id_y;
    d.joint = MBD_JOINT_PRISMATIC;
    d.axis[0] = 0.0, d.axis[1] = 0.0, d.axis[2] = 1.0;
    s->status[1] = mbd_model_add_body(m, &d, &id_z);

    d = mbd_body_default();
    d.name = "platform";
    d.parent = id_z;
    d.joint = MBD_JOINT_REVOLUTE;
    d.axis[0] = 1.0, d.axis[1] = 0.0, d.axis[2] = 0.0;
    d.mass = p->m1;
    /* only J about x enters the planar model; the others just satisfy the triangle rule */
    d.inertia[0] = p->J1, d.inertia[4] = 0.7 * p->J1, d.inertia[8] = 0.6 * p->J1;
    s->status[2] = mbd_model_add_body(m, &d, &id_p);

    d = mbd_body_default();
    d.name = "beam";
    d.parent = id_p;
    d.joint = MBD_JOINT_PRISMATIC;
    d.axis[0] = 0.0, d.axis[1] = 1.0, d.axis[2] = 0.0;
    d.pos[2] = p->z21;
    d.mass = p->m2;
    d.inertia[0] = p->J2, d.inertia[4] = 0.8 * p->J2, d.inertia[8] = 0.5 * p->J2;
    s->status[3] = mbd_model_add_body(m, &d, &id_b);

    assert_int_equal(mbd_model_finalize(m), MBD_OK);
    s->perm[P_YP] = mbd_body_dof_address(m, id_y);
    s->perm[P_ZP] = mbd_body_dof_address(m, id_z);
    s->perm[P_TH] = mbd_body_dof_address(m, id_p);
    s->perm[P_YLM] = mbd_body_dof_address(m, id_b);
    s->qperm[P_YP] = mbd_body_q_address(m, id_y);
    s->qperm[P_ZP] = mbd_body_q_address(m, id_z);
    s->qperm[P_TH] = mbd_body_q_address(m, id_p);
    s->qperm[P_YLM] = mbd_body_q_address(m, id_b);
    s->model = m;
    s->data = mbd_data_create(m);
    assert_non_null(s->data);
}

static void destroy(model2d *s)
{
    mbd_data_free(s->data);
    mbd_model_free(s->model);
}

/* paper order -> engine order */
static void to_engine_q(const model2d *s, double out[4], const double in[4])
{
    for (int i = 0; i < 4; i++)
        out[s->qperm[i]] = in[i];
}
static void to_engine_v(const model2d *s, double out[4], const double in[4])
{
    for (int i = 0; i < 4; i++)
        out[s->perm[i]] = in[i];
}

/* eq 44, paper order, both triangles */
static void paper_M(double M[16], const params *p, const double q[4])
{
    double c = cos(q[P_TH]), sn = sin(q[P_TH]), y = q[P_YLM], z = p->z21;
    double m1 = p->m1, m2 = p->m2;
    double U[16] = {
        m1 + m2, 0.0,     m2 * c,  -m2 * (y * sn + z * c),
        0.0,     m1 + m2, m2 * sn, m2 * (y * c - z * sn),
        0.0,     0.0,     m2,      -z * m2,
        0.0,     0.0,     0.0,     p->J1 + p->J2 + m2 * (y * y + z * z),
    };
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            M[4 * i + j] = i <= j ? U[4 * i + j] : U[4 * j + i];
}

/* eq 45, paper order; g is the signed z component of gravity */
static void paper_H(double H[4], const params *p, const double q[4], const double qd[4])
{
    double c = cos(q[P_TH]), sn = sin(q[P_TH]), y = q[P_YLM], z = p->z21;
    double td = qd[P_TH], yd = qd[P_YLM], m1 = p->m1, m2 = p->m2, g = p->g;
    H[0] = -m2 * td * ((2.0 * yd - z * td) * sn + td * y * c);
    H[1] = m2 * td * (2.0 * yd * c - td * (y * sn + z * c)) - g * (m1 + m2);
    H[2] = -m2 * (td * td * y + g * sn);
    H[3] = m2 * (2.0 * yd * td * y + g * (z * sn - y * c));
}

/* eqs 40 and 41 */
static void paper_energy(double *T, double *V, const params *p, const double q[4],
                         const double qd[4])
{
    double c = cos(q[P_TH]), sn = sin(q[P_TH]), y = q[P_YLM], z = p->z21;
    double td = qd[P_TH], yd = qd[P_YLM], ypd = qd[P_YP], zpd = qd[P_ZP];
    double vy = ypd + yd * c + td * (-y * sn - z * c);
    double vz = zpd + yd * sn + td * (y * c - z * sn);
    *T = 0.5 * (p->m1 * (ypd * ypd + zpd * zpd) + p->m2 * (vy * vy + vz * vz) +
                (p->J1 + p->J2) * td * td);
    *V = -p->g * (p->m1 * q[P_ZP] + p->m2 * (q[P_ZP] + y * sn + z * c));
}

static double max_abs(const double *x, int n)
{
    double m = 0.0;
    for (int i = 0; i < n; i++)
        m = fmax(m, fabs(x[i]));
    return m;
}

/* |got - want| <= tol * max|want| entrywise, with a report on failure */
static void assert_rel_close(const double *got, const double *want, int n, double tol,
                             const char *what, int sample)
{
    double scale = max_abs(want, n);
    for (int i = 0; i < n; i++) {
        double d = fabs(got[i] - want[i]);
        if (!(d <= tol * scale)) {
            print_error("%s (sample %d): entry %d got % .17e want % .17e (rel %.2e)\n", what,
                        sample, i, got[i], want[i], d / scale);
            fail();
        }
    }
}

/* ---- tests ---------------------------------------------------------------------------- */

static void test_model_has_expected_structure_and_dof_order(void **state)
{
    (void)state;
    params p;
    random_params(&p);
    model2d s;
    build(&s, &p);
    assert_int_equal(mbd_model_body_count(s.model), 4);
    assert_int_equal(mbd_model_nq(s.model), 4);
    assert_int_equal(mbd_model_nv(s.model), 4);
    assert_true(fabs(mbd_model_total_mass(s.model) - (p.m1 + p.m2)) <= 1e-15 * (p.m1 + p.m2));
    /* tree order: [y_p, z_p, theta_p, y_LM] */
    assert_int_equal(s.perm[P_YP], 0);
    assert_int_equal(s.perm[P_ZP], 1);
    assert_int_equal(s.perm[P_TH], 2);
    assert_int_equal(s.perm[P_YLM], 3);
    destroy(&s);
}

/* the two massless sliders are legal but suspicious: warnings, not errors */
static void test_massless_sliders_warn_and_massive_bodies_do_not(void **state)
{
    (void)state;
    params p;
    random_params(&p);
    model2d s;
    build(&s, &p);
    assert_int_equal(s.status[0], MBD_WARNING);
    assert_int_equal(s.status[1], MBD_WARNING);
    assert_int_equal(s.status[2], MBD_OK);
    assert_int_equal(s.status[3], MBD_OK);
    assert_int_equal(mbd_model_warning_count(s.model), 2);
    destroy(&s);
}

static void test_mass_matrix_matches_eq44(void **state)
{
    (void)state;
    for (int k = 0; k < NSTATE; k++) {
        params p;
        random_params(&p);
        model2d s;
        build(&s, &p);
        double q[4], qd[4], qdd[4], qe[4], Me[16], Mp[16], Mw[16];
        random_state(q, qd, qdd);
        to_engine_q(&s, qe, q);
        assert_int_equal(mbd_mass_matrix(s.model, s.data, qe, Me), MBD_OK);
        /* engine matrix back into paper order */
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++)
                Mp[4 * i + j] = Me[4 * s.perm[i] + s.perm[j]];
        paper_M(Mw, &p, q);
        assert_rel_close(Mp, Mw, 16, 1e-12, "M vs eq 44", k);
        destroy(&s);
    }
}

static void test_bias_forces_match_eq45(void **state)
{
    (void)state;
    for (int k = 0; k < NSTATE; k++) {
        params p;
        random_params(&p);
        model2d s;
        build(&s, &p);
        double q[4], qd[4], qdd[4], qe[4], qde[4], he[4], hp[4], hw[4];
        random_state(q, qd, qdd);
        to_engine_q(&s, qe, q);
        to_engine_v(&s, qde, qd);
        assert_int_equal(mbd_bias_forces(s.model, s.data, qe, qde, he), MBD_OK);
        for (int i = 0; i < 4; i++)
            hp[i] = he[s.perm[i]];
        paper_H(hw, &p, q, qd);
        assert_rel_close(hp, hw, 4, 1e-12, "H vs eq 45", k);
        destroy(&s);
    }
}

/* eq 45 at rest: gravity only; the platform row holds +9.81 (m1 + m2) */
static void test_bias_forces_at_rest_are_eq45_gravity_terms(void **state)
{
    (void)state;
    for (int k = 0; k < 50; k++) {
        params p;
        random_params(&p);
        model2d s;
        build(&s, &p);
        double q[4], qd[4], qdd[4], zero[4] = {0, 0, 0, 0}, qe[4], he[4], hp[4], hw[4];
        random_state(q, qd, qdd);
        to_engine_q(&s, qe, q);
        assert_int_equal(mbd_bias_forces(s.model, s.data, qe, NULL, he), MBD_OK);
        for (int i = 0; i < 4; i++)
            hp[i] = he[s.perm[i]];
        paper_H(hw, &p, q, zero);
        assert_rel_close(hp, hw, 4, 1e-12, "H(qd = NULL) vs eq 45 at rest", k);
        assert_true(fabs(hp[P_ZP] - 9.81 * (p.m1 + p.m2)) <= 1e-12 * 9.81 * (p.m1 + p.m2));
        destroy(&s);
    }
}

/* eq 45 is linear in g: another gravity value must scale the gravity terms */
static void test_bias_forces_match_eq45_for_other_gravity(void **state)
{
    (void)state;
    const double gs[] = {-3.71, -1.62, 9.81, 0.0};
    for (int k = 0; k < 100; k++) {
        params p;
        random_params(&p);
        p.g = gs[k % 4];
        model2d s;
        build(&s, &p);
        double q[4], qd[4], qdd[4], qe[4], qde[4], he[4], hp[4], hw[4];
        random_state(q, qd, qdd);
        to_engine_q(&s, qe, q);
        to_engine_v(&s, qde, qd);
        assert_int_equal(mbd_bias_forces(s.model, s.data, qe, qde, he), MBD_OK);
        for (int i = 0; i < 4; i++)
            hp[i] = he[s.perm[i]];
        paper_H(hw, &p, q, qd);
        assert_rel_close(hp, hw, 4, 1e-12, "H vs eq 45, other g", k);
        destroy(&s);
    }
}

/* RNEA: tau = M qdd + H with both from the closed form */
static void test_inverse_dynamics_equals_eq44_times_qdd_plus_eq45(void **state)
{
    (void)state;
    for (int k = 0; k < NSTATE; k++) {
        params p;
        random_params(&p);
        model2d s;
        build(&s, &p);
        double q[4], qd[4], qdd[4], qe[4], qde[4], qdde[4], te[4], tp[4], tw[4];
        double Mw[16], hw[4];
        random_state(q, qd, qdd);
        to_engine_q(&s, qe, q);
        to_engine_v(&s, qde, qd);
        to_engine_v(&s, qdde, qdd);
        assert_int_equal(
            mbd_inverse_dynamics(s.model, s.data, qe, qde, qdde, NULL, 0, te), MBD_OK);
        for (int i = 0; i < 4; i++)
            tp[i] = te[s.perm[i]];
        paper_M(Mw, &p, q);
        paper_H(hw, &p, q, qd);
        for (int i = 0; i < 4; i++) {
            tw[i] = hw[i];
            for (int j = 0; j < 4; j++)
                tw[i] += Mw[4 * i + j] * qdd[j];
        }
        assert_rel_close(tp, tw, 4, 1e-12, "tau vs M qdd + H", k);
        destroy(&s);
    }
}

/* T and V of eqs 40, 41 */
static void test_energy_matches_eq40_and_eq41(void **state)
{
    (void)state;
    for (int k = 0; k < NSTATE; k++) {
        params p;
        random_params(&p);
        model2d s;
        build(&s, &p);
        double q[4], qd[4], qdd[4], qe[4], qde[4], T, V, Tw, Vw;
        random_state(q, qd, qdd);
        to_engine_q(&s, qe, q);
        to_engine_v(&s, qde, qd);
        assert_int_equal(mbd_energy(s.model, s.data, qe, qde, &T, &V), MBD_OK);
        paper_energy(&Tw, &Vw, &p, q, qd);
        assert_rel_close(&T, &Tw, 1, 1e-12, "T vs eq 40", k);
        /* V can cross zero: scale by the size of its terms */
        double scale = 9.81 * (p.m1 + p.m2) * (fabs(q[P_ZP]) + 1.0);
        if (!(fabs(V - Vw) <= 1e-12 * scale)) {
            print_error("V vs eq 41 (sample %d): got %.17e want %.17e\n", k, V, Vw);
            fail();
        }
        destroy(&s);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_model_has_expected_structure_and_dof_order),
        cmocka_unit_test(test_massless_sliders_warn_and_massive_bodies_do_not),
        cmocka_unit_test(test_mass_matrix_matches_eq44),
        cmocka_unit_test(test_bias_forces_match_eq45),
        cmocka_unit_test(test_bias_forces_at_rest_are_eq45_gravity_terms),
        cmocka_unit_test(test_bias_forces_match_eq45_for_other_gravity),
        cmocka_unit_test(test_inverse_dynamics_equals_eq44_times_qdd_plus_eq45),
        cmocka_unit_test(test_energy_matches_eq40_and_eq41),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
