/* levsim range: the energy figures of a cycle (thesis table 5.2) and the
 * range test of section 5.2. */
#include "cli.h"
#include "levsim/procedure.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char RANGE_HELP[] =
    "usage: levsim range [options]\n"
    "\n"
    "Runs the energy and range test of the reference thesis (section 5.2):\n"
    "first the cycle once from SOC 1 and once from SOC 0.1 (the figures of its\n"
    "table 5.2), then the cycle again and again from full charge until the\n"
    "vehicle leaves the tolerance band in a way it did not on a full battery,\n"
    "or the battery reaches its SOC floor; then the recharge from the mains.\n"
    "docs/procedure.md defines every figure.\n"
    "\n"
    "options:\n"
    "  --vehicle NAME|FILE  preset or vehicle file; default quadricycle\n"
    "  --cycle NAME|FILE    built-in cycle or CSV; default WMTC_PART1_REDUCED\n"
    "  --set KEY=VALUE      override a vehicle value (repeatable)\n"
    "  --dt S               simulation step, s; default 1\n"
    "  --band-kmh V         tolerance band half-width, km/h; default 2\n"
    "  --band-s T           tolerance band in time, s; default 1\n"
    "  --excursion-s T      longest excursion outside the band that is\n"
    "                       tolerated, s; default 0\n"
    "  --wmtc               WMTC tolerance: +-3.2 km/h, +-1 s, excursions\n"
    "                       under 2 s tolerated\n"
    "  --strict             also stop on excursions the vehicle makes on a full\n"
    "                       battery (its motor or governor cannot follow)\n"
    "  --charger-eff X      mains to battery efficiency of the charger; 0.90\n"
    "  --charge-current-A I recharge current; default C/10 (the capacity's\n"
    "                       10-hour rate)\n"
    "  --max-cycles N       repetition limit; default 10000\n"
    "  --thermal            the vehicle's temperature model on, at its ambient_C\n"
    "                       (docs/temperature.md)\n"
    "  --ambient-C T        the test at ambient T, the vehicle soaked at it\n"
    "                       (thermal model on); repeatable: the test at every T\n"
    "                       and a table of range and Wh/km (battery and mains)\n"
    "                       with the change from 20 °C (section 5.2 asks for\n"
    "                       -7, 20 and 40 °C)\n"
    "  --battery-temp0-C T  the pack starts at T instead of the ambient\n"
    "  --json FILE          the results as JSON\n"
    "  --table FILE         the per-repetition table as CSV\n"
    "  --out FILE           every step of the whole test as CSV (large)\n"
    "  --quiet              print nothing\n"
    "  --help               this text\n";

typedef struct {
    FILE *f;
    int failed;
} step_sink;

static void write_step(void *user, int cycle_index, const lev_step *s)
{
    step_sink *k = user;
    if (!k->f || k->failed)
        return;
    if (fprintf(k->f, "%d,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%u\n",
                cycle_index + 1, s->time_s, s->speed_target_mps * 3.6,
                s->speed_mps * 3.6, s->p_battery_W, s->current_A, s->soc,
                s->ocv_V, s->flags) < 0)
        k->failed = 1;
}

static void print_figures(FILE *f, const lev_energy_figures *g)
{
    fprintf(f, "energy figures of one cycle (thesis table 5.2)\n");
    fprintf(f, "  distance                         %10.3f km\n", g->distance_m / 1000.0);
    fprintf(f, "  energy request, no regeneration  %10.1f kJ\n", g->energy_no_regen_J / 1000.0);
    fprintf(f, "  energy request, 100 %% regen.     %10.1f kJ\n", g->energy_full_regen_J / 1000.0);
    fprintf(f, "  peak power request (motor)       %10.2f kW\n", g->peak_power_W / 1000.0);
    fprintf(f, "                                  from SOC %-4g from SOC %-4g\n",
            g->soc_start[0], g->soc_start[1]);
    fprintf(f, "  charge used [Ah]                 %10.3f   %10.3f\n", g->charge_Ah[0], g->charge_Ah[1]);
    fprintf(f, "  delta SOC [%%]                    %10.3f   %10.3f\n",
            100.0 * g->delta_soc[0], 100.0 * g->delta_soc[1]);
    fprintf(f, "  battery [Wh/km]                  %10.2f   %10.2f\n",
            g->battery_Wh_per_km[0], g->battery_Wh_per_km[1]);
    /* no SOC used (a downhill cycle): the range is undefined, "n/a" */
    char r0[32], r1[32], rm[32];
    snprintf(r0, sizeof r0, "%10.1f", g->range_km[0]);
    if (!isfinite(g->range_km[0]))
        snprintf(r0, sizeof r0, "%10s", "n/a");
    snprintf(r1, sizeof r1, "%10.1f", g->range_km[1]);
    if (!isfinite(g->range_km[1]))
        snprintf(r1, sizeof r1, "%10s", "n/a");
    snprintf(rm, sizeof rm, "%10.1f", g->range_mean_km);
    if (!isfinite(g->range_mean_km))
        snprintf(rm, sizeof rm, "%10s", "n/a");
    fprintf(f, "  estimated range [km]             %s   %s\n", r0, r1);
    fprintf(f, "  mean range [km]                  %s\n", rm);
    for (int k = 0; k < 2; k++)
        if (g->depleted[k])
            fprintf(f, "  note: from SOC %g the battery ran out after %.3f km; "
                       "that run's figures cover what it drove\n",
                    g->soc_start[k], g->distance_run_m[k] / 1000.0);
}

static void print_range(FILE *f, const lev_range_result *r,
                        const lev_range_cycle *rows, const lev_range_options *o)
{
    fprintf(f, "\nrange test (band +-%.1f km/h, +-%.1f s, excursions up to %g s%s)\n",
            o->band_speed_mps * 3.6, o->band_time_s, o->excursion_max_s,
            o->strict ? ", strict" : "");
    fprintf(f, "  range                %10.2f km\n", r->range_km);
    fprintf(f, "  repetitions          %10.2f   (%d complete)\n", r->cycles, r->cycles_complete);
    fprintf(f, "  stopped by           %10s   at t = %.0f s, SOC %.4f\n",
            lev_range_stop_name(r->stop_reason), r->stop_time_s, r->soc_end);
    if (r->outside_first_cycle_s > 0.0)
        fprintf(f, "  note: on a full battery the vehicle is already %.0f s per "
                   "repetition outside the band\n        (its motor or governor "
                   "limits); those excursions do not stop the test%s\n",
                r->outside_first_cycle_s, o->strict ? " (except with --strict)" : "; --strict stops on them");
    fprintf(f, "  battery energy out   %10.1f Wh   %8.2f Wh/km   (%.2f Ah)\n",
            r->battery_Wh, r->battery_Wh_per_km, r->charge_Ah);
    fprintf(f, "  recharge             %10.1f Wh into the battery at %.1f A for %.1f h "
               "(of which %.1f Wh lost in its resistance)\n",
            r->recharge_battery_Wh, r->recharge_current_A, r->recharge_time_h,
            r->recharge_loss_Wh);
    fprintf(f, "  from the mains       %10.1f Wh   %8.2f Wh/km   (charger loss %.1f Wh at "
               "efficiency %.2f)\n",
            r->mains_Wh, r->mains_Wh_per_km, r->charger_loss_Wh, o->charger_eff);
    if (isfinite(r->battery_temp_end_C))
    {
        fprintf(f, "  temperature          pack %.1f °C at the stop; climate load "
                   "%.1f Wh\n", r->battery_temp_end_C, r->climate_Wh);
        if (r->steps_temp_outside)
            fprintf(f, "  note: the pack's temperature lay beyond a temperature "
                       "table on %zu steps (its end value used)\n",
                    r->steps_temp_outside);
    }
    fprintf(f, "\n  rep  SOC start  SOC end  dist km      Ah   Wh/km  Wh/km int.   Ah/km\n");
    size_t n = r->rows, every = n > 30 ? (n + 29) / 30 : 1;
    for (size_t k = 0; k < n; k++) {
        if (k % every && k + 1 != n)
            continue;
        const lev_range_cycle *w = &rows[k];
        fprintf(f, "  %3d  %9.4f  %7.4f  %7.3f  %6.3f  %6.2f  %10.2f  %6.4f%s\n",
                w->index, w->soc_start, w->soc_end, w->distance_m / 1000.0,
                w->charge_Ah, w->Wh_per_km, w->internal_Wh_per_km, w->Ah_per_km,
                w->complete ? "" : "  (stopped)");
    }
    if (every > 1)
        fprintf(f, "  (every %zu-th repetition shown; --table writes all)\n", every);
}

static void jnum(FILE *f, const char *k, double x, const char *end)
{
    if (isfinite(x)) {
        fprintf(f, "  \"%s\": ", k);
        cli_put_g10(f, x);
        fprintf(f, "%s\n", end);
    }
    else
        fprintf(f, "  \"%s\": null%s\n", k, end);
}

static int write_json(const char *path, const lev_vehicle *v, const lev_cycle *c,
                      const lev_energy_figures *g, const lev_range_result *r,
                      const lev_range_options *o)
{
    cli_out out;
    if (cli_out_open(&out, path))
        return -1;
    FILE *f = out.f;
    fprintf(f, "{\n  \"levsim_version\": \"%s\",\n", LEVSIM_VERSION);
    fputs("  \"vehicle\": ", f);
    cli_json_string(f, v->name);
    fputs(",\n  \"cycle\": ", f);
    cli_json_string(f, c->name);
    fprintf(f, ",\n  \"stop_reason\": \"%s\",\n", lev_range_stop_name(r->stop_reason));
    int nk = lev_range_key_count();
    double vals[64];
    if (nk > 64 || lev_range_values(r, g, o, vals, 64)) {
        cli_out_abort(&out);
        return -1;
    }
    for (int k = 0; k < nk; k++)
        jnum(f, lev_range_key(k), vals[k], k == nk - 1 ? "" : ",");
    fputs("}\n", f);
    return cli_out_close(&out);
}

/* One ambient's results for the temperature table. */
typedef struct ambient_result {
    double ambient_C;
    lev_range_result r;
} ambient_result;

static void pct_cell(char *buf, size_t n, double x, double ref)
{
    if (isfinite(x) && isfinite(ref) && ref != 0.0)
        snprintf(buf, n, "%+7.1f %%", 100.0 * (x - ref) / ref);
    else
        snprintf(buf, n, "%9s", "n/a");
}

static void print_ambients(FILE *f, const lev_vehicle *v, const lev_cycle *c,
                           const ambient_result *a, int n)
{
    int ref = 0;
    for (int k = 0; k < n; k++)
        if (a[k].ambient_C == 20.0)
            ref = k;
    fprintf(f, "levsim %s: range test of vehicle '%s' on cycle '%s' at %d ambient "
               "temperatures (thermal model, docs/temperature.md)\n\n",
            LEVSIM_VERSION, v->name, c->name, n);
    fprintf(f, "  ambient    range km   vs %g °C   battery Wh/km   vs %g °C   "
               "mains Wh/km   vs %g °C   pack at end   stopped by\n",
            a[ref].ambient_C, a[ref].ambient_C, a[ref].ambient_C);
    for (int k = 0; k < n; k++) {
        const lev_range_result *r = &a[k].r;
        char p1[32], p2[32], p3[32];
        pct_cell(p1, sizeof p1, r->range_km, a[ref].r.range_km);
        pct_cell(p2, sizeof p2, r->battery_Wh_per_km, a[ref].r.battery_Wh_per_km);
        pct_cell(p3, sizeof p3, r->mains_Wh_per_km, a[ref].r.mains_Wh_per_km);
        fprintf(f, "  %5.1f °C  %9.1f  %9s  %14.1f  %9s  %12.1f  %9s  %8.1f °C   %s\n",
                a[k].ambient_C, r->range_km, p1, r->battery_Wh_per_km, p2,
                r->mains_Wh_per_km, p3, r->battery_temp_end_C,
                lev_range_stop_name(r->stop_reason));
    }
    for (int k = 0; k < n; k++)
        if (a[k].r.steps_temp_outside)
            fprintf(f, "  note: at %g °C the pack's temperature lay beyond a "
                       "temperature table on %zu steps (its end value used)\n",
                    a[k].ambient_C, a[k].r.steps_temp_outside);
    fprintf(f, "\n  the vehicle soaked at each ambient (pack at the ambient at the "
               "start), climate load from the ambient; mains energy recharges at "
               "the pack's end temperature\n");
}

static int write_ambients_json(const char *path, const lev_vehicle *v,
                               const lev_cycle *c, const ambient_result *a, int n)
{
    cli_out out;
    if (cli_out_open(&out, path))
        return -1;
    FILE *f = out.f;
    fprintf(f, "{\n  \"levsim_version\": \"%s\",\n", LEVSIM_VERSION);
    fputs("  \"vehicle\": ", f);
    cli_json_string(f, v->name);
    fputs(",\n  \"cycle\": ", f);
    cli_json_string(f, c->name);
    fputs(",\n  \"ambients\": [\n", f);
    for (int k = 0; k < n; k++) {
        const lev_range_result *r = &a[k].r;
        fprintf(f, "   {\n");
        jnum(f, " ambient_C", a[k].ambient_C, ",");
        jnum(f, " range_km", r->range_km, ",");
        jnum(f, " battery_Wh_per_km", r->battery_Wh_per_km, ",");
        jnum(f, " mains_Wh_per_km", r->mains_Wh_per_km, ",");
        jnum(f, " cycles", r->cycles, ",");
        jnum(f, " battery_temp_end_C", r->battery_temp_end_C, ",");
        jnum(f, " climate_Wh", r->climate_Wh, ",");
        jnum(f, " steps_temp_outside_tables", (double)r->steps_temp_outside, ",");
        fprintf(f, "    \"stop_reason\": \"%s\"\n   }%s\n",
                lev_range_stop_name(r->stop_reason), k + 1 < n ? "," : "");
    }
    fputs("  ]\n}\n", f);
    return cli_out_close(&out);
}

#define AMBIENTS_MAX 16

int cmd_range(int argc, char **argv)
{
    const char *vehicle = NULL, *cycle = "WMTC_PART1_REDUCED", *json = NULL,
               *table = NULL, *out = NULL;
    static cli_list sets, ambients;
    sets.n = ambients.n = 0;
    int quiet = 0, wmtc = 0, strict = 0, thermal = 0;
    double temp0 = NAN;
    double dt = 1.0, band_kmh = 2.0, band_s = 1.0, excursion = 0.0,
           charger = 0.90, current = 0.0, max_cycles = 10000;
    const cli_option options[] = {
        {"--vehicle", CLI_STRING, &vehicle}, {"--cycle", CLI_STRING, &cycle},
        {"--set", CLI_LIST, &sets},          {"--dt", CLI_NUMBER, &dt},
        {"--band-kmh", CLI_NUMBER, &band_kmh}, {"--band-s", CLI_NUMBER, &band_s},
        {"--excursion-s", CLI_NUMBER, &excursion}, {"--wmtc", CLI_FLAG, &wmtc},
        {"--strict", CLI_FLAG, &strict},     {"--charger-eff", CLI_NUMBER, &charger},
        {"--charge-current-A", CLI_NUMBER, &current},
        {"--max-cycles", CLI_NUMBER, &max_cycles},
        {"--json", CLI_STRING, &json},       {"--table", CLI_STRING, &table},
        {"--out", CLI_STRING, &out},         {"--quiet", CLI_FLAG, &quiet},
        {"--thermal", CLI_FLAG, &thermal},   {"--ambient-C", CLI_LIST, &ambients},
        {"--battery-temp0-C", CLI_NUMBER, &temp0},
        {NULL, 0, NULL}};
    int p = cli_parse_options("range", argc, argv, options, RANGE_HELP);
    if (p)
        return p > 0 ? EXIT_OK_ : EXIT_USAGE;
    {
        const char *outs[] = {json, table, out},
                   *ins[] = {cli_cycle_file(cycle), cli_vehicle_file(vehicle)};
        if (cli_plan_outputs(outs, 3, ins, 2))
            return EXIT_OUTPUT;
    }
    if (!(max_cycles >= 1 && max_cycles <= 1e6 && max_cycles == floor(max_cycles))) {
        fprintf(stderr, "levsim range: --max-cycles: must be a whole number "
                        "from 1 to 1000000\n");
        return EXIT_USAGE;
    }
    double amb[AMBIENTS_MAX];
    int namb = ambients.n;
    if (namb > AMBIENTS_MAX) {
        fprintf(stderr, "levsim range: --ambient-C: at most %d temperatures\n",
                AMBIENTS_MAX);
        return EXIT_USAGE;
    }
    for (int k = 0; k < namb; k++) {
        if (cli_parse_double("range", "--ambient-C", ambients.item[k], &amb[k]))
            return EXIT_USAGE;
        if (!(amb[k] >= LEV_TEMP_MIN_C && amb[k] <= LEV_TEMP_MAX_C)) {
            fprintf(stderr, "levsim range: --ambient-C %g: not a temperature a "
                    "road vehicle meets (-60 to 80 °C)\n", amb[k]);
            return EXIT_USAGE;
        }
    }
    if (namb > 1 && (table || out)) {
        fprintf(stderr, "levsim range: --%s takes the test at one ambient "
                "temperature; give one --ambient-C (or run once per "
                "temperature)\n", table ? "table" : "out");
        return EXIT_USAGE;
    }
    lev_range_options ro;
    lev_range_options_default(&ro);
    ro.band_speed_mps = band_kmh / 3.6;
    ro.band_time_s = band_s;
    ro.excursion_max_s = excursion;
    if (wmtc) {
        ro.band_speed_mps = 3.2 / 3.6;
        ro.band_time_s = 1.0;
        ro.excursion_max_s = 1.999; /* "under 2 s" at whole-second steps */
    }
    ro.strict = strict;
    ro.charger_eff = charger;
    ro.charge_current_A = current;
    ro.max_cycles = (int)max_cycles;

    int rc = EXIT_OK_;
    lev_error err;
    lev_error_clear(&err);
    static lev_vehicle veh; /* 150 KB: not on the stack */
    lev_vehicle_derived derived;
    lev_cycle cyc = {0};
    lev_model *model = malloc(sizeof *model);
    lev_range_cycle *rows = calloc((size_t)ro.max_cycles, sizeof *rows);
    cli_out steps_out = {0};
    step_sink sink = {0};
    int st = model && rows ? LEV_OK : LEV_E_NOMEM;
    if (!st)
        st = cli_load_vehicle(vehicle, sets.item, sets.n, &veh, &derived, &err);
    lev_run_options thermal_o;
    lev_run_options_default(&thermal_o);
    if (!st && cli_thermal_options("range", &veh, &thermal_o, thermal,
                                   namb ? amb[0] : NAN, temp0)) {
        rc = EXIT_USAGE;
        goto done;
    }
    if (!st && !isnan(temp0)) {
        fprintf(stderr, "levsim range: --battery-temp0-C: the range test soaks the "
                "vehicle at the ambient; its pack starts there\n");
        rc = EXIT_USAGE;
        goto done;
    }
    if (!st)
        st = cli_load_cycle(cycle, dt, &cyc, &err);
    if (!st && namb > 1) {
        /* the test at every ambient, then the consumer table */
        ambient_result res_a[AMBIENTS_MAX];
        for (int k = 0; k < namb && !st; k++) {
            veh.ambient_C = amb[k];
            res_a[k].ambient_C = amb[k];
            st = lev_model_init(model, &veh, &err);
            if (!st)
                st = lev_range_test(model, &cyc, &ro, rows, (size_t)ro.max_cycles,
                                    NULL, NULL, &res_a[k].r, &err);
            if (!st && res_a[k].r.stop_reason == LEV_STOP_NO_MOTION) {
                fprintf(stderr, "levsim range: at %g °C vehicle '%s' cannot drive "
                        "cycle '%s'\n", amb[k], veh.name, cyc.name);
                rc = EXIT_INPUT;
            }
        }
        if (st) {
            fprintf(stderr, "levsim range: %s\n",
                    err.message[0] ? err.message : lev_status_name(st));
            rc = EXIT_INPUT;
            goto done;
        }
        if (!quiet)
            print_ambients(stdout, &veh, &cyc, res_a, namb);
        if (json && write_ambients_json(json, &veh, &cyc, res_a, namb))
            rc = EXIT_OUTPUT;
        goto done;
    }
    if (!st)
        st = lev_model_init(model, &veh, &err);
    lev_energy_figures fig;
    if (!st)
        st = lev_energy_figures_compute(model, &cyc, 1.0, 0.1, &fig, &err);
    if (st) {
        fprintf(stderr, "levsim range: %s\n",
                err.message[0] ? err.message : lev_status_name(st));
        rc = EXIT_INPUT;
        goto done;
    }
    if (out) {
        if (cli_out_open(&steps_out, out)) {
            rc = EXIT_OUTPUT;
            goto done;
        }
        sink.f = steps_out.f;
        fputs("repetition,time_s,speed_target_kmh,speed_kmh,p_battery_W,"
              "current_A,soc,ocv_V,flags\n", sink.f);
    }
    lev_range_result res;
    st = lev_range_test(model, &cyc, &ro, rows, (size_t)ro.max_cycles,
                        out ? write_step : NULL, &sink, &res, &err);
    if (out && (cli_out_close(&steps_out) || sink.failed))
        rc = EXIT_OUTPUT;
    if (st) {
        fprintf(stderr, "levsim range: %s\n", err.message);
        rc = EXIT_INPUT;
        goto done;
    }
    if (!quiet) {
        printf("levsim %s: range test of vehicle '%s' on cycle '%s' (step %g s)\n\n",
               LEVSIM_VERSION, veh.name, cyc.name, cyc.dt_s);
        print_figures(stdout, &fig);
        print_range(stdout, &res, rows, &ro);
    }
    if (json && write_json(json, &veh, &cyc, &fig, &res, &ro))
        rc = EXIT_OUTPUT;
    if (res.stop_reason == LEV_STOP_NO_MOTION) {
        fprintf(stderr, "levsim range: vehicle '%s' cannot drive cycle '%s': "
                        "%.3f km of its %.3f km in the first repetition (%.0f s "
                        "outside the band); no range test\n",
                veh.name, cyc.name, res.range_km, lev_cycle_distance_m(&cyc) / 1000.0,
                res.outside_first_cycle_s);
        if (!rc)
            rc = EXIT_INPUT;
    }
    if (table && write_range_table_csv(table, rows, res.rows))
        rc = EXIT_OUTPUT;
done:
    free(rows);
    free(model);
    lev_cycle_free(&cyc);
    return rc;
}
