/* The levsim command: shared declarations of its subcommands and outputs. */
#ifndef LEVSIM_CLI_H
#define LEVSIM_CLI_H

#include "levsim/levsim.h"
#include "levsim/procedure.h"

#include <stdint.h>
#include <stdio.h>

/* Exit codes of the command. */
enum {
    EXIT_OK_ = 0,
    EXIT_USAGE = 1,    /* wrong options                              */
    EXIT_INPUT = 2,    /* a file or value that cannot be used         */
    EXIT_DEPLETED = 3, /* the battery ran out: results up to there   */
    EXIT_OUTPUT = 4    /* an output file could not be written        */
};

/* Every subcommand: argv[0] is its name; returns the exit status. */
#define X(name, fn, summary) int fn(int argc, char **argv);
#include "commands.def"
#undef X

/* Resolves --vehicle (preset name or file) and applies --set overrides. */
int cli_load_vehicle(const char *spec, char **sets, int nsets, lev_vehicle *v,
                     lev_vehicle_derived *derived, lev_error *err);

/* Resolves --cycle (built-in name or CSV file). */
/* The temperature options of run, range, plot and report: --thermal (the
 * vehicle's thermal model on), --ambient-C T (on, at that ambient) and
 * --battery-temp0-C T (on, the pack starting at T; NAN: at the ambient).
 * Pass NAN / 0 for options not given.  Checks the range (-60 to 80 °C) and
 * prints the error: returns -1 on a bad value, else 0 with veh and o set. */
int cli_thermal_options(const char *cmd, lev_vehicle *veh, lev_run_options *o,
                        int thermal, double ambient_C, double temp0_C);

int cli_load_cycle(const char *spec, double dt_s, lev_cycle *c, lev_error *err);

/* Parses a finite number for option opt of command cmd; prints the error
 * and returns -1 when it is not one. */
int cli_parse_double(const char *cmd, const char *opt, const char *s,
                     double *out);

/* Table-driven option parsing shared by the subcommands. */
enum { CLI_FLAG, CLI_STRING, CLI_NUMBER, CLI_LIST };
#define CLI_LIST_MAX 256
typedef struct cli_list {
    int n;
    char *item[CLI_LIST_MAX];
} cli_list;
typedef struct cli_option {
    const char *name; /* "--cycle"; the table ends with a NULL name */
    int kind;         /* CLI_FLAG: int*, CLI_STRING: const char**,
                         CLI_NUMBER: double*, CLI_LIST: cli_list*      */
    void *dst;
} cli_option;

/* --option=value: main() splits it into --option and value for every
 * command and marks the value, so that a flag given a value (--quiet=yes,
 * --quiet=no) takes it instead of reading it as the next argument. */
void cli_mark_eq_value(const char *value);
/* 1 when p is such a value. */
int cli_is_eq_value(const char *p);
/* When argv[*i + 1] is the value of "--flag=value": reads it as yes/no
 * (yes, true, on, 1; no, false, off, 0) into *on, advances *i and returns
 * 1; returns -1 after printing an error for another word; 0 when the flag
 * has no value (*on untouched). */
int cli_flag_value(const char *cmd, int argc, char **argv, int *i, int *on);

/* Parses argv[1..argc) against opts.  Returns 0 when done, 1 when --help
 * printed the help text, -1 after printing a usage error. */
int cli_parse_options(const char *cmd, int argc, char **argv,
                      const cli_option *opts, const char *help);

/* The one output module (every file levsim writes, figures included).
 * A regular file (or a new one) is written to a unique temporary in its
 * folder (mkstemp; the mode of the file it replaces, else 0666 less the
 * umask), flushed, fsync'ed and renamed over the target: a failure never
 * leaves a truncated file under the final name.  Anything that is not a
 * regular file (a device, a FIFO, a terminal; "-" for standard output) is
 * written in place and never replaced; a symlink is written through, to
 * the file it names.  A target that is an input of the command
 * (cli_note_input) or another of its outputs is refused before anything
 * is written.  Temporaries are removed on every error and on SIGINT,
 * SIGTERM, SIGHUP and SIGXFSZ; one that a SIGKILL left (.NAME.PID.XXXXXX
 * of a process that is gone) is removed by the next run writing NAME.  Errors are printed with the path and the
 * reason; the caller exits EXIT_OUTPUT. */
typedef struct cli_out {
    FILE *f;
    char path[1024];   /* as given, for messages                        */
    char target[4096]; /* the file written: a symlink resolved           */
    char tmp[4096];    /* the temporary, or the target when in place     */
    int direct;        /* 1: written in place (not a regular file)       */
    int is_stdout;
} cli_out;

int cli_out_open(cli_out *o, const char *path);
/* Before anything is read or written: refuses (with the message
 * cli_out_open would give, later) an output that is the same file as
 * another output or as an existing input.  NULL entries are skipped.
 * Returns 0, or -1 (exit EXIT_OUTPUT). */
int cli_plan_outputs(const char *const *outs, int nouts,
                     const char *const *ins, int nins);
/* spec when --cycle / --vehicle would read it as a file, else NULL (a
 * built-in cycle or a preset is not an input file). */
const char *cli_cycle_file(const char *spec);
const char *cli_vehicle_file(const char *spec);
int cli_out_close(cli_out *o); /* 0 ok; on error removes the temporary */
/* Gives up the output: closes it and removes the temporary (a target
 * written in place is left as it is). */
void cli_out_abort(cli_out *o);
/* For a writer that opens the file itself by name (PLplot): closes o->f
 * and leaves o->tmp for it to write; cli_out_commit then renames it over
 * the target (refusing an empty file). */
void cli_out_release(cli_out *o);
int cli_out_commit(cli_out *o);
/* Records a file the command reads, so that no output replaces it, and
 * refuses one that is not a regular file (a FIFO or a device would block
 * or never end): LEV_OK, or LEV_E_IO with err filled.  "-" (standard
 * input) is accepted. */
int cli_note_input(const char *path, lev_error *err);

/* Reads standard input whole (at most 512 MiB) into a NUL-terminated
 * malloc'd buffer: LEV_OK or an error in err. */
int cli_read_stdin(char **text, lev_error *err);
/* The path a reader opens for an input argument: "-" is standard input. */
const char *cli_input_path(const char *path);
/* Writes s as a JSON string: quoted, escaped, bytes that are not UTF-8 as
 * U+FFFD; every JSON writer of levsim uses it for text. */
void cli_json_string(FILE *f, const char *s);
/* A JSON number, null when it is not finite. */
void cli_json_value(FILE *f, double x);
/* One member "  \"key\": number," of an object (no comma when last). */
void cli_json_num(FILE *f, const char *key, double x, int last);

/* Flushes standard output; 0, or -1 after a message naming the error. */
int cli_stdout_check(void);

/* x as "%.10g" writes it (lev_format_double: the same bytes, faster). */
void cli_put_g10(FILE *f, double x);

/* The files levsim report writes beside index.html, embedded at build time
 * (cmake/assets.cmake): vendor/uplot's and cli/report_page.js. */
struct cli_asset {
    const char *name;
    const unsigned char *data;
    size_t len;
};
const struct cli_asset *cli_assets(size_t *count);

int write_steps_csv(const char *path, const lev_step *steps, size_t n);
/* The same for a writer that streams the steps: begin writes the header,
 * each row one step (the writer keeps each column's last text). */
#define CLI_STEPS_CSV_NUMBERS 48
typedef struct cli_steps_csv {
    FILE *f;
    int have;
    uint64_t last[CLI_STEPS_CSV_NUMBERS];
    unsigned char len[CLI_STEPS_CSV_NUMBERS];
    char text[CLI_STEPS_CSV_NUMBERS][32];
} cli_steps_csv;
void cli_steps_csv_begin(cli_steps_csv *w, FILE *f);
void cli_steps_csv_row(cli_steps_csv *w, const lev_step *s);
/* The range test's repetitions (levsim range --table, the report's
 * range_table.csv): the columns of lev_range_row_key. */
int write_range_table_csv(const char *path, const lev_range_cycle *rows, size_t n);
int write_summary_json(const char *path, const lev_vehicle *v,
                       const lev_cycle *c, const lev_summary *s,
                       const lev_run_options *o, int status);
void print_summary(FILE *f, const lev_vehicle *v, const lev_cycle *c,
                   const lev_summary *s, const lev_run_options *o,
                   const lev_vehicle_derived *derived);

#endif
