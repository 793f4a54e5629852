/* Resolving --vehicle and --cycle arguments, shared by the subcommands. */
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

static int is_file(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static int looks_like_path(const char *s)
{
    return strchr(s, '/') || strchr(s, '.') != NULL;
}

/* A spec that names a preset or a built-in cycle is that, even when a file
 * of that name lies in the current folder (write ./NAME for the file); one
 * that looks like a path is a file. */
static int names_builtin(const char *spec, const char *const *names,
                         int nocase)
{
    for (const char *const *n = names; *n; n++)
        if ((nocase ? strcasecmp(*n, spec) : strcmp(*n, spec)) == 0)
            return 1;
    return 0;
}

int cli_load_vehicle(const char *spec, char **sets, int nsets, lev_vehicle *v,
                     lev_vehicle_derived *derived, lev_error *err)
{
    int st;
    memset(derived, 0, sizeof *derived);
    if (!spec)
        spec = "quadricycle";
    st = lev_vehicle_spec_is_file(spec) ? cli_note_input(spec, err) : LEV_OK;
    if (!st)
        st = lev_vehicle_open(spec, v, derived, err);
    if (st)
        return st;
    for (int i = 0; i < nsets; i++) {
        st = lev_vehicle_set(v, sets[i], err);
        if (st)
            return st;
    }
    return lev_vehicle_check(v, nsets ? "--set" : spec, err);
}

int cli_thermal_options(const char *cmd, lev_vehicle *veh, lev_run_options *o,
                        int thermal, double ambient_C, double temp0_C)
{
    const char *names[2] = {"--ambient-C", "--battery-temp0-C"};
    double vals[2] = {ambient_C, temp0_C};
    for (int k = 0; k < 2; k++)
        if (!isnan(vals[k]) &&
            !(vals[k] >= LEV_TEMP_MIN_C && vals[k] <= LEV_TEMP_MAX_C)) {
            fprintf(stderr, "levsim %s: %s %g: not a temperature a road vehicle "
                    "meets (-60 to 80 °C)\n", cmd, names[k], vals[k]);
            return -1;
        }
    if (thermal || !isnan(ambient_C) || !isnan(temp0_C))
        veh->thermal = 1;
    if (!isnan(ambient_C))
        veh->ambient_C = ambient_C;
    if (o)
        o->battery_temp0_C = temp0_C;
    return 0;
}

const char *cli_cycle_file(const char *spec)
{
    if (!spec || strcmp(spec, "-") == 0)
        return NULL;
    return !names_builtin(spec, lev_cycle_builtin_names(), 1) &&
                   (is_file(spec) || looks_like_path(spec))
               ? spec
               : NULL;
}

const char *cli_vehicle_file(const char *spec)
{
    return spec && lev_vehicle_spec_is_file(spec) ? spec : NULL;
}

int cli_load_cycle(const char *spec, double dt_s, lev_cycle *c, lev_error *err)
{
    if (!spec)
        spec = "ECE15";
    if (strcmp(spec, "-") == 0) { /* a CSV cycle on standard input */
        char *text;
        int st = cli_read_stdin(&text, err);
        if (st)
            return st;
        st = lev_cycle_parse_csv(text, "standard input", dt_s, c, err);
        free(text);
        return st;
    }
    if (cli_cycle_file(spec)) {
        int st = cli_note_input(spec, err);
        return st ? st : lev_cycle_load(spec, dt_s, c, err);
    }
    return lev_cycle_builtin(spec, dt_s, c, err);
}

int cli_parse_double(const char *cmd, const char *opt, const char *s,
                     double *out)
{
    char *end;
    errno = 0;
    double x = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !isfinite(x)) {
        fprintf(stderr, "levsim %s: %s: '%s' is not a finite number\n", cmd,
                opt, s);
        return -1;
    }
    *out = x;
    return 0;
}

/* The values main() split off "--option=value" (pointers into argv). */
static const char *g_eq_values[64];
static int g_neq;

void cli_mark_eq_value(const char *value)
{
    if (g_neq < (int)(sizeof g_eq_values / sizeof g_eq_values[0]))
        g_eq_values[g_neq++] = value;
}

int cli_is_eq_value(const char *p)
{
    for (int k = 0; k < g_neq; k++)
        if (g_eq_values[k] == p)
            return 1;
    return 0;
}

int cli_flag_value(const char *cmd, int argc, char **argv, int *i, int *on)
{
    if (*i + 1 >= argc)
        return 0;
    const char *v = argv[*i + 1];
    if (!cli_is_eq_value(v))
        return 0;
    static const char *const yes[] = {"yes", "true", "on", "1"};
    static const char *const no[] = {"no", "false", "off", "0"};
    for (int k = 0; k < 4; k++) {
        if (!strcmp(v, yes[k]) || !strcmp(v, no[k])) {
            *on = !strcmp(v, yes[k]);
            (*i)++;
            return 1;
        }
    }
    fprintf(stderr, "levsim %s: %s=%s: a switch is yes or no (or give %s "
            "alone)\n", cmd, argv[*i], v, argv[*i]);
    return -1;
}

int cli_parse_options(const char *cmd, int argc, char **argv,
                      const cli_option *opts, const char *help)
{
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(help, stdout);
            return 1;
        }
        const cli_option *o = opts;
        while (o->name && strcmp(o->name, a))
            o++;
        if (!o->name) {
            fprintf(stderr, "levsim %s: unknown option '%s' (see levsim %s "
                    "--help)\n", cmd, a, cmd);
            return -1;
        }
        if (o->kind == CLI_FLAG) {
            int on = 1;
            if (cli_flag_value(cmd, argc, argv, &i, &on) < 0)
                return -1;
            *(int *)o->dst = on;
            continue;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "levsim %s: missing value for option %s\n", cmd, a);
            return -1;
        }
        const char *val = argv[++i];
        switch (o->kind) {
        case CLI_STRING:
            *(const char **)o->dst = val;
            break;
        case CLI_NUMBER:
            if (cli_parse_double(cmd, a, val, (double *)o->dst))
                return -1;
            break;
        case CLI_LIST: {
            cli_list *l = o->dst;
            if (l->n >= CLI_LIST_MAX) {
                fprintf(stderr, "levsim %s: %s given more than %d times\n",
                        cmd, a, CLI_LIST_MAX);
                return -1;
            }
            l->item[l->n++] = (char *)val;
            break;
        }
        default:
            break;
        }
    }
    return 0;
}
