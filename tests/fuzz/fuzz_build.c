/*
 * fuzz_build.c - libFuzzer harness for random sequences of model-building calls followed by
 * the algorithms, with allocation failures injected where the input says.
 *
 * The input is a little program: its first bytes choose which allocation fails (none, one,
 * or one and all after it); then each operation byte adds a body (every field from the
 * input: any parent index, any joint type number, numbers from a table of awkward values --
 * 0, tiny, huge, subnormal, pi/2, NaN, +-Inf -- or raw bit patterns), sets gravity or strict
 * mode, finalises, or queries the model. A finalised model gets a workspace and states from
 * the input, and every algorithm and query runs on them.
 * Contract checked (abort = finding): every status is one mbd.h lists; MBD_ERR_NOMEM only
 * when an allocation was refused; a failed add_body leaves the body count alone, a good one
 * returns the next id; with finite inputs every algorithm succeeds (forward dynamics may
 * report MBD_ERR_SINGULAR); NaN/Inf inputs give MBD_ERR_NONFINITE; no block leaks (the
 * allocator counts them) and none is freed twice.
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* a broken contract: say which, then abort (libFuzzer saves the input) */
static void build_fail(int line, const char *what)
{
    fprintf(stderr, "fuzz_build.c:%d: contract broken: %s (last message: %s)\n", line, what,
            mbd_last_message());
    abort();
}
#define build_check(ok) ((ok) ? (void)0 : build_fail(__LINE__, #ok))

/* ---- the counting allocator -------------------------------------------------------------- */

typedef union build_header {
    max_align_t align;
    struct {
        size_t size;
        unsigned magic;
    } h;
} build_header;

static struct {
    long calls, fail_at, injected, live;
    int fail_rest;
} ba;

static int build_refuse(void)
{
    ba.calls++;
    if (ba.fail_at > 0 && (ba.calls == ba.fail_at || (ba.fail_rest && ba.calls > ba.fail_at))) {
        ba.injected++;
        return 1;
    }
    return 0;
}

static void *build_alloc(size_t size, void *ctx)
{
    (void)ctx;
    if (build_refuse())
        return NULL;
    build_header *p = malloc(sizeof *p + size);
    if (!p)
        return NULL;
    p->h.size = size;
    p->h.magic = 0x4655u;
    ba.live++;
    return p + 1;
}

static void build_free(void *ptr, void *ctx)
{
    (void)ctx;
    if (!ptr)
        return;
    build_header *p = (build_header *)ptr - 1;
    build_check(p->h.magic == 0x4655u);
    p->h.magic = 0;
    ba.live--;
    free(p);
}

static void *build_realloc(void *ptr, size_t size, void *ctx)
{
    if (!ptr)
        return build_alloc(size, ctx);
    build_header *old = (build_header *)ptr - 1;
    build_check(old->h.magic == 0x4655u);
    if (build_refuse())
        return NULL;
    build_header *p = malloc(sizeof *p + size);
    if (!p)
        return NULL;
    memcpy(p + 1, old + 1, old->h.size < size ? old->h.size : size);
    p->h.size = size;
    p->h.magic = 0x4655u;
    old->h.magic = 0;
    free(old);
    return p + 1;
}

/* ---- reading the input -------------------------------------------------------------------- */

typedef struct build_src {
    const uint8_t *p;
    size_t n;
} build_src;

static unsigned build_byte(build_src *s)
{
    if (s->n == 0)
        return 0;
    s->n--;
    return *s->p++;
}

static double build_num(build_src *s)
{
    static const double table[] = {
        0.0, 1.0, -1.0, 0.5, 2.0, 10.0, 0.1, -0.3, 1e-3, 1e3, 1e-9, 1e9,
        1.5707963267948966, -1.5707963267948966, 3.141592653589793, 1e-300, 1e300,
        DBL_MIN, 4.9e-324, DBL_MAX, 0.25, -0.75, 3.0, 100.0, 1e-6, 7.0,
    };
    unsigned b = build_byte(s);
    if (b < 240)
        return table[b % (sizeof table / sizeof table[0])];
    if (b == 240)
        return NAN;
    if (b == 241)
        return INFINITY;
    if (b == 242)
        return -INFINITY;
    double x = 0.0;
    uint8_t raw[8] = { 0 };
    for (int k = 0; k < 8; k++)
        raw[k] = (uint8_t)build_byte(s);
    memcpy(&x, raw, sizeof x);
    return x;
}

static int build_finite(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

static int build_known(int rc)
{
    if (rc < MBD_ERR_IO || rc > MBD_WARNING)
        return 0;
    /* out of memory only when memory was refused */
    return rc != MBD_ERR_NOMEM || ba.injected > 0;
}

/* ---- the program -------------------------------------------------------------------------- */

#define BUILD_MAX_BODIES 48

static void build_add(mbd_model *m, build_src *s)
{
    static const char *const names[] = { NULL, "a", "b", "", "link", "a" };
    mbd_body_def d = mbd_body_default();
    int nb = mbd_model_body_count(m);
    d.name = names[build_byte(s) % 6];
    d.joint_name = names[build_byte(s) % 6];
    d.parent = (int)(build_byte(s) % (unsigned)(nb + 3)) - 2;   /* -2 .. nb */
    d.joint = (mbd_joint_type)((int)(build_byte(s) % 9) - 1);   /* -1 .. 7 */
    for (int k = 0; k < 3; k++)
        d.axis[k] = build_num(s);
    d.pitch = build_num(s);
    for (int k = 0; k < 3; k++)
        d.pos[k] = build_num(s);
    for (int k = 0; k < 3; k++)
        d.tait_bryan[k] = build_num(s);
    unsigned im = build_byte(s) % 3;
    d.mass = im == 2 ? 1.0 + (build_byte(s) % 8) : build_num(s);
    for (int k = 0; k < 3; k++)
        d.com[k] = build_num(s);
    if (im == 0) {           /* diagonal */
        for (int k = 0; k < 3; k++)
            d.inertia[4 * k] = build_num(s);
    } else if (im == 1) {    /* anything */
        for (int k = 0; k < 9; k++)
            d.inertia[k] = build_num(s);
    } else {                 /* a valid box */
        double a = 0.1 + 0.05 * (build_byte(s) % 8), b = 0.1 + 0.05 * (build_byte(s) % 8);
        d.inertia[0] = d.mass * (a * a + b * b) / 12;
        d.inertia[4] = d.mass * (b * b + 0.01) / 12;
        d.inertia[8] = d.mass * (a * a + 0.01) / 12;
    }
    if (build_byte(s) & 1) {
        d.has_limits = 1;
        d.lower = build_num(s), d.upper = build_num(s);
        d.effort = build_num(s), d.velocity = build_num(s);
    }
    int id = -7;
    int rc = mbd_model_add_body(m, &d, &id);
    build_check(build_known(rc) && mbd_last_message() != NULL);
    if (rc < 0) {
        build_check(id == -7 && mbd_model_body_count(m) == nb);
        build_check(rc == MBD_ERR_NOMEM || rc == MBD_ERR_ARGUMENT || rc == MBD_ERR_INERTIA ||
                    rc == MBD_ERR_NONFINITE || rc == MBD_ERR_MISUSE);
    } else {
        build_check(id == nb && mbd_model_body_count(m) == nb + 1);
    }
}

/* all algorithms on one state; inputs from the source */
static void build_run(const mbd_model *m, build_src *s)
{
    mbd_data *d = mbd_data_create(m);
    if (!d) {
        build_check(ba.injected > 0);
        return;
    }
    int nq = mbd_model_nq(m), nv = mbd_model_nv(m), nb = mbd_model_body_count(m);
    size_t big = (size_t)(nq > nv ? nq : nv) + 8;
    double *q = calloc(big, sizeof *q), *qd = calloc(big, sizeof *qd);
    double *qdd = calloc(big, sizeof *qdd), *out = calloc(big, sizeof *out);
    double *M = calloc((size_t)nv * (size_t)nv + 1, sizeof *M);
    if (!q || !qd || !qdd || !out || !M)
        goto done;
    build_check(mbd_neutral_configuration(m, q) == MBD_OK);
    for (int i = 0; i < nv; i++) {
        qd[i] = build_num(s);
        qdd[i] = build_num(s);
    }
    double dt = build_num(s);
    int rc = mbd_integrate_configuration(m, q, qd, dt, q);
    build_check(build_known(rc));
    int finite_q = build_finite(q, nq);
    if (rc == MBD_ERR_NONFINITE || !finite_q)
        build_check(mbd_neutral_configuration(m, q) == MBD_OK);   /* start again from neutral */
    int fin = build_finite(qd, nv) && build_finite(qdd, nv);
    mbd_load load;
    memset(&load, 0, sizeof load);
    load.body = (int)(build_byte(s) % (unsigned)(nb + 1));   /* nb is out of range */
    load.point_axes = (mbd_axes)(build_byte(s) % 3);
    load.vector_axes = (mbd_axes)(build_byte(s) % 3);
    for (int k = 0; k < 3; k++) {
        load.point[k] = build_num(s);
        load.force[k] = build_num(s);
        load.torque[k] = build_num(s);
    }
    int load_ok = load.body < nb && load.point_axes <= MBD_AXES_BODY &&
                  load.vector_axes <= MBD_AXES_BODY && build_finite(load.point, 3) &&
                  build_finite(load.force, 3) && build_finite(load.torque, 3);
    /* the contract rules for the state-taking algorithms: non-finite inputs are refused;
       finite ones succeed, unless huge values overflow inside (MBD_ERR_NONFINITE) */
    int last_rc = MBD_OK;
#define BUILD_EXPECT(call, inputs_finite)                                             \
    do {                                                                              \
        int r_ = last_rc = (call);                                                    \
        if (!build_known(r_) ||                                                       \
            (inputs_finite ? r_ < 0 && r_ != MBD_ERR_NONFINITE : r_ >= 0))            \
            build_fail(__LINE__, #call);                                              \
    } while (0)
    BUILD_EXPECT(mbd_kinematics(m, d, q, qd, qdd), fin);
    BUILD_EXPECT(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, out), fin);
    BUILD_EXPECT(mbd_inverse_dynamics(m, d, q, qd, qdd, &load, 1, out), fin && load_ok);
    BUILD_EXPECT(mbd_bias_forces(m, d, q, qd, out), build_finite(qd, nv));
    BUILD_EXPECT(mbd_mass_matrix(m, d, q, M), 1);
    double ek, ep, com[3], mass, h[6], pt[3] = { build_num(s), build_num(s), build_num(s) };
    BUILD_EXPECT(mbd_energy(m, d, q, qd, &ek, &ep), build_finite(qd, nv));
    BUILD_EXPECT(mbd_center_of_mass(m, d, q, com, &mass), 1);
    BUILD_EXPECT(mbd_momentum(m, d, q, qd, NULL, h), build_finite(qd, nv));
    BUILD_EXPECT(mbd_kinematics(m, d, q, qd, qdd), fin);
    int b = (int)(build_byte(s) % (unsigned)(nb + 1)) - (build_byte(s) & 1);   /* -1 .. nb */
    int good_b = b >= 0 && b < nb && fin;
    double R[9], p[3];
    BUILD_EXPECT(mbd_body_pose(m, d, b, R, p), b >= 0 && b < nb);   /* q from mass_matrix */
    BUILD_EXPECT(mbd_point_velocity(m, d, b, pt, MBD_AXES_WORLD, p), good_b && build_finite(pt, 3));
    BUILD_EXPECT(mbd_point_acceleration(m, d, b, pt, MBD_AXES_BODY, p), good_b && build_finite(pt, 3));
    BUILD_EXPECT(mbd_inverse_dynamics(m, d, q, qd, qdd, NULL, 0, out), fin);
    int id_ok = last_rc >= 0;   /* an overflowed result leaves no wrenches to query */
    BUILD_EXPECT(mbd_joint_wrench(m, d, b, MBD_AXES_WORLD, pt, h),
                 good_b && build_finite(pt, 3) && id_ok);
    BUILD_EXPECT(mbd_base_wrench(m, d, NULL, h), fin && id_ok);
    rc = mbd_forward_dynamics(m, d, q, qd, qdd, NULL, 0, out);
    build_check(build_known(rc) &&
                (fin ? rc >= 0 || rc == MBD_ERR_SINGULAR || rc == MBD_ERR_NONFINITE : rc < 0));
    for (int i = 0; i < nv; i++)
        build_check(mbd_model_dof_name(m, i) != NULL);
done:
    free(q), free(qd), free(qdd), free(out), free(M);
    mbd_data_free(d);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const mbd_allocator counting = { build_alloc, build_realloc, build_free, NULL };
    build_src s = { data, size };
    memset(&ba, 0, sizeof ba);
    unsigned f = build_byte(&s);
    ba.fail_at = f < 128 ? 0 : (long)(f - 127);   /* half the inputs run without failures */
    ba.fail_rest = (int)(build_byte(&s) & 1);
    mbd_set_allocator(&counting);

    mbd_model *m = mbd_model_create();
    if (!m) {
        build_check(ba.injected > 0);
        mbd_set_allocator(NULL);
        return 0;
    }
    int finalized = 0;
    while (s.n > 0 && !finalized) {
        unsigned op = build_byte(&s) % 8;
        int rc;
        switch (op) {
        case 0: case 1: case 2: case 3:
            if (mbd_model_body_count(m) < BUILD_MAX_BODIES)
                build_add(m, &s);
            break;
        case 4: {
            double g[3] = { build_num(&s), build_num(&s), build_num(&s) };
            rc = mbd_model_set_gravity(m, g);
            build_check(rc == (build_finite(g, 3) ? MBD_OK : MBD_ERR_NONFINITE));
            break;
        }
        case 5:
            rc = mbd_model_set_strict(m, (int)(build_byte(&s) & 1));
            build_check(rc == (mbd_model_body_count(m) ? MBD_ERR_MISUSE : MBD_OK));
            break;
        case 6:
            rc = mbd_model_finalize(m);
            build_check(build_known(rc));
            build_check(rc >= 0 || rc == MBD_ERR_NOMEM ||
                        (rc == MBD_ERR_ARGUMENT && mbd_model_body_count(m) == 0));
            finalized = rc >= 0;
            break;
        default: {
            int nb = mbd_model_body_count(m), i = (int)(build_byte(&s) % (unsigned)(nb + 2)) - 1;
            mbd_body_def def;
            rc = mbd_body_def_get(m, i, &def);
            build_check((rc == MBD_OK) == (i >= 0 && i < nb));
            if (rc == MBD_OK)
                build_check(mbd_model_find_body(m, def.name) == i &&
                            strcmp(mbd_body_name(m, i), def.name) == 0);
            build_check((mbd_body_parent(m, i) == -2) == (i < 0 || i >= nb));
            (void)mbd_model_warnings(m);
            break;
        }
        }
    }
    if (!finalized && mbd_model_body_count(m) > 0) {
        int rc = mbd_model_finalize(m);
        build_check(build_known(rc) && (rc >= 0 || rc == MBD_ERR_NOMEM));
        finalized = rc >= 0;
    }
    if (finalized) {
        /* a finalised model no longer changes */
        mbd_body_def d = mbd_body_default();
        build_check(mbd_model_add_body(m, &d, NULL) == MBD_ERR_MISUSE);
        build_run(m, &s);
    }
    mbd_model_free(m);
    build_check(ba.live == 0);   /* nothing leaked */
    mbd_set_allocator(NULL);
    return 0;
}
