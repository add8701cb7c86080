/* urdf_internal.h - what the two halves of the URDF loader share: the records of the file
 * (urdf_parse.c fills them with expat) and the failure helper (urdf_build.c turns the
 * records into a model). Not installed. */
#ifndef MBD_URDF_INTERNAL_H
#define MBD_URDF_INTERNAL_H

#include <expat.h>

#include "internal.h"
#include "mbd_urdf.h"

/* ---- records of the file ---------------------------------------------------------------- */

enum urdf_type { U_REVOLUTE, U_CONTINUOUS, U_PRISMATIC, U_FIXED, U_FLOATING, U_PLANAR };

typedef struct ulink {
    char *name;
    unsigned long line, inertia_line;
    int has_inertial;
    double mass, com[3], I[9];     /* I about the centre of mass, link axes */
    int parent_joint;              /* the joint whose child this is, -1 */
    char *note;                    /* the warning of a repaired inertia (owned), or NULL */
} ulink;

typedef struct ujoint {
    char *name, *parent_name, *child_name;
    unsigned long line, parent_line, child_line, axis_line;
    enum urdf_type type;
    int parent, child;             /* link indices */
    double xyz[3], rpy[3], axis[3];
    int has_limit;
    double lower, upper, effort, velocity, damping, friction;
    unsigned seen;                 /* child elements met, for duplicates (bit per kind) */
    char *note;                    /* the warning of a frozen or mimic joint (owned), or NULL */
    int keep;                      /* never frozen (in a mimic coupling) */
    char *mimic_name;              /* <mimic joint=...> (owned), or NULL */
    unsigned long mimic_line;
    double mimic_multiplier, mimic_offset;
    int mimic;                     /* the primary's joint index once resolved, or -1 */
} ujoint;

typedef struct urdf {
    const char *source;            /* file name, or "<string>", for messages */
    mbd_urdf_options opt;
    int status;                    /* first error, or 0 */
    XML_Parser xml;
    int depth, skip;               /* skip: depth of an ignored subtree (0: none) */
    unsigned long robot_line;
    int in_link, in_joint, in_inertial;
    unsigned inertial_seen;
    double in_xyz[3], in_rpy[3], in_raw[6];
    ulink *link;
    ujoint *joint;
    int nlink, caplink, njoint, capjoint;
    char saved_message[512];       /* mbd_last_message() on entry, given back on success */
    double length_scale;           /* the model's length scale for the inertia checks */
} urdf;

/* Records the first failure as "SOURCE:LINE: message" (line 0: no line), stops the parser,
 * returns status. */
int mbd__urdf_fail(urdf *u, int status, unsigned long line, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
int mbd__urdf_nomem(urdf *u);
/* after parsing (u->xml is freed here): the tree, the bodies, the model; frees the records */
int mbd__urdf_finish(urdf *u, mbd_model **out);
void mbd__urdf_free_records(urdf *u);

#endif
