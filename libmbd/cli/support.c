/* support.c - what every mbd command uses: the model loader and CSV error reports. */
#include "cli.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Loads the model, prints its warnings on stderr. Returns 0 or EXIT_INPUT. */
int cli_load_model(const cli_options *o, mbd_model **model)
{
    *model = NULL;
    int st = mbd_urdf_load_file(o->model, &o->urdf, model);
    if (st < 0 || !*model) {
        const char *msg = mbd_last_message();
        fprintf(stderr, "mbd %s: cannot load '%s': %s\n", cli_command_name(o->cmd), o->model,
                msg && *msg ? msg : mbd_status_name(st));
        if (*model)
            mbd_model_free(*model);
        *model = NULL;
        return EXIT_INPUT;
    }
    const char *w = mbd_model_warnings(*model);
    if (w && *w) {
        /* one warning per line */
        for (const char *s = w; *s;) {
            const char *nl = strchr(s, '\n');
            int len = nl ? (int)(nl - s) : (int)strlen(s);
            if (len > 0)
                fprintf(stderr, "%s: warning: %.*s\n", o->model, len, s);
            s += len + (nl != NULL);
        }
    } else if (st > 0) {
        fprintf(stderr, "%s: warning: %s\n", o->model, mbd_last_message());
    }
    return 0;
}

void cli_report(const csv_reader *r, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s:%ld: ", r->name, r->line);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

double *cli_alloc_vec(int n)
{
    return calloc((size_t)(n > 0 ? n : 1), sizeof(double));
}
