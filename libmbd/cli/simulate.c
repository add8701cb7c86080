/* simulate.c - mbd simulate: the motion from an initial state under given joint forces. */
#include "cli.h"
#include "names.h"
#include "numfmt.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The state of a simulate run, shared with the control and log callbacks. */
typedef struct sim_job {
    mbd_model *model;
    int nq, nv;
    double t0, *q, *qd;
    double *tau_const;           /* NULL: no constant forces */
    double *tau_t, *tau_v;       /* table: rows of t and nv forces */
    int tau_rows, tau_row;       /* rows; the row interval found last */
    out_file out;
    int prec;
    const cli_options *opt;
} sim_job;

static void sim_job_free(sim_job *S)
{
    free(S->q);
    free(S->qd);
    free(S->tau_const);
    free(S->tau_t);
    free(S->tau_v);
    mbd_model_free(S->model);
}

/* Parses "a,b,c" into n numbers. Returns the count found, or -1 if a field is not a finite
 * number (or there are more than n). */
static int parse_list(const char *text, double *x, int n)
{
    size_t len = strlen(text);
    char *s = malloc(len + 1);
    if (!s)
        return -1;
    memcpy(s, text, len + 1);
    int count = 0;
    char *f = s;
    for (;;) {
        char *comma = strchr(f, ',');
        if (comma)
            *comma = '\0';
        /* csv_parse_double wants no surrounding blanks; the CSV reader trims them */
        while (*f == ' ' || *f == '\t')
            f++;
        char *e = f + strlen(f);
        while (e > f && (e[-1] == ' ' || e[-1] == '\t'))
            *--e = '\0';
        double v;
        if (count >= n || csv_parse_double(f, &v) != 0) {
            free(s);
            return -1;
        }
        x[count++] = v;
        if (!comma)
            break;
        f = comma + 1;
    }
    free(s);
    return count;
}

/* Whether text is entirely a list of numbers (then --tau means constant forces). */
static int is_number_list(const char *text)
{
    int n = 1;
    for (const char *c = text; *c; c++)
        n += *c == ',';
    double *x = malloc((size_t)n * sizeof *x);
    int ok = x && parse_list(text, x, n) == n;
    free(x);
    return ok;
}

/* Looks up the header column of each name (prefix + name i); -1 if absent. Returns 0, or
 * -1 after reporting a bad header (unnamed or repeated column). Linear in the columns. */
static int header_columns(const csv_reader *r, const char *prefix, int n,
                          const char *(*name_of)(const mbd_model *, int), const mbd_model *m,
                          int *col)
{
    name_table cols;
    if (names_init(&cols, r->nfield) != 0) {
        fprintf(stderr, "mbd simulate: out of memory\n");
        return -1;
    }
    int rc = -1;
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
    size_t lp = strlen(prefix);
    char *name = NULL;
    size_t cap = 0;
    for (int i = 0; i < n; i++) {
        const char *nm = name_of(m, i);
        size_t len = strlen(nm);
        if (lp + len + 1 > cap) {
            cap = 2 * (lp + len + 1);
            char *p = realloc(name, cap);
            if (!p) {
                free(name);
                fprintf(stderr, "mbd simulate: out of memory\n");
                goto done;
            }
            name = p;
        }
        memcpy(name, prefix, lp);
        memcpy(name + lp, nm, len + 1);
        col[i] = names_find(&cols, name, lp + len);
    }
    free(name);
    rc = 0;
done:
    names_free(&cols);
    return rc;
}

static int find_column(const csv_reader *r, const char *name)
{
    for (size_t j = 0; j < r->nfield; j++)
        if (strcmp(r->field[j], name) == 0)
            return (int)j;
    return -1;
}

/* Reports the first missing column of a group; returns -1 if one is missing. */
static int require_columns(const csv_reader *r, const char *prefix, const int *col, int n,
                           const char *(*name_of)(const mbd_model *, int), const mbd_model *m)
{
    for (int i = 0; i < n; i++) {
        if (col[i] < 0) {
            cli_report(r, "missing column '%s%s'", prefix, name_of(m, i));
            return -1;
        }
    }
    return 0;
}

/* Reports the header's columns that name no coordinate or DOF (see cli.h). 0 or -1. */
static int check_unmatched(const sim_job *S, const csv_reader *r)
{
    name_table qn = {0}, dn = {0};
    int rc = -1;
    if (names_init(&qn, (size_t)S->nq) != 0 || names_init(&dn, (size_t)S->nv) != 0) {
        fprintf(stderr, "mbd simulate: out of memory\n");
    } else {
        for (int i = 0; i < S->nq; i++) {
            const char *n = mbd_model_q_name(S->model, i);
            names_add(&qn, n, strlen(n), i);
        }
        for (int i = 0; i < S->nv; i++) {
            const char *n = mbd_model_dof_name(S->model, i);
            names_add(&dn, n, strlen(n), i);
        }
        rc = cli_check_unmatched(r, &qn, &dn, S->opt);
    }
    names_free(&qn);
    names_free(&dn);
    return rc;
}

/* Opens a CSV and reads its header. Returns 0, or EXIT_INPUT after reporting. */
static int open_with_header(csv_reader *r, const char *path)
{
    if (csv_open(r, path) != 0) {
        fprintf(stderr, "mbd simulate: cannot open '%s': %s\n", path, strerror(errno));
        return EXIT_INPUT;
    }
    int k = csv_next(r);
    if (k == 1)
        return 0;
    if (k == 0)
        fprintf(stderr, "%s: no header line (the file is empty)\n", r->name);
    else if (k == -2)
        fprintf(stderr, "mbd simulate: out of memory\n");
    csv_close(r);
    return EXIT_INPUT;
}

/* The initial state from -i FILE: one row of q. (all) and qd. (all or none), optional t. */
static int read_initial(sim_job *S, const char *path)
{
    csv_reader r;
    int rc = open_with_header(&r, path);
    if (rc)
        return rc;
    int nq = S->nq, nv = S->nv, n = nq > nv ? nq : nv;
    int *cq = malloc((size_t)(n + 1) * sizeof *cq), *cv = malloc((size_t)(n + 1) * sizeof *cv);
    rc = EXIT_INPUT;
    if (!cq || !cv) {
        fprintf(stderr, "mbd simulate: out of memory\n");
        goto done;
    }
    if (check_unmatched(S, &r) != 0 ||
        header_columns(&r, "q.", nq, mbd_model_q_name, S->model, cq) != 0 ||
        header_columns(&r, "qd.", nv, mbd_model_dof_name, S->model, cv) != 0 ||
        require_columns(&r, "q.", cq, nq, mbd_model_q_name, S->model) != 0)
        goto done;
    int nqd = 0;
    for (int i = 0; i < nv; i++)
        nqd += cv[i] >= 0;
    if (nqd > 0 && require_columns(&r, "qd.", cv, nv, mbd_model_dof_name, S->model) != 0)
        goto done;
    int tcol = find_column(&r, "t");
    size_t ncol = r.nfield;
    int k = csv_next(&r);
    if (k == 0) {
        fprintf(stderr, "%s: no data row (the initial state needs one)\n", r.name);
        goto done;
    }
    if (k < 0)
        goto done;
    if (r.nfield != ncol) {
        cli_report(&r, "%zu fields, but the header has %zu", r.nfield, ncol);
        goto done;
    }
    for (int i = 0; i < nq; i++)
        if (csv_parse_double(r.field[cq[i]], &S->q[i]) != 0) {
            cli_report(&r, "column 'q.%s': '%s' is not a finite number",
                   mbd_model_q_name(S->model, i), r.field[cq[i]]);
            goto done;
        }
    for (int i = 0; i < nv && nqd > 0; i++)
        if (csv_parse_double(r.field[cv[i]], &S->qd[i]) != 0) {
            cli_report(&r, "column 'qd.%s': '%s' is not a finite number",
                   mbd_model_dof_name(S->model, i), r.field[cv[i]]);
            goto done;
        }
    if (tcol >= 0 && csv_parse_double(r.field[tcol], &S->t0) != 0) {
        cli_report(&r, "column 't': '%s' is not a finite number", r.field[tcol]);
        goto done;
    }
    k = csv_next(&r);
    if (k == 1) {
        cli_report(&r, "a second data row: the initial state is one row");
        goto done;
    }
    if (k == 0)
        rc = 0;
done:
    free(cq);
    free(cv);
    csv_close(&r);
    return rc;
}

/* The joint forces over time from --tau FILE: columns t and tau.NAME for every DOF. */
static int read_tau_table(sim_job *S, const char *path)
{
    csv_reader r;
    int rc = open_with_header(&r, path);
    if (rc)
        return rc;
    int nv = S->nv, cap = 0;
    int *col = malloc((size_t)(nv + 1) * sizeof *col);
    rc = EXIT_INPUT;
    if (!col) {
        fprintf(stderr, "mbd simulate: out of memory\n");
        goto done;
    }
    if (check_unmatched(S, &r) != 0 ||
        header_columns(&r, "tau.", nv, mbd_model_dof_name, S->model, col) != 0 ||
        require_columns(&r, "tau.", col, nv, mbd_model_dof_name, S->model) != 0)
        goto done;
    int tcol = find_column(&r, "t");
    if (tcol < 0) {
        cli_report(&r, "missing column 't'");
        goto done;
    }
    size_t ncol = r.nfield;
    int k;
    while ((k = csv_next(&r)) == 1) {
        if (r.nfield != ncol) {
            cli_report(&r, "%zu fields, but the header has %zu", r.nfield, ncol);
            goto done;
        }
        if (S->tau_rows == cap) {
            cap = cap ? 2 * cap : 64;
            double *t = realloc(S->tau_t, (size_t)cap * sizeof *t);
            if (t)
                S->tau_t = t;
            double *v = realloc(S->tau_v, (size_t)cap * (size_t)(nv > 0 ? nv : 1) * sizeof *v);
            if (v)
                S->tau_v = v;
            if (!t || !v) {
                fprintf(stderr, "mbd simulate: out of memory\n");
                goto done;
            }
        }
        int row = S->tau_rows;
        double *t = &S->tau_t[row];
        if (csv_parse_double(r.field[tcol], t) != 0) {
            cli_report(&r, "column 't': '%s' is not a finite number", r.field[tcol]);
            goto done;
        }
        if (row > 0 && !(*t > S->tau_t[row - 1])) {
            cli_report(&r, "t = %s is not after the previous row's %.17g", r.field[tcol],
                   S->tau_t[row - 1]);
            goto done;
        }
        for (int i = 0; i < nv; i++)
            if (csv_parse_double(r.field[col[i]], &S->tau_v[row * nv + i]) != 0) {
                cli_report(&r, "column 'tau.%s': '%s' is not a finite number",
                       mbd_model_dof_name(S->model, i), r.field[col[i]]);
                goto done;
            }
        S->tau_rows++;
    }
    if (k == -2)
        fprintf(stderr, "mbd simulate: out of memory\n");
    if (k == 0 && S->tau_rows == 0)
        fprintf(stderr, "%s: no data rows\n", r.name);
    else if (k == 0)
        rc = 0;
done:
    free(col);
    csv_close(&r);
    return rc;
}

/* control: the constant forces, or the table interpolated linearly in t */
static int sim_control(void *user, double t, const double *q, const double *qd, double *tau,
                       mbd_load *loads, int *nloads)
{
    (void)q; (void)qd; (void)loads; (void)nloads;
    sim_job *S = user;
    int nv = S->nv;
    if (S->tau_const) {
        memcpy(tau, S->tau_const, (size_t)nv * sizeof *tau);
    } else if (S->tau_rows > 0) {
        const double *T = S->tau_t;
        int n = S->tau_rows;
        if (t <= T[0] || n == 1) {
            memcpy(tau, S->tau_v, (size_t)nv * sizeof *tau);
        } else if (t >= T[n - 1]) {
            memcpy(tau, S->tau_v + (size_t)(n - 1) * (size_t)nv, (size_t)nv * sizeof *tau);
        } else {
            /* the interval [T[j], T[j+1]) holding t, searched from the last one found */
            int j = S->tau_row;
            while (j > 0 && T[j] > t)
                j--;
            while (j + 1 < n - 1 && T[j + 1] <= t)
                j++;
            S->tau_row = j;
            double w = (t - T[j]) / (T[j + 1] - T[j]);
            const double *a = S->tau_v + (size_t)j * (size_t)nv, *b = a + nv;
            for (int i = 0; i < nv; i++)
                tau[i] = a[i] + w * (b[i] - a[i]);
        }
    }
    return 0;
}

static void write_number(FILE *fp, double x, int prec)
{
    char buf[NUM_FORMAT_MAX];
    size_t n = prec ? num_format_digits(x, prec, buf) : num_format(x, buf);
    fwrite(buf, 1, n, fp);
}

static void write_state_row(sim_job *S, double t, const double *q, const double *qd)
{
    FILE *fp = S->out.fp;
    write_number(fp, t, 0);   /* t in the fewest digits that read back (0.003) */
    for (int i = 0; i < S->nq; i++) {
        fputc(',', fp);
        write_number(fp, q[i], S->prec);
    }
    for (int i = 0; i < S->nv; i++) {
        fputc(',', fp);
        write_number(fp, qd[i], S->prec);
    }
    fputc('\n', fp);
}

/* log: one row per step; a write error stops the run */
static int sim_log(void *user, double t, const double *q, const double *qd)
{
    sim_job *S = user;
    write_state_row(S, t, q, qd);
    return out_failed(&S->out);
}

int cmd_simulate(const cli_options *o)
{
    sim_job S;
    memset(&S, 0, sizeof S);
    int rc = cli_load_model(o, &S.model);
    if (rc)
        return rc;
    S.nq = mbd_model_nq(S.model);
    S.nv = mbd_model_nv(S.model);
    S.prec = o->precision;
    S.opt = o;
    int nq = S.nq, nv = S.nv, opened = 0;
    mbd_sim *sim = NULL;
    rc = EXIT_INPUT;
    S.q = cli_alloc_vec(nq);
    S.qd = cli_alloc_vec(nv);
    if (!S.q || !S.qd) {
        fprintf(stderr, "mbd simulate: out of memory\n");
        goto done;
    }

    /* initial state */
    if (o->q0) {
        if (parse_list(o->q0, S.q, nq) != nq) {
            fprintf(stderr, "mbd simulate: --q0 needs %d comma-separated finite numbers (the "
                    "coordinates listed by mbd info)\n", nq);
            goto done;
        }
        if (o->qd0 && parse_list(o->qd0, S.qd, nv) != nv) {
            fprintf(stderr, "mbd simulate: --qd0 needs %d comma-separated finite numbers\n", nv);
            goto done;
        }
    } else if (read_initial(&S, o->input) != 0) {
        goto done;
    }
    if (!(o->t_end >= S.t0)) {
        fprintf(stderr, "mbd simulate: --t-end %.17g is before the initial time %.17g\n",
                o->t_end, S.t0);
        goto done;
    }

    /* joint forces */
    if (o->tau && is_number_list(o->tau)) {
        S.tau_const = cli_alloc_vec(nv);
        if (!S.tau_const) {
            fprintf(stderr, "mbd simulate: out of memory\n");
            goto done;
        }
        if (parse_list(o->tau, S.tau_const, nv) != nv) {
            fprintf(stderr, "mbd simulate: --tau needs %d comma-separated numbers (one per "
                    "DOF), or a CSV file\n", nv);
            goto done;
        }
    } else if (o->tau && read_tau_table(&S, o->tau) != 0) {
        goto done;
    }

    mbd_sim_options so = mbd_sim_default_options();
    so.integrator = o->integrator;
    so.dt = o->dt;
    so.rtol = o->rtol;
    so.atol = o->atol;
    if (so.dt_max < so.dt)
        so.dt_max = so.dt;
    so.control = sim_control;
    so.log = sim_log;
    so.user = &S;
    so.max_loads = 0;
    sim = mbd_sim_create(S.model, &so);
    if (!sim) {
        fprintf(stderr, "mbd simulate: %s\n", mbd_last_message());
        goto done;
    }

    if (out_open(&S.out, o->output) != 0)
        goto done;
    opened = 1;
    fputs("t", S.out.fp);
    for (int i = 0; i < nq; i++)
        fprintf(S.out.fp, ",q.%s", mbd_model_q_name(S.model, i));
    for (int i = 0; i < nv; i++)
        fprintf(S.out.fp, ",qd.%s", mbd_model_dof_name(S.model, i));
    fputc('\n', S.out.fp);
    write_state_row(&S, S.t0, S.q, S.qd);

    double t = S.t0;
    int st = mbd_sim_run(sim, &t, o->t_end, S.q, S.qd);
    if (st == MBD_SIM_STOPPED) {
        out_failed(&S.out);
        fprintf(stderr, "mbd simulate: error writing the output at t = %.17g: %s\n", t,
                strerror(S.out.err ? S.out.err : EIO));
    } else if (st != MBD_OK) {
        const char *msg = mbd_last_message();
        fprintf(stderr, "mbd simulate: the simulation failed at t = %.17g: %s\n", t,
                msg && *msg ? msg : mbd_status_name(st));
    } else if (out_failed(&S.out)) {
        fprintf(stderr, "mbd simulate: error writing the output: %s\n", strerror(S.out.err));
    } else {
        rc = EXIT_OK;
    }
done:
    if (opened) {
        if (rc == EXIT_OK) {
            if (out_commit(&S.out) != 0)
                rc = EXIT_INPUT;
        } else {
            out_abort(&S.out);
        }
    }
    mbd_sim_free(sim);
    sim_job_free(&S);
    return rc;
}
