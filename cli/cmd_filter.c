/* levsim filter: filter a speed profile (section 4.1.1) and say what the
 * filter did; --compare sets the thesis's candidates side by side. */
#include "log_cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char FILTER_HELP[] =
    "usage: levsim filter --cycle FILE|NAME (--filter SPEC... | --thesis) [options]\n"
    "\n"
    "Filters the speed of a cycle (a CSV written by levsim log --out, or any\n"
    "cycle levsim run takes) and prints what the filter did: RMS change,\n"
    "distance change, peak acceleration and deceleration before and after,\n"
    "and the points a Hampel filter replaced.  Filtered speeds below zero are\n"
    "set to zero and counted.\n"
    "\n"
    "options:\n"
    "  --cycle FILE|NAME    the speed profile (CSV or built-in cycle)\n"
    "  --filter SPEC        a filter (repeatable, applied in order):\n"
    "                         ma:W           trailing moving average (thesis)\n"
    "                         ma-centred:W   centred moving average, W odd\n"
    "                         hampel:W:T     Hampel, W odd, T scaled MADs\n"
    "                         sg:W:ORDER     Savitzky-Golay, W odd, ORDER < W\n"
    "  --thesis             the thesis's choice: sg:7:3\n"
    "  --dt S               step the cycle is resampled to, s; default 1\n"
    "  --out FILE           the filtered cycle (time_s, speed_kmh[, grade_rad])\n"
    "  --compare            also set the thesis's candidates side by side (ma:7,\n"
    "                       ma-centred:7, hampel:7:1.5, sg:7:3, sg:7:5) and run\n"
    "                       each on the vehicle: Wh/km and trace following\n"
    "  --vehicle NAME|FILE  vehicle for --compare; default quadricycle\n"
    "  --set KEY=VALUE      vehicle override for --compare (repeatable)\n"
    "  --quiet              print nothing but errors\n"
    "  --help               this text\n"
    "\n"
    "Exit status: 0 ok; 1 usage; 2 unusable input; 4 output error.\n";

static int write_filtered(const char *path, const lev_cycle *c,
                          const double *v)
{
    double *t = malloc(c->n * sizeof *t);
    if (!t) {
        fputs("levsim filter: out of memory\n", stderr);
        return -1;
    }
    for (size_t i = 0; i < c->n; i++)
        t[i] = (double)i * c->dt_s;
    int rc = cli_write_cycle_csv(path, t, v, c->grade_rad, "grade_rad", c->n);
    free(t);
    return rc;
}

/* One row of --compare: the filter figures and a run of the vehicle. */
static int compare_row(FILE *f, const char *label, const lev_filter_spec *chain,
                       int n, const lev_cycle *c, const lev_model *m,
                       lev_error *err)
{
    double *v = malloc(c->n * sizeof *v);
    lev_step *steps = calloc(c->n, sizeof *steps);
    if (!v || !steps) {
        free(v);
        free(steps);
        return LEV_E_NOMEM;
    }
    lev_filter_report r;
    int st = lev_filter_profile(chain, n, c->speed_mps, c->n, c->dt_s, v, &r,
                                err);
    lev_summary s;
    memset(&s, 0, sizeof s);
    if (!st) {
        lev_cycle fc = *c;
        fc.speed_mps = v;
        lev_run_options o;
        lev_run_options_default(&o);
        o.stop_on_depletion = 0;
        st = lev_run(m, &fc, &o, steps, &s, err);
        if (st == LEV_E_DEPLETED)
            st = LEV_OK;
    }
    if (!st) {
        double dd = r.distance_before_m > 0.0
                        ? 100.0 * (r.distance_after_m - r.distance_before_m) /
                              r.distance_before_m
                        : 0.0;
        fprintf(f, "  %-16s %7.3f %+8.3f %7.2f %7.2f %6zu %9.2f %8.0f %6zu\n",
                label, r.rms_change_mps * 3.6, dd, r.accel_max_after_mps2,
                r.decel_max_after_mps2, r.n_replaced, s.battery_Wh_per_km,
                s.time_outside_band_s, s.n_torque_limit);
    }
    free(v);
    free(steps);
    return st;
}

int cmd_filter(int argc, char **argv)
{
    const char *cycle = NULL, *out = NULL, *vehicle = NULL;
    cli_list filters = {0}, sets = {0};
    double dt = 1.0;
    int thesis = 0, quiet = 0, compare = 0;
    const cli_option opts[] = {
        {"--cycle", CLI_STRING, &cycle},   {"--filter", CLI_LIST, &filters},
        {"--thesis", CLI_FLAG, &thesis},   {"--dt", CLI_NUMBER, &dt},
        {"--out", CLI_STRING, &out},       {"--compare", CLI_FLAG, &compare},
        {"--vehicle", CLI_STRING, &vehicle}, {"--set", CLI_LIST, &sets},
        {"--quiet", CLI_FLAG, &quiet},     {NULL, 0, NULL}};
    int pr = cli_parse_options("filter", argc, argv, opts, FILTER_HELP);
    if (pr)
        return pr > 0 ? EXIT_OK_ : EXIT_USAGE;
    {
        const char *outs[] = {out},
                   *ins[] = {cli_cycle_file(cycle), cli_vehicle_file(vehicle)};
        if (cli_plan_outputs(outs, 1, ins, 2))
            return EXIT_OUTPUT;
    }
    if (!cycle) {
        fputs("levsim filter: no profile given: --cycle FILE|NAME (see "
              "levsim filter --help)\n",
              stderr);
        return EXIT_USAGE;
    }
    lev_filter_spec chain[CLI_FILTERS_MAX];
    int nchain = 0;
    if (cli_parse_filters("filter", &filters, thesis, chain, &nchain))
        return EXIT_USAGE;
    if (nchain == 0 && !compare) {
        fputs("levsim filter: no filter given: --filter SPEC (ma:W, "
              "ma-centred:W, hampel:W:T, sg:W:ORDER) or --thesis for the "
              "thesis's sg:7:3\n",
              stderr);
        return EXIT_USAGE;
    }

    lev_error err;
    lev_error_clear(&err);
    lev_cycle c = {0};
    double *v = NULL;
    lev_model *model = NULL;
    int rc = EXIT_OK_;
    int st = cli_load_cycle(cycle, dt, &c, &err);
    if (!st && !(v = malloc(c.n * sizeof *v)))
        st = LEV_E_NOMEM;
    lev_filter_report r;
    if (!st && nchain)
        st = lev_filter_profile(chain, nchain, c.speed_mps, c.n, c.dt_s, v, &r,
                                &err);
    if (st) {
        fprintf(stderr, "levsim filter: %s%s%s\n",
                err.file[0] || strstr(err.message, cycle) ? "" : cycle,
                err.file[0] || strstr(err.message, cycle) ? "" : ": ",
                err.message[0] ? err.message : lev_status_name(st));
        rc = EXIT_INPUT;
        goto done;
    }
    char text[256];
    cli_filter_chain_text(chain, nchain, text, sizeof text);
    if (!quiet && nchain) {
        printf("levsim filter: cycle '%s' (%zu samples, step %g s)\n", c.name,
               c.n, c.dt_s);
        cli_print_filter_report(stdout, text, &r);
    }
    if (compare) {
        static lev_vehicle veh; /* 150 KB: not on the stack */
        lev_vehicle_derived der;
        model = malloc(sizeof *model);
        st = model ? cli_load_vehicle(vehicle, sets.item, sets.n, &veh, &der,
                                      &err)
                   : LEV_E_NOMEM;
        if (!st)
            st = lev_model_init(model, &veh, &err);
        if (st) {
            fprintf(stderr, "levsim filter: %s\n",
                    err.message[0] ? err.message : lev_status_name(st));
            rc = EXIT_INPUT;
            goto done;
        }
        static const char *const CANDIDATES[] = {
            "ma:7", "ma-centred:7", "hampel:7:1.5", "sg:7:3", "sg:7:5"};
        if (!quiet)
            printf("\nfilters on cycle '%s', vehicle '%s' (step %g s)\n"
                   "  %-16s %7s %8s %7s %7s %6s %9s %8s %6s\n",
                   c.name, veh.name, c.dt_s, "filter", "RMS", "dist", "acc",
                   "dec", "Hampel", "battery", "outside", "torque");
        if (!quiet)
            printf("  %-16s %7s %8s %7s %7s %6s %9s %8s %6s\n", "", "km/h",
                   "%", "m/s2", "m/s2", "pts", "Wh/km", "band s", "steps");
        FILE *f = quiet ? NULL : stdout;
        for (size_t k = 0; !st && k < 6 + (nchain ? 1u : 0u); k++) {
            lev_filter_spec one;
            const lev_filter_spec *ch = &one;
            int n = 1;
            const char *label;
            if (k == 0) {
                label = "none";
                n = 0;
            } else if (k <= 5) {
                label = CANDIDATES[k - 1];
                lev_filter_parse(label, "--compare", &one, &err);
            } else {
                label = "yours";
                ch = chain;
                n = nchain;
            }
            if (f)
                st = compare_row(f, label, ch, n, &c, model, &err);
            if (st == LEV_E_INVALID && k > 0 && k <= 5) {
                /* a candidate window longer than a short cycle */
                if (f)
                    printf("  %-16s (%s)\n", label, err.message);
                st = LEV_OK;
            }
        }
        if (st) {
            fprintf(stderr, "levsim filter: %s\n", err.message);
            rc = EXIT_INPUT;
            goto done;
        }
    }
    if (out && nchain) {
        if (write_filtered(out, &c, v))
            rc = EXIT_OUTPUT;
        else if (!quiet)
            printf("wrote %s\n", out);
    }

done:
    free(model);
    free(v);
    lev_cycle_free(&c);
    return rc;
}
