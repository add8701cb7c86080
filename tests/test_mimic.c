/*
 * test_mimic.c - mimic joints as couplings (libmbd/src/mimic.c, docs/api.md "Mimic joints").
 *
 * Independent reference: the same tree without the couplings (every mimic an independent
 * DOF), with the coupling map G written out here as a dense nv x n_r matrix from the
 * definitions (chains composed here). Then, on random states, for fixed and floating bases and
 * multipliers +-1, 1.06, -0.5 with offsets 0 and 0.72:
 *   tau_r = G^T tau_full(G q_r + o, G qd_r, G qdd_r) (loads included), h_r = G^T h_full,
 *   M_r = G^T M G, to 1e-12; FD(ID) round trips (ABA and CRBA entry points, mass_solve);
 *   kinematics, energies, momentum, the joint and base wrenches equal the full model's at the
 *   expanded state. URDF files with <mimic> against the same files loaded with no_mimic.
 */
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
#include "mbd_sim.h"
#include "mbd_toolkit.h"
#include "mbd_urdf.h"
#include "testutil.h"

#define MAXB 16
#define MAXV 40

/* ---- a tree and its coupling --------------------------------------------------------------- */

typedef struct tree {
    int n, floating;
    mbd_body_def def[MAXB];
    char names[MAXB][16];
} tree;

/* A mixed tree: body 0 the base (fixed or floating), then revolute, prismatic, helical and
 * spherical joints on random parents, random placements and inertias; every body from 1 on
 * is 1-DOF except body 4 (spherical). */
static void make_tree(tree *t, int floating, unsigned seed)
{
    memset(t, 0, sizeof *t);
    t->n = 12;
    t->floating = floating;
    for (int i = 0; i < t->n; i++) {
        mbd_body_def *d = &t->def[i];
        *d = mbd_body_default();
        snprintf(t->names[i], sizeof t->names[i], "b%d", i);
        d->name = t->names[i];
        d->parent = i == 0 ? MBD_WORLD : tu_uniform_int(&seed, i);
        static const mbd_joint_type types[] = { MBD_JOINT_REVOLUTE, MBD_JOINT_PRISMATIC,
                                                MBD_JOINT_REVOLUTE, MBD_JOINT_HELICAL };
        d->joint = i == 0 ? (floating ? MBD_JOINT_FLOATING : MBD_JOINT_FIXED)
                 : i == 4 ? MBD_JOINT_SPHERICAL : types[i % 4];
        tu_uniform_vec(&seed, d->axis, 3, -1.0, 1.0);
        d->pitch = 0.05;
        tu_uniform_vec(&seed, d->pos, 3, -0.4, 0.4);
        tu_uniform_vec(&seed, d->tait_bryan, 3, -1.0, 1.0);
        d->mass = tu_uniform(&seed, 0.2, 3.0);
        tu_uniform_vec(&seed, d->com, 3, -0.2, 0.2);
        double a = tu_uniform(&seed, 0.01, 0.05), b = tu_uniform(&seed, 0.01, 0.05),
               c = tu_uniform(&seed, 0.01, 0.05);
        d->inertia[0] = b + c; d->inertia[4] = a + c; d->inertia[8] = a + b;
        d->inertia[1] = d->inertia[3] = 0.1 * a;
        if (i == 1 || i == 3 || i == 5)   /* rotors on a primary and two of its mimics */
            d->armature = 0.02 * i;
    }
}

/* the couplings of the tests: multipliers +-1, 1.06, -0.5, offsets 0 and 0.72; a mimic of a
 * mimic (7 -> 3 -> 1), a primary added after its mimic (2 -> 9), a prismatic following a
 * revolute (5 -> 1) */
static void add_mimics(tree *t)
{
    static const struct { int body, primary; double mult, off; } c[] = {
        { 3, 1, 1.06, 0.72 }, { 7, 3, -1.0, 0.0 }, { 2, 9, 1.0, 0.0 }, { 5, 1, -0.5, 0.0 },
        { 10, 6, -0.5, 0.72 },
    };
    for (size_t k = 0; k < sizeof c / sizeof c[0]; k++) {
        t->def[c[k].body].mimic_body = c[k].primary;
        t->def[c[k].body].mimic_multiplier = c[k].mult;
        t->def[c[k].body].mimic_offset = c[k].off;
    }
}

static mbd_model *build(const tree *t, int coupled)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    for (int i = 0; i < t->n; i++) {
        mbd_body_def d = t->def[i];
        if (!coupled)
            d.mimic_body = -1;
        TU_OK(mbd_model_add_body(m, &d, NULL));
    }
    TU_OK(mbd_model_finalize(m));
    return m;
}

/* G (nv x nr, row-major) and the offsets o, from the definitions and the full model's DOF
 * addresses: the reduced DOFs are the full ones of the bodies without mimic_body, in order */
static int coupling(const tree *t, const mbd_model *full, double *G, double *o)
{
    int nv = mbd_model_nv(full), red[MAXV], nr = 0;
    for (int i = 0; i < t->n; i++)
        for (int k = 0; k < mbd_body_dof_count(full, i); k++)
            red[mbd_body_dof_address(full, i) + k] = t->def[i].mimic_body < 0 ? nr++ : -1;
    memset(G, 0, (size_t)nv * nr * sizeof *G);
    memset(o, 0, (size_t)nv * sizeof *o);
    for (int i = 0; i < t->n; i++) {
        int v = mbd_body_dof_address(full, i);
        if (t->def[i].mimic_body < 0) {
            for (int k = 0; k < mbd_body_dof_count(full, i); k++)
                G[(size_t)(v + k) * nr + red[v + k]] = 1.0;
            continue;
        }
        /* follow the chain: q_i = a q_j + b */
        double a = 1.0, b = 0.0;
        int j = i;
        while (t->def[j].mimic_body >= 0) {
            b = b + a * t->def[j].mimic_offset;
            a = a * t->def[j].mimic_multiplier;
            j = t->def[j].mimic_body;
        }
        G[(size_t)v * nr + red[mbd_body_dof_address(full, j)]] = a;
        o[v] = b;
    }
    return nr;
}

/* y = G x (+ o) */
static void apply_G(const double *G, const double *o, int nv, int nr, const double *x, double *y)
{
    for (int k = 0; k < nv; k++) {
        double s = o ? o[k] : 0.0;
        for (int r = 0; r < nr; r++)
            s += G[(size_t)k * nr + r] * x[r];
        y[k] = s;
    }
}

/* y = G^T x */
static void apply_Gt(const double *G, int nv, int nr, const double *x, double *y)
{
    for (int r = 0; r < nr; r++) {
        double s = 0.0;
        for (int k = 0; k < nv; k++)
            s += G[(size_t)k * nr + r] * x[k];
        y[r] = s;
    }
}

/* ---- the projected reference --------------------------------------------------------------- */

static void check_tree(int floating, unsigned seed)
{
    tree t;
    make_tree(&t, floating, seed);
    add_mimics(&t);
    mbd_model *full = build(&t, 0), *red = build(&t, 1);
    int nv = mbd_model_nv(full);
    static double G[MAXV * MAXV], o[MAXV];
    int nr = coupling(&t, full, G, o);
    assert_int_equal(mbd_model_nv(red), nr);
    assert_int_equal(mbd_model_nq(red), nr);
    assert_int_equal(nr, nv - 5);
    /* names and addresses in reduced coordinates */
    for (int i = 0, r = 0; i < t.n; i++) {
        if (t.def[i].mimic_body >= 0) {
            assert_int_equal(mbd_body_dof_count(red, i), 0);
            continue;
        }
        assert_int_equal(mbd_body_dof_address(red, i), r);
        for (int k = 0; k < mbd_body_dof_count(red, i); k++, r++)
            assert_string_equal(mbd_model_dof_name(red, r),
                                mbd_model_dof_name(full, mbd_body_dof_address(full, i) + k));
    }
    assert_null(mbd_model_dof_name(red, nr));
    mbd_data *df = mbd_data_create(full), *dr = mbd_data_create(red);
    assert_non_null(df);
    assert_non_null(dr);
    char label[64];
    for (int trial = 0; trial < 8; trial++) {
        double q[MAXV], qd[MAXV], qdd[MAXV], qf[MAXV], qdf[MAXV], qddf[MAXV];
        double tf[MAXV], tr[MAXV], ref[MAXV], Mf[MAXV * MAXV], Mr[MAXV * MAXV], Mref[MAXV * MAXV];
        tu_uniform_vec(&seed, q, nr, -1.0, 1.0);
        tu_uniform_vec(&seed, qd, nr, -1.5, 1.5);
        tu_uniform_vec(&seed, qdd, nr, -2.0, 2.0);
        apply_G(G, o, nv, nr, q, qf);
        apply_G(G, NULL, nv, nr, qd, qdf);
        apply_G(G, NULL, nv, nr, qdd, qddf);
        mbd_load load = { .body = 8, .point_axes = MBD_AXES_BODY, .point = { 0.1, 0.0, 0.05 },
                          .vector_axes = MBD_AXES_WORLD, .force = { 1.0, -2.0, 3.0 },
                          .torque = { 0.3, 0.1, -0.2 } };
        int nl = trial % 2;

        /* inverse dynamics */
        TU_OK(mbd_inverse_dynamics(full, df, qf, qdf, qddf, &load, nl, tf));
        apply_Gt(G, nv, nr, tf, ref);
        TU_OK(mbd_inverse_dynamics(red, dr, q, qd, qdd, &load, nl, tr));
        snprintf(label, sizeof label, "ID = G^T ID_full%s", floating ? " floating" : "");
        TU_ASSERT_CLOSE(label, tr, ref, nr, 1e-12, 1e-300);
        /* the joint and base wrenches are the full model's */
        for (int i = 0; i < t.n; i++) {
            double wf[6], wr[6];
            TU_OK(mbd_joint_wrench(full, df, i, MBD_AXES_WORLD, NULL, wf));
            TU_OK(mbd_joint_wrench(red, dr, i, MBD_AXES_WORLD, NULL, wr));
            TU_ASSERT_CLOSE("joint wrenches", wr, wf, 6, 1e-12, 1e-300);
        }
        double bf[6], br[6];
        TU_OK(mbd_base_wrench(full, df, NULL, bf));
        TU_OK(mbd_base_wrench(red, dr, NULL, br));
        TU_ASSERT_CLOSE("base wrench", br, bf, 6, 1e-12, 1e-300);

        /* bias forces */
        TU_OK(mbd_bias_forces(full, df, qf, qdf, tf));
        apply_Gt(G, nv, nr, tf, ref);
        TU_OK(mbd_bias_forces(red, dr, q, qd, tr));
        TU_ASSERT_CLOSE("h = G^T h_full", tr, ref, nr, 1e-12, 1e-300);

        /* mass matrix: G^T M G */
        TU_OK(mbd_mass_matrix(full, df, qf, Mf));
        for (int a = 0; a < nr; a++)
            for (int b = 0; b < nr; b++) {
                double s = 0.0;
                for (int k = 0; k < nv; k++)
                    for (int l = 0; l < nv; l++)
                        s += G[(size_t)k * nr + a] * Mf[(size_t)k * nv + l] * G[(size_t)l * nr + b];
                Mref[a * nr + b] = s;
            }
        TU_OK(mbd_mass_matrix(red, dr, q, Mr));
        TU_ASSERT_CLOSE("M_r = G^T M G", Mr, Mref, nr * nr, 1e-12, 1e-300);
        for (int a = 0; a < nr; a++)
            for (int b = 0; b < a; b++)
                assert_true(Mr[a * nr + b] == Mr[b * nr + a]);

        /* forward dynamics inverts inverse dynamics */
        double back[MAXV], x[MAXV];
        TU_OK(mbd_inverse_dynamics(red, dr, q, qd, qdd, &load, nl, tr));
        TU_OK(mbd_forward_dynamics(red, dr, q, qd, tr, &load, nl, back));
        TU_ASSERT_CLOSE("FD(ID) = qdd", back, qdd, nr, 1e-10, 1.0);
        TU_OK(mbd_forward_dynamics_crba(red, dr, q, qd, tr, &load, nl, back));
        TU_ASSERT_CLOSE("FD_crba(ID) = qdd", back, qdd, nr, 1e-10, 1.0);
        memcpy(x, tr, sizeof x);   /* qdd written over tau */
        TU_OK(mbd_forward_dynamics(red, dr, q, qd, x, &load, nl, x));
        TU_ASSERT_CLOSE("FD(ID) = qdd in place", x, qdd, nr, 1e-10, 1.0);
        TU_OK(mbd_mass_factor(red, dr, q));
        TU_OK(mbd_mass_matrix(red, dr, q, Mr));
        tu_matvec(x, Mr, qdd, nr, nr);
        TU_OK(mbd_mass_solve(red, dr, x, 1));
        TU_ASSERT_CLOSE("mass_solve(M qdd) = qdd", x, qdd, nr, 1e-10, 1.0);

        /* kinematics, energies, momentum: the full model's at the expanded state */
        TU_OK(mbd_kinematics(full, df, qf, qdf, qddf));
        TU_OK(mbd_kinematics(red, dr, q, qd, qdd));
        for (int i = 0; i < t.n; i++) {
            double Rf[9], pf[3], Rr[9], pr[3], vf[6], vr[6], af[6], ar[6];
            TU_OK(mbd_body_pose(full, df, i, Rf, pf));
            TU_OK(mbd_body_pose(red, dr, i, Rr, pr));
            TU_ASSERT_CLOSE("poses", Rr, Rf, 9, 1e-14, 1.0);
            TU_ASSERT_CLOSE("positions", pr, pf, 3, 1e-14, 1.0);
            TU_OK(mbd_body_velocity(full, df, i, MBD_AXES_WORLD, vf));
            TU_OK(mbd_body_velocity(red, dr, i, MBD_AXES_WORLD, vr));
            TU_ASSERT_CLOSE("velocities", vr, vf, 6, 1e-13, 1.0);
            TU_OK(mbd_body_acceleration(full, df, i, MBD_AXES_BODY, af));
            TU_OK(mbd_body_acceleration(red, dr, i, MBD_AXES_BODY, ar));
            TU_ASSERT_CLOSE("accelerations", ar, af, 6, 1e-13, 1.0);
        }
        double Tf, Vf, Tr, Vr, hf[6], hr[6], cf[3], cr[3];
        TU_OK(mbd_energy(full, df, qf, qdf, &Tf, &Vf));
        TU_OK(mbd_energy(red, dr, q, qd, &Tr, &Vr));
        TU_ASSERT_CLOSE("kinetic energy", &Tr, &Tf, 1, 1e-13, 1e-300);
        TU_ASSERT_CLOSE("potential energy", &Vr, &Vf, 1, 1e-13, 1.0);
        /* and T = qd^T M_r qd / 2 */
        double Tm = 0.0;
        for (int a = 0; a < nr; a++)
            for (int b = 0; b < nr; b++)
                Tm += 0.5 * qd[a] * Mr[a * nr + b] * qd[b];
        TU_ASSERT_CLOSE("T = qd' M_r qd / 2", &Tr, &Tm, 1, 1e-12, 1e-300);
        TU_OK(mbd_momentum(full, df, qf, qdf, NULL, hf));
        TU_OK(mbd_momentum(red, dr, q, qd, NULL, hr));
        TU_ASSERT_CLOSE("momentum", hr, hf, 6, 1e-13, 1e-300);
        TU_OK(mbd_center_of_mass(full, df, qf, cf, NULL));
        TU_OK(mbd_center_of_mass(red, dr, q, cr, NULL));
        TU_ASSERT_CLOSE("centre of mass", cr, cf, 3, 1e-14, 1.0);
    }
    /* bad reduced inputs name the reduced index */
    double q[MAXV] = { 0 }, tau[MAXV];
    q[nr - 1] = NAN;
    assert_int_equal(mbd_inverse_dynamics(red, dr, q, NULL, NULL, NULL, 0, tau),
                     MBD_ERR_NONFINITE);
    char idx[16];
    snprintf(idx, sizeof idx, "q[%d]", nr - 1);
    assert_non_null(strstr(mbd_last_message(), idx));
    assert_int_equal(mbd_inverse_dynamics(red, df, q, NULL, NULL, NULL, 0, tau), MBD_ERR_MISUSE);
    mbd_data_free(df);
    mbd_data_free(dr);
    mbd_model_free(full);
    mbd_model_free(red);
}

static void test_projected_reference_fixed(void **state)
{
    (void)state;
    for (unsigned s = 1; s <= 3; s++)
        check_tree(0, 1000u * s + 7u);
}

static void test_projected_reference_floating(void **state)
{
    (void)state;
    for (unsigned s = 1; s <= 3; s++)
        check_tree(1, 2000u * s + 11u);
}

/* ---- configurations and simulation ------------------------------------------------------- */

/* The simulator runs in reduced coordinates; without damping or forces the energy stays. */
static void test_simulation_conserves_energy(void **state)
{
    (void)state;
    tree t;
    make_tree(&t, 0, 99u);
    add_mimics(&t);
    mbd_model *m = build(&t, 1);
    int n = mbd_model_nv(m);
    double q[MAXV], qd[MAXV], qn[MAXV], v[MAXV];
    TU_OK(mbd_neutral_configuration(m, q));
    for (int k = 0; k < n; k++)
        assert_true(q[k] == 0.0);
    unsigned seed = 5u;
    tu_uniform_vec(&seed, q, n, -0.5, 0.5);
    tu_uniform_vec(&seed, qd, n, -0.5, 0.5);
    TU_OK(mbd_integrate_configuration(m, q, qd, 0.1, qn));
    TU_OK(mbd_configuration_difference(m, q, qn, 0.1, v));
    TU_ASSERT_CLOSE("difference(integrate)", v, qd, n, 1e-14, 1.0);
    mbd_data *d = mbd_data_create(m);
    double T0, V0, T1, V1;
    TU_OK(mbd_energy(m, d, q, qd, &T0, &V0));
    mbd_sim_options so = mbd_sim_default_options();
    so.dt = 1e-3;
    mbd_sim *sim = mbd_sim_create(m, &so);
    assert_non_null(sim);
    double time = 0.0;
    TU_OK(mbd_sim_run(sim, &time, 0.2, q, qd));
    TU_OK(mbd_energy(m, d, q, qd, &T1, &V1));
    double e0 = T0 + V0, e1 = T1 + V1;
    TU_ASSERT_CLOSE("energy after 0.2 s of RK4", &e1, &e0, 1, 1e-7, 1.0);
    mbd_sim_free(sim);
    /* constraint sets and the toolkit's friction are not supported with couplings yet: a
       clear refusal, never a write past the reduced arrays */
    assert_null(mbd_constraints_create(m));
    assert_non_null(strstr(mbd_last_message(), "mimic"));
    double tf[MAXV];
    assert_int_equal(mbd_joint_friction(m, d, qd, NULL, tf), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "mbd_joint_friction: the model has mimic"));
    mbd_data_free(d);
    mbd_model_free(m);
}

/* ---- errors in the C API -------------------------------------------------------------------- */

static void test_bad_couplings(void **state)
{
    (void)state;
    tree t;
    make_tree(&t, 0, 3u);
    /* a cycle: 2 -> 3 -> 2 */
    t.def[2].mimic_body = 3;
    t.def[3].mimic_body = 2;
    mbd_model *m = mbd_model_create();
    for (int i = 0; i < t.n; i++)
        TU_OK(mbd_model_add_body(m, &t.def[i], NULL));
    assert_int_equal(mbd_model_finalize(m), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "cycle"));
    mbd_model_free(m);
    /* a primary without a 1-DOF joint (body 4 is spherical) */
    make_tree(&t, 0, 3u);
    t.def[6].mimic_body = 4;
    m = mbd_model_create();
    for (int i = 0; i < t.n; i++)
        TU_OK(mbd_model_add_body(m, &t.def[i], NULL));
    assert_int_equal(mbd_model_finalize(m), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "'b4'"));
    mbd_model_free(m);
    /* a primary that does not exist */
    make_tree(&t, 0, 3u);
    t.def[6].mimic_body = 40;
    m = mbd_model_create();
    for (int i = 0; i < t.n; i++)
        TU_OK(mbd_model_add_body(m, &t.def[i], NULL));
    assert_int_equal(mbd_model_finalize(m), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "'b6'"));
    mbd_model_free(m);
    /* a chain through a body whose primary does not exist */
    make_tree(&t, 0, 3u);
    t.def[6].mimic_body = 8;
    t.def[8].mimic_body = 40;
    m = mbd_model_create();
    for (int i = 0; i < t.n; i++)
        TU_OK(mbd_model_add_body(m, &t.def[i], NULL));
    assert_int_equal(mbd_model_finalize(m), MBD_ERR_ARGUMENT);
    assert_non_null(strstr(mbd_last_message(), "'b8'"));
    mbd_model_free(m);
    /* at add_body: a spherical mimic, itself, -2, a NaN multiplier */
    make_tree(&t, 0, 3u);
    m = mbd_model_create();
    for (int i = 0; i < 4; i++)
        TU_OK(mbd_model_add_body(m, &t.def[i], NULL));
    mbd_body_def d = t.def[4];
    d.mimic_body = 1;
    assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_ERR_ARGUMENT);
    d = t.def[5];
    d.mimic_body = 4;
    assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_ERR_ARGUMENT);
    d.mimic_body = -2;
    assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_ERR_ARGUMENT);
    d.mimic_body = 1;
    d.mimic_multiplier = NAN;
    assert_int_equal(mbd_model_add_body(m, &d, NULL), MBD_ERR_NONFINITE);
    assert_int_equal(mbd_model_body_count(m), 4);
    mbd_model_free(m);
}

/* ---- URDF ---------------------------------------------------------------------------------- */

static void urdf_path(char *out, size_t size, const char *name)
{
    const char *f = __FILE__, *slash = strrchr(f, '/');
    int n = slash ? (int)(slash - f + 1) : 0;
    snprintf(out, size, "%.*surdf/%s", n, f, name);
}

static int dof_of(const mbd_model *m, const char *name)
{
    for (int i = 0; i < mbd_model_nv(m); i++)
        if (strcmp(mbd_model_dof_name(m, i), name) == 0)
            return i;
    return -1;
}

/* the file's couplings, written out here: joint, primary, multiplier, offset */
static const struct { const char *joint, *primary; double mult, off; } gripper[] = {
    { "right_finger", "left_finger", 1.06, 0.72 },
    { "left_tip", "left_finger", -0.5, 0.0 },
    { "right_tip", "right_finger", -1.0, 0.0 },   /* a mimic of a mimic */
    { "wrist_pitch", "wrist_roll", 1.0, 0.72 },   /* the primary comes later in the file */
};

/* G from the table: reduced DOFs by name in the coupled model, full ones in the other */
static int gripper_coupling(const mbd_model *full, const mbd_model *red, double *G, double *o)
{
    int nv = mbd_model_nv(full), nr = mbd_model_nv(red);
    memset(G, 0, (size_t)nv * nr * sizeof *G);
    memset(o, 0, (size_t)nv * sizeof *o);
    for (int k = 0; k < nv; k++) {
        const char *name = mbd_model_dof_name(full, k);
        double a = 1.0, b = 0.0;
        for (int again = 1; again;) {
            again = 0;
            for (size_t c = 0; c < sizeof gripper / sizeof gripper[0]; c++)
                if (strcmp(name, gripper[c].joint) == 0) {
                    b += a * gripper[c].off;
                    a *= gripper[c].mult;
                    name = gripper[c].primary;
                    again = 1;
                }
        }
        int r = dof_of(red, name);
        assert_true(r >= 0);
        G[(size_t)k * nr + r] = a;
        o[k] = b;
    }
    return nr;
}

/* every body's point Jacobian in the reduced model against the full one's times G, and
 * J_r qd_r against the full model's J qd */
static void check_point_jacobians(const mbd_model *full, mbd_data *df, const mbd_model *red,
                                  mbd_data *dr, const double *G, int nv, int nr,
                                  const double *q, const double *qf, const double *qd,
                                  const double *qdf)
{
    static const double P[3] = { 0.03, -0.02, 0.05 };
    for (int b = 0; b < mbd_model_body_count(red); b++) {
        double Jr[6 * MAXV], Jf[6 * MAXV], JG[6 * MAXV], vr[6], vf[6];
        TU_OK(mbd_point_jacobian(red, dr, q, b, P, MBD_REF_LOCAL_WORLD_ALIGNED, Jr));
        TU_OK(mbd_point_jacobian(full, df, qf, b, P, MBD_REF_LOCAL_WORLD_ALIGNED, Jf));
        for (int row = 0; row < 6; row++) {
            vr[row] = vf[row] = 0.0;
            for (int c = 0; c < nr; c++) {
                double x = 0.0;
                for (int k = 0; k < nv; k++)
                    x += Jf[row * nv + k] * G[(size_t)k * nr + c];
                JG[row * nr + c] = x;
                vr[row] += Jr[row * nr + c] * qd[c];
            }
            for (int k = 0; k < nv; k++)
                vf[row] += Jf[row * nv + k] * qdf[k];
        }
        TU_ASSERT_CLOSE("URDF point J_r = J G", Jr, JG, 6 * nr, 1e-12, 1.0);
        TU_ASSERT_CLOSE("URDF J_r qd_r = J qd", vr, vf, 6, 1e-12, 1.0);
    }
}

static void check_gripper(int floating)
{
    char path[600];
    urdf_path(path, sizeof path, "mimic_gripper.urdf");
    mbd_urdf_options o = mbd_urdf_default_options();
    o.floating_base = floating;
    mbd_model *red, *full;
    assert_int_equal(mbd_urdf_load_file(path, &o, &red), MBD_WARNING);
    o.no_mimic = 1;
    assert_int_equal(mbd_urdf_load_file(path, &o, &full), MBD_WARNING);
    /* a warning per mimic joint in both modes */
    for (size_t c = 0; c < sizeof gripper / sizeof gripper[0]; c++) {
        char text[128];
        snprintf(text, sizeof text, "joint '%s' (line ", gripper[c].joint);
        assert_non_null(strstr(mbd_model_warnings(red), text));
        assert_non_null(strstr(mbd_model_warnings(full), text));
        snprintf(text, sizeof text, "coupled to joint '%s'", gripper[c].primary);
        assert_non_null(strstr(mbd_model_warnings(red), text));
        assert_int_equal(dof_of(red, gripper[c].joint), -1);
        assert_true(dof_of(full, gripper[c].joint) >= 0);
    }
    assert_non_null(strstr(mbd_model_warnings(full), "no_mimic"));
    assert_int_equal(mbd_model_warning_count(red), 4);
    int nv = mbd_model_nv(full);
    static double G[MAXV * MAXV], off[MAXV];
    int nr = gripper_coupling(full, red, G, off);
    assert_int_equal(nr, nv - 4);
    mbd_data *df = mbd_data_create(full), *dr = mbd_data_create(red);
    unsigned seed = 31u + (unsigned)floating;
    for (int trial = 0; trial < 10; trial++) {
        double q[MAXV], qd[MAXV], qdd[MAXV], qf[MAXV], qdf[MAXV], qddf[MAXV];
        double tf[MAXV], tr[MAXV], ref[MAXV], back[MAXV];
        tu_uniform_vec(&seed, q, nr, -1.0, 1.0);
        tu_uniform_vec(&seed, qd, nr, -1.0, 1.0);
        tu_uniform_vec(&seed, qdd, nr, -1.0, 1.0);
        apply_G(G, off, nv, nr, q, qf);
        apply_G(G, NULL, nv, nr, qd, qdf);
        apply_G(G, NULL, nv, nr, qdd, qddf);
        TU_OK(mbd_inverse_dynamics(full, df, qf, qdf, qddf, NULL, 0, tf));
        apply_Gt(G, nv, nr, tf, ref);
        TU_OK(mbd_inverse_dynamics(red, dr, q, qd, qdd, NULL, 0, tr));
        check_point_jacobians(full, df, red, dr, G, nv, nr, q, qf, qd, qdf);
        TU_ASSERT_CLOSE(floating ? "URDF ID = G^T ID_full floating" : "URDF ID = G^T ID_full",
                        tr, ref, nr, 1e-12, 1e-300);
        TU_OK(mbd_forward_dynamics(red, dr, q, qd, tr, NULL, 0, back));
        TU_ASSERT_CLOSE("URDF FD(ID)", back, qdd, nr, 1e-10, 1.0);
    }
    mbd_data_free(df);
    mbd_data_free(dr);
    mbd_model_free(full);
    mbd_model_free(red);
}

static void test_urdf_gripper(void **state)
{
    (void)state;
    check_gripper(0);
    check_gripper(1);
}

/* the loader refuses a missing primary, a cycle and a fixed joint's mimic, at the line */
static void test_urdf_bad_mimics(void **state)
{
    (void)state;
#define L(n) "<link name=\"" n "\"><inertial><mass value=\"1\"/>" \
    "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n"
#define J(n, t, p, c, extra) "<joint name=\"" n "\" type=\"" t "\"><parent link=\"" p "\"/>" \
    "<child link=\"" c "\"/>" extra "</joint>\n"
    static const struct { const char *xml, *where, *what; } cases[] = {
        { "<robot name=\"x\">\n" L("a") L("b") J("j", "revolute", "a", "b",
          "\n<mimic joint=\"ghost\"/>") "</robot>\n", "<string>:5:", "\"ghost\"" },
        { "<robot name=\"x\">\n" L("a") L("b") L("c")
          J("j1", "revolute", "a", "b", "<mimic joint=\"j2\"/>")
          J("j2", "revolute", "b", "c", "\n<mimic joint=\"j1\"/>") "</robot>\n",
          "<string>:", "cycle" },
        { "<robot name=\"x\">\n" L("a") L("b") L("c") J("j1", "revolute", "a", "b", "")
          J("j2", "fixed", "b", "c", "\n<mimic joint=\"j1\"/>") "</robot>\n",
          "<string>:7:", "revolute, continuous or prismatic" },
        { "<robot name=\"x\">\n" L("a") L("b") J("j1", "revolute", "a", "b",
          "\n<mimic joint=\"j1\"/>") "</robot>\n", "<string>:5:", "mimics itself" },
        { "<robot name=\"x\">\n" L("a") L("b") L("c") J("j1", "revolute", "a", "b", "")
          J("j2", "revolute", "b", "c", "\n<mimic joint=\"j1\" multiplier=\"nan\"/>")
          "</robot>\n", "<string>:7:", "multiplier" },
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        mbd_model *m = (mbd_model *)1;
        int rc = mbd_urdf_load_string(cases[k].xml, strlen(cases[k].xml), NULL, &m);
        const char *msg = mbd_last_message();
        if (rc != MBD_ERR_PARSE || !strstr(msg, cases[k].where) || !strstr(msg, cases[k].what))
            printf("case %zu: %s: %s\n", k, mbd_status_name(rc), msg);
        assert_int_equal(rc, MBD_ERR_PARSE);
        assert_null(m);
        assert_non_null(strstr(msg, cases[k].where));
        assert_non_null(strstr(msg, cases[k].what));
    }
    /* with no_mimic the cycle is no error: both joints are DOFs */
    mbd_urdf_options o = mbd_urdf_default_options();
    o.no_mimic = 1;
    mbd_model *m;
    assert_int_equal(mbd_urdf_load_string(cases[1].xml, strlen(cases[1].xml), &o, &m),
                     MBD_WARNING);
    assert_int_equal(mbd_model_nv(m), 2);
    assert_int_equal(mbd_model_warning_count(m), 2);
    mbd_model_free(m);
#undef L
#undef J
}

/* freeze_massless leaves coupled joints alone: a massless gripper finger that a mimic
 * follows stays a DOF (and its own massless tip does freeze) */
static void test_freeze_keeps_couplings(void **state)
{
    (void)state;
    const char *xml =
        "<robot name=\"g\">\n"
        "<link name=\"palm\"><inertial><mass value=\"1\"/>"
        "<inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\n"
        "<link name=\"a\"/><link name=\"b\"/><link name=\"tip\"/>\n"
        "<joint name=\"ja\" type=\"prismatic\"><parent link=\"palm\"/><child link=\"a\"/>"
        "<axis xyz=\"0 1 0\"/></joint>\n"
        "<joint name=\"jb\" type=\"prismatic\"><parent link=\"palm\"/><child link=\"b\"/>"
        "<axis xyz=\"0 -1 0\"/><mimic joint=\"ja\"/></joint>\n"
        "<joint name=\"jt\" type=\"revolute\"><parent link=\"a\"/><child link=\"tip\"/></joint>\n"
        "</robot>\n";
    mbd_urdf_options o = mbd_urdf_default_options();
    o.freeze_massless = 1;
    mbd_model *m;
    assert_int_equal(mbd_urdf_load_string(xml, strlen(xml), &o, &m), MBD_WARNING);
    assert_int_equal(mbd_model_nv(m), 1);
    assert_string_equal(mbd_model_dof_name(m, 0), "ja");
    assert_non_null(strstr(mbd_model_warnings(m), "joint 'jt' (line 6) frozen"));
    assert_null(strstr(mbd_model_warnings(m), "joint 'ja' (line 4) frozen"));
    assert_null(strstr(mbd_model_warnings(m), "joint 'jb' (line 5) frozen"));
    /* massless and coupled: singular, and the message says what to do */
    mbd_data *d = mbd_data_create(m);
    double q = 0.0, qd = 0.0, tau = 1.0, qdd;
    assert_int_equal(mbd_forward_dynamics(m, d, &q, &qd, &tau, NULL, 0, &qdd), MBD_ERR_SINGULAR);
    assert_non_null(strstr(mbd_last_message(), "DOF 'ja'"));
    assert_non_null(strstr(mbd_last_message(), "armature"));
    mbd_data_free(d);
    mbd_model_free(m);
    /* uncoupled, the massless sliders freeze too */
    o.no_mimic = 1;
    assert_int_equal(mbd_urdf_load_string(xml, strlen(xml), &o, &m), MBD_WARNING);
    assert_int_equal(mbd_model_nv(m), 0);
    mbd_model_free(m);
}

/* every allocation failure while loading a mimic model and making its workspace is reported
 * cleanly (the suite's ASan run finds leaks) */
static long alloc_budget;
static void *fail_alloc(size_t n, void *ctx) { (void)ctx; return alloc_budget-- > 0 ? malloc(n) : NULL; }
static void *fail_realloc(void *p, size_t n, void *ctx) { (void)ctx; return alloc_budget-- > 0 ? realloc(p, n) : NULL; }
static void fail_free(void *p, void *ctx) { (void)ctx; free(p); }

/* ---- the toolkit's Jacobians in reduced coordinates ----------------------------------------- */

/* the tree with a frame on a mimic body (7, a mimic of a mimic) and one on a primary (9) */
static mbd_model *build_with_frames(const tree *t, int coupled)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    for (int i = 0; i < t->n; i++) {
        mbd_body_def d = t->def[i];
        if (!coupled)
            d.mimic_body = -1;
        TU_OK(mbd_model_add_body(m, &d, NULL));
    }
    TU_OK(mbd_model_add_frame(m, 7, (double[3]){ 0.1, -0.2, 0.15 }, (double[3]){ 0.3, -0.5, 1.1 },
                              "tool", NULL));
    TU_OK(mbd_model_add_frame(m, 9, (double[3]){ -0.05, 0.1, 0.2 }, NULL, "sensor", NULL));
    TU_OK(mbd_model_finalize(m));
    return m;
}

/* J_r against the unreduced model's J G, v = J_r qd_r and a = J_r qdd_r + Jdot qd from
 * mbd_kinematics in the three conventions, Jdot qd and the classical bias equal to the full
 * model's at the expanded state, the CoM Jacobian likewise */
static void check_toolkit(int floating, unsigned seed)
{
    tree t;
    make_tree(&t, floating, seed);
    add_mimics(&t);
    mbd_model *full = build_with_frames(&t, 0), *red = build_with_frames(&t, 1);
    const int nv = mbd_model_nv(full);
    static double G[MAXV * MAXV], o[MAXV];
    const int nr = coupling(&t, full, G, o);
    mbd_data *df = mbd_data_create(full), *dr = mbd_data_create(red);
    assert_non_null(df);
    assert_non_null(dr);
    static const mbd_reference_frame refs[3] = { MBD_REF_WORLD, MBD_REF_LOCAL,
                                                 MBD_REF_LOCAL_WORLD_ALIGNED };
    for (int trial = 0; trial < 6; trial++) {
        double q[MAXV], qd[MAXV], qdd[MAXV], qf[MAXV], qdf[MAXV];
        tu_uniform_vec(&seed, q, nr, -1.0, 1.0);
        tu_uniform_vec(&seed, qd, nr, -1.5, 1.5);
        tu_uniform_vec(&seed, qdd, nr, -2.0, 2.0);
        apply_G(G, o, nv, nr, q, qf);
        apply_G(G, NULL, nv, nr, qd, qdf);
        for (int frame = 0; frame < 2; frame++)
            for (int r = 0; r < 3; r++) {
                double Jr[6 * MAXV], Jf[6 * MAXV], JG[6 * MAXV];
                TU_OK(mbd_frame_jacobian(red, dr, q, frame, refs[r], Jr));
                TU_OK(mbd_frame_jacobian(full, df, qf, frame, refs[r], Jf));
                for (int row = 0; row < 6; row++)
                    for (int c = 0; c < nr; c++) {
                        double x = 0.0;
                        for (int k = 0; k < nv; k++)
                            x += Jf[row * nv + k] * G[(size_t)k * nr + c];
                        JG[row * nr + c] = x;
                    }
                TU_ASSERT_CLOSE("J_r = J G", Jr, JG, 6 * nr, 1e-12, 1.0);
                /* the same through q = NULL, the workspace's configuration */
                double Jn[6 * MAXV];
                TU_OK(mbd_frame_jacobian(red, dr, NULL, frame, refs[r], Jn));
                TU_ASSERT_CLOSE("J_r (q NULL)", Jn, Jr, 6 * nr, 1e-15, 1.0);
                double jd[6], v[6], jdf[6], vf[6];
                TU_OK(mbd_frame_jacobian_dot_qd(red, dr, q, qd, frame, refs[r], jd, v));
                TU_OK(mbd_frame_jacobian_dot_qd(full, df, qf, qdf, frame, refs[r], jdf, vf));
                TU_ASSERT_CLOSE("Jdot qd = full Jdot G qd", jd, jdf, 6, 1e-12, 1.0);
                /* the identities against the recursion */
                double vj[6], aj[6], vk[6], ak[6];
                for (int row = 0; row < 6; row++) {
                    vj[row] = aj[row] = 0.0;
                    for (int c = 0; c < nr; c++) {
                        vj[row] += Jr[row * nr + c] * qd[c];
                        aj[row] += Jr[row * nr + c] * qdd[c];
                    }
                    aj[row] += jd[row];
                }
                TU_ASSERT_CLOSE("J_r qd_r = v", vj, v, 6, 1e-12, 1.0);
                TU_OK(mbd_kinematics(red, dr, q, qd, qdd));
                TU_OK(mbd_frame_velocity(red, dr, frame, refs[r], vk));
                TU_OK(mbd_frame_acceleration(red, dr, frame, refs[r], ak));
                TU_ASSERT_CLOSE("v_frame = J_r qd_r", vj, vk, 6, 1e-12, 1.0);
                TU_ASSERT_CLOSE("a_frame = J_r qdd_r + Jdot qd", aj, ak, 6, 1e-12, 1.0);
            }
        double b[6], bf[6];
        TU_OK(mbd_frame_classical_bias(red, dr, q, qd, 0, MBD_AXES_WORLD, b));
        TU_OK(mbd_frame_classical_bias(full, df, qf, qdf, 0, MBD_AXES_WORLD, bf));
        TU_ASSERT_CLOSE("classical bias", b, bf, 6, 1e-12, 1.0);
        double pj[6 * MAXV], pjf[6 * MAXV], pjg[6 * MAXV];
        TU_OK(mbd_point_jacobian(red, dr, q, 10, (double[3]){ 0.2, 0.0, -0.1 }, MBD_REF_WORLD, pj));
        TU_OK(mbd_point_jacobian(full, df, qf, 10, (double[3]){ 0.2, 0.0, -0.1 }, MBD_REF_WORLD,
                                 pjf));
        memset(pjg, 0, sizeof pjg);
        for (int row = 0; row < 6; row++)
            for (int c = 0; c < nr; c++)
                for (int k = 0; k < nv; k++)
                    pjg[row * nr + c] += pjf[row * nv + k] * G[(size_t)k * nr + c];
        TU_ASSERT_CLOSE("point J_r = J G", pj, pjg, 6 * nr, 1e-12, 1.0);
        double com[3], comf[3], Jc[3 * MAXV], Jcf[3 * MAXV], JcG[3 * MAXV], vc[3], vcf[3];
        TU_OK(mbd_center_of_mass_jacobian(red, dr, q, com, Jc));
        TU_OK(mbd_center_of_mass_jacobian(full, df, qf, comf, Jcf));
        TU_ASSERT_CLOSE("CoM", com, comf, 3, 1e-14, 1.0);
        for (int row = 0; row < 3; row++) {
            vc[row] = vcf[row] = 0.0;
            for (int c = 0; c < nr; c++) {
                double x = 0.0;
                for (int k = 0; k < nv; k++)
                    x += Jcf[row * nv + k] * G[(size_t)k * nr + c];
                JcG[row * nr + c] = x;
                vc[row] += Jc[row * nr + c] * qd[c];
            }
            for (int k = 0; k < nv; k++)
                vcf[row] += Jcf[row * nv + k] * qdf[k];
        }
        TU_ASSERT_CLOSE("CoM J_r = J G", Jc, JcG, 3 * nr, 1e-12, 1.0);
        TU_ASSERT_CLOSE("CoM velocity", vc, vcf, 3, 1e-12, 1.0);
    }
    /* the reduced sizes: a bad q is named, nothing is written past n_r columns */
    double big[6 * MAXV + 1];
    big[6 * nr] = 12345.0;
    double qbad[MAXV] = { 0 };
    qbad[nr - 1] = NAN;
    assert_int_equal(mbd_frame_jacobian(red, dr, qbad, 0, MBD_REF_WORLD, big), MBD_ERR_NONFINITE);
    assert_non_null(strstr(mbd_last_message(), "mbd_frame_jacobian: q["));
    qbad[nr - 1] = 0.0;
    TU_OK(mbd_frame_jacobian(red, dr, qbad, 0, MBD_REF_WORLD, big));
    assert_true(big[6 * nr] == 12345.0);
    mbd_data_free(df);
    mbd_data_free(dr);
    mbd_model_free(full);
    mbd_model_free(red);
}

static void test_toolkit_jacobians(void **state)
{
    (void)state;
    check_toolkit(0, 71u);
    check_toolkit(1, 72u);
}

static void test_allocation_failures(void **state)
{
    (void)state;
    char path[600];
    urdf_path(path, sizeof path, "mimic_gripper.urdf");
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char xml[1 << 16];
    size_t len = fread(xml, 1, sizeof xml - 1, f);
    fclose(f);
    mbd_allocator a = { fail_alloc, fail_realloc, fail_free, NULL };
    int ok = 0;
    for (long budget = 0; budget < 100000 && !ok; budget++) {
        alloc_budget = budget;
        mbd_set_allocator(&a);
        mbd_model *m = (mbd_model *)1;
        int rc = mbd_urdf_load_string(xml, len, NULL, &m);
        if (rc >= 0) {
            mbd_data *d = mbd_data_create(m);
            if (d) {
                ok = 1;
                mbd_data_free(d);
            } else {
                assert_non_null(strstr(mbd_last_message(), "out of memory"));
            }
            mbd_model_free(m);
        } else {
            if (rc != MBD_ERR_NOMEM)
                printf("budget %ld: %s: %s\n", budget, mbd_status_name(rc), mbd_last_message());
            assert_int_equal(rc, MBD_ERR_NOMEM);
            assert_null(m);
        }
        mbd_set_allocator(NULL);
    }
    assert_true(ok);
}

/* ---- the example of docs/api.md, "Mimic joints", as written there ------------------------ */

static void test_api_example(void **state)
{
    (void)state;
    mbd_model *m = mbd_model_create();
    mbd_body_def palm = mbd_body_default();
    palm.name = "palm"; palm.mass = 0.5;
    palm.inertia[0] = palm.inertia[4] = palm.inertia[8] = 1e-3;
    mbd_model_add_body(m, &palm, NULL);                       /* body 0, fixed */
    mbd_body_def left = palm, right = palm;
    left.name = "left"; left.parent = 0; left.joint = MBD_JOINT_PRISMATIC;
    left.axis[0] = 0; left.axis[1] = 1; left.axis[2] = 0; left.mass = 0.05;
    mbd_model_add_body(m, &left, NULL);                       /* body 1: the driven finger */
    right.name = "right"; right.parent = 0; right.joint = MBD_JOINT_PRISMATIC;
    right.axis[0] = 0; right.axis[1] = -1; right.axis[2] = 0; right.mass = 0.05;
    right.mimic_body = 1; right.mimic_multiplier = 1.0; right.mimic_offset = 0.0;
    mbd_model_add_body(m, &right, NULL);                      /* body 2 follows it */
    mbd_model_finalize(m);                                    /* nv = 1: "left" */

    assert_int_equal(mbd_model_nv(m), 1);
    assert_string_equal(mbd_model_dof_name(m, 0), "left");
    /* closing both fingers at 1 m/s^2 against no gravity along y takes both masses */
    mbd_data *d = mbd_data_create(m);
    double q = 0.01, qd = 0.0, qdd = 1.0, tau, M;
    TU_OK(mbd_inverse_dynamics(m, d, &q, &qd, &qdd, NULL, 0, &tau));
    TU_OK(mbd_mass_matrix(m, d, &q, &M));
    assert_true(fabs(M - 0.1) < 1e-15);
    assert_true(fabs(tau - 0.1) < 1e-15);
    mbd_data_free(d);
    mbd_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_projected_reference_fixed),
        cmocka_unit_test(test_projected_reference_floating),
        cmocka_unit_test(test_simulation_conserves_energy),
        cmocka_unit_test(test_bad_couplings),
        cmocka_unit_test(test_urdf_gripper),
        cmocka_unit_test(test_toolkit_jacobians),
        cmocka_unit_test(test_urdf_bad_mimics),
        cmocka_unit_test(test_api_example),
        cmocka_unit_test(test_freeze_keeps_couplings),
        cmocka_unit_test(test_allocation_failures),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
