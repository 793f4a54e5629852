/* levsim command-line tool: dispatches to the subcommands listed in
 * commands.def. */
#include "cli.h"

#include <stdlib.h>
#include <string.h>

typedef struct {
    const char *name;
    int (*fn)(int, char **);
    const char *summary;
} command;

static const command COMMANDS[] = {
#define X(name, fn, summary) {name, fn, summary},
#include "commands.def"
#undef X
};
#define NCOMMANDS (sizeof COMMANDS / sizeof *COMMANDS)

static void usage(FILE *f)
{
    fputs("levsim " LEVSIM_VERSION
          " - energy, state of charge and range of light electric vehicles\n"
          "\nusage: levsim COMMAND [options]\n\ncommands:\n", f);
    for (size_t i = 0; i < NCOMMANDS; i++)
        fprintf(f, "  %-10s %s\n", COMMANDS[i].name, COMMANDS[i].summary);
    fputs("\n  levsim COMMAND --help   explains every option of a command\n"
          "  levsim --version        prints the version\n"
          "\nWith no options, 'levsim run' simulates the default vehicle (the "
          "thesis\nL7e quadricycle, 'quadricycle') on the ECE-15 cycle.\n"
          "\nexit status: 0 ok, 1 usage error, 2 input that cannot be used,\n"
          "3 battery depleted during the run, 4 output that cannot be "
          "written\n", f);
}

static const command *find(const char *name)
{
    for (size_t i = 0; i < NCOMMANDS; i++)
        if (strcmp(COMMANDS[i].name, name) == 0)
            return &COMMANDS[i];
    return NULL;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return EXIT_USAGE;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h") || !strcmp(cmd, "help")) {
        const command *c = argc > 2 ? find(argv[2]) : NULL;
        if (c && !strcmp(cmd, "help")) {
            char help[] = "--help";
            char *sub[] = {argv[2], help, NULL};
            return c->fn(2, sub);
        }
        usage(stdout);
        return EXIT_OK_;
    }
    if (!strcmp(cmd, "--version")) {
        printf("levsim %s\n", LEVSIM_VERSION);
        return EXIT_OK_;
    }
    const command *c = find(cmd);
    if (c) {
        /* --option=value is --option value, for every command */
        char **av = malloc((size_t)(2 * argc + 1) * sizeof *av);
        if (!av) {
            fputs("levsim: out of memory\n", stderr);
            return EXIT_INPUT;
        }
        int ac = 0;
        for (int i = 1; i < argc; i++) {
            char *eq = argv[i][0] == '-' && argv[i][1] == '-' ? strchr(argv[i], '=') : NULL;
            if (eq && eq > argv[i] + 2) {
                *eq = '\0';
                av[ac++] = argv[i];
                av[ac++] = eq + 1;
                cli_mark_eq_value(eq + 1);
            } else {
                av[ac++] = argv[i];
            }
        }
        av[ac] = NULL;
        int rc = c->fn(ac, av);
        free(av);
        /* what was printed must have reached standard output */
        if (cli_stdout_check() && rc == EXIT_OK_)
            rc = EXIT_OUTPUT;
        return rc;
    }
    fprintf(stderr, "levsim: unknown command '%s' (see levsim --help)\n", cmd);
    return EXIT_USAGE;
}
