/* Resolving --vehicle and --cycle arguments, shared by the subcommands. */
#include "cli.h"

#include <string.h>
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

int cli_load_vehicle(const char *spec, char **sets, int nsets, lev_vehicle *v,
                     lev_vehicle_derived *derived, lev_error *err)
{
    int st;
    memset(derived, 0, sizeof *derived);
    if (!spec)
        spec = "quadricycle";
    if (is_file(spec) || looks_like_path(spec)) {
        lev_vehicle base;
        lev_vehicle_default(&base);
        st = lev_vehicle_load(spec, &base, v, derived, err);
    } else {
        st = lev_vehicle_preset(spec, v, err);
    }
    if (st)
        return st;
    for (int i = 0; i < nsets; i++) {
        st = lev_vehicle_set(v, sets[i], err);
        if (st)
            return st;
    }
    return lev_vehicle_check(v, nsets ? "--set" : spec, err);
}

int cli_load_cycle(const char *spec, double dt_s, lev_cycle *c, lev_error *err)
{
    if (!spec)
        spec = "ECE15";
    if (is_file(spec) || looks_like_path(spec))
        return lev_cycle_load(spec, dt_s, c, err);
    return lev_cycle_builtin(spec, dt_s, c, err);
}
