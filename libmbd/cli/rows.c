/* rows.c - mbd id, mass and fd: one result row per input row of a CSV trajectory. */
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Work for one of id, mass, fd: the model, workspace and the row's vectors. */
typedef struct job {
    const cli_options *opt;
    mbd_model *model;
    mbd_data *data;
    int nq, nv;
    int *qidx;            /* q index of DOF i (q columns are named after DOFs) */
    double *q, *qd, *qdd, *tau, *out;
    int nout;
    int root;             /* first body attached to the world */
    int nroots;
} job;

/* An input column the command needs, and where its value goes. */
typedef struct need {
    char *name;
    double *dst;
    int col;              /* header index, -1 if absent */
} need;

static char *join(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    char *s = malloc(la + lb + 1);
    if (s) {
        memcpy(s, a, la);
        memcpy(s + la, b, lb + 1);
    }
    return s;
}

static void job_free(job *J)
{
    free(J->qidx);
    free(J->q);
    free(J->qd);
    free(J->qdd);
    free(J->tau);
    free(J->out);
    mbd_data_free(J->data);
    mbd_model_free(J->model);
    memset(J, 0, sizeof *J);
}

static int job_init(job *J, const cli_options *o)
{
    memset(J, 0, sizeof *J);
    J->opt = o;
    int rc = cli_load_model(o, &J->model);
    if (rc)
        return rc;
    const char *cmd = cli_command_name(o->cmd);
    J->nq = mbd_model_nq(J->model);
    J->nv = mbd_model_nv(J->model);
    int nv = J->nv, nb = mbd_model_body_count(J->model);
    J->qidx = malloc((size_t)(nv > 0 ? nv : 1) * sizeof *J->qidx);
    J->q = cli_alloc_vec(J->nq);
    J->qd = cli_alloc_vec(nv);
    J->qdd = cli_alloc_vec(nv);
    J->tau = cli_alloc_vec(nv);
    J->nout = o->cmd == CMD_ID ? nv + 6 : o->cmd == CMD_MASS ? nv * nv : nv;
    J->out = cli_alloc_vec(J->nout);
    J->data = mbd_data_create(J->model);
    if (!J->qidx || !J->q || !J->qd || !J->qdd || !J->tau || !J->out ||
        !J->data) {
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
        job_free(J);
        return EXIT_INPUT;
    }

    /* q columns carry DOF names, which needs one coordinate per DOF in every joint */
    int ok = J->nq == nv;
    for (int i = 0; i < nv; i++)
        J->qidx[i] = -1;
    J->root = -1;
    for (int b = 0; b < nb && ok; b++) {
        if (mbd_body_parent(J->model, b) == MBD_WORLD) {
            if (J->root < 0)
                J->root = b;
            J->nroots++;
        }
        int a = mbd_body_dof_address(J->model, b), n = mbd_body_dof_count(J->model, b);
        int qa = mbd_body_q_address(J->model, b);
        for (int k = 0; k < n && ok; k++) {
            ok = a + k < nv && qa + k < J->nq && J->qidx[a + k] < 0;
            if (ok)
                J->qidx[a + k] = qa + k;
        }
    }
    for (int i = 0; i < nv && ok; i++)
        ok = J->qidx[i] >= 0;
    if (!ok || J->root < 0) {
        fprintf(stderr, "mbd %s: '%s': %s\n", cmd, o->model,
                J->root < 0 ? "the model has no body attached to the world"
                            : "the model's coordinates do not map one to one to its DOFs");
        job_free(J);
        return EXIT_INPUT;
    }
    return 0;
}

/* Computes one row's outputs into J->out. Returns 0, or -1 after reporting. */
static int job_row(job *J, const csv_reader *r)
{
    const mbd_model *m = J->model;
    int nv = J->nv, st = MBD_OK;
    const char *what = "";
    switch (J->opt->cmd) {
    case CMD_ID: {
        what = "inverse dynamics";
        st = mbd_inverse_dynamics(m, J->data, J->q, J->qd, J->qdd, NULL, 0, J->tau);
        if (st < 0)
            break;
        double p[3], w[6];
        what = "base wrench";
        st = mbd_body_pose(m, J->data, J->root, NULL, p);
        if (st < 0)
            break;
        /* one root: its joint wrench; several: the world's total, about the first root */
        st = J->nroots == 1 ? mbd_joint_wrench(m, J->data, J->root, MBD_AXES_WORLD, p, w)
                            : mbd_base_wrench(m, J->data, p, w);
        if (st < 0)
            break;
        memcpy(J->out, J->tau, (size_t)nv * sizeof(double));
        /* the library's [torque; force] becomes the CSV's fx fy fz tx ty tz */
        for (int k = 0; k < 3; k++) {
            J->out[nv + k] = w[3 + k];
            J->out[nv + 3 + k] = w[k];
        }
        break;
    }
    case CMD_MASS:
        what = "mass matrix";
        st = mbd_mass_matrix(m, J->data, J->q, J->out);
        break;
    case CMD_FD:
        what = "forward dynamics";
        st = mbd_forward_dynamics(m, J->data, J->q, J->qd, J->tau, NULL, 0, J->out);
        break;
    case CMD_INFO:
    case CMD_SIMULATE:
        break;
    }
    if (st < 0) {
        const char *msg = mbd_last_message();
        cli_report(r, "%s failed: %s", what, msg && *msg ? msg : mbd_status_name(st));
        return -1;
    }
    for (int i = 0; i < J->nout; i++) {
        if (!isfinite(J->out[i])) {
            cli_report(r, "%s gave a non-finite result", what);
            return -1;
        }
    }
    return 0;
}

/* Required input columns of the command; NULL when out of memory. */
static need *make_needs(job *J, int *count)
{
    static const char *const prefix[][3] = {
        [CMD_ID] = {"q.", "qd.", "qdd."},
        [CMD_MASS] = {"q.", NULL, NULL},
        [CMD_FD] = {"q.", "qd.", "tau."},
    };
    int nv = J->nv, groups = 0;
    while (groups < 3 && prefix[J->opt->cmd][groups])
        groups++;
    need *nd = calloc((size_t)(groups * nv + 1), sizeof *nd);
    if (!nd)
        return NULL;
    int n = 0;
    for (int g = 0; g < groups; g++) {
        for (int i = 0; i < nv; i++) {
            double *d;
            if (g == 0)
                d = &J->q[J->qidx[i]];
            else if (g == 1)
                d = &J->qd[i];
            else
                d = J->opt->cmd == CMD_ID ? &J->qdd[i] : &J->tau[i];
            nd[n].name = join(prefix[J->opt->cmd][g], mbd_model_dof_name(J->model, i));
            nd[n].dst = d;
            nd[n].col = -1;
            if (!nd[n].name) {
                for (int k = 0; k < n; k++)
                    free(nd[k].name);
                free(nd);
                return NULL;
            }
            n++;
        }
    }
    *count = n;
    return nd;
}

static void free_needs(need *nd, int n)
{
    for (int i = 0; i < n; i++)
        free(nd[i].name);
    free(nd);
}

static void write_header(FILE *fp, const job *J, int with_t)
{
    const char *sep = "";
    if (with_t) {
        fputs("t", fp);
        sep = ",";
    }
    int nv = J->nv;
    switch (J->opt->cmd) {
    case CMD_ID: {
        static const char *const base[6] = {"base.fx", "base.fy", "base.fz",
                                            "base.tx", "base.ty", "base.tz"};
        for (int i = 0; i < nv; i++, sep = ",")
            fprintf(fp, "%stau.%s", sep, mbd_model_dof_name(J->model, i));
        for (int k = 0; k < 6; k++, sep = ",")
            fprintf(fp, "%s%s", sep, base[k]);
        break;
    }
    case CMD_MASS:
        for (int i = 0; i < nv; i++)
            for (int j = 0; j < nv; j++, sep = ",")
                fprintf(fp, "%sM.%d.%d", sep, i, j);
        break;
    case CMD_FD:
        for (int i = 0; i < nv; i++, sep = ",")
            fprintf(fp, "%sqdd.%s", sep, mbd_model_dof_name(J->model, i));
        break;
    case CMD_INFO:
    case CMD_SIMULATE:
        break;
    }
    fputc('\n', fp);
}

/* Matches the header against the needed columns. Returns 0 or -1 after reporting. */
static int read_header(const csv_reader *r, need *nd, int nneed, int *tcol)
{
    int bad = 0;
    *tcol = -1;
    for (size_t j = 0; j < r->nfield; j++) {
        const char *name = r->field[j];
        if (*name == '\0') {
            cli_report(r, "column %zu of the header has no name", j + 1);
            return -1;
        }
        for (size_t k = 0; k < j; k++) {
            if (strcmp(r->field[k], name) == 0) {
                cli_report(r, "column '%s' appears twice (columns %zu and %zu)", name, k + 1,
                       j + 1);
                return -1;
            }
        }
        if (strcmp(name, "t") == 0)
            *tcol = (int)j;
        for (int i = 0; i < nneed; i++)
            if (strcmp(nd[i].name, name) == 0)
                nd[i].col = (int)j;
    }
    for (int i = 0; i < nneed; i++) {
        if (nd[i].col < 0) {
            cli_report(r, "missing column '%s'", nd[i].name);
            bad = 1;
        }
    }
    return bad ? -1 : 0;
}

int cmd_rows(const cli_options *o)
{
    const char *cmd = cli_command_name(o->cmd);
    job J;
    int rc = job_init(&J, o);
    if (rc)
        return rc;
    int nneed = 0;
    need *nd = make_needs(&J, &nneed);
    if (!nd) {
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
        job_free(&J);
        return EXIT_INPUT;
    }
    csv_reader r;
    if (csv_open(&r, o->input) != 0) {
        fprintf(stderr, "mbd %s: cannot open '%s': %s\n", cmd, o->input, strerror(errno));
        free_needs(nd, nneed);
        job_free(&J);
        return EXIT_INPUT;
    }

    out_file out = {0};
    int opened = 0, tcol = -1, prec = o->precision;
    size_t ncol = 0;
    rc = EXIT_INPUT;
    int k = csv_next(&r);
    if (k == 0) {
        fprintf(stderr, "%s: no header line (the file is empty)\n", r.name);
        goto done;
    }
    if (k == -2)
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
    if (k < 0 || read_header(&r, nd, nneed, &tcol) != 0)
        goto done;
    ncol = r.nfield;
    if (out_open(&out, o->output) != 0)
        goto done;
    opened = 1;
    write_header(out.fp, &J, tcol >= 0);

    while ((k = csv_next(&r)) == 1) {
        if (r.nfield != ncol) {
            cli_report(&r, "%zu fields, but the header has %zu", r.nfield, ncol);
            goto done;
        }
        for (int i = 0; i < nneed; i++) {
            const char *f = r.field[nd[i].col];
            if (csv_parse_double(f, nd[i].dst) != 0) {
                cli_report(&r, "column '%s': '%s' is not a finite number", nd[i].name, f);
                goto done;
            }
        }
        double t;
        if (tcol >= 0 && csv_parse_double(r.field[tcol], &t) != 0) {
            cli_report(&r, "column 't': '%s' is not a finite number", r.field[tcol]);
            goto done;
        }
        if (job_row(&J, &r) != 0)
            goto done;
        const char *sep = "";
        if (tcol >= 0) {
            fputs(r.field[tcol], out.fp);  /* t passes through as written */
            sep = ",";
        }
        for (int i = 0; i < J.nout; i++, sep = ",")
            fprintf(out.fp, "%s%.*g", sep, prec, J.out[i]);
        fputc('\n', out.fp);
    }
    if (k == -2)
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
    if (k == 0)
        rc = EXIT_OK;
done:
    if (opened) {
        if (rc == EXIT_OK) {
            if (out_commit(&out) != 0)
                rc = EXIT_INPUT;
        } else {
            out_abort(&out);
        }
    }
    csv_close(&r);
    free_needs(nd, nneed);
    job_free(&J);
    return rc;
}
