/*
 * mbd_constraints.h - constrained dynamics with Lagrange multipliers (the paper's eqs 8-16,
 * restated in docs/paper.md).
 *
 * A constraint set holds m velocity constraints  W^T(q, t) qd + w~(q, t) = 0  (eq 9) on a
 * finalised model. Solving it means solving eq 14,
 *
 *     M(q) qdd - W lambda = tau + J^T loads - h(q, qd)        (tau = the paper's S tau)
 *     W^T qdd + w_bar(q, qd, t) = 0                           (eq 12, w_bar of eq 13)
 *
 * for the accelerations qdd and the multipliers lambda. W lambda is the generalised force
 * the constraints apply to the system (the sign of eq 14: lambda is ADDED to tau):
 *   - a prescribed coordinate's lambda is the force or torque an actuator must apply along
 *     that coordinate, on top of the given tau, to make it follow u(t);
 *   - a loop closure's lambda is the wrench [torque; force] that body b (or the world)
 *     applies to body a, components along frame A's axes (the frame on body a), the force
 *     acting along a line through the current position of point B; body b receives the
 *     opposite wrench. For a closed loop (B at A) the point is A;
 *   - a user row's lambda multiplies its W column.
 * Rows are numbered 0, 1, ... in the order constraints are added; an add call returns the
 * first row of what it added.
 *
 * Two solvers give the same answer (to rounding): dense (M from mbd_mass_matrix, Cholesky,
 * Schur complement W^T M^-1 W) and sparse (M in compressed-column form with its tree
 * sparsity, numbered leaves first so that CHOLMOD's LDL^T factor has no fill-in; symbolic
 * analysis once per constraint set, numeric factorisation per call). The Schur complement is
 * factorised with diagonal pivoting, which detects redundant or conflicting rows.
 *
 * A constraint set is a workspace too: one per thread. Its storage is allocated when the set
 * is prepared (mbd_constraints_prepare, or the first solve); solve calls then never allocate.
 * Adding a constraint after that makes the next solve prepare again.
 */
#ifndef MBD_CONSTRAINTS_H
#define MBD_CONSTRAINTS_H

#include "mbd.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct mbd_constraints mbd_constraints;

/* A new empty constraint set for a finalised model (NULL: not finalised or out of memory;
 * mbd_last_message says which). The model must outlive the set. */
mbd_constraints *mbd_constraints_create(const mbd_model *model);
void mbd_constraints_free(mbd_constraints *cs);

/* Number of rows m. */
int mbd_constraints_row_count(const mbd_constraints *cs);

/* ---- prescribed coordinates (the paper's eqs 33-34 and 42) ------------------------------ */

/* u(t), u'(t) and u''(t) of a prescribed coordinate, written to u[0..2]. */
typedef void (*mbd_time_function)(double t, void *ctx, double u[3]);

/* Prescribes DOF dof (an index into qd): qd[dof] = u'(t), i.e. W = e_dof, w~ = -u'(t),
 * w_bar = -u''(t). fn NULL holds the coordinate still at zero (u = u' = u'' = 0). The
 * position-level error q - u(t) used for stabilisation needs a coordinate whose rate is qd[dof]:
 * any joint except the free joint's, whose rows have zero position error.
 * Hybrid dynamics: prescribe any subset; the others move under the given tau. */
int mbd_constraints_add_prescribed(mbd_constraints *cs, int dof, mbd_time_function fn,
                                   void *ctx, int *row);

/* ---- loop closures --------------------------------------------------------------------- */

/* Which directions a loop closure constrains, along frame A's axes. */
enum {
    MBD_LOOP_RX = 1, MBD_LOOP_RY = 2, MBD_LOOP_RZ = 4,   /* relative rotation rates */
    MBD_LOOP_TX = 8, MBD_LOOP_TY = 16, MBD_LOOP_TZ = 32, /* relative translation */
    MBD_LOOP_POINT = 8 | 16 | 32,                         /* point on point: 3 rows */
    MBD_LOOP_WELD = 63                                    /* frame on frame: 6 rows */
};

/* A loop closure between frame A on body_a and frame B on body_b (MBD_WORLD: a frame fixed
 * in the world). Each frame is placed in its body's coordinates (world coordinates for the
 * world) by pos and Tait-Bryan angles, as joint frames are. With u the selected axes of A
 * (world components), e = p_A - p_B, and R_A, R_B the frames' orientations, the rows are:
 *   translation:  c = u . e                         (position error kept for stabilisation)
 *   rotation:     u . (omega_a - omega_b) = 0,      c = u . vee(R_A R_B^T - R_B R_A^T) / 2
 * in the order RX, RY, RZ, TX, TY, TZ of the selected bits; lambda is [torque; force]. */
typedef struct mbd_loop_def {
    int body_a;
    double pos_a[3], tait_bryan_a[3];
    int body_b;                 /* may be MBD_WORLD */
    double pos_b[3], tait_bryan_b[3];
    unsigned rows;              /* MBD_LOOP_* bits, nonzero */
} mbd_loop_def;

/* A point-on-point closure (3 rows) of body_a's frame at its origin and body_b's origin. */
mbd_loop_def mbd_loop_default(void);
int mbd_constraints_add_loop(mbd_constraints *cs, const mbd_loop_def *def, int *row);

/* ---- user rows ------------------------------------------------------------------------- */

/* Evaluates one user row at (t, q, qd): its W column w (nv entries, all written), w~ and
 * w_bar (eq 13) and the position-level error c (0 if there is none). Returns 0, or a negative
 * value to abort the solve (MBD_ERR_ARGUMENT). The sparse solver treats w as dense. */
typedef int (*mbd_row_function)(const mbd_model *model, double t, const double *q,
                                const double *qd, void *ctx, double *w, double *w_tilde,
                                double *w_bar, double *c);
int mbd_constraints_add_row_function(mbd_constraints *cs, mbd_row_function fn, void *ctx,
                                     int *row);
/* A constant row: W column w (nv, copied), w~ and w_bar; c = 0. */
int mbd_constraints_add_row(mbd_constraints *cs, const double *w, double w_tilde,
                            double w_bar, int *row);
/* Changes a constant row's values (MBD_ERR_ARGUMENT for a row of another kind). */
int mbd_constraints_set_row(mbd_constraints *cs, int row, const double *w, double w_tilde,
                            double w_bar);

/* ---- options ----------------------------------------------------------------------------- */

typedef enum mbd_solver {
    MBD_SOLVER_AUTO = 0,     /* sparse when nv >= 20 and M's tree pattern is under 30 % full */
    MBD_SOLVER_DENSE = 1,
    MBD_SOLVER_SPARSE = 2
} mbd_solver;
int mbd_constraints_set_solver(mbd_constraints *cs, mbd_solver solver);
/* The solver that the set uses (AUTO resolved; valid after prepare). */
mbd_solver mbd_constraints_solver(const mbd_constraints *cs);

/* Baumgarte stabilisation: each row is solved as  c'' + 2 alpha c' + beta^2 c = 0  instead of
 * c'' = 0, where c' = W^T qd + w~ is the velocity error and c the position error. alpha and
 * beta are rates in 1/s (>= 0; both 0 by default: the exact eq 12). beta = alpha gives
 * critical damping of the drift; pick alpha below about 1 / (10 dt) for a step dt. */
int mbd_constraints_set_baumgarte(mbd_constraints *cs, double alpha, double beta);

/* Relative tolerance of the rank test on the scaled Schur complement (default 1e-10). */
int mbd_constraints_set_rank_tolerance(mbd_constraints *cs, double tol);

/* Allocates the workspace and, for the sparse solver, runs CHOLMOD's symbolic analysis. */
int mbd_constraints_prepare(mbd_constraints *cs);

/* ---- solving eq 14 ---------------------------------------------------------------------- */

/* qdd (nv) and lambda (m; may be NULL) at time t for coordinates q, rates qd, applied
 * generalised forces tau (nv; NULL: zero) and loads. Returns MBD_OK; MBD_WARNING when rows are
 * redundant but consistent (their lambda is set to 0, qdd satisfies every row; see
 * mbd_constraints_rank); MBD_ERR_SINGULAR when rows conflict or M is not positive definite. */
int mbd_constraints_solve(mbd_constraints *cs, mbd_data *data, double t, const double *q,
                          const double *qd, const double *tau, const mbd_load *loads,
                          int nloads, double *qdd, double *lambda);

/* After a solve: the rank of the rows, and the rows found dependent on the others (up to
 * max of them written to rows; returns how many there are). */
int mbd_constraints_rank(const mbd_constraints *cs, int *rank, int *rows, int max);
/* After a solve that found dependent rows: the rows taking part in the dependency of one
 * of them (itself first), up to max; returns how many (MBD_ERR_ARGUMENT if row is not one). */
int mbd_constraints_dependency(mbd_constraints *cs, int row, int *rows, int max);

/* ---- evaluation ------------------------------------------------------------------------- */

/* The rows at (t, q, qd): W^T (m x nv, row-major; may be NULL), the velocity error
 * c' = W^T qd + w~ (m; may be NULL; qd NULL means zero), and the position error c (m; may be
 * NULL). Uses the workspace of data (runs mbd_kinematics). */
int mbd_constraints_evaluate(mbd_constraints *cs, mbd_data *data, double t, const double *q,
                             const double *qd, double *Wt, double *velocity_error,
                             double *position_error);

#ifdef __cplusplus
}
#endif


#endif /* MBD_CONSTRAINTS_H */
