/*
 * test_cli_identify.c - mbd id --derivatives and mbd identify, run as a separate process
 * ($MBD_BUILD/mbd).
 *
 * The derivatives are compared bit for bit with mbd_inverse_dynamics_derivatives on the
 * same rows (the tool writes numbers that read back exactly), threads or not. identify is
 * fed rows that mbd id wrote for a known model (noise-free): its base parameters must be
 * those of the model, K pi, to 1e-9 relative, with K from mbd_base_parameters of the
 * regressor stacked here, and its physical parameters the model's own. The error paths
 * check exit codes, FILE:LINE messages and that a failed run leaves no output.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "mbd.h"
#include "mbd_derivatives.h"
#include "mbd_urdf.h"
#include "cli_harness.h"
#include "testutil.h"

#define PENDULUM "tests/models/double_pendulum.urdf"
#define PANDA "tests/models/panda.urdf"


/* ---- models and states ---------------------------------------------------------------- */

static mbd_model *load(const char *path, int floating)
{
    mbd_urdf_options o = mbd_urdf_default_options();
    o.floating_base = floating;
    o.no_mimic = 1;
    mbd_model *m = NULL;
    int st = mbd_urdf_load_file(path, &o, &m);
    if (st < 0)
        print_error("%s: %s\n", path, mbd_last_message());
    assert_true(st >= 0);
    return m;
}

/* Writes the states as q., qd., qdd. columns, then the text of extra_cols (header) and
 * extra[r] (row r, comma-first) when given. */
static void write_states(char *path, const mbd_model *m, const tu_states *s,
                         const char *extra_cols, char *const *extra)
{
    FILE *f = tu_cli_temp_file(path);
    int nv = s->nv;
    static const char *const pre[3] = {"q.", "qd.", "qdd."};
    for (int g = 0; g < 3; g++)
        for (int i = 0; i < nv; i++)
            fprintf(f, "%s%s%s", g || i ? "," : "", pre[g], mbd_model_dof_name(m, i));
    fprintf(f, "%s\n", extra_cols ? extra_cols : "");
    for (int r = 0; r < s->nrow; r++) {
        for (int i = 0; i < nv; i++)
            fprintf(f, "%s%.17g", i ? "," : "", s->q[r * nv + tu_cli_q_of_dof(m, i)]);
        for (int i = 0; i < nv; i++)
            fprintf(f, ",%.17g", s->qd[r * nv + i]);
        for (int i = 0; i < nv; i++)
            fprintf(f, ",%.17g", s->qdd[r * nv + i]);
        fprintf(f, "%s\n", extra ? extra[r] : "");
    }
    assert_int_equal(fclose(f), 0);
}

/* ---- mbd id --derivatives ------------------------------------------------------------------ */

static void derivatives_match_api(const char *path, int floating, int nrow, int threads)
{
    mbd_model *m = load(path, floating);
    int nv = mbd_model_nv(m);
    tu_states s;
    tu_states_random(&s, m, nrow, 7u + (unsigned)nrow);
    char in[64];
    write_states(in, m, &s, NULL, NULL);
    char *out, *err, *plain;
    assert_int_equal(tu_cli_run(&out, &err, "id %s --no-mimic %s -i %s --derivatives --threads %d",
                              path, floating ? "--floating-base" : "", in, threads),
                     0);
    assert_int_equal(tu_cli_run(&plain, NULL, "id %s --no-mimic %s -i %s", path,
                              floating ? "--floating-base" : "", in),
                     0);
    tu_table t, p;
    tu_table_parse(out, &t, 1);
    tu_table_parse(plain, &p, 1);
    assert_int_equal(t.nrow, nrow);
    assert_int_equal(t.ncol, nv + 6 + 2 * nv * nv);
    /* the first nv + 6 columns are those of plain mbd id */
    assert_int_equal(p.ncol, nv + 6);
    for (int j = 0; j < p.ncol; j++)
        assert_string_equal(t.name[j], p.name[j]);
    for (int r = 0; r < nrow; r++)
        for (int j = 0; j < p.ncol; j++)
            assert_memory_equal(&t.v[r * t.ncol + j], &p.v[r * p.ncol + j], sizeof(double));
    /* names: dtau_dq.ROW.COL row-major, then dtau_dqd */
    char name[512];
    for (int g = 0; g < 2; g++)
        for (int i = 0; i < nv; i++)
            for (int j = 0; j < nv; j++) {
                snprintf(name, sizeof name, "%s.%s.%s", g ? "dtau_dqd" : "dtau_dq",
                         mbd_model_dof_name(m, i), mbd_model_dof_name(m, j));
                assert_string_equal(t.name[nv + 6 + g * nv * nv + i * nv + j], name);
            }
    mbd_data *d = mbd_data_create(m);
    double *q = tu_alloc(nv), *dq = tu_alloc(nv * nv), *dqd = tu_alloc(nv * nv);
    for (int r = 0; r < nrow; r++) {
        memcpy(q, s.q + r * nv, (size_t)nv * sizeof *q);
        assert_true(mbd_inverse_dynamics_derivatives(m, d, q, s.qd + r * nv, s.qdd + r * nv,
                                                     NULL, 0, dq, dqd) >= 0);
        const double *row = t.v + r * t.ncol + nv + 6;
        for (int k = 0; k < nv * nv; k++) {
            if (memcmp(&row[k], &dq[k], sizeof(double)) != 0 ||
                memcmp(&row[nv * nv + k], &dqd[k], sizeof(double)) != 0)
                print_error("%s row %d entry %d: %.17g %.17g vs %.17g %.17g\n", path, r, k,
                            row[k], row[nv * nv + k], dq[k], dqd[k]);
            assert_memory_equal(&row[k], &dq[k], sizeof(double));
            assert_memory_equal(&row[nv * nv + k], &dqd[k], sizeof(double));
        }
    }
    free(q);
    free(dq);
    free(dqd);
    mbd_data_free(d);
    tu_table_free(&t);
    tu_table_free(&p);
    free(out);
    free(err);
    free(plain);
    unlink(in);
    tu_states_free(&s);
    mbd_model_free(m);
}

static void test_id_derivatives_match_api(void **state)
{
    (void)state;
    derivatives_match_api(PENDULUM, 0, 5, 1);
    derivatives_match_api(PANDA, 0, 20, 1);
    derivatives_match_api(PANDA, 1, 20, 1);
    /* enough rows for several workers: the order and the numbers stay */
    derivatives_match_api(PENDULUM, 1, 900, 3);
}

static void test_id_derivatives_help_and_usage(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(tu_cli_run(&out, NULL, "id --help"), 0);
    assert_non_null(strstr(out, "--derivatives"));
    assert_non_null(strstr(out, "dtau_dq.ROW.COL"));
    assert_non_null(strstr(out, "tangent-space"));
    free(out);
    char in[64];
    FILE *f = tu_cli_temp_file(in);
    fprintf(f, "q.joint1,q.joint2\n0,0\n");
    fclose(f);
    char *err;
    assert_int_equal(tu_cli_run(NULL, &err, "mass " PENDULUM " -i %s --derivatives", in), 2);
    assert_non_null(strstr(err, "unknown option '--derivatives'"));
    free(err);
    unlink(in);
}

/* ---- mbd identify ---------------------------------------------------------------------------- */

/* Rows of mbd id for states s (all of its columns after a comma each). */
static char **id_rows(const char *path, int floating, const mbd_model *m, const tu_states *s,
                      char **header)
{
    char in[64];
    write_states(in, m, s, NULL, NULL);
    char *out;
    assert_int_equal(tu_cli_run(&out, NULL, "id %s --no-mimic %s -i %s", path,
                              floating ? "--floating-base" : "", in),
                     0);
    unlink(in);
    char **rows = calloc((size_t)s->nrow, sizeof *rows), *save = NULL;
    assert_non_null(rows);
    int r = -1;
    for (char *line = strtok_r(out, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        size_t n = strlen(line);
        char *x = malloc(n + 2);
        assert_non_null(x);
        x[0] = ',';
        memcpy(x + 1, line, n + 1);
        if (r < 0)
            *header = x;
        else
            rows[r] = x;
        r++;
    }
    assert_int_equal(r, s->nrow);
    free(out);
    return rows;
}

static void free_rows(char **rows, int n)
{
    for (int r = 0; r < n; r++)
        free(rows[r]);
    free(rows);
}

/* The identification of `from` (tau, base, both) from noise-free rows recovers K pi. */
static void identify_recovers(const char *path, int floating, const char *from, int nrow,
                              const char *extra_options)
{
    mbd_model *m = load(path, floating);
    int nv = mbd_model_nv(m), nb = mbd_model_body_count(m), cols = 10 * nb;
    tu_states s;
    tu_states_random(&s, m, nrow, 1234u + (unsigned)nv);
    char *header;
    char **rows = id_rows(path, floating, m, &s, &header);
    char data[64], params[64], base[64];
    write_states(data, m, &s, header, rows);
    fclose(tu_cli_temp_file(params));
    fclose(tu_cli_temp_file(base));
    char *out, *err;
    int rc = tu_cli_run(&out, &err, "identify %s --no-mimic %s -i %s -o %s --base-out %s "
                                  "--from %s %s",
                      path, floating ? "--floating-base" : "", data, params, base, from,
                      extra_options);
    if (rc != 0)
        print_error("%s", err);
    assert_int_equal(rc, 0);
    assert_non_null(strstr(out, "physical: yes"));
    assert_non_null(strstr(out, "base parameters: "));

    /* the same stack here: per sample its tau rows, then its base-wrench rows */
    int use_tau = strcmp(from, "base") != 0, use_base = strcmp(from, "tau") != 0;
    int per = (use_tau ? nv : 0) + (use_base ? 6 : 0);
    double *W = tu_alloc(nrow * per * cols), *Y = tu_alloc(nv * cols), *Yb = tu_alloc(6 * cols);
    mbd_data *d = mbd_data_create(m);
    for (int r = 0; r < nrow; r++) {
        assert_true(mbd_regressor(m, d, s.q + r * nv, s.qd + r * nv, s.qdd + r * nv, Y, Yb) >=
                    0);
        double *at = W + (size_t)r * (size_t)per * (size_t)cols;
        if (use_tau) {
            memcpy(at, Y, (size_t)(nv * cols) * sizeof *Y);
            at += nv * cols;
        }
        if (use_base)
            memcpy(at, Yb, (size_t)(6 * cols) * sizeof *Yb);
    }
    int rank = 0, *independent = calloc((size_t)cols, sizeof *independent);
    double *K = tu_alloc(cols * cols), *pi = tu_alloc(cols);
    assert_non_null(independent);
    assert_true(mbd_base_parameters(W, nrow * per, cols, 0.0, &rank, independent, K) >= 0);
    assert_true(rank > 0);
    assert_true(mbd_model_parameters(m, pi) >= 0);

    char *btext = tu_read_file(base, NULL);
    tu_table bt;
    tu_table_parse(btext, &bt, 1);
    assert_int_equal(bt.ncol, 3);
    assert_int_equal(bt.nrow, rank);
    double *beta = tu_alloc(rank), *got = tu_alloc(rank);
    for (int k = 0; k < rank; k++) {
        char name[512];
        snprintf(name, sizeof name, "%s.%s", mbd_body_name(m, independent[k] / 10),
                 (const char *const[]){"m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_xz",
                                       "I_yy", "I_yz", "I_zz"}[independent[k] % 10]);
        assert_string_equal(bt.first[k], name);
        for (int j = 0; j < cols; j++)
            beta[k] += K[(size_t)k * (size_t)cols + (size_t)j] * pi[j];
        got[k] = bt.v[k * 3 + 1];
    }
    double big = 0.0;
    for (int k = 0; k < rank; k++)
        big = fabs(beta[k]) > big ? fabs(beta[k]) : big;
    /* each base parameter to 1e-9 of itself; those that are zero up to rounding (a
     * symmetric body's first moment) to 1e-12 of the largest */
    for (int k = 0; k < rank; k++) {
        double e = fabs(got[k] - beta[k]), tol = 1e-9 * fabs(beta[k]) + 1e-12 * big;
        if (e > tol)
            print_error("%s --from %s: base parameter %s: %.17g, model %.17g\n", path, from,
                        bt.first[k], got[k], beta[k]);
        assert_true(e <= tol);
    }
    /* the physical parameters nearest the model's among those with these base parameters
     * are the model's own */
    char *ptext = tu_read_file(params, NULL);
    tu_table pt;
    tu_table_parse(ptext, &pt, 1);
    assert_int_equal(pt.nrow, nb);
    assert_int_equal(pt.ncol, 11);
    assert_string_equal(pt.name[1], "m");
    assert_string_equal(pt.name[10], "I_zz");
    for (int b = 0; b < nb; b++) {
        assert_string_equal(pt.first[b], mbd_body_name(m, b));
        double scale = fabs(pi[10 * b]) + 1e-6;
        for (int k = 0; k < 10; k++) {
            double e = fabs(pt.v[b * 11 + 1 + k] - pi[10 * b + k]);
            if (e > 1e-8 * scale)
                print_error("%s body %d param %d: %.17g vs %.17g\n", path, b, k,
                            pt.v[b * 11 + 1 + k], pi[10 * b + k]);
            assert_true(e <= 1e-8 * scale);
        }
    }
    tu_table_free(&bt);
    tu_table_free(&pt);
    free(btext);
    free(ptext);
    free(beta);
    free(got);
    free(K);
    free(pi);
    free(independent);
    free(W);
    free(Y);
    free(Yb);
    mbd_data_free(d);
    free(out);
    free(err);
    unlink(data);
    unlink(params);
    unlink(base);
    free(header);
    free_rows(rows, nrow);
    tu_states_free(&s);
    mbd_model_free(m);
}

static void test_identify_panda_from_tau(void **state)
{
    (void)state;
    identify_recovers(PANDA, 0, "tau", 60, "");
}

static void test_identify_panda_from_base_and_both(void **state)
{
    (void)state;
    identify_recovers(PANDA, 0, "base", 60, "--sigma-force 2 --sigma-torque 0.5");
    identify_recovers(PANDA, 0, "both", 40, "--sigma-tau 0.1");
}

static void test_identify_floating_pendulum(void **state)
{
    (void)state;
    identify_recovers(PENDULUM, 1, "base", 30, "");
    identify_recovers(PENDULUM, 1, "both", 30, "--precision 17");
}

static void test_identify_report_to_stderr_and_prior(void **state)
{
    (void)state;
    mbd_model *m = load(PENDULUM, 0);
    tu_states s;
    tu_states_random(&s, m, 20, 5u);
    char *header;
    char **rows = id_rows(PENDULUM, 0, m, &s, &header);
    char data[64];
    write_states(data, m, &s, header, rows);
    char *out, *err;
    assert_int_equal(tu_cli_run(&out, &err, "identify " PENDULUM " -i %s --prior-std 0.1", data),
                     0);
    /* the parameters on standard output, the report on standard error */
    assert_true(strncmp(out, "body,m,mc_x,mc_y,mc_z,I_xx,I_xy,I_xz,I_yy,I_yz,I_zz\n", 52) == 0);
    assert_non_null(strstr(err, "condition number"));
    assert_non_null(strstr(err, "physical: yes"));
    free(out);
    free(err);
    unlink(data);
    free(header);
    free_rows(rows, s.nrow);
    tu_states_free(&s);
    mbd_model_free(m);
}

/* Noisy joint forces (Gaussian, standard deviation sigma, fixed seed): told the noise, the
 * fit's weighted residual RMS (in units of tau: the weights are normalised) is about sigma
 * and every base parameter lies within 5 of its standard
 * deviations of the model's (a check of the standard deviations the tool reports). */
static void test_identify_noise_within_std_dev(void **state)
{
    (void)state;
    const double sigma = 0.02;
    mbd_model *m = load(PANDA, 0);
    int nv = mbd_model_nv(m), nb = mbd_model_body_count(m), cols = 10 * nb, nrow = 300;
    tu_states s;
    tu_states_random(&s, m, nrow, 4242u);
    mbd_data *d = mbd_data_create(m);
    double *tau = tu_alloc(nv), *Y = tu_alloc(nv * cols), *W = tu_alloc(nrow * nv * cols);
    char **extra = calloc((size_t)nrow, sizeof *extra);
    assert_non_null(extra);
    unsigned seed = 77;
    for (int r = 0; r < nrow; r++) {
        assert_true(mbd_inverse_dynamics(m, d, s.q + r * nv, s.qd + r * nv, s.qdd + r * nv,
                                         NULL, 0, tau) >= 0);
        assert_true(mbd_regressor(m, d, s.q + r * nv, s.qd + r * nv, s.qdd + r * nv, Y, NULL) >=
                    0);
        memcpy(W + (size_t)r * (size_t)(nv * cols), Y, (size_t)(nv * cols) * sizeof *Y);
        extra[r] = malloc((size_t)nv * 32 + 1);
        assert_non_null(extra[r]);
        char *p = extra[r];
        for (int i = 0; i < nv; i++) {
            /* Box-Muller */
            double u1 = tu_uniform(&seed, 1e-12, 1.0), u2 = tu_uniform(&seed, 0.0, 1.0);
            double noise = sigma * sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
            p += sprintf(p, ",%.17g", tau[i] + noise);
        }
    }
    char header[4096], *h = header;
    for (int i = 0; i < nv; i++)
        h += sprintf(h, ",tau.%s", mbd_model_dof_name(m, i));
    char data[64], base[64];
    write_states(data, m, &s, header, extra);
    fclose(tu_cli_temp_file(base));
    char *out, *err;
    assert_int_equal(tu_cli_run(&out, &err, "identify " PANDA " --no-mimic -i %s -o /dev/null "
                                          "--base-out %s --sigma-tau %g",
                              data, base, sigma),
                     0);
    const char *rms = strstr(out, "weighted residual RMS: ");
    assert_non_null(rms);
    double x = strtod(rms + 23, NULL);
    if (!(x > 0.9 * sigma && x < 1.1 * sigma))
        print_error("weighted residual RMS %g, expected about %g\n", x, sigma);
    assert_true(x > 0.9 * sigma && x < 1.1 * sigma);
    int rank = 0, *independent = calloc((size_t)cols, sizeof *independent);
    double *K = tu_alloc(cols * cols), *pi = tu_alloc(cols);
    assert_non_null(independent);
    assert_true(mbd_base_parameters(W, nrow * nv, cols, 0.0, &rank, independent, K) >= 0);
    assert_true(mbd_model_parameters(m, pi) >= 0);
    char *btext = tu_read_file(base, NULL);
    tu_table bt;
    tu_table_parse(btext, &bt, 1);
    assert_int_equal(bt.nrow, rank);
    double worst = 0.0;
    for (int k = 0; k < rank; k++) {
        double beta = 0.0;
        for (int j = 0; j < cols; j++)
            beta += K[(size_t)k * (size_t)cols + (size_t)j] * pi[j];
        double z = fabs(bt.v[k * 3 + 1] - beta) / bt.v[k * 3 + 2];
        worst = z > worst ? z : worst;
        assert_true(bt.v[k * 3 + 2] > 0.0);
    }
    if (!(worst < 5.0))
        print_error("a base parameter is %g standard deviations off\n", worst);
    assert_true(worst < 5.0);
    /* and the noise is visible: not all within a tiny fraction of a deviation */
    assert_true(worst > 0.5);
    tu_table_free(&bt);
    free(btext);
    free(K);
    free(pi);
    free(independent);
    free(out);
    free(err);
    unlink(data);
    unlink(base);
    free_rows(extra, nrow);
    free(tau);
    free(Y);
    free(W);
    mbd_data_free(d);
    tu_states_free(&s);
    mbd_model_free(m);
}

/* Joint forces of the wrong sign: no physical parameters fit them. The tool says so (report
 * and a warning), exits 0 and writes the nearest physical parameters. */
static void test_identify_not_physical(void **state)
{
    (void)state;
    mbd_model *m = load(PENDULUM, 0);
    int nv = mbd_model_nv(m), nb = mbd_model_body_count(m);
    tu_states s;
    tu_states_random(&s, m, 30, 9u);
    mbd_data *d = mbd_data_create(m);
    double *tau = tu_alloc(nv);
    char **extra = calloc((size_t)s.nrow, sizeof *extra);
    assert_non_null(extra);
    for (int r = 0; r < s.nrow; r++) {
        assert_true(mbd_inverse_dynamics(m, d, s.q + r * nv, s.qd + r * nv, s.qdd + r * nv,
                                         NULL, 0, tau) >= 0);
        extra[r] = malloc((size_t)nv * 32 + 1);
        assert_non_null(extra[r]);
        char *p = extra[r];
        for (int i = 0; i < nv; i++)
            p += sprintf(p, ",%.17g", -tau[i]);
    }
    char data[64], params[64];
    write_states(data, m, &s, ",tau.joint1,tau.joint2", extra);
    fclose(tu_cli_temp_file(params));
    char *out, *err;
    assert_int_equal(tu_cli_run(&out, &err, "identify " PENDULUM " -i %s -o %s", data, params),
                     0);
    assert_non_null(strstr(out, "physical: no: "));
    assert_non_null(strstr(err, "warning: the least-squares parameters are not physical"));
    char *ptext = tu_read_file(params, NULL);
    tu_table pt;
    tu_table_parse(ptext, &pt, 1);
    assert_int_equal(pt.nrow, nb);
    double *pi = tu_alloc(10 * nb), min_eig = 0.0;
    for (int b = 0; b < nb; b++)
        for (int k = 0; k < 10; k++)
            pi[10 * b + k] = pt.v[b * 11 + 1 + k];
    int body = -2;
    assert_true(mbd_pseudo_inertia_min_eigenvalue(pi, nb, &min_eig, &body) >= 0);
    assert_true(min_eig >= -1e-12);
    tu_table_free(&pt);
    free(ptext);
    free(pi);
    free(out);
    free(err);
    unlink(data);
    unlink(params);
    free_rows(extra, s.nrow);
    free(tau);
    mbd_data_free(d);
    tu_states_free(&s);
    mbd_model_free(m);
}

/* A one-link URDF whose joint turns about the vertical: at rest nothing excites it. */
static void write_vertical_urdf(char *path)
{
    FILE *f = tu_cli_temp_file(path);
    fprintf(f, "<robot name=\"spin\">\n"
               "  <link name=\"ground\"/>\n"
               "  <link name=\"arm\"><inertial><origin xyz=\"0.1 0 0\"/><mass value=\"2\"/>\n"
               "    <inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.02\" iyz=\"0\" "
               "izz=\"0.03\"/></inertial></link>\n"
               "  <joint name=\"spin\" type=\"continuous\"><parent link=\"ground\"/>\n"
               "    <child link=\"arm\"/><axis xyz=\"0 0 1\"/></joint>\n"
               "</robot>\n");
    assert_int_equal(fclose(f), 0);
}

static int identify_text(const char *model, const char *text, char **err, const char *opts)
{
    char in[64], outp[64];
    FILE *f = tu_cli_temp_file(in);
    fputs(text, f);
    fclose(f);
    strcpy(outp, in);
    strcat(outp, ".out");
    int rc = tu_cli_run(NULL, err, "identify %s -i %s -o %s %s", model, in, outp, opts);
    /* a failed run leaves no output */
    if (rc != 0)
        assert_true(access(outp, F_OK) != 0);
    unlink(outp);
    unlink(in);
    return rc;
}

static void expect_error(const char *model, const char *text, const char *opts, int code,
                         const char *message)
{
    char *err;
    int rc = identify_text(model, text, &err, opts);
    if (rc != code || !strstr(err, message))
        print_error("expected %d '%s', got %d: %s\n", code, message, rc, err);
    assert_int_equal(rc, code);
    assert_non_null(strstr(err, message));
    free(err);
}

#define HEAD "q.joint1,q.joint2,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2"

static void test_identify_errors(void **state)
{
    (void)state;
    expect_error(PENDULUM, HEAD ",tau.joint1\n0.1,0.2,0.3,0.4,0.5,0.6,1\n", "", 1,
                 "missing column 'tau.joint2'");
    expect_error(PENDULUM, HEAD ",tau.joint1,tau.joint2\n0.1,0.2,0.3,0.4,0.5,0.6,1,2\n",
                 "--from base", 1, "missing column 'base.tx'");
    expect_error(PENDULUM, "q.joint1,qd.joint1,qd.joint2,qdd.joint1,qdd.joint2\n", "", 1,
                 "missing column 'q.joint2'");
    expect_error(PENDULUM,
                 HEAD ",tau.joint1,tau.joint2\n0.1,0.2,0.3,0.4,0.5,0.6,1,2\n"
                      "0.1,0.2,abc,0.4,0.5,0.6,1,2\n",
                 "", 1, ":3: column 'qd.joint1': 'abc' is not a finite number");
    expect_error(PENDULUM, HEAD ",tau.joint1,tau.joint2\n0.1,0.2,0.3,0.4,0.5,0.6,1,1e999\n",
                 "", 1, ":2: column 'tau.joint2': '1e999' is not a finite number");
    expect_error(PENDULUM, HEAD ",tau.joint1,tau.joint2\n0.1,0.2,0.3,0.4,0.5,0.6,1\n", "", 1,
                 ":2: 7 fields, but the header has 8");
    expect_error(PENDULUM, HEAD ",tau.joint1,tau.joint2\n", "", 1, "no data rows");
    expect_error(PENDULUM, "", "", 1, "no header line");
    expect_error(PENDULUM, HEAD ",tau.joint1,tau.joint2,tau.joint3\n", "", 1,
                 "'tau.joint3'");
    /* a singular regressor: a vertical axis at rest */
    char urdf[64];
    write_vertical_urdf(urdf);
    expect_error(urdf, "q.spin,qd.spin,qdd.spin,tau.spin\n0,0,0,0\n0.5,0,0,0\n", "", 1,
                 "the regressor is zero");
    unlink(urdf);
    /* usage */
    expect_error(PENDULUM, HEAD "\n", "--from wrench", 2, "--from needs tau, base or both");
    expect_error(PENDULUM, HEAD "\n", "--sigma-tau 0", 2, "'--sigma-tau' must be positive");
    expect_error(PENDULUM, HEAD "\n", "--sigma-force x", 2,
                 "'--sigma-force' needs a finite number");
    expect_error(PENDULUM, HEAD "\n", "--prior-std -1", 2, "'--prior-std' must be zero");
    char *err;
    assert_int_equal(tu_cli_run(NULL, &err, "identify " PENDULUM), 2);
    assert_non_null(strstr(err, "no input: give -i DATA.csv"));
    free(err);
    assert_int_equal(tu_cli_run(NULL, &err, "identify " PENDULUM " -i /nonexistent/x.csv"), 1);
    assert_non_null(strstr(err, "cannot open '/nonexistent/x.csv'"));
    free(err);
}

int main(void)
{
    const char *b = getenv("MBD_BUILD");
    snprintf(tu_cli_tool, sizeof tu_cli_tool, "%s/mbd", b && *b ? b : "build");
    if (access(tu_cli_tool, X_OK) != 0) {
        fprintf(stderr, "test_cli_identify: %s is not built (set MBD_BUILD)\n", tu_cli_tool);
        return 1;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_id_derivatives_match_api),
        cmocka_unit_test(test_id_derivatives_help_and_usage),
        cmocka_unit_test(test_identify_panda_from_tau),
        cmocka_unit_test(test_identify_panda_from_base_and_both),
        cmocka_unit_test(test_identify_floating_pendulum),
        cmocka_unit_test(test_identify_report_to_stderr_and_prior),
        cmocka_unit_test(test_identify_noise_within_std_dev),
        cmocka_unit_test(test_identify_not_physical),
        cmocka_unit_test(test_identify_errors),
    };
    int fails = cmocka_run_group_tests(tests, NULL, NULL);
    tu_print_margins();
    return fails;
}
