/*
 * identify.c - mbd identify: the inertial parameters of a model's bodies from measured joint
 * forces and/or base wrenches over a CSV of states (mbd identify --help, docs/cli.md).
 *
 * Every row gives nv regressor rows (tau, less the armature's share, which is not a body's)
 * and/or 6 (the base wrench); they are stacked into W (10 columns per body), the base
 * parameters found by mbd_base_parameters and fitted by mbd_identify, whose physical full
 * parameters are written per body.
 */
#include "cli.h"
#include "numfmt.h"

#include "mbd_derivatives.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const param_name[10] = {"m",    "mc_x", "mc_y", "mc_z", "I_xx",
                                           "I_xy", "I_xz", "I_yy", "I_yz", "I_zz"};
static const char *const base_col[6] = {"base.tx", "base.ty", "base.tz",
                                        "base.fx", "base.fy", "base.fz"};

/* The stacked problem: rows of W (cols each), the measurements y and their weights. */
typedef struct stack {
    double *W, *y, *w;
    size_t rows, cap;
    int cols;
} stack;

static int stack_reserve(stack *s, size_t more)
{
    if (s->rows + more <= s->cap)
        return 0;
    size_t cap = s->cap ? s->cap : 256;
    while (cap < s->rows + more)
        cap *= 2;
    double *W = realloc(s->W, cap * (size_t)s->cols * sizeof *W);
    if (!W)
        return -1;
    s->W = W;
    double *y = realloc(s->y, cap * sizeof *y);
    if (!y)
        return -1;
    s->y = y;
    double *w = realloc(s->w, cap * sizeof *w);
    if (!w)
        return -1;
    s->w = w;
    s->cap = cap;
    return 0;
}

static size_t format(double x, int precision, char *out)
{
    return precision ? num_format_digits(x, precision, out) : num_format(x, out);
}

/* A body name as a CSV field: quoted when it has a comma, a quote or outer blanks. */
static void put_name(FILE *fp, const char *name)
{
    size_t n = strlen(name);
    int quote = strpbrk(name, ",\"\r\n") != NULL ||
                (n > 0 && (name[0] == ' ' || name[0] == '\t' || name[n - 1] == ' ' ||
                           name[n - 1] == '\t' || name[0] == '#'));
    if (!quote) {
        fputs(name, fp);
        return;
    }
    fputc('"', fp);
    for (const char *c = name; *c; c++) {
        if (*c == '"')
            fputc('"', fp);
        fputc(*c, fp);
    }
    fputc('"', fp);
}

/* The columns: src[g * nv + i] for q., qd., qdd., tau. of DOF i (g = 0..3), base[k]; -1
 * where not needed. Returns 0 or -1 after reporting. */
static int match_header(const csv_reader *r, const mbd_model *m, const cli_options *o,
                        int *src, int *base)
{
    int nv = mbd_model_nv(m), rc = -1;
    name_table cols = {0}, dofs = {0};
    char *name = NULL;
    size_t longest = 8;
    if (names_init(&cols, r->nfield) != 0 || names_init(&dofs, (size_t)nv) != 0)
        goto oom;
    for (size_t j = 0; j < r->nfield; j++) {
        const char *f = r->field[j];
        if (*f == '\0') {
            cli_report(r, "column %zu of the header has no name", j + 1);
            goto done;
        }
        long had = names_add(&cols, f, strlen(f), (int)j);
        if (had > 0) {
            cli_report(r, "column '%s' appears twice (columns %ld and %zu)", f, had, j + 1);
            goto done;
        }
    }
    for (int i = 0; i < nv; i++) {
        const char *d = mbd_model_dof_name(m, i);
        size_t n = strlen(d);
        longest = n > longest ? n : longest;
        names_add(&dofs, d, n, i);
    }
    if (cli_check_unmatched(r, &dofs, &dofs, o) != 0)
        goto done;
    name = malloc(longest + 8);
    if (!name)
        goto oom;
    static const char *const prefix[4] = {"q.", "qd.", "qdd.", "tau."};
    int missing = 0;
    for (int g = 0; g < 4; g++) {
        int need = g < 3 || (o->from & FROM_TAU);
        size_t lp = strlen(prefix[g]);
        memcpy(name, prefix[g], lp);
        for (int i = 0; i < nv; i++) {
            src[g * nv + i] = -1;
            if (!need)
                continue;
            const char *d = mbd_model_dof_name(m, i);
            size_t n = strlen(d);
            memcpy(name + lp, d, n + 1);
            src[g * nv + i] = names_find(&cols, name, lp + n);
            if (src[g * nv + i] < 0 && missing++ < 8)
                cli_report(r, "missing column '%s'%s", name,
                           g == 3 ? " (the measured joint force; or fit --from base)" : "");
        }
    }
    for (int k = 0; k < 6; k++) {
        base[k] = -1;
        if (!(o->from & FROM_BASE))
            continue;
        base[k] = names_find(&cols, base_col[k], strlen(base_col[k]));
        if (base[k] < 0 && missing++ < 8)
            cli_report(r, "missing column '%s' (the measured base wrench; or fit --from tau)",
                       base_col[k]);
    }
    if (missing > 8)
        cli_report(r, "... %d missing columns in all", missing);
    rc = missing ? -1 : 0;
    goto done;
oom:
    fprintf(stderr, "mbd identify: out of memory\n");
done:
    free(name);
    names_free(&cols);
    names_free(&dofs);
    return rc;
}

/* The field of column col (named prefix name) as a number; 0, or -1 after reporting. */
static int field_number(const csv_reader *r, int col, const char *prefix, const char *name,
                        double *x)
{
    if (csv_parse_double(r->field[col], x) != 0) {
        cli_report(r, "column '%s%s': '%s' is not a finite number", prefix, name,
                   r->field[col]);
        return -1;
    }
    return 0;
}

/* Reads the rows and stacks their regressor rows. Returns 0 or -1 after reporting. */
static int read_rows(csv_reader *r, const mbd_model *m, mbd_data *d, const cli_options *o,
                     const int *src, const int *base, const int *qidx, const double *armature,
                     stack *s, long *samples)
{
    int nv = mbd_model_nv(m), nq = mbd_model_nq(m), cols = s->cols;
    size_t nfield = r->nfield;
    double *q = cli_alloc_vec(nq), *v = cli_alloc_vec(3 * nv), *tau = cli_alloc_vec(nv);
    double *Y = cli_alloc_vec(nv * cols), *Yb = cli_alloc_vec(6 * cols);
    double wt = 1.0 / (o->sigma_tau * o->sigma_tau);
    double wn = 1.0 / (o->sigma_torque * o->sigma_torque);
    double wf = 1.0 / (o->sigma_force * o->sigma_force);
    int rc = -1, k;
    if (!q || !v || !tau || !Y || !Yb) {
        fprintf(stderr, "mbd identify: out of memory\n");
        goto done;
    }
    *samples = 0;
    while ((k = csv_next(r)) == 1) {
        if (r->nfield != nfield) {
            cli_report(r, "%zu fields, but the header has %zu", r->nfield, nfield);
            goto done;
        }
        static const char *const prefix[4] = {"q.", "qd.", "qdd.", "tau."};
        for (int g = 0; g < 4; g++)
            for (int i = 0; i < nv; i++) {
                int c = src[g * nv + i];
                if (c < 0)
                    continue;
                double *dst = g == 0 ? &q[qidx[i]] : g == 3 ? &tau[i] : &v[(g - 1) * nv + i];
                if (field_number(r, c, prefix[g], mbd_model_dof_name(m, i), dst) != 0)
                    goto done;
            }
        int st = mbd_regressor(m, d, q, v, v + nv, (o->from & FROM_TAU) ? Y : NULL,
                               (o->from & FROM_BASE) ? Yb : NULL);
        if (st < 0) {
            cli_report(r, "regressor failed: %s", mbd_last_message());
            goto done;
        }
        if (stack_reserve(s, (size_t)nv + 6) != 0) {
            fprintf(stderr, "mbd identify: out of memory\n");
            goto done;
        }
        if (o->from & FROM_TAU) {
            for (int i = 0; i < nv; i++) {
                memcpy(s->W + s->rows * (size_t)cols, Y + (size_t)i * (size_t)cols,
                       (size_t)cols * sizeof *Y);
                s->y[s->rows] = tau[i] - armature[i] * v[nv + i];
                s->w[s->rows++] = wt;
            }
        }
        if (o->from & FROM_BASE) {
            for (int j = 0; j < 6; j++) {
                double x;
                if (field_number(r, base[j], "", base_col[j], &x) != 0)
                    goto done;
                memcpy(s->W + s->rows * (size_t)cols, Yb + (size_t)j * (size_t)cols,
                       (size_t)cols * sizeof *Yb);
                s->y[s->rows] = x;
                s->w[s->rows++] = j < 3 ? wn : wf;
            }
        }
        ++*samples;
    }
    if (k == -2)
        fprintf(stderr, "mbd identify: out of memory\n");
    else if (k == 0 && *samples == 0)
        fprintf(stderr, "%s: no data rows after the header\n", r->name);
    else if (k == 0)
        rc = 0;
done:
    free(q);
    free(v);
    free(tau);
    free(Y);
    free(Yb);
    return rc;
}

/* "BODY.PARAM" of column c */
static void column_name(const mbd_model *m, int c, char *out, size_t size)
{
    snprintf(out, size, "%s.%s", mbd_body_name(m, c / 10), param_name[c % 10]);
}

static void print_report(FILE *fp, const mbd_model *m, const cli_options *o, long samples,
                         const stack *s, const int *independent, const double *K,
                         const double *beta, const mbd_identification *rep, int status)
{
    int cols = s->cols, r = rep->rank;
    static const char *const from[] = {"", "joint forces", "base wrench",
                                       "joint forces and base wrench"};
    char name[512], num[NUM_FORMAT_MAX], sd[NUM_FORMAT_MAX];
    fprintf(fp, "mbd identify: %s: %ld samples of the %s, %zu equations, %d parameters\n",
            o->model, samples, from[o->from], s->rows, cols);
    fprintf(fp, "base parameters: %d (rank of the regressor)\n", r);
    fprintf(fp, "condition number (columns scaled to unit norm): %.3e\n", rep->condition);
    fprintf(fp, "weighted residual RMS: %.3e\n", rep->residual_rms);
    fprintf(fp, "%-4s %-32s %-24s %-12s %s\n", "k", "base parameter", "value", "std_dev",
            "= combination of parameters");
    for (int k = 0; k < r; k++) {
        column_name(m, independent[k], name, sizeof name);
        format(beta[k], o->precision, num);
        snprintf(sd, sizeof sd, "%.3e", rep->std_dev[k]);
        fprintf(fp, "%-4d %-32s %-24s %-12s", k + 1, name, num, sd);
        /* the combination beta_k = sum_j K_kj pi_j, shown up to eight terms */
        const double *row = K + (size_t)k * (size_t)cols;
        double big = 0.0;
        for (int j = 0; j < cols; j++)
            big = fabs(row[j]) > big ? fabs(row[j]) : big;
        int shown = 0, terms = 0;
        for (int j = 0; j < cols; j++) {
            if (!(fabs(row[j]) > 1e-12 * big))
                continue;
            terms++;
            if (shown == 8)
                continue;
            column_name(m, j, name, sizeof name);
            if (fabs(fabs(row[j]) - 1.0) < 1e-12)
                fprintf(fp, " %s%s", row[j] < 0 ? (shown ? "- " : "-") : shown ? "+ " : "",
                        name);
            else
                fprintf(fp, " %s%.6g %s", shown ? (row[j] < 0 ? "- " : "+ ") : "",
                        shown ? fabs(row[j]) : row[j], name);
            shown++;
        }
        if (terms > shown)
            fprintf(fp, " ... (%d terms)", terms);
        fputc('\n', fp);
    }
    if (rep->physical) {
        fprintf(fp, "physical: yes (smallest pseudo-inertia eigenvalue %.3e kg m^2)\n",
                rep->min_eigenvalue);
    } else {
        fprintf(fp,
                "physical: no: the least-squares parameters have a pseudo-inertia eigenvalue "
                "%.3e kg m^2 (body %s); projected onto physical parameters in %d iterations, "
                "base parameters then off by %.3e relative\n",
                rep->min_eigenvalue,
                rep->worst_body >= 0 ? mbd_body_name(m, rep->worst_body) : "?",
                rep->iterations, rep->base_mismatch);
    }
    if (status == MBD_WARNING && rep->physical)
        fprintf(fp, "warning: %s\n", mbd_last_message());
}

static int write_params(const char *path, const mbd_model *m, const double *pi, int precision)
{
    out_file out = {0};
    if (out_open(&out, path) != 0)
        return -1;
    char num[NUM_FORMAT_MAX];
    fputs("body", out.fp);
    for (int k = 0; k < 10; k++)
        fprintf(out.fp, ",%s", param_name[k]);
    fputc('\n', out.fp);
    for (int b = 0; b < mbd_model_body_count(m); b++) {
        put_name(out.fp, mbd_body_name(m, b));
        for (int k = 0; k < 10; k++) {
            format(pi[10 * b + k], precision, num);
            fprintf(out.fp, ",%s", num);
        }
        fputc('\n', out.fp);
    }
    return out_commit(&out);
}

static int write_base(const char *path, const mbd_model *m, const int *independent,
                      const double *beta, const double *std_dev, int rank, int precision)
{
    out_file out = {0};
    if (out_open(&out, path) != 0)
        return -1;
    char num[NUM_FORMAT_MAX], name[512];
    fputs("base,value,std_dev\n", out.fp);
    for (int k = 0; k < rank; k++) {
        column_name(m, independent[k], name, sizeof name);
        put_name(out.fp, name);
        format(beta[k], precision, num);
        fprintf(out.fp, ",%s", num);
        format(std_dev[k], precision, num);
        fprintf(out.fp, ",%s\n", num);
    }
    return out_commit(&out);
}

int cmd_identify(const cli_options *o)
{
    mbd_model *m = NULL;
    int rc = cli_load_model(o, &m);
    if (rc)
        return rc;
    rc = EXIT_INPUT;
    int nv = mbd_model_nv(m), nq = mbd_model_nq(m), nb = mbd_model_body_count(m);
    int cols = 10 * nb;
    stack s = {0};
    s.cols = cols;
    mbd_data *d = mbd_data_create(m);
    int *src = malloc((size_t)(4 * nv + 1) * sizeof *src), base[6];
    int *qidx = malloc((size_t)(nv + 1) * sizeof *qidx);
    int *independent = malloc((size_t)cols * sizeof *independent);
    double *armature = cli_alloc_vec(nv), *K = cli_alloc_vec(cols * cols);
    double *pi0 = cli_alloc_vec(cols), *pi = cli_alloc_vec(cols);
    double *beta = cli_alloc_vec(cols), *std_dev = cli_alloc_vec(cols);
    int opened = 0;
    csv_reader r;
    if (!d || !src || !qidx || !independent || !armature || !K || !pi0 || !pi || !beta ||
        !std_dev) {
        fprintf(stderr, "mbd identify: out of memory\n");
        goto free_all;
    }
    /* q columns carry DOF names: one coordinate per DOF (as mbd id) */
    int ok = nq == nv;
    for (int b = 0; b < nb && ok; b++) {
        int a = mbd_body_dof_address(m, b), n = mbd_body_dof_count(m, b);
        int qa = mbd_body_q_address(m, b);
        mbd_body_def def;
        mbd_body_def_get(m, b, &def);
        for (int k = 0; k < n; k++) {
            qidx[a + k] = qa + k;
            armature[a + k] = def.armature;
        }
    }
    if (!ok) {
        fprintf(stderr, "mbd identify: '%s': the model's coordinates do not map one to one "
                        "to its DOFs\n", o->model);
        goto free_all;
    }
    if (csv_open(&r, o->input) != 0) {
        fprintf(stderr, "mbd identify: cannot open '%s': %s\n", o->input, strerror(errno));
        goto free_all;
    }
    opened = 1;
    int k = csv_next(&r);
    if (k == 0) {
        fprintf(stderr, "%s: no header line (the file is empty)\n", r.name);
        goto free_all;
    }
    if (k == -2)
        fprintf(stderr, "mbd identify: out of memory\n");
    if (k < 0 || match_header(&r, m, o, src, base) != 0)
        goto free_all;
    long samples = 0;
    if (read_rows(&r, m, d, o, src, base, qidx, armature, &s, &samples) != 0)
        goto free_all;
    int rank = 0;
    int st = mbd_base_parameters(s.W, (int)s.rows, cols, o->rank_tol, &rank, independent, K);
    if (st < 0) {
        fprintf(stderr, "mbd identify: base parameters failed: %s\n", mbd_last_message());
        goto free_all;
    }
    if (rank == 0) {
        fprintf(stderr, "mbd identify: %s: the regressor is zero: the %ld samples excite no "
                        "inertial parameter (move the joints, with velocities and "
                        "accelerations)\n", r.name, samples);
        goto free_all;
    }
    mbd_model_parameters(m, pi0);
    mbd_identification rep;
    memset(&rep, 0, sizeof rep);
    rep.std_dev = std_dev;
    rep.prior_std = o->prior_std;
    if (s.rows < (size_t)rank && o->prior_std <= 0.0) {
        fprintf(stderr, "mbd identify: %s: %zu equations for %d base parameters\n", r.name,
                s.rows, rank);
        goto free_all;
    }
    st = mbd_identify(s.W, s.y, s.w, (int)s.rows, cols, K, independent, rank, pi0, beta, pi,
                      &rep);
    if (st < 0) {
        fprintf(stderr, "mbd identify: identification failed: %s\n", mbd_last_message());
        goto free_all;
    }
    int to_stdout = !o->output || strcmp(o->output, "-") == 0;
    print_report(to_stdout ? stderr : stdout, m, o, samples, &s, independent, K, beta, &rep,
                 st);
    if (!rep.physical && !to_stdout)
        fprintf(stderr, "mbd identify: warning: the least-squares parameters are not physical; "
                        "'%s' has the nearest physical ones (see the report)\n", o->output);
    if (o->base_out &&
        write_base(o->base_out, m, independent, beta, std_dev, rank, o->precision) != 0)
        goto free_all;
    if (write_params(o->output, m, pi, o->precision) != 0)
        goto free_all;
    rc = EXIT_OK;
free_all:
    if (opened)
        csv_close(&r);
    free(s.W);
    free(s.y);
    free(s.w);
    free(src);
    free(qidx);
    free(independent);
    free(armature);
    free(K);
    free(pi0);
    free(pi);
    free(beta);
    free(std_dev);
    mbd_data_free(d);
    mbd_model_free(m);
    return rc;
}
