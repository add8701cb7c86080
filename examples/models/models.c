/*
 * models.c - model builders shared by the tests, benchmarks and examples (see models.h).
 */
#include "models/models.h"

#include <math.h>
#include <stddef.h>

#define MODELS_PI 3.14159265358979323846

/* ---- small deterministic generator (splitmix32 style, 32-bit state in an unsigned) ----- */

static unsigned next_u32(unsigned *state)
{
    unsigned long z;
    *state = (unsigned)((*state + 0x9E3779B9ul) & 0xFFFFFFFFul);
    z = *state;
    z = ((z ^ (z >> 16)) * 0x85EBCA6Bul) & 0xFFFFFFFFul;
    z = ((z ^ (z >> 13)) * 0xC2B2AE35ul) & 0xFFFFFFFFul;
    z ^= z >> 16;
    return (unsigned)z;
}

static double uniform(unsigned *seed, double lo, double hi)
{
    /* 32 random bits are plenty for test data; the result is in [0, 1) before scaling */
    double u = (double)next_u32(seed) / 4294967296.0;
    return lo + (hi - lo) * u;
}

static int uniform_int(unsigned *seed, int n) /* 0 .. n-1 */
{
    int k = (int)(uniform(seed, 0.0, 1.0) * n);
    return k < n ? k : n - 1;
}

/* ---- small 3x3 helpers (own code, so the models do not lean on the library's rotations) -- */

/* R = Rx(a) Ry(b) Rz(c), row-major */
static void rot_xyz(double R[9], double a, double b, double c)
{
    double ca = cos(a), sa = sin(a), cb = cos(b), sb = sin(b), cc = cos(c), sc = sin(c);
    R[0] = cb * cc;                  R[1] = -cb * sc;                 R[2] = sb;
    R[3] = sa * sb * cc + ca * sc;   R[4] = -sa * sb * sc + ca * cc;  R[5] = -sa * cb;
    R[6] = -ca * sb * cc + sa * sc;  R[7] = ca * sb * sc + sa * cc;   R[8] = ca * cb;
}

/* inertia about the centre of a solid box of mass m and edges d, its principal axes turned
 * by R = Rx Ry Rz(tb): I = R diag R^T. A box always meets the triangle inequality strictly. */
static void box_inertia(double I[9], double m, const double d[3], const double tb[3])
{
    double p[3], R[9];
    int i, j, k;
    p[0] = m * (d[1] * d[1] + d[2] * d[2]) / 12.0;
    p[1] = m * (d[0] * d[0] + d[2] * d[2]) / 12.0;
    p[2] = m * (d[0] * d[0] + d[1] * d[1]) / 12.0;
    rot_xyz(R, tb[0], tb[1], tb[2]);
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            double s = 0.0;
            for (k = 0; k < 3; k++)
                s += R[3 * i + k] * p[k] * R[3 * j + k];
            I[3 * i + j] = s;
        }
    }
    /* exact symmetry, whatever the rounding */
    for (i = 0; i < 3; i++)
        for (j = 0; j < i; j++)
            I[3 * i + j] = I[3 * j + i];
}

static void set3(double v[3], double x, double y, double z)
{
    v[0] = x;
    v[1] = y;
    v[2] = z;
}

/* adds one body; a warning is fine, an error frees the model */
static int add(mbd_model *m, const mbd_body_def *def)
{
    int rc = mbd_model_add_body(m, def, NULL);
    return rc < 0 ? rc : MBD_OK;
}

static int finish(mbd_model *m, int rc, mbd_model **out)
{
    if (rc >= 0) {
        rc = mbd_model_finalize(m);
        if (rc > 0)
            rc = MBD_OK;
    }
    if (rc < 0) {
        mbd_model_free(m);
        return rc;
    }
    *out = m;
    return MBD_OK;
}

/* ---- serial chain -------------------------------------------------------------------- */

int models_chain(int n, mbd_joint_type type, mbd_model **out)
{
    const double len = 0.3, radius = 0.025;
    mbd_model *m;
    int i, rc = MBD_OK;

    if (out == NULL)
        return MBD_ERR_NULL;
    *out = NULL;
    if (n < 1 || (int)type < (int)MBD_JOINT_FIXED || (int)type > (int)MBD_JOINT_FLOATING)
        return MBD_ERR_ARGUMENT;
    m = mbd_model_create();
    if (m == NULL)
        return MBD_ERR_NOMEM;

    for (i = 0; i < n && rc >= 0; i++) {
        mbd_body_def b = mbd_body_default();
        double mass = 1.5 * pow(0.9, i % 20);   /* restart every 20 links: no underflow in long chains */
        b.parent = i == 0 ? MBD_WORLD : i - 1;
        b.joint = type;
        /* axes cycle z, y, x so that every joint moves against gravity somewhere */
        set3(b.axis, i % 3 == 2, i % 3 == 1, i % 3 == 0);
        b.pitch = 0.05;
        set3(b.pos, len, 0.0, 0.0);
        b.mass = mass;
        set3(b.com, 0.5 * len, 0.0, 0.0);
        /* uniform solid rod along x */
        b.inertia[0] = 0.5 * mass * radius * radius;
        b.inertia[4] = mass * (3.0 * radius * radius + len * len) / 12.0;
        b.inertia[8] = b.inertia[4];
        rc = add(m, &b);
    }
    return finish(m, rc, out);
}

/* ---- 7-DOF arm ----------------------------------------------------------------------- */

int models_arm7(mbd_model **out)
{
    /* joint frames of the Panda's modified DH table: origin (a, -sin(alpha) d, cos(alpha) d)
     * and orientation Rx(alpha) in the previous link's frame, rotation about z */
    static const double a[7] = {0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088};
    static const double d[7] = {0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0};
    static const double alpha[7] = {0.0, -MODELS_PI / 2, MODELS_PI / 2, MODELS_PI / 2,
                                    -MODELS_PI / 2, MODELS_PI / 2, MODELS_PI / 2};
    /* assumed link masses (kg), centres of mass (m, link frame), box edges (m) and the
     * tilt of the principal axes (rad) that gives the tensors their off-diagonal terms */
    static const double mass[7] = {4.97, 0.65, 3.23, 3.59, 1.23, 1.67, 0.74};
    static const double com[7][3] = {
        {0.004, -0.030, -0.070}, {-0.004, -0.030, 0.030}, {0.028, 0.040, -0.065},
        {-0.053, 0.104, 0.027}, {-0.012, 0.041, -0.038}, {0.060, -0.014, -0.010},
        {0.010, 0.004, 0.080}};
    static const double edge[7][3] = {
        {0.14, 0.14, 0.30}, {0.12, 0.20, 0.12}, {0.13, 0.13, 0.28},
        {0.14, 0.25, 0.13}, {0.10, 0.12, 0.30}, {0.16, 0.10, 0.10}, {0.10, 0.10, 0.12}};
    static const double tilt[7][3] = {
        {0.10, -0.05, 0.20}, {0.30, 0.10, -0.10}, {-0.20, 0.15, 0.05},
        {0.05, 0.25, -0.30}, {-0.10, -0.20, 0.10}, {0.20, 0.05, 0.35}, {-0.15, 0.10, -0.25}};
    mbd_model *m;
    int i, rc = MBD_OK;

    if (out == NULL)
        return MBD_ERR_NULL;
    *out = NULL;
    m = mbd_model_create();
    if (m == NULL)
        return MBD_ERR_NOMEM;

    for (i = 0; i < 7 && rc >= 0; i++) {
        mbd_body_def b = mbd_body_default();
        b.parent = i == 0 ? MBD_WORLD : i - 1;
        b.joint = MBD_JOINT_REVOLUTE;
        set3(b.axis, 0.0, 0.0, 1.0);
        set3(b.pos, a[i], -sin(alpha[i]) * d[i], cos(alpha[i]) * d[i]);
        set3(b.tait_bryan, alpha[i], 0.0, 0.0);
        b.mass = mass[i];
        set3(b.com, com[i][0], com[i][1], com[i][2]);
        box_inertia(b.inertia, mass[i], edge[i], tilt[i]);
        rc = add(m, &b);
    }
    return finish(m, rc, out);
}

/* ---- random tree --------------------------------------------------------------------- */

static void random_unit(unsigned *seed, double v[3])
{
    double n2;
    do {
        v[0] = uniform(seed, -1.0, 1.0);
        v[1] = uniform(seed, -1.0, 1.0);
        v[2] = uniform(seed, -1.0, 1.0);
        n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    } while (n2 < 0.04 || n2 > 1.0);
    n2 = sqrt(n2);
    v[0] /= n2;
    v[1] /= n2;
    v[2] /= n2;
}

int models_random_tree(int n, unsigned seed, int joint_mask, int floating_base,
                       mbd_model **out)
{
    int types[6], ntypes = 0, i, rc = MBD_OK;
    unsigned s = seed;
    mbd_model *m;

    if (out == NULL)
        return MBD_ERR_NULL;
    *out = NULL;
    for (i = 0; i <= (int)MBD_JOINT_FLOATING; i++)
        if (joint_mask & (1 << i))
            types[ntypes++] = i;
    if (n < 1 || ntypes == 0 || (joint_mask & ~((1 << ((int)MBD_JOINT_FLOATING + 1)) - 1)))
        return MBD_ERR_ARGUMENT;
    m = mbd_model_create();
    if (m == NULL)
        return MBD_ERR_NOMEM;

    for (i = 0; i < n && rc >= 0; i++) {
        mbd_body_def b = mbd_body_default();
        double edges[3], tilt[3];
        int k;
        b.parent = i == 0 ? MBD_WORLD : uniform_int(&s, i);
        b.joint = (mbd_joint_type)types[uniform_int(&s, ntypes)];
        random_unit(&s, b.axis);
        b.pitch = uniform(&s, -0.1, 0.1);
        for (k = 0; k < 3; k++)
            b.pos[k] = uniform(&s, -0.3, 0.3);
        b.tait_bryan[0] = uniform(&s, -MODELS_PI, MODELS_PI);
        b.tait_bryan[1] = uniform(&s, -1.2, 1.2);
        b.tait_bryan[2] = uniform(&s, -MODELS_PI, MODELS_PI);
        b.mass = uniform(&s, 0.5, 3.0);
        for (k = 0; k < 3; k++) {
            b.com[k] = uniform(&s, -0.1, 0.1);
            edges[k] = uniform(&s, 0.04, 0.4);
            tilt[k] = uniform(&s, -MODELS_PI, MODELS_PI);
        }
        box_inertia(b.inertia, b.mass, edges, tilt);
        if (i == 0 && floating_base) {
            /* the floating root moves relative to the world frame itself */
            b.joint = MBD_JOINT_FLOATING;
            set3(b.pos, 0.0, 0.0, 0.0);
            set3(b.tait_bryan, 0.0, 0.0, 0.0);
        }
        rc = add(m, &b);
    }
    return finish(m, rc, out);
}

void models_random_state(const mbd_model *model, unsigned *seed, double *q, double *qd,
                         double *qdd)
{
    int nb = mbd_model_body_count(model), i, k;

    for (i = 0; i < nb; i++) {
        mbd_body_def def;
        int qa = mbd_body_q_address(model, i), va = mbd_body_dof_address(model, i);
        int nd = mbd_body_dof_count(model, i);
        if (nd <= 0 || mbd_body_def_get(model, i, &def) != MBD_OK)
            continue;
        /* draw every number whatever is NULL, so the sequence depends on the model only */
        for (k = 0; k < nd; k++) {
            double x, lim = 1.0;
            if (def.joint == MBD_JOINT_REVOLUTE || def.joint == MBD_JOINT_HELICAL)
                lim = MODELS_PI;
            else if (def.joint == MBD_JOINT_SPHERICAL || def.joint == MBD_JOINT_FLOATING) {
                int ang = def.joint == MBD_JOINT_SPHERICAL ? k : k - 3;
                /* psi away from the gimbal lock at |psi| = pi/2 */
                lim = ang < 0 ? 1.0 : ang == 1 ? 1.2 : MODELS_PI;
            }
            x = uniform(seed, -lim, lim);
            if (q != NULL)
                q[qa + k] = x;
            x = uniform(seed, -1.0, 1.0);
            if (qd != NULL)
                qd[va + k] = x;
            x = uniform(seed, -1.0, 1.0);
            if (qdd != NULL)
                qdd[va + k] = x;
        }
        if (def.joint == MBD_JOINT_FREE) {
            /* free joint: 7 coordinates, the last four a random unit quaternion */
            double u[4], n = 0.0;
            for (k = 0; k < 4; k++) {
                u[k] = uniform(seed, -1.0, 1.0);
                n += u[k] * u[k];
            }
            n = sqrt(n > 1e-12 ? n : 1.0);
            if (q != NULL)
                for (k = 0; k < 4; k++)
                    q[qa + 3 + k] = n > 1e-6 ? u[k] / n : (k == 0);
        }
    }
}
