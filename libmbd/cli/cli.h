/*
 * cli.h - what the mbd tool's commands share: the command table, the parsed options, the
 * model loader and the CSV error reporter. Each command lives in its own file (info.c,
 * rows.c for id/mass/fd, simulate.c, identify.c); options.c parses the arguments and holds the help.
 */
#ifndef MBD_CLI_H
#define MBD_CLI_H

#include "csv.h"
#include "names.h"
#include "output.h"

#include "mbd.h"
#include "mbd_sim.h"
#include "mbd_urdf.h"

enum { EXIT_OK = 0, EXIT_INPUT = 1, EXIT_USAGE = 2 };

typedef enum command { CMD_INFO, CMD_ID, CMD_MASS, CMD_FD, CMD_SIMULATE, CMD_IDENTIFY } command;
enum { CMD_COUNT = CMD_IDENTIFY + 1 };

/* what mbd identify fits: the measured joint forces, the base wrench, or both */
typedef enum identify_source { FROM_TAU = 1, FROM_BASE = 2, FROM_BOTH = 3 } identify_source;

/* the base wrench's reference point and axes (mbd id) */
typedef enum wrench_ref { WRENCH_WORLD, WRENCH_ROOT, WRENCH_GIVEN } wrench_ref;

typedef struct cli_options {
    command cmd;
    const char *model;
    const char *input;
    const char *output;
    int precision;             /* significant digits; 0: the fewest that round-trip */
    mbd_urdf_options urdf;
    /* id, mass, fd */
    int threads;               /* 0: one per CPU */
    int ignore_unmatched;
    wrench_ref wrench_point, wrench_axes;
    double wrench_xyz[3];
    int derivatives;           /* id: also dtau/dq and dtau/dqd */
    /* identify */
    identify_source from;
    double sigma_tau, sigma_force, sigma_torque;   /* noise standard deviations */
    double prior_std;          /* 0: no prior */
    double rank_tol;           /* <= 0: the library's default */
    const char *base_out;      /* NULL: no base-parameter file */
    /* simulate */
    const char *q0, *qd0, *tau;
    double t_end, dt, rtol, atol;
    int has_t_end;
    mbd_integrator integrator;
} cli_options;

/* the command's name ("id") and its help text */
const char *cli_command_name(command cmd);
const char *cli_command_help(command cmd);
/* the command named name, or -1 */
int cli_find_command(const char *name);
extern const char cli_help_top[];

/* Parses a command's arguments (after the command name). Returns -1 when they are fine,
 * else the exit code (0 after --help, with the help printed). */
int cli_parse_options(command cmd, int argc, char **argv, cli_options *o);

/* Loads the model, prints its warnings on stderr. Returns 0 or EXIT_INPUT. */
int cli_load_model(const cli_options *o, mbd_model **model);

/* "NAME:LINE: message" on stderr for the reader's current record */
void cli_report(const csv_reader *r, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Reports the header's q., qd., qdd. and tau. columns that name no coordinate (q.) or DOF
 * of the model, with a hint when they look like a floating base. Returns 0, or -1 if there
 * are any and o does not accept them. */
int cli_check_unmatched(const csv_reader *r, const name_table *coords, const name_table *dofs,
                        const cli_options *o);

/* n zeroed doubles (at least one), or NULL */
double *cli_alloc_vec(int n);

int cmd_info(const cli_options *o);
int cmd_rows(const cli_options *o);   /* id, mass, fd */
int cmd_simulate(const cli_options *o);
int cmd_identify(const cli_options *o);

#endif /* MBD_CLI_H */
