/* toolkit.h - the frames' storage in the model (frames.c) and the work arrays the toolkit's
 * queries use in the workspace (jacobian.c). */
#ifndef MBD_TOOLKIT_INTERNAL_H
#define MBD_TOOLKIT_INTERNAL_H

#include "internal.h"
#include "mbd_toolkit.h"

typedef struct mbd__frame {
    int body;          /* MBD_WORLD or a body id */
    double R[9];       /* frame axes in body coordinates, row-major */
    double p[3];       /* origin in body coordinates */
    char *name;        /* owned */
} mbd__frame;

struct mbd__frame_set {
    int count, cap;
    mbd__frame *frame;
};

struct mbd__toolkit_work {
    double (*sub)[4];  /* per body: its subtree's first moment (world) and mass */
    double *tau;       /* nv: forward dynamics' tau less friction (friction.c) */
    int *depth;        /* nbody: the number of bodies on each body's path to the root, itself
                          included (jacobian.c) */
};

/* Adds a frame with its rotation given as a matrix (the URDF loader's merged links). */
int mbd__frame_add(mbd_model *m, int body, const double pos[3], const double R[9],
                   const char *name, int *id);
/* The frame, or NULL (with a message naming fn) for a bad id. */
const mbd__frame *mbd__frame_get(const mbd_model *m, int frame, const char *fn);

#endif
