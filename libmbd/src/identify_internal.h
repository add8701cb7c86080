/* identify_internal.h - the size at which identify.c hands a stacked regressor to
 * SuiteSparseQR. Internal: tests set it to run both paths on the same stack. */
#ifndef MBD_IDENTIFY_INTERNAL_H
#define MBD_IDENTIFY_INTERNAL_H

/* A stack of at least this many entries (rows x columns), and at least twice as many rows
 * as columns, is first reduced to its R factor by SuiteSparseQR (docs/theory.md,
 * "Identification"); smaller ones go through the dense QR alone. */
#define MBD__SPQR_MIN_ENTRIES_DEFAULT 200000L
extern long mbd__spqr_min_entries;

#endif
