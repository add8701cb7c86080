/*
 * bench_cli.c - the mbd tool's rows per second against the library's single-thread rate on
 * the same model and states: mbd id, fd and mass on 100,000 rows (Panda arm, 9 DOF; Solo12
 * on a floating base, 18 DOF), the tool with 1 and 2 threads writing to /dev/null, medians
 * of RUNS runs; then a 100,000-link chain through info, id and fd, and the number
 * conversions against printf and strtod (the fastest of RUNS passes over a million
 * numbers; num_parse_list reads them as one comma-separated line). Writes
 * BUILD/bench/cli.csv.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>
#include <time.h>

#include "../libmbd/cli/numfmt.h"
#include "mbd.h"
#include "mbd_urdf.h"
#include "timing.h"

enum { ROWS = 100000, RUNS = 3 };

static const char *build_dir(void)
{
    const char *b = getenv("MBD_BUILD");
    return b && *b ? b : "build";
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median3(double *v)
{
    qsort(v, RUNS, sizeof *v, cmp_double);
    return v[RUNS / 2];
}

/* user + system seconds of the children waited for so far */
static double children_cpu(void)
{
    struct rusage ru;
    if (getrusage(RUSAGE_CHILDREN, &ru) != 0)
        return 0;
    return (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
           (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
}

static double process_cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double last_cpu;   /* CPU seconds of the last command or API loop */

/* wall seconds of one shell command (its output discarded); negative if it failed */
static double time_command(const char *cmd)
{
    double c0 = children_cpu();
    double t0 = bench_now_ns();
    int st = system(cmd);
    double t = (bench_now_ns() - t0) * 1e-9;
    last_cpu = children_cpu() - c0;
    return st == 0 ? t : -1.0;
}

typedef enum op { OP_ID, OP_FD, OP_MASS } op;
static const char *const op_cmd[] = {"id", "fd", "mass"};

/* single-thread library calls per second over the states (the tool's work for a row: id
 * also computes the base wrench) */
static double api_rate(op o, const mbd_model *m, const double *x, int nv)
{
    mbd_data *d = mbd_data_create(m);
    double *out = malloc(sizeof(double) * (size_t)(nv * nv + 6));
    double t[RUNS], c[RUNS];
    for (int r = 0; r < RUNS; r++) {
        double c0 = process_cpu();
        double t0 = bench_now_ns();
        for (int k = 0; k < ROWS; k++) {
            const double *s = x + (size_t)k * 4 * (size_t)nv;
            if (o == OP_ID) {
                mbd_inverse_dynamics(m, d, s, s + nv, s + 2 * nv, NULL, 0, out);
                mbd_base_wrench(m, d, NULL, out + nv);
            } else if (o == OP_FD) {
                mbd_forward_dynamics(m, d, s, s + nv, s + 3 * nv, NULL, 0, out);
            } else {
                mbd_mass_matrix(m, d, s, out);
            }
        }
        t[r] = (bench_now_ns() - t0) * 1e-9;
        c[r] = process_cpu() - c0;
    }
    free(out);
    mbd_data_free(d);
    last_cpu = median3(c);
    return ROWS / median3(t);
}

static void run_model(const char *label, const char *urdf, int floating, FILE *csv)
{
    mbd_urdf_options uo = mbd_urdf_default_options();
    uo.floating_base = floating;
    mbd_model *m = NULL;
    if (mbd_urdf_load_file(urdf, &uo, &m) < 0 || !m) {
        printf("%s: %s\n", urdf, mbd_last_message());
        return;
    }
    int nv = mbd_model_nv(m);
    /* states: q, qd, qdd, tau in [-1, 1] (Tait-Bryan psi well away from gimbal lock) */
    double *x = malloc(sizeof(double) * (size_t)ROWS * 4 * (size_t)nv);
    unsigned seed = 3;
    for (size_t k = 0; k < (size_t)ROWS * 4 * (size_t)nv; k++) {
        seed = seed * 1664525u + 1013904223u;
        x[k] = (double)(seed >> 8) / (double)(1u << 24) * 2.0 - 1.0;
    }
    char path[512];
    snprintf(path, sizeof path, "%s/bench/cli_%s.csv", build_dir(), label);
    FILE *f = fopen(path, "w");
    if (!f) {
        printf("cannot write %s\n", path);
        free(x);
        mbd_model_free(m);
        return;
    }
    static const char *const prefix[4] = {"q.", "qd.", "qdd.", "tau."};
    fputs("t", f);
    for (int g = 0; g < 4; g++)
        for (int i = 0; i < nv; i++)
            fprintf(f, ",%s%s", prefix[g], mbd_model_dof_name(m, i));
    fputc('\n', f);
    char num[NUM_FORMAT_MAX];
    for (int k = 0; k < ROWS; k++) {
        fprintf(f, "%.3f", 0.001 * k);
        for (int j = 0; j < 4 * nv; j++) {
            num_format(x[(size_t)k * 4 * (size_t)nv + (size_t)j], num);
            fprintf(f, ",%s", num);
        }
        fputc('\n', f);
    }
    fclose(f);
    for (int o = OP_ID; o <= OP_MASS; o++) {
        double api = api_rate((op)o, m, x, nv), rate[2], cpu[2], api_cpu = last_cpu;
        for (int th = 1; th <= 2; th++) {
            char cmd[2048];
            snprintf(cmd, sizeof cmd, "'%s/mbd' %s %s%s -i %s -o /dev/null --threads %d",
                     build_dir(), op_cmd[o], urdf, floating ? " --floating-base" : "", path,
                     th);
            double t[RUNS], c[RUNS];
            for (int r = 0; r < RUNS; r++) {
                t[r] = time_command(cmd);
                c[r] = last_cpu;
            }
            double med = median3(t);
            rate[th - 1] = med > 0 ? ROWS / med : 0.0;
            cpu[th - 1] = median3(c);
        }
        /* with both CPUs its own, the 2-thread run would take half its CPU time (if it
         * splits its work evenly): the ratio to the API's CPU time, whatever the load */
        double cpu_ratio = cpu[1] > 0 ? 2 * api_cpu / cpu[1] : 0.0;
        printf("  %-8s %-5s %12.0f %12.0f %12.0f %8.2f %8.2f %8.2f %8.2f\n", label, op_cmd[o], api,
               rate[0], rate[1], rate[0] / api, rate[1] / api, cpu[1], cpu_ratio);
        if (csv)
            fprintf(csv, "%s,%s,%d,%.0f,%.0f,%.0f,%.4f,%.4f,%.3f,%.4f\n", label, op_cmd[o], ROWS,
                    api, rate[0], rate[1], rate[0] / api, rate[1] / api, cpu[1], cpu_ratio);
    }
    remove(path);
    free(x);
    mbd_model_free(m);
}

/* a chain of n revolute links through info, id and fd (one row) */
static void run_chain(int n, FILE *csv)
{
    char urdf[512], in[512];
    snprintf(urdf, sizeof urdf, "%s/bench/cli_chain.urdf", build_dir());
    snprintf(in, sizeof in, "%s/bench/cli_chain.csv", build_dir());
    FILE *f = fopen(urdf, "w"), *g = fopen(in, "w");
    if (!f || !g) {
        printf("cannot write the chain files\n");
        if (f)
            fclose(f);
        if (g)
            fclose(g);
        return;
    }
    fprintf(f, "<?xml version=\"1.0\"?>\n<robot name=\"chain\">\n");
    for (int i = 0; i <= n; i++)
        fprintf(f, "<link name=\"l%d\"><inertial><origin xyz=\"0.05 0 0\"/><mass value=\"1\"/>"
                   "<inertia ixx=\"1e-3\" ixy=\"0\" ixz=\"0\" iyy=\"1e-3\" iyz=\"0\" izz=\"1e-3\"/>"
                   "</inertial></link>\n", i);
    for (int i = 0; i < n; i++)
        fprintf(f, "<joint name=\"j%d\" type=\"revolute\"><parent link=\"l%d\"/><child "
                   "link=\"l%d\"/><origin xyz=\"0.1 0 0\"/><axis xyz=\"0 0 1\"/></joint>\n",
                i, i, i + 1);
    fprintf(f, "</robot>\n");
    fclose(f);
    static const char *const prefix[4] = {"q.", "qd.", "qdd.", "tau."};
    for (int p = 0; p < 4; p++)
        for (int i = 0; i < n; i++)
            fprintf(g, "%s%sj%d", p || i ? "," : "", prefix[p], i);
    fputc('\n', g);
    for (int k = 0; k < 4 * n; k++)
        fprintf(g, "%s0.01", k ? "," : "");
    fputc('\n', g);
    fclose(g);
    static const char *const cmds[] = {"info", "id", "fd"};
    for (int c = 0; c < 3; c++) {
        char cmd[2048];
        snprintf(cmd, sizeof cmd, "'%s/mbd' %s %s%s%s > /dev/null", build_dir(), cmds[c], urdf,
                 c ? " -i " : "", c ? in : "");
        double t = time_command(cmd);
        printf("  %d-link chain: mbd %-4s %6.2f s\n", n, cmds[c], t);
        if (csv)
            fprintf(csv, "chain%d,%s,1,,,,%.3f,\n", n, cmds[c], t);
    }
    remove(urdf);
    remove(in);
}

static void run_numbers(FILE *csv)
{
    enum { N = 1000000 };
    double *x = malloc(N * sizeof *x), sum = 0;
    char(*txt)[NUM_FORMAT_MAX] = malloc((size_t)N * NUM_FORMAT_MAX);
    size_t *len = malloc(N * sizeof *len);
    unsigned seed = 9;
    for (int k = 0; k < N; k++) {
        seed = seed * 1664525u + 1013904223u;
        x[k] = ((double)seed / 4294967296.0 - 0.5) * pow(10.0, (int)(seed % 13) - 6);
    }
    /* each loop the fastest of RUNS passes, the first of which also brings the texts'
     * memory in (its page faults are no conversion's time) */
    double t[4] = {1e300, 1e300, 1e300, 1e300};
    for (int r = 0; r < RUNS; r++) {
        double t0 = bench_now_ns();
        for (int k = 0; k < N; k++)
            len[k] = num_format(x[k], txt[k]);
        double dt = bench_now_ns() - t0;
        t[0] = dt < t[0] ? dt : t[0];
        t0 = bench_now_ns();
        for (int k = 0; k < N; k++) {
            double v;
            num_parse(txt[k], len[k], &v);
            sum += v;
        }
        dt = bench_now_ns() - t0;
        t[1] = dt < t[1] ? dt : t[1];
    }
    /* the same texts as one comma-separated line, read at once as the tool reads a row */
    char *line = malloc((size_t)N * NUM_FORMAT_MAX), *lp = line;
    double *back = malloc(N * sizeof *back), t_list = 1e300;
    for (int k = 0; k < N; k++) {
        memcpy(lp, txt[k], len[k]);
        lp += len[k];
        *lp++ = ',';
    }
    for (int r = 0; r < RUNS; r++) {
        const char *stop;
        double t0 = bench_now_ns();
        size_t got = num_parse_list(line, lp - 1, back, N, &stop);
        double dt = bench_now_ns() - t0;
        t_list = dt < t_list ? dt : t_list;
        sum += got == N ? back[N - 1] : 1.0;
    }
    free(line);
    free(back);
    for (int r = 0; r < RUNS; r++) {
        double t0 = bench_now_ns();
        for (int k = 0; k < N; k++)
            snprintf(txt[k], NUM_FORMAT_MAX, "%.17g", x[k]);
        double dt = bench_now_ns() - t0;
        t[2] = dt < t[2] ? dt : t[2];
        t0 = bench_now_ns();
        for (int k = 0; k < N; k++)
            sum += strtod(txt[k], NULL);
        dt = bench_now_ns() - t0;
        t[3] = dt < t[3] ? dt : t[3];
    }
    printf("  numbers: num_format %.1f ns (snprintf %%.17g %.1f), num_parse %.1f ns (strtod "
           "%.1f), num_parse_list %.1f ns   [%g]\n", t[0] / N, t[2] / N, t[1] / N, t[3] / N,
           t_list / N, sum * 0);
    if (csv)
        fprintf(csv, "numbers,format_parse_ns,%d,%.1f,%.1f,%.1f,%.1f,%.1f\n", N, t[0] / N,
                t[1] / N, t[2] / N, t[3] / N, t_list / N);
    free(x);
    free(txt);
    free(len);
}

int main(void)
{
    char dir[512];
    snprintf(dir, sizeof dir, "%s/mbd", build_dir());
    if (access(dir, X_OK) != 0) {   /* every rate would read 0 */
        fprintf(stderr, "bench_cli: %s is not built (set MBD_BUILD to the build folder)\n", dir);
        return 1;
    }
    snprintf(dir, sizeof dir, "%s/bench", build_dir());
    mkdir(dir, 0777);
    FILE *csv = bench_csv_open("cli.csv");
    if (csv)
        fprintf(csv, "model,command,rows,api_per_s,cli_1thread_per_s,cli_2threads_per_s,"
                     "ratio_1thread,ratio_2threads,cpu_s_2threads,cpu_ratio_2threads\n");
    printf("mbd on %d rows against the API's single-thread rate (rows or calls per second)\n",
           ROWS);
    printf("the last two columns: CPU seconds of the 2-thread run, and 2 x the API's CPU time\n"
           "over it (2/API if both CPUs were the tool's alone; 1/API and 2/API are wall time)\n");
    printf("  %-8s %-5s %12s %12s %12s %8s %8s %8s %8s\n", "model", "cmd", "API", "mbd 1 thr",
           "mbd 2 thr", "1/API", "2/API", "CPU 2thr", "2/API cpu");
    run_model("panda", "tests/models/panda.urdf", 0, csv);
    run_model("solo12", "tests/models/solo12.urdf", 1, csv);
    run_chain(100000, csv);
    run_numbers(csv);
    if (csv)
        bench_csv_close(csv, "cli.csv");
    return 0;
}
