/*
 * test_alloc_failure.c - allocation-failure injection through mbd_set_allocator.
 *
 * A counting allocator (installed once, for the whole program, before any object exists)
 * numbers every allocation and reallocation the library makes and can fail the k-th one,
 * either that one alone ("once") or it and every later one ("from"). For every k up to the
 * number of allocations an operation makes without failures:
 *   - the call that met the failure returns MBD_ERR_NOMEM (or NULL) with a message,
 *   - nothing leaks: the number of live blocks is back to where it was once the caller has
 *     freed what it got, and no block is freed twice or freed unallocated,
 *   - nothing crashes (the sanitizer and valgrind builds check the memory accesses).
 * Operations: model building (by hand and a random tree), URDF loading (every model in
 * tests/models, from a file and from memory, several option sets), workspace creation,
 * constraint sets (dense and sparse solver, prepared) and simulators (every integrator).
 * CHOLMOD's own allocations (sparse solver) do not go through the hook and are not counted.
 * Finally the algorithms are checked never to allocate, and to succeed with an allocator
 * that refuses everything.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <glob.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd.h"
#include "models/models.h"
#include "testutil.h"
#include "mbd_constraints.h"
#include "mbd_sim.h"

/* ---- the counting, failing allocator ------------------------------------------------------- */

#define MAGIC_LIVE 0x6d62646cu   /* "mbdl" */
#define MAGIC_DEAD 0x6d626464u   /* "mbdd" */

/* header before every block: keeps the user block aligned like malloc's */
typedef union header {
    max_align_t align;
    struct {
        size_t size;
        unsigned magic;
    } h;
} header;

enum fail_mode { FAIL_ONCE, FAIL_FROM };

static struct {
    long calls;        /* alloc and realloc calls since the last reset */
    long fail_at;      /* 0: never fail; k: the k-th call fails (and later ones in FAIL_FROM) */
    enum fail_mode mode;
    long injected;     /* failures handed out */
    long live;         /* blocks alive */
    long bad_free;     /* frees of pointers this allocator did not hand out, or twice */
} g;

static int should_fail(void)
{
    g.calls++;
    if (g.fail_at > 0 && (g.calls == g.fail_at || (g.mode == FAIL_FROM && g.calls > g.fail_at))) {
        g.injected++;
        return 1;
    }
    return 0;
}

static void *t_alloc(size_t size, void *ctx)
{
    (void)ctx;
    if (should_fail())
        return NULL;
    header *p = malloc(sizeof(header) + size);
    if (!p)
        return NULL;
    p->h.size = size;
    p->h.magic = MAGIC_LIVE;
    g.live++;
    return p + 1;
}

static header *check_block(void *ptr)
{
    header *p = (header *)ptr - 1;
    if (p->h.magic != MAGIC_LIVE) {
        g.bad_free++;
        return NULL;
    }
    return p;
}

static void *t_realloc(void *ptr, size_t size, void *ctx)
{
    if (!ptr)
        return t_alloc(size, ctx);
    header *old = check_block(ptr);
    if (!old)
        return NULL;
    if (should_fail())
        return NULL;   /* the old block stays valid, as with realloc */
    header *p = malloc(sizeof(header) + size);
    if (!p)
        return NULL;
    memcpy(p + 1, old + 1, old->h.size < size ? old->h.size : size);
    p->h.size = size;
    p->h.magic = MAGIC_LIVE;
    old->h.magic = MAGIC_DEAD;
    free(old);
    return p + 1;
}

static void t_free(void *ptr, void *ctx)
{
    (void)ctx;
    if (!ptr)
        return;
    header *p = check_block(ptr);
    if (!p)
        return;
    p->h.magic = MAGIC_DEAD;
    g.live--;
    free(p);
}

static const mbd_allocator counting = { t_alloc, t_realloc, t_free, NULL };

static void reset(long fail_at, enum fail_mode mode)
{
    g.calls = 0;
    g.fail_at = fail_at;
    g.mode = mode;
    g.injected = 0;
}

/* ---- the driver ---------------------------------------------------------------------------- */

/* One operation: makes library calls, returns the first negative status (or MBD_OK) and
 * frees everything it got, so that live blocks are back to their count before the call.
 * It asserts the per-call contract itself (outputs NULL on failure, messages). */
typedef int (*operation)(void *ctx);

static long total_runs;

/* the message of a failure for lack of memory says so */
static void assert_nomem_message(const char *what)
{
    const char *msg = mbd_last_message();
    if (!strstr(msg, "memory"))
        print_error("%s: message '%s' does not mention memory\n", what, msg);
    assert_non_null(strstr(msg, "memory"));
}

/* Runs op once without failures (it must succeed) to count its allocations n, then with the
 * k-th allocation failing for k = 1..n in both modes. Returns n. */
static long run_failing(const char *label, operation op, void *ctx)
{
    long live0 = g.live;
    reset(0, FAIL_ONCE);
    int rc = op(ctx);
    if (rc < 0)
        print_error("%s: fails without injected failures: %s (%s)\n", label,
                    mbd_status_name(rc), mbd_last_message());
    assert_true(rc >= 0);
    assert_int_equal(g.live, live0);
    long n = g.calls;
    assert_true(n > 0);
    for (int mode = FAIL_ONCE; mode <= FAIL_FROM; mode++)
        for (long k = 1; k <= n; k++) {
            reset(k, (enum fail_mode)mode);
            rc = op(ctx);
            total_runs++;
            if (g.injected == 0 || rc != MBD_ERR_NOMEM || g.live != live0 || g.bad_free != 0)
                print_error("%s: allocation %ld of %ld failing (%s): status %s, %ld failures "
                            "injected, %ld blocks leaked, %ld bad frees; message '%s'\n",
                            label, k, n, mode == FAIL_ONCE ? "once" : "from then on",
                            mbd_status_name(rc), g.injected, g.live - live0, g.bad_free,
                            mbd_last_message());
            /* the operation's allocations are deterministic: k <= n is always reached */
            assert_true(g.injected > 0);
            assert_int_equal(rc, MBD_ERR_NOMEM);
            assert_int_equal(g.live, live0);
            assert_int_equal(g.bad_free, 0);
        }
    reset(0, FAIL_ONCE);
    return n;
}

/* A random valid configuration (unit quaternions included): the neutral one moved along a
 * random velocity for one second; qd gets that velocity. */
static void random_configuration(const mbd_model *m, unsigned *seed, double *q, double *qd)
{
    int nv = mbd_model_nv(m);
    for (int j = 0; j < nv; j++)
        qd[j] = tu_uniform(seed, -1.0, 1.0);
    assert_int_equal(mbd_neutral_configuration(m, q), MBD_OK);
    assert_int_equal(mbd_integrate_configuration(m, q, qd, 1.0, q), MBD_OK);
}

/* ---- operations: model building -------------------------------------------------------------- */

/* A hand-built model touching every growth path of the builder: more than the initial
 * capacity of bodies (16), every joint type, long names, a massless body and a point mass
 * (warnings, which are stored in a growing buffer), finalise (DOF and coordinate names). */
#define HAND_BODIES 40

static void hand_body(int i, mbd_body_def *d, char *name, size_t name_size)
{
    static const mbd_joint_type types[] = {
        MBD_JOINT_FREE, MBD_JOINT_REVOLUTE, MBD_JOINT_PRISMATIC, MBD_JOINT_HELICAL,
        MBD_JOINT_SPHERICAL, MBD_JOINT_FLOATING, MBD_JOINT_FIXED,
    };
    *d = mbd_body_default();
    snprintf(name, name_size, "link_%d_with_a_rather_long_name_to_grow_the_buffers", i);
    d->name = name;
    d->joint_name = i % 3 == 0 ? NULL : name;
    d->parent = i == 0 ? MBD_WORLD : (i * 7) % i;
    d->joint = i == 0 ? MBD_JOINT_FREE : types[i % 7];
    d->axis[0] = 0.3, d->axis[1] = -0.4, d->axis[2] = 0.5 + 0.01 * i;
    d->pitch = 0.02;
    d->pos[0] = 0.1 * (i % 5), d->pos[1] = 0.05, d->pos[2] = -0.02 * (i % 3);
    d->tait_bryan[0] = 0.1 * i, d->tait_bryan[1] = 0.3, d->tait_bryan[2] = -0.2;
    if (i % 11 == 5) {
        d->mass = 0.0;   /* massless: a warning */
    } else if (i % 11 == 7) {
        d->mass = 0.5;   /* point mass: a warning */
    } else {
        d->mass = 1.0 + 0.1 * i;
        d->com[0] = 0.01 * i;
        d->inertia[0] = 0.02, d->inertia[4] = 0.03, d->inertia[8] = 0.04;
        d->inertia[1] = d->inertia[3] = 0.001;
    }
}

static int hand_model(mbd_model **out)
{
    *out = NULL;
    mbd_model *m = mbd_model_create();
    if (!m) {
        assert_nomem_message("mbd_model_create");
        return MBD_ERR_NOMEM;
    }
    double grav[3] = { 0.1, -0.2, -9.7 };
    int rc = mbd_model_set_gravity(m, grav);
    assert_int_equal(rc, MBD_OK);
    for (int i = 0; i < HAND_BODIES && rc >= 0; i++) {
        mbd_body_def d;
        char name[96];
        hand_body(i, &d, name, sizeof name);
        int id = -5;
        int before = mbd_model_body_count(m), wbefore = mbd_model_warning_count(m);
        rc = mbd_model_add_body(m, &d, &id);
        if (rc < 0) {
            assert_int_equal(rc, MBD_ERR_NOMEM);
            assert_nomem_message("mbd_model_add_body");
            /* a failed call changes nothing the caller can see */
            assert_int_equal(id, -5);
            assert_int_equal(mbd_model_body_count(m), before);
            assert_int_equal(mbd_model_warning_count(m), wbefore);
        } else {
            assert_int_equal(id, i);
        }
    }
    if (rc >= 0) {
        rc = mbd_model_finalize(m);
        if (rc < 0) {
            assert_int_equal(rc, MBD_ERR_NOMEM);
            assert_nomem_message("mbd_model_finalize");
            assert_int_equal(mbd_model_nv(m), 0);   /* still not finalised */
        }
    }
    if (rc < 0) {
        mbd_model_free(m);
        return rc;
    }
    *out = m;
    return MBD_OK;
}

static int op_hand_model(void *ctx)
{
    (void)ctx;
    mbd_model *m;
    int rc = hand_model(&m);
    if (rc >= 0)
        assert_int_equal(mbd_model_body_count(m), HAND_BODIES);
    mbd_model_free(m);
    return rc;
}

static int op_random_tree(void *ctx)
{
    const int *mask = ctx;
    mbd_model *m = NULL;
    int rc = models_random_tree(30, 1234u, *mask, 1, &m);
    if (rc < 0) {
        assert_null(m);
        assert_nomem_message("models_random_tree");
    }
    mbd_model_free(m);
    return rc;
}

static void test_model_building(void **state)
{
    (void)state;
    long n = run_failing("hand-built model", op_hand_model, NULL);
    int all = (1 << MBD_JOINT_FIXED) | (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) |
              (1 << MBD_JOINT_HELICAL) | (1 << MBD_JOINT_SPHERICAL) | (1 << MBD_JOINT_FLOATING);
    long r = run_failing("random tree", op_random_tree, &all);
    printf("  model building: %ld and %ld allocations, each failed in turn\n", n, r);
}

/* A failed add_body retried once memory is back gives the same model as one built without
 * failures: the failure left no trace (compared through the mass matrix and ID). */
static void test_failed_calls_leave_the_model_usable(void **state)
{
    (void)state;
    mbd_model *ref;
    reset(0, FAIL_ONCE);
    assert_int_equal(hand_model(&ref), MBD_OK);
    long n = g.calls;
    int nv = mbd_model_nv(ref), nq = mbd_model_nq(ref);
    double *q = calloc((size_t)nq, sizeof *q), *qd = calloc((size_t)nv, sizeof *qd);
    double *tau0 = calloc((size_t)nv, sizeof *tau0), *tau1 = calloc((size_t)nv, sizeof *tau1);
    double *M0 = calloc((size_t)nv * (size_t)nv, sizeof *M0);
    double *M1 = calloc((size_t)nv * (size_t)nv, sizeof *M1);
    assert_true(q && qd && tau0 && tau1 && M0 && M1);
    unsigned seed = 77u;
    random_configuration(ref, &seed, q, qd);
    mbd_data *d0 = mbd_data_create(ref);
    assert_non_null(d0);
    assert_true(mbd_inverse_dynamics(ref, d0, q, qd, NULL, NULL, 0, tau0) >= 0);
    assert_true(mbd_mass_matrix(ref, d0, q, M0) >= 0);

    for (long k = 1; k <= n; k++) {
        long live0 = g.live;
        mbd_model *m = mbd_model_create();
        assert_non_null(m);
        double grav[3] = { 0.1, -0.2, -9.7 };
        assert_int_equal(mbd_model_set_gravity(m, grav), MBD_OK);
        reset(k, FAIL_ONCE);
        int failures = 0;
        for (int i = 0; i < HAND_BODIES; i++) {
            mbd_body_def d;
            char name[96];
            hand_body(i, &d, name, sizeof name);
            int rc = mbd_model_add_body(m, &d, NULL);
            if (rc == MBD_ERR_NOMEM) {
                failures++;
                rc = mbd_model_add_body(m, &d, NULL);   /* the next allocation succeeds */
            }
            assert_true(rc >= 0);
        }
        int rc = mbd_model_finalize(m);
        if (rc == MBD_ERR_NOMEM) {
            failures++;
            rc = mbd_model_finalize(m);
        }
        assert_true(rc >= 0);
        assert_int_equal(failures, (int)g.injected);
        reset(0, FAIL_ONCE);
        assert_int_equal(mbd_model_warning_count(m), mbd_model_warning_count(ref));
        assert_string_equal(mbd_model_warnings(m), mbd_model_warnings(ref));
        for (int j = 0; j < nv; j++)
            assert_string_equal(mbd_model_dof_name(m, j), mbd_model_dof_name(ref, j));
        mbd_data *d1 = mbd_data_create(m);
        assert_non_null(d1);
        /* same inputs, same code path: bit-identical results */
        assert_true(mbd_inverse_dynamics(m, d1, q, qd, NULL, NULL, 0, tau1) >= 0);
        assert_true(mbd_mass_matrix(m, d1, q, M1) >= 0);
        assert_memory_equal(tau0, tau1, (size_t)nv * sizeof *tau0);
        assert_memory_equal(M0, M1, (size_t)nv * (size_t)nv * sizeof *M0);
        mbd_data_free(d1);
        mbd_model_free(m);
        assert_int_equal(g.live, live0);
    }
    mbd_data_free(d0);
    mbd_model_free(ref);
    free(q), free(qd), free(tau0), free(tau1), free(M0), free(M1);
}

/* ---- operations: URDF ------------------------------------------------------------------------ */

typedef struct urdf_case {
    const char *path;
    const char *xml;      /* non-NULL: load from memory */
    size_t length;
    mbd_urdf_options opt;
} urdf_case;

static int op_urdf(void *ctx)
{
    const urdf_case *c = ctx;
    mbd_model *m = (mbd_model *)&m;   /* not NULL: the loader must set it */
    int rc = c->xml ? mbd_urdf_load_string(c->xml, c->length, &c->opt, &m)
                    : mbd_urdf_load_file(c->path, &c->opt, &m);
    if (rc < 0) {
        assert_null(m);
        if (rc == MBD_ERR_NOMEM)
            assert_nomem_message(c->path);
    } else {
        assert_non_null(m);
        assert_true(mbd_model_nv(m) > 0);
    }
    mbd_model_free(m);
    return rc;
}

static char *read_file(const char *path, size_t *length)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    assert_int_equal(fseek(f, 0, SEEK_END), 0);
    long n = ftell(f);
    assert_true(n > 0);
    rewind(f);
    char *s = malloc((size_t)n);
    assert_non_null(s);
    assert_int_equal(fread(s, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    *length = (size_t)n;
    return s;
}

static void test_urdf_loading(void **state)
{
    (void)state;
    glob_t gl;
    assert_int_equal(glob("tests/models/*.urdf", 0, NULL, &gl), 0);
    assert_true(gl.gl_pathc >= 5);
    for (size_t i = 0; i < gl.gl_pathc; i++) {
        urdf_case c = { gl.gl_pathv[i], NULL, 0, mbd_urdf_default_options() };
        long n = run_failing(c.path, op_urdf, &c);
        printf("  %-40s %5ld allocations, each failed in turn\n", c.path, n);
    }
    /* the other option sets and the in-memory loader, on two small models */
    static const char *const small[] = { "tests/models/double_pendulum.urdf",
                                         "tests/models/ur5_robot.urdf" };
    for (size_t i = 0; i < sizeof small / sizeof small[0]; i++) {
        size_t len;
        char *xml = read_file(small[i], &len);
        for (int variant = 0; variant < 4; variant++) {
            urdf_case c = { small[i], xml, len, mbd_urdf_default_options() };
            c.opt.floating_base = variant & 1;
            c.opt.merge_fixed = (variant & 2) == 0;
            run_failing(small[i], op_urdf, &c);
        }
        free(xml);
    }
    globfree(&gl);
}

/* ---- operations: workspaces ------------------------------------------------------------------ */

static int op_data_create(void *ctx)
{
    const mbd_model *m = ctx;
    mbd_data *d = mbd_data_create(m);
    if (!d) {
        assert_nomem_message("mbd_data_create");
        return MBD_ERR_NOMEM;
    }
    mbd_data_free(d);
    return MBD_OK;
}

static void test_workspace_creation(void **state)
{
    (void)state;
    mbd_model *m;
    reset(0, FAIL_ONCE);
    assert_int_equal(hand_model(&m), MBD_OK);
    long n = run_failing("mbd_data_create", op_data_create, m);
    printf("  workspace: %ld allocations, each failed in turn\n", n);
    mbd_model_free(m);
    assert_int_equal(g.live, 0);
}

/* ---- operations: constraint sets and simulators -------------------------------------------- */

typedef struct cs_case {
    const mbd_model *model;
    mbd_data *data;
    mbd_solver solver;
    const double *q, *qd;
} cs_case;

static void cs_time(double t, void *ctx, double u[3])
{
    (void)ctx;
    u[0] = 0.1 * t * t, u[1] = 0.2 * t, u[2] = 0.2;
}

/* a set with every kind of row, prepared, then solved (which must not allocate) */
static int op_constraints(void *ctx)
{
    const cs_case *c = ctx;
    mbd_constraints *cs = mbd_constraints_create(c->model);
    if (!cs) {
        assert_nomem_message("mbd_constraints_create");
        return MBD_ERR_NOMEM;
    }
    int nv = mbd_model_nv(c->model), rc;
    double w[64] = { 0 };
    w[1] = 1.0, w[2] = -0.5;
    mbd_loop_def loop = mbd_loop_default();
    loop.body_a = 4, loop.body_b = 9;
    loop.rows = MBD_LOOP_POINT | MBD_LOOP_RZ;
    int before = 0;
    if ((rc = mbd_constraints_set_solver(cs, c->solver)) < 0 ||
        (before = mbd_constraints_row_count(cs), rc = mbd_constraints_add_prescribed(cs, 0, cs_time, NULL, NULL)) < 0 ||
        (before = mbd_constraints_row_count(cs), rc = mbd_constraints_add_prescribed(cs, 3, NULL, NULL, NULL)) < 0 ||
        (before = mbd_constraints_row_count(cs), rc = mbd_constraints_add_loop(cs, &loop, NULL)) < 0 ||
        (before = mbd_constraints_row_count(cs), rc = mbd_constraints_add_row(cs, w, 0.0, 0.1, NULL)) < 0 ||
        (before = -1, rc = mbd_constraints_prepare(cs)) < 0) {
        assert_int_equal(rc, MBD_ERR_NOMEM);
        assert_nomem_message("mbd_constraints_*");
        if (before >= 0)   /* a failed add adds no rows */
            assert_int_equal(mbd_constraints_row_count(cs), before);
        mbd_constraints_free(cs);
        return rc;
    }
    /* prepared: solving allocates nothing */
    double qdd[64], lambda[16];
    long calls = g.calls;
    rc = mbd_constraints_solve(cs, c->data, 0.3, c->q, c->qd, NULL, NULL, 0, qdd, lambda);
    assert_true(rc >= 0 || rc == MBD_ERR_SINGULAR);
    assert_int_equal(g.calls, calls);
    assert_true(nv <= 64);
    mbd_constraints_free(cs);
    return MBD_OK;
}

static void test_constraint_sets(void **state)
{
    (void)state;
    int mask = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) | (1 << MBD_JOINT_SPHERICAL);
    mbd_model *m;
    reset(0, FAIL_ONCE);
    assert_int_equal(models_random_tree(14, 4321u, mask, 0, &m), MBD_OK);
    int nv = mbd_model_nv(m), nq = mbd_model_nq(m);
    double *q = calloc((size_t)nq, sizeof *q), *qd = calloc((size_t)nv, sizeof *qd);
    assert_true(q && qd);
    unsigned seed = 8u;
    random_configuration(m, &seed, q, qd);
    mbd_data *d = mbd_data_create(m);
    assert_non_null(d);
    mbd_solver solvers[2] = { MBD_SOLVER_DENSE, MBD_SOLVER_SPARSE };
    for (int k = 0; k < 2; k++) {
        cs_case c = { m, d, solvers[k], q, qd };
        long n = run_failing(k ? "constraints (sparse)" : "constraints (dense)", op_constraints, &c);
        printf("  constraint set, %s solver: %ld allocations, each failed in turn\n",
               k ? "sparse" : "dense", n);
    }
    mbd_data_free(d);
    mbd_model_free(m);
    free(q), free(qd);
    assert_int_equal(g.live, 0);
}

typedef struct sim_case {
    const mbd_model *model;
    mbd_integrator integrator;
} sim_case;

static int op_sim(void *ctx)
{
    const sim_case *c = ctx;
    mbd_sim_options opt = mbd_sim_default_options();
    opt.integrator = c->integrator;
    opt.max_loads = 3;
    mbd_sim *sim = mbd_sim_create(c->model, &opt);
    if (!sim) {
        assert_nomem_message("mbd_sim_create");
        return MBD_ERR_NOMEM;
    }
    /* created: stepping allocates nothing */
    int nq = mbd_model_nq(c->model), nv = mbd_model_nv(c->model);
    double q[64], qd[64], t = 0.0;
    assert_true(nq <= 64 && nv <= 64);
    assert_int_equal(mbd_neutral_configuration(c->model, q), MBD_OK);
    memset(qd, 0, sizeof qd);
    qd[0] = 0.3;
    long calls = g.calls;
    for (int k = 0; k < 3; k++)
        assert_true(mbd_sim_step(sim, &t, q, qd, NULL) >= 0);
    assert_int_equal(g.calls, calls);
    mbd_sim_free(sim);
    return MBD_OK;
}

static void test_simulators(void **state)
{
    (void)state;
    mbd_model *m;
    reset(0, FAIL_ONCE);
    int mask = (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) | (1 << MBD_JOINT_HELICAL);
    assert_int_equal(models_random_tree(10, 77u, mask, 1, &m), MBD_OK);
    mbd_integrator in[3] = { MBD_INTEGRATOR_SEMI_IMPLICIT_EULER, MBD_INTEGRATOR_RK4,
                             MBD_INTEGRATOR_DOPRI5 };
    for (int k = 0; k < 3; k++) {
        sim_case c = { m, in[k] };
        long n = run_failing("mbd_sim_create", op_sim, &c);
        printf("  simulator, integrator %d: %ld allocations, each failed in turn\n", k, n);
    }
    mbd_model_free(m);
    assert_int_equal(g.live, 0);
}

/* ---- the algorithms never allocate -------------------------------------------------------- */

/* Every algorithm and query on a workspace, with the allocator refusing every request:
 * all succeed and not one allocation is asked for. */
static void call_everything(const mbd_model *m, mbd_data *d, const double *q, const double *qd,
                            const double *qdd, double *out, double *M)
{
    int nv = mbd_model_nv(m), nq = mbd_model_nq(m), nb = mbd_model_body_count(m);
    mbd_load loads[2] = {
        { nb - 1, MBD_AXES_BODY, { 0.1, 0.0, 0.2 }, MBD_AXES_WORLD, { 1, 2, 3 }, { 0.1, 0, 0 } },
        { 0, MBD_AXES_WORLD, { 0.0, 0.3, 0.0 }, MBD_AXES_BODY, { -1, 0, 2 }, { 0, 0.2, 0 } },
    };
    double v6[6], p3[3], R[9], ek, ep, com[3], mass, pt[3] = { 0.1, 0.2, 0.3 };
    assert_true(mbd_kinematics(m, d, q, qd, qdd) >= 0);
    for (int b = 0; b < nb; b++) {
        assert_true(mbd_body_pose(m, d, b, R, p3) >= 0);
        assert_true(mbd_body_velocity(m, d, b, MBD_AXES_WORLD, v6) >= 0);
        assert_true(mbd_body_acceleration(m, d, b, MBD_AXES_BODY, v6) >= 0);
        assert_true(mbd_point_position(m, d, b, pt, p3) >= 0);
        assert_true(mbd_point_velocity(m, d, b, pt, MBD_AXES_WORLD, p3) >= 0);
        assert_true(mbd_point_acceleration(m, d, b, pt, MBD_AXES_BODY, p3) >= 0);
    }
    assert_true(mbd_inverse_dynamics(m, d, q, qd, qdd, loads, 2, out) >= 0);
    for (int b = 0; b < nb; b++)
        assert_true(mbd_joint_wrench(m, d, b, MBD_AXES_WORLD, pt, v6) >= 0);
    assert_true(mbd_base_wrench(m, d, pt, v6) >= 0);
    assert_true(mbd_bias_forces(m, d, q, qd, out) >= 0);
    assert_true(mbd_mass_matrix(m, d, q, M) >= 0);
    assert_true(mbd_energy(m, d, q, qd, &ek, &ep) >= 0);
    assert_true(mbd_center_of_mass(m, d, q, com, &mass) >= 0);
    assert_true(mbd_momentum(m, d, q, qd, pt, v6) >= 0);
    double *q2 = malloc((size_t)nq * sizeof *q2), *v2 = malloc((size_t)nv * sizeof *v2);
    assert_true(q2 && v2);
    assert_true(mbd_neutral_configuration(m, q2) >= 0);
    assert_true(mbd_integrate_configuration(m, q, qd, 0.01, q2) >= 0);
    assert_true(mbd_configuration_difference(m, q, q2, 0.01, v2) >= 0);
    /* the hand-built model has massless leaves and point masses: singular is fine here */
    int rc = mbd_forward_dynamics(m, d, q, qd, out, loads, 2, v2);
    assert_true(rc >= 0 || rc == MBD_ERR_SINGULAR);
    rc = mbd_forward_dynamics_crba(m, d, q, qd, out, loads, 2, v2);
    assert_true(rc >= 0 || rc == MBD_ERR_SINGULAR);
    if (mbd_mass_factor(m, d, q) >= 0)
        assert_true(mbd_mass_solve(m, d, v2, 1) >= 0);
    for (int j = 0; j < nv; j++)
        assert_non_null(mbd_model_dof_name(m, j));
    for (int j = 0; j < nq; j++)
        assert_non_null(mbd_model_q_name(m, j));
    assert_true(mbd_model_total_mass(m) > 0.0);
    free(q2);
    free(v2);
}

static void test_algorithms_never_allocate(void **state)
{
    (void)state;
    mbd_model *models[2];
    reset(0, FAIL_ONCE);
    assert_int_equal(hand_model(&models[0]), MBD_OK);
    int all = (1 << MBD_JOINT_FIXED) | (1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) |
              (1 << MBD_JOINT_HELICAL) | (1 << MBD_JOINT_SPHERICAL) | (1 << MBD_JOINT_FLOATING);
    assert_int_equal(models_random_tree(25, 99u, all, 1, &models[1]), MBD_OK);
    for (int k = 0; k < 2; k++) {
        const mbd_model *m = models[k];
        int nv = mbd_model_nv(m), nq = mbd_model_nq(m);
        double *q = calloc((size_t)nq, sizeof *q), *qd = calloc((size_t)nv, sizeof *qd);
        double *qdd = calloc((size_t)nv, sizeof *qdd), *out = calloc((size_t)nv, sizeof *out);
        double *M = calloc((size_t)nv * (size_t)nv, sizeof *M);
        assert_true(q && qd && qdd && out && M);
        unsigned seed = 5u + (unsigned)k;
        random_configuration(m, &seed, q, qd);
        models_random_state(m, &seed, NULL, NULL, qdd);
        mbd_data *d = mbd_data_create(m);
        assert_non_null(d);
        long live = g.live;
        reset(1, FAIL_FROM);   /* every request would fail */
        for (int rep = 0; rep < 3; rep++)
            call_everything(m, d, q, qd, qdd, out, M);
        long calls = g.calls;
        reset(0, FAIL_ONCE);
        assert_int_equal(calls, 0);
        assert_int_equal(g.live, live);
        mbd_data_free(d);
        free(q), free(qd), free(qdd), free(out), free(M);
    }
    mbd_model_free(models[0]);
    mbd_model_free(models[1]);
    assert_int_equal(g.live, 0);
    printf("  %ld failing runs in all\n", total_runs);
}

int main(void)
{
    mbd_set_allocator(&counting);   /* before any object exists */
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_model_building),
        cmocka_unit_test(test_failed_calls_leave_the_model_usable),
        cmocka_unit_test(test_workspace_creation),
        cmocka_unit_test(test_urdf_loading),
        cmocka_unit_test(test_constraint_sets),
        cmocka_unit_test(test_simulators),
        cmocka_unit_test(test_algorithms_never_allocate),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    mbd_set_allocator(NULL);
    return rc;
}
