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

/* every prefix that names a DOF (a coordinate, for q.): a column with one must match one */
static const char *const dof_prefix[] = {"q.", "qd.", "qdd.", "tau."};

int cli_check_unmatched(const csv_reader *r, const name_table *coords, const name_table *dofs,
                        const cli_options *o)
{
    static const char *const floating[] = {"base.x", "base.y", "base.z",
                                           "base.theta", "base.psi", "base.phi"};
    enum { SHOWN = 8 };
    size_t unmatched = 0;
    int looks_floating = 0;
    char list[1024];
    size_t used = 0;
    list[0] = '\0';
    for (size_t j = 0; j < r->nfield; j++) {
        const char *f = r->field[j];
        for (size_t p = 0; p < sizeof dof_prefix / sizeof dof_prefix[0]; p++) {
            size_t lp = strlen(dof_prefix[p]);
            if (strncmp(f, dof_prefix[p], lp) != 0)
                continue;
            const char *dof = f + lp;
            if (names_find(p == 0 ? coords : dofs, dof, strlen(dof)) >= 0)
                break;
            for (int k = 0; k < 6; k++)
                looks_floating |= strcmp(dof, floating[k]) == 0;
            if (unmatched++ < SHOWN) {
                int n = snprintf(list + used, sizeof list - used, "%s'%s'",
                                 unmatched > 1 ? ", " : "", f);
                if (n > 0 && used + (size_t)n < sizeof list)
                    used += (size_t)n;
            }
            break;
        }
    }
    if (unmatched == 0 || o->ignore_unmatched)
        return 0;
    cli_report(r, "%zu column%s name%s no DOF of the model: %s%s", unmatched,
               unmatched > 1 ? "s" : "", unmatched > 1 ? "" : "s", list,
               unmatched > SHOWN ? ", ..." : "");
    if (looks_floating && !o->urdf.floating_base)
        fprintf(stderr, "hint: base.x .. base.phi are the DOFs of a floating base: add "
                        "--floating-base\n");
    fprintf(stderr, "(mbd info MODEL lists the DOFs; --ignore-unmatched-columns accepts such "
                    "columns)\n");
    return -1;
}
