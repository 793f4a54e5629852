/* levsim log: import a road-test log, clean it, compare GPS with the speed
 * sensor and write a speed profile levsim run takes. */
#include "log_cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char LOG_HELP[] =
    "usage: levsim log --log FILE [options]\n"
    "\n"
    "Reads a logged trip (CSV with a header row), maps its columns to time,\n"
    "speed, GPS position, altitude, motor speed, SOC, battery current and\n"
    "voltage, cleans it and prints what was done: duplicate and backward time\n"
    "stamps, gaps, irregular sampling, impossible values, each with the file\n"
    "lines concerned.  Compares the speed computed from the GPS fixes with the\n"
    "speed sensor, and writes the trip resampled to the simulation step as a\n"
    "cycle for levsim run --cycle (docs/logs.md).\n"
    "\n"
    "options:\n"
    "  --log FILE           the log (CSV)\n"
    "  --mapping FILE       column mapping file: one QUANTITY=COLUMN[:UNIT] a line\n"
    "  --column Q=COL[:U]   map one column (repeatable; after --mapping), e.g.\n"
    "                       --column speed=v_kmh:kmh --column current=I:-A;\n"
    "                       quantities: time speed lat lon alt motor_speed soc\n"
    "                       current voltage ambient aux_power; units: s ms kmh\n"
    "                       mps deg m rpm radps pct fraction A -A (discharge\n"
    "                       negative) V C W kW;\n"
    "                       COL none:\n"
    "                       do not use. Unmapped quantities are looked for under\n"
    "                       the standard names (time_s, speed_kmh, lat_deg, ...)\n"
    "  --dt S               simulation step of the outputs, s; default 1\n"
    "  --gap-s S            an interval longer than S is a gap; default twice the\n"
    "                       median interval\n"
    "  --split              split the trip at every gap (default: bridge it\n"
    "                       linearly)\n"
    "  --accel-max A        speed rises beyond A m/s2 are flagged; default 4\n"
    "  --decel-max A        speed drops beyond A m/s2 are flagged; default 9.81\n"
    "  --filter SPEC        filter the speed before writing (repeatable, in\n"
    "                       order): ma:W, ma-centred:W, hampel:W:T, sg:W:ORDER\n"
    "  --thesis             the thesis's filter, Savitzky-Golay sg:7:3\n"
    "  --out FILE           the cycle CSV (time_s, speed_kmh[, grade_rad]); with\n"
    "                       --split one file per part, FILE_part1.csv, ...\n"
    "  --grade              add the road grade from the cleaned altitude to --out,\n"
    "                       over a window of road (GPS altitude comes in 1 m\n"
    "                       steps: grades from single steps are not drivable)\n"
    "  --grade-window-m L   that window, m; default 100\n"
    "  --resampled FILE     every quantity at the step, with the file line and\n"
    "                       the cleaning flags of each sample\n"
    "  --flags FILE         every cleaning action: line, time, kind, action,\n"
    "                       value, new value\n"
    "  --list N             file lines shown per kind of action; default 5\n"
    "  --quiet              print nothing but errors\n"
    "  --help               this text\n"
    "\n"
    "Exit status: 0 ok; 1 usage; 2 a log that cannot be used; 4 output error.\n";

static void print_lines(FILE *f, const lev_clean_report *r, int kind,
                        int list)
{
    size_t shown = 0, total = r->count[kind];
    if (!total || list <= 0)
        return;
    fputs(" (line", f);
    if (total > 1)
        fputc('s', f);
    for (size_t i = 0; i < r->n_events && shown < (size_t)list; i++)
        if (r->events[i].kind == kind)
            fprintf(f, "%s %d", shown++ ? "," : "", r->events[i].line);
    if (total > shown)
        fprintf(f, ", ... %zu more", total - shown);
    fputc(')', f);
}

static void print_clean(FILE *f, const lev_log *raw, const lev_log *g,
                        const lev_clean_report *r, const lev_clean_options *o,
                        int list)
{
    fprintf(f, "levsim log: %s\ncolumns:", raw->file);
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++)
        if (raw->q[q])
            fprintf(f, " %s <- %s [%s];", lev_log_qty_name(q), raw->column[q],
                    lev_log_unit_name(raw->unit[q]));
    fprintf(f, "\nnot used: %s\n", raw->unused[0] ? raw->unused : "-");
    for (int q = 0; q < LEV_LOG_QTY_COUNT; q++) {
        if (raw->empty_dropped[q])
            fprintf(f, "empty fields: %s (%s) dropped: more than %d in a row "
                       "from line %d, or at an end of the log\n",
                    lev_log_qty_name(q), raw->column[q], LEV_LOG_EMPTY_BRIDGE_MAX,
                    raw->empty_line[q]);
        else if (raw->empty_bridged[q])
            fprintf(f, "empty fields: %s (%s) %zu bridged linearly, the first "
                       "on line %d\n",
                    lev_log_qty_name(q), raw->column[q], raw->empty_bridged[q],
                    raw->empty_line[q]);
    }
    const double *t = g->q[LEV_LOG_TIME];
    fprintf(f, "\nrows                 %zu read, %zu kept\n", r->rows_read,
            r->rows_kept);
    fprintf(f, "time                 %g .. %g s (%.0f s), median interval %g s\n",
            t[0], t[g->n - 1], r->duration_s, r->dt_median_s);
    fprintf(f, "\ncleaning (--flags FILE lists every action)\n");
    char what[96];
    for (int k = 0; k < LEV_CLEAN_KIND_COUNT; k++) {
        switch (k) {
        case LEV_CLEAN_GAP:
            snprintf(what, sizeof what, "gaps > %g s", r->gap_threshold_s);
            break;
        case LEV_CLEAN_SPEED_HIGH:
            snprintf(what, sizeof what, "speed > %g km/h",
                     o->speed_max_mps * 3.6);
            break;
        case LEV_CLEAN_ACCEL:
            snprintf(what, sizeof what, "speed rise > %g m/s2",
                     o->accel_max_mps2);
            break;
        case LEV_CLEAN_DECEL:
            snprintf(what, sizeof what, "speed drop > %g m/s2",
                     o->decel_max_mps2);
            break;
        default:
            snprintf(what, sizeof what, "%s", lev_clean_kind_name(k));
            for (char *p = what; *p; p++)
                if (*p == '_')
                    *p = ' ';
        }
        if ((k == LEV_CLEAN_GPS_GLITCH &&
             (!g->q[LEV_LOG_LAT] || !g->q[LEV_LOG_LON])) ||
            (k == LEV_CLEAN_ALT_GLITCH && !g->q[LEV_LOG_ALT]) ||
            (k == LEV_CLEAN_SOC_RANGE && !g->q[LEV_LOG_SOC]) ||
            (k == LEV_CLEAN_AUX_NEGATIVE && !g->q[LEV_LOG_AUX]) ||
            (k == LEV_CLEAN_SHORT_SEGMENT && o->gap_mode != LEV_GAP_SPLIT))
            continue;
        fprintf(f, "  %-22s %6zu", what, r->count[k]);
        if (r->count[k])
            fprintf(f, "  %s", lev_clean_kind_action(k, o->gap_mode));
        print_lines(f, r, k, list);
        fputc('\n', f);
    }
    if (r->count[LEV_CLEAN_GAP])
        fprintf(f, "  gaps: %.0f s in total, longest %.0f s (before line %d)%s",
                r->gap_total_s, r->gap_max_s, r->gap_max_line,
                o->gap_mode == LEV_GAP_BRIDGE ? "" : "\n");
    if (r->count[LEV_CLEAN_GAP] && o->gap_mode == LEV_GAP_BRIDGE)
        fprintf(f, "; the bridges add %.3f km\n", r->gap_distance_m / 1000.0);
    fprintf(f, "  parts                  %6zu\n", r->n_segments);
    fprintf(f, "\ndistance (sensor)    %.3f km\n", r->distance_sensor_m / 1000.0);
}

static void print_gps(FILE *f, const lev_gps_report *p)
{
    const double K = 3.6;
    fprintf(f, "\nGPS speed vs the speed sensor\n");
    fprintf(f, "  fixes                %zu (median %.3g s apart), %zu rows with "
               "a glitch not used\n",
            p->n_fixes, p->fix_interval_median_s, p->n_glitches);
    fprintf(f, "  distance             sensor %.3f km, GPS %.3f km (%+.2f %%) "
               "over %.0f s\n",
            p->distance_sensor_m / 1000.0, p->distance_gps_m / 1000.0,
            p->distance_diff_pct, p->span_s);
    fprintf(f, "  speed difference     RMS %.2f km/h per fix interval, %.2f "
               "km/h per row; mean %+.2f km/h\n",
            p->rms_interval_mps * K, p->rms_sample_mps * K, p->bias_mps * K);
    fprintf(f, "  top speed            sensor %.1f km/h, GPS %.1f km/h\n",
            p->sensor_speed_max_mps * K, p->gps_speed_max_mps * K);
}

static void print_battery(FILE *f, const lev_log *g, double dist_m)
{
    const double *t = g->q[LEV_LOG_TIME];
    if (g->q[LEV_LOG_AMBIENT]) {
        /* the thermal model takes the ambient from here (docs/temperature.md) */
        const double *a = g->q[LEV_LOG_AMBIENT];
        double lo = a[0], hi = a[0], sum = 0.0;
        for (size_t k = 0; k < g->n; k++) {
            lo = a[k] < lo ? a[k] : lo;
            hi = a[k] > hi ? a[k] : hi;
            sum += a[k];
        }
        if (hi == lo)
            fprintf(f, "\nambient              %.1f °C, constant over the trip (a "
                       "coarse sensor, or one that holds its value: the thermal "
                       "model takes it as it is)\n", lo);
        else
            fprintf(f, "\nambient              %.1f .. %.1f °C, mean %.1f °C\n", lo,
                    hi, sum / (double)g->n);
    } else {
        fprintf(f, "\nambient              none logged (map one with --column "
                   "ambient=COLUMN:C; without it the thermal model uses the "
                   "vehicle's thermal.ambient_C)\n");
    }
    if (g->q[LEV_LOG_SOC])
        fprintf(f, "\nSOC                  %.2f %% -> %.2f %% (%+.2f points)\n",
                100.0 * g->q[LEV_LOG_SOC][0], 100.0 * g->q[LEV_LOG_SOC][g->n - 1],
                100.0 * (g->q[LEV_LOG_SOC][g->n - 1] - g->q[LEV_LOG_SOC][0]));
    if (!g->q[LEV_LOG_CURRENT] || !g->q[LEV_LOG_VOLTAGE])
        return;
    const double *i_a = g->q[LEV_LOG_CURRENT], *u = g->q[LEV_LOG_VOLTAGE];
    double out = 0.0, in = 0.0, ah = 0.0;
    for (size_t k = 1; k < g->n; k++) {
        double dt = t[k] - t[k - 1];
        double p = 0.5 * (i_a[k] * u[k] + i_a[k - 1] * u[k - 1]);
        if (p > 0.0)
            out += p * dt;
        else
            in -= p * dt;
        ah += 0.5 * (i_a[k] + i_a[k - 1]) * dt;
    }
    fprintf(f, "battery (V x I)      %.3f kWh out, %.3f kWh in, net %.3f kWh, "
               "%.1f Ah; %.1f Wh/km\n",
            out / 3.6e6, in / 3.6e6, (out - in) / 3.6e6, ah / 3600.0,
            dist_m > 0.0 ? (out - in) / 3600.0 / (dist_m / 1000.0) : 0.0);
}

static int write_flags(const char *path, const lev_clean_report *r, int mode)
{
    cli_out o;
    if (cli_out_open(&o, path))
        return -1;
    fputs("line,time_s,kind,action,value,new_value\n", o.f);
    for (size_t i = 0; i < r->n_events; i++) {
        const lev_clean_event *e = &r->events[i];
        fprintf(o.f, "%d,", e->line);
        cli_csv_num(o.f, e->time_s);
        fprintf(o.f, ",%s,%s,", lev_clean_kind_name(e->kind),
                lev_clean_kind_action(e->kind, mode));
        cli_csv_num(o.f, e->before);
        fputc(',', o.f);
        cli_csv_num(o.f, e->after);
        fputc('\n', o.f);
    }
    return cli_out_close(&o);
}

static void flag_text(FILE *f, unsigned flags)
{
    int any = 0;
    for (int k = 0; k < LEV_CLEAN_KIND_COUNT; k++)
        if (flags & (1u << k)) {
            fprintf(f, "%s%s", any ? "|" : "", lev_clean_kind_name(k));
            any = 1;
        }
}

/* The resampled parts, one file. */
static int write_resampled(const char *path, lev_log *parts, size_t nparts,
                           double **filtered)
{
    cli_out o;
    if (cli_out_open(&o, path))
        return -1;
    FILE *f = o.f;
    const lev_log *g0 = &parts[0];
    fputs("time_s,part,line,speed_kmh", f);
    if (filtered)
        fputs(",speed_filtered_kmh", f);
    static const char *const COLS[LEV_LOG_QTY_COUNT] = {
        NULL, NULL, "lat_deg", "lon_deg", "alt_m", "motor_rpm", "soc_pct",
        "current_A", "voltage_V", "ambient_C", "aux_power_W", "mass_kg",
        "speed_limit_kmh"};
    for (int q = 2; q < LEV_LOG_QTY_COUNT; q++)
        if (g0->q[q])
            fprintf(f, ",%s", COLS[q]);
    fputs(",flags\n", f);
    for (size_t s = 0; s < nparts; s++) {
        const lev_log *g = &parts[s];
        for (size_t i = 0; i < g->n; i++) {
            cli_csv_num(f, g->q[LEV_LOG_TIME][i]);
            fprintf(f, ",%zu,%d,", s + 1, g->line[i]);
            cli_csv_num(f, g->q[LEV_LOG_SPEED][i] * 3.6);
            if (filtered) {
                fputc(',', f);
                cli_csv_num(f, filtered[s][i] * 3.6);
            }
            for (int q = 2; q < LEV_LOG_QTY_COUNT; q++) {
                if (!g->q[q])
                    continue;
                double x = g->q[q][i];
                if (q == LEV_LOG_MOTOR)
                    x *= 30.0 / 3.14159265358979323846;
                else if (q == LEV_LOG_LIMIT)
                    x *= 3.6;
                else if (q == LEV_LOG_SOC)
                    x *= 100.0;
                fputc(',', f);
                cli_csv_num(f, x);
            }
            fputc(',', f);
            flag_text(f, g->flags[i]);
            fputc('\n', f);
        }
    }
    return cli_out_close(&o);
}

int cmd_log(int argc, char **argv)
{
    const char *path = NULL, *mapping = NULL, *out = NULL, *resampled = NULL,
               *flags = NULL;
    cli_list columns = {0}, filters = {0};
    double dt = 1.0, gap_s = 0.0, list = 5.0;
    int split = 0, quiet = 0, thesis = 0, want_grade = 0;
    double grade_window = 100.0;
    lev_clean_options co;
    lev_clean_options_default(&co);
    const cli_option opts[] = {
        {"--log", CLI_STRING, &path},
        {"--mapping", CLI_STRING, &mapping},
        {"--column", CLI_LIST, &columns},
        {"--dt", CLI_NUMBER, &dt},
        {"--gap-s", CLI_NUMBER, &gap_s},
        {"--split", CLI_FLAG, &split},
        {"--accel-max", CLI_NUMBER, &co.accel_max_mps2},
        {"--decel-max", CLI_NUMBER, &co.decel_max_mps2},
        {"--filter", CLI_LIST, &filters},
        {"--thesis", CLI_FLAG, &thesis},
        {"--out", CLI_STRING, &out},
        {"--grade", CLI_FLAG, &want_grade},
        {"--grade-window-m", CLI_NUMBER, &grade_window},
        {"--resampled", CLI_STRING, &resampled},
        {"--flags", CLI_STRING, &flags},
        {"--list", CLI_NUMBER, &list},
        {"--quiet", CLI_FLAG, &quiet},
        {NULL, 0, NULL}};
    int pr = cli_parse_options("log", argc, argv, opts, LOG_HELP);
    if (pr)
        return pr > 0 ? EXIT_OK_ : EXIT_USAGE;
    {
        const char *outs[] = {out, resampled, flags}, *ins[] = {path, mapping};
        if (cli_plan_outputs(outs, 3, ins, 2))
            return EXIT_OUTPUT;
    }
    if (!path) {
        fputs("levsim log: no log given: --log FILE (see levsim log --help)\n",
              stderr);
        return EXIT_USAGE;
    }
    if (gap_s < 0.0 || list < 0.0 || list > 1e6) {
        fprintf(stderr, "levsim log: %s must be >= 0\n",
                gap_s < 0.0 ? "--gap-s" : "--list");
        return EXIT_USAGE;
    }
    lev_filter_spec chain[CLI_FILTERS_MAX];
    int nchain = 0;
    if (cli_parse_filters("log", &filters, thesis, chain, &nchain))
        return EXIT_USAGE;
    co.gap_s = gap_s;
    co.gap_mode = split ? LEV_GAP_SPLIT : LEV_GAP_BRIDGE;

    lev_error err;
    lev_error_clear(&err);
    lev_log raw, g;
    lev_clean_report rep;
    lev_log *parts = NULL;
    double **filt = NULL;
    lev_filter_report *frep = NULL;
    int rc = EXIT_OK_;
    int st = cli_log_read_clean(path, mapping, &columns, &co, &raw, &g, &rep,
                                &err);
    if (!st && want_grade && !g.q[LEV_LOG_ALT]) {
        snprintf(err.message, sizeof err.message,
                 "%s: --grade: the log has no altitude column",
                 path);
        st = LEV_E_INVALID;
    }
    if (!st) {
        parts = calloc(g.nseg, sizeof *parts);
        filt = nchain ? calloc(g.nseg, sizeof *filt) : NULL;
        frep = nchain ? calloc(g.nseg, sizeof *frep) : NULL;
        if (!parts || (nchain && (!filt || !frep))) {
            snprintf(err.message, sizeof err.message, "out of memory");
            st = LEV_E_NOMEM;
        }
    }
    double dist_cycle = 0.0;
    size_t samples = 0;
    double **grade = NULL;
    if (!st && want_grade && !(grade = calloc(g.nseg, sizeof *grade))) {
        snprintf(err.message, sizeof err.message, "out of memory");
        st = LEV_E_NOMEM;
    }
    for (size_t s = 0; !st && s < g.nseg; s++) {
        st = lev_log_resample(&g, s, dt, &parts[s], &err);
        if (st)
            break;
        lev_log *p = &parts[s];
        if (nchain) {
            filt[s] = malloc(p->n * sizeof **filt);
            if (!filt[s]) {
                snprintf(err.message, sizeof err.message, "out of memory");
                st = LEV_E_NOMEM;
                break;
            }
            st = lev_filter_profile(chain, nchain, p->q[LEV_LOG_SPEED], p->n,
                                    dt, filt[s], &frep[s], &err);
            if (st)
                break;
        }
        if (grade) {
            grade[s] = malloc(p->n * sizeof **grade);
            if (!grade[s]) {
                snprintf(err.message, sizeof err.message, "out of memory");
                st = LEV_E_NOMEM;
                break;
            }
            st = lev_log_grade(p, 0, grade_window, grade[s], &err);
            if (st)
                break;
        }
        const double *v = nchain ? filt[s] : p->q[LEV_LOG_SPEED];
        if (out) {
            /* the cycle written must be one levsim run reads: the checks
             * of lev_log_to_cycle (speed and grade, with the row), and the
             * same speed limit on the filtered speed */
            lev_cycle chk;
            st = lev_log_to_cycle(p, dt, grade ? grade[s] : NULL, &chk, &err);
            lev_cycle_free(&chk);
            for (size_t i = 0; !st && i < p->n; i++)
                if (!(v[i] <= LEV_CYCLE_SPEED_MAX_MPS)) {
                    snprintf(err.message, sizeof err.message,
                             "%s:%d: speed: filtered speed %g km/h is above "
                             "the %g km/h a drive cycle may ask for",
                             p->file, p->line[i], v[i] * 3.6,
                             LEV_CYCLE_SPEED_MAX_MPS * 3.6);
                    snprintf(err.file, sizeof err.file, "%s", p->file);
                    st = LEV_E_INVALID;
                }
            if (st)
                break;
        }
        for (size_t i = 1; i < p->n; i++)
            dist_cycle += v[i] * dt;
        samples += p->n;
    }
    if (st) {
        if (err.file[0] == '\0' && !strstr(err.message, path))
            fprintf(stderr, "levsim log: %s: %s\n", path, err.message);
        else
            fprintf(stderr, "levsim log: %s\n", err.message);
        /* a bad --column is a usage error, like a bad --filter */
        rc = strcmp(err.file, "--column") == 0 ? EXIT_USAGE : EXIT_INPUT;
        goto done;
    }

    lev_gps_report gps;
    int have_gps = g.q[LEV_LOG_LAT] && g.q[LEV_LOG_LON];
    int gps_st = have_gps ? lev_log_gps_compare(&g, NULL, &gps, &err) : 1;
    if (!quiet) {
        print_clean(stdout, &raw, &g, &rep, &co, (int)list);
        if (!have_gps)
            printf("\nGPS speed vs the speed sensor: the log has no GPS "
                   "position\n");
        else if (gps_st)
            printf("\nGPS speed vs the speed sensor: %s\n", err.message);
        else
            print_gps(stdout, &gps);
        print_battery(stdout, &g, rep.distance_sensor_m);
        char ctext[256];
        cli_filter_chain_text(chain, nchain, ctext, sizeof ctext);
        printf("\nresampled to %g s: %zu samples in %zu part%s, %.3f km as "
               "levsim run integrates it%s%s\n",
               dt, samples, g.nseg, g.nseg == 1 ? "" : "s",
               dist_cycle / 1000.0, nchain ? ", filtered " : "",
               nchain ? ctext : "");
        for (size_t s = 0; nchain && s < g.nseg; s++) {
            if (g.nseg > 1)
                printf("part %zu: ", s + 1);
            cli_print_filter_report(stdout, ctext, &frep[s]);
        }
    }
    for (size_t s = 0; out && s < g.nseg; s++) {
        char file[1100];
        if (g.nseg > 1)
            cli_part_path(out, s + 1, file, sizeof file);
        else
            snprintf(file, sizeof file, "%s", out);
        const lev_log *p = &parts[s];
        if (cli_write_cycle_csv(file, p->q[LEV_LOG_TIME],
                                nchain ? filt[s] : p->q[LEV_LOG_SPEED],
                                grade ? grade[s] : NULL, "grade_rad", p->n))
            rc = EXIT_OUTPUT;
        else if (!quiet)
            printf("wrote %s (%zu samples)\n", file, p->n);
    }
    if (resampled && write_resampled(resampled, parts, g.nseg, filt))
        rc = EXIT_OUTPUT;
    if (flags && write_flags(flags, &rep, co.gap_mode))
        rc = EXIT_OUTPUT;

done:
    for (size_t s = 0; parts && s < g.nseg; s++) {
        lev_log_free(&parts[s]);
        if (filt)
            free(filt[s]);
        if (grade)
            free(grade[s]);
    }
    free(grade);
    free(parts);
    free(filt);
    free(frep);
    lev_clean_report_free(&rep);
    lev_log_free(&g);
    lev_log_free(&raw);
    return rc;
}
