/* Shared pieces of the log, filter and cvt subcommands (cmd_log.c,
 * cmd_filter.c, cmd_cvt.c): column mapping options, filter options,
 * reports and CSV outputs. */
#ifndef LEVSIM_LOG_CLI_H
#define LEVSIM_LOG_CLI_H

#include "cli.h"
#include "levsim/log.h"

#include <stdio.h>

#define CLI_FILTERS_MAX 16

/* Builds the column mapping from --mapping FILE (may be NULL) and the
 * --column assignments.  Returns a lev_status; err says why. */
int cli_log_mapping(const char *mapping_file, const cli_list *columns,
                    lev_log_mapping *m, lev_error *err);

/* Reads, maps and cleans a log; prints nothing. */
int cli_log_read_clean(const char *path, const char *mapping_file,
                       const cli_list *columns, const lev_clean_options *co,
                       lev_log *raw, lev_log *clean, lev_clean_report *rep,
                       lev_error *err);

/* Parses the --filter specs (plus --thesis, which appends sg:7:3) into
 * chain.  Prints the error and returns -1 on a bad spec. */
int cli_parse_filters(const char *cmd, const cli_list *specs, int thesis,
                      lev_filter_spec *chain, int *nchain);

/* "sg:7:3 then hampel:7:1.5" */
void cli_filter_chain_text(const lev_filter_spec *chain, int n, char *buf,
                           size_t size);

/* The figures of lev_filter_profile, one per line. */
void cli_print_filter_report(FILE *f, const char *chain_text,
                             const lev_filter_report *r);

/* Writes a drive cycle CSV that levsim run --cycle reads: time_s from 0,
 * speed_kmh, and optionally one more column (elevation_m or grade_rad) when
 * extra is not NULL.  Returns 0, or -1 after printing why. */
int cli_write_cycle_csv(const char *path, const double *time_s,
                        const double *speed_mps, const double *extra,
                        const char *extra_name, size_t n);

/* "a/b.csv" + 2 -> "a/b_part2.csv" */
void cli_part_path(const char *path, size_t part, char *buf, size_t size);

/* A number for a CSV field: empty when not finite. */
void cli_csv_num(FILE *f, double x);

#endif
