/*
 * hdrive_model.c - the H-drive (paper, appendix B) built through the public libmbd API.
 *
 *   platform: floating joint from the world, q[0..5] = x_p y_p z_p theta_p psi_p phi_p;
 *             body frame at the geometric centre, centre of mass at r1lcl (eq 24)
 *   beam:     prismatic joint along the platform's e2 at r21, q[6] = y_LM (eq 25)
 *   arm:      revolute joint about the beam's e3 at r32, q[7] = phi_RM (eqs 26, 29)
 *   frame "tool" on the arm at its tool point
 */
#include <string.h>

#include "hdrive.h"

int hdrive_build_model(const hdrive_params *p, mbd_model **out)
{
    if (!out)
        return MBD_ERR_NULL;
    *out = NULL;
    if (!p)
        return MBD_ERR_NULL;
    mbd_model *m = mbd_model_create();
    if (!m)
        return MBD_ERR_NOMEM;

    int warn = 0;
    int st;
    const double g[3] = {0.0, 0.0, -p->gravity};
    st = mbd_model_set_gravity(m, g);
    if (st < 0)
        goto fail;

    /* platform: 6-DOF floating joint; the joint frame is the world frame */
    mbd_body_def d = mbd_body_default();
    d.name = HDRIVE_BODY_PLATFORM;
    d.joint_name = "platform";
    d.parent = MBD_WORLD;
    d.joint = MBD_JOINT_FLOATING;
    d.mass = p->m1;
    memcpy(d.com, p->r1lcl, sizeof d.com);
    memcpy(d.inertia, p->J1, sizeof d.inertia);
    int platform;
    st = mbd_model_add_body(m, &d, &platform);
    if (st < 0)
        goto fail;
    warn |= st;

    /* beam: slides by y_LM along the platform's e2; at y_LM = 0 its frame is at r21 */
    d = mbd_body_default();
    d.name = HDRIVE_BODY_BEAM;
    d.joint_name = "y_LM";
    d.parent = platform;
    d.joint = MBD_JOINT_PRISMATIC;
    d.axis[0] = 0.0;
    d.axis[1] = 1.0;
    d.axis[2] = 0.0;
    memcpy(d.pos, p->r21, sizeof d.pos);
    d.mass = p->m2;
    memcpy(d.com, p->r2lcl, sizeof d.com);
    memcpy(d.inertia, p->J2, sizeof d.inertia);
    d.friction = p->lin_friction;   /* hdrive_friction_params reads the parameters instead */
    int beam;
    st = mbd_model_add_body(m, &d, &beam);
    if (st < 0)
        goto fail;
    warn |= st;

    /* rotor + arm: turns by phi_RM about the beam's e3, joint at r32 in beam axes */
    d = mbd_body_default();
    d.name = HDRIVE_BODY_ARM;
    d.joint_name = "phi_RM";
    d.parent = beam;
    d.joint = MBD_JOINT_REVOLUTE;
    d.axis[0] = 0.0;
    d.axis[1] = 0.0;
    d.axis[2] = 1.0;
    memcpy(d.pos, p->r32, sizeof d.pos);
    d.mass = p->m3;
    memcpy(d.com, p->r3lcl, sizeof d.com);
    memcpy(d.inertia, p->J3, sizeof d.inertia);
    d.friction = p->rot_friction;
    int arm;
    st = mbd_model_add_body(m, &d, &arm);
    if (st < 0)
        goto fail;
    warn |= st;
    /* the tool point on the arm */
    st = mbd_model_add_frame(m, arm, p->tool, NULL, HDRIVE_FRAME_TOOL, NULL);
    if (st < 0)
        goto fail;

    st = mbd_model_finalize(m);
    if (st < 0)
        goto fail;
    warn |= st;
    *out = m;
    return warn > 0 ? MBD_WARNING : MBD_OK;

fail:
    mbd_model_free(m);
    return st;
}
