/*
 * cli_harness.h - running the mbd tool from a test and reading its CSV output, for
 * test_cli.c and test_cli_identify.c.
 */
#ifndef CLI_HARNESS_H
#define CLI_HARNESS_H

#include <stdio.h>

#include "mbd.h"

/* the tool the tests run (its path; main sets it) */
extern char tu_cli_tool[4096];

/* A new empty temporary file; its name goes to path (size >= 64). */
FILE *tu_cli_temp_file(char *path);
/* Runs "mbd ARGS" through the shell; stdout and stderr go to *out and *err (either may be
 * NULL: discarded). Returns the exit code. */
int tu_cli_run(char **out, char **err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* The tool's CSV output, read independently of its own reader */
typedef struct tu_table {
    int ncol, nrow;
    char **name;      /* ncol */
    char **first;     /* nrow: the first field of each row as written */
    double *v;        /* nrow x ncol (a first field that is text: 0) */
} tu_table;

/* Splits text (header, then rows of numbers, no comments) into t; fails the test on any
 * malformed field, except a first field that is text when first_may_be_text is set. */
void tu_table_parse(const char *text, tu_table *t, int first_may_be_text);
void tu_table_free(tu_table *t);

/* the q index of DOF dof (the tool names q columns by DOF) */
int tu_cli_q_of_dof(const mbd_model *m, int dof);

/* Random rows of states for a model with nq = nv (Tait-Bryan psi of a floating base kept
 * away from gimbal lock by the range) */
typedef struct tu_states {
    int nrow, nv;
    double *q, *qd, *qdd;   /* nrow x nv, q in q order */
} tu_states;
void tu_states_random(tu_states *s, const mbd_model *m, int nrow, unsigned seed);
void tu_states_free(tu_states *s);

#endif
