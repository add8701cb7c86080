/*
 * cref.c - the Python tests' reference: the same library called from C, every result
 * printed exactly (%a, which Python's float.fromhex reads back bit for bit).
 *
 * usage: cref MODEL < commands
 *   MODEL: hdrive | arm7 | chain:N:TYPE | tree:N:SEED:MASK:FLOATING | urdf:FLOATING:MERGE:PATH
 * Each input line is a command and its numbers (any strtod format, hex floats included);
 * each output line is the results, or "ERR NAME" when the library returned an error.
 *   defs                                  gravity, then one line per body: its definition
 *   id q qd qdd LOADS                     tau          (LOADS: n, then n times
 *   bias q qd                             h             body pa p3 va f3 t3)
 *   mass q                                M
 *   aba q qd tau LOADS / crba ...         qdd
 *   jw body axes haspoint p3 q qd qdd LOADS      joint wrench (after inverse dynamics)
 *   bw haspoint p3 q qd qdd LOADS                base wrench
 *   kin body axes pt3 q qd qdd            R p v a (body) and position, velocity, acceleration
 *                                         of the point pt
 *   energy q qd                           kinetic potential
 *   com q                                 c mass
 *   mom haspoint p3 q qd                  momentum
 *   neutral / integ q v dt / diff q0 q1 dt
 *   sim integrator dt t_end kp kd q qd    t q qd steps; control tau_i = -kp q_i - kd qd_i
 *   cons solver nprescribed dofs... nloops (a pa3 ta3 b pb3 tb3 rows)... t q qd tau
 *                                         qdd lambda
 *   idd q qd qdd LOADS                    dtau_dq dtau_dqd            (mbd_derivatives.h)
 *   bwd q qd qdd LOADS                    dw_dq dw_dqd
 *   ldd q LOADS                           dtau_dload dw_dload
 *   fdd q qd tau LOADS                    qdd dqdd_dq dqdd_dqd dqdd_dtau
 *   reg q qd qdd                          Y Y_base
 *   params                                pi
 *   withp pi q qd qdd                     the new model's pi, then its tau
 *   basep rows cols tol W                 rank independent K
 *   ident rows cols W y                   rank independent beta pi and the report
 *   identw rows cols prior_std W y weights pi_prior    the same with weights and a prior
 *   fjac frame q qd qdd                   per convention J jdot_qd velocity, then R p,  (toolkit)
 *                                         bias (world, body), after kinematics velocity and
 *                                         acceleration per convention, classical (world, body)
 *   pjac body pt3 q qd                    per convention J jdot_qd velocity
 *   comj q                                com Jc
 *   fric PARAMS q qd qdd                  tau_friction after inverse dynamics (PARAMS: nbody
 *                                         times viscous coulomb v_s mu r L)
 *   fdfric PARAMS q qd tau                qdd with friction
 *   nload body L q qd qdd                 normal load of body's joint after inverse dynamics
 *   act ACT tau qd                        per DOF motor_torque current voltage power
 *                                         copper_loss, then the reflected inertias (ACT: nv
 *                                         times n k_t R J count)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mbd.h>
#include <mbd_derivatives.h>
#include <mbd_toolkit.h>

#include "hdrive/hdrive.h"
#include "models/models.h"

static char *cursor;

static double num(void)
{
    char *end;
    double x = strtod(cursor, &end);
    if (end == cursor) {
        fprintf(stderr, "cref: expected a number at '%.20s'\n", cursor);
        exit(2);
    }
    cursor = end;
    return x;
}

static void nums(double *x, int n)
{
    for (int i = 0; i < n; i++)
        x[i] = num();
}

static int loads_read(mbd_load *L, int max)
{
    int n = (int)num();
    if (n > max) {
        fprintf(stderr, "cref: too many loads\n");
        exit(2);
    }
    for (int i = 0; i < n; i++) {
        memset(&L[i], 0, sizeof L[i]);
        L[i].body = (int)num();
        L[i].point_axes = (mbd_axes)(int)num();
        nums(L[i].point, 3);
        L[i].vector_axes = (mbd_axes)(int)num();
        nums(L[i].force, 3);
        nums(L[i].torque, 3);
    }
    return n;
}

static void print(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        printf(i ? " %a" : "%a", x[i]);
}

static int check(int st)
{
    if (st < 0) {
        printf("ERR %s\n", mbd_status_name(st));
        return 1;
    }
    return 0;
}

typedef struct pd {
    int nv;
    double kp, kd;
} pd;

static int pd_control(void *user, double t, const double *q, const double *qd, double *tau,
                      mbd_load *loads, int *nloads)
{
    (void)t;
    (void)loads;
    (void)nloads;
    const pd *c = user;
    for (int i = 0; i < c->nv; i++)
        tau[i] = -c->kp * q[i] - c->kd * qd[i];
    return 0;
}

static mbd_model *load_model(const char *spec)
{
    mbd_model *m = NULL;
    int st = MBD_ERR_ARGUMENT;
    if (strcmp(spec, "hdrive") == 0) {
        hdrive_params p;
        hdrive_default_params(&p);
        st = hdrive_build_model(&p, &m);
    } else if (strcmp(spec, "arm7") == 0) {
        st = models_arm7(&m);
    } else if (strncmp(spec, "chain:", 6) == 0) {
        int n, type;
        if (sscanf(spec + 6, "%d:%d", &n, &type) == 2)
            st = models_chain(n, (mbd_joint_type)type, &m);
    } else if (strncmp(spec, "tree:", 5) == 0) {
        int n, mask, fb;
        unsigned seed;
        if (sscanf(spec + 5, "%d:%u:%d:%d", &n, &seed, &mask, &fb) == 4)
            st = models_random_tree(n, seed, mask, fb, &m);
    } else if (strncmp(spec, "urdf:", 5) == 0) {
        /* urdf:FLOATING:MERGE:PATH */
        int fb, merge, used = 0;
        if (sscanf(spec + 5, "%d:%d:%n", &fb, &merge, &used) == 2 && used > 0) {
            mbd_urdf_options o = mbd_urdf_default_options();
            o.floating_base = fb;
            o.merge_fixed = merge;
            st = mbd_urdf_load_file(spec + 5 + used, &o, &m);
        }
    }
    if (st < 0 || !m) {
        fprintf(stderr, "cref: model '%s': %s: %s\n", spec, mbd_status_name(st),
                mbd_last_message());
        exit(2);
    }
    return m;
}

/* The model built again from its own stored definitions until they repeat, as the Python
 * tests build it from the definitions printed by "defs": both sides then hold the same
 * model bit for bit (a definition read back can differ in the last bit from the one first
 * given: an axis normalised once more). */
static mbd_model *rebuild_once(mbd_model *m)
{
    mbd_model *r = mbd_model_create();
    double g[3];
    mbd_model_gravity(m, g);
    if (!r || mbd_model_set_gravity(r, g) < 0)
        exit(2);
    for (int b = 0; b < mbd_model_body_count(m); b++) {
        mbd_body_def def;
        if (mbd_body_def_get(m, b, &def) < 0 || mbd_model_add_body(r, &def, NULL) < 0)
            exit(2);
    }
    if (mbd_model_finalize(r) < 0)
        exit(2);
    return r;
}

static int same_defs(const mbd_model *a, const mbd_model *b)
{
    for (int i = 0; i < mbd_model_body_count(a); i++) {
        mbd_body_def da, db;
        mbd_body_def_get(a, i, &da);
        mbd_body_def_get(b, i, &db);
        if (memcmp(da.axis, db.axis, sizeof da.axis) != 0)
            return 0;
    }
    return 1;
}

static mbd_model *rebuild(mbd_model *m)
{
    for (;;) {
        mbd_model *r = rebuild_once(m);
        const int done = same_defs(m, r);
        mbd_model_free(m);
        if (done)
            return r;
        m = r;
    }
}

/* The commands of mbd_derivatives.h and mbd_toolkit.h: 0 if cmd is not one of them, 1 when
 * the results are printed (the caller ends the line), 2 after an "ERR" line. */
static int extra_command(const char *cmd, mbd_model *m, mbd_data *d)
{
    const int nq = mbd_model_nq(m), nv = mbd_model_nv(m), nb = mbd_model_body_count(m);
    mbd_load loads[64];
    static double q[4096], qd[4096], x[4096];
    static double r[1 << 18];
    double *r2 = r + (1 << 16), *r3 = r + (2 << 16), *r4 = r + (3 << 16);
    const int np = 10 * nb;
    int st, nl;
    if (strcmp(cmd, "idd") == 0 || strcmp(cmd, "bwd") == 0) {
        nums(q, nq), nums(qd, nv), nums(x, nv);
        nl = loads_read(loads, 64);
        const int rows = cmd[0] == 'i' ? nv : 6;
        st = cmd[0] == 'i' ? mbd_inverse_dynamics_derivatives(m, d, q, qd, x, loads, nl, r, r2)
                           : mbd_base_wrench_derivatives(m, d, q, qd, x, loads, nl, r, r2);
        if (check(st))
            return 2;
        print(r, rows * nv), printf(" "), print(r2, rows * nv);
    } else if (strcmp(cmd, "ldd") == 0) {
        nums(q, nq);
        nl = loads_read(loads, 64);
        if (check(mbd_load_derivatives(m, d, q, loads, nl, r, r2)))
            return 2;
        print(r, nv * 6 * nl), printf(" "), print(r2, 36 * nl);
    } else if (strcmp(cmd, "fdd") == 0) {
        nums(q, nq), nums(qd, nv), nums(x, nv);
        nl = loads_read(loads, 64);
        double *qdd = r4 + (1 << 15);
        if (check(mbd_forward_dynamics_derivatives(m, d, q, qd, x, loads, nl, qdd, r, r2, r3)))
            return 2;
        print(qdd, nv), printf(" "), print(r, nv * nv), printf(" "), print(r2, nv * nv);
        printf(" "), print(r3, nv * nv);
    } else if (strcmp(cmd, "reg") == 0) {
        nums(q, nq), nums(qd, nv), nums(x, nv);
        if (check(mbd_regressor(m, d, q, qd, x, r, r2)))
            return 2;
        print(r, nv * np), printf(" "), print(r2, 6 * np);
    } else if (strcmp(cmd, "params") == 0) {
        if (check(mbd_model_parameters(m, r)))
            return 2;
        print(r, np);
    } else if (strcmp(cmd, "withp") == 0) {
        nums(x, np), nums(q, nq), nums(qd, nv);
        double qdd[4096];
        nums(qdd, nv);
        mbd_model *m2 = NULL;
        if (check(mbd_model_with_parameters(m, x, &m2)))
            return 2;
        mbd_data *d2 = mbd_data_create(m2);
        st = d2 ? mbd_model_parameters(m2, r) : MBD_ERR_NOMEM;
        if (st >= 0)
            st = mbd_inverse_dynamics(m2, d2, q, qd, qdd, NULL, 0, r2);
        mbd_data_free(d2);
        mbd_model_free(m2);
        if (check(st))
            return 2;
        print(r, np), printf(" "), print(r2, nv);
    } else if (strcmp(cmd, "basep") == 0 || strcmp(cmd, "ident") == 0 ||
               strcmp(cmd, "identw") == 0) {
        const int rows = (int)num(), cols = (int)num(), weighted = cmd[5] == 'w';
        const double tol = cmd[0] == 'b' ? num() : 0.0;
        const double prior_std = weighted ? num() : 0.0;
        double *W = malloc((size_t)rows * (size_t)cols * sizeof *W);
        double *y = malloc((size_t)rows * sizeof *y);
        double *wts = malloc((size_t)rows * sizeof *wts), prior[4096];
        int ind[4096], rank = 0;
        nums(W, rows * cols);
        if (cmd[0] == 'i')
            nums(y, rows);
        if (weighted)
            nums(wts, rows), nums(prior, cols);
        st = mbd_base_parameters(W, rows, cols, tol, &rank, ind, r);
        double ranks = rank, indd[4096];
        for (int i = 0; i < rank; i++)
            indd[i] = ind[i];
        if (st >= 0 && cmd[0] == 'b') {
            print(&ranks, 1), printf(" "), print(indd, rank), printf(" "), print(r, rank * cols);
        } else if (st >= 0) {
            double sd[4096];
            mbd_identification rep;
            memset(&rep, 0, sizeof rep);
            rep.std_dev = sd;
            rep.prior_std = prior_std;
            st = mbd_identify(W, y, weighted ? wts : NULL, rows, cols, r, ind, rank,
                              weighted ? prior : NULL, r2,
                              cols % 10 == 0 ? r3 : NULL, &rep);
            if (st >= 0) {
                double f[8] = {rep.rank, rep.condition, rep.residual_rms, rep.physical,
                               rep.min_eigenvalue, rep.worst_body, rep.iterations,
                               rep.base_mismatch};
                print(&ranks, 1), printf(" "), print(indd, rank), printf(" "), print(r2, rank);
                printf(" "), print(r3, cols % 10 == 0 ? cols : 0), printf(" "), print(f, 8);
                printf(" "), print(sd, rank);
            }
        }
        free(W), free(y), free(wts);
        if (check(st))
            return 2;
    } else if (strcmp(cmd, "fjac") == 0 || strcmp(cmd, "pjac") == 0) {
        const int frame_cmd = cmd[0] == 'f';
        const int id = (int)num();
        double pt[3] = {0, 0, 0};
        if (!frame_cmd)
            nums(pt, 3);
        nums(q, nq), nums(qd, nv);
        if (frame_cmd)
            nums(x, nv);
        double *o = r;
        for (int ref = 0; ref < 3; ref++) {
            mbd_reference_frame rf = (mbd_reference_frame)ref;
            st = frame_cmd ? mbd_frame_jacobian(m, d, q, id, rf, o)
                           : mbd_point_jacobian(m, d, q, id, pt, rf, o);
            if (st >= 0)
                st = frame_cmd ? mbd_frame_jacobian_dot_qd(m, d, q, qd, id, rf, o + 6 * nv,
                                                           o + 6 * nv + 6)
                               : mbd_point_jacobian_dot_qd(m, d, q, qd, id, pt, rf,
                                                           o + 6 * nv, o + 6 * nv + 6);
            if (check(st))
                return 2;
            o += 6 * nv + 12;
        }
        if (frame_cmd) {
            if (check(mbd_kinematics(m, d, q, qd, x)) ||
                check(mbd_frame_pose(m, d, id, o, o + 9)) ||
                check(mbd_frame_classical_bias(m, d, q, qd, id, MBD_AXES_WORLD, o + 12)) ||
                check(mbd_frame_classical_bias(m, d, q, qd, id, MBD_AXES_BODY, o + 18)) ||
                check(mbd_kinematics(m, d, q, qd, x)))
                return 2;
            o += 24;
            for (int ref = 0; ref < 3; ref++, o += 12)
                if (check(mbd_frame_velocity(m, d, id, (mbd_reference_frame)ref, o)) ||
                    check(mbd_frame_acceleration(m, d, id, (mbd_reference_frame)ref, o + 6)))
                    return 2;
            if (check(mbd_frame_classical_acceleration(m, d, id, MBD_AXES_WORLD, o)) ||
                check(mbd_frame_classical_acceleration(m, d, id, MBD_AXES_BODY, o + 6)))
                return 2;
            o += 12;
        }
        print(r, (int)(o - r));
    } else if (strcmp(cmd, "comj") == 0) {
        nums(q, nq);
        if (check(mbd_center_of_mass_jacobian(m, d, q, r, r + 3)))
            return 2;
        print(r, 3 + 3 * nv);
    } else if (strcmp(cmd, "fric") == 0 || strcmp(cmd, "fdfric") == 0) {
        mbd_friction_params P[512];
        for (int b = 0; b < nb; b++) {
            P[b].viscous = num(), P[b].coulomb = num(), P[b].smoothing_velocity = num();
            P[b].load_coefficient = num(), P[b].bearing_radius = num(), P[b].moment_arm = num();
        }
        nums(q, nq), nums(qd, nv), nums(x, nv);
        if (cmd[0] == 'f' && cmd[1] == 'r') {
            st = mbd_inverse_dynamics(m, d, q, qd, x, NULL, 0, r2);
            if (st >= 0)
                st = mbd_joint_friction(m, d, qd, P, r);
        } else {
            st = mbd_forward_dynamics_friction(m, d, q, qd, x, NULL, 0, P, r);
        }
        if (check(st))
            return 2;
        print(r, nv);
    } else if (strcmp(cmd, "nload") == 0) {
        const int body = (int)num();
        mbd_friction_params P;
        memset(&P, 0, sizeof P);
        P.moment_arm = num();
        nums(q, nq), nums(qd, nv), nums(x, nv);
        st = mbd_inverse_dynamics(m, d, q, qd, x, NULL, 0, r2);
        if (st >= 0)
            st = mbd_joint_normal_load(m, d, body, &P, r);
        if (check(st))
            return 2;
        print(r, 1);
    } else if (strcmp(cmd, "act") == 0) {
        mbd_actuator A[512];
        mbd_actuator_output out[512];
        for (int i = 0; i < nv; i++) {
            A[i].gear_ratio = num(), A[i].motor_constant = num(), A[i].resistance = num();
            A[i].rotor_inertia = num(), A[i].count = (int)num();
        }
        nums(x, nv), nums(qd, nv);
        if (check(mbd_actuator_outputs(m, A, x, qd, out)))
            return 2;
        for (int i = 0; i < nv; i++) {
            double f[5] = {out[i].motor_torque, out[i].current, out[i].voltage, out[i].power,
                           out[i].copper_loss};
            print(f, 5), printf(" ");
        }
        for (int i = 0; i < nv; i++)
            r[i] = mbd_actuator_reflected_inertia(&A[i]);
        print(r, nv);
    } else {
        return 0;
    }
    return 1;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: cref MODEL < commands\n");
        return 2;
    }
    /* URDF models are compared as loaded (Python loads the same file) */
    mbd_model *m = load_model(argv[1]);
    if (strncmp(argv[1], "urdf:", 5) != 0)
        m = rebuild(m);
    mbd_data *d = mbd_data_create(m);
    const int nq = mbd_model_nq(m), nv = mbd_model_nv(m), nb = mbd_model_body_count(m);
    const size_t big = (size_t)(nq + nv) * (size_t)(nq + nv) + 64;
    double *q = calloc(big, sizeof *q), *qd = calloc(big, sizeof *q);
    double *x = calloc(big, sizeof *q), *r = calloc(big, sizeof *q);
    mbd_load loads[64];
    static char line[1 << 20];
    if (!d || !q || !qd || !x || !r)
        return 2;
    while (fgets(line, sizeof line, stdin)) {
        char cmd[32];
        int used = 0, extra;
        if (sscanf(line, "%31s%n", cmd, &used) != 1)
            continue;
        cursor = line + used;
        if (strcmp(cmd, "defs") == 0) {
            double g[3];
            mbd_model_gravity(m, g);
            print(g, 3);
            printf("\n");
            for (int b = 0; b < nb; b++) {
                mbd_body_def def;
                mbd_body_def_get(m, b, &def);
                printf("%s %s %d %d ", def.name, def.joint_name ? def.joint_name : "-",
                       def.parent, (int)def.joint);
                double v[40];
                int n = 0;
                memcpy(v + n, def.axis, sizeof def.axis), n += 3;
                v[n++] = def.pitch;
                memcpy(v + n, def.pos, sizeof def.pos), n += 3;
                memcpy(v + n, def.tait_bryan, sizeof def.tait_bryan), n += 3;
                v[n++] = def.mass;
                memcpy(v + n, def.com, sizeof def.com), n += 3;
                memcpy(v + n, def.inertia, sizeof def.inertia), n += 9;
                v[n++] = def.has_limits;
                v[n++] = def.lower, v[n++] = def.upper, v[n++] = def.effort;
                v[n++] = def.velocity, v[n++] = def.damping, v[n++] = def.friction;
                print(v, n);
                printf("\n");
            }
        } else if (strcmp(cmd, "id") == 0) {
            nums(q, nq), nums(qd, nv), nums(x, nv);
            int nl = loads_read(loads, 64);
            if (check(mbd_inverse_dynamics(m, d, q, qd, x, loads, nl, r)))
                continue;
            print(r, nv);
        } else if (strcmp(cmd, "bias") == 0) {
            nums(q, nq), nums(qd, nv);
            if (check(mbd_bias_forces(m, d, q, qd, r)))
                continue;
            print(r, nv);
        } else if (strcmp(cmd, "mass") == 0) {
            nums(q, nq);
            if (check(mbd_mass_matrix(m, d, q, r)))
                continue;
            print(r, nv * nv);
        } else if (strcmp(cmd, "aba") == 0 || strcmp(cmd, "crba") == 0) {
            nums(q, nq), nums(qd, nv), nums(x, nv);
            int nl = loads_read(loads, 64);
            int st = cmd[0] == 'a' ? mbd_forward_dynamics(m, d, q, qd, x, loads, nl, r)
                                   : mbd_forward_dynamics_crba(m, d, q, qd, x, loads, nl, r);
            if (check(st))
                continue;
            print(r, nv);
        } else if (strcmp(cmd, "jw") == 0 || strcmp(cmd, "bw") == 0) {
            const int joint = cmd[0] == 'j';
            int body = 0;
            mbd_axes axes = MBD_AXES_WORLD;
            if (joint) {
                body = (int)num();
                axes = (mbd_axes)(int)num();
            }
            const int hp = (int)num();
            double p[3];
            nums(p, 3);
            nums(q, nq), nums(qd, nv), nums(x, nv);
            int nl = loads_read(loads, 64);
            if (check(mbd_inverse_dynamics(m, d, q, qd, x, loads, nl, r)))
                continue;
            int st = joint ? mbd_joint_wrench(m, d, body, axes, hp ? p : NULL, r)
                           : mbd_base_wrench(m, d, hp ? p : NULL, r);
            if (check(st))
                continue;
            print(r, 6);
        } else if (strcmp(cmd, "kin") == 0) {
            const int body = (int)num();
            const mbd_axes axes = (mbd_axes)(int)num();
            double pt[3];
            nums(pt, 3);
            nums(q, nq), nums(qd, nv), nums(x, nv);
            if (check(mbd_kinematics(m, d, q, qd, x)))
                continue;
            int st = mbd_body_pose(m, d, body, r, r + 9);
            st |= mbd_body_velocity(m, d, body, axes, r + 12);
            st |= mbd_body_acceleration(m, d, body, axes, r + 18);
            st |= mbd_point_position(m, d, body, pt, r + 24);
            st |= mbd_point_velocity(m, d, body, pt, axes, r + 27);
            st |= mbd_point_acceleration(m, d, body, pt, axes, r + 30);
            if (check(st))
                continue;
            print(r, 33);
        } else if (strcmp(cmd, "energy") == 0) {
            nums(q, nq), nums(qd, nv);
            if (check(mbd_energy(m, d, q, qd, r, r + 1)))
                continue;
            print(r, 2);
        } else if (strcmp(cmd, "com") == 0) {
            nums(q, nq);
            if (check(mbd_center_of_mass(m, d, q, r, r + 3)))
                continue;
            print(r, 4);
        } else if (strcmp(cmd, "mom") == 0) {
            const int hp = (int)num();
            double p[3];
            nums(p, 3);
            nums(q, nq), nums(qd, nv);
            if (check(mbd_momentum(m, d, q, qd, hp ? p : NULL, r)))
                continue;
            print(r, 6);
        } else if (strcmp(cmd, "neutral") == 0) {
            if (check(mbd_neutral_configuration(m, r)))
                continue;
            print(r, nq);
        } else if (strcmp(cmd, "integ") == 0) {
            nums(q, nq), nums(qd, nv);
            const double dt = num();
            if (check(mbd_integrate_configuration(m, q, qd, dt, r)))
                continue;
            print(r, nq);
        } else if (strcmp(cmd, "diff") == 0) {
            nums(q, nq), nums(x, nq);
            const double dt = num();
            if (check(mbd_configuration_difference(m, q, x, dt, r)))
                continue;
            print(r, nv);
        } else if (strcmp(cmd, "sim") == 0) {
            mbd_sim_options o = mbd_sim_default_options();
            o.integrator = (mbd_integrator)(int)num();
            o.dt = num();
            const double t_end = num();
            pd c = {nv, 0.0, 0.0};
            c.kp = num();
            c.kd = num();
            nums(q, nq), nums(qd, nv);
            o.control = pd_control;
            o.user = &c;
            mbd_sim *s = mbd_sim_create(m, &o);
            double t = 0.0;
            if (!s || check(mbd_sim_run(s, &t, t_end, q, qd))) {
                mbd_sim_free(s);
                continue;
            }
            long steps = 0;
            mbd_sim_stats(s, &steps, NULL, NULL);
            mbd_sim_free(s);
            print(&t, 1);
            printf(" ");
            print(q, nq);
            printf(" ");
            print(qd, nv);
            printf(" %a", (double)steps);
        } else if (strcmp(cmd, "cons") == 0) {
            mbd_constraints *cs = mbd_constraints_create(m);
            mbd_constraints_set_solver(cs, (mbd_solver)(int)num());
            const int np = (int)num();
            for (int i = 0; i < np; i++)
                mbd_constraints_add_prescribed(cs, (int)num(), NULL, NULL, NULL);
            const int nl = (int)num();
            for (int i = 0; i < nl; i++) {
                mbd_loop_def L = mbd_loop_default();
                L.body_a = (int)num();
                nums(L.pos_a, 3), nums(L.tait_bryan_a, 3);
                L.body_b = (int)num();
                nums(L.pos_b, 3), nums(L.tait_bryan_b, 3);
                L.rows = (unsigned)num();
                mbd_constraints_add_loop(cs, &L, NULL);
            }
            const double t = num();
            nums(q, nq), nums(qd, nv), nums(x, nv);
            const int rows = mbd_constraints_row_count(cs);
            int st = mbd_constraints_solve(cs, d, t, q, qd, x, NULL, 0, r, r + nv);
            mbd_constraints_free(cs);
            if (check(st))
                continue;
            print(r, nv + rows);
        } else if ((extra = extra_command(cmd, m, d)) != 0) {
            if (extra == 2)
                continue;
        } else {
            fprintf(stderr, "cref: unknown command '%s'\n", cmd);
            return 2;
        }
        printf("\n");
        fflush(stdout);
    }
    free(q), free(qd), free(x), free(r);
    mbd_data_free(d);
    mbd_model_free(m);
    return 0;
}
