/* urdf_build.c - URDF records into a model (docs/urdf.md): the tree is checked and sorted
 * parent before child, fixed joints are merged, planar joints expanded, and the bodies are
 * added to a new model. Nothing is added until the whole file is known to be consistent,
 * and every failure frees everything. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "urdf_internal.h"
#include "toolkit.h"

/* ---- the tree ------------------------------------------------------------------------------ */

static int cmp_link_ptr(const void *a, const void *b)
{
    const ulink *x = *(const ulink *const *)a, *y = *(const ulink *const *)b;
    int c = strcmp(x->name, y->name);
    return c ? c : (x < y ? -1 : x > y);
}

static int cmp_joint_ptr(const void *a, const void *b)
{
    const ujoint *x = *(const ujoint *const *)a, *y = *(const ujoint *const *)b;
    int c = strcmp(x->name, y->name);
    return c ? c : (x < y ? -1 : x > y);
}

/* index of the link called name in the sorted pointer array, or -1 */
static int find_link(const urdf *u, ulink *const *sorted, const char *name)
{
    int lo = 0, hi = u->nlink - 1;
    while (lo <= hi) {
        int mid = lo + (hi - lo) / 2;
        int c = strcmp(sorted[mid]->name, name);
        if (c == 0)
            return (int)(sorted[mid] - u->link);
        if (c < 0)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

/* One body to add: a link and the links merged into it, or a massless planar slider. */
typedef struct ubody {
    int link;                  /* representative link (the body's name), -1 for a slider */
    int joint;                 /* URDF joint that attaches it, -1 for the root */
    int parent;                /* body index or MBD_WORLD */
    mbd_joint_type type;
    char *name, *joint_name;   /* owned */
    double pos[3], R[9];       /* joint frame in the parent body */
    double axis[3];
    double mass, com[3], I[9];
    int nlinks;                /* links merged into this body */
} ubody;

typedef struct tree {
    ulink **sorted;            /* links by name */
    int *order;                /* links, parent before child */
    int *cstart, *cjoint;      /* child joints of each link, CSR */
    int *body_of;              /* body of each link (MBD_WORLD for a world link) */
    double (*lpos)[3], (*lR)[9];   /* each link's frame in its body */
    ubody *body;
    int nbody;
} tree;

static char *join_name(const char *a, const char *b)
{
    size_t n = strlen(a), k = strlen(b);
    char *s = mbd__alloc(n + k + 1);
    if (s) {
        memcpy(s, a, n);
        memcpy(s + n, b, k + 1);
    }
    return s;
}

static void free_tree(tree *t)
{
    mbd__free(t->sorted);
    mbd__free(t->order);
    mbd__free(t->cstart);
    mbd__free(t->cjoint);
    mbd__free(t->body_of);
    mbd__free(t->lpos);
    mbd__free(t->lR);
    for (int i = 0; t->body && i < t->nbody; i++) {
        mbd__free(t->body[i].name);
        mbd__free(t->body[i].joint_name);
    }
    mbd__free(t->body);
}

/* names resolved, one parent per link, one root, no cycles; fills sorted, order, children */
static int check_tree(urdf *u, tree *t)
{
    int nl = u->nlink, nj = u->njoint;
    if (nl == 0)
    {
        size_t n = strlen(u->source);
        int xacro = n >= 6 && strcmp(u->source + n - 6, ".xacro") == 0;
        return mbd__urdf_fail(u, MBD_ERR_PARSE, u->robot_line, "<robot> has no <link>%s",
                              xacro ? " (a .xacro file: run xacro first, "
                                      "xacro FILE.xacro > FILE.urdf)" : "");
    }
    t->sorted = mbd__alloc((size_t)nl * sizeof *t->sorted);
    ujoint **js = mbd__alloc((size_t)(nj ? nj : 1) * sizeof *js);
    t->order = mbd__alloc((size_t)nl * sizeof *t->order);
    t->cstart = mbd__calloc((size_t)nl + 1, sizeof *t->cstart);
    t->cjoint = mbd__alloc((size_t)(nj ? nj : 1) * sizeof *t->cjoint);
    if (!t->sorted || !js || !t->order || !t->cstart || !t->cjoint) {
        mbd__free(js);
        return mbd__urdf_nomem(u);
    }
    for (int i = 0; i < nl; i++)
        t->sorted[i] = &u->link[i];
    qsort(t->sorted, (size_t)nl, sizeof *t->sorted, cmp_link_ptr);
    for (int i = 1; i < nl; i++)
        if (strcmp(t->sorted[i - 1]->name, t->sorted[i]->name) == 0) {
            mbd__free(js);
            return mbd__urdf_fail(u, MBD_ERR_PARSE, t->sorted[i]->line,
                         "link '%s' is defined twice (first at line %lu)", t->sorted[i]->name,
                         t->sorted[i - 1]->line);
        }
    for (int i = 0; i < nj; i++)
        js[i] = &u->joint[i];
    qsort(js, (size_t)nj, sizeof *js, cmp_joint_ptr);
    for (int i = 1; i < nj; i++)
        if (strcmp(js[i - 1]->name, js[i]->name) == 0) {
            int rc = mbd__urdf_fail(u, MBD_ERR_PARSE, js[i]->line,
                           "joint '%s' is defined twice (first at line %lu)", js[i]->name,
                           js[i - 1]->line);
            mbd__free(js);
            return rc;
        }
    mbd__free(js);

    for (int i = 0; i < nj; i++) {
        ujoint *j = &u->joint[i];
        j->parent = find_link(u, t->sorted, j->parent_name);
        j->child = find_link(u, t->sorted, j->child_name);
        if (j->parent < 0)
            return mbd__urdf_fail(u, MBD_ERR_PARSE, j->parent_line, "joint '%s': unknown parent link '%s'",
                         j->name, j->parent_name);
        if (j->child < 0)
            return mbd__urdf_fail(u, MBD_ERR_PARSE, j->child_line, "joint '%s': unknown child link '%s'",
                         j->name, j->child_name);
        int uses_axis = j->type != U_FIXED && j->type != U_FLOATING;
        if (uses_axis && !(mbd__dot3(j->axis, j->axis) > 1e-24))
            return mbd__urdf_fail(u, MBD_ERR_PARSE, j->axis_line ? j->axis_line : j->line,
                         "joint '%s': <axis> is the zero vector", j->name);
        if (j->parent == j->child)
            return mbd__urdf_fail(u, MBD_ERR_PARSE, j->line, "joint '%s' connects link '%s' to itself",
                         j->name, j->child_name);
        ulink *c = &u->link[j->child];
        if (c->parent_joint >= 0)
            return mbd__urdf_fail(u, MBD_ERR_PARSE, j->child_line,
                         "link '%s' is the child of two joints, '%s' (line %lu) and '%s'", c->name,
                         u->joint[c->parent_joint].name, u->joint[c->parent_joint].line, j->name);
        c->parent_joint = i;
        t->cstart[j->parent + 1]++;
    }
    /* one root */
    int root = -1;
    for (int i = 0; i < nl; i++)
        if (u->link[i].parent_joint < 0) {
            if (root >= 0)
                return mbd__urdf_fail(u, MBD_ERR_PARSE, u->link[i].line,
                             "two root links (without a parent joint): '%s' (line %lu) and '%s'",
                             u->link[root].name, u->link[root].line, u->link[i].name);
            root = i;
        }
    /* child joints by parent link, in file order */
    for (int i = 0; i < nl; i++)
        t->cstart[i + 1] += t->cstart[i];
    int *fill = t->order;   /* borrowed as a cursor, overwritten below */
    for (int i = 0; i < nl; i++)
        fill[i] = t->cstart[i];
    for (int i = 0; i < nj; i++)
        t->cjoint[fill[u->joint[i].parent]++] = i;
    /* depth first from the root, children in file order: parents before children and each
       branch's DOFs together; an explicit stack, no recursion */
    int n = 0, top = 0;
    int *stack = mbd__alloc((size_t)nl * sizeof *stack);
    if (!stack)
        return mbd__urdf_nomem(u);
    if (root >= 0)
        stack[top++] = root;
    while (top > 0) {
        int l = stack[--top];
        t->order[n++] = l;
        for (int c = t->cstart[l + 1] - 1; c >= t->cstart[l]; c--)
            stack[top++] = u->joint[t->cjoint[c]].child;
    }
    mbd__free(stack);
    if (n < nl) {
        /* every link has a parent but some are not reached: walk up from one into its cycle */
        int l = -1;
        if (root < 0)
            l = 0;
        else {
            char *reached = mbd__calloc((size_t)nl, 1);
            if (!reached)
                return mbd__urdf_nomem(u);
            for (int k = 0; k < n; k++)
                reached[t->order[k]] = 1;
            for (int i = 0; i < nl && l < 0; i++)
                if (!reached[i])
                    l = i;
            mbd__free(reached);
        }
        for (int k = 0; k < nl; k++)
            l = u->joint[u->link[l].parent_joint].parent;
        const ujoint *j = &u->joint[u->link[l].parent_joint];
        return mbd__urdf_fail(u, MBD_ERR_PARSE, j->line,
                     "the joints form a cycle: joint '%s' makes link '%s' a child of '%s', its own descendant",
                     j->name, u->link[l].name, u->link[j->parent].name);
    }
    return MBD_OK;
}

/* ---- inertias -------------------------------------------------------------------------------- */

/* The core's text without its "body 'NAME': " prefix. */
static const char *after_body_name(const char *text)
{
    const char *what = strstr(text, "': ");
    return what ? what + 3 : text;
}

/* The file's length scale (its largest joint offset or link extent, the rule of
 * mbd_model_add_body over the whole file), then each link's tensor tested against it: one
 * indefinite beyond the tolerance is an error in strict mode, else repaired to the nearest
 * PSD tensor, with a note that becomes a warning of the model. The other checks wait for the
 * bodies (merging may absorb them). */
static int check_link_inertias(urdf *u)
{
    double L = 0.0;
    for (int i = 0; i < u->njoint; i++)
        L = fmax(L, sqrt(mbd__dot3(u->joint[i].xyz, u->joint[i].xyz)));
    for (int i = 0; i < u->nlink; i++)
        L = fmax(L, mbd__body_extent(u->link[i].mass, u->link[i].com, u->link[i].I));
    u->length_scale = L;
    for (int i = 0; i < u->nlink; i++) {
        ulink *l = &u->link[i];
        if (!l->has_inertial)
            continue;
        char warning[512];
        double rep[9];
        unsigned long line = l->inertia_line ? l->inertia_line : l->line;
        int rc = mbd__check_inertia(l->name, l->mass, l->I, L, 0, rep, warning, sizeof warning);
        if (rc < 0)
            return mbd__urdf_fail(u, rc, line, "<inertia> of link '%s': %s", l->name,
                                  after_body_name(mbd_last_message()));
        if (memcmp(rep, l->I, sizeof rep) == 0)
            continue;
        if (u->opt.strict) {
            /* the strict message, with the tolerance */
            mbd__check_inertia(l->name, l->mass, l->I, L, 1, rep, warning, sizeof warning);
            return mbd__urdf_fail(u, MBD_ERR_INERTIA, line, "<inertia> of link '%s': %s", l->name,
                                  after_body_name(mbd_last_message()));
        }
        char *then = strstr(warning, "; then: ");
        if (then)
            *then = '\0';   /* the body's own checks report what follows */
        char text[640];
        snprintf(text, sizeof text, "link '%s' (line %lu): %s", l->name, line,
                 after_body_name(warning));
        l->note = mbd__strdup(text);
        if (!l->note)
            return mbd__urdf_nomem(u);
        memcpy(l->I, rep, sizeof rep);
    }
    return MBD_OK;
}

static int is_world_link(const ulink *l)
{
    return strcmp(l->name, "world") == 0 && l->mass == 0.0;
}

/* Adds mass properties (m2, c2, I2: inertia about c2), placed at (p, R), to (m, c, I):
 * exact, with the centres of mass shifted to the combined one (parallel axis theorem). */
static void combine(double *mass, double com[3], double I[9], double m2, const double c2_in[3],
                    const double I2_in[9], const double p[3], const double R[9])
{
    double c2[3], T[9], I2[9];
    mbd__mat3_vec(c2, R, c2_in);
    for (int k = 0; k < 3; k++)
        c2[k] += p[k];
    mbd__mat3_mul(T, R, I2_in);
    mbd__mat3_mul_t(I2, T, R);
    double m1 = *mass, m = m1 + m2;
    double c[3], d1[3], d2[3];
    for (int k = 0; k < 3; k++) {
        c[k] = m > 0.0 ? (m1 * com[k] + m2 * c2[k]) / m : com[k];
        d1[k] = com[k] - c[k];
        d2[k] = c2[k] - c[k];
    }
    double s1 = mbd__dot3(d1, d1), s2 = mbd__dot3(d2, d2);
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) {
            double e = i == k ? 1.0 : 0.0;
            I[3 * i + k] += I2[3 * i + k] + m1 * (e * s1 - d1[i] * d1[k])
                          + m2 * (e * s2 - d2[i] * d2[k]);
        }
    for (int i = 0; i < 3; i++)   /* exactly symmetric */
        for (int k = i + 1; k < 3; k++)
            I[3 * k + i] = I[3 * i + k] = 0.5 * (I[3 * i + k] + I[3 * k + i]);
    memcpy(com, c, sizeof c);
    *mass = m;
}

/* adds the mass properties of a link, placed at (p, R) in the body, to the body */
static void add_mass(ubody *b, const ulink *l, const double p[3], const double R[9])
{
    combine(&b->mass, b->com, b->I, l->mass, l->com, l->I, p, R);
    b->nlinks++;
}

/* ---- mimic joints ------------------------------------------------------------------------- */

static int moving_1dof(enum urdf_type t)
{
    return t == U_REVOLUTE || t == U_CONTINUOUS || t == U_PRISMATIC;
}

static int set_note(urdf *u, ujoint *j, const char *text)
{
    mbd__free(j->note);
    j->note = mbd__strdup(text);
    return j->note ? MBD_OK : mbd__urdf_nomem(u);
}

/* Each <mimic joint=...> resolved to its primary (by name), checked (both joints revolute,
 * continuous or prismatic; no cycle), with a note for the warnings; with no_mimic only the
 * note: the joint stays an independent DOF. Chains are composed by the core. */
static int resolve_mimics(urdf *u)
{
    char text[512];
    for (int i = 0; i < u->njoint; i++) {
        ujoint *j = &u->joint[i];
        if (!j->mimic_name)
            continue;
        if (u->opt.no_mimic) {
            snprintf(text, sizeof text, "joint '%s' (line %lu): its <mimic> of joint '%s' is "
                     "ignored (no_mimic): an independent DOF", j->name, j->mimic_line,
                     j->mimic_name);
            if (set_note(u, j, text) != MBD_OK)
                return u->status;
            continue;
        }
        int p = -1;
        for (int k = 0; k < u->njoint && p < 0; k++)
            if (strcmp(u->joint[k].name, j->mimic_name) == 0)
                p = k;
        if (p < 0)
            return mbd__urdf_fail(u, MBD_ERR_PARSE, j->mimic_line, "joint '%s': <mimic joint="
                                  "\"%s\">: there is no joint of that name", j->name,
                                  j->mimic_name);
        if (p == i)
            return mbd__urdf_fail(u, MBD_ERR_PARSE, j->mimic_line, "joint '%s' mimics itself",
                                  j->name);
        if (!moving_1dof(j->type) || !moving_1dof(u->joint[p].type))
            return mbd__urdf_fail(u, MBD_ERR_PARSE, j->mimic_line, "joint '%s': <mimic> of "
                                  "joint '%s': both must be revolute, continuous or prismatic",
                                  j->name, u->joint[p].name);
        j->mimic = p;
        j->keep = u->joint[p].keep = 1;   /* freezing one would change how the other moves */
    }
    for (int i = 0; i < u->njoint; i++) {
        ujoint *j = &u->joint[i];
        if (j->mimic < 0)
            continue;
        int p = j->mimic, steps = 0;
        while (p >= 0 && p != i && steps++ <= u->njoint)
            p = u->joint[p].mimic;
        if (p >= 0)
            return mbd__urdf_fail(u, MBD_ERR_PARSE, j->mimic_line, "joint '%s': the <mimic> "
                                  "joints form a cycle (through joint '%s')", j->name,
                                  u->joint[j->mimic].name);
        snprintf(text, sizeof text, "joint '%s' (line %lu): coupled to joint '%s' by <mimic>, "
                 "q = %.15g q_%s + %.15g; no DOF of its own (no_mimic makes it one)", j->name,
                 j->mimic_line, u->joint[j->mimic].name, j->mimic_multiplier,
                 u->joint[j->mimic].name, j->mimic_offset);
        if (set_note(u, j, text) != MBD_OK)
            return u->status;
    }
    return MBD_OK;
}

/* ---- massless leaf links ------------------------------------------------------------------- */

/* With freeze_massless: leaves to root, each link's rigid subtree (the link and what fixed
 * joints hold to it) is summed in the link's frame; a revolute, continuous or prismatic joint
 * whose child subtree is rigid and has no inertia along the joint (no mass for a prismatic
 * joint; for a revolute one a moment about the axis within the inertia tolerance) becomes
 * fixed, with a note for the model's warnings. Its parent's subtree can then freeze too. */
static int freeze_massless_links(urdf *u, const tree *t)
{
    int nl = u->nlink;
    double *mass = mbd__calloc((size_t)nl, sizeof *mass);
    double (*com)[3] = mbd__calloc((size_t)nl, sizeof *com);
    double (*I)[9] = mbd__calloc((size_t)nl, sizeof *I);
    char *moving = mbd__calloc((size_t)nl, 1);   /* a moving joint below the link */
    int rc = MBD_OK;
    if (!mass || !com || !I || !moving)
        rc = mbd__urdf_nomem(u);
    for (int k = nl - 1; rc == MBD_OK && k >= 0; k--) {
        int l = t->order[k], jl = u->link[l].parent_joint;
        const ulink *lk = &u->link[l];
        static const double zero[3] = { 0.0, 0.0, 0.0 }, one[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
        combine(&mass[l], com[l], I[l], lk->mass, lk->com, lk->I, zero, one);
        if (jl < 0)
            continue;
        ujoint *j = &u->joint[jl];
        int one_dof = j->type == U_REVOLUTE || j->type == U_CONTINUOUS || j->type == U_PRISMATIC;
        if (one_dof && !moving[l] && !j->keep) {
            /* inertia along the joint: the mass, or a^T I_O a about the joint origin */
            double a[3], an = sqrt(mbd__dot3(j->axis, j->axis)), IO[9], ca = 0.0, along;
            for (int c = 0; c < 3; c++)
                a[c] = j->axis[c] / an;
            double cc = mbd__dot3(com[l], com[l]);
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++)
                    IO[3 * r + c] = I[l][3 * r + c]
                                  + mass[l] * ((r == c ? cc : 0.0) - com[l][r] * com[l][c]);
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++)
                    ca += a[r] * IO[3 * r + c] * a[c];
            int prismatic = j->type == U_PRISMATIC;
            along = prismatic ? mass[l] : ca;
            if (prismatic ? mass[l] == 0.0
                          : along <= mbd__inertia_tolerance(mass[l], u->length_scale, IO)) {
                char text[512];
                snprintf(text, sizeof text, "joint '%s' (line %lu) frozen (freeze_massless): "
                         "link '%s' and the links it carries have %s", j->name, j->line,
                         lk->name, prismatic ? "no mass" : "no moment of inertia about its axis");
                j->type = U_FIXED;
                rc = set_note(u, j, text);
            }
        }
        if (j->type == U_FIXED) {
            double R[9];
            mbd_rotation_from_rpy(R, j->rpy);
            combine(&mass[j->parent], com[j->parent], I[j->parent], mass[l], com[l], I[l],
                    j->xyz, R);
            moving[j->parent] |= moving[l];
        } else {
            moving[j->parent] = 1;
        }
    }
    mbd__free(mass);
    mbd__free(com);
    mbd__free(I);
    mbd__free(moving);
    return rc;
}

/* two unit vectors spanning the plane perpendicular to unit n, (u, v, n) right-handed;
   n = z gives x, y */
static void plane_axes(const double n[3], double uax[3], double vax[3])
{
    double a[3] = { 1.0, 0.0, 0.0 };
    if (fabs(n[0]) > 0.9) {
        a[0] = 0.0;
        a[1] = 1.0;
    }
    double an = mbd__dot3(a, n);
    for (int k = 0; k < 3; k++)
        uax[k] = a[k] - an * n[k];
    double s = sqrt(mbd__dot3(uax, uax));
    for (int k = 0; k < 3; k++)
        uax[k] /= s;
    mbd__cross3(vax, n, uax);
}

static ubody *new_body(tree *t, int link, int joint, int parent, mbd_joint_type type)
{
    ubody *b = &t->body[t->nbody++];
    memset(b, 0, sizeof *b);
    b->link = link;
    b->joint = joint;
    b->parent = parent;
    b->type = type;
    b->R[0] = b->R[4] = b->R[8] = 1.0;
    b->axis[2] = 1.0;
    return b;
}

/* Assigns links to bodies in tree order: a fixed joint's child joins its parent's body when
 * merging, every other link starts a body (a planar joint, three). */
static int make_bodies(urdf *u, tree *t)
{
    int nl = u->nlink, nplanar = 0;
    for (int i = 0; i < u->njoint; i++)
        nplanar += u->joint[i].type == U_PLANAR;
    t->body_of = mbd__alloc((size_t)nl * sizeof *t->body_of);
    t->lpos = mbd__calloc((size_t)nl, sizeof *t->lpos);
    t->lR = mbd__calloc((size_t)nl, sizeof *t->lR);
    t->body = mbd__calloc((size_t)(nl + 2 * nplanar), sizeof *t->body);
    if (!t->body_of || !t->lpos || !t->lR || !t->body)
        return mbd__urdf_nomem(u);

    int root = t->order[0], first = 0;
    const ulink *rl = &u->link[root];
    if (is_world_link(rl)) {
        int nchild = t->cstart[root + 1] - t->cstart[root];
        const ujoint *j0 = nchild == 1 ? &u->joint[t->cjoint[t->cstart[root]]] : NULL;
        if (!u->opt.floating_base) {
            /* the world frame itself: its children attach to MBD_WORLD */
            t->body_of[root] = MBD_WORLD;
            t->lR[root][0] = t->lR[root][4] = t->lR[root][8] = 1.0;
            first = 1;
        } else if (j0 && j0->type == U_FIXED) {
            /* a floating base replaces the world and its one fixed joint */
            t->body_of[root] = MBD_WORLD;
            root = j0->child;
            first = 2;
        }
    }
    if (first != 1) {
        /* the root body */
        ubody *b = new_body(t, root, -1, MBD_WORLD,
                            u->opt.floating_base ? MBD_JOINT_FLOATING : MBD_JOINT_FIXED);
        b->name = mbd__strdup(u->link[root].name);
        b->joint_name = mbd__strdup(u->opt.floating_base ? "base" : u->link[root].name);
        if (!b->name || !b->joint_name)
            return mbd__urdf_nomem(u);
        t->body_of[root] = 0;
        t->lR[root][0] = t->lR[root][4] = t->lR[root][8] = 1.0;
        double zero[3] = { 0.0, 0.0, 0.0 };
        add_mass(b, &u->link[root], zero, t->lR[root]);
        if (first == 0)
            first = 1;
    }

    for (int k = first; k < nl; k++) {
        int l = t->order[k];
        const ujoint *j = &u->joint[u->link[l].parent_joint];
        int jl = u->link[l].parent_joint;
        int pb = t->body_of[j->parent];
        /* the joint frame in the parent link's body: T_body,parent * T_origin */
        double Rj[9], R[9], p[3];
        mbd_rotation_from_rpy(Rj, j->rpy);
        mbd__mat3_mul(R, t->lR[j->parent], Rj);
        mbd__mat3_vec(p, t->lR[j->parent], j->xyz);
        for (int c = 0; c < 3; c++)
            p[c] += t->lpos[j->parent][c];
        if (j->type == U_FIXED && u->opt.merge_fixed && pb != MBD_WORLD) {
            t->body_of[l] = pb;
            memcpy(t->lpos[l], p, sizeof p);
            memcpy(t->lR[l], R, sizeof R);
            add_mass(&t->body[pb], &u->link[l], p, R);
            continue;
        }
        double n[3] = { 0.0, 0.0, 1.0 };   /* fixed and floating joints have no axis */
        if (j->type != U_FIXED && j->type != U_FLOATING) {
            double an = sqrt(mbd__dot3(j->axis, j->axis));
            for (int c = 0; c < 3; c++)
                n[c] = j->axis[c] / an;
        }
        ubody *b;
        if (j->type == U_PLANAR) {
            /* no planar joint in the core: slide along u, slide along v, turn about n */
            double ua[3], va[3];
            plane_axes(n, ua, va);
            ubody *bx = new_body(t, -1, jl, pb, MBD_JOINT_PRISMATIC);
            memcpy(bx->pos, p, sizeof p);
            memcpy(bx->R, R, sizeof R);
            memcpy(bx->axis, ua, sizeof ua);
            bx->name = join_name(j->name, ".x");
            bx->joint_name = join_name(j->name, ".x");
            int xid = t->nbody - 1;
            ubody *by = new_body(t, -1, jl, xid, MBD_JOINT_PRISMATIC);
            memcpy(by->axis, va, sizeof va);
            by->name = join_name(j->name, ".y");
            by->joint_name = join_name(j->name, ".y");
            if (!bx->name || !bx->joint_name || !by->name || !by->joint_name)
                return mbd__urdf_nomem(u);
            b = new_body(t, l, jl, t->nbody - 1, MBD_JOINT_REVOLUTE);
            b->joint_name = join_name(j->name, ".theta");
        } else {
            static const mbd_joint_type map[] = { MBD_JOINT_REVOLUTE, MBD_JOINT_REVOLUTE,
                                                  MBD_JOINT_PRISMATIC, MBD_JOINT_FIXED,
                                                  MBD_JOINT_FLOATING, MBD_JOINT_REVOLUTE };
            b = new_body(t, l, jl, pb, map[j->type]);
            memcpy(b->pos, p, sizeof p);
            memcpy(b->R, R, sizeof R);
            b->joint_name = mbd__strdup(j->name);
        }
        memcpy(b->axis, n, sizeof n);
        b->name = mbd__strdup(u->link[l].name);
        if (!b->name || !b->joint_name)
            return mbd__urdf_nomem(u);
        t->body_of[l] = t->nbody - 1;
        t->lR[l][0] = t->lR[l][4] = t->lR[l][8] = 1.0;
        double zero[3] = { 0.0, 0.0, 0.0 };
        add_mass(b, &u->link[l], zero, t->lR[l]);
    }
    return MBD_OK;
}

static unsigned long body_line(const urdf *u, const ubody *b)
{
    return b->link >= 0 ? u->link[b->link].line : u->joint[b->joint].line;
}

/* the bodies into a new model; on success *out owns it */
static int build_model(urdf *u, tree *t, mbd_model **out)
{
    mbd_model *m = mbd_model_create();
    if (!m)
        return mbd__urdf_nomem(u);
    mbd_model_set_strict(m, u->opt.strict);
    m->length_scale = u->length_scale;   /* the whole file's, for every body */
    for (int l = 0; l < u->nlink + u->njoint; l++) {
        const char *note = l < u->nlink ? u->link[l].note : u->joint[l - u->nlink].note;
        if (note && mbd__model_warn(m, "%s", note) != MBD_WARNING) {
            mbd_model_free(m);
            return mbd__urdf_nomem(u);
        }
    }
    for (int i = 0; i < t->nbody; i++) {
        const ubody *b = &t->body[i];
        mbd_body_def d = mbd_body_default();
        d.name = b->name;
        d.joint_name = b->joint_name;
        d.parent = b->parent;
        d.joint = b->type;
        memcpy(d.axis, b->axis, sizeof d.axis);
        memcpy(d.pos, b->pos, sizeof d.pos);
        /* placement angles from the rotation; check that they give it back */
        double R2[9], err = 0.0;
        if (mbd_tait_bryan_from_rotation(d.tait_bryan, b->R) != MBD_OK) {
            mbd_model_free(m);
            return mbd__urdf_fail(u, MBD_ERR_PARSE, body_line(u, b), "link '%s': bad joint rotation",
                         b->name);
        }
        mbd_rotation_from_tait_bryan(R2, d.tait_bryan);
        for (int k = 0; k < 9; k++)
            err = fmax(err, fabs(R2[k] - b->R[k]));
        if (!(err < 1e-12)) {
            mbd_model_free(m);
            return mbd__urdf_fail(u, MBD_ERR_PARSE, body_line(u, b),
                         "link '%s': joint rotation lost in Tait-Bryan angles (%g)", b->name, err);
        }
        d.mass = b->mass;
        memcpy(d.com, b->com, sizeof d.com);
        memcpy(d.inertia, b->I, sizeof d.inertia);
        if (b->joint >= 0) {
            const ujoint *j = &u->joint[b->joint];
            if (j->type == U_REVOLUTE || j->type == U_PRISMATIC)
                d.has_limits = j->has_limit;
            if (j->has_limit && j->type != U_PLANAR && j->type != U_FLOATING) {
                d.lower = j->lower;
                d.upper = j->upper;
                d.effort = j->effort;
                d.velocity = j->velocity;
            }
            d.damping = j->damping;
            d.friction = j->friction;
            if (j->mimic >= 0) {
                d.mimic_body = t->body_of[u->joint[j->mimic].child];
                d.mimic_multiplier = j->mimic_multiplier;
                d.mimic_offset = j->mimic_offset;
            }
        }
        /* URDF has no armature: every 1-DOF joint gets the default */
        if (d.armature == 0.0 && (d.joint == MBD_JOINT_REVOLUTE || d.joint == MBD_JOINT_PRISMATIC))
            d.armature = u->opt.armature_default;
        /* a planar joint's sliders are massless by design: no warning, even when strict */
        size_t wlen = m->warnings_len;
        int wcount = m->warning_count;
        if (b->link < 0)
            m->strict = 0;
        int rc = mbd_model_add_body(m, &d, NULL);
        if (b->link < 0) {
            m->strict = u->opt.strict != 0;
            if (rc == MBD_WARNING) {
                m->warnings_len = wlen;
                m->warning_count = wcount;
                if (m->warnings)
                    m->warnings[wlen] = '\0';
            }
        }
        if (rc < 0) {
            char msg[400];
            snprintf(msg, sizeof msg, "%s", mbd_last_message());
            mbd_model_free(m);
            return mbd__urdf_fail(u, rc, body_line(u, b), "link '%s': %s", b->name,
                                  after_body_name(msg));
        }
    }
    /* merged links' own inertia: the merged body's check cannot see it any more */
    for (int l = 0; l < u->nlink; l++) {
        int bi = t->body_of[l];
        if (bi == MBD_WORLD || t->body[bi].nlinks < 2 || u->link[l].mass == 0.0)
            continue;
        const ulink *lk = &u->link[l];
        char warning[512];
        double rep[9];
        if (mbd__check_inertia(lk->name, lk->mass, lk->I, m->length_scale, 0, rep, warning,
                               sizeof warning) != MBD_WARNING)
            continue;
        const char *what = after_body_name(warning);
        char text[1024];
        if (t->body[bi].link == l)
            snprintf(text, sizeof text, "link '%s' (line %lu, its fixed children merged into it): %s",
                     lk->name, lk->inertia_line ? lk->inertia_line : lk->line, what);
        else
            snprintf(text, sizeof text, "link '%s' (line %lu, merged into '%s'): %s", lk->name,
                     lk->inertia_line ? lk->inertia_line : lk->line, t->body[bi].name, what);
        if (u->opt.strict) {
            mbd_model_free(m);
            return mbd__urdf_fail(u, MBD_ERR_INERTIA, lk->inertia_line ? lk->inertia_line : lk->line,
                         "link '%s' (merged into '%s'): %s (strict)", lk->name,
                         t->body[bi].name, what);
        }
        if (mbd__model_warn(m, "%s", text) != MBD_WARNING) {
            mbd_model_free(m);
            return mbd__urdf_nomem(u);
        }
    }
    /* a link merged into another link's body stays as a frame of that body, named after it */
    for (int l = 0; l < u->nlink; l++) {
        int bi = t->body_of[l];
        if (bi == MBD_WORLD || t->body[bi].link == l)
            continue;
        int frc = mbd__frame_add(m, bi, t->lpos[l], t->lR[l], u->link[l].name, NULL);
        if (frc < 0) {
            mbd_model_free(m);
            return frc == MBD_ERR_NOMEM ? mbd__urdf_nomem(u) : frc;
        }
    }
    int rc = mbd_model_finalize(m);
    if (rc < 0) {
        char msg[400];
        snprintf(msg, sizeof msg, "%s", mbd_last_message());
        mbd_model_free(m);
        return mbd__urdf_fail(u, rc, 0, "%s", msg);
    }
    *out = m;
    return MBD_OK;
}

int mbd__urdf_finish(urdf *u, mbd_model **out)
{
    tree t;
    memset(&t, 0, sizeof t);
    XML_ParserFree(u->xml);
    u->xml = NULL;
    int rc = u->status;
    if (rc == 0)
        rc = check_tree(u, &t);
    if (rc == 0)
        rc = check_link_inertias(u);
    if (rc == 0)
        rc = resolve_mimics(u);
    if (rc == 0 && u->opt.freeze_massless)
        rc = freeze_massless_links(u, &t);
    if (rc == 0)
        rc = make_bodies(u, &t);
    if (rc == 0)
        rc = build_model(u, &t, out);
    free_tree(&t);
    mbd__urdf_free_records(u);
    if (rc < 0)
        return rc;
    int nw = mbd_model_warning_count(*out);
    if (nw > 0) {
        const char *w = mbd_model_warnings(*out);
        int len = (int)strcspn(w, "\n");
        return mbd__fail(MBD_WARNING, "%s: loaded with %d warning%s (mbd_model_warnings): %.*s%s",
                         u->source, nw, nw > 1 ? "s" : "", len, w, nw > 1 ? "; ..." : "");
    }
    /* the checks above leave messages of their own; a success reports nothing new */
    mbd__fail(MBD_OK, "%s", u->saved_message);
    return MBD_OK;
}

