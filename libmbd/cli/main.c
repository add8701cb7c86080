/*
 * main.c - the mbd command: model summaries, inverse dynamics, mass matrices and forward
 * dynamics of URDF models over CSV trajectories, simulation from an initial state and
 * identification of the inertial parameters from measurements.
 * Built on the public headers only.
 *
 * Exit codes: 0 success, 1 bad input (file, model, row), 2 usage. docs/cli.md has the
 * columns and the sign conventions.
 */
#include "cli.h"

#include <stdio.h>
#include <string.h>

/* the Makefile passes the release; a build without it says so */
#ifndef MBD_CLI_VERSION
#define MBD_CLI_VERSION "unknown"
#endif

int main(int argc, char **argv)
{
    if (argc < 2) {
        fputs(cli_help_top, stderr);
        return EXIT_USAGE;
    }
    const char *a = argv[1];
    if (strcmp(a, "--version") == 0) {
        printf("mbd %s (libmbd %s)\n", MBD_CLI_VERSION, MBD_CLI_VERSION);
        return EXIT_OK;
    }
    if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
        fputs(cli_help_top, stdout);
        return EXIT_OK;
    }
    if (strcmp(a, "help") == 0) {
        if (argc == 2) {
            fputs(cli_help_top, stdout);
            return EXIT_OK;
        }
        int c = cli_find_command(argv[2]);
        if (c < 0 || argc > 3) {
            fprintf(stderr, "mbd help: unknown command '%s'\ntry 'mbd --help'\n", argv[2]);
            return EXIT_USAGE;
        }
        fputs(cli_command_help((command)c), stdout);
        return EXIT_OK;
    }
    int c = cli_find_command(a);
    if (c < 0) {
        fprintf(stderr, "mbd: unknown command '%s'\ntry 'mbd --help'\n", a);
        return EXIT_USAGE;
    }
    cli_options o;
    int rc = cli_parse_options((command)c, argc - 2, argv + 2, &o);
    if (rc >= 0)
        return rc;
    if (c == CMD_INFO)
        return cmd_info(&o);
    if (c == CMD_IDENTIFY)
        return cmd_identify(&o);
    return c == CMD_SIMULATE ? cmd_simulate(&o) : cmd_rows(&o);
}
