/*
 * cli_harness.c - running the mbd tool and reading its CSV output (cli_harness.h).
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli_harness.h"
#include "testutil.h"

char tu_cli_tool[4096];

FILE *tu_cli_temp_file(char *path)
{
    strcpy(path, "/tmp/test_cli_XXXXXX");
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    assert_non_null(f);
    return f;
}

int tu_cli_run(char **out, char **err, const char *fmt, ...)
{
    char args[8192], cmd[16384], pout[64], perr[64];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(args, sizeof args, fmt, ap);
    va_end(ap);
    fclose(tu_cli_temp_file(pout));
    fclose(tu_cli_temp_file(perr));
    snprintf(cmd, sizeof cmd, "'%s' %s >%s 2>%s", tu_cli_tool, args, pout, perr);
    int st = system(cmd);
    assert_true(st != -1);
    char *o = tu_read_file(pout, NULL), *e = tu_read_file(perr, NULL);
    unlink(pout);
    unlink(perr);
    if (out)
        *out = o;
    else
        free(o);
    if (err)
        *err = e;
    else
        free(e);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

void tu_table_free(tu_table *t)
{
    for (int j = 0; j < t->ncol; j++)
        free(t->name[j]);
    for (int i = 0; i < t->nrow; i++)
        free(t->first[i]);
    free(t->name);
    free(t->first);
    free(t->v);
    memset(t, 0, sizeof *t);
}

void tu_table_parse(const char *text, tu_table *t, int first_may_be_text)
{
    memset(t, 0, sizeof *t);
    char *s = strdup(text), *save = NULL;
    assert_non_null(s);
    int row = -1, cap = 0;
    for (char *line = strtok_r(s, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        int n = 1;
        for (const char *c = line; *c; c++)
            n += *c == ',';
        if (row < 0) {
            t->ncol = n;
            t->name = calloc((size_t)n, sizeof *t->name);
            assert_non_null(t->name);
        } else {
            assert_int_equal(n, t->ncol);
            if (row == cap) {
                cap = cap ? 2 * cap : 16;
                t->v = realloc(t->v, (size_t)cap * (size_t)t->ncol * sizeof *t->v);
                t->first = realloc(t->first, (size_t)cap * sizeof *t->first);
                assert_non_null(t->v);
                assert_non_null(t->first);
            }
        }
        char *f = line;
        for (int j = 0; j < n; j++) {
            char *comma = strchr(f, ',');
            if (comma)
                *comma = '\0';
            if (row < 0) {
                t->name[j] = strdup(f);
            } else {
                char *end;
                double x = strtod(f, &end);
                int number = end != f && *end == '\0';
                if (j == 0)
                    t->first[row] = strdup(f);
                if (!(j == 0 && first_may_be_text))
                    assert_true(number);
                t->v[row * t->ncol + j] = number ? x : 0.0;
            }
            f = comma ? comma + 1 : f;
        }
        row++;
    }
    assert_true(row >= 0);
    t->nrow = row;
    free(s);
}

int tu_cli_q_of_dof(const mbd_model *m, int dof)
{
    for (int b = 0; b < mbd_model_body_count(m); b++) {
        int a = mbd_body_dof_address(m, b), n = mbd_body_dof_count(m, b);
        if (dof >= a && dof < a + n)
            return mbd_body_q_address(m, b) + dof - a;
    }
    fail();
    return -1;
}

void tu_states_random(tu_states *s, const mbd_model *m, int nrow, unsigned seed)
{
    s->nrow = nrow;
    s->nv = mbd_model_nv(m);
    assert_int_equal(mbd_model_nq(m), s->nv);
    s->q = tu_alloc(nrow * s->nv);
    s->qd = tu_alloc(nrow * s->nv);
    s->qdd = tu_alloc(nrow * s->nv);
    tu_uniform_vec(&seed, s->q, nrow * s->nv, -1.2, 1.2);
    tu_uniform_vec(&seed, s->qd, nrow * s->nv, -2.0, 2.0);
    tu_uniform_vec(&seed, s->qdd, nrow * s->nv, -5.0, 5.0);
}

void tu_states_free(tu_states *s)
{
    free(s->q);
    free(s->qd);
    free(s->qdd);
}
