/* bench_mujoco.c - libmbd against MuJoCo in the same process, on the same models.
 *
 * Each model is built once with libmbd (C API or URDF) and given to MuJoCo with identical
 * parameters: as MJCF generated from the libmbd model (bench/mjcf.c), or for the URDF
 * models as MuJoCo's own URDF import (visual and collision stripped, DOFs mapped by joint
 * name). Before anything is timed both engines must agree on the inverse dynamics and the
 * mass matrix; a model where they disagree gets no speed, only the disagreement.
 *
 * MuJoCo is loaded at run time (dlopen), the header gives only the types, so this bench
 * builds and links without it and says "skipped" when it is missing.
 *
 *   bench_mujoco                       the whole comparison (table, build/bench/mujoco.csv)
 *   bench_mujoco --count MODEL ALG N   run ALG N times on MODEL (for callgrind; internal)
 */
#if defined(__has_include)
#if __has_include(<mujoco/mujoco.h>) && __has_include(<dlfcn.h>)
#define HAVE_MUJOCO 1
#endif
#endif

#include <stdio.h>

#ifndef HAVE_MUJOCO

int main(void)
{
    printf("MuJoCo not installed: skipped\n");
    return 0;
}

#else

#include <dlfcn.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <mujoco/mujoco.h>

#include "timing.h"
#include "mjcf.h"
#include "mbd_toolkit.h"
#include "mbd_urdf.h"
#include "hdrive/hdrive.h"
#include "models/models.h"

#define POOL 64        /* random states cycled through while timing */
#define NCHECK 16      /* states compared before timing */
#define ROUNDS 5       /* libmbd and MuJoCo timed alternately, ROUNDS times each */
#define SAMPLES 7      /* samples per round */
#define TARGET_MS 2.5  /* per sample */

/* ---- MuJoCo, loaded at run time --------------------------------------------------------- */

static struct mj_api {
    mjModel *(*loadXML)(const char *, const mjVFS *, char *, int);
    mjData *(*makeData)(const mjModel *);
    void (*deleteData)(mjData *);
    void (*deleteModel)(mjModel *);
    void (*inverse)(const mjModel *, mjData *);
    void (*forward)(const mjModel *, mjData *);
    void (*kinematics)(const mjModel *, mjData *);
    void (*comPos)(const mjModel *, mjData *);
    void (*comVel)(const mjModel *, mjData *);
    void (*crb)(const mjModel *, mjData *);
    void (*rne)(const mjModel *, mjData *, int, mjtNum *);
    void (*fullM)(const mjModel *, mjtNum *, const mjtNum *);
    void (*factorM)(const mjModel *, mjData *);
    void (*solveM)(const mjModel *, mjData *, mjtNum *, const mjtNum *, int);
    void (*jac)(const mjModel *, const mjData *, mjtNum *, mjtNum *, const mjtNum *, int);
    int (*version)(void);
    int (*name2id)(const mjModel *, int, const char *);
    void (**user_warning)(const char *);
} mj;

static char mj_warning_text[256];

static void on_mj_warning(const char *msg)
{
    snprintf(mj_warning_text, sizeof mj_warning_text, "%s", msg);
}

static int sym(void *h, const char *name, void *dst, size_t size)
{
    void *p = dlsym(h, name);
    if (!p) {
        printf("MuJoCo: symbol %s missing\n", name);
        return -1;
    }
    memcpy(dst, &p, size);   /* object to function pointer: POSIX guarantees the sizes */
    return 0;
}

/* 0 when loaded; otherwise prints why */
static int mj_load(void)
{
    static const char *names[] = { "libmujoco.so.2.2.2", "libmujoco.so", "libmujoco.so.2" };
    void *h = NULL;
    for (size_t i = 0; i < sizeof names / sizeof names[0] && !h; i++)
        h = dlopen(names[i], RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        printf("MuJoCo not installed: skipped (%s)\n", dlerror());
        return -1;
    }
    int rc = 0;
#define SYM(field, name) rc |= sym(h, name, &mj.field, sizeof mj.field)
    SYM(loadXML, "mj_loadXML");
    SYM(makeData, "mj_makeData");
    SYM(deleteData, "mj_deleteData");
    SYM(deleteModel, "mj_deleteModel");
    SYM(inverse, "mj_inverse");
    SYM(forward, "mj_forward");
    SYM(kinematics, "mj_kinematics");
    SYM(comPos, "mj_comPos");
    SYM(comVel, "mj_comVel");
    SYM(crb, "mj_crb");
    SYM(rne, "mj_rne");
    SYM(fullM, "mj_fullM");
    SYM(factorM, "mj_factorM");
    SYM(solveM, "mj_solveM");
    SYM(jac, "mj_jac");
    SYM(version, "mj_version");
    SYM(name2id, "mj_name2id");
    SYM(user_warning, "mju_user_warning");
#undef SYM
    if (rc)
        return -1;
    /* the struct layouts come from the header: they must be the library's */
    if (mj.version() != mjVERSION_HEADER) {
        printf("MuJoCo library %d does not match header %d: skipped\n", mj.version(),
               mjVERSION_HEADER);
        return -1;
    }
    *mj.user_warning = on_mj_warning;   /* keep warnings out of stdout and MUJOCO_LOG.TXT */
    return 0;
}

/* ---- files -------------------------------------------------------------------------------- */

static const char *build_dir(void)
{
    const char *b = getenv("MBD_BUILD");
    return b && b[0] ? b : "build";
}

static char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 1 << 16, n = 0;
    char *s = malloc(cap + 1);
    size_t got;
    while (s && (got = fread(s + n, 1, cap - n, f)) > 0) {
        n += got;
        if (n == cap) {
            char *t = realloc(s, 2 * cap + 1);
            if (!t) {
                free(s);
                s = NULL;
                break;
            }
            s = t;
            cap *= 2;
        }
    }
    fclose(f);
    if (s) {
        s[n] = '\0';
        *len = n;
    }
    return s;
}

/* Drops every <TAG ...>...</TAG> and <TAG .../> element from s, in place: MuJoCo would try
 * to load the meshes of <visual> and <collision>, which are not dynamics. */
static void strip_element(char *s, const char *tag)
{
    char open[32], close[32];
    snprintf(open, sizeof open, "<%s", tag);
    snprintf(close, sizeof close, "</%s>", tag);
    size_t lo = strlen(open), lc = strlen(close);
    char *r = s, *w = s;
    while (*r) {
        char *p = strstr(r, open);
        if (!p) {
            memmove(w, r, strlen(r) + 1);
            return;
        }
        char after = p[lo];
        if (after != ' ' && after != '>' && after != '/' && after != '\t' && after != '\n' &&
            after != '\r') {   /* e.g. <visualisation>: keep */
            size_t k = (size_t)(p - r) + lo;
            memmove(w, r, k);
            w += k;
            r += k;
            continue;
        }
        memmove(w, r, (size_t)(p - r));
        w += p - r;
        char *gt = strchr(p, '>');
        if (!gt) {
            *w = '\0';
            return;
        }
        if (gt[-1] == '/') {
            r = gt + 1;
        } else {
            char *end = strstr(gt, close);
            r = end ? end + lc : gt + strlen(gt);
        }
    }
    *w = '\0';
}

/* the eigenvalues of a symmetric 3x3 matrix, ascending (the trigonometric closed form) */
static void sym3_eigenvalues(const double A[9], double e[3])
{
    const double pi = 3.14159265358979323846;
    double p1 = A[1] * A[1] + A[2] * A[2] + A[5] * A[5], q = (A[0] + A[4] + A[8]) / 3.0;
    double p2 = (A[0] - q) * (A[0] - q) + (A[4] - q) * (A[4] - q) + (A[8] - q) * (A[8] - q)
              + 2.0 * p1;
    if (p2 == 0.0) {
        e[0] = e[1] = e[2] = q;
        return;
    }
    double p = sqrt(p2 / 6.0), B[9];
    for (int i = 0; i < 9; i++)
        B[i] = (A[i] - (i % 4 == 0 ? q : 0.0)) / p;
    double r = 0.5 * (B[0] * (B[4] * B[8] - B[5] * B[7]) - B[1] * (B[3] * B[8] - B[5] * B[6])
                      + B[2] * (B[3] * B[7] - B[4] * B[6]));
    double phi = r <= -1.0 ? pi / 3.0 : r >= 1.0 ? 0.0 : acos(r) / 3.0;
    e[2] = q + 2.0 * p * cos(phi);
    e[0] = q + 2.0 * p * cos(phi + 2.0 * pi / 3.0);
    e[1] = 3.0 * q - e[0] - e[2];
}

static int xml_space(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

/* The number in attribute name="..." (or '...', spaces allowed around =) inside the tag
 * [tag, end): 1, or 0 if it is absent or not a number. */
static int tag_number(const char *tag, const char *end, const char *name, double *value)
{
    size_t n = strlen(name);
    for (const char *p = tag; (p = strstr(p, name)) && p < end; p += n) {
        const char *v = p + n;
        if (!xml_space(p[-1]))
            continue;
        while (v < end && xml_space(*v))
            v++;
        if (*v != '=')
            continue;
        for (v++; v < end && xml_space(*v); v++)
            ;
        if (*v != '"' && *v != '\'')
            continue;
        char *stop;
        *value = strtod(v + 1, &stop);
        return stop != v + 1 && *stop == *v;
    }
    return 0;
}

/* Real robot files hold inertias that MuJoCo 2.2.2 refuses: principal moments with A + B < C.
 * What MuJoCo's balanceinertia would do is done here, in the text both engines then read:
 * each such <inertia> becomes the isotropic tensor of the mean principal moment. Tags whose
 * six numbers do not all parse are left alone (a tensor that MuJoCo then still refuses skips
 * the model, with MuJoCo's message). Returns the number of tensors changed, or -1 without
 * memory (*text is then freed). */
static int balance_urdf_inertias(char **text)
{
    char *s = *text;
    int changed = 0;
    for (char *p = s; (p = strstr(p, "<inertia")) != NULL; ) {
        char *end = strchr(p, '>');
        if (!end)
            break;
        if (!xml_space(p[8])) {   /* <inertial> */
            p = end;
            continue;
        }
        static const char *name[6] = { "ixx", "ixy", "ixz", "iyy", "iyz", "izz" };
        double x[6];
        int parsed = 0;
        for (int k = 0; k < 6; k++)
            parsed += tag_number(p, end, name[k], &x[k]);
        double e[3] = { 0.0, 0.0, 0.0 };
        if (parsed == 6) {
            const double I[9] = { x[0], x[1], x[2], x[1], x[3], x[4], x[2], x[4], x[5] };
            sym3_eigenvalues(I, e);
        }
        if (!(e[0] + e[1] < e[2])) {
            p = end;
            continue;
        }
        double mean = (e[0] + e[1] + e[2]) / 3.0;
        char repl[200];
        int len = snprintf(repl, sizeof repl, "<inertia ixx=\"%.17g\" ixy=\"0\" ixz=\"0\" "
                           "iyy=\"%.17g\" iyz=\"0\" izz=\"%.17g\"%s>", mean, mean, mean,
                           end[-1] == '/' ? "/" : "");
        size_t head = (size_t)(p - s), tail = strlen(end + 1);
        char *t = malloc(head + (size_t)len + tail + 1);
        if (!t) {
            free(s);
            *text = NULL;
            return -1;
        }
        memcpy(t, s, head);
        memcpy(t + head, repl, (size_t)len);
        memcpy(t + head + len, end + 1, tail + 1);
        free(s);
        s = t;
        p = s + head + len;
        changed++;
    }
    *text = s;
    return changed;
}

/* ---- one model on both engines ------------------------------------------------------------- */

typedef struct bench_model {
    char name[48];
    mbd_model *m;
    char urdf[400];         /* source URDF path, "" for C API models */
    char *urdf_text;        /* its text as both engines read it (inertias balanced) */
    const char *mj_source;  /* "MJCF" or "URDF" */
    char why[1200];         /* reason for skipping, "" if fine */
    mjModel *mm;
    int nv, nq, nbody;
    int *mjv;               /* MuJoCo DOF of libmbd DOF i */
    int *mjq;               /* MuJoCo qpos index of libmbd coordinate i */
    int full_inertia;
    int balanced;           /* links whose inertia the bench balanced in the file both read */
} bench_model;

/* Maps libmbd DOFs to MuJoCo joints: by the generated names d<dof>, or by URDF joint name. */
static int build_maps(bench_model *b, int by_urdf_name)
{
    const mbd_model *m = b->m;
    mjModel *mm = b->mm;
    int nv = b->nv;
    if (mm->nv != nv || mm->nq != b->nq) {
        snprintf(b->why, sizeof b->why, "MuJoCo has nq %d nv %d, libmbd nq %d nv %d", mm->nq,
                 mm->nv, b->nq, nv);
        return -1;
    }
    b->mjv = malloc(sizeof(int) * (size_t)(nv + 1));
    b->mjq = malloc(sizeof(int) * (size_t)(b->nq + 1));
    int *seen = calloc((size_t)(nv + 1), sizeof(int));
    if (!b->mjv || !b->mjq || !seen) {
        free(seen);
        snprintf(b->why, sizeof b->why, "out of memory");
        return -1;
    }
    int rc = 0;
    for (int body = 0; body < b->nbody && rc == 0; body++) {
        int da = mbd_body_dof_address(m, body), qa = mbd_body_q_address(m, body);
        int nd = mbd_body_dof_count(m, body);
        mbd_body_def def;
        mbd_body_def_get(m, body, &def);
        if (def.joint == MBD_JOINT_FREE) {
            /* one MuJoCo free joint: the same 7 coordinates (x, y, z, w, qx, qy, qz) and 6
               velocities (origin velocity in parent axes, angular velocity in body axes) */
            char gen[32];
            snprintf(gen, sizeof gen, "d%d", da);
            const char *jn = by_urdf_name ? def.joint_name : gen;
            int j = jn ? mj.name2id(mm, mjOBJ_JOINT, jn) : -1;
            if (j < 0 || mm->jnt_type[j] != mjJNT_FREE) {
                snprintf(b->why, sizeof b->why, "free joint of body %d has no MuJoCo free joint",
                         body);
                rc = -1;
                break;
            }
            for (int k = 0; k < 7; k++)
                b->mjq[qa + k] = mm->jnt_qposadr[j] + k;
            for (int k = 0; k < 6; k++)
                b->mjv[da + k] = mm->jnt_dofadr[j] + k;
            continue;
        }
        for (int k = 0; k < nd; k++) {
            int i = da + k;
            char gen[32];
            const char *jn = gen;
            if (by_urdf_name)
                jn = mbd_model_dof_name(m, i);
            else
                snprintf(gen, sizeof gen, "d%d", i);
            int j = jn ? mj.name2id(mm, mjOBJ_JOINT, jn) : -1;
            if (j < 0 || (mm->jnt_type[j] != mjJNT_HINGE && mm->jnt_type[j] != mjJNT_SLIDE) ||
                seen[mm->jnt_dofadr[j]]) {
                snprintf(b->why, sizeof b->why, "DOF %d (%s) has no single 1-DOF MuJoCo joint",
                         i, jn ? jn : "?");
                rc = -1;
                break;
            }
            seen[mm->jnt_dofadr[j]] = 1;
            b->mjv[i] = mm->jnt_dofadr[j];
            b->mjq[qa + k] = mm->jnt_qposadr[j];
        }
    }
    free(seen);
    return rc;
}

static mjModel *load_xml(const char *path, char *why, size_t n, const char *what)
{
    char err[1000] = "";
    mjModel *mm = mj.loadXML(path, NULL, err, sizeof err);
    if (!mm) {
        for (char *c = err; *c; c++)
            if (*c == '\n')
                *c = ' ';
        snprintf(why, n, "MuJoCo rejects the %s: %s", what, err);
    }
    return mm;
}

/* Opens the file MuJoCo will read: BUILD/bench/mujoco_NAME.EXT (kept for inspection), or a
 * temporary file when that directory is not writable (*temporary set: remove after use). */
static FILE *open_model_file(char *path, size_t n, const char *name, const char *ext,
                             int *temporary)
{
    *temporary = 0;
    snprintf(path, n, "%s/bench/mujoco_%s.%s", build_dir(), name, ext);
    FILE *f = fopen(path, "w");
    if (f)
        return f;
    *temporary = 1;
    snprintf(path, n, "/tmp/mbd_bench_mujoco_%ld_%s.%s", (long)getpid(), name, ext);
    return fopen(path, "w");
}

/* Dynamics only, the same gravity: also for the URDF import, whose options are defaults. */
static void set_options(const bench_model *b)
{
    b->mm->opt.disableflags |= mjDSBL_CONTACT | mjDSBL_CONSTRAINT | mjDSBL_PASSIVE;
    double g[3];
    mbd_model_gravity(b->m, g);
    for (int i = 0; i < 3; i++)
        b->mm->opt.gravity[i] = g[i];
}

/* Gives b->mm and the maps; on failure b->why says why. */
static int make_mujoco(bench_model *b)
{
    char path[600];
    b->nv = mbd_model_nv(b->m);
    b->nq = mbd_model_nq(b->m);
    b->nbody = mbd_model_body_count(b->m);
    b->full_inertia = mjcf_has_full_inertia(b->m);
    if (b->urdf[0]) {
        /* MuJoCo's own URDF import: the independent reading of the same text */
        char *s = strdup(b->urdf_text);
        if (!s) {
            snprintf(b->why, sizeof b->why, "out of memory");
            return -1;
        }
        strip_element(s, "visual");
        strip_element(s, "collision");
        int tmp;
        FILE *f = open_model_file(path, sizeof path, b->name, "urdf", &tmp);
        if (!f) {
            free(s);
            snprintf(b->why, sizeof b->why, "cannot write %s", path);
            return -1;
        }
        fputs(s, f);
        fclose(f);
        free(s);
        b->mj_source = "URDF";
        b->mm = load_xml(path, b->why, sizeof b->why, "URDF");
        if (tmp)
            remove(path);
        if (!b->mm)
            return -1;
        set_options(b);
        return build_maps(b, 1);
    }
    int tmp;
    FILE *f = open_model_file(path, sizeof path, b->name, "xml", &tmp);
    if (!f) {
        snprintf(b->why, sizeof b->why, "cannot write %s", path);
        return -1;
    }
    int rc = mjcf_write(b->m, b->name, f, b->why, sizeof b->why);
    fclose(f);
    if (rc == 0) {
        b->mj_source = "MJCF";
        b->mm = load_xml(path, b->why, sizeof b->why, "MJCF");
    }
    if (tmp)
        remove(path);
    if (rc != 0 || !b->mm)
        return -1;
    set_options(b);
    /* self-test of the refusal: MBD_BENCH_PERTURB=1e-6 makes MuJoCo's first body heavier */
    const char *pert = getenv("MBD_BENCH_PERTURB");
    if (pert && b->mm->nbody > 1)
        b->mm->body_mass[1] *= 1.0 + atof(pert);
    return build_maps(b, 0);
}

static void bench_model_free(bench_model *b)
{
    if (b->mm)
        mj.deleteModel(b->mm);
    mbd_model_free(b->m);
    free(b->mjv);
    free(b->mjq);
    free(b->urdf_text);
    memset(b, 0, sizeof *b);
}

/* ---- states and the timed calls -------------------------------------------------------------- */

typedef struct run_ctx {
    const bench_model *b;
    mbd_data *d;
    mjData *md;
    const mjModel *mm;
    int nv, nq;
    double *q, *qd, *qdd;          /* POOL libmbd states */
    double *mq, *mqd, *mqdd;       /* the same in MuJoCo's order */
    double *out;                   /* nv x nv */
    double *zero;                  /* nv zero joint forces, for forward dynamics */
    int jac_body, mj_jac_body;     /* the Jacobian's body (its origin): libmbd's, MuJoCo's id */
    double *J, *jacp, *jacr;       /* libmbd's 6 x nv; MuJoCo's 3 x nv translation, rotation */
} run_ctx;

static void ctx_free(run_ctx *c)
{
    if (c->md)
        mj.deleteData(c->md);
    mbd_data_free(c->d);
    free(c->q);
    free(c->qd);
    free(c->qdd);
    free(c->mq);
    free(c->mqd);
    free(c->mqdd);
    free(c->out);
    free(c->zero);
    free(c->J);
    free(c->jacp);
    free(c->jacr);
    memset(c, 0, sizeof *c);
}

/* Free joints take unit quaternions; a random state may not give them. */
static void normalise_quaternions(const mbd_model *m, double *q)
{
    for (int body = 0; body < mbd_model_body_count(m); body++) {
        mbd_body_def d;
        if (mbd_body_def_get(m, body, &d) != MBD_OK || d.joint != MBD_JOINT_FREE)
            continue;
        double *u = q + mbd_body_q_address(m, body) + 3;
        double n = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2] + u[3] * u[3]);
        if (n > 0.0) {
            for (int k = 0; k < 4; k++)
                u[k] /= n;
        } else {
            u[0] = 1.0;
            u[1] = u[2] = u[3] = 0.0;
        }
    }
}

static int ctx_init(run_ctx *c, const bench_model *b)
{
    memset(c, 0, sizeof *c);
    c->b = b;
    c->mm = b->mm;
    int nv = c->nv = b->nv, nq = c->nq = b->nq;
    size_t sz = sizeof(double) * POOL * (size_t)(nq + 1);
    c->d = mbd_data_create(b->m);
    c->md = mj.makeData(b->mm);
    c->q = malloc(sz);
    c->qd = malloc(sz);
    c->qdd = malloc(sz);
    c->mq = malloc(sz);
    c->mqd = malloc(sz);
    c->mqdd = malloc(sz);
    c->out = malloc(sizeof(double) * ((size_t)nv * (size_t)nv + 1));
    c->zero = calloc((size_t)nv + 1, sizeof(double));
    c->J = malloc(sizeof(double) * (6 * (size_t)nv + 1));
    c->jacp = malloc(sizeof(double) * (3 * (size_t)nv + 1));
    c->jacr = malloc(sizeof(double) * (3 * (size_t)nv + 1));
    if (!c->d || !c->md || !c->q || !c->qd || !c->qdd || !c->mq || !c->mqd || !c->mqdd ||
        !c->out || !c->zero || !c->J || !c->jacp || !c->jacr) {
        ctx_free(c);
        return -1;
    }
    /* the Jacobian of the last body's origin, if MuJoCo has that body by name */
    c->jac_body = b->nbody - 1;
    char gen[32];
    const char *bn = gen;
    if (b->urdf[0])
        bn = mbd_body_name(b->m, c->jac_body);
    else
        snprintf(gen, sizeof gen, "b%d", c->jac_body);
    c->mj_jac_body = bn ? mj.name2id(b->mm, mjOBJ_BODY, bn) : -1;
    unsigned seed = 2024;
    for (int k = 0; k < POOL; k++) {
        double *q = c->q + k * nq, *qd = c->qd + k * nv, *qdd = c->qdd + k * nv;
        models_random_state(b->m, &seed, q, qd, qdd);
        normalise_quaternions(b->m, q);
        for (int i = 0; i < nq; i++)
            c->mq[k * nq + b->mjq[i]] = q[i];
        for (int i = 0; i < nv; i++) {
            c->mqd[k * nv + b->mjv[i]] = qd[i];
            c->mqdd[k * nv + b->mjv[i]] = qdd[i];
        }
    }
    return 0;
}

static void set_mj_state(run_ctx *c, int k, int with_vel, int with_acc)
{
    size_t n = sizeof(double) * (size_t)c->nv;
    memcpy(c->md->qpos, c->mq + k * c->nq, sizeof(double) * (size_t)c->nq);
    if (with_vel)
        memcpy(c->md->qvel, c->mqd + k * c->nv, n);
    if (with_acc)
        memcpy(c->md->qacc, c->mqdd + k * c->nv, n);
}

static void run_mbd_id(void *c_, int k)
{
    run_ctx *c = c_;
    int nv = c->nv;
    mbd_inverse_dynamics(c->b->m, c->d, c->q + k * c->nq, c->qd + k * nv, c->qdd + k * nv, NULL,
                         0, c->out);
}

static void run_mbd_M(void *c_, int k)
{
    run_ctx *c = c_;
    mbd_mass_matrix(c->b->m, c->d, c->q + k * c->nq, c->out);
}

/* the minimal MuJoCo path from (q, qd, qdd) to tau */
static void run_mj_rne(void *c_, int k)
{
    run_ctx *c = c_;
    set_mj_state(c, k, 1, 1);
    mj.kinematics(c->mm, c->md);
    mj.comPos(c->mm, c->md);
    mj.comVel(c->mm, c->md);
    mj.rne(c->mm, c->md, 1, c->out);
}

/* MuJoCo's full inverse dynamics (also computes and factorises M, and the sensors) */
static void run_mj_inverse(void *c_, int k)
{
    run_ctx *c = c_;
    set_mj_state(c, k, 1, 1);
    mj.inverse(c->mm, c->md);
}

/* M from q: the kinematics CRB needs, then the dense matrix */
static void run_mj_M(void *c_, int k)
{
    run_ctx *c = c_;
    set_mj_state(c, k, 0, 0);
    mj.kinematics(c->mm, c->md);
    mj.comPos(c->mm, c->md);
    mj.crb(c->mm, c->md);
    mj.fullM(c->mm, c->out, c->md->qM);
}

/* CRB alone on the kinematics already computed (one state) */
static void run_mj_crb_only(void *c_, int k)
{
    run_ctx *c = c_;
    (void)k;
    mj.crb(c->mm, c->md);
    mj.fullM(c->mm, c->out, c->md->qM);
}

/* the geometric Jacobian of a body's origin, world axes (libmbd's LOCAL_WORLD_ALIGNED) */
static void run_mbd_jac(void *c_, int k)
{
    run_ctx *c = c_;
    static const double origin[3] = { 0.0, 0.0, 0.0 };
    mbd_point_jacobian(c->b->m, c->d, c->q + k * c->nq, c->jac_body, origin,
                       MBD_REF_LOCAL_WORLD_ALIGNED, c->J);
}

/* MuJoCo's: the kinematics and com quantities mj_jac reads, then mj_jac at the body's xpos */
static void run_mj_jac(void *c_, int k)
{
    run_ctx *c = c_;
    set_mj_state(c, k, 0, 0);
    mj.kinematics(c->mm, c->md);
    mj.comPos(c->mm, c->md);
    mj.jac(c->mm, c->md, c->jacp, c->jacr, c->md->xpos + 3 * c->mj_jac_body, c->mj_jac_body);
}

/* forward dynamics with no joint forces, as mj_forward computes it here (passive forces,
   actuators and constraints are off) */
static void run_mbd_fd(void *c_, int k)
{
    run_ctx *c = c_;
    mbd_forward_dynamics(c->b->m, c->d, c->q + k * c->nq, c->qd + k * c->nv, c->zero, NULL, 0,
                         c->out);
}

static void run_mj_forward(void *c_, int k)
{
    run_ctx *c = c_;
    set_mj_state(c, k, 1, 0);
    mj.forward(c->mm, c->md);
}

/* MuJoCo's least work for the same accelerations: M by CRB and its factor, the bias forces
   by RNE without accelerations, then qacc = M^-1 (0 - bias) */
static void run_mj_forward_min(void *c_, int k)
{
    run_ctx *c = c_;
    mjData *md = c->md;
    set_mj_state(c, k, 1, 0);
    mj.kinematics(c->mm, md);
    mj.comPos(c->mm, md);
    mj.crb(c->mm, md);
    mj.factorM(c->mm, md);
    mj.comVel(c->mm, md);
    mj.rne(c->mm, md, 0, md->qfrc_bias);
    for (int i = 0; i < c->mm->nv; i++)
        md->qfrc_smooth[i] = -md->qfrc_bias[i];
    mj.solveM(c->mm, md, md->qacc, md->qfrc_smooth, 1);
}

/* ---- agreement before timing --------------------------------------------------------------- */

static double max_abs(const double *a, int n)
{
    double m = 0.0;
    for (int i = 0; i < n; i++)
        if (fabs(a[i]) > m)
            m = fabs(a[i]);
    return m;
}

/* relative difference of the two Jacobians over NCHECK states (columns mapped), or -1 */
static double check_jacobian(run_ctx *c)
{
    const bench_model *b = c->b;
    int nv = c->nv;
    double err = 0.0;
    if (c->mj_jac_body < 0)
        return -1;
    for (int k = 0; k < NCHECK && k < POOL; k++) {
        run_mbd_jac(c, k);
        run_mj_jac(c, k);
        double e = 0.0, scale = max_abs(c->J, 6 * nv);
        for (int r = 0; r < 3; r++)
            for (int i = 0; i < nv; i++) {
                e = fmax(e, fabs(c->J[r * nv + i] - c->jacr[r * nv + b->mjv[i]]));
                e = fmax(e, fabs(c->J[(3 + r) * nv + i] - c->jacp[r * nv + b->mjv[i]]));
            }
        err = fmax(err, e / (scale > 0.0 ? scale : 1.0));
    }
    return err;
}

typedef struct check_result {
    double err_id, err_inverse, err_M, err_pose, tol;
    int ok;
    char detail[256];
} check_result;

/* Relative errors ||a - b||_inf / ||a||_inf over NCHECK states: libmbd's tau against
 * MuJoCo's mj_rne path and against qfrc_inverse of mj_inverse, and the mass matrices. */
static int check_model(const bench_model *b, run_ctx *c, check_result *r)
{
    int nv = c->nv;
    memset(r, 0, sizeof *r);
    r->tol = b->full_inertia ? 1e-6 : 1e-9;
    double *tau = malloc(sizeof(double) * (size_t)(nv + 1));
    double *M = malloc(sizeof(double) * ((size_t)nv * (size_t)nv + 1));
    double *Mp = malloc(sizeof(double) * ((size_t)nv * (size_t)nv + 1));
    double *tp = malloc(sizeof(double) * (size_t)(nv + 1));
    if (!tau || !M || !Mp || !tp) {
        free(tau);
        free(M);
        free(Mp);
        free(tp);
        return -1;
    }
    for (int k = 0; k < NCHECK && k < POOL; k++) {
        int st = mbd_inverse_dynamics(b->m, c->d, c->q + k * c->nq, c->qd + k * nv,
                                      c->qdd + k * nv, NULL, 0, tau);
        if (st < 0) {
            snprintf(r->detail, sizeof r->detail, "mbd_inverse_dynamics: %s",
                     mbd_last_message());
            break;
        }
        double scale = max_abs(tau, nv), e;
        if (scale == 0.0)
            scale = 1.0;
        run_mj_rne(c, k);
        for (int i = 0; i < nv; i++)
            tp[i] = c->out[b->mjv[i]];
        e = 0.0;
        for (int i = 0; i < nv; i++)
            e = fmax(e, fabs(tp[i] - tau[i]));
        r->err_id = fmax(r->err_id, e / scale);
        run_mj_inverse(c, k);
        e = 0.0;
        for (int i = 0; i < nv; i++)
            e = fmax(e, fabs(c->md->qfrc_inverse[b->mjv[i]] - tau[i]));
        r->err_inverse = fmax(r->err_inverse, e / scale);

        /* body poses (names b<id> or the URDF link names), after mj_inverse's kinematics */
        for (int body = 0; body < b->nbody; body++) {
            char gen[32];
            const char *bn = gen;
            if (b->urdf[0])
                bn = mbd_body_name(b->m, body);
            else
                snprintf(gen, sizeof gen, "b%d", body);
            int j = bn ? mj.name2id(b->mm, mjOBJ_BODY, bn) : -1;
            double R[9], p[3];
            if (j < 0 || mbd_body_pose(b->m, c->d, body, R, p) != MBD_OK)
                continue;
            for (int i = 0; i < 9; i++)
                r->err_pose = fmax(r->err_pose, fabs(R[i] - c->md->xmat[9 * j + i]));
            for (int i = 0; i < 3; i++)
                r->err_pose = fmax(r->err_pose, fabs(p[i] - c->md->xpos[3 * j + i]));
        }

        if (mbd_mass_matrix(b->m, c->d, c->q + k * c->nq, M) < 0) {
            snprintf(r->detail, sizeof r->detail, "mbd_mass_matrix: %s", mbd_last_message());
            break;
        }
        run_mj_M(c, k);
        for (int i = 0; i < nv; i++)
            for (int j = 0; j < nv; j++)
                Mp[i * nv + j] = c->out[b->mjv[i] * nv + b->mjv[j]];
        scale = max_abs(M, nv * nv);
        if (scale == 0.0)
            scale = 1.0;
        e = 0.0;
        for (int i = 0; i < nv * nv; i++)
            e = fmax(e, fabs(Mp[i] - M[i]));
        r->err_M = fmax(r->err_M, e / scale);
    }
    r->ok = !r->detail[0] && r->err_id <= r->tol && r->err_inverse <= r->tol &&
            r->err_M <= r->tol;
    free(tau);
    free(M);
    free(Mp);
    free(tp);
    return 0;
}

/* ---- timing: libmbd and MuJoCo alternately, so a clock change hits both ---------------------- */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Times fa and (if not NULL) fb in ROUNDS alternating rounds; median of the round medians,
 * min and max over all samples. */
static void time_pair(bench_fn fa, bench_fn fb, run_ctx *c, int npool, bench_result *ra,
                      bench_result *rb)
{
    double ma[ROUNDS], mb[ROUNDS];
    memset(ra, 0, sizeof *ra);
    memset(rb, 0, sizeof *rb);
    ra->min_ns = rb->min_ns = INFINITY;
    for (int r = 0; r < ROUNDS; r++) {
        bench_fn f[2] = { fa, fb };
        bench_result *res[2] = { ra, rb };
        double *med[2] = { ma, mb };
        for (int s = 0; s < 2; s++) {
            int w = (r & 1) ? 1 - s : s;   /* alternate which goes first */
            if (!f[w])
                continue;
            bench_result x = bench_run(f[w], c, npool, TARGET_MS, SAMPLES);
            med[w][r] = x.median_ns;
            res[w]->min_ns = fmin(res[w]->min_ns, x.min_ns);
            res[w]->max_ns = fmax(res[w]->max_ns, x.max_ns);
            res[w]->calls_per_sample = x.calls_per_sample;
            res[w]->samples += x.samples;
        }
    }
    qsort(ma, ROUNDS, sizeof ma[0], cmp_double);
    ra->median_ns = ma[ROUNDS / 2];
    if (fb) {
        qsort(mb, ROUNDS, sizeof mb[0], cmp_double);
        rb->median_ns = mb[ROUNDS / 2];
    }
}

/* ---- instruction counts (callgrind) ---------------------------------------------------------- */

static const struct alg_entry {
    const char *name;
    bench_fn fn;
} algs[] = {
    { "mbd_id", run_mbd_id }, { "mj_rne", run_mj_rne }, { "mj_inverse", run_mj_inverse },
    { "mbd_M", run_mbd_M }, { "mj_M", run_mj_M },
    { "mbd_fd", run_mbd_fd }, { "mj_forward", run_mj_forward },
    { "mbd_jac", run_mbd_jac }, { "mj_jac", run_mj_jac },
};

/* callgrind collects only inside this function (--toggle-collect), so model loading and
 * warm-up are not counted; extern and noinline so it keeps its name */
void mjbench_counted_loop(bench_fn fn, void *ctx, long n);
__attribute__((noinline)) void mjbench_counted_loop(bench_fn fn, void *ctx, long n)
{
    int k = 0;
    for (long i = 0; i < n; i++) {
        fn(ctx, k);
        if (++k == POOL)
            k = 0;
    }
}

static int have_valgrind(void)
{
    return system("valgrind --version >/dev/null 2>&1") == 0;
}

/* Instructions per call of alg on model, or -1. */
static double count_instructions(const char *model, const char *alg, long n)
{
    char self[512], out[600], cmd[2048];
    ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
    if (len <= 0)
        return -1;
    self[len] = '\0';
    snprintf(out, sizeof out, "/tmp/mbd_bench_callgrind.%ld.out", (long)getpid());
    snprintf(cmd, sizeof cmd,
             "valgrind --tool=callgrind --callgrind-out-file='%s' "
             "--toggle-collect='mjbench_counted_loop*' '%s' --count %s %s %ld "
             ">/dev/null 2>&1",
             out, self, model, alg, n);
    if (system(cmd) != 0) {
        remove(out);
        return -1;
    }
    size_t flen;
    char *s = read_file(out, &flen);
    remove(out);
    if (!s)
        return -1;
    double total = -1;
    const char *p = strstr(s, "\nsummary:");
    if (!p)
        p = strstr(s, "\ntotals:");
    if (p)
        total = strtod(strchr(p, ':') + 1, NULL);
    free(s);
    return total >= 0 ? total / (double)n : -1;
}

/* ---- the model list ------------------------------------------------------------------------ */

static int build_chain_free(mbd_joint_type root, mbd_model **out)
{
    /* the 30-body chain with its first joint made floating or free: identical links */
    mbd_model *chain = NULL;
    *out = NULL;
    int st = models_chain(30, MBD_JOINT_REVOLUTE, &chain);
    if (st < 0)
        return st;
    mbd_model *m = mbd_model_create();
    if (!m) {
        mbd_model_free(chain);
        return MBD_ERR_NOMEM;
    }
    double g[3];
    mbd_model_gravity(chain, g);
    mbd_model_set_gravity(m, g);
    for (int b = 0; b < mbd_model_body_count(chain) && st >= 0; b++) {
        mbd_body_def d;
        st = mbd_body_def_get(chain, b, &d);
        if (b == 0) {   /* a floating base needs no placement; MuJoCo's free joint none */
            d.joint = root;
            memset(d.pos, 0, sizeof d.pos);
            memset(d.tait_bryan, 0, sizeof d.tait_bryan);
        }
        if (st >= 0)
            st = mbd_model_add_body(m, &d, NULL);
    }
    if (st >= 0)
        st = mbd_model_finalize(m);
    mbd_model_free(chain);
    if (st < 0) {
        mbd_model_free(m);
        return st;
    }
    *out = m;
    return MBD_OK;
}

static const char *urdf_files[] = {
    "double_pendulum", "ur5_robot", "kinova", "panda", "solo12", "hyq_no_sensors",
};

#define TREE_MASK ((1 << MBD_JOINT_REVOLUTE) | (1 << MBD_JOINT_PRISMATIC) | \
                   (1 << MBD_JOINT_SPHERICAL))

enum { N_CAPI = 8 };
static const char *capi_names[N_CAPI] = {
    "hdrive", "arm7", "chain30", "chain30_free", "chain30_quat", "tree10", "tree100",
    "tree1000",
};

static int model_count(void)
{
    return N_CAPI + (int)(sizeof urdf_files / sizeof urdf_files[0]);
}

/* Builds model number i into b (b->m NULL and b->why set on failure). */
static void build_model(int i, bench_model *b)
{
    memset(b, 0, sizeof *b);
    int st = 0;
    if (i < N_CAPI) {
        snprintf(b->name, sizeof b->name, "%s", capi_names[i]);
        hdrive_params hp;
        switch (i) {
        case 0:
            hdrive_default_params(&hp);
            st = hdrive_build_model(&hp, &b->m);
            break;
        case 1: st = models_arm7(&b->m); break;
        case 2: st = models_chain(30, MBD_JOINT_REVOLUTE, &b->m); break;
        case 3: st = build_chain_free(MBD_JOINT_FLOATING, &b->m); break;
        case 4: st = build_chain_free(MBD_JOINT_FREE, &b->m); break;
        case 5: st = models_random_tree(10, 11u, TREE_MASK, 0, &b->m); break;
        case 6: st = models_random_tree(100, 12u, TREE_MASK, 0, &b->m); break;
        default: st = models_random_tree(1000, 13u, TREE_MASK, 0, &b->m); break;
        }
    } else {
        const char *f = urdf_files[i - N_CAPI];
        snprintf(b->name, sizeof b->name, "%s", f);
        const char *dir = getenv("MBD_MODELS");
        snprintf(b->urdf, sizeof b->urdf, "%s/%s.urdf", dir && dir[0] ? dir : "tests/models",
                 f);
        if (access(b->urdf, R_OK) != 0) {
            snprintf(b->why, sizeof b->why, "%s not found", b->urdf);
            return;
        }
        size_t len;
        char *text = read_file(b->urdf, &len);
        if (!text || (b->balanced = balance_urdf_inertias(&text)) < 0) {
            snprintf(b->why, sizeof b->why, "cannot read %s", b->urdf);
            free(text);
            return;
        }
        /* MuJoCo's model has every <mimic> joint as a DOF of its own */
        mbd_urdf_options o = mbd_urdf_default_options();
        o.no_mimic = 1;
        st = mbd_urdf_load_string(text, strlen(text), &o, &b->m);
        b->urdf_text = text;
    }
    if (st < 0 || !b->m) {
        snprintf(b->why, sizeof b->why, "libmbd could not build it: %s (%s)",
                 mbd_status_name(st), mbd_last_message());
        mbd_model_free(b->m);
        b->m = NULL;
    }
}

/* ---- the child under callgrind: ALG on MODEL, N times ---------------------------------------- */

static int count_main(const char *model, const char *alg, long n)
{
    bench_fn fn = NULL;
    for (size_t i = 0; i < sizeof algs / sizeof algs[0]; i++)
        if (strcmp(algs[i].name, alg) == 0)
            fn = algs[i].fn;
    int idx = -1;
    for (int i = 0; i < model_count(); i++)
        if (strcmp(i < N_CAPI ? capi_names[i] : urdf_files[i - N_CAPI], model) == 0)
            idx = i;
    if (!fn || idx < 0 || mj_load() != 0)
        return 2;
    bench_model b;
    run_ctx c;
    build_model(idx, &b);
    if (!b.m || make_mujoco(&b) != 0 || ctx_init(&c, &b) != 0)
        return 1;
    mjbench_counted_loop(fn, &c, 0);
    for (int k = 0; k < 2 * POOL; k++)   /* warm up: lazy binding, first-touch */
        fn(&c, k % POOL);
    mjbench_counted_loop(fn, &c, n);
    ctx_free(&c);
    bench_model_free(&b);
    return 0;
}

/* ---- the comparison ------------------------------------------------------------------------- */

static FILE *csv;

static void emit(const bench_model *b, const char *alg, const bench_result *rm,
                 const bench_result *rj, double im, double ij, const check_result *chk)
{
    char mbd_s[64] = "-", mj_s[64] = "-", ratio[32] = "-", ins[64] = "";
    if (rm)
        snprintf(mbd_s, sizeof mbd_s, "%.0f (%.0f-%.0f)", rm->median_ns, rm->min_ns,
                 rm->max_ns);
    if (rj)
        snprintf(mj_s, sizeof mj_s, "%.0f (%.0f-%.0f)", rj->median_ns, rj->min_ns,
                 rj->max_ns);
    if (rm && rj)
        snprintf(ratio, sizeof ratio, "%.2f", rj->median_ns / rm->median_ns);
    if (im > 0 && ij > 0)
        snprintf(ins, sizeof ins, "%.0f, %.0f (%.2f)", im, ij, ij / im);
    else if (ij > 0)
        snprintf(ins, sizeof ins, "-, %.0f", ij);
    printf("%-16s %5d %5d %-15s %22s %22s %7s  %s\n", b->name, b->nbody, b->nv, alg, mbd_s,
           mj_s, ratio, ins);
    if (!csv)
        return;
    char key[64];   /* the label without indentation, spaces and '+' as '_' */
    size_t n = 0;
    for (const char *a = alg; *a && n + 1 < sizeof key; a++)
        if (*a != ' ' || n > 0)
            key[n++] = (*a == ' ' || *a == '+') ? '_' : *a;
    key[n] = '\0';
    fprintf(csv, "%s,%s,%d,%d,%s,", b->name, b->mj_source, b->nbody, b->nv, key);
    if (rm)
        fprintf(csv, "%.1f,%.1f,%.1f,", rm->median_ns, rm->min_ns, rm->max_ns);
    else
        fprintf(csv, ",,,");
    if (rj)
        fprintf(csv, "%.1f,%.1f,%.1f,", rj->median_ns, rj->min_ns, rj->max_ns);
    else
        fprintf(csv, ",,,");
    if (rm && rj)
        fprintf(csv, "%.3f,", rj->median_ns / rm->median_ns);
    else
        fprintf(csv, ",");
    if (im > 0)
        fprintf(csv, "%.0f", im);
    fprintf(csv, ",");
    if (ij > 0)
        fprintf(csv, "%.0f", ij);
    fprintf(csv, ",%.2e,%.2e,%.2e,%.0e\n", chk->err_id, chk->err_inverse, chk->err_M,
            chk->tol);
}

/* models whose instructions are counted (callgrind is slow: a few small ones) */
static int counted(const char *name)
{
    return strcmp(name, "hdrive") == 0 || strcmp(name, "chain30") == 0 ||
           strcmp(name, "arm7") == 0;
}

static void compare(int idx, int valgrind)
{
    bench_model b;
    build_model(idx, &b);
    if (b.m)
        make_mujoco(&b);   /* sets b.why on failure */
    if (b.why[0]) {
        printf("%-16s skipped: %s\n", b.name, b.why);
        bench_model_free(&b);
        return;
    }
    run_ctx c;
    if (ctx_init(&c, &b) != 0) {
        printf("%-16s skipped: out of memory\n", b.name);
        bench_model_free(&b);
        return;
    }
    check_result chk;
    mj_warning_text[0] = '\0';
    check_model(&b, &c, &chk);
    printf("%-16s check (%s, tol %.0e%s): tau %.1e, qfrc_inverse %.1e, M %.1e, poses %.1e: %s%s%s\n",
           b.name, b.mj_source, chk.tol, b.full_inertia ? ", full inertias" : "", chk.err_id,
           chk.err_inverse, chk.err_M, chk.err_pose, chk.ok ? "agree" : chk.detail[0] ? "FAILED" : "DISAGREE",
           chk.detail[0] ? " " : "", chk.detail);
    if (mj_warning_text[0])
        printf("%-16s MuJoCo warning: %s\n", b.name, mj_warning_text);
    if (b.balanced)
        printf("%-16s %d inertias with A + B < C, which MuJoCo refuses: both engines read them "
               "balanced (mean principal moment, as MuJoCo's balanceinertia)\n", b.name,
               b.balanced);
    if (!chk.ok) {
        printf("%-16s no speed reported: %s\n", b.name,
               chk.detail[0] ? "libmbd failed" : "the engines disagree");
        if (csv)
            fprintf(csv, "%s,%s,%d,%d,disagree,,,,,,,,,,%.2e,%.2e,%.2e,%.0e\n", b.name,
                    b.mj_source, b.nbody, b.nv, chk.err_id, chk.err_inverse, chk.err_M,
                    chk.tol);
        ctx_free(&c);
        bench_model_free(&b);
        return;
    }
    int cnt = valgrind && counted(b.name);
    long ncalls = 2000;
    bench_result rm, rj, rx, unused;
    double im = -1, ij = -1;

    time_pair(run_mbd_id, run_mj_rne, &c, POOL, &rm, &rj);
    if (cnt) {
        im = count_instructions(b.name, "mbd_id", ncalls);
        ij = count_instructions(b.name, "mj_rne", ncalls);
    }
    emit(&b, "inverse_dyn", &rm, &rj, im, ij, &chk);
    time_pair(run_mj_inverse, NULL, &c, POOL, &rx, &unused);
    ij = cnt ? count_instructions(b.name, "mj_inverse", ncalls) : -1;
    emit(&b, "  mj_inverse", &rm, &rx, im, ij, &chk);

    time_pair(run_mbd_M, run_mj_M, &c, POOL, &rm, &rj);
    im = ij = -1;
    if (cnt) {
        im = count_instructions(b.name, "mbd_M", ncalls);
        ij = count_instructions(b.name, "mj_M", ncalls);
    }
    emit(&b, "mass_matrix", &rm, &rj, im, ij, &chk);
    run_mj_M(&c, 0);   /* kinematics of state 0 for CRB alone */
    time_pair(run_mj_crb_only, NULL, &c, 1, &rx, &unused);
    emit(&b, "  crb+fullM only", NULL, &rx, -1, -1, &chk);

    /* forward dynamics: the same accelerations first (state 0, tau = 0), then the times */
    run_mj_forward(&c, 0);
    double fd_err = 0.0, fd_scale = 0.0;
    int fd_rc = mbd_forward_dynamics(b.m, c.d, c.q, c.qd, c.zero, NULL, 0, c.out);
    for (int i = 0; i < c.nv; i++) {
        fd_err = fmax(fd_err, fabs(c.out[i] - c.md->qacc[b.mjv[i]]));
        fd_scale = fmax(fd_scale, fabs(c.out[i]));
    }
    if (fd_rc < 0 || !(fd_err <= chk.tol * fd_scale)) {
        printf("%-16s forward_dyn: no speed reported: qdd differs by %.1e relative (status %d)\n",
               b.name, fd_scale > 0 ? fd_err / fd_scale : fd_err, fd_rc);
    } else {
        time_pair(run_mbd_fd, run_mj_forward, &c, POOL, &rm, &rj);
        emit(&b, "forward_dyn", &rm, &rj, -1, -1, &chk);
        /* the minimal path must give the same accelerations before it is timed */
        run_mj_forward_min(&c, 0);
        mbd_forward_dynamics(b.m, c.d, c.q, c.qd, c.zero, NULL, 0, c.out);   /* state 0 again */
        double min_err = 0.0;
        for (int i = 0; i < c.nv; i++)
            min_err = fmax(min_err, fabs(c.out[i] - c.md->qacc[b.mjv[i]]));
        if (!(min_err <= chk.tol * fd_scale)) {
            printf("%-16s forward_dyn minimal: no speed reported: qdd differs by %.1e\n",
                   b.name, fd_scale > 0 ? min_err / fd_scale : min_err);
        } else {
            time_pair(run_mbd_fd, run_mj_forward_min, &c, POOL, &rm, &rj);
            emit(&b, "  mj minimal fwd", &rm, &rj, -1, -1, &chk);
        }
    }

    /* the last body's Jacobian: the same matrix first, then the times */
    double jac_err = check_jacobian(&c);
    if (jac_err < 0) {
        printf("%-16s jacobian: skipped (MuJoCo has no body named like libmbd's last)\n", b.name);
    } else if (!(jac_err <= chk.tol)) {
        printf("%-16s jacobian: no speed reported: J differs by %.1e relative\n", b.name,
               jac_err);
    } else {
        time_pair(run_mbd_jac, run_mj_jac, &c, POOL, &rm, &rj);
        im = ij = -1;
        if (cnt) {
            im = count_instructions(b.name, "mbd_jac", ncalls);
            ij = count_instructions(b.name, "mj_jac", ncalls);
        }
        emit(&b, "jacobian", &rm, &rj, im, ij, &chk);
        printf("%-16s jacobian check: J of body %d's origin against mj_jac: %.1e relative\n",
               b.name, c.jac_body, jac_err);
    }
    fflush(stdout);
    ctx_free(&c);
    bench_model_free(&b);
}

int main(int argc, char **argv)
{
    if (argc == 5 && strcmp(argv[1], "--count") == 0)
        return count_main(argv[2], argv[3], atol(argv[4]));
    if (mj_load() != 0)
        return 0;
    int valgrind = have_valgrind() && !getenv("MBD_BENCH_NO_VALGRIND");
    double t0 = bench_now_ns();
    printf("libmbd vs MuJoCo %d (same process, same models; ns per call: median (min-max))\n",
           mj.version());
    printf("MuJoCo paths: inverse_dyn = copy q,qd,qdd + mj_kinematics + mj_comPos + "
           "mj_comVel + mj_rne(flg_acc=1);\n"
           "  mj_inverse = copy + mj_inverse (also CRB, factorisation, sensors); "
           "mass_matrix = copy q + mj_kinematics + mj_comPos + mj_crb + mj_fullM;\n"
           "  forward_dyn = libmbd ABA (tau = 0) against copy q,qd + mj_forward (checked to agree first);\n"
           "  mj minimal fwd = the same ABA against copy q,qd + mj_kinematics + mj_comPos + mj_crb +\n"
           "  mj_factorM + mj_comVel + mj_rne(flg_acc=0) + mj_solveM (checked to agree first)\n"
           "  jacobian = mbd_point_jacobian (last body's origin, world axes) against copy q +\n"
           "  mj_kinematics + mj_comPos + mj_jac (checked to agree first)\n");
    printf("instructions per call (callgrind, %d calls): %s\n\n", 2000,
           valgrind ? "libmbd, MuJoCo (MuJoCo/libmbd)" : "valgrind not found, not counted");
    printf("%-16s %5s %5s %-15s %22s %22s %7s  %s\n", "model", "bodies", "nv", "algorithm",
           "libmbd ns", "MuJoCo ns", "MJ/mbd", valgrind ? "instructions" : "");

    char path[600];
    snprintf(path, sizeof path, "%s/bench", build_dir());
    csv = bench_csv_open("mujoco.csv");
    if (csv)
        fprintf(csv, "model,mujoco_source,bodies,nv,algorithm,libmbd_median_ns,libmbd_min_ns,"
                     "libmbd_max_ns,mujoco_median_ns,mujoco_min_ns,mujoco_max_ns,"
                     "ratio_mujoco_over_libmbd,libmbd_instructions,mujoco_instructions,"
                     "rel_err_tau,rel_err_qfrc_inverse,rel_err_M,tolerance\n");
    for (int i = 0; i < model_count(); i++)
        compare(i, valgrind);
    if (csv && bench_csv_close(csv, "mujoco.csv") == 0)
        printf("\nresults written to %s/mujoco.csv", path);
    printf(" (%.1f s)\n", 1e-9 * (bench_now_ns() - t0));
    return 0;
}

#endif
