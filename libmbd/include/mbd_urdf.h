/*
 * mbd_urdf.h - loading libmbd models from URDF files (docs/urdf.md).
 *
 * The loader reads links (<inertial>) and joints (revolute, continuous, prismatic, fixed,
 * floating, planar; <mimic> couplings) and builds a finalised model with one body per link,
 * added parent before child. Real-file defects (docs/urdf.md): inertia tensors indefinite
 * beyond a physical tolerance are repaired with a warning, unexpanded xacro is refused. Everything that is not dynamics (visual, collision, gazebo, transmission, sensor,
 * material, mesh) is ignored. URDF's rpy angles are fixed-axis, R = Rz(yaw) Ry(pitch) Rx(roll);
 * the loader converts them to the Tait-Bryan placements of mbd_body_def.
 */
#ifndef MBD_URDF_H
#define MBD_URDF_H

#include <stddef.h>

#include "mbd.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct mbd_urdf_options {
    /* nonzero: attach the root link to the world with MBD_JOINT_FLOATING; its DOFs are
       base.x base.y base.z base.theta base.psi base.phi. Zero: the root link is fixed. */
    int floating_base;
    /* nonzero (default): merge the child of every fixed joint into its parent body, inertias
       combined exactly; mbd_model_find_body of a merged link is then -1 */
    int merge_fixed;
    /* nonzero: reject indefinite inertia tensors, triangle-inequality violations, point
       masses and massless bodies (MBD_ERR_INERTIA) instead of loading them with a warning
       (an indefinite tensor: repaired to the nearest PSD one) */
    int strict;
    /* nonzero: every revolute, continuous or prismatic joint whose child subtree is rigid
       and has no inertia along the joint (no mass for a prismatic joint, no moment about
       the axis for a revolute one: a massless finger link) becomes a fixed joint, with a
       warning per frozen joint; such a DOF makes forward dynamics singular. Leaves first,
       so a chain of massless links freezes whole. Joints in a mimic coupling never freeze. */
    int freeze_massless;
    /* >= 0: the armature (mbd_body_def.armature, rotor inertia on the joint coordinate,
       kg m^2 or kg) of every 1-DOF joint, as URDF has none; negative: MBD_ERR_ARGUMENT */
    double armature_default;
    /* nonzero: <mimic> joints become independent DOFs, as if the element were absent
       (a warning per mimic joint); zero (default): each mimic joint's coordinate is coupled
       to its primary's, q = multiplier q_primary + offset, with no DOF of its own */
    int no_mimic;
} mbd_urdf_options;

/* floating_base 0, merge_fixed 1, strict 0, freeze_massless 0, armature_default 0, no_mimic 0 */
MBD_API mbd_urdf_options mbd_urdf_default_options(void);

/* Loads a URDF into a new finalised model (options NULL: the defaults); *out is NULL on error.
 * Returns MBD_OK, MBD_WARNING (loaded with warnings, see mbd_model_warnings; each names its
 * link or joint), or an error (MBD_ERR_PARSE, MBD_ERR_IO, MBD_ERR_INERTIA, MBD_ERR_NOMEM, MBD_ERR_NULL)
 * with mbd_last_message() naming the element and its line as "SOURCE:LINE: ...". */
MBD_API int mbd_urdf_load_file(const char *path, const mbd_urdf_options *options, mbd_model **out);
/* The same from memory: xml need not be NUL-terminated; messages name the source "<string>". */
MBD_API int mbd_urdf_load_string(const char *xml, size_t length, const mbd_urdf_options *options,
                                 mbd_model **out);

#ifdef __cplusplus
}
#endif

#endif /* MBD_URDF_H */
