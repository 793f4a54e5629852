/* levsim report: runs a vehicle on a cycle and the range test, and writes
 * a folder with every figure (PNG, SVG, PDF), the data each draws, the
 * summary table, the per-step and per-repetition files and an index.html
 * that shows them. */
#define _POSIX_C_SOURCE 200809L /* mkdir */
#include "cli.h"
#include "log_cli.h"
#include "plot.h"

#include <ctype.h>
#include <stddef.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#ifdef LEVSIM_HAVE_PLPLOT

static const char REPORT_HELP[] =
    "usage: levsim report --out DIR [options]\n"
    "\n"
    "Runs the vehicle on the cycle (as levsim run) and the range test on the\n"
    "same cycle (as levsim range), and writes into DIR every figure of\n"
    "levsim plot (docs/plots.md) as PNG, SVG and PDF, the series each draws\n"
    "(data/KIND.csv), the summary (summary.txt, summary.json), every step\n"
    "(steps.csv), the range test's repetitions (range.csv) and index.html,\n"
    "which shows them all with the summary table and the command that\n"
    "redraws each figure.  A figure the data cannot support (the CVT map of a\n"
    "fixed-ratio gearbox, the GPS figure of a log without GPS) is left out\n"
    "with the reason in index.html.\n"
    "\n"
    "With --log FILE the cycle is the road-test log's speed, read and cleaned\n"
    "as levsim log does, resampled to --dt and filtered (--filter, default the\n"
    "thesis's sg:7:3); the report adds the log's figures (GPS vs sensor speed,\n"
    "the filter comparisons), the trip simulated from its own SOC against the\n"
    "measured one and the thesis's K_r x aux sensitivity grid (as levsim\n"
    "validate runs it), its cleaning and GPS numbers in index.html and the\n"
    "cycle the vehicle ran (log_cycle.csv, as levsim log --out writes it).\n"
    "\n"
    "options:\n"
    "  --out DIR            the folder (created, with its parents, if missing)\n"
    "  --vehicle NAME|FILE  preset or vehicle file; default quadricycle\n"
    "  --cycle NAME|FILE    built-in cycle or CSV; default ECE15\n"
    "  --log FILE           a road-test log instead of a cycle (docs/logs.md)\n"
    "  --mapping FILE       the log's column mapping file (as levsim log)\n"
    "  --column Q=COL[:U]   map one log column (repeatable; as levsim log)\n"
    "  --filter SPEC        filter of the log's speed for the run (repeatable,\n"
    "                       in order; as levsim log); default sg:7:3\n"
    "  --set KEY=VALUE      override a vehicle value (repeatable)\n"
    "  --soc0 X             initial SOC of the run (the range test starts full);\n"
    "                       default 1\n"
    "  --dt S               simulation step, s; default 1\n"
    "  --thermal, --ambient-C T, --battery-temp0-C T\n"
    "                       the temperature model, as levsim run\n"
    "                       (docs/temperature.md)\n"
    "  --band-kmh V         trace tolerance band half-width, km/h; default 2\n"
    "  --band-s T           trace tolerance band in time, s; default 1\n"
    "  --formats LIST       figure formats, comma-separated from png, svg, pdf;\n"
    "                       default png,svg,pdf\n"
    "  --no-range           leave the range test out\n"
    "  --max-cycles N       range test repetition limit; default 10000\n"
    "  --excursion-s T      range test: longest excursion tolerated, s; default 0\n"
    "  --wmtc               range test: WMTC tolerance\n"
    "  --strict             range test: stop on any excursion\n"
    "  --charger-eff X      mains to battery efficiency for the recharge; 0.90\n"
    "  --quiet              print nothing on success\n"
    "  --help               this text\n"
    "\n"
    "Exit status: 0 ok; 1 usage; 2 unusable input; 3 the battery reached its\n"
    "SOC floor during the run (the report covers it up to there); 4 output\n"
    "error.\n";

/* ---- small writers ------------------------------------------------------ */

static void html_text(FILE *f, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '&': fputs("&amp;", f); break;
        case '"': fputs("&quot;", f); break;
        default: fputc(*s, f); break;
        }
    }
}

/* A word of a shell command, quoted when it needs it. */
static void shell_word(char *buf, size_t size, size_t *len, const char *w)
{
    int plain = *w != '\0';
    for (const char *p = w; *p; p++)
        if (!(isalnum((unsigned char)*p) || strchr("-_./=,:+@%", *p)))
            plain = 0;
    if (*len >= size)
        return;
    if (plain) {
        *len += (size_t)snprintf(buf + *len, size - *len, " %s", w);
        return;
    }
    *len += (size_t)snprintf(buf + *len, size - *len, " '");
    for (const char *p = w; *p && *len < size; p++) {
        if (*p == '\'')
            *len += (size_t)snprintf(buf + *len, size - *len, "'\\''");
        else
            *len += (size_t)snprintf(buf + *len, size - *len, "%c", *p);
    }
    if (*len < size)
        *len += (size_t)snprintf(buf + *len, size - *len, "'");
}

static int make_dirs(const char *path)
{
    char buf[1024];
    if (strlen(path) >= sizeof buf)
        return -1;
    snprintf(buf, sizeof buf, "%s", path);
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST)
            return -1;
        *p = '/';
    }
    if (mkdir(buf, 0777) != 0 && errno != EEXIST)
        return -1;
    struct stat st;
    return stat(buf, &st) == 0 && S_ISDIR(st.st_mode) ? 0 : -1;
}

static int join(char *buf, size_t size, const char *dir, const char *name)
{
    int n = snprintf(buf, size, "%s/%s", dir, name);
    if (n < 0 || (size_t)n >= size) {
        fprintf(stderr, "levsim report: %s/%s: path too long\n", dir, name);
        return -1;
    }
    return 0;
}

static int write_summary_txt(const char *path, const plot_job *j)
{
    cli_out o;
    if (cli_out_open(&o, path))
        return -1;
    print_summary(o.f, &j->veh, &j->cyc, &j->sum, &j->run_opts, &j->derived);
    return cli_out_close(&o);
}

/* ---- index.html --------------------------------------------------------- */

typedef struct fig_result {
    const plot_kind *kind;
    int drawn;
    char why[1024];
} fig_result;

static void row(FILE *f, const char *label, const char *unit, const char *fmt,
                double v)
{
    fputs("<tr><td>", f);
    html_text(f, label);
    fputs("</td><td class=\"n\">", f);
    if (isfinite(v))
        fprintf(f, fmt, v);
    else
        fputs("&ndash;", f);
    fputs("</td><td>", f);
    html_text(f, unit);
    fputs("</td></tr>\n", f);
}

static void row_text(FILE *f, const char *label, const char *value)
{
    fputs("<tr><td>", f);
    html_text(f, label);
    fputs("</td><td class=\"n\">", f);
    html_text(f, value);
    fputs("</td><td></td></tr>\n", f);
}

static void summary_table(FILE *f, const plot_job *j)
{
    const lev_summary *s = &j->sum;
    const double Wh = 3600.0;
    fputs("<table>\n<tr><th>run</th><th>value</th><th>unit</th></tr>\n", f);
    row(f, "distance driven", "km", "%.4f", s->distance_m / 1000.0);
    row(f, "distance of the cycle", "km", "%.4f", s->distance_target_m / 1000.0);
    row(f, "duration", "s", "%.0f", s->duration_s);
    row(f, "energy at the wheels, positive", "Wh", "%.2f", s->e_wheel_pos_J / Wh);
    row(f, "energy at the wheels, negative", "Wh", "%.2f", s->e_wheel_neg_J / Wh);
    row(f, "motor mechanical energy, positive", "Wh", "%.2f", s->e_motor_mech_pos_J / Wh);
    row(f, "motor mechanical energy, negative", "Wh", "%.2f", s->e_motor_mech_neg_J / Wh);
    row(f, "motor electrical energy, positive", "Wh", "%.2f", s->e_motor_elec_pos_J / Wh);
    row(f, "motor electrical energy, negative", "Wh", "%.2f", s->e_motor_elec_neg_J / Wh);
    row(f, "battery energy at the terminals, net", "Wh", "%.2f", s->e_battery_J / Wh);
    row(f, "battery consumption", "Wh/km", "%.2f", s->battery_Wh_per_km);
    row(f, "charge", "Ah", "%.4f", s->charge_Ah);
    row(f, "SOC at the start", "", "%.5f", s->soc0);
    row(f, "SOC at the end", "", "%.5f", s->soc_final);
    row(f, "SOC used", "%", "%.3f", 100.0 * s->delta_soc);
    row(f, "peak wheel power", "W", "%.0f", s->p_wheel_peak_W);
    row(f, "peak motor mechanical power", "W", "%.0f", s->p_motor_mech_peak_W);
    row(f, "peak battery power", "W", "%.0f", s->p_battery_peak_W);
    row(f, "lowest battery power (regeneration)", "W", "%.0f", s->p_battery_min_W);
    row(f, "peak battery current", "A", "%.1f", s->current_peak_A);
    row(f, "peak motor speed", "rpm", "%.0f", s->omega_motor_peak_radps * 30.0 / 3.14159265358979);
    row(f, "mean gearbox ratio (moving)", "", "%.3f", s->ratio_mean);
    row(f, "mean motor efficiency (motoring, energy-weighted)", "", "%.3f", s->eff_motor_mean);
    row(f, "largest speed deficit", "km/h", "%.2f", s->speed_deficit_max_mps * 3.6);
    row(f, "time outside the tolerance band", "s", "%.0f", s->time_outside_band_s);
    row(f, "distance deficit", "km", "%.4f", s->distance_deficit_m / 1000.0);
    row(f, "steps at the motor torque limit", "", "%.0f", (double)s->n_torque_limit);
    row(f, "steps at the battery power limit", "", "%.0f", (double)s->n_batt_limit);
    row(f, "steps at the governed top speed", "", "%.0f", (double)s->n_speed_limit);
    row(f, "steps with the motor derated", "", "%.0f", (double)s->n_derated);
    row(f, "energy audit residual", "%", "%.2e", s->audit_residual_pct);
    if (j->veh.thermal) { /* docs/temperature.md */
        row(f, "ambient (mean)", "°C", "%.1f", s->ambient_mean_C);
        row(f, "battery pack at the start", "°C", "%.2f", s->battery_temp_start_C);
        row(f, "battery pack at the end", "°C", "%.2f", s->battery_temp_end_C);
        row(f, "climate load (heating, cooling)", "Wh", "%.2f", s->e_climate_J / Wh);
        row(f, "steps with the pack beyond a temperature table", "", "%.0f",
            (double)s->n_temp_outside);
    }
    if (j->run_status == LEV_E_DEPLETED)
        row_text(f, "the battery reached its SOC floor", j->run_message);
    fputs("</table>\n", f);
}

static void range_table(FILE *f, const plot_job *j)
{
    const lev_range_result *r = &j->range;
    const lev_range_options *o = &j->range_opts;
    fputs("<table>\n<tr><th>range test</th><th>value</th><th>unit</th></tr>\n", f);
    row(f, "range", "km", "%.2f", r->range_km);
    row(f, "repetitions of the cycle", "", "%.2f", r->cycles);
    row_text(f, "stopped by", lev_range_stop_name(r->stop_reason));
    row(f, "stopped at test time", "s", "%.0f", r->stop_time_s);
    row(f, "SOC at the end", "", "%.4f", r->soc_end);
    row(f, "battery energy out", "Wh", "%.1f", r->battery_Wh);
    row(f, "battery consumption", "Wh/km", "%.2f", r->battery_Wh_per_km);
    row(f, "charge", "Ah", "%.2f", r->charge_Ah);
    row(f, "recharge current", "A", "%.1f", r->recharge_current_A);
    row(f, "recharge time", "h", "%.2f", r->recharge_time_h);
    row(f, "energy into the battery on recharge", "Wh", "%.1f", r->recharge_battery_Wh);
    row(f, "charger efficiency", "", "%.2f", o->charger_eff);
    row(f, "energy from the mains", "Wh", "%.1f", r->mains_Wh);
    row(f, "consumption from the mains", "Wh/km", "%.2f", r->mains_Wh_per_km);
    row(f, "outside the band on a full battery (per repetition)", "s", "%.0f",
        r->outside_first_cycle_s);
    fputs("</table>\n", f);
}

/* A row whose value is text that may be long: left-aligned, over the
 * value and unit columns. */
static void row_wide(FILE *f, const char *label, const char *value)
{
    fputs("<tr><td>", f);
    html_text(f, label);
    fputs("</td><td colspan=\"2\">", f);
    html_text(f, value);
    fputs("</td></tr>\n", f);
}

/* The log: what levsim log prints of it, and the cycle made of it. */
static void log_table(FILE *f, const plot_job *j)
{
    const lev_log *raw = &j->log_raw, *g = &j->log_clean;
    const lev_clean_report *r = &j->log_rep;
    char text[1400];
    size_t len = 0;
    text[0] = '\0';
    for (int q = 0; q < LEV_LOG_QTY_COUNT && len < sizeof text; q++)
        if (raw->q[q])
            len += (size_t)snprintf(text + len, sizeof text - len, "%s%s \xe2\x86\x90 %s [%s]",
                                    len ? "; " : "", lev_log_qty_name(q),
                                    raw->column[q], lev_log_unit_name(raw->unit[q]));
    fputs("<table>\n<tr><th>road-test log</th><th>value</th><th>unit or action"
          "</th></tr>\n", f);
    row_wide(f, "file", j->log_path);
    if (j->mapping)
        row_wide(f, "mapping", j->mapping);
    row_wide(f, "columns", text);
    row_wide(f, "columns not used", raw->unused[0] ? raw->unused : "-");
    row(f, "rows read", "", "%.0f", (double)r->rows_read);
    row(f, "rows kept", "", "%.0f", (double)r->rows_kept);
    row(f, "duration", "s", "%.0f", r->duration_s);
    row(f, "median interval", "s", "%g", r->dt_median_s);
    for (int k = 0; k < LEV_CLEAN_KIND_COUNT; k++) {
        if ((k == LEV_CLEAN_GPS_GLITCH && (!g->q[LEV_LOG_LAT] || !g->q[LEV_LOG_LON])) ||
            (k == LEV_CLEAN_ALT_GLITCH && !g->q[LEV_LOG_ALT]) ||
            (k == LEV_CLEAN_SOC_RANGE && !g->q[LEV_LOG_SOC]) ||
            (k == LEV_CLEAN_AUX_NEGATIVE && !g->q[LEV_LOG_AUX]) ||
            k == LEV_CLEAN_SHORT_SEGMENT)
            continue;
        snprintf(text, sizeof text, "cleaning: %s", lev_clean_kind_name(k));
        for (char *p = text; *p; p++)
            if (*p == '_')
                *p = ' ';
        row(f, text, r->count[k] ? lev_clean_kind_action(k, LEV_GAP_BRIDGE) : "",
            "%.0f", (double)r->count[k]);
    }
    if (r->count[LEV_CLEAN_GAP]) {
        row(f, "gaps: time in total (bridged linearly)", "s", "%.0f", r->gap_total_s);
        row(f, "gaps: longest", "s", "%.0f", r->gap_max_s);
        row(f, "gaps: distance the bridges add", "km", "%.3f", r->gap_distance_m / 1000.0);
    }
    row(f, "distance (speed sensor)", "km", "%.3f", r->distance_sensor_m / 1000.0);
    if (j->gps_mps) {
        const lev_gps_report *p = &j->gps;
        row(f, "GPS fixes", "", "%.0f", (double)p->n_fixes);
        row(f, "GPS fixes: median interval", "s", "%.3g", p->fix_interval_median_s);
        row(f, "GPS: distance over the fixes' span", "km", "%.3f", p->distance_gps_m / 1000.0);
        row(f, "speed sensor: distance over the same span", "km", "%.3f",
            p->distance_sensor_m / 1000.0);
        row(f, "GPS - sensor distance", "%", "%+.2f", p->distance_diff_pct);
        row(f, "GPS - sensor speed: RMS per fix interval", "km/h", "%.2f",
            p->rms_interval_mps * 3.6);
        row(f, "GPS - sensor speed: RMS per row", "km/h", "%.2f", p->rms_sample_mps * 3.6);
        row(f, "GPS - sensor speed: mean", "km/h", "%+.2f", p->bias_mps * 3.6);
    } else {
        row_wide(f, "GPS speed", j->gps_why);
    }
    double dist = 0.0;
    for (size_t i = 1; i < j->cyc.n; i++)
        dist += j->cyc.speed_mps[i] * j->cyc.dt_s;
    cli_filter_chain_text(j->log_filter, j->nlog_filter, text, sizeof text);
    row(f, "resampled: samples", "", "%.0f", (double)j->log_res.n);
    row(f, "resampled: step", "s", "%g", j->cyc.dt_s);
    row_wide(f, "speed filter of the cycle the vehicle runs", text);
    row(f, "cycle distance (as levsim run integrates it)", "km", "%.3f", dist / 1000.0);
    fputs("</table>\n", f);
}

/* ---- the interactive time series -------------------------------------- */

/* A series the page draws over time: its name and where step i's value
 * comes from (a member of the run's step, an array per step, or a line
 * a + b t), times scale. */
typedef struct iseries {
    const char *name;
    const double *base; /* an array per step, or NULL                      */
    size_t offset;      /* else the step's member (bytes)                  */
    double scale;
    double a, b;        /* with line: a + b t                               */
    int line;
} iseries;

#define ISERIES_MAX 16
#define IBUCKETS 2000
#define IDIRECT_MAX 8000 /* up to this many steps, every step is drawn */

static double iseries_at(const iseries *s, const plot_job *j, size_t i)
{
    if (s->line)
        return (s->a + s->b * j->steps[i].time_s) * s->scale;
    if (s->base)
        return s->base[i] * s->scale;
    double v;
    memcpy(&v, (const char *)&j->steps[i] + s->offset, sizeof v);
    return v * s->scale;
}

static void js_num(FILE *f, double x)
{
    if (isfinite(x))
        cli_put_g10(f, x);
    else
        fputs("null", f);
}

/* series.js: window.LEVSIM_DATA, the run's series over time (every step
 * up to IDIRECT_MAX, else in each of IBUCKETS stretches its first and last
 * step and each series' lowest and highest: decimated for display, every
 * extreme kept), and the range test's repetitions. */
static int write_series_js(const char *path, const plot_job *j, int with_range)
{
    size_t n = j->sum.steps;
    iseries se[ISERIES_MAX];
    int ns = 0;
#define STEP_SERIES(nm, member, k)                                             \
    se[ns++] = (iseries){nm, NULL, offsetof(lev_step, member), k, 0.0, 0.0, 0}
    STEP_SERIES("speed_target_kmh", speed_target_mps, 3.6);
    STEP_SERIES("speed_kmh", speed_mps, 3.6);
    STEP_SERIES("p_wheel_kW", p_wheel_W, 1e-3);
    STEP_SERIES("p_motor_elec_kW", p_motor_elec_W, 1e-3);
    STEP_SERIES("p_battery_kW", p_battery_W, 1e-3);
    STEP_SERIES("current_A", current_A, 1.0);
    STEP_SERIES("soc_pct", soc, 100.0);
    if (j->veh.thermal) {
        STEP_SERIES("battery_temp_C", battery_temp_C, 1.0);
        STEP_SERIES("ambient_C", ambient_C, 1.0);
    }
#undef STEP_SERIES
    /* the log's trip: its measured SOC, the model from the log's own
     * initial SOC, and the regression of the measured SOC on time */
    int trip = j->have_trip && j->trip.soc && j->trip_steps && j->trip.cycle.n == n;
    double *trip_soc = NULL;
    if (trip) {
        trip_soc = malloc(n * sizeof *trip_soc);
        if (!trip_soc)
            return -1;
        for (size_t i = 0; i < n; i++)
            trip_soc[i] = j->trip_steps[i].soc;
        se[ns++] = (iseries){"soc_measured_pct", j->trip.soc, 0, 100.0, 0.0, 0.0, 0};
        se[ns++] = (iseries){"soc_sim_trip_pct", trip_soc, 0, 100.0, 0.0, 0.0, 0};
        if (j->val.has_soc)
            se[ns++] = (iseries){"soc_regression_pct", NULL, 0, 100.0,
                                 j->val.soc_reg_intercept, j->val.soc_reg_slope_per_s, 1};
    }
    /* which steps are drawn */
    unsigned char *keep = calloc(n ? n : 1, 1);
    if (!keep) {
        free(trip_soc);
        return -1;
    }
    size_t shown = 0, buckets = n > IDIRECT_MAX ? IBUCKETS : n;
    for (size_t b = 0; b < buckets; b++) {
        size_t i0 = n * b / buckets, i1 = n * (b + 1) / buckets;
        if (i1 <= i0)
            continue;
        keep[i0] = 1;
        keep[i1 - 1] = 1;
        for (int k = 0; k < ns && n > IDIRECT_MAX; k++) {
            size_t lo = i0, hi = i0;
            double vlo = INFINITY, vhi = -INFINITY;
            for (size_t i = i0; i < i1; i++) {
                double v = iseries_at(&se[k], j, i);
                if (v < vlo) {
                    vlo = v;
                    lo = i;
                }
                if (v > vhi) {
                    vhi = v;
                    hi = i;
                }
            }
            keep[lo] = keep[hi] = 1;
        }
    }
    for (size_t i = 0; i < n; i++)
        shown += keep[i];
    cli_out o;
    if (cli_out_open(&o, path)) {
        free(keep);
        free(trip_soc);
        return -1;
    }
    FILE *f = o.f;
    fprintf(f, "/* levsim report: the series of index.html's interactive plots "
               "(every number as steps.csv has it) */\nwindow.LEVSIM_DATA = {\n"
               "\"n\": %zu, \"shown\": %zu, \"buckets\": %zu,\n\"t\": [",
            n, shown, n > IDIRECT_MAX ? (size_t)IBUCKETS : (size_t)0);
    int first = 1;
    for (size_t i = 0; i < n; i++)
        if (keep[i]) {
            if (!first)
                fputc(',', f);
            js_num(f, j->steps[i].time_s);
            first = 0;
        }
    fputs("],\n\"series\": {", f);
    for (int k = 0; k < ns; k++) {
        fprintf(f, "%s\n\"%s\": [", k ? "," : "", se[k].name);
        first = 1;
        for (size_t i = 0; i < n; i++)
            if (keep[i]) {
                if (!first)
                    fputc(',', f);
                js_num(f, iseries_at(&se[k], j, i));
                first = 0;
            }
        fputc(']', f);
    }
    fputs("}", f);
    if (with_range && j->have_range && j->range.rows) {
        static const char *const RN[] = {"rep", "soc_end_pct", "wh_per_km"};
        fputs(",\n\"range\": {", f);
        for (int c = 0; c < 3; c++) {
            fprintf(f, "%s\"%s\": [", c ? ", " : "", RN[c]);
            for (size_t r = 0; r < j->range.rows; r++) {
                const lev_range_cycle *rc = &j->reps[r];
                double v = c == 0 ? (double)rc->index : c == 1 ? 100.0 * rc->soc_end
                                                              : rc->Wh_per_km;
                if (r)
                    fputc(',', f);
                js_num(f, v);
            }
            fputc(']', f);
        }
        fputs("}", f);
    }
    fputs("\n};\n", f);
    free(keep);
    free(trip_soc);
    return cli_out_close(&o);
}

/* The page's scripts and style: uPlot (vendored, with its licence) and the
 * page's own script, as built into levsim. */
static int write_assets(const char *dir)
{
    size_t na;
    const struct cli_asset *a = cli_assets(&na);
    for (size_t k = 0; k < na; k++) {
        char path[1100];
        cli_out o;
        if (join(path, sizeof path, dir, a[k].name) || cli_out_open(&o, path))
            return -1;
        fwrite(a[k].data, 1, a[k].len, o.f);
        if (cli_out_close(&o))
            return -1;
    }
    return 0;
}

static int write_index(const char *path, const plot_job *j, const fig_result *figs,
                       size_t nfigs, const int *formats, int nformats,
                       const char *plot_args, int with_range)
{
    cli_out o;
    if (cli_out_open(&o, path))
        return -1;
    FILE *f = o.f;
    fputs("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
          "<title>levsim report: ", f);
    html_text(f, j->veh.name);
    fputs(" on ", f);
    html_text(f, j->cyc.name);
    fputs("</title>\n<style>\n"
          "body { font-family: sans-serif; max-width: 62em; margin: 1em auto; "
          "padding: 0 1em; line-height: 1.4; }\n"
          "table { border-collapse: collapse; margin: 0.5em 0 1.5em; }\n"
          "td, th { border: 1px solid #bbb; padding: 0.15em 0.6em; }\n"
          "th { background: #eee; text-align: left; }\n"
          "td.n { text-align: right; font-variant-numeric: tabular-nums; }\n"
          "figure { margin: 2em 0; }\n"
          "figure img { width: 100%; height: auto; border: 1px solid #ddd; }\n"
          "figcaption { margin-top: 0.4em; }\n"
          "code { background: #f4f4f4; padding: 0 0.2em; }\n"
          ".levsim-panel { margin: 0.8em 0; }\n"
          "</style>\n<link rel=\"stylesheet\" href=\"uPlot.min.css\">\n"
          "</head>\n<body>\n<h1>levsim report</h1>\n<p>Vehicle <b>", f);
    html_text(f, j->veh.name);
    fputs(j->have_log ? "</b> on the log <b>" : "</b> on cycle <b>", f);
    html_text(f, j->cyc.name);
    fprintf(f, "</b>, simulation step %g s, initial SOC %g; levsim %s.</p>\n",
            j->cyc.dt_s, j->run_opts.soc0, LEVSIM_VERSION);
    if (j->have_log) {
        char chain[256];
        cli_filter_chain_text(j->log_filter, j->nlog_filter, chain, sizeof chain);
        fputs("<p>The cycle is the speed of the road-test log <code>", f);
        html_text(f, j->log_path);
        fputs("</code>, cleaned as <code>levsim log</code> cleans it (gaps bridged), "
              "resampled to the step and filtered with <code>", f);
        html_text(f, chain);
        fputs("</code>: <a href=\"log_cycle.csv\">log_cycle.csv</a>, as <code>levsim "
              "log --out</code> writes it. The run starts at the initial SOC above, "
              "not at the log's; the validation and sensitivity figures simulate "
              "the trip as <code>levsim validate</code> does, from the log's own "
              "initial SOC and with the road grade from its altitude.</p>\n", f);
    }

    fputs("<h2 id=\"summary\">Summary</h2>\n", f);
    summary_table(f, j);
    fputs("<h2 id=\"interactive\">Interactive time series</h2>\n<p>The run's "
          "series over time, linked: hover for every value at that time; drag "
          "to zoom, the mouse wheel zooms about the cursor, shift and the wheel "
          "pan, a double click shows it all again. <span "
          "id=\"levsim-decimation\"></span> The data are in <a "
          "href=\"series.js\">series.js</a>; the page needs no network (uPlot "
          "1.6.32, MIT: <a href=\"uPlot.LICENSE.txt\">licence</a>).</p>\n"
          "<div id=\"levsim-interactive\"></div>\n"
          "<pre id=\"levsim-extents\" hidden></pre>\n"
          "<pre id=\"levsim-errors\" hidden></pre>\n"
          "<script src=\"uPlot.iife.min.js\"></script>\n"
          "<script src=\"series.js\"></script>\n"
          "<script src=\"levsim_report.js\"></script>\n", f);

    if (j->have_log) {
        fputs("<h2 id=\"log\">Road-test log</h2>\n", f);
        log_table(f, j);
    }
    if (with_range) {
        fputs("<h2 id=\"range-test\">Range test</h2>\n<p>The cycle driven again "
              "and again from full charge (docs/procedure.md); every repetition "
              "is in <a href=\"range.csv\">range.csv</a>.</p>\n", f);
        range_table(f, j);
    }

    fputs("<h2 id=\"figures\">Figures</h2>\n<ul>\n", f);
    for (size_t k = 0; k < nfigs; k++) {
        fprintf(f, "<li><a href=\"#fig-%s\">%s</a>: ", figs[k].kind->name,
                figs[k].kind->name);
        html_text(f, figs[k].kind->caption);
        fputs(figs[k].drawn ? "</li>\n" : " (not drawn)</li>\n", f);
    }
    fputs("</ul>\n", f);
    const char *img_ext = NULL;
    for (int i = 0; i < nformats && !img_ext; i++)
        if (formats[i] == PLOT_PNG)
            img_ext = "png";
    for (int i = 0; i < nformats && !img_ext; i++)
        if (formats[i] == PLOT_SVG)
            img_ext = "svg";
    for (size_t k = 0; k < nfigs; k++) {
        const plot_kind *kind = figs[k].kind;
        fprintf(f, "<figure id=\"fig-%s\">\n", kind->name);
        if (figs[k].drawn && img_ext) {
            fprintf(f, "<img src=\"%s.%s\" width=\"%d\" height=\"%d\" alt=\"",
                    kind->name, img_ext, kind->width, kind->height);
            html_text(f, kind->caption);
            fputs("\">\n", f);
        }
        fprintf(f, "<figcaption><b>%s</b>: ", kind->name);
        html_text(f, kind->caption);
        fputs(" (thesis: ", f);
        html_text(f, kind->thesis);
        fputs(").", f);
        if (figs[k].drawn) {
            fputs(" Files:", f);
            for (int i = 0; i < nformats; i++)
                fprintf(f, " <a href=\"%s.%s\">%s</a>", kind->name,
                        plot_format_name(formats[i]), plot_format_name(formats[i]));
            fprintf(f, ", <a href=\"data/%s.csv\">data</a>. Redraw: <code>levsim "
                    "plot %s", kind->name, kind->name);
            html_text(f, plot_args);
            fputs("</code>", f);
        } else {
            fputs(" <b>Not drawn:</b> ", f);
            html_text(f, figs[k].why);
            fputs(".", f);
        }
        fputs("</figcaption>\n</figure>\n", f);
    }
    fputs("<h2 id=\"files\">Files</h2>\n<ul>\n"
          "<li><a href=\"summary.txt\">summary.txt</a>: the summary as levsim run "
          "prints it, with the energy audit</li>\n"
          "<li><a href=\"summary.json\">summary.json</a>: the summary as JSON</li>\n"
          "<li><a href=\"steps.csv\">steps.csv</a>: every step, every quantity of "
          "the chain</li>\n", f);
    if (with_range)
        fputs("<li><a href=\"range.csv\">range.csv</a>: the range test per "
              "repetition</li>\n", f);
    if (j->have_log)
        fputs("<li><a href=\"log_cycle.csv\">log_cycle.csv</a>: the cycle the "
              "vehicle ran, the log's filtered speed (time_s, speed_kmh)</li>\n", f);
    fputs("<li><a href=\"series.js\">series.js</a>, <code>levsim_report.js</code>, "
          "<code>uPlot.iife.min.js</code>, <code>uPlot.min.css</code>: the "
          "interactive plots (uPlot's <a href=\"uPlot.LICENSE.txt\">licence</a>)</li>\n", f);
    fputs("<li><code>data/KIND.csv</code>: the series each figure draws "
          "(series,x,y,z; docs/plots.md)</li>\n</ul>\n", f);
    if (!j->have_log)
        fputs("<p>With <code>--log FILE</code> the report runs the vehicle on a "
              "road-test log and adds its figures (GPS vs sensor speed, the "
              "filter comparisons, simulated vs measured SOC and the sensitivity "
              "grid; thesis figures 4.1&ndash;4.3 and 4.5&ndash;4.9).</p>\n", f);
    fputs("</body>\n</html>\n", f);
    return cli_out_close(&o);
}

/* ---- the command -------------------------------------------------------- */

static int parse_formats(const char *s, int *formats, int *n)
{
    *n = 0;
    char buf[64];
    if (strlen(s) >= sizeof buf)
        return -1;
    snprintf(buf, sizeof buf, "%s", s);
    for (char *tok = buf; tok && *tok;) {
        char *comma = strchr(tok, ',');
        if (comma)
            *comma = '\0';
        int f = plot_format_parse(tok);
        if (f < 0)
            return -1;
        int seen = 0;
        for (int i = 0; i < *n; i++)
            seen |= formats[i] == f;
        if (!seen)
            formats[(*n)++] = f;
        tok = comma ? comma + 1 : NULL;
    }
    return *n > 0 ? 0 : -1;
}

int cmd_report(int argc, char **argv)
{
    static plot_job job; /* holds a vehicle (150 KB): not on the stack */
    plot_job_init(&job);
    const char *dir = NULL, *formats_s = "png,svg,pdf";
    int quiet = 0, no_range = 0, wmtc = 0, strict = 0;
    static cli_list sets, columns, filters;
    sets.n = columns.n = filters.n = 0;
    double band_kmh = 2.0, band_s = 1.0, max_cycles = 10000, excursion = 0.0,
           charger = 0.90;
    const cli_option options[] = {
        {"--out", CLI_STRING, &dir},          {"--formats", CLI_STRING, &formats_s},
        {"--vehicle", CLI_STRING, &job.vehicle}, {"--cycle", CLI_STRING, &job.cycle},
        {"--set", CLI_LIST, &sets},           {"--soc0", CLI_NUMBER, &job.run_opts.soc0},
        {"--dt", CLI_NUMBER, &job.dt_s},      {"--band-kmh", CLI_NUMBER, &band_kmh},
        {"--band-s", CLI_NUMBER, &band_s},    {"--no-range", CLI_FLAG, &no_range},
        {"--max-cycles", CLI_NUMBER, &max_cycles},
        {"--excursion-s", CLI_NUMBER, &excursion}, {"--wmtc", CLI_FLAG, &wmtc},
        {"--strict", CLI_FLAG, &strict},      {"--charger-eff", CLI_NUMBER, &charger},
        {"--quiet", CLI_FLAG, &quiet},
        {"--log", CLI_STRING, &job.log_path}, {"--mapping", CLI_STRING, &job.mapping},
        {"--column", CLI_LIST, &columns},     {"--filter", CLI_LIST, &filters},
        {"--thermal", CLI_FLAG, &job.thermal}, {"--ambient-C", CLI_NUMBER, &job.ambient_C},
        {"--battery-temp0-C", CLI_NUMBER, &job.temp0_C},
        {NULL, 0, NULL}};
    int p = cli_parse_options("report", argc, argv, options, REPORT_HELP);
    if (p)
        return p > 0 ? EXIT_OK_ : EXIT_USAGE;
    if (plot_log_options("report", &job, &columns, &filters, NULL))
        return EXIT_USAGE;
    if (!dir) {
        fprintf(stderr, "levsim report: give the folder to write with --out DIR\n");
        return EXIT_USAGE;
    }
    int formats[PLOT_NFORMATS], nformats;
    if (parse_formats(formats_s, formats, &nformats)) {
        fprintf(stderr, "levsim report: --formats: '%s' is not a comma-separated "
                "list of png, svg, pdf\n", formats_s);
        return EXIT_USAGE;
    }
    job.sets = sets.item;
    job.nsets = sets.n;
    job.run_opts.band_speed_mps = band_kmh / 3.6;
    job.run_opts.band_time_s = band_s;
    if (plot_range_options("report", &job.range_opts, max_cycles, excursion, wmtc,
                           strict, band_kmh, band_s))
        return EXIT_USAGE;
    job.range_opts.charger_eff = charger;

    /* the options that redraw each figure with levsim plot */
    char plot_args[4096];
    size_t alen = 0;
    plot_args[0] = '\0';
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--out") || !strcmp(a, "--formats")) {
            i++;
            continue;
        }
        if (!strcmp(a, "--quiet") || !strcmp(a, "--no-range")) {
            int on = 1;
            cli_flag_value("report", argc, argv, &i, &on); /* checked before */
            continue;
        }
        if (!strcmp(a, "--charger-eff")) { /* no figure depends on it */
            i++;
            continue;
        }
        shell_word(plot_args, sizeof plot_args, &alen, a);
    }

    int rc = plot_job_load(&job, "report", 1);
    /* the cycle the report ran, when it was its default: levsim plot's
     * default differs for some figures (range: WMTC part 1 reduced) */
    if (!rc && !job.cycle && !job.log_path) {
        shell_word(plot_args, sizeof plot_args, &alen, "--cycle");
        shell_word(plot_args, sizeof plot_args, &alen, job.cyc.name);
    }
    if (!rc)
        rc = plot_job_run(&job, "report");
    if (!rc && !no_range)
        rc = plot_job_range(&job, "report");
    /* the log's trip validated from its own initial SOC, and the thesis's
     * sensitivity grid on it: a trip that cannot be validated leaves those
     * figures undrawn, with the reason (the rest of the report stands) */
    if (!rc && job.have_log && plot_job_trip(&job, "report") == EXIT_OK_)
        rc = plot_job_sensitivity(&job, "report", NULL);
    if (rc) {
        plot_job_free(&job);
        return rc;
    }
    char path[1100], data_dir[1100];
    if (join(data_dir, sizeof data_dir, dir, "data") || make_dirs(data_dir)) {
        fprintf(stderr, "levsim report: %s: cannot create the folder: %s\n", dir,
                strerror(errno));
        plot_job_free(&job);
        return EXIT_OUTPUT;
    }

    plot_input in;
    plot_job_input(&job, &in);
    size_t nk;
    const plot_kind *kinds = plot_kinds(&nk);
    fig_result *figs = calloc(nk, sizeof *figs);
    if (!figs) {
        fprintf(stderr, "levsim report: out of memory\n");
        plot_job_free(&job);
        return EXIT_INPUT;
    }
    size_t nfigs = 0, drawn = 0;
    for (size_t k = 0; k < nk && rc == EXIT_OK_; k++) {
        if ((kinds[k].source == PLOT_SRC_RANGE && no_range) ||
            ((kinds[k].source == PLOT_SRC_LOG || kinds[k].source == PLOT_SRC_TRIP) &&
             !job.have_log))
            continue;
        fig_result *r = &figs[nfigs++];
        r->kind = &kinds[k];
        char name[128];
        snprintf(name, sizeof name, "%s.csv", kinds[k].name);
        cli_out dout;
        if (join(path, sizeof path, data_dir, name) || cli_out_open(&dout, path)) {
            rc = EXIT_OUTPUT;
            break;
        }
        plot_data_header(dout.f);
        for (int i = 0; i < nformats && rc == EXIT_OK_; i++) {
            snprintf(name, sizeof name, "%s.%s", kinds[k].name,
                     plot_format_name(formats[i]));
            if (join(path, sizeof path, dir, name)) {
                rc = EXIT_OUTPUT;
                break;
            }
            /* the data once, with the first format */
            int st = plot_figure(&kinds[k], &in, path, formats[i], kinds[k].width,
                                 kinds[k].height, i == 0 ? dout.f : NULL, r->why,
                                 sizeof r->why);
            if (st == PLOT_E_INPUT)
                break;
            if (st)
                rc = EXIT_OUTPUT;
            else
                r->drawn = 1;
        }
        if (r->drawn && rc == EXIT_OK_) {
            if (cli_out_close(&dout))
                rc = EXIT_OUTPUT;
            drawn++;
        } else {
            cli_out_abort(&dout);
        }
    }
    if (rc == EXIT_OK_) {
        int bad = 0;
        bad |= join(path, sizeof path, dir, "steps.csv") ||
               write_steps_csv(path, job.steps, job.sum.steps);
        bad |= join(path, sizeof path, dir, "summary.json") ||
               write_summary_json(path, &job.veh, &job.cyc, &job.sum, &job.run_opts,
                                  job.run_status);
        bad |= join(path, sizeof path, dir, "summary.txt") ||
               write_summary_txt(path, &job);
        if (!no_range)
            bad |= join(path, sizeof path, dir, "range.csv") ||
                   write_range_table_csv(path, job.reps, job.range.rows);
        if (job.have_log)
            bad |= join(path, sizeof path, dir, "log_cycle.csv") ||
                   cli_write_cycle_csv(path, job.log_res.q[LEV_LOG_TIME],
                                       job.cyc.speed_mps, NULL, "grade_rad",
                                       job.cyc.n);
        bad |= join(path, sizeof path, dir, "series.js") ||
               write_series_js(path, &job, !no_range);
        bad |= write_assets(dir);
        bad |= join(path, sizeof path, dir, "index.html") ||
               write_index(path, &job, figs, nfigs, formats, nformats, plot_args,
                           !no_range);
        if (bad)
            rc = EXIT_OUTPUT;
    }
    if (rc == EXIT_OK_ && !quiet) {
        printf("levsim report: %s/index.html: %zu figures (%s) of vehicle '%s' on "
               "%s '%s'\n", dir, drawn, formats_s, job.veh.name,
               job.have_log ? "the log" : "cycle", job.cyc.name);
        for (size_t k = 0; k < nfigs; k++)
            if (!figs[k].drawn)
                printf("  %s not drawn: %s\n", figs[k].kind->name, figs[k].why);
    }
    if (rc == EXIT_OK_ && job.run_status == LEV_E_DEPLETED) {
        fprintf(stderr, "levsim report: %s\n", job.run_message);
        rc = EXIT_DEPLETED;
    }
    free(figs);
    plot_job_free(&job);
    return rc;
}

#else /* built without PLplot */

int cmd_report(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fputs("levsim report: this levsim was built without PLplot "
          "(cmake -DLEVSIM_PLOTS=OFF); install libplplot-dev, "
          "plplot-driver-cairo and pkg-config, and configure again\n", stderr);
    return EXIT_USAGE;
}

#endif
