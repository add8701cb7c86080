/*
 * testutil.c - helpers shared by the test programs (see testutil.h).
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

#include "testutil.h"
#include "models/models.h"

/* ---- random numbers --------------------------------------------------------------------- */

double tu_uniform(unsigned *state, double lo, double hi)
{
    unsigned long z;
    *state = (unsigned)((*state + 0x9E3779B9ul) & 0xFFFFFFFFul);
    z = *state;
    z = ((z ^ (z >> 16)) * 0x85EBCA6Bul) & 0xFFFFFFFFul;
    z = ((z ^ (z >> 13)) * 0xC2B2AE35ul) & 0xFFFFFFFFul;
    z ^= z >> 16;
    return lo + (hi - lo) * ((double)z / 4294967296.0);
}

void tu_uniform_vec(unsigned *state, double *v, int n, double lo, double hi)
{
    int i;
    for (i = 0; i < n; i++)
        v[i] = tu_uniform(state, lo, hi);
}

int tu_uniform_int(unsigned *state, int n)
{
    int k = (int)(tu_uniform(state, 0.0, 1.0) * n);
    return k < n ? k : n - 1;
}

double tu_xorshift_uniform(uint64_t *state, double lo, double hi)
{
    *state ^= *state >> 12;
    *state ^= *state << 25;
    *state ^= *state >> 27;
    uint64_t r = *state * 0x2545f4914f6cdd1dull;
    return lo + (hi - lo) * ((double)(r >> 11) / 9007199254740992.0);
}

/* ---- comparisons ------------------------------------------------------------------------ */

double tu_max_abs(const double *a, int n)
{
    double m = 0.0;
    int i;
    for (i = 0; i < n; i++)
        if (fabs(a[i]) > m || a[i] != a[i])
            m = a[i] != a[i] ? INFINITY : fabs(a[i]);
    return m;
}

double tu_rel_diff(const double *a, const double *b, int n, double scale_floor)
{
    double scale = scale_floor, d = 0.0, x;
    int i;
    x = tu_max_abs(a, n);
    if (x > scale)
        scale = x;
    x = tu_max_abs(b, n);
    if (x > scale)
        scale = x;
    for (i = 0; i < n; i++) {
        x = fabs(a[i] - b[i]);
        if (!(x <= d)) /* NaN counts as the worst */
            d = x;
    }
    if (scale <= 0.0)
        return d == 0.0 ? 0.0 : INFINITY;
    return d / scale;
}

#define TU_MAX_LABELS 128
static struct {
    char label[64];
    double worst;   /* largest diff / rtol */
    long count, failed;
} margins[TU_MAX_LABELS];
static int nmargins;
static long nfailures;

long tu_failure_count(void)
{
    return nfailures;
}

int tu_ok(int status, const char *expr)
{
    if (status >= 0)
        return 1;
    printf("%s returned %s: %s\n", expr, mbd_status_name(status), mbd_last_message());
    return 0;
}

/* records one comparison; returns how many failures its label had before this one */
static long record(const char *what, double ratio, int failed)
{
    char key[64];
    int i;
    /* group by the label up to the first '[' so per-case labels share a line */
    for (i = 0; i < 63 && what[i] != '\0' && what[i] != '['; i++)
        key[i] = what[i];
    key[i] = '\0';
    for (i = 0; i < nmargins; i++)
        if (strcmp(margins[i].label, key) == 0)
            break;
    if (i == nmargins) {
        if (nmargins == TU_MAX_LABELS)
            return 0;
        memcpy(margins[i].label, key, sizeof key);
        margins[i].worst = 0.0;
        margins[i].count = 0;
        margins[i].failed = 0;
        nmargins++;
    }
    margins[i].count++;
    if (!(ratio <= margins[i].worst))
        margins[i].worst = ratio;
    if (failed)
        return margins[i].failed++;
    return 0;
}

int tu_close(const char *what, const double *a, const double *b, int n, double rtol,
             double scale_floor)
{
    double r = tu_rel_diff(a, b, n, scale_floor);
    int i, worst = 0;
    long before = record(what, r / rtol, !(r <= rtol));
    if (r <= rtol)
        return 1;
    nfailures++;
    if (before >= 8) /* the first few failures of a label are enough to read */
        return 0;
    for (i = 1; i < n; i++)
        if (!(fabs(a[i] - b[i]) <= fabs(a[worst] - b[worst])))
            worst = i;
    printf("%s: relative difference %.3e > %.1e (entry %d of %d: %.15g vs %.15g)\n", what, r,
           rtol, worst, n, n > 0 ? a[worst] : 0.0, n > 0 ? b[worst] : 0.0);
    for (i = 0; i < n && i < 12; i++)
        printf("  [%2d] %22.15g %22.15g\n", i, a[i], b[i]);
    return 0;
}

void tu_print_margins(void)
{
    int i;
    printf("tolerance use (worst diff / tolerance over all comparisons):\n");
    for (i = 0; i < nmargins; i++)
        printf("  %-40s %9.2e  (%ld comparisons, %ld failed)\n", margins[i].label,
               margins[i].worst, margins[i].count, margins[i].failed);
}

/* ---- finite differences ----------------------------------------------------------------- */

void tu_fd_derivative(tu_curve_fn f, void *ctx, int n, double h, int order, double *d)
{
    /* central stencils: weights of f(k h), k = 1..3 (antisymmetric), over h */
    static const double w2[3] = {1.0 / 2.0, 0.0, 0.0};
    static const double w4[3] = {2.0 / 3.0, -1.0 / 12.0, 0.0};
    static const double w6[3] = {3.0 / 4.0, -3.0 / 20.0, 1.0 / 60.0};
    const double *w = order == 2 ? w2 : order == 4 ? w4 : w6;
    int kmax = order == 2 ? 1 : order == 4 ? 2 : 3, k, i;
    double *fp = tu_alloc(n), *fm = tu_alloc(n);

    for (i = 0; i < n; i++)
        d[i] = 0.0;
    for (k = 1; k <= kmax; k++) {
        f(ctx, k * h, fp);
        f(ctx, -k * h, fm);
        for (i = 0; i < n; i++)
            d[i] += w[k - 1] * (fp[i] - fm[i]);
    }
    for (i = 0; i < n; i++)
        d[i] /= h;
    free(fp);
    free(fm);
}

void tu_trajectory(int n, const double *q, const double *qd, const double *qdd, double t,
                   double *qt, double *qdt)
{
    int i;
    for (i = 0; i < n; i++) {
        double v = qd ? qd[i] : 0.0, a = qdd ? qdd[i] : 0.0;
        if (qt)
            qt[i] = q[i] + v * t + 0.5 * a * t * t;
        if (qdt)
            qdt[i] = v + a * t;
    }
}

/* ---- small linear algebra --------------------------------------------------------------- */

double *tu_alloc(int n)
{
    double *p = calloc((size_t)(n > 0 ? n : 1), sizeof *p);
    assert_non_null(p);
    return p;
}

void tu_cross(double out[3], const double a[3], const double b[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

void tu_mat3_vec(double out[3], const double R[9], const double v[3])
{
    double r[3];
    int i;
    for (i = 0; i < 3; i++)
        r[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
    memcpy(out, r, sizeof r);
}

void tu_mat3t_vec(double out[3], const double R[9], const double v[3])
{
    double r[3];
    int i;
    for (i = 0; i < 3; i++)
        r[i] = R[i] * v[0] + R[3 + i] * v[1] + R[6 + i] * v[2];
    memcpy(out, r, sizeof r);
}

void tu_mat3_mul(double out[9], const double A[9], const double B[9])
{
    double r[9];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            r[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
    memcpy(out, r, sizeof r);
}

void tu_matvec(double *out, const double *A, const double *x, int rows, int cols)
{
    int i, j;
    for (i = 0; i < rows; i++) {
        double s = 0.0;
        for (j = 0; j < cols; j++)
            s += A[(size_t)i * cols + j] * x[j];
        out[i] = s;
    }
}

int tu_cholesky_ok(const double *A, int n)
{
    double *L = tu_alloc(n * n);
    int i, j, k, ok = 1;
    for (i = 0; i < n && ok; i++) {
        for (j = 0; j <= i; j++) {
            double s = A[(size_t)i * n + j];
            for (k = 0; k < j; k++)
                s -= L[(size_t)i * n + k] * L[(size_t)j * n + k];
            if (i == j) {
                if (!(s > 0.0)) {
                    ok = 0;
                    break;
                }
                L[(size_t)i * n + i] = sqrt(s);
            } else {
                L[(size_t)i * n + j] = s / L[(size_t)j * n + j];
            }
        }
    }
    free(L);
    return ok;
}

void tu_rot_x(double R[9], double a)
{
    double c = cos(a), s = sin(a);
    double r[9] = {1, 0, 0, 0, c, -s, 0, s, c};
    memcpy(R, r, sizeof r);
}

void tu_rot_y(double R[9], double a)
{
    double c = cos(a), s = sin(a);
    double r[9] = {c, 0, s, 0, 1, 0, -s, 0, c};
    memcpy(R, r, sizeof r);
}

void tu_rot_z(double R[9], double a)
{
    double c = cos(a), s = sin(a);
    double r[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
    memcpy(R, r, sizeof r);
}

void tu_tait_bryan(double R[9], double theta, double psi, double phi)
{
    double A[9], B[9];
    tu_rot_x(A, theta);
    tu_rot_y(B, psi);
    tu_mat3_mul(A, A, B);
    tu_rot_z(B, phi);
    tu_mat3_mul(R, A, B);
}

void tu_rate_matrix(double E[9], double theta, double psi)
{
    /* eq 30: columns are e1, Rx(theta) e2, Rx(theta) Ry(psi) e3 in parent axes */
    double ct = cos(theta), st = sin(theta), cp = cos(psi), sp = sin(psi);
    double e[9] = {1, 0, sp, 0, ct, -st * cp, 0, st, ct * cp};
    memcpy(E, e, sizeof e);
}

void tu_rate_matrix_dot(double Ed[9], double theta, double psi, double theta_dot,
                        double psi_dot)
{
    double ct = cos(theta), st = sin(theta), cp = cos(psi), sp = sin(psi);
    double e[9] = {0, 0, cp * psi_dot,
                   0, -st * theta_dot, -ct * cp * theta_dot + st * sp * psi_dot,
                   0, ct * theta_dot, -st * cp * theta_dot - ct * sp * psi_dot};
    memcpy(Ed, e, sizeof e);
}

/* ---- standard random-tree cases ---------------------------------------------------------- */

#define J(t) (1 << MBD_JOINT_##t)
static const int case_masks[] = {
    J(REVOLUTE), J(PRISMATIC), J(HELICAL), J(SPHERICAL), J(FLOATING), J(FIXED),
    J(FIXED) | J(REVOLUTE), J(REVOLUTE) | J(PRISMATIC) | J(HELICAL),
    J(SPHERICAL) | J(REVOLUTE) | J(PRISMATIC), J(FLOATING) | J(HELICAL) | J(FIXED),
    J(FIXED) | J(REVOLUTE) | J(PRISMATIC) | J(HELICAL) | J(SPHERICAL) | J(FLOATING)};
static const char *const case_mask_names[] = {
    "rev", "pri", "hel", "sph", "flo", "fix", "fix+rev", "rev+pri+hel", "sph+rev+pri",
    "flo+hel+fix", "all"};
#undef J
static const int case_sizes[] = {1, 2, 3, 5, 8, 13, 24, 40};
#define NMASKS ((int)(sizeof case_masks / sizeof case_masks[0]))
#define NSIZES ((int)(sizeof case_sizes / sizeof case_sizes[0]))

int tu_case_count(void)
{
    return NMASKS * NSIZES * 2;
}

void tu_case_get(int k, tu_case *c)
{
    int mi = k / (NSIZES * 2), si = (k / 2) % NSIZES;
    c->n = case_sizes[si];
    c->mask = case_masks[mi];
    c->floating = k % 2;
    c->seed = 1234u + 7919u * (unsigned)k;
    snprintf(c->label, sizeof c->label, "[case %d: %s, %d bodies, %s base, seed %u]", k,
             case_mask_names[mi], c->n, c->floating ? "floating" : "fixed", c->seed);
}

void tu_case_build(int k, tu_case *c, mbd_model **model, mbd_data **data)
{
    int rc;
    tu_case_get(k, c);
    rc = models_random_tree(c->n, c->seed, c->mask, c->floating, model);
    if (rc < 0)
        printf("%s: models_random_tree: %s (%s)\n", c->label, mbd_status_name(rc),
               mbd_last_message());
    assert_int_equal(rc, 0);
    *data = mbd_data_create(*model);
    assert_non_null(*data);
}

void tu_assert_rel_close(const double *got, const double *want, int n, double tol,
                         double scale_floor, const char *what)
{
    double scale = fmax(tu_max_abs(want, n), scale_floor);
    for (int i = 0; i < n; i++) {
        double d = fabs(got[i] - want[i]);
        if (!(d <= tol * scale)) {
            print_error("%s: entry %d got % .17e want % .17e (rel %.2e)\n", what, i, got[i],
                        want[i], d / scale);
            fail();
        }
    }
}

int tu_check_cases(tu_check_fn check, unsigned salt)
{
    int fails = 0;
    for (int k = 0; k < tu_case_count(); k++) {
        tu_case c;
        mbd_model *m;
        mbd_data *d;
        tu_case_build(k, &c, &m, &d);
        unsigned seed = c.seed ^ salt;
        fails += check(m, d, &seed, c.label);
        mbd_data_free(d);
        mbd_model_free(m);
    }
    return fails;
}

int tu_check_model(mbd_model *m, tu_check_fn check, unsigned seed, const char *label)
{
    assert_non_null(m);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    int fails = check(m, d, &seed, label);
    mbd_data_free(d);
    mbd_model_free(m);
    return fails;
}

int tu_check_shared_models(tu_check_fn check, const int *sizes, int nsizes, unsigned seed0,
                           unsigned step)
{
    int fails = 0;
    char label[64];
    for (int t = -1; t <= (int)MBD_JOINT_FLOATING; t++) {
        for (int k = 0; k < (t < 0 ? 1 : nsizes); k++) {
            mbd_model *m = NULL;
            if (t < 0) {
                TU_OK(models_arm7(&m));
                snprintf(label, sizeof label, "[arm7]");
            } else {
                TU_OK(models_chain(sizes[k], (mbd_joint_type)t, &m));
                snprintf(label, sizeof label, "[chain type %d, %d bodies]", t, sizes[k]);
            }
            fails += tu_check_model(m, check, seed0 + step * (unsigned)(t + 2) + (unsigned)k,
                                    label);
        }
    }
    return fails;
}

void tu_state_new(tu_state *s, const mbd_model *m, unsigned *seed)
{
    assert_int_equal(mbd_model_nq(m), mbd_model_nv(m));
    s->nv = mbd_model_nv(m);
    s->q = tu_alloc(s->nv);
    s->qd = tu_alloc(s->nv);
    s->qdd = tu_alloc(s->nv);
    s->tau = tu_alloc(s->nv);
    models_random_state(m, seed, s->q, s->qd, s->qdd);
}

void tu_state_free(tu_state *s)
{
    free(s->q), free(s->qd), free(s->qdd), free(s->tau);
}

char *tu_read_file(const char *path, size_t *length)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        printf("cannot open %s\n", path);
    assert_non_null(f);
    assert_int_equal(fseek(f, 0, SEEK_END), 0);
    long n = ftell(f);
    assert_true(n >= 0);
    rewind(f);
    char *text = malloc((size_t)n + 1);
    assert_non_null(text);
    assert_int_equal(fread(text, 1, (size_t)n, f), (size_t)n);
    text[n] = '\0';
    fclose(f);
    if (length != NULL)
        *length = (size_t)n;
    return text;
}
