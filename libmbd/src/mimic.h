/* mimic.h - mimic joints as couplings: the reduced-coordinate layer (mimic.c, docs/api.md).
 *
 * A body whose definition names a mimic_body has no DOF of its own: its joint coordinate is
 * q_m = multiplier q_p + offset of its primary p's 1-DOF joint (chains composed to the root
 * primary). The model keeps its full coordinates for the algorithms (m->nq, m->nv, the body
 * addresses); the public functions that take or return state vectors see the reduced ones,
 * through the hooks at their first lines:
 *     q_full = G q_r + offset, qd_full = G qd_r, qdd_full = G qdd_r,
 *     tau_r = G^T tau_full, M_r = G^T M G,
 * with G the nv x n_r map holding one nonzero per row (index and multiplier). Forward dynamics
 * solves M_r qdd_r = tau_r - G^T h by a dense Cholesky factorisation: the tree-sparse pattern
 * of M does not survive the coupling. Not installed. */
#ifndef MBD_MIMIC_H
#define MBD_MIMIC_H

#include "internal.h"

struct mbd__mimic {
    int n;                   /* reduced coordinates, = reduced DOFs (no free joints) */
    int *index;              /* nv: the reduced DOF that drives each full DOF */
    double *mult, *offset;   /* nv: q_full[k] = mult[k] q_r[index[k]] + offset[k] */
    int *full_of;            /* n: the full DOF of each reduced one */
    int *body_adr;           /* nbody: each body's first reduced DOF (a mimic's: its primary's) */
};

struct mbd__mimic_work {
    int inner;               /* set while the full-coordinate algorithms run on this workspace */
    int factor_valid;        /* L holds the Cholesky factor of the last mbd_mass_factor */
    double *q, *qd, *qdd, *tau;   /* nv each: the expanded vectors */
    double *M;               /* nv x nv */
    double *L;               /* n x n: M_r, then its Cholesky factor (lower triangle) */
    double *h;               /* n */
    double *J;               /* 6 x nv: a full-coordinate Jacobian before its columns fold */
};

/* The hooks' test: the model has couplings and this call is not one the layer makes itself. */
static inline int mbd__mimic_on(const mbd_model *m, const mbd_data *d)
{
    return m && m->mimic && !(d && d->mimic && d->mimic->inner);
}

/* ---- building (model.c, data.c) ---- */
/* The mimic fields of a definition being added as body `id`: MBD_OK or MBD_ERR_ARGUMENT. */
int mbd__mimic_check_def(const mbd_model *m, const char *name, const mbd_body_def *d);
/* At the start of finalize: every primary exists, is 1-DOF, no cycle; no free joints with
 * mimics. MBD_OK when there is no mimic at all. */
int mbd__mimic_check(const mbd_model *m);
/* At the end of finalize (full addresses set): the coupling, or m->mimic NULL without mimics. */
int mbd__mimic_build(mbd_model *m);
void mbd__mimic_free(struct mbd__mimic *c);
/* The workspace's buffers (NULL on failure). */
struct mbd__mimic_work *mbd__mimic_work_create(const mbd_model *m);
void mbd__mimic_work_free(struct mbd__mimic_work *w);

/* ---- queries in reduced coordinates (model.c) ---- */
int mbd__mimic_nv(const mbd_model *m);
const char *mbd__mimic_dof_name(const mbd_model *m, int dof);
int mbd__mimic_body_dof_address(const mbd_model *m, int body);
int mbd__mimic_body_dof_count(const mbd_model *m, int body);

/* ---- the algorithms in reduced coordinates ---- */
int mbd__mimic_kinematics(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                          const double *qdd);
int mbd__mimic_inverse_dynamics(const mbd_model *m, mbd_data *d, const double *q,
                                const double *qd, const double *qdd, const mbd_load *loads,
                                int nloads, double *tau);
int mbd__mimic_bias_forces(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                           double *h);
int mbd__mimic_mass_matrix(const mbd_model *m, mbd_data *d, const double *q, double *M);
int mbd__mimic_forward_dynamics(const mbd_model *m, mbd_data *d, const double *q,
                                const double *qd, const double *tau, const mbd_load *loads,
                                int nloads, double *qdd, const char *fn);
int mbd__mimic_mass_factor(const mbd_model *m, mbd_data *d, const double *q);
int mbd__mimic_mass_solve(const mbd_model *m, mbd_data *d, double *x, int ncols);
int mbd__mimic_energy(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                      double *kinetic, double *potential);
int mbd__mimic_center_of_mass(const mbd_model *m, mbd_data *d, const double *q,
                              double com[3], double *mass);
int mbd__mimic_momentum(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                        const double point[3], double momentum[6]);
/* the configuration functions: every reduced coordinate is a joint coordinate (no quaternion) */
int mbd__mimic_neutral_configuration(const mbd_model *m, double *q);
int mbd__mimic_integrate_configuration(const mbd_model *m, const double *q, const double *v,
                                       double dt, double *q_out);
int mbd__mimic_configuration_difference(const mbd_model *m, const double *q0,
                                        const double *q1, double dt, double *v);
/* ---- the toolkit's Jacobians (jacobian.c) ---- */
/* q and qd (each may be NULL) of the reduced size, checked and expanded: *qf and *qdf point at
 * the full vectors, NULL where the argument was NULL (qdf may be NULL when qd is). */
int mbd__mimic_toolkit_state(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                             const double **qf, const double **qdf, const char *fn);
/* the workspace's 6 x nv buffer for a full-coordinate Jacobian */
double *mbd__mimic_jacobian_buffer(mbd_data *d);
/* Jr = Jf G for a rows x nv row-major Jf: each mimic DOF's column folds into its primary's,
 * times the multiplier (qd_full = G qd_r, so v = Jf qd_full = Jr qd_r) */
void mbd__mimic_fold_columns(const mbd_model *m, const double *Jf, int rows, double *Jr);
/* what the layer does not support: MBD_ERR_ARGUMENT naming fn */
int mbd__mimic_unsupported(const char *fn);

#endif
