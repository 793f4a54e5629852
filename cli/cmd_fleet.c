/* levsim fleet: runs a manifest of jobs on Dask through the Python package
 * (python/levsim/fleet.py): this command only starts it. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int is_dir(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

static const char HELP[] =
    "usage: levsim fleet --manifest JOBS.csv --out RESULTS.csv\n"
    "                    [--scheduler ADDRESS] [--workers N] [--batch N] [--serial]\n"
    "\n"
    "Runs every job of the manifest (one per row: job, vehicle, cycle or log and\n"
    "mapping, soc0, dt, set, set.KEY; docs/python.md) on Dask and writes one row\n"
    "per job: job, status, message, vehicle, cycle and every number of\n"
    "`levsim run --json`.  A failed job records its error with its row; the\n"
    "others go on.  Runs python3 -m levsim.fleet (the Python package, python/,\n"
    "with Dask: Debian's python3-distributed); LEVSIM_PYTHON names another\n"
    "interpreter.\n"
    "  --manifest FILE      the jobs (CSV)\n"
    "  --out FILE           the results (CSV, written whole or not at all)\n"
    "  --scheduler ADDRESS  a running Dask scheduler (tcp://host:8786); default:\n"
    "                       a local cluster of --workers processes (default 2)\n"
    "  --batch N            jobs per task (default about 8 tasks per worker)\n"
    "  --serial             run in one process, without Dask\n"
    "Exit status: 0 every job ran, 2 some job failed (its row says why), 1 usage.\n";

int cmd_fleet(int argc, char **argv)
{
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            fputs(HELP, stdout);
            return EXIT_OK_;
        }
    const char *py = getenv("LEVSIM_PYTHON");
    if (!py || !*py)
        py = "python3";
#ifdef LEVSIM_PYTHON_DIR
    /* from the build tree: the package beside this build's library */
    if (is_dir(LEVSIM_PYTHON_DIR "/levsim")) {
        const char *old = getenv("PYTHONPATH");
        size_t n = strlen(LEVSIM_PYTHON_DIR) + (old ? strlen(old) : 0) + 2;
        char *path = malloc(n);
        if (path) {
            snprintf(path, n, "%s%s%s", LEVSIM_PYTHON_DIR, old && *old ? ":" : "",
                     old && *old ? old : "");
            setenv("PYTHONPATH", path, 1);
            free(path);
        }
#ifdef LEVSIM_BUILD_LIBRARY
        if (!getenv("LEVSIM_LIBRARY") && access(LEVSIM_BUILD_LIBRARY, R_OK) == 0)
            setenv("LEVSIM_LIBRARY", LEVSIM_BUILD_LIBRARY, 1);
#endif
    }
#else
    (void)is_dir;
#endif
    char **av = calloc((size_t)argc + 3, sizeof *av);
    if (!av) {
        fputs("levsim fleet: out of memory\n", stderr);
        return EXIT_INPUT;
    }
    av[0] = (char *)py;
    av[1] = (char *)"-m";
    av[2] = (char *)"levsim.fleet";
    for (int i = 1; i < argc; i++)
        av[i + 2] = argv[i];
    fflush(stdout);
    execvp(py, av);
    fprintf(stderr,
            "levsim fleet: cannot run %s: %s; the fleet runs in Python 3 with "
            "the levsim package (pip install ./python) and Dask "
            "(python3-distributed); set LEVSIM_PYTHON to the interpreter\n",
            py, strerror(errno));
    free(av);
    return EXIT_INPUT;
}
