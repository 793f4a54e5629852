/* levsim run: one vehicle on one cycle. */
#include "cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char RUN_HELP[] =
    "usage: levsim run [options]\n"
    "\n"
    "Simulates a vehicle on a drive cycle with the direct kinematic model and\n"
    "prints a summary: distance, energies at every stage, Wh/km, Ah, SOC,\n"
    "peak powers, how well the trace was followed, the limits that acted and\n"
    "the energy audit (battery internal energy = wheel energy + every loss).\n"
    "\n"
    "options:\n"
    "  --vehicle NAME|FILE  preset name (quadricycle, quadricycle-initial) or a\n"
    "                       vehicle file (docs/vehicle-file.md); default quadricycle\n"
    "  --cycle NAME|FILE    built-in cycle (levsim cycles lists them) or a CSV file\n"
    "                       with time_s and speed_kmh or speed_mps columns\n"
    "                       (docs/cycles.md); default ECE15\n"
    "  --soc0 X             initial state of charge, fraction (0, 1]; default 1\n"
    "  --set KEY=VALUE      override one vehicle value, e.g. --set aux.power_W=130\n"
    "                       or --set vehicle.rolling_coef=0.002 (repeatable; keys\n"
    "                       as in the vehicle file)\n"
    "  --dt S               simulation step in seconds; the cycle is resampled;\n"
    "                       default 1\n"
    "  --thermal            the vehicle's temperature model on (docs/temperature.md):\n"
    "                       battery temperature, OCV/R/capacity vs temperature,\n"
    "                       Peukert, climate load; at the vehicle's ambient_C\n"
    "  --ambient-C T        the same at ambient T (-60 to 80 °C)\n"
    "  --battery-temp0-C T  the pack starts at T (a cold-soaked or pre-heated\n"
    "                       pack); default the ambient\n"
    "  --band-kmh V         trace tolerance band half-width, km/h; default 2\n"
    "  --band-s T           trace tolerance band in time, s; default 1\n"
    "  --out FILE           write every step (all quantities of the chain) as CSV\n"
    "  --json FILE          write the summary as JSON\n"
    "  --quiet              do not print the summary\n"
    "  --help               this text\n"
    "\n"
    "Exit status: 0 ok; 1 usage; 2 unusable input; 3 the battery reached its\n"
    "SOC floor (summary and files cover the run up to there); 4 output error.\n";

static void stream_step(void *user, size_t index, const lev_step *s)
{
    (void)index;
    cli_steps_csv_row(user, s);
}

/* The run of a cycle as it is read: every sample through a runner; after
 * a stop (the SOC floor) the samples that follow still give the last
 * steps their trace band, as in a run of the whole cycle. */
static int run_streamed(const lev_model *model, lev_cycle_reader *reader,
                        double dt, const lev_vehicle *veh,
                        const lev_run_options *opts,
                        lev_run_step_fn fn, void *user, lev_summary *sum,
                        lev_error *err)
{
    lev_runner *run = lev_runner_new(model, opts, dt, lev_cycle_reader_name(reader),
                                     fn, user, err);
    if (!run)
        return LEV_E_INVALID;
    int st = LEV_OK, has_grade = lev_cycle_reader_has_grade(reader);
    for (;;) {
        double v, g;
        int got = 0;
        st = lev_cycle_reader_next(reader, &v, &g, &got, err);
        if (st || !got)
            break;
        st = lev_runner_push(run, v, has_grade ? g : veh->grade_rad,
                             veh->ambient_C, NAN, NULL, err);
        if (st)
            break;
    }
    if (st == LEV_E_DEPLETED) {
        /* the rest of the file is still read: a bad row after the point
         * where the battery ran out is reported, as for a held cycle */
        lev_error bad;
        int more = 1;
        for (;;) {
            double v, g;
            int got = 0;
            int rs = lev_cycle_reader_next(reader, &v, &g, &got, &bad);
            if (rs) {
                *err = bad;
                st = rs;
                break;
            }
            if (!got)
                break;
            if (more)
                more = lev_runner_after(run, v);
        }
    }
    int fin = lev_runner_finish(run, sum, st ? NULL : err);
    lev_runner_free(run);
    return st ? st : fin;
}

int cmd_run(int argc, char **argv)
{
    const char *vehicle = NULL, *cycle = NULL, *out = NULL, *json = NULL;
    int quiet = 0;
    static cli_list sets; /* large: keep off the stack */
    sets.n = 0;
    double dt = 1.0, band_kmh = 2.0, band_s = 1.0, ambient = NAN, temp0 = NAN;
    int thermal = 0;
    lev_run_options opts;
    lev_run_options_default(&opts);
    int rc = EXIT_OK_;
    const cli_option options[] = {
        {"--vehicle", CLI_STRING, &vehicle}, {"--cycle", CLI_STRING, &cycle},
        {"--out", CLI_STRING, &out},         {"--json", CLI_STRING, &json},
        {"--set", CLI_LIST, &sets},          {"--soc0", CLI_NUMBER, &opts.soc0},
        {"--dt", CLI_NUMBER, &dt},           {"--band-kmh", CLI_NUMBER, &band_kmh},
        {"--band-s", CLI_NUMBER, &band_s},   {"--quiet", CLI_FLAG, &quiet},
        {"--thermal", CLI_FLAG, &thermal},   {"--ambient-C", CLI_NUMBER, &ambient},
        {"--battery-temp0-C", CLI_NUMBER, &temp0},
        {NULL, 0, NULL}};
    int p = cli_parse_options("run", argc, argv, options, RUN_HELP);
    if (p)
        return p > 0 ? EXIT_OK_ : EXIT_USAGE;
    {
        const char *outs[] = {out, json},
                   *ins[] = {cli_cycle_file(cycle), cli_vehicle_file(vehicle)};
        if (cli_plan_outputs(outs, 2, ins, 2))
            return EXIT_OUTPUT;
    }
    opts.band_speed_mps = band_kmh / 3.6;
    opts.band_time_s = band_s;

    lev_error err;
    lev_error_clear(&err);
    static lev_vehicle veh; /* 150 KB: not on the stack */
    lev_vehicle_derived derived;
    lev_cycle cyc = {0};
    lev_cycle_reader *reader = NULL;
    lev_model *model = malloc(sizeof *model);
    cli_out steps_out;
    static cli_steps_csv steps_csv;
    int have_out = 0;
    lev_summary sum;
    int st = model ? LEV_OK : LEV_E_NOMEM;
    if (!st)
        st = cli_load_vehicle(vehicle, sets.item, sets.n, &veh, &derived, &err);
    if (!st && cli_thermal_options("run", &veh, &opts, thermal, ambient, temp0)) {
        rc = EXIT_USAGE;
        goto done;
    }
    /* a cycle file (or standard input) is read as it is run: memory does
     * not grow with its length; a built-in cycle is held */
    int from_stdin = cycle && strcmp(cycle, "-") == 0;
    if (!st && (from_stdin || cli_cycle_file(cycle))) {
        st = from_stdin ? LEV_OK : cli_note_input(cycle, &err);
        if (!st) {
            reader = lev_cycle_reader_open(from_stdin ? NULL : cycle,
                                           from_stdin ? stdin : NULL, dt, &err);
            if (!reader)
                st = LEV_E_INVALID;
        }
        if (reader) {
            snprintf(cyc.name, sizeof cyc.name, "%s", lev_cycle_reader_name(reader));
            cyc.dt_s = dt;
        }
    } else if (!st) {
        st = cli_load_cycle(cycle, dt, &cyc, &err);
    }
    if (!st)
        st = lev_model_init(model, &veh, &err);
    if (st) {
        fprintf(stderr, "levsim run: %s\n",
                err.message[0] ? err.message : lev_status_name(st));
        rc = EXIT_INPUT;
        goto done;
    }
    /* the steps are written as they are made (memory does not grow with
     * the cycle), into the output's temporary, renamed at the end */
    if (out) {
        if (cli_out_open(&steps_out, out)) {
            rc = EXIT_OUTPUT;
            goto done;
        }
        have_out = 1;
        cli_steps_csv_begin(&steps_csv, steps_out.f);
    }
    if (reader)
        st = run_streamed(model, reader, dt, &veh, &opts, out ? stream_step : NULL,
                          &steps_csv, &sum, &err);
    else
        st = out ? lev_run_stream(model, &cyc, &opts, stream_step, &steps_csv,
                                  &sum, &err)
                 : lev_run(model, &cyc, &opts, NULL, &sum, &err);
    if (st && st != LEV_E_DEPLETED) {
        fprintf(stderr, "levsim run: %s\n", err.message);
        rc = EXIT_INPUT;
        goto done;
    }
    if (!quiet)
        print_summary(stdout, &veh, &cyc, &sum, &opts, &derived);
    if (sum.n_aux_limit) {
        /* the pack cannot even feed the auxiliaries: results stand, but the
         * run is not one of a usable vehicle */
        fprintf(stderr, "levsim run: on %zu steps the auxiliaries (aux.power_W, "
                "the climate load or the logged aux) asked more than the battery "
                "can give (OCV^2/4R); they were held there and the motor got "
                "nothing: lower the load, or check the pack's resistance at this "
                "temperature\n", sum.n_aux_limit);
        rc = EXIT_INPUT;
    }
    if (fabs(sum.audit_residual_pct) > 0.1) {
        fprintf(stderr, "levsim run: the energy audit does not close: residual "
                        "%.3g %% of the battery throughput\n", sum.audit_residual_pct);
        rc = EXIT_INPUT;
    }
    if (have_out) {
        have_out = 0;
        if (cli_out_close(&steps_out))
            rc = EXIT_OUTPUT;
    }
    if (json && write_summary_json(json, &veh, &cyc, &sum, &opts, st))
        rc = EXIT_OUTPUT;
    if (st == LEV_E_DEPLETED) {
        fprintf(stderr, "levsim run: %s\n", err.message);
        if (!rc)
            rc = EXIT_DEPLETED;
    }

done:
    if (have_out)
        cli_out_abort(&steps_out); /* a failed run leaves no file */
    free(model);
    lev_cycle_reader_close(reader);
    lev_cycle_free(&cyc);
    return rc;
}
