/*
 * mbd_derivatives.h - derivatives of the dynamics, the inertial-parameter regressor and
 * identification of the inertial parameters from measurements.
 *
 * Matrices are row-major. Derivatives with respect to q are taken in the velocity space:
 * column j is d/dt of the function along q (+) t e_j (mbd_integrate_configuration), which for
 * every joint but the free joint is the partial derivative with respect to q_j; for a free
 * joint the columns are its translation in parent axes and its rotation about the body's
 * own axes (the same as its velocity coordinates). The angular entries of tau of a
 * spherical, floating or free joint are those of mbd_inverse_dynamics (Tait-Bryan joints:
 * E^T n, conjugate to the angle rates, not torques).
 */
#ifndef MBD_DERIVATIVES_H
#define MBD_DERIVATIVES_H

#include "mbd.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- derivatives of inverse and forward dynamics ---------------------------------------- */

/* dtau/dq and dtau/dqd (each nv x nv; either may be NULL) of
 * tau = mbd_inverse_dynamics(q, qd, qdd, loads) by a recursive algorithm, O(n d) for n DOFs
 * at tree depth d (dtau/dqdd is the mass matrix). Loads are held as given: a world-axes
 * point or vector stays fixed in the world while q moves, a body-axes one moves with its
 * body. qd, qdd may be NULL (zero). */
MBD_API int mbd_inverse_dynamics_derivatives(const mbd_model *model, mbd_data *data,
                                             const double *q, const double *qd,
                                             const double *qdd, const mbd_load *loads,
                                             int nloads, double *dtau_dq, double *dtau_dqd);

/* The same for the base wrench (mbd_base_wrench: world axes about the world origin,
 * [torque; force]): dw/dq and dw/dqd, each 6 x nv (either may be NULL). */
MBD_API int mbd_base_wrench_derivatives(const mbd_model *model, mbd_data *data,
                                        const double *q, const double *qd, const double *qdd,
                                        const mbd_load *loads, int nloads, double *dw_dq,
                                        double *dw_dqd);

/* Derivatives with respect to the loads' vectors at q: dtau/dload (nv x 6 nloads) and the
 * base wrench's dw/dload (6 x 6 nloads; either may be NULL). Load l's six columns are its
 * torque (x, y, z) then its force (x, y, z), in the load's vector_axes; the point is held. */
MBD_API int mbd_load_derivatives(const mbd_model *model, mbd_data *data, const double *q,
                                 const mbd_load *loads, int nloads, double *dtau_dload,
                                 double *dw_dload);

/* Forward dynamics qdd = M^-1 (tau + J^T loads - h) (into qdd, which may be NULL) and its
 * derivatives: dqdd/dq = -M^-1 dtau/dq, dqdd/dqd = -M^-1 dtau/dqd (at that qdd) and
 * dqdd/dtau = M^-1 (each nv x nv, any may be NULL), through the tree-sparse factorisation of
 * mbd_mass_factor (whose limit on the factor's size applies). */
MBD_API int mbd_forward_dynamics_derivatives(const mbd_model *model, mbd_data *data,
                                             const double *q, const double *qd,
                                             const double *tau, const mbd_load *loads,
                                             int nloads, double *qdd, double *dqdd_dq,
                                             double *dqdd_dqd, double *dqdd_dtau);

/* ---- the inertial-parameter regressor ----------------------------------------------------- *
 * Body i's ten inertial parameters, at pi + 10 i, in this order: m, m c_x, m c_y, m c_z,
 * then the inertia about the body origin in body axes, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz
 * (the model's c and inertia are about the centre of mass: I_o = I_c + m (|c|^2 1 - c c^T)).
 * tau and the base wrench are linear in them. */

/* Y (nv x 10 nbody) with tau = Y pi = mbd_inverse_dynamics(q, qd, qdd) without loads (and
 * without the joints' armature, which adds armature_k qdd_k to tau_k: not a body's), and
 * Y_base (6 x 10 nbody) with Y_base pi = mbd_base_wrench (world axes about the world origin,
 * [torque; force]); either may be NULL; qd, qdd may be NULL (zero). Loads, which do not
 * depend on the parameters, add -J^T F to tau and -F to the base wrench. */
MBD_API int mbd_regressor(const mbd_model *model, mbd_data *data, const double *q,
                          const double *qd, const double *qdd, double *Y, double *Y_base);

/* The model's parameter vector (10 nbody). */
MBD_API int mbd_model_parameters(const mbd_model *model, double *pi);

/* A new finalised model, the same as model but with the inertial parameters pi (its bodies'
 * mass, centre of mass and inertia about it), in *out (free with mbd_model_free). The
 * library's inertia checks apply: MBD_ERR_INERTIA for a negative mass, a first moment
 * without mass or an indefinite inertia (the message names the body), MBD_WARNING when a
 * body was added with a warning (triangle inequality; the model is built). */
MBD_API int mbd_model_with_parameters(const mbd_model *model, const double *pi,
                                      mbd_model **out);

/* ---- base parameters and identification ------------------------------------------------- *
 * A stacked regressor W (rows x cols, row-major) is the rows of Y or Y_base over many
 * samples, for the columns of the parameters to identify (10 per body, the order above).
 * These functions are not for control loops: they allocate their scratch. */

/* The base parameters of W: QR with column pivoting finds its rank r (columns whose pivot is
 * above tol times the first; tol <= 0: 1e-9) and r independent columns (independent, r
 * entries of cols); K (r x cols, row-major; room for cols x cols) maps parameters to base
 * parameters, beta = K pi, with W pi = W[:, independent] beta for every pi. */
MBD_API int mbd_base_parameters(const double *W, int rows, int cols, double tol, int *rank,
                                int *independent, double *K);

typedef struct mbd_identification {
    int rank;              /* number of base parameters */
    double condition;      /* 2-norm condition number of the weighted base regressor with
                              its columns scaled to unit norm */
    double residual_rms;   /* weighted RMS of W_B beta - y */
    int physical;          /* 1 if the least-squares parameters (nearest the prior) are physical */
    double min_eigenvalue; /* their smallest pseudo-inertia eigenvalue (kg m^2): < 0 not physical */
    int worst_body;        /* the body (column block) where it is, or -1 */
    int iterations;        /* projections used when not physical (0 otherwise) */
    double base_mismatch;  /* |K pi - beta| / |beta| for the returned pi */
    /* set by the caller (mbd_identify reads these two and fills the rest): */
    double *std_dev;       /* NULL, or rank doubles for the standard deviations of beta, from
                              the weighted residual (a posteriori) */
    double prior_std;      /* > 0 (with pi_prior): each base parameter has a Gaussian prior,
                              mean (K pi_prior)_i, standard deviation prior_std times its
                              magnitude (a maximum a posteriori fit); 0: no prior */
} mbd_identification;

/* Weighted least squares for the base parameters: beta (rank entries) minimises
 * sum_i weights_i (W_B beta - y)_i^2 (weights NULL: all 1), W_B = W[:, independent], then,
 * if pi is not NULL (cols a multiple of 10), full parameters pi (cols) that are physical:
 * each body's pseudo-inertia [tr(I)/2 1 - I, m c; (m c)^T, m] positive semi-definite
 * (mass >= 0, inertia PSD with the triangle inequality). Among the parameters with K pi =
 * beta, the one nearest pi_prior (NULL: zero) in the pseudo-inertias' Frobenius norm; if it
 * is not physical, the nearest physical one (Dykstra's alternating projections), and
 * MBD_WARNING with the report saying by how much (min_eigenvalue, base_mismatch). The
 * report may be NULL; its std_dev and prior_std are read (zero them for neither). */
MBD_API int mbd_identify(const double *W, const double *y, const double *weights, int rows,
                         int cols, const double *K, const int *independent, int rank,
                         const double *pi_prior, double *beta, double *pi,
                         mbd_identification *report);

/* Smallest eigenvalue of the pseudo-inertias of nbody bodies' parameters (body: where). */
MBD_API int mbd_pseudo_inertia_min_eigenvalue(const double *pi, int nbody, double *min_eig,
                                              int *body);

#ifdef __cplusplus
}
#endif

#endif /* MBD_DERIVATIVES_H */
