/* The command-line side shared by levsim validate, sweep and fit
 * (cmd_validate.c, cmd_sweep.c, cmd_fit.c): their options, the vehicle and
 * trips they set up, the progress they show.  The engine that runs trips
 * and grids in parallel is the library's (levsim/batch.h). */
#ifndef LEVSIM_VALIDATE_COMMON_H
#define LEVSIM_VALIDATE_COMMON_H

#include "levsim/batch.h"
#include "levsim/validate.h"

#include <stddef.h>

/* Threads to use: n >= 1 as given (at most LEV_THREADS_MAX), else the
 * online CPUs. */
int vc_threads(double n);

/* A lev_progress_fn: with ctx a label (const char *) and stderr a
 * terminal, shows "label: done/total" on stderr, and clears it at the
 * end. */
void vc_progress(void *ctx, size_t done, size_t total);

/* Reads the mapping file (may be NULL) and the "q=col[:unit]" assignments
 * into m. */
int vc_mapping(const char *file, char *const *columns, int ncolumns,
               lev_log_mapping *m, lev_error *err);

/* Notes every path as an input (no output may replace it; a FIFO or a
 * device is refused before any thread could block on it), then loads the
 * others with lev_trips_load.  Returns how many loaded. */
size_t vc_load_trips(char **paths, size_t n, const lev_log_mapping *m,
                     const lev_trip_options *o, int nthreads,
                     lev_trip *trips, int *status, lev_error *errs);

/* ---- the options ------------------------------------------------------ */
#include "cli.h"

#include <stdio.h>

/* The options every one of the three commands takes. */
typedef struct vc_cli {
    const char *vehicle, *mapping, *soc0_from;
    cli_list sets, columns, filters, logs;
    double dt, grade_window_m, soc0, threads;
    int no_filter, no_grade, soc0_given;
} vc_cli;

/* Their help text. */
#define VC_TRIP_HELP                                                          \
    "trips (every argument that is not an option is a log file):\n"          \
    "  --log FILE           a log (repeatable; or give the files as arguments)\n" \
    "  --mapping FILE       column mapping file (docs/logs.md), e.g.\n"      \
    "                       data/logs/changchun.map\n"                       \
    "  --column Q=COL[:U]   map one column (repeatable; after --mapping)\n"  \
    "  --dt S               simulation step, s; default 1\n"                 \
    "  --filter SPEC        filter the logged speed (repeatable, in order):\n" \
    "                       ma:W, ma-centred:W, hampel:W:T, sg:W:ORDER;\n"    \
    "                       default the thesis's sg:7:3\n"                   \
    "  --no-filter          simulate the logged speed as it is\n"           \
    "  --no-grade           ignore the altitude (default: road grade from it\n" \
    "                       over --grade-window-m, default 100 m)\n"        \
    "  --grade-window-m L   the grade's window of road, m\n"                 \
    "  --soc0-from SRC      initial SOC from: log (the first measured SOC),\n" \
    "                       voltage (the vehicle's OCV - I R at the first\n" \
    "                       measured voltage), auto (default: log, else\n"  \
    "                       voltage, else SOC 1)\n"                         \
    "  --soc0 X             start every trip from SOC X instead\n"          \
    "vehicle and threads:\n"                                                 \
    "  --vehicle NAME|FILE  preset (quadricycle, quadricycle-initial, twizy,\n" \
    "                       changchun) or vehicle file; default quadricycle\n" \
    "  --set KEY=VALUE      override one vehicle value (repeatable)\n"      \
    "  --threads N          threads; default the number of processors\n"

/* Parses argv against the shared options plus `extra` (NULL-terminated,
 * may be NULL); arguments that are not options are logs, added to
 * c->logs.  Returns as cli_parse_options. */
int vc_cli_parse(const char *cmd, int argc, char **argv,
                 const cli_option *extra, const char *help, vc_cli *c);

/* cli_plan_outputs for the outputs of validate, sweep or fit, with the
 * logs, the vehicle file and the mapping as the inputs.  0, or -1 (exit
 * EXIT_OUTPUT). */
int vc_cli_plan(const vc_cli *c, const char *const *outs, int nouts);

/* The vehicle, the mapping and the trip and validation options from c.
 * Prints what is wrong; returns an exit status (EXIT_OK_ when usable). */
int vc_cli_setup(const char *cmd, vc_cli *c, lev_vehicle *veh,
                 lev_log_mapping *map, lev_trip_options *to,
                 lev_validate_options *vo);

/* Loads the trips, printing "levsim CMD: message" for each that fails.
 * Returns how many loaded. */
size_t vc_cli_load(const char *cmd, char **paths, size_t n,
                   const lev_log_mapping *m, const lev_trip_options *o,
                   int nthreads, lev_trip *trips, int *status);

/* "filter sg:7:3, grade from the altitude over 100 m" */
void vc_cli_describe(char *buf, size_t size, const lev_trip_options *to);

/* Prints "levsim CMD: message" (the status name when there is none). */
void vc_print_error(const char *cmd, const lev_error *e, int status);

/* A number for a table: "%+*.*f" or "-" centred when not finite. */
void vc_num(FILE *f, int width, int prec, int sign, double x);
#endif
