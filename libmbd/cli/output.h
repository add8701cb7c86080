/* output.h - where the mbd tool writes its results. */
#ifndef MBD_CLI_OUTPUT_H
#define MBD_CLI_OUTPUT_H

#include <stdio.h>

/* An output target. A regular file (new or existing, also reached through symbolic links) is
 * complete or absent: written to a temporary file beside it and renamed over it by
 * out_commit; out_abort removes the temporary file. A symbolic link stays and its target is
 * replaced. Character devices, FIFOs, sockets and "-" (or NULL: standard output) are
 * streams, written as the rows come. */
typedef struct out_file {
    FILE *fp;
    char *path;           /* the file renamed over (NULL for a stream) */
    char *tmp;            /* the temporary file (NULL for a stream) */
    const char *shown;    /* the name for messages */
    int err;              /* errno of the first failed write, 0 if none */
} out_file;

/* Returns 0, or -1 with a message on stderr. */
int out_open(out_file *o, const char *path);
/* Whether a write has failed; call right after writing, so that the reason (errno) is
 * kept for out_commit's message. */
int out_failed(out_file *o);
/* Flushes and closes, then renames a temporary file over its target. Returns 0, or -1 with
 * a message on stderr (the temporary file is then removed). */
int out_commit(out_file *o);
/* Discards the output: closes, and removes the temporary file. */
void out_abort(out_file *o);

#endif /* MBD_CLI_OUTPUT_H */
