/* The command-line side shared by levsim validate, sweep and fit (see
 * validate_common.h). */
#define _POSIX_C_SOURCE 200809L
#include "validate_common.h"
#include "cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int vc_threads(double n)
{
    if (n >= 1.0)
        return n > LEV_THREADS_MAX ? LEV_THREADS_MAX : (int)n;
    return lev_threads_online();
}

void vc_progress(void *ctx, size_t done, size_t total)
{
    const char *label = ctx;
    if (!label || !isatty(STDERR_FILENO) || !total)
        return;
    if (done >= total) {
        fprintf(stderr, "\r%s: %zu/%zu done%20s\r", label, done, total, "");
        fprintf(stderr, "%60s\r", "");
    } else {
        fprintf(stderr, "\r%s: %zu/%zu (%.0f %%)", label, done, total,
                100.0 * (double)done / (double)total);
    }
    fflush(stderr);
}

/* ---- mapping and trips ----------------------------------------------- */

int vc_mapping(const char *file, char *const *columns, int ncolumns,
               lev_log_mapping *m, lev_error *err)
{
    lev_log_mapping_init(m);
    if (file) {
        int rc = cli_note_input(file, err);
        if (!rc)
            rc = lev_log_mapping_load(file, m, err);
        if (rc)
            return rc;
    }
    for (int i = 0; i < ncolumns; i++) {
        int rc = lev_log_mapping_set(m, columns[i], "--column", 0, err);
        if (rc)
            return rc;
    }
    return LEV_OK;
}

size_t vc_load_trips(char **paths, size_t n, const lev_log_mapping *m,
                     const lev_trip_options *o, int nthreads,
                     lev_trip *trips, int *status, lev_error *errs)
{
    unsigned char *skip = calloc(n ? n : 1, 1);
    if (!skip) {
        for (size_t i = 0; i < n; i++) {
            lev_error_clear(&errs[i]);
            snprintf(errs[i].message, sizeof errs[i].message,
                     "%s: out of memory", paths[i]);
            status[i] = LEV_E_NOMEM;
        }
        return 0;
    }
    /* "-" is standard input, read once */
    const char **use = calloc(n ? n : 1, sizeof *use);
    int dashes = 0;
    for (size_t i = 0; use && i < n; i++) {
        status[i] = cli_note_input(paths[i], &errs[i]);
        use[i] = cli_input_path(paths[i]);
        if (use[i] != paths[i]) {
            if (dashes++ && !status[i]) {
                lev_error_clear(&errs[i]);
                snprintf(errs[i].message, sizeof errs[i].message,
                         "-: standard input is given twice: it can be read once");
                status[i] = LEV_E_INVALID;
            }
        }
        skip[i] = status[i] != LEV_OK;
    }
    size_t ok = use ? lev_trips_load(use, n, skip, m, o, nthreads, trips, status,
                                     errs, n > 4 ? vc_progress : NULL,
                                     "reading logs")
                    : 0;
    free(use);
    free(skip);
    return ok;
}

/* ---- the options ---------------------------------------------------- */
#include "log_cli.h"

#define VC_CLI_OPTIONS_MAX 64

int vc_cli_parse(const char *cmd, int argc, char **argv,
                 const cli_option *extra, const char *help, vc_cli *c)
{
    memset(c, 0, sizeof *c);
    c->dt = 1.0;
    c->grade_window_m = 100.0;
    c->soc0 = NAN;
    const cli_option common[] = {
        {"--log", CLI_LIST, &c->logs},
        {"--mapping", CLI_STRING, &c->mapping},
        {"--column", CLI_LIST, &c->columns},
        {"--dt", CLI_NUMBER, &c->dt},
        {"--filter", CLI_LIST, &c->filters},
        {"--no-filter", CLI_FLAG, &c->no_filter},
        {"--no-grade", CLI_FLAG, &c->no_grade},
        {"--grade-window-m", CLI_NUMBER, &c->grade_window_m},
        {"--soc0-from", CLI_STRING, &c->soc0_from},
        {"--soc0", CLI_NUMBER, &c->soc0},
        {"--vehicle", CLI_STRING, &c->vehicle},
        {"--set", CLI_LIST, &c->sets},
        {"--threads", CLI_NUMBER, &c->threads},
        {NULL, 0, NULL}};
    cli_option all[VC_CLI_OPTIONS_MAX];
    int n = 0;
    for (const cli_option *o = common; o->name; o++)
        all[n++] = *o;
    for (const cli_option *o = extra; o && o->name && n < VC_CLI_OPTIONS_MAX - 1;
         o++)
        all[n++] = *o;
    all[n].name = NULL;
    all[n].kind = 0;
    all[n].dst = NULL;
    /* the arguments that are not options (nor an option's value) are logs */
    char **args = malloc((size_t)(argc + 1) * sizeof *args);
    if (!args) {
        fprintf(stderr, "levsim %s: out of memory\n", cmd);
        return -1;
    }
    int nargs = 0;
    args[nargs++] = argv[0];
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (a[0] == '-' && a[1] != '\0') {
            args[nargs++] = argv[i];
            const cli_option *o = all;
            while (o->name && strcmp(o->name, a))
                o++;
            if (o->name && i + 1 < argc &&
                (o->kind != CLI_FLAG || cli_is_eq_value(argv[i + 1])))
                args[nargs++] = argv[++i]; /* a value, or a switch's =yes/no */
            continue;
        }
        if (c->logs.n >= CLI_LIST_MAX) {
            fprintf(stderr, "levsim %s: more than %d logs\n", cmd,
                    CLI_LIST_MAX);
            free(args);
            return -1;
        }
        c->logs.item[c->logs.n++] = argv[i];
    }
    args[nargs] = NULL;
    /* --log items parsed below come after the plain arguments */
    cli_list plain = c->logs;
    c->logs.n = 0;
    int rc = cli_parse_options(cmd, nargs, args, all, help);
    free(args);
    if (rc)
        return rc;
    for (int i = 0; i < plain.n; i++) {
        if (c->logs.n >= CLI_LIST_MAX) {
            fprintf(stderr, "levsim %s: more than %d logs\n", cmd,
                    CLI_LIST_MAX);
            return -1;
        }
        c->logs.item[c->logs.n++] = plain.item[i];
    }
    c->soc0_given = isfinite(c->soc0);
    return 0;
}

int vc_cli_plan(const vc_cli *c, const char *const *outs, int nouts)
{
    const char **ins = calloc((size_t)c->logs.n + 2, sizeof *ins);
    if (!ins) {
        fputs("levsim: out of memory\n", stderr);
        return -1;
    }
    for (int i = 0; i < c->logs.n; i++)
        ins[i] = c->logs.item[i];
    ins[c->logs.n] = cli_vehicle_file(c->vehicle);
    ins[c->logs.n + 1] = c->mapping;
    int bad = cli_plan_outputs(outs, nouts, ins, c->logs.n + 2);
    free(ins);
    return bad;
}

int vc_cli_setup(const char *cmd, vc_cli *c, lev_vehicle *veh,
                 lev_log_mapping *map, lev_trip_options *to,
                 lev_validate_options *vo)
{
    lev_error err;
    lev_error_clear(&err);
    lev_trip_options_default(to);
    lev_validate_options_default(vo);
    if (!(c->dt > 0.0 && c->dt <= 10.0)) {
        fprintf(stderr, "levsim %s: --dt must be > 0 and <= 10 s\n", cmd);
        return EXIT_USAGE;
    }
    if (!(c->grade_window_m > 0.0)) {
        fprintf(stderr, "levsim %s: --grade-window-m must be > 0\n", cmd);
        return EXIT_USAGE;
    }
    if (c->threads < 0.0 || (c->threads != 0.0 && c->threads != floor(c->threads))) {
        fprintf(stderr, "levsim %s: --threads must be a whole number >= 1\n",
                cmd);
        return EXIT_USAGE;
    }
    if (c->no_filter && c->filters.n) {
        fprintf(stderr, "levsim %s: --filter and --no-filter together\n", cmd);
        return EXIT_USAGE;
    }
    to->dt_s = c->dt;
    to->grade = !c->no_grade;
    to->grade_window_m = c->grade_window_m;
    if (c->no_filter) {
        to->nfilter = 0;
    } else if (c->filters.n) {
        lev_filter_spec chain[CLI_FILTERS_MAX];
        int nchain = 0;
        if (cli_parse_filters(cmd, &c->filters, 0, chain, &nchain))
            return EXIT_USAGE;
        if (nchain > LEV_TRIP_FILTERS_MAX) {
            fprintf(stderr, "levsim %s: at most %d filters\n", cmd,
                    LEV_TRIP_FILTERS_MAX);
            return EXIT_USAGE;
        }
        to->nfilter = nchain;
        memcpy(to->filter, chain, (size_t)nchain * sizeof *chain);
    }
    if (c->soc0_from) {
        if (!strcmp(c->soc0_from, "auto"))
            vo->soc0_source = LEV_SOC0_AUTO;
        else if (!strcmp(c->soc0_from, "log"))
            vo->soc0_source = LEV_SOC0_LOG;
        else if (!strcmp(c->soc0_from, "voltage"))
            vo->soc0_source = LEV_SOC0_VOLTAGE;
        else {
            fprintf(stderr, "levsim %s: --soc0-from '%s': use log, voltage or "
                            "auto (or --soc0 X)\n",
                    cmd, c->soc0_from);
            return EXIT_USAGE;
        }
    }
    if (c->soc0_given) {
        if (c->soc0_from) {
            fprintf(stderr, "levsim %s: --soc0 and --soc0-from together\n",
                    cmd);
            return EXIT_USAGE;
        }
        if (!(c->soc0 > 0.0 && c->soc0 <= 1.0)) {
            fprintf(stderr, "levsim %s: --soc0 must be in (0, 1]\n", cmd);
            return EXIT_USAGE;
        }
        vo->soc0_source = LEV_SOC0_GIVEN;
        vo->soc0 = c->soc0;
    }
    lev_vehicle_derived derived;
    int st = cli_load_vehicle(c->vehicle, c->sets.item, c->sets.n, veh,
                              &derived, &err);
    if (!st)
        st = vc_mapping(c->mapping, c->columns.item, c->columns.n, map, &err);
    if (st) {
        vc_print_error(cmd, &err, st);
        return strcmp(err.file, "--column") == 0 ? EXIT_USAGE : EXIT_INPUT;
    }
    return EXIT_OK_;
}

size_t vc_cli_load(const char *cmd, char **paths, size_t n,
                   const lev_log_mapping *m, const lev_trip_options *o,
                   int nthreads, lev_trip *trips, int *status)
{
    lev_error *errs = calloc(n ? n : 1, sizeof *errs);
    if (!errs) {
        fprintf(stderr, "levsim %s: out of memory\n", cmd);
        for (size_t i = 0; i < n; i++)
            status[i] = LEV_E_NOMEM;
        return 0;
    }
    size_t ok = vc_load_trips(paths, n, m, o, nthreads, trips, status, errs);
    for (size_t i = 0; i < n; i++)
        if (status[i]) {
            if (!strstr(errs[i].message, paths[i]))
                fprintf(stderr, "levsim %s: %s: %s\n", cmd, paths[i],
                        errs[i].message[0] ? errs[i].message
                                           : lev_status_name(status[i]));
            else
                vc_print_error(cmd, &errs[i], status[i]);
        }
    free(errs);
    return ok;
}

void vc_cli_describe(char *buf, size_t size, const lev_trip_options *to)
{
    char chain[256];
    cli_filter_chain_text(to->filter, to->nfilter, chain, sizeof chain);
    if (to->grade)
        snprintf(buf, size, "step %g s, filter %s, grade from the altitude over "
                 "%g m", to->dt_s, chain, to->grade_window_m);
    else
        snprintf(buf, size, "step %g s, filter %s, no grade", to->dt_s, chain);
}

void vc_print_error(const char *cmd, const lev_error *e, int status)
{
    fprintf(stderr, "levsim %s: %s\n", cmd,
            e && e->message[0] ? e->message : lev_status_name(status));
}

void vc_num(FILE *f, int width, int prec, int sign, double x)
{
    if (!isfinite(x))
        fprintf(f, "%*s", width, "-");
    else if (sign)
        fprintf(f, "%+*.*f", width, prec, x);
    else
        fprintf(f, "%*.*f", width, prec, x);
}

