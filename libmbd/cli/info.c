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

static int text_width(const char *s)
{
    return s ? (int)strlen(s) : 1;
}

/* one body line, then its children, depth first */
static void print_subtree(const mbd_model *m, int body, int depth, int wbody, int wparent,
                          int wjoint)
{
    mbd_body_def d;
    mbd_body_def_get(m, body, &d);
    int parent = mbd_body_parent(m, body);
    const char *pname = parent == MBD_WORLD ? "world" : mbd_body_name(m, parent);
    const char *jname = d.joint == MBD_JOINT_FIXED || !d.joint_name ? "-" : d.joint_name;
    int a = mbd_body_dof_address(m, body), n = mbd_body_dof_count(m, body);
    printf("  %*s%-*s  %-*s  %-*s  %-9s  %-*.6g", 2 * depth, "", wbody - 2 * depth,
           mbd_body_name(m, body), wparent, pname, wjoint, jname, joint_type_name(d.joint),
           n > 0 ? 12 : 1, d.mass);
    for (int k = 0; k < n; k++)
        printf(" %s", mbd_model_dof_name(m, a + k));
    printf("\n");
    int nb = mbd_model_body_count(m);
    for (int c = body + 1; c < nb; c++)
        if (mbd_body_parent(m, c) == body)
            print_subtree(m, c, depth + 1, wbody, wparent, wjoint);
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

    /* column widths; depth is bounded by the body count */
    int *depth = calloc((size_t)nb + 1, sizeof *depth);
    if (!depth) {
        fprintf(stderr, "mbd info: out of memory\n");
        mbd_model_free(m);
        return EXIT_INPUT;
    }
    int wbody = 4, wparent = 6, wjoint = 5;
    for (int b = 0; b < nb; b++) {
        mbd_body_def d;
        mbd_body_def_get(m, b, &d);
        int p = mbd_body_parent(m, b);
        depth[b] = p == MBD_WORLD ? 0 : depth[p] + 1;
        int w = 2 * depth[b] + text_width(mbd_body_name(m, b));
        wbody = w > wbody ? w : wbody;
        w = p == MBD_WORLD ? 5 : text_width(mbd_body_name(m, p));
        wparent = w > wparent ? w : wparent;
        w = d.joint == MBD_JOINT_FIXED ? 1 : text_width(d.joint_name);
        wjoint = w > wjoint ? w : wjoint;
    }
    free(depth);

    printf("model:      %s\n", o->model);
    printf("bodies:     %d\n", nb);
    printf("nq:         %d\n", nq);
    printf("nv:         %d\n", nv);
    printf("total mass: %.15g kg\n", mbd_model_total_mass(m));
    printf("gravity:    %.15g %.15g %.15g m/s^2\n", g[0], g[1], g[2]);
    printf("\ntree:\n");
    printf("  %-*s  %-*s  %-*s  %-9s  %-12s DOFs\n", wbody, "body", wparent, "parent", wjoint,
           "joint", "type", "mass");
    for (int b = 0; b < nb; b++)
        if (mbd_body_parent(m, b) == MBD_WORLD)
            print_subtree(m, b, 0, wbody, wparent, wjoint);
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
