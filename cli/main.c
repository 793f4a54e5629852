/* levsim command-line tool: dispatches to the subcommands. */
#include "cli.h"

#include <string.h>

static const char USAGE[] =
    "levsim " LEVSIM_VERSION
    " - energy, state of charge and range of light electric vehicles\n"
    "\n"
    "usage: levsim COMMAND [options]\n"
    "\n"
    "commands:\n"
    "  run       simulate a vehicle on a drive cycle: summary, per-step CSV, JSON\n"
    "  cycles    list the built-in drive cycles\n"
    "  vehicle   print a vehicle (preset or file, with overrides) as a vehicle file\n"
    "\n"
    "  levsim COMMAND --help   explains every option of a command\n"
    "  levsim --version        prints the version\n"
    "\n"
    "With no options, 'levsim run' simulates the default vehicle (the thesis\n"
    "L7e quadricycle, 'quadricycle') on the ECE-15 cycle.\n"
    "\n"
    "exit status: 0 ok, 1 usage error, 2 input that cannot be used,\n"
    "3 battery depleted during the run, 4 output that cannot be written\n";

int main(int argc, char **argv)
{
    if (argc < 2) {
        fputs(USAGE, stderr);
        return EXIT_USAGE;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h") || !strcmp(cmd, "help")) {
        if (argc > 2 && strcmp(cmd, "help") == 0) {
            char help[] = "--help";
            char *sub[] = {argv[2], help, NULL};
            if (!strcmp(argv[2], "run"))
                return cmd_run(2, sub);
            if (!strcmp(argv[2], "cycles"))
                return cmd_cycles(2, sub);
            if (!strcmp(argv[2], "vehicle"))
                return cmd_vehicle(2, sub);
        }
        fputs(USAGE, stdout);
        return EXIT_OK_;
    }
    if (!strcmp(cmd, "--version")) {
        printf("levsim %s\n", LEVSIM_VERSION);
        return EXIT_OK_;
    }
    if (!strcmp(cmd, "run"))
        return cmd_run(argc - 1, argv + 1);
    if (!strcmp(cmd, "cycles"))
        return cmd_cycles(argc - 1, argv + 1);
    if (!strcmp(cmd, "vehicle"))
        return cmd_vehicle(argc - 1, argv + 1);
    fprintf(stderr, "levsim: unknown command '%s' (see levsim --help)\n", cmd);
    return EXIT_USAGE;
}
