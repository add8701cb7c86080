/* jacobian.c - frame poses, velocities and accelerations, the geometric Jacobian of a frame
 * or body point and Jdot qd, and the centre-of-mass Jacobian (docs/theory.md, "Frames and
 * Jacobians"). Each call walks the path from the frame's body to the root once, after the
 * transforms and world poses of the configuration; nothing is allocated. */
#include <string.h>

#include "mimic.h"
#include "toolkit.h"

static const double identity3[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };

struct mbd__toolkit_work *mbd__toolkit_work_create(const mbd_model *m)
{
    struct mbd__toolkit_work *w = mbd__calloc(1, sizeof *w);
    if (!w)
        return NULL;
    w->sub = mbd__calloc((size_t)(m->nbody ? m->nbody : 1), sizeof *w->sub);
    w->tau = mbd__calloc((size_t)(m->nv ? m->nv : 1), sizeof *w->tau);
    w->depth = mbd__calloc((size_t)(m->nbody ? m->nbody : 1), sizeof *w->depth);
    if (!w->sub || !w->tau || !w->depth) {
        mbd__toolkit_work_free(w);
        return NULL;
    }
    for (int i = 0; i < m->nbody; i++)   /* parents come first */
        w->depth[i] = m->body[i].parent < 0 ? 1 : w->depth[m->body[i].parent] + 1;
    return w;
}

void mbd__toolkit_work_free(struct mbd__toolkit_work *w)
{
    if (!w)
        return;
    mbd__free(w->sub);
    mbd__free(w->tau);
    mbd__free(w->depth);
    mbd__free(w);
}

/* ---- where the frame is ---- */

/* a frame's or a point's body and placement (R, p in body coordinates) */
typedef struct placement {
    int body;
    const double *R, *p;
} placement;

static int check_ref(mbd_reference_frame ref, const char *fn)
{
    if (ref != MBD_REF_WORLD && ref != MBD_REF_LOCAL && ref != MBD_REF_LOCAL_WORLD_ALIGNED)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: ref must be MBD_REF_WORLD, MBD_REF_LOCAL or "
                         "MBD_REF_LOCAL_WORLD_ALIGNED (got %d)", fn, (int)ref);
    return MBD_OK;
}

/* model, data and frame checked; the frame's placement into *pl */
static int frame_placement(const mbd_model *m, const mbd_data *d, int frame, placement *pl,
                           const char *fn)
{
    int rc = mbd__check_call(m, d, fn);
    if (rc)
        return rc;
    const mbd__frame *f = mbd__frame_get(m, frame, fn);
    if (!f)
        return MBD_ERR_ARGUMENT;
    pl->body = f->body;
    pl->R = f->R;
    pl->p = f->p;
    return MBD_OK;
}

static int point_placement(const mbd_model *m, const mbd_data *d, int body, const double *P,
                           placement *pl, const char *fn)
{
    int rc = mbd__check_call(m, d, fn);
    if (!rc)
        rc = mbd__check_body(m, body, fn);
    if (rc)
        return rc;
    if (!P)
        return mbd__fail(MBD_ERR_NULL, "%s: point is NULL", fn);
    if (mbd__find_nonfinite(P, 3) >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "%s: non-finite point", fn);
    pl->body = body;
    pl->R = identity3;
    pl->p = P;
    return MBD_OK;
}

/* The configuration: q's transforms (q NULL: the workspace's, if it holds one), and the
 * world poses. */
static int configure(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                     const char *fn)
{
    if (q) {
        int rc = mbd__check_state(m, q, qd, NULL, fn);
        if (rc)
            return rc;
        mbd__update_transforms(m, d, q);
    } else if (!d->q_valid) {
        return mbd__fail(MBD_ERR_MISUSE, "%s: q is NULL and the workspace holds no "
                         "configuration yet", fn);
    }
    mbd__update_poses(m, d);
    return MBD_OK;
}

/* world pose of the placement: R = R_b R_F (R may be NULL), p = p_b + R_b p_F */
MBD__INLINE void world_pose(const mbd_data *d, const placement *pl, double *R, double p[3])
{
    if (pl->body < 0) {
        if (R)
            memcpy(R, pl->R, 9 * sizeof *R);
        memcpy(p, pl->p, 3 * sizeof *p);
        return;
    }
    const double *Rb = d->R0[pl->body], *pb = d->p0[pl->body];
    if (R)
        mbd__mat3_mul(R, Rb, pl->R);
    mbd__mat3_vec(p, Rb, pl->p);
    for (int k = 0; k < 3; k++)
        p[k] += pb[k];
}

int mbd_frame_pose(const mbd_model *m, mbd_data *d, int frame, double R[9], double p[3])
{
    static const char *fn = "mbd_frame_pose";
    placement pl;
    int rc = frame_placement(m, d, frame, &pl, fn);
    if (!rc)
        rc = configure(m, d, NULL, NULL, fn);
    if (rc)
        return rc;
    double Rw[9], pw[3];
    world_pose(d, &pl, Rw, pw);
    if (R)
        memcpy(R, Rw, sizeof Rw);
    if (p)
        memcpy(p, pw, sizeof pw);
    return MBD_OK;
}

/* ---- Jacobians ---- */

/* the column (w, u at body k's origin) at the point x = arm + p_k: (w, u + w x arm), turned
 * into F's axes when RF is not NULL, stored as column `col` of the 6 x nv J */
MBD__INLINE void store_column(double *J, int nv, int col, const double w[3], const double u[3],
                                const double arm[3], const double *RF)
{
    double t[3], ux[3], wl[3], ul[3];
    mbd__cross3(t, w, arm);
    for (int c = 0; c < 3; c++)
        ux[c] = u[c] + t[c];
    const double *wo = w, *uo = ux;
    if (RF) {
        mbd__mat3t_vec(wl, RF, w);
        mbd__mat3t_vec(ul, RF, ux);
        wo = wl;
        uo = ul;
    }
    double *p = J + col;
    for (int c = 0; c < 3; c++) {
        p[c * nv] = wo[c];
        p[(3 + c) * nv] = uo[c];
    }
}

/* The columns of a spherical, floating or free joint of body k (world axes, poses valid):
 * the rotation columns R S_w, the translation columns (floating and free: the joint frame's
 * axes) R S_v, which for a root placed without a turn are the world's axes. */
MBD__INLINE void multi_columns(const mbd_model *m, const mbd_data *d, int k, const double arm[3],
                          const double *RF, double *J)
{
    const mbd_body *b = &m->body[k];
    const int nv = m->nv;
    const double *R = d->R0[k];
    static const double zero[3] = { 0.0, 0.0, 0.0 };
    const int ntrans = b->type == MBD_JOINT_SPHERICAL ? 0 : 3;
    for (int j = 0; j < b->nv; j++) {
        const double *s = d->S + 6 * (b->vadr + j);
        double v[3];
        if (j < ntrans) {
            /* a pure translation: (0, u), no moment arm */
            if (b->parent < 0 && !b->tree_rotates) {
                v[0] = v[1] = v[2] = 0.0;
                v[j] = 1.0;
            } else {
                mbd__mat3_vec(v, R, s + 3);
            }
            double *p = J + b->vadr + j;
            if (RF)
                mbd__mat3t_vec(v, RF, v);
            for (int c = 0; c < 3; c++) {
                p[c * nv] = 0.0;
                p[(3 + c) * nv] = v[c];
            }
        } else {
            mbd__mat3_vec(v, R, s);
            store_column(J, nv, b->vadr + j, v, zero, arm, RF);
        }
    }
}

/* J of the placement (poses valid): body k's DOF columns are X_0k S in world axes, the
 * linear part then taken at the world origin (WORLD) or at the frame's origin pF (the
 * others), and in the frame's axes for LOCAL. The linear part at point x is u + w x (x - p_k)
 * for a column (w, u at p_k). */
MBD__INLINE void jacobian(const mbd_model *m, const mbd_data *d, const placement *pl,
                          mbd_reference_frame ref, double *J)
{
    const int nv = m->nv;
    /* the path writes every column when it passes through every body (a chain) */
    if (pl->body < 0 || d->toolkit->depth[pl->body] != m->nbody)
        memset(J, 0, 6 * (size_t)nv * sizeof *J);
    double RF[9], pF[3];
    world_pose(d, pl, ref == MBD_REF_LOCAL ? RF : NULL, pF);
    if (ref == MBD_REF_WORLD)
        pF[0] = pF[1] = pF[2] = 0.0;
    const double *rot = ref == MBD_REF_LOCAL ? RF : NULL;
    for (int k = pl->body; k >= 0; k = m->body[k].parent) {
        const mbd_body *b = &m->body[k];
        const double *R = d->R0[k], *pk = d->p0[k];
        double arm[3] = { pF[0] - pk[0], pF[1] - pk[1], pF[2] - pk[2] };
        if (b->nv == 1) {
            /* S = [turns a; lead a] with the body's axis a */
            double ra[3], w[3], u[3];
            mbd__mat3_vec(ra, R, b->axis);
            for (int c = 0; c < 3; c++) {
                w[c] = b->turns * ra[c];
                u[c] = b->lead * ra[c];
            }
            store_column(J, nv, b->vadr, w, u, arm, rot);
        } else if (b->nv > 1) {
            multi_columns(m, d, k, arm, rot, J);
        }
    }
}

/* the configuration and J, compiled into each kernel set (kernels.h) */
MBD__INLINE int jacobian_copy(const int ks, const int far, const mbd_model *m, mbd_data *d,
                              const double *q, const placement *pl, mbd_reference_frame ref,
                              double *J, const char *fn)
{
    (void)ks, (void)far;   /* the same scalar code in every copy */
    int rc = check_ref(ref, fn);
    if (!rc && !J)
        rc = mbd__fail(MBD_ERR_NULL, "%s: J is NULL", fn);
    if (!rc && q)
        rc = mbd__check_state(m, q, NULL, NULL, fn);
    if (!rc && !q && !d->q_valid)
        rc = mbd__fail(MBD_ERR_MISUSE, "%s: q is NULL and the workspace holds no "
                       "configuration yet", fn);
    if (rc)
        return rc;
    if (q)
        mbd__joint_transforms(m, d, q);
    mbd__world_poses(m, d);
    jacobian(m, d, pl, ref, J);
    return MBD_OK;
}

#define JAC_PARAMS const mbd_model *m, mbd_data *d, const double *q, const placement *pl, \
    mbd_reference_frame ref, double *J, const char *fn
#define JAC_ARGS m, d, q, pl, ref, J, fn
MBD__KERNEL_COPIES(int, jacobian_call, jacobian_copy, JAC_PARAMS, JAC_ARGS)

/* With mimic joints: the full model's J at q's expansion, its columns folded, J_r = J G. */
static int any_jacobian(const mbd_model *m, mbd_data *d, const double *q, const placement *pl,
                        mbd_reference_frame ref, double *J, const char *fn)
{
    if (!mbd__mimic_on(m, d))
        return jacobian_call(m, d, q, pl, ref, J, fn);
    const double *qf = NULL;
    int rc = mbd__mimic_toolkit_state(m, d, q, NULL, &qf, NULL, fn);
    if (!rc && !J)
        rc = mbd__fail(MBD_ERR_NULL, "%s: J is NULL", fn);
    if (rc)
        return rc;
    double *Jf = mbd__mimic_jacobian_buffer(d);
    rc = jacobian_call(m, d, qf, pl, ref, Jf, fn);
    if (!rc)
        mbd__mimic_fold_columns(m, Jf, 6, J);
    return rc;
}

int mbd_frame_jacobian(const mbd_model *m, mbd_data *d, const double *q, int frame,
                       mbd_reference_frame ref, double *J)
{
    static const char *fn = "mbd_frame_jacobian";
    placement pl;
    int rc = frame_placement(m, d, frame, &pl, fn);
    return rc ? rc : any_jacobian(m, d, q, &pl, ref, J, fn);
}

int mbd_point_jacobian(const mbd_model *m, mbd_data *d, const double *q, int body,
                       const double P[3], mbd_reference_frame ref, double *J)
{
    static const char *fn = "mbd_point_jacobian";
    placement pl;
    int rc = point_placement(m, d, body, P, &pl, fn);
    return rc ? rc : any_jacobian(m, d, q, &pl, ref, J, fn);
}

/* a motion vector x in body k's axes at its origin into world axes at the world origin */
static void motion_to_world(const mbd_data *d, int k, const double x[6], double out[6])
{
    double t[3];
    mbd__mat3_vec(out, d->R0[k], x);
    mbd__mat3_vec(out + 3, d->R0[k], x + 3);
    mbd__cross3(t, d->p0[k], out);
    for (int c = 0; c < 3; c++)
        out[3 + c] += t[c];
}

/* The body's spatial velocity v and bias acceleration a (at qdd = 0), world axes at the world
 * origin (transforms and poses of q valid). In world axes a = sum_j (X_0j cJ_j + v_parent(j) x
 * vJ_j) with v_parent(j) the sum of the vJ before j on the path; walking from the body to the
 * root, the vJ after j are summed in v, so that sum_j v_parent(j) x vJ_j = sum_k vJ_k x (sum of
 * the vJ after k) takes one pass. */
static void bias_motion(const mbd_model *m, mbd_data *d, int body, const double *q,
                        const double *qd, double v[6], double a[6])
{
    memset(v, 0, 6 * sizeof *v);
    memset(a, 0, 6 * sizeof *a);
    for (int k = body; k >= 0; k = m->body[k].parent) {
        const mbd_body *b = &m->body[k];
        if (b->nv == 0)
            continue;
        double vJ[6], cJ[6], vw[6], t[6];
        if (b->nv == 1) {
            const double *s = d->S + 6 * b->vadr;
            for (int c = 0; c < 6; c++)
                vJ[c] = s[c] * qd[b->vadr];
        } else {
            /* rewrites X and S of the same q, as mbd__update_transforms wrote them */
            mbd__joint_calc_multi(b, q + b->qadr, d->trig + 2 * b->angle, qd + b->vadr, NULL,
                                  &d->X[k], d->S + 6 * b->vadr, vJ, cJ);
            motion_to_world(d, k, cJ, t);
            for (int c = 0; c < 6; c++)
                a[c] += t[c];
        }
        motion_to_world(d, k, vJ, vw);
        mbd__cross_motion(t, vw, v);
        for (int c = 0; c < 6; c++) {
            a[c] += t[c];
            v[c] += vw[c];
        }
    }
}

/* world-axes, world-origin spatial velocity v and acceleration a (a may be NULL) of the body
 * carrying a placement whose world pose is (RF, pF), in the convention ref: at the world
 * origin (WORLD) or at pF (the others), in world axes or F's (LOCAL). Pinocchio's definitions:
 * LOCAL_WORLD_ALIGNED is LOCAL turned into world axes, the acceleration spatial in all three. */
static void express(mbd_reference_frame ref, const double RF[9], const double pF[3],
                    const double v[6], const double *a, double vout[6], double *aout)
{
    if (ref == MBD_REF_WORLD) {
        memcpy(vout, v, 6 * sizeof *v);
        if (a)
            memcpy(aout, a, 6 * sizeof *a);
        return;
    }
    /* at the frame's origin: x_lin + x_ang x pF */
    double vp[3], ap[3], t[3];
    mbd__cross3(t, v, pF);
    for (int c = 0; c < 3; c++)
        vp[c] = v[3 + c] + t[c];
    if (a) {
        mbd__cross3(t, a, pF);
        for (int c = 0; c < 3; c++)
            ap[c] = a[3 + c] + t[c];
    }
    if (ref == MBD_REF_LOCAL) {
        mbd__mat3t_vec(vout, RF, v);
        mbd__mat3t_vec(vout + 3, RF, vp);
        if (a) {
            mbd__mat3t_vec(aout, RF, a);
            mbd__mat3t_vec(aout + 3, RF, ap);
        }
        return;
    }
    memcpy(vout, v, 3 * sizeof *v);
    memcpy(vout + 3, vp, 3 * sizeof *v);
    if (a) {
        memcpy(aout, a, 3 * sizeof *a);
        memcpy(aout + 3, ap, 3 * sizeof *a);
    }
}

/* the classical acceleration [omegadot; pddot] of F's origin in world axes (axes WORLD) or
 * F's (BODY), from the spatial v, a (world axes, world origin): pddot = a_lin + alpha x pF +
 * omega x pdot */
static void classical(mbd_axes axes, const double RF[9], const double pF[3], const double v[6],
                      const double a[6], double out[6])
{
    double vl[6], al[6], t[3];
    express(MBD_REF_LOCAL_WORLD_ALIGNED, RF, pF, v, a, vl, al);
    mbd__cross3(t, vl, vl + 3);
    for (int c = 0; c < 3; c++)
        al[3 + c] += t[c];
    if (axes == MBD_AXES_WORLD) {
        memcpy(out, al, sizeof al);
    } else {
        mbd__mat3t_vec(out, RF, al);
        mbd__mat3t_vec(out + 3, RF, al + 3);
    }
}

static int check_axes(mbd_axes axes, const char *fn)
{
    if (axes != MBD_AXES_WORLD && axes != MBD_AXES_BODY)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: axes must be MBD_AXES_WORLD or MBD_AXES_BODY "
                         "(the frame's axes)", fn);
    return MBD_OK;
}

static int jacobian_dot_call(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                             const placement *pl, mbd_reference_frame ref, double jdot_qd[6],
                             double velocity[6], const char *fn)
{
    int rc = check_ref(ref, fn);
    if (!rc && (!q || !qd || !jdot_qd))
        rc = mbd__fail(MBD_ERR_NULL, "%s: q, qd and jdot_qd are required", fn);
    /* with mimic joints the full Jdot times qd_full = G qd_r: G is constant */
    if (!rc && mbd__mimic_on(m, d))
        rc = mbd__mimic_toolkit_state(m, d, q, qd, &q, &qd, fn);
    if (!rc)
        rc = configure(m, d, q, qd, fn);
    if (rc)
        return rc;
    double v[6], a[6], RF[9], pF[3], vout[6];
    bias_motion(m, d, pl->body, q, qd, v, a);
    world_pose(d, pl, RF, pF);
    express(ref, RF, pF, v, a, vout, jdot_qd);
    if (velocity)
        memcpy(velocity, vout, sizeof vout);
    return MBD_OK;
}

int mbd_frame_jacobian_dot_qd(const mbd_model *m, mbd_data *d, const double *q,
                              const double *qd, int frame, mbd_reference_frame ref,
                              double jdot_qd[6], double velocity[6])
{
    static const char *fn = "mbd_frame_jacobian_dot_qd";
    placement pl;
    int rc = frame_placement(m, d, frame, &pl, fn);
    return rc ? rc : jacobian_dot_call(m, d, q, qd, &pl, ref, jdot_qd, velocity, fn);
}

int mbd_point_jacobian_dot_qd(const mbd_model *m, mbd_data *d, const double *q,
                              const double *qd, int body, const double P[3],
                              mbd_reference_frame ref, double jdot_qd[6], double velocity[6])
{
    static const char *fn = "mbd_point_jacobian_dot_qd";
    placement pl;
    int rc = point_placement(m, d, body, P, &pl, fn);
    return rc ? rc : jacobian_dot_call(m, d, q, qd, &pl, ref, jdot_qd, velocity, fn);
}

int mbd_frame_classical_bias(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                             int frame, mbd_axes axes, double bias[6])
{
    static const char *fn = "mbd_frame_classical_bias";
    placement pl;
    int rc = frame_placement(m, d, frame, &pl, fn);
    if (!rc)
        rc = check_axes(axes, fn);
    if (!rc && (!q || !qd || !bias))
        rc = mbd__fail(MBD_ERR_NULL, "%s: q, qd and bias are required", fn);
    if (!rc && mbd__mimic_on(m, d))
        rc = mbd__mimic_toolkit_state(m, d, q, qd, &q, &qd, fn);
    if (!rc)
        rc = configure(m, d, q, qd, fn);
    if (rc)
        return rc;
    double v[6], a[6], RF[9], pF[3];
    bias_motion(m, d, pl.body, q, qd, v, a);
    world_pose(d, &pl, RF, pF);
    classical(axes, RF, pF, v, a, bias);
    return MBD_OK;
}

/* ---- velocities and accelerations after mbd_kinematics ---- */

static int kinematics_query(const mbd_model *m, mbd_data *d, int frame, const double *out,
                            placement *pl, const char *fn)
{
    int rc = frame_placement(m, d, frame, pl, fn);
    if (!rc && !out)
        rc = mbd__fail(MBD_ERR_NULL, "%s: output is NULL", fn);
    if (!rc && !d->kin_valid)
        rc = mbd__fail(MBD_ERR_MISUSE, "%s: velocities and accelerations need mbd_kinematics", fn);
    if (!rc)
        mbd__update_poses(m, d);
    return rc;
}

/* the body's velocity and acceleration, world axes at the world origin (zero for the world) */
static void body_motion_world(const mbd_data *d, int body, double v[6], double a[6])
{
    if (body < 0) {
        memset(v, 0, 6 * sizeof *v);
        memset(a, 0, 6 * sizeof *a);
        return;
    }
    motion_to_world(d, body, d->v[body], v);
    motion_to_world(d, body, d->a[body], a);
}

int mbd_frame_velocity(const mbd_model *m, mbd_data *d, int frame, mbd_reference_frame ref,
                       double vout[6])
{
    static const char *fn = "mbd_frame_velocity";
    placement pl;
    int rc = kinematics_query(m, d, frame, vout, &pl, fn);
    if (!rc)
        rc = check_ref(ref, fn);
    if (rc)
        return rc;
    double v[6], a[6], RF[9], pF[3];
    body_motion_world(d, pl.body, v, a);
    world_pose(d, &pl, RF, pF);
    express(ref, RF, pF, v, NULL, vout, NULL);
    return MBD_OK;
}

int mbd_frame_acceleration(const mbd_model *m, mbd_data *d, int frame, mbd_reference_frame ref,
                           double aout[6])
{
    static const char *fn = "mbd_frame_acceleration";
    placement pl;
    int rc = kinematics_query(m, d, frame, aout, &pl, fn);
    if (!rc)
        rc = check_ref(ref, fn);
    if (rc)
        return rc;
    double v[6], a[6], RF[9], pF[3], vout[6];
    body_motion_world(d, pl.body, v, a);
    world_pose(d, &pl, RF, pF);
    express(ref, RF, pF, v, a, vout, aout);
    return MBD_OK;
}

int mbd_frame_classical_acceleration(const mbd_model *m, mbd_data *d, int frame, mbd_axes axes,
                                     double aout[6])
{
    static const char *fn = "mbd_frame_classical_acceleration";
    placement pl;
    int rc = kinematics_query(m, d, frame, aout, &pl, fn);
    if (!rc)
        rc = check_axes(axes, fn);
    if (rc)
        return rc;
    double v[6], a[6], RF[9], pF[3];
    body_motion_world(d, pl.body, v, a);
    world_pose(d, &pl, RF, pF);
    classical(axes, RF, pF, v, a, aout);
    return MBD_OK;
}

/* ---- the centre of mass ---- */

int mbd_center_of_mass_jacobian(const mbd_model *m, mbd_data *d, const double *q,
                                double com[3], double *Jc)
{
    static const char *fn = "mbd_center_of_mass_jacobian";
    int rc = mbd__check_call(m, d, fn);
    if (!rc && (!q || !Jc))
        rc = mbd__fail(MBD_ERR_NULL, "%s: q and Jc are required", fn);
    double *Jr = NULL;
    if (!rc && mbd__mimic_on(m, d)) {
        /* the full model's Jc at q's expansion, then Jc_r = Jc G */
        rc = mbd__mimic_toolkit_state(m, d, q, NULL, &q, NULL, fn);
        Jr = Jc;
        Jc = mbd__mimic_jacobian_buffer(d);
    }
    if (!rc)
        rc = configure(m, d, q, NULL, fn);
    if (rc)
        return rc;
    /* each subtree's first moment sum m_i c_i (world) and mass, leaves to root */
    double (*sub)[4] = d->toolkit->sub;
    for (int i = 0; i < m->nbody; i++) {
        const mbd_inertia *I = &m->inertia[i];
        mbd__mat3_vec(sub[i], d->R0[i], I->h);
        for (int c = 0; c < 3; c++)
            sub[i][c] += I->m * d->p0[i][c];
        sub[i][3] = I->m;
    }
    double total[4] = { 0.0, 0.0, 0.0, 0.0 };
    for (int i = m->nbody - 1; i >= 0; i--) {
        int p = m->body[i].parent;
        double *dst = p >= 0 ? sub[p] : total;
        for (int c = 0; c < 4; c++)
            dst[c] += sub[i][c];
    }
    if (!(total[3] > 0.0))
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: the model has no mass", fn);
    /* a DOF of body k moves its subtree rigidly: the subtree's first moment changes by
       m_sub u + w x (h_sub - m_sub p_k) for the column (w, u at p_k) */
    const int nv = m->nv;
    const double inv = 1.0 / total[3];
    for (int k = 0; k < m->nbody; k++) {
        const mbd_body *b = &m->body[k];
        double r[3];
        for (int c = 0; c < 3; c++)
            r[c] = sub[k][c] - sub[k][3] * d->p0[k][c];
        for (int j = 0; j < b->nv; j++) {
            const double *s = d->S + 6 * (b->vadr + j);
            double w[3], u[3], t[3];
            mbd__mat3_vec(w, d->R0[k], s);
            mbd__mat3_vec(u, d->R0[k], s + 3);
            mbd__cross3(t, w, r);
            for (int c = 0; c < 3; c++)
                Jc[c * nv + b->vadr + j] = (sub[k][3] * u[c] + t[c]) * inv;
        }
    }
    if (Jr)
        mbd__mimic_fold_columns(m, Jc, 3, Jr);
    if (com)
        for (int c = 0; c < 3; c++)
            com[c] = total[c] * inv;
    return MBD_OK;
}
