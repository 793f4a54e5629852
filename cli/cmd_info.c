/* levsim cycles / levsim vehicle: what is built in, and a resolved vehicle. */
#include "cli.h"

#include <stdlib.h>
#include <string.h>

int cmd_cycles(int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            puts("usage: levsim cycles\n\nLists the built-in drive cycles "
                 "(name and description). Use a name with\n'levsim run "
                 "--cycle NAME'; names are case-insensitive. Sources and "
                 "licences:\ndata/cycles/SOURCES.md.");
            return EXIT_OK_;
        }
        fprintf(stderr, "levsim cycles: unknown option '%s'\n", argv[i]);
        return EXIT_USAGE;
    }
    for (const char *const *n = lev_cycle_builtin_names(); *n; n++) {
        const char *d = lev_cycle_builtin_describe(*n);
        printf("%-22s %s\n", *n, d ? d : "");
    }
    return EXIT_OK_;
}

int cmd_vehicle(int argc, char **argv)
{
    const char *spec = NULL;
    int nsets = 0, ngets = 0, keys = 0;
    char **sets = calloc((size_t)argc + 1, sizeof *sets);
    char **gets = calloc((size_t)argc + 1, sizeof *gets);
    if (!sets || !gets) {
        free(sets);
        free(gets);
        return EXIT_INPUT;
    }
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            puts("usage: levsim vehicle [--vehicle NAME|FILE] [--set KEY=VALUE]...\n"
                 "                      [--keys | --get KEY...]\n\n"
                 "Prints the vehicle, after the file and the overrides, as a "
                 "complete vehicle\nfile (every key, maps inline) that "
                 "'levsim run --vehicle FILE' reads back.\nValues derived "
                 "from others are listed on stderr.\n\n"
                 "  --keys      instead, every key of the vehicle file: kind, unit, allowed\n"
                 "              range and the vehicle's value (docs/vehicle-file.md)\n"
                 "  --get KEY   instead, the value of one number (section.key, in the\n"
                 "              key's unit); repeatable");
            free(sets);
            free(gets);
            return EXIT_OK_;
        } else if (!strcmp(argv[i], "--keys")) {
            keys = 1;
            if (cli_flag_value("vehicle", argc, argv, &i, &keys) < 0) {
                free(sets);
                free(gets);
                return EXIT_USAGE;
            }
        } else if (!strcmp(argv[i], "--get") && i + 1 < argc) {
            gets[ngets++] = argv[++i];
        } else if (!strcmp(argv[i], "--vehicle") && i + 1 < argc) {
            spec = argv[++i];
        } else if (!strcmp(argv[i], "--set") && i + 1 < argc) {
            sets[nsets++] = argv[++i];
        } else {
            fprintf(stderr, "levsim vehicle: unknown option or missing value '%s'\n",
                    argv[i]);
            free(sets);
            free(gets);
            return EXIT_USAGE;
        }
    }
    lev_vehicle *v = malloc(sizeof *v);
    lev_vehicle_derived derived;
    lev_error err;
    lev_error_clear(&err);
    int rc = EXIT_OK_;
    int st = v ? cli_load_vehicle(spec, sets, nsets, v, &derived, &err) : LEV_E_NOMEM;
    if (st) {
        fprintf(stderr, "levsim vehicle: %s\n", err.message[0] ? err.message : lev_status_name(st));
        rc = EXIT_INPUT;
    } else if (keys) {
        static const char *const KIND[] = {"number", "integer", "string",
                                           "table", "map"};
        printf("%-40s %-8s %-12s %-22s %s\n", "key", "kind", "unit", "allowed",
               "value");
        for (int k = 0; k < lev_vehicle_key_count(); k++) {
            lev_key_info ki;
            if (lev_vehicle_key(k, &ki))
                continue;
            char value[48] = "";
            double x;
            if ((ki.flags & LEV_KEY_VALUE) &&
                lev_vehicle_get(v, ki.name, &x, NULL) == LEV_OK)
                snprintf(value, sizeof value, "%.10g", x);
            else if (ki.flags & LEV_KEY_INPUT)
                snprintf(value, sizeof value, "(input: derives a value)");
            printf("%-40s %-8s %-12s %-22s %s\n", ki.name,
                   KIND[ki.kind >= 0 && ki.kind < 5 ? ki.kind : 0],
                   ki.unit[0] ? ki.unit : "-", ki.range, value);
        }
    } else if (ngets) {
        for (int g = 0; g < ngets; g++) {
            double x;
            if ((st = lev_vehicle_get(v, gets[g], &x, &err))) {
                fprintf(stderr, "levsim vehicle: --get: %s\n",
                        err.message);
                rc = EXIT_USAGE;
                break;
            }
            printf("%s = %.17g\n", gets[g], x);
        }
    } else {
        size_t need = lev_vehicle_format(v, NULL, 0) + 1;
        char *buf = malloc(need);
        if (buf) {
            lev_vehicle_format(v, buf, need);
            fputs(buf, stdout);
            free(buf);
        } else {
            rc = EXIT_INPUT;
        }
        if (derived.notes[0])
            fprintf(stderr, "derived values:\n%s", derived.notes);
    }
    free(v);
    free(sets);
    free(gets);
    return rc;
}
