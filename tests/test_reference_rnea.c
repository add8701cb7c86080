/*
 * test_reference_rnea.c - libmbd's inverse dynamics against a deliberately naive
 * reference: RBDA Table 5.1 written out with explicit 6x6 Plucker matrices, 6 x nv
 * motion subspaces and the spatial cross-product matrices crm and crf.
 *
 * The reference knows nothing of the library's internals. Each joint's X_J, S and
 * cJ = (dS/dt) qd are derived here from docs/conventions.md (cJ analytically, no finite
 * differences), the rotations come from testutil's hand-written Rx, Ry, Rz and E, and the
 * tree is built from the mbd_body_def records this file itself made up. What it proves:
 * on random trees mixing every joint type (revolute and prismatic mostly along +-e_x,
 * +-e_y, +-e_z, so that the library's aligned fast paths, with and without a rotating
 * placement, meet nonzero parent velocities; floating and free joints also below the
 * root; diagonal and full inertias; massless bodies; arbitrary gravity)
 *   - mbd_inverse_dynamics tau equals the reference to 1e-12 relative,
 *   - mbd_bias_forces h equals the reference at qdd = 0,
 *   - mbd_joint_wrench (body axes about the body origin, and world axes about the world
 *     origin) equals the reference f_i, the wrench the parent exerts across joint i,
 *   - loads of all four axes combinations enter as f_i -= (load wrench),
 * and a small fixed tree per aligned kind (rev/pris x axis x sign x placement rotation)
 * names the kind that fails. Comparisons are max |diff| / max(1, max |value|).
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
#include "testutil.h"

#define RTOL 1e-12
#define MAXB 1200
#define MAXQ (7 * MAXB)
#define MAXLOADS 4
#define PI 3.14159265358979323846

/* ---- explicit 3x3 and 6x6 algebra, row-major --------------------------------------------- */

static void m3_transpose(double T[9], const double A[9])
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            T[3 * i + j] = A[3 * j + i];
}

static void m3_skew(double S[9], const double v[3])
{
    double s[9] = {0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0};
    memcpy(S, s, sizeof s);
}

/* block (bi, bj) of the 6x6 matrix A set to B, times sign */
static void m6_set(double A[36], int bi, int bj, const double B[9], double sign)
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            A[6 * (3 * bi + i) + 3 * bj + j] = sign * B[3 * i + j];
}

static void m6_get(double B[9], const double A[36], int bi, int bj)
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            B[3 * i + j] = A[6 * (3 * bi + i) + 3 * bj + j];
}

static void m6_mul(double C[36], const double A[36], const double B[36])
{
    double r[36];
    int i, j, k;
    for (i = 0; i < 6; i++)
        for (j = 0; j < 6; j++) {
            double s = 0.0;
            for (k = 0; k < 6; k++)
                s += A[6 * i + k] * B[6 * k + j];
            r[6 * i + j] = s;
        }
    memcpy(C, r, sizeof r);
}

/* y = A x, or y = A^T x */
static void m6_vec(double y[6], const double A[36], const double x[6], int transpose)
{
    double r[6];
    int i, k;
    for (i = 0; i < 6; i++) {
        double s = 0.0;
        for (k = 0; k < 6; k++)
            s += (transpose ? A[6 * k + i] : A[6 * i + k]) * x[k];
        r[i] = s;
    }
    memcpy(y, r, sizeof r);
}

/* motion transform to a frame whose axes are E (old components -> new) and whose origin is
 * r in old coordinates: [E 0; -E [r]x E] */
static void plucker(double X[36], const double E[9], const double r[3])
{
    double rx[9], Erx[9];
    m3_skew(rx, r);
    tu_mat3_mul(Erx, E, rx);
    memset(X, 0, 36 * sizeof *X);
    m6_set(X, 0, 0, E, 1.0);
    m6_set(X, 1, 1, E, 1.0);
    m6_set(X, 1, 0, Erx, -1.0);
}

/* v x (motion vectors): [[w]x 0; [u]x [w]x]; for force vectors v x* = -(v x)^T */
static void crm(double C[36], const double v[6])
{
    double wx[9], ux[9];
    m3_skew(wx, v);
    m3_skew(ux, v + 3);
    memset(C, 0, 36 * sizeof *C);
    m6_set(C, 0, 0, wx, 1.0);
    m6_set(C, 1, 1, wx, 1.0);
    m6_set(C, 1, 0, ux, 1.0);
}

/* spatial inertia about the body origin: [Ic + m cx cx^T, m cx; m cx^T, m 1] */
static void inertia6(double I[36], double m, const double c[3], const double Ic[9])
{
    double cx[9], cxt[9], cc[9], B[9];
    int k;
    m3_skew(cx, c);
    m3_transpose(cxt, cx);
    tu_mat3_mul(cc, cx, cxt);
    for (k = 0; k < 9; k++)
        B[k] = Ic[k] + m * cc[k];
    memset(I, 0, 36 * sizeof *I);
    m6_set(I, 0, 0, B, 1.0);
    m6_set(I, 0, 1, cx, m);
    m6_set(I, 1, 0, cxt, m);
    for (k = 0; k < 3; k++)
        I[6 * (3 + k) + 3 + k] = m;
}

/* ---- the joints, from docs/conventions.md ----------------------------------------------- */

/* active rotation by q about the unit axis a: cos q 1 + sin q [a]x + (1 - cos q) a a^T */
static void rodrigues(double R[9], const double a[3], double q)
{
    double ax[9], c = cos(q), s = sin(q);
    int i, j;
    m3_skew(ax, a);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            R[3 * i + j] = (i == j ? c : 0.0) + s * ax[3 * i + j] + (1.0 - c) * a[i] * a[j];
}

/* unit quaternion (w, x, y, z) to its active rotation */
static void quat_rotation(double R[9], const double qt[4])
{
    double w = qt[0], x = qt[1], y = qt[2], z = qt[3];
    double r[9] = {w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y),
                   2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x),
                   2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z};
    memcpy(R, r, sizeof r);
}

typedef struct jref {
    int nq, nv;
    double XJ[36];   /* parent's joint frame -> body frame */
    double S[36];    /* 6 x nv, row-major with row stride 6 */
    double cJ[6];    /* (dS/dt) qd, S's body-coordinate components differentiated */
} jref;

/* block (row0, col0) of S set to the 3x3 matrix M */
static void s_block(jref *j, int row0, int col0, const double M[9])
{
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            j->S[6 * (row0 + r) + col0 + c] = M[3 * r + c];
}

/* The body frame is the joint frame turned by R and moved to p (joint coordinates), so
 * X_J = plucker(R^T, p). Tait-Bryan rates give omega_joint = E rd and omega_body = R^T E rd;
 * since d(R^T)/dt = -R^T [omega_joint]x, d(R^T E)/dt rd = R^T Edot rd. Translation rates
 * pd in joint axes have the columns R^T, and d(R^T)/dt pd = -R^T (omega_joint x pd). */
static void ref_jcalc(const mbd_body_def *b, const double *q, const double *qd, jref *j)
{
    static const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double R[9], Rt[9], p[3] = {0, 0, 0}, a[3], n, E[9], Ed[9], RtE[9], w[3], t[3];
    int k, o = b->joint == MBD_JOINT_FLOATING ? 3 : 0; /* the first angle */
    memset(j, 0, sizeof *j);
    memcpy(R, I3, sizeof R);
    n = sqrt(b->axis[0] * b->axis[0] + b->axis[1] * b->axis[1] + b->axis[2] * b->axis[2]);
    for (k = 0; k < 3; k++)
        a[k] = b->axis[k] / n;
    switch (b->joint) {
    case MBD_JOINT_FIXED:
        break;
    case MBD_JOINT_REVOLUTE:
    case MBD_JOINT_PRISMATIC:
    case MBD_JOINT_HELICAL: {
        int rot = b->joint != MBD_JOINT_PRISMATIC;
        double lin = rot ? (b->joint == MBD_JOINT_HELICAL ? b->pitch : 0.0) : 1.0;
        j->nq = j->nv = 1;
        if (rot)
            rodrigues(R, a, q[0]);
        for (k = 0; k < 3; k++) {
            p[k] = lin * q[0] * a[k];
            j->S[6 * k] = rot ? a[k] : 0.0;
            j->S[6 * (3 + k)] = lin * a[k];
        }
        break;
    }
    case MBD_JOINT_SPHERICAL:
    case MBD_JOINT_FLOATING:
        j->nq = j->nv = 3 + o;
        tu_tait_bryan(R, q[o], q[o + 1], q[o + 2]);
        m3_transpose(Rt, R);
        tu_rate_matrix(E, q[o], q[o + 1]);
        tu_rate_matrix_dot(Ed, q[o], q[o + 1], qd[o], qd[o + 1]);
        tu_mat3_mul(RtE, Rt, E);
        s_block(j, 0, o, RtE);
        tu_mat3_vec(t, Ed, qd + o);
        tu_mat3t_vec(j->cJ, R, t);
        tu_mat3_vec(w, E, qd + o);
        break;
    case MBD_JOINT_FREE:
        /* q = (p, quaternion); qd = (pd in joint axes, omega in body axes) */
        j->nq = 7;
        j->nv = 6;
        quat_rotation(R, q + 3);
        s_block(j, 0, 3, I3);
        tu_mat3_vec(w, R, qd + 3);
        break;
    }
    m3_transpose(Rt, R);
    if (j->nv == 6) {
        memcpy(p, q, sizeof p);
        s_block(j, 3, 0, Rt);
        tu_cross(t, w, qd);
        tu_mat3t_vec(t, R, t);
        for (k = 0; k < 3; k++)
            j->cJ[3 + k] = -t[k];
    }
    plucker(j->XJ, Rt, p);
}

/* ---- the reference RNEA ---------------------------------------------------------------- */

typedef struct rtree {
    int n, nq, nv;
    mbd_body_def def[MAXB];
    int qadr[MAXB], vadr[MAXB];
    double gravity[3];
} rtree;

/* a load's wrench on its body in body axes about the body origin, [T + r x F; F], with its
 * vectors turned into body axes and a world point taken to the body point there now.
 * X0 is world -> body: its blocks are E0 (world to body components) and -E0 [p0]x. */
static void ref_load_wrench(const double X0[36], const mbd_load *l, double w[6])
{
    double E0[9], R0[9], px[9], p0[3], r[3], F[3], T[3], t[3];
    int k;
    m6_get(E0, X0, 0, 0);
    m3_transpose(R0, E0);
    m6_get(px, X0, 1, 0);
    tu_mat3_mul(px, R0, px);
    p0[0] = -px[7];
    p0[1] = -px[2];
    p0[2] = -px[3];
    memcpy(F, l->force, sizeof F);
    memcpy(T, l->torque, sizeof T);
    memcpy(r, l->point, sizeof r);
    if (l->vector_axes == MBD_AXES_WORLD) {
        tu_mat3_vec(F, E0, F);
        tu_mat3_vec(T, E0, T);
    }
    if (l->point_axes == MBD_AXES_WORLD) {
        for (k = 0; k < 3; k++)
            r[k] -= p0[k];
        tu_mat3_vec(r, E0, r);
    }
    tu_cross(t, r, F);
    for (k = 0; k < 3; k++) {
        w[k] = T[k] + t[k];
        w[3 + k] = F[k];
    }
}

/* tau and the joint wrenches f[i] (body axes, body origin); X0[i] world -> body i */
static void ref_rnea(const rtree *t, const double *q, const double *qd, const double *qdd,
                     const mbd_load *loads, int nloads, double *tau, double f[][6],
                     double X0[][36])
{
    static double Xup[MAXB][36], S[MAXB][36], v[MAXB][6], a[MAXB][6];
    const double a0[6] = {0, 0, 0, -t->gravity[0], -t->gravity[1], -t->gravity[2]};
    static const double zero[6];
    int i, k, c, nv[MAXB];
    for (i = 0; i < t->n; i++) {
        const mbd_body_def *b = &t->def[i];
        const double *qdi = qd + t->vadr[i], *qddi = qdd + t->vadr[i];
        double RT[9], ET[9], XT[36], I[36], C[36], vJ[6], aJ[6], x[6], y[6];
        int p = b->parent;
        jref j;
        ref_jcalc(b, q + t->qadr[i], qdi, &j);
        tu_tait_bryan(RT, b->tait_bryan[0], b->tait_bryan[1], b->tait_bryan[2]);
        m3_transpose(ET, RT);
        plucker(XT, ET, b->pos);
        m6_mul(Xup[i], j.XJ, XT);
        memcpy(S[i], j.S, sizeof j.S);
        nv[i] = j.nv;
        for (k = 0; k < 6; k++) {
            vJ[k] = 0.0;
            aJ[k] = j.cJ[k];
            for (c = 0; c < j.nv; c++) {
                vJ[k] += j.S[6 * k + c] * qdi[c];
                aJ[k] += j.S[6 * k + c] * qddi[c];
            }
        }
        /* v_i = Xup v_p + vJ;  a_i = Xup a_p + S qdd + cJ + v_i x vJ */
        m6_vec(v[i], Xup[i], p < 0 ? zero : v[p], 0);
        m6_vec(a[i], Xup[i], p < 0 ? a0 : a[p], 0);
        for (k = 0; k < 6; k++)
            v[i][k] += vJ[k];
        crm(C, v[i]);
        m6_vec(x, C, vJ, 0);
        for (k = 0; k < 6; k++)
            a[i][k] += aJ[k] + x[k];
        /* f_i = I a_i + v_i x* I v_i, with v x* = -crm(v)^T */
        inertia6(I, b->mass, b->com, b->inertia);
        m6_vec(f[i], I, a[i], 0);
        m6_vec(x, I, v[i], 0);
        m6_vec(y, C, x, 1);
        for (k = 0; k < 6; k++)
            f[i][k] -= y[k];
        if (p < 0)
            memcpy(X0[i], Xup[i], sizeof X0[i]);
        else
            m6_mul(X0[i], Xup[i], X0[p]);
    }
    for (k = 0; k < nloads; k++) {
        double w[6];
        ref_load_wrench(X0[loads[k].body], &loads[k], w);
        for (c = 0; c < 6; c++)
            f[loads[k].body][c] -= w[c];
    }
    /* backward: tau_i = S^T f_i, f_p += Xup^T f_i */
    for (i = t->n - 1; i >= 0; i--) {
        double x[6];
        int p = t->def[i].parent;
        for (c = 0; c < nv[i]; c++) {
            double s = 0.0;
            for (k = 0; k < 6; k++)
                s += S[i][6 * k + c] * f[i][k];
            tau[t->vadr[i] + c] = s;
        }
        if (p >= 0) {
            m6_vec(x, Xup[i], f[i], 1);
            for (k = 0; k < 6; k++)
                f[p][k] += x[k];
        }
    }
}

/* ---- trees, states and the comparison ------------------------------------------------ */

/* the label of a body's kind, e.g. "rev e_k rot" (aligned axis, rotating placement), "flo root" */
static void kind_name(char *buf, size_t size, const mbd_body_def *b)
{
    static const char *const names[] = {"fix", "rev", "pri", "hel", "sph", "flo", "free"};
    int rot = b->tait_bryan[0] != 0.0 || b->tait_bryan[1] != 0.0 || b->tait_bryan[2] != 0.0;
    int multi = b->joint == MBD_JOINT_FLOATING || b->joint == MBD_JOINT_FREE;
    int aligned = (b->joint == MBD_JOINT_REVOLUTE || b->joint == MBD_JOINT_PRISMATIC) &&
                  (b->axis[0] != 0.0) + (b->axis[1] != 0.0) + (b->axis[2] != 0.0) == 1;
    snprintf(buf, size, "%s%s%s%s", names[b->joint], aligned ? " e_k" : "",
             multi && b->parent == MBD_WORLD ? " root" : "", rot ? " rot" : "");
}

static void tree_add(rtree *t, const mbd_body_def *b)
{
    static const int nq[] = {0, 1, 1, 1, 3, 6, 7}, nv[] = {0, 1, 1, 1, 3, 6, 6};
    t->def[t->n] = *b;
    t->qadr[t->n] = t->nq;
    t->vadr[t->n] = t->nv;
    t->nq += nq[b->joint];
    t->nv += nv[b->joint];
    t->n++;
}

static void random_inertia(unsigned *s, mbd_body_def *b)
{
    double R[9], D[9] = {0}, RD[9], Rt[9];
    int k, r = tu_uniform_int(s, 10);
    tu_uniform_vec(s, b->com, 3, -0.2, 0.2);
    memset(b->inertia, 0, sizeof b->inertia);
    if (r == 0) { /* massless */
        b->mass = 0.0;
        return;
    }
    b->mass = tu_uniform(s, 0.2, 3.0);
    for (k = 0; k < 3; k++)
        D[4 * k] = tu_uniform(s, 0.02, 0.04); /* keeps the triangle inequality */
    if (r < 5) {
        memcpy(b->inertia, D, sizeof D);
        return;
    }
    tu_tait_bryan(R, tu_uniform(s, -PI, PI), tu_uniform(s, -PI, PI), tu_uniform(s, -PI, PI));
    m3_transpose(Rt, R);
    tu_mat3_mul(RD, R, D);
    tu_mat3_mul(b->inertia, RD, Rt);
    /* exactly symmetric */
    b->inertia[3] = b->inertia[1];
    b->inertia[6] = b->inertia[2];
    b->inertia[7] = b->inertia[5];
}

static void aligned_axis(double a[3], int k, double sign, double length)
{
    a[0] = a[1] = a[2] = 0.0;
    a[k] = sign * length;
}

static void random_tree(unsigned *s, int n, rtree *t)
{
    int i;
    memset(t, 0, sizeof *t);
    tu_uniform_vec(s, t->gravity, 3, -10.0, 10.0);
    for (i = 0; i < n; i++) {
        mbd_body_def b = mbd_body_default();
        int r = tu_uniform_int(s, 20), aligned = 0;
        b.parent = i == 0 || tu_uniform_int(s, 8) == 0 ? MBD_WORLD : tu_uniform_int(s, i);
        if (r < 7 || r == 10)
            b.joint = MBD_JOINT_REVOLUTE, aligned = r < 7;
        else if (r < 10 || r == 11)
            b.joint = MBD_JOINT_PRISMATIC, aligned = r < 10;
        else if (r < 14)
            b.joint = MBD_JOINT_HELICAL, aligned = r == 12;
        else
            b.joint = r == 14 ? MBD_JOINT_FIXED : r < 17 ? MBD_JOINT_SPHERICAL
                    : r < 19 ? MBD_JOINT_FLOATING : MBD_JOINT_FREE;
        if (aligned) /* some not of unit length: the library normalises */
            aligned_axis(b.axis, tu_uniform_int(s, 3), tu_uniform_int(s, 2) ? 1.0 : -1.0,
                         tu_uniform_int(s, 3) ? 1.0 : tu_uniform(s, 0.5, 3.0));
        else
            do
                tu_uniform_vec(s, b.axis, 3, -1.0, 1.0);
            while (fabs(b.axis[0]) + fabs(b.axis[1]) + fabs(b.axis[2]) < 0.5);
        b.pitch = tu_uniform(s, -0.2, 0.2);
        if (tu_uniform_int(s, 4))
            tu_uniform_vec(s, b.pos, 3, -0.5, 0.5);
        r = tu_uniform_int(s, 6); /* half of the placements rotate */
        if (r == 3) /* a quarter turn about one axis, as URDFs often have */
            b.tait_bryan[tu_uniform_int(s, 3)] = tu_uniform_int(s, 2) ? PI / 2 : -PI / 2;
        else if (r >= 4)
            tu_uniform_vec(s, b.tait_bryan, 3, -PI, PI);
        random_inertia(s, &b);
        tree_add(t, &b);
    }
}

static void random_state(unsigned *s, const rtree *t, double *q, double *qd, double *qdd)
{
    int i, k;
    for (i = 0; i < t->n; i++) {
        const mbd_body_def *b = &t->def[i];
        double *qi = q + t->qadr[i];
        int nlin = b->joint == MBD_JOINT_PRISMATIC ? 1 : b->joint >= MBD_JOINT_FLOATING ? 3 : 0;
        int nq = b->joint == MBD_JOINT_FREE ? 3 /* then the quaternion */
               : (i + 1 < t->n ? t->qadr[i + 1] : t->nq) - t->qadr[i];
        for (k = 0; k < nq; k++) /* angles now and then beyond 2 pi */
            qi[k] = k < nlin ? tu_uniform(s, -1.0, 1.0)
                  : tu_uniform(s, -PI, PI) * (tu_uniform_int(s, 5) ? 1.0 : 2.5);
        if (b->joint == MBD_JOINT_FREE) {
            double nrm;
            do {
                tu_uniform_vec(s, qi + 3, 4, -1.0, 1.0);
                nrm = sqrt(qi[3] * qi[3] + qi[4] * qi[4] + qi[5] * qi[5] + qi[6] * qi[6]);
            } while (nrm < 0.2);
            for (k = 3; k < 7; k++)
                qi[k] /= nrm;
        }
    }
    tu_uniform_vec(s, qd, t->nv, -5.0, 5.0);
    tu_uniform_vec(s, qdd, t->nv, -5.0, 5.0);
}

static void random_loads(unsigned *s, const rtree *t, int nloads, mbd_load *loads)
{
    int k;
    for (k = 0; k < nloads; k++) {
        mbd_load *l = &loads[k];
        l->body = tu_uniform_int(s, t->n);
        l->point_axes = tu_uniform_int(s, 2) ? MBD_AXES_BODY : MBD_AXES_WORLD;
        l->vector_axes = tu_uniform_int(s, 2) ? MBD_AXES_BODY : MBD_AXES_WORLD;
        tu_uniform_vec(s, l->point, 3, -0.5, 0.5);
        tu_uniform_vec(s, l->force, 3, -5.0, 5.0);
        tu_uniform_vec(s, l->torque, 3, -2.0, 2.0);
    }
}

static void build(const rtree *t, mbd_model **m, mbd_data **d)
{
    int i, id;
    *m = mbd_model_create();
    assert_non_null(*m);
    TU_OK(mbd_model_set_gravity(*m, t->gravity));
    for (i = 0; i < t->n; i++) {
        TU_OK(mbd_model_add_body(*m, &t->def[i], &id));
        assert_int_equal(id, i);
    }
    TU_OK(mbd_model_finalize(*m));
    assert_int_equal(mbd_model_nq(*m), t->nq);
    assert_int_equal(mbd_model_nv(*m), t->nv);
    for (i = 0; i < t->n; i++) {
        assert_int_equal(mbd_body_q_address(*m, i), t->qadr[i]);
        assert_int_equal(mbd_body_dof_address(*m, i), t->vadr[i]);
    }
    *d = mbd_data_create(*m);
    assert_non_null(*d);
}

/* Compares tau (per body, scaled by the whole vector), then each joint wrench in body axes
 * about the body origin and in world axes about the world origin; what is "tau", "h"... */
static int compare(const mbd_model *m, mbd_data *d, const rtree *t, const char *what,
                   const double *tau, const double *ref, double f[][6], double X0[][36],
                   int per_kind, const char *label)
{
    static const double origin[3] = {0, 0, 0};
    char kind[32], lab[160];
    double scale = 1.0, w[6], x[6];
    int i, nv, fails = 0;
    if (tu_max_abs(ref, t->nv) > scale)
        scale = tu_max_abs(ref, t->nv);
    if (tu_max_abs(tau, t->nv) > scale)
        scale = tu_max_abs(tau, t->nv);
    for (i = 0; i < t->n; i++) {
        const mbd_body_def *b = &t->def[i];
        if (per_kind)
            kind_name(kind, sizeof kind, b);
        else
            snprintf(kind, sizeof kind, "all");
        nv = (i + 1 < t->n ? t->vadr[i + 1] : t->nv) - t->vadr[i];
        if (nv > 0) {
            snprintf(lab, sizeof lab, "%s %s[body %d]%s", what, kind, i, label);
            fails += !tu_close(lab, tau + t->vadr[i], ref + t->vadr[i], nv, RTOL, scale);
        }
        snprintf(lab, sizeof lab, "%s wrench %s[body %d]%s", what, kind, i, label);
        TU_OK(mbd_joint_wrench(m, d, i, MBD_AXES_BODY, NULL, w));
        fails += !tu_close(lab, w, f[i], 6, RTOL, 1.0);
        snprintf(lab, sizeof lab, "%s wrench world[body %d]%s", what, i, label);
        TU_OK(mbd_joint_wrench(m, d, i, MBD_AXES_WORLD, origin, w));
        m6_vec(x, X0[i], f[i], 1); /* body -> world origin */
        fails += !tu_close(lab, w, x, 6, RTOL, 1.0);
    }
    return fails;
}

/* nstates random states of tree t: tau and wrenches, then (without loads) h and the
 * wrenches at qdd = 0 */
static int check_tree(const rtree *t, unsigned *s, int nstates, int nloads, const char *name)
{
    static double f[MAXB][6], X0[MAXB][36], q[MAXQ], qd[MAXQ], qdd[MAXQ], tau[MAXQ], ref[MAXQ];
    static const double zero[MAXQ];
    mbd_load loads[MAXLOADS];
    mbd_model *m;
    mbd_data *d;
    char label[96];
    int k, fails = 0;
    assert_true(t->n <= MAXB && nloads <= MAXLOADS);
    build(t, &m, &d);
    for (k = 0; k < nstates; k++) {
        snprintf(label, sizeof label, "[%s, state %d]", name, k);
        random_state(s, t, q, qd, qdd);
        random_loads(s, t, nloads, loads);
        ref_rnea(t, q, qd, qdd, loads, nloads, ref, f, X0);
        TU_OK(mbd_inverse_dynamics(m, d, q, qd, qdd, nloads ? loads : NULL, nloads, tau));
        fails += compare(m, d, t, nloads ? "tau+loads" : "tau", tau, ref, f, X0, !nloads, label);
        if (nloads)
            continue;
        ref_rnea(t, q, qd, zero, NULL, 0, ref, f, X0);
        TU_OK(mbd_bias_forces(m, d, q, qd, tau));
        fails += compare(m, d, t, "h", tau, ref, f, X0, 1, label);
    }
    mbd_data_free(d);
    mbd_model_free(m);
    return fails;
}

/* ---- the tests ------------------------------------------------------------------------ */

/* ntrees random trees of nmin..nmax bodies, nstates states each, with loads or without */
static int run_random_trees(unsigned s, int ntrees, int nmin, int nmax, int nstates, int loaded)
{
    static rtree t;
    char name[48];
    int k, fails = 0;
    for (k = 0; k < ntrees; k++) {
        random_tree(&s, nmin + tu_uniform_int(&s, nmax - nmin + 1), &t);
        snprintf(name, sizeof name, "%stree %d, %d bodies", loaded ? "loaded " : "", k, t.n);
        fails += check_tree(&t, &s, nstates, loaded ? 1 + tu_uniform_int(&s, MAXLOADS) : 0, name);
    }
    return fails;
}

static void test_random_trees(void **st)
{
    (void)st;
    assert_int_equal(run_random_trees(0x5eed2024u, 48, 2, 25, 4, 0), 0);
}

static void test_random_trees_with_loads(void **st)
{
    (void)st;
    assert_int_equal(run_random_trees(0x10adu, 16, 2, 25, 3, 1), 0);
}

/* Trees big enough that RNEA fetches parents' data ahead (rnea.c: from 512 bodies) */
static void test_big_random_trees(void **st)
{
    (void)st;
    assert_int_equal(run_random_trees(0xb16u, 3, 512, MAXB, 2, 0), 0);
    assert_int_equal(run_random_trees(0xb17u, 1, 512, MAXB, 2, 1), 0);
}

/* One fixed tree per aligned kind: the kind at the root, a floating body below it, the kind
 * again, twice in a row (aligned into aligned), and a helical tip; so the kind sees a
 * resting and a moving parent, and carries its children's wrenches up. */
static void test_each_aligned_kind(void **st)
{
    static rtree t;
    static const double I_full[9] = {0.03, 0.004, -0.002, 0.004, 0.025, 0.003,
                                     -0.002, 0.003, 0.035};
    static const double pos[5][3] = {{0.1, -0.2, 0.3}, {0.2, 0.1, -0.1}, {-0.3, 0.2, 0.1},
                                     {0.0, 0.25, -0.15}, {0.1, 0.1, 0.1}};
    static const double tb[5][3] = {{0.3, -0.4, 0.5}, {0.2, 0.1, -0.3}, {-0.6, 0.2, 0.9},
                                    {0.0, 0.0, PI / 2}, {0.4, 0.5, 0.6}};
    static const char axes[] = "xyz";
    unsigned s = 4242u;
    int c, i, fails = 0;
    (void)st;
    for (c = 0; c < 24; c++) {
        int pri = c / 12, k = c / 4 % 3, neg = c / 2 % 2, rot = c % 2;
        char name[48];
        memset(&t, 0, sizeof t);
        t.gravity[0] = 1.5, t.gravity[1] = -2.0, t.gravity[2] = -9.81;
        for (i = 0; i < 5; i++) {
            mbd_body_def b = mbd_body_default();
            b.parent = i - 1;
            b.joint = i == 1 ? MBD_JOINT_FLOATING : i == 4 ? MBD_JOINT_HELICAL
                    : pri ? MBD_JOINT_PRISMATIC : MBD_JOINT_REVOLUTE;
            aligned_axis(b.axis, k, neg ? -1.0 : 1.0, 1.0);
            if (i == 4)
                b.axis[0] = 0.3, b.axis[1] = -0.5, b.axis[2] = 0.8, b.pitch = 0.05;
            memcpy(b.pos, pos[i], sizeof b.pos);
            if (rot || i == 1 || i == 4)
                memcpy(b.tait_bryan, tb[i], sizeof b.tait_bryan);
            b.mass = 0.5 + 0.3 * i;
            b.com[0] = 0.05, b.com[1] = -0.02 * i, b.com[2] = 0.03;
            memcpy(b.inertia, I_full, sizeof I_full);
            tree_add(&t, &b);
        }
        snprintf(name, sizeof name, "%s %c%c%s", pri ? "pri" : "rev", neg ? '-' : '+', axes[k],
                 rot ? " rot" : "");
        fails += check_tree(&t, &s, 6, 0, name);
    }
    assert_int_equal(fails, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_each_aligned_kind),
        cmocka_unit_test(test_random_trees),
        cmocka_unit_test(test_random_trees_with_loads),
        cmocka_unit_test(test_big_random_trees),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return rc;
}
