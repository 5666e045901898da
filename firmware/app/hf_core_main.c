/// @file hf_core_main.c
/// hf-core: the controller core's functions as an offline command-line tool (docs/hf-core.md).
/// Dispatch is a table: one line per command.
#include <stdio.h>
#include <string.h>

#include "hf_core_cmds.h"

/// One sub-command.
typedef struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} hf_core_command_t;

static const hf_core_command_t k_commands[] = {
    {"describe", hf_core_cmd_describe, "configuration matrix T, weights W, limits, power groups"},
    {"alloc", hf_core_cmd_alloc, "allocate a force demand tau = X,Y,N over the thrusters"},
    {"estimate", hf_core_cmd_estimate, "EKF wave filter over measured poses (CSV in, CSV out)"},
};

static void usage(FILE *f)
{
    (void)fprintf(f, "usage: hf-core <command> [options]   (hf-core <command> --help)\n\n"
                     "commands:\n");
    for (size_t i = 0; i < sizeof k_commands / sizeof k_commands[0]; ++i) {
        (void)fprintf(f, "  %-10s %s\n", k_commands[i].name, k_commands[i].summary);
    }
    (void)fprintf(f, "\nexit status: 0 ok, 1 bad vessel file, 2 usage error. "
                     "JSON schemas: docs/hf-core.md\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return HF_CORE_EXIT_USAGE;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 ||
        strcmp(argv[1], "help") == 0) {
        usage(stdout);
        return HF_CORE_EXIT_OK;
    }
    for (size_t i = 0; i < sizeof k_commands / sizeof k_commands[0]; ++i) {
        if (strcmp(argv[1], k_commands[i].name) == 0) {
            return k_commands[i].run(argc - 1, argv + 1);
        }
    }
    (void)fprintf(stderr, "hf-core: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return HF_CORE_EXIT_USAGE;
}
