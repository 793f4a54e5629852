/* levsim validate: simulate logged trips from their initial SOC and
 * compare with what was measured (thesis 4.2), many trips in parallel. */
#include "validate_common.h"
#include "log_cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char VALIDATE_HELP[] =
    "usage: levsim validate [options] LOG...\n"
    "\n"
    "Simulates each logged trip (its filtered speed profile and, from its\n"
    "altitude, its grade) from the trip's initial SOC and compares the result\n"
    "with what was measured: the SOC over time and its linear regression, the\n"
    "final SOC error, the delta-SOC error in percent and the RMS SOC error;\n"
    "where the battery current and voltage were logged, the battery energy\n"
    "error and the RMS current error.  One row per trip, then the mean, median\n"
    "and worst over the trips.  Trips run in parallel threads; a trip that\n"
    "fails is reported and the others still finish (docs/validation.md).\n"
    "\n" VC_TRIP_HELP
    "outputs:\n"
    "  --out FILE           every figure of every trip as CSV\n"
    "  --series FILE        per sample of every trip: measured, regression and\n"
    "                       simulated SOC, measured and simulated current and\n"
    "                       voltage (CSV)\n"
    "  --quiet              print only errors and the overall lines\n"
    "  --help               this text\n"
    "\n"
    "Exit status: 0 every trip validated; 1 usage; 2 a trip (or every trip)\n"
    "could not be read or simulated (the others are still reported); 4 output\n"
    "error.\n";

static void csv_text(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"')
            fputc('"', f);
        fputc(*s == '\n' ? ' ' : *s, f);
    }
    fputc('"', f);
}

static void csv_num(FILE *f, double x)
{
    fputc(',', f);
    cli_csv_num(f, x);
}

static int write_table(const char *path, const lev_trip *trips,
                       char **paths, const int *load_st, const lev_trip_result *res,
                       size_t n, int thermal)
{
    cli_out o;
    if (cli_out_open(&o, path))
        return -1;
    FILE *f = o.f;
    int nk = lev_validation_key_count();
    double vals[128];
    if (nk > 128) {
        cli_out_abort(&o);
        return -1;
    }
    fputs("trip,file,status,message", f);
    for (int k = 0; k < nk; k++)
        fprintf(f, ",%s", lev_validation_key(k));
    fputc('\n', f);
    for (size_t i = 0; i < n; i++) {
        int st = load_st[i] ? load_st[i] : res[i].status;
        const char *name = load_st[i] ? paths[i] : trips[i].name;
        csv_text(f, name);
        fputc(',', f);
        csv_text(f, paths[i]);
        fprintf(f, ",%s,", st ? "failed" : "ok");
        csv_text(f, st && !load_st[i] ? res[i].err.message : "");
        if (load_st[i]) {
            fputc('\n', f);
            continue;
        }
        lev_validation_values(&res[i].v, thermal, vals, nk);
        for (int k = 0; k < nk; k++) {
            if (!strcmp(lev_validation_key(k), "soc0_source"))
                fprintf(f, ",%s", lev_soc0_source_name(res[i].v.soc0_source));
            else
                csv_num(f, vals[k]);
        }
        fputc('\n', f);
    }
    return cli_out_close(&o);
}

static int write_series(const char *path, const lev_trip *trips,
                        const int *load_st, const lev_trip_result *res,
                        lev_step **steps, size_t n)
{
    cli_out o;
    if (cli_out_open(&o, path))
        return -1;
    FILE *f = o.f;
    fputs("trip,time_s,speed_kmh,soc_meas_pct,soc_reg_pct,soc_sim_pct,"
          "current_meas_A,current_sim_A,voltage_meas_V,voltage_sim_V,"
          "power_meas_W,power_sim_W,regen_W,friction_brake_W,regen_limit\n",
          f);
    static const struct {
        unsigned flag;
        const char *name;
    } LIMITS[] = {{LEV_F_REGEN_MOTOR, "motor"},
                  {LEV_F_REGEN_CHARGE, "charge"},
                  {LEV_F_REGEN_DECEL, "decel"},
                  {LEV_F_REGEN_FADE, "fade"},
                  {LEV_F_REGEN_BLOCKED, "full"}};
    for (size_t i = 0; i < n; i++) {
        if (load_st[i] || (res[i].status && res[i].status != LEV_E_DEPLETED) ||
            !steps[i])
            continue;
        const lev_trip *t = &trips[i];
        const lev_validation *v = &res[i].v;
        size_t ns = v->run.steps < t->cycle.n ? v->run.steps : t->cycle.n;
        for (size_t k = 0; k < ns; k++) {
            double tk = (double)k * t->cycle.dt_s;
            const lev_step *s = &steps[i][k];
            csv_text(f, t->name);
            csv_num(f, tk);
            csv_num(f, t->cycle.speed_mps[k] * 3.6);
            csv_num(f, t->soc ? 100.0 * t->soc[k] : NAN);
            csv_num(f, t->soc ? 100.0 * (v->soc_reg_intercept +
                                         v->soc_reg_slope_per_s * tk)
                              : NAN);
            csv_num(f, 100.0 * s->soc);
            csv_num(f, t->current_A ? t->current_A[k] : NAN);
            csv_num(f, s->current_A);
            csv_num(f, t->voltage_V ? t->voltage_V[k] : NAN);
            csv_num(f, s->voltage_V);
            csv_num(f, t->voltage_V && t->current_A ? t->voltage_V[k] * t->current_A[k]
                                                    : NAN);
            csv_num(f, s->p_battery_W);
            /* braking: what the motor took back, what friction took, and
             * why regeneration took less than asked (| between reasons) */
            csv_num(f, s->p_motor_mech_W < 0.0 ? -s->p_motor_mech_W : 0.0);
            csv_num(f, s->loss_friction_W);
            fputc(',', f);
            int any = 0;
            for (size_t q = 0; q < sizeof LIMITS / sizeof *LIMITS; q++)
                if (s->flags & LIMITS[q].flag) {
                    fprintf(f, "%s%s", any ? "|" : "", LIMITS[q].name);
                    any = 1;
                }
            fputc('\n', f);
        }
    }
    return cli_out_close(&o);
}

/* One overall line: mean, median, worst of x over the trips. */
static void overall(FILE *f, const char *what, const double *x,
                    const lev_trip *trips, size_t n, double *work, int prec)
{
    lev_error_stats s;
    if (lev_error_stats_compute(x, n, work, &s, NULL) || s.n == 0)
        return;
    fprintf(f, "  %-28s %3zu ", what, s.n);
    vc_num(f, 9, prec, 1, s.mean);
    vc_num(f, 9, prec, 1, s.median);
    vc_num(f, 9, prec, 0, s.rms);
    vc_num(f, 9, prec, 1, s.worst);
    fprintf(f, "  %s\n", trips[s.worst_index].name);
}

int cmd_validate(int argc, char **argv)
{
    static vc_cli c;
    const char *out = NULL, *series = NULL;
    int quiet = 0;
    const cli_option extra[] = {{"--out", CLI_STRING, &out},
                                {"--series", CLI_STRING, &series},
                                {"--quiet", CLI_FLAG, &quiet},
                                {NULL, 0, NULL}};
    int pr = vc_cli_parse("validate", argc, argv, extra, VALIDATE_HELP, &c);
    if (pr)
        return pr > 0 ? EXIT_OK_ : EXIT_USAGE;
    {
        const char *outs[] = {out, series};
        if (vc_cli_plan(&c, outs, 2))
            return EXIT_OUTPUT;
    }
    if (c.logs.n == 0) {
        fputs("levsim validate: no log given: levsim validate [options] "
              "LOG... (see levsim validate --help)\n",
              stderr);
        return EXIT_USAGE;
    }
    static lev_vehicle veh; /* 150 KB: not on the stack */
    lev_log_mapping map;
    lev_trip_options to;
    lev_calib_options co;
    lev_calib_options_default(&co);
    co.metric = -1;
    int rc = vc_cli_setup("validate", &c, &veh, &map, &to, &co.validate);
    if (rc)
        return rc;
    int nthreads = vc_threads(c.threads);
    size_t n = (size_t)c.logs.n;
    lev_trip *trips = calloc(n, sizeof *trips);
    int *load_st = calloc(n, sizeof *load_st);
    lev_trip_result *res = calloc(n, sizeof *res);
    lev_step **steps = series ? calloc(n, sizeof *steps) : NULL;
    double *col = calloc(n, sizeof *col), *work = calloc(n, sizeof *work);
    lev_model *model = malloc(sizeof *model);
    unsigned char *use = calloc(n, 1);
    if (!trips || !load_st || !res || (series && !steps) || !col || !work ||
        !model || !use) {
        fputs("levsim validate: out of memory\n", stderr);
        rc = EXIT_INPUT;
        goto done;
    }
    lev_error err;
    lev_error_clear(&err);
    if (lev_model_init(model, &veh, &err)) {
        vc_print_error("validate", &err, LEV_E_INVALID);
        rc = EXIT_INPUT;
        goto done;
    }
    size_t loaded = vc_cli_load("validate", c.logs.item, n, &map, &to,
                                nthreads, trips, load_st);
    for (size_t i = 0; i < n; i++)
        use[i] = load_st[i] == LEV_OK;
    double t0 = lev_clock_s();
    size_t nsteps = loaded ? lev_trips_run(model, trips, n, use, &co, nthreads,
                                           res, steps,
                                           n > 4 ? vc_progress : NULL,
                                           "validate")
                           : 0;
    double secs = lev_clock_s() - t0;

    size_t failed = n - loaded, with_soc = 0, with_power = 0;
    for (size_t i = 0; i < n; i++) {
        if (!use[i])
            continue;
        if (res[i].status) {
            failed++;
            vc_print_error("validate", &res[i].err, res[i].status);
        }
        if (!res[i].status && res[i].v.has_soc)
            with_soc++;
        if (!res[i].status && res[i].v.has_power)
            with_power++;
    }
    /* a mapped column dropped for its empty fields: said, per trip, with
     * what is used in its place */
    for (size_t i = 0; i < n; i++) {
        static const struct {
            int q;
            const char *instead;
        } DROP[] = {{LEV_LOG_AMBIENT, "the vehicle's thermal.ambient_C"},
                    {LEV_LOG_AUX, "the vehicle's aux.power_W"},
                    {LEV_LOG_MASS, "the vehicle's mass_kg"}};
        if (!use[i])
            continue;
        for (size_t k = 0; k < sizeof DROP / sizeof *DROP; k++)
            if (trips[i].dropped_line[DROP[k].q])
                fprintf(stderr, "levsim validate: note: %s:%d: the %s column has "
                        "more than %d empty fields in a row from here (or at an "
                        "end of the log): not used; %s is\n",
                        trips[i].file, trips[i].dropped_line[DROP[k].q],
                        lev_log_qty_name(DROP[k].q), LEV_LOG_EMPTY_BRIDGE_MAX,
                        DROP[k].instead);
    }
    /* the thermal model on a trip without a logged ambient: said, once */
    size_t no_ambient = 0;
    for (size_t i = 0; i < n; i++)
        no_ambient += veh.thermal && use[i] && !trips[i].cycle.ambient_C &&
                      !trips[i].dropped_line[LEV_LOG_AMBIENT];
    if (no_ambient)
        fprintf(stderr, "levsim validate: note: %zu trip%s log%s no ambient "
                "temperature (map one with --column ambient=COLUMN:C): the "
                "thermal model uses the vehicle's thermal.ambient_C, %g °C, "
                "there\n", no_ambient, no_ambient == 1 ? "" : "s",
                no_ambient == 1 ? "s" : "", veh.ambient_C);
    int nw = 12;
    for (size_t i = 0; i < n; i++) {
        size_t l = strlen(use[i] ? trips[i].name : c.logs.item[i]);
        if ((int)l > nw)
            nw = l > 32 ? 32 : (int)l;
    }
    char desc[400];
    vc_cli_describe(desc, sizeof desc, &to);
    if (!quiet && failed < n) {
        printf("levsim validate: vehicle '%s', %zu trip%s (%s)\n", veh.name, n,
               n == 1 ? "" : "s", desc);
        printf("simulated %zu steps in %.3f s on %d thread%s\n\n", nsteps, secs,
               nthreads, nthreads == 1 ? "" : "s");
        printf("%-*s %7s %6s %6s", nw, "trip", "km", "min", "SOC0%");
        if (with_soc)
            printf(" %8s %8s %8s %8s %7s", "dSOC%", "dSOC sim", "final",
                   "dSOC err", "RMS");
        if (with_power)
            printf(" %8s %8s %8s %7s", "E kWh", "E sim", "E err%", "I RMS");
        printf(" %7s\n", "band s");
        printf("%-*s %7s %6s %6s", nw, "", "", "", "");
        if (with_soc)
            printf(" %8s %8s %8s %8s %7s", "measured", "", "err pts", "%",
                   "pts");
        if (with_power)
            printf(" %8s %8s %8s %7s", "measured", "", "", "A");
        printf(" %7s\n", "outside");
        for (size_t i = 0; i < n; i++) {
            if (!use[i]) {
                printf("%-*.*s failed to load (see above)\n", nw, nw,
                       c.logs.item[i]);
                continue;
            }
            const lev_validation *v = &res[i].v;
            if (res[i].status) {
                printf("%-*.*s failed: %s\n", nw, nw, trips[i].name,
                       lev_status_name(res[i].status));
                continue;
            }
            printf("%-*.*s %7.3f %6.1f", nw, nw, trips[i].name,
                   v->distance_m / 1000.0,
                   v->duration_s / 60.0);
            vc_num(stdout, 7, 2, 0, 100.0 * v->soc0);
            if (with_soc) {
                vc_num(stdout, 9, 2, 0, 100.0 * v->dsoc_meas);
                vc_num(stdout, 9, 2, 0, 100.0 * v->dsoc_sim);
                vc_num(stdout, 9, 2, 1, 100.0 * v->soc_final_error);
                vc_num(stdout, 9, 1, 1, v->dsoc_error_pct);
                vc_num(stdout, 8, 2, 0, 100.0 * v->soc_rms_error);
            }
            if (with_power) {
                vc_num(stdout, 9, 3, 0, v->e_meas_J / 3.6e6);
                vc_num(stdout, 9, 3, 0, v->e_sim_J / 3.6e6);
                vc_num(stdout, 9, 1, 1, v->energy_error_pct);
                vc_num(stdout, 8, 1, 0, v->current_rms_error_A);
            }
            vc_num(stdout, 8, 0, 0, v->run.time_outside_band_s);
            if (v->run.depleted)
                printf("  simulated battery empty at %.0f s",
                       v->run.depleted_time_s);
            putchar('\n');
        }
    }
    if (failed < n) {
        printf("\noverall (%zu of %zu trips)        n      mean    median       "
               "rms     worst\n",
               n - failed, n);
        struct {
            const char *what;
            int prec;
        } rows[] = {{"final SOC error, % points", 2},
                    {"delta-SOC error, %", 1},
                    {"RMS SOC error, % points", 2},
                    {"battery energy error, %", 1},
                    {"RMS current error, A", 1}};
        for (int k = 0; k < 5; k++) {
            for (size_t i = 0; i < n; i++) {
                const lev_validation *v = &res[i].v;
                col[i] = NAN;
                if (!use[i] || res[i].status)
                    continue;
                switch (k) {
                case 0: col[i] = 100.0 * v->soc_final_error; break;
                case 1: col[i] = v->dsoc_error_pct; break;
                case 2: col[i] = 100.0 * v->soc_rms_error; break;
                case 3: col[i] = v->energy_error_pct; break;
                default: col[i] = v->current_rms_error_A; break;
                }
            }
            overall(stdout, rows[k].what, col, trips, n, work, rows[k].prec);
        }
        /* where the energy error lies: the battery energy by driving state,
         * summed over the trips with current and voltage */
        double em[LEV_STATE_COUNT] = {0}, es[LEV_STATE_COUNT] = {0};
        int any = 0;
        for (size_t i = 0; i < n; i++) {
            const lev_validation *v = &res[i].v;
            if (!use[i] || res[i].status || !v->has_power)
                continue;
            any = 1;
            for (int k = 0; k < LEV_STATE_COUNT; k++) {
                em[k] += v->e_state_meas_J[k];
                es[k] += v->e_state_sim_J[k];
            }
        }
        if (any) {
            static const char *const ST[LEV_STATE_COUNT] = {
                "standstill", "accelerating", "cruising", "braking"};
            printf("\nbattery energy by driving state, all trips [kWh]   measured "
                   "simulated   error\n");
            for (int k = 0; k < LEV_STATE_COUNT; k++)
                printf("  %-46s %9.3f %9.3f %+7.1f %%\n", ST[k], em[k] / 3.6e6,
                       es[k] / 3.6e6,
                       em[k] != 0.0 ? 100.0 * (es[k] - em[k]) / fabs(em[k]) : NAN);
        }
    }
    if (out && write_table(out, trips, c.logs.item, load_st, res, n, veh.thermal))
        rc = EXIT_OUTPUT;
    if (series && write_series(series, trips, load_st, res, steps, n))
        rc = EXIT_OUTPUT;
    if (failed == n) {
        fprintf(stderr, "levsim validate: no trip could be validated (%zu "
                        "failed)\n", n);
        rc = EXIT_INPUT;
    } else if (failed) {
        fprintf(stderr, "levsim validate: %zu of %zu trips failed; the others "
                        "are reported above\n", failed, n);
        if (!rc)
            rc = EXIT_INPUT;
    }

done:
    for (size_t i = 0; trips && i < n; i++) {
        lev_trip_free(&trips[i]);
        if (steps)
            free(steps[i]);
    }
    free(trips);
    free(load_st);
    free(res);
    free(steps);
    free(col);
    free(work);
    free(model);
    free(use);
    return rc;
}
