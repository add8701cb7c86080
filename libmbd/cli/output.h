/* output.h - the mbd tool's output files. */
#ifndef MBD_CLI_OUTPUT_H
#define MBD_CLI_OUTPUT_H

#include <stdio.h>

/* Output that is complete or absent: written to a temporary file in the target's folder,
 * renamed over the target by out_commit; out_abort removes it. path NULL or "-" is stdout. */
typedef struct out_file {
    FILE *fp;
    char *path;           /* target (NULL for stdout) */
    char *tmp;            /* temporary file name (NULL for stdout) */
} out_file;

/* Returns 0, or -1 with a message on stderr. */
int out_open(out_file *o, const char *path);
/* Flushes, closes and renames. Returns 0, or -1 with a message on stderr (the temporary
 * file is then removed). */
int out_commit(out_file *o);
/* Discards the output: closes and removes the temporary file. */
void out_abort(out_file *o);

#endif /* MBD_CLI_OUTPUT_H */
