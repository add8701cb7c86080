/* info.c - mbd info: the model's tree, DOF names, sizes and mass. */
#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *joint_type_name(mbd_joint_type t)
{
    switch (t) {
    case MBD_JOINT_FIXED: return "fixed";
    case MBD_JOINT_REVOLUTE: return "revolute";
    case MBD_JOINT_PRISMATIC: return "prismatic";
    case MBD_JOINT_HELICAL: return "helical";
    case MBD_JOINT_SPHERICAL: return "spherical";
    case MBD_JOINT_FLOATING: return "floating";
    case MBD_JOINT_FREE: return "free";
    }
    return "?";
}

/* Indentation shows the depth up to MAX_INDENT levels (deeper bodies line up at that
 * level; the parent column has the tree), and the name columns are at most MAX_WIDTH wide
 * (a longer name overflows its column): the output stays linear in the model's size. */
enum { MAX_INDENT = 16, MAX_WIDTH = 40 };

static int text_width(const char *s)
{
    int n = s ? (int)strlen(s) : 1;
    return n > MAX_WIDTH ? MAX_WIDTH : n;
}

static void print_body(const mbd_model *m, int body, int depth, int wbody, int wparent,
                       int wjoint)
{
    mbd_body_def d;
    mbd_body_def_get(m, body, &d);
    int parent = mbd_body_parent(m, body);
    const char *pname = parent == MBD_WORLD ? "world" : mbd_body_name(m, parent);
    const char *jname = d.joint == MBD_JOINT_FIXED || !d.joint_name ? "-" : d.joint_name;
    int a = mbd_body_dof_address(m, body), n = mbd_body_dof_count(m, body);
    int indent = 2 * (depth < MAX_INDENT ? depth : MAX_INDENT);
    printf("  %*s%-*s  %-*s  %-*s  %-9s  %-*.6g", indent, "", wbody - indent,
           mbd_body_name(m, body), wparent, pname, wjoint, jname, joint_type_name(d.joint),
           n > 0 || d.mimic_body >= 0 ? 12 : 1, d.mass);
    for (int k = 0; k < n; k++)
        printf(" %s", mbd_model_dof_name(m, a + k));
    mbd_body_def p;   /* a mimic joint: its coupling instead of a DOF */
    if (d.mimic_body >= 0 && mbd_body_def_get(m, d.mimic_body, &p) == MBD_OK)
        printf(" (mimic: %.15g %s + %.15g)", d.mimic_multiplier, p.joint_name, d.mimic_offset);
    putchar('\n');
}

int cmd_info(const cli_options *o)
{
    mbd_model *m;
    int rc = cli_load_model(o, &m);
    if (rc)
        return rc;
    int nb = mbd_model_body_count(m), nv = mbd_model_nv(m), nq = mbd_model_nq(m);
    double g[3];
    mbd_model_gravity(m, g);

    /* children lists (bodies come after their parents) and an explicit stack: no recursion,
     * whatever the depth */
    int *depth = calloc((size_t)nb + 1, sizeof *depth);
    int *first = malloc(((size_t)nb + 1) * sizeof *first);
    int *next = malloc(((size_t)nb + 1) * sizeof *next);
    int *stack = malloc(((size_t)nb + 1) * sizeof *stack);
    if (!depth || !first || !next || !stack) {
        fprintf(stderr, "mbd info: out of memory\n");
        free(depth);
        free(first);
        free(next);
        free(stack);
        mbd_model_free(m);
        return EXIT_INPUT;
    }
    int wbody = 4, wparent = 6, wjoint = 5, roots = -1;
    for (int b = 0; b < nb; b++)
        first[b] = -1;
    for (int b = nb - 1; b >= 0; b--) {
        /* pushed in reverse, so that each list is in body order */
        int p = mbd_body_parent(m, b);
        int *head = p == MBD_WORLD ? &roots : &first[p];
        next[b] = *head;
        *head = b;
    }
    for (int b = 0; b < nb; b++) {
        mbd_body_def d;
        mbd_body_def_get(m, b, &d);
        int p = mbd_body_parent(m, b);
        depth[b] = p == MBD_WORLD ? 0 : depth[p] + 1;
        int w = 2 * (depth[b] < MAX_INDENT ? depth[b] : MAX_INDENT) +
                text_width(mbd_body_name(m, b));
        wbody = w > wbody ? w : wbody;
        w = p == MBD_WORLD ? 5 : text_width(mbd_body_name(m, p));
        wparent = w > wparent ? w : wparent;
        w = d.joint == MBD_JOINT_FIXED ? 1 : text_width(d.joint_name);
        wjoint = w > wjoint ? w : wjoint;
    }

    printf("model:      %s\n", o->model);
    printf("bodies:     %d\n", nb);
    printf("nq:         %d\n", nq);
    printf("nv:         %d\n", nv);
    printf("total mass: %.15g kg\n", mbd_model_total_mass(m));
    printf("gravity:    %.15g %.15g %.15g m/s^2\n", g[0], g[1], g[2]);
    printf("\ntree:\n");
    printf("  %-*s  %-*s  %-*s  %-9s  %-12s DOFs\n", wbody, "body", wparent, "parent", wjoint,
           "joint", "type", "mass");
    /* depth first, children in body order: the stack holds the next sibling to visit */
    int top = 0;
    if (roots >= 0)
        stack[top++] = roots;
    while (top > 0) {
        int b = stack[--top];
        print_body(m, b, depth[b], wbody, wparent, wjoint);
        if (next[b] >= 0)
            stack[top++] = next[b];
        if (first[b] >= 0)
            stack[top++] = first[b];
    }
    free(depth);
    free(first);
    free(next);
    free(stack);
    printf("\ndofs:\n");
    for (int i = 0; i < nv; i++)
        printf("  %d %s\n", i, mbd_model_dof_name(m, i));
    mbd_model_free(m);
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "mbd info: error writing to standard output\n");
        return EXIT_INPUT;
    }
    return EXIT_OK;
}
