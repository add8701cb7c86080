/*
 * internal_access.h - the one door through which white-box tests reach the library's
 * internals. Everything a test needs of a private struct or an internal kernel is a
 * function here, so that a change of the internal layouts is fixed in internal_access.c
 * alone and no test reads a private field.
 */
#ifndef INTERNAL_ACCESS_H
#define INTERNAL_ACCESS_H

#include <stddef.h>

#include "mbd.h"

/* ---- RNEA's motion slots (model.c) ---------------------------------------------------- */

/* number of slots the recursions keep body velocities and accelerations in */
int tu_internal_slot_count(const mbd_model *m);
/* the slot body writes its motion to, and the slot it reads its parent's from (-1: root) */
int tu_internal_motion_slot(const mbd_model *m, int body);
int tu_internal_parent_slot(const mbd_model *m, int body);

/* ---- the joint transforms' sine and cosine (kernels_trig.h) ---------------------------------- */

void tu_internal_sincos(double x, double *s, double *c);
void tu_internal_sincos4(const double x[4], double s[4], double c[4]);

/* ---- the kernel sets (kernels.h) ------------------------------------------------------ */

/* 1 if this build has the AVX2 set and the CPU can run it */
int tu_internal_avx2_set_runs(void);
/* the set a finalised model runs from now on: AVX2 (avx2 nonzero) or portable */
void tu_internal_set_kernels(mbd_model *m, int avx2);

/* ---- CRBA (crba.c) --------------------------------------------------------------------- */

/* M for q by CRBA's scalar book form (book nonzero) or the four-wide one the library runs */
int tu_internal_crba(const mbd_model *m, mbd_data *d, const double *q, double *M, int book);
/* M for q rebuilt from the tree-sparse rows and diagonal CRBA writes for the factor */
int tu_internal_mass_rows(const mbd_model *m, mbd_data *d, const double *q, double *M, int book);

/* ---- identification (identify_internal.h) --------------------------------------------- */

/* the size (rows x columns) from which a stacked regressor goes through SuiteSparseQR, and
   its setter (0: every stack with twice as many rows as columns) */
long tu_internal_spqr_min_entries(void);
void tu_internal_set_spqr_min_entries(long entries);

/* ---- the sparse constraint solver (constraints_internal.h) --------------------------- */

/* allocations CHOLMOD has made for the set so far (its own count, not the library's) */
size_t tu_internal_cholmod_malloc_count(const mbd_constraints *cs);

#endif /* INTERNAL_ACCESS_H */
