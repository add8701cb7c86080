/* constraints_internal.h - the constraint set's layout, shared by constraints_build.c
 * (groups of rows, options), constraints_rows.c (evaluating the rows), constraints_solve.c
 * (workspace, the Schur complement, rank), constraints_dense.c and constraints_sparse.c
 * (CHOLMOD). Not installed. */
#ifndef MBD_CONSTRAINTS_INTERNAL_H
#define MBD_CONSTRAINTS_INTERNAL_H

#include "internal.h"
#include "mbd_constraints.h"
#include <cholmod.h>

typedef enum { MBD__ROW_PRESCRIBED, MBD__ROW_LOOP, MBD__ROW_USER, MBD__ROW_CONST } mbd__row_kind;

typedef struct mbd__cgroup {
    mbd__row_kind kind;
    int row0, nrows;
    int dof, qidx;                 /* prescribed: DOF, coordinate (-1: no position error) */
    mbd_time_function tfn;
    void *ctx;
    int body_a, body_b;            /* loop */
    double Ra[9], pa[3], Rb[9], pb[3];
    int axis[6];                   /* loop: 0..2 rotation, 3..5 translation, per row */
    mbd_row_function rfn;          /* user */
    double *wconst, wt, wb;        /* constant row */
    int *support, nsupport;        /* DOFs the row may touch, descending (leaves first) */
} mbd__cgroup;

struct mbd_constraints {
    const mbd_model *model;
    int nv, m;
    mbd__cgroup *g;
    int ng, gcap;
    int prepared;
    mbd_solver solver, used;
    double alpha, beta, rank_tol;
    /* per solve */
    double *r;                     /* nv: tau + J^T loads - h */
    double *zero;                  /* nv zeros (qd NULL) */
    double *wrow;                  /* 6 x nv scratch, zero outside the rows being built */
    double *wbar;                  /* m: effective w_bar (with stabilisation) */
    double *S, *gvec, *lam;        /* m x m Schur complement, its right side, lambda */
    double *Sc;                    /* m x m: scaled, pivoted factor */
    double *scale, *tmp;           /* m each */
    int *piv, rank, ndep;          /* pivot order; rank; dependent rows = piv[rank..m) */
    int *dep_in;                   /* m flags for reports */
    /* dense solver */
    double *Md, *Wt, *z;           /* nv x nv factor, m x nv (then L^-1 W rows), nv */
    /* sparse solver */
    int chol_started;
    cholmod_common cc;
    cholmod_sparse *A;             /* permuted M, upper triangle, leaves first */
    cholmod_factor *L;
    int *crba_pos;                 /* position in A->x of each CRBA product, traversal order */
    int *ysup_ptr;                 /* m + 1: start of each row's support in yval */
    double *yval;                  /* L^-1 P W, values on the supports */
    int *yrow_ptr, *yrow_col, *yrow_idx;   /* per permuted DOF: (row, index into yval) */
    double *zp;                    /* nv: permuted work vector */
};

/* constraints_rows.c */
/* The stabilised right-hand side of one row: w_bar + 2 alpha (velocity error) + beta^2
 * (position error), Baumgarte's terms (docs/constraints.md). */
static inline double mbd__cs_rhs(const mbd_constraints *cs, double wbar, double verr,
                                 double perr)
{
    return wbar + 2.0 * cs->alpha * verr + cs->beta * cs->beta * perr;
}
/* Zeroes group g's rows of cs->wrow again, only where they can be nonzero. */
void mbd__cs_clear_rows(mbd_constraints *cs, const mbd__cgroup *g);
int mbd__cs_eval_group(mbd_constraints *cs, mbd_data *data, const mbd__cgroup *g, double t,
                       const double *q, const double *qd, double *wrows, double *wbar,
                       double *verr, double *perr);
/* constraints_solve.c */
/* Frees the workspace prepare allocated (both solvers'); the set is unprepared again. */
void mbd__cs_release_workspace(mbd_constraints *cs);
/* tree-pattern size: number of nonzeros in M's upper triangle */
long mbd__cs_tree_nnz(const mbd_model *model);
/* constraints_dense.c */
int mbd__csd_prepare(mbd_constraints *cs);
void mbd__csd_release(mbd_constraints *cs);
int mbd__csd_schur(mbd_constraints *cs, mbd_data *data, double t, const double *q,
                   const double *qd);
void mbd__csd_finish(mbd_constraints *cs, double *qdd);
/* constraints_sparse.c */
int mbd__css_prepare(mbd_constraints *cs);
void mbd__css_release(mbd_constraints *cs);
int mbd__css_schur(mbd_constraints *cs, mbd_data *data, double t, const double *q,
                   const double *qd);
void mbd__css_finish(mbd_constraints *cs, double *qdd);

#endif
