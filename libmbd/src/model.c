/* model.c - building a model: bodies added in topological order, checked one by one,
 * then finalised into the read-only form the algorithms use. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"
#include "mimic.h"

static const int joint_nv[] = { 0, 1, 1, 1, 3, 6, 6 };   /* by mbd_joint_type */
static const int joint_nq[] = { 0, 1, 1, 1, 3, 6, 7 };

mbd_body_def mbd_body_default(void)
{
    mbd_body_def d;
    memset(&d, 0, sizeof d);
    d.parent = MBD_WORLD;
    d.joint = MBD_JOINT_FIXED;
    d.axis[2] = 1.0;
    d.mimic_body = -1;
    d.mimic_multiplier = 1.0;
    return d;
}

/* 1 if this build computes as written: -fassociative-math (no macro announces it) turns
 * (x + 1.5 * 2^52) - 1.5 * 2^52, the sine's rounding to an integer, back into x. (Where
 * doubles are evaluated in extended precision the sines use nearbyint instead.) */
static int ieee_arithmetic(void)
{
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
    volatile double x = 0.7;
    double y = x;
    return (y + MBD__ROUND_SHIFT) - MBD__ROUND_SHIFT == 1.0;
#else
    return 1;
#endif
}

mbd_model *mbd_model_create(void)
{
    if (!ieee_arithmetic()) {
        mbd__fail(MBD_ERR_MISUSE, "mbd_model_create: libmbd was compiled with "
                  "-fassociative-math, which breaks its sines and NaN checks: rebuild it "
                  "without (and without -ffast-math)");
        return NULL;
    }
    mbd_model *m = mbd__calloc(1, sizeof *m);
    if (!m) {
        mbd__fail(MBD_ERR_NOMEM, "mbd_model_create: out of memory");
        return NULL;
    }
    m->gravity[2] = -9.81;
    return m;
}

void mbd_model_free(mbd_model *m)
{
    if (!m)
        return;
    for (int i = 0; i < m->nbody; i++) {
        mbd__free((char *)m->def[i].name);
        mbd__free((char *)m->def[i].joint_name);
    }
    if (m->dof_name)
        for (int i = 0; i < m->nv; i++)
            mbd__free(m->dof_name[i]);
    if (m->q_name)
        for (int i = 0; i < m->nq; i++)
            mbd__free(m->q_name[i]);
    mbd__free(m->dof_name);
    mbd__free(m->q_name);
    mbd__free(m->body);
    mbd__free(m->def);
    mbd__free(m->name_slot);
    mbd__free(m->warnings);
    /* forward dynamics (aba.c, mass_factor.c) */
    mbd__free(m->dof_parent);
    mbd__free(m->armature);
    mbd__free(m->dof_row);
    mbd__free(m->motion_slot);
    mbd__free(m->tree_E);
    mbd__free(m->tree_rot4);
    mbd__free(m->inertia4);
    mbd__free(m->inertia);
    mbd__free(m->angle_q);
    mbd__mimic_free(m->mimic);
    mbd__frames_free(m->frames);
    mbd__free(m);
}

static int check_building(const mbd_model *m, const char *fn)
{
    if (!m)
        return mbd__fail(MBD_ERR_NULL, "%s: model is NULL", fn);
    if (m->finalized)
        return mbd__fail(MBD_ERR_MISUSE, "%s: the model is finalised and can no longer change", fn);
    return MBD_OK;
}

int mbd_model_set_gravity(mbd_model *m, const double g[3])
{
    int rc = check_building(m, "mbd_model_set_gravity");
    if (rc)
        return rc;
    if (!g)
        return mbd__fail(MBD_ERR_NULL, "mbd_model_set_gravity: gravity is NULL");
    if (mbd__find_nonfinite(g, 3) >= 0)
        return mbd__fail(MBD_ERR_NONFINITE, "mbd_model_set_gravity: non-finite gravity");
    memcpy(m->gravity, g, sizeof m->gravity);
    return MBD_OK;
}

int mbd_model_set_strict(mbd_model *m, int strict)
{
    int rc = check_building(m, "mbd_model_set_strict");
    if (rc)
        return rc;
    if (m->nbody > 0)
        return mbd__fail(MBD_ERR_MISUSE, "mbd_model_set_strict: set strict mode before adding bodies");
    m->strict = strict != 0;
    return MBD_OK;
}

int mbd__model_warn(mbd_model *m, const char *fmt, ...)
{
    char text[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    size_t n = strlen(text);
    char *w = mbd__realloc(m->warnings, m->warnings_len + n + 2);
    if (!w)
        return mbd__fail(MBD_ERR_NOMEM, "out of memory recording a warning");
    memcpy(w + m->warnings_len, text, n);
    w[m->warnings_len + n] = '\n';
    w[m->warnings_len + n + 1] = '\0';
    m->warnings = w;
    m->warnings_len += n + 1;
    m->warning_count++;
    return mbd__fail(MBD_WARNING, "%s", text);
}

/* ---- body names: an open-addressing hash table of body indices, so that building n
 * bodies (each name checked for uniqueness) is O(n), not O(n^2) ---- */

static size_t name_hash(const char *s)
{
    uint64_t h = 1469598103934665603u;   /* FNV-1a */
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 1099511628211u;
    return (size_t)h;
}

static void name_insert(int *slot, size_t cap, const char *name, int i)
{
    size_t k = name_hash(name) & (cap - 1);
    while (slot[k] >= 0)
        k = (k + 1) & (cap - 1);
    slot[k] = i;
}

/* room for n names at a load of at most one half */
static int name_reserve(mbd_model *m, int n)
{
    size_t cap = m->name_cap ? m->name_cap : 64;
    while (cap < 2 * (size_t)n)
        cap *= 2;
    if (cap == m->name_cap)
        return MBD_OK;
    int *slot = mbd__alloc(cap * sizeof *slot);
    if (!slot)
        return MBD_ERR_NOMEM;
    for (size_t k = 0; k < cap; k++)
        slot[k] = -1;
    for (int i = 0; i < m->nbody; i++)
        name_insert(slot, cap, m->def[i].name, i);
    mbd__free(m->name_slot);
    m->name_slot = slot;
    m->name_cap = cap;
    return MBD_OK;
}

/* E_T of the placement: the transpose of the rotation by the definition's Tait-Bryan angles */
static void placement_rotation(const mbd_body_def *d, double E[9])
{
    double R[9];
    mbd_rotation_from_tait_bryan(R, d->tait_bryan);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            E[3 * i + j] = R[3 * j + i];
}

/* How the rotation E turns (MBD__TURN_*), read off its entries: about e_j alone when row and
 * column j are e_j exactly, as they come out of a single nonzero Tait-Bryan angle. */
static int placement_turn(const double E[9])
{
    int fixed[3];   /* e_j stays put: row and column j are e_j */
    for (int j = 0; j < 3; j++) {
        int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
        fixed[j] = E[3 * j + j] == 1.0 && E[3 * j + j1] == 0.0 && E[3 * j + j2] == 0.0 &&
                   E[3 * j1 + j] == 0.0 && E[3 * j2 + j] == 0.0;
    }
    if (fixed[0] && fixed[1] && fixed[2])
        return MBD__TURN_NONE;
    for (int j = 0; j < 3; j++)
        if (fixed[j])
            return MBD__TURN_X + j;
    return MBD__TURN_GENERAL;
}

/* every number of the definition, for one finiteness check */
static int def_nonfinite(const mbd_body_def *d, const char **field)
{
    struct { const double *x; int n; const char *name; } f[] = {
        { d->axis, 3, "axis" }, { &d->pitch, 1, "pitch" }, { d->pos, 3, "pos" },
        { d->tait_bryan, 3, "tait_bryan" }, { &d->mass, 1, "mass" }, { d->com, 3, "com" },
        { d->inertia, 9, "inertia" },
    };
    for (size_t i = 0; i < sizeof f / sizeof f[0]; i++)
        if (mbd__find_nonfinite(f[i].x, f[i].n) >= 0) {
            *field = f[i].name;
            return 1;
        }
    if (d->has_limits) {
        double lim[4] = { d->lower, d->upper, d->effort, d->velocity };
        for (int i = 0; i < 4; i++)   /* unbounded limits may be infinite, never NaN */
            if (isnan(lim[i])) {
                *field = "limits";
                return 1;
            }
    }
    if (isnan(d->damping) || isnan(d->friction)) {
        *field = "damping/friction";
        return 1;
    }
    if (!isfinite(d->armature)) {
        *field = "armature";
        return 1;
    }
    return 0;
}

int mbd_model_add_body(mbd_model *m, const mbd_body_def *d, int *id)
{
    int rc = check_building(m, "mbd_model_add_body");
    if (rc)
        return rc;
    if (!d)
        return mbd__fail(MBD_ERR_NULL, "mbd_model_add_body: definition is NULL");

    /* the name first: every later message names the body */
    char defname[32];
    snprintf(defname, sizeof defname, "body%d", m->nbody);
    const char *name = d->name ? d->name : defname;
    if (!name[0])
        return mbd__fail(MBD_ERR_ARGUMENT, "mbd_model_add_body: empty body name");
    if (mbd_model_find_body(m, name) >= 0)
        return mbd__fail(MBD_ERR_ARGUMENT, "body '%s': a body of that name exists already", name);
    if (d->parent < MBD_WORLD || d->parent >= m->nbody)
        return mbd__fail(MBD_ERR_ARGUMENT,
                         "body '%s': parent %d is neither MBD_WORLD nor a body added before (0..%d)",
                         name, d->parent, m->nbody - 1);
    if ((int)d->joint < MBD_JOINT_FIXED || (int)d->joint > MBD_JOINT_FREE)
        return mbd__fail(MBD_ERR_ARGUMENT, "body '%s': unknown joint type %d", name, (int)d->joint);
    const char *field;
    if (def_nonfinite(d, &field))
        return mbd__fail(MBD_ERR_NONFINITE, "body '%s': non-finite %s", name, field);
    if ((rc = mbd__mimic_check_def(m, name, d)) != MBD_OK)
        return rc;
    if (d->armature < 0.0)
        return mbd__fail(MBD_ERR_ARGUMENT, "body '%s': negative armature %g", name, d->armature);

    mbd_body b;
    memset(&b, 0, sizeof b);
    b.parent = d->parent;
    b.type = (unsigned char)d->joint;
    b.nq = (unsigned char)joint_nq[d->joint];
    b.nv = (unsigned char)joint_nv[d->joint];
    b.lead = d->joint == MBD_JOINT_HELICAL ? d->pitch : d->joint == MBD_JOINT_PRISMATIC ? 1.0 : 0.0;
    b.turns = d->joint == MBD_JOINT_REVOLUTE || d->joint == MBD_JOINT_HELICAL;
    if (b.nv == 1) {
        /* normalised through its largest component, so that no length overflows */
        double amax = fmax(fabs(d->axis[0]), fmax(fabs(d->axis[1]), fabs(d->axis[2])));
        double sc[3] = { 0.0, 0.0, 0.0 };
        for (int k = 0; amax > 0.0 && k < 3; k++)
            sc[k] = d->axis[k] / amax;
        double sn = sqrt(mbd__dot3(sc, sc));
        if (!(amax * sn > 1e-12))
            return mbd__fail(MBD_ERR_ARGUMENT, "body '%s': joint axis is zero", name);
        for (int k = 0; k < 3; k++)
            b.axis[k] = sc[k] / sn;
    }
    b.axis_k = -1;
    for (int k = 0; k < 3 && (d->joint == MBD_JOINT_REVOLUTE || d->joint == MBD_JOINT_PRISMATIC); k++)
        if (b.axis[(k + 1) % 3] == 0.0 && b.axis[(k + 2) % 3] == 0.0)
            b.axis_k = (signed char)k;   /* the axis is then exactly +-e_k */

    /* the inertia test's length scale: the largest joint offset or body extent so far */
    double length = fmax(m->length_scale, fmax(sqrt(mbd__dot3(d->pos, d->pos)),
                                               mbd__body_extent(d->mass, d->com, d->inertia)));
    char warning[512];
    double inertia[9];
    int irc = mbd__check_inertia(name, d->mass, d->inertia, length, m->strict, inertia, warning,
                                 sizeof warning);
    if (irc < 0)
        return irc;

    /* the placement, as a transform parent -> joint frame (its rotation is stored when the
       model is finalised, placement_rotation) */
    double E[9];
    placement_rotation(d, E);
    memcpy(b.tree_r, d->pos, sizeof d->pos);   /* lane 3 stays zero */
    b.tree_rotates = placement_turn(E);

    if (name_reserve(m, m->nbody + 1) != MBD_OK)
        return mbd__fail(MBD_ERR_NOMEM, "body '%s': out of memory", name);
    char *bname = mbd__strdup(name);
    char *jname = mbd__strdup(d->joint_name ? d->joint_name : name);
    if (m->nbody == m->capacity) {
        /* the user's definitions live apart from the bodies the recursions stream over */
        int cap = m->capacity ? 2 * m->capacity : 16;
        mbd_body *nb = mbd__realloc(m->body, (size_t)cap * sizeof *nb);
        if (nb)
            m->body = nb;
        mbd_body_def *nd = nb ? mbd__realloc(m->def, (size_t)cap * sizeof *nd) : NULL;
        if (nd) {
            m->def = nd;
            m->capacity = cap;
        }
    }
    if (!bname || !jname || m->nbody == m->capacity ||
        (irc == MBD_WARNING && mbd__model_warn(m, "%s", warning) != MBD_WARNING)) {
        mbd__free(bname);
        mbd__free(jname);
        return mbd__fail(MBD_ERR_NOMEM, "body '%s': out of memory", name);
    }
    mbd_body_def *def = &m->def[m->nbody];
    *def = *d;
    def->name = bname;
    def->joint_name = jname;
    memcpy(def->inertia, inertia, sizeof def->inertia);   /* repaired, with a warning */
    m->length_scale = length;
    memcpy(def->axis, b.nv == 1 ? b.axis : d->axis, sizeof def->axis);
    m->body[m->nbody] = b;
    name_insert(m->name_slot, m->name_cap, bname, m->nbody);
    if (id)
        *id = m->nbody;
    m->nbody++;
    if (irc == MBD_WARNING)
        return mbd__fail(MBD_WARNING, "%s", warning);
    return MBD_OK;
}

static char *dof_name(const char *joint, const char *suffix)
{
    size_t n = strlen(joint), k = suffix ? strlen(suffix) : 0;
    char *s = mbd__alloc(n + k + 2);
    if (!s)
        return NULL;
    memcpy(s, joint, n);
    if (suffix) {
        s[n] = '.';
        memcpy(s + n + 1, suffix, k + 1);
    } else {
        s[n] = '\0';
    }
    return s;
}

/* A body's v and a are live from its own step to its last child's; slots are handed out in
 * body order and taken back when the last reader is done (a chain needs two). The body's
 * slot is taken before its parent's is given back: the step reads one and writes the other. */
static int assign_motion_slots(mbd_model *m)
{
    int n = m->nbody, *last = mbd__calloc((size_t)n, sizeof *last),
        *free_slots = mbd__calloc((size_t)n, sizeof *free_slots);
    mbd__free(m->motion_slot);
    m->motion_slot = mbd__calloc((size_t)n, sizeof *m->motion_slot);
    if (!last || !free_slots || !m->motion_slot) {
        mbd__free(last);
        mbd__free(free_slots);
        return MBD_ERR_NOMEM;
    }
    for (int i = 0; i < n; i++) {
        last[i] = i;
        if (m->body[i].parent >= 0)
            last[m->body[i].parent] = i;   /* bodies are in topological order */
    }
    int nfree = 0, nslot = 0;
    for (int i = 0; i < n; i++) {
        int p = m->body[i].parent, s = nfree ? free_slots[--nfree] : nslot++;
        m->motion_slot[i][0] = s;
        m->motion_slot[i][1] = p >= 0 ? m->motion_slot[p][0] : -1;
        if (p >= 0 && last[p] == i)
            free_slots[nfree++] = m->motion_slot[p][0];
        if (last[i] == i)
            free_slots[nfree++] = s;
    }
    m->nslot = nslot;
    mbd__free(last);
    mbd__free(free_slots);
    return MBD_OK;
}

/* The placements' rotations and the spatial inertias in arrays apart from the bodies (which
 * point into the first), and both again in the vector kernels' layouts */
static int store_placements_and_inertias(mbd_model *m)
{
    mbd__free(m->tree_E);
    mbd__free(m->tree_rot4);
    mbd__free(m->inertia);
    mbd__free(m->inertia4);
    m->tree_E = mbd__calloc((size_t)m->nbody, sizeof *m->tree_E);
    m->tree_rot4 = mbd__calloc((size_t)m->nbody, sizeof *m->tree_rot4);
    m->inertia = mbd__calloc((size_t)m->nbody, sizeof *m->inertia);
    m->inertia4 = mbd__calloc((size_t)m->nbody, sizeof *m->inertia4);
    if (!m->tree_E || !m->tree_rot4 || !m->inertia || !m->inertia4)
        return MBD_ERR_NOMEM;
    for (int i = 0; i < m->nbody; i++) {
        mbd_body *b = &m->body[i];
        const mbd_body_def *d = &m->def[i];
        mbd__spatial_inertia(&m->inertia[i], d->mass, d->com, d->inertia);
        placement_rotation(d, m->tree_E[i]);
        b->tree_E = m->tree_E[i];
        mbd__rot4_set(&m->tree_rot4[i], b->tree_E);
        mbd__inertia4_set(&m->inertia4[i], &m->inertia[i]);
    }
    return MBD_OK;
}

/* The coordinates that are joint angles (revolute and helical joints, and the Tait-Bryan
 * angles of spherical and floating ones), in order, padded to a multiple of four */
static int list_joint_angles(mbd_model *m, int nq)
{
    int n = 0;
    mbd__free(m->angle_q);
    m->angle_q = mbd__calloc((size_t)nq + 4, sizeof *m->angle_q);
    if (!m->angle_q)
        return MBD_ERR_NOMEM;
    for (int i = 0; i < m->nbody; i++) {
        mbd_body *b = &m->body[i];
        int first = b->type == MBD_JOINT_FLOATING ? 3 : 0;
        int count = b->type == MBD_JOINT_REVOLUTE || b->type == MBD_JOINT_HELICAL ? 1
                  : b->type == MBD_JOINT_SPHERICAL || b->type == MBD_JOINT_FLOATING ? 3 : 0;
        b->angle = n;
        for (int k = 0; k < count; k++)
            m->angle_q[n++] = b->qadr + first + k;
    }
    m->nangle = n;
    while (m->nangle % 4)
        m->angle_q[m->nangle++] = m->angle_q[n - 1];
    return MBD_OK;
}

int mbd_model_finalize(mbd_model *m)
{
    int rc = check_building(m, "mbd_model_finalize");
    if (rc)
        return rc;
    if (m->nbody == 0)
        return mbd__fail(MBD_ERR_ARGUMENT, "mbd_model_finalize: the model has no bodies");
    if ((rc = mbd__mimic_check(m)) != MBD_OK)
        return rc;
    int nq = 0, nv = 0, maxnv = 0;
    for (int i = 0; i < m->nbody; i++) {
        mbd_body *b = &m->body[i];
        b->qadr = nq;
        b->vadr = nv;
        nq += b->nq;
        nv += b->nv;
        maxnv = b->nv > maxnv ? b->nv : maxnv;
    }
    /* forward dynamics (aba.c, mass_factor.c): each DOF's parent DOF, skipping fixed joints,
       and where its row of ancestors starts in the tree-sparse mass matrix */
    mbd__free(m->dof_parent);
    mbd__free(m->dof_row);
    mbd__free(m->armature);
    m->armature = NULL;
    m->dof_parent = mbd__calloc((size_t)(nv ? nv : 1), sizeof *m->dof_parent);
    m->dof_row = mbd__calloc((size_t)nv + 1, sizeof *m->dof_row);
    int *last_dof = mbd__calloc((size_t)m->nbody, sizeof *last_dof);
    if (!m->dof_parent || !m->dof_row || !last_dof) {
        mbd__free(last_dof);
        return mbd__fail(MBD_ERR_NOMEM, "mbd_model_finalize: out of memory");
    }
    for (int i = 0; i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        int up = b->parent >= 0 ? last_dof[b->parent] : -1;
        for (int k = 0; k < b->nv; k++)
            m->dof_parent[b->vadr + k] = k ? b->vadr + k - 1 : up;
        last_dof[i] = b->nv ? b->vadr + b->nv - 1 : up;
    }
    mbd__free(last_dof);
    for (int k = 0; k < nv; k++) {
        int p = m->dof_parent[k];
        m->dof_row[k + 1] = m->dof_row[k] + (p < 0 ? 0 : m->dof_row[p + 1] - m->dof_row[p] + 1);
    }
    if (assign_motion_slots(m) != MBD_OK || store_placements_and_inertias(m) != MBD_OK ||
        list_joint_angles(m, nq) != MBD_OK)
        return mbd__fail(MBD_ERR_NOMEM, "mbd_model_finalize: out of memory");
    m->kernels = mbd__kernels_default();
    for (int i = 0; i < m->nbody && !m->armature; i++)
        if (m->def[i].armature > 0.0 && m->body[i].nv > 0 &&
            !(m->armature = mbd__calloc((size_t)nv, sizeof *m->armature)))
            return mbd__fail(MBD_ERR_NOMEM, "mbd_model_finalize: out of memory");
    for (int i = 0; i < m->nbody && m->armature; i++)
        for (int k = 0; k < m->body[i].nv; k++)
            m->armature[m->body[i].vadr + k] = m->def[i].armature;
    static const char *sph[] = { "theta", "psi", "phi" };
    static const char *flt[] = { "x", "y", "z", "theta", "psi", "phi" };
    static const char *fre[] = { "vx", "vy", "vz", "wx", "wy", "wz" };
    static const char *freq[] = { "x", "y", "z", "qw", "qx", "qy", "qz" };
    char **names = mbd__calloc((size_t)(nv ? nv : 1), sizeof *names);
    char **qnames = mbd__calloc((size_t)(nq ? nq : 1), sizeof *qnames);
    int ok = names && qnames;
    for (int i = 0; ok && i < m->nbody; i++) {
        const mbd_body *b = &m->body[i];
        const char **vs = b->type == MBD_JOINT_SPHERICAL ? sph : b->type == MBD_JOINT_FLOATING ? flt
                        : b->type == MBD_JOINT_FREE ? fre : NULL;
        const char **qs = b->type == MBD_JOINT_FREE ? freq : vs;
        for (int k = 0; k < b->nv && ok; k++)
            ok = (names[b->vadr + k] = dof_name(m->def[i].joint_name, vs ? vs[k] : NULL)) != NULL;
        for (int k = 0; k < b->nq && ok; k++)
            ok = (qnames[b->qadr + k] = dof_name(m->def[i].joint_name, qs ? qs[k] : NULL)) != NULL;
    }
    if (!ok) {
        for (int i = 0; names && i < nv; i++)
            mbd__free(names[i]);
        for (int i = 0; qnames && i < nq; i++)
            mbd__free(qnames[i]);
        mbd__free(names);
        mbd__free(qnames);
        return mbd__fail(MBD_ERR_NOMEM, "mbd_model_finalize: out of memory");
    }
    m->dof_name = names;
    m->q_name = qnames;
    m->nq = nq;
    m->nv = nv;
    m->max_joint_nv = maxnv;
    for (int i = 0; i < m->nbody; i++)
        m->quaternion_count += m->body[i].type == MBD_JOINT_FREE;
    if (mbd__mimic_build(m) != MBD_OK)
        return mbd__fail(MBD_ERR_NOMEM, "mbd_model_finalize: out of memory");
    m->finalized = 1;
    return MBD_OK;
}

const char *mbd_model_warnings(const mbd_model *m)
{
    return m && m->warnings ? m->warnings : "";
}

int mbd_model_warning_count(const mbd_model *m)
{
    return m ? m->warning_count : 0;
}

/* ---- queries ---- */

int mbd_model_body_count(const mbd_model *m) { return m ? m->nbody : 0; }
/* with mimic joints, the reduced coordinates (mimic.h) */
int mbd_model_nq(const mbd_model *m) { return m && m->mimic ? mbd__mimic_nv(m) : m && m->finalized ? m->nq : 0; }
int mbd_model_nv(const mbd_model *m) { return m && m->mimic ? mbd__mimic_nv(m) : m && m->finalized ? m->nv : 0; }

double mbd_model_total_mass(const mbd_model *m)
{
    double mass = 0.0;
    if (m)
        for (int i = 0; i < m->nbody; i++)
            mass += m->def[i].mass;
    return mass;
}

void mbd_model_gravity(const mbd_model *m, double g[3])
{
    if (m && g)
        memcpy(g, m->gravity, sizeof m->gravity);
}

int mbd_model_find_body(const mbd_model *m, const char *name)
{
    if (!m || !name || !m->name_slot)
        return -1;
    for (size_t k = name_hash(name) & (m->name_cap - 1); m->name_slot[k] >= 0;
         k = (k + 1) & (m->name_cap - 1))
        if (strcmp(m->def[m->name_slot[k]].name, name) == 0)
            return m->name_slot[k];
    return -1;
}

static const mbd_body *get_body(const mbd_model *m, int i)
{
    return m && i >= 0 && i < m->nbody ? &m->body[i] : NULL;
}

const char *mbd_body_name(const mbd_model *m, int i)
{
    return get_body(m, i) ? m->def[i].name : NULL;
}

int mbd_body_parent(const mbd_model *m, int i)
{
    const mbd_body *b = get_body(m, i);
    return b ? b->parent : -2;
}

int mbd_body_def_get(const mbd_model *m, int i, mbd_body_def *def)
{
    if (!m || !def)
        return mbd__fail(MBD_ERR_NULL, "mbd_body_def_get: NULL argument");
    int rc = mbd__check_body(m, i, "mbd_body_def_get");
    if (rc)
        return rc;
    *def = m->def[i];
    return MBD_OK;
}

int mbd_body_dof_address(const mbd_model *m, int i)
{
    if (m && m->mimic)
        return mbd__mimic_body_dof_address(m, i);
    const mbd_body *b = m && m->finalized ? get_body(m, i) : NULL;
    return b ? b->vadr : -1;
}

int mbd_body_dof_count(const mbd_model *m, int i)
{
    if (m && m->mimic)
        return mbd__mimic_body_dof_count(m, i);
    const mbd_body *b = get_body(m, i);
    return b ? b->nv : -1;
}

int mbd_body_q_address(const mbd_model *m, int i)
{
    if (m && m->mimic)
        return mbd__mimic_body_dof_address(m, i);
    const mbd_body *b = m && m->finalized ? get_body(m, i) : NULL;
    return b ? b->qadr : -1;
}

const char *mbd_model_dof_name(const mbd_model *m, int dof)
{
    if (m && m->mimic)
        return mbd__mimic_dof_name(m, dof);
    if (!m || !m->finalized || dof < 0 || dof >= m->nv)
        return NULL;
    return m->dof_name[dof];
}

const char *mbd_model_q_name(const mbd_model *m, int i)
{
    if (m && m->mimic)
        return mbd__mimic_dof_name(m, i);
    if (!m || !m->finalized || i < 0 || i >= m->nq)
        return NULL;
    return m->q_name[i];
}

int mbd__check_body(const mbd_model *m, int body, const char *fn)
{
    if (body < 0 || body >= m->nbody)
        return mbd__fail(MBD_ERR_ARGUMENT, "%s: body index %d out of range 0..%d", fn, body,
                         m->nbody - 1);
    return MBD_OK;
}
